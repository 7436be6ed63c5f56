jolt_add_test(NAME test_wholebody SOURCES test_wholebody.cc LIBS jolt::wholebody LABELS unit)
add_dependencies(test_wholebody jolt_assets)

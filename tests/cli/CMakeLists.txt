jolt_add_test(NAME test_cli SOURCES test_cli.cc LIBS jolt::cli LABELS unit)

jolt_add_test(NAME test_config SOURCES test_config.cc LIBS jolt::config LABELS unit TIMEOUT 60)

jolt_add_test(NAME test_config SOURCES test_config.cc LIBS jolt::config LABELS unit TIMEOUT 60)
jolt_add_test(NAME test_config_archive SOURCES test_config_archive.cc LIBS jolt::config LABELS unit
              TIMEOUT 60)
jolt_add_test(NAME test_robot_composition SOURCES test_robot_composition.cc LIBS jolt::config
              LABELS unit TIMEOUT 60)

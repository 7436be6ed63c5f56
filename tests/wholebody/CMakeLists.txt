jolt_add_test(NAME test_wholebody SOURCES test_wholebody.cc test_whole_body_ik.cc test_whole_body_controller.cc
              test_task_kinds_ik.cc test_null_space_potentials.cc
              LIBS jolt::wholebody jolt::control_kinds jolt::control_yaml LABELS unit)
add_dependencies(test_wholebody jolt_assets)

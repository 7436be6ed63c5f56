jolt_add_test(NAME test_controller SOURCES test_controller.cc LIBS jolt_controller_node
              LABELS unit TIMEOUT 60)
add_dependencies(test_controller jolt_assets)
jolt_add_test(NAME test_controller_qp SOURCES test_controller_qp.cc LIBS jolt_controller_node
              LABELS unit TIMEOUT 60)
add_dependencies(test_controller_qp jolt_assets)
jolt_add_test(NAME test_controller_impact SOURCES test_controller_impact.cc
              LIBS jolt_controller_node LABELS unit TIMEOUT 60)
add_dependencies(test_controller_impact jolt_assets)
# A task kind added in one file (point_distance_task.cc), used from YAML and TASK_TARGETS.
jolt_add_test(NAME test_controller_kinds SOURCES test_controller_kinds.cc point_distance_task.cc
              LIBS jolt_controller_node LABELS unit TIMEOUT 60)
add_dependencies(test_controller_kinds jolt_assets)
# The whole-body law on configs/mobile_yumi_reach.yaml (docs/wholebody.md).
jolt_add_test(NAME test_controller_whole_body SOURCES test_controller_whole_body.cc
              LIBS jolt_controller_node LABELS unit TIMEOUT 60)
add_dependencies(test_controller_whole_body jolt_assets)

jolt_add_test(NAME test_controller SOURCES test_controller.cc LIBS jolt_controller_node
              LABELS unit TIMEOUT 60)
add_dependencies(test_controller jolt_assets)
jolt_add_test(NAME test_controller_qp SOURCES test_controller_qp.cc LIBS jolt_controller_node
              LABELS unit TIMEOUT 60)
add_dependencies(test_controller_qp jolt_assets)
jolt_add_test(NAME test_controller_impact SOURCES test_controller_impact.cc
              LIBS jolt_controller_node LABELS unit TIMEOUT 60)
add_dependencies(test_controller_impact jolt_assets)

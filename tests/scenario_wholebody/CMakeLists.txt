# Compliance of the whole-body law in MuJoCo (configs/mobile_yumi_push.yaml, issue 16): jolt::sim
# + ControllerNode in lock-step in one process; the response identified per joint.
jolt_add_test(NAME test_scenario_compliance
  SOURCES test_scenario_compliance.cc
  LIBS jolt_controller_node jolt_sim_node yaml-cpp
  LABELS integration
  TIMEOUT 180)
add_dependencies(test_scenario_compliance jolt_assets)
# The bimanual carry (configs/mobile_yumi_bimanual.yaml, issue 16): relative_pose below the right
# hand, in MuJoCo lock-step in one process.
jolt_add_test(NAME test_scenario_bimanual
  SOURCES test_scenario_bimanual.cc
  LIBS jolt_controller_node jolt_sim_node yaml-cpp
  LABELS integration
  TIMEOUT 180)
add_dependencies(test_scenario_bimanual jolt_assets)

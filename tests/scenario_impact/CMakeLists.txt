# Impact experiment (docs/impact.md "Experiment"): ControllerNode + jolt::sim in lock-step on
# configs/impact_wall.yaml, four controllers x reference contact velocities, bisection, report.
jolt_add_test(NAME test_scenario_impact
  SOURCES test_scenario_impact.cc
  LIBS jolt_controller_node jolt_sim_node mujoco::mujoco
  LABELS integration
  TIMEOUT 300)
add_dependencies(test_scenario_impact jolt_assets)
# The model-mismatch sweep (issue 21, docs/impact.md "Mismatch sweep"): short variant in CI,
# JOLT_IMPACT_SWEEP=full for the whole table.
jolt_add_test(NAME test_impact_sweep
  SOURCES test_impact_sweep.cc
  LIBS jolt_controller_node jolt_sim_node mujoco::mujoco
  LABELS integration
  TIMEOUT 300)
add_dependencies(test_impact_sweep jolt_assets)
# The 3-impact recovery experiment with online identification (issue 21, docs/impact.md
# "Online identification").
jolt_add_test(NAME test_impact_identify
  SOURCES test_impact_identify.cc
  LIBS jolt_controller_node jolt_sim_node mujoco::mujoco
  LABELS integration
  TIMEOUT 300)
add_dependencies(test_impact_identify jolt_assets)
# The effective-mass posture (issue 21, docs/impact.md "Effective-mass posture").
jolt_add_test(NAME test_impact_posture
  SOURCES test_impact_posture.cc
  LIBS jolt_controller_node jolt_sim_node mujoco::mujoco
  LABELS integration
  TIMEOUT 300)
add_dependencies(test_impact_posture jolt_assets)

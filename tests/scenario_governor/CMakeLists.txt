# The governor experiment (seed 000 Fig. 3, configs/governor.yaml): jolt::sim + ControllerNode +
# PlannerNode in lock-step in one process, reactive QP (planner passthrough) vs MPC-governed.
jolt_add_test(NAME test_scenario_governor
  SOURCES test_scenario_governor.cc
  LIBS jolt_controller_node jolt_planner_node jolt_sim_node jolt::collision mujoco::mujoco
  LABELS integration
  TIMEOUT 180)
add_dependencies(test_scenario_governor jolt_assets)

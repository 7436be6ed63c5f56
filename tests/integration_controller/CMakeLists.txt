# The QP controller against the real MuJoCo simulator in lock-step: the test steps jolt::sim
# (the simulator of jolt-sim, with its command gate) and answers every ROBOT_STATE through
# ControllerNode::onState, converting with the jolt-sim message functions. Single thread, no
# network: deterministic.
jolt_add_test(NAME test_controller_lockstep
  SOURCES test_controller_lockstep.cc
  LIBS jolt_controller_node jolt_sim_node jolt::collision mujoco::mujoco
  LABELS integration
  TIMEOUT 180)
add_dependencies(test_controller_lockstep jolt_assets)
# Issue 22 defect 3 end to end: jolt-controller follows a restarted jolt-sim (real processes,
# real UDP multicast in a private network namespace; real time and lock-step).
jolt_add_test(NAME test_controller_restart
  SOURCES test_controller_restart.cc
  LIBS jolt::lcmio
  LABELS integration
  TIMEOUT 120
  NETNS)
target_compile_definitions(test_controller_restart PRIVATE
  JOLT_SIM_EXE="$<TARGET_FILE:jolt-sim>" JOLT_CONTROLLER_EXE="$<TARGET_FILE:jolt-controller>")
add_dependencies(test_controller_restart jolt-sim jolt-controller jolt_assets)
set_tests_properties(test_controller_restart PROPERTIES RUN_SERIAL TRUE)

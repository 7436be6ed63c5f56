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

# Vision-guided strike (docs/vision.md "Closed loop"): jolt::sim + OSMesa cam_front + VisionNode +
# ControllerNode in lock-step on configs/vision_strike.yaml: four seeded random box poses and the
# eight corners of the placement range, judged on SIM_TRUTH (hit point, bounds, push, vision
# error static and while the box is pushed).
jolt_add_test(NAME test_scenario_vision
  SOURCES test_scenario_vision.cc
  LIBS jolt_controller_node jolt_sim_node jolt_vision_node jolt::logtool mujoco::mujoco
  LABELS integration
  TIMEOUT 300)
if(TARGET jolt_assets)
  add_dependencies(test_scenario_vision jolt_assets)
endif()

# The same scenario as processes (logger, vision, controller, sim over LCM, lock-step) through
# tools/launch inside a private network namespace; judged from the run's log.
jolt_add_test(NAME test_scenario_vision_launch
  SOURCES test_scenario_vision_launch.cc
  LIBS jolt::lcmtypes jolt::config yaml-cpp Eigen3::Eigen
  LABELS integration
  TIMEOUT 300
  NETNS)
add_dependencies(test_scenario_vision_launch jolt-sim jolt-controller jolt-vision jolt-logger
                 jolt-procman jolt-log jolt_assets)

# test_vision: the jolt::vision library against the simulator's truth on rendered images
# (jolt::sim, OSMesa), face layout of the box texture, bad inputs.
jolt_add_test(NAME test_vision
  SOURCES test_vision.cc
  LIBS jolt::vision jolt::sim mujoco::mujoco
  LABELS unit
  TIMEOUT 120)
if(TARGET jolt_assets)
  add_dependencies(test_vision jolt_assets)
endif()

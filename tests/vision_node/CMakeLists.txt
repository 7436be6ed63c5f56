# VisionNode over LCM's memq:// provider (no network): rendered CAMERA_cam_front frames in,
# OBJECT_POSE against the simulator's truth out, statuses for bad frames, dropped frames,
# HEARTBEAT counters, config errors.
jolt_add_test(NAME test_vision_node
  SOURCES test_vision_node.cc
  LIBS jolt_vision_node jolt::sim mujoco::mujoco
  LABELS unit
  TIMEOUT 120)
target_include_directories(test_vision_node PRIVATE ${JOLT_SOURCE_DIR}/tests/vision)
target_compile_definitions(test_vision_node PRIVATE JOLT_VISION_EXE="$<TARGET_FILE:jolt-vision>")
add_dependencies(test_vision_node jolt-vision)
if(TARGET jolt_assets)
  add_dependencies(test_vision_node jolt_assets)
endif()

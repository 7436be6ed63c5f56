# jolt-vision: AprilTag object poses from CAMERA_<name> on LCM. The logic sits in
# jolt_vision_node so tests drive it in-process (memq://).
add_library(jolt_vision_node vision_node.cc)
target_include_directories(jolt_vision_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(jolt_vision_node PUBLIC jolt::vision jolt::lcmio jolt::config
                                              jolt::lcmtypes)

add_executable(jolt-vision main.cc)
target_link_libraries(jolt-vision PRIVATE jolt_vision_node)

# jolt_vision: AprilTag detection, per-tag pose, object fusion (solvePnP over all corners) and the
# world transform. No LCM inside: the jolt-vision process (procs/vision) does the messaging.
pkg_check_modules(JOLT_VISION_APRILTAG REQUIRED IMPORTED_TARGET apriltag)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)

add_library(jolt_vision
  src/types.cc
  src/detector.cc
  src/tag_pose.cc
  src/object_estimator.cc
  src/pipeline.cc
  src/vision_config.cc)
add_library(jolt::vision ALIAS jolt_vision)
target_include_directories(jolt_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(jolt_vision PUBLIC Eigen3::Eigen jolt::config jolt::scene_yaml
                                  PRIVATE PkgConfig::JOLT_VISION_APRILTAG ${OpenCV_LIBS}
                                          Threads::Threads)

add_executable(bench_vision bench/bench_vision.cc)
target_link_libraries(bench_vision PRIVATE jolt::vision jolt::sim mujoco::mujoco
                                           benchmark::benchmark)
target_compile_definitions(bench_vision PRIVATE JOLT_SOURCE_DIR="${JOLT_SOURCE_DIR}"
                                                JOLT_BINARY_DIR="${CMAKE_BINARY_DIR}")
if(TARGET jolt_assets)
  add_dependencies(bench_vision jolt_assets)
endif()

# jolt::model — rigid-body model of the robot from a URDF (urdfdom): kinematics, Jacobians,
# CRBA, RNEA, operational-space and directional inertia. No simulator dependency.
pkg_check_modules(JOLT_URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(JOLT_TINYXML REQUIRED IMPORTED_TARGET tinyxml)

add_library(jolt_model src/model.cc src/urdf.cc src/algorithms.cc src/inverse_kinematics.cc
                       src/robot_profile.cc src/urdf_compose.cc)
add_library(jolt::model ALIAS jolt_model)
target_include_directories(jolt_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_model PUBLIC Eigen3::Eigen jolt::config_archive PRIVATE PkgConfig::JOLT_URDFDOM
                                                              PkgConfig::JOLT_TINYXML)

# Benchmark: the controller's per-cycle update next to MuJoCo's equivalent on the same model.
# Debian's mujoco::mujoco lists a non-existent /usr/include/libqhull_r/, which fails CMake's
# generate step, so link the library directly.
find_library(JOLT_MUJOCO_LIBRARY mujoco REQUIRED)
find_path(JOLT_MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
add_executable(bench_model bench/bench_model.cc)
target_link_libraries(bench_model PRIVATE jolt::model ${JOLT_MUJOCO_LIBRARY})
target_include_directories(bench_model PRIVATE ${JOLT_MUJOCO_INCLUDE_DIR})
add_dependencies(bench_model jolt_assets)
# sim/models is configured after libs/, so spell out the assets path of the contract.
target_compile_definitions(bench_model PRIVATE JOLT_ASSETS_DIR="${CMAKE_BINARY_DIR}/assets")

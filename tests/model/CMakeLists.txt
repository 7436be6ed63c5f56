# Debian's mujoco::mujoco target lists a non-existent include path; link the library directly.
find_library(JOLT_MUJOCO_LIBRARY mujoco REQUIRED)
find_path(JOLT_MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
# urdfdom only to hand MuJoCo exactly diagonalised inertias of the same URDF (see the test).
pkg_check_modules(JOLT_TEST_URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
jolt_add_test(NAME test_model SOURCES test_model.cc
              LIBS jolt::model ${JOLT_MUJOCO_LIBRARY} PkgConfig::JOLT_TEST_URDFDOM LABELS unit TIMEOUT 120)
target_include_directories(test_model PRIVATE ${JOLT_MUJOCO_INCLUDE_DIR})
add_dependencies(test_model jolt_assets)

# Several robots as one tree (issue 16): the composed URDF and profile (no MuJoCo needed).
jolt_add_test(NAME test_composed_robot SOURCES test_composed_robot.cc
              LIBS jolt::model jolt::config LABELS unit TIMEOUT 60)
add_dependencies(test_composed_robot jolt_assets)

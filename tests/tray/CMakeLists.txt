# Debian's mujoco::mujoco target lists a non-existent include path; link the library directly.
find_library(JOLT_MUJOCO_LIBRARY mujoco REQUIRED)
find_path(JOLT_MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
jolt_add_test(NAME test_tray SOURCES test_tray.cc
              LIBS jolt::tray jolt::config ${JOLT_MUJOCO_LIBRARY} LABELS unit TIMEOUT 120)
target_include_directories(test_tray PRIVATE ${JOLT_MUJOCO_INCLUDE_DIR})
add_dependencies(test_tray jolt_assets)
jolt_add_test(NAME test_jerk_mpc SOURCES test_jerk_mpc.cc
              LIBS jolt::tray jolt::config LABELS unit TIMEOUT 300)
add_dependencies(test_jerk_mpc jolt_assets)

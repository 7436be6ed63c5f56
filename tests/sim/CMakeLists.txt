pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
# image_u8_* live in libapriltag-utils, which apriltag.pc does not list.
find_library(JOLT_APRILTAG_UTILS_LIBRARY apriltag-utils REQUIRED)
jolt_add_test(NAME test_sim
  SOURCES test_command_gate.cc test_simulator.cc test_camera.cc test_velocity_servo.cc
          test_wrench.cc
  LIBS jolt::sim mujoco::mujoco PkgConfig::APRILTAG ${JOLT_APRILTAG_UTILS_LIBRARY}
  LABELS unit
  TIMEOUT 120)
if(TARGET jolt_assets)
  add_dependencies(test_sim jolt_assets)
endif()

# The tray of issue 19 (docs/tray.md "Simulator: tray, sensor, contact tuning"): the object-tray
# contact tuning on a standalone plate, the wrist F/T sensor on panda_tray_scene.xml.
jolt_add_test(NAME test_tray_sim
  SOURCES test_tray_contact.cc test_tray_sensor.cc
  LIBS jolt_sim_node jolt::tray mujoco::mujoco
  LABELS unit
  TIMEOUT 300)
if(TARGET jolt_assets)
  add_dependencies(test_tray_sim jolt_assets)
endif()

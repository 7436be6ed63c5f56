# jolt::tray — non-sliding tray transport (seed 003 section 3): the object on the tray, its vertex
# contacts with linearised friction cones and grasp map, the combined robot/object dynamics and the
# Lambda_dot map of the jerk MPC. No LCM, no simulator inside.
add_library(jolt_tray src/object.cc src/combined_dynamics.cc)
add_library(jolt::tray ALIAS jolt_tray)
target_include_directories(jolt_tray PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_tray PUBLIC jolt::model jolt::qp jolt::config_archive Eigen3::Eigen)

# jolt::tray — non-sliding tray transport (seed 003 section 3): the object on the tray, its vertex
# contacts with linearised friction cones and grasp map, the combined robot/object dynamics and the
# Lambda_dot map of the jerk MPC. No LCM, no simulator inside.
add_library(jolt_tray src/object.cc src/combined_dynamics.cc src/reference.cc src/jerk_mpc.cc)
add_library(jolt::tray ALIAS jolt_tray)
target_include_directories(jolt_tray PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_tray PUBLIC jolt::model jolt::qp jolt::config_archive Eigen3::Eigen)

# One RTI solve of the jerk MPC on the seed's line (docs/tray.md "Jerk MPC"): median / p99.
add_executable(bench_jerk_mpc bench/bench_jerk_mpc.cc)
target_link_libraries(bench_jerk_mpc PRIVATE jolt::tray jolt::config benchmark::benchmark)
target_compile_definitions(bench_jerk_mpc PRIVATE JOLT_SOURCE_DIR="${JOLT_SOURCE_DIR}"
                                                  JOLT_BINARY_DIR="${CMAKE_BINARY_DIR}")
if(TARGET jolt_assets)
  add_dependencies(bench_jerk_mpc jolt_assets)
endif()

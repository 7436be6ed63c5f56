# jolt-sim: the MuJoCo robot on LCM. The logic sits in jolt_sim_node so tests drive it in-process.
add_library(jolt_sim_node sim_node.cc sim_config.cc)
target_include_directories(jolt_sim_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(jolt_sim_node PUBLIC jolt::sim jolt::scene_mjcf jolt::lcmio jolt::config jolt::lcmtypes
                                           jolt::model
                                           Threads::Threads PRIVATE Eigen3::Eigen)

add_executable(jolt-sim main.cc)
target_link_libraries(jolt-sim PRIVATE jolt_sim_node)
if(TARGET jolt_assets)
  add_dependencies(jolt-sim jolt_assets)
endif()

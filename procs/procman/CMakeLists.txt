# Process manager: library (driven directly by tests) + the jolt-procman executable.
add_library(jolt_procman
  src/group_config.cc
  src/child_process.cc
  src/process_manager.cc
  src/cli.cc)
add_library(jolt::procman ALIAS jolt_procman)
target_include_directories(jolt_procman PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_procman PUBLIC jolt::lcmio jolt::config jolt::lcmtypes)

add_executable(jolt-procman src/main.cc)
target_link_libraries(jolt-procman PRIVATE jolt::procman jolt::cli)
target_compile_definitions(jolt-procman PRIVATE JOLT_PROCMAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

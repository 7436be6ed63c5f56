add_library(jolt_controller_node controller_node.cc)
target_include_directories(jolt_controller_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(jolt_controller_node PUBLIC jolt::control jolt::control_yaml jolt::wholebody jolt::lcmio
                                                  jolt::config)
add_executable(jolt-controller main.cc)
target_link_libraries(jolt-controller PRIVATE jolt_controller_node)

# One full controller cycle with all constraints: median / p99 (docs/controller.md).
add_executable(bench_controller bench/bench_controller.cc)
target_link_libraries(bench_controller PRIVATE jolt::control_yaml jolt::cli)
target_compile_definitions(bench_controller PRIVATE JOLT_SOURCE_DIR="${JOLT_SOURCE_DIR}")
if(TARGET jolt_assets)
  add_dependencies(bench_controller jolt_assets)
endif()

# The node's whole-body law (mobile YuMi, null-space stage on) beside its Panda QP law: median /
# p99 of onState (docs/wholebody.md).
add_executable(bench_whole_body_law bench/bench_whole_body_law.cc)
target_link_libraries(bench_whole_body_law PRIVATE jolt_controller_node jolt::cli)
target_compile_definitions(bench_whole_body_law PRIVATE JOLT_SOURCE_DIR="${JOLT_SOURCE_DIR}")
if(TARGET jolt_assets)
  add_dependencies(bench_whole_body_law jolt_assets)
endif()

# SimNode driven in-process over LCM's memq:// provider (no network): lock-step determinism,
# command rejection reasons on HEARTBEAT, watchdog braking, SIM_CONTROL, cameras, config errors.
jolt_add_test(NAME test_sim_node
  SOURCES test_sim_node.cc test_sim_wrench.cc
  LIBS jolt_sim_node
  LABELS unit
  TIMEOUT 120)
# The same node over real UDP multicast inside a private network namespace, plus the jolt-sim
# executable's exit codes.
jolt_add_test(NAME test_sim_process
  SOURCES test_sim_process.cc
  LIBS jolt_sim_node
  LABELS integration
  TIMEOUT 120
  NETNS)
target_compile_definitions(test_sim_process PRIVATE JOLT_SIM_EXE="$<TARGET_FILE:jolt-sim>")
add_dependencies(test_sim_process jolt-sim)
foreach(t test_sim_node test_sim_process)
  if(TARGET jolt_assets)
    add_dependencies(${t} jolt_assets)
  endif()
endforeach()
# It paces 2 s of physics on the wall clock: run it alone, so that ctest -j2 does not load the two
# cores while it measures real-time behaviour.
set_tests_properties(test_sim_process PROPERTIES RUN_SERIAL TRUE)

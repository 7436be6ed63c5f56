add_executable(jolt-procman-test-child test_child.cc)
target_link_libraries(jolt-procman-test-child PRIVATE jolt::lcmtypes)

jolt_add_test(NAME procman_test SOURCES procman_test.cc LIBS jolt::procman
              LABELS integration TIMEOUT 120 NETNS)
add_dependencies(procman_test jolt-procman jolt-procman-test-child jolt-logger jolt-log
                 jolt_lcmtypes_jar)

add_executable(jolt-procman-test-child test_child.cc)
target_link_libraries(jolt-procman-test-child PRIVATE jolt::lcmtypes)

jolt_add_test(NAME procman_test SOURCES procman_test.cc LIBS jolt::procman
              LABELS integration TIMEOUT 120 NETNS)
add_dependencies(procman_test jolt-procman jolt-procman-test-child jolt-logger jolt-log
                 jolt_lcmtypes_jar)

# tools/netcheck as root says every change it makes to the network, even with --quiet (issue
# 15): inside a private namespace (root there), with the multicast route removed, it must add
# the route and print the command and its undo; a second run has nothing to change or say.
add_test(NAME test_netcheck_says_root_changes
         COMMAND ${JOLT_SOURCE_DIR}/tools/netns-run bash -c
                 "ip route del 224.0.0.0/4 dev lo 2>/dev/null; \
                  first=$(JOLT_IN_NETNS= ${JOLT_SOURCE_DIR}/tools/netcheck --quiet 2>&1) && \
                  echo \"$first\" | grep -q 'as root, changing the host network: ip route add 224.0.0.0/4 dev lo' && \
                  echo \"$first\" | grep -q 'undo: ip route del 224.0.0.0/4 dev lo' && \
                  ip route show 224.0.0.0/4 | grep -q 'dev lo' && \
                  second=$(JOLT_IN_NETNS= ${JOLT_SOURCE_DIR}/tools/netcheck --quiet 2>&1) && \
                  test -z \"$second\"")
set_tests_properties(test_netcheck_says_root_changes PROPERTIES LABELS integration
                     TIMEOUT 30)

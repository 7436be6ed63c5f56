jolt_add_test(NAME logtool_test SOURCES logtool_test.cc
              LIBS jolt::logtool jolt::logger jolt::lcmio jolt::lcmtypes
              LABELS integration TIMEOUT 60 NETNS)
add_dependencies(logtool_test jolt-log)

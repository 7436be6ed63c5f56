jolt_add_test(NAME logger_test SOURCES logger_test.cc
              LIBS jolt::logger jolt::procman jolt::lcmio jolt::lcmtypes
              LABELS integration TIMEOUT 60 NETNS)
add_dependencies(logger_test jolt-logger)

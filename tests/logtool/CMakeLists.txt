find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)  # reads the exported PNG frames back
jolt_add_test(NAME logtool_test SOURCES logtool_test.cc
              LIBS jolt::logtool jolt::logger jolt::lcmio jolt::lcmtypes jolt::model
                   ${OpenCV_LIBS}
              LABELS integration TIMEOUT 120 NETNS)
target_include_directories(logtool_test PRIVATE ${OpenCV_INCLUDE_DIRS})
# The CLI, the replay's own controller and the Panda model (poses, replay).
add_dependencies(logtool_test jolt-log jolt-controller jolt_assets)

# jolt-log: list / export / poses / plot / report / replay / play over LCM event logs.
# OpenCV (imgcodecs, imgproc): camera images exported as PNG frames (export.cc).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
add_library(jolt_logtool
  src/log_files.cc
  src/messages.cc
  src/report.cc
  src/export.cc
  src/plot.cc
  src/poses.cc
  src/player.cc
  src/controller_process.cc
  src/realtime_counts.cc
  src/replay.cc
  src/verdicts.cc)
add_library(jolt::logtool ALIAS jolt_logtool)
target_include_directories(jolt_logtool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(jolt_logtool PUBLIC jolt::lcmio jolt::config jolt::lcmtypes
                                    PRIVATE jolt::control_yaml jolt::model ${OpenCV_LIBS})

add_executable(jolt-log src/main.cc)
target_link_libraries(jolt-log PRIVATE jolt::logtool jolt::cli)

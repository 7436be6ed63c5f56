# jolt-log: list / export / plot / report / replay over LCM event logs.
add_library(jolt_logtool
  src/log_files.cc
  src/messages.cc
  src/report.cc
  src/export.cc
  src/realtime_counts.cc
  src/replay.cc
  src/verdicts.cc)
add_library(jolt::logtool ALIAS jolt_logtool)
target_include_directories(jolt_logtool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_logtool PUBLIC jolt::lcmio jolt::config jolt::lcmtypes
                                    PRIVATE jolt::control_yaml jolt::model)

add_executable(jolt-log src/main.cc)
target_link_libraries(jolt-log PRIVATE jolt::logtool jolt::cli)

# LCM helpers for processes: typed publish/subscribe with timeouts, heartbeats, channel names
# and the URL from config. Libraries outside procs/ never link this.
add_library(jolt_lcmio src/bus.cc src/heartbeat.cc src/channels.cc src/process_args.cc
  src/state_stream.cc)
add_library(jolt::lcmio ALIAS jolt_lcmio)
target_include_directories(jolt_lcmio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_lcmio PUBLIC jolt::lcmtypes jolt::config)

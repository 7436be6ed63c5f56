add_library(jolt_logger src/event_log_writer.cc)
add_library(jolt::logger ALIAS jolt_logger)
target_include_directories(jolt_logger PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_executable(jolt-logger src/main.cc)
target_link_libraries(jolt-logger PRIVATE jolt::logger jolt::lcmio jolt::config jolt::cli jolt::lcmtypes)

# One command-line parser for every jolt executable (options declared once; usage generated).
add_library(jolt_cli src/arg_parser.cc)
add_library(jolt::cli ALIAS jolt_cli)
target_include_directories(jolt_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

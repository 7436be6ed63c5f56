# YAML configuration access with errors that name the file, key path and value.
find_package(yaml-cpp REQUIRED)
add_library(jolt_config src/config.cc)
add_library(jolt::config ALIAS jolt_config)
target_include_directories(jolt_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_config PUBLIC yaml-cpp)
target_compile_definitions(jolt_config PRIVATE JOLT_DEFAULT_ASSETS_DIR="${CMAKE_BINARY_DIR}/assets")

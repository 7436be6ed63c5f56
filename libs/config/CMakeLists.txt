# YAML configuration access with errors that name the file, key path and value.
find_package(yaml-cpp REQUIRED)
add_library(jolt_config src/config.cc src/yaml_archive.cc src/robot_composition.cc)
add_library(jolt::config ALIAS jolt_config)
target_include_directories(jolt_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_config PUBLIC yaml-cpp jolt_config_archive)
target_compile_definitions(jolt_config PRIVATE JOLT_DEFAULT_ASSETS_DIR="${CMAKE_BINARY_DIR}/assets"
                                               JOLT_DEFAULT_CONFIG_DIR="${CMAKE_SOURCE_DIR}/configs")

# The typed-config vocabulary (jolt/config/archive.h) without YAML, for libraries whose public
# headers hold config structs (the control core and its kinds).
add_library(jolt_config_archive INTERFACE)
add_library(jolt::config_archive ALIAS jolt_config_archive)
target_include_directories(jolt_config_archive INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/archive/include)
target_link_libraries(jolt_config_archive INTERFACE Eigen3::Eigen)

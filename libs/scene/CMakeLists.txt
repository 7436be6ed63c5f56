# The scene declaration (jolt/scene/scene.h): robot, objects, cameras, lights of a scenario,
# declared once and read by the simulator (sim/scene generates the MJCF), the controller (its
# obstacles), vision (tagged objects) and the log tools. Two targets:
#   jolt::scene       the typed structs and what derives from them; no YAML.
#   jolt::scene_yaml  sceneFromConfig: the `scene:` section of a scenario config.
add_library(jolt_scene src/scene.cc)
add_library(jolt::scene ALIAS jolt_scene)
target_include_directories(jolt_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_scene PUBLIC jolt::config_archive Eigen3::Eigen)

add_library(jolt_scene_yaml yaml/src/scene_config.cc)
add_library(jolt::scene_yaml ALIAS jolt_scene_yaml)
target_include_directories(jolt_scene_yaml PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/yaml/include)
target_link_libraries(jolt_scene_yaml PUBLIC jolt::scene jolt::config)

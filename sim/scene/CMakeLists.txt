# jolt::scene_mjcf: the MuJoCo MJCF of a scene declaration (jolt/scene/scene.h); jolt-scene, its
# command line (the build generates assets/panda_scene.xml with it: sim/models).
add_library(jolt_scene_mjcf src/scene_mjcf.cc)
add_library(jolt::scene_mjcf ALIAS jolt_scene_mjcf)
target_include_directories(jolt_scene_mjcf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(jolt_scene_mjcf PUBLIC jolt::scene jolt::scene_yaml jolt::config)

add_executable(jolt-scene tools/jolt_scene.cc)
target_link_libraries(jolt-scene PRIVATE jolt::scene_mjcf jolt::cli)

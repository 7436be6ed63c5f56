# The scene declaration and its MJCF: the generated Panda scene against the frozen hand-written
# ones (data/panda_scene_handwritten.xml, data/panda_hitting_scene_handwritten.xml), added
# objects, cameras, errors.
jolt_add_test(NAME test_scene SOURCES test_scene.cc
              LIBS jolt::scene_mjcf mujoco::mujoco LABELS unit TIMEOUT 60)
add_dependencies(test_scene jolt_assets)

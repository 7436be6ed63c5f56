// The MuJoCo MJCF of a declared scene (jolt/scene/scene.h): the one place a scene turns into
// simulation geometry. The text is self-contained, so it loads from any folder: the robot's MJCF
// (generated from its URDF by sim/models) is inlined where MuJoCo's <include> would put it, and
// the tag and floor textures are named by absolute path.
//
// What each declared object becomes (names are what SIM_TRUTH, the viewer and the tests see):
//   table  <name>: a plane at the top surface that collides (unbounded, so nothing falls off
//          the drawn edge; MuJoCo 2.2's box-box collider once reported 0.75 m of penetration
//          between a pushed box and a table box), invisible; <name>_top: the drawn top (a box
//          of `thickness`), <name>_leg_1..4 the drawn legs (none with `leg: 0`); neither collides.
//   wall   <name>: a static box geom.
//   box    <name>: a body <name> with free joint <name>_joint (or a static geom with
//          `free: false`), inertia of a solid box of `mass`; with `tags`, the cube texture.
//   sphere <name>: a geom (or a free body), `collides: false` makes it drawn only.
// Geoms of `impact: true` objects get class "impact" (physics.impact_contact); every geom
// defaults to physics.contact. Each object without tags has a material named after it (rgba).
// Emission order (bodies, geoms, materials) follows the declaration, so the same declaration
// always gives the same mjModel bit for bit (tests/scene: the declaration of configs/scenes/
// panda_scene.yaml compiles to the mjModel of the former hand-written panda_scene.xml).
#pragma once

#include <optional>
#include <string>

#include "jolt/config/config.h"
#include "jolt/scene/scene.h"

namespace jolt::sim {

struct MjcfAssets {
  std::string robot_mjcf;   // path of the robot's MJCF (its <mujoco> children get inlined)
  std::string texture_dir;  // absolute folder of tag_*.png (sim/models: build/assets/textures)
};

// Throws std::runtime_error naming the file when the robot MJCF cannot be read or has no
// <mujoco> root; std::invalid_argument from scene::validate.
std::string sceneToMjcf(const scene::Scene& scene, const MjcfAssets& assets);

// The assets of `scene` as the build installs them: the robot model and textures/ resolved as
// asset paths (config::resolveAssetPath: $JOLT_ASSETS_DIR, else build/assets).
MjcfAssets installedAssets(const scene::Scene& scene);

// The MJCF of a scenario's `scene:` declaration (nullopt when it has none); ConfigError naming
// the file and key for a bad declaration or a robot model that does not load.
std::optional<std::string> mjcfFromConfig(const config::Node& root);

}  // namespace jolt::sim

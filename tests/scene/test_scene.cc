// The scene declaration (jolt/scene/scene.h) and its MJCF (jolt/sim/scene_mjcf.h): the Panda
// scene generated from configs/scenes/panda_scene.yaml is the former hand-written panda_scene.xml
// bit for bit (the golden lock-step streams therefore did not move), the hitting scene of
// configs/scenes/panda_hitting_scene.yaml the former panda_hitting_scene.xml; objects added to a
// declaration become the MuJoCo bodies, masses and cameras they declare; bad declarations name
// the key.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/config/yaml_archive.h"
#include "jolt/scene/scene.h"
#include "jolt/scene/scene_config.h"
#include "jolt/sim/scene_mjcf.h"

namespace {

namespace fs = std::filesystem;
using jolt::scene::Scene;

const std::string kAssets = std::string(JOLT_BINARY_DIR) + "/assets";
const std::string kSceneFile = std::string(JOLT_SOURCE_DIR) + "/configs/scenes/panda_scene.yaml";

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;

ModelPtr loadXml(const std::string& path) {
  char error[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  EXPECT_NE(m, nullptr) << path << ": " << error;
  return ModelPtr(m);
}

// The mjModel as MuJoCo serialises it: every array (bodies, geoms, inertias, contact
// parameters, materials, textures, names, options) in one buffer.
std::vector<char> serialised(const mjModel* m) {
  std::vector<char> bytes(static_cast<size_t>(mj_sizeModel(m)));
  mj_saveModel(m, nullptr, bytes.data(), static_cast<int>(bytes.size()));
  return bytes;
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(JOLT_BINARY_DIR) / "test-scene" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string writeFile(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path.string();
}

// The robot profile node a scene fragment stands around (`robot: panda`).
jolt::config::Node pandaProfileNode() {
  return jolt::config::loadString("robot: panda\n", "panda_profile")["robot"];
}

Scene sceneFragment(const std::string& file) {
  return jolt::scene::sceneFromFragment(jolt::config::loadFile(file), pandaProfileNode());
}

Scene pandaScene() { return sceneFragment(kSceneFile); }

// The frozen hand-written file `handwritten` (tests/scene/data), loaded the way it always was:
// next to panda_robot.xml and textures/ (symlinked into a scratch folder); the declaration
// `scene`, generated and written far from the assets (it must not need them next to it).
// Returns the hand-written model for further comparisons.
ModelPtr expectSameModel(const std::string& handwritten, const Scene& scene,
                         const std::string& name) {
  const fs::path dir = scratch(name + "-handwritten");
  fs::create_symlink(kAssets + "/panda_robot.xml", dir / "panda_robot.xml");
  fs::create_directory_symlink(kAssets + "/textures", dir / "textures");
  fs::copy_file(std::string(JOLT_SOURCE_DIR) + "/tests/scene/data/" + handwritten,
                dir / (name + ".xml"));
  ModelPtr written = loadXml((dir / (name + ".xml")).string());
  const std::string generated =
      writeFile(scratch(name + "-generated") / "scene.xml",
                jolt::sim::sceneToMjcf(scene, jolt::sim::installedAssets(scene)));
  const ModelPtr declared = loadXml(generated);
  EXPECT_TRUE(written && declared);
  if (!written || !declared) return written;
  EXPECT_EQ(declared->nbody, written->nbody);
  EXPECT_EQ(declared->ngeom, written->ngeom);
  EXPECT_EQ(declared->nmat, written->nmat);
  EXPECT_EQ(declared->ntex, written->ntex);
  EXPECT_EQ(declared->nexclude, written->nexclude);
  EXPECT_TRUE(serialised(declared.get()) == serialised(written.get()))
      << "the generated " << name << " compiles to a different mjModel than the hand-written one";
  return written;
}

TEST(SceneMjcf, PandaSceneDeclarationCompilesToTheHandWrittenModelBitForBit) {
  const ModelPtr handwritten =
      expectSameModel("panda_scene_handwritten.xml", pandaScene(), "panda_scene");
  ASSERT_TRUE(handwritten);
  // And the file the build installs is that MJCF.
  const ModelPtr installed = loadXml(kAssets + "/panda_scene.xml");
  ASSERT_TRUE(installed);
  EXPECT_TRUE(serialised(installed.get()) == serialised(handwritten.get()));
}

// The hitting scene (configs/scenes/panda_hitting_scene.yaml: a table top without legs, no
// floor, the 0.5 kg box on mu 0.1) is main's former hand-written panda_hitting_scene.xml bit
// for bit, so the hitting experiment's results did not move with the conversion.
TEST(SceneMjcf, HittingSceneDeclarationCompilesToTheHandWrittenModelBitForBit) {
  const Scene scene =
      sceneFragment(std::string(JOLT_SOURCE_DIR) + "/configs/scenes/panda_hitting_scene.yaml");
  const ModelPtr handwritten =
      expectSameModel("panda_hitting_scene_handwritten.xml", scene, "panda_hitting_scene");
  ASSERT_TRUE(handwritten);
  EXPECT_EQ(mj_name2id(handwritten.get(), mjOBJ_GEOM, "table_leg_1"), -1);  // leg: 0
}

// A scene of its own, in a folder of its own: an extra box and a sphere added by declaration
// compile to the bodies, masses and geoms declared.
TEST(SceneMjcf, AnAddedObjectBecomesTheDeclaredBody) {
  const fs::path dir = scratch("added");
  const std::string config = writeFile(dir / "my_scenario.yaml", R"(
robot: panda
scene:
  include: )" + kSceneFile + R"(
  objects:
    crate: {type: box, position: [0.6, 0.3, 0.1], size: [0.2, 0.1, 0.2], mass: 2.5,
            rgba: [0.2, 0.6, 0.2, 1]}
    ball: {type: sphere, position: [0.3, -0.4, 0.05], radius: 0.05, free: true, mass: 0.3}
    wall: {obstacle: false}
)");
  const jolt::config::Node root = jolt::config::loadFile(config);
  const std::optional<Scene> scene = jolt::scene::sceneFromConfig(root);
  ASSERT_TRUE(scene);
  const std::optional<std::string> mjcf = jolt::sim::mjcfFromConfig(root);
  ASSERT_TRUE(mjcf);
  const ModelPtr m = loadXml(writeFile(dir / "scene.xml", *mjcf));
  ASSERT_TRUE(m);
  const int crate = mj_name2id(m.get(), mjOBJ_BODY, "crate");
  const int ball = mj_name2id(m.get(), mjOBJ_BODY, "ball");
  ASSERT_GE(crate, 0);
  ASSERT_GE(ball, 0);
  EXPECT_DOUBLE_EQ(m->body_mass[crate], 2.5);
  // Solid box: I_x = m (b^2 + c^2) / 12.
  EXPECT_NEAR(m->body_inertia[3 * crate + 0], 2.5 * (0.01 + 0.04) / 12.0, 1e-12);
  EXPECT_NEAR(m->body_inertia[3 * crate + 1], 2.5 * (0.04 + 0.04) / 12.0, 1e-12);
  EXPECT_NEAR(m->body_inertia[3 * ball], 0.4 * 0.3 * 0.05 * 0.05, 1e-12);
  const int crate_geom = mj_name2id(m.get(), mjOBJ_GEOM, "crate");
  EXPECT_DOUBLE_EQ(m->geom_size[3 * crate_geom + 0], 0.1);
  EXPECT_DOUBLE_EQ(m->geom_size[3 * crate_geom + 1], 0.05);
  EXPECT_EQ(m->jnt_type[m->body_jntadr[crate]], mjJNT_FREE);
  // The controller's default obstacles: the declared ones marked obstacle, in scene order.
  std::vector<std::string> names;
  for (const auto& shape : jolt::scene::defaultObstacles(*scene)) names.push_back(shape.name);
  EXPECT_EQ(names, (std::vector<std::string>{"table", "obstacle", "box", "crate", "ball"}));
  const jolt::scene::ObstacleShape crate_shape = jolt::scene::obstacleShape(*scene, "crate");
  EXPECT_EQ(crate_shape.kind, jolt::scene::ObstacleShape::Kind::kBox);
  EXPECT_TRUE(crate_shape.half_extents.isApprox(Eigen::Vector3d(0.1, 0.05, 0.1)));
}

// The tray scene's keys (issue 19): a box's declared `inertia` replaces the solid shape's, and
// physics.friction_model sets MuJoCo's cone, impratio and noslip iterations (absent: MuJoCo's
// defaults, as the Panda scene checks bit for bit above).
TEST(SceneMjcf, DeclaredInertiaAndFrictionModelReachTheModel) {
  const fs::path dir = scratch("friction_model");
  const std::string config = writeFile(dir / "tray.yaml", R"(
robot: panda
scene:
  include: )" + kSceneFile + R"(
  physics: {friction_model: {cone: elliptic, impratio: 10, noslip_iterations: 7}}
  objects:
    cuboid: {type: box, position: [0.5, 0.3, 0.035], size: [0.06, 0.06, 0.07], mass: 0.236,
             inertia: [4.5375e-5, 4.5375e-5, 4.5375e-5]}
)");
  const std::optional<std::string> mjcf = jolt::sim::mjcfFromConfig(jolt::config::loadFile(config));
  ASSERT_TRUE(mjcf);
  const ModelPtr m = loadXml(writeFile(dir / "scene.xml", *mjcf));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->opt.cone, mjCONE_ELLIPTIC);
  EXPECT_DOUBLE_EQ(m->opt.impratio, 10.0);
  EXPECT_EQ(m->opt.noslip_iterations, 7);
  const int cuboid = mj_name2id(m.get(), mjOBJ_BODY, "cuboid");
  ASSERT_GE(cuboid, 0);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(m->body_inertia[3 * cuboid + a], 4.5375e-5, 1e-15);
  const ModelPtr plain = loadXml(kAssets + "/panda_scene.xml");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->opt.cone, mjCONE_PYRAMIDAL);
  EXPECT_EQ(plain->opt.noslip_iterations, 0);
}

TEST(SceneMjcf, LookAtCameraLooksAtItsTarget) {
  Scene scene = pandaScene();
  jolt::scene::Camera camera;
  camera.position = Eigen::Vector3d(1.2, 0.5, 0.8);
  camera.look_at = Eigen::Vector3d(0.5, -0.1, 0.1);
  scene.cameras.emplace_back("cam_side", camera);
  const ModelPtr m =
      loadXml(writeFile(scratch("camera") / "scene.xml",
                        jolt::sim::sceneToMjcf(scene, jolt::sim::installedAssets(scene))));
  ASSERT_TRUE(m);
  mjData* d = mj_makeData(m.get());
  mj_forward(m.get(), d);
  const int id = mj_name2id(m.get(), mjOBJ_CAMERA, "cam_side");
  ASSERT_GE(id, 0);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->cam_xmat + 9 * id);
  const Eigen::Vector3d in_camera = R.transpose() * (*camera.look_at - camera.position);
  // On the optical axis (MuJoCo cameras look along -z), image x horizontal.
  EXPECT_NEAR(in_camera.x(), 0.0, 1e-9);
  EXPECT_NEAR(in_camera.y(), 0.0, 1e-9);
  EXPECT_LT(in_camera.z(), 0.0);
  EXPECT_NEAR(R.col(0).z(), 0.0, 1e-12);
  mj_deleteData(d);
}

TEST(SceneConfig, BadDeclarationsNameTheKey) {
  auto error = [](const std::string& yaml) -> std::string {
    try {
      jolt::scene::sceneFromConfig(jolt::config::loadString("robot: panda\n" + yaml, "bad.yaml"));
    } catch (const jolt::config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("scene: {objects: {b: {type: box, position: [0, 0, 0], size: [1, 1, 1], "
                  "radius: 2}}}")
                .find("scene.objects.b: unknown key 'radius'"),
            std::string::npos);
  EXPECT_NE(error("scene: {objects: {b: {type: cone, position: [0, 0, 0]}}}").find("cone"),
            std::string::npos);
  EXPECT_NE(error("scene: {objects: {b: {type: box, position: [0, 0, 0], size: [0.1, 0.1, 0.2], "
                  "tags: {}}}}")
                .find("scene.objects.b.tags: tags need a cube box"),
            std::string::npos);
  EXPECT_NE(error("scene: {objects: {s: {type: sphere, position: [0, 0, 0]}}}")
                .find("missing required key 'radius'"),
            std::string::npos);
  EXPECT_NE(error("scene: {cameras: {c: {position: [1, 0, 0]}}}").find("give exactly one of"),
            std::string::npos);
  EXPECT_NE(error("scene: {physics: {friction_model: {cone: round}}}").find("cone"),
            std::string::npos);
  EXPECT_NE(error("scene: {objects: {s: {type: sphere, position: [0, 0, 0], radius: 1, "
                  "inertia: [1, 1, 1]}}}")
                .find("unknown key 'inertia'"),
            std::string::npos);
  EXPECT_EQ(error("scene: {objects: {b: {type: box, position: [0, 0, 0], size: [1, 1, 1]}}}"), "");
}

// Regression (issue 15, "robots declared once"): the scene fragments and the robot profile
// both declared the robot (MJCF, excluded contacts), twice over (panda_scene.yaml,
// panda_hitting_scene.yaml). Now the profile alone does; a scene's `robot:` says where it went.
TEST(SceneConfig, TheRobotIsDeclaredOnceByTheScenariosProfile) {
  const std::string include = "scene: {include: " + kSceneFile + "}\n";
  const std::optional<Scene> scene =
      jolt::scene::sceneFromConfig(jolt::config::loadString("robot: panda\n" + include, "ok"));
  ASSERT_TRUE(scene);
  const jolt::scene::Robot profile = jolt::scene::robotFromProfile(pandaProfileNode());
  EXPECT_EQ(scene->robot.model, "panda_robot.xml");
  EXPECT_EQ(scene->robot.model, profile.model);
  EXPECT_EQ(scene->robot.exclude_contacts, profile.exclude_contacts);
  EXPECT_EQ(scene->robot.exclude_contacts.size(), 3u);
  auto error = [](const std::string& yaml) -> std::string {
    try {
      jolt::scene::sceneFromConfig(jolt::config::loadString(yaml, "bad.yaml"));
    } catch (const jolt::config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const std::string twice =
      error("robot: panda\nscene: {include: " + kSceneFile + ", robot: {model: other.xml}}\n");
  EXPECT_NE(twice.find("scene.robot"), std::string::npos) << twice;
  EXPECT_NE(twice.find("declared once"), std::string::npos) << twice;
  const std::string none = error(include);
  EXPECT_NE(none.find("robot profile"), std::string::npos) << none;
  EXPECT_NE(error("robot: {name: arm, urdf: panda.urdf}\n" + include).find("'mujoco'"),
            std::string::npos);
}

TEST(SceneConfig, TaggedBoxGivesVisionItsTags) {
  const std::vector<jolt::scene::TaggedObject> tagged = jolt::scene::taggedObjects(pandaScene());
  ASSERT_EQ(tagged.size(), 1u);
  EXPECT_EQ(tagged[0].name, "box");
  EXPECT_EQ(tagged[0].family, "tag36h11");
  // The texture's black border is 400 of 512 px of a 0.12 m face (make_tag_textures).
  EXPECT_DOUBLE_EQ(tagged[0].tag_size, 0.09375);
  EXPECT_DOUBLE_EQ(tagged[0].face_distance, 0.06);
  ASSERT_EQ(tagged[0].tags.size(), 6u);
  EXPECT_EQ(tagged[0].tags[0].id, 0);
  EXPECT_STREQ(tagged[0].tags[0].face, "+x");
}

}  // namespace

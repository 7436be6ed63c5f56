// The scene of a scenario, declared once (top-level `scene:` of a scenario config, usually an
// `include:` of a fragment in configs/scenes/): the objects (tables, walls, boxes with
// AprilTags, spheres), the cameras and the lights, around the scenario's robot. Everything that
// needs the scene reads this one declaration:
//   - the simulator: sim/scene (jolt::scene_mjcf) generates the MuJoCo MJCF from it;
//   - the controller: the kind `collision` avoids the objects marked `obstacle: true` (or the
//     ones its `obstacles:` entries name), with the geometry declared here (scene::obstacles);
//   - vision: a tagged box gives its tag family, ids, size and layout (scene::taggedObjects);
//   - the log tools measure the clearance to the same obstacles.
//
// Frames and units: world frame = the robot's base frame (panda_link0), z up, metres, kg,
// quaternions (w, x, y, z). Sizes are FULL edge lengths (MuJoCo's are half sizes).
//
// YAML (every key of a struct below is listed in its Serialize; unknown keys are errors):
//   scene:
//     name: panda_scene               # the MJCF model name
//     physics: {njmax, nconmax, contact: {solref, solimp, friction},
//               impact_contact: {solref, solimp},
//               friction_model: {cone, impratio, noslip_iterations}}
//     render: {offscreen: [w, h], shadow_size, headlight: {ambient, diffuse}}
//     floor: {height, size: [x, y]}
//     lights:  {<name>: {position, direction, diffuse, directional, cast_shadow}}
//     cameras: {<name>: {position, xyaxes: [6] | look_at: [3], fovy}}
//     objects: {<name>: {type: table|wall|box|sphere, position, orientation, size, radius, mass,
//                        inertia, free, friction, impact, collides, obstacle, rgba, tags, ...}}
// Objects and cameras are maps keyed by name, in file order, so a scenario overrides one field
// of an included scene by name: `scene: {include: scenes/panda_scene.yaml,
// objects: {wall: {obstacle: false}}}`.
//
// The robot is not part of the scene's YAML: it is declared once, by the scenario's robot
// profile (`robot: panda` -> configs/robots/panda.yaml), whose `mujoco:` section names its
// MJCF and the contacts MuJoCo ignores (Robot below; scene_config.h fills it in).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "jolt/config/archive.h"

namespace jolt::scene {

inline constexpr double kMaxExtent = 100.0;  // [m] sizes, positions
inline constexpr double kMaxMass = 1e4;      // [kg]

// MuJoCo contact parameters of a geom class (solref: time constant [s] and damping ratio;
// solimp: d0, dwidth, width; friction: sliding, torsional, rolling).
struct ContactParameters {
  Eigen::Vector2d solref{0.02, 1.0};
  Eigen::Vector3d solimp{0.9, 0.95, 0.001};
  std::optional<Eigen::Vector3d> friction;
  void Serialize(config::Archive* a) {
    a->Visit("solref", &solref);
    a->Visit("solimp", &solimp);
    a->Visit("friction", &friction, config::NonNegative());
  }
};

// MuJoCo 2.2 <option> settings of the friction model (absent: MuJoCo's defaults, pyramidal cone,
// impratio 1, no noslip iterations; what every scene before the tray's used). The tray scene
// (issue 19, docs/tray.md "Simulator: tray, sensor, contact tuning") needs them: with the
// defaults the seed's cuboid creeps and starts sliding at 9.8 deg instead of atan(0.2) = 11.31.
struct FrictionModel {
  std::optional<std::string> cone;       // "pyramidal" | "elliptic"
  std::optional<double> impratio;        // frictional-to-normal impedance ratio (elliptic cones)
  std::optional<int> noslip_iterations;  // post-solver iterations removing the soft slip
  void Serialize(config::Archive* a) {
    a->Visit("cone", &cone, config::OneOf({"pyramidal", "elliptic"}));
    a->Visit("impratio", &impratio, config::Range(1e-3, 1e3));
    a->Visit("noslip_iterations", &noslip_iterations, config::Range(0, 1000));
  }
};

struct Physics {
  int njmax = 2000;  // MuJoCo 2.2 <size>: constraint rows and contacts allocated
  int nconmax = 400;
  ContactParameters contact;         // every geom (the default class)
  ContactParameters impact_contact;  // geoms of objects with `impact: true` (class "impact")
  FrictionModel friction_model;
  void Serialize(config::Archive* a) {
    a->Visit("njmax", &njmax, config::Range(1, 1e6));
    a->Visit("nconmax", &nconmax, config::Range(1, 1e6));
    a->Visit("contact", &contact);
    a->Visit("impact_contact", &impact_contact);
    a->Visit("friction_model", &friction_model);
  }
};

struct Headlight {
  Eigen::Vector3d ambient{0.1, 0.1, 0.1};
  Eigen::Vector3d diffuse{0.4, 0.4, 0.4};
  void Serialize(config::Archive* a) {
    a->Visit("ambient", &ambient, config::Range(0.0, 1.0));
    a->Visit("diffuse", &diffuse, config::Range(0.0, 1.0));
  }
};

struct Render {
  Eigen::Vector2d offscreen{1280, 720};  // [px] largest offscreen image (cameras, video)
  int shadow_size = 2048;                // [px] shadow map
  Headlight headlight;
  void Serialize(config::Archive* a) {
    a->Visit("offscreen", &offscreen, config::Range(1, 16384));
    a->Visit("shadow_size", &shadow_size, config::Range(0, 16384));
    a->Visit("headlight", &headlight);
  }
};

// The robot in the simulator: its MJCF (generated from the profile's URDF by sim/models: an
// asset path) and the body pairs whose contacts MuJoCo must ignore. Its base is the world origin
// (the controller's model has its base there too; place the objects around it). Read from the
// robot profile's `mujoco:` section (kRobotProfileKey), never from the scene's YAML.
inline constexpr const char* kRobotProfileKey = "mujoco";
struct Robot {
  std::string model;
  std::vector<std::pair<std::string, std::string>> exclude_contacts;
  void Serialize(config::Archive* a) {
    a->Visit("model", &model, config::Required().nonEmpty());
    a->Visit("exclude_contacts", &exclude_contacts);
  }
};

// The drawn ground plane (no collision role: the table top carries the objects).
struct Floor {
  double height = 0.0;             // [m] z of the plane
  Eigen::Vector2d size{3.0, 3.0};  // [m] half extents of the drawn plane
  void Serialize(config::Archive* a) {
    a->Visit("height", &height, config::Range(-kMaxExtent, kMaxExtent));
    a->Visit("size", &size, config::Range(0.0, kMaxExtent));
  }
};

struct Light {
  Eigen::Vector3d position{0, 0, 2};
  Eigen::Vector3d direction{0, 0, -1};
  Eigen::Vector3d diffuse{0.7, 0.7, 0.7};
  bool directional = false;
  bool cast_shadow = true;
  void Serialize(config::Archive* a) {
    a->Visit("position", &position, config::Range(-kMaxExtent, kMaxExtent));
    a->Visit("direction", &direction, config::Range(-1e3, 1e3));  // not normalised: MuJoCo does
    a->Visit("diffuse", &diffuse, config::Range(0.0, 1.0));
    a->Visit("directional", &directional);
    a->Visit("cast_shadow", &cast_shadow);
  }
};

// A camera looks along its -z with its image x axis = camera x, image up = camera y (MuJoCo).
// Give `xyaxes` (camera x and y axes in world coordinates) or `look_at` (a world point; the
// image x axis then stays horizontal).
struct Camera {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::optional<Eigen::Matrix<double, 6, 1>> xyaxes;
  std::optional<Eigen::Vector3d> look_at;
  double fovy = 45.0;  // [deg] vertical field of view
  void Serialize(config::Archive* a);
  // The camera's x and y axes (world), from xyaxes or look_at.
  std::pair<Eigen::Vector3d, Eigen::Vector3d> axes() const;
};

// AprilTags on a box: the build renders one tag36h11 cube texture (ids 0..5 on the faces +x,
// -x, +y, -y, +z, -z: sim/models/tools/make_tag_textures), whose black border spans
// kTagBorderFraction of the face. The box must be a cube (square tags).
struct Tags {
  static constexpr double kTagBorderFraction = 400.0 / 512.0;  // border 400 px of a 512 px face
  std::string family = "tag36h11";
  void Serialize(config::Archive* a) { a->Visit("family", &family, config::OneOf({"tag36h11"})); }
};

struct Object {
  enum class Type { kTable, kWall, kBox, kSphere };
  Type type = Type::kBox;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // table: centre of its top surface
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  // Full edge lengths [m]. table: [length x, width y, height of the top above the floor].
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double radius = 0.0;  // sphere [m]
  // Free (a free joint: it moves, SIM_TRUTH reports it). Default: true for a box, false else.
  std::optional<bool> free;
  double mass = 1.0;  // [kg] free objects (inertia of the solid shape)
  // box only: principal moments about the centre along the box axes [kg m^2], instead of the
  // solid shape's (the tray's cuboid: the seed's diag(4.5375e-5), libs/tray ObjectConfig).
  std::optional<Eigen::Vector3d> inertia;
  std::optional<Eigen::Vector3d> friction;  // default: physics.contact.friction
  bool impact = false;   // contact class "impact" (physics.impact_contact): a struck surface
  bool collides = true;  // false: drawn only (MuJoCo contype/conaffinity 0)
  bool obstacle = true;  // the controller's collision constraint avoids it by default
  Eigen::Vector4d rgba{0.7, 0.7, 0.7, 1.0};
  std::optional<Tags> tags;  // box only
  // table only: top thickness, leg side and the legs' inset from the top's edges [m]; leg 0:
  // no legs are drawn (a table top alone).
  double thickness = 0.05, leg = 0.06, leg_inset = 0.05;

  void Serialize(config::Archive* a);
  bool isFree() const { return free.value_or(type == Type::kBox); }
};

struct Scene {
  std::string name = "scene";
  Robot robot;  // from the robot profile (scene_config.h), not visited by Serialize
  Physics physics;
  Render render;
  std::optional<Floor> floor;
  std::vector<std::pair<std::string, Light>> lights;
  std::vector<std::pair<std::string, Camera>> cameras;
  std::vector<std::pair<std::string, Object>> objects;

  void Serialize(config::Archive* a);
  // nullptr when no object has that name.
  const Object* object(const std::string& name) const;
};

// An obstacle for the controller in the scene's terms: the table's top is a half space (its
// collision is a plane: nothing falls off the drawn edge), walls and boxes are boxes, spheres
// spheres. World frame, at the scene's (initial) pose.
struct ObstacleShape {
  enum class Kind { kSphere, kBox, kHalfSpace };
  std::string name;
  Kind kind = Kind::kSphere;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // sphere centre, box centre
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  double radius = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // half space: n^T x >= offset is free
  double offset = 0.0;
};
// The obstacle shape of object `name`; std::invalid_argument naming it when it is not in the
// scene.
ObstacleShape obstacleShape(const Scene& scene, const std::string& name);
// Every object with `obstacle: true`, in scene order.
std::vector<ObstacleShape> defaultObstacles(const Scene& scene);

// A tag on a face of a tagged box, as the vision estimator needs it: `face` is the outward
// normal and `x_axis` the tag frame's x axis, both as box axes ("+x", "-z", ...), measured on
// MuJoCo's cube texture mapping (docs/vision.md "Tag layout").
struct TagOnFace {
  int id = 0;
  const char* face = "+x";
  const char* x_axis = "-z";
};
struct TaggedObject {
  std::string name;
  std::string family;
  double tag_size = 0.0;       // [m] between the outer corners of the black border
  double face_distance = 0.0;  // [m] box centre to each face
  std::vector<TagOnFace> tags;
};
std::vector<TaggedObject> taggedObjects(const Scene& scene);

// Checks what Serialize cannot see alone (tags on a cube box only, at most one tagged object,
// a table's legs inside its top, ...); std::invalid_argument naming the object and field.
void validate(const Scene& scene);

}  // namespace jolt::scene

#include "jolt/scene/scene.h"

#include <cmath>
#include <stdexcept>

namespace jolt::scene {
namespace {

constexpr double kMinFovy = 1.0, kMaxFovy = 179.0;  // [deg]
constexpr double kMinDirection = 1e-9;              // norm of a light direction
constexpr double kCubeTolerance = 1e-12;            // [m] edge length difference of a cube

// The tag layout of the cube texture (make_tag_textures: id i on face i) as MuJoCo maps it: the
// tag frame's x axis on each face, measured on the rendering (test_vision FaceLayout).
constexpr TagOnFace kCubeTagLayout[6] = {{0, "+x", "-z"}, {1, "-x", "+z"}, {2, "+y", "+x"},
                                         {3, "-y", "+x"}, {4, "+z", "+x"}, {5, "-z", "-x"}};

[[noreturn]] void fail(const std::string& object, const std::string& field,
                       const std::string& what) {
  throw std::invalid_argument("scene.objects." + object + "." + field + ": " + what);
}

}  // namespace

void Camera::Serialize(config::Archive* a) {
  a->Visit("position", &position, config::Range(-kMaxExtent, kMaxExtent).required());
  a->Visit("xyaxes", &xyaxes);
  a->Visit("look_at", &look_at, config::Range(-kMaxExtent, kMaxExtent));
  a->Visit("fovy", &fovy, config::Range(kMinFovy, kMaxFovy));
  if (xyaxes.has_value() == look_at.has_value()) {
    a->fail(xyaxes ? "look_at" : "xyaxes", "give exactly one of xyaxes and look_at");
  }
  if (look_at && !((*look_at - position).norm() > 0.0)) {
    a->fail("look_at", "the camera looks at its own position");
  }
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> Camera::axes() const {
  if (xyaxes) return {xyaxes->head<3>(), xyaxes->tail<3>()};
  // MuJoCo cameras look along their -z: z points from the target to the camera.
  const Eigen::Vector3d z = (position - *look_at).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitZ().cross(z);
  if (x.norm() < kMinDirection) x = Eigen::Vector3d::UnitX();  // looking straight down or up
  x.normalize();
  return {x, z.cross(x)};
}

void Object::Serialize(config::Archive* a) {
  a->VisitChoice("type", &type,
                 {{"table", Type::kTable},
                  {"wall", Type::kWall},
                  {"box", Type::kBox},
                  {"sphere", Type::kSphere}},
                 config::Required());
  a->Visit("position", &position, config::Range(-kMaxExtent, kMaxExtent).required());
  a->Visit("rgba", &rgba, config::Range(0.0, 1.0));
  a->Visit("friction", &friction, config::NonNegative());
  a->Visit("collides", &collides);
  a->Visit("obstacle", &obstacle);
  // Only the keys of its type are allowed.
  switch (type) {
    case Type::kTable:
      a->Visit("size", &size, config::Range(0.0, kMaxExtent).required());
      a->Visit("thickness", &thickness, config::Range(0.0, kMaxExtent));
      a->Visit("leg", &leg, config::Range(0.0, kMaxExtent));
      a->Visit("leg_inset", &leg_inset, config::Range(0.0, kMaxExtent));
      break;
    case Type::kWall:
      a->Visit("orientation", &orientation);
      a->Visit("size", &size, config::Range(0.0, kMaxExtent).required());
      a->Visit("impact", &impact);
      break;
    case Type::kBox:
      a->Visit("orientation", &orientation);
      a->Visit("size", &size, config::Range(0.0, kMaxExtent).required());
      a->Visit("free", &free);
      a->Visit("mass", &mass, config::Range(0.0, kMaxMass));
      a->Visit("inertia", &inertia, config::Range(0.0, kMaxMass * kMaxExtent * kMaxExtent));
      a->Visit("impact", &impact);
      a->Visit("tags", &tags);
      break;
    case Type::kSphere:
      a->Visit("radius", &radius, config::Range(0.0, kMaxExtent).required());
      a->Visit("free", &free);
      a->Visit("mass", &mass, config::Range(0.0, kMaxMass));
      a->Visit("impact", &impact);
      break;
  }
}

void Scene::Serialize(config::Archive* a) {
  a->Visit("name", &name, config::NonEmpty());
  a->Visit("physics", &physics);
  a->Visit("render", &render);
  a->Visit("floor", &floor);
  a->Visit("lights", &lights);
  a->Visit("cameras", &cameras);
  a->Visit("objects", &objects);
}

const Object* Scene::object(const std::string& object_name) const {
  for (const auto& [name, object] : objects) {
    if (name == object_name) return &object;
  }
  return nullptr;
}

ObstacleShape obstacleShape(const Scene& scene, const std::string& name) {
  const Object* object = scene.object(name);
  if (!object) {
    std::string known;
    for (const auto& entry : scene.objects) known += (known.empty() ? "" : ", ") + entry.first;
    throw std::invalid_argument("no object '" + name + "' in scene '" + scene.name +
                                "' (objects: " + (known.empty() ? "none" : known) + ")");
  }
  ObstacleShape shape;
  shape.name = name;
  switch (object->type) {
    case Object::Type::kTable:
      // The top surface: free above it (the table collides as a plane at its top).
      shape.kind = ObstacleShape::Kind::kHalfSpace;
      shape.normal = Eigen::Vector3d::UnitZ();
      shape.offset = object->position.z();
      break;
    case Object::Type::kWall:
    case Object::Type::kBox:
      shape.kind = ObstacleShape::Kind::kBox;
      shape.position = object->position;
      shape.orientation = object->orientation;
      shape.half_extents = 0.5 * object->size;
      break;
    case Object::Type::kSphere:
      shape.kind = ObstacleShape::Kind::kSphere;
      shape.position = object->position;
      shape.radius = object->radius;
      break;
  }
  return shape;
}

std::vector<ObstacleShape> defaultObstacles(const Scene& scene) {
  std::vector<ObstacleShape> shapes;
  for (const auto& [name, object] : scene.objects) {
    if (object.obstacle) shapes.push_back(obstacleShape(scene, name));
  }
  return shapes;
}

std::vector<TaggedObject> taggedObjects(const Scene& scene) {
  std::vector<TaggedObject> result;
  for (const auto& [name, object] : scene.objects) {
    if (!object.tags) continue;
    TaggedObject tagged;
    tagged.name = name;
    tagged.family = object.tags->family;
    tagged.tag_size = Tags::kTagBorderFraction * object.size.x();
    tagged.face_distance = 0.5 * object.size.x();
    tagged.tags.assign(std::begin(kCubeTagLayout), std::end(kCubeTagLayout));
    result.push_back(tagged);
  }
  return result;
}

void validate(const Scene& scene) {
  int tagged = 0;
  for (const auto& [name, object] : scene.objects) {
    if (name.empty()) throw std::invalid_argument("scene.objects: an object without a name");
    const bool sized = object.type != Object::Type::kSphere;
    if (sized && !(object.size.minCoeff() > 0.0)) fail(name, "size", "every edge must be > 0");
    if (object.type == Object::Type::kSphere && !(object.radius > 0.0)) {
      fail(name, "radius", "must be > 0");
    }
    if (object.isFree() && !(object.mass > 0.0)) fail(name, "mass", "a free object needs mass > 0");
    if (object.type == Object::Type::kTable) {
      if (!(object.thickness < object.size.z())) {
        fail(name, "thickness", "must be below the table's height (size[2])");
      }
      if (!(2.0 * object.leg_inset + object.leg < std::min(object.size.x(), object.size.y()))) {
        fail(name, "leg_inset", "the legs do not fit under the top");
      }
    }
    if (object.tags) {
      ++tagged;
      if (std::abs(object.size.x() - object.size.y()) > kCubeTolerance ||
          std::abs(object.size.x() - object.size.z()) > kCubeTolerance) {
        fail(name, "tags", "tags need a cube box (the tag texture covers square faces)");
      }
    }
  }
  if (tagged > 1) {
    throw std::invalid_argument(
        "scene.objects: more than one tagged box (the build renders one tag set, ids 0..5)");
  }
  for (const auto& [name, light] : scene.lights) {
    if (!(light.direction.norm() > kMinDirection)) {
      throw std::invalid_argument("scene.lights." + name + ".direction: must not be zero");
    }
  }
  for (const auto& [name, camera] : scene.cameras) {
    const auto [x, y] = camera.axes();
    if (!(x.norm() > kMinDirection && y.norm() > kMinDirection)) {
      throw std::invalid_argument("scene.cameras." + name + ".xyaxes: axes must not be zero");
    }
  }
}

}  // namespace jolt::scene

#include "jolt/sim/scene_mjcf.h"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "jolt/scene/scene_config.h"

namespace jolt::sim {
namespace {

using scene::Object;

// 12 significant digits: every value a config gives in decimal comes back exactly, and derived
// values (half sizes, leg positions, inertias) print as the decimal a person would write
// (0.35 - 0.65 -> "-0.3"), which is what a hand-written MJCF holds.
std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.12g", value);
  return text;
}

template <class Vector>
std::string numbers(const Vector& values) {
  std::string text;
  for (Eigen::Index i = 0; i < values.size(); ++i) text += (i ? " " : "") + number(values[i]);
  return text;
}

std::string quaternion(const Eigen::Quaterniond& q) {
  return number(q.w()) + " " + number(q.x()) + " " + number(q.y()) + " " + number(q.z());
}

bool isIdentity(const Eigen::Quaterniond& q) {
  return q.w() == 1.0 && q.x() == 0.0 && q.y() == 0.0 && q.z() == 0.0;
}

// The names MuJoCo sees besides the objects' own.
constexpr const char* kTagMaterial = "box_tags";
constexpr const char* kFloorName = "floor";
constexpr const char* kImpactClass = "impact";
// The floor's look (a checker grid, 6 x 6 tiles over the plane).
constexpr const char* kFloorTexture =
    "<texture name=\"floor_grid\" type=\"2d\" builtin=\"checker\" rgb1=\"0.25 0.3 0.35\" "
    "rgb2=\"0.15 0.2 0.25\" width=\"512\" height=\"512\"/>";
constexpr const char* kFloorMaterial =
    "<material name=\"floor\" texture=\"floor_grid\" texrepeat=\"6 6\"/>";
constexpr double kFloorGridSpacing = 0.1;  // [m] third size of a MuJoCo plane (rendering)
constexpr double kTimestep = 0.001;        // [s] the sim's timestep option overrides it

// The children of the robot MJCF's <mujoco> root, as <include> would insert them.
std::string robotContent(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("scene: cannot read the robot MJCF '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  const size_t open = xml.find("<mujoco");
  const size_t open_end = open == std::string::npos ? open : xml.find('>', open);
  const size_t close = xml.rfind("</mujoco>");
  if (open_end == std::string::npos || close == std::string::npos || close < open_end) {
    throw std::runtime_error("scene: the robot MJCF '" + path + "' has no <mujoco> root");
  }
  return xml.substr(open_end + 1, close - open_end - 1);
}

// Attributes every geom of `object` shares.
std::string geomCommon(const Object& object, const std::string& material) {
  std::string text;
  if (object.impact) text += " class=\"" + std::string(kImpactClass) + "\"";
  if (!material.empty()) text += " material=\"" + material + "\"";
  if (object.friction) text += " friction=\"" + numbers(*object.friction) + "\"";
  if (!object.collides) text += " contype=\"0\" conaffinity=\"0\"";
  return text;
}

std::string pose(const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation) {
  std::string text = " pos=\"" + numbers(position) + "\"";
  if (!isIdentity(orientation)) text += " quat=\"" + quaternion(orientation) + "\"";
  return text;
}

// Principal inertia about the centre [kg m^2]: the declared one, else the solid shape's.
Eigen::Vector3d inertia(const Object& object) {
  if (object.inertia) return *object.inertia;
  if (object.type == Object::Type::kSphere) {
    return Eigen::Vector3d::Constant(0.4 * object.mass * object.radius * object.radius);
  }
  const Eigen::Vector3d s2 = object.size.cwiseProduct(object.size);
  return object.mass / 12.0 * Eigen::Vector3d(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y());
}

void writeTable(std::ostream& out, const std::string& name, const Object& table) {
  const Eigen::Vector3d& p = table.position;
  const double half_x = 0.5 * table.size.x(), half_y = 0.5 * table.size.y();
  out << "    <geom name=\"" << name << "\" type=\"plane\" pos=\"" << numbers(p) << "\" size=\""
      << number(half_x) << " " << number(half_y) << " " << number(kFloorGridSpacing)
      << "\" rgba=\"0 0 0 0\"" << geomCommon(table, "") << "/>\n";
  Object drawn = table;
  drawn.collides = false;
  drawn.friction.reset();
  drawn.impact = false;
  const Eigen::Vector3d top(p.x(), p.y(), p.z() - 0.5 * table.thickness);
  out << "    <geom name=\"" << name << "_top\" type=\"box\" pos=\"" << numbers(top) << "\" size=\""
      << number(half_x) << " " << number(half_y) << " " << number(0.5 * table.thickness) << "\""
      << geomCommon(drawn, name) << "/>\n";
  // Legs from the underside of the top to the floor (size[2] below the top surface); none for
  // leg 0 (a top alone).
  if (table.leg == 0.0) return;
  const double leg_half_height = 0.5 * (table.size.z() - table.thickness);
  const double leg_z = p.z() - 0.5 * (table.size.z() + table.thickness);
  const double dx = half_x - table.leg_inset, dy = half_y - table.leg_inset;
  int index = 1;
  for (const double sx : {-1.0, 1.0}) {
    for (const double sy : {-1.0, 1.0}) {
      const Eigen::Vector3d leg(p.x() + sx * dx, p.y() + sy * dy, leg_z);
      out << "    <geom name=\"" << name << "_leg_" << index++ << "\" type=\"box\" pos=\""
          << numbers(leg) << "\" size=\"" << number(0.5 * table.leg) << " "
          << number(0.5 * table.leg) << " " << number(leg_half_height) << "\""
          << geomCommon(drawn, name) << "/>\n";
    }
  }
}

void writeObject(std::ostream& out, const std::string& name, const Object& object) {
  if (object.type == Object::Type::kTable) {
    writeTable(out, name, object);
    return;
  }
  const std::string material = object.tags ? kTagMaterial : name;
  const std::string shape = object.type == Object::Type::kSphere
                                ? "type=\"sphere\" size=\"" + number(object.radius) + "\""
                                : "type=\"box\" size=\"" + numbers(0.5 * object.size) + "\"";
  if (!object.isFree()) {
    out << "    <geom name=\"" << name << "\" " << shape
        << pose(object.position, object.orientation) << geomCommon(object, material) << "/>\n";
    return;
  }
  out << "    <body name=\"" << name << "\"" << pose(object.position, object.orientation) << ">\n"
      << "      <freejoint name=\"" << name << "_joint\"/>\n"
      << "      <inertial pos=\"0 0 0\" mass=\"" << number(object.mass) << "\" diaginertia=\""
      << numbers(inertia(object)) << "\"/>\n"
      << "      <geom name=\"" << name << "\" " << shape << geomCommon(object, material) << "/>\n"
      << "    </body>\n";
}

std::string contactDefaults(const scene::ContactParameters& contact) {
  std::string text =
      "solref=\"" + numbers(contact.solref) + "\" solimp=\"" + numbers(contact.solimp) + "\"";
  if (contact.friction) text += " friction=\"" + numbers(*contact.friction) + "\"";
  return text;
}

// The <option> attributes of the friction model that the scene sets (none: MuJoCo's defaults).
std::string frictionModel(const scene::FrictionModel& model) {
  std::string text;
  if (model.cone) text += " cone=\"" + *model.cone + "\"";
  if (model.impratio) text += " impratio=\"" + number(*model.impratio) + "\"";
  if (model.noslip_iterations) {
    text += " noslip_iterations=\"" + std::to_string(*model.noslip_iterations) + "\"";
  }
  return text;
}

}  // namespace

std::string sceneToMjcf(const scene::Scene& scene, const MjcfAssets& assets) {
  scene::validate(scene);
  for (const auto& [name, object] : scene.objects) {
    if (name == kTagMaterial || (scene.floor && name == kFloorName)) {
      throw std::invalid_argument("scene.objects." + name + ": the name is taken by the " +
                                  (name == kFloorName ? "floor" : "tag texture"));
    }
  }
  bool tagged = false;
  for (const auto& entry : scene.objects) tagged = tagged || entry.second.tags.has_value();
  const scene::Render& render = scene.render;

  std::ostringstream out;
  out << "<!-- GENERATED from the scene declaration '" << scene.name
      << "' (jolt/scene/scene.h, sim/scene): edit the declaration, not this file. -->\n"
      << "<mujoco model=\"" << scene.name << "\">\n"
      << "  <compiler angle=\"radian\" inertiafromgeom=\"false\" texturedir=\""
      << assets.texture_dir << "/\"/>\n"
      << "  <option timestep=\"" << number(kTimestep) << "\" gravity=\"0 0 -9.81\""
      << frictionModel(scene.physics.friction_model) << "/>\n"
      << "  <size njmax=\"" << scene.physics.njmax << "\" nconmax=\"" << scene.physics.nconmax
      << "\"/>\n"
      << "  <visual>\n"
      << "    <global offwidth=\"" << number(render.offscreen.x()) << "\" offheight=\""
      << number(render.offscreen.y()) << "\"/>\n"
      << "    <quality shadowsize=\"" << render.shadow_size << "\"/>\n"
      << "    <headlight ambient=\"" << numbers(render.headlight.ambient) << "\" diffuse=\""
      << numbers(render.headlight.diffuse) << "\"/>\n"
      << "  </visual>\n"
      << "  <default>\n"
      << "    <geom " << contactDefaults(scene.physics.contact) << "/>\n"
      << "    <default class=\"" << kImpactClass << "\">\n"
      << "      <geom " << contactDefaults(scene.physics.impact_contact) << "/>\n"
      << "    </default>\n"
      << "  </default>\n"
      << "  <asset>\n";
  if (tagged) {
    // Cube faces right/left/up/down/front/back = +x/-x/+y/-y/+z/-z carry tag ids 0..5.
    out << "    <texture name=\"" << kTagMaterial << "\" type=\"cube\" fileright=\"tag_px.png\" "
        << "fileleft=\"tag_nx.png\" fileup=\"tag_py.png\" filedown=\"tag_ny.png\" "
        << "filefront=\"tag_pz.png\" fileback=\"tag_nz.png\"/>\n"
        << "    <material name=\"" << kTagMaterial << "\" texture=\"" << kTagMaterial
        << "\" specular=\"0\"/>\n";
  }
  if (scene.floor) out << "    " << kFloorTexture << "\n    " << kFloorMaterial << "\n";
  for (const auto& [name, object] : scene.objects) {
    if (!object.tags)
      out << "    <material name=\"" << name << "\" rgba=\"" << numbers(object.rgba) << "\"/>\n";
  }
  out << "  </asset>\n";
  out << robotContent(assets.robot_mjcf) << "\n";
  out << "  <worldbody>\n";
  for (const auto& [name, light] : scene.lights) {
    out << "    <light name=\"" << name << "\" pos=\"" << numbers(light.position) << "\" dir=\""
        << numbers(light.direction) << "\" directional=\"" << (light.directional ? "true" : "false")
        << "\" castshadow=\"" << (light.cast_shadow ? "true" : "false") << "\" diffuse=\""
        << numbers(light.diffuse) << "\"/>\n";
  }
  if (scene.floor) {
    out << "    <geom name=\"" << kFloorName << "\" type=\"plane\" pos=\"0 0 "
        << number(scene.floor->height) << "\" size=\"" << numbers(scene.floor->size) << " "
        << number(kFloorGridSpacing) << "\" material=\"" << kFloorName << "\"/>\n";
  }
  for (const auto& [name, object] : scene.objects) writeObject(out, name, object);
  for (const auto& [name, camera] : scene.cameras) {
    const auto [x, y] = camera.axes();
    out << "    <camera name=\"" << name << "\" pos=\"" << numbers(camera.position)
        << "\" xyaxes=\"" << numbers(x) << " " << numbers(y) << "\" fovy=\"" << number(camera.fovy)
        << "\"/>\n";
  }
  out << "  </worldbody>\n";
  if (!scene.robot.exclude_contacts.empty()) {
    out << "  <contact>\n";
    for (const auto& [a, b] : scene.robot.exclude_contacts) {
      out << "    <exclude body1=\"" << a << "\" body2=\"" << b << "\"/>\n";
    }
    out << "  </contact>\n";
  }
  out << "</mujoco>\n";
  return out.str();
}

MjcfAssets installedAssets(const scene::Scene& scene) {
  MjcfAssets assets;
  assets.robot_mjcf = config::resolveAssetPath(scene.robot.model);
  assets.texture_dir = config::resolveAssetPath("textures");
  return assets;
}

std::optional<std::string> mjcfFromConfig(const config::Node& root) {
  const std::optional<scene::Scene> scene = scene::sceneFromConfig(root);
  if (!scene) return std::nullopt;
  try {
    return sceneToMjcf(*scene, installedAssets(*scene));
  } catch (const std::exception& error) {
    root["scene"].fail(error.what());
  }
}

}  // namespace jolt::sim

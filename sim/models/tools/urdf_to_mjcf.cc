// Generates the robot part of a MuJoCo scene (an MJCF file meant for <include>) from a URDF, so
// that the URDF stays the single source of truth for kinematics and inertias (the scene and the
// controller's model can not drift apart). Simulation-only parameters (joint damping and dry
// friction, actuators, sites) are added from the command line.
//
// Usage:
//   urdf_to_mjcf --urdf panda.urdf --out panda_robot.xml [--damping 0.2] [--frictionloss 0.1]
//                [--motors] [--site LINK:SITE]... [--geom-class GEOM:CLASS]...
//                [--ft-sensor SITE]... [--base-pos "x y z"]
// --ft-sensor makes a --site a wrist force/torque sensor: a MuJoCo <force> and <torque> sensor
// pair at it (the simulator reports it in ROBOT_STATE ft_sensors; jolt/sim/simulator.h).
// --geom-class gives a collision geom a default class of the including scene (contact
// parameters are scene business, not URDF data).
//
// Conventions: one MJCF body per URDF link, named like the link (fixed joints give jointless
// bodies, like MuJoCo's own URDF import with fusestatic="false"); joints keep their URDF names.
// A URDF collision cylinder named "*_capsule" becomes a capsule and its companion spheres named
// "*_capsule_end*" are dropped (URDF has no capsule primitive). Collision geoms go to group 3,
// visual geoms to group 2 with collisions disabled. A root link named "world" (a composed robot,
// jolt/model/urdf_compose.h) is MuJoCo's world body: its children go straight into <worldbody>.
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "jolt/cli/arg_parser.h"

namespace {

// A root link of this name is MuJoCo's world body (a composed robot's; jolt::model::composeUrdf).
constexpr const char* kWorldLink = "world";

struct Options {
  std::string urdf_path;
  std::string out_path;
  double damping = 0.0;
  double frictionloss = 0.0;
  bool motors = false;
  std::map<std::string, std::string> sites;         // link name -> site name
  std::map<std::string, std::string> geom_classes;  // collision geom name -> scene default class
  std::vector<std::string> ft_sensors;              // site names (of `sites`)
  Eigen::Vector3d base_pos = Eigen::Vector3d::Zero();
};

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// %.17g keeps every bit of a double, so MuJoCo sees exactly the URDF numbers.
std::string Num(double v) {
  if (v == 0.0) return "0";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

std::string Vec(const Eigen::Vector3d& v) {
  return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z());
}

Eigen::Vector3d ToEigen(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

Eigen::Quaterniond ToEigen(const urdf::Rotation& r) { return {r.w, r.x, r.y, r.z}; }

std::string Quat(const Eigen::Quaterniond& q) {
  return Num(q.w()) + " " + Num(q.x()) + " " + Num(q.y()) + " " + Num(q.z());
}

std::string PoseAttributes(const urdf::Pose& pose) {
  std::string out = " pos=\"" + Vec(ToEigen(pose.position)) + "\"";
  const Eigen::Quaterniond q = ToEigen(pose.rotation);
  if (!q.coeffs().isApprox(Eigen::Quaterniond::Identity().coeffs(), 0.0)) {
    out += " quat=\"" + Quat(q) + "\"";
  }
  return out;
}

// Returns the MJCF geom attributes (type, size, pose) of a URDF geometry, or "" to skip it.
std::string GeomAttributes(const std::string& name, const urdf::Geometry& geometry,
                           const urdf::Pose& origin, bool is_collision) {
  const Eigen::Vector3d centre = ToEigen(origin.position);
  const Eigen::Quaterniond rotation = ToEigen(origin.rotation);
  switch (geometry.type) {
    case urdf::Geometry::SPHERE: {
      if (is_collision && name.find("_capsule_end") != std::string::npos) return "";
      const auto& s = static_cast<const urdf::Sphere&>(geometry);
      return " type=\"sphere\" size=\"" + Num(s.radius) + "\"" + PoseAttributes(origin);
    }
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(geometry);
      const Eigen::Vector3d half = 0.5 * ToEigen(b.dim);
      return " type=\"box\" size=\"" + Vec(half) + "\"" + PoseAttributes(origin);
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(geometry);
      if (is_collision && EndsWith(name, "_capsule")) {
        // fromto keeps the capsule exactly on the cylinder axis (URDF cylinders lie along z).
        const Eigen::Vector3d half_axis = rotation * Eigen::Vector3d(0, 0, 0.5 * c.length);
        return " type=\"capsule\" size=\"" + Num(c.radius) + "\" fromto=\"" +
               Vec(centre - half_axis) + " " + Vec(centre + half_axis) + "\"";
      }
      return " type=\"cylinder\" size=\"" + Num(c.radius) + " " + Num(0.5 * c.length) + "\"" +
             PoseAttributes(origin);
    }
    case urdf::Geometry::MESH:
      throw std::runtime_error("mesh geometry in '" + name +
                               "' is not supported (primitives only)");
  }
  return "";
}

class Writer {
 public:
  Writer(const urdf::ModelInterface& model, const Options& options)
      : model_(model), options_(options) {}

  // Collision geoms that received a --geom-class.
  const std::set<std::string>& used_geom_classes() const { return used_geom_classes_; }

  std::string Write() {
    out_ << "<!-- GENERATED by sim/models/tools/urdf_to_mjcf from " << model_.getName()
         << " URDF at build time: do not edit, edit the URDF (kinematics, inertias) or the\n"
         << "     generator options in sim/models/CMakeLists.txt (damping, friction). -->\n";
    out_ << "<mujoco model=\"" << model_.getName() << "\">\n  <worldbody>\n";
    const urdf::Link& root = *model_.getRoot();
    if (root.name == kWorldLink) {
      // A composed robot's root (jolt/model/urdf_compose.h) is MuJoCo's world body itself.
      if (root.inertial || !root.collision_array.empty() || !root.visual_array.empty()) {
        throw std::runtime_error(
            "the root link 'world' is MuJoCo's world body: it can carry "
            "no inertia or geometry");
      }
      for (const auto& child : root.child_links) WriteLink(*child, 2);
    } else {
      WriteLink(root, 2);
    }
    out_ << "  </worldbody>\n";
    if (options_.motors && !motor_joints_.empty()) {
      out_ << "  <actuator>\n";
      for (const auto* joint : motor_joints_) {
        const double effort = joint->limits ? joint->limits->effort : 0.0;
        if (effort <= 0.0) {
          throw std::runtime_error("joint '" + joint->name + "' has no effort limit for its motor");
        }
        out_ << "    <motor name=\"" << joint->name << "_motor\" joint=\"" << joint->name
             << "\" gear=\"1\" ctrllimited=\"true\" ctrlrange=\"" << Num(-effort) << " "
             << Num(effort) << "\"/>\n";
      }
      out_ << "  </actuator>\n";
    }
    if (!options_.ft_sensors.empty()) {
      out_ << "  <sensor>\n";
      for (const std::string& site : options_.ft_sensors) {
        out_ << "    <force name=\"" << site << "_force\" site=\"" << site << "\"/>\n"
             << "    <torque name=\"" << site << "_torque\" site=\"" << site << "\"/>\n";
      }
      out_ << "  </sensor>\n";
    }
    out_ << "</mujoco>\n";
    return out_.str();
  }

 private:
  void Indent(int depth) { out_ << std::string(2 * depth, ' '); }

  void WriteLink(const urdf::Link& link, int depth) {
    Indent(depth);
    out_ << "<body name=\"" << link.name << "\"";
    const urdf::Joint* joint = link.parent_joint.get();
    if (joint) {
      out_ << PoseAttributes(joint->parent_to_joint_origin_transform);
    } else {
      out_ << " pos=\"" << Vec(options_.base_pos) << "\"";
    }
    out_ << ">\n";
    if (joint) WriteJoint(*joint, depth + 1);
    if (link.inertial) WriteInertial(*link.inertial, depth + 1);
    for (const auto& collision : link.collision_array) {
      if (!collision->geometry) continue;
      const std::string attributes =
          GeomAttributes(collision->name, *collision->geometry, collision->origin, true);
      if (attributes.empty()) continue;
      Indent(depth + 1);
      out_ << "<geom";
      if (!collision->name.empty()) out_ << " name=\"" << collision->name << "\"";
      const auto geom_class = options_.geom_classes.find(collision->name);
      if (geom_class != options_.geom_classes.end()) {
        out_ << " class=\"" << geom_class->second << "\"";
        used_geom_classes_.insert(collision->name);
      }
      out_ << attributes << " group=\"3\" rgba=\"0.5 0.6 0.7 0.4\"/>\n";
    }
    for (const auto& visual : link.visual_array) {
      if (!visual->geometry) continue;
      const std::string attributes = GeomAttributes("", *visual->geometry, visual->origin, false);
      Indent(depth + 1);
      out_ << "<geom" << attributes << " group=\"2\" contype=\"0\" conaffinity=\"0\"";
      if (visual->material) {
        const urdf::Color& c = visual->material->color;
        out_ << " rgba=\"" << Num(c.r) << " " << Num(c.g) << " " << Num(c.b) << " " << Num(c.a)
             << "\"";
      }
      out_ << "/>\n";
    }
    const auto site = options_.sites.find(link.name);
    if (site != options_.sites.end()) {
      Indent(depth + 1);
      out_ << "<site name=\"" << site->second << "\" size=\"0.005\" rgba=\"1 0 0 1\"/>\n";
    }
    for (const auto& child : link.child_links) WriteLink(*child, depth + 1);
    Indent(depth);
    out_ << "</body>\n";
  }

  void WriteJoint(const urdf::Joint& joint, int depth) {
    std::string type;
    switch (joint.type) {
      case urdf::Joint::FIXED:
        return;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
        type = "hinge";
        break;
      case urdf::Joint::PRISMATIC:
        type = "slide";
        break;
      default:
        throw std::runtime_error("joint '" + joint.name + "' has an unsupported type");
    }
    Indent(depth);
    out_ << "<joint name=\"" << joint.name << "\" type=\"" << type << "\" axis=\""
         << Vec(ToEigen(joint.axis)) << "\"";
    if (joint.type != urdf::Joint::CONTINUOUS && joint.limits) {
      out_ << " limited=\"true\" range=\"" << Num(joint.limits->lower) << " "
           << Num(joint.limits->upper) << "\"";
    } else {
      out_ << " limited=\"false\"";
    }
    out_ << " damping=\"" << Num(options_.damping) << "\" frictionloss=\""
         << Num(options_.frictionloss) << "\" armature=\"0\"/>\n";
    motor_joints_.push_back(&joint);
  }

  void WriteInertial(const urdf::Inertial& inertial, int depth) {
    // fullinertia is expressed in the body frame, so rotate the URDF inertia (given in the
    // inertial origin frame) into the link frame: I_link = R I R^T.
    Eigen::Matrix3d inertia;
    inertia << inertial.ixx, inertial.ixy, inertial.ixz, inertial.ixy, inertial.iyy, inertial.iyz,
        inertial.ixz, inertial.iyz, inertial.izz;
    const Eigen::Matrix3d rotation = ToEigen(inertial.origin.rotation).toRotationMatrix();
    const Eigen::Matrix3d in_link = rotation * inertia * rotation.transpose();
    Indent(depth);
    out_ << "<inertial pos=\"" << Vec(ToEigen(inertial.origin.position)) << "\" mass=\""
         << Num(inertial.mass) << "\" fullinertia=\"" << Num(in_link(0, 0)) << " "
         << Num(in_link(1, 1)) << " " << Num(in_link(2, 2)) << " " << Num(in_link(0, 1)) << " "
         << Num(in_link(0, 2)) << " " << Num(in_link(1, 2)) << "\"/>\n";
  }

  const urdf::ModelInterface& model_;
  const Options& options_;
  std::ostringstream out_;
  std::vector<const urdf::Joint*> motor_joints_;
  std::set<std::string> used_geom_classes_;
};

// "A:B" -> (A, B); `option` names the flag in the error.
std::pair<std::string, std::string> SplitPair(const std::string& spec, const char* option,
                                              const char* shape) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == spec.size()) {
    throw jolt::cli::UsageError(std::string(option) + " wants " + shape + ", got '" + spec + "'");
  }
  return {spec.substr(0, colon), spec.substr(colon + 1)};
}

// Returns -1 to go on, else the exit code (usage printed).
int ParseArguments(int argc, char** argv, Options* options) {
  std::vector<std::string> sites, geom_classes;
  std::string base_pos;
  jolt::cli::ArgParser parser("jolt_urdf_to_mjcf",
                              "writes a MuJoCo MJCF of a URDF (the build's robot assets)");
  parser.option("--urdf", &options->urdf_path, "FILE", "the URDF to convert").required();
  parser.option("--out", &options->out_path, "FILE", "the MJCF to write").required();
  parser.option("--damping", &options->damping, "D", "joint damping [Nm s/rad]",
                jolt::cli::AtLeast(0));
  parser.option("--frictionloss", &options->frictionloss, "F", "joint friction loss [Nm]",
                jolt::cli::AtLeast(0));
  parser.flag("--motors", &options->motors, "one torque motor per actuated joint");
  parser.repeated("--site", &sites, "LINK:SITE", "a site at the origin of LINK");
  parser.repeated("--geom-class", &geom_classes, "GEOM:CLASS",
                  "the scene default class of a collision geom");
  parser.repeated("--ft-sensor", &options->ft_sensors, "SITE",
                  "a force/torque sensor pair at a --site");
  parser.option("--base-pos", &base_pos, "\"X Y Z\"", "position of the base [m]");
  if (const int exit_code = parser.parseOrExitCode(argc, argv); exit_code >= 0) return exit_code;
  try {
    for (const std::string& spec : sites)
      options->sites.insert(SplitPair(spec, "--site", "LINK:SITE"));
    for (const std::string& spec : geom_classes) {
      options->geom_classes.insert(SplitPair(spec, "--geom-class", "GEOM:CLASS"));
    }
    if (!base_pos.empty()) {
      std::istringstream in(base_pos);
      in >> options->base_pos.x() >> options->base_pos.y() >> options->base_pos.z();
      if (!in) throw jolt::cli::UsageError("--base-pos wants \"x y z\", got '" + base_pos + "'");
    }
  } catch (const jolt::cli::UsageError& e) {
    std::cerr << "jolt_urdf_to_mjcf: " << e.what() << "\n" << parser.usage();
    return jolt::cli::kExitUsageError;
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  if (const int exit_code = ParseArguments(argc, argv, &options); exit_code >= 0) return exit_code;
  try {
    const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(options.urdf_path);
    if (!model) throw std::runtime_error("cannot parse URDF " + options.urdf_path);
    for (const auto& [link, site] : options.sites) {
      if (!model->getLink(link)) throw std::runtime_error("--site: no link named " + link);
    }
    for (const std::string& sensor : options.ft_sensors) {
      bool found = false;
      for (const auto& [link, site] : options.sites) found = found || site == sensor;
      if (!found) throw std::runtime_error("--ft-sensor: no --site named " + sensor);
    }
    Writer writer(*model, options);
    const std::string xml = writer.Write();
    for (const auto& [geom, unused] : options.geom_classes) {
      if (!writer.used_geom_classes().count(geom)) {
        throw std::runtime_error("--geom-class: no collision geom named " + geom);
      }
    }
    std::ofstream out(options.out_path);
    out << xml;
    if (!out) throw std::runtime_error("cannot write " + options.out_path);
  } catch (const std::exception& e) {
    std::cerr << "urdf_to_mjcf: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

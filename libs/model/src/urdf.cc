// URDF -> Model. The tree structure is checked first on the raw XML (so that errors name the
// culprit even where urdfdom would only log a generic message), then urdfdom parses the file and
// the links are folded into one body per moving joint.
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <locale>
#include <map>
#include <mutex>
#include <sstream>
#include <utility>

#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::model {
namespace {

// Collects urdfdom's console_bridge errors so that a failed parse reports them.
class CapturingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN)
      messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};

const char* Attribute(const TiXmlElement* element, const char* name) {
  const char* value = element ? element->Attribute(name) : nullptr;
  return value ? value : "";
}

std::string Quoted(const std::string& text) { return "'" + text + "'"; }

// True if `text` is a whitespace-separated list of finite numbers (classic locale, as urdfdom).
bool AllFinite(const char* text) {
  std::istringstream stream(text);
  stream.imbue(std::locale::classic());
  std::string token;
  while (stream >> token) {
    std::istringstream number(token);
    number.imbue(std::locale::classic());
    double value = 0.0;
    if (!(number >> value) || !(number >> std::ws).eof() || !std::isfinite(value)) return false;
  }
  return true;
}

// urdfdom turns some unparsable numbers into defaults instead of errors (ixx="nan" gives an
// all-zero inertia, mass="nan" a zero mass), so every number the model reads is checked on the
// raw text: `owner` names the link/joint in the message.
void CheckNumbers(const TiXmlElement* element, const std::string& owner,
                  std::initializer_list<const char*> attributes) {
  if (!element) return;
  for (const char* attribute : attributes) {
    const char* value = element->Attribute(attribute);
    if (value && !AllFinite(value)) {
      throw ModelError(owner + ": <" + element->Value() + " " + attribute + "=\"" + value +
                       "\"> is not a finite number");
    }
  }
}

void CheckNumericAttributes(const TiXmlElement* robot) {
  for (const TiXmlElement* link = robot->FirstChildElement("link"); link;
       link = link->NextSiblingElement("link")) {
    const TiXmlElement* inertial = link->FirstChildElement("inertial");
    if (!inertial) continue;
    const std::string owner = "link " + Quoted(Attribute(link, "name"));
    CheckNumbers(inertial->FirstChildElement("origin"), owner, {"xyz", "rpy"});
    CheckNumbers(inertial->FirstChildElement("mass"), owner, {"value"});
    CheckNumbers(inertial->FirstChildElement("inertia"), owner,
                 {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"});
  }
  for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint;
       joint = joint->NextSiblingElement("joint")) {
    const std::string owner = "joint " + Quoted(Attribute(joint, "name"));
    CheckNumbers(joint->FirstChildElement("origin"), owner, {"xyz", "rpy"});
    CheckNumbers(joint->FirstChildElement("axis"), owner, {"xyz"});
    CheckNumbers(joint->FirstChildElement("limit"), owner,
                 {"lower", "upper", "effort", "velocity"});
  }
}

// Structural checks of the link/joint graph: unique names, known parent and child links, at
// most one parent per link, no loop, a single root.
void CheckTreeStructure(const std::string& xml) {
  TiXmlDocument document;
  document.Parse(xml.c_str());
  if (document.Error()) {
    throw ModelError(std::string("URDF is not valid XML: ") + document.ErrorDesc() + " (line " +
                     std::to_string(document.ErrorRow()) + ")");
  }
  const TiXmlElement* robot = document.FirstChildElement("robot");
  if (!robot) throw ModelError("URDF has no <robot> element");
  std::map<std::string, int> links;
  for (const TiXmlElement* link = robot->FirstChildElement("link"); link;
       link = link->NextSiblingElement("link")) {
    const std::string name = Attribute(link, "name");
    if (name.empty()) throw ModelError("a <link> has no name");
    if (!links.emplace(name, 0).second) throw ModelError("link '" + name + "' is defined twice");
  }
  std::map<std::string, std::string> parent_of;        // child link -> parent link
  std::map<std::string, std::string> parent_joint_of;  // child link -> joint
  std::map<std::string, int> joint_names;
  for (const TiXmlElement* joint = robot->FirstChildElement("joint"); joint;
       joint = joint->NextSiblingElement("joint")) {
    const std::string name = Attribute(joint, "name");
    if (name.empty()) throw ModelError("a <joint> has no name");
    if (!joint_names.emplace(name, 0).second) {
      throw ModelError("joint '" + name + "' is defined twice");
    }
    const std::string parent = Attribute(joint->FirstChildElement("parent"), "link");
    const std::string child = Attribute(joint->FirstChildElement("child"), "link");
    if (!links.count(parent)) {
      throw ModelError("joint '" + name + "' has unknown parent link '" + parent + "'");
    }
    if (!links.count(child)) {
      throw ModelError("joint '" + name + "' has unknown child link '" + child + "'");
    }
    if (parent == child) {
      throw ModelError("joint '" + name + "' connects link '" + child + "' to itself (loop)");
    }
    if (parent_of.count(child)) {
      throw ModelError("link '" + child + "' has two parent joints '" + parent_joint_of[child] +
                       "' and '" + name + "': kinematic loops are not supported");
    }
    parent_of[child] = parent;
    parent_joint_of[child] = name;
  }
  // With one parent per link, a loop is a cycle of parent pointers that never reaches a root.
  for (const auto& [link, unused] : links) {
    std::string current = link;
    for (size_t steps = 0; parent_of.count(current); ++steps) {
      if (steps > links.size()) {
        throw ModelError("kinematic loop through link '" + link + "' (joint '" +
                         parent_joint_of[link] + "'): a URDF must be a tree");
      }
      current = parent_of[current];
    }
  }
  std::string roots;
  for (const auto& [link, unused] : links) {
    if (!parent_of.count(link)) roots += (roots.empty() ? "'" : ", '") + link + "'";
  }
  if (roots.find(',') != std::string::npos) {
    throw ModelError("URDF has several root links " + roots + ": connect them with joints");
  }
  CheckNumericAttributes(robot);
}

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  out.translation() << pose.position.x, pose.position.y, pose.position.z;
  return out;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d out;
  out << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return out;
}

// Adds `other` (already expressed in the same frame) to `into` (parallel-axis theorem about the
// combined centre of mass). A massless part still adds its rotational inertia (for it the
// parallel-axis term is zero); if both are massless the centre of mass stays where it was.
void MergeInertia(BodyInertia& into, const BodyInertia& other) {
  const double mass = into.mass + other.mass;
  const Eigen::Vector3d com =
      mass > 0.0 ? Eigen::Vector3d((into.mass * into.com + other.mass * other.com) / mass)
                 : into.com;
  auto about_com = [&](const BodyInertia& part) {
    const Eigen::Matrix3d d = Skew(part.com - com);
    return Eigen::Matrix3d(part.rotational - part.mass * d * d);
  };
  into.rotational = about_com(into) + about_com(other);
  into.com = com;
  into.mass = mass;
}

std::string Number(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

// Empty if `inertia` (about the centre of mass) is physically possible: symmetric positive
// semi-definite with principal moments satisfying the triangle inequalities; else the reason.
std::string InertiaProblem(const Eigen::Matrix3d& inertia) {
  if (!inertia.allFinite()) return "a non-finite rotational inertia";
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(inertia);
  const Eigen::Vector3d principal = eigen.eigenvalues();  // increasing
  const double tolerance = 1e-12 * std::max(1.0, principal.maxCoeff());
  if (principal.minCoeff() < -tolerance) {
    return "a physically impossible inertia: not positive semi-definite (principal moments " +
           Number(principal[0]) + ", " + Number(principal[1]) + ", " + Number(principal[2]) + ")";
  }
  if (principal[0] + principal[1] < principal[2] - tolerance) {
    return "a physically impossible inertia: principal moments " + Number(principal[0]) + ", " +
           Number(principal[1]) + ", " + Number(principal[2]) + " violate the triangle inequality";
  }
  return "";
}

// Link inertia expressed in a frame where the link frame sits at `link_in_frame`.
BodyInertia LinkInertia(const urdf::Link& link, const Eigen::Isometry3d& link_in_frame) {
  const urdf::Inertial& inertial = *link.inertial;
  Eigen::Matrix3d in_origin;
  in_origin << inertial.ixx, inertial.ixy, inertial.ixz, inertial.ixy, inertial.iyy, inertial.iyz,
      inertial.ixz, inertial.iyz, inertial.izz;
  // Non-finite text is rejected on the raw XML already (CheckNumericAttributes).
  if (!std::isfinite(inertial.mass)) {
    throw ModelError("link '" + link.name + "': <mass value> is not a finite number");
  }
  if (inertial.mass < 0.0) {
    throw ModelError("link '" + link.name + "' has a negative mass (" + Number(inertial.mass) +
                     ")");
  }
  const std::string problem = InertiaProblem(in_origin);
  if (!problem.empty()) throw ModelError("link '" + link.name + "' has " + problem);
  const Eigen::Isometry3d origin = link_in_frame * ToIsometry(inertial.origin);
  BodyInertia out;
  out.mass = inertial.mass;
  out.com = origin.translation();
  out.rotational = origin.linear() * in_origin * origin.linear().transpose();
  return out;
}

}  // namespace

struct Model::Builder {
  Model model;
  const urdf::ModelInterface& urdf_model;

  explicit Builder(const urdf::ModelInterface& source) : urdf_model(source) {
    model.name_ = source.getName();
  }

  // `body` is the body the link belongs to (-1: base), `link_in_body` its placement there.
  void AddLink(const urdf::Link& link, int body, const Eigen::Isometry3d& link_in_body) {
    model.frames_.push_back(Frame{link.name, body, link_in_body});
    if (link.inertial) {
      const BodyInertia inertia = LinkInertia(link, link_in_body);
      if (body < 0) {
        model.base_mass_ += inertia.mass;
        model.base_first_moment_ += inertia.mass * inertia.com;
      } else {
        MergeInertia(model.inertias_[body], inertia);
      }
    }
    for (const auto& child : link.child_links) {
      const urdf::Joint& joint = *child->parent_joint;
      const Eigen::Isometry3d joint_in_body =
          link_in_body * ToIsometry(joint.parent_to_joint_origin_transform);
      if (joint.type == urdf::Joint::FIXED) {
        AddLink(*child, body, joint_in_body);
        continue;
      }
      const int child_body = AddJoint(joint, *child, body, joint_in_body);
      AddLink(*child, child_body, Eigen::Isometry3d::Identity());
    }
  }

  int AddJoint(const urdf::Joint& source, const urdf::Link& child, int parent_body,
               const Eigen::Isometry3d& placement) {
    Joint joint;
    joint.name = source.name;
    joint.parent = parent_body;
    joint.placement = placement;
    joint.link = child.name;
    switch (source.type) {
      case urdf::Joint::REVOLUTE:
        joint.type = JointType::kRevolute;
        break;
      case urdf::Joint::CONTINUOUS:
        joint.type = JointType::kContinuous;
        break;
      case urdf::Joint::PRISMATIC:
        joint.type = JointType::kPrismatic;
        break;
      default:
        throw ModelError("joint '" + source.name +
                         "' has an unsupported type (floating/planar): model a mobile base as "
                         "prismatic x, prismatic y and a continuous yaw joint");
    }
    joint.axis << source.axis.x, source.axis.y, source.axis.z;
    if (!(joint.axis.norm() > 1e-9)) {
      throw ModelError("joint '" + source.name + "' has a zero axis");
    }
    joint.axis.normalize();
    if (source.limits) {
      if (joint.type != JointType::kContinuous) {
        joint.limits.lower = source.limits->lower;
        joint.limits.upper = source.limits->upper;
        if (joint.limits.lower > joint.limits.upper) {
          throw ModelError("joint '" + source.name + "' has lower limit > upper limit");
        }
      }
      // A given velocity or effort limit must be a usable bound: 0 or negative is an error, not
      // "unlimited" (only a continuous joint without <limit> is unlimited).
      for (const auto& [what, value] :
           {std::pair<const char*, double>{"velocity", source.limits->velocity},
            {"effort", source.limits->effort}}) {
        if (!(value > 0.0) || !std::isfinite(value)) {
          throw ModelError("joint '" + source.name + "' has <limit " + what + "=\"" +
                           Number(value) +
                           "\">: velocity and effort limits must be finite and > 0");
        }
      }
      joint.limits.velocity = source.limits->velocity;
      joint.limits.effort = source.limits->effort;
    }
    if (!child.inertial) {
      throw ModelError("link '" + child.name + "' (moved by joint '" + source.name +
                       "') has no <inertial>: a moving link needs mass and inertia");
    }
    model.joints_.push_back(joint);
    model.inertias_.push_back(BodyInertia{});
    return model.nq() - 1;
  }

  // Per body (moving link plus its fixed children): positive mass and a physically possible
  // rotational inertia about the body's centre of mass.
  void CheckBodies() const {
    for (int i = 0; i < model.nq(); ++i) {
      const BodyInertia& inertia = model.inertias_[i];
      const std::string body =
          "link '" + model.joints_[i].link + "' (moved by joint '" + model.joints_[i].name + "')";
      if (!(inertia.mass > 0.0)) throw ModelError(body + " has zero mass");
      const std::string problem = InertiaProblem(inertia.rotational);
      if (!problem.empty()) {
        throw ModelError(body + " with its fixed children has " + problem);
      }
    }
  }
};

namespace {

// M must be positive definite for the controller's solves. A body can have zero inertia about
// its joint axis (e.g. a zero rotational inertia with the centre of mass on a revolute axis)
// although every link inertia is valid, so factorise M at a reference configuration (q = 0
// clamped into the position limits) with the tree L^T D L of factorizeMassMatrix and a relative
// pivot tolerance; the failing pivot names the joint.
void CheckMassMatrixAtReference(const Model& model) {
  if (model.nq() == 0) return;
  Data data(model);
  Eigen::VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const JointLimits& limits = model.joints()[i].limits;
    q[i] = std::clamp(0.0, limits.lower, limits.upper);
  }
  Eigen::MatrixXd h = massMatrix(model, data, q);
  const double tolerance = 1e-12 * h.diagonal().cwiseAbs().maxCoeff();
  for (int k = model.nq() - 1; k >= 0; --k) {
    if (!(h(k, k) > tolerance)) {
      const Joint& joint = model.joints()[k];
      std::ostringstream message;
      message << "mass matrix is not positive definite at the reference configuration q = ["
              << q.transpose() << "] (0 clamped into the limits): pivot of joint '" << joint.name
              << "' is " << h(k, k) << " (<= 1e-12 * max diagonal " << tolerance / 1e-12
              << "): the subtree of link '" << joint.link
              << "' has no inertia about/along the joint axis there that its ancestor joints do "
                 "not already move (e.g. centre of mass on a revolute axis with zero rotational "
                 "inertia)";
      throw ModelError(message.str());
    }
    for (int i = model.parent(k); i >= 0; i = model.parent(i)) {
      const double a = h(k, i) / h(k, k);
      for (int j = i; j >= 0; j = model.parent(j)) h(i, j) -= a * h(k, j);
      h(k, i) = a;
    }
  }
}

}  // namespace

Model Model::fromUrdfString(const std::string& xml) {
  CheckTreeStructure(xml);
  urdf::ModelInterfaceSharedPtr parsed;
  std::string messages;
  {
    // console_bridge's handler is global: serialise concurrent parses.
    static std::mutex mutex;
    std::lock_guard<std::mutex> lock(mutex);
    CapturingOutputHandler handler;
    console_bridge::useOutputHandler(&handler);
    parsed = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
    messages = handler.messages;
  }
  if (!parsed || !parsed->getRoot()) {
    throw ModelError("urdfdom rejected the URDF: " + (messages.empty() ? "no message" : messages));
  }
  Builder builder(*parsed);
  builder.AddLink(*parsed->getRoot(), -1, Eigen::Isometry3d::Identity());
  builder.CheckBodies();
  CheckMassMatrixAtReference(builder.model);
  return std::move(builder.model);
}

Model Model::fromUrdfFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw ModelError("cannot open URDF file '" + path + "'");
  std::ostringstream text;
  text << file.rdbuf();
  try {
    return fromUrdfString(text.str());
  } catch (const ModelError& e) {
    throw ModelError(path + ": " + e.what());
  }
}

}  // namespace jolt::model

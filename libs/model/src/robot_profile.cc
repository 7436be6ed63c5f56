#include "jolt/model/robot_profile.h"

#include <stdexcept>

#include "jolt/model/model.h"

namespace jolt::model {
namespace {

void checkPerJoint(const std::optional<Eigen::VectorXd>& values, const char* field, int nv,
                   const std::string& robot) {
  if (!values || values->size() == nv) return;
  throw std::invalid_argument("robot '" + robot + "': " + field + " has " +
                              std::to_string(values->size()) + " values, the model has " +
                              std::to_string(nv) + " joints");
}

void checkFrames(const std::vector<CapsuleSpec>& capsules, const char* field, const Model& model,
                 const std::string& robot) {
  for (const CapsuleSpec& capsule : capsules) {
    try {
      model.frameId(capsule.frame);
    } catch (const std::out_of_range&) {
      throw std::invalid_argument("robot '" + robot + "': " + field + " capsule '" + capsule.name +
                                  "' names no frame of the model: '" + capsule.frame + "'");
    }
  }
}

}  // namespace

void RobotProfile::validate(const Model& model) const {
  const int nv = model.nv();
  checkPerJoint(acceleration_limits, "acceleration_limits", nv, name);
  checkPerJoint(torque_rate_limits, "torque_rate_limits", nv, name);
  checkPerJoint(velocity_limits, "velocity_limits", nv, name);
  checkPerJoint(effort_limits, "effort_limits", nv, name);
  checkPerJoint(home_q, "home_q", nv, name);
  checkFrames(capsules, "capsules", model, name);
  checkFrames(fixed_capsules, "fixed_capsules", model, name);
  for (const auto& [group, unused] : joint_groups) jointGroup(model, group);
  if (!velocity_servo) return;
  if (velocity_servo->acceleration_limits.size() != velocity_servo->joints.size()) {
    throw std::invalid_argument("robot '" + name + "': velocity_servo has " +
                                std::to_string(velocity_servo->joints.size()) + " joints and " +
                                std::to_string(velocity_servo->acceleration_limits.size()) +
                                " acceleration_limits");
  }
  for (const std::string& joint : velocity_servo->joints) {
    try {
      model.jointId(joint);
    } catch (const std::out_of_range&) {
      throw std::invalid_argument("robot '" + name + "': velocity_servo names no joint of the " +
                                  "model: '" + joint + "'");
    }
  }
}

std::vector<int> RobotProfile::jointGroup(const Model& model, const std::string& group) const {
  std::string prefix;
  std::string known;
  for (const auto& [candidate, candidate_prefix] : joint_groups) {
    if (group == candidate || group == candidate_prefix) prefix = candidate_prefix;
    known += (known.empty() ? "" : ", ") + candidate + " (" + candidate_prefix + ")";
  }
  if (prefix.empty()) {
    throw std::invalid_argument("robot '" + name + "': no joint group '" + group + "' (groups: " +
                                (known.empty() ? std::string("none") : known) + ")");
  }
  std::vector<int> joints;
  for (int i = 0; i < model.nv(); ++i) {
    if (model.joints()[i].name.rfind(prefix, 0) == 0) joints.push_back(i);
  }
  if (joints.empty()) {
    throw std::invalid_argument("robot '" + name + "': joint group '" + group + "' (prefix '" +
                                prefix + "') matches no joint of the model");
  }
  return joints;
}

}  // namespace jolt::model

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

}  // namespace jolt::model

#include "jolt/wholebody/null_space_potentials.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace jolt::wholebody {
namespace {

constexpr int kFrameRows = 6;
constexpr int kPotentialRows = 1;  // a scalar potential's task: its gradient row
constexpr int kPositionRows = 3, kPoseRows = 6;
// Below this |grad V_s| the safety level has no direction to project out (see the header).
constexpr double kInactiveGradient = 1e-12;

// model.frameId / jointId, the error naming `key` (they throw for an unknown name).
template <typename Lookup>
int idOf(Lookup lookup, const std::string& key) {
  try {
    const int id = lookup();
    if (id < 0) throw std::invalid_argument("not in the model");
    return id;
  } catch (const std::exception& error) {
    throw std::invalid_argument(key + ": " + error.what());
  }
}

std::vector<int> mainFrames(const model::Model& model, const NullSpacePotentialsConfig& config) {
  std::vector<int> frames;
  for (std::size_t i = 0; i < config.main_frames.size(); ++i) {
    frames.push_back(idOf([&] { return model.frameId(config.main_frames[i]); },
                          "null_space.main_frames[" + std::to_string(i) + "]"));
  }
  return frames;
}

std::unique_ptr<control::ManipulabilityTask> manipulabilityTask(
    const model::Model& model, const std::vector<int>& upper_joints,
    const ManipulabilityPotentialConfig& config) {
  if (config.gain == 0.0) return nullptr;
  const int frame =
      idOf([&] { return model.frameId(config.frame); }, "null_space.manipulability.frame");
  std::vector<bool> columns(model.nv(), false);
  if (config.joints.empty()) {
    for (int joint : upper_joints) columns[joint] = true;
  } else {
    for (std::size_t i = 0; i < config.joints.size(); ++i) {
      columns[idOf([&] { return model.jointId(config.joints[i]); },
                   "null_space.manipulability.joints[" + std::to_string(i) + "]")] = true;
    }
  }
  const int rows = config.rows == "pose" ? kPoseRows : kPositionRows;
  return std::make_unique<control::ManipulabilityTask>("null_space.manipulability", model, frame,
                                                       rows, std::move(columns));
}

// The robot's capsule pairs as distance rows within the potential's margin (the self_collision
// kind's geometry; its CBF gains are not used here).
std::unique_ptr<control::SelfCollisionAvoidance> collisionPairs(
    const model::Model& model, const CollisionPotentialConfig& config,
    const model::RobotProfile* robot) {
  if (config.gain == 0.0) return nullptr;
  if (!robot || robot->capsules.empty() || robot->self_collision_pairs.empty()) {
    throw std::invalid_argument(
        "null_space.collision: the robot profile has no capsules or self_collision_pairs");
  }
  if (!(config.margin > 0.0)) {
    throw std::invalid_argument("null_space.collision.margin must be > 0 with a gain");
  }
  std::vector<control::RobotCapsule> capsules =
      control::robotCapsules(model, robot->capsules, "robot.capsules");
  for (control::RobotCapsule& capsule :
       control::robotCapsules(model, robot->fixed_capsules, "robot.fixed_capsules")) {
    capsules.push_back(std::move(capsule));
  }
  control::CollisionGains gains;
  gains.influence = config.margin;
  gains.safety = 0.0;
  return std::make_unique<control::SelfCollisionAvoidance>(model, std::move(capsules), gains,
                                                           robot->self_collision_pairs);
}

}  // namespace

NullSpacePotentials::NullSpacePotentials(const model::Model& model, std::vector<int> upper_joints,
                                         const NullSpacePotentialsConfig& config,
                                         const model::RobotProfile* robot)
    : model_(&model),
      upper_joints_(std::move(upper_joints)),
      config_(config),
      main_frames_(mainFrames(model, config)),
      collision_(collisionPairs(model, config.collision, robot)),
      manipulability_task_(manipulabilityTask(model, upper_joints_, config.manipulability)),
      data_(model),
      with_safety_(
          static_cast<int>(upper_joints_.size()),
          {kFrameRows * static_cast<int>(main_frames_.size()), kPotentialRows, kPotentialRows},
          config.metric),
      without_safety_(static_cast<int>(upper_joints_.size()),
                      {kFrameRows * static_cast<int>(main_frames_.size()), kPotentialRows},
                      config.metric) {
  if (main_frames_.empty()) throw std::invalid_argument("null_space.main_frames: empty");
  const int n = model.nv();
  const int m = static_cast<int>(upper_joints_.size());
  for (int joint : upper_joints_) {
    if (joint < 0 || joint >= n) throw std::invalid_argument("null_space: bad upper-body joint");
  }
  context_.model = &model;
  context_.data = &data_;
  context_.contact_torque_map.setZero(n, 0);
  q_min_ = model.lowerPositionLimits();
  q_max_ = model.upperPositionLimits();
  frame_jacobian_.setZero(kFrameRows, n);
  main_jacobian_.setZero(kFrameRows * static_cast<int>(main_frames_.size()), m);
  upper_mass_.setZero(m, m);
  potential_row_.setZero(kPotentialRows, m);
  if (collision_) {
    collision_rows_.setZero(collision_->numRows(), n);
    collision_lower_.setZero(collision_->numRows());
    collision_upper_.setZero(collision_->numRows());
    collision_bounds_.reset(n);
  }
  safety_ = performance_ = torque_ = gradient_ = Eigen::VectorXd::Zero(n);
  torques_with_.assign(3, Eigen::VectorXd::Zero(m));
  torques_without_.assign(2, Eigen::VectorXd::Zero(m));
  combined_ = Eigen::VectorXd::Zero(m);
}

NullSpacePotentials::~NullSpacePotentials() = default;

void NullSpacePotentials::jointLimitTorque(const Eigen::Ref<const Eigen::VectorXd>& q) {
  const JointLimitPotentialConfig& limits = config_.joint_limits;
  if (limits.gain == 0.0) return;
  for (int joint : upper_joints_) {
    // (gap to the limit, direction away from it): -dV/dq pushes off the lower and upper limit.
    const std::pair<double, double> sides[] = {{q[joint] - q_min_[joint], 1.0},
                                               {q_max_[joint] - q[joint], -1.0}};
    for (const auto& [gap, away] : sides) {
      const double penetration = limits.margin - gap;
      if (penetration <= 0.0) continue;
      safety_potential_ += 0.5 * limits.gain * penetration * penetration;
      safety_[joint] += away * limits.gain * penetration;
    }
  }
}

void NullSpacePotentials::collisionTorque() {
  const CollisionPotentialConfig& potential = config_.collision;
  if (potential.gain == 0.0 || !collision_) return;
  collision_rows_.setZero();
  collision_lower_.setConstant(-std::numeric_limits<double>::infinity());
  collision_upper_.setConstant(std::numeric_limits<double>::infinity());
  collision_->update(context_, collision_rows_, collision_lower_, collision_upper_,
                     collision_bounds_);
  for (int pair = 0; pair < collision_->numRows(); ++pair) {
    const double penetration = potential.margin - collision_->pairDistance(pair);
    // grad d^T = n^T (J_pa - J_pb): +grad d moves the pair apart.
    if (penetration <= 0.0) continue;
    safety_potential_ += 0.5 * potential.gain * penetration * penetration;
    safety_.noalias() += potential.gain * penetration * collision_rows_.row(pair).transpose();
  }
}

void NullSpacePotentials::gatherUpper(const Eigen::VectorXd& full, Eigen::VectorXd* upper) const {
  for (int i = 0; i < static_cast<int>(upper_joints_.size()); ++i) {
    (*upper)[i] = full[upper_joints_[i]];
  }
}

const Eigen::VectorXd& NullSpacePotentials::compute(const Eigen::Ref<const Eigen::VectorXd>& q,
                                                    const Eigen::Ref<const Eigen::VectorXd>& qd) {
  const model::Model& model = *model_;
  model::update(model, data_, q, qd);
  const int m = static_cast<int>(upper_joints_.size());
  // Level 1: the main task's Jacobian on the upper body.
  for (std::size_t f = 0; f < main_frames_.size(); ++f) {
    model::frameJacobian(model, data_, main_frames_[f], frame_jacobian_);
    for (int i = 0; i < m; ++i) {
      main_jacobian_.block<kFrameRows, 1>(kFrameRows * static_cast<int>(f), i) =
          frame_jacobian_.col(upper_joints_[i]);
    }
  }
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < m; ++c)
      upper_mass_(r, c) = data_.mass_matrix(upper_joints_[r], upper_joints_[c]);
  }
  // Level 2: the safety potentials; level 3: the performance one.
  safety_.setZero();
  safety_potential_ = 0.0;
  jointLimitTorque(q);
  collisionTorque();
  performance_.setZero();
  manipulability_ = 0.0;
  if (manipulability_task_) {
    manipulability_ = manipulability_task_->evaluate(model, data_, gradient_);
    performance_ = config_.manipulability.gain * gradient_;
  }
  safety_active_ = safety_.norm() > kInactiveGradient;
  NullSpaceHierarchy& hierarchy = safety_active_ ? with_safety_ : without_safety_;
  std::vector<Eigen::VectorXd>& torques = safety_active_ ? torques_with_ : torques_without_;
  hierarchy.setJacobian(0, main_jacobian_);
  torques[0].setZero();
  int level = 1;
  if (safety_active_) {
    gatherUpper(safety_, &torques[level]);
    // J_2 = grad V_s^T = -tau_safety^T.
    potential_row_.row(0) = -torques[level].transpose();
    hierarchy.setJacobian(level, potential_row_);
    ++level;
  }
  gatherUpper(performance_, &torques[level]);
  // The last level's Jacobian projects nothing out; set for completeness.
  potential_row_.row(0) = torques[level].transpose();
  hierarchy.setJacobian(level, potential_row_);
  hierarchy.compute(upper_mass_);
  hierarchy.combine(torques, &combined_);
  torque_.setZero();
  for (int i = 0; i < m; ++i) torque_[upper_joints_[i]] = combined_[i];
  return torque_;
}

}  // namespace jolt::wholebody

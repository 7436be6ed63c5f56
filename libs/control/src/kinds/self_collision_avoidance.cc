#include "jolt/control/kinds/self_collision_avoidance.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "distance_rows.h"
#include "jolt/control/kind.h"
#include "jolt/model/algorithms.h"

namespace jolt::control {

using distance_rows::pointNormalRow;
using distance_rows::validateCollisionSettings;

SelfCollisionAvoidance::SelfCollisionAvoidance(
    const model::Model& model, std::vector<RobotCapsule> capsules, CollisionGains gains,
    const std::vector<std::pair<std::string, std::string>>& pairs)
    : Constraint(kType), capsules_(std::move(capsules)), gains_(gains) {
  validateCollisionSettings(model, capsules_, gains_, "self_collision");
  const int num_capsules = static_cast<int>(capsules_.size());
  auto index = [&](const std::string& name, const std::string& what) {
    int found = -1;
    for (int c = 0; c < num_capsules; ++c) {
      if (capsules_[c].name != name) continue;
      if (found >= 0)
        throw std::invalid_argument(what + ": capsule name '" + name + "' is ambiguous");
      found = c;
    }
    if (found < 0) throw std::invalid_argument(what + ": unknown capsule '" + name + "'");
    return found;
  };
  for (const auto& [first, second] : pairs) {
    const std::string what = "self_collision pair [" + first + ", " + second + "]";
    const Pair pair{index(first, what), index(second, what)};
    if (capsules_[pair.a].frame == capsules_[pair.b].frame) {
      throw std::invalid_argument(what + ": both capsules are on the same frame");
    }
    for (const Pair& other : pairs_) {
      if ((other.a == pair.a && other.b == pair.b) || (other.a == pair.b && other.b == pair.a)) {
        throw std::invalid_argument(what + ": listed twice");
      }
    }
    pairs_.push_back(pair);
    row_names_.push_back("self_collision[" + first + "-" + second + "]");
  }
  frame_slot_.assign(num_capsules, -1);
  for (int c = 0; c < num_capsules; ++c) {
    for (int s = 0; s < static_cast<int>(frames_.size()); ++s) {
      if (frames_[s].frame == capsules_[c].frame) frame_slot_[c] = s;
    }
    if (frame_slot_[c] < 0) {
      frame_slot_[c] = static_cast<int>(frames_.size());
      FrameState state;
      state.frame = capsules_[c].frame;
      state.jacobian.setZero(6, model.nv());
      frames_.push_back(std::move(state));
    }
  }
  world_.resize(num_capsules);
  placed_.assign(num_capsules, 0);
  row_b_.setZero(model.nv());
  pair_distance_.assign(pairs_.size(), kInfinity);
}

collision::Capsule SelfCollisionAvoidance::worldCapsule(const model::Model& model,
                                                        const model::Data& data, int index) const {
  const RobotCapsule& capsule = capsules_[index];
  const Eigen::Isometry3d pose = model::framePose(model, data, capsule.frame);
  return {pose * capsule.a, pose * capsule.b, capsule.radius};
}

SelfCollisionAvoidance::FrameState& SelfCollisionAvoidance::posed(const model::Model& model,
                                                                  const model::Data& data,
                                                                  int capsule) {
  FrameState& state = frames_[frame_slot_[capsule]];
  if (!state.posed) {
    state.pose = model::framePose(model, data, state.frame);
    state.posed = true;
  }
  return state;
}

void SelfCollisionAvoidance::differentiate(const model::Model& model, const model::Data& data,
                                           FrameState& state) {
  if (state.differentiated) return;
  model::frameJacobian(model, data, state.frame, state.jacobian);
  state.velocity = state.jacobian * data.qd;
  state.bias = model::frameJdotQd(model, data, state.frame);
  state.differentiated = true;
}

void SelfCollisionAvoidance::update(const ControlContext& context, Eigen::Ref<Eigen::MatrixXd> A,
                                    Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd>,
                                    BoundSet&) {
  const model::Model& model = *context.model;
  const model::Data& data = *context.data;
  const int nv = context.nv();
  minimum_distance_ = kInfinity;
  for (FrameState& state : frames_) state.posed = state.differentiated = false;
  std::fill(placed_.begin(), placed_.end(), 0);
  for (int row = 0; row < static_cast<int>(pairs_.size()); ++row) {
    const Pair& pair = pairs_[row];
    for (const int c : {pair.a, pair.b}) {
      if (placed_[c]) continue;
      const Eigen::Isometry3d& pose = posed(model, data, c).pose;
      world_[c] = {pose * capsules_[c].a, pose * capsules_[c].b, capsules_[c].radius};
      placed_[c] = 1;
    }
    // a plays the robot, b the obstacle: n points from b to a, d_dot = n^T (v_pa - v_pb).
    const collision::DistanceResult result =
        collision::distance(world_[pair.a], world_[pair.b], gains_.influence);
    pair_distance_[row] = result.within_influence ? result.distance : kInfinity;
    if (!result.within_influence) continue;
    minimum_distance_ = std::min(minimum_distance_, result.distance);
    FrameState& frame_a = frames_[frame_slot_[pair.a]];
    FrameState& frame_b = frames_[frame_slot_[pair.b]];
    differentiate(model, data, frame_a);
    differentiate(model, data, frame_b);
    const Eigen::Vector3d& n = result.normal;
    double bias_a = 0.0, bias_b = 0.0;
    pointNormalRow(frame_a.jacobian, frame_a.velocity, frame_a.bias,
                   result.robot_point - frame_a.pose.translation(), n, A.row(row).head(nv),
                   &bias_a);
    // The row of b is subtracted: J_rel = n^T (J_pa - J_pb) (seed 000 §2 eq. (25)).
    pointNormalRow(frame_b.jacobian, frame_b.velocity, frame_b.bias,
                   result.obstacle_point - frame_b.pose.translation(), n, row_b_, &bias_b);
    A.row(row).head(nv) -= row_b_;
    const double distance_rate = A.row(row).head(nv).dot(data.qd);
    lower[row] = -(bias_a - bias_b) - gains_.gain_velocity * distance_rate -
                 gains_.gain_distance * (result.distance - gains_.safety);
  }
}

namespace {
std::vector<std::unique_ptr<Constraint>> buildSelfCollisionAvoidance(
    const SelfCollisionAvoidanceConfig& config, const KindBuildContext& context) {
  const model::Model& model = *context.model;
  // The robot's link capsules, then this entry's own (e.g. the fixed base).
  std::vector<RobotCapsule> capsules =
      robotCapsules(model, context.robot->capsules, "robot.capsules");
  for (RobotCapsule& capsule : config.capsules ? robotCapsules(model, *config.capsules, "capsules")
                                               : robotCapsules(model, context.robot->fixed_capsules,
                                                               "robot.fixed_capsules")) {
    capsules.push_back(std::move(capsule));
  }
  if (!config.pairs && context.robot->self_collision_pairs.empty()) {
    throw std::invalid_argument("missing required key 'pairs' (the robot profile lists none)");
  }
  return single(std::make_unique<SelfCollisionAvoidance>(
      model, std::move(capsules), config.gains.gains(),
      config.pairs ? *config.pairs : context.robot->self_collision_pairs));
}
}  // namespace

JOLT_REGISTER_CONSTRAINT_KIND(SelfCollisionAvoidance::kType, SelfCollisionAvoidanceConfig,
                              buildSelfCollisionAvoidance);

}  // namespace jolt::control

// Per joint group impact detection on the momentum observer's residual (issue 18: the dual-arm
// grab's per-arm impact times, what ReferenceSpreading needs to tell the first impact of a
// nominally simultaneous event from the last; seed 000 section 5.2).
//
// Problem. MomentumObserver (momentum_observer.h) gives r ~ tau_ext, low-passed at K: one
// residual for the whole robot. With several arms, "an impact happened" is not enough: the
// interim mode lasts from the first arm's impact to the last one's. Group g (a set of joints,
// e.g. RobotProfile::jointGroup(model, "left_arm")) is detected at the first update with
//   ||r_g||_2 > threshold_g,          r_g = the residual's entries of g's joints,
// and stays detected until reset() (an impact, once seen, has happened).
// Why per group works: for arms that are separate chains on a fixed base (the dual Panda: one
// tree whose root is the world) M is block diagonal by arm, so r_g low-passes the external
// torque on g's own joints only (J_g^T f_g): a contact on the other arm does not leak in. For
// arms sharing a moving base (the mobile YuMi) the base's joints couple them; choose the groups
// without the base joints there.
//
// Units: residual [Nm or N], thresholds likewise, times [s]. No allocation in update().
#pragma once

#include <Eigen/Core>
#include <bitset>
#include <string>
#include <vector>

namespace jolt::control {

struct ImpactGroup {
  std::string name;         // e.g. "left_arm"
  std::vector<int> joints;  // velocity indices of the residual
  double threshold = 0.0;   // on ||r_g||_2, > 0
};

class GroupImpactDetector {
 public:
  static constexpr int kMaxGroups = 16;
  using Detected = std::bitset<kMaxGroups>;

  // `nv`: the residual's size. std::invalid_argument naming the group on an empty group, a
  // joint outside [0, nv), a joint in two groups, a threshold <= 0 or more than kMaxGroups.
  GroupImpactDetector(std::vector<ImpactGroup> groups, int nv);

  void reset();
  // One residual sample at time t; returns the groups detected so far.
  const Detected& update(double t, const Eigen::Ref<const Eigen::VectorXd>& residual);

  const Detected& detected() const { return detected_; }
  int numGroups() const { return static_cast<int>(groups_.size()); }
  const ImpactGroup& group(int g) const { return groups_[g]; }
  // Time of group g's detection (NaN before it).
  double detectionTime(int g) const { return detection_time_[g]; }
  // ||r_g|| at the last update.
  double residualNorm(int g) const { return norm_[g]; }

 private:
  std::vector<ImpactGroup> groups_;
  int nv_;
  Detected detected_;
  std::vector<double> detection_time_, norm_;
};

}  // namespace jolt::control

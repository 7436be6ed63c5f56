// Detects new contacts between body pairs and records their impulsive phase (ground truth).
#pragma once

#include <map>
#include <utility>
#include <vector>

#include "jolt/sim/types.h"

namespace jolt::sim {

struct ImpactOptions {
  // A new contact approaching slower than this is a touch, not an impact [m/s].
  double min_normal_velocity = 0.01;
  // The phase ends when the pair is no longer approaching (normal velocity above -tolerance)
  // and the normal velocity stopped rising (restitution done), or when the pair separates, or
  // after max_duration.
  double velocity_tolerance = 1e-3;  // [m/s]
  double max_duration = 0.1;         // [s]
};

// One sample of a body pair in contact, summed over its contact points.
struct PairSample {
  int body1 = -1, body2 = -1;  // body1 < body2 as MuJoCo ordered the first contact point
  std::array<double, 3> position{}, normal{};  // first contact point
  std::array<double, 3> force{};               // total force body1 exerts on body2 [N]
  double normal_force = 0;                     // along `normal` [N]
  double normal_velocity = 0;                  // body2 relative to body1 along normal [m/s]
};

class ImpactTracker {
 public:
  explicit ImpactTracker(ImpactOptions options = {}) : options_(options) {}

  // Pairs present now are treated as established (no impact), e.g. the box resting on the table.
  void resetWith(const std::vector<PairSample>& pairs);
  // Feeds one sample; returns the impacts whose phase ended. `names` maps body ids to names;
  // `joint_load` is this sample's tau_requested + tau_contact of the robot joints, accumulated
  // into the record's carried_torque_average/peak for pairs where is_robot_body holds for
  // exactly one body (indexed by body id; empty: no loads recorded).
  std::vector<ImpactRecord> update(int64_t utime, double dt, const std::vector<PairSample>& pairs,
                                   const std::vector<double>& robot_qd,
                                   const std::vector<std::string>& names,
                                   const std::vector<double>& joint_load = {},
                                   const std::vector<bool>& is_robot_body = {});

 private:
  struct Phase {
    ImpactRecord record;
    double previous_normal_velocity = 0;
    bool is_impact = false;  // false: a slow touch, tracked only to know the pair is in contact
    bool done = false;
    bool robot_pair = false;
    std::vector<double> load_impulse;  // integral of joint_load over the phase [N m s]
  };
  ImpactOptions options_;
  std::map<std::pair<int, int>, Phase> active_;
};

}  // namespace jolt::sim

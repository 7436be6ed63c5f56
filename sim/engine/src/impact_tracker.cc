#include "jolt/sim/impact_tracker.h"

#include <algorithm>
#include <set>

namespace jolt::sim {

void ImpactTracker::resetWith(const std::vector<PairSample>& pairs) {
  active_.clear();
  for (const PairSample& pair : pairs) {
    Phase& phase = active_[{pair.body1, pair.body2}];
    phase.done = true;
    phase.previous_normal_velocity = pair.normal_velocity;
  }
}

std::vector<ImpactRecord> ImpactTracker::update(int64_t utime, double dt,
                                                const std::vector<PairSample>& pairs,
                                                const std::vector<double>& robot_qd,
                                                const std::vector<std::string>& names) {
  std::vector<ImpactRecord> finished;
  std::set<std::pair<int, int>> present;
  for (const PairSample& pair : pairs) {
    const std::pair<int, int> key{pair.body1, pair.body2};
    present.insert(key);
    auto it = active_.find(key);
    if (it == active_.end()) {
      Phase phase;
      phase.is_impact = pair.normal_velocity < -options_.min_normal_velocity;
      phase.done = !phase.is_impact;
      ImpactRecord& record = phase.record;
      record.body1 = names.at(pair.body1);
      record.body2 = names.at(pair.body2);
      record.utime_start = utime;
      record.position = pair.position;
      record.normal = pair.normal;
      record.normal_velocity_before = pair.normal_velocity;
      record.joint_velocity_before = robot_qd;
      phase.previous_normal_velocity = pair.normal_velocity;
      it = active_.emplace(key, std::move(phase)).first;
    }
    Phase& phase = it->second;
    if (!phase.done) {
      ImpactRecord& record = phase.record;
      // A sample's velocity is the one before its force acts over the next step: test the end
      // of the phase first, so the impulse holds only the forces of the phase.
      const double velocity = pair.normal_velocity;
      const bool not_approaching = velocity >= -options_.velocity_tolerance;
      const bool stopped_rising =
          velocity - phase.previous_normal_velocity <= options_.velocity_tolerance;
      const bool too_long = (utime - record.utime_start) * 1e-6 >= options_.max_duration;
      if ((not_approaching && stopped_rising && utime > record.utime_start) || too_long) {
        record.utime_end = utime;
        record.normal_velocity_after = velocity;
        record.joint_velocity_after = robot_qd;
        finished.push_back(record);
        phase.done = true;
      } else {
        for (int k = 0; k < 3; ++k) record.impulse[k] += pair.force[k] * dt;
        record.impulse_normal += pair.normal_force * dt;
        record.peak_force = std::max(record.peak_force, pair.normal_force);
      }
    }
    phase.previous_normal_velocity = pair.normal_velocity;
  }
  for (auto it = active_.begin(); it != active_.end();) {
    if (present.count(it->first)) {
      ++it;
      continue;
    }
    Phase& phase = it->second;
    if (!phase.done) {  // separated during the phase (a bounce)
      phase.record.utime_end = utime;
      phase.record.normal_velocity_after = phase.previous_normal_velocity;
      phase.record.joint_velocity_after = robot_qd;
      finished.push_back(phase.record);
    }
    it = active_.erase(it);
  }
  return finished;
}

}  // namespace jolt::sim

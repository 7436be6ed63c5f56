#include "jolt/sim/impact_tracker.h"

#include <algorithm>
#include <cmath>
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
                                                const std::vector<std::string>& names,
                                                const std::vector<double>& joint_load,
                                                const std::vector<bool>& is_robot_body) {
  const auto robot = [&](int body) {
    return body >= 0 && body < static_cast<int>(is_robot_body.size()) && is_robot_body[body];
  };
  // The carried load average over the phase: impulse / (utime_end - utime_start).
  const auto finish_loads = [](Phase& phase) {
    ImpactRecord& record = phase.record;
    if (!phase.robot_pair) return;
    const double duration = (record.utime_end - record.utime_start) * 1e-6;
    record.carried_torque_average.assign(phase.load_impulse.size(), 0.0);
    for (size_t j = 0; j < phase.load_impulse.size() && duration > 0.0; ++j) {
      record.carried_torque_average[j] = phase.load_impulse[j] / duration;
    }
  };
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
      phase.robot_pair = !joint_load.empty() && robot(pair.body1) != robot(pair.body2);
      if (phase.robot_pair) {
        phase.load_impulse.assign(joint_load.size(), 0.0);
        record.carried_torque_peak.assign(joint_load.size(), 0.0);
      }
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
        finish_loads(phase);
        finished.push_back(record);
        phase.done = true;
      } else {
        for (int k = 0; k < 3; ++k) record.impulse[k] += pair.force[k] * dt;
        record.impulse_normal += pair.normal_force * dt;
        record.peak_force = std::max(record.peak_force, pair.normal_force);
        if (phase.robot_pair) {
          for (size_t j = 0; j < phase.load_impulse.size() && j < joint_load.size(); ++j) {
            phase.load_impulse[j] += joint_load[j] * dt;
            record.carried_torque_peak[j] =
                std::max(record.carried_torque_peak[j], std::abs(joint_load[j]));
          }
        }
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
      finish_loads(phase);
      finished.push_back(phase.record);
    }
    it = active_.erase(it);
  }
  return finished;
}

}  // namespace jolt::sim

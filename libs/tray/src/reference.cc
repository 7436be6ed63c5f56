#include "jolt/tray/reference.h"

#include <algorithm>
#include <stdexcept>

namespace jolt::tray {

QuinticLine::QuinticLine(const Eigen::Vector3d& start, const Eigen::Vector3d& end,
                         const Eigen::Quaterniond& orientation, double start_time, double duration)
    : start_(start),
      end_(end),
      orientation_(orientation.normalized()),
      start_time_(start_time),
      duration_(duration) {
  if (!(duration > 0.0)) {
    throw std::invalid_argument("QuinticLine: duration " + std::to_string(duration) +
                                " must be > 0");
  }
}

ObjectSample QuinticLine::sample(double t) const {
  const double s = std::clamp((t - start_time_) / duration_, 0.0, 1.0);
  const double s2 = s * s, s3 = s2 * s;
  // s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its derivative (seed 003 section 4.4).
  const double progress = s3 * (10.0 - 15.0 * s + 6.0 * s2);
  const double rate = 30.0 * s2 * (1.0 - 2.0 * s + s2) / duration_;
  ObjectSample out;
  out.position = start_ + progress * (end_ - start_);
  out.orientation = orientation_;
  out.linear_velocity = rate * (end_ - start_);
  out.angular_velocity.setZero();
  return out;
}

}  // namespace jolt::tray

#include "jolt/control/impact_identifier.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "jolt/control/joint_hold.h"

namespace jolt::control {

namespace {
constexpr double kMicroseconds = 1e-6;  // [s] per utime unit

void requirePositive(double value, const char* name) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("impact identifier: ") + name + " must be > 0, got " +
                                std::to_string(value));
  }
}
}  // namespace

ImpactIdentifier::ImpactIdentifier(const model::Model& model, const Eigen::VectorXd& gain,
                                   ImpactIdentifierSettings settings)
    : model_(model), data_(model), gain_(gain), settings_(settings) {
  requireFiniteVector(gain_, model.nv(), "impact identifier gain");
  if (!(gain_.array() > 0.0).all()) {
    throw std::invalid_argument("impact identifier: gain must be > 0 per joint");
  }
  requirePositive(settings_.start_threshold, "start_threshold");
  requirePositive(settings_.min_normal_speed, "min_normal_speed");
  requirePositive(settings_.velocity_tolerance, "velocity_tolerance");
  requirePositive(settings_.max_duration, "max_duration");
  const int nv = model.nv();
  q_.setZero(nv, kHistory);
  qd_.setZero(nv, kHistory);
  external_.setZero(nv, kHistory);
  previous_residual_.setZero(nv);
  result_.generalized_impulse.setZero(nv);
  reset();
}

void ImpactIdentifier::reset() {
  utimes_.setZero();
  external_norm_.setZero();
  head_ = -1;
  count_ = 0;
  has_previous_residual_ = false;
  following_ = false;
}

int ImpactIdentifier::slot(int age) const { return (head_ - age + kHistory) % kHistory; }

ImpactIdentifier::Outcome ImpactIdentifier::update(
    int64_t utime, const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& residual,
    double dt) {
  const int nv = model_.nv();
  requireFiniteVector(q, nv, "impact identifier q");
  requireFiniteVector(qd, nv, "impact identifier qd");
  requireFiniteVector(residual, nv, "impact identifier residual");
  head_ = (head_ + 1) % kHistory;
  count_ = std::min(count_ + 1, kHistory);
  utimes_[head_] = utime;
  q_.col(head_) = q;
  qd_.col(head_) = qd;
  // (1): the external torque over the step that ended at this sample.
  if (has_previous_residual_ && dt > 0.0 && std::isfinite(dt)) {
    external_.col(head_) =
        previous_residual_ + (residual - previous_residual_).cwiseQuotient(gain_ * dt);
  } else {
    external_.col(head_) = residual;
  }
  external_norm_[head_] = external_.col(head_).norm();
  previous_residual_ = residual;
  has_previous_residual_ = true;
  if (!following_) return Outcome::kNone;
  Outcome outcome = Outcome::kNone;
  evaluate(head_, &outcome);
  return outcome;
}

double ImpactIdentifier::normalVelocity(int index) {
  model::forwardKinematics(model_, data_, q_.col(index), qd_.col(index));
  const Eigen::Isometry3d pose = model::framePose(model_, data_, frame_);
  const model::Vector6d twist = model::frameVelocity(model_, data_, frame_);
  const Eigen::Vector3d point_velocity =
      twist.head<3>() + twist.tail<3>().cross(pose.linear() * offset_);
  return normal_.dot(point_velocity);
}

bool ImpactIdentifier::evaluate(int index, Outcome* outcome) {
  const double velocity = normalVelocity(index);
  const int64_t utime = utimes_[index];
  result_.generalized_impulse +=
      kMicroseconds * static_cast<double>(utime - last_evaluated_utime_) * external_.col(index);
  result_.peak_external_torque = std::max(result_.peak_external_torque, external_norm_[index]);
  last_evaluated_utime_ = utime;
  const bool not_approaching = velocity >= -settings_.velocity_tolerance;
  const bool stopped_rising = velocity - previous_normal_velocity_ <= settings_.velocity_tolerance;
  previous_normal_velocity_ = velocity;
  const double duration = kMicroseconds * static_cast<double>(utime - utime_before_);
  if (not_approaching && stopped_rising) {
    // (2); this sample's tau_ext acted over the step that ended here: inside the phase.
    result_.utime_end = utime;
    result_.normal_velocity_after = velocity;
    result_.restitution = -velocity / result_.normal_velocity_before;
    result_.impact_duration = duration;
    following_ = false;
    *outcome = Outcome::kIdentified;
    return true;
  }
  if (duration >= settings_.max_duration) {
    following_ = false;
    *outcome = Outcome::kRejected;
    return true;
  }
  return false;
}

ImpactIdentifier::Outcome ImpactIdentifier::begin(const ExpectedImpact& contact) {
  if (following_ || count_ < 2 || contact.frame < 0 ||
      contact.frame >= static_cast<int>(model_.frames().size())) {
    return Outcome::kRejected;
  }
  // The phase start: the oldest sample of the run above the start threshold ending now.
  int start_age = -1;
  for (int age = 0; age < count_ - 1; ++age) {
    if (!(external_norm_[slot(age)] > settings_.start_threshold)) break;
    start_age = age;
  }
  if (start_age < 0) return Outcome::kRejected;
  frame_ = contact.frame;
  offset_ = contact.offset;
  normal_ = contact.normal.normalized();
  const int before = slot(start_age + 1);
  const double velocity_before = normalVelocity(before);
  if (!(velocity_before < -settings_.min_normal_speed)) return Outcome::kRejected;
  result_.contact = contact.contact;
  utime_before_ = utimes_[before];
  result_.utime_start = utimes_[slot(start_age)];
  result_.utime_end = 0;
  result_.normal_velocity_before = velocity_before;
  result_.normal_velocity_after = velocity_before;
  result_.restitution = 0.0;
  result_.impact_duration = 0.0;
  result_.peak_external_torque = 0.0;
  result_.generalized_impulse.setZero();
  previous_normal_velocity_ = velocity_before;
  last_evaluated_utime_ = utimes_[before];
  following_ = true;
  for (int age = start_age; age >= 0; --age) {
    Outcome outcome = Outcome::kNone;
    if (evaluate(slot(age), &outcome)) return outcome;
  }
  return Outcome::kNone;
}

}  // namespace jolt::control

#include "jolt/control/reference_spreading.h"

#include <cmath>
#include <iterator>
#include <limits>
#include <stdexcept>

namespace jolt::control {
namespace {

constexpr double kNotYet = std::numeric_limits<double>::quiet_NaN();

bool allFinite(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

const char* spreadingModeName(SpreadingMode mode) {
  switch (mode) {
    case SpreadingMode::kAnte:
      return "ante";
    case SpreadingMode::kInterim:
      return "interim";
    case SpreadingMode::kPost:
      return "post";
  }
  return "?";
}

SpreadingPolicy ReferenceSpreadingConfig::policyKind() const {
  for (size_t i = 0; i < std::size(kSpreadingPolicyNames); ++i) {
    if (policy == kSpreadingPolicyNames[i]) return static_cast<SpreadingPolicy>(i);
  }
  throw std::invalid_argument("reference spreading: policy '" + policy +
                              "' is not one of none, no_interim, feedback_window, interim");
}

ReferenceSpreading::ReferenceSpreading(const ReferenceSpreadingConfig& config)
    : config_(config), policy_(config.policyKind()) {
  if (config.num_contacts < 1 || config.num_contacts > ReferenceSpreadingConfig::kMaxContacts) {
    throw std::invalid_argument("reference spreading: num_contacts " +
                                std::to_string(config.num_contacts) + " is not in [1, " +
                                std::to_string(ReferenceSpreadingConfig::kMaxContacts) + "]");
  }
  if (!(config.interim_max_s >= config.interim_settle_s)) {
    throw std::invalid_argument(
        "reference spreading: interim_max_s " + std::to_string(config.interim_max_s) +
        " is shorter than interim_settle_s " + std::to_string(config.interim_settle_s));
  }
  for (double value :
       {config.nominal_impact_time_s, config.extension_s, config.feedback_window_s}) {
    if (!std::isfinite(value) || value < 0.0) {
      throw std::invalid_argument("reference spreading: times must be finite and >= 0");
    }
  }
  reset();
}

void ReferenceSpreading::reset() {
  command_ = SpreadingCommand{};
  first_impact_ = last_impact_ = interim_start_ = post_start_ = kNotYet;
  missed_impact_ = false;
}

bool ReferenceSpreading::allDetected(
    std::bitset<ReferenceSpreadingConfig::kMaxContacts> detected) const {
  for (int k = 0; k < config_.num_contacts; ++k) {
    if (!detected[k]) return false;
  }
  return true;
}

void ReferenceSpreading::switchTo(SpreadingMode mode, double t) {
  if (command_.mode == mode) return;
  command_.mode = mode;
  if (mode == SpreadingMode::kInterim) interim_start_ = t;
  if (mode == SpreadingMode::kPost) post_start_ = t;
}

SpreadingCommand ReferenceSpreading::update(
    double t, std::bitset<ReferenceSpreadingConfig::kMaxContacts> detected) {
  for (int k = config_.num_contacts; k < ReferenceSpreadingConfig::kMaxContacts; ++k) {
    detected[k] = false;
  }
  const bool any = detected.any();
  const bool all = allDetected(detected);
  if (any && std::isnan(first_impact_)) first_impact_ = t;
  if (all && std::isnan(last_impact_)) last_impact_ = t;

  const double nominal = config_.nominal_impact_time_s;
  const bool extension_over = t >= nominal + config_.extension_s;
  switch (policy_) {
    case SpreadingPolicy::kNone:
    case SpreadingPolicy::kFeedbackWindow:
      // One reference switched by the clock: the impact timing is not looked at.
      if (t >= nominal) switchTo(SpreadingMode::kPost, t);
      break;
    case SpreadingPolicy::kNoInterim:
      if (command_.mode == SpreadingMode::kAnte && (any || extension_over)) {
        missed_impact_ = !any;
        switchTo(SpreadingMode::kPost, t);
      }
      break;
    case SpreadingPolicy::kInterim:
      if (command_.mode == SpreadingMode::kAnte) {
        if (any) {
          switchTo(SpreadingMode::kInterim, t);
        } else if (extension_over) {
          missed_impact_ = true;
          switchTo(SpreadingMode::kPost, t);
        }
      }
      if (command_.mode == SpreadingMode::kInterim) {
        const bool settled = all && t >= last_impact_ + config_.interim_settle_s;
        const bool too_long = t >= first_impact_ + config_.interim_max_s;
        if (settled || too_long) {
          missed_impact_ = !all;
          switchTo(SpreadingMode::kPost, t);
        }
      }
      break;
  }
  command_.use_post_reference = command_.mode == SpreadingMode::kPost;
  command_.velocity_feedback = command_.mode != SpreadingMode::kInterim;
  if (policy_ == SpreadingPolicy::kFeedbackWindow) {
    command_.velocity_feedback = std::abs(t - nominal) >= config_.feedback_window_s;
  }
  return command_;
}

// --- SpreadTrajectory ---------------------------------------------------------------------------

void SpreadTrajectory::Quintic::fit(double start, double end, const Eigen::Vector3d& p0,
                                    const Eigen::Vector3d& v0, const Eigen::Vector3d& p1,
                                    const Eigen::Vector3d& v1) {
  // p(s) = sum c_i s^i on s = (t - t0) / D with p, dp/dt at both ends and zero accelerations
  // (the quintic Hermite basis): h = p1 - p0, V0 = v0 D, V1 = v1 D.
  t0 = start;
  duration = end - start;
  const Eigen::Vector3d h = p1 - p0, w0 = v0 * duration, w1 = v1 * duration;
  coefficients.col(0) = p0;
  coefficients.col(1) = w0;
  coefficients.col(2).setZero();
  coefficients.col(3) = 10.0 * h - 6.0 * w0 - 4.0 * w1;
  coefficients.col(4) = -15.0 * h + 8.0 * w0 + 7.0 * w1;
  coefficients.col(5) = 6.0 * h - 3.0 * w0 - 3.0 * w1;
}

void SpreadTrajectory::Quintic::evaluate(double t, PoseReference* reference) const {
  const double s = (t - t0) / duration;
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(),
                  a = Eigen::Vector3d::Zero();
  for (int i = 5; i >= 0; --i) {  // Horner on p, p' and p''
    a = a * s + 2.0 * v;
    v = v * s + p;
    p = p * s + coefficients.col(i);
  }
  reference->position = p;
  reference->velocity.head<3>() = v / duration;
  reference->acceleration.head<3>() = a / (duration * duration);
}

SpreadTrajectory::SpreadTrajectory(const SpreadTrajectoryConfig& config,
                                   double nominal_impact_time_s)
    : config_(config), impact_time_(nominal_impact_time_s) {
  if (!(config.start_time_s < nominal_impact_time_s && nominal_impact_time_s < config.end_time_s) ||
      !std::isfinite(config.start_time_s) || !std::isfinite(config.end_time_s)) {
    throw std::invalid_argument(
        "spread trajectory: needs start_time_s < nominal impact time < end_time_s, got " +
        std::to_string(config.start_time_s) + ", " + std::to_string(nominal_impact_time_s) + ", " +
        std::to_string(config.end_time_s));
  }
  for (const Eigen::Vector3d* v :
       {&config.start_position, &config.impact_position, &config.ante_velocity,
        &config.post_velocity, &config.end_position}) {
    if (!allFinite(*v)) throw std::invalid_argument("spread trajectory: non-finite vector");
  }
  config_.orientation.normalize();
  const Eigen::Vector3d rest = Eigen::Vector3d::Zero();
  ante_.fit(config.start_time_s, impact_time_, config.start_position, rest, config.impact_position,
            config.ante_velocity);
  post_.fit(impact_time_, config.end_time_s, config.impact_position, config.post_velocity,
            config.end_position, rest);
}

PoseReference SpreadTrajectory::extension(double t, const Eigen::Vector3d& velocity) const {
  PoseReference reference;
  reference.orientation = config_.orientation;
  reference.position = config_.impact_position + velocity * (t - impact_time_);
  reference.velocity.head<3>() = velocity;
  return reference;
}

PoseReference SpreadTrajectory::ante(double t) const {
  if (t > impact_time_) return extension(t, config_.ante_velocity);
  PoseReference reference;
  reference.orientation = config_.orientation;
  ante_.evaluate(std::max(t, config_.start_time_s), &reference);
  if (t < config_.start_time_s) reference.velocity.setZero(), reference.acceleration.setZero();
  return reference;
}

PoseReference SpreadTrajectory::post(double t) const {
  if (t < impact_time_) return extension(t, config_.post_velocity);
  PoseReference reference;
  reference.orientation = config_.orientation;
  post_.evaluate(std::min(t, config_.end_time_s), &reference);
  if (t > config_.end_time_s) reference.velocity.setZero(), reference.acceleration.setZero();
  return reference;
}

PoseReference SpreadTrajectory::sample(double t, const SpreadingCommand& command) const {
  return command.use_post_reference ? post(t) : ante(t);
}

}  // namespace jolt::control

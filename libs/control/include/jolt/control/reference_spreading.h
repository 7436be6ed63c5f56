// Time-based reference spreading for motions with nominally simultaneous impacts (seed 000
// section 5.2, its refs [13, 14, 17]; issue 18).
//
// Problem. A tracking controller that follows one reference through a planned impact sees the
// impact's velocity jump as a tracking error whenever the real impact time differs from the
// nominal one T: the velocity feedback Kd (v* - v) then peaks (seed 000 Fig. 8, "no RS"). With
// several contacts that should close together (the dual-arm grab) the real impacts are spread
// over an interval, and between the first and the last one neither the ante- nor the post-impact
// velocity is the right target.
//
// Reference spreading (ref [13]) gives every tracked quantity TWO references that overlap around
// T: the ante-impact reference, defined up to T and EXTENDED beyond it (here at constant
// velocity: position p_T + v_ante (t - T), acceleration 0), and the post-impact reference,
// defined from T and extended BEFORE it (p_T + v_post (t - T)); at T they share the position and
// their velocities are joined by the impact map, v_post = map(v_ante) (the caller applies
// SimultaneousImpactModel, simultaneous_impact.h, to get v_post). The controller switches from
// the ante to the post reference when an impact is DETECTED, so the reference always matches
// the contact state the robot is actually in, whatever the timing.
// The interim mode (ref [14]) covers the interval between the first and the last detected
// impact: feed-forward acceleration and position feedback from the ANTE reference, velocity
// feedback off (the velocity jumps unpredictably there; the position does not), then post-impact
// tracking with full feedback.
//
// The four controllers of seed 000 Fig. 8 are the four policies:
//   kNone            one reference, ante before T and post from T (switched by the clock at the
//                    nominal time), full feedback: "no RS".
//   kNoInterim       spread references, ante -> post on the FIRST detected impact, full feedback.
//   kFeedbackWindow  as kNone, velocity feedback off for |t - T| < feedback_window_s.
//   kInterim         spread references, ante -> interim on the first detected impact -> post
//                    interim_settle_s after the last contact is detected (or interim_max_s after
//                    the first, if a contact is never detected): "RS with interim mode".
// Choices where the references are silent (ours): the extensions are at constant velocity (zero
// acceleration, so the extended reference asks no extra force); if no impact is detected by
// T + extension_s the policy goes to post anyway and says so (`missedImpact()`), instead of
// driving on into an absent object; orientation is held constant through the impact (the pads of
// the grab keep theirs), so only the linear velocity is spread.
//
// Times: t is the time of the motion [s], the same clock as T. Units: m, m/s, m/s^2.
// No allocation anywhere after construction (fixed-size Eigen types and a bounded contact mask).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <bitset>
#include <string>

#include "jolt/config/archive.h"
#include "jolt/control/pose_reference.h"

namespace jolt::control {

enum class SpreadingPolicy { kNone, kNoInterim, kFeedbackWindow, kInterim };
// Which mode the policy is in (kAnte before any switch).
enum class SpreadingMode { kAnte, kInterim, kPost };

// YAML names of the policies (config `policy:`), in SpreadingPolicy order.
inline constexpr const char* kSpreadingPolicyNames[] = {"none", "no_interim", "feedback_window",
                                                        "interim"};
const char* spreadingModeName(SpreadingMode mode);

struct ReferenceSpreadingConfig {
  static constexpr int kMaxContacts = 16;
  std::string policy = "interim";      // kSpreadingPolicyNames
  double nominal_impact_time_s = 0.0;  // T
  // How long the references overlap on each side of T [s] (and the latest post switch).
  double extension_s = 0.1;
  // kInterim: the interim mode ends this long after the last contact is detected [s] (the
  // contact settles: the velocity still rings right after the last impact).
  double interim_settle_s = 0.01;
  // kInterim: longest interim mode after the first detected impact [s] (a missed detection).
  double interim_max_s = 0.1;
  // kFeedbackWindow: velocity feedback off for |t - T| < feedback_window_s [s].
  double feedback_window_s = 0.03;
  int num_contacts = 2;  // contacts that should close at T

  void Serialize(config::Archive* a) {
    a->Visit("policy", &policy,
             config::OneOf({kSpreadingPolicyNames[0], kSpreadingPolicyNames[1],
                            kSpreadingPolicyNames[2], kSpreadingPolicyNames[3]}));
    a->Visit("nominal_impact_time_s", &nominal_impact_time_s, config::NonNegative().required());
    a->Visit("extension_s", &extension_s, config::Range(0.0, 10.0));
    a->Visit("interim_settle_s", &interim_settle_s, config::Range(0.0, 10.0));
    a->Visit("interim_max_s", &interim_max_s, config::Range(0.0, 10.0));
    a->Visit("feedback_window_s", &feedback_window_s, config::Range(0.0, 10.0));
    a->Visit("num_contacts", &num_contacts, config::Range(1, kMaxContacts));
  }
  SpreadingPolicy policyKind() const;
};

// What the tracking controller does this cycle.
struct SpreadingCommand {
  SpreadingMode mode = SpreadingMode::kAnte;
  bool use_post_reference = false;  // track the post (else the ante) reference
  bool velocity_feedback = true;    // Kd (v* - v) on (position feedback stays on in every mode)
};

// The mode machine of one motion through one (nominally simultaneous) impact event.
class ReferenceSpreading {
 public:
  // std::invalid_argument naming the field on a bad config (unknown policy, interim_max_s <
  // interim_settle_s, num_contacts out of [1, kMaxContacts]).
  explicit ReferenceSpreading(const ReferenceSpreadingConfig& config);

  // Back to kAnte, no contact detected.
  void reset();
  // One control cycle at time t (non-decreasing) with the contacts detected so far: bit k set
  // once contact k's impact is detected (a detection, once made, stays; bits >= num_contacts
  // are ignored). Returns the command for this cycle.
  SpreadingCommand update(double t, std::bitset<ReferenceSpreadingConfig::kMaxContacts> detected);

  const SpreadingCommand& command() const { return command_; }
  SpreadingPolicy policy() const { return policy_; }
  double nominalImpactTime() const { return config_.nominal_impact_time_s; }
  // Times of the first and the last detected impact, of the switch to interim and to post
  // (NaN until they happen).
  double firstImpactTime() const { return first_impact_; }
  double lastImpactTime() const { return last_impact_; }
  double interimStartTime() const { return interim_start_; }
  double postStartTime() const { return post_start_; }
  // The policy went to post at T + extension_s without every impact detected.
  bool missedImpact() const { return missed_impact_; }

 private:
  void switchTo(SpreadingMode mode, double t);
  bool allDetected(std::bitset<ReferenceSpreadingConfig::kMaxContacts> detected) const;

  ReferenceSpreadingConfig config_;
  SpreadingPolicy policy_;
  SpreadingCommand command_;
  double first_impact_, last_impact_, interim_start_, post_start_;
  bool missed_impact_ = false;
};

// The two references of one end-effector through the impact (position; constant orientation).
// Ante: quintic from rest at `start_position` (time start_time_s) to (impact_position,
// ante_velocity, zero acceleration) at T, extended beyond T at constant velocity. Post: quintic
// from (impact_position, post_velocity, 0) at T to rest at `end_position` (end_time_s), extended
// before T at constant velocity. Outside [start, T + extension] (ante) and [T - extension, end]
// (post) the references hold their end states: before start the ante one rests at the start,
// after end the post one rests at the end, and the extensions go on at constant velocity (the
// mode machine bounds how long they are used).
struct SpreadTrajectoryConfig {
  double start_time_s = 0.0;
  Eigen::Vector3d start_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d impact_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d ante_velocity = Eigen::Vector3d::Zero();  // at T, e.g. 0.4 m/s along the normal
  Eigen::Vector3d post_velocity = Eigen::Vector3d::Zero();  // impact map of ante_velocity
  double end_time_s = 0.0;
  Eigen::Vector3d end_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

class SpreadTrajectory {
 public:
  // std::invalid_argument unless start_time_s < T < end_time_s and all values are finite.
  SpreadTrajectory(const SpreadTrajectoryConfig& config, double nominal_impact_time_s);
  PoseReference ante(double t) const;
  PoseReference post(double t) const;
  // The reference the command asks for, with its velocity/acceleration for the task's
  // a* + Kd (v* - v) + Kp (p* - p): when velocity feedback is off the caller zeroes Kd; this
  // only picks the reference.
  PoseReference sample(double t, const SpreadingCommand& command) const;
  double nominalImpactTime() const { return impact_time_; }

 private:
  // Quintic with position, velocity and acceleration given at both ends (Hermite), per axis.
  struct Quintic {
    double t0 = 0, duration = 1;
    Eigen::Matrix<double, 3, 6> coefficients = Eigen::Matrix<double, 3, 6>::Zero();
    void fit(double t0, double t1, const Eigen::Vector3d& p0, const Eigen::Vector3d& v0,
             const Eigen::Vector3d& p1, const Eigen::Vector3d& v1);
    void evaluate(double t, PoseReference* reference) const;
  };
  PoseReference extension(double t, const Eigen::Vector3d& velocity) const;

  SpreadTrajectoryConfig config_;
  double impact_time_;
  Quintic ante_, post_;
};

}  // namespace jolt::control

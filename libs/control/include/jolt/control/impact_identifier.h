// Online identification of an impact's restitution and duration from measured signals only
// (issue 21, docs/impact.md "Online identification"): the measured state (q, qd) and the
// momentum observer's residual r (jolt/control/momentum_observer.h), never SIM_TRUTH.
//
// Residual shape. The observer is a first-order low-pass of the external torque with gain K,
// discretised with explicit Euler at the state period dt (r_k = K (p_k - p_0 - I_k),
// I_k = I_{k-1} + dt (tau_k - beta_{k-1} + r_{k-1})). Inverting one step gives the external
// joint torque that acted over the step (k-1 -> k), without the filter's lag:
//   tau_ext_k = r_{k-1} + (r_k - r_{k-1}) / (K dt)                                   (1)
// The impulsive phase starts with the first sample of the contiguous run of samples with
// ||tau_ext|| > start_threshold that ends at the detection: that sample's force acted over the
// step from the sample before it, whose measured velocity is the pre-impact one.
//
// Velocity jump. The contact point's normal velocity v_n = n^T (v_o + w x R offset) from the
// measured q, qd (frame velocity of the expected contact, the contact's offset and normal):
//   v_n- = v_n at the sample before the phase (< -min_normal_speed, else no estimate),
//   end  = the first later sample with v_n >= -velocity_tolerance and v_n no longer rising
//          (v_n - v_n,previous <= velocity_tolerance): the restitution is over,
//   e    = -v_n(end) / v_n-,   delta_t = utime(end) - utime(before)              (2)
// (utime_start of the result is the first sample carrying the contact torque: SIM_TRUTH labels
// its records with that state time.)
// This is the definition SIM_TRUTH's impact records use (docs/sim.md "Impact records"), on the
// measured state instead of MuJoCo's contact velocities, so the estimates can be judged against
// them; delta_t is a whole number of state periods. A phase longer than max_duration gives no
// estimate (rejected). The generalized impulse of the phase is sum tau_ext_k dt over its steps.
//
// Allocation: the history ring and the model data are sized at construction; update() and
// begin() allocate nothing (the result's contact name is assigned when a phase starts).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "jolt/control/constraint.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"

namespace jolt::control {

struct ImpactIdentifierSettings {
  double start_threshold = 2.0;       // [Nm] ||tau_ext|| of a phase sample (the observer's)
  double min_normal_speed = 0.01;     // [m/s] v_n- must be below -this (SIM_TRUTH's default)
  double velocity_tolerance = 0.001;  // [m/s] end of the phase (SIM_TRUTH's default)
  double max_duration = 0.05;         // [s] a longer phase gives no estimate
};

class ImpactIdentifier {
 public:
  // Samples of history kept for finding the phase start (detection lags the start by a few).
  static constexpr int kHistory = 16;
  enum class Outcome { kNone, kIdentified, kRejected };

  // gain: the observer's K per joint [1/s] (> 0). std::invalid_argument on bad settings.
  ImpactIdentifier(const model::Model& model, const Eigen::VectorXd& gain,
                   ImpactIdentifierSettings settings = {});

  // Forgets the history and any phase in progress (a resynchronised state stream).
  void reset();
  // Every state sample, in order, after the observer's update of it: measured q, qd, the
  // residual r, the time since the previous sample dt [s] (ignored for the first). While a phase
  // is followed, returns kIdentified when it ended with an estimate (result()), kRejected when
  // it gave none (too long).
  Outcome update(int64_t utime, const Eigen::Ref<const Eigen::VectorXd>& q,
                 const Eigen::Ref<const Eigen::VectorXd>& qd,
                 const Eigen::Ref<const Eigen::VectorXd>& residual, double dt);
  // A detection at the newest sample, attributed to `contact` (its frame, offset and normal):
  // finds the phase start in the history and follows the phase from there (the samples since
  // the start are evaluated now: the phase may already be over). kRejected without an estimate
  // when no phase start is in the history, the contact was not approaching (v_n- >=
  // -min_normal_speed) or a phase is already being followed; kNone while the phase goes on.
  Outcome begin(const ExpectedImpact& contact);

  bool following() const { return following_; }
  // The last estimate (valid after kIdentified).
  const ObservedImpact& result() const { return result_; }
  const ImpactIdentifierSettings& settings() const { return settings_; }

 private:
  int slot(int age) const;  // ring index of the sample `age` samples before the newest
  double normalVelocity(int index);
  // Evaluates the sample at ring index `index` (after the phase start); true when it ended the
  // phase (result_ filled).
  bool evaluate(int index, Outcome* outcome);

  const model::Model& model_;
  model::Data data_;
  Eigen::VectorXd gain_;
  ImpactIdentifierSettings settings_;
  // History ring (newest at head_): utime, q, qd, tau_ext (1) per sample, ||tau_ext||.
  Eigen::Matrix<int64_t, kHistory, 1> utimes_;
  Eigen::MatrixXd q_, qd_, external_;
  Eigen::Matrix<double, kHistory, 1> external_norm_;
  Eigen::VectorXd previous_residual_;
  int head_ = -1, count_ = 0;
  bool has_previous_residual_ = false;
  // The phase being followed.
  bool following_ = false;
  int frame_ = -1;
  Eigen::Vector3d offset_ = Eigen::Vector3d::Zero(), normal_ = Eigen::Vector3d::UnitZ();
  double previous_normal_velocity_ = 0.0;
  int64_t last_evaluated_utime_ = 0;
  int64_t utime_before_ = 0;  // the last sample before the phase
  ObservedImpact result_;
};

}  // namespace jolt::control

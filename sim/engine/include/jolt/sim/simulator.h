// MuJoCo scene wrapper: loads a scene, steps it with drive torques, extracts what a torque
// sensor-equipped arm reports (RobotState) and the simulator-only ground truth (SimTruth).
//
// Measured joint torque (RobotState::tau_measured), per robot joint i with dof d:
//   tau_measured = qfrc_actuator[d] + qfrc_passive[d] + f_frictionloss[d] - armature[d] * qdd[d]
// i.e. the torque the drive (motor, gearbox with its rotor inertia = MuJoCo armature, viscous
// damping, dry friction = frictionloss, and the brake damping) passes through the joint torque
// sensor into the link. qdd = (qd_after - qd_before) / dt over the step. By the equations of
// motion this equals M_link qdd + c(q, qd) + g(q) - J_c^T f_c - tau_limit: the sensor sees the
// loads contact forces put on the joint (statically in full, during impacts as far as the rotor
// inertia resists them), exactly like Franka's tau_J.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "jolt/sim/impact_tracker.h"
#include "jolt/sim/types.h"

struct mjModel_;
struct mjData_;

namespace jolt::sim {

// Initial pose of a free-jointed object (world frame), applied at start and on every reset.
struct ObjectPlacement {
  std::string object;
  std::array<double, 3> position{};
  std::array<double, 4> orientation{1, 0, 0, 0};  // w, x, y, z (normalised when applied)
};

// What SIM_TRUTH flags of the loads the joints carry through an impact (sim config `impact:`
// resilience_fraction, peak_load_factor): per joint the resilience bound is
// resilience_fraction x tau_max; a robot impact whose phase-average carried torque
// (ImpactRecord::carried_torque_average, the impulse over the phase) exceeds it sets
// carried_torque_exceeded. The average is the quantity the controller's post-impact torque rows
// bound (F = I / delta_t, docs/impact.md). The peak sample is recorded always but flagged
// (carried_peak_exceeded) only with a finite peak_load_factor (peak > factor x bound): MuJoCo's
// soft contact peaks at its first sample (damping), 2.4-3.2x its average in the wall
// experiment, a figure of the contact parameters rather than of the hardware.
struct ImpactLoadOptions {
  double resilience_fraction = 1.0;
  double peak_load_factor = kInfinity;  // off
};

struct SimOptions {
  std::string scene_path;  // MJCF (or URDF) file
  double timestep = 0.0;   // [s]; 0 keeps the scene's
  // Robot joints in command order; empty: the joints driven by the scene's actuators, in
  // actuator order. Each joint needs exactly one actuator with a joint transmission.
  std::vector<std::string> joints;
  // Bodies reported on SIM_TRUTH; empty: every body with a free joint.
  std::vector<std::string> objects;
  std::string keyframe;           // initial state from this keyframe ("" = the scene's qpos0)
  std::vector<double> initial_q;  // robot joint positions overriding the keyframe (optional)
  std::vector<ObjectPlacement> object_placements;  // overriding the keyframe (optional)
  double brake_damping = 1000.0;                   // joint damping added while braking [Nm s/rad]
  // Hardware bounds; empty vectors take the scene's (joint range, actuator ctrlrange x gear);
  // qd_max defaults to +inf (no flag, no velocity reflex) when neither the config nor the scene
  // gives it, tau_rate_max to +inf (no torque-rate limit). Ranges (types.h): tau_max in
  // (0, kMaxEffortLimit], qd_max in (0, kMaxVelocityLimit], |q_min|, |q_max| <=
  // kMaxPositionLimit with q_min < q_max, tau_rate_max in (0, kMaxTorqueRateLimit].
  std::vector<double> qd_max, tau_max, q_min, q_max, tau_rate_max;
  ImpactOptions impact;
  ImpactLoadOptions impact_loads;
};

class Simulator {
 public:
  // Throws std::runtime_error with MuJoCo's message when the scene does not load, and
  // std::invalid_argument naming the option and value when an option does not fit the scene.
  explicit Simulator(const SimOptions& options);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Applies `decision` for one physics step (saturated torques, or braking), advances time and
  // the sequence number, updates state() and truth().
  void step(const DriveDecision& decision);
  // Back to the initial state. Sequence number and sim time keep counting so that every
  // consumer sees monotonic stamps.
  void reset();
  // Teleports a free-jointed body and zeroes its velocity. Throws std::invalid_argument naming
  // the object if it is not a free-jointed body, or if the quaternion is not normalisable.
  void setObjectPose(const std::string& name, const std::array<double, 3>& position,
                     const std::array<double, 4>& orientation);

  const RobotState& state() const { return state_; }
  const SimTruth& truth() const { return truth_; }
  const JointLimits& limits() const { return limits_; }
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  int numJoints() const { return static_cast<int>(joint_names_.size()); }
  double timestep() const;
  int64_t seq() const { return state_.seq; }
  int64_t utime() const { return state_.utime; }
  // Physics instability warnings (MuJoCo reset the state after NaN/huge accelerations).
  int64_t instabilityCount() const { return instability_count_; }

  const mjModel_* model() const { return model_; }
  const mjData_* data() const { return data_; }

 private:
  void resolveRobot(const SimOptions& options);
  void resolveObjects(const SimOptions& options);
  void resolveRobotBodies();
  void applyInitialState();
  void extract(const std::vector<double>& qd_before, const DriveDecision& decision);
  // The carried-load flags of the impacts that ended this step, then the violation count.
  void flagCarriedLoads();

  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  SimOptions options_;
  std::vector<std::string> joint_names_;
  std::vector<int> joint_ids_, qpos_adr_, dof_adr_, actuator_ids_;
  std::vector<double> nominal_damping_;
  std::vector<int> object_body_ids_;
  JointLimits limits_;
  RobotState state_;
  SimTruth truth_;
  ImpactTracker impacts_;
  std::vector<double> qvel_before_;      // all dofs, at the start of the last step
  std::vector<PairSample> pairs_;        // body pairs in contact over the last step
  std::vector<std::string> body_names_;  // by body id
  std::vector<bool> is_robot_body_;      // by body id: moved by a robot joint
  std::vector<double> joint_load_;       // tau_requested + tau_contact of the last step [Nm]
  bool sample_flagged_ = false;          // the last extract() set a bound flag
  int64_t time_offset_us_ = 0;           // sim time before the last reset
  int64_t instability_count_ = 0;
  int last_warning_count_ = 0;
};

}  // namespace jolt::sim

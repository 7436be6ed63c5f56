// Plain data exchanged with the MuJoCo wrapper: no LCM, no MuJoCo types, so the library can be
// tested without a network and a hardware driver can fill the same structs.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace jolt::sim {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

// What the drives did during the last step (same values as robot_state_t::COMMAND_*).
// kReflex: braked by a latched drive reflex (commands are ignored until it is recovered).
enum class DriveState : int8_t { kOk = 0, kBraking = 1, kClamped = 2, kReflex = 3 };

// A drive reflex: the joint left its velocity or position limits, the drives brake and stay
// braked until an explicit recovery (like Franka's joint_velocity_violation and
// joint_position_limits_violation; values as sim_truth_t::REFLEX_*). See command_gate.h.
enum class Reflex : int8_t { kNone = 0, kJointVelocity = 1, kJointPosition = 2 };
const char* reflexName(Reflex reflex);  // "none", "joint_velocity", "joint_position"

// Hardware bounds of the robot joints, one entry per joint.
struct JointLimits {
  std::vector<double> q_min, q_max;  // [rad]; -inf/+inf when the joint is unlimited
  std::vector<double> qd_max;        // [rad/s]; +inf when unknown
  std::vector<double> tau_max;       // [Nm] effort limit (actuator ctrlrange x gear)
  // [Nm/s] largest change of the applied torque per second (Panda: 1000); empty or +inf: none.
  std::vector<double> tau_rate_max;
};

// Sane ranges of the configurable bounds (a typo of 1e300 must not become a limit). Slide joints
// use the same numbers in m, m/s, N.
inline constexpr double kMaxEffortLimit = 1e4;        // [Nm] tau_max in (0, kMaxEffortLimit]
inline constexpr double kMaxVelocityLimit = 100.0;    // [rad/s] qd_max in (0, kMaxVelocityLimit]
inline constexpr double kMaxPositionLimit = 100.0;    // [rad] |q_min|, |q_max| <= this
inline constexpr double kMaxTorqueRateLimit = 1e7;    // [Nm/s] tau_rate_max in (0, this]
inline constexpr double kMaxDriveDamping = 1e3;       // [Nm s/rad] SimOptions drive_damping
inline constexpr double kMaxDriveFrictionloss = 1e3;  // [Nm] SimOptions drive_frictionloss

// A command as received from the controller (mirrors robot_command_t): a mode per joint.
//   torque:          tau = tau_feedforward
//   joint impedance: tau = tau_feedforward + stiffness (q_desired - q) + damping (qd_desired - qd)
//   velocity:        qd_desired is the velocity the joint's servo follows (VelocityServos);
//                    tau_feedforward, q_desired, stiffness and damping are not used.
// A joint driven by a velocity servo accepts velocity only, every other joint torque or joint
// impedance only (CommandGate rejects the command otherwise: rejected_mode_mismatch).
struct JointCommand {
  static constexpr int8_t kModeTorque = 0;
  static constexpr int8_t kModeJointImpedance = 1;
  static constexpr int8_t kModeVelocity = 2;
  int64_t state_seq = 0;
  std::vector<int8_t> mode;  // per joint
  std::vector<double> tau_feedforward;
  std::vector<double> q_desired, qd_desired, stiffness, damping;
};

// Joints driven by a velocity servo instead of a torque motor: the wheels of a mobile base, which
// seed 003 §2 treats as kinematically controlled (a desired base velocity is sent and tracked by
// the platform's own feedback-linearised loop). Each step, joint i of `joints`:
//   qd_ref_i <- qd_ref_i + clamp(qd_cmd_i - qd_ref_i, -a_max_i dt, a_max_i dt)
//   tau_i     = gain_i (qd_ref_i - qd_i),  saturated at tau_max_i,
// with qd_ref starting from the measured qd after a brake. gain_i = m_ii 2 pi bandwidth (m_ii:
// the joint's diagonal inertia at the initial posture), so the joint follows its reference as a
// first-order lag of that bandwidth [Hz]; a_max is the platform's acceleration limit.
struct VelocityServos {
  std::vector<int> joints;                 // robot joint indices, ascending
  std::vector<double> gain;                // [N s/m or Nm s/rad], per entry of joints
  std::vector<double> acceleration_limit;  // [m/s^2 or rad/s^2], per entry of joints
  bool drives(int joint) const;
};

// What the drives apply for one step.
struct DriveDecision {
  DriveState state = DriveState::kBraking;
  std::vector<double> tau_requested;  // before saturation (for the torque-bound flag) [Nm]
  std::vector<double> tau_applied;    // after saturation; zero when braking [Nm]
  Reflex reflex = Reflex::kNone;      // the latched reflex (state kReflex), if any
  int reflex_joint = -1;              // the joint that tripped it
};

// What a torque-controlled arm reports (mirrors robot_state_t).
struct RobotState {
  int64_t utime = 0;  // sim time [us]
  int64_t seq = 0;
  std::vector<double> q, qd;
  // Joint torque sensor: the torque the drive (motor + gearbox, with its rotor inertia, viscous
  // damping, dry friction and brake) transmits into the link. See simulator.h for the formula.
  std::vector<double> tau_measured;
  std::vector<double> tau_commanded;  // torque the actuators applied after saturation
  DriveState drive_state = DriveState::kBraking;
  // Wrist force/torque sensors (robot_state_t ft_sensors, ft_wrench_t; simulator.h): per sensor its
  // frame (the MuJoCo site's name) and the wrench [fx, fy, fz, tx, ty, tz] [N, Nm] its distal
  // side exerts on its proximal side, in that frame. Empty for a robot without one.
  std::vector<std::string> ft_frames;
  std::vector<std::array<double, 6>> ft_wrenches;
};

struct ObjectState {
  std::string name;
  std::array<double, 3> position{};
  std::array<double, 4> orientation{1, 0, 0, 0};  // (w, x, y, z), body to world
  std::array<double, 3> linear_velocity{};        // of the body origin, world frame
  std::array<double, 3> angular_velocity{};       // world frame
};

struct ContactInfo {
  std::string body1, body2;
  std::array<double, 3> position{};
  std::array<double, 3> normal{};  // unit, from body1 to body2
  std::array<double, 3> force{};   // force body1 exerts on body2, world frame [N]
  double distance = 0;             // negative: penetration [m]
};

struct ImpactRecord {
  std::string body1, body2;
  int64_t utime_start = 0, utime_end = 0;
  std::array<double, 3> position{};
  std::array<double, 3> normal{};
  double normal_velocity_before = 0;  // body2 relative to body1 along normal, <0 approaching
  double normal_velocity_after = 0;
  double peak_force = 0;  // largest total normal force of the body pair during the phase [N]
  std::array<double, 3> impulse{};
  double impulse_normal = 0;
  std::vector<double> joint_velocity_before, joint_velocity_after;
  // What the robot joints carried over the phase (robot pairs only; empty otherwise): the
  // requested drive torque plus the contact torque J^T f of every contact, per joint,
  //   average = integral of (tau_requested + tau_contact) over [utime_start, utime_end) /
  //             (utime_end - utime_start)   (the impulse over the impulsive phase) [Nm]
  //   peak    = max over the phase's samples of |tau_requested + tau_contact| [Nm].
  std::vector<double> carried_torque_average, carried_torque_peak;
};

// An external wrench pushed onto a body of the model for a while (seed 003 compliance tests:
// SIM_CONTROL COMMAND_APPLY_WRENCH, sim config `disturbances:`; docs/sim.md "External
// wrenches"). The force acts at the point p = x_body + R_body point (body origin x_body and
// orientation R_body at the start of each step), so about the body origin the wrench is
// (force, torque + (p - x_body) x force). It acts on N = round(duration / timestep) consecutive
// physics steps (std::llround: halves away from zero), N >= 1.
struct ExternalWrench {
  std::string body;                // any body of the model but the world
  std::array<double, 3> force{};   // world frame [N]
  std::array<double, 3> torque{};  // world frame [Nm], a pure moment
  std::array<double, 3> point{};   // body frame offset from the body origin [m]
  double duration = 0.0;           // [s]
};

// Sane magnitudes of an external wrench: beyond them a value is a typo or an attack (a push of
// 1e300 N would blow the physics up), not a compliance test.
inline constexpr double kMaxWrenchForce = 1e4;         // [N] |force|
inline constexpr double kMaxWrenchTorque = 1e3;        // [Nm] |torque|
inline constexpr double kMaxWrenchPointOffset = 10.0;  // [m] |point|
inline constexpr double kMaxWrenchDuration = 3600.0;   // [s]
inline constexpr double kMaxWrenchStart = 1e7;         // [s] Disturbance::start (sim duration)

// A wrench scheduled by the scenario (sim config `disturbances:`): it starts at the step that
// begins at sim time round(start / timestep) x timestep after the start (and after each reset).
struct Disturbance {
  ExternalWrench wrench;
  double start = 0.0;  // [s] of sim time, >= 0
};

// An external wrench that acted over the step just taken (mirrors external_wrench_t).
struct ActiveWrench {
  std::string body;
  std::array<double, 3> force{}, torque{};  // world frame [N], [Nm]
  std::array<double, 3> point{};            // body frame offset [m]
  std::array<double, 3> point_world{};      // the point at the start of the step, world [m]
  int64_t steps_left = 0;                   // steps it still acts after this one
  double time_left = 0.0;                   // steps_left x timestep [s]
};

// Ground truth for evaluation only (mirrors sim_truth_t).
struct SimTruth {
  int64_t utime = 0;
  int64_t seq = 0;
  std::vector<ObjectState> objects;
  std::vector<ContactInfo> contacts;
  std::vector<ImpactRecord> impacts;  // impacts whose impulsive phase ended this step
  std::vector<double> tau_actuator;   // [Nm]
  std::vector<double> tau_contact;    // J^T f of all contacts on the robot joints [Nm]
  std::vector<bool> velocity_bound_exceeded, torque_bound_exceeded, position_bound_exceeded;
  // Set in the sample whose impacts ended a robot impulsive phase (ImpactRecord above): the
  // joint's |carried_torque_average| > the resilience bound (carried), or its carried_torque_peak
  // > peak_load_factor x that bound (carried peak). SimOptions::impact_loads.
  std::vector<bool> carried_torque_exceeded, carried_peak_exceeded;
  int64_t total_bound_violations = 0;  // samples with any flag (all five kinds) since the start
  Reflex reflex = Reflex::kNone;       // the drive reflex that braked the step just taken
  int reflex_joint = -1;
  std::vector<ActiveWrench> wrenches;  // external wrenches that acted over the step
  // Joint torque the external wrenches caused on the robot joints over the step:
  // sum of Jp(point_world)^T force + Jr^T torque (MuJoCo's Jacobians at the step's start) [Nm].
  std::vector<double> tau_external;
};

}  // namespace jolt::sim

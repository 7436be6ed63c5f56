// Jerk-based MPC for non-sliding tray transport (seed 003 section 3), solved by real-time
// iteration (one QP of jolt::qp per control cycle).
//
// Problem (seed 003 section 3.1, discrete time). Extended state x = [tau; q; qd; Lambda]
// (nv + nv + nv + k n_c), input u = tau_dot [Nm/s], horizon N stages of dt [s]:
//
//   min_u  sum_{k=1..N} |y(x_k) - y*(t + k dt)|^2_Q + w_qd |qd_k|^2
//          + sum_{k=0..N-1} w_u |M_d^-1 u_k|^2 + slack penalties
//   s.t.   x_0 = the measured state (setState / reset)
//          x_{k+1} = f_k(x_k, u_k)                                  (the discrete model below)
//          Lambda_k >= lambda_margin          k = 1..N   (non-sliding, seed 003 section 3.2)
//          q_min <= q_k <= q_max, |qd_k| <= qd_max         k = 1..N   (soft, see Slacks)
//          |tau_k| <= tau_max                               k = 1..N
//          |u_k| <= torque_rate_limit                         k = 0..N-1 (Panda: 1000 Nm/s)
// M_d = diag M~(q_0) (Input scaling below). The seed's terminal weight Q_e is not separate: the
// last node carries the same Q.
//
// y = [p_o; e_o; pdot_o; omega_o]: the object's position in world [m], its orientation error
// e_o = log(R*^T R) (body, [rad]), its world linear and angular velocity (ObjectReference).
// Q = diag(position_weight, orientation_weight, velocity_weight, angular_velocity_weight).
//
// Discrete model f_k (choice: the torque is exactly piecewise linear, the robot's acceleration is
// held over the stage at the stage's mean torque, the seed's Lambda_dot integrated exactly):
//   tau_{k+1}    = tau_k + dt u_k                                   (tau_dot = u)
//   qdd_k        = M~^-1(q_k) (tau_k + dt/2 u_k - h~(q_k, qd_k))    (combined dynamics, 3.1)
//   qd_{k+1}     = qd_k + dt qdd_k
//   q_{k+1}      = q_k + dt qd_k + dt^2/2 qdd_k
//   Lambda_{k+1} = Lambda_k + W^+ (F_o(x_{k+1}) - F_o(x_k))
// The last line is the seed's Lambda_dot = W^+ (A tau_dot + B tau + C) = W^+ F_o_dot
// (combined_dynamics.h, equation (2)) integrated over the stage without discretisation error:
// W^+ is constant, so the integral is W^+ times the change of the object wrench F_o(q, qd, tau)
// (combined_dynamics.h, equation (1)). Hence Lambda_k = Lambda_0 + W^+ (F_o(x_k) - F_o(x_0)):
// W Lambda_k = F_o(x_k) at every node when W Lambda_0 = F_o(x_0), and the null-space part of
// Lambda_0 is carried unchanged (as by the continuous map). test_jerk_mpc checks that the stage
// increment matches dt times CombinedDynamics::lambdaRate for small dt (first order in dt).
// Lambda_0 is the measured one (lambdaFromWrench of the F/T wrench), so each cycle re-chooses
// the null-space part: the feedback of seed 003 section 3.1. Conservative: Lambda_k >= 0 with
// the increments through W^+ admits fewer wrenches than "some Lambda >= 0 realises F_o" (the
// contact wrench cone), see docs/tray.md "Jerk MPC".
//
// Real-time iteration (single shooting, condensed). Each solve():
//   1. the previous inputs, shifted by the time since the last solve (zero, i.e. the torque
//      held, beyond the old plan), are rolled out through f from the measured x_0: the nominal
//      trajectory (x^_k, u^_k);
//   2. f, y and F_o are linearised about it (forward differences in q and qd, step
//      kPositionStep / kVelocityStep, at every node; exact in tau and u, where they are affine);
//   3. the state sensitivities dx_k = S_k du are condensed (dx_0 = 0), and one dense QP in the
//      N nv input corrections du and 2 N slacks is solved with jolt::qp (Goldfarb-Idnani,
//      warm-started with the previous active set);
//   4. u = u^ + du; the torque trajectory tau(t) is piecewise linear in t (continuous). If the
//      QP fails (stats().applied false) the plan holds the measured torque (u = 0): the shifted
//      plan may be what made it fail (measured: holding it diverged in the tests).
// The orientation residual's Jacobian is taken as I (exact at zero error; a Gauss-Newton
// approximation otherwise).
//
// Input scaling. The Panda's wrist joints carry ~1/50 of the shoulder's inertia, so one torque
// rate moves them 50x faster; the input weight and the trust region are on the joint jerk
// u_i / M~_ii(q_0) [rad/s^3] instead of on u_i (measured: with a uniform weight and trust
// region the T = 0.5 s line diverged).
// Trust region: |u_k,i - u^_k,i| <= input_step_limit M~_ii(q_0) per iteration (the QP's model
// is valid near u^ only; test_jerk_mpc measures the linearisation's error to grow as |du|^2).
// Slacks (2 per node, >= 0): one shared by the node's non-sliding rows (Lambda_k + s >= margin),
// one by its joint position and velocity rows (both sides), with cost slack_weight s +
// slack_quadratic_weight s^2 / 2. The linear weight makes the penalty exact: s = 0 whenever the
// hard rows can be met (stats().max_slack reports it). Without them the QP of a state from which
// the limits can no longer all be kept (e.g. braking before a velocity limit within the torque
// rates) is infeasible and the controller has no answer. Torque rows stay hard (always feasible:
// u = 0 keeps tau_k = tau_0 when |tau_0| <= tau_max).
// The Hessian gets kHessianRegularisation x its largest input diagonal entry added (far from
// rest the tracking part reaches 1e11 and the input weight alone is lost in rounding).
// Choice: condensed, because jolt::qp is dense: N (nv + 2) = 108 variables (N = 12) against
// N (3 nv + k n_c + nv + 2) = 468 for the sparse form (states as variables, the dynamics as
// equalities), whose dense factorisation would cost ~(468 / 108)^3 = 80x more; the condensing
// itself is O(N^2) small products. Measured in docs/tray.md, "Jerk MPC" (not the sparse form).
//
// QP rows (rowName()): per node k = 1..N, in this order,
//   non_sliding[k=K][c=I,e=J]   Lambda_{k, I k + J} + s >= lambda_margin  (contact I, edge J)
//   joint_position_lower[k=K][joint], joint_position_upper[k=K][joint]
//                               q_min - s <= q_k, q_k <= q_max + s    (URDF limits)
//   joint_velocity_lower[k=K][joint], joint_velocity_upper[k=K][joint]
//                               |qd_k| <= velocity limit + s (URDF, or JerkMpcConfig)
//   torque[k=K][joint]          |tau_k| <= effort limit (URDF, or JerkMpcConfig)
// and the variable bounds torque_rate[k=K][joint] (K = 0..N-1, with the trust region),
// slack_non_sliding[k=K], slack_joint_state[k=K] (K = 1..N).
// With non_sliding_rows = false the non-sliding rows are kept but unbounded (the unconstrained
// tracker the tests compare against, issue 19 baseline (1) on the same model).
//
// Sign conventions and units: as combined_dynamics.h / object.h (F_o the wrench the tray exerts
// on the object, in {O}; Lambda [N] along the unit cone edges). Times in seconds, t absolute
// (the reference's clock).
//
// Allocation: the constructor sizes everything. setState(), solve(), torqueAt(), inputAt(),
// lambdaFromWrench() and the accessors do not touch the heap (test_jerk_mpc counts with
// jolt/test_assets/counting_allocator.h) unless a QP fails (its message is a std::string) or the
// reference allocates. rowName() returns a reference to a string built in the constructor.
// Not thread-safe; one instance per control loop.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/model/model.h"
#include "jolt/qp/problem.h"
#include "jolt/qp/solver.h"
#include "jolt/tray/combined_dynamics.h"
#include "jolt/tray/object.h"
#include "jolt/tray/reference.h"

namespace jolt::tray {

struct JerkMpcConfig {
  // Defaults (measured in docs/tray.md "Jerk MPC"): 12 stages of 40 ms, a 0.48 s look-ahead.
  static constexpr int kDefaultHorizon = 12;
  static constexpr double kDefaultDt = 0.04;               // [s]
  static constexpr double kPandaTorqueRateLimit = 1000.0;  // [Nm/s] Franka datasheet
  static constexpr int kMaxHorizon = 100;
  static constexpr double kMinDt = 1e-3;  // [s] the 1 kHz controller's period
  static constexpr double kMaxDt = 1.0;   // [s]
  static constexpr double kMaxWeight = 1e12;

  int horizon = kDefaultHorizon;  // N
  double dt = kDefaultDt;         // [s]
  // Tracking weights (Q) and regularisation (w_qd on joint velocities: the Panda is redundant
  // for a 6-D task; w_u on the jerk input).
  double position_weight = 1e4;          // [1/m^2]
  double orientation_weight = 1e3;       // [1/rad^2]
  double velocity_weight = 1e2;          // [s^2/m^2]
  double angular_velocity_weight = 1e1;  // [s^2/rad^2]
  double joint_velocity_weight = 1e-1;   // [s^2/rad^2]
  // On the joint jerk u_i / M~_ii(q_0) (file comment, "Input scaling") [s^6/rad^2].
  double input_weight = 1e-3;
  double torque_rate_limit = kPandaTorqueRateLimit;  // [Nm/s], every joint
  // Trust region of one real-time iteration, as a joint jerk: |u_k,i - u^_k,i| <=
  // input_step_limit M~_ii(q_0) [rad/s^3]. The QP's model is linearised about u^; a larger step
  // leaves its range (measured: the T = 0.5 s line from rest diverged in two cycles without it).
  double input_step_limit = 50.0;
  // Lambda_k >= lambda_margin [N]; the seed's object weighs 2.3 N, so at rest with k = 4 each of
  // the 16 parameters is ~0.15 N.
  double lambda_margin = 0.0;
  bool non_sliding_rows = true;  // false: the non-sliding rows are left unbounded
  // Overrides of the URDF's velocity / effort limits [rad/s], [Nm] (empty: the URDF's).
  Eigen::VectorXd velocity_limits;
  Eigen::VectorXd effort_limits;
  int max_qp_iterations = 0;  // 0: jolt::qp's default
  // Soft state rows (file comment, "Slacks"): linear (exact-penalty) and quadratic weights of
  // the slacks [cost per N or rad(/s)], [cost per N^2].
  double slack_weight = 1e5;
  double slack_quadratic_weight = 1e3;

  void Serialize(config::Archive* a) {
    a->Visit("horizon", &horizon, config::Range(1, kMaxHorizon));
    a->Visit("dt", &dt, config::Range(kMinDt, kMaxDt));
    a->Visit("position_weight", &position_weight, config::Range(0.0, kMaxWeight));
    a->Visit("orientation_weight", &orientation_weight, config::Range(0.0, kMaxWeight));
    a->Visit("velocity_weight", &velocity_weight, config::Range(0.0, kMaxWeight));
    a->Visit("angular_velocity_weight", &angular_velocity_weight, config::Range(0.0, kMaxWeight));
    a->Visit("joint_velocity_weight", &joint_velocity_weight, config::Range(0.0, kMaxWeight));
    // > 0: keeps the QP's Hessian positive definite.
    a->Visit("input_weight", &input_weight, config::Range(1e-12, kMaxWeight));
    a->Visit("torque_rate_limit", &torque_rate_limit, config::Range(1e-3, 1e6));
    a->Visit("input_step_limit", &input_step_limit, config::Range(1e-3, 1e6));
    a->Visit("lambda_margin", &lambda_margin, config::Range(0.0, 1e3));
    a->Visit("non_sliding_rows", &non_sliding_rows);
    a->Visit("velocity_limits", &velocity_limits, config::AtLeast(1e-6));
    a->Visit("effort_limits", &effort_limits, config::AtLeast(1e-6));
    a->Visit("max_qp_iterations", &max_qp_iterations, config::Range(0, 1000000));
    a->Visit("slack_weight", &slack_weight, config::Range(0.0, kMaxWeight));
    a->Visit("slack_quadratic_weight", &slack_quadratic_weight, config::Range(1e-9, kMaxWeight));
  }
};

struct JerkMpcStats {
  qp::Status status = qp::Status::kInvalidInput;
  int qp_iterations = 0;
  int active_rows = 0;
  double solve_time = 0.0;       // [s] whole solve() (rollout, linearisation, condensing, QP)
  double qp_time = 0.0;          // [s] the jolt::qp call alone
  double min_lambda = 0.0;       // [N] smallest predicted Lambda_k, k = 1..N (linearised)
  double max_slack = 0.0;        // [N] largest non-sliding slack (0: the rows hold)
  double max_joint_slack = 0.0;  // [rad, rad/s] largest joint position / velocity slack
  bool applied = false;          // false: the QP failed; the plan holds the torque (u = 0)
};

// A posture putting the object {O} at `position` with orientation `rotation` (world), from `q`:
// damped least squares on the object's pose (CombinedDynamics::objectPose, J_o), with bounded
// steps (kPostureIterations of at most 0.02 m / rad in the pose, 0.05 rad in q). For start
// postures of trajectories (tests, benchmarks); no joint limits. Allocates.
inline constexpr int kPostureIterations = 400;
Eigen::VectorXd objectPosture(CombinedDynamics& dynamics, Eigen::VectorXd q,
                              const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation);

class JerkMpc {
 public:
  // Forward-difference steps of the linearisation [rad], [rad/s].
  static constexpr double kPositionStep = 1e-6;
  static constexpr double kVelocityStep = 1e-6;
  // Regularisation of lambdaFromWrench's least squares (picks the least-norm solution) [-].
  static constexpr double kWrenchFitRegularisation = 1e-9;
  // Added to the input part of the QP's Hessian diagonal, relative to its largest entry [-].
  static constexpr double kHessianRegularisation = 1e-10;

  // `model` must outlive this object. Throws std::invalid_argument naming the key and value for
  // a bad config (including a limits vector of the wrong length and values config::load can not
  // check when the struct is filled in code), std::out_of_range for an unknown tray frame.
  JerkMpc(const model::Model& model, std::string_view tray_frame, const ObjectConfig& object,
          const JerkMpcConfig& config);

  const JerkMpcConfig& config() const { return config_; }
  int nv() const { return nv_; }
  int horizon() const { return n_; }
  int numLambda() const { return n_lambda_; }
  CombinedDynamics& dynamics() { return dyn_; }

  // Starts over at time t: state x_0 = (tau, q, qd, lambda), inputs zero (no warm start).
  void reset(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
             const Eigen::Ref<const Eigen::VectorXd>& qd,
             const Eigen::Ref<const Eigen::VectorXd>& tau,
             const Eigen::Ref<const Eigen::VectorXd>& lambda);
  // A new measurement at time t (>= the last one); keeps the previous plan as warm start. tau is
  // the torque being commanded (torqueAt(t) of the last plan), lambda from lambdaFromWrench.
  void setState(double t, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd,
                const Eigen::Ref<const Eigen::VectorXd>& tau,
                const Eigen::Ref<const Eigen::VectorXd>& lambda);

  // One real-time iteration from the last state; returns its statistics.
  const JerkMpcStats& solve(const ObjectReference& reference);
  const JerkMpcStats& stats() const { return stats_; }

  // The plan: u(t) piecewise constant, tau(t) = tau_k + (t - t_k) u_k piecewise linear
  // (continuous); before the plan's start the start values, after its end the last input held.
  void torqueAt(double t, Eigen::Ref<Eigen::VectorXd> tau) const;
  void inputAt(double t, Eigen::Ref<Eigen::VectorXd> u) const;
  double planStart() const { return t0_; }
  // Plan columns: inputs u_k (nv x N); predicted states (linearised at the solve) x_k for
  // k = 0..N: tau, q, qd (nv x (N+1) each), Lambda (k n_c x (N+1)).
  const Eigen::MatrixXd& inputs() const { return u_; }
  const Eigen::MatrixXd& plannedLambda() const { return lambda_plan_; }
  const Eigen::MatrixXd& plannedJointPositions() const { return q_plan_; }

  // A nonnegative Lambda with W Lambda ~ F_o: argmin |W Lambda - F_o|^2 + eps |Lambda|^2,
  // Lambda >= 0 (jolt::qp). Returns |W Lambda - F_o| [N, Nm]: ~0 inside the contact wrench cone
  // of the linearised friction cones, the distance from it outside (the object would slide).
  double lambdaFromWrench(const Vector6d& wrench, Eigen::Ref<Eigen::VectorXd> lambda);

  // --- The discrete model and its linearisation (public for tests) ---
  // Rolls out f from the current x_0 under `inputs` (nv x N): tau, q, qd (nv x (N+1)) and
  // Lambda (k n_c x (N+1)).
  void simulate(const Eigen::Ref<const Eigen::MatrixXd>& inputs, Eigen::Ref<Eigen::MatrixXd> tau,
                Eigen::Ref<Eigen::MatrixXd> q, Eigen::Ref<Eigen::MatrixXd> qd,
                Eigen::Ref<Eigen::MatrixXd> lambda);
  // Rolls out and linearises about `inputs` (steps 1-3 without the QP); then
  // stateSensitivity() = d[tau; q; qd]_k / du (3 nv (N+1) x nv N, block row k) and
  // lambdaSensitivity() = dLambda_k / du (k n_c (N+1) x nv N).
  void linearize(const Eigen::Ref<const Eigen::MatrixXd>& inputs);
  const Eigen::MatrixXd& stateSensitivity() const { return sens_; }
  const Eigen::MatrixXd& lambdaSensitivity() const { return lambda_sens_; }

  // Name of a QP row of the last solve (see the file comment).
  const std::string& rowName(const qp::ActiveConstraint& row) const;
  const qp::Problem& problem() const { return problem_; }
  // The last solve's QP result (for kInfeasible its active_set lists the conflicting rows).
  const qp::Result& lastResult() const { return solver_.result(); }

 private:
  // Nominal node values and first-order terms of one node (at x^_k, u^_k).
  void evaluateNode(int k, bool with_jacobians);
  void rollout(const Eigen::Ref<const Eigen::MatrixXd>& inputs, bool with_jacobians);
  void condense();
  void buildQp(const ObjectReference& reference);
  void buildRowNames(const model::Model& model);
  void checkState(const char* what, const Eigen::Ref<const Eigen::VectorXd>& v, int size) const;

  JerkMpcConfig config_;
  CombinedDynamics dyn_;
  static constexpr int kSlacksPerNode = 2;  // non-sliding, joint state
  int nv_, n_, n_lambda_, nz_, n_var_, n_total_, n_rows_per_node_;
  Eigen::VectorXd q_min_, q_max_, qd_max_, tau_max_;

  // Current state.
  double t0_ = 0.0;
  bool has_state_ = false;
  Eigen::VectorXd x_tau_, x_q_, x_qd_, x_lambda_;
  Vector6d wrench0_;

  // Plan and nominal trajectory.
  Eigen::MatrixXd u_, u_nominal_;                          // nv x N
  Eigen::MatrixXd tau_nom_, q_nom_, qd_nom_, lambda_nom_;  // x (N+1)
  Eigen::MatrixXd tau_plan_, q_plan_, qd_plan_, lambda_plan_;
  Eigen::MatrixXd wrench_nom_;  // 6 x (N+1)
  std::vector<Eigen::Vector3d> pos_nom_;
  std::vector<Eigen::Matrix3d> rot_nom_;
  Eigen::MatrixXd vel_nom_;  // 6 x (N+1): world [pdot; omega]

  // Per-node Jacobians w.r.t. z = [tau; q; qd] (and u for the dynamics).
  std::vector<Eigen::MatrixXd> a_, b_;                  // nz x nz, nz x nv
  std::vector<Eigen::MatrixXd> wrench_jac_, task_jac_;  // 6 x nz, 12 x nz
  Eigen::MatrixXd minv_, k_;                            // scratch: M~^-1 (nv x nv), K (6 x nv)
  Eigen::MatrixXd qdd_q_, qdd_qd_, wrench_q_, wrench_qd_, task_q_, task_qd_;
  Eigen::VectorXd qdd_, qdd0_, tmp_q_, tmp_qd_, tmp_tau_, zeros_;
  Eigen::VectorXd inertia_;  // diag M~(q_0), the input scaling

  Eigen::MatrixXd sens_, lambda_sens_;  // condensed sensitivities
  Eigen::MatrixXd lsq_;                 // least-squares rows of the cost
  Eigen::VectorXd lsq_rhs_;
  Eigen::MatrixXd row_block_;  // scratch

  qp::Problem problem_;
  qp::Solver solver_;
  qp::Options options_;
  std::vector<qp::ActiveConstraint> warm_;
  std::vector<std::string> row_names_, bound_names_;
  std::string unknown_row_ = "unknown";

  // lambdaFromWrench's QP.
  qp::Problem fit_problem_;
  qp::Solver fit_solver_;

  JerkMpcStats stats_;
};

}  // namespace jolt::tray

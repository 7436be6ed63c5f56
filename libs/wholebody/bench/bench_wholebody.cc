// bench_wholebody: one whole-body control cycle of the mobile YuMi (n = 18; seed 003 section
// 2.2), next to today's Panda task-space QP cycle (configs/panda_reach.yaml, the controller of
// bench_controller) in the same run. Median and p99 over a closed-loop motion on the models'
// own dynamics, both hands and the Panda's hand following targets that circle, so the active
// sets change.
//
// Whole-body cycle = model update at the reference state + hand Jacobians and Jdot qd
//   + hierarchical IK at the acceleration level, 3 levels, warm-started:
//       0: joint position limits, 18 inequality rows (q + qd dt + qdd dt^2 / 2 within the
//          limits), velocity-limit bounds on qdd
//       1: both hands' poses (12 rows: xdd_d + Kd (v_d - v) + Kp e - Jdot qd)
//       2: posture (18 rows)
//   + integration of the reference (q_d, qd_d, qdd_d)
//   + model update at the measured state, base admittance, joint impedance (one RNEA)
//   + null-space hierarchy of the three tasks (W = M) and its torque combination.
//
//   build/bin/bench_wholebody [--cycles N]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "jolt/cli/arg_parser.h"
#include "jolt/config/config.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/qp/hierarchical.h"
#include "jolt/scene/scene_config.h"
#include "jolt/wholebody/base_admittance.h"
#include "jolt/wholebody/joint_impedance.h"
#include "jolt/wholebody/null_space.h"

namespace {

using namespace jolt;

constexpr double kDt = 1e-3;              // [s] control period
constexpr double kTaskStiffness = 100;    // [1/s^2] IK error dynamics
constexpr double kTaskDamping = 20;       // [1/s]
constexpr double kCircleRadius = 0.1;     // [m] hand targets
constexpr double kCircleFrequency = 0.5;  // [Hz]
constexpr int kWarmup = 500;
constexpr int kNumBase = 3;
constexpr double kTorsoCentring = 5.0;  // [Nm/rad]
constexpr double kJointDamping = 0.5;   // [Nm s/rad]

struct Stats {
  double median_us, p99_us;
};

Stats statistics(std::vector<double> samples) {
  std::sort(samples.begin(), samples.end());
  const size_t n = samples.size();
  return {samples[n / 2], samples[std::min(n - 1, n * 99 / 100)]};
}

double elapsedMicroseconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
      .count();
}

// Position + orientation error of a frame to a target (orientation as the rotation vector).
model::Vector6d poseError(const Eigen::Isometry3d& pose, const Eigen::Vector3d& position,
                          const Eigen::Matrix3d& orientation) {
  model::Vector6d e;
  e.head<3>() = position - pose.translation();
  const Eigen::AngleAxisd rotation(orientation * pose.rotation().transpose());
  e.tail<3>() = rotation.angle() * rotation.axis();
  return e;
}

class WholeBodyCycle {
 public:
  WholeBodyCycle()
      : model_(model::Model::fromUrdfFile(std::string(JOLT_ASSETS_DIR) + "/mobile_yumi.urdf")),
        reference_data_(model_),
        measured_data_(model_),
        n_(model_.nv()),
        solver_(n_, {{0, n_}, {12, 0}, {n_, 0}}),
        problem_(n_, {{0, n_}, {12, 0}, {n_, 0}}),
        admittance_(kNumBase, baseConfig()),
        impedance_(model_, {0, 1, 2}, impedanceConfig(n_ - kNumBase)),
        projection_(n_, {12, 2, 1}, wholebody::NullSpaceMetric::kDynamic),
        hands_{model_.frameId("yumi_contact_r"), model_.frameId("yumi_contact_l")},
        jacobian_(6, n_),
        hands_jacobian_(12, n_),
        torso_jacobian_(Eigen::MatrixXd::Zero(2, n_)),
        torques_(3, Eigen::VectorXd::Zero(n_)) {
    torso_ = model_.jointId("torso_joint");
    torso_jacobian_(0, torso_) = 1.0;
    torso_jacobian_(1, model_.jointId("base_yaw_joint")) = 1.0;
    projection_.setJacobian(1, torso_jacobian_);
    projection_.setJacobian(2, Eigen::MatrixXd::Identity(1, n_));  // projects nothing below it
    // The collision-free start of tests/sim test_velocity_servo (chain order 1 2 7 3 4 5 6).
    q_ = Eigen::VectorXd::Zero(n_);
    const double left[7] = {0.051, -1.014, 0.157, 0.658, -2.752, 0.385, 1.396};
    const double right[7] = {0.305, -1.069, -0.333, 0.504, -0.236, -0.383, 1.640};
    for (int i = 0; i < 7; ++i) {
      q_[4 + i] = left[i];
      q_[11 + i] = right[i];
    }
    qd_ = Eigen::VectorXd::Zero(n_);
    q_d_ = q_;
    qd_d_ = qd_;
    qdd_d_ = Eigen::VectorXd::Zero(n_);
    posture_ = q_;
    model::update(model_, reference_data_, q_d_, qd_d_);
    for (int h = 0; h < 2; ++h) {
      start_[h] = model::framePose(model_, reference_data_, hands_[h]);
    }
    problem_.levels[0].C.setIdentity();
    problem_.levels[2].A.setIdentity();
    qdd_base_ = Eigen::VectorXd::Zero(n_);
    tau_ = Eigen::VectorXd::Zero(n_);
  }

  int hqpIterations() const { return iterations_; }
  double maxHandError() const { return max_hand_error_; }          // IK reference vs target [m]
  double maxTrackingError() const { return max_tracking_error_; }  // |q_d - q|_inf [rad]
  int activeLimitCycles() const { return active_limit_cycles_; }
  int failures() const { return failures_; }

  // The timed part: the controller's work of one cycle.
  void controlCycle(int k) {
    inverseKinematics(k);
    control();
  }
  // The plant (not timed).
  void simulate() {
    const Eigen::VectorXd qdd = measured_data_.mass_matrix.ldlt().solve(tau_ - measured_data_.bias);
    qd_.tail(n_ - kNumBase) += qdd.tail(n_ - kNumBase) * kDt;
    qd_.head(kNumBase) = admittance_.velocity();  // the base servo, ideal
    q_ += qd_ * kDt;
  }

 private:
  static wholebody::BaseAdmittanceConfig baseConfig() {
    wholebody::BaseAdmittanceConfig config;
    config.inertia = {40.0, 40.0, 8.0};
    config.damping = {80.0, 80.0, 10.0};
    config.stiffness = {100.0, 100.0, 20.0};
    return config;
  }
  static wholebody::JointImpedanceConfig impedanceConfig(int m) {
    wholebody::JointImpedanceConfig config;
    config.stiffness.assign(m, 200.0);
    config.damping.assign(m, 20.0);
    config.inertia.assign(m, 0.5);
    return config;
  }

  void inverseKinematics(int k) {
    model::update(model_, reference_data_, q_d_, qd_d_);
    const double phase = 2.0 * M_PI * kCircleFrequency * k * kDt;
    const double omega = 2.0 * M_PI * kCircleFrequency;
    const Eigen::Vector3d offset(0.0, kCircleRadius * std::sin(phase),
                                 kCircleRadius * (std::cos(phase) - 1.0));
    model::Vector6d target_velocity = model::Vector6d::Zero();
    target_velocity.segment<2>(1) << kCircleRadius * omega * std::cos(phase),
        -kCircleRadius * omega * std::sin(phase);
    model::Vector6d target_acceleration = model::Vector6d::Zero();
    target_acceleration.segment<2>(1) = -omega * omega * offset.tail<2>();
    target_acceleration[2] -= omega * omega * kCircleRadius;  // the circle's centre is below
    qp::Level& hands = problem_.levels[1];
    for (int h = 0; h < 2; ++h) {
      model::frameJacobian(model_, reference_data_, hands_[h], jacobian_);
      const Eigen::Isometry3d pose = model::framePose(model_, reference_data_, hands_[h]);
      const model::Vector6d error =
          poseError(pose, start_[h].translation() + offset, start_[h].rotation());
      const model::Vector6d velocity = jacobian_ * qd_d_;
      if (k > kWarmup) max_hand_error_ = std::max(max_hand_error_, error.head<3>().norm());
      hands.A.middleRows(6 * h, 6) = jacobian_;
      hands.b.segment<6>(6 * h) = target_acceleration + kTaskStiffness * error +
                                  kTaskDamping * (target_velocity - velocity) -
                                  model::frameJdotQd(model_, reference_data_, hands_[h]);
    }
    // Joint limits: q + qd dt + qdd dt^2 / 2 in [q_min, q_max]; |qd + qdd dt| <= qd_max.
    const double half_dt2 = 0.5 * kDt * kDt;
    qp::Level& limits = problem_.levels[0];
    limits.l = (lower_ - q_d_ - qd_d_ * kDt) / half_dt2;
    limits.u = (upper_ - q_d_ - qd_d_ * kDt) / half_dt2;
    problem_.x_lower = (-velocity_limit_ - qd_d_) / kDt;
    problem_.x_upper = (velocity_limit_ - qd_d_) / kDt;
    problem_.levels[2].b = kTaskStiffness * (posture_ - q_d_) - kTaskDamping * qd_d_;
    const qp::HierarchicalResult& result = solver_.solve(problem_);
    failures_ += result.status != qp::Status::kOptimal;
    active_limit_cycles_ += result.levels[0].iterations > 0;
    for (const qp::LevelResult& level : result.levels) iterations_ += level.iterations;
    qdd_d_ = result.x;
    qd_d_ += qdd_d_ * kDt;
    q_d_ += qd_d_ * kDt;
  }

  void control() {
    model::update(model_, measured_data_, q_, qd_);
    max_tracking_error_ = std::max(max_tracking_error_, (q_d_ - q_).cwiseAbs().maxCoeff());
    admittance_.step(kDt, q_.head(kNumBase), q_d_.head(kNumBase), qd_d_.head(kNumBase),
                     qdd_d_.head(kNumBase), nullptr);
    qdd_base_.head(kNumBase) = admittance_.acceleration();
    const wholebody::ImpedanceInput input{&q_, &qd_, &q_d_, &qd_d_, &qdd_d_, &qdd_base_, nullptr};
    impedance_.compute(model_, measured_data_, input, &torques_[0]);
    // Below the impedance: a torso centring torque and joint damping, projected (W = M) so that
    // they never disturb the hands (nor the damping the torso).
    for (int h = 0; h < 2; ++h) {
      model::frameJacobian(model_, measured_data_, hands_[h], jacobian_);
      hands_jacobian_.middleRows(6 * h, 6) = jacobian_;
    }
    projection_.setJacobian(0, hands_jacobian_);
    torques_[1].setZero();
    torques_[1][torso_] = -kTorsoCentring * q_[torso_];
    torques_[2] = -kJointDamping * qd_;
    projection_.compute(measured_data_.mass_matrix);
    projection_.combine(torques_, &tau_);
  }

  model::Model model_;
  model::Data reference_data_, measured_data_;
  int n_;
  qp::HierarchicalSolver solver_;
  qp::HierarchicalProblem problem_;
  wholebody::BaseAdmittance admittance_;
  wholebody::JointImpedance impedance_;
  wholebody::NullSpaceHierarchy projection_;
  int hands_[2];
  Eigen::Isometry3d start_[2];
  model::Matrix6Xd jacobian_;
  Eigen::MatrixXd hands_jacobian_, torso_jacobian_;
  int torso_ = 0;
  std::vector<Eigen::VectorXd> torques_;
  Eigen::VectorXd q_, qd_, q_d_, qd_d_, qdd_d_, posture_, qdd_base_, tau_;
  Eigen::VectorXd lower_ = clampInfinite(model_.lowerPositionLimits(), -10.0);
  Eigen::VectorXd upper_ = clampInfinite(model_.upperPositionLimits(), 10.0);
  Eigen::VectorXd velocity_limit_ = model_.velocityLimits();
  int iterations_ = 0;
  int failures_ = 0;
  int active_limit_cycles_ = 0;
  double max_hand_error_ = 0.0, max_tracking_error_ = 0.0;

  static Eigen::VectorXd clampInfinite(Eigen::VectorXd v, double value) {
    for (int i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) v[i] = value;
    }
    return v;
  }
};

}  // namespace

int main(int argc, char** argv) {
  int cycles = 20000;
  cli::ArgParser parser("bench_wholebody",
                        "whole-body cycle of the mobile YuMi beside the Panda QP cycle");
  parser.option("--cycles", &cycles, "N", "timed cycles of each", cli::AtLeast(100));
  if (const int exit = parser.parseOrExitCode(argc, argv); exit >= 0) return exit;

  WholeBodyCycle whole_body;
  std::vector<double> whole_body_us;
  whole_body_us.reserve(cycles);
  for (int k = 0; k < cycles + kWarmup; ++k) {
    const auto start = std::chrono::steady_clock::now();
    whole_body.controlCycle(k);
    if (k >= kWarmup) whole_body_us.push_back(elapsedMicroseconds(start));
    whole_body.simulate();
  }

  // The Panda task-space QP cycle (the controller process's compute()).
  const config::Node root =
      config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/panda_reach.yaml");
  const control::ScenarioRobot robot = control::scenarioRobotFromConfig(root);
  const model::Model& panda = *robot.model;
  const int nv = panda.nv();
  control::JointHoldGains gains{Eigen::VectorXd::Zero(nv), Eigen::VectorXd::Constant(nv, 10.0)};
  const std::optional<scene::Scene> scene = scene::sceneFromConfig(root);
  auto controller = control::buildQpController(panda, root["controller"]["qp"], gains,
                                               robot.profile, scene ? &*scene : nullptr);
  auto* pose = controller->taskAs<control::EndEffectorPoseTask>("ee_pose");
  Eigen::VectorXd q = *robot.profile.home_q, qd = Eigen::VectorXd::Zero(nv), tau_previous;
  model::Data plant(panda);
  control::PoseReference target;
  target.orientation = Eigen::Quaterniond(0, 1, 0, 0);
  std::vector<double> panda_us;
  panda_us.reserve(cycles);
  for (int k = 0; k < cycles + kWarmup; ++k) {
    const double phase = 2.0 * M_PI * kCircleFrequency * k * kDt;
    target.position << 0.45 + 0.1 * std::cos(phase), -0.1 + 0.25 * std::sin(phase), 0.45;
    if (k > 0) pose->setReference(target);
    const auto start = std::chrono::steady_clock::now();
    const control::ControlResult& result = controller->compute(k * kDt, q, qd, tau_previous);
    if (k >= kWarmup) panda_us.push_back(elapsedMicroseconds(start));
    model::update(panda, plant, q, qd);
    qd += kDt * plant.mass_matrix.ldlt().solve(result.tau - plant.bias);
    q += kDt * qd;
    tau_previous = result.tau;
  }

  const Stats wb = statistics(whole_body_us);
  const Stats pq = statistics(panda_us);
  std::printf("bench_wholebody: %d cycles each (after %d warm-up)\n", cycles, kWarmup);
  std::printf("%-66s %9s %9s\n", "cycle", "median", "p99");
  std::printf("%-66s %7.1f us %6.1f us\n",
              "mobile YuMi whole body (n=18: HQP 3 levels + impedance + projection)", wb.median_us,
              wb.p99_us);
  std::printf("%-66s %7.1f us %6.1f us\n", "Panda task-space QP (configs/panda_reach.yaml)",
              pq.median_us, pq.p99_us);
  std::printf(
      "whole body: %.2f QP steps per cycle (3 levels), joint-limit rows active in %d cycles, %d "
      "failed cycles, hand reference error max %.1f mm, |q_d - q| max %.4f rad\n",
      static_cast<double>(whole_body.hqpIterations()) / (cycles + kWarmup),
      whole_body.activeLimitCycles(), whole_body.failures(), 1e3 * whole_body.maxHandError(),
      whole_body.maxTrackingError());
  std::printf("goal (issue 16): whole-body median < 60 us\n");
  return whole_body.failures() == 0 ? 0 : 1;
}

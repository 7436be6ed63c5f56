// jolt::tray::JerkMpc (seed 003 section 3, issue 19): the linearisation against the nonlinear
// step, closed loops of the MPC on its own model (the combined dynamics integrated at 1 kHz with
// the MPC's interpolated torques) on the panda_tray robot carrying the seed's cuboid, the
// non-sliding rows against the unconstrained tracker on a fast line, allocation, config errors.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/config/yaml_archive.h"
#include "jolt/model/model.h"
#include "jolt/model/robot_profile.h"
#include "jolt/test_assets/counting_allocator.h"
#include "jolt/tray/jerk_mpc.h"

namespace jolt::tray {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr char kTrayFrame[] = "tray_frame";
constexpr double kPlantDt = 1e-3;      // [s] the 1 kHz controller / plant step
constexpr double kSolvePeriod = 0.01;  // [s] the MPC at 100 Hz
constexpr double kLineLength = 0.65;   // [m] seed 003 section 4.4
constexpr double kSeedDuration = 1.5;  // [s]
constexpr double kFastDuration = 0.5;  // [s]
constexpr double kSettle = 1.0;        // [s] simulated after the line ends
// Distance of the plant's object wrench from the linearised contact wrench cone that counts as
// inside [N, Nm] (lambdaFromWrench's regularisation leaves ~1e-8).
constexpr double kConeTolerance = 1e-4;
// A closed loop whose joint speed exceeds this has left the model's range: stopped [rad/s].
constexpr double kDivergedSpeed = 10.0;

const model::Model& PandaTray() {
  static const model::Model model =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/panda_tray.urdf");
  return model;
}

// configs/robots/panda_tray.yaml's home_q: the tray level, facing up.
VectorXd HomeQ() {
  const model::RobotProfile profile = config::load<model::RobotProfile>(
      config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/robots/panda_tray.yaml"), {},
      {"mujoco"});
  return *profile.home_q;
}

// The seed's cuboid (ObjectConfig defaults = configs/scenes/panda_tray_scene.yaml's cuboid).
ObjectConfig SeedObject() { return ObjectConfig{}; }

// The line (choice: the seed's 0.65 m along world y, with the tray facing up as at home_q,
// centred in front of the robot, kLineOffset ahead of the home tray position, so that both ends
// are well inside the workspace): start and end of the object's centre.
constexpr double kLineOffset = 0.0;  // [m] along world x from the home object position
struct Line {
  Eigen::Vector3d start, end;
  Eigen::Quaterniond orientation;
  VectorXd start_q;  // the posture putting the object at `start` with `orientation`
};

const Line& SeedLine() {
  static const Line line = [] {
    CombinedDynamics d(PandaTray(), kTrayFrame, SeedObject());
    const VectorXd home = HomeQ();
    d.update(home, VectorXd::Zero(home.size()));
    const Eigen::Isometry3d pose = d.objectPose();
    const Eigen::Vector3d centre = pose.translation() + Eigen::Vector3d(kLineOffset, 0.0, 0.0);
    Line l;
    l.start = centre - Eigen::Vector3d(0.0, 0.5 * kLineLength, 0.0);
    l.end = centre + Eigen::Vector3d(0.0, 0.5 * kLineLength, 0.0);
    l.orientation = Eigen::Quaterniond(pose.linear());
    l.start_q = objectPosture(d, home, l.start, pose.linear());
    d.update(l.start_q, VectorXd::Zero(home.size()));
    EXPECT_LT((d.objectPose().translation() - l.start).norm(), 1e-9);
    return l;
  }();
  return line;
}

struct LoopResult {
  double max_position_error = 0.0;     // [m] object vs reference, every ms
  double max_orientation_error = 0.0;  // [rad]
  double final_position_error = 0.0;   // [m] at the end of the settling time
  double max_cone_distance = 0.0;      // [N] plant's F_o from the contact wrench cone
  double min_planned_lambda = 1e9;     // [N] the MPC's plans, nodes 1..N
  double max_torque_rate = 0.0;        // [Nm/s] of the applied torque, finite differences
  double max_acceleration = 0.0;       // [m/s^2] object, world
  int qp_failures = 0;
  double first_failure_time = -1.0;    // [s] of the first failed QP (-1: none)
  double first_violation_time = -1.0;  // [s] F_o first outside the cone (-1: never)
  bool diverged = false;               // stopped: the plant's |qd| left kDivergedSpeed
  double max_slack = 0.0;              // [N] non-sliding slack of the MPC's solutions
  double max_joint_slack = 0.0;        // [rad, rad/s]
  std::vector<double> solve_times;     // [s]
  std::vector<int> iterations;
};

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))];
}

// The MPC on its own model: the combined dynamics (a second instance) integrated with
// semi-implicit Euler at 1 kHz under torqueAt(t); the MPC re-solved every 10 ms from the plant's
// state, Lambda_0 from the plant's object wrench (the "measured" one).
LoopResult RunLine(const JerkMpcConfig& config, double duration) {
  const model::Model& model = PandaTray();
  JerkMpc mpc(model, kTrayFrame, SeedObject(), config);
  CombinedDynamics plant(model, kTrayFrame, SeedObject());
  const int nv = model.nv();
  const Line& seed = SeedLine();
  VectorXd q = seed.start_q, qd = VectorXd::Zero(nv), qdd(nv), tau(nv), previous_tau(nv);
  VectorXd lambda(mpc.numLambda());
  plant.update(q, qd);
  tau = plant.gravity();  // holding the tray at rest
  const QuinticLine line(seed.start, seed.end, seed.orientation, 0.0, duration);
  mpc.lambdaFromWrench(plant.objectWrench(tau), lambda);
  mpc.reset(0.0, q, qd, tau, lambda);
  LoopResult out;
  const int steps = static_cast<int>(std::lround((duration + kSettle) / kPlantDt));
  const int solve_every = static_cast<int>(std::lround(kSolvePeriod / kPlantDt));
  Eigen::Vector3d previous_velocity = Eigen::Vector3d::Zero();
  for (int i = 0; i <= steps; ++i) {
    const double t = i * kPlantDt;
    plant.update(q, qd);
    if (i % solve_every == 0) {
      if (i > 0) mpc.torqueAt(t, tau);
      mpc.lambdaFromWrench(plant.objectWrench(tau), lambda);
      mpc.setState(t, q, qd, tau, lambda);
      const JerkMpcStats& s = mpc.solve(line);
      out.solve_times.push_back(s.solve_time);
      out.iterations.push_back(s.qp_iterations);
      if (!s.applied && out.qp_failures++ == 0) out.first_failure_time = t;
      out.min_planned_lambda = std::min(out.min_planned_lambda, s.min_lambda);
      out.max_slack = std::max(out.max_slack, s.max_slack);
      out.max_joint_slack = std::max(out.max_joint_slack, s.max_joint_slack);
    }
    previous_tau = tau;
    mpc.torqueAt(t, tau);
    if (i > 0) {
      out.max_torque_rate =
          std::max(out.max_torque_rate, (tau - previous_tau).lpNorm<Eigen::Infinity>() / kPlantDt);
    }
    const Vector6d wrench = plant.objectWrench(tau);
    const double cone_distance = mpc.lambdaFromWrench(wrench, lambda);
    out.max_cone_distance = std::max(out.max_cone_distance, cone_distance);
    if (cone_distance > kConeTolerance && out.first_violation_time < 0) {
      out.first_violation_time = t;
    }
    const ObjectSample ref = line.sample(t);
    const Eigen::Isometry3d& pose = plant.objectPose();
    const double e_p = (pose.translation() - ref.position).norm();
    out.max_position_error = std::max(out.max_position_error, e_p);
    out.final_position_error = e_p;
    out.max_orientation_error = std::max(
        out.max_orientation_error,
        Eigen::AngleAxisd(ref.orientation.toRotationMatrix().transpose() * pose.linear()).angle());
    const Eigen::Vector3d velocity = pose.linear() * plant.objectTwist().head<3>();
    if (i > 0) {
      out.max_acceleration =
          std::max(out.max_acceleration, (velocity - previous_velocity).norm() / kPlantDt);
    }
    previous_velocity = velocity;
    plant.forwardDynamics(tau, qdd);
    qd += kPlantDt * qdd;
    q += kPlantDt * qd;
    if (!(qd.lpNorm<Eigen::Infinity>() < kDivergedSpeed)) {
      out.diverged = true;
      break;
    }
  }
  return out;
}

void Print(const char* name, const LoopResult& r) {
  std::vector<double> it(r.iterations.begin(), r.iterations.end());
  std::printf(
      "%s: max |e_p| %.2f mm, final %.2f mm, max |e_o| %.3f deg, cone distance max %.3g N, "
      "min planned Lambda %.4f N, slacks %.2g N %.2g, max |tau_dot| %.0f Nm/s, peak acc %.2f "
      "m/s^2, QP failures %d (first at %.3f s), first cone violation at %.3f s, diverged %d, "
      "solve median %.2f ms p99 %.2f ms max %.2f ms, QP iterations median %.0f max %.0f\n",
      name, 1e3 * r.max_position_error, 1e3 * r.final_position_error,
      r.max_orientation_error * 180.0 / M_PI, r.max_cone_distance, r.min_planned_lambda,
      r.max_slack, r.max_joint_slack, r.max_torque_rate, r.max_acceleration, r.qp_failures,
      r.first_failure_time, r.first_violation_time, r.diverged ? 1 : 0,
      1e3 * Percentile(r.solve_times, 0.5), 1e3 * Percentile(r.solve_times, 0.99),
      1e3 * Percentile(r.solve_times, 1.0), Percentile(it, 0.5), Percentile(it, 1.0));
}

TEST(JerkMpcClosedLoop, TracksTheSeedsLineWithoutSliding) {
  const LoopResult r = RunLine(JerkMpcConfig{}, kSeedDuration);
  Print("seed line T = 1.5 s", r);
  EXPECT_EQ(r.qp_failures, 0);
  // Measured 20.8 mm / 4.1 deg: the MPC lags the quintic (peak 1.67 m/s^2) because its
  // Lambda rows (pyramid of 4 edges, increments through W^+) admit less lateral acceleration,
  // and it tilts the tray to gain some (docs/tray.md "Jerk MPC").
  EXPECT_LT(r.max_position_error, 0.025);
  EXPECT_LT(r.final_position_error, 0.002);
  EXPECT_LT(r.max_orientation_error, 6.0 * M_PI / 180.0);
  EXPECT_LT(r.max_cone_distance, kConeTolerance);
  EXPECT_GT(r.min_planned_lambda, -1e-6);
  EXPECT_LE(r.max_torque_rate, JerkMpcConfig{}.torque_rate_limit * (1.0 + 1e-9));
}

TEST(JerkMpcClosedLoop, FastLineKeepsLambdaNonnegativeWhereTheUnconstrainedTrackerSlides) {
  const LoopResult mpc = RunLine(JerkMpcConfig{}, kFastDuration);
  Print("fast line T = 0.5 s, non-sliding rows", mpc);
  JerkMpcConfig unconstrained;
  unconstrained.non_sliding_rows = false;
  const LoopResult tracker = RunLine(unconstrained, kFastDuration);
  Print("fast line T = 0.5 s, no non-sliding rows", tracker);
  // The MPC: inside the cone throughout, every QP solved, and it arrives (later).
  EXPECT_LT(mpc.max_cone_distance, kConeTolerance);
  EXPECT_EQ(mpc.qp_failures, 0);
  EXPECT_FALSE(mpc.diverged);
  EXPECT_LT(mpc.final_position_error, 0.005);
  // The same MPC without the non-sliding rows leaves the cone (the object would slide), while
  // its QPs still succeed: the violation is the missing rows', not a failure's.
  EXPECT_GT(tracker.max_cone_distance, 100.0 * kConeTolerance);
  ASSERT_GE(tracker.first_violation_time, 0.0);
  if (tracker.first_failure_time >= 0.0) {
    EXPECT_LT(tracker.first_violation_time, tracker.first_failure_time);
  }
}

}  // namespace
}  // namespace jolt::tray

namespace jolt::tray {
namespace {

// (c) The condensed linearisation against the nonlinear discrete model: for inputs u^ + eps d,
// |x(u^ + eps d) - x(u^) - eps S d| must shrink as eps^2 (first-order exact), for the states
// and for Lambda, from a moving, loaded state.
TEST(JerkMpcLinearisation, MatchesFiniteDifferencesOfTheNonlinearRollout) {
  const model::Model& model = PandaTray();
  const JerkMpcConfig config;
  JerkMpc mpc(model, kTrayFrame, SeedObject(), config);
  const int nv = model.nv(), n = config.horizon, nl = mpc.numLambda();
  VectorXd q = SeedLine().start_q, qd(nv), lambda(nl);
  qd << 0.3, -0.2, 0.25, 0.3, -0.4, 0.35, -0.3;  // [rad/s]
  mpc.dynamics().update(q, qd);
  const VectorXd tau = mpc.dynamics().gravity() + VectorXd::Constant(nv, 0.5);
  mpc.lambdaFromWrench(mpc.dynamics().objectWrench(tau), lambda);
  mpc.reset(0.0, q, qd, tau, lambda);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  MatrixXd u(nv, n), d(nv, n);
  for (int i = 0; i < u.size(); ++i) {
    u.data()[i] = 20.0 * uniform(rng);   // [Nm/s] the nominal plan
    d.data()[i] = 100.0 * uniform(rng);  // [Nm/s] the direction
  }
  MatrixXd tau0(nv, n + 1), q0(nv, n + 1), qd0(nv, n + 1), l0(nl, n + 1);
  MatrixXd tau1 = tau0, q1 = q0, qd1 = qd0, l1 = l0;
  mpc.simulate(u, tau0, q0, qd0, l0);
  mpc.linearize(u);
  const MatrixXd sens = mpc.stateSensitivity(), lsens = mpc.lambdaSensitivity();
  const VectorXd dvec = Eigen::Map<const VectorXd>(d.data(), d.size());
  const VectorXd ds = sens * dvec, dl = lsens * dvec;
  double previous_state = 0, previous_lambda = 0;
  for (double eps : {1e-3, 5e-4, 2.5e-4}) {
    mpc.simulate(u + eps * d, tau1, q1, qd1, l1);
    double state_error = 0, lambda_error = 0, state_scale = 0, lambda_scale = 0;
    for (int k = 1; k <= n; ++k) {
      VectorXd dz(3 * nv);
      dz << tau1.col(k) - tau0.col(k), q1.col(k) - q0.col(k), qd1.col(k) - qd0.col(k);
      state_error = std::max(state_error, (dz - eps * ds.segment(3 * nv * k, 3 * nv)).norm());
      state_scale = std::max(state_scale, dz.norm());
      const VectorXd dlk = l1.col(k) - l0.col(k);
      lambda_error = std::max(lambda_error, (dlk - eps * dl.segment(nl * k, nl)).norm());
      lambda_scale = std::max(lambda_scale, dlk.norm());
    }
    std::printf(
        "eps %.4f: state change %.3g, linearisation error %.3g; Lambda change %.3g N, "
        "error %.3g N\n",
        eps, state_scale, state_error, lambda_scale, lambda_error);
    EXPECT_LT(state_error, 2e-2 * state_scale);
    EXPECT_LT(lambda_error, 2e-2 * lambda_scale);
    if (previous_state > 0) {
      // Second order: halving eps quarters the error (within 1.5x); the forward differences'
      // own error (~1e-6 relative) is below these.
      EXPECT_LT(state_error, previous_state / 2.5);
      EXPECT_LT(lambda_error, previous_lambda / 2.5);
    }
    previous_state = state_error;
    previous_lambda = lambda_error;
  }
  // tau is exactly linear in u (tau_dot = u).
  mpc.simulate(u + d, tau1, q1, qd1, l1);
  for (int k = 1; k <= n; ++k) {
    EXPECT_LT((tau1.col(k) - tau0.col(k) - ds.segment(3 * nv * k, nv)).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace jolt::tray

namespace jolt::tray {
namespace {

// The seed's Lambda equation: the model's stage increment of Lambda (the exact integral of
// W^+ F_o_dot) is dt times CombinedDynamics::lambdaRate for a small stage (first order in dt).
TEST(JerkMpcLinearisation, LambdaStepIsTheSeedsLambdaRateIntegrated) {
  const model::Model& model = PandaTray();
  JerkMpcConfig config;
  config.horizon = 1;
  const int nv = model.nv();
  VectorXd q = SeedLine().start_q, qd(nv);
  qd << 0.3, -0.2, 0.25, 0.3, -0.4, 0.35, -0.3;  // [rad/s]
  VectorXd u(nv);
  u << 40, -30, 20, 25, -5, 4, -3;  // [Nm/s]
  double previous = 0;
  for (double dt : {4e-3, 2e-3, 1e-3}) {
    config.dt = dt;
    JerkMpc mpc(model, kTrayFrame, SeedObject(), config);
    const int nl = mpc.numLambda();
    CombinedDynamics& d = mpc.dynamics();
    d.update(q, qd);
    const VectorXd tau = d.gravity() + VectorXd::Constant(nv, 0.5);
    VectorXd lambda(nl), rate(nl);
    mpc.lambdaFromWrench(d.objectWrench(tau), lambda);
    d.updateWrenchRate();
    d.lambdaRate(tau, u, rate);
    mpc.reset(0.0, q, qd, tau, lambda);
    MatrixXd t1(nv, 2), q1(nv, 2), qd1(nv, 2), l1(nl, 2);
    mpc.simulate(u, t1, q1, qd1, l1);
    const VectorXd step = (l1.col(1) - l1.col(0)) / dt;
    const double error = (step - rate).norm() / rate.norm();
    std::printf("dt %.0e s: |(Lambda_1 - Lambda_0) / dt - lambdaRate| / |lambdaRate| = %.3g\n", dt,
                error);
    EXPECT_LT(error, 0.05);
    if (previous > 0) {
      EXPECT_LT(error, previous / 1.5);  // first order in dt
    }
    previous = error;
  }
}

// No heap in the control cycle after construction (jerk_mpc.h, "Allocation").
TEST(JerkMpc, DoesNotAllocateInTheControlCycle) {
  const model::Model& model = PandaTray();
  JerkMpc mpc(model, kTrayFrame, SeedObject(), JerkMpcConfig{});
  const int nv = model.nv();
  const Line& seed = SeedLine();
  const QuinticLine line(seed.start, seed.end, seed.orientation, 0.0, kSeedDuration);
  VectorXd q = seed.start_q, qd = VectorXd::Zero(nv), tau(nv), lambda(mpc.numLambda());
  mpc.dynamics().update(q, qd);
  tau = mpc.dynamics().gravity();
  mpc.lambdaFromWrench(mpc.dynamics().objectWrench(tau), lambda);
  mpc.reset(0.0, q, qd, tau, lambda);
  mpc.solve(line);  // warm-up
  qd.setConstant(0.05);
  g_allocations = 0;
  g_count_allocations = true;
  double t = 0.0;
  for (int cycle = 1; cycle <= 5; ++cycle) {
    t = cycle * kSolvePeriod;
    mpc.torqueAt(t, tau);
    mpc.lambdaFromWrench(mpc.dynamics().objectWrench(tau), lambda);
    mpc.setState(t, q, qd, tau, lambda);
    mpc.solve(line);
    mpc.torqueAt(t + 0.5 * kPlantDt, tau);
    mpc.inputAt(t + 0.5 * kPlantDt, qd);
    qd.setConstant(0.05);
  }
  g_count_allocations = false;
  EXPECT_TRUE(mpc.stats().applied);
  EXPECT_EQ(g_allocations.load(), 0) << "largest " << g_largest_allocation.load() << " bytes";
}

// (d) Bad config values: the error names the key and the value.
void ExpectConfigError(const std::string& yaml, const std::string& key, const std::string& value) {
  try {
    const JerkMpcConfig c = config::load<JerkMpcConfig>(config::loadString(yaml, "mpc.yaml"));
    JerkMpc mpc(PandaTray(), kTrayFrame, SeedObject(), c);
    FAIL() << yaml << " accepted";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(key), std::string::npos) << what;
    EXPECT_NE(what.find(value), std::string::npos) << what;
  }
}

TEST(JerkMpcConfig, LoadsFromYamlAndNamesBadKeysAndValues) {
  const JerkMpcConfig c = config::load<JerkMpcConfig>(
      config::loadString("{horizon: 8, dt: 0.05, non_sliding_rows: false}", "mpc.yaml"));
  EXPECT_EQ(c.horizon, 8);
  EXPECT_EQ(c.dt, 0.05);
  EXPECT_FALSE(c.non_sliding_rows);
  EXPECT_EQ(c.torque_rate_limit, JerkMpcConfig{}.torque_rate_limit);  // default kept
  ExpectConfigError("{horizon: 0}", "horizon", "0");
  ExpectConfigError("{dt: -0.02}", "dt", "-0.02");
  ExpectConfigError("{torque_rate_limit: 0}", "torque_rate_limit", "0");
  ExpectConfigError("{input_weight: 0}", "input_weight", "0");
  ExpectConfigError("{velocity_limits: [1, 2, 3]}", "velocity_limits", "3");
  ExpectConfigError("{horizn: 10}", "horizn", "horizn");
}

TEST(JerkMpcConfig, ConstructorRejectsValuesFilledInCode) {
  const std::pair<const char*, JerkMpcConfig> cases[] = {
      {"horizon",
       [] {
         JerkMpcConfig c;
         c.horizon = -3;
         return c;
       }()},
      {"dt",
       [] {
         JerkMpcConfig c;
         c.dt = std::nan("");
         return c;
       }()},
      {"position_weight",
       [] {
         JerkMpcConfig c;
         c.position_weight = -1;
         return c;
       }()},
      {"lambda_margin",
       [] {
         JerkMpcConfig c;
         c.lambda_margin = -0.1;
         return c;
       }()},
      {"input_step_limit",
       [] {
         JerkMpcConfig c;
         c.input_step_limit = 0;
         return c;
       }()},
  };
  for (const auto& [key, c] : cases) {
    try {
      JerkMpc mpc(PandaTray(), kTrayFrame, SeedObject(), c);
      FAIL() << key << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  JerkMpc mpc(PandaTray(), kTrayFrame, SeedObject(), JerkMpcConfig{});
  VectorXd q = HomeQ();
  q[2] = std::nan("");
  try {
    mpc.reset(0.0, q, VectorXd::Zero(7), VectorXd::Zero(7), VectorXd::Zero(mpc.numLambda()));
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("q[2]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jolt::tray

namespace jolt::tray {
namespace {

// How conservative the seed's Lambda rows are at rest on a level tray: the largest lateral
// acceleration a (along y_O, an edge direction) that Lambda_0 + W^+ (F_o(a) - F_o(0)) >= 0 admits
// (Lambda_0 the least-norm non-negative one, as lambdaFromWrench gives), against the largest for
// which some Lambda >= 0 realises F_o(a) (the contact wrench cone of the pyramid, mu g for an
// edge direction). The closed loops' lag on the seed line comes from the gap.
TEST(JerkMpcNonSliding, RowsAdmitLessLateralAccelerationThanTheWrenchCone) {
  JerkMpc mpc(PandaTray(), kTrayFrame, SeedObject(), JerkMpcConfig{});
  TrayObject& object = mpc.dynamics().object();
  const double m = SeedObject().mass, g = 9.81;
  auto wrench = [&](double a) {
    Vector6d f = Vector6d::Zero();
    f[1] = m * a;
    f[2] = m * g;
    return f;
  };
  VectorXd lambda0(mpc.numLambda()), lambda(mpc.numLambda());
  mpc.lambdaFromWrench(wrench(0.0), lambda0);
  auto rows_hold = [&](double a) {
    lambda = lambda0 + object.wrenchPseudoInverse() * (wrench(a) - wrench(0.0));
    return lambda.minCoeff() >= 0.0;
  };
  auto in_cone = [&](double a) { return object.nonnegativeLambda(wrench(a), lambda); };
  auto largest = [](const auto& admits) {
    double lo = 0.0, hi = 10.0;  // [m/s^2]
    for (int i = 0; i < 60; ++i) (admits(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
    return lo;
  };
  const double rows = largest(rows_hold), cone = largest(in_cone);
  std::printf(
      "largest lateral acceleration at rest: Lambda rows %.3f m/s^2, wrench cone %.3f "
      "m/s^2 (mu g = %.3f)\n",
      rows, cone, SeedObject().friction * g);
  EXPECT_NEAR(cone, SeedObject().friction * g, 1e-6);
  EXPECT_LE(rows, cone + 1e-9);
}

}  // namespace
}  // namespace jolt::tray

namespace jolt::tray {
namespace {

// The torque-rate bounds bind: with a limit below what the seed line uses (57 Nm/s at the
// default), the applied torque's rate stays within it, without sliding.
TEST(JerkMpcClosedLoop, TorqueRateLimitBindsAndHolds) {
  JerkMpcConfig config;
  constexpr double kLimit = 20.0;  // [Nm/s]
  config.torque_rate_limit = kLimit;
  const LoopResult r = RunLine(config, kSeedDuration);
  Print("seed line, torque rate limit 20 Nm/s", r);
  EXPECT_EQ(r.qp_failures, 0);
  EXPECT_LE(r.max_torque_rate, kLimit * (1.0 + 1e-9));
  EXPECT_GT(r.max_torque_rate, 0.99 * kLimit);  // it binds
  EXPECT_LT(r.max_cone_distance, kConeTolerance);
  // Measured 49.7 mm; still 29.7 mm off 1 s after the line's end (the slower torque makes the
  // settling slow; not investigated).
  EXPECT_LT(r.max_position_error, 0.06);
}

// Every QP row and bound has its own name (jerk_mpc.h, "QP rows").
TEST(JerkMpc, NamesEveryRowAndBound) {
  JerkMpc mpc(PandaTray(), kTrayFrame, SeedObject(), JerkMpcConfig{});
  const qp::Problem& p = mpc.problem();
  std::vector<std::string> names;
  for (int i = 0; i < p.numInequalities(); ++i) {
    names.push_back(mpc.rowName({qp::ConstraintType::kInequality, i, qp::Side::kLower}));
  }
  for (int i = 0; i < p.numVariables(); ++i) {
    names.push_back(mpc.rowName({qp::ConstraintType::kBound, i, qp::Side::kLower}));
  }
  EXPECT_EQ(names.front(), "non_sliding[k=1][c=0,e=0]");
  EXPECT_EQ(names[mpc.numLambda()], "joint_position_lower[k=1][panda_joint1]");
  EXPECT_EQ(names[p.numInequalities()], "torque_rate[k=0][panda_joint1]");
  EXPECT_EQ(names.back(), "slack_joint_state[k=12]");
  std::vector<std::string> sorted = names;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  EXPECT_EQ(mpc.rowName({qp::ConstraintType::kEquality, 0, qp::Side::kEqual}), "unknown");
}

}  // namespace
}  // namespace jolt::tray

// The compliant whole-body controller (jolt/wholebody/whole_body_controller.h) in closed loop on
// the mobile YuMi's rigid-body dynamics, the base an ideal velocity servo: a 20 N push on the
// right hand for 0.5 s, identified from the joint-space error response, matches the designed
// M_d, D_d, K_d loop (natural frequency and damping within 10%) with tau_ext from the momentum
// observer and with tau_ext ignored; a push on the base makes it yield as M_adm, D_adm
// predict. (Issue 16 "Compliance"; the same in MuJoCo is the scenario's job.)
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/joint_position_limit.h"
#include "jolt/control/kinds/joint_velocity_limit.h"
#include "jolt/control/kinds/posture_task.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/test_assets/mobile_yumi.h"
#include "jolt/wholebody/whole_body_controller.h"

namespace jolt::wholebody {
namespace {

const std::string kAssets = std::string(JOLT_BINARY_DIR) + "/assets/";
constexpr double kDt = 1e-3;
constexpr int kNumBase = 3;
// Every upper-body joint gets the same designed loop: M_d,i = the joint's own inertia m_ii at the
// start (so M_d M_qq^-1 stays near I: with M_d far above m_ii the observer's lag is amplified by
// M_d / m_ii and the "measured" loop rings), K_i = M_d,i w^2, D_i = 2 zeta sqrt(K_i M_d,i).
constexpr double kNaturalFrequency = 20.0;  // [rad/s]
constexpr double kDampingRatio = 0.7;
constexpr double kPushForce = 20.0;    // [N] (issue 16)
constexpr double kPushStart = 0.5;     // [s]
constexpr double kPushDuration = 0.5;  // [s] (issue 16)
constexpr double kRunTime = 2.5;       // [s]
constexpr double kResponseTolerance = 0.10;
struct Push {
  std::string frame;
  Eigen::Vector3d force;  // world [N], applied at the frame origin
};

// Samples of the run, per upper-body joint: e, e_dot, e_dd and the input of the designed loop.
struct Response {
  std::vector<Eigen::VectorXd> e, e_dot, e_dd, input;
  std::vector<Eigen::VectorXd> base_velocity;
  std::vector<double> time;
};

class CompliantWholeBody : public ::testing::Test {
 protected:
  CompliantWholeBody()
      : model_(model::Model::fromUrdfFile(kAssets + "mobile_yumi.urdf")), n_(model_.nv()) {
    right_ = std::make_unique<control::EndEffectorPoseTask>("right_hand", model_,
                                                            model_.frameId("yumi_contact_r"));
    left_ = std::make_unique<control::EndEffectorPoseTask>("left_hand", model_,
                                                           model_.frameId("yumi_contact_l"));
    posture_ = std::make_unique<control::PostureTask>("posture", model_);
    const Eigen::VectorXd deceleration = Eigen::VectorXd::Constant(n_, 20.0);
    limits_ = std::make_unique<control::JointPositionLimit>(model_, 0.05, 5.0, deceleration);
    velocity_ = std::make_unique<control::JointVelocityLimit>(model_, model_.velocityLimits(),
                                                              deceleration);
    start_ = test_assets::mobileYumiHome();
    posture_->setReference(start_);
    posture_->setGains(Eigen::VectorXd::Constant(n_, 25.0), Eigen::VectorXd::Constant(n_, 10.0));
    model::Data data(model_);
    model::forwardKinematics(model_, data, start_);
    for (control::EndEffectorPoseTask* hand : {right_.get(), left_.get()}) {
      const Eigen::Isometry3d pose = model::framePose(model_, data, hand->frame());
      control::PoseReference reference;
      reference.position = pose.translation();
      reference.orientation = Eigen::Quaterniond(pose.rotation());
      hand->setReference(reference);
    }
    ik_ = std::make_unique<WholeBodyIk>(
        model_,
        std::vector<IkLevel>{
            {"hands", {right_.get(), left_.get()}, {limits_.get(), velocity_.get()}},
            {"posture", {posture_.get()}, {}}},
        kDt);
  }

  WholeBodyControlConfig config(ExternalTorqueUse use, bool base_yields) const {
    WholeBodyControlConfig c;
    const int m = n_ - kNumBase;
    model::Data data(model_);
    const Eigen::MatrixXd& M = model::massMatrix(model_, data, start_);
    for (int i = 0; i < m; ++i) {
      const double inertia = M(kNumBase + i, kNumBase + i);
      const double stiffness = inertia * kNaturalFrequency * kNaturalFrequency;
      c.impedance.inertia.push_back(inertia);
      c.impedance.stiffness.push_back(stiffness);
      c.impedance.damping.push_back(2.0 * kDampingRatio * std::sqrt(stiffness * inertia));
    }
    c.impedance.external_torque = use;
    c.admittance.inertia = {kBaseInertia, kBaseInertia, kBaseYawInertia};
    c.admittance.damping = {kBaseDamping, kBaseDamping, kBaseYawDamping};
    // The base holds its reference during a hand push; it is a pure admittance when it yields.
    if (!base_yields) c.admittance.stiffness = {1e3, 1e3, 1e3};
    c.base_external_from_observer = base_yields;
    c.observer_gain = 1000.0;
    return c;
  }

  // Closed loop: the upper body on M qdd + h = tau + J^T F, the base following its velocity
  // command exactly (an ideal servo; its joint torque is what that takes: the "measured" torque
  // the observer reads on the base joints).
  Response run(const WholeBodyControlConfig& c, const Push& push) {
    WholeBodyController controller(model_, ik_.get(), {0, 1, 2}, c, kDt);
    Eigen::VectorXd q = start_, qd = Eigen::VectorXd::Zero(n_),
                    tau_measured = Eigen::VectorXd::Zero(n_);
    controller.reset(q, qd);
    model::Data data(model_);
    model::Matrix6Xd J(6, n_);
    const int frame = model_.frameId(push.frame);
    Response response;
    const int steps = static_cast<int>(kRunTime / kDt);
    for (int k = 0; k < steps; ++k) {
      const double t = k * kDt;
      const WholeBodyController::Command& command =
          controller.compute(t, q, qd, tau_measured, tau_measured);
      model::update(model_, data, q, qd);
      model::frameJacobian(model_, data, frame, J);
      const bool pushing = t >= kPushStart && t < kPushStart + kPushDuration;
      const Eigen::VectorXd applied = pushing
                                          ? Eigen::VectorXd(J.topRows(3).transpose() * push.force)
                                          : Eigen::VectorXd::Zero(n_);
      // Base: qdd_b realises the velocity command in one step.
      Eigen::VectorXd qdd = Eigen::VectorXd::Zero(n_);
      for (int b = 0; b < kNumBase; ++b) qdd[b] = (command.base_velocity[b] - qd[b]) / kDt;
      const Eigen::MatrixXd& M = data.mass_matrix;
      const int m = n_ - kNumBase;
      const Eigen::VectorXd rhs = command.tau.tail(m) + applied.tail(m) - data.bias.tail(m) -
                                  M.bottomLeftCorner(m, kNumBase) * qdd.head(kNumBase);
      qdd.tail(m) = M.bottomRightCorner(m, m).ldlt().solve(rhs);
      // The joint torques that acted: the commanded ones, and on the base what the servo took.
      tau_measured = command.tau;
      tau_measured.head(kNumBase) = (M * qdd + data.bias - applied).head(kNumBase);
      // Record the designed loop's variables (e = q_d - q, upper body).
      const Eigen::VectorXd load = -applied.tail(m);  // the seed's tau_ext
      Eigen::VectorXd input = load;
      if (c.impedance.external_torque == ExternalTorqueUse::kIgnored) {
        const Eigen::VectorXd desired_inertia =
            Eigen::Map<const Eigen::VectorXd>(c.impedance.inertia.data(), m);
        input = desired_inertia.cwiseProduct(M.bottomRightCorner(m, m).ldlt().solve(load));
      }
      response.time.push_back(t);
      response.e.push_back((controller.ik().q() - q).tail(m));
      response.e_dot.push_back((controller.ik().qd() - qd).tail(m));
      response.e_dd.push_back((controller.ik().qdd() - qdd).tail(m));
      response.input.push_back(input);
      response.base_velocity.push_back(qd.head(kNumBase));
      qd += qdd * kDt;
      q += qd * kDt;
    }
    return response;
  }

  static constexpr double kBaseInertia = 40.0, kBaseYawInertia = 8.0;   // M_adm
  static constexpr double kBaseDamping = 80.0, kBaseYawDamping = 10.0;  // D_adm

  model::Model model_;
  int n_;
  std::unique_ptr<control::EndEffectorPoseTask> right_, left_;
  std::unique_ptr<control::PostureTask> posture_;
  std::unique_ptr<control::JointPositionLimit> limits_;
  std::unique_ptr<control::JointVelocityLimit> velocity_;
  std::unique_ptr<WholeBodyIk> ik_;
  Eigen::VectorXd start_;
};

// Fits M_d e_dd + D e_dot + K e = M_d u per joint as e_dd = a1 e_dot + a0 e + b u (least
// squares over the run): natural frequency sqrt(-a0), damping ratio -a1 / (2 sqrt(-a0)).
struct Identified {
  int joint = -1;  // upper-body index
  double natural_frequency = 0.0, damping_ratio = 0.0, input_gain = 0.0, peak_error = 0.0;
  // Peak of the designed loop's response to the joint's own input (e_dd = u / M_d - 2 zeta w
  // e_dot - w^2 e, integrated like the plant): how much the push drives this joint directly.
  double designed_peak = 0.0;
};

std::vector<Identified> identify(const Response& response, const Eigen::VectorXd& inertia) {
  const int samples = static_cast<int>(response.e.size());
  const int m = static_cast<int>(response.e.front().size());
  std::vector<Identified> fits;
  for (int j = 0; j < m; ++j) {
    Identified fit;
    fit.joint = j;
    for (const Eigen::VectorXd& e : response.e)
      fit.peak_error = std::max(fit.peak_error, std::abs(e[j]));
    Eigen::MatrixXd X(samples, 3);
    Eigen::VectorXd y(samples);
    for (int s = 0; s < samples; ++s) {
      X(s, 0) = response.e_dot[s][j];
      X(s, 1) = response.e[s][j];
      X(s, 2) = response.input[s][j];
      y[s] = response.e_dd[s][j];
    }
    const Eigen::Vector3d a = X.colPivHouseholderQr().solve(y);
    double e = 0.0, e_dot = 0.0;
    for (int s = 0; s < samples; ++s) {
      const double e_dd = response.input[s][j] / inertia[j] -
                          2.0 * kDampingRatio * kNaturalFrequency * e_dot -
                          kNaturalFrequency * kNaturalFrequency * e;
      e_dot += e_dd * kDt;
      e += e_dot * kDt;
      fit.designed_peak = std::max(fit.designed_peak, std::abs(e));
    }
    fit.natural_frequency = std::sqrt(std::max(0.0, -a[1]));
    fit.damping_ratio = fit.natural_frequency > 0.0 ? -a[0] / (2.0 * fit.natural_frequency) : 0.0;
    fit.input_gain = a[2];
    fits.push_back(fit);
  }
  return fits;
}

// Joints the push drives (designed response to their own input) by more than this are
// identified and checked [rad]. The others move only through coupling (with tau_ext measured:
// the observer's lag times M_d M_qq^-1, large for the wrists), which the designed per-joint loop
// does not describe; their motion is printed.
constexpr double kExcitedJoint = 0.01;

struct Variant {
  ExternalTorqueUse use;
  const char* name;
};

class HandPush : public CompliantWholeBody, public ::testing::WithParamInterface<Variant> {};

TEST_P(HandPush, TheErrorResponseIsTheDesignedImpedance) {
  const Response response = run(config(GetParam().use, /*base_yields=*/false),
                                {"yumi_contact_r", Eigen::Vector3d(0.0, 0.0, -kPushForce)});
  int checked = 0;
  const WholeBodyControlConfig used = config(GetParam().use, false);
  const Eigen::VectorXd inertia = Eigen::Map<const Eigen::VectorXd>(used.impedance.inertia.data(),
                                                                    used.impedance.inertia.size());
  for (const Identified& fit : identify(response, inertia)) {
    if (fit.designed_peak < kExcitedJoint) {
      if (fit.peak_error > 1e-3)
        std::printf(
            "%s: joint %d not driven by the push (designed peak %.4f rad), moved %.4f rad\n",
            GetParam().name, fit.joint + kNumBase, fit.designed_peak, fit.peak_error);
      continue;
    }
    ++checked;
    std::printf(
        "%s: joint %d peak error %.4f rad, natural frequency %.3f rad/s (designed %.3f), "
        "damping ratio %.3f (designed %.3f)\n",
        GetParam().name, fit.joint + kNumBase, fit.peak_error, fit.natural_frequency,
        kNaturalFrequency, fit.damping_ratio, kDampingRatio);
    EXPECT_NEAR(fit.natural_frequency, kNaturalFrequency, kResponseTolerance * kNaturalFrequency)
        << "joint " << fit.joint + kNumBase;
    EXPECT_NEAR(fit.damping_ratio, kDampingRatio, kResponseTolerance * kDampingRatio)
        << "joint " << fit.joint + kNumBase;
  }
  EXPECT_GE(checked, 3);  // the push deflected the arm
  // The arm returns to its reference after the push.
  EXPECT_LT(response.e.back().cwiseAbs().maxCoeff(), 1e-3);
}

INSTANTIATE_TEST_SUITE_P(Variants, HandPush,
                         ::testing::Values(Variant{ExternalTorqueUse::kMeasured, "measured"},
                                           Variant{ExternalTorqueUse::kIgnored, "ignored"}),
                         [](const auto& info) { return std::string(info.param.name); });

// A 20 N push along x on the base (K_adm = 0): its velocity follows F / D (1 - e^{-t D / M})
// within 10% (the observer's lag and the upper body's reaction are what can spoil it).
// The friction observer in the cycle: a constant drive loss (applied - measured) is taken up
// as the correction the command carries; once the drives brake, the correction is forgotten
// (the brake's torque is not friction) and starts again from 0.
TEST_F(CompliantWholeBody, TheFrictionCorrectionFollowsTheDrivesLossAndIsForgottenWhileBraking) {
  constexpr double kLoss = 0.1;  // [Nm] per torque-driven joint
  WholeBodyControlConfig c = config(ExternalTorqueUse::kIgnored, false);
  c.friction_observer.bandwidth = 1000.0;
  WholeBodyController controller(model_, ik_.get(), {0, 1, 2}, c, kDt);
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(n_);
  controller.reset(start_, qd);
  Eigen::VectorXd measured = Eigen::VectorXd::Zero(n_);
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd applied = measured + Eigen::VectorXd::Constant(n_, kLoss);
    controller.compute(k * kDt, start_, qd, measured, applied);
  }
  for (int j = 0; j < n_; ++j) {
    EXPECT_NEAR(controller.frictionCorrection()[j], j < kNumBase ? 0.0 : kLoss, 1e-9) << j;
  }
  controller.setDrivesObeyed(false);
  controller.compute(50 * kDt, start_, qd, measured, Eigen::VectorXd::Constant(n_, 5.0));
  EXPECT_EQ(controller.frictionCorrection().norm(), 0.0);
}

TEST_F(CompliantWholeBody, TheBaseYieldsAsTheAdmittancePredicts) {
  const Response response = run(config(ExternalTorqueUse::kMeasured, /*base_yields=*/true),
                                {"base_link", Eigen::Vector3d(kPushForce, 0.0, 0.0)});
  double worst = 0.0;
  const double steady = kPushForce / kBaseDamping;
  for (std::size_t s = 0; s < response.time.size(); ++s) {
    const double t = response.time[s] - kPushStart;
    if (t < 0.1 || t > kPushDuration) continue;  // past the observer's rise
    const double predicted = steady * (1.0 - std::exp(-t * kBaseDamping / kBaseInertia));
    worst = std::max(worst, std::abs(response.base_velocity[s][0] - predicted) / steady);
  }
  std::printf("base push: worst velocity deviation %.1f%% of F/D = %.3f m/s\n", 100.0 * worst,
              steady);
  EXPECT_LT(worst, kResponseTolerance);
}

}  // namespace
}  // namespace jolt::wholebody

// jolt::wholebody on the mobile YuMi (n = 18): the null-space hierarchy against the definitions
// of static and dynamic consistency, the joint impedance against the closed loops seed 003
// section 2.2.3 derives (on the model's own dynamics), the base admittance against the exact
// solution of its ODE, and the allocation guarantees.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "jolt/config/config.h"
#include "jolt/control/kinds/ee_pose_task.h"
#include "jolt/control/kinds/joint_position_limit.h"
#include "jolt/control/kinds/posture_task.h"
#include "jolt/control/yaml/controller_config.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/test_assets/counting_allocator.h"
#include "jolt/test_assets/mobile_yumi.h"
#include "jolt/wholebody/base_admittance.h"
#include "jolt/wholebody/joint_impedance.h"
#include "jolt/wholebody/null_space.h"
#include "jolt/wholebody/whole_body_controller.h"

namespace jolt::wholebody {
namespace {

using model::Data;
using model::Model;

const std::string kAssets = std::string(JOLT_BINARY_DIR) + "/assets/";
// Priority: a lower task changes what a higher one gets by less than this (issue 16).
constexpr double kPriorityTolerance = 1e-9;
constexpr int kNumBaseJoints = 3;

class MobileYumi : public ::testing::Test {
 protected:
  MobileYumi() : model_(Model::fromUrdfFile(kAssets + "mobile_yumi.urdf")), data_(model_) {}

  int n() const { return model_.nv(); }

  // A random state inside the joint limits (the base anywhere near the origin).
  void randomState(std::mt19937& rng) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    q_ = Eigen::VectorXd(n());
    qd_ = Eigen::VectorXd(n());
    const Eigen::VectorXd lo = model_.lowerPositionLimits(), hi = model_.upperPositionLimits();
    for (int j = 0; j < n(); ++j) {
      const double a = std::isfinite(lo[j]) ? lo[j] : -1.0;
      const double b = std::isfinite(hi[j]) ? hi[j] : 1.0;
      q_[j] = a + (b - a) * (0.1 + 0.8 * unit(rng));
      qd_[j] = 0.5 * normal(rng);
    }
    model::update(model_, data_, q_, qd_);
  }

  Eigen::MatrixXd frameJacobian(const std::string& frame) {
    model::Matrix6Xd J(6, n());
    model::frameJacobian(model_, data_, model_.frameId(frame), J);
    return J;
  }

  // Task stack of the benchmark: right hand pose, left hand pose, torso + base heading.
  std::vector<Eigen::MatrixXd> taskJacobians() {
    Eigen::MatrixXd torso = Eigen::MatrixXd::Zero(2, n());
    torso(0, model_.jointId("torso_joint")) = 1.0;
    torso(1, model_.jointId("base_yaw_joint")) = 1.0;
    return {frameJacobian("yumi_contact_r"), frameJacobian("yumi_contact_l"), torso};
  }

  Model model_;
  Data data_;
  Eigen::VectorXd q_, qd_;
};

Eigen::VectorXd randomVector(int size, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) v[i] = normal(rng);
  return v;
}

NullSpaceHierarchy buildHierarchy(const std::vector<Eigen::MatrixXd>& jacobians, int n,
                                  NullSpaceMetric metric, const Eigen::MatrixXd& mass) {
  std::vector<int> rows;
  for (const Eigen::MatrixXd& J : jacobians) rows.push_back(static_cast<int>(J.rows()));
  NullSpaceHierarchy hierarchy(n, rows, metric);
  for (int i = 0; i < static_cast<int>(jacobians.size()); ++i) {
    hierarchy.setJacobian(i, jacobians[i]);
  }
  hierarchy.compute(mass);
  return hierarchy;
}

// Static consistency (W = I): J_j N_i = 0 for every task j above i, so the projected torque
// produces no static task force F_j = (J_j J_j^T)^-1 J_j tau on the tasks above.
TEST_F(MobileYumi, StaticProjectionIsStaticallyConsistent) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 20; ++trial) {
    randomState(rng);
    const std::vector<Eigen::MatrixXd> J = taskJacobians();
    const NullSpaceHierarchy h =
        buildHierarchy(J, n(), NullSpaceMetric::kStatic, data_.mass_matrix);
    ASSERT_EQ(h.rankDeficientFrom(), 3);
    for (int i = 1; i < 3; ++i) {
      for (int j = 0; j < i; ++j) {
        EXPECT_LT((J[j] * h.projector(i)).norm(), kPriorityTolerance) << i << " above " << j;
        const Eigen::VectorXd tau = randomVector(n(), rng);
        const Eigen::VectorXd force =
            (J[j] * J[j].transpose()).ldlt().solve(J[j] * h.projector(i) * tau);
        EXPECT_LT(force.norm(), kPriorityTolerance * (1.0 + tau.norm()));
      }
    }
  }
}

// Dynamic consistency (W = M): J_j M^-1 N_i = 0, so a lower task's torque adds no acceleration
// to any task above: adding it changes their accelerations by < 1e-9.
TEST_F(MobileYumi, DynamicProjectionIsDynamicallyConsistent) {
  std::mt19937 rng(19);
  for (int trial = 0; trial < 20; ++trial) {
    randomState(rng);
    const std::vector<Eigen::MatrixXd> J = taskJacobians();
    const Eigen::MatrixXd& M = data_.mass_matrix;
    const NullSpaceHierarchy h = buildHierarchy(J, n(), NullSpaceMetric::kDynamic, M);
    const Eigen::LLT<Eigen::MatrixXd> m_llt(M);
    std::vector<Eigen::VectorXd> torques = {randomVector(n(), rng), randomVector(n(), rng),
                                            Eigen::VectorXd::Zero(n())};
    Eigen::VectorXd two_tasks, three_tasks;
    h.combine(torques, &two_tasks);
    torques[2] = 10.0 * randomVector(n(), rng);
    h.combine(torques, &three_tasks);
    for (int j = 0; j < 2; ++j) {
      const Eigen::VectorXd change = J[j] * m_llt.solve(three_tasks - two_tasks);
      EXPECT_LT(change.norm(), kPriorityTolerance * (1.0 + torques[2].norm())) << "task " << j;
      EXPECT_LT((J[j] * m_llt.solve(h.projector(2))).norm(), kPriorityTolerance);
    }
    // The third task does act (the test would be empty otherwise).
    EXPECT_GT((three_tasks - two_tasks).norm(), 1e-3);
  }
}

// The seed's literal recursion N_i = N_{i-1} (I - J_{i-1}^T (J_{i-1} W^+)^T) projects out only
// the task right above: the third task disturbs the second. The augmented form does not.
TEST_F(MobileYumi, TheSeedsSuccessiveProjectionIsNotStrictFromThreeTasks) {
  std::mt19937 rng(23);
  randomState(rng);
  const std::vector<Eigen::MatrixXd> J = taskJacobians();
  const Eigen::MatrixXd& M = data_.mass_matrix;
  const Eigen::MatrixXd Minv = M.inverse();
  auto factor = [&](const Eigen::MatrixXd& Jt) {
    const Eigen::MatrixXd pinv = Minv * Jt.transpose() * (Jt * Minv * Jt.transpose()).inverse();
    return Eigen::MatrixXd(Eigen::MatrixXd::Identity(n(), n()) - Jt.transpose() * pinv.transpose());
  };
  const Eigen::MatrixXd N2 = factor(J[0]);
  const Eigen::MatrixXd N3_successive = N2 * factor(J[1]);
  const NullSpaceHierarchy h = buildHierarchy(J, n(), NullSpaceMetric::kDynamic, M);
  EXPECT_LT((h.projector(1) - N2).norm(), 1e-9 * N2.norm());  // the same for two tasks
  EXPECT_GT((J[1] * Minv * N3_successive).norm(), 1e-3);
  EXPECT_LT((J[1] * Minv * h.projector(2)).norm(), kPriorityTolerance);
}

// A task that repeats one above it cannot be projected out: everything below gets no torque,
// the tasks above are untouched.
TEST_F(MobileYumi, DependentTasksSilenceTheLevelsBelowThem) {
  std::mt19937 rng(29);
  randomState(rng);
  std::vector<Eigen::MatrixXd> J = taskJacobians();
  J[1] = J[0];
  const NullSpaceHierarchy h = buildHierarchy(J, n(), NullSpaceMetric::kDynamic, data_.mass_matrix);
  EXPECT_EQ(h.rankDeficientFrom(), 2);
  EXPECT_GT(h.projector(1).norm(), 1.0);
  EXPECT_EQ(h.projector(2).norm(), 0.0);
}

// The upper-body accelerations of the seed's dynamics (1) under torque tau, load tau_ext and the
// base accelerations qdd_b the servo realises.
Eigen::VectorXd upperBodyAcceleration(const Model& model, Data& data, const Eigen::VectorXd& q,
                                      const Eigen::VectorXd& qd, const Eigen::VectorXd& tau,
                                      const Eigen::VectorXd& tau_ext,
                                      const Eigen::VectorXd& qdd_base,
                                      const std::vector<int>& upper) {
  model::update(model, data, q, qd);
  const Eigen::MatrixXd& M = data.mass_matrix;
  const int m = static_cast<int>(upper.size());
  Eigen::MatrixXd Mqq(m, m);
  Eigen::VectorXd rhs(m);
  for (int a = 0; a < m; ++a) {
    double coupling = 0.0;
    for (int b = 0; b < kNumBaseJoints; ++b) coupling += M(upper[a], b) * qdd_base[b];
    rhs[a] = tau[upper[a]] - tau_ext[upper[a]] - data.bias[upper[a]] - coupling;
    for (int b = 0; b < m; ++b) Mqq(a, b) = M(upper[a], upper[b]);
  }
  return Mqq.ldlt().solve(rhs);
}

struct ImpedanceCase {
  ExternalTorqueUse use;
  const char* name;
};

class ImpedanceClosedLoop : public MobileYumi,
                            public ::testing::WithParamInterface<ImpedanceCase> {};

// e = q_d - q. The closed loop of each variant, exactly as seed 003 section 2.2.3 derives it:
//   measured:        M_d e_dd + D e_dot + K e = tau_ext
//   ignored:         M_d e_dd + D e_dot + K e = M_d M_qq^-1 tau_ext
//   inertia shaping: M_qq e_dd + D e_dot + K e = tau_ext
TEST_P(ImpedanceClosedLoop, MatchesTheSeedsDerivation) {
  const ExternalTorqueUse use = GetParam().use;
  std::mt19937 rng(31);
  const int m = n() - kNumBaseJoints;
  JointImpedanceConfig config;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < m; ++i) {
    config.stiffness.push_back(50.0 + 100.0 * unit(rng));
    config.damping.push_back(5.0 + 10.0 * unit(rng));
    config.inertia.push_back(0.2 + unit(rng));
  }
  config.external_torque = use;
  JointImpedance impedance(model_, {0, 1, 2}, config);
  const std::vector<int>& upper = impedance.upperBodyJoints();
  ASSERT_EQ(static_cast<int>(upper.size()), m);
  for (int trial = 0; trial < 10; ++trial) {
    randomState(rng);
    const Eigen::VectorXd q_d = q_ + 0.1 * randomVector(n(), rng);
    const Eigen::VectorXd qd_d = qd_ + 0.3 * randomVector(n(), rng);
    const Eigen::VectorXd qdd_d = randomVector(n(), rng);
    const Eigen::VectorXd qdd_base = randomVector(n(), rng);
    const Eigen::VectorXd tau_ext = 3.0 * randomVector(n(), rng);
    const ImpedanceInput input{&q_, &qd_, &q_d, &qd_d, &qdd_d, &qdd_base, &tau_ext};
    Eigen::VectorXd tau;
    impedance.compute(model_, data_, input, &tau);
    for (int b = 0; b < kNumBaseJoints; ++b) EXPECT_EQ(tau[b], 0.0);
    const Eigen::VectorXd qdd =
        upperBodyAcceleration(model_, data_, q_, qd_, tau, tau_ext, qdd_base, upper);
    Eigen::MatrixXd Mqq(m, m);
    for (int a = 0; a < m; ++a) {
      for (int b = 0; b < m; ++b) Mqq(a, b) = data_.mass_matrix(upper[a], upper[b]);
    }
    Eigen::VectorXd e(m), e_dot(m), e_dd(m), load(m);
    for (int a = 0; a < m; ++a) {
      const int j = upper[a];
      e[a] = q_d[j] - q_[j];
      e_dot[a] = qd_d[j] - qd_[j];
      e_dd[a] = qdd_d[j] - qdd[a];
      load[a] = tau_ext[j];
    }
    const Eigen::VectorXd Md = Eigen::Map<const Eigen::VectorXd>(config.inertia.data(), m);
    const Eigen::VectorXd D = Eigen::Map<const Eigen::VectorXd>(config.damping.data(), m);
    const Eigen::VectorXd K = Eigen::Map<const Eigen::VectorXd>(config.stiffness.data(), m);
    const Eigen::VectorXd spring = D.cwiseProduct(e_dot) + K.cwiseProduct(e);
    Eigen::VectorXd lhs, rhs;
    switch (use) {
      case ExternalTorqueUse::kMeasured:
        lhs = Md.cwiseProduct(e_dd) + spring;
        rhs = load;
        break;
      case ExternalTorqueUse::kIgnored:
        lhs = Md.cwiseProduct(e_dd) + spring;
        rhs = Md.cwiseProduct(Mqq.ldlt().solve(load));
        break;
      case ExternalTorqueUse::kInertiaShaping:
        lhs = Mqq * e_dd + spring;
        rhs = load;
        break;
    }
    EXPECT_LT((lhs - rhs).norm(), 1e-8 * (1.0 + rhs.norm())) << GetParam().name << " " << trial;
    // tau_ext matters (the loops differ): the right-hand side is not negligible.
    EXPECT_GT(rhs.norm(), 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, ImpedanceClosedLoop,
                         ::testing::Values(ImpedanceCase{ExternalTorqueUse::kMeasured, "measured"},
                                           ImpedanceCase{ExternalTorqueUse::kIgnored, "ignored"},
                                           ImpedanceCase{ExternalTorqueUse::kInertiaShaping,
                                                         "inertia_shaping"}),
                         [](const auto& info) { return std::string(info.param.name); });

// The seed's F_q qd_q: with the plant's joint friction (viscous + smoothed dry) given to the
// impedance (setFriction), the measured-variant loop is exactly the designed one again; without
// it, the friction torque shows up as an error of the loop.
TEST_F(MobileYumi, FrictionCompensationRestoresTheDesignedLoop) {
  std::mt19937 rng(53);
  const int m = n() - kNumBaseJoints;
  JointImpedanceConfig config;
  config.stiffness.assign(m, 100.0);
  config.damping.assign(m, 10.0);
  config.inertia.assign(m, 0.5);
  control::JointFriction friction;
  friction.viscous = Eigen::VectorXd::Constant(n(), 0.2);
  friction.coulomb = Eigen::VectorXd::Constant(n(), 0.1);
  friction.coulomb_velocity = 0.01;
  for (const bool compensated : {true, false}) {
    JointImpedance impedance(model_, {0, 1, 2}, config);
    if (compensated) impedance.setFriction(friction);
    randomState(rng);
    const Eigen::VectorXd q_d = q_ + 0.1 * randomVector(n(), rng);
    const Eigen::VectorXd qd_d = qd_, qdd_d = Eigen::VectorXd::Zero(n());
    const Eigen::VectorXd qdd_base = Eigen::VectorXd::Zero(n());
    const Eigen::VectorXd tau_ext = randomVector(n(), rng);
    const ImpedanceInput input{&q_, &qd_, &q_d, &qd_d, &qdd_d, &qdd_base, &tau_ext};
    Eigen::VectorXd tau;
    impedance.compute(model_, data_, input, &tau);
    // The plant's friction opposes the motion: it loads the joints like tau_ext does.
    const Eigen::VectorXd plant_friction =
        (friction.viscous.array() * qd_.array() +
         friction.coulomb.array() * (qd_.array() / friction.coulomb_velocity).tanh())
            .matrix();
    const Eigen::VectorXd qdd =
        upperBodyAcceleration(model_, data_, q_, qd_, tau, tau_ext + plant_friction, qdd_base,
                              impedance.upperBodyJoints());
    double residual = 0.0;
    for (int a = 0; a < m; ++a) {
      const int j = impedance.upperBodyJoints()[a];
      const double lhs = config.inertia[a] * (qdd_d[j] - qdd[a]) +
                         config.damping[a] * (qd_d[j] - qd_[j]) +
                         config.stiffness[a] * (q_d[j] - q_[j]);
      residual = std::max(residual, std::abs(lhs - tau_ext[j]));
    }
    if (compensated) {
      EXPECT_LT(residual, 1e-8);
    } else {
      EXPECT_GT(residual, 0.05);  // the friction is what the loop then gets wrong
    }
  }
  control::JointFriction wrong;
  wrong.viscous = Eigen::VectorXd::Constant(5, 0.2);
  JointImpedance impedance(model_, {0, 1, 2}, config);
  EXPECT_THROW(impedance.setFriction(wrong), std::invalid_argument);
}

TEST_F(MobileYumi, ImpedanceConfigErrorsNameTheKeyAndEntry) {
  JointImpedanceConfig config;
  config.stiffness.assign(15, 100.0);
  config.damping.assign(14, 10.0);
  config.inertia.assign(15, 1.0);
  try {
    const JointImpedance impedance(model_, {0, 1, 2}, config);
    FAIL() << "accepted 14 damping entries";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("damping has 14 entries, expected 15"), std::string::npos)
        << e.what();
  }
  config.damping.assign(15, 10.0);
  config.inertia[3] = -1.0;
  try {
    const JointImpedance impedance(model_, {0, 1, 2}, config);
    FAIL() << "accepted a negative inertia";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("inertia[3] is -1"), std::string::npos) << e.what();
  }
}

// Pure admittance (K = 0) under a constant push F: qd(t) = F / D (1 - e^{-t D / M}) exactly
// (the zero-order-hold integration is exact), for any dt.
TEST(BaseAdmittance, PushResponseIsTheFirstOrderLagOfMAndD) {
  BaseAdmittanceConfig config;
  config.inertia = {40.0, 40.0, 8.0};
  config.damping = {80.0, 80.0, 10.0};
  BaseAdmittance admittance(3, config);
  const Eigen::Vector3d push(20.0, -10.0, 2.0);
  const Eigen::VectorXd external = push;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const double dt = 1e-3;
  for (int step = 1; step <= 500; ++step) {
    admittance.step(dt, zero, zero, zero, zero, &external);
    const double t = step * dt;
    for (int i = 0; i < 3; ++i) {
      const double expected = push[i] / config.damping[i] *
                              (1.0 - std::exp(-t * config.damping[i] / config.inertia[i]));
      ASSERT_NEAR(admittance.velocity()[i], expected, 1e-12) << "axis " << i << " t " << t;
    }
  }
}

// With a stiffness and no push, the base follows the IK's reference exactly (starting on it):
// tau_virt = M qdd_d + D qd_d + K (q_d - q) keeps e = 0.
TEST(BaseAdmittance, FollowsTheReferenceWithoutAPush) {
  BaseAdmittanceConfig config;
  config.inertia = {40.0, 40.0, 8.0};
  config.damping = {80.0, 80.0, 10.0};
  config.stiffness = {100.0, 100.0, 20.0};
  BaseAdmittance admittance(3, config);
  const Eigen::Vector3d velocity(0.2, -0.1, 0.3);
  admittance.reset(velocity);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  Eigen::Vector3d q = zero;
  for (int step = 0; step < 1000; ++step) {
    admittance.step(1e-3, q, q, velocity, zero, nullptr);
    q += admittance.velocity() * 1e-3;
  }
  EXPECT_LT((admittance.velocity() - velocity).norm(), 1e-12);
  EXPECT_LT(admittance.acceleration().norm(), 1e-12);
}

TEST(BaseAdmittance, ConfigErrorsNameTheKeyAndEntry) {
  BaseAdmittanceConfig config;
  config.inertia = {40.0, 0.0, 8.0};
  config.damping = {80.0, 80.0, 10.0};
  try {
    const BaseAdmittance admittance(3, config);
    FAIL() << "accepted a zero inertia";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("inertia[1] is 0"), std::string::npos) << e.what();
  }
}

// After construction: the projectors, the combination, the impedance and the admittance of one
// cycle do not touch the heap.
TEST_F(MobileYumi, OneCycleDoesNotAllocate) {
  std::mt19937 rng(37);
  randomState(rng);
  const std::vector<Eigen::MatrixXd> J = taskJacobians();
  NullSpaceHierarchy h(n(), {6, 6, 2}, NullSpaceMetric::kDynamic);
  JointImpedanceConfig config;
  config.stiffness.assign(n() - 3, 100.0);
  config.damping.assign(n() - 3, 10.0);
  config.inertia.assign(n() - 3, 1.0);
  JointImpedance impedance(model_, {0, 1, 2}, config);
  BaseAdmittanceConfig base;
  base.inertia = {40.0, 40.0, 8.0};
  base.damping = {80.0, 80.0, 10.0};
  BaseAdmittance admittance(3, base);
  std::vector<Eigen::VectorXd> torques(3, randomVector(n(), rng));
  Eigen::VectorXd tau(n()), tau_imp(n());
  const Eigen::VectorXd q_d = q_, qd_d = qd_, qdd_d = Eigen::VectorXd::Zero(n());
  const Eigen::VectorXd tau_ext = randomVector(n(), rng);
  const Eigen::VectorXd base_external = Eigen::Vector3d(1.0, 2.0, 0.5);
  Eigen::VectorXd qdd_base = Eigen::VectorXd::Zero(n());
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 0; cycle < 10; ++cycle) {
    for (int i = 0; i < 3; ++i) h.setJacobian(i, J[i]);
    h.compute(data_.mass_matrix);
    h.combine(torques, &tau);
    admittance.step(1e-3, q_.head(3), q_d.head(3), qd_d.head(3), qdd_d.head(3), &base_external);
    qdd_base.head(3) = admittance.acceleration();
    const ImpedanceInput input{&q_, &qd_, &q_d, &qd_d, &qdd_d, &qdd_base, &tau_ext};
    impedance.compute(model_, data_, input, &tau_imp);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(tau.allFinite());
  EXPECT_TRUE(tau_imp.allFinite());
}

// The whole controller's cycle (observer, IK over ee_pose / posture / joint_position kinds,
// admittance, impedance) does not touch the heap either (whole_body_controller.h).
// Every stage on: the friction observer, the base's measured acceleration and the null-space
// potentials (joint limits, the profile's 101 capsule pairs, manipulability), each active.
TEST_F(MobileYumi, TheWholeBodyControllerCycleDoesNotAllocate) {
  std::mt19937 rng(41);
  randomState(rng);
  control::EndEffectorPoseTask hand("right_hand", model_, model_.frameId("yumi_contact_r"));
  control::PostureTask posture("posture", model_);
  posture.setReference(q_);
  control::JointPositionLimit limits(model_, 0.05, 5.0, Eigen::VectorXd::Constant(n(), 20.0));
  WholeBodyIk ik(model_, {{"hand", {&hand}, {&limits}}, {"posture", {&posture}, {}}}, 1e-3);
  WholeBodyControlConfig config;
  config.impedance.stiffness.assign(n() - 3, 100.0);
  config.impedance.damping.assign(n() - 3, 10.0);
  config.impedance.inertia.assign(n() - 3, 1.0);
  config.admittance.inertia = {40.0, 40.0, 8.0};
  config.admittance.damping = {80.0, 80.0, 10.0};
  config.friction_observer.bandwidth = 500.0;
  config.base_acceleration = BaseAccelerationUse::kMeasured;
  config.null_space.main_frames = {"yumi_contact_r", "yumi_contact_l"};
  config.null_space.joint_limits.gain = 5.0;
  config.null_space.joint_limits.margin = 3.0;  // every joint inside it: the level is active
  config.null_space.collision.gain = 200.0;
  config.null_space.collision.margin = 0.5;  // some pairs within it
  config.null_space.manipulability.gain = 20.0;
  config.null_space.manipulability.frame = "yumi_contact_r";
  WholeBodyController controller(model_, &ik, {0, 1, 2}, config, 1e-3,
                                 &test_assets::mobileYumiProfile());
  controller.reset(q_, qd_);
  const Eigen::VectorXd tau_measured = randomVector(n(), rng);
  const Eigen::VectorXd tau_applied = tau_measured + randomVector(n(), rng);
  controller.compute(0.0, q_, qd_, tau_measured, tau_applied);  // initialises the observer
  ASSERT_NE(controller.nullSpace(), nullptr);
  EXPECT_TRUE(controller.nullSpace()->safetyActive());
  g_allocations = 0;
  g_count_allocations = true;
  for (int cycle = 1; cycle <= 10; ++cycle) {
    controller.compute(cycle * 1e-3, q_, qd_, tau_measured, tau_applied);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(controller.externalTorque().allFinite());
  EXPECT_GT(controller.frictionCorrection().norm(), 0.0);
  EXPECT_GT(controller.nullSpace()->torque().norm(), 0.0);
}

}  // namespace
}  // namespace jolt::wholebody

// jolt::tray: the object on the tray, its friction-cone parametrisation and grasp map, the combined
// robot/object dynamics against MuJoCo with the object welded to the Panda's hand, and the
// Lambda_dot map against finite differences along an integrated motion (seed 003 section 3).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <new>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/config/yaml_archive.h"
#include "jolt/model/algorithms.h"
#include "jolt/test_assets/counting_allocator.h"
#include "jolt/test_assets/panda.h"
#include "jolt/tray/combined_dynamics.h"
#include "jolt/tray/object.h"

// Heap allocations counted while `g_count_allocations` is set
// (jolt/test_assets/counting_allocator.h).

namespace jolt::tray {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr char kTrayFrame[] = "panda_hand";
constexpr char kObjectBody[] = "tray_object";
constexpr int kConfigurations = 50;
constexpr double kMaxTestSpeed = 2.0;  // [rad/s] random joint velocities in [-2, 2]
constexpr double kGravity = 9.81;

// A general object for the dynamics tests: off-centre, rotated, non-isotropic inertia, so that a
// wrong lever arm, frame or inertia axis shows.
ObjectConfig TestObject() {
  ObjectConfig c;
  c.inertia = Eigen::Vector3d(4.0e-5, 5.5e-5, 7.0e-5);
  c.pose_in_tray.position = Eigen::Vector3d(0.03, -0.02, 0.12);
  c.pose_in_tray.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()));
  return c;
}

std::string Number(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", v);
  return text;
}

// build/assets/panda_robot.xml (a fragment panda_scene.xml includes) as a model of its own: the
// scene's default classes it refers to, empty (they set contact parameters only).
std::string RobotXml() {
  std::ifstream in(std::string(JOLT_BINARY_DIR) + "/assets/panda_robot.xml");
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string xml = buffer.str();
  const std::string root = "<mujoco model=\"panda\">";
  const size_t at = xml.find(root);
  EXPECT_NE(at, std::string::npos);
  xml.insert(at + root.size(), "<default><default class=\"impact\"/></default>");
  return xml;
}

// build/assets/panda_robot.xml with the object welded into the tray frame's body (a body with
// no joint: MuJoCo moves it rigidly with its parent).
std::string WeldedObjectXml(const ObjectConfig& c) {
  std::string xml = RobotXml();
  const std::string anchor = std::string("<body name=\"") + kTrayFrame + "\"";
  const size_t hand = xml.find(anchor);
  EXPECT_NE(hand, std::string::npos);
  const size_t insert = xml.find('>', hand) + 1;
  const Eigen::Vector3d& p = c.pose_in_tray.position;
  const Eigen::Quaterniond& r = c.pose_in_tray.orientation;
  const std::string body =
      "<body name=\"" + std::string(kObjectBody) + "\" pos=\"" + Number(p.x()) + " " +
      Number(p.y()) + " " + Number(p.z()) + "\" quat=\"" + Number(r.w()) + " " + Number(r.x()) +
      " " + Number(r.y()) + " " + Number(r.z()) + "\"><inertial pos=\"0 0 0\" mass=\"" +
      Number(c.mass) + "\" diaginertia=\"" + Number(c.inertia.x()) + " " + Number(c.inertia.y()) +
      " " + Number(c.inertia.z()) + "\"/></body>";
  xml.insert(insert, body);
  return xml;
}

struct MujocoDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
  void operator()(mjData* d) const { mj_deleteData(d); }
};

// MuJoCo's model of the Panda (with or without the welded object), rigid-body terms only.
class MujocoPanda {
 public:
  explicit MujocoPanda(const std::string& xml) {
    const std::string path = ::testing::TempDir() + "test_tray_" +
                             std::to_string(reinterpret_cast<uintptr_t>(this)) + ".xml";
    std::ofstream(path) << xml;
    char error[1000] = "";
    model_.reset(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
    std::remove(path.c_str());
    EXPECT_TRUE(model_) << error;
    // No contacts, limits, joint friction or damping: qacc = M^-1 (qfrc_applied - qfrc_bias).
    model_->opt.disableflags |=
        mjDSBL_CONTACT | mjDSBL_LIMIT | mjDSBL_FRICTIONLOSS | mjDSBL_PASSIVE;
    data_.reset(mj_makeData(model_.get()));
    for (const model::Joint& joint : test_assets::panda().joints()) {
      const int id = mj_name2id(model_.get(), mjOBJ_JOINT, joint.name.c_str());
      EXPECT_GE(id, 0) << joint.name;
      qpos_.push_back(model_->jnt_qposadr[id]);
      dof_.push_back(model_->jnt_dofadr[id]);
    }
  }
  void forward(const VectorXd& q, const VectorXd& qd, const VectorXd& tau) {
    mj_resetData(model_.get(), data_.get());
    for (size_t i = 0; i < qpos_.size(); ++i) {
      data_->qpos[qpos_[i]] = q[i];
      data_->qvel[dof_[i]] = qd[i];
      data_->qfrc_applied[dof_[i]] = tau[i];
    }
    mj_forward(model_.get(), data_.get());
    mj_rnePostConstraint(model_.get(), data_.get());  // cfrc_int
  }
  MatrixXd massMatrix() const {
    const int nv = model_->nv;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> full(nv, nv);
    mj_fullM(model_.get(), full.data(), data_->qM);
    MatrixXd m(dof_.size(), dof_.size());
    for (size_t i = 0; i < dof_.size(); ++i) {
      for (size_t j = 0; j < dof_.size(); ++j) m(i, j) = full(dof_[i], dof_[j]);
    }
    return m;
  }
  VectorXd dofs(const mjtNum* values) const {
    VectorXd v(dof_.size());
    for (size_t i = 0; i < dof_.size(); ++i) v[i] = values[dof_[i]];
    return v;
  }
  VectorXd bias() const { return dofs(data_->qfrc_bias); }
  VectorXd qacc() const { return dofs(data_->qacc); }
  // Wrench of the parent (the hand) on `body`, converted from MuJoCo's com-based [torque; force]
  // about the subtree centre of mass of the body's root, world axes, to [f; t] about the body's
  // centre of mass in its inertial frame (= {O}: inertial pos 0, no quat).
  Vector6d bodyWrench(const char* name) const {
    const int b = mj_name2id(model_.get(), mjOBJ_BODY, name);
    EXPECT_GE(b, 0) << name;
    const Eigen::Map<const Eigen::Vector3d> torque_c(data_->cfrc_int + 6 * b);
    const Eigen::Map<const Eigen::Vector3d> force(data_->cfrc_int + 6 * b + 3);
    const Eigen::Map<const Eigen::Vector3d> c(data_->subtree_com + 3 * model_->body_rootid[b]);
    const Eigen::Map<const Eigen::Vector3d> p(data_->xipos + 3 * b);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(data_->ximat + 9 * b);
    Vector6d w;
    w.head<3>() = r.transpose() * force;
    w.tail<3>() = r.transpose() * (torque_c + (c - p).cross(force));
    return w;
  }
  Eigen::Isometry3d bodyPose(const char* name) const {
    const int b = mj_name2id(model_.get(), mjOBJ_BODY, name);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Map<const Eigen::Vector3d>(data_->xipos + 3 * b);
    pose.linear() =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data_->ximat + 9 * b);
    return pose;
  }

 private:
  std::unique_ptr<mjModel, MujocoDeleter> model_;
  std::unique_ptr<mjData, MujocoDeleter> data_;
  std::vector<int> qpos_, dof_;
};

double RelativeError(const MatrixXd& value, const MatrixXd& reference) {
  return (value - reference).norm() / reference.norm();
}

struct State {
  VectorXd q, qd, tau;
};

// Random (q, qd, tau): q uniform within the joint limits, |qd| <= 2 rad/s, tau = gravity
// torque of the combined model plus up to 30 % of the effort limits.
std::vector<State> RandomStates(CombinedDynamics& dynamics, unsigned seed) {
  const model::Model& panda = test_assets::panda();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  constexpr double kTorqueFraction = 0.3;
  std::vector<State> states;
  for (int k = 0; k < kConfigurations; ++k) {
    State s;
    const VectorXd lo = panda.lowerPositionLimits(), hi = panda.upperPositionLimits();
    s.q = VectorXd(panda.nv());
    s.qd = VectorXd(panda.nv());
    s.tau = VectorXd(panda.nv());
    for (int i = 0; i < panda.nv(); ++i) {
      s.q[i] = lo[i] + 0.5 * (unit(rng) + 1.0) * (hi[i] - lo[i]);
      s.qd[i] = kMaxTestSpeed * unit(rng);
    }
    dynamics.update(s.q, VectorXd::Zero(panda.nv()));
    for (int i = 0; i < panda.nv(); ++i) {
      s.tau[i] = dynamics.gravity()[i] + kTorqueFraction * panda.effortLimits()[i] * unit(rng);
    }
    states.push_back(s);
  }
  return states;
}

// ---------------------------------------------------------------------------------------------
// Object, friction cones, grasp map

TEST(TrayObjectConfig, DefaultsAreTheSeedsSteelCuboid) {
  const ObjectConfig c;
  EXPECT_EQ(c.mass, 0.236);
  EXPECT_EQ(c.size, Eigen::Vector3d(0.06, 0.06, 0.07));
  EXPECT_EQ(c.inertia, Eigen::Vector3d::Constant(4.5375e-5));
  EXPECT_EQ(c.friction, 0.2);
  EXPECT_EQ(c.cone_edges, 4);
  EXPECT_EQ(c.pose_in_tray.position, Eigen::Vector3d(0.0, 0.0, 0.035));
}

TEST(TrayObjectConfig, LoadsFromYamlAndNamesBadKeys) {
  const ObjectConfig c = config::load<ObjectConfig>(config::loadString(
      "{mass: 0.5, cone_edges: 8, friction: 0.4, pose_in_tray: [0, 0, 0.1, 1, 0, 0, 0]}",
      "object.yaml"));
  EXPECT_EQ(c.mass, 0.5);
  EXPECT_EQ(c.cone_edges, 8);
  EXPECT_EQ(c.pose_in_tray.position.z(), 0.1);
  EXPECT_EQ(c.size, ObjectConfig().size);  // default kept
  try {
    config::load<ObjectConfig>(config::loadString("{cone_edges: 2}", "object.yaml"));
    FAIL() << "cone_edges 2 accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("cone_edges"), std::string::npos) << e.what();
  }
  try {
    config::load<ObjectConfig>(config::loadString("{frction: 0.3}", "object.yaml"));
    FAIL() << "unknown key accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("frction"), std::string::npos) << e.what();
  }
}

TEST(TrayObject, RejectsInertiaViolatingTheTriangleInequality) {
  ObjectConfig c;
  c.inertia = Eigen::Vector3d(1e-5, 1e-5, 3e-5);
  try {
    TrayObject object(c);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("inertia"), std::string::npos) << e.what();
  }
}

TEST(TrayObject, ContactsAreTheBottomVertices) {
  const TrayObject object{ObjectConfig{}};
  const auto& p = object.contactPositions();
  for (int i = 0; i < kNumContacts; ++i) {
    EXPECT_DOUBLE_EQ(std::abs(p(0, i)), 0.03);
    EXPECT_DOUBLE_EQ(std::abs(p(1, i)), 0.03);
    EXPECT_DOUBLE_EQ(p(2, i), -0.035);
  }
  // Four distinct corners: the sum of positions is the bottom face centre.
  EXPECT_LT((p.rowwise().sum() - Eigen::Vector3d(0, 0, -0.14)).norm(), 1e-15);
  EXPECT_DOUBLE_EQ((p.col(0) - p.col(2)).norm(), std::sqrt(2.0) * 0.06);
}

class FrictionCone : public ::testing::TestWithParam<int> {};

TEST_P(FrictionCone, EdgesAreUnitVectorsOnTheConeBoundary) {
  ObjectConfig c;
  c.cone_edges = GetParam();
  const TrayObject object(c);
  ASSERT_EQ(object.coneEdges().cols(), GetParam());
  ASSERT_EQ(object.edgeMatrix().rows(), 3 * kNumContacts);
  ASSERT_EQ(object.edgeMatrix().cols(), GetParam() * kNumContacts);
  for (int j = 0; j < GetParam(); ++j) {
    const Eigen::Vector3d e = object.coneEdges().col(j);
    EXPECT_NEAR(e.norm(), 1.0, 1e-15);
    EXPECT_NEAR(e.head<2>().norm(), c.friction * e.z(), 1e-15) << "edge " << j;
    EXPECT_GT(e.z(), 0.0);
  }
  // Block structure: the edges of contact i act at contact i only.
  for (int i = 0; i < kNumContacts; ++i) {
    for (int col = 0; col < object.numLambda(); ++col) {
      const bool own = col / GetParam() == i;
      const Eigen::Vector3d block = object.edgeMatrix().block(3 * i, col, 3, 1);
      if (own) {
        EXPECT_EQ(block, object.coneEdges().col(col % GetParam()));
      } else {
        EXPECT_EQ(block.norm(), 0.0);
      }
    }
  }
}

TEST_P(FrictionCone, EveryNonnegativeLambdaGivesForcesInsideTheCone) {
  ObjectConfig c;
  c.cone_edges = GetParam();
  const TrayObject object(c);
  std::mt19937 rng(7);
  std::exponential_distribution<double> positive(1.0);
  std::bernoulli_distribution sparse(0.3);
  VectorXd lambda(object.numLambda()), forces(3 * kNumContacts);
  int on_boundary = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    for (int j = 0; j < lambda.size(); ++j) lambda[j] = sparse(rng) ? 0.0 : positive(rng);
    object.contactForces(lambda, forces);
    for (int i = 0; i < kNumContacts; ++i) {
      const Eigen::Vector3d f = forces.segment<3>(3 * i);
      EXPECT_TRUE(object.insideFrictionCone(f, 1e-12)) << f.transpose();
      if (f.z() > 0.0 && f.head<2>().norm() > c.friction * f.z() * (1.0 - 1e-12)) ++on_boundary;
    }
  }
  EXPECT_GT(on_boundary, 0);  // single-edge draws reach the boundary: the test has power
  // A negative weight leaves the cone (the sign constraint is what keeps forces inside).
  lambda.setZero();
  lambda[0] = 1.0;
  lambda[GetParam() / 2] = -0.5;
  object.contactForces(lambda, forces);
  EXPECT_FALSE(object.insideFrictionCone(forces.head<3>(), 1e-12));
}

INSTANTIATE_TEST_SUITE_P(Edges, FrictionCone, ::testing::Values(3, 4, 8));

TEST(GraspMap, MapsContactForcesToTheWrenchAboutTheCentreOfMass) {
  const TrayObject object{ObjectConfig{}};
  Eigen::Matrix<double, 3 * kNumContacts, 1> forces = Eigen::Matrix<double, 12, 1>::Zero();
  const Eigen::Vector3d f(0.3, -0.2, 1.5);
  forces.segment<3>(3 * 2) = f;
  const Vector6d wrench = object.graspMatrix() * forces;
  EXPECT_LT((wrench.head<3>() - f).norm(), 1e-15);
  EXPECT_LT((wrench.tail<3>() - object.contactPositions().col(2).cross(f)).norm(), 1e-15);
  EXPECT_LT((object.wrenchMatrix() - object.graspMatrix() * object.edgeMatrix()).norm(), 1e-15);
}

TEST(GraspMap, GravityAtRestOnALevelTrayNeedsEqualPositiveLambda) {
  for (const int k : {3, 4, 8}) {
    ObjectConfig c;
    c.cone_edges = k;
    TrayObject object(c);
    // At rest, tray level ({O} = world axes): F_o = C_o 0 + n_o = [0, 0, m g, 0, 0, 0].
    const Vector6d wrench =
        object.objectBias(Vector6d::Zero(), Eigen::Matrix3d::Identity(), {0.0, 0.0, -kGravity});
    Vector6d expected = Vector6d::Zero();
    expected[2] = c.mass * kGravity;
    ASSERT_LT((wrench - expected).norm(), 1e-15);
    // By symmetry every edge carries the same share: m g / (4 k e_z), e_z = 1 / sqrt(1 + mu^2).
    const double share = c.mass * kGravity * std::sqrt(1.0 + c.friction * c.friction) / (4.0 * k);
    VectorXd least(object.numLambda()), nonneg(object.numLambda());
    object.leastNormLambda(wrench, least);
    ASSERT_TRUE(object.nonnegativeLambda(wrench, nonneg));
    for (int j = 0; j < object.numLambda(); ++j) {
      EXPECT_NEAR(least[j], share, 1e-12) << "k " << k << " edge " << j;
      EXPECT_NEAR(nonneg[j], share, 1e-9) << "k " << k << " edge " << j;
    }
    EXPECT_LT((object.wrenchMatrix() * least - wrench).norm(), 1e-13);
  }
}

TEST(GraspMap, NonnegativeLambdaExistsExactlyInsideTheContactWrenchCone) {
  TrayObject object{ObjectConfig{}};
  const double mg = ObjectConfig{}.mass * kGravity;
  const double mu = ObjectConfig{}.friction;
  const double inscribed = mu * std::cos(M_PI / 4.0);  // pyramid face for k = 4
  VectorXd lambda(object.numLambda());
  auto wrench = [&](double fx, double fy, double tz, double tx) {
    Vector6d w;
    w << fx, fy, mg, tx, 0.0, tz;
    return w;
  };
  // Tangential load inside the pyramid: balanced with Lambda >= 0, W Lambda = F_o.
  for (const double ratio : {0.0, 0.5, 0.99}) {
    const Vector6d w = wrench(ratio * mu * mg, 0.0, 0.0, 0.0);  // along an edge direction
    ASSERT_TRUE(object.nonnegativeLambda(w, lambda)) << ratio;
    EXPECT_GE(lambda.minCoeff(), -1e-12);
    EXPECT_LT((object.wrenchMatrix() * lambda - w).norm(), 1e-9);
  }
  const Vector6d diagonal = wrench(0.99 * inscribed * mg / std::sqrt(2.0),
                                   0.99 * inscribed * mg / std::sqrt(2.0), 0.0, 0.0);
  EXPECT_TRUE(object.nonnegativeLambda(diagonal, lambda));
  // Sliding: more tangential force than the cone (or the pyramid's face) allows.
  EXPECT_FALSE(object.nonnegativeLambda(wrench(1.01 * mu * mg, 0.0, 0.0, 0.0), lambda));
  EXPECT_FALSE(object.nonnegativeLambda(
      wrench(1.01 * inscribed * mg / std::sqrt(2.0), 1.01 * inscribed * mg / std::sqrt(2.0), 0, 0),
      lambda));
  // Tipping: a moment about x beyond m g times half the width lifts one edge.
  EXPECT_TRUE(object.nonnegativeLambda(wrench(0, 0, 0, 0.99 * mg * 0.03), lambda));
  EXPECT_FALSE(object.nonnegativeLambda(wrench(0, 0, 0, 1.01 * mg * 0.03), lambda));
  // Pulling the object off the tray.
  Vector6d lift = Vector6d::Zero();
  lift[2] = -mg;
  EXPECT_FALSE(object.nonnegativeLambda(lift, lambda));
}

// ---------------------------------------------------------------------------------------------
// Combined dynamics against MuJoCo (object welded to panda_hand)

class CombinedAgainstMujoco : public ::testing::Test {
 protected:
  CombinedAgainstMujoco()
      : dynamics_(test_assets::panda(), kTrayFrame, TestObject()),
        bare_(RobotXml()),
        welded_(WeldedObjectXml(TestObject())),
        robot_data_(test_assets::panda()) {}
  CombinedDynamics dynamics_;
  MujocoPanda bare_, welded_;
  model::Data robot_data_;
};

// Worst cases measured over 50 random states (Release, gcc 12, this machine; printed by the
// tests, listed in docs/tray.md); the bounds are about 10x those. The object's own contribution
// (welded minus bare MuJoCo model against M~ - M_m, h~ - h_m; F_o at MuJoCo's qacc) is compared
// tightly: measured 1e-14 relative. The totals carry MuJoCo's float-accurate diagonalisation of
// the Panda's link inertias (test_model: ~3e-8 relative), amplified in qdd by M~'s condition.
constexpr double kObjectTermTolerance = 1e-12;   // measured 1.1e-14 (M), 2.9e-14 (h)
constexpr double kTotalTolerance = 1.5e-7;       // measured 1.4e-8 (M~), 2.2e-9 (h~, n~)
constexpr double kAccelerationTolerance = 6e-6;  // measured 6.3e-7 (qdd), 2.4e-7 (F_o(tau))

TEST_F(CombinedAgainstMujoco, MassMatrixAndBiasMatchMujocoWithTheObjectWelded) {
  const model::Model& panda = test_assets::panda();
  double worst_object_m = 0, worst_object_h = 0, worst_m = 0, worst_h = 0;
  for (const State& s : RandomStates(dynamics_, 11)) {
    dynamics_.update(s.q, s.qd);
    model::update(panda, robot_data_, s.q, s.qd);
    bare_.forward(s.q, s.qd, s.tau);
    welded_.forward(s.q, s.qd, s.tau);
    const MatrixXd object_m = dynamics_.massMatrix() - robot_data_.mass_matrix;
    const MatrixXd mujoco_object_m = welded_.massMatrix() - bare_.massMatrix();
    const VectorXd object_h = dynamics_.bias() - robot_data_.bias;
    const VectorXd mujoco_object_h = welded_.bias() - bare_.bias();
    worst_object_m = std::max(worst_object_m, RelativeError(object_m, mujoco_object_m));
    worst_object_h = std::max(worst_object_h, RelativeError(object_h, mujoco_object_h));
    worst_m = std::max(worst_m, RelativeError(dynamics_.massMatrix(), welded_.massMatrix()));
    worst_h = std::max(worst_h, RelativeError(dynamics_.bias(), welded_.bias()));
    // Gravity n~: the bias at rest.
    welded_.forward(s.q, VectorXd::Zero(7), s.tau);
    EXPECT_LT(RelativeError(dynamics_.gravity(), welded_.bias()), kTotalTolerance);
  }
  std::printf("relative error, object terms: M %.2e  h %.2e; totals: M~ %.2e  h~ %.2e\n",
              worst_object_m, worst_object_h, worst_m, worst_h);
  EXPECT_LT(worst_object_m, kObjectTermTolerance);
  EXPECT_LT(worst_object_h, kObjectTermTolerance);
  EXPECT_LT(worst_m, kTotalTolerance);
  EXPECT_LT(worst_h, kTotalTolerance);
}

TEST_F(CombinedAgainstMujoco, ObjectPoseAndRequiredWrenchMatchMujoco) {
  double worst_qdd = 0, worst_wrench = 0, worst_pose = 0, worst_object_wrench = 0;
  VectorXd qdd(7);
  for (const State& s : RandomStates(dynamics_, 12)) {
    dynamics_.update(s.q, s.qd);
    welded_.forward(s.q, s.qd, s.tau);
    const Eigen::Isometry3d pose = welded_.bodyPose(kObjectBody);
    worst_pose = std::max(worst_pose, (pose.matrix() - dynamics_.objectPose().matrix()).norm());
    dynamics_.forwardDynamics(s.tau, qdd);
    worst_qdd = std::max(worst_qdd, RelativeError(qdd, welded_.qacc()));
    // cfrc_int of the welded body = the wrench of the hand on it = F_o of equation (1).
    const Vector6d mujoco = welded_.bodyWrench(kObjectBody);
    worst_wrench = std::max(worst_wrench, RelativeError(dynamics_.objectWrench(s.tau), mujoco));
    // The object's part alone, at MuJoCo's own qacc: M_o (J_o qdd + Jdot_o qd) + C_o V + n_o.
    const TrayObject& object = dynamics_.object();
    const Vector6d at_mujoco_qacc =
        object.massMatrix() *
            (dynamics_.objectJacobian() * welded_.qacc() + dynamics_.objectJdotQd()) +
        object.objectBias(dynamics_.objectTwist(), dynamics_.objectPose().linear(),
                          test_assets::panda().gravity());
    worst_object_wrench = std::max(worst_object_wrench, RelativeError(at_mujoco_qacc, mujoco));
  }
  std::printf("pose %.2e, qdd relative %.2e, F_o relative %.2e (at MuJoCo's qacc %.2e)\n",
              worst_pose, worst_qdd, worst_wrench, worst_object_wrench);
  EXPECT_LT(worst_pose, 1e-12);
  EXPECT_LT(worst_qdd, kAccelerationTolerance);
  EXPECT_LT(worst_wrench, kAccelerationTolerance);
  EXPECT_LT(worst_object_wrench, kObjectTermTolerance);
}

TEST_F(CombinedAgainstMujoco, ObjectJacobianMapsJointVelocitiesToTheBodyTwist) {
  for (const State& s : RandomStates(dynamics_, 13)) {
    dynamics_.update(s.q, s.qd);
    const Vector6d twist = dynamics_.objectJacobian() * s.qd;
    EXPECT_LT((twist - dynamics_.objectTwist()).norm(), 1e-12 * (1.0 + twist.norm()));
    // Finite difference of the pose: R^T pdot and R^T omega.
    constexpr double kStep = 1e-6;
    dynamics_.update(s.q + kStep * s.qd, s.qd);
    const Eigen::Isometry3d plus = dynamics_.objectPose();
    dynamics_.update(s.q - kStep * s.qd, s.qd);
    const Eigen::Isometry3d minus = dynamics_.objectPose();
    dynamics_.update(s.q, s.qd);
    const Eigen::Matrix3d r = dynamics_.objectPose().linear();
    const Eigen::Vector3d v =
        r.transpose() * (plus.translation() - minus.translation()) / (2 * kStep);
    const Eigen::AngleAxisd delta(minus.linear().transpose() * plus.linear());
    const Eigen::Vector3d w = delta.angle() * delta.axis() / (2 * kStep);
    EXPECT_LT((v - twist.head<3>()).norm(), 1e-7);
    EXPECT_LT((w - twist.tail<3>()).norm(), 1e-7);
  }
}

// ---------------------------------------------------------------------------------------------
// Lambda_dot map against finite differences along an integrated motion

struct Sample {
  double t;
  VectorXd q, qd, tau, tau_dot;
};

// Smooth torque: the combined gravity torque at the start plus sinusoids, minus joint damping
// (which keeps the speeds within the Panda's limits): tau(t, qd) = base + a sin(w t + phi) - D qd,
// so tau_dot = a w cos(w t + phi) - D qdd, exact given the plant's qdd.
struct TorqueProfile {
  VectorXd base, amplitude, frequency, phase, damping;
  VectorXd tau(double t, const VectorXd& qd) const {
    return base + (amplitude.array() * (frequency.array() * t + phase.array()).sin()).matrix() -
           damping.cwiseProduct(qd);
  }
  VectorXd tauDot(double t, const VectorXd& qdd) const {
    return (amplitude.array() * frequency.array() * (frequency.array() * t + phase.array()).cos())
               .matrix() -
           damping.cwiseProduct(qdd);
  }
};

// RK4 on the combined dynamics, the plant of the MPC's prediction.
void Rk4Step(CombinedDynamics& d, const TorqueProfile& torque, double t, double dt, VectorXd& q,
             VectorXd& qd) {
  VectorXd qdd(q.size());
  auto derivative = [&](const VectorXd& q_, const VectorXd& qd_, double time, VectorXd& dq,
                        VectorXd& dqd) {
    d.update(q_, qd_);
    d.forwardDynamics(torque.tau(time, qd_), qdd);
    dq = qd_;
    dqd = qdd;
  };
  VectorXd k1q, k1v, k2q, k2v, k3q, k3v, k4q, k4v;
  derivative(q, qd, t, k1q, k1v);
  derivative(q + 0.5 * dt * k1q, qd + 0.5 * dt * k1v, t + 0.5 * dt, k2q, k2v);
  derivative(q + 0.5 * dt * k2q, qd + 0.5 * dt * k2v, t + 0.5 * dt, k3q, k3v);
  derivative(q + dt * k3q, qd + dt * k3v, t + dt, k4q, k4v);
  q += dt / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q);
  qd += dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
}

// The sample at (t, q, qd): torque, its rate and the least-norm Lambda.
Sample At(CombinedDynamics& d, const TorqueProfile& torque, double t, const VectorXd& q,
          const VectorXd& qd, VectorXd& lambda) {
  d.update(q, qd);
  const VectorXd tau = torque.tau(t, qd);
  VectorXd qdd(q.size());
  d.forwardDynamics(tau, qdd);
  d.object().leastNormLambda(d.objectWrench(tau), lambda);
  return {t, q, qd, tau, torque.tauDot(t, qdd)};
}

TorqueProfile SwingProfile(CombinedDynamics& d, const VectorXd& q0) {
  const int nv = static_cast<int>(q0.size());
  d.update(q0, VectorXd::Zero(nv));
  TorqueProfile torque;
  torque.base = d.gravity();
  torque.amplitude = VectorXd(nv);
  torque.amplitude << 8.0, 8.0, 6.0, 6.0, 1.0, 1.0, 0.3;  // [Nm]
  torque.frequency = VectorXd(nv);
  torque.frequency << 5.0, 7.0, 6.0, 8.0, 9.0, 11.0, 13.0;  // [rad/s]
  torque.phase = VectorXd(nv);
  torque.phase << 0.0, 1.0, 2.0, 0.5, 1.5, 2.5, 3.0;
  torque.damping = VectorXd(nv);
  torque.damping << 10.0, 10.0, 8.0, 8.0, 1.0, 1.0, 0.3;  // [Nm s/rad]
  return torque;
}

TEST(LambdaRate, MatchesFiniteDifferencesAlongAnIntegratedMotion) {
  const model::Model& panda = test_assets::panda();
  ObjectConfig c = TestObject();
  CombinedDynamics d(panda, kTrayFrame, c);
  const int nv = panda.nv();
  VectorXd q = test_assets::readyPosture(), qd = VectorXd::Zero(nv);
  qd << 0.6, -0.4, 0.5, 0.7, -0.8, 0.9, -1.0;  // [rad/s] start moving
  const TorqueProfile torque = SwingProfile(d, q);

  constexpr double kDt = 1e-4;      // [s] RK4 step and finite-difference step
  constexpr int kSteps = 4000;      // 0.4 s of motion
  constexpr int kCheckEvery = 200;  // steps between checks
  const int n_lambda = d.object().numLambda();
  std::vector<VectorXd> lambda;
  std::vector<Sample> samples;
  VectorXd l(n_lambda);
  for (int step = 0; step <= kSteps; ++step) {
    const double t = step * kDt;
    samples.push_back(At(d, torque, t, q, qd, l));
    lambda.push_back(l);
    Rk4Step(d, torque, t, kDt, q, qd);
  }
  ASSERT_GT(samples.back().qd.norm(), 0.5);  // still moving at the end
  double top_speed = 0;
  for (const Sample& s : samples) top_speed = std::max(top_speed, s.qd.lpNorm<Eigen::Infinity>());
  std::printf("max |qd| along the motion: %.2f rad/s\n", top_speed);

  double worst = 0, worst_seed = 0, scale = 0, drift_part = 0;
  VectorXd rate(n_lambda), seed_rate(n_lambda);
  for (int k = kCheckEvery; k < kSteps; k += kCheckEvery) {
    const Sample& s = samples[k];
    // Richardson-extrapolated central difference, O(dt^4): the plain one's O(dt^2) error
    // (measured 5e-5 relative at dt = 1e-4, scaling with dt^2) would hide a wrong map's.
    const VectorXd fd1 = (lambda[k + 1] - lambda[k - 1]) / (2.0 * kDt);
    const VectorXd fd2 = (lambda[k + 2] - lambda[k - 2]) / (4.0 * kDt);
    const VectorXd fd = (4.0 * fd1 - fd2) / 3.0;
    d.update(s.q, s.qd);
    d.updateWrenchRate();
    d.lambdaRate(s.tau, s.tau_dot, rate);
    scale = std::max(scale, fd.norm());
    worst = std::max(worst, (rate - fd).norm() / fd.norm());
    // Power of the test: the B tau + C part alone is a large part of Lambda_dot.
    const Vector6d without_a = d.wrenchRate(s.tau, VectorXd::Zero(nv));
    drift_part =
        std::max(drift_part, (d.object().wrenchPseudoInverse() * without_a).norm() / fd.norm());
    // The seed's literal B = M_o Jdot_o M~^-1, C = -2 M_o Jdot_o M~^-1 n~ (for the report):
    // Jdot_o from the derivative of J_o along qd.
    constexpr double kStep = 1e-6;
    d.update(s.q + kStep * s.qd, s.qd);
    const Matrix6Xd j_plus = d.objectJacobian();
    d.update(s.q - kStep * s.qd, s.qd);
    const Matrix6Xd j_minus = d.objectJacobian();
    d.update(s.q, s.qd);
    const Matrix6Xd jdot = (j_plus - j_minus) / (2 * kStep);
    const Eigen::LLT<MatrixXd> llt(d.massMatrix());
    const Matrix6d& mo = d.object().massMatrix();
    const MatrixXd b_seed = mo * (llt.solve(jdot.transpose())).transpose();
    const Vector6d seed_wrench_rate =
        d.wrenchRateA() * s.tau_dot + b_seed * s.tau - 2.0 * b_seed * d.gravity();
    seed_rate = d.object().wrenchPseudoInverse() * seed_wrench_rate;
    worst_seed = std::max(worst_seed, (seed_rate - fd).norm() / fd.norm());
  }
  std::printf(
      "Lambda_dot relative error: map %.2e, seed's literal B, C %.2e; |Lambda_dot| up to %.3g "
      "N/s; B tau + C share up to %.2f\n",
      worst, worst_seed, scale, drift_part);
  EXPECT_LT(worst, 5e-9);      // measured 1.8e-10 (dt 1e-4; 1.2e-10 at 5e-5, 3.1e-10 at 2e-4)
  EXPECT_GT(drift_part, 0.1);  // measured 0.29: dropping B tau + C fails the bound above
}

TEST(LambdaRate, IntegratingTheMapKeepsTheParametersConsistentWithTheWrench) {
  // The MPC's use: Lambda(0) realising the wrench at the start (from the measured wrench), then
  // Lambda_dot of the map; W Lambda(t) must stay F_o(t). A start with a null-space part (any
  // Lambda(0) with W Lambda(0) = F_o(0), e.g. a non-negative one) keeps that part. Trapezoidal
  // rule on the map along the RK4 motion.
  const model::Model& panda = test_assets::panda();
  CombinedDynamics d(panda, kTrayFrame, TestObject());
  VectorXd q = test_assets::readyPosture(), qd = VectorXd::Zero(7);
  const TorqueProfile torque = SwingProfile(d, q);
  const int n = d.object().numLambda();
  VectorXd lambda(n), least(n), rate0(n), rate1(n);
  At(d, torque, 0.0, q, qd, least);
  const MatrixXd null_space =
      MatrixXd::Identity(n, n) - d.object().wrenchPseudoInverse() * d.object().wrenchMatrix();
  const VectorXd offset = null_space * VectorXd::Ones(n);
  lambda = least + offset;
  constexpr double kDt = 1e-4;  // [s]
  constexpr int kSteps = 2000;  // 0.2 s
  Sample s = At(d, torque, 0.0, q, qd, least);
  for (int step = 0; step < kSteps; ++step) {
    d.update(s.q, s.qd);
    d.updateWrenchRate();
    d.lambdaRate(s.tau, s.tau_dot, rate0);
    Rk4Step(d, torque, s.t, kDt, q, qd);
    s = At(d, torque, (step + 1) * kDt, q, qd, least);
    d.update(s.q, s.qd);
    d.updateWrenchRate();
    d.lambdaRate(s.tau, s.tau_dot, rate1);
    lambda += 0.5 * kDt * (rate0 + rate1);
  }
  d.update(s.q, s.qd);
  const Vector6d wrench = d.objectWrench(s.tau);
  const double error = (d.object().wrenchMatrix() * lambda - wrench).norm();
  const double kept = (null_space * lambda - offset).norm();
  std::printf("after 0.2 s: |W Lambda - F_o| %.2e N (|F_o| %.3g N), null-space drift %.2e N\n",
              error, wrench.norm(), kept);
  EXPECT_LT(error, 1e-5 * wrench.norm());
  EXPECT_LT(kept, 1e-12 * offset.norm() + 1e-12);
  EXPECT_LT((lambda - offset - least).norm(), 1e-5 * least.norm());
}

// ---------------------------------------------------------------------------------------------
// Allocation guarantees and input checks

TEST(CombinedDynamics, DoesNotAllocateAfterConstruction) {
  CombinedDynamics d(test_assets::panda(), kTrayFrame, TestObject());
  const VectorXd q = test_assets::readyPosture();
  VectorXd qd = VectorXd::Constant(7, 0.3), tau = VectorXd::Constant(7, 1.0);
  VectorXd tau_dot = VectorXd::Constant(7, 10.0), qdd(7), lambda_dot(d.object().numLambda());
  VectorXd lambda(d.object().numLambda());
  Vector6d rest = Vector6d::Zero();
  rest[2] = 1.0;
  d.update(q, qd);  // warm-up
  g_allocations = 0;
  g_count_allocations = true;
  d.update(q, qd);
  d.forwardDynamics(tau, qdd);
  const Vector6d wrench = d.objectWrench(tau);
  d.updateWrenchRate();
  d.lambdaRate(tau, tau_dot, lambda_dot);
  d.object().leastNormLambda(wrench, lambda);
  const bool balanced = d.object().nonnegativeLambda(rest, lambda);
  g_count_allocations = false;
  EXPECT_TRUE(balanced);
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(CombinedDynamics, RejectsBadArgumentsNamingThem) {
  CombinedDynamics d(test_assets::panda(), kTrayFrame, TestObject());
  EXPECT_THROW(CombinedDynamics(test_assets::panda(), "no_such_frame", TestObject()),
               std::out_of_range);
  VectorXd q = test_assets::readyPosture();
  EXPECT_THROW(d.objectWrench(VectorXd::Zero(7)), std::logic_error);  // before update
  q[3] = std::nan("");
  try {
    d.update(q, VectorXd::Zero(7));
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("q[3]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(d.update(VectorXd::Zero(6), VectorXd::Zero(7)), std::invalid_argument);
}

}  // namespace
}  // namespace jolt::tray

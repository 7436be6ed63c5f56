// Tests of jolt::model against MuJoCo loading the same URDF (both robots), finite differences,
// bad-model rejection, argument validation, the allocation-free hot path, and the consistency of
// the generated Panda scene with the URDF (drift check).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "jolt/model/algorithms.h"
#include "jolt/model/inverse_kinematics.h"
#include "jolt/model/model.h"
#include "jolt/model/robot_profile.h"
#include "jolt/test_assets/counting_allocator.h"

namespace jolt::model {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

const std::string kAssets = std::string(JOLT_BINARY_DIR) + "/assets/";
const std::string kSources = std::string(JOLT_SOURCE_DIR) + "/sim/models/";
constexpr double kRelativeTolerance = 1e-9;
constexpr int kConfigurations = 300;

std::string ReadFile(const std::string& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// ||a - b|| <= tol ||b|| (with a tiny absolute floor for quantities that are exactly zero).
::testing::AssertionResult RelativelyNear(const MatrixXd& actual, const MatrixXd& expected,
                                          double tolerance, const std::string& what) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure() << what << ": size mismatch";
  }
  const double error = (actual - expected).norm();
  const double bound = tolerance * expected.norm() + 1e-12;
  if (error <= bound) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << what << ": |error| = " << error << " > " << bound << "\nactual:\n"
         << actual << "\nexpected:\n"
         << expected;
}

struct MujocoDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MujocoDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MujocoDeleter>;

MjModelPtr LoadMujoco(const std::string& path) {
  char error[1000] = "";
  MjModelPtr model(mj_loadXML(path.c_str(), nullptr, error, sizeof(error)));
  EXPECT_TRUE(model) << path << ": " << error;
  return model;
}

// MuJoCo stores each body inertia diagonalised (body_inertia, body_iquat); its 3x3 eigen solver
// (mju_eig3) is only accurate to ~3e-8 relative on the Panda's link 1 (Ixx 0.70337 next to
// Izz 0.009117). To compare the algorithms at 1e-9, redo that diagonalisation of the very same
// URDF numbers in double precision. Masses and centres of mass are MuJoCo's own.
void DiagonaliseInertiasExactly(const std::string& urdf_path, mjModel* m) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(urdf_path);
  ASSERT_TRUE(urdf);
  for (const auto& [name, link] : urdf->links_) {
    if (!link->inertial) continue;
    const urdf::Inertial& inertial = *link->inertial;
    const int body = mj_name2id(m, mjOBJ_BODY, name.c_str());
    ASSERT_GE(body, 0) << name;
    Eigen::Matrix3d inertia;
    inertia << inertial.ixx, inertial.ixy, inertial.ixz, inertial.ixy, inertial.iyy, inertial.iyz,
        inertial.ixz, inertial.iyz, inertial.izz;
    const auto& r = inertial.origin.rotation;
    const Eigen::Matrix3d origin = Eigen::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(origin * inertia *
                                                               origin.transpose());
    Eigen::Matrix3d axes = eigen.eigenvectors();
    if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
    const Eigen::Quaterniond frame(axes);
    m->body_iquat[4 * body] = frame.w();
    m->body_iquat[4 * body + 1] = frame.x();
    m->body_iquat[4 * body + 2] = frame.y();
    m->body_iquat[4 * body + 3] = frame.z();
    for (int k = 0; k < 3; ++k) m->body_inertia[3 * body + k] = eigen.eigenvalues()[k];
  }
}

// Robot under test: our model and MuJoCo's model of the same URDF, with the index maps.
class RobotComparison {
 public:
  explicit RobotComparison(const std::string& urdf_path, bool exact_inertias = true)
      : model_(Model::fromUrdfFile(urdf_path)), data_(model_), mj_model_(LoadMujoco(urdf_path)) {
    mjModel* m = mj_model_.get();
    if (exact_inertias) DiagonaliseInertiasExactly(urdf_path, m);
    // Pure rigid-body quantities only: no contacts or limits in mj_forward's constraint stage.
    m->opt.disableflags |= mjDSBL_CONTACT | mjDSBL_LIMIT | mjDSBL_FRICTIONLOSS;
    mj_data_.reset(mj_makeData(m));
    EXPECT_EQ(m->nv, model_.nv());
    for (const Joint& joint : model_.joints()) {
      const int id = mj_name2id(m, mjOBJ_JOINT, joint.name.c_str());
      EXPECT_GE(id, 0) << joint.name;
      dof_.push_back(m->jnt_dofadr[id]);
      qpos_.push_back(m->jnt_qposadr[id]);
      EXPECT_EQ(m->dof_damping[m->jnt_dofadr[id]], 0.0);
      EXPECT_EQ(m->dof_armature[m->jnt_dofadr[id]], 0.0);
    }
    for (const Frame& frame : model_.frames()) {
      const int id = mj_name2id(m, mjOBJ_BODY, frame.name.c_str());
      EXPECT_GE(id, 0) << frame.name;
      frame_body_.push_back(id);
    }
  }

  const Model& model() const { return model_; }
  Data& data() { return data_; }

  void RandomState(std::mt19937& rng, VectorXd& q, VectorXd& qd) const {
    q.resize(model_.nq());
    qd.resize(model_.nv());
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (int i = 0; i < model_.nq(); ++i) {
      const JointLimits& limits = model_.joints()[i].limits;
      const double lower = std::isfinite(limits.lower) ? limits.lower : -M_PI;
      const double upper = std::isfinite(limits.upper) ? limits.upper : M_PI;
      q[i] = lower + (upper - lower) * unit(rng);
      qd[i] = -2.0 + 4.0 * unit(rng);
    }
  }

  // Runs mj_forward at (q, qd).
  void Mujoco(const VectorXd& q, const VectorXd& qd) {
    const mjModel* m = mj_model_.get();
    mjData* d = mj_data_.get();
    mj_resetData(m, d);
    for (int i = 0; i < model_.nq(); ++i) {
      d->qpos[qpos_[i]] = q[i];
      d->qvel[dof_[i]] = qd[i];
    }
    mj_forward(m, d);
  }

  // MuJoCo vector/matrix in our joint order.
  VectorXd FromDofs(const mjtNum* values) const {
    VectorXd out(model_.nv());
    for (int i = 0; i < model_.nv(); ++i) out[i] = values[dof_[i]];
    return out;
  }
  MatrixXd FromDofColumns(const RowMatrixXd& matrix) const {
    MatrixXd out(matrix.rows(), model_.nv());
    for (int i = 0; i < model_.nv(); ++i) out.col(i) = matrix.col(dof_[i]);
    return out;
  }
  MatrixXd MassMatrix() const {
    RowMatrixXd full(model_.nv(), model_.nv());
    mj_fullM(mj_model_.get(), full.data(), mj_data_->qM);
    MatrixXd out(model_.nv(), model_.nv());
    for (int i = 0; i < model_.nv(); ++i) {
      for (int j = 0; j < model_.nv(); ++j) out(i, j) = full(dof_[i], dof_[j]);
    }
    return out;
  }
  // World-aligned 6 x nv Jacobian of the frame origin, from mj_jac.
  MatrixXd FrameJacobian(int frame, const Eigen::Vector3d& point) const {
    RowMatrixXd jacp(3, model_.nv()), jacr(3, model_.nv());
    mj_jac(mj_model_.get(), mj_data_.get(), jacp.data(), jacr.data(), point.data(),
           frame_body_[frame]);
    MatrixXd out(6, model_.nv());
    out.topRows(3) = FromDofColumns(jacp);
    out.bottomRows(3) = FromDofColumns(jacr);
    return out;
  }
  Eigen::Isometry3d FramePose(int frame) const {
    const int body = frame_body_[frame];
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Map<const Eigen::Vector3d>(mj_data_->xpos + 3 * body);
    pose.linear() =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(mj_data_->xmat + 9 * body);
    return pose;
  }
  MatrixXd ComJacobian() const {
    RowMatrixXd jacp(3, model_.nv());
    mj_jacSubtreeCom(mj_model_.get(), mj_data_.get(), jacp.data(), 0);
    return FromDofColumns(jacp);
  }
  Eigen::Vector3d Com() const { return Eigen::Map<const Eigen::Vector3d>(mj_data_->subtree_com); }
  const mjModel* mj_model() const { return mj_model_.get(); }
  mjData* mj_data() const { return mj_data_.get(); }
  const std::vector<int>& dofs() const { return dof_; }

 private:
  Model model_;
  Data data_;
  MjModelPtr mj_model_;
  MjDataPtr mj_data_;
  std::vector<int> dof_, qpos_, frame_body_;
};

// Every robot asset: the Panda, the branching test robot, the mobile YuMi (18 DoF) and the
// two Pandas composed into one tree (14 DoF, configs/robots/dual_panda.yaml).
class BothRobots : public ::testing::TestWithParam<std::string> {};

std::string robotTestName(const std::string& urdf) {
  if (urdf == "panda.urdf") return "Panda";
  if (urdf == "mobile_dual_arm.urdf") return "MobileDualArm";
  if (urdf == "dual_panda.urdf") return "DualPanda";
  return "MobileYumi";
}

INSTANTIATE_TEST_SUITE_P(Robots, BothRobots,
                         ::testing::Values("panda.urdf", "mobile_dual_arm.urdf", "mobile_yumi.urdf",
                                           "dual_panda.urdf"),
                         [](const auto& info) { return robotTestName(info.param); });

TEST_P(BothRobots, MatchesMujocoAtRandomStates) {
  RobotComparison robot(kAssets + GetParam());
  const Model& model = robot.model();
  Data& data = robot.data();
  std::mt19937 rng(20240611);
  VectorXd q, qd;
  Matrix6Xd J(6, model.nv());
  for (int sample = 0; sample < kConfigurations; ++sample) {
    robot.RandomState(rng, q, qd);
    SCOPED_TRACE("sample " + std::to_string(sample));
    update(model, data, q, qd);
    robot.Mujoco(q, qd);
    ASSERT_TRUE(RelativelyNear(data.mass_matrix, robot.MassMatrix(), kRelativeTolerance, "M"));
    ASSERT_TRUE(RelativelyNear(data.bias, robot.FromDofs(robot.mj_data()->qfrc_bias),
                               kRelativeTolerance, "h = qfrc_bias"));
    ASSERT_TRUE(RelativelyNear(data.com, robot.Com(), kRelativeTolerance, "COM"));
    ASSERT_TRUE(
        RelativelyNear(data.com_jacobian, robot.ComJacobian(), kRelativeTolerance, "COM Jacobian"));
    for (int f = 0; f < static_cast<int>(model.frames().size()); ++f) {
      const std::string& name = model.frames()[f].name;
      const Eigen::Isometry3d pose = framePose(model, data, f);
      const Eigen::Isometry3d expected = robot.FramePose(f);
      ASSERT_TRUE(RelativelyNear(pose.translation(), expected.translation(), kRelativeTolerance,
                                 name + " position"));
      ASSERT_TRUE(
          RelativelyNear(pose.linear(), expected.linear(), kRelativeTolerance, name + " rotation"));
      frameJacobian(model, data, f, J);
      ASSERT_TRUE(RelativelyNear(J, robot.FrameJacobian(f, expected.translation()),
                                 kRelativeTolerance, name + " Jacobian"));
      ASSERT_TRUE(RelativelyNear(frameVelocity(model, data, f), J * qd, kRelativeTolerance,
                                 name + " velocity"));
    }
    // Gravity = bias at rest; inverse dynamics = M qdd + h (mj_mulM + qfrc_bias).
    const VectorXd zero = VectorXd::Zero(model.nv());
    robot.Mujoco(q, zero);
    ASSERT_TRUE(RelativelyNear(gravity(model, data, q), robot.FromDofs(robot.mj_data()->qfrc_bias),
                               kRelativeTolerance, "g"));
    robot.Mujoco(q, qd);
    VectorXd qdd(model.nv());
    for (int i = 0; i < model.nv(); ++i) qdd[i] = std::uniform_real_distribution<>(-5, 5)(rng);
    VectorXd qacc = VectorXd::Zero(model.nv()), mass_times_qacc(model.nv());
    for (int i = 0; i < model.nv(); ++i) qacc[robot.dofs()[i]] = qdd[i];
    mj_mulM(robot.mj_model(), robot.mj_data(), mass_times_qacc.data(), qacc.data());
    VectorXd expected_tau =
        robot.FromDofs(mass_times_qacc.data()) + robot.FromDofs(robot.mj_data()->qfrc_bias);
    ASSERT_TRUE(RelativelyNear(inverseDynamics(model, data, q, qd, qdd), expected_tau,
                               kRelativeTolerance, "inverse dynamics"));
  }
}

// Without the exact diagonalisation the agreement is bounded by MuJoCo's mju_eig3 (~1e-7).
TEST_P(BothRobots, MatchesMujocoWithItsOwnInertiasToItsPrecision) {
  RobotComparison robot(kAssets + GetParam(), /*exact_inertias=*/false);
  std::mt19937 rng(3);
  VectorXd q, qd;
  for (int sample = 0; sample < 50; ++sample) {
    robot.RandomState(rng, q, qd);
    update(robot.model(), robot.data(), q, qd);
    robot.Mujoco(q, qd);
    ASSERT_TRUE(RelativelyNear(robot.data().mass_matrix, robot.MassMatrix(), 2e-7, "M"));
    ASSERT_TRUE(
        RelativelyNear(robot.data().bias, robot.FromDofs(robot.mj_data()->qfrc_bias), 2e-7, "h"));
  }
}

TEST_P(BothRobots, SolveAndTaskInertiasMatchDenseAlgebra) {
  RobotComparison robot(kAssets + GetParam());
  const Model& model = robot.model();
  Data& data = robot.data();
  std::mt19937 rng(7);
  VectorXd q, qd;
  Matrix6Xd J(6, model.nv());
  MatrixUpTo6d lambda;
  const int frame = model.frameId(GetParam() == "panda.urdf"             ? "panda_contact"
                                  : GetParam() == "mobile_dual_arm.urdf" ? "left_ee"
                                  : GetParam() == "dual_panda.urdf"      ? "right_panda_contact"
                                                                         : "yumi_contact_l");
  for (int sample = 0; sample < 100; ++sample) {
    robot.RandomState(rng, q, qd);
    update(model, data, q, qd);
    robot.Mujoco(q, qd);
    // M and J are checked against MuJoCo above; here the factorisation and the task-space
    // algebra are checked against dense Eigen algebra on the same M and J (comparing with
    // MuJoCo's M would only measure the conditioning of M).
    const MatrixXd M = data.mass_matrix;
    frameJacobian(model, data, frame, J);
    const MatrixXd Minv = M.llt().solve(MatrixXd::Identity(model.nv(), model.nv()));
    ASSERT_TRUE(RelativelyNear(M, robot.MassMatrix(), kRelativeTolerance, "M"));
    MatrixXd B = J.transpose();
    solveM(model, data, B);
    ASSERT_TRUE(RelativelyNear(B, Minv * J.transpose(), kRelativeTolerance, "M^-1 J^T"));
    const MatrixXd Jv = J.topRows(3);
    const Eigen::Matrix3d lambda_t = (Jv * Minv * Jv.transpose()).inverse();
    operationalSpaceInertia(model, data, J.topRows(3), lambda);
    ASSERT_TRUE(RelativelyNear(lambda, lambda_t, kRelativeTolerance, "Lambda_t"));
    Eigen::Vector3d direction(std::uniform_real_distribution<>(-1, 1)(rng), 0.3, -0.5);
    const Eigen::Vector3d h = direction.normalized();
    EXPECT_NEAR(directionalInertia(model, data, J, direction), h.dot(lambda_t * h),
                kRelativeTolerance * h.dot(lambda_t * h));
    EXPECT_NEAR(effectiveMass(model, data, J, direction), 1.0 / h.dot(lambda_t.inverse() * h),
                kRelativeTolerance * h.dot(lambda_t * h));
    MatrixUpTo6d lambda6;
    operationalSpaceInertia(model, data, J, lambda6);
    if (model.nv() >= 6) {
      ASSERT_TRUE(RelativelyNear(lambda6, (J * Minv * J.transpose()).inverse(), 1e-7, "6D Lambda"));
    }
  }
}

// Jacobians by central differences of the frame pose; Jdot qd by central differences of J
// along the motion (q + t qd).
TEST_P(BothRobots, JacobiansAndJdotQdMatchFiniteDifferences) {
  const Model model = Model::fromUrdfFile(kAssets + GetParam());
  Data data(model), scratch(model);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Matrix6Xd J(6, model.nv()), J_plus(6, model.nv()), J_minus(6, model.nv());
  constexpr double kStep = 1e-6;
  for (int sample = 0; sample < 50; ++sample) {
    VectorXd q(model.nq()), qd(model.nv());
    for (int i = 0; i < model.nq(); ++i) {
      q[i] = unit(rng);
      qd[i] = 2.0 * unit(rng);
    }
    forwardKinematics(model, data, q, qd);
    for (int f = 0; f < static_cast<int>(model.frames().size()); ++f) {
      const std::string& name = model.frames()[f].name;
      frameJacobian(model, data, f, J);
      Matrix6Xd numeric(6, model.nv());
      for (int j = 0; j < model.nv(); ++j) {
        VectorXd dq = VectorXd::Zero(model.nv());
        dq[j] = kStep;
        forwardKinematics(model, scratch, q + dq);
        const Eigen::Isometry3d plus = framePose(model, scratch, f);
        forwardKinematics(model, scratch, q - dq);
        const Eigen::Isometry3d minus = framePose(model, scratch, f);
        numeric.col(j).head<3>() = (plus.translation() - minus.translation()) / (2 * kStep);
        const Eigen::AngleAxisd rotation(plus.linear() * minus.linear().transpose());
        numeric.col(j).tail<3>() = rotation.angle() * rotation.axis() / (2 * kStep);
      }
      ASSERT_TRUE(RelativelyNear(J, numeric, 1e-7, name + " Jacobian vs finite differences"));
      forwardKinematics(model, scratch, q + kStep * qd);
      frameJacobian(model, scratch, f, J_plus);
      forwardKinematics(model, scratch, q - kStep * qd);
      frameJacobian(model, scratch, f, J_minus);
      const Vector6d numeric_jdot_qd = (J_plus - J_minus) * qd / (2 * kStep);
      ASSERT_TRUE(RelativelyNear(frameJdotQd(model, data, f), numeric_jdot_qd, 1e-6,
                                 name + " Jdot qd vs finite differences"));
    }
  }
}

TEST_P(BothRobots, HotPathDoesNotAllocate) {
  const Model model = Model::fromUrdfFile(kAssets + GetParam());
  Data data(model);
  const int frame = static_cast<int>(model.frames().size()) - 1;
  VectorXd q = VectorXd::Constant(model.nq(), 0.3), qd = VectorXd::Constant(model.nv(), -0.2);
  VectorXd qdd = VectorXd::Constant(model.nv(), 0.1);
  Matrix6Xd J(6, model.nv());
  MatrixUpTo6d lambda;
  MatrixXd minv_jt(model.nv(), 6);
  const Eigen::Vector3d direction(1.0, 0.0, 0.0);
  update(model, data, q, qd);  // warm-up outside the counted window
  g_allocations = 0;
  g_count_allocations = true;
  for (int i = 0; i < 10; ++i) {
    q[0] += 0.01;
    update(model, data, q, qd);
    frameJacobian(model, data, frame, J);
    frameJdotQd(model, data, frame);
    minv_jt = J.transpose();
    solveM(model, data, minv_jt);
    operationalSpaceInertia(model, data, J, lambda);
    directionalInertia(model, data, J, direction);
    inverseDynamics(model, data, q, qd, qdd);
    gravity(model, data, q);
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(ModelParsing, PandaHasPublishedLimitsAndFrames) {
  const Model model = Model::fromUrdfFile(kAssets + "panda.urdf");
  ASSERT_EQ(model.nq(), 7);
  for (int i = 0; i < 7; ++i)
    EXPECT_EQ(model.joints()[i].name, "panda_joint" + std::to_string(i + 1));
  EXPECT_DOUBLE_EQ(model.joints()[3].limits.lower, -3.0718);
  EXPECT_DOUBLE_EQ(model.joints()[5].limits.upper, 3.7525);
  EXPECT_DOUBLE_EQ(model.effortLimits()[4], 12.0);
  EXPECT_DOUBLE_EQ(model.velocityLimits()[6], 2.61);
  // Link masses of the design digest; hand (0.73 kg) merged into body 7.
  EXPECT_NEAR(model.bodyInertias()[0].mass, 4.970684, 1e-12);
  EXPECT_NEAR(model.bodyInertias()[6].mass, 0.735522 + 0.73, 1e-12);
  const int contact = model.frameId("panda_contact");
  EXPECT_EQ(model.frames()[contact].body, 6);
  // Home pose: the pad face is where the published Panda TCP is (0.307, 0, 0.487).
  Data data(model);
  VectorXd q(7);
  q << 0, -M_PI / 4, 0, -3 * M_PI / 4, 0, M_PI / 2, M_PI / 4;
  forwardKinematics(model, data, q);
  EXPECT_LT(
      (framePose(model, data, contact).translation() - Eigen::Vector3d(0.307, 0.0, 0.487)).norm(),
      1e-3);
}

TEST(ModelParsing, MobileDualArmIsABranchingTree) {
  const Model model = Model::fromUrdfFile(kAssets + "mobile_dual_arm.urdf");
  ASSERT_EQ(model.nq(), 12);
  EXPECT_EQ(model.joints()[0].type, JointType::kPrismatic);
  EXPECT_EQ(model.joints()[model.jointId("base_yaw_joint")].type, JointType::kContinuous);
  const int torso = model.jointId("torso_lift_joint");
  EXPECT_EQ(model.joints()[model.jointId("left_joint1")].parent, torso);
  EXPECT_EQ(model.joints()[model.jointId("right_joint1")].parent, torso);
  Data data(model);
  massMatrix(model, data, VectorXd::Zero(12));
  // Left and right arm joints do not couple.
  EXPECT_EQ(data.mass_matrix(model.jointId("left_joint2"), model.jointId("right_joint3")), 0.0);
}

// The mobile YuMi of seed 003 §2: q = [base x, y, yaw, torso, right arm 7, left arm 7] (the
// seed stacks the torso last; a tree's depth-first order puts it before the arms it carries),
// the arms' joints as yumi_description names them, the arms mirror images about the x-z plane.
TEST(ModelParsing, MobileYumiHasTheSeedsEighteenJoints) {
  const Model model = Model::fromUrdfFile(kAssets + "mobile_yumi.urdf");
  ASSERT_EQ(model.nv(), 18);
  EXPECT_EQ(model.joints()[model.jointId("base_x_joint")].type, JointType::kPrismatic);
  EXPECT_EQ(model.joints()[model.jointId("base_yaw_joint")].type, JointType::kContinuous);
  EXPECT_EQ(model.jointId("torso_joint"), 3);
  const int torso = model.jointId("torso_joint");
  EXPECT_EQ(model.joints()[model.jointId("yumi_joint_1_r")].parent, torso);
  EXPECT_EQ(model.joints()[model.jointId("yumi_joint_1_l")].parent, torso);
  // yumi_description's limits: joint 2 in [-143.5, 43.5] deg, joint 4 at 400 deg/s.
  const JointLimits& shoulder = model.joints()[model.jointId("yumi_joint_2_l")].limits;
  EXPECT_NEAR(shoulder.lower, -143.5 * M_PI / 180, 1e-9);
  EXPECT_NEAR(shoulder.upper, 43.5 * M_PI / 180, 1e-9);
  EXPECT_NEAR(model.joints()[model.jointId("yumi_joint_4_r")].limits.velocity, 400 * M_PI / 180,
              1e-9);
  // At q = 0 the wrist contact frames mirror each other about the x-z plane (joint 1's origin
  // rpy differs by the description's 4-digit rounding: 2 mm).
  Data data(model);
  forwardKinematics(model, data, VectorXd::Zero(18));
  const Eigen::Vector3d right =
      framePose(model, data, model.frameId("yumi_contact_r")).translation();
  const Eigen::Vector3d left =
      framePose(model, data, model.frameId("yumi_contact_l")).translation();
  EXPECT_NEAR(right.x(), left.x(), 2e-3);
  EXPECT_NEAR(right.y(), -left.y(), 2e-3);
  EXPECT_NEAR(right.z(), left.z(), 2e-3);
  // The right arm's shoulder on the robot's right (-y).
  EXPECT_LT(framePose(model, data, model.frameId("yumi_link_1_r")).translation().y(), -0.07);
  // Left and right arm joints do not couple in the mass matrix; the base couples with both.
  massMatrix(model, data, VectorXd::Zero(18));
  EXPECT_EQ(data.mass_matrix(model.jointId("yumi_joint_2_l"), model.jointId("yumi_joint_3_r")),
            0.0);
  EXPECT_NE(data.mass_matrix(model.jointId("base_x_joint"), model.jointId("yumi_joint_2_r")), 0.0);
}

// The profile's velocity servos must name joints of the model, one acceleration limit each.
TEST(ModelParsing, VelocityServoOfTheProfileNamesModelJoints) {
  const Model model = Model::fromUrdfFile(kAssets + "mobile_yumi.urdf");
  jolt::model::RobotProfile profile;
  profile.name = "mobile_yumi";
  profile.velocity_servo = jolt::model::VelocityServoSpec{};
  profile.velocity_servo->joints = {"base_x_joint", "base_yaw_joint"};
  profile.velocity_servo->acceleration_limits = {1.0, 1.5};
  EXPECT_NO_THROW(profile.validate(model));
  profile.velocity_servo->joints[1] = "base_pitch_joint";
  try {
    profile.validate(model);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("velocity_servo names no joint of the model: "
                                         "'base_pitch_joint'"),
              std::string::npos)
        << e.what();
  }
  profile.velocity_servo->acceleration_limits.pop_back();
  EXPECT_THROW(profile.validate(model), std::invalid_argument);
}

TEST(ModelParsing, UnknownFrameListsKnownNames) {
  const Model model = Model::fromUrdfFile(kAssets + "panda.urdf");
  try {
    model.frameId("panda_tool");
    FAIL() << "expected std::out_of_range";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("panda_tool"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("panda_contact"), std::string::npos);
  }
}

// A small valid URDF to break in different ways.
std::string TwoLinkUrdf(const std::string& link1_inertial, const std::string& extra = "",
                        const std::string& parent = "base") {
  return R"(<robot name="bad"><link name="base"/>
    <joint name="j1" type="revolute"><parent link=")" +
         parent + R"("/><child link="link1"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    <link name="link1">)" +
         link1_inertial + R"(</link>)" + extra + "</robot>";
}
const std::string kGoodInertial =
    R"(<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>)";

void ExpectModelError(const std::string& urdf, const std::vector<std::string>& mentions) {
  try {
    Model::fromUrdfString(urdf);
    FAIL() << "expected ModelError for:\n" << urdf;
  } catch (const ModelError& e) {
    for (const auto& word : mentions) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos)
          << "message '" << e.what() << "' does not mention '" << word << "'";
    }
  }
}

TEST(BadModels, ValidBaselineParses) {
  EXPECT_EQ(Model::fromUrdfString(TwoLinkUrdf(kGoodInertial)).nq(), 1);
}

TEST(BadModels, MissingInertiaNamesLinkAndJoint) {
  ExpectModelError(TwoLinkUrdf(""), {"link1", "j1", "inertial"});
}

TEST(BadModels, UnknownParentNamesJointAndLink) {
  ExpectModelError(TwoLinkUrdf(kGoodInertial, "", "nowhere"), {"j1", "nowhere"});
}

TEST(BadModels, ZeroMassMovingLinkNamesLink) {
  ExpectModelError(
      TwoLinkUrdf(
          R"(<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>)"),
      {"link1", "j1", "zero mass"});
}

TEST(BadModels, LoopNamesLink) {
  // link2 is attached to link1, then a joint closes the loop back onto link1.
  const std::string loop =
      R"(<joint name="j2" type="fixed"><parent link="link1"/><child link="link2"/></joint>
      <link name="link2"/>
      <joint name="j3" type="fixed"><parent link="link2"/><child link="link1"/></joint>)";
  ExpectModelError(TwoLinkUrdf(kGoodInertial, loop), {"link1", "loop"});
}

TEST(BadModels, PureCycleWithoutSecondParentIsCaught) {
  ExpectModelError(R"(<robot name="cycle"><link name="a"/><link name="b"/>
      <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint></robot>)",
                   {"loop"});
}

TEST(BadModels, ImpossibleInertiaAndUnsupportedJointAreRejected) {
  ExpectModelError(
      TwoLinkUrdf(
          R"(<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.5"/></inertial>)"),
      {"link1", "inertia"});
  std::string floating = TwoLinkUrdf(kGoodInertial);
  floating.replace(floating.find("revolute"), 8, "floating");
  ExpectModelError(floating, {"j1", "unsupported"});
}

// --- Regression tests of the model review ------------------------------------------------------

// One revolute joint j1 (axis z) moving link1, with a configurable <limit> and link1 body.
std::string OneJointUrdf(const std::string& link1_body, const std::string& limit,
                         const std::string& extra = "", const std::string& type = "revolute") {
  return R"(<robot name="t"><link name="base"/>
    <joint name="j1" type=")" +
         type + R"("><parent link="base"/><child link="link1"/><axis xyz="0 0 1"/>)" + limit +
         R"(</joint><link name="link1">)" + link1_body + "</link>" + extra + "</robot>";
}
const std::string kGoodLimit = R"(<limit lower="-1" upper="1" effort="10" velocity="2"/>)";

std::string Inertial(const std::string& mass, const std::string& inertia,
                     const std::string& origin = "0 0 0") {
  return R"(<inertial><origin xyz=")" + origin + R"("/><mass value=")" + mass + R"("/><inertia )" +
         inertia + "/></inertial>";
}
std::string DiagonalInertia(const std::string& ixx, const std::string& iyy,
                            const std::string& izz) {
  return R"(ixx=")" + ixx + R"(" ixy="0" ixz="0" iyy=")" + iyy + R"(" iyz="0" izz=")" + izz +
         R"(")";
}

// Defect 1: a massless moving link's rotational inertia was dropped when merging its fixed
// children (MergeInertia returned early on zero combined mass).
TEST(InertiaMerge, MasslessLinkKeepsItsRotationalInertia) {
  const std::string child =
      R"(<joint name="f" type="fixed"><parent link="link1"/><child link="link2"/>
      <origin xyz="0.2 0 0"/></joint>
      <link name="link2">)" +
      Inertial("1", DiagonalInertia("0.01", "0.01", "0.01")) + "</link>";
  // Massless link1 with I = 0.1 about an off-origin "COM" (irrelevant for a massless part).
  const Model model = Model::fromUrdfString(OneJointUrdf(
      Inertial("0", DiagonalInertia("0.1", "0.1", "0.1"), "0 0.3 0"), kGoodLimit, child));
  const BodyInertia& body = model.bodyInertias()[0];
  EXPECT_DOUBLE_EQ(body.mass, 1.0);
  EXPECT_TRUE(RelativelyNear(body.com, Eigen::Vector3d(0.2, 0, 0), 1e-15, "com"));
  EXPECT_TRUE(RelativelyNear(body.rotational, 0.11 * Eigen::Matrix3d::Identity(), 1e-15,
                             "rotational inertia about the COM"));
  // Joint-space inertia: 0.11 + m d^2 = 0.11 + 0.04.
  Data data(model);
  EXPECT_NEAR(massMatrix(model, data, VectorXd::Zero(1))(0, 0), 0.15, 1e-15);
}

// Companion of the above (passed before the fix too): two massive parts.
TEST(InertiaMerge, ParallelAxisAboutTheCombinedCom) {
  // 1 kg at the joint origin, 3 kg 0.4 m along x: COM at 0.3, Izz = 0.1 + 0.02 + 1 * 0.3^2 +
  // 3 * 0.1^2.
  const std::string child =
      R"(<joint name="f" type="fixed"><parent link="link1"/><child link="link2"/>
      <origin xyz="0.4 0 0"/></joint>
      <link name="link2">)" +
      Inertial("3", DiagonalInertia("0.02", "0.02", "0.02")) + "</link>";
  const Model model = Model::fromUrdfString(
      OneJointUrdf(Inertial("1", DiagonalInertia("0.1", "0.1", "0.1")), kGoodLimit, child));
  const BodyInertia& body = model.bodyInertias()[0];
  EXPECT_DOUBLE_EQ(body.mass, 4.0);
  EXPECT_NEAR(body.com.x(), 0.3, 1e-15);
  EXPECT_NEAR(body.rotational(2, 2), 0.12 + 0.09 + 0.03, 1e-14);
  EXPECT_NEAR(body.rotational(1, 1), 0.12 + 0.09 + 0.03, 1e-14);
  EXPECT_NEAR(body.rotational(0, 0), 0.12, 1e-14);
}

// Defect 2: non-finite numbers. urdfdom reads ixx="nan" as an all-zero inertia and mass="nan"
// as zero mass; every number must be rejected with the link/joint and the attribute named.
TEST(BadModels, NonFiniteNumbersNameLinkAndAttribute) {
  const std::string I = DiagonalInertia("0.1", "0.1", "0.1");
  ExpectModelError(OneJointUrdf(Inertial("1", DiagonalInertia("nan", "0.1", "0.1")), kGoodLimit),
                   {"link1", "ixx", "nan", "not a finite number"});
  ExpectModelError(OneJointUrdf(Inertial("1", DiagonalInertia("0.1", "0.1", "inf")), kGoodLimit),
                   {"link1", "izz", "inf"});
  ExpectModelError(OneJointUrdf(Inertial("nan", I), kGoodLimit), {"link1", "mass", "nan"});
  ExpectModelError(OneJointUrdf(Inertial("inf", I), kGoodLimit), {"link1", "mass", "inf"});
  ExpectModelError(OneJointUrdf(Inertial("1", I, "0 nan 0"), kGoodLimit),
                   {"link1", "origin", "xyz", "nan"});
  ExpectModelError(OneJointUrdf(Inertial("-1", I), kGoodLimit), {"link1", "negative mass"});
  ExpectModelError(
      OneJointUrdf(Inertial("1", I), R"(<limit lower="nan" upper="1" effort="1" velocity="1"/>)"),
      {"j1", "lower", "nan"});
}

TEST(BadModels, ImpossibleInertiaMessageSaysWhichCondition) {
  // Off-diagonal term larger than the diagonal: not positive semi-definite.
  ExpectModelError(
      OneJointUrdf(Inertial("1", R"(ixx="0.1" ixy="0.5" ixz="0" iyy="0.1" iyz="0" izz="0.1")"),
                   kGoodLimit),
      {"link1", "positive semi-definite"});
  ExpectModelError(OneJointUrdf(Inertial("1", DiagonalInertia("0.1", "0.1", "0.3")), kGoodLimit),
                   {"link1", "triangle inequality"});
}

// Defect 2: zero inertia with the COM on a revolute axis loaded, then update() threw "mass
// matrix is not positive definite" in the control cycle. Now rejected at load, naming the joint.
TEST(BadModels, SingularMassMatrixAtReferenceConfigurationNamesJoint) {
  const std::string zero = DiagonalInertia("0", "0", "0");
  ExpectModelError(OneJointUrdf(Inertial("1", zero), kGoodLimit),
                   {"j1", "link1", "not positive definite", "reference configuration"});
  // A point mass off the axis, or on a prismatic joint, is a valid model.
  EXPECT_NO_THROW(Model::fromUrdfString(OneJointUrdf(Inertial("1", zero, "0.1 0 0"), kGoodLimit)));
  EXPECT_NO_THROW(
      Model::fromUrdfString(OneJointUrdf(Inertial("1", zero), kGoodLimit, "", "prismatic")));
}

TEST(BadModels, ReferenceConfigurationIsZeroClampedIntoTheLimits) {
  // link1: point mass on the j1 axis. j2 (about x) carries a point mass 0.5 m along z, which is
  // on the j1 axis exactly at q2 = 0: M is singular at q = 0 and regular elsewhere.
  auto urdf = [](const std::string& j2_limit) {
    const std::string zero = DiagonalInertia("0", "0", "0");
    return OneJointUrdf(
        Inertial("1", zero), kGoodLimit,
        R"(<joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
        <axis xyz="1 0 0"/>)" +
            j2_limit + R"(</joint><link name="link2">)" + Inertial("1", zero, "0 0 0.5") +
            "</link>");
  };
  ExpectModelError(urdf(R"(<limit lower="-1" upper="1" effort="1" velocity="1"/>)"),
                   {"j1", "not positive definite"});
  // q2 clamped to 0.3: the mass is off the j1 axis.
  const Model model =
      Model::fromUrdfString(urdf(R"(<limit lower="0.3" upper="1" effort="1" velocity="1"/>)"));
  EXPECT_EQ(model.nq(), 2);
}

// Defect 3: velocity/effort limits <= 0 silently became +inf (unlimited).
TEST(BadModels, NonPositiveVelocityOrEffortLimitNamesJointAndValue) {
  const std::string I = Inertial("1", DiagonalInertia("0.1", "0.1", "0.1"));
  ExpectModelError(OneJointUrdf(I, R"(<limit lower="-1" upper="1" effort="0" velocity="2"/>)"),
                   {"j1", "effort", "\"0\""});
  ExpectModelError(OneJointUrdf(I, R"(<limit lower="-1" upper="1" effort="10" velocity="-2"/>)"),
                   {"j1", "velocity", "-2"});
  ExpectModelError(OneJointUrdf(I, R"(<limit effort="-5" velocity="1"/>)", "", "continuous"),
                   {"j1", "effort", "-5"});
  // A continuous joint without <limit> stays unlimited (documented rule).
  const Model continuous = Model::fromUrdfString(OneJointUrdf(I, "", "", "continuous"));
  EXPECT_EQ(continuous.velocityLimits()[0], std::numeric_limits<double>::infinity());
  EXPECT_EQ(continuous.effortLimits()[0], std::numeric_limits<double>::infinity());
  const Model limited = Model::fromUrdfString(OneJointUrdf(I, kGoodLimit));
  EXPECT_EQ(limited.velocityLimits()[0], 2.0);
  EXPECT_EQ(limited.effortLimits()[0], 10.0);
}

// operationalSpaceInertia silently returned a huge Lambda for a rank-deficient task.
TEST(TaskInertia, RankDeficientTaskThrows) {
  const Model model = Model::fromUrdfFile(kAssets + "panda.urdf");
  Data data(model);
  const int contact = model.frameId("panda_contact");
  Matrix6Xd J(6, 7);
  MatrixUpTo6d lambda;
  VectorXd q(7);
  q << 0.3, -0.5, 0.2, -2.0, 0.4, 1.8, -0.6;
  update(model, data, q, VectorXd::Zero(7));
  frameJacobian(model, data, contact, J);
  EXPECT_NO_THROW(operationalSpaceInertia(model, data, J, lambda));
  // Dependent rows: the x row twice.
  MatrixXd dependent(2, 7);
  dependent << J.row(0), J.row(0);
  try {
    operationalSpaceInertia(model, data, dependent, lambda);
    FAIL() << "expected std::runtime_error, got Lambda =\n" << lambda;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("rank deficient"), std::string::npos) << e.what();
  }
  // Singular configuration: at q = 0 (arm stretched straight up) the 6D contact Jacobian has
  // rank 5 (one singular value is exactly zero).
  update(model, data, VectorXd::Zero(7), VectorXd::Zero(7));
  frameJacobian(model, data, contact, J);
  EXPECT_THROW(operationalSpaceInertia(model, data, J, lambda), std::runtime_error);
  // effectiveMass needs no inversion and stays defined.
  EXPECT_TRUE(std::isfinite(effectiveMass(model, data, J, Eigen::Vector3d(1, 0, 0))));
}

// Data of another model used to index out of its buffers.
TEST(ArgumentValidation, DataOfAnotherModelIsRejected) {
  const Model panda = Model::fromUrdfFile(kAssets + "panda.urdf");
  const Model mobile = Model::fromUrdfFile(kAssets + "mobile_dual_arm.urdf");
  Data mobile_data(mobile);
  Data panda_data(panda);
  update(panda, panda_data, VectorXd::Zero(7), VectorXd::Zero(7));
  try {
    update(panda, mobile_data, VectorXd::Zero(7), VectorXd::Zero(7));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Data was built for a model with 12 bodies"),
              std::string::npos)
        << e.what();
  }
  Matrix6Xd J(6, 7);
  EXPECT_THROW(frameJacobian(panda, mobile_data, 3, J), std::invalid_argument);
  EXPECT_THROW(framePose(panda, mobile_data, 0), std::invalid_argument);
  EXPECT_THROW(frameJdotQd(panda, mobile_data, 3), std::invalid_argument);
  MatrixXd B = MatrixXd::Zero(7, 1);
  EXPECT_THROW(solveM(panda, mobile_data, B), std::invalid_argument);
  MatrixUpTo6d lambda;
  EXPECT_THROW(operationalSpaceInertia(panda, mobile_data, J, lambda), std::invalid_argument);
  EXPECT_THROW(factorizeMassMatrix(panda, mobile_data), std::invalid_argument);
}

TEST(ArgumentValidation, SizesAndNonFiniteValuesAreNamed) {
  const Model model = Model::fromUrdfFile(kAssets + "panda.urdf");
  Data data(model);
  try {
    update(model, data, VectorXd::Zero(6), VectorXd::Zero(7));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("q has size 6, expected 7"), std::string::npos);
  }
  VectorXd qd = VectorXd::Zero(7);
  qd[2] = std::nan("");
  try {
    update(model, data, VectorXd::Zero(7), qd);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("qd[2]"), std::string::npos) << e.what();
  }
  Data fresh(model);
  Matrix6Xd J(6, 7);
  EXPECT_THROW(frameJacobian(model, fresh, 3, J), std::logic_error);
  EXPECT_THROW(frameJacobian(model, fresh, 99, J), std::invalid_argument);
}

// --- Scene/URDF drift check --------------------------------------------------------------------

Eigen::Matrix3d BodyInertiaInBodyFrame(const mjModel* m, int body) {
  const Eigen::Quaterniond q(m->body_iquat[4 * body], m->body_iquat[4 * body + 1],
                             m->body_iquat[4 * body + 2], m->body_iquat[4 * body + 3]);
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  const Eigen::Vector3d principal = Eigen::Map<const Eigen::Vector3d>(m->body_inertia + 3 * body);
  return R * principal.asDiagonal() * R.transpose();
}

TEST(SceneConsistency, GeneratedSceneMatchesUrdf) {
  MjModelPtr urdf(LoadMujoco(kAssets + "panda.urdf"));
  MjModelPtr scene(LoadMujoco(kAssets + "panda_scene.xml"));
  ASSERT_TRUE(urdf && scene);
  const Model model = Model::fromUrdfFile(kAssets + "panda.urdf");
  for (const Frame& frame : model.frames()) {
    SCOPED_TRACE(frame.name);
    const int a = mj_name2id(urdf.get(), mjOBJ_BODY, frame.name.c_str());
    const int b = mj_name2id(scene.get(), mjOBJ_BODY, frame.name.c_str());
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0) << "scene lacks body " << frame.name;
    EXPECT_NEAR(urdf->body_mass[a], scene->body_mass[b], 1e-12);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(urdf->body_ipos[3 * a + k], scene->body_ipos[3 * b + k], 1e-12);
      if (frame.body >= 0 || frame.name != "panda_link0") {
        EXPECT_NEAR(urdf->body_pos[3 * a + k], scene->body_pos[3 * b + k], 1e-12);
      }
    }
    EXPECT_TRUE(RelativelyNear(BodyInertiaInBodyFrame(scene.get(), b),
                               BodyInertiaInBodyFrame(urdf.get(), a), 1e-9, "inertia"));
    const Eigen::Vector4d qa = Eigen::Map<const Eigen::Vector4d>(urdf->body_quat + 4 * a);
    const Eigen::Vector4d qb = Eigen::Map<const Eigen::Vector4d>(scene->body_quat + 4 * b);
    EXPECT_LT(std::min((qa - qb).norm(), (qa + qb).norm()), 1e-12) << "body orientation";
    const char* parent_a = mj_id2name(urdf.get(), mjOBJ_BODY, urdf->body_parentid[a]);
    const char* parent_b = mj_id2name(scene.get(), mjOBJ_BODY, scene->body_parentid[b]);
    EXPECT_STREQ(parent_a ? parent_a : "world", parent_b ? parent_b : "world");
  }
  for (const Joint& joint : model.joints()) {
    SCOPED_TRACE(joint.name);
    const int a = mj_name2id(urdf.get(), mjOBJ_JOINT, joint.name.c_str());
    const int b = mj_name2id(scene.get(), mjOBJ_JOINT, joint.name.c_str());
    ASSERT_GE(b, 0);
    EXPECT_EQ(urdf->jnt_type[a], scene->jnt_type[b]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(urdf->jnt_axis[3 * a + k], scene->jnt_axis[3 * b + k], 1e-12);
      EXPECT_NEAR(urdf->jnt_pos[3 * a + k], scene->jnt_pos[3 * b + k], 1e-12);
    }
    EXPECT_NEAR(scene->jnt_range[2 * b], joint.limits.lower, 1e-12);
    EXPECT_NEAR(scene->jnt_range[2 * b + 1], joint.limits.upper, 1e-12);
    // The scene adds damping/dry friction on purpose (model mismatch for the controller).
    EXPECT_GT(scene->dof_damping[scene->jnt_dofadr[b]], 0.0);
    const std::string motor = joint.name + "_motor";
    const int actuator = mj_name2id(scene.get(), mjOBJ_ACTUATOR, motor.c_str());
    ASSERT_GE(actuator, 0) << motor;
    EXPECT_EQ(scene->actuator_trnid[2 * actuator], b);
    EXPECT_DOUBLE_EQ(scene->actuator_gear[6 * actuator], 1.0);
    EXPECT_DOUBLE_EQ(scene->actuator_ctrlrange[2 * actuator + 1], joint.limits.effort);
    EXPECT_DOUBLE_EQ(scene->actuator_ctrlrange[2 * actuator], -joint.limits.effort);
  }
  // Same dynamics at a random state (rigid-body part only).
  MjDataPtr scene_data(mj_makeData(scene.get()));
  Data data(model);
  VectorXd q(7), qd(7);
  q << 0.3, -0.5, 0.2, -2.0, 0.4, 1.8, -0.6;
  qd << 0.5, -0.4, 0.3, 0.2, -0.6, 0.7, 1.0;
  for (int i = 0; i < 7; ++i) {
    const int j = mj_name2id(scene.get(), mjOBJ_JOINT, model.joints()[i].name.c_str());
    scene_data->qpos[scene->jnt_qposadr[j]] = q[i];
    scene_data->qvel[scene->jnt_dofadr[j]] = qd[i];
  }
  mj_forward(scene.get(), scene_data.get());
  update(model, data, q, qd);
  const int site = mj_name2id(scene.get(), mjOBJ_SITE, "ee_contact");
  ASSERT_GE(site, 0);
  const Eigen::Isometry3d contact = framePose(model, data, model.frameId("panda_contact"));
  EXPECT_TRUE(RelativelyNear(Eigen::Map<const Eigen::Vector3d>(scene_data->site_xpos + 3 * site),
                             contact.translation(), 1e-9, "ee_contact site"));
  for (int i = 0; i < 7; ++i) {
    const int j = mj_name2id(scene.get(), mjOBJ_JOINT, model.joints()[i].name.c_str());
    EXPECT_NEAR(scene_data->qfrc_bias[scene->jnt_dofadr[j]], data.bias[i], 1e-9 * data.bias.norm());
  }
  // Named scene objects of the contract.
  for (const char* body : {"box"}) EXPECT_GE(mj_name2id(scene.get(), mjOBJ_BODY, body), 0);
  for (const char* geom : {"box", "wall", "obstacle", "table"}) {
    EXPECT_GE(mj_name2id(scene.get(), mjOBJ_GEOM, geom), 0) << geom;
  }
  for (const char* camera : {"cam_front", "cam_top"}) {
    EXPECT_GE(mj_name2id(scene.get(), mjOBJ_CAMERA, camera), 0) << camera;
  }
  // Documented contact model of the impact partners (docs/model.md).
  for (const char* geom : {"impact_pad", "box", "wall"}) {
    const int id = mj_name2id(scene.get(), mjOBJ_GEOM, geom);
    ASSERT_GE(id, 0) << geom;
    EXPECT_DOUBLE_EQ(scene->geom_solref[2 * id], 0.004) << geom;
    EXPECT_DOUBLE_EQ(scene->geom_solref[2 * id + 1], 0.5) << geom;
  }
  EXPECT_DOUBLE_EQ(scene->opt.timestep, 0.001);
  EXPECT_EQ(scene->vis.global.offwidth, 1280);
  EXPECT_EQ(scene->vis.global.offheight, 720);
}

// The composed two-Panda scene (issue 16; configs/scenes/dual_panda_scene.yaml around
// configs/robots/dual_panda.yaml): every joint of the one model is in the scene with its motor,
// each arm's contact site sits on the model's contact frame, the dynamics agree, the prefixed
// impact pads carry the impact contact class and the prefixed contact exclusions are there.
TEST(SceneConsistency, DualPandaSceneMatchesTheComposedModel) {
  const Model model = Model::fromUrdfFile(kAssets + "dual_panda.urdf");
  MjModelPtr scene = LoadMujoco(kAssets + "dual_panda_scene.xml");
  ASSERT_TRUE(scene);
  ASSERT_EQ(scene->nu, model.nv());
  MjDataPtr scene_data(mj_makeData(scene.get()));
  Data data(model);
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  VectorXd q(model.nq()), qd(model.nv());
  for (int i = 0; i < model.nq(); ++i) {
    const JointLimits& limits = model.joints()[i].limits;
    q[i] = 0.5 * (limits.lower + limits.upper) + 0.4 * (limits.upper - limits.lower) * unit(rng);
    qd[i] = unit(rng);
    const std::string& name = model.joints()[i].name;
    const int j = mj_name2id(scene.get(), mjOBJ_JOINT, name.c_str());
    ASSERT_GE(j, 0) << name;
    const int actuator = mj_name2id(scene.get(), mjOBJ_ACTUATOR, (name + "_motor").c_str());
    ASSERT_GE(actuator, 0) << name;
    EXPECT_EQ(actuator, i) << "actuators in the model's joint order";
    EXPECT_DOUBLE_EQ(scene->actuator_ctrlrange[2 * actuator + 1], model.joints()[i].limits.effort);
    scene_data->qpos[scene->jnt_qposadr[j]] = q[i];
    scene_data->qvel[scene->jnt_dofadr[j]] = qd[i];
  }
  mj_forward(scene.get(), scene_data.get());
  update(model, data, q, qd);
  for (const std::string arm : {"left_", "right_"}) {
    const int site = mj_name2id(scene.get(), mjOBJ_SITE, (arm + "ee_contact").c_str());
    ASSERT_GE(site, 0) << arm;
    const Eigen::Isometry3d contact = framePose(model, data, model.frameId(arm + "panda_contact"));
    EXPECT_TRUE(RelativelyNear(Eigen::Map<const Eigen::Vector3d>(scene_data->site_xpos + 3 * site),
                               contact.translation(), 1e-9, arm + "ee_contact site"));
    const int pad = mj_name2id(scene.get(), mjOBJ_GEOM, (arm + "impact_pad").c_str());
    ASSERT_GE(pad, 0) << arm;
    EXPECT_DOUBLE_EQ(scene->geom_solref[2 * pad + 1], 0.5) << arm << " pad: impact class";
  }
  for (int i = 0; i < model.nv(); ++i) {
    const int j = mj_name2id(scene.get(), mjOBJ_JOINT, model.joints()[i].name.c_str());
    EXPECT_NEAR(scene_data->qfrc_bias[scene->jnt_dofadr[j]], data.bias[i], 1e-9 * data.bias.norm());
  }
  // The Panda's three exclusions per arm, prefixed (MuJoCo's world kept).
  EXPECT_EQ(scene->nexclude, 6);
  // MuJoCo's signature of a body pair: (id1 << 16) + id2, ids + 1 (the world is body 0).
  const int world = 1, left_link1 = mj_name2id(scene.get(), mjOBJ_BODY, "left_panda_link1") + 1;
  bool found = false;
  for (int e = 0; e < scene->nexclude; ++e) {
    found |= scene->exclude_signature[e] == ((world << 16) + left_link1);
  }
  EXPECT_TRUE(found) << "[world, left_panda_link1] excluded";
}

TEST(SceneConsistency, SourceUrdfIsTheBuiltOne) {
  EXPECT_EQ(ReadFile(kSources + "urdf/panda.urdf"), ReadFile(kAssets + "panda.urdf"))
      << "assets are stale: rebuild jolt_assets";
}

// --- Inverse kinematics -------------------------------------------------------------------------
// Poses of random configurations are reached again from perturbed starts, within tolerance and
// inside the limits with the margin; an unreachable pose is reported, not faked.
TEST(InverseKinematics, ReachesThePosesOfRandomConfigurations) {
  const Model model = Model::fromUrdfFile(kAssets + "panda.urdf");
  Data data(model);
  const int frame = model.frameId("panda_contact");
  const Eigen::VectorXd lower = model.lowerPositionLimits(), upper = model.upperPositionLimits();
  std::mt19937 generator(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0), perturbation(-0.3, 0.3);
  InverseKinematicsOptions options;
  int converged = 0;
  for (int trial = 0; trial < 30; ++trial) {
    Eigen::VectorXd q_goal(model.nv()), q_start(model.nv());
    for (int i = 0; i < model.nv(); ++i) {
      q_goal[i] = lower[i] + 0.3 + (upper[i] - lower[i] - 0.6) * unit(generator);
      q_start[i] = q_goal[i] + perturbation(generator);
    }
    forwardKinematics(model, data, q_goal);
    const Eigen::Isometry3d target = framePose(model, data, frame);
    const InverseKinematicsResult ik = inverseKinematics(model, frame, target, q_start, q_start);
    ASSERT_EQ(ik.q.size(), model.nv());
    EXPECT_TRUE((ik.q.array() >= lower.array() + options.limit_margin - 1e-12).all());
    EXPECT_TRUE((ik.q.array() <= upper.array() - options.limit_margin + 1e-12).all());
    if (!ik.converged) continue;
    ++converged;
    forwardKinematics(model, data, ik.q);
    const Eigen::Isometry3d reached = framePose(model, data, frame);
    EXPECT_LT((reached.translation() - target.translation()).norm(), options.position_tolerance);
    EXPECT_LT(Eigen::AngleAxisd(reached.linear().transpose() * target.linear()).angle(),
              options.orientation_tolerance);
    EXPECT_NEAR(ik.position_error, (reached.translation() - target.translation()).norm(), 1e-12);
  }
  // From 0.3 rad away the damped iteration finds all but (rarely) a pose near a singularity.
  EXPECT_GE(converged, 28);
}

TEST(InverseKinematics, UnreachablePoseIsReportedAndBadInputNamed) {
  const Model model = Model::fromUrdfFile(kAssets + "panda.urdf");
  const int frame = model.frameId("panda_contact");
  Eigen::VectorXd q(model.nv());
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(3.0, 0.0, 0.5);  // the arm reaches ~0.95 m
  const InverseKinematicsResult ik = inverseKinematics(model, frame, far, q, q);
  EXPECT_FALSE(ik.converged);
  EXPECT_GT(ik.position_error, 1.5);
  EXPECT_TRUE(ik.q.allFinite());
  auto message = [&](auto&& call) {
    try {
      call();
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message([&] { inverseKinematics(model, -1, far, q, q); }).find("frame index"),
            std::string::npos);
  EXPECT_NE(message([&] { inverseKinematics(model, frame, far, q.head(3), q); }).find("q_start"),
            std::string::npos);
  Eigen::VectorXd nan = q;
  nan[2] = std::nan("");
  EXPECT_NE(message([&] { inverseKinematics(model, frame, far, q, nan); }).find("q_preferred"),
            std::string::npos);
  Eigen::Isometry3d bad = far;
  bad.translation().x() = std::nan("");
  EXPECT_NE(message([&] { inverseKinematics(model, frame, bad, q, q); }).find("target"),
            std::string::npos);
}

}  // namespace
}  // namespace jolt::model

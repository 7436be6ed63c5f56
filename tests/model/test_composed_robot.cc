// Several robots as one kinematic tree (issue 16): the composed URDF (jolt::model::composeUrdf,
// build/assets/dual_panda.urdf from configs/robots/dual_panda.yaml) loads as one model whose
// arms are the single Panda placed at their bases, and the composed profile validates against
// it. The MuJoCo oracle of the composed model is test_model's DualPanda suite.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "jolt/config/robot_composition.h"
#include "jolt/config/yaml_archive.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/model/robot_profile.h"
#include "jolt/model/urdf_compose.h"

namespace jolt::model {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

const std::string kAssets = std::string(JOLT_BINARY_DIR) + "/assets/";
constexpr int kArmJoints = 7;  // the Panda's
constexpr int kSamples = 50;
constexpr double kTolerance = 1e-12;

std::string ReadFile(const std::string& path) {
  std::ifstream file(path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

config::Node DualProfileNode() {
  return config::loadString("robot: dual_panda\n", "dual_panda_test")["robot"];
}

// The bases of configs/robots/dual_panda.yaml, as the build composed them.
std::vector<Eigen::Isometry3d> DualBases() {
  const config::Node composite =
      config::loadFile(std::string(JOLT_SOURCE_DIR) + "/configs/robots/dual_panda.yaml");
  std::vector<Eigen::Isometry3d> bases;
  for (const config::RobotPartConfig& part : config::robotParts(composite)) {
    bases.push_back(part.base.isometry());
  }
  return bases;
}

VectorXd RandomWithinLimits(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  VectorXd q(model.nq());
  for (int i = 0; i < model.nq(); ++i) {
    const JointLimits& limits = model.joints()[i].limits;
    q[i] = limits.lower + (limits.upper - limits.lower) * unit(rng);
  }
  return q;
}

class DualPanda : public ::testing::Test {
 protected:
  const Model dual_ = Model::fromUrdfFile(kAssets + "dual_panda.urdf");
  const Model panda_ = Model::fromUrdfFile(kAssets + "panda.urdf");
};

TEST_F(DualPanda, IsOneTreeOfFourteenPrefixedJointsInPartOrder) {
  ASSERT_EQ(dual_.nv(), 2 * kArmJoints);
  for (int i = 0; i < kArmJoints; ++i) {
    EXPECT_EQ(dual_.joints()[i].name, "left_" + panda_.joints()[i].name);
    EXPECT_EQ(dual_.joints()[kArmJoints + i].name, "right_" + panda_.joints()[i].name);
  }
  EXPECT_EQ(dual_.joints()[0].parent, -1) << "each arm hangs off the fixed world link";
  EXPECT_EQ(dual_.joints()[kArmJoints].parent, -1);
  EXPECT_GE(dual_.frameId(kComposedRootLink), 0);
  EXPECT_EQ(dual_.frames()[dual_.frameId(kComposedRootLink)].body, -1);
  EXPECT_EQ(dual_.frames().size(), 2 * panda_.frames().size() + 1);
}

// Each arm is the single Panda at its base: frame poses are base * the Panda's; Jacobians are
// the Panda's rotated into the world with the other arm's columns zero; M is block diagonal
// and the bias is the two Pandas' (both bases only turn about the gravity axis).
TEST_F(DualPanda, EachArmIsTheSinglePandaAtItsBase) {
  const std::vector<Eigen::Isometry3d> bases = DualBases();
  ASSERT_EQ(bases.size(), 2u);
  Data dual_data(dual_), arm_data(panda_);
  std::mt19937 rng(20261224);
  Matrix6Xd J(6, dual_.nv()), J_arm(6, panda_.nv());
  for (int sample = 0; sample < kSamples; ++sample) {
    const VectorXd q = RandomWithinLimits(dual_, rng);
    const VectorXd qd = VectorXd::Random(dual_.nv());
    update(dual_, dual_data, q, qd);
    MatrixXd expected_m = MatrixXd::Zero(dual_.nv(), dual_.nv());
    for (int arm = 0; arm < 2; ++arm) {
      const int first = arm * kArmJoints, other = (1 - arm) * kArmJoints;
      const std::string prefix = arm == 0 ? "left_" : "right_";
      update(panda_, arm_data, q.segment(first, kArmJoints), qd.segment(first, kArmJoints));
      expected_m.block(first, first, kArmJoints, kArmJoints) = arm_data.mass_matrix;
      EXPECT_LT((dual_data.bias.segment(first, kArmJoints) - arm_data.bias).norm(),
                1e-12 * (1.0 + arm_data.bias.norm()));
      Eigen::Matrix<double, 6, 6> rotate = Eigen::Matrix<double, 6, 6>::Zero();
      rotate.topLeftCorner<3, 3>() = rotate.bottomRightCorner<3, 3>() = bases[arm].linear();
      for (const char* frame : {"panda_link0", "panda_link4", "panda_hand", "panda_contact"}) {
        SCOPED_TRACE(prefix + frame + ", sample " + std::to_string(sample));
        const int f = dual_.frameId(prefix + frame), g = panda_.frameId(frame);
        const Eigen::Isometry3d expected = bases[arm] * framePose(panda_, arm_data, g);
        EXPECT_TRUE(framePose(dual_, dual_data, f).isApprox(expected, kTolerance));
        frameJacobian(dual_, dual_data, f, J);
        frameJacobian(panda_, arm_data, g, J_arm);
        EXPECT_TRUE(J.middleCols(other, kArmJoints).isZero(0.0)) << "the other arm's columns";
        EXPECT_LT((J.middleCols(first, kArmJoints) - rotate * J_arm).norm(), 1e-12);
      }
    }
    EXPECT_LT((dual_data.mass_matrix - expected_m).norm(), 1e-12 * expected_m.norm());
  }
}

TEST_F(DualPanda, ProfileValidatesAndNamesItsJointGroups) {
  const RobotProfile profile = config::load<RobotProfile>(DualProfileNode(), {}, {"mujoco"});
  EXPECT_NO_THROW(profile.validate(dual_));
  ASSERT_TRUE(profile.home_q);
  EXPECT_EQ(profile.home_q->size(), dual_.nv());
  std::vector<int> left(kArmJoints), right(kArmJoints);
  for (int i = 0; i < kArmJoints; ++i) {
    left[i] = i;
    right[i] = kArmJoints + i;
  }
  EXPECT_EQ(profile.jointGroup(dual_, "left_arm"), left);
  EXPECT_EQ(profile.jointGroup(dual_, "left_"), left) << "the prefix names the group too";
  EXPECT_EQ(profile.jointGroup(dual_, "right_arm"), right);
  try {
    profile.jointGroup(dual_, "middle_arm");
    ADD_FAILURE() << "an unknown group was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("'middle_arm'"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("left_arm (left_)"), std::string::npos)
        << error.what();
  }
  // A group whose prefix matches no joint is a validation error.
  RobotProfile broken = profile;
  broken.joint_groups["third_arm"] = "third_";
  EXPECT_THROW(broken.validate(dual_), std::invalid_argument);
  // The single Panda has no groups.
  EXPECT_THROW(RobotProfile{}.jointGroup(panda_, "left_arm"), std::invalid_argument);
}

// Regression guard: urdfdom orders a link's children by joint name, so mount joints named after
// the prefixes would put "left_" before "a_" whatever the list said, and the concatenated
// per-joint values would belong to the wrong arm. The mount names carry the part index.
TEST(ComposeUrdf, JointOrderFollowsThePartsNotTheirNames) {
  const std::string panda = ReadFile(kAssets + "panda.urdf");
  const Model model = Model::fromUrdfString(
      composeUrdf("two", {{"zz_", panda, "first", Eigen::Isometry3d::Identity()},
                          {"aa_", panda, "second", Eigen::Isometry3d::Identity()}}));
  ASSERT_EQ(model.nv(), 2 * kArmJoints);
  EXPECT_EQ(model.joints()[0].name, "zz_panda_joint1");
  EXPECT_EQ(model.joints()[kArmJoints].name, "aa_panda_joint1");
  EXPECT_EQ(mountJointName(3, "left_"), "mount03_left_base");
}

TEST(ComposeUrdf, BadPartsAreNamed) {
  const std::string panda = ReadFile(kAssets + "panda.urdf");
  const Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
  auto errorOf = [](const std::vector<UrdfPart>& parts) -> std::string {
    try {
      composeUrdf("bad", parts);
    } catch (const ModelError& error) {
      return error.what();
    }
    return "";
  };
  EXPECT_NE(errorOf({{"a_", panda, "one", at}, {"a_", panda, "two", at}}).find("prefix 'a_'"),
            std::string::npos);
  EXPECT_NE(errorOf({{"", panda, "one", at}}).find("empty prefix"), std::string::npos);
  EXPECT_NE(errorOf({}).find("nothing to compose"), std::string::npos);
  const std::string world = "<robot name=\"w\"><link name=\"world\"/></robot>";
  EXPECT_NE(errorOf({{"a_", world, "w.urdf", at}}).find("w.urdf: its root link is 'world'"),
            std::string::npos);
  const std::string two_roots = "<robot name=\"t\"><link name=\"x\"/><link name=\"y\"/></robot>";
  EXPECT_NE(errorOf({{"a_", two_roots, "t.urdf", at}}).find("exactly one root link, found 2"),
            std::string::npos);
  const std::string transmission =
      "<robot name=\"t\"><link name=\"x\"/><transmission name=\"t1\"/></robot>";
  EXPECT_NE(errorOf({{"a_", transmission, "t.urdf", at}}).find("<transmission>"),
            std::string::npos);
  std::string repainted = panda;
  repainted.replace(repainted.find("0.95 0.95 0.95 1"), 16, "0.10 0.95 0.95 1");
  EXPECT_NE(errorOf({{"a_", panda, "one", at}, {"b_", repainted, "two", at}})
                .find("two: material 'white' differs"),
            std::string::npos);
  EXPECT_NE(errorOf({{"a_", "<robot", "cut.urdf", at}}).find("cut.urdf: cannot parse"),
            std::string::npos);
}

}  // namespace
}  // namespace jolt::model

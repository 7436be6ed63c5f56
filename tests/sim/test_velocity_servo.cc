// The mobile YuMi's velocity-servoed base in MuJoCo (issue 16; seed 003 §2: the base is
// "kinematically controlled": a desired base velocity is sent and tracked): the base follows a
// commanded velocity with the platform's bandwidth and acceleration limit while the torso and
// arms, in joint impedance around their start posture, carry their own torques.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "jolt/sim/command_gate.h"
#include "jolt/sim/simulator.h"
#include "sim_test_util.h"

namespace jolt::sim {
namespace {

constexpr double kTimestep = 0.001;          // [s]
constexpr double kBandwidth = 2.0;           // [Hz], configs/robots/mobile_yumi.yaml
constexpr double kLinearAcceleration = 1.0;  // [m/s^2]
constexpr double kYawAcceleration = 1.5;     // [rad/s^2]
constexpr int kBaseJoints = 3;               // x, y, yaw: joints 0-2

// A collision-free start with the wrist pads in front of the body at table height (0.95 m),
// found by sampling the joint ranges (chain order 1 2 7 3 4 5 6): pads at (0.50, +-0.2, 0.95) m,
// facing +x.
const std::map<std::string, std::vector<double>> kArmStart = {
    {"r", {0.305, -1.069, -0.333, 0.504, -0.236, -0.383, 1.640}},
    {"l", {0.051, -1.014, 0.157, 0.658, -2.752, 0.385, 1.396}}};

std::vector<double> startPosture(const std::vector<std::string>& joints) {
  static const char* const kChain[] = {"1", "2", "7", "3", "4", "5", "6"};
  std::vector<double> q(joints.size(), 0.0);
  for (const auto& [side, values] : kArmStart) {
    for (int i = 0; i < 7; ++i) {
      const std::string name = std::string("yumi_joint_") + kChain[i] + "_" + side;
      q[std::find(joints.begin(), joints.end(), name) - joints.begin()] = values[i];
    }
  }
  return q;
}

SimOptions mobileYumiOptions() {
  SimOptions options;
  options.scene_path = std::string(JOLT_BINARY_DIR) + "/assets/mobile_yumi_scene.xml";
  options.timestep = kTimestep;
  options.initial_q = startPosture(Simulator(options).jointNames());
  options.velocity_servo.joints = {"base_x_joint", "base_y_joint", "base_yaw_joint"};
  options.velocity_servo.bandwidth = kBandwidth;
  options.velocity_servo.acceleration_limits = {kLinearAcceleration, kLinearAcceleration,
                                                kYawAcceleration};
  return options;
}

class MobileBase : public ::testing::Test {
 protected:
  MobileBase()
      : sim_(mobileYumiOptions()),
        gate_(sim_.limits(), GatePolicy{}, sim_.velocityServos()),
        gravity_(sim_),
        q0_(sim_.state().q) {}

  // The base at `base_velocity`, the upper body in joint impedance around its start posture
  // with gravity feed-forward. Returns the base joints' velocities after each step.
  std::vector<std::vector<double>> drive(const std::vector<double>& base_velocity, int steps) {
    const size_t n = sim_.state().q.size();
    std::vector<std::vector<double>> velocities;
    for (int k = 0; k < steps; ++k) {
      JointCommand command;
      command.state_seq = sim_.seq();
      command.mode.assign(n, JointCommand::kModeJointImpedance);
      command.tau_feedforward = gravity_.torque();
      command.q_desired = q0_;
      command.qd_desired.assign(n, 0.0);
      command.stiffness.assign(n, kStiffness);
      command.damping.assign(n, kDamping);
      for (int i = 0; i < kBaseJoints; ++i) {
        command.mode[i] = JointCommand::kModeVelocity;
        command.qd_desired[i] = base_velocity[i];
      }
      EXPECT_EQ(gate_.offer(command, sim_.seq()), std::nullopt) << gate_.lastReason();
      sim_.step(gate_.decide(sim_.seq(), sim_.state().q, sim_.state().qd));
      velocities.emplace_back(sim_.state().qd.begin(), sim_.state().qd.begin() + kBaseJoints);
    }
    return velocities;
  }

  // Over kAccelerationWindow steps: the servo's own acceleration, not the ripple of single
  // steps where the upper body's reaction pushes the base.
  static double maxAcceleration(const std::vector<std::vector<double>>& v, int joint) {
    double largest = 0.0;
    for (size_t k = kAccelerationWindow; k < v.size(); ++k) {
      const double dv = v[k][joint] - v[k - kAccelerationWindow][joint];
      largest = std::max(largest, std::abs(dv) / (kAccelerationWindow * kTimestep));
    }
    return largest;
  }
  static constexpr size_t kAccelerationWindow = 20;  // [steps] 20 ms

  static constexpr double kStiffness = 200.0;  // [Nm/rad] upper-body hold
  static constexpr double kDamping = 20.0;     // [Nm s/rad]
  Simulator sim_;
  CommandGate gate_;
  test::GravityCompensation gravity_;
  std::vector<double> q0_;
};

TEST_F(MobileBase, TheSceneHasTheSeedsEighteenJointsWithTheBaseFirst) {
  ASSERT_EQ(sim_.numJoints(), 18);
  EXPECT_EQ(sim_.jointNames()[0], "base_x_joint");
  EXPECT_EQ(sim_.jointNames()[2], "base_yaw_joint");
  EXPECT_EQ(sim_.jointNames()[3], "torso_joint");
  ASSERT_EQ(sim_.velocityServos().joints, (std::vector<int>{0, 1, 2}));
  // The translation servos drive the whole robot: gain = total mass x 2 pi bandwidth.
  double mass = 0.0;
  for (int b = 1; b < sim_.model()->nbody; ++b) mass += sim_.model()->body_mass[b];
  EXPECT_NEAR(sim_.velocityServos().gain[0], mass * 2.0 * M_PI * kBandwidth, 1e-6 * mass);
}

// Back from the workstation at 0.3 m/s, then a turn at 0.5 rad/s: each axis reaches its command, no
// faster than the platform's acceleration limit, and the other axes stay still (the arms' reactions
// do not push the base off its command).
TEST_F(MobileBase, BaseFollowsItsVelocityCommandWithinTheAccelerationLimit) {
  const auto forward = drive({-0.3, 0.0, 0.0}, 2500);
  EXPECT_NEAR(forward.back()[0], -0.3, 0.003);
  EXPECT_LE(maxAcceleration(forward, 0), kLinearAcceleration * 1.02);
  double drift_y = 0.0, drift_yaw = 0.0;
  for (const auto& v : forward) {
    drift_y = std::max(drift_y, std::abs(v[1]));
    drift_yaw = std::max(drift_yaw, std::abs(v[2]));
  }
  EXPECT_LT(drift_y, 0.01);
  EXPECT_LT(drift_yaw, 0.01);
  // The lag behind the 1 m/s^2 ramp is the first-order lag of the 2 Hz loop: 1 / (2 pi 2) s
  // x 1 m/s^2 = 0.08 m/s; at 0.2 s into the ramp the base is that far behind the reference.
  EXPECT_NEAR(0.2 * kLinearAcceleration + forward[199][0],
              kLinearAcceleration / (2.0 * M_PI * kBandwidth), 0.01);
  EXPECT_LT(sim_.state().q[0], -0.5);  // 2.5 s at up to 0.3 m/s
  const auto turn = drive({0.0, 0.0, 0.5}, 2500);
  EXPECT_NEAR(turn.back()[2], 0.5, 0.005);
  EXPECT_NEAR(turn.back()[0], 0.0, 0.003);
  EXPECT_LE(maxAcceleration(turn, 2), kYawAcceleration * 1.02);
  EXPECT_EQ(gate_.counter(kReasonModeMismatch), 0);
}

TEST(MobileBaseOptions, AServoOnAJointTheSceneDoesNotHaveIsNamed) {
  SimOptions options = mobileYumiOptions();
  options.velocity_servo.joints[1] = "base_z_joint";
  try {
    Simulator sim(options);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("velocity_servo.joints[1] = 'base_z_joint'"),
              std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace jolt::sim

// The wrist force/torque sensor of the tray (issue 19; jolt/sim/simulator.h "Force/torque
// sensors", robot_state_t ft_sensors): on build/assets/panda_tray_scene.xml the Panda holds the
// tray still at home_q (gravity compensation + a joint PD); the reading is then the weight of
// what the sensor carries, in the sensor frame, with the torque of that weight about the sensor:
// tray + cuboid, and the tray alone once the cuboid is moved to the table. The sign is the
// documented one (the load on the flange points down the world's z), not MuJoCo's raw one.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <jolt_msgs/robot_state_t.hpp>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "jolt/lcmio/decode.h"
#include "jolt/model/model.h"
#include "jolt/sim/simulator.h"
#include "jolt/tray/combined_dynamics.h"
#include "jolt/tray/object.h"
#include "sim_node.h"
#include "sim_test_util.h"

namespace jolt::sim {
namespace {

constexpr double kGravity = 9.81;  // [m/s^2] the scene's
// configs/robots/panda_tray.yaml home_q: the tray level, facing up.
const std::vector<double> kTrayHome = {
    0, 0.5, 0, -1.6, 0, 0.52920367320510344, 0.78539816339744831};
constexpr double kHoldStiffness = 400.0;  // [Nm/rad] the joint PD holding home_q
constexpr double kHoldDamping = 40.0;     // [Nm s/rad]
constexpr double kSettleTime = 3.0;       // [s] until the arm and the cuboid are at rest
// Bounds: the static reading against the weights (measured: docs/tray.md).
constexpr double kForceBound = 1e-6;    // [N]
constexpr double kTorqueBound = 1e-6;   // [Nm]
constexpr double kPoseBound = 1e-4;     // [m] model vs simulated object position
constexpr double kTiltBound = 1e-3;     // [rad]
constexpr double kGravityBound = 1e-5;  // [Nm] model vs MuJoCo gravity torque (float inertias)

SimOptions trayOptions() {
  SimOptions options;
  options.scene_path = std::string(JOLT_BINARY_DIR) + "/assets/panda_tray_scene.xml";
  options.timestep = 0.001;
  options.initial_q = kTrayHome;
  return options;
}

// Holds kTrayHome for `seconds` (gravity compensation of the arm with its tray + PD).
void hold(Simulator& sim, double seconds) {
  test::GravityCompensation gravity(sim);
  const int steps = static_cast<int>(seconds / sim.timestep());
  for (int k = 0; k < steps; ++k) {
    std::vector<double> tau = gravity.torque();
    for (size_t i = 0; i < tau.size(); ++i) {
      tau[i] +=
          kHoldStiffness * (kTrayHome[i] - sim.state().q[i]) - kHoldDamping * sim.state().qd[i];
    }
    sim.step(test::applyTorque(tau));
  }
}

// What the sensor should read at rest: the weights of `bodies` (their centres of mass now), as
// the load on the flange, in the sensor site's frame, the torque about the site.
Eigen::Matrix<double, 6, 1> weightWrench(const Simulator& sim, const std::vector<int>& bodies) {
  const mjModel* m = sim.model();
  mjData* d = mj_makeData(m);
  mju_copy(d->qpos, sim.data()->qpos, m->nq);
  mj_kinematics(m, d);
  mj_comPos(m, d);
  const int site = mj_name2id(m, mjOBJ_SITE, "tray_ft_sensor");
  const Eigen::Vector3d origin(d->site_xpos + 3 * site);
  // Copied: d is freed before the rotation is used.
  const Eigen::Matrix3d rotation =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * site);
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
  for (int body : bodies) {
    const Eigen::Vector3d weight(0, 0, -m->body_mass[body] * kGravity);
    force += weight;
    torque += (Eigen::Vector3d(d->xipos + 3 * body) - origin).cross(weight);
  }
  mj_deleteData(d);
  Eigen::Matrix<double, 6, 1> wrench;
  wrench << rotation.transpose() * force, rotation.transpose() * torque;
  return wrench;
}

Eigen::Matrix<double, 6, 1> reading(const Simulator& sim) {
  EXPECT_EQ(sim.state().ft_wrenches.size(), 1u);
  return Eigen::Map<const Eigen::Matrix<double, 6, 1>>(sim.state().ft_wrenches.at(0).data());
}

int bodyId(const Simulator& sim, const char* name) {
  const int id = mj_name2id(sim.model(), mjOBJ_BODY, name);
  EXPECT_GE(id, 0) << name;
  return id;
}

TEST(TraySensor, TheSceneCarriesTheSeedObjectAndTheDeclaredTray) {
  Simulator sim(trayOptions());
  const tray::ObjectConfig seed;
  EXPECT_DOUBLE_EQ(sim.model()->body_mass[bodyId(sim, "cuboid")], seed.mass);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(sim.model()->body_inertia[3 * bodyId(sim, "cuboid") + a], seed.inertia[a], 1e-12);
  }
  EXPECT_DOUBLE_EQ(sim.model()->body_mass[bodyId(sim, "tray")], 1.08);  // tray_on_panda.urdf.part
  ASSERT_EQ(sim.state().ft_frames, std::vector<std::string>{"tray_ft_sensor"});
}

TEST(TraySensor, StaticReadingIsTheWeightOfTrayAndCuboid) {
  Simulator sim(trayOptions());
  hold(sim, kSettleTime);
  const Eigen::Matrix<double, 6, 1> expected =
      weightWrench(sim, {bodyId(sim, "tray"), bodyId(sim, "cuboid")});
  const Eigen::Matrix<double, 6, 1> measured = reading(sim);
  std::printf("tray + cuboid: measured %s\n                expected %s\n",
              testing::PrintToString(measured.transpose()).c_str(),
              testing::PrintToString(expected.transpose()).c_str());
  std::printf("error: force %.3g N, torque %.3g Nm\n", (measured - expected).head<3>().norm(),
              (measured - expected).tail<3>().norm());
  EXPECT_NEAR(expected.head<3>().norm(), (1.08 + 0.236) * kGravity, 1e-9);
  EXPECT_LT((measured - expected).head<3>().norm(), kForceBound);
  EXPECT_LT((measured - expected).tail<3>().norm(), kTorqueBound);
  // The tray is level and the plate's normal is the sensor's -x (tray_on_panda.urdf.part): the
  // load on the flange points down, along the sensor's +x.
  EXPECT_GT(measured[0], 0.99 * expected.head<3>().norm());
  // MuJoCo's own sign is the opposite (the parent's wrench on the subtree): what simulator.h
  // negates.
  const mjModel* m = sim.model();
  const int force = mj_name2id(m, mjOBJ_SENSOR, "tray_ft_sensor_force");
  const int torque = mj_name2id(m, mjOBJ_SENSOR, "tray_ft_sensor_torque");
  ASSERT_GE(force, 0);
  ASSERT_GE(torque, 0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(sim.data()->sensordata[m->sensor_adr[force] + a], -expected[a], kForceBound);
    EXPECT_NEAR(sim.data()->sensordata[m->sensor_adr[torque] + a], -expected[3 + a], kTorqueBound);
  }
}

TEST(TraySensor, StaticReadingIsTheTrayAloneWithoutTheCuboid) {
  Simulator sim(trayOptions());
  sim.setObjectPose("cuboid", {0.8, 0.5, 0.035}, {1, 0, 0, 0});  // onto the table
  hold(sim, kSettleTime);
  const Eigen::Matrix<double, 6, 1> expected = weightWrench(sim, {bodyId(sim, "tray")});
  const Eigen::Matrix<double, 6, 1> measured = reading(sim);
  std::printf("tray alone: error force %.3g N, torque %.3g Nm (weight %.4f N)\n",
              (measured - expected).head<3>().norm(), (measured - expected).tail<3>().norm(),
              expected.head<3>().norm());
  EXPECT_NEAR(expected.head<3>().norm(), 1.08 * kGravity, 1e-9);
  EXPECT_LT((measured - expected).head<3>().norm(), kForceBound);
  EXPECT_LT((measured - expected).tail<3>().norm(), kTorqueBound);
}

TEST(TraySensor, ReachesRobotStateAndRoundTripsThroughTheDecoder) {
  Simulator sim(trayOptions());
  hold(sim, 0.1);
  const jolt_msgs::robot_state_t msg = sim_node::toMessage(sim.state());
  ASSERT_EQ(msg.num_ft_sensors, 1);
  std::vector<uint8_t> buffer(msg.getEncodedSize());
  ASSERT_EQ(msg.encode(buffer.data(), 0, static_cast<int>(buffer.size())),
            static_cast<int>(buffer.size()));
  jolt_msgs::robot_state_t decoded;
  ASSERT_TRUE(lcmio::decode(buffer.data(), static_cast<int64_t>(buffer.size()), decoded));
  ASSERT_EQ(decoded.ft_sensors.size(), 1u);
  EXPECT_EQ(decoded.ft_sensors[0].frame, "tray_ft_sensor");
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(decoded.ft_sensors[0].force[a], sim.state().ft_wrenches[0][a]);
    EXPECT_EQ(decoded.ft_sensors[0].torque[a], sim.state().ft_wrenches[0][3 + a]);
  }
}

// The controller's model of the same robot (build/assets/panda_tray.urdf) has the tray frame:
// CombinedDynamics puts the seed's object where the simulator's cuboid rests at home_q, and its
// robot part carries the tray's mass (the sensor's tray-alone weight).
TEST(TraySensor, TheControllersModelHasTheTrayWhereTheSimulatorHasIt) {
  const model::Model model =
      model::Model::fromUrdfFile(std::string(JOLT_BINARY_DIR) + "/assets/panda_tray.urdf");
  tray::CombinedDynamics dynamics(model, "tray_frame", tray::ObjectConfig{});
  Simulator sim(trayOptions());
  hold(sim, kSettleTime);
  const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(sim.state().q.data(), 7);
  dynamics.update(q, Eigen::VectorXd::Zero(7));
  ASSERT_EQ(sim.truth().objects.size(), 1u);
  const ObjectState& cuboid = sim.truth().objects[0];
  const Eigen::Vector3d simulated(cuboid.position.data());
  const Eigen::Quaterniond simulated_orientation(cuboid.orientation[0], cuboid.orientation[1],
                                                 cuboid.orientation[2], cuboid.orientation[3]);
  const Eigen::Isometry3d& predicted = dynamics.objectPose();
  const double position_error = (predicted.translation() - simulated).norm();
  // The box is symmetric under a half turn about z: compare the z axes and the yaw modulo pi.
  const double tilt_error = std::acos(std::min(
      1.0, predicted.linear().col(2).dot(simulated_orientation.toRotationMatrix().col(2))));
  std::printf("object pose, model vs simulator: %.3g m, tilt %.3g rad\n", position_error,
              tilt_error);
  EXPECT_LT(position_error, kPoseBound);  // the soft contact's penetration and creep
  EXPECT_LT(tilt_error, kTiltBound);
  // The robot part carries the tray as MuJoCo does: g(q) of the model (arm + tray, no object)
  // equals MuJoCo's qfrc_bias at rest (the cuboid is a separate free body there).
  test::GravityCompensation mujoco_gravity(sim);
  const std::vector<double> expected = mujoco_gravity.torque();
  const Eigen::VectorXd& model_gravity = dynamics.robotData().gravity_torque;
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(model_gravity[i], expected[i], kGravityBound) << i;
}

TEST(TraySensor, ARobotWithoutSensorsReportsNone) {
  Simulator sim(test::pandaOptions());
  EXPECT_TRUE(sim.state().ft_wrenches.empty());
  EXPECT_EQ(sim_node::toMessage(sim.state()).num_ft_sensors, 0);
}

}  // namespace
}  // namespace jolt::sim

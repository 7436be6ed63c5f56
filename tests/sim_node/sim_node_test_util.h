// Helpers for driving SimNode in-process: a config for the Panda scene and a scripted
// controller that answers every ROBOT_STATE.
#pragma once

#include <mujoco/mujoco.h>

#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>

#include <functional>
#include <string>
#include <vector>

#include "sim_node.h"

namespace jolt::sim_node::test {

inline SimNodeConfig pandaConfig(Mode mode, double duration) {
  const std::string text = R"(
sim:
  scene: )" + std::string(JOLT_BINARY_DIR) +
                           R"(/assets/panda_scene.xml
  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
  qd_max: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
  heartbeat_period_ms: 50
)";
  SimNodeConfig config = parseConfig(config::loadString(text, "test.yaml"));
  config.mode = mode;
  config.duration = duration;
  return config;
}

// Gravity torque at the state's q (qd = 0) from MuJoCo's qfrc_bias on a separate mjData: the
// stand-in for jolt::model's gravity compensation.
class GravityModel {
 public:
  explicit GravityModel(const mjModel* m) : m_(m), d_(mj_makeData(m)) {}
  ~GravityModel() { mj_deleteData(d_); }
  std::vector<double> torque(const std::vector<double>& q) {
    for (size_t i = 0; i < q.size(); ++i) d_->qpos[i] = q[i];  // Panda joints come first
    mju_zero(d_->qvel, m_->nv);
    mj_forward(m_, d_);
    return std::vector<double>(d_->qfrc_bias, d_->qfrc_bias + q.size());
  }

 private:
  const mjModel* m_;
  mjData* d_;
};

inline jolt_msgs::robot_command_t torqueCommand(const jolt_msgs::robot_state_t& state,
                                                std::vector<double> tau) {
  jolt_msgs::robot_command_t cmd{};
  cmd.utime = state.utime;
  cmd.state_seq = state.seq;
  cmd.num_joints = static_cast<int32_t>(tau.size());
  cmd.mode.assign(tau.size(), int8_t{jolt_msgs::robot_command_t::MODE_TORQUE});
  // LCM encodes num_joints entries of every array: fill the impedance ones too.
  cmd.q_desired.assign(tau.size(), 0.0);
  cmd.qd_desired.assign(tau.size(), 0.0);
  cmd.stiffness.assign(tau.size(), 0.0);
  cmd.damping.assign(tau.size(), 0.0);
  cmd.tau_feedforward = std::move(tau);
  return cmd;
}

inline int64_t heartbeatCounter(const jolt_msgs::heartbeat_t& hb, const std::string& name) {
  for (const auto& c : hb.counters) {
    if (c.name == name) return c.value;
  }
  return 0;
}

}  // namespace jolt::sim_node::test

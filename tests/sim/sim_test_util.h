// Shared helpers of the simulator tests.
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "jolt/sim/simulator.h"

namespace jolt::sim::test {

inline std::string pandaScene() { return std::string(JOLT_BINARY_DIR) + "/assets/panda_scene.xml"; }

// Panda "ready" pose, inside every joint range (q = 0 violates joint 4's range).
inline std::vector<double> pandaReady() { return {0, -0.785, 0, -2.356, 0, 1.571, 0.785}; }

inline SimOptions pandaOptions() {
  SimOptions options;
  options.scene_path = pandaScene();
  options.timestep = 0.001;
  options.initial_q = pandaReady();
  options.qd_max = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  return options;
}

// Gravity (and Coriolis, zero here) torque at the simulator's current q with qd = 0, from a
// separate mjData: MuJoCo's own qfrc_bias stands in for jolt::model's gravity compensation.
class GravityCompensation {
 public:
  explicit GravityCompensation(const Simulator& sim) : sim_(sim), data_(mj_makeData(sim.model())) {
    for (const std::string& name : sim.jointNames()) {
      dofs_.push_back(sim.model()->jnt_dofadr[mj_name2id(sim.model(), mjOBJ_JOINT, name.c_str())]);
    }
  }
  ~GravityCompensation() { mj_deleteData(data_); }
  std::vector<double> torque() {
    const mjModel* m = sim_.model();
    mju_copy(data_->qpos, sim_.data()->qpos, m->nq);
    mju_zero(data_->qvel, m->nv);
    mj_forward(m, data_);
    std::vector<double> tau;
    for (int dof : dofs_) tau.push_back(data_->qfrc_bias[dof]);
    return tau;
  }

 private:
  const Simulator& sim_;
  mjData* data_;
  std::vector<int> dofs_;
};

inline DriveDecision applyTorque(const std::vector<double>& tau) {
  DriveDecision decision;
  decision.state = DriveState::kOk;
  decision.tau_requested = tau;
  decision.tau_applied = tau;
  return decision;
}

inline DriveDecision brake(int n) {
  DriveDecision decision;
  decision.state = DriveState::kBraking;
  decision.tau_requested.assign(n, 0.0);
  decision.tau_applied.assign(n, 0.0);
  return decision;
}

inline std::array<double, 3> sitePosition(const Simulator& sim, const char* site) {
  const int id = mj_name2id(sim.model(), mjOBJ_SITE, site);
  // site_xpos is from the start of the last step: recompute kinematics on a copy.
  mjData* d = mj_makeData(sim.model());
  mju_copy(d->qpos, sim.data()->qpos, sim.model()->nq);
  mj_kinematics(sim.model(), d);
  std::array<double, 3> p{d->site_xpos[3 * id], d->site_xpos[3 * id + 1], d->site_xpos[3 * id + 2]};
  mj_deleteData(d);
  return p;
}

inline double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  double s = 0;
  for (int k = 0; k < 3; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

}  // namespace jolt::sim::test

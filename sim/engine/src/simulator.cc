#include "jolt/sim/simulator.h"

#include <mujoco/mujoco.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace jolt::sim {
namespace {

std::string nameOf(const mjModel* m, int type, int id) {
  const char* name = mj_id2name(m, type, id);
  return name ? std::string(name) : std::string("#") + std::to_string(id);
}

void checkSize(const char* option, const std::vector<double>& values, int expected) {
  if (!values.empty() && static_cast<int>(values.size()) != expected) {
    throw std::invalid_argument("sim option " + std::string(option) + " has " +
                                std::to_string(values.size()) + " entries, the robot has " +
                                std::to_string(expected) + " joints");
  }
}

int64_t toUtime(double seconds) { return static_cast<int64_t>(std::llround(seconds * 1e6)); }

// Throws naming the option, joint and value when `value` is outside [low, high] (or not a
// number); `open_low`: low itself is excluded.
void checkRange(const char* option, int joint, double value, double low, double high, bool open_low,
                const char* unit) {
  const bool ok = (open_low ? value > low : value >= low) && value <= high;
  if (ok) return;
  std::ostringstream out;
  out << "sim option " << option << "[" << joint << "] = " << value << " must be in "
      << (open_low ? "(" : "[") << low << ", " << high << "] " << unit;
  throw std::invalid_argument(out.str());
}

// MuJoCo 2.2 compiles MJCF from a file: `xml` goes through a private temporary one.
mjModel* loadXmlText(const std::string& xml, char* error, int error_size) {
  const char* tmp = std::getenv("TMPDIR");
  std::string path = std::string(tmp && tmp[0] ? tmp : "/tmp") + "/jolt-scene-XXXXXX.xml";
  const int fd = mkstemps(path.data(), 4);
  if (fd < 0) {
    std::snprintf(error, error_size, "cannot create a temporary file %s", path.c_str());
    return nullptr;
  }
  const bool written = write(fd, xml.data(), xml.size()) == static_cast<ssize_t>(xml.size());
  close(fd);
  mjModel* model = written ? mj_loadXML(path.c_str(), nullptr, error, error_size) : nullptr;
  if (!written) std::snprintf(error, error_size, "cannot write %s", path.c_str());
  unlink(path.c_str());
  return model;
}

}  // namespace

Simulator::Simulator(const SimOptions& options) : options_(options), impacts_(options.impact) {
  char error[1024] = "";
  model_ = options.scene_xml.empty()
               ? mj_loadXML(options.scene_path.c_str(), nullptr, error, sizeof(error))
               : loadXmlText(options.scene_xml, error, sizeof(error));
  if (!model_) {
    throw std::runtime_error("cannot load scene '" + options.scene_path + "': " + error);
  }
  try {
    if (options.timestep != 0.0) {
      if (!(options.timestep > 0.0 && options.timestep <= 0.01)) {
        std::ostringstream out;
        out << "sim option timestep = " << options.timestep << " s must be in (0, 0.01]";
        throw std::invalid_argument(out.str());
      }
      model_->opt.timestep = options.timestep;
    }
    if (!(options.brake_damping >= 0.0) || !std::isfinite(options.brake_damping)) {
      throw std::invalid_argument(
          "sim option brake_damping = " + std::to_string(options.brake_damping) + " must be >= 0");
    }
    resolveRobot(options);
    resolveObjects(options);
    for (int b = 0; b < model_->nbody; ++b) body_names_.push_back(nameOf(model_, mjOBJ_BODY, b));
    resolveRobotBodies();
    resolveForceTorqueSensors();
    const ImpactLoadOptions& loads = options.impact_loads;
    if (!(loads.resilience_fraction > 0.0) || !std::isfinite(loads.resilience_fraction) ||
        !(loads.peak_load_factor > 0.0)) {
      throw std::invalid_argument(
          "sim option impact resilience_fraction = " + std::to_string(loads.resilience_fraction) +
          " must be finite and > 0, peak_load_factor = " + std::to_string(loads.peak_load_factor) +
          " must be > 0");
    }
    data_ = mj_makeData(model_);
    resolveDisturbances();
    applyInitialState();
    resolveVelocityServos(options.velocity_servo);
  } catch (...) {
    if (data_) mj_deleteData(data_);
    mj_deleteModel(model_);
    throw;
  }
}

Simulator::~Simulator() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

double Simulator::timestep() const { return model_->opt.timestep; }

void Simulator::resolveRobotBodies() {
  // A body is the robot's when a robot joint moves it: the joint's body or one of its descendants
  // (MuJoCo numbers a parent before its children).
  is_robot_body_.assign(model_->nbody, false);
  for (const int joint : joint_ids_) is_robot_body_[model_->jnt_bodyid[joint]] = true;
  for (int b = 1; b < model_->nbody; ++b) {
    if (is_robot_body_[model_->body_parentid[b]]) is_robot_body_[b] = true;
  }
}

void Simulator::resolveForceTorqueSensors() {
  const mjModel* m = model_;
  state_.ft_frames.clear();
  ft_sensor_adr_.clear();
  for (int force = 0; force < m->nsensor; ++force) {
    if (m->sensor_type[force] != mjSENS_FORCE || m->sensor_objtype[force] != mjOBJ_SITE) continue;
    for (int torque = 0; torque < m->nsensor; ++torque) {
      if (m->sensor_type[torque] != mjSENS_TORQUE || m->sensor_objtype[torque] != mjOBJ_SITE ||
          m->sensor_objid[torque] != m->sensor_objid[force]) {
        continue;
      }
      state_.ft_frames.push_back(nameOf(m, mjOBJ_SITE, m->sensor_objid[force]));
      ft_sensor_adr_.emplace_back(m->sensor_adr[force], m->sensor_adr[torque]);
      break;
    }
  }
  state_.ft_wrenches.assign(ft_sensor_adr_.size(), {});
}

void Simulator::resolveRobot(const SimOptions& options) {
  const mjModel* m = model_;
  if (options.joints.empty()) {
    for (int u = 0; u < m->nu; ++u) {
      if (m->actuator_trntype[u] == mjTRN_JOINT) joint_ids_.push_back(m->actuator_trnid[2 * u]);
    }
    if (joint_ids_.empty()) {
      throw std::invalid_argument("scene '" + options.scene_path +
                                  "' has no actuator with a joint transmission: no robot joints");
    }
  } else {
    for (const std::string& name : options.joints) {
      const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
      if (id < 0) {
        throw std::invalid_argument("sim option joints: joint '" + name + "' is not in scene '" +
                                    options.scene_path + "'");
      }
      joint_ids_.push_back(id);
    }
  }
  for (int joint : joint_ids_) {
    const std::string name = nameOf(m, mjOBJ_JOINT, joint);
    if (m->jnt_type[joint] != mjJNT_HINGE && m->jnt_type[joint] != mjJNT_SLIDE) {
      throw std::invalid_argument("robot joint '" + name + "' must be a hinge or slide joint");
    }
    int actuator = -1;
    for (int u = 0; u < m->nu; ++u) {
      if (m->actuator_trntype[u] == mjTRN_JOINT && m->actuator_trnid[2 * u] == joint) {
        if (actuator >= 0) {
          throw std::invalid_argument("robot joint '" + name + "' has more than one actuator");
        }
        actuator = u;
      }
    }
    if (actuator < 0) throw std::invalid_argument("robot joint '" + name + "' has no actuator");
    if (m->actuator_gear[6 * actuator] == 0.0) {
      throw std::invalid_argument("actuator '" + nameOf(m, mjOBJ_ACTUATOR, actuator) +
                                  "' has gear 0");
    }
    joint_names_.push_back(name);
    actuator_ids_.push_back(actuator);
    qpos_adr_.push_back(m->jnt_qposadr[joint]);
    dof_adr_.push_back(m->jnt_dofadr[joint]);
    nominal_damping_.push_back(m->dof_damping[m->jnt_dofadr[joint]]);
  }

  const int n = numJoints();
  checkSize("q_min", options.q_min, n);
  checkSize("q_max", options.q_max, n);
  checkSize("qd_max", options.qd_max, n);
  checkSize("tau_max", options.tau_max, n);
  checkSize("tau_rate_max", options.tau_rate_max, n);
  for (size_t i = 0; i < options.tau_max.size(); ++i) {
    checkRange("tau_max", static_cast<int>(i), options.tau_max[i], 0.0, kMaxEffortLimit, true,
               "Nm");
  }
  for (size_t i = 0; i < options.qd_max.size(); ++i) {
    checkRange("qd_max", static_cast<int>(i), options.qd_max[i], 0.0, kMaxVelocityLimit, true,
               "rad/s");
  }
  for (size_t i = 0; i < options.q_min.size(); ++i) {
    checkRange("q_min", static_cast<int>(i), options.q_min[i], -kMaxPositionLimit,
               kMaxPositionLimit, false, "rad");
  }
  for (size_t i = 0; i < options.q_max.size(); ++i) {
    checkRange("q_max", static_cast<int>(i), options.q_max[i], -kMaxPositionLimit,
               kMaxPositionLimit, false, "rad");
  }
  for (size_t i = 0; i < options.tau_rate_max.size(); ++i) {
    checkRange("tau_rate_max", static_cast<int>(i), options.tau_rate_max[i], 0.0,
               kMaxTorqueRateLimit, true, "Nm/s");
  }
  // The drives' friction, overriding the scene's joint damping and frictionloss (a scenario
  // that tests the controller against drives other than the generated model's).
  checkSize("drive_damping", options.drive_damping, n);
  checkSize("drive_frictionloss", options.drive_frictionloss, n);
  for (size_t i = 0; i < options.drive_damping.size(); ++i) {
    checkRange("drive_damping", static_cast<int>(i), options.drive_damping[i], 0.0,
               kMaxDriveDamping, false, "Nm s/rad");
    model_->dof_damping[dof_adr_[i]] = options.drive_damping[i];
    nominal_damping_[i] = options.drive_damping[i];
  }
  for (size_t i = 0; i < options.drive_frictionloss.size(); ++i) {
    checkRange("drive_frictionloss", static_cast<int>(i), options.drive_frictionloss[i], 0.0,
               kMaxDriveFrictionloss, false, "Nm");
    model_->dof_frictionloss[dof_adr_[i]] = options.drive_frictionloss[i];
  }
  limits_.q_min.resize(n);
  limits_.q_max.resize(n);
  limits_.qd_max.assign(n, kInfinity);
  limits_.tau_max.resize(n);
  limits_.tau_rate_max = options.tau_rate_max;
  if (limits_.tau_rate_max.empty()) limits_.tau_rate_max.assign(n, kInfinity);
  for (int i = 0; i < n; ++i) {
    const int joint = joint_ids_[i];
    const bool limited = m->jnt_limited[joint];
    limits_.q_min[i] = !options.q_min.empty() ? options.q_min[i]
                       : limited              ? m->jnt_range[2 * joint]
                                              : -kInfinity;
    limits_.q_max[i] = !options.q_max.empty() ? options.q_max[i]
                       : limited              ? m->jnt_range[2 * joint + 1]
                                              : kInfinity;
    if (!options.qd_max.empty()) limits_.qd_max[i] = options.qd_max[i];
    if (!(limits_.qd_max[i] > 0)) {
      throw std::invalid_argument("sim option qd_max[" + std::to_string(i) +
                                  "] = " + std::to_string(limits_.qd_max[i]) + " must be > 0");
    }
    const int u = actuator_ids_[i];
    const double gear = std::abs(m->actuator_gear[6 * u]);
    if (!options.tau_max.empty()) {
      limits_.tau_max[i] = options.tau_max[i];
    } else if (m->actuator_ctrllimited[u]) {
      limits_.tau_max[i] =
          gear * std::min(std::abs(m->actuator_ctrlrange[2 * u]), m->actuator_ctrlrange[2 * u + 1]);
    } else {
      throw std::invalid_argument("actuator '" + nameOf(m, mjOBJ_ACTUATOR, u) +
                                  "' has no ctrlrange: give the effort limits as sim.tau_max");
    }
    if (!(limits_.tau_max[i] > 0)) {
      throw std::invalid_argument("effort limit tau_max[" + std::to_string(i) + "] of joint '" +
                                  joint_names_[i] + "' = " + std::to_string(limits_.tau_max[i]) +
                                  " must be > 0");
    }
    if (!(limits_.q_min[i] < limits_.q_max[i])) {
      std::ostringstream out;
      out << "joint '" << joint_names_[i] << "': q_min[" << i << "] = " << limits_.q_min[i]
          << " must be below q_max[" << i << "] = " << limits_.q_max[i];
      throw std::invalid_argument(out.str());
    }
  }
}

void Simulator::resolveVelocityServos(const SimOptions::VelocityServoOptions& options) {
  if (options.joints.size() != options.acceleration_limits.size()) {
    throw std::invalid_argument(
        "sim option velocity_servo: " + std::to_string(options.joints.size()) + " joints but " +
        std::to_string(options.acceleration_limits.size()) + " acceleration_limits");
  }
  if (!options.joints.empty() && !(options.bandwidth > 0.0 && std::isfinite(options.bandwidth))) {
    throw std::invalid_argument("sim option velocity_servo.bandwidth = " +
                                std::to_string(options.bandwidth) + " Hz must be > 0");
  }
  std::vector<std::pair<int, double>> servos;  // (joint index, acceleration limit)
  for (size_t k = 0; k < options.joints.size(); ++k) {
    const auto it = std::find(joint_names_.begin(), joint_names_.end(), options.joints[k]);
    if (it == joint_names_.end()) {
      throw std::invalid_argument("sim option velocity_servo.joints[" + std::to_string(k) +
                                  "] = '" + options.joints[k] + "' is not a robot joint");
    }
    if (!(options.acceleration_limits[k] > 0.0)) {
      throw std::invalid_argument("sim option velocity_servo.acceleration_limits[" +
                                  std::to_string(k) + "] must be > 0");
    }
    servos.emplace_back(static_cast<int>(it - joint_names_.begin()),
                        options.acceleration_limits[k]);
  }
  std::sort(servos.begin(), servos.end());
  // mj_forward at the initial state has filled qM: its diagonal is the inertia each joint's
  // servo drives (the whole robot for a base translation).
  for (const auto& [joint, acceleration_limit] : servos) {
    const int dof = model_->jnt_dofadr[joint_ids_[joint]];
    const double inertia = data_->qM[model_->dof_Madr[dof]];
    servos_.joints.push_back(joint);
    servos_.gain.push_back(inertia * 2.0 * M_PI * options.bandwidth);
    servos_.acceleration_limit.push_back(acceleration_limit);
  }
}

void Simulator::resolveObjects(const SimOptions& options) {
  const mjModel* m = model_;
  auto hasFreeJoint = [m](int body) {
    return m->body_jntnum[body] > 0 && m->jnt_type[m->body_jntadr[body]] == mjJNT_FREE;
  };
  if (options.objects.empty()) {
    for (int b = 1; b < m->nbody; ++b) {
      if (hasFreeJoint(b)) object_body_ids_.push_back(b);
    }
    return;
  }
  for (const std::string& name : options.objects) {
    const int id = mj_name2id(m, mjOBJ_BODY, name.c_str());
    if (id < 0) {
      throw std::invalid_argument("sim option objects: body '" + name + "' is not in the scene");
    }
    if (!hasFreeJoint(id)) {
      throw std::invalid_argument("sim option objects: body '" + name +
                                  "' has no free joint (static bodies need no ground truth)");
    }
    object_body_ids_.push_back(id);
  }
}

void Simulator::resolveDisturbances() {
  for (size_t i = 0; i < options_.disturbances.size(); ++i) {
    const Disturbance& disturbance = options_.disturbances[i];
    const std::string key = "sim option disturbances[" + std::to_string(i) + "]";
    checkWrench(disturbance.wrench, key);
    if (!(disturbance.wrench.duration > 0.0)) {
      throw std::invalid_argument(
          key + ".duration = " + std::to_string(disturbance.wrench.duration) + " s must be > 0");
    }
    if (!(disturbance.start >= 0.0 && disturbance.start <= kMaxWrenchStart)) {
      std::ostringstream out;
      out << key << ".start = " << disturbance.start << " s must be in [0, " << kMaxWrenchStart
          << "] s";
      throw std::invalid_argument(out.str());
    }
    disturbance_start_steps_.push_back(std::llround(disturbance.start / timestep()));
  }
}

void Simulator::checkWrench(const ExternalWrench& wrench, const std::string& what) const {
  std::ostringstream out;
  out << what << " on body '" << wrench.body << "': ";
  auto fail = [&](const std::string& why) {
    out << why;
    throw std::invalid_argument(out.str());
  };
  const int body = mj_name2id(model_, mjOBJ_BODY, wrench.body.c_str());
  if (body < 0) fail("not a body of the model");
  if (body == 0) fail("the world body is fixed; push a body that moves");
  auto checkVector = [&](const char* name, const std::array<double, 3>& v, double limit,
                         const char* unit, const char* constant) {
    for (int k = 0; k < 3; ++k) {
      if (!std::isfinite(v[k])) {
        std::ostringstream why;
        why << name << "[" << k << "] = " << v[k] << " is not finite";
        fail(why.str());
      }
    }
    const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (norm > limit) {
      std::ostringstream why;
      why << "|" << name << "| = " << norm << " " << unit << " exceeds " << limit << " " << unit
          << " (" << constant << ")";
      fail(why.str());
    }
  };
  checkVector("force", wrench.force, kMaxWrenchForce, "N", "kMaxWrenchForce");
  checkVector("torque", wrench.torque, kMaxWrenchTorque, "Nm", "kMaxWrenchTorque");
  checkVector("point", wrench.point, kMaxWrenchPointOffset, "m", "kMaxWrenchPointOffset");
  const double duration = wrench.duration;
  std::ostringstream why;
  why << "duration = " << duration << " s ";
  if (!std::isfinite(duration)) fail(why.str() + "is not finite");
  if (duration < 0.0) fail(why.str() + "must be >= 0 (0 removes the body's wrench)");
  if (duration > kMaxWrenchDuration) {
    why << "exceeds " << kMaxWrenchDuration << " s (kMaxWrenchDuration)";
    fail(why.str());
  }
  if (duration > 0.0 && std::llround(duration / timestep()) < 1) {
    why << "is shorter than half a physics step (timestep " << timestep() << " s)";
    fail(why.str());
  }
}

void Simulator::applyWrench(const ExternalWrench& wrench) {
  checkWrench(wrench, "apply wrench");
  if (wrench.duration == 0.0) {
    clearWrench(wrench.body);
    return;
  }
  activateWrench(wrench);
}

void Simulator::clearWrench(const std::string& body) {
  if (body.empty()) {
    wrenches_.clear();
    return;
  }
  const int id = mj_name2id(model_, mjOBJ_BODY, body.c_str());
  if (id < 0) {
    throw std::invalid_argument("clear wrench on body '" + body + "': not a body of the model");
  }
  wrenches_.erase(std::remove_if(wrenches_.begin(), wrenches_.end(),
                                 [id](const WrenchSlot& slot) { return slot.body_id == id; }),
                  wrenches_.end());
}

void Simulator::activateWrench(const ExternalWrench& wrench) {
  WrenchSlot slot;
  slot.wrench = wrench;
  slot.body_id = mj_name2id(model_, mjOBJ_BODY, wrench.body.c_str());
  slot.steps_left = std::llround(wrench.duration / timestep());
  // A new wrench on a body replaces the one it had (a test re-pushing does not stack pushes).
  wrenches_.erase(std::remove_if(wrenches_.begin(), wrenches_.end(),
                                 [&](const WrenchSlot& s) { return s.body_id == slot.body_id; }),
                  wrenches_.end());
  wrenches_.push_back(std::move(slot));
}

void Simulator::applyExternalWrenches() {
  for (size_t i = 0; i < disturbance_start_steps_.size(); ++i) {
    if (disturbance_start_steps_[i] == steps_since_reset_) {
      activateWrench(options_.disturbances[i].wrench);
    }
  }
  for (const int body : pushed_bodies_) mju_zero(data_->xfrc_applied + 6 * body, 6);
  pushed_bodies_.clear();
  const int n = numJoints();
  truth_.wrenches.clear();
  truth_.tau_external.assign(n, 0.0);
  if (wrenches_.empty()) return;  // no extra kinematics (and bit-identical steps) without pushes

  const mjModel* m = model_;
  mjData* d = data_;
  // The kinematics in data_ are those of the previous step's start: recompute them for this
  // state (mj_step's mj_forward computes the same values again from the same qpos).
  mj_kinematics(m, d);
  mj_comPos(m, d);
  jac_point_.resize(3 * m->nv);
  jac_rotation_.resize(3 * m->nv);
  for (const WrenchSlot& slot : wrenches_) {
    const int b = slot.body_id;
    const ExternalWrench& w = slot.wrench;
    ActiveWrench record;
    record.body = w.body;
    record.force = w.force;
    record.torque = w.torque;
    record.point = w.point;
    mju_rotVecMat(record.point_world.data(), w.point.data(), d->xmat + 9 * b);
    for (int k = 0; k < 3; ++k) record.point_world[k] += d->xpos[3 * b + k];
    // xfrc_applied acts at the body's centre of mass (xipos): shift the force's moment there.
    double lever[3], moment[3];
    for (int k = 0; k < 3; ++k) lever[k] = record.point_world[k] - d->xipos[3 * b + k];
    mju_cross(moment, lever, w.force.data());
    for (int k = 0; k < 3; ++k) {
      d->xfrc_applied[6 * b + k] += w.force[k];
      d->xfrc_applied[6 * b + 3 + k] += w.torque[k] + moment[k];
    }
    pushed_bodies_.push_back(b);
    // tau_external = Jp(p)^T force + Jr^T torque, what MuJoCo adds to qfrc for this wrench.
    mj_jac(m, d, jac_point_.data(), jac_rotation_.data(), record.point_world.data(), b);
    for (int i = 0; i < n; ++i) {
      const int dof = dof_adr_[i];
      for (int k = 0; k < 3; ++k) {
        truth_.tau_external[i] +=
            jac_point_[k * m->nv + dof] * w.force[k] + jac_rotation_[k * m->nv + dof] * w.torque[k];
      }
    }
    record.steps_left = slot.steps_left - 1;
    record.time_left = static_cast<double>(record.steps_left) * timestep();
    truth_.wrenches.push_back(std::move(record));
  }
}

void Simulator::countDownWrenches() {
  for (WrenchSlot& slot : wrenches_) --slot.steps_left;
  wrenches_.erase(std::remove_if(wrenches_.begin(), wrenches_.end(),
                                 [](const WrenchSlot& slot) { return slot.steps_left <= 0; }),
                  wrenches_.end());
  ++steps_since_reset_;
}

void Simulator::applyInitialState() {
  const mjModel* m = model_;
  if (!options_.keyframe.empty()) {
    const int key = mj_name2id(m, mjOBJ_KEY, options_.keyframe.c_str());
    if (key < 0) {
      throw std::invalid_argument("sim option keyframe: '" + options_.keyframe +
                                  "' is not a keyframe of the scene");
    }
    mj_resetDataKeyframe(m, data_, key);
  } else {
    mj_resetData(m, data_);
  }
  checkSize("initial_q", options_.initial_q, numJoints());
  for (size_t i = 0; i < options_.initial_q.size(); ++i) {
    data_->qpos[qpos_adr_[i]] = options_.initial_q[i];
  }
  data_->time = 0;
  for (int i = 0; i < numJoints(); ++i) model_->dof_damping[dof_adr_[i]] = nominal_damping_[i];
  for (const ObjectPlacement& placement : options_.object_placements) {
    setObjectPose(placement.object, placement.position, placement.orientation);
  }
  mj_forward(m, data_);

  const int n = numJoints();
  state_.utime = time_offset_us_;
  state_.q.resize(n);
  state_.qd.resize(n);
  state_.tau_measured.assign(n, 0.0);
  state_.tau_commanded.assign(n, 0.0);
  state_.drive_state = DriveState::kBraking;
  for (int i = 0; i < n; ++i) {
    state_.q[i] = data_->qpos[qpos_adr_[i]];
    state_.qd[i] = data_->qvel[dof_adr_[i]];
  }
  DriveDecision idle;
  idle.tau_requested.assign(n, 0.0);
  idle.tau_applied.assign(n, 0.0);
  qvel_before_.assign(data_->qvel, data_->qvel + m->nv);
  extract(state_.qd, idle);
  // Reset (or start): no wrench acts, the schedule starts again.
  wrenches_.clear();
  for (const int body : pushed_bodies_) mju_zero(data_->xfrc_applied + 6 * body, 6);
  pushed_bodies_.clear();
  steps_since_reset_ = 0;
  truth_.wrenches.clear();
  truth_.tau_external.assign(n, 0.0);
  truth_.reflex = Reflex::kNone;
  truth_.reflex_joint = -1;
  truth_.impacts.clear();
  flagCarriedLoads();
  impacts_.resetWith(pairs_);
}

void Simulator::reset() {
  truth_.total_bound_violations = 0;
  time_offset_us_ = state_.utime + toUtime(timestep());
  ++state_.seq;
  applyInitialState();
}

void Simulator::setObjectPose(const std::string& name, const std::array<double, 3>& position,
                              const std::array<double, 4>& orientation) {
  const int body = mj_name2id(model_, mjOBJ_BODY, name.c_str());
  if (body < 0 ||
      std::find(object_body_ids_.begin(), object_body_ids_.end(), body) == object_body_ids_.end()) {
    throw std::invalid_argument("set object pose: '" + name +
                                "' is not a free-jointed object of the scene (or is left out "
                                "of sim option objects)");
  }
  double norm = 0;
  for (double c : orientation) norm += c * c;
  norm = std::sqrt(norm);
  if (!std::isfinite(norm) || norm < 1e-9) {
    throw std::invalid_argument("set object pose of '" + name +
                                "': orientation quaternion has norm " + std::to_string(norm));
  }
  for (double c : position) {
    if (!std::isfinite(c)) {
      throw std::invalid_argument("set object pose of '" + name + "': position is not finite");
    }
  }
  const int joint = model_->body_jntadr[body];
  double* qpos = data_->qpos + model_->jnt_qposadr[joint];
  double* qvel = data_->qvel + model_->jnt_dofadr[joint];
  for (int k = 0; k < 3; ++k) qpos[k] = position[k];
  for (int k = 0; k < 4; ++k) qpos[3 + k] = orientation[k] / norm;
  for (int k = 0; k < 6; ++k) qvel[k] = 0.0;
  mj_forward(model_, data_);
}

void Simulator::step(const DriveDecision& decision) {
  const int n = numJoints();
  if (static_cast<int>(decision.tau_applied.size()) != n ||
      static_cast<int>(decision.tau_requested.size()) != n) {
    throw std::invalid_argument("Simulator::step: decision has " +
                                std::to_string(decision.tau_applied.size()) +
                                " torques, the robot has " + std::to_string(n) + " joints");
  }
  const bool braking =
      decision.state == DriveState::kBraking || decision.state == DriveState::kReflex;
  for (int i = 0; i < n; ++i) {
    const int u = actuator_ids_[i];
    data_->ctrl[u] = braking ? 0.0 : decision.tau_applied[i] / model_->actuator_gear[6 * u];
    // The brake is a joint damper; MuJoCo's Euler integrator treats dof damping implicitly,
    // so a large brake damping stays stable even on the light wrist links.
    model_->dof_damping[dof_adr_[i]] =
        nominal_damping_[i] + (braking ? options_.brake_damping : 0.0);
  }
  const std::vector<double> qd_before = state_.qd;
  qvel_before_.assign(data_->qvel, data_->qvel + model_->nv);
  applyExternalWrenches();
  const int warnings_before = data_->warning[mjWARN_BADQACC].number;
  mj_step(model_, data_);
  if (data_->warning[mjWARN_BADQACC].number != warnings_before) ++instability_count_;
  countDownWrenches();

  ++state_.seq;
  state_.utime = time_offset_us_ + toUtime(data_->time);
  state_.drive_state = decision.state;
  for (int i = 0; i < n; ++i) {
    state_.q[i] = data_->qpos[qpos_adr_[i]];
    state_.qd[i] = data_->qvel[dof_adr_[i]];
  }
  extract(qd_before, decision);
  truth_.reflex = decision.reflex;
  truth_.reflex_joint = decision.reflex_joint;
  joint_load_.resize(n);
  for (int i = 0; i < n; ++i) joint_load_[i] = decision.tau_requested[i] + truth_.tau_contact[i];
  truth_.impacts = impacts_.update(state_.utime, timestep(), pairs_, qd_before, body_names_,
                                   joint_load_, is_robot_body_);
  flagCarriedLoads();
}

void Simulator::flagCarriedLoads() {
  const int n = numJoints();
  truth_.carried_torque_exceeded.assign(n, false);
  truth_.carried_peak_exceeded.assign(n, false);
  bool any = sample_flagged_;
  const ImpactLoadOptions& loads = options_.impact_loads;
  for (const ImpactRecord& record : truth_.impacts) {
    if (static_cast<int>(record.carried_torque_average.size()) != n) continue;  // not the robot
    for (int i = 0; i < n; ++i) {
      const double bound = loads.resilience_fraction * limits_.tau_max[i];
      if (std::abs(record.carried_torque_average[i]) > bound) {
        truth_.carried_torque_exceeded[i] = true;
        any = true;
      }
      if (record.carried_torque_peak[i] > loads.peak_load_factor * bound) {
        truth_.carried_peak_exceeded[i] = true;
        any = true;
      }
    }
  }
  if (any) ++truth_.total_bound_violations;
}

void Simulator::extract(const std::vector<double>& qd_before, const DriveDecision& decision) {
  const mjModel* m = model_;
  mjData* d = data_;
  const int n = numJoints();
  const double dt = m->opt.timestep;

  // Dry friction (frictionloss) is a constraint in MuJoCo: collect its force per dof.
  std::vector<double> friction(m->nv, 0.0);
  for (int r = 0; r < d->nefc; ++r) {
    if (d->efc_type[r] == mjCNSTR_FRICTION_DOF) friction[d->efc_id[r]] += d->efc_force[r];
  }
  truth_.tau_actuator.resize(n);
  for (int i = 0; i < n; ++i) {
    const int dof = dof_adr_[i];
    const double damping = m->dof_damping[dof];
    // qfrc_passive holds -damping * qd_before, but the implicit integration applied
    // -damping * qd_after: report the damping force that acted.
    const double passive = d->qfrc_passive[dof] + damping * qd_before[i] - damping * state_.qd[i];
    const double qdd = (state_.qd[i] - qd_before[i]) / dt;
    state_.tau_measured[i] =
        d->qfrc_actuator[dof] + passive + friction[dof] - m->dof_armature[dof] * qdd;
    state_.tau_commanded[i] = d->qfrc_actuator[dof];
    truth_.tau_actuator[i] = d->qfrc_actuator[dof];
  }

  // MuJoCo's pair is the parent's wrench on the sensor's subtree; report the load (simulator.h).
  for (size_t k = 0; k < ft_sensor_adr_.size(); ++k) {
    const auto [force, torque] = ft_sensor_adr_[k];
    for (int a = 0; a < 3; ++a) {
      state_.ft_wrenches[k][a] = -d->sensordata[force + a];
      state_.ft_wrenches[k][3 + a] = -d->sensordata[torque + a];
    }
  }

  truth_.utime = state_.utime;
  truth_.seq = state_.seq;

  // Objects at the new state, from the free joints (exact, no stale kinematics).
  truth_.objects.resize(object_body_ids_.size());
  for (size_t o = 0; o < object_body_ids_.size(); ++o) {
    const int body = object_body_ids_[o];
    const int joint = m->body_jntadr[body];
    const double* qpos = d->qpos + m->jnt_qposadr[joint];
    const double* qvel = d->qvel + m->jnt_dofadr[joint];
    ObjectState& object = truth_.objects[o];
    object.name = nameOf(m, mjOBJ_BODY, body);
    for (int k = 0; k < 3; ++k) object.position[k] = qpos[k];
    for (int k = 0; k < 4; ++k) object.orientation[k] = qpos[3 + k];
    for (int k = 0; k < 3; ++k) object.linear_velocity[k] = qvel[k];
    // The free joint's angular velocity is in the body frame: rotate it into the world.
    double world[3];
    mju_rotVecQuat(world, qvel + 3, qpos + 3);
    for (int k = 0; k < 3; ++k) object.angular_velocity[k] = world[k];
  }

  // Contacts of the step just taken (found at its start, forces that acted over it), with the
  // relative normal velocity at its start (before the force acted).
  const std::vector<double>& qvel_before = qvel_before_;
  truth_.contacts.clear();
  truth_.tau_contact.assign(n, 0.0);
  std::vector<PairSample> pairs;
  std::vector<double> jac1(3 * m->nv), jac2(3 * m->nv);
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& contact = d->contact[c];
    if (contact.exclude) continue;
    const int body1 = m->geom_bodyid[contact.geom1];
    const int body2 = m->geom_bodyid[contact.geom2];
    mjtNum local[6];
    mj_contactForce(m, d, c, local);
    // contact.frame rows: normal, tangent 1, tangent 2 (world); the force is body1 on body2.
    ContactInfo info;
    info.body1 = nameOf(m, mjOBJ_BODY, body1);
    info.body2 = nameOf(m, mjOBJ_BODY, body2);
    for (int k = 0; k < 3; ++k) {
      info.position[k] = contact.pos[k];
      info.normal[k] = contact.frame[k];
      info.force[k] = contact.frame[k] * local[0] + contact.frame[3 + k] * local[1] +
                      contact.frame[6 + k] * local[2];
    }
    info.distance = contact.dist;

    mj_jac(m, d, jac1.data(), nullptr, contact.pos, body1);
    mj_jac(m, d, jac2.data(), nullptr, contact.pos, body2);
    double normal_velocity = 0;
    for (int k = 0; k < 3; ++k) {
      for (int v = 0; v < m->nv; ++v) {
        normal_velocity +=
            info.normal[k] * (jac2[k * m->nv + v] - jac1[k * m->nv + v]) * qvel_before[v];
      }
    }
    for (int i = 0; i < n; ++i) {
      const int dof = dof_adr_[i];
      for (int k = 0; k < 3; ++k) {
        truth_.tau_contact[i] += (jac2[k * m->nv + dof] - jac1[k * m->nv + dof]) * info.force[k];
      }
    }
    auto pair = std::find_if(pairs.begin(), pairs.end(), [&](const PairSample& p) {
      return p.body1 == body1 && p.body2 == body2;
    });
    if (pair == pairs.end()) {
      PairSample sample;
      sample.body1 = body1;
      sample.body2 = body2;
      sample.position = info.position;
      sample.normal = info.normal;
      sample.normal_velocity = normal_velocity;
      pairs.push_back(sample);
      pair = pairs.end() - 1;
    }
    for (int k = 0; k < 3; ++k) pair->force[k] += info.force[k];
    pair->normal_force += local[0];
    truth_.contacts.push_back(std::move(info));
  }
  pairs_ = std::move(pairs);

  // Hardware bound flags of this sample.
  truth_.velocity_bound_exceeded.assign(n, false);
  truth_.torque_bound_exceeded.assign(n, false);
  truth_.position_bound_exceeded.assign(n, false);
  bool any = false;
  for (int i = 0; i < n; ++i) {
    truth_.velocity_bound_exceeded[i] = std::abs(state_.qd[i]) > limits_.qd_max[i];
    truth_.torque_bound_exceeded[i] = std::abs(decision.tau_requested[i]) > limits_.tau_max[i];
    truth_.position_bound_exceeded[i] =
        state_.q[i] < limits_.q_min[i] || state_.q[i] > limits_.q_max[i];
    any |= truth_.velocity_bound_exceeded[i] || truth_.torque_bound_exceeded[i] ||
           truth_.position_bound_exceeded[i];
  }
  sample_flagged_ = any;  // counted with the carried-load flags (flagCarriedLoads)
}

}  // namespace jolt::sim

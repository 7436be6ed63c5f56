#include "sim_node.h"

#include <mujoco/mujoco.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "jolt/lcmio/channels.h"

namespace jolt::sim_node {
namespace {

using Clock = std::chrono::steady_clock;
using jolt_msgs::heartbeat_t;

// Session ids are positive 63-bit numbers; 0 means "no sessions" (robot_state_t).
int64_t toSessionId(uint64_t bits) {
  const int64_t id = static_cast<int64_t>(bits & 0x7fffffffffffffffull);
  return id != 0 ? id : 1;
}

}  // namespace

int64_t sessionId(const SimNodeConfig& config) {
  if (config.mode == Mode::kLockstep) return toSessionId(config.config_digest);
  std::random_device device;
  return toSessionId((static_cast<uint64_t>(device()) << 32) ^ device());
}

Mode parseMode(const std::string& text) {
  if (text == "realtime") return Mode::kRealtime;
  if (text == "lockstep") return Mode::kLockstep;
  if (text == "fast") return Mode::kFast;
  throw std::invalid_argument("mode '" + text + "' is not one of realtime, lockstep, fast");
}

const char* modeName(Mode mode) {
  switch (mode) {
    case Mode::kRealtime:
      return "realtime";
    case Mode::kLockstep:
      return "lockstep";
    case Mode::kFast:
      return "fast";
  }
  return "?";
}

jolt_msgs::robot_state_t toMessage(const sim::RobotState& state) {
  jolt_msgs::robot_state_t msg{};  // session_id 0: SimNode::publishState sets it
  msg.utime = state.utime;
  msg.seq = state.seq;
  msg.num_joints = static_cast<int32_t>(state.q.size());
  msg.q = state.q;
  msg.qd = state.qd;
  msg.tau_measured = state.tau_measured;
  msg.tau_commanded = state.tau_commanded;
  msg.command_state = static_cast<int8_t>(state.drive_state);
  msg.num_ft_sensors = static_cast<int32_t>(state.ft_wrenches.size());
  msg.ft_sensors.resize(state.ft_wrenches.size());
  for (size_t k = 0; k < state.ft_wrenches.size(); ++k) {
    jolt_msgs::ft_wrench_t& sensor = msg.ft_sensors[k];
    sensor.frame = state.ft_frames[k];
    std::copy(state.ft_wrenches[k].begin(), state.ft_wrenches[k].begin() + 3, sensor.force);
    std::copy(state.ft_wrenches[k].begin() + 3, state.ft_wrenches[k].end(), sensor.torque);
  }
  return msg;
}

jolt_msgs::sim_truth_t toMessage(const sim::SimTruth& truth) {
  jolt_msgs::sim_truth_t msg{};
  msg.utime = truth.utime;
  msg.seq = truth.seq;
  for (const sim::ObjectState& o : truth.objects) {
    jolt_msgs::object_state_t m;
    m.name = o.name;
    std::copy(o.position.begin(), o.position.end(), m.position);
    std::copy(o.orientation.begin(), o.orientation.end(), m.orientation);
    std::copy(o.linear_velocity.begin(), o.linear_velocity.end(), m.linear_velocity);
    std::copy(o.angular_velocity.begin(), o.angular_velocity.end(), m.angular_velocity);
    msg.objects.push_back(m);
  }
  msg.num_objects = static_cast<int32_t>(msg.objects.size());
  for (const sim::ContactInfo& c : truth.contacts) {
    jolt_msgs::contact_t m;
    m.body1 = c.body1;
    m.body2 = c.body2;
    std::copy(c.position.begin(), c.position.end(), m.position);
    std::copy(c.normal.begin(), c.normal.end(), m.normal);
    std::copy(c.force.begin(), c.force.end(), m.force);
    m.distance = c.distance;
    msg.contacts.push_back(m);
  }
  msg.num_contacts = static_cast<int32_t>(msg.contacts.size());
  for (const sim::ImpactRecord& r : truth.impacts) {
    jolt_msgs::impact_record_t m;
    m.body1 = r.body1;
    m.body2 = r.body2;
    m.utime_start = r.utime_start;
    m.utime_end = r.utime_end;
    std::copy(r.position.begin(), r.position.end(), m.position);
    std::copy(r.normal.begin(), r.normal.end(), m.normal);
    m.normal_velocity_before = r.normal_velocity_before;
    m.normal_velocity_after = r.normal_velocity_after;
    m.peak_force = r.peak_force;
    std::copy(r.impulse.begin(), r.impulse.end(), m.impulse);
    m.impulse_normal = r.impulse_normal;
    m.num_joints = static_cast<int32_t>(r.joint_velocity_before.size());
    m.joint_velocity_before = r.joint_velocity_before;
    m.joint_velocity_after = r.joint_velocity_after;
    m.joint_velocity_after.resize(m.num_joints, 0.0);
    m.num_carried = static_cast<int32_t>(r.carried_torque_average.size());
    m.carried_torque_average = r.carried_torque_average;
    m.carried_torque_peak = r.carried_torque_peak;
    m.carried_torque_peak.resize(m.num_carried, 0.0);
    msg.impacts.push_back(m);
  }
  msg.num_impacts = static_cast<int32_t>(msg.impacts.size());
  msg.num_joints = static_cast<int32_t>(truth.tau_actuator.size());
  msg.tau_actuator = truth.tau_actuator;
  msg.tau_contact = truth.tau_contact;
  msg.velocity_bound_exceeded.assign(truth.velocity_bound_exceeded.begin(),
                                     truth.velocity_bound_exceeded.end());
  msg.torque_bound_exceeded.assign(truth.torque_bound_exceeded.begin(),
                                   truth.torque_bound_exceeded.end());
  msg.position_bound_exceeded.assign(truth.position_bound_exceeded.begin(),
                                     truth.position_bound_exceeded.end());
  msg.total_bound_violations = truth.total_bound_violations;
  msg.reflex = static_cast<int8_t>(truth.reflex);
  msg.reflex_joint = truth.reflex_joint;
  msg.carried_torque_exceeded.assign(truth.carried_torque_exceeded.begin(),
                                     truth.carried_torque_exceeded.end());
  msg.carried_peak_exceeded.assign(truth.carried_peak_exceeded.begin(),
                                   truth.carried_peak_exceeded.end());
  msg.carried_torque_exceeded.resize(msg.num_joints, 0);
  msg.carried_peak_exceeded.resize(msg.num_joints, 0);
  for (const sim::ActiveWrench& w : truth.wrenches) {
    jolt_msgs::external_wrench_t m;
    m.body = w.body;
    std::copy(w.force.begin(), w.force.end(), m.force);
    std::copy(w.torque.begin(), w.torque.end(), m.torque);
    std::copy(w.point.begin(), w.point.end(), m.point);
    std::copy(w.point_world.begin(), w.point_world.end(), m.point_world);
    m.steps_left = static_cast<int32_t>(w.steps_left);
    m.time_left = w.time_left;
    msg.wrenches.push_back(m);
  }
  msg.num_wrenches = static_cast<int32_t>(msg.wrenches.size());
  msg.tau_external = truth.tau_external;
  msg.tau_external.resize(msg.num_joints, 0.0);
  return msg;
}

jolt_msgs::camera_image_t toMessage(const sim::CameraImage& image, int64_t seq) {
  jolt_msgs::camera_image_t msg;
  msg.utime = image.utime;
  msg.seq = seq;
  msg.camera_name = image.camera_name;
  msg.width = image.width;
  msg.height = image.height;
  msg.row_stride = image.width * 3;
  msg.pixel_format = jolt_msgs::camera_image_t::FORMAT_RGB8;
  msg.fx = image.intrinsics.fx;
  msg.fy = image.intrinsics.fy;
  msg.cx = image.intrinsics.cx;
  msg.cy = image.intrinsics.cy;
  std::copy(image.pose.position.begin(), image.pose.position.end(), msg.camera_position);
  std::copy(image.pose.orientation.begin(), image.pose.orientation.end(), msg.camera_orientation);
  msg.size = static_cast<int32_t>(image.rgb.size());
  msg.data.assign(image.rgb.begin(), image.rgb.end());
  return msg;
}

sim::JointCommand fromMessage(const jolt_msgs::robot_command_t& msg) {
  sim::JointCommand command;
  command.state_seq = msg.state_seq;
  command.mode = msg.mode;  // per joint
  command.tau_feedforward = msg.tau_feedforward;
  command.q_desired = msg.q_desired;
  command.qd_desired = msg.qd_desired;
  command.stiffness = msg.stiffness;
  command.damping = msg.damping;
  return command;
}

SimNode::SimNode(SimNodeConfig config, lcmio::Bus& bus)
    : config_(std::move(config)),
      bus_(bus),
      heartbeat_(bus, "sim", config_.heartbeat,
                 static_cast<int64_t>(config_.heartbeat_period_ms * 1000.0)) {
  sim_ = std::make_unique<sim::Simulator>(config_.sim);
  for (const std::string& note : config_.placement_notes) {
    std::fprintf(stderr, "jolt-sim: %s\n", note.c_str());
  }
  sim::GatePolicy policy;
  policy.max_age_steps = config_.mode == Mode::kLockstep
                             ? 0
                             : static_cast<int64_t>(std::floor(
                                   config_.command_timeout_ms * 1e-3 / sim_->timestep() + 1e-9));
  policy.max_stiffness = config_.max_stiffness;
  policy.max_damping = config_.max_damping;
  policy.timestep = sim_->timestep();
  policy.reflexes = config_.reflexes;
  gate_ = std::make_unique<sim::CommandGate>(sim_->limits(), policy, sim_->velocityServos());
  session_id_ = sim_node::sessionId(config_);

  // Validate camera names now (clear error at start-up, not in the render thread).
  for (const CameraConfig& camera : config_.cameras) {
    const int id = mj_name2id(sim_->model(), mjOBJ_CAMERA, camera.name.c_str());
    if (id < 0) {
      throw std::invalid_argument("sim.cameras: camera '" + camera.name + "' is not in scene '" +
                                  config_.sim.scene_path + "'");
    }
    cameras_.push_back({camera, id, 0, 0});
  }
  if (!cameras_.empty()) {
    if (config_.mode == Mode::kRealtime) {
      // llvmpipe renders with one thread per core by default, which would take the physics
      // thread's core: one render thread, at a lower priority, keeps physics on time.
      setenv("LP_NUM_THREADS", "1", /*overwrite=*/0);
      render_thread_ = std::thread([this] {
        // A real-time run may give the process SCHED_FIFO and a CPU (procman's `realtime:`
        // entry): the renderer (~100 ms a frame) must not inherit them, or it would hold that
        // core at real-time priority. Back to SCHED_OTHER, where the nice value below applies,
        // on every CPU.
        const sched_param normal{};
        pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
        cpu_set_t every_cpu;
        CPU_ZERO(&every_cpu);
        for (long cpu = 0; cpu < sysconf(_SC_NPROCESSORS_ONLN) && cpu < CPU_SETSIZE; ++cpu) {
          CPU_SET(cpu, &every_cpu);
        }
        pthread_setaffinity_np(pthread_self(), sizeof(every_cpu), &every_cpu);
        setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
        try {
          // One renderer (context, settings) per camera, all used by this thread.
          std::vector<std::unique_ptr<sim::CameraRenderer>> renderers;
          for (const CameraSlot& slot : cameras_) {
            renderers.push_back(std::make_unique<sim::CameraRenderer>(
                sim_->model(), slot.config.width, slot.config.height, slot.config.render));
          }
          mjData* view = mj_makeData(sim_->model());
          std::unique_lock<std::mutex> lock(render_mutex_);
          while (true) {
            render_wakeup_.wait(lock, [this] { return render_exit_ || pending_snapshot_; });
            if (render_exit_) break;
            std::unique_ptr<Snapshot> snapshot = std::move(pending_snapshot_);
            render_busy_ = true;
            lock.unlock();
            // Kinematics reads only model fields the physics thread never writes (it changes
            // dof_damping for the brake), so sharing the model is race-free.
            const mjModel* m = sim_->model();
            mju_copy(view->qpos, snapshot->qpos.data(), m->nq);
            if (m->nmocap) {
              mju_copy(view->mocap_pos, snapshot->mocap_pos.data(), 3 * m->nmocap);
              mju_copy(view->mocap_quat, snapshot->mocap_quat.data(), 4 * m->nmocap);
            }
            mj_kinematics(m, view);
            mj_comPos(m, view);
            mj_camlight(m, view);
            std::vector<sim::CameraImage> images;
            for (size_t index : snapshot->cameras) {
              const CameraSlot& slot = cameras_[index];
              images.push_back(renderers[index]->render(view, slot.camera_id, slot.config.width,
                                                        slot.config.height, snapshot->utime));
            }
            lock.lock();
            for (auto& image : images) rendered_.push_back(std::move(image));
            render_busy_ = false;
          }
          mj_deleteData(view);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(render_mutex_);
          render_error_ = e.what();
          render_busy_ = false;
        }
      });
    } else {
      for (const CameraSlot& slot : cameras_) {
        sync_renderers_.push_back(std::make_unique<sim::CameraRenderer>(
            sim_->model(), slot.config.width, slot.config.height, slot.config.render));
      }
      view_data_ = mj_makeData(sim_->model());
    }
  }

  bus_.subscribe<jolt_msgs::robot_command_t>(
      config_.robot_command,
      [this](const jolt_msgs::robot_command_t& msg, const lcmio::ReceiveInfo&) { onCommand(msg); },
      lcmio::robotLimits(sim_->numJoints()));
  bus_.subscribe<jolt_msgs::sim_control_t>(
      config_.sim_control,
      [this](const jolt_msgs::sim_control_t& msg, const lcmio::ReceiveInfo&) { onControl(msg); });
}

SimNode::~SimNode() {
  if (render_thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(render_mutex_);
      render_exit_ = true;
    }
    render_wakeup_.notify_all();
    render_thread_.join();
  }
  if (view_data_) mj_deleteData(view_data_);
}

void SimNode::onCommand(const jolt_msgs::robot_command_t& msg) {
  const int64_t seq = sim_->seq();
  sim::JointCommand command = fromMessage(msg);
  if (msg.num_joints != static_cast<int32_t>(command.tau_feedforward.size())) {
    command.tau_feedforward.clear();  // inconsistent message: counted as a joint-count error
  }
  const auto rejection = gate_->offer(command, seq);
  // Lock-step: any command for the current state answers it; an invalid one makes the drives
  // brake for that step instead of waiting for the timeout.
  if (msg.state_seq == seq) answered_seq_ = seq;
  if (rejection) syncCounters();
}

void SimNode::onControl(const jolt_msgs::sim_control_t& msg) {
  using jolt_msgs::sim_control_t;
  heartbeat_.count("sim_control_received");
  switch (msg.command) {
    case sim_control_t::COMMAND_PAUSE:
      paused_ = true;
      steps_allowed_while_paused_ = 0;
      break;
    case sim_control_t::COMMAND_RESUME:
      paused_ = false;
      break;
    case sim_control_t::COMMAND_STEP:
      if (msg.num_steps < 0) {
        heartbeat_.count("sim_control_rejected");
        last_status_ = "SIM_CONTROL step: num_steps = " + std::to_string(msg.num_steps) + " < 0";
        break;
      }
      paused_ = true;
      steps_allowed_while_paused_ += msg.num_steps;
      break;
    case sim_control_t::COMMAND_RECOVER:
      if (const auto refused = gate_->recover(sim_->state().q, sim_->state().qd)) {
        heartbeat_.count("sim_control_rejected");
        last_status_ = *refused;
      } else {
        syncCounters();
      }
      break;
    case sim_control_t::COMMAND_RESET:
      sim_->reset();
      gate_->clear();
      heartbeat_.count("resets");
      publishState();
      break;
    case sim_control_t::COMMAND_SET_OBJECT_POSE:
      try {
        sim_->setObjectPose(
            msg.object_name, {msg.position[0], msg.position[1], msg.position[2]},
            {msg.orientation[0], msg.orientation[1], msg.orientation[2], msg.orientation[3]});
      } catch (const std::invalid_argument& e) {
        heartbeat_.count("sim_control_rejected");
        last_status_ = e.what();
        heartbeat_.setState(heartbeat_t::STATE_DEGRADED, last_status_);
      }
      break;
    case sim_control_t::COMMAND_APPLY_WRENCH:
    case sim_control_t::COMMAND_CLEAR_WRENCH:
      onWrench(msg);
      break;
    case sim_control_t::COMMAND_SHUTDOWN:
      stop_.store(true);
      break;
    default:
      heartbeat_.count("sim_control_rejected");
      last_status_ = "SIM_CONTROL command = " + std::to_string(msg.command) + " unknown";
      break;
  }
}

void SimNode::onWrench(const jolt_msgs::sim_control_t& msg) {
  // Applied between two steps: the wrench acts from the next step on (in lock-step the step that
  // answers the current state), so a scripted test is deterministic.
  try {
    if (msg.command == jolt_msgs::sim_control_t::COMMAND_CLEAR_WRENCH) {
      sim_->clearWrench(msg.body_name);
    } else {
      sim::ExternalWrench wrench;
      wrench.body = msg.body_name;
      std::copy(msg.force, msg.force + 3, wrench.force.begin());
      std::copy(msg.torque, msg.torque + 3, wrench.torque.begin());
      std::copy(msg.point, msg.point + 3, wrench.point.begin());
      wrench.duration = msg.duration;
      sim_->applyWrench(wrench);
    }
    heartbeat_.count("wrench_commands");
  } catch (const std::invalid_argument& e) {
    heartbeat_.count("sim_control_rejected");
    heartbeat_.count("wrench_rejected");
    last_status_ = std::string("SIM_CONTROL ") + e.what();
    heartbeat_.setState(heartbeat_t::STATE_DEGRADED, last_status_);
  }
}

void SimNode::syncCounters() {
  for (const auto& [name, value] : gate_->counters()) {
    int64_t& synced = synced_gate_counters_[name];
    if (value != synced) {
      heartbeat_.count(name, value - synced);
      synced = value;
    }
  }
}

void SimNode::publishState() {
  jolt_msgs::robot_state_t state = toMessage(sim_->state());
  state.session_id = session_id_;
  bus_.publish(config_.robot_state, state);
  if (config_.publish_truth) bus_.publish(config_.sim_truth, toMessage(sim_->truth()));
  heartbeat_.setSimUtime(sim_->utime());
}

void SimNode::camerasDue() {
  if (cameras_.empty()) return;
  const int64_t now = sim_->utime();
  std::vector<size_t> due;
  for (size_t i = 0; i < cameras_.size(); ++i) {
    if (now >= cameras_[i].next_utime) due.push_back(i);
  }
  if (due.empty()) return;
  auto advance = [&](size_t i) {
    const int64_t period = static_cast<int64_t>(std::llround(1e6 / cameras_[i].config.rate_hz));
    // Next frame on the rate's grid after now (skips frames that could not be rendered).
    cameras_[i].next_utime = (now / period + 1) * period;
  };
  if (!sync_renderers_.empty()) {
    for (size_t i : due) advance(i);
    renderSynchronously(due);
    return;
  }
  // Real time: hand a snapshot to the render thread if it is idle; never wait for it.
  std::unique_lock<std::mutex> lock(render_mutex_, std::try_to_lock);
  if (!lock.owns_lock() || render_busy_ || pending_snapshot_) {
    heartbeat_.count("camera_frames_skipped", static_cast<int64_t>(due.size()));
    for (size_t i : due) advance(i);
    return;
  }
  const mjModel* m = sim_->model();
  const mjData* d = sim_->data();
  auto snapshot = std::make_unique<Snapshot>();
  snapshot->qpos.assign(d->qpos, d->qpos + m->nq);
  snapshot->mocap_pos.assign(d->mocap_pos, d->mocap_pos + 3 * m->nmocap);
  snapshot->mocap_quat.assign(d->mocap_quat, d->mocap_quat + 4 * m->nmocap);
  snapshot->utime = now;
  snapshot->cameras = due;
  pending_snapshot_ = std::move(snapshot);
  lock.unlock();
  render_wakeup_.notify_one();
  for (size_t i : due) advance(i);
}

void SimNode::renderSynchronously(const std::vector<size_t>& due) {
  const mjModel* m = sim_->model();
  const mjData* d = sim_->data();
  // The simulator's kinematics are from the start of the last step: recompute for this state.
  mju_copy(view_data_->qpos, d->qpos, m->nq);
  if (m->nmocap) {
    mju_copy(view_data_->mocap_pos, d->mocap_pos, 3 * m->nmocap);
    mju_copy(view_data_->mocap_quat, d->mocap_quat, 4 * m->nmocap);
  }
  mj_kinematics(m, view_data_);
  mj_comPos(m, view_data_);
  mj_camlight(m, view_data_);
  for (size_t i : due) {
    CameraSlot& slot = cameras_[i];
    const sim::CameraImage image = sync_renderers_[i]->render(
        view_data_, slot.camera_id, slot.config.width, slot.config.height, sim_->utime());
    bus_.publish(slot.config.channel, toMessage(image, slot.frames++));
    heartbeat_.count("camera_frames");
  }
}

void SimNode::publishFrames() {
  if (!render_thread_.joinable()) return;
  std::deque<sim::CameraImage> ready;
  std::string error;
  {
    std::unique_lock<std::mutex> lock(render_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    ready.swap(rendered_);
    error.swap(render_error_);
  }
  if (!error.empty()) {
    heartbeat_.count("camera_errors");
    last_status_ = "camera rendering failed: " + error;
    heartbeat_.setState(heartbeat_t::STATE_DEGRADED, last_status_);
  }
  for (const sim::CameraImage& image : ready) {
    for (CameraSlot& slot : cameras_) {
      if (slot.config.name == image.camera_name) {
        bus_.publish(slot.config.channel, toMessage(image, slot.frames++));
        heartbeat_.count("camera_frames");
      }
    }
  }
}

void SimNode::updateHealth() {
  syncCounters();
  const sim::DriveState drive = sim_->state().drive_state;
  const bool braking = drive == sim::DriveState::kBraking;
  const bool reflex = gate_->reflex().kind != sim::Reflex::kNone;
  const int8_t state = braking || reflex ? heartbeat_t::STATE_DEGRADED : heartbeat_t::STATE_READY;
  std::string status = std::string(modeName(config_.mode)) + (paused_ ? " (paused)" : "") +
                       (reflex    ? ": reflex: " + gate_->reflex().message
                        : braking ? ": braking, no valid command"
                                  : ": ok");
  if (!gate_->lastReason().empty() && !reflex) status += "; last: " + gate_->lastReason();
  if (!last_status_.empty()) status += "; " + last_status_;
  // Publish at once on a state change; refresh the text at most once per heartbeat period so a
  // stream of rejections does not flood the channel.
  const int64_t now = lcmio::wallUtime();
  const bool state_changed =
      (state == heartbeat_t::STATE_DEGRADED) != (last_state_ == heartbeat_t::STATE_DEGRADED) ||
      last_state_ < 0 || reflex != last_reflex_;
  last_reflex_ = reflex;
  if (state_changed ||
      (status != last_published_status_ &&
       now - last_status_utime_ >= static_cast<int64_t>(config_.heartbeat_period_ms * 1000))) {
    heartbeat_.setState(state, status);
    last_state_ = state;
    last_published_status_ = status;
    last_status_utime_ = now;
  }
  heartbeat_.tick();
}

bool SimNode::stepAllowed() {
  if (!paused_) return true;
  if (steps_allowed_while_paused_ > 0) {
    --steps_allowed_while_paused_;
    return true;
  }
  return false;
}

int SimNode::run() {
  const double dt = sim_->timestep();
  const auto step_period = std::chrono::nanoseconds(static_cast<int64_t>(std::llround(dt * 1e9)));
  const int64_t duration_us = static_cast<int64_t>(std::llround(config_.duration * 1e6));
  const int64_t start_utime = sim_->utime();
  const auto republish_period =
      std::chrono::microseconds(static_cast<int64_t>(config_.lockstep_republish_ms * 1000));
  const auto lockstep_timeout =
      std::chrono::microseconds(static_cast<int64_t>(config_.lockstep_timeout_ms * 1000));

  heartbeat_.setState(heartbeat_t::STATE_READY, std::string(modeName(config_.mode)) + ": started");
  publishState();
  camerasDue();
  auto deadline = Clock::now() + step_period;
  while (!stop_.load()) {
    if (duration_us > 0 && sim_->utime() - start_utime >= duration_us) break;
    if (!stepAllowed()) {
      // Paused: keep serving SIM_CONTROL and let late joiners see the current state.
      bus_.handleUntil(Clock::now() + std::chrono::milliseconds(10));
      const auto now = Clock::now();
      if (now - last_republish_ >= republish_period) {
        publishState();
        last_republish_ = now;
      }
      publishFrames();
      updateHealth();
      deadline = Clock::now() + step_period;
      continue;
    }
    const int64_t seq = sim_->seq();
    if (config_.mode == Mode::kLockstep) {
      const auto wait_start = Clock::now();
      auto next_republish = wait_start + republish_period;
      bool timed_out = false;
      while (answered_seq_ != seq && !stop_.load() && sim_->seq() == seq) {
        const auto now = Clock::now();
        if (now - wait_start >= lockstep_timeout) {
          timed_out = true;
          break;
        }
        if (now >= next_republish) {
          publishState();  // a controller that starts late joins here
          next_republish = now + republish_period;
          heartbeat_.count("lockstep_republished");
        }
        bus_.handleOnce(std::chrono::duration_cast<std::chrono::microseconds>(
            std::min(next_republish, wait_start + lockstep_timeout) - now));
        updateHealth();
      }
      if (stop_.load()) break;
      if (sim_->seq() != seq) continue;  // a RESET arrived while waiting: serve the new state
      if (timed_out) {
        heartbeat_.count("lockstep_timeouts");
        last_status_ = "lock-step: no command for state " + std::to_string(seq) + " within " +
                       std::to_string(config_.lockstep_timeout_ms) + " ms: braked";
      }
    } else {
      bus_.handlePending();
    }
    const sim::DriveDecision decision = gate_->decide(seq, sim_->state().q, sim_->state().qd);
    const int64_t instabilities = sim_->instabilityCount();
    sim_->step(decision);
    if (sim_->instabilityCount() != instabilities) {
      heartbeat_.count("physics_instabilities");
      last_status_ =
          "MuJoCo reset the state after an unstable step at seq " + std::to_string(sim_->seq());
    }
    if (!sim_->truth().impacts.empty()) {
      heartbeat_.count("impacts", static_cast<int64_t>(sim_->truth().impacts.size()));
    }
    publishState();
    last_republish_ = Clock::now();
    camerasDue();
    publishFrames();
    updateHealth();

    if (config_.mode == Mode::kRealtime) {
      // Receive commands while waiting for the next tick of the wall clock.
      const auto now = Clock::now();
      if (now > deadline) {
        heartbeat_.count("realtime_overruns");
        // Far behind (e.g. the machine stalled): restart the schedule instead of racing.
        if (now - deadline > 50 * step_period) {
          heartbeat_.count("realtime_resyncs");
          deadline = now;
        }
      } else {
        bus_.handleUntil(deadline);
      }
      deadline += step_period;
    }
  }
  std::string status = std::string(modeName(config_.mode)) + ": stopped at sim time " +
                       std::to_string(sim_->utime() * 1e-6) + " s";
  if (!gate_->lastReason().empty()) status += "; last: " + gate_->lastReason();
  if (!last_status_.empty()) status += "; " + last_status_;
  heartbeat_.setState(heartbeat_t::STATE_STOPPING, status);
  syncCounters();
  heartbeat_.publishNow();
  return 0;
}

}  // namespace jolt::sim_node

// The simulator process: a MuJoCo Panda that behaves like a torque-controlled arm on LCM.
// Publishes ROBOT_STATE (every step), SIM_TRUTH (every step, evaluation only), CAMERA_<name>
// (configured rate) and HEARTBEAT (1 Hz and on state changes); subscribes ROBOT_COMMAND and
// SIM_CONTROL. Modes: real time (wall-clock paced), lock-step (steps when the command answering
// the current state arrives), fast (no pacing). See docs/sim.md.
#pragma once

#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/config/config.h"
#include "jolt/lcmio/bus.h"
#include "jolt/lcmio/heartbeat.h"
#include "jolt/sim/camera.h"
#include "jolt/sim/command_gate.h"
#include "jolt/sim/simulator.h"

namespace jolt::sim_node {

enum class Mode { kRealtime, kLockstep, kFast };
Mode parseMode(const std::string& text);  // "realtime" | "lockstep" | "fast"
const char* modeName(Mode mode);

struct CameraConfig {
  std::string name;
  std::string channel;  // default CAMERA_<name> (through the channels map)
  int width = 640;
  int height = 480;
  double rate_hz = 10.0;               // in sim time
  sim::RenderSettings render;          // `render:` (docs/sim.md "Rendering speed")
  void Serialize(config::Archive* a);  // one `sim.cameras` entry (sim_config.cc)
};

// sim.timestep when the config leaves it out: the 1 kHz control rate of the seeds.
inline constexpr double kDefaultTimestep = 0.001;  // [s]

struct SimNodeConfig {
  sim::SimOptions sim = [] {
    sim::SimOptions options;
    options.timestep = kDefaultTimestep;
    return options;
  }();
  Mode mode = Mode::kRealtime;
  double duration = 0.0;                // [s] of sim time; 0: until SHUTDOWN / SIGINT
  double command_timeout_ms = 5.0;      // real time / fast: oldest command that may drive
  double lockstep_timeout_ms = 1000.0;  // lock-step: wall time to wait for the answer, then brake
  double lockstep_republish_ms = 100.0;
  double max_stiffness = 1e4, max_damping = 1e3;  // impedance gains accepted
  bool publish_truth = true;
  double heartbeat_period_ms = 1000.0;
  std::vector<CameraConfig> cameras;
  // Channels.
  std::string robot_state = "ROBOT_STATE", robot_command = "ROBOT_COMMAND", sim_truth = "SIM_TRUTH",
              sim_control = "SIM_CONTROL", heartbeat = "HEARTBEAT";
  std::string lcm_url;
  bool allow_remote = false;
  // One line per randomly placed object (pose and seed), printed when the node starts.
  std::vector<std::string> placement_notes;
  bool reflexes = true;        // drive reflexes at the velocity / position limits (command_gate.h)
  uint64_t config_digest = 0;  // FNV-1a 64 of the `sim:` section's YAML (lock-step session id)
};

// Reads the `sim:` section (and `channels:`, `lcm:`) of a scenario config. Throws
// config::ConfigError naming file, key and value.
SimNodeConfig parseConfig(const config::Node& root);

// The ROBOT_STATE session id of a simulator start (robot_state_t::session_id): random
// (std::random_device, 63 bits) in real time and fast mode, so a restarted simulator is a new
// session for every consumer; in lock-step the config digest, so lock-step runs of a scenario
// stay bit-identical (a consumer still sees a lock-step restart: seq and utime start again).
int64_t sessionId(const SimNodeConfig& config);

// Message conversions (also used by tests).
jolt_msgs::robot_state_t toMessage(const sim::RobotState& state);
jolt_msgs::sim_truth_t toMessage(const sim::SimTruth& truth);
jolt_msgs::camera_image_t toMessage(const sim::CameraImage& image, int64_t seq);
sim::JointCommand fromMessage(const jolt_msgs::robot_command_t& msg);

class SimNode {
 public:
  // Builds the simulator (throws with the scene's or the option's message) and subscribes.
  SimNode(SimNodeConfig config, lcmio::Bus& bus);
  ~SimNode();
  SimNode(const SimNode&) = delete;
  SimNode& operator=(const SimNode&) = delete;

  // Runs until the duration is reached, SHUTDOWN arrives or requestStop() is called.
  // Returns the process exit code (0).
  int run();
  // Async-signal-safe.
  void requestStop() { stop_.store(true); }

  const sim::Simulator& simulator() const { return *sim_; }
  const lcmio::Heartbeat& heartbeat() const { return heartbeat_; }
  int64_t counter(const std::string& name) const { return heartbeat_.counter(name); }
  const SimNodeConfig& config() const { return config_; }
  int64_t sessionId() const { return session_id_; }

 private:
  struct CameraSlot {
    CameraConfig config;
    int camera_id = -1;
    int64_t next_utime = 0;
    int64_t frames = 0;
  };
  struct Snapshot {
    std::vector<double> qpos, mocap_pos, mocap_quat;
    int64_t utime = 0;
    std::vector<size_t> cameras;  // indices into cameras_ due at this snapshot
  };

  void onCommand(const jolt_msgs::robot_command_t& msg);
  void onControl(const jolt_msgs::sim_control_t& msg);
  // SIM_CONTROL APPLY_WRENCH / CLEAR_WRENCH: rejections counted (sim_control_rejected,
  // wrench_rejected) with the culprit in the status; accepted ones counted wrench_commands.
  void onWrench(const jolt_msgs::sim_control_t& msg);
  void publishState();
  void camerasDue();
  void renderSynchronously(const std::vector<size_t>& due);
  void renderLoop();
  void publishFrames();
  void syncCounters();
  void updateHealth();
  bool stepAllowed();

  SimNodeConfig config_;
  lcmio::Bus& bus_;
  lcmio::Heartbeat heartbeat_;
  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<sim::CommandGate> gate_;
  std::map<std::string, int64_t> synced_gate_counters_;

  std::atomic<bool> stop_{false};
  bool paused_ = false;
  int64_t steps_allowed_while_paused_ = 0;
  int64_t answered_seq_ = -1;  // lock-step: seq of the last state a command answered
  std::string last_status_;    // latest non-command problem (SIM_CONTROL, cameras)
  std::string last_published_status_;
  int64_t last_status_utime_ = 0;
  int8_t last_state_ = -1;
  bool last_reflex_ = false;
  int64_t session_id_ = 0;
  std::chrono::steady_clock::time_point last_republish_;

  // Cameras.
  std::vector<CameraSlot> cameras_;
  // Lock-step / fast: one renderer (own context and settings) per camera, in the main thread.
  std::vector<std::unique_ptr<sim::CameraRenderer>> sync_renderers_;
  mjData_* view_data_ = nullptr;  // main-thread kinematics for rendering
  std::thread render_thread_;
  std::mutex render_mutex_;
  std::condition_variable render_wakeup_;
  std::unique_ptr<Snapshot> pending_snapshot_;  // guarded by render_mutex_
  bool render_busy_ = false;                    // guarded by render_mutex_
  bool render_exit_ = false;                    // guarded by render_mutex_
  std::string render_error_;                    // guarded by render_mutex_
  std::deque<sim::CameraImage> rendered_;       // guarded by render_mutex_
};

}  // namespace jolt::sim_node

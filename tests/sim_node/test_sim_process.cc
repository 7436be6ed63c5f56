// jolt-sim as a process over real UDP multicast (run inside a private network namespace by
// tools/netns-run): real-time pacing with a controller answering every state, cameras rendered
// in their own thread, and clear exit codes for bad configs.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <jolt_msgs/camera_image_t.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>

#include "jolt/test_assets/time_factor.h"
#include "sim_node_test_util.h"

extern char** environ;

namespace jolt::sim_node {
namespace {

using jolt_msgs::robot_state_t;

std::string writeConfig(const std::string& name, const std::string& sim_section) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << "channels: {ROBOT_STATE: TEST_STATE, ROBOT_COMMAND: TEST_COMMAND}\n"
                         "sim:\n"
                      << sim_section;
  return path;
}

pid_t spawn(std::vector<std::string> args) {
  args.insert(args.begin(), JOLT_SIM_EXE);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, JOLT_SIM_EXE, nullptr, nullptr, argv.data(), environ), 0);
  return pid;
}

int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const std::string kPanda = "  scene: " + std::string(JOLT_BINARY_DIR) +
                           "/assets/panda_scene.xml\n"
                           "  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]\n";

TEST(SimProcess, RealtimeServesAControllerAndStreamsCameras) {
  const std::string config =
      writeConfig("rt.yaml", kPanda +
                                 "  heartbeat_period_ms: 100\n"
                                 "  cameras: [{name: cam_front, width: 320, height: 240, "
                                 "rate_hz: 5}]\n");
  lcmio::Bus bus;  // LCM_DEFAULT_URL from tools/netns-run
  mjModel* model = nullptr;
  {
    char error[512];
    model = mj_loadXML((std::string(JOLT_BINARY_DIR) + "/assets/panda_scene.xml").c_str(), nullptr,
                       error, sizeof(error));
    ASSERT_NE(model, nullptr) << error;
  }
  test::GravityModel gravity(model);
  int64_t states = 0, braking = 0, first_seq = -1, last_seq = -1;
  std::vector<double> q_first, q_last;
  bus.subscribe<robot_state_t>(
      "TEST_STATE", [&](const robot_state_t& s, const lcmio::ReceiveInfo&) {
        ++states;
        if (first_seq < 0) {
          first_seq = s.seq;
          q_first = s.q;
        }
        last_seq = s.seq;
        q_last = s.q;
        braking += s.command_state == robot_state_t::COMMAND_BRAKING;
        bus.publish("TEST_COMMAND", test::torqueCommand(s, gravity.torque(s.q)));
      });
  int frames = 0;
  bus.subscribe<jolt_msgs::camera_image_t>(
      "CAMERA_cam_front", [&](const jolt_msgs::camera_image_t& f, const lcmio::ReceiveInfo&) {
        ++frames;
        EXPECT_EQ(f.size, 320 * 240 * 3);
      });
  jolt_msgs::heartbeat_t last_heartbeat;
  bus.subscribe<jolt_msgs::heartbeat_t>(
      "HEARTBEAT", [&](const jolt_msgs::heartbeat_t& hb, const lcmio::ReceiveInfo&) {
        if (hb.process == "sim") last_heartbeat = hb;
      });

  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = spawn({"--config", config, "--realtime", "--duration", "2"});
  // Serve until the process exits (it stops at 2 s of sim time).
  int exit_code = -1;
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
    bus.handleOnce(std::chrono::milliseconds(5));
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      break;
    }
  }
  bus.handleUntil(std::chrono::steady_clock::now() + std::chrono::milliseconds(100));
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  mj_deleteModel(model);
  EXPECT_EQ(exit_code, 0);
  EXPECT_GT(wall, 1.9) << "real time: 2 s of sim take 2 s of wall time";
  EXPECT_EQ(last_seq, 2000);
  double drift = 0;
  for (size_t i = 0; i < q_first.size(); ++i)
    drift = std::max(drift, std::abs(q_last[i] - q_first[i]));
  // Real-time throughput: a sanitizer build (kTestTimeFactor > 1) does not hold 1 kHz on 2 cores
  // (measured under address,undefined: 1761 states received, 432 braking, drift 0.026 rad), so
  // these bounds hold for ordinary builds only; the rest of the test holds for both.
  if (test_assets::kTestTimeFactor == 1) {
    EXPECT_GT(states, 1900);
    // A few steps brake while the controller's first answer is in flight (start-up, overruns).
    EXPECT_LT(braking, 100) << "states with the drives braking";
    EXPECT_LT(drift, 0.02) << "gravity compensation over LCM holds the arm [rad]";
  }
  // Rendering never holds physics back: a frame that falls due while the render thread is busy
  // is skipped and counted, never waited for. Large images may also be lost by UDP on the way
  // (socket buffers), so count what the sim published. How many frames the 2 cores render in
  // 2 s depends on the load of the machine (a loaded CI run rendered none), so the content and
  // rate of frames are checked in lock-step (test_sim, test_sim_node), not here.
  const int64_t published = test::heartbeatCounter(last_heartbeat, "camera_frames");
  const int64_t skipped = test::heartbeatCounter(last_heartbeat, "camera_frames_skipped");
  EXPECT_GE(published + skipped, 9) << "every due frame is published or counted as skipped";
  EXPECT_LE(frames, published) << "frames received that the sim never published";
  EXPECT_EQ(int{last_heartbeat.state}, int{jolt_msgs::heartbeat_t::STATE_STOPPING});
  std::printf(
      "real time: %lld states, %lld braking, %d frames, overruns %lld, frames skipped %lld\n",
      static_cast<long long>(states), static_cast<long long>(braking), frames,
      static_cast<long long>(test::heartbeatCounter(last_heartbeat, "realtime_overruns")),
      static_cast<long long>(test::heartbeatCounter(last_heartbeat, "camera_frames_skipped")));
}

TEST(SimProcess, BadConfigExitsNonZeroNamingTheKey) {
  const std::string typo = writeConfig("typo.yaml", kPanda + "  brake_dampnig: 3\n");
  // 78: lcmio::kExitConfigError (EX_CONFIG), which jolt-procman does not restart.
  EXPECT_EQ(waitExit(spawn({"--config", typo, "--duration", "0.01"})), 78);
  const std::string missing = writeConfig("missing.yaml", "  scene: /nonexistent.xml\n");
  EXPECT_NE(waitExit(spawn({"--config", missing, "--duration", "0.01"})), 0);
  EXPECT_EQ(waitExit(spawn({"--bogus"})), 78);
  const std::string good = writeConfig("good.yaml", kPanda);
  EXPECT_EQ(waitExit(spawn({"--config", good, "--fast", "--duration", "0.05"})), 0);
}

}  // namespace
}  // namespace jolt::sim_node

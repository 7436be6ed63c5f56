// jolt-log over a synthetic run log: report, CSV export, plots, replay regression.
#include <gtest/gtest.h>
#include <jolt/config/config.h>
#include <jolt/lcmio/bus.h>
#include <jolt/logger/event_log_writer.h>
#include <jolt/logtool/controller_process.h>
#include <jolt/logtool/export.h>
#include <jolt/logtool/log_files.h>
#include <jolt/logtool/messages.h>
#include <jolt/logtool/player.h>
#include <jolt/logtool/poses.h>
#include <jolt/logtool/replay.h>
#include <jolt/logtool/report.h>
#include <jolt/logtool/verdicts.h>
#include <jolt/test_assets/panda.h>
#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/impact_event_t.hpp>
#include <jolt_msgs/object_pose_t.hpp>
#include <jolt_msgs/planner_status_t.hpp>
#include <jolt_msgs/procman_orders_t.hpp>
#include <jolt_msgs/procman_output_t.hpp>
#include <jolt_msgs/procman_status_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>
#include <jolt_msgs/task_targets_t.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>
#include <thread>

namespace jolt::logtool {
namespace {

constexpr int kJoints = 2;
constexpr int kSteps = 200;
const std::string kJoltLog = std::string(JOLT_BINARY_DIR) + "/bin/jolt-log";

class TempDir {
 public:
  TempDir() {
    char pattern[] = "/tmp/jolt-logtool-test-XXXXXX";
    path_ = mkdtemp(pattern);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The stand-in controller: joint PD to zero with gain kp, purely a function of the state.
class PdController : public ReplayController {
 public:
  explicit PdController(double kp) : kp_(kp) {}
  std::optional<jolt_msgs::robot_command_t> step(const jolt_msgs::robot_state_t& s) override {
    jolt_msgs::robot_command_t command{};
    command.utime = s.utime;
    command.state_seq = s.seq;
    command.num_joints = s.num_joints;
    command.mode.assign(s.num_joints, int8_t{jolt_msgs::robot_command_t::MODE_TORQUE});
    // Every array must hold num_joints values, or encoding reads past them.
    const std::vector<double> zeros(s.num_joints, 0.0);
    command.q_desired = command.qd_desired = command.stiffness = command.damping = zeros;
    for (int i = 0; i < s.num_joints; ++i) {
      command.tau_feedforward.push_back(-kp_ * s.q[i] - 2.0 * s.qd[i]);
    }
    return command;
  }

 private:
  double kp_;
};

template <class Msg>
void put(logger::EventLogWriter& writer, const std::string& channel, const Msg& msg,
         int64_t utime) {
  std::vector<uint8_t> data(msg.getEncodedSize());
  msg.encode(data.data(), 0, static_cast<int>(data.size()));
  writer.write(channel, data.data(), static_cast<int32_t>(data.size()), utime);
}

// 200 lock-step cycles at 1 kHz: state, command (kp = 10), truth, status; joint 1 exceeds its
// velocity bound (1.0) in 10 samples; the impact at k = 150 overloads joint 2 (carried, the
// phase average); a heartbeat and a procman status with one restart.
void writeRunLog(const std::string& base) {
  logger::EventLogWriter writer(base, 0);
  PdController controller(10.0);
  for (int k = 0; k < kSteps; ++k) {
    const int64_t utime = 1'000'000 + k * 1000;
    jolt_msgs::robot_state_t state{};
    state.utime = utime;
    state.seq = k;
    state.num_joints = kJoints;
    const double qd0 = (k >= 100 && k < 110) ? 1.5 : 0.5;  // bound 1.0 -> peak 150%
    state.q = {std::sin(k * 0.01), 0.2};
    state.qd = {qd0, -0.25};
    state.tau_measured = {1.0, 2.0};
    state.tau_commanded = {3.0, -4.0};
    state.command_state = 0;
    put(writer, "ROBOT_STATE", state, utime);
    put(writer, "ROBOT_COMMAND", *controller.step(state), utime + 100);
    jolt_msgs::sim_truth_t truth{};
    truth.utime = utime;
    truth.seq = k;
    truth.num_joints = kJoints;
    truth.tau_actuator = {3.0, -4.0};
    truth.tau_contact = {0.0, 0.0};
    truth.tau_external = {0.0, k == 150 ? 2.5 : 0.0};
    if (k == 150) {
      jolt_msgs::external_wrench_t wrench{};
      wrench.body = "link2";
      wrench.force[1] = 10.0;
      wrench.steps_left = 4;
      truth.wrenches = {wrench};
      truth.num_wrenches = 1;
    }
    truth.velocity_bound_exceeded = {qd0 > 1.0, 0};
    truth.torque_bound_exceeded = {0, 0};
    truth.position_bound_exceeded = {0, 0};
    truth.carried_torque_exceeded = {0, k == 150};
    truth.carried_peak_exceeded = {0, 0};
    truth.total_bound_violations = (k >= 110 ? 10 : std::max(0, k - 99)) + (k >= 150 ? 1 : 0);
    if (k == 150) {
      jolt_msgs::impact_record_t impact{};
      impact.body1 = "hand";
      impact.body2 = "box";
      impact.utime_start = utime;
      impact.normal_velocity_before = -0.3;
      impact.normal_velocity_after = 0.05;
      impact.peak_force = 40.0;
      impact.impulse_normal = 0.2;
      truth.impacts.push_back(impact);
      truth.num_impacts = 1;
    }
    put(writer, "SIM_TRUTH", truth, utime + 10);
    jolt_msgs::control_status_t status{};
    status.utime = utime;
    status.state_seq = k;
    status.phase = k < 150 ? "approach" : "contact";
    status.qp_status = 0;
    status.solve_time_us = 50.0 + k % 10;
    status.cycle_time_us = 80.0;
    status.num_tasks = 1;
    status.task_names = {"posture"};
    status.task_errors = {0.1};
    put(writer, "CONTROL_STATUS", status, utime + 110);
  }
  jolt_msgs::heartbeat_t beat{};
  beat.utime = 1'100'000;
  beat.process = "sim";
  beat.state = jolt_msgs::heartbeat_t::STATE_READY;
  beat.status = "stepping";
  beat.counters = {jolt_msgs::counter_t{"overruns", 2}};
  beat.num_counters = 1;
  put(writer, "HEARTBEAT", beat, 1'100'000);
  jolt_msgs::procman_status_t procman{};
  procman.host = "localhost";
  jolt_msgs::procman_process_t process{};
  process.name = "controller";
  process.state = jolt_msgs::procman_process_t::STATE_READY;
  process.restarts = 1;
  process.last_exit_code = -11;
  procman.processes = {process};
  procman.num_processes = 1;
  put(writer, "PROCMAN_STATUS", procman, 1'150'000);
}

class LogtoolTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = tmp_.path() + "/lcmlog";
    writeRunLog(base_);
    files_ = resolveLogFiles(base_);
  }
  TempDir tmp_;
  std::string base_;
  std::vector<std::string> files_;
};

// A re-published state (same seq, lock-step wait) is one state; a seq missing between the
// first and the last one is a message the log lost, and the report says so.
// ROBOT_STATE's wrist F/T sensors (issue 19) flatten to ft_<i>_frame, ft_<i>_force_0..2 [N] and
// ft_<i>_torque_0..2 [Nm] after num_ft_sensors.
TEST(LogtoolMessages, FlattensTheWristForceTorqueSensors) {
  jolt_msgs::robot_state_t state{};
  state.num_joints = 1;
  state.q = state.qd = state.tau_measured = state.tau_commanded = {0.0};
  state.num_ft_sensors = 1;
  state.ft_sensors.resize(1);
  state.ft_sensors[0].frame = "tray_ft_sensor";
  state.ft_sensors[0].force[0] = 12.9;
  state.ft_sensors[0].torque[2] = -0.25;
  std::vector<uint8_t> buffer(state.getEncodedSize());
  state.encode(buffer.data(), 0, static_cast<int>(buffer.size()));
  Columns columns;
  ASSERT_TRUE(
      flatten("robot_state_t", buffer.data(), static_cast<int32_t>(buffer.size()), columns));
  std::map<std::string, Column> by_name;
  for (const Column& column : columns) by_name[column.name] = column;
  EXPECT_EQ(by_name.at("num_ft_sensors").value, 1.0);
  EXPECT_TRUE(by_name.at("ft_0_frame").is_text);
  EXPECT_EQ(by_name.at("ft_0_frame").text, "tray_ft_sensor");
  EXPECT_EQ(by_name.at("ft_0_force_0").value, 12.9);
  EXPECT_EQ(by_name.at("ft_0_torque_2").value, -0.25);
  EXPECT_EQ(by_name.count("ft_1_force_0"), 0u);
}

TEST(LogtoolReport, CountsRepublishedStatesOnceAndMissingStates) {
  TempDir tmp;
  const std::string base = tmp.path() + "/gaps";
  {
    logger::EventLogWriter writer(base, 0);
    PdController controller(10.0);
    for (const int64_t seq : {0, 1, 1, 3}) {
      jolt_msgs::robot_state_t state{};
      state.utime = 1000 * seq;
      state.seq = seq;
      state.num_joints = kJoints;
      state.q = {0.0, 0.0};
      state.qd = {0.0, 0.0};
      state.tau_measured = {0.0, 0.0};
      state.tau_commanded = {0.0, 0.0};
      put(writer, "ROBOT_STATE", state, 1000 * seq);
      put(writer, "ROBOT_COMMAND", *controller.step(state), 1000 * seq + 100);
    }
  }
  std::ostringstream out;
  Report::standard(Bounds{}).run(resolveLogFiles(base), out);
  EXPECT_NE(out.str().find("states 4 (3 distinct seq), commands 4, states never answered 0, "
                           "states missing from the log 1"),
            std::string::npos)
      << out.str();
}

// A ROBOT_STATE whose num_joints says -1: lcm-gen's decoder throws (vector resize) on it.
std::vector<uint8_t> undecodableState(int64_t seq) {
  jolt_msgs::robot_state_t state{};
  state.seq = seq;
  state.num_joints = kJoints;
  state.q = state.qd = state.tau_measured = state.tau_commanded = {0.0, 0.0};
  std::vector<uint8_t> data(state.getEncodedSize());
  state.encode(data.data(), 0, static_cast<int>(data.size()));
  // After the 8-byte fingerprint: utime (8), seq (8), then num_joints (int32, big-endian).
  for (int i = 24; i < 28; ++i) data[i] = 0xFF;
  return data;
}

// A record header the LCM reader gives up on (channel length 1e6): lcm::LogFile stops there.
void appendCorruptRecord(const std::string& file) {
  std::ofstream out(file, std::ios::app | std::ios::binary);
  const unsigned char record[] = {0xED, 0xA1, 0xDA, 0x01, 0,   0,   0,   0,
                                  0,    0,    0,    7,                       // sync, eventnum
                                  0,    0,    0,    0,    0,   0,   0,   1,  // utime
                                  0,    0x0F, 0x42, 0x40,                    // channel len
                                  0,    0,    0,    4,    'J', 'U', 'N', 'K'};
  out.write(reinterpret_cast<const char*>(record), sizeof(record));
}

// Defect (issue 22): `jolt-log report/export` stopped at the first malformed event. Corrupt
// records and undecodable messages are skipped and counted; every good event still counts.
TEST(LogtoolMalformed, ReportSkipsAndCountsMalformedEvents) {
  TempDir tmp;
  const std::string base = tmp.path() + "/lcmlog";
  writeRunLog(base);  // 200 cycles
  {
    // The first state of the next file is undecodable, then a corrupt record, then good events.
    logger::EventLogWriter writer(tmp.path() + "/second", 0);
    const std::vector<uint8_t> bad = undecodableState(1000);
    writer.write("ROBOT_STATE", bad.data(), static_cast<int32_t>(bad.size()), 2'000'000);
  }
  std::filesystem::rename(tmp.path() + "/second.00", base + ".01");
  appendCorruptRecord(base + ".01");
  {
    logger::EventLogWriter writer(base + "_tail", 0);
    for (int k = 0; k < 5; ++k) {
      jolt_msgs::robot_state_t state{};
      state.seq = kSteps + k;
      state.num_joints = kJoints;
      state.q = state.qd = state.tau_measured = state.tau_commanded = {0.0, 0.0};
      put(writer, "ROBOT_STATE", state, 2'100'000 + k);
    }
  }
  {
    // Good events after the corrupt record, in the same file.
    std::ifstream tail(base + "_tail.00", std::ios::binary);
    std::ofstream out(base + ".01", std::ios::app | std::ios::binary);
    out << tail.rdbuf();
  }
  std::ostringstream out;
  Report::standard(Bounds{}).run(resolveLogFiles(base), out);
  const std::string report = out.str();
  EXPECT_NE(report.find("from 205 robot states"), std::string::npos) << report;
  EXPECT_NE(report.find("malformed       2 skipped"), std::string::npos) << report;
  EXPECT_NE(report.find("1 corrupt record"), std::string::npos) << report;
  EXPECT_NE(report.find("ROBOT_STATE 1"), std::string::npos) << report;
}

TEST(LogtoolMalformed, ExportPlotAndReplaySkipAndCountMalformedEvents) {
  TempDir tmp;
  const std::string base = tmp.path() + "/lcmlog";
  {
    logger::EventLogWriter writer(tmp.path() + "/first", 0);
    const std::vector<uint8_t> bad = undecodableState(0);
    writer.write("ROBOT_STATE", bad.data(), static_cast<int32_t>(bad.size()), 900'000);
  }
  // The run log follows in the next file; its first state is no longer the first on the channel.
  writeRunLog(tmp.path() + "/run");
  std::filesystem::rename(tmp.path() + "/first.00", base + ".00");
  std::filesystem::rename(tmp.path() + "/run.00", base + ".01");
  auto run = [](const std::string& command, std::string* output) {
    std::FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    char buffer[4096];
    size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) output->append(buffer, n);
    const int status = pclose(pipe);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  std::string exported;
  EXPECT_EQ(run(kJoltLog + " export " + base + " ROBOT_STATE " + tmp.path() + "/q.csv", &exported),
            0)
      << exported;
  EXPECT_NE(exported.find("wrote 200 rows"), std::string::npos) << exported;
  EXPECT_NE(exported.find("malformed events 1 skipped (1 undecodable message: ROBOT_STATE 1)"),
            std::string::npos)
      << exported;
  std::string plotted;
  EXPECT_EQ(run(kJoltLog + " plot " + base + " --out " + tmp.path() + "/plots", &plotted), 0)
      << plotted;
  EXPECT_NE(plotted.find("malformed events 1 skipped"), std::string::npos) << plotted;
  std::string report;
  EXPECT_EQ(run(kJoltLog + " report " + base, &report), 0) << report;
  EXPECT_NE(report.find("malformed       1 skipped"), std::string::npos) << report;

  PdController same(10.0);
  const ReplayResult replay = replayLog(resolveLogFiles(base), same, ReplayOptions{});
  EXPECT_TRUE(replay.passed());
  EXPECT_EQ(replay.states, kSteps);
  EXPECT_EQ(replay.health.undecodableMessages(), 1);
}

// Defect 8 (issue 22): the run report now counts braked steps, simulator overruns and controller
// deadline misses and gives a verdict against limits (report.realtime in the scenario file).
TEST(LogtoolReport, RealtimeSectionCountsBrakedStepsOverrunsAndDeadlineMisses) {
  TempDir tmp;
  const std::string base = tmp.path() + "/rt";
  constexpr int kStates = 1000;
  {
    logger::EventLogWriter writer(base, 0);
    for (int k = 0; k < kStates; ++k) {
      jolt_msgs::robot_state_t state{};
      state.utime = 1000 * k;
      state.seq = k;
      state.num_joints = kJoints;
      state.q = state.qd = state.tau_measured = state.tau_commanded = {0.0, 0.0};
      state.command_state = (k >= 100 && k < 120) ? jolt_msgs::robot_state_t::COMMAND_BRAKING
                                                  : jolt_msgs::robot_state_t::COMMAND_OK;
      put(writer, "ROBOT_STATE", state, 1000 * k);
      jolt_msgs::control_status_t status{};
      status.state_seq = k;
      status.deadline_misses = k >= 500 ? 4 : 0;
      put(writer, "CONTROL_STATUS", status, 1000 * k + 100);
    }
    jolt_msgs::heartbeat_t beat{};
    beat.process = "sim";
    beat.state = jolt_msgs::heartbeat_t::STATE_READY;
    beat.status = "realtime: ok";
    beat.counters = {jolt_msgs::counter_t{"braking_no_valid_command", 20},
                     jolt_msgs::counter_t{"realtime_overruns", 3}};
    beat.num_counters = 2;
    put(writer, "HEARTBEAT", beat, 1000 * kStates);
    // A degraded controller says why; the report shows it (issue 15: "degraded" unexplained).
    jolt_msgs::heartbeat_t degraded{};
    degraded.process = "controller";
    degraded.state = jolt_msgs::heartbeat_t::STATE_DEGRADED;
    degraded.status = "phase lift timed out";
    put(writer, "HEARTBEAT", degraded, 1000 * kStates + 1);
    degraded.state = jolt_msgs::heartbeat_t::STATE_READY;
    degraded.status = "ok";
    put(writer, "HEARTBEAT", degraded, 1000 * kStates + 2);
  }
  std::ostringstream strict;
  Report::standard(Bounds{}).run(resolveLogFiles(base), strict);
  SCOPED_TRACE(strict.str());
  EXPECT_NE(strict.str().find("== Real time"), std::string::npos);
  EXPECT_NE(strict.str().find("last status \"ok\"\n    degraded: phase lift timed out\n"),
            std::string::npos);
  EXPECT_NE(strict.str().find("steps           1000"), std::string::npos);
  EXPECT_NE(strict.str().find("braked steps    20 (2.00%)"), std::string::npos);
  EXPECT_NE(strict.str().find("overruns        3 (0.30%)"), std::string::npos);
  EXPECT_NE(strict.str().find("deadline misses 4 of 1000 controller cycles (0.40%)"),
            std::string::npos);

  // The verdicts judge the counts: 1 % by default (braked 2 % FAILs), expect.realtime loosens.
  auto judged = [&](const std::string& yaml) {
    Report report = Report::standard(Bounds{});
    std::unique_ptr<VerdictSection> verdicts = makeVerdictSection(config::loadString(yaml));
    const VerdictSection* section = verdicts.get();
    report.add(std::move(verdicts));
    std::ostringstream out;
    report.run(resolveLogFiles(base), out);
    return std::make_pair(section->passed(), out.str());
  };
  const auto [strict_passed, strict_text] = judged("{}");
  EXPECT_FALSE(strict_passed);
  EXPECT_NE(
      strict_text.find("FAIL  braked steps                   20 of 1000 (2.00%)  [expected <= "
                       "1.00%]"),
      std::string::npos)
      << strict_text;
  // The simulator's heartbeat says realtime: wall-clock timing is judged too.
  EXPECT_NE(strict_text.find("PASS  overruns                       3 (0.30%)"), std::string::npos)
      << strict_text;
  EXPECT_NE(strict_text.find("PASS  deadline misses                4 of 1000 cycles (0.40%)"),
            std::string::npos)
      << strict_text;
  const auto [loose_passed, loose_text] = judged("expect: {realtime: {max_braked_percent: 5}}");
  EXPECT_TRUE(loose_passed) << loose_text;
  EXPECT_NE(loose_text.find("verdict: PASS"), std::string::npos) << loose_text;
  EXPECT_THROW(
      makeVerdictSection(config::loadString("expect: {realtime: {max_braked_percent: -1}}")),
      config::ConfigError);
}

// The verdicts of a scenario's expect: section over a synthetic run: a sequence reach -> lift
// -> done (lift timed out once), final task errors, truth bound flags, fallbacks. Each check
// prints its measured value, and a wrong expectation FAILs it.
TEST(LogtoolVerdicts, JudgePhasesFinalErrorsBoundsAndFallbacksWithTheMeasuredValues) {
  TempDir tmp;
  const std::string base = tmp.path() + "/verdicts";
  {
    logger::EventLogWriter writer(base, 0);
    for (int k = 0; k < 300; ++k) {
      const int64_t utime = 1000 * k;
      jolt_msgs::control_status_t status{};
      status.utime = utime;
      status.state_seq = k;
      status.phase = k < 10 ? "idle" : k < 100 ? "reach" : k < 200 ? "lift" : "done";
      status.phase_timeouts = k >= 200 ? 1 : 0;  // lift ended on its timeout
      status.fallback_active = k == 50 || k == 51;
      status.task_names = {"ee_pose.position_m", "ee_pose.orientation_deg"};
      status.task_errors = {k == 299 ? 0.0015 : 0.1, 0.5};
      status.num_tasks = 2;
      put(writer, "CONTROL_STATUS", status, utime + 100);
      jolt_msgs::sim_truth_t truth{};
      truth.utime = utime;
      truth.seq = k;
      truth.num_joints = kJoints;
      truth.tau_actuator = truth.tau_contact = truth.tau_external = {0.0, 0.0};
      truth.velocity_bound_exceeded = {k == 120, 0};
      truth.torque_bound_exceeded = {0, k >= 130 && k < 133};
      truth.position_bound_exceeded = {0, 0};
      // Robot impacts end at k = 140 (joint 2 carried beyond its bound) and k = 160 (within).
      truth.carried_torque_exceeded = {0, k == 140};
      truth.carried_peak_exceeded = {0, 0};
      if (k == 140 || k == 160) {
        jolt_msgs::impact_record_t impact{};
        impact.body1 = "panda_hand";
        impact.body2 = "box";
        impact.num_carried = kJoints;
        impact.carried_torque_average = {0.0, k == 140 ? 100.0 : 1.0};
        impact.carried_torque_peak = {0.0, k == 140 ? 150.0 : 2.0};
        truth.impacts.push_back(impact);
        truth.num_impacts = 1;
      }
      put(writer, "SIM_TRUTH", truth, utime + 200);
    }
  }
  auto judge = [&](const std::string& expect) {
    std::unique_ptr<VerdictSection> section =
        makeVerdictSection(config::loadString("expect: " + expect));
    Report report;
    VerdictSection* verdicts = section.get();
    report.add(std::move(section));
    std::ostringstream out;
    report.run(resolveLogFiles(base), out);
    return std::make_pair(verdicts->passed(), out.str());
  };
  auto line = [](const char* outcome, const char* check) {
    char text[64];
    std::snprintf(text, sizeof(text), "  %-4s  %-30s ", outcome, check);
    return std::string(text);
  };
  const auto [pass, pass_text] = judge(
      "{phases: [reach, lift], max_phase_timeouts: 1, final_errors: [{error: "
      "ee_pose.position_m, max: 0.002}], bounds: {requested: 3, carried: 1, motion: 1}, "
      "max_fallbacks: 2}");
  EXPECT_TRUE(pass) << pass_text;
  EXPECT_NE(
      pass_text.find(line("PASS", "phases") + "reach @0.01 s -> lift @0.10 s -> done @0.20 s"),
      std::string::npos)
      << pass_text;
  EXPECT_NE(pass_text.find(line("PASS", "phase timeouts") + "1 (lift)"), std::string::npos)
      << pass_text;
  EXPECT_NE(pass_text.find(line("PASS", "final ee_pose.position_m") + "0.0015 (t = 0.299 s)"),
            std::string::npos)
      << pass_text;
  EXPECT_NE(pass_text.find(line("PASS", "bounds requested") +
                           "3 of 300 SIM_TRUTH samples, first at t = 0.130 s"),
            std::string::npos)
      << pass_text;
  // Carried: robot impacts whose carried load exceeded the bound (SIM_TRUTH carried flags, one
  // definition with the report's "torque violations"); motion: |qd| or q beyond the bounds.
  EXPECT_NE(
      pass_text.find(line("PASS", "bounds carried") + "1 of 2 robot impacts, first at t = 0.140 s"),
      std::string::npos)
      << pass_text;
  EXPECT_NE(pass_text.find(line("PASS", "bounds motion") +
                           "1 of 300 SIM_TRUTH samples, first at t = 0.120 s"),
            std::string::npos)
      << pass_text;
  EXPECT_NE(
      pass_text.find(line("PASS", "fallbacks") + "2 QP fallback cycles, first at t = 0.050 s"),
      std::string::npos)
      << pass_text;
  EXPECT_NE(pass_text.find("verdict: PASS"), std::string::npos) << pass_text;

  const auto [fail, fail_text] = judge(
      "{phases: [reach, place], final_errors: [{error: ee_pose.orientation_deg, max: 0.1}, "
      "{error: nosuch, max: 1}], bounds: {requested: 0, carried: 0, motion: 0}, max_fallbacks: "
      "0}");
  EXPECT_FALSE(fail) << fail_text;
  EXPECT_NE(fail_text.find(line("FAIL", "phases") + "reach @0.01 s -> lift @0.10 s -> done "
                                                    "@0.20 s; never entered place"),
            std::string::npos)
      << fail_text;
  EXPECT_NE(fail_text.find(line("FAIL", "phase timeouts") + "1 (lift)  [expected <= 0]"),
            std::string::npos)
      << fail_text;
  EXPECT_NE(fail_text.find(line("FAIL", "final ee_pose.orientation_deg") + "0.5"),
            std::string::npos)
      << fail_text;
  EXPECT_NE(fail_text.find(line("FAIL", "final nosuch") + "no such task error"), std::string::npos)
      << fail_text;
  EXPECT_NE(fail_text.find(line("FAIL", "bounds requested") + "3 of 300"), std::string::npos)
      << fail_text;
  EXPECT_NE(fail_text.find(line("FAIL", "bounds carried") + "1 of 2 robot impacts"),
            std::string::npos)
      << fail_text;
  EXPECT_NE(fail_text.find(line("FAIL", "bounds motion") + "1 of 300"), std::string::npos)
      << fail_text;
  EXPECT_NE(fail_text.find(line("FAIL", "fallbacks") + "2 QP"), std::string::npos) << fail_text;
  EXPECT_NE(fail_text.find("verdict: FAIL (8 of 8 checks failed"), std::string::npos) << fail_text;

  // A bad expect: names the key.
  try {
    makeVerdictSection(config::loadString("expect: {phases: [reach], max_fallback: 0}"));
    ADD_FAILURE() << "an unknown key was accepted";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("max_fallback"), std::string::npos) << error.what();
  }
}

// Regression (found by test_fuzz_campaign): a CONTROL_STATUS carrying phase_timeouts near
// INT32_MAX made the verdicts name one timed-out phase per count (jolt-log report: bad_alloc
// after minutes). The count is taken, the names are capped.
TEST(LogtoolVerdicts, HugePhaseTimeoutCountIsCountedNotExpanded) {
  TempDir tmp;
  const std::string base = tmp.path() + "/huge";
  {
    logger::EventLogWriter writer(base, 0);
    for (int k = 0; k < 3; ++k) {
      jolt_msgs::control_status_t status{};
      status.utime = 1000 * k;
      status.phase = k == 0 ? "reach" : "done";
      status.phase_timeouts = k == 0 ? 0 : std::numeric_limits<int32_t>::max();
      put(writer, "CONTROL_STATUS", status, 1000 * k);
    }
  }
  std::unique_ptr<VerdictSection> section =
      makeVerdictSection(config::loadString("expect: {phases: [reach]}"));
  VerdictSection* verdicts = section.get();
  Report report;
  report.add(std::move(section));
  std::ostringstream out;
  report.run(resolveLogFiles(base), out);
  EXPECT_FALSE(verdicts->passed());
  EXPECT_NE(out.str().find("2147483647 (reach, reach"), std::string::npos) << out.str();
  EXPECT_LT(out.str().size(), 4096u) << out.str();
}

TEST_F(LogtoolTest, ReportShowsPeaksViolationsLatencyHeartbeatsAndRestarts) {
  Bounds bounds;
  bounds.qd_max = {1.0, 1.0};
  bounds.tau_max = {6.0, 8.0};
  std::ostringstream out;
  Report::standard(bounds).run(files_, out);
  const std::string report = out.str();
  SCOPED_TRACE(report);
  EXPECT_NE(report.find("ROBOT_STATE              robot_state_t"), std::string::npos);
  // Issue 15: sim time (ROBOT_STATE stamps) and wall time (log stamps) are told apart.
  EXPECT_NE(report.find("  sim time        0.199 s (ROBOT_STATE stamps)"), std::string::npos);
  EXPECT_NE(report.find("  wall time       "), std::string::npos);
  EXPECT_NE(report.find("1000.0"), std::string::npos) << "1 kHz rate";
  EXPECT_NE(report.find("150.0%"), std::string::npos) << "joint 1 peak qd / bound";
  EXPECT_NE(report.find("50.0%"), std::string::npos) << "tau 3 of 6 and 4 of 8";
  EXPECT_NE(report.find("samples with a bound exceeded: 11 of 200"), std::string::npos);
  // Requested and carried torque violations are counted apart (issue 21).
  EXPECT_NE(report.find("torque violations: requested 0 samples, carried 1 impacts"),
            std::string::npos);
  EXPECT_NE(report.find("carried impacts per joint:  0 1"), std::string::npos);
  EXPECT_NE(report.find("velocity samples per joint: 10 0"), std::string::npos);
  EXPECT_NE(report.find("latency mean 0.000, max 0; histogram: 0:200"), std::string::npos);
  EXPECT_NE(report.find("states never answered 0"), std::string::npos);
  EXPECT_NE(report.find("hand/box"), std::string::npos);
  EXPECT_NE(report.find("-0.3000"), std::string::npos);
  EXPECT_NE(report.find("phases: approach -> contact"), std::string::npos);
  EXPECT_NE(report.find("sim: 1 heartbeats, states {ready}"), std::string::npos);
  EXPECT_NE(report.find("overruns=2"), std::string::npos);
  EXPECT_NE(report.find("localhost/controller"), std::string::npos);
  EXPECT_NE(report.find("       1       -11"), std::string::npos) << "restarts and exit code";
}

TEST_F(LogtoolTest, ScenarioSectionsPlugIn) {
  class CountStates : public ReportSection {
   public:
    std::string title() const override { return "Scenario: states"; }
    void consume(const Event&, const std::string& type) override {
      count_ += type == "robot_state_t";
    }
    void print(std::ostream& out) const override { out << "  counted " << count_ << "\n"; }

   private:
    int count_ = 0;
  };
  registerReportSection("count_states",
                        [](const Bounds&) { return std::make_unique<CountStates>(); });
  Report report = Report::standard(Bounds{});
  report.add(makeReportSection("count_states", Bounds{}));
  std::ostringstream out;
  report.run(files_, out);
  EXPECT_NE(out.str().find("== Scenario: states\n  counted 200"), std::string::npos) << out.str();
  EXPECT_THROW(makeReportSection("nosuch", Bounds{}), std::invalid_argument);
}

TEST_F(LogtoolTest, ExportsFlattenedCsv) {
  const std::string csv = tmp_.path() + "/state.csv";
  EXPECT_EQ(exportCsv(files_, "ROBOT_STATE", csv), kSteps);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "log_utime,phase,utime,seq,q_0,q_1,qd_0,qd_1,tau_measured_0,tau_measured_1,"
            "tau_commanded_0,tau_commanded_1,command_state,session_id,num_ft_sensors");
  std::string first;
  std::getline(in, first);
  // The first state comes before the first CONTROL_STATUS: no phase yet.
  EXPECT_EQ(first, "1000000,,1000000,0,0,0.20000000000000001,0.5,-0.25,1,2,3,-4,0,0,0");
  // Then each row carries the phase of the last status (approach until k = 150, contact after).
  std::vector<std::string> rows;
  for (std::string row; std::getline(in, row);) rows.push_back(row);
  ASSERT_EQ(rows.size(), static_cast<size_t>(kSteps - 1));
  EXPECT_EQ(rows[0].rfind("1001000,approach,1001000,1,", 0), 0u) << rows[0];
  EXPECT_EQ(rows.back().rfind("1199000,contact,1199000,199,", 0), 0u) << rows.back();

  const std::string truth_csv = tmp_.path() + "/truth.csv";
  EXPECT_EQ(exportCsv(files_, "SIM_TRUTH", truth_csv), kSteps);
  std::ifstream truth(truth_csv);
  std::getline(truth, header);
  EXPECT_NE(header.find("velocity_bound_exceeded_0"), std::string::npos) << header;
  EXPECT_NE(header.find("impact_normal_velocity_before"), std::string::npos) << header;
  EXPECT_EQ(exportCsv(files_, "CONTROL_STATUS", tmp_.path() + "/status.csv"), kSteps);
  EXPECT_EQ(exportCsv(files_, "ROBOT_COMMAND", tmp_.path() + "/command.csv"), kSteps);
  EXPECT_EQ(exportCsv(files_, "HEARTBEAT", tmp_.path() + "/hb.csv"), 1);

  try {
    exportCsv(files_, "NO_SUCH", tmp_.path() + "/x.csv");
    FAIL() << "no error for a missing channel";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("NO_SUCH"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("ROBOT_STATE"), std::string::npos) << error.what();
  }
}

TEST_F(LogtoolTest, DrawsPngPlots) {
  Bounds bounds;
  bounds.qd_max = {1.0, 1.0};
  const std::vector<std::string> pngs = drawPlots(files_, bounds, tmp_.path() + "/plots");
  ASSERT_EQ(pngs.size(), 4u);
  for (const std::string& png : pngs) {
    std::ifstream in(png, std::ios::binary);
    char magic[4] = {};
    in.read(magic, 4);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << png;
    EXPECT_GT(std::filesystem::file_size(png), 5000u) << png;
  }
  // Phase entries are marked on every time plot, the bounds drawn thick and solid red.
  std::ifstream script(tmp_.path() + "/plots/joint_velocity.gp");
  const std::string gp((std::istreambuf_iterator<char>(script)), std::istreambuf_iterator<char>());
  EXPECT_NE(gp.find("set label 'approach' at 0,"), std::string::npos) << gp;
  EXPECT_NE(gp.find("set label 'contact' at 0.15"), std::string::npos) << gp;
  EXPECT_NE(gp.find("1 with lines lw 3 lc rgb '#e00000'"), std::string::npos) << gp;
  // No scenario config: no clearance plot (its obstacles come from the controller's config).
  EXPECT_FALSE(std::filesystem::exists(tmp_.path() + "/plots/clearance.png"));
}

TEST_F(LogtoolTest, ReplayPassesOnTheSameControllerAndFailsOnAChangedGain) {
  PdController same(10.0);
  const ReplayResult pass = replayLog(files_, same, ReplayOptions{});
  EXPECT_TRUE(pass.passed());
  EXPECT_EQ(pass.compared, kSteps);
  EXPECT_EQ(pass.max_abs_difference, 0.0);

  PdController changed(11.0);
  const ReplayResult fail = replayLog(files_, changed, ReplayOptions{});
  EXPECT_FALSE(fail.passed());
  EXPECT_GT(fail.mismatches, 0);
  EXPECT_NE(fail.worst_field.find("tau_feedforward"), std::string::npos);
  EXPECT_FALSE(fail.reports.empty());
}

TEST_F(LogtoolTest, ReplayThroughAControllerProcessOnLcm) {
  // A controller on the bus (here a thread; jolt-controller in the real check) answers each
  // replayed state with its command, as in lock-step.
  std::atomic<bool> running{true};
  std::atomic<bool> subscribed{false};
  std::thread controller_thread([&] {
    lcmio::Bus bus;
    PdController pd(10.0);
    bus.subscribe<jolt_msgs::robot_state_t>(
        "REPLAY_STATE", [&](const jolt_msgs::robot_state_t& state, const lcmio::ReceiveInfo&) {
          bus.publish("REPLAY_COMMAND", *pd.step(state));
        });
    subscribed = true;
    while (running) bus.handleOnce(std::chrono::milliseconds(10));
  });
  while (!subscribed) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  lcmio::Bus bus;
  LcmReplayController remote(bus, "REPLAY_STATE", "REPLAY_COMMAND", std::chrono::milliseconds(500));
  const ReplayResult result = replayLog(files_, remote, ReplayOptions{});
  running = false;
  controller_thread.join();
  EXPECT_TRUE(result.passed()) << result.compared << " compared, " << result.not_replayed
                               << " not replayed";
}

// A controller that also reads planner targets answers a replay the way it answered the run
// only when those are re-sent between the states in log order (ReplayOptions::input_channels).
TEST(LogtoolReplay, ReSendsTheControllersOtherInputsInLogOrder) {
  TempDir tmp;
  const std::string base = tmp.path() + "/inputs";
  constexpr int kStates = 60, kTargetAt = 30;
  constexpr double kKp = 10.0;
  // The controller: PD plus a torque offset from the last TASK_TARGETS position[0].
  auto answer = [](const jolt_msgs::robot_state_t& state, double offset) {
    jolt_msgs::robot_command_t command = *PdController(kKp).step(state);
    for (double& tau : command.tau_feedforward) tau += offset;
    return command;
  };
  {
    logger::EventLogWriter writer(base, 0);
    double offset = 0.0;
    for (int k = 0; k < kStates; ++k) {
      jolt_msgs::robot_state_t state{};
      state.utime = 1000 * k;
      state.seq = k;
      state.num_joints = kJoints;
      state.q = {0.01 * k, 0.0};
      state.qd = state.tau_measured = state.tau_commanded = {0.0, 0.0};
      put(writer, "INPUTS_STATE", state, 1000 * k);
      put(writer, "INPUTS_COMMAND", answer(state, offset), 1000 * k + 100);
      if (k == kTargetAt) {
        jolt_msgs::task_targets_t targets{};
        jolt_msgs::task_target_t target{};
        target.task = "offset";
        target.position = {0.5};
        target.num_position = 1;
        targets.targets = {target};
        targets.num_targets = 1;
        put(writer, "INPUTS_TARGETS", targets, 1000 * k + 200);
        offset = 0.5;
      }
    }
  }
  std::atomic<bool> running{true};
  std::atomic<bool> subscribed{false};
  std::thread controller_thread([&] {
    lcmio::Bus bus;
    double offset = 0.0;
    bus.subscribe<jolt_msgs::task_targets_t>(
        "INPUTS_TARGETS", [&](const jolt_msgs::task_targets_t& targets, const lcmio::ReceiveInfo&) {
          offset = targets.targets.at(0).position.at(0);
        });
    bus.subscribe<jolt_msgs::robot_state_t>(
        "INPUTS_STATE", [&](const jolt_msgs::robot_state_t& state, const lcmio::ReceiveInfo&) {
          bus.publish("INPUTS_COMMAND", answer(state, offset));
        });
    subscribed = true;
    while (running) bus.handleOnce(std::chrono::milliseconds(10));
  });
  while (!subscribed) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ReplayOptions options;
  options.state_channel = "INPUTS_STATE";
  options.command_channel = "INPUTS_COMMAND";
  ReplayResult without, with;
  {
    // Without the targets the controller keeps offset 0: every state after the target differs.
    lcmio::Bus bus;
    LcmReplayController remote(bus, "INPUTS_STATE", "INPUTS_COMMAND",
                               std::chrono::milliseconds(1000));
    without = replayLog(resolveLogFiles(base), remote, options);
  }
  {
    lcmio::Bus bus;
    LcmReplayController remote(bus, "INPUTS_STATE", "INPUTS_COMMAND",
                               std::chrono::milliseconds(1000));
    options.input_channels = {"INPUTS_TARGETS"};
    with = replayLog(resolveLogFiles(base), remote, options);
  }
  running = false;
  controller_thread.join();
  EXPECT_FALSE(without.passed());
  EXPECT_EQ(without.mismatches, kStates - kTargetAt - 1);
  EXPECT_EQ(without.inputs, 0);
  EXPECT_TRUE(with.passed()) << with.mismatches << " mismatches";
  EXPECT_EQ(with.compared, kStates);
  EXPECT_EQ(with.inputs, 1);
}

// Issue 15: `replay --lcm` without a controller on the bus used to wait out every state (1 s
// each: hours for a log); now the first unanswered state ends it with one line saying so.
TEST_F(LogtoolTest, ReplayWithoutAControllerSaysNoneAnswers) {
  lcmio::Bus bus;
  LcmReplayController nobody(bus, "REPLAY_STATE_NOBODY", "REPLAY_COMMAND_NOBODY",
                             std::chrono::milliseconds(100));
  const auto start = std::chrono::steady_clock::now();
  try {
    replayLog(files_, nobody, ReplayOptions{});
    ADD_FAILURE() << "replay without a controller did not say so";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what())
                  .find("no controller answers: nothing on "
                        "REPLAY_COMMAND_NOBODY within 100 ms"),
              std::string::npos)
        << error.what();
  }
  // One timeout, not one per logged state (200 here).
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST_F(LogtoolTest, CommandLineToolAndTruncatedLogs) {
  // A crash while writing leaves half an event: readers stop at the last whole one.
  {
    std::ofstream tail(files_.front(), std::ios::app | std::ios::binary);
    const char partial[] = "\xED\xA1\xDA\x01\x00\x00";
    tail.write(partial, sizeof(partial) - 1);
  }
  auto run = [](const std::string& command, std::string* output) {
    std::FILE* pipe = popen((command + " 2>&1").c_str(), "r");
    char buffer[4096];
    size_t n = 0;
    while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) output->append(buffer, n);
    const int status = pclose(pipe);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  std::string list;
  EXPECT_EQ(run(kJoltLog + " list " + base_, &list), 0) << list;
  EXPECT_NE(list.find("ROBOT_STATE"), std::string::npos) << list;
  EXPECT_NE(list.find("200"), std::string::npos) << list;
  std::string report;
  EXPECT_EQ(run(kJoltLog + " report " + base_ + " --qd-max 1,1", &report), 0) << report;
  EXPECT_NE(report.find("150.0%"), std::string::npos) << report;
  std::string bad;
  EXPECT_EQ(run(kJoltLog + " report " + base_ + " --qd-max 1,x", &bad), 78) << bad;
  EXPECT_NE(bad.find("'x'"), std::string::npos) << bad;
  std::string missing;
  EXPECT_EQ(run(kJoltLog + " list " + tmp_.path() + "/nothing", &missing), 1) << missing;
  EXPECT_NE(missing.find("nothing"), std::string::npos) << missing;
}

// Reads a CSV written by export (RFC 4180 quotes) into rows of cells.
std::vector<std::vector<std::string>> readCsv(const std::string& path) {
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::vector<std::string>> rows(1);
  std::string cell;
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(cell);
      cell.clear();
    } else if (c == '\n') {
      rows.back().push_back(cell);
      cell.clear();
      rows.emplace_back();
    } else {
      cell += c;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

// The cell of `column` (by header name) in data row `row` (0 = the first after the header).
std::string csvCell(const std::vector<std::vector<std::string>>& rows, size_t row,
                    const std::string& column) {
  const auto& header = rows.at(0);
  const auto it = std::find(header.begin(), header.end(), column);
  if (it == header.end()) return "<no column " + column + ">";
  const auto& cells = rows.at(row + 1);
  const size_t index = static_cast<size_t>(it - header.begin());
  return index < cells.size() ? cells[index] : "<short row>";
}

// One message of every other type, each on a channel of its own.
void writeOtherTypes(logger::EventLogWriter& writer) {
  jolt_msgs::procman_output_t output{};
  output.utime = 5;
  output.host = "localhost";
  output.process = "sim";
  output.stream = jolt_msgs::procman_output_t::STREAM_STDERR;
  output.text = "jolt-sim: step 3, \"late\"\n";
  put(writer, "PROCMAN_OUTPUT", output, 2'000'000);
  jolt_msgs::procman_orders_t orders{};
  orders.utime = 6;
  orders.order = jolt_msgs::procman_orders_t::ORDER_RESTART;
  orders.process = "controller";
  orders.auth.session = 77;
  orders.auth.counter = 3;
  put(writer, "PROCMAN_ORDERS", orders, 2'000'001);
  jolt_msgs::impact_event_t impact{};
  impact.utime = 7;
  impact.contact = "pad_box";
  impact.residual_norm = 9.5;
  impact.num_joints = kJoints;
  impact.residual = {1.0, -2.0};
  impact.predicted_velocity_jump = {0.1, 0.2};
  put(writer, "IMPACT_EVENT", impact, 2'000'002);
  jolt_msgs::object_pose_t pose{};
  pose.utime = 8;
  pose.object_name = "box";
  pose.camera_name = "cam_front";
  pose.position[0] = 0.5;
  pose.orientation[0] = 1.0;
  pose.num_tags = 2;
  pose.status = jolt_msgs::object_pose_t::STATUS_OK;
  pose.status_message = "ok";
  put(writer, "OBJECT_POSE", pose, 2'000'003);
  jolt_msgs::planner_status_t planner{};
  planner.utime = 9;
  planner.planner = "mpc_governor";
  planner.status = jolt_msgs::planner_status_t::STATUS_INFEASIBLE;
  planner.message = "slack 0.2";
  planner.horizon = 20;
  put(writer, "PLANNER_STATUS", planner, 2'000'004);
  jolt_msgs::sim_control_t control{};
  control.utime = 10;
  control.command = jolt_msgs::sim_control_t::COMMAND_SET_OBJECT_POSE;
  control.object_name = "box";
  control.position[2] = 0.25;
  control.body_name = "panda_link7";
  control.duration = 0.5;
  put(writer, "SIM_CONTROL", control, 2'000'005);
  jolt_msgs::task_targets_t targets{};
  targets.utime = 11;
  targets.source = "mpc_governor";
  jolt_msgs::task_target_t target{};
  target.task = "ee_pose";
  target.position = {0.4, 0.0, 0.3};
  target.num_position = 3;
  target.velocity = target.acceleration = {0.0, 0.0, 0.0};
  target.num_velocity = 3;
  targets.targets = {target};
  targets.num_targets = 1;
  put(writer, "TASK_TARGETS", targets, 2'000'006);
}

// Issue 15: export covered 6 of the 14 message types. Every type now flattens (the list is the
// one typeName() recognises), names and messages included as text, quoted where needed.
TEST_F(LogtoolTest, ExportsEveryMessageType) {
  const std::string base = tmp_.path() + "/every";
  {
    logger::EventLogWriter writer(base, 0);
    writeOtherTypes(writer);
  }
  std::vector<std::string> files = files_;
  files.push_back(resolveLogFiles(base).front());
  struct Expect {
    std::string channel, column, value;
  };
  const std::vector<Expect> expected = {
      {"PROCMAN_OUTPUT", "text", "jolt-sim: step 3, \"late\"\n"},
      {"PROCMAN_OUTPUT", "stream", "1"},
      {"PROCMAN_ORDERS", "process", "controller"},
      {"PROCMAN_ORDERS", "auth_counter", "3"},
      {"IMPACT_EVENT", "contact", "pad_box"},
      {"IMPACT_EVENT", "residual_1", "-2"},
      {"OBJECT_POSE", "object_name", "box"},
      {"OBJECT_POSE", "position_0", "0.5"},
      {"OBJECT_POSE", "num_tags", "2"},
      {"PLANNER_STATUS", "message", "slack 0.2"},
      {"PLANNER_STATUS", "horizon", "20"},
      {"SIM_CONTROL", "position_2", "0.25"},
      {"SIM_CONTROL", "body_name", "panda_link7"},
      {"SIM_CONTROL", "duration", "0.5"},
      {"TASK_TARGETS", "target_ee_pose_position_0", "0.40000000000000002"},
      {"TASK_TARGETS", "source", "mpc_governor"},
      {"HEARTBEAT", "status", "stepping"},
      {"PROCMAN_STATUS", "controller_restarts", "1"},
      {"CONTROL_STATUS", "task_error_posture", "0.10000000000000001"},
      {"SIM_TRUTH", "reflex_joint", "0"},
  };
  for (const Expect& e : expected) {
    const std::string csv = tmp_.path() + "/" + e.channel + ".csv";
    ASSERT_GE(exportCsv(files, e.channel, csv), 1) << e.channel;
    EXPECT_EQ(csvCell(readCsv(csv), 0, e.column), e.value) << e.channel << " " << e.column;
  }
  // The SIM_TRUTH row of k = 150 carries its impact; the others leave the cells empty.
  const auto truth = readCsv(tmp_.path() + "/SIM_TRUTH.csv");
  EXPECT_EQ(csvCell(truth, 150, "impact_body2"), "box");
  EXPECT_EQ(csvCell(truth, 150, "impact_peak_force"), "40");
  EXPECT_EQ(csvCell(truth, 150, "tau_external_1"), "2.5");
  EXPECT_EQ(csvCell(truth, 150, "wrench_0_body"), "link2");
  EXPECT_EQ(csvCell(truth, 150, "wrench_0_force_1"), "10");
  EXPECT_EQ(csvCell(truth, 150, "wrench_0_steps_left"), "4");
  EXPECT_EQ(csvCell(truth, 149, "impact_peak_force"), "");
  // Every recognised type has a flattener.
  const std::vector<std::string> types = flattenableTypes();
  EXPECT_EQ(types.size(), 14u);
  for (const char* type :
       {"procman_output_t", "procman_orders_t", "impact_event_t", "object_pose_t",
        "planner_status_t", "sim_control_t", "task_targets_t", "camera_image_t"}) {
    EXPECT_NE(std::find(types.begin(), types.end(), type), types.end()) << type;
  }
}

// The columns are the union over the channel's messages: a process that appears in a later
// PROCMAN_STATUS gets its columns (the first message no longer fixes the header).
TEST(LogtoolExport, ColumnsAreTheUnionOverTheChannel) {
  TempDir tmp;
  const std::string base = tmp.path() + "/procman";
  {
    logger::EventLogWriter writer(base, 0);
    for (const std::vector<std::string>& names :
         {std::vector<std::string>{"sim"}, std::vector<std::string>{"sim", "vision"}}) {
      jolt_msgs::procman_status_t status{};
      for (const std::string& name : names) {
        jolt_msgs::procman_process_t process{};
        process.name = name;
        process.restarts = static_cast<int32_t>(name.size());
        status.processes.push_back(process);
      }
      status.num_processes = static_cast<int32_t>(status.processes.size());
      put(writer, "PROCMAN_STATUS", status, 1000 * static_cast<int64_t>(names.size()));
    }
  }
  const std::string csv = tmp.path() + "/procman.csv";
  ASSERT_EQ(exportCsv(resolveLogFiles(base), "PROCMAN_STATUS", csv), 2);
  const auto rows = readCsv(csv);
  EXPECT_EQ(csvCell(rows, 0, "vision_restarts"), "");
  EXPECT_EQ(csvCell(rows, 1, "vision_restarts"), "6");
  EXPECT_EQ(csvCell(rows, 1, "sim_restarts"), "3");
}

jolt_msgs::camera_image_t cameraImage(int64_t seq, int8_t format, int width, int height) {
  jolt_msgs::camera_image_t image{};
  image.utime = 1000 * seq;
  image.seq = seq;
  image.camera_name = "cam_front";
  image.width = width;
  image.height = height;
  const int channels = format == jolt_msgs::camera_image_t::FORMAT_RGB8 ? 3 : 1;
  image.row_stride = width * channels + 2;  // padded rows: the stride must be honoured
  image.pixel_format = format;
  image.fx = image.fy = 100.0;
  image.camera_orientation[0] = 1.0;
  image.size = image.row_stride * height;
  image.data.resize(static_cast<size_t>(image.size));
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width * channels; ++c) {
      image.data[static_cast<size_t>(r * image.row_stride + c)] =
          static_cast<uint8_t>(seq * 50 + r * 16 + c);
    }
  }
  return image;
}

// Issue 15: camera images export as PNG frames (one per message, named by index and log_utime)
// with a CSV index; the PNGs decode back to the logged pixels (RGB order, row stride honoured).
TEST(LogtoolExport, CameraImagesExportAsPngFramesWithAnIndex) {
  TempDir tmp;
  const std::string base = tmp.path() + "/camera";
  constexpr int kWidth = 5, kHeight = 4;
  std::vector<jolt_msgs::camera_image_t> images = {
      cameraImage(0, jolt_msgs::camera_image_t::FORMAT_RGB8, kWidth, kHeight),
      cameraImage(1, jolt_msgs::camera_image_t::FORMAT_RGB8, kWidth, kHeight),
      cameraImage(2, jolt_msgs::camera_image_t::FORMAT_GRAY8, kWidth, kHeight)};
  // A fourth whose rows are wider than its stride: its metadata row, no PNG.
  jolt_msgs::camera_image_t bad = cameraImage(3, jolt_msgs::camera_image_t::FORMAT_RGB8, 5, 4);
  bad.width = 50;
  {
    logger::EventLogWriter writer(base, 0);
    for (size_t i = 0; i < images.size(); ++i) {
      put(writer, "CAMERA_FRONT", images[i], 7'000'000 + 33'000 * static_cast<int64_t>(i));
    }
    put(writer, "CAMERA_FRONT", bad, 7'099'000);
  }
  const std::string out = tmp.path() + "/frames";
  const ExportResult result = exportChannel(resolveLogFiles(base), "CAMERA_FRONT", out);
  EXPECT_EQ(result.type, "camera_image_t");
  EXPECT_EQ(result.rows, 4);
  EXPECT_EQ(result.frames, 3);
  EXPECT_EQ(result.bad_frames, 1);
  const auto rows = readCsv(out + "/frames.csv");
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(csvCell(rows, 0, "file"), "frame_000000_7000000.png");
  EXPECT_EQ(csvCell(rows, 2, "file"), "frame_000002_7066000.png");
  EXPECT_EQ(csvCell(rows, 3, "file"), "");
  EXPECT_EQ(csvCell(rows, 3, "width"), "50");
  EXPECT_EQ(csvCell(rows, 1, "camera_name"), "cam_front");
  EXPECT_EQ(csvCell(rows, 1, "seq"), "1");
  for (size_t i = 0; i < images.size(); ++i) {
    const jolt_msgs::camera_image_t& image = images[i];
    const cv::Mat png = cv::imread(out + "/" + csvCell(rows, i, "file"), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(png.empty()) << i;
    ASSERT_EQ(png.cols, kWidth);
    ASSERT_EQ(png.rows, kHeight);
    const bool rgb = image.pixel_format == jolt_msgs::camera_image_t::FORMAT_RGB8;
    ASSERT_EQ(png.channels(), rgb ? 3 : 1) << i;
    for (int r = 0; r < kHeight; ++r) {
      for (int c = 0; c < kWidth; ++c) {
        const uint8_t* logged =
            &image.data[static_cast<size_t>(r * image.row_stride + c * (rgb ? 3 : 1))];
        if (rgb) {
          const cv::Vec3b bgr = png.at<cv::Vec3b>(r, c);
          EXPECT_EQ(bgr[2], logged[0]);
          EXPECT_EQ(bgr[1], logged[1]);
          EXPECT_EQ(bgr[0], logged[2]);
        } else {
          EXPECT_EQ(png.at<uint8_t>(r, c), logged[0]);
        }
      }
    }
  }
  // A camera channel needs a folder: a CSV name is a usage error naming it.
  EXPECT_THROW(exportChannel(resolveLogFiles(base), "CAMERA_FRONT", tmp.path() + "/x.csv"),
               std::invalid_argument);
}

constexpr const char* kPandaScenario = "/configs/panda_reach.yaml";

// Issue 15: derived poses. The end-effector pose is the FK of the logged q with the run's robot
// model (the frame of the controller's pose targets by default); each vision estimate is set
// against the truth at its image time, with the position and angle errors.
TEST(LogtoolPoses, EndEffectorByFkAndEstimatesAgainstTruth) {
  TempDir tmp;
  const std::string base = tmp.path() + "/poses";
  const Eigen::VectorXd ready = test_assets::readyPosture();
  Eigen::VectorXd bent = ready;
  bent[0] = 0.4;
  bent[3] = -1.9;
  const double truth_position[3] = {0.5, 0.0, 0.1};
  {
    logger::EventLogWriter writer(base, 0);
    for (int k = 0; k < 3; ++k) {
      jolt_msgs::robot_state_t state{};
      state.utime = 1000 * k;
      state.seq = k;
      state.num_joints = 7;
      const Eigen::VectorXd& q = k == 2 ? bent : ready;
      state.q.assign(q.data(), q.data() + q.size());
      state.qd = state.tau_measured = state.tau_commanded = std::vector<double>(7, 0.0);
      put(writer, "ROBOT_STATE", state, 50'000 + 300 * k);
      if (k == 1) put(writer, "ROBOT_STATE", state, 50'000 + 300 * k + 1);  // lock-step re-send
      jolt_msgs::sim_truth_t truth{};
      truth.utime = 1000 * k;
      truth.seq = k;
      jolt_msgs::object_state_t box{};
      box.name = "box";
      std::copy(truth_position, truth_position + 3, box.position);
      box.position[0] += 0.001 * k;  // the box drifts 1 mm per step
      box.orientation[0] = 1.0;
      truth.objects = {box};
      truth.num_objects = 1;
      put(writer, "SIM_TRUTH", truth, 50'000 + 300 * k + 10);
      jolt_msgs::control_status_t status{};
      status.utime = 1000 * k;
      status.phase = "reach";
      jolt_msgs::pose_target_t target{};
      target.task = "ee_pose";
      target.frame = "panda_contact";
      target.orientation[0] = 1.0;
      status.pose_targets = {target};
      status.num_pose_targets = 1;
      put(writer, "CONTROL_STATUS", status, 50'000 + 300 * k + 20);
    }
    // The estimate of the image at t = 1 ms: 3 mm off in x, 4 mm in y, 2 degrees about z.
    jolt_msgs::object_pose_t seen{};
    seen.utime = 1000;
    seen.object_name = "box";
    seen.camera_name = "cam_front";
    seen.position[0] = truth_position[0] + 0.001 + 0.003;
    seen.position[1] = 0.004;
    seen.position[2] = truth_position[2];
    const Eigen::Quaterniond turned(
        Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
    seen.orientation[0] = turned.w();
    seen.orientation[1] = turned.x();
    seen.orientation[2] = turned.y();
    seen.orientation[3] = turned.z();
    seen.status = jolt_msgs::object_pose_t::STATUS_OK;
    put(writer, "OBJECT_POSE", seen, 50'900);
    // An image at 1.5 ms (between samples: the 1 ms truth), not seen.
    jolt_msgs::object_pose_t missed = seen;
    missed.utime = 1500;
    missed.status = jolt_msgs::object_pose_t::STATUS_NOT_SEEN;
    put(writer, "OBJECT_POSE", missed, 50'901);
  }
  const config::Node scenario = config::loadFile(std::string(JOLT_SOURCE_DIR) + kPandaScenario);
  const std::string out = tmp.path() + "/out";
  const PosesResult result = exportPoses(resolveLogFiles(base), scenario, out);
  EXPECT_EQ(result.frame, "panda_contact");
  EXPECT_EQ(result.states, 3);  // the re-sent state is one row
  EXPECT_EQ(result.estimates, 2);
  EXPECT_EQ(result.compared, 1);
  EXPECT_NEAR(result.max_position_error_m, 0.005, 1e-12);
  EXPECT_NEAR(result.max_angle_error_deg, 2.0, 1e-9);

  // The oracle: the Panda model's FK of the same q (the controller's model).
  const model::Model& panda = test_assets::panda();
  model::Data data(panda);
  const auto ee = readCsv(result.ee_csv);
  ASSERT_EQ(ee.size(), 4u);
  EXPECT_EQ(csvCell(ee, 0, "phase"), "");
  EXPECT_EQ(csvCell(ee, 1, "phase"), "reach");
  for (int row = 0; row < 3; ++row) {
    model::forwardKinematics(panda, data, row == 2 ? bent : ready);
    const Eigen::Isometry3d expected =
        model::framePose(panda, data, panda.frameId("panda_contact"));
    EXPECT_EQ(csvCell(ee, row, "seq"), std::to_string(row));
    EXPECT_NEAR(std::stod(csvCell(ee, row, "x")), expected.translation().x(), 1e-12);
    EXPECT_NEAR(std::stod(csvCell(ee, row, "y")), expected.translation().y(), 1e-12);
    EXPECT_NEAR(std::stod(csvCell(ee, row, "z")), expected.translation().z(), 1e-12);
    const Eigen::Quaterniond q(std::stod(csvCell(ee, row, "qw")), std::stod(csvCell(ee, row, "qx")),
                               std::stod(csvCell(ee, row, "qy")),
                               std::stod(csvCell(ee, row, "qz")));
    EXPECT_LT(q.angularDistance(Eigen::Quaterniond(expected.linear())), 1e-9);
  }
  EXPECT_GT(std::abs(std::stod(csvCell(ee, 2, "y")) - std::stod(csvCell(ee, 0, "y"))), 0.05)
      << "the bent posture moves the end effector";

  const auto objects = readCsv(result.objects_csv);
  ASSERT_EQ(objects.size(), 3u);
  EXPECT_EQ(csvCell(objects, 0, "object"), "box");
  EXPECT_EQ(csvCell(objects, 0, "phase"), "reach");
  EXPECT_EQ(csvCell(objects, 0, "truth_utime"), "1000");
  EXPECT_NEAR(std::stod(csvCell(objects, 0, "truth_x")), 0.501, 1e-12);
  EXPECT_NEAR(std::stod(csvCell(objects, 0, "position_error_m")), 0.005, 1e-12);
  EXPECT_NEAR(std::stod(csvCell(objects, 0, "angle_error_deg")), 2.0, 1e-9);
  // Not seen: no estimate and no error, the truth at or before 1.5 ms (the 1 ms sample).
  EXPECT_EQ(csvCell(objects, 1, "status"), "1");
  EXPECT_EQ(csvCell(objects, 1, "est_x"), "");
  EXPECT_EQ(csvCell(objects, 1, "truth_utime"), "1000");
  EXPECT_EQ(csvCell(objects, 1, "position_error_m"), "");

  // Another frame by name; an unknown one names the model's frames.
  EXPECT_EQ(exportPoses(resolveLogFiles(base), scenario, out, "panda_hand").frame, "panda_hand");
  try {
    exportPoses(resolveLogFiles(base), scenario, out, "nosuch");
    ADD_FAILURE() << "an unknown frame was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("panda_contact"), std::string::npos) << error.what();
  }
}

// A clock that only moves when the player sleeps: the schedule, exactly, without timing.
class FakePlayClock : public PlayClock {
 public:
  int64_t nowUs() override { return now_; }
  void sleepUntilUs(int64_t wake) override { now_ = std::max(now_, wake); }

 private:
  int64_t now_ = 1'000'000'000;
};

// Issue 15: lock-step logs carry wall-clock stamps (here the run stepped 3x faster than real
// time), so lcm-logplayer at speed 1.0 is not sim time. `play` paces by the sim time of
// ROBOT_STATE / SIM_TRUTH: state k goes out (k ms) / speed after the first, the events between
// states right after them, in log order; a sim time going back re-anchors.
TEST(LogtoolPlay, PacesEventsBySimTimeNotByLogStamps) {
  TempDir tmp;
  const std::string base = tmp.path() + "/lockstep";
  constexpr int kStates = 30;
  constexpr int64_t kWallStepUs = 333;  // the log stamps of a 3x faster-than-real-time run
  {
    logger::EventLogWriter writer(base, 0);
    jolt_msgs::heartbeat_t beat{};
    beat.process = "sim";
    put(writer, "HEARTBEAT", beat, 10);  // before any sim time: at once
    for (int k = 0; k < kStates; ++k) {
      // The simulator reset at k = 20: its clock starts again at 0.
      const int64_t sim_utime = 1000 * (k < 20 ? k : k - 20);
      jolt_msgs::robot_state_t state{};
      state.utime = sim_utime;
      state.seq = k;
      put(writer, "ROBOT_STATE", state, 100 + kWallStepUs * k);
      jolt_msgs::control_status_t status{};
      status.state_seq = k;
      put(writer, "CONTROL_STATUS", status, 100 + kWallStepUs * k + 50);
    }
  }
  for (const double speed : {1.0, 2.5}) {
    FakePlayClock clock;
    const int64_t start = clock.nowUs();
    std::vector<std::pair<std::string, int64_t>> sent;  // channel, wall time since start
    PlayOptions options;
    options.speed = speed;
    const PlayResult result = playLog(
        resolveLogFiles(base), options,
        [&](const Event& event) { sent.emplace_back(event.channel, clock.nowUs() - start); },
        clock);
    SCOPED_TRACE(speed);
    ASSERT_EQ(result.published, 1 + 2 * kStates);
    EXPECT_EQ(result.sim_restarts, 1);
    EXPECT_EQ(result.sim_span_us, 19'000 + 9'000);
    EXPECT_FALSE(result.paced_by_log_stamps);
    EXPECT_EQ(sent[0], std::make_pair(std::string("HEARTBEAT"), int64_t{0}));
    for (int k = 0; k < kStates; ++k) {
      // After the reset the anchor is the reset state's own publish time (state 19's).
      const double expected = k < 20 ? 1000.0 * k / speed : (19'000.0 + 1000.0 * (k - 20)) / speed;
      EXPECT_EQ(sent[1 + 2 * k].first, "ROBOT_STATE");
      EXPECT_EQ(sent[1 + 2 * k].second, std::llround(expected)) << k;
      EXPECT_EQ(sent[2 + 2 * k].first, "CONTROL_STATUS");
      EXPECT_EQ(sent[2 + 2 * k].second, sent[1 + 2 * k].second) << k;
    }
    EXPECT_EQ(result.wall_us, std::llround(28'000 / speed));
  }
  // Only the channels asked for; the pacing still follows every state.
  FakePlayClock clock;
  PlayOptions only_status;
  only_status.channels = {"CONTROL_STATUS"};
  int64_t published = 0;
  const PlayResult filtered = playLog(
      resolveLogFiles(base), only_status, [&](const Event&) { ++published; }, clock);
  EXPECT_EQ(published, kStates);
  EXPECT_EQ(filtered.wall_us, 28'000);
  EXPECT_THROW(playLog(
                   resolveLogFiles(base), PlayOptions{0.0, {}}, [](const Event&) {}, clock),
               std::invalid_argument);
}

int runCommand(const std::string& command, std::string* output) {
  std::FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) output->append(buffer, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// `jolt-log play` over real LCM (this binary runs in a private network namespace): every event
// arrives, byte for byte, in log order.
TEST_F(LogtoolTest, PlayRepublishesTheLogOnLcm) {
  const std::string url = "udpm://239.255.76.67:7671?ttl=0";
  // What arrives, raw; a deep queue and socket buffer so a descheduled listener loses nothing
  // (LCM's default queue of 30 per subscription drops at the 4 kHz of this log).
  constexpr int kQueue = 10'000;
  constexpr int kSocketBuffer = 4 << 20;
  std::atomic<bool> done{false};
  std::atomic<bool> subscribed{false};
  std::vector<std::pair<std::string, std::vector<uint8_t>>> received;
  std::thread listener([&] {
    lcmio::Bus bus(lcmio::withReceiveBuffer(url, kSocketBuffer));
    bus.subscribeRaw(
        "ROBOT_STATE|CONTROL_STATUS",
        [&](const void* data, int size, const lcmio::ReceiveInfo& info) {
          const auto* bytes = static_cast<const uint8_t*>(data);
          received.emplace_back(info.channel, std::vector<uint8_t>(bytes, bytes + size));
        },
        kQueue);
    subscribed = true;
    while (!done) bus.handleOnce(std::chrono::milliseconds(10));
    bus.handlePending();
  });
  while (!subscribed) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::string output;
  // 0.199 s of sim time at speed 1.
  EXPECT_EQ(runCommand(kJoltLog + " play " + base_ + " --lcm-url '" + url + "'", &output), 0)
      << output;
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  done = true;
  listener.join();
  EXPECT_NE(output.find("played 802 events, sim time 0.199 s"), std::string::npos) << output;
  std::vector<std::pair<std::string, std::vector<uint8_t>>> logged;
  forEachEvent(files_, [&](const Event& event) {
    if (event.channel != "ROBOT_STATE" && event.channel != "CONTROL_STATUS") return;
    const auto* bytes = static_cast<const uint8_t*>(event.data);
    logged.emplace_back(event.channel, std::vector<uint8_t>(bytes, bytes + event.size));
  });
  ASSERT_EQ(logged.size(), static_cast<size_t>(2 * kSteps));
  ASSERT_EQ(received.size(), logged.size());
  for (size_t i = 0; i < logged.size(); ++i) {
    EXPECT_EQ(received[i].first, logged[i].first) << i;
    EXPECT_TRUE(received[i].second == logged[i].second) << "event " << i << " differs";
  }
  std::string bad;
  EXPECT_EQ(runCommand(kJoltLog + " play " + base_ + " --speed 0", &bad), 78) << bad;
}

// A run folder as tools/launch leaves it: config.yaml (the scenario with its fragments merged)
// and lcmlog.00 with ROBOT_STATEs and the ROBOT_COMMANDs the real jolt-controller answered.
// The commands come from a jolt-controller started here with the same config, so a replay of
// the folder must reproduce them exactly (lock-step determinism is the oracle).
class ReplayRunFolder : public ::testing::Test {
 protected:
  static constexpr int kStates = 40;
  void SetUp() override {
    run_ = tmp_.path() + "/run";
    std::filesystem::create_directories(run_);
    std::string config;
    ASSERT_EQ(runCommand(kJoltLog + " config " + std::string(JOLT_SOURCE_DIR) + kPandaScenario +
                             " > " + run_ + "/config.yaml",
                         &config),
              0)
        << config;
    ControllerProcess controller(ControllerProcess::Options{
        std::string(JOLT_BINARY_DIR) + "/bin/jolt-controller", run_ + "/config.yaml", kRecordUrl,
        tmp_.path() + "/recording_controller.log"});
    lcmio::Bus bus(kRecordUrl);
    LcmReplayController remote(bus, "ROBOT_STATE", "ROBOT_COMMAND",
                               std::chrono::milliseconds(1000));
    remote.expectStartup(std::chrono::milliseconds(20'000), [&controller]() {
      return controller.running() ? std::string()
                                  : "jolt-controller exited: " + controller.lastOutputLine();
    });
    logger::EventLogWriter writer(run_ + "/lcmlog", 0);
    const Eigen::VectorXd ready = test_assets::readyPosture();
    for (int k = 0; k < kStates; ++k) {
      jolt_msgs::robot_state_t state{};
      state.utime = 1000 * k;
      state.seq = k;
      state.num_joints = 7;
      state.session_id = 42;
      state.q.assign(ready.data(), ready.data() + 7);
      state.q[0] = 0.001 * k;  // moving a little, so each command differs
      state.qd = std::vector<double>(7, 0.0);
      state.qd[0] = 1.0;
      state.tau_measured = state.tau_commanded = std::vector<double>(7, 0.0);
      put(writer, "ROBOT_STATE", state, 5'000'000 + 300 * k);
      const std::optional<jolt_msgs::robot_command_t> command = remote.step(state);
      ASSERT_TRUE(command.has_value()) << k;
      put(writer, "ROBOT_COMMAND", *command, 5'000'000 + 300 * k + 100);
    }
  }
  static constexpr const char* kRecordUrl = "udpm://239.255.76.67:7672?ttl=0";
  TempDir tmp_;
  std::string run_;
};

// Issue 15: `replay --lcm` without a running controller waited silently. It now starts its own
// jolt-controller (the run's config, lock-step, a private URL) and reproduces the log; with a
// changed controller config it FAILs; a controller that cannot start is said in one line.
TEST_F(ReplayRunFolder, ReplayStartsItsOwnControllerAndReproducesTheRun) {
  std::string output;
  EXPECT_EQ(runCommand(kJoltLog + " replay " + run_ + " --lcm", &output), 0) << output;
  EXPECT_NE(output.find("replay: started "), std::string::npos) << output;
  EXPECT_NE(output.find("--lockstep on " + std::string(kReplayUrl)), std::string::npos) << output;
  EXPECT_NE(output.find("replay: " + std::to_string(kStates) + " states, " +
                        std::to_string(kStates) + " commands compared, 0 beyond tolerance"),
            std::string::npos)
      << output;
  EXPECT_NE(output.find("max |difference| 0,"), std::string::npos) << output;
  EXPECT_NE(output.find("0 inputs re-sent (TASK_TARGETS, OBJECT_POSE)"), std::string::npos)
      << output;
  EXPECT_NE(output.find("replay: PASS"), std::string::npos) << output;
  EXPECT_NE(output.find("replay: jolt-controller stopped (status 0)"), std::string::npos) << output;

  // Another end-effector gain (x stiffness 900 -> 400 1/s^2): the same states get other torques.
  {
    std::ifstream in(run_ + "/config.yaml");
    std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string key = "frame: panda_contact\n        stiffness:\n          - 900\n";
    const size_t at = yaml.find(key);
    ASSERT_NE(at, std::string::npos) << "the ee_pose task's stiffness in the merged config";
    yaml.replace(at, key.size(), "frame: panda_contact\n        stiffness:\n          - 400\n");
    std::ofstream(tmp_.path() + "/changed.yaml") << yaml;
  }
  std::string changed;
  EXPECT_EQ(
      runCommand(kJoltLog + " replay " + run_ + " --lcm --config " + tmp_.path() + "/changed.yaml",
                 &changed),
      1)
      << changed;
  EXPECT_NE(changed.find("replay: FAIL"), std::string::npos) << changed;
  EXPECT_NE(changed.find("tau_feedforward"), std::string::npos) << changed;

  // A config the controller refuses: its exit and its message, in one line, at once.
  {
    std::ofstream(tmp_.path() + "/broken.yaml")
        << "robot: panda\ncontroller: {law: qp, nosuch_key: 1}\n";
  }
  std::string broken;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(
      runCommand(kJoltLog + " replay " + run_ + " --lcm --config " + tmp_.path() + "/broken.yaml",
                 &broken),
      1)
      << broken;
  EXPECT_NE(
      broken.find("no controller answers: the replay's jolt-controller exited with status 78: "),
      std::string::npos)
      << broken;
  EXPECT_NE(broken.find(") before answering"), std::string::npos) << broken;
  EXPECT_NE(broken.find("nosuch_key"), std::string::npos) << broken;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(15));
}

// Told not to start one (--no-start), with nobody on the bus: one line after the timeout, exit 1.
TEST_F(ReplayRunFolder, ReplayWithoutStartingSaysNoControllerAnswers) {
  std::string output;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(runCommand(kJoltLog + " replay " + run_ +
                           " --lcm --no-start --timeout-ms 200 --lcm-url "
                           "'udpm://239.255.76.67:7673?ttl=0'",
                       &output),
            1)
      << output;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_NE(output.find("jolt-log: no controller answers: nothing on ROBOT_COMMAND within 200 ms"),
            std::string::npos)
      << output;
  EXPECT_EQ(output.find("replay: started"), std::string::npos) << output;
  EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
  std::string usage;
  EXPECT_EQ(runCommand(kJoltLog + " replay " + run_ + " --controller qp --no-start", &usage), 78)
      << usage;
}

}  // namespace
}  // namespace jolt::logtool

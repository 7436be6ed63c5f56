// jolt-log over a synthetic run log: report, CSV export, plots, replay regression.
#include <gtest/gtest.h>
#include <jolt/config/config.h>
#include <jolt/lcmio/bus.h>
#include <jolt/logger/event_log_writer.h>
#include <jolt/logtool/export.h>
#include <jolt/logtool/log_files.h>
#include <jolt/logtool/messages.h>
#include <jolt/logtool/replay.h>
#include <jolt/logtool/report.h>
#include <jolt/logtool/verdicts.h>
#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/procman_status_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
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
    command.mode = jolt_msgs::robot_command_t::MODE_TORQUE;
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
      truth.tau_actuator = truth.tau_contact = {0.0, 0.0};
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
            "tau_commanded_0,tau_commanded_1,command_state");
  std::string first;
  std::getline(in, first);
  // The first state comes before the first CONTROL_STATUS: no phase yet.
  EXPECT_EQ(first, "1000000,,1000000,0,0,0.20000000000000001,0.5,-0.25,1,2,3,-4,0");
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

}  // namespace
}  // namespace jolt::logtool

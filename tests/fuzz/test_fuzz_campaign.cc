// Fuzz campaign against a running real-time group (issue 22 "Must show"):
// configs/vision_strike.yaml (jolt-procman running jolt-logger, jolt-vision, jolt-controller and
// jolt-sim) through tools/launch --realtime inside tools/netns-run. Once every process is READY,
// every channel a process of the group subscribes gets, per round, random bytes, a garbled payload
// with a valid fingerprint (negative and huge counts, INT32_MIN string lengths, truncations,
// flipped bytes, trailing bytes: test_assets::LcmFuzzer) and a well-formed payload with absurd
// values (NaN, inf, 1e300, huge seq and utime); forged commands echo the current state seq so they
// reach the simulator's command gate. Judged from the run's log and PROCMAN_STATUS:
//  - no process crashed, restarted or failed; the run ended normally;
//  - no NaN or over-limit torque was applied (SIM_TRUTH tau_actuator within tau_max, finite), no
//    NaN position or velocity (SIM_TRUTH's instants of ROBOT_STATE);
//  - unsigned or forged well-formed commands (incl. SIM_CONTROL shutdown/pause and PROCMAN_ORDERS
//    stop-all, which would end the run if obeyed) and replays of genuine signed ROBOT_COMMANDs
//    are rejected and counted (unauthenticated_<channel>, replayed_<channel>);
//  - every payload the hardened decoder rejects was counted by every subscriber of its channel
//    (HEARTBEAT undecodable_<channel>): exactly, but for what LCM's queues dropped before
//    delivery (LCM subscription queues, socket buffers) while a process was descheduled
//    (printed; bounded by kMinCountedFraction). Exact counting per channel is asserted on memq
//    by tests/lcmio (test_lcmio_decode, test_lcmio_auth).
#include <gtest/gtest.h>
#include <jolt/config/config.h>
#include <jolt/lcmio/auth.h>
#include <jolt/lcmio/bus.h>
#include <jolt/lcmio/decode.h>
#include <jolt/lcmio/heartbeat.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "jolt/test_assets/launch.h"
#include "jolt/test_assets/lcm_fuzz.h"

namespace jolt {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kConfig = std::string(JOLT_SOURCE_DIR) + "/configs/vision_strike.yaml";
constexpr int kPlacementSeed = 7;
constexpr uint64_t kFuzzSeed = 22;
constexpr double kRunSeconds = 45.0;       // sim duration (real time); the campaign ends earlier
constexpr double kReadyTimeoutS = 30.0;    // wall time for every process to be READY
constexpr int kRounds = 300;               // per channel: one payload of each kind per round
constexpr double kRoundPeriodS = 0.04;     // 25 rounds/s: ~100 messages/s per channel
constexpr double kHeartbeatSettleS = 2.5;  // > one heartbeat period after the last payload
constexpr int kJoints = 7;
// Counted / rejected per channel and subscriber, at least (see the counting check below): 97-100 %
// on a quiet machine; 80-90 % measured under ctest -j2 on this 2-core machine at load ~11.
constexpr double kMinCountedFraction = 0.5;
constexpr const char* kHost = "localhost";
constexpr const char* kForgedPrefix = "fuzz_";  // names no process of the group has

// What one process subscribes, by heartbeat name (the group of vision_strike.yaml).
const std::map<std::string, std::vector<std::string>> kSubscriptions = {
    {"sim", {"ROBOT_COMMAND", "SIM_CONTROL"}},
    {"controller", {"ROBOT_STATE", "TASK_TARGETS", "OBJECT_POSE"}},
    {"vision", {"CAMERA_cam_front", "SIM_CONTROL"}},
    {std::string("procman@") + kHost, {"HEARTBEAT", "PROCMAN_ORDERS", "PROCMAN_STATUS"}},
};

std::string seededConfig() {
  YAML::Node yaml = config::resolvedFile(kConfig);
  yaml["sim"]["object_poses"][0]["random"]["seed"] = kPlacementSeed;
  const fs::path path = fs::path(JOLT_BINARY_DIR) / "test-runs" / "fuzz_campaign.yaml";
  fs::create_directories(path.parent_path());
  std::ofstream out(path);
  out << yaml << "\n";
  return path.string();
}

// A drive bound of the scenario's robot profile (`robot: panda`: the sim's bounds).
std::vector<double> profileVector(const std::string& key) {
  const std::string profile = std::string(JOLT_SOURCE_DIR) + "/configs/robots/panda.yaml";
  return YAML::LoadFile(profile)[key].as<std::vector<double>>();
}

template <class Msg>
std::vector<uint8_t> encoded(const Msg& msg) {
  std::vector<uint8_t> out(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

// One channel of the campaign: its type, how to make an absurd well-formed payload, and the
// limits its subscribers decode with (to know which payloads they must reject).
struct Target {
  std::string channel;
  std::function<bool(const std::vector<uint8_t>&)> rejected;
  std::function<test_assets::FuzzPayload(test_assets::LcmFuzzer&)> well_formed;
  std::function<std::vector<uint8_t>(test_assets::LcmFuzzer&, int64_t seq)> absurd;
};

class Campaign {
 public:
  Campaign() {
    add<jolt_msgs::robot_command_t>("ROBOT_COMMAND", lcmio::robotLimits(kJoints),
                                    [this](jolt_msgs::robot_command_t& m, int64_t seq) {
                                      m.num_joints = kJoints;
                                      m.state_seq = fuzzer_.rng().chance(50) ? seq : m.state_seq;
                                      m.mode.resize(kJoints);
                                      for (auto* a : {&m.tau_feedforward, &m.q_desired,
                                                      &m.qd_desired, &m.stiffness, &m.damping}) {
                                        *a = absurdArray();
                                      }
                                    });
    add<jolt_msgs::sim_control_t>("SIM_CONTROL", {}, [this](jolt_msgs::sim_control_t& m, int64_t) {
      // Obeyed commands (pause, step, reset, shutdown) are sent unsigned separately (the run must
      // not notice them); here: bad poses, pushes on bodies the model lacks (with absurd forces)
      // and unknown codes, as a key-less run would get too.
      static constexpr int8_t kCodes[] = {jolt_msgs::sim_control_t::COMMAND_SET_OBJECT_POSE,
                                          jolt_msgs::sim_control_t::COMMAND_APPLY_WRENCH,
                                          jolt_msgs::sim_control_t::COMMAND_CLEAR_WRENCH, 100, -7};
      m.command = kCodes[fuzzer_.rng().below(5)];
      m.object_name = kForgedPrefix + m.object_name;
      m.body_name = kForgedPrefix + m.body_name;
      for (double& f : m.force) f = absurdValue();
      m.duration = absurdValue();
      m.num_steps = -1 - static_cast<int32_t>(fuzzer_.rng().below(1000));
    });
    add<jolt_msgs::robot_state_t>("ROBOT_STATE", lcmio::robotLimits(kJoints),
                                  [this](jolt_msgs::robot_state_t& m, int64_t seq) {
                                    m.num_joints = kJoints;
                                    m.q = absurdArray();
                                    m.qd = absurdArray();
                                    m.tau_measured = absurdArray();
                                    m.tau_commanded = absurdArray();
                                    // A wrist wrench the controller must reject when non-finite.
                                    m.ft_sensors.resize(1 + fuzzer_.rng().below(2));
                                    m.num_ft_sensors = static_cast<int32_t>(m.ft_sensors.size());
                                    for (jolt_msgs::ft_wrench_t& sensor : m.ft_sensors) {
                                      sensor.frame = kForgedPrefix + std::string("ft");
                                      for (double& f : sensor.force) f = absurdValue();
                                      for (double& t : sensor.torque) t = absurdValue();
                                    }
                                    if (fuzzer_.rng().chance(50)) m.seq = seq + 1;
                                  });
    add<jolt_msgs::task_targets_t>("TASK_TARGETS", {}, nullptr);
    add<jolt_msgs::object_pose_t>("OBJECT_POSE", {}, [this](jolt_msgs::object_pose_t& m, int64_t) {
      m.object_name = "box";
      m.status = jolt_msgs::object_pose_t::STATUS_OK;
      for (double& p : m.position) p = absurdValue();
    });
    add<jolt_msgs::camera_image_t>("CAMERA_cam_front", {}, nullptr);
    add<jolt_msgs::heartbeat_t>("HEARTBEAT", {}, [](jolt_msgs::heartbeat_t& m, int64_t) {
      m.process = kForgedPrefix + m.process;
    });
    add<jolt_msgs::procman_orders_t>(
        "PROCMAN_ORDERS", {}, [this](jolt_msgs::procman_orders_t& m, int64_t) {
          m.order = static_cast<int8_t>(fuzzer_.rng().below(6));
          m.process = kForgedPrefix + m.process;
          // STOP_ALL only for a host that does not exist.
          m.host =
              m.order == jolt_msgs::procman_orders_t::ORDER_STOP_ALL ? kForgedPrefix + m.host : "";
        });
    add<jolt_msgs::procman_status_t>("PROCMAN_STATUS", {},
                                     [](jolt_msgs::procman_status_t& m, int64_t) {
                                       m.host = kForgedPrefix + m.host;
                                       for (auto& p : m.processes) p.name = kForgedPrefix + p.name;
                                     });
    add<jolt_msgs::control_status_t>("CONTROL_STATUS", {}, nullptr);
  }

  std::vector<Target>& targets() { return targets_; }
  test_assets::LcmFuzzer& fuzzer() { return fuzzer_; }

 private:
  double absurdValue() {
    static constexpr double kValues[] = {std::numeric_limits<double>::quiet_NaN(),
                                         std::numeric_limits<double>::infinity(),
                                         -std::numeric_limits<double>::infinity(), 1e300, -1e300};
    return kValues[fuzzer_.rng().below(std::size(kValues))];
  }
  std::vector<double> absurdArray() {
    std::vector<double> values(kJoints);
    for (double& v : values) v = fuzzer_.rng().chance(30) ? absurdValue() : 0.0;
    values[fuzzer_.rng().below(kJoints)] = absurdValue();  // at least one
    return values;
  }

  template <class Msg>
  void add(const std::string& channel, lcmio::DecodeLimits limits,
           std::function<void(Msg&, int64_t)> patch) {
    Target target;
    target.channel = channel;
    target.rejected = [limits](const std::vector<uint8_t>& bytes) {
      return !lcmio::validate<Msg>(bytes.data(), static_cast<int64_t>(bytes.size()), limits);
    };
    target.well_formed = [](test_assets::LcmFuzzer& fuzzer) {
      return fuzzer.wellFormed(lcm_schema::Of<Msg>::kIndex, Msg::getHash(), false);
    };
    target.absurd = [patch](test_assets::LcmFuzzer& fuzzer, int64_t seq) {
      const test_assets::FuzzPayload payload =
          fuzzer.wellFormed(lcm_schema::Of<Msg>::kIndex, Msg::getHash(), true);
      Msg msg{};
      EXPECT_TRUE(
          lcmio::decode(payload.bytes.data(), static_cast<int64_t>(payload.bytes.size()), msg));
      if (patch) patch(msg, seq);
      return encoded(msg);
    };
    targets_.push_back(std::move(target));
  }

  test_assets::LcmFuzzer fuzzer_{kFuzzSeed};
  std::vector<Target> targets_;
};

struct Sent {
  int64_t total = 0;
  int64_t rejected = 0;  // what the hardened decoder rejects: each subscriber must count these
  // Authenticated channels: well-formed but unsigned or forged (every decodable payload the
  // campaign makes), and genuine signed messages sent again.
  int64_t unauthenticated = 0;
  int64_t replayed = 0;
};

// Channels whose messages carry a MAC (auth_t): with the run's key, a subscriber delivers only
// verified ones.
const std::set<std::string> kAuthenticated = {"ROBOT_COMMAND", "SIM_CONTROL", "PROCMAN_ORDERS"};

bool allReady(const jolt_msgs::procman_status_t& status) {
  if (status.processes.empty()) return false;
  for (const auto& process : status.processes) {
    if (process.state != jolt_msgs::procman_process_t::STATE_READY) return false;
  }
  return true;
}

TEST(FuzzCampaign, RealTimeGroupSurvivesCountsAndAppliesNothingBad) {
  const std::vector<double> tau_max = profileVector("effort_limits");
  ASSERT_EQ(tau_max.size(), static_cast<size_t>(kJoints));
  const test_assets::StartedScenario started =
      // --no-judge: the campaign stops the run early; the fuzz checks below judge it.
      test_assets::startScenario(seededConfig(), "fuzz_campaign", kRunSeconds, "realtime",
                                 "--no-judge");
  ASSERT_GT(started.pid, 0);

  lcmio::Bus bus;
  int64_t truth_seq = 0;
  bool ready = false;
  bus.subscribe<jolt_msgs::sim_truth_t>(
      "SIM_TRUTH", [&](const jolt_msgs::sim_truth_t& truth, const lcmio::ReceiveInfo&) {
        truth_seq = truth.seq;
      });
  bus.subscribe<jolt_msgs::procman_status_t>(
      "PROCMAN_STATUS", [&](const jolt_msgs::procman_status_t& status, const lcmio::ReceiveInfo&) {
        if (status.host == kHost && allReady(status)) ready = true;
      });
  const Clock::time_point ready_deadline =
      Clock::now() +
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kReadyTimeoutS));
  while (!ready && Clock::now() < ready_deadline) bus.handleOnce(std::chrono::milliseconds(50));
  ASSERT_TRUE(ready) << "the group was not READY within " << kReadyTimeoutS << " s; see "
                     << started.folder << ".out";

  // Genuine signed commands off the bus (verified with the run's key, which jolt-procman created),
  // to be sent again: each must be rejected as a replay.
  lcmio::Authenticator genuine =
      lcmio::Authenticator::fromKeyFile((started.folder / "auth.key").string());
  std::vector<uint8_t> captured;
  bus.subscribeRaw("ROBOT_COMMAND", [&](const void* data, int size, const lcmio::ReceiveInfo&) {
    if (!lcmio::validate<jolt_msgs::robot_command_t>(data, size)) return;
    const int64_t now = lcmio::wallUtime();
    if (genuine.verify("ROBOT_COMMAND", static_cast<const uint8_t*>(data), size, now) ==
        lcmio::AuthVerdict::kOk) {
      captured.assign(static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + size);
    }
  });
  // Commands that would be obeyed if they were authentic: stop the run, pause the simulator,
  // stop every process.
  jolt_msgs::sim_control_t shutdown{};
  shutdown.command = jolt_msgs::sim_control_t::COMMAND_SHUTDOWN;
  jolt_msgs::sim_control_t pause{};
  pause.command = jolt_msgs::sim_control_t::COMMAND_PAUSE;
  jolt_msgs::procman_orders_t stop_all{};
  stop_all.order = jolt_msgs::procman_orders_t::ORDER_STOP_ALL;
  const std::vector<std::pair<std::string, std::vector<uint8_t>>> harmful = {
      {"SIM_CONTROL", encoded(shutdown)},
      {"SIM_CONTROL", encoded(pause)},
      {"PROCMAN_ORDERS", encoded(stop_all)}};

  Campaign campaign;
  std::map<std::string, Sent> sent;
  auto send = [&](const std::string& channel, const std::vector<uint8_t>& bytes, bool replay,
                  const Target* target) {
    bus.raw().publish(channel, bytes.data(), static_cast<unsigned>(bytes.size()));
    Sent& count = sent[channel];
    ++count.total;
    if (target != nullptr && target->rejected(bytes)) {
      ++count.rejected;
    } else if (kAuthenticated.count(channel) != 0) {
      ++(replay ? count.replayed : count.unauthenticated);
    }
  };
  const Clock::time_point campaign_start = Clock::now();
  for (int round = 0; round < kRounds; ++round) {
    for (Target& target : campaign.targets()) {
      test_assets::LcmFuzzer& fuzzer = campaign.fuzzer();
      const test_assets::FuzzPayload valid = target.well_formed(fuzzer);
      const std::vector<std::vector<uint8_t>> payloads = {
          fuzzer.randomBytes(256), fuzzer.garbled(valid), fuzzer.garbled(valid),
          target.absurd(fuzzer, truth_seq)};
      for (const std::vector<uint8_t>& bytes : payloads)
        send(target.channel, bytes, false, &target);
    }
    const auto& [channel, bytes] = harmful[round % harmful.size()];
    send(channel, bytes, false, nullptr);
    if (!captured.empty()) send("ROBOT_COMMAND", captured, true, nullptr);
    bus.handlePending();
    std::this_thread::sleep_until(campaign_start +
                                  std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(kRoundPeriodS * (round + 1))));
  }
  const double campaign_s = std::chrono::duration<double>(Clock::now() - campaign_start).count();
  const auto settle_end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(kHeartbeatSettleS));
  bool ended_early = false;
  bus.subscribe<jolt_msgs::procman_status_t>(
      "PROCMAN_STATUS", [&](const jolt_msgs::procman_status_t& status, const lcmio::ReceiveInfo&) {
        if (status.host == kHost && !allReady(status)) ended_early = true;
      });
  bus.handleUntil(settle_end);
  EXPECT_FALSE(ended_early) << "a process left READY before the campaign's heartbeats settled "
                               "(run too short, or a crash); see "
                            << started.folder;

  const test_assets::LaunchResult run = test_assets::finishScenario(started);
  EXPECT_EQ(run.exit_status, 0) << "tools/launch failed; see " << run.folder << ".out";

  // --- judge from the log ---------------------------------------------------------------------
  std::map<std::string, std::map<std::string, int64_t>> last_counters;  // process -> counters
  std::set<std::pair<int64_t, int64_t>> truth_instants;                 // (utime, seq)
  int64_t truth_samples = 0, tau_over_limit = 0, tau_not_finite = 0, violations = 0;
  int64_t pushed_samples = 0;
  int64_t restarts = 0, failed_states = 0, states_judged = 0, state_not_finite = 0;
  std::set<std::string> bad_processes;
  std::vector<jolt_msgs::robot_state_t> states;
  test_assets::forEachLogEvent(run.folder, [&](const lcm::LogEvent& event) {
    if (event.channel == "SIM_TRUTH") {
      jolt_msgs::sim_truth_t truth{};
      if (!lcmio::decode(event.data, event.datalen, truth)) return;
      ++truth_samples;
      truth_instants.insert({truth.utime, truth.seq});
      violations = truth.total_bound_violations;
      pushed_samples += truth.num_wrenches > 0 ? 1 : 0;  // forged pushes must never act
      for (size_t i = 0; i < truth.tau_actuator.size() && i < tau_max.size(); ++i) {
        const double tau = truth.tau_actuator[i];
        if (!std::isfinite(tau)) ++tau_not_finite;
        if (std::abs(tau) > tau_max[i] * (1 + 1e-9)) ++tau_over_limit;
      }
    } else if (event.channel == "ROBOT_STATE") {
      jolt_msgs::robot_state_t state{};
      if (lcmio::decode(event.data, event.datalen, state)) states.push_back(state);
    } else if (event.channel == "HEARTBEAT") {
      jolt_msgs::heartbeat_t beat{};
      if (!lcmio::decode(event.data, event.datalen, beat)) return;
      if (kSubscriptions.count(beat.process) == 0) return;  // forged ones
      auto& counters = last_counters[beat.process];
      counters.clear();
      for (const auto& counter : beat.counters) counters[counter.name] = counter.value;
    } else if (event.channel == "PROCMAN_STATUS") {
      jolt_msgs::procman_status_t status{};
      if (!lcmio::decode(event.data, event.datalen, status) || status.host != kHost) return;
      for (const auto& process : status.processes) {
        restarts = std::max<int64_t>(restarts, process.restarts);
        if (process.state == jolt_msgs::procman_process_t::STATE_BACKOFF ||
            process.state == jolt_msgs::procman_process_t::STATE_FAILED) {
          ++failed_states;
          bad_processes.insert(process.name);
        }
      }
    }
  });
  // The simulator's states are the ones at SIM_TRUTH's instants (the campaign forged others).
  for (const auto& state : states) {
    if (truth_instants.count({state.utime, state.seq}) == 0) continue;
    ++states_judged;
    for (const auto* values : {&state.q, &state.qd, &state.tau_commanded}) {
      for (double v : *values) state_not_finite += std::isfinite(v) ? 0 : 1;
    }
  }

  int64_t total_sent = 0, total_rejected = 0;
  for (const auto& [channel, count] : sent) {
    total_sent += count.total;
    total_rejected += count.rejected;
  }
  std::printf(
      "fuzz campaign: %lld payloads on %zu channels in %.1f s (%lld rejected by the "
      "decoder), %lld SIM_TRUTH samples, %lld sim states judged\n",
      static_cast<long long>(total_sent), sent.size(), campaign_s,
      static_cast<long long>(total_rejected), static_cast<long long>(truth_samples),
      static_cast<long long>(states_judged));
  int64_t lost = 0;
  for (const auto& [process, channels] : kSubscriptions) {
    const auto& counters = last_counters[process];
    auto counter = [&](const std::string& name) {
      const auto it = counters.find(name);
      return it == counters.end() ? int64_t{0} : it->second;
    };
    for (const std::string& channel : channels) {
      const int64_t counted = counter(lcmio::Heartbeat::kUndecodablePrefix + channel);
      std::printf("  %-18s %-17s sent %5lld, malformed %5lld, counted %5lld", process.c_str(),
                  channel.c_str(), static_cast<long long>(sent[channel].total),
                  static_cast<long long>(sent[channel].rejected), static_cast<long long>(counted));
      if (kAuthenticated.count(channel) != 0) {
        const int64_t unauthenticated = counter("unauthenticated_" + channel);
        const int64_t replayed = counter("replayed_" + channel);
        std::printf("; unauthenticated %lld counted %lld; replays %lld counted %lld",
                    static_cast<long long>(sent[channel].unauthenticated),
                    static_cast<long long>(unauthenticated),
                    static_cast<long long>(sent[channel].replayed),
                    static_cast<long long>(replayed));
        EXPECT_LE(unauthenticated, sent[channel].unauthenticated) << process << " " << channel;
        EXPECT_GE(unauthenticated, sent[channel].unauthenticated * kMinCountedFraction)
            << process << " " << channel;
        EXPECT_LE(replayed, sent[channel].replayed) << process << " " << channel;
        EXPECT_GE(replayed, sent[channel].replayed * kMinCountedFraction)
            << process << " " << channel;
        lost += sent[channel].unauthenticated - unauthenticated + sent[channel].replayed - replayed;
      }
      std::printf("\n");
      // Never more than the malformed ones (a well-formed message counted as malformed would
      // be a validator bug); fewer only by what LCM dropped before delivery: its per-subscription
      // queue (30) overflows while a real-time process is descheduled (a loaded machine; the
      // controller's rejected_state_stale_wall counts the same stalls).
      EXPECT_LE(counted, sent[channel].rejected) << process << " on " << channel;
      EXPECT_GE(counted, sent[channel].rejected * kMinCountedFraction)
          << process << " on " << channel << ": more lost than LCM queue overflow explains";
      lost += sent[channel].rejected - counted;
    }
    std::string rejections;
    for (const auto& [name, value] : counters) {
      if ((name.find("reject") != std::string::npos || name == "bad_image") && value > 0) {
        rejections += " " + name + "=" + std::to_string(value);
      }
    }
    std::printf("  %-18s semantic rejections:%s\n", process.c_str(), rejections.c_str());
  }
  std::printf("  malformed payloads not counted (lost before delivery): %lld\n",
              static_cast<long long>(lost));
  std::printf(
      "  tau over limit %lld, tau not finite %lld, state values not finite %lld, bound "
      "violations (SIM_TRUTH) %lld, restarts %lld\n",
      static_cast<long long>(tau_over_limit), static_cast<long long>(tau_not_finite),
      static_cast<long long>(state_not_finite), static_cast<long long>(violations),
      static_cast<long long>(restarts));

  EXPECT_GT(total_rejected, total_sent / 2);  // the campaign is mostly malformed input
  EXPECT_GT(sent["ROBOT_COMMAND"].replayed, kRounds / 2) << "too few genuine commands captured";
  EXPECT_EQ(restarts, 0);
  EXPECT_EQ(failed_states, 0) << "processes that crashed: "
                              << ::testing::PrintToString(bad_processes);
  EXPECT_GT(truth_samples, 1000);
  EXPECT_GT(states_judged, 1000);
  EXPECT_EQ(tau_not_finite, 0);
  EXPECT_EQ(tau_over_limit, 0);
  EXPECT_EQ(state_not_finite, 0);
  EXPECT_EQ(pushed_samples, 0) << "a forged SIM_CONTROL push reached the physics";
}

}  // namespace
}  // namespace jolt

#include <gtest/gtest.h>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>

#include "jolt/lcmio/bus.h"
#include "jolt/lcmio/channels.h"
#include "jolt/lcmio/heartbeat.h"
#include "jolt/lcmio/process_args.h"

namespace jolt::lcmio {
namespace {

jolt_msgs::robot_state_t makeState(int64_t seq) {
  jolt_msgs::robot_state_t state{};
  state.utime = 1000 * seq;
  state.seq = seq;
  state.num_joints = 3;
  state.q = {0.1, -0.2, 0.3};
  state.qd = {1.0, 2.0, 3.0};
  state.tau_measured = {4.0, 5.0, 6.0};
  state.tau_commanded = {7.0, 8.0, 9.0};
  state.command_state = jolt_msgs::robot_state_t::COMMAND_OK;
  return state;
}

TEST(Bus, TypedRoundTripOverMemq) {
  Bus bus("memq://");
  std::vector<jolt_msgs::robot_state_t> received;
  bus.subscribe<jolt_msgs::robot_state_t>(
      "ROBOT_STATE", [&](const jolt_msgs::robot_state_t& msg, const ReceiveInfo& info) {
        EXPECT_EQ(info.channel, "ROBOT_STATE");
        EXPECT_GT(info.size, 0);
        received.push_back(msg);
      });
  bus.publish("ROBOT_STATE", makeState(1));
  bus.publish("ROBOT_STATE", makeState(2));
  bus.publish("OTHER", makeState(3));
  EXPECT_EQ(bus.handlePending(), 2);  // memq drops OTHER: nobody subscribes to it
  ASSERT_EQ(received.size(), 2u);
  EXPECT_EQ(received[1].seq, 2);
  EXPECT_EQ(received[1].q, makeState(2).q);
  EXPECT_EQ(received[1].tau_commanded, makeState(2).tau_commanded);
}

TEST(Bus, MalformedMessagesAreCountedNotDelivered) {
  Bus bus("memq://");
  int delivered = 0;
  bus.subscribe<jolt_msgs::robot_state_t>(
      "ROBOT_STATE", [&](const jolt_msgs::robot_state_t&, const ReceiveInfo&) { ++delivered; });
  const char garbage[] = "definitely not a robot state";
  bus.raw().publish("ROBOT_STATE", garbage, sizeof(garbage));
  // A message of another type on the channel has the wrong fingerprint.
  jolt_msgs::heartbeat_t heartbeat{};
  heartbeat.process = "x";
  bus.publish("ROBOT_STATE", heartbeat);
  bus.publish("ROBOT_STATE", makeState(5));
  bus.handlePending();
  EXPECT_EQ(delivered, 1);
  EXPECT_EQ(bus.totalDecodeFailures(), 2);
  EXPECT_EQ(bus.decodeFailures().at("ROBOT_STATE"), 2);
}

TEST(Bus, HandleOnceTimesOutWithoutTraffic) {
  Bus bus("memq://");
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(bus.handleOnce(std::chrono::microseconds(2000)));
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::microseconds(1500));
}

TEST(ResolveUrl, PrefersConfigThenEnvironmentThenDefault) {
  unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(resolveUrl(""), kDefaultUrl);
  setenv("LCM_DEFAULT_URL", "memq://", 1);
  EXPECT_EQ(resolveUrl(""), "memq://");
  EXPECT_EQ(resolveUrl("udpm://239.255.76.67:7668?ttl=0"), "udpm://239.255.76.67:7668?ttl=0");
  unsetenv("LCM_DEFAULT_URL");
}

TEST(ResolveUrl, RejectsTrafficLeavingTheMachineUnlessAllowed) {
  try {
    resolveUrl("udpm://239.255.76.67:7667?ttl=1");
    FAIL() << "ttl=1 accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("ttl=1"), std::string::npos) << error.what();
  }
  EXPECT_EQ(resolveUrl("udpm://239.255.76.67:7667?ttl=1", true), "udpm://239.255.76.67:7667?ttl=1");
}

// Defect (issue 22): the ttl guard read only the first `ttl=`, so `?ttl=0&ttl=1` passed while
// LCM used ttl 1. The whole query is parsed: every option once, known keys, well-formed values.
TEST(ResolveUrl, TtlGuardReadsTheWholeQuery) {
  auto rejection = [](const std::string& url, bool allow_remote = false) {
    try {
      resolveUrl(url, allow_remote);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  const std::string base = "udpm://239.255.76.67:7667";
  EXPECT_NE(rejection(base + "?ttl=0&ttl=1").find("'ttl' more than once"), std::string::npos)
      << rejection(base + "?ttl=0&ttl=1");
  EXPECT_NE(rejection(base + "?ttl=1&ttl=0").find("more than once"), std::string::npos);
  EXPECT_NE(rejection(base + "?ttl=0&ttl=0").find("more than once"), std::string::npos);
  EXPECT_NE(rejection(base + "?ttl=1&ttl=2", true).find("more than once"), std::string::npos);
  EXPECT_NE(rejection(base + "?recv_buf_size=1&ttl=1").find("ttl=1"), std::string::npos);
  EXPECT_NE(rejection(base + "?ttl=abc").find("'abc'"), std::string::npos)
      << rejection(base + "?ttl=abc");
  EXPECT_NE(rejection(base + "?ttl=").find("ttl"), std::string::npos);
  EXPECT_NE(rejection(base + "?ttl=1x", true).find("'1x'"), std::string::npos);
  EXPECT_NE(rejection(base + "?ttl=256", true).find("0..255"), std::string::npos);
  EXPECT_NE(rejection(base + "?ttl").find("malformed"), std::string::npos)
      << rejection(base + "?ttl");
  EXPECT_NE(rejection(base + "?ttl=0&&recv_buf_size=1").find("malformed"), std::string::npos);
  EXPECT_NE(rejection(base + "?ttl=0&tll=1").find("'tll'"), std::string::npos);
  EXPECT_NE(rejection(base + "?ttl=0&tll=1").find("recv_buf_size"), std::string::npos)
      << "names the allowed options: " << rejection(base + "?ttl=0&tll=1");
  EXPECT_NE(rejection(base + "?recv_buf_size=-5").find("recv_buf_size"), std::string::npos);
  EXPECT_EQ(rejection(base), "accepted");
  EXPECT_EQ(rejection(base + "?ttl=0"), "accepted");
  EXPECT_EQ(rejection(base + "?recv_buf_size=4096&ttl=0"), "accepted");
  EXPECT_EQ(rejection(base + "?ttl=1", true), "accepted");
  EXPECT_EQ(rejection("memq://"), "accepted");
  // The environment goes through the same guard.
  setenv("LCM_DEFAULT_URL", (base + "?ttl=0&ttl=1").c_str(), 1);
  EXPECT_NE(rejection(""), "accepted");
  unsetenv("LCM_DEFAULT_URL");
}

TEST(ProcessArgs, BadArgumentsExitWithTheConfigErrorCode) {
  EXPECT_EQ(kExitConfigError, 78);  // EX_CONFIG of sysexits.h
  ProcessArgs args;
  const char* bad[] = {"jolt-x", "--config", "a.yaml", "--bogus"};
  EXPECT_EQ(parseProcessArgsOrExitCode(4, bad, "jolt-x", {}, &args), kExitConfigError);
  const char* help[] = {"jolt-x", "--help"};
  EXPECT_EQ(parseProcessArgsOrExitCode(2, help, "jolt-x", {}, &args), 0);
  const char* good[] = {"jolt-x", "--config", "a.yaml"};
  EXPECT_EQ(parseProcessArgsOrExitCode(3, good, "jolt-x", {}, &args), -1);
}

TEST(ResolveUrl, ReceiveBufferIsAddedToMulticastUrlsOnly) {
  EXPECT_EQ(withReceiveBuffer("udpm://239.255.76.67:7667?ttl=0", 4096),
            "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4096");
  EXPECT_EQ(withReceiveBuffer("udpm://239.255.76.67:7667", 4096),
            "udpm://239.255.76.67:7667?recv_buf_size=4096");
  EXPECT_EQ(withReceiveBuffer("udpm://239.255.76.67:7667?recv_buf_size=1", 4096),
            "udpm://239.255.76.67:7667?recv_buf_size=1");
  EXPECT_EQ(withReceiveBuffer("memq://", 4096), "memq://");
}

TEST(ResolveUrl, ReceiveBufferWarningNamesTheKernelLimit) {
  std::ifstream limit_file("/proc/sys/net/core/rmem_max");
  int64_t limit = 0;
  ASSERT_TRUE(limit_file >> limit) << "no /proc/sys/net/core/rmem_max here";
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  EXPECT_EQ(receiveBufferWarning(url, static_cast<int>(limit)), "");
  const std::string warning = receiveBufferWarning(url, static_cast<int>(limit) + 1);
  EXPECT_NE(warning.find("net.core.rmem_max = " + std::to_string(limit)), std::string::npos)
      << warning;
  EXPECT_NE(warning.find("sysctl -w"), std::string::npos) << warning;
  EXPECT_EQ(receiveBufferWarning("memq://", 1 << 30), "");
}

TEST(Channels, DefaultsToLogicalNameAndHonoursTheMap) {
  const config::Node root = config::loadString(
      "channels: {ROBOT_STATE: ARM_STATE}\nlcm: {url: 'memq://'}\n", "test.yaml");
  EXPECT_EQ(channel(root, "ROBOT_STATE"), "ARM_STATE");
  EXPECT_EQ(channel(root, "ROBOT_COMMAND"), "ROBOT_COMMAND");
  EXPECT_EQ(urlFromConfig(root), "memq://");
  const config::Node remote =
      config::loadString("lcm: {url: 'udpm://239.255.76.67:7667?ttl=3'}\n", "remote.yaml");
  try {
    urlFromConfig(remote);
    FAIL() << "ttl=3 accepted from config";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("remote.yaml: lcm"), std::string::npos)
        << error.what();
  }
  // Regression: a misspelt key of `lcm:` was ignored and the run went to the default URL.
  try {
    urlFromConfig(config::loadString("lcm: {ulr: 'memq://'}\n", "typo.yaml"));
    FAIL() << "lcm.ulr accepted";
  } catch (const config::ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("ulr"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("url"), std::string::npos) << error.what();
  }
}

TEST(Heartbeat, PublishesStateChangesAndCounters) {
  Bus bus("memq://");
  std::vector<jolt_msgs::heartbeat_t> beats;
  bus.subscribe<jolt_msgs::heartbeat_t>(
      "HEARTBEAT",
      [&](const jolt_msgs::heartbeat_t& msg, const ReceiveInfo&) { beats.push_back(msg); });
  Heartbeat heartbeat(bus, "tester", "HEARTBEAT", 1'000'000);
  EXPECT_TRUE(heartbeat.tick());   // first tick always publishes
  EXPECT_FALSE(heartbeat.tick());  // within the period
  heartbeat.count("rejected_nan", 2);
  heartbeat.count("rejected_nan");
  heartbeat.setState(jolt_msgs::heartbeat_t::STATE_READY, "ok");  // publishes at once
  bus.handlePending();
  ASSERT_EQ(beats.size(), 2u);
  EXPECT_EQ(beats[1].process, "tester");
  EXPECT_EQ(beats[1].state, int8_t{jolt_msgs::heartbeat_t::STATE_READY});
  ASSERT_EQ(beats[1].num_counters, 1);
  EXPECT_EQ(beats[1].counters[0].name, "rejected_nan");
  EXPECT_EQ(beats[1].counters[0].value, 3);
  EXPECT_THROW(Heartbeat(bus, "bad", "HEARTBEAT", 0), std::invalid_argument);
}

TEST(ProcessArgs, ParsesTheSharedCommandLine) {
  const char* argv[] = {"jolt-sim", "--config", "a.yaml", "--lockstep", "--duration", "2.5"};
  const ProcessArgs args = parseProcessArgs(6, argv, {true, true});
  EXPECT_EQ(args.config_path, "a.yaml");
  EXPECT_TRUE(args.lockStep());
  EXPECT_DOUBLE_EQ(args.duration_s, 2.5);
  const char* help[] = {"jolt-sim", "--help"};
  EXPECT_TRUE(parseProcessArgs(2, help, {}).help);
  const std::string usage = processUsage("jolt-vision", {false, true});
  EXPECT_EQ(usage.substr(0, usage.find('\n')), "usage: jolt-vision --config FILE [--duration S]");
  EXPECT_NE(usage.find("stop after S seconds of sim time (>= 0)"), std::string::npos) << usage;
}

TEST(ProcessArgs, RejectsWhatTheProcessDoesNotTake) {
  auto error = [](std::vector<const char*> argv, const ProcessArgsSpec& spec) {
    try {
      parseProcessArgs(static_cast<int>(argv.size()), argv.data(), spec);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error({"p", "--config", "a.yaml", "--fast"}, {false, true}), "unknown option '--fast'");
  EXPECT_EQ(error({"p", "--config", "a.yaml", "--duration", "-1"}, {true, true}),
            "--duration: expected a number >= 0, got '-1'");
  EXPECT_EQ(error({"p", "--config", "a.yaml", "--duration", "2"}, {true, false}),
            "unknown option '--duration'");
  EXPECT_EQ(error({"p", "--lockstep"}, {}), "--config is required");
  EXPECT_EQ(error({"p", "--config"}, {}), "--config needs a value (FILE)");
  EXPECT_EQ(error({"p", "--config", "a.yaml", "--fast", "--lockstep"}, {}),
            "give only one of --lockstep and --fast");
}

}  // namespace
}  // namespace jolt::lcmio

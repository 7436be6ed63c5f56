// Authenticated commands (issue 22, docs/security.md) on memq: signed messages are delivered;
// unsigned, forged, tampered, replayed, stale and cross-channel ones are rejected and counted;
// a bus without a key is unchanged; the key file's checks; bad values in the auth_t fields.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/procman_orders_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/sim_control_t.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "jolt/lcmio/auth.h"
#include "jolt/lcmio/bus.h"
#include "jolt/lcmio/heartbeat.h"
#include "jolt/test_assets/lcm_bytes.h"

namespace jolt::lcmio {
namespace {

namespace fs = std::filesystem;
using jolt_msgs::robot_command_t;
using jolt_msgs::sim_control_t;

constexpr int64_t kNow = 1'700'000'000'000'000;  // a wall-clock time [us]

class AuthTest : public ::testing::Test {
 protected:
  void SetUp() override {
    unsetenv(kAuthKeyEnv);
    char pattern[] = "/tmp/jolt-auth-test-XXXXXX";
    ASSERT_NE(mkdtemp(pattern), nullptr);
    dir_ = pattern;
    key_ = dir_ + "/auth.key";
    createAuthKeyFile(key_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static robot_command_t command(int64_t seq) {
    robot_command_t msg{};
    msg.state_seq = seq;
    msg.num_joints = 2;
    msg.mode.assign(2, int8_t{robot_command_t::MODE_TORQUE});
    msg.tau_feedforward = {1.0, -1.0};
    msg.q_desired = msg.qd_desired = msg.stiffness = msg.damping = {0.0, 0.0};
    return msg;
  }

  std::string dir_;
  std::string key_;
};

// Receives ROBOT_COMMAND on `bus`, recording the delivered seqs.
std::vector<int64_t>& collect(Bus& bus, const std::string& channel = "ROBOT_COMMAND") {
  static std::map<Bus*, std::vector<int64_t>> seen;
  auto& list = seen[&bus];
  list.clear();
  bus.subscribe<robot_command_t>(channel, [&list](const robot_command_t& msg, const ReceiveInfo&) {
    list.push_back(msg.state_seq);
  });
  return list;
}

TEST_F(AuthTest, KeyFileIsPrivateAndChecked) {
  struct stat info {};
  ASSERT_EQ(stat(key_.c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600u);
  EXPECT_EQ(fs::file_size(key_), static_cast<uintmax_t>(kAuthKeyBytes));
  EXPECT_THROW(createAuthKeyFile(key_), std::runtime_error);  // never overwritten
  chmod(key_.c_str(), 0644);
  try {
    Authenticator::fromKeyFile(key_);
    ADD_FAILURE() << "a world-readable key was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("mode must be 0600"), std::string::npos);
  }
  const std::string short_key = dir_ + "/short.key";
  std::ofstream(short_key) << "abc";
  chmod(short_key.c_str(), 0600);
  EXPECT_THROW(Authenticator::fromKeyFile(short_key), std::runtime_error);
  EXPECT_THROW(Authenticator::fromKeyFile(dir_ + "/missing.key"), std::runtime_error);
  setenv(kAuthKeyEnv, (dir_ + "/missing.key").c_str(), 1);
  EXPECT_THROW(Bus("memq://"), std::runtime_error);  // a configured key that is missing: stop
  unsetenv(kAuthKeyEnv);
}

TEST_F(AuthTest, SignedDeliveredUnsignedAndForgedRejectedAndCounted) {
  Bus bus("memq://");
  bus.setAuthKeyFile(key_);
  std::vector<int64_t>& delivered = collect(bus);
  bus.publish("ROBOT_COMMAND", command(1));  // signed: same key
  // Unsigned: a sender without the key (raw encoding, auth all zero).
  const std::vector<uint8_t> plain = test_assets::encode(command(2));
  bus.raw().publish("ROBOT_COMMAND", plain.data(), static_cast<unsigned>(plain.size()));
  // Forged: signed with another key.
  const std::string other_key = dir_ + "/other.key";
  createAuthKeyFile(other_key);
  Authenticator other = Authenticator::fromKeyFile(other_key);
  std::vector<uint8_t> forged = test_assets::encode(command(3));
  other.sign("ROBOT_COMMAND", forged.data(), static_cast<int>(forged.size()), kNow);
  bus.raw().publish("ROBOT_COMMAND", forged.data(), static_cast<unsigned>(forged.size()));
  bus.handlePending();
  EXPECT_EQ(delivered, std::vector<int64_t>({1}));
  EXPECT_EQ(bus.authFailures().at("unauthenticated_ROBOT_COMMAND"), 2);

  // The counts reach the heartbeat.
  std::map<std::string, int64_t> counters;
  bus.subscribe<jolt_msgs::heartbeat_t>(
      "HEARTBEAT", [&](const jolt_msgs::heartbeat_t& beat, const ReceiveInfo&) {
        for (const auto& c : beat.counters) counters[c.name] = c.value;
      });
  Heartbeat(bus, "tester").publishNow();
  bus.handlePending();
  EXPECT_EQ(counters["unauthenticated_ROBOT_COMMAND"], 2);
}

TEST_F(AuthTest, TamperedReplayedStaleAndCrossChannelRejected) {
  Bus receiver("memq://");
  receiver.setAuthKeyFile(key_);
  std::vector<int64_t>& delivered = collect(receiver);
  Authenticator sender = Authenticator::fromKeyFile(key_);
  const auto now = [] {
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
  };
  std::vector<uint8_t> good = test_assets::encode(command(10));
  sender.sign("ROBOT_COMMAND", good.data(), static_cast<int>(good.size()), now());
  auto send = [&](const std::vector<uint8_t>& bytes) {
    receiver.raw().publish("ROBOT_COMMAND", bytes.data(), static_cast<unsigned>(bytes.size()));
    receiver.handlePending();
  };
  send(good);
  send(good);  // the same bytes again: replayed
  std::vector<uint8_t> tampered = test_assets::encode(command(11));
  sender.sign("ROBOT_COMMAND", tampered.data(), static_cast<int>(tampered.size()), now());
  tampered[20] ^= 0x01;  // a payload bit after signing
  send(tampered);
  std::vector<uint8_t> old = test_assets::encode(command(12));
  sender.sign("ROBOT_COMMAND", old.data(), static_cast<int>(old.size()),
              now() - 2 * kMaxAgeUs);  // signed long ago: stale
  send(old);
  std::vector<uint8_t> elsewhere = test_assets::encode(command(13));
  sender.sign("OTHER_COMMAND", elsewhere.data(), static_cast<int>(elsewhere.size()), now());
  send(elsewhere);  // signed for another channel
  std::vector<uint8_t> next = test_assets::encode(command(14));
  sender.sign("ROBOT_COMMAND", next.data(), static_cast<int>(next.size()), now());
  send(next);
  EXPECT_EQ(delivered, std::vector<int64_t>({10, 14}));
  EXPECT_EQ(receiver.authFailures().at("replayed_ROBOT_COMMAND"), 2);         // replay, stale
  EXPECT_EQ(receiver.authFailures().at("unauthenticated_ROBOT_COMMAND"), 2);  // tamper, channel
}

TEST_F(AuthTest, WithoutAKeyNothingIsSignedAndEverythingIsDelivered) {
  Bus plain("memq://");
  std::vector<int64_t>& delivered = collect(plain);
  plain.publish("ROBOT_COMMAND", command(1));
  Authenticator sender = Authenticator::fromKeyFile(key_);
  std::vector<uint8_t> signed_bytes = test_assets::encode(command(2));
  sender.sign("ROBOT_COMMAND", signed_bytes.data(), static_cast<int>(signed_bytes.size()), kNow);
  plain.raw().publish("ROBOT_COMMAND", signed_bytes.data(),
                      static_cast<unsigned>(signed_bytes.size()));
  plain.handlePending();
  EXPECT_EQ(delivered, std::vector<int64_t>({1, 2}));
  EXPECT_TRUE(plain.authFailures().empty());
}

TEST_F(AuthTest, EveryAuthenticatedTypeIsSignedByPublish) {
  Bus bus("memq://");
  bus.setAuthKeyFile(key_);
  int orders = 0, controls = 0;
  bus.subscribe<jolt_msgs::procman_orders_t>(
      "PROCMAN_ORDERS", [&](const jolt_msgs::procman_orders_t&, const ReceiveInfo&) { ++orders; });
  bus.subscribe<sim_control_t>("SIM_CONTROL",
                               [&](const sim_control_t&, const ReceiveInfo&) { ++controls; });
  bus.publish("PROCMAN_ORDERS", jolt_msgs::procman_orders_t{});
  bus.publish("SIM_CONTROL", sim_control_t{});
  const std::vector<uint8_t> unsigned_control = test_assets::encode(sim_control_t{});
  bus.raw().publish("SIM_CONTROL", unsigned_control.data(),
                    static_cast<unsigned>(unsigned_control.size()));
  bus.handlePending();
  EXPECT_EQ(orders, 1);
  EXPECT_EQ(controls, 1);
  EXPECT_EQ(bus.authFailures().at("unauthenticated_SIM_CONTROL"), 1);
}

// Bad values in the new fields: truncated auth bytes are undecodable; extreme session, counter
// and utime values are rejected without overflow (a MAC under the key is still required).
TEST_F(AuthTest, BadAuthFieldsAreRejected) {
  Bus bus("memq://");
  bus.setAuthKeyFile(key_);
  std::vector<int64_t>& delivered = collect(bus);
  Authenticator sender = Authenticator::fromKeyFile(key_);
  std::vector<uint8_t> bytes = test_assets::encode(command(1));
  sender.sign("ROBOT_COMMAND", bytes.data(), static_cast<int>(bytes.size()), kNow);
  const std::vector<uint8_t> truncated(bytes.begin(), bytes.end() - 10);
  bus.raw().publish("ROBOT_COMMAND", truncated.data(), static_cast<unsigned>(truncated.size()));
  for (const int64_t utime :
       {std::numeric_limits<int64_t>::min(), int64_t{-1}, std::numeric_limits<int64_t>::max()}) {
    std::vector<uint8_t> extreme = test_assets::encode(command(2));
    sender.sign("ROBOT_COMMAND", extreme.data(), static_cast<int>(extreme.size()), utime);
    bus.raw().publish("ROBOT_COMMAND", extreme.data(), static_cast<unsigned>(extreme.size()));
  }
  // A session/counter/MAC of random bytes (all 0xff): forged.
  std::vector<uint8_t> garbage = test_assets::encode(command(3));
  for (int i = 1; i <= kAuthBytes; ++i) garbage[garbage.size() - i] = 0xff;
  bus.raw().publish("ROBOT_COMMAND", garbage.data(), static_cast<unsigned>(garbage.size()));
  bus.handlePending();
  EXPECT_TRUE(delivered.empty());
  EXPECT_EQ(bus.decodeFailures().at("ROBOT_COMMAND"), 1);
  EXPECT_EQ(bus.authFailures().at("replayed_ROBOT_COMMAND"), 3);  // stale, both directions
  EXPECT_EQ(bus.authFailures().at("unauthenticated_ROBOT_COMMAND"), 1);
}

TEST_F(AuthTest, AnOlderCounterAfterANewerOneIsReplayed) {
  Authenticator receiver = Authenticator::fromKeyFile(key_);
  Authenticator sender = Authenticator::fromKeyFile(key_);
  std::vector<uint8_t> first = test_assets::encode(command(1));
  std::vector<uint8_t> second = first;
  sender.sign("C", first.data(), static_cast<int>(first.size()), kNow);
  sender.sign("C", second.data(), static_cast<int>(second.size()), kNow);
  EXPECT_EQ(receiver.verify("C", second.data(), static_cast<int>(second.size()), kNow),
            AuthVerdict::kOk);
  EXPECT_EQ(receiver.verify("C", first.data(), static_cast<int>(first.size()), kNow),
            AuthVerdict::kReplayed);  // reordered or replayed: dropped
  // Another sender with the same key has its own session and counter.
  Authenticator sender2 = Authenticator::fromKeyFile(key_);
  EXPECT_NE(sender2.session(), sender.session());
  std::vector<uint8_t> third = test_assets::encode(command(1));
  sender2.sign("C", third.data(), static_cast<int>(third.size()), kNow);
  EXPECT_EQ(receiver.verify("C", third.data(), static_cast<int>(third.size()), kNow),
            AuthVerdict::kOk);
}

}  // namespace
}  // namespace jolt::lcmio

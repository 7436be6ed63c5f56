// Regression tests for the hardened decode path (issue 22): malformed payloads with a valid
// fingerprint are counted and dropped, never thrown through LCM's handler, never allocate beyond
// what the buffer can hold, and a delivered message never keeps arrays of the previous one.
#include <gtest/gtest.h>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/task_targets_t.hpp>

#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "jolt/lcmio/bus.h"
#include "jolt/lcmio/decode.h"
#include "jolt/lcmio/heartbeat.h"
#include "jolt/test_assets/counting_allocator.h"
#include "jolt/test_assets/lcm_bytes.h"

namespace jolt::lcmio {
namespace {

using jolt_msgs::heartbeat_t;
using jolt_msgs::robot_state_t;
using jolt_msgs::task_targets_t;
using test_assets::LcmBytes;

constexpr int32_t kInt32Min = std::numeric_limits<int32_t>::min();

// A robot_state_t with `num_joints` as given and then `tail` bytes of zeros.
LcmBytes robotStateClaiming(int32_t num_joints, int tail) {
  LcmBytes bytes;
  bytes.fingerprint<robot_state_t>().i64(1000).i64(1).i32(num_joints);
  for (int i = 0; i < tail; ++i) bytes.i8(0);
  return bytes;
}

robot_state_t makeState(int64_t seq, int num_joints) {
  robot_state_t state{};
  state.utime = 1000 * seq;
  state.seq = seq;
  state.num_joints = num_joints;
  for (int i = 0; i < num_joints; ++i) {
    state.q.push_back(0.1 * i);
    state.qd.push_back(0.2 * i);
    state.tau_measured.push_back(0.3 * i);
    state.tau_commanded.push_back(0.4 * i);
  }
  return state;
}

// Publishes `bad` then a valid state on memq: the bad one is counted, the valid one delivered.
void expectCountedThenRecovers(const LcmBytes& bad, const std::string& channel = "ROBOT_STATE") {
  Bus bus("memq://");
  std::vector<robot_state_t> delivered;
  bus.subscribe<robot_state_t>(
      channel, [&](const robot_state_t& msg, const ReceiveInfo&) { delivered.push_back(msg); });
  bus.raw().publish(channel, bad.data().data(), static_cast<unsigned>(bad.size()));
  bus.publish(channel, makeState(7, 3));
  EXPECT_NO_THROW(bus.handlePending());
  ASSERT_EQ(delivered.size(), 1u);
  EXPECT_EQ(delivered[0].seq, 7);
  EXPECT_EQ(bus.decodeFailures().at(channel), 1);
}

// Defect 1: a negative array count made lcm-gen's decoder throw (vector::resize) through
// lcm_handle, killing the process.
TEST(Regression_Defect1_OnePacketKills, NegativeArrayCountIsCountedNotThrown) {
  expectCountedThenRecovers(robotStateClaiming(-1, 64));
  expectCountedThenRecovers(robotStateClaiming(kInt32Min, 64));
}

// Defect 1: a zero string length made the decoder assign size_t(-1) characters (throws).
TEST(Regression_Defect1_OnePacketKills, ZeroStringLengthIsCountedNotThrown) {
  Bus bus("memq://");
  int delivered = 0;
  bus.subscribe<heartbeat_t>("HEARTBEAT",
                             [&](const heartbeat_t&, const ReceiveInfo&) { ++delivered; });
  LcmBytes bad;
  bad.fingerprint<heartbeat_t>().i64(1).i64(2).i32(0).i32(0).i8(1).str("").i32(0);
  bus.raw().publish("HEARTBEAT", bad.data().data(), static_cast<unsigned>(bad.size()));
  heartbeat_t good{};
  good.process = "sim";
  bus.publish("HEARTBEAT", good);
  EXPECT_NO_THROW(bus.handlePending());
  EXPECT_EQ(delivered, 1);
  EXPECT_EQ(bus.decodeFailures().at("HEARTBEAT"), 1);
}

// Defect 1: a string length of INT32_MIN passed the "length > bytes left" check and made the
// decoder read ~2 GiB past the buffer.
TEST(Regression_Defect1_OnePacketKills, Int32MinStringLengthIsCountedNotRead) {
  Bus bus("memq://");
  int delivered = 0;
  bus.subscribe<heartbeat_t>("HEARTBEAT",
                             [&](const heartbeat_t&, const ReceiveInfo&) { ++delivered; });
  LcmBytes bad;
  bad.fingerprint<heartbeat_t>().i64(1).i64(2).i32(kInt32Min);
  for (int i = 0; i < 32; ++i) bad.i8('x');
  bus.raw().publish("HEARTBEAT", bad.data().data(), static_cast<unsigned>(bad.size()));
  EXPECT_NO_THROW(bus.handlePending());
  EXPECT_EQ(delivered, 0);
  EXPECT_EQ(bus.decodeFailures().at("HEARTBEAT"), 1);
}

// Defect 4: a 40-byte ROBOT_STATE claiming 1e8 joints made the controller allocate 800 MB
// before finding the buffer short. Nothing larger than the buffer may be allocated.
TEST(Regression_Defect4_HugeJointCount,
     FortyByteStateClaimingHundredMillionJointsAllocatesNothing) {
  const LcmBytes bad = robotStateClaiming(100'000'000, 12);
  ASSERT_EQ(bad.size(), 40);
  Bus bus("memq://");
  int delivered = 0;
  bus.subscribe<robot_state_t>("ROBOT_STATE",
                               [&](const robot_state_t&, const ReceiveInfo&) { ++delivered; });
  bus.raw().publish("ROBOT_STATE", bad.data().data(), static_cast<unsigned>(bad.size()));
  // The oracle is the largest single allocation (counting_allocator.h), not a count of zero:
  // memq delivery allocates LCM's own small receive buffers on the way.
  g_largest_allocation = 0;
  g_count_allocations = true;
  bus.handlePending();
  g_count_allocations = false;
  EXPECT_EQ(delivered, 0);
  EXPECT_EQ(bus.decodeFailures().at("ROBOT_STATE"), 1);
  constexpr size_t kBound = 64 * 1024;  // LCM's own receive buffers are far below this
  EXPECT_LT(g_largest_allocation.load(), kBound);
}

// decode.h's steady state: a reused object keeps its arrays' capacity, so the stream's next
// ROBOT_STATE of the same size decodes without touching the heap (the 1 kHz state path), counted
// with the malloc family too.
TEST(DecodeSteadyState, TheNextStateOfTheSameSizeDoesNotAllocate) {
  constexpr int kJoints = 7;
  constexpr int kStates = 10;
  std::vector<std::vector<uint8_t>> buffers;
  for (int seq = 1; seq <= kStates; ++seq) {
    const robot_state_t state = makeState(seq, kJoints);
    buffers.emplace_back(state.getEncodedSize());
    ASSERT_EQ(state.encode(buffers.back().data(), 0, static_cast<int>(buffers.back().size())),
              static_cast<int>(buffers.back().size()));
  }
  robot_state_t received{};
  ASSERT_TRUE(decode(buffers[0].data(), static_cast<int64_t>(buffers[0].size()), received));
  int decoded = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (int i = 1; i < kStates; ++i) {
    decoded += decode(buffers[i].data(), static_cast<int64_t>(buffers[i].size()), received).ok;
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(decoded, kStates - 1);
  EXPECT_EQ(received.seq, kStates);
  ASSERT_EQ(received.q.size(), static_cast<size_t>(kJoints));
  EXPECT_DOUBLE_EQ(received.tau_commanded[kJoints - 1], 0.4 * (kJoints - 1));
}

// A message decoded into the object of the previous one kept that one's arrays where the new
// count was 0 (lcm-gen skips resize for empty arrays): every delivered message must be exactly
// what was received.
TEST(Regression_StaleArrays, EmptyArraysAfterFullOnesAreEmpty) {
  Bus bus("memq://");
  std::vector<robot_state_t> delivered;
  bus.subscribe<robot_state_t>("ROBOT_STATE", [&](const robot_state_t& msg, const ReceiveInfo&) {
    delivered.push_back(msg);
  });
  bus.publish("ROBOT_STATE", makeState(1, 7));
  bus.publish("ROBOT_STATE", makeState(2, 0));
  bus.handlePending();
  ASSERT_EQ(delivered.size(), 2u);
  EXPECT_EQ(delivered[1].num_joints, 0);
  EXPECT_TRUE(delivered[1].q.empty()) << delivered[1].q.size() << " stale positions";
  EXPECT_TRUE(delivered[1].qd.empty());
  EXPECT_TRUE(delivered[1].tau_measured.empty());
  EXPECT_TRUE(delivered[1].tau_commanded.empty());
}

TEST(Regression_StaleArrays, NestedArraysAreFresh) {
  Bus bus("memq://");
  std::vector<task_targets_t> delivered;
  bus.subscribe<task_targets_t>("TASK_TARGETS", [&](const task_targets_t& msg, const ReceiveInfo&) {
    delivered.push_back(msg);
  });
  task_targets_t first{};
  first.num_targets = 1;
  first.targets.resize(1);
  first.targets[0].task = "ee";
  first.targets[0].num_position = 3;
  first.targets[0].position = {1, 2, 3};
  task_targets_t second{};
  second.num_targets = 1;
  second.targets.resize(1);
  second.targets[0].task = "ee";
  bus.publish("TASK_TARGETS", first);
  bus.publish("TASK_TARGETS", second);
  bus.handlePending();
  ASSERT_EQ(delivered.size(), 2u);
  ASSERT_EQ(delivered[1].targets.size(), 1u);
  EXPECT_TRUE(delivered[1].targets[0].position.empty())
      << delivered[1].targets[0].position.size() << " stale target positions";
}

// --- lcmio::decode, the path every process uses -------------------------------------------

// Every type: a default message and one with filled arrays decode to what was encoded; every
// strict prefix and the message with a trailing byte are rejected (oracle: the encoder).
TEST(Decode, EveryTypeRoundTripsAndEveryTruncationIsRejected) {
  int types = 0;
  lcm_schema::forEachType([&](auto* tag) {
    using Msg = std::remove_pointer_t<decltype(tag)>;
    ++types;
    Msg msg{};
    const std::vector<uint8_t> bytes = test_assets::encode(msg);
    Msg decoded{};
    const DecodeResult ok = decode(bytes.data(), static_cast<int64_t>(bytes.size()), decoded);
    EXPECT_TRUE(ok) << lcm_schema::kTypes[lcm_schema::Of<Msg>::kIndex].name << ": " << ok.reason;
    EXPECT_EQ(test_assets::encode(decoded), bytes);
    for (size_t n = 0; n < bytes.size(); ++n) {
      EXPECT_FALSE(validate<Msg>(bytes.data(), static_cast<int64_t>(n)))
          << lcm_schema::kTypes[lcm_schema::Of<Msg>::kIndex].name << " cut at " << n;
    }
    std::vector<uint8_t> longer = bytes;
    longer.push_back(0);
    EXPECT_FALSE(validate<Msg>(longer.data(), static_cast<int64_t>(longer.size())));
  });
  EXPECT_EQ(types, lcm_schema::kNumTypes);
}

TEST(Decode, NamesTheFieldAndTheBadValue) {
  const LcmBytes negative = robotStateClaiming(-5, 8);
  robot_state_t msg{};
  DecodeResult result = decode(negative.data().data(), negative.size(), msg);
  EXPECT_FALSE(result);
  EXPECT_EQ(result.reason, "robot_state_t.q: count num_joints = -5 < 0");
  const LcmBytes huge = robotStateClaiming(100'000'000, 12);
  result = decode(huge.data().data(), huge.size(), msg);
  EXPECT_EQ(result.reason, "robot_state_t.q: 100000000 elements of >= 8 bytes, 12 bytes left");
  LcmBytes string_min;
  string_min.fingerprint<heartbeat_t>().i64(1).i64(2).i32(kInt32Min);
  heartbeat_t beat{};
  result = decode(string_min.data().data(), string_min.size(), beat);
  EXPECT_EQ(result.reason,
            "heartbeat_t.process: string length -2147483648 < 1 (it counts the NUL)");
  const LcmBytes wrong_type = LcmBytes().fingerprint<heartbeat_t>().i64(0);
  result = decode(wrong_type.data().data(), wrong_type.size(), msg);
  EXPECT_NE(result.reason.find("is not robot_state_t's"), std::string::npos) << result.reason;
}

TEST(Decode, NestedFailuresNameThePath) {
  LcmBytes bad;
  bad.fingerprint<task_targets_t>().i64(1).i64(2).str("mpc").i32(2);
  bad.str("ee").i32(0).i32(0);        // targets[0]: fine
  bad.str("posture").i32(-3).i32(0);  // targets[1]: negative num_position
  task_targets_t msg{};
  const DecodeResult result = decode(bad.data().data(), bad.size(), msg);
  EXPECT_EQ(result.reason,
            "task_targets_t.targets[1]: task_target_t.position: count num_position = -3 < 0");
}

TEST(Decode, StringsMustEndInTheirOnlyNul) {
  const char embedded[] = {'a', 0, 'b', 0};
  LcmBytes bad;
  bad.fingerprint<heartbeat_t>().i64(1).i64(2).i32(4).bytes(embedded, 4);
  heartbeat_t msg{};
  EXPECT_EQ(decode(bad.data().data(), bad.size(), msg).reason,
            "heartbeat_t.process: string holds a NUL at byte 1 of 4");
  const char unterminated[] = {'a', 'b', 'c'};
  LcmBytes bad2;
  bad2.fingerprint<heartbeat_t>().i64(1).i64(2).i32(3).bytes(unterminated, 3);
  EXPECT_EQ(decode(bad2.data().data(), bad2.size(), msg).reason,
            "heartbeat_t.process: string of length 3 does not end in a NUL");
}

// The robot's joint count caps num_joints wherever it sizes an array, even when the buffer
// would hold the elements.
TEST(Decode, LimitsCapNamedCounts) {
  const std::vector<uint8_t> eight = test_assets::encode(makeState(1, 8));
  robot_state_t msg{};
  const DecodeLimits seven = DecodeLimits().limit("num_joints", 7);
  EXPECT_EQ(decode(eight.data(), static_cast<int64_t>(eight.size()), msg, seven).reason,
            "robot_state_t.q: count num_joints = 8 exceeds the limit 7");
  const std::vector<uint8_t> ok = test_assets::encode(makeState(1, 7));
  EXPECT_TRUE(decode(ok.data(), static_cast<int64_t>(ok.size()), msg, seven));
  DecodeLimits any;
  any.max_count = 2;
  EXPECT_FALSE(decode(ok.data(), static_cast<int64_t>(ok.size()), msg, any));
}

// A failed message leaves the object untouched (validation runs before decoding).
TEST(Decode, FailureLeavesTheMessageAsItWas) {
  const std::vector<uint8_t> good = test_assets::encode(makeState(3, 2));
  robot_state_t msg{};
  ASSERT_TRUE(decode(good.data(), static_cast<int64_t>(good.size()), msg));
  const LcmBytes bad = robotStateClaiming(-1, 8);
  EXPECT_FALSE(decode(bad.data().data(), bad.size(), msg));
  EXPECT_EQ(msg.seq, 3);
  EXPECT_EQ(msg.q.size(), 2u);
}

TEST(Bus, HandlerExceptionsReachTheCallerAndLcmKeepsWorking) {
  Bus bus("memq://");
  int calls = 0;
  bus.subscribe<robot_state_t>("ROBOT_STATE", [&](const robot_state_t& msg, const ReceiveInfo&) {
    ++calls;
    if (msg.seq == 1) throw std::runtime_error("handler failed");
  });
  bus.publish("ROBOT_STATE", makeState(1, 1));
  EXPECT_THROW(bus.handleOnce(std::chrono::milliseconds(10)), std::runtime_error);
  bus.publish("ROBOT_STATE", makeState(2, 1));
  EXPECT_TRUE(bus.handleOnce(std::chrono::milliseconds(10)));
  EXPECT_EQ(calls, 2);
}

// lcm-gen's encoder trusts the counts: publishing 7 joints with 3 positions read past the vector.
TEST(Bus, PublishRefusesArraysThatDisagreeWithTheirCounts) {
  Bus bus("memq://");
  robot_state_t state = makeState(1, 3);
  state.num_joints = 7;
  try {
    bus.publish("ROBOT_STATE", state);
    ADD_FAILURE() << "an inconsistent message was published";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("robot_state_t.q has a size other than its count"),
              std::string::npos)
        << error.what();
  }
  task_targets_t targets{};
  targets.num_targets = 1;
  targets.targets.resize(1);
  targets.targets[0].num_velocity = 2;  // velocity and acceleration empty
  EXPECT_THROW(bus.publish("TASK_TARGETS", targets), std::invalid_argument);
}

TEST(Heartbeat, CarriesUndecodableCountsPerChannel) {
  Bus bus("memq://");
  bus.subscribe<robot_state_t>("ROBOT_STATE", [](const robot_state_t&, const ReceiveInfo&) {});
  bus.subscribe<task_targets_t>("TASK_TARGETS", [](const task_targets_t&, const ReceiveInfo&) {});
  std::vector<heartbeat_t> beats;
  bus.subscribe<heartbeat_t>(
      "HEARTBEAT", [&](const heartbeat_t& msg, const ReceiveInfo&) { beats.push_back(msg); });
  EXPECT_EQ(bus.decodeFailures().at("TASK_TARGETS"), 0);  // listed from the subscription on
  const LcmBytes bad = robotStateClaiming(-1, 8);
  for (int i = 0; i < 3; ++i) {
    bus.raw().publish("ROBOT_STATE", bad.data().data(), static_cast<unsigned>(bad.size()));
  }
  bus.handlePending();
  EXPECT_EQ(bus.lastDecodeFailure("ROBOT_STATE"), "robot_state_t.q: count num_joints = -1 < 0");
  Heartbeat heartbeat(bus, "tester");
  heartbeat.publishNow();
  bus.handlePending();
  ASSERT_EQ(beats.size(), 1u);
  std::map<std::string, int64_t> counters;
  for (const auto& counter : beats[0].counters) counters[counter.name] = counter.value;
  EXPECT_EQ(counters["undecodable_ROBOT_STATE"], 3);
  EXPECT_EQ(counters.count("undecodable_TASK_TARGETS"), 0u);  // none failed: not reported
}

}  // namespace
}  // namespace jolt::lcmio

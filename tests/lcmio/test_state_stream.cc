// StateStreamGuard (jolt/lcmio/state_stream.h): which ROBOT_STATEs a consumer acts on.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "jolt/lcmio/state_stream.h"

namespace jolt::lcmio {
namespace {

using Verdict = StateStreamGuard::Verdict;

StreamStamp at(int64_t seq, int64_t session = 1) { return {session, seq, seq * 1000}; }

// Checks and, when the verdict is acted on, commits (as the controller does).
Verdict feed(StateStreamGuard& guard, const StreamStamp& stamp) {
  const Verdict verdict = guard.check(stamp);
  if (verdict == Verdict::kNext || verdict == Verdict::kResync) guard.commit(stamp);
  return verdict;
}

TEST(StateStreamGuard, ClassifiesEachKindOfState) {
  StateStreamGuard guard;
  EXPECT_EQ(feed(guard, at(5)), Verdict::kResync);  // the first state
  EXPECT_EQ(feed(guard, at(6)), Verdict::kNext);
  EXPECT_EQ(feed(guard, at(6)), Verdict::kRepeat);
  EXPECT_EQ(feed(guard, at(9)), Verdict::kNext);  // states missed: still the stream
  EXPECT_EQ(feed(guard, at(8)), Verdict::kRejectOutOfOrder);
  EXPECT_EQ(feed(guard, {1, 10, 9000}), Verdict::kRejectStaleUtime);
  EXPECT_EQ(feed(guard, {1, 9, 9500}), Verdict::kRejectOutOfOrder);  // same seq, other utime
  EXPECT_EQ(feed(guard, at(1010)), Verdict::kRejectSeqJump);
  EXPECT_EQ(feed(guard, {1, 10, 9000 + 1'000'001}), Verdict::kRejectUtimeJump);
  EXPECT_EQ(feed(guard, at(10, 2)), Verdict::kRejectNewSession);
  // Extremes do not overflow.
  EXPECT_EQ(feed(guard, {1, std::numeric_limits<int64_t>::max(), 11000}), Verdict::kRejectSeqJump);
  EXPECT_EQ(feed(guard, {1, std::numeric_limits<int64_t>::min(), 11000}),
            Verdict::kRejectOutOfOrder);
  EXPECT_EQ(feed(guard, {1, 10, std::numeric_limits<int64_t>::max()}), Verdict::kRejectUtimeJump);
  EXPECT_EQ(feed(guard, at(10)), Verdict::kNext) << "the stream goes on from the anchor";
  EXPECT_EQ(guard.anchor().seq, 10);
}

TEST(StateStreamGuard, ResynchronisesOnAConfirmedCandidate) {
  StateStreamGuard guard;
  for (int64_t seq = 0; seq < 100; ++seq) feed(guard, at(seq, 7));
  // A new session (restart: seq from 0) is confirmed by its next state.
  EXPECT_EQ(feed(guard, at(0, 8)), Verdict::kRejectNewSession);
  EXPECT_EQ(feed(guard, at(1, 8)), Verdict::kResync);
  EXPECT_TRUE(guard.sessionChanged());
  EXPECT_EQ(feed(guard, at(2, 8)), Verdict::kNext);
  // Within a session: a jump confirmed by its next state, or the candidate re-sent.
  EXPECT_EQ(feed(guard, at(50'000, 8)), Verdict::kRejectSeqJump);
  EXPECT_EQ(feed(guard, at(50'001, 8)), Verdict::kResync);
  EXPECT_FALSE(guard.sessionChanged());
  EXPECT_EQ(feed(guard, at(0, 8)), Verdict::kRejectOutOfOrder);
  EXPECT_EQ(feed(guard, at(0, 8)), Verdict::kResync);
  // A candidate that the real stream does not confirm is replaced, never adopted.
  EXPECT_EQ(feed(guard, at(1'000'000'000, 8)), Verdict::kRejectSeqJump);
  EXPECT_EQ(feed(guard, at(1, 8)), Verdict::kNext);
  EXPECT_EQ(feed(guard, at(1'000'000'001, 8)), Verdict::kRejectSeqJump)
      << "the candidate was dropped when the stream went on";
  guard.reset();
  EXPECT_EQ(feed(guard, at(3, 9)), Verdict::kResync);
}

TEST(StateStreamGuard, NamesReasonsAndStamps) {
  StateStreamGuard guard;
  feed(guard, at(5));
  const StreamStamp spoofed{1, 1'000'000'000'000, 5000};
  const Verdict verdict = guard.check(spoofed);
  EXPECT_STREQ(StateStreamGuard::reasonName(verdict), "stale_utime");
  EXPECT_EQ(guard.describe(verdict, spoofed),
            "stale_utime: session 1 seq 1000000000000 utime 5000 after session 1 seq 5 utime "
            "5000");
  EXPECT_TRUE(StateStreamGuard::isReject(verdict));
  EXPECT_FALSE(StateStreamGuard::isReject(Verdict::kResync));
}

}  // namespace
}  // namespace jolt::lcmio

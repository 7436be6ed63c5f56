// Plausibility of a ROBOT_STATE stream for its consumers (controller, planner): which states to
// act on, so that one spoofed or corrupted state cannot lock a consumer out of the real stream,
// and a restarted simulator or driver (a new session) is followed at once.
//
// A state is (session_id, seq, utime). The guard keeps the anchor, the last state the consumer
// acted on. A state is
//   - kNext: same session as the anchor, 1 <= seq - anchor.seq <= max_seq_jump and
//     0 < utime - anchor.utime <= max_utime_jump_us (the normal stream, with a few states missed);
//   - kRepeat: the anchor itself again (same session, seq and utime: a lock-step re-publish);
//   - kResync: the first state, or a state that continues plausibly (as kNext) from the
//     candidate, the last implausible state far from the anchor (another session, or seq / utime
//     more than the window away in either direction), or that candidate re-sent: a new session
//     (the publisher restarted; sessionChanged()) or, within a session, a genuine jump (the
//     consumer stalled; the publisher restarted with the same id). Costs one state, whose
//     answer is skipped.
//   - otherwise implausible (Verdict::kReject*): not acted on, counted by the caller, and kept as
//     the candidate if it is far from the anchor. A single spoofed state (seq 1e12, utime 1e15,
//     another session) is rejected and the real stream, which continues from the anchor, is
//     accepted right after it. A late or duplicated packet near the anchor (a few states back)
//     is dropped and never becomes a candidate: a publisher restarted with the same id less
//     than the window after its start is followed once its seq passes the anchor (<= 1 s).
// Only commit() moves the anchor, so a state the consumer rejects for another reason (non-finite
// values) leaves the stream where it was.
#pragma once

#include <cstdint>
#include <string>

namespace jolt::lcmio {

struct StateStreamOptions {
  int64_t max_seq_jump = 1000;            // states (1 s at 1 kHz)
  int64_t max_utime_jump_us = 1'000'000;  // [us]
};

struct StreamStamp {
  int64_t session_id = 0;
  int64_t seq = 0;
  int64_t utime = 0;
};

class StateStreamGuard {
 public:
  enum class Verdict {
    kNext,
    kRepeat,
    kResync,
    kRejectOutOfOrder,  // same session, seq went back (or the same seq with another utime)
    kRejectStaleUtime,  // same session, seq advances but utime does not
    kRejectSeqJump,     // same session, seq ahead by more than max_seq_jump
    kRejectUtimeJump,   // same session, utime ahead by more than max_utime_jump_us
    kRejectNewSession,  // another session, not confirmed yet
  };

  explicit StateStreamGuard(StateStreamOptions options = {}) : options_(options) {}

  // Classifies `stamp` against the anchor; an implausible stamp becomes the candidate.
  Verdict check(const StreamStamp& stamp);
  // Makes `stamp` the anchor (call after acting on a kNext / kResync state).
  void commit(const StreamStamp& stamp);
  // Forgets anchor and candidate: the next state is a kResync.
  void reset();

  bool hasAnchor() const { return has_anchor_; }
  const StreamStamp& anchor() const { return anchor_; }
  // After a kResync: whether the session differs from the previous anchor's.
  bool sessionChanged() const { return session_changed_; }
  const StateStreamOptions& options() const { return options_; }

  static bool isReject(Verdict verdict) { return verdict >= Verdict::kRejectOutOfOrder; }
  // Counter suffix: "out_of_order", "stale_utime", "seq_jump", "utime_jump", "new_session".
  static const char* reasonName(Verdict verdict);
  // One line naming the stamp and the anchor, for status texts.
  std::string describe(Verdict verdict, const StreamStamp& stamp) const;

 private:
  bool follows(const StreamStamp& from, const StreamStamp& to) const;
  bool far(const StreamStamp& stamp) const;  // from the anchor, beyond the window

  StateStreamOptions options_;
  StreamStamp anchor_, candidate_;
  bool has_anchor_ = false, has_candidate_ = false, session_changed_ = false;
};

}  // namespace jolt::lcmio

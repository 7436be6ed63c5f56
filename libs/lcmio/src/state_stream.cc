#include "jolt/lcmio/state_stream.h"

namespace jolt::lcmio {

namespace {

// |a - b| without overflow.
uint64_t distance(int64_t a, int64_t b) {
  return a >= b ? static_cast<uint64_t>(a) - static_cast<uint64_t>(b)
                : static_cast<uint64_t>(b) - static_cast<uint64_t>(a);
}

}  // namespace

bool StateStreamGuard::far(const StreamStamp& stamp) const {
  return stamp.session_id != anchor_.session_id ||
         distance(stamp.seq, anchor_.seq) > static_cast<uint64_t>(options_.max_seq_jump) ||
         distance(stamp.utime, anchor_.utime) > static_cast<uint64_t>(options_.max_utime_jump_us);
}

bool StateStreamGuard::follows(const StreamStamp& from, const StreamStamp& to) const {
  if (to.session_id != from.session_id) return false;
  // Differences of arbitrary int64 stamps can overflow: compare in unsigned arithmetic only
  // after the ordering is known.
  if (to.seq <= from.seq || to.utime <= from.utime) return false;
  const uint64_t seq_step = static_cast<uint64_t>(to.seq) - static_cast<uint64_t>(from.seq);
  const uint64_t utime_step = static_cast<uint64_t>(to.utime) - static_cast<uint64_t>(from.utime);
  return seq_step <= static_cast<uint64_t>(options_.max_seq_jump) &&
         utime_step <= static_cast<uint64_t>(options_.max_utime_jump_us);
}

StateStreamGuard::Verdict StateStreamGuard::check(const StreamStamp& stamp) {
  auto same = [](const StreamStamp& a, const StreamStamp& b) {
    return a.session_id == b.session_id && a.seq == b.seq && a.utime == b.utime;
  };
  if (!has_anchor_) return Verdict::kResync;
  if (same(stamp, anchor_)) return Verdict::kRepeat;
  if (follows(anchor_, stamp)) return Verdict::kNext;
  if (has_candidate_ && (same(stamp, candidate_) || follows(candidate_, stamp))) {
    return Verdict::kResync;
  }
  // Only a state far from the anchor can start another stream; a late or duplicated packet of
  // this one (near, but not after the anchor) is just dropped.
  if (far(stamp)) {
    candidate_ = stamp;
    has_candidate_ = true;
  }
  if (stamp.session_id != anchor_.session_id) return Verdict::kRejectNewSession;
  if (stamp.seq <= anchor_.seq) return Verdict::kRejectOutOfOrder;
  if (stamp.utime <= anchor_.utime) return Verdict::kRejectStaleUtime;
  if (static_cast<uint64_t>(stamp.seq) - static_cast<uint64_t>(anchor_.seq) >
      static_cast<uint64_t>(options_.max_seq_jump)) {
    return Verdict::kRejectSeqJump;
  }
  return Verdict::kRejectUtimeJump;
}

void StateStreamGuard::commit(const StreamStamp& stamp) {
  session_changed_ = has_anchor_ && stamp.session_id != anchor_.session_id;
  anchor_ = stamp;
  has_anchor_ = true;
  has_candidate_ = false;
}

void StateStreamGuard::reset() {
  has_anchor_ = false;
  has_candidate_ = false;
  session_changed_ = false;
}

const char* StateStreamGuard::reasonName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kRejectOutOfOrder:
      return "out_of_order";
    case Verdict::kRejectStaleUtime:
      return "stale_utime";
    case Verdict::kRejectSeqJump:
      return "seq_jump";
    case Verdict::kRejectUtimeJump:
      return "utime_jump";
    case Verdict::kRejectNewSession:
      return "new_session";
    case Verdict::kNext:
      return "next";
    case Verdict::kRepeat:
      return "repeat";
    case Verdict::kResync:
      return "resync";
  }
  return "?";
}

std::string StateStreamGuard::describe(Verdict verdict, const StreamStamp& stamp) const {
  std::string text = std::string(reasonName(verdict)) + ": session " +
                     std::to_string(stamp.session_id) + " seq " + std::to_string(stamp.seq) +
                     " utime " + std::to_string(stamp.utime);
  if (has_anchor_) {
    text += " after session " + std::to_string(anchor_.session_id) + " seq " +
            std::to_string(anchor_.seq) + " utime " + std::to_string(anchor_.utime);
  }
  if (verdict == Verdict::kRejectNewSession) text += " (accepted once its next state follows)";
  return text;
}

}  // namespace jolt::lcmio

// Typed LCM publish/subscribe for jolt processes, with sub-millisecond handling timeouts and
// counting of messages that fail to decode. The only place processes touch the LCM API.
//
// Robustness (issue 22): typed subscriptions decode through lcmio::decode (decode.h), which
// validates every count and length against the buffer before anything is allocated, so no
// payload on any channel can throw, abort or over-read in a handler; a rejected payload is
// dropped and counted per channel (decodeFailures(), published by Heartbeat as
// `undecodable_<channel>`). An exception a handler throws is held and rethrown by handleOnce()
// after lcm_handle() returns, never unwound through LCM's C frames.
//
// Authenticated commands (auth.h, docs/security.md): with a key ($JOLT_AUTH_KEY_FILE, which
// jolt-procman sets for its children, or setAuthKeyFile), publish() signs ROBOT_COMMAND-like
// types (those ending in `auth_t auth`) and subscribe() delivers them only if they verify;
// rejected ones are counted per channel (authFailures(): `unauthenticated_<channel>` for
// unsigned or forged, `replayed_<channel>` for replayed or stale). Without a key nothing is
// signed and every well-formed message is delivered.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "jolt/lcmio/auth.h"
#include "jolt/lcmio/decode.h"

namespace jolt::lcmio {

// The URL jolt uses unless told otherwise: multicast that never leaves the machine (ttl=0).
inline constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

// Resolves the LCM URL: `configured` if non-empty, else $LCM_DEFAULT_URL if set, else
// kDefaultUrl. For a udpm URL the whole query is checked: every option must be NAME=VALUE, one of
// ttl (0..255) and recv_buf_size (> 0), given once (LCM would silently use the last of two, so
// `?ttl=0&ttl=1` is refused as ambiguous). Throws std::invalid_argument naming the URL and the
// option when it is not, or when the ttl is not 0 and `allow_remote` is false, so traffic cannot
// leave the machine by accident.
std::string resolveUrl(const std::string& configured = "", bool allow_remote = false);

// `url` with a kernel receive buffer of `bytes` for udpm URLs (LCM's recv_buf_size option),
// unless the URL already sets one. For subscribers to busy channels (the logger): the default
// socket buffer (~200 KiB) overflows within milliseconds at 1 kHz when the process is
// descheduled. The kernel caps it at net.core.rmem_max.
std::string withReceiveBuffer(const std::string& url, int bytes);
// "" when net.core.rmem_max lets a udpm `url` have a `bytes` receive buffer (or the URL is not
// udpm, or the limit cannot be read), else a warning naming the limit and the sysctl to raise it.
std::string receiveBufferWarning(const std::string& url, int bytes);

// Metadata of one received message.
struct ReceiveInfo {
  std::string channel;
  int64_t receive_utime = 0;  // LCM receive time stamp [us, wall clock]
  int32_t size = 0;           // encoded size [bytes]
};

class Bus {
 public:
  // Connects to `url` (resolved with resolveUrl). Throws std::runtime_error naming the URL when
  // LCM cannot be initialised (e.g. no multicast route: see tools/netcheck), or naming the key
  // file when $JOLT_AUTH_KEY_FILE is set but the key cannot be loaded.
  explicit Bus(const std::string& url = "", bool allow_remote = false);
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;

  const std::string& url() const { return url_; }

  // Signs and verifies authenticated types with the key in `path` (replaces any key from the
  // environment). Throws std::runtime_error naming the path if it cannot be loaded.
  void setAuthKeyFile(const std::string& path);
  bool hasAuthKey() const { return authenticator_ != nullptr; }

  // Publishes `msg` (an lcm-gen type) on `channel`, signed if it is an authenticated type and
  // the bus has a key. Throws std::invalid_argument naming the array if an array's size differs
  // from its count field (lcm-gen's encoder would read past it), std::runtime_error if encoding
  // or sending fails.
  template <class Msg>
  void publish(const std::string& channel, const Msg& msg);

  // Calls `handler` for every message on `channel` (an exact name or an LCM regex) that decodes
  // as Msg within `limits` (decode.h). Messages that fail to decode are dropped and counted in
  // decodeFailures(). The message passed to `handler` is exactly the one received (no array
  // of an earlier message survives); it is reused for the next message, so copy what you keep.
  template <class Msg>
  void subscribe(const std::string& channel,
                 std::function<void(const Msg&, const ReceiveInfo&)> handler,
                 DecodeLimits limits = {});

  // Raw subscription (the logger, the spy-like tools): the undecoded bytes.
  // `queue_capacity`: messages LCM queues for this subscription between handle() calls before
  // it drops the oldest (LCM's default is 30; a recorder of every channel needs far more).
  void subscribeRaw(const std::string& channel,
                    std::function<void(const void* data, int size, const ReceiveInfo&)> handler,
                    int queue_capacity = kDefaultQueueCapacity);
  static constexpr int kDefaultQueueCapacity = 30;

  // Waits up to `timeout` for one message and dispatches it. Returns true if one was handled,
  // false on timeout. Throws std::runtime_error if LCM reports an error, and rethrows what a
  // handler threw (after LCM returned).
  bool handleOnce(std::chrono::microseconds timeout);

  // Dispatches every message that arrives before `deadline` (steady clock). Returns the count.
  int handleUntil(std::chrono::steady_clock::time_point deadline);

  // Dispatches what is already queued without waiting. Returns the count.
  int handlePending();

  // Messages dropped because they failed to decode, per channel. Every channel a typed
  // subscription names exactly (not a regex) is listed from the subscription on, at 0.
  const std::map<std::string, int64_t>& decodeFailures() const { return decode_failures_; }
  int64_t totalDecodeFailures() const;
  // Why the last message on `channel` was dropped ("" if none was).
  std::string lastDecodeFailure(const std::string& channel) const;

  // Authenticated messages rejected, per channel, by counter name (`unauthenticated_<channel>`,
  // `replayed_<channel>`); only channels with a rejection appear.
  const std::map<std::string, int64_t>& authFailures() const { return auth_failures_; }

  // Counts a message on `channel` that a subscriber rejected as malformed after its own
  // checks (the same counter as decode failures: `undecodable_<channel>` in the heartbeat).
  // Prints the reason to stderr for the 1st, 10th, 100th, ... failure on the channel.
  void countDecodeFailure(const std::string& channel, const std::string& reason);

  lcm::LCM& raw() { return lcm_; }

 private:
  void publishEncoded(const std::string& channel, std::vector<uint8_t>& encoded, bool sign);
  // True if the (validated) encoding verifies, or the bus has no key; else counts the failure.
  bool verified(const std::string& channel, const void* data, int size);

  std::string url_;
  lcm::LCM lcm_;
  std::unique_ptr<Authenticator> authenticator_;
  std::vector<uint8_t> publish_buffer_;  // reused: signing allocates nothing at steady state
  std::map<std::string, int64_t> auth_failures_;
  std::map<std::string, int64_t> decode_failures_;
  std::map<std::string, std::string> last_decode_failure_;
  // What a handler threw during lcm_.handle(), rethrown once LCM has returned.
  std::exception_ptr handler_exception_;
  // LCM 1.3 takes no closures; this adapts one to its function-plus-context subscription
  // (LCM::subscribeFunction). Not its member-function form: GCC 12 miscompiles that form's
  // dispatch, `(subs->handler->*subs->handlerMethod)(...)` in lcm-cpp-impl.hpp, under
  // -fsanitize=vptr (a false "invalid vptr" report, or a crash; issue 22 defect 7).
  struct RawHandler {
    Bus* bus;
    std::function<void(const void*, int, const ReceiveInfo&)> callback;
    static void onMessage(const lcm::ReceiveBuffer* buffer, const std::string& channel,
                          RawHandler* self);
  };
  // Owned here so the handlers live as long as the subscriptions.
  std::vector<std::unique_ptr<RawHandler>> handlers_;
};

template <class Msg>
void Bus::publish(const std::string& channel, const Msg& msg) {
  // lcm-gen's encoder trusts the count fields: a vector shorter than its count is read past.
  if (const std::string bad = lcm_schema::Of<Msg>::mismatchedCount(msg); !bad.empty()) {
    throw std::invalid_argument(std::string("lcmio: publish on channel '") + channel +
                                "': " + lcm_schema::kTypes[lcm_schema::Of<Msg>::kIndex].name + "." +
                                bad + " has a size other than its count field");
  }
  if constexpr (IsAuthenticated<Msg>::value) {
    static_assert(lcm_schema::lastFieldIs(lcm_schema::Of<Msg>::kIndex, "auth"),
                  "an authenticated type must end with its auth_t field");
    const int size = msg.getEncodedSize();
    publish_buffer_.resize(static_cast<size_t>(size < 0 ? 0 : size));
    if (size < 0 || msg.encode(publish_buffer_.data(), 0, size) != size) {
      throw std::runtime_error("lcmio: encoding for channel '" + channel + "' failed");
    }
    publishEncoded(channel, publish_buffer_, authenticator_ != nullptr);
    return;
  }
  const int status = lcm_.publish(channel, &msg);
  if (status != 0) {
    throw std::runtime_error("lcmio: publish on channel '" + channel + "' failed (status " +
                             std::to_string(status) + ", url " + url_ + ")");
  }
}

template <class Msg>
void Bus::subscribe(const std::string& channel,
                    std::function<void(const Msg&, const ReceiveInfo&)> handler,
                    DecodeLimits limits) {
  // Decode here rather than through LCM's typed subscribe (lcm-gen's decoder on unchecked
  // input, failures printed and forgotten). One message object per subscription, its arrays
  // emptied by decode() before each message: no allocation at steady state.
  if (channel.find_first_of(".*+?[](){}|^$\\") == std::string::npos) decode_failures_[channel];
  auto message = std::make_shared<Msg>();
  subscribeRaw(channel, [this, handler, message, limits = std::move(limits)](
                            const void* data, int size, const ReceiveInfo& info) {
    const DecodeResult result = decode(data, size, *message, limits);
    if (!result) {
      countDecodeFailure(info.channel, result.reason);
      return;
    }
    if constexpr (IsAuthenticated<Msg>::value) {
      if (!verified(info.channel, data, size)) return;
    }
    handler(*message, info);
  });
}

}  // namespace jolt::lcmio

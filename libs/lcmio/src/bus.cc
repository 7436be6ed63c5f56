#include "jolt/lcmio/bus.h"

#include <sys/select.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <map>
#include <utility>

namespace jolt::lcmio {
namespace {

// 1st, 10th, 100th, ...: a flood of bad packets must not flood the output log too.
bool isPowerOfTen(int64_t count) {
  int64_t power = 1;
  while (power < count && power <= std::numeric_limits<int64_t>::max() / 10) power *= 10;
  return count == power;
}

}  // namespace

namespace {

// The options LCM 1.3's udpm provider reads (lcm_udpm.c); it ignores any other with a warning,
// and of an option given twice it keeps the last one.
constexpr const char* kUdpmOptions[] = {"ttl", "recv_buf_size"};
constexpr int64_t kMaxTtl = 255;                  // IP_MULTICAST_TTL is one byte
constexpr int64_t kMaxReceiveBuffer = INT32_MAX;  // SO_RCVBUF takes an int

bool isDecimal(const std::string& text) {
  return !text.empty() && text.size() <= 10 &&
         std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// The options of a udpm URL's query ("?ttl=0&recv_buf_size=4096"), each given once, known and
// with a decimal value in range. Throws std::invalid_argument naming the URL and the option.
std::map<std::string, int64_t> udpmOptions(const std::string& url) {
  std::map<std::string, int64_t> options;
  const size_t query_start = url.find('?');
  if (query_start == std::string::npos) return options;
  const std::string query = url.substr(query_start + 1);
  auto fail = [&url](const std::string& why) {
    throw std::invalid_argument("lcmio: LCM url '" + url + "': " + why);
  };
  std::string allowed;
  for (const char* name : kUdpmOptions)
    allowed += (allowed.empty() ? "" : ", ") + std::string(name);
  size_t begin = 0;
  while (true) {
    const size_t end = std::min(query.find('&', begin), query.size());
    const std::string option = query.substr(begin, end - begin);
    const size_t equals = option.find('=');
    if (equals == std::string::npos || equals == 0) {
      fail("malformed option '" + option + "' (expected NAME=VALUE, separated by '&')");
    }
    const std::string name = option.substr(0, equals);
    const std::string value = option.substr(equals + 1);
    if (std::find(std::begin(kUdpmOptions), std::end(kUdpmOptions), name) ==
        std::end(kUdpmOptions)) {
      fail("unknown option '" + name + "' (udpm options: " + allowed + ")");
    }
    if (options.count(name)) {
      fail("gives '" + name + "' more than once (" + name + "=" + std::to_string(options[name]) +
           " and " + name + "=" + value + "): ambiguous, LCM would use the last; give it once");
    }
    if (!isDecimal(value)) fail(name + " = '" + value + "' is not a non-negative integer");
    const int64_t number = std::stoll(value);
    if (name == "ttl" && number > kMaxTtl) {
      fail("ttl = " + value + " outside 0.." + std::to_string(kMaxTtl));
    }
    if (name == "recv_buf_size" && (number < 1 || number > kMaxReceiveBuffer)) {
      fail("recv_buf_size = " + value + " outside 1.." + std::to_string(kMaxReceiveBuffer));
    }
    options[name] = number;
    if (end == query.size()) break;
    begin = end + 1;
  }
  return options;
}

}  // namespace

std::string resolveUrl(const std::string& configured, bool allow_remote) {
  std::string url = configured;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = (env != nullptr && env[0] != '\0') ? env : kDefaultUrl;
  }
  if (url.rfind("udpm://", 0) == 0) {
    // Every option is read, so that a second ttl cannot hide behind the first.
    const std::map<std::string, int64_t> options = udpmOptions(url);
    const auto ttl = options.find("ttl");
    // LCM's udpm default ttl is 0, so a missing ttl is local too.
    if (!allow_remote && ttl != options.end() && ttl->second != 0) {
      throw std::invalid_argument("lcmio: LCM url '" + url +
                                  "' has ttl=" + std::to_string(ttl->second) +
                                  "; jolt keeps traffic on this machine (ttl=0) unless the "
                                  "config sets lcm.allow_remote: true");
    }
  }
  return url;
}

std::string withReceiveBuffer(const std::string& url, int bytes) {
  if (url.rfind("udpm://", 0) != 0 || url.find("recv_buf_size=") != std::string::npos) {
    return url;
  }
  const char separator = url.find('?') == std::string::npos ? '?' : '&';
  return url + separator + "recv_buf_size=" + std::to_string(bytes);
}

std::string receiveBufferWarning(const std::string& url, int bytes) {
  if (url.rfind("udpm://", 0) != 0) return "";
  std::ifstream limit_file("/proc/sys/net/core/rmem_max");
  int64_t limit = 0;
  if (!(limit_file >> limit) || limit >= bytes) return "";
  return "net.core.rmem_max = " + std::to_string(limit) + " caps the socket buffer below the " +
         std::to_string(bytes) + " bytes asked for: messages may be dropped under load (as root: " +
         "sysctl -w net.core.rmem_max=" + std::to_string(bytes) + ")";
}

Bus::Bus(const std::string& url, bool allow_remote)
    : url_(resolveUrl(url, allow_remote)), lcm_(url_) {
  if (!lcm_.good()) {
    throw std::runtime_error("lcmio: cannot open LCM at '" + url_ +
                             "' (for udpm: is there a multicast route on loopback? run "
                             "'ip route add 224.0.0.0/4 dev lo' as root, see tools/netcheck)");
  }
  const char* key_file = std::getenv(kAuthKeyEnv);
  if (key_file != nullptr && key_file[0] != '\0') setAuthKeyFile(key_file);
}

void Bus::setAuthKeyFile(const std::string& path) {
  authenticator_ = std::make_unique<Authenticator>(Authenticator::fromKeyFile(path));
}

void Bus::publishEncoded(const std::string& channel, std::vector<uint8_t>& encoded, bool sign) {
  if (sign) {
    const int64_t now = std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
    authenticator_->sign(channel, encoded.data(), static_cast<int>(encoded.size()), now);
  }
  const int status = lcm_.publish(channel, encoded.data(), static_cast<unsigned>(encoded.size()));
  if (status != 0) {
    throw std::runtime_error("lcmio: publish on channel '" + channel + "' failed (status " +
                             std::to_string(status) + ", url " + url_ + ")");
  }
}

bool Bus::verified(const std::string& channel, const void* data, int size) {
  if (!authenticator_) return true;
  const int64_t now = std::chrono::duration_cast<std::chrono::microseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  const AuthVerdict verdict =
      authenticator_->verify(channel, static_cast<const uint8_t*>(data), size, now);
  if (verdict == AuthVerdict::kOk) return true;
  const bool replay = verdict == AuthVerdict::kReplayed || verdict == AuthVerdict::kStale;
  const int64_t count = ++auth_failures_[(replay ? "replayed_" : "unauthenticated_") + channel];
  if (isPowerOfTen(count)) {
    std::cerr << "lcmio: rejected " << authVerdictName(verdict) << " message #" << count << " on "
              << channel << " (the bus has the key " << authenticator_->keyFile() << ")\n";
  }
  return false;
}

void Bus::RawHandler::onMessage(const lcm::ReceiveBuffer* buffer, const std::string& channel,
                                RawHandler* self) {
  ReceiveInfo info;
  info.channel = channel;
  info.receive_utime = buffer->recv_utime;
  info.size = static_cast<int32_t>(buffer->data_size);
  // Nothing may unwind through lcm_handle()'s C frames: hold the exception for handleOnce().
  try {
    self->callback(buffer->data, static_cast<int>(buffer->data_size), info);
  } catch (...) {
    if (!self->bus->handler_exception_) self->bus->handler_exception_ = std::current_exception();
  }
}

void Bus::countDecodeFailure(const std::string& channel, const std::string& reason) {
  const int64_t count = ++decode_failures_[channel];
  last_decode_failure_[channel] = reason;
  if (isPowerOfTen(count)) {
    std::cerr << "lcmio: dropped undecodable message #" << count << " on " << channel << ": "
              << reason << "\n";
  }
}

std::string Bus::lastDecodeFailure(const std::string& channel) const {
  const auto it = last_decode_failure_.find(channel);
  return it == last_decode_failure_.end() ? std::string() : it->second;
}

void Bus::subscribeRaw(const std::string& channel,
                       std::function<void(const void* data, int size, const ReceiveInfo&)> handler,
                       int queue_capacity) {
  if (queue_capacity < 1) {
    throw std::invalid_argument("lcmio: queue capacity for '" + channel + "' must be >= 1, got " +
                                std::to_string(queue_capacity));
  }
  handlers_.push_back(std::make_unique<RawHandler>(RawHandler{this, std::move(handler)}));
  lcm::Subscription* subscription =
      lcm_.subscribeFunction(channel, &RawHandler::onMessage, handlers_.back().get());
  if (subscription == nullptr) {
    throw std::runtime_error("lcmio: cannot subscribe to channel '" + channel + "'");
  }
  subscription->setQueueCapacity(queue_capacity);
}

bool Bus::handleOnce(std::chrono::microseconds timeout) {
  const int fd = lcm_.getFileno();
  fd_set read_set;
  FD_ZERO(&read_set);
  FD_SET(fd, &read_set);
  const int64_t us = std::max<int64_t>(0, timeout.count());
  timeval tv{static_cast<time_t>(us / 1000000), static_cast<suseconds_t>(us % 1000000)};
  const int ready = select(fd + 1, &read_set, nullptr, nullptr, &tv);
  if (ready < 0) {
    if (errno == EINTR) return false;
    throw std::runtime_error(std::string("lcmio: select failed: ") + std::strerror(errno));
  }
  if (ready == 0) return false;
  const int status = lcm_.handle();
  if (handler_exception_) std::rethrow_exception(std::exchange(handler_exception_, nullptr));
  if (status != 0) throw std::runtime_error("lcmio: lcm handle() failed on '" + url_ + "'");
  return true;
}

int Bus::handleUntil(std::chrono::steady_clock::time_point deadline) {
  int handled = 0;
  while (true) {
    const auto remaining = std::chrono::duration_cast<std::chrono::microseconds>(
        deadline - std::chrono::steady_clock::now());
    if (remaining.count() <= 0) break;
    if (handleOnce(remaining)) ++handled;
  }
  return handled;
}

int Bus::handlePending() {
  int handled = 0;
  while (handleOnce(std::chrono::microseconds(0))) ++handled;
  return handled;
}

int64_t Bus::totalDecodeFailures() const {
  int64_t total = 0;
  for (const auto& [channel, count] : decode_failures_) total += count;
  return total;
}

}  // namespace jolt::lcmio

// jolt-logger: records every LCM channel (or those matching logger.channels) into standard LCM
// event log files that lcm-logplayer replays, rotating by size, with a heartbeat.
//   jolt-logger [--config FILE] [--output BASE] [--max-file-mb N] [--channels REGEX]
//               [--name NAME] [--lcm-url URL]
#include <jolt/cli/arg_parser.h>
#include <jolt/config/config.h>
#include <jolt/config/yaml_archive.h>
#include <jolt/lcmio/bus.h>
#include <jolt/lcmio/channels.h>
#include <jolt/lcmio/heartbeat.h>
#include <jolt/lcmio/process_args.h>
#include <jolt/lcmio/realtime.h>

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <stdexcept>
#include <string>

#include "jolt/logger/event_log_writer.h"

namespace {

// Rotation size when neither the config nor the command line gives one [MiB]; the largest
// accepted (a file past 1 TB is a typo, not a log).
constexpr double kDefaultMaxFileMb = 256;
constexpr double kLargestMaxFileMb = 1e6;
// Receive buffer of the logger's socket: it hears every channel, so it needs room for bursts
// while it is descheduled.
constexpr int kReceiveBufferBytes = 4 << 20;

// The `logger:` section of a scenario (defaults written once, here).
struct LoggerConfig {
  std::string output;  // log file base; "": lcmlog-<local timestamp>
  double max_file_mb = kDefaultMaxFileMb;
  std::string channels = ".*";  // LCM channel regex

  void Serialize(jolt::config::Archive* a) {
    a->Visit("output", &output);
    a->Visit("max_file_mb", &max_file_mb, jolt::config::Range(0.0, kLargestMaxFileMb));
    a->Visit("channels", &channels, jolt::config::NonEmpty());
  }
};

std::atomic<bool> g_stop{false};
void onStop(int) { g_stop = true; }

std::string timestampedBase() {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof(stamp), "%Y-%m-%d-%H%M%S", std::localtime(&now));
  return std::string("lcmlog-") + stamp;
}

}  // namespace

int main(int argc, char** argv) {
  jolt::lcmio::setUpRealtimeFromEnvironment("jolt-logger");
  std::string config_file;
  std::string output;
  std::string channels;
  std::string url;
  std::string name;
  double max_file_mb = kDefaultMaxFileMb;
  jolt::cli::ArgParser parser("jolt-logger",
                              "records LCM channels into standard LCM event log files");
  parser.option("--config", &config_file, "FILE", "scenario whose `logger:` section to read");
  parser.option("--output", &output, "BASE", "log file base (BASE.00, BASE.01, ...)");
  parser.option("--max-file-mb", &max_file_mb, "N", "start the next file after N MiB",
                jolt::cli::Between(0, kLargestMaxFileMb));
  parser.option("--channels", &channels, "REGEX", "channels to record");
  parser.option("--name", &name, "NAME", "heartbeat name (default: $JOLT_PROCESS_NAME or logger)");
  parser.option("--lcm-url", &url, "URL", "LCM URL (default: the config's, else LCM's)");
  parser.epilog(
      "  When BASE.NN files exist (a restart), continues after the highest. Flags override the\n"
      "  config's `logger:` section. Exit 78 on a config or usage error.");
  if (const int exit_code = parser.parseOrExitCode(argc, argv); exit_code >= 0) return exit_code;
  try {
    bool allow_remote = false;
    std::string heartbeat_channel = "HEARTBEAT";
    LoggerConfig config;
    if (!config_file.empty()) {
      const jolt::config::Node root = jolt::config::loadFile(config_file);
      config = jolt::config::load<LoggerConfig>(root["logger"]);
      if (url.empty()) url = jolt::lcmio::lcmConfig(root).url;
      allow_remote = jolt::lcmio::allowRemoteFromConfig(root);
      heartbeat_channel = jolt::lcmio::channel(root, "HEARTBEAT");
    }
    if (!parser.given("--output")) output = config.output;
    if (!parser.given("--max-file-mb")) max_file_mb = config.max_file_mb;
    if (!parser.given("--channels")) channels = config.channels;
    if (output.empty()) output = timestampedBase();
    if (name.empty()) {
      const char* env = std::getenv("JOLT_PROCESS_NAME");
      name = env ? env : "logger";
    }

    struct sigaction action {};
    action.sa_handler = onStop;
    sigemptyset(&action.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &action, nullptr);

    // The logger hears every channel: give its socket room for bursts while it is descheduled.
    std::string resolved_url;
    try {
      resolved_url = jolt::lcmio::resolveUrl(url, allow_remote);
    } catch (const std::invalid_argument& error) {
      throw jolt::config::ConfigError(error.what());
    }
    const std::string buffered_url =
        jolt::lcmio::withReceiveBuffer(resolved_url, kReceiveBufferBytes);
    if (const std::string warning =
            jolt::lcmio::receiveBufferWarning(buffered_url, kReceiveBufferBytes);
        !warning.empty()) {
      std::fprintf(stderr, "jolt-logger: warning: %s\n", warning.c_str());
    }
    jolt::lcmio::Bus bus(buffered_url, allow_remote);
    jolt::logger::EventLogWriter writer(output,
                                        static_cast<int64_t>(max_file_mb * 1024.0 * 1024.0));
    jolt::lcmio::Heartbeat heartbeat(bus, name, heartbeat_channel);
    std::string write_error;
    bus.subscribeRaw(
        channels,
        [&](const void* data, int size, const jolt::lcmio::ReceiveInfo& info) {
          if (!write_error.empty()) return;
          try {
            writer.write(info.channel, data, size, info.receive_utime);
          } catch (const std::exception& error) {
            write_error = error.what();
          }
        },
        // LCM drops beyond the queue capacity: a recorder must not (a few seconds
        // of every channel at 1 kHz while the disk or the CPU is busy).
        100000);
    std::cerr << "jolt-logger: recording '" << channels << "' from " << bus.url() << " to "
              << writer.files().front() << " (rotating at " << max_file_mb << " MiB)"
              << (writer.files().front() != jolt::logger::EventLogWriter::fileName(output, 0)
                      ? "; earlier files of " + output + " exist (a restart): kept"
                      : "")
              << "\n";
    heartbeat.setState(jolt_msgs::heartbeat_t::STATE_READY, "recording to " + output);
    size_t files_reported = 1;
    while (!g_stop) {
      bus.handleOnce(std::chrono::milliseconds(50));
      heartbeat.count("events", writer.events() - heartbeat.counter("events"));
      heartbeat.count("bytes", writer.bytes() - heartbeat.counter("bytes"));
      heartbeat.count("files",
                      static_cast<int64_t>(writer.files().size()) - heartbeat.counter("files"));
      if (writer.files().size() != files_reported) {
        files_reported = writer.files().size();
        std::cerr << "jolt-logger: rotated to " << writer.files().back() << "\n";
      }
      if (!write_error.empty()) {
        heartbeat.setState(jolt_msgs::heartbeat_t::STATE_ERROR, write_error);
        std::cerr << "jolt-logger: " << write_error << "\n";
        return 1;
      }
      heartbeat.tick();
    }
    heartbeat.setState(jolt_msgs::heartbeat_t::STATE_STOPPING, "stopping");
    // Events already queued by LCM still belong to the run.
    bus.handlePending();
    std::cerr << "jolt-logger: " << writer.events() << " events, " << writer.bytes() << " bytes in "
              << writer.files().size() << " file(s)\n";
    return 0;
  } catch (const jolt::config::ConfigError& error) {
    std::cerr << "jolt-logger: config error: " << error.what() << "\n";
    return jolt::lcmio::kExitConfigError;
  } catch (const std::exception& error) {
    std::cerr << "jolt-logger: error: " << error.what() << "\n";
    return 1;
  }
}

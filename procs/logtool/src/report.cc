#include "jolt/logtool/report.h"

#include <jolt/config/config.h>
#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/heartbeat_t.hpp>
#include <jolt_msgs/procman_status_t.hpp>
#include <jolt_msgs/robot_command_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "jolt/logtool/messages.h"
#include "jolt/logtool/realtime_counts.h"

namespace jolt::logtool {
namespace {

std::string format(const char* fmt, double a) {
  char text[64];
  std::snprintf(text, sizeof(text), fmt, a);
  return text;
}

std::string fraction(double value, const std::vector<double>& bounds, size_t i) {
  if (i >= bounds.size() || !(bounds[i] > 0)) return "      -";
  return format("%6.1f%%", 100.0 * value / bounds[i]);
}

struct ChannelStats {
  std::string type;
  int64_t count = 0;
  int64_t bytes = 0;
  int64_t first_utime = 0;
  int64_t last_utime = 0;
};

class RunSummary : public ReportSection {
 public:
  explicit RunSummary(std::shared_ptr<const LogHealth> health) : health_(std::move(health)) {}
  std::string title() const override { return "Run"; }
  void consume(const Event& event, const std::string& type) override {
    if (events_ == 0) first_ = event.utime;
    last_ = event.utime;
    ++events_;
    bytes_ += event.size;
    if (type == "robot_state_t") {
      jolt_msgs::robot_state_t m;
      if (!decodeAs(event.data, event.size, m)) return;
      if (first_state_utime_ < 0) first_state_utime_ = m.utime;
      last_state_utime_ = m.utime;
    }
  }
  void print(std::ostream& out) const override {
    // The log's stamps are the logger's wall clock at receipt; ROBOT_STATE carries sim time
    // (lock-step runs race or wait: the two differ).
    if (first_state_utime_ >= 0) {
      out << "  sim time        "
          << format("%.3f s", (last_state_utime_ - first_state_utime_) * 1e-6)
          << " (ROBOT_STATE stamps)\n";
    }
    out << "  wall time       " << format("%.3f s", (last_ - first_) * 1e-6)
        << " (log stamps: the logger's clock at receipt)\n"
        << "  events          " << events_ << " (" << format("%.1f", bytes_ / 1024.0)
        << " KiB of payload)\n";
    if (health_) out << "  malformed       " << health_->summary() << "\n";
  }

 private:
  std::shared_ptr<const LogHealth> health_;
  int64_t events_ = 0;
  int64_t bytes_ = 0;
  int64_t first_ = 0;
  int64_t last_ = 0;
  int64_t first_state_utime_ = -1, last_state_utime_ = -1;
};

class ChannelSection : public ReportSection {
 public:
  std::string title() const override { return "Channels"; }
  void consume(const Event& event, const std::string& type) override {
    ChannelStats& stats = channels_[event.channel];
    if (stats.count == 0) {
      stats.first_utime = event.utime;
      stats.type = type.empty() ? "?" : type;
    }
    stats.last_utime = event.utime;
    ++stats.count;
    stats.bytes += event.size;
  }
  void print(std::ostream& out) const override {
    char line[256];
    // Rates over the log stamps: wall clock (see Run).
    std::snprintf(line, sizeof(line), "  %-24s %-18s %10s %10s %12s\n", "channel", "type",
                  "messages", "wall_hz", "bytes");
    out << line;
    for (const auto& [channel, stats] : channels_) {
      const double span = (stats.last_utime - stats.first_utime) * 1e-6;
      const double rate = stats.count > 1 && span > 0 ? (stats.count - 1) / span : 0.0;
      std::snprintf(line, sizeof(line), "  %-24s %-18s %10lld %10.1f %12lld\n", channel.c_str(),
                    stats.type.c_str(), static_cast<long long>(stats.count), rate,
                    static_cast<long long>(stats.bytes));
      out << line;
    }
  }

 private:
  std::map<std::string, ChannelStats> channels_;
};

// Peaks of |qd| and |tau| per joint, against the bounds.
class JointBounds : public ReportSection {
 public:
  explicit JointBounds(Bounds bounds) : bounds_(std::move(bounds)) {}
  std::string title() const override { return "Joint velocity and torque peaks"; }
  void consume(const Event& event, const std::string& type) override {
    if (type == "robot_state_t") {
      jolt_msgs::robot_state_t m;
      if (!decodeAs(event.data, event.size, m)) return;
      update(qd_, m.qd);
      update(tau_commanded_, m.tau_commanded);
      update(tau_measured_, m.tau_measured);
      ++states_;
    } else if (type == "sim_truth_t") {
      jolt_msgs::sim_truth_t m;
      if (!decodeAs(event.data, event.size, m)) return;
      update(tau_actuator_, m.tau_actuator);
    }
  }
  void print(std::ostream& out) const override {
    if (states_ == 0) return;
    out << "  from " << states_ << " robot states"
        << (bounds_.qd_max.empty() && bounds_.tau_max.empty()
                ? " (no bounds given: --config with sim.qd_max/tau_max, or --qd-max/--tau-max)"
                : "")
        << "\n";
    char line[256];
    std::snprintf(line, sizeof(line), "  %-5s %10s %7s %13s %7s %13s %7s\n", "joint", "max|qd|",
                  "of_max", "max|tau_cmd|", "of_max", "max|tau_act|", "of_max");
    out << line;
    for (size_t i = 0; i < qd_.size(); ++i) {
      const double tau_cmd = i < tau_commanded_.size() ? tau_commanded_[i] : NAN;
      const double tau_act = i < tau_actuator_.size() ? tau_actuator_[i] : NAN;
      std::snprintf(
          line, sizeof(line), "  %-5zu %10.4f %7s %13.3f %7s %13.3f %7s\n", i + 1, qd_[i],
          fraction(qd_[i], bounds_.qd_max, i).c_str(), tau_cmd,
          fraction(tau_cmd, bounds_.tau_max, i).c_str(), tau_act,
          std::isnan(tau_act) ? "      -" : fraction(tau_act, bounds_.tau_max, i).c_str());
      out << line;
    }
  }

 private:
  static void update(std::vector<double>& peaks, const std::vector<double>& values) {
    if (peaks.size() < values.size()) peaks.resize(values.size(), 0.0);
    for (size_t i = 0; i < values.size(); ++i) peaks[i] = std::max(peaks[i], std::abs(values[i]));
  }
  Bounds bounds_;
  int64_t states_ = 0;
  std::vector<double> qd_, tau_commanded_, tau_measured_, tau_actuator_;
};

class BoundViolations : public ReportSection {
 public:
  std::string title() const override { return "Bound violations (SIM_TRUTH)"; }
  void consume(const Event& event, const std::string& type) override {
    if (type != "sim_truth_t") return;
    jolt_msgs::sim_truth_t m;
    if (!decodeAs(event.data, event.size, m)) return;
    ++samples_;
    bool any = false;
    any |= count(velocity_, m.velocity_bound_exceeded);
    any |= count(torque_, m.torque_bound_exceeded);
    any |= count(position_, m.position_bound_exceeded);
    // Requested (the drive torque asked for) and carried (requested + J^T f over an impact,
    // its phase average and its peak) are separate findings (issue 21).
    const bool carried = count(carried_, m.carried_torque_exceeded);
    const bool carried_peak = count(carried_peak_, m.carried_peak_exceeded);
    carried_impacts_ += carried;
    carried_peak_impacts_ += carried_peak;
    requested_samples_ += std::any_of(m.torque_bound_exceeded.begin(),
                                      m.torque_bound_exceeded.end(), [](int8_t f) { return f; });
    any |= carried || carried_peak;
    if (any) {
      ++violating_samples_;
      if (first_violation_utime_ < 0) first_violation_utime_ = m.utime;
    }
    total_reported_ = m.total_bound_violations;
  }
  void print(std::ostream& out) const override {
    if (samples_ == 0) return;
    out << "  samples with a bound exceeded: " << violating_samples_ << " of " << samples_
        << " (simulator total: " << total_reported_ << ")"
        << (violating_samples_ == 0 ? "  -> no bound violated\n" : "\n");
    if (first_violation_utime_ >= 0) {
      out << "  first violation at sim time " << format("%.4f s", first_violation_utime_ * 1e-6)
          << "\n";
    }
    auto row = [&](const char* name, const std::vector<int64_t>& counts) {
      out << "  " << name;
      for (int64_t c : counts) out << " " << c;
      out << "\n";
    };
    out << "  torque violations: requested " << requested_samples_ << " samples, carried "
        << carried_impacts_ << " impacts (phase average > resilience bound), carried peak "
        << carried_peak_impacts_ << " impacts\n";
    if (violating_samples_ > 0) {
      row("velocity samples per joint:", velocity_);
      row("torque samples per joint:  ", torque_);
      row("position samples per joint:", position_);
      row("carried impacts per joint: ", carried_);
      row("carried peak per joint:    ", carried_peak_);
    }
  }

 private:
  static bool count(std::vector<int64_t>& counts, const std::vector<int8_t>& flags) {
    if (counts.size() < flags.size()) counts.resize(flags.size(), 0);
    bool any = false;
    for (size_t i = 0; i < flags.size(); ++i) {
      if (flags[i]) {
        ++counts[i];
        any = true;
      }
    }
    return any;
  }
  int64_t samples_ = 0;
  int64_t violating_samples_ = 0;
  int64_t first_violation_utime_ = -1;
  int64_t total_reported_ = 0;
  int64_t requested_samples_ = 0, carried_impacts_ = 0, carried_peak_impacts_ = 0;
  std::vector<int64_t> velocity_, torque_, position_, carried_, carried_peak_;
};

class Impacts : public ReportSection {
 public:
  std::string title() const override { return "Impacts (SIM_TRUTH)"; }
  void consume(const Event& event, const std::string& type) override {
    if (type == "control_status_t") {
      // The controller's online identification (measured signals only), one per estimate.
      jolt_msgs::control_status_t m;
      if (!decodeAs(event.data, event.size, m)) return;
      if (m.impacts_identified > identified_count_) {
        identified_count_ = m.impacts_identified;
        identified_.push_back(m);
      }
      return;
    }
    if (type != "sim_truth_t") return;
    jolt_msgs::sim_truth_t m;
    if (!decodeAs(event.data, event.size, m)) return;
    for (const auto& impact : m.impacts) impacts_.push_back(impact);
  }
  void print(std::ostream& out) const override {
    if (impacts_.empty() && identified_.empty()) return;
    char line[256];
    std::snprintf(line, sizeof(line), "  %-28s %9s %11s %11s %10s %10s %7s %6s\n", "bodies", "t_s",
                  "v_before", "v_after", "peak_N", "impulse_Ns", "e", "ph_ms");
    out << line;
    for (const auto& impact : impacts_) {
      const std::string bodies = impact.body1 + "/" + impact.body2;
      const double e = impact.normal_velocity_before != 0.0
                           ? -impact.normal_velocity_after / impact.normal_velocity_before
                           : NAN;
      std::snprintf(line, sizeof(line), "  %-28s %9.4f %11.4f %11.4f %10.2f %10.4f %7.3f %6.1f\n",
                    bodies.c_str(), impact.utime_start * 1e-6, impact.normal_velocity_before,
                    impact.normal_velocity_after, impact.peak_force, impact.impulse_normal, e,
                    (impact.utime_end - impact.utime_start) * 1e-3);
      out << line;
    }
    if (identified_.empty()) return;
    // Against the SIM_TRUTH record that starts at the same state time (the same definition of
    // e and of the phase, on the measured state: docs/impact.md "Online identification").
    out << "  identified by the controller (measured signals only) vs SIM_TRUTH:\n";
    std::snprintf(line, sizeof(line), "  %-12s %9s %7s %7s %6s %6s %-6s %-15s %-15s\n", "contact",
                  "t_s", "e_est", "e_sim", "dt_est", "dt_sim", "learn", "e set", "dt set ms");
    out << line;
    for (const auto& m : identified_) {
      double e_truth = NAN, phase_truth = NAN;
      for (const auto& impact : impacts_) {
        if (impact.utime_start != m.identified_utime_start) continue;
        e_truth = -impact.normal_velocity_after / impact.normal_velocity_before;
        phase_truth = (impact.utime_end - impact.utime_start) * 1e-3;
      }
      std::snprintf(line, sizeof(line),
                    "  %-12s %9.4f %7.3f %7.3f %6.1f %6.1f %-6s [%.2f, %.2f]   [%.1f, %.1f]\n",
                    m.identified_contact.c_str(), m.identified_utime_start * 1e-6,
                    m.identified_restitution, e_truth, 1e3 * m.identified_impact_duration,
                    phase_truth, m.identified_learned ? "yes" : "no", m.restitution_set[0],
                    m.restitution_set[1], 1e3 * m.impact_duration_set[0],
                    1e3 * m.impact_duration_set[1]);
      out << line;
    }
  }

 private:
  std::vector<jolt_msgs::impact_record_t> impacts_;
  std::vector<jolt_msgs::control_status_t> identified_;
  int32_t identified_count_ = 0;
};

// How many states behind the newest one each command answers (0 = the newest: lock-step).
class CommandLatency : public ReportSection {
 public:
  std::string title() const override { return "Command latency (in state sequence numbers)"; }
  void consume(const Event& event, const std::string& type) override {
    if (type == "robot_state_t") {
      jolt_msgs::robot_state_t m;
      if (!decodeAs(event.data, event.size, m)) return;
      latest_state_seq_ = std::max(latest_state_seq_, m.seq);
      first_state_seq_ = first_state_seq_ < 0 ? m.seq : std::min(first_state_seq_, m.seq);
      ++states_;
      state_seqs_.insert(m.seq);
    } else if (type == "robot_command_t") {
      jolt_msgs::robot_command_t m;
      if (!decodeAs(event.data, event.size, m)) return;
      ++commands_;
      answered_.insert(m.state_seq);
      if (latest_state_seq_ < 0) return;
      const int64_t latency = latest_state_seq_ - m.state_seq;
      ++histogram_[std::min<int64_t>(std::max<int64_t>(latency, -1), 3)];
      max_latency_ = std::max(max_latency_, latency);
      sum_latency_ += latency;
    }
  }
  void print(std::ostream& out) const override {
    if (commands_ == 0 && states_ == 0) return;
    // A state the simulator re-published while waiting (same seq) is one state; a seq that is
    // missing between the first and the last is a message the log lost.
    int64_t never_answered = 0;
    for (const int64_t seq : state_seqs_) never_answered += answered_.count(seq) == 0 ? 1 : 0;
    const int64_t missing = state_seqs_.empty() ? 0
                                                : latest_state_seq_ - first_state_seq_ + 1 -
                                                      static_cast<int64_t>(state_seqs_.size());
    out << "  states " << states_ << " (" << state_seqs_.size() << " distinct seq), commands "
        << commands_ << ", states never answered " << never_answered
        << ", states missing from the log " << missing << "\n";
    if (commands_ == 0) return;
    out << "  latency mean " << format("%.3f", static_cast<double>(sum_latency_) / commands_)
        << ", max " << max_latency_ << "; histogram:";
    for (const auto& [latency, count] : histogram_) {
      out << " "
          << (latency == 3  ? ">=3"
              : latency < 0 ? "<0"
                            : std::to_string(latency))
          << ":" << count;
    }
    out << "\n";
  }

 private:
  int64_t latest_state_seq_ = -1;
  int64_t first_state_seq_ = -1;
  std::set<int64_t> state_seqs_;
  int64_t states_ = 0;
  int64_t commands_ = 0;
  int64_t max_latency_ = 0;
  int64_t sum_latency_ = 0;
  std::set<int64_t> answered_;
  std::map<int64_t, int64_t> histogram_;
};

class Controller : public ReportSection {
 public:
  std::string title() const override { return "Controller (CONTROL_STATUS)"; }
  void consume(const Event& event, const std::string& type) override {
    if (type != "control_status_t") return;
    jolt_msgs::control_status_t m;
    if (!decodeAs(event.data, event.size, m)) return;
    solve_us_.push_back(m.solve_time_us);
    cycle_us_.push_back(m.cycle_time_us);
    ++qp_status_[m.qp_status];
    fallback_ += m.fallback_active ? 1 : 0;
    deadline_misses_ = m.deadline_misses;
    rejected_ = m.rejected_messages;
    if (m.phase != last_phase_) {
      phases_ += (phases_.empty() ? "" : " -> ") + m.phase;
      last_phase_ = m.phase;
    }
  }
  void print(std::ostream& out) const override {
    if (solve_us_.empty()) return;
    out << "  cycles " << solve_us_.size() << ", fallback cycles " << fallback_
        << ", deadline misses " << deadline_misses_ << ", rejected messages " << rejected_ << "\n";
    out << "  solve time us: " << stats(solve_us_) << "\n  cycle time us: " << stats(cycle_us_)
        << "\n  qp status:";
    static const char* kNames[] = {"optimal", "infeasible", "iteration_limit", "invalid_input",
                                   "not_run"};
    for (const auto& [status, count] : qp_status_) {
      out << " " << (status >= 0 && status < 5 ? kNames[status] : std::to_string(status).c_str())
          << ":" << count;
    }
    out << "\n";
    if (!phases_.empty()) out << "  phases: " << phases_ << "\n";
  }

 private:
  static std::string stats(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    double sum = 0;
    for (double v : values) sum += v;
    const double p99 = values[std::min(values.size() - 1, values.size() * 99 / 100)];
    std::ostringstream text;
    text << "mean " << format("%.1f", sum / values.size()) << ", p99 " << format("%.1f", p99)
         << ", max " << format("%.1f", values.back());
    return text.str();
  }
  std::vector<double> solve_us_, cycle_us_;
  std::map<int, int64_t> qp_status_;
  int64_t fallback_ = 0;
  int64_t deadline_misses_ = 0;
  int64_t rejected_ = 0;
  std::string phases_;
  std::string last_phase_;
};

// The loop's real-time health (issue 22, defect 8; realtime_counts.h): the numbers. Whether
// they pass is the verdicts' (expect.realtime, verdicts.h).
class RealTime : public ReportSection {
 public:
  std::string title() const override { return "Real time"; }
  void consume(const Event& event, const std::string& type) override {
    counts_.consume(event, type);
  }
  void print(std::ostream& out) const override {
    if (counts_.empty()) return;
    const int64_t steps = counts_.steps();
    char line[256];
    std::snprintf(
        line, sizeof(line),
        "  mode            %s\n"
        "  steps           %lld (ROBOT_STATE seq %lld..%lld, %lld missing from the log)\n",
        counts_.mode().empty() ? "unknown (no simulator heartbeat)" : counts_.mode().c_str(),
        static_cast<long long>(steps), static_cast<long long>(counts_.firstSeq()),
        static_cast<long long>(counts_.lastSeq()), static_cast<long long>(counts_.missingStates()));
    out << line;
    std::snprintf(line, sizeof(line), "  braked steps    %lld (%.2f%%)\n",
                  static_cast<long long>(counts_.braked()),
                  RealtimeCounts::percent(counts_.braked(), steps));
    out << line;
    std::snprintf(line, sizeof(line), "  overruns        %lld (%.2f%%), resyncs %lld\n",
                  static_cast<long long>(counts_.overruns()),
                  RealtimeCounts::percent(counts_.overruns(), steps),
                  static_cast<long long>(counts_.resyncs()));
    out << line;
    if (counts_.controllerCycles() > 0) {
      std::snprintf(line, sizeof(line),
                    "  deadline misses %lld of %lld controller cycles (%.2f%%)\n",
                    static_cast<long long>(counts_.deadlineMisses()),
                    static_cast<long long>(counts_.controllerCycles()),
                    RealtimeCounts::percent(counts_.deadlineMisses(), counts_.controllerCycles()));
      out << line;
    } else {
      out << "  deadline misses n/a (no CONTROL_STATUS in the log)\n";
    }
  }

 private:
  RealtimeCounts counts_;
};

class Heartbeats : public ReportSection {
 public:
  std::string title() const override { return "Heartbeats"; }
  void consume(const Event& event, const std::string& type) override {
    if (type != "heartbeat_t") return;
    jolt_msgs::heartbeat_t m;
    if (!decodeAs(event.data, event.size, m)) return;
    Seen& seen = processes_[m.process];
    ++seen.count;
    static const char* kNames[] = {"starting", "ready", "degraded", "error", "stopping"};
    seen.states.insert(m.state >= 0 && m.state < 5 ? kNames[m.state] : std::to_string(m.state));
    if (!m.status.empty()) seen.last_status = m.status;
    // Why a process was degraded or in error: each distinct status it gave in that state.
    if (m.state == jolt_msgs::heartbeat_t::STATE_DEGRADED ||
        m.state == jolt_msgs::heartbeat_t::STATE_ERROR) {
      const std::string why = std::string(kNames[m.state]) + ": " + m.status;
      if (seen.degraded.size() < kMaxReasons &&
          std::find(seen.degraded.begin(), seen.degraded.end(), why) == seen.degraded.end()) {
        seen.degraded.push_back(why);
      }
    }
    for (const auto& counter : m.counters) seen.counters[counter.name] = counter.value;
  }
  void print(std::ostream& out) const override {
    for (const auto& [name, seen] : processes_) {
      out << "  " << name << ": " << seen.count << " heartbeats, states {";
      bool first = true;
      for (const std::string& state : seen.states) {
        out << (first ? "" : ", ") << state;
        first = false;
      }
      out << "}";
      if (!seen.last_status.empty()) out << ", last status \"" << seen.last_status << "\"";
      out << "\n";
      for (const std::string& why : seen.degraded) out << "    " << why << "\n";
      if (!seen.counters.empty()) {
        out << "    counters:";
        for (const auto& [counter, value] : seen.counters) out << " " << counter << "=" << value;
        out << "\n";
      }
    }
  }

 private:
  static constexpr size_t kMaxReasons = 5;  // distinct degraded/error statuses shown
  struct Seen {
    int64_t count = 0;
    std::set<std::string> states;
    std::string last_status;
    std::vector<std::string> degraded;  // "degraded: <status>", first kMaxReasons distinct
    std::map<std::string, int64_t> counters;
  };
  std::map<std::string, Seen> processes_;
};

class Processes : public ReportSection {
 public:
  std::string title() const override { return "Processes (PROCMAN_STATUS)"; }
  void consume(const Event& event, const std::string& type) override {
    if (type != "procman_status_t") return;
    jolt_msgs::procman_status_t m;
    if (!decodeAs(event.data, event.size, m)) return;
    for (const auto& p : m.processes) {
      Seen& seen = processes_[m.host + "/" + p.name];
      seen.last = p;
      seen.max_cpu = std::max(seen.max_cpu, p.cpu_percent);
      seen.max_memory = std::max(seen.max_memory, p.memory_mb);
    }
  }
  void print(std::ostream& out) const override {
    if (processes_.empty()) return;
    static const char* kNames[] = {"stopped", "starting", "ready",  "stopping",
                                   "backoff", "failed",   "exited", "hung"};
    constexpr int kStates = sizeof(kNames) / sizeof(kNames[0]);
    char line[256];
    std::snprintf(line, sizeof(line), "  %-28s %-9s %8s %9s %8s %8s\n", "host/process", "last",
                  "restarts", "last_exit", "max_cpu%", "max_MiB");
    out << line;
    for (const auto& [name, seen] : processes_) {
      const int state = seen.last.state;
      std::snprintf(line, sizeof(line), "  %-28s %-9s %8d %9d %8.1f %8.1f\n", name.c_str(),
                    state >= 0 && state < kStates ? kNames[state] : "?", seen.last.restarts,
                    seen.last.last_exit_code, seen.max_cpu, seen.max_memory);
      out << line;
    }
  }

 private:
  struct Seen {
    jolt_msgs::procman_process_t last;
    double max_cpu = 0;
    double max_memory = 0;
  };
  std::map<std::string, Seen> processes_;
};

std::map<std::string, SectionFactory>& registry() {
  static std::map<std::string, SectionFactory> factories;
  return factories;
}

}  // namespace

std::vector<double> parseList(const std::string& flag, const std::string& text) {
  std::vector<double> values;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    char* end = nullptr;
    const double value = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !(value > 0)) {
      throw std::invalid_argument(flag + ": expected comma-separated numbers > 0, got '" + text +
                                  "' (bad item '" + item + "')");
    }
    values.push_back(value);
  }
  return values;
}

Bounds boundsFromConfig(const std::string& config_file) {
  const config::Node root = config::loadFile(config_file);
  Bounds bounds;
  for (const config::Node& section : {root["report"]["bounds"], root["sim"]}) {
    if (!section.isDefined() || !section.isMap()) continue;
    if (bounds.qd_max.empty() && section.has("qd_max")) bounds.qd_max = section.getVector("qd_max");
    if (bounds.tau_max.empty() && section.has("tau_max")) {
      bounds.tau_max = section.getVector("tau_max");
    }
  }
  // Else the robot profile's drive bounds, which the simulator uses then too (`robot:`).
  const config::Node robot = root["robot"];
  if (robot.isMap()) {
    if (bounds.qd_max.empty() && robot.has("velocity_limits")) {
      bounds.qd_max = robot.getVector("velocity_limits");
    }
    if (bounds.tau_max.empty() && robot.has("effort_limits")) {
      bounds.tau_max = robot.getVector("effort_limits");
    }
  }
  return bounds;
}

Report Report::standard(const Bounds& bounds) {
  Report report;
  report.add(std::make_unique<RunSummary>(report.health_));
  report.add(std::make_unique<ChannelSection>());
  report.add(std::make_unique<JointBounds>(bounds));
  report.add(std::make_unique<BoundViolations>());
  report.add(std::make_unique<Impacts>());
  report.add(std::make_unique<CommandLatency>());
  report.add(std::make_unique<Controller>());
  report.add(std::make_unique<RealTime>());
  report.add(std::make_unique<Heartbeats>());
  report.add(std::make_unique<Processes>());
  return report;
}

void Report::consume(const Event& event) {
  const std::string type = typeName(event.data, event.size);
  for (auto& section : sections_) section->consume(event, type);
}

void Report::print(std::ostream& out) const {
  for (const auto& section : sections_) {
    std::ostringstream body;
    section->print(body);
    if (body.str().empty()) continue;
    out << "== " << section->title() << "\n" << body.str();
  }
}

void Report::run(const std::vector<std::string>& files, std::ostream& out) {
  *health_ = LogHealth{};
  forEachEvent(
      files, [this](const Event& event) { consume(event); }, health_.get());
  print(out);
}

void registerReportSection(const std::string& name, SectionFactory factory) {
  registry()[name] = std::move(factory);
}

std::unique_ptr<ReportSection> makeReportSection(const std::string& name, const Bounds& bounds) {
  const auto it = registry().find(name);
  if (it == registry().end()) {
    std::string known;
    for (const auto& [key, factory] : registry()) known += " " + key;
    throw std::invalid_argument("jolt-log: unknown report section '" + name +
                                "' (registered:" + (known.empty() ? " none" : known) + ")");
  }
  return it->second(bounds);
}

std::vector<std::string> registeredReportSections() {
  std::vector<std::string> names;
  for (const auto& [name, factory] : registry()) names.push_back(name);
  return names;
}

std::unique_ptr<ReportSection> makeChannelSection() { return std::make_unique<ChannelSection>(); }

}  // namespace jolt::logtool

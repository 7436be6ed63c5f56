// The run report: a list of sections, each fed every log event and then printed. Built-in
// sections cover every run; a scenario adds its own (e.g. impact metrics) by implementing
// ReportSection and calling Report::add, or registerReportSection for the jolt-log CLI.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "jolt/logtool/log_files.h"

namespace jolt::logtool {

// Hardware bounds the report compares against; empty = unknown (absolute values only).
struct Bounds {
  std::vector<double> qd_max;
  std::vector<double> tau_max;
};

// From a scenario file: report.bounds.{qd_max,tau_max}, else sim.{qd_max,tau_max}. Missing
// keys leave the vectors empty; malformed ones throw config::ConfigError naming the key.
Bounds boundsFromConfig(const std::string& config_file);

// "2.175,2.175,..." to numbers; throws std::invalid_argument naming `flag` and the bad value.
std::vector<double> parseList(const std::string& flag, const std::string& text);

class ReportSection {
 public:
  virtual ~ReportSection() = default;
  virtual std::string title() const = 0;
  // `type` is the jolt_msgs type name from the fingerprint ("" if unknown).
  virtual void consume(const Event& event, const std::string& type) = 0;
  // Prints the body; print nothing to leave the section out (no data for it in this log).
  virtual void print(std::ostream& out) const = 0;
};

class Report {
 public:
  // The built-in sections: run summary (with the malformed events skipped), channels, joint
  // bounds, bound violations, impacts, command latency, controller, real time (braked steps,
  // overruns, deadline misses), heartbeats, processes. The verdicts (verdicts.h) come after
  // them when the caller adds makeVerdictSection.
  static Report standard(const Bounds& bounds);

  void add(std::unique_ptr<ReportSection> section) { sections_.push_back(std::move(section)); }
  void consume(const Event& event);
  void print(std::ostream& out) const;

  // Reads `files` (skipping and counting malformed events) and prints the report.
  void run(const std::vector<std::string>& files, std::ostream& out);
  // What run() skipped.
  const LogHealth& health() const { return *health_; }

 private:
  std::vector<std::unique_ptr<ReportSection>> sections_;
  // Shared with the run summary section, which prints it.
  std::shared_ptr<LogHealth> health_ = std::make_shared<LogHealth>();
};

// Scenario sections the CLI adds when asked by name (jolt-log report --section NAME, or the
// scenario file's report.sections list).
using SectionFactory = std::function<std::unique_ptr<ReportSection>(const Bounds&)>;
void registerReportSection(const std::string& name, SectionFactory factory);
std::unique_ptr<ReportSection> makeReportSection(const std::string& name, const Bounds& bounds);
std::vector<std::string> registeredReportSections();

// The channel table alone (jolt-log list).
std::unique_ptr<ReportSection> makeChannelSection();

}  // namespace jolt::logtool

// CSV export and PNG plots from a log.
#pragma once

#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/logtool/report.h"

namespace jolt::logtool {

// Writes one row per message on `channel`: log_utime, phase (the controller's sequencer phase
// of the last CONTROL_STATUS logged before the row; empty before the first), then the flattened
// fields of the first message (later messages fill the same columns; cells they lack stay empty).
// Malformed events (log_files.h) and messages of another type on the channel are skipped and
// counted in `health` (if given; other types as undecodable on the channel). Returns the row count.
// Throws std::runtime_error naming the channel if it has no messages, or only of a type without a
// flattener.
int64_t exportCsv(const std::vector<std::string>& files, const std::string& channel,
                  const std::string& csv_path, LogHealth* health = nullptr);

// Draws PNGs into `out_dir` with gnuplot: joint_velocity.png and joint_torque.png (per joint,
// with the +-bounds when known, in a strong red), solve_time.png, contact_velocity.png and, with
// the run's `scenario` config (its controller's collision constraint), clearance.png (the
// minimum clearance of the robot capsules to the controller's obstacles, free objects at their
// SIM_TRUTH pose, against the safety distance), when the log has the data. Every plot is titled
// and marks the sequencer's phase entries (CONTROL_STATUS). Returns the PNG paths written.
// Throws std::runtime_error if gnuplot fails. Malformed events are skipped and counted in
// `health` (if given).
std::vector<std::string> drawPlots(const std::vector<std::string>& files, const Bounds& bounds,
                                   const std::string& out_dir, LogHealth* health = nullptr,
                                   const config::Node* scenario = nullptr);

}  // namespace jolt::logtool

// CSV export and PNG plots from a log.
#pragma once

#include <string>
#include <vector>

#include "jolt/logtool/report.h"

namespace jolt::logtool {

// Writes one row per message on `channel`: log_utime, then the flattened fields of the first
// message (later messages fill the same columns; cells they lack stay empty). Returns the row
// count. Throws std::runtime_error naming the channel if it is absent or of a type without a
// flattener.
int64_t exportCsv(const std::vector<std::string>& files, const std::string& channel,
                  const std::string& csv_path);

// Draws PNGs into `out_dir` with gnuplot: joint_velocity.png and joint_torque.png (per joint,
// with the +-bounds when known), solve_time.png, contact_velocity.png, when the log has the
// data. Returns the PNG paths written. Throws std::runtime_error if gnuplot fails.
std::vector<std::string> drawPlots(const std::vector<std::string>& files, const Bounds& bounds,
                                   const std::string& out_dir);

}  // namespace jolt::logtool

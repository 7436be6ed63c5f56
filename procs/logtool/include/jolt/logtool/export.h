// CSV export and PNG plots from a log.
#pragma once

#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/logtool/report.h"

namespace jolt::logtool {

// Writes one row per message on `channel`: log_utime, phase (the controller's sequencer phase
// of the last CONTROL_STATUS logged before the row, or on it; empty before the first), then the
// flattened fields (messages.h flatten()): the columns are the union over every message of the
// channel in first-seen order, a cell a message lacks stays empty; text cells are quoted when
// they hold a comma, a quote or a line break (RFC 4180). Malformed events (log_files.h) and
// messages of another type on the channel are skipped and counted in `health` (if given; other
// types as undecodable on the channel). Returns the row count. Throws std::runtime_error naming
// the channel if it has no messages, or only of a type without a flattener.
int64_t exportCsv(const std::vector<std::string>& files, const std::string& channel,
                  const std::string& csv_path, LogHealth* health = nullptr);

// What exportChannel wrote.
struct ExportResult {
  std::string type;        // the channel's message type
  int64_t rows = 0;        // CSV rows (= frames for camera images)
  std::string csv;         // the CSV written
  int64_t frames = 0;      // PNG frames written (camera_image_t)
  int64_t bad_frames = 0;  // images whose size or format is inconsistent: CSV row, no PNG
};

// exportCsv for every type, except camera images (camera_image_t, the CAMERA_* channels):
// `out` is then a folder that receives one PNG per message, frame_<index>_<log_utime>.png
// (index from 0 in log order, 6 digits), lossless RGB8 or GRAY8 as sent (OpenCV imgcodecs), and
// frames.csv: index, file, log_utime, phase, then the image metadata columns. An image whose
// data does not hold height x row_stride bytes or whose rows are narrower than width pixels gets
// its CSV row with an empty file cell and is counted in bad_frames. Throws std::invalid_argument
// when `out` ends in ".csv" for a camera channel (a folder is needed).
ExportResult exportChannel(const std::vector<std::string>& files, const std::string& channel,
                           const std::string& out, LogHealth* health = nullptr);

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

#include "jolt/logtool/export.h"

#include <jolt_msgs/camera_image_t.hpp>
#include <jolt_msgs/control_status_t.hpp>
#include <jolt_msgs/robot_state_t.hpp>
#include <jolt_msgs/sim_truth_t.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "jolt/control/yaml/clearance_monitor.h"
#include "jolt/logtool/messages.h"
#include "jolt/logtool/plot.h"

namespace jolt::logtool {
namespace {

constexpr int kFrameIndexDigits = 6;  // frame_000042_<log_utime>.png
constexpr const char* kFramesCsv = "frames.csv";

bool endsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The image as a PNG (RGB8 stored as RGB, GRAY8 as grey). False, writing nothing, when the
// data is not height x row_stride bytes, the rows are narrower than width pixels, the format is
// unknown or the file cannot be written.
bool writeFramePng(const jolt_msgs::camera_image_t& image, const std::string& path) {
  const bool rgb = image.pixel_format == jolt_msgs::camera_image_t::FORMAT_RGB8;
  const bool gray = image.pixel_format == jolt_msgs::camera_image_t::FORMAT_GRAY8;
  if (!rgb && !gray) return false;
  const int channels = rgb ? 3 : 1;
  if (image.width <= 0 || image.height <= 0 || image.row_stride < image.width * channels ||
      static_cast<int64_t>(image.data.size()) !=
          static_cast<int64_t>(image.row_stride) * image.height) {
    return false;
  }
  // A view of the message's bytes (no copy), then RGB -> OpenCV's BGR order for the encoder.
  const cv::Mat view(image.height, image.width, rgb ? CV_8UC3 : CV_8UC1,
                     const_cast<uint8_t*>(image.data.data()), image.row_stride);
  cv::Mat ordered;
  if (rgb) {
    cv::cvtColor(view, ordered, cv::COLOR_RGB2BGR);
  } else {
    ordered = view;
  }
  try {
    return cv::imwrite(path, ordered);
  } catch (const cv::Exception&) {
    return false;
  }
}

std::string frameName(int64_t index, int64_t log_utime) {
  char text[64];
  std::snprintf(text, sizeof(text), "frame_%0*lld_%lld.png", kFrameIndexDigits,
                static_cast<long long>(index), static_cast<long long>(log_utime));
  return text;
}

}  // namespace

int64_t exportCsv(const std::vector<std::string>& files, const std::string& channel,
                  const std::string& csv_path, LogHealth* health) {
  const ExportResult result = exportChannel(files, channel, csv_path, health);
  return result.rows;
}

ExportResult exportChannel(const std::vector<std::string>& files, const std::string& channel,
                           const std::string& out, LogHealth* health) {
  // Pass 1: the channel's type (the first message that flattens) and the union of its columns.
  ExportResult result;
  std::vector<std::string> header;
  std::map<std::string, size_t> column_of;
  std::set<std::string> channels_seen;
  std::string unflattened_type;  // a type seen on the channel that export cannot flatten
  Columns columns;
  forEachEvent(files, [&](const Event& event) {
    channels_seen.insert(event.channel);
    if (event.channel != channel) return;
    const std::string event_type = typeName(event.data, event.size);
    if (!result.type.empty() && event_type != result.type) return;
    if (!flatten(event_type, event.data, event.size, columns)) {
      if (unflattened_type.empty()) {
        unflattened_type = event_type.empty() ? "an unknown type" : event_type;
      }
      return;
    }
    result.type = event_type;
    for (const Column& column : columns) {
      if (column_of.emplace(column.name, header.size()).second) header.push_back(column.name);
    }
  });
  if (result.type.empty() && !unflattened_type.empty()) {
    std::string supported;
    for (const std::string& t : flattenableTypes()) supported += " " + t;
    throw std::runtime_error("jolt-log: channel '" + channel + "' carries " + unflattened_type +
                             ", which export does not flatten (supported:" + supported + ")");
  }
  if (result.type.empty()) {
    std::string known;
    for (const std::string& c : channels_seen) known += " " + c;
    throw std::runtime_error("jolt-log: no messages on channel '" + channel +
                             "' (channels in the log:" + known + ")");
  }
  const bool frames = result.type == "camera_image_t";
  std::string frames_dir;
  if (frames) {
    if (endsWith(out, ".csv")) {
      throw std::invalid_argument("jolt-log export: channel '" + channel +
                                  "' carries camera images (camera_image_t): give a folder for "
                                  "the PNG frames and frames.csv, not '" +
                                  out + "'");
    }
    frames_dir = out;
    std::filesystem::create_directories(frames_dir);
    result.csv = frames_dir + "/" + kFramesCsv;
  } else {
    result.csv = out;
  }
  std::ofstream csv(result.csv);
  if (!csv) throw std::runtime_error("jolt-log: cannot write '" + result.csv + "'");
  csv << (frames ? "index,file,log_utime,phase" : "log_utime,phase");
  for (const std::string& name : header) csv << "," << csvText(name);
  csv << "\n";

  // Pass 2: the rows.
  LogHealth local;
  LogHealth& counts = health ? *health : local;
  std::string phase;  // the controller's sequencer phase at this point of the log
  std::vector<std::string> row;
  forEachEvent(
      files,
      [&](const Event& event) {
        const std::string event_type = typeName(event.data, event.size);
        if (event_type == "control_status_t") {
          jolt_msgs::control_status_t status;
          if (decodeAs(event.data, event.size, status)) phase = status.phase;
        }
        if (event.channel != channel) return;
        // One type per channel: the first flattenable one; anything else on it is skipped.
        if (event_type != result.type || !flatten(event_type, event.data, event.size, columns)) {
          ++counts.undecodable[channel];
          return;
        }
        row.assign(header.size(), "");
        for (const Column& column : columns) {
          row[column_of.at(column.name)] =
              column.is_text ? csvText(column.text) : csvNumber(column.value);
        }
        if (frames) {
          jolt_msgs::camera_image_t image;
          std::string file;
          if (decodeAs(event.data, event.size, image)) {
            file = frameName(result.rows, event.utime);
            if (writeFramePng(image, frames_dir + "/" + file)) {
              ++result.frames;
            } else {
              file.clear();
              ++result.bad_frames;
            }
          }
          csv << result.rows << "," << csvText(file) << ",";
        }
        csv << event.utime << "," << csvText(phase);
        for (const std::string& value : row) csv << "," << value;
        csv << "\n";
        ++result.rows;
      },
      &counts);
  return result;
}

namespace {

constexpr int64_t kClearancePeriodUs = 10000;  // clearance plot sampling [us of sim time]

// Time series of per-joint values: t [s] then one column per joint.
struct Series {
  std::vector<double> t;
  std::vector<std::vector<double>> rows;
  size_t joints = 0;
  void add(double time, const std::vector<double>& values) {
    t.push_back(time);
    rows.push_back(values);
    joints = std::max(joints, values.size());
  }
  bool empty() const { return t.empty(); }
  void write(const std::string& path) const {
    std::ofstream out(path);
    for (size_t r = 0; r < t.size(); ++r) {
      out << t[r];
      for (size_t j = 0; j < joints; ++j) {
        // NaN: gnuplot leaves a gap there.
        out << " "
            << (j < rows[r].size() && !std::isnan(rows[r][j]) ? csvNumber(rows[r][j]) : "NaN");
      }
      out << "\n";
    }
  }
};

using plot::kBoundStyle;
using plot::kDataStyle;
using plot::phaseMarkers;
using plot::runGnuplot;

// A multiplot with one panel per joint, the value and its +-bound, the phases marked.
std::string jointPlotScript(const std::string& data, const std::string& png,
                            const std::string& title, const std::string& unit, size_t joints,
                            const std::vector<double>& bounds,
                            const std::vector<std::pair<double, std::string>>& phases) {
  const size_t columns = joints > 1 ? 2 : 1;
  const size_t panel_rows = (joints + columns - 1) / columns;
  std::ostringstream s;
  s << "set terminal pngcairo size 1400," << 260 * panel_rows << " noenhanced\n"
    << "set output '" << png << "'\n"
    << "set multiplot layout " << panel_rows << "," << columns << " title '" << title << "'\n"
    << "set grid\nset xlabel 't [s]'\nset ylabel '" << unit << "'\nset key off\n";
  for (size_t j = 0; j < joints; ++j) {
    s << phaseMarkers(phases) << "set title 'joint " << j + 1 << "'\n";
    s << "plot '" << data << "' using 1:" << j + 2 << " " << kDataStyle;
    if (j < bounds.size()) {
      s << ", " << bounds[j] << " " << kBoundStyle << ", " << -bounds[j] << " " << kBoundStyle;
    }
    s << "\n";
  }
  s << "unset multiplot\n";
  return s.str();
}

}  // namespace

std::vector<std::string> drawPlots(const std::vector<std::string>& files, const Bounds& bounds,
                                   const std::string& out_dir, LogHealth* health,
                                   const config::Node* scenario) {
  std::filesystem::create_directories(out_dir);
  Series qd, tau, solve, contact, clearance;
  std::vector<std::pair<double, std::string>> phases;
  std::unique_ptr<control::ClearanceMonitor> monitor =
      scenario && (*scenario)["controller"].isDefined()
          ? control::ClearanceMonitor::fromConfig(*scenario)
          : nullptr;
  int64_t t0 = -1;
  int64_t last_clearance_utime = -1;
  auto seconds = [&t0](int64_t utime) {
    if (t0 < 0) t0 = utime;
    return (utime - t0) * 1e-6;
  };
  forEachEvent(
      files,
      [&](const Event& event) {
        const std::string type = typeName(event.data, event.size);
        if (type == "robot_state_t") {
          jolt_msgs::robot_state_t m;
          if (!decodeAs(event.data, event.size, m)) return;
          const double t = seconds(m.utime);
          qd.add(t, m.qd);
          tau.add(t, m.tau_commanded);
          // The clearance every kClearancePeriodUs of sim time (FK + distances per sample).
          if (monitor &&
              (last_clearance_utime < 0 || m.utime - last_clearance_utime >= kClearancePeriodUs)) {
            last_clearance_utime = m.utime;
            if (monitor->update(m.q)) {
              const double d = monitor->minimum().distance;
              clearance.add(t, {std::isfinite(d) ? d : NAN});
            }
          }
        } else if (type == "control_status_t") {
          jolt_msgs::control_status_t m;
          if (!decodeAs(event.data, event.size, m)) return;
          const double t = seconds(m.utime);
          solve.add(t, {m.solve_time_us, m.cycle_time_us});
          if (phases.empty() || phases.back().second != m.phase) phases.emplace_back(t, m.phase);
        } else if (type == "sim_truth_t") {
          jolt_msgs::sim_truth_t m;
          if (!decodeAs(event.data, event.size, m)) return;
          if (monitor) {
            for (const jolt_msgs::object_state_t& object : m.objects) {
              Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
              pose.translation() =
                  Eigen::Vector3d(object.position[0], object.position[1], object.position[2]);
              pose.linear() = Eigen::Quaterniond(object.orientation[0], object.orientation[1],
                                                 object.orientation[2], object.orientation[3])
                                  .normalized()
                                  .toRotationMatrix();
              monitor->setObstaclePose(object.name, pose);
            }
          }
          for (const auto& impact : m.impacts) {
            contact.add(seconds(impact.utime_start),
                        {impact.normal_velocity_before, impact.normal_velocity_after});
          }
        }
      },
      health);
  std::vector<std::string> pngs;
  const std::string dir = std::filesystem::absolute(out_dir).string();
  if (!qd.empty()) {
    qd.write(dir + "/joint_velocity.dat");
    runGnuplot(dir + "/joint_velocity.gp",
               jointPlotScript(dir + "/joint_velocity.dat", dir + "/joint_velocity.png",
                               "joint velocity (red: bounds; dotted: phases)", "qd [rad/s]",
                               qd.joints, bounds.qd_max, phases));
    pngs.push_back(dir + "/joint_velocity.png");
    tau.write(dir + "/joint_torque.dat");
    runGnuplot(dir + "/joint_torque.gp",
               jointPlotScript(dir + "/joint_torque.dat", dir + "/joint_torque.png",
                               "commanded joint torque after saturation (red: bounds; dotted: "
                               "phases)",
                               "tau [Nm]", tau.joints, bounds.tau_max, phases));
    pngs.push_back(dir + "/joint_torque.png");
  }
  if (!solve.empty()) {
    solve.write(dir + "/solve_time.dat");
    std::ostringstream s;
    s << "set terminal pngcairo size 1200,500 noenhanced\nset output '" << dir
      << "/solve_time.png'\nset grid\nset xlabel 't [s]'\nset ylabel 'us'\n"
      << "set title 'controller timing (wall clock per cycle; dotted: phases)'\n"
      << "set key outside right top\n"
      << phaseMarkers(phases) << "plot '" << dir
      << "/solve_time.dat' using 1:2 with lines title 'QP solve', '' using 1:3 with lines "
         "title 'whole cycle'\n";
    runGnuplot(dir + "/solve_time.gp", s.str());
    pngs.push_back(dir + "/solve_time.png");
  }
  if (!contact.empty()) {
    contact.write(dir + "/contact_velocity.dat");
    std::ostringstream s;
    s << "set terminal pngcairo size 1200,500 noenhanced\nset output '" << dir
      << "/contact_velocity.png'\nset grid\nset xlabel 't [s]'\nset ylabel 'm/s'\n"
      << "set title 'contact normal velocity at impacts (SIM_TRUTH; dotted: phases)'\n"
      << "set key outside right top\n"
      << phaseMarkers(phases) << "plot '" << dir
      << "/contact_velocity.dat' using 1:2 with points pt 7 ps 1.5 title 'before', '' using "
         "1:3 with points pt 5 ps 1.5 title 'after'\n";
    runGnuplot(dir + "/contact_velocity.gp", s.str());
    pngs.push_back(dir + "/contact_velocity.png");
  }
  if (!clearance.empty()) {
    clearance.write(dir + "/clearance.dat");
    std::ostringstream s;
    s << "set terminal pngcairo size 1200,500 noenhanced\nset output '" << dir
      << "/clearance.png'\nset grid\nset xlabel 't [s]'\nset ylabel 'm'\n"
      << "set title 'minimum clearance, robot capsules to the controller obstacles (red: the "
         "safety distance; dotted: phases; gaps: nothing within "
      << control::ClearanceMonitor::kReach << " m)'\n"
      << "set key outside right top\n"
      << phaseMarkers(phases) << "plot '" << dir << "/clearance.dat' using 1:2 " << kDataStyle
      << " title 'clearance', " << monitor->safetyDistance() << " " << kBoundStyle
      << " title 'safety', 0 with lines lw 1 lc rgb 'black' notitle\n";
    runGnuplot(dir + "/clearance.gp", s.str());
    pngs.push_back(dir + "/clearance.png");
  }
  return pngs;
}

}  // namespace jolt::logtool

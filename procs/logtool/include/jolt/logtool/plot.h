// One plot style for every jolt PNG (jolt-log export --plots, the experiments of
// tools/experiment): gnuplot scripts drawn with pngcairo, each plot titled, the data in blue (a
// second series in orange), bounds in a strong red (thick, solid), phase entries as dotted grey
// lines with the phase name, the legend outside the data on the right (issue 15: "plots with
// titles, phase markers, bounds in a strong colour"; the experiments' old plots had none).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace jolt::logtool::plot {

inline constexpr const char* kDataStyle = "with lines lw 1.5 lc rgb '#1f77b4'";
inline constexpr const char* kSecondDataStyle = "with lines lw 1.5 lc rgb '#ff7f0e'";
inline constexpr const char* kBoundStyle = "with lines lw 3 lc rgb '#e00000'";
inline constexpr const char* kPhaseColour = "#606060";
// The legend beside the plot area, never over the data.
inline constexpr const char* kKeyOffData = "set key outside right top\n";
// Room above and below the autoscaled range, so a bound at the range's edge is not hidden in the
// plot's frame.
inline constexpr const char* kBoundsInView = "set offsets 0, 0, graph 0.08, graph 0.05\n";

// A phase entry: the time [s] and the name written along its marker.
using PhaseMark = std::pair<double, std::string>;

// gnuplot commands drawing a dotted vertical line at each phase entry [s] with the phase name
// written up along it (per panel: arrows and labels belong to the plot that follows; the
// commands first clear the previous panel's).
std::string phaseMarkers(const std::vector<PhaseMark>& phases);

// Writes `script` to `script_path` and runs gnuplot on it. Throws std::runtime_error naming the
// script and gnuplot's output when gnuplot cannot run or fails.
void runGnuplot(const std::string& script_path, const std::string& script);

}  // namespace jolt::logtool::plot

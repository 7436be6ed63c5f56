#include "jolt/logtool/plot.h"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace jolt::logtool::plot {

std::string phaseMarkers(const std::vector<PhaseMark>& phases) {
  std::ostringstream s;
  s << "unset arrow\nunset label\n";
  for (const auto& [t, name] : phases) {
    s << "set arrow from " << t << ", graph 0 to " << t << ", graph 1 nohead dt 3 lc rgb '"
      << kPhaseColour << "'\n"
      << "set label '" << name << "' at " << t << ", graph 0.97 rotate by 90 right offset 1,0 "
      << "font ',8' tc rgb '" << kPhaseColour << "'\n";
  }
  return s.str();
}

void runGnuplot(const std::string& script_path, const std::string& script) {
  std::ofstream(script_path) << script;
  const std::string command = "gnuplot " + script_path + " 2>&1";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run gnuplot");
  std::string output;
  char buffer[1024];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) output.append(buffer, n);
  const int status = pclose(pipe);
  if (status != 0) {
    throw std::runtime_error("gnuplot failed on " + script_path + ": " + output +
                             " (is gnuplot-nox installed?)");
  }
}

}  // namespace jolt::logtool::plot

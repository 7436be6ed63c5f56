// Where an experiment binary (tests/scenario_impact, _governor, _vision) writes its tables, CSV
// and plots: the run folder tools/experiment gives it in $JOLT_EXPERIMENT_DIR, else
// build/<name> (a plain ctest run). tools/experiment NAME runs the very same test binary, so
// the tests and the experiment are one code path.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace jolt::test_assets {

inline constexpr const char* kExperimentDirVariable = "JOLT_EXPERIMENT_DIR";

// The output folder (created): $JOLT_EXPERIMENT_DIR when set and not empty, else
// <build>/<default_name>.
inline std::string experimentOutputDir(const std::string& default_name) {
  const char* dir = std::getenv(kExperimentDirVariable);
  const std::string path =
      dir && dir[0] ? std::string(dir) : std::string(JOLT_BINARY_DIR) + "/" + default_name;
  std::filesystem::create_directories(path);
  return path;
}

}  // namespace jolt::test_assets

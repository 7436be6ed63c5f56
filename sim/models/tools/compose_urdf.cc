// Writes the URDF of a composed robot profile (configs/robots/<name>.yaml with `compose:`,
// jolt/config/robot_composition.h): a `world` root link, each part's URDF prefixed and mounted
// at its base (jolt::model::composeUrdf). The build runs it for the composed profiles
// (sim/models/CMakeLists.txt), before urdf_to_mjcf turns the result into the robot MJCF.
//
// Usage: jolt_compose_urdf --profile configs/robots/dual_panda.yaml --out dual_panda.urdf
// A part's URDF is its profile's `urdf:` asset path ($JOLT_ASSETS_DIR, else build/assets).
// Exit 78 on a config error, 1 on a model error.
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "jolt/cli/arg_parser.h"
#include "jolt/config/robot_composition.h"
#include "jolt/config/yaml_archive.h"
#include "jolt/model/model.h"
#include "jolt/model/urdf_compose.h"

namespace {

constexpr int kExitConfigError = 78;  // lcmio::kExitConfigError (EX_CONFIG)

std::string ReadFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error("cannot read " + path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::string ComposedUrdf(const std::string& profile_file) {
  const jolt::config::Node composite = jolt::config::loadFile(profile_file);
  std::vector<jolt::model::UrdfPart> parts;
  const std::vector<jolt::config::RobotPartConfig> configs = jolt::config::robotParts(composite);
  for (size_t i = 0; i < configs.size(); ++i) {
    const std::string file = jolt::config::partProfileFile(composite, i, configs[i].profile);
    const jolt::config::Node part = jolt::config::loadFile(file);
    const std::string urdf = jolt::config::resolveAssetPath(part.get<std::string>("urdf"));
    parts.push_back({configs[i].prefix, ReadFile(urdf), urdf, configs[i].base.isometry()});
  }
  return jolt::model::composeUrdf(composite.get<std::string>("name"), parts);
}

}  // namespace

int main(int argc, char** argv) {
  std::string profile, out;
  jolt::cli::ArgParser parser("jolt_compose_urdf", "writes the URDF of a composed robot profile");
  parser.option("--profile", &profile, "FILE", "the composed robot profile").required();
  parser.option("--out", &out, "FILE", "the URDF to write").required();
  if (const int exit_code = parser.parseOrExitCode(argc, argv); exit_code >= 0) return exit_code;
  try {
    const std::string urdf = ComposedUrdf(profile);
    std::ofstream file(out);
    file << urdf;
    if (!file) throw std::runtime_error("cannot write " + out);
  } catch (const jolt::config::ConfigError& error) {
    std::cerr << "jolt_compose_urdf: config error: " << error.what() << "\n";
    return kExitConfigError;
  } catch (const std::exception& error) {
    std::cerr << "jolt_compose_urdf: " << profile << ": " << error.what() << "\n";
    return 1;
  }
  return 0;
}

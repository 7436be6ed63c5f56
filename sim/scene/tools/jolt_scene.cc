// jolt-scene: prints (or writes) the MuJoCo MJCF of a scene declaration (jolt/scene/scene.h).
//   jolt-scene FILE [--robot NAME] [--out OUT.xml]
// FILE is a scenario config (its `scene:` section around its `robot:`) or a scene fragment
// (configs/scenes/*.yaml, whose top level is the declaration), which needs the robot profile
// it stands around (--robot panda: configs/robots/panda.yaml). The build generates
// build/assets/panda_scene.xml from configs/scenes/panda_scene.yaml this way. Exit 78 on a
// config or usage error.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "jolt/cli/arg_parser.h"
#include "jolt/config/yaml_archive.h"
#include "jolt/scene/scene_config.h"
#include "jolt/sim/scene_mjcf.h"

namespace {
constexpr int kExitConfigError = 78;  // lcmio::kExitConfigError (EX_CONFIG)
}

int main(int argc, char** argv) {
  std::string file, out, robot;
  jolt::cli::ArgParser parser("jolt-scene", "prints the MuJoCo MJCF of a scene declaration");
  parser.positional("FILE", &file, "a scenario (its scene:) or a scene fragment (configs/scenes/)");
  parser.option("--robot", &robot, "NAME",
                "the robot profile a scene fragment stands around (configs/robots/NAME.yaml); "
                "a scenario names its own");
  parser.option("--out", &out, "OUT.xml", "write the MJCF there instead of stdout");
  if (const int exit_code = parser.parseOrExitCode(argc, argv); exit_code >= 0) return exit_code;
  try {
    const jolt::config::Node root = jolt::config::loadFile(file);
    const bool scenario = root.has("scene");
    if (scenario && !robot.empty()) {
      throw jolt::config::ConfigError(file + ": --robot " + robot +
                                      ": a scenario names its robot itself (`robot:`)");
    }
    if (!scenario && robot.empty()) {
      throw jolt::config::ConfigError(
          file + ": a scene fragment needs --robot NAME (the robot profile it stands around)");
    }
    const jolt::scene::Scene scene =
        scenario
            ? *jolt::scene::sceneFromConfig(root)
            : jolt::scene::sceneFromFragment(
                  root, jolt::config::loadString("robot: " + robot + "\n", "--robot")["robot"]);
    const std::string mjcf = jolt::sim::sceneToMjcf(scene, jolt::sim::installedAssets(scene));
    if (out.empty()) {
      std::cout << mjcf;
    } else {
      std::ofstream(out) << mjcf;
    }
  } catch (const jolt::config::ConfigError& error) {
    std::cerr << "jolt-scene: config error: " << error.what() << "\n";
    return kExitConfigError;
  } catch (const std::exception& error) {
    std::cerr << "jolt-scene: " << file << ": " << error.what() << "\n";
    return 1;
  }
  return 0;
}

// Physics steps per second of a scene (default: the Panda scene) with gravity-compensating
// torques, and CPU (OSMesa) render time per frame.
//   bench_sim [--scene FILE] [--steps N] [--frames N] [--camera NAME] [--width W] [--height H]
//             [--render-threads N]   (llvmpipe threads; default: one per core)
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "jolt/sim/camera.h"
#include "jolt/sim/command_gate.h"
#include "jolt/sim/simulator.h"

namespace {

double percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const size_t index =
      std::min(values.size() - 1, static_cast<size_t>(p * (values.size() - 1) + 0.5));
  return values[index];
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene = std::string(JOLT_BINARY_DIR) + "/assets/panda_scene.xml";
  std::string camera = "cam_front";
  int steps = 20000, frames = 100, width = 640, height = 480;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument("missing value after " + arg);
      return argv[++i];
    };
    if (arg == "--scene")
      scene = next();
    else if (arg == "--steps")
      steps = std::stoi(next());
    else if (arg == "--frames")
      frames = std::stoi(next());
    else if (arg == "--camera")
      camera = next();
    else if (arg == "--width")
      width = std::stoi(next());
    else if (arg == "--height")
      height = std::stoi(next());
    else if (arg == "--render-threads")
      setenv("LP_NUM_THREADS", next().c_str(), 1);
    else {
      std::fprintf(stderr, "unknown argument '%s'\n", arg.c_str());
      return 2;
    }
  }
  try {
    jolt::sim::SimOptions options;
    options.scene_path = scene;
    // The Panda's zero pose violates joint 4's range: start from its "ready" pose.
    if (scene.find("panda_scene.xml") != std::string::npos) {
      options.initial_q = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};
    }
    jolt::sim::Simulator sim(options);
    mjData* bias = mj_makeData(sim.model());
    const int n = sim.numJoints();

    // Gravity compensation from a separate mjData (qfrc_bias at qd = 0), as a controller would.
    jolt::sim::DriveDecision decision;
    decision.state = jolt::sim::DriveState::kOk;
    decision.tau_requested.assign(n, 0.0);
    decision.tau_applied.assign(n, 0.0);
    // Gravity compensation of the initial pose from a separate mjData (qfrc_bias at qd = 0),
    // held constant: the arm stays near rest, as under a controller.
    mju_copy(bias->qpos, sim.data()->qpos, sim.model()->nq);
    mj_forward(sim.model(), bias);
    for (int i = 0; i < n; ++i) {
      const int dof =
          sim.model()
              ->jnt_dofadr[mj_name2id(sim.model(), mjOBJ_JOINT, sim.jointNames()[i].c_str())];
      decision.tau_applied[i] = decision.tau_requested[i] = bias->qfrc_bias[dof];
    }
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) sim.step(decision);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("scene %s: %d joints, nv %d, timestep %.4f s\n", scene.c_str(), n, sim.model()->nv,
                sim.timestep());
    std::printf(
        "Simulator::step (mj_step + robot state + ground truth): %.0f steps/s "
        "(%.1f x real time)\n",
        steps / seconds, steps / seconds * sim.timestep());

    // Physics alone (mj_step only), for reference.
    mjData* raw = mj_makeData(sim.model());
    mju_copy(raw->qpos, sim.data()->qpos, sim.model()->nq);
    mju_copy(raw->ctrl, sim.data()->ctrl, sim.model()->nu);
    const auto raw_start = std::chrono::steady_clock::now();
    for (int k = 0; k < steps; ++k) mj_step(sim.model(), raw);
    const double raw_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - raw_start).count();
    std::printf("mj_step alone: %.0f steps/s\n", steps / raw_seconds);

    if (frames > 0) {
      jolt::sim::CameraRenderer renderer(sim.model(), width, height);
      const int camera_id = renderer.cameraId(camera);
      mjData* view = mj_makeData(sim.model());
      mju_copy(view->qpos, sim.data()->qpos, sim.model()->nq);
      mj_forward(sim.model(), view);
      renderer.render(view, camera_id, width, height, 0);  // warm-up (texture upload)
      std::vector<double> ms;
      for (int f = 0; f < frames; ++f) {
        const auto t0 = std::chrono::steady_clock::now();
        renderer.render(view, camera_id, width, height, 0);
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
      }
      std::printf(
          "render %s %dx%d (OSMesa, CPU): median %.1f ms, p99 %.1f ms per frame "
          "(%d frames)\n",
          camera.c_str(), width, height, percentile(ms, 0.5), percentile(ms, 0.99), frames);
      mj_deleteData(view);
    }
    mj_deleteData(raw);
    mj_deleteData(bias);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_sim: %s\n", e.what());
    return 1;
  }
  return 0;
}

// bench_model: per-cycle cost of the controller's model update for the Panda, next to MuJoCo
// doing the same work on the same URDF in the same run.
//
//   jolt:   update(q, qd) [FK + velocities, CRBA M, RNEA h, g, COM + COM Jacobian, L^T D L]
//           + frameJacobian + frameJdotQd of panda_contact
//   MuJoCo: mj_kinematics, mj_comPos, mj_crb, mj_factorM, mj_comVel, mj_rne (qfrc_bias),
//           mj_jac at panda_contact, mj_jacSubtreeCom (the mj_forward subset giving the same
//           quantities); mj_forward is printed for reference.
//
// Usage: bench_model [iterations] [urdf]
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "jolt/model/algorithms.h"

namespace {

struct Stats {
  double median_us, p99_us;
};

template <typename Work>
Stats Time(int iterations, Work&& work) {
  std::vector<double> samples(iterations);
  for (int i = 0; i < iterations / 10; ++i) work(i);  // warm caches and branch predictors
  for (int i = 0; i < iterations; ++i) {
    const auto start = std::chrono::steady_clock::now();
    work(i);
    const auto stop = std::chrono::steady_clock::now();
    samples[i] = std::chrono::duration<double, std::micro>(stop - start).count();
  }
  std::sort(samples.begin(), samples.end());
  return {samples[iterations / 2], samples[std::min(iterations - 1, iterations * 99 / 100)]};
}

}  // namespace

int main(int argc, char** argv) {
  using namespace jolt::model;
  const int iterations = argc > 1 ? std::atoi(argv[1]) : 20000;
  const std::string urdf = argc > 2 ? argv[2] : std::string(JOLT_ASSETS_DIR) + "/panda.urdf";
  const Model model = Model::fromUrdfFile(urdf);
  Data data(model);
  const int nv = model.nv();
  const int contact = model.frameId("panda_contact");

  char error[1000] = "";
  mjModel* m = mj_loadXML(urdf.c_str(), nullptr, error, sizeof(error));
  if (!m) {
    std::fprintf(stderr, "MuJoCo cannot load %s: %s\n", urdf.c_str(), error);
    return 1;
  }
  mjData* d = mj_makeData(m);
  const int contact_body = mj_name2id(m, mjOBJ_BODY, "panda_contact");

  // A pool of random states so neither side benefits from repeating one input.
  constexpr int kStates = 1024;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Eigen::VectorXd> qs(kStates), qds(kStates);
  for (int s = 0; s < kStates; ++s) {
    qs[s] = Eigen::VectorXd(nv);
    qds[s] = Eigen::VectorXd(nv);
    for (int i = 0; i < nv; ++i) {
      qs[s][i] = 1.5 * unit(rng);
      qds[s][i] = 2.0 * unit(rng);
    }
  }

  Matrix6Xd J(6, nv);
  Vector6d jdot_qd;
  double sink = 0.0;
  const Stats jolt_stats = Time(iterations, [&](int i) {
    const int s = i % kStates;
    update(model, data, qs[s], qds[s]);
    frameJacobian(model, data, contact, J);
    jdot_qd = frameJdotQd(model, data, contact);
    sink += J(0, 0) + jdot_qd[0] + data.factor(0, 0);
  });

  std::vector<mjtNum> jacp(3 * nv), jacr(3 * nv), jac_com(3 * nv);
  auto set_state = [&](int s) {
    for (int i = 0; i < nv; ++i) {
      d->qpos[i] = qs[s][i];
      d->qvel[i] = qds[s][i];
    }
  };
  const Stats mujoco_subset = Time(iterations, [&](int i) {
    set_state(i % kStates);
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_crb(m, d);
    mj_factorM(m, d);
    mj_comVel(m, d);
    mj_rne(m, d, 0, d->qfrc_bias);
    mj_jac(m, d, jacp.data(), jacr.data(), d->xpos + 3 * contact_body, contact_body);
    mj_jacSubtreeCom(m, d, jac_com.data(), 0);
    sink += jacp[0] + d->qfrc_bias[0] + d->qLD[0];
  });
  const Stats mujoco_forward = Time(iterations, [&](int i) {
    set_state(i % kStates);
    mj_forward(m, d);
    sink += d->qacc[0];
  });

  std::printf("bench_model: %s, nv = %d, %d iterations (times per call, microseconds)\n",
              model.name().c_str(), nv, iterations);
  std::printf("%-58s %10s %10s\n", "work", "median", "p99");
  std::printf("%-58s %10.3f %10.3f\n", "jolt update + contact Jacobian + Jdot qd",
              jolt_stats.median_us, jolt_stats.p99_us);
  std::printf("%-58s %10.3f %10.3f\n",
              "MuJoCo subset (kin, comPos, crb, factorM, comVel, rne, jac)",
              mujoco_subset.median_us, mujoco_subset.p99_us);
  std::printf("%-58s %10.3f %10.3f\n", "MuJoCo mj_forward (reference, incl. collision)",
              mujoco_forward.median_us, mujoco_forward.p99_us);
  std::printf("target: jolt median < 3 us -> %s   (checksum %.3g)\n",
              jolt_stats.median_us < 3.0 ? "met" : "NOT met", sink);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}

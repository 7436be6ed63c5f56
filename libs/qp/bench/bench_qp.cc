// Per-solve latency of jolt::qp::Solver on control-loop-like problem sequences.
//
// Each case is a fixed-seed random strictly convex QP, feasible by construction (rows are placed
// around C x0), with two-sided rows of which roughly n/2 end active. Before every solve the
// gradient and the row bounds drift slightly, as between two cycles of a 1 kHz loop. "cold"
// solves from scratch, "warm" starts from the previous active set. Only the solve() call is
// timed. Usage: bench_qp [--samples N] [--filter NAME] (default 20000 samples; the
// MPC case runs samples / 50).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "jolt/qp/solver.h"

namespace {

using jolt::qp::Options;
using jolt::qp::Problem;
using jolt::qp::Result;
using jolt::qp::Solver;
using jolt::qp::Status;

// How far (in standard deviations per coordinate) the unconstrained minimum lies from x0: tuned
// so that about n/2 rows end active.
constexpr double kTargetDistance = 1.0;

struct Case {
  const char* name;
  int n;
  int m;
  bool bounds;
  int samples;
};

struct Sequence {
  Problem base;
  Problem current;
};

Sequence makeSequence(const Case& c, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Sequence s;
  Problem& p = s.base;
  p.resize(c.n, 0, c.m, c.bounds);
  Eigen::MatrixXd M(c.n, c.n);
  for (int i = 0; i < M.size(); ++i) M(i) = normal(rng);
  p.H = M * M.transpose() / c.n + Eigen::MatrixXd::Identity(c.n, c.n);
  Eigen::VectorXd x0(c.n);
  for (int i = 0; i < c.n; ++i) x0[i] = normal(rng);
  for (int i = 0; i < p.C.size(); ++i) p.C(i) = normal(rng);
  const Eigen::VectorXd cx0 = p.C * x0;
  for (int i = 0; i < c.m; ++i) {
    // Widths proportional to the row norm, so the feasible set does not shrink as n grows.
    const double norm = p.C.row(i).norm();
    p.l[i] = cx0[i] - norm * (0.2 + uniform(rng));
    p.u[i] = cx0[i] + norm * (0.2 + uniform(rng));
  }
  if (c.bounds) {
    p.x_lower = x0.array() - 1.0;
    p.x_upper = x0.array() + 1.0;
  }
  // The unconstrained minimum lies far from x0, so that many rows bind.
  Eigen::VectorXd target(c.n);
  for (int i = 0; i < c.n; ++i) target[i] = x0[i] + kTargetDistance * normal(rng);
  p.g = -p.H * target;
  s.current = p;
  return s;
}

// Small bounded perturbation around the base data (bounds keep a margin around C x0).
void drift(Sequence& s, std::mt19937& rng) {
  std::uniform_real_distribution<double> noise(-1e-3, 1e-3);
  for (int i = 0; i < s.base.g.size(); ++i) s.current.g[i] = s.base.g[i] + noise(rng);
  for (int i = 0; i < s.base.l.size(); ++i) {
    const double shift = noise(rng);
    s.current.l[i] = s.base.l[i] + shift;
    s.current.u[i] = s.base.u[i] + shift;
  }
}

struct Stats {
  double median_us;
  double p99_us;
  double mean_iterations;
  double mean_active;
  int failures;
};

Stats run(const Case& c, bool warm) {
  std::mt19937 rng(1234 + c.n);
  Sequence s = makeSequence(c, rng);
  Solver solver(c.n, 0, c.m);
  const Options options;
  solver.solve(s.current, options);
  std::vector<double> times;
  times.reserve(c.samples);
  long iterations = 0;
  long active = 0;
  int failures = 0;
  const int warmup = std::max(10, c.samples / 50);
  for (int k = 0; k < c.samples + warmup; ++k) {
    drift(s, rng);
    const auto start = std::chrono::steady_clock::now();
    const Result& r = warm ? solver.solve(s.current, options, solver.result().active_set)
                           : solver.solve(s.current, options);
    const auto stop = std::chrono::steady_clock::now();
    if (k < warmup) continue;
    times.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    iterations += r.iterations;
    active += static_cast<long>(r.active_set.size());
    failures += r.status != Status::kOptimal;
  }
  std::sort(times.begin(), times.end());
  Stats stats;
  stats.median_us = times[times.size() / 2];
  stats.p99_us = times[std::min(times.size() - 1, times.size() * 99 / 100)];
  stats.mean_iterations = static_cast<double>(iterations) / c.samples;
  stats.mean_active = static_cast<double>(active) / c.samples;
  stats.failures = failures;
  return stats;
}

}  // namespace

int main(int argc, char** argv) {
  int samples = 20000;
  const char* filter = "";
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--samples") == 0 && i + 1 < argc) {
      samples = std::max(100, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--filter") == 0 && i + 1 < argc) {
      filter = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--samples N] [--filter SUBSTRING_OF_CASE_NAME]\n", argv[0]);
      return 2;
    }
  }
  const Case cases[] = {
      {"control n=7", 7, 20, false, samples},
      {"control n=14", 14, 40, false, samples},
      {"control n=30", 30, 80, false, samples},
      {"mpc n=140", 140, 600, true, std::max(100, samples / 50)},
  };
  std::printf("jolt::qp::Solver per-solve latency (drifting data, %d samples; mpc: %d)\n", samples,
              std::max(100, samples / 50));
  std::printf("%-14s %5s %5s %6s %6s | %11s %11s | %8s %8s %5s\n", "case", "n", "m", "bounds",
              "start", "median[us]", "p99[us]", "iters", "active", "fail");
  int total_failures = 0;
  for (const Case& c : cases) {
    if (std::strstr(c.name, filter) == nullptr) continue;
    for (bool warm : {false, true}) {
      const Stats s = run(c, warm);
      total_failures += s.failures;
      std::printf("%-14s %5d %5d %6s %6s | %11.2f %11.2f | %8.1f %8.1f %5d\n", c.name, c.n, c.m,
                  c.bounds ? "yes" : "no", warm ? "warm" : "cold", s.median_us, s.p99_us,
                  s.mean_iterations, s.mean_active, s.failures);
    }
  }
  return total_failures == 0 ? 0 : 1;
}

// The effective-mass posture (issue 21, docs/impact.md "Effective-mass posture"): during the
// approach a `directional_inertia` task in `mode: minimise` along the wall normal moves the arm
// in the null space of the contact point so that lambda_n = n^T Lambda_t n falls; the sticking
// impulse n^T I = (1 + e) lambda_n |v_n| falls with it and the same impact-aware rows (a)
// admit a higher contact speed. Lock-step on configs/impact_wall.yaml, judged on SIM_TRUTH, in
// two approach poses (the config's and one 10 cm lower), with and without the task, under the
// robust rows (r) (the nominal rows (a) already carry up to 1.18x at the cap: docs/impact.md,
// which would hide whether the posture is safe).
//   build/bin/test_impact_posture
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "impact_harness.h"

namespace jolt::impact_scenario {
namespace {

constexpr double kReference = 0.8;  // [m/s] above every cap: the rows set the contact speed
// Tried (docs): weight 10 and max_joint_speed 0.5 moved lambda_n by < 0.2 %; relaxing the
// ee_hold orientation (x 0.1, x 0.01) let lambda_n fall 2-7 % but the hand's turn broke the
// corner-hit model (carried 1.15-130x). Weight 100 at 2 rad/s uses the self-motion only.
constexpr double kTaskWeight = 100.0;
constexpr double kGradientGain = 2.0;   // beta2 [rad/s per kg]
constexpr double kMaxJointSpeed = 2.0;  // [rad/s]

struct Pose {
  const char* name;
  double dz;  // [m] added to the pad's approach pose (pre_position, ee_hold, retreat)
};

Adjust approach(const Pose& pose, bool lower_inertia) {
  return [pose, lower_inertia](YAML::Node controller) {
    YAML::Node sequence = controller["sequence"];
    sequence[0]["tasks"]["ee_pose"]["target"][2] =
        sequence[0]["tasks"]["ee_pose"]["target"][2].as<double>() + pose.dz;
    sequence[1]["tasks"]["ee_hold"]["target"][2] =
        sequence[1]["tasks"]["ee_hold"]["target"][2].as<double>() + pose.dz;
    sequence[2]["tasks"]["ee_pose"]["target"][2] =
        sequence[2]["tasks"]["ee_pose"]["target"][2].as<double>() + pose.dz;
    if (!lower_inertia) return;
    YAML::Node task;
    task["type"] = "directional_inertia";
    task["frame"] = "panda_contact";
    task["offset"] = controller["qp"]["constraints"]["impact"]["contacts"][0]["offset"];
    task["mode"] = "minimise";
    task["direction"] = controller["qp"]["constraints"]["impact"]["contacts"][0]["normal"];
    task["beta2"] = kGradientGain;
    task["max_joint_speed"] = kMaxJointSpeed;
    controller["qp"]["tasks"]["impact_inertia"] = task;
    sequence[1]["tasks"]["impact_inertia"]["weight"] = kTaskWeight;
    sequence[2]["tasks"]["impact_inertia"]["weight"] = 0.0;  // phase weights persist
  };
}

TEST(ImpactPosture, LowerEffectiveMassAdmitsAHigherContactSpeed) {
  const std::string config = kConfigDir + "impact_wall.yaml";
  std::printf(
      "\nEffective-mass posture (v_ref %.1f m/s, robust rows (r), same bounds)\n"
      "pose          task | lambda_n kg | v_cont | carr/res | viol | fallb | end\n",
      kReference);
  for (const Pose& pose : {Pose{"config", 0.0}, Pose{"lower_10cm", -0.10}}) {
    RunResult without = run(config, Kind::kRobust, kReference, false, approach(pose, false));
    RunResult with = run(config, Kind::kRobust, kReference, false, approach(pose, true));
    for (const auto& [label, r] : {std::pair{"off", &without}, std::pair{"on ", &with}}) {
      std::printf("%-12s  %s | %11.3f | %6.3f | %8.2f | %4lld | %5d | %s\n", pose.name, label,
                  r->normal_inertia, r->contact_velocity, r->carried_load_ratio,
                  static_cast<long long>(r->violations), r->fallback_cycles, r->end_phase.c_str());
    }
    const double gain = with.contact_velocity / without.contact_velocity - 1.0;
    std::printf("%-12s  lambda_n %.3f -> %.3f kg (%+.0f %%), admissible contact speed %+.1f %%\n",
                pose.name, without.normal_inertia, with.normal_inertia,
                100.0 * (with.normal_inertia / without.normal_inertia - 1.0), 100.0 * gain);
    SCOPED_TRACE(pose.name);
    ASSERT_TRUE(without.hit && with.hit);
    EXPECT_LT(with.normal_inertia, without.normal_inertia);
    EXPECT_GT(with.contact_velocity, without.contact_velocity);
    EXPECT_EQ(with.violations, 0);
    EXPECT_EQ(with.fallback_cycles, 0);
    EXPECT_TRUE(with.finished);
    EXPECT_EQ(with.end_phase, "done");
  }
}

}  // namespace
}  // namespace jolt::impact_scenario

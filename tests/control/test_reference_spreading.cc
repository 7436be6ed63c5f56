// ReferenceSpreading (the mode machine of the four policies of seed 000 Fig. 8) and
// SpreadTrajectory (the extended ante/post references), jolt/control/reference_spreading.h.
#include "jolt/control/reference_spreading.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/config/yaml_archive.h"

namespace jolt::control {
namespace {

using Detected = std::bitset<ReferenceSpreadingConfig::kMaxContacts>;
constexpr double kNominal = 1.0;  // T [s]
constexpr double kCycle = 1e-3;   // control period [s]

ReferenceSpreadingConfig configFor(const char* policy, int contacts = 2) {
  ReferenceSpreadingConfig config;
  config.policy = policy;
  config.nominal_impact_time_s = kNominal;
  config.num_contacts = contacts;
  return config;
}

SpreadTrajectoryConfig approach() {
  SpreadTrajectoryConfig c;
  c.start_time_s = 0.2;
  c.start_position = {0.0, 0.3, 0.2};
  c.impact_position = {0.0, 0.15, 0.2};
  c.ante_velocity = {0.0, -0.4, 0.0};
  c.post_velocity = {0.0, 0.0, 0.0};
  c.end_time_s = 2.0;
  c.end_position = {0.0, 0.14, 0.3};
  return c;
}

// Runs the machine from 0 to `until` with contact k detected from detect_times[k] on.
std::vector<SpreadingCommand> run(ReferenceSpreading& rs, const std::vector<double>& detect_times,
                                  double until = 1.5) {
  std::vector<SpreadingCommand> commands;
  for (int i = 0; i * kCycle <= until; ++i) {
    const double t = i * kCycle;
    Detected detected;
    for (size_t k = 0; k < detect_times.size(); ++k) detected[k] = t >= detect_times[k];
    commands.push_back(rs.update(t, detected));
  }
  return commands;
}

TEST(SpreadTrajectory, MeetsItsBoundaryConditionsAndItsRatesAreDerivatives) {
  const SpreadTrajectoryConfig c = approach();
  const SpreadTrajectory trajectory(c, kNominal);
  const PoseReference start = trajectory.ante(c.start_time_s);
  EXPECT_NEAR((start.position - c.start_position).norm(), 0.0, 1e-12);
  EXPECT_NEAR(start.velocity.norm(), 0.0, 1e-12);
  const PoseReference at_impact = trajectory.ante(kNominal);
  EXPECT_NEAR((at_impact.position - c.impact_position).norm(), 0.0, 1e-12);
  EXPECT_NEAR((at_impact.velocity.head<3>() - c.ante_velocity).norm(), 0.0, 1e-12);
  EXPECT_NEAR(at_impact.acceleration.norm(), 0.0, 1e-9);
  const PoseReference post_at_impact = trajectory.post(kNominal);
  EXPECT_NEAR((post_at_impact.position - c.impact_position).norm(), 0.0, 1e-12);
  EXPECT_NEAR((post_at_impact.velocity.head<3>() - c.post_velocity).norm(), 0.0, 1e-12);
  const PoseReference end = trajectory.post(c.end_time_s);
  EXPECT_NEAR((end.position - c.end_position).norm(), 0.0, 1e-12);
  EXPECT_NEAR(end.velocity.norm(), 0.0, 1e-12);
  // Velocity and acceleration are the derivatives of position and velocity (central
  // differences) everywhere on both references, extensions included.
  constexpr double kStep = 1e-6;
  for (double t = 0.0; t <= 2.5; t += 0.0137) {
    for (bool post : {false, true}) {
      auto at = [&](double time) { return post ? trajectory.post(time) : trajectory.ante(time); };
      const PoseReference r = at(t), plus = at(t + kStep), minus = at(t - kStep);
      const Eigen::Vector3d velocity = (plus.position - minus.position) / (2 * kStep);
      const Eigen::Vector3d acceleration =
          (plus.velocity.head<3>() - minus.velocity.head<3>()) / (2 * kStep);
      EXPECT_NEAR((velocity - r.velocity.head<3>()).norm(), 0.0, 1e-6) << "t " << t;
      EXPECT_NEAR((acceleration - r.acceleration.head<3>()).norm(), 0.0, 1e-3) << "t " << t;
    }
  }
}

TEST(SpreadTrajectory, ExtensionsContinueAtTheImpactVelocities) {
  const SpreadTrajectoryConfig c = approach();
  const SpreadTrajectory trajectory(c, kNominal);
  constexpr double kAfter = 0.03;
  const PoseReference ante = trajectory.ante(kNominal + kAfter);
  EXPECT_NEAR((ante.position - (c.impact_position + kAfter * c.ante_velocity)).norm(), 0, 1e-12);
  EXPECT_NEAR(ante.acceleration.norm(), 0.0, 1e-12);
  const Eigen::Vector3d other_post_velocity(0.0, -0.05, 0.0);
  SpreadTrajectoryConfig moving = c;
  moving.post_velocity = other_post_velocity;
  const PoseReference post = SpreadTrajectory(moving, kNominal).post(kNominal - kAfter);
  EXPECT_NEAR((post.position - (c.impact_position - kAfter * other_post_velocity)).norm(), 0,
              1e-12);
  EXPECT_NEAR((post.velocity.head<3>() - other_post_velocity).norm(), 0.0, 1e-12);
}

TEST(SpreadTrajectory, RejectsTimesOutOfOrder) {
  SpreadTrajectoryConfig c = approach();
  c.end_time_s = 0.9;
  EXPECT_THROW(SpreadTrajectory(c, kNominal), std::invalid_argument);
  c = approach();
  c.ante_velocity.x() = std::nan("");
  EXPECT_THROW(SpreadTrajectory(c, kNominal), std::invalid_argument);
}

TEST(ReferenceSpreading, NoSpreadingSwitchesByTheClockWhateverTheImpacts) {
  ReferenceSpreading rs(configFor("none"));
  run(rs, {kNominal + 0.02, kNominal + 0.05});
  EXPECT_DOUBLE_EQ(rs.postStartTime(), kNominal);
  EXPECT_NEAR(rs.firstImpactTime(), kNominal + 0.02, 1e-9);
  EXPECT_NEAR(rs.lastImpactTime(), kNominal + 0.05, 1e-9);
  EXPECT_TRUE(std::isnan(rs.interimStartTime()));
}

TEST(ReferenceSpreading, NoInterimSwitchesOnTheFirstDetectedImpactEarlyOrLate) {
  for (double offset : {-0.02, 0.0, 0.03}) {
    ReferenceSpreading rs(configFor("no_interim"));
    const auto commands = run(rs, {kNominal + offset, kNominal + offset + 0.01});
    EXPECT_NEAR(rs.postStartTime(), kNominal + offset, 1e-9) << offset;
    EXPECT_TRUE(std::all_of(commands.begin(), commands.end(),
                            [](const SpreadingCommand& c) { return c.velocity_feedback; }));
    EXPECT_FALSE(rs.missedImpact());
  }
}

TEST(ReferenceSpreading, InterimLastsFromTheFirstToTheLastImpactPlusSettleWithoutVelocityFeedback) {
  const ReferenceSpreadingConfig config = configFor("interim");
  ReferenceSpreading rs(config);
  const double first = kNominal + 0.01, last = kNominal + 0.04;
  const auto commands = run(rs, {first, last});
  EXPECT_NEAR(rs.interimStartTime(), first, 1e-9);
  EXPECT_NEAR(rs.postStartTime(), last + config.interim_settle_s, 1e-9);
  for (size_t i = 0; i < commands.size(); ++i) {
    const double t = i * kCycle;
    const bool interim = t >= first - 1e-9 && t < last + config.interim_settle_s - 1e-9;
    EXPECT_EQ(commands[i].mode == SpreadingMode::kInterim, interim) << "t " << t;
    EXPECT_EQ(commands[i].velocity_feedback, !interim) << "t " << t;
    EXPECT_EQ(commands[i].use_post_reference, t >= last + config.interim_settle_s - 1e-9);
  }
  EXPECT_FALSE(rs.missedImpact());
}

TEST(ReferenceSpreading, FeedbackWindowTurnsVelocityFeedbackOffAroundTheNominalTimeOnly) {
  const ReferenceSpreadingConfig config = configFor("feedback_window");
  ReferenceSpreading rs(config);
  const auto commands = run(rs, {kNominal + 0.05, kNominal + 0.05});
  for (size_t i = 0; i < commands.size(); ++i) {
    const double t = i * kCycle;
    EXPECT_EQ(commands[i].velocity_feedback,
              std::abs(t - kNominal) >= config.feedback_window_s - 1e-9)
        << "t " << t;
  }
  EXPECT_DOUBLE_EQ(rs.postStartTime(), kNominal);
}

TEST(ReferenceSpreading, AMissedDetectionEndsTheInterimAtItsLongestAndSaysSo) {
  const ReferenceSpreadingConfig config = configFor("interim");
  ReferenceSpreading one(config);
  run(one, {kNominal});  // the second contact is never detected
  EXPECT_NEAR(one.postStartTime(), kNominal + config.interim_max_s, 1e-9);
  EXPECT_TRUE(one.missedImpact());
  ReferenceSpreading none(config);
  run(none, {});  // nothing hit: post at the end of the extension
  EXPECT_NEAR(none.postStartTime(), kNominal + config.extension_s, 1e-9);
  EXPECT_TRUE(std::isnan(none.interimStartTime()));
  EXPECT_TRUE(none.missedImpact());
}

TEST(ReferenceSpreading, ResetStartsOver) {
  ReferenceSpreading rs(configFor("interim"));
  run(rs, {kNominal, kNominal});
  ASSERT_EQ(rs.command().mode, SpreadingMode::kPost);
  rs.reset();
  EXPECT_EQ(rs.command().mode, SpreadingMode::kAnte);
  EXPECT_TRUE(std::isnan(rs.postStartTime()));
  EXPECT_FALSE(rs.update(0.0, Detected{}).use_post_reference);
}

TEST(ReferenceSpreading, BadConfigsNameTheKeyAndTheValue) {
  auto loadText = [](const char* text) {
    return config::load<ReferenceSpreadingConfig>(
        config::Node(YAML::Load(text), "spread.yaml", "reference_spreading"));
  };
  try {
    loadText("{policy: sometimes, nominal_impact_time_s: 1}");
    FAIL() << "unknown policy accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("policy"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sometimes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(loadText("{policy: interim}"), config::ConfigError);  // T is required
  EXPECT_THROW(loadText("{nominal_impact_time_s: 1, num_contacts: 0}"), config::ConfigError);
  const ReferenceSpreadingConfig loaded =
      loadText("{policy: no_interim, nominal_impact_time_s: 1.5, num_contacts: 3}");
  EXPECT_EQ(loaded.policyKind(), SpreadingPolicy::kNoInterim);
  ReferenceSpreadingConfig bad = configFor("interim");
  bad.interim_max_s = 0.001;
  try {
    ReferenceSpreading rs(bad);
    FAIL() << "interim_max_s < interim_settle_s accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("interim_max_s"), std::string::npos) << e.what();
  }
}

// What the policies are for (seed 000 Fig. 8), on the smallest system that shows it: two unit
// point masses (the two arms' normal directions), each tracking its own spread reference with
// u = a* + Kd (v* - v) + Kp (p* - p) towards its own wall, which it hits inelastically (velocity
// to zero, the wall holds it). Arm 0 hits at the nominal time, arm 1 `lateness` later (its wall
// is further). Returns the largest |u| after the nominal time minus the cycle (the input peak).
double peakInput(const char* policy, double lateness) {
  constexpr double kStiffness = 400.0, kDamping = 40.0;  // [1/s^2], [1/s] (critical)
  constexpr double kApproachSpeed = 0.4;                 // [m/s]
  ReferenceSpreading rs(configFor(policy));
  SpreadTrajectoryConfig c;
  c.start_time_s = 0.0;
  c.start_position.x() = -0.3;
  c.impact_position.x() = 0.0;
  c.ante_velocity.x() = kApproachSpeed;
  c.end_time_s = 2.0;
  c.end_position.x() = 0.0;
  const SpreadTrajectory trajectory(c, kNominal);
  const std::array<double, 2> wall = {0.0, kApproachSpeed * lateness};
  std::array<double, 2> x = {c.start_position.x(), c.start_position.x()}, v = {0.0, 0.0};
  double peak = 0.0;
  for (int i = 0; i * kCycle <= 1.5; ++i) {
    const double t = i * kCycle;
    Detected detected;
    for (int k = 0; k < 2; ++k) detected[k] = x[k] >= wall[k];
    const SpreadingCommand command = rs.update(t, detected);
    for (int k = 0; k < 2; ++k) {
      const PoseReference r = trajectory.sample(t, command);
      const double kd = command.velocity_feedback ? kDamping : 0.0;
      const double u =
          r.acceleration.x() + kd * (r.velocity.x() - v[k]) + kStiffness * (r.position.x() - x[k]);
      if (t >= kNominal - kCycle) peak = std::max(peak, std::abs(u));
      v[k] += kCycle * u;  // semi-implicit Euler, then the unilateral wall
      x[k] += kCycle * v[k];
      if (x[k] >= wall[k]) x[k] = wall[k], v[k] = std::min(v[k], 0.0);
    }
  }
  return peak;
}

TEST(ReferenceSpreading, InterimModeGivesTheSmallestInputPeakWhenOneArmIsLate) {
  for (double lateness : {0.01, 0.03}) {
    const double none = peakInput("none", lateness), no_interim = peakInput("no_interim", lateness),
                 window = peakInput("feedback_window", lateness),
                 interim = peakInput("interim", lateness);
    // "none" and "no_interim" ask the late arm to stop at its approach speed: Kd * 0.4 = 16 N.
    EXPECT_GT(none, 10.0) << lateness;
    EXPECT_GT(no_interim, 10.0) << lateness;
    // The velocity-feedback window also cuts the peak (seed 000 Fig. 8, at the price of the
    // tracking after the impact, which this toy does not judge); the interim mode must beat the
    // two that keep full feedback by a wide margin.
    EXPECT_LT(interim, 0.5 * std::min(none, no_interim)) << lateness;
    RecordProperty("peaks", std::to_string(none) + " " + std::to_string(no_interim) + " " +
                                std::to_string(window) + " " + std::to_string(interim));
    printf(
        "lateness %.0f ms: peak |u| none %.2f, no_interim %.2f, feedback_window %.2f, "
        "interim %.2f\n",
        lateness * 1e3, none, no_interim, window, interim);
  }
}

TEST(ReferenceSpreading, EvenOnTimeImpactsPeakWithoutSpreadingButNotWithIt) {
  // Both walls where the reference meets them at T. The clock still switches a cycle before
  // the masses touch (they lag their reference by a fraction of a millimetre), so "none" asks
  // Kd * 0.4 for a cycle; switching on detection does not.
  EXPECT_GT(peakInput("none", 0.0), 10.0);
  for (const char* policy : {"no_interim", "interim"}) {
    EXPECT_LT(peakInput(policy, 0.0), 2.0) << policy;
  }
}

}  // namespace
}  // namespace jolt::control

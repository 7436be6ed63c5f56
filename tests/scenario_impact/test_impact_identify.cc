// The 3-impact recovery experiment (issue 21, docs/impact.md "Online identification"): the
// wall of configs/impact_wall.yaml hit kImpacts times in one run (approach / retreat repeated),
// the robust rows starting from a wide prior set (kPrior) with `robust.identify` on. After each
// detected impact the controller node's ImpactIdentifier estimates e and delta_t from measured
// signals only and the wall contact narrows its set for the next hit. Judged on SIM_TRUTH:
//   - the contact speed of impact kImpacts (the first after 3 identifications) within
//     kRecoveryTolerance of the exactly-known-model speed: the nominal rows of the same
//     controller believing the SIM_TRUTH mean e and phase of the learning run's impacts
//     (an oracle run, same impacts);
//   - 0 carried violations over every impact of the learning run, 0 QP fallbacks;
//   - the estimates against SIM_TRUTH's records (same definition, docs/impact.md).
// Variants beyond the tuned case: the controller's hand and link 7 heavier than the simulator's
// (kMassFactor), and a bouncier wall in the simulator (solref damping kBouncyDamping).
//   build/bin/test_impact_identify   (writes <build>/scenario_impact/impact_identify.csv)
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <numeric>
#include <regex>
#include <string>
#include <vector>

#include "impact_harness.h"

namespace jolt::impact_scenario {
namespace {

constexpr int kImpacts = 4;                  // impact 4 is the first after 3 identifications
constexpr double kReference = 0.8;           // [m/s] v_ref, above every controller's cap
constexpr double kRecoveryTolerance = 0.10;  // the "within 10 %"
constexpr double kMassFactor = 1.1;          // controller's hand and link 7 mass x this
constexpr double kBouncyDamping = 0.3;       // sim impact solref damping ratio (0.5 calibrated)
constexpr int kMaxSteps = 30000;
// Identification margins (ImpactLearning): the estimates match SIM_TRUTH's definition on the
// measured state; delta_t is a whole number of state periods (see the docs for the choice).
constexpr double kRestitutionMargin = 0.03;
constexpr double kDurationMargin = 0.0;  // [s]
constexpr int kWindow = 3;

// The wide prior: what one would state for an unknown pad / surface.
const RobustSet kPrior{0.0, 0.6, 0.003, 0.015, 0.01, 0.0};

struct Variant {
  std::string name;
  double mass_factor = 1.0;  // controller model's hand + link 7 mass and inertia
  double sim_damping = 0.5;  // sim impact_contact solref damping ratio
};

struct ImpactRow {
  // SIM_TRUTH record of the robot-wall impact.
  double contact_speed = 0.0, true_restitution = 0.0, phase_ms = 0.0;
  double carried_ratio = 0.0;
  int64_t carried_flags = 0;
  int64_t utime_start = 0;
  // The controller's estimate of it (CONTROL_STATUS), if any.
  bool identified = false;
  double restitution = 0.0, duration_ms = 0.0;
  int64_t identified_utime_start = 0;
  // The set the rows held for during this approach.
  Eigen::Vector2d e_set = Eigen::Vector2d::Zero(), dt_set = Eigen::Vector2d::Zero();
};

struct Result {
  std::vector<ImpactRow> impacts;
  int fallbacks = 0;
  int64_t violations = 0;
  int rejected = 0;
  bool finished = false;
  std::string end_phase;
};

// pre_position, then kImpacts x (approach_i, retreat_i).
YAML::Node repeatedSequence(const YAML::Node& sequence, int impacts) {
  YAML::Node result;
  result.push_back(sequence[0]);
  for (int i = 1; i <= impacts; ++i) {
    YAML::Node approach = YAML::Clone(sequence[1]);
    approach["name"] = "approach_" + std::to_string(i);
    YAML::Node retreat = YAML::Clone(sequence[2]);
    retreat["name"] = "retreat_" + std::to_string(i);
    result.push_back(approach);
    result.push_back(retreat);
  }
  return result;
}

// The controller's URDF with the hand and link 7 mass and inertia scaled (a model error the
// simulator does not share), written to the output folder.
std::string scaledUrdf(double factor) {
  std::ifstream in(std::string(JOLT_SOURCE_DIR) + "/sim/models/urdf/panda.urdf");
  std::stringstream text;
  text << in.rdbuf();
  std::string urdf = text.str();
  for (const std::string link : {"panda_link7", "panda_hand"}) {
    const size_t begin = urdf.find("<link name=\"" + link + "\"");
    const size_t end = urdf.find("</link>", begin);
    std::string block = urdf.substr(begin, end - begin);
    const std::regex number("(mass value|ixx|ixy|ixz|iyy|iyz|izz)=\"([-0-9.eE+]+)\"");
    std::string scaled;
    std::sregex_iterator it(block.begin(), block.end(), number), last;
    size_t done = 0;
    for (; it != last; ++it) {
      scaled += block.substr(done, it->position() - done);
      char value[64];
      std::snprintf(value, sizeof(value), "%s=\"%.9g\"", (*it)[1].str().c_str(),
                    factor * std::stod((*it)[2].str()));
      scaled += value;
      done = it->position() + it->length();
    }
    scaled += block.substr(done);
    urdf.replace(begin, end - begin, scaled);
  }
  char name[64];
  std::snprintf(name, sizeof(name), "/panda_mass_x%.2f.urdf", factor);
  const std::string path = kOutputDir + name;
  std::ofstream(path) << urdf;
  return path;
}

// `set`: the robust rows (with identification when `identify`); none: the nominal rows at
// (e, dt).
Result runRepeated(const Variant& variant, const RobustSet* set, double e, double dt,
                   bool identify = true) {
  config::Node root = config::loadFile(kConfigDir + "impact_wall.yaml");
  YAML::Node yaml = root.yaml();
  if (variant.sim_damping != 0.5) {
    yaml["scene"]["physics"]["impact_contact"]["solref"][1] = variant.sim_damping;
  }
  YAML::Node controller = yaml["controller"];
  const Geometry geometry = geometryOf(controller);
  controller["sequence"] = repeatedSequence(controller["sequence"], kImpacts);
  for (int i = 1; i <= kImpacts; ++i) {
    YAML::Node target = controller["sequence"][2 * i - 1]["tasks"]["ee_velocity"]["target"];
    for (int k = 0; k < 3; ++k) target[k] = -kReference * geometry.normal[k];
  }
  if (variant.mass_factor != 1.0) controller["robot_urdf"] = scaledUrdf(variant.mass_factor);
  YAML::Node contact = controller["qp"]["constraints"]["impact"]["contacts"][0];
  contact["restitution"] = e;
  contact["impact_duration"] = dt;
  if (set) {
    YAML::Node robust = robustSection(*set);
    robust["identify"] = identify;
    robust["restitution_margin"] = kRestitutionMargin;
    robust["duration_margin"] = kDurationMargin;
    robust["identification_window"] = kWindow;
    contact["robust"] = robust;
  }
  sim_node::SimNodeConfig sim_config = sim_node::parseConfig(root);
  sim::Simulator simulator(sim_config.sim);
  sim::CommandGate gate(simulator.limits(), sim::GatePolicy{});
  lcmio::Bus bus("memq://");
  controller::ControllerNode node(root, bus);
  const control::ImpactConstraint* wall = nullptr;
  for (const auto& constraint : node.qp()->constraints()) {
    if (!wall) wall = dynamic_cast<const control::ImpactConstraint*>(constraint.get());
  }
  const Eigen::VectorXd tau_resilience = node.model().effortLimits();
  Result result;
  int last_phase = -1, identified = 0;
  // Estimates, matched to the SIM_TRUTH records (published a step after) at the end.
  std::vector<jolt_msgs::control_status_t> estimates;
  Eigen::Vector2d e_set(e, e), dt_set(dt, dt);
  for (int step = 0; step < kMaxSteps; ++step) {
    const auto command = node.onState(sim_node::toMessage(simulator.state()));
    if (!command) {
      ADD_FAILURE() << variant.name << ": state rejected at step " << step;
      break;
    }
    const jolt_msgs::control_status_t& status = node.lastStatus();
    result.fallbacks += status.fallback_active;
    const control::Sequencer& sequencer = *node.sequencer();
    if (sequencer.phaseIndex() != last_phase) {
      last_phase = sequencer.phaseIndex();
      if (wall->uncertainty()) {
        e_set = wall->uncertainty()->restitution;
        dt_set = wall->uncertainty()->impact_duration;
      }
    }
    if (status.impacts_identified > identified) {
      identified = status.impacts_identified;
      estimates.push_back(status);
    }
    if (sequencer.finished() || sequencer.failed()) {
      result.finished = sequencer.finished() && !sequencer.failed();
      break;
    }
    gate.offer(sim_node::fromMessage(*command), simulator.seq());
    simulator.step(gate.decide(simulator.seq(), simulator.state().q, simulator.state().qd));
    const sim::SimTruth& truth = simulator.truth();
    for (const sim::ImpactRecord& record : truth.impacts) {
      if (isRobotBody(record.body1) == isRobotBody(record.body2)) continue;
      ImpactRow row;
      row.contact_speed = -record.normal_velocity_before;
      row.true_restitution = -record.normal_velocity_after / record.normal_velocity_before;
      row.phase_ms = 1e-3 * static_cast<double>(record.utime_end - record.utime_start);
      row.utime_start = record.utime_start;
      for (size_t j = 0; j < record.carried_torque_average.size(); ++j) {
        row.carried_ratio = std::max(
            row.carried_ratio, std::abs(record.carried_torque_average[j]) / tau_resilience[j]);
      }
      for (bool flag : truth.carried_torque_exceeded) row.carried_flags += flag;
      row.e_set = e_set;
      row.dt_set = dt_set;
      result.impacts.push_back(row);
    }
  }
  for (const jolt_msgs::control_status_t& estimate : estimates) {
    for (ImpactRow& row : result.impacts) {
      if (row.identified || row.utime_start != estimate.identified_utime_start) continue;
      row.identified = true;
      row.restitution = estimate.identified_restitution;
      row.duration_ms = 1e3 * estimate.identified_impact_duration;
      row.identified_utime_start = estimate.identified_utime_start;
    }
  }
  result.violations = simulator.truth().total_bound_violations;
  result.rejected = node.lastStatus().impacts_rejected;
  result.end_phase = node.sequencer()->phaseName();
  return result;
}

void print(const std::string& title, const Result& r, const Result* oracle) {
  std::printf(
      "\n%s\n"
      "  # | e est  SIM_TRUTH | dt est SIM_TRUTH ms | set e [min, max]  dt [min, max] ms | v_cont "
      "v_exact  ratio | carr/res flags\n",
      title.c_str());
  for (size_t i = 0; i < r.impacts.size(); ++i) {
    const ImpactRow& row = r.impacts[i];
    const double exact =
        oracle && i < oracle->impacts.size() ? oracle->impacts[i].contact_speed : std::nan("");
    std::printf(
        "  %zu | %5.3f  %5.3f     | %5.1f  %5.1f        | [%4.2f, %4.2f]  [%5.1f, %5.1f]   | "
        "%5.3f  %5.3f  %5.2f | %5.2f   %lld\n",
        i + 1, row.identified ? row.restitution : std::nan(""), row.true_restitution,
        row.identified ? row.duration_ms : std::nan(""), row.phase_ms, row.e_set[0], row.e_set[1],
        1e3 * row.dt_set[0], 1e3 * row.dt_set[1], row.contact_speed, exact,
        row.contact_speed / exact, row.carried_ratio, static_cast<long long>(row.carried_flags));
  }
  std::printf("  fallbacks %d, SIM_TRUTH violations %lld, unidentified %d, end %s\n", r.fallbacks,
              static_cast<long long>(r.violations), r.rejected, r.end_phase.c_str());
}

// The exactly-known model: the world varies from hit to hit (e 0.14-0.24 and phases 6-8 ms at
// the same approach here), so "exact" is the range the world produced: the robust rows over
// the hull of the learning run's SIM_TRUTH e and phases, no margins, no identification (the
// verdict's reference). Printed beside it: the nominal rows at SIM_TRUTH's mean e and phase.
struct Experiment {
  Result learning, exact, mean;
  RobustSet truth_hull;
  double mean_e = 0.0, mean_phase = 0.0;  // SIM_TRUTH over the learning run [-, s]
};

Experiment runExperiment(const Variant& variant, std::ofstream& csv) {
  Experiment x;
  x.learning = runRepeated(variant, &kPrior, 0.3, 0.009);
  x.truth_hull = RobustSet{1.0, 0.0, 1.0, 0.0, kPrior.surface_tolerance, 0.0};
  for (const ImpactRow& row : x.learning.impacts) {
    x.mean_e += row.true_restitution / x.learning.impacts.size();
    x.mean_phase += 1e-3 * row.phase_ms / x.learning.impacts.size();
    x.truth_hull.e_min = std::min(x.truth_hull.e_min, row.true_restitution);
    x.truth_hull.e_max = std::max(x.truth_hull.e_max, row.true_restitution);
    x.truth_hull.dt_min = std::min(x.truth_hull.dt_min, 1e-3 * row.phase_ms);
    x.truth_hull.dt_max = std::max(x.truth_hull.dt_max, 1e-3 * row.phase_ms);
  }
  if (x.learning.impacts.empty()) return x;
  x.exact = runRepeated(variant, &x.truth_hull, x.mean_e, x.mean_phase, false);
  x.mean = runRepeated(variant, nullptr, x.mean_e, x.mean_phase);
  print("Identification, " + variant.name +
            ": robust rows from the prior e [0, 0.6], dt [3, 15] "
            "ms, identify on",
        x.learning, &x.exact);
  char title[200];
  std::snprintf(title, sizeof(title),
                "Exactly-known model, %s: robust rows over SIM_TRUTH's e [%.3f, %.3f], phase "
                "[%.0f, %.0f] ms of the run above",
                variant.name.c_str(), x.truth_hull.e_min, x.truth_hull.e_max,
                1e3 * x.truth_hull.dt_min, 1e3 * x.truth_hull.dt_max);
  print(title, x.exact, nullptr);
  std::snprintf(title, sizeof(title),
                "Nominal rows at SIM_TRUTH's mean e %.3f, phase %.1f ms, %s (no set: not safe)",
                x.mean_e, 1e3 * x.mean_phase, variant.name.c_str());
  print(title, x.mean, nullptr);
  for (size_t i = 0; i < x.learning.impacts.size(); ++i) {
    const ImpactRow& row = x.learning.impacts[i];
    csv << variant.name << "," << i + 1 << "," << row.restitution << "," << row.true_restitution
        << "," << row.duration_ms << "," << row.phase_ms << "," << row.e_set[0] << ","
        << row.e_set[1] << "," << row.dt_set[0] << "," << row.dt_set[1] << "," << row.contact_speed
        << "," << (i < x.exact.impacts.size() ? x.exact.impacts[i].contact_speed : 0.0) << ","
        << row.carried_ratio << "," << row.carried_flags << "\n";
  }
  return x;
}

// The verdict: PASS/FAIL with the measured values; asserts the same.
void judge(const Variant& variant, const Experiment& x) {
  SCOPED_TRACE(variant.name);
  ASSERT_EQ(x.learning.impacts.size(), static_cast<size_t>(kImpacts));
  ASSERT_EQ(x.exact.impacts.size(), static_cast<size_t>(kImpacts));
  int64_t carried = 0;
  for (const ImpactRow& row : x.learning.impacts) carried += row.carried_flags;
  const double speed = x.learning.impacts.back().contact_speed;
  const double exact = x.exact.impacts.back().contact_speed;
  const double ratio = speed / exact;
  const bool pass = std::abs(1.0 - ratio) <= kRecoveryTolerance && carried == 0 &&
                    x.learning.fallbacks == 0 && x.learning.finished;
  std::printf(
      "%s (%s): impact %d contact speed %.3f m/s = %.1f %% of the exactly-known model's %.3f "
      "(within %.0f %% asked), first impact %.3f m/s; carried violations %lld, fallbacks %d\n",
      pass ? "PASS" : "FAIL", variant.name.c_str(), kImpacts, speed, 100.0 * ratio, exact,
      100.0 * kRecoveryTolerance, x.learning.impacts.front().contact_speed,
      static_cast<long long>(carried), x.learning.fallbacks);
  EXPECT_LE(std::abs(1.0 - ratio), kRecoveryTolerance);
  EXPECT_EQ(carried, 0);
  EXPECT_EQ(x.learning.fallbacks, 0);
  EXPECT_TRUE(x.learning.finished) << x.learning.end_phase;
  // The first impact, under the wide prior, is slower: identification is what recovered it.
  EXPECT_LT(x.learning.impacts.front().contact_speed, (1.0 - kRecoveryTolerance) * exact);
  for (const ImpactRow& row : x.learning.impacts) {
    EXPECT_TRUE(row.identified);
    // Same definition as SIM_TRUTH on the measured state.
    EXPECT_NEAR(row.restitution, row.true_restitution, 0.03);
    EXPECT_NEAR(row.duration_ms, row.phase_ms, 1.0 + 1e-9);
  }
}

class ImpactIdentification : public testing::TestWithParam<Variant> {};

TEST_P(ImpactIdentification, RecoversTheExactModelSpeedAfterThreeImpacts) {
  std::system(("mkdir -p " + kOutputDir).c_str());
  const Variant& variant = GetParam();
  std::ofstream csv(kOutputDir + "/impact_identify_" + variant.name + ".csv");
  csv << "variant,impact,e_estimate,e_sim_truth,dt_estimate_ms,phase_ms,e_min,e_max,dt_min,"
         "dt_max,contact_speed,exact_model_speed,carried_ratio,carried_flags\n";
  judge(variant, runExperiment(variant, csv));
}

INSTANTIATE_TEST_SUITE_P(Variants, ImpactIdentification,
                         testing::Values(Variant{"calibrated", 1.0, 0.5},
                                         Variant{"mass_x1.1", kMassFactor, 0.5},
                                         Variant{"bouncy_wall", 1.0, kBouncyDamping}),
                         [](const testing::TestParamInfo<Variant>& info) {
                           std::string name = info.param.name;
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

}  // namespace
}  // namespace jolt::impact_scenario

// The MuJoCo wrapper on the Panda scene: loading errors, commands applied (gravity compensation
// holds the arm), watchdog braking, measured torque, hardware-bound flags, impact records,
// determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>

#include "jolt/sim/command_gate.h"
#include "jolt/sim/simulator.h"
#include "sim_test_util.h"

namespace jolt::sim {
namespace {

using test::applyTorque;
using test::pandaOptions;

TEST(Simulator, LoadErrorCarriesMuJoCosMessage) {
  SimOptions options;
  options.scene_path = "/nonexistent/scene.xml";
  try {
    Simulator sim(options);
    FAIL() << "loaded a missing file";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.xml"), std::string::npos) << e.what();
  }
  const std::string broken = testing::TempDir() + "/broken_scene.xml";
  std::ofstream(broken) << "<mujoco><worldbody><geom type='sphere' size='oops'/></worldbody>"
                           "</mujoco>";
  options.scene_path = broken;
  try {
    Simulator sim(options);
    FAIL() << "loaded a broken scene";
  } catch (const std::runtime_error& e) {
    // MuJoCo names the bad attribute and the line.
    EXPECT_NE(std::string(e.what()).find("size"), std::string::npos) << e.what();
  }
}

TEST(Simulator, OptionsThatDoNotFitTheSceneAreNamed) {
  SimOptions options = pandaOptions();
  options.initial_q = {0, 0};
  EXPECT_THROW(
      {
        try {
          Simulator sim(options);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("initial_q has 2 entries"), std::string::npos)
              << e.what();
          throw;
        }
      },
      std::invalid_argument);
  options = pandaOptions();
  options.joints = {"panda_joint1", "no_such_joint"};
  EXPECT_THROW(Simulator{options}, std::invalid_argument);
  options = pandaOptions();
  options.timestep = -0.001;
  EXPECT_THROW(Simulator{options}, std::invalid_argument);
}

TEST(Simulator, ReadsTheRobotAndItsBoundsFromTheScene) {
  Simulator sim(pandaOptions());
  ASSERT_EQ(sim.numJoints(), 7);
  EXPECT_EQ(sim.jointNames().front(), "panda_joint1");
  EXPECT_NEAR(sim.limits().tau_max[0], 87.0, 1e-9);
  EXPECT_NEAR(sim.limits().tau_max[6], 12.0, 1e-9);
  EXPECT_NEAR(sim.limits().q_min[3], -3.0718, 1e-9);
  EXPECT_NEAR(sim.limits().q_max[5], 3.7525, 1e-9);
  ASSERT_EQ(sim.truth().objects.size(), 1u);
  EXPECT_EQ(sim.truth().objects[0].name, "box");
  EXPECT_EQ(sim.state().seq, 0);
  EXPECT_EQ(sim.state().q, test::pandaReady());
}

TEST(Simulator, GravityCompensationHoldsTheArmStill) {
  Simulator sim(pandaOptions());
  test::GravityCompensation gravity(sim);
  const auto start = test::sitePosition(sim, "ee_contact");
  double max_drift = 0;
  for (int k = 0; k < 5000; ++k) {
    sim.step(applyTorque(gravity.torque()));
    if (k % 100 == 99) {
      max_drift = std::max(max_drift, test::distance(start, test::sitePosition(sim, "ee_contact")));
    }
  }
  EXPECT_LT(max_drift, 1e-3) << "end-effector drift over 5 s [m]";
  EXPECT_EQ(sim.state().seq, 5000);
  EXPECT_EQ(sim.state().utime, 5'000'000);
  // At rest the sensor sees the torque that holds the links against gravity.
  const std::vector<double> tau = gravity.torque();
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(sim.state().tau_measured[i], tau[i], 0.05) << i;
  EXPECT_EQ(sim.truth().total_bound_violations, 0);
}

TEST(Simulator, ZeroTorqueLetsTheArmFallButTheBrakeHoldsIt) {
  auto drop_after = [](double brake_damping, bool braking) {
    SimOptions options = pandaOptions();
    options.brake_damping = brake_damping;
    Simulator sim(options);
    const auto start = test::sitePosition(sim, "ee_contact");
    const DriveDecision decision = braking ? test::brake(7) : applyTorque(std::vector<double>(7));
    double max_qd = 0;
    for (int k = 0; k < 1000; ++k) {
      sim.step(decision);
      for (double qd : sim.state().qd) max_qd = std::max(max_qd, std::abs(qd));
    }
    EXPECT_EQ(sim.state().drive_state, decision.state);
    return std::make_pair(test::distance(start, test::sitePosition(sim, "ee_contact")), max_qd);
  };
  const double brake_damping = SimOptions{}.brake_damping;
  const auto [fall, fall_qd] = drop_after(brake_damping, false);
  const auto [braked, braked_qd] = drop_after(brake_damping, true);
  EXPECT_GT(fall, 0.1) << "without torque or brake the arm falls";
  EXPECT_LT(braked, 0.02) << "the brake (joint damping) holds the arm within 2 cm over 1 s";
  EXPECT_LT(braked_qd, 0.1) << "braked joint speed [rad/s]";
  EXPECT_GT(fall_qd, 1.0);
}

// SimOptions drive_damping / drive_frictionloss replace the scene's drive friction. Under zero
// commanded torque the sensor reads exactly what the drive's friction puts on the link
// (simulator.h: tau_measured = actuator + damping + frictionloss torque).
TEST(Simulator, DriveFrictionOptionsReplaceTheScenesDrives) {
  constexpr int kSteps = 100;                  // 0.1 s of falling under zero torque
  constexpr double kLargeDamping = 200.0;      // [Nm s/rad]
  constexpr double kStickingFriction = 500.0;  // [Nm] above every gravity torque of the Panda
  struct Fall {
    double distance = 0.0, worst_residual = 0.0;
  };
  auto fall = [](std::vector<double> damping, std::vector<double> frictionloss, double viscous) {
    SimOptions options = pandaOptions();
    options.drive_damping = std::move(damping);
    options.drive_frictionloss = std::move(frictionloss);
    Simulator sim(options);
    const auto start = test::sitePosition(sim, "ee_contact");
    Fall result;
    for (int k = 0; k < kSteps; ++k) {
      sim.step(applyTorque(std::vector<double>(7)));
      for (int i = 0; i < 7; ++i) {
        // What is left of the sensor's reading once the drive's viscous torque is removed.
        const double residual = sim.state().tau_measured[i] + viscous * sim.state().qd[i];
        result.worst_residual = std::max(result.worst_residual, std::abs(residual));
      }
    }
    result.distance = test::distance(start, test::sitePosition(sim, "ee_contact"));
    return result;
  };
  const Fall frictionless = fall(std::vector<double>(7, 0.0), std::vector<double>(7, 0.0), 0.0);
  EXPECT_LT(frictionless.worst_residual, 1e-9) << "no drive friction: the sensor reads 0";
  EXPECT_GT(frictionless.distance, 0.01);
  const Fall damped =
      fall(std::vector<double>(7, kLargeDamping), std::vector<double>(7, 0.0), kLargeDamping);
  EXPECT_LT(damped.worst_residual, 1e-6) << "the sensor reads -damping qd";
  EXPECT_LT(damped.distance, 0.5 * frictionless.distance);
  const Fall stuck = fall({}, std::vector<double>(7, kStickingFriction), 0.2);
  // MuJoCo's dry friction is a soft constraint: it creeps (7.5 mm against 52 mm here).
  EXPECT_LT(stuck.distance, 0.2 * frictionless.distance) << "dry friction holds the arm";
  // Errors name the option, the joint and the value.
  SimOptions options = pandaOptions();
  options.drive_damping = {0.1, 0.1};
  EXPECT_THROW(Simulator{options}, std::invalid_argument);
  options.drive_damping = {};
  options.drive_frictionloss = {0, 0, 0, -1, 0, 0, 0};
  try {
    Simulator sim(options);
    FAIL() << "a negative frictionloss was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("drive_frictionloss[3] = -1"), std::string::npos)
        << error.what();
  }
}

TEST(Simulator, FlagsTorqueAndVelocityBounds) {
  Simulator sim(pandaOptions());
  test::GravityCompensation gravity(sim);
  std::vector<double> tau = gravity.torque();
  DriveDecision decision = applyTorque(tau);
  decision.tau_requested[6] = 20.0;  // over the 12 Nm wrist limit: the drive saturates
  decision.tau_applied[6] = 12.0;
  decision.state = DriveState::kClamped;
  sim.step(decision);
  EXPECT_TRUE(sim.truth().torque_bound_exceeded[6]);
  EXPECT_FALSE(sim.truth().torque_bound_exceeded[0]);
  EXPECT_EQ(sim.truth().total_bound_violations, 1);
  EXPECT_NEAR(sim.state().tau_commanded[6], 12.0, 1e-9);
  // Spin the wrist with the full 12 Nm until it exceeds 2.61 rad/s.
  bool flagged = false;
  for (int k = 0; k < 2000 && !flagged; ++k) {
    tau = gravity.torque();
    tau[6] = 12.0;
    sim.step(applyTorque(tau));
    flagged = sim.truth().velocity_bound_exceeded[6];
    if (flagged) {
      EXPECT_GT(std::abs(sim.state().qd[6]), 2.61);
    }
  }
  EXPECT_TRUE(flagged);
}

TEST(Simulator, RecordsTheImpactOfADroppedBox) {
  Simulator sim(pandaOptions());
  test::GravityCompensation gravity(sim);
  // Box bottom 0.1 m above the table: it hits at v = sqrt(2 g h) = 1.40 m/s.
  const double height = 0.1;
  sim.setObjectPose("box", {0.55, -0.1, 0.06 + height}, {1, 0, 0, 0});
  std::vector<ImpactRecord> impacts;
  for (int k = 0; k < 400; ++k) {
    sim.step(applyTorque(gravity.torque()));
    for (const ImpactRecord& r : sim.truth().impacts) impacts.push_back(r);
  }
  // The drop, then (restitution ~0.18 on the table plane) decaying bounces: each one slower.
  ASSERT_GE(impacts.size(), 1u);
  for (size_t i = 1; i < impacts.size(); ++i) {
    EXPECT_GT(impacts[i].normal_velocity_before, impacts[i - 1].normal_velocity_before);
    EXPECT_GT(impacts[i].utime_start, impacts[i - 1].utime_end);
    // Flight time of the bounce: 2 v_after / g.
    const double flight = 2.0 * impacts[i - 1].normal_velocity_after / 9.81;
    EXPECT_NEAR(1e-6 * static_cast<double>(impacts[i].utime_start - impacts[i - 1].utime_end),
                flight, 0.01);
  }
  const ImpactRecord& impact = impacts[0];
  EXPECT_TRUE((impact.body1 == "world" && impact.body2 == "box") ||
              (impact.body1 == "box" && impact.body2 == "world"))
      << impact.body1 << " / " << impact.body2;
  const double expected = std::sqrt(2 * 9.81 * height);
  EXPECT_NEAR(impact.normal_velocity_before, -expected, 0.05);
  EXPECT_GT(impact.normal_velocity_after, -0.05);
  EXPECT_LT(impact.normal_velocity_after, 0.5 * expected);
  // Impulse ~ m * (v_after - v_before) (+ gravity over the short phase): box mass 1 kg.
  EXPECT_NEAR(impact.impulse_normal, impact.normal_velocity_after - impact.normal_velocity_before,
              0.2);
  EXPECT_GT(impact.peak_force, 50.0);
  EXPECT_GT(impact.utime_end, impact.utime_start);
  EXPECT_LT(impact.utime_end - impact.utime_start, 100'000);
  EXPECT_EQ(impact.joint_velocity_before.size(), 7u);
  // The resting box then shows up as a contact with its weight.
  double normal_force = 0;
  for (const ContactInfo& c : sim.truth().contacts) {
    if (c.body1 == "box" || c.body2 == "box") normal_force += std::abs(c.force[2]);
  }
  EXPECT_NEAR(normal_force, 9.81, 0.5);
}

TEST(Simulator, MeasuredTorqueBalancesTheLinkDynamicsWithContactLoads) {
  // Drop the box onto the arm: while it touches, the sensor torque must satisfy the link
  // dynamics M qdd + bias = tau_measured + J_c^T f_c (the arm has no armature; joint limits are
  // not reached), i.e. it carries the contact load.
  Simulator sim(pandaOptions());
  test::GravityCompensation gravity(sim);
  const auto ee = test::sitePosition(sim, "ee_contact");
  sim.setObjectPose("box", {ee[0], ee[1], ee[2] + 0.25}, {1, 0, 0, 0});
  const mjModel* m = sim.model();
  mjData* before = mj_makeData(m);
  std::vector<double> mass(m->nv * m->nv);
  int touching_steps = 0;
  double max_contact_torque = 0;
  for (int k = 0; k < 600; ++k) {
    mju_copy(before->qpos, sim.data()->qpos, m->nq);
    mju_copy(before->qvel, sim.data()->qvel, m->nv);
    mj_forward(m, before);
    mj_fullM(m, mass.data(), before->qM);
    sim.step(applyTorque(gravity.torque()));
    double contact_norm = 0;
    for (double t : sim.truth().tau_contact) contact_norm = std::max(contact_norm, std::abs(t));
    if (contact_norm < 0.5) continue;
    ++touching_steps;
    max_contact_torque = std::max(max_contact_torque, contact_norm);
    for (int i = 0; i < 7; ++i) {
      const int dof = i;  // the Panda joints are the first seven dofs
      double inertial = before->qfrc_bias[dof];
      for (int j = 0; j < 7; ++j) {
        inertial +=
            mass[dof * m->nv + j] * (sim.data()->qvel[j] - before->qvel[j]) / m->opt.timestep;
      }
      EXPECT_NEAR(sim.state().tau_measured[i] + sim.truth().tau_contact[i], inertial,
                  1e-6 * (1 + std::abs(inertial)))
          << "joint " << i << " step " << k;
    }
  }
  mj_deleteData(before);
  // The box bounces off (8 loaded steps with the current contact parameters); a few loaded
  // steps are enough for the balance check above.
  EXPECT_GT(touching_steps, 5) << "the box must land on the arm";
  EXPECT_GT(max_contact_torque, 1.0);
}

// Issue 21: SIM_TRUTH judges what the joints carry through an impact (requested torque +
// J^T f_contact), not the requested torque alone. Oracle: the record's phase average and peak
// recomputed from the per-step truth; the flags against resilience_fraction x tau_max.
TEST(Simulator, FlagsTheTorqueTheJointsCarryThroughAnImpact) {
  // The box (1 kg) dropped from above the hand onto the arm: a robot impact.
  constexpr double kDropHeight = 0.45;  // above the ee_contact site [m]
  const auto drop_on_arm = [](double resilience_fraction, double peak_factor,
                              std::vector<ImpactRecord>* impacts,
                              std::map<int64_t, std::vector<double>>* loads, int64_t* carried_flags,
                              int64_t* peak_flags, int64_t* counted) {
    int64_t total_before = 0;
    SimOptions options = pandaOptions();
    options.impact_loads.resilience_fraction = resilience_fraction;
    options.impact_loads.peak_load_factor = peak_factor;
    Simulator sim(options);
    test::GravityCompensation gravity(sim);
    const auto ee = test::sitePosition(sim, "ee_contact");
    sim.setObjectPose("box", {ee[0], ee[1], ee[2] + kDropHeight}, {1, 0, 0, 0});
    for (int k = 0; k < 600; ++k) {
      const DriveDecision decision = applyTorque(gravity.torque());
      sim.step(decision);
      std::vector<double> load(7);
      for (int i = 0; i < 7; ++i) load[i] = decision.tau_requested[i] + sim.truth().tau_contact[i];
      (*loads)[sim.truth().utime] = load;
      for (const ImpactRecord& r : sim.truth().impacts) impacts->push_back(r);
      const auto any = [](const std::vector<bool>& flags) {
        return std::find(flags.begin(), flags.end(), true) != flags.end();
      };
      const bool flagged =
          any(sim.truth().carried_torque_exceeded) || any(sim.truth().carried_peak_exceeded);
      for (bool flag : sim.truth().carried_torque_exceeded) *carried_flags += flag;
      for (bool flag : sim.truth().carried_peak_exceeded) *peak_flags += flag;
      // A sample with a carried flag is counted as a violating sample.
      if (flagged) *counted += sim.truth().total_bound_violations == total_before + 1;
      total_before = sim.truth().total_bound_violations;
    }
  };
  std::vector<ImpactRecord> impacts;
  std::map<int64_t, std::vector<double>> loads;
  int64_t carried = 0, peaks = 0, violations = 0;
  drop_on_arm(1.0, kInfinity, &impacts, &loads, &carried, &peaks, &violations);
  const ImpactRecord* hit = nullptr;
  for (const ImpactRecord& r : impacts) {
    if (!r.carried_torque_average.empty() && !hit) hit = &r;
  }
  ASSERT_NE(hit, nullptr) << "the box must hit the arm (a robot pair)";
  ASSERT_EQ(hit->carried_torque_average.size(), 7u);
  // Pairs without exactly one robot body (the table and the box, the arm against itself)
  // record no loads.
  for (const ImpactRecord& r : impacts) {
    if ((r.body1.rfind("panda_", 0) == 0) == (r.body2.rfind("panda_", 0) == 0)) {
      EXPECT_TRUE(r.carried_torque_average.empty());
    }
  }
  std::vector<double> impulse(7, 0.0), peak(7, 0.0);
  const double dt = pandaOptions().timestep;
  for (const auto& [utime, load] : loads) {
    if (utime < hit->utime_start || utime >= hit->utime_end) continue;
    for (int i = 0; i < 7; ++i) {
      impulse[i] += load[i] * dt;
      peak[i] = std::max(peak[i], std::abs(load[i]));
    }
  }
  const double duration = 1e-6 * static_cast<double>(hit->utime_end - hit->utime_start);
  double largest_ratio = 0.0, largest_peak_ratio = 0.0;
  const std::vector<double> tau_max = Simulator(pandaOptions()).limits().tau_max;
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(hit->carried_torque_average[i], impulse[i] / duration, 1e-9) << "joint " << i;
    EXPECT_NEAR(hit->carried_torque_peak[i], peak[i], 1e-9) << "joint " << i;
    largest_ratio = std::max(largest_ratio, std::abs(hit->carried_torque_average[i]) / tau_max[i]);
    largest_peak_ratio = std::max(largest_peak_ratio, hit->carried_torque_peak[i] / tau_max[i]);
  }
  ASSERT_GT(largest_ratio, 0.0);
  EXPECT_EQ(carried, 0) << "a 1 kg box dropped 45 cm stays within the effort limits";
  // A resilience bound just below the largest carried average flags exactly that impact.
  std::vector<ImpactRecord> impacts2;
  std::map<int64_t, std::vector<double>> loads2;
  int64_t carried2 = 0, peaks2 = 0, violations2 = 0;
  drop_on_arm(0.99 * largest_ratio, kInfinity, &impacts2, &loads2, &carried2, &peaks2,
              &violations2);
  EXPECT_EQ(carried2, 1) << "one joint of one impact";
  EXPECT_EQ(violations2, 1) << "the flagged sample counts in total_bound_violations";
  EXPECT_EQ(violations, 0);
  EXPECT_EQ(peaks + peaks2, 0) << "peaks are not flagged without a peak_load_factor";
  // The peak criterion: a factor just below the largest peak / average bound flags it.
  ASSERT_GT(largest_peak_ratio, largest_ratio);
  std::vector<ImpactRecord> impacts3;
  std::map<int64_t, std::vector<double>> loads3;
  int64_t carried3 = 0, peaks3 = 0, violations3 = 0;
  drop_on_arm(1.0, 0.99 * largest_peak_ratio, &impacts3, &loads3, &carried3, &peaks3, &violations3);
  EXPECT_EQ(carried3, 0);
  EXPECT_EQ(peaks3, 1);
  EXPECT_EQ(violations3, 1);
}

// Hash of a stream of states (FNV-1a over the raw doubles).
uint64_t hashStates(const std::function<void(std::function<void(const RobotState&)>)>& run) {
  uint64_t hash = 1469598103934665603ull;
  auto mix = [&hash](const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
  };
  run([&](const RobotState& s) {
    mix(&s.seq, sizeof s.seq);
    mix(&s.utime, sizeof s.utime);
    mix(s.q.data(), s.q.size() * sizeof(double));
    mix(s.qd.data(), s.qd.size() * sizeof(double));
    mix(s.tau_measured.data(), s.tau_measured.size() * sizeof(double));
  });
  return hash;
}

TEST(Simulator, IsDeterministic) {
  auto run = [](double amplitude) {
    return hashStates([amplitude](std::function<void(const RobotState&)> sink) {
      Simulator sim(pandaOptions());
      test::GravityCompensation gravity(sim);
      for (int k = 0; k < 1500; ++k) {
        std::vector<double> tau = gravity.torque();
        for (int i = 0; i < 7; ++i) tau[i] += amplitude * std::sin(0.01 * k + i);
        sim.step(k % 300 < 250 ? applyTorque(tau) : test::brake(7));
        sink(sim.state());
      }
    });
  };
  EXPECT_EQ(run(2.0), run(2.0));
  EXPECT_NE(run(2.0), run(2.001)) << "the hash must see a different command";
}

TEST(Simulator, ResetKeepsCountingSeqAndTime) {
  Simulator sim(pandaOptions());
  for (int k = 0; k < 10; ++k) sim.step(test::brake(7));
  sim.setObjectPose("box", {0.5, 0.2, 0.3}, {0, 0, 0, 2});
  EXPECT_NEAR(sim.truth().objects.empty() ? 0 : 1, 1, 0);
  sim.reset();
  EXPECT_EQ(sim.state().seq, 11);
  EXPECT_EQ(sim.state().utime, 11'000);
  EXPECT_EQ(sim.state().q, test::pandaReady());
  EXPECT_NEAR(sim.truth().objects[0].position[2], 0.06, 1e-9);
  EXPECT_THROW(sim.setObjectPose("table", {0, 0, 0}, {1, 0, 0, 0}), std::invalid_argument);
  EXPECT_THROW(sim.setObjectPose("box", {0, 0, 0}, {0, 0, 0, 0}), std::invalid_argument);
}

// Issue 22 defect 2: a finite but huge torque request (saturated at the 12 Nm wrist limit and
// held) drove the wrist to 19 x qd_max in 3 s (35 x in the issue's longer run): the simulated
// drives had no velocity reflex. With the reflex the brake engages at the first sample beyond
// qd_max and stays engaged, whatever is commanded, until recovery.
TEST(SimulatorIssue22Defect2, HugeTorqueRequestIsStoppedByTheVelocityReflex) {
  Simulator sim(pandaOptions());
  CommandGate gate(sim.limits(), GatePolicy{});
  test::GravityCompensation gravity(sim);
  auto step = [&](double wrist_torque) {
    JointCommand command;
    command.state_seq = sim.seq();
    command.mode.assign(sim.numJoints(), JointCommand::kModeTorque);
    command.tau_feedforward = gravity.torque();
    command.tau_feedforward[6] += wrist_torque;
    EXPECT_EQ(gate.offer(command, sim.seq()), std::nullopt);
    sim.step(gate.decide(sim.seq(), sim.state().q, sim.state().qd));
  };
  double peak_ratio = 0.0;
  int64_t trip_seq = -1;
  for (int k = 0; k < 3000; ++k) {
    step(1e6);  // finite and valid: saturated at tau_max by the drive
    for (int i = 0; i < 7; ++i) {
      peak_ratio = std::max(peak_ratio, std::abs(sim.state().qd[i]) / sim.limits().qd_max[i]);
    }
    if (trip_seq < 0 && sim.state().drive_state == DriveState::kReflex) trip_seq = sim.seq();
    if (trip_seq >= 0) {
      ASSERT_EQ(sim.state().drive_state, DriveState::kReflex) << "the reflex is latched";
      ASSERT_EQ(sim.truth().reflex, Reflex::kJointVelocity);
      ASSERT_EQ(sim.truth().reflex_joint, 6);
    }
  }
  // The sample that tripped it is at most one step of full wrist acceleration (12 Nm on the
  // light wrist: ~1 rad/s per ms) beyond the limit.
  EXPECT_LT(peak_ratio, 1.5) << "peak |qd| / qd_max";
  EXPECT_GE(trip_seq, 0);
  EXPECT_EQ(gate.counter(kReasonReflexVelocity), 1);
  EXPECT_EQ(gate.reflex().joint, 6);
  EXPECT_GT(gate.reflex().value, sim.limits().qd_max[6]);
  EXPECT_NEAR(sim.state().qd[6], 0.0, 0.05) << "braked to rest";
  // Explicit recovery (SIM_CONTROL RECOVER), then the drives obey again.
  EXPECT_EQ(gate.recover(sim.state().q, sim.state().qd), std::nullopt);
  EXPECT_EQ(gate.counter(kReasonReflexRecovered), 1);
  const std::vector<double> held = sim.state().q;
  for (int k = 0; k < 500; ++k) step(0.0);
  EXPECT_EQ(sim.state().drive_state, DriveState::kOk);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(sim.state().q[i], held[i], 0.02) << i;
}

// The position reflex trips when a joint leaves its range at moderate speed; a joint recovered
// beyond its limit may be driven back in, but not further out.
TEST(Simulator, PositionReflexTripsAtTheJointLimitAndAllowsDrivingBack) {
  Simulator sim(pandaOptions());
  CommandGate gate(sim.limits(), GatePolicy{});
  test::GravityCompensation gravity(sim);
  const double q_max = sim.limits().q_max[0];
  auto step = [&](double joint1_speed) {
    JointCommand command;
    command.state_seq = sim.seq();
    command.mode.assign(sim.numJoints(), JointCommand::kModeTorque);
    command.tau_feedforward = gravity.torque();
    // A speed controller on joint 1 (vertical axis), within its velocity limit.
    command.tau_feedforward[0] += 40.0 * (joint1_speed - sim.state().qd[0]);
    EXPECT_EQ(gate.offer(command, sim.seq()), std::nullopt);
    sim.step(gate.decide(sim.seq(), sim.state().q, sim.state().qd));
  };
  for (int k = 0; k < 6000 && sim.state().drive_state != DriveState::kReflex; ++k) step(1.0);
  ASSERT_EQ(sim.state().drive_state, DriveState::kReflex);
  EXPECT_EQ(sim.truth().reflex, Reflex::kJointPosition);
  EXPECT_EQ(sim.truth().reflex_joint, 0);
  EXPECT_EQ(gate.counter(kReasonReflexPosition), 1);
  EXPECT_EQ(gate.counter(kReasonReflexVelocity), 0);
  for (int k = 0; k < 300; ++k) step(1.0);  // braked: commands are ignored
  EXPECT_EQ(sim.state().drive_state, DriveState::kReflex);
  ASSERT_GT(sim.state().q[0], q_max) << "the brake stops the joint beyond its limit";
  EXPECT_LT(sim.state().q[0], q_max + 0.05);
  ASSERT_EQ(gate.recover(sim.state().q, sim.state().qd), std::nullopt);
  for (int k = 0; k < 500; ++k) step(-0.5);  // back into the range: no trip
  EXPECT_EQ(sim.state().drive_state, DriveState::kOk);
  EXPECT_LT(sim.state().q[0], q_max - 0.1);
  for (int k = 0; k < 6000 && sim.state().drive_state != DriveState::kReflex; ++k) step(1.0);
  EXPECT_EQ(sim.state().drive_state, DriveState::kReflex) << "armed at the limit again";
  EXPECT_EQ(gate.counter(kReasonReflexPosition), 2);
}

}  // namespace
}  // namespace jolt::sim

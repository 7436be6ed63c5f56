// External wrenches (seed 003 compliance tests, issue 16): a push on a free box obeys Newton,
// the joint torque SIM_TRUTH records for a push on a link is J^T f (computed here from MuJoCo's
// body-origin Jacobian and the moment shift, and checked against the force MuJoCo actually
// applied), a wrench acts for exactly round(duration / timestep) steps, bad wrenches are
// rejected naming the culprit, the config schedule fires at its sim time, runs are repeatable.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "jolt/sim/simulator.h"
#include "sim_test_util.h"

namespace jolt::sim {
namespace {

using test::brake;
using test::pandaOptions;

constexpr double kDt = 0.001;  // pandaOptions' timestep [s]
// Clear of the table (x in [-0.35, 1.05], y in [-0.8, 0.8]) and the arm: the box falls freely.
constexpr std::array<double, 3> kBoxInTheAir{-1.0, 1.5, 1.0};

const ObjectState& box(const Simulator& sim) {
  for (const ObjectState& object : sim.truth().objects) {
    if (object.name == "box") return object;
  }
  throw std::logic_error("no box on the truth");
}

ExternalWrench push(const std::string& body, std::array<double, 3> force, double duration) {
  ExternalWrench wrench;
  wrench.body = body;
  wrench.force = force;
  wrench.duration = duration;
  return wrench;
}

TEST(ExternalWrench, FreeBoxAcceleratesAtForceOverMassForExactlyNSteps) {
  Simulator sim(pandaOptions());
  const mjModel* m = sim.model();
  const int body = mj_name2id(m, mjOBJ_BODY, "box");
  ASSERT_GE(body, 0);
  const double mass = m->body_mass[body];
  // The free joint's velocity is that of the body origin: the COM must be there for a = F/m.
  for (int k = 0; k < 3; ++k) ASSERT_EQ(m->body_ipos[3 * body + k], 0.0);
  const double* inertia = m->body_inertia + 3 * body;
  sim.setObjectPose("box", kBoxInTheAir, {1, 0, 0, 0});
  const int n = sim.numJoints();
  sim.step(brake(n));
  for (const ContactInfo& c : sim.truth().contacts) {
    ASSERT_TRUE(c.body1 != "box" && c.body2 != "box") << "the box must fly free";
  }

  ExternalWrench wrench = push("box", {3.0, -2.0, 5.0}, 0.0504);  // 50.4 steps -> 50
  wrench.torque = {0.0, 0.0, 0.01};
  wrench.point = {0.0, 0.02, 0.0};  // lever along body y: moment r x F = (5*0.02, 0, -(-3*0.02))
  sim.applyWrench(wrench);
  const std::array<double, 3> p0 = box(sim).position;  // the box is upright: R = identity
  const std::array<double, 3> v0 = box(sim).linear_velocity;
  const std::array<double, 3> w0 = box(sim).angular_velocity;
  const double g = m->opt.gravity[2];
  sim.step(brake(n));
  // First step: a = F/m + g exactly (Euler, no contact, no damping on the free joint).
  for (int k = 0; k < 3; ++k) {
    const double a = (box(sim).linear_velocity[k] - v0[k]) / kDt;
    EXPECT_NEAR(a, wrench.force[k] / mass + (k == 2 ? g : 0.0), 1e-9) << k;
  }
  // Angular: I alpha = torque + r x F about the COM (the moment shift), box axes = world axes.
  const std::array<double, 3> moment{wrench.point[1] * wrench.force[2], 0.0,
                                     -wrench.point[1] * wrench.force[0] + wrench.torque[2]};
  for (int k = 0; k < 3; ++k) {
    const double alpha = (box(sim).angular_velocity[k] - w0[k]) / kDt;
    EXPECT_NEAR(alpha, moment[k] / inertia[k], 1e-6 * std::abs(moment[k] / inertia[k]) + 1e-9) << k;
  }
  ASSERT_EQ(sim.truth().wrenches.size(), 1u);
  EXPECT_EQ(sim.truth().wrenches[0].body, "box");
  EXPECT_EQ(sim.truth().wrenches[0].steps_left, 49);
  EXPECT_NEAR(sim.truth().wrenches[0].time_left, 0.049, 1e-12);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(sim.truth().wrenches[0].point_world[k], p0[k] + (k == 1 ? wrench.point[1] : 0.0),
                1e-12)
        << "the point at the start of the first push step";
  }
  for (double tau : sim.truth().tau_external) EXPECT_EQ(tau, 0.0) << "the box is not the robot";

  // Steps 2..50 push, step 51 does not: the velocity change is F T / m with T = 50 dt.
  int pushed_steps = 1;
  for (int s = 2; s <= 50; ++s) {
    sim.step(brake(n));
    ASSERT_EQ(sim.truth().wrenches.size(), 1u) << "step " << s;
    EXPECT_EQ(sim.truth().wrenches[0].steps_left, 50 - s);
    ++pushed_steps;
  }
  EXPECT_EQ(sim.numActiveWrenches(), 0) << "done after its last step";
  const int kSteps = 50;
  for (int k = 0; k < 3; ++k) {
    const double dv = box(sim).linear_velocity[k] - v0[k];
    EXPECT_NEAR(dv, (wrench.force[k] / mass + (k == 2 ? g : 0.0)) * kSteps * kDt, 1e-9) << k;
  }
  const std::array<double, 3> v50 = box(sim).linear_velocity;
  sim.step(brake(n));
  EXPECT_TRUE(sim.truth().wrenches.empty());
  EXPECT_EQ(pushed_steps, kSteps);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR((box(sim).linear_velocity[k] - v50[k]) / kDt, k == 2 ? g : 0.0, 1e-9)
        << "step 51 falls freely";
  }
}

// The joint torque of a wrench on a link, independently: the body-origin Jacobian (mj_jacBody)
// and the moment of the force about the origin, tau = Jp_o^T F + Jr^T (torque + r x F).
std::vector<double> jacobianTransposeWrench(const Simulator& sim, const ExternalWrench& wrench) {
  const mjModel* m = sim.model();
  mjData* d = mj_makeData(m);
  mju_copy(d->qpos, sim.data()->qpos, m->nq);
  mj_kinematics(m, d);
  mj_comPos(m, d);
  const int body = mj_name2id(m, mjOBJ_BODY, wrench.body.c_str());
  std::vector<double> jp(3 * m->nv), jr(3 * m->nv);
  mj_jacBody(m, d, jp.data(), jr.data(), body);
  const double* R = d->xmat + 9 * body;  // row-major body-to-world rotation
  double r[3];
  for (int i = 0; i < 3; ++i) {
    r[i] = R[3 * i] * wrench.point[0] + R[3 * i + 1] * wrench.point[1] +
           R[3 * i + 2] * wrench.point[2];
  }
  const std::array<double, 3>& f = wrench.force;
  const double moment[3] = {wrench.torque[0] + r[1] * f[2] - r[2] * f[1],
                            wrench.torque[1] + r[2] * f[0] - r[0] * f[2],
                            wrench.torque[2] + r[0] * f[1] - r[1] * f[0]};
  std::vector<double> tau;
  for (const std::string& name : sim.jointNames()) {
    const int dof = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, name.c_str())];
    double t = 0;
    for (int k = 0; k < 3; ++k) t += jp[k * m->nv + dof] * f[k] + jr[k * m->nv + dof] * moment[k];
    tau.push_back(t);
  }
  mj_deleteData(d);
  return tau;
}

TEST(ExternalWrench, TauExternalOnALinkIsJacobianTransposeOfTheWrench) {
  Simulator pushed(pandaOptions());
  Simulator reference(pandaOptions());  // the same run without the push
  const int n = pushed.numJoints();
  test::GravityCompensation gravity(pushed);
  ExternalWrench wrench = push("panda_link5", {10.0, -5.0, 20.0}, 0.003);
  wrench.torque = {0.5, 0.2, -0.3};
  wrench.point = {0.02, 0.05, -0.1};
  for (int s = 0; s < 20; ++s) {  // move a little first: a posture that is not the initial one
    const DriveDecision hold = test::applyTorque(gravity.torque());
    pushed.step(hold);
    reference.step(hold);
  }
  const std::vector<double> expected = jacobianTransposeWrench(pushed, wrench);
  pushed.applyWrench(wrench);
  const DriveDecision hold = test::applyTorque(gravity.torque());
  pushed.step(hold);
  reference.step(hold);
  ASSERT_EQ(pushed.truth().tau_external.size(), static_cast<size_t>(n));
  double norm = 0;
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(pushed.truth().tau_external[i], expected[i], 1e-9) << "joint " << i;
    norm += expected[i] * expected[i];
  }
  EXPECT_GT(std::sqrt(norm), 1.0) << "a push that the joints feel";
  // A push on link 5 loads joints 1..5 only.
  EXPECT_EQ(pushed.truth().tau_external[5], 0.0);
  EXPECT_EQ(pushed.truth().tau_external[6], 0.0);
  // What MuJoCo applied: the unconstrained joint force differs from the unpushed run by exactly
  // the recorded tau_external (same state, same drive torques).
  const mjModel* m = pushed.model();
  for (int i = 0; i < n; ++i) {
    const int dof = m->jnt_dofadr[mj_name2id(m, mjOBJ_JOINT, pushed.jointNames()[i].c_str())];
    EXPECT_NEAR(pushed.data()->qfrc_smooth[dof] - reference.data()->qfrc_smooth[dof],
                pushed.truth().tau_external[i], 1e-9)
        << "joint " << i;
  }
  // Duration 0.003 s: three steps, then the truth is clean again.
  pushed.step(hold);
  pushed.step(hold);
  EXPECT_EQ(pushed.truth().wrenches.size(), 1u);
  pushed.step(hold);
  EXPECT_TRUE(pushed.truth().wrenches.empty());
  for (double tau : pushed.truth().tau_external) EXPECT_EQ(tau, 0.0);
}

TEST(ExternalWrench, DurationRoundsToWholeStepsAndANewWrenchReplacesTheOld) {
  Simulator sim(pandaOptions());
  const int n = sim.numJoints();
  auto stepsActing = [&](double duration) {
    sim.applyWrench(push("box", {0.0, 0.0, 1.0}, duration));
    int steps = 0;
    while (sim.numActiveWrenches() > 0) {
      sim.step(brake(n));
      ++steps;
    }
    return steps;
  };
  EXPECT_EQ(stepsActing(0.0026), 3);   // 2.6 steps -> 3
  EXPECT_EQ(stepsActing(0.0024), 2);   // 2.4 -> 2
  EXPECT_EQ(stepsActing(0.00051), 1);  // just over half a step -> 1
  EXPECT_EQ(stepsActing(0.1), 100);

  // Replace: a second push on the same body restarts with its own force and duration.
  sim.applyWrench(push("box", {0.0, 0.0, 1.0}, 0.01));
  sim.step(brake(n));
  sim.applyWrench(push("box", {0.0, 0.0, 2.0}, 0.002));
  EXPECT_EQ(sim.numActiveWrenches(), 1);
  sim.step(brake(n));
  ASSERT_EQ(sim.truth().wrenches.size(), 1u);
  EXPECT_EQ(sim.truth().wrenches[0].force[2], 2.0);
  EXPECT_EQ(sim.truth().wrenches[0].steps_left, 1);
  // Two bodies at once; duration 0 removes one, clear("") the rest.
  sim.applyWrench(push("panda_link7", {1.0, 0.0, 0.0}, 1.0));
  sim.step(brake(n));
  EXPECT_EQ(sim.truth().wrenches.size(), 2u);
  sim.applyWrench(push("box", {0.0, 0.0, 0.0}, 0.0));
  EXPECT_EQ(sim.numActiveWrenches(), 1);
  sim.applyWrench(push("box", {0.0, 0.0, 1.0}, 1.0));
  sim.clearWrench("panda_link7");
  EXPECT_EQ(sim.numActiveWrenches(), 1);
  sim.clearWrench("");
  EXPECT_EQ(sim.numActiveWrenches(), 0);
  sim.step(brake(n));
  EXPECT_TRUE(sim.truth().wrenches.empty());
  EXPECT_THROW(sim.clearWrench("no_such_body"), std::invalid_argument);
  // A reset drops the wrenches, including the force MuJoCo holds from the last pushed step.
  sim.applyWrench(push("box", {0.0, 0.0, 1.0}, 1.0));
  sim.step(brake(n));
  sim.reset();
  EXPECT_EQ(sim.numActiveWrenches(), 0);
  const mjModel* m = sim.model();
  for (int i = 0; i < 6 * m->nbody; ++i) EXPECT_EQ(sim.data()->xfrc_applied[i], 0.0) << i;
  sim.step(brake(n));
  EXPECT_TRUE(sim.truth().wrenches.empty());
}

TEST(ExternalWrench, BadWrenchesAreRejectedNamingTheCulprit) {
  Simulator sim(pandaOptions());
  sim.applyWrench(push("box", {0.0, 0.0, 1.0}, 1.0));  // an active one must survive the rejects
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    ExternalWrench wrench;
    std::string expected;
  };
  std::vector<Case> cases;
  cases.push_back({push("no_such_body", {1, 0, 0}, 0.1), "'no_such_body': not a body"});
  cases.push_back({push("world", {1, 0, 0}, 0.1), "world body is fixed"});
  cases.push_back({push("panda_link3", {1, nan, 0}, 0.1), "force[1] = nan is not finite"});
  ExternalWrench torque = push("panda_link3", {1, 0, 0}, 0.1);
  torque.torque[2] = -inf;
  cases.push_back({torque, "torque[2] = -inf is not finite"});
  cases.push_back({push("panda_link3", {2e4, 0, 0}, 0.1), "|force| = 20000 N exceeds 10000 N"});
  ExternalWrench big_torque = push("panda_link3", {1, 0, 0}, 0.1);
  big_torque.torque = {0, 2e3, 0};
  cases.push_back({big_torque, "|torque| = 2000 Nm exceeds 1000 Nm"});
  ExternalWrench far = push("panda_link3", {1, 0, 0}, 0.1);
  far.point = {0, 0, 11};
  cases.push_back({far, "|point| = 11 m exceeds 10 m"});
  cases.push_back({push("panda_link3", {1, 0, 0}, -0.5), "duration = -0.5 s must be >= 0"});
  cases.push_back({push("panda_link3", {1, 0, 0}, 1e5), "duration = 100000 s exceeds 3600 s"});
  cases.push_back({push("panda_link3", {1, 0, 0}, nan), "duration = nan s is not finite"});
  cases.push_back({push("panda_link3", {1, 0, 0}, 1e-4), "shorter than half a physics step"});
  for (const Case& c : cases) {
    try {
      sim.applyWrench(c.wrench);
      ADD_FAILURE() << "accepted, expected: " << c.expected;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("'" + c.wrench.body + "'"), std::string::npos)
          << "names the body: " << e.what();
    }
  }
  ASSERT_EQ(sim.numActiveWrenches(), 1) << "rejections change nothing";
  sim.step(brake(sim.numJoints()));
  ASSERT_EQ(sim.truth().wrenches.size(), 1u);
  EXPECT_EQ(sim.truth().wrenches[0].body, "box");
}

TEST(ExternalWrench, ScheduledDisturbanceFiresAtItsSimTimeAndAgainAfterReset) {
  SimOptions options = pandaOptions();
  Disturbance disturbance;
  disturbance.wrench = push("panda_link7", {0.0, 15.0, 0.0}, 0.005);
  disturbance.start = 0.0203;  // the step starting at 20 ms (round(20.3))
  options.disturbances.push_back(disturbance);
  Simulator sim(options);
  const int n = sim.numJoints();
  auto run = [&](int64_t start_utime) {
    std::vector<int64_t> pushed_utimes;
    for (int s = 0; s < 40; ++s) {
      sim.step(brake(n));
      if (!sim.truth().wrenches.empty()) {
        pushed_utimes.push_back(sim.truth().utime - start_utime);
        EXPECT_EQ(sim.truth().wrenches[0].body, "panda_link7");
        EXPECT_NE(sim.truth().tau_external[0], 0.0) << "a y push on the hand turns joint 1";
      }
    }
    return pushed_utimes;
  };
  // The truth stamped t + dt records the push over [t, t + dt]: steps starting at 20..24 ms.
  const std::vector<int64_t> expected{21000, 22000, 23000, 24000, 25000};
  EXPECT_EQ(run(0), expected);
  sim.reset();
  EXPECT_EQ(run(sim.utime()), expected) << "the schedule restarts at a reset";

  // Bad schedules fail when the simulator loads, naming the entry.
  SimOptions bad = pandaOptions();
  disturbance.wrench.body = "nope";
  bad.disturbances = {disturbance};
  try {
    Simulator s(bad);
    ADD_FAILURE() << "unknown body accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("disturbances[0] on body 'nope'"), std::string::npos)
        << e.what();
  }
  disturbance.wrench.body = "box";
  disturbance.wrench.duration = 0.0;
  bad.disturbances = {disturbance};
  EXPECT_THROW(Simulator{bad}, std::invalid_argument) << "a scheduled push needs a duration";
}

// Hash of the truth that a push changes (object states, tau_external, the wrench records).
uint64_t runHash(double force) {
  SimOptions options = pandaOptions();
  Disturbance disturbance;
  disturbance.wrench = push("panda_link6", {force, 0.0, -force}, 0.05);
  disturbance.wrench.point = {0.0, 0.0, 0.05};
  disturbance.start = 0.01;
  options.disturbances.push_back(disturbance);
  Simulator sim(options);
  test::GravityCompensation gravity(sim);
  uint64_t hash = 1469598103934665603ull;
  auto mix = [&](double value) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(&value);
    for (size_t i = 0; i < sizeof(value); ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
  };
  for (int s = 0; s < 200; ++s) {
    if (s == 100) sim.applyWrench(push("box", {0.0, 2.0, 0.0}, 0.02));
    sim.step(test::applyTorque(gravity.torque()));
    for (double q : sim.state().q) mix(q);
    for (double t : sim.truth().tau_external) mix(t);
    for (const ActiveWrench& w : sim.truth().wrenches) mix(w.point_world[0] + w.time_left);
    for (double p : box(sim).position) mix(p);
  }
  return hash;
}

TEST(ExternalWrench, PushedRunsAreDeterministic) {
  EXPECT_EQ(runHash(20.0), runHash(20.0));
  EXPECT_NE(runHash(20.0), runHash(20.001)) << "the hash must see the push";
}

}  // namespace
}  // namespace jolt::sim

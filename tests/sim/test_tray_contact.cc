// MuJoCo contact tuning for the object on the tray (issue 19; docs/tray.md "Simulator: tray,
// sensor, contact tuning"): with Coulomb friction mu the seed's cuboid (libs/tray ObjectConfig
// defaults) must start sliding on the tray at the tilt atan(mu) and, on a level tray accelerated
// horizontally, at a = mu g. A standalone tray in a test MJCF (no robot):
//   - tilt: the plate on a hinge about an axis of its top face, turned at a constant slow rate
//     (quasi-static: centripetal and Euler terms < 1e-5 m/s^2 at the object);
//   - acceleration: the plate on a slide joint, its acceleration ramped slowly (jerk kJerk).
// The plate's motion is prescribed: its armature is huge (kPlateArmature), so the object's reaction
// cannot change it (1e-8 relative); its joint is driven with the force armature x acceleration (a
// velocity set between steps instead would make the object lag a dt behind the plate every step: a
// fake slip of 1.5 mm/s at 1.5 m/s^2). Onset: the first step at which the object's velocity
// relative to the plate, in the plate's frame, exceeds kSlipSpeed; before it the relative
// displacement (creep: MuJoCo's soft contact slips a little under static friction) is recorded.
// Each contact setting is measured and printed; the tests assert the chosen one (kChosen, the tray
// scene's: configs/scenes/panda_tray_scene.yaml) and the physics the others show (the pyramidal
// cone's anisotropy).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "jolt/tray/object.h"

namespace jolt::sim {
namespace {

constexpr double kGravity = 9.81;                  // [m/s^2] the scenes' gravity
constexpr double kTimestep = 0.001;                // [s] the simulator's
constexpr double kSlipSpeed = 1e-3;                // [m/s] relative speed that counts as sliding
constexpr double kTiltRate = 0.2 * M_PI / 180.0;   // [rad/s]
constexpr double kTiltStart = 9.0 * M_PI / 180.0;  // [rad] settled at, below atan(0.2)
constexpr double kTiltEnd = 14.0 * M_PI / 180.0;   // [rad] gives up
constexpr double kSettleTime = 1.0;                // [s] at the start value, before the ramp
constexpr double kAccelerationStart = 1.5;         // [m/s^2] reached in kSettleTime
constexpr double kJerk = 0.05;                     // [m/s^3] the slow ramp after it
constexpr double kAccelerationEnd = 2.5;           // [m/s^2] gives up
constexpr double kPlateArmature = 1e7;             // [kg or kg m^2] the prescribed plate

// A contact setting of the object-tray pair.
struct ContactSetting {
  const char* name;
  const char* cone;  // "pyramidal" | "elliptic"
  int condim;
  double impratio;
  int noslip_iterations;
  double solref_time;  // [s] solref[0]; damping ratio 1
};

// Measured once per setting.
struct Onset {
  bool slid = false;
  double value = 0.0;  // tilt [rad] or acceleration [m/s^2] at the onset
  double creep = 0.0;  // relative displacement before the onset [m]
};

const tray::ObjectConfig& seedObject() {
  static const tray::ObjectConfig object;
  return object;
}

// The plate (0.2 x 0.2 x 0.01 m, its top face at the joint axis) and the seed's cuboid resting on
// it, its edges along the plate's; `joint` is the plate's joint element.
std::string trayModel(const ContactSetting& s, const std::string& joint, double azimuth) {
  const tray::ObjectConfig& o = seedObject();
  char text[4096];
  std::snprintf(
      text, sizeof(text),
      "<mujoco><option timestep='%.17g' gravity='0 0 %.17g' cone='%s' impratio='%.17g' "
      "noslip_iterations='%d'/>"
      "<default><geom condim='%d' solref='%.17g 1' solimp='0.9 0.95 0.001' "
      "friction='%.17g 0.005 0.0001'/></default>"
      "<worldbody><body name='tray' euler='0 0 %.17g'>%s"
      "<inertial pos='0 0 -0.005' mass='1.08' diaginertia='0.003609 0.003609 0.0072'/>"
      "<geom name='plate' type='box' size='0.1 0.1 0.005' pos='0 0 -0.005'/></body>"
      "<body name='object' pos='0 0 %.17g' euler='0 0 %.17g'><freejoint/>"
      "<inertial pos='0 0 0' mass='%.17g' diaginertia='%.17g %.17g %.17g'/>"
      "<geom name='object' type='box' size='%.17g %.17g %.17g'/></body></worldbody></mujoco>",
      kTimestep, -kGravity, s.cone, s.impratio, s.noslip_iterations, s.condim, s.solref_time,
      o.friction, azimuth, joint.c_str(), o.size.z() / 2, azimuth, o.mass, o.inertia.x(),
      o.inertia.y(), o.inertia.z(), o.size.x() / 2, o.size.y() / 2, o.size.z() / 2);
  return text;
}

class TrayWorld {
 public:
  TrayWorld(const std::string& xml, const std::string& name) {
    const std::string path = testing::TempDir() + "/tray_contact_" + name + ".xml";
    std::ofstream(path) << xml;
    char error[1000] = "";
    model_ = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
    if (!model_) throw std::runtime_error(std::string("tray test model: ") + error);
    data_ = mj_makeData(model_);
    object_ = mj_name2id(model_, mjOBJ_BODY, "object");
    tray_ = mj_name2id(model_, mjOBJ_BODY, "tray");
  }
  ~TrayWorld() {
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }
  mjData* data() { return data_; }
  // Sets the plate's joint velocity (dof 0).
  void setRate(double velocity) { data_->qvel[0] = velocity; }
  // Steps with the plate (dof 0) accelerated at `acceleration` (the armature is its inertia).
  void step(double acceleration) {
    data_->qfrc_applied[0] = kPlateArmature * acceleration;
    mj_step(model_, data_);
  }
  // The object's origin in the plate's frame (after the last step).
  void objectInTray(double out[3]) {
    mj_kinematics(model_, data_);
    double offset[3];
    mju_sub3(offset, data_->xpos + 3 * object_, data_->xpos + 3 * tray_);
    mju_mulMatTVec(out, data_->xmat + 9 * tray_, offset, 3, 3);
  }

 private:
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  int object_ = -1, tray_ = -1;
};

// Tilt about the plate's y axis turned by `azimuth` about z (0: the object slides along its own
// x, which is MuJoCo's contact tangent for a z normal; pi/4: half way between the tangents).
Onset tiltOnset(const ContactSetting& s, double azimuth) {
  const std::string joint = "<joint type='hinge' axis='0 1 0' armature='" +
                            std::to_string(kPlateArmature) + "' damping='0'/>";
  TrayWorld world(trayModel(s, joint, azimuth), s.name);
  mjData* d = world.data();
  Onset onset;
  double start[3], previous[3], now[3];
  // Level to kTiltStart in kSettleTime (bang-bang acceleration: no velocity jump that would kick
  // the object), held as long, then brought to kTiltRate in kSettleTime / 2.
  const int settle_steps = static_cast<int>(kSettleTime / kTimestep);
  const double bang = 4.0 * kTiltStart / (kSettleTime * kSettleTime);
  for (int k = 0; k < settle_steps; ++k) world.step(k < settle_steps / 2 ? bang : -bang);
  world.setRate(0.0);  // removes the bang-bang's rounding (< 1e-6 rad/s)
  for (int k = 0; k < settle_steps; ++k) world.step(0.0);
  for (int k = 0; k < settle_steps / 2; ++k) world.step(2.0 * kTiltRate / kSettleTime);
  world.objectInTray(start);
  mju_copy3(previous, start);
  while (d->qpos[0] < kTiltEnd) {
    world.step(0.0);
    world.objectInTray(now);
    const double speed = std::hypot(now[0] - previous[0], now[1] - previous[1]) / kTimestep;
    mju_copy3(previous, now);
    if (speed > kSlipSpeed) {
      onset.slid = true;
      onset.value = d->qpos[0];
      break;
    }
    onset.creep = std::hypot(now[0] - start[0], now[1] - start[1]);
  }
  return onset;
}

// Level plate on a slide joint along its x turned by `azimuth`, accelerated a(t): a ramp to
// kAccelerationStart over kSettleTime, then kJerk.
Onset accelerationOnset(const ContactSetting& s, double azimuth) {
  const std::string joint = "<joint type='slide' axis='1 0 0' armature='" +
                            std::to_string(kPlateArmature) + "' damping='0'/>";
  TrayWorld world(trayModel(s, joint, azimuth), s.name);
  Onset onset;
  double start[3], previous[3], now[3];
  bool ramped = false;
  world.objectInTray(previous);
  mju_copy3(start, previous);
  for (double t = 0.0;; t += kTimestep) {
    const double a = t < kSettleTime ? kAccelerationStart * t / kSettleTime
                                     : kAccelerationStart + kJerk * (t - kSettleTime);
    if (a > kAccelerationEnd) break;
    world.step(a);
    world.objectInTray(now);
    const double speed = std::hypot(now[0] - previous[0], now[1] - previous[1]) / kTimestep;
    mju_copy3(previous, now);
    if (!ramped && t >= kSettleTime) {
      ramped = true;
      mju_copy3(start, now);  // creep measured from the end of the fast ramp
    }
    if (ramped && speed > kSlipSpeed) {
      onset.slid = true;
      onset.value = a;
      break;
    }
    if (ramped) onset.creep = std::hypot(now[0] - start[0], now[1] - start[1]);
  }
  return onset;
}

constexpr double kDeg = 180.0 / M_PI;
// The tray scene's setting (configs/scenes/panda_tray_scene.yaml physics).
constexpr ContactSetting kChosen{"elliptic_imp10_noslip10", "elliptic", 3, 10.0, 10, 0.004};
constexpr ContactSetting kSettings[] = {
    {"pyramidal_default", "pyramidal", 3, 1.0, 0, 0.004},
    {"pyramidal_solref02", "pyramidal", 3, 1.0, 0, 0.02},
    {"elliptic_impratio1", "elliptic", 3, 1.0, 0, 0.004},
    {"elliptic_impratio10", "elliptic", 3, 10.0, 0, 0.004},
    {"elliptic_noslip10", "elliptic", 3, 1.0, 10, 0.004},
    kChosen,
    {"pyramidal_noslip10", "pyramidal", 3, 1.0, 10, 0.004},
    {"elliptic_condim4", "elliptic", 4, 10.0, 0, 0.004},
};

// Prints the table of docs/tray.md (tilt along a tangent and half way, acceleration).
TEST(TrayContact, MeasuresEverySetting) {
  const double mu = seedObject().friction;
  std::printf("Coulomb: tilt atan(mu) = %.3f deg, acceleration mu g = %.4f m/s^2\n",
              std::atan(mu) * kDeg, mu * kGravity);
  std::printf("%-24s %10s %9s %10s %12s %9s %12s\n", "setting", "tilt deg", "creep mm",
              "tilt45 deg", "accel m/s^2", "creep mm", "accel45");
  for (const ContactSetting& s : kSettings) {
    const Onset tilt = tiltOnset(s, 0.0), diagonal = tiltOnset(s, M_PI / 4);
    const Onset accel = accelerationOnset(s, 0.0), accel_diagonal = accelerationOnset(s, M_PI / 4);
    std::printf("%-24s %10.3f %9.4f %10.3f %12.4f %9.4f %12.4f\n", s.name,
                tilt.slid ? tilt.value * kDeg : NAN, tilt.creep * 1e3,
                diagonal.slid ? diagonal.value * kDeg : NAN, accel.slid ? accel.value : NAN,
                accel.creep * 1e3, accel_diagonal.slid ? accel_diagonal.value : NAN);
    EXPECT_TRUE(tilt.slid && diagonal.slid && accel.slid && accel_diagonal.slid) << s.name;
  }
}

// The tray scene's setting slides where Coulomb says, tilted along a contact tangent and half way
// between the tangents (an elliptic cone is isotropic), and creeps less than kCreepBound before.
constexpr double kTiltTolerance = 0.02 / kDeg;    // [rad] measured 0.0004 deg (docs/tray.md)
constexpr double kAccelerationTolerance = 0.005;  // [m/s^2] measured 0.0003
constexpr double kCreepBound = 0.05e-3;           // [m] measured 0.008 mm

TEST(TrayContact, ChosenSettingSlidesAtTheCoulombTilt) {
  const double coulomb = std::atan(seedObject().friction);
  for (const double azimuth : {0.0, M_PI / 4}) {
    const Onset onset = tiltOnset(kChosen, azimuth);
    ASSERT_TRUE(onset.slid) << azimuth;
    EXPECT_NEAR(onset.value, coulomb, kTiltTolerance) << "azimuth " << azimuth;
    EXPECT_LT(onset.creep, kCreepBound) << "azimuth " << azimuth;
  }
}

TEST(TrayContact, ChosenSettingSlidesAtTheCoulombAcceleration) {
  const double coulomb = seedObject().friction * kGravity;
  for (const double azimuth : {0.0, M_PI / 4}) {
    const Onset onset = accelerationOnset(kChosen, azimuth);
    ASSERT_TRUE(onset.slid) << azimuth;
    EXPECT_NEAR(onset.value, coulomb, kAccelerationTolerance) << "azimuth " << azimuth;
    EXPECT_LT(onset.creep, kCreepBound) << "azimuth " << azimuth;
  }
}

// Why not MuJoCo's defaults: the pyramidal cone with impratio 1 creeps faster than kSlipSpeed
// from 87% of the Coulomb tilt on (measured 9.82 deg), so a "non-sliding" transport would drift.
TEST(TrayContact, DefaultPyramidalConeCreepsBeforeCoulomb) {
  const Onset onset = tiltOnset(kSettings[0], 0.0);
  ASSERT_TRUE(onset.slid);
  EXPECT_LT(onset.value, std::atan(seedObject().friction) - 1.0 / kDeg);
}

}  // namespace
}  // namespace jolt::sim

// The `sim:` section of a scenario config, read by the one generic loader (config::load): the
// keys, ranges and defaults are declared once, in the Serialize functions below and the member
// initialisers of SimNodeConfig / sim::SimOptions (schema in docs/sim.md).
#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "jolt/config/yaml_archive.h"
#include "jolt/lcmio/channels.h"
#include "jolt/model/robot_profile.h"
#include "jolt/sim/scene_mjcf.h"
#include "sim_node.h"

namespace jolt::sim_node {
namespace {

// Accepted ranges: beyond them a value is a typo, not a setting.
constexpr double kMinTimestep = 1e-5, kMaxTimestep = 0.01;  // [s]
constexpr double kMaxDuration = 1e7;                        // [s]
constexpr double kMaxBrakeDamping = 1e6;                    // [Nm s/rad]
constexpr double kMaxCommandTimeoutMs = 1e4;
constexpr double kMinLockstepTimeoutMs = 0.1, kMaxLockstepTimeoutMs = 1e6;
constexpr double kMinRepublishMs = 1.0, kMaxRepublishMs = 1e5;
constexpr double kMaxAcceptedStiffness = 1e7, kMaxAcceptedDamping = 1e6;
constexpr double kMinHeartbeatMs = 10.0, kMaxHeartbeatMs = 1e5;
constexpr double kMaxImpactSpeed = 100.0;       // [m/s] impact.min_normal_velocity
constexpr double kMaxVelocityTolerance = 10.0;  // [m/s]
constexpr double kMinImpactDuration = 1e-4, kMaxImpactDuration = 10.0;  // [s]
// impact.resilience_fraction and impact.peak_load_factor.
constexpr double kMinLoadFraction = 1e-3, kMaxLoadFraction = 100.0;
constexpr int kMaxImageSide = 4096;                               // [px]
constexpr double kMinCameraRate = 0.01, kMaxCameraRate = 1000.0;  // [Hz] of sim time
constexpr int kMaxMultisamples = 16;
constexpr int kMinShadowSize = 64, kMaxShadowSize = 8192;  // [px]; 0: the scene's
constexpr double kMaxYawDeg = 360.0, kMaxYawRangeDeg = 180.0;
constexpr double kMaxPositionRange = 1.0;  // [m] per axis
// Seeds up to 2^53 survive a round trip through a YAML number (a double).
constexpr double kMaxSeed = 9007199254740992.0;

// SplitMix64: a portable, seedable generator (std:: distributions differ between standard
// libraries, and a scenario's random placement must be the same everywhere for a seed).
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  // Uniform in [-1, 1).
  double symmetric() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return 2.0 * static_cast<double>(z >> 11) * 0x1.0p-53 - 1.0;
  }

 private:
  uint64_t state_;
};

// `random: {seed, position_range, yaw_range_deg}` of one placement.
struct RandomPlacement {
  std::string seed;  // an integer (reproducible) or "random"
  Eigen::Vector3d position_range = Eigen::Vector3d::Zero();  // [m] per axis
  double yaw_range_deg = 0.0;
  uint64_t seed_value = 0;

  void Serialize(config::Archive* a) {
    a->Visit("seed", &seed, config::Required().nonEmpty());
    a->Visit("position_range", &position_range, config::Range(0.0, kMaxPositionRange));
    a->Visit("yaw_range_deg", &yaw_range_deg, config::Range(0.0, kMaxYawRangeDeg));
    if (seed == "random") {
      // 53 bits: the printed seed, put back in the config, reproduces the placement.
      seed_value =
          ((static_cast<uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}()) &
          ((uint64_t{1} << 53) - 1);
      return;
    }
    size_t used = 0;
    double value = -1.0;
    try {
      value = std::stod(seed, &used);
    } catch (const std::exception&) {
    }
    if (used != seed.size() || !(value >= 0.0 && value <= kMaxSeed) || value != std::floor(value)) {
      a->fail("seed", "seed must be an integer in [0, 2^53] or random, got '" + seed + "'");
    }
    seed_value = static_cast<uint64_t>(value);
  }
};

// One `sim.object_poses` entry: {object, position, yaw_deg | orientation, random}. Random
// placements draw position += U(-range, range) per axis and yaw += U(-range, range) about world z.
struct PlacementEntry {
  std::string object;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  std::optional<double> yaw_deg;
  std::optional<Eigen::Quaterniond> orientation;
  std::optional<RandomPlacement> random;

  void Serialize(config::Archive* a) {
    a->Visit("object", &object, config::Required().nonEmpty());
    a->Visit("position", &position, config::Required());
    a->Visit("yaw_deg", &yaw_deg, config::Range(-kMaxYawDeg, kMaxYawDeg));
    a->Visit("orientation", &orientation);
    a->Visit("random", &random);
    if (yaw_deg && orientation) a->fail("yaw_deg", "give yaw_deg or orientation, not both");
  }

  // The placement, and a note of the draw when it is random.
  sim::ObjectPlacement place(std::vector<std::string>* notes) const {
    sim::ObjectPlacement placement;
    placement.object = object;
    Eigen::Vector3d drawn = position;
    Eigen::Quaterniond rotation =
        orientation ? *orientation
                    : Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg.value_or(0.0) * M_PI / 180.0,
                                                           Eigen::Vector3d::UnitZ()));
    if (random) {
      SplitMix64 generator(random->seed_value);
      for (int k = 0; k < 3; ++k) drawn[k] += random->position_range[k] * generator.symmetric();
      const double yaw = random->yaw_range_deg * generator.symmetric();
      rotation = Eigen::AngleAxisd(yaw * M_PI / 180.0, Eigen::Vector3d::UnitZ()) * rotation;
      std::ostringstream note;
      note << "object '" << object << "' placed at (" << drawn[0] << ", " << drawn[1] << ", "
           << drawn[2] << ") m, yaw offset " << yaw << " deg (seed " << random->seed_value << ")";
      notes->push_back(note.str());
    }
    placement.position = {drawn[0], drawn[1], drawn[2]};
    placement.orientation = {rotation.w(), rotation.x(), rotation.y(), rotation.z()};
    return placement;
  }
};

// One `sim.disturbances` entry: {body, force, torque, point, start, duration}, an external
// wrench the simulator applies at sim time `start` for `duration` (types.h Disturbance; the body
// and the magnitudes |force|, |torque|, |point| are checked against the model by the Simulator).
struct DisturbanceEntry {
  sim::Disturbance disturbance;
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero(),
                  point = Eigen::Vector3d::Zero();

  void Serialize(config::Archive* a) {
    sim::Disturbance* d = &disturbance;
    a->Visit("body", &d->wrench.body, config::Required().nonEmpty());
    a->Visit("force", &force, config::Range(-sim::kMaxWrenchForce, sim::kMaxWrenchForce));
    a->Visit("torque", &torque, config::Range(-sim::kMaxWrenchTorque, sim::kMaxWrenchTorque));
    a->Visit("point", &point,
             config::Range(-sim::kMaxWrenchPointOffset, sim::kMaxWrenchPointOffset));
    a->Visit("start", &d->start, config::Range(0.0, sim::kMaxWrenchStart).required());
    a->Visit("duration", &d->wrench.duration,
             config::Range(0.0, sim::kMaxWrenchDuration).required());
    if (!(d->wrench.duration > 0.0)) a->fail("duration", "must be > 0 s");
    for (int k = 0; k < 3; ++k) {
      d->wrench.force[k] = force[k];
      d->wrench.torque[k] = torque[k];
      d->wrench.point[k] = point[k];
    }
  }
};

// `render: {shadows, reflections, skybox, multisamples, shadow_size}` of one camera.
struct RenderSection {
  sim::RenderSettings* settings;
  void Serialize(config::Archive* a) {
    a->Visit("shadows", &settings->shadows);
    a->Visit("reflections", &settings->reflections);
    a->Visit("skybox", &settings->skybox);
    a->Visit("multisamples", &settings->multisamples, config::Range(0, kMaxMultisamples));
    a->Visit("shadow_size", &settings->shadow_size, config::Range(0, kMaxShadowSize));
    if (settings->shadow_size != 0 && settings->shadow_size < kMinShadowSize) {
      a->fail("shadow_size", "must be 0 or >= " + std::to_string(kMinShadowSize));
    }
  }
};

// `impact:`: the impact phases SIM_TRUTH reports and the carried loads it flags.
struct ImpactSection {
  sim::ImpactOptions* impact;
  sim::ImpactLoadOptions* loads;
  void Serialize(config::Archive* a) {
    a->Visit("min_normal_velocity", &impact->min_normal_velocity,
             config::Range(0.0, kMaxImpactSpeed));
    a->Visit("velocity_tolerance", &impact->velocity_tolerance,
             config::Range(0.0, kMaxVelocityTolerance));
    a->Visit("max_duration", &impact->max_duration,
             config::Range(kMinImpactDuration, kMaxImpactDuration));
    a->Visit("resilience_fraction", &loads->resilience_fraction,
             config::Range(kMinLoadFraction, kMaxLoadFraction));
    // Absent: peaks recorded, not flagged (the default is +inf).
    a->Visit("peak_load_factor", &loads->peak_load_factor,
             config::Range(kMinLoadFraction, kMaxLoadFraction));
  }
};

// The whole `sim:` section, written into a SimNodeConfig (whose initialisers are the defaults).
struct SimSection {
  SimNodeConfig* c;
  std::vector<PlacementEntry> placements;
  std::vector<DisturbanceEntry> disturbances;

  void Serialize(config::Archive* a) {
    sim::SimOptions& s = c->sim;
    // Required unless the scenario declares its scene (top-level `scene:`), see parseConfig.
    a->Visit("scene", &s.scene_path, config::NonEmpty());
    a->VisitChoice(
        "mode", &c->mode,
        {{"realtime", Mode::kRealtime}, {"lockstep", Mode::kLockstep}, {"fast", Mode::kFast}});
    a->Visit("timestep", &s.timestep, config::Range(kMinTimestep, kMaxTimestep));
    a->Visit("duration", &c->duration, config::Range(0.0, kMaxDuration));
    a->Visit("joints", &s.joints);
    a->Visit("objects", &s.objects);
    a->Visit("keyframe", &s.keyframe);
    a->Visit("initial_q", &s.initial_q);
    a->Visit("object_poses", &placements);
    a->Visit("disturbances", &disturbances);
    a->Visit("brake_damping", &s.brake_damping, config::Range(0.0, kMaxBrakeDamping));
    a->Visit("drive_damping", &s.drive_damping);            // checked by the simulator
    a->Visit("drive_frictionloss", &s.drive_frictionloss);  // (names joint and value)
    // The drive bounds: ranges checked by driveBounds (open intervals, the profile fallback).
    a->Visit("qd_max", &s.qd_max);
    a->Visit("tau_max", &s.tau_max);
    a->Visit("q_min", &s.q_min);
    a->Visit("q_max", &s.q_max);
    a->Visit("tau_rate_max", &s.tau_rate_max);
    a->Visit("reflexes", &c->reflexes);
    a->Visit("command_timeout_ms", &c->command_timeout_ms,
             config::Range(0.0, kMaxCommandTimeoutMs));
    a->Visit("lockstep_timeout_ms", &c->lockstep_timeout_ms,
             config::Range(kMinLockstepTimeoutMs, kMaxLockstepTimeoutMs));
    a->Visit("lockstep_republish_ms", &c->lockstep_republish_ms,
             config::Range(kMinRepublishMs, kMaxRepublishMs));
    a->Visit("max_stiffness", &c->max_stiffness, config::Range(0.0, kMaxAcceptedStiffness));
    a->Visit("max_damping", &c->max_damping, config::Range(0.0, kMaxAcceptedDamping));
    a->Visit("publish_truth", &c->publish_truth);
    a->Visit("heartbeat_period_ms", &c->heartbeat_period_ms,
             config::Range(kMinHeartbeatMs, kMaxHeartbeatMs));
    ImpactSection impact{&s.impact, &s.impact_loads};
    a->Visit("impact", &impact);
    a->Visit("cameras", &c->cameras);
  }
};

// The drives' bounds default to the robot profile's (`robot:`, configs/robots/<name>.yaml),
// written once per robot; `tau_rate_max: []` turns the torque-rate limit off. Sane ranges
// (sim/engine types.h): a typo of 1e300 must not become a hardware bound.
void driveBounds(const config::Node& node, const config::Node& robot, sim::SimOptions* s) {
  struct Bound {
    const char* key;
    const char* profile_key;  // nullptr: the profile does not give it
    std::vector<double>* values;
    double low, high;
    bool open_low;
    const char* unit;
  };
  const Bound bounds[] = {
      {"qd_max", "velocity_limits", &s->qd_max, 0.0, sim::kMaxVelocityLimit, true, "rad/s"},
      {"tau_max", "effort_limits", &s->tau_max, 0.0, sim::kMaxEffortLimit, true, "Nm"},
      {"q_min", nullptr, &s->q_min, -sim::kMaxPositionLimit, sim::kMaxPositionLimit, false, "rad"},
      {"q_max", nullptr, &s->q_max, -sim::kMaxPositionLimit, sim::kMaxPositionLimit, false, "rad"},
      {"tau_rate_max", "torque_rate_limits", &s->tau_rate_max, 0.0, sim::kMaxTorqueRateLimit, true,
       "Nm/s"},
  };
  for (const Bound& bound : bounds) {
    config::Node list = node[bound.key];
    if (!node.has(bound.key) && bound.profile_key && robot.isMap() &&
        robot.has(bound.profile_key)) {
      list = robot[bound.profile_key];
      *bound.values = robot.getVector(bound.profile_key);
    }
    const std::vector<double>& v = *bound.values;
    for (size_t i = 0; i < v.size(); ++i) {
      if ((bound.open_low ? v[i] > bound.low : v[i] >= bound.low) && v[i] <= bound.high) continue;
      std::ostringstream why;
      why << v[i] << " must be in " << (bound.open_low ? "(" : "[") << bound.low << ", "
          << bound.high << "] " << bound.unit;
      list[i].fail(why.str());
    }
  }
  for (size_t i = 0; i < std::min(s->q_min.size(), s->q_max.size()); ++i) {
    if (!(s->q_min[i] < s->q_max[i])) {
      node["q_min"][i].fail(std::to_string(s->q_min[i]) + " must be below q_max[" +
                            std::to_string(i) + "] = " + std::to_string(s->q_max[i]));
    }
  }
}

// `sim.scene`: a relative path next to the config file first (a scene of one's own loads from
// any folder), else in the assets (config::resolveAssetPath).
std::string sceneFile(const config::Node& node, const std::string& scene) {
  if (scene.front() != '/') {
    const std::string source = node.source();
    const size_t slash = source.find_last_of('/');
    const std::string local =
        (slash == std::string::npos ? std::string(".") : source.substr(0, slash)) + "/" + scene;
    if (std::ifstream(local).good()) return local;
  }
  return config::resolveAssetPath(scene);
}

// The scene: the scenario's declaration (top-level `scene:`; sim/scene generates its MJCF),
// else an MJCF file (sim.scene).
void resolveScene(const config::Node& root, const config::Node& node, sim::SimOptions* s) {
  if (std::optional<std::string> mjcf = sim::mjcfFromConfig(root)) {
    if (node.has("scene")) node["scene"].fail("the scenario declares `scene:`; drop sim.scene");
    s->scene_xml = std::move(*mjcf);
    s->scene_path =
        "scene '" + root["scene"].get<std::string>("name", "scene") + "' of " + root.source();
  } else if (s->scene_path.empty()) {
    node.fail("missing required key 'scene' (an MJCF file), or declare a top-level `scene:`");
  } else {
    s->scene_path = sceneFile(node, s->scene_path);
  }
}

// FNV-1a 64 of a text (portable).
uint64_t fnv1a64(const std::string& text) {
  uint64_t hash = 0xcbf29ce484222325ull;
  for (const unsigned char c : text) {
    hash ^= c;
    hash *= 0x100000001b3ull;
  }
  return hash;
}

}  // namespace

void CameraConfig::Serialize(config::Archive* a) {
  a->Visit("name", &name, config::Required().nonEmpty());
  a->Visit("channel", &channel, config::NonEmpty());
  a->Visit("width", &width, config::Range(1, kMaxImageSide));
  a->Visit("height", &height, config::Range(1, kMaxImageSide));
  a->Visit("rate_hz", &rate_hz, config::Range(kMinCameraRate, kMaxCameraRate));
  RenderSection section{&render};
  a->Visit("render", &section);
}

// The robot profile's velocity servos (a mobile base), checked against the scene's joints by
// the Simulator (their names, one acceleration limit each).
void velocityServos(const config::Node& robot, sim::SimOptions* s) {
  if (!robot.isMap() || !robot.has("velocity_servo")) return;
  const model::VelocityServoSpec spec =
      config::load<model::VelocityServoSpec>(robot["velocity_servo"]);
  if (spec.acceleration_limits.size() != spec.joints.size()) {
    robot["velocity_servo"]["acceleration_limits"].fail(
        "needs one value per joint (" + std::to_string(spec.joints.size()) + " joints)");
  }
  s->velocity_servo.joints = spec.joints;
  s->velocity_servo.bandwidth = spec.bandwidth;
  s->velocity_servo.acceleration_limits = spec.acceleration_limits;
}

SimNodeConfig parseConfig(const config::Node& root) {
  const config::Node node = root["sim"];
  if (!node.isDefined()) root.fail("missing section 'sim'");
  SimNodeConfig c;
  SimSection section{&c, {}, {}};
  config::load(node, &section);
  for (const DisturbanceEntry& entry : section.disturbances) {
    c.sim.disturbances.push_back(entry.disturbance);
  }
  resolveScene(root, node, &c.sim);
  for (const PlacementEntry& entry : section.placements) {
    c.sim.object_placements.push_back(entry.place(&c.placement_notes));
  }
  driveBounds(node, root["robot"], &c.sim);
  velocityServos(root["robot"], &c.sim);
  // Lock-step session id: the same scenario gives the same id (sessionId).
  c.config_digest = fnv1a64(YAML::Dump(node.yaml()));
  for (CameraConfig& camera : c.cameras) {
    if (camera.channel.empty()) camera.channel = lcmio::channel(root, "CAMERA_" + camera.name);
  }
  c.robot_state = lcmio::channel(root, "ROBOT_STATE");
  c.robot_command = lcmio::channel(root, "ROBOT_COMMAND");
  c.sim_truth = lcmio::channel(root, "SIM_TRUTH");
  c.sim_control = lcmio::channel(root, "SIM_CONTROL");
  c.heartbeat = lcmio::channel(root, "HEARTBEAT");
  c.lcm_url = lcmio::urlFromConfig(root);
  c.allow_remote = lcmio::allowRemoteFromConfig(root);
  return c;
}

}  // namespace jolt::sim_node

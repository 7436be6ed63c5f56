#include "jolt/config/robot_composition.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>

#include "jolt/config/yaml_archive.h"

namespace jolt::config {
namespace {

constexpr const char* kPerJointKeys[] = {"acceleration_limits", "torque_rate_limits",
                                         "velocity_limits", "effort_limits", "home_q"};
constexpr const char* kCapsuleKeys[] = {"capsules", "fixed_capsules"};
constexpr const char* kPairsKey = "self_collision_pairs";
constexpr const char* kMujocoKey = "mujoco";  // jolt/scene/scene.h kRobotProfileKey
constexpr const char* kExcludeKey = "exclude_contacts";
constexpr const char* kServoKey = "velocity_servo";
constexpr const char* kGroupsKey = "joint_groups";
// Keys a part gives that the composed profile replaces with its own.
constexpr const char* kReplacedKeys[] = {"name", "urdf"};
// The composed profile's own keys.
constexpr const char* kCompositeKeys[] = {"name", "urdf", kMujocoKey, kPairsKey, kComposeKey};
// MuJoCo's world body: not a part's, never prefixed.
constexpr const char* kWorldBody = "world";

bool fileExists(const std::string& path) { return std::ifstream(path).good(); }

std::string directoryOf(const std::string& file) {
  const size_t slash = file.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : file.substr(0, slash);
}

template <size_t N>
bool among(const char* const (&names)[N], const std::string& key) {
  for (const char* name : names) {
    if (key == name) return true;
  }
  return false;
}

template <size_t N>
std::string joined(const char* const (&names)[N]) {
  std::string out;
  for (const char* name : names) out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

std::string prefixed(const std::string& prefix, const std::string& name) {
  return name == kWorldBody ? name : prefix + name;
}

// [[a, b], ...] with both names prefixed, appended to `out`.
void appendPairs(const Node& pairs, const std::string& prefix, YAML::Node* out) {
  for (size_t i = 0; i < pairs.size(); ++i) {
    const Node pair = pairs[i];
    if (!pair.isSequence() || pair.size() != 2) {
      pair.fail("expected a pair [a, b], got " + describe(pair.yaml()));
    }
    YAML::Node renamed(YAML::NodeType::Sequence);
    for (size_t k = 0; k < 2; ++k) renamed.push_back(prefixed(prefix, pair[k].as<std::string>()));
    out->push_back(renamed);
  }
}

// One part being folded into the composed profile.
struct Part {
  RobotPartConfig config;
  Node profile;
  std::vector<std::string> capsules, fixed;  // unprefixed capsule names
};

class Composer {
 public:
  explicit Composer(const Node& composite) : composite_(composite) {}

  YAML::Node compose() {
    checkCompositeKeys();
    const std::vector<RobotPartConfig> configs = robotParts(composite_);
    for (size_t i = 0; i < configs.size(); ++i) parts_.push_back(loadPart(i, configs[i]));
    out_["name"] = composite_.get<std::string>("name");
    out_["urdf"] = composite_.get<std::string>("urdf");
    composeMujoco();
    for (const char* key : kPerJointKeys) concatenate(key);
    for (const char* key : kCapsuleKeys) composeCapsules(key);
    composePairs();
    composeServo();
    YAML::Node groups(YAML::NodeType::Map);
    for (const Part& part : parts_) groups[part.config.group] = part.config.prefix;
    out_[kGroupsKey] = groups;
    return out_;
  }

 private:
  void checkCompositeKeys() const {
    for (const std::string& key : composite_.keys()) {
      if (among(kCompositeKeys, key)) continue;
      composite_[key].fail("a composed profile takes only " + joined(kCompositeKeys) +
                           " (per-robot values belong in the part profiles)");
    }
  }

  Part loadPart(size_t index, const RobotPartConfig& config) const {
    Part part{config, loadFile(partProfileFile(composite_, index, config.profile)), {}, {}};
    const Node where = composite_[kComposeKey][index];
    if (isComposedProfile(part.profile.yaml())) {
      where["profile"].fail("'" + config.profile +
                            "' is itself a composed profile; nested compose is not supported "
                            "(list its parts here)");
    }
    for (const std::string& key : part.profile.keys()) {
      if (among(kPerJointKeys, key) || among(kCapsuleKeys, key) || among(kReplacedKeys, key) ||
          key == kPairsKey || key == kMujocoKey || key == kServoKey) {
        continue;
      }
      part.profile[key].fail("robot composition does not know how to combine key '" + key +
                             "' (compose[" + std::to_string(index) + "], profile '" +
                             config.profile + "')");
    }
    for (const char* key : kCapsuleKeys) {
      const Node list = part.profile[key];
      for (size_t i = 0; i < list.size(); ++i) {
        const Node capsule = list[i];
        const std::string name = capsule.has("name") ? capsule.get<std::string>("name")
                                                     : capsule.get<std::string>("frame");
        (std::string(key) == "capsules" ? part.capsules : part.fixed).push_back(name);
      }
    }
    if (config.cross_collision) {
      for (size_t i = 0; i < config.cross_collision->size(); ++i) {
        const std::string& name = (*config.cross_collision)[i];
        if (contains(part.capsules, name) || contains(part.fixed, name)) continue;
        where["cross_collision"][i].fail("profile '" + config.profile + "' has no capsule '" +
                                         name + "'");
      }
    }
    return part;
  }

  static bool contains(const std::vector<std::string>& names, const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  }

  void composeMujoco() {
    const Node own = composite_[kMujocoKey];
    if (!own.isMap())
      composite_.fail("missing required key 'mujoco' (its model: the MJCF the build generates)");
    YAML::Node mujoco(YAML::NodeType::Map);
    mujoco["model"] = own.get<std::string>("model");
    YAML::Node excluded(YAML::NodeType::Sequence);
    for (const Part& part : parts_) {
      const Node section = part.profile[kMujocoKey];
      for (const std::string& key : section.keys()) {
        if (key == "model" || key == kExcludeKey) continue;
        section[key].fail("robot composition does not know how to combine key '" + key + "'");
      }
      appendPairs(section[kExcludeKey], part.config.prefix, &excluded);
    }
    appendPairs(own[kExcludeKey], "", &excluded);
    for (const std::string& key : own.keys()) {
      if (key != "model" && key != kExcludeKey)
        own[key].fail("unknown key (allowed: model, exclude_contacts)");
    }
    if (excluded.size() > 0) mujoco[kExcludeKey] = excluded;
    out_[kMujocoKey] = mujoco;
  }

  // Concatenated per-joint values: every part gives `key` or none does.
  void concatenate(const char* key) {
    const Part* with = nullptr;
    const Part* without = nullptr;
    YAML::Node values(YAML::NodeType::Sequence);
    for (const Part& part : parts_) {
      if (!part.profile.has(key)) {
        without = &part;
        continue;
      }
      with = &part;
      const Node list = part.profile[key];
      if (!list.isSequence()) list.fail("expected a list of numbers, got " + describe(list.yaml()));
      for (size_t i = 0; i < list.size(); ++i) values.push_back(list[i].yaml());
    }
    if (with == nullptr) return;
    if (without != nullptr) {
      composite_[kComposeKey].fail("part '" + without->config.prefix + "' (profile '" +
                                   without->config.profile + "') has no " + key + " while part '" +
                                   with->config.prefix + "' (profile '" + with->config.profile +
                                   "') has: per-joint values are concatenated, give them in "
                                   "every part or in none");
    }
    out_[key] = values;
  }

  void composeCapsules(const char* key) {
    YAML::Node capsules(YAML::NodeType::Sequence);
    for (const Part& part : parts_) {
      const Node list = part.profile[key];
      for (size_t i = 0; i < list.size(); ++i) {
        YAML::Node capsule = YAML::Clone(list[i].yaml());
        const std::string frame = list[i].get<std::string>("frame");
        const std::string name = list[i].has("name") ? list[i].get<std::string>("name") : frame;
        capsule["name"] = part.config.prefix + name;
        capsule["frame"] = part.config.prefix + frame;
        capsules.push_back(capsule);
      }
    }
    if (capsules.size() > 0) out_[key] = capsules;
  }

  // The parts' own pairs, the pairs between parts, then the composed profile's own.
  void composePairs() {
    YAML::Node pairs(YAML::NodeType::Sequence);
    for (const Part& part : parts_)
      appendPairs(part.profile[kPairsKey], part.config.prefix, &pairs);
    for (size_t i = 0; i < parts_.size(); ++i) {
      for (size_t j = i + 1; j < parts_.size(); ++j) crossPairs(parts_[i], parts_[j], &pairs);
    }
    appendPairs(composite_[kPairsKey], "", &pairs);
    if (pairs.size() > 0) out_[kPairsKey] = pairs;
  }

  static std::vector<std::string> crossNames(const Part& part) {
    if (part.config.cross_collision) return *part.config.cross_collision;
    std::vector<std::string> names = part.capsules;
    names.insert(names.end(), part.fixed.begin(), part.fixed.end());
    return names;
  }

  static void crossPairs(const Part& a, const Part& b, YAML::Node* pairs) {
    for (const std::string& first : crossNames(a)) {
      for (const std::string& second : crossNames(b)) {
        if (contains(a.fixed, first) && contains(b.fixed, second)) continue;  // bases never move
        YAML::Node pair(YAML::NodeType::Sequence);
        pair.push_back(a.config.prefix + first);
        pair.push_back(b.config.prefix + second);
        pairs->push_back(pair);
      }
    }
  }

  void composeServo() {
    YAML::Node joints(YAML::NodeType::Sequence), limits(YAML::NodeType::Sequence);
    std::optional<std::string> bandwidth;
    const Part* first = nullptr;
    for (const Part& part : parts_) {
      const Node servo = part.profile[kServoKey];
      if (!servo.isDefined()) continue;
      for (const std::string& key : servo.keys()) {
        if (key != "joints" && key != "bandwidth" && key != "acceleration_limits") {
          servo[key].fail("robot composition does not know how to combine key '" + key + "'");
        }
      }
      for (const std::string& joint : servo.getStrings("joints"))
        joints.push_back(part.config.prefix + joint);
      for (double limit : servo.getVector("acceleration_limits")) limits.push_back(limit);
      const std::string written =
          servo.has("bandwidth") ? servo["bandwidth"].as<std::string>() : "";
      if (first != nullptr && written != *bandwidth) {
        servo["bandwidth"].fail("the velocity servo bandwidth differs from part '" +
                                first->config.prefix + "' ('" + *bandwidth + "' vs '" + written +
                                "'): a composed robot has one");
      }
      first = &part;
      bandwidth = written;
    }
    if (first == nullptr) return;
    YAML::Node servo(YAML::NodeType::Map);
    servo["joints"] = joints;
    if (!bandwidth->empty()) servo["bandwidth"] = *bandwidth;
    servo["acceleration_limits"] = limits;
    out_[kServoKey] = servo;
  }

  const Node& composite_;
  std::vector<Part> parts_;
  YAML::Node out_{YAML::NodeType::Map};
};

}  // namespace

bool isComposedProfile(const YAML::Node& profile) {
  return profile.IsMap() && profile[kComposeKey].IsDefined() && !profile[kComposeKey].IsNull();
}

std::vector<RobotPartConfig> robotParts(const Node& composite) {
  const Node list = composite[kComposeKey];
  if (!list.isSequence() || list.size() == 0) {
    list.fail("expected a non-empty list of parts {profile, prefix, base}, got " +
              describe(list.yaml()));
  }
  std::vector<RobotPartConfig> parts;
  std::set<std::string> prefixes, groups;
  for (size_t i = 0; i < list.size(); ++i) {
    RobotPartConfig part = load<RobotPartConfig>(list[i]);
    if (!prefixes.insert(part.prefix).second) {
      list[i]["prefix"].fail("prefix '" + part.prefix + "' is used by an earlier part");
    }
    if (!groups.insert(part.group).second) {
      list[i].fail("joint group '" + part.group + "' is used by an earlier part");
    }
    parts.push_back(std::move(part));
  }
  return parts;
}

std::string partProfileFile(const Node& composite, size_t index, const std::string& profile) {
  const std::string dir = directoryOf(composite[kComposeKey].source());
  const std::string file = profile + ".yaml";
  std::vector<std::string> candidates{dir + "/" + file, dir + "/robots/" + file};
  const char* env = std::getenv("JOLT_CONFIG_DIR");
  if (env != nullptr && env[0] != '\0') candidates.push_back(std::string(env) + "/robots/" + file);
  candidates.push_back(std::string(JOLT_DEFAULT_CONFIG_DIR) + "/robots/" + file);
  for (const std::string& candidate : candidates) {
    if (fileExists(candidate)) return candidate;
  }
  composite[kComposeKey][index]["profile"].fail(
      "unknown robot profile '" + profile + "' (no " + file + " next to the composed profile, " +
      "nor robots/" + file + " in $JOLT_CONFIG_DIR or " + JOLT_DEFAULT_CONFIG_DIR + ")");
}

YAML::Node composeRobotProfile(const Node& composite) { return Composer(composite).compose(); }

}  // namespace jolt::config

// Task and constraint kinds that register themselves under their YAML `type:` name (mc_rtc's
// register_load_function). A kind is one file (jolt/control/kinds/<kind>.h + .cc) holding
//   - its class (a Task or a Constraint),
//   - one typed config struct with its defaults and a Serialize (jolt/config/archive.h) that
//     declares every key once, with its range,
//   - a factory from that config to the object(s), registered by one line:
//       JOLT_REGISTER_TASK_KIND("ee_pose", EndEffectorPoseTaskConfig, buildEndEffectorPoseTask);
//   - its own phase-setting and planner-target decoding (Task::makeGoal, Task::decodeTarget).
// The YAML builder (jolt/control/yaml/controller_config.h) looks a kind up by its `type:`, reads
// its config with the one generic loader and calls the factory; the sequencer, the controller
// node and the planner only see the Task / Constraint interfaces. Nothing here knows any kind.
//
// Registration happens during static initialisation; the kinds library is linked whole (CMake
// WHOLE_ARCHIVE) so that no registration is dropped by the linker.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/control/constraint.h"
#include "jolt/control/task.h"
#include "jolt/model/model.h"
#include "jolt/model/robot_profile.h"
#include "jolt/scene/scene.h"

namespace jolt::control {

class QpController;

// A kind's config, type-erased for the registry.
class KindConfig {
 public:
  virtual ~KindConfig() = default;
  virtual void serialize(config::Archive* archive) = 0;
};

template <class Config>
class KindConfigOf final : public KindConfig {
 public:
  void serialize(config::Archive* archive) override { value.Serialize(archive); }
  Config value;
};

// What a factory gets besides its config.
struct KindBuildContext {
  const model::Model* model = nullptr;
  const model::RobotProfile* robot = nullptr;  // the scenario's robot profile (never null)
  QpController* controller = nullptr;          // e.g. contact points a constraint declares
  std::string name;                            // the entry's name in `tasks` / `constraints`
  ConfigOrigin origin;                         // the entry's file and key path
  // The joint acceleration limits the QP enforces [rad/s^2] (the braking of the position and
  // velocity limits respects them).
  Eigen::VectorXd acceleration_limits;
  // The scenario's scene declaration (objects a kind may default from, e.g. the obstacles of
  // `collision`); null when the scenario declares none.
  const scene::Scene* scene = nullptr;
};

using TaskFactory =
    std::function<std::unique_ptr<Task>(const KindConfig&, const KindBuildContext&)>;
using ConstraintFactory = std::function<std::vector<std::unique_ptr<Constraint>>(
    const KindConfig&, const KindBuildContext&)>;

struct TaskKindInfo {
  std::string type;
  std::function<std::unique_ptr<KindConfig>()> make_config;
  TaskFactory build;
};

struct ConstraintKindInfo {
  std::string type;
  std::function<std::unique_ptr<KindConfig>()> make_config;
  ConstraintFactory build;
};

class KindRegistry {
 public:
  static KindRegistry& global();

  // std::logic_error on a type registered twice.
  void add(TaskKindInfo info);
  void add(ConstraintKindInfo info);
  const TaskKindInfo* task(const std::string& type) const;
  const ConstraintKindInfo* constraint(const std::string& type) const;
  std::vector<std::string> taskTypes() const;
  std::vector<std::string> constraintTypes() const;

 private:
  std::map<std::string, TaskKindInfo> tasks_;
  std::map<std::string, ConstraintKindInfo> constraints_;
};

// `build(const Config&, const KindBuildContext&) -> std::unique_ptr<Task>`.
template <class Config, class Build>
bool registerTaskKind(const char* type, Build build) {
  TaskKindInfo info;
  info.type = type;
  info.make_config = [] { return std::make_unique<KindConfigOf<Config>>(); };
  info.build = [build](const KindConfig& config, const KindBuildContext& context) {
    return build(static_cast<const KindConfigOf<Config>&>(config).value, context);
  };
  KindRegistry::global().add(std::move(info));
  return true;
}

// `build(const Config&, const KindBuildContext&) -> std::vector<std::unique_ptr<Constraint>>`
// (a kind may make several constraints from one entry, e.g. one per expected contact).
template <class Config, class Build>
bool registerConstraintKind(const char* type, Build build) {
  ConstraintKindInfo info;
  info.type = type;
  info.make_config = [] { return std::make_unique<KindConfigOf<Config>>(); };
  info.build = [build](const KindConfig& config, const KindBuildContext& context) {
    return build(static_cast<const KindConfigOf<Config>&>(config).value, context);
  };
  KindRegistry::global().add(std::move(info));
  return true;
}

// One constraint as a factory's result.
template <class C>
std::vector<std::unique_ptr<Constraint>> single(std::unique_ptr<C> constraint) {
  std::vector<std::unique_ptr<Constraint>> result;
  result.push_back(std::move(constraint));
  return result;
}

// The frame `name` of the model; FieldError(field, "unknown frame: ...") otherwise.
int frameIdOrThrow(const model::Model& model, const std::string& name,
                   const std::string& field = "frame");

}  // namespace jolt::control

#define JOLT_KIND_CONCAT_INNER(a, b) a##b
#define JOLT_KIND_CONCAT(a, b) JOLT_KIND_CONCAT_INNER(a, b)
// The one line that registers a kind (in the kind's own .cc).
#define JOLT_REGISTER_TASK_KIND(type, Config, build)                               \
  [[maybe_unused]] static const bool JOLT_KIND_CONCAT(jolt_task_kind_, __LINE__) = \
      ::jolt::control::registerTaskKind<Config>(type, build)
#define JOLT_REGISTER_CONSTRAINT_KIND(type, Config, build)                               \
  [[maybe_unused]] static const bool JOLT_KIND_CONCAT(jolt_constraint_kind_, __LINE__) = \
      ::jolt::control::registerConstraintKind<Config>(type, build)

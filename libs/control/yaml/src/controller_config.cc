#include "jolt/control/yaml/controller_config.h"

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "jolt/config/yaml_archive.h"
#include "jolt/control/kind.h"
#include "jolt/control/kinds/collision_avoidance.h"
#include "jolt/control/kinds/joint_acceleration_limit.h"

namespace jolt::control {
namespace {

// Keys every constraint entry has besides its kind's.
constexpr const char* kTypeKey = "type";
constexpr const char* kEnabledKey = "enabled";
constexpr const char* kRelaxableKey = "relaxable";
constexpr double kMaxWeight = 1e12;
constexpr double kMaxTime = 1e9;                // [s]
constexpr double kMaxPositionError = 10.0;      // [m]
constexpr double kMaxOrientationError = 180.0;  // [deg]
constexpr const char* kDefaultPoseTask = "ee_pose";

std::string joined(const std::vector<std::string>& words) {
  std::string text;
  for (const std::string& word : words) text += (text.empty() ? "" : ", ") + word;
  return text;
}

// Reads a kind's config from `node` (its own keys plus `extra`), with the joint count known.
void readKindConfig(const config::Node& node, KindConfig* kind_config, int nv,
                    const std::vector<std::string>& extra) {
  config::YamlReader reader(node, config::Dimensions{nv});
  kind_config->serialize(&reader);
  reader.checkUnknownKeys(extra);
}

// Runs a factory; its invalid_argument becomes a ConfigError at the entry (or at the field a
// FieldError names).
template <class Build>
auto buildAt(const config::Node& node, Build build) -> decltype(build()) {
  try {
    return build();
  } catch (const FieldError& error) {
    nodeAtField(node, error.field()).fail(error.what());
  } catch (const std::invalid_argument& error) {
    node.fail(error.what());
  }
}

KindBuildContext contextFor(const model::Model& model, const model::RobotProfile& robot,
                            QpController& controller, const std::string& name,
                            const config::Node& node, const Eigen::VectorXd& acceleration) {
  KindBuildContext context;
  context.model = &model;
  context.robot = &robot;
  context.controller = &controller;
  context.name = name;
  context.origin = {node.source(), node.path()};
  context.acceleration_limits = acceleration;
  return context;
}

void addTasks(const model::Model& model, const model::RobotProfile& robot,
              const config::Node& tasks, QpController& controller) {
  if (!tasks.isMap()) tasks.fail("expected a map of task name -> settings");
  const KindRegistry& registry = KindRegistry::global();
  for (const std::string& name : tasks.keys()) {
    const config::Node node = tasks[name];
    const std::string type = node.get<std::string>(kTypeKey);
    const TaskKindInfo* kind = registry.task(type);
    if (!kind) {
      node[kTypeKey].fail("unknown task kind '" + type +
                          "' (known: " + joined(registry.taskTypes()) + ")");
    }
    std::unique_ptr<KindConfig> kind_config = kind->make_config();
    readKindConfig(node, kind_config.get(), model.nv(), {kTypeKey});
    const KindBuildContext context =
        contextFor(model, robot, controller, name, node, Eigen::VectorXd());
    std::unique_ptr<Task> task = buildAt(node, [&] { return kind->build(*kind_config, context); });
    buildAt(node, [&] { controller.addTask(std::move(task)); });
  }
}

// The constraint kind of an entry: its `type`, else its name.
const ConstraintKindInfo& constraintKind(const config::Node& node, const std::string& name) {
  const KindRegistry& registry = KindRegistry::global();
  const std::string type = node.get<std::string>(kTypeKey, name);
  const ConstraintKindInfo* kind = registry.constraint(type);
  if (!kind) {
    const std::string where = node.has(kTypeKey) ? "type" : "";
    const std::string what = "unknown constraint kind '" + type +
                             "' (known: " + joined(registry.constraintTypes()) + ")";
    if (node.has(kTypeKey)) node[kTypeKey].fail(what);
    node.fail(what + "; name the kind with type: <kind>");
  }
  return *kind;
}

// The joint acceleration limits the QP enforces (the entry of kind joint_acceleration, else the
// robot's, else the default): the position and velocity limits brake with them.
Eigen::VectorXd accelerationLimits(const config::Node& constraints,
                                   const model::RobotProfile& robot, int nv) {
  JointAccelerationLimitConfig acceleration;
  if (constraints.isDefined()) {
    for (const std::string& name : constraints.keys()) {
      const config::Node node = constraints[name];
      if (node.get<std::string>(kTypeKey, name) != JointAccelerationLimit::kType) continue;
      config::YamlReader reader(node, config::Dimensions{nv});
      acceleration.Serialize(&reader);
    }
  }
  return acceleration.effectiveLimits(robot, nv);
}

// The robot data the kinds default from: the profile, and without profile capsules the link
// capsules listed by the entry of kind collision (a scenario without a robot profile), so that
// self_collision sees the same capsules as collision.
model::RobotProfile effectiveRobot(const config::Node& constraints,
                                   const model::RobotProfile& robot, int nv) {
  model::RobotProfile effective = robot;
  if (!effective.capsules.empty() || !constraints.isDefined()) return effective;
  for (const std::string& name : constraints.keys()) {
    const config::Node node = constraints[name];
    if (node.get<std::string>(kTypeKey, name) != CollisionAvoidance::kType) continue;
    CollisionAvoidanceConfig collision;
    config::YamlReader reader(node, config::Dimensions{nv});
    collision.Serialize(&reader);
    if (collision.capsules) effective.capsules = *collision.capsules;
  }
  return effective;
}

void addConstraints(const model::Model& model, const model::RobotProfile& profile,
                    const scene::Scene* scene, const config::Node& constraints,
                    QpController& controller) {
  if (!constraints.isMap()) constraints.fail("expected a map of constraint name -> settings");
  const model::RobotProfile robot = effectiveRobot(constraints, profile, model.nv());
  const Eigen::VectorXd acceleration = accelerationLimits(constraints, robot, model.nv());
  for (const std::string& name : constraints.keys()) {
    const config::Node node = constraints[name];
    const ConstraintKindInfo& kind = constraintKind(node, name);
    std::unique_ptr<KindConfig> kind_config = kind.make_config();
    readKindConfig(node, kind_config.get(), model.nv(), {kTypeKey, kEnabledKey, kRelaxableKey});
    const bool enabled = node.get<bool>(kEnabledKey, true);
    KindBuildContext context = contextFor(model, robot, controller, name, node, acceleration);
    context.scene = scene;
    std::vector<std::unique_ptr<Constraint>> built =
        buildAt(node, [&] { return kind.build(*kind_config, context); });
    for (std::unique_ptr<Constraint>& constraint : built) {
      constraint->setEnabled(enabled);
      if (node.has(kRelaxableKey)) constraint->setRelaxable(node.get<bool>(kRelaxableKey));
      buildAt(node, [&] { controller.addConstraint(std::move(constraint)); });
    }
  }
}

// --- the sequence ----------------------------------------------------------------------------

struct IkGoalConfig {
  std::string task;
  config::Pose target;
  std::string relative_to;
  std::optional<Eigen::VectorXd> seed;
  void Serialize(config::Archive* a) {
    a->Visit("task", &task, config::Required().nonEmpty());
    a->VisitPose("target", &target, config::Required());
    a->Visit("relative_to", &relative_to, config::NonEmpty());
    a->Visit("seed", &seed, config::FieldSpec{}.sized(config::Dim::kJoints));
  }
};

struct PhaseTaskConfig {
  std::optional<double> weight;
  std::optional<Eigen::VectorXd> target;
  std::optional<IkGoalConfig> ik;
  std::optional<double> duration_s;
  std::optional<std::string> relative_to;
  void Serialize(config::Archive* a) {
    a->Visit("target", &target);
    a->Visit("weight", &weight, config::Range(0.0, kMaxWeight));
    a->Visit("duration_s", &duration_s, config::AtLeast(0.0));
    if (duration_s && !(*duration_s > 0.0)) a->fail("duration_s", "duration_s must be > 0");
    a->Visit("relative_to", &relative_to);
    if (relative_to && relative_to->empty()) a->fail("relative_to", "empty object name");
    a->Visit("ik", &ik);
  }
  PhaseTaskSetting setting(const std::string& task_name) const {
    PhaseTaskSetting result;
    result.task = task_name;
    result.weight = weight;
    result.target = target;
    if (ik) {
      IkGoal goal;
      goal.pose_task = ik->task;
      goal.position = ik->target.position;
      goal.orientation = ik->target.orientation;
      goal.relative_to = ik->relative_to;
      if (ik->seed) goal.seed = *ik->seed;
      result.ik = goal;
    }
    result.duration_s = duration_s.value_or(-1.0);
    result.relative_to = relative_to.value_or("");
    return result;
  }
};

struct CompletionConfig {
  std::optional<double> ee_position_error_below;         // [m]
  std::optional<double> ee_orientation_error_below_deg;  // [deg]
  std::string pose_task = kDefaultPoseTask;
  // Several hands (a composed robot, e.g. left_pose and right_pose): the thresholds hold for
  // every task listed.
  std::optional<std::vector<std::string>> pose_tasks;
  CompletionCriteria criteria;
  void Serialize(config::Archive* a) {
    a->Visit("ee_position_error_below", &ee_position_error_below,
             config::Range(0.0, kMaxPositionError));
    a->Visit("ee_orientation_error_below_deg", &ee_orientation_error_below_deg,
             config::Range(0.0, kMaxOrientationError));
    a->Visit("pose_task", &pose_task, config::NonEmpty());
    a->Visit("pose_tasks", &pose_tasks, config::NonEmpty());
    if (pose_tasks && a->present("pose_task")) {
      a->fail("pose_tasks", "give pose_task or pose_tasks, not both");
    }
    std::optional<double> elapsed;
    a->Visit("elapsed_s", &elapsed, config::Range(0.0, kMaxTime));
    if (elapsed) criteria.elapsed_s = *elapsed;
    a->Visit("impact_detected", &criteria.impact_detected);
    a->Visit("object_seen", &criteria.object_seen);
    a->Visit("settle_s", &criteria.settle_s, config::Range(0.0, kMaxTime));
    a->Visit("timeout_s", &criteria.timeout_s, config::Range(0.0, kMaxTime));
  }
  CompletionCriteria resolved() const {
    CompletionCriteria result = criteria;
    for (const std::string& task : pose_tasks ? *pose_tasks : std::vector<std::string>{pose_task}) {
      if (ee_position_error_below) result.positionErrorBelow(task, *ee_position_error_below);
      if (ee_orientation_error_below_deg) {
        result.orientationErrorBelow(task, *ee_orientation_error_below_deg);
      }
    }
    return result;
  }
};

struct PhaseConfig {
  std::string name;
  std::vector<std::pair<std::string, PhaseTaskConfig>> tasks;
  std::vector<std::string> contacts;
  CompletionConfig until;
  Phase::OnTimeout on_timeout = Phase::OnTimeout::kNext;
  std::string on_impact;
  void Serialize(config::Archive* a) {
    a->Visit("name", &name, config::Required().nonEmpty());
    a->Visit("tasks", &tasks);
    a->Visit("contacts", &contacts);
    a->Visit("until", &until);
    a->VisitChoice("on_timeout", &on_timeout,
                   {{"next", Phase::OnTimeout::kNext},
                    {"stay", Phase::OnTimeout::kStay},
                    {"fail", Phase::OnTimeout::kFail}});
    a->Visit("on_impact", &on_impact);
  }
};

}  // namespace

config::Node nodeAtField(const config::Node& node, const std::string& field) {
  config::Node at = node;
  size_t position = 0;
  while (position < field.size()) {
    if (field[position] == '.') ++position;
    if (field[position] == '[') {
      const size_t close = field.find(']', position);
      at = at[static_cast<size_t>(std::stoul(field.substr(position + 1, close - position - 1)))];
      position = close + 1;
      continue;
    }
    const size_t end = field.find_first_of(".[", position);
    at = at[field.substr(position, end == std::string::npos ? std::string::npos : end - position)];
    position = end == std::string::npos ? field.size() : end;
  }
  return at;
}

model::RobotProfile robotProfileFromConfig(const config::Node& root) {
  // The profile's `mujoco:` section is the simulator's robot, read by the scene
  // (scene::robotFromProfile); the controller does not need it.
  return config::load<model::RobotProfile>(root["robot"], {}, {scene::kRobotProfileKey});
}

ScenarioRobot scenarioRobotFromConfig(const config::Node& root) {
  ScenarioRobot robot;
  robot.profile = robotProfileFromConfig(root);
  const config::Node section = root["controller"];
  const config::Node urdf =
      section.has("robot_urdf") ? section["robot_urdf"] : root["robot"]["urdf"];
  if (!urdf.isDefined()) {
    (section.isDefined() ? section : root)
        .fail("missing required key 'robot_urdf' (or a robot profile with a urdf)");
  }
  robot.urdf = config::resolveAssetPath(urdf.as<std::string>());
  try {
    robot.model = std::make_unique<model::Model>(model::Model::fromUrdfFile(robot.urdf));
  } catch (const std::exception& error) {
    urdf.fail(std::string("cannot load the robot model: ") + error.what());
  }
  try {
    robot.profile.validate(*robot.model);
  } catch (const std::invalid_argument& error) {
    root["robot"].fail(error.what());
  }
  return robot;
}

std::unique_ptr<QpController> buildQpController(const model::Model& model, const config::Node& qp,
                                                const JointHoldGains& fallback_gains,
                                                const model::RobotProfile& robot,
                                                const scene::Scene* scene) {
  QpControllerOptions options;
  config::load(qp, &options, config::Dimensions{model.nv()},
               {"tasks", "constraints", "sequencer_limits"});
  options.fallback_gains = fallback_gains;
  std::unique_ptr<QpController> controller =
      buildAt(qp, [&] { return std::make_unique<QpController>(model, options); });
  const config::Node tasks = qp["tasks"];
  if (!tasks.isDefined()) qp.fail("missing required key 'tasks'");
  addTasks(model, robot, tasks, *controller);
  const config::Node constraints = qp["constraints"];
  if (constraints.isDefined()) addConstraints(model, robot, scene, constraints, *controller);
  return controller;
}

std::vector<ImpactConstraintSettings> impactConstraintsFromConfig(const model::Model& model,
                                                                  const config::Node& node) {
  const ImpactConstraintConfig config =
      config::load<ImpactConstraintConfig>(node, config::Dimensions{model.nv()}, {kEnabledKey});
  return buildAt(node, [&] { return impactConstraintSettings(config, model); });
}

SequencerLimits sequencerLimitsFromConfig(const config::Node& qp) {
  return config::load<SequencerLimits>(qp["sequencer_limits"]);
}

Sequencer sequencerFromConfig(const config::Node& sequence, const QpController& controller,
                              SequencerLimits limits) {
  if (!sequence.isSequence()) sequence.fail("expected a list of phases");
  const config::Dimensions dimensions{controller.model().nv()};
  std::vector<Phase> phases;
  for (size_t p = 0; p < sequence.size(); ++p) {
    const config::Node node = sequence[p];
    const PhaseConfig config = config::load<PhaseConfig>(node, dimensions);
    Phase phase;
    phase.name = config.name;
    for (const auto& [task_name, task_config] : config.tasks) {
      const config::Node entry = node["tasks"][task_name];
      const Task* task = controller.task(task_name);
      if (!task) entry.fail("unknown task '" + task_name + "'");
      PhaseTaskSetting setting = task_config.setting(task_name);
      // The kind checks its setting here, so its errors name the key.
      buildAt(entry, [&] { task->makeGoal(setting, controller); });
      phase.tasks.push_back(std::move(setting));
    }
    phase.contacts = config.contacts;
    phase.until = config.until.resolved();
    phase.on_timeout = config.on_timeout;
    phase.on_impact = config.on_impact;
    phases.push_back(std::move(phase));
  }
  return buildAt(sequence, [&] { return Sequencer(std::move(phases), controller, limits); });
}

}  // namespace jolt::control

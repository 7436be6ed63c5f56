// The `controller.whole_body` section of a scenario (law `whole_body`, docs/wholebody.md): the
// priority levels of the IK, naming the tasks and constraints the scenario declares in
// `controller.qp` (the same kinds as the QP law), and the impedance / admittance / observer
// settings of WholeBodyController.
//
//   controller:
//     law: whole_body
//     qp: {tasks: {...}, constraints: {...}}        # declared as for the QP law
//     whole_body:
//       levels:                                     # highest priority first
//         - {name: limits, constraints: [joint_position, joint_velocity]}
//         - {name: hands, tasks: [right_hand, left_hand]}
//         - {name: posture, tasks: [posture]}
//       impedance: {stiffness: [...], damping: [...], inertia: [...],
//                   external_torque: measured | ignored | inertia_shaping}
//       admittance: {inertia: [3], damping: [3], stiffness: [3]}
//       observer_gain: 500
//       base_external_from_observer: true
//       friction_observer: {bandwidth: 2000, max_correction: 1.0}   # drive_friction_observer.h
//       base_acceleration: commanded | measured                     # whole_body_controller.h
//       null_space: {main_frames: [...], metric: static | dynamic,  # null_space_potentials.h
//                    joint_limits: {gain, margin}, collision: {gain, margin},
//                    manipulability: {gain, frame, rows, joints}}
// Every declared task and constraint must be in exactly one level (a declared one the IK
// ignored would be a silent typo); the constraints' variable bounds hold at every level.
#pragma once

#include <string>
#include <vector>

#include "jolt/config/archive.h"
#include "jolt/qp/hierarchical.h"
#include "jolt/wholebody/whole_body_controller.h"

namespace jolt::wholebody {

struct IkLevelConfig {
  std::string name;
  std::vector<std::string> tasks;
  std::vector<std::string> constraints;
  double damping = qp::kDefaultLevelDamping;

  static constexpr double kMinDamping = 1e-14, kMaxDamping = 1.0;
  void Serialize(config::Archive* a) {
    a->Visit("name", &name, config::Required().nonEmpty());
    a->Visit("tasks", &tasks);
    a->Visit("constraints", &constraints);
    a->Visit("damping", &damping, config::Range(kMinDamping, kMaxDamping));
  }
};

struct WholeBodyConfig {
  std::vector<IkLevelConfig> levels;
  WholeBodyControlConfig control;

  void Serialize(config::Archive* a) {
    a->Visit("levels", &levels, config::Required().nonEmpty());
    control.Serialize(a);
  }
};

}  // namespace jolt::wholebody

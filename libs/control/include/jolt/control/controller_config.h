// Builds a QpController (tasks, constraints, contact points) from the `controller.qp` section
// of a scenario config. Schema in docs/controller.md. Errors are config::ConfigError naming the
// file, key and value.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "jolt/config/config.h"
#include "jolt/control/impact.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/sequencer.h"

namespace jolt::control {

std::unique_ptr<QpController> buildQpController(const model::Model& model,
                                                const config::Node& qp_section,
                                                const JointHoldGains& fallback_gains);

// One expected contact of `controller.qp.constraints.impact` with the shared bounds.
struct ImpactConstraintSettings {
  ExpectedContact contact;
  ImpactBounds bounds;
  // `object: <name>`: contact.normal and contact.surface_point are in that object's frame and
  // the surface follows its OBJECT_POSE (ImpactConstraint::attachToObject).
  std::string object;
};

// Parses `controller.qp.constraints.impact` (schema in docs/impact.md): every contact of
// `contacts` with the joint velocity bounds (default: the URDF velocity limits) and the
// impact-resilience torque bounds (torque_resilience_fraction x effort limits).
std::vector<ImpactConstraintSettings> impactConstraintsFromConfig(const model::Model& model,
                                                                  const config::Node& impact);

// `controller.qp.sequencer_limits` (optional) for the derived trajectory durations.
SequencerLimits sequencerLimitsFromConfig(const config::Node& qp_section);

}  // namespace jolt::control

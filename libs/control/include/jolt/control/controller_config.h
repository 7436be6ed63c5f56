// Builds a QpController (tasks, constraints, contact points) from the `controller.qp` section
// of a scenario config. Schema in docs/controller.md. Errors are config::ConfigError naming the
// file, key and value.
#pragma once

#include <memory>

#include "jolt/config/config.h"
#include "jolt/control/qp_controller.h"
#include "jolt/control/sequencer.h"

namespace jolt::control {

std::unique_ptr<QpController> buildQpController(const model::Model& model,
                                                const config::Node& qp_section,
                                                const JointHoldGains& fallback_gains);

// `controller.qp.sequencer_limits` (optional) for the derived trajectory durations.
SequencerLimits sequencerLimitsFromConfig(const config::Node& qp_section);

}  // namespace jolt::control

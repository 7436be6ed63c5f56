// The viewer draws the controller's obstacles and the minimum clearance with the shared monitor
// (jolt/control/yaml/clearance_monitor.h; the log tools use it too).
#pragma once

#include "jolt/control/yaml/clearance_monitor.h"

namespace jolt::viewer {
using control::Clearance;
using control::ClearanceMonitor;
}  // namespace jolt::viewer

// Shared fixture of the whole-body scenario tests: one scenario's simulator (jolt::sim, its drive
// gate) and controller node (memq://) in lock-step in one process, the way jolt-sim and
// jolt-controller run it over LCM.
#pragma once

#include <optional>
#include <set>
#include <string>

#include "controller_node.h"
#include "sim_node.h"

namespace jolt::test_assets {

class LockstepRun {
 public:
  explicit LockstepRun(const config::Node& root)
      : simulator_(sim_node::parseConfig(root).sim),
        gate_(simulator_.limits(), sim::GatePolicy{}, simulator_.velocityServos()),
        bus_("memq://"),
        controller_(root, bus_) {
    for (const model::Frame& frame : controller_.model().frames()) robot_bodies_.insert(frame.name);
  }

  // One cycle: the controller's command for the current state, applied for one physics step.
  // Returns false, stepping nothing, when the controller gave no command for it.
  bool step() {
    state_ = sim_node::toMessage(simulator_.state());
    command_ = controller_.onState(state_);
    if (!command_) return false;
    gate_.offer(sim_node::fromMessage(*command_), simulator_.seq());
    simulator_.step(gate_.decide(simulator_.seq(), simulator_.state().q, simulator_.state().qd));
    return true;
  }

  // SIM_TRUTH contacts of the last step touching a robot body (with anything), and between two
  // robot bodies (self, arm-arm).
  int robotContacts(std::string* first = nullptr) const { return countContacts(false, first); }
  int robotRobotContacts(std::string* first = nullptr) const { return countContacts(true, first); }

  sim::Simulator& simulator() { return simulator_; }
  controller::ControllerNode& controller() { return controller_; }
  // The state the last step() started from, and the command it applied.
  const jolt_msgs::robot_state_t& state() const { return state_; }
  const std::optional<jolt_msgs::robot_command_t>& command() const { return command_; }

 private:
  int countContacts(bool both_robot, std::string* first = nullptr) const {
    int contacts = 0;
    for (const sim::ContactInfo& contact : simulator_.truth().contacts) {
      const bool one = robot_bodies_.count(contact.body1) > 0;
      const bool two = robot_bodies_.count(contact.body2) > 0;
      if (both_robot ? (one && two) : (one || two)) {
        ++contacts;
        if (first && first->empty()) *first = contact.body1 + "/" + contact.body2;
      }
    }
    return contacts;
  }

  sim::Simulator simulator_;
  sim::CommandGate gate_;
  lcmio::Bus bus_;
  controller::ControllerNode controller_;
  std::set<std::string> robot_bodies_;
  jolt_msgs::robot_state_t state_{};
  std::optional<jolt_msgs::robot_command_t> command_;
};

}  // namespace jolt::test_assets

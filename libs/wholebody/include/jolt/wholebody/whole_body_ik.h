// Whole-body inverse kinematics by strict-priority hierarchical QP (seed 003 section 2.2.1):
// the controller's task and constraint kinds (jolt/control/kinds), arranged in priority levels,
// solved at the acceleration level on the REFERENCE state, whose integration gives the joint
// references q_d, qd_d, qdd_d of the joint impedance (joint_impedance.h).
//
// Each cycle, at the reference state (q_d, qd_d) (not the measured one: a push the impedance
// yields to must not be fed back into the reference, or the robot would not be compliant):
//   - every task of level k gives rows  sqrt(w) J qdd ~ sqrt(w) (desired - Jdot qd)  (task.h),
//   - every constraint of level k gives inequality rows l <= A qdd <= u,
//   - the constraints' variable bounds (joint position / velocity / acceleration limits) hold
//     at EVERY level (they are hard, whatever level the constraint is listed in),
// jolt::qp::HierarchicalSolver solves the levels lexicographically (warm-started), and
//   qd_d += qdd_d dt,  q_d += qd_d dt   (semi-implicit Euler, as the QP's limit rows assume).
// Variables: qdd only (no contact-force weights: tasks and constraints see no contacts).
//
// Level failures: when a level's solve fails the levels above it still hold (the hierarchy
// keeps their solution, see hierarchical.h); when level 0 fails the reference stops in one step
// (qdd_d = -qd_d / dt) and result() says why.
// Allocation: none per cycle after construction, provided the kinds' update()s do not allocate.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "jolt/control/constraint.h"
#include "jolt/control/context.h"
#include "jolt/control/task.h"
#include "jolt/model/algorithms.h"
#include "jolt/model/model.h"
#include "jolt/qp/hierarchical.h"

namespace jolt::wholebody {

// One priority level (0 = highest). The tasks and constraints are owned by the caller and
// outlive the IK.
struct IkLevel {
  std::string name;
  std::vector<control::Task*> tasks;
  std::vector<control::Constraint*> constraints;
  double damping = qp::kDefaultLevelDamping;
};

class WholeBodyIk {
 public:
  // Throws std::invalid_argument for an empty level, a null entry, a task or constraint listed
  // twice (named), or dt <= 0.
  WholeBodyIk(const model::Model& model, std::vector<IkLevel> levels, double dt);

  int numLevels() const { return static_cast<int>(levels_.size()); }
  const std::vector<IkLevel>& levels() const { return levels_; }

  // Starts the reference at a state (usually the measured one) and forgets the warm starts.
  void reset(const Eigen::Ref<const Eigen::VectorXd>& q,
             const Eigen::Ref<const Eigen::VectorXd>& qd);
  // One control period at `time` [s]; returns the solve's result (status, per-level errors).
  const qp::HierarchicalResult& step(double time);

  const Eigen::VectorXd& q() const { return q_; }      // q_d
  const Eigen::VectorXd& qd() const { return qd_; }    // qd_d
  const Eigen::VectorXd& qdd() const { return qdd_; }  // qdd_d
  const model::Data& data() const { return data_; }    // the model at the reference state
  const qp::HierarchicalResult& result() const { return solver_.result(); }

 private:
  void fillLevel(int k);

  const model::Model* model_;
  std::vector<IkLevel> levels_;
  double dt_;
  model::Data data_;
  control::ControlContext context_;
  control::BoundSet bounds_;
  qp::HierarchicalProblem problem_;
  qp::HierarchicalSolver solver_;
  Eigen::VectorXd q_, qd_, qdd_;
};

}  // namespace jolt::wholebody

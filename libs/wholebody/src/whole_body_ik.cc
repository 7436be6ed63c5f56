#include "jolt/wholebody/whole_body_ik.h"

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

namespace jolt::wholebody {
namespace {

std::vector<qp::LevelShape> shapesOf(const std::vector<IkLevel>& levels) {
  std::vector<qp::LevelShape> shapes;
  for (const IkLevel& level : levels) {
    qp::LevelShape shape;
    for (const control::Task* task : level.tasks) shape.num_equality_rows += task->dimension();
    for (const control::Constraint* constraint : level.constraints) {
      shape.num_inequality_rows += constraint->numRows();
    }
    shapes.push_back(shape);
  }
  return shapes;
}

std::vector<IkLevel> validated(std::vector<IkLevel> levels) {
  std::set<const void*> seen;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const IkLevel& level = levels[k];
    const std::string where = "whole-body IK: level " + std::to_string(k) + " '" + level.name + "'";
    if (level.tasks.empty() && level.constraints.empty()) {
      throw std::invalid_argument(where + " has no task and no constraint");
    }
    for (const control::Task* task : level.tasks) {
      if (!task) throw std::invalid_argument(where + ": a null task");
      if (!seen.insert(task).second) {
        throw std::invalid_argument(where + ": task '" + task->name() + "' is listed twice");
      }
    }
    for (const control::Constraint* constraint : level.constraints) {
      if (!constraint) throw std::invalid_argument(where + ": a null constraint");
      if (!seen.insert(constraint).second) {
        throw std::invalid_argument(where + ": constraint '" + constraint->name() +
                                    "' is listed twice");
      }
    }
  }
  return levels;
}

}  // namespace

WholeBodyIk::WholeBodyIk(const model::Model& model, std::vector<IkLevel> levels, double dt)
    : model_(&model),
      levels_(validated(std::move(levels))),
      dt_(dt),
      data_(model),
      problem_(model.nv(), shapesOf(levels_)),
      solver_(model.nv(), shapesOf(levels_)) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("whole-body IK: dt is " + std::to_string(dt));
  }
  const int n = model.nv();
  context_.model = &model;
  context_.data = &data_;
  context_.dt = dt;
  context_.contact_torque_map = Eigen::MatrixXd::Zero(n, 0);
  bounds_.reset(n);
  for (int k = 0; k < numLevels(); ++k) {
    problem_.levels[k].name = levels_[k].name;
    problem_.levels[k].damping = levels_[k].damping;
  }
  q_ = Eigen::VectorXd::Zero(n);
  qd_ = Eigen::VectorXd::Zero(n);
  qdd_ = Eigen::VectorXd::Zero(n);
}

void WholeBodyIk::reset(const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& qd) {
  if (q.size() != model_->nv() || qd.size() != model_->nv() || !q.allFinite() || !qd.allFinite()) {
    throw std::invalid_argument("whole-body IK: reset needs finite q and qd of size " +
                                std::to_string(model_->nv()));
  }
  q_ = q;
  qd_ = qd;
  qdd_.setZero();
  solver_.resetWarmStart();
}

void WholeBodyIk::fillLevel(int k) {
  qp::Level& out = problem_.levels[k];
  int row = 0;
  for (control::Task* task : levels_[k].tasks) {
    task->update(context_);
    const int m = task->dimension();
    out.A.middleRows(row, m) = task->rowWeights().cwiseSqrt().asDiagonal() * task->jacobian();
    out.b.segment(row, m) =
        task->rowWeights().cwiseSqrt().cwiseProduct(task->desired() - task->bias());
    row += m;
  }
  out.C.setZero();
  out.l.setConstant(-control::kInfinity);
  out.u.setConstant(control::kInfinity);
  row = 0;
  for (control::Constraint* constraint : levels_[k].constraints) {
    const int m = constraint->numRows();
    constraint->update(context_, out.C.middleRows(row, m), out.l.segment(row, m),
                       out.u.segment(row, m), bounds_);
    row += m;
  }
}

const qp::HierarchicalResult& WholeBodyIk::step(double time) {
  model::update(*model_, data_, q_, qd_);
  context_.time = time;
  bounds_.reset(model_->nv());
  for (int k = 0; k < numLevels(); ++k) fillLevel(k);
  problem_.x_lower = bounds_.lower();
  problem_.x_upper = bounds_.upper();
  const qp::HierarchicalResult& result = solver_.solve(problem_);
  if (result.failed_level == 0) {
    qdd_ = -qd_ / dt_;  // nothing holds: stop the reference
  } else {
    qdd_ = result.x;
  }
  qd_ += qdd_ * dt_;
  q_ += qd_ * dt_;
  return result;
}

}  // namespace jolt::wholebody

#include "jolt/model/model.h"

#include <string>

namespace jolt::model {
namespace {

template <typename Items>
int FindByName(const Items& items, std::string_view name, const char* kind) {
  for (int i = 0; i < static_cast<int>(items.size()); ++i) {
    if (items[i].name == name) return i;
  }
  std::string known;
  for (const auto& item : items) known += (known.empty() ? "" : ", ") + item.name;
  throw std::out_of_range("no " + std::string(kind) + " named '" + std::string(name) +
                          "'; known: " + known);
}

}  // namespace

int Model::jointId(std::string_view name) const { return FindByName(joints_, name, "joint"); }

int Model::frameId(std::string_view name) const { return FindByName(frames_, name, "frame"); }

Eigen::VectorXd Model::lowerPositionLimits() const {
  Eigen::VectorXd out(nq());
  for (int i = 0; i < nq(); ++i) out[i] = joints_[i].limits.lower;
  return out;
}

Eigen::VectorXd Model::upperPositionLimits() const {
  Eigen::VectorXd out(nq());
  for (int i = 0; i < nq(); ++i) out[i] = joints_[i].limits.upper;
  return out;
}

Eigen::VectorXd Model::velocityLimits() const {
  Eigen::VectorXd out(nq());
  for (int i = 0; i < nq(); ++i) out[i] = joints_[i].limits.velocity;
  return out;
}

Eigen::VectorXd Model::effortLimits() const {
  Eigen::VectorXd out(nq());
  for (int i = 0; i < nq(); ++i) out[i] = joints_[i].limits.effort;
  return out;
}

double Model::totalMass() const {
  double mass = base_mass_;
  for (const auto& inertia : inertias_) mass += inertia.mass;
  return mass;
}

}  // namespace jolt::model

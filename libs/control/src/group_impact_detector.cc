#include "jolt/control/group_impact_detector.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace jolt::control {

GroupImpactDetector::GroupImpactDetector(std::vector<ImpactGroup> groups, int nv)
    : groups_(std::move(groups)), nv_(nv) {
  if (groups_.empty() || static_cast<int>(groups_.size()) > kMaxGroups) {
    throw std::invalid_argument("impact groups: " + std::to_string(groups_.size()) +
                                " groups, expected 1 to " + std::to_string(kMaxGroups));
  }
  std::vector<int> owner(nv, -1);
  for (int g = 0; g < numGroups(); ++g) {
    const ImpactGroup& group = groups_[g];
    const std::string where = "impact group '" + group.name + "': ";
    if (group.joints.empty()) throw std::invalid_argument(where + "no joints");
    if (!(group.threshold > 0.0) || !std::isfinite(group.threshold)) {
      throw std::invalid_argument(where + "threshold " + std::to_string(group.threshold) +
                                  " is not > 0");
    }
    for (int joint : group.joints) {
      if (joint < 0 || joint >= nv) {
        throw std::invalid_argument(where + "joint index " + std::to_string(joint) +
                                    " is not in [0, " + std::to_string(nv) + ")");
      }
      if (owner[joint] >= 0) {
        throw std::invalid_argument(where + "joint index " + std::to_string(joint) +
                                    " is also in group '" + groups_[owner[joint]].name + "'");
      }
      owner[joint] = g;
    }
  }
  detection_time_.resize(groups_.size());
  norm_.resize(groups_.size());
  reset();
}

void GroupImpactDetector::reset() {
  detected_.reset();
  std::fill(detection_time_.begin(), detection_time_.end(),
            std::numeric_limits<double>::quiet_NaN());
  std::fill(norm_.begin(), norm_.end(), 0.0);
}

const GroupImpactDetector::Detected& GroupImpactDetector::update(
    double t, const Eigen::Ref<const Eigen::VectorXd>& residual) {
  if (residual.size() != nv_) {
    throw std::invalid_argument("impact groups: residual of size " +
                                std::to_string(residual.size()) + ", expected " +
                                std::to_string(nv_));
  }
  for (int g = 0; g < numGroups(); ++g) {
    double squared = 0.0;
    for (int joint : groups_[g].joints) squared += residual[joint] * residual[joint];
    norm_[g] = std::sqrt(squared);
    if (!detected_[g] && norm_[g] > groups_[g].threshold) {
      detected_[g] = true;
      detection_time_[g] = t;
    }
  }
  return detected_;
}

}  // namespace jolt::control

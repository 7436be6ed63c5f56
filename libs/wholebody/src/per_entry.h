// Config vectors with one entry per joint of a group, checked once for every wholebody config.
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

namespace jolt::wholebody {

// `values` as a vector of `expected` entries in [lo, hi]; std::invalid_argument naming
// "<owner>: <key> has N entries, expected M (one per <entry>)" or "<owner>: <key>[i] is v".
inline Eigen::VectorXd perEntry(const char* owner, const char* entry,
                                const std::vector<double>& values, const char* key, int expected,
                                double lo, double hi) {
  if (static_cast<int>(values.size()) != expected) {
    throw std::invalid_argument(std::string(owner) + ": " + key + " has " +
                                std::to_string(values.size()) + " entries, expected " +
                                std::to_string(expected) + " (one per " + entry + ")");
  }
  for (int i = 0; i < expected; ++i) {
    if (!(values[i] >= lo && values[i] <= hi)) {
      throw std::invalid_argument(std::string(owner) + ": " + key + "[" + std::to_string(i) +
                                  "] is " + std::to_string(values[i]) + " (must be in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "])");
    }
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), expected);
}

}  // namespace jolt::wholebody

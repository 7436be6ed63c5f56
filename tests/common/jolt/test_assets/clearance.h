// Clearance between the Panda's MuJoCo collision geoms and the (visual-only) obstacle sphere of
// the scene, shared by the lock-step controller and governor tests.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <algorithm>
#include <limits>
#include <string>

#include "jolt/collision/distance.h"

namespace jolt::test_assets {

// Smallest signed distance between the robot's collision geoms (as MuJoCo places them) and the
// obstacle sphere (a visual-only geom: a violation shows as a negative distance).
inline double obstacleClearance(const mjModel* m, const mjData* d) {
  const int sphere = mj_name2id(m, mjOBJ_GEOM, "obstacle");
  const Eigen::Vector3d center(d->geom_xpos[3 * sphere], d->geom_xpos[3 * sphere + 1],
                               d->geom_xpos[3 * sphere + 2]);
  const double radius = m->geom_size[3 * sphere];
  double clearance = std::numeric_limits<double>::infinity();
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    if (!name) continue;
    const std::string geom = name;
    if (geom.rfind("panda", 0) != 0 && geom != "impact_pad") continue;
    const Eigen::Vector3d position(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                                   d->geom_xpos[3 * g + 2]);
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> rotation(d->geom_xmat +
                                                                                  9 * g);
    const double* size = m->geom_size + 3 * g;
    double distance = std::numeric_limits<double>::infinity();
    if (m->geom_type[g] == mjGEOM_CAPSULE) {
      const Eigen::Vector3d axis = rotation.col(2) * size[1];
      distance = collision::distance(collision::Capsule{position - axis, position + axis, size[0]},
                                     collision::Sphere{center, radius},
                                     std::numeric_limits<double>::infinity())
                     .distance;
    } else if (m->geom_type[g] == mjGEOM_BOX) {
      const Eigen::Vector3d local = rotation.transpose() * (center - position);
      const Eigen::Vector3d outside =
          (local.cwiseAbs() - Eigen::Vector3d(size[0], size[1], size[2])).cwiseMax(0.0);
      distance = outside.norm() - radius;
    } else {
      continue;
    }
    clearance = std::min(clearance, distance);
  }
  return clearance;
}

}  // namespace jolt::test_assets

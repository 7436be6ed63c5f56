#include "jolt/collision/distance.h"

#include <ccd/ccd.h>
#include <ccd/vec3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace jolt::collision {
namespace {

constexpr double kTiny = 1e-12;

[[noreturn]] void invalid(const std::string& what, const std::string& detail) {
  throw std::invalid_argument(what + ": " + detail);
}

void requireFinite(const Eigen::Vector3d& v, const std::string& what, const char* field) {
  if (!v.allFinite()) {
    std::ostringstream message;
    message << field << " is not finite: [" << v.transpose() << "]";
    invalid(what, message.str());
  }
}

void requireRadius(double radius, const std::string& what) {
  if (!std::isfinite(radius) || radius < 0.0) {
    invalid(what, "radius must be finite and >= 0, got " + std::to_string(radius));
  }
}

// Unit vector from `from` to `to`, or +z when they coincide (any direction is a valid normal
// then; +z keeps the result deterministic).
Eigen::Vector3d unitOr(const Eigen::Vector3d& to, const Eigen::Vector3d& from, double* length) {
  const Eigen::Vector3d difference = to - from;
  *length = difference.norm();
  if (*length < kTiny) return Eigen::Vector3d::UnitZ();
  return difference / *length;
}

// Distance between two balls around points on the robot and on the obstacle.
DistanceResult ballToBall(const Eigen::Vector3d& robot_center, double robot_radius,
                          const Eigen::Vector3d& obstacle_center, double obstacle_radius,
                          double influence) {
  DistanceResult result;
  double center_distance = 0.0;
  result.normal = unitOr(robot_center, obstacle_center, &center_distance);
  result.distance = center_distance - robot_radius - obstacle_radius;
  result.within_influence = result.distance <= influence;
  result.robot_point = robot_center - robot_radius * result.normal;
  result.obstacle_point = obstacle_center + obstacle_radius * result.normal;
  return result;
}

// libccd adapters. The capsule is inflated by `inflation` (the influence distance).
struct CcdCapsule {
  Eigen::Vector3d a, b;
  double radius;
};
struct CcdBox {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d center, half_extents;
};

Eigen::Vector3d toEigen(const ccd_vec3_t* v) { return {v->v[0], v->v[1], v->v[2]}; }
void toCcd(const Eigen::Vector3d& e, ccd_vec3_t* v) { ccdVec3Set(v, e.x(), e.y(), e.z()); }

void capsuleSupport(const void* object, const ccd_vec3_t* direction, ccd_vec3_t* support) {
  const auto& capsule = *static_cast<const CcdCapsule*>(object);
  const Eigen::Vector3d dir = toEigen(direction);
  const double norm = dir.norm();
  const Eigen::Vector3d& end = dir.dot(capsule.b - capsule.a) >= 0.0 ? capsule.b : capsule.a;
  toCcd(norm > kTiny ? Eigen::Vector3d(end + capsule.radius * dir / norm) : end, support);
}
void capsuleCenter(const void* object, ccd_vec3_t* center) {
  const auto& capsule = *static_cast<const CcdCapsule*>(object);
  toCcd(0.5 * (capsule.a + capsule.b), center);
}
void boxSupport(const void* object, const ccd_vec3_t* direction, ccd_vec3_t* support) {
  const auto& box = *static_cast<const CcdBox*>(object);
  const Eigen::Vector3d local = box.rotation.transpose() * toEigen(direction);
  Eigen::Vector3d corner;
  for (int i = 0; i < 3; ++i)
    corner[i] = local[i] >= 0.0 ? box.half_extents[i] : -box.half_extents[i];
  toCcd(box.center + box.rotation * corner, support);
}
void boxCenter(const void* object, ccd_vec3_t* center) {
  toCcd(static_cast<const CcdBox*>(object)->center, center);
}

}  // namespace

double closestPointOnSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double length_squared = ab.squaredNorm();
  if (length_squared < kTiny) return 0.0;
  return std::clamp((p - a).dot(ab) / length_squared, 0.0, 1.0);
}

// Ericson, Real-Time Collision Detection, 5.1.9 (clamped closest points of two segments).
void closestPointsSegmentSegment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                 const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, double* s,
                                 double* t) {
  const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  if (a < kTiny && e < kTiny) {
    *s = *t = 0.0;
    return;
  }
  if (a < kTiny) {
    *s = 0.0;
    *t = std::clamp(f / e, 0.0, 1.0);
    return;
  }
  const double c = d1.dot(r);
  if (e < kTiny) {
    *t = 0.0;
    *s = std::clamp(-c / a, 0.0, 1.0);
    return;
  }
  const double b = d1.dot(d2), denominator = a * e - b * b;
  // Parallel segments (denominator 0): any s works; 0 keeps it deterministic.
  *s = denominator > kTiny ? std::clamp((b * f - c * e) / denominator, 0.0, 1.0) : 0.0;
  *t = (b * *s + f) / e;
  if (*t < 0.0) {
    *t = 0.0;
    *s = std::clamp(-c / a, 0.0, 1.0);
  } else if (*t > 1.0) {
    *t = 1.0;
    *s = std::clamp((b - c) / a, 0.0, 1.0);
  }
}

DistanceResult distance(const Capsule& robot, const Sphere& obstacle, double influence) {
  const double s = closestPointOnSegment(robot.a, robot.b, obstacle.center);
  return ballToBall(robot.a + s * (robot.b - robot.a), robot.radius, obstacle.center,
                    obstacle.radius, influence);
}

DistanceResult distance(const Capsule& robot, const Capsule& obstacle, double influence) {
  double s = 0.0, t = 0.0;
  closestPointsSegmentSegment(robot.a, robot.b, obstacle.a, obstacle.b, &s, &t);
  return ballToBall(robot.a + s * (robot.b - robot.a), robot.radius,
                    obstacle.a + t * (obstacle.b - obstacle.a), obstacle.radius, influence);
}

DistanceResult distance(const Capsule& robot, const HalfSpace& obstacle, double influence) {
  const double height_a = obstacle.normal.dot(robot.a) - obstacle.offset;
  const double height_b = obstacle.normal.dot(robot.b) - obstacle.offset;
  // A segment parallel to the plane touches it along its length: take the midpoint so that the
  // distance Jacobian does not jump between the two ends.
  Eigen::Vector3d lowest;
  if (std::abs(height_a - height_b) < 1e-9) {
    lowest = 0.5 * (robot.a + robot.b);
  } else {
    lowest = height_a < height_b ? robot.a : robot.b;
  }
  DistanceResult result;
  result.normal = obstacle.normal;
  result.distance = std::min(height_a, height_b) - robot.radius;
  result.within_influence = result.distance <= influence;
  result.robot_point = lowest - robot.radius * obstacle.normal;
  result.obstacle_point = result.robot_point - result.distance * obstacle.normal;
  return result;
}

DistanceResult distance(const Capsule& robot, const Box& obstacle, double influence) {
  if (!(influence > 0.0) || !std::isfinite(influence)) {
    throw std::invalid_argument("capsule-box distance: influence must be finite and > 0, got " +
                                std::to_string(influence));
  }
  const CcdCapsule inflated{robot.a, robot.b, robot.radius + influence};
  const CcdBox box{obstacle.pose.linear(), obstacle.pose.translation(), obstacle.half_extents};
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = boxSupport;
  ccd.support2 = capsuleSupport;
  ccd.center1 = boxCenter;
  ccd.center2 = capsuleCenter;
  ccd.max_iterations = 1000;
  ccd.epa_tolerance = 1e-8;
  ccd_real_t depth = 0.0;
  ccd_vec3_t direction, position;
  DistanceResult result;
  // obj1 = box, obj2 = inflated capsule: `direction` is where the capsule must move to separate,
  // i.e. from the obstacle towards the robot.
  if (ccdGJKPenetration(&box, &inflated, &ccd, &depth, &direction, &position) != 0) {
    result.within_influence = false;
    result.distance = std::numeric_limits<double>::infinity();
    return result;
  }
  Eigen::Vector3d normal = toEigen(&direction);
  const double norm = normal.norm();
  normal = norm > kTiny ? Eigen::Vector3d(normal / norm) : Eigen::Vector3d::UnitZ();
  result.within_influence = true;
  result.normal = normal;
  result.distance = influence - depth;
  // The robot point is the capsule's (un-inflated) support point towards the obstacle.
  const Eigen::Vector3d axis = robot.b - robot.a;
  const double along = -normal.dot(axis);
  Eigen::Vector3d end;
  if (std::abs(along) < 1e-9 * std::max(1.0, axis.norm())) {
    end = 0.5 * (robot.a + robot.b);
  } else {
    end = along > 0.0 ? robot.b : robot.a;
  }
  result.robot_point = end - robot.radius * normal;
  result.obstacle_point = result.robot_point - result.distance * normal;
  return result;
}

void validate(const Sphere& sphere, const std::string& what) {
  requireFinite(sphere.center, what, "center");
  requireRadius(sphere.radius, what);
}

void validate(const Capsule& capsule, const std::string& what) {
  requireFinite(capsule.a, what, "end a");
  requireFinite(capsule.b, what, "end b");
  requireRadius(capsule.radius, what);
}

void validate(const Box& box, const std::string& what) {
  requireFinite(box.pose.translation(), what, "position");
  if (!box.pose.linear().allFinite()) invalid(what, "orientation is not finite");
  requireFinite(box.half_extents, what, "half extents");
  if ((box.half_extents.array() <= 0.0).any()) {
    std::ostringstream message;
    message << "half extents must be > 0, got [" << box.half_extents.transpose() << "]";
    invalid(what, message.str());
  }
}

void validate(const HalfSpace& half_space, const std::string& what) {
  requireFinite(half_space.normal, what, "normal");
  if (std::abs(half_space.normal.norm() - 1.0) > 1e-6) {
    invalid(what,
            "normal must be a unit vector, got norm " + std::to_string(half_space.normal.norm()));
  }
  if (!std::isfinite(half_space.offset)) invalid(what, "offset is not finite");
}

}  // namespace jolt::collision

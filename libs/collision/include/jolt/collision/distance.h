// Signed distances between convex primitives, for the controller's collision-avoidance CBF.
//
// libccd 2.1 has GJK/MPR intersection and penetration depth but no separation distance, so
// (design note) pairs without a closed form are handled by inflating the robot shape by the
// influence distance and reading the EPA penetration depth: for convex A, B at distance d < m,
//   depth(A (+) ball(m), B) = m - d,
// which also holds for d < 0 (penetration). Pairs farther than the influence distance report
// "beyond influence" and cost nothing more. Sphere/capsule/half-space pairs use closed forms.
//
// All quantities are in the world frame. The normal points from the obstacle towards the robot
// shape, i.e. it is the gradient of the distance with respect to a translation of the robot
// point: d_dot = normal^T v_robot_point for a static obstacle.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace jolt::collision {

struct Sphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

// Segment [a, b] swept by a ball of `radius` (a == b gives a sphere).
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

// Oriented box: `pose` maps box coordinates to world, half extents along the box axes.
struct Box {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
};

// The free side of a plane: { p : normal^T p >= offset }, normal unit (e.g. a table top).
struct HalfSpace {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double offset = 0.0;
};

struct DistanceResult {
  // False when the shapes are farther apart than the influence distance passed in; the other
  // fields are then unspecified (the caller drops the constraint row).
  bool within_influence = false;
  double distance = 0.0;                                     // signed, < 0 when penetrating [m]
  Eigen::Vector3d robot_point = Eigen::Vector3d::Zero();     // on the robot shape surface
  Eigen::Vector3d obstacle_point = Eigen::Vector3d::Zero();  // on the obstacle surface
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();         // unit, from the obstacle to the robot
};

// Closest points of segments [p0, p1] and [q0, q1] (parameters s, t in [0, 1]).
void closestPointsSegmentSegment(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                 const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, double* s,
                                 double* t);
// Parameter in [0, 1] of the point of [a, b] closest to p.
double closestPointOnSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& p);

// Closed forms. `influence` (>= 0) bounds the distances of interest; pass +inf to always get the
// distance.
DistanceResult distance(const Capsule& robot, const Sphere& obstacle, double influence);
DistanceResult distance(const Capsule& robot, const Capsule& obstacle, double influence);
DistanceResult distance(const Capsule& robot, const HalfSpace& obstacle, double influence);
// libccd (GJK + EPA) on the capsule inflated by `influence` (finite, > 0).
DistanceResult distance(const Capsule& robot, const Box& obstacle, double influence);

// Checks a shape's parameters (finite, radius >= 0, half extents > 0, unit normal); throws
// std::invalid_argument naming `what` and the bad value.
void validate(const Sphere& sphere, const std::string& what);
void validate(const Capsule& capsule, const std::string& what);
void validate(const Box& box, const std::string& what);
void validate(const HalfSpace& half_space, const std::string& what);

}  // namespace jolt::collision

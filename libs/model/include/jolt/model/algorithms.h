// Kinematics and dynamics of a jolt::model::Model, allocation-free after Data is constructed.
//
// Frames and Jacobians are world-aligned: a 6 x nv Jacobian maps qd to [v; w], v the linear
// velocity of the frame origin and w the angular velocity, both in world coordinates.
// Dynamics: tau = M(q) qdd + h(q, qd), h including gravity (as MuJoCo's qfrc_bias).
//
// Typical controller cycle (what bench_model times):
//   update(model, data, q, qd);                    // FK, M, h, gravity, COM, L^T D L of M
//   frameJacobian(model, data, contact, J);       // any number of frames
//   frameJdotQd(model, data, contact);
//   solveM(model, data, MinvJt);                  // M^-1 B without forming M^-1
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "jolt/model/model.h"

namespace jolt::model {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Matrix3Xd = Eigen::Matrix<double, 3, Eigen::Dynamic>;
// Small matrices of at most 6 x 6 live on the stack.
using MatrixUpTo6d = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;

// Workspace and results, sized once for a model and reused between calls. Results are valid
// after the call that computes them (see `computed`); treat the members as read-only.
struct Data {
  explicit Data(const Model& model);

  // Per body, world frame: orientation, origin, joint motion subspace S (spatial, about the
  // world origin: [linear; angular]), spatial velocity and velocity-product acceleration (the
  // spatial acceleration for qdd = 0, without gravity), both about the world origin.
  struct Body {
    Eigen::Matrix3d rotation;
    Eigen::Vector3d position;
    Eigen::Vector3d s_linear, s_angular;
    Eigen::Vector3d v_linear, v_angular;
    Eigen::Vector3d a_linear, a_angular;
    // Spatial inertia about the world origin (mass, first moment m*c, rotational inertia about
    // the origin), of the body alone and of the subtree (composite).
    double mass, composite_mass;
    Eigen::Vector3d first_moment, composite_first_moment;
    Eigen::Matrix3d inertia_origin, composite_inertia_origin;
    Eigen::Vector3d force_linear, force_angular;  // RNEA force / CRBA column force
  };
  std::vector<Body> bodies;

  Eigen::VectorXd q, qd;
  Eigen::MatrixXd mass_matrix;     // M(q), full symmetric
  Eigen::VectorXd bias;            // h(q, qd) = C(q, qd) qd + g(q)
  Eigen::VectorXd gravity_torque;  // g(q)
  Eigen::VectorXd tau;             // result of inverseDynamics
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Matrix3Xd com_jacobian;
  Eigen::MatrixXd factor;   // L^T D L of M (Featherstone): D on the diagonal, L below
  Eigen::MatrixXd minv_jt;  // nv x 6 workspace for operational-space quantities

  enum Stage : std::uint32_t {
    kPositions = 1u << 0,
    kVelocities = 1u << 1,
    kMassMatrix = 1u << 2,  // also composite inertias, gravity_torque, com, com_jacobian
    kBias = 1u << 3,
    kFactor = 1u << 4,
  };
  std::uint32_t computed = 0;
};

// Arguments are validated at the boundary (sizes, NaN/inf): std::invalid_argument naming the
// quantity and the offending value; also std::invalid_argument if `data` was not built for a
// model of this size (Data(model) of another model). Functions reading earlier results throw
// std::logic_error if those were not computed.

// Body and frame placements (positions only, or positions and velocities).
void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q);
void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& qd);

// Everything the controller needs in one pass: FK with velocities, M (CRBA), h (RNEA), g, COM
// and its Jacobian, and the L^T D L factorisation of M.
void update(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
            const Eigen::Ref<const Eigen::VectorXd>& qd);

// Frame quantities; need forwardKinematics (Jdot qd and velocity: with qd) or update first.
Eigen::Isometry3d framePose(const Model& model, const Data& data, int frame);
Vector6d frameVelocity(const Model& model, const Data& data, int frame);  // [v; w]
// J (6 x nv): rows [linear; angular], world-aligned, at the frame origin. Columns of joints
// that do not move the frame are zero.
void frameJacobian(const Model& model, const Data& data, int frame, Eigen::Ref<Matrix6Xd> J);
// Jdot qd: classical acceleration of the frame origin for qdd = 0 ([linear (includes w x v
// terms); angular]), world frame.
Vector6d frameJdotQd(const Model& model, const Data& data, int frame);

// Self-contained dynamics (each runs the kinematics it needs); results also stay in data.
const Eigen::MatrixXd& massMatrix(const Model& model, Data& data,
                                  const Eigen::Ref<const Eigen::VectorXd>& q);
const Eigen::VectorXd& bias(const Model& model, Data& data,
                            const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& qd);
const Eigen::VectorXd& gravity(const Model& model, Data& data,
                               const Eigen::Ref<const Eigen::VectorXd>& q);
// tau = M qdd + h (RNEA).
const Eigen::VectorXd& inverseDynamics(const Model& model, Data& data,
                                       const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& qd,
                                       const Eigen::Ref<const Eigen::VectorXd>& qdd);
// Centre of mass (all links, incl. those fixed to the base) and its 3 x nv Jacobian.
const Eigen::Vector3d& centerOfMass(const Model& model, Data& data,
                                    const Eigen::Ref<const Eigen::VectorXd>& q);
const Matrix3Xd& comJacobian(const Model& model, Data& data,
                             const Eigen::Ref<const Eigen::VectorXd>& q);

// Sparse L^T D L factorisation of data.mass_matrix exploiting the tree (Featherstone, RBDA
// 6.5); update() calls it. Then B <- M^-1 B in place, without forming M^-1.
void factorizeMassMatrix(const Model& model, Data& data);
void solveM(const Model& model, const Data& data, Eigen::Ref<Eigen::MatrixXd> B);

// Rank tolerance of the task-space inversions: they throw std::runtime_error ("rank
// deficient") when the smallest LDLT pivot of J M^-1 J^T is <= kTaskRankTolerance times the
// largest (about 1 / its condition number), i.e. J has lost rank at a singular configuration or
// has dependent rows, instead of returning a huge Lambda dominated by rounding.
inline constexpr double kTaskRankTolerance = 1e-10;

// Operational-space inertia Lambda = (J M^-1 J^T)^-1 for a task Jacobian J with 1..6 rows
// (needs the factorisation). J must have full row rank (see kTaskRankTolerance).
void operationalSpaceInertia(const Model& model, Data& data,
                             const Eigen::Ref<const Eigen::MatrixXd>& J, MatrixUpTo6d& lambda);
// Directional inertia of seed 000 section 6: lambda_h = h^T Lambda_t h, with h the unit hitting
// direction (normalised here) and Lambda_t = (Jv M^-1 Jv^T)^-1 the translational task-space
// inertia, Jv the linear (top three) rows of the frame Jacobian J (3 x nv or 6 x nv).
// Inverts Jv M^-1 Jv^T: throws std::runtime_error at a translational singularity, like
// operationalSpaceInertia.
double directionalInertia(const Model& model, Data& data,
                          const Eigen::Ref<const Eigen::MatrixXd>& J,
                          const Eigen::Vector3d& direction);
// Effective mass along h: 1 / (h^T Lambda_t^-1 h), the mass an impact along h "sees"
// (equals directionalInertia when h is an eigenvector of Lambda_t, smaller otherwise).
// Needs no inversion, so it stays finite near singular configurations (it grows without bound
// only as h approaches the null space of Jv M^-1 Jv^T).
double effectiveMass(const Model& model, Data& data, const Eigen::Ref<const Eigen::MatrixXd>& J,
                     const Eigen::Vector3d& direction);

}  // namespace jolt::model

// Spatial algebra in world coordinates about the world origin (like Pinocchio's "world"
// convention): motion [v; w] with v the velocity of the body point at the world origin, force
// [f; n] with n the moment about the origin. Composite inertias are then plain sums, joint
// motion subspaces need no transforms along the chain, and the Jacobian of any point follows
// from S by a shift. References: Featherstone, Rigid Body Dynamics Algorithms (RBDA), ch. 5
// (RNEA), 6.2 (CRBA), 6.5 (L^T D L factorisation of the tree's mass matrix).
#include <Eigen/Cholesky>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "jolt/model/algorithms.h"

namespace jolt::model {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

void CheckVector(const Eigen::Ref<const Eigen::VectorXd>& v, int expected, const char* quantity) {
  if (v.size() != expected) {
    std::ostringstream message;
    message << quantity << " has size " << v.size() << ", expected " << expected;
    throw std::invalid_argument(message.str());
  }
  for (int i = 0; i < expected; ++i) {
    if (!std::isfinite(v[i])) {
      std::ostringstream message;
      message << quantity << "[" << i << "] = " << v[i] << " is not finite";
      throw std::invalid_argument(message.str());
    }
  }
}

void Require(const Data& data, std::uint32_t stages, const char* what) {
  if ((data.computed & stages) != stages) {
    throw std::logic_error(std::string(what) + " needs earlier results: call " +
                           ((stages & (Data::kFactor | Data::kMassMatrix)) ? "update()"
                            : (stages & Data::kVelocities) ? "forwardKinematics(q, qd)"
                                                           : "forwardKinematics(q)") +
                           " first");
  }
}

// Data is sized for one model; a Data of another model would index out of its buffers.
void CheckData(const Model& model, const Data& data, const char* what) {
  if (static_cast<int>(data.bodies.size()) != model.nq() || data.mass_matrix.rows() != model.nv() ||
      data.minv_jt.rows() != model.nv()) {
    throw std::invalid_argument(std::string(what) + ": Data was built for a model with " +
                                std::to_string(data.bodies.size()) + " bodies, but model '" +
                                model.name() + "' has " + std::to_string(model.nq()) +
                                ": construct Data(model) for this model");
  }
}

void CheckFrame(const Model& model, int frame) {
  if (frame < 0 || frame >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("frame index " + std::to_string(frame) + " out of range [0, " +
                                std::to_string(model.frames().size()) + ")");
  }
}

// Rotation of the joint about its axis; axis-aligned axes (the common case) skip the generic
// Rodrigues formula.
void JointRotation(const Vector3d& axis, double angle, Matrix3d& out) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  if (axis.z() == 1.0) {
    out << c, -s, 0, s, c, 0, 0, 0, 1;
  } else if (axis.x() == 1.0) {
    out << 1, 0, 0, 0, c, -s, 0, s, c;
  } else if (axis.y() == 1.0) {
    out << c, 0, s, 0, 1, 0, -s, 0, c;
  } else {
    const double t = 1.0 - c;
    const double x = axis.x(), y = axis.y(), z = axis.z();
    out << t * x * x + c, t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c,
        t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c;
  }
}

void PositionPass(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const auto& joints = model.joints();
  Matrix3d joint_rotation;
  for (int i = 0; i < model.nq(); ++i) {
    const Joint& joint = joints[i];
    Data::Body& body = data.bodies[i];
    Matrix3d placement_rotation;
    Vector3d placement_position;
    if (joint.parent < 0) {
      placement_rotation = joint.placement.linear();
      placement_position = joint.placement.translation();
    } else {
      const Data::Body& parent = data.bodies[joint.parent];
      placement_rotation.noalias() = parent.rotation * joint.placement.linear();
      placement_position.noalias() = parent.rotation * joint.placement.translation();
      placement_position += parent.position;
    }
    const Vector3d axis = placement_rotation * joint.axis;
    if (joint.type == JointType::kPrismatic) {
      body.rotation = placement_rotation;
      body.position = placement_position + q[i] * axis;
      body.s_linear = axis;
      body.s_angular.setZero();
    } else {
      JointRotation(joint.axis, q[i], joint_rotation);
      body.rotation.noalias() = placement_rotation * joint_rotation;
      body.position = placement_position;
      body.s_linear = body.position.cross(axis);
      body.s_angular = axis;
    }
  }
  data.q = q;
  data.computed = Data::kPositions;
}

// Spatial velocities and velocity-product accelerations (qdd = 0, no gravity).
void VelocityPass(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& qd) {
  for (int i = 0; i < model.nq(); ++i) {
    Data::Body& body = data.bodies[i];
    const int parent = model.parent(i);
    const Vector3d joint_v = body.s_linear * qd[i];
    const Vector3d joint_w = body.s_angular * qd[i];
    if (parent < 0) {
      body.v_linear = joint_v;
      body.v_angular = joint_w;
      body.a_linear.setZero();
      body.a_angular.setZero();
    } else {
      const Data::Body& p = data.bodies[parent];
      body.v_linear = p.v_linear + joint_v;
      body.v_angular = p.v_angular + joint_w;
      // S moves with the body: d/dt (S qd) = v_parent x (S qd) for constant qd.
      body.a_linear = p.a_linear + p.v_angular.cross(joint_v) + p.v_linear.cross(joint_w);
      body.a_angular = p.a_angular + p.v_angular.cross(joint_w);
    }
  }
  data.qd = qd;
  data.computed |= Data::kVelocities;
}

// Body spatial inertias about the world origin.
void BodyInertiaPass(const Model& model, Data& data) {
  const auto& inertias = model.bodyInertias();
  for (int i = 0; i < model.nq(); ++i) {
    Data::Body& body = data.bodies[i];
    const BodyInertia& inertia = inertias[i];
    const Vector3d com = body.position + body.rotation * inertia.com;
    body.mass = inertia.mass;
    body.first_moment = inertia.mass * com;
    // I_O = R I_c R^T + m (|c|^2 1 - c c^T)
    body.inertia_origin.noalias() = body.rotation * inertia.rotational * body.rotation.transpose();
    body.inertia_origin.diagonal().array() += inertia.mass * com.squaredNorm();
    body.inertia_origin.noalias() -= body.first_moment * com.transpose();
  }
}

// f = I m for a spatial inertia (mass, first moment h, inertia about origin) and motion [v; w].
inline void InertiaTimesMotion(double mass, const Vector3d& h, const Matrix3d& inertia,
                               const Vector3d& v, const Vector3d& w, Vector3d& f, Vector3d& n) {
  f = mass * v - h.cross(w);
  n.noalias() = inertia * w;
  n += h.cross(v);
}

// CRBA: composite inertias (leaf to root), M, gravity torque, COM and its Jacobian.
void MassMatrixPass(const Model& model, Data& data) {
  const int n = model.nq();
  BodyInertiaPass(model, data);
  for (int i = 0; i < n; ++i) {
    Data::Body& body = data.bodies[i];
    body.composite_mass = body.mass;
    body.composite_first_moment = body.first_moment;
    body.composite_inertia_origin = body.inertia_origin;
  }
  const Vector3d& g = model.gravity();
  const double total_mass = model.totalMass();
  Vector3d first_moment = model.baseFirstMoment();
  for (int i = n - 1; i >= 0; --i) {
    Data::Body& body = data.bodies[i];
    const int parent = model.parent(i);
    if (parent >= 0) {
      Data::Body& p = data.bodies[parent];
      p.composite_mass += body.composite_mass;
      p.composite_first_moment += body.composite_first_moment;
      p.composite_inertia_origin += body.composite_inertia_origin;
    } else {
      first_moment += body.composite_first_moment;
    }
    Vector3d f, torque;
    InertiaTimesMotion(body.composite_mass, body.composite_first_moment,
                       body.composite_inertia_origin, body.s_linear, body.s_angular, f, torque);
    data.mass_matrix(i, i) = body.s_linear.dot(f) + body.s_angular.dot(torque);
    for (int j = parent; j >= 0; j = model.parent(j)) {
      const Data::Body& ancestor = data.bodies[j];
      const double value = ancestor.s_linear.dot(f) + ancestor.s_angular.dot(torque);
      data.mass_matrix(i, j) = value;
      data.mass_matrix(j, i) = value;
    }
    // Entries of non-ancestor pairs (branches) stay at their structural zero from Data().
    data.com_jacobian.col(i) = f / total_mass;
    // Gravity: the subtree's weight wrench under the fictitious acceleration -g.
    const Vector3d weight_force = -body.composite_mass * g;
    const Vector3d weight_moment = -body.composite_first_moment.cross(g);
    data.gravity_torque[i] = body.s_linear.dot(weight_force) + body.s_angular.dot(weight_moment);
  }
  data.com = first_moment / total_mass;
  data.computed |= Data::kMassMatrix;
}

// RNEA for given qdd (nullptr: qdd = 0) including gravity; result in `tau`. Uses the velocity
// pass results (v and the velocity-product acceleration).
void RneaPass(const Model& model, Data& data, const double* qdd, Eigen::VectorXd& tau) {
  const int n = model.nq();
  const Vector3d gravity_acceleration = -model.gravity();  // spatial acceleration of the base
  for (int i = 0; i < n; ++i) {
    Data::Body& body = data.bodies[i];
    Vector3d a_linear = body.a_linear + gravity_acceleration;
    Vector3d a_angular = body.a_angular;
    if (qdd) {
      // About the world origin S_j is the same vector all along the chain, so the qdd part of
      // the acceleration is simply the sum of S_j qdd_j over the support (the velocity-product
      // part is a_vp).
      for (int j = i; j >= 0; j = model.parent(j)) {
        a_linear += data.bodies[j].s_linear * qdd[j];
        a_angular += data.bodies[j].s_angular * qdd[j];
      }
    }
    Vector3d f, torque, momentum_linear, momentum_angular;
    InertiaTimesMotion(body.mass, body.first_moment, body.inertia_origin, a_linear, a_angular, f,
                       torque);
    InertiaTimesMotion(body.mass, body.first_moment, body.inertia_origin, body.v_linear,
                       body.v_angular, momentum_linear, momentum_angular);
    // f += v x* (I v)
    body.force_linear = f + body.v_angular.cross(momentum_linear);
    body.force_angular =
        torque + body.v_angular.cross(momentum_angular) + body.v_linear.cross(momentum_linear);
  }
  for (int i = n - 1; i >= 0; --i) {
    Data::Body& body = data.bodies[i];
    tau[i] = body.s_linear.dot(body.force_linear) + body.s_angular.dot(body.force_angular);
    const int parent = model.parent(i);
    if (parent >= 0) {
      data.bodies[parent].force_linear += body.force_linear;
      data.bodies[parent].force_angular += body.force_angular;
    }
  }
}

}  // namespace

Data::Data(const Model& model)
    : bodies(model.nq()),
      q(Eigen::VectorXd::Zero(model.nq())),
      qd(Eigen::VectorXd::Zero(model.nq())),
      mass_matrix(Eigen::MatrixXd::Zero(model.nq(), model.nq())),
      bias(Eigen::VectorXd::Zero(model.nq())),
      gravity_torque(Eigen::VectorXd::Zero(model.nq())),
      tau(Eigen::VectorXd::Zero(model.nq())),
      com_jacobian(Matrix3Xd::Zero(3, model.nq())),
      factor(Eigen::MatrixXd::Zero(model.nq(), model.nq())),
      minv_jt(Eigen::MatrixXd::Zero(model.nq(), 6)) {}

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  CheckData(model, data, "forwardKinematics");
  CheckVector(q, model.nq(), "q");
  PositionPass(model, data, q);
}

void forwardKinematics(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& qd) {
  CheckData(model, data, "forwardKinematics");
  CheckVector(q, model.nq(), "q");
  CheckVector(qd, model.nv(), "qd");
  PositionPass(model, data, q);
  VelocityPass(model, data, qd);
}

void update(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
            const Eigen::Ref<const Eigen::VectorXd>& qd) {
  forwardKinematics(model, data, q, qd);
  MassMatrixPass(model, data);
  RneaPass(model, data, nullptr, data.bias);
  data.computed |= Data::kBias;
  factorizeMassMatrix(model, data);
}

Eigen::Isometry3d framePose(const Model& model, const Data& data, int frame_index) {
  CheckData(model, data, "framePose");
  CheckFrame(model, frame_index);
  const Frame& frame = model.frames()[frame_index];
  if (frame.body < 0) return frame.placement;
  Require(data, Data::kPositions, "framePose");
  const Data::Body& body = data.bodies[frame.body];
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().noalias() = body.rotation * frame.placement.linear();
  pose.translation().noalias() = body.rotation * frame.placement.translation();
  pose.translation() += body.position;
  return pose;
}

Vector6d frameVelocity(const Model& model, const Data& data, int frame_index) {
  CheckData(model, data, "frameVelocity");
  CheckFrame(model, frame_index);
  const Frame& frame = model.frames()[frame_index];
  Vector6d out = Vector6d::Zero();
  if (frame.body < 0) return out;
  Require(data, Data::kPositions | Data::kVelocities, "frameVelocity");
  const Data::Body& body = data.bodies[frame.body];
  const Vector3d point = body.position + body.rotation * frame.placement.translation();
  out.head<3>() = body.v_linear + body.v_angular.cross(point);
  out.tail<3>() = body.v_angular;
  return out;
}

void frameJacobian(const Model& model, const Data& data, int frame_index, Eigen::Ref<Matrix6Xd> J) {
  CheckData(model, data, "frameJacobian");
  CheckFrame(model, frame_index);
  if (J.cols() != model.nv()) {
    throw std::invalid_argument("frameJacobian: J has " + std::to_string(J.cols()) +
                                " columns, expected nv = " + std::to_string(model.nv()));
  }
  J.setZero();
  const Frame& frame = model.frames()[frame_index];
  if (frame.body < 0) return;
  Require(data, Data::kPositions, "frameJacobian");
  const Data::Body& body = data.bodies[frame.body];
  const Vector3d point = body.position + body.rotation * frame.placement.translation();
  for (int j = frame.body; j >= 0; j = model.parent(j)) {
    const Data::Body& support = data.bodies[j];
    J.col(j).head<3>() = support.s_linear + support.s_angular.cross(point);
    J.col(j).tail<3>() = support.s_angular;
  }
}

Vector6d frameJdotQd(const Model& model, const Data& data, int frame_index) {
  CheckData(model, data, "frameJdotQd");
  CheckFrame(model, frame_index);
  const Frame& frame = model.frames()[frame_index];
  Vector6d out = Vector6d::Zero();
  if (frame.body < 0) return out;
  Require(data, Data::kPositions | Data::kVelocities, "frameJdotQd");
  const Data::Body& body = data.bodies[frame.body];
  const Vector3d point = body.position + body.rotation * frame.placement.translation();
  // Classical acceleration of a body-fixed point from the spatial one:
  // pdd = a_O + alpha x p + w x pd, with pd = v_O + w x p.
  const Vector3d point_velocity = body.v_linear + body.v_angular.cross(point);
  out.head<3>() =
      body.a_linear + body.a_angular.cross(point) + body.v_angular.cross(point_velocity);
  out.tail<3>() = body.a_angular;
  return out;
}

const Eigen::MatrixXd& massMatrix(const Model& model, Data& data,
                                  const Eigen::Ref<const Eigen::VectorXd>& q) {
  forwardKinematics(model, data, q);
  MassMatrixPass(model, data);
  return data.mass_matrix;
}

const Eigen::VectorXd& bias(const Model& model, Data& data,
                            const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& qd) {
  forwardKinematics(model, data, q, qd);
  BodyInertiaPass(model, data);
  RneaPass(model, data, nullptr, data.bias);
  data.computed |= Data::kBias;
  return data.bias;
}

const Eigen::VectorXd& gravity(const Model& model, Data& data,
                               const Eigen::Ref<const Eigen::VectorXd>& q) {
  massMatrix(model, data, q);
  return data.gravity_torque;
}

const Eigen::VectorXd& inverseDynamics(const Model& model, Data& data,
                                       const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& qd,
                                       const Eigen::Ref<const Eigen::VectorXd>& qdd) {
  CheckData(model, data, "inverseDynamics");
  CheckVector(qdd, model.nv(), "qdd");
  forwardKinematics(model, data, q, qd);
  BodyInertiaPass(model, data);
  RneaPass(model, data, qdd.data(), data.tau);
  return data.tau;
}

const Eigen::Vector3d& centerOfMass(const Model& model, Data& data,
                                    const Eigen::Ref<const Eigen::VectorXd>& q) {
  massMatrix(model, data, q);
  return data.com;
}

const Matrix3Xd& comJacobian(const Model& model, Data& data,
                             const Eigen::Ref<const Eigen::VectorXd>& q) {
  massMatrix(model, data, q);
  return data.com_jacobian;
}

void factorizeMassMatrix(const Model& model, Data& data) {
  CheckData(model, data, "factorizeMassMatrix");
  Require(data, Data::kMassMatrix, "factorizeMassMatrix");
  const int n = model.nq();
  Eigen::MatrixXd& h = data.factor;
  h = data.mass_matrix;
  // RBDA Table 6.3: only ancestor pairs are touched, so a branching tree costs less than a
  // dense Cholesky and the factor keeps M's sparsity.
  for (int k = n - 1; k >= 0; --k) {
    if (!(h(k, k) > 0.0)) {
      throw std::runtime_error("mass matrix is not positive definite at joint '" +
                               model.joints()[k].name + "'");
    }
    for (int i = model.parent(k); i >= 0; i = model.parent(i)) {
      const double a = h(k, i) / h(k, k);
      for (int j = i; j >= 0; j = model.parent(j)) h(i, j) -= a * h(k, j);
      h(k, i) = a;
    }
  }
  data.computed |= Data::kFactor;
}

void solveM(const Model& model, const Data& data, Eigen::Ref<Eigen::MatrixXd> B) {
  CheckData(model, data, "solveM");
  Require(data, Data::kFactor, "solveM");
  const int n = model.nq();
  if (B.rows() != n) {
    throw std::invalid_argument("solveM: B has " + std::to_string(B.rows()) +
                                " rows, expected nv = " + std::to_string(n));
  }
  const Eigen::MatrixXd& h = data.factor;
  for (int c = 0; c < B.cols(); ++c) {
    double* x = B.col(c).data();
    // x <- L^-T x, then D^-1, then L^-1 (RBDA 6.5).
    for (int i = n - 1; i >= 0; --i) {
      for (int j = model.parent(i); j >= 0; j = model.parent(j)) x[j] -= h(i, j) * x[i];
    }
    for (int i = 0; i < n; ++i) x[i] /= h(i, i);
    for (int i = 0; i < n; ++i) {
      for (int j = model.parent(i); j >= 0; j = model.parent(j)) x[i] -= h(i, j) * x[j];
    }
  }
}

namespace {

// A = J M^-1 J^T for the given rows of J (1..6), via the factorisation.
void InverseTaskInertia(const Model& model, Data& data, const Eigen::Ref<const Eigen::MatrixXd>& J,
                        MatrixUpTo6d& inverse_lambda) {
  CheckData(model, data, "task-space inertia");
  const int rows = static_cast<int>(J.rows());
  if (rows < 1 || rows > 6 || J.cols() != model.nv()) {
    throw std::invalid_argument("task Jacobian is " + std::to_string(J.rows()) + " x " +
                                std::to_string(J.cols()) +
                                ", expected 1..6 x nv = " + std::to_string(model.nv()));
  }
  auto minv_jt = data.minv_jt.leftCols(rows);
  minv_jt = J.transpose();
  solveM(model, data, minv_jt);
  inverse_lambda.resize(rows, rows);
  inverse_lambda.noalias() = J * minv_jt;
}

// Rank check of A = J M^-1 J^T before inverting it: the smallest LDLT pivot relative to the
// largest estimates 1 / cond(A); below kTaskRankTolerance J has (numerically) lost rank and
// A^-1 would be dominated by rounding (a huge, meaningless Lambda).
template <typename Ldlt>
void CheckTaskRank(const Ldlt& ldlt, const char* what) {
  const auto pivots = ldlt.vectorD();
  const double largest = pivots.cwiseAbs().maxCoeff();
  const double smallest = pivots.minCoeff();  // negative: not positive definite at all
  if (ldlt.info() != Eigen::Success || !(largest > 0.0) ||
      !(smallest > kTaskRankTolerance * largest)) {
    std::ostringstream message;
    message << what << ": task Jacobian is rank deficient (singular configuration or dependent "
            << "rows): smallest/largest LDLT pivot of J M^-1 J^T = " << smallest << " / " << largest
            << " is below the tolerance " << kTaskRankTolerance
            << "; use effectiveMass or drop the dependent task directions";
    throw std::runtime_error(message.str());
  }
}

Eigen::Vector3d UnitDirection(const Eigen::Vector3d& direction) {
  const double norm = direction.norm();
  if (!(norm > 1e-12) || !std::isfinite(norm)) {
    std::ostringstream message;
    message << "direction (" << direction.transpose() << ") must be a finite non-zero vector";
    throw std::invalid_argument(message.str());
  }
  return direction / norm;
}

Eigen::Matrix3d InverseTranslationalInertia(const Model& model, Data& data,
                                            const Eigen::Ref<const Eigen::MatrixXd>& J) {
  if (J.rows() != 3 && J.rows() != 6) {
    throw std::invalid_argument("directional inertia wants a 3 x nv or 6 x nv Jacobian, got " +
                                std::to_string(J.rows()) + " rows");
  }
  MatrixUpTo6d inverse_lambda;
  InverseTaskInertia(model, data, J.topRows(3), inverse_lambda);
  return inverse_lambda;
}

}  // namespace

void operationalSpaceInertia(const Model& model, Data& data,
                             const Eigen::Ref<const Eigen::MatrixXd>& J, MatrixUpTo6d& lambda) {
  MatrixUpTo6d inverse_lambda;
  InverseTaskInertia(model, data, J, inverse_lambda);
  const Eigen::LDLT<MatrixUpTo6d> ldlt(inverse_lambda);
  CheckTaskRank(ldlt, "operationalSpaceInertia");
  lambda = ldlt.solve(MatrixUpTo6d::Identity(J.rows(), J.rows()));
}

double directionalInertia(const Model& model, Data& data,
                          const Eigen::Ref<const Eigen::MatrixXd>& J,
                          const Eigen::Vector3d& direction) {
  const Eigen::Vector3d h = UnitDirection(direction);
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(InverseTranslationalInertia(model, data, J));
  CheckTaskRank(ldlt, "directionalInertia");
  // lambda_h = h^T Lambda_t h, Lambda_t = (Jv M^-1 Jv^T)^-1 (seed 000 section 6).
  return h.dot(ldlt.solve(h));
}

double effectiveMass(const Model& model, Data& data, const Eigen::Ref<const Eigen::MatrixXd>& J,
                     const Eigen::Vector3d& direction) {
  const Eigen::Vector3d h = UnitDirection(direction);
  return 1.0 / h.dot(InverseTranslationalInertia(model, data, J) * h);
}

}  // namespace jolt::model

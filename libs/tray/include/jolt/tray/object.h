// The object carried on a tray end-effector without sliding (seed 003 section 3.2): its rigid-body
// dynamics, its n_c = 4 vertex contacts with linearised friction cones, the grasp map, and the
// contact-force parameters Lambda that realise a given object wrench.
//
// Frames (all right-handed, SI units):
//   {T} tray frame: a frame of the robot model (CombinedDynamics, combined_dynamics.h). Only the
//       object's pose in {T} matters here.
//   {O} object frame: origin at the object's centre of mass, axes along the cuboid's edges, +z_O
//       out of the face that rests on the tray (the contact normal, pointing from the tray into
//       the object). Its pose in {T} is fixed (ObjectConfig::pose_in_tray): the object does not
//       slide, which is what the controller enforces.
//   {C_i} contact i (i = 0..3): at the bottom vertices p_i = (+-a/2, +-b/2, -c/2) of the cuboid
//       a x b x c (ObjectConfig::size), axes parallel to {O}, so R_{O,Ci} = I and the normal is
//       +z_O. Order: (-,-), (+,-), (+,+), (-,+) in (x, y), counter-clockwise seen from +z_O.
//
// Twists and wrenches are body quantities in {O}, [linear; angular] like the rest of jolt:
//   V_o = [v; w], v = R^T pdot (velocity of the centre of mass), w = R^T omega, R = R_{W,O};
//   F_o = [f; t], the wrench the tray exerts on the object (sum of the contact forces), about the
//         centre of mass, in {O} coordinates.
// Newton-Euler in {O} (the object's equations of motion, seed 003 section 3.1 notation):
//   M_o Vdot_o + C_o(V_o) V_o + n_o(R) = F_o
//   M_o = diag(m I_3, I_o)                  constant in {O}, I_o about the centre of mass
//   C_o(V_o) V_o = [m w x v; w x I_o w]
//   n_o(R) = [-m R^T g; 0]                  g the gravity vector in world (0, 0, -9.81)
// The seed writes M_o(x_o): in a world-aligned frame M_o depends on the pose; in {O} it does not,
// and the contact geometry (G, F^_c) is constant too, which makes Lambda_dot a constant map of
// F_o_dot (combined_dynamics.h).
//
// Contacts (seed 003 section 3.2): point contacts with Coulomb friction coefficient mu transmit
// only forces f_ci (in {O} = {C_i} axes), stacked F_c = [f_c0; ...; f_c3] (3 n_c).
//   Friction cone:  sqrt(f_x^2 + f_y^2) <= mu f_z.
//   Linearisation:  k edges per contact on the cone's boundary,
//                   e_j = (mu cos(theta_j), mu sin(theta_j), 1) / sqrt(1 + mu^2),
//                   theta_j = 2 pi j / k, j = 0..k-1 (unit vectors, so Lambda is in newtons).
//                   The pyramid spanned by the edges is inscribed in the cone (conservative: every
//                   Lambda >= 0 gives forces inside the true cone; the pyramid's faces lie at
//                   mu cos(pi / k) from the axis, e.g. 0.707 mu for k = 4).
//   F_c = F^_c Lambda, F^_c = blockdiag(E, E, E, E) (3 n_c x k n_c), E = [e_0 ... e_{k-1}]; the
//   columns of F^_c are the edges, block i acting at contact i. Lambda_{ik+j} >= 0 for all i, j
//   is sufficient for non-sliding, and (the normal components being >= 0 at the four vertices)
//   also for not tipping over an edge.
//   Grasp map:  F_o = G F_c, G = [G_0 ... G_3] (6 x 3 n_c), G_i = [I_3; [p_i]x] (R_{O,Ci} = I).
//   Wrench map: W = G F^_c (6 x k n_c), full row rank 6 for any k >= 3 (checked on construction).
//
// Lambda that balances a wrench F_o (both used by the jerk MPC for its initial state):
//   leastNormLambda:    Lambda = W^+ F_o (the seed's pseudo-inverse; may have negative entries
//                       when F_o is near the boundary of the contact wrench cone);
//   nonnegativeLambda:  argmin |Lambda|^2 s.t. W Lambda = F_o, Lambda >= 0 (a small QP, jolt::qp);
//                       infeasible exactly when no non-sliding, non-tipping contact forces
//                       realise F_o with the linearised cones.
//
// Allocation: the constructor allocates everything; the const accessors and leastNormLambda,
// contactForces, objectBias do not touch the heap; nonnegativeLambda does not either, unless the
// QP fails (its message is a std::string).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "jolt/config/archive.h"
#include "jolt/qp/problem.h"
#include "jolt/qp/solver.h"

namespace jolt::tray {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Vertex contacts on the object's bottom face (seed 003 section 3.2: n_c = 4).
inline constexpr int kNumContacts = 4;
// Defaults: the seed's steel cuboid (seed 003 section 4.4).
inline constexpr double kSeedObjectMass = 0.236;         // [kg]
inline constexpr double kSeedObjectWidth = 0.06;         // [m] along x_O and y_O
inline constexpr double kSeedObjectHeight = 0.07;        // [m] along z_O
inline constexpr double kSeedObjectInertia = 4.5375e-5;  // [kg m^2] each diagonal element
inline constexpr double kSeedFrictionCoefficient = 0.2;  // [-] object/tray
inline constexpr int kDefaultConeEdges = 4;              // k
inline constexpr int kMinConeEdges = 3;                  // fewer edges span no 3-D cone
inline constexpr int kMaxConeEdges = 64;

struct ObjectConfig {
  double mass = kSeedObjectMass;  // [kg]
  // Edge lengths (a, b, c) of the cuboid along x_O, y_O, z_O [m]; the contacts sit at the four
  // vertices of the -z_O face.
  Eigen::Vector3d size{kSeedObjectWidth, kSeedObjectWidth, kSeedObjectHeight};
  // Principal moments of inertia about the centre of mass, along x_O, y_O, z_O [kg m^2]. Must
  // satisfy the triangle inequalities (checked by TrayObject).
  Eigen::Vector3d inertia{kSeedObjectInertia, kSeedObjectInertia, kSeedObjectInertia};
  double friction = kSeedFrictionCoefficient;  // mu [-]
  int cone_edges = kDefaultConeEdges;          // k, edges per linearised friction cone
  // Pose of {O} in {T}. Default: centred on the tray frame's xy plane, resting on it (the
  // centre of mass half the height above it), edges along the tray's axes.
  config::Pose pose_in_tray{Eigen::Vector3d(0.0, 0.0, kSeedObjectHeight / 2.0),
                            Eigen::Quaterniond::Identity()};

  void Serialize(config::Archive* a) {
    constexpr double kMaxMass = 1e3;       // [kg]
    constexpr double kMinLength = 1e-4;    // [m]
    constexpr double kMaxLength = 10.0;    // [m]
    constexpr double kMaxInertia = 1e3;    // [kg m^2]
    constexpr double kMaxFriction = 10.0;  // [-]
    constexpr double kMaxOffset = 10.0;    // [m] object origin from the tray frame
    a->Visit("mass", &mass, config::Range(1e-6, kMaxMass));
    a->Visit("size", &size, config::Range(kMinLength, kMaxLength));
    a->Visit("inertia", &inertia, config::Range(1e-12, kMaxInertia));
    a->Visit("friction", &friction, config::Range(1e-6, kMaxFriction));
    a->Visit("cone_edges", &cone_edges, config::Range(kMinConeEdges, kMaxConeEdges));
    a->VisitPose("pose_in_tray", &pose_in_tray, config::Range(-kMaxOffset, kMaxOffset));
  }
};

class TrayObject {
 public:
  // Throws std::invalid_argument naming the key and value for what Serialize's ranges can not
  // express: inertia violating the triangle inequalities, or a non-finite / out-of-range value
  // when the struct was filled in code instead of config::load.
  explicit TrayObject(const ObjectConfig& config);

  const ObjectConfig& config() const { return config_; }
  int numEdges() const { return config_.cone_edges; }                    // k
  int numLambda() const { return kNumContacts * numEdges(); }            // k n_c
  const Eigen::Isometry3d& poseInTray() const { return pose_in_tray_; }  // {O} in {T}

  // M_o = diag(m I_3, I_o) (6 x 6, constant in {O}).
  const Matrix6d& massMatrix() const { return mass_matrix_; }
  // C_o(V) V + n_o(R): the object's velocity-product and gravity wrench in {O}, for the body
  // twist `twist` and the orientation R = R_{W,O}; `gravity` in world [m/s^2].
  Vector6d objectBias(const Vector6d& twist, const Eigen::Matrix3d& rotation,
                      const Eigen::Vector3d& gravity) const;

  // p_i in {O} (3 x n_c), columns in the contact order of the file comment [m].
  const Eigen::Matrix<double, 3, kNumContacts>& contactPositions() const { return contacts_; }
  // E (3 x k): the unit edges of one cone, in {C_i} = {O} axes.
  const Eigen::Matrix3Xd& coneEdges() const { return edges_; }
  // F^_c (3 n_c x k n_c), G (6 x 3 n_c), W = G F^_c (6 x k n_c) and W^+ (k n_c x 6).
  const Eigen::MatrixXd& edgeMatrix() const { return edge_matrix_; }
  const Eigen::Matrix<double, 6, 3 * kNumContacts>& graspMatrix() const { return grasp_; }
  const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenchMatrix() const { return wrench_; }
  const Eigen::Matrix<double, Eigen::Dynamic, 6>& wrenchPseudoInverse() const { return pinv_; }

  // F_c = F^_c Lambda (3 n_c) [N]; `lambda` has k n_c entries.
  void contactForces(const Eigen::Ref<const Eigen::VectorXd>& lambda,
                     Eigen::Ref<Eigen::VectorXd> forces) const;
  // Lambda = W^+ F_o, the least-norm parameters realising F_o (seed 003 section 3.1).
  void leastNormLambda(const Vector6d& wrench, Eigen::Ref<Eigen::VectorXd> lambda) const;
  // argmin |Lambda|^2 s.t. W Lambda = F_o, Lambda >= 0. Returns false (lambda untouched) when
  // F_o is outside the wrench cone of the linearised contacts (the object would slide or tip).
  bool nonnegativeLambda(const Vector6d& wrench, Eigen::Ref<Eigen::VectorXd> lambda);

  // Whether one contact force lies in the true (circular) friction cone, within `tolerance` [N].
  bool insideFrictionCone(const Eigen::Vector3d& force, double tolerance) const;

 private:
  ObjectConfig config_;
  Eigen::Isometry3d pose_in_tray_;
  Matrix6d mass_matrix_;
  Eigen::Matrix<double, 3, kNumContacts> contacts_;
  Eigen::Matrix3Xd edges_;
  Eigen::MatrixXd edge_matrix_;
  Eigen::Matrix<double, 6, 3 * kNumContacts> grasp_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> wrench_;
  Eigen::Matrix<double, Eigen::Dynamic, 6> pinv_;
  qp::Problem problem_;
  qp::Solver solver_;
};

}  // namespace jolt::tray

#pragma once
// Planar legged robots described by the user (DESIGN section 2, "Planar legged robots described
// by the user"): a kinematic tree of rigid links with revolute joints about one axis, walking with
// point feet.
//
// Geometry. Each link has a frame at its joint; its angle theta is that of its axis, clockwise from
// vertical, so that a point with local coordinates (along, across) sits at
//   joint + along (sin theta, cos theta) + across (cos theta, -sin theta).
// The root link's joint is the origin of the tree; every other link's joint is a point of its
// parent. The coordinates q are the links' angles (`angles: absolute`) or each link's angle
// relative to its parent's (`relative`, the root's absolute); the state is x = [q, qdot].
//
// Dynamics. During a step the stance foot is pinned: positions are taken relative to it, and the
// mass matrix M(q), the velocity-product and gravity terms h(q, qdot) follow from the bodies'
// positions (Lagrange's equations written by virtual work, summed per pair of links: see
// link_pairs_): M qddot + h = B u, with B from the actuated joints (a joint torque acts on its
// link and, reversed, on the parent).
//
// Impact. With the stance foot's position p as extra coordinates (planar floating base,
// q_e = [p, q]), the swing foot's velocity J_e qdot_e must vanish after a rigid, plastic impact:
//   [[M_e, -J_e'], [J_e, 0]] [qdot_e+; Lambda] = [M_e qdot_e-; 0],
// then the legs are relabelled by the stated linear coordinate map R (x+ = blockdiag(R, R) x).
// The impulse must push the foot up and the old stance foot must leave the ground (ImpactFault).
//
// Guard: the swing foot's height above the next step's ground (terrain `height`, m, the stairs of
// the paper's Fig. 1, the step's edge taken at the stance foot) or above the slope through the
// stance foot (terrain `slope`, rad; the height measured across the slope), or a stated linear
// condition h + sum_i c_i q_i (the compass gait's gamma - (stance + swing) / 2). It is armed once
// the swing foot is ahead of the stance foot (or on a stated coordinate difference). Phase: a named
// point's horizontal position relative to the stance foot, or a named coordinate.

#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/hybrid_model.h"

namespace rlc {

struct PlanarVector {
  double along = 0.0;
  double across = 0.0;
};

struct PlanarLink {
  std::string name;
  int parent = -1;             // index into the links; -1 for the root
  PlanarVector joint;          // the joint's position in the parent's frame
  std::string coordinate;      // the name of this link's coordinate
  // theta = coordinate_sign q + angle_offset (absolute angles), or theta_parent + the same
  // (relative): a joint axis opposite to the common one, or a joint frame turned at zero.
  double coordinate_sign = 1.0;
  double angle_offset = 0.0;
  double mass = 0.0;
  PlanarVector center_of_mass;
  double inertia = 0.0;        // about the centre of mass (0: a point mass)
  struct PointMass {
    double mass;
    PlanarVector position;
  };
  std::vector<PointMass> point_masses;
  std::map<std::string, PlanarVector> points;  // named points (feet, hip, knee...)
};

struct PlanarActuator {
  std::string name;
  int link = 0;  // the joint between this link and its parent (the root's: with the ground)
  double lower = 0.0, upper = 0.0;
};

// A robot's whole description, validated (ParsePlanarRobot, LoadUrdfRobot).
struct PlanarRobotDescription {
  std::string source;             // where the parameters come from (free text)
  std::vector<PlanarLink> links;  // parents before children
  bool relative_angles = false;
  double gravity = 9.81;
  std::vector<PlanarActuator> actuators;
  // Named points: the link that carries each.
  struct PointRef {
    std::string name;
    int link = 0;
    PlanarVector position;
  };
  PointRef stance_foot, swing_foot;
  std::string terrain = "height";  // or "slope"
  // New coordinate i = sum_j relabel(i, j) old coordinate j.
  Eigen::MatrixXd relabel;
  // The guard as a stated linear condition h + guard_coefficients . q (empty: the swing foot's
  // height).
  Eigen::VectorXd guard_coefficients;
  // Armed while: the swing foot is ahead (empty), or coordinate armed_plus - armed_minus > 0.
  int armed_plus = -1, armed_minus = -1;
  // The phase: a point's horizontal position (phase_point), or a coordinate (phase_coordinate).
  std::optional<PointRef> phase_point;
  int phase_coordinate = -1;
  // A pre-impact posture and a step duration: where a gait search starts (GaitGuess).
  std::vector<double> guess_posture;  // empty: none given
  double guess_step_duration = 0.0;

  int num_coordinates() const { return static_cast<int>(links.size()); }
  std::vector<std::string> CoordinateNames() const;
  std::vector<PointRef> AllPoints() const;
};

// The JSON Schema of the `model` object of family planar_robot (what ParsePlanarRobot accepts).
nlohmann::json PlanarRobotSchema();

// Parses the `model` object of family planar_robot (errors: InputError naming the field under
// `pointer`). Inconsistent descriptions are refused: a parent that is no link or a cycle, negative
// masses or inertias, a robot without mass, feet that name no point, a relabelling that is not a
// bijection, coordinates that do not match.
PlanarRobotDescription ParsePlanarRobot(const nlohmann::json& model, const std::string& pointer);

class PlanarRobot final : public AutoDiffModel<PlanarRobot, 24> {
 public:
  static constexpr const char* kName = "planar_robot";
  // Robots up to 24 states and inputs together, 2 n + m for n coordinates and m actuators: the
  // jets' capacity, one partial derivative each.
  static constexpr int kMaxStatesAndInputs = 24;
  static_assert(kJetCapacity == kMaxStatesAndInputs);
  static constexpr int kMaxCoordinates = kMaxStatesAndInputs / 2;

  explicit PlanarRobot(PlanarRobotDescription description);

  const PlanarRobotDescription& description() const { return description_; }
  std::vector<std::string> StateNames() const override;
  std::vector<std::string> InputNames() const override;
  bool FlowAffineInInput() const override { return true; }  // M qddot + h = B u
  // The simulator's flow: DoFlow's arithmetic in bounded storage (no allocation).
  void FlowInto(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd& xdot) const override;
  // The simulator's B: M^-1 B_ from one mass matrix (the probe flows' B to rounding).
  void InputMatrixInto(const Eigen::VectorXd& x, Eigen::MatrixXd& B) const override;
  int PhaseComponent() const override { return description_.phase_coordinate; }
  std::vector<std::string> StateUnits() const override;
  std::vector<std::string> InputUnits() const override;
  nlohmann::json DrawingJson() const override;
  TerrainSpec Terrain() const override;
  std::optional<std::string> FallReason(const Eigen::VectorXd& x, double h) const override;
  std::optional<std::string> ImpactFault(const Eigen::VectorXd& x, const Eigen::VectorXd& u) const override;
  double Energy(const Eigen::VectorXd& x) const override;
  Eigen::VectorXd GaitGuess(double terrain) const override;

  // Positions of a named point relative to the stance foot, and every joint's.
  Eigen::Vector2d PointPosition(const Eigen::VectorXd& q, const std::string& point) const;
  // The mass matrix and the velocity-product and gravity terms at x (for tests).
  Eigen::MatrixXd MassMatrix(const Eigen::VectorXd& q) const;
  Eigen::VectorXd Bias(const Eigen::VectorXd& x) const;
  Eigen::MatrixXd InputMatrix() const { return B_; }
  // The impact's impulse on the swing foot (world frame) and the old stance foot's velocity after
  // it, at pre-impact state x.
  struct ImpactReport {
    Eigen::Vector2d impulse;
    Eigen::Vector2d old_stance_foot_velocity;
    Eigen::VectorXd post_impact_state;  // before the relabelling
  };
  ImpactReport Impact(const Eigen::VectorXd& x) const;
  // Angular momentum of the whole robot about a point, for x given in the floating-base
  // coordinates [p, q] with velocities [pdot, qdot].
  double AngularMomentumAbout(const Eigen::VectorXd& q_e, const Eigen::VectorXd& v_e,
                              const Eigen::Vector2d& point) const;

  template <typename T>
  VectorX<T> DoFlow(const VectorX<T>& x, const VectorX<T>& u) const;
  template <typename T>
  T DoGuard(const VectorX<T>& x, const VectorX<T>& u, double h) const;
  template <typename T>
  VectorX<T> DoReset(const VectorX<T>& x, const VectorX<T>& u) const;
  template <typename T>
  T DoPhase(const VectorX<T>& x) const;
  template <typename T>
  T DoGuardActivation(const VectorX<T>& x) const;

 private:
  // The dynamics' small matrices and vectors: bounded, on the stack, for plain values (so that the
  // simulator's right-hand side allocates nothing); on the heap for jets (a 12 x 12 matrix of
  // second-order jets takes about 750 kB).
  template <typename T>
  using SmallMatrix = std::conditional_t<std::is_same_v<T, double>,
                                         Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0,
                                                       kMaxCoordinates, kMaxCoordinates>,
                                         MatrixX<T>>;
  template <typename T>
  using SmallVector = std::conditional_t<std::is_same_v<T, double>,
                                         Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCoordinates, 1>,
                                         VectorX<T>>;
  // 2 x n: a point's position Jacobian, or the joints' positions side by side.
  template <typename T>
  using PlanarColumns = std::conditional_t<std::is_same_v<T, double>,
                                           Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxCoordinates>,
                                           Eigen::Matrix<T, 2, Eigen::Dynamic>>;

  // Kinematics at q (the first n entries of `q`, so a whole state passes): each link's absolute
  // angle's sine and cosine, and each joint's position relative to the tree's origin.
  template <typename T>
  struct Kinematics;
  // Every link's sines, cosines and joint, or those of `links` alone: each listed link's parent
  // must be listed before it (a union of paths from the root, in increasing order).
  template <typename T, typename Coordinates>
  Kinematics<T> Kinematic(const Coordinates& q, const std::vector<int>* links = nullptr) const;
  template <typename T>
  Eigen::Matrix<T, 2, 1> Position(const Kinematics<T>& k, int link, const PlanarVector& local) const;
  template <typename T>
  PlanarColumns<T> PositionJacobian(const Kinematics<T>& k, int link, const PlanarVector& local) const;
  // M(q) and, unless `h` is null, h(q, qdot), from x = [q, qdot] (q alone will do without h).
  template <typename T>
  void MassMatrixAndBias(const VectorX<T>& x, SmallMatrix<T>* M, SmallVector<T>* h) const;
  // f(x, u) into `xdot` (sized 2n): DoFlow's and FlowInto's one implementation.
  template <typename T>
  void FlowTo(const VectorX<T>& x, const VectorX<T>& u, VectorX<T>& xdot) const;

  PlanarRobotDescription description_;
  int n_;
  Eigen::MatrixXd theta_by_q_;  // d theta / d q (constant)
  Eigen::VectorXd theta_offset_;  // theta = theta_by_q_ q + theta_offset_
  // The nonzero entries of theta_by_q_'s rows.
  struct CoordinateWeight {
    int coordinate;
    double weight;
  };
  std::vector<std::vector<CoordinateWeight>> theta_terms_;
  // The dynamics in the links' absolute angles theta, with M = W' M_theta W and h = W' h_theta for
  // W = theta_by_q_. Relative to the stance foot, body b (mass m_b) sits at sum_j P(theta_j) w_bj,
  // each w_bj a constant local vector (the next joint or the body's point along b's path from the
  // root, less the same along the foot's path). Since P(theta_j)' P(theta_k) turns by
  // theta_k - theta_j, every entry is a constant pair of sums over the bodies:
  //   M_theta(j, k) = alpha_jk cos(theta_k - theta_j) + beta_jk sin(theta_k - theta_j),
  //   alpha_jk = sum_b m_b w_bj . w_bk,
  //   beta_jk = sum_b m_b (across(w_bj) along(w_bk) - along(w_bj) across(w_bk)),
  // and h_theta's velocity products take the same pairs; gravity takes sum_b m_b w_bj. So a
  // right-hand side costs one term per pair of links, not a Jacobian per body.
  struct LinkPair {
    int j, k;  // j < k
    double alpha, beta;
  };
  std::vector<LinkPair> link_pairs_;         // the pairs with a nonzero term
  Eigen::VectorXd theta_diagonal_;           // M_theta(j, j): alpha_jj and the link's own inertia
  std::vector<PlanarVector> mass_moments_;   // sum_b m_b w_bj, per link j
  bool slope_terrain_;
  Eigen::MatrixXd B_;           // n x inputs
  // Each link's path from the root: the links whose angles move it, root first (the local vector
  // to the next joint along it is that next link's `joint`).
  std::vector<std::vector<int>> path_;
  // The links a point phase reads (the paths to the phase point and to the stance foot): the
  // phase is looked up at every right-hand side of the simulator, and the other links' sines
  // and cosines are most of its cost.
  std::vector<int> phase_links_;
};

}  // namespace rlc

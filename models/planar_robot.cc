#include "models/planar_robot.h"

#include <cmath>
#include <numbers>
#include <set>
#include <stdexcept>

#include "common/input_error.h"
#include "common/json_reader.h"

namespace rlc {
namespace {

Eigen::VectorXd LowerLimits(const PlanarRobotDescription& d) {
  Eigen::VectorXd v(d.actuators.size());
  for (std::size_t i = 0; i < d.actuators.size(); ++i) v[static_cast<Eigen::Index>(i)] = d.actuators[i].lower;
  return v;
}
Eigen::VectorXd UpperLimits(const PlanarRobotDescription& d) {
  Eigen::VectorXd v(d.actuators.size());
  for (std::size_t i = 0; i < d.actuators.size(); ++i) v[static_cast<Eigen::Index>(i)] = d.actuators[i].upper;
  return v;
}

// R(theta) v for a local vector v = (along, across), and its first derivative in theta.
template <typename T>
Eigen::Matrix<T, 2, 1> Rotate(const T& s, const T& c, const PlanarVector& v) {
  Eigen::Matrix<T, 2, 1> out;
  out << s * v.along + c * v.across, c * v.along - s * v.across;
  return out;
}
template <typename T>
Eigen::Matrix<T, 2, 1> RotateDerivative(const T& s, const T& c, const PlanarVector& v) {
  Eigen::Matrix<T, 2, 1> out;
  out << c * v.along - s * v.across, -s * v.along - c * v.across;
  return out;
}

// The Cholesky factor of a symmetric positive definite M, in place (lower triangle; templated so
// that jets pass).
template <typename T, typename Matrix>
void FactorSpd(Matrix& M) {
  using std::sqrt;
  const Eigen::Index n = M.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    T d = M(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= M(j, k) * M(j, k);
    if (!(d > 0.0)) throw std::runtime_error("the mass matrix is not positive definite");
    M(j, j) = sqrt(d);
    for (Eigen::Index i = j + 1; i < n; ++i) {
      T s = M(i, j);
      for (Eigen::Index k = 0; k < j; ++k) s -= M(i, k) * M(j, k);
      M(i, j) = s / M(j, j);
    }
  }
}

// Solves L L' y = b in place, L from FactorSpd.
template <typename T, typename Matrix, typename Vector>
void SolveFactored(const Matrix& L, Vector&& b) {
  const Eigen::Index n = L.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < i; ++k) b[i] -= L(i, k) * b[k];
    b[i] = b[i] / L(i, i);
  }
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    for (Eigen::Index k = i + 1; k < n; ++k) b[i] -= L(k, i) * b[k];
    b[i] = b[i] / L(i, i);
  }
}

// Solves M y = b for a symmetric positive definite M.
template <typename T>
VectorX<T> SolveSpd(MatrixX<T> M, VectorX<T> b) {
  FactorSpd<T>(M);
  SolveFactored<T>(M, b);
  return b;
}

// Solves M Y = B, M factored once.
template <typename T>
MatrixX<T> SolveSpd(MatrixX<T> M, const MatrixX<T>& B) {
  FactorSpd<T>(M);
  MatrixX<T> out = B;
  for (Eigen::Index c = 0; c < out.cols(); ++c) SolveFactored<T>(M, out.col(c));
  return out;
}

}  // namespace

std::vector<std::string> PlanarRobotDescription::CoordinateNames() const {
  std::vector<std::string> names;
  for (const PlanarLink& l : links) names.push_back(l.coordinate);
  return names;
}

std::vector<PlanarRobotDescription::PointRef> PlanarRobotDescription::AllPoints() const {
  std::vector<PointRef> out;
  for (std::size_t k = 0; k < links.size(); ++k) {
    for (const auto& [name, position] : links[k].points) out.push_back({name, static_cast<int>(k), position});
  }
  return out;
}

template <typename T>
struct PlanarRobot::Kinematics {
  SmallVector<T> s, c;      // sin and cos of each link's absolute angle
  PlanarColumns<T> joint;   // column j: link j's joint, from the tree's origin
};

PlanarRobot::PlanarRobot(PlanarRobotDescription description)
    : AutoDiffModel(kName, 2 * description.num_coordinates(), static_cast<int>(description.actuators.size()), {},
                    {}, LowerLimits(description), UpperLimits(description)),
      description_(std::move(description)),
      n_(description_.num_coordinates()) {
  if (2 * n_ + static_cast<int>(description_.actuators.size()) > kMaxStatesAndInputs) {
    throw std::invalid_argument("a planar robot has at most " + std::to_string(kMaxStatesAndInputs) +
                                " states and inputs");
  }
  const std::vector<PlanarLink>& links = description_.links;
  theta_by_q_ = Eigen::MatrixXd::Zero(n_, n_);
  theta_offset_ = Eigen::VectorXd::Zero(n_);
  slope_terrain_ = description_.terrain == "slope";
  path_.resize(n_);
  for (int k = 0; k < n_; ++k) {
    const int parent = links[k].parent;
    if (parent >= 0) path_[k] = path_[parent];
    path_[k].push_back(k);
    if (description_.relative_angles && parent >= 0) {
      theta_by_q_.row(k) = theta_by_q_.row(parent);
      theta_offset_[k] = theta_offset_[parent];
    }
    theta_by_q_(k, k) += links[k].coordinate_sign;
    theta_offset_[k] += links[k].angle_offset;
  }
  if (description_.phase_point) {
    std::vector<bool> read(n_, false);
    for (const int link : {description_.phase_point->link, description_.stance_foot.link}) {
      for (const int j : path_[link]) read[j] = true;
    }
    for (int j = 0; j < n_; ++j) {
      if (read[j]) phase_links_.push_back(j);
    }
  }
  theta_terms_.resize(n_);
  for (int j = 0; j < n_; ++j) {
    for (int c = 0; c < n_; ++c) {
      if (theta_by_q_(j, c) != 0.0) theta_terms_[j].push_back({c, theta_by_q_(j, c)});
    }
  }
  // Each body's vectors w_bj (rows j, columns along and across): its path from the root, less the
  // stance foot's, so that what the two paths share cancels.
  const auto path_vectors = [&](int link, const PlanarVector& at, double sign, Eigen::MatrixX2d* w) {
    const std::vector<int>& path = path_[link];
    for (std::size_t i = 0; i < path.size(); ++i) {
      const PlanarVector& v = i + 1 < path.size() ? links[path[i + 1]].joint : at;
      (*w)(path[i], 0) += sign * v.along;
      (*w)(path[i], 1) += sign * v.across;
    }
  };
  Eigen::MatrixXd alpha = Eigen::MatrixXd::Zero(n_, n_), beta = Eigen::MatrixXd::Zero(n_, n_);
  mass_moments_.assign(n_, PlanarVector{});
  const auto add_body = [&](int link, const PlanarVector& at, double mass) {
    if (mass == 0.0) return;
    Eigen::MatrixX2d w = Eigen::MatrixX2d::Zero(n_, 2);
    path_vectors(link, at, 1.0, &w);
    path_vectors(description_.stance_foot.link, description_.stance_foot.position, -1.0, &w);
    alpha += mass * w * w.transpose();
    beta += mass * (w.col(1) * w.col(0).transpose() - w.col(0) * w.col(1).transpose());
    for (int j = 0; j < n_; ++j) {
      mass_moments_[j].along += mass * w(j, 0);
      mass_moments_[j].across += mass * w(j, 1);
    }
  };
  for (int j = 0; j < n_; ++j) {
    add_body(j, links[j].center_of_mass, links[j].mass);
    for (const PlanarLink::PointMass& p : links[j].point_masses) add_body(j, p.position, p.mass);
  }
  theta_diagonal_.resize(n_);
  for (int j = 0; j < n_; ++j) {
    theta_diagonal_[j] = alpha(j, j) + links[j].inertia;
    for (int k = j + 1; k < n_; ++k) {
      if (alpha(j, k) != 0.0 || beta(j, k) != 0.0) link_pairs_.push_back({j, k, alpha(j, k), beta(j, k)});
    }
  }
  B_ = Eigen::MatrixXd::Zero(n_, num_inputs());
  for (int a = 0; a < num_inputs(); ++a) {
    const int link = description_.actuators[a].link;
    Eigen::RowVectorXd w = theta_by_q_.row(link);
    if (links[link].parent >= 0) w -= theta_by_q_.row(links[link].parent);
    // The virtual work of the joint torque, tau d(theta_link - theta_parent), in the sense of the
    // link's coordinate.
    B_.col(a) = links[link].coordinate_sign * w.transpose();
  }
}

std::vector<std::string> PlanarRobot::StateNames() const {
  std::vector<std::string> names = description_.CoordinateNames();
  for (int k = 0; k < n_; ++k) names.push_back(description_.links[k].coordinate + "dot");
  return names;
}

std::vector<std::string> PlanarRobot::InputNames() const {
  std::vector<std::string> names;
  for (const PlanarActuator& a : description_.actuators) names.push_back(a.name);
  return names;
}

std::vector<std::string> PlanarRobot::StateUnits() const {
  std::vector<std::string> units(n_, "rad");
  units.resize(2 * n_, "rad/s");
  return units;
}

std::vector<std::string> PlanarRobot::InputUnits() const { return std::vector<std::string>(num_inputs(), "N m"); }

nlohmann::json PlanarRobot::DrawingJson() const {
  // Per link: its parent, joint, coordinate (with sign and offset), and segments from its joint to
  // its children's joints and to its points, and its masses: enough for forward kinematics.
  const PlanarRobotDescription& d = description_;
  const auto vec = [](const PlanarVector& v) { return nlohmann::json::array({v.along, v.across}); };
  nlohmann::json links = nlohmann::json::array();
  for (int k = 0; k < n_; ++k) {
    const PlanarLink& l = d.links[k];
    nlohmann::json segments = nlohmann::json::array(), masses = nlohmann::json::array(), points = nlohmann::json::object();
    for (int c = 0; c < n_; ++c) {
      if (d.links[c].parent == k) segments.push_back({vec({}), vec(d.links[c].joint)});
    }
    for (const auto& [name, p] : l.points) {
      segments.push_back({vec({}), vec(p)});
      points[name] = vec(p);
    }
    if (l.mass > 0.0) masses.push_back(vec(l.center_of_mass));
    for (const auto& pm : l.point_masses) masses.push_back(vec(pm.position));
    links.push_back({{"name", l.name},
                     {"coordinate", k},
                     {"coordinate_sign", l.coordinate_sign},
                     {"angle_offset", l.angle_offset},
                     {"parent", l.parent < 0 ? nlohmann::json(nullptr) : nlohmann::json(l.parent)},
                     {"joint", vec(l.joint)},
                     {"segments", segments},
                     {"masses", masses},
                     {"points", points}});
  }
  return {{"type", "links"},
          {"angles", d.relative_angles ? "relative" : "absolute"},
          {"links", links},
          {"stance_foot", {d.stance_foot.link, vec(d.stance_foot.position)}},
          {"swing_foot", {d.swing_foot.link, vec(d.swing_foot.position)}}};
}

TerrainSpec PlanarRobot::Terrain() const {
  if (description_.terrain == "slope") {
    const double limit = 30.0 * std::numbers::pi / 180.0;
    return {"slope", "rad", {"deg", "rad"}, -limit, limit};
  }
  return {"height", "m", {"m"}, -0.5, 0.5};
}

template <typename T, typename Coordinates>
PlanarRobot::Kinematics<T> PlanarRobot::Kinematic(const Coordinates& q, const std::vector<int>* links) const {
  using std::cos;
  using std::sin;
  Kinematics<T> k;
  k.s.resize(n_);
  k.c.resize(n_);
  k.joint.resize(2, n_);
  const int count = links ? static_cast<int>(links->size()) : n_;
  for (int index = 0; index < count; ++index) {
    const int j = links ? (*links)[index] : index;
    T theta(theta_offset_[j]);
    for (const CoordinateWeight& term : theta_terms_[j]) theta += q[term.coordinate] * term.weight;
    k.s[j] = sin(theta);
    k.c[j] = cos(theta);
    const int parent = description_.links[j].parent;
    if (parent < 0) {
      k.joint(0, j) = T(0.0);
      k.joint(1, j) = T(0.0);
    } else {
      k.joint.col(j) = k.joint.col(parent) + Rotate<T>(k.s[parent], k.c[parent], description_.links[j].joint);
    }
  }
  return k;
}

template <typename T>
Eigen::Matrix<T, 2, 1> PlanarRobot::Position(const Kinematics<T>& k, int link, const PlanarVector& local) const {
  return k.joint.col(link) + Rotate<T>(k.s[link], k.c[link], local);
}

template <typename T>
PlanarRobot::PlanarColumns<T> PlanarRobot::PositionJacobian(const Kinematics<T>& k, int link,
                                                            const PlanarVector& local) const {
  // d position / d theta_j for the links j on the path, then through d theta / d q.
  PlanarColumns<T> J = PlanarColumns<T>::Zero(2, n_);
  const std::vector<int>& path = path_[link];
  for (std::size_t i = 0; i < path.size(); ++i) {
    const int j = path[i];
    const PlanarVector& v = i + 1 < path.size() ? description_.links[path[i + 1]].joint : local;
    const Eigen::Matrix<T, 2, 1> d = RotateDerivative<T>(k.s[j], k.c[j], v);
    for (const CoordinateWeight& term : theta_terms_[j]) {
      J(0, term.coordinate) += d[0] * term.weight;
      J(1, term.coordinate) += d[1] * term.weight;
    }
  }
  return J;
}

template <typename T>
void PlanarRobot::MassMatrixAndBias(const VectorX<T>& x, SmallMatrix<T>* M, SmallVector<T>* h) const {
  using std::cos;
  using std::sin;
  // The absolute angles' sines and cosines, and their rates (read only with h).
  SmallVector<T> s(n_), c(n_), rate(h ? n_ : 0);
  for (int j = 0; j < n_; ++j) {
    T theta(theta_offset_[j]);
    for (const CoordinateWeight& term : theta_terms_[j]) theta += x[term.coordinate] * term.weight;
    s[j] = sin(theta);
    c[j] = cos(theta);
    if (h) {
      rate[j] = T(0.0);
      for (const CoordinateWeight& term : theta_terms_[j]) rate[j] += x[n_ + term.coordinate] * term.weight;
    }
  }
  // M_theta and h_theta (the header's pair form).
  SmallMatrix<T> M_theta = SmallMatrix<T>::Zero(n_, n_);
  SmallVector<T> h_theta(h ? n_ : 0);
  for (int j = 0; j < n_; ++j) {
    M_theta(j, j) = T(theta_diagonal_[j]);
    if (h) h_theta[j] = RotateDerivative<T>(s[j], c[j], mass_moments_[j])[1] * description_.gravity;
  }
  for (const LinkPair& pair : link_pairs_) {
    const int j = pair.j, k = pair.k;
    const T cos_jk = c[k] * c[j] + s[k] * s[j], sin_jk = s[k] * c[j] - c[k] * s[j];  // of theta_k - theta_j
    const T m = cos_jk * pair.alpha + sin_jk * pair.beta;
    M_theta(j, k) = m;
    M_theta(k, j) = m;
    if (h) {
      const T t = sin_jk * pair.alpha - cos_jk * pair.beta;
      h_theta[j] -= rate[k] * rate[k] * t;
      h_theta[k] += rate[j] * rate[j] * t;
    }
  }
  // M = W' M_theta W and h = W' h_theta, over W's nonzero entries.
  SmallMatrix<T> M_theta_W = SmallMatrix<T>::Zero(n_, n_);
  for (int k = 0; k < n_; ++k) {
    for (const CoordinateWeight& term : theta_terms_[k]) {
      for (int j = 0; j < n_; ++j) M_theta_W(j, term.coordinate) += M_theta(j, k) * term.weight;
    }
  }
  *M = SmallMatrix<T>::Zero(n_, n_);
  if (h) *h = SmallVector<T>::Zero(n_);
  for (int j = 0; j < n_; ++j) {
    for (const CoordinateWeight& term : theta_terms_[j]) {
      for (int b = 0; b <= term.coordinate; ++b) (*M)(term.coordinate, b) += M_theta_W(j, b) * term.weight;
      if (h) (*h)[term.coordinate] += h_theta[j] * term.weight;
    }
  }
  for (int a = 0; a < n_; ++a) {
    for (int b = 0; b < a; ++b) (*M)(b, a) = (*M)(a, b);  // symmetric to the last bit
  }
}

template <typename T>
void PlanarRobot::FlowTo(const VectorX<T>& x, const VectorX<T>& u, VectorX<T>& xdot) const {
  SmallMatrix<T> M;
  SmallVector<T> h;
  MassMatrixAndBias<T>(x, &M, &h);
  SmallVector<T> qddot = -h;
  for (int i = 0; i < n_; ++i) {
    for (int a = 0; a < num_inputs(); ++a) {
      if (B_(i, a) != 0.0) qddot[i] += u[a] * B_(i, a);
    }
  }
  FactorSpd<T>(M);
  SolveFactored<T>(M, qddot);
  xdot.head(n_) = x.tail(n_);
  xdot.tail(n_) = qddot;
}

template <typename T>
VectorX<T> PlanarRobot::DoFlow(const VectorX<T>& x, const VectorX<T>& u) const {
  VectorX<T> xdot(2 * n_);
  FlowTo<T>(x, u, xdot);
  return xdot;
}

void PlanarRobot::FlowInto(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd& xdot) const {
  FlowTo<double>(x, u, xdot);
}

void PlanarRobot::InputMatrixInto(const Eigen::VectorXd& x, Eigen::MatrixXd& B) const {
  // B = [0; M^-1 B_]: M at q once, factored once (the probe flows would build it per input).
  SmallMatrix<double> M;
  MassMatrixAndBias<double>(x, &M, nullptr);
  FactorSpd<double>(M);
  B.topRows(n_).setZero();
  SmallVector<double> column;
  for (int a = 0; a < num_inputs(); ++a) {
    column = B_.col(a);
    SolveFactored<double>(M, column);
    B.col(a).tail(n_) = column;
  }
}

template <typename T>
T PlanarRobot::DoGuard(const VectorX<T>& x, const VectorX<T>& /*u*/, double h) const {
  const PlanarRobotDescription& d = description_;
  if (d.guard_coefficients.size() > 0) {
    T g(h);
    for (int i = 0; i < n_; ++i) {
      if (d.guard_coefficients[i] != 0.0) g += x[i] * d.guard_coefficients[i];
    }
    return g;
  }
  const Kinematics<T> k = Kinematic<T>(x);
  const Eigen::Matrix<T, 2, 1> swing =
      Position<T>(k, d.swing_foot.link, d.swing_foot.position) - Position<T>(k, d.stance_foot.link, d.stance_foot.position);
  if (slope_terrain_) return swing[1] * std::cos(h) + swing[0] * std::sin(h);  // across the slope
  return swing[1] - h;
}

template <typename T>
T PlanarRobot::DoGuardActivation(const VectorX<T>& x) const {
  const PlanarRobotDescription& d = description_;
  if (d.armed_plus >= 0) return x[d.armed_plus] - x[d.armed_minus];
  const Kinematics<T> k = Kinematic<T>(x);
  return Position<T>(k, d.swing_foot.link, d.swing_foot.position)[0] -
         Position<T>(k, d.stance_foot.link, d.stance_foot.position)[0];
}

template <typename T>
T PlanarRobot::DoPhase(const VectorX<T>& x) const {
  const PlanarRobotDescription& d = description_;
  if (d.phase_coordinate >= 0) return x[d.phase_coordinate];
  const Kinematics<T> k = Kinematic<T>(x, &phase_links_);
  return Position<T>(k, d.phase_point->link, d.phase_point->position)[0] -
         Position<T>(k, d.stance_foot.link, d.stance_foot.position)[0];
}

template <typename T>
VectorX<T> PlanarRobot::DoReset(const VectorX<T>& x, const VectorX<T>& /*u*/) const {
  const VectorX<T> q = x.head(n_), qdot = x.tail(n_);
  const Kinematics<T> k = Kinematic<T>(q);
  const PlanarRobotDescription& d = description_;
  const int ne = n_ + 2;
  // The floating-base mass matrix over q_e = [p, q], p the stance foot's position: a body at
  // p + r(q) - r_foot(q) has the velocity Jacobian [I, J - J_foot].
  const PlanarColumns<T> J_foot = PositionJacobian<T>(k, d.stance_foot.link, d.stance_foot.position);
  MatrixX<T> M = MatrixX<T>::Zero(ne, ne);
  const auto add_body = [&](int link, const PlanarVector& at, double mass) {
    if (mass == 0.0) return;
    MatrixX<T> J = MatrixX<T>::Zero(2, ne);
    J(0, 0) = T(1.0);
    J(1, 1) = T(1.0);
    J.rightCols(n_) = PositionJacobian<T>(k, link, at) - J_foot;
    M += (J.transpose() * J) * T(mass);
  };
  for (int j = 0; j < n_; ++j) {
    const PlanarLink& l = d.links[j];
    add_body(j, l.center_of_mass, l.mass);
    for (const PlanarLink::PointMass& p : l.point_masses) add_body(j, p.position, p.mass);
    for (int a = 0; a < n_; ++a) {
      for (int b = 0; b < n_; ++b) {
        const double w = l.inertia * theta_by_q_(j, a) * theta_by_q_(j, b);
        if (w != 0.0) M(2 + a, 2 + b) += T(w);
      }
    }
  }
  MatrixX<T> Jc = MatrixX<T>::Zero(2, ne);
  Jc(0, 0) = T(1.0);
  Jc(1, 1) = T(1.0);
  Jc.rightCols(n_) = PositionJacobian<T>(k, d.swing_foot.link, d.swing_foot.position) - J_foot;
  VectorX<T> v = VectorX<T>::Zero(ne);
  v.tail(n_) = qdot;
  // The impulse that stops the swing foot: v+ = v- - M^-1 Jc' (Jc M^-1 Jc')^-1 Jc v-.
  const MatrixX<T> MinvJt = SolveSpd<T>(M, MatrixX<T>(Jc.transpose()));
  const MatrixX<T> foot_inertia = Jc * MinvJt;
  const VectorX<T> foot_velocity = Jc * v;
  const VectorX<T> impulse = -SolveSpd<T>(foot_inertia, foot_velocity);
  const VectorX<T> v_post = v + MinvJt * impulse;
  VectorX<T> out(2 * n_);
  for (int i = 0; i < n_; ++i) {
    T qi(0.0), vi(0.0);
    for (int j = 0; j < n_; ++j) {
      if (d.relabel(i, j) != 0.0) {
        qi += q[j] * d.relabel(i, j);
        vi += v_post[2 + j] * d.relabel(i, j);
      }
    }
    out[i] = qi;
    out[n_ + i] = vi;
  }
  return out;
}

PlanarRobot::ImpactReport PlanarRobot::Impact(const Eigen::VectorXd& x) const {
  // The same construction in plain numbers, keeping the impulse and the old foot's velocity.
  const Eigen::VectorXd q = x.head(n_), qdot = x.tail(n_);
  const Kinematics<double> k = Kinematic<double>(q);
  const PlanarRobotDescription& d = description_;
  const int ne = n_ + 2;
  const PlanarColumns<double> J_foot = PositionJacobian<double>(k, d.stance_foot.link, d.stance_foot.position);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(ne, ne);
  for (int j = 0; j < n_; ++j) {
    const PlanarLink& l = d.links[j];
    const auto add = [&](const PlanarVector& at, double mass) {
      Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2, ne);
      J.leftCols(2).setIdentity();
      J.rightCols(n_) = PositionJacobian<double>(k, j, at) - J_foot;
      M += mass * J.transpose() * J;
    };
    add(l.center_of_mass, l.mass);
    for (const PlanarLink::PointMass& p : l.point_masses) add(p.position, p.mass);
    M.bottomRightCorner(n_, n_) += l.inertia * theta_by_q_.row(j).transpose() * theta_by_q_.row(j);
  }
  Eigen::MatrixXd Jc = Eigen::MatrixXd::Zero(2, ne);
  Jc.leftCols(2).setIdentity();
  Jc.rightCols(n_) = PositionJacobian<double>(k, d.swing_foot.link, d.swing_foot.position) - J_foot;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(ne);
  v.tail(n_) = qdot;
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  const Eigen::MatrixXd MinvJt = llt.solve(Jc.transpose());
  ImpactReport report;
  report.impulse = -(Jc * MinvJt).ldlt().solve(Jc * v);
  const Eigen::VectorXd v_post = v + MinvJt * report.impulse;
  report.old_stance_foot_velocity = v_post.head(2);
  report.post_impact_state.resize(2 * n_);
  report.post_impact_state << q, v_post.tail(n_);
  return report;
}

std::optional<std::string> PlanarRobot::ImpactFault(const Eigen::VectorXd& x, const Eigen::VectorXd& /*u*/) const {
  const ImpactReport r = Impact(x);
  if (!(r.impulse[1] > 0.0)) {
    return "impact: the impulse pulls the swing foot into the ground (vertical impulse " + FormatNumber(r.impulse[1]) +
           " N s)";
  }
  if (r.old_stance_foot_velocity[1] < 0.0) {
    return "impact: the old stance foot does not leave the ground (vertical velocity " +
           FormatNumber(r.old_stance_foot_velocity[1]) + " m/s)";
  }
  return std::nullopt;
}

std::optional<std::string> PlanarRobot::FallReason(const Eigen::VectorXd& x, double h) const {
  if (!x.allFinite()) return "state is not finite";
  const Eigen::VectorXd q = x.head(n_);
  const Kinematics<double> k = Kinematic<double>(q);
  const PlanarRobotDescription& d = description_;
  const Eigen::Vector2d foot = Position<double>(k, d.stance_foot.link, d.stance_foot.position);
  // The ground through the stance foot: a slope descending at angle h, or flat at 0 up to the step
  // and at h after it; a point below both is below the ground wherever the step begins.
  const auto below = [&](const Eigen::Vector2d& p) {
    const Eigen::Vector2d r = p - foot;
    if (d.terrain == "slope") return r[1] < -r[0] * std::tan(h) - 1e-9;
    return r[1] < std::min(0.0, h) - 1e-9;
  };
  for (const auto& point : d.AllPoints()) {
    if (point.name == d.swing_foot.name || point.name == d.stance_foot.name) continue;
    if (below(Position<double>(k, point.link, point.position))) return point.name + " below the ground";
  }
  for (int j = 0; j < n_; ++j) {
    if (d.links[j].parent >= 0 && below(k.joint.col(j))) return "the joint of " + d.links[j].name + " below the ground";
  }
  return std::nullopt;
}

double PlanarRobot::Energy(const Eigen::VectorXd& x) const {
  const Eigen::VectorXd q = x.head(n_), qdot = x.tail(n_);
  const Kinematics<double> k = Kinematic<double>(q);
  const PlanarRobotDescription& d = description_;
  const Eigen::Vector2d foot = Position<double>(k, d.stance_foot.link, d.stance_foot.position);
  double potential = 0.0;
  for (int j = 0; j < n_; ++j) {
    const PlanarLink& l = d.links[j];
    potential += l.mass * d.gravity * (Position<double>(k, j, l.center_of_mass)[1] - foot[1]);
    for (const PlanarLink::PointMass& p : l.point_masses) {
      potential += p.mass * d.gravity * (Position<double>(k, j, p.position)[1] - foot[1]);
    }
  }
  return 0.5 * qdot.dot(MassMatrix(q) * qdot) + potential;
}

Eigen::VectorXd PlanarRobot::GaitGuess(double /*terrain*/) const {
  if (description_.guess_posture.empty()) {
    throw std::runtime_error("the robot's description gives no gait_guess (a post-impact state) to search a "
                             "passive gait from");
  }
  return Eigen::Map<const Eigen::VectorXd>(description_.guess_posture.data(),
                                           static_cast<Eigen::Index>(description_.guess_posture.size()));
}

Eigen::Vector2d PlanarRobot::PointPosition(const Eigen::VectorXd& q, const std::string& point) const {
  const Kinematics<double> k = Kinematic<double>(q);
  const PlanarRobotDescription& d = description_;
  const Eigen::Vector2d foot = Position<double>(k, d.stance_foot.link, d.stance_foot.position);
  for (const auto& p : d.AllPoints()) {
    if (p.name == point) return Position<double>(k, p.link, p.position) - foot;
  }
  throw std::invalid_argument("no point named " + point);
}

Eigen::MatrixXd PlanarRobot::MassMatrix(const Eigen::VectorXd& q) const {
  SmallMatrix<double> M;
  MassMatrixAndBias<double>(q, &M, nullptr);
  return M;
}

Eigen::VectorXd PlanarRobot::Bias(const Eigen::VectorXd& x) const {
  SmallMatrix<double> M;
  SmallVector<double> h;
  MassMatrixAndBias<double>(x, &M, &h);
  return h;
}

double PlanarRobot::AngularMomentumAbout(const Eigen::VectorXd& q_e, const Eigen::VectorXd& v_e,
                                         const Eigen::Vector2d& point) const {
  const Eigen::VectorXd q = q_e.tail(n_), qdot = v_e.tail(n_);
  const Kinematics<double> k = Kinematic<double>(q);
  const PlanarRobotDescription& d = description_;
  const Eigen::Vector2d foot = Position<double>(k, d.stance_foot.link, d.stance_foot.position);
  const PlanarColumns<double> J_foot = PositionJacobian<double>(k, d.stance_foot.link, d.stance_foot.position);
  double momentum = 0.0;
  for (int j = 0; j < n_; ++j) {
    const PlanarLink& l = d.links[j];
    const auto add = [&](const PlanarVector& at, double mass) {
      const Eigen::Vector2d r = q_e.head(2) + Position<double>(k, j, at) - foot - point;
      const Eigen::Vector2d v = v_e.head(2) + (PositionJacobian<double>(k, j, at) - J_foot) * qdot;
      momentum += mass * (r.x() * v.y() - r.y() * v.x());
    };
    add(l.center_of_mass, l.mass);
    for (const PlanarLink::PointMass& p : l.point_masses) add(p.position, p.mass);
    // A body's spin about its centre: clockwise angles, counter-clockwise momentum.
    momentum -= l.inertia * theta_by_q_.row(j).dot(qdot);
  }
  return momentum;
}

#define RLC_PLANAR_ROBOT_INSTANTIATE(T)                                                       \
  template VectorX<T> PlanarRobot::DoFlow(const VectorX<T>&, const VectorX<T>&) const;        \
  template T PlanarRobot::DoGuard(const VectorX<T>&, const VectorX<T>&, double) const;        \
  template VectorX<T> PlanarRobot::DoReset(const VectorX<T>&, const VectorX<T>&) const;       \
  template T PlanarRobot::DoPhase(const VectorX<T>&) const;                                   \
  template T PlanarRobot::DoGuardActivation(const VectorX<T>&) const;
RLC_PLANAR_ROBOT_INSTANTIATE(double)
RLC_PLANAR_ROBOT_INSTANTIATE(Jet1<PlanarRobot::kJetCapacity>)
RLC_PLANAR_ROBOT_INSTANTIATE(Jet2<PlanarRobot::kJetCapacity>)
RLC_PLANAR_ROBOT_INSTANTIATE(SymmetricJet3<PlanarRobot::kJetCapacity>)
#undef RLC_PLANAR_ROBOT_INSTANTIATE

}  // namespace rlc

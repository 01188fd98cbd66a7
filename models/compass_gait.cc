#include "models/compass_gait.h"

#include <numbers>

#include "common/input_error.h"
#include "common/json_reader.h"

namespace rlc {

std::vector<ParameterSpec> CompassGait::ParameterSpecs() {
  return {
      {"mass_hip", 10.0, 0.0, 1e4, "kg", "point mass at the hip (m_h)"},
      {"mass_leg", 5.0, 0.0, 1e4, "kg", "point mass of each leg (m)"},
      {"length_leg", 1.0, 0.0, 100.0, "m", "leg length, foot to hip (l)"},
      {"center_of_mass_leg", 0.5, 0.0, 100.0, "m",
       "distance from the hip to the leg's mass (b, must be < l)"},
      {"gravity", 9.81, 0.0, 100.0, "m/s^2", "gravitational acceleration (g)"},
  };
}

std::vector<ParameterRelation> CompassGait::ParameterRelations() {
  // The leg's mass lies on the leg (a = l - b > 0).
  return {{"center_of_mass_leg", ParameterRelation::Comparison::kLess, 1.0, "length_leg", "must be < length_leg"}};
}

TerrainSpec CompassGait::TerrainParameter() {
  // Slopes beyond 30 degrees are far outside any compass gait gait; reject them early.
  const double limit = 30.0 * std::numbers::pi / 180.0;
  return {"slope", "rad", {"deg", "rad"}, -limit, limit};
}

CompassGait::CompassGait(const std::map<std::string, double>& parameters,
                         const Eigen::VectorXd& input_lower, const Eigen::VectorXd& input_upper)
    : AutoDiffModel(kName, 4, 1, ParameterSpecs(),
                    ParametersWithDefaults(ParameterSpecs(), ParameterRelations(), parameters, kName), input_lower,
                    input_upper) {
  mh_ = parameter("mass_hip");
  m_ = parameter("mass_leg");
  l_ = parameter("length_leg");
  b_ = parameter("center_of_mass_leg");
  a_ = l_ - b_;
  g_ = parameter("gravity");
  m11_ = mh_ * l_ * l_ + m_ * (l_ * l_ + a_ * a_);
  m22_ = m_ * b_ * b_;
}

std::vector<std::string> CompassGait::StateNames() const {
  return {"stance", "swing", "stancedot", "swingdot"};
}

template <typename T>
CompassGait::FlowTerms<T> CompassGait::TermsOfFlow(const T& st, const T& sw, const T& stdot, const T& swdot) const {
  using std::cos;
  using std::sin;
  FlowTerms<T> terms;
  // One angle for both (cos is even): a sine and a cosine of the same argument compile to one
  // sincos for doubles.
  const T d = st - sw;
  terms.m12 = -m_ * l_ * b_ * cos(d);
  const T s = sin(d);
  terms.bias1 = -m_ * l_ * b_ * swdot * swdot * s - (mh_ * l_ + m_ * (a_ + l_)) * g_ * sin(st);
  terms.bias2 = m_ * l_ * b_ * stdot * stdot * s + m_ * b_ * g_ * sin(sw);
  terms.det = m11_ * m22_ - terms.m12 * terms.m12;
  return terms;
}

template <typename T>
VectorX<T> CompassGait::DoFlow(const VectorX<T>& x, const VectorX<T>& u) const {
  const FlowTerms<T> terms = TermsOfFlow(x[0], x[1], x[2], x[3]);
  VectorX<T> xdot(4);
  xdot[0] = x[2];
  xdot[1] = x[3];
  xdot[2] = StanceAcceleration(terms, u[0]);
  xdot[3] = SwingAcceleration(terms, u[0]);
  return xdot;
}

void CompassGait::FlowInto(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::VectorXd& xdot) const {
  const FlowTerms<double> terms = TermsOfFlow(x[0], x[1], x[2], x[3]);
  xdot[0] = x[2];
  xdot[1] = x[3];
  xdot[2] = StanceAcceleration(terms, u[0]);
  xdot[3] = SwingAcceleration(terms, u[0]);
}

void CompassGait::InputMatrixInto(const Eigen::VectorXd& x, Eigen::MatrixXd& B) const {
  // B = M^-1 [-1; 1] on the accelerations in closed form: it needs M alone (one cosine), where a
  // flow needs four sines and cosines.
  const double m12 = -m_ * l_ * b_ * std::cos(x[1] - x[0]);
  const double det = m11_ * m22_ - m12 * m12;
  B(0, 0) = 0.0;
  B(1, 0) = 0.0;
  B(2, 0) = -(m22_ + m12) / det;
  B(3, 0) = (m11_ + m12) / det;
}

template <typename T>
Eigen::Matrix<T, 4, 4> CompassGait::FloatingBaseMassMatrix(const T& st, const T& sw) const {
  using std::cos;
  using std::sin;
  // Jacobians of the three point masses' positions with respect to q.
  const T zero = ConstantLike(0.0, st), one = ConstantLike(1.0, st);
  Eigen::Matrix<T, 2, 4> j_stance_leg, j_hip, j_swing_leg;
  j_stance_leg << one, zero, a_ * cos(st), zero, zero, one, -a_ * sin(st), zero;
  j_hip << one, zero, l_ * cos(st), zero, zero, one, -l_ * sin(st), zero;
  j_swing_leg << one, zero, l_ * cos(st), -b_ * cos(sw), zero, one, -l_ * sin(st), b_ * sin(sw);
  // Scalars enter as T: Eigen does not multiply a double into a matrix of nested AutoDiff.
  const T m = ConstantLike(m_, st), mh = ConstantLike(mh_, st);
  Eigen::Matrix<T, 4, 4> mass = (j_stance_leg.transpose() * j_stance_leg) * m;
  mass += (j_hip.transpose() * j_hip) * mh;
  mass += (j_swing_leg.transpose() * j_swing_leg) * m;
  return mass;
}

template <typename T>
Eigen::Matrix<T, 2, 4> CompassGait::SwingFootJacobian(const T& st, const T& sw) const {
  using std::cos;
  using std::sin;
  const T zero = ConstantLike(0.0, st), one = ConstantLike(1.0, st);
  Eigen::Matrix<T, 2, 4> j;
  j << one, zero, l_ * cos(st), -l_ * cos(sw), zero, one, -l_ * sin(st), l_ * sin(sw);
  return j;
}

template <typename T>
VectorX<T> CompassGait::DoReset(const VectorX<T>& x, const VectorX<T>& /*u*/) const {
  const Eigen::Matrix<T, 4, 4> mass = FloatingBaseMassMatrix(x[0], x[1]);
  const Eigen::Matrix<T, 2, 4> jac = SwingFootJacobian(x[0], x[1]);
  const Eigen::Matrix<T, 4, 4> mass_inv = mass.inverse();
  const Eigen::Matrix<T, 2, 2> foot_inertia = jac * mass_inv * jac.transpose();
  Eigen::Matrix<T, 4, 1> v_pre;
  const T zero = ConstantLike(0.0, x[0]);
  v_pre << zero, zero, x[2], x[3];
  // The impulse that brings the swing foot to rest: v+ = v- - M^-1 J' (J M^-1 J')^-1 J v-.
  const Eigen::Matrix<T, 4, 1> v_post =
      v_pre - mass_inv * jac.transpose() * (foot_inertia.inverse() * (jac * v_pre));
  VectorX<T> x_post(4);
  x_post << x[1], x[0], v_post[3], v_post[2];
  return x_post;
}

nlohmann::json CompassGait::DrawingJson() const {
  // The two-link tree in the planar robots' convention (models/planar_robot.h): each leg's axis
  // points from its foot to the hip.
  return {{"type", "links"},
          {"angles", "absolute"},
          {"links",
           {{{"name", "stance_leg"}, {"coordinate", 0}, {"parent", nullptr}, {"joint", {0.0, 0.0}},
             {"segments", {{{0.0, 0.0}, {l_, 0.0}}}},
             {"masses", {{a_, 0.0}, {l_, 0.0}}}},
            {{"name", "swing_leg"}, {"coordinate", 1}, {"parent", 0}, {"joint", {l_, 0.0}},
             {"segments", {{{0.0, 0.0}, {-l_, 0.0}}}},
             {"masses", {{-b_, 0.0}}}}}},
          {"stance_foot", {0, {0.0, 0.0}}},
          {"swing_foot", {1, {-l_, 0.0}}}};
}

std::optional<std::string> CompassGait::FallReason(const Eigen::VectorXd& x, double slope) const {
  const double half_pi = std::numbers::pi / 2.0;
  if (std::fabs(x[0]) >= half_pi) return "stance leg passed 90 degrees";
  // Hip height above the slope through the stance foot: l cos(stance - slope) / cos(slope).
  if (std::cos(x[0] - slope) <= 0.0) return "hip below the ground";
  if (!x.allFinite()) return "state is not finite";
  return std::nullopt;
}

double CompassGait::Energy(const Eigen::VectorXd& x) const {
  const double st = x[0], sw = x[1], stdot = x[2], swdot = x[3];
  const double m11 = mh_ * l_ * l_ + m_ * (l_ * l_ + a_ * a_);
  const double m12 = -m_ * l_ * b_ * std::cos(sw - st);
  const double m22 = m_ * b_ * b_;
  const double kinetic = 0.5 * (m11 * stdot * stdot + 2.0 * m12 * stdot * swdot + m22 * swdot * swdot);
  const double potential = g_ * ((m_ * a_ + mh_ * l_ + m_ * l_) * std::cos(st) - m_ * b_ * std::cos(sw));
  return kinetic + potential;
}

Eigen::Vector2d CompassGait::SwingFootPosition(const Eigen::VectorXd& x) const {
  return {l_ * (std::sin(x[0]) - std::sin(x[1])), l_ * (std::cos(x[0]) - std::cos(x[1]))};
}

double CompassGait::AngularMomentumAbout(const Eigen::Vector4d& q, const Eigen::Vector4d& v,
                                         const Eigen::Vector2d& point) const {
  const double st = q[2], sw = q[3];
  const Eigen::Vector2d foot = q.head<2>();
  const Eigen::Vector2d stance_dir(std::sin(st), std::cos(st));
  const Eigen::Vector2d swing_dir(std::sin(sw), std::cos(sw));
  const Eigen::Vector2d d_stance_dir(std::cos(st), -std::sin(st));
  const Eigen::Vector2d d_swing_dir(std::cos(sw), -std::sin(sw));
  const Eigen::Vector2d foot_vel = v.head<2>();
  struct PointMass {
    double mass;
    Eigen::Vector2d position;
    Eigen::Vector2d velocity;
  };
  const Eigen::Vector2d hip = foot + l_ * stance_dir;
  const Eigen::Vector2d hip_vel = foot_vel + l_ * v[2] * d_stance_dir;
  const PointMass masses[] = {
      {m_, foot + a_ * stance_dir, foot_vel + a_ * v[2] * d_stance_dir},
      {mh_, hip, hip_vel},
      {m_, hip - b_ * swing_dir, hip_vel - b_ * v[3] * d_swing_dir},
  };
  double momentum = 0.0;
  for (const PointMass& p : masses) {
    const Eigen::Vector2d r = p.position - point;
    momentum += p.mass * (r.x() * p.velocity.y() - r.y() * p.velocity.x());
  }
  return momentum;
}

#define RLC_COMPASS_GAIT_INSTANTIATE(T)                                              \
  template VectorX<T> CompassGait::DoFlow(const VectorX<T>&, const VectorX<T>&) const; \
  template VectorX<T> CompassGait::DoReset(const VectorX<T>&, const VectorX<T>&) const;
RLC_COMPASS_GAIT_INSTANTIATE(double)
RLC_COMPASS_GAIT_INSTANTIATE(Jet1<CompassGait::kJetCapacity>)
RLC_COMPASS_GAIT_INSTANTIATE(Jet2<CompassGait::kJetCapacity>)
RLC_COMPASS_GAIT_INSTANTIATE(SymmetricJet3<CompassGait::kJetCapacity>)
#undef RLC_COMPASS_GAIT_INSTANTIATE

}  // namespace rlc

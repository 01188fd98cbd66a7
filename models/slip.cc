#include "models/slip.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/input_error.h"
#include "common/json_reader.h"

namespace rlc {
namespace {

// A T-typed zero with the derivative layout of `like`.
template <typename T>
Eigen::Matrix<T, 4, 1> Vector4Like(const T& a, const T& b, const T& c, const T& d) {
  Eigen::Matrix<T, 4, 1> w;
  w << a, b, c, d;
  return w;
}

}  // namespace

std::vector<ParameterSpec> Slip::ParameterSpecs() {
  return {
      {"mass", 80.0, 0.0, 1e4, "kg", "point mass (m)"},
      {"rest_length", 1.0, 0.0, 100.0, "m", "rest length of the spring leg (l0)"},
      {"stiffness", 20000.0, 0.0, 1e8, "N/m", "leg stiffness (k)"},
      {"gravity", 9.81, 0.0, 100.0, "m/s^2", "gravitational acceleration (g)"},
      {"apex_height", 1.0, 0.0, 100.0, "m",
       "apex height of the nominal gait (the starting guess and the deadbeat reference), above the "
       "nominal ground"},
      {"apex_speed", 5.0, 0.0, 100.0, "m/s", "forward speed at the nominal apex"},
  };
}

std::vector<ParameterRelation> Slip::ParameterRelations() {
  return {{"apex_height", ParameterRelation::Comparison::kGreater, 0.5, "rest_length", "must be above half the rest length"}};
}

TerrainSpec Slip::TerrainParameter() {
  // Ground heights beyond half a leg are far outside any SLIP gait; reject them early.
  return {"height", "m", {"m"}, -0.5, 0.5};
}

Slip::Slip(const std::map<std::string, double>& parameters, const Eigen::VectorXd& input_lower,
           const Eigen::VectorXd& input_upper)
    : AutoDiffModel(kName, 4, 1, ParameterSpecs(), ParametersWithDefaults(ParameterSpecs(), ParameterRelations(), parameters, kName),
                    input_lower, input_upper) {
  m_ = parameter("mass");
  l0_ = parameter("rest_length");
  k_ = parameter("stiffness");
  g_ = parameter("gravity");
  apex_height_ = parameter("apex_height");
  apex_speed_ = parameter("apex_speed");
}

template <typename T>
Eigen::Matrix<T, 4, 1> Slip::StanceRate(const Eigen::Matrix<T, 4, 1>& w) const {
  using std::sqrt;
  const T r = sqrt(w[0] * w[0] + w[1] * w[1]);
  // Spring force along the leg, per unit mass and per unit of the foot-to-mass vector.
  const T spring = (l0_ / r - 1.0) * (k_ / m_);
  return Vector4Like<T>(w[2], w[3], spring * w[0], spring * w[1] - g_);
}

template <typename T>
Eigen::Matrix<T, 4, 1> Slip::IntegrateStance(const Eigen::Matrix<T, 4, 1>& w0, const T& duration) const {
  // Component loops with T-typed step factors: Eigen does not scale a vector of nested AutoDiff by
  // a double.
  using Vec = Eigen::Matrix<T, 4, 1>;
  const T h = duration / static_cast<double>(kStanceSteps);
  const T half = h * 0.5, sixth = h / 6.0;
  const auto along = [](const Vec& w, const Vec& k, const T& factor) {
    Vec out;
    for (int j = 0; j < 4; ++j) out[j] = w[j] + k[j] * factor;
    return out;
  };
  Vec w = w0;
  for (int i = 0; i < kStanceSteps; ++i) {
    const Vec k1 = StanceRate<T>(w);
    const Vec k2 = StanceRate<T>(along(w, k1, half));
    const Vec k3 = StanceRate<T>(along(w, k2, half));
    const Vec k4 = StanceRate<T>(along(w, k3, h));
    for (int j = 0; j < 4; ++j) w[j] += (k1[j] + (k2[j] + k3[j]) * 2.0 + k4[j]) * sixth;
  }
  return w;
}

Slip::StanceTime Slip::FindStanceTime(const Eigen::Vector4d& w0) const {
  if (!w0.allFinite()) throw std::runtime_error("the touchdown state is not finite");
  if (w0[0] * w0[2] + w0[1] * w0[3] >= 0.0) {
    throw std::runtime_error("the leg does not compress at touchdown (the mass moves away from the foot)");
  }
  if (w0[1] <= 0.0) throw std::runtime_error("the leg touches down at or above the horizontal");
  // March the real stance with small steps until the leg is back at rest length: a bracket.
  const double spring_period = 2.0 * 3.14159265358979323846 * std::sqrt(m_ / k_);
  const double dt = spring_period / 400.0;
  const double max_duration = 30.0 * spring_period;
  Eigen::Vector4d w = w0;
  double t = 0.0, r_prev = l0_;
  for (;;) {
    const Eigen::Vector4d k1 = StanceRate<double>(w);
    const Eigen::Vector4d k2 = StanceRate<double>(Eigen::Vector4d(w + 0.5 * dt * k1));
    const Eigen::Vector4d k3 = StanceRate<double>(Eigen::Vector4d(w + 0.5 * dt * k2));
    const Eigen::Vector4d k4 = StanceRate<double>(Eigen::Vector4d(w + dt * k3));
    w += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    t += dt;
    const double r = w.head<2>().norm();
    if (w[1] <= 0.0) throw std::runtime_error("the runner fell in stance (the body reached the ground)");
    if (r < 0.05 * l0_) throw std::runtime_error("the leg compressed to under 5% of its rest length");
    if (r >= l0_) {
      t -= dt * (r - l0_) / (r - r_prev);  // linear estimate inside the last step
      break;
    }
    if (t > max_duration) throw std::runtime_error("the runner never lifts off (stance longer than 30 spring periods)");
    r_prev = r;
  }
  // Newton on the discrete stance map F(T) = |p(T)|^2 - l0^2, dF/dT by forward AD in T.
  using AdT = Jet1<1>;
  const Eigen::Matrix<AdT, 4, 1> w0_ad = w0.cast<AdT>();
  StanceTime out{t, 0.0};
  for (int iteration = 0; iteration < 30; ++iteration) {
    const AdT T(out.duration, 1, 0);
    const Eigen::Matrix<AdT, 4, 1> end = IntegrateStance<AdT>(w0_ad, T);
    const AdT F = end[0] * end[0] + end[1] * end[1] - l0_ * l0_;
    out.slope = F.d[0];
    if (!(out.slope > 0.0)) throw std::runtime_error("the leg does not extend at lift-off");
    const double step = F.v / out.slope;
    out.duration -= step;
    if (std::fabs(step) < 1e-15 * out.duration) return out;
  }
  if (!std::isfinite(out.duration) || out.duration <= 0.0) throw std::runtime_error("no lift-off time found");
  return out;  // converged to rounding (the last steps oscillate at 1e-16)
}

template <typename T>
VectorX<T> Slip::DoReset(const VectorX<T>& x, const VectorX<T>& u) const {
  using std::cos;
  using std::sin;
  const T& alpha = u[0];
  // Touchdown map (Delta_1): the foot at l0 (sin alpha, -cos alpha) from the mass.
  const T foot_x = x[0] + l0_ * sin(alpha);
  const T foot_y = x[1] - l0_ * cos(alpha);
  const Eigen::Matrix<T, 4, 1> w0 = Vector4Like<T>(x[0] - foot_x, x[1] - foot_y, x[2], x[3]);
  const Eigen::Vector4d w0_value(ValueOf(w0[0]), ValueOf(w0[1]), ValueOf(w0[2]), ValueOf(w0[3]));
  const StanceTime stance = FindStanceTime(w0_value);
  T duration = ConstantLike(stance.duration, x[0]);
  if constexpr (!std::is_same_v<T, double>) {
    // Implicit function theorem by Newton steps in the AD type with the slope at the root: each
    // step makes one more order of the duration's derivatives exact.
    for (int i = 0; i < JetOrder<T>::value; ++i) {
      const Eigen::Matrix<T, 4, 1> end = IntegrateStance<T>(w0, duration);
      duration = duration - (end[0] * end[0] + end[1] * end[1] - l0_ * l0_) / stance.slope;
    }
  }
  const Eigen::Matrix<T, 4, 1> w = IntegrateStance<T>(w0, duration);
  // Lift-off map (Delta_2): back to flight, x measured from the foot just left.
  VectorX<T> out(4);
  out << w[0], foot_y + w[1], w[2], w[3];
  return out;
}

std::optional<std::string> Slip::FallReason(const Eigen::VectorXd& x, double h) const {
  if (!x.allFinite()) return "state is not finite";
  if (x[1] - h <= 0.0) return "the body hit the ground";
  if (x[2] <= 0.0) return "the runner stopped moving forward";
  return std::nullopt;
}

double Slip::Energy(const Eigen::VectorXd& x) const {
  return m_ * g_ * x[1] + 0.5 * m_ * (x[2] * x[2] + x[3] * x[3]);
}

Eigen::VectorXd Slip::TouchdownState(const Apex& from, double alpha, double h, double* time_since_apex) const {
  const double drop = from.height - (h + l0_ * std::cos(alpha));
  if (!(drop > 0.0)) {
    throw std::runtime_error("the foot cannot reach ground " + FormatNumber(h) + " m at angle " +
                             FormatNumber(alpha) + " rad from an apex at " + FormatNumber(from.height) + " m");
  }
  const double t = std::sqrt(2.0 * drop / g_);
  if (time_since_apex) *time_since_apex = t;
  Eigen::VectorXd x(4);
  x << from.speed * t, h + l0_ * std::cos(alpha), from.speed, -g_ * t;
  return x;
}

Slip::Apex Slip::NextApex(const Apex& from, double alpha, double h) const {
  const Eigen::VectorXd touchdown = TouchdownState(from, alpha, h, nullptr);
  const Eigen::VectorXd lift_off = Reset(touchdown, Eigen::VectorXd::Constant(1, alpha));
  if (!(lift_off[3] > 0.0)) throw std::runtime_error("the runner leaves the ground moving down");
  if (!(lift_off[2] > 0.0)) throw std::runtime_error("the runner leaves the ground moving backward");
  return {lift_off[1] + lift_off[3] * lift_off[3] / (2.0 * g_), lift_off[2]};
}

double Slip::DeadbeatAngle(const Apex& apex, double h, double near) const {
  const auto excess = [&](double alpha) { return NextApex(apex, alpha, h).height - apex.height; };
  // Scan the input range for sign changes of the apex error, then bisect the one nearest `near`.
  const double lo = input_lower()[0], hi = input_upper()[0];
  const int samples = 240;
  double best_a = 0, best_b = 0, best_distance = std::numeric_limits<double>::infinity();
  double prev_alpha = 0, prev_value = 0;
  bool have_prev = false;
  for (int i = 0; i <= samples; ++i) {
    const double alpha = lo + (hi - lo) * i / samples;
    double value;
    try {
      value = excess(alpha);
    } catch (const std::runtime_error&) {
      have_prev = false;
      continue;
    }
    if (have_prev && (prev_value <= 0.0) != (value <= 0.0)) {
      const double distance = std::fabs(0.5 * (prev_alpha + alpha) - near);
      if (distance < best_distance) {
        best_distance = distance;
        best_a = prev_alpha;
        best_b = alpha;
      }
    }
    prev_alpha = alpha;
    prev_value = value;
    have_prev = true;
  }
  if (!std::isfinite(best_distance)) {
    throw std::runtime_error("no angle of attack in [" + FormatNumber(lo) + ", " + FormatNumber(hi) +
                             "] rad returns the apex (" + FormatNumber(apex.height) + " m, " +
                             FormatNumber(apex.speed) + " m/s) on ground " + FormatNumber(h) + " m");
  }
  double f_a = excess(best_a);
  for (int i = 0; i < 100 && best_b - best_a > 1e-14; ++i) {
    const double mid = 0.5 * (best_a + best_b);
    const double f_mid = excess(mid);
    if ((f_mid <= 0.0) == (f_a <= 0.0)) {
      best_a = mid;
      f_a = f_mid;
    } else {
      best_b = mid;
    }
  }
  return 0.5 * (best_a + best_b);
}

Eigen::VectorXd Slip::GaitInput(double h) const {
  // The stable running gaits of SLIP at moderate speed use angles near 0.35 rad from vertical.
  return Eigen::VectorXd::Constant(1, DeadbeatAngle(NominalApex(), h, 0.35));
}

Eigen::VectorXd Slip::GaitGuess(double h) const {
  const double alpha = GaitInput(h)[0];
  const Eigen::VectorXd touchdown = TouchdownState(NominalApex(), alpha, h, nullptr);
  return Reset(touchdown, Eigen::VectorXd::Constant(1, alpha));
}

double Slip::StanceDuration(const Eigen::VectorXd& x, double alpha) const {
  const Eigen::Vector4d w0(-l0_ * std::sin(alpha), l0_ * std::cos(alpha), x[2], x[3]);
  return FindStanceTime(w0).duration;
}

template VectorX<double> Slip::DoReset(const VectorX<double>&, const VectorX<double>&) const;
template VectorX<Jet1<Slip::kJetCapacity>> Slip::DoReset(const VectorX<Jet1<Slip::kJetCapacity>>&,
                                                         const VectorX<Jet1<Slip::kJetCapacity>>&) const;
template VectorX<Jet2<Slip::kJetCapacity>> Slip::DoReset(const VectorX<Jet2<Slip::kJetCapacity>>&,
                                                         const VectorX<Jet2<Slip::kJetCapacity>>&) const;
template VectorX<SymmetricJet3<Slip::kJetCapacity>> Slip::DoReset(const VectorX<SymmetricJet3<Slip::kJetCapacity>>&,
                                                                  const VectorX<SymmetricJet3<Slip::kJetCapacity>>&) const;

}  // namespace rlc

#include "solver/tape.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/json_reader.h"
#include "solver/hermite.h"

namespace rlc {
namespace {

// A root in [0, 1] of an increasing function f by Newton steps from s with the slope `rate(s)`,
// kept inside the bracket of the signs seen (bisection where a step leaves it), for at most 30
// steps: ends where |f| < tolerance or a step moves s by 1e-16 or less.
struct NewtonRoot {
  double s;
  bool converged;
};
template <typename F, typename Rate>
NewtonRoot SafeguardedNewton(double s, const F& f, const Rate& rate, double tolerance) {
  double lo = 0.0, hi = 1.0;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const double p = f(s);
    if (std::fabs(p) < tolerance) return {s, true};
    (p < 0 ? lo : hi) = s;
    const double slope = rate(s);
    double next = slope > 0.0 ? s - p / slope : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);  // a Newton step out of the bracket
    if (std::fabs(next - s) <= 1e-16) return {next, true};
    s = next;
  }
  return {s, false};
}

}  // namespace

int IntervalOf(const std::vector<double>& v, double value, int hint) {
  const int last = static_cast<int>(v.size()) - 2;
  if (last < 0) return 0;
  if (hint >= 0 && hint <= last && v[hint] <= value && value < v[hint + 1]) return hint;
  const int i = static_cast<int>(std::upper_bound(v.begin(), v.end(), value) - v.begin()) - 1;
  return std::clamp(i, 0, last);
}

int Tape::Interval(double time, int hint) const { return IntervalOf(t, time, hint); }

Eigen::VectorXd Tape::State(double time) const {
  Eigen::VectorXd out;
  ReferenceInto(time, nullptr, &out, nullptr);
  return out;
}

int Tape::ReferenceInto(double time, Eigen::VectorXd* input, Eigen::VectorXd* state,
                        Eigen::MatrixXd* cost_to_go, int hint) const {
  const int i = Interval(time, hint);
  if (size() == 1 || time <= t.front() || time >= t.back()) {
    const bool front = size() == 1 || time <= t.front();
    if (input) *input = front ? u.front() : u.back();
    if (state) *state = front ? x.front() : x.back();
    if (cost_to_go) *cost_to_go = front ? S.front() : S.back();
    return i;
  }
  const double h = t[i + 1] - t[i];
  const double s = (time - t[i]) / h;
  ReferenceInInterval(i, s, input, state);
  if (cost_to_go) {
    const HermiteWeights w = HermiteWeightsAt(s, h);
    cost_to_go->resize(S[i].rows(), S[i].cols());
    HermiteInto(w, S[i].data(), Sdot[i].data(), S[i + 1].data(), Sdot[i + 1].data(), S[i].size(), cost_to_go->data());
  }
  return i;
}

void Tape::ReferenceInInterval(int i, double s, Eigen::VectorXd* input, Eigen::VectorXd* state) const {
  if (input) {
    input->resize(u[i].size());
    for (Eigen::Index k = 0; k < input->size(); ++k) (*input)[k] = (1 - s) * u[i][k] + s * u[i + 1][k];
  }
  if (state) {
    const HermiteWeights w = HermiteWeightsAt(s, t[i + 1] - t[i]);
    state->resize(x[i].size());
    HermiteInto(w, x[i].data(), xdot[i].data(), x[i + 1].data(), xdot[i + 1].data(), x[i].size(), state->data());
  }
}

void Tape::StateInInterval(int i, double time, Eigen::VectorXd* out) const {
  ReferenceInInterval(i, (time - t[i]) / (t[i + 1] - t[i]), nullptr, out);
}

Eigen::VectorXd Tape::StateRate(double time) const {
  if (size() == 1 || time <= t.front()) return xdot.front();
  if (time >= t.back()) return xdot.back();
  const int i = Interval(time);
  const double h = t[i + 1] - t[i];
  const HermiteWeights w = HermiteWeightsAt((time - t[i]) / h, h);
  return w.d00 * x[i] + w.d10 * xdot[i] + w.d01 * x[i + 1] + w.d11 * xdot[i + 1];
}

Eigen::VectorXd Tape::Input(double time) const {
  Eigen::VectorXd out;
  ReferenceInto(time, &out, nullptr, nullptr);
  return out;
}

Eigen::MatrixXd Tape::CostToGo(double time) const {
  Eigen::MatrixXd out;
  ReferenceInto(time, nullptr, nullptr, &out);
  return out;
}

void Tape::ComputePhases(const HybridModel& model) {
  std::vector<double> phase(t.size());
  for (int i = 0; i < size(); ++i) {
    phase[i] = model.Phase(x[i]);
    if (i > 0 && !(phase[i] > phase[i - 1])) {
      throw std::runtime_error("the tape's phase coordinate is not increasing at knot " +
                               std::to_string(i));
    }
  }
  phase_ = std::move(phase);
  phase_cubic_.clear();
  // The interval's cubic is the phase's own where the phase is one state component as it stands
  // (the compass gait's stance angle): the interpolated component. Otherwise (a point's position,
  // the SLIP's -ydot / g) it is an estimate, the rates at the knots by a central difference along
  // the state's rate, and TimeOfPhaseByNewton finishes on the phase itself.
  const int c = model.PhaseComponent();
  phase_cubic_exact_ = c >= 0;
  for (int i = 0; i < size() && phase_cubic_exact_; ++i) phase_cubic_exact_ = phase_[i] == x[i][c];
  std::vector<double> rate(t.size());
  for (int i = 0; i < size(); ++i) {
    const double epsilon = 1e-6;
    rate[i] = phase_cubic_exact_
                  ? xdot[i][c]
                  : (model.Phase(x[i] + epsilon * xdot[i]) - model.Phase(x[i] - epsilon * xdot[i])) / (2 * epsilon);
  }
  for (int i = 0; i + 1 < size(); ++i) {
    const double h = t[i + 1] - t[i];
    const double p0 = phase_[i], p1 = phase_[i + 1];
    const double m0 = h * rate[i], m1 = h * rate[i + 1];
    phase_cubic_.push_back({p0, m0, -3 * p0 - 2 * m0 + 3 * p1 - m1, 2 * p0 + m0 - 2 * p1 + m1});
  }
}

double Tape::TimeOfPhase(const HybridModel& model, double phase) const {
  Eigen::VectorXd scratch;
  return TimeOfPhase(model, phase, &scratch);
}

double Tape::TimeOfPhase(const HybridModel& model, double phase, Eigen::VectorXd* scratch) const {
  if (phase_.size() != t.size()) throw std::logic_error("Tape::TimeOfPhase before ComputePhases");
  if (phase <= phase_.front()) return t.front();
  if (phase >= phase_.back()) return t.back();
  const int i = IntervalOf(phase_, phase);
  // Regula falsi inside the interval on the interpolated state's phase (monotone in practice).
  // (Not Illinois: the solver's initial guess projects through this search, and Ipopt's path from
  // a guess changed by rounding ended on another optimum of the paper's program.)
  // A model whose phase reads one state component has only that one interpolated (the same
  // arithmetic as the whole state's, so the same phase).
  const int c = model.PhaseComponent();
  if (c >= 0 && scratch->size() != model.num_states()) scratch->setZero(model.num_states());
  double lo = t[i], hi = t[i + 1];
  double p_lo = phase_[i] - phase, p_hi = phase_[i + 1] - phase;
  for (int iteration = 0; iteration < 60 && hi - lo > 1e-13; ++iteration) {
    double mid = lo - p_lo * (hi - lo) / (p_hi - p_lo);
    if (!(mid > lo && mid < hi)) mid = 0.5 * (lo + hi);
    if (c >= 0) {
      const HermiteWeights w = HermiteWeightsAt((mid - t[i]) / (t[i + 1] - t[i]), t[i + 1] - t[i]);
      (*scratch)[c] = w.h00 * x[i][c] + w.h10 * xdot[i][c] + w.h01 * x[i + 1][c] + w.h11 * xdot[i + 1][c];
    } else {
      StateInInterval(i, mid, scratch);  // mid is inside interval i
    }
    const double p_mid = model.Phase(*scratch) - phase;
    if (std::fabs(p_mid) < 1e-14) return mid;
    if (p_mid < 0) {
      lo = mid;
      p_lo = p_mid;
    } else {
      hi = mid;
      p_hi = p_mid;
    }
  }
  return 0.5 * (lo + hi);
}

double Tape::TimeOfPhaseByNewton(const HybridModel& model, double phase, Eigen::VectorXd* scratch,
                                 int* interval) const {
  if (phase_.size() != t.size()) throw std::logic_error("Tape::TimeOfPhaseByNewton before ComputePhases");
  if (phase <= phase_.front()) return t.front();
  if (phase >= phase_.back()) return t.back();
  const int i = IntervalOf(phase_, phase, interval ? *interval : -1);
  if (interval) *interval = i;
  const std::array<double, 4>& a = phase_cubic_[i];
  const auto cubic_rate = [&a](double s) { return a[1] + s * (2 * a[2] + s * 3 * a[3]); };
  // Newton on the cubic in s, from the chord's root.
  const double chord = (phase - phase_[i]) / (phase_[i + 1] - phase_[i]);
  const NewtonRoot on_cubic = SafeguardedNewton(
      chord, [&](double s) { return a[0] + s * (a[1] + s * (a[2] + s * a[3])) - phase; }, cubic_rate, 1e-14);
  if (phase_cubic_exact_) return t[i] + on_cubic.s * (t[i + 1] - t[i]);
  // The cubic was an estimate: Newton steps on the interpolated state's own phase, with the
  // estimate's slope (close to the true one, so each step gains several digits). Should they not
  // converge (a poor estimate), regula falsi finds the time.
  if (scratch->size() != model.num_states()) scratch->resize(model.num_states());
  const auto own_phase = [&](double s) {
    StateInInterval(i, t[i] + s * (t[i + 1] - t[i]), scratch);
    return model.Phase(*scratch) - phase;
  };
  const NewtonRoot on_phase =
      SafeguardedNewton(on_cubic.s, own_phase, cubic_rate, 1e-14 * std::max(1.0, std::fabs(phase)));
  return on_phase.converged ? t[i] + on_phase.s * (t[i + 1] - t[i]) : TimeOfPhase(model, phase, scratch);
}

GuardStrike FindGuardStrike(const HybridModel& model, const Tape& tape, int from_knot, double h) {
  const auto guard = [&](double time) { return model.Guard(tape.State(time), tape.Input(time), h); };
  GuardStrike strike;
  // `lo`: the latest time known with the guard active and the foot above the ground, once armed.
  bool armed = false;
  double lo = tape.t[from_knot];
  if (model.GuardActive(tape.x[from_knot])) {
    strike.activation_time = lo;
    strike.guard_at_activation = guard(lo);
    armed = strike.guard_at_activation > 0.0;
  }
  for (int k = from_knot; k + 1 < tape.size(); ++k) {
    if (!model.GuardActive(tape.x[k + 1])) continue;
    if (!model.GuardActive(tape.x[k])) {
      // The guard becomes active inside [t_k, t_k+1]: look at the foot there.
      double before = tape.t[k], after = tape.t[k + 1];
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (before + after);
        (model.GuardActive(tape.State(mid)) ? after : before) = mid;
      }
      strike.activation_time = after;
      strike.guard_at_activation = guard(after);
      armed = strike.guard_at_activation > 0.0;
      lo = after;
    }
    const double g = model.Guard(tape.x[k + 1], tape.u[k + 1], h);
    if (armed && g <= 0.0) {
      double hi = tape.t[k + 1];
      for (int i = 0; i < 100 && hi - lo > 1e-14; ++i) {
        const double mid = 0.5 * (lo + hi);
        (guard(mid) > 0.0 ? lo : hi) = mid;
      }
      strike.time = hi;
      return strike;
    }
    if (g > 0.0) {
      armed = true;
      lo = tape.t[k + 1];
    }
  }
  const TerrainSpec terrain = model.Terrain();
  throw std::runtime_error("the tape never reaches the guard of terrain " + terrain.parameter + " " + FormatNumber(h) +
                           " " + terrain.si_unit + " from above; narrow the terrain range");
}

double FirstGuardCrossing(const HybridModel& model, const Tape& tape, int from_knot, double h) {
  const GuardStrike strike = FindGuardStrike(model, tape, from_knot, h);
  if (strike.guard_at_activation <= 0.0) {
    const TerrainSpec terrain = model.Terrain();
    throw std::runtime_error("where the guard of terrain " + terrain.parameter + " " + FormatNumber(h) + " " +
                             terrain.si_unit + " becomes active (t = " + FormatNumber(strike.activation_time) +
                             " s), the tape's foot is already below that ground: guard " +
                             FormatNumber(strike.guard_at_activation));
  }
  return strike.time;
}

}  // namespace rlc

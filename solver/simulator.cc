#include "solver/simulator.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <type_traits>

#include "solver/periodic_lqr.h"

namespace rlc {

TrackingController::TrackingController(const HybridModel& model, const Tape& tape,
                                       const Eigen::MatrixXd& R, TrackingIndex index, bool feedback,
                                       bool impact_feedback)
    : model_(model), tape_(tape), R_inverse_(R.inverse()), index_(index), feedback_(feedback),
      strong_knots_(StrongKnots(tape, model)) {
  if (tape.size() < 2) throw std::invalid_argument("a tracking controller needs a tape of two knots or more");
  if (feedback && !tape.has_cost_to_go()) {
    throw std::invalid_argument("a tracking controller with feedback needs the tape's cost-to-go and its rate at every knot");
  }
  if (feedback && impact_feedback) ComputeImpactGains(R);
}

void TrackingController::ComputeImpactGains(const Eigen::MatrixXd& R) {
  const int nx = model_.num_states(), nu = model_.num_inputs();
  impact_gains_.assign(tape_.size(), Eigen::MatrixXd::Zero(nu, nx));
  for (int k = 0; k < tape_.size(); ++k) {
    const Eigen::VectorXd& x = tape_.x[k];
    const Eigen::VectorXd& u = tape_.u[k];
    if (!model_.GuardActive(x)) continue;
    // The terrain whose guard this point lies on (the guards are affine in it).
    const double g0 = model_.Guard(x, u, 0.0), g1 = model_.Guard(x, u, 1.0);
    if (g0 == g1) continue;
    const double terrain = g0 / (g0 - g1);
    const Eigen::VectorXd udot = k + 1 < tape_.size() ? Eigen::VectorXd((tape_.u[k + 1] - u) / (tape_.t[k + 1] - tape_.t[k]))
                                                      : Eigen::VectorXd((u - tape_.u[k - 1]) / (tape_.t[k] - tape_.t[k - 1]));
    try {
      const Eigen::VectorXd post = model_.Reset(x, u);
      const double tau = tape_.TimeOfPhase(model_, model_.Phase(post));
      const ImpactJacobians J =
          LinearizeImpact(model_, x, u, udot, terrain, tape_.State(tau), tape_.StateRate(tau));
      const Eigen::MatrixXd S = tape_.CostToGo(tau);
      const Eigen::MatrixXd GtS = J.input.transpose() * S;
      impact_gains_[k] = -(R + GtS * J.input).ldlt().solve(GtS * J.state);
    } catch (const std::runtime_error&) {
      // No impact from here (a reset that cannot happen, a tangential guard): no gain.
    }
  }
}

TrackingController::Workspace TrackingController::MakeWorkspace() const {
  const int nx = model_.num_states(), nu = model_.num_inputs();
  Workspace w;
  for (Eigen::VectorXd* v : {&w.x_ref, &w.error, &w.s_error, &w.phase_state}) v->resize(nx);
  for (Eigen::VectorXd* v : {&w.u_ref, &w.bt_s_error}) v->resize(nu);
  w.S.resize(nx, nx);
  w.A.resize(nx, nx);
  w.B.resize(nx, nu);
  w.gain.resize(nu * nx);
  return w;
}

void TrackingController::ExactGainInto(double tau, Workspace* w, double* out) const {
  w->interval = tape_.ReferenceInto(tau, &w->u_ref, &w->x_ref, &w->S, w->interval);
  InputMatrixAt(w);
  Eigen::Map<Eigen::MatrixXd>(out, w->u_ref.size(), w->x_ref.size()) = R_inverse_ * (w->B.transpose() * w->S);
}

TrackingController::FittedInterval TrackingController::FitSeries(double lo, double hi, int size, double tolerance,
                                                                const std::function<void(double, double*)>& exact) {
  const double middle = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  std::vector<double> values, at(size), fitted(size), scale(size);
  FittedInterval f;
  for (const int degree : {4, 6, 8, 10, 12, kMaxSeriesDegree}) {
    // The function at the Chebyshev points of the first kind, and the series through them.
    const int n = degree + 1;
    values.assign(static_cast<std::size_t>(n * size), 0.0);
    for (int j = 0; j < n; ++j) exact(middle + half * std::cos(std::numbers::pi * (j + 0.5) / n), &values[j * size]);
    f.degree = degree;
    f.coefficients.assign(static_cast<std::size_t>(n * size), 0.0);
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < n; ++j) {
        const double weight = (k == 0 ? 1.0 : 2.0) / n * std::cos(std::numbers::pi * k * (j + 0.5) / n);
        for (int l = 0; l < size; ++l) f.coefficients[k * size + l] += weight * values[j * size + l];
      }
    }
    std::fill(scale.begin(), scale.end(), 0.0);
    for (int j = 0; j < n; ++j) {
      for (int l = 0; l < size; ++l) scale[l] = std::max(scale[l], std::fabs(values[j * size + l]));
    }
    const double absolute = 1e-3 * tolerance * *std::max_element(scale.begin(), scale.end());
    // Checked at the points between the nodes, the interval's ends included.
    bool fits = true;
    for (int j = 0; j <= degree + 1 && fits; ++j) {
      const double y = middle + half * std::cos(std::numbers::pi * j / (degree + 1));
      exact(y, at.data());
      SeriesInto(f, SeriesArgument(y, lo, hi), fitted.data());
      for (int l = 0; l < size && fits; ++l) fits = std::fabs(fitted[l] - at[l]) <= tolerance * scale[l] + absolute;
    }
    if (fits) return f;
  }
  return {};
}

void TrackingController::FitLaw(double tolerance) {
  fitted_.clear();
  phase_fitted_.clear();
  if (!feedback_ || !impact_gains_.empty()) return;
  const std::vector<double>& knots = tape_.t;
  const int size = model_.num_inputs() * model_.num_states();
  Workspace w = MakeWorkspace();
  // Into locals, kept only once complete: should the exact gain throw (a planar robot's mass
  // matrix that is not positive definite), no partial fit is left for DemandInto to index past.
  std::vector<FittedInterval> gain, phase;
  for (int i = 0; i + 1 < static_cast<int>(knots.size()); ++i) {
    gain.push_back(FitSeries(knots[i], knots[i + 1], size, tolerance,
                             [&](double tau, double* out) { ExactGainInto(tau, &w, out); }));
  }
  const std::vector<double>& phases = tape_.phases();
  if (index_ == TrackingIndex::kPhase && phases.size() == knots.size()) {
    for (int i = 0; i + 1 < static_cast<int>(knots.size()); ++i) {
      const double h = knots[i + 1] - knots[i];
      phase.push_back(FitSeries(phases[i], phases[i + 1], 1, 1e-2 * tolerance, [&](double p, double* s) {
        *s = (tape_.TimeOfPhaseByNewton(model_, p, &w.phase_state) - knots[i]) / h;
      }));
    }
  }
  fitted_ = std::move(gain);
  phase_fitted_ = std::move(phase);
}

void TrackingController::SeriesInto(const FittedInterval& f, double v, double* out) {
  // sum_k c_k T_k(v), the T_k by their recurrence once for all entries. Each entry's sum is then
  // a chain of additions alone (Clenshaw's recurrence chains a multiplication and two additions
  // per degree), four entries at a time in registers: the coefficients are stored degree by
  // degree, so that a block's four are adjacent.
  const int n = f.degree + 1, size = static_cast<int>(f.coefficients.size()) / n;
  std::array<double, kMaxSeriesDegree + 1> t;
  t[0] = 1.0;
  if (n > 1) t[1] = v;
  // The last two in registers: read back from t, each step of the chain waited on a store.
  double before = 1.0, last = v;
  for (int k = 2; k < n; ++k) {
    const double next = 2 * v * last - before;
    t[k] = next;
    before = last;
    last = next;
  }
  const double* c = f.coefficients.data();
  constexpr int kBlock = 4;
  const auto block = [&](int l0, auto width) {
    using Block = Eigen::Array<double, decltype(width)::value, 1>;  // Eigen's vector registers
    Block sum = Eigen::Map<const Block>(c + l0);
    for (int k = 1; k < n; ++k) sum += t[k] * Eigen::Map<const Block>(c + k * size + l0);
    Eigen::Map<Block>(out + l0) = sum;
  };
  int l0 = 0;
  for (; l0 + kBlock <= size; l0 += kBlock) block(l0, std::integral_constant<int, kBlock>());
  for (; l0 < size; ++l0) block(l0, std::integral_constant<int, 1>());
}

bool TrackingController::FittedPhasePoint(double phase, Workspace* w, int* i, double* s) const {
  const std::vector<double>& phases = tape_.phases();
  if (phase_fitted_.empty() || !(phase > phases.front() && phase < phases.back())) return false;
  *i = IntervalOf(phases, phase, w->interval);
  const FittedInterval& f = phase_fitted_[*i];
  if (f.degree < 0) return false;
  SeriesInto(f, SeriesArgument(phase, phases[*i], phases[*i + 1]), s);
  *s = std::clamp(*s, 0.0, 1.0);
  return true;
}

int TrackingController::CountFitted(const std::vector<FittedInterval>& fits) {
  return static_cast<int>(std::count_if(fits.begin(), fits.end(), [](const FittedInterval& f) { return f.degree >= 0; }));
}

int TrackingController::fitted_intervals() const { return CountFitted(fitted_); }

int TrackingController::phase_fitted_intervals() const { return CountFitted(phase_fitted_); }

int TrackingController::largest_fitted_degree() const {
  int degree = -1;
  for (const FittedInterval& f : fitted_) degree = std::max(degree, f.degree);
  return degree;
}

void TrackingController::DemandInto(double tau0, double t, const Eigen::VectorXd& x, Workspace* w,
                                    Eigen::VectorXd& u) const {
  int i = -1;
  double s = 0.0;
  // (Not the phase at all without a fitted inverse: a planar robot's costs its links' sines.)
  if (!phase_fitted_.empty() && FittedPhasePoint(model_.Phase(x), w, &i, &s) && fitted_[i].degree >= 0) {
    // The tape point from the phase's fitted inverse: no search, and no tape time.
    w->interval = i;
    tape_.ReferenceInInterval(i, s, &w->u_ref, &w->x_ref);
    SeriesInto(fitted_[i], 2 * s - 1, w->gain.data());
  } else {
    const double tau = TapeTime(tau0, t, x, w);
    i = fitted_.empty() ? -1 : tape_.Interval(tau, w->interval);
    if (i < 0 || fitted_[i].degree < 0 || !(tau > tape_.start() && tau < tape_.end())) {
      DemandAt(tau, x, w, u);
      return;
    }
    // i holds tau, strictly inside the tape: ReferenceInto's search and end cases are done.
    w->interval = i;
    tape_.ReferenceInInterval(i, (tau - tape_.t[i]) / (tape_.t[i + 1] - tape_.t[i]), &w->u_ref, &w->x_ref);
    SeriesInto(fitted_[i], SeriesArgument(tau, tape_.t[i], tape_.t[i + 1]), w->gain.data());
  }
  const Eigen::Index nx = x.size(), nu = w->u_ref.size();
  const double* gain = w->gain.data();
  for (Eigen::Index c = 0; c < nx; ++c) w->error[c] = x[c] - w->x_ref[c];
  // Each sum in a local: summed in u itself, every addition waited on a store (u may alias).
  u.resize(nu);
  for (Eigen::Index r = 0; r < nu; ++r) {
    double sum = 0.0;
    for (Eigen::Index c = 0; c < nx; ++c) sum += gain[c * nu + r] * w->error[c];
    u[r] = w->u_ref[r] - sum;
  }
}

void TrackingController::Clip(Eigen::VectorXd& u) const {
  const Eigen::VectorXd &lower = model_.input_lower(), &upper = model_.input_upper();
  for (Eigen::Index r = 0; r < u.size(); ++r) u[r] = ClipToLimits(u[r], lower[r], upper[r]);
}

double TrackingController::TapeTime(double tau0, double t, const Eigen::VectorXd& x, Workspace* work) const {
  if (index_ == TrackingIndex::kPhase) {
    return tape_.TimeOfPhaseByNewton(model_, model_.Phase(x), &work->phase_state, &work->interval);
  }
  return std::min(tau0 + t, tape_.end());
}

double TrackingController::TapeTime(double tau0, double t, const Eigen::VectorXd& x) const {
  Workspace work = MakeWorkspace();
  return TapeTime(tau0, t, x, &work);
}

KinkSchedule TrackingController::Kinks(double tau0) const {
  KinkSchedule kinks;
  if (index_ == TrackingIndex::kPhase) {
    kinks.coordinate = [this](double, const Eigen::VectorXd& x) { return model_.Phase(x); };
    kinks.at = tape_.phases();
    kinks.strong = strong_knots_;
    return kinks;
  }
  kinks.coordinate = [](double t, const Eigen::VectorXd&) { return t; };
  for (int k = 0; k < tape_.size(); ++k) {
    if (tape_.t[k] > tau0) {
      kinks.at.push_back(tape_.t[k] - tau0);
      kinks.strong.push_back(strong_knots_[k]);
    }
  }
  return kinks;
}

std::vector<bool> TrackingController::StrongKnots(const Tape& tape, const HybridModel& model) {
  // u* is linear between knots: its slope's jump at a knot, over the shorter neighbouring
  // interval, is the kink's size in u. Strong: above 1e-3 of the input's range (its limits', or
  // the tape's own where unlimited).
  std::vector<bool> strong(tape.size(), false);
  for (int r = 0; r < model.num_inputs(); ++r) {
    double range = model.input_upper()[r] - model.input_lower()[r];
    if (!std::isfinite(range)) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const Eigen::VectorXd& u : tape.u) lo = std::min(lo, u[r]), hi = std::max(hi, u[r]);
      range = hi - lo;
    }
    if (!(range > 0.0)) continue;
    for (int k = 1; k + 1 < tape.size(); ++k) {
      const double h0 = tape.t[k] - tape.t[k - 1], h1 = tape.t[k + 1] - tape.t[k];
      if (!(h0 > 0.0 && h1 > 0.0)) continue;
      const double jump = (tape.u[k + 1][r] - tape.u[k][r]) / h1 - (tape.u[k][r] - tape.u[k - 1][r]) / h0;
      if (std::fabs(jump) * std::min(h0, h1) > kStrongKink * range) strong[k] = true;
    }
  }
  return strong;
}

void TrackingController::InputMatrixAt(Workspace* w) const {
  if (!model_.FlowAffineInInput()) {
    model_.Linearize(w->x_ref, w->u_ref, &w->A, &w->B);
    return;
  }
  model_.InputMatrixInto(w->x_ref, w->B);
}

void TrackingController::InputInto(double tau, const Eigen::VectorXd& x, Workspace* w, Eigen::VectorXd& u) const {
  DemandAt(tau, x, w, u);
  Clip(u);
}

void TrackingController::DemandAt(double tau, const Eigen::VectorXd& x, Workspace* w, Eigen::VectorXd& u) const {
  // One interval search for the reference, its cost-to-go and the impact gains.
  const int i = tape_.ReferenceInto(tau, &w->u_ref, feedback_ ? &w->x_ref : nullptr, feedback_ ? &w->S : nullptr,
                                    w->interval);
  w->interval = i;
  // Plain loops: at these sizes Eigen's product kernels and expression setup cost more than the
  // arithmetic, and this runs at every right-hand side.
  const Eigen::Index nx = x.size(), nu = w->u_ref.size();
  u.resize(nu);
  if (feedback_) {
    InputMatrixAt(w);
    for (Eigen::Index k = 0; k < nx; ++k) w->error[k] = x[k] - w->x_ref[k];
    for (Eigen::Index r = 0; r < nx; ++r) {
      double sum = 0.0;
      for (Eigen::Index k = 0; k < nx; ++k) sum += w->S(r, k) * w->error[k];
      w->s_error[r] = sum;
    }
    for (Eigen::Index c = 0; c < nu; ++c) {
      double sum = 0.0;
      for (Eigen::Index r = 0; r < nx; ++r) sum += w->B(r, c) * w->s_error[r];
      w->bt_s_error[c] = sum;
    }
    for (Eigen::Index r = 0; r < nu; ++r) {
      double sum = 0.0;
      for (Eigen::Index c = 0; c < nu; ++c) sum += R_inverse_(r, c) * w->bt_s_error[c];
      u[r] = w->u_ref[r] - sum;
    }
    if (!impact_gains_.empty()) {
      const double s = std::clamp((tau - tape_.t[i]) / (tape_.t[i + 1] - tape_.t[i]), 0.0, 1.0);
      w->K = (1 - s) * impact_gains_[i] + s * impact_gains_[i + 1];
      u.noalias() += w->K * w->error;
    }
  } else {
    u = w->u_ref;
  }
}

Eigen::VectorXd TrackingController::Input(double tau, const Eigen::VectorXd& x) const {
  Workspace work = MakeWorkspace();
  Eigen::VectorXd u(model_.num_inputs());
  InputInto(tau, x, &work, u);
  return u;
}

TrackedStep TakeTrackedStep(const HybridModel& model, const TrackingController& controller,
                            const Eigen::VectorXd& x, double h, const StepOptions& options,
                            double* max_abs_input, double* max_abs_demand) {
  const Tape& tape = controller.tape();
  TrackingController::Workspace work = controller.MakeWorkspace();
  // The step's tape time starts at the tape point of equal phase (the nominal's own p0 time for
  // the nominal post-impact state).
  const double tau0 = tape.TimeOfPhase(model, model.Phase(x), &work.phase_state);
  const Eigen::VectorXd &lower = model.input_lower(), &upper = model.input_upper();
  const ClippedInputLaw law{[&](double t, const Eigen::VectorXd& state, Eigen::VectorXd& v) {
                              controller.DemandInto(tau0, t, state, &work, v);
                              for (Eigen::Index r = 0; r < v.size(); ++r) {
                                if (max_abs_demand) *max_abs_demand = std::max(*max_abs_demand, std::fabs(v[r]));
                                if (max_abs_input) {
                                  *max_abs_input = std::max(*max_abs_input, std::fabs(ClipToLimits(v[r], lower[r], upper[r])));
                                }
                              }
                            },
                            lower, upper};
  const KinkSchedule kinks = controller.Kinks(tau0);
  TrackedStep out;
  try {
    out.outcome = IntegrateStep(model, law, 0.0, x, h, options, &kinks);
  } catch (const std::runtime_error& e) {
    out.outcome.kind = StepOutcome::Kind::kFall;
    out.fall_reason = std::string("integration failed: ") + e.what();
    return out;
  }
  if (out.outcome.kind != StepOutcome::Kind::kImpact) {
    out.fall_reason = out.outcome.fall_reason;
    return out;
  }
  try {
    out.x_post = model.Reset(out.outcome.x_end, out.outcome.u_end);
  } catch (const std::runtime_error& e) {
    // A reset that is itself a phase (the SLIP's stance) can fall.
    out.fall_reason = std::string("impact: ") + e.what();
  }
  return out;
}

namespace {

WalkerOutcome Walk(const HybridModel& model, const TrackingController& controller,
                   const TerrainDistribution& terrain, const SimulationOptions& options,
                   double max_duration, Rng rng, bool record) {
  const Tape& tape = controller.tape();
  WalkerOutcome out;
  Eigen::VectorXd x = tape.x[tape.post_impact_knot];
  StepOptions step_options{options.ode, max_duration, false, 1e-12, options.scuffing};
  for (int step = 0; step < options.steps; ++step) {
    const double h = terrain.Sample(rng);
    out.last_terrain.push_back(h);
    if (out.last_terrain.size() > 5) out.last_terrain.erase(out.last_terrain.begin());
    step_options.record = record && step < options.record_steps;
    const TrackedStep s =
        TakeTrackedStep(model, controller, x, h, step_options, &out.max_abs_input, &out.max_abs_demand);
    if (step_options.record) {
      RecordedStep r;
      r.terrain = h;
      r.t.push_back(0.0);
      r.x.push_back(x);
      for (const OdeStep& o : s.outcome.trajectory) {
        r.t.push_back(o.t1);
        r.x.push_back(o.x1);
      }
      out.recorded.push_back(std::move(r));
    }
    if (!s.x_post) {
      out.fall_reason = s.fall_reason;
      out.final_state = s.outcome.x_end.size() ? s.outcome.x_end : x;
      return out;
    }
    x = *s.x_post;
    out.steps = step + 1;
    out.scuffs += s.outcome.scuffed ? 1 : 0;
  }
  out.survived = true;
  out.final_state = x;
  return out;
}

}  // namespace

SimulationReport SimulateWalkers(const HybridModel& model, const Tape& tape,
                                 const Eigen::MatrixXd& R, const TerrainDistribution& terrain,
                                 const SimulationOptions& options) {
  TrackingController controller(model, tape, R, options.index, true, options.impact_feedback);
  controller.FitLaw(1e-2 * std::min(options.ode.relative_tolerance, options.ode.absolute_tolerance));
  const double nominal_period = tape.t[tape.pre_impact_knot] - tape.t[tape.post_impact_knot];
  const double max_duration =
      options.max_step_duration > 0 ? options.max_step_duration : 3.0 * nominal_period;
  SimulationReport report;
  report.steps = options.steps;
  report.walkers.resize(options.walkers);
  int threads = options.threads > 0 ? options.threads
                                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min(threads, options.walkers));
  std::atomic<int> next{0};
  // A walker's exception (anything but a fall, which Walk reports) ends the walk: it is kept, the
  // other threads stop at their next walker, and it is thrown here once all have joined (escaping a
  // thread, it would end the process).
  std::exception_ptr failure;
  std::mutex failure_mutex;
  const auto worker = [&] {
    try {
      for (int i = next++; i < options.walkers; i = next++) {
        report.walkers[i] = Walk(model, controller, terrain, options, max_duration,
                                 Rng::ForStream(options.seed, static_cast<std::uint64_t>(i)),
                                 i < options.record_walkers);
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next = options.walkers;
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);  // before any thread runs: a throw later would leave them joinable
  try {
    for (int k = 1; k < threads; ++k) pool.emplace_back(worker);
  } catch (const std::system_error&) {
    // No more threads to be had: the ones started and this one walk the rest.
  }
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);

  std::vector<int> counts;
  for (const WalkerOutcome& w : report.walkers) {
    counts.push_back(w.steps);
    report.survivors += w.survived ? 1 : 0;
    report.mean_steps += w.steps;
  }
  if (!counts.empty()) {
    report.mean_steps /= static_cast<double>(counts.size());
    std::sort(counts.begin(), counts.end());
    const std::size_t n = counts.size();
    report.median_steps = n % 2 ? counts[n / 2] : 0.5 * (counts[n / 2 - 1] + counts[n / 2]);
  }
  return report;
}

nlohmann::json SimulationReportJson(const SimulationReport& report, const Problem& problem,
                                    const SimulationOptions& options) {
  nlohmann::json walkers = nlohmann::json::array();
  for (const WalkerOutcome& w : report.walkers) {
    std::vector<double> terrain;
    for (double h : w.last_terrain) terrain.push_back(problem.TerrainFromSi(h));
    std::vector<double> state(w.final_state.data(), w.final_state.data() + w.final_state.size());
    nlohmann::json recorded = nlohmann::json::array();
    for (const RecordedStep& r : w.recorded) {
      nlohmann::json xs = nlohmann::json::array();
      for (const Eigen::VectorXd& x : r.x) xs.push_back(std::vector<double>(x.data(), x.data() + x.size()));
      recorded.push_back({{"terrain", problem.TerrainFromSi(r.terrain)}, {"t", r.t}, {"x", xs}});
    }
    walkers.push_back({{"steps", w.steps},
                       {"trajectory", recorded},
                       {"survived", w.survived},
                       {"fall_reason", w.survived ? nlohmann::json(nullptr) : nlohmann::json(w.fall_reason)},
                       {"last_terrain", terrain},
                       {"final_state", state},
                       {"max_abs_input", w.max_abs_input},
                       {"max_abs_demand", w.max_abs_demand},
                       {"scuffs", w.scuffs}});
  }
  return {{"walkers", walkers},
          {"steps", report.steps},
          {"seed", options.seed},
          {"index", Name(options.index)},
          {"scuffing", ScuffingName(options.scuffing)},
          {"terrain_unit", problem.terrain_unit},
          {"mean_steps", report.mean_steps},
          {"median_steps", report.median_steps},
          {"survivors", report.survivors},
          {"walker_count", static_cast<int>(report.walkers.size())}};
}

}  // namespace rlc

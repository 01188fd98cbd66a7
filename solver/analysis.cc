#include "solver/analysis.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Eigenvalues>

namespace rlc {
namespace {

const OdeOptions kAccurate{1e-11, 1e-11, 1e-3, 0.01, 400000};

double NominalPeriod(const Tape& tape) { return tape.t[tape.pre_impact_knot] - tape.t[tape.post_impact_knot]; }

// The regularised lower incomplete gamma P(k, x) for integer k >= 1: 1 - e^-x sum_{i<k} x^i / i!.
double GammaCdf(int k, double x) {
  double term = 1.0, sum = 1.0;
  for (int i = 1; i < k; ++i) {
    term *= x / i;
    sum += term;
  }
  return 1.0 - std::exp(-x) * sum;
}

// x with P(k, x) = p, by bisection (P is increasing in x).
double GammaQuantile(int k, double p) {
  double lo = 0.0, hi = std::max(1.0, 2.0 * k);
  while (GammaCdf(k, hi) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (GammaCdf(k, mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// "no impact within 0.782 s" -> "no impact within # s": fall reasons grouped without their numbers.
std::string ReasonGroup(const std::string& reason) {
  std::string out;
  bool in_number = false;
  for (std::size_t i = 0; i < reason.size(); ++i) {
    const char c = reason[i];
    const bool digit = std::isdigit(static_cast<unsigned char>(c)) != 0;
    const bool continues = in_number && (c == '.' || c == 'e' || c == '-' || c == '+');
    if (digit || continues) {
      if (!in_number) out += '#';
      in_number = true;
    } else {
      in_number = false;
      out += c;
    }
  }
  return out;
}

nlohmann::json ComplexJson(const std::vector<std::complex<double>>& values) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& v : values) out.push_back({{"re", v.real()}, {"im", v.imag()}, {"abs", std::abs(v)}});
  return out;
}

nlohmann::json EigenJson(const ReturnMapEigen& e) {
  if (!e.error.empty()) return {{"error", e.error}};
  return {{"eigenvalues", ComplexJson(e.eigenvalues)},
          {"spectral_radius", e.eigenvalues.empty() ? 0.0 : std::abs(e.eigenvalues.front())}};
}

// JSON has no infinity: an unbounded value is null.
nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

ReturnMapEigen ReturnMapEigenvalues(const HybridModel& model, const Tape& tape, const Eigen::MatrixXd& R,
                                    double nominal_terrain, TrackingIndex index, bool feedback, double step) {
  ReturnMapEigen out;
  const TrackingController controller(model, tape, R, index, feedback);
  const StepOptions options{kAccurate, 3.0 * NominalPeriod(tape), false, 1e-13};
  const Eigen::VectorXd x0 = tape.x[tape.post_impact_knot];
  const int n = model.num_states();
  Eigen::MatrixXd J(n, n);
  for (int j = 0; j < n; ++j) {
    const double h = step * std::max(1.0, std::fabs(x0[j]));
    Eigen::VectorXd plus = x0, minus = x0;
    plus[j] += h;
    minus[j] -= h;
    const TrackedStep a = TakeTrackedStep(model, controller, plus, nominal_terrain, options);
    const TrackedStep b = TakeTrackedStep(model, controller, minus, nominal_terrain, options);
    if (!a.x_post || !b.x_post) {
      out.error = "a step from the perturbed nominal state fell: " + (a.x_post ? b.fall_reason : a.fall_reason);
      return out;
    }
    J.col(j) = (*a.x_post - *b.x_post) / (2.0 * h);
  }
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(J, false);
  for (Eigen::Index i = 0; i < eig.eigenvalues().size(); ++i) out.eigenvalues.push_back(eig.eigenvalues()[i]);
  std::sort(out.eigenvalues.begin(), out.eigenvalues.end(),
            [](const auto& a, const auto& b) { return std::abs(a) > std::abs(b); });
  return out;
}

MeanFirstPassage EstimateMeanFirstPassage(const SimulationReport& report) {
  MeanFirstPassage m;
  for (const WalkerOutcome& w : report.walkers) {
    // A fallen walker attempted one more step than it completed.
    m.steps += w.steps + (w.survived ? 0 : 1);
    m.falls += w.survived ? 0 : 1;
  }
  const double T = static_cast<double>(m.steps);
  const double inf = std::numeric_limits<double>::infinity();
  m.estimate = m.falls > 0 ? T / m.falls : inf;
  // Exact Poisson interval for the fall count, as a rate per step, inverted.
  m.lower = T / GammaQuantile(m.falls + 1, 0.975);
  m.upper = m.falls > 0 ? T / GammaQuantile(m.falls, 0.025) : inf;
  return m;
}

CycleAnalysis AnalyzeCycle(const Problem& problem, const Tape& tape, const AnalysisOptions& options) {
  const HybridModel& model = *problem.model;
  const Eigen::MatrixXd& R = problem.tracking.R;
  const double h0 = problem.terrain_nominal;
  CycleAnalysis a;
  a.closed_loop = ReturnMapEigenvalues(model, tape, R, h0, options.index, true, options.finite_difference_step);
  a.open_loop = ReturnMapEigenvalues(model, tape, R, h0, options.index, false, options.finite_difference_step);

  // Constant terrain over the problem's range widened by its width on both sides.
  const TerrainSpec spec = model.Terrain();
  const double width = std::max(problem.terrain.high() - problem.terrain.low(), 1e-6);
  const double low = std::max(spec.lower, problem.terrain.low() - width);
  const double high = std::min(spec.upper, problem.terrain.high() + width);
  const double spacing = options.constant_step > 0 ? options.constant_step : width / 20.0;
  SimulationOptions constant;
  constant.walkers = 1;
  constant.steps = options.constant_steps;
  constant.index = options.index;
  constant.threads = 1;
  for (double h = low; h <= high + 1e-12; h += spacing) {
    a.constant_terrain.push_back(h);
    const SimulationReport r =
        SimulateWalkers(model, tape, R, TerrainDistribution::Discrete({h}, {1.0}), constant);
    a.constant_steps.push_back(r.walkers.front().steps);
  }
  // The contiguous run of survivors around the terrain nearest the nominal.
  std::size_t i0 = 0;
  for (std::size_t i = 0; i < a.constant_terrain.size(); ++i) {
    if (std::fabs(a.constant_terrain[i] - h0) < std::fabs(a.constant_terrain[i0] - h0)) i0 = i;
  }
  const auto survives = [&](std::size_t i) { return a.constant_steps[i] >= options.constant_steps; };
  a.nominal_survives = !a.constant_terrain.empty() && survives(i0);
  if (a.nominal_survives) {
    std::size_t lo = i0, hi = i0;
    while (lo > 0 && survives(lo - 1)) --lo;
    while (hi + 1 < a.constant_terrain.size() && survives(hi + 1)) ++hi;
    a.survived_low = a.constant_terrain[lo];
    a.survived_high = a.constant_terrain[hi];
  }

  SimulationOptions mc;
  mc.walkers = options.walkers;
  mc.steps = options.steps;
  mc.seed = options.seed;
  mc.index = options.index;
  mc.threads = options.threads;
  a.monte_carlo = SimulateWalkers(model, tape, R, problem.terrain, mc);
  a.mfpt = EstimateMeanFirstPassage(a.monte_carlo);
  return a;
}

nlohmann::json CycleAnalysisJson(const CycleAnalysis& a, const Problem& problem, const AnalysisOptions& options) {
  std::vector<double> constant_values;
  for (double h : a.constant_terrain) constant_values.push_back(problem.TerrainFromSi(h));
  std::map<std::string, int> by_reason;
  nlohmann::json falls = nlohmann::json::array();
  for (const WalkerOutcome& w : a.monte_carlo.walkers) {
    if (w.survived) continue;
    ++by_reason[ReasonGroup(w.fall_reason)];
    std::vector<double> terrain;
    for (double h : w.last_terrain) terrain.push_back(problem.TerrainFromSi(h));
    falls.push_back({{"steps", w.steps},
                     {"reason", w.fall_reason},
                     {"last_terrain", terrain},
                     {"state", std::vector<double>(w.final_state.data(), w.final_state.data() + w.final_state.size())},
                     {"max_abs_input", w.max_abs_input}});
  }
  const SimulationReport& mc = a.monte_carlo;
  return {
      {"index", Name(options.index)},
      {"terrain_unit", problem.terrain_unit},
      {"state_names", problem.model->StateNames()},
      {"return_map",
       {{"closed_loop", EigenJson(a.closed_loop)}, {"open_loop", EigenJson(a.open_loop)}}},
      {"constant_terrain",
       {{"values", constant_values},
        {"steps", a.constant_steps},
        {"steps_per_walk", options.constant_steps},
        {"nominal_survives", a.nominal_survives},
        {"survived_range",
         a.nominal_survives ? nlohmann::json{problem.TerrainFromSi(a.survived_low), problem.TerrainFromSi(a.survived_high)}
                            : nlohmann::json(nullptr)}}},
      {"monte_carlo",
       {{"walkers", static_cast<int>(mc.walkers.size())},
        {"steps", mc.steps},
        {"seed", options.seed},
        {"terrain", {problem.TerrainFromSi(problem.terrain.low()), problem.TerrainFromSi(problem.terrain.high())}},
        {"mean_steps", mc.mean_steps},
        {"median_steps", mc.median_steps},
        {"survivors", mc.survivors},
        {"falls_by_reason", by_reason},
        {"falls", falls}}},
      {"mean_first_passage",
       {{"steps", Finite(a.mfpt.estimate)},
        {"lower_95", Finite(a.mfpt.lower)},
        {"upper_95", Finite(a.mfpt.upper)},
        {"unbounded", !std::isfinite(a.mfpt.upper)},
        {"falls", a.mfpt.falls},
        {"step_attempts", a.mfpt.steps}}},
  };
}

}  // namespace rlc

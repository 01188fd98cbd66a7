#include "solver/simulator.h"

#include <algorithm>
#include <atomic>
#include <thread>

namespace rlc {

TrackingController::TrackingController(const HybridModel& model, const Tape& tape,
                                       const Eigen::MatrixXd& R, TrackingIndex index)
    : model_(model), tape_(tape), R_inverse_(R.inverse()), index_(index) {}

double TrackingController::TapeTime(double tau0, double t, const Eigen::VectorXd& x) const {
  if (index_ == TrackingIndex::kPhase) return tape_.TimeOfPhase(model_, model_.Phase(x));
  return std::min(tau0 + t, tape_.end());
}

Eigen::VectorXd TrackingController::Input(double tau, const Eigen::VectorXd& x) const {
  const Eigen::VectorXd x_ref = tape_.State(tau);
  const Eigen::VectorXd u_ref = tape_.Input(tau);
  Eigen::MatrixXd A, B;
  model_.Linearize(x_ref, u_ref, &A, &B);
  const Eigen::VectorXd u = u_ref - R_inverse_ * B.transpose() * (tape_.CostToGo(tau) * (x - x_ref));
  return model_.ClipInput(u);
}

namespace {

WalkerOutcome Walk(const HybridModel& model, const TrackingController& controller,
                   const TerrainDistribution& terrain, const SimulationOptions& options,
                   double max_duration, Rng rng, bool record) {
  const Tape& tape = controller.tape();
  WalkerOutcome out;
  Eigen::VectorXd x = tape.x[tape.post_impact_knot];
  double tau0 = tape.t[tape.post_impact_knot];
  StepOptions step_options{options.ode, max_duration, false, 1e-12};
  for (int step = 0; step < options.steps; ++step) {
    const double h = terrain.Sample(rng);
    out.last_terrain.push_back(h);
    if (out.last_terrain.size() > 5) out.last_terrain.erase(out.last_terrain.begin());
    const InputLaw law = [&](double t, const Eigen::VectorXd& state) {
      const Eigen::VectorXd u = controller.Input(controller.TapeTime(tau0, t, state), state);
      out.max_abs_input = std::max(out.max_abs_input, u.cwiseAbs().maxCoeff());
      return u;
    };
    StepOutcome outcome;
    step_options.record = record && step < options.record_steps;
    try {
      outcome = IntegrateStep(model, law, 0.0, x, h, step_options);
      if (step_options.record) {
        RecordedStep r;
        r.terrain = h;
        r.t.push_back(0.0);
        r.x.push_back(x);
        for (const OdeStep& s : outcome.trajectory) {
          r.t.push_back(s.t1);
          r.x.push_back(s.x1);
        }
        out.recorded.push_back(std::move(r));
      }
    } catch (const std::runtime_error& e) {
      outcome.kind = StepOutcome::Kind::kFall;
      outcome.fall_reason = std::string("integration failed: ") + e.what();
      outcome.x_end = x;
    }
    if (outcome.kind != StepOutcome::Kind::kImpact) {
      out.fall_reason = outcome.fall_reason;
      out.final_state = outcome.x_end;
      return out;
    }
    try {
      x = model.Reset(outcome.x_end, outcome.u_end);
    } catch (const std::runtime_error& e) {
      // A reset that is itself a phase (the SLIP's stance) can fall.
      out.fall_reason = std::string("impact: ") + e.what();
      out.final_state = outcome.x_end;
      return out;
    }
    tau0 = tape.TimeOfPhase(model, model.Phase(x));
    out.steps = step + 1;
  }
  out.survived = true;
  out.final_state = x;
  return out;
}

}  // namespace

SimulationReport SimulateWalkers(const HybridModel& model, const Tape& tape,
                                 const Eigen::MatrixXd& R, const TerrainDistribution& terrain,
                                 const SimulationOptions& options) {
  const TrackingController controller(model, tape, R, options.index);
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
  const auto worker = [&] {
    for (int i = next++; i < options.walkers; i = next++) {
      report.walkers[i] = Walk(model, controller, terrain, options, max_duration,
                               Rng::ForStream(options.seed, static_cast<std::uint64_t>(i)),
                               i < options.record_walkers);
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < threads; ++k) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();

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
                       {"max_abs_input", w.max_abs_input}});
  }
  return {{"walkers", walkers},
          {"steps", report.steps},
          {"seed", options.seed},
          {"index", TrackingIndexName(options.index)},
          {"terrain_unit", problem.terrain_unit},
          {"mean_steps", report.mean_steps},
          {"median_steps", report.median_steps},
          {"survivors", report.survivors},
          {"walker_count", static_cast<int>(report.walkers.size())}};
}

}  // namespace rlc

#include "solver/run.h"

#include <complex>
#include <climits>
#include <ostream>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "common/version.h"
#include "solver/gait_reference.h"
#include "solver/passive_gait.h"
#include "solver/periodic_lqr.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"
#include "solver/simulator.h"
#include "solver/verification.h"

namespace rlc {

SolveOutcome RunSolve(const nlohmann::json& document, const SolveOptions& options) {
  Problem problem = ParseProblem(document);
  if (options.max_cpu_seconds) {
    problem.solver.max_cpu_seconds = std::min(problem.solver.max_cpu_seconds, *options.max_cpu_seconds);
  }
  const SolveReport report = SolveRobustCycle(problem, options.progress);
  const Tape tape = TapeOf(*problem.model, problem.lqr, report.layout, report.solution);
  std::optional<Verification> verification;
  std::string verification_error;
  try {
    verification = VerifySolution(problem, report.layout, tape);
  } catch (const std::exception& e) {
    verification_error = e.what();
  }
  SolveOutcome out;
  out.result = ResultJson(problem, report, tape, verification);
  if (!verification_error.empty()) out.result["verification_error"] = verification_error;
  out.result["rlc"] = {{"version", kVersion}, {"commit", kSourceCommit}};  // what computed it
  const Verdict verdict = JudgeSolve(report, verification ? &*verification : nullptr, verification_error);
  out.result["status"] = verdict.status;
  out.result["verdict"] = VerdictJson(verdict);
  out.status = verdict.status;
  out.success = verdict.status == "solved";
  out.objective_value = report.objective;
  out.solver_status = report.ipopt.status_name;
  out.message = verdict.Explanation();
  if (verdict.status == "failed") {
    const std::string hint = MeshGradingShortfall(problem, report.layout, report.initial);
    if (!hint.empty()) out.message += ", " + hint;
  }
  return out;
}

nlohmann::json VerdictSummaryJson(const SolveOutcome& outcome) {
  return {{"status", outcome.status},
          {"failed_checks", outcome.result.at("verdict").at("failed_checks")},
          {"explanation", outcome.message.empty() ? nlohmann::json(nullptr) : nlohmann::json(outcome.message)}};
}

nlohmann::json WithWarmStart(nlohmann::json problem, const nlohmann::json& result) {
  if (!problem.is_object()) throw InputError("", "must be an object (got " + JsonTypeName(problem) + ")");
  if (!result.is_object()) throw InputError("/initial_guess/result", "must be a result object (got " + JsonTypeName(result) + ")");
  problem["initial_guess"] = {{"type", "result"}, {"result", result}};
  return problem;
}

nlohmann::json RunPassive(const nlohmann::json& document) {
  const Problem problem = ParseProblem(document);
  const HybridModel& model = *problem.model;
  const PassiveGait gait = FindPassiveGait(model, problem.terrain_nominal,
                                           PassiveGaitGuess(model, problem.terrain_nominal));
  const Eigen::VectorXd& x = gait.post_impact_state;
  nlohmann::json eigenvalues = nlohmann::json::array();
  for (const std::complex<double>& v : gait.return_map_eigenvalues) {
    eigenvalues.push_back({{"re", v.real()}, {"im", v.imag()}, {"abs", std::abs(v)}});
  }
  return {{"post_impact_state", std::vector<double>(x.data(), x.data() + x.size())},
          {"state_names", model.StateNames()},
          {"period", gait.period},
          {"return_map_eigenvalues", eigenvalues},
          {"stable", gait.stable},
          {"slope", gait.terrain},
          {"terrain", problem.TerrainFromSi(gait.terrain)},
          {"terrain_unit", problem.terrain_unit},
          {"newton_iterations", gait.iterations},
          {"residual", gait.residual}};
}

nlohmann::json SimulationRequestJson(const SimulationRequest& request) {
  nlohmann::json body = {{"walkers", request.walkers}, {"steps", request.steps}, {"seed", request.seed}};
  if (request.index) body["index"] = Name(*request.index);
  // Only when not the default, so that the requests of sweeps stored before it stay as they were.
  if (request.scuffing != Scuffing::kFall) body["scuffing"] = ScuffingName(request.scuffing);
  if (request.terrain_low && request.terrain_high) {
    body["terrain"] = {{"low", *request.terrain_low}, {"high", *request.terrain_high}};
  }
  if (request.record_walkers > 0 || request.record_steps > 0) {
    body["record"] = {{"walkers", request.record_walkers}, {"steps", request.record_steps}};
  }
  return body;
}

void RequireWithinModelTerrain(const Problem& problem, double low, double high, const std::string& pointer) {
  const TerrainSpec spec = problem.model->Terrain();
  if (problem.TerrainToSi(low) < spec.lower || problem.TerrainToSi(high) > spec.upper) {
    throw InputError(pointer, "must lie in the model's " + spec.parameter + " range [" +
                                  FormatNumber(problem.TerrainFromSi(spec.lower)) + ", " +
                                  FormatNumber(problem.TerrainFromSi(spec.upper)) + "] " + problem.terrain_unit);
  }
}

SimulationRequest ReadSimulationRequest(JsonObjectReader& reader, const SimulationLimits& limits) {
  SimulationRequest r;
  r.walkers = static_cast<int>(reader.Integer("walkers", r.walkers, 1, limits.max_walkers));
  const long long steps = reader.Integer("steps", r.steps);
  // Steps are an int: beyond it a cast would wrap, whatever the product limit allows.
  if (steps < 1 || steps > limits.max_simulated_steps / r.walkers || steps > INT_MAX) {
    throw InputError(reader.PointerTo("steps"), "must be >= 1 with walkers x steps <= " +
                                                    std::to_string(limits.max_simulated_steps) + " (got " +
                                                    std::to_string(steps) + ")");
  }
  r.steps = static_cast<int>(steps);
  r.seed = static_cast<std::uint64_t>(reader.Integer("seed", 1, 0, 1LL << 62));
  if (reader.Has("index")) r.index = ParseTrackingIndex(reader.String("index"), reader.PointerTo("index"));
  if (reader.Has("scuffing")) r.scuffing = ParseScuffing(reader.String("scuffing"), reader.PointerTo("scuffing"));
  if (const nlohmann::json* terrain = reader.Child("terrain")) {
    JsonObjectReader t(*terrain, reader.PointerTo("terrain"));
    r.terrain_low = t.Number("low");
    r.terrain_high = t.Number("high");
    if (!(*r.terrain_low < *r.terrain_high)) {
      throw InputError(t.PointerTo("low"), "must be < high (got " + FormatNumber(*r.terrain_low) + " >= " +
                                               FormatNumber(*r.terrain_high) + ")");
    }
    t.Finish();
  }
  if (const nlohmann::json* record = reader.Child("record")) {
    JsonObjectReader rec(*record, reader.PointerTo("record"));
    r.record_walkers = static_cast<int>(rec.Integer("walkers", 1, 0, limits.max_record_walkers));
    r.record_steps = static_cast<int>(rec.Integer("steps", 10, 0, limits.max_record_steps));
    rec.Finish();
  }
  return r;
}

TrackedReference LoadTrackedReference(const nlohmann::json& document, std::ostream* log) {
  TrackedReference ref;
  ref.is_result = LooksLikeResult(document);
  if (ref.is_result) {
    LoadedResult loaded = LoadResult(document);
    ref.problem = std::move(loaded.problem);
    ref.tape = std::move(loaded.tape);
    // A tracking controller with other weights than the design's needs its own cost-to-go.
    if (!ref.problem.tracking.Q.isApprox(ref.problem.lqr.Q) || !ref.problem.tracking.R.isApprox(ref.problem.lqr.R)) {
      SolvePeriodicLqr(*ref.problem.model, ref.problem.terrain_nominal, ref.problem.tracking, &ref.tape);
    }
    if (log) *log << "rlc: optimised tape of " << ref.tape.size() << " knots\n";
  } else {
    ref.problem = ParseProblem(document);
    PassiveReference passive = MakePassiveReference(ref.problem);
    if (log) {
      *log << "rlc: passive cycle on " << ref.problem.TerrainFromSi(ref.problem.terrain_nominal) << " "
           << ref.problem.terrain_unit << ", period " << passive.gait.period << " s, periodic LQR in "
           << passive.lqr.sweeps << " sweeps\n";
    }
    ref.tape = std::move(passive.tape);
  }
  return ref;
}

nlohmann::json RunSimulation(const nlohmann::json& document, const SimulationRequest& request,
                             std::ostream* log) {
  TrackedReference ref = LoadTrackedReference(document, log);
  Problem& problem = ref.problem;
  if (request.terrain_low || request.terrain_high) {
    const double low = problem.TerrainToSi(request.terrain_low.value_or(problem.TerrainFromSi(problem.terrain.low())));
    const double high = problem.TerrainToSi(request.terrain_high.value_or(problem.TerrainFromSi(problem.terrain.high())));
    if (!(low < high)) throw InputError("/terrain/low", "must be < high");
    RequireWithinModelTerrain(problem, problem.TerrainFromSi(low), problem.TerrainFromSi(high), "/terrain");
    problem.terrain = TerrainDistribution::Uniform(low, high);
  }
  SimulationOptions options;
  options.walkers = request.walkers;
  options.steps = request.steps;
  options.seed = request.seed;
  options.threads = request.threads;
  options.index = request.index.value_or(problem.tracking_index);
  options.impact_feedback = problem.impact_feedback;
  options.scuffing = request.scuffing;
  options.record_walkers = request.record_walkers;
  options.record_steps = request.record_steps;
  if (log) *log << "rlc simulate: " << options.walkers << " walkers x " << options.steps << " steps\n";
  const SimulationReport report =
      SimulateWalkers(*problem.model, ref.tape, problem.tracking.R, problem.terrain, options);
  nlohmann::json result = SimulationReportJson(report, problem, options);
  result["reference"] = ref.is_result ? "result" : "passive";
  result["terrain"] = {{"distribution", Name(problem.terrain.type())},
                       {"low", problem.TerrainFromSi(problem.terrain.low())},
                       {"high", problem.TerrainFromSi(problem.terrain.high())},
                       {"unit", problem.terrain_unit}};
  result["rlc"] = {{"version", kVersion}, {"commit", kSourceCommit}};  // what computed it
  return result;
}

}  // namespace rlc

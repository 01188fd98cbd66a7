#include "server/job_runner.h"

#include <ostream>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "common/version.h"
#include "solver/gait_reference.h"
#include "solver/periodic_lqr.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"
#include "solver/verification.h"

namespace rlc {

SolveJobOutcome RunSolveJob(const Problem& problem, const ProgressCallback& progress) {
  const SolveReport report = SolveRobustCycle(problem, progress);
  const Tape tape = TapeOf(*problem.model, problem.lqr, report.layout, report.solution);
  std::optional<Verification> verification;
  std::string verification_error;
  try {
    verification = VerifySolution(problem, report.layout, tape);
  } catch (const std::exception& e) {
    verification_error = e.what();
  }
  SolveJobOutcome out;
  out.result = ResultJson(problem, report, tape, verification);
  if (!verification_error.empty()) out.result["verification_error"] = verification_error;
  out.result["rlc"] = RlcBuildJson();  // what computed it
  out.success = report.success;
  out.objective_value = report.objective;
  out.solver_status = report.ipopt.status_name;
  if (report.ipopt.converged && report.largest_violation.relative <= 1e-5 && !report.cost_to_go_definite) {
    out.message = "the solve failed: Ipopt converged, but to an indefinite S (eigenvalue " +
                  FormatNumber(report.smallest_cost_to_go_eigenvalue) + " of S's largest at knot " +
                  std::to_string(report.smallest_cost_to_go_eigenvalue_knot) +
                  "): a periodic solution of the Riccati equation that is not the LQR cost-to-go, whose "
                  "negative costs the objective rewards; start from another guess (a warm start from a "
                  "neighbouring solve) or change Q and R";
  } else if (!report.success) {
    out.message = "the solve failed: Ipopt status " + report.ipopt.status_name +
                  "; largest constraint violation " + FormatNumber(report.largest_violation.amount) +
                  " (relative " + FormatNumber(report.largest_violation.relative) + ")" +
                  " (" + report.largest_violation.description + ")";
  }
  return out;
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
    const TerrainSpec spec = problem.model->Terrain();
    if (low < spec.lower || high > spec.upper) {
      throw InputError("/terrain", "must lie in the model's " + spec.parameter + " range");
    }
    problem.terrain = TerrainDistribution::Uniform(low, high);
  }
  SimulationOptions options;
  options.walkers = request.walkers;
  options.steps = request.steps;
  options.seed = request.seed;
  options.threads = request.threads;
  options.index = request.index.value_or(problem.tracking_index);
  options.record_walkers = request.record_walkers;
  options.record_steps = request.record_steps;
  if (log) *log << "rlc simulate: " << options.walkers << " walkers x " << options.steps << " steps\n";
  const SimulationReport report =
      SimulateWalkers(*problem.model, ref.tape, problem.tracking.R, problem.terrain, options);
  nlohmann::json result = SimulationReportJson(report, problem, options);
  result["reference"] = ref.is_result ? "result" : "passive";
  result["terrain"] = {{"distribution", problem.terrain.TypeName()},
                       {"low", problem.TerrainFromSi(problem.terrain.low())},
                       {"high", problem.TerrainFromSi(problem.terrain.high())},
                       {"unit", problem.terrain_unit}};
  result["rlc"] = RlcBuildJson();  // what computed it
  return result;
}

}  // namespace rlc

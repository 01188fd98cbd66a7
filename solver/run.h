#pragma once
// The library's entry points, JSON in and JSON out: what `rlc solve`, `rlc simulate` and
// `rlc passive`, the service's workers and the Python binding all call, so that they produce
// identical results for the same input. Bad input throws InputError naming the field by its JSON
// pointer; a solve that fails is not an exception (its result says why).

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/json_reader.h"
#include "solver/hybrid_step.h"
#include "solver/ipopt_solver.h"
#include "solver/problem.h"
#include "solver/tape.h"

namespace rlc {

struct SolveOptions {
  ProgressCallback progress;  // once per Ipopt iteration; returning false stops the solve
  // A cap on the problem's own solver.max_cpu_seconds (a worker's CPU limit); the echoed problem
  // keeps what the user wrote.
  std::optional<double> max_cpu_seconds;
};

struct SolveOutcome {
  nlohmann::json result;  // the result JSON (also for a failed solve)
  std::string status;     // the verdict: solved, unverified or failed (solver/verification.h)
  bool success = false;   // solved
  std::string message;    // why it failed
  double objective_value = 0.0;
  std::string solver_status;
};

// Parses the problem JSON, solves it, verifies the solution by re-integration and builds the
// result JSON.
SolveOutcome RunSolve(const nlohmann::json& problem, const SolveOptions& options = {});

// What a job list shows of the verdict: {"status", "failed_checks", "explanation" (null when
// solved)}.
nlohmann::json VerdictSummaryJson(const SolveOutcome& outcome);

// The problem with its initial guess replaced by a warm start from `result`.
nlohmann::json WithWarmStart(nlohmann::json problem, const nlohmann::json& result);

// The passive cycle of a problem's model on its nominal terrain (Newton on the return map): state,
// period, return-map eigenvalues.
nlohmann::json RunPassive(const nlohmann::json& problem);

// A rough-terrain simulation of a problem's passive cycle or of a solve result.
struct SimulationRequest {
  int walkers = 20;
  int steps = 100;
  std::uint64_t seed = 1;
  std::optional<TrackingIndex> index;  // default: the problem's tracking index
  Scuffing scuffing = Scuffing::kFall;  // "ignored": a foot below the ground at the crossing is no trip
  int threads = 0;                     // 0: one per core
  // Optional override of the terrain range (in the problem's unit), uniform.
  std::optional<double> terrain_low, terrain_high;
  int record_walkers = 0;  // walkers whose phase trajectories are returned (for the viewer)
  int record_steps = 0;    // of those, how many steps
};

struct SimulationLimits {
  long long max_walkers = 100000;
  long long max_simulated_steps = 100000000000LL;  // walkers x steps
  long long max_record_walkers = 100;
  long long max_record_steps = 100000;
};

// Reads the fields of a simulation request from `reader` (walkers, steps, seed, index, scuffing,
// terrain {low, high}, record {walkers, steps}), leaving reader.Finish() to the caller, whose body may hold
// more (the API's solve_id). Threads are not part of a request: the caller sets them.
SimulationRequest ReadSimulationRequest(JsonObjectReader& reader, const SimulationLimits& limits = {});
// The request as the JSON ReadSimulationRequest reads (threads left out): what a simulation job
// stores.
nlohmann::json SimulationRequestJson(const SimulationRequest& request);
// Throws InputError at `pointer` unless [low, high] (in the problem's terrain unit) lies in the
// model's terrain range.
void RequireWithinModelTerrain(const Problem& problem, double low, double high, const std::string& pointer);

// What a walker tracks: a result's tape (with S for the problem's tracking weights) or, for a
// problem, its passive cycle with the periodic LQR. Throws InputError on a bad document.
struct TrackedReference {
  Problem problem;
  Tape tape;
  bool is_result = false;
};
TrackedReference LoadTrackedReference(const nlohmann::json& document, std::ostream* log = nullptr);

// `document` is a problem or a solve result. Throws InputError on a bad document.
nlohmann::json RunSimulation(const nlohmann::json& document, const SimulationRequest& request,
                             std::ostream* log = nullptr);

}  // namespace rlc

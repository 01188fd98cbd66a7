#pragma once
// The work behind `rlc solve`, `rlc simulate` and the service's jobs, in one place, so that the
// CLI and the workers produce identical results for the same input.

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "solver/ipopt_solver.h"
#include "solver/problem.h"
#include "solver/simulator.h"

namespace rlc {

struct SolveJobOutcome {
  nlohmann::json result;  // the result JSON (also for a failed solve)
  std::string status;     // the verdict: solved, unverified or failed (solver/verification.h)
  bool success = false;   // solved
  std::string message;    // why it failed
  double objective_value = 0.0;
  std::string solver_status;
};

// Solves the problem, verifies the solution by re-integration, and builds the result JSON.
SolveJobOutcome RunSolveJob(const Problem& problem, const ProgressCallback& progress);

// A rough-terrain simulation of a problem's passive cycle or of a solve result.
struct SimulationRequest {
  int walkers = 20;
  int steps = 100;
  std::uint64_t seed = 1;
  std::optional<TrackingIndex> index;  // default: the problem's tracking index
  Scuffing scuffing = Scuffing::kFall;  // "ignored": a foot below the ground at the crossing is no trip
  int threads = 0;
  // Optional override of the terrain range (in the problem's unit), uniform.
  std::optional<double> terrain_low, terrain_high;
  int record_walkers = 0;  // walkers whose phase trajectories are returned (for the viewer)
  int record_steps = 0;    // of those, how many steps
};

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

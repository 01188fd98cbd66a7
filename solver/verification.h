#pragma once
// Independent re-checks of a solved cycle, by other code paths than the collocation:
//  - closure: the tape's own controls, integrated accurately from x(p0) to the nominal guard and
//    reset, land back on x(p0);
//  - the S tape against a backward Riccati sweep with the jump along the same (Hermite) tape;
//  - the objective recomputed on an accurately re-integrated nominal tape, its periodic LQR by
//    backward sweeps, and each sample's impact located on it.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/problem.h"
#include "solver/robust_cycle.h"
#include "solver/tape.h"

namespace rlc {

struct Verification {
  double closure_error = 0.0;            // max |Delta(x-) - x(p0)|
  // The same per state, over that state's scale max(1, its largest |x| on the tape): a rate of
  // 27 rad/s (the five-link biped's swing knee) is not held to the 1e-3 of an angle.
  double closure_scaled = 0.0;
  double riccati_sweep_difference = 0.0; // max over knots <= c0 of |S - S_sweep| / |S_sweep|
  int riccati_sweeps = 0;
  int reintegrated_riccati_sweeps = 0;  // the re-integrated tape's periodic LQR (not in the result JSON)
  std::vector<double> integrated_costs;  // per sample, on the re-integrated tape
  double integrated_expected_cost = 0.0;
  double integrated_worst_cost = 0.0;
  double integrated_objective = 0.0;     // the problem's objective, recomputed
  double integrated_period = 0.0;
  // The re-integration's largest feedback correction |u - u*| over the input range (ReintegratedTape).
  double feedback_correction = 0.0;
  // Per sample, on the re-integrated tape, the guard where it becomes active (the compass gait's
  // legs crossing): negative when the foot is then below that sample's ground.
  std::vector<double> guards_at_activation;
};

// Throws std::runtime_error when the re-integrated tape falls or misses a guard.
Verification VerifySolution(const Problem& problem, const CycleLayout& layout, const Tape& tape);

// What makes a solve `solved`: Ipopt converged (to its tolerance, or only to its acceptable level,
// which the verdict names), and every check of the solution met its stated tolerance. A solve
// that converged but failed a check is `unverified`, with the checks it failed; one that did not
// converge is `failed`.
struct VerdictTolerances {
  double constraint_violation = NlpProblem::kFeasibleViolation;  // largest relative to its constraint's scale
  double cost_to_go_eigenvalue = kIndefiniteCostToGo;  // S's smallest eigenvalue >= -this x largest
  double closure = 1e-3;               // Verification::closure_scaled of the re-integrated tape
  // |collocated - integrated objective| <= objective_gap x max(|either|) + 1e-9 x |initial|: the
  // optimiser can exploit the collocation's error (DESIGN section 3: 0.0106 against 0.0187).
  double objective_gap = 1e-2;
  // S against the independent backward sweep, relative: an S that is not the LQR cost-to-go is off
  // by tens of percent (BENCHMARKS, warm starts: 64-72 %); the collocation's own error is 3e-5 at
  // the paper's Q and 3.3 % at Q = 1e4 (the survival example).
  double riccati_sweep = 5e-2;
  // The feedback that holds the re-integration to the tape, relative to the input range: a tape
  // that obeys the dynamics needs next to none (the paper's example: see RESULTS).
  double feedback_correction = 1e-2;
  // The guard of each sample where it becomes active on the re-integrated tape >= -this (guard
  // units: rad of slope, m of height). The program's clearance constraint holds it >= 0 at the
  // activation knot; where that constraint is active (the paper's example: the shallowest slope),
  // the re-integration lands a little either side of zero.
  double clearance_at_activation = 1e-4;
  // The solution's most negative curvature c on the active constraints' tangent space (the scaled
  // program's, SecondOrderCheck) >= -2 x (this x |objective| + 1e-9 x |initial|): a saddle counts
  // where following its descent one unit of the scaled variables (their typical size) would lower
  // the objective by more than this fraction of it (|c| / 2), as objective_gap judges the
  // objective. Below that the directions are flat: the five-link biped's 17-57 at -1.7e-8 to -8.8e-8
  // (its largest curvature 0.06, objective 1.4e-4), a scanned compass gait's 8 at -4.8e-7, near the
  // rounding of a KKT matrix whose eigenvalues reach 3.7e9 (BENCHMARKS, "Minimum or saddle").
  double negative_curvature = 1e-2;
};

struct VerdictCheck {
  std::string name;  // constraint_violation, cost_to_go_definite, second_order, reintegration, closure,
                     // objective_gap, clearance_at_activation, feedback_correction, riccati_sweep
  double value = 0.0;
  double tolerance = 0.0;
  bool passed = false;
  std::string detail;  // for a failed check: what failed, in words
};

struct Verdict {
  std::string status;       // "solved", "unverified" or "failed"
  std::string convergence;  // "solve_succeeded", "solved_to_acceptable_level" or Ipopt's failure
  std::vector<VerdictCheck> checks;
  std::vector<std::string> FailedChecks() const;
  // One line: why the solve is not solved (empty when it is).
  std::string Explanation() const;
};

// `verification` is null when re-integrating the solution failed (`verification_error` says why).
Verdict JudgeSolve(const SolveReport& report, const Verification* verification,
                   const std::string& verification_error, const VerdictTolerances& tolerances = {});
nlohmann::json VerdictJson(const Verdict& verdict);

// The accurately re-integrated nominal tape (from x(p0), backward to the tape's start and forward
// through the nominal impact to its end, tracked by the tape's own LQR feedback) with its periodic
// LQR. `feedback_correction`, when given, gets the feedback's largest |u - u*| over the input range;
// `riccati_sweeps` the periodic LQR's sweeps.
Tape ReintegratedTape(const Problem& problem, const Tape& tape, double* feedback_correction = nullptr,
                      int* riccati_sweeps = nullptr);

}  // namespace rlc

#pragma once
// Solves an NlpProblem with Ipopt (exact Hessian of the Lagrangian by default, or Ipopt's
// limited-memory approximation), reporting progress per iteration; the callback can stop the
// solve (cancellation).

#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "solver/nlp.h"

namespace rlc {

struct IpoptOptions {
  int max_iterations = 3000;
  double tolerance = 1e-6;
  double acceptable_tolerance = 1e-4;
  double max_cpu_seconds = 600.0;
  int print_level = 0;  // Ipopt's own output (to stdout); our progress goes through the callback
  std::string hessian_approximation = "exact";  // or "limited-memory"
  std::string linear_solver = "mumps";
  // The barrier parameter's update (Ipopt's adaptive strategy with the probing oracle) and how far
  // the starting point is pushed inside its bounds. This program has many local optima (bang-bang
  // inputs on a discretised cycle); from the paper's passive guess, small rounding differences
  // (another BLAS) sent the monotone default to poorer ones, these settings to the good one every
  // time (BENCHMARKS.md, "Which local optimum").
  std::string mu_strategy = "adaptive";
  std::string mu_oracle = "probing";
  double bound_push = 1e-4;
  // With the limited-memory Hessian: Ipopt's default of 6 L-BFGS pairs stalls on the Riccati
  // constraints' curvature (the paper's example did not converge in 3,000 iterations); 30
  // converges it in a few hundred.
  int limited_memory_history = 30;
  // The start is a solution of a nearby program without its multipliers (the same problem on a
  // coarser mesh): the barrier starts small and decreases monotonically, and the start is barely
  // pushed into its bounds, so that Ipopt refines it instead of leaving it. With the cold settings
  // the paper's example at N = 80 from its N = 34 solution ran out of 3,000 iterations; with these
  // it takes 32 (BENCHMARKS.md, "Mesh refinement").
  bool start_near_solution = false;
  nlohmann::json extra = nlohmann::json::object();  // further Ipopt options by name
};

// Multipliers of a previous solve of the same program, for a warm start.
struct Multipliers {
  Eigen::VectorXd constraints, lower_bounds, upper_bounds;
  bool empty() const { return constraints.size() == 0; }
};

struct IterationProgress {
  int iteration = 0;
  double objective = 0.0;
  double constraint_violation = 0.0;
  double dual_infeasibility = 0.0;
  double elapsed_seconds = 0.0;
  // How Ipopt got there, as its own iteration table shows: what makes a solve slow is visible in
  // these (a barrier that fell too early, steps cut short near bounds, inertia corrections).
  double barrier = 0.0;          // mu
  double regularization = 0.0;   // the Hessian's perturbation delta_w (0: none was needed)
  double primal_step = 0.0;      // alpha_pr, the fraction of the Newton step taken
  double dual_step = 0.0;        // alpha_du
  int line_search_trials = 0;
};
// The line the command line and the job log print per iteration.
std::string IterationLine(const IterationProgress& p);
// Returns false to stop the solve.
using ProgressCallback = std::function<bool(const IterationProgress&)>;

struct IpoptOutcome {
  int status = -199;
  std::string status_name;
  bool converged = false;  // solved, or solved to the acceptable level
  int iterations = 0;
  double seconds = 0.0;
  double objective = 0.0;
  Eigen::VectorXd x;
  Multipliers multipliers;
  // The Hessian perturbation (Ipopt's delta_w) of the regular step that reached the last iterate,
  // with the exact Hessian: 0 where that step's KKT matrix (at the iterate before, barrier terms
  // included) had the inertia of a minimum, a sign (not a proof) of a strict local minimum.
  // Above 0 the Hessian there was indefinite or singular, and a neighbour's Newton steps from the
  // multipliers can follow the negative curvature (ResultInitialGuess). Unknown (empty) without
  // such a step: no step taken, a last step in the restoration phase, or a limited-memory
  // Hessian, which is positive definite by construction.
  std::optional<double> final_hessian_perturbation;
};

std::string IpoptStatusName(int status);

// With `warm` multipliers of matching sizes, Ipopt starts from them (warm_start_init_point).
IpoptOutcome SolveNlp(NlpProblem& problem, const IpoptOptions& options,
                      const ProgressCallback& progress, const Multipliers& warm = {});

}  // namespace rlc

#pragma once
// Solves an NlpProblem with Ipopt (limited-memory Hessian by default), reporting progress per
// iteration; the callback can stop the solve (cancellation).

#include <functional>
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
  std::string hessian_approximation = "limited-memory";
  std::string linear_solver = "mumps";
  // Ipopt's default of 6 L-BFGS pairs stalls on the Riccati constraints' curvature (the paper's
  // example did not converge in 3,000 iterations); 30 converges it in a few hundred.
  int limited_memory_history = 30;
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
};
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
};

std::string IpoptStatusName(int status);

// With `warm` multipliers of matching sizes, Ipopt starts from them (warm_start_init_point).
IpoptOutcome SolveNlp(NlpProblem& problem, const IpoptOptions& options,
                      const ProgressCallback& progress, const Multipliers& warm = {});

}  // namespace rlc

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
  nlohmann::json extra = nlohmann::json::object();  // further Ipopt options by name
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
};

std::string IpoptStatusName(int status);

IpoptOutcome SolveNlp(NlpProblem& problem, const IpoptOptions& options,
                      const ProgressCallback& progress);

}  // namespace rlc

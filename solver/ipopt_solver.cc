#include "solver/ipopt_solver.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>

namespace rlc {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt sees the program scaled: variables divided by their typical magnitudes, rows by their
// blocks' (NlpProblem's file comment), so that its tolerances and rlc's violation check agree.
class NlpAdapter : public Ipopt::TNLP {
 public:
  NlpAdapter(NlpProblem& problem, const ProgressCallback& progress, const Multipliers& warm, bool exact_hessian)
      : problem_(problem),
        progress_(progress),
        warm_(warm),
        exact_hessian_(exact_hessian),
        variable_scale_(problem.variable_scale()),
        row_scale_(problem.RowScale()),
        start_(std::chrono::steady_clock::now()) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = problem_.num_variables();
    m = problem_.num_constraints();
    nnz_jac_g = problem_.num_jacobian_entries();
    nnz_h_lag = exact_hessian_ ? problem_.num_hessian_entries() : 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = ScaledBound(problem_.variable_lower()[i], variable_scale_[i]);
      x_u[i] = ScaledBound(problem_.variable_upper()[i], variable_scale_[i]);
    }
    const Eigen::VectorXd lower = problem_.ConstraintLower(), upper = problem_.ConstraintUpper();
    for (Index r = 0; r < m; ++r) {
      g_l[r] = ScaledBound(lower[r], row_scale_[r]);
      g_u[r] = ScaledBound(upper[r], row_scale_[r]);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override {
    if ((init_z || init_lambda) && warm_.empty()) return false;
    if (init_x) Eigen::Map<Eigen::VectorXd>(x, n) = problem_.initial().cwiseQuotient(variable_scale_);
    if (init_z) {
      Eigen::Map<Eigen::VectorXd>(z_L, n) = warm_.lower_bounds;
      Eigen::Map<Eigen::VectorXd>(z_U, n) = warm_.upper_bounds;
    }
    if (init_lambda) Eigen::Map<Eigen::VectorXd>(lambda, m) = warm_.constraints;
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    Evaluate(n, x);
    obj_value = problem_.objective();
    return std::isfinite(obj_value);
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    Evaluate(n, x);
    Eigen::Map<Eigen::VectorXd>(grad_f, n) = problem_.gradient().cwiseProduct(variable_scale_);
    return problem_.gradient().allFinite();
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    Evaluate(n, x);
    Eigen::Map<Eigen::VectorXd>(g, m) = problem_.constraints().cwiseQuotient(row_scale_);
    return problem_.constraints().allFinite();
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index, Index nele_jac, Index* iRow, Index* jCol,
                  Number* values) override {
    const std::vector<int>& rows = problem_.jacobian_rows();
    const std::vector<int>& cols = problem_.jacobian_cols();
    if (values == nullptr) {
      for (Index k = 0; k < nele_jac; ++k) {
        iRow[k] = rows[k];
        jCol[k] = cols[k];
      }
      return true;
    }
    Evaluate(n, x);
    const Eigen::VectorXd& jacobian = problem_.jacobian_values();
    for (Index k = 0; k < nele_jac; ++k) values[k] = jacobian[k] * variable_scale_[cols[k]] / row_scale_[rows[k]];
    return jacobian.allFinite();
  }

  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index m, const Number* lambda, bool,
              Index nele_hess, Index* iRow, Index* jCol, Number* values) override {
    const std::vector<SparseEntry>& entries = problem_.hessian_entries();
    if (values == nullptr) {
      for (Index k = 0; k < nele_hess; ++k) {
        iRow[k] = entries[k].row;
        jCol[k] = entries[k].col;
      }
      return true;
    }
    Unscale(n, x);
    weights_.resize(m);
    for (Index r = 0; r < m; ++r) weights_[r] = lambda[r] / row_scale_[r];
    const Eigen::VectorXd& hessian = problem_.EvaluateHessian(unscaled_.data(), obj_factor, weights_.data());
    for (Index k = 0; k < nele_hess; ++k) {
      values[k] = hessian[k] * variable_scale_[entries[k].row] * variable_scale_[entries[k].col];
    }
    return hessian.allFinite();
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = Eigen::Map<const Eigen::VectorXd>(x, n).cwiseProduct(variable_scale_);
    multipliers_.lower_bounds = Eigen::Map<const Eigen::VectorXd>(z_L, n);
    multipliers_.upper_bounds = Eigen::Map<const Eigen::VectorXd>(z_U, n);
    multipliers_.constraints = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    objective_ = obj_value;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number mu, Number, Number regularization_size, Number alpha_du,
                             Number alpha_pr, Index ls_trials, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    // The last regular step's perturbation: not at iteration 0 (no step), in the restoration
    // phase (another problem's), nor at the regular report that repeats the restoration's last
    // iteration (its value is the step that failed before it).
    const bool regular_step = mode == Ipopt::RegularMode && iter > iterations_ && exact_hessian_;
    final_hessian_perturbation_ = regular_step ? std::optional<double>(regularization_size) : std::nullopt;
    iterations_ = iter;
    // Leaving its restoration phase, Ipopt reports the last restoration iteration once more (in
    // regular mode): it is streamed once.
    if (!progress_ || iter <= last_streamed_) return true;
    last_streamed_ = iter;
    IterationProgress p;
    p.iteration = iter;
    p.objective = obj_value;
    p.constraint_violation = inf_pr;
    p.dual_infeasibility = inf_du;
    p.barrier = mu;
    p.regularization = regularization_size;
    p.primal_step = alpha_pr;
    p.dual_step = alpha_du;
    p.line_search_trials = ls_trials;
    p.elapsed_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return progress_(p);
  }

  const Eigen::VectorXd& solution() const { return solution_; }
  int hessian_evaluations() const { return problem_.hessian_evaluations(); }
  const Multipliers& multipliers() const { return multipliers_; }
  double objective() const { return objective_; }
  int iterations() const { return iterations_; }
  std::optional<double> final_hessian_perturbation() const { return final_hessian_perturbation_; }

 private:
  static double ScaledBound(double bound, double scale) {
    return IsBound(bound) ? bound / scale : bound;  // no bound stays none
  }
  void Unscale(Index n, const Number* x) {
    unscaled_.resize(n);
    for (Index i = 0; i < n; ++i) unscaled_[i] = x[i] * variable_scale_[i];
  }
  void Evaluate(Index n, const Number* x) {
    Unscale(n, x);
    problem_.Evaluate(unscaled_.data());
  }

  NlpProblem& problem_;
  const ProgressCallback& progress_;
  const Multipliers& warm_;
  int last_streamed_ = -1;
  bool exact_hessian_;
  Eigen::VectorXd variable_scale_, row_scale_;
  std::vector<double> unscaled_, weights_;
  Multipliers multipliers_;
  std::chrono::steady_clock::time_point start_;
  Eigen::VectorXd solution_;
  double objective_ = 0.0;
  int iterations_ = 0;
  std::optional<double> final_hessian_perturbation_;
};

// MUMPS allocates its workspace afresh for each factorisation. The five-link biped's is larger
// than glibc's largest adaptive mmap threshold (32 MiB), so each factorisation mapped new pages
// that the kernel zeroed and faulted in: a third of that solve's time (BENCHMARKS, "MUMPS's
// workspace in the heap"). Blocks up to 1 GiB now come from the heap and stay there during a
// solve; the solve hands them back at its end (malloc_trim). Process-wide and set once; the
// iterates are unchanged.
void KeepLargeBlocksInTheHeap() {
#ifdef __GLIBC__
  // The mallopt(3) manual gives 32 MiB as the threshold's limit on 64-bit systems (Debian 12's
  // glibc 2.36 takes 1 GiB); a glibc that refuses it keeps its trim threshold too, since setting
  // that alone would turn the adaptive mmap threshold off.
  static const bool done = mallopt(M_MMAP_THRESHOLD, 1 << 30) == 1 && mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
  (void)done;
#endif
}

void ReturnFreeHeapToTheSystem() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

}  // namespace

std::string IpoptStatusName(int status) {
  switch (status) {
    case Ipopt::Solve_Succeeded: return "solve_succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "solved_to_acceptable_level";
    case Ipopt::Infeasible_Problem_Detected: return "infeasible_problem_detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "search_direction_becomes_too_small";
    case Ipopt::Diverging_Iterates: return "diverging_iterates";
    case Ipopt::User_Requested_Stop: return "user_requested_stop";
    case Ipopt::Feasible_Point_Found: return "feasible_point_found";
    case Ipopt::Maximum_Iterations_Exceeded: return "maximum_iterations_exceeded";
    case Ipopt::Restoration_Failed: return "restoration_failed";
    case Ipopt::Error_In_Step_Computation: return "error_in_step_computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "maximum_cpu_time_exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "not_enough_degrees_of_freedom";
    case Ipopt::Invalid_Problem_Definition: return "invalid_problem_definition";
    case Ipopt::Invalid_Option: return "invalid_option";
    case Ipopt::Invalid_Number_Detected: return "invalid_number_detected";
    default: return "internal_error";
  }
}

std::string IterationLine(const IterationProgress& p) {
  char text[200];
  std::snprintf(text, sizeof text,
                "iter %5d  objective %.8e  violation %.3e  dual %.3e  mu %.1e  delta_w %.1e  alpha_pr %.2e  alpha_du %.2e  ls %d  %.1f s\n",
                p.iteration, p.objective, p.constraint_violation, p.dual_infeasibility, p.barrier, p.regularization,
                p.primal_step, p.dual_step, p.line_search_trials, p.elapsed_seconds);
  return text;
}

namespace {

IpoptOutcome SolveOnce(NlpProblem& problem, const IpoptOptions& options, const ProgressCallback& progress,
                       const Multipliers& warm) {
  const bool use_warm = warm.constraints.size() == problem.num_constraints() &&
                        warm.lower_bounds.size() == problem.num_variables() &&
                        warm.upper_bounds.size() == problem.num_variables();
  const Multipliers none;
  const bool exact = options.hessian_approximation == "exact";
  Ipopt::SmartPtr<NlpAdapter> adapter = new NlpAdapter(problem, progress, use_warm ? warm : none, exact);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  app->Options()->SetNumericValue("tol", options.tolerance);
  app->Options()->SetNumericValue("acceptable_tol", options.acceptable_tolerance);
  app->Options()->SetNumericValue("constr_viol_tol", options.tolerance);
  app->Options()->SetNumericValue("max_cpu_time", options.max_cpu_seconds);
  app->Options()->SetIntegerValue("print_level", options.print_level);
  app->Options()->SetStringValue("hessian_approximation", options.hessian_approximation);
  app->Options()->SetStringValue("linear_solver", options.linear_solver);
  app->Options()->SetStringValue("mu_strategy", options.mu_strategy);
  app->Options()->SetStringValue("mu_oracle", options.mu_oracle);
  app->Options()->SetNumericValue("bound_push", options.bound_push);
  app->Options()->SetNumericValue("bound_frac", options.bound_push);
  app->Options()->SetIntegerValue("limited_memory_max_history", options.limited_memory_history);
  // The program is scaled already (NlpAdapter); Ipopt's own gradient-based scaling would make its
  // violations differ from rlc's.
  app->Options()->SetStringValue("nlp_scaling_method", "none");
  app->Options()->SetStringValue("sb", "yes");  // no banner
  // MUMPS's ordering: AMF, what its automatic choice takes for every program measured with
  // MUMPS's own scaling (so their iterates are unchanged). Without that scaling the automatic
  // choice takes SCOTCH for the five-link biped's KKT matrix, and Debian's SCOTCH orders it
  // differently from run to run: the solve could not be reproduced (BENCHMARKS, "MUMPS without its
  // own scaling").
  if (options.linear_solver == "mumps" && !app->Options()->SetIntegerValue("mumps_pivot_order", 2)) {
    throw std::logic_error("Ipopt refused mumps_pivot_order 2");
  }
  if (options.start_near_solution && !use_warm) {
    app->Options()->SetStringValue("mu_strategy", "monotone");
    app->Options()->SetNumericValue("mu_init", 1e-6);
    app->Options()->SetNumericValue("bound_push", 1e-8);
    app->Options()->SetNumericValue("bound_frac", 1e-8);
  }
  if (use_warm) {
    app->Options()->SetStringValue("warm_start_init_point", "yes");
    app->Options()->SetNumericValue("mu_init", 1e-6);
    app->Options()->SetNumericValue("warm_start_bound_push", 1e-9);
    app->Options()->SetNumericValue("warm_start_bound_frac", 1e-9);
    app->Options()->SetNumericValue("warm_start_slack_bound_push", 1e-9);
    app->Options()->SetNumericValue("warm_start_slack_bound_frac", 1e-9);
    app->Options()->SetNumericValue("warm_start_mult_bound_push", 1e-9);
  }
  for (const auto& [name, value] : options.extra.items()) {
    bool ok = false;
    if (value.is_string()) {
      ok = app->Options()->SetStringValue(name, value.get<std::string>());
    } else if (value.is_number_integer()) {
      // An integer in JSON may name a numeric option ("obj_scaling_factor": 100) as well.
      ok = app->Options()->SetIntegerValue(name, value.get<int>()) ||
           app->Options()->SetNumericValue(name, value.get<double>());
    } else if (value.is_number()) {
      ok = app->Options()->SetNumericValue(name, value.get<double>());
    }
    if (!ok) throw std::invalid_argument("Ipopt rejected the option " + name);
  }
  const auto start = std::chrono::steady_clock::now();
  IpoptOutcome outcome;
  // No options file: an ipopt.opt in the working directory would silently change every solve.
  Ipopt::ApplicationReturnStatus status = app->Initialize("");
  if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(adapter);
  outcome.status = static_cast<int>(status);
  outcome.status_name = IpoptStatusName(outcome.status);
  outcome.converged = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  outcome.iterations = adapter->iterations();
  outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  outcome.x = adapter->solution().size() ? adapter->solution() : problem.initial();
  outcome.objective = adapter->objective();
  outcome.multipliers = adapter->multipliers();
  outcome.final_hessian_perturbation = adapter->final_hessian_perturbation();
  return outcome;
}

}  // namespace

IpoptOutcome SolveNlp(NlpProblem& problem, const IpoptOptions& options,
                      const ProgressCallback& progress, const Multipliers& warm) {
  KeepLargeBlocksInTheHeap();
  struct TrimOnExit {
    ~TrimOnExit() { ReturnFreeHeapToTheSystem(); }
  } trim;  // also when the solve throws
  return SolveOnce(problem, options, progress, warm);  // Ipopt and MUMPS are freed inside
}

}  // namespace rlc

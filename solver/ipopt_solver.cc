#include "solver/ipopt_solver.h"

#include <chrono>

#include <coin/IpIpoptApplication.hpp>
#include <coin/IpTNLP.hpp>

namespace rlc {
namespace {

using Ipopt::Index;
using Ipopt::Number;

class NlpAdapter : public Ipopt::TNLP {
 public:
  NlpAdapter(NlpProblem& problem, const ProgressCallback& progress, const Multipliers& warm)
      : problem_(problem), progress_(progress), warm_(warm), start_(std::chrono::steady_clock::now()) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = problem_.num_variables();
    m = problem_.num_constraints();
    nnz_jac_g = problem_.num_jacobian_entries();
    nnz_h_lag = 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    Eigen::Map<Eigen::VectorXd>(x_l, n) = problem_.variable_lower();
    Eigen::Map<Eigen::VectorXd>(x_u, n) = problem_.variable_upper();
    Eigen::Map<Eigen::VectorXd>(g_l, m) = problem_.ConstraintLower();
    Eigen::Map<Eigen::VectorXd>(g_u, m) = problem_.ConstraintUpper();
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override {
    if ((init_z || init_lambda) && warm_.empty()) return false;
    if (init_x) Eigen::Map<Eigen::VectorXd>(x, n) = problem_.initial();
    if (init_z) {
      Eigen::Map<Eigen::VectorXd>(z_L, n) = warm_.lower_bounds;
      Eigen::Map<Eigen::VectorXd>(z_U, n) = warm_.upper_bounds;
    }
    if (init_lambda) Eigen::Map<Eigen::VectorXd>(lambda, m) = warm_.constraints;
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& obj_value) override {
    problem_.Evaluate(x);
    obj_value = problem_.objective();
    return std::isfinite(obj_value);
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    problem_.Evaluate(x);
    Eigen::Map<Eigen::VectorXd>(grad_f, n) = problem_.gradient();
    return problem_.gradient().allFinite();
  }

  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    problem_.Evaluate(x);
    Eigen::Map<Eigen::VectorXd>(g, m) = problem_.constraints();
    return problem_.constraints().allFinite();
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index nele_jac, Index* iRow, Index* jCol,
                  Number* values) override {
    if (values == nullptr) {
      for (Index k = 0; k < nele_jac; ++k) {
        iRow[k] = problem_.jacobian_rows()[k];
        jCol[k] = problem_.jacobian_cols()[k];
      }
      return true;
    }
    problem_.Evaluate(x);
    Eigen::Map<Eigen::VectorXd>(values, nele_jac) = problem_.jacobian_values();
    return problem_.jacobian_values().allFinite();
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda,
                         Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = Eigen::Map<const Eigen::VectorXd>(x, n);
    multipliers_.lower_bounds = Eigen::Map<const Eigen::VectorXd>(z_L, n);
    multipliers_.upper_bounds = Eigen::Map<const Eigen::VectorXd>(z_U, n);
    multipliers_.constraints = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    objective_ = obj_value;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number, Number, Number, Number, Number, Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    if (!progress_) return true;
    IterationProgress p;
    p.iteration = iter;
    p.objective = obj_value;
    p.constraint_violation = inf_pr;
    p.dual_infeasibility = inf_du;
    p.elapsed_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    return progress_(p);
  }

  const Eigen::VectorXd& solution() const { return solution_; }
  const Multipliers& multipliers() const { return multipliers_; }
  double objective() const { return objective_; }
  int iterations() const { return iterations_; }

 private:
  NlpProblem& problem_;
  const ProgressCallback& progress_;
  const Multipliers& warm_;
  Multipliers multipliers_;
  std::chrono::steady_clock::time_point start_;
  Eigen::VectorXd solution_;
  double objective_ = 0.0;
  int iterations_ = 0;
};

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

IpoptOutcome SolveNlp(NlpProblem& problem, const IpoptOptions& options,
                      const ProgressCallback& progress, const Multipliers& warm) {
  const bool use_warm = warm.constraints.size() == problem.num_constraints() &&
                        warm.lower_bounds.size() == problem.num_variables() &&
                        warm.upper_bounds.size() == problem.num_variables();
  const Multipliers none;
  Ipopt::SmartPtr<NlpAdapter> adapter = new NlpAdapter(problem, progress, use_warm ? warm : none);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  app->Options()->SetNumericValue("tol", options.tolerance);
  app->Options()->SetNumericValue("acceptable_tol", options.acceptable_tolerance);
  app->Options()->SetNumericValue("constr_viol_tol", options.tolerance);
  app->Options()->SetNumericValue("max_cpu_time", options.max_cpu_seconds);
  app->Options()->SetIntegerValue("print_level", options.print_level);
  app->Options()->SetStringValue("hessian_approximation", options.hessian_approximation);
  app->Options()->SetStringValue("linear_solver", options.linear_solver);
  app->Options()->SetIntegerValue("limited_memory_max_history", options.limited_memory_history);
  app->Options()->SetStringValue("sb", "yes");  // no banner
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
  return outcome;
}

}  // namespace rlc

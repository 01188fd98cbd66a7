#include "solver/ipopt_options.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "common/input_error.h"
#include "common/json_reader.h"

namespace rlc {
namespace {

using Type = IpoptOptionRule::Type;

IpoptOptionRule Number(std::string name, double lower, double upper, bool lower_open = false, bool upper_open = false) {
  return {std::move(name), Type::kNumber, lower, upper, lower_open, upper_open, {}};
}
IpoptOptionRule Positive(std::string name, double upper) { return Number(std::move(name), 0.0, upper, true); }
IpoptOptionRule Integer(std::string name, double lower, double upper) {
  return {std::move(name), Type::kInteger, lower, upper, false, false, {}};
}
IpoptOptionRule IntegerIn(std::string name, std::vector<int> values, std::string why) {
  if (values.empty()) throw std::logic_error("IntegerIn needs values");
  IpoptOptionRule rule = Integer(std::move(name), *std::min_element(values.begin(), values.end()),
                                 *std::max_element(values.begin(), values.end()));
  rule.integers = std::move(values);
  rule.why = std::move(why);
  return rule;
}
IpoptOptionRule Choice(std::string name, std::vector<std::string> values) {
  return {std::move(name), Type::kString, 0.0, 0.0, false, false, std::move(values)};
}
IpoptOptionRule YesNo(std::string name) { return Choice(std::move(name), {"no", "yes"}); }

// Options rlc sets from the problem's own fields (or always): a client sets those fields instead.
const std::set<std::string>& SetByRlc() {
  static const std::set<std::string> names = {"max_iter",     "tol",          "constr_viol_tol",
                                              "max_cpu_time", "print_level",  "hessian_approximation",
                                              "linear_solver", "sb"};
  return names;
}

std::string Describe(const IpoptOptionRule& rule) {
  if (rule.type == Type::kString) {
    std::string values;
    for (const std::string& v : rule.values) values += (values.empty() ? "\"" : ", \"") + v + "\"";
    return "one of " + values;
  }
  if (!rule.integers.empty()) {
    std::string values;
    for (const int v : rule.integers) values += (values.empty() ? "" : ", ") + std::to_string(v);
    return "one of " + values;
  }
  return std::string(rule.type == Type::kInteger ? "an integer" : "a number") + " in " + (rule.lower_open ? "(" : "[") +
         FormatNumber(rule.lower) + ", " + FormatNumber(rule.upper) + (rule.upper_open ? ")" : "]");
}

void CheckValue(const IpoptOptionRule& rule, const nlohmann::json& value, const std::string& pointer) {
  const std::string expected = "must be " + Describe(rule);
  if (rule.type == Type::kString) {
    const bool known = value.is_string() &&
                       std::find(rule.values.begin(), rule.values.end(), value.get<std::string>()) != rule.values.end();
    if (!known) throw InputError(pointer, expected + (value.is_string() ? "" : " (got " + JsonTypeName(value) + ")"));
    return;
  }
  if (!value.is_number() || (rule.type == Type::kInteger && !value.is_number_integer())) {
    throw InputError(pointer, expected + " (got " + JsonTypeName(value) + ")");
  }
  const double v = value.get<double>();
  const bool above = rule.lower_open ? v > rule.lower : v >= rule.lower;
  const bool below = rule.upper_open ? v < rule.upper : v <= rule.upper;
  const bool listed = rule.integers.empty() || std::find(rule.integers.begin(), rule.integers.end(), v) != rule.integers.end();
  if (!std::isfinite(v) || !above || !below || !listed) {
    throw InputError(pointer, expected + " (got " + FormatNumber(v) + ")" + (rule.why.empty() ? "" : ": " + rule.why));
  }
}

}  // namespace

const std::vector<IpoptOptionRule>& IpoptOptionRules() {
  // Names, types and values as Ipopt 3.11 registers them (tests/ipopt_options_test.cc checks each
  // against Ipopt's own registry); the ranges are Ipopt's, narrowed to finite values a solve of
  // this program can use.
  static const std::vector<IpoptOptionRule> rules = {
      // Barrier parameter.
      Choice("mu_strategy", {"monotone", "adaptive"}),
      Choice("mu_oracle", {"probing", "loqo", "quality-function"}),
      Choice("adaptive_mu_globalization", {"kkt-error", "obj-constr-filter", "never-monotone-mode"}),
      Positive("mu_init", 1e3),
      Positive("mu_max", 1e10),
      Positive("mu_min", 1.0),
      Number("mu_target", 0.0, 1.0),
      Number("mu_linear_decrease_factor", 0.0, 1.0, true, true),
      Number("mu_superlinear_decrease_power", 1.0, 2.0, true, true),
      Positive("barrier_tol_factor", 1e6),
      Integer("quality_function_max_section_steps", 0, 100),
      // Undocumented in Ipopt: the adaptive strategy keeps mu at least this factor times the primal
      // and dual infeasibilities relative to the start's (each over max(1, start)), in free mode and
      // when it switches to monotone mode (capped by the KKT references under "kkt-error").
      Number("adaptive_mu_safeguard_factor", 0.0, 1e3),
      Positive("adaptive_mu_monotone_init_factor", 1e3),
      YesNo("adaptive_mu_restore_previous_iterate"),
      // Scaling.
      Choice("nlp_scaling_method", {"none", "gradient-based"}),
      Positive("obj_scaling_factor", 1e10),
      Positive("nlp_scaling_max_gradient", 1e10),
      // Initialisation.
      Positive("bound_push", 1.0),
      Number("bound_frac", 0.0, 0.5, true),
      Positive("slack_bound_push", 1.0),
      Number("slack_bound_frac", 0.0, 0.5, true),
      Number("bound_relax_factor", 0.0, 1e-3),
      Positive("bound_mult_init_val", 1e6),
      Choice("bound_mult_init_method", {"constant", "mu-based"}),
      Number("constr_mult_init_max", 0.0, 1e10),
      YesNo("least_square_init_primal"),
      YesNo("least_square_init_duals"),
      Choice("fixed_variable_treatment", {"make_parameter", "make_constraint", "relax_bounds"}),
      YesNo("honor_original_bounds"),
      // Termination (beside solver.tolerance and solver.max_iterations).
      Positive("acceptable_tol", 1.0),
      Integer("acceptable_iter", 0, 1000),
      Positive("acceptable_constr_viol_tol", 1.0),
      Positive("acceptable_dual_inf_tol", 1e10),
      Positive("acceptable_compl_inf_tol", 1.0),
      Number("acceptable_obj_change_tol", 0.0, 1e20),
      Positive("dual_inf_tol", 1e10),
      Positive("compl_inf_tol", 1.0),
      Positive("diverging_iterates_tol", 1e30),
      // Step computation and line search.
      Choice("line_search_method", {"filter", "cg-penalty"}),
      Choice("alpha_for_y", {"primal", "bound-mult", "min", "max", "full", "min-dual-infeas", "safer-min-dual-infeas",
                             "primal-and-full", "dual-and-full", "acceptor"}),
      YesNo("recalc_y"),
      Positive("recalc_y_feas_tol", 1.0),
      YesNo("accept_every_trial_step"),
      Choice("corrector_type", {"none", "affine", "primal-dual"}),
      Integer("max_soc", 0, 100),
      Integer("watchdog_shortened_iter_trigger", 0, 1000),
      Integer("watchdog_trial_iter_max", 1, 100),
      Number("kappa_d", 0.0, 1.0),
      Positive("s_max", 1e6),
      Positive("theta_max_fact", 1e10),
      Positive("theta_min_fact", 1.0),
      Number("tiny_step_tol", 0.0, 1.0),
      YesNo("fast_step_computation"),
      // Inertia correction: the Hessian's perturbation when the KKT matrix has the wrong inertia
      // (each trial is another factorisation).
      Positive("first_hessian_perturbation", 1e10),
      Number("min_hessian_perturbation", 0.0, 1.0),
      Positive("max_hessian_perturbation", 1e20),
      Number("perturb_inc_fact_first", 1.0, 1e10, true),
      Number("perturb_inc_fact", 1.0, 1e10, true),
      Number("perturb_dec_fact", 0.0, 1.0, true, true),
      Number("jacobian_regularization_value", 0.0, 1.0),
      YesNo("perturb_always_cd"),
      // Restoration phase.
      YesNo("expect_infeasible_problem"),
      YesNo("start_with_resto"),
      Number("required_infeasibility_reduction", 0.0, 1.0, false, true),
      Integer("max_resto_iter", 0, 1000000),
      Positive("resto_penalty_parameter", 1e10),
      Number("soft_resto_pderror_reduction_factor", 0.0, 1.0),
      YesNo("evaluate_orig_obj_at_resto_trial"),
      // Limited-memory Hessian.
      Integer("limited_memory_max_history", 0, 500),
      Choice("limited_memory_update_type", {"bfgs", "sr1"}),
      Choice("limited_memory_initialization", {"scalar1", "scalar2", "scalar3", "scalar4", "constant"}),
      Positive("limited_memory_init_val", 1e10),
      Integer("limited_memory_max_skipping", 1, 100),
      Choice("limited_memory_aug_solver", {"sherman-morrison", "extended"}),
      // MUMPS (the job's memory limit bounds mumps_mem_percent in effect).
      Integer("mumps_mem_percent", 0, 10000),
      Number("mumps_pivtol", 0.0, 1.0),
      Number("mumps_pivtolmax", 0.0, 1.0),
      Integer("mumps_permuting_scaling", 0, 7),
      // rlc sets AMF (2), what MUMPS's automatic choice took for every program measured with
      // MUMPS's scaling; SolveNlp says why.
      IntegerIn("mumps_pivot_order", {0, 2, 4, 6},
                "SCOTCH (3) orders differently from run to run in Debian's build, so that a solve cannot be "
                "reproduced, and the automatic choice (7) can pick it; METIS (5) is not in Debian's MUMPS; 1 "
                "needs an ordering rlc does not give"),
      Integer("mumps_scaling", -2, 77),
  };
  return rules;
}

void ValidateIpoptOptions(const nlohmann::json& options, const std::string& pointer) {
  if (!options.is_object()) throw InputError(pointer, "must be an object of Ipopt options");
  const std::vector<IpoptOptionRule>& rules = IpoptOptionRules();
  for (const auto& item : options.items()) {
    // Named copies: a lambda may not capture a structured binding before C++20's P1091 (clang 14).
    const std::string& name = item.key();
    const nlohmann::json& value = item.value();
    const std::string at = pointer + "/" + EscapePointerToken(name);
    const auto rule = std::find_if(rules.begin(), rules.end(), [&](const IpoptOptionRule& r) { return r.name == name; });
    if (rule != rules.end()) {
      CheckValue(*rule, value, at);
    } else if (SetByRlc().count(name)) {
      throw InputError(at, "is set by rlc; use the solver fields instead");
    } else {
      // The name is not echoed: it is the client's text, and the pointer already carries it.
      throw InputError(at, "is not an Ipopt option rlc accepts: only options that tune the algorithm, with a number "
                           "or one of its named values (none that names a file, changes output or takes free text; "
                           "README, solver.ipopt, says where the list is)");
    }
  }
}

nlohmann::json IpoptOptionsSchema() {
  nlohmann::json properties = nlohmann::json::object();
  for (const IpoptOptionRule& rule : IpoptOptionRules()) {
    nlohmann::json p;
    if (rule.type == Type::kString) {
      p = {{"type", "string"}, {"enum", rule.values}};
    } else {
      // The OpenAPI 3.0 dialect of the problem's schema: exclusive bounds are flags.
      p = {{"type", rule.type == Type::kInteger ? "integer" : "number"}, {"minimum", rule.lower}, {"maximum", rule.upper}};
      if (rule.lower_open) p["exclusiveMinimum"] = true;
      if (rule.upper_open) p["exclusiveMaximum"] = true;
      if (!rule.integers.empty()) p["enum"] = rule.integers;
    }
    properties[rule.name] = std::move(p);
  }
  return {{"type", "object"},
          {"description", "further Ipopt options by name, for experts: only these, which tune the algorithm"},
          {"properties", properties},
          {"additionalProperties", false}};
}

}  // namespace rlc

#include "solver/result.h"

#include "common/input_error.h"
#include "common/json_reader.h"
#include "solver/periodic_lqr.h"
#include "solver/reference_law.h"

namespace rlc {
namespace {

std::vector<double> Vec(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

nlohmann::json Mat(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) rows.push_back(Vec(m.row(i).transpose()));
  return rows;
}

std::vector<double> Diagonal(const Eigen::MatrixXd& m) { return Vec(m.diagonal()); }

// `parent[key]`, which must exist; `pointer` is the parent's.
const nlohmann::json& Field(const nlohmann::json& parent, const std::string& key, const std::string& pointer) {
  if (!parent.is_object()) throw InputError(pointer, "must be an object (got " + JsonTypeName(parent) + ")");
  const auto it = parent.find(key);
  if (it == parent.end()) throw InputError(pointer + "/" + key, "is required");
  return *it;
}

const nlohmann::json& ArrayOfSize(const nlohmann::json& value, int size, const std::string& pointer) {
  if (!value.is_array()) throw InputError(pointer, "must be an array (got " + JsonTypeName(value) + ")");
  if (static_cast<int>(value.size()) != size) {
    throw InputError(pointer, "must have " + std::to_string(size) + " entries (got " + std::to_string(value.size()) + ")");
  }
  return value;
}

Eigen::VectorXd Vector(const nlohmann::json& value, int size, const std::string& pointer) {
  const std::vector<double> v = RequireNumberArray(value, pointer, size);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), size);
}

// A knot index in [lo, hi].
int Knot(const nlohmann::json& value, int lo, int hi, const std::string& pointer) {
  const long long k = RequireInteger(value, pointer);
  if (k < lo || k > hi) {
    throw InputError(pointer, "must be a knot index in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                                  std::to_string(k) + ")");
  }
  return static_cast<int>(k);
}

// The echoed problem, with its errors' pointers under /problem. Its Ipopt options are left out:
// reading a result does not solve it, and a list of allowed options that has narrowed since (the
// orderings of mumps_pivot_order) must not make a stored result unreadable.
Problem ParseEchoedProblem(const nlohmann::json& problem) {
  try {
    if (problem.is_object() && problem.contains("solver") && problem.at("solver").is_object() &&
        problem.at("solver").contains("ipopt")) {
      nlohmann::json without = problem;
      without["solver"].erase("ipopt");
      return ParseProblem(without);
    }
    return ParseProblem(problem);
  } catch (const InputError& e) {
    throw InputError("/problem" + e.pointer(), e.detail());
  }
}

// Each sample: its terrain, weight, knots, impact states and costs (collocated, integrated, initial).
nlohmann::json SamplesJson(const Problem& problem, const SolveReport& report,
                           const std::optional<Verification>& verification) {
  const CycleLayout& layout = report.layout;
  const CycleIterate& it = report.solution;
  nlohmann::json samples = nlohmann::json::array();
  for (std::size_t n = 0; n < layout.samples.size(); ++n) {
    const CycleSample& s = layout.samples[n];
    nlohmann::json j = {{"value", problem.TerrainFromSi(s.value)},
                        {"value_si", s.value},
                        {"probability", s.probability},
                        {"nominal", s.nominal},
                        {"pre_impact_knot", s.pre_impact_knot},
                        {"pre_impact_state", Vec(it.x[s.pre_impact_knot])},
                        {"post_impact_state", Vec(it.post_impact[n])},
                        {"projected_knot", s.projected_knot},
                        {"cost", report.sample_costs[n]}};
    if (verification) {
      j["integrated_cost"] = verification->integrated_costs[n];
      j["integrated_guard_at_activation"] = verification->guards_at_activation[n];
    }
    if (n < report.initial_sample_costs.size()) j["initial_cost"] = report.initial_sample_costs[n];
    samples.push_back(j);
  }
  return samples;
}

nlohmann::json TapeJson(const Tape& tape) {
  nlohmann::json x = nlohmann::json::array(), u = nlohmann::json::array(), S = nlohmann::json::array();
  for (int k = 0; k < tape.size(); ++k) {
    x.push_back(Vec(tape.x[k]));
    u.push_back(Vec(tape.u[k]));
    S.push_back(Mat(tape.S[k]));
  }
  return {{"t", tape.t}, {"x", x}, {"u", u}, {"S", S}};
}

// The meshes solved, coarsest first, the problem's own last.
nlohmann::json MeshRefinementJson(const SolveReport& report) {
  nlohmann::json meshes = nlohmann::json::array();
  for (const MeshStage& stage : report.coarser_meshes) {
    meshes.push_back({{"knots", stage.knots}, {"iterations", stage.iterations}, {"seconds", stage.seconds},
                      {"status", stage.status}, {"objective", stage.objective}, {"succeeded", stage.success}});
  }
  meshes.push_back({{"knots", report.layout.knots}, {"iterations", report.ipopt.iterations}, {"seconds", report.ipopt.seconds},
                    {"status", report.ipopt.status_name}, {"objective", report.objective}, {"succeeded", report.success}});
  return meshes;
}

// The KKT matrix's inertia at the solution (SolveReport::second_order); null where not computed.
nlohmann::json SecondOrderJson(const SolveReport& report) {
  if (!report.second_order) return nullptr;
  const SecondOrderCheck& c = *report.second_order;
  return {{"negative_curvature_directions", c.NegativeCurvature()},
          {"most_negative_curvature", c.most_negative_curvature},
          {"null_pivots", c.null_pivots},
          {"negative_eigenvalues", c.negative_eigenvalues},
          {"constraint_rows", c.constraint_rows},
          {"variables", c.variables}};
}

// What Ipopt did: status, counts (iterations and seconds over every mesh), times, the largest
// violation and the multipliers (of the last mesh).
nlohmann::json SolverJson(const Problem& problem, const SolveReport& report) {
  return {{"status", report.ipopt.status_name},
          {"iterations", report.TotalIterations()},
          {"smallest_cost_to_go_eigenvalue", report.smallest_cost_to_go_eigenvalue},
          {"smallest_cost_to_go_eigenvalue_knot", report.smallest_cost_to_go_eigenvalue_knot},
          {"seconds", report.TotalSeconds()},
          {"evaluation_seconds", report.evaluation_seconds},
          {"evaluations", report.evaluations},
          {"hessian", Name(problem.solver.hessian)},
          {"hessian_seconds", report.hessian_seconds},
          {"hessian_evaluations", report.hessian_evaluations},
          {"hessian_nonzeros", report.num_hessian_entries},
          {"variables", report.num_variables},
          {"constraints", report.num_constraints},
          {"jacobian_nonzeros", report.num_jacobian_entries},
          {"largest_violation",
           {{"constraint", report.largest_violation.description},
            {"amount", report.largest_violation.amount},
            {"relative", report.largest_violation.relative}}},
          // For warm starts of a program of the same size; the perturbation says whether they are
          // used (IpoptOutcome::final_hessian_perturbation; null where unknown).
          {"final_hessian_perturbation", report.ipopt.final_hessian_perturbation
                                             ? nlohmann::json(*report.ipopt.final_hessian_perturbation)
                                             : nlohmann::json(nullptr)},
          {"second_order", SecondOrderJson(report)},
          {"multipliers",
           {{"constraints", Vec(report.ipopt.multipliers.constraints)},
            {"lower_bounds", Vec(report.ipopt.multipliers.lower_bounds)},
            {"upper_bounds", Vec(report.ipopt.multipliers.upper_bounds)}}},
          {"mesh_refinement", MeshRefinementJson(report)}};
}

}  // namespace

bool LooksLikeResult(const nlohmann::json& document) {
  return document.is_object() && document.contains("tape") && document.contains("problem");
}

nlohmann::json ResultJson(const Problem& problem, const SolveReport& report, const Tape& tape,
                          const std::optional<Verification>& verification) {
  const HybridModel& model = *problem.model;
  const CycleLayout& layout = report.layout;
  // A warm start embeds a whole previous result; echoing it would nest results without end, so
  // the echoed problem drops it and the result says where it started instead.
  nlohmann::json echoed = problem.source;
  nlohmann::json started_from = {{"type", Name(problem.initial_guess.type)}};
  if (problem.initial_guess.type == InitialGuessType::kResult && echoed.is_object()) {
    echoed.erase("initial_guess");
    started_from["objective_value"] = problem.initial_guess.result.value("objective_value", nlohmann::json(nullptr));
  }
  nlohmann::json parameters = nlohmann::json::object();
  for (const auto& [name, value] : model.parameters()) parameters[name] = value;
  nlohmann::json out = {
      {"status", report.success ? "solved" : "failed"},
      {"objective", Name(problem.objective)},
      {"objective_value", report.objective},
      {"initial_objective_value", report.initial_objective},
      {"problem", echoed},
      {"initial_guess", started_from},
      {"model",
       {{"name", model.name()},
        {"parameters", parameters},
        {"input_limits", {model.input_lower()[0], model.input_upper()[0]}},
        {"state_names", model.StateNames()},
        {"input_names", model.InputNames()}}},
      {"terrain",
       {{"parameter", model.Terrain().parameter},
        {"unit", problem.terrain_unit},
        {"nominal", problem.TerrainFromSi(problem.terrain_nominal)},
        {"distribution", Name(problem.terrain.type())},
        {"sample_rule", Name(problem.samples.rule)}}},
      {"lqr", {{"Q", Diagonal(problem.lqr.Q)}, {"R", Diagonal(problem.lqr.R)}, {"discount", problem.lqr.discount}}},
      {"tracking",
       {{"index", Name(problem.tracking_index)},
        {"Q", Diagonal(problem.tracking.Q)},
        {"R", Diagonal(problem.tracking.R)}}},
      {"tape", TapeJson(tape)},
      {"nominal",
       {{"post_impact_knot", layout.post_impact_knot()},
        {"pre_impact_knot", layout.pre_impact_knot()},
        {"clearance_start_knot", layout.clearance_start},
        {"activation_knot", layout.activation_knot},
        {"period", tape.t[layout.pre_impact_knot()] - tape.t[layout.post_impact_knot()]}}},
      {"samples", SamplesJson(problem, report, verification)},
      {"solver", SolverJson(problem, report)},
  };
  if (verification) {
    out["integrated_objective_value"] = verification->integrated_objective;
    out["verification"] = {{"closure_error", verification->closure_error},
                           {"closure_scaled", verification->closure_scaled},
                           {"riccati_sweep_difference", verification->riccati_sweep_difference},
                           {"riccati_sweeps", verification->riccati_sweeps},
                           {"integrated_expected_cost_to_go", verification->integrated_expected_cost},
                           {"integrated_worst_case_cost_to_go", verification->integrated_worst_cost},
                           {"integrated_period", verification->integrated_period},
                           {"feedback_correction", verification->feedback_correction}};
  } else {
    out["integrated_objective_value"] = nullptr;
  }
  // The family's reference laws (the SLIP's deadbeat law, the paper's Fig. 7) against the tape.
  for (const ReferenceLaw& law : ReferenceLaws()) {
    if (law.model != model.name()) continue;
    try {
      out[law.name] = law.compare(problem, tape);
    } catch (const std::runtime_error& e) {
      out[law.name] = {{"error", e.what()}};
    }
  }
  return out;
}

LoadedResult LoadResult(const nlohmann::json& result) {
  if (!LooksLikeResult(result)) throw InputError("", "is not a solve result (no \"tape\" and \"problem\")");
  // A result is read back from files and requests, so every field is checked like a problem's:
  // its type, its size and every knot index against the tape, before anything indexes with it.
  LoadedResult out{ParseEchoedProblem(result.at("problem")), {}, {}, {}, {}, {}};
  const HybridModel& model = *out.problem.model;
  const int nx = model.num_states(), nu = model.num_inputs();

  const nlohmann::json& tape = Field(result, "tape", "");
  out.tape.t = RequireNumberArray(Field(tape, "t", "/tape"), "/tape/t");
  const int size = static_cast<int>(out.tape.t.size());
  if (size < 3) throw InputError("/tape/t", "must hold at least 3 knots");
  const nlohmann::json& x = ArrayOfSize(Field(tape, "x", "/tape"), size, "/tape/x");
  const nlohmann::json& u = ArrayOfSize(Field(tape, "u", "/tape"), size, "/tape/u");
  const nlohmann::json& S = ArrayOfSize(Field(tape, "S", "/tape"), size, "/tape/S");
  for (int k = 0; k < size; ++k) {
    std::string at = "/";  // appended: GCC 12 warns (-Wrestrict, a false positive) on "/" + std::string
    at += std::to_string(k);
    if (k > 0 && !(out.tape.t[k] > out.tape.t[k - 1])) throw InputError("/tape/t" + at, "must be greater than the knot before");
    out.tape.x.push_back(Vector(x[k], nx, "/tape/x" + at));
    out.tape.u.push_back(Vector(u[k], nu, "/tape/u" + at));
    const nlohmann::json& rows = ArrayOfSize(S[k], nx, "/tape/S" + at);
    Eigen::MatrixXd Sk(nx, nx);
    for (int i = 0; i < nx; ++i) Sk.row(i) = Vector(rows[i], nx, "/tape/S" + at + "/" + std::to_string(i)).transpose();
    out.tape.S.push_back(Sk);
  }
  out.layout.knots = size - 1;

  const nlohmann::json& nominal = Field(result, "nominal", "");
  out.tape.post_impact_knot = Knot(Field(nominal, "post_impact_knot", "/nominal"), 0, size - 2, "/nominal/post_impact_knot");
  out.tape.pre_impact_knot = Knot(Field(nominal, "pre_impact_knot", "/nominal"), out.tape.post_impact_knot + 1, size - 1,
                                  "/nominal/pre_impact_knot");
  out.layout.clearance_start =
      nominal.contains("clearance_start_knot") ? Knot(nominal["clearance_start_knot"], 0, size - 1, "/nominal/clearance_start_knot") : 0;
  out.layout.activation_knot =
      nominal.contains("activation_knot") ? Knot(nominal["activation_knot"], -1, size - 1, "/nominal/activation_knot") : -1;

  const nlohmann::json& samples = Field(result, "samples", "");
  if (!samples.is_array() || samples.empty()) throw InputError("/samples", "must be a non-empty array of samples");
  int nominals = 0;
  for (std::size_t n = 0; n < samples.size(); ++n) {
    const std::string at = "/samples/" + std::to_string(n);
    const nlohmann::json& s = samples[n];
    CycleSample c;
    c.value = RequireFiniteNumber(Field(s, "value_si", at), at + "/value_si");
    RequireFiniteNumber(Field(s, "value", at), at + "/value");
    c.probability = RequireFiniteNumber(Field(s, "probability", at), at + "/probability");
    const nlohmann::json& is_nominal = Field(s, "nominal", at);
    if (!is_nominal.is_boolean()) throw InputError(at + "/nominal", "must be true or false");
    c.nominal = is_nominal.get<bool>();
    c.pre_impact_knot = Knot(Field(s, "pre_impact_knot", at), 1, size - 1, at + "/pre_impact_knot");
    c.projected_knot = Knot(Field(s, "projected_knot", at), 0, size - 2, at + "/projected_knot");
    Vector(Field(s, "pre_impact_state", at), nx, at + "/pre_impact_state");
    out.post_impact.push_back(Vector(Field(s, "post_impact_state", at), nx, at + "/post_impact_state"));
    if (c.nominal) {
      ++nominals;
      out.layout.nominal_sample = static_cast<int>(out.layout.samples.size());
      if (c.pre_impact_knot != out.tape.pre_impact_knot || c.projected_knot != out.tape.post_impact_knot) {
        throw InputError(at, "is the nominal sample but its knots are not /nominal's");
      }
    }
    out.layout.samples.push_back(c);
  }
  if (nominals != 1) throw InputError("/samples", "must hold exactly one nominal sample (got " + std::to_string(nominals) + ")");

  // The multipliers of the solve and its last step's perturbation, for a warm start of a program
  // of the same size (both optional).
  static const nlohmann::json kNoSolver = nlohmann::json::object();
  const nlohmann::json& solver = result.contains("solver") && result.at("solver").is_object() ? result.at("solver") : kNoSolver;
  if (solver.contains("multipliers")) {
    const std::string at = "/solver/multipliers";
    const nlohmann::json& m = solver.at("multipliers");
    const auto read = [&](const char* key) {
      const std::vector<double> v = RequireNumberArray(Field(m, key, at), at + "/" + key);
      return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
    };
    out.multipliers.constraints = read("constraints");
    out.multipliers.lower_bounds = read("lower_bounds");
    out.multipliers.upper_bounds = read("upper_bounds");
  }
  if (solver.contains("final_hessian_perturbation") && !solver.at("final_hessian_perturbation").is_null()) {
    const std::string at = "/solver/final_hessian_perturbation";
    const double delta = RequireFiniteNumber(solver.at("final_hessian_perturbation"), at);
    if (delta < 0.0) throw InputError(at, "must be 0 or more (Ipopt's delta_w), or null");
    out.final_hessian_perturbation = delta;
  }

  for (int k = 0; k < out.tape.size(); ++k) {
    out.tape.xdot.push_back(model.Flow(out.tape.x[k], out.tape.u[k]));
  }
  AttachRiccatiRates(model, out.problem.lqr.Q, out.problem.lqr.R, &out.tape);
  try {
    out.tape.ComputePhases(model);
  } catch (const std::runtime_error& e) {
    throw InputError("/tape/x", std::string("is not a gait: ") + e.what());
  }
  return out;
}

}  // namespace rlc

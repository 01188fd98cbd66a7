#include "solver/result.h"

#include "models/slip.h"
#include "solver/deadbeat.h"

#include "common/input_error.h"
#include "solver/periodic_lqr.h"

namespace rlc {
namespace {

std::vector<double> Vec(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

nlohmann::json Mat(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) rows.push_back(Vec(m.row(i).transpose()));
  return rows;
}

std::vector<double> Diagonal(const Eigen::MatrixXd& m) { return Vec(m.diagonal()); }

}  // namespace

bool LooksLikeResult(const nlohmann::json& document) {
  return document.is_object() && document.contains("tape") && document.contains("problem");
}

nlohmann::json ResultJson(const Problem& problem, const SolveReport& report, const Tape& tape,
                          const std::optional<Verification>& verification) {
  const HybridModel& model = *problem.model;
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
    if (verification) j["integrated_cost"] = verification->integrated_costs[n];
    if (n < report.initial_sample_costs.size()) j["initial_cost"] = report.initial_sample_costs[n];
    samples.push_back(j);
  }
  nlohmann::json x = nlohmann::json::array(), u = nlohmann::json::array(), S = nlohmann::json::array();
  for (int k = 0; k < tape.size(); ++k) {
    x.push_back(Vec(tape.x[k]));
    u.push_back(Vec(tape.u[k]));
    S.push_back(Mat(tape.S[k]));
  }
  // A warm start embeds a whole previous result; echoing it would nest results without end, so
  // the echoed problem drops it and the result says where it started instead.
  nlohmann::json echoed = problem.source;
  nlohmann::json started_from = {{"type", problem.initial_guess.type}};
  if (problem.initial_guess.type == "result" && echoed.is_object()) {
    echoed.erase("initial_guess");
    started_from["objective_value"] = problem.initial_guess.result.value("objective_value", nlohmann::json(nullptr));
  }
  nlohmann::json parameters = nlohmann::json::object();
  for (const auto& [name, value] : model.parameters()) parameters[name] = value;
  nlohmann::json out = {
      {"status", report.success ? "solved" : "failed"},
      {"objective", ObjectiveName(problem.objective)},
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
        {"distribution", problem.terrain.TypeName()},
        {"sample_rule", problem.samples.rule}}},
      {"lqr", {{"Q", Diagonal(problem.lqr.Q)}, {"R", Diagonal(problem.lqr.R)}, {"discount", problem.lqr.discount}}},
      {"tracking",
       {{"index", TrackingIndexName(problem.tracking_index)},
        {"Q", Diagonal(problem.tracking.Q)},
        {"R", Diagonal(problem.tracking.R)}}},
      {"tape", {{"t", tape.t}, {"x", x}, {"u", u}, {"S", S}}},
      {"nominal",
       {{"post_impact_knot", layout.post_impact_knot()},
        {"pre_impact_knot", layout.pre_impact_knot()},
        {"clearance_start_knot", layout.clearance_start},
        {"activation_knot", layout.activation_knot},
        {"period", tape.t[layout.pre_impact_knot()] - tape.t[layout.post_impact_knot()]}}},
      {"samples", samples},
      {"solver",
       {{"status", report.ipopt.status_name},
        {"iterations", report.ipopt.iterations},
        {"seconds", report.ipopt.seconds},
        {"evaluation_seconds", report.evaluation_seconds},
        {"evaluations", report.evaluations},
        {"variables", report.num_variables},
        {"constraints", report.num_constraints},
        {"jacobian_nonzeros", report.num_jacobian_entries},
        {"largest_violation",
         {{"constraint", report.largest_violation.description},
          {"amount", report.largest_violation.amount},
          {"relative", report.largest_violation.relative}}},
        // For warm starts of a program of the same size.
        {"multipliers",
         {{"constraints", Vec(report.ipopt.multipliers.constraints)},
          {"lower_bounds", Vec(report.ipopt.multipliers.lower_bounds)},
          {"upper_bounds", Vec(report.ipopt.multipliers.upper_bounds)}}}}},
  };
  if (verification) {
    out["integrated_objective_value"] = verification->integrated_objective;
    out["verification"] = {{"closure_error", verification->closure_error},
                           {"riccati_sweep_difference", verification->riccati_sweep_difference},
                           {"riccati_sweeps", verification->riccati_sweeps},
                           {"integrated_expected_cost_to_go", verification->integrated_expected_cost},
                           {"integrated_worst_case_cost_to_go", verification->integrated_worst_cost},
                           {"integrated_period", verification->integrated_period}};
  } else {
    out["integrated_objective_value"] = nullptr;
  }
  // The SLIP's reference (the paper's Fig. 7): the law against the deadbeat law of its own apex.
  if (const auto* slip = dynamic_cast<const Slip*>(&model)) {
    try {
      out["deadbeat"] = DeadbeatComparisonJson(CompareWithDeadbeat(
          *slip, tape, problem.terrain_nominal, problem.terrain.low(), problem.terrain.high()));
    } catch (const std::runtime_error& e) {
      out["deadbeat"] = {{"error", e.what()}};
    }
  }
  return out;
}

LoadedResult LoadResult(const nlohmann::json& result) {
  if (!LooksLikeResult(result)) throw InputError("", "is not a solve result (no \"tape\" and \"problem\")");
  nlohmann::json problem_json = result.at("problem");
  LoadedResult out{ParseProblem(problem_json), {}, {}};
  const HybridModel& model = *out.problem.model;
  const int nx = model.num_states();
  try {
    const nlohmann::json& tape = result.at("tape");
    const int size = static_cast<int>(tape.at("t").size());
    if (size < 3) throw InputError("/tape/t", "must hold at least 3 knots");
    for (int k = 0; k < size; ++k) {
      out.tape.t.push_back(tape.at("t").at(k).get<double>());
      const auto x = tape.at("x").at(k).get<std::vector<double>>();
      const auto u = tape.at("u").at(k).get<std::vector<double>>();
      const auto S = tape.at("S").at(k).get<std::vector<std::vector<double>>>();
      if (static_cast<int>(x.size()) != nx || static_cast<int>(u.size()) != model.num_inputs() ||
          static_cast<int>(S.size()) != nx) {
        throw InputError("/tape", "knot " + std::to_string(k) + " has the wrong dimensions");
      }
      out.tape.x.push_back(Eigen::Map<const Eigen::VectorXd>(x.data(), nx));
      out.tape.u.push_back(Eigen::Map<const Eigen::VectorXd>(u.data(), u.size()));
      Eigen::MatrixXd Sm(nx, nx);
      for (int i = 0; i < nx; ++i) {
        if (static_cast<int>(S[i].size()) != nx) throw InputError("/tape/S", "is not square at knot " + std::to_string(k));
        for (int j = 0; j < nx; ++j) Sm(i, j) = S[i][j];
      }
      out.tape.S.push_back(Sm);
      if (k > 0 && !(out.tape.t[k] > out.tape.t[k - 1])) throw InputError("/tape/t", "must increase");
    }
    out.layout.knots = size - 1;
    out.tape.post_impact_knot = result.at("nominal").at("post_impact_knot").get<int>();
    out.tape.pre_impact_knot = result.at("nominal").at("pre_impact_knot").get<int>();
    if (out.tape.post_impact_knot < 0 || out.tape.pre_impact_knot >= size ||
        out.tape.post_impact_knot >= out.tape.pre_impact_knot) {
      throw InputError("/nominal", "has knot indices outside the tape");
    }
    for (const auto& s : result.at("samples")) {
      CycleSample c;
      c.value = s.at("value_si").get<double>();
      c.probability = s.at("probability").get<double>();
      c.nominal = s.at("nominal").get<bool>();
      c.pre_impact_knot = s.at("pre_impact_knot").get<int>();
      c.projected_knot = s.at("projected_knot").get<int>();
      if (c.nominal) out.layout.nominal_sample = static_cast<int>(out.layout.samples.size());
      out.layout.samples.push_back(c);
    }
    out.layout.clearance_start = result.at("nominal").value("clearance_start_knot", 0);
    out.layout.activation_knot = result.at("nominal").value("activation_knot", -1);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("", std::string("is not a well-formed result: ") + e.what());
  }
  for (int k = 0; k < out.tape.size(); ++k) {
    out.tape.xdot.push_back(model.Flow(out.tape.x[k], out.tape.u[k]));
  }
  AttachRiccatiRates(model, out.problem.lqr.Q, out.problem.lqr.R, &out.tape);
  out.tape.ComputePhases(model);
  return out;
}

}  // namespace rlc

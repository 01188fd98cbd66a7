#include "server/phase_data.h"

#include "solver/reference_law.h"
#include "solver/result.h"

namespace rlc {

nlohmann::json ModelFiguresJson(const HybridModel& model) {
  return {{"state_names", model.StateNames()},
          {"state_units", model.StateUnits()},
          {"input_names", model.InputNames()},
          {"input_units", model.InputUnits()},
          {"drawing", model.DrawingJson()},
          {"viewer", ViewerWithLaws(ViewerJson(model), model.name())}};
}

nlohmann::json PhaseData(const nlohmann::json& result, int points_per_interval) {
  const LoadedResult loaded = LoadResult(result);
  const Tape& tape = loaded.tape;
  const HybridModel& model = *loaded.problem.model;
  const std::vector<std::string> names = model.StateNames();
  const int nx = model.num_states();
  const int first_pre = loaded.layout.first_pre_impact_knot();

  std::vector<double> times;
  for (int k = 0; k + 1 < tape.size(); ++k) {
    for (int j = 0; j < points_per_interval; ++j) {
      times.push_back(tape.t[k] + (tape.t[k + 1] - tape.t[k]) * j / points_per_interval);
    }
  }
  times.push_back(tape.end());
  std::vector<Eigen::VectorXd> states;
  for (double t : times) states.push_back(tape.State(t));

  const nlohmann::json& samples = result.at("samples");
  nlohmann::json pairs = nlohmann::json::array();
  for (int i = 0; i < nx / 2; ++i) {
    const int j = i + nx / 2;
    nlohmann::json nominal = {{"x", nlohmann::json::array()}, {"y", nlohmann::json::array()}, {"t", nlohmann::json::array()}};
    nlohmann::json may_hit = {{"x", nlohmann::json::array()}, {"y", nlohmann::json::array()}};
    for (std::size_t k = 0; k < times.size(); ++k) {
      nominal["x"].push_back(states[k][i]);
      nominal["y"].push_back(states[k][j]);
      nominal["t"].push_back(times[k]);
      if (times[k] >= tape.t[first_pre] - 1e-12) {
        may_hit["x"].push_back(states[k][i]);
        may_hit["y"].push_back(states[k][j]);
      }
    }
    nlohmann::json pre = nlohmann::json::array(), post = nlohmann::json::array(), projected = nlohmann::json::array();
    for (const auto& s : samples) {
      const std::vector<double> xm = s.at("pre_impact_state").get<std::vector<double>>();
      const std::vector<double> xp = s.at("post_impact_state").get<std::vector<double>>();
      const Eigen::VectorXd& xk = tape.x[s.at("projected_knot").get<int>()];
      const double terrain = s.at("value").get<double>();
      pre.push_back({{"x", xm[i]}, {"y", xm[j]}, {"terrain", terrain}});
      post.push_back({{"x", xp[i]}, {"y", xp[j]}, {"terrain", terrain}});
      projected.push_back({{"x", xk[i]}, {"y", xk[j]}, {"terrain", terrain}});
    }
    pairs.push_back({{"name", names[i]},
                     {"x_label", names[i]},
                     {"y_label", names[j]},
                     {"nominal", nominal},
                     {"may_hit_ground", may_hit},
                     {"pre_impact", pre},
                     {"post_impact", post},
                     {"projected", projected}});
  }
  // The first input as `u` (what older viewers read), and every input with its name, unit and limits.
  const std::vector<std::string> input_names = model.InputNames(), input_units = model.InputUnits();
  nlohmann::json control = {{"t", tape.t}, {"u", nlohmann::json::array()}, {"inputs", nlohmann::json::array()}};
  for (const Eigen::VectorXd& u : tape.u) control["u"].push_back(u[0]);
  for (int i = 0; i < model.num_inputs(); ++i) {
    nlohmann::json values = nlohmann::json::array();
    for (const Eigen::VectorXd& u : tape.u) values.push_back(u[i]);
    control["inputs"].push_back({{"name", input_names[i]},
                                 {"unit", input_units[i]},
                                 {"limits", {model.input_lower()[i], model.input_upper()[i]}},
                                 {"values", values}});
  }
  nlohmann::json out = {{"model", model.name()},
                        {"terrain_unit", loaded.problem.terrain_unit},
                        {"pairs", pairs},
                        {"control", control},
                        {"nominal_cycle", {{"start", tape.t[tape.post_impact_knot]}, {"end", tape.t[tape.pre_impact_knot]}}}};
  out.update(ModelFiguresJson(model));
  return out;
}

}  // namespace rlc

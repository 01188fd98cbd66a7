#include "solver/problem.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <numbers>

#include "common/json_reader.h"
#include "models/registry.h"

namespace rlc {
namespace {

double UnitScale(const std::string& unit) { return unit == "deg" ? std::numbers::pi / 180.0 : 1.0; }

LqrWeights ParseWeights(JsonObjectReader& reader, const HybridModel& model) {
  LqrWeights w;
  const std::vector<double> q = reader.NumberArray("Q", model.num_states());
  const std::vector<double> r = reader.NumberArray("R", model.num_inputs());
  for (std::size_t i = 0; i < q.size(); ++i) {
    RequireAtLeast(q[i], 0.0, reader.PointerTo("Q") + "/" + std::to_string(i));
    RequireAtMost(q[i], 1e8, reader.PointerTo("Q") + "/" + std::to_string(i));
  }
  for (std::size_t i = 0; i < r.size(); ++i) {
    RequireAbove(r[i], 0.0, reader.PointerTo("R") + "/" + std::to_string(i));
    // The Riccati equation divides by R: a tinier one overflows to infinity in the worker.
    RequireAtLeast(r[i], 1e-8, reader.PointerTo("R") + "/" + std::to_string(i));
    RequireAtMost(r[i], 1e8, reader.PointerTo("R") + "/" + std::to_string(i));
  }
  w.Q = Eigen::Map<const Eigen::VectorXd>(q.data(), q.size()).asDiagonal();
  w.R = Eigen::Map<const Eigen::VectorXd>(r.data(), r.size()).asDiagonal();
  w.discount = reader.Number("discount", 1.0);
  RequireAbove(w.discount, 0.0, reader.PointerTo("discount"));
  RequireAtMost(w.discount, 1.0, reader.PointerTo("discount"));
  return w;
}

TerrainDistribution ParseDistribution(const nlohmann::json& value, const std::string& pointer,
                                      double scale, const TerrainSpec& spec) {
  JsonObjectReader reader(value, pointer);
  const std::string type = reader.String("type");
  const auto in_range = [&](double si, const std::string& field) {
    if (si < spec.lower || si > spec.upper) {
      throw InputError(field, "must lie in the model's " + spec.parameter + " range [" +
                                  FormatNumber(spec.lower / scale) + ", " +
                                  FormatNumber(spec.upper / scale) + "]");
    }
  };
  TerrainDistribution out;
  if (type == "uniform" || type == "normal") {
    const double low = reader.Number("low") * scale;
    const double high = reader.Number("high") * scale;
    if (!(low < high)) {
      throw InputError(reader.PointerTo("low"), "must be < high (got " + FormatNumber(low / scale) +
                                                    " >= " + FormatNumber(high / scale) + ")");
    }
    in_range(low, reader.PointerTo("low"));
    in_range(high, reader.PointerTo("high"));
    if (type == "uniform") {
      out = TerrainDistribution::Uniform(low, high);
    } else {
      const double mean = reader.Number("mean") * scale;
      const double stddev = reader.Number("stddev") * scale;
      RequireAbove(stddev, 0.0, reader.PointerTo("stddev"));
      // Rejection sampling needs the truncation range to hold real probability mass.
      if (mean < low - 4 * stddev || mean > high + 4 * stddev) {
        throw InputError(reader.PointerTo("mean"),
                         "must lie within 4 stddev of [low, high] (the truncated range would hold "
                         "almost no probability)");
      }
      out = TerrainDistribution::Normal(mean, stddev, low, high);
    }
  } else if (type == "discrete") {
    std::vector<double> values = reader.NumberArray("values");
    const std::string values_pointer = reader.PointerTo("values");
    if (values.size() > 64) throw InputError(values_pointer, "must have at most 64 entries");
    for (std::size_t i = 0; i < values.size(); ++i) {
      values[i] *= scale;
      in_range(values[i], values_pointer + "/" + std::to_string(i));
    }
    std::vector<double> probabilities(values.size(), 1.0 / values.size());
    if (reader.Has("probabilities")) {
      probabilities = reader.NumberArray("probabilities", static_cast<int>(values.size()));
      double total = 0.0;
      for (std::size_t i = 0; i < probabilities.size(); ++i) {
        RequireAtLeast(probabilities[i], 0.0, reader.PointerTo("probabilities") + "/" + std::to_string(i));
        total += probabilities[i];
      }
      if (std::fabs(total - 1.0) > 1e-6) {
        throw InputError(reader.PointerTo("probabilities"),
                         "must sum to 1 (got " + FormatNumber(total) + ")");
      }
    }
    out = TerrainDistribution::Discrete(values, probabilities);
  } else {
    throw InputError(reader.PointerTo("type"),
                     "must be one of uniform, discrete, normal (got \"" + type + "\")");
  }
  reader.Finish();
  return out;
}

}  // namespace

std::string ObjectiveName(Objective objective) {
  switch (objective) {
    case Objective::kExpectedCostToGo: return "expected_cost_to_go";
    case Objective::kEffort: return "effort";
    case Objective::kWorstCaseCostToGo: return "worst_case_cost_to_go";
  }
  return "expected_cost_to_go";
}

std::string TrackingIndexName(TrackingIndex index) {
  return index == TrackingIndex::kTime ? "time" : "phase";
}

TrackingIndex ParseTrackingIndex(const std::string& name, const std::string& pointer) {
  if (name == "time") return TrackingIndex::kTime;
  if (name == "phase") return TrackingIndex::kPhase;
  throw InputError(pointer, "must be \"time\" or \"phase\" (got \"" + name + "\")");
}

double Problem::TerrainToSi(double value) const { return value * UnitScale(terrain_unit); }
double Problem::TerrainFromSi(double value) const { return value / UnitScale(terrain_unit); }

Problem ParseProblem(const nlohmann::json& document) {
  Problem problem;
  problem.source = document;
  JsonObjectReader root(document, "");
  problem.model = MakeModel(root.RequiredChild("model"), "/model");
  const HybridModel& model = *problem.model;
  const TerrainSpec spec = model.Terrain();

  {
    JsonObjectReader terrain(root.RequiredChild("terrain"), "/terrain");
    const std::string parameter = terrain.String("parameter", spec.parameter);
    if (parameter != spec.parameter) {
      throw InputError(terrain.PointerTo("parameter"), "must be \"" + spec.parameter + "\" for " +
                                                           model.name() + " (got \"" + parameter + "\")");
    }
    problem.terrain_unit = terrain.String("unit", spec.si_unit);
    if (std::find(spec.units.begin(), spec.units.end(), problem.terrain_unit) == spec.units.end()) {
      std::string known;
      for (const auto& u : spec.units) known += (known.empty() ? "" : ", ") + u;
      throw InputError(terrain.PointerTo("unit"), "must be one of " + known + " (got \"" + problem.terrain_unit + "\")");
    }
    const double scale = UnitScale(problem.terrain_unit);
    problem.terrain = ParseDistribution(terrain.RequiredChild("distribution"),
                                        terrain.PointerTo("distribution"), scale, spec);
    if (const nlohmann::json* samples_json = terrain.Child("samples")) {
      JsonObjectReader samples(*samples_json, terrain.PointerTo("samples"));
      const long long count = samples.Integer("count", problem.samples.count, 1, kMaxSamples);
      problem.samples.count = static_cast<int>(count);
      problem.samples.rule = samples.String("rule", problem.samples.rule);
      if (problem.samples.rule != "equally_spaced" && problem.samples.rule != "gauss_legendre") {
        throw InputError(samples.PointerTo("rule"), "must be \"equally_spaced\" or \"gauss_legendre\" (got \"" +
                                                        problem.samples.rule + "\")");
      }
      samples.Finish();
    }
    problem.terrain_nominal = terrain.Number("nominal") * scale;
    if (problem.terrain_nominal < problem.terrain.low() - 1e-12 ||
        problem.terrain_nominal > problem.terrain.high() + 1e-12) {
      throw InputError(terrain.PointerTo("nominal"),
                       "must lie in the distribution's range [" +
                           FormatNumber(problem.terrain.low() / scale) + ", " +
                           FormatNumber(problem.terrain.high() / scale) + "] (got " +
                           FormatNumber(problem.terrain_nominal / scale) + ")");
    }
    terrain.Finish();
  }
  {
    JsonObjectReader lqr(root.RequiredChild("lqr"), "/lqr");
    problem.lqr = ParseWeights(lqr, model);
    lqr.Finish();
  }
  problem.tracking = problem.lqr;
  if (const nlohmann::json* tracking_json = root.Child("tracking")) {
    JsonObjectReader tracking(*tracking_json, "/tracking");
    problem.tracking_index = ParseTrackingIndex(tracking.String("index", "time"), tracking.PointerTo("index"));
    if (tracking.Has("Q") || tracking.Has("R")) problem.tracking = ParseWeights(tracking, model);
    tracking.Finish();
  }
  if (root.Has("objective")) {
    const std::string name = root.String("objective");
    if (name == "expected_cost_to_go") {
      problem.objective = Objective::kExpectedCostToGo;
    } else if (name == "effort") {
      problem.objective = Objective::kEffort;
    } else if (name == "worst_case_cost_to_go") {
      problem.objective = Objective::kWorstCaseCostToGo;
    } else {
      throw InputError("/objective", "must be one of expected_cost_to_go, effort, worst_case_cost_to_go (got \"" + name + "\")");
    }
  }
  if (const nlohmann::json* value = root.Child("transcription")) {
    JsonObjectReader t(*value, "/transcription");
    TranscriptionOptions& o = problem.transcription;
    const long long knots = t.Integer("knots", o.knots, 4, kMaxKnots);
    o.knots = static_cast<int>(knots);
    o.clearance = t.Bool("clearance", o.clearance);
    o.clearance_margin = t.Number("clearance_margin", o.clearance_margin);
    RequireAtLeast(o.clearance_margin, 0.0, t.PointerTo("clearance_margin"));
    RequireAtMost(o.clearance_margin, 1.0, t.PointerTo("clearance_margin"));
    o.max_duration_ratio = t.Number("max_duration_ratio", o.max_duration_ratio);
    RequireAtLeast(o.max_duration_ratio, 1.0, t.PointerTo("max_duration_ratio"));
    RequireAtMost(o.max_duration_ratio, 1e3, t.PointerTo("max_duration_ratio"));
    o.min_duration = t.Number("min_duration", o.min_duration);
    RequireAbove(o.min_duration, 0.0, t.PointerTo("min_duration"));
    o.max_duration = t.Number("max_duration", o.max_duration);
    RequireAbove(o.max_duration, o.min_duration, t.PointerTo("max_duration"));
    RequireAtMost(o.max_duration, 10.0, t.PointerTo("max_duration"));
    o.durations = t.String("durations", o.durations);
    if (o.durations != "free" && o.durations != "uniform_body") {
      throw InputError(t.PointerTo("durations"), "must be \"free\" or \"uniform_body\" (got \"" + o.durations + "\")");
    }
    o.min_phase_advance = t.Number("min_phase_advance", o.min_phase_advance);
    RequireAtLeast(o.min_phase_advance, 0.0, t.PointerTo("min_phase_advance"));
    o.input_headroom = t.Number("input_headroom", o.input_headroom);
    RequireAtLeast(o.input_headroom, 0.0, t.PointerTo("input_headroom"));
    RequireBelow(o.input_headroom, 1.0, t.PointerTo("input_headroom"));
    if (const nlohmann::json* pinned = t.Child("pinned_states")) {
      const std::string pointer = t.PointerTo("pinned_states");
      if (!pinned->is_array()) throw InputError(pointer, "must be an array of state names (got " + JsonTypeName(*pinned) + ")");
      const std::vector<std::string> names = model.StateNames();
      for (std::size_t i = 0; i < pinned->size(); ++i) {
        const nlohmann::json& item = (*pinned)[i];
        const std::string item_pointer = pointer + "/" + std::to_string(i);
        const auto it = item.is_string() ? std::find(names.begin(), names.end(), item.get<std::string>()) : names.end();
        if (it == names.end()) {
          std::string known;
          for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
          throw InputError(item_pointer, "must name a state of " + model.name() + " (" + known + ")");
        }
        const int index = static_cast<int>(it - names.begin());
        if (std::find(o.pinned_states.begin(), o.pinned_states.end(), index) != o.pinned_states.end()) {
          throw InputError(item_pointer, "names \"" + *it + "\" twice");
        }
        o.pinned_states.push_back(index);
      }
    }
    t.Finish();
  }
  if (const nlohmann::json* value = root.Child("solver")) {
    JsonObjectReader s(*value, "/solver");
    SolverSettings& o = problem.solver;
    const long long iterations = s.Integer("max_iterations", o.max_iterations, 1, 100000);
    o.max_iterations = static_cast<int>(iterations);
    o.tolerance = s.Number("tolerance", o.tolerance);
    RequireAbove(o.tolerance, 0.0, s.PointerTo("tolerance"));
    // Below this no double-precision iterate can satisfy it: Ipopt would only run out of time.
    RequireAtLeast(o.tolerance, 1e-12, s.PointerTo("tolerance"));
    RequireAtMost(o.tolerance, 1.0, s.PointerTo("tolerance"));
    o.max_cpu_seconds = s.Number("max_cpu_seconds", o.max_cpu_seconds);
    RequireAbove(o.max_cpu_seconds, 0.0, s.PointerTo("max_cpu_seconds"));
    RequireAtMost(o.max_cpu_seconds, 86400.0, s.PointerTo("max_cpu_seconds"));
    if (const nlohmann::json* ipopt = s.Child("ipopt")) {
      if (!ipopt->is_object()) throw InputError(s.PointerTo("ipopt"), "must be an object of Ipopt options");
      for (const auto& [name, option] : ipopt->items()) {
        const std::string pointer = s.PointerTo("ipopt") + "/" + EscapePointerToken(name);
        if (!(option.is_string() || option.is_number()) || (option.is_number() && !std::isfinite(option.get<double>()))) {
          throw InputError(pointer, "must be a string or a finite number");
        }
        static const std::set<std::string> reserved = {"max_iter", "tol", "max_cpu_time", "print_level",
                                                       "hessian_approximation", "linear_solver", "sb"};
        if (reserved.count(name)) throw InputError(pointer, "is set by rlc; use the solver fields instead");
        // Ipopt would write (output_file) or read (option_file_name) a file the client names,
        // on the server. The log and progress routes carry Ipopt's output instead.
        if (name == "output_file" || name == "option_file_name" || name == "file_print_level" ||
            name == "file_append") {
          throw InputError(pointer, "names a file on the server, which is not allowed; the job's log has Ipopt's output");
        }
      }
      o.ipopt = *ipopt;
    }
    s.Finish();
  }
  if (const nlohmann::json* value = root.Child("initial_guess")) {
    JsonObjectReader g(*value, "/initial_guess");
    problem.initial_guess.type = g.String("type", "passive");
    if (problem.initial_guess.type == "result") {
      const nlohmann::json& result = g.RequiredChild("result");
      if (!result.is_object()) throw InputError(g.PointerTo("result"), "must be a result object");
      problem.initial_guess.result = result;
    } else if (problem.initial_guess.type != "passive") {
      throw InputError(g.PointerTo("type"), "must be \"passive\" or \"result\" (got \"" + problem.initial_guess.type + "\")");
    }
    g.Finish();
  }
  // An optional name the user gives a solve, echoed in its result and shown in lists.
  constexpr std::size_t kMaxLabelBytes = 200;  // static/js/validate.js MAX_LABEL_BYTES
  if (root.Has("label")) {
    const std::string label = root.String("label");
    if (label.size() > kMaxLabelBytes) {
      throw InputError("/label", "must be at most " + std::to_string(kMaxLabelBytes) + " bytes (got " +
                                     std::to_string(label.size()) + ")");
    }
  }
  root.Finish();
  return problem;
}

}  // namespace rlc

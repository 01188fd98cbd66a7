#include "solver/problem.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "common/json_reader.h"
#include "models/registry.h"
#include "solver/cycle_layout.h"
#include "solver/ipopt_options.h"

namespace rlc {

// The optional "label" of a problem (the schema's maxLength, which the viewer's form reads).
constexpr int kMaxLabelCharacters = 200;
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
  w.discount = reader.Number("discount", w.discount);
  RequireAbove(w.discount, 0.0, reader.PointerTo("discount"));
  RequireAtMost(w.discount, 1.0, reader.PointerTo("discount"));
  return w;
}

TerrainDistribution ParseDistribution(const nlohmann::json& value, const std::string& pointer,
                                      double scale, const TerrainSpec& spec) {
  using Type = TerrainDistribution::Type;
  JsonObjectReader reader(value, pointer);
  const Type type = ParseName<Type>(reader.String("type"), reader.PointerTo("type"));
  const auto in_range = [&](double si, const std::string& field) {
    if (si < spec.lower || si > spec.upper) {
      throw InputError(field, "must lie in the model's " + spec.parameter + " range [" +
                                  FormatNumber(spec.lower / scale) + ", " +
                                  FormatNumber(spec.upper / scale) + "]");
    }
  };
  TerrainDistribution out;
  if (type == Type::kUniform || type == Type::kNormal) {
    const double low = reader.Number("low") * scale;
    const double high = reader.Number("high") * scale;
    if (!(low < high)) {
      throw InputError(reader.PointerTo("low"), "must be < high (got " + FormatNumber(low / scale) +
                                                    " >= " + FormatNumber(high / scale) + ")");
    }
    in_range(low, reader.PointerTo("low"));
    in_range(high, reader.PointerTo("high"));
    if (type == Type::kUniform) {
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
  } else {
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
  }
  reader.Finish();
  return out;
}

// terrain: the parameter and unit (the model's), the distribution, the samples and the nominal.
void ParseTerrain(const nlohmann::json& value, const HybridModel& model, Problem* out) {
  Problem& problem = *out;
  const TerrainSpec spec = model.Terrain();
  JsonObjectReader terrain(value, "/terrain");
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
    problem.samples.rule =
        ParseName<SampleRule>(samples.String("rule", Name(problem.samples.rule)), samples.PointerTo("rule"));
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

void ParseTracking(const nlohmann::json& value, const HybridModel& model, Problem* out) {
  Problem& problem = *out;
  JsonObjectReader tracking(value, "/tracking");
  problem.tracking_index = ParseName<TrackingIndex>(tracking.String("index", Name(problem.tracking_index)), tracking.PointerTo("index"));
  if (tracking.Has("Q") || tracking.Has("R")) problem.tracking = ParseWeights(tracking, model);
  problem.impact_feedback = tracking.Bool("impact_feedback", problem.impact_feedback);
  tracking.Finish();
}

// transcription.mesh_refinement (at `pointer`): increasing knot counts, each at least 4 and below
// the problem's `knots`.
std::vector<int> ParseMeshRefinement(const nlohmann::json& meshes, const std::string& pointer, int knots) {
  if (!meshes.is_array()) throw InputError(pointer, "must be an array of knot counts (got " + JsonTypeName(meshes) + ")");
  std::vector<int> out;
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    const std::string item_pointer = pointer + "/" + std::to_string(i);
    const long long n = RequireInteger(meshes[i], item_pointer);
    if (i >= kMaxCoarserMeshes) {
      throw InputError(item_pointer, "is one mesh too many: at most " + std::to_string(kMaxCoarserMeshes) + " coarser meshes");
    }
    const long long lowest = out.empty() ? 4 : out.back() + 1;
    if (n < lowest || n >= knots) {
      throw InputError(item_pointer, "must be an integer in [" + std::to_string(lowest) + ", " + std::to_string(knots - 1) +
                                         "]: the meshes increase, and each is coarser than /transcription/knots (got " +
                                         std::to_string(n) + ")");
    }
    out.push_back(static_cast<int>(n));
  }
  return out;
}

// The states named by transcription.pinned_states (at `pointer`), as indices.
std::vector<int> ParsePinnedStates(const nlohmann::json& pinned, const std::string& pointer, const HybridModel& model) {
  if (!pinned.is_array()) throw InputError(pointer, "must be an array of state names (got " + JsonTypeName(pinned) + ")");
  const std::vector<std::string> names = model.StateNames();
  std::vector<int> out;
  for (std::size_t i = 0; i < pinned.size(); ++i) {
    const nlohmann::json& item = pinned[i];
    const std::string item_pointer = pointer + "/" + std::to_string(i);
    const auto it = item.is_string() ? std::find(names.begin(), names.end(), item.get<std::string>()) : names.end();
    if (it == names.end()) {
      std::string known;
      for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
      throw InputError(item_pointer, "must name a state of " + model.name() + " (" + known + ")");
    }
    const int index = static_cast<int>(it - names.begin());
    if (std::find(out.begin(), out.end(), index) != out.end()) throw InputError(item_pointer, "names \"" + *it + "\" twice");
    out.push_back(index);
  }
  return out;
}

void ParseTranscription(const nlohmann::json& value, const HybridModel& model, TranscriptionOptions* out) {
  TranscriptionOptions& o = *out;
  JsonObjectReader t(value, "/transcription");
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
  o.durations = ParseName<Durations>(t.String("durations", Name(o.durations)), t.PointerTo("durations"));
  o.min_phase_advance = t.Number("min_phase_advance", o.min_phase_advance);
  RequireAtLeast(o.min_phase_advance, 0.0, t.PointerTo("min_phase_advance"));
  o.input_headroom = t.Number("input_headroom", o.input_headroom);
  RequireAtLeast(o.input_headroom, 0.0, t.PointerTo("input_headroom"));
  RequireBelow(o.input_headroom, 1.0, t.PointerTo("input_headroom"));
  if (const nlohmann::json* pinned = t.Child("pinned_states")) {
    o.pinned_states = ParsePinnedStates(*pinned, t.PointerTo("pinned_states"), model);
  }
  if (const nlohmann::json* meshes = t.Child("mesh_refinement")) {
    o.mesh_refinement = ParseMeshRefinement(*meshes, t.PointerTo("mesh_refinement"), o.knots);
  }
  t.Finish();
}

void ParseSolver(const nlohmann::json& value, SolverSettings* out) {
  SolverSettings& o = *out;
  JsonObjectReader s(value, "/solver");
  o.hessian = ParseName<Hessian>(s.String("hessian", Name(o.hessian)), s.PointerTo("hessian"));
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
    ValidateIpoptOptions(*ipopt, s.PointerTo("ipopt"));  // an allow-list: clients send these
    o.ipopt = *ipopt;
  }
  s.Finish();
}

// initial_guess.pre_impact_posture: a value for every coordinate (the state's first half), by name.
Eigen::VectorXd ParsePosture(JsonObjectReader& g, const HybridModel& model) {
  const std::vector<std::string> names = model.StateNames();
  const int n = model.num_states() / 2;
  const nlohmann::json& posture = g.RequiredChild("pre_impact_posture");
  const std::string at = g.PointerTo("pre_impact_posture");
  if (!posture.is_object()) throw InputError(at, "must be an object {coordinate: value} of the posture at the impact");
  Eigen::VectorXd out = Eigen::VectorXd::Zero(n);
  std::set<std::string> given;
  for (const auto& [name, v] : posture.items()) {
    const std::string item = at + "/" + EscapePointerToken(name);
    const auto it = std::find(names.begin(), names.begin() + n, name);
    if (it == names.begin() + n) {
      std::string known;
      for (int i = 0; i < n; ++i) known += (known.empty() ? "" : ", ") + names[i];
      throw InputError(item, "names no coordinate of the model (" + known + ")");
    }
    out[it - names.begin()] = RequireFiniteNumber(v, item);
    given.insert(name);
  }
  for (int i = 0; i < n; ++i) {
    if (!given.count(names[i])) throw InputError(at, "must give coordinate \"" + names[i] + "\"");
  }
  return out;
}

void ParseInitialGuess(const nlohmann::json& value, const HybridModel& model, InitialGuessSettings* out) {
  InitialGuessSettings& guess = *out;
  JsonObjectReader g(value, "/initial_guess");
  guess.type = ParseName<InitialGuessType>(g.String("type", Name(guess.type)), g.PointerTo("type"));
  if (guess.type == InitialGuessType::kResult) {
    const nlohmann::json& result = g.RequiredChild("result");
    if (!result.is_object()) throw InputError(g.PointerTo("result"), "must be a result object");
    guess.result = result;
  } else if (guess.type == InitialGuessType::kNominalGait) {
    guess.nominal.pre_impact_posture = ParsePosture(g, model);
    guess.nominal.step_duration = g.Number("step_duration");
    RequireAbove(guess.nominal.step_duration, 0.0, g.PointerTo("step_duration"));
    RequireAtMost(guess.nominal.step_duration, 10.0, g.PointerTo("step_duration"));
    guess.nominal.knots = static_cast<int>(g.Integer("knots", guess.nominal.knots, 6, kMaxKnots));
    guess.nominal.max_iterations = static_cast<int>(g.Integer("max_iterations", guess.nominal.max_iterations, 1, 100000));
    guess.nominal.clearance_from_lift_off = g.Bool("clearance_from_lift_off", guess.nominal.clearance_from_lift_off);
  }
  g.Finish();
}

// An optional name the user gives a solve, echoed in its result and shown in lists.
void CheckLabel(const std::string& label) {
  // Characters as JSON Schema's maxLength counts them: code points (UTF-8 lead bytes).
  const auto characters = std::count_if(label.begin(), label.end(), [](char c) { return (c & 0xC0) != 0x80; });
  if (characters > kMaxLabelCharacters) {
    throw InputError("/label", "must be at most " + std::to_string(kMaxLabelCharacters) + " characters (got " +
                                   std::to_string(characters) + ")");
  }
}

}  // namespace

TrackingIndex ParseTrackingIndex(const std::string& name, const std::string& pointer) {
  return ParseName<TrackingIndex>(name, pointer);
}

double Problem::TerrainToSi(double value) const { return value * UnitScale(terrain_unit); }
double Problem::TerrainFromSi(double value) const { return value / UnitScale(terrain_unit); }

Problem ParseProblem(const nlohmann::json& document) {
  Problem problem;
  problem.source = document;
  JsonObjectReader root(document, "");
  problem.model = MakeModel(root.RequiredChild("model"), "/model");
  const HybridModel& model = *problem.model;
  ParseTerrain(root.RequiredChild("terrain"), model, &problem);
  {
    JsonObjectReader lqr(root.RequiredChild("lqr"), "/lqr");
    problem.lqr = ParseWeights(lqr, model);
    lqr.Finish();
  }
  problem.tracking = problem.lqr;
  if (const nlohmann::json* value = root.Child("tracking")) ParseTracking(*value, model, &problem);
  problem.objective = ParseName<Objective>(root.String("objective", Name(problem.objective)), "/objective");
  if (const nlohmann::json* value = root.Child("transcription")) ParseTranscription(*value, model, &problem.transcription);
  if (const nlohmann::json* value = root.Child("solver")) ParseSolver(*value, &problem.solver);
  if (const nlohmann::json* value = root.Child("initial_guess")) ParseInitialGuess(*value, model, &problem.initial_guess);
  if (root.Has("label")) CheckLabel(root.String("label"));
  root.Finish();
  // Each coarser mesh holds every sample's projection and impact on knots of their own, as the
  // problem's own mesh must (checked when it is laid out).
  const std::vector<int>& meshes = problem.transcription.mesh_refinement;
  const int K = static_cast<int>(MakeSamples(problem).size());
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    if (meshes[i] < 2 * K) {
      throw InputError("/transcription/mesh_refinement/" + std::to_string(i),
                       "must be at least " + std::to_string(2 * K) + " for " + std::to_string(K) + " samples (got " +
                           std::to_string(meshes[i]) + ")");
    }
  }
  return problem;
}

// The schema states what ParseProblem above checks field by field: types, enumerations, bounds,
// required and unknown fields. What relates two fields (low < high, the nominal in the range,
// probabilities summing to 1, max_duration > min_duration) only the parser checks. The model
// object and each model's sizes (Q and R lengths, terrain parameter and units, state names)
// come from the registry. tests/bad_problems.json keeps the two in step.
namespace {

using Schema = nlohmann::json;

Schema Number(const std::string& description) { return {{"type", "number"}, {"description", description}}; }

Schema Bounded(Schema schema, std::optional<double> minimum, bool exclusive_minimum, std::optional<double> maximum,
               bool exclusive_maximum) {
  if (minimum) {
    schema["minimum"] = *minimum;
    if (exclusive_minimum) schema["exclusiveMinimum"] = true;
  }
  if (maximum) {
    schema["maximum"] = *maximum;
    if (exclusive_maximum) schema["exclusiveMaximum"] = true;
  }
  return schema;
}

Schema Integer(long long minimum, long long maximum, long long default_value, const std::string& description) {
  return {{"type", "integer"}, {"minimum", minimum}, {"maximum", maximum}, {"default", default_value},
          {"description", description}};
}

Schema Enum(const std::vector<std::string>& values, const std::string& description) {
  return {{"type", "string"}, {"enum", values}, {"description", description}};
}

// Every name of E, with the parser's default (the default-constructed settings' value).
template <typename E>
Schema EnumOf(E default_value, const std::string& description) {
  Schema schema = Enum(Names<E>(), description);
  schema["default"] = Name(default_value);
  return schema;
}

Schema WithDefault(Schema schema, const nlohmann::json& default_value) {
  schema["default"] = default_value;
  return schema;
}

Schema Boolean(bool default_value, const std::string& description) {
  return {{"type", "boolean"}, {"default", default_value}, {"description", description}};
}

Schema Object(Schema properties, std::vector<std::string> required, const std::string& description) {
  Schema schema = {{"type", "object"}, {"additionalProperties", false}, {"properties", std::move(properties)},
                   {"description", description}};
  if (!required.empty()) schema["required"] = std::move(required);
  return schema;
}

Schema NumberArray(Schema item, const std::string& description) {
  return {{"type", "array"}, {"items", std::move(item)}, {"minItems", 1}, {"description", description}};
}

// Q and R (and the discount), as ParseWeights reads them.
Schema WeightProperties() {
  return {{"Q", NumberArray(Bounded({{"type", "number"}}, 0.0, false, 1e8, false),
                            "diagonal of the state weight, one entry per state, each in [0, 1e8]")},
          {"R", NumberArray(Bounded({{"type", "number"}}, 1e-8, false, 1e8, false),
                            "diagonal of the input weight, one entry per input, each in [1e-8, 1e8]")},
          {"discount", WithDefault(Bounded(Number("per-step discount of the cost-to-go at the jump"), 0.0, true, 1.0, false),
                                   LqrWeights{}.discount)}};
}

Schema DistributionSchema() {
  using Type = TerrainDistribution::Type;
  const Schema low = Number("lower end of the range, in the terrain's unit (< high)");
  const Schema high = Number("upper end of the range, in the terrain's unit");
  return {
      {"description", "the terrain parameter's distribution, in the terrain's unit, within the model's range"},
      {"oneOf",
       {Object({{"type", Enum({Name(Type::kUniform)}, "uniform on [low, high]")}, {"low", low}, {"high", high}},
               {"type", "low", "high"}, "uniform"),
        Object({{"type", Enum({Name(Type::kDiscrete)}, "the listed values")},
                {"values", [] {
                   Schema values = NumberArray({{"type", "number"}}, "the values (at most 64)");
                   values["maxItems"] = 64;
                   return values;
                 }()},
                {"probabilities", NumberArray(Bounded({{"type", "number"}}, 0.0, false, std::nullopt, false),
                                              "one per value, summing to 1 (default: equal)")}},
               {"type", "values"}, "discrete"),
        Object({{"type", Enum({Name(Type::kNormal)}, "normal, truncated to [low, high]")},
                {"mean", Number("mean, within 4 stddev of [low, high]")},
                {"stddev", Bounded(Number("standard deviation"), 0.0, true, std::nullopt, false)},
                {"low", low},
                {"high", high}},
               {"type", "mean", "stddev", "low", "high"}, "normal")}}};
}

// Each model's sizes and names in the sections outside "model" (ParseProblem reads them from the
// model the "model" object made). A family described by the problem itself (planar_robot) has
// its sizes in that description, which a schema cannot relate to the other sections: only its
// name and terrain are constrained here.
Schema PerModelSchema(const ModelEntry& entry) {
  const nlohmann::json& info = entry.info;
  if (info.at("kind") != "parameters") {
    return {{"description", "a " + entry.name + " problem"},
            {"properties",
             {{"model", {{"properties", {{"name", {{"enum", {entry.name}}}}}}}},
              {"terrain",
               {{"properties", {{"parameter", {{"enum", {"height", "slope"}}}}, {"unit", {{"enum", {"m", "deg", "rad"}}}}}}}}}}};
  }
  const std::vector<std::string> states = info.at("state_names");
  const int nx = static_cast<int>(states.size());
  const int nu = static_cast<int>(info.at("input_names").size());
  const Schema weights = {{"properties",
                           {{"Q", {{"minItems", nx}, {"maxItems", nx}}}, {"R", {{"minItems", nu}, {"maxItems", nu}}}}}};
  const nlohmann::json& terrain = info.at("terrain");
  const Schema parameter = {{"enum", {terrain.at("parameter")}}, {"default", terrain.at("parameter")}};
  const Schema unit = {{"enum", terrain.at("units")}, {"default", terrain.at("si_unit")}};
  return {{"description", "a " + entry.name + " problem"},
          {"properties",
           {{"model", {{"properties", {{"name", {{"enum", {entry.name}}}}}}}},
            {"terrain", {{"properties", {{"parameter", parameter}, {"unit", unit}}}}},
            {"lqr", weights},
            {"tracking", weights},
            {"transcription", {{"properties", {{"pinned_states", {{"items", {{"enum", states}}}}}}}}}}}};
}

// The sections' schemas, with the parser's defaults: those of default-constructed settings.
Schema TrackingSchema(const Problem& defaults) {
  Schema tracking = Object(WeightProperties(), {}, "the tracking controller the result is walked with (default: lqr's weights)");
  tracking["properties"]["index"] =
      EnumOf(defaults.tracking_index, "the tape's index: reset-then-time (the paper's) or phase");
  tracking["properties"]["impact_feedback"] =
      Boolean(defaults.impact_feedback, "feedback through the impact too: the input that minimises the cost-to-go after an "
                                        "impact happening now (for an input that acts only there, as the SLIP's angle of attack)");
  // Q and R together, or neither (and then no discount).
  const Schema any_weight = {{"anyOf", {{{"required", {"Q"}}}, {{"required", {"R"}}}, {{"required", {"discount"}}}}}};
  tracking["anyOf"] = {{{"required", {"Q", "R"}}}, {{"not", any_weight}}};
  return tracking;
}

Schema TranscriptionSchema(const TranscriptionOptions& transcription) {
  Schema pinned = {{"type", "array"},
                   {"items", {{"type", "string"}}},
                   {"uniqueItems", true},
                   {"default", transcription.pinned_states},
                   {"description", "names of states held at the initial guess's value at the nominal post-impact knot"}};
  return Object({{"knots", Integer(4, kMaxKnots, transcription.knots, "N intervals, knots 0..N")},
                 {"clearance", Boolean(transcription.clearance, "enforce foot clearance (eq. 6)")},
                 {"clearance_margin", WithDefault(Bounded(Number("clearance margin in mid-swing, in guard units"), 0.0, false, 1.0, false),
                                                  transcription.clearance_margin)},
                 {"max_duration_ratio", WithDefault(Bounded(Number("largest ratio of neighbouring durations (between two samples' segments, relative to their terrain gaps)"), 1.0, false, 1e3, false),
                                                    transcription.max_duration_ratio)},
                 {"min_duration", WithDefault(Bounded(Number("shortest interval (s; between two samples' events, scaled by their terrain gap over the largest)"), 0.0, true, std::nullopt, false),
                                              transcription.min_duration)},
                 {"max_duration", WithDefault(Bounded(Number("longest interval (s), > min_duration"), 0.0, true, 10.0, false),
                                              transcription.max_duration)},
                 {"durations", EnumOf(transcription.durations, "free durations, or one on each side of the leg crossing")},
                 {"min_phase_advance", WithDefault(Bounded(Number("smallest phase advance per interval"), 0.0, false, std::nullopt, false),
                                                   transcription.min_phase_advance)},
                 {"input_headroom", WithDefault(Bounded(Number("share of the input limits kept free for feedback"), 0.0, false, 1.0, true),
                                                transcription.input_headroom)},
                 {"pinned_states", pinned},
                 {"mesh_refinement", {{"type", "array"},
                                      {"items", {{"type", "integer"}, {"minimum", 4}, {"maximum", kMaxKnots - 1}}},
                                      {"default", transcription.mesh_refinement},
                                      {"description", "coarser knot counts solved first, increasing, each solution starting the next"}}}},
                 {}, "the collocation program");
}

Schema InitialGuessSchema(const InitialGuessSettings& defaults) {
  const NominalGaitSettings& nominal = defaults.nominal;
  Schema guess = Object({{"type", EnumOf(defaults.type,
                                         "the passive cycle, a warm start, or the nominal stage's gait")},
                         {"result", {{"type", "object"}, {"description", "a previous result of the same model (other knots or samples are laid out on its cycle)"}}},
                         {"pre_impact_posture", {{"type", "object"},
                                                 {"additionalProperties", {{"type", "number"}}},
                                                 {"description", "nominal_gait: every coordinate's value at the impact (rad)"}}},
                         {"step_duration", Bounded(Number("nominal_gait: the step's duration (s)"), 0.0, true, 10.0, false)},
                         {"knots", Integer(6, kMaxKnots, nominal.knots, "nominal_gait: the stage's intervals")},
                         {"max_iterations", Integer(1, 100000, nominal.max_iterations, "nominal_gait: the stage's Ipopt iteration limit")},
                         {"clearance_from_lift_off",
                          Boolean(nominal.clearance_from_lift_off,
                                  "nominal_gait: the swing foot above the ground from the step's start (else once the guard is armed)")}},
                        {}, "where Ipopt starts");
  const auto type_is = [](InitialGuessType type) {
    return Schema{{"type", {{"enum", {Name(type)}}}}};
  };
  guess["anyOf"] = {{{"properties", type_is(InitialGuessType::kResult)}, {"required", {"type", "result"}}},
                    {{"properties", type_is(InitialGuessType::kNominalGait)},
                     {"required", {"type", "pre_impact_posture", "step_duration"}}},
                    {{"properties", type_is(InitialGuessType::kPassive)}, {"not", {{"required", {"result"}}}}}};
  return guess;
}

Schema SolverSchema(const SolverSettings& solver) {
  return Object({{"hessian", EnumOf(solver.hessian, "the Hessian of the Lagrangian: exact or Ipopt's limited-memory approximation")},
                 {"max_iterations", Integer(1, 100000, solver.max_iterations, "Ipopt's iteration limit")},
                 {"tolerance", WithDefault(Bounded(Number("Ipopt's tolerance"), 1e-12, false, 1.0, false), solver.tolerance)},
                 {"max_cpu_seconds", WithDefault(Bounded(Number("Ipopt's CPU time limit (s)"), 0.0, true, 86400.0, false),
                                                 solver.max_cpu_seconds)},
                 {"ipopt", WithDefault(IpoptOptionsSchema(), solver.ipopt)}},
                 {}, "Ipopt's settings");
}

}  // namespace

nlohmann::json ProblemSchema() {
  std::vector<std::string> parameters, units, states;
  Schema models = Schema::array(), per_model = Schema::array();
  const auto add = [](std::vector<std::string>& to, const std::string& value) {
    if (std::find(to.begin(), to.end(), value) == to.end()) to.push_back(value);
  };
  for (const ModelEntry& entry : ModelRegistry()) {
    models.push_back(entry.model_schema);
    per_model.push_back(PerModelSchema(entry));
    if (entry.info.at("kind") == "parameters") {
      add(parameters, entry.info.at("terrain").at("parameter"));
      for (const std::string unit : entry.info.at("terrain").at("units")) add(units, unit);
      for (const std::string state : entry.info.at("state_names")) add(states, state);
    } else {
      for (const char* p : {"height", "slope"}) add(parameters, p);
      for (const char* u : {"m", "deg", "rad"}) add(units, u);
    }
  }
  const Problem defaults;  // the parser's defaults
  return {
      {"title", "Problem"},
      {"description",
       "An rlc problem (README \"Problem JSON\"). Relations between fields (low < high, the nominal within the "
       "range, probabilities summing to 1, max_duration > min_duration, a warm start that fits) are checked by "
       "the server, which names the field in its error."},
      {"type", "object"},
      {"required", {"model", "terrain", "lqr"}},
      {"additionalProperties", false},
      {"properties",
       {{"model", {{"description", "the model by name, its parameters and input limits"}, {"oneOf", models}}},
        {"terrain",
         Object({{"parameter", Enum(parameters, "the model's terrain parameter (slope for walkers, height for runners)")},
                 {"unit", Enum(units, "the unit of every terrain value (default: the model's SI unit)")},
                 {"nominal", Number("the nominal terrain, in the distribution's range")},
                 {"distribution", DistributionSchema()},
                 {"samples", Object({{"count", Integer(1, kMaxSamples, defaults.samples.count, "K, the number of terrain samples")},
                                     {"rule", EnumOf(defaults.samples.rule, "where the samples lie")}},
                                    {}, "the terrain samples of the program")}},
                {"distribution", "nominal"}, "the terrain the gait must handle")},
        {"lqr", Object(WeightProperties(), {"Q", "R"}, "the periodic LQR's weights (diagonals)")},
        {"tracking", TrackingSchema(defaults)},
        {"objective", EnumOf(defaults.objective, "what the program minimises")},
        {"label", {{"type", "string"}, {"maxLength", kMaxLabelCharacters},
                   {"description", "a name for the solve, echoed in its result and shown in lists"}}},
        {"transcription", TranscriptionSchema(defaults.transcription)},
        {"initial_guess", InitialGuessSchema(defaults.initial_guess)},
        {"solver", SolverSchema(defaults.solver)}}},
      {"anyOf", per_model}};
}


}  // namespace rlc

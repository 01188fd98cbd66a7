#include "models/registry.h"

#include "common/json_reader.h"
#include "models/compass_gait.h"
#include "models/planar_robot.h"
#include "models/slip.h"

namespace rlc {
namespace {

nlohmann::json TerrainJson(const TerrainSpec& t) {
  return {{"parameter", t.parameter}, {"si_unit", t.si_unit}, {"units", t.units}, {"minimum", t.lower}, {"maximum", t.upper}};
}

// The schema of {"name": ..., "parameters": {...}, "input_limits": [lo, hi]}.
template <typename Model>
nlohmann::json ParameterModelSchema(const std::string& description) {
  nlohmann::json parameters = nlohmann::json::object();
  for (const ParameterSpec& p : Model::ParameterSpecs()) {
    parameters[p.name] = {{"type", "number"},
                          {"minimum", p.lower},
                          {"exclusiveMinimum", true},
                          {"maximum", p.upper},
                          {"exclusiveMaximum", true},
                          {"default", p.default_value},
                          {"description", p.description + " (" + p.unit + ")"}};
  }
  const Eigen::Vector2d limits = Model::DefaultInputLimits();
  return {{"type", "object"},
          {"description", description},
          {"required", {"name"}},
          {"additionalProperties", false},
          {"properties",
           {{"name", {{"type", "string"}, {"enum", {Model::kName}}}},
            {"parameters", {{"type", "object"}, {"additionalProperties", false}, {"properties", parameters}}},
            {"input_limits",
             {{"type", "array"},
              {"description", "[lower, upper] of the input, lower < upper (default [" + FormatNumber(limits[0]) +
                                  ", " + FormatNumber(limits[1]) + "])"},
              {"items", {{"type", "number"}}},
              {"default", {limits[0], limits[1]}},
              {"minItems", 2},
              {"maxItems", 2}}}}}};
}

// A family with named parameters and one input's limits: {"name", "parameters", "input_limits"}.
template <typename Model>
ModelEntry ParameterFamily(std::string description) {
  ModelEntry e;
  e.name = Model::kName;
  e.description = std::move(description);
  e.make = [](const nlohmann::json& model, const std::string& pointer) -> std::unique_ptr<HybridModel> {
    JsonObjectReader reader(model, pointer);
    reader.String("name");
    std::map<std::string, double> parameters;
    if (const nlohmann::json* given = reader.Child("parameters")) {
      JsonObjectReader params(*given, reader.PointerTo("parameters"));
      for (const ParameterSpec& spec : Model::ParameterSpecs()) {
        if (params.Has(spec.name)) parameters[spec.name] = params.Number(spec.name);
      }
      params.Finish();
    }
    const Eigen::Vector2d defaults = Model::DefaultInputLimits();
    Eigen::VectorXd lower = Eigen::VectorXd::Constant(1, defaults[0]), upper = Eigen::VectorXd::Constant(1, defaults[1]);
    if (const auto limits = reader.OptionalNumberArray("input_limits", 2)) {
      lower[0] = (*limits)[0];
      upper[0] = (*limits)[1];
      if (!(lower[0] < upper[0])) {
        throw InputError(reader.PointerTo("input_limits"), "must be [lower, upper] with lower < upper (got [" +
                                                               FormatNumber(lower[0]) + ", " + FormatNumber(upper[0]) + "])");
      }
    }
    reader.Finish();
    // Parameter errors from the model name "/model/parameters/<name>"; re-anchor them at `pointer`.
    try {
      return std::make_unique<Model>(parameters, lower, upper);
    } catch (const InputError& error) {
      const std::string prefix = "/model";
      if (pointer != prefix && error.pointer().rfind(prefix, 0) == 0) {
        throw InputError(pointer + error.pointer().substr(prefix.size()), error.detail());
      }
      throw;
    }
  };
  e.model_schema = ParameterModelSchema<Model>(e.description);
  const std::unique_ptr<HybridModel> standard = e.make({{"name", e.name}}, "/model");
  nlohmann::json params = nlohmann::json::array();
  for (const ParameterSpec& p : Model::ParameterSpecs()) {
    params.push_back({{"name", p.name},
                      {"default", p.default_value},
                      {"exclusive_minimum", p.lower},
                      {"exclusive_maximum", p.upper},
                      {"unit", p.unit},
                      {"description", p.description}});
  }
  nlohmann::json relations = nlohmann::json::array();
  for (const ParameterRelation& r : Model::ParameterRelations()) {
    relations.push_back({{"left", r.left},
                         {"operator", Name(r.comparison)},
                         {"factor", r.factor},
                         {"right", r.right},
                         {"requirement", r.requirement}});
  }
  e.info = {{"name", e.name},
            {"kind", "parameters"},
            {"description", e.description},
            {"parameters", params},
            {"relations", relations},
            {"state_names", standard->StateNames()},
            {"state_units", standard->StateUnits()},
            {"input_names", standard->InputNames()},
            {"input_units", standard->InputUnits()},
            {"input_limits", {standard->input_lower()[0], standard->input_upper()[0]}},
            {"terrain", TerrainJson(standard->Terrain())},
            {"drawing", standard->DrawingJson()},
            {"viewer", ViewerJson(*standard)}};
  return e;
}

ModelEntry PlanarRobotFamily() {
  ModelEntry e;
  e.name = PlanarRobot::kName;
  e.description =
      "A planar legged robot described by its links (or a URDF document): revolute joints, point feet, the "
      "stance foot pinned during a step, rigid plastic impacts of the swing foot, the legs relabelled after.";
  e.make = [](const nlohmann::json& model, const std::string& pointer) -> std::unique_ptr<HybridModel> {
    return std::make_unique<PlanarRobot>(ParsePlanarRobot(model, pointer));
  };
  e.model_schema = PlanarRobotSchema();
  e.model_schema["description"] = e.description;
  e.info = {{"name", e.name},
            {"kind", "description"},
            {"description", e.description},
            {"schema", e.model_schema},
            {"max_states_and_inputs", PlanarRobot::kMaxStatesAndInputs}};
  return e;
}

}  // namespace

const std::vector<ModelEntry>& ModelRegistry() {
  static const std::vector<ModelEntry> registry = {
      ParameterFamily<CompassGait>(
          "Compass gait walker (Drake's convention): point masses at the hip and on each leg, hip torque, heel "
          "strike on a per-step slope."),
      ParameterFamily<Slip>(
          "Spring-loaded inverted pendulum runner: point mass on a massless spring leg, the angle of attack set in "
          "flight, touchdown on a per-step ground height; the reset is the whole stance."),
      PlanarRobotFamily(),
  };
  return registry;
}

const ModelEntry* FindModel(const std::string& name) {
  for (const ModelEntry& e : ModelRegistry()) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::unique_ptr<HybridModel> MakeModel(const nlohmann::json& model, const std::string& pointer) {
  JsonObjectReader reader(model, pointer);
  const std::string name = reader.String("name");
  const ModelEntry* entry = FindModel(name);
  if (!entry) {
    std::string known;
    for (const ModelEntry& e : ModelRegistry()) known += (known.empty() ? "" : ", ") + e.name;
    throw InputError(reader.PointerTo("name"), "must name a registered model (" + known + "); got \"" + name + "\"");
  }
  return entry->make(model, pointer);
}

nlohmann::json ModelRegistryJson() {
  nlohmann::json out = nlohmann::json::array();
  for (const ModelEntry& e : ModelRegistry()) out.push_back(e.info);
  return out;
}

}  // namespace rlc

#include "models/registry.h"

#include "common/json_reader.h"
#include "models/compass_gait.h"
#include "models/slip.h"

namespace rlc {

nlohmann::json ParameterModelSchema(const ModelEntry& entry) {
  nlohmann::json parameters = nlohmann::json::object();
  for (const ParameterSpec& p : entry.parameters) {
    parameters[p.name] = {{"type", "number"},
                          {"minimum", p.lower},
                          {"exclusiveMinimum", true},
                          {"maximum", p.upper},
                          {"exclusiveMaximum", true},
                          {"default", p.default_value},
                          {"description", p.description + " (" + p.unit + ")"}};
  }
  return {{"type", "object"},
          {"description", entry.description},
          {"required", {"name"}},
          {"additionalProperties", false},
          {"properties",
           {{"name", {{"type", "string"}, {"enum", {entry.name}}}},
            {"parameters", {{"type", "object"}, {"additionalProperties", false}, {"properties", parameters}}},
            {"input_limits",
             {{"type", "array"},
              {"description", "[lower, upper] of the input, lower < upper (default [" +
                                  FormatNumber(entry.default_input_lower[0]) + ", " +
                                  FormatNumber(entry.default_input_upper[0]) + "])"},
              {"items", {{"type", "number"}}},
              {"minItems", 2},
              {"maxItems", 2}}}}}};
}

const std::vector<ModelEntry>& ModelRegistry() {
  static const std::vector<ModelEntry> registry = [] {
    std::vector<ModelEntry> entries;
    {
      const Eigen::Vector2d limits = CompassGait::DefaultInputLimits();
      ModelEntry e;
      e.name = CompassGait::kName;
      e.description =
          "Compass gait walker (Drake's convention): point masses at the hip and on each leg, hip "
          "torque, heel strike on a per-step slope.";
      e.parameters = CompassGait::ParameterSpecs();
      e.state_names = {"stance", "swing", "stancedot", "swingdot"};
      e.input_names = {"hip_torque"};
      e.default_input_lower = Eigen::VectorXd::Constant(1, limits[0]);
      e.default_input_upper = Eigen::VectorXd::Constant(1, limits[1]);
      e.terrain = CompassGait::TerrainParameter();
      e.model_schema = ParameterModelSchema(e);
      e.make = [](const std::map<std::string, double>& p, const Eigen::VectorXd& lo,
                  const Eigen::VectorXd& hi) -> std::unique_ptr<HybridModel> {
        return std::make_unique<CompassGait>(p, lo, hi);
      };
      entries.push_back(std::move(e));
    }
    {
      const Eigen::Vector2d limits = Slip::DefaultInputLimits();
      ModelEntry e;
      e.name = Slip::kName;
      e.description =
          "Spring-loaded inverted pendulum runner: point mass on a massless spring leg, the angle of "
          "attack set in flight, touchdown on a per-step ground height; the reset is the whole stance.";
      e.parameters = Slip::ParameterSpecs();
      e.state_names = {"x", "y", "xdot", "ydot"};
      e.input_names = {"angle_of_attack"};
      e.default_input_lower = Eigen::VectorXd::Constant(1, limits[0]);
      e.default_input_upper = Eigen::VectorXd::Constant(1, limits[1]);
      e.terrain = Slip::TerrainParameter();
      e.model_schema = ParameterModelSchema(e);
      e.make = [](const std::map<std::string, double>& p, const Eigen::VectorXd& lo,
                  const Eigen::VectorXd& hi) -> std::unique_ptr<HybridModel> {
        return std::make_unique<Slip>(p, lo, hi);
      };
      entries.push_back(std::move(e));
    }
    return entries;
  }();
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
  std::map<std::string, double> parameters;
  if (const nlohmann::json* given = reader.Child("parameters")) {
    JsonObjectReader params(*given, reader.PointerTo("parameters"));
    for (const ParameterSpec& spec : entry->parameters) {
      if (params.Has(spec.name)) parameters[spec.name] = params.Number(spec.name);
    }
    params.Finish();
  }
  Eigen::VectorXd lower = entry->default_input_lower;
  Eigen::VectorXd upper = entry->default_input_upper;
  if (const auto limits = reader.OptionalNumberArray("input_limits", 2)) {
    lower[0] = (*limits)[0];
    upper[0] = (*limits)[1];
    if (!(lower[0] < upper[0])) {
      throw InputError(reader.PointerTo("input_limits"),
                       "must be [lower, upper] with lower < upper (got [" + FormatNumber(lower[0]) +
                           ", " + FormatNumber(upper[0]) + "])");
    }
  }
  reader.Finish();
  // Parameter errors from the model name "/model/parameters/<name>"; re-anchor them at `pointer`.
  try {
    return entry->make(parameters, lower, upper);
  } catch (const InputError& e) {
    const std::string prefix = "/model";
    if (pointer != prefix && e.pointer().rfind(prefix, 0) == 0) {
      throw InputError(pointer + e.pointer().substr(prefix.size()), e.detail());
    }
    throw;
  }
}

nlohmann::json ModelRegistryJson() {
  nlohmann::json out = nlohmann::json::array();
  for (const ModelEntry& e : ModelRegistry()) {
    nlohmann::json params = nlohmann::json::array();
    for (const ParameterSpec& p : e.parameters) {
      params.push_back({{"name", p.name},
                        {"default", p.default_value},
                        {"exclusive_minimum", p.lower},
                        {"exclusive_maximum", p.upper},
                        {"unit", p.unit},
                        {"description", p.description}});
    }
    out.push_back({{"name", e.name},
                   {"description", e.description},
                   {"parameters", params},
                   {"state_names", e.state_names},
                   {"input_names", e.input_names},
                   {"input_limits", {e.default_input_lower[0], e.default_input_upper[0]}},
                   {"terrain",
                    {{"parameter", e.terrain.parameter},
                     {"si_unit", e.terrain.si_unit},
                     {"units", e.terrain.units},
                     {"minimum", e.terrain.lower},
                     {"maximum", e.terrain.upper}}}});
  }
  return out;
}

}  // namespace rlc

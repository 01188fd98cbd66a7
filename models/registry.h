#pragma once
// Models by name. A problem's "model" object names one and overrides its parameters and input
// limits: {"name": "compass_gait", "parameters": {...}, "input_limits": [lo, hi]}.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/hybrid_model.h"

namespace rlc {

struct ModelEntry {
  std::string name;
  std::string description;
  std::vector<ParameterSpec> parameters;
  std::vector<std::string> state_names;
  std::vector<std::string> input_names;
  Eigen::VectorXd default_input_lower;
  Eigen::VectorXd default_input_upper;
  TerrainSpec terrain;
  // The JSON Schema (OpenAPI 3.0 dialect) of this model's "model" object in a problem, which the
  // problem's schema (ProblemSchema) embeds; ParameterModelSchema for models of named parameters.
  nlohmann::json model_schema;
  std::function<std::unique_ptr<HybridModel>(const std::map<std::string, double>&,
                                             const Eigen::VectorXd&, const Eigen::VectorXd&)>
      make;
};

// The schema of {"name": ..., "parameters": {...}, "input_limits": [lo, hi]} for an entry whose
// model is made from named parameters (each in its open interval) and one input's limits.
nlohmann::json ParameterModelSchema(const ModelEntry& entry);

// Every registered model, in a fixed order.
const std::vector<ModelEntry>& ModelRegistry();
// The entry named `name`, or nullptr.
const ModelEntry* FindModel(const std::string& name);

// Builds a model from its JSON object at `pointer` (errors name the field below it).
std::unique_ptr<HybridModel> MakeModel(const nlohmann::json& model, const std::string& pointer);

// The registry as JSON (for `GET /api/v1/models` and the viewer's forms).
nlohmann::json ModelRegistryJson();

}  // namespace rlc

#pragma once
// Models by name. A problem's "model" object names a family and describes the model: the built-in
// families take parameters and input limits ({"name": "compass_gait", "parameters": {...},
// "input_limits": [lo, hi]}); planar_robot takes a whole robot (models/planar_robot.h).
//
// Adding a family is its own files plus one line in ModelRegistry() (README, "Adding a model").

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
  // Builds the model from its JSON object at `pointer` (errors name the field below it).
  std::function<std::unique_ptr<HybridModel>(const nlohmann::json& model, const std::string& pointer)> make;
  // What GET /api/v1/models says of the family (its parameters or description schema, names,
  // units, terrain, drawing and the viewer's words), for the viewer and for clients.
  nlohmann::json info;
  // The JSON Schema (OpenAPI 3.0 dialect) of the family's "model" object in a problem, which the
  // problem's schema (ProblemSchema) embeds.
  nlohmann::json model_schema;
};

// Every registered model family, in a fixed order.
const std::vector<ModelEntry>& ModelRegistry();
// The entry named `name`, or nullptr.
const ModelEntry* FindModel(const std::string& name);

// Builds a model from its JSON object at `pointer` (errors name the field below it).
std::unique_ptr<HybridModel> MakeModel(const nlohmann::json& model, const std::string& pointer);

// The registry as JSON (for `GET /api/v1/models` and the viewer's forms).
nlohmann::json ModelRegistryJson();

}  // namespace rlc

#pragma once
// Reference laws particular to a model family, which generic code (the result JSON, the CLI's
// `deadbeat` command) finds by the model's family name without naming the model: today the SLIP's
// deadbeat law (solver/deadbeat.h). Kept in solver/ because the laws use the solver's problem and
// tape; models/ stays independent of them.

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/problem.h"
#include "solver/tape.h"

namespace rlc {

struct ReferenceLaw {
  std::string model;  // the family, HybridModel::name()
  std::string name;   // the result JSON's field and the CLI command: "deadbeat"
  std::string label;  // the viewer's tab that draws it: "Leg-angle law (Fig. 7)"
  // The law of the problem's nominal gait over its terrain range at `points` points.
  std::function<nlohmann::json(const Problem& problem, int points)> law;
  // A solved tape's law against the reference; throws std::runtime_error when none can be formed.
  std::function<nlohmann::json(const Problem& problem, const Tape& tape)> compare;
};

// Every family's reference laws, one line each in reference_law.cc.
const std::vector<ReferenceLaw>& ReferenceLaws();

// The law `name` of the family `model`, or nullptr when it has none.
const ReferenceLaw* FindReferenceLaw(const std::string& model, const std::string& name);

// A model's viewer block (models/hybrid_model.h's ViewerJson) completed with its family's laws,
// the viewer's extra tabs: "laws": [{"name", "label"}] (empty for most), which models/ cannot see.
// In the phase data, POST /api/v1/models/describe and GET /api/v1/models.
nlohmann::json ViewerWithLaws(nlohmann::json viewer, const std::string& family);

// The model registry (models/registry.h's ModelRegistryJson) with each family's viewer block so
// completed: GET /api/v1/models and the Python package's rlc.models().
nlohmann::json ModelCatalogJson();

}  // namespace rlc

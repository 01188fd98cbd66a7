#include "solver/reference_law.h"

#include "models/registry.h"
#include "solver/deadbeat.h"

namespace rlc {

const std::vector<ReferenceLaw>& ReferenceLaws() {
  static const std::vector<ReferenceLaw> laws = {SlipDeadbeatLaw()};
  return laws;
}

const ReferenceLaw* FindReferenceLaw(const std::string& model, const std::string& name) {
  for (const ReferenceLaw& law : ReferenceLaws()) {
    if (law.model == model && law.name == name) return &law;
  }
  return nullptr;
}

nlohmann::json ViewerWithLaws(nlohmann::json viewer, const std::string& family) {
  nlohmann::json laws = nlohmann::json::array();
  for (const ReferenceLaw& law : ReferenceLaws()) {
    if (law.model == family) laws.push_back({{"name", law.name}, {"label", law.label}});
  }
  viewer["laws"] = laws;
  return viewer;
}

nlohmann::json ModelCatalogJson() {
  nlohmann::json models = ModelRegistryJson();
  // A family described per problem (planar_robot) has no viewer block of its own.
  for (nlohmann::json& family : models) {
    if (family.contains("viewer")) family["viewer"] = ViewerWithLaws(family["viewer"], family.at("name"));
  }
  return models;
}

}  // namespace rlc

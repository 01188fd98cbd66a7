#include "solver/reference_law.h"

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

nlohmann::json ReferenceLawsJson(const std::string& model) {
  nlohmann::json out = nlohmann::json::array();
  for (const ReferenceLaw& law : ReferenceLaws()) {
    if (law.model == model) out.push_back({{"name", law.name}, {"label", law.label}});
  }
  return out;
}

}  // namespace rlc

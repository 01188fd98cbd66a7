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

}  // namespace rlc

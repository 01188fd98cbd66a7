#include "models/hybrid_model.h"

#include <cassert>

#include "common/input_error.h"
#include "common/json_reader.h"

namespace rlc {

std::map<std::string, double> ParametersWithDefaults(const std::vector<ParameterSpec>& specs,
                                                     const std::vector<ParameterRelation>& relations,
                                                     const std::map<std::string, double>& given,
                                                     const std::string& model_name) {
  std::map<std::string, double> out;
  for (const ParameterSpec& spec : specs) {
    const auto it = given.find(spec.name);
    const double value = it == given.end() ? spec.default_value : it->second;
    const std::string pointer = "/model/parameters/" + spec.name;
    RequireAbove(value, spec.lower, pointer);
    RequireBelow(value, spec.upper, pointer);
    out[spec.name] = value;
  }
  for (const auto& [name, value] : given) {
    if (!out.count(name)) throw InputError("/model/parameters/" + name, "is not a parameter of " + model_name);
  }
  for (const ParameterRelation& r : relations) {
    const double left = out.at(r.left), bound = r.factor * out.at(r.right);
    const bool less = r.comparison == ParameterRelation::Comparison::kLess;
    if (!(less ? left < bound : left > bound)) {
      throw InputError("/model/parameters/" + r.left, r.requirement + " (got " + FormatNumber(left) +
                                                          (less ? " >= " : " <= ") + FormatNumber(bound) + ")");
    }
  }
  return out;
}

void HybridModel::InputMatrixInto(const Eigen::VectorXd& x, Eigen::MatrixXd& B) const {
  Eigen::VectorXd probe = Eigen::VectorXd::Zero(num_inputs());
  Eigen::VectorXd f0(num_states()), f1(num_states());
  FlowInto(x, probe, f0);
  for (Eigen::Index j = 0; j < probe.size(); ++j) {
    probe.setZero();
    probe[j] = kInputProbe;
    FlowInto(x, probe, f1);
    B.col(j) = (f1 - f0) / kInputProbe;
  }
}

std::vector<int> HybridModel::PeriodicStates() const {
  std::vector<int> all(num_states());
  for (int i = 0; i < num_states(); ++i) all[i] = i;
  return all;
}

HybridModel::HybridModel(std::string name, int num_states, int num_inputs,
                         std::vector<ParameterSpec> specs, std::map<std::string, double> parameters,
                         Eigen::VectorXd input_lower, Eigen::VectorXd input_upper)
    : name_(std::move(name)),
      num_states_(num_states),
      num_inputs_(num_inputs),
      specs_(std::move(specs)),
      parameters_(std::move(parameters)),
      input_lower_(std::move(input_lower)),
      input_upper_(std::move(input_upper)) {
  assert(input_lower_.size() == num_inputs_ && input_upper_.size() == num_inputs_);
}

Eigen::VectorXd HybridModel::ClipInput(const Eigen::VectorXd& u) const {
  Eigen::VectorXd clipped(u.size());
  for (Eigen::Index r = 0; r < u.size(); ++r) clipped[r] = ClipToLimits(u[r], input_lower_[r], input_upper_[r]);
  return clipped;
}

void HybridModel::Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& u, Eigen::MatrixXd* A,
                            Eigen::MatrixXd* B) const {
  const Derivatives d = FlowDerivatives(x, u, 1);
  *A = d.jacobian.leftCols(num_states_);
  *B = d.jacobian.rightCols(num_inputs_);
}

nlohmann::json ViewerJson(const HybridModel& model) {
  const ViewerSpec v = model.Viewer();
  // The terrain parameter is a slope or a ground height (TerrainSpec).
  const std::string terrain = model.Terrain().parameter == "slope" ? "slopes" : "ground heights";
  return {{"words",
           {{"impact", v.impact},
            {"pre_impact", v.pre_impact},
            {"post_impact", v.post_impact},
            {"resets", v.resets},
            {"terrain", terrain}}},
          {"recording", v.recording},
          {"phase", {{"view", Name(v.phase_view)}, {"label", v.phase_label}}}};
}

}  // namespace rlc

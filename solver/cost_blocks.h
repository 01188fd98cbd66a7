#pragma once
// The objectives' blocks: the expected cost-to-go of the post-impact states (eq. 7), the epigraph
// of the worst case, and the effort of the nominal cycle.

#include <memory>
#include <string>

#include "solver/nlp.h"

namespace rlc {

// Cost of one sample: (x+ - x_p)' S_p (x+ - x_p) (S_p packed).
std::unique_ptr<NlpBlock> SampleCost(int num_states, const std::string& name, VariableGroup x_plus,
                                     VariableGroup x_p, VariableGroup S_p);
// t - cost_n >= 0, for the epigraph of the worst case.
std::unique_ptr<NlpBlock> EpigraphBound(int num_states, const std::string& name, VariableGroup t,
                                        VariableGroup x_plus, VariableGroup x_p, VariableGroup S_p);
// The variable itself as a cost.
std::unique_ptr<NlpBlock> LinearCost(const std::string& name, VariableGroup t);
// Integral of u'u over one segment with linear u: dt (u_i^2 + u_i u_i+1 + u_i+1^2) / 3.
std::unique_ptr<NlpBlock> Effort(int num_inputs, int segment, VariableGroup u0, VariableGroup u1, VariableGroup dt);

// The cost of a sample in plain numbers (for reports and the initial objective).
double SampleCostValue(const Eigen::VectorXd& x_plus, const Eigen::VectorXd& x_p, const Eigen::MatrixXd& S);

}  // namespace rlc

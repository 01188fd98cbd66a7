#pragma once
// The result JSON of a solve (DESIGN section 5): everything a third party needs to re-check it
// without our code, and what `rlc simulate` and a warm start read back.

#include <optional>

#include <nlohmann/json.hpp>

#include "solver/problem.h"
#include "solver/robust_cycle.h"
#include "solver/tape.h"
#include "solver/verification.h"

namespace rlc {

nlohmann::json ResultJson(const Problem& problem, const SolveReport& report, const Tape& tape,
                          const std::optional<Verification>& verification);

// A stored result, read back: its problem (re-validated), layout, tape with S, each sample's
// post-impact state (in the result's order) and the solve's Ipopt multipliers (empty if absent).
struct LoadedResult {
  Problem problem;
  CycleLayout layout;
  Tape tape;
  std::vector<Eigen::VectorXd> post_impact;
  Multipliers multipliers;
  std::optional<double> final_hessian_perturbation;  // the solve's (empty where the result does not say)
};
// Throws InputError naming the field when the document is not a result.
LoadedResult LoadResult(const nlohmann::json& result);
bool LooksLikeResult(const nlohmann::json& document);

}  // namespace rlc

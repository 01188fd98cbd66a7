#pragma once
// Starting points of the robust cycle program, each fixing the knot layout as well.

#include <nlohmann/json.hpp>

#include "solver/cycle_layout.h"
#include "solver/ipopt_solver.h"
#include "solver/problem.h"

namespace rlc {

// The passive cycle on the nominal terrain, extended on both sides to cover every sample, with S
// from the periodic LQR along it. Throws std::runtime_error when the passive cycle does not reach
// some sample's guard.
CycleIterate PassiveInitialGuess(const Problem& problem, CycleLayout* layout);

// The nominal stage's gait (solver/nominal_gait.h) for robots without a passive gait, extended on
// both sides with its end inputs held, with S from the periodic LQR along it. `progress` sees the
// nominal stage's iterations.
CycleIterate NominalGaitInitialGuess(const Problem& problem, const ProgressCallback& progress, CycleLayout* layout);

// Mesh refinement (or coarsening): a solution of the same problem on another number of knots (its
// layout, tape and post-impact states) laid out on this problem's knots, each sample's ends kept
// and the tape resampled between them.
CycleIterate RefinedInitialGuess(const Problem& problem, const CycleLayout& solved_layout, const Tape& solved_tape,
                                 const std::vector<Eigen::VectorXd>& solved_post_impact, CycleLayout* layout);

// A warm start from a previous result (read by LoadResult, errors under /initial_guess/result).
// With the same number of samples the new samples keep the old ones' knots by rank of value; with
// another, the samples the result shares keep their ends and new ones are located on its tape
// (InputError at /initial_guess/result/samples when it does not reach them), without multipliers. With
// the same number of knots the iterate is the result's and its Ipopt multipliers go to
// `multipliers`; with another number it is RefinedInitialGuess, without multipliers.
CycleIterate ResultInitialGuess(const Problem& problem, const nlohmann::json& result, CycleLayout* layout,
                                Multipliers* multipliers);

}  // namespace rlc

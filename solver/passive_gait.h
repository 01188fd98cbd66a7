#pragma once
// The passive limit cycle: a fixed point of the return map (post-impact state to the next
// post-impact state under the model's constant GaitInput: zero torque for the compass gait, a
// fixed angle of attack for SLIP) found by Newton's method, with the guard located to 1e-12; and
// the tape of that cycle, extended before and after the impact so that off-nominal steps have a
// reference.

#include <complex>
#include <vector>

#include "models/hybrid_model.h"
#include "solver/hybrid_step.h"
#include "solver/tape.h"

namespace rlc {

struct PassiveGaitOptions {
  int max_iterations = 40;
  double tolerance = 1e-10;  // on |P(x) - x|
  double finite_difference_step = 1e-6;
  StepOptions step{OdeOptions{1e-12, 1e-12, 1e-3, 0.01, 200000}, 5.0, false, 1e-13};
};

struct PassiveGait {
  Eigen::VectorXd post_impact_state;
  double period = 0.0;
  double terrain = 0.0;
  Eigen::MatrixXd return_map_jacobian;
  std::vector<std::complex<double>> return_map_eigenvalues;  // sorted by decreasing modulus
  bool stable = false;  // every eigenvalue strictly inside the unit circle
  int iterations = 0;
  double residual = 0.0;
};

// One application of the return map with input law `input` (zero when empty). Throws
// std::runtime_error when the step falls or finds no impact.
Eigen::VectorXd ReturnMap(const HybridModel& model, const Eigen::VectorXd& post_impact,
                          double terrain, const StepOptions& options, double* period = nullptr);

// Throws std::runtime_error (with the residual) when Newton fails.
PassiveGait FindPassiveGait(const HybridModel& model, double terrain, const Eigen::VectorXd& guess,
                            const PassiveGaitOptions& options = {});

// A starting point for the search: the model's own guess (HybridModel::GaitGuess).
Eigen::VectorXd PassiveGaitGuess(const HybridModel& model, double terrain);

// The cycle's tape: knots at the accepted integrator steps from p0 (the post-impact state, t = 0
// before the margin is added) to c0 (the impact), plus `margin_before` seconds integrated backward
// from p0 and `margin_after` seconds continued past the impact (the guard ignored). t[0] = 0.
Tape PassiveTape(const HybridModel& model, const PassiveGait& gait, double margin_before,
                 double margin_after);

// A cycle's tape (knots from its post-impact knot 0 to its impact at the last knot, with xdot and
// u) extended by `margin_before` seconds integrated backward from its start and `margin_after`
// continued past its impact (the guard ignored), the inputs held at the cycle's end values, each side ending
// early where the phase would stop advancing. t[0] = 0.
Tape ExtendedTape(const HybridModel& model, const Tape& cycle, double margin_before, double margin_after);

}  // namespace rlc

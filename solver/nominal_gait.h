#pragma once
// The nominal stage for robots without a passive gait (most powered robots): a periodic gait on the
// nominal terrain found by Hermite-Simpson collocation over one step, minimising the effort (the
// integral of u'u), from a guess the user shapes: the posture at the impact (the end of a step)
// and the step's duration. The step's speed and length follow from the guess: its duration is
// held, and so is the phase at the impact (for a planar robot, the hip's position ahead of the
// stance foot). The robust program then starts from this gait (initial_guess "nominal_gait").

#include <vector>

#include <Eigen/Dense>

#include "solver/ipopt_solver.h"
#include "solver/problem.h"
#include "solver/tape.h"

namespace rlc {

struct NominalGait {
  Tape tape;  // knots 0..M, xdot = f at them, inputs; post_impact_knot 0, pre_impact_knot M
  Eigen::VectorXd post_impact_state;
  double period = 0.0;
  double effort = 0.0;
  IpoptOutcome ipopt;
  double largest_violation = 0.0;  // relative to the rows' scales
  std::string largest_violation_row;
};

// Throws InputError for a guess that names no coordinates of the model, std::runtime_error when
// no periodic gait is found (naming Ipopt's status and the largest violation).
NominalGait FindNominalGait(const Problem& problem, const ProgressCallback& progress);

}  // namespace rlc

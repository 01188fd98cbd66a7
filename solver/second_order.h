#pragma once
// Whether a solution of an NlpProblem is a local minimum or a saddle: the inertia of the program's
// KKT matrix there, factorised on its own (MUMPS, not Ipopt's last step).
//
// Ipopt stops at any point that satisfies the first-order conditions. At a strict local minimum
// the Hessian of the Lagrangian is positive definite on the tangent space of the active
// constraints; the KKT matrix [H + Sigma, J^T; J, -D] then has exactly as many negative
// eigenvalues as it has constraint rows (Sylvester's law of inertia, as Ipopt's own inertia test).
// Each negative eigenvalue beyond those is a direction of negative curvature: a saddle, with
// feasible points of lower objective next to the solution.
//
// Bounds enter as Ipopt's barrier terms do (Sigma = z / gap on the diagonal), so that an active
// bound holds its variable (Sigma large) and an inactive one adds next to nothing; an inequality
// row is a slack eliminated the same way (D = gap / |lambda|; a row without a multiplier is
// inactive and left out). The matrix is that of the scaled program Ipopt solved (NlpAdapter), to
// which the multipliers belong; scaling is a congruence and leaves the inertia unchanged.

#include <Eigen/Dense>

#include "solver/ipopt_solver.h"
#include "solver/nlp.h"

namespace rlc {

struct SecondOrderCheck {
  int variables = 0;             // free ones (fixed variables are not the program's)
  int constraint_rows = 0;       // equalities, and inequality rows with a multiplier
  int negative_eigenvalues = 0;  // of the KKT matrix
  int null_pivots = 0;           // singular directions (a degenerate point: neither test holds)
  // Directions of negative curvature on the active constraints' tangent space: 0 at a local
  // minimum, above 0 at a saddle.
  int NegativeCurvature() const { return negative_eigenvalues - constraint_rows; }
  // With NegativeCurvature() > 0: the most negative curvature there (in the scaled program, whose
  // variables are of order 1), as the smallest power of two delta for which H + delta I has none
  // left: within a factor of two below the truth. 0 at a minimum; -2^20 stands for "1e6 or more".
  double most_negative_curvature = 0.0;
};

// `x`: the solution (unscaled, as IpoptOutcome::x); `multipliers`: Ipopt's at it. Throws
// std::runtime_error when the factorisation fails.
SecondOrderCheck CheckSecondOrder(NlpProblem& nlp, const Eigen::VectorXd& x, const Multipliers& multipliers);

}  // namespace rlc

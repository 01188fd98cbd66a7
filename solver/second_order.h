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
// row is a slack eliminated the same way (D = gap / |lambda|: large for an inactive row). The
// matrix is that of the scaled program Ipopt solved (NlpAdapter), to which the multipliers belong;
// scaling is a congruence and leaves the inertia unchanged.

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "solver/ipopt_solver.h"
#include "solver/nlp.h"

namespace rlc {

struct SecondOrderCheck {
  int variables = 0;             // free ones (Ipopt takes fixed variables out of the program)
  int constraint_rows = 0;       // equalities, and inequality rows (those whose multiplier is not 0)
  int negative_eigenvalues = 0;  // of the KKT matrix
  int null_pivots = 0;           // singular directions
  // Directions of negative curvature along the active constraints: 0 at a strict local minimum,
  // above 0 at a saddle. A null pivot counts too: a direction of zero curvature, or a constraint
  // row that lost its rank and so hides a negative eigenvalue.
  int NegativeCurvature() const { return negative_eigenvalues + null_pivots - constraint_rows; }
  // With NegativeCurvature() > 0: the most negative curvature there (in the scaled program, whose
  // variables are of order 1), as -delta for the smallest shift H + delta I that leaves none, to
  // 9 % (at most 9 % more negative than the truth); -2^20 stands for "1e6 or more". 0 otherwise.
  double most_negative_curvature = 0.0;
};

// Ipopt's relaxation of every bound before it solves (its bound_relax_factor, at most its
// constr_viol_tol): a solution may sit just past a bound as given.
struct BoundRelaxation {
  double factor = 1e-8;
  double cap = 1e-6;
  // `bound` moved outward: direction -1 for a lower bound, +1 for an upper.
  double Relaxed(double bound, double direction) const {
    return bound + direction * std::min(factor * std::max(1.0, std::fabs(bound)), cap);
  }
};

// `x`: the solution (unscaled, as IpoptOutcome::x); `multipliers`: Ipopt's at it. Throws
// std::runtime_error when the factorisation fails.
SecondOrderCheck CheckSecondOrder(NlpProblem& nlp, const Eigen::VectorXd& x, const Multipliers& multipliers,
                                  const BoundRelaxation& relaxation = {});

}  // namespace rlc

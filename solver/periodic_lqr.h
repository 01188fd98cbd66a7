#pragma once
// Periodic LQR along a limit cycle (DESIGN section 3): the cost-to-go S(t) of
//   -dS/dt = A'S + SA - S B R^-1 B' S + Q
// between the post-impact knot p0 and the pre-impact knot c0, closed by the jump
//   S(c0) = T' S(p0) T,
// where T is the linearisation of "reach the guard, reset, project onto the tape point of equal
// phase". Solved by backward sweeps over the cycle, iterated until S(p0) stops changing.

#include <string>

#include <Eigen/Dense>

#include "models/hybrid_model.h"
#include "solver/ode.h"
#include "solver/tape.h"

namespace rlc {

// The LQR's running cost x'Qx + u'Ru and the per-step discount of the cost-to-go at the jump,
//   S(c0) = discount T' S(p0) T.
// A discount below 1 keeps the cost-to-go finite on a cycle with a neutral direction, such as the
// SLIP's energy, which nothing in the cycle can change; 1 is the paper's undiscounted cost.
struct LqrWeights {
  Eigen::MatrixXd Q;  // diagonal, from the problem's list
  Eigen::MatrixXd R;
  double discount = 1.0;
};

// T for the nominal impact: a deviation dx of the pre-impact state (at the nominal impact time)
// maps to e+ = T dx, the post-impact deviation from the tape point of equal phase.
//   x_minus, u_minus, udot_minus: the tape at the impact (udot: the input's rate, which moves the
//   guard when the guard depends on u); xdot_plus: the tape's rate at the projected point.
Eigen::MatrixXd ImpactLinearization(const HybridModel& model, const Eigen::VectorXd& x_minus,
                                    const Eigen::VectorXd& u_minus,
                                    const Eigen::VectorXd& udot_minus, double terrain,
                                    const Eigen::VectorXd& x_plus_on_tape,
                                    const Eigen::VectorXd& xdot_plus_on_tape);
// The same with the input's part: e+ = state dx + input du for an input u(t) + du held through the
// impact (the SLIP's angle of attack acts only there).
struct ImpactJacobians {
  Eigen::MatrixXd state;  // T
  Eigen::MatrixXd input;  // G
};
ImpactJacobians LinearizeImpact(const HybridModel& model, const Eigen::VectorXd& x_minus,
                                const Eigen::VectorXd& u_minus, const Eigen::VectorXd& udot_minus,
                                double terrain, const Eigen::VectorXd& x_plus_on_tape,
                                const Eigen::VectorXd& xdot_plus_on_tape);

// The Riccati right-hand side dS/dt at (x, u), S given as a full symmetric matrix.
Eigen::MatrixXd RiccatiRate(const HybridModel& model, const Eigen::VectorXd& x,
                            const Eigen::VectorXd& u, const Eigen::MatrixXd& S,
                            const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R_inverse);

struct PeriodicLqrOptions {
  int max_sweeps = 400;
  double tolerance = 1e-7;  // relative change of S(p0) between sweeps (integration noise is ~1e-8)
  OdeOptions ode{1e-10, 1e-10, 1e-3, 0.02, 200000};
  // S(p0) the first sweep starts from (empty: Q). The sweeps converge to the same periodic
  // solution from any positive semidefinite start, in fewer sweeps from one near it (a solved
  // tape's own S, which the verification checks).
  Eigen::MatrixXd start;
};

struct PeriodicLqrReport {
  int sweeps = 0;
  double relative_change = 0.0;
};

// Fills tape->S and tape->Sdot at every knot: the periodic solution on [p0, c0], its backward
// continuation before p0, and S(c0) held after c0 (the forward Riccati past c0 is unbounded and
// nothing reads it). Throws std::runtime_error naming the sweeps used when it does not converge.
PeriodicLqrReport SolvePeriodicLqr(const HybridModel& model, double nominal_terrain,
                                   const LqrWeights& weights, Tape* tape,
                                   const PeriodicLqrOptions& options = {});

// Sets tape->Sdot from the Riccati equation at the knots up to c0 and to zero after it (where S is
// held), so that S interpolates as a cubic Hermite between knots.
void AttachRiccatiRates(const HybridModel& model, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        Tape* tape);

// The impact linearisation of the tape's nominal impact (c0 -> p0).
Eigen::MatrixXd NominalImpactLinearization(const HybridModel& model, double nominal_terrain,
                                           const Tape& tape);

}  // namespace rlc

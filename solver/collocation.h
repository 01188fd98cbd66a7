#pragma once
// The blocks of the paper's program (eqs. 7-21), each a constraint or cost over a fixed list of
// local variables (Drake style: one block per segment, with a description naming it).
//
// Local variable orders:
//   segment:   [x_i, u_i, x_i+1, u_i+1, dt_i]
//   riccati:   [x_i, u_i, x_i+1, u_i+1, dt_i, S_i, S_i+1]      (S as upper triangles)
//   jump:      [x_c0, u_c0, u_c0-1, dt_c0-1, x_p0, u_p0, S_c0, S_p0]
//   sample:    guard [x_c, u_c]; reset [x+, x_c, u_c]; projection [x+, x_p]
//   cost:      [x+, x_p, S_p]

#include <memory>
#include <string>
#include <vector>

#include "models/hybrid_model.h"
#include "solver/nlp.h"

namespace rlc {

constexpr double kInfinity = 2e19;  // Ipopt treats |bound| >= 1e19 as none

// Hermite-Simpson midpoint of a segment (eqs. 8-10), shared by every segment block.
struct HermiteSimpsonPoint {
  VectorX<AD1> x, u;   // x_c, u_c
  VectorX<AD1> xdot;   // the cubic's derivative at the midpoint
};
HermiteSimpsonPoint Midpoint(const HybridModel& model, const VectorX<AD1>& local, int num_local);

// dS/dt of the Riccati equation (eq. 12) at A, B (the lifted flow Jacobian) and S.
MatrixX<AD1> RiccatiRate(const MatrixX<AD1>& A, const MatrixX<AD1>& B, const MatrixX<AD1>& S,
                         const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R_inverse);

// Eq. (11): xdot_c - f(x_c, u_c) = 0.
std::unique_ptr<NlpBlock> StateDefect(const HybridModel& model, int segment, std::vector<int> vars);
// Eqs. (12)-(15): the Riccati collocation defect.
std::unique_ptr<NlpBlock> RiccatiDefect(const HybridModel& model, const Eigen::MatrixXd& Q,
                                        const Eigen::MatrixXd& R, int segment, std::vector<int> vars);
// S_i+1 - S_i = 0 after the nominal impact (the forward Riccati there is unbounded).
std::unique_ptr<NlpBlock> HoldCostToGo(int num_states, int segment, std::vector<int> vars);
// Eq. (16): guard(x_c, u_c, h) = 0.
std::unique_ptr<NlpBlock> ImpactGuard(const HybridModel& model, double terrain, std::string name,
                                      std::vector<int> vars);
// Eq. (17): x+ - Delta(x_c, u_c) = 0.
std::unique_ptr<NlpBlock> ImpactReset(const HybridModel& model, std::string name, std::vector<int> vars);
// Eq. (18): phase(x+) - phase(x_p) = 0.
std::unique_ptr<NlpBlock> Projection(const HybridModel& model, std::string name, std::vector<int> vars);
// Eq. (19): x+_0 - x_p0 = 0, in the model's PeriodicStates components.
std::unique_ptr<NlpBlock> Periodicity(int num_states, std::vector<int> components, std::vector<int> vars);
// Eq. (20), settled against the backward sweep: S_c0 - T' S_p0 T = 0, T the linearisation of
// "reach the guard, reset, project onto the tape" (saltation and projection included), times the
// LQR's per-step discount.
std::unique_ptr<NlpBlock> JumpRiccati(const HybridModel& model, double nominal_terrain, double discount,
                                      std::vector<int> vars);
// Eq. (6), which (7-21) drops: guard(x, u, h) >= margin at a knot...
std::unique_ptr<NlpBlock> KnotClearance(const HybridModel& model, double terrain, double margin,
                                        std::string name, std::vector<int> vars);
// ...and at a segment's collocation point.
std::unique_ptr<NlpBlock> MidpointClearance(const HybridModel& model, double terrain, double margin,
                                            std::string name, std::vector<int> vars);
// The guard's activation is zero at this knot (the compass gait's legs cross here), so that the
// clearance constraints start exactly where an impact becomes possible.
std::unique_ptr<NlpBlock> ActivationKnot(const HybridModel& model, int knot, std::vector<int> vars);
// phase(x_i+1) - phase(x_i) >= min_advance (the projection needs a monotonic phase).
std::unique_ptr<NlpBlock> PhaseAdvance(const HybridModel& model, double min_advance, int segment,
                                       std::vector<int> vars);
// dt_i+1 <= ratio dt_i and dt_i <= ratio dt_i+1.
std::unique_ptr<NlpBlock> DurationRatio(double ratio, int segment, std::vector<int> vars);

// Cost of one sample: (x+ - x_p)' S_p (x+ - x_p).
std::unique_ptr<NlpBlock> SampleCost(int num_states, std::string name, std::vector<int> vars);
// t - cost_n >= 0 for the epigraph of the worst case ([t, x+, x_p, S_p]).
std::unique_ptr<NlpBlock> EpigraphBound(int num_states, std::string name, std::vector<int> vars);
// The epigraph variable itself as a cost ([t]).
std::unique_ptr<NlpBlock> LinearCost(std::string name, int variable);
// Integral of u'u over one segment with linear u: dt (u_i^2 + u_i u_i+1 + u_i+1^2) / 3
// ([u_i, u_i+1, dt_i]).
std::unique_ptr<NlpBlock> Effort(int num_inputs, int segment, std::vector<int> vars);

// The cost of a sample in plain numbers (for reports and the initial objective).
double SampleCostValue(const Eigen::VectorXd& x_plus, const Eigen::VectorXd& x_p, const Eigen::MatrixXd& S);

}  // namespace rlc

#pragma once
// The blocks of the program's hybrid parts (eqs. 6, 16-20) and its knot-wise conditions: impacts,
// projections, periodicity, the cost-to-go's jump, clearance, the guard's activation, phase
// advance and duration ratios. Each names itself (Drake style) and checks the sizes of the
// variable groups it is given.

#include <memory>
#include <string>
#include <vector>

#include "models/hybrid_model.h"
#include "solver/nlp.h"

namespace rlc {

// Eq. (16): guard(x_c, u_c, h) = 0.
std::unique_ptr<NlpBlock> ImpactGuard(const HybridModel& model, double terrain, const std::string& name,
                                      VariableGroup x_c, VariableGroup u_c);
// Eq. (17): x+ - Delta(x_c, u_c) = 0.
std::unique_ptr<NlpBlock> ImpactReset(const HybridModel& model, const std::string& name, VariableGroup x_plus,
                                      VariableGroup x_c, VariableGroup u_c);
// Eq. (18): phase(x+) - phase(x_p) = 0.
std::unique_ptr<NlpBlock> Projection(const HybridModel& model, const std::string& name, VariableGroup x_plus,
                                     VariableGroup x_p);
// phase(x) = value (the nominal stage holds the phase at its impact).
std::unique_ptr<NlpBlock> PhaseAt(const HybridModel& model, double value, const std::string& name, VariableGroup x);
// Eq. (19): x+_0 - x_p0 = 0 in the model's PeriodicStates components.
std::unique_ptr<NlpBlock> Periodicity(const HybridModel& model, VariableGroup x_plus, VariableGroup x_p);

// The variables of the jump condition (eq. 20): the nominal impact knot c0 with the input and
// duration before it (the input's rate moves a guard that depends on u), the post-impact knot p0,
// and S at both.
struct JumpVariables {
  VariableGroup x_c, u_c, u_before, dt_before, x_p, u_p, S_c, S_p;
};
// Eq. (20), settled against the backward sweep: S_c0 - discount T' S_p0 T = 0, T the linearisation
// of "reach the guard, reset, project onto the tape" (saltation and projection included).
std::unique_ptr<NlpBlock> JumpRiccati(const HybridModel& model, double nominal_terrain, double discount,
                                      const JumpVariables& v);

// Eq. (6), which (7-21) drops: guard(x, u, h) >= margin at a knot...
std::unique_ptr<NlpBlock> KnotClearance(const HybridModel& model, double terrain, double margin,
                                        const std::string& name, VariableGroup x, VariableGroup u);
// ...and at a segment's midpoint, whose input is the mean of its knots'.
std::unique_ptr<NlpBlock> MidpointClearance(const HybridModel& model, double terrain, double margin,
                                            const std::string& name, VariableGroup x_m, VariableGroup u0,
                                            VariableGroup u1);
// The guard's activation is zero at this knot (the compass gait's legs cross here), so that the
// clearance constraints start exactly where an impact becomes possible.
std::unique_ptr<NlpBlock> ActivationKnot(const HybridModel& model, int knot, VariableGroup x);
// phase(x_i+1) - phase(x_i) >= min_advance (the projection needs a monotonic phase).
std::unique_ptr<NlpBlock> PhaseAdvance(const HybridModel& model, double min_advance, int segment,
                                       VariableGroup x0, VariableGroup x1);
// dt_i+1 <= ratio expected dt_i and dt_i <= (ratio / expected) dt_i+1: neighbouring durations
// within `ratio` of the ratio `expected` of dt_i+1 to dt_i (1 for the mesh's own segments).
std::unique_ptr<NlpBlock> DurationRatio(double ratio, int segment, VariableGroup dt0, VariableGroup dt1,
                                        double expected = 1.0);

}  // namespace rlc

#pragma once
// The dynamics of the paper's program (eqs. 8-15) as Hermite-Simpson collocation in separated
// form: per segment, the midpoint's state (and, where the cost-to-go is collocated, its S) are
// variables, with two constraints per segment (Drake style: one block per segment, named):
//   midpoint:  x_m - (x_i + x_i+1)/2 - dt/8 (f_i - f_i+1) = 0                     (eq. 8)
//   Simpson:   x_i+1 - x_i - dt/6 (f_i + 4 f_m + f_i+1) = 0   (eqs. 10-11 times 2 dt / 3)
// and the same for S with the Riccati rate R in place of f (eqs. 12-15). The separated form has the
// same solutions as the compressed one; its model terms are local to one point each, which keeps
// the exact Hessian of the Lagrangian sparse and cheap.

#include <memory>
#include <string>

#include "models/hybrid_model.h"
#include "solver/collocation_point.h"
#include "solver/nlp.h"

namespace rlc {

// One segment's variables: knots i and i+1, the midpoint's state, the duration.
struct SegmentVariables {
  VariableGroup x0, u0, x1, u1, xm, dt;
};
// The collocation points of a segment: its two knots and its midpoint.
struct SegmentPoints {
  CollocationPoint* start = nullptr;
  CollocationPoint* end = nullptr;
  CollocationPoint* mid = nullptr;
};

// The state's midpoint and Simpson rows (2 nx).
std::unique_ptr<NlpBlock> StateCollocation(const HybridModel& model, int segment, const SegmentVariables& v,
                                           const SegmentPoints& points);
// The cost-to-go's midpoint and Simpson rows (2 ns), S0, S1, Sm packed; the points must hold these S.
std::unique_ptr<NlpBlock> RiccatiCollocation(const HybridModel& model, int segment, const SegmentVariables& v,
                                             VariableGroup S0, VariableGroup S1, VariableGroup Sm,
                                             const SegmentPoints& points);
// S_i+1 - S_i = 0 after the nominal impact (the forward Riccati there is unbounded, and nothing
// reads it).
std::unique_ptr<NlpBlock> HoldCostToGo(int num_states, int segment, VariableGroup S0, VariableGroup S1);

}  // namespace rlc

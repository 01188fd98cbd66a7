#pragma once
// The reference a walker tracks when a problem names no optimised result: the passive cycle on the
// nominal terrain, its tape extended on both sides, and the periodic LQR cost-to-go along it.

#include "solver/passive_gait.h"
#include "solver/periodic_lqr.h"
#include "solver/problem.h"
#include "solver/tape.h"

namespace rlc {

struct PassiveReference {
  PassiveGait gait;
  Tape tape;  // with S
  PeriodicLqrReport lqr;
};

// Throws std::runtime_error when no passive gait or periodic LQR exists.
PassiveReference MakePassiveReference(const Problem& problem);

}  // namespace rlc

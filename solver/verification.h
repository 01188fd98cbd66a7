#pragma once
// Independent re-checks of a solved cycle, by other code paths than the collocation:
//  - closure: the tape's own controls, integrated accurately from x(p0) to the nominal guard and
//    reset, land back on x(p0);
//  - the S tape against a backward Riccati sweep with the jump along the same (Hermite) tape;
//  - the objective recomputed on an accurately re-integrated nominal tape, its periodic LQR by
//    backward sweeps, and each sample's impact located on it.

#include <vector>

#include "solver/problem.h"
#include "solver/robust_cycle.h"
#include "solver/tape.h"

namespace rlc {

struct Verification {
  double closure_error = 0.0;            // max |Delta(x-) - x(p0)|
  double riccati_sweep_difference = 0.0; // max over knots <= c0 of |S - S_sweep| / |S_sweep|
  int riccati_sweeps = 0;
  std::vector<double> integrated_costs;  // per sample, on the re-integrated tape
  double integrated_expected_cost = 0.0;
  double integrated_worst_cost = 0.0;
  double integrated_objective = 0.0;     // the problem's objective, recomputed
  double integrated_period = 0.0;
};

// Throws std::runtime_error when the re-integrated tape falls or misses a guard.
Verification VerifySolution(const Problem& problem, const CycleLayout& layout, const Tape& tape);

// The accurately re-integrated nominal tape (from x(p0), backward to the tape's start and forward
// through the nominal impact to its end) with its periodic LQR.
Tape ReintegratedTape(const Problem& problem, const Tape& tape);

}  // namespace rlc

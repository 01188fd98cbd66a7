#include "solver/gait_reference.h"

namespace rlc {

PassiveReference MakePassiveReference(const Problem& problem) {
  const HybridModel& model = *problem.model;
  PassiveReference ref;
  ref.gait = FindPassiveGait(model, problem.terrain_nominal,
                             PassiveGaitGuess(model, problem.terrain_nominal));
  // Margins: off-nominal steps land before p0 and strike after c0; half a period covers the
  // compass gait on slopes within a few degrees of the nominal.
  ref.tape = PassiveTape(model, ref.gait, 0.5 * ref.gait.period, 0.5 * ref.gait.period);
  ref.lqr = SolvePeriodicLqr(model, problem.terrain_nominal, problem.tracking,
                             &ref.tape);
  return ref;
}

}  // namespace rlc

#pragma once
// One step of the hybrid system: integrate the flow under an input law until the guard of the
// step's terrain is reached (located to 1e-12 on the integrated state, not on an interpolant), the
// robot falls, or a time bound passes.

#include <functional>
#include <string>
#include <vector>

#include "models/hybrid_model.h"
#include "solver/ode.h"

namespace rlc {

// The input applied at time t in state x (open loop, or a tracking controller).
using InputLaw = std::function<Eigen::VectorXd(double t, const Eigen::VectorXd& x)>;

struct StepOutcome {
  enum class Kind { kImpact, kFall, kTimeout };
  Kind kind = Kind::kTimeout;
  std::string fall_reason;    // for kFall and kTimeout
  double t_end = 0.0;         // impact (or fall) time
  Eigen::VectorXd x_end;      // pre-impact state
  Eigen::VectorXd u_end;      // input at the impact
  double guard_residual = 0;  // |guard| at the located impact
  std::vector<OdeStep> trajectory;  // accepted steps, when recorded
};

struct StepOptions {
  OdeOptions ode;
  double max_duration = 5.0;  // no impact by then is a fall ("no heel strike")
  bool record = false;
  double guard_tolerance = 1e-12;
};

StepOutcome IntegrateStep(const HybridModel& model, const InputLaw& input, double t0,
                          const Eigen::VectorXd& x0, double terrain, const StepOptions& options);

}  // namespace rlc

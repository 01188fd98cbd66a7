#pragma once
// One step of the hybrid system: integrate the flow under an input law until the guard of the
// step's terrain is reached (located to 1e-12 on the integrated state, not on an interpolant), the
// robot falls, or a time bound passes.

#include <functional>
#include <string>
#include <vector>

#include "common/enum_names.h"
#include "models/hybrid_model.h"
#include "solver/ode.h"

namespace rlc {

// The input applied at time t in state x (open loop, or a tracking controller).
using InputLaw = std::function<Eigen::VectorXd(double t, const Eigen::VectorXd& x)>;
// The same written into `u` (already sized num_inputs), for the simulator's allocation-free path.
// An input law must be a function of (t, x): IntegrateStep reuses its value at a repeated (t, x).
using InputLawInto = std::function<void(double t, const Eigen::VectorXd& x, Eigen::VectorXd& u)>;

// What a swing foot below the ground at the instant the guard becomes active (the compass gait's
// legs crossing, the SLIP's apex) means.
enum class Scuffing {
  kFall,     // a trip: the robot has fallen (rlc's default)
  kIgnored,  // the foot passes through the ground (scuffing, which analyses of knee-less walkers
             // ignore); the heel strike is the guard's next zero from above
};
constexpr auto JsonNames(Scuffing) {
  using enum Scuffing;
  return std::to_array<std::pair<Scuffing, const char*>>({{kFall, "fall"}, {kIgnored, "ignored"}});
}
std::string ScuffingName(Scuffing scuffing);
// "fall" or "ignored"; InputError at `pointer` otherwise.
Scuffing ParseScuffing(const std::string& name, const std::string& pointer);

// The kinks of an input law as the values `at` (increasing) of a coordinate s(t, x) that increases
// along a step: a tracker's tape knots, in time (s = t) or in phase (s = phase(x)). Each step is
// aimed at the next kink, its time predicted from the coordinate's rate along the flow (exact for
// s = t). Empty `at`: no kinks.
struct KinkSchedule {
  std::function<double(double t, const Eigen::VectorXd& x)> coordinate;
  std::vector<double> at;
  // Per kink, the size of `at` (or empty: none): whether it is strong, a step across it likely to
  // fail the error test, so that steps end there even where kinks lie closer together than a step.
  std::vector<bool> strong;
};

struct StepOutcome {
  enum class Kind { kImpact, kFall, kTimeout };
  Kind kind = Kind::kTimeout;
  std::string fall_reason;    // for kFall and kTimeout
  double t_end = 0.0;         // impact (or fall) time
  Eigen::VectorXd x_end;      // pre-impact state
  Eigen::VectorXd u_end;      // input at the impact
  double guard_residual = 0;  // |guard| at the located impact
  bool scuffed = false;       // the foot passed below the ground (Scuffing::kIgnored)
  long rejected_trials = 0;   // integration trials that failed the error test (or were not finite)
  std::vector<OdeStep> trajectory;  // accepted (or retaken) steps, when recorded
};

struct StepOptions {
  OdeOptions ode;
  double max_duration = 5.0;  // no impact by then is a fall ("no heel strike")
  bool record = false;
  double guard_tolerance = 1e-12;
  Scuffing scuffing = Scuffing::kFall;
};

// An input law clip(demand(t, x)), each input clipped to [lower, upper]. Its input has a kink
// wherever a demand crosses a limit. IntegrateStep holds each input on one branch of its clip (the
// lower limit, the upper, or the demand) through a step, so that the right-hand side is smooth
// inside the step, and ends the step where a demand crosses to another branch (located on the
// step's interpolant), rather than letting the error test reject steps across the kink. Within
// 1e-7 of the input's range of a limit the input is the clipped demand itself: a demand that
// hovers there (a bang-bang reference tracked closely) kinks it too slightly to cost a step.
struct ClippedInputLaw {
  InputLawInto demand;
  Eigen::VectorXd lower, upper;
};

// With `kinks` (where the input law has kinks), integration steps end at them rather than straddle
// them (a step across a kink is rejected, and the step size collapses); kinks closer together than
// a step are passed over unless strong, and so is one a sliver ahead (NextStepEnd).
StepOutcome IntegrateStep(const HybridModel& model, const ClippedInputLaw& input, double t0,
                          const Eigen::VectorXd& x0, double terrain, const StepOptions& options,
                          const KinkSchedule* kinks = nullptr);
// An input law without a clip of IntegrateStep's (one that clips inside leaves its kinks to the
// error test).
StepOutcome IntegrateStep(const HybridModel& model, const InputLawInto& input, double t0,
                          const Eigen::VectorXd& x0, double terrain, const StepOptions& options);
StepOutcome IntegrateStep(const HybridModel& model, const InputLaw& input, double t0,
                          const Eigen::VectorXd& x0, double terrain, const StepOptions& options);

}  // namespace rlc

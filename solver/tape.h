#pragma once
// A nominal trajectory at knots: states with their time derivatives (cubic Hermite between knots,
// as in the collocation), inputs (linear), and the cost-to-go matrices S with their derivatives
// (cubic Hermite). Beyond either end everything is held at the end value. The nominal cycle runs
// from the post-impact knot p0 to the pre-impact knot c0; knots before p0 and after c0 are the
// margins that off-nominal steps need.

#include <array>
#include <vector>

#include <Eigen/Dense>

#include "models/hybrid_model.h"

namespace rlc {

class Tape {
 public:
  std::vector<double> t;
  std::vector<Eigen::VectorXd> x, xdot, u;
  std::vector<Eigen::MatrixXd> S, Sdot;  // empty until a cost-to-go is attached
  int post_impact_knot = 0;  // p0
  int pre_impact_knot = 0;   // c0

  int size() const { return static_cast<int>(t.size()); }
  // S and its rate at every knot (what CostToGo and ReferenceInto read).
  bool has_cost_to_go() const { return !S.empty() && S.size() == t.size() && Sdot.size() == t.size(); }
  double start() const { return t.front(); }
  double end() const { return t.back(); }

  Eigen::VectorXd State(double time) const;
  Eigen::VectorXd StateRate(double time) const;
  Eigen::VectorXd Input(double time) const;
  Eigen::MatrixXd CostToGo(double time) const;
  // Any of the three into the caller's storage (sized on first use, then reused), the interval
  // found once (the exact tracking law takes all three); null pointers are skipped. Returns
  // Interval(time, hint).
  int ReferenceInto(double time, Eigen::VectorXd* input, Eigen::VectorXd* state, Eigen::MatrixXd* cost_to_go,
                    int hint = -1) const;
  // The input and state at s = (time - t_i) / (t_i+1 - t_i) of interval i (0 <= i < size() - 1): what
  // ReferenceInto computes inside the tape, for a caller that has s already (the phase index).
  void ReferenceInInterval(int i, double s, Eigen::VectorXd* input, Eigen::VectorXd* state) const;

  // Caches Phase(x) at every knot; throws std::runtime_error unless it strictly increases.
  void ComputePhases(const HybridModel& model);
  // The time at which the tape's phase equals `phase` (clamped to the tape's ends); `scratch` holds
  // the interpolated states of the search.
  double TimeOfPhase(const HybridModel& model, double phase, Eigen::VectorXd* scratch) const;
  double TimeOfPhase(const HybridModel& model, double phase) const;
  // The same time, to rounding, by safeguarded Newton steps on the interval's cubic: 3-4 evaluations
  // of it where regula falsi takes tens (the simulator's phase index, at every right-hand side). The
  // solver's initial guess keeps TimeOfPhase, whose rounding its Ipopt path depends on. For a model
  // whose phase is not one state component as it stands (a point's position, the SLIP's -ydot / g)
  // the cubic is an estimate from the knots' phases and rates, and Newton steps on the model's phase
  // of the interpolated state, with the estimate's slope, finish it: 1-2 evaluations of Phase where
  // regula falsi takes about 10 (and regula falsi should they not converge). `interval`, when given,
  // is tried first for the phase's interval and gets the one found (as Interval's hint).
  double TimeOfPhaseByNewton(const HybridModel& model, double phase, Eigen::VectorXd* scratch,
                             int* interval = nullptr) const;
  const std::vector<double>& phases() const { return phase_; }

  // Index i of the interval [t_i, t_i+1] holding `time` (clamped); `hint`, a caller's last answer, is
  // tried first.
  int Interval(double time, int hint = -1) const;

 private:
  void StateInInterval(int i, double time, Eigen::VectorXd* out) const;

  std::vector<double> phase_;
  // The phase's cubic on each interval in powers of s = (time - t_i) / h_i, for TimeOfPhaseByNewton:
  // exact where the phase is one state component as it stands, else the Hermite cubic of the
  // knots' phases and estimated rates.
  std::vector<std::array<double, 4>> phase_cubic_;
  bool phase_cubic_exact_ = false;
};

// Index i of [knots_i, knots_i+1) holding `value`, clamped to [0, size - 2], for increasing knots:
// `hint` when it holds it (a caller's last answer: successive right-hand sides mostly fall in one
// interval), else by bisection.
int IntervalOf(const std::vector<double>& knots, double value, int hint = -1);

// Where the tape strikes the guard of terrain h after knot `from_knot`: the first zero the guard
// reaches from its positive side while active (bisection on the interpolant).
struct GuardStrike {
  double time = 0.0;
  // Where the guard became active (the compass gait's legs cross, the SLIP passes its apex; the
  // knot `from_knot` when it is active there) and the guard there, in the guard's units: negative
  // when the foot is then already below that ground, and the strike is the guard's next zero from
  // above.
  double activation_time = 0.0;
  double guard_at_activation = 0.0;
};
// Throws std::runtime_error when the tape never strikes that guard.
GuardStrike FindGuardStrike(const HybridModel& model, const Tape& tape, int from_knot, double h);

// The strike's time, for a tape whose foot must be above the ground where the guard becomes
// active: throws std::runtime_error when it is not (guard <= 0 there), or when the tape never
// strikes the guard.
double FirstGuardCrossing(const HybridModel& model, const Tape& tape, int from_knot, double h);

}  // namespace rlc

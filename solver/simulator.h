#pragma once
// Rough-terrain walking: each walker starts on the nominal post-impact state and takes steps on a
// terrain value drawn afresh for every step, tracked by the paper's controller
//   u = clip(u*(tau) - R^-1 B(tau)' S(tau) (x - x*(tau)))
// with tau reset at every impact to the tape time of equal phase and then advancing with time
// (TrackingIndex::kTime), or tau chosen by phase at every instant (kPhase). The input has a kink at
// every tape knot (u* is linear between knots, x* and S cubic), so integration steps end at the
// knots (TrackingController::Kinks; of knots closer together than a step, only where u*'s slope
// jumps: StrongKnots) rather than being rejected across them, and where the demand crosses a limit
// of the clip (ClippedInputLaw). Walkers run in
// parallel threads, each with its own generator stream, so a seed gives the same answer whatever
// the thread count.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/hybrid_model.h"
#include "solver/hybrid_step.h"
#include "solver/problem.h"
#include "solver/tape.h"

namespace rlc {

struct SimulationOptions {
  int walkers = 20;
  int steps = 100;
  std::uint64_t seed = 1;
  TrackingIndex index = TrackingIndex::kTime;
  bool impact_feedback = false;  // TrackingController's impact feedback (the problem's tracking block)
  Scuffing scuffing = Scuffing::kFall;  // what a foot below the ground where the guard is armed means
  int threads = 0;              // 0: one per core
  double max_step_duration = 0; // 0: three nominal periods
  OdeOptions ode{1e-8, 1e-8, 1e-3, 0.02, 200000};
  // The first `record_walkers` walkers keep the states of their first `record_steps` steps (at
  // the integrator's accepted steps), for phase plots and animations.
  int record_walkers = 0;
  int record_steps = 0;
};

struct RecordedStep {
  double terrain = 0.0;  // SI
  std::vector<double> t;  // from the step's start
  std::vector<Eigen::VectorXd> x;
};

struct WalkerOutcome {
  int steps = 0;
  bool survived = false;
  std::string fall_reason;           // empty when it survived
  std::vector<double> last_terrain;  // the last (up to) 5 terrain values, SI units, oldest first
  Eigen::VectorXd final_state;
  double max_abs_input = 0.0;        // largest |u| the controller applied (after clipping)
  double max_abs_demand = 0.0;       // largest |u| it asked for (before clipping)
  int scuffs = 0;                    // impacts where the guard was armed, the foot below the ground
                                     // (Scuffing::kIgnored; a trip otherwise)
  std::vector<RecordedStep> recorded;
};

struct SimulationReport {
  std::vector<WalkerOutcome> walkers;
  int steps = 0;
  double mean_steps = 0.0;
  double median_steps = 0.0;
  int survivors = 0;
};

// The controller's input at time t of a step whose tape time started at tau0. B is the model's
// df/du at the tape's (x*, u*)(tau): for a flow affine in u, the difference of two flows (exact to
// rounding, and without differentiation on the hot path); otherwise from Linearize.
//
// With `impact_feedback`, u gains K(tau) (x - x*(tau)): the input that, were the impact to happen
// now, minimises e+' S e+ + du' R du to first order, where e+ = T dx + G du is the deviation after
// the impact from the tape point of equal phase (LinearizeImpact at the tape's point, on the
// terrain whose guard it lies on) and S the cost-to-go there: K = -(R + G'SG)^-1 G'S T. It is
// the feedback for an input that acts through the impact alone, as the SLIP's angle of attack,
// which the flow's B = 0 leaves open loop. K is computed at the knots where the guard is active
// (zero elsewhere) and interpolated linearly.
class TrackingController {
 public:
  // Without `feedback` the input is the tape's u*(tau) alone (the open-loop cycle). Throws
  // std::invalid_argument for a tape of fewer than two knots, or one without a cost-to-go where
  // there is feedback.
  TrackingController(const HybridModel& model, const Tape& tape, const Eigen::MatrixXd& R,
                     TrackingIndex index, bool feedback = true, bool impact_feedback = false);

  // One caller's scratch (the controller is shared between the walkers' threads), from this
  // controller's MakeWorkspace: the hot paths take its sizes as given.
  struct Workspace {
    Eigen::VectorXd x_ref, u_ref, error, s_error, bt_s_error, phase_state;
    Eigen::MatrixXd S, A, B, K;
    Eigen::VectorXd gain;  // the fitted gain R^-1 B' S, by columns
    // The tape interval of the last search, tried first by the next: of the tape time, or of the
    // phase (the tape's knots both, so the same interval).
    int interval = -1;
  };
  Workspace MakeWorkspace() const;

  // u, clipped to the model's limits, into `u` (sized num_inputs).
  void InputInto(double tau, const Eigen::VectorXd& x, Workspace* work, Eigen::VectorXd& u) const;
  Eigen::VectorXd Input(double tau, const Eigen::VectorXd& x) const;
  // The demand (the input before the model's clip) at step time t of a step that began at tape
  // time tau0: InputInto's at TapeTime, with the gain from FitLaw's series where it has run (and,
  // for the phase index, the tape point of the state's phase from the fitted inverse, without a
  // search). TakeTrackedStep leaves the clip to IntegrateStep (ClippedInputLaw).
  void DemandInto(double tau0, double t, const Eigen::VectorXd& x, Workspace* work, Eigen::VectorXd& u) const;
  // Fits the feedback gain R^-1 B' S, a function of the tape time alone (B is taken at the tape's
  // point), by a Chebyshev series on each tape interval: the lowest degree of 4, 6, 8, 10, 12 and
  // 16 whose series is within `tolerance` of each entry's size (its largest at the nodes; plus 1e-3
  // of that of the largest entry), checked against the exact gain between the series' nodes and at
  // the interval's ends; an interval that no degree fits keeps the exact gain. SimulateWalkers
  // asks for a hundredth of the integrator's tolerance (1e-10 by default; a 1e-12 fit stopped
  // short on some of the five-link biped's intervals, BENCHMARKS.md), so a tighter integration
  // gets a tighter gain, or the exact one. A right-hand side then costs one series in place of S's
  // interpolation and the model's B: the five-link biped's mass matrix at the reference. For
  // SimulateWalkers (the simulator, the sweeps and Monte Carlo of analysis.cc); the verdict's
  // re-integration and the return map keep the exact law. Not with impact feedback (its gain is
  // separate), nor without feedback or a cost-to-go.
  //
  // With the phase index it also fits, on each interval, the inverse of the tape's phase: the
  // interval's coordinate s = (tau - t_i) / h_i as a series in the phase, to a hundredth of the
  // gain's tolerance (an error in the tape time moves u* and x* at their rates: the survival
  // cycle's bang-bang u* by up to 3,000 N m/s). Where it and the gain fit, a right-hand side then
  // needs no phase search, and takes the reference at s.
  void FitLaw(double tolerance);
  // Intervals of the tape whose gain is fitted, and the largest degree used; intervals whose phase
  // inverse is fitted (for tests).
  int fitted_intervals() const;
  int largest_fitted_degree() const;
  int phase_fitted_intervals() const;
  // Tape time to track at step time t, for a step that began at tape time tau0.
  double TapeTime(double tau0, double t, const Eigen::VectorXd& x, Workspace* work) const;
  double TapeTime(double tau0, double t, const Eigen::VectorXd& x) const;
  // The kinks of the input (the tape's knots) for a step that began at tape time tau0: in step time
  // for the time index, in phase for the phase index.
  KinkSchedule Kinks(double tau0) const;
  // Knots where u*'s slope jumps by more than kStrongKink of the input's range over the shorter
  // neighbouring interval (|jump| min(h0, h1) > kStrongKink range; the first and last knots are not
  // looked at).
  // Computed once: the tape must not change under the controller.
  static std::vector<bool> StrongKnots(const Tape& tape, const HybridModel& model);
  const Tape& tape() const { return tape_; }

 private:
  void InputMatrixAt(Workspace* work) const;  // work->B at (work->x_ref, work->u_ref)
  // InputInto's u before the clip.
  void DemandAt(double tau, const Eigen::VectorXd& x, Workspace* work, Eigen::VectorXd& u) const;
  void ComputeImpactGains(const Eigen::MatrixXd& R);
  // The gain R^-1 B' S at tape time tau, exactly, into out (nu x nx, by columns).
  void ExactGainInto(double tau, Workspace* work, double* out) const;
  // u clipped to the model's limits.
  void Clip(Eigen::VectorXd& u) const;

  // A function fitted on one tape interval: Chebyshev coefficients in v = (2 y - lo - hi) /
  // (hi - lo) of its argument y in [lo, hi], degree by degree (all of its entries each); degree -1
  // where no series fitted.
  static constexpr int kMaxSeriesDegree = 16;  // SeriesInto's polynomials sit on its stack
  struct FittedInterval {
    int degree = -1;
    std::vector<double> coefficients;
  };
  // The series of `exact` (`size` entries) on [lo, hi] of the lowest degree of 4, 6, 8, 10, 12 and
  // kMaxSeriesDegree within `tolerance` of each entry's size (plus 1e-3 of that of the largest), checked between
  // the nodes and at both ends; none if no degree fits.
  static FittedInterval FitSeries(double lo, double hi, int size, double tolerance,
                                  const std::function<void(double, double*)>& exact);
  // The series at v in [-1, 1] into out (its entries); v of y in [lo, hi].
  static void SeriesInto(const FittedInterval& f, double v, double* out);
  static double SeriesArgument(double y, double lo, double hi) { return (2 * y - lo - hi) / (hi - lo); }
  // How many of `fits` have a series.
  static int CountFitted(const std::vector<FittedInterval>& fits);
  // The interval i and its coordinate s of the tape point whose phase is `phase`, from the fitted
  // inverse; false where none is fitted (or the phase is outside the tape).
  bool FittedPhasePoint(double phase, Workspace* work, int* i, double* s) const;

  const HybridModel& model_;
  const Tape& tape_;
  Eigen::MatrixXd R_inverse_;
  TrackingIndex index_;
  bool feedback_;
  std::vector<Eigen::MatrixXd> impact_gains_;
  std::vector<bool> strong_knots_;  // StrongKnots of the tape
  // Of 1e-2, 1e-3 and 1e-4, each simulates the paper's cycle at the same speed (BENCHMARKS.md,
  // "Steps end at the strong knots"): its ramps' bends are far above, its other knots' far below.
  static constexpr double kStrongKink = 1e-3;
  std::vector<FittedInterval> fitted_;        // the gain, by tape time; empty until FitLaw
  std::vector<FittedInterval> phase_fitted_;  // s by phase (the phase index); empty until FitLaw
};

// One tracked step from the post-impact state x on terrain h: the step's tape time starts at the
// tape point of equal phase. `x_post` is the next post-impact state, or empty when the walker fell
// (`fall_reason` says how). `max_abs_input` and `max_abs_demand`, when given, grow to the largest
// |u| applied and asked for.
struct TrackedStep {
  std::optional<Eigen::VectorXd> x_post;
  std::string fall_reason;
  StepOutcome outcome;
};
TrackedStep TakeTrackedStep(const HybridModel& model, const TrackingController& controller,
                            const Eigen::VectorXd& x, double h, const StepOptions& options,
                            double* max_abs_input = nullptr, double* max_abs_demand = nullptr);

SimulationReport SimulateWalkers(const HybridModel& model, const Tape& tape,
                                 const Eigen::MatrixXd& R, const TerrainDistribution& terrain,
                                 const SimulationOptions& options);

// JSON for the CLI and the API; terrain values in the problem's unit.
nlohmann::json SimulationReportJson(const SimulationReport& report, const Problem& problem,
                                    const SimulationOptions& options);

}  // namespace rlc

#include "solver/hybrid_step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "common/input_error.h"

namespace rlc {

std::string ScuffingName(Scuffing scuffing) { return Name(scuffing); }

Scuffing ParseScuffing(const std::string& name, const std::string& pointer) { return ParseName<Scuffing>(name, pointer); }

namespace {

// Buffers of one step's integration, sized once.
struct StepScratch {
  explicit StepScratch(const HybridModel& model)
      : u(model.num_inputs()), v(model.num_inputs()), x(model.num_states()), x_lo(model.num_states()),
        x_hi(model.num_states()) {}
  Eigen::VectorXd u, v, x, x_lo, x_hi;
  Dopri5Workspace sub_step;
};

// The branch of its clip each input is held on through a step: its lower limit, its upper, or the
// demand. Within a band of the held value the input is the clipped demand itself, so that the input
// is continuous and a demand that hovers at a limit (a bang-bang reference tracked closely) is no
// crossing: its slight kinks are the error test's. Beyond the band the input is the held value
// moved by the band towards the clipped demand, and the step ends where the demand left the band
// (the next step holds the new branch). An input with an infinite limit has an infinite band: it is
// clipped plainly, its kinks left to the error test. A demand that leaves the band and comes back
// between the times a step looks at (its stages and ends) is not seen.
class HeldBranches {
 public:
  explicit HeldBranches(const ClippedInputLaw& law) : law_(law), branch_(law.lower.size()), band_(law.lower.size()) {
    for (Eigen::Index r = 0; r < band_.size(); ++r) {
      band_[r] = kBandOfRange * (law.upper[r] - law.lower[r]);
      margin_tolerance_ = std::min(margin_tolerance_, 1e-12 * (law.upper[r] - law.lower[r]));
    }
  }
  // How close to a band's edge a step ends: the input jumps by up to this where the next step
  // takes the new branch (1e-12 of the narrowest input's range).
  double margin_tolerance() const { return margin_tolerance_; }
  // The branch each input's demand v lies on (strictly outside a limit: that limit's).
  void Hold(const Eigen::VectorXd& v) {
    for (Eigen::Index r = 0; r < v.size(); ++r) {
      branch_[r] = v[r] > law_.upper[r] ? Branch::kUpper : v[r] < law_.lower[r] ? Branch::kLower : Branch::kDemand;
    }
  }
  // The input from the demand v into *u, and the clipped demand into *clipped; false where some
  // input's demand has left its band.
  bool Apply(const Eigen::VectorXd& v, Eigen::VectorXd* u, Eigen::VectorXd* clipped) const {
    bool within = true;
    for (Eigen::Index r = 0; r < v.size(); ++r) {
      const double c = ClipToLimits(v[r], law_.lower[r], law_.upper[r]);
      const double held = Held(r, v[r]);
      const double off = c - held;
      (*clipped)[r] = c;
      if (std::fabs(off) <= band_[r]) {
        (*u)[r] = c;  // exactly the clipped demand (an unclipped law's demand, bit for bit)
      } else {
        (*u)[r] = held + (off > 0 ? band_[r] : -band_[r]);
        within = false;
      }
    }
    return within;
  }
  // How far the demand v is inside the bands (the least over the inputs), linear in v so that a
  // root search along a step converges fast: negative where some input's demand has left its band.
  double Margin(const Eigen::VectorXd& v) const {
    double margin = std::numeric_limits<double>::infinity();
    for (Eigen::Index r = 0; r < v.size(); ++r) {
      const double lower = law_.lower[r], upper = law_.upper[r], band = band_[r];
      switch (branch_[r]) {
        case Branch::kLower: margin = std::min(margin, lower + band - v[r]); break;
        case Branch::kUpper: margin = std::min(margin, v[r] - (upper - band)); break;
        case Branch::kDemand: margin = std::min({margin, v[r] - (lower - band), upper + band - v[r]}); break;
      }
    }
    return margin;
  }

 private:
  enum class Branch { kDemand, kLower, kUpper };
  // The band as a fraction of the input's range (infinite for an unclipped input: its input is
  // always the demand). Of 0, 1e-7, 1e-5 and 1e-4, 1e-7 simulates the paper's cycle fastest
  // (BENCHMARKS.md, "The clip's kinks as step ends").
  static constexpr double kBandOfRange = 1e-7;
  double Held(Eigen::Index r, double v) const {
    switch (branch_[r]) {
      case Branch::kLower: return law_.lower[r];
      case Branch::kUpper: return law_.upper[r];
      case Branch::kDemand: break;
    }
    return v;
  }

  const ClippedInputLaw& law_;
  std::vector<Branch> branch_;
  Eigen::VectorXd band_;
  double margin_tolerance_ = std::numeric_limits<double>::infinity();
};

// A bracket [lo, hi] of a sign change (g_lo on the positive side), narrowed by the Illinois
// variant of regula falsi: an end kept twice in a row has its value halved.
struct IllinoisBracket {
  double lo, hi, g_lo, g_hi;
  int side = 0;
  // The secant's root, or the midpoint where that is not strictly inside.
  double Next() const {
    const double t = (g_lo == g_hi) ? 0.5 * (lo + hi) : hi - g_hi * (hi - lo) / (g_hi - g_lo);
    return (t > lo && t < hi) ? t : 0.5 * (lo + hi);
  }
  // t, where the function is g, replaces lo (`positive`) or hi.
  void Narrow(double t, double g, bool positive) {
    if (positive) {
      lo = t;
      g_lo = g;
      if (side == -1) g_hi *= 0.5;
      side = -1;
    } else {
      hi = t;
      g_hi = g;
      if (side == 1) g_lo *= 0.5;
      side = 1;
    }
  }
};

// Where inside the accepted step a demand leaves its band: on the step's interpolant, at the
// earliest time a right-hand side found one out (`first_off`, perhaps of a rejected trial) or at
// the step's end, then the crossing by the Illinois variant of regula falsi, until the margin is
// within `tolerance` of zero (the input jumps by about that much where the next step takes the new
// branch). `g_start` and `g_end` are the margins at the step's ends. A time just past the crossing,
// or none when the interpolant is within the bands at those times.
std::optional<double> BranchExit(const ClippedInputLaw& law, const HeldBranches& held, const OdeStep& step,
                                 double first_off, double g_start, double g_end, StepScratch* s) {
  const double tolerance = held.margin_tolerance();
  const auto margin_at = [&](double t) {
    step.InterpolateInto(t, &s->x);
    law.demand(t, s->x, s->v);
    return held.Margin(s->v);
  };
  double lo = step.t0, hi = step.t1;
  double g_lo = std::max(g_start, 0.0), g_hi = g_end;
  if (first_off > step.t0 && first_off < step.t1) {
    const double g = margin_at(first_off);
    if (g < 0.0) {
      hi = first_off;
      g_hi = g;
    } else {
      lo = first_off;
      g_lo = g;
    }
  }
  if (g_hi >= 0.0) return std::nullopt;
  IllinoisBracket bracket{lo, hi, g_lo, g_hi};
  double margin_hi = g_hi;  // the margin at hi (bracket.g_hi is halved by the Illinois rule)
  for (int iteration = 0;
       iteration < 100 && -margin_hi > tolerance && bracket.hi - bracket.lo > 1e-15 * std::max(1.0, bracket.hi);
       ++iteration) {
    const double t = bracket.Next();
    const double g = margin_at(t);
    if (g < 0.0) margin_hi = g;
    bracket.Narrow(t, g, g >= 0.0);
  }
  return bracket.hi;
}

// Refines the root of `event` (positive at lo, not at hi; times inside the accepted step that
// starts at step.t0) with the Illinois variant of regula falsi, each evaluation a fresh DOPRI5
// sub-step from the step's start so that the located state is an integrated one. The root's time
// and state go to out->t_end and out->x_end, the input there to out->u_end.
template <typename Event, typename Input>
void LocateRoot(const HybridModel& model, const Input& input, const OdeRhsInto& rhs,
                const OdeStep& step, const Event& event, double lo, double hi, double tolerance,
                StepScratch* s, StepOutcome* out) {
  const auto state_at = [&](double t, Eigen::VectorXd* x) {
    if (t == step.t0) {
      *x = step.x0;
    } else {
      Dopri5Step(rhs, step.t0, step.x0, step.f0, t - step.t0, &s->sub_step, x);
    }
  };
  state_at(lo, &s->x_lo);
  state_at(hi, &s->x_hi);
  IllinoisBracket bracket{lo, hi, event(lo, s->x_lo), event(hi, s->x_hi)};
  for (int iteration = 0; iteration < 200; ++iteration) {
    if (std::fabs(bracket.g_hi) <= tolerance || bracket.hi - bracket.lo <= 1e-15 * std::max(1.0, std::fabs(bracket.hi))) {
      break;
    }
    const double t = bracket.Next();
    state_at(t, &s->x);
    const double g = event(t, s->x);
    (g > 0.0 ? s->x_lo : s->x_hi).swap(s->x);
    bracket.Narrow(t, g, g > 0.0);
  }
  out->t_end = bracket.hi;
  out->x_end = s->x_hi;
  out->u_end.resize(model.num_inputs());
  input(bracket.hi, s->x_hi, out->u_end);
}

// Trims the last recorded step at the impact so that the trajectory ends on the guard.
void TrimRecording(const StepOptions& options, const OdeRhsInto& rhs, StepOutcome* out) {
  if (!options.record) return;
  OdeStep& last = out->trajectory.back();
  last.t1 = out->t_end;
  last.x1 = out->x_end;
  rhs(out->t_end, out->x_end, last.f1);
}

// The kink coordinate's rate at the start of the step just taken: it was computed when that step
// was aimed, and the next prediction's acceleration needs it.
struct KinkRate {
  double t = 0.0;
  double rate = 0.0;
  bool known = false;
};

// Where the integrator's next step should end: at the predicted time of the next kink when the
// step would otherwise pass it, else at t_limit. The prediction is quadratic in time, from the
// coordinate's rate along the flow now and at the last step's start (`previous`, or linear without
// it). A kink predicted within a sliver of the step (a landing just short of it) is passed over:
// straddling it by a sliver costs nothing; so are kinks closer together than a step, unless strong.
double NextStepEnd(const KinkSchedule& kinks, const Dopri5Integrator& integrator, double t_limit,
                   Eigen::VectorXd* probe, KinkRate* previous) {
  if (kinks.at.empty()) return t_limit;
  const double t = integrator.t();
  const Eigen::VectorXd& x = integrator.x();
  // The coordinate's rate along the flow, by a forward difference along f.
  const double epsilon = 1e-7;
  *probe = x + epsilon * integrator.f();  // into storage sized once: no allocation per step
  const double s = kinks.coordinate(t, x);
  const double rate = (kinks.coordinate(t + epsilon, *probe) - s) / epsilon;
  const double acceleration = previous->known && t > previous->t ? (rate - previous->rate) / (t - previous->t) : 0.0;
  *previous = {t, rate, true};
  if (!(rate > 0.0)) return t_limit;
  const double h = integrator.proposed_step();
  for (auto next = std::upper_bound(kinks.at.begin(), kinks.at.end(), s); next != kinks.at.end(); ++next) {
    // The root of s + rate dt + acceleration dt^2 / 2 = next, in the form without cancellation.
    const double distance = *next - s;
    const double discriminant = rate * rate + 2.0 * acceleration * distance;
    const double dt = discriminant > 0.0 ? 2.0 * distance / (rate + std::sqrt(discriminant)) : distance / rate;
    if (dt >= h) break;  // the step ends before this kink
    // Kinks closer together than a step (a tape of many short intervals, as an integrated
    // reference's) are too slight to cost a rejection, unless strong (a bang-bang reference's
    // ramps): stopping at each weak one would only shorten steps.
    const std::size_t i = static_cast<std::size_t>(next - kinks.at.begin());
    const bool ends_step = i == 0 || (*next - *(next - 1)) / rate > h || (i < kinks.strong.size() && kinks.strong[i]);
    if (ends_step && dt > 1e-3 * h) return std::min(t + dt, t_limit);
  }
  return t_limit;
}

}  // namespace

StepOutcome IntegrateStep(const HybridModel& model, const InputLaw& input, double t0,
                          const Eigen::VectorXd& x0, double terrain, const StepOptions& options) {
  const InputLawInto into = [&input](double t, const Eigen::VectorXd& x, Eigen::VectorXd& u) { u = input(t, x); };
  return IntegrateStep(model, into, t0, x0, terrain, options);
}

StepOutcome IntegrateStep(const HybridModel& model, const InputLawInto& input, double t0,
                          const Eigen::VectorXd& x0, double terrain, const StepOptions& options) {
  const double infinity = std::numeric_limits<double>::infinity();
  const ClippedInputLaw unclipped{input, Eigen::VectorXd::Constant(model.num_inputs(), -infinity),
                                  Eigen::VectorXd::Constant(model.num_inputs(), infinity)};
  return IntegrateStep(model, unclipped, t0, x0, terrain, options);
}

StepOutcome IntegrateStep(const HybridModel& model, const ClippedInputLaw& law, double t0,
                          const Eigen::VectorXd& x0, double terrain, const StepOptions& options,
                          const KinkSchedule* kinks) {
  const Eigen::Index nu = model.num_inputs();
  HeldBranches held(law);
  // The earliest time a right-hand side of the current step found a demand off its branch.
  double first_off = std::numeric_limits<double>::infinity();
  // The demand and the clipped demand of the last right-hand side and where it was taken: an
  // accepted step's last one is at its end, where the guard is looked at next, and the input law
  // costs more than the flow. u_held is the input the flow got.
  Eigen::VectorXd v_rhs(nu), clipped_rhs(nu), u_held(nu);
  double t_rhs = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd x_rhs(model.num_states());
  const OdeRhsInto rhs = [&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& xdot) {
    t_rhs = std::numeric_limits<double>::quiet_NaN();  // not valid should the law throw
    law.demand(t, x, v_rhs);
    if (!held.Apply(v_rhs, &u_held, &clipped_rhs)) first_off = std::min(first_off, t);
    t_rhs = t;
    x_rhs = x;
    model.FlowInto(x, u_held, xdot);
  };
  StepScratch scratch(model);
  Eigen::VectorXd& u = scratch.u;
  const auto clipped_at = [&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& out) {
    law.demand(t, x, out);
    for (Eigen::Index r = 0; r < nu; ++r) out[r] = ClipToLimits(out[r], law.lower[r], law.upper[r]);
  };
  const auto guard_at = [&](double t, const Eigen::VectorXd& x) {
    if (t == t_rhs && x == x_rhs) {
      u = clipped_rhs;
    } else {
      clipped_at(t, x, u);
    }
    return model.Guard(x, u, terrain);
  };
  law.demand(t0, x0, scratch.v);
  held.Hold(scratch.v);
  double start_margin = held.Margin(scratch.v);
  Dopri5Integrator integrator(rhs, options.ode);
  integrator.Reset(t0, x0);
  // The demand at the end of the step just taken: its last right-hand side's (FSAL).
  const auto end_demand = [&](const OdeStep& step) -> const Eigen::VectorXd& {
    if (step.t1 == t_rhs && step.x1 == x_rhs) return v_rhs;
    law.demand(step.t1, step.x1, scratch.v);
    return scratch.v;
  };
  StepOutcome out;
  const double t_limit = t0 + options.max_duration;
  // Whether a guard that is active strikes when it reaches zero; off while a scuffing foot is below
  // the ground (Scuffing::kIgnored).
  bool armed = true;
  KinkRate kink_rate;
  // The demand where the last step ended at a branch change: the next step holds its branches.
  // (Not before: an impact inside that step is located on the branch it was integrated with.)
  Eigen::VectorXd next_branches(nu);
  bool switched = false;
  while (true) {
    if (switched) {
      held.Hold(next_branches);
      start_margin = held.Margin(next_branches);
      integrator.Refresh();  // the step's first stage on the new branch
      switched = false;
    }
    first_off = std::numeric_limits<double>::infinity();
    const OdeStep* taken =
        &integrator.Advance(kinks ? NextStepEnd(*kinks, integrator, t_limit, &scratch.x, &kink_rate) : t_limit);
    out.rejected_trials = integrator.trials_rejected();
    const double end_margin = held.Margin(end_demand(*taken));
    if (first_off <= taken->t1 || end_margin < 0.0) {
      // A demand left its band inside the step: the step ends where it did, and the input changes
      // branch there.
      if (const std::optional<double> exit = BranchExit(law, held, *taken, first_off, start_margin, end_margin, &scratch)) {
        if (*exit < taken->t1) taken = &integrator.Retake(*exit);
        next_branches = end_demand(*taken);
        switched = true;
      }
    }
    if (!switched) start_margin = end_margin;
    const OdeStep& step = *taken;
    if (options.record) out.trajectory.push_back(step);
    const Eigen::VectorXd& x1 = step.x1;
    if (auto fall = model.FallReason(x1, terrain)) {
      out.kind = StepOutcome::Kind::kFall;
      out.fall_reason = *fall;
      out.t_end = step.t1;
      out.x_end = x1;
      return out;
    }
    // Where the guard became active inside this step (the legs crossed, the apex passed), look at
    // the foot there on the step's interpolant, whatever the guard does by the step's end: a foot
    // below the ground that comes back up within one step has tripped all the same.
    double lo = step.t0;
    if (!model.GuardActive(step.x0) && model.GuardActive(x1)) {
      double hi = step.t1;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (model.GuardActive(step.Interpolate(mid)) ? hi : lo) = mid;
      }
      lo = hi;
      const Eigen::VectorXd x_on = step.Interpolate(lo);
      armed = guard_at(lo, x_on) > 0.0;
      if (!armed && options.scuffing == Scuffing::kFall) {
        out.kind = StepOutcome::Kind::kFall;
        out.fall_reason = "swing foot below the ground when the guard became active (trip)";
        out.t_end = lo;
        out.x_end = x_on;
        return out;
      }
      out.scuffed = out.scuffed || !armed;
    }
    if (model.GuardActive(x1)) {
      const bool above = guard_at(step.t1, x1) > 0.0;
      if (armed && !above) {
        out.kind = StepOutcome::Kind::kImpact;
        LocateRoot(model, clipped_at, rhs, step, guard_at, lo, step.t1, options.guard_tolerance, &scratch, &out);
        out.guard_residual = std::fabs(model.Guard(out.x_end, out.u_end, terrain));
        TrimRecording(options, rhs, &out);
        return out;
      }
      // A foot that scuffed through the ground strikes once it comes down on it from above.
      armed = armed || above;
    }
    if (step.t1 >= t_limit) {
      out.kind = StepOutcome::Kind::kTimeout;
      out.fall_reason = "no impact within " + std::to_string(options.max_duration) + " s";
      out.t_end = step.t1;
      out.x_end = x1;
      return out;
    }
  }
}

}  // namespace rlc

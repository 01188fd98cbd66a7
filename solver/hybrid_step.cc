#include "solver/hybrid_step.h"

#include <cmath>

namespace rlc {
namespace {

// Refines the guard's root in [lo, hi] (times inside the accepted step that starts at step.t0)
// with the Illinois variant of regula falsi, each evaluation a fresh DOPRI5 sub-step from the
// step's start so that the located state is an integrated one.
void LocateImpact(const HybridModel& model, const InputLaw& input, const OdeRhs& rhs,
                  const OdeStep& step, double terrain, double lo, double hi, double tolerance,
                  StepOutcome* out) {
  const auto state_at = [&](double t) {
    return t == step.t0 ? step.x0 : Dopri5Step(rhs, step.t0, step.x0, step.f0, t - step.t0);
  };
  const auto guard_at = [&](double t, const Eigen::VectorXd& x) {
    return model.Guard(x, input(t, x), terrain);
  };
  Eigen::VectorXd x_lo = state_at(lo), x_hi = state_at(hi);
  double g_lo = guard_at(lo, x_lo), g_hi = guard_at(hi, x_hi);
  int side = 0;
  for (int iteration = 0; iteration < 200; ++iteration) {
    if (std::fabs(g_hi) <= tolerance || hi - lo <= 1e-15 * std::max(1.0, std::fabs(hi))) break;
    double t = (g_lo == g_hi) ? 0.5 * (lo + hi) : hi - g_hi * (hi - lo) / (g_hi - g_lo);
    if (!(t > lo && t < hi)) t = 0.5 * (lo + hi);
    const Eigen::VectorXd x = state_at(t);
    const double g = guard_at(t, x);
    if (g > 0.0) {
      lo = t;
      x_lo = x;
      g_lo = g;
      if (side == -1) g_hi *= 0.5;
      side = -1;
    } else {
      hi = t;
      x_hi = x;
      g_hi = g;
      if (side == 1) g_lo *= 0.5;
      side = 1;
    }
  }
  out->t_end = hi;
  out->x_end = x_hi;
  out->u_end = input(hi, x_hi);
  out->guard_residual = std::fabs(guard_at(hi, x_hi));
}

}  // namespace

StepOutcome IntegrateStep(const HybridModel& model, const InputLaw& input, double t0,
                          const Eigen::VectorXd& x0, double terrain, const StepOptions& options) {
  const OdeRhs rhs = [&](double t, const Eigen::VectorXd& x) { return model.Flow(x, input(t, x)); };
  Dopri5Integrator integrator(rhs, options.ode);
  integrator.Reset(t0, x0);
  StepOutcome out;
  const double t_limit = t0 + options.max_duration;
  while (true) {
    const OdeStep& step = integrator.Advance(t_limit);
    if (options.record) out.trajectory.push_back(step);
    const Eigen::VectorXd& x1 = step.x1;
    if (auto fall = model.FallReason(x1, terrain)) {
      out.kind = StepOutcome::Kind::kFall;
      out.fall_reason = *fall;
      out.t_end = step.t1;
      out.x_end = x1;
      return out;
    }
    if (model.GuardActive(x1) && model.Guard(x1, input(step.t1, x1), terrain) <= 0.0) {
      // The guard was reached in this step. If the step began with the guard inactive, find where
      // it became active: a foot already below the ground there has tripped, not struck.
      double lo = step.t0;
      if (!model.GuardActive(step.x0)) {
        double hi = step.t1;
        for (int i = 0; i < 60; ++i) {
          const double mid = 0.5 * (lo + hi);
          (model.GuardActive(step.Interpolate(mid)) ? hi : lo) = mid;
        }
        lo = hi;
        const Eigen::VectorXd x_on = step.Interpolate(lo);
        if (model.Guard(x_on, input(lo, x_on), terrain) <= 0.0) {
          out.kind = StepOutcome::Kind::kFall;
          out.fall_reason = "swing foot below the ground when the guard became active (trip)";
          out.t_end = lo;
          out.x_end = x_on;
          return out;
        }
      }
      out.kind = StepOutcome::Kind::kImpact;
      LocateImpact(model, input, rhs, step, terrain, lo, step.t1, options.guard_tolerance, &out);
      if (options.record) {
        // Trim the last recorded step at the impact so that the trajectory ends on the guard.
        OdeStep& last = out.trajectory.back();
        last.t1 = out.t_end;
        last.x1 = out.x_end;
        last.f1 = rhs(out.t_end, out.x_end);
      }
      return out;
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

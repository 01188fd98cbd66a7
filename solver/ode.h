#pragma once
// Dormand-Prince 5(4) with adaptive steps: the accurate integrator behind the passive-gait search,
// the Riccati sweeps, the rough-terrain simulator and the re-integration checks of solutions.

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include <Eigen/Dense>

namespace rlc {

using OdeRhs = std::function<Eigen::VectorXd(double t, const Eigen::VectorXd& x)>;
// The same right-hand side written into `xdot` (already sized), so that a hot loop allocates
// nothing (the rough-terrain simulator's path).
using OdeRhsInto = std::function<void(double t, const Eigen::VectorXd& x, Eigen::VectorXd& xdot)>;

struct OdeOptions {
  double relative_tolerance = 1e-10;
  double absolute_tolerance = 1e-10;
  double initial_step = 1e-3;
  double max_step = 0.02;
  long max_steps = 200000;
};

// The stages of one DOPRI5 step, kept between steps so that stepping allocates nothing.
struct Dopri5Workspace {
  Eigen::VectorXd k2, k3, k4, k5, k6, k7, stage;
  void Resize(Eigen::Index n);
};

// One explicit DOPRI5 step of size h from (t, x) with f0 = rhs(t, x): x(t + h) into *x1 and, when
// asked, the embedded error estimate and f(t + h, x(t + h)). x1, error and f1 must not alias x, f0
// or the workspace.
void Dopri5Step(const OdeRhsInto& rhs, double t, const Eigen::VectorXd& x, const Eigen::VectorXd& f0,
                double h, Dopri5Workspace* work, Eigen::VectorXd* x1, Eigen::VectorXd* error = nullptr,
                Eigen::VectorXd* f1 = nullptr);

// An accepted step, enough for cubic Hermite interpolation inside it.
struct OdeStep {
  double t0, t1;
  Eigen::VectorXd x0, x1, f0, f1;
  Eigen::VectorXd Interpolate(double t) const;
  void InterpolateInto(double t, Eigen::VectorXd* x) const;  // into storage of the state's size
};

// Adaptive integration that the caller drives one accepted step at a time (so that it can look for
// events, falls or controller switches between steps). `h` works backward too (t_end < t).
class Dopri5Integrator {
 public:
  Dopri5Integrator(const OdeRhs& rhs, OdeOptions options);
  Dopri5Integrator(OdeRhsInto rhs, OdeOptions options);

  void Reset(double t, const Eigen::VectorXd& x);
  // Takes one accepted step, never past t_end. Throws std::runtime_error if the step size
  // underflows or the state stops being finite.
  const OdeStep& Advance(double t_end);
  double t() const { return t_; }
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& f() const { return f_; }  // the right-hand side at (t(), x())
  // The size the next step will try (before it is cut short at the end bound).
  double proposed_step() const { return std::min(std::fabs(h_), options_.max_step); }
  // Trials that failed the error test (or were not finite) since Reset.
  long trials_rejected() const { return rejected_; }

  // Takes the last accepted step again from its start, ending at t_end inside it (where the caller
  // found the right-hand side to change its form), as one step without the error test: a part of
  // an accepted step of a smooth right-hand side errs less than the whole. It replaces the last
  // step; the next step's proposed size stays the whole step's.
  const OdeStep& Retake(double t_end);
  // The right-hand side at the current point again, after the caller changed its form there: the
  // next step's first stage (the last step keeps the derivative it was taken with).
  void Refresh();

  // Integrates to t_end and returns the state there.
  Eigen::VectorXd IntegrateTo(double t_end);

 private:
  OdeRhsInto rhs_;
  OdeOptions options_;
  double t_ = 0.0;
  double h_ = 0.0;
  Eigen::VectorXd x_, f_;
  OdeStep last_;
  Dopri5Workspace work_;
  Eigen::VectorXd x1_, f1_, error_;  // a trial step
  long steps_ = 0;
  long rejected_ = 0;
};

}  // namespace rlc

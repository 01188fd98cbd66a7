#include "solver/ode.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "solver/hermite.h"

namespace rlc {
namespace {
// Dormand & Prince (1980) coefficients; the 5th-order solution is propagated (FSAL).
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                 b6 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;
}  // namespace

void Dopri5Workspace::Resize(Eigen::Index n) {
  for (Eigen::VectorXd* v : {&k2, &k3, &k4, &k5, &k6, &k7, &stage}) v->resize(n);
}

void Dopri5Step(const OdeRhsInto& rhs, double t, const Eigen::VectorXd& x, const Eigen::VectorXd& f0,
                double h, Dopri5Workspace* w, Eigen::VectorXd* x1, Eigen::VectorXd* error,
                Eigen::VectorXd* f1) {
  if (w->stage.size() != x.size()) w->Resize(x.size());
  const Eigen::VectorXd& k1 = f0;
  Eigen::VectorXd &k2 = w->k2, &k3 = w->k3, &k4 = w->k4, &k5 = w->k5, &k6 = w->k6, &k7 = w->k7;
  Eigen::VectorXd& stage = w->stage;
  stage = x + h * a21 * k1;
  rhs(t + c2 * h, stage, k2);
  stage = x + h * (a31 * k1 + a32 * k2);
  rhs(t + c3 * h, stage, k3);
  stage = x + h * (a41 * k1 + a42 * k2 + a43 * k3);
  rhs(t + c4 * h, stage, k4);
  stage = x + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4);
  rhs(t + c5 * h, stage, k5);
  stage = x + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5);
  rhs(t + h, stage, k6);
  *x1 = x + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6);
  if (error || f1) {
    rhs(t + h, *x1, k7);
    if (error) *error = h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7);
    if (f1) *f1 = k7;
  }
}

Eigen::VectorXd OdeStep::Interpolate(double t) const {
  Eigen::VectorXd x(x0.size());
  InterpolateInto(t, &x);
  return x;
}

void OdeStep::InterpolateInto(double t, Eigen::VectorXd* x) const {
  const double h = t1 - t0;
  if (h == 0.0) {
    *x = x0;
    return;
  }
  x->resize(x0.size());
  HermiteInto(HermiteWeightsAt((t - t0) / h, h), x0.data(), f0.data(), x1.data(), f1.data(), x0.size(), x->data());
}

Dopri5Integrator::Dopri5Integrator(const OdeRhs& rhs, OdeOptions options)
    : Dopri5Integrator([rhs](double t, const Eigen::VectorXd& x, Eigen::VectorXd& xdot) { xdot = rhs(t, x); },
                       options) {}

Dopri5Integrator::Dopri5Integrator(OdeRhsInto rhs, OdeOptions options)
    : rhs_(std::move(rhs)), options_(options) {}

void Dopri5Integrator::Reset(double t, const Eigen::VectorXd& x) {
  t_ = t;
  x_ = x;
  f_.resize(x.size());
  rhs_(t, x_, f_);
  h_ = options_.initial_step;
  steps_ = 0;
  rejected_ = 0;
}

const OdeStep& Dopri5Integrator::Advance(double t_end) {
  const double direction = t_end >= t_ ? 1.0 : -1.0;
  // Copies into storage sized by an earlier step: no allocation once running.
  const auto accept = [this](double t1, const Eigen::VectorXd& x1, const Eigen::VectorXd& f1) {
    last_.t0 = t_;
    last_.t1 = t1;
    last_.x0 = x_;
    last_.f0 = f_;
    last_.x1 = x1;
    last_.f1 = f1;
  };
  for (int attempt = 0;; ++attempt) {
    const double remaining = std::fabs(t_end - t_);
    double h = std::min({std::fabs(h_), options_.max_step, remaining});
    if (h <= 1e-14 * std::max(1.0, std::fabs(t_))) {
      if (remaining <= 1e-14 * std::max(1.0, std::fabs(t_))) {
        // Within rounding of the end: arrive there without a step.
        accept(t_end, x_, f_);
        t_ = t_end;
        return last_;
      }
      throw std::runtime_error("ODE step size underflow at t = " + std::to_string(t_));
    }
    Dopri5Step(rhs_, t_, x_, f_, direction * h, &work_, &x1_, &error_, &f1_);
    const Eigen::VectorXd& x1 = x1_;
    const Eigen::VectorXd& error = error_;
    double norm = 0.0;
    for (Eigen::Index i = 0; i < x_.size(); ++i) {
      const double scale = options_.absolute_tolerance +
                           options_.relative_tolerance * std::max(std::fabs(x_[i]), std::fabs(x1[i]));
      norm += (error[i] / scale) * (error[i] / scale);
    }
    norm = std::sqrt(norm / static_cast<double>(x_.size()));
    if (!std::isfinite(norm)) {
      if (attempt > 60) throw std::runtime_error("ODE state is not finite at t = " + std::to_string(t_));
      h_ = h * 0.2;
      ++rejected_;
      continue;
    }
    const double factor = norm == 0.0 ? 5.0 : std::clamp(0.9 * std::pow(norm, -0.2), 0.2, 5.0);
    if (norm <= 1.0) {
      const bool reached_end = h == remaining;
      accept(reached_end ? t_end : t_ + direction * h, x1_, f1_);
      t_ = last_.t1;
      x_ = x1_;
      f_ = f1_;
      // Do not let the final, shortened step shrink the controller's step size.
      if (!reached_end || factor > 1.0) h_ = h * factor;
      if (++steps_ > options_.max_steps) {
        throw std::runtime_error("ODE exceeded " + std::to_string(options_.max_steps) + " steps");
      }
      return last_;
    }
    h_ = h * factor;
    ++rejected_;
  }
}

const OdeStep& Dopri5Integrator::Retake(double t_end) {
  if (!(t_end > last_.t0 && t_end <= last_.t1)) throw std::logic_error("Retake outside the last step");
  Dopri5Step(rhs_, last_.t0, last_.x0, last_.f0, t_end - last_.t0, &work_, &x1_, nullptr, &f1_);
  last_.t1 = t_end;
  last_.x1 = x1_;
  last_.f1 = f1_;
  t_ = t_end;
  x_ = x1_;
  f_ = f1_;
  return last_;
}

void Dopri5Integrator::Refresh() { rhs_(t_, x_, f_); }

Eigen::VectorXd Dopri5Integrator::IntegrateTo(double t_end) {
  while (t_ != t_end) Advance(t_end);
  return x_;
}

}  // namespace rlc

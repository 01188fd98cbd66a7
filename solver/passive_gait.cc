#include "solver/passive_gait.h"

#include "common/json_reader.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rlc {
namespace {

InputLaw GaitInputLaw(const HybridModel& model, double terrain) {
  const Eigen::VectorXd u = model.GaitInput(terrain);
  return [u](double, const Eigen::VectorXd&) { return u; };
}

}  // namespace

Eigen::VectorXd ReturnMap(const HybridModel& model, const Eigen::VectorXd& post_impact,
                          double terrain, const StepOptions& options, double* period) {
  const InputLaw input = GaitInputLaw(model, terrain);
  const StepOutcome step = IntegrateStep(model, input, 0.0, post_impact, terrain, options);
  if (step.kind != StepOutcome::Kind::kImpact) {
    throw std::runtime_error("the passive step did not reach the guard: " + step.fall_reason);
  }
  if (period) *period = step.t_end;
  return model.Reset(step.x_end, step.u_end);
}

Eigen::VectorXd PassiveGaitGuess(const HybridModel& model, double terrain) {
  return model.GaitGuess(terrain);
}

PassiveGait FindPassiveGait(const HybridModel& model, double terrain, const Eigen::VectorXd& guess,
                            const PassiveGaitOptions& options) {
  const int n = model.num_states();
  PassiveGait gait;
  gait.terrain = terrain;
  Eigen::VectorXd x = guess;
  const auto residual_of = [&](const Eigen::VectorXd& state) {
    return Eigen::VectorXd(ReturnMap(model, state, terrain, options.step) - state);
  };
  const auto jacobian_of = [&](const Eigen::VectorXd& state) {
    Eigen::MatrixXd J(n, n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd plus = state, minus = state;
      const double h = options.finite_difference_step * std::max(1.0, std::fabs(state[j]));
      plus[j] += h;
      minus[j] -= h;
      J.col(j) = (ReturnMap(model, plus, terrain, options.step) -
                  ReturnMap(model, minus, terrain, options.step)) / (2 * h);
    }
    return J;
  };
  Eigen::VectorXd r = residual_of(x);
  for (gait.iterations = 0; gait.iterations < options.max_iterations; ++gait.iterations) {
    if (r.norm() < options.tolerance) break;
    const Eigen::MatrixXd J = jacobian_of(x);
    // Minimum-norm least squares: a conserved quantity (the SLIP's energy) makes J - I singular,
    // with a family of fixed points; the step then stays on the guess's level.
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J - Eigen::MatrixXd::Identity(n, n));
    cod.setThreshold(1e-7);
    const Eigen::VectorXd dx = cod.solve(-r);
    // Backtracking: accept the first step length that reduces the residual.
    double alpha = 1.0;
    bool improved = false;
    for (int k = 0; k < 12 && !improved; ++k, alpha *= 0.5) {
      try {
        const Eigen::VectorXd candidate = x + alpha * dx;
        const Eigen::VectorXd r_candidate = residual_of(candidate);
        if (r_candidate.norm() < r.norm()) {
          x = candidate;
          r = r_candidate;
          improved = true;
        }
      } catch (const std::runtime_error&) {
        // The trial step fell; try a shorter one.
      }
    }
    if (!improved) break;
  }
  gait.residual = r.norm();
  if (!(gait.residual < options.tolerance)) {
    throw std::runtime_error("no passive gait found on terrain " + FormatNumber(terrain) +
                             ": Newton stopped after " + std::to_string(gait.iterations) +
                             " iterations with |P(x) - x| = " + FormatNumber(gait.residual));
  }
  gait.post_impact_state = x;
  ReturnMap(model, x, terrain, options.step, &gait.period);
  gait.return_map_jacobian = jacobian_of(x);
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(gait.return_map_jacobian);
  for (Eigen::Index i = 0; i < eig.eigenvalues().size(); ++i) {
    gait.return_map_eigenvalues.push_back(eig.eigenvalues()[i]);
  }
  std::sort(gait.return_map_eigenvalues.begin(), gait.return_map_eigenvalues.end(),
            [](const auto& a, const auto& b) { return std::abs(a) > std::abs(b); });
  // A unit eigenvalue to rounding (a conserved quantity) is neutral, not stable.
  gait.stable = std::abs(gait.return_map_eigenvalues.front()) < 1.0 - 1e-6;
  return gait;
}

Tape PassiveTape(const HybridModel& model, const PassiveGait& gait, double margin_before,
                 double margin_after) {
  const Eigen::VectorXd gait_u = model.GaitInput(gait.terrain);
  const OdeRhs rhs = [&](double, const Eigen::VectorXd& x) { return model.Flow(x, gait_u); };
  OdeOptions ode{1e-11, 1e-11, 1e-3, 0.01, 200000};

  // The cycle itself, recorded.
  StepOptions step_options{ode, 5.0, true, 1e-13};
  const StepOutcome cycle =
      IntegrateStep(model, [&](double, const Eigen::VectorXd&) { return gait_u; }, 0.0,
                    gait.post_impact_state, gait.terrain, step_options);
  if (cycle.kind != StepOutcome::Kind::kImpact) {
    throw std::runtime_error("the passive cycle did not reach its impact: " + cycle.fall_reason);
  }

  std::vector<double> times;
  std::vector<Eigen::VectorXd> states;
  // Before p0: integrate backward and store in reverse.
  {
    Dopri5Integrator back(rhs, ode);
    back.Reset(0.0, gait.post_impact_state);
    std::vector<std::pair<double, Eigen::VectorXd>> before;
    while (back.t() > -margin_before) {
      const OdeStep& s = back.Advance(-margin_before);
      before.emplace_back(s.t1, s.x1);
    }
    for (auto it = before.rbegin(); it != before.rend(); ++it) {
      times.push_back(it->first);
      states.push_back(it->second);
    }
  }
  Tape tape;
  tape.post_impact_knot = static_cast<int>(times.size());
  times.push_back(0.0);
  states.push_back(gait.post_impact_state);
  for (const OdeStep& s : cycle.trajectory) {
    if (s.t1 <= times.back()) continue;
    times.push_back(s.t1);
    states.push_back(s.x1);
  }
  tape.pre_impact_knot = static_cast<int>(times.size()) - 1;
  // After c0: continue the flow through the guard.
  {
    Dopri5Integrator forward(rhs, ode);
    forward.Reset(cycle.t_end, cycle.x_end);
    const double stop = cycle.t_end + margin_after;
    while (forward.t() < stop) {
      const OdeStep& s = forward.Advance(stop);
      times.push_back(s.t1);
      states.push_back(s.x1);
    }
  }
  const double t0 = times.front();
  for (std::size_t i = 0; i < times.size(); ++i) {
    tape.t.push_back(times[i] - t0);
    tape.x.push_back(states[i]);
    tape.xdot.push_back(model.Flow(states[i], gait_u));
    tape.u.push_back(gait_u);
  }
  tape.ComputePhases(model);
  return tape;
}

Tape ExtendedTape(const HybridModel& model, const Tape& cycle, double margin_before, double margin_after) {
  const OdeOptions ode{1e-11, 1e-11, 1e-3, 0.01, 200000};
  const auto integrate = [&](const Eigen::VectorXd& x0, const Eigen::VectorXd& u, double from, double to) {
    const OdeRhs rhs = [&](double, const Eigen::VectorXd& x) { return model.Flow(x, u); };
    Dopri5Integrator integrator(rhs, ode);
    integrator.Reset(from, x0);
    std::vector<std::pair<double, Eigen::VectorXd>> out;
    // A powered gait with its inputs held soon stops moving forward: the tape ends where its phase
    // would stop advancing (away from the cycle), since projections need a monotone phase.
    const double sign = to > from ? 1.0 : -1.0;
    double last_phase = model.Phase(x0);
    while (sign * (to - integrator.t()) > 0.0) {
      const OdeStep& s = integrator.Advance(to);
      const double phase = model.Phase(s.x1);
      if (!(sign * (phase - last_phase) > 0.0)) break;
      last_phase = phase;
      out.emplace_back(s.t1, s.x1);
    }
    return out;
  };
  const std::vector<std::pair<double, Eigen::VectorXd>> before =
      integrate(cycle.x.front(), cycle.u.front(), cycle.t.front(), cycle.t.front() - margin_before);
  const std::vector<std::pair<double, Eigen::VectorXd>> after =
      integrate(cycle.x.back(), cycle.u.back(), cycle.t.back(), cycle.t.back() + margin_after);
  Tape tape;
  const auto add = [&](double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    tape.t.push_back(t);
    tape.x.push_back(x);
    tape.u.push_back(u);
    tape.xdot.push_back(model.Flow(x, u));
  };
  for (auto it = before.rbegin(); it != before.rend(); ++it) add(it->first, it->second, cycle.u.front());
  tape.post_impact_knot = static_cast<int>(tape.t.size());
  for (int k = 0; k < cycle.size(); ++k) add(cycle.t[k], cycle.x[k], cycle.u[k]);
  tape.pre_impact_knot = static_cast<int>(tape.t.size()) - 1;
  for (const auto& [t, x] : after) add(t, x, cycle.u.back());
  const double t0 = tape.t.front();
  for (double& t : tape.t) t -= t0;
  tape.ComputePhases(model);
  return tape;
}

}  // namespace rlc

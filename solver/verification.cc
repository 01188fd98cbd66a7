#include "solver/verification.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <iterator>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "common/json_reader.h"
#include "solver/hybrid_step.h"
#include "solver/periodic_lqr.h"
#include "solver/simulator.h"

namespace rlc {
namespace {

const OdeOptions kAccurate{1e-11, 1e-11, 1e-4, 0.005, 400000};
// Sweeps of the periodic LQR: 1e-10 integration leaves ~1e-8 noise, ample for a 1 % comparison.
const PeriodicLqrOptions kSweeps{400, 1e-7, OdeOptions{1e-10, 1e-10, 1e-3, 0.02, 200000}, {}};

// The sweeps started from the solved tape's own S(p0) where it is positive semidefinite (to
// rounding: eigenvalues down to -1e-10 of the largest) and Q positive definite: a tape whose S is
// the periodic solution is confirmed in a few sweeps, where from Q it takes 13 (the paper's
// example). One that is not moves off it to the fixed point that Q reaches, the only semidefinite
// one when Q is definite. With a state Q does not weigh (the SLIP's) there can be several, and the
// check is against the one Q reaches; an indefinite S could lead the backward Riccati elsewhere.
// Both start from Q.
PeriodicLqrOptions SweepsFrom(const Tape& tape, const Eigen::MatrixXd& Q) {
  PeriodicLqrOptions options = kSweeps;
  if (!tape.has_cost_to_go()) return options;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> weights(0.5 * (Q + Q.transpose()), Eigen::EigenvaluesOnly);
  if (weights.info() != Eigen::Success || !(weights.eigenvalues().minCoeff() > 0.0)) return options;
  const Eigen::MatrixXd S = 0.5 * (tape.S[tape.post_impact_knot] + tape.S[tape.post_impact_knot].transpose());
  if (!S.allFinite()) return options;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(S, Eigen::EigenvaluesOnly);
  if (eigen.info() == Eigen::Success && eigen.eigenvalues().minCoeff() >= -1e-10 * eigen.eigenvalues().maxCoeff()) {
    options.start = S;
  }
  return options;
}

InputLaw OpenLoop(const Tape& tape) {
  return [&tape](double t, const Eigen::VectorXd&) { return tape.Input(t); };
}

}  // namespace

Tape ReintegratedTape(const Problem& problem, const Tape& tape, double* feedback_correction, int* riccati_sweeps) {
  const HybridModel& model = *problem.model;
  // Forward along the tape, the tape's own LQR feedback holds the integration to it: an open-loop
  // unstable robot (a five-link biped's torso) would otherwise amplify the collocation's small
  // error by the cycle's instability, and the check would measure the robot, not the tape. The
  // feedback's largest correction, relative to the input limits, says how consistent the tape is
  // (VerdictTolerances::feedback_correction). Backward (the short margin before the post-impact
  // knot) and past the tape's end, open loop: feedback is unstable in reverse time.
  const TrackingController controller(model, tape, problem.lqr.R, TrackingIndex::kTime);
  const InputLaw open_loop = OpenLoop(tape);
  const Eigen::VectorXd range = (model.input_upper() - model.input_lower()).cwiseMax(1e-12);
  double largest_correction = 0.0;
  const double t_p0 = tape.t[tape.post_impact_knot];
  const InputLaw input = [&](double t, const Eigen::VectorXd& x) -> Eigen::VectorXd {
    if (t <= t_p0 || t >= tape.end()) return open_loop(t, x);
    Eigen::VectorXd u = controller.Input(t, x);
    largest_correction = std::max(largest_correction, ((u - tape.Input(t)).cwiseQuotient(range)).cwiseAbs().maxCoeff());
    return u;
  };
  const OdeRhs rhs = [&](double t, const Eigen::VectorXd& x) { return model.Flow(x, input(t, x)); };
  const Eigen::VectorXd& x_p0 = tape.x[tape.post_impact_knot];

  std::vector<std::pair<double, Eigen::VectorXd>> points;
  {
    Dopri5Integrator back(rhs, kAccurate);
    back.Reset(t_p0, x_p0);
    while (back.t() > tape.start()) {
      const OdeStep& s = back.Advance(tape.start());
      points.emplace_back(s.t1, s.x1);
    }
    std::reverse(points.begin(), points.end());
  }
  Tape out;
  out.post_impact_knot = static_cast<int>(points.size());
  points.emplace_back(t_p0, x_p0);
  StepOptions step_options{kAccurate, 3.0 * (tape.end() - tape.start()), true, 1e-13};
  const StepOutcome cycle = IntegrateStep(model, input, t_p0, x_p0, problem.terrain_nominal, step_options);
  if (cycle.kind != StepOutcome::Kind::kImpact) {
    throw std::runtime_error("re-integrating the tape's controls, the nominal step did not reach its impact: " +
                             cycle.fall_reason);
  }
  for (const OdeStep& s : cycle.trajectory) {
    if (s.t1 > points.back().first) points.emplace_back(s.t1, s.x1);
  }
  out.pre_impact_knot = static_cast<int>(points.size()) - 1;
  // Past the impact, to a little beyond the tape's end (its last input held) so that the latest
  // sample's impact, which the collocated tape puts on its last knot, is reached.
  const double stop = tape.end() + 0.25 * (cycle.t_end - t_p0);
  Dopri5Integrator forward(rhs, kAccurate);
  forward.Reset(cycle.t_end, cycle.x_end);
  while (forward.t() < stop) {
    const OdeStep& s = forward.Advance(stop);
    points.emplace_back(s.t1, s.x1);
  }
  // Past the impact the continued flow may turn back; keep the part whose phase still advances.
  std::size_t keep = out.pre_impact_knot + 1;
  while (keep < points.size() && model.Phase(points[keep].second) > model.Phase(points[keep - 1].second)) ++keep;
  points.resize(keep);
  const double t_c0 = points[out.pre_impact_knot].first;
  // The tape's own knots join the integrator's, their states interpolated on the integrated
  // solution, so that the linear input between knots is the tape's exactly (a guard that depends
  // on the input, like the SLIP's, sees the same law).
  Tape integrated;
  for (const auto& [t, x] : points) {
    integrated.t.push_back(t);
    integrated.x.push_back(x);
    integrated.u.push_back(input(t, x));
    integrated.xdot.push_back(model.Flow(x, integrated.u.back()));
  }
  for (const double t : tape.t) {
    if (t <= points.front().first || t >= points.back().first) continue;
    const auto it = std::lower_bound(points.begin(), points.end(), t,
                                     [](const auto& p, double time) { return p.first < time; });
    if (std::fabs(it->first - t) < 1e-12 || std::fabs(std::prev(it)->first - t) < 1e-12) continue;
    points.emplace(it, t, integrated.State(t));
  }
  for (const auto& [t, x] : points) {
    if (t == t_p0) out.post_impact_knot = static_cast<int>(out.t.size());
    if (t == t_c0) out.pre_impact_knot = static_cast<int>(out.t.size());
    out.t.push_back(t);
    out.x.push_back(x);
    out.u.push_back(input(t, x));
    out.xdot.push_back(model.Flow(x, out.u.back()));
  }
  out.ComputePhases(model);
  if (feedback_correction) *feedback_correction = largest_correction;
  const PeriodicLqrReport lqr = SolvePeriodicLqr(model, problem.terrain_nominal, problem.lqr, &out, SweepsFrom(tape, problem.lqr.Q));
  if (riccati_sweeps) *riccati_sweeps = lqr.sweeps;
  return out;
}

Verification VerifySolution(const Problem& problem, const CycleLayout& layout, const Tape& tape) {
  const HybridModel& model = *problem.model;
  Verification v;

  // S against an independent sweep along the same Hermite tape. It needs nothing of the
  // re-integration, so it runs beside it: the two periodic LQRs are most of the check's time (a
  // warm start's wall time is a fifth verification). async | deferred: where no thread can be
  // started it runs at get(), in this one.
  Tape swept = tape;
  std::future<int> sweeps = std::async(std::launch::async | std::launch::deferred, [&] {
    return SolvePeriodicLqr(model, problem.terrain_nominal, problem.lqr, &swept, SweepsFrom(tape, problem.lqr.Q)).sweeps;
  });

  // Closure across the nominal impact.
  const Tape integrated = ReintegratedTape(problem, tape, &v.feedback_correction, &v.reintegrated_riccati_sweeps);
  const int c0 = integrated.pre_impact_knot;
  const Eigen::VectorXd x_post = model.Reset(integrated.x[c0], integrated.u[c0]);
  v.closure_error = (x_post - tape.x[tape.post_impact_knot]).cwiseAbs().maxCoeff();
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(x_post.size());
  for (const Eigen::VectorXd& x : tape.x) scale = scale.cwiseMax(x.cwiseAbs());
  v.closure_scaled = (x_post - tape.x[tape.post_impact_knot]).cwiseAbs().cwiseQuotient(scale).maxCoeff();
  v.integrated_period = integrated.t[c0] - integrated.t[integrated.post_impact_knot];

  v.riccati_sweeps = sweeps.get();
  for (int k = 0; k <= tape.pre_impact_knot; ++k) {
    const double d = (tape.S[k] - swept.S[k]).norm() / std::max(1e-12, swept.S[k].norm());
    v.riccati_sweep_difference = std::max(v.riccati_sweep_difference, d);
  }

  // Each sample on the re-integrated tape.
  for (const CycleSample& s : layout.samples) {
    // A foot that grazes the ground where the guard becomes active (the program's clearance
    // constraint active there, met to its tolerance) strikes at the guard's next zero from above;
    // the verdict judges how far below the ground it was.
    const GuardStrike strike = FindGuardStrike(model, integrated, integrated.post_impact_knot + 1, s.value);
    v.guards_at_activation.push_back(strike.guard_at_activation);
    const double t_c = strike.time;
    const Eigen::VectorXd x_minus = integrated.State(t_c);
    const Eigen::VectorXd post = model.Reset(x_minus, integrated.Input(t_c));
    const double tau = integrated.TimeOfPhase(model, model.Phase(post));
    const Eigen::VectorXd e = post - integrated.State(tau);
    const double cost = e.dot(integrated.CostToGo(tau) * e);
    v.integrated_costs.push_back(cost);
    v.integrated_expected_cost += s.probability * cost;
    if (s.probability > 0.0) v.integrated_worst_cost = std::max(v.integrated_worst_cost, cost);
  }
  switch (problem.objective) {
    case Objective::kExpectedCostToGo: v.integrated_objective = v.integrated_expected_cost; break;
    case Objective::kWorstCaseCostToGo: v.integrated_objective = v.integrated_worst_cost; break;
    case Objective::kEffort: {
      // Linear controls: the integral is exact on the knots; recompute it on the integrated times.
      double sum = 0.0;
      for (int k = integrated.post_impact_knot; k < c0; ++k) {
        const double dt = integrated.t[k + 1] - integrated.t[k];
        const Eigen::VectorXd& a = integrated.u[k];
        const Eigen::VectorXd& b = integrated.u[k + 1];
        sum += dt * (a.squaredNorm() + a.dot(b) + b.squaredNorm()) / 3.0;
      }
      v.integrated_objective = sum;
      break;
    }
  }
  return v;
}

}  // namespace rlc

namespace rlc {

std::vector<std::string> Verdict::FailedChecks() const {
  std::vector<std::string> out;
  for (const VerdictCheck& c : checks) {
    if (!c.passed) out.push_back(c.name);
  }
  return out;
}

std::string Verdict::Explanation() const {
  if (status == "solved") return "";
  if (status == "failed") return "the solve failed: Ipopt status " + convergence;
  std::string out = "the solve is unverified: Ipopt converged (" + convergence + "), but";
  bool first = true;
  for (const VerdictCheck& c : checks) {
    if (c.passed) continue;
    out += (first ? " " : "; ") + c.detail;
    first = false;
  }
  return out;
}

Verdict JudgeSolve(const SolveReport& report, const Verification* verification,
                   const std::string& verification_error, const VerdictTolerances& tolerances) {
  Verdict v;
  v.convergence = report.ipopt.status_name;
  const auto check = [&](const std::string& name, double value, double tolerance, bool passed,
                         const std::string& what) {
    v.checks.push_back({name, value, tolerance, passed,
                        passed ? "" : what + " " + FormatNumber(value) + " (tolerance " + FormatNumber(tolerance) + ")"});
  };
  check("constraint_violation", report.largest_violation.relative, tolerances.constraint_violation,
        report.largest_violation.relative <= tolerances.constraint_violation,
        "the largest constraint violation (" + report.largest_violation.description + ") is, relative,");
  check("cost_to_go_definite", report.smallest_cost_to_go_eigenvalue, -tolerances.cost_to_go_eigenvalue,
        report.smallest_cost_to_go_eigenvalue >= -tolerances.cost_to_go_eigenvalue,
        "S is indefinite (a periodic Riccati solution that is not the LQR cost-to-go; knot " +
            std::to_string(report.smallest_cost_to_go_eigenvalue_knot) + "): its smallest eigenvalue over its largest is");
  if (report.ipopt.converged) {
    const double allowed_curvature =
        2.0 * (tolerances.negative_curvature * std::fabs(report.objective) + 1e-9 * std::fabs(report.initial_objective));
    if (report.second_order) {
      const SecondOrderCheck& c = *report.second_order;
      check("second_order", c.most_negative_curvature, -allowed_curvature, c.most_negative_curvature >= -allowed_curvature,
            "the solution is a saddle of the program, not a minimum: the Lagrangian's Hessian curves down in " +
                std::to_string(c.NegativeCurvature()) +
                " directions along the active constraints, its most negative curvature (scaled program) is");
    } else {
      v.checks.push_back({"second_order", 0.0, -allowed_curvature, false,
                          "the KKT matrix at the solution could not be factorised: " +
                              (report.second_order_error.empty() ? std::string("not computed") : report.second_order_error)});
    }
  }
  if (!verification) {
    v.checks.push_back({"reintegration", 0.0, 0.0, false, "re-integrating the solution failed: " + verification_error});
  } else {
    check("closure", verification->closure_scaled, tolerances.closure,
          verification->closure_scaled <= tolerances.closure,
          "the re-integrated tape does not close across the impact: closure error (each state over its scale)");
    const double gap = std::fabs(report.objective - verification->integrated_objective);
    const double scale = std::max(std::fabs(report.objective), std::fabs(verification->integrated_objective));
    const double allowed = tolerances.objective_gap * scale + 1e-9 * std::fabs(report.initial_objective);
    check("objective_gap", scale > 0 ? gap / scale : 0.0, tolerances.objective_gap, gap <= allowed,
          "the collocated and re-integrated objectives differ (" + FormatNumber(report.objective) + " against " +
              FormatNumber(verification->integrated_objective) + "), relative");
    check("feedback_correction", verification->feedback_correction, tolerances.feedback_correction,
          verification->feedback_correction <= tolerances.feedback_correction,
          "the re-integration needed feedback to follow the tape (the tape does not obey the dynamics): its largest correction over the input range is");
    const std::vector<double>& guards = verification->guards_at_activation;
    const auto lowest = std::min_element(guards.begin(), guards.end());
    const double lowest_guard = lowest == guards.end() ? 0.0 : *lowest;
    check("clearance_at_activation", lowest_guard, -tolerances.clearance_at_activation,
          lowest_guard >= -tolerances.clearance_at_activation,
          "where its guard becomes active (the compass gait's legs cross), the re-integrated foot is below the "
          "ground of sample " + std::to_string(lowest - guards.begin()) + ": its guard there is");
    check("riccati_sweep", verification->riccati_sweep_difference, tolerances.riccati_sweep,
          verification->riccati_sweep_difference <= tolerances.riccati_sweep,
          "S differs from the independent Riccati sweep by, relative,");
  }
  if (!report.ipopt.converged) {
    v.status = "failed";
  } else {
    v.status = v.FailedChecks().empty() ? "solved" : "unverified";
  }
  return v;
}

nlohmann::json VerdictJson(const Verdict& verdict) {
  nlohmann::json checks = nlohmann::json::array();
  for (const VerdictCheck& c : verdict.checks) {
    checks.push_back({{"name", c.name}, {"value", c.value}, {"tolerance", c.tolerance}, {"passed", c.passed}});
  }
  return {{"status", verdict.status},
          {"convergence", verdict.convergence},
          {"failed_checks", verdict.FailedChecks()},
          {"checks", checks}};
}

}  // namespace rlc

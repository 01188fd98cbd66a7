#include "solver/nominal_gait.h"

#include <stdexcept>

#include "common/json_reader.h"
#include "solver/collocation.h"
#include "solver/collocation_point.h"
#include "solver/cost_blocks.h"
#include "solver/nlp.h"
#include "solver/step_blocks.h"

namespace rlc {

NominalGait FindNominalGait(const Problem& problem, const ProgressCallback& progress) {
  const HybridModel& model = *problem.model;
  const NominalGaitSettings& settings = problem.initial_guess.nominal;
  const int nx = model.num_states(), nu = model.num_inputs(), n = nx / 2;
  const int M = settings.knots;
  const double period = settings.step_duration, dt = period / M;
  const double h0 = problem.terrain_nominal;

  // The guess: from the relabelled posture to the pre-impact one at constant rates (an impact at
  // rest only relabels the coordinates), no input.
  Eigen::VectorXd pre(nx);
  pre << settings.pre_impact_posture, Eigen::VectorXd::Zero(n);
  const Eigen::VectorXd post_posture = model.Reset(pre, Eigen::VectorXd::Zero(nu)).head(n);
  const Eigen::VectorXd rate = (settings.pre_impact_posture - post_posture) / period;

  NlpProblem nlp;
  const auto constant = [](int size, double value) { return Eigen::VectorXd::Constant(size, value); };
  const VariableSet x = nlp.AddVariables("x", nx * (M + 1), constant(nx * (M + 1), -kInfinity),
                                         constant(nx * (M + 1), kInfinity), 1.0, nx);
  const Eigen::VectorXd mid = 0.5 * (model.input_lower() + model.input_upper());
  const double keep = 1.0 - problem.transcription.input_headroom;
  Eigen::VectorXd u_lo(nu * (M + 1)), u_hi(nu * (M + 1));
  for (int k = 0; k <= M; ++k) {
    u_lo.segment(k * nu, nu) = mid + keep * (model.input_lower() - mid);
    u_hi.segment(k * nu, nu) = mid + keep * (model.input_upper() - mid);
  }
  const double u_scale = std::max(model.input_lower().cwiseAbs().maxCoeff(), model.input_upper().cwiseAbs().maxCoeff());
  const VariableSet u = nlp.AddVariables("u", nu * (M + 1), u_lo, u_hi, u_scale > 0 ? u_scale : 1.0, nu);
  const VariableSet x_mid = nlp.AddVariables("x_mid", nx * M, constant(nx * M, -kInfinity), constant(nx * M, kInfinity), 1.0, nx);
  // One duration for every segment, held at the guess's (the step's period is the user's).
  const VariableSet duration = nlp.AddVariables("dt", 1, constant(1, dt), constant(1, dt), dt);
  const VariableSet post = nlp.AddVariables("x_post", nx, constant(nx, -kInfinity), constant(nx, kInfinity), 1.0, nx);
  const auto X = [&](int k) { return VariableGroup{x.offset + nx * k, nx}; };
  const auto U = [&](int k) { return VariableGroup{u.offset + nu * k, nu}; };
  const auto XM = [&](int i) { return VariableGroup{x_mid.offset + nx * i, nx}; };
  const VariableGroup DT{duration.offset, 1}, POST{post.offset, nx};

  std::vector<CollocationPoint*> knots, mids;
  for (int k = 0; k <= M; ++k) {
    knots.push_back(nlp.AddShared(std::make_unique<CollocationPoint>(model, nullptr, X(k), std::vector<VariableGroup>{U(k)},
                                                                     VariableGroup{})));
  }
  for (int i = 0; i < M; ++i) {
    mids.push_back(nlp.AddShared(std::make_unique<CollocationPoint>(
        model, nullptr, XM(i), std::vector<VariableGroup>{U(i), U(i + 1)}, VariableGroup{})));
  }
  for (int i = 0; i < M; ++i) {
    nlp.AddConstraint(StateCollocation(model, i, {X(i), U(i), X(i + 1), U(i + 1), XM(i), DT}, {knots[i], knots[i + 1], mids[i]}));
    nlp.AddConstraint(PhaseAdvance(model, problem.transcription.min_phase_advance, i, X(i), X(i + 1)));
    nlp.AddCost(Effort(nu, i, U(i), U(i + 1), DT), 1.0);
  }
  nlp.AddConstraint(ImpactGuard(model, h0, "the nominal terrain", X(M), U(M)));
  nlp.AddConstraint(ImpactReset(model, "the nominal terrain", POST, X(M), U(M)));
  nlp.AddConstraint(Periodicity(model, POST, X(0)));
  nlp.AddConstraint(PhaseAt(model, model.Phase(pre), "at the impact (the guess's)", X(M)));
  // The guard armed half-way, and the swing foot above the nominal ground from its lift-off (or,
  // for a robot that cannot lift it, as the compass gait, from there) to the impact.
  const int armed = M / 2;
  nlp.AddConstraint(ActivationKnot(model, armed, X(armed)));
  const int clear_from = settings.clearance_from_lift_off ? 0 : armed;
  for (int j = clear_from; j < M; ++j) {
    if (j > clear_from) nlp.AddConstraint(KnotClearance(model, h0, 0.0, "knot " + std::to_string(j), X(j), U(j)));
    nlp.AddConstraint(MidpointClearance(model, h0, 0.0, "segment " + std::to_string(j), XM(j), U(j), U(j + 1)));
  }
  nlp.Finalize();

  Eigen::VectorXd z = Eigen::VectorXd::Zero(nlp.num_variables());
  for (int k = 0; k <= M; ++k) {
    z.segment(X(k).offset, n) = post_posture + (settings.pre_impact_posture - post_posture) * (static_cast<double>(k) / M);
    z.segment(X(k).offset + n, n) = rate;
  }
  for (int i = 0; i < M; ++i) z.segment(XM(i).offset, nx) = 0.5 * (z.segment(X(i).offset, nx) + z.segment(X(i + 1).offset, nx));
  z[DT.offset] = dt;
  z.segment(POST.offset, nx) = z.segment(X(0).offset, nx);
  nlp.SetInitial(z);

  IpoptOptions options;
  options.max_iterations = settings.max_iterations;
  options.tolerance = problem.solver.tolerance;
  options.max_cpu_seconds = problem.solver.max_cpu_seconds;
  NominalGait gait;
  gait.ipopt = SolveNlp(nlp, options, progress);
  nlp.Evaluate(gait.ipopt.x.data());
  const NlpProblem::Violation worst = nlp.LargestViolation();
  gait.largest_violation = worst.relative;
  gait.largest_violation_row = worst.description;
  if (!gait.ipopt.converged || worst.relative > NlpProblem::kFeasibleViolation) {
    throw std::runtime_error("the nominal stage found no periodic gait from the guess (Ipopt status " +
                             gait.ipopt.status_name + ", largest violation " + FormatNumber(worst.relative) + " at " +
                             worst.description + "); reshape initial_guess's pre_impact_posture or step_duration");
  }
  const Eigen::VectorXd& s = gait.ipopt.x;
  for (int k = 0; k <= M; ++k) {
    gait.tape.t.push_back(k * dt);
    gait.tape.x.push_back(s.segment(X(k).offset, nx));
    gait.tape.u.push_back(s.segment(U(k).offset, nu));
    gait.tape.xdot.push_back(model.Flow(gait.tape.x.back(), gait.tape.u.back()));
  }
  gait.tape.post_impact_knot = 0;
  gait.tape.pre_impact_knot = M;
  gait.post_impact_state = s.segment(POST.offset, nx);
  gait.period = period;
  gait.effort = nlp.objective();
  if (const auto fault = model.ImpactFault(gait.tape.x.back(), gait.tape.u.back())) {
    throw std::runtime_error("the nominal stage's gait has an impact that cannot happen (" + *fault +
                             "); reshape initial_guess's pre_impact_posture");
  }
  return gait;
}

}  // namespace rlc

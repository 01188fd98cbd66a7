#include "solver/robust_cycle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "common/json_reader.h"
#include "solver/collocation.h"
#include "solver/cost_blocks.h"
#include "solver/periodic_lqr.h"
#include "solver/step_blocks.h"

namespace rlc {
namespace {

std::unique_ptr<NlpBlock> Scaled(std::unique_ptr<NlpBlock> block, double scale) {
  block->SetScale(scale);
  return block;
}

}  // namespace

RobustCycleProgram::RobustCycleProgram(const Problem& problem, const CycleLayout& layout,
                                       const CycleIterate& initial)
    : problem_(problem), layout_(layout) {
  transcription_ = std::make_unique<Transcription>(problem, layout, initial, &nlp_);
  AddCollocationPoints();
  AddDynamics();
  AddCostToGo();
  AddImpacts();
  AddClearance();
  AddObjective();
  nlp_.Finalize();

  // The starting point, moved into the variable bounds (shared durations start at their mean),
  // with its midpoints made consistent with the moved knots.
  const HybridModel& model = *problem.model;
  const TranscriptionOptions& opt = problem.transcription;
  CycleIterate start = initial;
  const Transcription& t = *transcription_;
  for (int first = 0; first < layout.knots;) {
    int last = first;
    while (last + 1 < layout.knots && t.duration(last + 1)[0] == t.duration(first)[0]) ++last;
    double sum = 0.0;
    for (int i = first; i <= last; ++i) sum += start.dt[i];
    for (int i = first; i <= last; ++i) start.dt[i] = sum / (last - first + 1);
    first = last + 1;
  }
  for (auto& u : start.u) u = model.ClipInput(u);
  for (int i = 0; i < layout.knots; ++i) start.dt[i] = std::clamp(start.dt[i], t.min_duration(i), opt.max_duration);
  SetMidpoints(model, problem.lqr, layout, &start);
  nlp_.SetInitial(Pack(start));
}

void RobustCycleProgram::AddCollocationPoints() {
  const HybridModel& model = *problem_.model;
  const Transcription& t = *transcription_;
  const int c0 = layout_.pre_impact_knot();
  for (int k = 0; k <= layout_.knots; ++k) {
    // Knots up to c0 end or start a segment whose S is collocated.
    knot_points_.push_back(nlp_.AddShared(std::make_unique<CollocationPoint>(
        model, &problem_.lqr, t.state(k), std::vector<VariableGroup>{t.input(k)},
        k <= c0 ? t.cost_to_go(k) : VariableGroup{})));
  }
  for (int i = 0; i < layout_.knots; ++i) {
    mid_points_.push_back(nlp_.AddShared(std::make_unique<CollocationPoint>(
        model, &problem_.lqr, t.midpoint_state(i), std::vector<VariableGroup>{t.input(i), t.input(i + 1)},
        layout_.collocates_cost_to_go(i) ? t.midpoint_cost_to_go(i) : VariableGroup{})));
  }
}

void RobustCycleProgram::AddDynamics() {
  const HybridModel& model = *problem_.model;
  const TranscriptionOptions& opt = problem_.transcription;
  const Transcription& t = *transcription_;
  const int N = layout_.knots;
  for (int i = 0; i < N; ++i) {
    const SegmentVariables v{t.state(i), t.input(i), t.state(i + 1), t.input(i + 1), t.midpoint_state(i), t.duration(i)};
    nlp_.AddConstraint(StateCollocation(model, i, v, {knot_points_[i], knot_points_[i + 1], mid_points_[i]}));
    nlp_.AddConstraint(PhaseAdvance(model, opt.min_phase_advance, i, t.state(i), t.state(i + 1)));
    if (i + 1 < N && opt.max_duration_ratio < 1e3 && t.duration(i)[0] != t.duration(i + 1)[0]) {
      // Two segments between samples' knots last in the ratio of the samples' terrain gaps (to
      // first order): unequal gaps (Gauss-Legendre nodes, the nominal added between two samples)
      // would otherwise make the plain bound infeasible. Gaps equal to rounding keep it plain.
      const double gap0 = layout_.SampleGap(i), gap1 = layout_.SampleGap(i + 1);
      const double expected = gap0 > 0.0 && gap1 > 0.0 ? GapRatio(gap1, gap0) : 1.0;
      nlp_.AddConstraint(Scaled(DurationRatio(opt.max_duration_ratio, i, t.duration(i), t.duration(i + 1), expected),
                                t.duration_scale()));
    }
  }
}

void RobustCycleProgram::AddCostToGo() {
  const HybridModel& model = *problem_.model;
  const Transcription& t = *transcription_;
  const double s_scale = t.cost_to_go_scale();
  for (int i = 0; i < layout_.knots; ++i) {
    if (layout_.collocates_cost_to_go(i)) {
      const SegmentVariables v{t.state(i), t.input(i), t.state(i + 1), t.input(i + 1), t.midpoint_state(i), t.duration(i)};
      nlp_.AddConstraint(Scaled(RiccatiCollocation(model, i, v, t.cost_to_go(i), t.cost_to_go(i + 1),
                                                   t.midpoint_cost_to_go(i),
                                                   {knot_points_[i], knot_points_[i + 1], mid_points_[i]}),
                                s_scale));
    } else {
      nlp_.AddConstraint(Scaled(HoldCostToGo(model.num_states(), i, t.cost_to_go(i), t.cost_to_go(i + 1)), s_scale));
    }
  }
  const int p0 = layout_.post_impact_knot(), c0 = layout_.pre_impact_knot();
  const JumpVariables jump{t.state(c0), t.input(c0), t.input(c0 - 1), t.duration(c0 - 1),
                           t.state(p0), t.input(p0), t.cost_to_go(c0), t.cost_to_go(p0)};
  nlp_.AddConstraint(Scaled(JumpRiccati(model, problem_.terrain_nominal, problem_.lqr.discount, jump), s_scale));
}

void RobustCycleProgram::AddImpacts() {
  const HybridModel& model = *problem_.model;
  const Transcription& t = *transcription_;
  for (int n = 0; n < static_cast<int>(layout_.samples.size()); ++n) {
    const CycleSample& s = layout_.samples[n];
    const int c = s.pre_impact_knot;
    nlp_.AddConstraint(ImpactGuard(model, s.value, SampleName(n), t.state(c), t.input(c)));
    nlp_.AddConstraint(ImpactReset(model, SampleName(n), t.post_impact(n), t.state(c), t.input(c)));
    if (s.nominal) {
      nlp_.AddConstraint(Periodicity(model, t.post_impact(n), t.state(s.projected_knot)));
    } else {
      nlp_.AddConstraint(Projection(model, SampleName(n), t.post_impact(n), t.state(s.projected_knot)));
    }
  }
}

void RobustCycleProgram::AddClearance() {
  const HybridModel& model = *problem_.model;
  const TranscriptionOptions& opt = problem_.transcription;
  const Transcription& t = *transcription_;
  if (layout_.activation_knot >= 0) {
    nlp_.AddConstraint(ActivationKnot(model, layout_.activation_knot, t.state(layout_.activation_knot)));
  }
  if (!opt.clearance) return;
  // Eq. (6): before its own impact knot no sample's guard is reached. The margin applies in
  // mid-swing, up to the segment before the first impact knot (where every guard must still be
  // able to fall to zero).
  const int first_pre = layout_.first_pre_impact_knot();
  for (int n = 0; n < static_cast<int>(layout_.samples.size()); ++n) {
    const CycleSample& s = layout_.samples[n];
    for (int j = layout_.clearance_start; j < s.pre_impact_knot; ++j) {
      const double margin = j < first_pre - 1 ? opt.clearance_margin : 0.0;
      nlp_.AddConstraint(KnotClearance(model, s.value, margin, SampleName(n) + ", knot " + std::to_string(j),
                                       t.state(j), t.input(j)));
      nlp_.AddConstraint(MidpointClearance(model, s.value, margin, SampleName(n) + ", segment " + std::to_string(j),
                                           t.midpoint_state(j), t.input(j), t.input(j + 1)));
    }
  }
}

void RobustCycleProgram::AddObjective() {
  const int nx = problem_.model->num_states(), nu = problem_.model->num_inputs();
  const Transcription& t = *transcription_;
  const int K = static_cast<int>(layout_.samples.size());
  switch (problem_.objective) {
    case Objective::kExpectedCostToGo:
      for (int n = 0; n < K; ++n) {
        const CycleSample& s = layout_.samples[n];
        if (s.probability > 0.0) {
          nlp_.AddCost(SampleCost(nx, SampleName(n), t.post_impact(n), t.state(s.projected_knot),
                                  t.cost_to_go(s.projected_knot)),
                       s.probability);
        }
      }
      break;
    case Objective::kWorstCaseCostToGo:
      nlp_.AddCost(LinearCost("worst-case cost-to-go", t.worst_case_bound()), 1.0);
      for (int n = 0; n < K; ++n) {
        const CycleSample& s = layout_.samples[n];
        if (s.probability > 0.0) {
          nlp_.AddConstraint(EpigraphBound(nx, SampleName(n), t.worst_case_bound(), t.post_impact(n),
                                           t.state(s.projected_knot), t.cost_to_go(s.projected_knot)));
        }
      }
      break;
    case Objective::kEffort:
      for (int i = layout_.post_impact_knot(); i < layout_.pre_impact_knot(); ++i) {
        nlp_.AddCost(Effort(nu, i, t.input(i), t.input(i + 1), t.duration(i)), 1.0);
      }
      break;
  }
}

std::string RobustCycleProgram::SampleName(int n) const {
  return "sample " + std::to_string(n) + " (terrain " +
         std::to_string(problem_.TerrainFromSi(layout_.samples[n].value)) + " " + problem_.terrain_unit + ")";
}

std::vector<double> RobustCycleProgram::SampleCosts(const CycleIterate& it) const {
  std::vector<double> costs;
  for (std::size_t n = 0; n < layout_.samples.size(); ++n) {
    const int p = layout_.samples[n].projected_knot;
    costs.push_back(SampleCostValue(it.post_impact[n], it.x[p], it.S[p]));
  }
  return costs;
}

double RobustCycleProgram::Objective(const CycleIterate& it) const {
  const std::vector<double> costs = SampleCosts(it);
  switch (problem_.objective) {
    case Objective::kExpectedCostToGo: {
      double sum = 0.0;
      for (std::size_t n = 0; n < costs.size(); ++n) sum += layout_.samples[n].probability * costs[n];
      return sum;
    }
    case Objective::kWorstCaseCostToGo: {
      double worst = 0.0;
      for (std::size_t n = 0; n < costs.size(); ++n) {
        if (layout_.samples[n].probability > 0.0) worst = std::max(worst, costs[n]);
      }
      return worst;
    }
    case Objective::kEffort: {
      double sum = 0.0;
      for (int i = layout_.post_impact_knot(); i < layout_.pre_impact_knot(); ++i) {
        const Eigen::VectorXd& a = it.u[i];
        const Eigen::VectorXd& b = it.u[i + 1];
        sum += it.dt[i] * (a.squaredNorm() + a.dot(b) + b.squaredNorm()) / 3.0;
      }
      return sum;
    }
  }
  return 0.0;
}

Tape TapeOf(const HybridModel& model, const LqrWeights& lqr, const CycleLayout& layout, const CycleIterate& it) {
  Tape tape;
  double t = 0.0;
  for (int k = 0; k <= layout.knots; ++k) {
    tape.t.push_back(t);
    if (k < layout.knots) t += it.dt[k];
    tape.x.push_back(it.x[k]);
    tape.u.push_back(it.u[k]);
    tape.xdot.push_back(model.Flow(it.x[k], it.u[k]));
    tape.S.push_back(it.S[k]);
  }
  tape.post_impact_knot = layout.post_impact_knot();
  tape.pre_impact_knot = layout.pre_impact_knot();
  AttachRiccatiRates(model, lqr.Q, lqr.R, &tape);
  // Phases only where they advance: a failed solve's iterate may not, and must still be reported.
  try {
    tape.ComputePhases(model);
  } catch (const std::runtime_error&) {
  }
  return tape;
}

std::string MeshGradingShortfall(const Problem& problem, const CycleLayout& layout, const CycleIterate& start) {
  const TranscriptionOptions& opt = problem.transcription;
  const int K = static_cast<int>(layout.samples.size());
  const int first = K - 1, last = layout.first_pre_impact_knot() - 1;  // the body's first and last segments
  if (opt.durations != Durations::kFree || opt.max_duration_ratio >= 1e3 || K < 2 || last < first ||
      static_cast<int>(start.dt.size()) != layout.knots) {
    return "";
  }
  const double before = start.dt[first - 1], after = start.dt[last + 1];
  double body = 0.0;
  for (int i = first; i <= last; ++i) body += start.dt[i];
  // The longest the body's `segments` can last in all, each within `ratio` of its neighbour.
  const auto reach = [&](int segments, double ratio) {
    double sum = 0.0;
    for (int j = 0; j < segments; ++j) {
      sum += std::min({before * std::pow(ratio, j + 1), after * std::pow(ratio, segments - j), opt.max_duration});
    }
    return sum;
  };
  const int segments = last - first + 1;
  if (reach(segments, opt.max_duration_ratio) >= body) return "";
  const auto ms = [](double seconds) { return FormatNumber(std::round(1e4 * seconds) / 10.0) + " ms"; };
  int more = 0;
  while (more < 10000 && reach(segments + more, opt.max_duration_ratio) < body) ++more;
  std::string out = "likely because the samples' segments are short (" + ms(std::min(before, after)) +
                    " at the initial guess) and the body's " + std::to_string(segments) +
                    " segments, each within max_duration_ratio " + FormatNumber(opt.max_duration_ratio) +
                    " of the next, span at most " + ms(reach(segments, opt.max_duration_ratio)) +
                    " of its " + ms(body) + ": try /transcription/knots >= " +
                    std::to_string(layout.knots + more);
  // A ratio helps only while max_duration leaves the body room (reach saturates at it).
  double low = opt.max_duration_ratio, high = 10.0;
  if (reach(segments, high) < body) return out;
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (low + high);
    if (reach(segments, mid) >= body) {
      high = mid;
    } else {
      low = mid;
    }
  }
  return out + " or /transcription/max_duration_ratio >= " + FormatNumber(std::ceil(100.0 * high) / 100.0);
}

double SmallestRelativeEigenvalue(const std::vector<Eigen::MatrixXd>& S, int* knot) {
  std::vector<double> smallest(S.size());
  double largest = 0.0;
  for (std::size_t k = 0; k < S.size(); ++k) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(S[k], Eigen::EigenvaluesOnly);
    smallest[k] = eigen.eigenvalues().minCoeff();
    largest = std::max(largest, eigen.eigenvalues().cwiseAbs().maxCoeff());
  }
  double relative = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < S.size(); ++k) {
    const double r = smallest[k] / std::max(largest, std::numeric_limits<double>::min());
    if (r < relative) {
      relative = r;
      if (knot) *knot = static_cast<int>(k);
    }
  }
  return relative;
}

namespace {

// One mesh of the solve: the program built from `initial` on `layout` and solved.
// The KKT matrix's inertia is checked on the problem's own mesh (`last_mesh`) only.
SolveReport SolveOnMesh(const Problem& problem, CycleLayout layout, CycleIterate initial, const Multipliers& warm,
                        bool start_near_solution, bool last_mesh, const ProgressCallback& progress) {
  SolveReport report;
  report.layout = std::move(layout);
  report.initial = std::move(initial);
  RobustCycleProgram program(problem, report.layout, report.initial);
  report.initial_objective = program.Objective(report.initial);
  report.initial_sample_costs = program.SampleCosts(report.initial);
  IpoptOptions options;
  options.max_iterations = problem.solver.max_iterations;
  options.tolerance = problem.solver.tolerance;
  options.max_cpu_seconds = problem.solver.max_cpu_seconds;
  options.hessian_approximation = problem.solver.hessian == Hessian::kExact ? "exact" : "limited-memory";
  options.start_near_solution = start_near_solution;
  options.extra = problem.solver.ipopt;
  NlpProblem& nlp = program.nlp();
  report.ipopt = SolveNlp(nlp, options, progress, warm);
  report.evaluation_seconds = nlp.evaluation_seconds();
  report.evaluations = nlp.evaluations();
  report.hessian_seconds = nlp.hessian_seconds();
  report.hessian_evaluations = nlp.hessian_evaluations();
  report.num_variables = nlp.num_variables();
  report.num_constraints = nlp.num_constraints();
  report.num_jacobian_entries = nlp.num_jacobian_entries();
  report.num_hessian_entries = problem.solver.hessian == Hessian::kExact ? nlp.num_hessian_entries() : 0;
  report.solution = program.Unpack(report.ipopt.x);
  nlp.Evaluate(report.ipopt.x.data());
  report.largest_violation = nlp.LargestViolation();
  report.objective = program.Objective(report.solution);
  report.sample_costs = program.SampleCosts(report.solution);
  // The diagonal bounds on S keep most solves on the stabilising branch but cannot exclude every
  // indefinite periodic solution, which the objective rewards (a negative cost-to-go).
  report.smallest_cost_to_go_eigenvalue =
      SmallestRelativeEigenvalue(report.solution.S, &report.smallest_cost_to_go_eigenvalue_knot);
  report.cost_to_go_definite = report.smallest_cost_to_go_eigenvalue >= -kIndefiniteCostToGo;
  if (report.ipopt.converged && last_mesh) {
    // Ipopt's bounds as it relaxed them (options.extra may set bound_relax_factor, constr_viol_tol).
    BoundRelaxation relaxation;
    relaxation.factor = options.extra.value("bound_relax_factor", relaxation.factor);
    relaxation.cap = options.extra.value("constr_viol_tol", options.tolerance);
    try {
      report.second_order = CheckSecondOrder(nlp, report.ipopt.x, report.ipopt.multipliers, relaxation);
    } catch (const std::runtime_error& e) {
      report.second_order_error = e.what();
    }
  }
  report.success = report.ipopt.converged && report.largest_violation.relative <= NlpProblem::kFeasibleViolation && report.cost_to_go_definite;
  return report;
}

// The problem's own starting point, on its own mesh.
CycleIterate ProblemInitialGuess(const Problem& problem, const ProgressCallback& progress, CycleLayout* layout,
                                 Multipliers* warm) {
  switch (problem.initial_guess.type) {
    case InitialGuessType::kResult: return ResultInitialGuess(problem, problem.initial_guess.result, layout, warm);
    case InitialGuessType::kNominalGait: return NominalGaitInitialGuess(problem, progress, layout);
    case InitialGuessType::kPassive: break;
  }
  return PassiveInitialGuess(problem, layout);
}

// Iterations and times counted on from the meshes solved before, so that progress reads as one
// solve (a later mesh's iteration 0 is its start, the last mesh's end: not streamed twice);
// *stopped is set when the caller stops it (a cancelled solve solves no further mesh).
ProgressCallback Continued(const ProgressCallback& progress, int iterations_before, double seconds_before, bool* stopped) {
  if (!progress) return progress;
  return [=](const IterationProgress& p) {
    if (iterations_before > 0 && p.iteration == 0) return true;
    IterationProgress q = p;
    q.iteration += iterations_before;
    q.elapsed_seconds += seconds_before;
    const bool go_on = progress(q);
    if (!go_on) *stopped = true;
    return go_on;
  };
}

}  // namespace

int SolveReport::TotalIterations() const {
  int total = ipopt.iterations;
  for (const MeshStage& stage : coarser_meshes) total += stage.iterations;
  return total;
}

double SolveReport::TotalSeconds() const {
  double total = ipopt.seconds;
  for (const MeshStage& stage : coarser_meshes) total += stage.seconds;
  return total;
}

SolveReport SolveRobustCycle(const Problem& problem, const ProgressCallback& progress) {
  // Mesh refinement: the coarser meshes first, each solution starting the next mesh; the problem's
  // own starting point is used on the first mesh (and again on the next after a mesh that failed).
  std::vector<MeshStage> stages;
  std::optional<SolveReport> solved;  // the last coarser mesh, when it succeeded
  int iterations = 0, evaluations = 0, hessian_evaluations = 0;
  double seconds = 0.0, evaluation_seconds = 0.0, hessian_seconds = 0.0;
  // A warm start is already a solution: it starts the problem's own mesh.
  std::vector<int> meshes;
  if (problem.initial_guess.type != InitialGuessType::kResult) meshes = problem.transcription.mesh_refinement;
  meshes.push_back(problem.transcription.knots);
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    Problem on_mesh = problem;
    on_mesh.transcription.knots = meshes[m];
    on_mesh.transcription.mesh_refinement.clear();
    on_mesh.solver.max_cpu_seconds = std::max(problem.solver.max_cpu_seconds - seconds, 1e-3);
    bool stopped = false;
    const ProgressCallback continued = Continued(progress, iterations, seconds, &stopped);
    CycleLayout layout;
    Multipliers warm;
    CycleIterate initial;
    if (solved) {
      initial = RefinedInitialGuess(on_mesh, solved->layout, TapeOf(*problem.model, problem.lqr, solved->layout, solved->solution),
                                    solved->solution.post_impact, &layout);
    } else {
      initial = ProblemInitialGuess(on_mesh, continued, &layout, &warm);
    }
    // A result, or a coarser mesh's solution: SolveNlp takes the near-solution settings where it
    // cannot take multipliers of the program's size.
    const bool near_solution = solved || on_mesh.initial_guess.type == InitialGuessType::kResult;
    SolveReport report =
        SolveOnMesh(on_mesh, std::move(layout), std::move(initial), warm, near_solution, m + 1 == meshes.size(), continued);
    // Stopped by the caller, or out of time: no further mesh.
    const bool out_of_time = report.ipopt.status_name == "maximum_cpu_time_exceeded";
    if (m + 1 == meshes.size() || stopped || out_of_time) {
      report.evaluation_seconds += evaluation_seconds;
      report.evaluations += evaluations;
      report.hessian_seconds += hessian_seconds;
      report.hessian_evaluations += hessian_evaluations;
      report.coarser_meshes = std::move(stages);
      return report;
    }
    evaluation_seconds += report.evaluation_seconds;
    evaluations += report.evaluations;
    hessian_seconds += report.hessian_seconds;
    hessian_evaluations += report.hessian_evaluations;
    stages.push_back(MeshStage{meshes[m], report.ipopt.iterations, report.ipopt.seconds, report.ipopt.status_name,
                               report.objective, report.success});
    iterations += report.ipopt.iterations;
    seconds += report.ipopt.seconds;
    if (report.success) {
      solved = std::move(report);
    } else {
      solved.reset();
    }
  }
  throw std::logic_error("unreachable: the problem's own mesh is always solved");
}

}  // namespace rlc

#pragma once
// The robust limit cycle program of the paper (section II-C, eqs. 7-21), transcribed for any
// registered model and solved with Ipopt (exact Hessian of the Lagrangian by default).
//
// The layout of knots and samples is in solver/cycle_layout.h, the variables in
// solver/transcription.h, the starting points in solver/initial_guess.h, the blocks in
// solver/collocation.h (dynamics and cost-to-go), solver/step_blocks.h (impacts, jump, clearance)
// and solver/cost_blocks.h (objectives).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "solver/collocation_point.h"
#include "solver/cycle_layout.h"
#include "solver/initial_guess.h"
#include "solver/ipopt_solver.h"
#include "solver/nlp.h"
#include "solver/problem.h"
#include "solver/second_order.h"
#include "solver/tape.h"
#include "solver/transcription.h"

namespace rlc {

// The transcribed program over a fixed layout, built by named steps.
class RobustCycleProgram {
 public:
  RobustCycleProgram(const Problem& problem, const CycleLayout& layout, const CycleIterate& initial);

  NlpProblem& nlp() { return nlp_; }
  const NlpProblem& nlp() const { return nlp_; }
  const CycleLayout& layout() const { return layout_; }
  const Transcription& transcription() const { return *transcription_; }
  Eigen::VectorXd Pack(const CycleIterate& iterate) const { return transcription_->Pack(iterate); }
  CycleIterate Unpack(const Eigen::VectorXd& z) const { return transcription_->Unpack(z); }
  // Per-sample costs (x+ - x_p)' S_p (x+ - x_p) at an iterate.
  std::vector<double> SampleCosts(const CycleIterate& iterate) const;
  // The objective at an iterate, in the problem's own terms.
  double Objective(const CycleIterate& iterate) const;

 private:
  // The flow at every knot and midpoint, shared by the segments' blocks.
  void AddCollocationPoints();
  // Eqs. (8)-(11) per segment, and phase advance and duration ratios.
  void AddDynamics();
  // Eqs. (12)-(15) up to c0, S held after it, and the jump (eq. 20).
  void AddCostToGo();
  // Eqs. (16)-(19) per sample.
  void AddImpacts();
  // Eq. (6) with its margin, and the guard's activation knot.
  void AddClearance();
  void AddObjective();
  std::string SampleName(int sample) const;

  const Problem& problem_;
  CycleLayout layout_;
  NlpProblem nlp_;
  std::unique_ptr<Transcription> transcription_;
  std::vector<CollocationPoint*> knot_points_, mid_points_;
};

// The solution as a tape (t from 0 at knot 0, xdot = f at the knots, S as solved, its rate from
// the Riccati equation up to c0 and zero after).
Tape TapeOf(const HybridModel& model, const LqrWeights& lqr, const CycleLayout& layout, const CycleIterate& iterate);

// A coarser mesh solved first (TranscriptionOptions::mesh_refinement).
struct MeshStage {
  int knots = 0;
  int iterations = 0;
  double seconds = 0.0;
  std::string status;  // Ipopt's
  double objective = 0.0;
  bool success = false;  // as SolveReport::success; only a success starts the next mesh
};

struct SolveReport {
  IpoptOutcome ipopt;
  CycleLayout layout;
  CycleIterate initial, solution;
  double initial_objective = 0.0;
  double objective = 0.0;
  std::vector<double> sample_costs;
  std::vector<double> initial_sample_costs;  // at the initial guess
  NlpProblem::Violation largest_violation;
  // The smallest eigenvalue of S over the knots, relative to the largest (the LQR cost-to-go is
  // positive semidefinite), and its knot.
  double smallest_cost_to_go_eigenvalue = 0.0;
  int smallest_cost_to_go_eigenvalue_knot = 0;
  bool cost_to_go_definite = false;  // smallest_cost_to_go_eigenvalue >= -kIndefiniteCostToGo
  // The KKT matrix's inertia at the solution: a local minimum or a saddle (CheckSecondOrder).
  // Empty where it was not computed (a solve that did not converge) or its factorisation failed
  // (second_order_error says why).
  std::optional<SecondOrderCheck> second_order;
  std::string second_order_error;
  bool success = false;  // Ipopt converged, constraints hold (NlpProblem::kFeasibleViolation), S definite
  double evaluation_seconds = 0.0;  // inside the program's own evaluations (rows, Jacobian)
  int evaluations = 0;
  double hessian_seconds = 0.0;     // inside the Hessian's evaluations
  int hessian_evaluations = 0;
  int num_variables = 0, num_constraints = 0, num_jacobian_entries = 0, num_hessian_entries = 0;
  // Everything above is the problem's own mesh, but for the evaluation and Hessian counts and
  // times, which are totals over every mesh; these are the coarser ones solved before it.
  std::vector<MeshStage> coarser_meshes;
  int TotalIterations() const;  // over every mesh
  double TotalSeconds() const;
};

// A periodic solution of the Riccati equation with an eigenvalue below -kIndefiniteCostToGo times
// S's largest is indefinite: not the stabilising solution (the LQR cost-to-go), whatever Ipopt
// says. Far above the constraints' own error (1e-5 of Q) and far below what indefinite solutions
// show (BENCHMARKS.md, "Warm starts along a sweep").
inline constexpr double kIndefiniteCostToGo = 1e-4;

// The smallest eigenvalue of the symmetric matrices S[k] relative to the largest magnitude of any
// (+inf for none), and in *knot (if given) the k where it is.
double SmallestRelativeEigenvalue(const std::vector<Eigen::MatrixXd>& S, int* knot);

// A likely reason for an infeasible program, or "" when there is none: with free durations, the
// body's segments (between the last sample's projection and the first sample's impact) are
// graded by at most max_duration_ratio from the samples' segments next to them, which many close
// samples make short; at `start` (the initial guess) they then cannot span the body's duration.
// Names the knots, and the ratio, that would give them room.
std::string MeshGradingShortfall(const Problem& problem, const CycleLayout& layout, const CycleIterate& start);

// Builds the program from the problem's initial guess and solves it; with mesh refinement, on each
// coarser mesh first. `progress` sees every Ipopt iteration and may stop the solve: then no
// further mesh is solved, and the report is the stopped mesh's.
SolveReport SolveRobustCycle(const Problem& problem, const ProgressCallback& progress);

}  // namespace rlc

#pragma once
// The robust limit cycle program of the paper (section II-C, eqs. 7-21), transcribed for any
// registered model and solved with Ipopt.
//
// Tape layout (DESIGN section 3): knots 0..N hold, in order, the projected knots p_n of the K
// samples (ordered by the phase of their post-impact states; the nominal's p0 among them), the body
// of the cycle, and the pre-impact knots c_n (ordered by impact time; c0 among them), each group on
// consecutive knots. The nominal terrain is always one of the samples (with probability 0 when the
// sample rule does not produce it), because its impact closes the cycle.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/ipopt_solver.h"
#include "solver/nlp.h"
#include "solver/problem.h"
#include "solver/tape.h"

namespace rlc {

struct CycleSample {
  double value = 0.0;        // terrain, SI
  double probability = 0.0;
  bool nominal = false;
  int pre_impact_knot = 0;   // c_n
  int projected_knot = 0;    // p_n
};

// A point of the program: everything the decision variables hold, in plain numbers.
struct CycleIterate {
  std::vector<Eigen::VectorXd> x, u;  // knots 0..N
  std::vector<double> dt;             // intervals 0..N-1
  std::vector<Eigen::MatrixXd> S;     // knots 0..N, full symmetric
  std::vector<Eigen::VectorXd> post_impact;  // per sample
};

struct CycleLayout {
  int knots = 0;  // N
  std::vector<CycleSample> samples;
  int nominal_sample = 0;
  int post_impact_knot() const { return samples[nominal_sample].projected_knot; }
  int pre_impact_knot() const { return samples[nominal_sample].pre_impact_knot; }
  int first_pre_impact_knot() const;
  // The knot where the guard's activation crosses zero (the compass gait's legs cross), or -1 when
  // the cycle needs none; the clearance constraints start there.
  int activation_knot = -1;
  int clearance_start = 0;
};

// The samples of the problem's terrain, with the nominal added when missing; unordered knots.
std::vector<CycleSample> MakeSamples(const Problem& problem);

// The initial guess from the passive cycle, extended on both sides to cover every sample (this
// also fixes the layout's knot indices). Throws std::runtime_error when the passive cycle does not
// reach some sample's guard.
CycleIterate PassiveInitialGuess(const Problem& problem, CycleLayout* layout);
// A warm start from a previous result with the same number of knots and samples; its multipliers,
// when it carries them for a program of the same size, go to `multipliers`.
CycleIterate ResultInitialGuess(const Problem& problem, const nlohmann::json& result,
                                CycleLayout* layout, Multipliers* multipliers);

// The transcribed program over a fixed layout.
class RobustCycleProgram {
 public:
  RobustCycleProgram(const Problem& problem, const CycleLayout& layout, const CycleIterate& initial);

  NlpProblem& nlp() { return nlp_; }
  const NlpProblem& nlp() const { return nlp_; }
  const CycleLayout& layout() const { return layout_; }
  Eigen::VectorXd Pack(const CycleIterate& iterate) const;
  CycleIterate Unpack(const Eigen::VectorXd& z) const;
  // Per-sample costs (x+ - x_p)' S_p (x+ - x_p) at an iterate.
  std::vector<double> SampleCosts(const CycleIterate& iterate) const;
  // The objective at an iterate, in the problem's own terms.
  double Objective(const CycleIterate& iterate) const;

 private:
  // The duration variable of interval i (several intervals share one with uniform_body).
  int DurationIndex(int interval) const { return dt_.offset + duration_of_interval_[interval]; }

  const Problem& problem_;
  CycleLayout layout_;
  std::vector<int> duration_of_interval_;
  NlpProblem nlp_;
  VariableSet x_, u_, dt_, S_, post_, epigraph_;
};

// The solution as a tape (t from 0 at knot 0, xdot = f at the knots, S as solved, its rate from
// the Riccati equation up to c0 and zero after).
Tape TapeOf(const HybridModel& model, const LqrWeights& lqr, const CycleLayout& layout,
            const CycleIterate& iterate);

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
  bool success = false;  // Ipopt converged, constraints hold (relative 1e-5), S definite
  double evaluation_seconds = 0.0;  // inside the program's own evaluations
  int evaluations = 0;
  int num_variables = 0, num_constraints = 0, num_jacobian_entries = 0;
};

// A periodic solution of the Riccati equation with an eigenvalue below -kIndefiniteCostToGo times
// S's largest is indefinite: not the stabilising solution (the LQR cost-to-go), whatever Ipopt
// says. Far above the constraints' own error (1e-5 of Q) and far below what indefinite solutions
// show (BENCHMARKS.md, "Warm starts along a sweep").
inline constexpr double kIndefiniteCostToGo = 1e-4;

// The smallest eigenvalue of the symmetric matrices S[k] relative to the largest magnitude of any
// (+inf for none), and in *knot (if given) the k where it is.
double SmallestRelativeEigenvalue(const std::vector<Eigen::MatrixXd>& S, int* knot);

// Builds the program from the problem's initial guess and solves it. `progress` sees every Ipopt
// iteration and may stop the solve.
SolveReport SolveRobustCycle(const Problem& problem, const ProgressCallback& progress);

}  // namespace rlc

// The collocation program of the paper (eqs. 7-21): its Jacobian against finite differences, and
// the paper's compass gait result as an integration test checked by independent re-integration.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "common/json_reader.h"
#include "solver/gait_reference.h"
#include "solver/periodic_lqr.h"
#include "solver/problem.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"
#include "solver/simulator.h"
#include "solver/verification.h"
#include "test_support.h"

namespace rlc {
namespace {

nlohmann::json PaperProblem() {
  return ParseJsonText(test_support::ReadSourceFile("examples/compass_gait_robust.json"));
}

// A small instance: 12 intervals, 3 samples on [4, 6] degrees.
nlohmann::json SmallProblem() {
  nlohmann::json p = PaperProblem();
  p["transcription"]["knots"] = 12;
  p["terrain"]["distribution"] = {{"type", "uniform"}, {"low", 4.0}, {"high", 6.0}};
  p["terrain"]["samples"] = {{"count", 3}, {"rule", "equally_spaced"}};
  return p;
}

// Dense Jacobian of the program's constraints at z by central differences.
Eigen::MatrixXd FiniteDifferenceJacobian(NlpProblem& nlp, const Eigen::VectorXd& z, Eigen::VectorXd* grad) {
  const int n = nlp.num_variables();
  Eigen::MatrixXd J(nlp.num_constraints(), n);
  grad->resize(n);
  for (int j = 0; j < n; ++j) {
    const double h = 1e-6 * std::max(1.0, std::fabs(z[j]));
    Eigen::VectorXd plus = z, minus = z;
    plus[j] += h;
    minus[j] -= h;
    nlp.Evaluate(plus.data());
    const Eigen::VectorXd g_plus = nlp.constraints();
    const double f_plus = nlp.objective();
    nlp.Evaluate(minus.data());
    J.col(j) = (g_plus - nlp.constraints()) / (2 * h);
    (*grad)[j] = (f_plus - nlp.objective()) / (2 * h);
  }
  return J;
}

Eigen::MatrixXd DenseJacobian(NlpProblem& nlp, const Eigen::VectorXd& z) {
  nlp.Evaluate(z.data());
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(nlp.num_constraints(), nlp.num_variables());
  for (int k = 0; k < nlp.num_jacobian_entries(); ++k) {
    J(nlp.jacobian_rows()[k], nlp.jacobian_cols()[k]) += nlp.jacobian_values()[k];
  }
  return J;
}

void ExpectJacobianMatches(NlpProblem& nlp, const Eigen::VectorXd& z) {
  Eigen::VectorXd fd_grad;
  const Eigen::MatrixXd fd = FiniteDifferenceJacobian(nlp, z, &fd_grad);
  const Eigen::MatrixXd ad = DenseJacobian(nlp, z);
  const Eigen::VectorXd ad_grad = nlp.gradient();
  // The declared structure: every nonzero of the finite-difference Jacobian lies inside it.
  Eigen::MatrixXi in_pattern = Eigen::MatrixXi::Zero(ad.rows(), ad.cols());
  for (int k = 0; k < nlp.num_jacobian_entries(); ++k) in_pattern(nlp.jacobian_rows()[k], nlp.jacobian_cols()[k]) = 1;
  int checked = 0;
  for (int r = 0; r < ad.rows(); ++r) {
    for (int c = 0; c < ad.cols(); ++c) {
      const double scale = 1.0 + std::fabs(fd(r, c));
      if (!in_pattern(r, c)) {
        ASSERT_LT(std::fabs(fd(r, c)), 1e-6) << nlp.DescribeRow(r) << " depends on " << nlp.DescribeVariable(c)
                                             << " outside the declared sparsity";
        continue;
      }
      ++checked;
      ASSERT_NEAR(ad(r, c), fd(r, c), 2e-5 * scale)
          << nlp.DescribeRow(r) << " / " << nlp.DescribeVariable(c);
    }
  }
  EXPECT_GT(checked, 1000);
  for (int c = 0; c < ad_grad.size(); ++c) {
    ASSERT_NEAR(ad_grad[c], fd_grad[c], 2e-5 * (1.0 + std::fabs(fd_grad[c]))) << nlp.DescribeVariable(c);
  }
}

// The derivative checks' set-up: for each objective, the small problem's program (with a
// clearance margin, so that every kind of row is there), and `check` at its initial point and at a
// perturbed one (inputs nonzero, states moved), with a generator seeded by `seed`.
void CheckEachObjectiveAtTwoPoints(unsigned seed,
                                   const std::function<void(NlpProblem&, const Eigen::VectorXd&, std::mt19937*)>& check) {
  for (const std::string objective : {"expected_cost_to_go", "worst_case_cost_to_go", "effort"}) {
    SCOPED_TRACE(objective);
    nlohmann::json doc = SmallProblem();
    doc["objective"] = objective;
    doc["transcription"]["clearance_margin"] = 0.02;
    const Problem problem = ParseProblem(doc);
    CycleLayout layout;
    const CycleIterate guess = PassiveInitialGuess(problem, &layout);
    RobustCycleProgram program(problem, layout, guess);
    NlpProblem& nlp = program.nlp();
    const Eigen::VectorXd z0 = nlp.initial();
    std::mt19937 rng(seed);
    check(nlp, z0, &rng);
    std::normal_distribution<double> noise(0.0, 1.0);
    Eigen::VectorXd z1 = z0;
    for (int i = 0; i < z1.size(); ++i) z1[i] += 1e-3 * noise(rng) * (1.0 + std::fabs(z0[i]));
    check(nlp, z1, &rng);
  }
}

TEST(RobustCycleTest, JacobianMatchesFiniteDifferencesAtTwoPoints) {
  CheckEachObjectiveAtTwoPoints(7, [](NlpProblem& nlp, const Eigen::VectorXd& z, std::mt19937*) {
    const std::vector<int> rows = nlp.jacobian_rows(), cols = nlp.jacobian_cols();
    ExpectJacobianMatches(nlp, z);
    // The structure declared once holds at every point.
    EXPECT_EQ(rows, nlp.jacobian_rows());
    EXPECT_EQ(cols, nlp.jacobian_cols());
  });
}

// The gradient of the Lagrangian sigma f + lambda' g at z, from the program's own Jacobian.
Eigen::VectorXd LagrangianGradient(NlpProblem& nlp, const Eigen::VectorXd& z, double sigma,
                                   const Eigen::VectorXd& lambda) {
  nlp.Evaluate(z.data());
  Eigen::VectorXd grad = sigma * nlp.gradient();
  for (int k = 0; k < nlp.num_jacobian_entries(); ++k) {
    grad[nlp.jacobian_cols()[k]] += lambda[nlp.jacobian_rows()[k]] * nlp.jacobian_values()[k];
  }
  return grad;
}

// The exact Hessian of the Lagrangian (every block's and every collocation point's part) against
// central differences of the Lagrangian's AD gradient, at random multipliers; and every entry the
// differences find lies inside the declared structure.
void ExpectHessianMatches(NlpProblem& nlp, const Eigen::VectorXd& z, std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::VectorXd lambda(nlp.num_constraints());
  for (int r = 0; r < lambda.size(); ++r) lambda[r] = noise(*rng);
  const double sigma = 0.7;
  const Eigen::VectorXd values = nlp.EvaluateHessian(z.data(), sigma, lambda.data());
  const int n = nlp.num_variables();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXi in_pattern = Eigen::MatrixXi::Zero(n, n);
  for (int k = 0; k < nlp.num_hessian_entries(); ++k) {
    const SparseEntry& e = nlp.hessian_entries()[k];
    ASSERT_GE(e.row, e.col) << "the Hessian's structure holds its lower triangle";
    H(e.row, e.col) += values[k];
    in_pattern(e.row, e.col) = 1;
  }
  int checked = 0;
  for (int j = 0; j < n; ++j) {
    const double h = 1e-6 * std::max(1.0, std::fabs(z[j]));
    Eigen::VectorXd plus = z, minus = z;
    plus[j] += h;
    minus[j] -= h;
    const Eigen::VectorXd column =
        (LagrangianGradient(nlp, plus, sigma, lambda) - LagrangianGradient(nlp, minus, sigma, lambda)) / (2 * h);
    for (int i = j; i < n; ++i) {
      const double expected = column[i];
      const double scale = 1.0 + std::fabs(expected);
      if (!in_pattern(i, j)) {
        ASSERT_LT(std::fabs(expected), 1e-5 * scale) << "the Hessian in " << nlp.DescribeVariable(i) << ", "
                                                     << nlp.DescribeVariable(j) << " is outside the declared structure";
        continue;
      }
      ++checked;
      ASSERT_NEAR(H(i, j), expected, 1e-4 * scale) << nlp.DescribeVariable(i) << " / " << nlp.DescribeVariable(j);
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(RobustCycleTest, HessianMatchesFiniteDifferencesAtTwoPoints) {
  CheckEachObjectiveAtTwoPoints(11, [](NlpProblem& nlp, const Eigen::VectorXd& z, std::mt19937* rng) {
    ExpectHessianMatches(nlp, z, rng);
  });
}

TEST(RobustCycleTest, InitialGuessIsNearlyFeasibleAndOrdersTheSamples) {
  const Problem problem = ParseProblem(PaperProblem());
  CycleLayout layout;
  const CycleIterate guess = PassiveInitialGuess(problem, &layout);
  ASSERT_EQ(layout.samples.size(), 5u);
  // The paper's samples, 2 to 8 degrees, equal weights; steeper slopes strike and project later.
  for (int n = 0; n < 5; ++n) {
    EXPECT_NEAR(problem.TerrainFromSi(layout.samples[n].value), 2.0 + 1.5 * n, 1e-9);
    EXPECT_NEAR(layout.samples[n].probability, 0.2, 1e-12);
    EXPECT_EQ(layout.samples[n].projected_knot, n);
    EXPECT_EQ(layout.samples[n].pre_impact_knot, 30 + n);
  }
  EXPECT_TRUE(layout.samples[2].nominal);
  RobustCycleProgram program(problem, layout, guess);
  program.nlp().Evaluate(program.nlp().initial().data());
  // Only the Hermite-Simpson error of the passive tape on 34 intervals remains.
  EXPECT_LT(program.nlp().LargestViolation().amount, 0.05);
  // The starting cost with Q = diag(10, 10, 1, 1), R = 1, recomputed here from its definition
  // (eq. 7: sum_n p_n e_n' S(p_n) e_n, e_n the post-impact state off its projected knot) rather
  // than taken from a run of the program. (The paper's own starting cost, 45.1462, is under a Q it
  // does not state, so it is not comparable.)
  double expected = 0.0;
  for (std::size_t n = 0; n < layout.samples.size(); ++n) {
    const Eigen::VectorXd e = guess.post_impact[n] - guess.x[layout.samples[n].projected_knot];
    expected += layout.samples[n].probability * e.dot(guess.S[layout.samples[n].projected_knot] * e);
  }
  EXPECT_GT(expected, 1.0);
  EXPECT_NEAR(program.Objective(guess), expected, 1e-12 * expected);
}

TEST(RobustCycleTest, GaussLegendreAddsTheNominalWithZeroWeight) {
  nlohmann::json doc = SmallProblem();
  doc["terrain"]["samples"] = {{"count", 4}, {"rule", "gauss_legendre"}};
  const Problem problem = ParseProblem(doc);
  const std::vector<CycleSample> samples = MakeSamples(problem);
  ASSERT_EQ(samples.size(), 5u);
  double total = 0.0;
  int nominal = 0;
  for (const CycleSample& s : samples) {
    total += s.probability;
    if (s.nominal) {
      ++nominal;
      EXPECT_EQ(s.probability, 0.0);
      EXPECT_NEAR(s.value, problem.terrain_nominal, 1e-15);
    }
  }
  EXPECT_EQ(nominal, 1);
  EXPECT_NEAR(total, 1.0, 1e-12);
}

// A solve stopped by its caller (a cancelled job) on a coarse mesh solves no finer one.
TEST(RobustCycleTest, AStopOnACoarseMeshSolvesNoFinerMesh) {
  nlohmann::json doc = PaperProblem();
  doc["transcription"]["knots"] = 80;
  doc["transcription"]["mesh_refinement"] = {34};
  int calls = 0;
  const SolveReport report = SolveRobustCycle(ParseProblem(doc), [&](const IterationProgress&) { return ++calls < 5; });
  EXPECT_EQ(calls, 5);
  EXPECT_EQ(report.ipopt.status_name, "user_requested_stop");
  EXPECT_EQ(report.layout.knots, 34);
  EXPECT_TRUE(report.coarser_meshes.empty());
  EXPECT_FALSE(report.success);
}

// Leaving its restoration phase, Ipopt calls back twice with the same iteration number; progress
// (stderr, the API's stored rows, the viewer) must still count each iteration once.
TEST(RobustCycleTest, ProgressCountsEachIterationOnceAcrossARestorationPhase) {
  nlohmann::json doc = SmallProblem();
  doc["solver"]["max_iterations"] = 40;
  doc["solver"]["ipopt"] = {{"start_with_resto", "yes"}};
  std::vector<int> streamed;
  const SolveReport report = SolveRobustCycle(ParseProblem(doc), [&](const IterationProgress& p) {
    streamed.push_back(p.iteration);
    return true;
  });
  ASSERT_GT(streamed.size(), 2u);
  EXPECT_EQ(std::adjacent_find(streamed.begin(), streamed.end(), std::greater_equal<int>()), streamed.end())
      << "increasing, no iteration twice";
  EXPECT_EQ(streamed.back(), report.ipopt.iterations);
}

// The Hessian perturbation a result records is that of the regular step to its last iterate
// (what the progress streamed last), and unknown where no such step was taken: a limited-memory
// Hessian, or a warm start that starts at its solution.
TEST(RobustCycleTest, TheFinalHessianPerturbationIsTheLastRegularSteps) {
  for (const int stop : {3, 5, 8}) {
    nlohmann::json doc = SmallProblem();
    doc["solver"]["max_iterations"] = stop;
    std::vector<double> streamed;
    const Problem problem = ParseProblem(doc);
    const SolveReport report = SolveRobustCycle(problem, [&](const IterationProgress& p) {
      streamed.push_back(p.regularization);
      return true;
    });
    SCOPED_TRACE(stop);
    ASSERT_EQ(report.ipopt.iterations, stop);
    ASSERT_TRUE(report.ipopt.final_hessian_perturbation.has_value());
    EXPECT_EQ(*report.ipopt.final_hessian_perturbation, streamed.back());
    EXPECT_FALSE(report.second_order.has_value()) << "checked although Ipopt did not converge";
  }
  nlohmann::json lbfgs = SmallProblem();
  lbfgs["solver"]["hessian"] = "limited_memory";
  lbfgs["solver"]["max_iterations"] = 3;
  EXPECT_FALSE(SolveRobustCycle(ParseProblem(lbfgs), nullptr).ipopt.final_hessian_perturbation.has_value());

  // The survival example: solved in about 45 iterations.
  const nlohmann::json survival = ParseJsonText(test_support::ReadSourceFile("examples/compass_gait_survival.json"));
  const Problem problem = ParseProblem(survival);
  const SolveReport solved = SolveRobustCycle(problem, nullptr);
  ASSERT_TRUE(solved.success);
  ASSERT_TRUE(solved.ipopt.final_hessian_perturbation.has_value());
  // Its last step needed no perturbation, and the KKT matrix at the solution itself, factorised
  // apart from Ipopt, has the inertia of a minimum: one negative eigenvalue per constraint row.
  EXPECT_EQ(*solved.ipopt.final_hessian_perturbation, 0.0);
  ASSERT_TRUE(solved.second_order.has_value()) << solved.second_order_error;
  EXPECT_EQ(solved.second_order->constraint_rows, solved.num_constraints);
  EXPECT_EQ(solved.second_order->NegativeCurvature(), 0);
  EXPECT_EQ(solved.second_order->null_pivots, 0);
  const Tape tape = TapeOf(*problem.model, problem.lqr, solved.layout, solved.solution);
  nlohmann::json doc = survival;
  doc["initial_guess"] = {{"type", "result"}, {"result", ResultJson(problem, solved, tape, VerifySolution(problem, solved.layout, tape))}};
  const Problem warm = ParseProblem(doc);
  const SolveReport again = SolveRobustCycle(warm, nullptr);
  ASSERT_EQ(again.ipopt.iterations, 0);
  EXPECT_FALSE(again.ipopt.final_hessian_perturbation.has_value());
  const Tape again_tape = TapeOf(*warm.model, warm.lqr, again.layout, again.solution);
  EXPECT_TRUE(ResultJson(warm, again, again_tape, VerifySolution(warm, again.layout, again_tape))["solver"]
                  ["final_hessian_perturbation"].is_null());
}

TEST(RobustCycleTest, AFailedSolveNamesItsLargestViolation) {
  nlohmann::json doc = SmallProblem();
  doc["solver"]["max_iterations"] = 2;
  const Problem problem = ParseProblem(doc);
  const SolveReport report = SolveRobustCycle(problem, nullptr);
  EXPECT_FALSE(report.success);
  EXPECT_EQ(report.ipopt.status_name, "maximum_iterations_exceeded");
  EXPECT_GT(report.largest_violation.amount, 0.0);
  EXPECT_FALSE(report.largest_violation.description.empty());
  const Tape tape = TapeOf(*problem.model, problem.lqr, report.layout, report.solution);
  const nlohmann::json result = ResultJson(problem, report, tape, std::nullopt);
  EXPECT_EQ(result["status"], "failed");
  EXPECT_EQ(result["solver"]["largest_violation"]["constraint"], report.largest_violation.description);
  EXPECT_FALSE(result.contains("deadbeat")) << "the compass gait has no reference law";
}

TEST(RobustCycleTest, NominalAloneGivesAPeriodicOrbitWhoseSEqualsTheSweep) {
  nlohmann::json doc = SmallProblem();
  doc["terrain"]["samples"] = {{"count", 1}, {"rule", "equally_spaced"}};
  doc["objective"] = "effort";
  doc["transcription"]["knots"] = 20;
  const Problem problem = ParseProblem(doc);
  const SolveReport report = SolveRobustCycle(problem, nullptr);
  ASSERT_TRUE(report.success) << report.ipopt.status_name << " " << report.largest_violation.description;
  const Tape tape = TapeOf(*problem.model, problem.lqr, report.layout, report.solution);
  const Verification v = VerifySolution(problem, report.layout, tape);
  EXPECT_LT(v.riccati_sweep_difference, 0.01);
  EXPECT_LT(v.closure_error, 1e-3);
}

TEST(RobustCycleTest, SmallestRelativeEigenvalueFindsTheIndefiniteKnot) {
  Eigen::MatrixXd definite(2, 2), singular(2, 2), indefinite(2, 2);
  definite << 4, 1, 1, 3;
  singular << 1, 1, 1, 1;      // eigenvalues 0 and 2
  indefinite << 1, 3, 3, 1;    // eigenvalues -2 and 4
  int knot = -1;
  EXPECT_GT(SmallestRelativeEigenvalue({definite, definite}, &knot), 0.0);
  EXPECT_NEAR(SmallestRelativeEigenvalue({definite, singular}, &knot), 0.0, 1e-15);
  EXPECT_EQ(knot, 1);
  // -2 relative to the largest magnitude over all knots: (7 + sqrt 5) / 2, of `definite`.
  const double largest = (7.0 + std::sqrt(5.0)) / 2.0;
  EXPECT_NEAR(SmallestRelativeEigenvalue({definite, indefinite, singular}, &knot), -2.0 / largest, 1e-12);
  EXPECT_EQ(knot, 1);
}

// A solve is reproducible: without MUMPS's own scaling, MUMPS's automatic ordering took SCOTCH for
// the five-link biped's KKT matrix, and Debian's SCOTCH orders it differently from run to run (the
// third iteration's objective differed in the seventh digit, every run). rlc now sets AMF.
TEST(MumpsOrderingSlowTest, TheFiveLinkBipedWithoutMumpsScalingSolvesTheSameTwice) {
  nlohmann::json doc = ParseJsonText(test_support::ReadSourceFile("examples/five_link_biped_stairs.json"));
  doc["solver"]["max_iterations"] = 3;
  doc["solver"]["ipopt"] = {{"mumps_scaling", 0}, {"mumps_permuting_scaling", 0}};
  const Problem problem = ParseProblem(doc);
  const SolveReport first = SolveRobustCycle(problem, nullptr);
  const SolveReport second = SolveRobustCycle(problem, nullptr);
  ASSERT_EQ(first.ipopt.iterations, 3);
  ASSERT_EQ(first.ipopt.x.size(), second.ipopt.x.size());
  EXPECT_EQ((first.ipopt.x - second.ipopt.x).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(first.ipopt.objective, second.ipopt.objective);
}

// On this point of the 50-point sweep (BENCHMARKS.md) the solver of 8c83171 (unscaled,
// limited-memory Hessian) converged to a periodic solution of the Riccati equation that is
// indefinite, with a negative expected cost-to-go (-2.17). The scaled program (with either
// Hessian) reaches the stabilising solution there; that an indefinite S makes a solve fail is
// VerdictTest's (cost_to_go_definite) and the S check's above.
TEST(IndefiniteCostToGoSlowTest, TheFormerIndefinitePointReachesTheStabilisingSolution) {
  nlohmann::json doc = PaperProblem();
  doc["transcription"]["knots"] = 20;
  doc["lqr"]["Q"][0] = 80;
  doc["lqr"]["R"][0] = 4;
  const Problem problem = ParseProblem(doc);
  const SolveReport report = SolveRobustCycle(problem, nullptr);
  EXPECT_TRUE(report.ipopt.converged) << report.ipopt.status_name;
  EXPECT_LE(report.largest_violation.relative, 1e-5);
  EXPECT_GT(report.objective, 0.0);
  EXPECT_GT(report.smallest_cost_to_go_eigenvalue, -kIndefiniteCostToGo);
  EXPECT_TRUE(report.cost_to_go_definite);
}

// The paper's example (section III-B), from the passive guess.
// The report's solution re-integrated and judged, expecting the verdict "solved".
Verification ExpectSolved(const Problem& problem, const SolveReport& report) {
  const Tape tape = TapeOf(*problem.model, problem.lqr, report.layout, report.solution);
  const Verification v = VerifySolution(problem, report.layout, tape);
  EXPECT_EQ(JudgeSolve(report, &v, "").status, "solved") << JudgeSolve(report, &v, "").Explanation();
  return v;
}

// Samples that are not equally spaced: Gauss-Legendre nodes, and the nominal added between two
// equally spaced samples. The segments between the samples' projections and between their impacts
// last in the ratio of the terrain gaps, so a duration-ratio bound of 1.2 between them, as for the
// mesh's own segments, made the first two programs infeasible (Ipopt: infeasible_problem_detected).
// On [2, 6] degrees a node lies 0.08 degrees from the added nominal, and the segment between their
// projections lasts less than min_duration: that one ran out of iterations.
TEST(RobustCycleTest, UnequallySpacedSamplesSolveAndVerify) {
  nlohmann::json gauss = PaperProblem();
  gauss["terrain"]["samples"] = {{"count", 5}, {"rule", "gauss_legendre"}};
  nlohmann::json nominal_added = PaperProblem();
  nominal_added["terrain"]["samples"]["count"] = 4;  // 2, 4, 6, 8 degrees and the nominal 5
  nlohmann::json close_to_nominal = gauss;
  close_to_nominal["terrain"]["distribution"]["high"] = 6.0;
  for (const nlohmann::json& doc : {gauss, nominal_added, close_to_nominal}) {
    const Problem problem = ParseProblem(doc);
    const SolveReport report = SolveRobustCycle(problem, nullptr);
    ASSERT_TRUE(report.success) << report.ipopt.status_name;
    ExpectSolved(problem, report);
    // The bound holds relative to the gaps; somewhere the gaps are unequal.
    const CycleLayout& layout = report.layout;
    const std::vector<double>& dt = report.solution.dt;
    int unequal = 0;
    for (int i = 0; i + 1 < layout.knots; ++i) {
      const double gap0 = layout.SampleGap(i), gap1 = layout.SampleGap(i + 1);
      if (gap0 == 0.0 || gap1 == 0.0) continue;
      const double relative = (dt[i + 1] / gap1) / (dt[i] / gap0);
      EXPECT_LE(relative, 1.2 * (1 + 1e-6)) << "segments " << i << "-" << i + 1;
      EXPECT_GE(relative, (1 - 1e-6) / 1.2) << "segments " << i << "-" << i + 1;
      unequal += std::fabs(gap1 / gap0 - 1.0) > 0.1 ? 1 : 0;
    }
    EXPECT_GE(unequal, 2);
    if (doc == close_to_nominal) {
      EXPECT_LT(*std::min_element(dt.begin(), dt.end()), problem.transcription.min_duration);
    }
  }
}

TEST(RobustCycleTest, SampleGapIsTheTerrainBetweenNeighbouringSamplesKnots) {
  nlohmann::json doc = PaperProblem();
  doc["terrain"]["samples"]["count"] = 4;
  const Problem problem = ParseProblem(doc);
  CycleLayout layout;
  PassiveInitialGuess(problem, &layout);
  ASSERT_EQ(layout.samples.size(), 5u);  // 2, 4, 5 (the nominal), 6, 8 degrees
  const double degree = problem.TerrainToSi(1.0) - problem.TerrainToSi(0.0);
  const int N = layout.knots;
  // Projections on knots 0..4 and impacts on N-4..N, both in the order of the slope.
  const std::vector<double> gaps{2, 1, 1, 2};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(layout.SampleGap(i), gaps[i] * degree, 1e-12) << "segment " << i;
    EXPECT_NEAR(layout.SampleGap(N - 4 + i), gaps[i] * degree, 1e-12) << "segment " << N - 4 + i;
  }
  for (int i = 4; i < N - 4; ++i) EXPECT_EQ(layout.SampleGap(i), 0.0) << "segment " << i;
}

// Nine samples on [4, 6] degrees put the samples' impacts about 2 ms apart: the body's 18
// segments, each within 1.2 of the next, cannot span its 0.74 s, and Ipopt reports the program
// infeasible. The failure names the knots or the ratio that give room, and the ratio it names
// solves.
TEST(RobustCycleTest, ShortSamplesSegmentsNameTheMeshThatGivesRoom) {
  CycleLayout layout;
  const Problem paper = ParseProblem(PaperProblem());
  EXPECT_EQ(MeshGradingShortfall(paper, layout, PassiveInitialGuess(paper, &layout)), "");

  nlohmann::json doc = PaperProblem();
  doc["terrain"]["distribution"] = {{"type", "uniform"}, {"low", 4.0}, {"high", 6.0}};
  doc["terrain"]["samples"]["count"] = 9;
  const Problem crowded = ParseProblem(doc);
  const std::string hint = MeshGradingShortfall(crowded, layout, PassiveInitialGuess(crowded, &layout));
  const std::string knots = "/transcription/knots >= ", ratio = "/transcription/max_duration_ratio >= ";
  ASSERT_NE(hint.find(knots), std::string::npos) << hint;
  ASSERT_NE(hint.find(ratio), std::string::npos) << hint;
  const int more_knots = std::stoi(hint.substr(hint.find(knots) + knots.size()));
  const double larger_ratio = std::stod(hint.substr(hint.find(ratio) + ratio.size()));
  EXPECT_GT(more_knots, 34);
  EXPECT_GT(larger_ratio, 1.2);
  for (const auto& [field, value] : {std::pair<std::string, double>{"knots", more_knots}, {"max_duration_ratio", larger_ratio}}) {
    nlohmann::json roomier = doc;
    roomier["transcription"][field] = value;
    const Problem problem = ParseProblem(roomier);
    EXPECT_EQ(MeshGradingShortfall(problem, layout, PassiveInitialGuess(problem, &layout)), "") << field;
  }
  nlohmann::json roomier = doc;
  roomier["transcription"]["max_duration_ratio"] = larger_ratio;
  const Problem problem = ParseProblem(roomier);
  const SolveReport report = SolveRobustCycle(problem, nullptr);
  ASSERT_TRUE(report.success) << report.ipopt.status_name;
  ExpectSolved(problem, report);
}

class RobustCycleSlowTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    problem_ = new Problem(ParseProblem(PaperProblem()));
    report_ = new SolveReport(SolveRobustCycle(*problem_, nullptr));
    tape_ = new Tape(TapeOf(*problem_->model, problem_->lqr, report_->layout, report_->solution));
    verification_ = new Verification(VerifySolution(*problem_, report_->layout, *tape_));
  }
  static void TearDownTestSuite() {
    delete verification_;
    delete tape_;
    delete report_;
    delete problem_;
  }
  static Problem* problem_;
  static SolveReport* report_;
  static Tape* tape_;
  static Verification* verification_;
};
Problem* RobustCycleSlowTest::problem_ = nullptr;
SolveReport* RobustCycleSlowTest::report_ = nullptr;
Tape* RobustCycleSlowTest::tape_ = nullptr;
Verification* RobustCycleSlowTest::verification_ = nullptr;

TEST_F(RobustCycleSlowTest, ConvergesFromThePassiveGuess) {
  EXPECT_TRUE(report_->success) << report_->ipopt.status_name << " " << report_->largest_violation.description;
  EXPECT_LT(report_->largest_violation.amount, 1e-5);
  EXPECT_TRUE(report_->cost_to_go_definite);
  EXPECT_GT(report_->smallest_cost_to_go_eigenvalue, -1e-8);
  // The step to it needed no Hessian perturbation, so its multipliers start a neighbour's solve
  // (WarmStartFromTheResultConvergesAtOnce; ResultInitialGuess).
  ASSERT_TRUE(report_->ipopt.final_hessian_perturbation.has_value());
  EXPECT_EQ(*report_->ipopt.final_hessian_perturbation, 0.0);
  EXPECT_EQ(ResultJson(*problem_, *report_, *tape_, *verification_)["solver"]["final_hessian_perturbation"], 0.0);
  // And the paper's optimum is a minimum, not a saddle: no direction of negative curvature
  // (the reduced Hessian's smallest eigenvalue is 2.2e-5, BENCHMARKS).
  ASSERT_TRUE(report_->second_order.has_value()) << report_->second_order_error;
  EXPECT_EQ(report_->second_order->NegativeCurvature(), 0);
  EXPECT_EQ(ResultJson(*problem_, *report_, *tape_, *verification_)["solver"]["second_order"]["negative_curvature_directions"], 0);
}

TEST_F(RobustCycleSlowTest, CostToGoTapeAgreesWithAnIndependentSweep) {
  EXPECT_LT(verification_->riccati_sweep_difference, 0.01);
}

TEST_F(RobustCycleSlowTest, ReintegratedTapeClosesAcrossTheNominalImpact) {
  EXPECT_LT(verification_->closure_error, 1e-3);
  // Each state's error over a scale of at least 1: no more than the absolute error, and no less
  // than it over the largest |x| on the tape.
  double largest = 1.0;
  for (const Eigen::VectorXd& x : tape_->x) largest = std::max(largest, x.cwiseAbs().maxCoeff());
  EXPECT_LE(verification_->closure_scaled, verification_->closure_error);
  EXPECT_GE(verification_->closure_scaled, verification_->closure_error / largest);
  EXPECT_GT(verification_->closure_scaled, 0.0);
}

TEST_F(RobustCycleSlowTest, ExpectedCostFallsTwentyFoldCollocatedAndIntegrated) {
  EXPECT_GT(report_->initial_objective / report_->objective, 20.0);
  EXPECT_GT(report_->initial_objective / verification_->integrated_objective, 20.0);
  // The two agree to 2e-5 (docs/RESULTS.md); 1e-4 leaves room for the integrator, not for the
  // loophole of DESIGN section 3 (collocated 0.0106 against 0.0187 re-integrated).
  EXPECT_NEAR(verification_->integrated_objective / report_->objective, 1.0, 1e-4);
}

TEST_F(RobustCycleSlowTest, PostImpactStatesLieOnTheirProjections) {
  const HybridModel& model = *problem_->model;
  for (std::size_t n = 0; n < report_->layout.samples.size(); ++n) {
    const CycleSample& s = report_->layout.samples[n];
    const Eigen::VectorXd& x_pre = report_->solution.x[s.pre_impact_knot];
    EXPECT_NEAR(model.Guard(x_pre, report_->solution.u[s.pre_impact_knot], s.value), 0.0, 1e-6);
    EXPECT_NEAR(model.Phase(report_->solution.post_impact[n]),
                model.Phase(report_->solution.x[s.projected_knot]), 1e-6);
  }
}

TEST_F(RobustCycleSlowTest, WarmStartFromTheResultConvergesAtOnce) {
  const nlohmann::json result = ResultJson(*problem_, *report_, *tape_, *verification_);
  nlohmann::json doc = PaperProblem();
  doc["initial_guess"] = {{"type", "result"}, {"result", result}};
  const Problem warm = ParseProblem(doc);
  const SolveReport again = SolveRobustCycle(warm, nullptr);
  ASSERT_TRUE(again.success);
  EXPECT_LT(again.ipopt.iterations, report_->ipopt.iterations / 4 + 5);
  EXPECT_NEAR(again.objective, report_->objective, 1e-4 * report_->objective);
}

// Mesh refinement: the N = 34 result warm-starts the program at N = 50 (durations free to differ
// twofold between neighbours, so that the finer body may meet the samples' impact intervals, whose
// lengths the old cycle fixes). Each sample's impact and projection are kept and the tape is
// resampled; Ipopt takes 88 iterations where the passive guess takes 2,011 to the same cycle
// (0.0155614: `rlc solve` of the paper's example with knots 50 and max_duration_ratio 2; the
// refined solve ends at 0.0155638).
TEST_F(RobustCycleSlowTest, WarmStartOnAFinerMeshConvergesQuicklyToTheFinerCycle) {
  const nlohmann::json result = ResultJson(*problem_, *report_, *tape_, *verification_);
  nlohmann::json doc = PaperProblem();
  doc["transcription"]["knots"] = 50;
  doc["transcription"]["max_duration_ratio"] = 2.0;
  doc["initial_guess"] = {{"type", "result"}, {"result", result}};
  const Problem fine = ParseProblem(doc);
  const SolveReport refined = SolveRobustCycle(fine, nullptr);
  ASSERT_TRUE(refined.success) << refined.ipopt.status_name;
  ASSERT_EQ(refined.layout.knots, 50);
  EXPECT_LT(refined.ipopt.iterations, 150);
  EXPECT_NEAR(refined.objective, 0.0155614, 1e-3 * 0.0155614);
  const Verification v = ExpectSolved(fine, refined);
  EXPECT_NEAR(v.integrated_objective / refined.objective, 1.0, 1e-3);
}

// Issue "Speed": from the passive guess the paper's program at N = 80 takes about 2,900
// iterations; solved on the N = 34 mesh first, the N = 80 program starts from that solution and
// converges in 32 (BENCHMARKS.md, "Mesh refinement").
TEST_F(RobustCycleSlowTest, MeshRefinementSolvesTheFineMeshFromTheCoarseSolution) {
  nlohmann::json doc = PaperProblem();
  doc["transcription"]["knots"] = 80;
  doc["transcription"]["mesh_refinement"] = {34};
  const Problem fine = ParseProblem(doc);
  std::vector<int> streamed;
  const SolveReport refined = SolveRobustCycle(fine, [&](const IterationProgress& p) {
    streamed.push_back(p.iteration);
    return true;
  });
  ASSERT_TRUE(refined.success) << refined.ipopt.status_name;
  ASSERT_EQ(refined.layout.knots, 80);
  ASSERT_EQ(refined.coarser_meshes.size(), 1u);
  // The coarse mesh is the fixture's own solve, from the passive guess.
  EXPECT_EQ(refined.coarser_meshes[0].knots, 34);
  EXPECT_EQ(refined.coarser_meshes[0].iterations, report_->ipopt.iterations);
  EXPECT_DOUBLE_EQ(refined.coarser_meshes[0].objective, report_->objective);
  EXPECT_TRUE(refined.coarser_meshes[0].success);
  EXPECT_LT(refined.ipopt.iterations, 60);
  EXPECT_EQ(refined.TotalIterations(), report_->ipopt.iterations + refined.ipopt.iterations);
  EXPECT_GT(refined.hessian_evaluations, report_->hessian_evaluations) << "totals over both meshes";
  EXPECT_GT(refined.evaluations, report_->evaluations);
  // Progress reads as one solve: counted on across the meshes.
  ASSERT_FALSE(streamed.empty());
  EXPECT_EQ(std::adjacent_find(streamed.begin(), streamed.end(), std::greater_equal<int>()), streamed.end())
      << "increasing, no iteration twice";
  EXPECT_EQ(streamed.back(), refined.TotalIterations());
  // The N = 80 cycle (the cold N = 80 solve reaches 0.0165151, another local optimum 6e-4 away).
  EXPECT_NEAR(refined.objective, 0.0165251, 2e-4 * 0.0165251);
  const Verification v = ExpectSolved(fine, refined);
  EXPECT_NEAR(v.integrated_objective / refined.objective, 1.0, 1e-4);
}

// Issue "Speed": a terrain step of a sweep changes the sample set. The old cycle starts it (the
// shared samples keep their ends, new ones are located on its tape): 7 samples on [2, 8] degrees
// from the 5-sample result in 40 iterations, against 98 from the passive guess (and to a lower
// expected cost-to-go, 0.013688 against 0.013868).
// A sweep's step in the terrain's range: [2, 7] deg with 5 samples leaves out the nominal 5 deg,
// which is added between 4.5 and 5.5. Cold and warm, this failed while the duration bounds
// ignored the samples' gaps (BENCHMARKS.md, "Unequally spaced samples").
TEST_F(RobustCycleSlowTest, WarmStartOnANarrowerTerrainRangeConvergesQuickly) {
  nlohmann::json doc = PaperProblem();
  doc["terrain"]["distribution"]["high"] = 7.0;
  doc["initial_guess"] = {{"type", "result"}, {"result", ResultJson(*problem_, *report_, *tape_, *verification_)}};
  const Problem narrower = ParseProblem(doc);
  const SolveReport warm = SolveRobustCycle(narrower, nullptr);
  ASSERT_TRUE(warm.success) << warm.ipopt.status_name;
  ASSERT_EQ(warm.layout.samples.size(), 6u);
  EXPECT_LT(warm.ipopt.iterations, 60);
  // The cold solve's optimum (0.0114245) or one as good.
  EXPECT_LT(warm.objective, 0.0114245 * (1 + 1e-3));
  ExpectSolved(narrower, warm);
}

// README's claim for mesh_refinement from the passive guess: on the paper's example a 24-knot
// start leads the 34-knot mesh to a better optimum (0.0165523 in 36 of 36 perturbed runs, against
// the cold solve's 0.0165661), and it re-checks. 20 knots lead to the cold solve's optimum.
TEST_F(RobustCycleSlowTest, ACoarseStartLeadsThePapersExampleToABetterOptimum) {
  nlohmann::json doc = PaperProblem();
  doc["transcription"]["mesh_refinement"] = {24};
  const Problem coarse_first = ParseProblem(doc);
  const SolveReport report = SolveRobustCycle(coarse_first, nullptr);
  ASSERT_TRUE(report.success) << report.ipopt.status_name;
  ASSERT_EQ(report.coarser_meshes.size(), 1u);
  EXPECT_EQ(report.coarser_meshes[0].knots, 24);
  EXPECT_TRUE(report.coarser_meshes[0].success);
  EXPECT_NEAR(report.objective, 0.0165523, 1e-5 * 0.0165523);
  EXPECT_LT(report.objective, report_->objective * (1 - 5e-4));
  ExpectSolved(coarse_first, report);
}

TEST_F(RobustCycleSlowTest, WarmStartOnAnotherSampleSetConvergesQuickly) {
  const nlohmann::json result = ResultJson(*problem_, *report_, *tape_, *verification_);
  nlohmann::json doc = PaperProblem();
  doc["terrain"]["samples"]["count"] = 7;
  doc["initial_guess"] = {{"type", "result"}, {"result", result}};
  // A warm start is a solution already: it starts the problem's own mesh, no coarser one.
  doc["transcription"]["mesh_refinement"] = {20};
  const Problem seven = ParseProblem(doc);
  const SolveReport warm = SolveRobustCycle(seven, nullptr);
  ASSERT_TRUE(warm.success) << warm.ipopt.status_name;
  ASSERT_EQ(warm.layout.samples.size(), 7u);
  EXPECT_TRUE(warm.coarser_meshes.empty());
  EXPECT_LT(warm.ipopt.iterations, 80);
  EXPECT_NEAR(warm.objective, 0.0136885, 1e-4 * 0.0136885);
  ExpectSolved(seven, warm);

  // A range the old cycle does not reach, and a nominal it did not sample (its impact closes the
  // cycle), are refused naming the samples.
  nlohmann::json beyond = doc;
  beyond["terrain"]["distribution"]["high"] = 11.0;
  nlohmann::json new_nominal = doc;
  new_nominal["terrain"]["nominal"] = 4.0;
  for (const auto& [bad, why] : {std::pair{beyond, "never reaches the guard"}, std::pair{new_nominal, "nominal terrain"}}) {
    try {
      SolveRobustCycle(ParseProblem(bad), nullptr);
      ADD_FAILURE() << "accepted: " << why;
    } catch (const InputError& e) {
      EXPECT_EQ(e.pointer(), "/initial_guess/result/samples");
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  }
}

TEST_F(RobustCycleSlowTest, WorstCaseObjectiveLowersTheWorstSample) {
  nlohmann::json doc = PaperProblem();
  doc["objective"] = "worst_case_cost_to_go";
  const Problem worst = ParseProblem(doc);
  const SolveReport w = SolveRobustCycle(worst, nullptr);
  ASSERT_TRUE(w.success) << w.ipopt.status_name;
  const double expected_solution_worst =
      *std::max_element(report_->sample_costs.begin(), report_->sample_costs.end());
  const double worst_solution_worst = *std::max_element(w.sample_costs.begin(), w.sample_costs.end());
  EXPECT_LT(worst_solution_worst, expected_solution_worst);
  EXPECT_NEAR(w.objective, worst_solution_worst, 1e-6);
}

// Issue "Survival": the best variant measured so far (docs/RESULTS.md, the survival table) is the
// paper's program tracked with the time index, torque clipped at 30 N m: 20 walkers on slopes
// uniform in [2, 8] degrees, seed 1, mean 7.7 steps against the passive cycle's 3.0. This pins
// those figures (bands of about +-15 %) so that a change to the solver, the controller or the
// simulator that moves them shows up; it is not the issue's goal of 10,000 steps.
TEST_F(RobustCycleSlowTest, SurvivalOnTwoToEightDegreesIsPinned) {
  SimulationOptions options;
  options.walkers = 20;
  options.steps = 1000;
  options.seed = 1;
  options.index = TrackingIndex::kTime;
  const SimulationReport robust = SimulateWalkers(*problem_->model, *tape_, problem_->tracking.R, problem_->terrain, options);
  EXPECT_NEAR(robust.mean_steps, 7.7, 1.2);
  EXPECT_EQ(robust.survivors, 0);
  const PassiveReference passive = MakePassiveReference(*problem_);
  const SimulationReport baseline =
      SimulateWalkers(*problem_->model, passive.tape, problem_->tracking.R, problem_->terrain, options);
  EXPECT_NEAR(baseline.mean_steps, 3.0, 0.5);
  EXPECT_GT(robust.mean_steps, 2.0 * baseline.mean_steps);
}

}  // namespace
}  // namespace rlc

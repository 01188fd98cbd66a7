// The verdict on a solve (solver/verification.h): `solved` only when Ipopt converged and every
// check met its tolerance; `unverified`, naming the checks, when Ipopt converged and one did not;
// `failed` when Ipopt did not converge. Each check is failed on its own here.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/json_reader.h"
#include "solver/periodic_lqr.h"
#include "solver/result.h"
#include "solver/verification.h"
#include "test_support.h"

namespace rlc {
namespace {

// The paper's example's KKT check with `beyond` directions of negative curvature, the most
// negative `most`.
SecondOrderCheck Curvature(int beyond, double most) {
  SecondOrderCheck c;
  c.variables = 1035;
  c.constraint_rows = 1266;
  c.negative_eigenvalues = 1266 + beyond;
  c.most_negative_curvature = most;
  return c;
}

// A report and verification that pass every check (the paper's example's figures).
SolveReport GoodReport() {
  SolveReport r;
  r.ipopt.converged = true;
  r.ipopt.status_name = "solve_succeeded";
  r.objective = 0.016566;
  r.initial_objective = 5.19;
  r.largest_violation.amount = 3.6e-7;
  r.largest_violation.relative = 3.6e-8;
  r.largest_violation.description = "Riccati defect";
  r.smallest_cost_to_go_eigenvalue = -1e-15;
  r.second_order = Curvature(0, 0.0);  // a minimum
  return r;
}

Verification GoodVerification() {
  Verification v;
  v.closure_error = 5.5e-6;
  v.closure_scaled = 2.9e-6;
  v.riccati_sweep_difference = 3.2e-5;
  v.integrated_objective = 0.0165663;
  v.feedback_correction = 2e-4;
  v.guards_at_activation = {1.3e-6, 0.026, 0.052, 0.079, 0.105};
  return v;
}

std::vector<std::string> Failed(const Verdict& v) { return v.FailedChecks(); }

TEST(VerdictTest, SolvedWhenConvergedAndEveryCheckPasses) {
  const Verification v = GoodVerification();
  const Verdict verdict = JudgeSolve(GoodReport(), &v, "");
  EXPECT_EQ(verdict.status, "solved");
  EXPECT_EQ(verdict.convergence, "solve_succeeded");
  EXPECT_TRUE(Failed(verdict).empty());
  EXPECT_EQ(verdict.checks.size(), 8u);
  EXPECT_EQ(verdict.Explanation(), "");
  const nlohmann::json j = VerdictJson(verdict);
  EXPECT_EQ(j.at("status"), "solved");
  EXPECT_EQ(j.at("failed_checks").size(), 0u);
}

TEST(VerdictTest, AcceptableLevelIsNamed) {
  SolveReport r = GoodReport();
  r.ipopt.status_name = "solved_to_acceptable_level";
  const Verification v = GoodVerification();
  const Verdict verdict = JudgeSolve(r, &v, "");
  EXPECT_EQ(verdict.status, "solved");
  EXPECT_EQ(verdict.convergence, "solved_to_acceptable_level");
}

TEST(VerdictTest, EachCheckFailsOnItsOwn) {
  struct Case {
    std::string check;
    void (*spoil)(SolveReport*, Verification*);
  };
  const std::vector<Case> cases = {
      {"constraint_violation", [](SolveReport* r, Verification*) { r->largest_violation.relative = 2e-5; }},
      {"cost_to_go_definite", [](SolveReport* r, Verification*) { r->smallest_cost_to_go_eigenvalue = -0.23; }},
      {"closure", [](SolveReport*, Verification* v) { v->closure_scaled = 2e-3; }},
      // The loophole of DESIGN section 3: collocated 0.0106, re-integrated 0.0187.
      {"objective_gap", [](SolveReport* r, Verification* v) { r->objective = 0.0106; v->integrated_objective = 0.0187; }},
      {"riccati_sweep", [](SolveReport*, Verification* v) { v->riccati_sweep_difference = 0.64; }},
      // A tape the re-integration could follow only with 5 % of the torque range of feedback.
      {"feedback_correction", [](SolveReport*, Verification* v) { v->feedback_correction = 0.05; }},
      {"clearance_at_activation", [](SolveReport*, Verification* v) { v->guards_at_activation[1] = -2e-4; }},
      // A saddle: three directions of negative curvature, the most negative -2e-3.
      {"second_order", [](SolveReport* r, Verification*) { r->second_order = Curvature(3, -2e-3); }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.check);
    SolveReport r = GoodReport();
    Verification v = GoodVerification();
    c.spoil(&r, &v);
    const Verdict verdict = JudgeSolve(r, &v, "");
    EXPECT_EQ(verdict.status, "unverified");
    EXPECT_EQ(Failed(verdict), std::vector<std::string>{c.check});
    EXPECT_NE(verdict.Explanation().find("unverified"), std::string::npos);
    EXPECT_NE(verdict.Explanation().find("tolerance"), std::string::npos) << verdict.Explanation();
  }
}

TEST(VerdictTest, JustInsideEachToleranceStillPasses) {
  SolveReport r = GoodReport();
  Verification v = GoodVerification();
  r.largest_violation.relative = 0.9e-5;
  r.smallest_cost_to_go_eigenvalue = -0.9e-4;
  v.closure_scaled = 0.9e-3;
  v.riccati_sweep_difference = 0.049;  // the survival example is at 3.3 %
  v.feedback_correction = 0.009;
  v.guards_at_activation[0] = -0.9e-4;   // a 2-degree sample grazing (measured: -1.9e-6 at N = 18)
  r.objective = 1.0;
  v.integrated_objective = 1.009;
  // Negative curvature whose descent over a unit step lowers the objective by 0.9 % of it.
  r.second_order = Curvature(1, -0.018);
  EXPECT_EQ(JudgeSolve(r, &v, "").status, "solved");
  r.second_order->most_negative_curvature = -0.021;  // 1.05 %
  EXPECT_EQ(Failed(JudgeSolve(r, &v, "")), std::vector<std::string>{"second_order"});
}

TEST(VerdictTest, ASecondOrderCheckThatCouldNotBeComputedFails) {
  SolveReport r = GoodReport();
  r.second_order.reset();
  r.second_order_error = "MUMPS could not factorise the KKT matrix (INFOG(1) -10)";
  const Verification v = GoodVerification();
  const Verdict verdict = JudgeSolve(r, &v, "");
  EXPECT_EQ(Failed(verdict), std::vector<std::string>{"second_order"});
  EXPECT_NE(verdict.Explanation().find("INFOG(1) -10"), std::string::npos) << verdict.Explanation();
}

// The closure is judged per state over its scale: 1.07e-3 rad/s on a rate of 27.6 rad/s (the
// five-link biped at N = 80) passes; the same error on an angle does not.
TEST(VerdictTest, TheClosureIsJudgedOverEachStatesScale) {
  Verification v = GoodVerification();
  v.closure_error = 1.07e-3;
  v.closure_scaled = 1.07e-3 / 27.6;
  EXPECT_EQ(JudgeSolve(GoodReport(), &v, "").status, "solved");
  v.closure_scaled = 1.07e-3;
  EXPECT_EQ(Failed(JudgeSolve(GoodReport(), &v, "")), std::vector<std::string>{"closure"});
}

TEST(VerdictTest, AFootBelowTheGroundWhereTheLegsCrossNamesItsSample) {
  Verification v = GoodVerification();
  v.guards_at_activation[3] = -0.01;
  const Verdict verdict = JudgeSolve(GoodReport(), &v, "");
  EXPECT_EQ(Failed(verdict), std::vector<std::string>{"clearance_at_activation"});
  EXPECT_NE(verdict.Explanation().find("below the ground of sample 3: its guard there is -0.01 (tolerance -0.0001)"),
            std::string::npos)
      << verdict.Explanation();
}

TEST(VerdictTest, TinyObjectivesCompareAgainstTheInitialOne) {
  // The SLIP example: 2.2e-14 collocated, re-integrated alike; from 0.0371.
  SolveReport r = GoodReport();
  Verification v = GoodVerification();
  r.initial_objective = 0.0371;
  r.objective = 2.2e-14;
  v.integrated_objective = 2.6e-14;
  EXPECT_EQ(JudgeSolve(r, &v, "").status, "solved");
  v.integrated_objective = 1e-9;  // above 1e-9 of the initial: a real gap
  EXPECT_EQ(Failed(JudgeSolve(r, &v, "")), std::vector<std::string>{"objective_gap"});
}

TEST(VerdictTest, ReintegrationThatFailsIsACheckThatFails) {
  const Verdict verdict = JudgeSolve(GoodReport(), nullptr, "the nominal step did not reach its impact");
  EXPECT_EQ(verdict.status, "unverified");
  EXPECT_EQ(Failed(verdict), std::vector<std::string>{"reintegration"});
  EXPECT_NE(verdict.Explanation().find("did not reach its impact"), std::string::npos);
}

TEST(VerdictTest, FailedWhenIpoptDidNotConverge) {
  SolveReport r = GoodReport();
  r.ipopt.converged = false;
  r.ipopt.status_name = "maximum_iterations_exceeded";
  const Verification v = GoodVerification();
  const Verdict verdict = JudgeSolve(r, &v, "");
  EXPECT_EQ(verdict.status, "failed");
  EXPECT_EQ(verdict.Explanation(), "the solve failed: Ipopt status maximum_iterations_exceeded");
}

TEST(VerificationTest, TheRiccatiSweepsStartFromTheSolvedCostToGoWhereItIsSemidefinite) {
  // The paper's cycle as solved: its S(p0) is the periodic solution and its Q definite, so both of
  // the verification's periodic LQRs (along the re-integrated tape and along the collocated one)
  // confirm it in a few sweeps. From Q, with the verification's own settings, the collocated one
  // takes 12 or more, to the same difference from the tape's S.
  const LoadedResult r = LoadResult(
      ParseJsonText(test_support::ReadSourceFile("tests/data/reference_outcomes/compass_gait_robust.result.json")));
  const HybridModel& model = *r.problem.model;
  const PeriodicLqrOptions from_q{400, 1e-7, OdeOptions{1e-10, 1e-10, 1e-3, 0.02, 200000}, {}};
  const auto swept_from_q = [&](const Problem& problem, const Tape& tape, double* difference) {
    Tape swept = tape;
    const int sweeps = SolvePeriodicLqr(model, problem.terrain_nominal, problem.lqr, &swept, from_q).sweeps;
    if (difference) {
      *difference = 0.0;
      for (int k = 0; k <= tape.pre_impact_knot; ++k) {
        *difference = std::max(*difference, (tape.S[k] - swept.S[k]).norm() / swept.S[k].norm());
      }
    }
    return sweeps;
  };
  const Verification v = VerifySolution(r.problem, r.layout, r.tape);
  double difference_from_q = 0.0;
  const int sweeps_from_q = swept_from_q(r.problem, r.tape, &difference_from_q);
  EXPECT_LE(v.riccati_sweeps, 8);
  EXPECT_LE(v.reintegrated_riccati_sweeps, 8);
  EXPECT_GE(sweeps_from_q, 12);
  EXPECT_NEAR(v.riccati_sweep_difference, difference_from_q, 1e-6);
  // An indefinite S(p0), or a Q that leaves a state unweighted: from Q, as before.
  Tape indefinite = r.tape;
  indefinite.S[indefinite.post_impact_knot] *= -1.0;
  EXPECT_EQ(VerifySolution(r.problem, r.layout, indefinite).riccati_sweeps, swept_from_q(r.problem, indefinite, nullptr));
  Problem unweighted = r.problem;
  unweighted.lqr.Q(0, 0) = 0.0;
  const Verification u = VerifySolution(unweighted, r.layout, r.tape);
  EXPECT_EQ(u.riccati_sweeps, swept_from_q(unweighted, r.tape, nullptr));
  EXPECT_GT(u.riccati_sweeps, v.riccati_sweeps);
}

TEST(VerificationTest, TheCollocatedSweepBesideTheReintegrationGivesTheSerialFigures) {
  // The sweep along the collocated tape runs in a thread of its own while the tape is
  // re-integrated. Its figures are those of the two checks run one after the other, to the bit;
  // an error of the re-integration reaches the caller once the sweep has joined.
  const LoadedResult r = LoadResult(
      ParseJsonText(test_support::ReadSourceFile("tests/data/reference_outcomes/compass_gait_robust.result.json")));
  const Verification v = VerifySolution(r.problem, r.layout, r.tape);
  Tape swept = r.tape;
  const PeriodicLqrOptions from_s{400, 1e-7, OdeOptions{1e-10, 1e-10, 1e-3, 0.02, 200000},
                                  r.tape.S[r.tape.post_impact_knot]};
  EXPECT_EQ(v.riccati_sweeps, SolvePeriodicLqr(*r.problem.model, r.problem.terrain_nominal, r.problem.lqr, &swept, from_s).sweeps);
  double difference = 0.0;
  for (int k = 0; k <= r.tape.pre_impact_knot; ++k) {
    difference = std::max(difference, (r.tape.S[k] - swept.S[k]).norm() / swept.S[k].norm());
  }
  EXPECT_EQ(v.riccati_sweep_difference, difference);
  double correction = 0.0;
  int sweeps = 0;
  const Tape integrated = ReintegratedTape(r.problem, r.tape, &correction, &sweeps);
  EXPECT_EQ(v.feedback_correction, correction);
  EXPECT_EQ(v.reintegrated_riccati_sweeps, sweeps);
  EXPECT_EQ(v.integrated_period, integrated.t[integrated.pre_impact_knot] - integrated.t[integrated.post_impact_knot]);
  const Verification again = VerifySolution(r.problem, r.layout, r.tape);
  EXPECT_EQ(again.riccati_sweep_difference, v.riccati_sweep_difference);
  EXPECT_EQ(again.integrated_expected_cost, v.integrated_expected_cost);
  // A post-impact state that cannot walk (the legs at rest): the nominal step never strikes.
  Tape stopped = r.tape;
  stopped.x[stopped.post_impact_knot].tail(2).setZero();
  try {
    VerifySolution(r.problem, r.layout, stopped);
    ADD_FAILURE() << "a tape that never strikes was verified";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("did not reach its impact"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rlc

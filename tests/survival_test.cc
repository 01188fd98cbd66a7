// Issue "Survival": the best variant of the survival study (examples/compass_gait_survival.json:
// the paper's program with Q = diag(1e4, 1e4, 1e3, 1e3), the nominal torque within 70 % of the
// limits, a clearance margin of 0.04 rad, tracked by stance angle) measured 20 of 20 walkers at
// 10,000 steps on slopes uniform in
// [2, 8] degrees with the torque clipped at 30 N m (docs/RESULTS.md; scripts/reproduce-results.sh
// runs the full length). This pins it on fixed seeds at 1,000 steps, the length CI can afford.

#include <algorithm>

#include <gtest/gtest.h>

#include "common/json_reader.h"
#include "solver/analysis.h"
#include "solver/problem.h"
#include "solver/robust_cycle.h"
#include "solver/simulator.h"
#include "solver/verification.h"
#include "test_support.h"

namespace rlc {
namespace {

TEST(SurvivalSlowTest, BestVariantWalksTwentyOfTwentyWithClippedTorque) {
  const Problem problem = ParseProblem(ParseJsonText(test_support::ReadSourceFile("examples/compass_gait_survival.json")));
  ASSERT_EQ(problem.tracking_index, TrackingIndex::kPhase);
  const SolveReport report = SolveRobustCycle(problem, nullptr);
  ASSERT_TRUE(report.success) << report.ipopt.status_name << " " << report.largest_violation.description;
  const Tape tape = TapeOf(*problem.model, problem.lqr, report.layout, report.solution);
  const Verification v = VerifySolution(problem, report.layout, tape);
  EXPECT_NEAR(v.integrated_objective / report.objective, 1.0, 0.01);
  EXPECT_LT(v.riccati_sweep_difference, 0.05);

  SimulationOptions options;
  options.walkers = 20;
  options.steps = 1000;
  options.seed = 1;
  options.index = TrackingIndex::kPhase;
  const SimulationReport walk = SimulateWalkers(*problem.model, tape, problem.tracking.R, problem.terrain, options);
  EXPECT_EQ(walk.survivors, 20);
  double largest_demand = 0.0;
  for (const WalkerOutcome& w : walk.walkers) {
    // The torque applied stays within the limits while the controller asks for more: the clip
    // acts (without it the applied torque would be the demand).
    EXPECT_LE(w.max_abs_input, 30.0);
    largest_demand = std::max(largest_demand, w.max_abs_demand);
    EXPECT_TRUE(w.survived) << w.fall_reason;
  }
  EXPECT_GT(largest_demand, 30.0);
  // Tracked the paper's way (time index) the same cycle walks too, nearly as well: measured 19 of
  // 20 at 1,000 steps, mean 982.8 (docs/RESULTS.md). The cycle the program found with the margin
  // at 0 walked 0 of 20 either way (a trip where the legs cross on the 2-degree slope).
  options.index = TrackingIndex::kTime;
  const SimulationReport timed = SimulateWalkers(*problem.model, tape, problem.tracking.R, problem.terrain, options);
  EXPECT_GE(timed.survivors, 18);
  EXPECT_GT(timed.mean_steps, 950.0);
}

}  // namespace
}  // namespace rlc

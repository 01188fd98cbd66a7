// `rlc analyze`'s measures: the mean first-passage time and its exact interval, the return maps
// against the passive gait's own (Newton) return map, and the constant-terrain range.

#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "common/json_reader.h"
#include "solver/analysis.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "test_support.h"

namespace rlc {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

SimulationReport ReportOf(int walkers, int fallen, int steps_each) {
  SimulationReport r;
  for (int i = 0; i < walkers; ++i) {
    WalkerOutcome w;
    w.survived = i >= fallen;
    w.steps = steps_each;
    r.walkers.push_back(w);
  }
  return r;
}

TEST(MeanFirstPassageTest, CountsAttemptsAndGivesTheExactPoissonInterval) {
  // 10 walkers fall after 99 completed steps each (100 attempts), 10 survive 100: 2,000 attempts.
  const MeanFirstPassage m = EstimateMeanFirstPassage(ReportOf(20, 10, 99));
  EXPECT_EQ(m.falls, 10);
  EXPECT_EQ(m.steps, 10 * 100 + 10 * 99);
  EXPECT_DOUBLE_EQ(m.estimate, 1990.0 / 10.0);
  // Gamma(10, 1) 2.5 % quantile 4.7954 and Gamma(11, 1) 97.5 % quantile 18.390 (chi-square
  // tables: 9.591 / 2 and 36.781 / 2).
  EXPECT_NEAR(m.upper, 1990.0 / 4.7954, 0.05);
  EXPECT_NEAR(m.lower, 1990.0 / 18.390, 0.02);
}

TEST(MeanFirstPassageTest, NoFallsGiveALowerBoundOnly) {
  const MeanFirstPassage m = EstimateMeanFirstPassage(ReportOf(20, 0, 10000));
  EXPECT_EQ(m.falls, 0);
  EXPECT_TRUE(std::isinf(m.estimate));
  EXPECT_TRUE(std::isinf(m.upper));
  // P(no fall | rate 1/MFPT) = 2.5 % at MFPT = T / ln(40) = 200,000 / 3.689.
  EXPECT_NEAR(m.lower, 200000.0 / std::log(40.0), 1.0);
}

class AnalysisTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    problem_ = new Problem(ParseProblem(ParseJsonText(test_support::ReadSourceFile("examples/compass_gait_robust.json"))));
    reference_ = new PassiveReference(MakePassiveReference(*problem_));
  }
  static void TearDownTestSuite() {
    delete reference_;
    delete problem_;
  }
  static Problem* problem_;
  static PassiveReference* reference_;
};
Problem* AnalysisTest::problem_ = nullptr;
PassiveReference* AnalysisTest::reference_ = nullptr;

TEST_F(AnalysisTest, OpenLoopReturnMapOfThePassiveCycleIsNewtonsReturnMap) {
  // The passive tape's input is zero, so the open-loop map is the passive return map, whose
  // Jacobian FindPassiveGait computed independently (its own differences on its own steps).
  const ReturnMapEigen open = ReturnMapEigenvalues(*problem_->model, reference_->tape, problem_->tracking.R,
                                                   problem_->terrain_nominal, TrackingIndex::kTime, false);
  ASSERT_TRUE(open.error.empty()) << open.error;
  ASSERT_EQ(open.eigenvalues.size(), reference_->gait.return_map_eigenvalues.size());
  for (std::size_t i = 0; i < open.eigenvalues.size(); ++i) {
    EXPECT_NEAR(std::abs(open.eigenvalues[i]), std::abs(reference_->gait.return_map_eigenvalues[i]), 1e-4) << i;
  }
  EXPECT_GT(std::abs(open.eigenvalues.front()), 1.0);  // the 5-degree passive cycle is unstable
  // Its periodic LQR stabilises it.
  const ReturnMapEigen closed = ReturnMapEigenvalues(*problem_->model, reference_->tape, problem_->tracking.R,
                                                     problem_->terrain_nominal, TrackingIndex::kTime, true);
  ASSERT_TRUE(closed.error.empty()) << closed.error;
  EXPECT_LT(std::abs(closed.eigenvalues.front()), 1.0);
}

TEST_F(AnalysisTest, ConstantTerrainRangeContainsTheNominalAndFallsAreReported) {
  AnalysisOptions options;
  options.walkers = 4;
  options.steps = 50;
  options.constant_steps = 50;
  options.constant_step = 1.0 * kDeg;
  const CycleAnalysis a = AnalyzeCycle(*problem_, reference_->tape, options);
  ASSERT_TRUE(a.nominal_survives);
  EXPECT_LE(a.survived_low, problem_->terrain_nominal + 1e-12);
  EXPECT_GE(a.survived_high, problem_->terrain_nominal - 1e-12);
  // Measured (docs/RESULTS.md): the passive cycle with LQR walks constant slopes from 3.5 to 5.6
  // degrees, not 2 or 8.
  EXPECT_GT(a.survived_low, 2.0 * kDeg);
  EXPECT_LT(a.survived_high, 8.0 * kDeg);
  EXPECT_EQ(a.mfpt.falls, 4 - a.monte_carlo.survivors);
  const nlohmann::json j = CycleAnalysisJson(a, *problem_, options);
  EXPECT_EQ(j["monte_carlo"]["falls"].size(), static_cast<std::size_t>(a.mfpt.falls));
  int grouped = 0;
  for (const auto& [reason, count] : j["monte_carlo"]["falls_by_reason"].items()) {
    EXPECT_EQ(reason.find_first_of("0123456789"), std::string::npos) << reason;
    grouped += count.get<int>();
  }
  EXPECT_EQ(grouped, a.mfpt.falls);
}

}  // namespace
}  // namespace rlc

// The rough-terrain simulator: the paper's baseline (the passive 5-degree cycle tracked by LQR
// falls within a few steps on slopes uniform in [2, 8] degrees, yet walks indefinitely on its own
// slope), reproducibility across seeds and thread counts, and the reports.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/json_reader.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "solver/simulator.h"
#include "test_support.h"

namespace rlc {
namespace {

using nlohmann::json;

constexpr double kDeg = std::numbers::pi / 180.0;

json RoughJson() { return ParseJsonText(test_support::ReadSourceFile("examples/compass_gait_rough.json")); }

json ConstantSlopeJson() {
  json doc = RoughJson();
  doc["terrain"]["distribution"] = {{"type", "discrete"}, {"values", {5.0}}};
  return doc;
}

// The problem and its passive reference, built once for the suite.
struct Scenario {
  Problem problem;
  PassiveReference reference;
};

const Scenario& Rough() {
  static const Scenario scenario = [] {
    Scenario s{ParseProblem(RoughJson()), {}};
    s.reference = MakePassiveReference(s.problem);
    return s;
  }();
  return scenario;
}

const Scenario& Constant() {
  static const Scenario scenario = [] {
    Scenario s{ParseProblem(ConstantSlopeJson()), {}};
    s.reference = MakePassiveReference(s.problem);
    return s;
  }();
  return scenario;
}

SimulationReport Simulate(const Scenario& s, int walkers, int steps, std::uint64_t seed, int threads = 0,
                          TrackingIndex index = TrackingIndex::kTime) {
  SimulationOptions options;
  options.walkers = walkers;
  options.steps = steps;
  options.seed = seed;
  options.threads = threads;
  options.index = index;
  return SimulateWalkers(*s.problem.model, s.reference.tape, s.problem.tracking.R, s.problem.terrain,
                         options);
}

void ExpectConsistentReport(const SimulationReport& report, const Scenario& s, int steps) {
  ASSERT_FALSE(report.walkers.empty());
  EXPECT_EQ(report.steps, steps);
  double sum = 0.0;
  int survivors = 0;
  std::vector<int> counts;
  for (const WalkerOutcome& w : report.walkers) {
    sum += w.steps;
    counts.push_back(w.steps);
    EXPECT_GE(w.steps, 0);
    EXPECT_LE(w.steps, steps);
    if (w.survived) {
      ++survivors;
      EXPECT_EQ(w.steps, steps);
      EXPECT_TRUE(w.fall_reason.empty()) << w.fall_reason;
    } else {
      EXPECT_LT(w.steps, steps);
      EXPECT_FALSE(w.fall_reason.empty()) << "a fall without a reason after " << w.steps << " steps";
    }
    // The controller's input stays within the model's limits, and it acts.
    EXPECT_LE(w.max_abs_input, s.problem.model->input_upper()[0]);
    EXPECT_LE(w.max_abs_input, 30.0);
    EXPECT_GT(w.max_abs_input, 0.0);
    // The last terrain values: one per attempted step (the fatal one included), at most 5, each
    // a possible value of the distribution.
    const std::size_t attempted = static_cast<std::size_t>(w.survived ? steps : w.steps + 1);
    EXPECT_EQ(w.last_terrain.size(), std::min<std::size_t>(5, attempted));
    for (double h : w.last_terrain) {
      EXPECT_GE(h, s.problem.terrain.low());
      EXPECT_LE(h, s.problem.terrain.high());
    }
    EXPECT_EQ(w.final_state.size(), 4);
  }
  EXPECT_EQ(report.survivors, survivors);
  EXPECT_DOUBLE_EQ(report.mean_steps, sum / report.walkers.size());
  std::sort(counts.begin(), counts.end());
  const std::size_t n = counts.size();
  EXPECT_DOUBLE_EQ(report.median_steps, n % 2 ? counts[n / 2] : 0.5 * (counts[n / 2 - 1] + counts[n / 2]));
}

void ExpectSameWalkers(const SimulationReport& a, const SimulationReport& b) {
  ASSERT_EQ(a.walkers.size(), b.walkers.size());
  for (std::size_t i = 0; i < a.walkers.size(); ++i) {
    SCOPED_TRACE(::testing::Message() << "walker " << i);
    EXPECT_EQ(a.walkers[i].steps, b.walkers[i].steps);
    EXPECT_EQ(a.walkers[i].survived, b.walkers[i].survived);
    EXPECT_EQ(a.walkers[i].fall_reason, b.walkers[i].fall_reason);
    EXPECT_EQ(a.walkers[i].last_terrain, b.walkers[i].last_terrain);
    EXPECT_EQ(a.walkers[i].final_state, b.walkers[i].final_state);
    EXPECT_EQ(a.walkers[i].max_abs_input, b.walkers[i].max_abs_input);
  }
  EXPECT_EQ(a.mean_steps, b.mean_steps);
  EXPECT_EQ(a.survivors, b.survivors);
}

TEST(SimulatorTest, PassiveCycleWithLqrFallsQuicklyOnRoughTerrain) {
  // The paper's baseline: fewer than about 10 steps on average on slopes uniform in [2, 8] deg.
  const SimulationReport report = Simulate(Rough(), 20, 100, 2012);
  ExpectConsistentReport(report, Rough(), 100);
  EXPECT_LT(report.mean_steps, 10.0);
  EXPECT_EQ(report.survivors, 0);
  // It is not hopeless either: most walkers take at least one step.
  int stepped = 0;
  for (const WalkerOutcome& w : report.walkers) stepped += w.steps >= 1 ? 1 : 0;
  EXPECT_GE(stepped, 10);
  // The input limits are reached on rough terrain: the controller saturates.
  double largest = 0.0;
  for (const WalkerOutcome& w : report.walkers) largest = std::max(largest, w.max_abs_input);
  EXPECT_EQ(largest, 30.0);
}

TEST(SimulatorTest, WalksAThousandStepsOnItsOwnSlope) {
  const SimulationReport report = Simulate(Constant(), 4, 1000, 1);
  ExpectConsistentReport(report, Constant(), 1000);
  EXPECT_EQ(report.survivors, 4);
  EXPECT_EQ(report.mean_steps, 1000.0);
  const Eigen::VectorXd& p0 = Constant().reference.tape.x[Constant().reference.tape.post_impact_knot];
  for (const WalkerOutcome& w : report.walkers) {
    EXPECT_TRUE(w.survived);
    EXPECT_EQ(w.steps, 1000);
    // Still on the cycle, and hardly any input was needed (the simulator's integration error).
    EXPECT_LT((w.final_state - p0).norm(), 1e-6);
    EXPECT_LT(w.max_abs_input, 0.1);
    for (double h : w.last_terrain) EXPECT_EQ(h, 5.0 * kDeg);
  }
}

TEST(SimulatorTest, PhaseIndexedTrackingAlsoWalksOnTheNominalSlope) {
  const SimulationReport report = Simulate(Constant(), 2, 200, 1, 0, TrackingIndex::kPhase);
  ExpectConsistentReport(report, Constant(), 200);
  EXPECT_EQ(report.survivors, 2);
}

TEST(SimulatorTest, SameSeedSameWalkersWhateverTheThreadCount) {
  const SimulationReport one = Simulate(Rough(), 12, 50, 77, 1);
  const SimulationReport again = Simulate(Rough(), 12, 50, 77, 1);
  const SimulationReport three = Simulate(Rough(), 12, 50, 77, 3);
  const SimulationReport all = Simulate(Rough(), 12, 50, 77, 0);
  ExpectSameWalkers(one, again);
  ExpectSameWalkers(one, three);
  ExpectSameWalkers(one, all);
  // A walker's outcome does not depend on how many walkers run beside it.
  const SimulationReport fewer = Simulate(Rough(), 5, 50, 77, 2);
  for (std::size_t i = 0; i < fewer.walkers.size(); ++i) {
    EXPECT_EQ(fewer.walkers[i].steps, one.walkers[i].steps) << i;
    EXPECT_EQ(fewer.walkers[i].last_terrain, one.walkers[i].last_terrain) << i;
  }
}

TEST(SimulatorTest, DifferentSeedsDiffer) {
  const SimulationReport a = Simulate(Rough(), 12, 50, 77, 1);
  const SimulationReport b = Simulate(Rough(), 12, 50, 78, 1);
  int differing = 0;
  for (std::size_t i = 0; i < a.walkers.size(); ++i) {
    differing += a.walkers[i].last_terrain != b.walkers[i].last_terrain ? 1 : 0;
  }
  EXPECT_EQ(differing, 12);
  // Within one run the walkers see different terrain too.
  EXPECT_NE(a.walkers[0].last_terrain, a.walkers[1].last_terrain);
}

TEST(SimulatorTest, ReportJsonInTheProblemsUnit) {
  SimulationOptions options;
  options.walkers = 3;
  options.steps = 20;
  options.seed = 5;
  const Scenario& s = Rough();
  const SimulationReport report = SimulateWalkers(*s.problem.model, s.reference.tape,
                                                  s.problem.tracking.R, s.problem.terrain, options);
  const json out = SimulationReportJson(report, s.problem, options);
  EXPECT_EQ(out.at("walker_count"), 3);
  EXPECT_EQ(out.at("steps"), 20);
  EXPECT_EQ(out.at("seed"), 5);
  EXPECT_EQ(out.at("index"), "time");
  EXPECT_EQ(out.at("terrain_unit"), "deg");
  EXPECT_EQ(out.at("mean_steps").get<double>(), report.mean_steps);
  EXPECT_EQ(out.at("survivors"), report.survivors);
  ASSERT_EQ(out.at("walkers").size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    const json& w = out.at("walkers")[i];
    EXPECT_EQ(w.at("steps"), report.walkers[i].steps);
    EXPECT_EQ(w.at("final_state").size(), 4u);
    if (report.walkers[i].survived) {
      EXPECT_TRUE(w.at("fall_reason").is_null());
    } else {
      EXPECT_EQ(w.at("fall_reason"), report.walkers[i].fall_reason);
    }
    ASSERT_EQ(w.at("last_terrain").size(), report.walkers[i].last_terrain.size());
    for (std::size_t k = 0; k < report.walkers[i].last_terrain.size(); ++k) {
      const double deg = w.at("last_terrain")[k];
      EXPECT_GE(deg, 2.0);
      EXPECT_LE(deg, 8.0);
      EXPECT_NEAR(deg * kDeg, report.walkers[i].last_terrain[k], 1e-15);
    }
  }
}

TEST(SimulatorTest, ControllerIsTheReferenceInputOnTheTape) {
  // On the nominal tape the feedback term vanishes; off it, the input pushes back.
  const Scenario& s = Rough();
  const Tape& tape = s.reference.tape;
  const TrackingController controller(*s.problem.model, tape, s.problem.tracking.R, TrackingIndex::kTime);
  const double tau = tape.t[tape.post_impact_knot] + 0.2;
  EXPECT_LT(controller.Input(tau, tape.State(tau)).norm(), 1e-12);
  Eigen::VectorXd off = tape.State(tau);
  off[2] += 0.1;
  const Eigen::VectorXd u = controller.Input(tau, off);
  EXPECT_GT(std::fabs(u[0]), 1e-3);
  EXPECT_LE(std::fabs(u[0]), 30.0);
  // The time index advances with time from the step's start and is held at the tape's end.
  EXPECT_DOUBLE_EQ(controller.TapeTime(0.4, 0.1, off), 0.5);
  EXPECT_EQ(controller.TapeTime(tape.end(), 1.0, off), tape.end());
}

}  // namespace
}  // namespace rlc

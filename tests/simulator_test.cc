// The rough-terrain simulator: the paper's baseline (the passive 5-degree cycle tracked by LQR
// falls within a few steps on slopes uniform in [2, 8] degrees, yet walks indefinitely on its own
// slope), reproducibility across seeds and thread counts, and the reports.

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/json_reader.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "solver/result.h"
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
    // The controller's input stays within the model's limits, and it acts; what it asked for is
    // at least what it applied.
    EXPECT_LE(w.max_abs_input, s.problem.model->input_upper()[0]);
    EXPECT_GT(w.max_abs_input, 0.0);
    EXPECT_GE(w.max_abs_demand, w.max_abs_input);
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
  // The input limits are reached on rough terrain: the controller asks for more than 30 N m and
  // the clip holds it there (without the clip the applied torque would be the demand).
  double largest = 0.0, demand = 0.0;
  for (const WalkerOutcome& w : report.walkers) {
    largest = std::max(largest, w.max_abs_input);
    demand = std::max(demand, w.max_abs_demand);
  }
  EXPECT_EQ(largest, 30.0);
  EXPECT_GT(demand, 30.0);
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

// The same tape's data without its phases (Tape::ComputePhases not run) or without its cost-to-go.
Tape CopyOfTheKnots(const Tape& tape, bool with_cost_to_go) {
  Tape bare;
  bare.t = tape.t;
  bare.x = tape.x;
  bare.xdot = tape.xdot;
  bare.u = tape.u;
  if (with_cost_to_go) {
    bare.S = tape.S;
    bare.Sdot = tape.Sdot;
  }
  bare.post_impact_knot = tape.post_impact_knot;
  bare.pre_impact_knot = tape.pre_impact_knot;
  return bare;
}

TEST(SimulatorTest, ControllerRefusesATapeItCannotTrack) {
  const Scenario& s = Rough();
  const HybridModel& model = *s.problem.model;
  const Eigen::MatrixXd& R = s.problem.tracking.R;
  const Tape without_cost_to_go = CopyOfTheKnots(s.reference.tape, false);
  EXPECT_THROW(TrackingController(model, without_cost_to_go, R, TrackingIndex::kTime), std::invalid_argument);
  // The open-loop cycle needs no cost-to-go.
  EXPECT_NO_THROW(TrackingController(model, without_cost_to_go, R, TrackingIndex::kTime, false));
  Tape one_knot = CopyOfTheKnots(s.reference.tape, true);
  for (auto* v : {&one_knot.x, &one_knot.xdot, &one_knot.u}) v->resize(1);
  one_knot.t.resize(1);
  one_knot.S.resize(1);
  one_knot.Sdot.resize(1);
  one_knot.post_impact_knot = one_knot.pre_impact_knot = 0;
  EXPECT_THROW(TrackingController(model, one_knot, R, TrackingIndex::kTime, false), std::invalid_argument);
}

TEST(SimulatorTest, AWalkersErrorReachesTheCallerOnceItsThreadsHaveJoined) {
  // A tape whose phases were never computed: every walker's first step throws std::logic_error
  // (Tape::TimeOfPhase), in the pool's threads as in the caller's. Escaping a thread, it would end
  // the process; it is rethrown from SimulateWalkers instead.
  const Scenario& s = Rough();
  const Tape bare = CopyOfTheKnots(s.reference.tape, true);
  SimulationOptions options;
  options.walkers = 6;
  options.steps = 2;
  options.threads = 3;
  EXPECT_THROW(SimulateWalkers(*s.problem.model, bare, s.problem.tracking.R, s.problem.terrain, options),
               std::logic_error);
  options.threads = 1;
  EXPECT_THROW(SimulateWalkers(*s.problem.model, bare, s.problem.tracking.R, s.problem.terrain, options),
               std::logic_error);
}

// The largest difference between the simulator's phase search and the solver's regula falsi over
// 1,001 phases spanning the tape.
double LargestPhaseSearchDifference(const Tape& tape, const HybridModel& model) {
  Eigen::VectorXd scratch;
  const double first = tape.phases().front(), last = tape.phases().back();
  double largest = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    const double phase = first + (last - first) * k / 1000.0;
    largest = std::max(largest, std::fabs(tape.TimeOfPhaseByNewton(model, phase, &scratch) -
                                          tape.TimeOfPhase(model, phase, &scratch)));
  }
  return largest;
}

// The phase search of the simulator's hot path finds the same tape time as the solver's, to
// rounding, over the whole tape, and clamps at its ends.
// The interval search's hint only saves the bisection: any hint, right, wrong or out of range,
// gives the interval that bisection gives, at the ends' clamps and on the knots too.
TEST(SimulatorTest, AnIntervalHintNeverChangesTheInterval) {
  const std::vector<double> knots{0.0, 0.1, 0.25, 0.3, 0.7};
  const int last = static_cast<int>(knots.size()) - 2;
  for (const double value : {-1.0, 0.0, 0.05, 0.1, 0.2, 0.25, 0.299, 0.3, 0.5, 0.7, 0.8}) {
    // Bisection's answer written out: the last knot at or below the value, clamped to [0, last].
    int expected = 0;
    for (int i = 0; i <= last; ++i) {
      if (knots[i] <= value) expected = i;
    }
    for (const int hint : {-7, -1, 0, 1, 2, 3, 4, 5, 100}) {
      EXPECT_EQ(IntervalOf(knots, value, hint), expected) << "value " << value << " hint " << hint;
    }
  }
  EXPECT_EQ(IntervalOf({0.0}, 0.5, 0), 0);  // a single knot: interval 0, as Tape::Interval says
}

TEST(SimulatorTest, NewtonPhaseSearchFindsTheSameTimeAsRegulaFalsi) {
  const LoadedResult loaded = LoadResult(
      ParseJsonText(test_support::ReadSourceFile("tests/data/reference_outcomes/compass_gait_survival.result.json")));
  const Tape& tape = loaded.tape;
  const HybridModel& model = *loaded.problem.model;
  ASSERT_GE(model.PhaseComponent(), 0);
  EXPECT_LT(LargestPhaseSearchDifference(tape, model), 1e-12);
  Eigen::VectorXd scratch;
  const double first = tape.phases().front(), last = tape.phases().back();
  EXPECT_EQ(tape.TimeOfPhaseByNewton(model, first - 0.1, &scratch), tape.start());
  EXPECT_EQ(tape.TimeOfPhaseByNewton(model, last + 0.1, &scratch), tape.end());
}

// The same for a phase that reads several state components (the five-link biped's hip position):
// there the interval's cubic is only an estimate, off by about 1e-7 s on knots 0.1 s apart, and
// the search must finish on the model's phase itself.
TEST(SimulatorTest, NewtonPhaseSearchFindsTheSameTimeForAPointsPhase) {
  const Problem problem = ParseProblem(ParseJsonText(test_support::ReadSourceFile("examples/five_link_biped_stairs.json")));
  const HybridModel& model = *problem.model;
  ASSERT_LT(model.PhaseComponent(), 0);
  // The robot turned about its hip (the torso's angle) with the stance knee bending: the phase
  // (the hip's horizontal offset from the stance foot) reads both, and neither is cubic in time.
  const int n = model.num_states() / 2;
  Tape tape;
  for (const double sense : {1.0, -1.0}) {
    tape = Tape();
    for (int k = 0; k <= 10; ++k) {
      const double time = 0.1 * k;
      Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * n), rate = Eigen::VectorXd::Zero(2 * n);
      x[0] = sense * 0.6 * std::sin(time - 0.5);
      rate[0] = sense * 0.6 * std::cos(time - 0.5);
      x[2] = 0.2 * time * time;  // the stance knee
      rate[2] = 0.4 * time;
      x.tail(n) = rate.head(n);
      tape.t.push_back(time);
      tape.x.push_back(x);
      tape.xdot.push_back(rate);
      tape.u.push_back(Eigen::VectorXd::Zero(model.num_inputs()));
    }
    if (model.Phase(tape.x.back()) > model.Phase(tape.x.front())) break;
  }
  tape.ComputePhases(model);
  EXPECT_LT(LargestPhaseSearchDifference(tape, model), 1e-12);
}

// The tracker's input has a kink at every tape knot. Integration steps end there (a step across
// one is rejected and its successors start small): with the time index exactly at the knots'
// step times, with the phase index where the state's phase reaches a knot's (predicted from its
// rate, so up to a sliver).
TEST(SimulatorTest, IntegrationStepsEndAtTheTapeKnots) {
  const LoadedResult loaded = LoadResult(
      ParseJsonText(test_support::ReadSourceFile("tests/data/reference_outcomes/compass_gait_survival.result.json")));
  const Tape& tape = loaded.tape;
  const HybridModel& model = *loaded.problem.model;
  for (const TrackingIndex index : {TrackingIndex::kTime, TrackingIndex::kPhase}) {
    SCOPED_TRACE(Name(index));
    const TrackingController controller(model, tape, loaded.problem.tracking.R, index);
    const Eigen::VectorXd& x0 = tape.x[tape.post_impact_knot];
    const double tau0 = tape.t[tape.post_impact_knot];
    StepOptions options{SimulationOptions().ode, 2.0, true};
    const TrackedStep step = TakeTrackedStep(model, controller, x0, loaded.problem.terrain_nominal, options);
    ASSERT_TRUE(step.x_post.has_value()) << step.fall_reason;
    const std::vector<OdeStep>& steps = step.outcome.trajectory;
    ASSERT_GT(steps.size(), 20u);
    // The knot coordinate at a step's ends: step time or phase.
    const auto coordinate = [&](double t, const Eigen::VectorXd& x) {
      return index == TrackingIndex::kTime ? t + tau0 : model.Phase(x);
    };
    const std::vector<double>& knots = index == TrackingIndex::kTime ? tape.t : tape.phases();
    int inside = 0, ends = 0;
    for (const OdeStep& s : steps) {
      const double a = coordinate(s.t0, s.x0), b = coordinate(s.t1, s.x1);
      const double width = b - a;
      for (double knot : knots) {
        if (knot <= a || knot >= b) continue;
        // A knot strictly inside a step: allowed only within a sliver of its ends.
        const double from_end = std::min(knot - a, b - knot) / width;
        if (from_end > (index == TrackingIndex::kTime ? 1e-6 : 1e-3)) ++inside;
      }
      for (double knot : knots) {
        if (std::fabs(knot - b) <= 1e-6 * std::fabs(width)) ++ends;
      }
    }
    EXPECT_EQ(inside, 0);
    // The step crosses most of the tape's knots, each at a step's end (the time index exactly).
    if (index == TrackingIndex::kTime) {
      EXPECT_GT(ends, 20);
    }
  }
}

// A knot is strong where u*'s slope jumps by more than 1e-3 of the input's range over an
// interval: on a tape whose input is linear but for one bend, that knot alone.
TEST(SimulatorTest, StrongKnotsAreWhereTheReferenceInputBends) {
  const LoadedResult loaded = LoadResult(
      ParseJsonText(test_support::ReadSourceFile("tests/data/reference_outcomes/compass_gait_robust.result.json")));
  const HybridModel& model = *loaded.problem.model;
  Tape tape = loaded.tape;
  const double range = model.input_upper()[0] - model.input_lower()[0];
  for (int k = 0; k < tape.size(); ++k) tape.u[k][0] = 0.5 * range * (tape.t[k] - tape.t[0]);
  const std::vector<bool> straight = TrackingController::StrongKnots(tape, model);
  EXPECT_EQ(std::count(straight.begin(), straight.end(), true), 0);
  const int bend = tape.size() / 2;
  const double h = std::min(tape.t[bend] - tape.t[bend - 1], tape.t[bend + 1] - tape.t[bend]);
  for (const double size : {2e-3, 0.5e-3}) {  // the bend's size in u over the shorter interval, in ranges
    Tape bent = tape;
    for (int k = bend + 1; k < bent.size(); ++k) bent.u[k][0] += size * range / h * (bent.t[k] - bent.t[bend]);
    const std::vector<bool> strong = TrackingController::StrongKnots(bent, model);
    for (int k = 0; k < bent.size(); ++k) EXPECT_EQ(strong[k], k == bend && size > 1e-3) << "knot " << k << ", bend " << size;
  }
}

// The paper's cycle is bang-bang: its knots are 4.5-6.5 ms apart where a step would be 20 ms, and
// on the ramps between the limits u*'s slope jumps at each. Steps end at such strong knots even
// where knots lie closer together than a step: a trial across one fails the error test (by 1e3 to
// 1e4 tolerances), which without the strong flags cost rejected trials (an accepted step straddles
// no strong knot either way: the rejections shrink it until the knot is a step end).
TEST(SimulatorTest, IntegrationStepsEndAtTheStrongKnotsOfABangBangTape) {
  const LoadedResult loaded = LoadResult(
      ParseJsonText(test_support::ReadSourceFile("tests/data/reference_outcomes/compass_gait_robust.result.json")));
  const Tape& tape = loaded.tape;
  const HybridModel& model = *loaded.problem.model;
  const std::vector<bool> strong = TrackingController::StrongKnots(tape, model);
  const int count = static_cast<int>(std::count(strong.begin(), strong.end(), true));
  EXPECT_GE(count, 4);
  EXPECT_LT(count, tape.size() / 2);  // the saturated stretches' knots are weak
  const TrackingController controller(model, tape, loaded.problem.tracking.R, TrackingIndex::kTime);
  // Each schedule's flags are its own kinks': by time, the knots after the step's start; by phase,
  // every knot.
  for (const TrackingIndex index : {TrackingIndex::kTime, TrackingIndex::kPhase}) {
    const TrackingController c(model, tape, loaded.problem.tracking.R, index);
    const double tau0 = tape.t[tape.size() / 3];
    const KinkSchedule kinks = c.Kinks(tau0);
    ASSERT_EQ(kinks.strong.size(), kinks.at.size()) << Name(index);
    const int first = index == TrackingIndex::kTime ? tape.size() - static_cast<int>(kinks.at.size()) : 0;
    for (std::size_t j = 0; j < kinks.at.size(); ++j) {
      EXPECT_EQ(kinks.strong[j], strong[first + j]) << Name(index) << " kink " << j;
      if (index == TrackingIndex::kTime) {
        EXPECT_EQ(kinks.at[j], tape.t[first + j] - tau0);
      }
    }
  }
  TrackingController::Workspace work = controller.MakeWorkspace();
  // Walkers a little off the cycle, as on rough terrain.
  for (const double offset : {0.0, 0.01, -0.01}) {
    SCOPED_TRACE(offset);
    Eigen::VectorXd x0 = tape.x[tape.post_impact_knot];
    x0[2] += offset;
    const double tau0 = tape.TimeOfPhase(model, model.Phase(x0));  // as TakeTrackedStep takes it
    const ClippedInputLaw law{[&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& v) {
                                controller.DemandInto(tau0, t, x, &work, v);
                              },
                              model.input_lower(), model.input_upper()};
    const KinkSchedule kinks = controller.Kinks(tau0);
    KinkSchedule weak = kinks;
    weak.strong.clear();
    StepOptions options{SimulationOptions().ode, 2.0, true};
    const StepOutcome with = IntegrateStep(model, law, 0.0, x0, loaded.problem.terrain_nominal, options, &kinks);
    const StepOutcome without = IntegrateStep(model, law, 0.0, x0, loaded.problem.terrain_nominal, options, &weak);
    ASSERT_EQ(with.kind, StepOutcome::Kind::kImpact);
    ASSERT_EQ(without.kind, StepOutcome::Kind::kImpact);
    int crossed = 0;
    for (int k = 0; k < tape.size(); ++k) {
      if (!strong[k]) continue;
      const double knot = tape.t[k] - tau0;
      for (const OdeStep& s : with.trajectory) {
        if (knot <= s.t0 || knot > s.t1) continue;
        ++crossed;
        // Within a sliver of a step's end a knot is passed over: NextStepEnd's 1e-3 of the step,
        // or of the step proposed where a branch change cut the step short (a microsecond).
        EXPECT_LE(std::min(knot - s.t0, s.t1 - knot), std::max(1e-3 * (s.t1 - s.t0), 1e-6)) << "knot " << k;
      }
    }
    EXPECT_GE(crossed, 4);
    // What tells the two apart (accepted steps straddle no strong knot either way). Measured:
    // 4, 4, 3 rejected trials with the strong flags against 12, 8, 8 without (and 47, 45, 47
    // accepted steps against 53, 48, 50); the impact times 1.4e-10 to 1.2e-8 s apart.
    EXPECT_LT(with.rejected_trials, without.rejected_trials);
    EXPECT_LE(with.trajectory.size(), without.trajectory.size());
    EXPECT_NEAR(with.t_end, without.t_end, 5e-8);
  }
}

// The paper's cycle is bang-bang: its tracked input crosses the 30 N m limits several times a
// step. Each crossing is a step's end (IntegrateStep holds the clip's branch through a step and
// ends it where the demand leaves it), and the step agrees with an integration of the plain
// clipped law at a tolerance ten thousand times tighter.
TEST(SimulatorTest, IntegrationStepsEndWhereTheClippedInputChangesBranch) {
  const LoadedResult loaded = LoadResult(
      ParseJsonText(test_support::ReadSourceFile("tests/data/reference_outcomes/compass_gait_robust.result.json")));
  const Tape& tape = loaded.tape;
  const HybridModel& model = *loaded.problem.model;
  const TrackingController controller(model, tape, loaded.problem.tracking.R, TrackingIndex::kTime);
  const Eigen::VectorXd& x0 = tape.x[tape.post_impact_knot];
  const double tau0 = tape.TimeOfPhase(model, model.Phase(x0));  // as TakeTrackedStep takes it
  StepOptions options{SimulationOptions().ode, 2.0, true};
  const TrackedStep step = TakeTrackedStep(model, controller, x0, loaded.problem.terrain_nominal, options);
  ASSERT_TRUE(step.x_post.has_value()) << step.fall_reason;
  TrackingController::Workspace work = controller.MakeWorkspace();
  Eigen::VectorXd v(1);
  const double lower = model.input_lower()[0], upper = model.input_upper()[0];
  // Which side of the limits the demand is on: -1 below the lower, 1 above the upper, 0 between;
  // 2 within 1e-5 N m of a limit, where a demand that hovers at it (u* on its bound, closely
  // tracked) is left to the error test (IntegrateStep's band there: 1e-7 of the 60 N m range).
  const auto side = [&](double t, const Eigen::VectorXd& x) {
    controller.DemandInto(tau0, t, x, &work, v);
    const double near = 1e-5;
    if (std::fabs(v[0] - lower) < near || std::fabs(v[0] - upper) < near) return 2;
    return v[0] < lower ? -1 : v[0] > upper ? 1 : 0;
  };
  int crossings_inside = 0, crossings_at_ends = 0;
  int last = 2;  // the side at the end of the last step (its last point not within 1e-5 N m)
  for (const OdeStep& s : step.outcome.trajectory) {
    // The demand's side at nine points inside the step.
    const double width = s.t1 - s.t0;
    std::vector<int> sides;
    for (int k = 1; k <= 9; ++k) sides.push_back(side(s.t0 + k * width / 10, s.Interpolate(s.t0 + k * width / 10)));
    std::erase(sides, 2);
    if (sides.empty()) continue;
    if (std::adjacent_find(sides.begin(), sides.end(), std::not_equal_to<>()) != sides.end()) ++crossings_inside;
    if (last != 2 && sides.front() != last) ++crossings_at_ends;
    last = sides.back();
  }
  EXPECT_EQ(crossings_inside, 0);
  EXPECT_GE(crossings_at_ends, 2);
  // The plain clipped law (no branch held), integrated at 1e-12.
  const InputLawInto clipped = [&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& u) {
    controller.DemandInto(tau0, t, x, &work, u);
    u[0] = std::clamp(u[0], lower, upper);
  };
  StepOptions tight = options;
  tight.ode.relative_tolerance = tight.ode.absolute_tolerance = 1e-12;
  tight.record = false;
  const StepOutcome reference = IntegrateStep(model, clipped, 0.0, x0, loaded.problem.terrain_nominal, tight);
  ASSERT_EQ(reference.kind, StepOutcome::Kind::kImpact);
  // Measured: 7.8e-9 s and 3.5e-7 (the plain law at 1e-8: 3.7e-8 s and 3.2e-6).
  EXPECT_NEAR(step.outcome.t_end, reference.t_end, 2e-8);
  EXPECT_LT((step.outcome.x_end - reference.x_end).cwiseAbs().maxCoeff(), 1e-6);
}

// FitLaw's series against the exact gain (and, for the phase index, against the phase search):
// the fitted law and the exact one (an unfitted controller) at states off the tape, at points
// between and on the knots, for both indices.
TEST(SimulatorTest, TheFittedGainIsTheExactOneWithinItsTolerance) {
  for (const char* file : {"tests/data/reference_outcomes/compass_gait_survival.result.json",
                           "tests/data/reference_outcomes/five_link_biped_stairs.result.json"}) {
    SCOPED_TRACE(file);
    const LoadedResult loaded = LoadResult(ParseJsonText(test_support::ReadSourceFile(file)));
    const Tape& tape = loaded.tape;
    const HybridModel& model = *loaded.problem.model;
    const Eigen::MatrixXd& R = loaded.problem.tracking.R;
    for (const TrackingIndex index : {TrackingIndex::kTime, TrackingIndex::kPhase}) {
      SCOPED_TRACE(Name(index));
      const TrackingController exact(model, tape, R, index);
      TrackingController fitted(model, tape, R, index);
      fitted.FitLaw(1e-10);  // SimulateWalkers' at the default integration tolerance
      // Every interval of these tapes fits, within the degrees tried.
      EXPECT_EQ(fitted.fitted_intervals(), tape.size() - 1);
      EXPECT_LE(fitted.largest_fitted_degree(), 16);
      EXPECT_GE(fitted.largest_fitted_degree(), 4);
      // The phase index also has the phase's inverse fitted, on nearly every interval (the
      // survival cycle's 34 of 34, the five-link biped's 39 of 40), so that its law below mostly
      // runs without a phase search.
      if (index == TrackingIndex::kPhase) {
        EXPECT_GE(10 * fitted.phase_fitted_intervals(), 9 * (tape.size() - 1));
      } else {
        EXPECT_EQ(fitted.phase_fitted_intervals(), 0);
      }
      TrackingController::Workspace w_exact = exact.MakeWorkspace(), w_fitted = fitted.MakeWorkspace();
      Eigen::VectorXd u_exact(model.num_inputs()), u_fitted(model.num_inputs());
      double largest = 0.0;
      const double tau0 = tape.t[tape.post_impact_knot];
      for (int k = 0; k + 1 < tape.size(); ++k) {
        for (const double fraction : {0.0, 0.13, 0.5, 0.91}) {
          const double tau = tape.t[k] + fraction * (tape.t[k + 1] - tape.t[k]);
          // A state off the tape, so that the gain matters; the phase index reads the tape time
          // from the state's phase, the time index from tau0 + t.
          Eigen::VectorXd x = tape.State(tau);
          for (int c = 0; c < x.size(); ++c) x[c] += 0.01 * std::cos(1.0 + 3.0 * c + k);
          const double t = tau - tau0;
          exact.DemandInto(tau0, t, x, &w_exact, u_exact);
          fitted.DemandInto(tau0, t, x, &w_fitted, u_fitted);
          // The feedback's size, |u - u*| of the exact demand (both demands are before the clip).
          const double tau_x = exact.TapeTime(tau0, t, x, &w_exact);
          const Eigen::VectorXd feedback = u_exact - tape.Input(tau_x);
          const double bound = 1e-10 * (1.0 + feedback.cwiseAbs().maxCoeff()) * x.size();
          EXPECT_LE((u_fitted - u_exact).cwiseAbs().maxCoeff(), bound) << "knot " << k << " fraction " << fraction;
          largest = std::max(largest, (u_fitted - u_exact).cwiseAbs().maxCoeff());
        }
      }
      EXPECT_GT(largest, 0.0);  // the series is in use (it is not the exact gain to the bit)
      // The tolerance is the one asked for: near rounding, some intervals keep the exact gain.
      TrackingController tight(model, tape, R, index);
      tight.FitLaw(1e-15);
      EXPECT_LT(tight.fitted_intervals(), fitted.fitted_intervals());
      if (index == TrackingIndex::kPhase) {
        EXPECT_LT(tight.phase_fitted_intervals(), fitted.phase_fitted_intervals());
      }
      // Nothing to fit without feedback.
      TrackingController open_loop(model, tape, R, index, false);
      open_loop.FitLaw(1e-10);
      EXPECT_EQ(open_loop.fitted_intervals(), 0);
    }
  }
}

// The simulator against the build of 8c83171 (before its allocation-free path): the files in
// tests/data/reference_outcomes are `rlc simulate` outputs of that build (on results it solved,
// and on two problems' own passive references). The controller's B now comes in closed form
// instead of AD, which changes it by rounding (1e-13 relative), the arithmetic's order differs,
// and the integrator's steps end at the tape's knots, so it takes other steps; states then agree
// to about its tolerance. And a trip is now caught inside an integration step. Every walker must take the same
// number of steps and fall for the same reason, except a walker that trips inside one step, or
// whose outcome the tolerance does not determine: one that changes when the integration is made
// tighter (the paper's cycle skims the ground at the leg crossing on low slopes, where a trip is
// decided by the last digits). Survivors end in the same state. The five-link biped's outcomes are
// of af1dea3 (its allocation-free path came later, with a phase search that ends on other
// rounding); its result was solved by 7f4df57's source (the file records af1dea3, the commit that
// build was configured at).
struct ReferenceCase {
  std::string input;    // a result or a problem, under tests/data/reference_outcomes or examples
  std::string outcome;  // rlc simulate's output on it (8c83171; the five-link biped's af1dea3)
};

struct Reference {
  Problem problem;
  Tape tape;
};

Reference LoadReference(const std::string& path) {
  const json input = ParseJsonText(test_support::ReadSourceFile(path));
  Reference r;
  if (LooksLikeResult(input)) {
    LoadedResult loaded = LoadResult(input);
    r.problem = std::move(loaded.problem);
    r.tape = std::move(loaded.tape);
  } else {
    r.problem = ParseProblem(input);
    r.tape = MakePassiveReference(r.problem).tape;
  }
  return r;
}

TEST(SimulatorTest, OutcomesMatchThoseOfTheBuildBeforeTheFastPath) {
  const std::string dir = "tests/data/reference_outcomes/";
  const std::vector<ReferenceCase> cases = {
      {dir + "compass_gait_survival.result.json", dir + "survival.phase.w3.s20.seed1.json"},
      {dir + "compass_gait_robust.result.json", dir + "robust.time.w10.s30.seed1.json"},
      {dir + "compass_gait_robust.result.json", dir + "robust.phase.w6.s30.seed2.json"},
      {"examples/compass_gait_rough.json", dir + "rough.time.w10.s30.seed3.json"},
      {"examples/slip_robust.json", dir + "slip.time.w4.s30.seed1.json"},
      {dir + "five_link_biped_stairs.result.json", dir + "five_link.phase.w3.s10.seed1.json"},
  };
  int walkers = 0, same = 0, undetermined = 0, tripped_within_a_step = 0;
  for (const ReferenceCase& c : cases) {
    SCOPED_TRACE(c.outcome);
    const Reference ref = LoadReference(c.input);
    const json expected = ParseJsonText(test_support::ReadSourceFile(c.outcome));
    SimulationOptions options;
    options.walkers = expected.at("walker_count");
    options.steps = expected.at("steps");
    options.seed = expected.at("seed");
    options.index = ParseTrackingIndex(expected.at("index"), "/index");
    options.threads = 1;
    const auto simulate = [&](const SimulationOptions& o) {
      return SimulationReportJson(SimulateWalkers(*ref.problem.model, ref.tape, ref.problem.tracking.R,
                                                  ref.problem.terrain, o),
                                  ref.problem, o);
    };
    const json got = simulate(options);
    ASSERT_EQ(got.at("walkers").size(), expected.at("walkers").size());
    for (std::size_t i = 0; i < got.at("walkers").size(); ++i) {
      SCOPED_TRACE(::testing::Message() << "walker " << i);
      const json& g = got.at("walkers")[i];
      const json& e = expected.at("walkers")[i];
      ++walkers;
      if (g.at("steps") == e.at("steps") && g.at("fall_reason") == e.at("fall_reason")) {
        ++same;
        EXPECT_EQ(g.at("last_terrain"), e.at("last_terrain"));
        if (e.at("survived")) {
          for (std::size_t k = 0; k < e.at("final_state").size(); ++k) {
            EXPECT_NEAR(g.at("final_state")[k].get<double>(), e.at("final_state")[k].get<double>(), 1e-6) << k;
          }
          EXPECT_NEAR(g.at("max_abs_input").get<double>(), e.at("max_abs_input").get<double>(), 1e-6);
        }
        continue;
      }
      // Not the reference's outcome. Acceptable for two reasons only. (1) A trip inside one
      // accepted integration step, which 8c83171 could not see (it looked at the crossing only when
      // the step ended with the foot below the ground): the fatal step's last accepted state has
      // the legs crossed and the foot back above the ground.
      SimulationOptions alone = options;
      alone.walkers = static_cast<int>(i) + 1;  // a walker's terrain does not depend on the others
      alone.record_walkers = alone.walkers;
      alone.record_steps = alone.steps;
      const SimulationReport recorded = SimulateWalkers(*ref.problem.model, ref.tape, ref.problem.tracking.R,
                                                        ref.problem.terrain, alone);
      const WalkerOutcome& w = recorded.walkers[i];
      ASSERT_EQ(w.steps, g.at("steps").get<int>());
      if (w.fall_reason.find("(trip)") != std::string::npos) {
        const RecordedStep& fatal = w.recorded.back();
        const Eigen::VectorXd& last = fatal.x.back();
        const Eigen::VectorXd u = Eigen::VectorXd::Zero(ref.problem.model->num_inputs());
        if (ref.problem.model->GuardActive(last) && ref.problem.model->Guard(last, u, fatal.terrain) > 0.0) {
          ++tripped_within_a_step;
          continue;
        }
      }
      // (2) The tolerance does not decide the outcome: it changes when the integration is tighter,
      // at one of 1e-9, 1e-10 and 1e-11 (a walker on the passive cycle's rough terrain flips
      // between two outcomes along that ladder, whichever steps the integrator takes).
      bool changes = false;
      for (const double tolerance : {1e-9, 1e-10, 1e-11}) {
        SimulationOptions tight = options;
        tight.walkers = static_cast<int>(i) + 1;
        tight.ode.relative_tolerance = tight.ode.absolute_tolerance = tolerance;
        const json t = simulate(tight).at("walkers")[i];
        changes = changes || t.at("steps") != g.at("steps") || t.at("fall_reason") != g.at("fall_reason");
      }
      EXPECT_TRUE(changes) << "outcome " << g.at("steps") << " " << g.at("fall_reason") << " against the reference's "
                           << e.at("steps") << " " << e.at("fall_reason") << ", and the same at tolerances 1e-9 to 1e-11";
      ++undetermined;
    }
  }
  // The exceptions stay exceptions.
  EXPECT_EQ(walkers, 36);
  EXPECT_LE(undetermined + tripped_within_a_step, 2) << same << " of " << walkers << " walkers as the reference";
}

// And for a phase that is a function of one component, not the component itself: the SLIP's
// -ydot / g (its PhaseComponent is ydot's). The cubic of the component is not the phase's.
TEST(SimulatorTest, NewtonPhaseSearchFindsTheSameTimeForTheSlipsPhase) {
  const Reference ref = LoadReference("examples/slip_robust.json");
  const HybridModel& model = *ref.problem.model;
  Tape tape = ref.tape;
  tape.ComputePhases(model);
  ASSERT_GE(model.PhaseComponent(), 0);
  ASSERT_NE(tape.phases()[1], tape.x[1][model.PhaseComponent()]);
  EXPECT_LT(LargestPhaseSearchDifference(tape, model), 1e-12);
}

}  // namespace
}  // namespace rlc

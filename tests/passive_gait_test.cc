// The passive limit cycle: Newton on the return map from a rough guess, the classic gait on
// 0.0525 rad (stable) and the one on 5 degrees (unstable), impact location, and an independent
// re-integration of the found cycle.

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "models/compass_gait.h"
#include "solver/hybrid_step.h"
#include "solver/passive_gait.h"
#include "test_support.h"

namespace rlc {
namespace {

using test_support::DefaultCompassGait;

constexpr double kClassicSlope = 0.0525;
constexpr double kFiveDegrees = 5.0 * std::numbers::pi / 180.0;

Eigen::VectorXd Vec4(double a, double b, double c, double d) {
  Eigen::VectorXd x(4);
  x << a, b, c, d;
  return x;
}

InputLaw Zero() {
  return [](double, const Eigen::VectorXd&) { return Eigen::VectorXd::Zero(1); };
}

// Checks shared by both slopes: the found state is a post-impact state that the return map sends
// to itself.
void ExpectIsACycle(const CompassGait& model, const PassiveGait& gait, double slope) {
  const Eigen::VectorXd& x = gait.post_impact_state;
  ASSERT_EQ(x.size(), 4);
  EXPECT_EQ(gait.terrain, slope);
  // Post-impact: on the impact surface, swing leg behind (the legs have just swapped).
  EXPECT_NEAR(x[0] + x[1], 2.0 * slope, 1e-9);
  EXPECT_LT(x[0], x[1]);
  EXPECT_FALSE(model.GuardActive(x));
  // The return map closes, recomputed here rather than trusted from the report.
  const PassiveGaitOptions options;
  double period = 0.0;
  const Eigen::VectorXd next = ReturnMap(model, x, slope, options.step, &period);
  EXPECT_LT((next - x).norm(), 1e-9);
  EXPECT_LT(gait.residual, 1e-9);
  EXPECT_NEAR(period, gait.period, 1e-12);
  ASSERT_EQ(gait.return_map_eigenvalues.size(), 4u);
  for (std::size_t i = 1; i < gait.return_map_eigenvalues.size(); ++i) {
    EXPECT_GE(std::abs(gait.return_map_eigenvalues[i - 1]), std::abs(gait.return_map_eigenvalues[i]));
  }
  // Every post-impact state lies on the 3-dimensional impact surface, so the map's Jacobian is
  // singular: one eigenvalue vanishes (to the accuracy of its finite differences).
  EXPECT_LT(std::abs(gait.return_map_eigenvalues.back()), 1e-5);
}

TEST(PassiveGaitTest, ClassicGaitFromARoughGuessIsStable) {
  const CompassGait model = DefaultCompassGait();
  for (const Eigen::VectorXd& guess :
       {Vec4(-0.3, 0.4, 1.3, 0.5), Vec4(-0.25, 0.3, 1.1, 0.3),
        Eigen::VectorXd(PassiveGaitGuess(model, kClassicSlope) + Vec4(0.03, -0.02, -0.15, 0.2))}) {
    SCOPED_TRACE(::testing::Message() << "guess [" << guess.transpose() << "]");
    const PassiveGait gait = FindPassiveGait(model, kClassicSlope, guess);
    ExpectIsACycle(model, gait, kClassicSlope);
    EXPECT_GT(gait.period, 0.72);
    EXPECT_LT(gait.period, 0.75);
    EXPECT_TRUE(gait.stable);
    for (const auto& eigenvalue : gait.return_map_eigenvalues) EXPECT_LT(std::abs(eigenvalue), 1.0);
    // The classic gait (Goswami et al.; Drake's compass gait): stance -0.219, swing 0.324.
    EXPECT_NEAR(gait.post_impact_state[0], -0.2188, 1e-3);
    EXPECT_NEAR(gait.post_impact_state[1], 0.3238, 1e-3);
    EXPECT_GT(gait.iterations, 0);
  }
}

TEST(PassiveGaitTest, FiveDegreeGaitExistsAndIsUnstable) {
  const CompassGait model = DefaultCompassGait();
  const PassiveGait gait = FindPassiveGait(model, kFiveDegrees, PassiveGaitGuess(model, kFiveDegrees));
  ExpectIsACycle(model, gait, kFiveDegrees);
  EXPECT_FALSE(gait.stable);
  EXPECT_GT(std::abs(gait.return_map_eigenvalues.front()), 1.0);
  // A steeper slope: a longer step than the classic gait's.
  EXPECT_GT(gait.post_impact_state[1] - gait.post_impact_state[0], 2 * 0.27);
  EXPECT_GT(gait.period, 0.7);
  EXPECT_LT(gait.period, 0.8);
}

TEST(PassiveGaitTest, ImpactIsLocatedOnTheGuard) {
  const CompassGait model = DefaultCompassGait();
  const PassiveGait gait = FindPassiveGait(model, kClassicSlope, PassiveGaitGuess(model, kClassicSlope));
  // With the search's own options and with the looser ones of the rough-terrain simulator.
  StepOptions loose;
  loose.ode = OdeOptions{1e-8, 1e-8, 1e-3, 0.02, 200000};
  loose.guard_tolerance = 1e-12;
  for (const StepOptions& options : {PassiveGaitOptions{}.step, loose}) {
    SCOPED_TRACE(::testing::Message() << "ode tolerance " << options.ode.relative_tolerance);
    const StepOutcome step =
        IntegrateStep(model, Zero(), 0.0, gait.post_impact_state, kClassicSlope, options);
    ASSERT_EQ(step.kind, StepOutcome::Kind::kImpact) << step.fall_reason;
    EXPECT_LT(step.guard_residual, 1e-10);
    // Recomputed from the located state, not taken from the report.
    EXPECT_LT(std::fabs(model.Guard(step.x_end, step.u_end, kClassicSlope)), 1e-10);
    EXPECT_TRUE(model.GuardActive(step.x_end));
    EXPECT_NEAR(step.t_end, gait.period, 1e-6);
    EXPECT_EQ(step.u_end.size(), 1);
  }
}

TEST(PassiveGaitTest, RecordedStepEndsOnTheGuard) {
  const CompassGait model = DefaultCompassGait();
  const PassiveGait gait = FindPassiveGait(model, kClassicSlope, PassiveGaitGuess(model, kClassicSlope));
  StepOptions options = PassiveGaitOptions{}.step;
  options.record = true;
  const StepOutcome step = IntegrateStep(model, Zero(), 0.0, gait.post_impact_state, kClassicSlope, options);
  ASSERT_EQ(step.kind, StepOutcome::Kind::kImpact);
  ASSERT_FALSE(step.trajectory.empty());
  EXPECT_EQ(step.trajectory.front().t0, 0.0);
  EXPECT_EQ(step.trajectory.back().t1, step.t_end);
  EXPECT_EQ(step.trajectory.back().x1, step.x_end);
  for (std::size_t i = 1; i < step.trajectory.size(); ++i) {
    EXPECT_EQ(step.trajectory[i].t0, step.trajectory[i - 1].t1);
  }
}

TEST(PassiveGaitTest, IndependentReintegrationClosesTheCycle) {
  const CompassGait model = DefaultCompassGait();
  for (const double slope : {kClassicSlope, kFiveDegrees}) {
    SCOPED_TRACE(::testing::Message() << "slope " << slope);
    const PassiveGait gait = FindPassiveGait(model, slope, PassiveGaitGuess(model, slope));
    const Eigen::VectorXd& x = gait.post_impact_state;

    // (a) Fixed-step RK4 with its own event location: nothing of the library's integrator.
    const test_support::GuardCrossing impact =
        test_support::Rk4ToGuard(model, x, slope, 1e-4, 5.0);
    const Eigen::VectorXd next = model.Reset(impact.x, Eigen::VectorXd::Zero(1));
    EXPECT_LT((next - x).norm(), 1e-8) << "RK4 closes at [" << next.transpose() << "]";
    EXPECT_NEAR(impact.t, gait.period, 1e-8);

    // (b) The library's DOPRI5 at a much looser tolerance than the search used.
    StepOptions options;
    options.ode = OdeOptions{1e-8, 1e-8, 1e-3, 0.02, 200000};
    double period = 0.0;
    const Eigen::VectorXd loose = ReturnMap(model, x, slope, options, &period);
    EXPECT_LT((loose - x).norm(), 1e-5);
    EXPECT_NEAR(period, gait.period, 1e-6);
  }
}

TEST(PassiveGaitTest, NoGaitOnLevelGroundIsAnError) {
  // Without a slope the walker has no energy source: the search reports failure, not a gait.
  const CompassGait model = DefaultCompassGait();
  EXPECT_THROW(FindPassiveGait(model, 0.0, PassiveGaitGuess(model, 0.0)), std::runtime_error);
}

TEST(PassiveGaitTest, AGuessThatFallsIsAnError) {
  // Too slow a stance leg: the first step already falls (the hip drops below the ground).
  const CompassGait model = DefaultCompassGait();
  EXPECT_THROW(FindPassiveGait(model, kClassicSlope, Vec4(-0.3, 0.4, 1.0, 0.5)), std::runtime_error);
}

TEST(PassiveGaitTest, ReturnMapOfAFallingStateThrows) {
  const CompassGait model = DefaultCompassGait();
  // Falling backwards: the stance leg rotates the wrong way and passes 90 degrees.
  EXPECT_THROW(ReturnMap(model, Vec4(-0.2, 0.3, -2.0, 0.0), kClassicSlope, PassiveGaitOptions{}.step),
               std::runtime_error);
}

TEST(PassiveGaitTest, TapeCoversTheCycleAndItsMargins) {
  const CompassGait model = DefaultCompassGait();
  const PassiveGait gait = FindPassiveGait(model, kFiveDegrees, PassiveGaitGuess(model, kFiveDegrees));
  const double margin = 0.5 * gait.period;
  const Tape tape = PassiveTape(model, gait, margin, margin);
  const int p0 = tape.post_impact_knot, c0 = tape.pre_impact_knot;
  ASSERT_GT(p0, 0);
  ASSERT_GT(c0, p0);
  ASSERT_GT(tape.size(), c0 + 1);
  EXPECT_EQ(tape.t.front(), 0.0);
  EXPECT_NEAR(tape.t[p0], margin, 1e-12);
  EXPECT_NEAR(tape.t[c0] - tape.t[p0], gait.period, 1e-9);
  EXPECT_NEAR(tape.end() - tape.t[c0], margin, 1e-12);
  EXPECT_EQ(tape.x[p0], gait.post_impact_state);
  EXPECT_LT(std::fabs(model.Guard(tape.x[c0], tape.u[c0], kFiveDegrees)), 1e-10);
  // The impact closes the tape: Reset(c0) is p0.
  EXPECT_LT((model.Reset(tape.x[c0], tape.u[c0]) - tape.x[p0]).norm(), 1e-9);
  for (int i = 1; i < tape.size(); ++i) {
    ASSERT_GT(tape.t[i], tape.t[i - 1]);
    ASSERT_GT(tape.phases()[i], tape.phases()[i - 1]);
  }
  // The interpolated state follows the flow between knots (Hermite of the integrated knots).
  for (int i = 0; i + 1 < tape.size(); i += 7) {
    const double mid = 0.5 * (tape.t[i] + tape.t[i + 1]);
    const Eigen::VectorXd rate = tape.StateRate(mid);
    const Eigen::VectorXd flow = model.Flow(tape.State(mid), Eigen::VectorXd::Zero(1));
    EXPECT_LT((rate - flow).norm(), 1e-5 * (1.0 + flow.norm())) << "t = " << mid;
  }
  // The phase is inverted.
  const double tau = tape.t[p0] + 0.3 * gait.period;
  EXPECT_NEAR(tape.TimeOfPhase(model, model.Phase(tape.State(tau))), tau, 1e-10);
}

// The guard's strike on a tape where the foot grazes the ground as the legs cross. On the 5-degree
// passive tape the legs cross at stance angle st_a, where the compass gait's guard h - st_a is the
// foot's clearance of a slope h: a slope just below st_a puts the foot below the ground there.
TEST(PassiveGaitTest, GuardStrikeOfAFootThatGrazesWhereTheLegsCross) {
  const CompassGait model = DefaultCompassGait();
  const PassiveGait gait = FindPassiveGait(model, kFiveDegrees, PassiveGaitGuess(model, kFiveDegrees));
  Tape tape = PassiveTape(model, gait, 0.5 * gait.period, 0.5 * gait.period);
  const int from = tape.post_impact_knot + 1;
  // The crossing, located here on the interpolant by bisection of st - sw.
  double lo = tape.t[from], hi = tape.t[tape.pre_impact_knot];
  ASSERT_FALSE(model.GuardActive(tape.State(lo)));
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (model.GuardActive(tape.State(mid)) ? hi : lo) = mid;
  }
  const double st_a = tape.State(hi)[0];
  // A knot 1e-7 s after the crossing, on the same interpolant (a cubic split where its value and
  // slope are kept is the same cubic): there the grazing foot below is still below the ground,
  // as at the re-integrated tape's knot that the verdict once took for the strike.
  {
    const double t_knot = hi + 1e-7;
    const int i = tape.Interval(t_knot) + 1;
    const Eigen::VectorXd x = tape.State(t_knot), xdot = tape.StateRate(t_knot), u = tape.Input(t_knot);
    tape.t.insert(tape.t.begin() + i, t_knot);
    tape.x.insert(tape.x.begin() + i, x);
    tape.xdot.insert(tape.xdot.begin() + i, xdot);
    tape.u.insert(tape.u.begin() + i, u);
    ++tape.pre_impact_knot;
    ASSERT_GT(i, from);
    ASSERT_TRUE(model.GuardActive(tape.x[i]));
    ASSERT_LT(model.Guard(tape.x[i], tape.u[i], st_a - 1e-6), 0.0);
  }
  const auto guard = [&](double t, double h) { return model.Guard(tape.State(t), tape.Input(t), h); };

  // 1e-6 below: the strike is the guard's next zero from above, after the foot has come up.
  const double below = st_a - 1e-6;
  const GuardStrike grazed = FindGuardStrike(model, tape, from, below);
  EXPECT_NEAR(grazed.activation_time, hi, 1e-12);
  EXPECT_NEAR(grazed.guard_at_activation, -1e-6, 1e-9);
  EXPECT_GT(grazed.time, grazed.activation_time + 0.1 * gait.period);
  EXPECT_LT(std::fabs(guard(grazed.time, below)), 1e-9);
  EXPECT_GT(guard(grazed.time - 1e-3, below), 0.0);
  try {
    FirstGuardCrossing(model, tape, from, below);
    ADD_FAILURE() << "a foot below the ground where the legs cross is accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("slope"), std::string::npos) << what;
    EXPECT_NE(what.find("below that ground: guard -"), std::string::npos) << what;
  }

  // 1e-6 above: the same strike, and nothing to complain of.
  const double above = st_a + 1e-6;
  const GuardStrike clear = FindGuardStrike(model, tape, from, above);
  EXPECT_NEAR(clear.guard_at_activation, 1e-6, 1e-9);
  EXPECT_GT(clear.time, clear.activation_time + 0.1 * gait.period);
  EXPECT_LT(std::fabs(guard(clear.time, above)), 1e-9);
  EXPECT_EQ(FirstGuardCrossing(model, tape, from, above), clear.time);

  // The nominal slope: the strike is the tape's own impact.
  EXPECT_NEAR(FirstGuardCrossing(model, tape, from, kFiveDegrees), tape.t[tape.pre_impact_knot], 1e-9);
}

// A clipped demand that crosses its limit just after the heel strike, inside the integration step
// that reaches the guard: the step is retaken to the crossing, and the impact inside it is located
// on the branch the step was integrated with (the limit), as the plain clipped law integrated at
// 1e-12 has it. Several crossing times, so that some fall inside that step.
TEST(PassiveGaitTest, AnImpactBeforeABranchChangeInTheSameStepIsLocatedOnTheStepsBranch) {
  const CompassGait model = DefaultCompassGait();
  const PassiveGait gait = FindPassiveGait(model, kClassicSlope, PassiveGaitGuess(model, kClassicSlope));
  const Eigen::VectorXd lower = Eigen::VectorXd::Constant(1, -0.05), upper = Eigen::VectorXd::Constant(1, 0.05);
  StepOptions options;
  options.ode = OdeOptions{1e-8, 1e-8, 1e-3, 0.02, 200000};  // the rough-terrain simulator's
  // The impact time with the input at its upper limit throughout.
  const ClippedInputLaw saturated{[](double, const Eigen::VectorXd&, Eigen::VectorXd& v) { v[0] = 1.0; }, lower, upper};
  const StepOutcome at_limit = IntegrateStep(model, saturated, 0.0, gait.post_impact_state, kClassicSlope, options);
  ASSERT_EQ(at_limit.kind, StepOutcome::Kind::kImpact) << at_limit.fall_reason;
  for (const double after : {1e-4, 3e-4, 1e-3, 2e-3, 4e-3}) {
    SCOPED_TRACE(after);
    const double t_cross = at_limit.t_end + after;
    const auto demand = [t_cross](double t, const Eigen::VectorXd&, Eigen::VectorXd& v) {
      v[0] = 0.05 + 100.0 * (t_cross - t);
    };
    const StepOutcome step =
        IntegrateStep(model, ClippedInputLaw{demand, lower, upper}, 0.0, gait.post_impact_state, kClassicSlope, options);
    const InputLawInto plain = [&](double t, const Eigen::VectorXd& x, Eigen::VectorXd& u) {
      demand(t, x, u);
      u[0] = std::clamp(u[0], lower[0], upper[0]);
    };
    StepOptions tight = options;
    tight.ode.relative_tolerance = tight.ode.absolute_tolerance = 1e-12;
    const StepOutcome reference = IntegrateStep(model, plain, 0.0, gait.post_impact_state, kClassicSlope, tight);
    ASSERT_EQ(step.kind, StepOutcome::Kind::kImpact) << step.fall_reason;
    ASSERT_EQ(reference.kind, StepOutcome::Kind::kImpact) << reference.fall_reason;
    EXPECT_NEAR(step.t_end, reference.t_end, 5e-9);
    EXPECT_LT((step.x_end - reference.x_end).cwiseAbs().maxCoeff(), 1e-7);
    EXPECT_EQ(step.u_end[0], upper[0]);
  }
}

}  // namespace
}  // namespace rlc

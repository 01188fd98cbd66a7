// Each way a step of the compass gait ends in a fall, on a constructed case: a trip (a swing foot
// below the ground where the legs cross, also when it comes back up within the same accepted
// integration step), the hip below the ground, the stance leg past 90 degrees, no heel strike in
// time; and the scuffing convention that keeps the trip out of the falls.

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "common/input_error.h"
#include "solver/hybrid_step.h"
#include "test_support.h"

namespace rlc {
namespace {

const InputLaw kNoTorque = [](double, const Eigen::VectorXd&) { return Eigen::VectorXd::Zero(1); };

Eigen::VectorXd State(double stance, double swing, double stancedot, double swingdot) {
  Eigen::VectorXd x(4);
  x << stance, swing, stancedot, swingdot;
  return x;
}

// A swing leg flung forward (6 rad/s) from behind the stance leg: the legs cross at about 0.106 rad,
// with the foot 0.056 rad of slope below the 0.05 rad ground, and 0.02 s later the foot is back
// above it. One long, loosely controlled integration step spans all of that.
constexpr double kSlope = 0.05;
Eigen::VectorXd FlungSwing() { return State(0.1, 0.3, 0.2, -6.0); }
StepOptions OneLongStep() {
  StepOptions options;
  options.ode = OdeOptions{1e-2, 1e-2, 0.06, 0.06, 100000};
  options.max_duration = 2.0;
  options.record = true;
  return options;
}

TEST(FallCriteriaTest, TripWithinOneIntegrationStepIsCaught) {
  const CompassGait model = test_support::DefaultCompassGait();
  const StepOutcome step = IntegrateStep(model, kNoTorque, 0.0, FlungSwing(), kSlope, OneLongStep());
  // The construction: the first accepted step starts with the legs uncrossed and ends with them
  // crossed and the foot back above the ground, so that its end alone shows nothing wrong.
  ASSERT_FALSE(step.trajectory.empty());
  const OdeStep& first = step.trajectory.front();
  ASSERT_FALSE(model.GuardActive(first.x0));
  ASSERT_TRUE(model.GuardActive(first.x1));
  ASSERT_GT(model.Guard(first.x1, Eigen::VectorXd::Zero(1), kSlope), 0.0);
  EXPECT_EQ(step.kind, StepOutcome::Kind::kFall);
  EXPECT_NE(step.fall_reason.find("(trip)"), std::string::npos) << step.fall_reason;
  // At the crossing, inside that first step, with the foot below the ground.
  EXPECT_GT(step.t_end, first.t0);
  EXPECT_LT(step.t_end, first.t1);
  EXPECT_NEAR(model.GuardActivation(step.x_end), 0.0, 1e-9);
  EXPECT_LT(model.Guard(step.x_end, Eigen::VectorXd::Zero(1), kSlope), -0.05);
}

TEST(FallCriteriaTest, IgnoredScuffingPassesThroughTheGroundAndStrikesFromAbove) {
  const CompassGait model = test_support::DefaultCompassGait();
  StepOptions options = OneLongStep();
  options.scuffing = Scuffing::kIgnored;
  const StepOutcome step = IntegrateStep(model, kNoTorque, 0.0, FlungSwing(), kSlope, options);
  // No trip: the foot passed below the ground and the step went on past the scuffing
  // integration step, with the guard disarmed until the foot is above the ground again (this
  // fling then falls forward: the stance leg passes 90 degrees before any heel strike).
  EXPECT_TRUE(step.scuffed);
  EXPECT_EQ(step.fall_reason.find("(trip)"), std::string::npos) << step.fall_reason;
  EXPECT_GT(step.t_end, step.trajectory.front().t1);
  EXPECT_EQ(step.fall_reason, "stance leg passed 90 degrees");
}

TEST(FallCriteriaTest, IgnoredScuffingNeverStrikesFromBelow) {
  // The classic passive gait's step on ground sloping up 0.3 rad: the foot is below it where the
  // legs cross and stays below (st + sw only grows towards the heel strike), so with scuffing
  // ignored the guard is never armed and nothing strikes; with scuffing a fall it is a trip.
  const CompassGait model = test_support::DefaultCompassGait();
  StepOptions options;
  options.ode = OdeOptions{1e-10, 1e-10, 1e-3, 0.01, 100000};
  options.max_duration = 1.0;
  options.scuffing = Scuffing::kIgnored;
  const StepOutcome step =
      IntegrateStep(model, kNoTorque, 0.0, State(-0.21877, 0.32377, 1.09287, 0.37613), -0.3, options);
  EXPECT_TRUE(step.scuffed);
  EXPECT_NE(step.kind, StepOutcome::Kind::kImpact);
  // The same with scuffing a fall: a trip.
  options.scuffing = Scuffing::kFall;
  const StepOutcome tripped =
      IntegrateStep(model, kNoTorque, 0.0, State(-0.21877, 0.32377, 1.09287, 0.37613), -0.3, options);
  EXPECT_EQ(tripped.kind, StepOutcome::Kind::kFall);
  EXPECT_NE(tripped.fall_reason.find("(trip)"), std::string::npos) << tripped.fall_reason;
}

TEST(FallCriteriaTest, FootAboveTheGroundAtTheCrossingStrikesOnTheGuard) {
  // The classic passive gait (0.0525 rad): its foot clears the ground where the legs cross, so the
  // step ends in a heel strike on the guard under either convention.
  const CompassGait model = test_support::DefaultCompassGait();
  for (const Scuffing scuffing : {Scuffing::kFall, Scuffing::kIgnored}) {
    StepOptions options;
    options.ode = OdeOptions{1e-10, 1e-10, 1e-3, 0.01, 100000};
    options.scuffing = scuffing;
    const StepOutcome step =
        IntegrateStep(model, kNoTorque, 0.0, State(-0.21877, 0.32377, 1.09287, 0.37613), 0.0525, options);
    EXPECT_EQ(step.kind, StepOutcome::Kind::kImpact) << step.fall_reason;
    EXPECT_FALSE(step.scuffed);
    EXPECT_LT(step.guard_residual, 1e-12);
    EXPECT_TRUE(model.GuardActive(step.x_end));
    EXPECT_NEAR(step.t_end, 0.73446, 1e-4);
  }
}

TEST(FallCriteriaTest, TheImpactStateIsAnIntegratedOneNotTheInterpolants) {
  // The impact's state must be a DOPRI5 sub-step from the last accepted step to the impact's time,
  // not the step's interpolant there: replay the integrator's steps (a step without kinks takes the
  // plain integrator's), and the sub-step reproduces x_end to the bit.
  const CompassGait model = test_support::DefaultCompassGait();
  StepOptions options;
  options.ode = OdeOptions{1e-8, 1e-8, 1e-3, 0.02, 100000};
  const Eigen::VectorXd x0 = State(-0.21877, 0.32377, 1.09287, 0.37613);
  const StepOutcome step = IntegrateStep(model, kNoTorque, 0.0, x0, 0.0525, options);
  ASSERT_EQ(step.kind, StepOutcome::Kind::kImpact) << step.fall_reason;
  const OdeRhsInto rhs = [&](double, const Eigen::VectorXd& x, Eigen::VectorXd& xdot) {
    model.FlowInto(x, Eigen::VectorXd::Zero(1), xdot);
  };
  Dopri5Integrator integrator(rhs, options.ode);
  integrator.Reset(0.0, x0);
  OdeStep last = integrator.Advance(options.max_duration);
  while (last.t1 < step.t_end) last = integrator.Advance(options.max_duration);
  ASSERT_LT(last.t0, step.t_end);
  Dopri5Workspace work;
  Eigen::VectorXd integrated(4);
  Dopri5Step(rhs, last.t0, last.x0, last.f0, step.t_end - last.t0, &work, &integrated);
  EXPECT_EQ(step.x_end, integrated) << (step.x_end - integrated).transpose();
  // ...and the interpolant is not the same state (the check can tell them apart).
  EXPECT_GT((last.Interpolate(step.t_end) - integrated).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT(step.guard_residual, 1e-12);
}

TEST(FallCriteriaTest, StanceLegPastNinetyDegrees) {
  // Falling forward fast on level ground: the stance angle passes pi/2 before anything else.
  const CompassGait model = test_support::DefaultCompassGait();
  StepOptions options;
  options.ode = OdeOptions{1e-8, 1e-8, 1e-3, 0.02, 100000};
  const StepOutcome step = IntegrateStep(model, kNoTorque, 0.0, State(1.2, 1.4, 4.0, 4.0), 0.0, options);
  EXPECT_EQ(step.kind, StepOutcome::Kind::kFall);
  EXPECT_EQ(step.fall_reason, "stance leg passed 90 degrees");
  EXPECT_GE(std::fabs(step.x_end[0]), M_PI / 2);
}

TEST(FallCriteriaTest, HipBelowTheGround) {
  // Falling backward on a 0.3 rad slope: the hip reaches the slope through the stance foot
  // (stance = slope - pi/2 = -1.27 rad) while the stance angle is still within 90 degrees.
  const CompassGait model = test_support::DefaultCompassGait();
  StepOptions options;
  options.ode = OdeOptions{1e-8, 1e-8, 1e-3, 0.02, 100000};
  const StepOutcome step = IntegrateStep(model, kNoTorque, 0.0, State(-1.1, -1.3, -3.0, -3.0), 0.3, options);
  EXPECT_EQ(step.kind, StepOutcome::Kind::kFall);
  EXPECT_EQ(step.fall_reason, "hip below the ground");
  EXPECT_LT(std::fabs(step.x_end[0]), M_PI / 2);
  EXPECT_LE(std::cos(step.x_end[0] - 0.3), 0.0);
}

TEST(FallCriteriaTest, NoHeelStrikeInTime) {
  // The classic passive gait's own post-impact state, given a tenth of its 0.73 s period.
  const CompassGait model = test_support::DefaultCompassGait();
  StepOptions options;
  options.ode = OdeOptions{1e-8, 1e-8, 1e-3, 0.02, 100000};
  options.max_duration = 0.07;
  const StepOutcome step =
      IntegrateStep(model, kNoTorque, 0.0, State(-0.21877, 0.32377, 1.09287, 0.37613), 0.0525, options);
  EXPECT_EQ(step.kind, StepOutcome::Kind::kTimeout);
  EXPECT_NE(step.fall_reason.find("no impact within"), std::string::npos) << step.fall_reason;
  EXPECT_NEAR(step.t_end, 0.07, 1e-12);
  // With its whole period it strikes.
  options.max_duration = 1.0;
  EXPECT_EQ(IntegrateStep(model, kNoTorque, 0.0, State(-0.21877, 0.32377, 1.09287, 0.37613), 0.0525, options).kind,
            StepOutcome::Kind::kImpact);
}

TEST(FallCriteriaTest, ScuffingNames) {
  EXPECT_EQ(ParseScuffing("fall", "/scuffing"), Scuffing::kFall);
  EXPECT_EQ(ParseScuffing("ignored", "/scuffing"), Scuffing::kIgnored);
  EXPECT_EQ(ScuffingName(Scuffing::kIgnored), "ignored");
  EXPECT_EQ(ScuffingName(Scuffing::kFall), "fall");
  try {
    ParseScuffing("sometimes", "/simulation/scuffing");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/simulation/scuffing");
  }
}

}  // namespace
}  // namespace rlc

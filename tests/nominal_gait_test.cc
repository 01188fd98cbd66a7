// The nominal stage (solver/nominal_gait.h): the five-link biped's effort-minimal periodic gait
// from its example's guess, re-checked independently: periodic through the model's reset, every
// segment re-integrated by fixed-step RK4 under the tape's linear input, the swing foot above the
// ground after lift-off, an impact that can happen.

#include <cmath>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "solver/nominal_gait.h"
#include "solver/problem.h"
#include "test_support.h"

namespace rlc {
namespace {

Problem FiveLinkProblem() {
  return ParseProblem(nlohmann::json::parse(test_support::ReadSourceFile("examples/five_link_biped_stairs.json")));
}

TEST(NominalGaitTest, TheFiveLinkGaitIsPeriodicAndObeysTheDynamics) {
  const Problem problem = FiveLinkProblem();
  const HybridModel& model = *problem.model;
  const NominalGait gait = FindNominalGait(problem, nullptr);
  ASSERT_TRUE(gait.ipopt.converged);
  EXPECT_GT(gait.effort, 0.0);
  EXPECT_NEAR(gait.period, problem.initial_guess.nominal.step_duration, 1e-12);
  const Tape& tape = gait.tape;
  const int M = problem.initial_guess.nominal.knots;
  ASSERT_EQ(tape.size(), M + 1);

  // Periodic: the reset of the last knot is the first.
  const Eigen::VectorXd post = model.Reset(tape.x.back(), tape.u.back());
  EXPECT_LE((post - tape.x.front()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LE((post - gait.post_impact_state).cwiseAbs().maxCoeff(), 1e-6);
  // The impact on the nominal ground, with the guard armed.
  EXPECT_NEAR(model.Guard(tape.x.back(), tape.u.back(), problem.terrain_nominal), 0.0, 1e-6);
  EXPECT_GT(model.GuardActivation(tape.x.back()), 0.0);
  EXPECT_FALSE(model.ImpactFault(tape.x.back(), tape.u.back()).has_value());

  // Each segment: 200 RK4 steps under the linear input from knot k reach knot k + 1 to within the
  // collocation's error (Hermite-Simpson, 24 segments of ~20 ms).
  double worst = 0.0;
  for (int k = 0; k < M; ++k) {
    const double t0 = tape.t[k], dt = tape.t[k + 1] - t0;
    Eigen::VectorXd x = tape.x[k];
    const int substeps = 200;
    for (int s = 0; s < substeps; ++s) {
      // RK4 with the input at the step's middle (linear in time, as the tape's).
      const double mid = t0 + (s + 0.5) * dt / substeps;
      x = test_support::Rk4Step(model, x, tape.Input(mid), dt / substeps);
    }
    worst = std::max(worst, (x - tape.x[k + 1]).cwiseAbs().maxCoeff());
  }
  RecordProperty("worst_segment_error", std::to_string(worst));
  EXPECT_LE(worst, 2e-3) << "a segment re-integrated misses its next knot";

  // The swing foot above the ground from lift-off to the impact (knots 1..M-1).
  for (int k = 1; k < M; ++k) {
    EXPECT_GE(model.Guard(tape.x[k], tape.u[k], problem.terrain_nominal), -1e-6) << "knot " << k;
  }
  // Inputs within the limits less the headroom.
  const double keep = 1.0 - problem.transcription.input_headroom;
  for (const Eigen::VectorXd& u : tape.u) {
    EXPECT_LE(u.cwiseAbs().maxCoeff(), keep * model.input_upper().maxCoeff() + 1e-6);
  }
}

TEST(NominalGaitTest, AGuessWithNoGaitNearItFailsWithAReason) {
  Problem problem = FiveLinkProblem();
  problem.initial_guess.nominal.step_duration = 0.02;  // far too quick a step for the torque limits
  problem.initial_guess.nominal.max_iterations = 60;
  try {
    FindNominalGait(problem, nullptr);
    ADD_FAILURE() << "a gait was found";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the nominal stage found no periodic gait"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rlc

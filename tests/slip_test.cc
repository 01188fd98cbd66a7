// The SLIP runner: its stance map against physics (energy, an independent accurate integration)
// and against bad states, its constant-angle gait, the deadbeat law, and the paper's section III-A
// result: the robust program recovers the deadbeat law (slow suite).

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "common/input_error.h"
#include "models/slip.h"
#include "solver/deadbeat.h"
#include "solver/hybrid_step.h"
#include "solver/ode.h"
#include "solver/passive_gait.h"
#include "solver/periodic_lqr.h"
#include "solver/problem.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"
#include "solver/simulator.h"
#include "solver/verification.h"
#include "test_support.h"

namespace rlc {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Slip DefaultSlip() { return Slip({}, Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 1.2)); }

Eigen::VectorXd Alpha(double a) { return Eigen::VectorXd::Constant(1, a); }

// A touchdown state falling from the default apex (1 m, 5 m/s) onto ground h at angle alpha.
Eigen::VectorXd Touchdown(const Slip& slip, double alpha, double h) {
  return slip.TouchdownState(slip.NominalApex(), alpha, h, nullptr);
}

TEST(SlipTest, StanceConservesEnergy) {
  const Slip slip = DefaultSlip();
  for (const double alpha : {0.30, 0.38, 0.45}) {
    for (const double h : {-0.05, 0.0, 0.04}) {
      const Eigen::VectorXd before = Touchdown(slip, alpha, h);
      const Eigen::VectorXd after = slip.Reset(before, Alpha(alpha));
      // m g l0 = 785 J; RK4 with Slip::kStanceSteps steps keeps the energy to well under 1 mJ.
      EXPECT_NEAR(slip.Energy(after), slip.Energy(before), 1e-3) << "alpha " << alpha << ", h " << h;
      EXPECT_GT(after[2], 0.0);
    }
  }
}

TEST(SlipTest, StanceMatchesAnIndependentAccurateIntegration) {
  const Slip slip = DefaultSlip();
  const double alpha = 0.40, h = 0.0;
  const double m = 80.0, k = 20000.0, l0 = 1.0, g = 9.81;
  const Eigen::VectorXd td = Touchdown(slip, alpha, h);
  // The stance in polar coordinates about the foot, p = r (-sin psi, cos psi) (psi falls from
  // alpha as the mass vaults forward), from the Lagrangian, integrated by DOPRI5 at 1e-12 (the
  // model uses Cartesian RK4):
  //   r'' = r psi'^2 + k/m (l0 - r) - g cos psi,   psi'' = (g sin psi - 2 r' psi') / r.
  const OdeRhs vault = [&](double, const Eigen::VectorXd& q) {
    Eigen::VectorXd d(4);
    d << q[2], q[3], q[0] * q[3] * q[3] + k / m * (l0 - q[0]) - g * std::cos(q[1]),
        (g * std::sin(q[1]) - 2.0 * q[2] * q[3]) / q[0];
    return d;
  };
  const Eigen::Vector2d e_r(-std::sin(alpha), std::cos(alpha)), e_psi(-std::cos(alpha), -std::sin(alpha));
  const Eigen::Vector2d v(td[2], td[3]);
  Eigen::VectorXd s(4);
  s << l0, alpha, v.dot(e_r), v.dot(e_psi) / l0;
  Dopri5Integrator integrator(vault, OdeOptions{1e-12, 1e-12, 1e-5, 1e-3, 1000000});
  integrator.Reset(0.0, s);
  Eigen::VectorXd prev = s;
  double t_prev = 0.0;
  for (;;) {
    const OdeStep& step = integrator.Advance(2.0);
    if (step.x1[0] >= l0 && step.t1 > 1e-3) break;
    prev = step.x1;
    t_prev = step.t1;
  }
  // Bisect the lift-off inside the last step on the dense output.
  double lo = t_prev, hi = integrator.t();
  for (int i = 0; i < 200 && hi - lo > 1e-14; ++i) {
    const double mid = 0.5 * (lo + hi);
    Dopri5Integrator again(vault, OdeOptions{1e-12, 1e-12, 1e-5, 1e-3, 1000000});
    again.Reset(t_prev, prev);
    (again.IntegrateTo(mid)[0] < l0 ? lo : hi) = mid;
  }
  Dopri5Integrator last(vault, OdeOptions{1e-12, 1e-12, 1e-5, 1e-3, 1000000});
  last.Reset(t_prev, prev);
  const Eigen::VectorXd q = last.IntegrateTo(hi);
  const double r = q[0], psi = q[1], rd = q[2], psid = q[3];
  const Eigen::Vector2d p(-r * std::sin(psi), r * std::cos(psi));
  const Eigen::Vector2d pv(-rd * std::sin(psi) - r * psid * std::cos(psi), rd * std::cos(psi) - r * psid * std::sin(psi));

  const Eigen::VectorXd lift_off = slip.Reset(td, Alpha(alpha));
  const double foot_y = td[1] - l0 * std::cos(alpha);
  EXPECT_NEAR(lift_off[0], p.x(), 1e-6);
  EXPECT_NEAR(lift_off[1], foot_y + p.y(), 1e-6);
  EXPECT_NEAR(lift_off[2], pv.x(), 1e-5);
  EXPECT_NEAR(lift_off[3], pv.y(), 1e-5);
  EXPECT_NEAR(slip.StanceDuration(td, alpha), hi, 1e-6);
}

TEST(SlipTest, ImpossibleStancesGiveClearErrors) {
  const Slip slip = DefaultSlip();
  Eigen::VectorXd rising = Touchdown(slip, 0.4, 0.0);
  rising[3] = 2.0;  // moving up and forward, away from a foot placed ahead
  rising[2] = -1.0;
  try {
    slip.Reset(rising, Alpha(0.4));
    FAIL() << "a leg that does not compress must not give a stance";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("does not compress"), std::string::npos) << e.what();
  }
  // Slow and steep: the runner falls over the foot in stance (or never lifts off).
  Eigen::VectorXd slow = Touchdown(slip, 1.1, 0.0);
  slow[2] = 0.2;
  try {
    slip.Reset(slow, Alpha(1.1));
    FAIL() << "expected a fall in stance";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("fell") != std::string::npos || what.find("compressed") != std::string::npos ||
                what.find("never lifts off") != std::string::npos)
        << what;
  }
  EXPECT_EQ(slip.FallReason(Eigen::Vector4d(0.0, -0.01, 5.0, -1.0), 0.0), std::optional<std::string>("the body hit the ground"));
  EXPECT_FALSE(slip.FallReason(Eigen::Vector4d(0.0, 0.9, 5.0, -1.0), 0.0).has_value());
}

TEST(SlipTest, ParametersAreValidatedByName) {
  EXPECT_THROW(Slip({{"stiffness", -1.0}}, Alpha(0.0), Alpha(1.2)), InputError);
  try {
    Slip({{"leg", 1.0}}, Alpha(0.0), Alpha(1.2));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/model/parameters/leg");
  }
}

TEST(SlipTest, ConstantAngleGaitHasTheNominalApexAndANeutralEnergyMode) {
  const Slip slip = DefaultSlip();
  const PassiveGait gait = FindPassiveGait(slip, 0.0, PassiveGaitGuess(slip, 0.0));
  const Eigen::VectorXd& x = gait.post_impact_state;
  EXPECT_NEAR(x[1] + x[3] * x[3] / (2 * 9.81), 1.0, 1e-9);  // apex height
  EXPECT_NEAR(x[2], 5.0, 1e-8);                              // forward speed
  // The energy is conserved: one eigenvalue of the return map is 1, so the gait is not stable.
  EXPECT_NEAR(std::abs(gait.return_map_eigenvalues.front()), 1.0, 1e-6);
  EXPECT_FALSE(gait.stable);
  // The next largest (apex height at fixed energy) is inside the unit circle: a fixed angle of
  // attack is self-stable at this speed.
  EXPECT_LT(std::abs(gait.return_map_eigenvalues[1]), 1.0);
}

// The impact's linearisation with its input part (LinearizeImpact, the impact feedback's T and
// G) against finite differences of the map it linearises, computed here by another path: the
// ballistic flight in closed form to the guard, for an angle of attack u(t) = u + udot t + du
// that moves while the runner falls, then the stance, projected onto the point of equal phase.
TEST(SlipTest, ImpactJacobiansMatchFiniteDifferencesOfTheTouchdownMap) {
  const Slip slip = DefaultSlip();
  const double g = 9.81, l0 = 1.0, h = 0.02, alpha = 0.40, alpha_rate = 0.6;
  const Eigen::VectorXd x_minus = Touchdown(slip, alpha, h);
  const Eigen::VectorXd udot = Alpha(alpha_rate);
  const Eigen::VectorXd post = slip.Reset(x_minus, Alpha(alpha));
  const Eigen::VectorXd post_rate = slip.Flow(post, Alpha(alpha));
  const auto touchdown_map = [&](const Eigen::VectorXd& dx, double du) {
    const Eigen::VectorXd x0 = x_minus + dx;
    const auto at = [&](double t) {
      Eigen::VectorXd x(4);
      x << x0[0] + x0[2] * t, x0[1] + x0[3] * t - 0.5 * g * t * t, x0[2], x0[3] - g * t;
      return x;
    };
    double t = 0.0;  // Newton on y(t) - l0 cos(u(t)) - h = 0
    for (int i = 0; i < 50; ++i) {
      const double u = alpha + alpha_rate * t + du;
      const double residual = at(t)[1] - l0 * std::cos(u) - h;
      const double rate = at(t)[3] + l0 * std::sin(u) * alpha_rate;
      t -= residual / rate;
    }
    return slip.Reset(at(t), Alpha(alpha + alpha_rate * t + du));
  };
  // The projection onto the tape point of equal phase, e = P (x+ - post).
  const Eigen::RowVectorXd dphi = slip.PhaseDerivatives(post, 1).jacobian.leftCols(4);
  const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(4, 4) - post_rate * dphi / (dphi * post_rate)(0);
  const double d = 1e-6;
  Eigen::MatrixXd T_fd(4, 4), G_fd(4, 1);
  for (int j = 0; j < 4; ++j) {
    const Eigen::VectorXd e = Eigen::VectorXd::Unit(4, j) * d;
    T_fd.col(j) = P * (touchdown_map(e, 0.0) - touchdown_map(-e, 0.0)) / (2 * d);
  }
  G_fd.col(0) = P * (touchdown_map(Eigen::VectorXd::Zero(4), d) - touchdown_map(Eigen::VectorXd::Zero(4), -d)) / (2 * d);
  const ImpactJacobians J = LinearizeImpact(slip, x_minus, Alpha(alpha), udot, h, post, post_rate);
  EXPECT_LT((J.state - T_fd).norm(), 1e-5 * T_fd.norm()) << "T =\n" << J.state << "\nfinite differences =\n" << T_fd;
  EXPECT_LT((J.input - G_fd).norm(), 1e-5 * G_fd.norm()) << "G =\n" << J.input << "\nfinite differences =\n" << G_fd;
  EXPECT_GT(G_fd.norm(), 1.0);  // the angle moves the lift-off state: the test has a subject
}

TEST(SlipTest, DeadbeatAnglesReturnTheApexOnEveryGround) {
  const Slip slip = DefaultSlip();
  const DeadbeatLaw law = ComputeDeadbeatLaw(slip, slip.NominalApex(), 0.0, -0.05, 0.05, 11);
  ASSERT_EQ(law.points.size(), 11u);
  for (const DeadbeatPoint& p : law.points) {
    const Slip::Apex next = slip.NextApex(slip.NominalApex(), p.angle, p.height);
    EXPECT_NEAR(next.height, 1.0, 1e-9) << "ground " << p.height;
    EXPECT_NEAR(next.speed, 5.0, 1e-5) << "ground " << p.height;
  }
  // Lower ground is met later, at a steeper (larger) angle: the leg swings forward as it falls.
  for (std::size_t i = 1; i < law.points.size(); ++i) {
    EXPECT_GT(law.points[i].time_since_apex, law.points[i - 1].time_since_apex);
    EXPECT_LT(law.points[i].height, law.points[i - 1].height);
    EXPECT_GT(law.points[i].angle, law.points[i - 1].angle);
  }
  EXPECT_NEAR(law.AngleAt(law.points[3].time_since_apex), law.points[3].angle, 1e-12);
  EXPECT_THROW(law.AngleAt(law.points.back().time_since_apex + 0.1), std::out_of_range);
}

// A SLIP result carries its deadbeat comparison, found by the family's name (solver/reference_law.h);
// a one-iteration solve is tape enough.
TEST(SlipTest, TheResultComparesTheTapeWithTheDeadbeatLaw) {
  nlohmann::json doc = nlohmann::json::parse(test_support::ReadSourceFile("examples/slip_robust.json"));
  doc["transcription"]["knots"] = 12;
  doc["solver"]["max_iterations"] = 1;
  const Problem problem = ParseProblem(doc);
  const SolveReport report = SolveRobustCycle(problem, nullptr);
  const Tape tape = TapeOf(*problem.model, problem.lqr, report.layout, report.solution);
  const nlohmann::json result = ResultJson(problem, report, tape, std::nullopt);
  const Slip& slip = dynamic_cast<const Slip&>(*problem.model);
  ASSERT_TRUE(result.contains("deadbeat"));
  // Not recomputed here (41 root findings take seconds): the law is of the tape's own apex, and
  // its largest difference is the largest of the listed ones.
  const nlohmann::json& d = result["deadbeat"];
  ASSERT_FALSE(d.contains("error")) << d["error"];
  const Slip::Apex apex = TapeApex(slip, tape);
  EXPECT_EQ(d["deadbeat"]["apex_height"], apex.height);
  EXPECT_EQ(d["deadbeat"]["apex_speed"], apex.speed);
  ASSERT_EQ(d["time_since_apex"].size(), 41u);
  double largest = 0.0;
  for (std::size_t i = 0; i < 41; ++i) {
    largest = std::max(largest, std::fabs(d["optimised_angle"][i].get<double>() - d["deadbeat_angle"][i].get<double>()));
  }
  EXPECT_EQ(d["max_difference"], largest);
}

// The paper's section III-A: the general program, on examples/slip_robust.json, recovers the
// deadbeat law.
class SlipRobustSlowTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    problem_ = new Problem(ParseProblem(nlohmann::json::parse(test_support::ReadSourceFile("examples/slip_robust.json"))));
    report_ = new SolveReport(SolveRobustCycle(*problem_, nullptr));
    tape_ = new Tape(TapeOf(*problem_->model, problem_->lqr, report_->layout, report_->solution));
  }
  static void TearDownTestSuite() {
    delete tape_;
    delete report_;
    delete problem_;
  }
  static const Slip& slip() { return dynamic_cast<const Slip&>(*problem_->model); }
  static Problem* problem_;
  static SolveReport* report_;
  static Tape* tape_;
};
Problem* SlipRobustSlowTest::problem_ = nullptr;
SolveReport* SlipRobustSlowTest::report_ = nullptr;
Tape* SlipRobustSlowTest::tape_ = nullptr;

// Two tests, not one per claim: ctest runs each test in its own process, which solves again.
TEST_F(SlipRobustSlowTest, ConvergesAndEverySampleLandsOnTheNominalTape) {
  ASSERT_TRUE(report_->success) << report_->ipopt.status_name << " " << report_->largest_violation.description;
  ASSERT_EQ(report_->sample_costs.size(), report_->initial_sample_costs.size());
  for (std::size_t n = 0; n < report_->sample_costs.size(); ++n) {
    if (report_->layout.samples[n].nominal) continue;  // zero from the start (periodicity)
    EXPECT_GT(report_->initial_sample_costs[n], 1e-6);
    EXPECT_LT(report_->sample_costs[n], 1e-6 * report_->initial_sample_costs[n]) << "sample " << n;
  }
  const Verification v = VerifySolution(*problem_, report_->layout, *tape_);
  EXPECT_LT(v.integrated_expected_cost, 1e-6 * report_->initial_objective);
  EXPECT_LT(v.closure_error, 1e-6);
}

TEST_F(SlipRobustSlowTest, RecoversTheDeadbeatLawAndEveryGroundReturnsTheApex) {
  ASSERT_TRUE(report_->success);
  const DeadbeatComparison c = CompareWithDeadbeat(slip(), *tape_, 0.0, problem_->terrain.low(), problem_->terrain.high());
  EXPECT_LT(c.max_difference, 0.5 * kDeg) << "largest difference " << c.max_difference / kDeg << " deg";
  // The pinned apex is the nominal one.
  EXPECT_NEAR(c.law.apex.height, 1.0, 1e-9);
  EXPECT_NEAR(c.law.apex.speed, 5.0, 1e-6);

  // From the nominal apex, one step onto each of 1,000 ground heights from the range.
  SimulationOptions options;
  options.walkers = 1000;
  options.steps = 1;
  options.seed = 7;
  const TerrainDistribution terrain = TerrainDistribution::Uniform(problem_->terrain.low(), problem_->terrain.high());
  const SimulationReport report = SimulateWalkers(slip(), *tape_, problem_->tracking.R, terrain, options);
  double worst = 0.0;
  for (const WalkerOutcome& w : report.walkers) {
    ASSERT_TRUE(w.survived) << w.fall_reason;
    const Eigen::VectorXd& x = w.final_state;
    worst = std::max(worst, std::fabs(x[1] + x[3] * x[3] / (2 * 9.81) - 1.0));
  }
  EXPECT_LT(worst, 1e-3) << "worst apex error " << worst << " m";
}

// examples/slip_rough_running.json is this program with the impact feedback (the solve does not
// read the tracking block, so this suite's tape is its solution): over consecutive steps on ground
// from [-5, 5] cm the loop is closed in apex height, within the angle limits, where the same tape
// open loop falls within about 40 steps (docs/RESULTS.md; scripts/slip-rough-running.sh walks
// 20 x 10,000 steps).
TEST_F(SlipRobustSlowTest, TheRoughRunningExampleClosesTheLoopOverConsecutiveSteps) {
  ASSERT_TRUE(report_->success);
  nlohmann::json rough = nlohmann::json::parse(test_support::ReadSourceFile("examples/slip_rough_running.json"));
  EXPECT_EQ(rough["tracking"]["impact_feedback"], true);
  rough["tracking"].erase("impact_feedback");
  EXPECT_EQ(rough, nlohmann::json::parse(test_support::ReadSourceFile("examples/slip_robust.json")))
      << "the example differs from the solved program by more than its feedback";
  EXPECT_TRUE(ParseProblem(nlohmann::json::parse(test_support::ReadSourceFile("examples/slip_rough_running.json"))).impact_feedback);

  SimulationOptions options;
  options.walkers = 20;
  options.steps = 500;
  options.seed = 1;
  options.impact_feedback = true;
  const SimulationReport closed = SimulateWalkers(slip(), *tape_, problem_->tracking.R, problem_->terrain, options);
  EXPECT_EQ(closed.survivors, 20);
  for (const WalkerOutcome& w : closed.walkers) {
    EXPECT_TRUE(w.survived) << w.fall_reason;
    const Eigen::VectorXd& x = w.final_state;
    EXPECT_NEAR(x[1] + x[3] * x[3] / (2 * 9.81), 1.0, 2e-3) << "the last apex";
    EXPECT_LE(w.max_abs_demand, 1.2) << "an angle beyond the limit was asked for";
  }
  options.impact_feedback = false;
  const SimulationReport open = SimulateWalkers(slip(), *tape_, problem_->tracking.R, problem_->terrain, options);
  EXPECT_LT(open.survivors, 5) << "open loop, the same tape walks as far";
}

}  // namespace
}  // namespace rlc

// Periodic LQR along the 5-degree passive cycle (DESIGN section 3): the cost-to-go S(t) solves
// the Riccati equation between the knots and the jump S(c0) = T' S(p0) T at the impact, T is the
// linearisation of the real impact-and-projection map, and the controller built on S stabilises
// the (open-loop unstable) cycle.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>
#include <memory>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>

#include "models/compass_gait.h"
#include "solver/passive_gait.h"
#include "solver/periodic_lqr.h"
#include "solver/simulator.h"
#include "test_support.h"

namespace rlc {
namespace {

constexpr double kSlope = 5.0 * std::numbers::pi / 180.0;

double RelativeError(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected) {
  return (actual - expected).norm() / std::max(1e-300, expected.norm());
}

class PeriodicLqrTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new CompassGait(test_support::DefaultCompassGait());
    gait_ = new PassiveGait(FindPassiveGait(*model_, kSlope, PassiveGaitGuess(*model_, kSlope)));
    tape_ = new Tape(PassiveTape(*model_, *gait_, 0.5 * gait_->period, 0.5 * gait_->period));
    Q_ = new Eigen::MatrixXd(Eigen::Vector4d(10, 10, 1, 1).asDiagonal());
    R_ = new Eigen::MatrixXd(Eigen::MatrixXd::Identity(1, 1));
    report_ = new PeriodicLqrReport(SolvePeriodicLqr(*model_, kSlope, LqrWeights{*Q_, *R_}, tape_));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete R_;
    delete Q_;
    delete tape_;
    delete gait_;
    delete model_;
  }

  static const CompassGait& model() { return *model_; }
  static const Tape& tape() { return *tape_; }
  static int p0() { return tape_->post_impact_knot; }
  static int c0() { return tape_->pre_impact_knot; }

  static CompassGait* model_;
  static PassiveGait* gait_;
  static Tape* tape_;
  static Eigen::MatrixXd* Q_;
  static Eigen::MatrixXd* R_;
  static PeriodicLqrReport* report_;
};

CompassGait* PeriodicLqrTest::model_ = nullptr;
PassiveGait* PeriodicLqrTest::gait_ = nullptr;
Tape* PeriodicLqrTest::tape_ = nullptr;
Eigen::MatrixXd* PeriodicLqrTest::Q_ = nullptr;
Eigen::MatrixXd* PeriodicLqrTest::R_ = nullptr;
PeriodicLqrReport* PeriodicLqrTest::report_ = nullptr;

TEST_F(PeriodicLqrTest, ConvergesAndFillsEveryKnot) {
  EXPECT_FALSE(gait_->stable);  // the interesting case: the passive cycle is unstable
  EXPECT_GT(report_->sweeps, 1);
  EXPECT_LT(report_->relative_change, PeriodicLqrOptions{}.tolerance);
  ASSERT_TRUE(tape().has_cost_to_go());
  EXPECT_EQ(static_cast<int>(tape().S.size()), tape().size());
  EXPECT_EQ(static_cast<int>(tape().Sdot.size()), tape().size());
}

TEST_F(PeriodicLqrTest, CostToGoIsSymmetricPositiveSemidefiniteAtEveryKnot) {
  for (int i = 0; i < tape().size(); ++i) {
    const Eigen::MatrixXd& S = tape().S[i];
    ASSERT_EQ(S.rows(), 4);
    ASSERT_EQ(S.cols(), 4);
    ASSERT_TRUE(S.allFinite()) << "knot " << i;
    EXPECT_LE((S - S.transpose()).norm(), 1e-12 * S.norm()) << "knot " << i;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-9 * S.norm()) << "knot " << i;
    EXPECT_GT(S.norm(), 0.0) << "knot " << i;
  }
  // Within the cycle S is strictly positive definite (Q > 0 integrated backward).
  for (int i = p0(); i < c0(); ++i) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(tape().S[i]);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 1e-6) << "knot " << i;
  }
}

// T by finite differences of the hybrid map itself, by another code path: each pre-impact state
// c0 +- delta e_j integrated (the test's own RK4, unforced as the passive tape is) to the guard,
// forward or backward, reset, and its deviation from the tape point of equal phase.
Eigen::MatrixXd FiniteDifferenceImpactMap(const CompassGait& model, const Tape& tape) {
  const int n = model.num_states();
  const Eigen::VectorXd x_c0 = tape.x[tape.pre_impact_knot];
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  const auto deviation = [&](const Eigen::VectorXd& x_minus) {
    const bool before = model.Guard(x_minus, u, kSlope) > 0.0;
    const test_support::GuardCrossing hit =
        test_support::Rk4ToGuard(model, x_minus, kSlope, before ? 1e-5 : -1e-5, 0.1);
    const Eigen::VectorXd post = model.Reset(hit.x, u);
    return Eigen::VectorXd(post - tape.State(tape.TimeOfPhase(model, model.Phase(post))));
  };
  Eigen::MatrixXd T(n, n);
  const double delta = 1e-6;
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd plus = x_c0, minus = x_c0;
    plus[j] += delta;
    minus[j] -= delta;
    T.col(j) = (deviation(plus) - deviation(minus)) / (2 * delta);
  }
  return T;
}

TEST_F(PeriodicLqrTest, JumpConditionHoldsAtTheImpact) {
  const Eigen::MatrixXd T = NominalImpactLinearization(model(), kSlope, tape());
  // The library's T (saltation and projection, from AD) is the linearised map of the impact.
  const Eigen::MatrixXd T_fd = FiniteDifferenceImpactMap(model(), tape());
  EXPECT_LT((T - T_fd).norm() / T_fd.norm(), 1e-5) << "T =\n" << T << "\nfinite differences =\n" << T_fd;
  // The sweep's S(c0) is the cost-to-go carried back through that map, T' S(p0) T, with T from
  // the finite differences: not the sweep's own T, so that the test does not check the jump the
  // sweep imposes by the jump it imposes.
  const Eigen::MatrixXd carried = T_fd.transpose() * tape().S[p0()] * T_fd;
  EXPECT_LT(RelativeError(tape().S[c0()], carried), 1e-5) << "S(c0) =\n" << tape().S[c0()] << "\nT' S(p0) T =\n" << carried;
  const Eigen::MatrixXd jump = T.transpose() * tape().S[p0()] * T;
  EXPECT_LT(RelativeError(tape().S[c0()], jump), 1e-6)
      << "S(c0) =\n" << tape().S[c0()] << "\nT' S(p0) T =\n" << jump;
  // The seed's eq. (20) as printed, S(p0) = T' S(c0) T, does not hold (DESIGN section 3): the
  // test tells the two readings apart.
  const Eigen::MatrixXd reversed = T.transpose() * tape().S[c0()] * T;
  EXPECT_GT(RelativeError(tape().S[p0()], reversed), 1e-3);
  // After c0 the cost-to-go is held at S(c0).
  for (int i = c0() + 1; i < tape().size(); ++i) EXPECT_EQ(tape().S[i], tape().S[c0()]);
}

TEST_F(PeriodicLqrTest, RiccatiEquationHoldsBetweenKnots) {
  const Eigen::MatrixXd R_inverse = R_->inverse();
  double worst = 0.0;
  int checked = 0;
  for (int i = 0; i < c0(); ++i) {
    for (const double s : {0.25, 0.5, 0.75}) {
      const double t = tape().t[i] + s * (tape().t[i + 1] - tape().t[i]);
      const double dt = 1e-6;
      const Eigen::MatrixXd fd = (tape().CostToGo(t + dt) - tape().CostToGo(t - dt)) / (2 * dt);
      const Eigen::MatrixXd rate =
          RiccatiRate(model(), tape().State(t), tape().Input(t), tape().CostToGo(t), *Q_, R_inverse);
      const double error = RelativeError(fd, rate);
      worst = std::max(worst, error);
      EXPECT_LT(error, 1e-4) << "t = " << t << " (interval " << i << ")";
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
  // And at the knots the stored rates are the Riccati rates.
  for (int i = 0; i <= c0(); ++i) {
    const Eigen::MatrixXd rate =
        RiccatiRate(model(), tape().x[i], tape().u[i], tape().S[i], *Q_, R_inverse);
    EXPECT_LT(RelativeError(tape().Sdot[i], rate), 1e-12) << "knot " << i;
  }
  RecordProperty("worst_relative_riccati_defect", std::to_string(worst));
}

TEST_F(PeriodicLqrTest, BackwardSweepFromTheJumpReproducesSAtP0) {
  // An independent backward integration (other tolerances, own RK4 steps on the tape's
  // interpolated state) from S(c0) = T' S(p0) T returns to S(p0): S is a fixed point.
  const Eigen::MatrixXd R_inverse = R_->inverse();
  const Eigen::MatrixXd T = NominalImpactLinearization(model(), kSlope, tape());
  Eigen::MatrixXd S = T.transpose() * tape().S[p0()] * T;
  const double t_start = tape().t[c0()], t_stop = tape().t[p0()];
  const int steps = 20000;
  const double h = (t_stop - t_start) / steps;  // negative
  const auto rate = [&](double t, const Eigen::MatrixXd& s) {
    return RiccatiRate(model(), tape().State(t), tape().Input(t), s, *Q_, R_inverse);
  };
  double t = t_start;
  for (int k = 0; k < steps; ++k) {
    const Eigen::MatrixXd k1 = rate(t, S);
    const Eigen::MatrixXd k2 = rate(t + 0.5 * h, S + 0.5 * h * k1);
    const Eigen::MatrixXd k3 = rate(t + 0.5 * h, S + 0.5 * h * k2);
    const Eigen::MatrixXd k4 = rate(t + h, S + h * k3);
    S += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += h;
  }
  EXPECT_LT(RelativeError(S, tape().S[p0()]), 1e-6) << "RK4:\n" << S << "\ntape:\n" << tape().S[p0()];
}

// The map whose linearisation T is: a pre-impact deviation dx at the nominal impact time is
// integrated (forward or backward, whichever way the guard lies) to the guard, reset, and compared
// with the tape point of equal phase.
Eigen::VectorXd ImpactAndProject(const HybridModel& model, const Tape& tape, double slope,
                                 const Eigen::VectorXd& x_minus) {
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  const double g = model.Guard(x_minus, u, slope);
  const test_support::GuardCrossing hit =
      test_support::Rk4ToGuard(model, x_minus, slope, g > 0.0 ? 1e-4 : -1e-4, 0.5);
  const Eigen::VectorXd x_plus = model.Reset(hit.x, u);
  const double tau = tape.TimeOfPhase(model, model.Phase(x_plus));
  return x_plus - tape.State(tau);
}

TEST_F(PeriodicLqrTest, ImpactLinearizationMatchesFiniteDifferencesOfTheRealMap) {
  const Eigen::MatrixXd T = NominalImpactLinearization(model(), kSlope, tape());
  const Eigen::VectorXd& x_c0 = tape().x[c0()];
  Eigen::MatrixXd fd(4, 4);
  const double h = 1e-6;
  for (int j = 0; j < 4; ++j) {
    Eigen::VectorXd plus = x_c0, minus = x_c0;
    plus[j] += h;
    minus[j] -= h;
    fd.col(j) = (ImpactAndProject(model(), tape(), kSlope, plus) -
                 ImpactAndProject(model(), tape(), kSlope, minus)) / (2 * h);
  }
  EXPECT_LT(RelativeError(T, fd), 1e-7) << "T =\n" << T << "\nfinite differences:\n" << fd;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      EXPECT_NEAR(T(i, j), fd(i, j), 1e-6 * (1.0 + std::fabs(fd(i, j)))) << i << ", " << j;
    }
  }
  // The saltation matters: T is not just the reset's Jacobian.
  const Eigen::MatrixXd dreset =
      model().ResetDerivatives(x_c0, tape().u[c0()], 1).jacobian.leftCols(4);
  EXPECT_GT(RelativeError(dreset, fd), 1e-2);
  // The projected deviation has no component along the phase: e+ is phase-free.
  const Eigen::RowVectorXd dphase =
      model().PhaseDerivatives(tape().x[p0()], 1).jacobian.leftCols(4);
  EXPECT_LT((dphase * T).norm(), 1e-12 * T.norm());
}

TEST_F(PeriodicLqrTest, ImpactLinearizationRejectsATangentialGuard) {
  // A pre-impact state whose flow is tangent to the guard (stance and swing rates cancel).
  Eigen::VectorXd x(4);
  x << kSlope + 0.3, kSlope - 0.3, 1.0, -1.0;
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  EXPECT_THROW(ImpactLinearization(model(), x, u, u, kSlope, tape().x[p0()], tape().xdot[p0()]),
               std::runtime_error);
}

// Steps of the walker from x0 on the constant nominal slope, with the tracking controller (or
// with u = 0); returns the post-impact deviations from the tape point of equal phase.
std::vector<double> Deviations(const HybridModel& model, const Tape& tape, const Eigen::MatrixXd& R,
                               const Eigen::VectorXd& x0, int steps, bool controlled) {
  const TrackingController controller(model, tape, R, TrackingIndex::kTime);
  StepOptions options;
  options.ode = OdeOptions{1e-10, 1e-10, 1e-3, 0.02, 200000};
  options.max_duration = 3.0;
  std::vector<double> out;
  Eigen::VectorXd x = x0;
  for (int k = 0; k <= steps; ++k) {
    const double tau0 = tape.TimeOfPhase(model, model.Phase(x));
    out.push_back((x - tape.State(tau0)).norm());
    if (k == steps) break;
    const InputLaw law = [&](double t, const Eigen::VectorXd& state) -> Eigen::VectorXd {
      if (!controlled) return Eigen::VectorXd::Zero(1);
      return controller.Input(controller.TapeTime(tau0, t, state), state);
    };
    const StepOutcome step = IntegrateStep(model, law, 0.0, x, kSlope, options);
    if (step.kind != StepOutcome::Kind::kImpact) {
      out.push_back(std::numeric_limits<double>::infinity());  // fell
      break;
    }
    x = model.Reset(step.x_end, step.u_end);
  }
  return out;
}

TEST_F(PeriodicLqrTest, TrackingControllerStabilisesTheUnstableCycle) {
  Eigen::VectorXd x0 = tape().x[p0()];
  x0[2] += 0.02;  // a kick in the stance rate, and a shorter step
  x0[3] -= 0.05;
  x0[0] += 0.005;
  x0[1] -= 0.005;
  const std::vector<double> closed = Deviations(model(), tape(), *R_, x0, 20, true);
  ASSERT_EQ(closed.size(), 21u) << "the controlled walker fell";
  EXPECT_GT(closed.front(), 1e-2);
  EXPECT_LT(closed.back(), 1e-3 * closed.front());
  // Open loop, the same kick grows (the passive cycle's eigenvalue is about -1.54).
  const std::vector<double> open = Deviations(model(), tape(), *R_, x0, 20, false);
  EXPECT_TRUE(open.size() < 21u || open.back() > 10.0 * open.front())
      << "open loop ended at " << open.back();
}

TEST_F(PeriodicLqrTest, NotConvergingInOneSweepThrows) {
  Tape copy = tape();
  PeriodicLqrOptions options;
  options.max_sweeps = 1;
  EXPECT_THROW(SolvePeriodicLqr(model(), kSlope, LqrWeights{*Q_, *R_}, &copy, options), std::runtime_error);
  try {
    SolvePeriodicLqr(model(), kSlope, LqrWeights{*Q_, *R_}, &copy, options);
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("1 sweeps"), std::string::npos) << e.what();
  }
}

TEST_F(PeriodicLqrTest, SweepsFromAnotherStartReachTheSamePeriodicSolution) {
  // The suite's tape was swept from Q. From its own S(p0) one sweep confirms it; from three times
  // that (positive definite, but not the solution) the sweeps move to the same S.
  const LqrWeights weights{*Q_, *R_};
  const auto largest_difference = [&](const Tape& other) {
    double largest = 0.0;
    for (int k = 0; k <= c0(); ++k) largest = std::max(largest, RelativeError(other.S[k], tape().S[k]));
    return largest;
  };
  PeriodicLqrOptions options;
  options.start = tape().S[p0()];
  Tape from_solution = tape();
  const PeriodicLqrReport confirmed = SolvePeriodicLqr(model(), kSlope, weights, &from_solution, options);
  EXPECT_LE(confirmed.sweeps, 2);
  EXPECT_LT(confirmed.sweeps, report_->sweeps);
  EXPECT_LT(largest_difference(from_solution), 1e-6);
  options.start = 3.0 * tape().S[p0()];
  Tape from_elsewhere = tape();
  const PeriodicLqrReport moved = SolvePeriodicLqr(model(), kSlope, weights, &from_elsewhere, options);
  EXPECT_GT(moved.sweeps, confirmed.sweeps);
  EXPECT_LT(largest_difference(from_elsewhere), 1e-6);
  options.start = Eigen::MatrixXd::Identity(3, 3);
  Tape wrong_size = tape();
  EXPECT_THROW(SolvePeriodicLqr(model(), kSlope, weights, &wrong_size, options), std::invalid_argument);
}

}  // namespace
}  // namespace rlc

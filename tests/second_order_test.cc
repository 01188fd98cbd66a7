// CheckSecondOrder: a local minimum against a saddle, on programs small enough to work out by hand,
// with the active bounds and inequality rows that decide which directions count.

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "solver/ipopt_solver.h"
#include "solver/nlp.h"
#include "solver/second_order.h"

namespace rlc {
namespace {

// a x0^2 + b x1^2.
class Quadratic final : public NlpBlock {
 public:
  Quadratic(std::vector<int> variables, double a, double b)
      : NlpBlock("quadratic", std::move(variables), 1), a_(a), b_(b) {
    SetHessianPattern(DenseLowerTriangle());
  }
  void Evaluate(const double* x, double* rows, double* jacobian) const override {
    rows[0] = a_ * x[0] * x[0] + b_ * x[1] * x[1];
    jacobian[0] = 2.0 * a_ * x[0];
    jacobian[1] = 2.0 * b_ * x[1];
  }
  void AddHessian(const double*, const double* weights, double* hessian) const override {
    ScatterHessian(2.0 * weights[0] * Eigen::Vector2d(a_, b_).asDiagonal().toDenseMatrix(), hessian);
  }

 private:
  const double a_, b_;
};

// c . x within [lower, upper].
class LinearRow final : public NlpBlock {
 public:
  LinearRow(std::vector<int> variables, Eigen::Vector2d c, double lower, double upper, double scale)
      : NlpBlock("linear row", std::move(variables), 1), c_(c) {
    SetBounds(lower, upper);
    SetScale(scale);
  }
  void Evaluate(const double* x, double* rows, double* jacobian) const override {
    rows[0] = c_[0] * x[0] + c_[1] * x[1];
    jacobian[0] = c_[0];
    jacobian[1] = c_[1];
  }

 private:
  const Eigen::Vector2d c_;
};

struct Program {
  NlpProblem nlp;
  VariableSet x;
};

// Minimise a x0^2 + b x1^2 over x in [lower, upper] (variables of typical size `scale`), with one
// linear row when `row` is given.
std::unique_ptr<Program> MakeProgram(double a, double b, const Eigen::Vector2d& lower, const Eigen::Vector2d& upper,
                                     double scale, std::unique_ptr<LinearRow> (*row)(std::vector<int>) = nullptr) {
  auto p = std::make_unique<Program>();
  p->x = p->nlp.AddVariables("x", 2, lower, upper, scale);
  const std::vector<int> vars{p->x.offset, p->x.offset + 1};
  p->nlp.AddCost(std::make_unique<Quadratic>(vars, a, b), 1.0);
  if (row) p->nlp.AddConstraint(row(vars));
  p->nlp.Finalize();
  return p;
}

std::unique_ptr<LinearRow> SumIsOne(std::vector<int> vars) {
  return std::make_unique<LinearRow>(std::move(vars), Eigen::Vector2d(1.0, 1.0), 1.0, 1.0, 1.0);
}

IpoptOutcome Solve(Program& p, const Eigen::Vector2d& start) {
  p.nlp.SetInitial(start);
  IpoptOptions options;
  options.tolerance = 1e-10;
  return SolveNlp(p.nlp, options, nullptr);
}

TEST(SecondOrderTest, AnIndefiniteHessianCanStillHaveAMinimumOnTheConstraint) {
  // x0^2 - x1^2 / 2 on x0 + x1 = 1: curvature 2 - 1 > 0 along (1, -1); the minimum is (-1, 2).
  auto p = MakeProgram(1.0, -0.5, Eigen::Vector2d::Constant(-10.0), Eigen::Vector2d::Constant(10.0), 1.0, SumIsOne);
  const IpoptOutcome solved = Solve(*p, Eigen::Vector2d(0.0, 1.0));
  ASSERT_TRUE(solved.converged);
  ASSERT_NEAR(solved.x[0], -1.0, 1e-6);
  ASSERT_NEAR(solved.x[1], 2.0, 1e-6);
  const SecondOrderCheck check = CheckSecondOrder(p->nlp, solved.x, solved.multipliers);
  EXPECT_EQ(check.variables, 2);
  EXPECT_EQ(check.constraint_rows, 1);
  EXPECT_EQ(check.NegativeCurvature(), 0);
  EXPECT_EQ(check.null_pivots, 0);
  EXPECT_EQ(check.most_negative_curvature, 0.0);
}

TEST(SecondOrderTest, AStationaryPointThatIsAMaximumAlongTheConstraintIsASaddle) {
  // x0^2 - 2.5 x1^2 on x0 + x1 = 1: stationary at (5/3, -2/3) with lambda = -10/3 (grad f +
  // lambda grad g = 0), where the curvature along the unit (1, -1) / sqrt 2 is (2 - 5) / 2.
  auto p = MakeProgram(1.0, -2.5, Eigen::Vector2d::Constant(-10.0), Eigen::Vector2d::Constant(10.0), 1.0, SumIsOne);
  Multipliers at;
  at.constraints = Eigen::VectorXd::Constant(1, -10.0 / 3.0);
  at.lower_bounds = at.upper_bounds = Eigen::Vector2d::Constant(1e-12);
  const SecondOrderCheck check = CheckSecondOrder(p->nlp, Eigen::Vector2d(5.0 / 3.0, -2.0 / 3.0), at);
  EXPECT_EQ(check.NegativeCurvature(), 1);
  EXPECT_EQ(check.negative_eigenvalues, 2);
  // -1.5, to 9 % below.
  EXPECT_LE(check.most_negative_curvature, -1.5);
  EXPECT_GE(check.most_negative_curvature, -1.5 * 1.0905);
}

TEST(SecondOrderTest, TheCurvatureIsTheScaledProgramsAndFixedOrUnboundedVariablesAreHandled) {
  // The saddle above with variables of scale 2 (Ipopt sees x / 2, so its curvature is 4 times
  // x's: -6), the row of scale 3 (its multiplier in the scaled program 3 times: -10), no lower
  // bounds, and a third variable fixed, which Ipopt takes out of the program.
  NlpProblem nlp;
  const VariableSet x = nlp.AddVariables("x", 2, Eigen::Vector2d::Constant(-kInfinity), Eigen::Vector2d::Constant(10.0), 2.0);
  const VariableSet fixed = nlp.AddVariables("fixed", 1, Eigen::VectorXd::Constant(1, 0.5), Eigen::VectorXd::Constant(1, 0.5), 1.0);
  const std::vector<int> vars{x.offset, x.offset + 1};
  nlp.AddCost(std::make_unique<Quadratic>(vars, 1.0, -2.5), 1.0);
  nlp.AddConstraint(std::make_unique<LinearRow>(vars, Eigen::Vector2d(1.0, 1.0), 1.0, 1.0, 3.0));
  nlp.Finalize();
  Multipliers at;
  at.constraints = Eigen::VectorXd::Constant(1, -10.0);
  at.lower_bounds = Eigen::Vector3d::Zero();
  at.upper_bounds = Eigen::Vector3d::Constant(1e-12);
  const SecondOrderCheck check = CheckSecondOrder(nlp, Eigen::Vector3d(5.0 / 3.0, -2.0 / 3.0, 0.5), at);
  EXPECT_EQ(fixed.size, 1);
  EXPECT_EQ(check.variables, 2);
  EXPECT_EQ(check.null_pivots, 0);
  EXPECT_EQ(check.NegativeCurvature(), 1);
  EXPECT_LE(check.most_negative_curvature, -6.0);
  EXPECT_GE(check.most_negative_curvature, -6.0 * 1.0905);
}

TEST(SecondOrderTest, AnActiveBoundHoldsItsVariable) {
  // x0^2 - x1^2 with x1 <= 1: the minimum is at the bound, (0, 1), where -x1^2 curves down along
  // the one direction the bound forbids. Variables of scale 3: the check is the scaled program's.
  auto p = MakeProgram(1.0, -1.0, Eigen::Vector2d(-10.0, -10.0), Eigen::Vector2d(10.0, 1.0), 3.0);
  const IpoptOutcome solved = Solve(*p, Eigen::Vector2d(0.3, 0.5));
  ASSERT_TRUE(solved.converged);
  ASSERT_NEAR(solved.x[1], 1.0, 1e-6);
  EXPECT_EQ(CheckSecondOrder(p->nlp, solved.x, solved.multipliers).NegativeCurvature(), 0);
  // Without the bound's multiplier the same point reads as a saddle.
  Multipliers unbound = solved.multipliers;
  unbound.upper_bounds.setZero();
  EXPECT_EQ(CheckSecondOrder(p->nlp, solved.x, unbound).NegativeCurvature(), 1);
}

TEST(SecondOrderTest, AnActiveInequalityRowHoldsItsDirection) {
  // x1^2 - x0^2 with the row 2 x0 in [-2, 1] (scale 2): a minimum where the row is at its upper
  // bound, x0 = 0.5.
  auto p = MakeProgram(-1.0, 1.0, Eigen::Vector2d::Constant(-10.0), Eigen::Vector2d::Constant(10.0), 1.0,
                       [](std::vector<int> vars) {
                         return std::make_unique<LinearRow>(std::move(vars), Eigen::Vector2d(2.0, 0.0), -2.0, 1.0, 2.0);
                       });
  const IpoptOutcome solved = Solve(*p, Eigen::Vector2d(0.1, 0.2));
  ASSERT_TRUE(solved.converged);
  ASSERT_NEAR(solved.x[0], 0.5, 1e-6);
  const SecondOrderCheck check = CheckSecondOrder(p->nlp, solved.x, solved.multipliers);
  EXPECT_EQ(check.constraint_rows, 1);
  EXPECT_EQ(check.NegativeCurvature(), 0);
  // A row without a multiplier is inactive and left out: then -x0^2 is free to curve down.
  Multipliers inactive = solved.multipliers;
  inactive.constraints.setZero();
  const SecondOrderCheck free = CheckSecondOrder(p->nlp, solved.x, inactive);
  EXPECT_EQ(free.constraint_rows, 0);
  EXPECT_EQ(free.NegativeCurvature(), 1);
}

TEST(SecondOrderTest, AnInactiveInequalityRowLeavesItsDirectionsFree) {
  // x0^2 + x1^2 with the row 2 x0 in [-2, 1]: the minimum (0, 0) is inside, Ipopt's multiplier of
  // the row next to zero; the row stays in the matrix, adding one negative eigenvalue of its own.
  auto p = MakeProgram(1.0, 1.0, Eigen::Vector2d::Constant(-10.0), Eigen::Vector2d::Constant(10.0), 1.0,
                       [](std::vector<int> vars) {
                         return std::make_unique<LinearRow>(std::move(vars), Eigen::Vector2d(2.0, 0.0), -2.0, 1.0, 2.0);
                       });
  const IpoptOutcome solved = Solve(*p, Eigen::Vector2d(0.1, 0.2));
  ASSERT_TRUE(solved.converged);
  ASSERT_LT(std::fabs(solved.multipliers.constraints[0]), 1e-6);
  ASSERT_NE(solved.multipliers.constraints[0], 0.0);
  const SecondOrderCheck check = CheckSecondOrder(p->nlp, solved.x, solved.multipliers);
  EXPECT_EQ(check.constraint_rows, 1);
  EXPECT_EQ(check.negative_eigenvalues, 1);
  EXPECT_EQ(check.NegativeCurvature(), 0);
}

TEST(SecondOrderTest, MismatchedMultipliersAreRefused) {
  auto p = MakeProgram(1.0, 1.0, Eigen::Vector2d::Constant(-10.0), Eigen::Vector2d::Constant(10.0), 1.0, SumIsOne);
  EXPECT_THROW(CheckSecondOrder(p->nlp, Eigen::Vector2d(0.5, 0.5), Multipliers{}), std::invalid_argument);
}

}  // namespace
}  // namespace rlc

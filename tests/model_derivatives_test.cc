// One finite-difference test run over every registered model (crocoddyl style): the AD Jacobians
// of flow, guard, reset and phase (orders 1 to 3) against central differences of the value
// functions, the AD Hessians against central differences of the AD Jacobians, the third
// derivatives against central differences of the AD Hessians, and the flow's weighted curvature
// (the exact Hessian's model term) against central differences of its AD gradient.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "models/registry.h"
#include "test_support.h"
#include "solver/terrain.h"

namespace rlc {
namespace {

constexpr double kRelativeTolerance = 1e-6;
constexpr double kAbsoluteTolerance = 1e-6;
constexpr double kStep = 1e-5;  // central differences: truncation ~1e-10, round-off ~1e-11

// Where a state of each model may be sampled: [lo, hi] per state coordinate, then per input.
// A newly registered model fails the test until it says which states are valid for it.
struct SamplingBox {
  std::vector<std::pair<double, double>> state;
  std::vector<std::pair<double, double>> input;
};

const std::map<std::string, SamplingBox>& SamplingBoxes() {
  // Walking postures of the five-link biped: torso, stance hip and knee, swing hip and knee.
  static const SamplingBox five_link = {
      {{-0.2, 0.3}, {-0.4, 0.5}, {0.0, 0.5}, {-0.6, 0.3}, {0.0, 0.8},
       {-2.0, 2.0}, {-2.0, 2.0}, {-2.0, 2.0}, {-2.0, 2.0}, {-2.0, 2.0}},
      {{-50.0, 50.0}, {-50.0, 50.0}, {-50.0, 50.0}, {-50.0, 50.0}}};
  static const std::map<std::string, SamplingBox> boxes = {
      {"compass_gait",
       {{{-0.4, 0.4}, {-0.5, 0.5}, {-2.0, 2.0}, {-2.0, 2.0}}, {{-5.0, 5.0}}}},
      // Descending flight states that touch down and run through a full stance.
      {"slip", {{{-0.5, 0.5}, {0.8, 1.0}, {3.0, 6.0}, {-2.0, -0.5}}, {{0.25, 0.5}}}},
      {"examples/compass_gait_links.json",
       {{{-0.4, 0.4}, {-0.5, 0.5}, {-2.0, 2.0}, {-2.0, 2.0}}, {{-5.0, 5.0}}}},
      {"examples/five_link_biped_stairs.json", five_link},
      {"examples/five_link_biped_urdf.json", five_link},
  };
  return boxes;
}

// A model to check: a registered family with its default parameters, or an example problem's
// model (the planar robots, which have no default).
struct ModelCase {
  std::string label;  // the family's name or the example's path
  nlohmann::json model;
  int states = 12;    // sampled states (the five-link biped's third derivatives are costlier)
};

std::unique_ptr<HybridModel> MakeCaseModel(const ModelCase& c) { return MakeModel(c.model, "/model"); }

double Draw(Rng& rng, const std::pair<double, double>& range) {
  return range.first + (range.second - range.first) * rng.Uniform01();
}

// y(z) for z = [x; u], one of the model's value functions.
using ValueFn = std::function<Eigen::VectorXd(const Eigen::VectorXd& z)>;
// The AD Jacobian of the same function (order 1), for differencing into Hessians.
using JacobianFn = std::function<Eigen::MatrixXd(const Eigen::VectorXd& z)>;

double StepFor(double z) { return kStep * std::max(1.0, std::fabs(z)); }

Eigen::MatrixXd CentralDifferenceJacobian(const ValueFn& f, const Eigen::VectorXd& z) {
  const Eigen::VectorXd y0 = f(z);
  Eigen::MatrixXd jac(y0.size(), z.size());
  for (Eigen::Index j = 0; j < z.size(); ++j) {
    Eigen::VectorXd plus = z, minus = z;
    const double h = StepFor(z[j]);
    plus[j] += h;
    minus[j] -= h;
    jac.col(j) = (f(plus) - f(minus)) / (2.0 * h);
  }
  return jac;
}

// hessian[i](j, k) = d^2 y_i / dz_j dz_k, from differences of the AD Jacobian's rows.
std::vector<Eigen::MatrixXd> CentralDifferenceHessians(const JacobianFn& jac,
                                                       const Eigen::VectorXd& z) {
  const Eigen::MatrixXd j0 = jac(z);
  std::vector<Eigen::MatrixXd> hessians(j0.rows(), Eigen::MatrixXd(z.size(), z.size()));
  for (Eigen::Index k = 0; k < z.size(); ++k) {
    Eigen::VectorXd plus = z, minus = z;
    const double h = StepFor(z[k]);
    plus[k] += h;
    minus[k] -= h;
    const Eigen::MatrixXd column = (jac(plus) - jac(minus)) / (2.0 * h);  // d J / d z_k
    for (Eigen::Index i = 0; i < j0.rows(); ++i) hessians[i].col(k) = column.row(i).transpose();
  }
  return hessians;
}

// Every entry within atol + rtol * |expected|; reports the worst entry.
::testing::AssertionResult MatricesClose(const Eigen::MatrixXd& actual,
                                         const Eigen::MatrixXd& expected, const std::string& what) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure()
           << what << ": shape " << actual.rows() << "x" << actual.cols() << ", expected "
           << expected.rows() << "x" << expected.cols();
  }
  double worst_excess = 0.0;
  Eigen::Index wi = 0, wj = 0;
  for (Eigen::Index i = 0; i < actual.rows(); ++i) {
    for (Eigen::Index j = 0; j < actual.cols(); ++j) {
      const double error = std::fabs(actual(i, j) - expected(i, j));
      const double allowed = kAbsoluteTolerance + kRelativeTolerance * std::fabs(expected(i, j));
      if (!(error <= allowed) && error - allowed >= worst_excess) {
        worst_excess = error - allowed;
        wi = i;
        wj = j;
      }
    }
  }
  if (worst_excess > 0.0 || !actual.allFinite()) {
    return ::testing::AssertionFailure()
           << what << ": entry (" << wi << ", " << wj << ") is " << actual(wi, wj)
           << ", finite differences give " << expected(wi, wj) << "\nAD:\n"
           << actual << "\nfinite differences:\n"
           << expected;
  }
  return ::testing::AssertionSuccess();
}

struct Checked {
  std::string name;
  ValueFn value;
  // order 1 or 2 derivatives at z.
  std::function<Derivatives(const Eigen::VectorXd& z, int order)> derivatives;
};

class ModelDerivativesTest : public ::testing::TestWithParam<ModelCase> {};

TEST_P(ModelDerivativesTest, AutoDiffMatchesFiniteDifferences) {
  const ModelCase& model_case = GetParam();
  const auto box_it = SamplingBoxes().find(model_case.label);
  ASSERT_NE(box_it, SamplingBoxes().end())
      << "add a sampling box of valid states for model " << model_case.label;
  const SamplingBox& box = box_it->second;
  const std::unique_ptr<HybridModel> model = MakeCaseModel(model_case);
  const int nx = model->num_states();
  const int nu = model->num_inputs();
  const int nz = nx + nu;
  ASSERT_EQ(static_cast<int>(box.state.size()), nx);
  ASSERT_EQ(static_cast<int>(box.input.size()), nu);

  Rng rng(20120101);
  for (int sample = 0; sample < model_case.states; ++sample) {
    Eigen::VectorXd z(nz);
    for (int i = 0; i < nx; ++i) z[i] = Draw(rng, box.state[i]);
    for (int i = 0; i < nu; ++i) z[nx + i] = Draw(rng, box.input[i]);
    // The terrain parameter within the middle third of the model's meaningful range.
    const TerrainSpec terrain = model->Terrain();
    const double h = terrain.lower / 3.0 + (terrain.upper - terrain.lower) / 3.0 * rng.Uniform01();
    SCOPED_TRACE(::testing::Message() << model_case.label << " at z = [" << z.transpose()
                                      << "], terrain " << h);

    const auto x_of = [nx](const Eigen::VectorXd& zz) -> Eigen::VectorXd { return zz.head(nx); };
    const auto u_of = [nu](const Eigen::VectorXd& zz) -> Eigen::VectorXd { return zz.tail(nu); };
    const HybridModel& m = *model;
    const std::vector<Checked> functions = {
        {"flow", [&](const Eigen::VectorXd& zz) { return m.Flow(x_of(zz), u_of(zz)); },
         [&](const Eigen::VectorXd& zz, int order) {
           return m.FlowDerivatives(x_of(zz), u_of(zz), order);
         }},
        {"guard",
         [&](const Eigen::VectorXd& zz) {
           return Eigen::VectorXd::Constant(1, m.Guard(x_of(zz), u_of(zz), h));
         },
         [&](const Eigen::VectorXd& zz, int order) {
           return m.GuardDerivatives(x_of(zz), u_of(zz), h, order);
         }},
        {"reset", [&](const Eigen::VectorXd& zz) { return m.Reset(x_of(zz), u_of(zz)); },
         [&](const Eigen::VectorXd& zz, int order) {
           return m.ResetDerivatives(x_of(zz), u_of(zz), order);
         }},
        // The phase depends on x only; its derivative columns for u must come out zero.
        {"phase", [&](const Eigen::VectorXd& zz) { return Eigen::VectorXd::Constant(1, m.Phase(x_of(zz))); },
         [&](const Eigen::VectorXd& zz, int order) { return m.PhaseDerivatives(x_of(zz), order); }},
    };

    for (const Checked& fn : functions) {
      SCOPED_TRACE(fn.name);
      const Eigen::VectorXd value = fn.value(z);
      ASSERT_TRUE(value.allFinite());
      const Eigen::MatrixXd fd_jacobian = CentralDifferenceJacobian(fn.value, z);
      for (int order : {1, 2, 3}) {
        SCOPED_TRACE(::testing::Message() << "order " << order);
        const Derivatives d = fn.derivatives(z, order);
        ASSERT_EQ(d.value.size(), value.size());
        EXPECT_LE((d.value - value).lpNorm<Eigen::Infinity>(), 1e-12 * (1.0 + value.norm()));
        EXPECT_TRUE(MatricesClose(d.jacobian, fd_jacobian, fn.name + " jacobian"));
        if (order == 1) {
          EXPECT_TRUE(d.hessian.empty());
          continue;
        }
        ASSERT_EQ(d.hessian.size(), static_cast<std::size_t>(value.size()));
        const std::vector<Eigen::MatrixXd> fd_hessians = CentralDifferenceHessians(
            [&](const Eigen::VectorXd& zz) { return fn.derivatives(zz, 1).jacobian; }, z);
        for (Eigen::Index i = 0; i < value.size(); ++i) {
          EXPECT_TRUE(MatricesClose(d.hessian[i], fd_hessians[i],
                                    fn.name + " hessian of output " + std::to_string(i)));
          EXPECT_LE((d.hessian[i] - d.hessian[i].transpose()).lpNorm<Eigen::Infinity>(),
                    1e-9 * (1.0 + d.hessian[i].lpNorm<Eigen::Infinity>()))
              << fn.name << " hessian of output " << i << " is not symmetric";
        }
        if (order == 2) {
          EXPECT_TRUE(d.third.empty());
          continue;
        }
        // third[i][c] = d hessian[i] / dz_c, against differences of the order-2 Hessians.
        ASSERT_EQ(d.third.size(), static_cast<std::size_t>(value.size()));
        for (Eigen::Index c = 0; c < nz; ++c) {
          Eigen::VectorXd plus = z, minus = z;
          const double step = StepFor(z[c]);
          plus[c] += step;
          minus[c] -= step;
          const Derivatives up = fn.derivatives(plus, 2), down = fn.derivatives(minus, 2);
          for (Eigen::Index i = 0; i < value.size(); ++i) {
            EXPECT_TRUE(MatricesClose(d.third[i][c], (up.hessian[i] - down.hessian[i]) / (2.0 * step),
                                      fn.name + " third derivative of output " + std::to_string(i) +
                                          " along z_" + std::to_string(c)));
          }
        }
      }
    }

    // FlowCurvature(m, K) = Hessian of <m, f> + <K, df/dz>: against central differences of that
    // function's gradient, sum_i m_i grad f_i + sum_ic K_ic grad (df_i/dz_c), built from the AD
    // Hessians.
    {
      Eigen::VectorXd weights(nx);
      Eigen::MatrixXd K(nx, nz);
      for (int i = 0; i < nx; ++i) weights[i] = Draw(rng, {-1.0, 1.0});
      for (int i = 0; i < nx; ++i) {
        for (int c = 0; c < nz; ++c) K(i, c) = Draw(rng, {-1.0, 1.0});
      }
      const auto gradient = [&](const Eigen::VectorXd& zz) {
        const Derivatives d = m.FlowDerivatives(x_of(zz), u_of(zz), 2);
        Eigen::VectorXd g = d.jacobian.transpose() * weights;
        for (int i = 0; i < nx; ++i) g += d.hessian[i] * K.row(i).transpose();
        return g;
      };
      const Eigen::MatrixXd fd = CentralDifferenceJacobian(gradient, z);
      const Eigen::MatrixXd curvature = m.FlowCurvature(x_of(z), u_of(z), weights, K);
      EXPECT_TRUE(MatricesClose(curvature, fd, "flow curvature"));
      // The curvature's one-pass symmetric jets against the nested jets' third derivatives, one
      // direction per pass (two implementations of the same numbers: equal to rounding).
      const Derivatives third = m.FlowDerivatives(x_of(z), u_of(z), 3);
      Eigen::MatrixXd nested = Eigen::MatrixXd::Zero(nz, nz);
      for (int i = 0; i < nx; ++i) {
        nested += weights[i] * third.hessian[i];
        for (int c = 0; c < nz; ++c) nested += K(i, c) * third.third[i][c];
      }
      const double size = std::max(1.0, nested.cwiseAbs().maxCoeff());
      EXPECT_LE((curvature - nested).cwiseAbs().maxCoeff(), 1e-11 * size)
          << "flow curvature\n" << curvature << "\nnested jets:\n" << nested;
      // The second-order part alone (K = 0) is the weighted sum of the Hessians.
      const Derivatives d = m.FlowDerivatives(x_of(z), u_of(z), 2);
      Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(nz, nz);
      for (int i = 0; i < nx; ++i) expected += weights[i] * d.hessian[i];
      EXPECT_TRUE(MatricesClose(m.FlowCurvature(x_of(z), u_of(z), weights, Eigen::MatrixXd::Zero(nx, nz)),
                                expected, "flow curvature without K"));
    }

    // Linearize is the flow Jacobian split into A and B.
    Eigen::MatrixXd A, B;
    m.Linearize(x_of(z), u_of(z), &A, &B);
    const Eigen::MatrixXd flow_jacobian = m.FlowDerivatives(x_of(z), u_of(z), 1).jacobian;
    EXPECT_EQ(A, flow_jacobian.leftCols(nx));
    EXPECT_EQ(B, flow_jacobian.rightCols(nu));

    // The simulator's fast paths: FlowInto is Flow, InputMatrixInto the flow's input Jacobian
    // (for a flow affine in u), and a phase that names one component reads that one alone.
    Eigen::VectorXd xdot(nx);
    m.FlowInto(x_of(z), u_of(z), xdot);
    EXPECT_EQ(xdot, m.Flow(x_of(z), u_of(z)));
    if (m.FlowAffineInInput()) {
      Eigen::MatrixXd fast_B(nx, nu);
      m.InputMatrixInto(x_of(z), fast_B);
      const double scale = std::max(1.0, B.cwiseAbs().maxCoeff());
      EXPECT_LE((fast_B - B).cwiseAbs().maxCoeff(), 1e-12 * scale) << "InputMatrixInto\n" << fast_B << "\nAD:\n" << B;
    }
    if (const int c = m.PhaseComponent(); c >= 0) {
      Eigen::VectorXd only(nx);
      only.setZero();
      only[c] = z[c];
      EXPECT_EQ(m.Phase(only), m.Phase(x_of(z))) << "the phase reads more than component " << c;
    }
  }
}

// Every family with default parameters, and every example whose model is a described robot.
std::vector<ModelCase> ModelCases() {
  std::vector<ModelCase> cases;
  for (const ModelEntry& e : ModelRegistry()) {
    if (e.info.at("kind") == "parameters") cases.push_back({e.name, {{"name", e.name}}});
  }
  for (const char* example : {"examples/compass_gait_links.json", "examples/five_link_biped_stairs.json",
                              "examples/five_link_biped_urdf.json"}) {
    const nlohmann::json problem = nlohmann::json::parse(test_support::ReadSourceFile(example));
    cases.push_back({example, problem.at("model"), 4});
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(EveryModel, ModelDerivativesTest, ::testing::ValuesIn(ModelCases()),
                         [](const ::testing::TestParamInfo<ModelCase>& info) {
                           std::string name;
                           for (const char c : info.param.label) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return name;
                         });

// The checker itself must be able to fail: a deliberately wrong Jacobian is caught.
TEST(FiniteDifferenceCheckerTest, RejectsAWrongJacobian) {
  const ModelEntry* entry = FindModel("compass_gait");
  ASSERT_NE(entry, nullptr);
  const auto model = MakeModel({{"name", entry->name}}, "/model");
  Eigen::VectorXd x(4), u(1);
  x << 0.1, -0.2, 0.7, -1.1;
  u << 2.0;
  Eigen::VectorXd z(5);
  z << x, u;
  const Eigen::MatrixXd fd = CentralDifferenceJacobian(
      [&](const Eigen::VectorXd& zz) { return model->Flow(zz.head(4), zz.tail(1)); }, z);
  Eigen::MatrixXd wrong = model->FlowDerivatives(x, u, 1).jacobian;
  EXPECT_TRUE(MatricesClose(wrong, fd, "flow"));
  wrong(2, 1) *= 1.0 + 1e-4;
  EXPECT_FALSE(MatricesClose(wrong, fd, "flow"));
}

}  // namespace
}  // namespace rlc

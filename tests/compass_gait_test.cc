// The compass gait against physics: energy in free swing, the power of the hip torque, angular
// momentum about the new stance foot across heel strike, the guard's geometry, and the
// validation of its parameters.

#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "models/compass_gait.h"
#include "models/registry.h"
#include "solver/ode.h"
#include "solver/terrain.h"

namespace rlc {
namespace {

using nlohmann::json;

CompassGait DefaultModel() {
  return CompassGait({}, Eigen::VectorXd::Constant(1, -30.0), Eigen::VectorXd::Constant(1, 30.0));
}

Eigen::VectorXd State(double stance, double swing, double stancedot, double swingdot) {
  Eigen::VectorXd x(4);
  x << stance, swing, stancedot, swingdot;
  return x;
}

// A pre-impact state: on the guard of `slope` with the swing foot ahead, inter-leg half angle
// `alpha`, legs moving as in a forward step.
Eigen::VectorXd PreImpactState(double slope, double alpha, double stancedot, double swingdot) {
  return State(slope + alpha, slope - alpha, stancedot, swingdot);
}

TEST(CompassGaitTest, EnergyIsConservedInUnforcedSwing) {
  const CompassGait model = DefaultModel();
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  OdeOptions options;
  options.relative_tolerance = 1e-12;
  options.absolute_tolerance = 1e-12;
  Dopri5Integrator integrator([&](double, const Eigen::VectorXd& x) { return model.Flow(x, u); },
                              options);
  for (const Eigen::VectorXd& x0 :
       {State(-0.05, 0.15, 1.1, -1.5), State(0.1, -0.2, 1.0, 0.5), State(-0.3, 0.35, 0.4, 2.0)}) {
    SCOPED_TRACE(::testing::Message() << "from x0 = [" << x0.transpose() << "]");
    const double e0 = model.Energy(x0);
    integrator.Reset(0.0, x0);
    double worst = 0.0;
    while (integrator.t() < 0.5) {
      const OdeStep& step = integrator.Advance(0.5);
      worst = std::max(worst, std::fabs(model.Energy(step.x1) - e0));
    }
    EXPECT_LT(worst, 1e-8 * std::fabs(e0)) << "energy " << e0;
    // The check means something only if the walker actually moved.
    EXPECT_GT((integrator.x() - x0).norm(), 0.1);
  }
}

TEST(CompassGaitTest, HipTorquePowerIsTheRateOfEnergy) {
  // B = [-1, 1]: the torque does work u * (swingdot - stancedot).
  const CompassGait model = DefaultModel();
  Rng rng(7);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd x = State(-0.4 + 0.8 * rng.Uniform01(), -0.5 + rng.Uniform01(),
                                    -2.0 + 4.0 * rng.Uniform01(), -2.0 + 4.0 * rng.Uniform01());
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, -5.0 + 10.0 * rng.Uniform01());
    const Eigen::VectorXd f = model.Flow(x, u);
    // dE/dt along the flow, by a central difference of E in the direction f.
    const double eps = 1e-6;
    const double dE = (model.Energy(x + eps * f) - model.Energy(x - eps * f)) / (2.0 * eps);
    const double power = u[0] * (x[3] - x[2]);
    SCOPED_TRACE(::testing::Message() << "x = [" << x.transpose() << "], u = " << u[0]);
    EXPECT_NEAR(dE, power, 1e-6 * (1.0 + std::fabs(power)));
    // With no torque the same state conserves energy, so the power is not an artefact.
    const Eigen::VectorXd f0 = model.Flow(x, Eigen::VectorXd::Zero(1));
    EXPECT_NEAR((model.Energy(x + eps * f0) - model.Energy(x - eps * f0)) / (2.0 * eps), 0.0, 1e-6);
  }
}

TEST(CompassGaitTest, HipTorqueWorkOverAnIntervalMatchesTheEnergyChange) {
  // Integrated form of the power balance, with a state-dependent torque u = 3 cos(5 t).
  const CompassGait model = DefaultModel();
  OdeOptions options;
  options.relative_tolerance = 1e-12;
  options.absolute_tolerance = 1e-12;
  options.max_step = 1e-3;
  // Augmented state [x; work].
  const auto torque = [](double t) { return 3.0 * std::cos(5.0 * t); };
  Dopri5Integrator integrator(
      [&](double t, const Eigen::VectorXd& y) {
        const Eigen::VectorXd x = y.head(4);
        Eigen::VectorXd dy(5);
        dy.head(4) = model.Flow(x, Eigen::VectorXd::Constant(1, torque(t)));
        dy[4] = torque(t) * (x[3] - x[2]);
        return dy;
      },
      options);
  Eigen::VectorXd y0(5);
  y0 << State(-0.2, 0.3, 1.1, 0.4), 0.0;
  integrator.Reset(0.0, y0);
  const Eigen::VectorXd y1 = integrator.IntegrateTo(0.5);
  const double change = model.Energy(y1.head(4)) - model.Energy(y0.head(4));
  EXPECT_GT(std::fabs(y1[4]), 0.05);  // the torque did real work
  EXPECT_NEAR(change, y1[4], 1e-8 * std::fabs(model.Energy(y0.head(4))));
}

TEST(CompassGaitTest, AngularMomentumAboutTheNewStanceFootIsConservedAcrossImpact) {
  const CompassGait model = DefaultModel();
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  Rng rng(11);
  for (int k = 0; k < 10; ++k) {
    const double slope = 0.1 * rng.Uniform01();
    const Eigen::VectorXd x_minus =
        PreImpactState(slope, 0.15 + 0.25 * rng.Uniform01(), 0.5 + 1.5 * rng.Uniform01(),
                       -1.0 + 3.0 * rng.Uniform01());
    SCOPED_TRACE(::testing::Message() << "x- = [" << x_minus.transpose() << "]");
    ASSERT_NEAR(model.Guard(x_minus, u, slope), 0.0, 1e-15);
    const Eigen::Vector2d foot = model.SwingFootPosition(x_minus);
    const Eigen::Vector4d q_minus(0.0, 0.0, x_minus[0], x_minus[1]);
    const Eigen::Vector4d v_minus(0.0, 0.0, x_minus[2], x_minus[3]);
    const double before = model.AngularMomentumAbout(q_minus, v_minus, foot);

    const Eigen::VectorXd x_plus = model.Reset(x_minus, u);
    // After the swap the new stance foot is at the old swing foot and stays there.
    const Eigen::Vector4d q_plus(foot.x(), foot.y(), x_plus[0], x_plus[1]);
    const Eigen::Vector4d v_plus(0.0, 0.0, x_plus[2], x_plus[3]);
    const double after = model.AngularMomentumAbout(q_plus, v_plus, foot);
    EXPECT_NEAR(after, before, 1e-10 * std::max(1.0, std::fabs(before)));
    // The legs swap: the configuration is the same set of points.
    EXPECT_DOUBLE_EQ(x_plus[0], x_minus[1]);
    EXPECT_DOUBLE_EQ(x_plus[1], x_minus[0]);
    // The impact is inelastic and the momentum about the old stance foot is not conserved (the
    // impulse at the new foot has a moment about it): the test above could fail.
    const double before_old = model.AngularMomentumAbout(q_minus, v_minus, Eigen::Vector2d::Zero());
    const double after_old = model.AngularMomentumAbout(q_plus, v_plus, Eigen::Vector2d::Zero());
    EXPECT_GT(std::fabs(after_old - before_old), 1e-3);
    // Kinetic energy is lost: compare at equal configuration (the potential energy about the same
    // origin is unchanged by the swap, so compare kinetic energies directly).
    const double ke_minus =
        model.Energy(x_minus) - model.Energy(State(x_minus[0], x_minus[1], 0.0, 0.0));
    const double ke_plus =
        model.Energy(x_plus) - model.Energy(State(x_plus[0], x_plus[1], 0.0, 0.0));
    EXPECT_LT(ke_plus, ke_minus);
  }
}

TEST(CompassGaitTest, GuardSignAndActivity) {
  const CompassGait model = DefaultModel();
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  const double slope = 0.05;
  // Swing foot ahead, just before the surface st + sw = 2 slope and just past it.
  const Eigen::VectorXd before = State(0.25, -0.16, 1.0, -0.5);
  const Eigen::VectorXd after = State(0.25, -0.14, 1.0, -0.5);
  EXPECT_TRUE(model.GuardActive(before));
  EXPECT_TRUE(model.GuardActive(after));
  EXPECT_GT(model.Guard(before, u, slope), 0.0);
  EXPECT_LT(model.Guard(after, u, slope), 0.0);
  EXPECT_NEAR(model.Guard(before, u, slope), 0.005, 1e-15);
  // Mid-swing, swing leg behind the stance leg: a crossing there is scuffing, not an impact.
  EXPECT_FALSE(model.GuardActive(State(-0.1, 0.2, 1.0, -0.5)));
  EXPECT_FALSE(model.GuardActive(State(0.1, 0.1, 1.0, -0.5)));

  // Geometry: with the swing foot ahead, the guard is positive exactly when the swing foot is
  // above the slope (which descends in +x: height -tan(slope) x through the stance foot).
  Rng rng(3);
  int above = 0, below = 0;
  for (int k = 0; k < 200; ++k) {
    const double s = -0.1 + 0.2 * rng.Uniform01();
    const double st = -0.4 + 0.8 * rng.Uniform01();
    const double sw = st - 0.05 - 0.6 * rng.Uniform01();  // ahead
    const Eigen::VectorXd x = State(st, sw, 0.0, 0.0);
    ASSERT_TRUE(model.GuardActive(x));
    const Eigen::Vector2d foot = model.SwingFootPosition(x);
    const double height_above_slope = foot.y() + std::tan(s) * foot.x();
    const double g = model.Guard(x, u, s);
    if (std::fabs(g) < 1e-9) continue;
    EXPECT_EQ(g > 0.0, height_above_slope > 0.0) << "st " << st << " sw " << sw << " slope " << s;
    (g > 0.0 ? above : below) += 1;
  }
  EXPECT_GT(above, 20);
  EXPECT_GT(below, 20);
}

TEST(CompassGaitTest, FallReasons) {
  const CompassGait model = DefaultModel();
  EXPECT_FALSE(model.FallReason(State(0.2, -0.2, 1.0, 0.0), 0.05).has_value());
  EXPECT_TRUE(model.FallReason(State(1.6, -0.2, 1.0, 0.0), 0.05).has_value());
  EXPECT_TRUE(model.FallReason(State(-1.6, -0.2, 1.0, 0.0), 0.05).has_value());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(model.FallReason(State(0.2, nan, 1.0, 0.0), 0.05).has_value());
}

// ----- parameters -----

json ModelJson(const json& parameters) {
  return json{{"name", "compass_gait"}, {"parameters", parameters}};
}

struct RejectedModel {
  std::string what;
  json model;
  std::string pointer;
};

TEST(CompassGaitParametersTest, MakeModelRejectsNonsenseNamingTheField) {
  const std::vector<RejectedModel> cases = {
      {"negative mass", ModelJson({{"mass_leg", -1.0}}), "/model/parameters/mass_leg"},
      {"zero hip mass", ModelJson({{"mass_hip", 0.0}}), "/model/parameters/mass_hip"},
      {"b = l", ModelJson({{"center_of_mass_leg", 1.0}}), "/model/parameters/center_of_mass_leg"},
      {"b > l", ModelJson({{"length_leg", 0.8}, {"center_of_mass_leg", 0.9}}),
       "/model/parameters/center_of_mass_leg"},
      {"zero gravity", ModelJson({{"gravity", 0.0}}), "/model/parameters/gravity"},
      {"unknown parameter", ModelJson({{"mass_knee", 1.0}}), "/model/parameters/mass_knee"},
      {"string for a number", ModelJson({{"mass_hip", "10"}}), "/model/parameters/mass_hip"},
      {"bool for a number", ModelJson({{"gravity", true}}), "/model/parameters/gravity"},
      {"parameters not an object", json{{"name", "compass_gait"}, {"parameters", 5}},
       "/model/parameters"},
      {"unknown model", json{{"name", "kneed_walker"}}, "/model/name"},
      {"model name not a string", json{{"name", 3}}, "/model/name"},
      {"model not an object", json::array({1, 2}), "/model"},
      {"unknown field", json{{"name", "compass_gait"}, {"colour", "red"}}, "/model/colour"},
      {"input limits reversed", json{{"name", "compass_gait"}, {"input_limits", {30, -30}}},
       "/model/input_limits"},
      {"input limits equal", json{{"name", "compass_gait"}, {"input_limits", {5, 5}}},
       "/model/input_limits"},
      {"input limits of one entry", json{{"name", "compass_gait"}, {"input_limits", {5}}},
       "/model/input_limits"},
      {"input limit not a number", json{{"name", "compass_gait"}, {"input_limits", {-1, "x"}}},
       "/model/input_limits/1"},
  };
  for (const RejectedModel& c : cases) {
    SCOPED_TRACE(c.what + ": " + c.model.dump());
    try {
      MakeModel(c.model, "/model");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.pointer(), c.pointer) << e.what();
      EXPECT_FALSE(e.detail().empty());
    }
  }
}

TEST(CompassGaitParametersTest, ErrorsAreAnchoredAtTheGivenPointer) {
  try {
    MakeModel(ModelJson({{"mass_leg", -1.0}}), "/problems/0/model");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/problems/0/model/parameters/mass_leg");
  }
  try {
    MakeModel(ModelJson({{"mass_knee", 1.0}}), "/problems/0/model");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/problems/0/model/parameters/mass_knee");
  }
}

TEST(CompassGaitParametersTest, GivenParametersAndLimitsAreUsed) {
  const auto model = MakeModel(json{{"name", "compass_gait"},
                                    {"parameters", {{"mass_hip", 12.5}, {"length_leg", 0.9}}},
                                    {"input_limits", {-4, 6}}},
                               "/model");
  EXPECT_EQ(model->name(), "compass_gait");
  EXPECT_EQ(model->parameter("mass_hip"), 12.5);
  EXPECT_EQ(model->parameter("length_leg"), 0.9);
  EXPECT_EQ(model->parameter("mass_leg"), 5.0);  // default
  EXPECT_EQ(model->input_lower()[0], -4.0);
  EXPECT_EQ(model->input_upper()[0], 6.0);
  EXPECT_EQ(model->ClipInput(Eigen::VectorXd::Constant(1, 9.0))[0], 6.0);
  EXPECT_EQ(model->ClipInput(Eigen::VectorXd::Constant(1, -9.0))[0], -4.0);
  EXPECT_EQ(model->ClipInput(Eigen::VectorXd::Constant(1, 1.5))[0], 1.5);
  // The parameters reach the dynamics: a heavier hip changes the flow.
  const auto standard = MakeModel(json{{"name", "compass_gait"}}, "/model");
  const Eigen::VectorXd x = State(0.1, -0.1, 1.0, 0.5);
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  EXPECT_GT((model->Flow(x, u) - standard->Flow(x, u)).norm(), 1e-3);
}

TEST(CompassGaitParametersTest, RegistryJsonListsDefaultsAndBounds) {
  const json registry = ModelRegistryJson();
  ASSERT_TRUE(registry.is_array());
  const json* cg = nullptr;
  for (const json& m : registry) {
    if (m.at("name") == "compass_gait") cg = &m;
  }
  ASSERT_NE(cg, nullptr);
  const std::map<std::string, double> defaults = {{"mass_hip", 10.0},
                                                  {"mass_leg", 5.0},
                                                  {"length_leg", 1.0},
                                                  {"center_of_mass_leg", 0.5},
                                                  {"gravity", 9.81}};
  ASSERT_EQ(cg->at("parameters").size(), defaults.size());
  for (const json& p : cg->at("parameters")) {
    const std::string name = p.at("name");
    SCOPED_TRACE(name);
    ASSERT_TRUE(defaults.count(name));
    EXPECT_EQ(p.at("default").get<double>(), defaults.at(name));
    const double lo = p.at("exclusive_minimum"), hi = p.at("exclusive_maximum");
    EXPECT_EQ(lo, 0.0);
    EXPECT_LT(defaults.at(name), hi);
    EXPECT_FALSE(p.at("unit").get<std::string>().empty());
    EXPECT_FALSE(p.at("description").get<std::string>().empty());
  }
  EXPECT_EQ(cg->at("state_names"), json({"stance", "swing", "stancedot", "swingdot"}));
  EXPECT_EQ(cg->at("input_names"), json({"hip_torque"}));
  EXPECT_EQ(cg->at("input_limits"), json({-30.0, 30.0}));
  EXPECT_EQ(cg->at("terrain").at("parameter"), "slope");
  EXPECT_EQ(cg->at("terrain").at("si_unit"), "rad");
  EXPECT_NEAR(cg->at("terrain").at("maximum").get<double>(), 30.0 * std::numbers::pi / 180.0, 1e-15);
  // The registry agrees with the model it builds.
  const CompassGait model = DefaultModel();
  EXPECT_EQ(model.StateNames(), cg->at("state_names").get<std::vector<std::string>>());
  for (const auto& [name, value] : defaults) EXPECT_EQ(model.parameter(name), value) << name;
}

}  // namespace
}  // namespace rlc

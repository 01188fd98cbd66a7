// The planar robots described by the user (models/planar_robot.h): the compass gait as a link
// description against the built-in compass gait, physical invariants of every example robot,
// the URDF and JSON descriptions of the five-link biped against each other, and the errors of
// inconsistent descriptions.

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/input_error.h"
#include "models/planar_robot.h"
#include "models/registry.h"
#include "solver/passive_gait.h"
#include "solver/problem.h"
#include "solver/terrain.h"
#include "test_support.h"

namespace rlc {
namespace {

using test_support::ReadSourceFile;

nlohmann::json ExampleProblem(const std::string& path) { return nlohmann::json::parse(ReadSourceFile(path)); }

std::unique_ptr<HybridModel> ExampleModel(const std::string& path) {
  return MakeModel(ExampleProblem(path).at("model"), "/model");
}

const PlanarRobot& AsPlanar(const HybridModel& model) {
  const auto* robot = dynamic_cast<const PlanarRobot*>(&model);
  if (!robot) throw std::runtime_error("not a planar robot");
  return *robot;
}

double Uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * rng.Uniform01(); }

// A walking posture of the five-link biped (torso, stance hip, knee, swing hip, knee) and rates.
Eigen::VectorXd FiveLinkState(Rng& rng) {
  Eigen::VectorXd x(10);
  x << Uniform(rng, -0.2, 0.3), Uniform(rng, -0.4, 0.5), Uniform(rng, 0.0, 0.5), Uniform(rng, -0.6, 0.3),
      Uniform(rng, 0.0, 0.8);
  for (int i = 5; i < 10; ++i) x[i] = Uniform(rng, -2.0, 2.0);
  return x;
}

double MaxAbs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

TEST(PlanarRobotTest, CompassGaitLinksReproduceTheCompassGait) {
  const std::unique_ptr<HybridModel> links = ExampleModel("examples/compass_gait_links.json");
  const std::unique_ptr<HybridModel> built_in = MakeModel({{"name", "compass_gait"}}, "/model");
  ASSERT_EQ(links->num_states(), 4);
  ASSERT_EQ(links->num_inputs(), 1);
  Rng rng(7);
  const double slope = 5.0 * M_PI / 180.0;
  for (int sample = 0; sample < 20; ++sample) {
    Eigen::VectorXd x(4), u(1);
    x << Uniform(rng, -0.4, 0.4), Uniform(rng, -0.5, 0.5), Uniform(rng, -2, 2), Uniform(rng, -2, 2);
    u << Uniform(rng, -10, 10);
    SCOPED_TRACE(::testing::Message() << "x = " << x.transpose() << ", u = " << u);
    EXPECT_LE(MaxAbs(links->Flow(x, u) - built_in->Flow(x, u)), 1e-10);
    EXPECT_LE(MaxAbs(links->Reset(x, u) - built_in->Reset(x, u)), 1e-10);
    EXPECT_NEAR(links->Guard(x, u, slope), built_in->Guard(x, u, slope), 1e-10);
    EXPECT_NEAR(links->Phase(x), built_in->Phase(x), 1e-12);
    EXPECT_NEAR(links->Energy(x), built_in->Energy(x), 1e-9);
    for (int order : {1, 2}) {
      const Derivatives a = links->FlowDerivatives(x, u, order), b = built_in->FlowDerivatives(x, u, order);
      EXPECT_LE(MaxAbs(a.jacobian - b.jacobian), 1e-10) << "flow jacobian";
      const Derivatives ra = links->ResetDerivatives(x, u, order), rb = built_in->ResetDerivatives(x, u, order);
      EXPECT_LE(MaxAbs(ra.jacobian - rb.jacobian), 1e-10) << "reset jacobian";
      if (order == 2) {
        for (int i = 0; i < 4; ++i) {
          EXPECT_LE(MaxAbs(a.hessian[i] - b.hessian[i]), 1e-9) << "flow hessian " << i;
          EXPECT_LE(MaxAbs(ra.hessian[i] - rb.hessian[i]), 1e-9) << "reset hessian " << i;
        }
      }
    }
  }
  // The passive cycle on the paper's slope.
  const PassiveGait a = FindPassiveGait(*links, slope, PassiveGaitGuess(*links, slope));
  const PassiveGait b = FindPassiveGait(*built_in, slope, PassiveGaitGuess(*built_in, slope));
  EXPECT_LE(MaxAbs(a.post_impact_state - b.post_impact_state), 1e-9);
  EXPECT_NEAR(a.period, b.period, 1e-9);
}

const std::vector<std::string>& ExampleRobots() {
  static const std::vector<std::string> paths = {"examples/compass_gait_links.json",
                                                 "examples/five_link_biped_stairs.json",
                                                 "examples/five_link_biped_urdf.json"};
  return paths;
}

Eigen::VectorXd ExampleState(const HybridModel& model, Rng& rng) {
  if (model.num_states() == 10) return FiveLinkState(rng);
  Eigen::VectorXd x(4);
  x << Uniform(rng, -0.4, 0.4), Uniform(rng, -0.5, 0.5), Uniform(rng, -2, 2), Uniform(rng, -2, 2);
  return x;
}

TEST(PlanarRobotTest, TheMassMatrixIsSymmetricPositiveDefinite) {
  for (const std::string& path : ExampleRobots()) {
    SCOPED_TRACE(path);
    const std::unique_ptr<HybridModel> model = ExampleModel(path);
    const PlanarRobot& robot = AsPlanar(*model);
    Rng rng(11);
    for (int sample = 0; sample < 20; ++sample) {
      const Eigen::VectorXd q = ExampleState(*model, rng).head(model->num_states() / 2);
      const Eigen::MatrixXd M = robot.MassMatrix(q);
      EXPECT_LE(MaxAbs(M - M.transpose()), 1e-12 * MaxAbs(M));
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
      EXPECT_GT(eig.eigenvalues().minCoeff(), 1e-6 * eig.eigenvalues().maxCoeff()) << "q = " << q.transpose();
    }
  }
}

// Every body's position relative to the stance foot, from the description alone (the header's
// geometry, written out again): the reference that M and h are checked against.
struct BodyPoints {
  std::vector<double> masses;
  std::vector<Eigen::Vector2d> positions;
  std::vector<double> angles;  // each link's absolute angle
};
BodyPoints BodiesFromTheDescription(const PlanarRobotDescription& d, const Eigen::VectorXd& q) {
  const auto at = [](double theta, const PlanarVector& v) {
    return Eigen::Vector2d(v.along * std::sin(theta) + v.across * std::cos(theta),
                           v.along * std::cos(theta) - v.across * std::sin(theta));
  };
  const int n = d.num_coordinates();
  std::vector<double> theta(n);
  std::vector<Eigen::Vector2d> joint(n);
  for (int j = 0; j < n; ++j) {
    const PlanarLink& l = d.links[j];
    theta[j] = l.coordinate_sign * q[j] + l.angle_offset + (d.relative_angles && l.parent >= 0 ? theta[l.parent] : 0.0);
    joint[j] = l.parent < 0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d(joint[l.parent] + at(theta[l.parent], l.joint));
  }
  const Eigen::Vector2d foot = joint[d.stance_foot.link] + at(theta[d.stance_foot.link], d.stance_foot.position);
  BodyPoints out;
  out.angles = theta;
  for (int j = 0; j < n; ++j) {
    const PlanarLink& l = d.links[j];
    out.masses.push_back(l.mass);
    out.positions.push_back(joint[j] + at(theta[j], l.center_of_mass) - foot);
    for (const PlanarLink::PointMass& p : l.point_masses) {
      out.masses.push_back(p.mass);
      out.positions.push_back(joint[j] + at(theta[j], p.position) - foot);
    }
  }
  return out;
}

// M and h against Lagrange's equations of the bodies' positions: M = sum m J'J + sum I w'w and
// h = sum m J' (Jdot qdot + g y), with J and Jdot qdot by central differences of positions computed
// from the description alone (and the swing foot's checked against the robot's own).
// The five-link biped with its bodies, a joint and the stance foot moved off the links' axes (the
// examples have none there, so the terms across the axes would go unchecked), a point mass, a
// reversed coordinate and an angle offset; with relative or absolute angles.
std::unique_ptr<HybridModel> OffAxisFiveLinkBiped(bool relative_angles) {
  const std::unique_ptr<HybridModel> model = ExampleModel("examples/five_link_biped_stairs.json");
  PlanarRobotDescription d = AsPlanar(*model).description();
  d.relative_angles = relative_angles;
  d.links[0].center_of_mass.across = 0.03;
  d.links[1].joint.across = 0.02;
  d.links[1].center_of_mass.across = -0.015;
  d.links[2].angle_offset = 0.1;
  d.links[3].coordinate_sign = -1.0;
  d.links[4].point_masses.push_back({0.5, {0.3, 0.04}});
  d.stance_foot.position.across = 0.01;
  return std::make_unique<PlanarRobot>(d);
}

TEST(PlanarRobotTest, TheMassMatrixAndBiasAreLagrangesEquationsOfTheBodiesPositions) {
  std::vector<std::pair<std::string, std::unique_ptr<HybridModel>>> robots;
  for (const std::string& path : ExampleRobots()) robots.emplace_back(path, ExampleModel(path));
  robots.emplace_back("off-axis, relative angles", OffAxisFiveLinkBiped(true));
  robots.emplace_back("off-axis, absolute angles", OffAxisFiveLinkBiped(false));
  for (const auto& [name, model] : robots) {
    SCOPED_TRACE(name);
    const PlanarRobot& robot = AsPlanar(*model);
    const PlanarRobotDescription& d = robot.description();
    const int n = d.num_coordinates();
    Rng rng(17);
    for (int sample = 0; sample < 10; ++sample) {
      const Eigen::VectorXd x = ExampleState(*model, rng);
      const Eigen::VectorXd q = x.head(n), qdot = x.tail(n);
      const BodyPoints bodies = BodiesFromTheDescription(d, q);
      const Eigen::Vector2d swing = robot.PointPosition(q, d.swing_foot.name);
      PlanarRobotDescription swing_only = d;  // the swing foot as the only body: its position
      for (PlanarLink& l : swing_only.links) {
        l.mass = 1.0;
        l.center_of_mass = PlanarVector{};
        l.point_masses.clear();
      }
      swing_only.links[d.swing_foot.link].center_of_mass = d.swing_foot.position;
      EXPECT_LE((BodiesFromTheDescription(swing_only, q).positions[d.swing_foot.link] - swing).norm(), 1e-12);

      const double step = 1e-4, curve_step = 1e-3;
      Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd h = Eigen::VectorXd::Zero(n);
      std::vector<Eigen::MatrixXd> jacobians(bodies.masses.size(), Eigen::MatrixXd(2, n));
      Eigen::MatrixXd angle_jacobian(n, n);
      for (int c = 0; c < n; ++c) {  // fourth-order central differences
        const auto at = [&](double e) {
          Eigen::VectorXd moved = q;
          moved[c] += e;
          return BodiesFromTheDescription(d, moved);
        };
        const BodyPoints p1 = at(step), m1 = at(-step), p2 = at(2 * step), m2 = at(-2 * step);
        for (std::size_t i = 0; i < bodies.masses.size(); ++i) {
          jacobians[i].col(c) =
              (8 * (p1.positions[i] - m1.positions[i]) - (p2.positions[i] - m2.positions[i])) / (12 * step);
        }
        for (int j = 0; j < n; ++j) {
          angle_jacobian(j, c) = (8 * (p1.angles[j] - m1.angles[j]) - (p2.angles[j] - m2.angles[j])) / (12 * step);
        }
      }
      // Jdot qdot = d^2/de^2 p(q + e qdot) at e = 0: second differences at e and 2e, extrapolated.
      const auto second_difference = [&](double e, std::size_t i) -> Eigen::Vector2d {
        return (BodiesFromTheDescription(d, q + e * qdot).positions[i] - 2 * bodies.positions[i] +
                BodiesFromTheDescription(d, q - e * qdot).positions[i]) /
               (e * e);
      };
      for (std::size_t i = 0; i < bodies.masses.size(); ++i) {
        const Eigen::Vector2d jdot_qdot =
            (4 * second_difference(curve_step, i) - second_difference(2 * curve_step, i)) / 3;
        M += bodies.masses[i] * jacobians[i].transpose() * jacobians[i];
        h += bodies.masses[i] * jacobians[i].transpose() * (jdot_qdot + Eigen::Vector2d(0.0, d.gravity));
      }
      for (int j = 0; j < n; ++j) M += d.links[j].inertia * angle_jacobian.row(j).transpose() * angle_jacobian.row(j);

      EXPECT_LE(MaxAbs(robot.MassMatrix(q) - M), 1e-10 * MaxAbs(M)) << "q = " << q.transpose();
      EXPECT_LE((robot.Bias(x) - h).cwiseAbs().maxCoeff(), 3e-8 * h.cwiseAbs().maxCoeff()) << "x = " << x.transpose();
    }
  }
}

// Without inputs the swing conserves energy: fixed-step RK4 over 0.3 s.
TEST(PlanarRobotTest, UnforcedSwingConservesEnergy) {
  for (const std::string& path : ExampleRobots()) {
    SCOPED_TRACE(path);
    const std::unique_ptr<HybridModel> model = ExampleModel(path);
    const Eigen::VectorXd u = Eigen::VectorXd::Zero(model->num_inputs());
    Rng rng(13);
    for (int sample = 0; sample < 3; ++sample) {
      Eigen::VectorXd x = ExampleState(*model, rng);
      const double e0 = model->Energy(x);
      double kinetic_scale = std::fabs(e0);
      for (int step = 0; step < 3000; ++step) {
        x = test_support::Rk4Step(*model, x, u, 1e-4);
        kinetic_scale = std::max(kinetic_scale, std::fabs(model->Energy(x)));
      }
      EXPECT_LE(std::fabs(model->Energy(x) - e0), 1e-9 * kinetic_scale) << "from energy " << e0;
    }
  }
}

// The impact is a plastic collision at the swing foot: the angular momentum about that foot (the
// new stance foot) is the same just before and just after it, and the foot stops.
TEST(PlanarRobotTest, TheImpactConservesAngularMomentumAboutTheNewStanceFoot) {
  for (const std::string& path : ExampleRobots()) {
    SCOPED_TRACE(path);
    const std::unique_ptr<HybridModel> model = ExampleModel(path);
    const PlanarRobot& robot = AsPlanar(*model);
    const int n = model->num_states() / 2;
    Rng rng(17);
    for (int sample = 0; sample < 10; ++sample) {
      const Eigen::VectorXd x = ExampleState(*model, rng);
      const PlanarRobot::ImpactReport impact = robot.Impact(x);
      const Eigen::Vector2d swing_foot = robot.PointPosition(x.head(n), robot.description().swing_foot.name);
      Eigen::VectorXd q_e(n + 2), v_before(n + 2), v_after(n + 2);
      q_e << 0.0, 0.0, x.head(n);
      v_before << 0.0, 0.0, x.tail(n);
      v_after << impact.old_stance_foot_velocity, impact.post_impact_state.tail(n);
      const double before = robot.AngularMomentumAbout(q_e, v_before, swing_foot);
      const double after = robot.AngularMomentumAbout(q_e, v_after, swing_foot);
      EXPECT_NEAR(after, before, 1e-10 * std::max(1.0, std::fabs(before)));
      // The new stance foot's velocity after the impact: zero (positions are relative to the old
      // stance foot, which moves with v_after's first two entries).
      const std::string& swing = robot.description().swing_foot.name;
      const double eps = 1e-7;
      const Eigen::Vector2d foot_velocity =
          v_after.head(2) + (robot.PointPosition(x.head(n) + eps * v_after.tail(n), swing) - swing_foot) / eps;
      EXPECT_LE(foot_velocity.norm(), 1e-5);
    }
  }
}

TEST(PlanarRobotTest, TheUrdfAndJsonFiveLinkBipedsAreTheSameRobot) {
  const std::unique_ptr<HybridModel> json = ExampleModel("examples/five_link_biped_stairs.json");
  const std::unique_ptr<HybridModel> urdf = ExampleModel("examples/five_link_biped_urdf.json");
  EXPECT_EQ(json->StateNames(), urdf->StateNames());
  EXPECT_EQ(json->InputNames(), urdf->InputNames());
  EXPECT_EQ(json->input_lower(), urdf->input_lower());
  EXPECT_EQ(json->input_upper(), urdf->input_upper());
  Rng rng(19);
  for (int sample = 0; sample < 20; ++sample) {
    const Eigen::VectorXd x = FiveLinkState(rng);
    Eigen::VectorXd u(4);
    for (int i = 0; i < 4; ++i) u[i] = Uniform(rng, -100, 100);
    SCOPED_TRACE(::testing::Message() << "x = " << x.transpose());
    EXPECT_LE(MaxAbs(json->Flow(x, u) - urdf->Flow(x, u)), 1e-10);
    EXPECT_LE(MaxAbs(json->Reset(x, u) - urdf->Reset(x, u)), 1e-10);
    EXPECT_NEAR(json->Guard(x, u, 0.02), urdf->Guard(x, u, 0.02), 1e-12);
    EXPECT_NEAR(json->Phase(x), urdf->Phase(x), 1e-12);
    EXPECT_NEAR(json->Energy(x), urdf->Energy(x), 1e-9);
  }
}

// The problem file carries examples/five_link_biped.urdf verbatim, so that the two never drift.
TEST(PlanarRobotTest, TheUrdfProblemEmbedsTheUrdfFile) {
  EXPECT_EQ(ExampleProblem("examples/five_link_biped_urdf.json").at("model").at("urdf").get<std::string>(),
            ReadSourceFile("examples/five_link_biped.urdf"));
}

// The nominal five-link gait's guess: the relabelling swaps the legs and keeps the torso.
TEST(PlanarRobotTest, TheFiveLinkRelabellingSwapsTheLegs) {
  const std::unique_ptr<HybridModel> model = ExampleModel("examples/five_link_biped_stairs.json");
  Eigen::VectorXd x = Eigen::VectorXd::Zero(10);
  x.head(5) << 0.1, 0.15, 0.05, -0.35, 0.2;  // at rest: the impact only relabels
  const Eigen::VectorXd post = model->Reset(x, Eigen::VectorXd::Zero(4));
  Eigen::VectorXd expected(5);
  expected << 0.1, -0.35, 0.2, 0.15, 0.05;
  EXPECT_LE(MaxAbs(post.head(5) - expected), 1e-12);
  EXPECT_LE(MaxAbs(post.tail(5)), 1e-12);
}

struct BadDescription {
  std::string what;
  std::function<void(nlohmann::json& model)> change;
  std::string pointer;  // the field the error must name
};

TEST(PlanarRobotTest, InconsistentDescriptionsAreRefusedNamingTheField) {
  const nlohmann::json good = ExampleProblem("examples/five_link_biped_stairs.json").at("model");
  const std::vector<BadDescription> cases = {
      {"a parent that is no link", [](nlohmann::json& m) { m["links"][2]["parent"] = "femur"; }, "/model/links/2/parent"},
      {"a cycle", [](nlohmann::json& m) {
         m["links"][1]["parent"] = "stance_shin";
       }, "/model/links/1/parent"},
      {"a negative mass", [](nlohmann::json& m) { m["links"][0]["mass"] = -1.0; }, "/model/links/0/mass"},
      {"a negative inertia", [](nlohmann::json& m) { m["links"][3]["inertia"] = -0.1; }, "/model/links/3/inertia"},
      {"no mass", [](nlohmann::json& m) {
         for (auto& l : m["links"]) { l["mass"] = 0.0; l["inertia"] = 0.0; }
       }, "/model/links"},
      {"a foot that names no point", [](nlohmann::json& m) { m["stance_foot"] = "toe"; }, "/model/stance_foot"},
      {"a relabelling that is no bijection", [](nlohmann::json& m) {
         m["relabel"]["swing_hip"] = {{"swing_hip", 1.0}};
       }, "/model/relabel"},
      {"a relabelling of an unknown coordinate", [](nlohmann::json& m) {
         m["relabel"]["ankle"] = {{"torso", 1.0}};
       }, "/model/relabel/ankle"},
      {"a gait guess of the wrong size", [](nlohmann::json& m) { m["gait_guess"] = {0.1, 0.2}; }, "/model/gait_guess"},
      {"an actuator on no link", [](nlohmann::json& m) { m["actuators"][0]["joint"] = "ankle"; }, "/model/actuators/0/joint"},
      {"an unknown field", [](nlohmann::json& m) { m["links"][0]["colour"] = "red"; }, "/model/links/0/colour"},
  };
  for (const BadDescription& c : cases) {
    SCOPED_TRACE(c.what);
    nlohmann::json model = good;
    c.change(model);
    try {
      MakeModel(model, "/model");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.pointer(), c.pointer) << e.what();
    }
  }
}

// The derivatives run on jets of 24 partials, one per state and input: 2 n + m <= 24 for n
// coordinates and m actuators. The five-link biped with a chain of `extra` one-kilogram arm links
// on its torso (each its own coordinate, mapped to itself by the relabelling).
nlohmann::json FiveLinkWithArm(int extra) {
  nlohmann::json model = ExampleProblem("examples/five_link_biped_stairs.json").at("model");
  std::string parent = "torso";
  for (int k = 0; k < extra; ++k) {
    const std::string name = "arm" + std::to_string(k);
    model["links"].push_back({{"name", name}, {"parent", parent}, {"joint", {0.1, 0.0}}, {"coordinate", name},
                              {"mass", 1.0}, {"center_of_mass", {0.05, 0.0}}, {"inertia", 0.01}});
    model["relabel"][name] = {{name, 1.0}};
    parent = name;
  }
  return model;
}

TEST(PlanarRobotTest, ARobotBeyondTheDerivativesCapacityIsRefused) {
  // 10 coordinates and 4 actuators: 24 states and inputs, the capacity; its derivatives are exact.
  const std::unique_ptr<HybridModel> at_capacity = MakeModel(FiveLinkWithArm(5), "/model");
  ASSERT_EQ(at_capacity->num_states() + at_capacity->num_inputs(), 24);
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(20, -0.3, 0.4);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(4, 0.5);
  const Derivatives d = at_capacity->FlowDerivatives(x, u, 1);
  ASSERT_EQ(d.jacobian.cols(), 24);
  const double step = 1e-6;
  for (int c = 0; c < 24; ++c) {
    Eigen::VectorXd z_plus(24), z_minus(24);
    z_plus << x, u;
    z_minus = z_plus;
    z_plus[c] += step;
    z_minus[c] -= step;
    const Eigen::VectorXd column = (at_capacity->Flow(z_plus.head(20), z_plus.tail(4)) -
                                    at_capacity->Flow(z_minus.head(20), z_minus.tail(4))) / (2 * step);
    EXPECT_LT((d.jacobian.col(c) - column).cwiseAbs().maxCoeff(), 1e-6 * (1 + column.cwiseAbs().maxCoeff())) << c;
  }
  // An actuator more (25): refused before anything writes past the jets' partials.
  nlohmann::json beyond = FiveLinkWithArm(5);
  beyond["actuators"].push_back({{"name", "shoulder"}, {"joint", "arm0"}, {"limits", {-10.0, 10.0}}});
  try {
    MakeModel(beyond, "/model");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/model/actuators") << e.what();
    EXPECT_NE(std::string(e.what()).find("at most 24 states and inputs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("10 coordinates and 5 actuators: 25)"), std::string::npos) << e.what();
  }
}

TEST(PlanarRobotTest, AUrdfOutsideThePlanarSubsetIsRefusedNamingTheJoint) {
  nlohmann::json model = ExampleProblem("examples/five_link_biped_urdf.json").at("model");
  std::string urdf = model["urdf"];
  const std::string revolute = "<joint name=\"swing_knee\" type=\"revolute\">";
  ASSERT_NE(urdf.find(revolute), std::string::npos);
  urdf.replace(urdf.find(revolute), revolute.size(), "<joint name=\"swing_knee\" type=\"prismatic\">");
  model["urdf"] = urdf;
  try {
    MakeModel(model, "/model");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/model/urdf");
    EXPECT_NE(std::string(e.what()).find("swing_knee"), std::string::npos) << e.what();
  }
}

TEST(PlanarRobotTest, ANominalGuessMustGiveEveryCoordinate) {
  nlohmann::json problem = ExampleProblem("examples/five_link_biped_stairs.json");
  problem["initial_guess"]["pre_impact_posture"].erase("swing_knee");
  try {
    ParseProblem(problem);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/initial_guess/pre_impact_posture");
    EXPECT_NE(std::string(e.what()).find("swing_knee"), std::string::npos) << e.what();
  }
  problem = ExampleProblem("examples/five_link_biped_stairs.json");
  problem["initial_guess"]["pre_impact_posture"]["ankle"] = 0.0;
  try {
    ParseProblem(problem);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/initial_guess/pre_impact_posture/ankle");
  }
}

}  // namespace
}  // namespace rlc

#include "solver/deadbeat.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/json_reader.h"

namespace rlc {

double DeadbeatLaw::AngleAt(double time_since_apex) const {
  if (points.empty() || time_since_apex < points.front().time_since_apex - 1e-12 ||
      time_since_apex > points.back().time_since_apex + 1e-12) {
    throw std::out_of_range("time since apex " + FormatNumber(time_since_apex) + " s is outside the deadbeat law");
  }
  const auto it = std::upper_bound(points.begin(), points.end(), time_since_apex,
                                   [](double t, const DeadbeatPoint& p) { return t < p.time_since_apex; });
  const std::size_t i = std::clamp<std::size_t>(it - points.begin(), 1, points.size() - 1);
  const DeadbeatPoint& a = points[i - 1];
  const DeadbeatPoint& b = points[i];
  const double s = (time_since_apex - a.time_since_apex) / (b.time_since_apex - a.time_since_apex);
  return a.angle + s * (b.angle - a.angle);
}

DeadbeatLaw ComputeDeadbeatLaw(const Slip& model, const Slip::Apex& apex, double nominal, double low,
                               double high, int count) {
  if (count < 2 || !(low < high)) throw std::invalid_argument("the deadbeat law needs low < high and count >= 2");
  std::vector<double> heights(count);
  for (int i = 0; i < count; ++i) heights[i] = low + (high - low) * i / (count - 1);
  // Continue from the height nearest the nominal ground outward, each root seeded by its neighbour.
  const int start = static_cast<int>(std::min_element(heights.begin(), heights.end(),
                                                      [&](double a, double b) {
                                                        return std::fabs(a - nominal) < std::fabs(b - nominal);
                                                      }) -
                                     heights.begin());
  std::vector<double> angles(count);
  const double seed = model.GaitInput(nominal)[0];
  const auto solve = [&](int i, double near) {
    try {
      angles[i] = model.DeadbeatAngle(apex, heights[i], near);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("deadbeat law at ground " + FormatNumber(heights[i]) + " m: " + e.what());
    }
  };
  solve(start, seed);
  for (int i = start + 1; i < count; ++i) solve(i, angles[i - 1]);
  for (int i = start - 1; i >= 0; --i) solve(i, angles[i + 1]);
  DeadbeatLaw law;
  law.apex = apex;
  for (int i = count - 1; i >= 0; --i) {
    DeadbeatPoint p;
    p.height = heights[i];
    p.angle = angles[i];
    model.TouchdownState(apex, p.angle, p.height, &p.time_since_apex);
    law.points.push_back(p);
  }
  for (std::size_t i = 1; i < law.points.size(); ++i) {
    if (!(law.points[i].time_since_apex > law.points[i - 1].time_since_apex)) {
      throw std::runtime_error("the deadbeat touchdown time is not monotonic in the ground height near " +
                               FormatNumber(law.points[i].height) + " m");
    }
  }
  return law;
}

nlohmann::json DeadbeatLawJson(const DeadbeatLaw& law) {
  nlohmann::json points = nlohmann::json::array();
  for (const DeadbeatPoint& p : law.points) {
    points.push_back({{"height", p.height},
                      {"angle", p.angle},
                      {"angle_deg", p.angle * 180.0 / 3.14159265358979323846},
                      {"time_since_apex", p.time_since_apex}});
  }
  return {{"apex_height", law.apex.height}, {"apex_speed", law.apex.speed}, {"points", points}};
}

Slip::Apex TapeApex(const Slip& model, const Tape& tape) {
  const Eigen::VectorXd& x = tape.x[tape.post_impact_knot];
  const double g = model.parameter("gravity");
  return {x[1] + x[3] * x[3] / (2.0 * g), x[2]};
}

DeadbeatComparison CompareWithDeadbeat(const Slip& model, const Tape& tape, double nominal, double low,
                                       double high, int count) {
  DeadbeatComparison out;
  out.law = ComputeDeadbeatLaw(model, TapeApex(model, tape), nominal, low, high, count);
  const double g = model.parameter("gravity");
  const Eigen::VectorXd& x0 = tape.x[tape.post_impact_knot];
  const double apex_time = tape.t[tape.post_impact_knot] + x0[3] / g;  // ballistic flight
  for (const DeadbeatPoint& p : out.law.points) {
    const double t = apex_time + p.time_since_apex;
    out.time_since_apex.push_back(p.time_since_apex);
    out.optimised_angle.push_back(t <= tape.end() ? tape.Input(t)[0] : tape.u.back()[0]);
    out.deadbeat_angle.push_back(p.angle);
    out.max_difference = std::max(out.max_difference, std::fabs(out.optimised_angle.back() - p.angle));
  }
  return out;
}

nlohmann::json DeadbeatComparisonJson(const DeadbeatComparison& c) {
  return {{"deadbeat", DeadbeatLawJson(c.law)},
          {"time_since_apex", c.time_since_apex},
          {"optimised_angle", c.optimised_angle},
          {"deadbeat_angle", c.deadbeat_angle},
          {"max_difference", c.max_difference},
          {"max_difference_deg", c.max_difference * 180.0 / 3.14159265358979323846}};
}

ReferenceLaw SlipDeadbeatLaw() {
  // Found by the family's name, so the model is a Slip (models/registry.cc makes "slip" ones only).
  const auto slip = [](const Problem& problem) -> const Slip& { return dynamic_cast<const Slip&>(*problem.model); };
  ReferenceLaw out;
  out.model = Slip::kName;
  out.name = "deadbeat";
  out.label = "Leg-angle law (Fig. 7)";
  out.law = [slip](const Problem& problem, int points) {
    const Slip& model = slip(problem);
    return DeadbeatLawJson(ComputeDeadbeatLaw(model, model.NominalApex(), problem.terrain_nominal,
                                              problem.terrain.low(), problem.terrain.high(), points));
  };
  out.compare = [slip](const Problem& problem, const Tape& tape) {
    return DeadbeatComparisonJson(CompareWithDeadbeat(slip(problem), tape, problem.terrain_nominal,
                                                      problem.terrain.low(), problem.terrain.high()));
  };
  return out;
}

}  // namespace rlc

// The JSON description of a planar robot (models/planar_robot.h), read strictly: every field is
// checked and named in errors, unknown fields are refused.

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "models/planar_robot.h"
#include "models/urdf_robot.h"

namespace rlc {
namespace {

constexpr int kMaxLinks = 10;

PlanarVector ReadVector(JsonObjectReader& reader, const std::string& key, PlanarVector fallback) {
  if (!reader.Has(key)) return fallback;
  const std::vector<double> v = reader.NumberArray(key, 2);
  return {v[0], v[1]};
}

PlanarVector VectorAt(const nlohmann::json& value, const std::string& pointer) {
  const std::vector<double> v = RequireNumberArray(value, pointer, 2);
  return {v[0], v[1]};
}

std::string Known(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Links in the given order, parents resolved by name; then sorted so that parents come first.
void ReadLinks(JsonObjectReader& root, PlanarRobotDescription* d) {
  const std::string pointer = root.PointerTo("links");
  const nlohmann::json& links = root.RequiredChild("links");
  if (!links.is_array() || links.empty()) throw InputError(pointer, "must be a non-empty array of links");
  if (links.size() > static_cast<std::size_t>(kMaxLinks)) {
    throw InputError(pointer, "must have at most " + std::to_string(kMaxLinks) + " links (got " +
                                  std::to_string(links.size()) + ")");
  }
  std::vector<PlanarLink> given;
  std::vector<std::string> parents;
  std::map<std::string, int> by_name;
  std::set<std::string> coordinates, points;
  for (std::size_t i = 0; i < links.size(); ++i) {
    JsonObjectReader r(links[i], pointer + "/" + std::to_string(i));
    PlanarLink l;
    l.name = r.String("name");
    if (l.name.empty()) throw InputError(r.PointerTo("name"), "must not be empty");
    if (!by_name.emplace(l.name, static_cast<int>(i)).second) {
      throw InputError(r.PointerTo("name"), "names link \"" + l.name + "\" twice");
    }
    std::string parent;
    if (const nlohmann::json* p = r.Child("parent"); p && !p->is_null()) {
      if (!p->is_string()) throw InputError(r.PointerTo("parent"), "must be a link's name or null");
      parent = p->get<std::string>();
    }
    parents.push_back(parent);
    if (parent.empty()) {
      if (r.Has("joint")) throw InputError(r.PointerTo("joint"), "is the root link's: the root's joint is the tree's origin");
    } else {
      l.joint = ReadVector(r, "joint", {});
      if (!links[i].contains("joint")) throw InputError(r.PointerTo("joint"), "is required for a link with a parent");
    }
    l.coordinate = r.String("coordinate");
    if (l.coordinate.empty()) throw InputError(r.PointerTo("coordinate"), "must not be empty");
    if (!coordinates.insert(l.coordinate).second) {
      throw InputError(r.PointerTo("coordinate"), "names coordinate \"" + l.coordinate + "\" twice");
    }
    l.mass = r.Number("mass", 0.0);
    RequireAtLeast(l.mass, 0.0, r.PointerTo("mass"));
    l.center_of_mass = ReadVector(r, "center_of_mass", {});
    l.inertia = r.Number("inertia", 0.0);
    RequireAtLeast(l.inertia, 0.0, r.PointerTo("inertia"));
    l.angle_offset = r.Number("angle_offset", 0.0);
    if (const nlohmann::json* masses = r.Child("point_masses")) {
      const std::string at = r.PointerTo("point_masses");
      if (!masses->is_array()) throw InputError(at, "must be an array of point masses");
      for (std::size_t k = 0; k < masses->size(); ++k) {
        JsonObjectReader m((*masses)[k], at + "/" + std::to_string(k));
        PlanarLink::PointMass pm{m.Number("mass"), ReadVector(m, "position", {})};
        RequireAbove(pm.mass, 0.0, m.PointerTo("mass"));
        m.Finish();
        l.point_masses.push_back(pm);
      }
    }
    if (const nlohmann::json* named = r.Child("points")) {
      const std::string at = r.PointerTo("points");
      if (!named->is_object()) throw InputError(at, "must be an object of named points, {name: [along, across]}");
      for (const auto& [name, value] : named->items()) {
        const std::string item = at + "/" + EscapePointerToken(name);
        if (name.empty()) throw InputError(item, "a point needs a name");
        if (!points.insert(name).second) throw InputError(item, "names point \"" + name + "\" twice in the robot");
        l.points[name] = VectorAt(value, item);
      }
    }
    r.Finish();
    given.push_back(std::move(l));
  }
  // Parents by name; exactly one root; no cycles.
  int roots = 0;
  for (std::size_t i = 0; i < given.size(); ++i) {
    if (parents[i].empty()) {
      ++roots;
      continue;
    }
    const auto it = by_name.find(parents[i]);
    if (it == by_name.end()) {
      std::vector<std::string> names;
      for (const PlanarLink& l : given) names.push_back(l.name);
      throw InputError(pointer + "/" + std::to_string(i) + "/parent",
                       "names no link (\"" + parents[i] + "\"; links: " + Known(names) + ")");
    }
    given[i].parent = it->second;
  }
  if (roots != 1) {
    throw InputError(pointer, "must have exactly one root link (one without a parent; got " + std::to_string(roots) + ")");
  }
  for (std::size_t i = 0; i < given.size(); ++i) {
    int at = static_cast<int>(i);
    for (std::size_t steps = 0; at >= 0; ++steps) {
      if (steps > given.size()) {
        throw InputError(pointer + "/" + std::to_string(i) + "/parent",
                         "makes a cycle (link \"" + given[i].name + "\" is its own ancestor)");
      }
      at = given[at].parent;
    }
  }
  // Parents first (a stable topological order), parents re-indexed.
  std::vector<int> order, placed(given.size(), -1);
  while (order.size() < given.size()) {
    for (std::size_t i = 0; i < given.size(); ++i) {
      if (placed[i] >= 0) continue;
      if (given[i].parent < 0 || placed[given[i].parent] >= 0) {
        placed[i] = static_cast<int>(order.size());
        order.push_back(static_cast<int>(i));
      }
    }
  }
  for (int i : order) {
    PlanarLink l = given[i];
    if (l.parent >= 0) l.parent = placed[l.parent];
    d->links.push_back(std::move(l));
  }
  double total = 0.0;
  for (const PlanarLink& l : d->links) {
    total += l.mass;
    for (const auto& pm : l.point_masses) total += pm.mass;
  }
  if (!(total > 0.0)) throw InputError(pointer, "must carry some mass (every mass is 0)");
}

int LinkIndex(const PlanarRobotDescription& d, const std::string& name) {
  for (std::size_t k = 0; k < d.links.size(); ++k) {
    if (d.links[k].name == name) return static_cast<int>(k);
  }
  return -1;
}

int CoordinateIndex(const PlanarRobotDescription& d, const std::string& name, const std::string& pointer) {
  const std::vector<std::string> names = d.CoordinateNames();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw InputError(pointer, "names no coordinate (\"" + name + "\"; coordinates: " + Known(names) + ")");
  return static_cast<int>(it - names.begin());
}

PlanarRobotDescription::PointRef PointNamed(const PlanarRobotDescription& d, const std::string& name,
                                            const std::string& pointer) {
  std::vector<std::string> names;
  for (const auto& p : d.AllPoints()) {
    if (p.name == name) return p;
    names.push_back(p.name);
  }
  throw InputError(pointer, "names no point of the robot (\"" + name + "\"; points: " + Known(names) + ")");
}

void ReadActuators(JsonObjectReader& root, PlanarRobotDescription* d) {
  const std::string pointer = root.PointerTo("actuators");
  const nlohmann::json& actuators = root.RequiredChild("actuators");
  if (!actuators.is_array() || actuators.empty()) throw InputError(pointer, "must be a non-empty array of actuators");
  std::set<std::string> names;
  std::set<int> joints;
  for (std::size_t i = 0; i < actuators.size(); ++i) {
    JsonObjectReader r(actuators[i], pointer + "/" + std::to_string(i));
    PlanarActuator a;
    a.name = r.String("name");
    if (a.name.empty() || !names.insert(a.name).second) throw InputError(r.PointerTo("name"), "must be a new, non-empty name");
    const std::string joint = r.String("joint");
    a.link = LinkIndex(*d, joint);
    if (a.link < 0) throw InputError(r.PointerTo("joint"), "must name the link whose joint it drives (no link \"" + joint + "\")");
    if (!joints.insert(a.link).second) throw InputError(r.PointerTo("joint"), "is driven by another actuator already");
    const std::vector<double> limits = r.NumberArray("limits", 2);
    a.lower = limits[0];
    a.upper = limits[1];
    if (!(a.lower < a.upper)) {
      throw InputError(r.PointerTo("limits"), "must be [lower, upper] with lower < upper (got [" +
                                                  FormatNumber(a.lower) + ", " + FormatNumber(a.upper) + "])");
    }
    r.Finish();
    d->actuators.push_back(a);
  }
}

void ReadRelabel(JsonObjectReader& root, PlanarRobotDescription* d) {
  const std::string pointer = root.PointerTo("relabel");
  const nlohmann::json& relabel = root.RequiredChild("relabel");
  if (!relabel.is_object()) {
    throw InputError(pointer, "must map each coordinate after the impact to old coordinates, "
                              "{\"stance\": {\"swing\": 1}, ...}");
  }
  const int n = d->num_coordinates();
  d->relabel = Eigen::MatrixXd::Zero(n, n);
  std::set<int> defined;
  for (const auto& [name, row] : relabel.items()) {
    const std::string at = pointer + "/" + EscapePointerToken(name);
    const int i = CoordinateIndex(*d, name, at);
    defined.insert(i);
    if (!row.is_object() || row.empty()) throw InputError(at, "must be an object {old coordinate: coefficient}");
    for (const auto& [old, coefficient] : row.items()) {
      const std::string entry = at + "/" + EscapePointerToken(old);
      d->relabel(i, CoordinateIndex(*d, old, entry)) = RequireFiniteNumber(coefficient, entry);
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!defined.count(i)) throw InputError(pointer, "must define coordinate \"" + d->links[i].coordinate + "\" after the impact");
  }
  // A bijection of the coordinates: the map is invertible (and not nearly singular).
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(d->relabel);
  const Eigen::VectorXd sv = svd.singularValues();
  if (!(sv.minCoeff() > 1e-9 * std::max(1.0, sv.maxCoeff()))) {
    throw InputError(pointer, "is not a bijection of the coordinates (the map is singular)");
  }
}

}  // namespace

nlohmann::json PlanarRobotSchema() {
  const nlohmann::json vector2 = {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 2}, {"maxItems", 2},
                                  {"description", "[along, across] in the link's frame, m"}};
  const nlohmann::json name = {{"type", "string"}, {"minLength", 1}};
  const nlohmann::json link = {
      {"type", "object"},
      {"additionalProperties", false},
      {"required", {"name", "coordinate"}},
      {"properties",
       {{"name", name},
        {"parent", {{"type", "string"}, {"nullable", true}, {"description", "the parent link; absent or null for the root"}}},
        {"joint", vector2},
        {"coordinate", name},
        {"mass", {{"type", "number"}, {"minimum", 0}, {"description", "kg"}}},
        {"center_of_mass", vector2},
        {"inertia", {{"type", "number"}, {"minimum", 0}, {"description", "about the centre of mass, kg m^2"}}},
        {"angle_offset", {{"type", "number"}, {"description", "rad"}}},
        {"point_masses",
         {{"type", "array"},
          {"items",
           {{"type", "object"},
            {"additionalProperties", false},
            {"required", {"mass"}},
            {"properties", {{"mass", {{"type", "number"}, {"minimum", 0}, {"exclusiveMinimum", true}}}, {"position", vector2}}}}}}},
        {"points", {{"type", "object"}, {"additionalProperties", vector2}}}}}};
  const nlohmann::json actuator = {
      {"type", "object"},
      {"additionalProperties", false},
      {"required", {"name", "joint", "limits"}},
      {"properties",
       {{"name", name},
        {"joint", name},
        {"limits", {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 2}, {"maxItems", 2},
                    {"description", "[lower, upper] torque, N m"}}}}}};
  return {
      {"type", "object"},
      {"additionalProperties", false},
      {"required", {"name", "stance_foot", "swing_foot", "relabel"}},
      {"properties",
       {{"name", {{"type", "string"}, {"enum", {PlanarRobot::kName}}}},
        {"angles", {{"type", "string"}, {"enum", {"absolute", "relative"}}}},
        {"source", {{"type", "string"}, {"maxLength", 1000}, {"description", "where the parameters come from (a citation)"}}},
        {"gravity", {{"type", "number"}, {"minimum", 0}, {"exclusiveMinimum", true}, {"maximum", 100}}},
        {"links", {{"type", "array"}, {"items", link}, {"minItems", 1}, {"maxItems", kMaxLinks}}},
        {"actuators", {{"type", "array"}, {"items", actuator}, {"minItems", 1}}},
        {"urdf", {{"type", "string"}, {"description", "a URDF document (instead of links and actuators)"}}},
        {"base_coordinate", name},
        {"unactuated", {{"type", "array"}, {"items", name}}},
        {"stance_foot", name},
        {"swing_foot", name},
        {"terrain", {{"type", "string"}, {"enum", {"height", "slope"}}}},
        {"relabel",
         {{"type", "object"},
          {"additionalProperties", {{"type", "object"}, {"additionalProperties", {{"type", "number"}}}}},
          {"description", "each coordinate after the impact as a combination of the old ones"}}},
        {"guard",
         {{"type", "object"},
          {"additionalProperties", false},
          {"required", {"coordinates"}},
          {"properties", {{"coordinates", {{"type", "object"}, {"additionalProperties", {{"type", "number"}}}}}}},
          {"description", "the guard as h + sum of coefficient * coordinate instead of the swing foot's height"}}},
        {"armed_when",
         {{"type", "object"},
          {"additionalProperties", false},
          {"required", {"positive", "negative"}},
          {"properties", {{"positive", name}, {"negative", name}}}}},
        {"phase",
         {{"type", "object"},
          {"additionalProperties", false},
          {"properties", {{"point", name}, {"coordinate", name}}}}},
        {"gait_guess", {{"type", "array"}, {"items", {{"type", "number"}}}}}}},
      {"oneOf", {{{"required", {"links", "actuators"}}}, {{"required", {"urdf"}}}}}};
}

PlanarRobotDescription ParsePlanarRobot(const nlohmann::json& model, const std::string& pointer) {
  JsonObjectReader root(model, pointer);
  root.String("name");
  PlanarRobotDescription d;
  d.source = root.String("source", "");
  if (d.source.size() > 1000) throw InputError(root.PointerTo("source"), "must be at most 1000 characters");
  if (root.Has("urdf")) {
    if (root.Has("links")) throw InputError(root.PointerTo("links"), "cannot be given beside a urdf document");
    ReadUrdfLinks(root, &d);
  } else {
    const std::string angles = root.String("angles", "absolute");
    if (angles != "absolute" && angles != "relative") {
      throw InputError(root.PointerTo("angles"), "must be \"absolute\" or \"relative\" (got \"" + angles + "\")");
    }
    d.relative_angles = angles == "relative";
    ReadLinks(root, &d);
    ReadActuators(root, &d);
  }
  d.gravity = root.Number("gravity", 9.81);
  RequireAbove(d.gravity, 0.0, root.PointerTo("gravity"));
  RequireAtMost(d.gravity, 100.0, root.PointerTo("gravity"));
  const int n = d.num_coordinates();
  const int states_and_inputs = 2 * n + static_cast<int>(d.actuators.size());
  if (states_and_inputs > PlanarRobot::kMaxStatesAndInputs) {
    // The field to shorten: the URDF document, else the links when they alone are too many.
    const std::string field = root.Has("urdf") ? "urdf" : 2 * n > PlanarRobot::kMaxStatesAndInputs ? "links" : "actuators";
    throw InputError(root.PointerTo(field), "must leave the robot at most " +
                                                std::to_string(PlanarRobot::kMaxStatesAndInputs) +
                                                " states and inputs, 2 per coordinate and 1 per actuator (it has " +
                                                std::to_string(n) + " coordinates and " +
                                                std::to_string(d.actuators.size()) + " actuators: " +
                                                std::to_string(states_and_inputs) + ")");
  }
  d.stance_foot = PointNamed(d, root.String("stance_foot"), root.PointerTo("stance_foot"));
  d.swing_foot = PointNamed(d, root.String("swing_foot"), root.PointerTo("swing_foot"));
  if (d.stance_foot.name == d.swing_foot.name) throw InputError(root.PointerTo("swing_foot"), "must differ from the stance foot");
  d.terrain = root.String("terrain", "height");
  if (d.terrain != "height" && d.terrain != "slope") {
    throw InputError(root.PointerTo("terrain"), "must be \"height\" (stairs) or \"slope\" (got \"" + d.terrain + "\")");
  }
  ReadRelabel(root, &d);
  if (const nlohmann::json* guard = root.Child("guard")) {
    JsonObjectReader r(*guard, root.PointerTo("guard"));
    const nlohmann::json& coefficients = r.RequiredChild("coordinates");
    const std::string at = r.PointerTo("coordinates");
    if (!coefficients.is_object() || coefficients.empty()) {
      throw InputError(at, "must be an object {coordinate: coefficient} (the guard is h + sum of coefficient * coordinate)");
    }
    d.guard_coefficients = Eigen::VectorXd::Zero(n);
    for (const auto& [coordinate, value] : coefficients.items()) {
      const std::string entry = at + "/" + EscapePointerToken(coordinate);
      d.guard_coefficients[CoordinateIndex(d, coordinate, entry)] = RequireFiniteNumber(value, entry);
    }
    r.Finish();
  }
  if (const nlohmann::json* armed = root.Child("armed_when")) {
    JsonObjectReader r(*armed, root.PointerTo("armed_when"));
    d.armed_plus = CoordinateIndex(d, r.String("positive"), r.PointerTo("positive"));
    d.armed_minus = CoordinateIndex(d, r.String("negative"), r.PointerTo("negative"));
    r.Finish();
  }
  if (const nlohmann::json* phase = root.Child("phase")) {
    JsonObjectReader r(*phase, root.PointerTo("phase"));
    if (r.Has("coordinate") == r.Has("point")) {
      throw InputError(r.pointer(), "must give either \"point\" (its horizontal position) or \"coordinate\"");
    }
    if (r.Has("coordinate")) d.phase_coordinate = CoordinateIndex(d, r.String("coordinate"), r.PointerTo("coordinate"));
    if (r.Has("point")) d.phase_point = PointNamed(d, r.String("point"), r.PointerTo("point"));
    r.Finish();
  } else {
    bool has_hip = false;
    for (const auto& p : d.AllPoints()) has_hip = has_hip || p.name == "hip";
    if (!has_hip) throw InputError(root.PointerTo("phase"), "is required when the robot has no point named \"hip\"");
    d.phase_point = PointNamed(d, "hip", root.PointerTo("phase"));
  }
  if (root.Has("gait_guess")) {
    d.guess_posture = root.NumberArray("gait_guess", 2 * n);
  }
  root.Finish();
  return d;
}

}  // namespace rlc

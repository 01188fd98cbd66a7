// The OpenAPI 3.0 document (GET /api/v1/openapi.json), made from Api::Routes(): every operation
// with its operationId, tag, parameters, request body and responses, and the schemas of every
// body. The problem's schema is solver/problem.cc's (ProblemSchema), the model part of it the
// registry's. Request schemas are closed (unknown fields are errors, as the parsers say); response
// schemas list what is always there and leave room for fields added later (extend, don't break).
// python/tests/test_contract.py validates the document against the OpenAPI 3.0 schema and real
// responses against it.

#include <algorithm>
#include <map>

#include "common/version.h"
#include "server/api.h"
#include "solver/hybrid_step.h"
#include "solver/problem.h"

namespace rlc {
namespace {

using Schema = nlohmann::json;

Schema Ref(const std::string& name) { return {{"$ref", "#/components/schemas/" + name}}; }
Schema Type(const std::string& type) { return {{"type", type}}; }
Schema Nullable(const std::string& type) { return {{"type", type}, {"nullable", true}}; }
Schema ArrayOf(Schema items) { return {{"type", "array"}, {"items", std::move(items)}}; }
Schema Numbers() { return ArrayOf(Type("number")); }
Schema Matrix() { return ArrayOf(Numbers()); }
Schema Strings() { return ArrayOf(Type("string")); }
Schema Enum(const std::vector<std::string>& values) { return {{"type", "string"}, {"enum", values}}; }
Schema Integer(long long minimum, long long maximum) {
  return {{"type", "integer"}, {"minimum", minimum}, {"maximum", maximum}};
}

// A response body: these properties, all of them required (unless listed in `optional`).
Schema Record(Schema properties, const std::vector<std::string>& optional = {}, const std::string& description = "") {
  std::vector<std::string> required;
  for (const auto& [name, unused] : properties.items()) {
    if (std::find(optional.begin(), optional.end(), name) == optional.end()) required.push_back(name);
  }
  Schema schema = {{"type", "object"}, {"properties", std::move(properties)}};
  if (!required.empty()) schema["required"] = required;
  if (!description.empty()) schema["description"] = description;
  return schema;
}

// A request body: closed, as its parser is.
Schema Closed(Schema properties, const std::vector<std::string>& required, const std::string& description) {
  Schema schema = {{"type", "object"}, {"additionalProperties", false}, {"properties", std::move(properties)},
                   {"description", description}};
  if (!required.empty()) schema["required"] = required;
  return schema;
}

const std::vector<std::string> kJobStates = {"queued", "running", "succeeded", "failed", "cancelled"};

Schema JobSchema(bool solve) {
  Schema links = {{"self", Type("string")}, {"result", Type("string")}};
  Schema properties = {
      {"id", Type("string")},
      {"kind", Enum({solve ? "solve" : "simulation"})},
      {"state", Enum(kJobStates)},
      {"model", Type("string")},
      {"attempts", Type("integer")},
      {"max_attempts", Type("integer")},
      {"created_at", {{"type", "number"}, {"description", "unix seconds"}}},
      {"started_at", Nullable("number")},
      {"finished_at", Nullable("number")},
      {"cancel_requested", Type("boolean")},
      {"error", Nullable("string")},
      {"objective_value", Nullable("number")},
      {"solver_status", Nullable("string")},
      {"progress",
       {{"type", "object"},
        {"nullable", true},
        {"description", "the latest Ipopt iteration (null before the first)"},
        {"required", {"iteration", "objective", "constraint_violation", "elapsed_seconds"}},
        {"properties",
         {{"iteration", Type("integer")},
          {"objective", Type("number")},
          {"constraint_violation", Type("number")},
          {"elapsed_seconds", Type("number")}}}}}};
  std::vector<std::string> optional;
  if (solve) {
    links["log"] = Type("string");
    links["progress"] = Type("string");
    links["phase"] = Type("string");
    properties["objective"] = Type("string");
    properties["sweep_id"] = {{"type", "string"}, {"description", "the sweep this solve is a point of"}};
    optional.push_back("sweep_id");
    properties["verdict"] = {
        {"type", "object"},
        {"nullable", true},
        {"description", "null until the solve succeeded; then \"solved\", or \"unverified\" when Ipopt converged but a "
                        "check of the solution failed (its result is kept; the result's verdict gives every check)"},
        {"required", {"status", "failed_checks", "explanation"}},
        {"properties",
         {{"status", Enum({"solved", "unverified"})},
          {"failed_checks", Strings()},
          {"explanation", Nullable("string")}}}};
    properties["summary"] = Record(
        {{"label", Nullable("string")},
         {"Q", Numbers()},
         {"R", Numbers()},
         {"samples", Type("integer")},
         {"terrain", Record({{"parameter", Type("string")}, {"unit", Type("string")}, {"nominal", Type("number")},
                             {"distribution", Type("string")}, {"low", Type("number")}, {"high", Type("number")}})}},
        {}, "what tells solves apart: the label given at submission, Q, R, K and the terrain range (its unit)");
  } else {
    properties["solve_id"] = Type("string");
  }
  properties["links"] = Record(links);
  return Record(properties, optional, solve ? "A solve job's status" : "A simulation job's status");
}

Schema ListSchema(const std::string& item) {
  return Record({{"items", ArrayOf(Ref(item))},
                 {"next_cursor", {{"type", "string"}, {"nullable", true}, {"description", "null on the last page"}}}});
}

// What computed a result (results of rlc before 0.1.0's source commit record lack it).
Schema BuildSchema() {
  return Record({{"version", Type("string")}, {"commit", Type("string")}}, {},
                "the rlc version and the source commit that computed it (\"unknown\" when built without git)");
}

Schema ResultSchema() {
  const Schema weights = Record({{"Q", Numbers()}, {"R", Numbers()}});
  Schema lqr = weights;
  lqr["properties"]["discount"] = Type("number");
  Schema sample = Record({{"value", Type("number")},
                          {"value_si", Type("number")},
                          {"probability", Type("number")},
                          {"nominal", Type("boolean")},
                          {"pre_impact_knot", Type("integer")},
                          {"pre_impact_state", Numbers()},
                          {"post_impact_state", Numbers()},
                          {"projected_knot", Type("integer")},
                          {"cost", Type("number")},
                          {"initial_cost", Type("number")},
                          {"integrated_cost", Type("number")},
                          {"integrated_guard_at_activation", Type("number")}},
                         {"initial_cost", "integrated_cost", "integrated_guard_at_activation"});
  return Record(
      {{"status", {{"type", "string"}, {"enum", {"solved", "unverified", "failed"}},
                   {"description", "solved: Ipopt converged and every check of verdict passed; unverified: it converged and a check failed; failed: it did not converge"}}},
       {"verdict", Record({{"status", Enum({"solved", "unverified", "failed"})},
                           {"convergence", {{"type", "string"}, {"description", "solve_succeeded, solved_to_acceptable_level, or Ipopt's failure"}}},
                           {"failed_checks", Strings()},
                           {"checks", ArrayOf(Record({{"name", Type("string")},
                                                      {"value", Type("number")},
                                                      {"tolerance", Type("number")},
                                                      {"passed", Type("boolean")}}))}})},
       {"objective", Enum(Names<Objective>())},
       {"objective_value", Type("number")},
       {"initial_objective_value", Type("number")},
       {"integrated_objective_value", {{"type", "number"}, {"nullable", true}, {"description", "null when the re-integration failed"}}},
       {"problem", Ref("Problem")},
       {"initial_guess", Record({{"type", Enum(Names<InitialGuessType>())}, {"objective_value", Nullable("number")}}, {"objective_value"})},
       {"model", Record({{"name", Type("string")},
                         {"parameters", {{"type", "object"}, {"additionalProperties", Type("number")}}},
                         {"input_limits", Numbers()},
                         {"state_names", Strings()},
                         {"input_names", Strings()}})},
       {"terrain", Record({{"parameter", Type("string")},
                           {"unit", Type("string")},
                           {"nominal", Type("number")},
                           {"distribution", Enum(Names<TerrainDistribution::Type>())},
                           {"sample_rule", Enum(Names<SampleRule>())}})},
       {"lqr", lqr},
       {"tracking", [&] {
          Schema tracking = weights;
          tracking["properties"]["index"] = Enum(Names<TrackingIndex>());
          tracking["required"].push_back("index");
          return tracking;
        }()},
       {"tape", Record({{"t", {{"type", "array"}, {"items", Type("number")}, {"description", "knot times from 0 (s)"}}},
                        {"x", {{"type", "array"}, {"items", Numbers()}, {"description", "states at the knots"}}},
                        {"u", {{"type", "array"}, {"items", Numbers()}, {"description", "inputs at the knots"}}},
                        {"S", {{"type", "array"}, {"items", Matrix()}, {"description", "cost-to-go matrices at the knots"}}}},
                       {}, "Between knots states and S are cubic Hermite (with f and the Riccati rate at the knots), inputs linear")},
       {"nominal", Record({{"post_impact_knot", Type("integer")},
                           {"pre_impact_knot", Type("integer")},
                           {"clearance_start_knot", Type("integer")},
                           {"activation_knot", Type("integer")},
                           {"period", Type("number")}})},
       {"samples", ArrayOf(sample)},
       {"solver", Record({{"status", Type("string")},
                          {"iterations", Type("integer")},
                          {"seconds", Type("number")},
                          {"smallest_cost_to_go_eigenvalue", Type("number")},
                          {"smallest_cost_to_go_eigenvalue_knot", Type("integer")},
                          {"evaluation_seconds", Type("number")},
                          {"evaluations", Type("integer")},
                          {"variables", Type("integer")},
                          {"constraints", Type("integer")},
                          {"jacobian_nonzeros", Type("integer")},
                          {"largest_violation", Record({{"constraint", Type("string")}, {"amount", Type("number")}, {"relative", Type("number")}})},
                          {"multipliers", Record({{"constraints", Numbers()}, {"lower_bounds", Numbers()}, {"upper_bounds", Numbers()}})},
                          {"final_hessian_perturbation",
                           {{"type", "number"}, {"nullable", true}, {"minimum", 0},
                            {"description", "Ipopt's delta_w in the regular step to the solution (exact Hessian); null where unknown. A warm start takes the multipliers only where it is 0."}}},
                          {"second_order", [] {
                             Schema check = Record({{"negative_curvature_directions", Type("integer")},
                                                    {"most_negative_curvature", Type("number")},
                                                    {"null_pivots", Type("integer")},
                                                    {"negative_eigenvalues", Type("integer")},
                                                    {"constraint_rows", Type("integer")},
                                                    {"variables", Type("integer")}},
                                                   {}, "The KKT matrix's inertia at the solution, factorised apart from Ipopt: negative_curvature_directions (negative eigenvalues and null pivots beyond the constraint rows) is 0 at a strict local minimum; most_negative_curvature (scaled program, to 9 %) says how far a saddle curves down. Null where Ipopt did not converge or the factorisation failed (verdict check second_order).");
                             check["nullable"] = true;
                             return check;
                           }()},
                          {"mesh_refinement", ArrayOf(Record({{"knots", Type("integer")}, {"iterations", Type("integer")},
                                                              {"seconds", Type("number")}, {"status", Type("string")},
                                                              {"objective", Type("number")}, {"succeeded", Type("boolean")}},
                                                             {}, "a mesh solved (coarsest first, the problem's own last)"))}},
                         {"mesh_refinement", "final_hessian_perturbation", "second_order"})},
       {"verification", Record({{"closure_error", Type("number")},
                                {"closure_scaled", Type("number")},
                                {"riccati_sweep_difference", Type("number")},
                                {"riccati_sweeps", Type("integer")},
                                {"integrated_expected_cost_to_go", Type("number")},
                                {"integrated_worst_case_cost_to_go", Type("number")},
                                {"integrated_period", Type("number")},
                                {"feedback_correction", Type("number")}})},
       {"verification_error", Type("string")},
       {"deadbeat", {{"type", "object"}, {"description", "the SLIP's optimised leg-angle law against the deadbeat law (Fig. 7)"}}},
       {"rlc", BuildSchema()}},
      {"verification", "verification_error", "deadbeat", "verdict", "rlc"}, "A solve's result (README \"Result JSON\")");
}

Schema SimulationSchema() {
  const Schema walker = Record({{"steps", Type("integer")},
                                {"survived", Type("boolean")},
                                {"fall_reason", Nullable("string")},
                                {"last_terrain", Numbers()},
                                {"final_state", Numbers()},
                                {"max_abs_input", Type("number")},
                                {"max_abs_demand", Type("number")},
                                {"scuffs", Type("integer")},
                                {"trajectory", ArrayOf(Record({{"terrain", Type("number")}, {"t", Numbers()}, {"x", Matrix()}}))}},
                               {"max_abs_demand", "scuffs"});
  return Record({{"walkers", ArrayOf(walker)},
                 {"steps", Type("integer")},
                 {"seed", Type("integer")},
                 {"index", Enum(Names<TrackingIndex>())},
                 {"scuffing", Enum(Names<Scuffing>())},
                 {"terrain_unit", Type("string")},
                 {"mean_steps", Type("number")},
                 {"median_steps", Type("number")},
                 {"survivors", Type("integer")},
                 {"walker_count", Type("integer")},
                 {"reference", Enum({"result", "passive"})},
                 {"terrain", Record({{"distribution", Enum(Names<TerrainDistribution::Type>())}, {"low", Type("number")}, {"high", Type("number")}, {"unit", Type("string")}})},
                 {"rlc", BuildSchema()}},
                {"scuffing", "rlc"}, "Rough-terrain walkers of a result's tape");
}

Schema SimulationRequestSchema(const ApiLimits& limits) {
  return Closed(
      {{"solve_id", {{"type", "string"}, {"description", "a succeeded solve"}}},
       {"walkers", Integer(1, limits.max_walkers)},
       {"steps", {{"type", "integer"}, {"minimum", 1}, {"description", "per walker; walkers x steps <= " + std::to_string(limits.max_simulated_steps)}}},
       {"seed", Integer(0, 1LL << 62)},
       {"index", Enum(Names<TrackingIndex>())},
       {"scuffing", {{"type", "string"}, {"enum", Names<Scuffing>()},
                     {"description", "fall (default): a swing foot below the ground where the legs cross is a trip; ignored: it passes through"}}},
       {"terrain", Closed({{"low", Type("number")}, {"high", Type("number")}}, {"low", "high"},
                          "a uniform terrain range in the solve's unit (low < high) instead of the problem's")},
       {"record", Closed({{"walkers", Integer(0, 20)}, {"steps", Integer(0, 200)}}, {},
                         "walkers whose first steps' states are returned")}},
      {"solve_id"}, "Rough-terrain walkers on a solved result");
}

Schema SweepRequestSchema(const ApiLimits& limits) {
  Schema schema = Closed(
      {{"base", Ref("Problem")},
       {"grid", {{"type", "array"},
                 {"minItems", 1},
                 {"description", "axes: every combination is a point, the last axis fastest"},
                 {"items", Closed({{"pointer", {{"type", "string"}, {"description", "a JSON pointer to a field the base has"}}},
                                   {"values", {{"type", "array"}, {"minItems", 1}, {"items", Schema::object()}}}},
                                  {"pointer", "values"}, "one axis")}}},
       {"points", {{"type", "array"},
                   {"minItems", 1},
                   {"description", "a list of points, each {JSON pointer: value}"},
                   {"items", {{"type", "object"}, {"minProperties", 1}}}}},
       {"simulation", Closed({{"walkers", Integer(1, limits.max_walkers)}, {"steps", {{"type", "integer"}, {"minimum", 1}}}, {"seed", Integer(0, 1LL << 62)},
                              {"scuffing", Enum(Names<Scuffing>())}},
                             {}, "how each solved point is walked")},
       {"warm_start", Closed({{"along", {{"type", "string"}, {"description", "the pointer of a grid axis"}}}}, {"along"},
                             "start each point from its neighbour's result along a grid axis")}},
      {"base"}, "A sweep: a base problem over a grid or a list of overrides (exactly one of grid and points)");
  // Exactly one of grid and points; a warm start follows a grid axis.
  schema["oneOf"] = {{{"required", {"grid"}}}, {{"required", {"points"}}}};
  schema["anyOf"] = {{{"not", {{"required", {"warm_start"}}}}}, {{"required", {"grid"}}}};
  return schema;
}

Schema SweepSchema() {
  Schema counts = Schema::object();
  for (const char* state : {"queued", "solving", "simulating", "succeeded", "unverified", "failed", "cancelled"}) {
    counts[state] = Type("integer");
  }
  return Record({{"id", Type("string")},
                 {"state", {{"type", "string"},
                            {"enum", {"running", "succeeded", "unverified", "partly_failed", "failed", "cancelled"}},
                            {"description", "unverified: every point walked, some of their solves unverified"}}},
                 {"created_at", Type("number")},
                 {"point_count", Type("integer")},
                 {"counts", Record(counts)},
                 {"links", Record({{"self", Type("string")}, {"result", Type("string")}})}},
                {}, "A sweep's status");
}

Schema SweepTableSchema() {
  const Schema row = Record({{"point", Type("integer")},
                             {"overrides", Type("object")},
                             {"state", Enum({"queued", "solving", "simulating", "succeeded", "unverified", "failed", "cancelled"})},
                             {"solve_id", Nullable("string")},
                             {"simulation_id", Nullable("string")},
                             {"objective", Nullable("number")},
                             {"mean_steps", Nullable("number")},
                             {"survival", Nullable("number")},
                             {"iterations", Nullable("integer")},
                             {"solve_seconds", Nullable("number")},
                             {"warm_start_from", Nullable("integer")},
                             {"reason", Nullable("string")}});
  return Record({{"id", Type("string")}, {"complete", Type("boolean")}, {"columns", Strings()}, {"rows", ArrayOf(row)}},
                {}, "A sweep's table, one row per point");
}

// What the viewer draws a model from (HybridModel::DrawingJson): a planar link tree or a point mass
// on a spring leg.
Schema DrawingSchema() {
  const Schema vector = {{"type", "array"}, {"items", Type("number")}, {"minItems", 2}, {"maxItems", 2},
                         {"description", "(along, across) in the link's frame (models/planar_robot.h)"}};
  const Schema point = {{"type", "array"}, {"description", "[link index, (along, across)]"}};
  const Schema link = Record({{"name", Type("string")},
                              {"coordinate", Type("integer")},
                              {"coordinate_sign", Type("number")},
                              {"angle_offset", Type("number")},
                              {"parent", Nullable("integer")},
                              {"joint", vector},
                              {"segments", ArrayOf(ArrayOf(vector))},
                              {"masses", ArrayOf(vector)},
                              {"points", {{"type", "object"}, {"additionalProperties", vector}}}},
                             {"coordinate_sign", "angle_offset", "points"});
  return Record({{"type", Enum({"links", "spring_leg"})},
                 {"angles", Enum({"absolute", "relative"})},
                 {"links", ArrayOf(link)},
                 {"stance_foot", point},
                 {"swing_foot", point},
                 {"rest_length", Type("number")}},
                {"angles", "links", "stance_foot", "swing_foot", "rest_length"},
                "links: a planar tree drawn by forward kinematics from the state (each link's angle "
                "coordinate_sign * q[coordinate] + angle_offset, added to its parent's when angles are relative); "
                "spring_leg: a point mass on a massless spring leg of rest_length");
}

// How the viewer presents a model (HybridModel::Viewer, ViewerWithLaws), so that it names none.
Schema ViewerSchema() {
  const Schema words = Record({{"impact", {{"type", "string"}, {"description", "the guard's event: impact, touchdown"}}},
                               {"pre_impact", {{"type", "string"}, {"description", "the state at it"}}},
                               {"post_impact", {{"type", "string"}, {"description", "the state after the reset"}}},
                               {"resets", {{"type", "string"}, {"description", "the resets, the gaps of a recorded trajectory"}}},
                               {"terrain", {{"type", "string"}, {"description", "the terrain's values: slopes, ground heights"}}}});
  const Schema law = Record({{"name", {{"type", "string"}, {"description", "the result's field holding it"}}},
                             {"label", {{"type", "string"}, {"description", "the tab that draws it"}}}});
  return Record({{"words", words},
                 {"recording", {{"type", "string"}, {"description", "what a recorded step holds when the reset is not an instant, or empty"}}},
                 {"phase", Record({{"view", Enum(Names<ViewerSpec::PhaseView>())}, {"label", Type("string")}},
                                  {}, "the phase tab: each coordinate against its rate, or a point mass's flight")},
                 {"laws", {{"type", "array"}, {"items", law}, {"description", "the family's reference laws, each an extra tab"}}}},
                {}, "The model's words for a step's events and the views the viewer draws of it");
}

Schema PhaseDataSchema() {
  const Schema points = ArrayOf(Record({{"x", Type("number")}, {"y", Type("number")}, {"terrain", Type("number")}}));
  const Schema pair = Record({{"name", Type("string")},
                              {"x_label", Type("string")},
                              {"y_label", Type("string")},
                              {"nominal", Record({{"x", Numbers()}, {"y", Numbers()}, {"t", Numbers()}})},
                              {"may_hit_ground", Record({{"x", Numbers()}, {"y", Numbers()}})},
                              {"pre_impact", points},
                              {"post_impact", points},
                              {"projected", points}});
  const Schema input = Record({{"name", Type("string")},
                               {"unit", Type("string")},
                               {"limits", {{"type", "array"}, {"items", Type("number")}, {"description", "[lower, upper]"}}},
                               {"values", Numbers()}});
  return Record({{"model", Type("string")},
                 {"state_names", Strings()},
                 {"state_units", Strings()},
                 {"input_names", Strings()},
                 {"input_units", Strings()},
                 {"drawing", DrawingSchema()},
                 {"viewer", ViewerSchema()},
                 {"terrain_unit", Type("string")},
                 {"pairs", ArrayOf(pair)},
                 {"control", Record({{"t", Numbers()},
                                     {"u", {{"type", "array"}, {"items", Type("number")}, {"description", "the first input"}}},
                                     {"inputs", ArrayOf(input)}})},
                 {"nominal_cycle", Record({{"start", Type("number")}, {"end", Type("number")}})}},
                {}, "Each coordinate against its rate along the tape, with the samples' impacts (the paper's Fig. 9), "
                    "the control, and the model's names, units, drawing and viewer block");
}

Schema ModelListSchema() {
  const Schema parameter = Record({{"name", Type("string")},
                                   {"default", Type("number")},
                                   {"exclusive_minimum", Type("number")},
                                   {"exclusive_maximum", Type("number")},
                                   {"unit", Type("string")},
                                   {"description", Type("string")}});
  // What the parameters' intervals cannot say (models/hybrid_model.h): left operator factor x right.
  const Schema relation = Record({{"left", Type("string")},
                                  {"operator", Enum(Names<ParameterRelation::Comparison>())},
                                  {"factor", Type("number")},
                                  {"right", Type("string")},
                                  {"requirement", {{"type", "string"}, {"description", "the error's text before \"(got ...)\""}}}});
  // A family set by parameters (the compass gait, the SLIP), or one whose model is a description
  // (planar_robot: its states and inputs are the described robot's).
  const Schema parameter_family = Record({{"name", Type("string")},
                                          {"kind", Enum({"parameters"})},
                                          {"description", Type("string")},
                                          {"parameters", ArrayOf(parameter)},
                                          {"relations", ArrayOf(relation)},
                                          {"state_names", Strings()},
                                          {"state_units", Strings()},
                                          {"input_names", Strings()},
                                          {"input_units", Strings()},
                                          {"input_limits", Numbers()},
                                          {"terrain", Record({{"parameter", Type("string")},
                                                              {"si_unit", Type("string")},
                                                              {"units", Strings()},
                                                              {"minimum", Type("number")},
                                                              {"maximum", Type("number")}})},
                                          {"drawing", DrawingSchema()},
                                          {"viewer", ViewerSchema()}});
  const Schema described_family = Record({{"name", Type("string")},
                                          {"kind", Enum({"description"})},
                                          {"description", Type("string")},
                                          {"schema", {{"type", "object"}, {"description", "the JSON Schema of the family's model object"}}},
                                          {"max_states_and_inputs", Type("integer")}});
  return Record({{"models", ArrayOf({{"oneOf", {parameter_family, described_family}}})}});
}

// POST /api/v1/models/describe: a problem's `model` object in, what it is out.
Schema ModelDescriptionRequestSchema() {
  return Closed({{"model", ProblemSchema().at("properties").at("model")}}, {"model"},
                "A problem's model, as in POST /api/v1/solves");
}

Schema ModelDescriptionSchema() {
  return Record({{"name", Type("string")},
                 {"state_names", Strings()},
                 {"state_units", Strings()},
                 {"input_names", Strings()},
                 {"input_units", Strings()},
                 {"input_limits", {{"type", "array"}, {"items", Numbers()}, {"description", "[lower, upper] per input"}}},
                 {"terrain", Record({{"parameter", Type("string")},
                                     {"si_unit", Type("string")},
                                     {"units", Strings()},
                                     {"minimum", Type("number")},
                                     {"maximum", Type("number")}})},
                 {"drawing", DrawingSchema()},
                 {"viewer", ViewerSchema()}},
                {}, "The model's states, inputs and their units and limits, its terrain parameter and range, its drawing "
                    "and how the viewer presents it");
}

Schema ErrorSchema() {
  return Record({{"type", Type("string")},
                 {"title", Type("string")},
                 {"status", Type("integer")},
                 {"detail", Type("string")},
                 {"instance", Type("string")},
                 {"errors", {{"type", "array"},
                             {"description", "the offending fields by JSON pointer (RFC 6901)"},
                             {"items", Record({{"pointer", Type("string")}, {"detail", Type("string")}})}}}},
                {"type", "instance", "errors"}, "RFC 9457 problem details");
}

const std::map<std::string, Schema>& QueryParameters() {
  static const std::map<std::string, Schema> parameters = {
      {"state", {{"description", "only jobs in this state"}, {"schema", Enum(kJobStates)}}},
      {"model", {{"description", "only jobs of this model"}, {"schema", Type("string")}}},
      {"cursor", {{"description", "next_cursor of the previous page"}, {"schema", Type("string")}}},
      {"limit", {{"description", "items per page"}, {"schema", Integer(1, kMaxListLimit)}}},
      {"solve_id", {{"description", "only the simulations of this solve"}, {"schema", Type("string")}}},
      {"format", {{"description", "csv: one table; npz: every table (and a result's tape as arrays)"},
                  {"required", true},
                  {"schema", Enum({"csv", "npz"})}}},
      {"table", {{"description", "for csv: tape or samples (a solve), walkers or trajectories (a simulation); "
                                 "the first by default"},
                 {"schema", Enum({"tape", "samples", "walkers", "trajectories"})}}},
  };
  return parameters;
}

}  // namespace

nlohmann::json Api::OpenApiDocument() {
  const ApiLimits limits;
  Schema paths = Schema::object();
  for (const Route& r : Routes()) {
    std::string method = r.method;
    std::transform(method.begin(), method.end(), method.begin(), ::tolower);
    Schema success = {{"description", r.summary}};
    if (!r.response_schema.empty()) {
      success["content"] = {{r.response_type, {{"schema", Ref(r.response_schema)}}}};
    } else if (r.response_type != "application/json") {
      success["content"] = Schema::object();
      for (std::size_t start = 0; start <= r.response_type.size();) {
        const std::size_t end = std::min(r.response_type.find('|', start), r.response_type.size());
        const std::string type = r.response_type.substr(start, end - start);
        success["content"][type] = {{"schema", type.rfind("text/", 0) == 0 ? Type("string")
                                                                           : Schema{{"type", "string"}, {"format", "binary"}}}};
        start = end + 1;
      }
    }
    if (r.status == 202 && r.method == "POST" && r.pattern.find("{id}") == std::string::npos) {
      success["headers"] = {{"Location", {{"description", "the new job or sweep"}, {"schema", Type("string")}}}};
    }
    Schema responses = {{std::to_string(r.status), success},
                        {"default", {{"description", "an error, naming the field by JSON pointer where there is one"},
                                     {"content", {{"application/problem+json", {{"schema", Ref("Error")}}}}}}}};
    if (r.operation_id == "submitSolve") {
      responses["200"] = {{"description", "a repeated submission: the job of the same Idempotency-Key and body"},
                          {"content", {{"application/json", {{"schema", Ref(r.response_schema)}}}}}};
    }
    Schema op = {{"operationId", r.operation_id}, {"tags", {r.tag}}, {"summary", r.summary}, {"responses", responses}};
    Schema parameters = Schema::array();
    if (r.pattern.find("{id}") != std::string::npos) {
      parameters.push_back({{"name", "id"}, {"in", "path"}, {"required", true}, {"schema", Type("string")}});
    }
    if (r.operation_id == "submitSolve") {
      parameters.push_back({{"name", "Idempotency-Key"},
                            {"in", "header"},
                            {"required", false},
                            {"description", "the same key and body return the same job (at most 200 characters)"},
                            {"schema", {{"type", "string"}, {"maxLength", 200}}}});
    }
    for (const std::string& name : r.query) {
      Schema parameter = QueryParameters().at(name);
      parameter["name"] = name;
      parameter["in"] = "query";
      if (!parameter.contains("required")) parameter["required"] = false;
      parameters.push_back(parameter);
    }
    if (!parameters.empty()) op["parameters"] = parameters;
    if (!r.request_schema.empty()) {
      op["requestBody"] = {{"required", true}, {"content", {{"application/json", {{"schema", Ref(r.request_schema)}}}}}};
    }
    if (r.public_route) op["security"] = Schema::array();
    paths[r.pattern][method] = op;
  }
  return {
      {"openapi", "3.0.3"},
      {"info",
       {{"title", "rlc: robust limit cycles for legged locomotion"},
        {"version", kVersion},
        {"description",
         "Design gaits robust to unseen terrain (Dai & Tedrake, CDC 2012). Solves and simulations are jobs: submit, "
         "follow the status, read the result. With a token (rlc serve --token) every route but /healthz needs "
         "Authorization: Bearer <token>; without one (loopback only) none does."}}},
      {"tags",
       {{{"name", "solves"}, {"description", "the robust limit cycle program, as jobs"}},
        {{"name", "simulations"}, {"description", "rough-terrain walkers of a solved result, as jobs"}},
        {{"name", "sweeps"}, {"description", "a problem solved and walked at many points"}},
        {{"name", "models"}, {"description", "the model registry and the problem's schema"}},
        {{"name", "service"}, {"description", "health and this document"}}}},
      {"security", {{{"bearer", Schema::array()}}}},
      {"paths", paths},
      {"components",
       {{"securitySchemes", {{"bearer", {{"type", "http"}, {"scheme", "bearer"}, {"description", "the server's --token"}}}}},
        {"schemas",
         {{"Problem", ProblemSchema()},
          {"Result", ResultSchema()},
          {"SolveJob", JobSchema(true)},
          {"SimulationJob", JobSchema(false)},
          {"SolveJobList", ListSchema("SolveJob")},
          {"SimulationJobList", ListSchema("SimulationJob")},
          {"IterationList", Record({{"id", Type("string")},
                                    {"state", Enum(kJobStates)},
                                    {"iterations", ArrayOf(Record({{"iteration", Type("integer")},
                                                                   {"objective", Type("number")},
                                                                   {"constraint_violation", Type("number")},
                                                                   {"elapsed_seconds", Type("number")}}))}})},
          {"PhaseData", PhaseDataSchema()},
          {"SimulationRequest", SimulationRequestSchema(limits)},
          {"Simulation", SimulationSchema()},
          {"SweepRequest", SweepRequestSchema(limits)},
          {"Sweep", SweepSchema()},
          {"SweepTable", SweepTableSchema()},
          {"ModelList", ModelListSchema()},
          {"ModelDescriptionRequest", ModelDescriptionRequestSchema()},
          {"ModelDescription", ModelDescriptionSchema()},
          {"Health", Record({{"status", Enum({"ok"})}})},
          {"Readiness", Record({{"status", Enum({"ready"})}, {"queued", Type("integer")}})},
          {"JsonSchema", {{"type", "object"}, {"description", "a JSON Schema (OpenAPI 3.0 dialect)"}}},
          {"JsonObject", Type("object")},
          {"ExampleList",
           Record({{"examples", ArrayOf(Record({{"file", Type("string")}, {"title", Type("string")}, {"shows", Type("string")},
                                                 {"expect", Type("string")}, {"problem", Ref("Problem")}}))},
                   {"sweeps", ArrayOf(Record({{"file", Type("string")}, {"title", Type("string")}, {"shows", Type("string")},
                                               {"expect", Type("string")}, {"sweep", Ref("SweepRequest")}}))}},
                  {}, "examples/catalog.json, each entry with its file")},
          {"Error", ErrorSchema()}}}}}};
}

}  // namespace rlc

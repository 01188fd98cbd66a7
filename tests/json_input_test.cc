// Strict JSON input: the text parser (malformed text, duplicate keys) and the problem parser,
// whose every rejection names the offending field by its JSON pointer.

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "models/registry.h"
#include "solver/problem.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"

namespace rlc {
namespace {

using nlohmann::json;

constexpr double kDeg = std::numbers::pi / 180.0;

std::string ReadFile(const std::string& relative) {
  const std::string path = std::string(RLC_SOURCE_DIR) + "/" + relative;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

json RoughProblem() { return ParseJsonText(ReadFile("examples/compass_gait_rough.json")); }

// The pointer of the InputError that `fn` throws, or "<accepted>".
std::string RejectedAt(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.pointer();
  }
  return "<accepted>";
}

// ----- ParseJsonText -----

TEST(ParseJsonTextTest, RejectsMalformedText) {
  for (const std::string text :
       {"", "{", "{\"a\": 1,}", "[1 2]", "{'a': 1}", "{\"a\": nan}", "{\"a\": 01}", "1 2",
        "{\"a\": \"unterminated}", "// comment\n{}"}) {
    SCOPED_TRACE(text);
    try {
      ParseJsonText(text);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.pointer(), "");
      EXPECT_NE(std::string(e.what()).find("is not valid JSON"), std::string::npos) << e.what();
      // One line, fit for the CLI's one-line messages.
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  }
}

TEST(ParseJsonTextTest, RejectsNumbersThatOverflowADouble) {
  EXPECT_EQ(RejectedAt([] { ParseJsonText("{\"nominal\": 1e999}"); }), "");
  EXPECT_EQ(RejectedAt([] { ParseJsonText("[-1e999]"); }), "");
}

TEST(ParseJsonTextTest, RejectsDuplicateKeysAtAnyDepth) {
  for (const std::string text : {"{\"a\": 1, \"a\": 2}", "{\"x\": {\"b\": 1, \"b\": 1}}",
                                 "[{\"k\": 1}, {\"k\": 2, \"j\": {}, \"k\": 3}]"}) {
    SCOPED_TRACE(text);
    try {
      ParseJsonText(text);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.pointer(), "");
      EXPECT_NE(e.detail().find("duplicate key"), std::string::npos) << e.what();
    }
  }
}

TEST(ParseJsonTextTest, AcceptsEqualKeysInDifferentObjects) {
  const json doc = ParseJsonText(
      "{\"a\": {\"k\": 1, \"n\": {\"k\": 2}}, \"b\": {\"k\": 3}, \"c\": [{\"k\": 4}, {\"k\": 5}], "
      "\"k\": 6}");
  EXPECT_EQ(doc["a"]["k"], 1);
  EXPECT_EQ(doc["a"]["n"]["k"], 2);
  EXPECT_EQ(doc["b"]["k"], 3);
  EXPECT_EQ(doc["c"][1]["k"], 5);
  EXPECT_EQ(doc["k"], 6);
}

// ----- JsonObjectReader details -----

TEST(JsonObjectReaderTest, EscapesPointerTokensAndRejectsUnreadKeys) {
  const json doc = {{"a/b", 1}, {"c~d", 2}, {"n", 3}};
  JsonObjectReader reader(doc, "/root");
  EXPECT_EQ(reader.Number("n"), 3.0);
  EXPECT_EQ(reader.PointerTo("a/b"), "/root/a~1b");
  EXPECT_EQ(reader.PointerTo("c~d"), "/root/c~0d");
  EXPECT_EQ(RejectedAt([&] { reader.Finish(); }), "/root/a~1b");
}

TEST(JsonObjectReaderTest, RejectsNonFiniteAndMistypedValues) {
  const json doc = {{"inf", std::numeric_limits<double>::infinity()},
                    {"nan", std::numeric_limits<double>::quiet_NaN()},
                    {"text", "5"},
                    {"fraction", 2.5},
                    {"big", 1e300},
                    {"list", {1, "x"}}};
  JsonObjectReader reader(doc, "");
  EXPECT_EQ(RejectedAt([&] { reader.Number("inf"); }), "/inf");
  EXPECT_EQ(RejectedAt([&] { reader.Number("nan"); }), "/nan");
  EXPECT_EQ(RejectedAt([&] { reader.Number("text"); }), "/text");
  EXPECT_EQ(RejectedAt([&] { reader.Integer("fraction"); }), "/fraction");
  EXPECT_EQ(RejectedAt([&] { reader.Integer("big"); }), "/big");
  EXPECT_EQ(RejectedAt([&] { reader.NumberArray("list"); }), "/list/1");
  EXPECT_EQ(RejectedAt([&] { reader.Number("missing"); }), "/missing");
  EXPECT_EQ(reader.Number("missing", 4.0), 4.0);
}

// ----- ParseProblem -----

TEST(ParseProblemTest, AcceptsTheRoughTerrainExample) {
  const Problem problem = ParseProblem(RoughProblem());
  ASSERT_NE(problem.model, nullptr);
  EXPECT_EQ(problem.model->name(), "compass_gait");
  EXPECT_EQ(problem.model->input_lower()[0], -30.0);
  EXPECT_EQ(problem.model->input_upper()[0], 30.0);
  EXPECT_EQ(problem.terrain_unit, "deg");
  // Degrees are converted to radians.
  EXPECT_DOUBLE_EQ(problem.terrain_nominal, 5.0 * kDeg);
  EXPECT_EQ(problem.terrain.type(), TerrainDistribution::Type::kUniform);
  EXPECT_DOUBLE_EQ(problem.terrain.low(), 2.0 * kDeg);
  EXPECT_DOUBLE_EQ(problem.terrain.high(), 8.0 * kDeg);
  EXPECT_DOUBLE_EQ(problem.TerrainToSi(5.0), 5.0 * kDeg);
  EXPECT_DOUBLE_EQ(problem.TerrainFromSi(problem.terrain_nominal), 5.0);
  Eigen::MatrixXd Q = Eigen::Vector4d(10, 10, 1, 1).asDiagonal();
  EXPECT_EQ(problem.lqr.Q, Q);
  EXPECT_EQ(problem.lqr.R, Eigen::MatrixXd::Identity(1, 1));
  EXPECT_EQ(problem.tracking_index, TrackingIndex::kTime);
  EXPECT_EQ(problem.tracking.Q, problem.lqr.Q);
  EXPECT_EQ(problem.tracking.R, problem.lqr.R);
  EXPECT_EQ(problem.source, RoughProblem());
}

TEST(ParseProblemTest, AcceptsThePassiveExampleInRadians) {
  const Problem problem =
      ParseProblem(ParseJsonText(ReadFile("examples/compass_gait_passive.json")));
  EXPECT_EQ(problem.terrain_unit, "rad");
  EXPECT_EQ(problem.terrain_nominal, 0.0525);
  EXPECT_EQ(problem.TerrainFromSi(0.0525), 0.0525);
}

TEST(ParseProblemTest, ConvertsDiscreteValuesAndOptionalFields) {
  json doc = RoughProblem();
  doc["terrain"]["distribution"] = {{"type", "discrete"},
                                    {"values", {3.0, 6.0}},
                                    {"probabilities", {0.25, 0.75}}};
  doc["terrain"]["nominal"] = 6.0;
  doc["tracking"] = {{"index", "phase"}, {"Q", {1, 2, 3, 4}}, {"R", {0.5}}};
  const Problem problem = ParseProblem(doc);
  ASSERT_EQ(problem.terrain.values().size(), 2u);
  EXPECT_DOUBLE_EQ(problem.terrain.values()[0], 3.0 * kDeg);
  EXPECT_DOUBLE_EQ(problem.terrain.values()[1], 6.0 * kDeg);
  EXPECT_DOUBLE_EQ(problem.terrain.probabilities()[1], 0.75);
  EXPECT_DOUBLE_EQ(problem.terrain_nominal, 6.0 * kDeg);
  EXPECT_EQ(problem.tracking_index, TrackingIndex::kPhase);
  EXPECT_EQ(problem.tracking.Q(3, 3), 4.0);
  EXPECT_EQ(problem.tracking.R(0, 0), 0.5);
  EXPECT_EQ(problem.lqr.R(0, 0), 1.0);  // unchanged

  // Without probabilities a discrete distribution is uniform over its values.
  doc["terrain"]["distribution"].erase("probabilities");
  const Problem equal = ParseProblem(doc);
  EXPECT_DOUBLE_EQ(equal.terrain.probabilities()[0], 0.5);

  // A truncated normal, in radians.
  doc["terrain"] = {{"unit", "rad"},
                    {"nominal", 0.08},
                    {"distribution",
                     {{"type", "normal"}, {"mean", 0.08}, {"stddev", 0.01}, {"low", 0.05}, {"high", 0.11}}}};
  const Problem normal = ParseProblem(doc);
  EXPECT_EQ(normal.terrain.type(), TerrainDistribution::Type::kNormal);
  EXPECT_EQ(normal.terrain.mean(), 0.08);
  EXPECT_EQ(normal.terrain.stddev(), 0.01);
}

struct Rejection {
  std::string what;
  std::function<void(json&)> edit;
  std::string pointer;
};

// The table of bad problems that the published schema is checked against too
// (python/tests/test_schema.py): each case is the rough-terrain example with a JSON Patch.
TEST(ParseProblemTest, RejectsBadInputNamingTheField) {
  const json table = ParseJsonText(ReadFile("tests/bad_problems.json"));
  const json base = ParseJsonText(ReadFile(table.at("base").get<std::string>()));
  ASSERT_GE(table.at("cases").size(), 40u);
  for (const json& c : table.at("cases")) {
    const json doc = base.patch(c.at("patch"));
    SCOPED_TRACE(c.at("what").get<std::string>() + ": " + doc.dump());
    EXPECT_EQ(RejectedAt([&] { ParseProblem(doc); }), c.at("pointer").get<std::string>());
  }
}

// What JSON text cannot hold (and so no request can send), in memory.
TEST(ParseProblemTest, RejectsNonFiniteNumbersNamingTheField) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Rejection> cases = {
      {"infinite nominal", [inf](json& d) { d["terrain"]["nominal"] = inf; }, "/terrain/nominal"},
      {"infinite high", [inf](json& d) { d["terrain"]["distribution"]["high"] = inf; },
       "/terrain/distribution/high"},
      {"NaN Q entry",
       [](json& d) { d["lqr"]["Q"][2] = std::numeric_limits<double>::quiet_NaN(); }, "/lqr/Q/2"},
  };
  for (const Rejection& c : cases) {
    json doc = RoughProblem();
    c.edit(doc);
    SCOPED_TRACE(c.what + ": " + doc.dump());
    EXPECT_EQ(RejectedAt([&] { ParseProblem(doc); }), c.pointer);
  }
}

TEST(ParseProblemTest, HugeNumbersInTextAreRejectedBeforeTheyBecomeInfinite) {
  std::string text = ReadFile("examples/compass_gait_rough.json");
  const std::string nominal = "\"nominal\": 5.0";
  const std::size_t at = text.find(nominal);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, nominal.size(), "\"nominal\": 1e999");
  try {
    ParseProblem(ParseJsonText(text));
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "");
    EXPECT_NE(std::string(e.what()).find("1e999"), std::string::npos) << e.what();
  }
}

TEST(ParseJsonTextTest, DeepNestingIsRejectedWithoutRecursion) {
  // Copying or printing such a value would recurse once per level; 200000 levels would overflow
  // any thread's stack. The limit applies to arrays and objects alike, also inside a document.
  for (const std::string& text :
       {std::string(200000, '['), std::string(200000, '[') + std::string(200000, ']'),
        "{\"model\": " + std::string(100000, '[') + std::string(100000, ']') + "}",
        [] {
          std::string t;
          for (int i = 0; i < 50000; ++i) t += "{\"a\":";
          return t + "1" + std::string(50000, '}');
        }()}) {
    SCOPED_TRACE(text.substr(0, 20));
    try {
      ParseJsonText(text);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.pointer(), "");
    }
  }
  const auto nested = [](int levels) { return std::string(levels, '[') + std::string(levels, ']'); };
  EXPECT_NO_THROW(ParseJsonText(nested(kMaxJsonDepth)));
  try {
    ParseJsonText(nested(kMaxJsonDepth + 1));
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(e.detail().find("deeper than " + std::to_string(kMaxJsonDepth)), std::string::npos) << e.what();
  }
}

// (The tiny values that would overflow in the solver are cases of tests/bad_problems.json.)
TEST(ParseProblemTest, TinyButHarmlessNumbersAreAccepted) {
  // Tiny but harmless values stay accepted.
  json doc = RoughProblem();
  doc["lqr"]["Q"] = {5e-324, 0, 1e-300, 1};
  doc["lqr"]["R"] = {1e-8};
  doc["solver"] = {{"tolerance", 1e-12}};
  EXPECT_EQ(RejectedAt([&] { ParseProblem(doc); }), "<accepted>");
}

TEST(ParseProblemTest, ErrorMessagesReadOnFromThePointer) {
  json doc = RoughProblem();
  doc["terrain"]["distribution"]["low"] = 9.0;
  try {
    ParseProblem(doc);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/terrain/distribution/low " + e.detail());
    EXPECT_NE(e.detail().find("must be < high"), std::string::npos) << e.detail();
  }
}

// ----- The published schema's defaults -----

// Each "default" of `schema` and of its fields (through "properties"), by JSON pointer.
void CollectDefaults(const json& schema, const std::string& pointer, std::map<std::string, json>* out) {
  if (schema.contains("default")) (*out)[pointer] = schema.at("default");
  if (schema.contains("properties")) {
    for (const auto& [key, child] : schema.at("properties").items()) CollectDefaults(child, pointer + "/" + key, out);
  }
}

// A problem of the model `info` describes with only what is required (a uniform terrain in the
// middle of its range, SI; unit weights) and every optional object empty, so that the parser
// fills in each of their fields.
json MinimalProblem(const json& info) {
  const double low = info.at("terrain").at("minimum"), high = info.at("terrain").at("maximum");
  return {{"model", {{"name", info.at("name")}, {"parameters", json::object()}}},
          {"terrain",
           {{"nominal", 0.5 * (low + high)},
            {"distribution", {{"type", "uniform"}, {"low", 0.6 * low + 0.4 * high}, {"high", 0.4 * low + 0.6 * high}}},
            {"samples", json::object()}}},
          {"lqr",
           {{"Q", std::vector<double>(info.at("state_names").size(), 1.0)},
            {"R", std::vector<double>(info.at("input_names").size(), 1.0)}}},
          {"tracking", json::object()},
          {"transcription", json::object()},
          {"solver", json::object()},
          {"initial_guess", json::object()}};
}

// The viewer's form fills absent fields from the schema's defaults (GET /api/v1/schemas/problem):
// each field the parser fills in has a "default" equal to what ParseProblem then holds, and no
// other field has one.
TEST(ProblemSchemaTest, TheSchemasDefaultsAreTheParsersDefaults) {
  const json schema = ProblemSchema();
  std::map<std::string, json> published;
  for (const auto& [key, child] : schema.at("properties").items()) {
    if (key != "model") CollectDefaults(child, "/" + key, &published);  // the models' are below
  }
  const json& info = FindModel("compass_gait")->info;
  const Problem p = ParseProblem(MinimalProblem(info));
  json nominal_gait = MinimalProblem(info);
  nominal_gait["initial_guess"] = {{"type", "nominal_gait"},
                                   {"pre_impact_posture", {{"stance", 0.2}, {"swing", -0.2}}},
                                   {"step_duration", 0.5}};
  const NominalGaitSettings g = ParseProblem(nominal_gait).initial_guess.nominal;
  const TranscriptionOptions& t = p.transcription;
  const std::map<std::string, json> parsed = {
      {"/terrain/samples/count", p.samples.count},
      {"/terrain/samples/rule", Name(p.samples.rule)},
      {"/lqr/discount", p.lqr.discount},
      {"/tracking/discount", p.tracking.discount},
      {"/tracking/index", Name(p.tracking_index)},
      {"/tracking/impact_feedback", p.impact_feedback},
      {"/objective", Name(p.objective)},
      {"/transcription/knots", t.knots},
      {"/transcription/clearance", t.clearance},
      {"/transcription/clearance_margin", t.clearance_margin},
      {"/transcription/max_duration_ratio", t.max_duration_ratio},
      {"/transcription/min_duration", t.min_duration},
      {"/transcription/max_duration", t.max_duration},
      {"/transcription/durations", Name(t.durations)},
      {"/transcription/min_phase_advance", t.min_phase_advance},
      {"/transcription/input_headroom", t.input_headroom},
      {"/transcription/pinned_states", t.pinned_states},
      {"/transcription/mesh_refinement", t.mesh_refinement},
      {"/solver/hessian", Name(p.solver.hessian)},
      {"/solver/max_iterations", p.solver.max_iterations},
      {"/solver/tolerance", p.solver.tolerance},
      {"/solver/max_cpu_seconds", p.solver.max_cpu_seconds},
      {"/solver/ipopt", p.solver.ipopt},
      {"/initial_guess/type", Name(p.initial_guess.type)},
      {"/initial_guess/knots", g.knots},
      {"/initial_guess/max_iterations", g.max_iterations},
      {"/initial_guess/clearance_from_lift_off", g.clearance_from_lift_off},
  };
  EXPECT_EQ(published, parsed);

  // Each model with parameters: its parameters, input limits and terrain (parameter, unit).
  for (const ModelEntry& entry : ModelRegistry()) {
    if (entry.info.at("kind") != "parameters") continue;
    SCOPED_TRACE(entry.name);
    std::map<std::string, json> model_defaults;
    CollectDefaults(entry.model_schema, "/model", &model_defaults);
    const Problem problem = ParseProblem(MinimalProblem(entry.info));
    std::map<std::string, json> model_parsed = {
        {"/model/input_limits", {problem.model->input_lower()[0], problem.model->input_upper()[0]}}};
    for (const auto& [name, value] : problem.model->parameters()) model_parsed["/model/parameters/" + name] = value;
    EXPECT_EQ(model_defaults, model_parsed);
    for (const json& branch : schema.at("anyOf")) {
      if (branch.at("properties").at("model").at("properties").at("name").at("enum") != json::array({entry.name})) continue;
      const json& terrain = branch.at("properties").at("terrain").at("properties");
      EXPECT_EQ(terrain.at("unit").at("default"), problem.terrain_unit);
      EXPECT_EQ(terrain.at("parameter").at("default"), problem.model->Terrain().parameter);
    }
  }
}

// ----- LoadResult: a result read back from a file or a request -----

// A real result (a 12-knot solve of the paper's example), kept with the fuzzing seeds.
json SmallResult() { return ParseJsonText(ReadFile("tests/fuzz/corpus/result/small_result.json")); }

TEST(LoadResultTest, AcceptsARealResult) {
  const LoadedResult loaded = LoadResult(SmallResult());
  EXPECT_EQ(loaded.tape.size(), 13);
  EXPECT_EQ(loaded.layout.samples.size(), SmallResult().at("samples").size());
}

// A result stored when the allowed Ipopt options were wider (mumps_pivot_order 3, SCOTCH, before
// it was refused) is still read: reading a result does not solve it.
TEST(LoadResultTest, AResultsIpoptOptionsDoNotMatterToReadingIt) {
  json result = SmallResult();
  result["problem"]["solver"]["ipopt"] = {{"mumps_pivot_order", 3}};
  EXPECT_THROW(ParseProblem(result.at("problem")), InputError);
  const LoadedResult loaded = LoadResult(result);
  EXPECT_EQ(loaded.tape.size(), 13);
}

// These were findings of the result fuzz target (tests/fuzz/regressions/result/): knot indices
// that were used unchecked (out-of-bounds reads), floats converted to int (undefined beyond
// INT_MAX), a non-monotone tape that escaped as a bare runtime_error. Each is now an InputError
// naming the field.
TEST(LoadResultTest, BrokenResultsAreRejectedNamingTheField) {
  const std::vector<Rejection> cases = {
      {"projected knot beyond the tape", [](json& r) { r["samples"][0]["projected_knot"] = 100000; }, "/samples/0/projected_knot"},
      {"negative pre-impact knot", [](json& r) { r["samples"][1]["pre_impact_knot"] = -5; }, "/samples/1/pre_impact_knot"},
      {"huge float knot", [](json& r) { r["nominal"]["pre_impact_knot"] = 1e300; }, "/nominal/pre_impact_knot"},
      {"activation knot beyond the tape", [](json& r) { r["nominal"]["activation_knot"] = 1e9; }, "/nominal/activation_knot"},
      {"short pre-impact state", [](json& r) { r["samples"][0]["pre_impact_state"] = {1}; }, "/samples/0/pre_impact_state"},
      {"post-impact state not an array", [](json& r) { r["samples"][2]["post_impact_state"] = "x"; }, "/samples/2/post_impact_state"},
      {"no samples", [](json& r) { r["samples"] = json::array(); }, "/samples"},
      {"samples not an array", [](json& r) { r["samples"] = json::object(); }, "/samples"},
      {"no nominal sample", [](json& r) { for (json& s : r["samples"]) s["nominal"] = false; }, "/samples"},
      {"nominal not a boolean", [](json& r) { r["samples"][0]["nominal"] = 1; }, "/samples/0/nominal"},
      {"sample value a string", [](json& r) { r["samples"][0]["value_si"] = "s"; }, "/samples/0/value_si"},
      {"short state", [](json& r) { r["tape"]["x"][0] = {1, 2}; }, "/tape/x/0"},
      {"S not square", [](json& r) { r["tape"]["S"][1] = {{1}}; }, "/tape/S/1"},
      {"S row short", [](json& r) { r["tape"]["S"][1][2] = {1, 2}; }, "/tape/S/1/2"},
      {"times not increasing", [](json& r) { r["tape"]["t"][2] = r["tape"]["t"][1]; }, "/tape/t/2"},
      {"fewer states than times", [](json& r) { r["tape"]["x"].erase(0); }, "/tape/x"},
      {"tape a number", [](json& r) { r["tape"] = 3; }, "/tape"},
      {"nominal missing", [](json& r) { r.erase("nominal"); }, "/nominal"},
      {"the echoed problem's field", [](json& r) { r["problem"]["terrain"]["nominal"] = "five"; }, "/problem/terrain/nominal"},
      {"a state that is no gait", [](json& r) { r["tape"]["x"][3][0] = -1.0; }, "/tape/x"},
      {"a negative final perturbation", [](json& r) { r["solver"]["final_hessian_perturbation"] = -1e-3; },
       "/solver/final_hessian_perturbation"},
      {"a final perturbation as text", [](json& r) { r["solver"]["final_hessian_perturbation"] = "none"; },
       "/solver/final_hessian_perturbation"},
  };
  for (const Rejection& c : cases) {
    json result = SmallResult();
    c.edit(result);
    SCOPED_TRACE(c.what);
    EXPECT_EQ(RejectedAt([&] { LoadResult(result); }), c.pointer);
  }
}

// A warm start of the same program size takes the result's multipliers only when its solve's last
// step is known to have needed no Hessian perturbation; a result that does not say (null, or one
// written before the field) is taken as perturbed.
TEST(LoadResultTest, AWarmStartTakesTheMultipliersOnlyOfAStrictMinimum) {
  const auto multipliers_of = [](const json& result) {
    CycleLayout layout;
    Multipliers multipliers;
    ResultInitialGuess(ParseProblem(result.at("problem")), result, &layout, &multipliers);
    return multipliers;
  };
  json result = SmallResult();
  ASSERT_FALSE(result["solver"].contains("final_hessian_perturbation"));
  EXPECT_EQ(multipliers_of(result).constraints.size(), 0);
  result["solver"]["final_hessian_perturbation"] = nullptr;
  EXPECT_EQ(multipliers_of(result).constraints.size(), 0);
  result["solver"]["final_hessian_perturbation"] = 0.0;
  const Multipliers strict = multipliers_of(result);
  EXPECT_EQ(strict.constraints.size(), 270);
  EXPECT_EQ(strict.lower_bounds.size(), 219);
  result["solver"]["final_hessian_perturbation"] = 6.9e-4;
  const Multipliers saddle = multipliers_of(result);
  EXPECT_EQ(saddle.constraints.size(), 0);
  EXPECT_EQ(saddle.lower_bounds.size(), 0);
  EXPECT_EQ(saddle.upper_bounds.size(), 0);
}

TEST(LoadResultTest, AWarmStartWithHugeKnotIndicesIsRejected) {
  json result = SmallResult();
  const Problem problem = ParseProblem(result.at("problem"));
  CycleLayout layout;
  Multipliers multipliers;
  EXPECT_EQ(RejectedAt([&] { ResultInitialGuess(problem, result, &layout, &multipliers); }), "<accepted>");
  result["samples"][0]["pre_impact_knot"] = 1e300;
  EXPECT_EQ(RejectedAt([&] { ResultInitialGuess(problem, result, &layout, &multipliers); }),
            "/initial_guess/result/samples/0/pre_impact_knot");
  result = SmallResult();
  result["nominal"]["clearance_start_knot"] = -1e300;
  EXPECT_EQ(RejectedAt([&] { ResultInitialGuess(problem, result, &layout, &multipliers); }),
            "/initial_guess/result/nominal/clearance_start_knot");
}

}  // namespace
}  // namespace rlc

// Strict JSON input: the text parser (malformed text, duplicate keys) and the problem parser,
// whose every rejection names the offending field by its JSON pointer.

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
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

// ----- LoadResult: a result read back from a file or a request -----

// A real result (a 12-knot solve of the paper's example), kept with the fuzzing seeds.
json SmallResult() { return ParseJsonText(ReadFile("tests/fuzz/corpus/result/small_result.json")); }

TEST(LoadResultTest, AcceptsARealResult) {
  const LoadedResult loaded = LoadResult(SmallResult());
  EXPECT_EQ(loaded.tape.size(), 13);
  EXPECT_EQ(loaded.layout.samples.size(), SmallResult().at("samples").size());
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
  };
  for (const Rejection& c : cases) {
    json result = SmallResult();
    c.edit(result);
    SCOPED_TRACE(c.what);
    EXPECT_EQ(RejectedAt([&] { LoadResult(result); }), c.pointer);
  }
}

TEST(LoadResultTest, AWarmStartWithHugeKnotIndicesIsRejected) {
  json result = SmallResult();
  const Problem problem = ParseProblem(result.at("problem"));
  CycleLayout layout;
  Multipliers multipliers;
  EXPECT_EQ(RejectedAt([&] { ResultInitialGuess(problem, result, &layout, &multipliers); }), "<accepted>");
  result["samples"][0]["pre_impact_knot"] = 1e300;
  EXPECT_EQ(RejectedAt([&] { ResultInitialGuess(problem, result, &layout, &multipliers); }),
            "/initial_guess/result/samples/pre_impact_knot");
  result = SmallResult();
  result["nominal"]["clearance_start_knot"] = -1e300;
  EXPECT_EQ(RejectedAt([&] { ResultInitialGuess(problem, result, &layout, &multipliers); }),
            "/initial_guess/result/nominal/clearance_start_knot");
}

}  // namespace
}  // namespace rlc

// The HTTP API in process (rlc::Api::Handle, no sockets) over a real SQLite job store file in a
// temporary directory: every kind of bad input with its field-naming problem+json error and an
// unchanged database, the route table against the OpenAPI document, job life-cycle rules, list
// pagination, the model registry and the static files (no way out of the static directory).

#include <sqlite3.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/version.h"
#include "models/registry.h"
#include "server/api.h"
#include "server/sweep.h"
#include "solver/problem.h"
#include "solver/run.h"
#include "service_support.h"
#include "server/store/sqlite_job_store.h"

namespace rlc {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_support::ReadText;
using test_support::SmallProblem;
using test_support::WriteText;
using TempDir = test_support::TempDir;



// Every row of every table of the database file, as text, through a connection of its own: two
// dumps are equal exactly when nothing stored changed.
std::string DumpDatabase(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(db);
    ADD_FAILURE() << "cannot open " << path;
    return {};
  }
  sqlite3_busy_timeout(db, 5000);
  std::string out;
  const auto query = [&](const std::string& sql, const std::function<void(sqlite3_stmt*)>& row) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db);
      return;
    }
    int rc = 0;
    while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) row(stmt);
    if (rc != SQLITE_DONE) ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db);
    sqlite3_finalize(stmt);
  };
  std::vector<std::string> tables;
  query("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' ORDER BY name",
        [&](sqlite3_stmt* s) { tables.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 0))); });
  query("PRAGMA user_version", [&](sqlite3_stmt* s) { out += "user_version " + std::to_string(sqlite3_column_int(s, 0)) + "\n"; });
  for (const std::string& table : tables) {
    int rows = 0;
    out += "table " + table + "\n";
    query("SELECT * FROM \"" + table + "\" ORDER BY rowid", [&](sqlite3_stmt* s) {
      ++rows;
      for (int c = 0; c < sqlite3_column_count(s); ++c) {
        const unsigned char* text = sqlite3_column_text(s, c);
        out += text == nullptr ? std::string("NULL") : std::string(reinterpret_cast<const char*>(text));
        out += '\x1f';
      }
      out += '\n';
    });
    out += "rows " + std::to_string(rows) + "\n";
  }
  sqlite3_close(db);
  return out;
}

// The lines of `after` that are not in `before` and back, shortened: what changed, readably.
std::string DumpDifference(const std::string& before, const std::string& after) {
  const auto lines = [](const std::string& text) {
    std::multiset<std::string> out;
    std::stringstream in(text);
    for (std::string line; std::getline(in, line);) out.insert(line);
    return out;
  };
  const std::multiset<std::string> a = lines(before), b = lines(after);
  std::string out;
  for (const std::string& line : b) {
    if (!a.count(line)) out += "+ " + line.substr(0, 200) + "\n";
  }
  for (const std::string& line : a) {
    if (!b.count(line)) out += "- " + line.substr(0, 200) + "\n";
  }
  return out;
}

int CountRows(const std::string& path, const std::string& table) {
  const std::string dump = DumpDatabase(path);
  const std::string head = "table " + table + "\n";
  const std::size_t at = dump.find(head);
  if (at == std::string::npos) return -1;
  const std::size_t rows = dump.find("rows ", at + head.size() - 1);
  return std::stoi(dump.substr(rows + 5));
}

// Submits jobs of 100 kB, then 10 kB, ... 100 bytes through the store until not even the smallest
// fits (the store does not check what it stores). Returns how many were stored.
int FillUntilFull(JobStore& store) {
  int stored = 0;
  for (std::size_t size = 100000; size >= 100; size /= 10) {
    SubmitRequest padding;
    padding.model = "compass_gait";
    padding.request = {{"padding", std::string(size, 'a')}};
    try {
      for (int n = 0; n < 1000; ++n) {
        store.Submit(padding, 0);
        ++stored;
      }
    } catch (const StoreUnavailable&) {
    }
  }
  return stored;
}

HttpRequest Request(std::string method, std::string path, std::string body = "",
                    std::map<std::string, std::string> headers = {},
                    std::map<std::string, std::string> query = {}) {
  HttpRequest r;
  r.method = std::move(method);
  r.path = std::move(path);
  r.body = std::move(body);
  r.headers = std::move(headers);
  r.query = std::move(query);
  return r;
}

std::string HeaderOf(const HttpResponse& r, const std::string& name) {
  for (const auto& [k, v] : r.headers) {
    if (k == name) return v;
  }
  return {};
}

json BodyOf(const HttpResponse& r) {
  json body = json::parse(r.body, nullptr, false);
  EXPECT_FALSE(body.is_discarded()) << "not JSON: " << r.body;
  return body;
}

// An RFC 9457 problem with this status; returns its body.
json ExpectProblem(const HttpResponse& r, int status) {
  EXPECT_EQ(r.status, status) << r.body;
  EXPECT_EQ(r.content_type, "application/problem+json") << r.body;
  json body = BodyOf(r);
  if (!body.is_object()) return json::object();
  EXPECT_EQ(body.value("status", 0), status) << r.body;
  EXPECT_EQ(body.value("type", ""), "about:blank") << r.body;
  EXPECT_FALSE(body.value("title", "").empty()) << r.body;
  EXPECT_FALSE(body.value("detail", "").empty()) << r.body;
  return body;
}

std::string FirstPointer(const json& problem) {
  if (!problem.contains("errors") || !problem["errors"].is_array() || problem["errors"].empty()) {
    return "<no errors[]>";
  }
  return problem["errors"][0].value("pointer", "<no pointer>");
}

class ApiTest : public ::testing::Test {
 protected:
  ApiTest() : db_path_((dir_.path() / "jobs.db").string()), store_(db_path_) { MakeApi(ApiLimits{}); }

  void MakeApi(const ApiLimits& limits) {
    limits_ = limits;
    api_ = std::make_unique<Api>(store_, limits_, (dir_.path() / "static").string());
  }

  HttpResponse Handle(const HttpRequest& request) const { return api_->Handle(request); }

  HttpResponse PostSolve(const json& body, const std::string& key = "") const {
    std::map<std::string, std::string> headers;
    if (!key.empty()) headers["idempotency-key"] = key;
    return Handle(Request("POST", "/api/v1/solves", body.dump(), headers));
  }

  std::string SubmitSolve(const json& body = SmallProblem()) const {
    const HttpResponse r = PostSolve(body);
    EXPECT_EQ(r.status, 202) << r.body;
    return BodyOf(r).value("id", "");
  }

  // Runs the queued job `id` to success as a worker would, storing `result` (and `verdict`).
  void Succeed(const std::string& id, const json& result = {{"fake", "result"}}, const json& verdict = nullptr) {
    const std::optional<JobRecord> claimed = store_.Claim("test-worker", 60);
    ASSERT_TRUE(claimed.has_value());
    ASSERT_EQ(claimed->id, id) << "the oldest queued job should be " << id;
    ASSERT_TRUE(store_.Complete(id, "test-worker", result, 1.25, "solve_succeeded", verdict));
  }

  std::string SubmitSimulation(const std::string& solve_id) const {
    const HttpResponse r = Handle(Request("POST", "/api/v1/simulations",
                                          json{{"solve_id", solve_id}, {"walkers", 2}, {"steps", 3}}.dump()));
    EXPECT_EQ(r.status, 202) << r.body;
    return BodyOf(r).value("id", "");
  }

  std::string Dump() const { return DumpDatabase(db_path_); }

  // The database is as it was when `before` was dumped.
  void ExpectUnchanged(const std::string& before) const {
    const std::string after = Dump();
    EXPECT_TRUE(after == before) << "the database changed:\n" << DumpDifference(before, after);
  }

  TempDir dir_;
  std::string db_path_;
  SqliteJobStore store_;
  ApiLimits limits_;
  std::unique_ptr<Api> api_;
};

// ------------------------------------------------------------------------------------------------
// Bad input, table-driven.

struct BadInput {
  std::string name;
  std::string body;         // the request body as sent
  int status;
  std::string pointer;      // errors[0].pointer; "-" when the response need not name a field
  std::string mentions;     // a part of the detail ("" = any)
  std::map<std::string, std::string> headers = {};
};

// The small problem with `edit` applied, as text.
std::string Edited(const std::function<void(json&)>& edit) {
  json problem = SmallProblem();
  edit(problem);
  return problem.dump();
}

std::vector<BadInput> BadSolves(const ApiLimits& limits) {
  const auto set = [](const std::string& pointer, json value) {
    return Edited([=](json& p) { p[json::json_pointer(pointer)] = value; });
  };
  const auto erase = [](const std::string& parent, const std::string& key) {
    return Edited([=](json& p) { p[json::json_pointer(parent)].erase(key); });
  };
  return {
      // Not JSON at all: 400.
      {"malformed JSON", R"({"model": )", 400, "", "is not valid JSON"},
      {"not JSON", "hello", 400, "", "is not valid JSON"},
      {"trailing garbage", SmallProblem().dump() + " {}", 400, "", "is not valid JSON"},
      {"invalid UTF-8 in a string", "{\"model\": {\"name\": \"compass\xff\xfe\"}}", 400, "", "is not valid JSON"},
      {"invalid UTF-8 in a key", "{\"\xc3\x28\": 1}", 400, "", "is not valid JSON"},
      {"truncated", SmallProblem().dump().substr(0, 100), 400, "", "is not valid JSON"},
      // JSON, but not a problem: 422 naming the field.
      {"empty body", "", 422, "", "is empty"},
      {"duplicate key", R"({"model": {"name": "compass_gait"}, "model": {}})", 422, "", "duplicate key"},
      {"duplicate key deep inside", Edited([](json& p) { p["model"]["parameters"] = json::object(); }).insert(
           std::string("{").size(), R"("deep": {"a": {"k": 1, "k": 2}}, )"), 422, "", "duplicate key \"k\""},
      // Deep nesting: 4 MB of brackets would be 2 million levels, and copying or hashing such a
      // body would recurse once per level. Also inside an otherwise valid warm start.
      {"deep nesting", std::string(1000000, '[') + std::string(1000000, ']'), 422, "", "deeper than"},
      {"deep nesting in a warm start", [] {
         std::string text = Edited([](json& p) {
           p["initial_guess"] = {{"type", "result"}, {"result", {{"tape", 1}, {"problem", 1}}}};
         });
         const std::string at = "\"result\":{";
         return text.insert(text.find(at) + at.size(),
                            "\"junk\":" + std::string(100000, '[') + std::string(100000, ']') + ",");
       }(), 422, "", "deeper than"},
      {"array document", "[]", 422, "", "must be an object"},
      {"null document", "null", 422, "", "must be an object"},
      {"string document", "\"compass_gait\"", 422, "", "must be an object"},
      {"missing model", erase("", "model"), 422, "/model", "is required"},
      {"missing terrain", erase("", "terrain"), 422, "/terrain", "is required"},
      {"missing lqr", erase("", "lqr"), 422, "/lqr", "is required"},
      {"missing distribution", erase("/terrain", "distribution"), 422, "/terrain/distribution", "is required"},
      {"missing nominal", erase("/terrain", "nominal"), 422, "/terrain/nominal", "is required"},
      // Wrong types.
      {"model is a string", set("/model", "compass_gait"), 422, "/model", "must be an object"},
      {"model name is a number", set("/model/name", 5), 422, "/model/name", "must be a string"},
      {"knots is a string", set("/transcription/knots", "20"), 422, "/transcription/knots", "must be an integer"},
      {"knots is fractional", set("/transcription/knots", 20.5), 422, "/transcription/knots", "must be an integer"},
      {"knots is huge", set("/transcription/knots", 1e300), 422, "/transcription/knots", "must be an integer"},
      {"clearance is a string", set("/transcription/clearance", "yes"), 422, "/transcription/clearance", "true or false"},
      {"nominal is a boolean", set("/terrain/nominal", true), 422, "/terrain/nominal", "must be a number"},
      {"Q is a string", set("/lqr/Q", "diag"), 422, "/lqr/Q", "must be an array"},
      {"Q entry is a string", set("/lqr/Q/2", "x"), 422, "/lqr/Q/2", "must be a number"},
      {"tolerance is null", set("/solver/tolerance", nullptr), 422, "/solver/tolerance", "must be a number"},
      {"transcription is an array", set("/transcription", json::array()), 422, "/transcription", "must be an object"},
      {"samples is a number", set("/terrain/samples", 3), 422, "/terrain/samples", "must be an object"},
      {"ipopt option is an array", set("/solver/ipopt", json{{"mu_init", json::array({1})}}), 422, "/solver/ipopt/mu_init", ""},
      // Unknown fields, at several depths.
      {"unknown field at the root", set("/colour", "red"), 422, "/colour", ""},
      {"unknown field in model", set("/model/colour", "red"), 422, "/model/colour", ""},
      {"unknown model parameter", set("/model/parameters", json{{"knee", 1.0}}), 422, "/model/parameters/knee", ""},
      {"unknown field in terrain", set("/terrain/roughness", 1), 422, "/terrain/roughness", ""},
      {"unknown field in distribution", set("/terrain/distribution/skew", 1), 422, "/terrain/distribution/skew", ""},
      {"unknown field in samples", set("/terrain/samples/weights", json::array({1})), 422, "/terrain/samples/weights", ""},
      {"unknown field in lqr", set("/lqr/S", json::array({1})), 422, "/lqr/S", ""},
      {"unknown field in tracking", set("/tracking/gain", 2), 422, "/tracking/gain", ""},
      {"unknown field in transcription", set("/transcription/knot", 20), 422, "/transcription/knot", ""},
      {"unknown field in solver", set("/solver/threads", 4), 422, "/solver/threads", ""},
      {"unknown field in initial_guess", set("/initial_guess/seed", 1), 422, "/initial_guess/seed", ""},
      // Values out of range.
      {"unknown model", set("/model/name", "hexapod"), 422, "/model/name", "registered model"},
      {"negative hip mass", set("/model/parameters", json{{"mass_hip", -1.0}}), 422, "/model/parameters/mass_hip", "must be > 0"},
      {"centre of mass beyond the leg", set("/model/parameters", json{{"center_of_mass_leg", 1.5}}), 422,
       "/model/parameters/center_of_mass_leg", "length_leg"},
      {"input limits reversed", set("/model/input_limits", json::array({30, -30})), 422, "/model/input_limits", "lower < upper"},
      {"low not below high", set("/terrain/distribution/low", 9.0), 422, "/terrain/distribution/low", "must be < high"},
      {"distribution type unknown", set("/terrain/distribution/type", "lognormal"), 422, "/terrain/distribution/type", ""},
      {"nominal outside the distribution", set("/terrain/nominal", 1.0), 422, "/terrain/nominal", "range"},
      {"terrain beyond the model's range", Edited([](json& p) {
         p["terrain"]["distribution"]["high"] = 80.0;
       }), 422, "/terrain/distribution/high", "range"},
      {"unit unknown", set("/terrain/unit", "furlong"), 422, "/terrain/unit", "must be one of"},
      {"parameter not the model's", set("/terrain/parameter", "friction"), 422, "/terrain/parameter", "slope"},
      {"zero samples", set("/terrain/samples/count", 0), 422, "/terrain/samples/count", "must be an integer in"},
      {"sample rule unknown", set("/terrain/samples/rule", "random"), 422, "/terrain/samples/rule", ""},
      {"Q of the wrong length", set("/lqr/Q", json::array({1, 2})), 422, "/lqr/Q", "must have 4 entries"},
      {"negative Q", set("/lqr/Q/0", -1), 422, "/lqr/Q/0", "must be >= 0"},
      {"zero R", set("/lqr/R/0", 0), 422, "/lqr/R/0", "must be > 0"},
      {"tracking index unknown", set("/tracking/index", "space"), 422, "/tracking/index", "\"time\" or \"phase\""},
      {"objective unknown", set("/objective", "fastest"), 422, "/objective", "must be one of"},
      {"too few knots", set("/transcription/knots", 3), 422, "/transcription/knots", "must be an integer in [4,"},
      {"negative clearance margin", set("/transcription/clearance_margin", -0.1), 422, "/transcription/clearance_margin", ""},
      {"max duration below min", set("/transcription/max_duration", 1e-9), 422, "/transcription/max_duration", ""},
      {"zero iterations", set("/solver/max_iterations", 0), 422, "/solver/max_iterations", ""},
      {"zero tolerance", set("/solver/tolerance", 0), 422, "/solver/tolerance", "must be > 0"},
      {"negative cpu seconds", set("/solver/max_cpu_seconds", -1), 422, "/solver/max_cpu_seconds", "must be > 0"},
      {"reserved Ipopt option", set("/solver/ipopt", json{{"tol", 1e-3}}), 422, "/solver/ipopt/tol", "set by rlc"},
      // Ipopt options that name files would let a client write or read files on the server.
      {"Ipopt output file", set("/solver/ipopt", json{{"output_file", "/tmp/rlc-ipopt.log"}}), 422,
       "/solver/ipopt/output_file", "file"},
      {"Ipopt options file", set("/solver/ipopt", json{{"option_file_name", "/etc/passwd"}}), 422,
       "/solver/ipopt/option_file_name", "file"},
      {"initial guess type unknown", set("/initial_guess/type", "random"), 422, "/initial_guess/type", ""},
      {"warm start without a result", set("/initial_guess", json{{"type", "result"}}), 422, "/initial_guess/result", "is required"},
      {"warm start result is a number", set("/initial_guess", json{{"type", "result"}, {"result", 3}}), 422,
       "/initial_guess/result", "must be a result object"},
      {"warm start result is not a result", set("/initial_guess", json{{"type", "result"}, {"result", json::object()}}), 422,
       "/initial_guess/result", "warm start"},
      // The server's own limits, below the solver's.
      {"knots above the server limit", set("/transcription/knots", limits.max_knots + 1), 422, "/transcription/knots",
       "on this server"},
      {"knots above the solver limit", set("/transcription/knots", 401), 422, "/transcription/knots", "must be an integer in"},
      {"samples above the server limit", set("/terrain/samples/count", limits.max_samples + 1), 422, "/terrain/samples/count",
       "on this server"},
      {"samples above the solver limit", set("/terrain/samples/count", 26), 422, "/terrain/samples/count", "must be an integer in"},
      {"cpu seconds above the server limit", set("/solver/max_cpu_seconds", limits.max_cpu_seconds + 1), 422,
       "/solver/max_cpu_seconds", "on this server"},
      {"body too large", std::string(limits.max_body_bytes + 1, ' '), 413, "-", "exceeds"},
      {"idempotency key too long", SmallProblem().dump(), 400, "-", "Idempotency-Key",
       {{"idempotency-key", std::string(201, 'k')}}},
  };
}

TEST_F(ApiTest, EveryBadSolveIsRefusedNamingTheFieldAndChangesNothing) {
  // Something stored already, so that "unchanged" is not trivially an empty file.
  const std::string done = SubmitSolve();
  Succeed(done);
  store_.AppendLog(done, "solved\n");
  SubmitSolve();
  PostSolve(SmallProblem(), "key-1");
  const std::string before = Dump();
  ASSERT_EQ(CountRows(db_path_, "jobs"), 3);

  for (const BadInput& c : BadSolves(limits_)) {
    SCOPED_TRACE(c.name);
    const HttpResponse r = Handle(Request("POST", "/api/v1/solves", c.body, c.headers));
    const json problem = ExpectProblem(r, c.status);
    if (c.pointer != "-") {
      EXPECT_EQ(FirstPointer(problem), c.pointer) << r.body;
      EXPECT_EQ(problem["errors"][0].value("detail", ""), problem.value("detail", "")) << r.body;
    }
    if (!c.mentions.empty()) {
      EXPECT_NE(problem.value("detail", "").find(c.mentions), std::string::npos)
          << "detail should mention '" << c.mentions << "': " << r.body;
    }
    EXPECT_EQ(problem.value("instance", ""), "/api/v1/solves");
    EXPECT_TRUE(HeaderOf(r, "Location").empty());
    ExpectUnchanged(before);
  }
}

std::vector<BadInput> BadSimulations(const std::string& done, const std::string& queued,
                                     const std::string& simulation, const ApiLimits& limits) {
  const auto with = [&](json extra) {
    json body = {{"solve_id", done}, {"walkers", 2}, {"steps", 3}};
    for (auto& [k, v] : extra.items()) {
      if (v.is_null()) {
        body.erase(k);
      } else {
        body[k] = v;
      }
    }
    return body.dump();
  };
  return {
      {"malformed JSON", R"({"solve_id": )", 400, "", "is not valid JSON"},
      {"empty body", "", 422, "", "is empty"},
      {"array document", "[1]", 422, "", "must be an object"},
      {"missing solve_id", with({{"solve_id", nullptr}}), 422, "/solve_id", "is required"},
      {"solve_id is a number", with({{"solve_id", 7}}), 422, "/solve_id", "must be a string"},
      {"unknown field", with({{"speed", 2}}), 422, "/speed", ""},
      {"walkers is a string", with({{"walkers", "many"}}), 422, "/walkers", "must be an integer"},
      {"walkers is fractional", with({{"walkers", 2.5}}), 422, "/walkers", "must be an integer"},
      {"zero walkers", with({{"walkers", 0}}), 422, "/walkers", ""},
      {"walkers above the limit", with({{"walkers", limits.max_walkers + 1}}), 422, "/walkers", ""},
      {"zero steps", with({{"steps", 0}}), 422, "/steps", ""},
      {"walkers x steps above the limit",
       with({{"walkers", limits.max_walkers}, {"steps", limits.max_simulated_steps / limits.max_walkers + 1}}), 422, "/steps",
       "walkers x steps"},
      {"negative seed", with({{"seed", -1}}), 422, "/seed", ""},
      {"seed is a string", with({{"seed", "x"}}), 422, "/seed", "must be an integer"},
      {"index unknown", with({{"index", "space"}}), 422, "/index", ""},
      {"terrain is a number", with({{"terrain", 5}}), 422, "/terrain", "must be an object"},
      {"terrain low not below high", with({{"terrain", {{"low", 8}, {"high", 2}}}}), 422, "/terrain/low", "must be < high"},
      {"terrain without high", with({{"terrain", {{"low", 2}}}}), 422, "/terrain/high", "is required"},
      {"unknown field in terrain", with({{"terrain", {{"low", 2}, {"high", 8}, {"mean", 5}}}}), 422, "/terrain/mean", ""},
      {"terrain beyond the model's range", with({{"terrain", {{"low", -80}, {"high", 80}}}}), 422, "/terrain", "range"},
      {"record walkers above 20", with({{"record", {{"walkers", 21}}}}), 422, "/record/walkers", ""},
      {"record steps above 200", with({{"record", {{"steps", 201}}}}), 422, "/record/steps", ""},
      {"unknown field in record", with({{"record", {{"every", 2}}}}), 422, "/record/every", ""},
      {"unknown solve", with({{"solve_id", "0123456789abcdef"}}), 404, "/solve_id", "no solve"},
      {"solve_id names a simulation", with({{"solve_id", simulation}}), 404, "/solve_id", "no solve"},
      {"solve not finished", with({{"solve_id", queued}}), 409, "/solve_id", "queued"},
      {"body too large", std::string(limits.max_body_bytes + 1, ' '), 413, "-", "exceeds"},
  };
}

TEST_F(ApiTest, EveryBadSimulationIsRefusedNamingTheFieldAndChangesNothing) {
  const std::string done = SubmitSolve();
  Succeed(done);
  const std::string simulation = SubmitSimulation(done);
  const std::string queued = SubmitSolve();
  const std::string before = Dump();
  ASSERT_EQ(CountRows(db_path_, "jobs"), 3);

  for (const BadInput& c : BadSimulations(done, queued, simulation, limits_)) {
    SCOPED_TRACE(c.name);
    const HttpResponse r = Handle(Request("POST", "/api/v1/simulations", c.body, c.headers));
    const json problem = ExpectProblem(r, c.status);
    if (c.pointer != "-") {
      EXPECT_EQ(FirstPointer(problem), c.pointer) << r.body;
    }
    if (!c.mentions.empty()) {
      EXPECT_NE(problem.value("detail", "").find(c.mentions), std::string::npos)
          << "detail should mention '" << c.mentions << "': " << r.body;
    }
    ExpectUnchanged(before);
  }
}

TEST_F(ApiTest, AFullQueueAnswers429WithRetryAfterAndChangesNothing) {
  ApiLimits limits;
  limits.max_queued = 2;
  MakeApi(limits);
  SubmitSolve();
  SubmitSolve();
  const std::string before = Dump();
  const HttpResponse r = PostSolve(SmallProblem());
  ExpectProblem(r, 429);
  EXPECT_FALSE(HeaderOf(r, "Retry-After").empty());
  EXPECT_GT(std::stoi(HeaderOf(r, "Retry-After")), 0);
  ExpectUnchanged(before);
  // A simulation is a job too and waits in the same queue.
  const HttpResponse s = Handle(Request("POST", "/api/v1/simulations", R"({"solve_id": "0123456789abcdef"})"));
  ExpectProblem(s, 404);  // validated first: the solve does not exist
  ExpectUnchanged(before);
}

TEST_F(ApiTest, IdempotencyKeyReturnsTheSameJobAndRefusesAnotherBody) {
  const json problem = SmallProblem();
  const HttpResponse first = PostSolve(problem, "submit-42");
  ASSERT_EQ(first.status, 202) << first.body;
  const std::string id = BodyOf(first).at("id");
  EXPECT_EQ(HeaderOf(first, "Location"), "/api/v1/solves/" + id);
  const std::string after_first = Dump();

  // The same key and body (also formatted differently, keys in another order): the same job, 200.
  const HttpResponse again = PostSolve(problem, "submit-42");
  EXPECT_EQ(again.status, 200) << again.body;
  EXPECT_EQ(BodyOf(again).at("id"), id);
  EXPECT_EQ(HeaderOf(again, "Location"), "/api/v1/solves/" + id);
  const HttpResponse reformatted =
      Handle(Request("POST", "/api/v1/solves", problem.dump(4), {{"idempotency-key", "submit-42"}}));
  EXPECT_EQ(reformatted.status, 200) << reformatted.body;
  EXPECT_EQ(BodyOf(reformatted).at("id"), id);
  ExpectUnchanged(after_first);

  // The same key with another body: 409, nothing stored.
  json other = problem;
  other["transcription"]["knots"] = 22;
  const HttpResponse conflict = PostSolve(other, "submit-42");
  const json body = ExpectProblem(conflict, 409);
  EXPECT_NE(body.value("detail", "").find("submit-42"), std::string::npos) << conflict.body;
  ExpectUnchanged(after_first);

  // A key used for a solve cannot name a simulation.
  Succeed(id);
  const std::string after_success = Dump();
  const HttpResponse simulation = Handle(Request("POST", "/api/v1/simulations", json{{"solve_id", id}}.dump(),
                                                 {{"idempotency-key", "submit-42"}}));
  ExpectProblem(simulation, 409);
  ExpectUnchanged(after_success);

  // Another key makes another job; no key always makes a new one.
  EXPECT_EQ(PostSolve(problem, "submit-43").status, 202);
  EXPECT_EQ(PostSolve(problem).status, 202);
  EXPECT_EQ(PostSolve(problem).status, 202);
  EXPECT_EQ(CountRows(db_path_, "jobs"), 4);
}

TEST_F(ApiTest, SubmitAnswers202WithLocationAndTheQueuedJob) {
  const json problem = SmallProblem();
  const HttpResponse r = PostSolve(problem);
  ASSERT_EQ(r.status, 202) << r.body;
  EXPECT_EQ(r.content_type, "application/json");
  const json job = BodyOf(r);
  const std::string id = job.at("id");
  EXPECT_EQ(id.size(), 16u);
  EXPECT_EQ(HeaderOf(r, "Location"), "/api/v1/solves/" + id);
  EXPECT_EQ(job.at("state"), "queued");
  EXPECT_EQ(job.at("kind"), "solve");
  EXPECT_EQ(job.at("model"), "compass_gait");
  EXPECT_EQ(job.at("attempts"), 0);
  EXPECT_EQ(job.at("max_attempts"), limits_.max_attempts);
  EXPECT_TRUE(job.at("started_at").is_null());
  EXPECT_TRUE(job.at("progress").is_null());
  EXPECT_EQ(job.at("links").at("self"), "/api/v1/solves/" + id);
  EXPECT_EQ(job.at("links").at("result"), "/api/v1/solves/" + id + "/result");
  EXPECT_EQ(job.at("links").at("phase"), "/api/v1/solves/" + id + "/phase");
  // Stored whole, as submitted.
  EXPECT_EQ(store_.Get(id)->request, problem);

  const HttpResponse status = Handle(Request("GET", "/api/v1/solves/" + id));
  ASSERT_EQ(status.status, 200);
  EXPECT_EQ(BodyOf(status), job);
}

TEST_F(ApiTest, StatusCarriesLiveProgressAndTheProgressRouteEveryIteration) {
  const std::string id = SubmitSolve();
  ASSERT_TRUE(store_.Claim("w", 60).has_value());
  ASSERT_TRUE(store_.AppendProgress(id, "w", {1, 5.0, 0.5, 0.1}));
  ASSERT_TRUE(store_.AppendProgress(id, "w", {2, 4.0, 0.25, 0.2}));
  store_.AppendLog(id, "iter 1\n");
  store_.AppendLog(id, "iter 2\n");
  const json status = BodyOf(Handle(Request("GET", "/api/v1/solves/" + id)));
  EXPECT_EQ(status.at("state"), "running");
  EXPECT_EQ(status.at("attempts"), 1);
  EXPECT_TRUE(status.at("started_at").is_number());
  EXPECT_EQ(status.at("progress"),
            (json{{"iteration", 2}, {"objective", 4.0}, {"constraint_violation", 0.25}, {"elapsed_seconds", 0.2}}));
  const json progress = BodyOf(Handle(Request("GET", "/api/v1/solves/" + id + "/progress")));
  ASSERT_EQ(progress.at("iterations").size(), 2u);
  EXPECT_EQ(progress.at("iterations")[0].at("iteration"), 1);
  EXPECT_EQ(progress.at("iterations")[1].at("objective"), 4.0);
  const HttpResponse log = Handle(Request("GET", "/api/v1/solves/" + id + "/log"));
  EXPECT_EQ(log.status, 200);
  EXPECT_EQ(log.content_type.rfind("text/plain", 0), 0u);
  EXPECT_EQ(log.body, "iter 1\niter 2\n");
  // Not finished: no result, no phase data.
  ExpectProblem(Handle(Request("GET", "/api/v1/solves/" + id + "/result")), 409);
  ExpectProblem(Handle(Request("GET", "/api/v1/solves/" + id + "/phase")), 409);
}

// ------------------------------------------------------------------------------------------------
// Routes.

TEST_F(ApiTest, UnknownRouteAndUnknownIdAreDifferent404s) {
  for (const char* path : {"/api/v1/nothing", "/api/v1/solves/abc/def/ghi", "/api/v2/solves", "/api/v1/solves/abc/results",
                                  "/api/v1/"}) {
    SCOPED_TRACE(path);
    const json problem = ExpectProblem(Handle(Request("GET", path)), 404);
    EXPECT_EQ(problem.value("title", ""), "No such route");
  }
  for (const char* path : {"/api/v1/solves/0123456789abcdef", "/api/v1/solves/0123456789abcdef/result",
                                  "/api/v1/solves/0123456789abcdef/phase", "/api/v1/solves/0123456789abcdef/log",
                                  "/api/v1/solves/0123456789abcdef/progress", "/api/v1/simulations/0123456789abcdef",
                                  "/api/v1/simulations/0123456789abcdef/result"}) {
    SCOPED_TRACE(path);
    const json problem = ExpectProblem(Handle(Request("GET", path)), 404);
    EXPECT_EQ(problem.value("title", ""), "Not found");
    EXPECT_NE(problem.value("detail", "").find("0123456789abcdef"), std::string::npos);
  }
  // A solve's id under the simulations routes (and back) is unknown there.
  const std::string solve = SubmitSolve();
  Succeed(solve);
  const std::string simulation = SubmitSimulation(solve);
  EXPECT_EQ(Handle(Request("GET", "/api/v1/simulations/" + solve)).status, 404);
  EXPECT_EQ(Handle(Request("GET", "/api/v1/solves/" + simulation)).status, 404);
  EXPECT_EQ(Handle(Request("GET", "/api/v1/simulations/" + simulation)).status, 200);
}

// Paths are bytes from the network; a problem that echoes one is still valid JSON.
TEST_F(ApiTest, PathsThatAreNotUtf8GetTheirProblemToo) {
  const std::string id = SubmitSolve();
  const std::string before = Dump();
  for (const std::string& path : {std::string("/\xff\xfe.html"), std::string("/api/v1/solves/\xff"),
                                  std::string("/api/v1/\xc3\x28"), "/api/v1/solves/" + id + "\xff"}) {
    SCOPED_TRACE(json(path).dump(-1, ' ', false, json::error_handler_t::replace));
    const HttpResponse r = Handle(Request("GET", path));
    ExpectProblem(r, 404);
  }
  const HttpResponse r = Handle(Request("POST", "/api/v1/solves/\xff/cancel"));
  ExpectProblem(r, 404);
  ExpectUnchanged(before);
}

TEST_F(ApiTest, WrongMethodIs405WithAllow) {
  const std::string id = SubmitSolve();
  const std::string before = Dump();
  const std::vector<std::tuple<std::string, std::string, std::set<std::string>>> cases = {
      {"PUT", "/api/v1/solves", {"GET", "POST"}},
      {"DELETE", "/api/v1/solves", {"GET", "POST"}},
      {"PATCH", "/api/v1/solves/" + id, {"GET", "DELETE"}},
      {"POST", "/api/v1/solves/" + id, {"GET", "DELETE"}},
      {"GET", "/api/v1/solves/" + id + "/cancel", {"POST"}},
      {"DELETE", "/api/v1/solves/" + id + "/result", {"GET"}},
      {"POST", "/api/v1/models", {"GET"}},
      {"DELETE", "/healthz", {"GET"}},
      {"PUT", "/api/v1/simulations", {"GET", "POST"}},
      {"POST", "/index.html", {"GET"}},  // static files are read-only
  };
  for (const auto& [method, path, allowed] : cases) {
    SCOPED_TRACE(method + " " + path);
    const HttpResponse r = Handle(Request(method, path, "{}"));
    const json problem = ExpectProblem(r, 405);
    EXPECT_FALSE(problem.contains("errors")) << "no field is at fault: " << r.body;
    std::set<std::string> allow;
    std::stringstream list(HeaderOf(r, "Allow"));
    for (std::string m; std::getline(list, m, ',');) allow.insert(m.substr(m.find_first_not_of(' ')));
    EXPECT_EQ(allow, allowed) << "Allow: " << HeaderOf(r, "Allow");
  }
  ExpectUnchanged(before);
}

TEST_F(ApiTest, HeadIsAnsweredLikeGet) {
  WriteText(dir_.path() / "static" / "index.html", "<!doctype html><title>rlc</title>\n");
  const std::string id = SubmitSolve();
  for (const std::string& path : {std::string("/healthz"), std::string("/readyz"), std::string("/api/v1/models"),
                                  "/api/v1/solves/" + id, std::string("/")}) {
    SCOPED_TRACE(path);
    const HttpResponse get = Handle(Request("GET", path));
    const HttpResponse head = Handle(Request("HEAD", path));
    EXPECT_EQ(get.status, 200) << get.body;
    EXPECT_EQ(head.status, get.status) << head.body;
    EXPECT_EQ(head.content_type, get.content_type);
  }
}

TEST_F(ApiTest, CancelRules) {
  const std::string running = SubmitSolve();
  const std::string done = SubmitSolve();
  ASSERT_EQ(store_.Claim("w", 60)->id, running);
  ASSERT_EQ(store_.Claim("w", 60)->id, done);
  ASSERT_TRUE(store_.Complete(done, "w", json{{"fake", 1}}, 1.0, "solve_succeeded", nullptr));
  const std::string waiting = SubmitSolve();

  // Queued: cancelled at once.
  HttpResponse r = Handle(Request("POST", "/api/v1/solves/" + waiting + "/cancel"));
  EXPECT_EQ(r.status, 202) << r.body;
  EXPECT_EQ(BodyOf(r).at("state"), "cancelled");
  EXPECT_EQ(BodyOf(r).at("error"), "cancelled before it started");

  // Running: the request is recorded for the worker; asking again is fine.
  r = Handle(Request("POST", "/api/v1/solves/" + running + "/cancel"));
  EXPECT_EQ(r.status, 202) << r.body;
  EXPECT_EQ(BodyOf(r).at("state"), "running");
  EXPECT_EQ(BodyOf(r).at("cancel_requested"), true);
  EXPECT_EQ(Handle(Request("POST", "/api/v1/solves/" + running + "/cancel")).status, 202);

  // Finished (succeeded or cancelled): 409, nothing changes.
  const std::string before = Dump();
  for (const std::string& id : {done, waiting}) {
    SCOPED_TRACE(id);
    const json problem = ExpectProblem(Handle(Request("POST", "/api/v1/solves/" + id + "/cancel")), 409);
    EXPECT_NE(problem.value("detail", "").find(id), std::string::npos);
  }
  ExpectProblem(Handle(Request("POST", "/api/v1/solves/0123456789abcdef/cancel")), 404);
  ExpectUnchanged(before);
  // The worker sees the request and records the cancellation.
  ASSERT_TRUE(store_.MarkCancelled(running, "w"));
  EXPECT_EQ(BodyOf(Handle(Request("GET", "/api/v1/solves/" + running))).at("state"), "cancelled");
  ExpectProblem(Handle(Request("POST", "/api/v1/solves/" + running + "/cancel")), 409);
}

TEST_F(ApiTest, DeleteRules) {
  const std::string done = SubmitSolve();
  const std::string running = SubmitSolve();
  const std::string queued = SubmitSolve();
  Succeed(done);
  store_.AppendLog(done, "solved\n");
  ASSERT_EQ(store_.Claim("w", 60)->id, running);

  // Running: refused, nothing changes.
  const std::string before = Dump();
  const json problem = ExpectProblem(Handle(Request("DELETE", "/api/v1/solves/" + running)), 409);
  EXPECT_NE(problem.value("detail", "").find("cancel it first"), std::string::npos);
  ExpectProblem(Handle(Request("DELETE", "/api/v1/solves/0123456789abcdef")), 404);
  ExpectProblem(Handle(Request("DELETE", "/api/v1/simulations/" + done)), 404);  // not a simulation
  ExpectUnchanged(before);

  // Queued and finished: gone with their log and result.
  for (const std::string& id : {queued, done}) {
    SCOPED_TRACE(id);
    const HttpResponse r = Handle(Request("DELETE", "/api/v1/solves/" + id));
    EXPECT_EQ(r.status, 204) << r.body;
    EXPECT_TRUE(r.body.empty());
    EXPECT_EQ(Handle(Request("GET", "/api/v1/solves/" + id)).status, 404);
    EXPECT_EQ(Handle(Request("DELETE", "/api/v1/solves/" + id)).status, 404);
  }
  EXPECT_EQ(CountRows(db_path_, "jobs"), 1);
  EXPECT_EQ(CountRows(db_path_, "results"), 0);
  EXPECT_EQ(CountRows(db_path_, "logs"), 0);
}

TEST_F(ApiTest, ResultOfASucceededSolveIsTheStoredDocument) {
  const std::string id = SubmitSolve();
  const json result = {{"objective_value", 0.5}, {"tape", {{"t", {0.0, 0.1}}}}};
  Succeed(id, result);
  const HttpResponse r = Handle(Request("GET", "/api/v1/solves/" + id + "/result"));
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(BodyOf(r), result);
  const json status = BodyOf(Handle(Request("GET", "/api/v1/solves/" + id)));
  EXPECT_EQ(status.at("state"), "succeeded");
  EXPECT_EQ(status.at("objective_value"), 1.25);
  EXPECT_EQ(status.at("solver_status"), "solve_succeeded");
  EXPECT_TRUE(status.at("finished_at").is_number());

  // A failed job has no result; its error says why.
  const std::string failed = SubmitSolve();
  ASSERT_EQ(store_.Claim("w", 60)->id, failed);
  ASSERT_TRUE(store_.Fail(failed, "w", "the solve failed: Ipopt status infeasible"));
  const json problem = ExpectProblem(Handle(Request("GET", "/api/v1/solves/" + failed + "/result")), 409);
  EXPECT_NE(problem.value("detail", "").find("infeasible"), std::string::npos);
}

// An unverified solve (Ipopt converged, a check of the solution failed) is a succeeded job whose
// verdict says so: its result is kept, downloadable and can be walked.
TEST_F(ApiTest, AnUnverifiedSolveSucceedsWithItsVerdictAndKeepsItsResult) {
  const std::string unverified = SubmitSolve(), solved = SubmitSolve(), queued = SubmitSolve();
  const json verdict = {{"status", "unverified"},
                        {"failed_checks", {"clearance_at_activation"}},
                        {"explanation", "the solve is unverified: Ipopt converged (solve_succeeded), but where its guard "
                                        "becomes active ... its guard there is -0.0399 (tolerance -0.0001)"}};
  const json result = {{"status", "unverified"}, {"objective_value", 0.0417}};
  Succeed(unverified, result, verdict);
  const json good = {{"status", "solved"}, {"failed_checks", json::array()}, {"explanation", nullptr}};
  Succeed(solved, {{"status", "solved"}}, good);

  const json status = BodyOf(Handle(Request("GET", "/api/v1/solves/" + unverified)));
  EXPECT_EQ(status.at("state"), "succeeded");
  EXPECT_EQ(status.at("verdict"), verdict);
  EXPECT_TRUE(status.at("error").is_null());
  const HttpResponse r = Handle(Request("GET", "/api/v1/solves/" + unverified + "/result"));
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(BodyOf(r), result);
  EXPECT_EQ(BodyOf(Handle(Request("GET", "/api/v1/solves/" + solved))).at("verdict"), good);
  EXPECT_TRUE(BodyOf(Handle(Request("GET", "/api/v1/solves/" + queued))).at("verdict").is_null());
  // The list says it as well.
  const json list = BodyOf(Handle(Request("GET", "/api/v1/solves")));
  std::map<std::string, json> verdicts;
  for (const json& item : list.at("items")) verdicts[item.at("id")] = item.at("verdict");
  EXPECT_EQ(verdicts.at(unverified), verdict);
  EXPECT_EQ(verdicts.at(solved), good);
  EXPECT_TRUE(verdicts.at(queued).is_null());
  // It can be walked like a solved one.
  EXPECT_FALSE(SubmitSimulation(unverified).empty());
}

// The phase data of a described robot's solve (examples/compass_gait_links.json, small: the
// compass gait as two links) say the robot's own state and input names and units, its drawing,
// and every input's control, so the viewer's figures need no table of models.
TEST_F(ApiTest, PhaseDataCarryTheModelsNamesUnitsDrawingAndEveryInput) {
  json problem = json::parse(ReadText(std::string(RLC_SOURCE_DIR) + "/examples/compass_gait_links.json"));
  problem["transcription"]["knots"] = 20;
  problem["terrain"]["samples"]["count"] = 3;
  const SolveOutcome solved = RunSolve(problem);
  ASSERT_TRUE(solved.success) << solved.message;
  const std::string id = SubmitSolve(problem);
  Succeed(id, solved.result);
  const HttpResponse r = Handle(Request("GET", "/api/v1/solves/" + id + "/phase"));
  ASSERT_EQ(r.status, 200) << r.body;
  const json phase = BodyOf(r);
  EXPECT_EQ(phase.at("model"), "planar_robot");
  EXPECT_EQ(phase.at("state_names"), (json{"stance", "swing", "stancedot", "swingdot"}));
  EXPECT_EQ(phase.at("state_units"), (json{"rad", "rad", "rad/s", "rad/s"}));
  EXPECT_EQ(phase.at("input_names"), (json{"hip_torque"}));
  EXPECT_EQ(phase.at("input_units"), (json{"N m"}));
  const json drawing = MakeModel(problem.at("model"), "/model")->DrawingJson();
  EXPECT_EQ(phase.at("drawing"), drawing);
  EXPECT_EQ(drawing.at("type"), "links");
  EXPECT_EQ(drawing.at("links").size(), 2u);
  EXPECT_EQ(phase.at("viewer").at("words").at("impact"), "impact");  // a walker's words
  EXPECT_EQ(phase.at("viewer").at("phase").at("view"), "coordinates");

  const json& tape = solved.result.at("tape");
  const json& control = phase.at("control");
  EXPECT_EQ(control.at("t"), tape.at("t"));
  ASSERT_EQ(control.at("inputs").size(), 1u);
  const json& input = control.at("inputs")[0];
  EXPECT_EQ(input.at("name"), "hip_torque");
  EXPECT_EQ(input.at("unit"), "N m");
  EXPECT_EQ(input.at("limits"), (json{-30.0, 30.0}));  // the example's actuator's
  ASSERT_EQ(input.at("values").size(), tape.at("u").size());
  for (std::size_t k = 0; k < tape.at("u").size(); ++k) {
    EXPECT_EQ(input.at("values")[k], tape.at("u")[k][0]) << "knot " << k;
    EXPECT_EQ(control.at("u")[k], tape.at("u")[k][0]) << "knot " << k;
  }
  // One pair per coordinate, named by it, against its rate.
  ASSERT_EQ(phase.at("pairs").size(), 2u);
  EXPECT_EQ(phase.at("pairs")[1].at("x_label"), "swing");
  EXPECT_EQ(phase.at("pairs")[1].at("y_label"), "swingdot");

  // A built-in model's say the same as the registry.
  const std::string compass = SubmitSolve();
  const SolveOutcome paper = RunSolve(SmallProblem());
  ASSERT_TRUE(paper.success) << paper.message;
  Succeed(compass, paper.result);
  const json compass_phase = BodyOf(Handle(Request("GET", "/api/v1/solves/" + compass + "/phase")));
  const json models = BodyOf(Handle(Request("GET", "/api/v1/models"))).at("models");
  const auto entry = std::find_if(models.begin(), models.end(), [](const json& m) { return m.at("name") == "compass_gait"; });
  ASSERT_NE(entry, models.end());
  for (const char* key : {"state_names", "state_units", "input_names", "input_units", "drawing", "viewer"}) {
    EXPECT_EQ(compass_phase.at(key), entry->at(key)) << key;
  }
}

TEST_F(ApiTest, ListPagesWithACursorAndFilters) {
  std::vector<std::string> ids;  // oldest first
  for (int i = 0; i < 7; ++i) ids.push_back(SubmitSolve());
  Succeed(ids[0]);
  Succeed(ids[1]);
  const std::string simulation = SubmitSimulation(ids[0]);

  // Newest first, in pages of 3, each job once, simulations not among them.
  std::vector<std::string> listed;
  std::string cursor;
  int pages = 0;
  do {
    std::map<std::string, std::string> query = {{"limit", "3"}};
    if (!cursor.empty()) query["cursor"] = cursor;
    const HttpResponse r = Handle(Request("GET", "/api/v1/solves", "", {}, query));
    ASSERT_EQ(r.status, 200) << r.body;
    const json page = BodyOf(r);
    EXPECT_LE(page.at("items").size(), 3u);
    for (const json& job : page.at("items")) {
      EXPECT_EQ(job.at("kind"), "solve");
      listed.push_back(job.at("id"));
    }
    cursor = page.at("next_cursor").is_null() ? "" : page.at("next_cursor").get<std::string>();
    ++pages;
  } while (!cursor.empty() && pages < 10);
  EXPECT_EQ(pages, 3);
  EXPECT_EQ(listed, std::vector<std::string>(ids.rbegin(), ids.rend()));

  const auto list = [&](const std::string& path, std::map<std::string, std::string> query) {
    const HttpResponse r = Handle(Request("GET", path, "", {}, std::move(query)));
    EXPECT_EQ(r.status, 200) << r.body;
    std::vector<std::string> out;
    const json body = BodyOf(r);
    for (const json& job : body.at("items")) out.push_back(job.at("id"));
    return out;
  };
  EXPECT_EQ(list("/api/v1/solves", {{"state", "succeeded"}}), (std::vector<std::string>{ids[1], ids[0]}));
  EXPECT_EQ(list("/api/v1/solves", {{"state", "queued"}}).size(), 5u);
  EXPECT_EQ(list("/api/v1/solves", {{"state", "running"}}).size(), 0u);
  EXPECT_EQ(list("/api/v1/solves", {{"model", "compass_gait"}}).size(), 7u);
  EXPECT_EQ(list("/api/v1/solves", {{"model", "rimless_wheel"}}).size(), 0u);
  EXPECT_EQ(list("/api/v1/solves", {{"model", "compass_gait"}, {"state", "succeeded"}, {"limit", "1"}}),
            (std::vector<std::string>{ids[1]}));
  EXPECT_EQ(list("/api/v1/simulations", {}), (std::vector<std::string>{simulation}));
  EXPECT_EQ(list("/api/v1/simulations", {{"solve_id", ids[0]}}), (std::vector<std::string>{simulation}));
  EXPECT_TRUE(list("/api/v1/simulations", {{"solve_id", ids[1]}}).empty());

  // Bad query parameters: 400 naming the parameter.
  const std::string before = Dump();
  for (const auto& [name, value] : std::vector<std::pair<std::string, std::string>>{
           {"limit", "0"}, {"limit", "1001"}, {"limit", "abc"}, {"limit", "3x"}, {"limit", ""},
           {"state", "done"}, {"page", "2"}, {"solve_id", "x"}}) {
    SCOPED_TRACE(name + "=" + value);
    const json problem = ExpectProblem(Handle(Request("GET", "/api/v1/solves", "", {}, {{name, value}})), 400);
    EXPECT_EQ(FirstPointer(problem), "?" + name);
  }
  for (const char* bad : {"x", "zzzzzzzzzzzzzzzzabc", "0000000000000000", "'; DROP TABLE jobs; --"}) {
    SCOPED_TRACE(bad);
    ExpectProblem(Handle(Request("GET", "/api/v1/solves", "", {}, {{"cursor", bad}})), 400);
  }
  ExpectUnchanged(before);
}

// The solve_id filter of the simulations list holds with any page size: a page of one never comes
// back empty while matching simulations remain.
TEST_F(ApiTest, SimulationListFilteredBySolvePagesOverMatchesOnly) {
  const std::string a = SubmitSolve();
  const std::string b = SubmitSolve();
  Succeed(a);
  Succeed(b);
  const std::string a1 = SubmitSimulation(a);
  const std::string b1 = SubmitSimulation(b);
  const std::string a2 = SubmitSimulation(a);
  const std::string b2 = SubmitSimulation(b);
  const std::string b3 = SubmitSimulation(b);
  std::vector<std::string> listed;
  std::string cursor;
  for (int page = 0; page < 10; ++page) {
    std::map<std::string, std::string> query = {{"solve_id", a}, {"limit", "1"}};
    if (!cursor.empty()) query["cursor"] = cursor;
    const json body = BodyOf(Handle(Request("GET", "/api/v1/simulations", "", {}, query)));
    ASSERT_TRUE(body.contains("items")) << body;
    EXPECT_EQ(body.at("items").size(), 1u) << "page " << page << ": " << body.dump();
    for (const json& job : body.at("items")) listed.push_back(job.at("id"));
    if (body.at("next_cursor").is_null()) break;
    cursor = body.at("next_cursor");
  }
  EXPECT_EQ(listed, (std::vector<std::string>{a2, a1}));
  (void)b1;
  (void)b2;
  (void)b3;
}

TEST_F(ApiTest, ModelsListCompassGaitWithDefaultsAndBounds) {
  const HttpResponse r = Handle(Request("GET", "/api/v1/models"));
  ASSERT_EQ(r.status, 200) << r.body;
  const json models = BodyOf(r).at("models");
  ASSERT_TRUE(models.is_array());
  const json* compass = nullptr;
  for (const json& m : models) {
    if (m.at("name") == "compass_gait") compass = &m;
  }
  ASSERT_NE(compass, nullptr) << r.body;
  std::map<std::string, double> defaults;
  for (const json& p : compass->at("parameters")) {
    SCOPED_TRACE(p.dump());
    const double value = p.at("default"), lo = p.at("exclusive_minimum"), hi = p.at("exclusive_maximum");
    EXPECT_LT(lo, value);
    EXPECT_LT(value, hi);
    EXPECT_FALSE(p.at("unit").get<std::string>().empty());
    EXPECT_FALSE(p.at("description").get<std::string>().empty());
    defaults[p.at("name")] = value;
  }
  EXPECT_EQ(defaults, (std::map<std::string, double>{{"mass_hip", 10.0}, {"mass_leg", 5.0}, {"length_leg", 1.0},
                                                      {"center_of_mass_leg", 0.5}, {"gravity", 9.81}}));
  EXPECT_EQ(compass->at("state_names"), (json{"stance", "swing", "stancedot", "swingdot"}));
  EXPECT_EQ(compass->at("input_names"), (json{"hip_torque"}));
  EXPECT_EQ(compass->at("input_limits").size(), 2u);
  EXPECT_LT(compass->at("input_limits")[0].get<double>(), compass->at("input_limits")[1].get<double>());
  const json& terrain = compass->at("terrain");
  EXPECT_EQ(terrain.at("parameter"), "slope");
  EXPECT_LT(terrain.at("minimum").get<double>(), terrain.at("maximum").get<double>());
  EXPECT_NE(std::find(terrain.at("units").begin(), terrain.at("units").end(), "deg"), terrain.at("units").end());
}

json ExampleModel(const std::string& file) {
  return json::parse(ReadText(std::string(RLC_SOURCE_DIR) + "/examples/" + file)).at("model");
}

// POST /api/v1/models/describe says what a problem's model is before any solve: a described
// robot's coordinates, actuators, units, limits, terrain and drawing; a built-in model's the
// same as the registry's entry.
TEST_F(ApiTest, DescribeSaysWhatAModelIsBeforeASolve) {
  const auto describe = [&](const json& model) {
    return Handle(Request("POST", "/api/v1/models/describe", json{{"model", model}}.dump()));
  };
  const json five = ExampleModel("five_link_biped_stairs.json");
  const HttpResponse r = describe(five);
  ASSERT_EQ(r.status, 200) << r.body;
  const json d = BodyOf(r);
  EXPECT_EQ(d.at("name"), "planar_robot");
  const json coordinates = {"torso", "stance_hip", "stance_knee", "swing_hip", "swing_knee"};
  json states = coordinates;
  for (const std::string c : coordinates) states.push_back(c + "dot");
  EXPECT_EQ(d.at("state_names"), states);
  EXPECT_EQ(d.at("state_units"), (json{"rad", "rad", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s", "rad/s", "rad/s"}));
  EXPECT_EQ(d.at("input_names"), (json{"stance_hip", "stance_knee", "swing_hip", "swing_knee"}));
  EXPECT_EQ(d.at("input_units"), (json{"N m", "N m", "N m", "N m"}));
  EXPECT_EQ(d.at("input_limits"), (json{{-150.0, 150.0}, {-150.0, 150.0}, {-150.0, 150.0}, {-150.0, 150.0}}));
  EXPECT_EQ(d.at("terrain").at("parameter"), "height");
  EXPECT_EQ(d.at("terrain").at("units"), (json{"m"}));
  EXPECT_LT(d.at("terrain").at("minimum").get<double>(), d.at("terrain").at("maximum").get<double>());
  EXPECT_EQ(d.at("drawing"), MakeModel(five, "/model")->DrawingJson());
  EXPECT_EQ(d.at("drawing").at("links").size(), 5u);

  // The same robot from its URDF document has the same states and inputs.
  const json urdf = BodyOf(describe(ExampleModel("five_link_biped_urdf.json")));
  for (const char* key : {"state_names", "state_units", "input_names", "input_limits", "terrain"}) {
    EXPECT_EQ(urdf.at(key), d.at(key)) << key;
  }
  // A built-in model, as the registry lists it.
  const json compass = BodyOf(describe({{"name", "compass_gait"}}));
  const json models = BodyOf(Handle(Request("GET", "/api/v1/models"))).at("models");
  const json& entry = models[0];
  ASSERT_EQ(entry.at("name"), "compass_gait");
  for (const char* key : {"state_names", "state_units", "input_names", "input_units", "terrain", "drawing"}) {
    EXPECT_EQ(compass.at(key), entry.at(key)) << key;
  }
  EXPECT_EQ(compass.at("input_limits"), json::array({entry.at("input_limits")}));

  // Bad descriptions are refused naming the field, as a solve would be, and store nothing.
  const std::string before = Dump();
  json negative = five;
  negative["links"][2]["mass"] = -1.0;
  json no_foot = five;
  no_foot["swing_foot"] = "toe";
  json cycle = five;
  cycle["links"][1]["parent"] = "stance_shin";  // thigh and shin each other's parent
  const struct {
    const char* name;
    std::string body;
    int status;
    std::string pointer;
  } cases[] = {
      {"not JSON", "{\"model\": ", 400, ""},
      {"not an object", "[1]", 422, ""},
      {"no model", "{}", 422, "/model"},
      {"unknown field", json{{"model", five}, {"colour", "red"}}.dump(), 422, "/colour"},
      {"unknown family", json{{"model", {{"name", "hexapod"}}}}.dump(), 422, "/model/name"},
      {"negative mass", json{{"model", negative}}.dump(), 422, "/model/links/2/mass"},
      {"a foot that names no point", json{{"model", no_foot}}.dump(), 422, "/model/swing_foot"},
      {"a cycle of parents", json{{"model", cycle}}.dump(), 422, "/model/links/1/parent"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const HttpResponse bad = Handle(Request("POST", "/api/v1/models/describe", c.body));
    const json problem = ExpectProblem(bad, c.status);
    if (c.status == 422) {
      EXPECT_EQ(FirstPointer(problem), c.pointer) << bad.body;
    }
  }
  EXPECT_EQ(Dump(), before);
}

// How the viewer presents a model is declared by the model and published with it (HybridModel::
// Viewer, the reference laws of solver/reference_law.h), so that the viewer names no model: the
// SLIP's touchdown words, its flight portraits and its leg-angle law tab; a walker's impact words,
// whatever robot it is (the five-link biped on ground heights says "ground heights").
TEST_F(ApiTest, ModelsSayHowTheViewerPresentsThem) {
  const json models = BodyOf(Handle(Request("GET", "/api/v1/models"))).at("models");
  const auto family = [&](const std::string& name) {
    const auto it = std::find_if(models.begin(), models.end(), [&](const json& m) { return m.at("name") == name; });
    return it == models.end() ? json() : *it;
  };
  const json walker_words = {{"impact", "impact"}, {"pre_impact", "pre-impact"}, {"post_impact", "post-impact"},
                             {"resets", "impacts"}, {"terrain", "slopes"}};
  const json compass = family("compass_gait").at("viewer");
  EXPECT_EQ(compass.at("words"), walker_words);
  EXPECT_EQ(compass.at("recording"), "");
  EXPECT_EQ(compass.at("phase"), (json{{"view", "coordinates"}, {"label", "Phase portraits"}}));
  EXPECT_EQ(compass.at("laws"), json::array());

  const json slip = family("slip").at("viewer");
  EXPECT_EQ(slip.at("words"), (json{{"impact", "touchdown"}, {"pre_impact", "touchdown"}, {"post_impact", "lift-off"},
                                    {"resets", "stances"}, {"terrain", "ground heights"}}));
  EXPECT_EQ(slip.at("recording"), "A SLIP step records its flight; the stance is the reset, so each gap is a stance");
  EXPECT_EQ(slip.at("phase"), (json{{"view", "flight"}, {"label", "Flight phase (Fig. 6)"}}));
  EXPECT_EQ(slip.at("laws"), (json{{{"name", "deadbeat"}, {"label", "Leg-angle law (Fig. 7)"}}}));
  // The drawing says its kind of geometry, not the model's name.
  EXPECT_EQ(family("slip").at("drawing").at("type"), "spring_leg");
  // A family described per problem has no words of its own; each of its robots has.
  EXPECT_FALSE(family("planar_robot").contains("viewer"));
  // Its size limit: 2 per coordinate and 1 per actuator, the derivatives' capacity.
  EXPECT_EQ(family("planar_robot").at("max_states_and_inputs"), 24);

  // A model's description says the same as the registry, and a described robot's are a walker's
  // on its own terrain.
  const auto describe = [&](const json& model) {
    return BodyOf(Handle(Request("POST", "/api/v1/models/describe", json{{"model", model}}.dump())));
  };
  EXPECT_EQ(describe({{"name", "slip"}}).at("viewer"), slip);
  EXPECT_EQ(describe({{"name", "compass_gait"}}).at("viewer"), compass);
  const json five = describe(ExampleModel("five_link_biped_stairs.json")).at("viewer");
  json five_words = walker_words;
  five_words["terrain"] = "ground heights";
  EXPECT_EQ(five.at("words"), five_words);
  EXPECT_EQ(five.at("phase").at("view"), "coordinates");
  EXPECT_EQ(five.at("laws"), json::array());
  EXPECT_EQ(describe(ExampleModel("compass_gait_links.json")).at("viewer").at("words"), walker_words);
}

TEST_F(ApiTest, HealthAndReadiness) {
  HttpResponse r = Handle(Request("GET", "/healthz"));
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(BodyOf(r).at("status"), "ok");
  SubmitSolve();
  r = Handle(Request("GET", "/readyz"));
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(BodyOf(r).at("status"), "ready");
  EXPECT_EQ(BodyOf(r).at("queued"), 1);
}

// A read-only or full database: submissions get 503 problem+json saying which (and naming no
// file), /readyz is 503, reads go on.
TEST_F(ApiTest, ReadOnlyOrFullStoreAnswers503AndIsNotReadyButStillReads) {
  const std::string id = SubmitSolve();
  {
    // Fill a copy of the database up to a size limit (SQLITE_FULL as on a full disk), through the
    // store: the API takes no padding (every field of a problem is checked and bounded).
    SqliteJobStore full_store(db_path_, 2 << 20);
    const Api api(full_store, ApiLimits{}, (dir_.path() / "static").string());
    const int accepted = FillUntilFull(full_store);
    ASSERT_GT(accepted, 0);
    HttpResponse r = api.Handle(Request("POST", "/api/v1/solves", SmallProblem().dump()));
    SCOPED_TRACE("full");
    json problem = ExpectProblem(r, 503);
    EXPECT_NE(problem.value("detail", "").find("full"), std::string::npos) << r.body;
    EXPECT_FALSE(HeaderOf(r, "Retry-After").empty());
    EXPECT_EQ(r.body.find(dir_.path().string()), std::string::npos) << r.body;
    r = api.Handle(Request("GET", "/readyz"));
    problem = ExpectProblem(r, 503);
    EXPECT_NE(problem.value("detail", "").find("full"), std::string::npos) << r.body;
    EXPECT_EQ(r.body.find(dir_.path().string()), std::string::npos) << r.body;
    EXPECT_EQ(api.Handle(Request("GET", "/api/v1/solves/" + id)).status, 200);
    EXPECT_EQ(BodyOf(api.Handle(Request("GET", "/api/v1/solves", "", {}, {{"limit", "1000"}}))).at("items").size(),
              1u + accepted);
  }
  {
    SqliteJobStore read_only("file:" + db_path_ + "?mode=ro");
    const Api api(read_only, ApiLimits{}, (dir_.path() / "static").string());
    SCOPED_TRACE("read-only");
    const std::string before = Dump();
    HttpResponse r = api.Handle(Request("POST", "/api/v1/solves", SmallProblem().dump()));
    json problem = ExpectProblem(r, 503);
    EXPECT_NE(problem.value("detail", "").find("read-only"), std::string::npos) << r.body;
    EXPECT_EQ(r.body.find(dir_.path().string()), std::string::npos) << r.body;
    r = api.Handle(Request("POST", "/api/v1/solves/" + id + "/cancel"));
    ExpectProblem(r, 503);
    r = api.Handle(Request("GET", "/readyz"));
    problem = ExpectProblem(r, 503);
    EXPECT_NE(problem.value("detail", "").find("read-only"), std::string::npos) << r.body;
    EXPECT_EQ(r.body.find(dir_.path().string()), std::string::npos) << r.body;
    EXPECT_EQ(api.Handle(Request("GET", "/api/v1/solves/" + id)).status, 200);
    EXPECT_EQ(api.Handle(Request("GET", "/healthz")).status, 200);
    ExpectUnchanged(before);
  }
  // The server's own connection, without a limit, is still ready.
  EXPECT_EQ(Handle(Request("GET", "/readyz")).status, 200);
}

// One client (by token, else by address; HttpRequest::client) may have at most
// max_queued_per_client jobs queued: beyond, 429 with Retry-After and nothing stored, while other
// clients are still served. A sweep counts all its points.
TEST_F(ApiTest, APerClientQueueLimitAnswers429AndOtherClientsGoOn) {
  ApiLimits limits;
  limits.max_queued_per_client = 2;
  MakeApi(limits);
  const auto post = [&](const std::string& client) {
    HttpRequest request = Request("POST", "/api/v1/solves", SmallProblem().dump());
    request.client = client;
    return Handle(request);
  };
  EXPECT_EQ(post("address:192.0.2.1").status, 202);
  EXPECT_EQ(post("address:192.0.2.1").status, 202);
  const std::string before = Dump();
  const HttpResponse refused = post("address:192.0.2.1");
  const json problem = ExpectProblem(refused, 429);
  EXPECT_NE(problem.value("detail", "").find("this client has 2 jobs queued"), std::string::npos) << refused.body;
  EXPECT_GT(std::stoi(HeaderOf(refused, "Retry-After")), 0);
  ExpectUnchanged(before);
  EXPECT_EQ(post("address:192.0.2.2").status, 202) << "another client";
  EXPECT_EQ(post("").status, 202) << "in-process callers are nobody in particular";
  // A sweep of two points from a client with one slot left is refused whole.
  json sweep = {{"base", SmallProblem()}, {"points", {{{"/terrain/distribution/high", 7}}, {{"/terrain/distribution/high", 8}}}}};
  HttpRequest request = Request("POST", "/api/v1/sweeps", sweep.dump());
  request.client = "address:192.0.2.2";
  const std::string before_sweep = Dump();
  ExpectProblem(Handle(request), 429);
  ExpectUnchanged(before_sweep);
  request.client = "address:192.0.2.3";
  EXPECT_EQ(Handle(request).status, 202);
  // A job that leaves the queue gives its slot back.
  const std::optional<JobRecord> claimed = store_.Claim("test-worker", 60);
  ASSERT_TRUE(claimed.has_value());
  EXPECT_EQ(post("address:192.0.2.1").status, 202);
}

// A database with a damaged page: the quick look of Healthy() passes, the deep check at start
// (PRAGMA quick_check) does not, so /readyz is 503 saying why and the log says so; a route that
// reads the damaged page answers 503 with the same reason.
TEST_F(ApiTest, ACorruptDatabaseIsNotReadyWithTheReasonAndTheLog) {
  const std::string id = SubmitSolve();
  Succeed(id, {{"fake", std::string(20000, 'r')}});  // a result spanning pages of its own
  int results_root = 0, page_size = 0;
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_path_.c_str(), &db), SQLITE_OK);
    sqlite3_stmt* stmt = nullptr;
    sqlite3_prepare_v2(db, "SELECT rootpage FROM sqlite_master WHERE name = 'results'", -1, &stmt, nullptr);
    ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
    results_root = sqlite3_column_int(stmt, 0);
    sqlite3_finalize(stmt);
    sqlite3_prepare_v2(db, "PRAGMA page_size", -1, &stmt, nullptr);
    ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
    page_size = sqlite3_column_int(stmt, 0);
    sqlite3_finalize(stmt);
    sqlite3_exec(db, "PRAGMA wal_checkpoint(TRUNCATE)", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  ASSERT_GT(results_root, 1);
  {
    // Garbage over the results table's root page (pages are numbered from 1).
    std::fstream file(db_path_, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(static_cast<std::streamoff>(results_root - 1) * page_size);
    const std::string garbage(static_cast<std::size_t>(page_size), '\x5a');
    file.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  SqliteJobStore damaged(db_path_);
  std::string reason;
  EXPECT_TRUE(damaged.Healthy(&reason)) << "the quick look reads no damaged page: " << reason;
  std::ostringstream log;
  const Api api(damaged, ApiLimits{}, (dir_.path() / "static").string(), &log);
  EXPECT_FALSE(api.CheckStore(&reason));
  EXPECT_NE(reason.find("corrupt"), std::string::npos) << reason;
  EXPECT_NE(log.str().find("the job store cannot be used: the database is corrupt"), std::string::npos) << log.str();
  HttpResponse r = api.Handle(Request("GET", "/readyz"));
  json problem = ExpectProblem(r, 503);
  EXPECT_NE(problem.value("detail", "").find("corrupt"), std::string::npos) << r.body;
  EXPECT_EQ(r.body.find(dir_.path().string()), std::string::npos) << r.body;
  r = api.Handle(Request("GET", "/api/v1/solves/" + id + "/result"));
  problem = ExpectProblem(r, 503);
  EXPECT_NE(problem.value("detail", "").find("corrupt"), std::string::npos) << r.body;
  EXPECT_EQ(r.body.find(dir_.path().string()), std::string::npos) << r.body;
  EXPECT_EQ(api.Handle(Request("GET", "/healthz")).status, 200);
  // One line per change, not one per request.
  api.Handle(Request("GET", "/readyz"));
  const std::string lines = log.str();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 1) << lines;
}

// After the store could not be used (full), /readyz is back at once when it can, and logs both
// changes; a request that failed on the store makes the next check a deep one.
TEST_F(ApiTest, ReadinessComesBackAsSoonAsTheStoreIsUsableAgain) {
  const std::string id = SubmitSolve();
  SqliteJobStore full_store(db_path_, 2 << 20);
  std::ostringstream log;
  const Api api(full_store, ApiLimits{}, (dir_.path() / "static").string(), &log);
  std::string reason;
  EXPECT_TRUE(api.CheckStore(&reason)) << reason;
  FillUntilFull(full_store);
  ExpectProblem(api.Handle(Request("POST", "/api/v1/solves", SmallProblem().dump())), 503);
  ExpectProblem(api.Handle(Request("GET", "/readyz")), 503);
  EXPECT_NE(log.str().find("a request failed on the job store"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("the job store cannot be used: the database is full"), std::string::npos) << log.str();
  // Space comes back: the padding is deleted (the file keeps its size, its pages are free).
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(db_path_.c_str(), &db), SQLITE_OK);
    sqlite3_busy_timeout(db, 5000);
    ASSERT_EQ(sqlite3_exec(db, "DELETE FROM jobs WHERE model = 'compass_gait' AND request LIKE '%padding%'", nullptr,
                           nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  HttpResponse r = api.Handle(Request("GET", "/readyz"));
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_NE(log.str().find("the job store is usable again"), std::string::npos) << log.str();
  EXPECT_EQ(api.Handle(Request("POST", "/api/v1/solves", SmallProblem().dump())).status, 202);
  EXPECT_EQ(api.Handle(Request("GET", "/api/v1/solves/" + id)).status, 200);
}

// ------------------------------------------------------------------------------------------------
// OpenAPI against the route table.

TEST_F(ApiTest, OpenApiDocumentsExactlyTheRoutesThatExist) {
  const HttpResponse r = Handle(Request("GET", "/api/v1/openapi.json"));
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "application/json");
  const json doc = BodyOf(r);
  // OpenAPI 3.0: the version whose schema Debian ships (python/tests/test_contract.py validates it).
  EXPECT_EQ(doc.at("openapi").get<std::string>().rfind("3.0", 0), 0u);
  EXPECT_FALSE(doc.at("info").at("title").get<std::string>().empty());
  EXPECT_EQ(doc.at("info").at("version"), kVersion);
  EXPECT_EQ(doc.at("components").at("schemas").at("Problem"), ProblemSchema());
  EXPECT_EQ(BodyOf(Handle(Request("GET", "/api/v1/schemas/problem"))), ProblemSchema());

  std::set<std::pair<std::string, std::string>> documented, routed;
  for (const auto& [path, item] : doc.at("paths").items()) {
    for (const auto& [method, op] : item.items()) {
      std::string upper = method;
      for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      documented.emplace(upper, path);
      EXPECT_TRUE(op.contains("responses")) << method << " " << path;
      EXPECT_TRUE(op.at("responses").at("default").is_object()) << method << " " << path;
      EXPECT_FALSE(op.value("summary", "").empty()) << method << " " << path;
      // A path parameter is declared.
      if (path.find("{id}") != std::string::npos) {
        bool declared = false;
        for (const json& p : op.value("parameters", json::array())) declared |= p.value("name", "") == "id" && p.value("in", "") == "path";
        EXPECT_TRUE(declared) << method << " " << path;
      }
    }
  }
  for (const Api::Route& route : Api::Routes()) routed.emplace(route.method, route.pattern);
  EXPECT_EQ(documented, routed);
  EXPECT_EQ(routed.size(), Api::Routes().size()) << "a route appears twice";

  // Every documented operation is really routed: with a dummy id it is never "No such route" or
  // 405, and it changes nothing stored.
  const std::string before = Dump();
  for (const auto& [method, pattern] : documented) {
    std::string path = pattern;
    if (const std::size_t at = path.find("{id}"); at != std::string::npos) path.replace(at, 4, "0123456789abcdef");
    SCOPED_TRACE(method + " " + path);
    const HttpResponse response = Handle(Request(method, path, method == "POST" ? "{}" : ""));
    EXPECT_NE(response.status, 405) << response.body;
    const json body = json::parse(response.body, nullptr, false);
    if (body.is_object()) {
      EXPECT_NE(body.value("title", ""), "No such route") << response.body;
    }
    EXPECT_LT(response.status, 500) << response.body;
  }
  ExpectUnchanged(before);
}

// ------------------------------------------------------------------------------------------------
// Static files.

TEST_F(ApiTest, StaticFilesAreServedFromTheStaticDirectoryOnly) {
  const fs::path root = dir_.path() / "static";
  WriteText(root / "index.html", "<!doctype html><title>rlc viewer</title>\n");
  WriteText(root / "js" / "app.js", "console.log('rlc');\n");
  WriteText(dir_.path() / "secret.txt", "TOPSECRET outside static\n");
  WriteText(dir_.path() / "staticx" / "leak.txt", "TOPSECRET in a sibling with the same prefix\n");
  fs::create_symlink(dir_.path() / "secret.txt", root / "link.txt");
  fs::create_directory_symlink(dir_.path(), root / "up");

  HttpResponse r = Handle(Request("GET", "/"));
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "text/html; charset=utf-8");
  EXPECT_EQ(r.body, ReadText(root / "index.html"));
  r = Handle(Request("GET", "/index.html"));
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, ReadText(root / "index.html"));
  r = Handle(Request("GET", "/js/app.js"));
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(r.body, "console.log('rlc');\n");

  const std::string secret = (dir_.path() / "secret.txt").string();
  for (const std::string& path : {
           std::string("/../secret.txt"), std::string("/%2e%2e/secret.txt"), std::string("/%2E%2E/secret.txt"),
           std::string("/a/../../secret.txt"), std::string("/js/../../secret.txt"), std::string("/./../secret.txt"),
           std::string("/..\\secret.txt"), std::string("/\\..\\secret.txt"), std::string("/js\\..\\..\\secret.txt"),
           std::string("/..%5csecret.txt"), std::string("//") + secret.substr(1), "/" + secret,
           std::string("/../staticx/leak.txt"), std::string("/link.txt"), std::string("/up/secret.txt"),
           std::string("/up/staticx/leak.txt"), std::string("/js"), std::string("/js/"), std::string("/missing.html"),
           std::string("/index.html\0/../../secret.txt", 29), std::string("/.."), std::string("/..."),
           std::string("//etc/passwd"), std::string("/etc/passwd")}) {
    SCOPED_TRACE(path);
    r = Handle(Request("GET", path));
    ExpectProblem(r, 404);
    EXPECT_EQ(r.body.find("TOPSECRET"), std::string::npos);
    // The problem echoes the request's own path as `instance`, nothing of the server's files.
    EXPECT_EQ(BodyOf(r).value("detail", "").find(dir_.path().string()), std::string::npos) << r.body;
    EXPECT_EQ(BodyOf(r).value("detail", ""), "no such file") << r.body;
  }
}

// A fuzzing finding (tests/fuzz/regressions/api/empty-path-500.txt): an empty path reached
// the static files' path.substr(1) and answered 500.
TEST_F(ApiTest, APathThatIsNotAbsoluteIs400) {
  for (const std::string& path : {std::string(""), std::string("index.html"), std::string("?x"), std::string("\0")}) {
    for (const std::string method : {"GET", "HEAD", "POST"}) {
      SCOPED_TRACE(method + " '" + path + "'");
      ExpectProblem(Handle(Request(method, path)), 400);
    }
  }
}

TEST_F(ApiTest, NoStaticDirectoryMeansNotFound) {
  const HttpResponse r = Handle(Request("GET", "/"));
  ExpectProblem(r, 404);
  EXPECT_EQ(r.body.find(dir_.path().string()), std::string::npos);
}

// ------------------------------------------------------------------------------------------------
// Internal errors leak nothing.

// A store whose reads fail the way a broken database or a bug would.
class FailingStore : public SqliteJobStore {
 public:
  enum class Mode { kRuntimeError, kUnavailable, kNotAnException };
  FailingStore(const std::string& path, Mode mode) : SqliteJobStore(path), mode_(mode) {}
  std::optional<JobRecord> Get(const std::string&) override { Throw(); }
  ListPage List(const ListFilter&) override { Throw(); }

 private:
  [[noreturn]] void Throw() const {
    switch (mode_) {
      case Mode::kRuntimeError:
        throw std::runtime_error("job store: step: /srv/secret/rlc.db: no such column: jobs.secret_column");
      case Mode::kUnavailable:
        throw StoreUnavailable("job store: step: /srv/secret/rlc.db: disk I/O error");
      case Mode::kNotAnException:
        throw 42;
    }
    throw 0;
  }
  Mode mode_;
};

TEST_F(ApiTest, InternalErrorsCarryNoPathsOrExceptionText) {
  for (const auto mode : {FailingStore::Mode::kRuntimeError, FailingStore::Mode::kUnavailable,
                          FailingStore::Mode::kNotAnException}) {
    FailingStore failing((dir_.path() / "failing.db").string(), mode);
    const Api api(failing, ApiLimits{}, (dir_.path() / "static").string());
    for (const HttpRequest& request : {Request("GET", "/api/v1/solves/0123456789abcdef"), Request("GET", "/api/v1/solves"),
                                       Request("POST", "/api/v1/simulations", R"({"solve_id": "0123456789abcdef"})")}) {
      SCOPED_TRACE(request.method + " " + request.path + " mode " + std::to_string(static_cast<int>(mode)));
      const HttpResponse r = api.Handle(request);
      if (mode == FailingStore::Mode::kUnavailable) {
        EXPECT_EQ(r.status, 503);
        EXPECT_FALSE(HeaderOf(r, "Retry-After").empty());
      } else {
        EXPECT_EQ(r.status, 500);
      }
      EXPECT_EQ(r.content_type, "application/problem+json");
      const json body = BodyOf(r);
      EXPECT_EQ(body.value("status", 0), r.status);
      for (const char* leak : {"/srv", "secret", "rlc.db", "step:", "no such column", "disk I/O", "42"}) {
        EXPECT_EQ(r.body.find(leak), std::string::npos) << "leaks '" << leak << "': " << r.body;
      }
    }
  }
}

// ------------------------------------------------------------------------------------------------
// Sweeps.

json SmallSweep() {
  return {{"base", SmallProblem()},
          {"grid", {{{"pointer", "/terrain/distribution/high"}, {"values", {7, 8}}},
                    {{"pointer", "/terrain/samples/count"}, {"values", {3, 5}}}}},
          {"simulation", {{"walkers", 4}, {"steps", 10}}}};
}

TEST_F(ApiTest, EveryBadSweepIsRefusedNamingTheFieldAndChangesNothing) {
  SubmitSolve();
  const std::string before = Dump();
  const auto with = [](const std::function<void(json&)>& edit) {
    json sweep = SmallSweep();
    edit(sweep);
    return sweep.dump();
  };
  const std::vector<BadInput> cases = {
      {"empty body", "", 422, "", "is empty"},
      {"not an object", "[1]", 422, "", ""},
      {"no base", with([](json& s) { s.erase("base"); }), 422, "/base", ""},
      {"base not an object", with([](json& s) { s["base"] = 3; }), 422, "/base", "problem object"},
      {"neither grid nor points", with([](json& s) { s.erase("grid"); }), 422, "", "needs /grid or /points"},
      {"both grid and points", with([](json& s) { s["points"] = json::array({{{"/lqr/R/0", 2}}}); }), 422, "/points",
       "cannot be given with /grid"},
      {"unknown field", with([](json& s) { s["cache"] = true; }), 422, "/cache", ""},
      {"warm start not an object", with([](json& s) { s["warm_start"] = true; }), 422, "/warm_start", ""},
      {"warm start without an axis", with([](json& s) { s["warm_start"] = json::object(); }), 422,
       "/warm_start/along", ""},
      {"warm start unknown field", with([](json& s) { s["warm_start"] = {{"along", "/terrain/distribution/high"}, {"from", 0}}; }),
       422, "/warm_start/from", ""},
      {"warm start along no axis", with([](json& s) { s["warm_start"] = {{"along", "/lqr/R/0"}}; }), 422,
       "/warm_start/along", "one of /grid's axes"},
      // The compass gait and the same robot described as two links: equal sizes, other models.
      {"warm start across models", with([](json& s) {
         s["grid"][0] = {{"pointer", "/model"}, {"values", {s["base"]["model"], ExampleModel("compass_gait_links.json")}}};
         s["warm_start"] = {{"along", "/model"}};
       }),
       422, "/warm_start/along", "a warm start needs the same model"},
      {"warm start of a list", with([](json& s) {
         s.erase("grid");
         s["points"] = {{{"/terrain/distribution/high", 8}}};
         s["warm_start"] = {{"along", "/terrain/distribution/high"}};
       }),
       422, "/warm_start", "needs /grid"},
      {"empty grid", with([](json& s) { s["grid"] = json::array(); }), 422, "/grid", "non-empty"},
      {"pointer to nothing", with([](json& s) { s["grid"][1]["pointer"] = "/terrain/samples/cuont"; }), 422,
       "/grid/1/pointer", "names no field of /base"},
      {"pointer without slash", with([](json& s) { s["grid"][0]["pointer"] = "terrain"; }), 422, "/grid/0/pointer",
       "JSON pointer"},
      {"pointer not a string", with([](json& s) { s["grid"][0]["pointer"] = 7; }), 422, "/grid/0/pointer", ""},
      {"repeated axis", with([](json& s) { s["grid"][1]["pointer"] = "/terrain/distribution/high"; }), 422,
       "/grid/1/pointer", "repeats"},
      {"no values", with([](json& s) { s["grid"][0]["values"] = json::array(); }), 422, "/grid/0/values", ""},
      {"unknown axis field", with([](json& s) { s["grid"][0]["step"] = 1; }), 422, "/grid/0/step", ""},
      // A value that makes an invalid problem is named where the sweep gave it.
      {"bad grid value", with([](json& s) { s["grid"][1]["values"] = {3, 0}; }), 422, "/grid/1/values/1",
       "/terrain/samples/count"},
      {"grid value of the wrong type", with([](json& s) { s["grid"][0]["values"] = {8, "wide"}; }), 422,
       "/grid/0/values/1", ""},
      {"grid value over the server's limit", with([](json& s) { s["grid"][1]["values"] = {3, 20}; }), 422,
       "/grid/1/values/1", "on this server"},
      {"bad list value", with([](json& s) {
         s.erase("grid");
         s["points"] = {{{"/terrain/distribution/high", 8}}, {{"/terrain/distribution/high", "wide"}}};
       }),
       422, "/points/1/~1terrain~1distribution~1high", "point 1"},
      // An error elsewhere that only this point's value causes is named where the sweep gave the value.
      {"list value that breaks another field", with([](json& s) {
         s.erase("grid");
         s["points"] = {{{"/terrain/distribution/high", 8}}, {{"/terrain/distribution/high", 1}}};
       }),
       422, "/points/1/~1terrain~1distribution~1high", "makes /terrain/distribution/low invalid"},
      // Point 4 (high 1, 3 samples): the value that is invalid alone is named, the point's other mentioned.
      {"grid value that breaks another field", with([](json& s) { s["grid"][0]["values"] = {6, 7, 1}; }), 422,
       "/grid/0/values/2", "makes /terrain/distribution/low invalid with /grid/1/values/0"},
      // An error the base has whatever a point replaces stays in /base.
      {"base error not replaced", with([](json& s) { s["base"]["terrain"]["nominal"] = 50; }), 422,
       "/base/terrain/nominal", "(point 0)"},
      {"list point not an object", with([](json& s) {
         s.erase("grid");
         s["points"] = {3};
       }),
       422, "/points/0", ""},
      {"bad base", with([](json& s) { s["base"]["objective"] = "speed"; }), 422, "/base/objective", ""},
      {"too many points", with([](json& s) {
         json values = json::array();
         for (int i = 0; i < 15; ++i) values.push_back(8);
         s["grid"] = {{{"pointer", "/terrain/distribution/high"}, {"values", values}},
                      {{"pointer", "/terrain/samples/count"}, {"values", values}}};
       }),
       422, "/grid", "more than 200 points"},
      {"simulation walkers", with([](json& s) { s["simulation"]["walkers"] = 0; }), 422, "/simulation/walkers", ""},
      {"simulation unknown field", with([](json& s) { s["simulation"]["speed"] = 1; }), 422, "/simulation/speed", ""},
      // The same simulation request as POST /api/v1/simulations takes (ReadSimulationRequest).
      {"simulation index", with([](json& s) { s["simulation"]["index"] = "speed"; }), 422, "/simulation/index", ""},
      {"simulation terrain reversed", with([](json& s) { s["simulation"]["terrain"] = {{"low", 5}, {"high", 4}}; }), 422,
       "/simulation/terrain/low", "must be < high"},
      {"simulation terrain beyond the model's range",
       with([](json& s) { s["simulation"]["terrain"] = {{"low", -80}, {"high", 80}}; }), 422, "/simulation/terrain",
       "range"},
      {"simulation records too many walkers", with([](json& s) { s["simulation"]["record"] = {{"walkers", 21}}; }), 422,
       "/simulation/record/walkers", ""},
  };
  for (const BadInput& c : cases) {
    SCOPED_TRACE(c.name);
    const HttpResponse r = Handle(Request("POST", "/api/v1/sweeps", c.body));
    const json problem = ExpectProblem(r, c.status);
    EXPECT_EQ(FirstPointer(problem), c.pointer) << r.body;
    if (!c.mentions.empty()) {
      EXPECT_NE(problem.value("detail", "").find(c.mentions), std::string::npos)
          << "detail should mention '" << c.mentions << "': " << r.body;
    }
    EXPECT_TRUE(HeaderOf(r, "Location").empty());
    ExpectUnchanged(before);
  }
  // A sweep the queue cannot take whole is refused whole.
  limits_.max_queued = 4;
  MakeApi(limits_);
  ExpectProblem(Handle(Request("POST", "/api/v1/sweeps", SmallSweep().dump())), 429);
  ExpectUnchanged(before);
}

// A sweep whose points all walked, one of them from an unverified solve, is `unverified`; that
// point's row says so, with the verdict's explanation as its reason.
TEST_F(ApiTest, ASweepWithAnUnverifiedPointIsUnverifiedAndSaysWhy) {
  json body = SmallSweep();
  body["grid"] = {{{"pointer", "/terrain/distribution/high"}, {"values", {7, 8}}}};
  const HttpResponse r = Handle(Request("POST", "/api/v1/sweeps", body.dump()));
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = BodyOf(r).value("id", "");
  const SweepRecord sweep = *store_.GetSweep(id);
  const json verdict = {{"status", "unverified"}, {"failed_checks", {"closure"}}, {"explanation", "closure error 0.002"}};
  Succeed(sweep.points[0].solve_id, {{"status", "solved"}},
          {{"status", "solved"}, {"failed_checks", json::array()}, {"explanation", nullptr}});
  Succeed(sweep.points[1].solve_id, {{"status", "unverified"}}, verdict);
  BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));  // submits both simulations
  for (int i = 0; i < 2; ++i) {
    const std::optional<JobRecord> walk = store_.Claim("test-worker", 60);
    ASSERT_TRUE(walk.has_value());
    ASSERT_EQ(walk->kind, JobKind::kSimulation);
    ASSERT_TRUE(store_.Complete(walk->id, "test-worker", {{"mean_steps", 10}, {"survivors", 4}, {"walker_count", 4}}, 10.0,
                                "simulated", nullptr));
  }
  const json status = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  EXPECT_EQ(status.value("state", ""), "unverified") << status.dump();
  EXPECT_EQ(status["counts"]["succeeded"], 1);
  EXPECT_EQ(status["counts"]["unverified"], 1);
  const json table = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id + "/result")));
  EXPECT_TRUE(table.value("complete", false));
  EXPECT_EQ(table["rows"][0]["state"], "succeeded");
  EXPECT_TRUE(table["rows"][0]["reason"].is_null());
  EXPECT_EQ(table["rows"][1]["state"], "unverified");
  EXPECT_EQ(table["rows"][1]["reason"], "closure error 0.002");
  EXPECT_EQ(table["rows"][1]["survival"], 1.0);
}

TEST_F(ApiTest, SweepQueuesOneSolvePerPointThenItsSimulationAndTabulatesThem) {
  const HttpResponse r = Handle(Request("POST", "/api/v1/sweeps", SmallSweep().dump()));
  ASSERT_EQ(r.status, 202) << r.body;
  const json created = BodyOf(r);
  const std::string id = created.value("id", "");
  EXPECT_EQ(HeaderOf(r, "Location"), "/api/v1/sweeps/" + id);
  EXPECT_EQ(created.value("state", ""), "running");
  EXPECT_EQ(created.value("point_count", 0), 4);
  EXPECT_EQ(created["counts"]["queued"], 4);
  EXPECT_EQ(CountRows(db_path_, "jobs"), 4);

  // The points, last axis fastest, each an ordinary solve of the base with its values.
  const std::optional<SweepRecord> sweep = store_.GetSweep(id);
  ASSERT_TRUE(sweep.has_value());
  ASSERT_EQ(sweep->points.size(), 4u);
  const std::vector<std::pair<int, int>> expected = {{7, 3}, {7, 5}, {8, 3}, {8, 5}};
  for (std::size_t i = 0; i < 4; ++i) {
    const json solve = BodyOf(Handle(Request("GET", "/api/v1/solves/" + sweep->points[i].solve_id)));
    EXPECT_EQ(solve.value("sweep_id", ""), id);
    const json problem = store_.Get(sweep->points[i].solve_id)->request;
    EXPECT_EQ(problem["terrain"]["distribution"]["high"], expected[i].first);
    EXPECT_EQ(problem["terrain"]["samples"]["count"], expected[i].second);
    json base = SmallProblem();
    base["terrain"]["distribution"]["high"] = expected[i].first;
    base["terrain"]["samples"]["count"] = expected[i].second;
    EXPECT_EQ(problem, base) << "nothing but the overrides changes";
  }

  // Point 0 solved: reading the sweep submits its simulation (once, however often it is read).
  Succeed(sweep->points[0].solve_id);
  json status = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  EXPECT_EQ(status["counts"]["simulating"], 1) << status.dump();
  EXPECT_EQ(status["counts"]["queued"], 3) << status.dump();
  BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  const std::string simulation = store_.GetSweep(id)->points[0].simulation_id;
  ASSERT_FALSE(simulation.empty());
  const std::optional<JobRecord> sim = store_.Get(simulation);
  ASSERT_TRUE(sim.has_value());
  EXPECT_EQ(sim->kind, JobKind::kSimulation);
  EXPECT_EQ(sim->parent_id, sweep->points[0].solve_id);
  EXPECT_EQ(sim->request, (json{{"solve_id", sweep->points[0].solve_id}, {"walkers", 4}, {"steps", 10}, {"seed", 1}}));
  EXPECT_EQ(CountRows(db_path_, "jobs"), 5) << "one simulation, not one per read";

  // Point 1 fails; the simulation of point 0 finishes.
  const std::optional<JobRecord> claimed = store_.Claim("test-worker", 60);
  ASSERT_TRUE(claimed.has_value());
  ASSERT_EQ(claimed->id, sweep->points[1].solve_id);
  ASSERT_TRUE(store_.Fail(claimed->id, "test-worker", "diverged"));
  store_.Claim("test-worker", 60);  // point 2
  const std::optional<JobRecord> point3 = store_.Claim("test-worker", 60);
  const std::optional<JobRecord> walk = store_.Claim("test-worker", 60);
  ASSERT_TRUE(walk.has_value());
  ASSERT_EQ(walk->id, simulation);
  ASSERT_TRUE(store_.Complete(simulation, "test-worker", {{"mean_steps", 7.5}, {"survivors", 5}, {"walker_count", 20}},
                              7.5, "simulated", nullptr));
  status = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  EXPECT_EQ(status.value("state", ""), "running");
  EXPECT_EQ(status["counts"], (json{{"queued", 0}, {"solving", 2}, {"simulating", 0}, {"succeeded", 1},
                                    {"unverified", 0}, {"failed", 1}, {"cancelled", 0}}));

  const json table = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id + "/result")));
  EXPECT_FALSE(table.value("complete", true));
  ASSERT_EQ(table["rows"].size(), 4u);
  const json& row = table["rows"][0];
  EXPECT_EQ(row["point"], 0);
  EXPECT_EQ(row["overrides"], (json{{"/terrain/distribution/high", 7}, {"/terrain/samples/count", 3}}));
  EXPECT_EQ(row["state"], "succeeded");
  EXPECT_EQ(row["objective"], 1.25);
  EXPECT_EQ(row["mean_steps"], 7.5);
  EXPECT_EQ(row["survival"], 0.25);
  EXPECT_EQ(table["rows"][1]["state"], "failed");
  EXPECT_TRUE(table["rows"][1]["mean_steps"].is_null());

  // Every point final: the sweep is final, partly failed (one point walked, two failed, one
  // cancelled), and the table says why each point that did not succeed ended.
  ASSERT_TRUE(store_.Fail(sweep->points[2].solve_id, "test-worker", "diverged at point 2"));
  ASSERT_TRUE(point3.has_value());
  ASSERT_TRUE(store_.RequestCancel(point3->id));
  ASSERT_TRUE(store_.MarkCancelled(point3->id, "test-worker"));
  status = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  EXPECT_EQ(status.value("state", ""), "partly_failed") << status.dump();
  EXPECT_EQ(status["counts"], (json{{"queued", 0}, {"solving", 0}, {"simulating", 0}, {"succeeded", 1},
                                    {"unverified", 0}, {"failed", 2}, {"cancelled", 1}}));
  const json final_table = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id + "/result")));
  EXPECT_TRUE(final_table.value("complete", false));
  EXPECT_TRUE(final_table["rows"][0]["reason"].is_null());
  EXPECT_EQ(final_table["rows"][1]["reason"], "diverged");
  EXPECT_EQ(final_table["rows"][2]["reason"], "diverged at point 2");
  EXPECT_FALSE(final_table["rows"][3]["reason"].get<std::string>().empty()) << final_table["rows"][3].dump();
  EXPECT_EQ(final_table["columns"].back(), "reason");
  ExpectProblem(Handle(Request("GET", "/api/v1/sweeps/ffffffffffffffff")), 404);
}

// A warm start along one axis: the first value's points are queued at once, each later point once
// its neighbour has ended, from the neighbour's result if it succeeded and cold if it did not.
TEST_F(ApiTest, AWarmStartedSweepQueuesEachPointFromItsNeighboursResult) {
  json body = SmallSweep();
  // 3 equally spaced samples on [2, 6], [2, 7] and [2, 9] degrees, each with the nominal 5 added.
  body["grid"] = {{{"pointer", "/terrain/distribution/high"}, {"values", {6, 7, 9}}},
                  {{"pointer", "/lqr/R/0"}, {"values", {1, 2}}}};
  body["warm_start"] = {{"along", "/terrain/distribution/high"}};
  const HttpResponse r = Handle(Request("POST", "/api/v1/sweeps", body.dump()));
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = BodyOf(r).value("id", "");
  EXPECT_EQ(BodyOf(r)["counts"]["queued"], 6) << "waiting points count as queued";
  EXPECT_EQ(CountRows(db_path_, "jobs"), 2) << "only high = 6 is queued at first";
  SweepRecord sweep = *store_.GetSweep(id);
  for (std::size_t i = 2; i < 6; ++i) EXPECT_EQ(sweep.points[i].solve_id, "") << i;
  json table = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id + "/result")));
  EXPECT_TRUE(table["rows"][2]["solve_id"].is_null());
  EXPECT_EQ(table["rows"][2]["state"], "queued");

  // Point 0 (high 6, R 1) succeeds: point 2 (high 7, R 1) is queued from its result, however
  // often the sweep is read; point 3 (high 7, R 2) still waits for point 1. (A real result, of
  // 3 samples on 12 knots: it starts the 4 samples on 20 knots of point 2.)
  json result = json::parse(ReadText(std::string(RLC_SOURCE_DIR) + "/tests/fuzz/corpus/result/small_result.json"));
  result["objective_value"] = 1.25;
  Succeed(sweep.points[0].solve_id, result);
  BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  sweep = *store_.GetSweep(id);
  ASSERT_NE(sweep.points[2].solve_id, "");
  EXPECT_EQ(sweep.points[3].solve_id, "");
  EXPECT_EQ(CountRows(db_path_, "jobs"), 4) << "point 0's simulation and point 2's solve, once each";
  const JobRecord point2 = *store_.Get(sweep.points[2].solve_id);
  EXPECT_EQ(point2.parent_id, id);
  EXPECT_EQ(point2.kind, JobKind::kSolve);
  json expected = SmallProblem();
  expected["terrain"]["distribution"]["high"] = 7;
  expected["lqr"]["R"][0] = 1;
  expected["initial_guess"] = {{"type", "result"}, {"result", result}};
  EXPECT_EQ(point2.request, expected);

  // Point 1 fails: point 3 starts cold, from the base's own initial guess.
  const std::optional<JobRecord> claimed = store_.Claim("test-worker", 60);
  ASSERT_TRUE(claimed.has_value());
  ASSERT_EQ(claimed->id, sweep.points[1].solve_id);
  ASSERT_TRUE(store_.Fail(claimed->id, "test-worker", "diverged"));
  BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  sweep = *store_.GetSweep(id);
  ASSERT_NE(sweep.points[3].solve_id, "");
  expected = SmallProblem();
  expected["terrain"]["distribution"]["high"] = 7;
  expected["lqr"]["R"][0] = 2;
  EXPECT_EQ(store_.Get(sweep.points[3].solve_id)->request, expected);
  EXPECT_EQ(sweep.points[4].solve_id, "") << "high 9 waits for high 7";

  table = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id + "/result")));
  EXPECT_EQ(table["rows"][2]["warm_start_from"], 0);
  EXPECT_TRUE(table["rows"][3]["warm_start_from"].is_null()) << "its neighbour failed";
  EXPECT_TRUE(table["rows"][0]["warm_start_from"].is_null());
  EXPECT_EQ(table["rows"][0]["objective"], 1.25);
  EXPECT_EQ(table["rows"][3]["state"], "queued");
}

// A neighbour's result that cannot start the point (here not a result at all) leaves it cold.
TEST_F(ApiTest, AWarmStartThatCannotStartThePointLeavesItCold) {
  json body = SmallSweep();
  body["grid"] = {{{"pointer", "/terrain/distribution/high"}, {"values", {6, 7}}}};
  body["warm_start"] = {{"along", "/terrain/distribution/high"}};
  const HttpResponse r = Handle(Request("POST", "/api/v1/sweeps", body.dump()));
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = BodyOf(r).value("id", "");
  SweepRecord sweep = *store_.GetSweep(id);
  Succeed(sweep.points[0].solve_id, {{"tape", {{"t", {0, 1}}}}, {"objective_value", 1.25}});
  BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  sweep = *store_.GetSweep(id);
  ASSERT_NE(sweep.points[1].solve_id, "");
  json expected = SmallProblem();
  expected["terrain"]["distribution"]["high"] = 7;
  EXPECT_EQ(store_.Get(sweep.points[1].solve_id)->request, expected);
  const json table = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id + "/result")));
  EXPECT_TRUE(table["rows"][1]["warm_start_from"].is_null());
}

// Sweep states: failed when nothing succeeded, cancelled when nothing failed.
TEST_F(ApiTest, ASweepIsFailedWhenNoPointSucceededAndCancelledWhenNoneFailed) {
  json body = SmallSweep();
  body["grid"] = {{{"pointer", "/terrain/distribution/high"}, {"values", {7, 8}}}};
  const std::string failed = BodyOf(Handle(Request("POST", "/api/v1/sweeps", body.dump()))).value("id", "");
  const SweepRecord failing = *store_.GetSweep(failed);
  for (const SweepPoint& point : failing.points) {
    ASSERT_TRUE(store_.Claim("test-worker", 60).has_value());
    ASSERT_TRUE(store_.Fail(point.solve_id, "test-worker", "diverged"));
  }
  EXPECT_EQ(BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + failed))).value("state", ""), "failed");

  const std::string cancelled = BodyOf(Handle(Request("POST", "/api/v1/sweeps", body.dump()))).value("id", "");
  Succeed(store_.GetSweep(cancelled)->points[0].solve_id);
  ASSERT_TRUE(store_.RequestCancel(store_.GetSweep(cancelled)->points[1].solve_id));
  const json status = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + cancelled)));
  ASSERT_EQ(status["counts"]["simulating"], 1) << status.dump();
  const std::string walk = store_.GetSweep(cancelled)->points[0].simulation_id;
  ASSERT_TRUE(store_.RequestCancel(walk));
  EXPECT_EQ(BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + cancelled))).value("state", ""), "cancelled");
}

// POST /api/v1/sweeps/{id}/cancel: every point that has not ended, and whatever the sweep would
// still submit (a waiting point's solve, a solved point's walk), ends cancelled; nothing of the
// sweep is queued afterwards, however often it is read.
TEST_F(ApiTest, CancellingASweepCancelsEveryPointAndWhatWouldFollow) {
  json body = SmallSweep();
  body["grid"] = {{{"pointer", "/terrain/distribution/high"}, {"values", {6, 7, 9}}},
                  {{"pointer", "/lqr/R/0"}, {"values", {1, 2}}}};
  body["warm_start"] = {{"along", "/terrain/distribution/high"}};
  const HttpResponse submitted = Handle(Request("POST", "/api/v1/sweeps", body.dump()));
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string id = BodyOf(submitted).value("id", "");
  SweepRecord sweep = *store_.GetSweep(id);
  // Point 0 has succeeded (its walk not yet submitted); point 1 runs; points 2-5 wait.
  const std::optional<JobRecord> first = store_.Claim("test-worker", 60);
  ASSERT_TRUE(first.has_value());
  ASSERT_EQ(first->id, sweep.points[0].solve_id);
  ASSERT_TRUE(store_.Complete(first->id, "test-worker", {{"fake", "result"}}, 1.0, "solve_succeeded", nullptr));
  const std::optional<JobRecord> running = store_.Claim("test-worker", 60);
  ASSERT_TRUE(running.has_value());
  ASSERT_EQ(running->id, sweep.points[1].solve_id);

  const HttpResponse r = Handle(Request("POST", "/api/v1/sweeps/" + id + "/cancel"));
  ASSERT_EQ(r.status, 202) << r.body;
  sweep = *store_.GetSweep(id);
  EXPECT_EQ(store_.Get(sweep.points[0].solve_id)->state, JobState::kSucceeded);
  ASSERT_NE(sweep.points[0].simulation_id, "");
  EXPECT_EQ(store_.Get(sweep.points[0].simulation_id)->state, JobState::kCancelled);
  EXPECT_TRUE(store_.Get(running->id)->cancel_requested);
  for (std::size_t i = 2; i < 6; ++i) {
    ASSERT_NE(sweep.points[i].solve_id, "") << i;
    EXPECT_EQ(store_.Get(sweep.points[i].solve_id)->state, JobState::kCancelled) << i;
  }
  // The running point stops; then nothing is queued however often the sweep is read.
  ASSERT_TRUE(store_.MarkCancelled(running->id, "test-worker"));
  const int jobs = CountRows(db_path_, "jobs");
  const json status = BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id)));
  BodyOf(Handle(Request("GET", "/api/v1/sweeps/" + id + "/result")));
  EXPECT_EQ(CountRows(db_path_, "jobs"), jobs);
  EXPECT_EQ(store_.CountQueued(), 0);
  EXPECT_EQ(status.value("state", ""), "cancelled") << status.dump();
  EXPECT_EQ(status["counts"]["cancelled"], 6) << status.dump();
  // An ended sweep: 409; an unknown one: 404; both change nothing.
  const std::string before = Dump();
  ExpectProblem(Handle(Request("POST", "/api/v1/sweeps/" + id + "/cancel")), 409);
  ExpectProblem(Handle(Request("POST", "/api/v1/sweeps/ffffffffffffffff/cancel")), 404);
  ExpectUnchanged(before);
}

// The viewer's examples: the catalogue's entries in order, each with its file's problem, every
// one a problem this server accepts; a deployment without examples lists none.
TEST_F(ApiTest, ExamplesListTheCatalogueWithEachProblem) {
  const json none = BodyOf(Handle(Request("GET", "/api/v1/examples")));
  EXPECT_EQ(none, (json{{"examples", json::array()}, {"sweeps", json::array()}}));

  const Api repository(store_, ApiLimits{}, std::string(RLC_SOURCE_DIR) + "/static");
  const HttpResponse r = repository.Handle(Request("GET", "/api/v1/examples"));
  ASSERT_EQ(r.status, 200) << r.body;
  const json catalogue = json::parse(ReadText(std::string(RLC_SOURCE_DIR) + "/examples/catalog.json"));
  const json examples = BodyOf(r)["examples"];
  ASSERT_EQ(examples.size(), catalogue["examples"].size());
  ASSERT_GE(examples.size(), 5u);
  std::set<std::string> models;
  for (std::size_t i = 0; i < examples.size(); ++i) {
    const json& e = examples[i];
    SCOPED_TRACE(e.value("file", "?"));
    EXPECT_EQ(e["file"], catalogue["examples"][i]["file"]);
    for (const char* key : {"title", "shows", "expect"}) EXPECT_FALSE(e.value(key, "").empty()) << key;
    EXPECT_EQ(e["problem"], json::parse(ReadText(std::string(RLC_SOURCE_DIR) + "/examples/" + e["file"].get<std::string>())));
    EXPECT_NO_THROW(ValidateSolveRequest(e["problem"], ApiLimits{}));
    models.insert(e["problem"]["model"]["name"].get<std::string>());
  }
  EXPECT_EQ(models, (std::set<std::string>{"compass_gait", "slip", "planar_robot"}));
  // The sweeps, the Sweeps view's default first: each one this server plans.
  const json sweeps = BodyOf(r)["sweeps"];
  ASSERT_EQ(sweeps.size(), catalogue["sweeps"].size());
  ASSERT_GE(sweeps.size(), 1u);
  EXPECT_EQ(sweeps[0]["file"], "sweep_survival.json");
  for (const json& e : sweeps) {
    SCOPED_TRACE(e.value("file", "?"));
    for (const char* key : {"title", "shows", "expect"}) EXPECT_FALSE(e.value(key, "").empty()) << key;
    EXPECT_EQ(e["sweep"], json::parse(ReadText(std::string(RLC_SOURCE_DIR) + "/examples/" + e["file"].get<std::string>())));
    EXPECT_NO_THROW(PlanSweep(e["sweep"], ApiLimits{}));
  }
}

// Every problem in examples/, in the catalogue or not (the five-link biped's), is one a server
// with the default limits accepts as it stands.
TEST(ApiExamplesTest, EveryExampleProblemIsAcceptedByADefaultServer) {
  int problems = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(RLC_SOURCE_DIR) + "/examples")) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".json" || name == "catalog.json" || name.rfind("sweep_", 0) == 0) continue;
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(ValidateSolveRequest(json::parse(ReadText(entry.path().string())), ApiLimits{}));
    ++problems;
  }
  EXPECT_GE(problems, 12);
}

// The list tells solves apart: the label given at submission, Q, R, K and the terrain range.
TEST_F(ApiTest, SolvesCarryTheirLabelWeightsSamplesAndTerrainRange) {
  json problem = SmallProblem();
  problem["label"] = "paper, 20 knots";
  const std::string id = SubmitSolve(problem);
  const json listed = BodyOf(Handle(Request("GET", "/api/v1/solves")))["items"][0];
  EXPECT_EQ(listed["summary"], (json{{"label", "paper, 20 knots"},
                                     {"Q", {10, 10, 1, 1}},
                                     {"R", {1}},
                                     {"samples", 3},
                                     {"terrain", {{"parameter", "slope"}, {"unit", "deg"}, {"nominal", 5.0},
                                                  {"distribution", "uniform"}, {"low", 2.0}, {"high", 8.0}}}}));
  EXPECT_EQ(BodyOf(Handle(Request("GET", "/api/v1/solves/" + id)))["summary"], listed["summary"]);
  json discrete = SmallProblem();
  discrete["terrain"]["distribution"] = {{"type", "discrete"}, {"values", {6, 2, 5}}};
  discrete["terrain"].erase("samples");
  SubmitSolve(discrete);
  const json second = BodyOf(Handle(Request("GET", "/api/v1/solves")))["items"][0]["summary"];
  EXPECT_TRUE(second["label"].is_null());
  EXPECT_EQ(second["samples"], 5);
  EXPECT_EQ(second["terrain"]["low"], 2);
  EXPECT_EQ(second["terrain"]["high"], 6);

  const std::string before = Dump();
  problem["label"] = std::string(201, 'x');
  const json refused = ExpectProblem(PostSolve(problem), 422);
  EXPECT_EQ(FirstPointer(refused), "/label");
  problem["label"] = 7;
  EXPECT_EQ(FirstPointer(ExpectProblem(PostSolve(problem), 422)), "/label");
  ExpectUnchanged(before);

  // A stored request that is not a problem (an older rlc's, another tool's) is listed without one.
  for (const json& odd : {json{{"padding", "a"}}, json{{"terrain", {{"distribution", {{"values", json::array()}}}}}}}) {
    SubmitRequest request;
    request.model = "compass_gait";
    request.request = odd;
    store_.Submit(request, 0);
    const HttpResponse r = Handle(Request("GET", "/api/v1/solves"));
    ASSERT_EQ(r.status, 200) << r.body;
    EXPECT_FALSE(BodyOf(r)["items"][0].contains("summary")) << odd;
  }
}

}  // namespace
}  // namespace rlc

#pragma once
// The HTTP API (DESIGN section 5) over a JobStore: thin handlers that validate, store and read.
// Handle() never throws: one wrapper maps exception types to RFC 9457 problem+json responses that
// name the offending field.

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/http_types.h"
#include "server/store_health.h"
#include "server/store/job_store.h"
#include "solver/problem.h"
#include "solver/run.h"

namespace rlc {

struct ApiLimits {
  std::size_t max_body_bytes = 4u << 20;  // warm starts embed a whole result
  int max_knots = 200;
  int max_samples = 15;
  double max_cpu_seconds = 900.0;
  int max_queued = 200;
  int max_queued_per_client = 100;  // per HttpRequest::client (0: no per-client limit)
  int max_walkers = 500;
  long long max_simulated_steps = 5000000;  // walkers x steps per simulation
  int max_record_walkers = 20;              // walkers whose trajectories a simulation returns
  int max_record_steps = 200;
  int max_attempts = 3;
};

class Api {
 public:
  // `log` (may be null) gets the store's changes between usable and not (StoreHealth).
  Api(JobStore& store, ApiLimits limits, std::string static_dir, std::ostream* log = nullptr);

  HttpResponse Handle(const HttpRequest& request) const noexcept;
  // Checks the store in depth now (at start): what /readyz will say until it changes.
  bool CheckStore(std::string* reason) const;

  // The route table: the dispatcher and the OpenAPI document (server/openapi.cc) are both made
  // from it. Schemas are named by their key in the document's components/schemas.
  struct Route {
    std::string method;
    std::string pattern;       // "/api/v1/solves/{id}"
    std::string operation_id;  // "getSolve"
    std::string tag;           // "solves"
    std::string summary;
    HttpResponse (Api::*handler)(const HttpRequest&, const std::vector<std::string>&) const;
    std::string request_schema = "";   // of the JSON body; "" for none
    int status = 200;                  // of a success
    std::string response_schema = "";  // of a success's body; "" for none (or text, or binary)
    std::string response_type = "application/json";  // or types separated by |
    std::vector<std::string> query = {};  // query parameters (server/openapi.cc describes them)
    bool public_route = false;            // answered without the bearer token
  };
  static const std::vector<Route>& Routes();
  // Whether `path` is a route answered without the bearer token (/healthz).
  static bool IsPublicRoute(const std::string& path);
  // The OpenAPI 3.0 document of the routes, with the schemas of every body (server/openapi.cc).
  static nlohmann::json OpenApiDocument();

 private:
  HttpResponse Dispatch(const HttpRequest& request) const;
  HttpResponse SubmitSolve(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse ListSolves(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSolve(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSolveResult(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSolveLog(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSolveProgress(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSolvePhase(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse CancelSolve(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse DeleteSolve(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse ExportSolve(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse SubmitSimulation(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse ListSimulations(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSimulation(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSimulationResult(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse CancelSimulation(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse DeleteSimulation(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse ExportSimulation(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse SubmitSweep(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSweep(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetSweepResult(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse CancelSweep(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetExamples(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetModels(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse DescribeModel(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetOpenApi(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse GetProblemSchema(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse Healthz(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse Readyz(const HttpRequest&, const std::vector<std::string>&) const;
  HttpResponse StaticFile(const HttpRequest& request) const;

  JobRecord RequireJob(const std::string& id, JobKind kind) const;
  SweepRecord RequireSweep(const std::string& id) const;
  // Stores a validated submission (Idempotency-Key honoured): 202 + Location, or 200 for a repeat.
  HttpResponse Queue(const HttpRequest& request, const nlohmann::json& body, JobKind kind,
                     const std::string& model, const std::string& parent_id) const;
  HttpResponse List(const HttpRequest& request, JobKind kind) const;
  HttpResponse Cancel(const std::string& id, JobKind kind) const;
  HttpResponse Delete(const std::string& id, JobKind kind) const;
  HttpResponse Result(const std::string& id, JobKind kind) const;
  HttpResponse Export(const HttpRequest& request, const std::string& id, JobKind kind) const;

  JobStore& store_;
  ApiLimits limits_;
  std::string static_dir_;
  mutable StoreHealth health_;
};

// The server's limits of a simulation request (ReadSimulationRequest).
SimulationLimits SimulationLimitsOf(const ApiLimits& limits);

// Parses a solve request and checks it against the server's limits (knots, samples, CPU time, a
// warm start that fits): what POST /api/v1/solves accepts. Throws InputError naming the field.
Problem ValidateSolveRequest(const nlohmann::json& body, const ApiLimits& limits);

// The status document of a job (also what workers and the viewer read).
nlohmann::json JobJson(const JobRecord& job);
// A solve's problem in a few fields, for lists: label (or null), Q, R, the sample count and the
// terrain range in the problem's unit ({parameter, unit, nominal, distribution, low, high}).
nlohmann::json ProblemSummaryJson(const nlohmann::json& problem);
// A stable 64-bit FNV-1a hash of the canonical JSON text, in hex (idempotency keys).
std::string CanonicalHash(const nlohmann::json& value);

}  // namespace rlc

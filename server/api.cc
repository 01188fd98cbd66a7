#include "server/api.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "models/registry.h"
#include "server/phase_data.h"
#include "server/problem_details.h"
#include "server/sweep.h"
#include "solver/export.h"
#include "solver/problem.h"
#include "solver/reference_law.h"
#include "solver/robust_cycle.h"
#include "solver/run.h"

namespace rlc {
namespace {

// Errors raised by handlers, mapped to statuses by Handle().
struct HttpError : std::runtime_error {
  HttpError(int status_code, std::string title_text, std::string detail, std::string field = "")
      : std::runtime_error(detail), status(status_code), title(std::move(title_text)), pointer(std::move(field)) {}
  int status;
  std::string title;
  std::string pointer;
};

nlohmann::json ParseBody(const HttpRequest& request) {
  if (request.body.empty()) throw InputError("", "is empty; send a JSON object");
  return ParseJsonText(request.body);
}

int QueryInt(const HttpRequest& request, const std::string& name, int fallback, int lo, int hi) {
  const auto it = request.query.find(name);
  if (it == request.query.end()) return fallback;
  const std::optional<long long> v = ParseIntegerText(it->second, lo, hi);
  if (!v) {
    throw HttpError(400, "Invalid query parameter",
                    "query parameter " + name + " must be an integer in [" + std::to_string(lo) + ", " +
                        std::to_string(hi) + "] (got \"" + it->second + "\")",
                    "?" + name);
  }
  return static_cast<int>(*v);
}

std::string ContentTypeOf(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".png") return "image/png";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".txt" || ext == ".md") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

// "/api/v1/solves/{id}" against "/api/v1/solves/abc": the captured parameters, or nullopt.
std::optional<std::vector<std::string>> MatchRoute(const std::string& pattern, const std::string& path) {
  std::vector<std::string> params;
  std::size_t p = 0, q = 0;
  while (p < pattern.size() && q <= path.size()) {
    if (pattern[p] == '{') {
      const std::size_t close = pattern.find('}', p);
      const std::size_t end = path.find('/', q);
      const std::string value = path.substr(q, end == std::string::npos ? std::string::npos : end - q);
      if (value.empty()) return std::nullopt;
      params.push_back(value);
      p = close + 1;
      q = end == std::string::npos ? path.size() : end;
    } else {
      if (q >= path.size() || pattern[p] != path[q]) return std::nullopt;
      ++p;
      ++q;
    }
  }
  if (p != pattern.size() || q != path.size()) return std::nullopt;
  return params;
}

}  // namespace

std::string CanonicalHash(const nlohmann::json& value) {
  const std::string text = value.dump();  // object keys are sorted: a canonical form
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

nlohmann::json ProblemSummaryJson(const nlohmann::json& problem) {
  // A request the API stored passed ParseProblem, so only optional fields may be absent there;
  // any other shape throws nlohmann::json's exceptions.
  const nlohmann::json& terrain = problem.at("terrain");
  const nlohmann::json& d = terrain.at("distribution");
  nlohmann::json low = d.value("low", nlohmann::json()), high = d.value("high", nlohmann::json());
  if (d.contains("values") && !d["values"].empty()) {
    const auto [min, max] = std::minmax_element(d["values"].begin(), d["values"].end());
    low = *min;
    high = *max;
  }
  const nlohmann::json* samples = terrain.contains("samples") ? &terrain["samples"] : nullptr;
  return {{"label", problem.value("label", nlohmann::json())},
          {"Q", problem.at("lqr").at("Q")},
          {"R", problem.at("lqr").at("R")},
          {"samples", samples ? samples->value("count", SampleSettings{}.count) : SampleSettings{}.count},
          {"terrain", {{"parameter", terrain.value("parameter", "")},
                       {"unit", terrain.value("unit", "")},
                       {"nominal", terrain.at("nominal")},
                       {"distribution", d.at("type")},
                       {"low", low},
                       {"high", high}}}};
}

nlohmann::json JobJson(const JobRecord& job) {
  const std::string base = job.kind == JobKind::kSolve ? "/api/v1/solves/" : "/api/v1/simulations/";
  nlohmann::json j = {{"id", job.id},
                      {"kind", ToString(job.kind)},
                      {"state", ToString(job.state)},
                      {"model", job.model},
                      {"attempts", job.attempts},
                      {"max_attempts", job.max_attempts},
                      {"created_at", job.created_at},
                      {"started_at", job.started_at > 0 ? nlohmann::json(job.started_at) : nlohmann::json(nullptr)},
                      {"finished_at", job.finished_at > 0 ? nlohmann::json(job.finished_at) : nlohmann::json(nullptr)},
                      {"cancel_requested", job.cancel_requested},
                      {"error", job.error.empty() ? nlohmann::json(nullptr) : nlohmann::json(job.error)},
                      {"objective_value", job.objective_value ? nlohmann::json(*job.objective_value) : nlohmann::json(nullptr)},
                      {"solver_status", job.solver_status.empty() ? nlohmann::json(nullptr) : nlohmann::json(job.solver_status)},
                      {"links", {{"self", base + job.id}, {"result", base + job.id + "/result"}}}};
  if (job.kind == JobKind::kSolve) {
    j["links"]["log"] = base + job.id + "/log";
    j["links"]["progress"] = base + job.id + "/progress";
    j["links"]["phase"] = base + job.id + "/phase";
    if (!job.parent_id.empty()) j["sweep_id"] = job.parent_id;  // a point of a sweep
    j["verdict"] = job.verdict;
    if (job.request.is_object() && job.request.contains("objective")) j["objective"] = job.request["objective"];
    else j["objective"] = "expected_cost_to_go";
    // What tells solves apart in a list: the user's label, the weights, K and the terrain range.
    // A request the store holds that is not such a problem (written by an older rlc or another
    // tool) has none: one odd row must not fail a whole list.
    try {
      j["summary"] = ProblemSummaryJson(job.request);
    } catch (const nlohmann::json::exception&) {
    }
  } else {
    j["solve_id"] = job.parent_id;
  }
  if (job.progress_iteration) {
    j["progress"] = {{"iteration", *job.progress_iteration},
                     {"objective", job.progress_objective.value_or(0.0)},
                     {"constraint_violation", job.progress_violation.value_or(0.0)},
                     {"elapsed_seconds", job.progress_elapsed.value_or(0.0)}};
  } else {
    j["progress"] = nullptr;
  }
  return j;
}

Api::Api(JobStore& store, ApiLimits limits, std::string static_dir, std::ostream* log)
    : store_(store), limits_(limits), static_dir_(std::move(static_dir)), health_(store, log) {}

bool Api::CheckStore(std::string* reason) const { return health_.CheckNow(reason); }

const std::vector<Api::Route>& Api::Routes() {
  static const std::vector<Route> routes = {
      {.method = "POST", .pattern = "/api/v1/solves", .operation_id = "submitSolve", .tag = "solves",
       .summary = "Submit a solve (202, Location; 200 for a repeat of an Idempotency-Key)", .handler = &Api::SubmitSolve,
       .request_schema = "Problem", .status = 202, .response_schema = "SolveJob"},
      {.method = "GET", .pattern = "/api/v1/solves", .operation_id = "listSolves", .tag = "solves",
       .summary = "List solves (cursor pagination; filter by state, model)", .handler = &Api::ListSolves,
       .response_schema = "SolveJobList", .query = {"state", "model", "cursor", "limit"}},
      {.method = "GET", .pattern = "/api/v1/solves/{id}", .operation_id = "getSolve", .tag = "solves",
       .summary = "A solve's status with live progress", .handler = &Api::GetSolve, .response_schema = "SolveJob"},
      {.method = "GET", .pattern = "/api/v1/solves/{id}/result", .operation_id = "getSolveResult", .tag = "solves",
       .summary = "A finished solve's result (also a failed one's)", .handler = &Api::GetSolveResult,
       .response_schema = "Result"},
      {.method = "GET", .pattern = "/api/v1/solves/{id}/log", .operation_id = "getSolveLog", .tag = "solves",
       .summary = "A solve's log (text)", .handler = &Api::GetSolveLog, .response_type = "text/plain"},
      {.method = "GET", .pattern = "/api/v1/solves/{id}/progress", .operation_id = "getSolveProgress", .tag = "solves",
       .summary = "Every Ipopt iteration of the current attempt", .handler = &Api::GetSolveProgress,
       .response_schema = "IterationList"},
      {.method = "GET", .pattern = "/api/v1/solves/{id}/phase", .operation_id = "getSolvePhase", .tag = "solves",
       .summary = "Plot-ready phase-portrait data (Fig. 9)", .handler = &Api::GetSolvePhase,
       .response_schema = "PhaseData"},
      {.method = "GET", .pattern = "/api/v1/solves/{id}/export", .operation_id = "exportSolve", .tag = "solves",
       .summary = "A finished solve's tape or samples as CSV, or both as npz (numpy.load)", .handler = &Api::ExportSolve,
       .response_type = "text/csv|application/zip", .query = {"format", "table"}},
      {.method = "POST", .pattern = "/api/v1/solves/{id}/cancel", .operation_id = "cancelSolve", .tag = "solves",
       .summary = "Cancel a queued or running solve", .handler = &Api::CancelSolve, .status = 202,
       .response_schema = "SolveJob"},
      {.method = "DELETE", .pattern = "/api/v1/solves/{id}", .operation_id = "deleteSolve", .tag = "solves",
       .summary = "Delete a finished or queued solve", .handler = &Api::DeleteSolve, .status = 204},
      {.method = "POST", .pattern = "/api/v1/simulations", .operation_id = "submitSimulation", .tag = "simulations",
       .summary = "Run rough-terrain walkers on a stored result (a job)", .handler = &Api::SubmitSimulation,
       .request_schema = "SimulationRequest", .status = 202, .response_schema = "SimulationJob"},
      {.method = "GET", .pattern = "/api/v1/simulations", .operation_id = "listSimulations", .tag = "simulations",
       .summary = "List simulations (filter by solve_id, state)", .handler = &Api::ListSimulations,
       .response_schema = "SimulationJobList", .query = {"solve_id", "state", "model", "cursor", "limit"}},
      {.method = "GET", .pattern = "/api/v1/simulations/{id}", .operation_id = "getSimulation", .tag = "simulations",
       .summary = "A simulation's status", .handler = &Api::GetSimulation, .response_schema = "SimulationJob"},
      {.method = "GET", .pattern = "/api/v1/simulations/{id}/result", .operation_id = "getSimulationResult",
       .tag = "simulations", .summary = "A finished simulation's result", .handler = &Api::GetSimulationResult,
       .response_schema = "Simulation"},
      {.method = "GET", .pattern = "/api/v1/simulations/{id}/export", .operation_id = "exportSimulation",
       .tag = "simulations", .summary = "A finished simulation's walkers or recorded trajectories as CSV, or both as npz",
       .handler = &Api::ExportSimulation, .response_type = "text/csv|application/zip",
       .query = {"format", "table"}},
      {.method = "POST", .pattern = "/api/v1/simulations/{id}/cancel", .operation_id = "cancelSimulation",
       .tag = "simulations", .summary = "Cancel a simulation", .handler = &Api::CancelSimulation, .status = 202,
       .response_schema = "SimulationJob"},
      {.method = "DELETE", .pattern = "/api/v1/simulations/{id}", .operation_id = "deleteSimulation",
       .tag = "simulations", .summary = "Delete a simulation", .handler = &Api::DeleteSimulation, .status = 204},
      {.method = "POST", .pattern = "/api/v1/sweeps", .operation_id = "submitSweep", .tag = "sweeps",
       .summary = "Submit a sweep: a base problem over a grid or list of overrides by JSON pointer (202, Location)",
       .handler = &Api::SubmitSweep, .request_schema = "SweepRequest", .status = 202, .response_schema = "Sweep"},
      {.method = "GET", .pattern = "/api/v1/sweeps/{id}", .operation_id = "getSweep", .tag = "sweeps",
       .summary = "A sweep's status: its points counted by state", .handler = &Api::GetSweep,
       .response_schema = "Sweep"},
      {.method = "GET", .pattern = "/api/v1/sweeps/{id}/result", .operation_id = "getSweepResult", .tag = "sweeps",
       .summary = "A sweep's table: point, overrides, objective, mean steps, survival, iterations, solve time, warm start, reason",
       .handler = &Api::GetSweepResult, .response_schema = "SweepTable"},
      {.method = "POST", .pattern = "/api/v1/sweeps/{id}/cancel", .operation_id = "cancelSweep", .tag = "sweeps",
       .summary = "Cancel a sweep: every point's solve and walk that has not ended, and those still to come",
       .handler = &Api::CancelSweep, .status = 202, .response_schema = "Sweep"},
      {.method = "GET", .pattern = "/api/v1/examples", .operation_id = "listExamples", .tag = "models",
       .summary = "The example problems and sweeps the viewer offers (examples/catalog.json), each with what it shows and what to expect",
       .handler = &Api::GetExamples, .response_schema = "ExampleList"},
      {.method = "GET", .pattern = "/api/v1/models", .operation_id = "listModels", .tag = "models",
       .summary = "The model registry with parameter defaults and bounds", .handler = &Api::GetModels,
       .response_schema = "ModelList"},
      {.method = "POST", .pattern = "/api/v1/models/describe", .operation_id = "describeModel", .tag = "models",
       .summary = "What a problem's model is: its states, inputs, terrain and drawing (a described robot's, before a "
                  "solve)",
       .handler = &Api::DescribeModel, .request_schema = "ModelDescriptionRequest", .response_schema = "ModelDescription"},
      {.method = "GET", .pattern = "/api/v1/schemas/problem", .operation_id = "getProblemSchema", .tag = "models",
       .summary = "The problem's JSON Schema (OpenAPI 3.0 dialect), as in this document's components",
       .handler = &Api::GetProblemSchema, .response_schema = "JsonSchema"},
      {.method = "GET", .pattern = "/api/v1/openapi.json", .operation_id = "getOpenApi", .tag = "service",
       .summary = "This document", .handler = &Api::GetOpenApi, .response_schema = "JsonObject"},
      {.method = "GET", .pattern = "/healthz", .operation_id = "getHealth", .tag = "service", .summary = "Liveness",
       .handler = &Api::Healthz, .response_schema = "Health", .public_route = true},
      {.method = "GET", .pattern = "/readyz", .operation_id = "getReadiness", .tag = "service",
       .summary = "Readiness: the store can read and write", .handler = &Api::Readyz, .response_schema = "Readiness"},
  };
  return routes;
}

bool Api::IsPublicRoute(const std::string& path) {
  return std::any_of(Routes().begin(), Routes().end(),
                     [&](const Route& r) { return r.public_route && MatchRoute(r.pattern, path); });
}

HttpResponse Api::Handle(const HttpRequest& request) const noexcept {
  try {
    try {
      return Dispatch(request);
    } catch (const InputError& e) {
      const bool malformed = e.pointer().empty() && e.detail().rfind("is not valid JSON", 0) == 0;
      return ProblemResponse(malformed ? 400 : 422, "Invalid input", e.what(), request.path, e.pointer());
    } catch (const HttpError& e) {
      // A 405 carries the allowed methods in `pointer`: they go to Allow, not to errors[].
      HttpResponse r = ProblemResponse(e.status, e.title, e.what(), request.path, e.status == 405 ? "" : e.pointer);
      if (e.status == 405) r.headers.emplace_back("Allow", e.pointer);
      return r;
    } catch (const StoreConflict& e) {
      return ProblemResponse(409, "Conflict", e.what(), request.path);
    } catch (const StoreFull& e) {
      HttpResponse r = ProblemResponse(429, "Too many queued jobs", e.what(), request.path);
      r.headers.emplace_back("Retry-After", "30");
      return r;
    } catch (const StoreUnavailable& e) {
      // SQLite's message may name the file: it goes to the log, and the client gets the store's
      // own reason instead (read-only, full, corrupt), which names none.
      const std::string reason = health_.Failed(e.what());
      const std::string detail = "the job store cannot be used now" + (reason.empty() ? "" : ": " + reason);
      HttpResponse r = ProblemResponse(503, "Store unavailable", detail, request.path);
      r.headers.emplace_back("Retry-After", "10");
      return r;
    } catch (const std::invalid_argument& e) {
      return ProblemResponse(400, "Bad request", e.what(), request.path);
    } catch (const std::exception&) {
      // No internals (messages, paths, traces) leave the server.
      return ProblemResponse(500, "Internal error", "the server could not handle this request", request.path);
    }
  } catch (...) {
    return LastResortResponse();
  }
}

HttpResponse Api::Dispatch(const HttpRequest& request) const {
  if (request.body.size() > limits_.max_body_bytes) {
    throw HttpError(413, "Payload too large",
                    "the request body exceeds " + std::to_string(limits_.max_body_bytes) + " bytes");
  }
  // httplib always hands over "/..."; anything else (a fuzzer, another adapter) must not reach
  // the static files' path arithmetic.
  if (request.path.empty() || request.path[0] != '/') {
    throw HttpError(400, "Bad request", "the request target must be an absolute path");
  }
  std::string allowed;
  for (const Route& r : Routes()) {
    const auto params = MatchRoute(r.pattern, request.path);
    if (!params) continue;
    // HEAD is GET without the body (RFC 9110 9.3.2); the HTTP layer drops the body.
    if (r.method == request.method || (request.method == "HEAD" && r.method == "GET")) {
      return (this->*r.handler)(request, *params);
    }
    allowed += (allowed.empty() ? "" : ", ") + r.method;
  }
  if (!allowed.empty()) {
    throw HttpError(405, "Method not allowed", request.method + " is not allowed on " + request.path, allowed);
  }
  if (request.path.rfind("/api/", 0) == 0) {
    throw HttpError(404, "No such route", "there is no route " + request.method + " " + request.path);
  }
  if (request.method != "GET" && request.method != "HEAD") {
    throw HttpError(405, "Method not allowed", "static files are read with GET", "GET");
  }
  return StaticFile(request);
}

HttpResponse Api::StaticFile(const HttpRequest& request) const {
  namespace fs = std::filesystem;
  std::string relative = request.path == "/" ? "index.html" : request.path.substr(1);
  // Refuse anything that could leave static/: parent segments, absolute parts, NULs, backslashes.
  if (relative.find("..") != std::string::npos || relative.find('\\') != std::string::npos ||
      relative.find('\0') != std::string::npos || relative.empty() || relative[0] == '/') {
    throw HttpError(404, "Not found", "no such file");
  }
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(fs::path(static_dir_), ec);
  const fs::path file = fs::weakly_canonical(root / relative, ec);
  const std::string root_text = root.string() + "/";
  if (ec || file.string().rfind(root_text, 0) != 0 || !fs::is_regular_file(file)) {
    throw HttpError(404, "Not found", "no such file");
  }
  std::ifstream in(file, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  HttpResponse r;
  r.content_type = ContentTypeOf(file);
  r.body = buffer.str();
  r.headers.emplace_back("Cache-Control", "no-cache");
  return r;
}

JobRecord Api::RequireJob(const std::string& id, JobKind kind) const {
  const std::optional<JobRecord> job = store_.Get(id);
  if (!job || job->kind != kind) {
    throw HttpError(404, "Not found", "no " + ToString(kind) + " with id " + id, "/id");
  }
  return *job;
}

SimulationLimits SimulationLimitsOf(const ApiLimits& limits) {
  SimulationLimits simulation;
  simulation.max_walkers = limits.max_walkers;
  simulation.max_simulated_steps = limits.max_simulated_steps;
  simulation.max_record_walkers = limits.max_record_walkers;
  simulation.max_record_steps = limits.max_record_steps;
  return simulation;
}

Problem ValidateSolveRequest(const nlohmann::json& body, const ApiLimits& limits) {
  rlc::Problem problem = ParseProblem(body);
  if (problem.transcription.knots > limits.max_knots) {
    throw InputError("/transcription/knots", "must be <= " + std::to_string(limits.max_knots) +
                                                 " on this server (got " + std::to_string(problem.transcription.knots) + ")");
  }
  if (problem.samples.count > limits.max_samples) {
    throw InputError("/terrain/samples/count", "must be <= " + std::to_string(limits.max_samples) +
                                                   " on this server (got " + std::to_string(problem.samples.count) + ")");
  }
  if (problem.solver.max_cpu_seconds > limits.max_cpu_seconds) {
    throw InputError("/solver/max_cpu_seconds", "must be <= " + FormatNumber(limits.max_cpu_seconds) +
                                                    " on this server (got " + FormatNumber(problem.solver.max_cpu_seconds) + ")");
  }
  if (problem.initial_guess.type == InitialGuessType::kResult) {
    // A warm start that does not fit the problem would only fail in the worker: refuse it now.
    CycleLayout layout;
    Multipliers multipliers;
    ResultInitialGuess(problem, problem.initial_guess.result, &layout, &multipliers);
  }
  return problem;
}

HttpResponse Api::SubmitSolve(const HttpRequest& request, const std::vector<std::string>&) const {
  const nlohmann::json body = ParseBody(request);
  const rlc::Problem problem = ValidateSolveRequest(body, limits_);
  return Queue(request, body, JobKind::kSolve, problem.model->name(), "");
}

HttpResponse Api::Queue(const HttpRequest& request, const nlohmann::json& body, JobKind kind,
                        const std::string& model, const std::string& parent_id) const {
  SubmitRequest submit;
  submit.kind = kind;
  submit.model = model;
  submit.parent_id = parent_id;
  submit.request = body;
  submit.idempotency_key = request.Header("idempotency-key");
  if (submit.idempotency_key.size() > 200) {
    throw HttpError(400, "Invalid header", "Idempotency-Key must be at most 200 characters", "Idempotency-Key");
  }
  submit.request_hash = CanonicalHash(body);
  submit.max_attempts = limits_.max_attempts;
  submit.client = request.client;
  submit.max_queued_per_client = limits_.max_queued_per_client;
  const SubmitResult stored = store_.Submit(submit, limits_.max_queued);
  const nlohmann::json job = JobJson(stored.job);
  HttpResponse r = JsonResponse(stored.created ? 202 : 200, job);
  r.headers.emplace_back("Location", job["links"]["self"].get<std::string>());
  return r;
}

HttpResponse Api::List(const HttpRequest& request, JobKind kind) const {
  ListFilter filter;
  filter.kind = kind;
  for (const auto& [name, value] : request.query) {
    if (name == "state") {
      filter.state = ParseJobState(value);
      if (!filter.state) {
        throw HttpError(400, "Invalid query parameter",
                        "query parameter state must be one of queued, running, succeeded, failed, cancelled (got \"" + value + "\")",
                        "?state");
      }
    } else if (name == "model") {
      filter.model = value;
    } else if (name == "cursor") {
      filter.cursor = value;
    } else if (name == "limit") {
      filter.limit = QueryInt(request, "limit", 50, 1, kMaxListLimit);
    } else if (name == "solve_id" && kind == JobKind::kSimulation) {
      if (value.empty()) throw HttpError(400, "Invalid query parameter", "query parameter solve_id must not be empty", "?solve_id");
      filter.parent_id = value;  // in the store's query, so that pages hold `limit` matches
    } else {
      throw HttpError(400, "Invalid query parameter", "unknown query parameter " + name, "?" + name);
    }
  }
  const ListPage page = store_.List(filter);
  nlohmann::json items = nlohmann::json::array();
  for (const JobRecord& job : page.jobs) items.push_back(JobJson(job));
  return JsonResponse(200, {{"items", items}, {"next_cursor", page.next_cursor.empty() ? nlohmann::json(nullptr) : nlohmann::json(page.next_cursor)}});
}

HttpResponse Api::ListSolves(const HttpRequest& request, const std::vector<std::string>&) const {
  return List(request, JobKind::kSolve);
}

HttpResponse Api::GetSolve(const HttpRequest&, const std::vector<std::string>& p) const {
  return JsonResponse(200, JobJson(RequireJob(p[0], JobKind::kSolve)));
}

HttpResponse Api::Result(const std::string& id, JobKind kind) const {
  const JobRecord job = RequireJob(id, kind);
  if (job.state != JobState::kSucceeded) {
    // A failed solve still has its result (the failed iterate and the violation by name).
    if (job.state == JobState::kFailed) {
      if (auto result = store_.Result(id)) return JsonResponse(200, *result);
    }
    throw HttpError(409, "Not finished", ToString(kind) + " " + id + " is " + ToString(job.state) +
                                             (job.error.empty() ? "" : ": " + job.error));
  }
  const std::optional<nlohmann::json> result = store_.Result(id);
  if (!result) throw HttpError(404, "Not found", "no result stored for " + id);
  return JsonResponse(200, *result);
}

HttpResponse Api::Export(const HttpRequest& request, const std::string& id, JobKind kind) const {
  std::string format, table;
  for (const auto& [name, value] : request.query) {
    if (name == "format") {
      format = value;
    } else if (name == "table") {
      table = value;
    } else {
      throw HttpError(400, "Invalid query parameter", "unknown query parameter " + name, "?" + name);
    }
  }
  if (format != "csv" && format != "npz") {
    throw HttpError(400, "Invalid query parameter", "query parameter format must be csv or npz (got \"" + format + "\")",
                    "?format");
  }
  if (format == "npz" && !table.empty()) {
    throw HttpError(400, "Invalid query parameter", "query parameter table is for csv; npz holds every table", "?table");
  }
  const HttpResponse stored = Result(id, kind);  // 404, 409 as for the result itself
  const nlohmann::json document = ParseJsonText(stored.body);
  HttpResponse r;
  try {
    r.body = format == "csv" ? ExportCsv(document, table) : ExportNpz(document);
  } catch (const InputError& e) {
    if (e.pointer() == "table") throw HttpError(400, "Invalid query parameter", "query parameter table " + e.detail(), "?table");
    throw;
  }
  r.content_type = format == "csv" ? "text/csv; charset=utf-8" : "application/zip";
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"" + ToString(kind) + "-" + id + "." + format + "\"");
  return r;
}

HttpResponse Api::ExportSolve(const HttpRequest& request, const std::vector<std::string>& p) const {
  return Export(request, p[0], JobKind::kSolve);
}

HttpResponse Api::ExportSimulation(const HttpRequest& request, const std::vector<std::string>& p) const {
  return Export(request, p[0], JobKind::kSimulation);
}

HttpResponse Api::GetSolveResult(const HttpRequest&, const std::vector<std::string>& p) const {
  return Result(p[0], JobKind::kSolve);
}

HttpResponse Api::GetSolveLog(const HttpRequest&, const std::vector<std::string>& p) const {
  RequireJob(p[0], JobKind::kSolve);
  HttpResponse r;
  r.content_type = "text/plain; charset=utf-8";
  r.body = store_.Log(p[0]);
  return r;
}

HttpResponse Api::GetSolveProgress(const HttpRequest&, const std::vector<std::string>& p) const {
  const JobRecord job = RequireJob(p[0], JobKind::kSolve);
  nlohmann::json points = nlohmann::json::array();
  for (const ProgressPoint& q : store_.Progress(p[0])) {
    points.push_back({{"iteration", q.iteration}, {"objective", q.objective},
                      {"constraint_violation", q.violation}, {"elapsed_seconds", q.elapsed_seconds}});
  }
  return JsonResponse(200, {{"id", job.id}, {"state", ToString(job.state)}, {"iterations", points}});
}

HttpResponse Api::GetSolvePhase(const HttpRequest&, const std::vector<std::string>& p) const {
  const JobRecord job = RequireJob(p[0], JobKind::kSolve);
  if (job.state != JobState::kSucceeded) {
    throw HttpError(409, "Not finished", "solve " + job.id + " is " + ToString(job.state));
  }
  const std::optional<nlohmann::json> result = store_.Result(job.id);
  if (!result) throw HttpError(404, "Not found", "no result stored for " + job.id);
  return JsonResponse(200, PhaseData(*result));
}

HttpResponse Api::Cancel(const std::string& id, JobKind kind) const {
  const JobRecord job = RequireJob(id, kind);
  if (!store_.RequestCancel(id)) {
    throw HttpError(409, "Already finished", ToString(kind) + " " + id + " is " + ToString(job.state));
  }
  return JsonResponse(202, JobJson(*store_.Get(id)));
}

HttpResponse Api::Delete(const std::string& id, JobKind kind) const {
  const JobRecord job = RequireJob(id, kind);
  if (!store_.Delete(id)) {
    throw HttpError(409, "Running", ToString(kind) + " " + id + " is running; cancel it first");
  }
  HttpResponse r;
  r.status = 204;
  r.content_type = "";
  return r;
}

HttpResponse Api::CancelSolve(const HttpRequest&, const std::vector<std::string>& p) const {
  return Cancel(p[0], JobKind::kSolve);
}
HttpResponse Api::DeleteSolve(const HttpRequest&, const std::vector<std::string>& p) const {
  return Delete(p[0], JobKind::kSolve);
}

HttpResponse Api::SubmitSimulation(const HttpRequest& request, const std::vector<std::string>&) const {
  const nlohmann::json body = ParseBody(request);
  JsonObjectReader reader(body, "");
  const std::string solve_id = reader.String("solve_id");
  const SimulationRequest simulation = ReadSimulationRequest(reader, SimulationLimitsOf(limits_));
  reader.Finish();
  const std::optional<JobRecord> solve = store_.Get(solve_id);
  if (!solve || solve->kind != JobKind::kSolve) {
    throw HttpError(404, "Not found", "no solve with id " + solve_id, "/solve_id");
  }
  if (solve->state != JobState::kSucceeded) {
    throw HttpError(409, "Not finished", "solve " + solve_id + " is " + ToString(solve->state), "/solve_id");
  }
  if (simulation.terrain_low) {
    // The worker would refuse a range outside the model's; refuse it before it is queued.
    RequireWithinModelTerrain(ParseProblem(solve->request), *simulation.terrain_low, *simulation.terrain_high,
                              "/terrain");
  }
  return Queue(request, body, JobKind::kSimulation, solve->model, solve_id);
}

HttpResponse Api::ListSimulations(const HttpRequest& request, const std::vector<std::string>&) const {
  return List(request, JobKind::kSimulation);
}
HttpResponse Api::GetSimulation(const HttpRequest&, const std::vector<std::string>& p) const {
  return JsonResponse(200, JobJson(RequireJob(p[0], JobKind::kSimulation)));
}
HttpResponse Api::GetSimulationResult(const HttpRequest&, const std::vector<std::string>& p) const {
  return Result(p[0], JobKind::kSimulation);
}
HttpResponse Api::CancelSimulation(const HttpRequest&, const std::vector<std::string>& p) const {
  return Cancel(p[0], JobKind::kSimulation);
}
HttpResponse Api::DeleteSimulation(const HttpRequest&, const std::vector<std::string>& p) const {
  return Delete(p[0], JobKind::kSimulation);
}

HttpResponse Api::SubmitSweep(const HttpRequest& request, const std::vector<std::string>&) const {
  const nlohmann::json body = ParseBody(request);
  SweepPlan plan = PlanSweep(body, limits_);
  for (auto& solve : plan.solves) {
    if (!solve) continue;
    solve->client = request.client;
    solve->max_queued_per_client = limits_.max_queued_per_client;
  }
  const SweepRecord sweep = store_.CreateSweep(plan.request, plan.overrides, plan.solves, limits_.max_queued);
  const nlohmann::json status = SweepStatusJson(store_, sweep);
  HttpResponse r = JsonResponse(202, status);
  r.headers.emplace_back("Location", status["links"]["self"].get<std::string>());
  return r;
}

SweepRecord Api::RequireSweep(const std::string& id) const {
  const std::optional<SweepRecord> sweep = store_.GetSweep(id);
  if (!sweep) throw HttpError(404, "Not found", "no sweep with id " + id, "/id");
  // Reading a sweep also submits simulations a dead worker left unsubmitted.
  return AdvanceSweep(store_, *sweep);
}

HttpResponse Api::GetSweep(const HttpRequest&, const std::vector<std::string>& p) const {
  return JsonResponse(200, SweepStatusJson(store_, RequireSweep(p[0])));
}

HttpResponse Api::GetSweepResult(const HttpRequest&, const std::vector<std::string>& p) const {
  return JsonResponse(200, SweepTableJson(store_, RequireSweep(p[0])));
}

HttpResponse Api::CancelSweep(const HttpRequest&, const std::vector<std::string>& p) const {
  const SweepRecord sweep = RequireSweep(p[0]);
  const std::string state = SweepStatusJson(store_, sweep)["state"];
  if (state != "running") throw HttpError(409, "Already finished", "sweep " + sweep.id + " is " + state);
  return JsonResponse(202, SweepStatusJson(store_, rlc::CancelSweep(store_, sweep)));
}

// The examples live beside the viewer's files (static/ and examples/ in the repository,
// /usr/share/rlc/static and /usr/share/rlc/examples in the image); none there: an empty list.
HttpResponse Api::GetExamples(const HttpRequest&, const std::vector<std::string>&) const {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir = fs::weakly_canonical(fs::path(static_dir_), ec).parent_path() / "examples";
  const auto read = [](const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return ParseJsonText(text.str());
  };
  // Each entry with its file's document: a problem under "problem", a sweep under "sweep".
  nlohmann::json out = {{"examples", nlohmann::json::array()}, {"sweeps", nlohmann::json::array()}};
  if (!fs::exists(dir / "catalog.json")) return JsonResponse(200, out);
  const nlohmann::json catalogue = read(dir / "catalog.json");
  for (const auto& [list, key] : {std::pair{"examples", "problem"}, std::pair{"sweeps", "sweep"}}) {
    for (nlohmann::json entry : catalogue.value(list, nlohmann::json::array())) {
      const std::string file = entry.at("file");
      if (file.find('/') != std::string::npos || !fs::exists(dir / file)) {
        throw std::runtime_error("examples/catalog.json names a file that is not in " + dir.string() + ": " + file);
      }
      entry[key] = read(dir / file);
      out[list].push_back(std::move(entry));
    }
  }
  return JsonResponse(200, out);
}

HttpResponse Api::GetModels(const HttpRequest&, const std::vector<std::string>&) const {
  return JsonResponse(200, {{"models", ModelCatalogJson()}});
}

HttpResponse Api::DescribeModel(const HttpRequest& request, const std::vector<std::string>&) const {
  const nlohmann::json body = ParseBody(request);
  JsonObjectReader reader(body, "");
  const nlohmann::json& given = reader.RequiredChild("model");
  reader.Finish();
  const std::unique_ptr<HybridModel> model = MakeModel(given, "/model");
  const TerrainSpec terrain = model->Terrain();
  nlohmann::json limits = nlohmann::json::array();
  for (int i = 0; i < model->num_inputs(); ++i) limits.push_back({model->input_lower()[i], model->input_upper()[i]});
  nlohmann::json out = {{"name", model->name()},
                        {"input_limits", limits},
                        {"terrain",
                         {{"parameter", terrain.parameter},
                          {"si_unit", terrain.si_unit},
                          {"units", terrain.units},
                          {"minimum", terrain.lower},
                          {"maximum", terrain.upper}}}};
  out.update(ModelFiguresJson(*model));
  return JsonResponse(200, out);
}

HttpResponse Api::GetOpenApi(const HttpRequest&, const std::vector<std::string>&) const {
  return JsonResponse(200, OpenApiDocument());
}

HttpResponse Api::GetProblemSchema(const HttpRequest&, const std::vector<std::string>&) const {
  return JsonResponse(200, ProblemSchema());
}

HttpResponse Api::Healthz(const HttpRequest&, const std::vector<std::string>&) const {
  return JsonResponse(200, {{"status", "ok"}});
}

HttpResponse Api::Readyz(const HttpRequest&, const std::vector<std::string>&) const {
  std::string reason;
  if (!health_.Ready(&reason)) {
    return ProblemResponse(503, "Not ready", "the job store cannot be used: " + reason, "/readyz");
  }
  return JsonResponse(200, {{"status", "ready"}, {"queued", store_.CountQueued()}});
}

}  // namespace rlc

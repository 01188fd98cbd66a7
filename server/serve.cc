#include "server/serve.h"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <thread>
#include <vector>

#include <httplib.h>

#include "common/json_reader.h"
#include "server/access_policy.h"
#include "server/http_server.h"
#include "server/problem_details.h"
#include "server/store/open_job_store.h"

extern char** environ;

namespace rlc {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

bool IsLoopback(const std::string& address) {
  return address == "127.0.0.1" || address == "localhost" || address == "::1" || address.rfind("127.", 0) == 0;
}

HttpRequest FromHttplib(const httplib::Request& req) {
  HttpRequest r;
  r.method = req.method;
  r.path = req.path;
  for (const auto& [k, v] : req.params) r.query[k] = v;
  for (const auto& [k, v] : req.headers) {
    std::string name = k;
    std::transform(name.begin(), name.end(), name.begin(), ::tolower);
    r.headers[name] = v;
  }
  r.body = req.body;
  r.remote_address = req.remote_addr;  // the peer's, from the socket (httplib's REMOTE_ADDR header can be forged)
  return r;
}

void CopyResponse(const HttpResponse& out, httplib::Response& res) {
  res.status = out.status;
  for (const auto& [k, v] : out.headers) res.set_header(k, v);
  if (!out.content_type.empty()) res.set_content(out.body, out.content_type.c_str());
}

bool AnnouncesBody(const httplib::Request& req) {
  return req.has_header("Transfer-Encoding") ||
         (req.has_header("Content-Length") && req.get_header_value("Content-Length") != "0");
}

// The answers httplib gives itself, before any handler runs (a malformed request line: 400; a
// request that broke a connection limit: 408 or 431), as problem+json like every other error.
// Responses that already have a body are left alone.
HttpResponse WireError(int status, const std::string& path, const ConnectionLimits& limits) {
  const ReadFailure failure = HttpServer::CurrentReadFailure();
  if (failure == ReadFailure::kDeadline || failure == ReadFailure::kIdle) {
    return ProblemResponse(408, "Request timeout",
                           failure == ReadFailure::kDeadline
                               ? "the request did not arrive within " + FormatNumber(limits.request_seconds) + " s"
                               : "the request paused for more than " + FormatNumber(limits.read_idle_seconds) + " s",
                           path);
  }
  if (failure == ReadFailure::kHeadTooLarge || failure == ReadFailure::kTooManyHeaderLines) {
    return ProblemResponse(431, "Request header fields too large",
                           "the request line and headers must fit in " + std::to_string(limits.max_head_bytes) +
                               " bytes and " + std::to_string(limits.max_header_lines) + " header lines",
                           path);
  }
  static const std::map<int, std::string> titles = {
      {400, "Bad request"}, {404, "Not found"}, {405, "Method not allowed"}, {408, "Request timeout"},
      {413, "Payload too large"}, {414, "URI too long"}, {416, "Range not satisfiable"},
      {431, "Request header fields too large"}, {500, "Internal error"}, {503, "Service unavailable"}};
  const auto title = titles.find(status);
  return ProblemResponse(status, title == titles.end() ? "Error" : title->second,
                         status == 413 ? "the request body is too large" : "the HTTP layer refused the request", path);
}

pid_t StartWorker(const ServeOptions& options) {
  // Everything exec needs is built before fork: the HTTP threads may hold the allocator's lock.
  const std::vector<std::string> args = {
      options.self_executable, "worker",
      "--cpu-seconds", std::to_string(static_cast<long long>(options.worker.cpu_seconds_per_job)),
      "--memory-mb", std::to_string(static_cast<long long>(options.worker.memory_bytes_per_job / 1e6)),
      "--lease-seconds", std::to_string(static_cast<long long>(options.worker.lease_seconds)),
      "--grace-seconds", std::to_string(static_cast<long long>(options.worker.grace_seconds)),
      "--max-db-mb", std::to_string(static_cast<long long>(options.worker.max_db_bytes >> 20))};
  // The store goes by environment, not argv: a PostgreSQL URL may hold a password, and argv is
  // visible to every user of the host (ps).
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "RLC_STORE=", 10) != 0 && std::strncmp(*e, "RLC_DB=", 7) != 0) env.emplace_back(*e);
  }
  env.push_back("RLC_STORE=" + options.store);
  std::vector<char*> argv, envp;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  const pid_t supervisor = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // A worker never outlives its supervisor (kill -9, OOM): it gets SIGTERM, finishes or re-queues
  // its job, and exits, instead of serving on as an orphan beside a restarted server's workers.
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() != supervisor) _exit(0);
  execve(options.self_executable.c_str(), argv.data(), envp.data());
  _exit(127);
}

// The worker processes of this server: started at once, restarted when one dies, stopped with it.
class WorkerPool {
 public:
  WorkerPool(const ServeOptions& options, int count) : options_(options) {
    for (int i = 0; i < count; ++i) Start();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  ~WorkerPool() { StopAll(); }

  // Restarts workers that die, until `stop` is set.
  void Supervise(const std::atomic<bool>& stop) {
    while (!stop) {
      int status = 0;
      const pid_t dead = waitpid(-1, &status, WNOHANG);
      if (dead > 0 && started_.count(dead)) {
        const double lived = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_[dead]).count();
        started_.erase(dead);
        std::cerr << "rlc serve: worker " << dead << " exited (status " << status << "); starting another\n";
        // A worker that dies at once (bad database, bad flags) must not spin the supervisor.
        if (lived < 2.0) std::this_thread::sleep_for(std::chrono::seconds(2));
        if (!stop) Start();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }

  void StopAll() {
    for (const auto& [pid, started] : started_) kill(pid, SIGTERM);
    for (const auto& [pid, started] : started_) waitpid(pid, nullptr, 0);
    started_.clear();
  }

 private:
  void Start() { started_[StartWorker(options_)] = std::chrono::steady_clock::now(); }

  const ServeOptions& options_;
  std::map<pid_t, std::chrono::steady_clock::time_point> started_;  // pid -> started
};

// httplib's own limits and headers, for what it still does itself (HttpServer applies the
// connection's deadline within each wait between two reads).
void ConfigureHttplib(HttpServer& server, const ServeOptions& options) {
  server.set_read_timeout(static_cast<time_t>(options.connections.read_idle_seconds), 0);
  server.set_write_timeout(static_cast<time_t>(options.connections.write_seconds), 0);
  server.set_keep_alive_max_count(static_cast<std::size_t>(options.connections.max_requests_per_connection));
  server.set_payload_max_length(options.limits.max_body_bytes + 1);
  // Without TCP_NODELAY, the body written after the headers waits for the client's delayed ACK:
  // about 40 ms per request on a kept-alive connection.
  server.set_tcp_nodelay(true);
  httplib::Headers security;
  for (const auto& [name, value] : SecurityHeaders()) security.emplace(name, value);
  server.set_default_headers(security);
}

// Every request goes to the API after the access policy let its head through; httplib's own
// errors become problem+json. `api` and `policy` must outlive the server.
void Route(HttpServer& server, const Api& api, const AccessPolicy& policy, const ConnectionLimits& connections) {
  const auto handler = [&api, &policy](const httplib::Request& req, httplib::Response& res) {
    HttpRequest request = FromHttplib(req);
    request.client = ClientOf(policy, request);
    CopyResponse(api.Handle(request), res);
  };
  // Every request's head is checked before httplib reads a body (AccessPolicy). A refusal leaves
  // an announced body unread, so the connection closes after it.
  const auto refuse = [&policy](const httplib::Request& req, httplib::Response& res) {
    const std::optional<HttpResponse> refusal = RefuseRequest(policy, FromHttplib(req));
    if (!refusal) return false;
    CopyResponse(*refusal, res);
    if (AnnouncesBody(req)) {
      res.set_header("Connection", "close");
      HttpServer::CloseAfterResponse();
    }
    return true;
  };
  server.set_expect_100_continue_handler([refuse](const httplib::Request& req, httplib::Response& res) {
    return refuse(req, res) ? res.status : 100;
  });
  // A POST without Content-Length or Transfer-Encoding (`curl -X POST .../cancel`) has no body
  // (RFC 9112 section 6.3), but httplib 0.11 would read it until the read timeout and then answer
  // 400. Such requests are handled here, before httplib reads a body, with an empty one.
  server.set_pre_routing_handler([handler, refuse](const httplib::Request& req, httplib::Response& res) {
    if (refuse(req, res)) return httplib::Server::HandlerResponse::Handled;
    const bool may_have_body = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
    if (!may_have_body || req.has_header("Content-Length") || req.has_header("Transfer-Encoding")) {
      return httplib::Server::HandlerResponse::Unhandled;
    }
    handler(req, res);
    return httplib::Server::HandlerResponse::Handled;
  });
  server.Get(".*", handler);
  server.Post(".*", handler);
  server.Delete(".*", handler);
  server.Put(".*", handler);
  server.Patch(".*", handler);
  server.set_error_handler(httplib::Server::HandlerWithResponse([connections](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    CopyResponse(WireError(res.status, req.path, connections), res);
    if (HttpServer::CurrentReadFailure() != ReadFailure::kNone) res.set_header("Connection", "close");
    return httplib::Server::HandlerResponse::Handled;
  }));
}

void StopOnSignals() {
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

}  // namespace

int RunServe(const ServeOptions& options) {
  if (!IsLoopback(options.bind) && options.token.empty()) {
    std::cerr << "rlc serve: refusing to bind to " << options.bind
              << " without a token (set --token or RLC_TOKEN, or bind to 127.0.0.1)\n";
    return 2;
  }
  if (!IsPostgresLocation(options.store)) {
    const std::filesystem::path db(options.store);
    if (db.has_parent_path()) std::filesystem::create_directories(db.parent_path());
  }
  const std::unique_ptr<JobStore> store = OpenJobStore(options.store, options.worker.max_db_bytes);
  const Api api(*store, options.limits, options.static_dir, &std::cerr);
  std::string reason;
  api.CheckStore(&reason);  // logs what is wrong; /readyz says it until the store is usable
  StopOnSignals();

  const int worker_count = options.workers > 0 ? options.workers
                                               : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  WorkerPool workers(options, worker_count);
  const AccessPolicy policy{AllowedHosts(options.bind, options.allowed_hosts), options.token,
                            options.limits.max_body_bytes};
  HttpServer server(options.connections);
  ConfigureHttplib(server, options);
  Route(server, api, policy, options.connections);
  if (!server.Bind(options.bind, options.port)) {
    std::cerr << "rlc serve: cannot bind " << options.bind << ":" << options.port << "\n";
    return 1;
  }
  std::cerr << "rlc serve: http://" << options.bind << ":" << options.port << " with " << worker_count
            << " workers, store " << DescribeLocation(options.store) << "\n";
  std::thread http([&server] { server.listen_after_bind(); });
  workers.Supervise(g_stop);
  std::cerr << "rlc serve: shutting down\n";
  server.stop();
  http.join();
  workers.StopAll();
  return 0;
}

}  // namespace rlc

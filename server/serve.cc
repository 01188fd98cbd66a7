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
#include <thread>
#include <vector>

#include <httplib.h>

#include "server/store/open_job_store.h"

extern char** environ;

namespace rlc {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

bool IsLoopback(const std::string& address) {
  return address == "127.0.0.1" || address == "localhost" || address == "::1" || address.rfind("127.", 0) == 0;
}

// Constant-time comparison: the time taken does not depend on where the strings differ.
bool SameToken(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = std::max(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? a[i] : 0;
    const unsigned char y = i < b.size() ? b[i] : 0;
    diff |= x ^ y;
  }
  return diff == 0;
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
  return r;
}

pid_t StartWorker(const ServeOptions& options) {
  // Everything exec needs is built before fork: the HTTP threads may hold the allocator's lock.
  const std::vector<std::string> args = {
      options.self_executable, "worker",
      "--cpu-seconds", std::to_string(static_cast<long long>(options.worker.cpu_seconds_per_job)),
      "--memory-mb", std::to_string(static_cast<long long>(options.worker.memory_bytes_per_job / 1e6)),
      "--lease-seconds", std::to_string(static_cast<long long>(options.worker.lease_seconds)),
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
  const Api api(*store, options.limits, options.static_dir);

  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);

  const int worker_count = options.workers > 0 ? options.workers
                                               : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::map<pid_t, std::chrono::steady_clock::time_point> workers;  // pid -> started
  for (int i = 0; i < worker_count; ++i) workers[StartWorker(options)] = std::chrono::steady_clock::now();

  httplib::Server server;
  server.set_payload_max_length(options.limits.max_body_bytes + 1);
  server.set_read_timeout(10, 0);
  server.set_write_timeout(30, 0);
  server.set_keep_alive_max_count(100);
  // Without TCP_NODELAY, the body written after the headers waits for the client's delayed ACK:
  // about 40 ms per request on a kept-alive connection.
  server.set_tcp_nodelay(true);
  const std::string token = options.token;
  const auto handler = [&api, token](const httplib::Request& req, httplib::Response& res) {
    HttpResponse out;
    // The viewer's files are public (they hold no data) so that a browser can load the page and
    // then send the token with its API calls; every API route but /healthz needs the token.
    const bool public_file = (req.method == "GET" || req.method == "HEAD") && req.path.rfind("/api/", 0) != 0 &&
                             req.path != "/readyz";
    if (!token.empty() && !Api::IsPublicRoute(req.path) && !public_file) {
      const std::string given = req.get_header_value("Authorization");
      if (!SameToken(given, "Bearer " + token)) {
        out.status = 401;
        out.content_type = "application/problem+json";
        out.body = R"({"type":"about:blank","title":"Unauthorized","status":401,"detail":"this server needs Authorization: Bearer <token>"})";
        out.headers.emplace_back("WWW-Authenticate", "Bearer");
      } else {
        out = api.Handle(FromHttplib(req));
      }
    } else {
      out = api.Handle(FromHttplib(req));
    }
    res.status = out.status;
    for (const auto& [k, v] : out.headers) res.set_header(k, v);
    if (!out.content_type.empty()) res.set_content(out.body, out.content_type.c_str());
  };
  // A POST without Content-Length or Transfer-Encoding (`curl -X POST .../cancel`) has no body
  // (RFC 9112 section 6.3), but httplib 0.11 would read it until the read timeout and then answer
  // 400. Such requests are handled here, before httplib reads a body, with an empty one.
  server.set_pre_routing_handler([handler](const httplib::Request& req, httplib::Response& res) {
    const bool may_have_body = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
    if (!may_have_body || req.has_header("Content-Length") || req.has_header("Transfer-Encoding")) {
      return httplib::Server::HandlerResponse::Unhandled;
    }
    handler(req, res);
    return httplib::Server::HandlerResponse::Handled;
  });
  for (const char* pattern : {".*"}) {
    server.Get(pattern, handler);
    server.Post(pattern, handler);
    server.Delete(pattern, handler);
    server.Put(pattern, handler);
    server.Patch(pattern, handler);
  }
  server.set_payload_max_length(options.limits.max_body_bytes + 1);
  // Errors that httplib answers itself, before any handler runs (a body above the payload limit:
  // 413; a malformed request line: 400; ...), come without a body: give them the same RFC 9457
  // problem+json as every other error. Responses that already have a body are left alone.
  server.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    static const std::map<int, std::string> titles = {
        {400, "Bad request"}, {404, "Not found"}, {405, "Method not allowed"}, {408, "Request timeout"},
        {413, "Payload too large"}, {414, "URI too long"}, {416, "Range not satisfiable"},
        {431, "Request header fields too large"}, {500, "Internal error"}, {503, "Service unavailable"}};
    const auto title = titles.find(res.status);
    const nlohmann::json body = {{"type", "about:blank"},
                                 {"title", title == titles.end() ? "Error" : title->second},
                                 {"status", res.status},
                                 {"detail", res.status == 413 ? "the request body is too large"
                                                              : "the HTTP layer refused the request"},
                                 {"instance", req.path}};
    res.set_content(body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), "application/problem+json");
    return httplib::Server::HandlerResponse::Handled;
  }));
  if (!server.bind_to_port(options.bind, options.port)) {
    std::cerr << "rlc serve: cannot bind " << options.bind << ":" << options.port << "\n";
    g_stop = true;
    for (const auto& [pid, started] : workers) kill(pid, SIGTERM);
    for (const auto& [pid, started] : workers) waitpid(pid, nullptr, 0);
    return 1;
  }
  std::cerr << "rlc serve: http://" << options.bind << ":" << options.port << " with " << worker_count
            << " workers, store " << DescribeLocation(options.store) << "\n";
  std::thread http([&server] { server.listen_after_bind(); });

  // Supervise: restart workers that die, until asked to stop.
  while (!g_stop) {
    int status = 0;
    const pid_t dead = waitpid(-1, &status, WNOHANG);
    if (dead > 0 && workers.count(dead)) {
      const double lived = std::chrono::duration<double>(std::chrono::steady_clock::now() - workers[dead]).count();
      workers.erase(dead);
      std::cerr << "rlc serve: worker " << dead << " exited (status " << status << "); starting another\n";
      // A worker that dies at once (bad database, bad flags) must not spin the supervisor.
      if (lived < 2.0) std::this_thread::sleep_for(std::chrono::seconds(2));
      if (!g_stop) workers[StartWorker(options)] = std::chrono::steady_clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::cerr << "rlc serve: shutting down\n";
  server.stop();
  http.join();
  for (const auto& [pid, started] : workers) kill(pid, SIGTERM);
  for (const auto& [pid, started] : workers) waitpid(pid, nullptr, 0);
  return 0;
}

}  // namespace rlc

// The service end to end: the real `rlc serve` binary on a free loopback port, a real database
// file in a temporary directory and real worker processes, driven over HTTP (cpp-httplib's client
// and raw sockets). ServiceTest runs in the normal suite (a small solve, a simulation and the same
// through `rlc solve` / `rlc simulate`; errors the HTTP layer answers itself; flags and the token);
// ServiceSlowTest (label "slow") cancels a running solve, kills a worker with SIGKILL, stops and
// restarts the server with jobs in flight (also one that outlasts the grace period), submits 20
// solves at once, kills the server itself, and drains a queue with a stand-alone `rlc worker`.
//
// Every process a test starts runs in a process group of its own and is killed with its group
// when the test ends, also on failure.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sqlite3.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "common/sanitizers.h"
#include "postgres_support.h"
#include "service_support.h"

extern char** environ;

namespace rlc {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_support::PaperProblem;
using test_support::ReadText;
using test_support::DistinctSmallProblem;
using test_support::SmallProblem;
using test_support::WriteText;
using TempDir = test_support::TempDir;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}
void Sleep(double seconds) { std::this_thread::sleep_for(std::chrono::duration<double>(seconds)); }


json ReadJson(const fs::path& path) { return json::parse(ReadText(path)); }

int CountOf(const std::string& text, const std::string& part) {
  int n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + part.size())) ++n;
  return n;
}


// The paper's example made small (about 1-2 s): 20 knots, 3 terrain samples.

// ------------------------------------------------------------------------------------------------
// /proc.

struct ProcStat {
  pid_t pid = 0, ppid = 0, pgid = 0;
  char state = '?';
};

std::optional<ProcStat> ReadStat(pid_t pid) {
  const std::string text = ReadText("/proc/" + std::to_string(pid) + "/stat");
  const std::size_t close = text.rfind(')');  // the command name may hold spaces and parentheses
  if (close == std::string::npos) return std::nullopt;
  std::istringstream rest(text.substr(close + 2));
  ProcStat s;
  s.pid = pid;
  rest >> s.state >> s.ppid >> s.pgid;
  if (!rest) return std::nullopt;
  return s;
}

std::vector<ProcStat> AllProcesses() {
  std::vector<ProcStat> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    if (auto s = ReadStat(static_cast<pid_t>(std::stol(name)))) out.push_back(*s);
  }
  return out;
}

std::vector<pid_t> ChildrenOf(pid_t parent) {
  std::vector<pid_t> out;
  for (const ProcStat& s : AllProcesses()) {
    if (s.ppid == parent && s.state != 'Z') out.push_back(s.pid);
  }
  return out;
}

std::string Cmdline(pid_t pid) {
  std::string text = ReadText("/proc/" + std::to_string(pid) + "/cmdline");
  std::replace(text.begin(), text.end(), '\0', ' ');
  return text;
}

bool Alive(pid_t pid) {
  const auto s = ReadStat(pid);
  return s && s->state != 'Z';
}

// The worker processes of a `rlc serve`: its children whose command line says "worker".
std::vector<pid_t> WorkersOf(pid_t serve) {
  std::vector<pid_t> out;
  for (pid_t child : ChildrenOf(serve)) {
    if (Cmdline(child).find(" worker ") != std::string::npos) out.push_back(child);
  }
  return out;
}

// The same once `count` of them run (or after 20 s): the server answers before its workers have
// started, and a forked child shows its parent's command line until it execs (seen in CI: none
// 65 ms after the server answered).
std::vector<pid_t> StartedWorkersOf(pid_t serve, std::size_t count) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<pid_t> workers = WorkersOf(serve);
  while (workers.size() != count && std::chrono::steady_clock::now() - start < std::chrono::seconds(20)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    workers = WorkersOf(serve);
  }
  return workers;
}

// ------------------------------------------------------------------------------------------------
// Processes.

// A child process in a process group of its own, with stdout and stderr in files. The destructor
// kills the group (the server, its workers and their job processes) and reaps the child.
class Process {
 public:
  Process(const std::vector<std::string>& args, const fs::path& out, const fs::path& err,
          const std::map<std::string, std::string>& extra_env = {})
      : out_(out), err_(err) {
    // Everything exec needs is built before fork.
    std::vector<std::string> env;
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::strncmp(*e, "RLC_", 4) != 0) env.emplace_back(*e);  // no configuration leaks in
    }
    for (const auto& [k, v] : extra_env) env.push_back(k + "=" + v);
    std::vector<char*> argv, envp;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    for (const std::string& e : env) envp.push_back(const_cast<char*>(e.c_str()));
    envp.push_back(nullptr);
    const int out_fd = open(out.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    const int err_fd = open(err.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      setpgid(0, 0);
      prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the test
      if (getppid() != parent) _exit(126);
      dup2(out_fd, 1);
      dup2(err_fd, 2);
      execve(argv[0], argv.data(), envp.data());
      _exit(127);
    }
    setpgid(pid_, pid_);  // also from here, so that the group exists when the constructor returns
    close(out_fd);
    close(err_fd);
  }
  ~Process() {
    if (!reaped_) {
      killpg(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
      reaped_ = true;
    }
    // Anything of the group that outlived its leader (orphaned workers), by pid.
    for (const ProcStat& s : AllProcesses()) {
      if (s.pgid == pid_ && s.pid != pid_) kill(s.pid, SIGKILL);
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  void Signal(int sig) const {
    if (!reaped_) kill(pid_, sig);
  }
  bool Running() {
    Poll();
    return !reaped_;
  }
  // The wait status once the process ended within `timeout` seconds, else nullopt.
  std::optional<int> Wait(double timeout) {
    const auto start = Clock::now();
    while (!reaped_ && SecondsSince(start) < timeout) {
      Poll();
      if (!reaped_) Sleep(0.02);
    }
    if (!reaped_) return std::nullopt;
    return status_;
  }
  std::string Stdout() const { return ReadText(out_); }
  std::string Stderr() const { return ReadText(err_); }

 private:
  void Poll() {
    if (reaped_) return;
    if (waitpid(pid_, &status_, WNOHANG) == pid_) reaped_ = true;
  }

  fs::path out_, err_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

std::string DescribeStatus(int status) {
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

// Runs a command to its end (at most `timeout` seconds); returns its exit code, -1 on a signal or
// a timeout.
struct CommandResult {
  int code = -1;
  std::string out, err;
};
CommandResult RunCommand(const std::vector<std::string>& args, const fs::path& dir, const std::string& name,
                         double timeout = 120) {
  Process p(args, dir / (name + ".out"), dir / (name + ".err"));
  const std::optional<int> status = p.Wait(timeout);
  CommandResult r;
  r.out = p.Stdout();
  r.err = p.Stderr();
  if (status && WIFEXITED(*status)) r.code = WEXITSTATUS(*status);
  return r;
}

// A port nobody listens on now, from the OS.
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    close(fd);
    throw std::runtime_error("cannot bind a free port");
  }
  socklen_t length = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length);
  close(fd);
  return ntohs(addr.sin_port);
}

// One HTTP/1.1 request over a fresh loopback connection, as raw text; the whole answer.
std::string RawHttp(int port, const std::string& request) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  timeval timeout{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(port));
  std::string answer;
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
    for (std::size_t sent = 0; sent < request.size();) {
      const ssize_t n = send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) break;
      sent += static_cast<std::size_t>(n);
    }
    char buffer[8192];
    for (ssize_t n; (n = recv(fd, buffer, sizeof buffer, 0)) > 0;) answer.append(buffer, static_cast<std::size_t>(n));
  }
  close(fd);
  return answer;
}

struct RawAnswer {
  int status = 0;
  std::string head, body;
};
RawAnswer ParseRaw(const std::string& text) {
  RawAnswer a;
  const std::size_t end = text.find("\r\n\r\n");
  a.head = text.substr(0, end);
  if (end != std::string::npos) a.body = text.substr(end + 4);
  if (text.rfind("HTTP/1.1 ", 0) == 0) a.status = std::stoi(text.substr(9, 3));
  return a;
}

// ------------------------------------------------------------------------------------------------
// The server.

struct Reply {
  int status = 0;  // 0: no answer
  std::string body;
  httplib::Headers headers;
  json Json() const { return json::parse(body, nullptr, false); }
  std::string Header(const std::string& name) const {
    const auto it = headers.find(name);
    return it == headers.end() ? std::string() : it->second;
  }
};

class Client {
 public:
  explicit Client(int port, std::string token = "") : client_("127.0.0.1", port), token_(std::move(token)) {
    client_.set_connection_timeout(5, 0);
    client_.set_read_timeout(60, 0);
    client_.set_write_timeout(60, 0);
  }
  Reply Get(const std::string& path, httplib::Headers headers = {}) { return Wrap(client_.Get(path, With(headers))); }
  Reply Post(const std::string& path, const std::string& body, httplib::Headers headers = {}) {
    return Wrap(client_.Post(path, With(headers), body, "application/json"));
  }
  Reply Delete(const std::string& path, httplib::Headers headers = {}) { return Wrap(client_.Delete(path, With(headers))); }
  Reply Send(const std::string& method, const std::string& path, httplib::Headers headers, const std::string& body = "") {
    if (method == "GET") return Get(path, headers);
    if (method == "POST") return Post(path, body.empty() ? "{}" : body, headers);
    if (method == "DELETE") return Delete(path, headers);
    return Wrap(client_.Put(path, With(headers), body, "application/json"));
  }

 private:
  httplib::Headers With(httplib::Headers headers) const {
    if (!token_.empty() && !headers.count("Authorization")) headers.emplace("Authorization", "Bearer " + token_);
    return headers;
  }
  static Reply Wrap(const httplib::Result& result) {
    Reply r;
    if (!result) return r;
    r.status = result->status;
    r.body = result->body;
    r.headers = result->headers;
    return r;
  }

  httplib::Client client_;
  std::string token_;
};

// `rlc serve` on a free loopback port over dir/rlc.db (or the given store, e.g. a postgres://
// URL), ready when the constructor returns.
class Server {
 public:
  Server(const fs::path& dir, const std::vector<std::string>& flags, std::string token = "", std::string store = "")
      : dir_(dir), db_(store.empty() ? (dir / "rlc.db").string() : store), token_(std::move(token)) {
    for (int attempt = 0; attempt < 3 && !process_; ++attempt) {
      port_ = FreePort();
      std::vector<std::string> args = {RLC_BINARY, "serve", "--bind", "127.0.0.1", "--port", std::to_string(port_),
                                       "--store", db_, "--static", (dir / "static").string()};
      args.insert(args.end(), flags.begin(), flags.end());
      if (!token_.empty()) args.insert(args.end(), {"--token", token_});
      process_ = std::make_unique<Process>(args, dir / "serve.out", dir / "serve.err");
      const auto start = Clock::now();
      bool ready = false;
      while (SecondsSince(start) < 20 && process_->Running()) {
        if (Client(port_).Get("/healthz").status == 200) {
          ready = true;
          break;
        }
        Sleep(0.05);
      }
      if (!ready) process_.reset();  // the port was taken meanwhile, or the server failed: again
    }
    if (!process_) throw std::runtime_error("rlc serve did not start: " + ReadText(dir / "serve.err"));
  }

  int port() const { return port_; }
  const std::string& db() const { return db_; }
  pid_t pid() const { return process_->pid(); }
  Process& process() { return *process_; }
  Client client() const { return Client(port_, token_); }
  std::string Log() const { return ReadText(dir_ / "serve.err"); }

  // SIGTERM; the wait status once it exited (nullopt after `timeout` seconds).
  std::optional<int> Stop(double timeout = 60) {
    process_->Signal(SIGTERM);
    return process_->Wait(timeout);
  }

 private:
  fs::path dir_;
  std::string db_;
  std::string token_;
  int port_ = 0;
  std::unique_ptr<Process> process_;
};

bool IsFinal(const std::string& state) {
  return state == "succeeded" || state == "failed" || state == "cancelled";
}

// Polls a job's status until `done` holds (or `timeout` seconds); every status seen goes to `seen`.
json WaitForJob(Client& client, const std::string& path, const std::function<bool(const json&)>& done,
                double timeout, std::vector<json>* seen = nullptr, double poll = 0.05) {
  const auto start = Clock::now();
  json status;
  while (SecondsSince(start) < timeout) {
    const Reply r = client.Get(path);
    if (r.status == 200) {
      status = r.Json();
      if (seen) seen->push_back(status);
      if (done(status)) return status;
    }
    Sleep(poll);
  }
  ADD_FAILURE() << "timed out after " << timeout << " s waiting for " << path << "; last status " << status.dump();
  return status;
}

json WaitUntilFinal(Client& client, const std::string& path, double timeout, std::vector<json>* seen = nullptr) {
  return WaitForJob(client, path, [](const json& s) { return IsFinal(s.value("state", "")); }, timeout, seen);
}

std::string Submit(Client& client, const json& problem, httplib::Headers headers = {}) {
  const Reply r = client.Post("/api/v1/solves", problem.dump(), headers);
  EXPECT_EQ(r.status, 202) << r.body;
  const json job = r.Json();
  const std::string id = job.is_object() ? job.value("id", "") : "";
  EXPECT_EQ(r.Header("Location"), "/api/v1/solves/" + id);
  return id;
}

// Read-only queries on the database file, beside the running processes.
class Db {
 public:
  explicit Db(const std::string& path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
      ADD_FAILURE() << "cannot open " << path;
    }
    sqlite3_busy_timeout(db_, 5000);
  }
  ~Db() { sqlite3_close(db_); }
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  // Rows of text columns.
  std::vector<std::vector<std::string>> Query(const std::string& sql) {
    std::vector<std::vector<std::string>> rows;
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db_);
      return rows;
    }
    while (sqlite3_step(stmt) == SQLITE_ROW) {
      std::vector<std::string> row;
      for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
        const unsigned char* text = sqlite3_column_text(stmt, c);
        row.emplace_back(text ? reinterpret_cast<const char*>(text) : "NULL");
      }
      rows.push_back(std::move(row));
    }
    sqlite3_finalize(stmt);
    return rows;
  }
  std::map<std::string, std::string> StateById() {
    std::map<std::string, std::string> out;
    for (const auto& row : Query("SELECT id, state FROM jobs")) out[row[0]] = row[1];
    return out;
  }

 private:
  sqlite3* db_ = nullptr;
};

double RelativeDifference(double a, double b) { return std::fabs(a - b) / std::max({std::fabs(a), std::fabs(b), 1e-300}); }

// ------------------------------------------------------------------------------------------------
// In the normal suite.

TEST(ServiceTest, SolveSimulateAndPhaseDataAgreeWithTheCli) {
  TempDir dir;
  WriteText(dir.path() / "static" / "index.html", "<!doctype html><title>rlc</title>\n");
  Server server(dir.path(), {"--workers", "1"});
  Client client = server.client();
  const json problem = SmallProblem();

  // Submit and follow the progress to the end.
  const std::string id = Submit(client, problem);
  ASSERT_FALSE(id.empty());
  std::vector<json> seen;
  const json done = WaitUntilFinal(client, "/api/v1/solves/" + id, 120, &seen);
  ASSERT_EQ(done.value("state", ""), "succeeded") << done.dump() << "\n" << client.Get("/api/v1/solves/" + id + "/log").body;
  EXPECT_EQ(done.at("attempts"), 1);
  int last_iteration = -1, running_with_progress = 0;
  for (const json& s : seen) {
    if (s.at("progress").is_null()) continue;
    const int iteration = s.at("progress").at("iteration");
    EXPECT_GE(iteration, last_iteration) << "progress went back";
    last_iteration = iteration;
    if (s.at("state") == "running") ++running_with_progress;
  }
  EXPECT_GT(running_with_progress, 0) << "no live progress seen in " << seen.size() << " polls";
  const Reply progress = client.Get("/api/v1/solves/" + id + "/progress");
  ASSERT_EQ(progress.status, 200);
  const json iterations = progress.Json().at("iterations");
  ASSERT_FALSE(iterations.empty());
  EXPECT_EQ(iterations.back().at("iteration"), done.at("progress").at("iteration"));

  // The result, its phase data and its log.
  const Reply result_reply = client.Get("/api/v1/solves/" + id + "/result");
  ASSERT_EQ(result_reply.status, 200);
  const json result = result_reply.Json();
  EXPECT_EQ(result.at("status"), "solved");
  EXPECT_EQ(result.at("problem"), problem);
  EXPECT_EQ(result.at("objective_value").get<double>(), done.at("objective_value").get<double>());
  EXPECT_EQ(result.at("tape").at("t").size(), 21u);

  const Reply phase_reply = client.Get("/api/v1/solves/" + id + "/phase");
  ASSERT_EQ(phase_reply.status, 200);
  const json phase = phase_reply.Json();
  EXPECT_EQ(phase.at("model"), "compass_gait");
  EXPECT_EQ(phase.at("terrain_unit"), "deg");
  ASSERT_EQ(phase.at("pairs").size(), 2u);
  const json& samples = result.at("samples");
  for (std::size_t i = 0; i < 2; ++i) {
    const json& pair = phase.at("pairs")[i];
    ASSERT_EQ(pair.at("pre_impact").size(), samples.size());
    ASSERT_EQ(pair.at("post_impact").size(), samples.size());
    ASSERT_EQ(pair.at("projected").size(), samples.size());
    EXPECT_EQ(pair.at("nominal").at("x").size(), pair.at("nominal").at("y").size());
    for (std::size_t n = 0; n < samples.size(); ++n) {
      EXPECT_EQ(pair.at("pre_impact")[n].at("x"), samples[n].at("pre_impact_state")[i]);
      EXPECT_EQ(pair.at("pre_impact")[n].at("y"), samples[n].at("pre_impact_state")[i + 2]);
      EXPECT_EQ(pair.at("post_impact")[n].at("x"), samples[n].at("post_impact_state")[i]);
      EXPECT_EQ(pair.at("projected")[n].at("x"),
                result.at("tape").at("x")[samples[n].at("projected_knot").get<std::size_t>()][i]);
    }
  }
  const Reply log = client.Get("/api/v1/solves/" + id + "/log");
  EXPECT_EQ(log.status, 200);
  EXPECT_EQ(CountOf(log.body, "solved: objective"), 1) << log.body;

  // A simulation of the stored result.
  const json request = {{"solve_id", id}, {"walkers", 4}, {"steps", 10}, {"seed", 3}};
  const Reply submitted = client.Post("/api/v1/simulations", request.dump());
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string sim = submitted.Json().at("id");
  EXPECT_EQ(submitted.Header("Location"), "/api/v1/simulations/" + sim);
  const json sim_done = WaitUntilFinal(client, "/api/v1/simulations/" + sim, 60);
  ASSERT_EQ(sim_done.value("state", ""), "succeeded") << sim_done.dump();
  EXPECT_EQ(sim_done.at("solve_id"), id);
  const json simulation = client.Get("/api/v1/simulations/" + sim + "/result").Json();
  EXPECT_EQ(simulation.at("reference"), "result");
  EXPECT_EQ(simulation.at("walker_count"), 4);

  // The same through the command line.
  WriteText(dir.path() / "problem.json", problem.dump());
  const CommandResult solve = RunCommand({RLC_BINARY, "solve", (dir.path() / "problem.json").string(), "-o",
                                          (dir.path() / "cli_result.json").string()},
                                         dir.path(), "cli_solve");
  ASSERT_EQ(solve.code, 0) << solve.err;
  const json cli = ReadJson(dir.path() / "cli_result.json");
  EXPECT_LE(RelativeDifference(cli.at("objective_value"), result.at("objective_value")), 1e-9)
      << cli.at("objective_value") << " vs " << result.at("objective_value");
  EXPECT_EQ(cli.at("solver").at("iterations"), result.at("solver").at("iterations"));
  EXPECT_EQ(cli.at("tape").at("t").size(), result.at("tape").at("t").size());
  EXPECT_EQ(cli.at("problem"), result.at("problem"));
  const CommandResult simulate = RunCommand({RLC_BINARY, "simulate", (dir.path() / "cli_result.json").string(), "--walkers",
                                             "4", "--steps", "10", "--seed", "3"},
                                            dir.path(), "cli_simulate");
  ASSERT_EQ(simulate.code, 0) << simulate.err;
  const json cli_simulation = json::parse(simulate.out);
  EXPECT_EQ(cli_simulation.at("mean_steps"), simulation.at("mean_steps"));
  EXPECT_EQ(cli_simulation.at("survivors"), simulation.at("survivors"));
  // What computed them: the same rlc as the command line's, recorded in both results and at the
  // start of the job's log.
  const json rlc = cli.at("rlc");
  EXPECT_FALSE(rlc.at("commit").get<std::string>().empty());
  EXPECT_EQ(result.at("rlc"), rlc);
  EXPECT_EQ(simulation.at("rlc"), rlc);
  EXPECT_EQ(cli_simulation.at("rlc"), rlc);
  EXPECT_EQ(log.body.rfind("rlc " + rlc.at("version").get<std::string>() + ", source commit " +
                               rlc.at("commit").get<std::string>() + ", worker ",
                           0),
            0u)
      << log.body;
  ASSERT_EQ(cli_simulation.at("walkers").size(), simulation.at("walkers").size());
  for (std::size_t w = 0; w < simulation.at("walkers").size(); ++w) {
    EXPECT_EQ(cli_simulation.at("walkers")[w].at("steps"), simulation.at("walkers")[w].at("steps"));
  }

  // A warm start from the stored result is accepted and converges.
  json warm = problem;
  warm["initial_guess"] = {{"type", "result"}, {"result", result}};
  const std::string warm_id = Submit(client, warm);
  const json warm_done = WaitUntilFinal(client, "/api/v1/solves/" + warm_id, 120);
  EXPECT_EQ(warm_done.value("state", ""), "succeeded") << warm_done.dump();
  EXPECT_LE(RelativeDifference(warm_done.at("objective_value"), result.at("objective_value")), 1e-4);

  const std::optional<int> stopped = server.Stop();
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(DescribeStatus(*stopped), "exit 0") << server.Log();
}

TEST(ServiceTest, WireLevelErrorsAreProblemJsonAndStaticFilesStayInside) {
  TempDir dir;
  WriteText(dir.path() / "static" / "index.html", "<!doctype html><title>rlc viewer</title>\n");
  WriteText(dir.path() / "secret.txt", "TOPSECRET\n");
  Server server(dir.path(), {"--workers", "1"});

  RawAnswer a = ParseRaw(RawHttp(server.port(), "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
  EXPECT_EQ(a.status, 200) << a.head;
  EXPECT_EQ(a.body, "<!doctype html><title>rlc viewer</title>\n");
  a = ParseRaw(RawHttp(server.port(), "HEAD /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
  EXPECT_EQ(a.status, 200) << a.head;
  EXPECT_TRUE(a.body.empty());

  for (const char* target : {"/../secret.txt", "/%2e%2e/secret.txt", "/a/../../secret.txt", "/..%5csecret.txt",
                             "/%2F..%2Fsecret.txt", "/static/../../secret.txt", "/..%2f..%2fsecret.txt"}) {
    SCOPED_TRACE(target);
    a = ParseRaw(RawHttp(server.port(), std::string("GET ") + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
    EXPECT_TRUE(a.status == 404 || a.status == 400) << a.head;
    EXPECT_EQ(a.body.find("TOPSECRET"), std::string::npos);
  }

  // A body well above the limit (4 MiB) is refused by the HTTP layer before any handler sees it:
  // still problem+json.
  const std::string big(5000000, ' ');
  a = ParseRaw(RawHttp(server.port(), "POST /api/v1/solves HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n"
                                      "Content-Type: application/json\r\nContent-Length: " +
                                          std::to_string(big.size()) + "\r\n\r\n" + big));
  EXPECT_EQ(a.status, 413) << a.head;
  EXPECT_NE(a.head.find("application/problem+json"), std::string::npos) << a.head;
  const json problem = json::parse(a.body, nullptr, false);
  ASSERT_TRUE(problem.is_object()) << a.body;
  EXPECT_EQ(problem.value("status", 0), 413);
  EXPECT_FALSE(problem.value("title", "").empty());

  // A POST without a body and without Content-Length (`curl -X POST .../cancel`) is answered at
  // once, as a POST with an empty body.
  Client submitter = server.client();
  const std::string id = Submit(submitter, SmallProblem());
  const auto sent = Clock::now();
  a = ParseRaw(RawHttp(server.port(), "POST /api/v1/solves/" + id + "/cancel HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
  EXPECT_EQ(a.status, 202) << a.head << a.body;
  EXPECT_LT(SecondsSince(sent), 5.0) << "the server waited for a body that was never announced";
  EXPECT_EQ(WaitUntilFinal(submitter, "/api/v1/solves/" + id, 30).value("state", ""), "cancelled");
  a = ParseRaw(RawHttp(server.port(), "POST /api/v1/solves HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
  EXPECT_EQ(a.status, 422) << a.head << a.body;
  EXPECT_NE(a.body.find("is empty"), std::string::npos) << a.body;

  // Malformed JSON over the wire: 400 problem+json naming the document.
  Client client = server.client();
  const Reply bad = client.Post("/api/v1/solves", "{\"model\":");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(bad.Header("Content-Type"), "application/problem+json");
  EXPECT_EQ(client.Get("/api/v1/solves").Json().at("items").size(), 1u);  // the cancelled one only
}

TEST(ServiceTest, RefusesANonLoopbackAddressWithoutAToken) {
  TempDir dir;
  for (const std::vector<std::string>& flags : {std::vector<std::string>{"--bind", "0.0.0.0"},
                                                std::vector<std::string>{"--bind", "192.0.2.1"},
                                                std::vector<std::string>{"--bind", "::"}}) {
    SCOPED_TRACE(flags[1]);
    std::vector<std::string> args = {RLC_BINARY, "serve", "--port", std::to_string(FreePort()), "--db",
                                     (dir.path() / "db" / "rlc.db").string(), "--workers", "1"};
    args.insert(args.end(), flags.begin(), flags.end());
    const CommandResult r = RunCommand(args, dir.path(), "serve_refused", 20);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("token"), std::string::npos) << r.err;
  }
  // The same from the environment.
  Process p({RLC_BINARY, "serve", "--port", std::to_string(FreePort()), "--db", (dir.path() / "db" / "rlc.db").string()},
            dir.path() / "env.out", dir.path() / "env.err", {{"RLC_BIND", "0.0.0.0"}});
  const std::optional<int> status = p.Wait(20);
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(DescribeStatus(*status), "exit 2") << p.Stderr();
  EXPECT_FALSE(fs::exists(dir.path() / "db")) << "nothing is created before the refusal";
}

TEST(ServiceTest, WithATokenEveryRouteButHealthzNeedsIt) {
  TempDir dir;
  WriteText(dir.path() / "static" / "index.html", "<!doctype html>\n");
  const std::string token = "s3cret-token";
  Server server(dir.path(), {"--workers", "1"}, token);
  Client authorized = server.client();
  const Reply openapi = authorized.Get("/api/v1/openapi.json");
  ASSERT_EQ(openapi.status, 200) << openapi.body;

  Client anonymous(server.port());
  // The viewer's static files are public, so that a browser can load the page and then send the
  // token with its API calls; they hold no data.
  for (const std::string path : {"/", "/index.html"}) {
    EXPECT_EQ(anonymous.Get(path).status, 200) << path;
  }
  EXPECT_EQ(anonymous.Get("/nothing").status, 404);
  std::vector<std::pair<std::string, std::string>> routes = {{"GET", "/readyz"}, {"POST", "/"}};
  const json document = openapi.Json();  // alive for the loop (a temporary's member would not be)
  for (const auto& [path, item] : document.at("paths").items()) {
    for (const auto& [method, op] : item.items()) {
      std::string upper = method;
      for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      std::string target = path;
      if (const std::size_t at = target.find("{id}"); at != std::string::npos) target.replace(at, 4, "0123456789abcdef");
      routes.emplace_back(upper, target);
    }
  }
  for (const auto& [method, path] : routes) {
    SCOPED_TRACE(method + " " + path);
    const Reply none = anonymous.Send(method, path, {});
    if (path == "/healthz") {
      EXPECT_EQ(none.status, 200);
      continue;
    }
    EXPECT_EQ(none.status, 401) << none.body;
    EXPECT_EQ(none.Header("WWW-Authenticate"), "Bearer");
    EXPECT_EQ(none.Header("Content-Type"), "application/problem+json");
    for (const std::string& wrong :
         std::vector<std::string>{"Bearer nope", "Bearer " + token + "x", token, "Basic " + token, "Bearer", ""}) {
      EXPECT_EQ(anonymous.Send(method, path, {{"Authorization", wrong}}).status, 401) << wrong;
    }
    const Reply with = anonymous.Send(method, path, {{"Authorization", "Bearer " + token}});
    EXPECT_NE(with.status, 401) << with.body;
    EXPECT_NE(with.status, 0);
  }
  // Nothing was submitted by any of it ("{}" is not a problem).
  EXPECT_EQ(authorized.Get("/api/v1/solves").Json().at("items").size(), 0u);
}

TEST(ServiceTest, ReadsAreAnsweredDuringABurstOfSubmissionsAndTheQueueLimitHolds) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1", "--max-queued", "5"});
  json quick = SmallProblem();
  quick["solver"]["max_iterations"] = 1;  // each job ends (failed, iteration limit) at once
  std::atomic<bool> done{false};
  std::mutex mutex;
  std::map<int, int> submit_status;
  std::vector<std::string> retry_after;
  std::vector<std::thread> submitters;
  for (int t = 0; t < 6; ++t) {
    submitters.emplace_back([&] {
      Client client = server.client();
      for (int i = 0; i < 15; ++i) {
        const Reply r = client.Post("/api/v1/solves", quick.dump());
        std::lock_guard lock(mutex);
        ++submit_status[r.status];
        if (r.status == 429) retry_after.push_back(r.Header("Retry-After"));
      }
    });
  }
  // Meanwhile every read is answered.
  int reads = 0, read_failures = 0;
  std::string last_failure;
  std::thread reader([&] {
    Client client = server.client();
    while (!done) {
      for (const char* path : {"/api/v1/solves?limit=10", "/healthz", "/readyz", "/api/v1/models"}) {
        const Reply r = client.Get(path);
        ++reads;
        if (r.status != 200) {
          ++read_failures;
          last_failure = std::string(path) + " -> " + std::to_string(r.status) + " " + r.body;
        }
      }
    }
  });
  for (std::thread& t : submitters) t.join();
  done = true;
  reader.join();
  EXPECT_EQ(read_failures, 0) << last_failure;
  EXPECT_GT(reads, 0);
  EXPECT_GT(submit_status[202], 0);
  EXPECT_GT(submit_status[429], 0) << "90 submissions at once never met the limit of 5";
  EXPECT_EQ(submit_status[202] + submit_status[429], 90) << "other answers than 202 and 429";
  for (const std::string& value : retry_after) EXPECT_FALSE(value.empty());
  // Never more than the limit queued, whatever the interleaving.
  Db db(server.db());
  EXPECT_LE(std::stoi(db.Query("SELECT COUNT(*) FROM jobs WHERE state = 'queued'")[0][0]), 5);
  EXPECT_EQ(std::stoi(db.Query("SELECT COUNT(*) FROM jobs")[0][0]), submit_status[202]);
}

TEST(ServiceTest, AFullDatabaseAnswers503AndIsNotReadyButTheServerGoesOn) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1", "--max-db-mb", "2", "--max-queued", "5000", "--max-queued-per-client", "5000"});
  Client client = server.client();
  ASSERT_EQ(client.Get("/readyz").status, 200) << client.Get("/readyz").body;
  // Jobs until the store refuses one: every field of a problem is checked and bounded, so it
  // takes several hundred (the last megabyte of the limit is kept for running jobs).
  json quick = SmallProblem();
  quick["solver"]["max_iterations"] = 1;  // the worker ends each one at once
  Reply r;
  int accepted = 0;
  bool said_full = false;
  for (int n = 0; n < 2000; ++n) {
    r = client.Post("/api/v1/solves", quick.dump());
    if (r.status != 202) break;
    ++accepted;
    // Readiness tells the truth: once /readyz says full, submissions are refused too.
    EXPECT_FALSE(said_full) << "a submission was accepted after /readyz said the store was full";
    if (n % 10 == 0) said_full = client.Get("/readyz").status == 503;
  }
  EXPECT_GT(accepted, 0);
  ASSERT_EQ(r.status, 503) << r.body;
  EXPECT_EQ(r.Header("Content-Type"), "application/problem+json");
  EXPECT_NE(r.body.find("full"), std::string::npos) << r.body;
  EXPECT_EQ(r.body.find(dir.path().string()), std::string::npos) << r.body;
  const Reply ready = client.Get("/readyz");
  EXPECT_EQ(ready.status, 503) << ready.body;
  EXPECT_NE(ready.body.find("full"), std::string::npos) << ready.body;
  EXPECT_EQ(ready.body.find(dir.path().string()), std::string::npos) << ready.body;
  // Reads and liveness go on; the server is still running.
  EXPECT_EQ(client.Get("/healthz").status, 200);
  EXPECT_EQ(client.Get("/api/v1/solves?limit=5").status, 200);
  EXPECT_TRUE(server.process().Running()) << server.Log();
  const std::optional<int> stopped = server.Stop();
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(DescribeStatus(*stopped), "exit 0") << server.Log();
  EXPECT_EQ(Db(server.db()).Query("PRAGMA integrity_check")[0][0], "ok");
}

TEST(ServiceTest, ValidButInfeasibleProblemsFailWithTheReasonAndTheWorkerGoesOn) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1"});
  Client client = server.client();
  const std::vector<pid_t> workers = StartedWorkersOf(server.pid(), 1);
  ASSERT_EQ(workers.size(), 1u);
  // Terrain the walker cannot walk: level ground and uphill (no passive gait to start from), and
  // a huge input range with tiny legal weights (numbers at the edges of what is accepted).
  json level = SmallProblem();
  level["terrain"]["nominal"] = 0.0;
  level["terrain"]["distribution"] = {{"type", "uniform"}, {"low", -1.0}, {"high", 1.0}};
  json uphill = SmallProblem();
  uphill["terrain"]["nominal"] = -6.0;
  uphill["terrain"]["distribution"] = {{"type", "uniform"}, {"low", -8.0}, {"high", -4.0}};
  json edges = SmallProblem();
  edges["model"]["input_limits"] = {-1e300, 1e300};
  edges["lqr"]["Q"] = {1e8, 1e8, 5e-324, 0};
  edges["lqr"]["R"] = {1e-8};
  edges["solver"]["max_iterations"] = 200;
  for (const json& problem : {level, uphill, edges}) {
    SCOPED_TRACE(problem.at("terrain").dump() + " " + problem.at("lqr").dump());
    const std::string id = Submit(client, problem);
    const json status = WaitUntilFinal(client, "/api/v1/solves/" + id, 120);
    const std::string state = status.value("state", "");
    ASSERT_TRUE(state == "failed" || state == "succeeded") << status.dump();
    if (&problem != &edges) {
      EXPECT_EQ(state, "failed") << status.dump();
    }
    if (state == "failed") {
      const std::string error = status.value("error", "");
      EXPECT_FALSE(error.empty()) << status.dump();
      // A reason, not a crash of the job's process.
      EXPECT_EQ(error.find("signal"), std::string::npos) << error;
      EXPECT_EQ(error.find("killed"), std::string::npos) << error;
    }
    EXPECT_EQ(status.value("attempts", 0), 1) << status.dump();
  }
  // The same worker process served all of them.
  EXPECT_EQ(WorkersOf(server.pid()), workers);
  EXPECT_EQ(client.Get("/readyz").status, 200);
}

// A job's process killed from outside (the OOM killer, an operator) fails the job saying so, not
// as a CPU limit it never reached; the worker goes on.
TEST(ServiceTest, AJobProcessKilledFromOutsideFailsSayingSo) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1"});
  Client client = server.client();
  const std::vector<pid_t> workers = StartedWorkersOf(server.pid(), 1);
  ASSERT_EQ(workers.size(), 1u);
  const std::string id = Submit(client, PaperProblem());
  WaitForJob(client, "/api/v1/solves/" + id, [](const json& s) { return !s.at("progress").is_null(); }, 60);
  const std::vector<pid_t> job = ChildrenOf(workers[0]);
  ASSERT_EQ(job.size(), 1u);
  ASSERT_EQ(kill(job[0], SIGKILL), 0);
  const json final = WaitUntilFinal(client, "/api/v1/solves/" + id, 30);
  EXPECT_EQ(final.value("state", ""), "failed") << final.dump();
  const std::string error = final.value("error", "");
  EXPECT_NE(error.find("killed by signal 9"), std::string::npos) << error;
  EXPECT_EQ(error.find("CPU time limit"), std::string::npos) << error;
  EXPECT_EQ(WorkersOf(server.pid()), workers);
}

// A loopback connection with send and receive timeouts of `seconds`; -1 on failure.
int Connect(int port, double seconds = 10) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  timeval timeout{static_cast<time_t>(seconds), static_cast<suseconds_t>(1e6 * (seconds - std::floor(seconds)))};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

bool SendAll(int fd, const std::string& text) {
  for (std::size_t sent = 0; sent < text.size();) {
    const ssize_t n = send(fd, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

// Everything until the peer closes (or the socket's receive timeout).
std::string ReceiveAll(int fd) {
  std::string answer;
  char buffer[8192];
  for (ssize_t n; (n = recv(fd, buffer, sizeof buffer, 0)) > 0;) answer.append(buffer, static_cast<std::size_t>(n));
  return answer;
}

// The status codes of the responses in `text`, in order.
std::vector<int> Statuses(const std::string& text) {
  std::vector<int> out;
  for (std::size_t at = text.find("HTTP/1.1 "); at != std::string::npos; at = text.find("HTTP/1.1 ", at + 1)) {
    out.push_back(std::stoi(text.substr(at + 9, 3)));
  }
  return out;
}

// A page of another site can send a POST without a preflight only as text/plain or a form, and
// a DNS-rebinding page reaches the server under its own name: both are refused, while the viewer
// (same origin, JSON) and curl (no Origin, JSON) are served. `curl --data` (a form type) gets 415
// naming application/json, also for a body above httplib's 8 KiB form limit; with the JSON type
// the same body is accepted.
TEST(ServiceTest, OtherSitesAndHostsAreRefusedTheViewerAndCurlAreServed) {
  TempDir dir;
  WriteText(dir.path() / "static" / "index.html", "<!doctype html><title>rlc viewer</title>\n");
  Server server(dir.path(), {"--workers", "1"});
  const std::string host = "Host: 127.0.0.1:" + std::to_string(server.port()) + "\r\n";
  const std::string origin = "Origin: http://127.0.0.1:" + std::to_string(server.port()) + "\r\n";

  // The viewer's page, with the headers that keep other pages from framing or scripting it.
  RawAnswer a = ParseRaw(RawHttp(server.port(), "GET / HTTP/1.1\r\n" + host + "Connection: close\r\n\r\n"));
  ASSERT_EQ(a.status, 200) << a.head;
  for (const char* header : {"Content-Security-Policy: default-src 'self'", "frame-ancestors 'none'",
                             "X-Content-Type-Options: nosniff", "X-Frame-Options: DENY", "Referrer-Policy: no-referrer"}) {
    EXPECT_NE(a.head.find(header), std::string::npos) << header << "\n" << a.head;
  }
  // A DNS-rebinding page: the server's address under another name.
  a = ParseRaw(RawHttp(server.port(), "GET /api/v1/solves HTTP/1.1\r\nHost: evil.example:" + std::to_string(server.port()) +
                                          "\r\nConnection: close\r\n\r\n"));
  EXPECT_EQ(a.status, 403) << a.head;
  EXPECT_NE(a.head.find("application/problem+json"), std::string::npos) << a.head;
  EXPECT_NE(a.head.find("X-Content-Type-Options: nosniff"), std::string::npos) << a.head;
  a = ParseRaw(RawHttp(server.port(), "GET /healthz HTTP/1.1\r\nHost: evil.example\r\nConnection: close\r\n\r\n"));
  EXPECT_EQ(a.status, 200) << "liveness answers any Host";

  const std::string problem = SmallProblem().dump();
  // About 30 kB, like a warm start: above httplib's 8 KiB limit for form bodies.
  const std::string padded = std::string(30000, ' ') + problem;
  const auto post = [&](const std::string& path, const std::string& headers, const std::string& body) {
    return ParseRaw(RawHttp(server.port(), "POST " + path + " HTTP/1.1\r\n" + host + headers + "Content-Length: " +
                                               std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body));
  };
  struct Case {
    std::string name, path, headers, body;
    int status;
    std::string mentions;
  };
  const std::vector<Case> cases = {
      {"a page's text/plain POST", "/api/v1/solves", "Content-Type: text/plain\r\nOrigin: http://evil.example\r\n", problem,
       403, "origin"},
      {"a page's JSON POST (a preflight would stop it first)", "/api/v1/solves",
       "Content-Type: application/json\r\nOrigin: http://evil.example\r\n", problem, 403, "origin"},
      {"a form on another site cancelling", "/api/v1/solves/0123456789abcdef/cancel",
       "Content-Type: application/x-www-form-urlencoded\r\nOrigin: http://evil.example\r\n", "", 403, "origin"},
      {"a browser saying cross-site", "/api/v1/solves", "Content-Type: application/json\r\nSec-Fetch-Site: cross-site\r\n",
       problem, 403, "Sec-Fetch-Site"},
      {"text/plain without an Origin", "/api/v1/solves", "Content-Type: text/plain\r\n", problem, 415, "application/json"},
      {"curl --data @file (a form type)", "/api/v1/solves", "Content-Type: application/x-www-form-urlencoded\r\n", padded,
       415, "application/json"},
      {"no type", "/api/v1/solves", "", problem, 415, "application/json"},
      {"curl -H 'Content-Type: application/json' --data @file", "/api/v1/solves", "Content-Type: application/json\r\n",
       padded, 202, ""},
      {"the viewer", "/api/v1/solves", "Content-Type: application/json\r\n" + origin + "Sec-Fetch-Site: same-origin\r\n",
       problem, 202, ""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    a = post(c.path, c.headers, c.body);
    EXPECT_EQ(a.status, c.status) << a.head << "\n" << a.body;
    EXPECT_NE(a.body.find(c.mentions), std::string::npos) << a.body;
    if (c.status == 415) {
      EXPECT_NE(a.head.find("Accept-Post: application/json"), std::string::npos) << a.head;
      EXPECT_NE(a.head.find("Connection: close"), std::string::npos) << a.head;
    }
  }
  // Only the two accepted submissions were stored.
  EXPECT_EQ(server.client().Get("/api/v1/solves").Json().at("items").size(), 2u);
}

// Requests sent one after another on a connection before any answer (HTTP/1.1 pipelining) are
// all answered, in order; the connection closes right after the one that asks for it.
TEST(ServiceTest, PipelinedRequestsAreAnsweredInOrder) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1"});
  const std::string host = "Host: 127.0.0.1\r\n";
  const std::string body = SmallProblem().dump();
  const int fd = Connect(server.port());
  ASSERT_GE(fd, 0);
  const auto start = Clock::now();
  ASSERT_TRUE(SendAll(fd, "GET /healthz HTTP/1.1\r\n" + host + "\r\n" +
                              "POST /api/v1/solves HTTP/1.1\r\n" + host + "Content-Type: application/json\r\nContent-Length: " +
                              std::to_string(body.size()) + "\r\n\r\n" + body +
                              "GET /api/v1/solves/0123456789abcdef HTTP/1.1\r\n" + host + "\r\n" +
                              "GET /api/v1/models HTTP/1.1\r\n" + host + "Connection: close\r\n\r\n"));
  const std::string answer = ReceiveAll(fd);
  const double seconds = SecondsSince(start);
  close(fd);
  EXPECT_EQ(Statuses(answer), (std::vector<int>{200, 202, 404, 200})) << answer.substr(0, 2000);
  std::cout << "four pipelined requests answered and the connection closed in " << seconds << " s\n";
}

// Slow clients (64 connections that each send a header line every quarter second) neither keep
// /healthz from answering nor hold their connections past the request deadline (--request-timeout
// 3): each gets 408. Heads with too many lines or bytes get 431. Bounded: about 5 s.
TEST(ServiceTest, SlowClientsDoNotStarveTheServer) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1", "--request-timeout", "3"});
  constexpr int kSlow = 64;
  std::vector<int> slow;
  for (int i = 0; i < kSlow; ++i) {
    const int fd = Connect(server.port(), 10);
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n"));
    slow.push_back(fd);
  }
  std::atomic<bool> trickling{true};
  std::thread trickle([&] {
    for (int line = 0; trickling; ++line) {
      for (const int fd : slow) SendAll(fd, "X-Slow-" + std::to_string(line) + ": 1\r\n");
      Sleep(0.25);
    }
  });
  // Probes on fresh connections, each with a 2 s timeout, while the slow ones trickle.
  std::vector<double> latencies;
  int failures = 0;
  const auto start = Clock::now();
  while (SecondsSince(start) < 2.5) {
    httplib::Client probe("127.0.0.1", server.port());
    probe.set_connection_timeout(2, 0);
    probe.set_read_timeout(2, 0);
    const auto sent = Clock::now();
    const auto r = probe.Get("/healthz");
    latencies.push_back(SecondsSince(sent));
    if (!r || r->status != 200) ++failures;
    Sleep(0.1);
  }
  EXPECT_EQ(failures, 0) << "of " << latencies.size() << " probes";
  std::sort(latencies.begin(), latencies.end());
  std::cout << latencies.size() << " /healthz probes beside " << kSlow << " slow clients: median "
            << latencies[latencies.size() / 2] << " s, max " << latencies.back() << " s\n";
  // The deadline ends each slow request with 408 and closes its connection, although it kept
  // sending.
  int timed_out = 0;
  std::vector<std::thread> readers;
  std::mutex mutex;
  for (const int fd : slow) {
    readers.emplace_back([&, fd] {
      const std::string answer = ReceiveAll(fd);  // until the server closes (or our 10 s)
      std::lock_guard lock(mutex);
      if (answer.rfind("HTTP/1.1 408", 0) == 0) ++timed_out;
    });
  }
  for (std::thread& t : readers) t.join();
  trickling = false;
  trickle.join();
  for (const int fd : slow) close(fd);
  EXPECT_EQ(timed_out, kSlow);
  // Too many header lines, and too many bytes in one: 431, the connection closed.
  std::string many = "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  for (int i = 0; i < 200; ++i) many += "X-" + std::to_string(i) + ": 1\r\n";
  RawAnswer a = ParseRaw(RawHttp(server.port(), many + "\r\n"));
  EXPECT_EQ(a.status, 431) << a.head;
  EXPECT_NE(a.head.find("application/problem+json"), std::string::npos) << a.head;
  std::string large = "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  for (int i = 0; i < 20; ++i) large += "X-" + std::to_string(i) + ": " + std::string(4000, 'v') + "\r\n";
  a = ParseRaw(RawHttp(server.port(), large + "\r\n"));
  EXPECT_EQ(a.status, 431) << a.head;
  EXPECT_EQ(server.client().Get("/healthz").status, 200);
}

// When every connection thread is taken, a connection idle between two requests is closed to make
// room for a new one, which is served at once (not after the idle one's 5 s keep-alive); a new
// connection is never the one closed.
TEST(ServiceTest, IdleConnectionsMakeRoomWhenEveryThreadIsTaken) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1", "--max-connections", "2"});
  std::vector<int> idle;
  for (int i = 0; i < 2; ++i) {
    const int fd = Connect(server.port());
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
    std::string answer;
    char buffer[4096];
    while (answer.find("{\"status\":\"ok\"}") == std::string::npos) {
      const ssize_t n = recv(fd, buffer, sizeof buffer, 0);
      ASSERT_GT(n, 0);
      answer.append(buffer, static_cast<std::size_t>(n));
    }
    idle.push_back(fd);  // kept alive, idle
  }
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const int fd = Connect(server.port(), 2);  // well below the 5 s keep-alive
    ASSERT_GE(fd, 0);
    ASSERT_TRUE(SendAll(fd, "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
    EXPECT_EQ(Statuses(ReceiveAll(fd)), std::vector<int>{200});
    close(fd);
  }
  // At least one idle connection was closed to make that room (the other may wait out its keep-alive).
  int closed = 0;
  for (const int fd : idle) {
    pollfd ready{fd, POLLIN, 0};
    char byte;
    if (poll(&ready, 1, 0) == 1 && recv(fd, &byte, 1, 0) == 0) ++closed;
    close(fd);
  }
  EXPECT_GE(closed, 1);
}

// One client cannot take the whole queue: beyond --max-queued-per-client it gets 429 with
// Retry-After. With a token, the client is the token (sent here with a lower-case scheme, which
// RFC 9110 allows).
TEST(ServiceTest, OneClientCannotTakeTheWholeQueue) {
  TempDir dir;
  const std::string token = "s3cret-token";
  Server server(dir.path(), {"--workers", "1", "--max-queued-per-client", "2"}, token);
  Client client(server.port());
  const httplib::Headers bearer = {{"Authorization", "bearer " + token}};
  std::map<int, int> statuses;
  std::string retry_after;
  for (int i = 0; i < 4; ++i) {
    // The paper's problem runs for a while: the one worker holds at most one of them.
    const Reply r = client.Post("/api/v1/solves", PaperProblem().dump(), bearer);
    ++statuses[r.status];
    if (r.status == 429) retry_after = r.Header("Retry-After");
  }
  EXPECT_GE(statuses[202], 2);
  EXPECT_GE(statuses[429], 1);
  EXPECT_EQ(statuses[202] + statuses[429], 4);
  EXPECT_FALSE(retry_after.empty());
  EXPECT_LE(std::stoi(Db(server.db()).Query("SELECT COUNT(*) FROM jobs WHERE state = 'queued'")[0][0]), 2);
}

// Slow: it waits out the server's read timeouts (10 s each).
TEST(ServiceSlowTest, HeaderSizesAndReadTimesAreBounded) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1"});
  // A header line far above httplib's limit (8 kB): refused, and the server answers on.
  RawAnswer a = ParseRaw(RawHttp(server.port(), "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: " + std::string(100000, 'h') +
                                                    "\r\nConnection: close\r\n\r\n"));
  EXPECT_TRUE(a.status == 400 || a.status == 431 || a.status == 0) << a.head;
  EXPECT_NE(a.status, 200) << a.head;
  // A request line (URI) far above the limit.
  a = ParseRaw(RawHttp(server.port(), "GET /" + std::string(100000, 'u') + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
  EXPECT_NE(a.status, 200) << a.head;
  // A client that announces a body and never sends it is dropped after the read timeout, and
  // others are answered meanwhile.
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(server.port()));
  ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  const std::string partial =
      "POST /api/v1/solves HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n{\"model\":";
  ASSERT_EQ(send(fd, partial.data(), partial.size(), MSG_NOSIGNAL), static_cast<ssize_t>(partial.size()));
  EXPECT_EQ(server.client().Get("/healthz").status, 200);
  timeval timeout{30, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  const auto start = Clock::now();
  char buffer[4096];
  std::string answer;
  for (ssize_t n; (n = recv(fd, buffer, sizeof buffer, 0)) > 0;) answer.append(buffer, static_cast<std::size_t>(n));
  const double waited = SecondsSince(start);
  close(fd);
  // The connection ends (closed, or an error status) well before the 30 s of our own timeout.
  EXPECT_LT(waited, 25.0) << "the server kept a stalled connection open";
  EXPECT_EQ(answer.find("HTTP/1.1 2"), std::string::npos) << answer;
  EXPECT_EQ(server.client().Get("/healthz").status, 200);
}

// ------------------------------------------------------------------------------------------------
// Slow: real solves of the paper's size, crashes, restarts.

TEST(ServiceSlowTest, CancelStopsARunningSolveAtOnce) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1"});
  Client client = server.client();
  const std::string id = Submit(client, PaperProblem());
  const json running = WaitForJob(
      client, "/api/v1/solves/" + id,
      [](const json& s) { return s.value("state", "") != "queued" && !s.at("progress").is_null() && s.at("progress").at("iteration") >= 3; },
      120);
  ASSERT_EQ(running.value("state", ""), "running") << "the solve ended before it could be cancelled: " << running.dump();
  const std::vector<pid_t> workers = StartedWorkersOf(server.pid(), 1);
  ASSERT_EQ(workers.size(), 1u);
  const std::vector<pid_t> job_processes = ChildrenOf(workers[0]);
  ASSERT_EQ(job_processes.size(), 1u) << "the worker runs its job in one child";

  const auto start = Clock::now();
  const Reply cancel = client.Post("/api/v1/solves/" + id + "/cancel", "");
  ASSERT_EQ(cancel.status, 202) << cancel.body;
  EXPECT_EQ(cancel.Json().at("cancel_requested"), true);
  const json cancelled = WaitUntilFinal(client, "/api/v1/solves/" + id, 30);
  const double took = SecondsSince(start);
  EXPECT_EQ(cancelled.value("state", ""), "cancelled") << cancelled.dump();
  EXPECT_EQ(cancelled.value("error", ""), "cancelled on request");
  EXPECT_LT(took, 3.0) << "cancel took " << took << " s";
  std::cerr << "[ service ] cancel of a running solve recorded after " << took << " s\n";
  EXPECT_EQ(client.Get("/api/v1/solves/" + id + "/result").status, 409);
  // The job's process is gone; the worker lives on and takes the next job.
  const auto gone = Clock::now();
  while (Alive(job_processes[0]) && SecondsSince(gone) < 5) Sleep(0.05);
  EXPECT_FALSE(Alive(job_processes[0]));
  EXPECT_EQ(WorkersOf(server.pid()), workers);
  const std::string next = Submit(client, SmallProblem());
  EXPECT_EQ(WaitUntilFinal(client, "/api/v1/solves/" + next, 120).value("state", ""), "succeeded");
  EXPECT_EQ(WorkersOf(server.pid()), workers);
  const std::optional<int> stopped = server.Stop();
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(DescribeStatus(*stopped), "exit 0");
}

TEST(ServiceSlowTest, AWorkerKilledMidSolveLosesNoJob) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "2", "--lease-seconds", "2"});
  Client client = server.client();
  const auto two_workers = [&] {
    const auto start = Clock::now();
    while (WorkersOf(server.pid()).size() != 2 && SecondsSince(start) < 20) Sleep(0.05);
    return WorkersOf(server.pid());
  };
  ASSERT_EQ(two_workers().size(), 2u);
  const std::string id = Submit(client, PaperProblem());
  const json running = WaitForJob(
      client, "/api/v1/solves/" + id,
      [](const json& s) { return s.value("state", "") != "queued" && !s.at("progress").is_null() && s.at("progress").at("iteration") >= 3; },
      120);
  ASSERT_EQ(running.value("state", ""), "running") << running.dump();

  // The busy worker is the one with a job process.
  pid_t busy = 0, job_process = 0;
  for (pid_t w : WorkersOf(server.pid())) {
    const std::vector<pid_t> children = ChildrenOf(w);
    if (!children.empty()) {
      busy = w;
      job_process = children[0];
    }
  }
  ASSERT_NE(busy, 0) << "no worker has a job process";
  ASSERT_EQ(kill(busy, SIGKILL), 0);

  // Its job process dies with it, the supervisor starts another worker, the lease expires and the
  // job runs again on another worker, to the end.
  const auto killed = Clock::now();
  while (Alive(job_process) && SecondsSince(killed) < 5) Sleep(0.05);
  EXPECT_FALSE(Alive(job_process)) << "the job process outlived its worker";
  const json done = WaitUntilFinal(client, "/api/v1/solves/" + id, 240);
  EXPECT_EQ(done.value("state", ""), "succeeded") << done.dump();
  EXPECT_EQ(done.value("attempts", 0), 2) << done.dump();
  const std::string log = client.Get("/api/v1/solves/" + id + "/log").body;
  EXPECT_NE(log.find(":" + std::to_string(busy) + ":"), std::string::npos) << "the log names the dead worker: " << log.substr(0, 2000);
  EXPECT_EQ(CountOf(log, "expired; queued again after attempt 1 of 3"), 1) << log.substr(0, 2000);
  EXPECT_EQ(CountOf(log, "solved: objective"), 1);
  Db db(server.db());
  const auto rows = db.Query("SELECT worker FROM jobs WHERE id = '" + id + "'");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0][0].find(":" + std::to_string(busy) + ":"), std::string::npos) << "finished by the killed worker?";
  EXPECT_EQ(client.Get("/api/v1/solves/" + id + "/result").status, 200);
  EXPECT_EQ(two_workers().size(), 2u) << "the supervisor replaced the killed worker";
  EXPECT_NE(server.Log().find("worker " + std::to_string(busy) + " exited"), std::string::npos) << server.Log();
  const std::optional<int> stopped = server.Stop();
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(DescribeStatus(*stopped), "exit 0");
}

TEST(ServiceSlowTest, StopAndRestartWithJobsQueuedAndRunningLosesNoneAndRunsNoneTwice) {
  TempDir dir;
  std::vector<std::string> ids;
  {
    Server server(dir.path(), {"--workers", "1"});
    Client client = server.client();
    ids.push_back(Submit(client, PaperProblem()));
    for (int i = 0; i < 3; ++i) ids.push_back(Submit(client, DistinctSmallProblem(1 + i)));
    const json running = WaitForJob(
        client, "/api/v1/solves/" + ids[0],
        [](const json& s) { return s.value("state", "") != "queued" && !s.at("progress").is_null(); }, 120);
    ASSERT_EQ(running.value("state", ""), "running") << running.dump();
    const auto start = Clock::now();
    const std::optional<int> stopped = server.Stop(90);
    ASSERT_TRUE(stopped.has_value()) << "rlc serve did not exit after SIGTERM";
    EXPECT_EQ(DescribeStatus(*stopped), "exit 0") << server.Log();
    std::cerr << "[ service ] graceful stop took " << SecondsSince(start) << " s\n";
    // It stopped accepting, and no job was left running (finished within the grace period, or
    // put back in the queue).
    EXPECT_EQ(client.Get("/healthz").status, 0);
    EXPECT_TRUE(WorkersOf(server.pid()).empty());
    Db db(server.db());
    const auto states = db.StateById();
    ASSERT_EQ(states.size(), 4u);
    for (const auto& [id, state] : states) EXPECT_TRUE(state == "queued" || state == "succeeded") << id << " " << state;
    for (std::size_t i = 1; i < ids.size(); ++i) EXPECT_EQ(states.at(ids[i]), "queued") << "a worker stopping takes no new job";
  }
  Server server(dir.path(), {"--workers", "2"});
  Client client = server.client();
  for (const std::string& id : ids) {
    SCOPED_TRACE(id);
    const json done = WaitUntilFinal(client, "/api/v1/solves/" + id, 300);
    EXPECT_EQ(done.value("state", ""), "succeeded") << done.dump();
    EXPECT_EQ(done.value("attempts", 0), 1) << "run to completion more than once?";
    const std::string log = client.Get("/api/v1/solves/" + id + "/log").body;
    EXPECT_EQ(CountOf(log, "solved: objective"), 1) << log.substr(0, 2000);
    EXPECT_EQ(client.Get("/api/v1/solves/" + id + "/result").status, 200);
  }
  const json listed = client.Get("/api/v1/solves?state=succeeded").Json();
  EXPECT_EQ(listed.at("items").size(), ids.size());
  Db db(server.db());
  EXPECT_EQ(db.Query("SELECT COUNT(*) FROM results")[0][0], std::to_string(ids.size()));
  const std::optional<int> stopped = server.Stop();
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(DescribeStatus(*stopped), "exit 0");
}

// A solve that outlasts the workers' grace period (20 s) on SIGTERM goes back to the queue with
// its attempt given back, and runs to completion once after the restart.
TEST(ServiceSlowTest, StopPutsBackASolveThatOutlastsTheGracePeriod) {
  TempDir dir;
  json big = PaperProblem();  // about 60 s on the 2-core machine of BENCHMARKS.md
  big["transcription"]["knots"] = 100;
  big["terrain"]["samples"]["count"] = 9;
  // The limited-memory Hessian converges on this program (11 s here); the exact one did not
  // within 3,000 iterations. The test is about the grace period (3 s), not the solver.
  big["solver"]["hessian"] = "limited_memory";
  std::string id;
  {
    Server server(dir.path(), {"--workers", "1", "--grace-seconds", "3"});
    Client client = server.client();
    id = Submit(client, big);
    const json running = WaitForJob(
        client, "/api/v1/solves/" + id,
        [](const json& s) { return s.value("state", "") != "queued" && !s.at("progress").is_null(); }, 120);
    ASSERT_EQ(running.value("state", ""), "running") << running.dump();
    const auto start = Clock::now();
    const std::optional<int> stopped = server.Stop(90);
    ASSERT_TRUE(stopped.has_value()) << "rlc serve did not exit after SIGTERM";
    EXPECT_EQ(DescribeStatus(*stopped), "exit 0") << server.Log();
    const double took = SecondsSince(start);
    std::cerr << "[ service ] graceful stop with a long solve took " << took << " s\n";
    EXPECT_GE(took, 2.9) << "the grace period was not waited for";
    Db db(server.db());
    const auto rows = db.Query("SELECT state, attempts, worker, started_at FROM jobs WHERE id = '" + id + "'");
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_EQ(rows[0][0], "queued") << "the solve should have outlasted the grace period";
    EXPECT_EQ(rows[0][1], "0") << "the interrupted attempt is given back";
    EXPECT_EQ(rows[0][2], "");
  }
  Server server(dir.path(), {"--workers", "1"});
  Client client = server.client();
  const json done = WaitUntilFinal(client, "/api/v1/solves/" + id, 600);
  EXPECT_EQ(done.value("state", ""), "succeeded") << done.dump();
  EXPECT_EQ(done.value("attempts", 0), 1);
  const std::string log = client.Get("/api/v1/solves/" + id + "/log").body;
  EXPECT_EQ(CountOf(log, "solved: objective"), 1);
  EXPECT_GE(CountOf(log, "iter     1 "), 2) << "both runs are in the log";
  // The progress route shows the last attempt only, from its first iteration.
  const json progress = client.Get("/api/v1/solves/" + id + "/progress").Json();
  ASSERT_FALSE(progress.at("iterations").empty());
  EXPECT_LE(progress.at("iterations")[0].at("iteration").get<int>(), 1);
  const std::optional<int> stopped = server.Stop();
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(DescribeStatus(*stopped), "exit 0");
}

TEST(ServiceSlowTest, TwentyConcurrentSubmissionsWithTwoWorkersAllFinishWithTheirOwnProblem) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "2"});
  constexpr int kJobs = 20;
  std::vector<json> problems(kJobs);
  std::vector<std::string> ids(kJobs);
  std::vector<int> statuses(kJobs, 0);
  for (int i = 0; i < kJobs; ++i) {
    problems[i] = DistinctSmallProblem(i % 4);
    problems[i]["solver"]["tolerance"] = 1e-6 * (1 + i / 4);
  }
  {
    std::vector<std::thread> threads;
    for (int i = 0; i < kJobs; ++i) {
      threads.emplace_back([&, i] {
        Client client = server.client();
        const Reply r = client.Post("/api/v1/solves", problems[i].dump(), {{"Idempotency-Key", "job-" + std::to_string(i)}});
        statuses[i] = r.status;
        const json job = r.Json();
        if (job.is_object()) ids[i] = job.value("id", "");
      });
    }
    for (std::thread& t : threads) t.join();
  }
  for (int i = 0; i < kJobs; ++i) ASSERT_EQ(statuses[i], 202) << i;
  EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), static_cast<std::size_t>(kJobs));

  Client client = server.client();
  const auto start = Clock::now();
  for (int i = 0; i < kJobs; ++i) {
    SCOPED_TRACE("job " + std::to_string(i));
    const json done = WaitUntilFinal(client, "/api/v1/solves/" + ids[i], std::max(10.0, 600 - SecondsSince(start)));
    ASSERT_EQ(done.value("state", ""), "succeeded") << done.dump();
    EXPECT_EQ(done.value("attempts", 0), 1);
    const json result = client.Get("/api/v1/solves/" + ids[i] + "/result").Json();
    EXPECT_EQ(result.at("problem"), problems[i]) << "the result is not of its own problem";
    EXPECT_EQ(result.at("tape").at("t").size(), problems[i].at("transcription").at("knots").get<std::size_t>() + 1);
    EXPECT_EQ(result.at("objective_value").get<double>(), done.at("objective_value").get<double>());
  }
  std::cerr << "[ service ] 20 small solves on 2 workers took " << SecondsSince(start) << " s after submission\n";
  // A repeated submission with its key is the same job.
  const Reply again = client.Post("/api/v1/solves", problems[7].dump(), {{"Idempotency-Key", "job-7"}});
  EXPECT_EQ(again.status, 200);
  EXPECT_EQ(again.Json().value("id", ""), ids[7]);
  Db db(server.db());
  EXPECT_EQ(db.Query("SELECT COUNT(*) FROM jobs")[0][0], "20");
  EXPECT_EQ(db.Query("SELECT COUNT(*) FROM results")[0][0], "20");
  // Both workers took part.
  EXPECT_EQ(db.Query("SELECT COUNT(DISTINCT worker) FROM jobs")[0][0], "2");
}

// A solve that converges to a gait whose foot is below the shallowest slope's ground where the legs
// cross (the clearance constraint off; measured: guard -0.040 there) is unverified: the job
// succeeds with its result kept, and its verdict names the check that failed.
TEST(ServiceSlowTest, AnUnverifiedSolveKeepsItsResultAndNamesTheFailedCheck) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1"});
  Client client = server.client();
  json problem = SmallProblem(12);
  problem["transcription"]["clearance"] = false;
  // The limited-memory Hessian converges here (to a foot below the ground where the legs cross);
  // with the exact one Ipopt wanders past 2,000 iterations on this small unconstrained program.
  problem["solver"]["hessian"] = "limited_memory";
  const std::string id = Submit(client, problem);
  const json done = WaitUntilFinal(client, "/api/v1/solves/" + id, 300);
  ASSERT_EQ(done.value("state", ""), "succeeded") << done.dump();
  ASSERT_TRUE(done.at("verdict").is_object()) << done.dump();
  EXPECT_EQ(done.at("verdict").at("status"), "unverified");
  EXPECT_EQ(done.at("verdict").at("failed_checks"), json::array({"clearance_at_activation"}));
  const std::string explanation = done.at("verdict").value("explanation", "");
  EXPECT_NE(explanation.find("below the ground of sample 0"), std::string::npos) << explanation;
  const Reply result = client.Get("/api/v1/solves/" + id + "/result");
  ASSERT_EQ(result.status, 200) << result.body;
  EXPECT_EQ(result.Json().at("status"), "unverified");
  EXPECT_EQ(result.Json().at("verdict").at("failed_checks"), done.at("verdict").at("failed_checks"));
  EXPECT_EQ(result.Json().at("problem"), problem);
  EXPECT_NE(client.Get("/api/v1/solves/" + id + "/log").body.find("unverified"), std::string::npos);
}

// A supervisor killed with SIGKILL leaves no orphaned workers behind to serve on beside the
// workers of the next server.
TEST(ServiceSlowTest, WorkersDoNotOutliveAKilledServer) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "2"});
  std::vector<pid_t> workers;
  const auto start = Clock::now();
  while ((workers = WorkersOf(server.pid())).size() != 2 && SecondsSince(start) < 20) Sleep(0.05);
  ASSERT_EQ(workers.size(), 2u);
  ASSERT_EQ(kill(server.pid(), SIGKILL), 0);
  ASSERT_TRUE(server.process().Wait(10).has_value());
  const auto killed = Clock::now();
  const auto any_alive = [&] {
    return std::any_of(workers.begin(), workers.end(), [](pid_t w) { return Alive(w); });
  };
  while (any_alive() && SecondsSince(killed) < 10) Sleep(0.05);
  EXPECT_FALSE(any_alive()) << "workers of a dead server still run";
}

// Workers on several hosts sharing one PostgreSQL database: the server's own worker and three
// stand-alone `rlc worker --store postgres://...` processes. Two of the stand-alone workers are
// killed with SIGKILL in the middle of their solves; their leases expire, their jobs run again
// elsewhere, and every job ends exactly once (one result, one "solved" line, none lost).
TEST(ServiceSlowTest, PostgresWorkersSomeKilledMidSolveEveryJobEndsOnce) {
  const std::string server_url = test_support::PostgresServerUrl();
  if (server_url.empty()) GTEST_SKIP() << test_support::kNoPostgresMessage;
  test_support::PostgresSchema schema(server_url);
  TempDir dir;
  Server server(dir.path(), {"--workers", "1", "--lease-seconds", "2"}, "", schema.Url());
  Client client = server.client();
  std::vector<std::unique_ptr<Process>> workers;
  for (int w = 0; w < 3; ++w) {
    const std::string name = "worker" + std::to_string(w);
    workers.push_back(std::make_unique<Process>(
        std::vector<std::string>{RLC_BINARY, "worker", "--store", schema.Url(), "--lease-seconds", "2"},
        dir.path() / (name + ".out"), dir.path() / (name + ".err")));
  }
  std::vector<std::string> ids;
  for (int i = 0; i < 8; ++i) ids.push_back(Submit(client, DistinctSmallProblem(i)));

  // Kill two stand-alone workers while each runs a solve that has made progress.
  const auto running_job = [&](const Process& worker) -> std::string {
    const std::string log = worker.Stderr();
    const std::size_t at = log.rfind("running solve ");
    return at == std::string::npos ? "" : log.substr(at + 14, 16);
  };
  std::map<pid_t, std::string> killed;  // worker pid -> the job it was running
  const auto start = Clock::now();
  while (killed.size() < 2 && SecondsSince(start) < 120) {
    for (const auto& worker : workers) {
      if (killed.size() == 2 || killed.count(worker->pid()) || ChildrenOf(worker->pid()).empty()) continue;
      const std::string id = running_job(*worker);
      if (id.empty()) continue;
      const json status = client.Get("/api/v1/solves/" + id).Json();
      if (status.value("state", "") != "running" || status.at("progress").is_null()) continue;
      const std::vector<pid_t> job_processes = ChildrenOf(worker->pid());
      ASSERT_EQ(kill(worker->pid(), SIGKILL), 0);
      killed[worker->pid()] = id;
      for (pid_t job_process : job_processes) {
        const auto killed_at = Clock::now();
        while (Alive(job_process) && SecondsSince(killed_at) < 5) Sleep(0.05);
        EXPECT_FALSE(Alive(job_process)) << "the job process outlived its worker";
      }
    }
    Sleep(0.05);
  }
  ASSERT_EQ(killed.size(), 2u) << "no two stand-alone workers were seen mid-solve";

  for (const std::string& id : ids) {
    SCOPED_TRACE(id);
    const json done = WaitUntilFinal(client, "/api/v1/solves/" + id, 300);
    EXPECT_EQ(done.value("state", ""), "succeeded") << done.dump();
    const std::string log = client.Get("/api/v1/solves/" + id + "/log").body;
    EXPECT_EQ(CountOf(log, "solved: objective"), 1) << log.substr(0, 2000);
    EXPECT_EQ(client.Get("/api/v1/solves/" + id + "/result").status, 200);
  }
  for (const auto& [pid, id] : killed) {
    SCOPED_TRACE("killed worker " + std::to_string(pid) + ", job " + id);
    const json job = client.Get("/api/v1/solves/" + id).Json();
    EXPECT_EQ(job.value("attempts", 0), 2) << job.dump();
    const std::string log = client.Get("/api/v1/solves/" + id + "/log").body;
    EXPECT_NE(log.find(":" + std::to_string(pid) + ":"), std::string::npos) << "the log names the dead worker";
    EXPECT_EQ(CountOf(log, "expired; queued again after attempt 1 of 3"), 1) << log.substr(0, 2000);
    const auto rows = schema.Query("SELECT worker FROM jobs WHERE id = '" + id + "'");
    ASSERT_EQ(rows.size(), 1u);
    EXPECT_EQ(rows[0][0].find(":" + std::to_string(pid) + ":"), std::string::npos) << "finished by the killed worker?";
  }
  // In the database: one result per job, nothing queued or running, no job of another test.
  EXPECT_EQ(schema.Int("SELECT COUNT(*) FROM results"), static_cast<std::int64_t>(ids.size()));
  EXPECT_EQ(schema.Int("SELECT COUNT(*) FROM jobs WHERE state <> 'succeeded'"), 0);
  EXPECT_EQ(schema.Int("SELECT COUNT(*) FROM jobs"), static_cast<std::int64_t>(ids.size()));
  // The workers that lived took part (the job store spread the work over the hosts).
  EXPECT_GE(schema.Int("SELECT COUNT(DISTINCT worker) FROM jobs"), 2);
  const std::optional<int> stopped = server.Stop();
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(DescribeStatus(*stopped), "exit 0");
}

// The database drops every connection of the server and its worker (a restart, a failover): the
// API answers again after one 503 at most, the same worker process reconnects, and the next job
// runs on it.
TEST(ServiceSlowTest, PostgresConnectionsLostAndReopened) {
  const std::string server_url = test_support::PostgresServerUrl();
  if (server_url.empty()) GTEST_SKIP() << test_support::kNoPostgresMessage;
  test_support::PostgresSchema schema(server_url);
  TempDir dir;
  const std::string application = schema.name();
  Server server(dir.path(), {"--workers", "1"}, "", schema.Url() + "&application_name=" + application);
  Client client = server.client();
  const auto start = Clock::now();
  while (WorkersOf(server.pid()).size() != 1 && SecondsSince(start) < 20) Sleep(0.05);
  const std::vector<pid_t> workers = StartedWorkersOf(server.pid(), 1);
  ASSERT_EQ(workers.size(), 1u);
  // The URL (it may hold a password) reaches the worker by environment, not on its command line.
  EXPECT_EQ(Cmdline(workers[0]).find("postgres://"), std::string::npos) << Cmdline(workers[0]);
  const std::string first = Submit(client, SmallProblem());
  EXPECT_EQ(WaitUntilFinal(client, "/api/v1/solves/" + first, 120).value("state", ""), "succeeded");

  const std::string terminate = "SELECT COUNT(pg_terminate_backend(pid)) FROM pg_stat_activity WHERE application_name = '" +
                                application + "'";
  Sleep(1);  // the worker goes idle: claims nothing and listens
  EXPECT_EQ(schema.Int(terminate), 3) << "the server's, the worker's and its listener's connections";
  Sleep(3);  // the idle worker notices (its claim fails), waits and retries
  Reply submitted;
  for (int attempt = 0; attempt < 2 && submitted.status != 202; ++attempt) {
    submitted = client.Post("/api/v1/solves", DistinctSmallProblem(3).dump());
    if (submitted.status != 202) {
      EXPECT_EQ(submitted.status, 503) << submitted.body;
    }
  }
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string second = submitted.Json().value("id", "");
  EXPECT_EQ(WaitUntilFinal(client, "/api/v1/solves/" + second, 120).value("state", ""), "succeeded");
  EXPECT_EQ(WorkersOf(server.pid()), workers) << "the worker exited instead of reconnecting";
  EXPECT_EQ(server.Log().find("exited"), std::string::npos) << server.Log();
}

// A sweep of four points through real workers, warm-started along Q's first entry: the two points
// at Q = 10 solve from the passive guess, each point at Q = 20 from its neighbour's result once
// that has ended; each point's simulation follows its solve, to a table with the solve's objective,
// its iterations and the walkers' mean steps.
void RunSmallSweep(const std::string& store) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "2"}, "", store);
  Client client = server.client();
  // With the exact Hessian the points with 5 samples on these 20 knots reach an indefinite S (a
  // negative expected cost-to-go, -0.34; the verdict says unverified); the limited-memory path
  // reaches the stabilising one. The test is about the sweep's plumbing.
  json base = SmallProblem();
  base["solver"]["hessian"] = "limited_memory";
  const json sweep = {{"base", base},
                      {"grid", {{{"pointer", "/lqr/Q/0"}, {"values", {10, 20}}},
                                {{"pointer", "/terrain/samples/count"}, {"values", {3, 5}}}}},
                      {"warm_start", {{"along", "/lqr/Q/0"}}},
                      {"simulation", {{"walkers", 4}, {"steps", 20}}}};
  const Reply created = client.Post("/api/v1/sweeps", sweep.dump());
  ASSERT_EQ(created.status, 202) << created.body;
  const std::string path = created.Header("Location");
  ASSERT_EQ(path, "/api/v1/sweeps/" + created.Json().value("id", ""));
  const json done = WaitForJob(client, path, [](const json& s) { return s.value("state", "") != "running"; }, 240);
  EXPECT_EQ(done.value("state", ""), "succeeded") << done.dump();
  EXPECT_EQ(done["counts"]["succeeded"], 4) << done.dump();
  const json table = client.Get(path + "/result").Json();
  ASSERT_EQ(table["rows"].size(), 4u) << table.dump();
  for (const json& row : table["rows"]) {
    SCOPED_TRACE(row.dump());
    EXPECT_EQ(row["state"], "succeeded");
    ASSERT_TRUE(row["objective"].is_number());
    ASSERT_TRUE(row["iterations"].is_number());
    const int point = row["point"].get<int>();
    const json result = client.Get("/api/v1/solves/" + row["solve_id"].get<std::string>() + "/result").Json();
    EXPECT_EQ(result["solver"]["iterations"], row["iterations"]);
    if (point < 2) {
      EXPECT_TRUE(row["warm_start_from"].is_null());
      EXPECT_EQ(result["initial_guess"]["type"], "passive");
    } else {
      // Started from its neighbour's result: the result says so, with the neighbour's objective.
      EXPECT_EQ(row["warm_start_from"], point - 2);
      EXPECT_EQ(result["initial_guess"]["type"], "result");
      EXPECT_EQ(result["initial_guess"]["objective_value"], table["rows"][point - 2]["objective"]);
      EXPECT_EQ(result["problem"]["lqr"]["Q"][0], 20);
    }
    ASSERT_TRUE(row["mean_steps"].is_number());
    EXPECT_GT(row["mean_steps"].get<double>(), 0);
    const json simulation = client.Get("/api/v1/simulations/" + row["simulation_id"].get<std::string>()).Json();
    {
      // Survival is the share of the walkers that walked every step, from the simulation's result.
      const json walk = client.Get("/api/v1/simulations/" + row["simulation_id"].get<std::string>() + "/result").Json();
      int survived = 0;
      for (const json& w : walk["walkers"]) survived += w["survived"].get<bool>() ? 1 : 0;
      EXPECT_DOUBLE_EQ(row["survival"].get<double>(), static_cast<double>(survived) / walk["walkers"].size());
      EXPECT_DOUBLE_EQ(row["mean_steps"].get<double>(), walk["mean_steps"].get<double>());
    }
    EXPECT_EQ(simulation.value("solve_id", ""), row["solve_id"]);
    const json solve = client.Get("/api/v1/solves/" + row["solve_id"].get<std::string>()).Json();
    EXPECT_EQ(solve.value("objective_value", 0.0), row["objective"].get<double>());
  }
  EXPECT_TRUE(table.value("complete", false));
}

TEST(ServiceSlowTest, ASweepRunsEveryPointThenItsSimulationOnSqlite) { RunSmallSweep(""); }

TEST(ServiceSlowTest, ASweepRunsEveryPointThenItsSimulationOnPostgres) {
  const std::string server_url = test_support::PostgresServerUrl();
  if (server_url.empty()) GTEST_SKIP() << test_support::kNoPostgresMessage;
  test_support::PostgresSchema schema(server_url);
  RunSmallSweep(schema.Url());
}

TEST(ServiceSlowTest, AStandAloneWorkerDrainsAQueueTheServerMade) {
  TempDir dir;
  std::vector<std::string> ids;
  std::string db_path;
  {
    Server server(dir.path(), {"--workers", "1"});
    db_path = server.db();
    Client client = server.client();
    for (int i = 0; i < 4; ++i) ids.push_back(Submit(client, DistinctSmallProblem(1 + i % 3)));
    WaitForJob(client, "/api/v1/solves/" + ids[0], [](const json& s) { return s.value("state", "") != "queued"; }, 60, nullptr,
               0.01);
    const std::optional<int> stopped = server.Stop(90);
    ASSERT_TRUE(stopped.has_value());
    EXPECT_EQ(DescribeStatus(*stopped), "exit 0");
  }
  std::set<std::string> queued;
  {
    Db db(db_path);
    for (const auto& [id, state] : db.StateById()) {
      if (state == "queued") queued.insert(id);
    }
  }
  ASSERT_GE(queued.size(), 2u) << "the server ran the queue before it stopped";

  Process worker({RLC_BINARY, "worker", "--db", db_path, "--exit-when-idle", "1"}, dir.path() / "worker.out",
                 dir.path() / "worker.err");
  const std::optional<int> status = worker.Wait(300);
  ASSERT_TRUE(status.has_value()) << "the worker did not exit when the queue was empty";
  EXPECT_EQ(DescribeStatus(*status), "exit 0") << worker.Stderr();
  const std::string log = worker.Stderr();
  for (const std::string& id : queued) EXPECT_EQ(CountOf(log, "running solve " + id), 1) << log;
  Db db(db_path);
  for (const auto& row : db.Query("SELECT id, state, attempts FROM jobs")) {
    SCOPED_TRACE(row[0]);
    EXPECT_EQ(row[1], "succeeded");
    EXPECT_EQ(row[2], "1");
  }
  EXPECT_EQ(db.Query("SELECT COUNT(*) FROM results")[0][0], "4");
}

}  // namespace
}  // namespace rlc

namespace rlc {
namespace {

// The per-solve CPU limit: the API refuses more than the server allows, and a solve that needs
// more than it is given fails with the reason (Ipopt's own CPU cap; RLIMIT_CPU on the job's
// process is the backstop).
TEST(ServiceSlowTest, ACpuLimitFailsTheJobWithTheReason) {
  TempDir dir;
  Server server(dir.path(), {"--workers", "1", "--cpu-seconds", "1"});
  Client client = server.client();
  json too_much = PaperProblem();
  too_much["solver"]["max_cpu_seconds"] = 5;
  const Reply refused = client.Post("/api/v1/solves", too_much.dump());
  EXPECT_EQ(refused.status, 422) << refused.body;
  EXPECT_NE(refused.body.find("/solver/max_cpu_seconds"), std::string::npos) << refused.body;

  json problem = PaperProblem();  // about 7 s of CPU
  problem["solver"]["max_cpu_seconds"] = 1;
  const std::string id = Submit(client, problem);
  const json final = WaitUntilFinal(client, "/api/v1/solves/" + id, 120);
  EXPECT_EQ(final.value("state", ""), "failed") << final.dump();
  // Whichever limit fires first names itself: Ipopt's cap, or RLIMIT_CPU killing the job's process.
  const std::string error = final.value("error", "");
  EXPECT_TRUE(error.find("maximum_cpu_time_exceeded") != std::string::npos ||
              error.find("CPU time limit of 1 s exceeded") != std::string::npos)
      << final.dump();
}

}  // namespace
}  // namespace rlc

namespace rlc {
namespace {

// The limits the job's process runs under, as the kernel reports them (/proc/PID/limits).
std::string LimitLine(pid_t pid, const std::string& name) {
  std::istringstream in(ReadText("/proc/" + std::to_string(pid) + "/limits"));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(name, 0) == 0) return line;
  }
  return "";
}

// The supervisor's per-solve limits are set on the process that runs the job: CPU seconds and
// address space (the latter not under AddressSanitizer, whose shadow memory needs more).
TEST(ServiceSlowTest, TheJobProcessRunsUnderTheCpuAndMemoryLimits) {
#if RLC_UNDER_ADDRESS_SANITIZER
  GTEST_SKIP() << "RLIMIT_AS is not set under AddressSanitizer";
#endif
  TempDir dir;
  Server server(dir.path(), {"--workers", "1", "--cpu-seconds", "77", "--memory-mb", "1500"});
  Client client = server.client();
  json problem = PaperProblem();
  problem["solver"]["max_cpu_seconds"] = 60;
  const std::string id = Submit(client, problem);
  const json running = WaitForJob(
      client, "/api/v1/solves/" + id,
      [](const json& s) { return s.value("state", "") != "queued" && !s.at("progress").is_null(); }, 120);
  ASSERT_EQ(running.value("state", ""), "running") << running.dump();
  const std::vector<pid_t> workers = StartedWorkersOf(server.pid(), 1);
  ASSERT_EQ(workers.size(), 1u);
  const std::vector<pid_t> jobs = ChildrenOf(workers[0]);
  ASSERT_EQ(jobs.size(), 1u);
  const std::string cpu = LimitLine(jobs[0], "Max cpu time");
  const std::string memory = LimitLine(jobs[0], "Max address space");
  EXPECT_NE(cpu.find(" 77 "), std::string::npos) << cpu;
  EXPECT_NE(memory.find(" 1500000000 "), std::string::npos) << memory;
  // The worker itself is not limited: only its job is.
  EXPECT_NE(LimitLine(workers[0], "Max address space").find("unlimited"), std::string::npos);
  client.Post("/api/v1/solves/" + id + "/cancel", "");
  WaitUntilFinal(client, "/api/v1/solves/" + id, 30);
}

}  // namespace
}  // namespace rlc

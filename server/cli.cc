#include "server/cli.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "common/version.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"
#include "solver/run.h"
#include "solver/verification.h"
#include "server/api.h"
#include "server/serve.h"
#include "server/store/open_job_store.h"
#include "server/sweep.h"
#include "server/worker.h"
#include "solver/analysis.h"
#include "solver/export.h"
#include "solver/reference_law.h"
#include "solver/simulator.h"

namespace rlc {
namespace {

// A command-line usage error (exit 2), like InputError but for flags; `command` names the command
// whose --help to point to ("" for the top level).
struct UsageError : std::runtime_error {
  explicit UsageError(const std::string& message, std::string command_name = "")
      : std::runtime_error(message), command(std::move(command_name)) {}
  std::string command;
};

// Bad input that is neither a document's field nor a misused command line (a job that has ended):
// exit 2, the message alone.
struct Refusal : std::runtime_error {
  using std::runtime_error::runtime_error;
};

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError("cannot open " + path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseJsonText(buffer.str());
}

// The flags a command was given (by CLI11, which checked names, counts and values' presence), as
// text: each command reads and checks its own values, so that a bad one names its flag.
class Flags {
 public:
  Flags(std::string command, std::map<std::string, std::string> values)
      : command_(std::move(command)), values_(std::move(values)) {}
  long long Integer(const std::string& name, long long fallback, long long lo, long long hi) const {
    const auto it = values_.find(name);
    if (it == values_.end()) return fallback;
    return IntegerIn(it->second, lo, hi, "--" + name);
  }
  // A switch: absent (false), given alone (true), or given 1/0 (true/false).
  bool Switch(const std::string& name) const { return Integer(name, 0, 0, 1) == 1; }
  // A flag, else the environment variable, else the fallback.
  std::string StringOrEnv(const std::string& name, const char* env, const std::string& fallback) const {
    const auto it = values_.find(name);
    if (it != values_.end()) return it->second;
    const char* value = std::getenv(env);
    return value && *value ? std::string(value) : fallback;
  }
  // A bad value from the environment names its variable: the flag was never typed.
  long long IntegerOrEnv(const std::string& name, const char* env, long long fallback, long long lo, long long hi) const {
    if (values_.count(name)) return Integer(name, fallback, lo, hi);
    const char* value = std::getenv(env);
    if (!value || !*value) return fallback;
    return IntegerIn(value, lo, hi, std::string(env) + " (for --" + name + ")");
  }
  std::string String(const std::string& name, const std::string& fallback) const {
    const auto it = values_.find(name);
    return it == values_.end() ? fallback : it->second;
  }
  // A flag naming a value of E (common/enum_names.h), or nothing when absent.
  template <typename E>
  std::optional<E> Named(const std::string& name) const {
    const auto it = values_.find(name);
    if (it == values_.end()) return std::nullopt;
    try {
      return ParseName<E>(it->second, "--" + name);
    } catch (const InputError& error) {
      throw UsageError("--" + name + " " + error.detail(), command_);
    }
  }
  const std::string& command() const { return command_; }

 private:
  // `text` as an integer in [lo, hi], else a usage error naming `what` (a flag or a variable).
  long long IntegerIn(const std::string& text, long long lo, long long hi, const std::string& what) const {
    const std::optional<long long> v = ParseIntegerText(text, lo, hi);
    if (!v) {
      throw UsageError(what + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                           text + ")",
                       command_);
    }
    return *v;
  }
  std::string command_;
  std::map<std::string, std::string> values_;
};

// What a command was given: its positional argument ("" for commands without one) and its flags.
struct CommandLine {
  std::string argument;
  Flags flags;
};

int Passive(const CommandLine& line, std::ostream& out, std::ostream&) {
  out << RunPassive(ReadJsonFile(line.argument)).dump(2) << "\n";
  return 0;
}

// The deadbeat law of the model's nominal gait (the SLIP's apex) over the problem's terrain range,
// for the families that register one (solver/reference_law.h).
int Deadbeat(const CommandLine& line, std::ostream& out, std::ostream&) {
  const Flags& flags = line.flags;
  const Problem problem = ParseProblem(ReadJsonFile(line.argument));
  const ReferenceLaw* law = FindReferenceLaw(problem.model->name(), "deadbeat");
  if (!law) {
    std::string families;
    for (const ReferenceLaw& l : ReferenceLaws()) {
      if (l.name == "deadbeat") families += (families.empty() ? "" : ", ") + l.model;
    }
    throw InputError("/model/name", "the deadbeat law is defined for the " + families + " model (got \"" +
                                        problem.model->name() + "\")");
  }
  const int points = static_cast<int>(flags.Integer("points", 21, 2, 10001));
  out << law->law(problem, points).dump(2) << "\n";
  return 0;
}

int Solve(const CommandLine& line, std::ostream& out, std::ostream& err) {
  const Flags& flags = line.flags;
  nlohmann::json document = ReadJsonFile(line.argument);
  if (const std::string warm = flags.String("warm-start", ""); !warm.empty()) {
    document = WithWarmStart(std::move(document), ReadJsonFile(warm));
  }
  SolveOptions options;
  options.progress = [&err](const IterationProgress& p) {
    err << IterationLine(p) << std::flush;
    return true;
  };
  const SolveOutcome outcome = RunSolve(document, options);
  const nlohmann::json& result = outcome.result;
  const std::string output = flags.String("output", "");
  if (!output.empty()) {
    std::ofstream file(output);
    if (!file) throw UsageError("cannot write " + output);
    file << result.dump(1) << "\n";
    nlohmann::json summary = {{"status", result["status"]},
                              {"objective", result["objective"]},
                              {"objective_value", result["objective_value"]},
                              {"initial_objective_value", result["initial_objective_value"]},
                              {"integrated_objective_value", result["integrated_objective_value"]},
                              {"solver", result["solver"]},
                              {"result_file", output}};
    if (result.contains("verification")) summary["verification"] = result["verification"];
    summary["solver"].erase("multipliers");  // thousands of numbers: in the result file only
    out << summary.dump(2) << "\n";
  } else {
    out << result.dump(1) << "\n";
  }
  if (!outcome.success) {
    err << "rlc: " << outcome.message << "\n";
    return outcome.status == "unverified" ? 3 : 1;
  }
  return 0;
}

std::atomic<bool> g_worker_stop{false};
void StopWorker(int) { g_worker_stop = true; }

std::string SelfExecutable() {
  char buffer[4096];
  const ssize_t n = readlink("/proc/self/exe", buffer, sizeof buffer - 1);
  if (n <= 0) throw std::runtime_error("cannot find the rlc executable");
  return std::string(buffer, static_cast<std::size_t>(n));
}

// --store: an SQLite file or a postgres:// URL; --db: the SQLite file (the flag of earlier
// versions). Flags before the environment (RLC_STORE, then RLC_DB).
std::string StoreLocation(const Flags& flags) {
  const std::string store = flags.String("store", "");
  const std::string db = flags.String("db", "");
  if (!store.empty() && !db.empty()) throw UsageError("give --store or --db, not both", flags.command());
  if (!store.empty()) return store;
  if (!db.empty()) return db;
  return flags.StringOrEnv("store", "RLC_STORE", flags.StringOrEnv("db", "RLC_DB", "data/rlc.db"));
}

int Worker(const CommandLine& line, std::ostream&, std::ostream&) {
  const Flags& flags = line.flags;
  WorkerOptions options;
  options.store = StoreLocation(flags);
  options.cpu_seconds_per_job = static_cast<double>(flags.IntegerOrEnv("cpu-seconds", "RLC_CPU_SECONDS", 900, 1, 86400));
  options.memory_bytes_per_job = 1e6 * static_cast<double>(flags.IntegerOrEnv("memory-mb", "RLC_MEMORY_MB", 4000, 64, 1000000));
  options.lease_seconds = static_cast<double>(flags.IntegerOrEnv("lease-seconds", "RLC_LEASE_SECONDS", 10, 1, 3600));
  options.grace_seconds = static_cast<double>(flags.IntegerOrEnv("grace-seconds", "RLC_GRACE_SECONDS", 20, 0, 3600));
  options.exit_when_idle = flags.Switch("exit-when-idle");
  options.max_db_bytes = flags.IntegerOrEnv("max-db-mb", "RLC_MAX_DB_MB", 0, 0, 1 << 30) << 20;
  struct sigaction action {};
  action.sa_handler = StopWorker;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  return RunWorker(options, g_worker_stop);
}

int Serve(const CommandLine& line, std::ostream&, std::ostream&) {
  const Flags& flags = line.flags;
  ServeOptions options;
  options.bind = flags.StringOrEnv("bind", "RLC_BIND", "127.0.0.1");
  options.port = static_cast<int>(flags.IntegerOrEnv("port", "RLC_PORT", 8080, 1, 65535));
  options.store = StoreLocation(flags);
  options.workers = static_cast<int>(flags.IntegerOrEnv("workers", "RLC_WORKERS", 0, 0, 256));
  options.static_dir = flags.StringOrEnv("static", "RLC_STATIC_DIR", "static");
  options.token = flags.StringOrEnv("token", "RLC_TOKEN", "");
  options.worker.cpu_seconds_per_job = static_cast<double>(flags.IntegerOrEnv("cpu-seconds", "RLC_CPU_SECONDS", 900, 1, 86400));
  options.worker.memory_bytes_per_job = 1e6 * static_cast<double>(flags.IntegerOrEnv("memory-mb", "RLC_MEMORY_MB", 4000, 64, 1000000));
  options.worker.lease_seconds = static_cast<double>(flags.IntegerOrEnv("lease-seconds", "RLC_LEASE_SECONDS", 10, 1, 3600));
  options.worker.grace_seconds = static_cast<double>(flags.IntegerOrEnv("grace-seconds", "RLC_GRACE_SECONDS", 20, 0, 3600));
  options.limits.max_queued = static_cast<int>(flags.IntegerOrEnv("max-queued", "RLC_MAX_QUEUED", 200, 1, 1000000));
  options.limits.max_queued_per_client =
      static_cast<int>(flags.IntegerOrEnv("max-queued-per-client", "RLC_MAX_QUEUED_PER_CLIENT", 100, 1, 1000000));
  options.allowed_hosts = flags.StringOrEnv("allowed-hosts", "RLC_ALLOWED_HOSTS", "");
  options.connections.request_seconds =
      static_cast<double>(flags.IntegerOrEnv("request-timeout", "RLC_REQUEST_TIMEOUT", 30, 1, 3600));
  options.connections.max_connections =
      static_cast<int>(flags.IntegerOrEnv("max-connections", "RLC_MAX_CONNECTIONS", 256, 1, 10000));
  options.worker.max_db_bytes = flags.IntegerOrEnv("max-db-mb", "RLC_MAX_DB_MB", 0, 0, 1 << 30) << 20;
  options.limits.max_cpu_seconds = options.worker.cpu_seconds_per_job;
  options.self_executable = SelfExecutable();
  return RunServe(options);
}

int Analyze(const CommandLine& line, std::ostream& out, std::ostream& err) {
  const Flags& flags = line.flags;
  // Flags first: a bad one is reported before any work.
  const std::optional<TrackingIndex> index = flags.Named<TrackingIndex>("index");
  AnalysisOptions options;
  options.walkers = static_cast<int>(flags.Integer("walkers", 20, 1, 100000));
  options.steps = static_cast<int>(flags.Integer("steps", 1000, 1, 100000000));
  options.seed = static_cast<std::uint64_t>(flags.Integer("seed", 1, 0, (1LL << 62)));
  options.threads = static_cast<int>(flags.Integer("threads", 0, 0, 1024));
  options.constant_steps = static_cast<int>(flags.Integer("constant-steps", 200, 1, 1000000));
  const TrackedReference ref = LoadTrackedReference(ReadJsonFile(line.argument), &err);
  options.index = index.value_or(ref.problem.tracking_index);
  const CycleAnalysis analysis = AnalyzeCycle(ref.problem, ref.tape, options);
  nlohmann::json j = CycleAnalysisJson(analysis, ref.problem, options);
  j["reference"] = ref.is_result ? "result" : "passive";
  out << j.dump(2) << "\n";
  return 0;
}

int Simulate(const CommandLine& line, std::ostream& out, std::ostream& err) {
  const Flags& flags = line.flags;
  // The defaults and bounds of every simulation request (solver/run.h), here from flags.
  SimulationRequest request;
  const SimulationLimits limits;
  request.walkers = static_cast<int>(flags.Integer("walkers", request.walkers, 1, limits.max_walkers));
  request.steps = static_cast<int>(flags.Integer(
      "steps", request.steps, 1, std::min<long long>(limits.max_simulated_steps / request.walkers, INT_MAX)));
  request.seed = static_cast<std::uint64_t>(flags.Integer("seed", static_cast<long long>(request.seed), 0, (1LL << 62)));
  request.threads = static_cast<int>(flags.Integer("threads", 0, 0, 1024));
  request.record_walkers = static_cast<int>(flags.Integer("record-walkers", 0, 0, limits.max_record_walkers));
  request.record_steps = static_cast<int>(flags.Integer("record-steps", 0, 0, limits.max_record_steps));
  request.index = flags.Named<TrackingIndex>("index");
  if (const std::optional<Scuffing> scuffing = flags.Named<Scuffing>("scuffing")) {
    request.scuffing = *scuffing;
  }
  const nlohmann::json result = RunSimulation(ReadJsonFile(line.argument), request, &err);
  out << result.dump(2) << "\n";
  return 0;
}

int Export(const CommandLine& line, std::ostream& out, std::ostream&) {
  const Flags& flags = line.flags;
  const std::string format = flags.String("format", "");
  if (format != "csv" && format != "npz") throw UsageError("--format must be csv or npz (got \"" + format + "\")", "export");
  const std::string table = flags.String("table", "");
  if (format == "npz" && !table.empty()) throw UsageError("--table is for csv; npz holds every table", "export");
  const nlohmann::json document = ReadJsonFile(line.argument);
  std::string bytes;
  try {
    bytes = format == "csv" ? ExportCsv(document, table) : ExportNpz(document);
  } catch (const InputError& e) {
    if (e.pointer() == "table") throw UsageError("--table " + e.detail(), "export");
    throw;
  }
  const std::string output = flags.String("output", "");
  if (output.empty()) {
    out << bytes << std::flush;
    return 0;
  }
  std::ofstream file(output, std::ios::binary);
  if (!file || !(file << bytes) || !file.flush()) throw UsageError("cannot write " + output);
  return 0;
}

// Plans a sweep exactly as POST /api/v1/sweeps does, stores it, and with --wait 1 follows it
// until every point is final, then prints its table. Workers on the same store run it.
int Sweep(const CommandLine& line, std::ostream& out, std::ostream& err) {
  const Flags& flags = line.flags;
  const std::string location = StoreLocation(flags);
  const bool wait = flags.Switch("wait");
  ApiLimits limits;
  limits.max_queued = static_cast<int>(flags.Integer("max-queued", limits.max_queued, 0, 1000000));
  const SweepPlan plan = PlanSweep(ReadJsonFile(line.argument), limits);
  const std::unique_ptr<JobStore> store = OpenJobStore(location);
  SweepRecord sweep = store->CreateSweep(plan.request, plan.overrides, plan.solves, limits.max_queued);
  err << "rlc sweep " << sweep.id << ": " << sweep.points.size() << " points queued on " << DescribeLocation(location)
      << "\n";
  if (!wait) {
    out << SweepStatusJson(*store, sweep).dump(2) << "\n";
    return 0;
  }
  const auto start = std::chrono::steady_clock::now();
  std::string last;
  for (;;) {
    sweep = AdvanceSweep(*store, sweep);
    const nlohmann::json status = SweepStatusJson(*store, sweep);
    if (status["counts"].dump() != last) {
      last = status["counts"].dump();
      err << "rlc sweep " << sweep.id << ": " << last << "\n";
    }
    if (status["state"] != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  nlohmann::json table = SweepTableJson(*store, sweep);
  table["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out << table.dump(2) << "\n";
  const std::string state = SweepStatusJson(*store, sweep)["state"];
  return state == "succeeded" ? 0 : state == "unverified" ? 3 : 1;
}

// Cancels a sweep (every point that has not ended, and those still to come) or one job, by id.
int Cancel(const CommandLine& line, std::ostream& out, std::ostream&) {
  const std::string location = StoreLocation(line.flags);
  if (!IsPostgresLocation(location) && !std::filesystem::exists(location)) {
    throw UsageError("no store at " + location, "cancel");
  }
  const std::unique_ptr<JobStore> store = OpenJobStore(location);
  const std::string& id = line.argument;
  if (const std::optional<SweepRecord> sweep = store->GetSweep(id)) {
    const std::string state = SweepStatusJson(*store, *sweep)["state"];
    if (state != "running") throw Refusal("sweep " + id + " has ended (" + state + "): nothing to cancel");
    out << SweepStatusJson(*store, CancelSweep(*store, *sweep)).dump(2) << "\n";
    return 0;
  }
  const std::optional<JobRecord> job = store->Get(id);
  if (!job) throw Refusal("no sweep or job with id " + id + " in " + DescribeLocation(location));
  if (!store->RequestCancel(id)) {
    throw Refusal(ToString(job->kind) + " " + id + " has ended (" + ToString(job->state) + "): nothing to cancel");
  }
  out << JobJson(*store->Get(id)).dump(2) << "\n";
  return 0;
}

// The commands: name, what it does, its positional argument, its flags (name, value, help;
// value "" for a switch, which takes no value or 0/1), and the function that runs it.
struct FlagSpec {
  std::string name;
  std::string value;
  std::string help;
};
struct CommandSpec {
  std::string name;
  std::string summary;
  std::string argument;  // "" for none
  std::string argument_help;
  std::vector<FlagSpec> flags;
  int (*run)(const CommandLine&, std::ostream&, std::ostream&);
};

const std::vector<FlagSpec> kStoreFlags = {
    {"store", "STORE", "an SQLite file (default data/rlc.db; RLC_STORE) or a PostgreSQL URL, postgres://user:password@host:5432/database"},
    {"db", "PATH", "the SQLite file (earlier versions' flag; RLC_DB)"}};

std::vector<FlagSpec> WithStore(std::vector<FlagSpec> flags) {
  flags.insert(flags.begin(), kStoreFlags.begin(), kStoreFlags.end());
  return flags;
}

const std::vector<CommandSpec>& Commands() {
  static const std::vector<FlagSpec> walk = {
      {"walkers", "W", "walkers (default 20)"},
      {"steps", "N", "steps each"},
      {"seed", "S", "the first walker's seed (default 1); the same seed gives the same answer"},
      {"index", "time|phase", "the tracking index (default: the problem's)"},
      {"threads", "T", "threads (default: one per core)"}};
  static const std::vector<FlagSpec> job_limits = {
      {"cpu-seconds", "S", "CPU seconds per job (default 900; RLC_CPU_SECONDS)"},
      {"memory-mb", "M", "memory per job in MB (default 4000; RLC_MEMORY_MB)"},
      {"lease-seconds", "L", "a job's lease, extended while it runs (default 10; RLC_LEASE_SECONDS)"},
      {"grace-seconds", "G", "on shutdown, how long a running job may take to finish before it is put back in the queue (default 20; RLC_GRACE_SECONDS)"},
      {"max-db-mb", "MB", "an SQLite database's size limit; 0: none (RLC_MAX_DB_MB)"}};
  const auto join = [](std::vector<FlagSpec> a, const std::vector<FlagSpec>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  static const std::vector<CommandSpec> commands = {
      {"passive", "Newton on the return map: the passive cycle's state, period and eigenvalues", "PROBLEM.json",
       "a problem (its model and nominal terrain)", {}, &Passive},
      {"deadbeat", "the SLIP's deadbeat leg-angle law over the problem's terrain range", "PROBLEM.json",
       "a slip problem", {{"points", "P", "ground heights (default 21)"}}, &Deadbeat},
      {"solve", "the robust limit cycle (Ipopt's iterations on stderr)", "PROBLEM.json", "the problem",
       {{"output", "RESULT.json", "write the result there and print a summary (-o)"},
        {"warm-start", "RESULT.json", "start from a previous result (of the same model; other knots or samples are laid out on its cycle)"}},
       &Solve},
      {"simulate", "walkers on rough terrain", "FILE",
       "a problem (its passive cycle is walked) or a solve result (its tape and S)",
       join(walk, {{"record-walkers", "R", "walkers whose trajectories are returned, for plots"},
                   {"record-steps", "M", "of those, how many steps"},
                   {"scuffing", "fall|ignored", "ignored: a foot below the ground at the crossing is no trip (default fall)"}}),
       &Simulate},
      {"analyze", "return-map eigenvalues, constant-terrain range, falls, mean first-passage time", "FILE",
       "a problem or a solve result", join(walk, {{"constant-steps", "M", "steps per constant terrain value (default 200)"}}),
       &Analyze},
      {"export", "a result's tape and samples, or a simulation's walkers and trajectories, as CSV (one table) or npz (all)",
       "FILE", "a solve or simulation result",
       {{"format", "csv|npz", "the file format (required)"},
        {"table", "NAME", "csv: tape or samples (a result), walkers or trajectories (a simulation)"},
        {"output", "OUT", "write there instead of stdout (-o)"}},
       &Export},
      {"sweep", "queues a sweep (a base problem over a grid or list of overrides) for the store's workers", "SWEEP.json",
       "the sweep",
       WithStore({{"wait", "", "follow it and print its table (point, overrides, objective, mean steps, survival)"},
                  {"max-queued", "N", "refuse it when the queue would exceed N jobs"}}),
       &Sweep},
      {"cancel", "cancels a sweep (every point not ended, and those still to come) or a job", "ID",
       "a sweep's or a job's id", WithStore({}), &Cancel},
      {"serve", "the HTTP service and its workers (each flag also from RLC_<FLAG>, e.g. RLC_PORT)", "", "",
       WithStore(join({{"bind", "ADDRESS", "default 127.0.0.1; another address needs --token"},
                       {"port", "PORT", "default 8080"},
                       {"workers", "W", "worker processes (default: one per core)"},
                       {"static", "DIR", "the viewer's files (default static; RLC_STATIC_DIR)"},
                       {"token", "T", "required as Authorization: Bearer T (prefer RLC_TOKEN)"},
                       {"max-queued", "N", "queued jobs beyond which submissions get 429 (default 200)"},
                       {"max-queued-per-client", "N", "queued jobs one client may have (RLC_MAX_QUEUED_PER_CLIENT)"},
                       {"allowed-hosts", "NAME,...", "Host names answered besides loopback and the bound address (RLC_ALLOWED_HOSTS)"},
                       {"request-timeout", "S", "seconds a whole request may take (RLC_REQUEST_TIMEOUT)"},
                       {"max-connections", "N", "open connections at most (RLC_MAX_CONNECTIONS)"}},
                      job_limits)),
       &Serve},
      {"worker", "a worker process beside a running server, on any host that reaches the store", "", "",
       WithStore(join({{"exit-when-idle", "", "exit once the queue is empty"}}, job_limits)), &Worker},
  };
  return commands;
}

const CommandSpec* FindCommand(const std::string& name) {
  for (const CommandSpec& c : Commands()) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

std::string VersionText() {
  return std::string("rlc ") + kVersion + " (source commit " + kSourceCommit + ")\n";
}

std::string Overview() {
  std::ostringstream text;
  text << "usage: rlc COMMAND [ARGUMENT] [--flag value | --flag=value ...]\n"
       << "Robust limit cycles for legged locomotion on unknown terrain (Dai & Tedrake, CDC 2012).\n"
       << "Every command prints JSON on stdout and exits 2 on bad input, 1 when a computation fails.\n\ncommands:\n";
  for (const CommandSpec& c : Commands()) {
    char line[160];
    std::snprintf(line, sizeof line, "  %-10s %-14s %s\n", c.name.c_str(), c.argument.c_str(), c.summary.c_str());
    text << line;
  }
  text << "\n  rlc COMMAND --help (or rlc help COMMAND): the command's flags\n  rlc --version: "
       << "the version and source commit\n";
  return text.str();
}

// A command's parser. Every flag is text here (the command checks its values); a switch takes no
// value, or 0/1 (--wait, --wait 1, --wait=0).
std::unique_ptr<CLI::App> MakeParser(const CommandSpec& command, std::string* argument,
                                     std::map<std::string, std::string>* values) {
  auto app = std::make_unique<CLI::App>(command.summary, "rlc " + command.name);
  app->get_formatter()->column_width(30);
  if (!command.argument.empty()) app->add_option(command.argument, *argument, command.argument_help)->required();
  for (const FlagSpec& flag : command.flags) {
    const std::string names = flag.name == "output" ? "-o,--output" : "--" + flag.name;
    CLI::Option* option = app->add_option(names, (*values)[flag.name], flag.help);
    if (flag.value.empty()) {
      option->expected(0, 1)->default_str("1")->type_name("[0|1]");
    } else {
      option->type_name(flag.value);
    }
  }
  return app;
}

// Parses a command's arguments; false when --help was asked for (and printed on `out`).
bool ParseCommand(const CommandSpec& command, const std::vector<std::string>& args, std::ostream& out,
                  CommandLine* line) {
  std::string argument;
  std::map<std::string, std::string> values;
  const std::unique_ptr<CLI::App> app = MakeParser(command, &argument, &values);
  std::vector<std::string> rest(args.rbegin(), args.rend() - 1);  // CLI11 takes them in reverse
  try {
    app->parse(rest);
  } catch (const CLI::CallForHelp&) {
    out << app->help();
    return false;
  } catch (const CLI::ParseError& e) {
    throw UsageError(command.name + ": " + e.what(), command.name);
  }
  std::map<std::string, std::string> given;
  for (const FlagSpec& flag : command.flags) {
    if (app->get_option(flag.name == "output" ? "--output" : "--" + flag.name)->count() > 0) {
      given[flag.name] = values[flag.name];
    }
  }
  *line = CommandLine{argument, Flags(command.name, std::move(given))};
  return true;
}

}  // namespace

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  try {
    if (args.empty()) {
      err << Overview();
      return 2;
    }
    if (args[0] == "--version" || args[0] == "version") {
      out << VersionText();
      return 0;
    }
    const bool help = args[0] == "help" || args[0] == "--help" || args[0] == "-h";
    if (help && args.size() == 1) {
      out << Overview();
      return 0;
    }
    const std::string name = help ? args[1] : args[0];
    const CommandSpec* command = FindCommand(name);
    if (!command) throw UsageError("unknown command " + name);
    if (help) {
      std::string argument;
      std::map<std::string, std::string> values;
      out << MakeParser(*command, &argument, &values)->help();
      return 0;
    }
    CommandLine line{"", Flags(name, {})};
    if (!ParseCommand(*command, args, out, &line)) return 0;
    return command->run(line, out, err);
  } catch (const InputError& e) {
    err << "rlc: " << e.what() << "\n";
    return 2;
  } catch (const UsageError& e) {
    err << "rlc: " << e.what() << " (see rlc " << (e.command.empty() ? "" : e.command + " ") << "--help)\n";
    return 2;
  } catch (const Refusal& e) {
    err << "rlc: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "rlc: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace rlc

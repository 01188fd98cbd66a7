#include "server/cli.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"
#include "solver/run.h"
#include "solver/verification.h"
#include "server/serve.h"
#include "server/store/open_job_store.h"
#include "server/sweep.h"
#include "server/worker.h"
#include "models/slip.h"
#include "solver/analysis.h"
#include "solver/deadbeat.h"
#include "solver/export.h"
#include "solver/simulator.h"

namespace rlc {
namespace {

constexpr const char* kUsage =
    "usage:\n"
    "  rlc passive PROBLEM.json\n"
    "  rlc deadbeat PROBLEM.json [--points P]   (slip: the deadbeat leg-angle law over the terrain range)\n"
    "  rlc solve PROBLEM.json [-o RESULT.json] [--warm-start RESULT.json]\n"
    "  rlc simulate FILE --walkers W --steps N --seed S [--index time|phase] [--threads T]\n"
    "               [--scuffing fall|ignored]   (ignored: a foot below the ground at the crossing is no trip)\n"
    "               [--record-walkers R --record-steps M]   (their trajectories, for plots)\n"
    "     FILE: a problem (its passive cycle is walked) or a solve result (its tape and S)\n"
    "  rlc analyze FILE [--walkers W] [--steps N] [--seed S] [--index time|phase] [--threads T]\n"
    "               [--constant-steps M]   (return-map eigenvalues, constant-terrain range, falls, MFPT)\n"
    "  rlc serve [--bind 127.0.0.1] [--port 8080] [--store STORE] [--workers W] [--static DIR]\n"
    "            [--token T] [--cpu-seconds S] [--memory-mb M] [--max-queued N] [--lease-seconds L]\n"
    "            [--max-db-mb MB]   (an SQLite database's size limit; 0: none)\n"
    "            [--max-queued-per-client N] [--allowed-hosts NAME,...] [--request-timeout S]\n"
    "            [--max-connections N]\n"
    "     (each flag also from the environment: RLC_BIND, RLC_PORT, RLC_STORE, RLC_WORKERS,\n"
    "      RLC_STATIC_DIR, RLC_TOKEN, RLC_CPU_SECONDS, RLC_MEMORY_MB, RLC_MAX_QUEUED, RLC_MAX_DB_MB,\n"
    "      RLC_MAX_QUEUED_PER_CLIENT, RLC_ALLOWED_HOSTS, RLC_REQUEST_TIMEOUT, RLC_MAX_CONNECTIONS)\n"
    "  rlc worker --store STORE [--cpu-seconds S] [--memory-mb M] [--lease-seconds L] [--exit-when-idle 1]\n"
    "             [--max-db-mb MB]\n"
    "     STORE: an SQLite file (default data/rlc.db; --db PATH and RLC_DB also name it) or a\n"
    "     PostgreSQL URL, postgres://user:password@host:5432/database, shared by workers on any host\n"
    "  rlc export FILE --format csv|npz [--table NAME] [-o OUT]\n"
    "     a result's tape and samples, or a simulation's walkers and recorded trajectories, for\n"
    "     analysis tools: CSV (one table: tape or samples; walkers or trajectories) or npz (all)\n"
    "  rlc sweep SWEEP.json [--store STORE] [--wait 1] [--max-queued N]\n"
    "     queues a sweep (a base problem over a grid or list of overrides) for the store's workers;\n"
    "     --wait 1 follows it and prints its table (point, overrides, objective, mean steps, survival)\n";

// A command-line usage error (exit 2), like InputError but for flags.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UsageError("cannot open " + path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return ParseJsonText(buffer.str());
}

// Flags of the form --name value; each may appear once and must be known.
class Flags {
 public:
  Flags(const std::vector<std::string>& args, std::size_t first,
        const std::vector<std::string>& known) {
    for (std::size_t i = first; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (a.rfind("--", 0) != 0 && a != "-o") throw UsageError("unexpected argument " + a);
      const std::string name = a == "-o" ? "output" : a.substr(2);
      if (std::find(known.begin(), known.end(), name) == known.end()) {
        throw UsageError("unknown flag --" + name);
      }
      if (i + 1 >= args.size()) throw UsageError("--" + name + " needs a value");
      if (!values_.emplace(name, args[++i]).second) throw UsageError("--" + name + " given twice");
    }
  }
  long long Integer(const std::string& name, long long fallback, long long lo, long long hi) const {
    const auto it = values_.find(name);
    if (it == values_.end()) return fallback;
    const std::optional<long long> v = ParseIntegerText(it->second, lo, hi);
    if (!v) {
      throw UsageError("--" + name + " must be an integer in [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "] (got " + it->second + ")");
    }
    return *v;
  }
  // A flag, else the environment variable, else the fallback.
  std::string StringOrEnv(const std::string& name, const char* env, const std::string& fallback) const {
    const auto it = values_.find(name);
    if (it != values_.end()) return it->second;
    const char* value = std::getenv(env);
    return value && *value ? std::string(value) : fallback;
  }
  long long IntegerOrEnv(const std::string& name, const char* env, long long fallback, long long lo, long long hi) {
    if (!values_.count(name)) {
      const char* value = std::getenv(env);
      if (value && *value) values_[name] = value;
    }
    return Integer(name, fallback, lo, hi);
  }
  std::string String(const std::string& name, const std::string& fallback) const {
    const auto it = values_.find(name);
    return it == values_.end() ? fallback : it->second;
  }

 private:
  std::map<std::string, std::string> values_;
};

int Passive(const std::vector<std::string>& args, std::ostream& out) {
  if (args.size() != 2) throw UsageError("passive takes one PROBLEM.json");
  out << RunPassive(ReadJsonFile(args[1])).dump(2) << "\n";
  return 0;
}

// The deadbeat law of the SLIP's nominal apex (its apex_height and apex_speed parameters) over the
// problem's terrain range.
int Deadbeat(const std::vector<std::string>& args, std::ostream& out) {
  if (args.size() < 2 || args[1].rfind("-", 0) == 0) throw UsageError("deadbeat needs a PROBLEM.json");
  const Flags flags(args, 2, {"points"});
  const Problem problem = ParseProblem(ReadJsonFile(args[1]));
  const auto* slip = dynamic_cast<const Slip*>(problem.model.get());
  if (!slip) throw InputError("/model/name", "the deadbeat law is defined for the slip model (got \"" + problem.model->name() + "\")");
  const int points = static_cast<int>(flags.Integer("points", 21, 2, 10001));
  const DeadbeatLaw law = ComputeDeadbeatLaw(*slip, slip->NominalApex(), problem.terrain_nominal,
                                             problem.terrain.low(), problem.terrain.high(), points);
  out << DeadbeatLawJson(law).dump(2) << "\n";
  return 0;
}

int Solve(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.size() < 2 || args[1].rfind("-", 0) == 0) throw UsageError("solve needs a PROBLEM.json");
  const Flags flags(args, 2, {"output", "warm-start"});
  nlohmann::json document = ReadJsonFile(args[1]);
  if (const std::string warm = flags.String("warm-start", ""); !warm.empty()) {
    document = WithWarmStart(std::move(document), ReadJsonFile(warm));
  }
  SolveOptions options;
  options.progress = [&err](const IterationProgress& p) {
    char line[160];
    std::snprintf(line, sizeof line, "iter %5d  objective %.8e  violation %.3e  dual %.3e  %.1f s\n",
                  p.iteration, p.objective, p.constraint_violation, p.dual_infeasibility, p.elapsed_seconds);
    err << line << std::flush;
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
  if (!store.empty() && !db.empty()) throw UsageError("give --store or --db, not both");
  if (!store.empty()) return store;
  if (!db.empty()) return db;
  return flags.StringOrEnv("store", "RLC_STORE", flags.StringOrEnv("db", "RLC_DB", "data/rlc.db"));
}

int Worker(const std::vector<std::string>& args) {
  Flags flags(args, 1, {"store", "db", "cpu-seconds", "memory-mb", "lease-seconds", "exit-when-idle", "max-db-mb"});
  WorkerOptions options;
  options.store = StoreLocation(flags);
  options.cpu_seconds_per_job = static_cast<double>(flags.IntegerOrEnv("cpu-seconds", "RLC_CPU_SECONDS", 900, 1, 86400));
  options.memory_bytes_per_job = 1e6 * static_cast<double>(flags.IntegerOrEnv("memory-mb", "RLC_MEMORY_MB", 4000, 64, 1000000));
  options.lease_seconds = static_cast<double>(flags.Integer("lease-seconds", 10, 1, 3600));
  options.exit_when_idle = flags.Integer("exit-when-idle", 0, 0, 1) == 1;
  options.max_db_bytes = flags.IntegerOrEnv("max-db-mb", "RLC_MAX_DB_MB", 0, 0, 1 << 30) << 20;
  struct sigaction action {};
  action.sa_handler = StopWorker;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  return RunWorker(options, g_worker_stop);
}

int Serve(const std::vector<std::string>& args) {
  Flags flags(args, 1, {"bind", "port", "store", "db", "workers", "static", "token", "cpu-seconds", "memory-mb", "max-queued",
                        "max-queued-per-client", "lease-seconds", "max-db-mb", "allowed-hosts", "request-timeout",
                        "max-connections"});
  ServeOptions options;
  options.bind = flags.StringOrEnv("bind", "RLC_BIND", "127.0.0.1");
  options.port = static_cast<int>(flags.IntegerOrEnv("port", "RLC_PORT", 8080, 1, 65535));
  options.store = StoreLocation(flags);
  options.workers = static_cast<int>(flags.IntegerOrEnv("workers", "RLC_WORKERS", 0, 0, 256));
  options.static_dir = flags.StringOrEnv("static", "RLC_STATIC_DIR", "static");
  options.token = flags.StringOrEnv("token", "RLC_TOKEN", "");
  options.worker.cpu_seconds_per_job = static_cast<double>(flags.IntegerOrEnv("cpu-seconds", "RLC_CPU_SECONDS", 900, 1, 86400));
  options.worker.memory_bytes_per_job = 1e6 * static_cast<double>(flags.IntegerOrEnv("memory-mb", "RLC_MEMORY_MB", 4000, 64, 1000000));
  options.worker.lease_seconds = static_cast<double>(flags.Integer("lease-seconds", 10, 1, 3600));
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

int Analyze(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.size() < 2 || args[1].rfind("--", 0) == 0) throw UsageError("analyze needs a FILE");
  const Flags flags(args, 2, {"walkers", "steps", "seed", "index", "threads", "constant-steps"});
  // Flags first: a bad one is reported before any work.
  const std::string index = flags.String("index", "");
  if (!index.empty() && index != "time" && index != "phase") {
    throw UsageError("--index must be time or phase (got " + index + ")");
  }
  AnalysisOptions options;
  options.walkers = static_cast<int>(flags.Integer("walkers", 20, 1, 100000));
  options.steps = static_cast<int>(flags.Integer("steps", 1000, 1, 100000000));
  options.seed = static_cast<std::uint64_t>(flags.Integer("seed", 1, 0, (1LL << 62)));
  options.threads = static_cast<int>(flags.Integer("threads", 0, 0, 1024));
  options.constant_steps = static_cast<int>(flags.Integer("constant-steps", 200, 1, 1000000));
  const TrackedReference ref = LoadTrackedReference(ReadJsonFile(args[1]), &err);
  options.index = index.empty() ? ref.problem.tracking_index : ParseTrackingIndex(index, "--index");
  const CycleAnalysis analysis = AnalyzeCycle(ref.problem, ref.tape, options);
  nlohmann::json j = CycleAnalysisJson(analysis, ref.problem, options);
  j["reference"] = ref.is_result ? "result" : "passive";
  out << j.dump(2) << "\n";
  return 0;
}

int Simulate(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.size() < 2 || args[1].rfind("--", 0) == 0) throw UsageError("simulate needs a FILE");
  const Flags flags(args, 2, {"walkers", "steps", "seed", "index", "threads", "record-walkers", "record-steps", "scuffing"});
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
  if (const std::string index = flags.String("index", ""); !index.empty()) {
    if (index != "time" && index != "phase") throw UsageError("--index must be time or phase (got " + index + ")");
    request.index = ParseTrackingIndex(index, "--index");
  }
  if (const std::string scuffing = flags.String("scuffing", ""); !scuffing.empty()) {
    if (scuffing != "fall" && scuffing != "ignored") {
      throw UsageError("--scuffing must be fall or ignored (got " + scuffing + ")");
    }
    request.scuffing = ParseScuffing(scuffing, "--scuffing");
  }
  const nlohmann::json result = RunSimulation(ReadJsonFile(args[1]), request, &err);
  out << result.dump(2) << "\n";
  return 0;
}

int Export(const std::vector<std::string>& args, std::ostream& out) {
  if (args.size() < 2 || args[1].rfind("-", 0) == 0) throw UsageError("export needs a FILE");
  const Flags flags(args, 2, {"format", "table", "output"});
  const std::string format = flags.String("format", "");
  if (format != "csv" && format != "npz") throw UsageError("--format must be csv or npz (got \"" + format + "\")");
  const std::string table = flags.String("table", "");
  if (format == "npz" && !table.empty()) throw UsageError("--table is for csv; npz holds every table");
  const nlohmann::json document = ReadJsonFile(args[1]);
  std::string bytes;
  try {
    bytes = format == "csv" ? ExportCsv(document, table) : ExportNpz(document);
  } catch (const InputError& e) {
    if (e.pointer() == "table") throw UsageError("--table " + e.detail());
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
int Sweep(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.size() < 2 || args[1].rfind("--", 0) == 0) throw UsageError("sweep needs a SWEEP.json");
  const Flags flags(args, 2, {"store", "db", "wait", "max-queued"});
  const std::string location = StoreLocation(flags);
  const bool wait = flags.Integer("wait", 0, 0, 1) == 1;
  ApiLimits limits;
  limits.max_queued = static_cast<int>(flags.Integer("max-queued", limits.max_queued, 0, 1000000));
  const SweepPlan plan = PlanSweep(ReadJsonFile(args[1]), limits);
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
  return SweepStatusJson(*store, sweep)["state"] == "succeeded" ? 0 : 1;
}

}  // namespace

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "help") {
      (args.empty() ? err : out) << kUsage;
      return args.empty() ? 2 : 0;
    }
    if (args[0] == "passive") return Passive(args, out);
    if (args[0] == "deadbeat") return Deadbeat(args, out);
    if (args[0] == "solve") return Solve(args, out, err);
    if (args[0] == "serve") return Serve(args);
    if (args[0] == "worker") return Worker(args);
    if (args[0] == "simulate") return Simulate(args, out, err);
    if (args[0] == "analyze") return Analyze(args, out, err);
    if (args[0] == "sweep") return Sweep(args, out, err);
    if (args[0] == "export") return Export(args, out);
    throw UsageError("unknown command " + args[0]);
  } catch (const InputError& e) {
    err << "rlc: " << e.what() << "\n";
    return 2;
  } catch (const UsageError& e) {
    err << "rlc: " << e.what() << " (see rlc --help)\n";
    return 2;
  } catch (const std::exception& e) {
    err << "rlc: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace rlc

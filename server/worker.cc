#include "server/worker.h"

#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <functional>
#include <cstdio>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "common/sanitizers.h"
#include "common/version.h"
#include "server/store/open_job_store.h"
#include "server/store_health.h"
#include "server/sweep.h"
#include "solver/problem.h"
#include "solver/run.h"

namespace rlc {
namespace {

std::string UniqueWorkerName() {
  char host[256] = {0};
  gethostname(host, sizeof host - 1);
  std::random_device rd;
  char suffix[9];
  std::snprintf(suffix, sizeof suffix, "%08x", rd());
  return std::string(host) + ":" + std::to_string(getpid()) + ":" + suffix;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The body was validated at submission (Api::SubmitSimulation, or a sweep's plan).
SimulationRequest ParseSimulationBody(const nlohmann::json& body) {
  JsonObjectReader reader(body, "");
  reader.String("solve_id");
  SimulationRequest r = ReadSimulationRequest(reader);
  reader.Finish();
  r.threads = 1;  // one core per job: the supervisor runs one worker per core
  return r;
}

// Records a job's outcome with `write` (Complete or Fail), trying again every second while the
// store cannot be used (a full disk, a database restarting), so that a finished job is not lost to
// a moment's outage; the worker kills a job's process if its lease is lost meanwhile. False when
// the store refused it (the lease was lost), stayed unusable for the whole patience, or `stop` was
// set.
bool RecordOutcome(const std::function<bool()>& write, const std::atomic<bool>* stop = nullptr) {
  constexpr int kPatienceSeconds = 600;
  for (int attempt = 0;; ++attempt) {
    try {
      return write();
    } catch (const StoreUnavailable&) {
      if (attempt >= kPatienceSeconds || (stop != nullptr && *stop)) return false;
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
  }
}

// The job's process: within the CPU and memory limits, and never beyond its worker's life.
void LimitJobProcess(const WorkerOptions& options) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the worker that holds the lease
  if (getppid() == 1) _exit(3);
  rlimit cpu{static_cast<rlim_t>(options.cpu_seconds_per_job), static_cast<rlim_t>(options.cpu_seconds_per_job + 5)};
  setrlimit(RLIMIT_CPU, &cpu);
#if !RLC_UNDER_ADDRESS_SANITIZER
  rlimit memory{static_cast<rlim_t>(options.memory_bytes_per_job), static_cast<rlim_t>(options.memory_bytes_per_job)};
  setrlimit(RLIMIT_AS, &memory);
#else
  // AddressSanitizer has reserved terabytes of shadow address space already: under an address-space
  // limit every allocation of the job would fail. The sanitizer build runs jobs without one.
#endif
}

// Solves, storing each iteration's progress and the outcome. The exit code of the job's process.
int RunSolveJob(JobStore& store, const WorkerOptions& options, const JobRecord& job, const std::string& worker) {
  bool lost = false;
  SolveOptions solve;
  solve.max_cpu_seconds = options.cpu_seconds_per_job;
  solve.progress = [&](const IterationProgress& p) {
    try {
      store.AppendLog(job.id, IterationLine(p));
      lost = !store.AppendProgress(job.id, worker, {p.iteration, p.objective, p.constraint_violation, p.elapsed_seconds});
    } catch (const StoreUnavailable&) {
      // The store is full or away: this iteration's progress is not kept, the solve goes on.
    }
    return !lost;
  };
  const SolveOutcome outcome = RunSolve(job.request, solve);
  if (lost) return 4;
  const std::string line = outcome.success ? "solved: objective " + std::to_string(outcome.objective_value)
                                           : outcome.message;
  // An unverified solve keeps its result (Ipopt converged; the verdict says which checks failed).
  const bool kept = outcome.status == "solved" || outcome.status == "unverified";
  const bool recorded = RecordOutcome([&] {
    store.AppendLog(job.id, line + "\n");
    return kept ? store.Complete(job.id, worker, outcome.result, outcome.objective_value, outcome.solver_status,
                                 VerdictSummaryJson(outcome))
                : store.Fail(job.id, worker, outcome.message);
  });
  return recorded ? 0 : 4;
}

// Walks the solve's result as the request says and stores the outcome. The exit code.
int RunSimulationJob(JobStore& store, const JobRecord& job, const std::string& worker) {
  const std::optional<nlohmann::json> solve = store.Result(job.parent_id);
  if (!solve) {
    store.Fail(job.id, worker, "the simulated solve " + job.parent_id + " has no result (deleted?)");
    return 0;
  }
  std::ostringstream log;
  const nlohmann::json result = RunSimulation(*solve, ParseSimulationBody(job.request), &log);
  const bool recorded = RecordOutcome([&] {
    store.AppendLog(job.id, log.str());
    return store.Complete(job.id, worker, result, result.value("mean_steps", 0.0), "simulated", nullptr);
  });
  return recorded ? 0 : 4;
}

// The child: runs the job against its own store connection and records the outcome.
[[noreturn]] void RunJobInChild(const WorkerOptions& options, const JobRecord& job, const std::string& worker) {
  LimitJobProcess(options);
  int code = 0;
  try {
    const std::unique_ptr<JobStore> opened = OpenJobStore(options.store, options.max_db_bytes);
    JobStore& store = *opened;
    // Every job records what computed it (also when it fails before any result).
    store.AppendLog(job.id, std::string("rlc ") + kVersion + ", source commit " + kSourceCommit + ", worker " + worker + "\n");
    code = job.kind == JobKind::kSolve ? RunSolveJob(store, options, job, worker) : RunSimulationJob(store, job, worker);
  } catch (const std::bad_alloc&) {
    try {
      OpenJobStore(options.store, options.max_db_bytes)->Fail(job.id, worker, "memory limit of " + std::to_string(options.memory_bytes_per_job / 1e9) + " GB exceeded");
    } catch (...) {
    }
    code = 5;
  } catch (const std::exception& e) {
    try {
      OpenJobStore(options.store, options.max_db_bytes)->Fail(job.id, worker, std::string("the job failed: ") + e.what());
    } catch (...) {
    }
    code = 6;
  }
  _exit(code);
}

// How the job's process ended, as its worker saw it.
struct ChildEnd {
  bool cancelled = false;  // the worker killed it on a cancel request
  bool released = false;   // the worker killed it at shutdown, after the grace period
  int status = 0;          // wait status
  rusage usage{};
};

// What the end of the job's process means for the job, where the process could not record it
// itself: cancelled, released (back to the queue), or killed (by a CPU limit or from outside:
// failed, saying which). Retried while the store cannot be used, like the process's own outcome;
// should that run out, the lease expires and the job is recovered as usual.
void SettleJob(JobStore& store, const WorkerOptions& options, const JobRecord& job, const std::string& name,
               const ChildEnd& end, const std::atomic<bool>& stop) {
  std::function<bool()> write;
  if (end.cancelled) {
    write = [&] { return store.MarkCancelled(job.id, name); };
  } else if (end.released) {
    write = [&] { return store.Release(job.id, name); };
  } else if (WIFSIGNALED(end.status)) {
    const int signal = WTERMSIG(end.status);
    // SIGXCPU at the soft CPU limit, SIGKILL at the hard one; a SIGKILL before the limit came
    // from outside (the OOM killer, an operator) and is reported as such.
    const double cpu = static_cast<double>(end.usage.ru_utime.tv_sec + end.usage.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(end.usage.ru_utime.tv_usec + end.usage.ru_stime.tv_usec);
    const bool cpu_limit = signal == SIGXCPU || (signal == SIGKILL && cpu >= options.cpu_seconds_per_job - 0.5);
    char used[32];
    std::snprintf(used, sizeof used, "%.1f", cpu);
    const std::string reason = cpu_limit ? "CPU time limit of " + std::to_string(static_cast<int>(options.cpu_seconds_per_job)) + " s exceeded"
                                         : "the job's process was killed by signal " + std::to_string(signal) + " after " +
                                               used + " s of CPU time (not by a limit of rlc's)";
    write = [&store, &job, &name, reason] {
      store.AppendLog(job.id, reason + "\n");
      return store.Fail(job.id, name, reason);
    };
  } else {
    return;  // the process recorded the outcome (or lost the lease)
  }
  if (!RecordOutcome(write, &stop)) {
    std::cerr << "rlc worker " << name << ": could not record the end of job " << job.id << "; its lease will expire\n";
  }
}

// Waits for the job's process to end, meanwhile extending the lease, killing the process on a
// cancel request, a lost lease, or when `stop` has been set for longer than the grace period.
ChildEnd WatchJob(JobStore& store, const WorkerOptions& options, const JobRecord& job, const std::string& name,
                  pid_t child, const std::atomic<bool>& stop) {
  ChildEnd end;
  auto last_extension = std::chrono::steady_clock::now();
  std::optional<std::chrono::steady_clock::time_point> stopping_since;
  while (wait4(child, &end.status, WNOHANG, &end.usage) != child) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    // A store that is briefly unreachable (a database restarting) skips a round; the job runs
    // on, and if the lease expires meanwhile another worker takes it and this one is refused.
    try {
      if (Seconds(last_extension) > options.lease_seconds / 3) {
        last_extension = std::chrono::steady_clock::now();
        if (!store.ExtendLease(job.id, name, options.lease_seconds)) {
          kill(child, SIGKILL);  // lost the lease: another worker owns the job now
        }
      }
      const std::optional<JobRecord> now = store.Get(job.id);
      if (!end.cancelled && now && now->cancel_requested) {
        end.cancelled = true;
        kill(child, SIGKILL);
      }
    } catch (const StoreUnavailable& e) {
      std::cerr << "rlc worker " << name << ": " << EscapeForLog(e.what()) << "\n";
    }
    if (stop && !stopping_since) stopping_since = std::chrono::steady_clock::now();
    if (stopping_since && !end.released && Seconds(*stopping_since) > options.grace_seconds) {
      end.released = true;
      kill(child, SIGKILL);
    }
  }
  return end;
}

// A point of a sweep ended, however: what follows it (its simulation, a point that starts from its
// result) is queued at once. Should this fail, reading the sweep queues it later.
void AdvanceSweepOf(JobStore& store, const JobRecord& job, const std::string& name) {
  if (job.kind != JobKind::kSolve || job.parent_id.empty()) return;
  try {
    if (const auto sweep = store.GetSweep(job.parent_id)) AdvanceSweep(store, *sweep);
  } catch (const std::exception& e) {
    std::cerr << "rlc worker " << name << ": could not advance sweep " << job.parent_id << ": " << EscapeForLog(e.what()) << "\n";
  }
}

}  // namespace

int RunWorker(const WorkerOptions& options, const std::atomic<bool>& stop) {
  const std::unique_ptr<JobStore> opened = OpenJobStore(options.store, options.max_db_bytes);
  JobStore& store = *opened;
  const std::string name = UniqueWorkerName();
  const double idle_wait = IsPostgresLocation(options.store) ? options.notified_poll_seconds : options.poll_seconds;
  std::cerr << "rlc worker " << name << ": serving " << DescribeLocation(options.store) << "\n";
  bool unavailable = false;
  while (!stop) {
    std::optional<JobRecord> job;
    try {
      store.RecoverExpiredLeases();
      job = store.Claim(name, options.lease_seconds);
    } catch (const StoreUnavailable& e) {
      // A database on another host may be restarting, a full disk or a read-only file may be
      // fixed while we run: wait and try again rather than exit, and say so once.
      if (!unavailable) std::cerr << "rlc worker " << name << ": waiting for the store: " << EscapeForLog(e.what()) << "\n";
      unavailable = true;
      std::this_thread::sleep_for(std::chrono::duration<double>(options.retry_seconds));
      continue;
    }
    if (unavailable) std::cerr << "rlc worker " << name << ": the store is usable again\n";
    unavailable = false;
    if (!job) {
      if (options.exit_when_idle) return 0;
      store.WaitForWork(idle_wait);
      continue;
    }
    std::cerr << "rlc worker " << name << ": running " << ToString(job->kind) << " " << job->id << "\n";
    std::cout.flush();
    std::cerr.flush();
    const pid_t child = fork();
    if (child < 0) {
      store.Release(job->id, name);
      std::this_thread::sleep_for(std::chrono::seconds(1));
      continue;
    }
    if (child == 0) RunJobInChild(options, *job, name);

    SettleJob(store, options, *job, name, WatchJob(store, options, *job, name, child, stop), stop);
    AdvanceSweepOf(store, *job, name);
  }
  return 0;
}

}  // namespace rlc

#pragma once
// Worker processes (DESIGN section 4). A worker claims jobs from the store and runs each in a
// child process of its own, with CPU-time and address-space limits: Ipopt 3.11 with MUMPS must not
// run in several threads of one process, and a MUMPS abort or a runaway solve then kills only that
// child. While the child runs, the worker extends the job's lease, watches for a cancel request
// (and kills the child on one), and records a crash or a limit as the job's failure.

#include <atomic>
#include <cstdint>
#include <string>

namespace rlc {

struct WorkerOptions {
  std::string store;  // an SQLite file or a postgres:// URL (OpenJobStore)
  double lease_seconds = 10.0;
  // Idle: how long to wait between claims when the queue was empty. A PostgreSQL store wakes the
  // worker by NOTIFY as soon as a job is queued, so it waits longer between its fallback polls.
  double poll_seconds = 0.25;
  double notified_poll_seconds = 2.0;
  // After the store failed (database unreachable), how long to wait before trying again.
  double retry_seconds = 2.0;
  double cpu_seconds_per_job = 900.0;
  double memory_bytes_per_job = 4.0e9;
  double grace_seconds = 20.0;  // on shutdown, how long a running job may take to finish
  bool exit_when_idle = false;  // for scripts and tests: stop when the queue is empty
  std::int64_t max_db_bytes = 0;  // > 0: the database's size limit (SqliteJobStore)
};

// Runs until `stop` is set (then lets a running job finish within the grace period, or puts it
// back in the queue). Returns the process exit code.
int RunWorker(const WorkerOptions& options, const std::atomic<bool>& stop);

}  // namespace rlc

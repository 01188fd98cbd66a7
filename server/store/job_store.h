#pragma once
// The job store of the HTTP service (DESIGN.md section 4): solve and simulation jobs, their
// queue, worker leases, progress, logs and results. The store sits behind this interface so that a
// shared multi-host store can be added without touching the solver or the HTTP layer;
// SqliteJobStore (sqlite_job_store.h) is the embedded single-host default, PostgresJobStore
// (postgres_job_store.h) the shared one; OpenJobStore (open_job_store.h) picks one by location.
//
// Job life cycle:
//   queued --Claim--> running --Complete--> succeeded
//                             --Fail------> failed
//                             --MarkCancelled--> cancelled
//                             --Release / lease expired--> queued (or failed after max_attempts,
//                                                                  or cancelled if requested)
//   queued --RequestCancel--> cancelled
//
// A worker holds a running job while the job's `worker` column names it. A lease that expired
// still counts as held until RecoverExpiredLeases takes it away; after that every call of the old
// worker (ExtendLease, AppendProgress, Complete, Fail, MarkCancelled, Release) is refused and
// changes nothing. Worker names must therefore be unique per worker process instance (e.g.
// host:pid:random), so that a restarted worker never inherits the leases of its predecessor.

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rlc {

enum class JobKind { kSolve, kSimulation };                                  // "solve", "simulation"
enum class JobState { kQueued, kRunning, kSucceeded, kFailed, kCancelled };  // "queued", "running",
                                                                             // "succeeded", "failed",
                                                                             // "cancelled"

std::string ToString(JobKind kind);
std::string ToString(JobState state);
std::optional<JobState> ParseJobState(const std::string& text);
std::optional<JobKind> ParseJobKind(const std::string& text);
// True for succeeded, failed and cancelled.
bool IsFinal(JobState state);

struct JobRecord {
  std::string id;  // opaque, URL-safe (16 lowercase hex characters), unique
  JobKind kind = JobKind::kSolve;
  JobState state = JobState::kQueued;
  std::string model;      // model name, for filtering
  std::string parent_id;  // for simulations: the solve they simulate ("" otherwise)
  nlohmann::json request;  // the submitted body, whole
  int attempts = 0;
  int max_attempts = 3;
  std::string worker;           // lease owner while running ("" when queued)
  double lease_expires_at = 0;  // unix seconds
  double created_at = 0;        // unix seconds
  double started_at = 0;        // start of the latest attempt (0 if never started)
  double finished_at = 0;       // 0 until final
  bool cancel_requested = false;
  std::string error;  // reason for failed/cancelled
  // Summary columns filled at completion (for lists).
  std::optional<double> objective_value;
  std::string solver_status;
  // A solve's verdict (solver/verification.h): {"status": "solved" or "unverified",
  // "failed_checks": [...], "explanation": "..."}; null for simulations and unfinished jobs. An
  // unverified solve is a succeeded job with its result kept: Ipopt converged, a check did not pass.
  nlohmann::json verdict;
  // Latest progress (for the status route); reset when a new attempt starts.
  std::optional<int> progress_iteration;
  std::optional<double> progress_objective, progress_violation, progress_elapsed;
};

struct ProgressPoint {
  int iteration = 0;
  double objective = 0;
  double violation = 0;
  double elapsed_seconds = 0;
};

struct SubmitRequest {
  JobKind kind = JobKind::kSolve;
  std::string model;
  std::string parent_id;
  nlohmann::json request;
  std::string idempotency_key;  // may be empty (no idempotency)
  std::string request_hash;     // hash of the canonical body
  int max_attempts = 3;         // values below 1 are stored as 1
  // Who submitted it ("" = nobody in particular), and how many queued jobs one submitter may
  // have (0 = no limit): Submit and CreateSweep throw StoreFull beyond it.
  std::string client;
  int max_queued_per_client = 0;
};

struct SubmitResult {
  JobRecord job;
  bool created = false;  // false when the idempotency key matched an existing job
};

struct ListFilter {
  std::optional<JobState> state;
  std::string model;  // "" = any model
  std::optional<JobKind> kind;
  std::string parent_id;  // "" = any; else only the simulations of this solve
  std::string cursor;  // "" = first page; otherwise ListPage::next_cursor of the previous page
  int limit = 50;      // clamped to [1, kMaxListLimit]
};

inline constexpr int kMaxListLimit = 1000;

struct ListPage {
  std::vector<JobRecord> jobs;
  std::string next_cursor;  // empty at the end
};

// A sweep: many solves of one base problem with values replaced by JSON pointer (server/sweep.h
// plans them). Each point is a solve job whose parent_id is the sweep's id, then a simulation of
// that solve, recorded on the point once submitted.
struct SweepPoint {
  int index = 0;
  nlohmann::json overrides;   // {"/terrain/distribution/high": 8, ...}
  std::string solve_id;
  std::string simulation_id;  // "" until the solve succeeded and its simulation was submitted
};

struct SweepRecord {
  std::string id;  // like job ids: 16 lowercase hex characters
  nlohmann::json request;  // the submitted body, whole
  double created_at = 0;
  std::vector<SweepPoint> points;  // by index
};

// Errors the HTTP layer maps to status codes.
struct StoreConflict : std::runtime_error {  // idempotency key reused with another body -> 409
  using runtime_error::runtime_error;
};
struct StoreFull : std::runtime_error {  // queued jobs at the limit -> 429
  using runtime_error::runtime_error;
};
struct StoreUnavailable : std::runtime_error {  // disk full, read-only, corrupt, locked -> 503
  using runtime_error::runtime_error;
};
// A malformed ListFilter::cursor throws std::invalid_argument (-> 400).

// Every method is safe to call from several threads and from several processes on the same
// database. Every method may throw StoreUnavailable.
class JobStore {
 public:
  virtual ~JobStore() = default;

  // Inserts a queued job. With a non-empty idempotency key that is already stored: returns the
  // stored job with created=false if request_hash matches, else throws StoreConflict. Throws
  // StoreFull when max_queued > 0 and at least max_queued jobs are queued. The idempotency check,
  // the limit check and the insert are one transaction.
  virtual SubmitResult Submit(const SubmitRequest& request, int max_queued) = 0;
  virtual std::optional<JobRecord> Get(const std::string& id) = 0;
  // Newest first (created_at, then id, descending); the cursor is opaque and stable under
  // concurrent inserts (jobs inserted after the first page was read are not returned by later
  // pages, and no job that existed is skipped or repeated).
  virtual ListPage List(const ListFilter& filter) = 0;
  // The oldest queued job of any kind, atomically: sets running, attempts+1, worker, started_at
  // and the lease, and clears the progress of earlier attempts. nullopt when the queue is empty.
  virtual std::optional<JobRecord> Claim(const std::string& worker, double lease_seconds) = 0;
  // Lease = now + lease_seconds. False when the worker no longer holds the job.
  virtual bool ExtendLease(const std::string& id, const std::string& worker,
                           double lease_seconds) = 0;
  // Appends a point and updates the latest-progress columns. False when the lease was lost.
  virtual bool AppendProgress(const std::string& id, const std::string& worker,
                              const ProgressPoint& point) = 0;
  // All points of the current attempt, in the order they were appended.
  virtual std::vector<ProgressPoint> Progress(const std::string& id) = 0;
  // Appends raw text (no newline added) to the job's log; ignored for unknown ids.
  virtual void AppendLog(const std::string& id, const std::string& text) = 0;
  // The concatenated log ("" for unknown ids).
  virtual std::string Log(const std::string& id) = 0;
  // running -> succeeded; the result is stored whole in the same transaction as the state
  // change, with the summary columns (`verdict`: null for a simulation). Refused (false, nothing
  // changed) if the worker lost its lease or the job is no longer running.
  virtual bool Complete(const std::string& id, const std::string& worker,
                        const nlohmann::json& result, std::optional<double> objective_value,
                        const std::string& solver_status, const nlohmann::json& verdict) = 0;
  // running -> failed (final, not retried). False if the lease was lost.
  virtual bool Fail(const std::string& id, const std::string& worker, const std::string& error) = 0;
  // queued -> cancelled at once; running -> cancel_requested (the worker sees it and calls
  // MarkCancelled). True also when a cancel was already requested; false if final or unknown.
  virtual bool RequestCancel(const std::string& id) = 0;
  // running -> cancelled. False if the lease was lost.
  virtual bool MarkCancelled(const std::string& id, const std::string& worker) = 0;
  // Puts a running job back in the queue (graceful shutdown) and gives back the attempt; a job
  // whose cancel was requested becomes cancelled instead. False if the lease was lost.
  virtual bool Release(const std::string& id, const std::string& worker) = 0;
  // Deletes a final or queued job with its progress, logs and result. False if running or
  // unknown.
  virtual bool Delete(const std::string& id) = 0;
  // Running jobs whose lease expired: back to queued if attempts < max_attempts, else failed with
  // error "lease expired after N attempts (worker died?)"; cancelled if a cancel was requested.
  // Returns how many jobs were changed.
  virtual int RecoverExpiredLeases() = 0;
  // The result of a succeeded job, whole; nullopt otherwise.
  virtual std::optional<nlohmann::json> Result(const std::string& id) = 0;
  virtual int CountQueued() = 0;
  // Stores a sweep with one queued solve job per point (solves[i] for point i, parent_id set to
  // the sweep's id), all in one transaction: all points or none. `overrides[i]` is point i's. A
  // point whose solves[i] is nullopt gets no job yet (solve_id ""; a warm start waits for its
  // neighbour) but counts against the queue: throws StoreFull when the queue cannot take every
  // point (max_queued > 0).
  virtual SweepRecord CreateSweep(const nlohmann::json& request,
                                  const std::vector<nlohmann::json>& overrides,
                                  const std::vector<std::optional<SubmitRequest>>& solves, int max_queued) = 0;
  virtual std::optional<SweepRecord> GetSweep(const std::string& id) = 0;
  // Records the solve of a point that had none; false (nothing changed) if the point is unknown or
  // already has one.
  virtual bool SetSweepSolve(const std::string& sweep_id, int point, const std::string& solve_id) = 0;
  // Records the simulation of a point; false (nothing changed) if the point is unknown or already
  // has one.
  virtual bool SetSweepSimulation(const std::string& sweep_id, int point,
                                  const std::string& simulation_id) = 0;
  // Blocks until a job may have been queued (submitted, released or re-queued after an expired
  // lease) or `timeout_seconds` passed, for a worker whose Claim found nothing; true when woken
  // early. The default only sleeps (polling); a store that can push wake-ups overrides it.
  virtual bool WaitForWork(double timeout_seconds);
  // Whether the store can read and write now (for /readyz); on false, *reason (if given) says
  // why. Never throws.
  virtual bool Healthy(std::string* reason) = 0;
  // Healthy() and, where the store can, a check of everything it holds (SQLite: PRAGMA
  // quick_check, which reads every page): for the start and after a failure, when Healthy()'s
  // quick look may miss a corrupt page. The default is Healthy(). Never throws.
  virtual bool CheckIntegrity(std::string* reason);
};

}  // namespace rlc

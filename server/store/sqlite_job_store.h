#pragma once
// The embedded default JobStore: one SQLite database file in WAL mode, shared by the `rlc serve`
// process and its worker processes on one host.
//
// Each SqliteJobStore object owns one connection, guarded by a mutex, so one object may be shared
// by threads; every process opens its own object (never carry one across fork()). Writes run in
// BEGIN IMMEDIATE transactions, so that concurrent writers queue on the busy timeout (5 s)
// instead of failing. The schema is migrated on open, by version number in PRAGMA user_version.
//
// SQLite errors that mean the database cannot be used now (full, read-only, I/O error, corrupt,
// cannot open, not a database, still locked after the busy timeout) throw StoreUnavailable with
// SQLite's message; other SQLite errors (programming errors) throw std::runtime_error.

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/store/job_store.h"

struct sqlite3;

namespace rlc {

class SqliteJobStore : public JobStore {
 public:
  // `path` is a file name or an SQLite URI ("file:/path/jobs.db?mode=ro"). The file is created
  // if missing (unless the URI says mode=ro). Throws StoreUnavailable if the file cannot be
  // opened or migrated, or was written by a newer schema version than this binary knows.
  // `max_bytes` > 0 bounds the file's size (rounded down to pages): writes beyond it throw
  // StoreUnavailable as on a full disk, and Healthy() reports the store full.
  explicit SqliteJobStore(const std::string& path, std::int64_t max_bytes = 0);
  ~SqliteJobStore() override;
  SqliteJobStore(const SqliteJobStore&) = delete;
  SqliteJobStore& operator=(const SqliteJobStore&) = delete;

  // The schema version this binary writes (PRAGMA user_version after opening).
  static int SchemaVersion();

  SubmitResult Submit(const SubmitRequest& request, int max_queued) override;
  std::optional<JobRecord> Get(const std::string& id) override;
  ListPage List(const ListFilter& filter) override;
  std::optional<JobRecord> Claim(const std::string& worker, double lease_seconds) override;
  bool ExtendLease(const std::string& id, const std::string& worker,
                   double lease_seconds) override;
  bool AppendProgress(const std::string& id, const std::string& worker,
                      const ProgressPoint& point) override;
  std::vector<ProgressPoint> Progress(const std::string& id) override;
  void AppendLog(const std::string& id, const std::string& text) override;
  std::string Log(const std::string& id) override;
  bool Complete(const std::string& id, const std::string& worker, const nlohmann::json& result,
                std::optional<double> objective_value, const std::string& solver_status) override;
  bool Fail(const std::string& id, const std::string& worker, const std::string& error) override;
  bool RequestCancel(const std::string& id) override;
  bool MarkCancelled(const std::string& id, const std::string& worker) override;
  bool Release(const std::string& id, const std::string& worker) override;
  bool Delete(const std::string& id) override;
  int RecoverExpiredLeases() override;
  std::optional<nlohmann::json> Result(const std::string& id) override;
  int CountQueued() override;
  SweepRecord CreateSweep(const nlohmann::json& request, const std::vector<nlohmann::json>& overrides,
                          const std::vector<std::optional<SubmitRequest>>& solves, int max_queued) override;
  std::optional<SweepRecord> GetSweep(const std::string& id) override;
  bool SetSweepSolve(const std::string& sweep_id, int point, const std::string& solve_id) override;
  bool SetSweepSimulation(const std::string& sweep_id, int point,
                          const std::string& simulation_id) override;
  bool Healthy(std::string* reason) override;
  bool CheckIntegrity(std::string* reason) override;

 private:
  // Records a job of a sweep point in `column` (solve_id or simulation_id) if it has none yet.
  bool SetSweepPointJob(const char* column, const std::string& sweep_id, int point, const std::string& job_id);
  void Configure();
  void Migrate();
  std::optional<JobRecord> GetLocked(const std::string& id);
  // Submit inside the caller's write transaction, with mutex_ held.
  SubmitResult SubmitLocked(const SubmitRequest& request, int max_queued);
  // Throws StoreFull when `jobs` more queued jobs of the request's client would exceed its limit.
  void RequireClientRoom(const SubmitRequest& request, std::int64_t jobs);
  // Why the database is full ("" if it is not): less than a megabyte left in its size limit or on
  // its disk. With mutex_ held.
  std::string FullReason();
  // Throws StoreUnavailable when full: new jobs leave the last megabyte to the running ones.
  void RequireRoomForNewJobs();

  std::mutex mutex_;
  sqlite3* db_ = nullptr;
  std::string path_;
  std::int64_t max_bytes_ = 0;
};

}  // namespace rlc

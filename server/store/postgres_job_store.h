#pragma once
// The shared JobStore: one PostgreSQL database (libpq), for an API server and workers on any
// number of hosts that reach it.
//
// Each PostgresJobStore object owns one connection, guarded by a mutex (one object may be shared
// by threads; never carry one across fork()), plus a second connection opened on the first
// WaitForWork that only LISTENs. Jobs are claimed with SELECT ... FOR UPDATE SKIP LOCKED, so that
// concurrent workers never wait on each other's claims; Submit, Release and a re-queueing
// RecoverExpiredLeases NOTIFY the schema's channel "rlc_jobs_<schema>" at commit, which wakes idle
// workers of that schema at once.
// Every timestamp (created_at, leases) is the database server's clock, so that leases are judged
// by one clock whatever the skew between the hosts. Tables live in the connection's current
// schema (the URL may set it: ?options=-csearch_path%3Dname); the schema is migrated on open, by
// version number in the table rlc_schema, under an advisory lock.
//
// Errors that mean the database cannot be used now (connection refused or lost, authentication,
// too many connections, shutdown, read-only standby, deadlock) throw StoreUnavailable with the
// server's message; a lost connection is re-opened on the next call. Other errors (programming
// errors) throw std::runtime_error.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/store/job_store.h"

namespace rlc {

namespace postgres_detail {
class Connection;
}

class PostgresJobStore : public JobStore {
 public:
  // `url` is a libpq connection URI (postgres://user:password@host:port/database?...) or a
  // key=value connection string. Throws StoreUnavailable if the server cannot be reached or the
  // schema cannot be migrated, or was written by a newer schema version than this binary knows.
  explicit PostgresJobStore(const std::string& url);
  ~PostgresJobStore() override;
  PostgresJobStore(const PostgresJobStore&) = delete;
  PostgresJobStore& operator=(const PostgresJobStore&) = delete;

  // The schema version this binary writes (rlc_schema.version after opening).
  static int SchemaVersion();
  // The URL with any password replaced by "***", for logs and error messages.
  static std::string Redact(const std::string& url);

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
  // LISTEN rlc_jobs_<schema> on the second connection; falls back to sleeping when it cannot listen.
  bool WaitForWork(double timeout_seconds) override;
  bool Healthy(std::string* reason) override;

 private:
  // Records a job of a sweep point in `column` (solve_id or simulation_id) if it has none yet.
  bool SetSweepPointJob(const char* column, const std::string& sweep_id, int point, const std::string& job_id);
  void Migrate();
  // The connection, re-opened if it was lost. Call with mutex_ held.
  postgres_detail::Connection& Db();
  std::optional<JobRecord> GetLocked(const std::string& id);
  // Submit inside the caller's transaction (holding the submit lock), with mutex_ held.
  SubmitResult SubmitLocked(const SubmitRequest& request, int max_queued);
  // Throws StoreFull when `jobs` more queued jobs of the request's client would exceed its limit.
  void RequireClientRoom(const SubmitRequest& request, std::int64_t jobs);

  const std::string url_;
  std::mutex mutex_;
  std::unique_ptr<postgres_detail::Connection> db_;
  std::mutex listen_mutex_;
  std::unique_ptr<postgres_detail::Connection> listener_;
};

}  // namespace rlc

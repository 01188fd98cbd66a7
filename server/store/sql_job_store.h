#pragma once
// The job state machine of job_store.h written once, in SQL both stores run: idempotent
// submission under the queue limits, claims, leases and their recovery, progress, cancellation,
// release and sweeps. SqliteJobStore and PostgresJobStore supply the connection (SqlDatabase, with
// their dialect's differences), the schema and its migrations, and what only they can tell
// (Healthy, CheckIntegrity, WaitForWork).

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/store/job_store.h"
#include "server/store/sql_database.h"

namespace rlc {

class SqlJobStore : public JobStore {
 public:
  SubmitResult Submit(const SubmitRequest& request, int max_queued) override;
  std::optional<JobRecord> Get(const std::string& id) override;
  ListPage List(const ListFilter& filter) override;
  std::optional<JobRecord> Claim(const std::string& worker, double lease_seconds) override;
  bool ExtendLease(const std::string& id, const std::string& worker, double lease_seconds) override;
  bool AppendProgress(const std::string& id, const std::string& worker, const ProgressPoint& point) override;
  std::vector<ProgressPoint> Progress(const std::string& id) override;
  void AppendLog(const std::string& id, const std::string& text) override;
  std::string Log(const std::string& id) override;
  bool Complete(const std::string& id, const std::string& worker, const nlohmann::json& result,
                std::optional<double> objective_value, const std::string& solver_status,
                const nlohmann::json& verdict) override;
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
  bool SetSweepSimulation(const std::string& sweep_id, int point, const std::string& simulation_id) override;

 protected:
  // The connection, with mutex_ held (PostgreSQL re-opens a lost one here).
  virtual store_detail::SqlDatabase& Db() = 0;

  // Guards the one connection: a store object may be shared by threads.
  std::mutex mutex_;

 private:
  std::optional<JobRecord> GetLocked(store_detail::SqlDatabase& db, const std::string& id);
  // Submit inside the caller's write transaction, with mutex_ held.
  SubmitResult SubmitLocked(store_detail::SqlDatabase& db, const SubmitRequest& request, int max_queued);
  // Throws StoreFull when the queue cannot take `jobs` more (max_queued > 0), or the request's
  // client its share of them.
  void RequireQueueRoom(store_detail::SqlDatabase& db, const SubmitRequest& request, std::int64_t jobs,
                        int max_queued);
  // Records a job of a sweep point in `column` (solve_id or simulation_id) if it has none yet.
  bool SetSweepPointJob(const char* column, const std::string& sweep_id, int point, const std::string& job_id);
};

}  // namespace rlc

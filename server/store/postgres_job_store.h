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

#include "server/store/sql_job_store.h"

namespace rlc {

namespace postgres_detail {
class Connection;
class PostgresDatabase;
}  // namespace postgres_detail

class PostgresJobStore : public SqlJobStore {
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

  // LISTEN rlc_jobs_<schema> on the second connection; falls back to sleeping when it cannot listen.
  bool WaitForWork(double timeout_seconds) override;
  bool Healthy(std::string* reason) override;

 protected:
  // The connection, re-opened if it was lost.
  store_detail::SqlDatabase& Db() override;

 private:
  void Migrate();

  const std::string url_;
  std::unique_ptr<postgres_detail::Connection> connection_;
  std::unique_ptr<postgres_detail::PostgresDatabase> db_;
  std::mutex listen_mutex_;
  std::unique_ptr<postgres_detail::Connection> listener_;
};

}  // namespace rlc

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
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "server/store/sql_job_store.h"

struct sqlite3;

namespace rlc {

namespace store_detail {
class SqliteDatabase;
}

class SqliteJobStore : public SqlJobStore {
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

  bool Healthy(std::string* reason) override;
  // Healthy(), then PRAGMA quick_check.
  bool CheckIntegrity(std::string* reason) override;

 protected:
  store_detail::SqlDatabase& Db() override;

 private:
  void Configure();
  void Migrate();

  sqlite3* raw_ = nullptr;
  std::unique_ptr<store_detail::SqliteDatabase> db_;
  std::string path_;
  std::int64_t max_bytes_ = 0;
};

}  // namespace rlc

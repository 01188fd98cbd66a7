#include "server/store/sqlite_job_store.h"

#include <sqlite3.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <memory>
#include <type_traits>
#include <variant>
#include <string_view>
#include <utility>

#include "server/store/sql_database.h"

namespace rlc {
namespace {

using store_detail::SqlParams;
using store_detail::SqlResult;
using store_detail::SqlValue;
using store_detail::WriteTransaction;

// ---------------------------------------------------------------------------------------------
// Schema. Migration N brings a database from user_version N-1 to N. Never edit a migration that
// has shipped; append a new one.

constexpr const char* kMigrations[] = {
    // 1: jobs, their progress, logs and results.
    R"sql(
CREATE TABLE jobs (
  id               TEXT PRIMARY KEY NOT NULL,
  kind             TEXT NOT NULL CHECK (kind IN ('solve', 'simulation')),
  state            TEXT NOT NULL
                   CHECK (state IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
  model            TEXT NOT NULL,
  parent_id        TEXT NOT NULL DEFAULT '',
  request          TEXT NOT NULL,
  idempotency_key  TEXT UNIQUE,
  request_hash     TEXT NOT NULL DEFAULT '',
  attempts         INTEGER NOT NULL DEFAULT 0,
  max_attempts     INTEGER NOT NULL DEFAULT 3,
  worker           TEXT NOT NULL DEFAULT '',
  lease_expires_at REAL NOT NULL DEFAULT 0,
  created_at       REAL NOT NULL,
  started_at       REAL NOT NULL DEFAULT 0,
  finished_at      REAL NOT NULL DEFAULT 0,
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  error            TEXT NOT NULL DEFAULT '',
  objective_value  REAL
);
CREATE INDEX jobs_state_created ON jobs (state, created_at);
CREATE INDEX jobs_model ON jobs (model);
CREATE TABLE progress (
  seq       INTEGER PRIMARY KEY,
  job_id    TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  iteration INTEGER NOT NULL,
  objective REAL,
  violation REAL,
  elapsed   REAL
);
CREATE INDEX progress_job ON progress (job_id, seq);
CREATE TABLE logs (
  seq    INTEGER PRIMARY KEY,
  job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  at     REAL NOT NULL,
  text   TEXT NOT NULL
);
CREATE INDEX logs_job ON logs (job_id, seq);
CREATE TABLE results (
  job_id TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  body   TEXT NOT NULL
);
)sql",
    // 2: the solver status and the latest progress on the job row (the list and status routes
    // read them without touching the progress table), and an index for newest-first pages.
    R"sql(
ALTER TABLE jobs ADD COLUMN solver_status TEXT NOT NULL DEFAULT '';
ALTER TABLE jobs ADD COLUMN progress_iteration INTEGER;
ALTER TABLE jobs ADD COLUMN progress_objective REAL;
ALTER TABLE jobs ADD COLUMN progress_violation REAL;
ALTER TABLE jobs ADD COLUMN progress_elapsed REAL;
CREATE INDEX jobs_created_id ON jobs (created_at, id);
)sql",
    // 3: sweeps and their points (each a solve job, then its simulation).
    R"sql(
CREATE TABLE sweeps (
  id         TEXT PRIMARY KEY NOT NULL,
  request    TEXT NOT NULL,
  created_at REAL NOT NULL
);
CREATE TABLE sweep_points (
  sweep_id      TEXT NOT NULL REFERENCES sweeps (id) ON DELETE CASCADE,
  point         INTEGER NOT NULL,
  overrides     TEXT NOT NULL,
  solve_id      TEXT NOT NULL,
  simulation_id TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (sweep_id, point)
);
CREATE INDEX jobs_parent ON jobs (parent_id);
)sql",
    // 4: who submitted a job, for the per-client limit of queued jobs.
    R"sql(
ALTER TABLE jobs ADD COLUMN client TEXT NOT NULL DEFAULT '';
CREATE INDEX jobs_client_state ON jobs (client, state);
)sql",
    // 5: a succeeded solve's verdict (JSON: status solved or unverified, the failed checks).
    R"sql(
ALTER TABLE jobs ADD COLUMN verdict TEXT NOT NULL DEFAULT '';
)sql",
};
constexpr int kSchemaVersion = static_cast<int>(std::size(kMigrations));

constexpr int kBusyTimeoutMs = 5000;

// Below this much room (in the size limit or on the disk) the store reports itself full: a
// solve's result alone takes up to a few hundred kB. New jobs are refused below it, so that the
// jobs that run can still store their progress, logs and results.
constexpr std::int64_t kMinFreeBytes = 1 << 20;
// A small write-ahead log, given back after each checkpoint: the default (checkpoints every 1000
// pages, a log that keeps its largest size) lets the log alone fill a small disk, and then no
// checkpoint can make room.
constexpr int kWalCheckpointPages = 128;
constexpr std::int64_t kWalSizeLimitBytes = 1 << 20;

double WallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// ---------------------------------------------------------------------------------------------
// Errors.

bool IsUnavailable(int rc) {
  switch (rc & 0xff) {
    case SQLITE_FULL:
    case SQLITE_READONLY:
    case SQLITE_IOERR:
    case SQLITE_CORRUPT:
    case SQLITE_CANTOPEN:
    case SQLITE_NOTADB:
    case SQLITE_BUSY:  // still busy after the busy timeout
    case SQLITE_LOCKED:
    case SQLITE_PERM:
    case SQLITE_PROTOCOL:
    case SQLITE_NOLFS:
    case SQLITE_NOMEM:
      return true;
    default:
      return false;
  }
}

[[noreturn]] void ThrowSqlite(sqlite3* db, int rc, std::string_view context) {
  std::string message = "job store: ";
  message += context;
  message += ": ";
  const char* detail = db != nullptr ? sqlite3_errmsg(db) : nullptr;
  message += detail != nullptr && std::strcmp(detail, "not an error") != 0 ? detail
                                                                            : sqlite3_errstr(rc);
  if (IsUnavailable(rc)) throw StoreUnavailable(message);
  throw std::runtime_error(message);
}

// Runs every statement of a script (migrations), each prepared in turn.
void ExecScript(sqlite3* db, const char* script) {
  const char* rest = script;
  while (*rest != '\0') {
    sqlite3_stmt* stmt = nullptr;
    const char* tail = nullptr;
    int rc = sqlite3_prepare_v2(db, rest, -1, &stmt, &tail);
    if (rc != SQLITE_OK) ThrowSqlite(db, rc, "migration");
    if (stmt == nullptr) break;  // only whitespace or comments left
    do {
      rc = sqlite3_step(stmt);
    } while (rc == SQLITE_ROW);
    sqlite3_finalize(stmt);
    if (rc != SQLITE_DONE) ThrowSqlite(db, rc, "migration");
    rest = tail;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The connection in SQLite's dialect.

namespace store_detail {

class SqliteDatabase : public SqlDatabase {
 public:
  SqliteDatabase(sqlite3* db, std::int64_t max_bytes) : db_(db), max_bytes_(max_bytes) {}

  using SqlDatabase::Run;
  SqlResult Run(std::string_view sql, const SqlParams& params) override {
    sqlite3_stmt* stmt = nullptr;
    int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
    if (rc != SQLITE_OK) ThrowSqlite(db_, rc, "prepare");
    const std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)> finalize(stmt, &sqlite3_finalize);
    const std::vector<SqlValue>& values = params.values();
    for (std::size_t i = 0; i < values.size(); ++i) {
      // Parameters are named $1, $2, ...: SQLite numbers them by first appearance, so by name.
      const int index = sqlite3_bind_parameter_index(stmt, ("$" + std::to_string(i + 1)).c_str());
      if (index == 0) continue;  // not used by this statement
      rc = std::visit(
          [&](const auto& v) {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, std::monostate>) return sqlite3_bind_null(stmt, index);
            if constexpr (std::is_same_v<T, std::int64_t>) return sqlite3_bind_int64(stmt, index, v);
            if constexpr (std::is_same_v<T, double>) return sqlite3_bind_double(stmt, index, v);
            if constexpr (std::is_same_v<T, std::string>) {
              return sqlite3_bind_text64(stmt, index, v.data(), static_cast<sqlite3_uint64>(v.size()), SQLITE_TRANSIENT,
                                         SQLITE_UTF8);
            }
          },
          values[i]);
      if (rc != SQLITE_OK) ThrowSqlite(db_, rc, "bind");
    }
    std::vector<std::vector<SqlValue>> rows;
    while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) {
      std::vector<SqlValue>& row = rows.emplace_back();
      for (int c = 0; c < sqlite3_column_count(stmt); ++c) {
        switch (sqlite3_column_type(stmt, c)) {
          case SQLITE_NULL:
            row.emplace_back(std::monostate{});
            break;
          case SQLITE_INTEGER:
            row.emplace_back(static_cast<std::int64_t>(sqlite3_column_int64(stmt, c)));
            break;
          case SQLITE_FLOAT:
            row.emplace_back(sqlite3_column_double(stmt, c));
            break;
          default: {
            const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt, c));
            row.emplace_back(std::string(text != nullptr ? text : "", static_cast<std::size_t>(sqlite3_column_bytes(stmt, c))));
          }
        }
      }
    }
    if (rc != SQLITE_DONE) ThrowSqlite(db_, rc, "step");
    return SqlResult(std::move(rows), sqlite3_changes(db_));
  }

  // BEGIN IMMEDIATE: the write lock at once (waiting on the busy timeout), so that a
  // read-then-write transaction never fails half-way because another connection wrote first.
  void Begin() override { Run("BEGIN IMMEDIATE"); }
  void Commit() override { Run("COMMIT"); }
  void Rollback() noexcept override {
    if (sqlite3_get_autocommit(db_) != 0) return;  // no transaction open
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }

  // One host: this process's clock.
  std::string Now(SqlParams& params) override { return params.Real(WallNow()); }
  double CurrentTime() override { return WallNow(); }
  std::string_view InsertionOrder() const override { return "rowid"; }

  void RequireRoomForNewJobs() override {
    const std::string full = FullReason();
    if (!full.empty()) throw StoreUnavailable("job store: " + full);
  }

  // Why the database is full ("" if it is not): less than kMinFreeBytes left in its size limit
  // or on its disk.
  std::string FullReason() {
    const std::int64_t page_size = Int("PRAGMA page_size");
    const std::int64_t free_pages = Int("PRAGMA freelist_count");
    const std::int64_t room = (Int("PRAGMA max_page_count") - Int("PRAGMA page_count") + free_pages) * page_size;
    if (room < kMinFreeBytes) {
      return "the database is full (its size limit of " + std::to_string(max_bytes_ >> 20) + " MiB is reached)";
    }
    const char* file = sqlite3_db_filename(db_, "main");
    struct statvfs disk {};
    if (file != nullptr && *file != '\0' && statvfs(file, &disk) == 0 &&
        static_cast<std::int64_t>(disk.f_bavail) * static_cast<std::int64_t>(disk.f_frsize) + free_pages * page_size <
            kMinFreeBytes) {
      return "the disk holding the database is full";
    }
    return "";
  }

  // The first column of the first row of a statement without parameters (PRAGMAs), 0 if none.
  std::int64_t Int(std::string_view sql) {
    const SqlResult rows = Run(sql);
    return rows.Rows() > 0 ? rows.Integer(0, 0) : 0;
  }

 private:
  sqlite3* db_;
  std::int64_t max_bytes_;
};

}  // namespace store_detail

// -----------------------------------------------------------------------------------------------

SqliteJobStore::SqliteJobStore(const std::string& path, std::int64_t max_bytes) : path_(path), max_bytes_(max_bytes) {
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_URI |
                    SQLITE_OPEN_NOMUTEX;  // this object's mutex serializes the connection
  const int rc = sqlite3_open_v2(path.c_str(), &raw_, flags, nullptr);
  try {
    if (rc != SQLITE_OK) {
      // Whatever the code, a database that cannot be opened is unavailable.
      std::string message =
          "job store: cannot open " + path + ": " + (raw_ != nullptr ? sqlite3_errmsg(raw_) : sqlite3_errstr(rc));
      throw StoreUnavailable(message);
    }
    sqlite3_extended_result_codes(raw_, 1);
    db_ = std::make_unique<store_detail::SqliteDatabase>(raw_, max_bytes_);
    Configure();
    Migrate();
  } catch (...) {
    db_.reset();
    sqlite3_close(raw_);
    raw_ = nullptr;
    throw;
  }
}

SqliteJobStore::~SqliteJobStore() {
  db_.reset();
  sqlite3_close(raw_);
}

int SqliteJobStore::SchemaVersion() { return kSchemaVersion; }

store_detail::SqlDatabase& SqliteJobStore::Db() { return *db_; }

void SqliteJobStore::Configure() {
  sqlite3_busy_timeout(raw_, kBusyTimeoutMs);
  // A read-only database keeps its journal mode (and the statement just reports it); a
  // read-write one is switched to WAL (persistent in the file).
  db_->Run("PRAGMA journal_mode = WAL");
  db_->Run("PRAGMA foreign_keys = ON");
  db_->Run("PRAGMA synchronous = NORMAL");
  sqlite3_wal_autocheckpoint(raw_, kWalCheckpointPages);
  db_->Run("PRAGMA journal_size_limit = " + std::to_string(kWalSizeLimitBytes));
  if (max_bytes_ > 0) {
    // Per connection; SQLite never lowers it below the file's current size. Writes beyond it
    // fail with SQLITE_FULL, exactly as on a full disk.
    const std::int64_t pages = std::max<std::int64_t>(1, max_bytes_ / db_->Int("PRAGMA page_size"));
    db_->Run("PRAGMA max_page_count = " + std::to_string(pages));
  }
}

void SqliteJobStore::Migrate() {
  // Read first, so that a current read-only database opens (and reports itself unhealthy).
  int version = static_cast<int>(db_->Int("PRAGMA user_version"));
  const auto check_not_newer = [&] {
    if (version > kSchemaVersion) {
      throw StoreUnavailable("job store: " + path_ + " has schema version " + std::to_string(version) +
                             ", newer than this binary (" + std::to_string(kSchemaVersion) + ")");
    }
  };
  check_not_newer();
  if (version == kSchemaVersion) return;
  WriteTransaction transaction(*db_);
  version = static_cast<int>(db_->Int("PRAGMA user_version"));  // another process may have migrated meanwhile
  check_not_newer();
  if (version == kSchemaVersion) return;
  for (int next = version + 1; next <= kSchemaVersion; ++next) ExecScript(raw_, kMigrations[next - 1]);
  // PRAGMA takes no parameters; the value is this binary's own constant.
  db_->Run("PRAGMA user_version = " + std::to_string(kSchemaVersion));
  transaction.Commit();
}

bool SqliteJobStore::Healthy(std::string* reason) {
  // The reasons name no file: /readyz shows them to clients.
  std::string why;
  try {
    std::lock_guard lock(mutex_);
    if (sqlite3_db_readonly(raw_, "main") == 1) {
      why = "the database is open read-only";
    } else {
      // Takes the write lock (and reads the schema), then gives it back without writing.
      WriteTransaction transaction(*db_);
      db_->Run("SELECT COUNT(*) FROM jobs WHERE state = 'queued'");
      why = db_->FullReason();
    }
  } catch (const std::exception& error) {
    why = error.what();
  }
  if (why.empty()) return true;
  if (reason != nullptr) *reason = why;
  return false;
}

bool SqliteJobStore::CheckIntegrity(std::string* reason) {
  if (!Healthy(reason)) return false;
  std::string why;
  try {
    std::lock_guard lock(mutex_);
    // At most 5 problems: the first names the damage; the file is for its administrator.
    const SqlResult lines = db_->Run("PRAGMA quick_check(5)");
    for (int row = 0; row < lines.Rows(); ++row) {
      std::string line = lines.Text(row, 0);
      std::replace(line.begin(), line.end(), '\n', ' ');
      if (line != "ok") why += (why.empty() ? "" : "; ") + line;
    }
    if (!why.empty()) why = "the database is corrupt (quick_check: " + why + ")";
  } catch (const std::exception& error) {
    why = std::string("the database is corrupt or unreadable (") + error.what() + ")";
  }
  if (why.empty()) return true;
  if (reason != nullptr) *reason = why;
  return false;
}

}  // namespace rlc

#include "server/store/sqlite_job_store.h"

#include <sqlite3.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <random>
#include <string_view>
#include <utility>

#include "server/store/store_detail.h"

namespace rlc {
namespace {

using store_detail::DecodeCursor;
using store_detail::Dump;
using store_detail::EncodeCursor;
using store_detail::NewJobId;
using store_detail::ParseStoredJson;
using store_detail::ThrowCorrupt;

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
};
constexpr int kSchemaVersion = static_cast<int>(std::size(kMigrations));

// The columns ReadJob expects, in this order.
constexpr const char* kJobColumns =
    "id, kind, state, model, parent_id, request, attempts, max_attempts, worker, "
    "lease_expires_at, created_at, started_at, finished_at, cancel_requested, error, "
    "objective_value, solver_status, progress_iteration, progress_objective, progress_violation, "
    "progress_elapsed";

constexpr int kBusyTimeoutMs = 5000;

double Now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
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

// ---------------------------------------------------------------------------------------------
// A prepared statement, finalized on destruction. Parameters are 1-based, columns 0-based.

class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql) : db_(db) {
    const int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_,
                                      nullptr);
    if (rc != SQLITE_OK) ThrowSqlite(db, rc, "prepare");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& BindText(int index, std::string_view value) {
    return Check(sqlite3_bind_text64(stmt_, index, value.data(),
                                     static_cast<sqlite3_uint64>(value.size()), SQLITE_TRANSIENT,
                                     SQLITE_UTF8));
  }
  // Binds NULL for an empty string (idempotency keys: UNIQUE allows many NULLs).
  Statement& BindTextOrNull(int index, std::string_view value) {
    return value.empty() ? BindNull(index) : BindText(index, value);
  }
  Statement& BindDouble(int index, double value) {
    return Check(sqlite3_bind_double(stmt_, index, value));
  }
  Statement& BindOptionalDouble(int index, std::optional<double> value) {
    return value ? BindDouble(index, *value) : BindNull(index);
  }
  Statement& BindInt(int index, std::int64_t value) {
    return Check(sqlite3_bind_int64(stmt_, index, value));
  }
  Statement& BindNull(int index) { return Check(sqlite3_bind_null(stmt_, index)); }

  // True when a row is available, false when done.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    ThrowSqlite(db_, rc, "step");
  }
  // Runs to completion, discarding rows.
  void Run() {
    while (Step()) {
    }
  }

  bool IsNull(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
  std::string Text(int column) const {
    const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
    if (text == nullptr) return {};
    return std::string(text, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column)));
  }
  double Double(int column) const { return sqlite3_column_double(stmt_, column); }
  // NULL (SQLite stores NaN as NULL) reads back as NaN.
  double DoubleOrNan(int column) const {
    return IsNull(column) ? std::numeric_limits<double>::quiet_NaN() : Double(column);
  }
  std::optional<double> OptionalDouble(int column) const {
    if (IsNull(column)) return std::nullopt;
    return Double(column);
  }
  std::int64_t Int(int column) const { return sqlite3_column_int64(stmt_, column); }

 private:
  Statement& Check(int rc) {
    if (rc != SQLITE_OK) ThrowSqlite(db_, rc, "bind");
    return *this;
  }

  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

void Exec(sqlite3* db, std::string_view sql) { Statement(db, sql).Run(); }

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

// BEGIN IMMEDIATE: takes the write lock at once (waiting on the busy timeout), so that a
// read-then-write transaction never fails half-way because another connection wrote first.
// Rolled back on destruction unless committed.
class WriteTransaction {
 public:
  explicit WriteTransaction(sqlite3* db) : db_(db) { Exec(db_, "BEGIN IMMEDIATE"); }
  ~WriteTransaction() {
    if (!committed_ && sqlite3_get_autocommit(db_) == 0) {
      sqlite3_stmt* stmt = nullptr;
      if (sqlite3_prepare_v2(db_, "ROLLBACK", -1, &stmt, nullptr) == SQLITE_OK) {
        sqlite3_step(stmt);
      }
      sqlite3_finalize(stmt);
    }
  }
  WriteTransaction(const WriteTransaction&) = delete;
  WriteTransaction& operator=(const WriteTransaction&) = delete;

  void Commit() {
    Exec(db_, "COMMIT");
    committed_ = true;
  }

 private:
  sqlite3* db_;
  bool committed_ = false;
};

int Changes(sqlite3* db) { return sqlite3_changes(db); }

// ---------------------------------------------------------------------------------------------
// Rows.

// Reads the kJobColumns of the current row.
JobRecord ReadJob(const Statement& row) {
  JobRecord job;
  job.id = row.Text(0);
  const auto kind = ParseJobKind(row.Text(1));
  const auto state = ParseJobState(row.Text(2));
  if (!kind || !state) ThrowCorrupt("job " + job.id + " has an unknown kind or state");
  job.kind = *kind;
  job.state = *state;
  job.model = row.Text(3);
  job.parent_id = row.Text(4);
  job.request = ParseStoredJson(row.Text(5), "request of job " + job.id);
  job.attempts = static_cast<int>(row.Int(6));
  job.max_attempts = static_cast<int>(row.Int(7));
  job.worker = row.Text(8);
  job.lease_expires_at = row.Double(9);
  job.created_at = row.Double(10);
  job.started_at = row.Double(11);
  job.finished_at = row.Double(12);
  job.cancel_requested = row.Int(13) != 0;
  job.error = row.Text(14);
  job.objective_value = row.OptionalDouble(15);
  job.solver_status = row.Text(16);
  if (!row.IsNull(17)) job.progress_iteration = static_cast<int>(row.Int(17));
  job.progress_objective = row.OptionalDouble(18);
  job.progress_violation = row.OptionalDouble(19);
  job.progress_elapsed = row.OptionalDouble(20);
  return job;
}

std::string JobSelect(std::string_view where) {
  std::string sql = "SELECT ";
  sql += kJobColumns;
  sql += " FROM jobs ";
  sql += where;
  return sql;
}

int UserVersion(sqlite3* db) {
  Statement statement(db, "PRAGMA user_version");
  if (!statement.Step()) return 0;
  return static_cast<int>(statement.Int(0));
}

std::int64_t PragmaInt(sqlite3* db, std::string_view pragma) {
  Statement statement(db, pragma);
  if (!statement.Step()) return 0;
  return statement.Int(0);
}

// Below this much room (in the size limit or on the disk) the store reports itself full: a
// solve's result alone takes up to a few hundred kB.
constexpr std::int64_t kMinFreeBytes = 1 << 20;
constexpr int kWalCheckpointPages = 128;
constexpr std::int64_t kWalSizeLimitBytes = 1 << 20;

}  // namespace

// -----------------------------------------------------------------------------------------------

SqliteJobStore::SqliteJobStore(const std::string& path, std::int64_t max_bytes)
    : path_(path), max_bytes_(max_bytes) {
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_URI |
                    SQLITE_OPEN_NOMUTEX;  // this object's mutex serializes the connection
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  try {
    if (rc != SQLITE_OK) {
      // Whatever the code, a database that cannot be opened is unavailable.
      std::string message = "job store: cannot open " + path + ": " +
                            (db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc));
      throw StoreUnavailable(message);
    }
    sqlite3_extended_result_codes(db_, 1);
    Configure();
    Migrate();
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

SqliteJobStore::~SqliteJobStore() { sqlite3_close(db_); }

int SqliteJobStore::SchemaVersion() { return kSchemaVersion; }

void SqliteJobStore::Configure() {
  sqlite3_busy_timeout(db_, kBusyTimeoutMs);
  // A read-only database keeps its journal mode (and the statement just reports it); a
  // read-write one is switched to WAL (persistent in the file).
  Exec(db_, "PRAGMA journal_mode = WAL");
  Exec(db_, "PRAGMA foreign_keys = ON");
  Exec(db_, "PRAGMA synchronous = NORMAL");
  // A small write-ahead log, given back after each checkpoint: the default (checkpoints every
  // 1000 pages, a log that keeps its largest size) lets the log alone fill a small disk, and then
  // no checkpoint can make room.
  sqlite3_wal_autocheckpoint(db_, kWalCheckpointPages);
  Exec(db_, "PRAGMA journal_size_limit = " + std::to_string(kWalSizeLimitBytes));
  if (max_bytes_ > 0) {
    // Per connection; SQLite never lowers it below the file's current size. Writes beyond it
    // fail with SQLITE_FULL, exactly as on a full disk.
    const std::int64_t pages = std::max<std::int64_t>(1, max_bytes_ / PragmaInt(db_, "PRAGMA page_size"));
    PragmaInt(db_, "PRAGMA max_page_count = " + std::to_string(pages));
  }
}

void SqliteJobStore::Migrate() {
  // Read first, so that a current read-only database opens (and reports itself unhealthy).
  int version = UserVersion(db_);
  const auto check_not_newer = [&] {
    if (version > kSchemaVersion) {
      throw StoreUnavailable("job store: " + path_ + " has schema version " +
                             std::to_string(version) + ", newer than this binary (" +
                             std::to_string(kSchemaVersion) + ")");
    }
  };
  check_not_newer();
  if (version == kSchemaVersion) return;
  WriteTransaction transaction(db_);
  version = UserVersion(db_);  // another process may have migrated meanwhile
  check_not_newer();
  if (version == kSchemaVersion) return;
  for (int next = version + 1; next <= kSchemaVersion; ++next) {
    ExecScript(db_, kMigrations[next - 1]);
  }
  // PRAGMA takes no parameters; the value is this binary's own constant.
  Exec(db_, "PRAGMA user_version = " + std::to_string(kSchemaVersion));
  transaction.Commit();
}

std::optional<JobRecord> SqliteJobStore::GetLocked(const std::string& id) {
  Statement select(db_, JobSelect("WHERE id = ?1"));
  select.BindText(1, id);
  if (!select.Step()) return std::nullopt;
  return ReadJob(select);
}

SubmitResult SqliteJobStore::Submit(const SubmitRequest& request, int max_queued) {
  std::lock_guard lock(mutex_);
  WriteTransaction transaction(db_);
  SubmitResult result = SubmitLocked(request, max_queued);
  transaction.Commit();
  return result;
}

SubmitResult SqliteJobStore::SubmitLocked(const SubmitRequest& request, int max_queued) {
  if (!request.idempotency_key.empty()) {
    Statement existing(db_, "SELECT id, request_hash, kind FROM jobs WHERE idempotency_key = ?1");
    existing.BindText(1, request.idempotency_key);
    if (existing.Step()) {
      if (existing.Text(1) != request.request_hash || existing.Text(2) != ToString(request.kind)) {
        throw StoreConflict("idempotency key '" + request.idempotency_key +
                            "' was already used with a different request");
      }
      auto job = GetLocked(existing.Text(0));
      if (!job) ThrowCorrupt("idempotent job vanished");
      return {std::move(*job), false};
    }
  }
  if (max_queued > 0) {
    Statement count(db_, "SELECT COUNT(*) FROM jobs WHERE state = 'queued'");
    count.Step();
    const std::int64_t queued = count.Int(0);
    if (queued >= max_queued) {
      throw StoreFull("the queue is full: " + std::to_string(queued) + " jobs queued (limit " +
                      std::to_string(max_queued) + ")");
    }
    RequireClientRoom(request, 1);
  }
  RequireRoomForNewJobs();
  std::string id;
  for (;;) {  // a collision of 64 random bits is all but impossible; never reuse an id anyway
    id = NewJobId();
    Statement taken(db_, "SELECT 1 FROM jobs WHERE id = ?1");
    taken.BindText(1, id);
    if (!taken.Step()) break;
  }
  Statement insert(db_,
                   "INSERT INTO jobs (id, kind, state, model, parent_id, request, idempotency_key, "
                   "request_hash, max_attempts, created_at, client) "
                   "VALUES (?1, ?2, 'queued', ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)");
  insert.BindText(1, id)
      .BindText(2, ToString(request.kind))
      .BindText(3, request.model)
      .BindText(4, request.parent_id)
      .BindText(5, Dump(request.request))
      .BindTextOrNull(6, request.idempotency_key)
      .BindText(7, request.request_hash)
      .BindInt(8, std::max(1, request.max_attempts))
      .BindDouble(9, Now())
      .BindText(10, request.client);
  insert.Run();
  auto job = GetLocked(id);
  if (!job) ThrowCorrupt("inserted job vanished");
  return {std::move(*job), true};
}

void SqliteJobStore::RequireClientRoom(const SubmitRequest& request, std::int64_t jobs) {
  if (request.client.empty() || request.max_queued_per_client <= 0) return;
  Statement count(db_, "SELECT COUNT(*) FROM jobs WHERE client = ?1 AND state = 'queued'");
  count.BindText(1, request.client);
  count.Step();
  const std::int64_t queued = count.Int(0);
  if (queued + jobs > request.max_queued_per_client) {
    throw StoreFull("this client has " + std::to_string(queued) + " jobs queued, and may have " +
                    std::to_string(request.max_queued_per_client) + " (" + std::to_string(jobs) +
                    (jobs == 1 ? " more was asked for)" : " more were asked for)"));
  }
}

SweepRecord SqliteJobStore::CreateSweep(const nlohmann::json& request,
                                        const std::vector<nlohmann::json>& overrides,
                                        const std::vector<std::optional<SubmitRequest>>& solves, int max_queued) {
  if (overrides.size() != solves.size()) throw std::invalid_argument("one override set per solve");
  std::lock_guard lock(mutex_);
  WriteTransaction transaction(db_);
  if (max_queued > 0) {
    Statement count(db_, "SELECT COUNT(*) FROM jobs WHERE state = 'queued'");
    count.Step();
    const std::int64_t queued = count.Int(0);
    if (queued + static_cast<std::int64_t>(solves.size()) > max_queued) {
      throw StoreFull("the queue cannot take " + std::to_string(solves.size()) + " more jobs: " +
                      std::to_string(queued) + " queued (limit " + std::to_string(max_queued) + ")");
    }
    for (const auto& solve : solves) {
      if (solve) {
        RequireClientRoom(*solve, static_cast<std::int64_t>(solves.size()));
        break;
      }
    }
  }
  RequireRoomForNewJobs();
  SweepRecord sweep;
  for (;;) {
    sweep.id = NewJobId();
    Statement taken(db_, "SELECT 1 FROM sweeps WHERE id = ?1");
    taken.BindText(1, sweep.id);
    if (!taken.Step()) break;
  }
  sweep.request = request;
  sweep.created_at = Now();
  Statement insert(db_, "INSERT INTO sweeps (id, request, created_at) VALUES (?1, ?2, ?3)");
  insert.BindText(1, sweep.id).BindText(2, Dump(request)).BindDouble(3, sweep.created_at);
  insert.Run();
  for (std::size_t i = 0; i < solves.size(); ++i) {
    std::string solve_id;  // "" for a point that waits for its neighbour
    if (solves[i]) {
      SubmitRequest solve = *solves[i];
      solve.parent_id = sweep.id;
      solve_id = SubmitLocked(solve, 0).job.id;
    }
    Statement point(db_,
                    "INSERT INTO sweep_points (sweep_id, point, overrides, solve_id) "
                    "VALUES (?1, ?2, ?3, ?4)");
    point.BindText(1, sweep.id)
        .BindInt(2, static_cast<std::int64_t>(i))
        .BindText(3, Dump(overrides[i]))
        .BindText(4, solve_id);
    point.Run();
    sweep.points.push_back({static_cast<int>(i), overrides[i], solve_id, ""});
  }
  transaction.Commit();
  return sweep;
}

std::optional<SweepRecord> SqliteJobStore::GetSweep(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement select(db_, "SELECT request, created_at FROM sweeps WHERE id = ?1");
  select.BindText(1, id);
  if (!select.Step()) return std::nullopt;
  SweepRecord sweep;
  sweep.id = id;
  sweep.request = ParseStoredJson(select.Text(0), "request of sweep " + id);
  sweep.created_at = select.Double(1);
  Statement points(db_,
                   "SELECT point, overrides, solve_id, simulation_id FROM sweep_points "
                   "WHERE sweep_id = ?1 ORDER BY point");
  points.BindText(1, id);
  while (points.Step()) {
    sweep.points.push_back({static_cast<int>(points.Int(0)),
                            ParseStoredJson(points.Text(1), "overrides of sweep " + id),
                            points.Text(2), points.Text(3)});
  }
  return sweep;
}

bool SqliteJobStore::SetSweepSolve(const std::string& sweep_id, int point, const std::string& solve_id) {
  return SetSweepPointJob("solve_id", sweep_id, point, solve_id);
}

bool SqliteJobStore::SetSweepSimulation(const std::string& sweep_id, int point,
                                        const std::string& simulation_id) {
  return SetSweepPointJob("simulation_id", sweep_id, point, simulation_id);
}

bool SqliteJobStore::SetSweepPointJob(const char* column, const std::string& sweep_id, int point,
                                      const std::string& job_id) {
  std::lock_guard lock(mutex_);
  const std::string c = column;
  Statement update(db_, "UPDATE sweep_points SET " + c + " = ?3 WHERE sweep_id = ?1 AND point = ?2 AND " + c + " = ''");
  update.BindText(1, sweep_id).BindInt(2, point).BindText(3, job_id);
  update.Run();
  return Changes(db_) == 1;
}

std::optional<JobRecord> SqliteJobStore::Get(const std::string& id) {
  std::lock_guard lock(mutex_);
  return GetLocked(id);
}

ListPage SqliteJobStore::List(const ListFilter& filter) {
  const int limit = std::clamp(filter.limit, 1, kMaxListLimit);
  std::optional<std::pair<double, std::string>> after;
  if (!filter.cursor.empty()) after = DecodeCursor(filter.cursor);

  // Only the conditions in use, so that SQLite can pick an index; all values are bound.
  std::string where = "WHERE 1";
  if (filter.state) where += " AND state = ?1";
  if (!filter.model.empty()) where += " AND model = ?2";
  if (filter.kind) where += " AND kind = ?3";
  if (!filter.parent_id.empty()) where += " AND parent_id = ?7";
  if (after) where += " AND (created_at, id) < (?4, ?5)";
  where += " ORDER BY created_at DESC, id DESC LIMIT ?6";

  std::lock_guard lock(mutex_);
  Statement select(db_, JobSelect(where));
  if (filter.state) select.BindText(1, ToString(*filter.state));
  if (!filter.model.empty()) select.BindText(2, filter.model);
  if (filter.kind) select.BindText(3, ToString(*filter.kind));
  if (after) select.BindDouble(4, after->first).BindText(5, after->second);
  if (!filter.parent_id.empty()) select.BindText(7, filter.parent_id);
  select.BindInt(6, limit + 1);  // one more tells whether another page follows

  ListPage page;
  while (select.Step()) {
    if (static_cast<int>(page.jobs.size()) == limit) {
      const JobRecord& last = page.jobs.back();
      page.next_cursor = EncodeCursor(last.created_at, last.id);
      break;
    }
    page.jobs.push_back(ReadJob(select));
  }
  return page;
}

std::optional<JobRecord> SqliteJobStore::Claim(const std::string& worker, double lease_seconds) {
  std::lock_guard lock(mutex_);
  WriteTransaction transaction(db_);
  RequireRoomForNewJobs();  // a job started now could store neither its progress nor its result
  const double now = Now();
  std::string sql =
      "UPDATE jobs SET state = 'running', attempts = attempts + 1, worker = ?1, started_at = ?2, "
      "lease_expires_at = ?3, progress_iteration = NULL, progress_objective = NULL, "
      "progress_violation = NULL, progress_elapsed = NULL "
      "WHERE id = (SELECT id FROM jobs WHERE state = 'queued' ORDER BY created_at, rowid LIMIT 1) "
      "RETURNING ";
  sql += kJobColumns;
  Statement update(db_, sql);
  update.BindText(1, worker).BindDouble(2, now).BindDouble(3, now + lease_seconds);
  if (!update.Step()) {
    transaction.Commit();
    return std::nullopt;
  }
  JobRecord job = ReadJob(update);
  update.Run();  // finish the statement before the transaction ends
  Statement clear(db_, "DELETE FROM progress WHERE job_id = ?1");  // from an earlier attempt
  clear.BindText(1, job.id);
  clear.Run();
  transaction.Commit();
  return job;
}

bool SqliteJobStore::ExtendLease(const std::string& id, const std::string& worker,
                                 double lease_seconds) {
  std::lock_guard lock(mutex_);
  Statement update(db_,
                   "UPDATE jobs SET lease_expires_at = ?3 "
                   "WHERE id = ?1 AND worker = ?2 AND state = 'running'");
  update.BindText(1, id).BindText(2, worker).BindDouble(3, Now() + lease_seconds);
  update.Run();
  return Changes(db_) == 1;
}

bool SqliteJobStore::AppendProgress(const std::string& id, const std::string& worker,
                                    const ProgressPoint& point) {
  std::lock_guard lock(mutex_);
  WriteTransaction transaction(db_);
  Statement update(db_,
                   "UPDATE jobs SET progress_iteration = ?3, progress_objective = ?4, "
                   "progress_violation = ?5, progress_elapsed = ?6 "
                   "WHERE id = ?1 AND worker = ?2 AND state = 'running'");
  update.BindText(1, id)
      .BindText(2, worker)
      .BindInt(3, point.iteration)
      .BindDouble(4, point.objective)
      .BindDouble(5, point.violation)
      .BindDouble(6, point.elapsed_seconds);
  update.Run();
  if (Changes(db_) != 1) return false;  // rolled back (nothing was changed anyway)
  Statement insert(db_,
                   "INSERT INTO progress (job_id, iteration, objective, violation, elapsed) "
                   "VALUES (?1, ?2, ?3, ?4, ?5)");
  insert.BindText(1, id)
      .BindInt(2, point.iteration)
      .BindDouble(3, point.objective)
      .BindDouble(4, point.violation)
      .BindDouble(5, point.elapsed_seconds);
  insert.Run();
  transaction.Commit();
  return true;
}

std::vector<ProgressPoint> SqliteJobStore::Progress(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement select(db_,
                   "SELECT iteration, objective, violation, elapsed FROM progress "
                   "WHERE job_id = ?1 ORDER BY seq");
  select.BindText(1, id);
  std::vector<ProgressPoint> points;
  while (select.Step()) {
    points.push_back({static_cast<int>(select.Int(0)), select.DoubleOrNan(1),
                      select.DoubleOrNan(2), select.DoubleOrNan(3)});
  }
  return points;
}

void SqliteJobStore::AppendLog(const std::string& id, const std::string& text) {
  if (text.empty()) return;
  std::lock_guard lock(mutex_);
  Statement insert(db_,
                   "INSERT INTO logs (job_id, at, text) "
                   "SELECT ?1, ?2, ?3 WHERE EXISTS (SELECT 1 FROM jobs WHERE id = ?1)");
  insert.BindText(1, id).BindDouble(2, Now()).BindText(3, text);
  insert.Run();
}

std::string SqliteJobStore::Log(const std::string& id) {
  std::lock_guard lock(mutex_);
  Statement select(db_, "SELECT text FROM logs WHERE job_id = ?1 ORDER BY seq");
  select.BindText(1, id);
  std::string log;
  while (select.Step()) log += select.Text(0);
  return log;
}

bool SqliteJobStore::Complete(const std::string& id, const std::string& worker,
                              const nlohmann::json& result, std::optional<double> objective_value,
                              const std::string& solver_status) {
  const std::string body = Dump(result);  // before taking the lock: results can be large
  std::lock_guard lock(mutex_);
  WriteTransaction transaction(db_);
  Statement update(db_,
                   "UPDATE jobs SET state = 'succeeded', finished_at = ?3, lease_expires_at = 0, "
                   "objective_value = ?4, solver_status = ?5, error = '' "
                   "WHERE id = ?1 AND worker = ?2 AND state = 'running'");
  update.BindText(1, id)
      .BindText(2, worker)
      .BindDouble(3, Now())
      .BindOptionalDouble(4, objective_value)
      .BindText(5, solver_status);
  update.Run();
  if (Changes(db_) != 1) return false;
  Statement insert(db_, "INSERT OR REPLACE INTO results (job_id, body) VALUES (?1, ?2)");
  insert.BindText(1, id).BindText(2, body);
  insert.Run();
  transaction.Commit();
  return true;
}

bool SqliteJobStore::Fail(const std::string& id, const std::string& worker,
                          const std::string& error) {
  std::lock_guard lock(mutex_);
  Statement update(db_,
                   "UPDATE jobs SET state = 'failed', finished_at = ?3, lease_expires_at = 0, "
                   "error = ?4 WHERE id = ?1 AND worker = ?2 AND state = 'running'");
  update.BindText(1, id).BindText(2, worker).BindDouble(3, Now()).BindText(4, error);
  update.Run();
  return Changes(db_) == 1;
}

bool SqliteJobStore::RequestCancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  WriteTransaction transaction(db_);
  Statement queued(db_,
                   "UPDATE jobs SET state = 'cancelled', cancel_requested = 1, finished_at = ?2, "
                   "error = 'cancelled before it started' WHERE id = ?1 AND state = 'queued'");
  queued.BindText(1, id).BindDouble(2, Now());
  queued.Run();
  bool changed = Changes(db_) == 1;
  if (!changed) {
    Statement running(db_,
                      "UPDATE jobs SET cancel_requested = 1 WHERE id = ?1 AND state = 'running'");
    running.BindText(1, id);
    running.Run();
    changed = Changes(db_) == 1;
  }
  transaction.Commit();
  return changed;
}

bool SqliteJobStore::MarkCancelled(const std::string& id, const std::string& worker) {
  std::lock_guard lock(mutex_);
  Statement update(db_,
                   "UPDATE jobs SET state = 'cancelled', finished_at = ?3, lease_expires_at = 0, "
                   "error = CASE WHEN cancel_requested THEN 'cancelled on request' "
                   "ELSE 'cancelled by the worker' END "
                   "WHERE id = ?1 AND worker = ?2 AND state = 'running'");
  update.BindText(1, id).BindText(2, worker).BindDouble(3, Now());
  update.Run();
  return Changes(db_) == 1;
}

bool SqliteJobStore::Release(const std::string& id, const std::string& worker) {
  std::lock_guard lock(mutex_);
  // A job whose cancel was requested is not run again: it becomes cancelled.
  Statement update(
      db_,
      "UPDATE jobs SET "
      "state = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'queued' END, "
      "attempts = CASE WHEN cancel_requested THEN attempts ELSE MAX(attempts - 1, 0) END, "
      "worker = CASE WHEN cancel_requested THEN worker ELSE '' END, "
      "started_at = CASE WHEN cancel_requested THEN started_at ELSE 0 END, "
      "finished_at = CASE WHEN cancel_requested THEN ?3 ELSE 0 END, "
      "error = CASE WHEN cancel_requested THEN 'cancelled on request' ELSE error END, "
      "lease_expires_at = 0 "
      "WHERE id = ?1 AND worker = ?2 AND state = 'running'");
  update.BindText(1, id).BindText(2, worker).BindDouble(3, Now());
  update.Run();
  return Changes(db_) == 1;
}

bool SqliteJobStore::Delete(const std::string& id) {
  std::lock_guard lock(mutex_);
  // Progress, logs and the result go with the row (ON DELETE CASCADE, foreign_keys = ON).
  Statement remove(db_, "DELETE FROM jobs WHERE id = ?1 AND state <> 'running'");
  remove.BindText(1, id);
  remove.Run();
  return Changes(db_) == 1;
}

int SqliteJobStore::RecoverExpiredLeases() {
  std::lock_guard lock(mutex_);
  WriteTransaction transaction(db_);
  const double now = Now();
  std::vector<std::pair<std::string, std::string>> expired;  // (id, worker)
  {
    Statement select(db_,
                     "SELECT id, worker FROM jobs WHERE state = 'running' AND lease_expires_at < ?1");
    select.BindDouble(1, now);
    while (select.Step()) expired.emplace_back(select.Text(0), select.Text(1));
  }
  if (expired.empty()) {
    transaction.Commit();
    return 0;
  }
  // Cancel requested -> cancelled; attempts used up -> failed; otherwise -> queued. Each UPDATE
  // returns (id, what happened) for the job's log.
  std::vector<std::pair<std::string, std::string>> outcomes;
  for (const char* sql : {
           "UPDATE jobs SET state = 'cancelled', finished_at = ?1, lease_expires_at = 0, "
           "error = 'cancelled on request' "
           "WHERE state = 'running' AND lease_expires_at < ?1 AND cancel_requested "
           "RETURNING id, 'cancelled as requested'",
           "UPDATE jobs SET state = 'failed', finished_at = ?1, lease_expires_at = 0, "
           "error = 'lease expired after ' || attempts || "
           "CASE WHEN attempts = 1 THEN ' attempt' ELSE ' attempts' END || ' (worker died?)' "
           "WHERE state = 'running' AND lease_expires_at < ?1 AND attempts >= max_attempts "
           "RETURNING id, 'failed: ' || error",
           "UPDATE jobs SET state = 'queued', worker = '', started_at = 0, lease_expires_at = 0 "
           "WHERE state = 'running' AND lease_expires_at < ?1 "
           "RETURNING id, 'queued again after attempt ' || attempts || ' of ' || max_attempts",
       }) {
    Statement update(db_, sql);
    update.BindDouble(1, now);
    while (update.Step()) outcomes.emplace_back(update.Text(0), update.Text(1));
  }
  for (const auto& [id, outcome] : outcomes) {
    std::string worker;
    for (const auto& [expired_id, expired_worker] : expired) {
      if (expired_id == id) worker = expired_worker;
    }
    Statement insert(db_, "INSERT INTO logs (job_id, at, text) VALUES (?1, ?2, ?3)");
    insert.BindText(1, id).BindDouble(2, now).BindText(
        3, "[job store] lease of worker '" + worker + "' expired; " + outcome + "\n");
    insert.Run();
  }
  transaction.Commit();
  return static_cast<int>(outcomes.size());
}

std::optional<nlohmann::json> SqliteJobStore::Result(const std::string& id) {
  std::string body;
  {
    std::lock_guard lock(mutex_);
    Statement select(db_, "SELECT body FROM results WHERE job_id = ?1");
    select.BindText(1, id);
    if (!select.Step()) return std::nullopt;
    body = select.Text(0);
  }
  return ParseStoredJson(body, "result of job " + id);
}

int SqliteJobStore::CountQueued() {
  std::lock_guard lock(mutex_);
  Statement count(db_, "SELECT COUNT(*) FROM jobs WHERE state = 'queued'");
  count.Step();
  return static_cast<int>(count.Int(0));
}

std::string SqliteJobStore::FullReason() {
  const std::int64_t page_size = PragmaInt(db_, "PRAGMA page_size");
  const std::int64_t free_pages = PragmaInt(db_, "PRAGMA freelist_count");
  const std::int64_t room =
      (PragmaInt(db_, "PRAGMA max_page_count") - PragmaInt(db_, "PRAGMA page_count") + free_pages) * page_size;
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

void SqliteJobStore::RequireRoomForNewJobs() {
  // The last megabyte is kept for the jobs that run: their progress, logs and results.
  const std::string full = FullReason();
  if (!full.empty()) throw StoreUnavailable("job store: " + full);
}

bool SqliteJobStore::Healthy(std::string* reason) {
  // The reasons name no file: /readyz shows them to clients.
  std::string why;
  try {
    std::lock_guard lock(mutex_);
    if (sqlite3_db_readonly(db_, "main") == 1) {
      why = "the database is open read-only";
    } else {
      // Takes the write lock (and reads the schema), then gives it back without writing.
      WriteTransaction transaction(db_);
      Statement read(db_, "SELECT COUNT(*) FROM jobs WHERE state = 'queued'");
      read.Step();
      why = FullReason();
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
    Statement check(db_, "PRAGMA quick_check(5)");
    while (check.Step()) {
      std::string line = check.Text(0);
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

#include "server/store/postgres_job_store.h"

#include <libpq-fe.h>
#include <poll.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <string_view>
#include <thread>
#include <utility>

#include "server/store/store_detail.h"

namespace rlc {
namespace postgres_detail {
namespace {

using store_detail::DecodeCursor;
using store_detail::Dump;
using store_detail::EncodeCursor;
using store_detail::NewJobId;
using store_detail::ParseStoredJson;
using store_detail::ThrowCorrupt;

// ---------------------------------------------------------------------------------------------
// Schema. Migration N brings a database from version N-1 to N. Never edit a migration that has
// shipped; append a new one. Version 1 has the columns of SQLite's version 2, and `seq` for a
// first-in-first-out claim order (SQLite's rowid). Ids sort bytewise (COLLATE "C") whatever the
// database's locale, so that list pages and cursors order as on SQLite.

constexpr const char* kMigrations[] = {
    R"sql(
CREATE TABLE jobs (
  id                 TEXT COLLATE "C" PRIMARY KEY,
  seq                BIGSERIAL NOT NULL,
  kind               TEXT NOT NULL CHECK (kind IN ('solve', 'simulation')),
  state              TEXT NOT NULL
                     CHECK (state IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
  model              TEXT NOT NULL,
  parent_id          TEXT NOT NULL DEFAULT '',
  request            TEXT NOT NULL,
  idempotency_key    TEXT UNIQUE,
  request_hash       TEXT NOT NULL DEFAULT '',
  attempts           INTEGER NOT NULL DEFAULT 0,
  max_attempts       INTEGER NOT NULL DEFAULT 3,
  worker             TEXT NOT NULL DEFAULT '',
  lease_expires_at   DOUBLE PRECISION NOT NULL DEFAULT 0,
  created_at         DOUBLE PRECISION NOT NULL,
  started_at         DOUBLE PRECISION NOT NULL DEFAULT 0,
  finished_at        DOUBLE PRECISION NOT NULL DEFAULT 0,
  cancel_requested   BOOLEAN NOT NULL DEFAULT FALSE,
  error              TEXT NOT NULL DEFAULT '',
  objective_value    DOUBLE PRECISION,
  solver_status      TEXT NOT NULL DEFAULT '',
  progress_iteration INTEGER,
  progress_objective DOUBLE PRECISION,
  progress_violation DOUBLE PRECISION,
  progress_elapsed   DOUBLE PRECISION
);
CREATE INDEX jobs_queue ON jobs (created_at, seq) WHERE state = 'queued';
CREATE INDEX jobs_leases ON jobs (lease_expires_at) WHERE state = 'running';
CREATE INDEX jobs_created_id ON jobs (created_at, id);
CREATE INDEX jobs_model ON jobs (model);
CREATE INDEX jobs_parent ON jobs (parent_id);
CREATE TABLE progress (
  seq       BIGSERIAL PRIMARY KEY,
  job_id    TEXT COLLATE "C" NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  iteration INTEGER NOT NULL,
  objective DOUBLE PRECISION,
  violation DOUBLE PRECISION,
  elapsed   DOUBLE PRECISION
);
CREATE INDEX progress_job ON progress (job_id, seq);
CREATE TABLE logs (
  seq    BIGSERIAL PRIMARY KEY,
  job_id TEXT COLLATE "C" NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  at     DOUBLE PRECISION NOT NULL,
  text   TEXT NOT NULL
);
CREATE INDEX logs_job ON logs (job_id, seq);
CREATE TABLE results (
  job_id TEXT COLLATE "C" PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
  body   TEXT NOT NULL
);
)sql",
    // 2: sweeps and their points (each a solve job, then its simulation), as SQLite's version 3.
    R"sql(
CREATE TABLE sweeps (
  id         TEXT COLLATE "C" PRIMARY KEY,
  request    TEXT NOT NULL,
  created_at DOUBLE PRECISION NOT NULL
);
CREATE TABLE sweep_points (
  sweep_id      TEXT COLLATE "C" NOT NULL REFERENCES sweeps (id) ON DELETE CASCADE,
  point         INTEGER NOT NULL,
  overrides     TEXT NOT NULL,
  solve_id      TEXT NOT NULL,
  simulation_id TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (sweep_id, point)
);
)sql",
    // 3: who submitted a job, for the per-client limit of queued jobs (SQLite's version 4).
    R"sql(
ALTER TABLE jobs ADD COLUMN client TEXT NOT NULL DEFAULT '';
CREATE INDEX jobs_client_queued ON jobs (client) WHERE state = 'queued';
)sql",
};
constexpr int kSchemaVersion = static_cast<int>(std::size(kMigrations));

// The columns ReadJob expects, in this order (as on SQLite).
constexpr const char* kJobColumns =
    "id, kind, state, model, parent_id, request, attempts, max_attempts, worker, "
    "lease_expires_at, created_at, started_at, finished_at, cancel_requested, error, "
    "objective_value, solver_status, progress_iteration, progress_objective, progress_violation, "
    "progress_elapsed";

// The database server's clock, as unix seconds: one clock for every host's leases.
constexpr const char* kNow = "extract(epoch FROM statement_timestamp())::float8";

// The wake-up channel of a store: one per schema, so that stores in other schemas of the same
// database (several deployments, or tests running in parallel) do not wake each other's workers.
constexpr const char* kChannel = "'rlc_jobs_' || current_schema()";

// Advisory lock keys (database-wide): migrations, submissions (the idempotency check, the queue
// limit and the insert of concurrent Submits are serialised), lease recovery.
constexpr std::int64_t kMigrateLock = 0x726c630001;
constexpr std::int64_t kSubmitLock = 0x726c630002;
constexpr std::int64_t kRecoverLock = 0x726c630003;

// ---------------------------------------------------------------------------------------------
// Errors.

// SQLSTATEs that mean "not now" rather than "wrong": connection (08), transaction rollback:
// deadlock, serialization (40), insufficient resources (53), operator intervention: shutdown
// (57), system error (58), authorization (28), unknown database (3D), read-only standby (25006),
// lock not available (55P03). No SQLSTATE at all: the client library failed (connection lost).
bool IsUnavailable(const char* sqlstate) {
  if (sqlstate == nullptr) return true;
  const std::string_view state(sqlstate);
  for (std::string_view prefix : {"08", "40", "53", "57", "58", "28", "3D", "25006", "55P03"}) {
    if (state.substr(0, prefix.size()) == prefix) return true;
  }
  return false;
}

std::string Trimmed(const char* text) {
  std::string out = text != nullptr ? text : "";
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

[[noreturn]] void ThrowPostgres(PGconn* conn, const PGresult* result, std::string_view context) {
  std::string message = "job store: ";
  message += context;
  message += ": ";
  message += Trimmed(result != nullptr ? PQresultErrorMessage(result) : PQerrorMessage(conn));
  const char* sqlstate = result != nullptr ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  if (PQstatus(conn) != CONNECTION_OK || IsUnavailable(sqlstate)) throw StoreUnavailable(message);
  throw std::runtime_error(message);
}

// PostgreSQL text holds neither NUL nor invalid UTF-8 (SQLite takes both): such bytes become
// U+FFFD, so that a log line or an error message from a job can always be stored.
std::string ValidText(std::string_view in) {
  std::string out;
  out.reserve(in.size());
  std::size_t i = 0;
  while (i < in.size()) {
    const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(in[k]); };
    const unsigned char c = byte(i);
    const std::size_t length = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    bool ok = length > 0 && c != 0 && i + length <= in.size();
    std::uint32_t code = length == 1 ? c : length == 2 ? (c & 0x1f) : length == 3 ? (c & 0x0f) : (c & 0x07);
    for (std::size_t k = 1; ok && k < length; ++k) {
      ok = (byte(i + k) & 0xc0) == 0x80;
      code = (code << 6) | (byte(i + k) & 0x3f);
    }
    if (ok && length > 1) {
      constexpr std::uint32_t kSmallest[] = {0, 0, 0x80, 0x800, 0x10000};  // no overlong forms
      ok = code >= kSmallest[length] && code <= 0x10ffff && (code < 0xd800 || code > 0xdfff);
    }
    if (ok) {
      out.append(in.substr(i, length));
      i += length;
    } else {
      out += "\xef\xbf\xbd";
      ++i;
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Statement parameters, all sent as text ($1, $2, ...; casts in the SQL give the types).

class Params {
 public:
  Params& Text(std::string_view value) {
    values_.emplace_back(ValidText(value));
    return *this;
  }
  // NULL for an empty string (idempotency keys: UNIQUE allows many NULLs).
  Params& TextOrNull(std::string_view value) { return value.empty() ? Null() : Text(value); }
  // NaN is stored as NULL (as SQLite does) and reads back as NaN.
  Params& Double(double value) {
    if (std::isnan(value)) return Null();
    if (std::isinf(value)) {
      values_.emplace_back(value > 0 ? "Infinity" : "-Infinity");
      return *this;
    }
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", value);  // exact round trip
    values_.emplace_back(text);
    return *this;
  }
  Params& OptionalDouble(std::optional<double> value) { return value ? Double(*value) : Null(); }
  Params& Int(std::int64_t value) {
    values_.emplace_back(std::to_string(value));
    return *this;
  }
  Params& Null() {
    values_.emplace_back(std::nullopt);
    return *this;
  }

  std::vector<const char*> Pointers() const {
    std::vector<const char*> pointers;
    for (const auto& value : values_) pointers.push_back(value ? value->c_str() : nullptr);
    return pointers;
  }
  int Size() const { return static_cast<int>(values_.size()); }

 private:
  std::vector<std::optional<std::string>> values_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// A result, cleared on destruction. Rows and columns are 0-based.

class QueryResult {
 public:
  explicit QueryResult(PGresult* result) : result_(result, &PQclear) {}

  int Rows() const { return PQntuples(result_.get()); }
  bool IsNull(int row, int column) const { return PQgetisnull(result_.get(), row, column) == 1; }
  std::string Text(int row, int column) const {
    return std::string(PQgetvalue(result_.get(), row, column),
                       static_cast<std::size_t>(PQgetlength(result_.get(), row, column)));
  }
  double Double(int row, int column) const {
    return std::strtod(PQgetvalue(result_.get(), row, column), nullptr);
  }
  double DoubleOrNan(int row, int column) const {
    return IsNull(row, column) ? std::nan("") : Double(row, column);
  }
  std::optional<double> OptionalDouble(int row, int column) const {
    if (IsNull(row, column)) return std::nullopt;
    return Double(row, column);
  }
  std::int64_t Int(int row, int column) const {
    return std::strtoll(PQgetvalue(result_.get(), row, column), nullptr, 10);
  }
  bool Bool(int row, int column) const { return PQgetvalue(result_.get(), row, column)[0] == 't'; }
  // Rows changed by an INSERT, UPDATE or DELETE.
  int Affected() const { return std::atoi(PQcmdTuples(result_.get())); }
  // Null when libpq ran out of memory or lost the connection.
  const PGresult* Raw() const { return result_.get(); }

 private:
  std::unique_ptr<PGresult, decltype(&PQclear)> result_;
};

// One libpq connection, finished on destruction.
class Connection {
 public:
  explicit Connection(const std::string& url) {
    // The URL's own settings override the first two; the client encoding is always UTF-8.
    const char* keys[] = {"connect_timeout", "application_name", "dbname", "client_encoding", nullptr};
    const char* values[] = {"10", "rlc", url.c_str(), "UTF8", nullptr};
    conn_ = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
    if (conn_ == nullptr) throw StoreUnavailable("job store: out of memory connecting to PostgreSQL");
    if (PQstatus(conn_) != CONNECTION_OK) {
      const std::string message = "job store: cannot connect to " + PostgresJobStore::Redact(url) +
                                  ": " + Trimmed(PQerrorMessage(conn_));
      PQfinish(conn_);
      throw StoreUnavailable(message);
    }
    // NOTICEs ("relation already exists, skipping") are not errors; keep them off stderr.
    PQsetNoticeProcessor(conn_, [](void*, const char*) {}, nullptr);
  }
  ~Connection() { PQfinish(conn_); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  bool Ok() const { return PQstatus(conn_) == CONNECTION_OK; }
  // Re-opens a lost connection; false if that failed too.
  bool Reset() {
    PQreset(conn_);
    return Ok();
  }
  PGconn* Raw() { return conn_; }

  // One statement with parameters; throws on anything but success.
  QueryResult Exec(const std::string& sql, const Params& params = {}) {
    const std::vector<const char*> values = params.Pointers();
    QueryResult result(PQexecParams(conn_, sql.c_str(), params.Size(), nullptr, values.data(), nullptr,
                               nullptr, /*resultFormat=*/0));
    Check(result, "statement");
    return result;
  }
  // Several statements without parameters (migrations).
  void ExecScript(const char* script) {
    QueryResult result(PQexec(conn_, script));
    Check(result, "migration");
  }

 private:
  void Check(const QueryResult& result, std::string_view context) {
    // A null PGresult (out of memory, connection lost) has status PGRES_FATAL_ERROR.
    const ExecStatusType status = PQresultStatus(result.Raw());
    if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      ThrowPostgres(conn_, result.Raw(), context);
    }
  }

  PGconn* conn_ = nullptr;
};

namespace {

// A transaction, rolled back on destruction unless committed (also after a failed statement,
// which leaves the connection in an aborted transaction until then).
class Transaction {
 public:
  explicit Transaction(Connection& db) : db_(db) { db_.Exec("BEGIN"); }
  ~Transaction() {
    if (!committed_ && db_.Ok()) PQclear(PQexec(db_.Raw(), "ROLLBACK"));
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void Commit() {
    db_.Exec("COMMIT");
    committed_ = true;
  }

 private:
  Connection& db_;
  bool committed_ = false;
};

// "$n", the n-th statement parameter.
std::string Placeholder(int n) {
  std::string text = "$";
  text += std::to_string(n);
  return text;
}

std::string JobSelect(std::string_view where) {
  std::string sql = "SELECT ";
  sql += kJobColumns;
  sql += " FROM jobs ";
  sql += where;
  return sql;
}

// Reads the kJobColumns of one row.
JobRecord ReadJob(const QueryResult& rows, int row) {
  JobRecord job;
  job.id = rows.Text(row, 0);
  const auto kind = ParseJobKind(rows.Text(row, 1));
  const auto state = ParseJobState(rows.Text(row, 2));
  if (!kind || !state) ThrowCorrupt("job " + job.id + " has an unknown kind or state");
  job.kind = *kind;
  job.state = *state;
  job.model = rows.Text(row, 3);
  job.parent_id = rows.Text(row, 4);
  job.request = ParseStoredJson(rows.Text(row, 5), "request of job " + job.id);
  job.attempts = static_cast<int>(rows.Int(row, 6));
  job.max_attempts = static_cast<int>(rows.Int(row, 7));
  job.worker = rows.Text(row, 8);
  job.lease_expires_at = rows.Double(row, 9);
  job.created_at = rows.Double(row, 10);
  job.started_at = rows.Double(row, 11);
  job.finished_at = rows.Double(row, 12);
  job.cancel_requested = rows.Bool(row, 13);
  job.error = rows.Text(row, 14);
  job.objective_value = rows.OptionalDouble(row, 15);
  job.solver_status = rows.Text(row, 16);
  if (!rows.IsNull(row, 17)) job.progress_iteration = static_cast<int>(rows.Int(row, 17));
  job.progress_objective = rows.OptionalDouble(row, 18);
  job.progress_violation = rows.OptionalDouble(row, 19);
  job.progress_elapsed = rows.OptionalDouble(row, 20);
  return job;
}

void Notify(Connection& db) {
  db.Exec(std::string("SELECT pg_notify(") + kChannel + ", '')");
}

int ReadSchemaVersion(Connection& db) {
  if (db.Exec("SELECT to_regclass('rlc_schema') IS NULL").Bool(0, 0)) return 0;
  const QueryResult version = db.Exec("SELECT COALESCE(MAX(version), 0) FROM rlc_schema");
  return static_cast<int>(version.Int(0, 0));
}

}  // namespace
}  // namespace postgres_detail

using postgres_detail::Connection;
using postgres_detail::Params;
using postgres_detail::Placeholder;
using store_detail::DecodeCursor;
using store_detail::Dump;
using store_detail::EncodeCursor;
using store_detail::NewJobId;
using store_detail::ParseStoredJson;
using store_detail::ThrowCorrupt;
using postgres_detail::QueryResult;

// -----------------------------------------------------------------------------------------------

PostgresJobStore::PostgresJobStore(const std::string& url)
    : url_(url), db_(std::make_unique<Connection>(url)) {
  Migrate();
}

PostgresJobStore::~PostgresJobStore() = default;

int PostgresJobStore::SchemaVersion() { return postgres_detail::kSchemaVersion; }

std::string PostgresJobStore::Redact(const std::string& url) {
  std::string out = url;
  if (const std::size_t scheme = out.find("://"); scheme != std::string::npos) {
    const std::size_t start = scheme + 3;
    const std::size_t at = out.find('@', start);
    const std::size_t slash = out.find('/', start);
    if (at != std::string::npos && (slash == std::string::npos || at < slash)) {
      const std::size_t colon = out.find(':', start);
      if (colon != std::string::npos && colon < at) out.replace(colon + 1, at - colon - 1, "***");
    }
  }
  for (std::size_t at = out.find("password="); at != std::string::npos;
       at = out.find("password=", at + 1)) {
    const std::size_t start = at + 9;
    const std::size_t end = std::min(out.find_first_of("& ", start), out.size());
    out.replace(start, end - start, "***");
  }
  return out;
}

Connection& PostgresJobStore::Db() {
  if (!db_->Ok() && !db_->Reset()) {
    throw StoreUnavailable("job store: lost the connection to " + Redact(url_) + ": " +
                           postgres_detail::Trimmed(PQerrorMessage(db_->Raw())));
  }
  return *db_;
}

void PostgresJobStore::Migrate() {
  using postgres_detail::kSchemaVersion;
  Connection& db = *db_;
  // Read first, so that a current database on a read-only standby opens (and reports itself
  // unhealthy) without writing.
  int version = postgres_detail::ReadSchemaVersion(db);
  const auto check_not_newer = [&] {
    if (version > kSchemaVersion) {
      throw StoreUnavailable("job store: " + Redact(url_) + " has schema version " +
                             std::to_string(version) + ", newer than this binary (" +
                             std::to_string(kSchemaVersion) + ")");
    }
  };
  check_not_newer();
  if (version == kSchemaVersion) return;
  postgres_detail::Transaction transaction(db);
  db.Exec("SELECT pg_advisory_xact_lock($1::bigint)", Params().Int(postgres_detail::kMigrateLock));
  db.Exec("CREATE TABLE IF NOT EXISTS rlc_schema (version INTEGER NOT NULL)");
  version = postgres_detail::ReadSchemaVersion(db);  // another process may have migrated meanwhile
  check_not_newer();
  if (version == kSchemaVersion) {
    transaction.Commit();
    return;
  }
  for (int next = version + 1; next <= kSchemaVersion; ++next) {
    db.ExecScript(postgres_detail::kMigrations[next - 1]);
  }
  db.Exec("DELETE FROM rlc_schema");
  db.Exec("INSERT INTO rlc_schema (version) VALUES ($1::integer)", Params().Int(kSchemaVersion));
  transaction.Commit();
}

std::optional<JobRecord> PostgresJobStore::GetLocked(const std::string& id) {
  const QueryResult rows = Db().Exec(postgres_detail::JobSelect("WHERE id = $1::text"), Params().Text(id));
  if (rows.Rows() == 0) return std::nullopt;
  return postgres_detail::ReadJob(rows, 0);
}

SubmitResult PostgresJobStore::Submit(const SubmitRequest& request, int max_queued) {
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  postgres_detail::Transaction transaction(db);
  db.Exec("SELECT pg_advisory_xact_lock($1::bigint)", Params().Int(postgres_detail::kSubmitLock));
  SubmitResult result = SubmitLocked(request, max_queued);
  transaction.Commit();
  return result;
}

SubmitResult PostgresJobStore::SubmitLocked(const SubmitRequest& request, int max_queued) {
  Connection& db = *db_;
  if (!request.idempotency_key.empty()) {
    const QueryResult existing =
        db.Exec("SELECT id, request_hash, kind FROM jobs WHERE idempotency_key = $1::text",
                Params().Text(request.idempotency_key));
    if (existing.Rows() > 0) {
      if (existing.Text(0, 1) != request.request_hash ||
          existing.Text(0, 2) != ToString(request.kind)) {
        throw StoreConflict("idempotency key '" + request.idempotency_key +
                            "' was already used with a different request");
      }
      auto job = GetLocked(existing.Text(0, 0));
      if (!job) ThrowCorrupt("idempotent job vanished");
      return {std::move(*job), false};
    }
  }
  if (max_queued > 0) {
    const std::int64_t queued = db.Exec("SELECT COUNT(*) FROM jobs WHERE state = 'queued'").Int(0, 0);
    if (queued >= max_queued) {
      throw StoreFull("the queue is full: " + std::to_string(queued) + " jobs queued (limit " +
                      std::to_string(max_queued) + ")");
    }
    RequireClientRoom(request, 1);
  }
  std::string id;
  for (;;) {  // a collision of 64 random bits is all but impossible; never reuse an id anyway
    id = NewJobId();
    if (db.Exec("SELECT 1 FROM jobs WHERE id = $1::text", Params().Text(id)).Rows() == 0) break;
  }
  const QueryResult inserted = db.Exec(
      std::string("INSERT INTO jobs (id, kind, state, model, parent_id, request, idempotency_key, "
                  "request_hash, max_attempts, client, created_at) "
                  "VALUES ($1, $2, 'queued', $3, $4, $5, $6, $7, $8::integer, $9, ") +
          postgres_detail::kNow + ") RETURNING " + postgres_detail::kJobColumns,
      Params()
          .Text(id)
          .Text(ToString(request.kind))
          .Text(request.model)
          .Text(request.parent_id)
          .Text(Dump(request.request))
          .TextOrNull(request.idempotency_key)
          .Text(request.request_hash)
          .Int(std::max(1, request.max_attempts))
          .Text(request.client));
  JobRecord job = postgres_detail::ReadJob(inserted, 0);
  postgres_detail::Notify(db);  // delivered at commit
  return {std::move(job), true};
}

void PostgresJobStore::RequireClientRoom(const SubmitRequest& request, std::int64_t jobs) {
  if (request.client.empty() || request.max_queued_per_client <= 0) return;
  const std::int64_t queued =
      db_->Exec("SELECT COUNT(*) FROM jobs WHERE client = $1::text AND state = 'queued'", Params().Text(request.client))
          .Int(0, 0);
  if (queued + jobs > request.max_queued_per_client) {
    throw StoreFull("this client has " + std::to_string(queued) + " jobs queued, and may have " +
                    std::to_string(request.max_queued_per_client) + " (" + std::to_string(jobs) +
                    (jobs == 1 ? " more was asked for)" : " more were asked for)"));
  }
}

SweepRecord PostgresJobStore::CreateSweep(const nlohmann::json& request,
                                          const std::vector<nlohmann::json>& overrides,
                                          const std::vector<std::optional<SubmitRequest>>& solves,
                                          int max_queued) {
  if (overrides.size() != solves.size()) throw std::invalid_argument("one override set per solve");
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  postgres_detail::Transaction transaction(db);
  db.Exec("SELECT pg_advisory_xact_lock($1::bigint)", Params().Int(postgres_detail::kSubmitLock));
  if (max_queued > 0) {
    const std::int64_t queued = db.Exec("SELECT COUNT(*) FROM jobs WHERE state = 'queued'").Int(0, 0);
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
  SweepRecord sweep;
  for (;;) {
    sweep.id = NewJobId();
    if (db.Exec("SELECT 1 FROM sweeps WHERE id = $1::text", Params().Text(sweep.id)).Rows() == 0) break;
  }
  sweep.request = request;
  sweep.created_at = db.Exec(std::string("INSERT INTO sweeps (id, request, created_at) VALUES ($1, $2, ") +
                                 postgres_detail::kNow + ") RETURNING created_at",
                             Params().Text(sweep.id).Text(Dump(request)))
                         .Double(0, 0);
  for (std::size_t i = 0; i < solves.size(); ++i) {
    std::string solve_id;  // "" for a point that waits for its neighbour
    if (solves[i]) {
      SubmitRequest solve = *solves[i];
      solve.parent_id = sweep.id;
      solve_id = SubmitLocked(solve, 0).job.id;
    }
    db.Exec("INSERT INTO sweep_points (sweep_id, point, overrides, solve_id) VALUES ($1, $2::integer, $3, $4)",
            Params()
                .Text(sweep.id)
                .Int(static_cast<std::int64_t>(i))
                .Text(Dump(overrides[i]))
                .Text(solve_id));
    sweep.points.push_back({static_cast<int>(i), overrides[i], solve_id, ""});
  }
  transaction.Commit();
  return sweep;
}

std::optional<SweepRecord> PostgresJobStore::GetSweep(const std::string& id) {
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  const QueryResult head =
      db.Exec("SELECT request, created_at FROM sweeps WHERE id = $1::text", Params().Text(id));
  if (head.Rows() == 0) return std::nullopt;
  SweepRecord sweep;
  sweep.id = id;
  sweep.request = ParseStoredJson(head.Text(0, 0), "request of sweep " + id);
  sweep.created_at = head.Double(0, 1);
  const QueryResult points = db.Exec(
      "SELECT point, overrides, solve_id, simulation_id FROM sweep_points WHERE sweep_id = $1::text "
      "ORDER BY point",
      Params().Text(id));
  for (int row = 0; row < points.Rows(); ++row) {
    sweep.points.push_back({static_cast<int>(points.Int(row, 0)),
                            ParseStoredJson(points.Text(row, 1), "overrides of sweep " + id),
                            points.Text(row, 2), points.Text(row, 3)});
  }
  return sweep;
}

bool PostgresJobStore::SetSweepSolve(const std::string& sweep_id, int point, const std::string& solve_id) {
  return SetSweepPointJob("solve_id", sweep_id, point, solve_id);
}

bool PostgresJobStore::SetSweepSimulation(const std::string& sweep_id, int point,
                                          const std::string& simulation_id) {
  return SetSweepPointJob("simulation_id", sweep_id, point, simulation_id);
}

bool PostgresJobStore::SetSweepPointJob(const char* column, const std::string& sweep_id, int point,
                                        const std::string& job_id) {
  std::lock_guard lock(mutex_);
  const std::string c = column;
  return Db().Exec("UPDATE sweep_points SET " + c + " = $3 WHERE sweep_id = $1 AND point = $2::integer AND " + c + " = ''",
                   Params().Text(sweep_id).Int(point).Text(job_id))
             .Affected() == 1;
}

std::optional<JobRecord> PostgresJobStore::Get(const std::string& id) {
  std::lock_guard lock(mutex_);
  return GetLocked(id);
}

ListPage PostgresJobStore::List(const ListFilter& filter) {
  const int limit = std::clamp(filter.limit, 1, kMaxListLimit);
  std::optional<std::pair<double, std::string>> after;
  if (!filter.cursor.empty()) after = DecodeCursor(filter.cursor);

  // Only the conditions in use, so that the planner can pick an index; all values are bound.
  Params params;
  std::string where = "WHERE TRUE";
  const auto bind = [&](const std::string& value) {
    params.Text(value);
    return Placeholder(params.Size());
  };
  if (filter.state) where += " AND state = " + bind(ToString(*filter.state));
  if (!filter.model.empty()) where += " AND model = " + bind(filter.model);
  if (filter.kind) where += " AND kind = " + bind(ToString(*filter.kind));
  if (!filter.parent_id.empty()) where += " AND parent_id = " + bind(filter.parent_id);
  if (after) {
    params.Double(after->first);
    const std::string created = Placeholder(params.Size()) + "::float8";
    where += " AND (created_at, id) < (" + created + ", " + bind(after->second) + "::text)";
  }
  params.Int(limit + 1);  // one more tells whether another page follows
  where += " ORDER BY created_at DESC, id DESC LIMIT $" + std::to_string(params.Size()) + "::integer";

  std::lock_guard lock(mutex_);
  const QueryResult rows = Db().Exec(postgres_detail::JobSelect(where), params);
  ListPage page;
  for (int row = 0; row < rows.Rows(); ++row) {
    if (static_cast<int>(page.jobs.size()) == limit) {
      const JobRecord& last = page.jobs.back();
      page.next_cursor = EncodeCursor(last.created_at, last.id);
      break;
    }
    page.jobs.push_back(postgres_detail::ReadJob(rows, row));
  }
  return page;
}

std::optional<JobRecord> PostgresJobStore::Claim(const std::string& worker, double lease_seconds) {
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  postgres_detail::Transaction transaction(db);
  // SKIP LOCKED: a job another worker is claiming right now is passed over, not waited for.
  const std::string now = postgres_detail::kNow;
  const QueryResult claimed = db.Exec(
      "UPDATE jobs SET state = 'running', attempts = attempts + 1, worker = $1, started_at = " +
          now + ", lease_expires_at = " + now +
          " + $2::float8, progress_iteration = NULL, progress_objective = NULL, "
          "progress_violation = NULL, progress_elapsed = NULL "
          "WHERE id = (SELECT id FROM jobs WHERE state = 'queued' ORDER BY created_at, seq "
          "LIMIT 1 FOR UPDATE SKIP LOCKED) RETURNING " +
          postgres_detail::kJobColumns,
      Params().Text(worker).Double(lease_seconds));
  if (claimed.Rows() == 0) {
    transaction.Commit();
    return std::nullopt;
  }
  JobRecord job = postgres_detail::ReadJob(claimed, 0);
  db.Exec("DELETE FROM progress WHERE job_id = $1::text", Params().Text(job.id));  // earlier attempt
  transaction.Commit();
  return job;
}

bool PostgresJobStore::ExtendLease(const std::string& id, const std::string& worker,
                                   double lease_seconds) {
  std::lock_guard lock(mutex_);
  return Db().Exec(std::string("UPDATE jobs SET lease_expires_at = ") + postgres_detail::kNow +
                       " + $3::float8 WHERE id = $1 AND worker = $2 AND state = 'running'",
                   Params().Text(id).Text(worker).Double(lease_seconds))
             .Affected() == 1;
}

bool PostgresJobStore::AppendProgress(const std::string& id, const std::string& worker,
                                      const ProgressPoint& point) {
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  postgres_detail::Transaction transaction(db);
  const QueryResult updated = db.Exec(
      "UPDATE jobs SET progress_iteration = $3::integer, progress_objective = $4::float8, "
      "progress_violation = $5::float8, progress_elapsed = $6::float8 "
      "WHERE id = $1 AND worker = $2 AND state = 'running'",
      Params()
          .Text(id)
          .Text(worker)
          .Int(point.iteration)
          .Double(point.objective)
          .Double(point.violation)
          .Double(point.elapsed_seconds));
  if (updated.Affected() != 1) return false;  // rolled back (nothing was changed anyway)
  db.Exec(
      "INSERT INTO progress (job_id, iteration, objective, violation, elapsed) "
      "VALUES ($1, $2::integer, $3::float8, $4::float8, $5::float8)",
      Params()
          .Text(id)
          .Int(point.iteration)
          .Double(point.objective)
          .Double(point.violation)
          .Double(point.elapsed_seconds));
  transaction.Commit();
  return true;
}

std::vector<ProgressPoint> PostgresJobStore::Progress(const std::string& id) {
  std::lock_guard lock(mutex_);
  const QueryResult rows = Db().Exec(
      "SELECT iteration, objective, violation, elapsed FROM progress WHERE job_id = $1::text "
      "ORDER BY seq",
      Params().Text(id));
  std::vector<ProgressPoint> points;
  for (int row = 0; row < rows.Rows(); ++row) {
    points.push_back({static_cast<int>(rows.Int(row, 0)), rows.DoubleOrNan(row, 1),
                      rows.DoubleOrNan(row, 2), rows.DoubleOrNan(row, 3)});
  }
  return points;
}

void PostgresJobStore::AppendLog(const std::string& id, const std::string& text) {
  if (text.empty()) return;
  std::lock_guard lock(mutex_);
  Db().Exec(std::string("INSERT INTO logs (job_id, at, text) SELECT $1::text, ") +
                postgres_detail::kNow +
                ", $2::text WHERE EXISTS (SELECT 1 FROM jobs WHERE id = $1::text)",
            Params().Text(id).Text(text));
}

std::string PostgresJobStore::Log(const std::string& id) {
  std::lock_guard lock(mutex_);
  const QueryResult rows =
      Db().Exec("SELECT text FROM logs WHERE job_id = $1::text ORDER BY seq", Params().Text(id));
  std::string log;
  for (int row = 0; row < rows.Rows(); ++row) log += rows.Text(row, 0);
  return log;
}

bool PostgresJobStore::Complete(const std::string& id, const std::string& worker,
                                const nlohmann::json& result,
                                std::optional<double> objective_value,
                                const std::string& solver_status) {
  const std::string body = Dump(result);  // before taking the lock: results can be large
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  postgres_detail::Transaction transaction(db);
  const QueryResult updated = db.Exec(
      std::string("UPDATE jobs SET state = 'succeeded', finished_at = ") + postgres_detail::kNow +
          ", lease_expires_at = 0, objective_value = $3::float8, solver_status = $4, error = '' "
          "WHERE id = $1 AND worker = $2 AND state = 'running'",
      Params().Text(id).Text(worker).OptionalDouble(objective_value).Text(solver_status));
  if (updated.Affected() != 1) return false;
  db.Exec(
      "INSERT INTO results (job_id, body) VALUES ($1, $2) "
      "ON CONFLICT (job_id) DO UPDATE SET body = EXCLUDED.body",
      Params().Text(id).Text(body));
  transaction.Commit();
  return true;
}

bool PostgresJobStore::Fail(const std::string& id, const std::string& worker,
                            const std::string& error) {
  std::lock_guard lock(mutex_);
  return Db().Exec(std::string("UPDATE jobs SET state = 'failed', finished_at = ") +
                       postgres_detail::kNow +
                       ", lease_expires_at = 0, error = $3 "
                       "WHERE id = $1 AND worker = $2 AND state = 'running'",
                   Params().Text(id).Text(worker).Text(error))
             .Affected() == 1;
}

bool PostgresJobStore::RequestCancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  postgres_detail::Transaction transaction(db);
  bool changed =
      db.Exec(std::string("UPDATE jobs SET state = 'cancelled', cancel_requested = TRUE, "
                          "finished_at = ") +
                  postgres_detail::kNow +
                  ", error = 'cancelled before it started' WHERE id = $1 AND state = 'queued'",
              Params().Text(id))
          .Affected() == 1;
  if (!changed) {
    changed = db.Exec("UPDATE jobs SET cancel_requested = TRUE WHERE id = $1 AND state = 'running'",
                      Params().Text(id))
                  .Affected() == 1;
  }
  transaction.Commit();
  return changed;
}

bool PostgresJobStore::MarkCancelled(const std::string& id, const std::string& worker) {
  std::lock_guard lock(mutex_);
  return Db().Exec(std::string("UPDATE jobs SET state = 'cancelled', finished_at = ") +
                       postgres_detail::kNow +
                       ", lease_expires_at = 0, "
                       "error = CASE WHEN cancel_requested THEN 'cancelled on request' "
                       "ELSE 'cancelled by the worker' END "
                       "WHERE id = $1 AND worker = $2 AND state = 'running'",
                   Params().Text(id).Text(worker))
             .Affected() == 1;
}

bool PostgresJobStore::Release(const std::string& id, const std::string& worker) {
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  postgres_detail::Transaction transaction(db);
  // A job whose cancel was requested is not run again: it becomes cancelled.
  const QueryResult released = db.Exec(
      std::string(
          "UPDATE jobs SET "
          "state = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'queued' END, "
          "attempts = CASE WHEN cancel_requested THEN attempts ELSE GREATEST(attempts - 1, 0) END, "
          "worker = CASE WHEN cancel_requested THEN worker ELSE '' END, "
          "started_at = CASE WHEN cancel_requested THEN started_at ELSE 0 END, "
          "finished_at = CASE WHEN cancel_requested THEN ") +
          postgres_detail::kNow +
          " ELSE 0 END, "
          "error = CASE WHEN cancel_requested THEN 'cancelled on request' ELSE error END, "
          "lease_expires_at = 0 "
          "WHERE id = $1 AND worker = $2 AND state = 'running' RETURNING state",
      Params().Text(id).Text(worker));
  if (released.Rows() != 1) return false;
  if (released.Text(0, 0) == "queued") postgres_detail::Notify(db);
  transaction.Commit();
  return true;
}

bool PostgresJobStore::Delete(const std::string& id) {
  std::lock_guard lock(mutex_);
  // Progress, logs and the result go with the row (ON DELETE CASCADE).
  return Db().Exec("DELETE FROM jobs WHERE id = $1 AND state <> 'running'", Params().Text(id))
             .Affected() == 1;
}

int PostgresJobStore::RecoverExpiredLeases() {
  std::lock_guard lock(mutex_);
  Connection& db = Db();
  postgres_detail::Transaction transaction(db);
  // One recovering process at a time (the others have nothing left to do), so that two never
  // lock the same expired rows in different orders.
  if (!db.Exec("SELECT pg_try_advisory_xact_lock($1::bigint)",
               Params().Int(postgres_detail::kRecoverLock))
           .Bool(0, 0)) {
    transaction.Commit();
    return 0;
  }
  // One instant for the whole recovery: the transaction's start on the server's clock.
  const double now = db.Exec("SELECT extract(epoch FROM transaction_timestamp())::float8").Double(0, 0);
  std::vector<std::pair<std::string, std::string>> expired;  // (id, worker)
  {
    const QueryResult rows = db.Exec(
        "SELECT id, worker FROM jobs WHERE state = 'running' AND lease_expires_at < $1::float8 "
        "FOR UPDATE",
        Params().Double(now));
    for (int row = 0; row < rows.Rows(); ++row) expired.emplace_back(rows.Text(row, 0), rows.Text(row, 1));
  }
  if (expired.empty()) {
    transaction.Commit();
    return 0;
  }
  // Cancel requested -> cancelled; attempts used up -> failed; otherwise -> queued. Each UPDATE
  // returns (id, what happened) for the job's log.
  std::vector<std::pair<std::string, std::string>> outcomes;
  bool requeued = false;
  for (const char* sql : {
           "UPDATE jobs SET state = 'cancelled', finished_at = $1::float8, lease_expires_at = 0, "
           "error = 'cancelled on request' "
           "WHERE state = 'running' AND lease_expires_at < $1::float8 AND cancel_requested "
           "RETURNING id, 'cancelled as requested'",
           "UPDATE jobs SET state = 'failed', finished_at = $1::float8, lease_expires_at = 0, "
           "error = 'lease expired after ' || attempts || "
           "CASE WHEN attempts = 1 THEN ' attempt' ELSE ' attempts' END || ' (worker died?)' "
           "WHERE state = 'running' AND lease_expires_at < $1::float8 AND attempts >= max_attempts "
           "RETURNING id, 'failed: ' || error",
           "UPDATE jobs SET state = 'queued', worker = '', started_at = 0, lease_expires_at = 0 "
           "WHERE state = 'running' AND lease_expires_at < $1::float8 "
           "RETURNING id, 'queued again after attempt ' || attempts || ' of ' || max_attempts",
       }) {
    const QueryResult rows = db.Exec(sql, Params().Double(now));
    for (int row = 0; row < rows.Rows(); ++row) outcomes.emplace_back(rows.Text(row, 0), rows.Text(row, 1));
    if (std::string_view(sql).find("SET state = 'queued'") != std::string_view::npos) {
      requeued = rows.Rows() > 0;
    }
  }
  for (const auto& [id, outcome] : outcomes) {
    std::string worker;
    for (const auto& [expired_id, expired_worker] : expired) {
      if (expired_id == id) worker = expired_worker;
    }
    db.Exec("INSERT INTO logs (job_id, at, text) VALUES ($1, $2::float8, $3)",
            Params().Text(id).Double(now).Text("[job store] lease of worker '" + worker +
                                               "' expired; " + outcome + "\n"));
  }
  if (requeued) postgres_detail::Notify(db);
  transaction.Commit();
  return static_cast<int>(outcomes.size());
}

std::optional<nlohmann::json> PostgresJobStore::Result(const std::string& id) {
  std::string body;
  {
    std::lock_guard lock(mutex_);
    const postgres_detail::QueryResult rows =
        Db().Exec("SELECT body FROM results WHERE job_id = $1::text", Params().Text(id));
    if (rows.Rows() == 0) return std::nullopt;
    body = rows.Text(0, 0);
  }
  return ParseStoredJson(body, "result of job " + id);
}

int PostgresJobStore::CountQueued() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(Db().Exec("SELECT COUNT(*) FROM jobs WHERE state = 'queued'").Int(0, 0));
}

bool PostgresJobStore::WaitForWork(double timeout_seconds) {
  std::unique_lock lock(listen_mutex_);
  try {
    if (!listener_ || !listener_->Ok()) {
      listener_.reset();
      listener_ = std::make_unique<Connection>(url_);
      const std::string channel =
          listener_->Exec(std::string("SELECT quote_ident(") + postgres_detail::kChannel + ")").Text(0, 0);
      listener_->Exec("LISTEN " + channel);
    }
    PGconn* conn = listener_->Raw();
    const auto drain = [&] {
      if (PQconsumeInput(conn) == 0) {
        throw StoreUnavailable("job store: listening: " + postgres_detail::Trimmed(PQerrorMessage(conn)));
      }
      bool any = false;
      while (PGnotify* notify = PQnotifies(conn)) {
        PQfreemem(notify);
        any = true;
      }
      return any;
    };
    if (drain()) return true;  // arrived since the last wait
    pollfd socket{PQsocket(conn), POLLIN, 0};
    const int ready = poll(&socket, 1, static_cast<int>(std::max(0.0, timeout_seconds) * 1000));
    return ready > 0 && drain();
  } catch (const std::exception&) {
    // Cannot listen now (server down?): fall back to polling; the next wait tries again.
    listener_.reset();
    lock.unlock();
    std::this_thread::sleep_for(std::chrono::duration<double>(timeout_seconds));
    return false;
  }
}

bool PostgresJobStore::Healthy(std::string* reason) {
  std::string why;
  try {
    std::lock_guard lock(mutex_);
    const QueryResult rows = Db().Exec(
        "SELECT current_setting('transaction_read_only'), "
        "(SELECT COUNT(*) FROM jobs WHERE state = 'queued')");
    if (rows.Text(0, 0) == "on") why = "job store: " + Redact(url_) + " is read-only (a standby?)";
  } catch (const std::exception& error) {
    why = error.what();
  }
  if (why.empty()) return true;
  if (reason != nullptr) *reason = why;
  return false;
}

}  // namespace rlc

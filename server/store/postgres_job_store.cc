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
#include <variant>

#include "server/store/sql_database.h"

namespace rlc {
namespace postgres_detail {
namespace {

using store_detail::SqlParams;
using store_detail::SqlResult;
using store_detail::SqlValue;
using store_detail::WriteTransaction;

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
    // 4: a succeeded solve's verdict (SQLite's version 5).
    R"sql(
ALTER TABLE jobs ADD COLUMN verdict TEXT NOT NULL DEFAULT '';
)sql",
};
constexpr int kSchemaVersion = static_cast<int>(std::size(kMigrations));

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

// The built-in types of statement parameters (pg_type.oid; stable across versions).
constexpr Oid kInt8Oid = 20;
constexpr Oid kTextOid = 25;
constexpr Oid kFloat8Oid = 701;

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

// A double as PostgreSQL reads it back exactly.
std::string RealText(double value) {
  if (std::isinf(value)) return value > 0 ? "Infinity" : "-Infinity";
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

// A result, cleared on destruction.
class QueryResult {
 public:
  explicit QueryResult(PGresult* result) : result_(result, &PQclear) {}

  int Rows() const { return PQntuples(result_.get()); }
  std::string Text(int row, int column) const {
    return std::string(PQgetvalue(result_.get(), row, column),
                       static_cast<std::size_t>(PQgetlength(result_.get(), row, column)));
  }
  bool Bool(int row, int column) const { return PQgetvalue(result_.get(), row, column)[0] == 't'; }
  // As text (NULL as NULL), for the typed accessors of SqlResult.
  SqlResult Values() const {
    std::vector<std::vector<SqlValue>> rows(static_cast<std::size_t>(Rows()));
    for (int row = 0; row < Rows(); ++row) {
      for (int column = 0; column < PQnfields(result_.get()); ++column) {
        if (PQgetisnull(result_.get(), row, column) == 1) {
          rows[row].emplace_back(std::monostate{});
        } else {
          rows[row].emplace_back(Text(row, column));
        }
      }
    }
    return SqlResult(std::move(rows), std::atoi(PQcmdTuples(result_.get())));
  }
  // Null when libpq ran out of memory or lost the connection.
  const PGresult* Raw() const { return result_.get(); }

 private:
  std::unique_ptr<PGresult, decltype(&PQclear)> result_;
};

}  // namespace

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

  // One statement with parameters (SqlParams' values, typed: no casts are needed in the SQL);
  // throws on anything but success.
  QueryResult Exec(std::string_view sql, const store_detail::SqlParams& params = {}) {
    std::vector<Oid> types;
    std::vector<std::optional<std::string>> texts;
    for (const store_detail::SqlValue& value : params.values()) {
      if (const auto* text = std::get_if<std::string>(&value)) {
        types.push_back(kTextOid);
        texts.emplace_back(ValidText(*text));
      } else if (const auto* integer = std::get_if<std::int64_t>(&value)) {
        types.push_back(kInt8Oid);
        texts.emplace_back(std::to_string(*integer));
      } else if (const auto* real = std::get_if<double>(&value)) {
        types.push_back(kFloat8Oid);
        texts.emplace_back(RealText(*real));
      } else {
        types.push_back(0);  // NULL: the type the statement gives the parameter
        texts.emplace_back(std::nullopt);
      }
    }
    std::vector<const char*> pointers;
    for (const auto& text : texts) pointers.push_back(text ? text->c_str() : nullptr);
    const std::string statement(sql);
    QueryResult result(PQexecParams(conn_, statement.c_str(), static_cast<int>(pointers.size()), types.data(),
                                    pointers.data(), nullptr, nullptr, /*resultFormat=*/0));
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

int ReadSchemaVersion(Connection& db) {
  if (db.Exec("SELECT to_regclass('rlc_schema') IS NULL").Bool(0, 0)) return 0;
  return std::atoi(db.Exec("SELECT COALESCE(MAX(version), 0) FROM rlc_schema").Text(0, 0).c_str());
}

}  // namespace

// The connection in PostgreSQL's dialect.
class PostgresDatabase : public store_detail::SqlDatabase {
 public:
  explicit PostgresDatabase(Connection& db) : db_(db) {}

  using SqlDatabase::Run;
  SqlResult Run(std::string_view sql, const SqlParams& params) override { return db_.Exec(sql, params).Values(); }

  void Begin() override { db_.Exec("BEGIN"); }
  void Commit() override { db_.Exec("COMMIT"); }
  // Also after a failed statement, which leaves the connection in an aborted transaction.
  void Rollback() noexcept override {
    if (db_.Ok()) PQclear(PQexec(db_.Raw(), "ROLLBACK"));
  }

  // The database server's clock: one clock for every host's leases.
  std::string Now(SqlParams&) override { return kNow; }
  double CurrentTime() override {
    return std::strtod(db_.Exec("SELECT extract(epoch FROM transaction_timestamp())::float8").Text(0, 0).c_str(), nullptr);
  }
  std::string_view InsertionOrder() const override { return "seq"; }
  // A job another worker is claiming right now is passed over, not waited for.
  std::string_view SkipLocked() const override { return " FOR UPDATE SKIP LOCKED"; }
  std::string_view ForUpdate() const override { return " FOR UPDATE"; }
  // READ COMMITTED would let two submissions count the same queue: they take turns.
  void SerializeSubmissions() override { db_.Exec("SELECT pg_advisory_xact_lock(" + std::to_string(kSubmitLock) + ")"); }
  // One recovering process at a time, so that two never lock the same expired rows in different
  // orders.
  bool TakeRecoveryTurn() override {
    return db_.Exec("SELECT pg_try_advisory_xact_lock(" + std::to_string(kRecoverLock) + ")").Bool(0, 0);
  }
  // Delivered at commit; wakes the idle workers of this schema.
  void AnnounceQueued() override { db_.Exec(std::string("SELECT pg_notify(") + kChannel + ", '')"); }

 private:
  Connection& db_;
};

}  // namespace postgres_detail

using postgres_detail::Connection;
using store_detail::SqlResult;
using store_detail::WriteTransaction;

// -----------------------------------------------------------------------------------------------

PostgresJobStore::PostgresJobStore(const std::string& url)
    : url_(url), connection_(std::make_unique<Connection>(url)),
      db_(std::make_unique<postgres_detail::PostgresDatabase>(*connection_)) {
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

store_detail::SqlDatabase& PostgresJobStore::Db() {
  if (!connection_->Ok() && !connection_->Reset()) {
    throw StoreUnavailable("job store: lost the connection to " + Redact(url_) + ": " +
                           postgres_detail::Trimmed(PQerrorMessage(connection_->Raw())));
  }
  return *db_;
}

void PostgresJobStore::Migrate() {
  using postgres_detail::kSchemaVersion;
  Connection& db = *connection_;
  // Read first, so that a current database on a read-only standby opens (and reports itself
  // unhealthy) without writing.
  int version = postgres_detail::ReadSchemaVersion(db);
  const auto check_not_newer = [&] {
    if (version > kSchemaVersion) {
      throw StoreUnavailable("job store: " + Redact(url_) + " has schema version " + std::to_string(version) +
                             ", newer than this binary (" + std::to_string(kSchemaVersion) + ")");
    }
  };
  check_not_newer();
  if (version == kSchemaVersion) return;
  WriteTransaction transaction(*db_);
  db.Exec("SELECT pg_advisory_xact_lock(" + std::to_string(postgres_detail::kMigrateLock) + ")");
  db.Exec("CREATE TABLE IF NOT EXISTS rlc_schema (version INTEGER NOT NULL)");
  version = postgres_detail::ReadSchemaVersion(db);  // another process may have migrated meanwhile
  check_not_newer();
  if (version == kSchemaVersion) {
    transaction.Commit();
    return;
  }
  for (int next = version + 1; next <= kSchemaVersion; ++next) db.ExecScript(postgres_detail::kMigrations[next - 1]);
  db.Exec("DELETE FROM rlc_schema");
  db.Exec("INSERT INTO rlc_schema (version) VALUES (" + std::to_string(kSchemaVersion) + ")");
  transaction.Commit();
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
    const SqlResult rows = Db().Run(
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

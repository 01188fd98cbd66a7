#pragma once
// One database connection as the job state machine (sql_job_store.h) sees it: statements with
// numbered parameters ($1, $2, ...: both SQLite and PostgreSQL read them), typed values, and the
// few places where the dialects differ. SqliteDatabase and PostgresDatabase implement it; nothing
// else in the store knows which database it talks to.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace rlc::store_detail {

// NULL, an integer, a real or a text. SQLite reads values with their types; PostgreSQL as text,
// which the accessors convert.
using SqlValue = std::variant<std::monostate, std::int64_t, double, std::string>;

// A statement's parameters. Each adder stores a value and returns its placeholder, so that SQL
// reads in order: "WHERE id = " + params.Text(id).
class SqlParams {
 public:
  std::string Text(std::string_view value);
  std::string TextOrNull(std::string_view value);  // NULL for "" (UNIQUE allows many NULLs)
  std::string Real(double value);                  // NaN is stored as NULL and reads back as NaN
  std::string OptionalReal(std::optional<double> value);
  std::string Integer(std::int64_t value);
  std::string Null();

  const std::vector<SqlValue>& values() const { return values_; }

 private:
  std::string Add(SqlValue value);
  std::vector<SqlValue> values_;
};

// The rows a statement returned (SELECT, RETURNING) and how many rows it changed.
class SqlResult {
 public:
  SqlResult() = default;
  SqlResult(std::vector<std::vector<SqlValue>> rows, int affected) : rows_(std::move(rows)), affected_(affected) {}

  int Rows() const { return static_cast<int>(rows_.size()); }
  int Affected() const { return affected_; }
  bool IsNull(int row, int column) const;
  std::string Text(int row, int column) const;  // "" for NULL
  double Real(int row, int column) const;       // NaN for NULL
  std::optional<double> OptionalReal(int row, int column) const;
  std::int64_t Integer(int row, int column) const;  // 0 for NULL
  bool Bool(int row, int column) const;

 private:
  const SqlValue& At(int row, int column) const;
  std::vector<std::vector<SqlValue>> rows_;
  int affected_ = 0;
};

class SqlDatabase {
 public:
  virtual ~SqlDatabase() = default;

  // Runs one statement. Throws StoreUnavailable when the database cannot be used now, and
  // std::runtime_error on anything else.
  virtual SqlResult Run(std::string_view sql, const SqlParams& params) = 0;
  SqlResult Run(std::string_view sql) { return Run(sql, SqlParams()); }

  // A write transaction: SQLite takes the write lock at once (BEGIN IMMEDIATE), so that a
  // read-then-write never fails half-way; PostgreSQL begins one (READ COMMITTED).
  virtual void Begin() = 0;
  virtual void Commit() = 0;
  virtual void Rollback() noexcept = 0;

  // The dialects' differences, and nothing else:
  //
  // SQL for "now" in unix seconds: this process's clock as a parameter (SQLite: one host), or the
  // database server's (PostgreSQL: leases of every host judged by one clock).
  virtual std::string Now(SqlParams& params) = 0;
  // "Now" once, for statements that must agree on it (lease recovery).
  virtual double CurrentTime() = 0;
  // The column that orders rows of a table by insertion (claims are first in, first out).
  virtual std::string_view InsertionOrder() const = 0;
  // Appended to the claim's choice of a queued job: skip rows other workers are claiming now
  // (PostgreSQL; SQLite has one writer at a time anyway).
  virtual std::string_view SkipLocked() const { return ""; }
  // Appended to the select of expired leases: lock the rows until the recovery commits.
  virtual std::string_view ForUpdate() const { return ""; }
  // At the start of a submission's transaction: serialise submissions where the transaction does
  // not (PostgreSQL's READ COMMITTED lets two count the same queue).
  virtual void SerializeSubmissions() {}
  // At the start of lease recovery: false when another process is recovering right now.
  virtual bool TakeRecoveryTurn() { return true; }
  // A job became queued in the current transaction: wake idle workers once it commits.
  virtual void AnnounceQueued() {}
  // Before a job is stored or claimed: throws StoreUnavailable when the database keeps what room
  // is left for the jobs that run (SQLite near a full disk or its size limit).
  virtual void RequireRoomForNewJobs() {}
};

// Begin() now; Rollback() on destruction unless committed (also after a failed statement).
class WriteTransaction {
 public:
  explicit WriteTransaction(SqlDatabase& db) : db_(db) { db_.Begin(); }
  ~WriteTransaction() {
    if (!committed_) db_.Rollback();
  }
  WriteTransaction(const WriteTransaction&) = delete;
  WriteTransaction& operator=(const WriteTransaction&) = delete;

  void Commit() {
    db_.Commit();
    committed_ = true;
  }

 private:
  SqlDatabase& db_;
  bool committed_ = false;
};

}  // namespace rlc::store_detail

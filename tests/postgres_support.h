#pragma once
// A PostgreSQL schema of its own for one test, in the database named by RLC_TEST_POSTGRES_URL
// (scripts/test.sh starts a throwaway server and sets it), dropped with everything in it at the
// end. Stores opened on Url() create their tables in that schema (the URL sets search_path), so
// tests never see each other's jobs. Header-only, for the store and the service suites.

#include <libpq-fe.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlc::test_support {

// The server for PostgreSQL tests, or "" (the tests then skip).
inline std::string PostgresServerUrl() {
  const char* url = std::getenv("RLC_TEST_POSTGRES_URL");
  return url != nullptr ? std::string(url) : std::string();
}

inline constexpr const char* kNoPostgresMessage =
    "RLC_TEST_POSTGRES_URL is not set: no PostgreSQL server to test against "
    "(scripts/test.sh starts one with scripts/start-test-postgres.sh)";

class PostgresSchema {
 public:
  explicit PostgresSchema(const std::string& server_url) : server_url_(server_url) {
    std::random_device device;
    name_ = "rlc_test_" + std::to_string(getpid()) + "_" + std::to_string(device() % 1000000000u);
    conn_ = PQconnectdb(server_url.c_str());
    if (PQstatus(conn_) != CONNECTION_OK) {
      const std::string message = PQerrorMessage(conn_);
      PQfinish(conn_);
      throw std::runtime_error("cannot connect to " + server_url + ": " + message);
    }
    PQsetNoticeProcessor(conn_, [](void*, const char*) {}, nullptr);
    Exec("CREATE SCHEMA " + name_);
    Exec("SET search_path TO " + name_);
  }
  ~PostgresSchema() {
    Exec("DROP SCHEMA IF EXISTS " + name_ + " CASCADE");
    PQfinish(conn_);
  }
  PostgresSchema(const PostgresSchema&) = delete;
  PostgresSchema& operator=(const PostgresSchema&) = delete;

  const std::string& name() const { return name_; }
  // The server URL with the schema as search_path, plus further `-c name=value` settings.
  std::string Url(const std::vector<std::string>& settings = {}) const {
    std::string options = "-csearch_path%3D" + name_;
    for (const std::string& setting : settings) {
      std::string escaped;
      for (char c : setting) escaped += c == '=' ? std::string("%3D") : std::string(1, c);
      options += "%20-c" + escaped;
    }
    return server_url_ + (server_url_.find('?') == std::string::npos ? "?" : "&") + "options=" + options;
  }

  // Runs SQL in the schema; false (and *error set) when it failed.
  bool Exec(const std::string& sql, std::string* error = nullptr) {
    PGresult* result = PQexec(conn_, sql.c_str());
    const ExecStatusType status = PQresultStatus(result);
    const bool ok = status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK;
    if (!ok && error != nullptr) *error = PQresultErrorMessage(result);
    PQclear(result);
    return ok;
  }
  // Rows of text columns ("NULL" for NULL); throws when the query fails.
  std::vector<std::vector<std::string>> Query(const std::string& sql) {
    PGresult* result = PQexec(conn_, sql.c_str());
    if (PQresultStatus(result) != PGRES_TUPLES_OK) {
      const std::string message = PQresultErrorMessage(result);
      PQclear(result);
      throw std::runtime_error(sql + ": " + message);
    }
    std::vector<std::vector<std::string>> rows;
    for (int r = 0; r < PQntuples(result); ++r) {
      std::vector<std::string> row;
      for (int c = 0; c < PQnfields(result); ++c) {
        row.emplace_back(PQgetisnull(result, r, c) ? "NULL" : PQgetvalue(result, r, c));
      }
      rows.push_back(std::move(row));
    }
    PQclear(result);
    return rows;
  }
  // The first column of the first row as an integer (0 without rows).
  std::int64_t Int(const std::string& sql) {
    const auto rows = Query(sql);
    return rows.empty() || rows[0].empty() ? 0 : std::stoll(rows[0][0]);
  }

 private:
  std::string server_url_;
  std::string name_;
  PGconn* conn_ = nullptr;
};

}  // namespace rlc::test_support

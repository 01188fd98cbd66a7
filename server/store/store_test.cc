// Tests of the job stores: the JobStore contract on SQLite (real database files in a temporary
// directory) and on PostgreSQL (a schema of its own per test on a real server), then what only
// one of them has (files, migrations, read-only databases, connections, LISTEN/NOTIFY).

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "server/store/job_store.h"
#include "server/store/open_job_store.h"
#include "server/store/sqlite_job_store.h"
#if RLC_WITH_POSTGRESQL
#include "server/store/postgres_job_store.h"
#include "tests/postgres_support.h"
#endif

namespace rlc {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

double WallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void SleepSeconds(double seconds) {
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

// A raw connection for what the store does not expose: hand-made old files, integrity checks,
// row counts. Test-only; the store itself uses prepared statements.
class RawDb {
 public:
  explicit RawDb(const std::string& path) {
    if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK) {
      ADD_FAILURE() << "cannot open " << path << ": " << sqlite3_errmsg(db_);
    }
    sqlite3_busy_timeout(db_, 5000);
  }
  ~RawDb() { sqlite3_close(db_); }
  RawDb(const RawDb&) = delete;
  RawDb& operator=(const RawDb&) = delete;

  void Exec(const std::string& sql) {
    char* error = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
      ADD_FAILURE() << "SQL failed: " << (error ? error : "?") << "\n" << sql;
    }
    sqlite3_free(error);
  }
  // The first column of the first row, as text ("" if no row or NULL).
  std::string Text(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    std::string text;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      ADD_FAILURE() << "prepare failed: " << sqlite3_errmsg(db_) << "\n" << sql;
      return text;
    }
    if (sqlite3_step(stmt) == SQLITE_ROW && sqlite3_column_text(stmt, 0) != nullptr) {
      text = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    }
    sqlite3_finalize(stmt);
    return text;
  }
  // The first column of the first row, as an integer (0 if no row).
  std::int64_t Int(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    std::int64_t value = 0;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      ADD_FAILURE() << "prepare failed: " << sqlite3_errmsg(db_) << "\n" << sql;
      return value;
    }
    if (sqlite3_step(stmt) == SQLITE_ROW) value = sqlite3_column_int64(stmt, 0);
    sqlite3_finalize(stmt);
    return value;
  }

 private:
  sqlite3* db_ = nullptr;
};

std::string IntegrityCheck(const std::string& path) {
  RawDb db(path);
  return db.Text("PRAGMA integrity_check");
}

SubmitRequest SolveRequest(const std::string& model = "compass_gait", int n = 0) {
  SubmitRequest request;
  request.kind = JobKind::kSolve;
  request.model = model;
  request.request = {{"model", model}, {"n", n}, {"terrain", {{"samples", {0.0, 0.01, -0.01}}}}};
  request.request_hash = "hash-" + std::to_string(n);
  return request;
}

// The tests of what only SQLite has: its file, WAL, PRAGMA user_version, file permissions.
class SqliteStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "rlc_store_test_XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr) << "mkdtemp failed";
    dir_ = pattern;
    path_ = (dir_ / "jobs.db").string();
  }
  void TearDown() override {
    std::error_code ignored;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ignored);
    fs::remove_all(dir_, ignored);
  }

  static SubmitRequest Solve(const std::string& model = "compass_gait", int n = 0) {
    return SolveRequest(model, n);
  }

  fs::path dir_;
  std::string path_;
};

// The one suite of the JobStore contract, run on every implementation: on SQLite (a file in a
// temporary directory) and on PostgreSQL (a schema of its own in the server RLC_TEST_POSTGRES_URL
// names; skipped without one). Exec and Int reach the test's database past the store.
class StoreTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
#if RLC_WITH_POSTGRESQL
    if (GetParam() == "postgres") {
      const std::string server = test_support::PostgresServerUrl();
      if (server.empty()) GTEST_SKIP() << test_support::kNoPostgresMessage;
      schema_ = std::make_unique<test_support::PostgresSchema>(server);
      location_ = schema_->Url();
      return;
    }
#endif
    std::string pattern = (fs::temp_directory_path() / "rlc_store_test_XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr) << "mkdtemp failed";
    dir_ = pattern;
    location_ = (dir_ / "jobs.db").string();
  }
  void TearDown() override {
#if RLC_WITH_POSTGRESQL
    schema_.reset();
#endif
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }

  bool IsSqliteLocation() const { return !IsPostgresLocation(location_); }

  // A new connection to the test's database.
  std::unique_ptr<JobStore> Open() const { return OpenJobStore(location_); }

  void Exec(const std::string& sql) {
#if RLC_WITH_POSTGRESQL
    if (schema_) {
      std::string error;
      EXPECT_TRUE(schema_->Exec(sql, &error)) << sql << ": " << error;
      return;
    }
#endif
    RawDb(location_).Exec(sql);
  }
  std::int64_t Int(const std::string& sql) {
#if RLC_WITH_POSTGRESQL
    if (schema_) return schema_->Int(sql);
#endif
    return RawDb(location_).Int(sql);
  }

  // "ok" when the database's own check passes (SQLite) and the rows keep the store's invariants:
  // a running job names its worker, a queued one names none, only succeeded jobs have results.
  std::string IntegrityCheck() {
    if (IsSqliteLocation()) {
      const std::string sqlite = rlc::IntegrityCheck(location_);
      if (sqlite != "ok") return sqlite;
    }
    const std::int64_t broken = Int(
        "SELECT (SELECT COUNT(*) FROM jobs WHERE state = 'running' AND worker = '') + "
        "(SELECT COUNT(*) FROM jobs WHERE state = 'queued' AND (worker <> '' OR lease_expires_at <> 0)) + "
        "(SELECT COUNT(*) FROM results r JOIN jobs j ON j.id = r.job_id WHERE j.state <> 'succeeded')");
    return broken == 0 ? "ok" : std::to_string(broken) + " rows break the store's invariants";
  }

  // Every job of `submitted` appears exactly once in `claimed`, and the database agrees.
  void ExpectClaimedExactlyOnce(const std::set<std::string>& submitted,
                                const std::vector<std::pair<std::string, std::string>>& claimed) {
    std::map<std::string, int> times;
    for (const auto& [id, worker] : claimed) ++times[id];
    EXPECT_EQ(claimed.size(), submitted.size());
    for (const std::string& id : submitted) EXPECT_EQ(times[id], 1) << id;
    const auto store = Open();
    for (const auto& [id, worker] : claimed) {
      const auto job = store->Get(id);
      ASSERT_TRUE(job.has_value()) << id;
      EXPECT_EQ(job->state, JobState::kRunning);
      EXPECT_EQ(job->attempts, 1);
      EXPECT_EQ(job->worker, worker);
    }
    EXPECT_EQ(store->CountQueued(), 0);
    EXPECT_EQ(IntegrityCheck(), "ok");
  }

  static SubmitRequest Solve(const std::string& model = "compass_gait", int n = 0) {
    return SolveRequest(model, n);
  }

  fs::path dir_;
  std::string location_;
#if RLC_WITH_POSTGRESQL
  std::unique_ptr<test_support::PostgresSchema> schema_;
#endif
};

#if RLC_WITH_POSTGRESQL
#define RLC_STORES "sqlite", "postgres"
#else
#define RLC_STORES "sqlite"
#endif
INSTANTIATE_TEST_SUITE_P(Store, StoreTest, ::testing::Values(RLC_STORES),
                         [](const ::testing::TestParamInfo<std::string>& param) { return param.param; });

TEST(JobStoreStringsTest, RoundTrip) {
  for (JobState state : {JobState::kQueued, JobState::kRunning, JobState::kSucceeded,
                         JobState::kFailed, JobState::kCancelled}) {
    EXPECT_EQ(ParseJobState(ToString(state)), state);
  }
  for (JobKind kind : {JobKind::kSolve, JobKind::kSimulation}) {
    EXPECT_EQ(ParseJobKind(ToString(kind)), kind);
  }
  EXPECT_EQ(ToString(JobKind::kSimulation), "simulation");
  EXPECT_EQ(ToString(JobState::kCancelled), "cancelled");
  EXPECT_EQ(ParseJobState("Queued"), std::nullopt);
  EXPECT_EQ(ParseJobState(""), std::nullopt);
  EXPECT_EQ(ParseJobKind("solves"), std::nullopt);
  EXPECT_TRUE(IsFinal(JobState::kFailed));
  EXPECT_FALSE(IsFinal(JobState::kRunning));
}

TEST_F(SqliteStoreTest, NewFileHasCurrentSchemaAndWal) {
  { SqliteJobStore store(path_); }
  RawDb db(path_);
  EXPECT_EQ(db.Int("PRAGMA user_version"), SqliteJobStore::SchemaVersion());
  EXPECT_EQ(SqliteJobStore::SchemaVersion(), 5);
  EXPECT_EQ(db.Text("PRAGMA journal_mode"), "wal");
  // Reopening an up-to-date file changes nothing.
  { SqliteJobStore again(path_); }
  EXPECT_EQ(db.Int("PRAGMA user_version"), SqliteJobStore::SchemaVersion());
}

TEST_P(StoreTest, SubmitGetRoundTrip) {
  const auto store = Open();
  SubmitRequest request;
  request.kind = JobKind::kSimulation;
  request.model = "rimless_wheel";
  request.parent_id = "0123456789abcdef";
  request.request = {{"steps", 200}, {"seed", 7}, {"nested", {{"a", {1, 2.5, "x"}}, {"b", nullptr}}},
                     {"unicode", "\xc3\xa9t\xc3\xa9"}};
  request.idempotency_key = "key-1";
  request.request_hash = "abc";
  request.max_attempts = 5;
  const double before = WallNow();
  const SubmitResult submitted = store->Submit(request, 100);
  const double after = WallNow();
  EXPECT_TRUE(submitted.created);
  const JobRecord& job = submitted.job;
  ASSERT_EQ(job.id.size(), 16u);
  EXPECT_TRUE(std::all_of(job.id.begin(), job.id.end(), [](char c) {
    return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
  })) << job.id;
  EXPECT_EQ(job.kind, JobKind::kSimulation);
  EXPECT_EQ(job.state, JobState::kQueued);
  EXPECT_GE(job.created_at, before);
  EXPECT_LE(job.created_at, after);

  const auto got = store->Get(job.id);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->id, job.id);
  EXPECT_EQ(got->kind, JobKind::kSimulation);
  EXPECT_EQ(got->state, JobState::kQueued);
  EXPECT_EQ(got->model, "rimless_wheel");
  EXPECT_EQ(got->parent_id, "0123456789abcdef");
  EXPECT_EQ(got->request, request.request);
  EXPECT_EQ(got->attempts, 0);
  EXPECT_EQ(got->max_attempts, 5);
  EXPECT_EQ(got->worker, "");
  EXPECT_EQ(got->lease_expires_at, 0);
  EXPECT_EQ(got->created_at, job.created_at);
  EXPECT_EQ(got->started_at, 0);
  EXPECT_EQ(got->finished_at, 0);
  EXPECT_FALSE(got->cancel_requested);
  EXPECT_EQ(got->error, "");
  EXPECT_FALSE(got->objective_value.has_value());
  EXPECT_EQ(got->solver_status, "");
  EXPECT_FALSE(got->progress_iteration.has_value());
  EXPECT_FALSE(got->progress_objective.has_value());

  // Another job gets another id; unknown ids are not found; attempts are at least 1.
  SubmitRequest other = Solve();
  other.max_attempts = 0;
  const SubmitResult second = store->Submit(other, 100);
  EXPECT_NE(second.job.id, job.id);
  EXPECT_EQ(second.job.max_attempts, 1);
  EXPECT_EQ(second.job.parent_id, "");
  EXPECT_FALSE(store->Get("ffffffffffffffff").has_value());
  EXPECT_FALSE(store->Get("").has_value());
  EXPECT_EQ(store->CountQueued(), 2);
}

TEST_P(StoreTest, IdempotencyKeyReturnsTheSameJob) {
  const auto store = Open();
  SubmitRequest request = Solve("compass_gait", 1);
  request.idempotency_key = "client-42";
  const SubmitResult first = store->Submit(request, 10);
  ASSERT_TRUE(first.created);
  const SubmitResult again = store->Submit(request, 10);
  EXPECT_FALSE(again.created);
  EXPECT_EQ(again.job.id, first.job.id);
  EXPECT_EQ(again.job.request, request.request);
  EXPECT_EQ(store->CountQueued(), 1);

  // Idempotency also holds from another connection (another process would open its own).
  const auto other = Open();
  EXPECT_EQ(other->Submit(request, 10).job.id, first.job.id);
  // Requests without a key are never merged.
  EXPECT_TRUE(store->Submit(Solve("compass_gait", 1), 10).created);
  EXPECT_TRUE(store->Submit(Solve("compass_gait", 1), 10).created);
  EXPECT_EQ(store->CountQueued(), 3);
}

TEST_P(StoreTest, IdempotencyKeyWithAnotherBodyConflicts) {
  const auto store = Open();
  SubmitRequest request = Solve("compass_gait", 1);
  request.idempotency_key = "client-42";
  const std::string id = store->Submit(request, 10).job.id;

  SubmitRequest changed = Solve("compass_gait", 2);  // another body, another hash
  changed.idempotency_key = "client-42";
  EXPECT_THROW(store->Submit(changed, 10), StoreConflict);
  SubmitRequest other_kind = request;  // same hash, but for another route
  other_kind.kind = JobKind::kSimulation;
  EXPECT_THROW(store->Submit(other_kind, 10), StoreConflict);

  EXPECT_EQ(Int("SELECT COUNT(*) FROM jobs"), 1);
  const auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->request, request.request);
}

TEST_P(StoreTest, QueueLimitThrowsStoreFull) {
  const auto store = Open();
  SubmitRequest keyed = Solve("compass_gait", 0);
  keyed.idempotency_key = "k";
  store->Submit(keyed, 3);
  store->Submit(Solve("compass_gait", 1), 3);
  store->Submit(Solve("compass_gait", 2), 3);
  EXPECT_THROW(store->Submit(Solve("compass_gait", 3), 3), StoreFull);
  EXPECT_EQ(store->CountQueued(), 3);
  EXPECT_EQ(Int("SELECT COUNT(*) FROM jobs"), 3);
  // A retry of an accepted submission is answered even at the limit.
  EXPECT_FALSE(store->Submit(keyed, 3).created);
  // Running jobs do not count against the queue limit.
  ASSERT_TRUE(store->Claim("w", 60).has_value());
  EXPECT_EQ(store->CountQueued(), 2);
  EXPECT_TRUE(store->Submit(Solve("compass_gait", 3), 3).created);
  EXPECT_THROW(store->Submit(Solve("compass_gait", 4), 3), StoreFull);
  // max_queued <= 0: no limit.
  EXPECT_TRUE(store->Submit(Solve("compass_gait", 4), 0).created);
}

// One client's queued jobs are bounded by its own limit, in the same transaction as the global
// one; other clients and jobs without a client are not counted against it.
TEST_P(StoreTest, PerClientLimitThrowsStoreFullForThatClientOnly) {
  const auto store = Open();
  const auto from = [](const std::string& client, int n) {
    SubmitRequest request = SolveRequest("compass_gait", n);
    request.client = client;
    request.max_queued_per_client = 2;
    return request;
  };
  store->Submit(from("a", 0), 100);
  store->Submit(from("a", 1), 100);
  EXPECT_THROW(store->Submit(from("a", 2), 100), StoreFull);
  EXPECT_TRUE(store->Submit(from("b", 3), 100).created);
  EXPECT_TRUE(store->Submit(SolveRequest("compass_gait", 4), 100).created);  // no client
  EXPECT_EQ(Int("SELECT COUNT(*) FROM jobs WHERE client = 'a'"), 2);
  // Follow-ups (max_queued 0) are never refused; a claimed job frees its client's slot.
  EXPECT_TRUE(store->Submit(from("a", 5), 0).created);
  EXPECT_THROW(store->Submit(from("a", 6), 100), StoreFull);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(store->Claim("w", 60).has_value());
  EXPECT_TRUE(store->Submit(from("a", 6), 100).created);
  // A sweep counts all its points against its client.
  store->Submit(from("b", 9), 100);
  std::vector<std::optional<SubmitRequest>> solves = {from("b", 7), from("b", 8)};
  EXPECT_THROW(store->CreateSweep({{"sweep", 1}}, {json::object(), json::object()}, solves, 100), StoreFull);
  solves = {from("c", 7), from("c", 8)};
  EXPECT_EQ(store->CreateSweep({{"sweep", 2}}, {json::object(), json::object()}, solves, 100).points.size(), 2u);
}

TEST_P(StoreTest, ClaimTakesTheOldestQueuedJobOfAnyKind) {
  const auto store = Open();
  std::vector<std::string> ids;
  for (int i = 0; i < 6; ++i) {
    SubmitRequest request = Solve("compass_gait", i);
    if (i % 2 == 1) request.kind = JobKind::kSimulation;
    ids.push_back(store->Submit(request, 0).job.id);
  }
  ASSERT_TRUE(store->RequestCancel(ids[1]));  // skipped: no longer queued
  std::vector<std::string> order;
  const double before = WallNow();
  while (auto job = store->Claim("worker-a", 30)) {
    EXPECT_EQ(job->state, JobState::kRunning);
    EXPECT_EQ(job->attempts, 1);
    EXPECT_EQ(job->worker, "worker-a");
    EXPECT_GE(job->started_at, before);
    EXPECT_NEAR(job->lease_expires_at, job->started_at + 30, 1e-6);
    const auto stored = store->Get(job->id);
    ASSERT_TRUE(stored.has_value());
    EXPECT_EQ(stored->state, JobState::kRunning);
    EXPECT_EQ(stored->lease_expires_at, job->lease_expires_at);
    order.push_back(job->id);
  }
  EXPECT_EQ(order, (std::vector<std::string>{ids[0], ids[2], ids[3], ids[4], ids[5]}));
  EXPECT_EQ(store->CountQueued(), 0);
  EXPECT_FALSE(store->Claim("worker-b", 30).has_value());
}

TEST_P(StoreTest, ClaimIsAtomicAcrossThreadsWithTheirOwnConnections) {
  std::set<std::string> submitted;
  {
    const auto store = Open();
    for (int i = 0; i < 40; ++i) submitted.insert(store->Submit(Solve("compass_gait", i), 0).job.id);
  }
  std::mutex mutex;
  std::vector<std::pair<std::string, std::string>> claimed;
  std::vector<std::string> errors;
  std::atomic<int> ready{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      try {
        const auto store = Open();  // its own connection
        const std::string worker = "thread-" + std::to_string(t);
        ++ready;
        while (ready.load() < 4) std::this_thread::yield();  // start together
        while (auto job = store->Claim(worker, 60)) {
          std::lock_guard lock(mutex);
          claimed.emplace_back(job->id, worker);
        }
      } catch (const std::exception& error) {
        std::lock_guard lock(mutex);
        errors.push_back(error.what());
        ++ready;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_TRUE(errors.empty()) << errors.front();
  ExpectClaimedExactlyOnce(submitted, claimed);
}

TEST_P(StoreTest, ClaimIsAtomicAcrossThreadsSharingOneStore) {
  const auto store = Open();
  std::set<std::string> submitted;
  for (int i = 0; i < 40; ++i) submitted.insert(store->Submit(Solve("compass_gait", i), 0).job.id);
  std::mutex mutex;
  std::vector<std::pair<std::string, std::string>> claimed;
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      const std::string worker = "shared-" + std::to_string(t);
      try {
        while (auto job = store->Claim(worker, 60)) {
          store->AppendProgress(job->id, worker, {1, 2.0, 3.0, 4.0});
          std::lock_guard lock(mutex);
          claimed.emplace_back(job->id, worker);
        }
      } catch (const std::exception&) {
        ++failures;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  ExpectClaimedExactlyOnce(submitted, claimed);
}

TEST_P(StoreTest, ClaimIsAtomicAcrossProcesses) {
  std::set<std::string> submitted;
  {
    const auto store = Open();  // closed before fork(): no connection crosses into a child
    for (int i = 0; i < 40; ++i) submitted.insert(store->Submit(Solve("compass_gait", i), 0).job.id);
  }
  int results[2];
  int go[2];
  ASSERT_EQ(pipe(results), 0);
  ASSERT_EQ(pipe(go), 0);
  std::vector<pid_t> children;
  for (int c = 0; c < 3; ++c) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0) << "fork failed";
    if (pid == 0) {
      close(results[0]);
      close(go[1]);
      int code = 0;
      try {
        const auto store = Open();
        const std::string worker = "process-" + std::to_string(getpid());
        char byte = 0;
        if (read(go[0], &byte, 1) < 0) code = 4;  // EOF once the parent closes: all start
        while (auto job = store->Claim(worker, 60)) {
          const std::string line = job->id + " " + worker + "\n";  // < PIPE_BUF: atomic
          if (write(results[1], line.data(), line.size()) != static_cast<ssize_t>(line.size())) {
            code = 5;
          }
        }
      } catch (...) {
        code = 3;
      }
      _exit(code);
    }
    children.push_back(pid);
  }
  close(results[1]);
  close(go[1]);  // go
  std::string output;
  char buffer[4096];
  for (ssize_t n; (n = read(results[0], buffer, sizeof buffer)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    output.append(buffer, static_cast<std::size_t>(n));
  }
  close(results[0]);
  close(go[0]);
  for (pid_t pid : children) {
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
  }
  std::vector<std::pair<std::string, std::string>> claimed;
  std::istringstream lines(output);
  for (std::string id, worker; lines >> id >> worker;) claimed.emplace_back(id, worker);
  ExpectClaimedExactlyOnce(submitted, claimed);
}

TEST_P(StoreTest, ExpiredLeaseRequeuesThenFailsAfterMaxAttempts) {
  const auto store = Open();
  SubmitRequest request = Solve();
  request.max_attempts = 2;
  const std::string id = store->Submit(request, 0).job.id;

  auto first = store->Claim("worker-1", 0.1);
  ASSERT_TRUE(first.has_value());
  const int early = store->RecoverExpiredLeases();
  if (WallNow() < first->lease_expires_at) {
    EXPECT_EQ(early, 0);  // not yet expired (checked only if this machine did not stall)
  }
  SleepSeconds(0.25);
  EXPECT_EQ(early + store->RecoverExpiredLeases(), 1);
  auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kQueued);
  EXPECT_EQ(job->attempts, 1);
  EXPECT_EQ(job->worker, "");
  EXPECT_EQ(store->RecoverExpiredLeases(), 0);

  auto second = store->Claim("worker-2", 0.1);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->id, id);
  EXPECT_EQ(second->attempts, 2);
  SleepSeconds(0.25);
  EXPECT_EQ(store->RecoverExpiredLeases(), 1);
  job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kFailed);
  EXPECT_EQ(job->error, "lease expired after 2 attempts (worker died?)");
  EXPECT_GT(job->finished_at, 0);
  EXPECT_FALSE(store->Claim("worker-3", 0.1).has_value());
  EXPECT_EQ(store->RecoverExpiredLeases(), 0);
  const std::string log = store->Log(id);
  EXPECT_NE(log.find("worker-1"), std::string::npos) << log;
  EXPECT_NE(log.find("worker-2"), std::string::npos) << log;
}

TEST_P(StoreTest, ExtendedLeaseDoesNotExpire) {
  const auto store = Open();
  const std::string id = store->Submit(Solve(), 0).job.id;
  ASSERT_TRUE(store->Claim("w", 0.1).has_value());
  EXPECT_TRUE(store->ExtendLease(id, "w", 60));
  EXPECT_FALSE(store->ExtendLease(id, "someone-else", 60));
  EXPECT_FALSE(store->ExtendLease("ffffffffffffffff", "w", 60));
  SleepSeconds(0.2);
  EXPECT_EQ(store->RecoverExpiredLeases(), 0);
  const auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kRunning);
  EXPECT_GT(job->lease_expires_at, WallNow() + 50);
}

TEST_P(StoreTest, OldWorkerIsRefusedAfterItsLeaseWasTaken) {
  const auto store = Open();
  const std::string id = store->Submit(Solve(), 0).job.id;
  ASSERT_TRUE(store->Claim("old", 0.05).has_value());
  ASSERT_TRUE(store->AppendProgress(id, "old", {1, 10.0, 0.5, 0.01}));
  SleepSeconds(0.15);
  ASSERT_EQ(store->RecoverExpiredLeases(), 1);
  const auto reclaimed = store->Claim("new", 60);
  ASSERT_TRUE(reclaimed.has_value());
  ASSERT_EQ(reclaimed->id, id);
  EXPECT_EQ(reclaimed->attempts, 2);
  EXPECT_FALSE(reclaimed->progress_iteration.has_value());  // a new attempt starts clean
  EXPECT_TRUE(store->Progress(id).empty());

  EXPECT_FALSE(store->Complete(id, "old", json{{"stale", true}}, 1.0, "Solve_Succeeded", nullptr));
  EXPECT_FALSE(store->AppendProgress(id, "old", {2, 9.0, 0.1, 0.02}));
  EXPECT_FALSE(store->ExtendLease(id, "old", 600));
  EXPECT_FALSE(store->Fail(id, "old", "stale failure"));
  EXPECT_FALSE(store->MarkCancelled(id, "old"));
  EXPECT_FALSE(store->Release(id, "old"));

  auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kRunning);
  EXPECT_EQ(job->worker, "new");
  EXPECT_EQ(job->attempts, 2);
  EXPECT_EQ(job->lease_expires_at, reclaimed->lease_expires_at);
  EXPECT_EQ(job->error, "");
  EXPECT_EQ(job->solver_status, "");
  EXPECT_FALSE(job->objective_value.has_value());
  EXPECT_FALSE(job->progress_iteration.has_value());
  EXPECT_TRUE(store->Progress(id).empty());
  EXPECT_FALSE(store->Result(id).has_value());

  // The new holder is unaffected.
  EXPECT_TRUE(store->AppendProgress(id, "new", {1, 8.0, 0.0, 0.5}));
  EXPECT_TRUE(store->Complete(id, "new", json{{"fresh", true}}, 8.0, "Solve_Succeeded", nullptr));
  EXPECT_EQ(store->Result(id), (json{{"fresh", true}}));
  EXPECT_EQ(store->Progress(id).size(), 1u);
}

TEST_P(StoreTest, CancelQueuedJobAtOnce) {
  const auto store = Open();
  const std::string id = store->Submit(Solve(), 0).job.id;
  EXPECT_TRUE(store->RequestCancel(id));
  const auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kCancelled);
  EXPECT_NE(job->error, "");
  EXPECT_GT(job->finished_at, 0);
  EXPECT_EQ(store->CountQueued(), 0);
  EXPECT_FALSE(store->Claim("w", 60).has_value());
  EXPECT_FALSE(store->RequestCancel(id));  // already final
  EXPECT_FALSE(store->RequestCancel("ffffffffffffffff"));
}

TEST_P(StoreTest, CancelRunningJobThroughTheWorker) {
  const auto store = Open();
  const std::string id = store->Submit(Solve(), 0).job.id;
  ASSERT_TRUE(store->Claim("w", 60).has_value());
  EXPECT_TRUE(store->RequestCancel(id));
  auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kRunning);  // the worker sees the flag and stops
  EXPECT_TRUE(job->cancel_requested);
  EXPECT_TRUE(store->RequestCancel(id));  // asking twice is harmless
  EXPECT_FALSE(store->MarkCancelled(id, "not-the-holder"));
  EXPECT_TRUE(store->MarkCancelled(id, "w"));
  job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kCancelled);
  EXPECT_NE(job->error, "");
  EXPECT_GT(job->finished_at, 0);
  EXPECT_FALSE(store->RequestCancel(id));
  EXPECT_FALSE(store->MarkCancelled(id, "w"));
  EXPECT_FALSE(store->Complete(id, "w", json::object(), std::nullopt, "", nullptr));
}

TEST_P(StoreTest, ReleasePutsTheJobBackUnlessCancelWasRequested) {
  const auto store = Open();
  const std::string id = store->Submit(Solve(), 0).job.id;
  ASSERT_TRUE(store->Claim("w", 60).has_value());
  EXPECT_FALSE(store->Release(id, "other"));
  EXPECT_TRUE(store->Release(id, "w"));
  auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kQueued);
  EXPECT_EQ(job->attempts, 0);  // the attempt was given back
  EXPECT_EQ(job->worker, "");
  EXPECT_EQ(store->CountQueued(), 1);
  EXPECT_FALSE(store->Release(id, "w"));  // no longer held

  const auto again = store->Claim("w2", 60);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->attempts, 1);
  ASSERT_TRUE(store->RequestCancel(id));
  EXPECT_TRUE(store->Release(id, "w2"));
  job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kCancelled);
  EXPECT_EQ(store->CountQueued(), 0);
}

TEST_P(StoreTest, ExpiredLeaseOfCancelledJobCancels) {
  const auto store = Open();
  const std::string id = store->Submit(Solve(), 0).job.id;
  ASSERT_TRUE(store->Claim("w", 0.05).has_value());
  ASSERT_TRUE(store->RequestCancel(id));
  SleepSeconds(0.15);
  EXPECT_EQ(store->RecoverExpiredLeases(), 1);
  const auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kCancelled);
  EXPECT_EQ(store->CountQueued(), 0);
}

TEST_P(StoreTest, DeleteRules) {
  const auto store = Open();
  const auto count_rows = [&](const std::string& id) {
    return Int("SELECT (SELECT COUNT(*) FROM jobs WHERE id = '" + id + "') + "
                  "(SELECT COUNT(*) FROM progress WHERE job_id = '" + id + "') + "
                  "(SELECT COUNT(*) FROM logs WHERE job_id = '" + id + "') + "
                  "(SELECT COUNT(*) FROM results WHERE job_id = '" + id + "')");
  };

  const std::string queued = store->Submit(Solve("m", 0), 0).job.id;
  store->AppendLog(queued, "waiting\n");
  EXPECT_TRUE(store->Delete(queued));
  EXPECT_FALSE(store->Get(queued).has_value());
  EXPECT_EQ(count_rows(queued), 0);
  EXPECT_FALSE(store->Delete(queued));
  EXPECT_FALSE(store->Delete("ffffffffffffffff"));

  const std::string done = store->Submit(Solve("m", 1), 0).job.id;
  const std::string keep = store->Submit(Solve("m", 2), 0).job.id;
  ASSERT_EQ(store->Claim("w", 60)->id, done);
  ASSERT_EQ(store->Claim("w", 60)->id, keep);
  ASSERT_TRUE(store->AppendProgress(done, "w", {1, 1.0, 0.1, 0.1}));
  ASSERT_TRUE(store->AppendProgress(keep, "w", {1, 1.0, 0.1, 0.1}));
  store->AppendLog(done, "solving\n");
  store->AppendLog(keep, "solving too\n");
  EXPECT_FALSE(store->Delete(done));  // running
  ASSERT_TRUE(store->Complete(done, "w", json{{"x", 1}}, 1.0, "Solve_Succeeded", nullptr));
  EXPECT_GT(count_rows(done), 3);
  EXPECT_TRUE(store->Delete(done));
  EXPECT_EQ(count_rows(done), 0);
  EXPECT_FALSE(store->Result(done).has_value());
  EXPECT_TRUE(store->Progress(done).empty());
  EXPECT_EQ(store->Log(done), "");
  // The other job's rows are untouched.
  EXPECT_EQ(store->Log(keep), "solving too\n");
  EXPECT_EQ(store->Progress(keep).size(), 1u);

  ASSERT_TRUE(store->Fail(keep, "w", "diverged"));
  EXPECT_TRUE(store->Delete(keep));
  const std::string cancelled = store->Submit(Solve("m", 3), 0).job.id;
  ASSERT_TRUE(store->RequestCancel(cancelled));
  EXPECT_TRUE(store->Delete(cancelled));
  EXPECT_EQ(Int("SELECT COUNT(*) FROM jobs"), 0);
  EXPECT_EQ(Int("SELECT COUNT(*) FROM progress"), 0);
  EXPECT_EQ(Int("SELECT COUNT(*) FROM logs"), 0);
}

TEST_P(StoreTest, ListPagesWithFiltersWhileJobsAreInserted) {
  const auto store = Open();
  std::vector<std::string> all;
  const auto submit = [&](JobKind kind, const std::string& model) {
    SubmitRequest request = Solve(model, static_cast<int>(all.size()));
    request.kind = kind;
    all.push_back(store->Submit(request, 0).job.id);
  };
  for (int i = 0; i < 30; ++i) {
    submit(i % 2 == 1 ? JobKind::kSimulation : JobKind::kSolve,
           i % 3 == 0 ? "rimless_wheel" : "compass_gait");
  }
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(store->Claim("w", 60).has_value());  // the oldest 6
  ASSERT_TRUE(store->RequestCancel(all[10]));
  ASSERT_TRUE(store->RequestCancel(all[11]));

  std::vector<ListFilter> filters(6);
  filters[1].state = JobState::kQueued;
  filters[2].model = "rimless_wheel";
  filters[3].kind = JobKind::kSimulation;
  filters[4].state = JobState::kQueued;
  filters[4].model = "compass_gait";
  filters[4].kind = JobKind::kSolve;
  filters[5].state = JobState::kCancelled;
  for (std::size_t f = 0; f < filters.size(); ++f) {
    ListFilter filter = filters[f];
    SCOPED_TRACE("filter " + std::to_string(f));
    const auto matches = [&](const JobRecord& job) {
      return (!filter.state || job.state == *filter.state) &&
             (filter.model.empty() || job.model == filter.model) &&
             (!filter.kind || job.kind == *filter.kind);
    };
    // What existed before the first page, newest first.
    std::vector<JobRecord> expected;
    for (const std::string& id : all) {
      auto job = store->Get(id);
      ASSERT_TRUE(job.has_value());
      if (matches(*job)) expected.push_back(*job);
    }
    std::sort(expected.begin(), expected.end(), [](const JobRecord& a, const JobRecord& b) {
      return a.created_at != b.created_at ? a.created_at > b.created_at : a.id > b.id;
    });
    ASSERT_FALSE(expected.empty());

    filter.limit = 4;
    std::vector<std::string> listed;
    int pages = 0;
    do {
      const ListPage page = store->List(filter);
      ++pages;
      ASSERT_LE(page.jobs.size(), 4u);
      for (const JobRecord& job : page.jobs) {
        EXPECT_TRUE(matches(job)) << job.id;
        listed.push_back(job.id);
      }
      filter.cursor = page.next_cursor;
      if (!filter.cursor.empty()) {
        EXPECT_EQ(page.jobs.size(), 4u);
        // A newer matching job arrives between pages; it must not shift later pages.
        submit(filter.kind.value_or(JobKind::kSolve),
               filter.model.empty() ? "compass_gait" : filter.model);
      }
      ASSERT_LT(pages, 100);
    } while (!filter.cursor.empty());
    std::vector<std::string> expected_ids;
    for (const JobRecord& job : expected) expected_ids.push_back(job.id);
    EXPECT_EQ(listed, expected_ids);  // no duplicates, no gaps, newest first
    EXPECT_EQ(pages, static_cast<int>((expected.size() + 3) / 4));
  }

  // A first page sees the newest jobs; defaults apply.
  const ListPage first = store->List({});
  EXPECT_EQ(first.jobs.size(), std::min<std::size_t>(50, all.size()));
  EXPECT_EQ(first.jobs.front().id, all.back());
}

TEST_P(StoreTest, ListPagesThroughJobsWithEqualTimestamps) {
  const auto store = Open();
  std::set<std::string> ids;
  for (int i = 0; i < 9; ++i) ids.insert(store->Submit(Solve("m", i), 0).job.id);
  {
    // as if all were inserted within the clock's resolution
    Exec("UPDATE jobs SET created_at = 1700000000.25");
  }
  const std::string newest = store->Submit(Solve("m", 9), 0).job.id;
  ListFilter filter;
  filter.limit = 2;
  std::vector<std::string> listed;
  do {
    const ListPage page = store->List(filter);
    for (const JobRecord& job : page.jobs) listed.push_back(job.id);
    filter.cursor = page.next_cursor;
    ASSERT_LT(listed.size(), 100u);
  } while (!filter.cursor.empty());
  ASSERT_EQ(listed.size(), 10u);
  EXPECT_EQ(listed.front(), newest);
  const std::vector<std::string> tied(listed.begin() + 1, listed.end());
  EXPECT_TRUE(std::is_sorted(tied.rbegin(), tied.rend())) << "ties are broken by id, descending";
  EXPECT_EQ(std::set<std::string>(tied.begin(), tied.end()), ids);
}

TEST_P(StoreTest, ListRejectsMalformedCursors) {
  const auto store = Open();
  for (int i = 0; i < 3; ++i) store->Submit(Solve("m", i), 0);
  ListFilter filter;
  filter.limit = 1;
  const ListPage page = store->List(filter);
  ASSERT_FALSE(page.next_cursor.empty());
  for (const std::string& bad : {std::string("x"), std::string("zzzzzzzzzzzzzzzzabc"),
                                 page.next_cursor.substr(0, 16),
                                 page.next_cursor + "'; DROP TABLE jobs; --"}) {
    filter.cursor = bad;
    EXPECT_THROW(store->List(filter), std::invalid_argument) << bad;
  }
  filter.cursor = page.next_cursor;
  filter.limit = 0;  // clamped to 1
  EXPECT_EQ(store->List(filter).jobs.size(), 1u);
}

TEST_P(StoreTest, ProgressAndLogs) {
  const auto store = Open();
  const std::string id = store->Submit(Solve(), 0).job.id;
  store->AppendLog(id, "queued\n");
  ASSERT_TRUE(store->Claim("w", 60).has_value());
  std::vector<ProgressPoint> points;
  for (int i = 0; i < 5; ++i) {
    points.push_back({i, 10.0 / (i + 1), std::pow(10.0, -i), 0.1 * i});
    ASSERT_TRUE(store->AppendProgress(id, "w", points.back()));
    store->AppendLog(id, "iteration " + std::to_string(i) + "\n");
  }
  const std::vector<ProgressPoint> stored = store->Progress(id);
  ASSERT_EQ(stored.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(stored[i].iteration, points[i].iteration);
    EXPECT_EQ(stored[i].objective, points[i].objective);
    EXPECT_EQ(stored[i].violation, points[i].violation);
    EXPECT_EQ(stored[i].elapsed_seconds, points[i].elapsed_seconds);
  }
  const auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->progress_iteration, 4);
  EXPECT_EQ(job->progress_objective, points.back().objective);
  EXPECT_EQ(job->progress_violation, points.back().violation);
  EXPECT_EQ(job->progress_elapsed, points.back().elapsed_seconds);
  EXPECT_EQ(store->Log(id),
            "queued\niteration 0\niteration 1\niteration 2\niteration 3\niteration 4\n");

  // A non-finite value (Ipopt can report one) comes back as NaN, not as a crash or a zero.
  ASSERT_TRUE(store->AppendProgress(id, "w", {5, std::nan(""), 1.0, 0.6}));
  EXPECT_TRUE(std::isnan(store->Progress(id).back().objective));

  EXPECT_FALSE(store->AppendProgress("ffffffffffffffff", "w", {1, 1, 1, 1}));
  store->AppendLog("ffffffffffffffff", "ignored");  // no throw
  EXPECT_EQ(store->Log("ffffffffffffffff"), "");
  EXPECT_TRUE(store->Progress("ffffffffffffffff").empty());
  const std::string other = store->Submit(Solve(), 0).job.id;
  EXPECT_EQ(store->Log(other), "");
  EXPECT_TRUE(store->Progress(other).empty());
}

TEST_P(StoreTest, ResultIsStoredAndReadBackWhole) {
  const auto store = Open();
  const std::string id = store->Submit(Solve(), 0).job.id;
  json result = {
      {"model", {{"name", "compass_gait"}, {"parameters", {{"m", 5.0}, {"mh", 10.0}}}}},
      {"status", "Solve_Succeeded"},
      {"text", "\xce\xb8 and \"quotes\" \\ and\nnewlines"},
      {"extremes",
       {0.1, 1e-300, 1.7976931348623157e308, -0.0, std::numeric_limits<std::int64_t>::min(),
        std::numeric_limits<std::uint64_t>::max()}},
      {"empty", json::object()},
  };
  json knots = json::array();
  for (int k = 0; k < 2000; ++k) {
    json state = json::array();
    for (int j = 0; j < 8; ++j) state.push_back(std::sin(0.001 * k * (j + 1)) / 3.0);
    knots.push_back(state);
  }
  result["states"] = knots;
  EXPECT_FALSE(store->Result(id).has_value());
  ASSERT_TRUE(store->Claim("w", 60).has_value());
  EXPECT_FALSE(store->Result(id).has_value());
  const json verdict = {{"status", "unverified"}, {"failed_checks", {"closure"}}, {"explanation", "the solve is unverified"}};
  ASSERT_TRUE(store->Complete(id, "w", result, 12.5, "Solve_Succeeded", verdict));
  const auto stored = store->Result(id);
  ASSERT_TRUE(stored.has_value());
  EXPECT_EQ(*stored, result);
  EXPECT_EQ(stored->dump(), result.dump());
  const auto job = store->Get(id);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->state, JobState::kSucceeded);
  EXPECT_EQ(job->objective_value, 12.5);
  EXPECT_EQ(job->solver_status, "Solve_Succeeded");
  EXPECT_EQ(job->verdict, verdict);
  EXPECT_EQ(store->List({}).jobs.front().verdict, verdict);
  EXPECT_GE(job->finished_at, job->started_at);
  EXPECT_FALSE(store->Complete(id, "w", json{{"second", true}}, 1.0, "again", nullptr));
  EXPECT_EQ(*store->Result(id), result);
  EXPECT_FALSE(store->Fail(id, "w", "too late"));
  EXPECT_EQ(store->Get(id)->state, JobState::kSucceeded);

  // A failed job has no result and keeps its reason; no objective is stored as none.
  const std::string failed = store->Submit(Solve(), 0).job.id;
  ASSERT_TRUE(store->Claim("w", 60).has_value());
  ASSERT_TRUE(store->Fail(failed, "w", "Ipopt: Infeasible_Problem_Detected"));
  EXPECT_EQ(store->Get(failed)->error, "Ipopt: Infeasible_Problem_Detected");
  EXPECT_EQ(store->Get(failed)->state, JobState::kFailed);
  EXPECT_FALSE(store->Result(failed).has_value());
}

TEST_P(StoreTest, SweepStoresItsPointsAsSolvesAllOrNothing) {
  const auto store = Open();
  const json request = {{"base", {{"n", 0}}}, {"grid", json::array()}};
  std::vector<json> overrides;
  std::vector<std::optional<SubmitRequest>> solves;
  for (int i = 0; i < 3; ++i) {
    overrides.push_back({{"/terrain/distribution/high", 4 + 2 * i}});
    solves.push_back(Solve("compass_gait", i));
  }
  overrides.push_back({{"/terrain/distribution/high", 10}});
  solves.emplace_back();  // point 3 waits for a neighbour: no job yet, but it counts
  store->Submit(Solve("other", 9), 0);
  // One job already queued: four more points do not fit a limit of 4, and nothing is stored.
  EXPECT_THROW(store->CreateSweep(request, overrides, solves, 4), StoreFull);
  EXPECT_EQ(Int("SELECT COUNT(*) FROM sweeps"), 0);
  EXPECT_EQ(Int("SELECT COUNT(*) FROM jobs"), 1);
  EXPECT_THROW(store->CreateSweep(request, {overrides[0]}, solves, 0), std::invalid_argument);

  const SweepRecord sweep = store->CreateSweep(request, overrides, solves, 5);
  ASSERT_EQ(sweep.points.size(), 4u);
  EXPECT_EQ(store->CountQueued(), 4);
  const auto got = store->GetSweep(sweep.id);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->request, request);
  EXPECT_EQ(got->created_at, sweep.created_at);
  ASSERT_EQ(got->points.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const SweepPoint& point = got->points[static_cast<std::size_t>(i)];
    EXPECT_EQ(point.index, i);
    EXPECT_EQ(point.overrides, overrides[static_cast<std::size_t>(i)]);
    EXPECT_EQ(point.simulation_id, "");
    const auto job = store->Get(point.solve_id);
    ASSERT_TRUE(job.has_value());
    EXPECT_EQ(job->parent_id, sweep.id);
    EXPECT_EQ(job->kind, JobKind::kSolve);
    EXPECT_EQ(job->request, solves[static_cast<std::size_t>(i)]->request);
  }
  EXPECT_EQ(got->points[3].solve_id, "");
  EXPECT_EQ(got->points[3].overrides, overrides[3]);
  // A waiting point's solve is recorded once; a point that has one keeps it.
  EXPECT_TRUE(store->SetSweepSolve(sweep.id, 3, "00000000000000aa"));
  EXPECT_FALSE(store->SetSweepSolve(sweep.id, 3, "00000000000000bb"));
  EXPECT_FALSE(store->SetSweepSolve(sweep.id, 0, "00000000000000bb"));
  EXPECT_FALSE(store->SetSweepSolve(sweep.id, 7, "00000000000000bb"));
  EXPECT_EQ(store->GetSweep(sweep.id)->points[3].solve_id, "00000000000000aa");
  EXPECT_EQ(store->GetSweep(sweep.id)->points[0].solve_id, sweep.points[0].solve_id);
  // A simulation is recorded once per point.
  EXPECT_TRUE(store->SetSweepSimulation(sweep.id, 1, "00000000000000ff"));
  EXPECT_FALSE(store->SetSweepSimulation(sweep.id, 1, "00000000000000ee"));
  EXPECT_FALSE(store->SetSweepSimulation(sweep.id, 7, "00000000000000ee"));
  EXPECT_FALSE(store->SetSweepSimulation("ffffffffffffffff", 0, "00000000000000ee"));
  EXPECT_EQ(store->GetSweep(sweep.id)->points[1].simulation_id, "00000000000000ff");
  EXPECT_FALSE(store->GetSweep("ffffffffffffffff").has_value());
  EXPECT_EQ(IntegrityCheck(), "ok");
}

// The schema exactly as the first released binary created it (version 1).
constexpr const char* kVersion1Schema = R"sql(
PRAGMA journal_mode = WAL;
CREATE TABLE jobs (
  id TEXT PRIMARY KEY NOT NULL,
  kind TEXT NOT NULL CHECK (kind IN ('solve', 'simulation')),
  state TEXT NOT NULL CHECK (state IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
  model TEXT NOT NULL,
  parent_id TEXT NOT NULL DEFAULT '',
  request TEXT NOT NULL,
  idempotency_key TEXT UNIQUE,
  request_hash TEXT NOT NULL DEFAULT '',
  attempts INTEGER NOT NULL DEFAULT 0,
  max_attempts INTEGER NOT NULL DEFAULT 3,
  worker TEXT NOT NULL DEFAULT '',
  lease_expires_at REAL NOT NULL DEFAULT 0,
  created_at REAL NOT NULL,
  started_at REAL NOT NULL DEFAULT 0,
  finished_at REAL NOT NULL DEFAULT 0,
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  error TEXT NOT NULL DEFAULT '',
  objective_value REAL
);
CREATE INDEX jobs_state_created ON jobs (state, created_at);
CREATE INDEX jobs_model ON jobs (model);
CREATE TABLE progress (
  seq INTEGER PRIMARY KEY,
  job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  iteration INTEGER NOT NULL, objective REAL, violation REAL, elapsed REAL
);
CREATE INDEX progress_job ON progress (job_id, seq);
CREATE TABLE logs (
  seq INTEGER PRIMARY KEY,
  job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  at REAL NOT NULL, text TEXT NOT NULL
);
CREATE INDEX logs_job ON logs (job_id, seq);
CREATE TABLE results (
  job_id TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
  body TEXT NOT NULL
);
PRAGMA user_version = 1;
)sql";

TEST_F(SqliteStoreTest, MigratesAVersion1FileKeepingItsRows) {
  {
    RawDb db(path_);
    db.Exec(kVersion1Schema);
    db.Exec(R"sql(
INSERT INTO jobs (id, kind, state, model, request, idempotency_key, request_hash, attempts,
                  worker, created_at, started_at, finished_at, objective_value)
  VALUES ('00000000000000aa', 'solve', 'succeeded', 'compass_gait', '{"n":1}', 'old-key', 'h1',
          1, 'old-worker', 100.0, 101.0, 102.0, 3.25);
INSERT INTO jobs (id, kind, state, model, parent_id, request, created_at)
  VALUES ('00000000000000bb', 'simulation', 'queued', 'compass_gait', '00000000000000aa',
          '{"steps":10}', 200.0);
INSERT INTO progress (job_id, iteration, objective, violation, elapsed)
  VALUES ('00000000000000aa', 0, 5.0, 1.0, 0.1), ('00000000000000aa', 1, 3.25, 1e-9, 0.2);
INSERT INTO logs (job_id, at, text) VALUES ('00000000000000aa', 101.5, 'old log
');
INSERT INTO results (job_id, body) VALUES ('00000000000000aa', '{"cost":[1,2,3]}');
)sql");
    ASSERT_EQ(db.Int("PRAGMA user_version"), 1);
  }

  SqliteJobStore store(path_);
  {
    RawDb db(path_);
    EXPECT_EQ(db.Int("PRAGMA user_version"), SqliteJobStore::SchemaVersion());
    EXPECT_EQ(db.Int("SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE name = 'solver_status'"),
              1);
    EXPECT_EQ(db.Text("PRAGMA foreign_key_check"), "");
  }
  const auto old_job = store.Get("00000000000000aa");
  ASSERT_TRUE(old_job.has_value());
  EXPECT_EQ(old_job->state, JobState::kSucceeded);
  EXPECT_EQ(old_job->request, (json{{"n", 1}}));
  EXPECT_EQ(old_job->objective_value, 3.25);
  EXPECT_EQ(old_job->worker, "old-worker");
  EXPECT_EQ(old_job->created_at, 100.0);
  EXPECT_EQ(old_job->solver_status, "");  // a column the old binary did not have
  EXPECT_TRUE(old_job->verdict.is_null());
  EXPECT_FALSE(old_job->progress_iteration.has_value());
  EXPECT_EQ(store.Result("00000000000000aa"), (json{{"cost", {1, 2, 3}}}));
  EXPECT_EQ(store.Log("00000000000000aa"), "old log\n");
  ASSERT_EQ(store.Progress("00000000000000aa").size(), 2u);
  EXPECT_EQ(store.Progress("00000000000000aa")[1].violation, 1e-9);
  const ListPage page = store.List({});
  ASSERT_EQ(page.jobs.size(), 2u);
  EXPECT_EQ(page.jobs[0].id, "00000000000000bb");

  // The idempotency key of an old submission still answers.
  SubmitRequest retry = Solve();
  retry.idempotency_key = "old-key";
  retry.request_hash = "h1";
  const SubmitResult again = store.Submit(retry, 0);
  EXPECT_FALSE(again.created);
  EXPECT_EQ(again.job.id, "00000000000000aa");

  // The old queued job runs with the new columns.
  const auto claimed = store.Claim("w", 60);
  ASSERT_TRUE(claimed.has_value());
  EXPECT_EQ(claimed->id, "00000000000000bb");
  EXPECT_EQ(claimed->parent_id, "00000000000000aa");
  ASSERT_TRUE(store.AppendProgress(claimed->id, "w", {3, 1.5, 0.0, 2.0}));
  EXPECT_EQ(store.Get(claimed->id)->progress_iteration, 3);
  ASSERT_TRUE(store.Complete(claimed->id, "w", json{{"ok", true}}, std::nullopt, "Done", json{{"status", "solved"}}));
  EXPECT_EQ(store.Get(claimed->id)->solver_status, "Done");
  EXPECT_EQ(store.Get(claimed->id)->verdict, (json{{"status", "solved"}}));

  // Deleting still cascades over the migrated tables.
  EXPECT_TRUE(store.Delete("00000000000000aa"));
  RawDb db(path_);
  EXPECT_EQ(db.Int("SELECT COUNT(*) FROM progress WHERE job_id = '00000000000000aa'"), 0);
  EXPECT_EQ(db.Int("SELECT COUNT(*) FROM results WHERE job_id = '00000000000000aa'"), 0);
  EXPECT_EQ(IntegrityCheck(path_), "ok");
}

TEST_F(SqliteStoreTest, RefusesAFileFromANewerSchema) {
  { SqliteJobStore store(path_); }
  {
    RawDb db(path_);
    db.Exec("PRAGMA user_version = 99");
  }
  try {
    SqliteJobStore store(path_);
    ADD_FAILURE() << "opened a version-99 file";
  } catch (const StoreUnavailable& error) {
    EXPECT_NE(std::string(error.what()).find("99"), std::string::npos) << error.what();
  }
}

TEST_F(SqliteStoreTest, ReadOnlyDatabaseIsUnhealthyAndRefusesWrites) {
  std::string id;
  {
    SqliteJobStore store(path_);
    id = store.Submit(Solve(), 0).job.id;
    std::string reason;
    EXPECT_TRUE(store.Healthy(&reason)) << reason;
    EXPECT_TRUE(store.Healthy(nullptr));
  }
  const auto check = [&](SqliteJobStore& store) {
    std::string reason;
    EXPECT_FALSE(store.Healthy(&reason));
    EXPECT_NE(reason.find("read-only"), std::string::npos) << reason;
    EXPECT_EQ(reason.find("jobs.db"), std::string::npos) << reason;
    EXPECT_FALSE(store.Healthy(nullptr));
    EXPECT_THROW(store.Submit(Solve("m", 9), 0), StoreUnavailable);
    EXPECT_THROW(store.Claim("w", 60), StoreUnavailable);
    // Reads still work.
    ASSERT_TRUE(store.Get(id).has_value());
    EXPECT_EQ(store.CountQueued(), 1);
  };
  {
    SCOPED_TRACE("URI mode=ro");
    SqliteJobStore store("file:" + path_ + "?mode=ro");
    check(store);
  }
  if (geteuid() != 0) {  // root ignores file permissions
    SCOPED_TRACE("chmod 0444");
    ASSERT_EQ(chmod(path_.c_str(), 0444), 0);
    ASSERT_EQ(chmod(dir_.c_str(), 0555), 0);
    {
      SqliteJobStore store(path_);
      check(store);
    }
    chmod(dir_.c_str(), 0755);
    chmod(path_.c_str(), 0644);
  }
  EXPECT_EQ(IntegrityCheck(path_), "ok");
}

// A full disk, simulated by the store's size limit (PRAGMA max_page_count: SQLITE_FULL exactly
// where a full disk would give it): writes fail as unavailable, nothing half-written stays, reads
// go on, Healthy() says why without naming the file, and without the limit the file is usable.
TEST_F(SqliteStoreTest, FullDatabaseIsUnhealthyRefusesWritesAndKeepsItsRows) {
  std::vector<std::string> stored;
  {
    SqliteJobStore store(path_, 2 << 20);
    std::string reason;
    EXPECT_TRUE(store.Healthy(&reason)) << reason;
    SubmitRequest big = Solve();
    big.request["padding"] = std::string(100000, 'x');
    bool full = false;
    for (int n = 0; n < 100 && !full; ++n) {
      big.request_hash = "hash-" + std::to_string(n);
      try {
        stored.push_back(store.Submit(big, 0).job.id);
      } catch (const StoreUnavailable& error) {
        full = true;
        EXPECT_NE(std::string(error.what()).find("full"), std::string::npos) << error.what();
      }
    }
    ASSERT_TRUE(full) << "100 submissions of 100 kB fit in a 2 MiB limit";
    EXPECT_FALSE(store.Healthy(&reason));
    EXPECT_NE(reason.find("full"), std::string::npos) << reason;
    EXPECT_EQ(reason.find(path_), std::string::npos) << reason;
    EXPECT_EQ(reason.find("jobs.db"), std::string::npos) << reason;
    EXPECT_THROW(store.Submit(big, 0), StoreUnavailable);
    // Reads go on, and every accepted job is there whole.
    EXPECT_EQ(store.CountQueued(), static_cast<int>(stored.size()));
    for (const std::string& id : stored) {
      const std::optional<JobRecord> job = store.Get(id);
      ASSERT_TRUE(job.has_value()) << id;
      EXPECT_EQ(job->request.at("padding").get<std::string>().size(), 100000u);
    }
  }
  EXPECT_EQ(IntegrityCheck(path_), "ok");
  SqliteJobStore unlimited(path_);
  EXPECT_TRUE(unlimited.Healthy(nullptr));
  EXPECT_EQ(unlimited.CountQueued(), static_cast<int>(stored.size()));
  unlimited.Submit(Solve("m", 99), 0);
}

TEST_F(SqliteStoreTest, GarbageFileIsUnavailable) {
  {
    std::ofstream file(path_, std::ios::binary);
    for (int i = 0; i < 200; ++i) file << "this is not an SQLite database. ";
  }
  EXPECT_THROW(SqliteJobStore store(path_), StoreUnavailable);
  EXPECT_THROW(SqliteJobStore store((dir_ / "missing" / "jobs.db").string()), StoreUnavailable);
}

#if RLC_WITH_POSTGRESQL
// ------------------------------------------------------------------------------------------------
// What only the PostgreSQL store has: its schema table, connections, standbys, LISTEN/NOTIFY.

class PostgresStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string server = test_support::PostgresServerUrl();
    if (server.empty()) GTEST_SKIP() << test_support::kNoPostgresMessage;
    schema_ = std::make_unique<test_support::PostgresSchema>(server);
  }
  std::unique_ptr<test_support::PostgresSchema> schema_;
};

TEST_F(PostgresStoreTest, NewDatabaseHasCurrentSchemaAndReopeningChangesNothing) {
  { PostgresJobStore store(schema_->Url()); }
  EXPECT_EQ(PostgresJobStore::SchemaVersion(), 4);
  EXPECT_EQ(schema_->Int("SELECT version FROM rlc_schema"), PostgresJobStore::SchemaVersion());
  EXPECT_EQ(schema_->Int("SELECT COUNT(*) FROM rlc_schema"), 1);
  // The tables are in the test's schema, not in public.
  EXPECT_EQ(schema_->Int("SELECT COUNT(*) FROM information_schema.tables WHERE table_schema = '" +
                         schema_->name() + "' AND table_name IN ('jobs', 'progress', 'logs', 'results')"),
            4);
  { PostgresJobStore again(schema_->Url()); }
  EXPECT_EQ(schema_->Int("SELECT COUNT(*) FROM rlc_schema"), 1);
}

TEST_F(PostgresStoreTest, ConcurrentFirstOpensMigrateOnce) {
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      try {
        PostgresJobStore store(schema_->Url());
        store.Submit(SolveRequest("m", 0), 0);
      } catch (const std::exception&) {
        ++failures;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(schema_->Int("SELECT COUNT(*) FROM rlc_schema"), 1);
  EXPECT_EQ(schema_->Int("SELECT COUNT(*) FROM jobs"), 4);
}

TEST_F(PostgresStoreTest, RefusesADatabaseFromANewerSchema) {
  { PostgresJobStore store(schema_->Url()); }
  ASSERT_TRUE(schema_->Exec("UPDATE rlc_schema SET version = 99"));
  try {
    PostgresJobStore store(schema_->Url());
    ADD_FAILURE() << "opened a version-99 database";
  } catch (const StoreUnavailable& error) {
    EXPECT_NE(std::string(error.what()).find("99"), std::string::npos) << error.what();
  }
}

TEST_F(PostgresStoreTest, UnreachableServerIsUnavailableAndTheMessageHidesThePassword) {
  // A port nothing listens on: the OS gave it and took it back.
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t length = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length);
  close(fd);
  const std::string url = "postgres://rlc:s3cret@127.0.0.1:" + std::to_string(ntohs(addr.sin_port)) +
                          "/rlc?connect_timeout=2";
  try {
    OpenJobStore(url);
    ADD_FAILURE() << "connected to a port nobody listens on";
  } catch (const StoreUnavailable& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.find("s3cret"), std::string::npos) << message;
    EXPECT_NE(message.find("rlc:***@127.0.0.1"), std::string::npos) << message;
  }
  EXPECT_EQ(PostgresJobStore::Redact("host=h password=pw dbname=d"), "host=h password=*** dbname=d");
  EXPECT_EQ(PostgresJobStore::Redact("postgres://u@h/d?password=pw&x=1"), "postgres://u@h/d?password=***&x=1");
  EXPECT_EQ(DescribeLocation("data/rlc.db"), "data/rlc.db");
  EXPECT_TRUE(IsPostgresLocation("postgresql://h/d"));
  EXPECT_FALSE(IsPostgresLocation("file:postgres.db"));
}

// A standby (or a database set read-only) opens, reports itself unhealthy, refuses writes with
// StoreUnavailable and still answers reads, as a read-only SQLite file does.
TEST_F(PostgresStoreTest, ReadOnlyDatabaseIsUnhealthyAndRefusesWrites) {
  std::string id;
  {
    PostgresJobStore store(schema_->Url());
    id = store.Submit(SolveRequest("m", 0), 0).job.id;
    std::string reason;
    EXPECT_TRUE(store.Healthy(&reason)) << reason;
  }
  PostgresJobStore store(schema_->Url({"default_transaction_read_only=on"}));
  std::string reason;
  EXPECT_FALSE(store.Healthy(&reason));
  EXPECT_NE(reason.find("read-only"), std::string::npos) << reason;
  EXPECT_THROW(store.Submit(SolveRequest("m", 9), 0), StoreUnavailable);
  EXPECT_THROW(store.Claim("w", 60), StoreUnavailable);
  ASSERT_TRUE(store.Get(id).has_value());
  EXPECT_EQ(store.CountQueued(), 1);
  EXPECT_EQ(schema_->Int("SELECT COUNT(*) FROM jobs"), 1);
}

// The server ends the store's connection (a restart, a failover): the call in flight fails with
// StoreUnavailable, and the next one reconnects.
TEST_F(PostgresStoreTest, ALostConnectionIsReopenedOnTheNextCall) {
  const std::string application = schema_->name();
  PostgresJobStore store(schema_->Url() + "&application_name=" + application);
  const std::string id = store.Submit(SolveRequest("m", 0), 0).job.id;
  ASSERT_EQ(schema_->Int("SELECT COUNT(pg_terminate_backend(pid)) FROM pg_stat_activity "
                         "WHERE application_name = '" + application + "'"),
            1);
  bool failed_once = false;
  for (int i = 0; i < 2; ++i) {
    try {
      EXPECT_TRUE(store.Get(id).has_value());
      break;
    } catch (const StoreUnavailable&) {
      EXPECT_FALSE(failed_once) << "it did not reconnect";
      failed_once = true;
    }
  }
  EXPECT_TRUE(failed_once) << "the terminated connection went unnoticed";
  EXPECT_TRUE(store.Get(id).has_value());
  EXPECT_EQ(store.Claim("w", 60)->id, id);
}

// Text PostgreSQL cannot hold (NUL, invalid UTF-8) is stored with U+FFFD instead, not refused:
// a job's log or error must never be lost to its bytes.
TEST_F(PostgresStoreTest, LogsAndErrorsWithInvalidTextAreStored) {
  PostgresJobStore store(schema_->Url());
  const std::string id = store.Submit(SolveRequest("m", 0), 0).job.id;
  store.AppendLog(id, std::string("a\0b\xff\xc3(\xe2\x82\xac\n", 10));
  EXPECT_EQ(store.Log(id), "a\xef\xbf\xbd" "b\xef\xbf\xbd\xef\xbf\xbd(\xe2\x82\xac\n");
  ASSERT_TRUE(store.Claim("w", 60).has_value());
  ASSERT_TRUE(store.Fail(id, "w", "bad \xc0\xaf byte"));
  EXPECT_EQ(store.Get(id)->error, "bad \xef\xbf\xbd\xef\xbf\xbd byte");
}

// Idle workers wait on LISTEN rlc_jobs: a submission, a release and a re-queued expired lease
// each wake them at once, long before the fallback poll.
TEST_F(PostgresStoreTest, WaitForWorkWakesOnSubmitReleaseAndRequeue) {
  PostgresJobStore waiter(schema_->Url());
  PostgresJobStore other(schema_->Url());
  EXPECT_FALSE(waiter.WaitForWork(0.05));  // starts listening; nothing queued yet
  const auto woken_by = [&](const std::function<void()>& action) {
    std::thread actor([&] {
      SleepSeconds(0.2);
      action();
    });
    const double start = WallNow();
    const bool woken = waiter.WaitForWork(20);
    const double waited = WallNow() - start;
    actor.join();
    EXPECT_TRUE(woken);
    EXPECT_LT(waited, 10) << "woken by the timeout, not by NOTIFY";
    EXPECT_FALSE(waiter.WaitForWork(0.05)) << "one notification, one wake-up";
  };
  std::string id;
  woken_by([&] { id = other.Submit(SolveRequest("m", 0), 0).job.id; });
  ASSERT_TRUE(other.Claim("w", 60).has_value());
  woken_by([&] { EXPECT_TRUE(other.Release(id, "w")); });
  ASSERT_TRUE(other.Claim("w", 0.05).has_value());
  SleepSeconds(0.1);
  woken_by([&] { EXPECT_EQ(other.RecoverExpiredLeases(), 1); });
  // Nothing queued: the wait lasts its timeout.
  const double start = WallNow();
  EXPECT_FALSE(waiter.WaitForWork(0.3));
  EXPECT_GE(WallNow() - start, 0.25);
}

// The SQLite store has no wake-ups: its wait is the default, a sleep.
#else
// Built with -DRLC_WITH_POSTGRESQL=OFF: a PostgreSQL location is refused with the option named,
// the password hidden, and nothing is created in its place.
TEST(WithoutPostgresTest, APostgresLocationNamesTheBuildOption) {
  const std::string url = "postgres://rlc:s3cret@db.example/rlc";
  try {
    OpenJobStore(url);
    FAIL() << "a PostgreSQL location opened in a build without PostgreSQL";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("-DRLC_WITH_POSTGRESQL=OFF"), std::string::npos) << what;
    EXPECT_NE(what.find("postgres://***@db.example/rlc"), std::string::npos) << what;
    EXPECT_EQ(what.find("s3cret"), std::string::npos) << what;
  }
  EXPECT_FALSE(fs::exists("postgres:"));
  EXPECT_EQ(DescribeLocation("data/rlc.db"), "data/rlc.db");
}
#endif

TEST(SqliteWaitForWorkTest, PollsBySleeping) {
  std::string pattern = (fs::temp_directory_path() / "rlc_store_test_XXXXXX").string();
  ASSERT_NE(mkdtemp(pattern.data()), nullptr);
  {
    SqliteJobStore store(pattern + "/jobs.db");
    const double start = WallNow();
    EXPECT_FALSE(store.WaitForWork(0.2));
    EXPECT_GE(WallNow() - start, 0.19);
  }
  fs::remove_all(pattern);
}

}  // namespace
}  // namespace rlc

// Claim latency of each job store (BENCHMARKS.md, "Job stores"):
//   BM_Claim/<store>         one Claim() of a queued job by an idle worker's connection: the cost
//                            of the atomic claim itself (SQLite: BEGIN IMMEDIATE + UPDATE ...
//                            RETURNING; PostgreSQL: UPDATE ... FOR UPDATE SKIP LOCKED).
//   BM_SubmitToClaim/<store> from Submit() returning to a waiting worker holding the job: what a
//                            client waits before its job starts on an idle worker (submitted
//                            0.3-0.6 s after the worker's last claim, at a random phase of its poll). The worker
//                            loops Claim / WaitForWork as `rlc worker` does (SQLite: a 0.25 s
//                            poll; PostgreSQL: woken by NOTIFY, 2 s fallback poll).
// SQLite runs on a file in a temporary directory; PostgreSQL on a schema of its own in the server
// RLC_TEST_POSTGRES_URL names (skipped with a message without one).

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>

#include <benchmark/benchmark.h>

#include "server/store/open_job_store.h"
#include "server/worker.h"
#include "tests/postgres_support.h"

namespace rlc {
namespace {

namespace fs = std::filesystem;

// A fresh, empty database of one kind for one benchmark, removed at the end.
class BenchDatabase {
 public:
  explicit BenchDatabase(const std::string& kind) {
    if (kind == "postgres") {
      const std::string server = test_support::PostgresServerUrl();
      if (server.empty()) return;
      schema_ = std::make_unique<test_support::PostgresSchema>(server);
      location_ = schema_->Url();
    } else {
      dir_ = fs::temp_directory_path() / ("rlc_store_bench_" + std::to_string(getpid()));
      fs::create_directories(dir_);
      location_ = (dir_ / "jobs.db").string();
    }
  }
  ~BenchDatabase() {
    schema_.reset();
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }
  bool Available() const { return !location_.empty(); }
  const std::string& location() const { return location_; }

 private:
  fs::path dir_;
  std::string location_;
  std::unique_ptr<test_support::PostgresSchema> schema_;
};

SubmitRequest BenchJob(int n) {
  SubmitRequest request;
  request.model = "compass_gait";
  request.request = {{"n", n}, {"terrain", {{"samples", {{"count", 5}}}}}};
  request.request_hash = std::to_string(n);  // distinct per job; the store only compares it
  return request;
}

constexpr int kClaims = 1000;

void BM_Claim(benchmark::State& state, const std::string& kind) {
  BenchDatabase database(kind);
  if (!database.Available()) {
    state.SkipWithError(test_support::kNoPostgresMessage);
    return;
  }
  const auto submitter = OpenJobStore(database.location());
  for (int i = 0; i < kClaims; ++i) submitter->Submit(BenchJob(i), 0);
  const auto worker = OpenJobStore(database.location());
  for (auto _ : state) {
    auto job = worker->Claim("bench-worker", 60);
    if (!job) state.SkipWithError("the queue ran dry");
    benchmark::DoNotOptimize(job);
  }
}

void BM_SubmitToClaim(benchmark::State& state, const std::string& kind) {
  BenchDatabase database(kind);
  if (!database.Available()) {
    state.SkipWithError(test_support::kNoPostgresMessage);
    return;
  }
  const WorkerOptions defaults;
  const double idle_wait = kind == "postgres" ? defaults.notified_poll_seconds : defaults.poll_seconds;
  std::mutex mutex;
  std::condition_variable claimed_cv;
  std::chrono::steady_clock::time_point claimed_at;
  int claimed = 0;
  std::atomic<bool> stop{false};
  std::thread worker([&] {
    const auto store = OpenJobStore(database.location());
    while (!stop) {
      if (store->Claim("bench-worker", 60)) {
        std::lock_guard lock(mutex);
        claimed_at = std::chrono::steady_clock::now();
        ++claimed;
        claimed_cv.notify_all();
        continue;
      }
      store->WaitForWork(idle_wait);
    }
  });
  const auto client = OpenJobStore(database.location());
  int n = 0;
  std::mt19937 random(1);
  std::uniform_real_distribution<double> idle(0.3, 0.6);
  for (auto _ : state) {
    // The worker goes idle (waiting) first: a job that arrives while it is still looping from
    // its last claim would measure nothing but one more Claim.
    std::this_thread::sleep_for(std::chrono::duration<double>(idle(random)));
    client->Submit(BenchJob(n++), 0);
    const auto submitted = std::chrono::steady_clock::now();
    std::unique_lock lock(mutex);
    claimed_cv.wait(lock, [&] { return claimed == n; });
    state.SetIterationTime(std::chrono::duration<double>(claimed_at - submitted).count());
  }
  stop = true;
  client->Submit(BenchJob(n), 0);  // wakes the worker so that it sees `stop`
  worker.join();
}

BENCHMARK_CAPTURE(BM_Claim, sqlite, std::string("sqlite"))->Iterations(kClaims)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Claim, postgres, std::string("postgres"))->Iterations(kClaims)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_SubmitToClaim, sqlite, std::string("sqlite"))
    ->UseManualTime()
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SubmitToClaim, postgres, std::string("postgres"))
    ->UseManualTime()
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace rlc

#pragma once
// Whether the job store can be used, as /readyz tells it: the store's quick check (JobStore::
// Healthy) normally, and its deep check (JobStore::CheckIntegrity: SQLite's PRAGMA quick_check)
// at start and after a request failed on the store, until a deep check passes again. Every change
// between usable and not is logged with the reason.

#include <chrono>
#include <mutex>
#include <ostream>
#include <string>

#include "server/store/job_store.h"

namespace rlc {

class StoreHealth {
 public:
  // `log` (may be null) gets one line per change, e.g. "the job store cannot be used: <reason>".
  StoreHealth(JobStore& store, std::ostream* log);

  // Whether the store can be used now (in depth while a failure is unexplained); on false,
  // *reason says why, naming no file. For /readyz. Never throws.
  bool Ready(std::string* reason);
  // A request failed on the store with `what` (its exception's message, for the log): logs it,
  // checks in depth until a check passes, and returns why the store cannot be used ("" when the
  // check passed: a passing failure). Failures in a burst share one check a second.
  std::string Failed(const std::string& what);
  // A deep check now (at start).
  bool CheckNow(std::string* reason);

 private:
  bool Check(bool deep, std::string* reason);  // with mutex_ held
  void Log(const std::string& line);

  JobStore& store_;
  std::ostream* log_;
  std::mutex mutex_;
  bool suspect_ = false;  // a failure since the last deep check that passed
  bool ready_ = true;     // what was last logged
  std::string reason_;    // why the last check failed ("" if it passed)
  std::chrono::steady_clock::time_point checked_{};
};

// Text from outside (a client's, a database server's) made fit for one log line: control
// characters, backslashes and bytes that are not printable ASCII escaped, at most `max` bytes.
std::string EscapeForLog(const std::string& text, std::size_t max = 500);

}  // namespace rlc

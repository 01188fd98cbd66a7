#include "server/store_health.h"

#include <cstdio>

namespace rlc {
namespace {

// Requests that fail on the store within this time of a check share its outcome, so that a
// failing store is not checked in depth by every one of them.
constexpr auto kBurst = std::chrono::seconds(1);

}  // namespace

StoreHealth::StoreHealth(JobStore& store, std::ostream* log) : store_(store), log_(log) {}

bool StoreHealth::Ready(std::string* reason) {
  std::lock_guard lock(mutex_);
  return Check(suspect_, reason);
}

std::string StoreHealth::Failed(const std::string& what) {
  std::lock_guard lock(mutex_);
  if (!suspect_) Log("a request failed on the job store: " + EscapeForLog(what));
  suspect_ = true;
  if (!reason_.empty() && std::chrono::steady_clock::now() - checked_ < kBurst) return reason_;
  std::string reason;
  Check(true, &reason);
  return reason;
}

bool StoreHealth::CheckNow(std::string* reason) {
  std::lock_guard lock(mutex_);
  return Check(true, reason);
}

bool StoreHealth::Check(bool deep, std::string* reason) {
  std::string why;
  const bool ok = deep ? store_.CheckIntegrity(&why) : store_.Healthy(&why);
  checked_ = std::chrono::steady_clock::now();
  reason_ = ok ? "" : why;
  if (deep) suspect_ = !ok;
  if (ok != ready_) {
    Log(ok ? "the job store is usable again" : "the job store cannot be used: " + EscapeForLog(why));
    ready_ = ok;
  }
  if (!ok && reason != nullptr) *reason = why;
  return ok;
}

void StoreHealth::Log(const std::string& line) {
  if (log_ != nullptr) *log_ << "rlc serve: " << line << std::endl;
}

std::string EscapeForLog(const std::string& text, std::size_t max) {
  std::string out;
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (out.size() >= max) {
      out += "...";
      break;
    }
    if (c == '\\') {
      out += "\\\\";
    } else if (byte >= 0x20 && byte < 0x7f) {
      out += c;
    } else {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", byte);
      out += escaped;
    }
  }
  return out;
}

}  // namespace rlc

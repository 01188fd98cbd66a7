#include "server/store/job_store.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <stdexcept>
#include <thread>

#include "server/store/store_detail.h"

namespace rlc {

std::string ToString(JobKind kind) {
  switch (kind) {
    case JobKind::kSolve:
      return "solve";
    case JobKind::kSimulation:
      return "simulation";
  }
  return "unknown";
}

std::string ToString(JobState state) {
  switch (state) {
    case JobState::kQueued:
      return "queued";
    case JobState::kRunning:
      return "running";
    case JobState::kSucceeded:
      return "succeeded";
    case JobState::kFailed:
      return "failed";
    case JobState::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

std::optional<JobState> ParseJobState(const std::string& text) {
  for (JobState state : {JobState::kQueued, JobState::kRunning, JobState::kSucceeded,
                         JobState::kFailed, JobState::kCancelled}) {
    if (text == ToString(state)) return state;
  }
  return std::nullopt;
}

std::optional<JobKind> ParseJobKind(const std::string& text) {
  for (JobKind kind : {JobKind::kSolve, JobKind::kSimulation}) {
    if (text == ToString(kind)) return kind;
  }
  return std::nullopt;
}

bool IsFinal(JobState state) {
  return state == JobState::kSucceeded || state == JobState::kFailed ||
         state == JobState::kCancelled;
}

bool JobStore::CheckIntegrity(std::string* reason) { return Healthy(reason); }

bool JobStore::WaitForWork(double timeout_seconds) {
  std::this_thread::sleep_for(std::chrono::duration<double>(timeout_seconds));
  return false;
}

namespace store_detail {

[[noreturn]] void ThrowCorrupt(std::string_view what) {
  throw StoreUnavailable("job store: corrupt row: " + std::string(what));
}

std::string Dump(const nlohmann::json& value) {
  return value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

nlohmann::json ParseStoredJson(const std::string& text, std::string_view what) {
  nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) ThrowCorrupt(what);
  return value;
}

std::string NewJobId() {
  std::random_device device;
  const std::uint64_t bits =
      (static_cast<std::uint64_t>(device()) << 32) ^ static_cast<std::uint64_t>(device());
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id(16, '0');
  for (int i = 0; i < 16; ++i) id[static_cast<std::size_t>(i)] = kHex[(bits >> (4 * (15 - i))) & 0xf];
  return id;
}

namespace {

bool IsUrlSafe(char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '-' ||
         c == '_';
}

}  // namespace

std::string EncodeCursor(double created_at, const std::string& id) {
  std::uint64_t bits = 0;
  static_assert(sizeof bits == sizeof created_at);
  std::memcpy(&bits, &created_at, sizeof bits);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string cursor(16, '0');
  for (int i = 0; i < 16; ++i) {
    cursor[static_cast<std::size_t>(i)] = kHex[(bits >> (4 * (15 - i))) & 0xf];
  }
  return cursor + id;
}

std::pair<double, std::string> DecodeCursor(const std::string& cursor) {
  const auto invalid = [] { return std::invalid_argument("invalid list cursor"); };
  if (cursor.size() <= 16 || cursor.size() > 16 + 128) throw invalid();
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < 16; ++i) {
    const char c = cursor[i];
    int digit = 0;
    if (c >= '0' && c <= '9') {
      digit = c - '0';
    } else if (c >= 'a' && c <= 'f') {
      digit = c - 'a' + 10;
    } else {
      throw invalid();
    }
    bits = (bits << 4) | static_cast<std::uint64_t>(digit);
  }
  double created_at = 0;
  std::memcpy(&created_at, &bits, sizeof bits);
  if (!std::isfinite(created_at)) throw invalid();
  std::string id = cursor.substr(16);
  for (char c : id) {
    if (!IsUrlSafe(c)) throw invalid();
  }
  return {created_at, std::move(id)};
}

}  // namespace store_detail
}  // namespace rlc

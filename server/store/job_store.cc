#include "server/store/job_store.h"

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

}  // namespace rlc

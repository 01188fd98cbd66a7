#pragma once
// Sweeps: one base problem solved at many points, each point the base with values replaced by JSON
// pointer, then walked on rough terrain. A sweep body:
//
//   {"base": {...a problem...},
//    "grid": [{"pointer": "/terrain/distribution/high", "values": [4, 8, 12]},
//             {"pointer": "/terrain/samples/count", "values": [3, 5, 9]}],   (every combination)
//    or "points": [{"/terrain/distribution/high": 4}, ...],                  (a list of overrides)
//    "simulation": {"walkers": 20, "steps": 100, "seed": 1}}                 (optional; defaults)
//
// Each point is an ordinary solve job (parent_id = the sweep); when it succeeds, the worker that
// solved it submits its simulation (AdvanceSweep; reading the sweep does the same, so a worker
// that died in between delays a simulation but never loses it).

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/api.h"
#include "server/store/job_store.h"

namespace rlc {

inline constexpr int kMaxSweepPoints = 200;

struct SweepPlan {
  nlohmann::json request;                 // the body, its simulation with every default filled in
  std::vector<nlohmann::json> overrides;  // per point: {pointer: value}
  std::vector<SubmitRequest> solves;      // per point: the solve job
};

// Validates a sweep body against the server's limits; InputError names the field (a grid value
// that makes an invalid problem is named by its place in the grid, e.g. /grid/0/values/2).
SweepPlan PlanSweep(const nlohmann::json& body, const ApiLimits& limits);

// Submits the simulation of every point whose solve succeeded and has none yet (idempotent: one
// simulation per point whoever calls it, however often). Returns the sweep as it stands after.
SweepRecord AdvanceSweep(JobStore& store, const SweepRecord& sweep);

// The status document: point counts by state (queued, solving, simulating, succeeded, failed,
// cancelled) and the sweep's state (running until every point is final).
nlohmann::json SweepStatusJson(JobStore& store, const SweepRecord& sweep);
// The result table: one row per point (point, overrides, state, objective, mean_steps, survival).
nlohmann::json SweepTableJson(JobStore& store, const SweepRecord& sweep);

}  // namespace rlc

#pragma once
// Sweeps: one base problem solved at many points, each point the base with values replaced by JSON
// pointer, then walked on rough terrain. A sweep body:
//
//   {"base": {...a problem...},
//    "grid": [{"pointer": "/terrain/distribution/high", "values": [4, 8, 12]},
//             {"pointer": "/terrain/samples/count", "values": [3, 5, 9]}],   (every combination)
//    or "points": [{"/terrain/distribution/high": 4}, ...],                  (a list of overrides)
//    "simulation": {"walkers": 20, "steps": 100, "seed": 1},                (optional; defaults)
//    "warm_start": {"along": "/terrain/distribution/high"}}                 (optional; a grid axis)
//
// Each point is an ordinary solve job (parent_id = the sweep); when it ends, the worker that ran
// it advances the sweep (AdvanceSweep): a succeeded point's simulation is submitted, and so is the
// solve of a point that waited for it. Reading the sweep advances it too, so a worker that died in
// between delays a follow-up but never loses it.
//
// With a warm start along an axis, the points at that axis's first value start from the base's
// initial guess and each later point from the result of its neighbour (the previous value on that
// axis, every other axis equal), so it is queued only once the neighbour has ended; a neighbour
// that failed or was cancelled leaves the point to start from the base's guess. A chain along the
// axis runs one point at a time; the other axes' combinations run in parallel.

#include <optional>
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
  // Per point: the solve job, or nullopt for a point that waits for its neighbour's result.
  std::vector<std::optional<SubmitRequest>> solves;
};

// Per point of a stored sweep request: the index of the point whose result it starts from, or -1
// (no warm start, or the first value along the axis).
std::vector<int> WarmStartNeighbours(const nlohmann::json& request);

// Validates a sweep body against the server's limits; InputError names the field (a grid value
// that makes an invalid problem is named by its place in the grid, e.g. /grid/0/values/2).
SweepPlan PlanSweep(const nlohmann::json& body, const ApiLimits& limits);

// Submits what the sweep's finished jobs let follow: the simulation of every point whose solve
// succeeded, and the solve of every point whose neighbour ended (idempotent: one of each per point,
// whoever calls it, however often). Returns the sweep as it stands after.
SweepRecord AdvanceSweep(JobStore& store, const SweepRecord& sweep);

// Cancels every point's solve and simulation that has not ended, and those the sweep would still
// submit (a point waiting for its neighbour, the walk of a point just solved), so that nothing of
// it runs afterwards. Returns the sweep as it stands after. Points already final keep their state.
SweepRecord CancelSweep(JobStore& store, const SweepRecord& sweep);

// The status document: point counts by state (queued, solving, simulating, succeeded, failed,
// cancelled) and the sweep's state: running until every point is final; then succeeded (every
// point), partly_failed (some succeeded, some failed), failed (some failed, none succeeded) or
// cancelled (nothing failed, some cancelled).
nlohmann::json SweepStatusJson(JobStore& store, const SweepRecord& sweep);
// The result table: one row per point (point, overrides, state, objective, mean_steps, survival,
// warm_start_from: the point whose result its solve started from, or null; reason: why a failed
// or cancelled point ended, or null).
nlohmann::json SweepTableJson(JobStore& store, const SweepRecord& sweep);

}  // namespace rlc

#include "server/sweep.h"

#include <map>
#include <optional>
#include <set>
#include <utility>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "solver/problem.h"
#include "solver/robust_cycle.h"
#include "solver/run.h"

namespace rlc {
namespace {

// One value a point replaces: where in the base, and where in the sweep body it was given.
struct Override {
  std::string pointer;   // in the base problem
  std::string location;  // in the sweep body, for errors
  nlohmann::json value;
};

nlohmann::json::json_pointer RequirePointer(const nlohmann::json& base, const nlohmann::json& text,
                                            const std::string& location) {
  if (!text.is_string()) throw InputError(location, "must be a JSON pointer string (got " + JsonTypeName(text) + ")");
  const std::string pointer = text.get<std::string>();
  if (pointer.empty() || pointer[0] != '/') {
    throw InputError(location, "must be a JSON pointer into /base, starting with / (got \"" + pointer + "\")");
  }
  try {
    nlohmann::json::json_pointer parsed(pointer);
    // Replace, never add: a typing error in a pointer must not become an ignored field.
    if (!base.contains(parsed)) throw InputError(location, "names no field of /base (got \"" + pointer + "\")");
    return parsed;
  } catch (const nlohmann::json::exception&) {
    throw InputError(location, "is not a valid JSON pointer (got \"" + pointer + "\")");
  }
}

// Every combination of the grid's axes, the last axis fastest.
std::vector<std::vector<Override>> GridPoints(const nlohmann::json& base, const nlohmann::json& grid) {
  if (!grid.is_array() || grid.empty()) throw InputError("/grid", "must be a non-empty array of {pointer, values}");
  std::vector<std::vector<Override>> axes;
  std::set<std::string> seen;
  std::size_t count = 1;
  for (std::size_t a = 0; a < grid.size(); ++a) {
    const std::string at = "/grid/" + std::to_string(a);
    JsonObjectReader axis(grid[a], at);
    const nlohmann::json& pointer = axis.RequiredChild("pointer");
    RequirePointer(base, pointer, at + "/pointer");
    if (!seen.insert(pointer.get<std::string>()).second) {
      throw InputError(at + "/pointer", "repeats an earlier axis (" + pointer.get<std::string>() + ")");
    }
    const nlohmann::json& values = axis.RequiredChild("values");
    if (!values.is_array() || values.empty()) throw InputError(at + "/values", "must be a non-empty array");
    axis.Finish();
    std::vector<Override> options;
    for (std::size_t v = 0; v < values.size(); ++v) {
      options.push_back({pointer.get<std::string>(), at + "/values/" + std::to_string(v), values[v]});
    }
    count *= options.size();
    if (count > static_cast<std::size_t>(kMaxSweepPoints)) {
      throw InputError("/grid", "makes more than " + std::to_string(kMaxSweepPoints) + " points");
    }
    axes.push_back(std::move(options));
  }
  std::vector<std::vector<Override>> points(1);
  for (const auto& options : axes) {
    std::vector<std::vector<Override>> next;
    for (const auto& point : points) {
      for (const Override& option : options) {
        next.push_back(point);
        next.back().push_back(option);
      }
    }
    points = std::move(next);
  }
  return points;
}

std::vector<std::vector<Override>> ListPoints(const nlohmann::json& base, const nlohmann::json& list) {
  if (!list.is_array() || list.empty()) throw InputError("/points", "must be a non-empty array of {pointer: value} objects");
  if (list.size() > static_cast<std::size_t>(kMaxSweepPoints)) {
    throw InputError("/points", "has more than " + std::to_string(kMaxSweepPoints) + " points (got " +
                                    std::to_string(list.size()) + ")");
  }
  std::vector<std::vector<Override>> points;
  for (std::size_t p = 0; p < list.size(); ++p) {
    const std::string at = "/points/" + std::to_string(p);
    if (!list[p].is_object() || list[p].empty()) {
      throw InputError(at, "must be a non-empty object of {pointer: value}");
    }
    std::vector<Override> point;
    for (const auto& [pointer, value] : list[p].items()) {
      const std::string location = at + "/" + EscapePointerToken(pointer);
      RequirePointer(base, pointer, location);
      point.push_back({pointer, location, value});
    }
    points.push_back(std::move(point));
  }
  return points;
}

// The base with one point's values replaced.
nlohmann::json ApplyOverrides(const nlohmann::json& base, const nlohmann::json& overrides) {
  nlohmann::json problem = base;
  for (const auto& [pointer, value] : overrides.items()) problem[nlohmann::json::json_pointer(pointer)] = value;
  return problem;
}

// Whether the base with only this one value replaced is a valid problem.
bool ValidAlone(const nlohmann::json& base, const Override& o, const ApiLimits& limits) {
  try {
    ValidateSolveRequest(ApplyOverrides(base, {{o.pointer, o.value}}), limits);
    return true;
  } catch (const InputError&) {
    return false;
  }
}

// The problem of one point, checked as a solve submission would be. An error is named where the
// sweep body gave the value that caused it: the replaced field itself, or a value that makes
// another field invalid (a high below the base's low: /grid/0/values/2, not /base/.../low); an
// error the base has whatever the point replaces, in /base.
Problem PointProblem(const nlohmann::json& base, const std::vector<Override>& point, std::size_t index,
                     const ApiLimits& limits) {
  nlohmann::json overrides = nlohmann::json::object();
  for (const Override& o : point) overrides[o.pointer] = o.value;
  try {
    return ValidateSolveRequest(ApplyOverrides(base, overrides), limits);
  } catch (const InputError& e) {
    const std::string at = " (point " + std::to_string(index) + ")";
    for (const Override& o : point) {
      if (e.pointer() == o.pointer || e.pointer().rfind(o.pointer + "/", 0) == 0) {
        throw InputError(o.location, e.detail() + " (at " + e.pointer() + " of point " + std::to_string(index) + ")");
      }
    }
    const auto base_error = [&]() -> std::optional<std::string> {
      try {
        ValidateSolveRequest(base, limits);
        return std::nullopt;
      } catch (const InputError& b) {
        return b.pointer();
      }
    }();
    if (base_error && *base_error == e.pointer()) throw InputError("/base" + e.pointer(), e.detail() + at);
    // The base is fine there: a replaced value made it invalid, alone or with the others.
    const Override* culprit = &point.back();
    for (const Override& o : point) {
      if (!ValidAlone(base, o, limits)) {
        culprit = &o;
        break;
      }
    }
    std::string with;
    for (const Override& o : point) {
      if (&o != culprit) with += (with.empty() ? " with " : ", ") + o.location;
    }
    throw InputError(culprit->location, "makes " + e.pointer() + " invalid" + with + ": " + e.detail() + at);
  }
}

// A warm start reuses the neighbour's cycle: its tape resampled on other knots, its samples' ends
// kept and new samples located on its tape (solver/initial_guess.h), but not another model's.
void RequireWarmStartable(const Problem& point, const Problem& neighbour, std::size_t index, int from) {
  if (point.model->name() != neighbour.model->name()) {
    throw InputError("/warm_start/along", "cannot start point " + std::to_string(index) + " from point " +
                                              std::to_string(from) + ": a warm start needs the same model, and their models differ");
  }
}

}  // namespace

namespace {

// The sweep's "simulation": a simulation request (ReadSimulationRequest, the same as POST
// /api/v1/simulations takes) without a solve, every default filled in.
SimulationRequest ReadSweepSimulation(const nlohmann::json* given, const ApiLimits& limits) {
  const nlohmann::json body = given ? *given : nlohmann::json::object();
  JsonObjectReader reader(body, "/simulation");
  const SimulationRequest simulation = ReadSimulationRequest(reader, SimulationLimitsOf(limits));
  reader.Finish();
  return simulation;
}

// The warm start's axis (nullptr without one); checked against the grid once its axes are.
const nlohmann::json* ReadWarmStart(JsonObjectReader& reader, const nlohmann::json* grid) {
  const nlohmann::json* warm = reader.Child("warm_start");
  if (!warm) return nullptr;
  JsonObjectReader warm_start(*warm, "/warm_start");
  const nlohmann::json* along = &warm_start.RequiredChild("along");
  warm_start.Finish();
  if (!grid) throw InputError("/warm_start", "needs /grid: a warm start follows one of its axes");
  return along;
}

void RequireGridAxis(const nlohmann::json& grid, const nlohmann::json& along) {
  for (const nlohmann::json& axis : grid) {
    if (axis.at("pointer") == along) return;
  }
  throw InputError("/warm_start/along", "must be the pointer of one of /grid's axes (got " + along.dump() + ")");
}

// Point i's overrides and its solve job (none yet for a point that waits for its neighbour).
void PlanPoint(SweepPlan& plan, const Problem& problem, const std::vector<Override>& point, int from,
               const ApiLimits& limits) {
  nlohmann::json overrides = nlohmann::json::object();
  for (const Override& o : point) overrides[o.pointer] = o.value;
  plan.overrides.push_back(std::move(overrides));
  if (from >= 0) {
    plan.solves.emplace_back();  // AdvanceSweep submits it once its neighbour has ended
    return;
  }
  SubmitRequest solve;
  solve.kind = JobKind::kSolve;
  solve.model = problem.model->name();
  solve.request = problem.source;
  solve.request_hash = CanonicalHash(solve.request);
  solve.max_attempts = limits.max_attempts;
  plan.solves.push_back(std::move(solve));
}

}  // namespace

SweepPlan PlanSweep(const nlohmann::json& body, const ApiLimits& limits) {
  JsonObjectReader reader(body, "");
  const nlohmann::json& base = reader.RequiredChild("base");
  if (!base.is_object()) throw InputError("/base", "must be a problem object (got " + JsonTypeName(base) + ")");
  const nlohmann::json* grid = reader.Child("grid");
  const nlohmann::json* list = reader.Child("points");
  if ((grid == nullptr) == (list == nullptr)) {
    throw InputError(grid ? "/points" : "", grid ? "cannot be given with /grid" : "needs /grid or /points");
  }
  const SimulationRequest simulation = ReadSweepSimulation(reader.Child("simulation"), limits);
  const nlohmann::json* along = ReadWarmStart(reader, grid);
  reader.Finish();
  SweepPlan plan;
  plan.request = body;
  plan.request["simulation"] = SimulationRequestJson(simulation);

  const auto points = grid ? GridPoints(base, *grid) : ListPoints(base, *list);
  if (along) RequireGridAxis(*grid, *along);
  const std::vector<int> from = WarmStartNeighbours(plan.request);
  std::vector<Problem> problems;
  for (std::size_t i = 0; i < points.size(); ++i) {
    problems.push_back(PointProblem(base, points[i], i, limits));
    if (from[i] >= 0) RequireWarmStartable(problems[i], problems[from[i]], i, from[i]);
    if (simulation.terrain_low) {
      RequireWithinModelTerrain(problems[i], *simulation.terrain_low, *simulation.terrain_high, "/simulation/terrain");
    }
    PlanPoint(plan, problems[i], points[i], from[i], limits);
  }
  return plan;
}

std::vector<int> WarmStartNeighbours(const nlohmann::json& request) {
  const nlohmann::json* grid = request.contains("grid") ? &request["grid"] : nullptr;
  std::size_t count = grid ? 1 : request.at("points").size();
  if (grid) {
    for (const nlohmann::json& axis : *grid) count *= axis.at("values").size();
  }
  std::vector<int> from(count, -1);
  if (!grid || !request.contains("warm_start")) return from;
  const nlohmann::json& along = request["warm_start"].at("along");
  // The last axis varies fastest: an axis's stride is the product of the later axes' sizes.
  std::size_t stride = 1, size = 0;
  for (std::size_t a = grid->size(); a-- > 0;) {
    size = (*grid)[a].at("values").size();
    if ((*grid)[a].at("pointer") == along) break;
    stride *= size;
  }
  for (std::size_t p = 0; p < count; ++p) {
    if ((p / stride) % size > 0) from[p] = static_cast<int>(p - stride);
  }
  return from;
}

namespace {

// The point's problem started from its neighbour's result, or left cold when that cycle cannot
// start it (a new sample's impact beyond the old tape, say).
nlohmann::json StartedFrom(nlohmann::json problem, const nlohmann::json& result) {
  nlohmann::json warm;
  try {
    warm = WithWarmStart(problem, result);
    const Problem parsed = ParseProblem(warm);
    CycleLayout layout;
    Multipliers multipliers;
    ResultInitialGuess(parsed, parsed.initial_guess.result, &layout, &multipliers);
  } catch (const std::exception&) {
    return problem;
  }
  return warm;
}

// A point that waits for its neighbour: once the neighbour's solve has ended, the point's own,
// from the neighbour's result if it succeeded and can start it, and from the base's initial guess
// otherwise.
void SubmitWaitingSolve(JobStore& store, const SweepRecord& sweep, int neighbour, SweepPoint& point) {
  if (neighbour < 0 || neighbour >= static_cast<int>(sweep.points.size())) return;
  const SweepPoint& before = sweep.points[neighbour];
  if (before.solve_id.empty()) return;
  const std::optional<JobRecord> job = store.Get(before.solve_id);
  if (job && !IsFinal(job->state)) return;
  nlohmann::json problem = ApplyOverrides(sweep.request.at("base"), point.overrides);
  if (job && job->state == JobState::kSucceeded) {
    if (const std::optional<nlohmann::json> result = store.Result(job->id)) {
      problem = StartedFrom(std::move(problem), *result);
    }
  }
  SubmitRequest solve;
  solve.kind = JobKind::kSolve;
  solve.model = ParseProblem(problem).model->name();
  solve.parent_id = sweep.id;
  solve.request = std::move(problem);
  solve.request_hash = CanonicalHash(solve.request);
  if (job) solve.max_attempts = job->max_attempts;
  // One solve per point, whoever advances the sweep and however often.
  solve.idempotency_key = "sweep-" + sweep.id + "-solve-" + std::to_string(point.index);
  try {
    const SubmitResult submitted = store.Submit(solve, 0);  // the sweep was accepted whole
    store.SetSweepSolve(sweep.id, point.index, submitted.job.id);
    point.solve_id = submitted.job.id;
  } catch (const StoreConflict&) {
    // CancelSweep took the key first (its cancelled placeholder has the cold body): use that.
    const std::optional<SweepRecord> now = store.GetSweep(sweep.id);
    if (now) point.solve_id = now->points.at(point.index).solve_id;
  }
}

// The simulation AdvanceSweep submits for a point whose solve succeeded.
SubmitRequest PointSimulation(const SweepRecord& sweep, const SweepPoint& point, const JobRecord& solve) {
  SubmitRequest simulation;
  simulation.kind = JobKind::kSimulation;
  simulation.model = solve.model;
  simulation.parent_id = solve.id;
  simulation.request = sweep.request.at("simulation");  // PlanSweep filled in the defaults
  simulation.request["solve_id"] = solve.id;
  // One simulation per point, whoever advances the sweep and however often.
  simulation.idempotency_key = "sweep-" + sweep.id + "-point-" + std::to_string(point.index);
  simulation.request_hash = CanonicalHash(simulation.request);
  return simulation;
}

}  // namespace

SweepRecord AdvanceSweep(JobStore& store, const SweepRecord& sweep) {
  SweepRecord advanced = sweep;
  const std::vector<int> from = WarmStartNeighbours(sweep.request);
  for (SweepPoint& point : advanced.points) {
    if (point.solve_id.empty()) SubmitWaitingSolve(store, advanced, from.at(point.index), point);
    if (point.solve_id.empty() || !point.simulation_id.empty()) continue;
    const std::optional<JobRecord> solve = store.Get(point.solve_id);
    if (!solve || solve->state != JobState::kSucceeded) continue;
    // Follow-ups of accepted points are not refused by the queue limit.
    const SubmitResult submitted = store.Submit(PointSimulation(advanced, point, *solve), 0);
    store.SetSweepSimulation(sweep.id, point.index, submitted.job.id);
    point.simulation_id = submitted.job.id;
  }
  return advanced;
}

SweepRecord CancelSweep(JobStore& store, const SweepRecord& sweep) {
  SweepRecord cancelled = sweep;
  for (SweepPoint& point : cancelled.points) {
    if (point.solve_id.empty()) {
      // A point waiting for its neighbour: hold its place with a cancelled solve, so that nothing
      // submits it later (same key as SubmitWaitingSolve, with the cold body).
      SubmitRequest solve;
      solve.kind = JobKind::kSolve;
      solve.parent_id = sweep.id;
      solve.request = ApplyOverrides(sweep.request.at("base"), point.overrides);
      solve.model = ParseProblem(solve.request).model->name();
      solve.request_hash = CanonicalHash(solve.request);
      solve.idempotency_key = "sweep-" + sweep.id + "-solve-" + std::to_string(point.index);
      try {
        const SubmitResult submitted = store.Submit(solve, 0);
        store.SetSweepSolve(sweep.id, point.index, submitted.job.id);
        point.solve_id = submitted.job.id;
      } catch (const StoreConflict&) {
        // Its neighbour ended meanwhile and the point was submitted: cancel that one.
        const std::optional<SweepRecord> now = store.GetSweep(sweep.id);
        if (now) point.solve_id = now->points.at(point.index).solve_id;
      }
    }
    if (point.solve_id.empty()) continue;
    store.RequestCancel(point.solve_id);
    if (point.simulation_id.empty()) {
      // A succeeded point not yet walked: its simulation, cancelled before it runs.
      const std::optional<JobRecord> solve = store.Get(point.solve_id);
      if (solve && solve->state == JobState::kSucceeded) {
        const SubmitResult submitted = store.Submit(PointSimulation(sweep, point, *solve), 0);
        store.SetSweepSimulation(sweep.id, point.index, submitted.job.id);
        point.simulation_id = submitted.job.id;
      }
    }
    if (!point.simulation_id.empty()) store.RequestCancel(point.simulation_id);
  }
  return cancelled;
}

namespace {

struct PointView {
  std::string state;  // queued, solving, simulating, succeeded, unverified, failed, cancelled
  std::optional<JobRecord> solve, simulation;
};

PointView ViewPoint(JobStore& store, const SweepPoint& point) {
  PointView view;
  if (point.solve_id.empty()) {
    view.state = "queued";  // waiting for the neighbour it starts from
    return view;
  }
  view.solve = store.Get(point.solve_id);
  if (!point.simulation_id.empty()) view.simulation = store.Get(point.simulation_id);
  if (!view.solve) {
    view.state = "cancelled";  // its solve was deleted
  } else if (view.solve->state == JobState::kQueued) {
    view.state = "queued";
  } else if (view.solve->state == JobState::kRunning) {
    view.state = "solving";
  } else if (view.solve->state != JobState::kSucceeded) {
    view.state = ToString(view.solve->state);
  } else if (!view.simulation || !IsFinal(view.simulation->state)) {
    view.state = "simulating";
  } else if (view.simulation->state == JobState::kSucceeded && view.solve->verdict.is_object() &&
             view.solve->verdict.value("status", "") == "unverified") {
    view.state = "unverified";  // walked, from a solve that converged but failed a check
  } else {
    view.state = ToString(view.simulation->state);
  }
  return view;
}

}  // namespace

nlohmann::json SweepStatusJson(JobStore& store, const SweepRecord& sweep) {
  std::map<std::string, int> counts = {{"queued", 0},     {"solving", 0}, {"simulating", 0}, {"succeeded", 0},
                                       {"unverified", 0}, {"failed", 0},  {"cancelled", 0}};
  for (const SweepPoint& point : sweep.points) ++counts[ViewPoint(store, point).state];
  const int open = counts["queued"] + counts["solving"] + counts["simulating"];
  const int n = static_cast<int>(sweep.points.size());
  std::string state;
  if (open > 0) {
    state = "running";
  } else if (counts["succeeded"] == n) {
    state = "succeeded";
  } else if (counts["failed"] > 0) {
    state = counts["succeeded"] + counts["unverified"] > 0 ? "partly_failed" : "failed";
  } else if (counts["succeeded"] + counts["unverified"] == n) {
    state = "unverified";
  } else {
    state = "cancelled";  // nothing failed: some points (or all) were cancelled
  }
  const std::string self = "/api/v1/sweeps/" + sweep.id;
  return {{"id", sweep.id},
          {"state", state},
          {"created_at", sweep.created_at},
          {"point_count", sweep.points.size()},
          {"counts", counts},
          {"links", {{"self", self}, {"result", self + "/result"}}}};
}

nlohmann::json SweepTableJson(JobStore& store, const SweepRecord& sweep) {
  const std::vector<int> from = WarmStartNeighbours(sweep.request);
  const auto id_or_null = [](const std::string& id) { return id.empty() ? nlohmann::json(nullptr) : nlohmann::json(id); };
  std::vector<PointView> views;
  for (const SweepPoint& point : sweep.points) views.push_back(ViewPoint(store, point));
  nlohmann::json rows = nlohmann::json::array();
  bool complete = true;
  for (const SweepPoint& point : sweep.points) {
    const PointView& view = views.at(point.index);
    nlohmann::json row = {{"point", point.index},       {"overrides", point.overrides},
                          {"state", view.state},        {"solve_id", id_or_null(point.solve_id)},
                          {"simulation_id", id_or_null(point.simulation_id)},
                          {"objective", nullptr},       {"mean_steps", nullptr},
                          {"survival", nullptr},        {"iterations", nullptr},
                          {"solve_seconds", nullptr},   {"warm_start_from", nullptr},
                          {"reason", nullptr}};
    if (view.solve) {
      if (view.solve->objective_value) row["objective"] = *view.solve->objective_value;
      if (IsFinal(view.solve->state) && view.solve->progress_iteration) row["iterations"] = *view.solve->progress_iteration;
      if (view.solve->finished_at > 0) row["solve_seconds"] = view.solve->finished_at - view.solve->started_at;
      // Submitted from the neighbour's result when the neighbour had succeeded and its result
      // could start the point (the request is then not the point's cold problem).
      const int neighbour = from.at(point.index);
      const std::optional<JobRecord>* before = neighbour >= 0 ? &views.at(neighbour).solve : nullptr;
      if (before && *before && (*before)->state == JobState::kSucceeded &&
          view.solve->request != ApplyOverrides(sweep.request.at("base"), point.overrides)) {
        row["warm_start_from"] = neighbour;
      }
    }
    // Why a point failed or was cancelled: its solve's reason, else its simulation's.
    if ((view.state == "failed" || view.state == "cancelled") && view.solve) {
      const JobRecord& ended = view.solve->state == JobState::kSucceeded && view.simulation ? *view.simulation : *view.solve;
      if (!ended.error.empty()) row["reason"] = ended.error;
    } else if (view.state == "cancelled") {
      row["reason"] = "its solve was deleted";
    } else if (view.state == "unverified") {
      row["reason"] = view.solve->verdict.value("explanation", nlohmann::json(nullptr));
    }
    if (view.simulation && view.simulation->state == JobState::kSucceeded) {
      if (const auto result = store.Result(view.simulation->id)) {
        row["mean_steps"] = result->value("mean_steps", 0.0);
        const int walkers = result->value("walker_count", 0);
        row["survival"] = walkers > 0 ? result->value("survivors", 0) / static_cast<double>(walkers) : 0.0;
      }
    }
    complete = complete && (view.state == "succeeded" || view.state == "unverified" || view.state == "failed" ||
                            view.state == "cancelled");
    rows.push_back(std::move(row));
  }
  return {{"id", sweep.id},
          {"complete", complete},
          {"columns", {"point", "overrides", "state", "objective", "mean_steps", "survival", "iterations",
                       "solve_seconds", "warm_start_from", "reason"}},
          {"rows", rows}};
}

}  // namespace rlc

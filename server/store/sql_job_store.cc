#include "server/store/sql_job_store.h"

#include <algorithm>
#include <utility>

#include "server/store/store_detail.h"

namespace rlc {
namespace {

using store_detail::DecodeCursor;
using store_detail::Dump;
using store_detail::EncodeCursor;
using store_detail::NewJobId;
using store_detail::ParseStoredJson;
using store_detail::SqlDatabase;
using store_detail::SqlParams;
using store_detail::SqlResult;
using store_detail::ThrowCorrupt;
using store_detail::WriteTransaction;

// The columns ReadJob expects, in this order.
constexpr const char* kJobColumns =
    "id, kind, state, model, parent_id, request, attempts, max_attempts, worker, "
    "lease_expires_at, created_at, started_at, finished_at, cancel_requested, error, "
    "objective_value, solver_status, progress_iteration, progress_objective, progress_violation, "
    "progress_elapsed, verdict";

std::string JobSelect(const std::string& where) { return std::string("SELECT ") + kJobColumns + " FROM jobs " + where; }

JobRecord ReadJob(const SqlResult& rows, int row) {
  JobRecord job;
  job.id = rows.Text(row, 0);
  const auto kind = ParseJobKind(rows.Text(row, 1));
  const auto state = ParseJobState(rows.Text(row, 2));
  if (!kind || !state) ThrowCorrupt("job " + job.id + " has an unknown kind or state");
  job.kind = *kind;
  job.state = *state;
  job.model = rows.Text(row, 3);
  job.parent_id = rows.Text(row, 4);
  job.request = ParseStoredJson(rows.Text(row, 5), "request of job " + job.id);
  job.attempts = static_cast<int>(rows.Integer(row, 6));
  job.max_attempts = static_cast<int>(rows.Integer(row, 7));
  job.worker = rows.Text(row, 8);
  job.lease_expires_at = rows.Real(row, 9);
  job.created_at = rows.Real(row, 10);
  job.started_at = rows.Real(row, 11);
  job.finished_at = rows.Real(row, 12);
  job.cancel_requested = rows.Bool(row, 13);
  job.error = rows.Text(row, 14);
  job.objective_value = rows.OptionalReal(row, 15);
  job.solver_status = rows.Text(row, 16);
  if (!rows.IsNull(row, 17)) job.progress_iteration = static_cast<int>(rows.Integer(row, 17));
  job.progress_objective = rows.OptionalReal(row, 18);
  job.progress_violation = rows.OptionalReal(row, 19);
  job.progress_elapsed = rows.OptionalReal(row, 20);
  if (!rows.Text(row, 21).empty()) job.verdict = ParseStoredJson(rows.Text(row, 21), "verdict of job " + job.id);
  return job;
}

std::int64_t CountQueuedIn(SqlDatabase& db) {
  return db.Run("SELECT COUNT(*) FROM jobs WHERE state = 'queued'").Integer(0, 0);
}

// A fresh id for `table`: a collision of 64 random bits is all but impossible; never reuse one
// anyway.
std::string FreshId(SqlDatabase& db, const std::string& table) {
  for (;;) {
    std::string id = NewJobId();
    SqlParams p;
    if (db.Run("SELECT 1 FROM " + table + " WHERE id = " + p.Text(id), p).Rows() == 0) return id;
  }
}

// What lease recovery does to a running job whose lease expired, in this order: cancelled if
// that was requested, failed when its attempts are used up, queued again otherwise. Each
// statement returns (id, what happened) for the job's log.
struct Recovery {
  const char* set_and_where;  // after "UPDATE jobs SET ", before " AND state = 'running' ..."
  const char* outcome;        // the log's words, an SQL expression
  bool queues;                // the job goes back to the queue
};
constexpr Recovery kRecoveries[] = {
    {"state = 'cancelled', finished_at = $1, lease_expires_at = 0, error = 'cancelled on request' "
     "WHERE cancel_requested",
     "'cancelled as requested'", false},
    {"state = 'failed', finished_at = $1, lease_expires_at = 0, "
     "error = 'lease expired after ' || attempts || "
     "CASE WHEN attempts = 1 THEN ' attempt' ELSE ' attempts' END || ' (worker died?)' "
     "WHERE attempts >= max_attempts",
     "'failed: ' || error", false},
    {"state = 'queued', worker = '', started_at = 0, lease_expires_at = 0 WHERE TRUE",
     "'queued again after attempt ' || attempts || ' of ' || max_attempts", true},
};

}  // namespace

std::optional<JobRecord> SqlJobStore::GetLocked(SqlDatabase& db, const std::string& id) {
  SqlParams p;
  const SqlResult rows = db.Run(JobSelect("WHERE id = " + p.Text(id)), p);
  if (rows.Rows() == 0) return std::nullopt;
  return ReadJob(rows, 0);
}

std::optional<JobRecord> SqlJobStore::Get(const std::string& id) {
  std::lock_guard lock(mutex_);
  return GetLocked(Db(), id);
}

void SqlJobStore::RequireQueueRoom(SqlDatabase& db, const SubmitRequest& request, std::int64_t jobs, int max_queued) {
  const std::int64_t queued = CountQueuedIn(db);
  if (queued + jobs > max_queued) {
    throw StoreFull(jobs == 1 ? "the queue is full: " + std::to_string(queued) + " jobs queued (limit " +
                                    std::to_string(max_queued) + ")"
                              : "the queue cannot take " + std::to_string(jobs) + " more jobs: " +
                                    std::to_string(queued) + " queued (limit " + std::to_string(max_queued) + ")");
  }
  if (request.client.empty() || request.max_queued_per_client <= 0) return;
  SqlParams p;
  const std::int64_t mine =
      db.Run("SELECT COUNT(*) FROM jobs WHERE client = " + p.Text(request.client) + " AND state = 'queued'", p)
          .Integer(0, 0);
  if (mine + jobs > request.max_queued_per_client) {
    throw StoreFull("this client has " + std::to_string(mine) + " jobs queued, and may have " +
                    std::to_string(request.max_queued_per_client) + " (" + std::to_string(jobs) +
                    (jobs == 1 ? " more was asked for)" : " more were asked for)"));
  }
}

SubmitResult SqlJobStore::Submit(const SubmitRequest& request, int max_queued) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  WriteTransaction transaction(db);
  db.SerializeSubmissions();
  SubmitResult result = SubmitLocked(db, request, max_queued);
  transaction.Commit();
  return result;
}

SubmitResult SqlJobStore::SubmitLocked(SqlDatabase& db, const SubmitRequest& request, int max_queued) {
  if (!request.idempotency_key.empty()) {
    SqlParams p;
    const SqlResult existing =
        db.Run("SELECT id, request_hash, kind FROM jobs WHERE idempotency_key = " + p.Text(request.idempotency_key), p);
    if (existing.Rows() > 0) {
      if (existing.Text(0, 1) != request.request_hash || existing.Text(0, 2) != ToString(request.kind)) {
        throw StoreConflict("idempotency key '" + request.idempotency_key + "' was already used with a different request");
      }
      auto job = GetLocked(db, existing.Text(0, 0));
      if (!job) ThrowCorrupt("idempotent job vanished");
      return {std::move(*job), false};
    }
  }
  if (max_queued > 0) RequireQueueRoom(db, request, 1, max_queued);
  db.RequireRoomForNewJobs();
  const std::string id = FreshId(db, "jobs");
  SqlParams p;
  const std::string values = p.Text(id) + ", " + p.Text(ToString(request.kind)) + ", 'queued', " + p.Text(request.model) +
                             ", " + p.Text(request.parent_id) + ", " + p.Text(Dump(request.request)) + ", " +
                             p.TextOrNull(request.idempotency_key) + ", " + p.Text(request.request_hash) + ", " +
                             p.Integer(std::max(1, request.max_attempts)) + ", " + p.Text(request.client) + ", " +
                             db.Now(p);
  const SqlResult inserted = db.Run(
      "INSERT INTO jobs (id, kind, state, model, parent_id, request, idempotency_key, request_hash, max_attempts, "
      "client, created_at) VALUES (" + values + ") RETURNING " + kJobColumns,
      p);
  JobRecord job = ReadJob(inserted, 0);
  db.AnnounceQueued();
  return {std::move(job), true};
}

SweepRecord SqlJobStore::CreateSweep(const nlohmann::json& request, const std::vector<nlohmann::json>& overrides,
                                     const std::vector<std::optional<SubmitRequest>>& solves, int max_queued) {
  if (overrides.size() != solves.size()) throw std::invalid_argument("one override set per solve");
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  WriteTransaction transaction(db);
  db.SerializeSubmissions();
  if (max_queued > 0) {
    // Every point counts, also one that waits for its neighbour; the client is the points'.
    const auto first = std::find_if(solves.begin(), solves.end(), [](const auto& s) { return s.has_value(); });
    RequireQueueRoom(db, first != solves.end() ? **first : SubmitRequest{}, static_cast<std::int64_t>(solves.size()),
                     max_queued);
  }
  db.RequireRoomForNewJobs();
  SweepRecord sweep;
  sweep.id = FreshId(db, "sweeps");
  sweep.request = request;
  SqlParams p;
  sweep.created_at = db.Run("INSERT INTO sweeps (id, request, created_at) VALUES (" + p.Text(sweep.id) + ", " +
                                p.Text(Dump(request)) + ", " + db.Now(p) + ") RETURNING created_at",
                            p)
                         .Real(0, 0);
  for (std::size_t i = 0; i < solves.size(); ++i) {
    std::string solve_id;  // "" for a point that waits for its neighbour
    if (solves[i]) {
      SubmitRequest solve = *solves[i];
      solve.parent_id = sweep.id;
      solve_id = SubmitLocked(db, solve, 0).job.id;
    }
    SqlParams q;
    db.Run("INSERT INTO sweep_points (sweep_id, point, overrides, solve_id) VALUES (" + q.Text(sweep.id) + ", " +
               q.Integer(static_cast<std::int64_t>(i)) + ", " + q.Text(Dump(overrides[i])) + ", " + q.Text(solve_id) + ")",
           q);
    sweep.points.push_back({static_cast<int>(i), overrides[i], solve_id, ""});
  }
  transaction.Commit();
  return sweep;
}

std::optional<SweepRecord> SqlJobStore::GetSweep(const std::string& id) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  SqlParams p;
  const SqlResult head = db.Run("SELECT request, created_at FROM sweeps WHERE id = " + p.Text(id), p);
  if (head.Rows() == 0) return std::nullopt;
  SweepRecord sweep;
  sweep.id = id;
  sweep.request = ParseStoredJson(head.Text(0, 0), "request of sweep " + id);
  sweep.created_at = head.Real(0, 1);
  SqlParams q;
  const SqlResult points = db.Run(
      "SELECT point, overrides, solve_id, simulation_id FROM sweep_points WHERE sweep_id = " + q.Text(id) +
          " ORDER BY point",
      q);
  for (int row = 0; row < points.Rows(); ++row) {
    sweep.points.push_back({static_cast<int>(points.Integer(row, 0)),
                            ParseStoredJson(points.Text(row, 1), "overrides of sweep " + id), points.Text(row, 2),
                            points.Text(row, 3)});
  }
  return sweep;
}

bool SqlJobStore::SetSweepSolve(const std::string& sweep_id, int point, const std::string& solve_id) {
  return SetSweepPointJob("solve_id", sweep_id, point, solve_id);
}

bool SqlJobStore::SetSweepSimulation(const std::string& sweep_id, int point, const std::string& simulation_id) {
  return SetSweepPointJob("simulation_id", sweep_id, point, simulation_id);
}

bool SqlJobStore::SetSweepPointJob(const char* column, const std::string& sweep_id, int point,
                                   const std::string& job_id) {
  std::lock_guard lock(mutex_);
  const std::string c = column;  // one of two names of ours, never a client's text
  SqlParams p;
  const std::string set = "UPDATE sweep_points SET " + c + " = " + p.Text(job_id);
  return Db().Run(set + " WHERE sweep_id = " + p.Text(sweep_id) + " AND point = " + p.Integer(point) + " AND " + c +
                      " = ''",
                  p)
             .Affected() == 1;
}

ListPage SqlJobStore::List(const ListFilter& filter) {
  const int limit = std::clamp(filter.limit, 1, kMaxListLimit);
  std::optional<std::pair<double, std::string>> after;
  if (!filter.cursor.empty()) after = DecodeCursor(filter.cursor);
  // Only the conditions in use, so that the planner can pick an index; all values are bound.
  SqlParams p;
  std::string where = "WHERE TRUE";
  if (filter.state) where += " AND state = " + p.Text(ToString(*filter.state));
  if (!filter.model.empty()) where += " AND model = " + p.Text(filter.model);
  if (filter.kind) where += " AND kind = " + p.Text(ToString(*filter.kind));
  if (!filter.parent_id.empty()) where += " AND parent_id = " + p.Text(filter.parent_id);
  if (after) where += " AND (created_at, id) < (" + p.Real(after->first) + ", " + p.Text(after->second) + ")";
  // One more than asked for tells whether another page follows.
  where += " ORDER BY created_at DESC, id DESC LIMIT " + p.Integer(limit + 1);

  std::lock_guard lock(mutex_);
  const SqlResult rows = Db().Run(JobSelect(where), p);
  ListPage page;
  for (int row = 0; row < rows.Rows(); ++row) {
    if (static_cast<int>(page.jobs.size()) == limit) {
      const JobRecord& last = page.jobs.back();
      page.next_cursor = EncodeCursor(last.created_at, last.id);
      break;
    }
    page.jobs.push_back(ReadJob(rows, row));
  }
  return page;
}

std::optional<JobRecord> SqlJobStore::Claim(const std::string& worker, double lease_seconds) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  WriteTransaction transaction(db);
  db.RequireRoomForNewJobs();  // a job started now could store neither its progress nor its result
  SqlParams p;
  const std::string now = db.Now(p);
  const SqlResult claimed = db.Run(
      "UPDATE jobs SET state = 'running', attempts = attempts + 1, worker = " + p.Text(worker) + ", started_at = " +
          now + ", lease_expires_at = " + now + " + " + p.Real(lease_seconds) +
          ", progress_iteration = NULL, progress_objective = NULL, progress_violation = NULL, progress_elapsed = NULL "
          "WHERE id = (SELECT id FROM jobs WHERE state = 'queued' ORDER BY created_at, " +
          std::string(db.InsertionOrder()) + " LIMIT 1" + std::string(db.SkipLocked()) + ") RETURNING " + kJobColumns,
      p);
  if (claimed.Rows() == 0) {
    transaction.Commit();
    return std::nullopt;
  }
  JobRecord job = ReadJob(claimed, 0);
  SqlParams q;
  db.Run("DELETE FROM progress WHERE job_id = " + q.Text(job.id), q);  // from an earlier attempt
  transaction.Commit();
  return job;
}

bool SqlJobStore::ExtendLease(const std::string& id, const std::string& worker, double lease_seconds) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  SqlParams p;
  const std::string lease = db.Now(p) + " + " + p.Real(lease_seconds);
  return db.Run("UPDATE jobs SET lease_expires_at = " + lease + " WHERE id = " + p.Text(id) + " AND worker = " +
                    p.Text(worker) + " AND state = 'running'",
                p)
             .Affected() == 1;
}

bool SqlJobStore::AppendProgress(const std::string& id, const std::string& worker, const ProgressPoint& point) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  WriteTransaction transaction(db);
  SqlParams p;
  const std::string set = "progress_iteration = " + p.Integer(point.iteration) + ", progress_objective = " +
                          p.Real(point.objective) + ", progress_violation = " + p.Real(point.violation) +
                          ", progress_elapsed = " + p.Real(point.elapsed_seconds);
  if (db.Run("UPDATE jobs SET " + set + " WHERE id = " + p.Text(id) + " AND worker = " + p.Text(worker) +
                 " AND state = 'running'",
             p)
          .Affected() != 1) {
    return false;  // rolled back (nothing was changed anyway)
  }
  SqlParams q;
  db.Run("INSERT INTO progress (job_id, iteration, objective, violation, elapsed) VALUES (" + q.Text(id) + ", " +
             q.Integer(point.iteration) + ", " + q.Real(point.objective) + ", " + q.Real(point.violation) + ", " +
             q.Real(point.elapsed_seconds) + ")",
         q);
  transaction.Commit();
  return true;
}

std::vector<ProgressPoint> SqlJobStore::Progress(const std::string& id) {
  std::lock_guard lock(mutex_);
  SqlParams p;
  const SqlResult rows = Db().Run(
      "SELECT iteration, objective, violation, elapsed FROM progress WHERE job_id = " + p.Text(id) + " ORDER BY seq", p);
  std::vector<ProgressPoint> points;
  for (int row = 0; row < rows.Rows(); ++row) {
    points.push_back({static_cast<int>(rows.Integer(row, 0)), rows.Real(row, 1), rows.Real(row, 2), rows.Real(row, 3)});
  }
  return points;
}

void SqlJobStore::AppendLog(const std::string& id, const std::string& text) {
  if (text.empty()) return;
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  SqlParams p;
  const std::string job = p.Text(id);
  db.Run("INSERT INTO logs (job_id, at, text) SELECT " + job + ", " + db.Now(p) + ", " + p.Text(text) +
             " WHERE EXISTS (SELECT 1 FROM jobs WHERE id = " + job + ")",
         p);
}

std::string SqlJobStore::Log(const std::string& id) {
  std::lock_guard lock(mutex_);
  SqlParams p;
  const SqlResult rows = Db().Run("SELECT text FROM logs WHERE job_id = " + p.Text(id) + " ORDER BY seq", p);
  std::string log;
  for (int row = 0; row < rows.Rows(); ++row) log += rows.Text(row, 0);
  return log;
}

bool SqlJobStore::Complete(const std::string& id, const std::string& worker, const nlohmann::json& result,
                           std::optional<double> objective_value, const std::string& solver_status,
                           const nlohmann::json& verdict) {
  const std::string body = Dump(result);  // before taking the lock: results can be large
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  WriteTransaction transaction(db);
  SqlParams p;
  const std::string set = "state = 'succeeded', finished_at = " + db.Now(p) +
                          ", lease_expires_at = 0, objective_value = " + p.OptionalReal(objective_value) +
                          ", solver_status = " + p.Text(solver_status) +
                          ", verdict = " + p.Text(verdict.is_null() ? "" : Dump(verdict)) + ", error = ''";
  if (db.Run("UPDATE jobs SET " + set + " WHERE id = " + p.Text(id) + " AND worker = " + p.Text(worker) +
                 " AND state = 'running'",
             p)
          .Affected() != 1) {
    return false;
  }
  SqlParams q;
  db.Run("INSERT INTO results (job_id, body) VALUES (" + q.Text(id) + ", " + q.Text(body) +
             ") ON CONFLICT (job_id) DO UPDATE SET body = excluded.body",
         q);
  transaction.Commit();
  return true;
}

bool SqlJobStore::Fail(const std::string& id, const std::string& worker, const std::string& error) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  SqlParams p;
  const std::string set = "state = 'failed', finished_at = " + db.Now(p) + ", lease_expires_at = 0, error = " + p.Text(error);
  return db.Run("UPDATE jobs SET " + set + " WHERE id = " + p.Text(id) + " AND worker = " + p.Text(worker) +
                    " AND state = 'running'",
                p)
             .Affected() == 1;
}

bool SqlJobStore::RequestCancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  WriteTransaction transaction(db);
  SqlParams p;
  bool changed = db.Run("UPDATE jobs SET state = 'cancelled', cancel_requested = TRUE, finished_at = " + db.Now(p) +
                            ", error = 'cancelled before it started' WHERE id = " + p.Text(id) + " AND state = 'queued'",
                        p)
                     .Affected() == 1;
  if (!changed) {
    SqlParams q;
    changed = db.Run("UPDATE jobs SET cancel_requested = TRUE WHERE id = " + q.Text(id) + " AND state = 'running'", q)
                  .Affected() == 1;
  }
  transaction.Commit();
  return changed;
}

bool SqlJobStore::MarkCancelled(const std::string& id, const std::string& worker) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  SqlParams p;
  const std::string set = "state = 'cancelled', finished_at = " + db.Now(p) +
                          ", lease_expires_at = 0, error = CASE WHEN cancel_requested THEN 'cancelled on request' "
                          "ELSE 'cancelled by the worker' END";
  return db.Run("UPDATE jobs SET " + set + " WHERE id = " + p.Text(id) + " AND worker = " + p.Text(worker) +
                    " AND state = 'running'",
                p)
             .Affected() == 1;
}

bool SqlJobStore::Release(const std::string& id, const std::string& worker) {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  WriteTransaction transaction(db);
  // A job whose cancel was requested is not run again: it becomes cancelled. Otherwise it goes
  // back to the queue with its attempt given back.
  SqlParams p;
  const std::string set =
      "state = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'queued' END, "
      "attempts = CASE WHEN cancel_requested THEN attempts WHEN attempts > 0 THEN attempts - 1 ELSE 0 END, "
      "worker = CASE WHEN cancel_requested THEN worker ELSE '' END, "
      "started_at = CASE WHEN cancel_requested THEN started_at ELSE 0 END, "
      "finished_at = CASE WHEN cancel_requested THEN " + db.Now(p) + " ELSE 0 END, "
      "error = CASE WHEN cancel_requested THEN 'cancelled on request' ELSE error END, lease_expires_at = 0";
  const SqlResult released = db.Run("UPDATE jobs SET " + set + " WHERE id = " + p.Text(id) + " AND worker = " +
                                        p.Text(worker) + " AND state = 'running' RETURNING state",
                                    p);
  if (released.Rows() != 1) return false;
  if (released.Text(0, 0) == "queued") db.AnnounceQueued();
  transaction.Commit();
  return true;
}

bool SqlJobStore::Delete(const std::string& id) {
  std::lock_guard lock(mutex_);
  // Progress, logs and the result go with the row (ON DELETE CASCADE).
  SqlParams p;
  return Db().Run("DELETE FROM jobs WHERE id = " + p.Text(id) + " AND state <> 'running'", p).Affected() == 1;
}

int SqlJobStore::RecoverExpiredLeases() {
  std::lock_guard lock(mutex_);
  SqlDatabase& db = Db();
  WriteTransaction transaction(db);
  // One recovering process at a time (the others have nothing left to do).
  if (!db.TakeRecoveryTurn()) {
    transaction.Commit();
    return 0;
  }
  const double now = db.CurrentTime();  // one instant for the whole recovery
  std::vector<std::pair<std::string, std::string>> expired;  // (id, worker)
  {
    SqlParams p;
    const SqlResult rows = db.Run("SELECT id, worker FROM jobs WHERE state = 'running' AND lease_expires_at < " +
                                      p.Real(now) + std::string(db.ForUpdate()),
                                  p);
    for (int row = 0; row < rows.Rows(); ++row) expired.emplace_back(rows.Text(row, 0), rows.Text(row, 1));
  }
  if (expired.empty()) {
    transaction.Commit();
    return 0;
  }
  std::vector<std::pair<std::string, std::string>> outcomes;  // (id, what happened)
  bool queued = false;
  for (const Recovery& recovery : kRecoveries) {
    SqlParams p;
    p.Real(now);  // $1 in set_and_where
    const SqlResult rows = db.Run(std::string("UPDATE jobs SET ") + recovery.set_and_where +
                                      " AND state = 'running' AND lease_expires_at < $1 RETURNING id, " + recovery.outcome,
                                  p);
    for (int row = 0; row < rows.Rows(); ++row) outcomes.emplace_back(rows.Text(row, 0), rows.Text(row, 1));
    queued = queued || (recovery.queues && rows.Rows() > 0);
  }
  for (const auto& [id, outcome] : outcomes) {
    const std::string& job = id;  // a structured binding cannot be captured under clang 14
    const auto worker = std::find_if(expired.begin(), expired.end(), [&](const auto& e) { return e.first == job; });
    SqlParams p;
    db.Run("INSERT INTO logs (job_id, at, text) VALUES (" + p.Text(id) + ", " + p.Real(now) + ", " +
               p.Text("[job store] lease of worker '" + (worker != expired.end() ? worker->second : "") + "' expired; " +
                      outcome + "\n") +
               ")",
           p);
  }
  if (queued) db.AnnounceQueued();
  transaction.Commit();
  return static_cast<int>(outcomes.size());
}

std::optional<nlohmann::json> SqlJobStore::Result(const std::string& id) {
  std::string body;
  {
    std::lock_guard lock(mutex_);
    SqlParams p;
    const SqlResult rows = Db().Run("SELECT body FROM results WHERE job_id = " + p.Text(id), p);
    if (rows.Rows() == 0) return std::nullopt;
    body = rows.Text(0, 0);
  }
  return ParseStoredJson(body, "result of job " + id);
}

int SqlJobStore::CountQueued() {
  std::lock_guard lock(mutex_);
  return static_cast<int>(CountQueuedIn(Db()));
}

}  // namespace rlc

#!/usr/bin/env bash
# HTTP load benchmark of the service (BENCHMARKS.md, section "Service").
#
#   bench/http_load.sh [RLC_BINARY] [DURATION] [WRK_THREADS] [WRK_CONNECTIONS] [WORKERS]
#   defaults:           build/release/server/rlc  10s  2  16  2
#
# Starts `rlc serve` on a free loopback port over a database in a temporary directory, submits and
# finishes one small solve (the paper's example with 20 knots and 3 terrain samples), then
#   1. the time from submit to a worker starting it, over 20 submissions made one at a time while
#      the workers are idle (each job is cancelled as soon as it started, so that the next one
#      finds the workers idle again, and each after a random pause of 0-0.5 s, so that the
#      submissions do not fall into step with the idle workers' polling every 0.25 s): as seen by
#      the client (POST sent until a status poll, every 10 ms, shows started_at) and as recorded
#      by the store (started_at - created_at);
#   2. requests per second with wrk (Debian package "wrk") of GET /healthz (the floor: no store),
#      GET /api/v1/solves/{id} (a status) and GET /api/v1/solves?limit=50 (a page of 50 jobs),
#      each for DURATION with WRK_THREADS threads and WRK_CONNECTIONS connections.
# Prints the figures and the machine. Everything it starts is stopped on exit, also on failure.
set -euo pipefail
cd "$(dirname "$0")/.."

rlc="${1:-build/release/server/rlc}"
duration="${2:-10s}"
threads="${3:-2}"
connections="${4:-16}"
workers="${5:-2}"
submissions=20

for tool in wrk curl python3; do
  command -v "$tool" >/dev/null 2>&1 || { echo "http_load: $tool is missing (apt-get install wrk curl python3)" >&2; exit 2; }
done
[ -x "$rlc" ] || { echo "http_load: no executable $rlc (build first: scripts/build.sh release)" >&2; exit 2; }

tmp="$(mktemp -d)"
server_pid=""
cleanup() {
  if [ -n "$server_pid" ] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    for _ in $(seq 1 300); do kill -0 "$server_pid" 2>/dev/null || break; sleep 0.1; done
    # The server runs in a process group of its own (setsid): whatever is left of it goes.
    kill -KILL -- "-$server_pid" 2>/dev/null || true
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT

port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
base="http://127.0.0.1:$port"
setsid "$rlc" serve --bind 127.0.0.1 --port "$port" --db "$tmp/rlc.db" --workers "$workers" \
  --static "$tmp/static" >"$tmp/serve.out" 2>"$tmp/serve.err" &
server_pid=$!
for _ in $(seq 1 200); do
  curl -fsS "$base/healthz" >/dev/null 2>&1 && break
  kill -0 "$server_pid" 2>/dev/null || { cat "$tmp/serve.err" >&2; exit 1; }
  sleep 0.05
done
curl -fsS "$base/healthz" >/dev/null

# The solve, the submit -> start measurement and the filling of the list run in one Python process
# with one kept-alive connection, so that the client's own start-up costs stay out of the figures.
python3 - "$port" examples/compass_gait_robust.json "$submissions" "$tmp" <<'EOF_PY'
import http.client, json, random, sys, time
port, example, submissions, tmp = int(sys.argv[1]), sys.argv[2], int(sys.argv[3]), sys.argv[4]
problem = json.load(open(example))
problem["transcription"]["knots"] = 20
problem["terrain"]["samples"]["count"] = 3
body = json.dumps(problem)
connection = http.client.HTTPConnection("127.0.0.1", port, timeout=60)

def request(method, path, data=None):
    connection.request(method, path, body=data, headers={"Content-Type": "application/json"})
    response = connection.getresponse()
    return response.status, json.loads(response.read() or b"null")

def submit():
    status, job = request("POST", "/api/v1/solves", body)
    assert status == 202, (status, job)
    return job["id"]

def wait_final(job_id, timeout=300):
    deadline = time.time() + timeout
    while time.time() < deadline:
        _, job = request("GET", f"/api/v1/solves/{job_id}")
        if job["state"] in ("succeeded", "failed", "cancelled"):
            return job
        time.sleep(0.05)
    raise SystemExit(f"http_load: job {job_id} did not finish")

solved = submit()
state = wait_final(solved)["state"]
if state != "succeeded":
    raise SystemExit(f"http_load: the small solve {solved} is {state}")
print(f"http_load: solve {solved} succeeded; submit -> start over {submissions} submissions", file=sys.stderr)
with open(f"{tmp}/latency.txt", "w") as out:
    random.seed(1)
    for _ in range(submissions):
        # Idle workers poll the queue every 0.25 s; a random pause keeps the submissions from
        # falling into step with their polling.
        time.sleep(random.uniform(0.0, 0.5))
        t0 = time.time()
        job_id = submit()
        while True:
            _, job = request("GET", f"/api/v1/solves/{job_id}")
            if job["started_at"] is not None:
                break
            time.sleep(0.01)
        t1 = time.time()
        out.write(f"{t0} {t1} {job['created_at']} {job['started_at']}\n")
        request("POST", f"/api/v1/solves/{job_id}/cancel", "")
        wait_final(job_id)
# At least 50 jobs for the list page: more submissions, cancelled while queued (or just started).
for _ in range(40):
    request("POST", f"/api/v1/solves/{submit()}/cancel", "")
deadline = time.time() + 120
while time.time() < deadline:
    _, ready = request("GET", "/readyz")
    _, running = request("GET", "/api/v1/solves?state=running")
    if ready["queued"] == 0 and not running["items"]:
        break
    time.sleep(0.1)
_, page = request("GET", "/api/v1/solves?limit=50")
open(f"{tmp}/solve_id", "w").write(solved)
open(f"{tmp}/listed", "w").write(str(len(page["items"])))
EOF_PY
id="$(cat "$tmp/solve_id")"
jobs_listed="$(cat "$tmp/listed")"

run_wrk() {  # run_wrk NAME URL
  echo "== wrk -t$threads -c$connections -d$duration --latency $2" >&2
  wrk -t"$threads" -c"$connections" -d"$duration" --latency "$2" | tee "$tmp/wrk_$1.txt" >&2
}
run_wrk healthz "$base/healthz"
run_wrk status "$base/api/v1/solves/$id"
run_wrk list "$base/api/v1/solves?limit=50"

python3 - "$tmp" "$jobs_listed" <<'EOF'
import re, statistics, sys
tmp, listed = sys.argv[1], sys.argv[2]
rows = [list(map(float, line.split())) for line in open(f"{tmp}/latency.txt")]
client = sorted((t1 - t0) * 1e3 for t0, t1, _, _ in rows)
store = sorted((s - c) * 1e3 for _, _, c, s in rows)
def wrk(name):
    text = open(f"{tmp}/wrk_{name}.txt").read()
    rps = re.search(r"Requests/sec:\s+([\d.]+)", text).group(1)
    lat = {p: re.search(rf"\s{p}%\s+([\d.]+\w+)", text).group(1) for p in ("50", "99")}
    errors = re.search(r"Non-2xx or 3xx responses: (\d+)", text)
    return float(rps), lat, int(errors.group(1)) if errors else 0
print("submit -> worker start over %d submissions (ms): client median %.0f (min %.0f, max %.0f); "
      "store median %.0f (min %.0f, max %.0f)" % (len(rows), statistics.median(client), client[0], client[-1],
                                                  statistics.median(store), store[0], store[-1]))
for name, what in (("healthz", "GET /healthz"), ("status", "GET /api/v1/solves/{id}"),
                   ("list", f"GET /api/v1/solves?limit=50 ({listed} items)")):
    rps, lat, errors = wrk(name)
    print(f"{what}: {rps:,.0f} requests/s, latency p50 {lat['50']}, p99 {lat['99']}, non-2xx {errors}")
EOF
echo "machine: nproc $(nproc); $(lscpu | grep 'Model name' | sed 's/  */ /g'); $(date -u '+%Y-%m-%d %H:%M UTC')"

#!/usr/bin/env bash
# What a warm start along one axis buys: the same sweep run cold and with
# "warm_start": {"along": AXIS}, each by W stand-alone workers on a fresh SQLite store, then per run
# the points that succeeded, the total Ipopt iterations and the wall time, and for the points both
# runs solved the largest relative difference of their objectives (the same optimum or another).
#   bench/warm_start.sh [SWEEP.json] [AXIS] [W]   default: examples/sweep_benchmark.json /lqr/Q/0 2
set -euo pipefail
cd "$(dirname "$0")/.."
rlc=build/release/server/rlc
sweep="${1:-examples/sweep_benchmark.json}"
axis="${2:-/lqr/Q/0}"
workers="${3:-2}"
dir=$(mktemp -d)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  rm -rf "$dir"
}
trap cleanup EXIT

python3 - "$sweep" "$axis" "$dir" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s.pop("warm_start", None)
json.dump(s, open(sys.argv[3] + "/cold.json", "w"))
s["warm_start"] = {"along": sys.argv[2]}
json.dump(s, open(sys.argv[3] + "/warm.json", "w"))
PY

for run in cold warm; do
  pids=()
  for ((i = 0; i < workers; ++i)); do
    "$rlc" worker --store "$dir/$run.db" >"$dir/$run.worker$i.log" 2>&1 &
    pids+=($!)
  done
  "$rlc" sweep "$dir/$run.json" --store "$dir/$run.db" --wait 1 >"$dir/$run.table.json" 2>"$dir/$run.sweep.log" || true
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; done
  pids=()
done

python3 - "$dir" "$axis" "$workers" <<'PY'
import json, sys
d, axis, w = sys.argv[1], sys.argv[2], sys.argv[3]
tables = {run: json.load(open(f"{d}/{run}.table.json")) for run in ("cold", "warm")}
print(f"Warm start along {axis}, {w} workers, SQLite.\n")
print("| run | points | succeeded | failed | Ipopt iterations | wall s |\n|---|---:|---:|---:|---:|---:|")
for run, t in tables.items():
    rows = t["rows"]
    ok = [r for r in rows if r["state"] == "succeeded"]
    iterations = sum(r["iterations"] or 0 for r in rows)
    print(f"| {run} | {len(rows)} | {len(ok)} | {sum(r['state'] == 'failed' for r in rows)} | {iterations} | {t['wall_seconds']:.1f} |")
both = [(c, h) for c, h in zip(tables["cold"]["rows"], tables["warm"]["rows"])
        if c["state"] == h["state"] == "succeeded"]
if both:
    worst = max(abs(c["objective"] - h["objective"]) / max(abs(c["objective"]), 1e-300) for c, h in both)
    print(f"\nPoints both runs solved: {len(both)}; largest relative objective difference {worst:.2e}.")
    rel = lambda c, h: (h["objective"] - c["objective"]) / max(abs(c["objective"]), 1e-300)
    lower = [c["point"] for c, h in both if rel(c, h) < -1e-3]
    higher = [c["point"] for c, h in both if rel(c, h) > 1e-3]
    print(f"Warm objective more than 0.1 % lower (another, better optimum): points {lower or 'none'}; "
          f"higher: points {higher or 'none'}.")
if len(tables["cold"]["rows"]) <= 12:
    print("\n| point | overrides | cold: objective, iterations, solve s, survival | warm: objective, iterations, solve s, survival |\n|---:|---|---|---|")
    fmt = lambda r: (f"{r['objective']:.4g}, {r['iterations']}, {r['solve_seconds']:.1f}, {r['survival']}"
                     if r["state"] == "succeeded" else r["state"])
    for c, h in zip(tables["cold"]["rows"], tables["warm"]["rows"]):
        print(f"| {c['point']} | {json.dumps(c['overrides'])} | {fmt(c)} | {fmt(h)} |")
only = [c["point"] for c, h in zip(tables["cold"]["rows"], tables["warm"]["rows"]) if (c["state"] == "succeeded") != (h["state"] == "succeeded")]
if only:
    print("Points only one run solved: " + ", ".join(
        f"{p} ({'cold' if tables['cold']['rows'][p]['state'] == 'succeeded' else 'warm'})" for p in only))
PY

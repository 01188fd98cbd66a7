#!/usr/bin/env bash
# Wall time of one sweep against the number of workers, on SQLite and on PostgreSQL: W stand-alone
# `rlc worker` processes on a fresh store, then `rlc sweep SWEEP --wait 1` from submission until
# every point's solve and simulation finished (the table's wall_seconds).
#   bench/sweep_scaling.sh [SWEEP.json] [workers...]   default: examples/sweep_benchmark.json, 1 2
# Besides the wall time: the mean solve time of a point, and the wall time in those units, to set
# against points / workers (a perfect queue: every worker busy from submission to the end).
# PostgreSQL: the server RLC_TEST_POSTGRES_URL names, else a throwaway one (start-test-postgres.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
rlc=build/release/server/rlc
sweep="${1:-examples/sweep_benchmark.json}"
shift || true
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(1 2)
dir=$(mktemp -d)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  [ -n "${pg_dir:-}" ] && scripts/start-test-postgres.sh stop "$pg_dir"
  rm -rf "$dir"
}
trap cleanup EXIT
url="${RLC_TEST_POSTGRES_URL:-}"
if [ -z "$url" ]; then
  out="$(scripts/start-test-postgres.sh start)"
  url="$(sed -n 1p <<<"$out")"
  pg_dir="$(sed -n 2p <<<"$out")"
fi
sep='?'; case "$url" in *\?*) sep='&' ;; esac

printf '| store | workers | points | succeeded | wall s | mean solve s | wall in solve times | points / workers |\n|---|---:|---:|---:|---:|---:|---:|---:|\n'
for store_kind in sqlite postgres; do
  for w in "${counts[@]}"; do
    run="rlc_bench_${store_kind}_${w}_$$"
    if [ "$store_kind" = sqlite ]; then
      store="$dir/$run.db"
    else
      psql -q "$url" -c "CREATE SCHEMA $run" >/dev/null
      store="$url${sep}options=-csearch_path%3D$run"
    fi
    pids=()
    for ((i = 0; i < w; ++i)); do
      "$rlc" worker --store "$store" >"$dir/$run.worker$i.log" 2>&1 &
      pids+=($!)
    done
    "$rlc" sweep "$sweep" --store "$store" --wait 1 >"$dir/$run.table.json" 2>"$dir/$run.sweep.log" || true
    for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; done
    pids=()
    python3 - "$dir/$run.table.json" "$store_kind" "$w" <<'PY'
import json, sys
t = json.load(open(sys.argv[1]))
rows = t["rows"]; n = len(rows); w = int(sys.argv[3])
ok = sum(r["state"] == "succeeded" for r in rows)
solve = [r["solve_seconds"] for r in rows if r["solve_seconds"] is not None]
mean = sum(solve) / len(solve)
print(f"| {sys.argv[2]} | {w} | {n} | {ok} | {t['wall_seconds']:.1f} | {mean:.2f} | {t['wall_seconds'] / mean:.1f} | {n / w:.1f} |")
PY
    if [ "$store_kind" = postgres ]; then psql -q "$url" -c "SET client_min_messages = warning" -c "DROP SCHEMA $run CASCADE" >/dev/null; fi
  done
done

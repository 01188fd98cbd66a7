#!/usr/bin/env bash
# Reproduces the compass gait figures of docs/RESULTS.md: solves the paper's program with each
# objective, re-checks each solution, and walks each cycle (and the passive one) on slopes drawn
# from [2, 8] degrees. Prints a markdown table. Takes a few minutes on 2 cores. A solve that is not
# `solved` (rlc solve exits 1 for failed, 3 for unverified) makes no row: its status and failed
# checks go to stderr, and the script exits non-zero at the end.
#   scripts/reproduce-results.sh [STEPS] [WALKERS]    (defaults 10000 and 20)
set -euo pipefail
cd "$(dirname "$0")/.."
steps="${1:-10000}"
walkers="${2:-20}"
rlc=build/release/server/rlc
[ -x "$rlc" ] || scripts/build.sh release >&2
out="${RLC_RESULTS_DIR:-build/results}"
mkdir -p "$out"
printf '| cycle | status | objective | collocated | integrated | expected cost-to-go (integrated) | iterations | solve s | index | mean steps | median | reached %s |\n' "$steps"
printf '|---|---|---|---|---|---|---|---|---|---|---|---|\n'
walk() {  # file label status objective collocated integrated expected iterations seconds
  for index in time phase; do
    "$rlc" simulate "$1" --walkers "$walkers" --steps "$steps" --seed 1 --index "$index" 2>/dev/null > "$out/$2-$index-sim.json"
    python3 - "$out/$2-$index-sim.json" "$2" "$3" "$4" "$5" "$6" "$7" "$8" "$9" "$index" "$walkers" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
label, status, objective, colloc, integ, expected, iters, secs, index, walkers = sys.argv[2:12]
print(f"| {label} | {status} | {objective} | {colloc} | {integ} | {expected} | {iters} | {secs} | {index} | {d['mean_steps']:.1f} | {d['median_steps']:.1f} | {d['survivors']}/{walkers} |")
PY
  done
}
walk examples/compass_gait_rough.json passive "(passive)" "(none)" "-" "-" "5.19 (initial guess)" "-" "-"
not_solved=0
for name in robust worst_case effort survival; do
  code=0
  "$rlc" solve "examples/compass_gait_$name.json" -o "$out/$name.json" 2>"$out/$name.log" > "$out/$name-summary.json" || code=$?
  if [ ! -s "$out/$name.json" ]; then
    echo "reproduce-results: rlc solve examples/compass_gait_$name.json wrote no result (exit $code); see $out/$name.log" >&2
    exit 1
  fi
  read -r status objective colloc integ expected iters secs < <(python3 - "$out/$name.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
v = r.get("verification", {})
failed = r.get("verdict", {}).get("failed_checks", [])
status = r["status"] + (" (" + ",".join(failed) + ")" if failed else "")
print(status.replace(" ", "_"), r["objective"], f"{r['objective_value']:.5g}", f"{r['integrated_objective_value']:.5g}" if r.get("integrated_objective_value") is not None else "-",
      f"{v.get('integrated_expected_cost_to_go', float('nan')):.5g}", r["solver"]["iterations"], f"{r['solver']['seconds']:.1f}")
PY
)
  if [ "$code" -ne 0 ]; then
    # Not solved: its numbers are not a solved cycle's, so no row.
    echo "reproduce-results: examples/compass_gait_$name.json is $status after $iters iterations (exit $code; see $out/$name.log)" >&2
    not_solved=$((not_solved + 1))
    continue
  fi
  walk "$out/$name.json" "$name" "$status" "$objective" "$colloc" "$integ" "$expected" "$iters" "$secs"
done
if [ "$not_solved" -gt 0 ]; then
  echo "reproduce-results: $not_solved solve(s) not solved; the table leaves them out" >&2
  exit 1
fi

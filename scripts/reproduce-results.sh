#!/usr/bin/env bash
# Reproduces the compass gait figures of docs/RESULTS.md: solves the paper's program with each
# objective, re-checks each solution, and walks each cycle (and the passive one) on slopes drawn
# from [2, 8] degrees. Prints a markdown table. Takes a few minutes on 2 cores.
#   scripts/reproduce-results.sh [STEPS] [WALKERS]    (defaults 10000 and 20)
set -euo pipefail
cd "$(dirname "$0")/.."
steps="${1:-10000}"
walkers="${2:-20}"
rlc=build/release/server/rlc
[ -x "$rlc" ] || scripts/build.sh release >&2
out="${RLC_RESULTS_DIR:-build/results}"
mkdir -p "$out"
printf '| cycle | objective | collocated | integrated | expected cost-to-go (integrated) | iterations | solve s | index | mean steps | median | reached %s |\n' "$steps"
printf '|---|---|---|---|---|---|---|---|---|---|---|\n'
walk() {  # file label objective collocated integrated expected iterations seconds
  for index in time phase; do
    "$rlc" simulate "$1" --walkers "$walkers" --steps "$steps" --seed 1 --index "$index" 2>/dev/null > "$out/$2-$index-sim.json"
    python3 - "$out/$2-$index-sim.json" "$2" "$3" "$4" "$5" "$6" "$7" "$8" "$index" "$walkers" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
label, objective, colloc, integ, expected, iters, secs, index, walkers = sys.argv[2:11]
print(f"| {label} | {objective} | {colloc} | {integ} | {expected} | {iters} | {secs} | {index} | {d['mean_steps']:.1f} | {d['median_steps']:.1f} | {d['survivors']}/{walkers} |")
PY
  done
}
walk examples/compass_gait_rough.json passive "(none)" "-" "-" "5.19 (initial guess)" "-" "-"
for name in robust worst_case effort survival; do
  "$rlc" solve "examples/compass_gait_$name.json" -o "$out/$name.json" 2>"$out/$name.log" > "$out/$name-summary.json" || true
  read -r objective colloc integ expected iters secs < <(python3 - "$out/$name.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
v = r.get("verification", {})
print(r["objective"], f"{r['objective_value']:.5g}", f"{r['integrated_objective_value']:.5g}" if r.get("integrated_objective_value") is not None else "-",
      f"{v.get('integrated_expected_cost_to_go', float('nan')):.5g}", r["solver"]["iterations"], f"{r['solver']['seconds']:.1f}")
PY
)
  walk "$out/$name.json" "$name" "$objective" "$colloc" "$integ" "$expected" "$iters" "$secs"
done

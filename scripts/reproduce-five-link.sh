#!/usr/bin/env bash
# Reproduces the five-link biped's rows of docs/RESULTS.md: solves the robust program and the
# nominal cycle (the same program on the nominal stair alone) on stairs of uniform height, both
# from the nominal stage,
# re-checks each (a solve that is not `solved` makes no row and fails the script), and walks each
# with LQR tracking and torque limits on random stairs; then refines the robust cycle to N = 60
# and N = 80 (warm starts from the coarser result, max_duration_ratio 2) and re-checks those.
# Prints markdown tables. The robust N = 40 solve takes one to four minutes (71 s wall for the
# example, BENCHMARKS.md "The planar robot's dynamics per pair of links"), the nominal one a few
# seconds, the refinements 20-30 s each; 2 min 32 s in all on the 2-core machine.
#   scripts/reproduce-five-link.sh [STEPS] [WALKERS]    (defaults 1000 and 20)
set -euo pipefail
cd "$(dirname "$0")/.."
steps="${1:-1000}"
walkers="${2:-20}"
rlc=build/release/server/rlc
[ -x "$rlc" ] || scripts/build.sh release >&2
out="${RLC_RESULTS_DIR:-build/results}"
mkdir -p "$out"
printf '| cycle | status | objective | collocated | integrated | iterations | solve s | mean steps | median | reached %s | falls |\n' "$steps"
printf '|---|---|---|---|---|---|---|---|---|---|---|\n'
not_solved=0
# The nominal cycle: the robust example with its one nominal sample.
python3 - "$out/five_link_biped_nominal.json" <<'PY'
import json, sys
problem = json.load(open("examples/five_link_biped_stairs.json"))
problem["terrain"]["samples"]["count"] = 1
json.dump(problem, open(sys.argv[1], "w"))
PY
for name in stairs nominal; do
  code=0
  problem="examples/five_link_biped_$name.json"
  [ "$name" = nominal ] && problem="$out/five_link_biped_nominal.json"
  "$rlc" solve "$problem" -o "$out/five_link_$name.json" 2>"$out/five_link_$name.log" \
    > "$out/five_link_$name-summary.json" || code=$?
  if [ ! -s "$out/five_link_$name.json" ]; then
    echo "reproduce-five-link: rlc solve $problem wrote no result (exit $code); see $out/five_link_$name.log" >&2
    exit 1
  fi
  # The nominal-alone program's expected cost is 0, so its relative objective gap reads
  # `unverified` (exit 3) while every other check passes: it is walked all the same.
  if [ "$code" -ne 0 ] && ! { [ "$name" = nominal ] && [ "$code" -eq 3 ]; }; then
    echo "reproduce-five-link: $problem was not solved (exit $code; see $out/five_link_$name.log)" >&2
    not_solved=$((not_solved + 1))
    continue
  fi
  "$rlc" simulate "$out/five_link_$name.json" --walkers "$walkers" --steps "$steps" --seed 1 2>/dev/null \
    > "$out/five_link_$name-sim.json"
  python3 - "$out/five_link_$name.json" "$out/five_link_$name-sim.json" "$name" "$walkers" <<'PY'
import collections, json, sys
r = json.load(open(sys.argv[1]))
d = json.load(open(sys.argv[2]))
name, walkers = sys.argv[3], sys.argv[4]
falls = collections.Counter((w.get("fall_reason") or "").split(":")[0] for w in d["walkers"] if not w["survived"])
falls_text = "; ".join(f"{n} x {reason}" for reason, n in falls.most_common()) or "none"
print(f"| {'robust' if name == 'stairs' else 'nominal'} | {r['status']} | {r['objective']} | {r['objective_value']:.5g} | "
      f"{r['integrated_objective_value']:.5g} | {r['solver']['iterations']} | {r['solver']['seconds']:.0f} | "
      f"{d['mean_steps']:.1f} | {d['median_steps']:.1f} | {d['survivors']}/{walkers} | {falls_text} |")
PY
done
if [ "$not_solved" -gt 0 ]; then
  echo "reproduce-five-link: $not_solved solve(s) not solved; the table leaves them out" >&2
  exit 1
fi

# Mesh refinement of the robust cycle: each solve warm-starts from the one before.
printf '\n| knots | status | collocated | integrated | closure (scaled) | iterations | solve s |\n|---|---|---|---|---|---|---|\n'
previous="$out/five_link_stairs.json"
for knots in 60 80; do
  python3 - "$previous" "$knots" "$out/five_link_stairs_$knots-problem.json" <<'PY'
import copy, json, sys
result = json.load(open(sys.argv[1]))
problem = copy.deepcopy(result["problem"])
problem["transcription"]["knots"] = int(sys.argv[2])
problem["transcription"]["max_duration_ratio"] = 2.0
problem["initial_guess"] = {"type": "result", "result": result}
json.dump(problem, open(sys.argv[3], "w"))
PY
  "$rlc" solve "$out/five_link_stairs_$knots-problem.json" -o "$out/five_link_stairs_$knots.json" \
    2>"$out/five_link_stairs_$knots.log" >/dev/null || { echo "reproduce-five-link: the N = $knots refinement was not solved (see $out/five_link_stairs_$knots.log)" >&2; exit 1; }
  python3 - "$out/five_link_stairs_$knots.json" "$knots" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
v = r["verification"]
print(f"| {sys.argv[2]} | {r['status']} | {r['objective_value']:.5g} | {r['integrated_objective_value']:.5g} | "
      f"{v['closure_error']:.2g} ({v['closure_scaled']:.2g}) | {r['solver']['iterations']} | {r['solver']['seconds']:.0f} |")
PY
  previous="$out/five_link_stairs_$knots.json"
done

#!/usr/bin/env bash
# The SLIP on rough ground over consecutive steps (docs/RESULTS.md, "The SLIP runs on rough
# ground"): examples/slip_rough_running.json solved, then walked by three laws on ground heights
# uniform in [-5, 5] cm, each seed's walkers alike:
#   closed loop  the optimised law with the impact feedback (the example's tracking block)
#   open loop    the same tape without it (the optimised, deadbeat-like law alone)
#   fixed angle  the constant angle of attack of the passive gait (the initial guess)
#
#   scripts/slip-rough-running.sh [STEPS] [WALKERS] [SEEDS...]   (default 10000 20 1 2 3)
#   RLC=path/to/rlc            default build/release/server/rlc
#   RLC_SLIP_RESULT=FILE       a solved result of the example to walk instead of solving it
#
# Prints one row per law and seed: walkers that walked every step, mean steps, how the others
# ended, the final apex's largest distance from the nominal 1 m among the survivors, the largest
# angle the law asked for (the limits are [0, 1.2] rad), and CPU seconds. Exits 1 unless every
# closed-loop walker walked every step.
set -euo pipefail
cd "$(dirname "$0")/.."
steps="${1:-10000}"
walkers="${2:-20}"
shift $(( $# < 2 ? $# : 2 ))
seeds=("$@")
[ "${#seeds[@]}" -gt 0 ] || seeds=(1 2 3)
rlc="${RLC:-build/release/server/rlc}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

closed="$work/closed.json"
if [ -n "${RLC_SLIP_RESULT:-}" ]; then
  cp "$RLC_SLIP_RESULT" "$closed"
else
  status=0
  "$rlc" solve examples/slip_rough_running.json -o "$closed" >/dev/null 2>"$work/solve.err" || status=$?
  if [ "$status" -ne 0 ]; then
    echo "slip-rough-running: the solve did not end solved (exit $status):" >&2
    tail -3 "$work/solve.err" >&2
    exit 1
  fi
fi
python3 - "$closed" "$work/open.json" <<'PY'
import json, sys
result = json.load(open(sys.argv[1]))
assert result["problem"]["tracking"].get("impact_feedback") is True, "the example's tracking has impact_feedback"
result["problem"]["tracking"]["impact_feedback"] = False
json.dump(result, open(sys.argv[2], "w"))
PY

printf '%-12s %5s %10s %10s  %-34s %13s %9s %7s\n' law seed survivors mean_steps "others ended" final_apex_mm max_angle cpu_s
all_closed_survived=1
for seed in "${seeds[@]}"; do
  for law in closed open fixed; do
    input="$work/$law.json"
    [ "$law" = fixed ] && input=examples/slip_robust.json
    /usr/bin/time -f '%U %S' -o "$work/time" \
      "$rlc" simulate "$input" --walkers "$walkers" --steps "$steps" --seed "$seed" --threads 1 \
      >"$work/sim.json" 2>/dev/null
    row="$(python3 - "$work/sim.json" "$work/time" "$law" "$seed" <<'PY'
import collections, json, sys
report = json.load(open(sys.argv[1]))
user, system = map(float, open(sys.argv[2]).read().split()[-2:])
walkers = report["walkers"]
g = 9.81
apex = [abs(w["final_state"][1] + w["final_state"][3] ** 2 / (2 * g) - 1.0) * 1e3 for w in walkers if w["survived"]]
ends = collections.Counter(w["fall_reason"].split(" within")[0] for w in walkers if not w["survived"])
others = ", ".join(f"{n} {reason}" for reason, n in ends.most_common()) or "-"
print(f"{sys.argv[3]:<12} {sys.argv[4]:>5} {report['survivors']:>4} of {len(walkers):<3} {report['mean_steps']:>10.1f}  "
      f"{others[:34]:<34} {max(apex) if apex else float('nan'):>13.3f} {max(w['max_abs_demand'] for w in walkers):>9.4f} "
      f"{user + system:>7.1f}")
print("ALL" if report["survivors"] == len(walkers) else "SOME")
PY
)"
    head -1 <<<"$row"
    if [ "$law" = closed ] && [ "$(tail -1 <<<"$row")" != ALL ]; then all_closed_survived=0; fi
  done
done
[ "$all_closed_survived" -eq 1 ]

#!/usr/bin/env bash
# `rlc simulate` of solved results: CPU seconds and walked steps per CPU second on one thread, for
# this build and another one (an older build to compare with), in the same run on the same
# inputs; then the two outputs compared walker by walker (steps, fall reason, final state).
#
#   bench/simulate_speed.sh OTHER_RLC [THIS_RLC] [SCALE]
#     OTHER_RLC  the build to compare with (e.g. a copy of an older build's rlc)
#     THIS_RLC   default build/release/server/rlc
#     SCALE      multiplies the steps of each case (default 1)
set -euo pipefail
cd "$(dirname "$0")/.."
other="${1:?usage: bench/simulate_speed.sh OTHER_RLC [THIS_RLC] [SCALE]}"
this="${2:-build/release/server/rlc}"
scale="${3:-1}"
data=tests/data/reference_outcomes
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# name | input | walkers | steps | extra flags (the falling cases with many walkers: they fall within
# about 7 and 3 steps, and the CPU time must be well above the timer's 10 ms)
cases=(
  "survival_phase|$data/compass_gait_survival.result.json|10|$((300 * scale))|"
  "paper_time|$data/compass_gait_robust.result.json|200|$((100 * scale))|--index time"
  "passive_time|examples/compass_gait_rough.json|200|$((100 * scale))|"
  "five_link_phase|$data/five_link_biped_stairs.result.json|4|$((50 * scale))|"
)
printf '%-16s %-8s %8s %10s %14s\n' case build cpu_s steps steps_per_cpu_s
for c in "${cases[@]}"; do
  IFS='|' read -r name input walkers steps extra <<<"$c"
  for build in other this; do
    bin="$other"; [ "$build" = this ] && bin="$this"
    # shellcheck disable=SC2086
    /usr/bin/time -f '%U %S' -o "$work/$name.$build.time" \
      "$bin" simulate "$input" --walkers "$walkers" --steps "$steps" --seed 1 --threads 1 $extra \
      >"$work/$name.$build.json" 2>/dev/null
    python3 - "$work/$name.$build.json" "$work/$name.$build.time" "$name" "$build" <<'PY'
import json, sys
report = json.load(open(sys.argv[1]))
user, system = map(float, open(sys.argv[2]).read().split()[-2:])
walked = sum(w["steps"] for w in report["walkers"])
cpu = user + system
print(f"{sys.argv[3]:<16} {sys.argv[4]:<8} {cpu:8.2f} {walked:10d} {walked / cpu if cpu else float('inf'):14.0f}")
PY
  done
  python3 - "$work/$name.other.json" "$work/$name.this.json" "$name" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
diffs = []
for i, (x, y) in enumerate(zip(a["walkers"], b["walkers"])):
    if (x["steps"], x["fall_reason"]) != (y["steps"], y["fall_reason"]):
        diffs.append(f"walker {i}: {x['steps']} {x['fall_reason']!r} vs {y['steps']} {y['fall_reason']!r}")
state = max(abs(p - q) for x, y in zip(a["walkers"], b["walkers"]) for p, q in zip(x["final_state"], y["final_state"]))
print(f"{sys.argv[3]}: {len(a['walkers']) - len(diffs)} of {len(a['walkers'])} walkers with the same outcome;"
      f" largest final-state difference {state:.1e}")
for d in diffs: print("  " + d)
PY
done

#!/usr/bin/env bash
# How far one cold solve's iteration count and time can be trusted: the same problem solved COUNT
# times with its first Q entry changed in the 13th significant digit (a change far below anything
# the optimum depends on, the size of the rounding differences between two builds), for each
# binary given. The path of Ipopt through this nonconvex program is sensitive to such changes; the
# spread is what a single figure hides. Prints a markdown table per binary and a summary row.
#   bench/solve_spread.sh [PROBLEM] [COUNT] [RLC_BINARY ...]
#   (defaults: examples/compass_gait_robust.json, 12, build/release/server/rlc)
#   RLC_IPOPT='{"mumps_scaling": 0}' bench/solve_spread.sh   adds solver.ipopt
set -euo pipefail
cd "$(dirname "$0")/.."
problem="${1:-examples/compass_gait_robust.json}"
count="${2:-12}"
shift 2 || shift $#
binaries=("$@")
[ ${#binaries[@]} -gt 0 ] || binaries=(build/release/server/rlc)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
for rlc in "${binaries[@]}"; do
  : > "$dir/rows"
  for ((k = 0; k < count; k++)); do
    python3 - "$problem" "$k" > "$dir/p.json" <<'PY'
import json, os, sys
p = json.load(open(sys.argv[1]))
p["lqr"]["Q"][0] = p["lqr"]["Q"][0] * (1 + int(sys.argv[2]) * 1e-13)
if os.environ.get("RLC_IPOPT"): p.setdefault("solver", {})["ipopt"] = json.loads(os.environ["RLC_IPOPT"])
print(json.dumps(p))
PY
    start=$(date +%s.%N)
    "$rlc" solve "$dir/p.json" -o "$dir/r.json" >/dev/null 2>&1 || true
    end=$(date +%s.%N)
    python3 - "$dir/r.json" "$k" "$start" "$end" >> "$dir/rows" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
s = r["solver"]
print(f"{sys.argv[2]} {s['iterations']} {s['seconds']:.3f} {float(sys.argv[4]) - float(sys.argv[3]):.3f} "
      f"{r.get('objective_value', float('nan')):.10g} {r['status']}")
PY
  done
  python3 - "$rlc" "$dir/rows" <<'PY'
import statistics, sys
rows = [line.split() for line in open(sys.argv[2])]
print(f"\n{sys.argv[1]}\n")
print("| k (Q_11 x (1 + k 1e-13)) | iterations | Ipopt s | wall s | objective | verdict |")
print("|---:|---:|---:|---:|---:|---|")
for k, it, s, wall, obj, status in rows:
    print(f"| {k} | {it} | {s} | {wall} | {obj} | {status} |")
its = [int(r[1]) for r in rows]
walls = [float(r[3]) for r in rows]
solved = sum(r[5] == "solved" for r in rows)
print(f"| median (min-max) | {statistics.median(its):g} ({min(its)}-{max(its)}) | | "
      f"{statistics.median(walls):.2f} ({min(walls):.2f}-{max(walls):.2f}) | | {solved} of {len(rows)} solved |")
PY
done

#!/usr/bin/env bash
# A warm start from a neighbouring problem, one sweep step away: the paper's example
# (examples/compass_gait_robust.json) solved cold, then each neighbour solved cold and warm from
# that result (`rlc solve --warm-start`, Ipopt's multipliers included). Prints a markdown table:
# neighbour, then iterations, solver seconds and objective cold and warm.
#   bench/warm_neighbour.sh [RLC_BINARY]   (RLC_CHANGES="/lqr/Q/0=20 ..." for other neighbours)
set -euo pipefail
cd "$(dirname "$0")/.."
rlc="${1:-build/release/server/rlc}"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$rlc" solve examples/compass_gait_robust.json -o "$dir/base.json" >/dev/null 2>&1 || true
printf '| neighbour (JSON pointer = value) | cold iterations | cold s | cold objective (verdict) | warm iterations | warm s | warm objective (verdict) | warm |\n'
printf '|---|---:|---:|---:|---:|---:|---:|---|\n'
changes="${RLC_CHANGES:-/lqr/Q/0=11 /lqr/Q/0=20 /lqr/R/0=1.5 /terrain/distribution/high=7 /terrain/distribution/low=3 /terrain/samples/count=7 /terrain/samples/count=3 /transcription/knots=40}"
for change in $changes; do
  python3 - "$change" > "$dir/p.json" <<'PY'
import json, sys
pointer, value = sys.argv[1].split("=")
p = json.load(open("examples/compass_gait_robust.json"))
*path, last = [int(s) if s.isdigit() else s for s in pointer.strip("/").split("/")]
node = p
for key in path: node = node[key]
node[last] = int(value) if last in ("count", "knots") else float(value)
print(json.dumps(p))
PY
  rm -f "$dir/cold.json" "$dir/warm.json"
  "$rlc" solve "$dir/p.json" -o "$dir/cold.json" >/dev/null 2>"$dir/cold.err" || true
  "$rlc" solve "$dir/p.json" --warm-start "$dir/base.json" -o "$dir/warm.json" >/dev/null 2>"$dir/warm.err" || true
  python3 - "$change" "$dir/cold.json" "$dir/warm.json" "$dir/warm.err" <<'PY'
import json, os, sys
def load(path):
    return json.load(open(path)) if os.path.exists(path) else None
cold, warm = load(sys.argv[2]), load(sys.argv[3])
def row(r):
    if r is None: return "- | - | -"
    return f"{r['solver']['iterations']} | {r['solver']['seconds']:.3f} | {r.get('objective_value', float('nan')):.7g} ({r['status']})"
refused = open(sys.argv[4]).read().strip().splitlines()[-1:] if warm is None else []
print(f"| {sys.argv[1]} | {row(cold)} | {row(warm)} | {warm['status'] if warm else 'refused: ' + ' '.join(refused)} |")
PY
done

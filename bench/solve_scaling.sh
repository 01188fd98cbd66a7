#!/usr/bin/env bash
# Wall time and iterations of the paper's program as the number of intervals N and of samples K
# grow, and the share of each iteration spent in rlc's own constraint + Jacobian evaluations
# (the rest is Ipopt: the KKT factorisation with MUMPS, the L-BFGS update, the line search).
#   bench/solve_scaling.sh            prints a markdown table
set -euo pipefail
cd "$(dirname "$0")/.."
rlc=build/release/server/rlc
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
printf '| N | K | variables | constraints | Jacobian nonzeros | status | iterations | wall s | s / iteration | evaluations | evaluation ms each | Ipopt ms / iteration |\n'
printf '|---|---|---|---|---|---|---|---|---|---|---|---|\n'
run() {  # N K [extra label]
  python3 - "$1" "$2" > "$dir/p.json" <<'PY'
import json, sys
p = json.load(open("examples/compass_gait_robust.json"))
p["transcription"]["knots"] = int(sys.argv[1])
p["terrain"]["samples"]["count"] = int(sys.argv[2])
print(json.dumps(p))
PY
  "$rlc" solve "$dir/p.json" -o "$dir/r.json" 2>/dev/null >/dev/null || true
  python3 - "$dir/r.json" "$1" "$2" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))["solver"]
it = max(1, s["iterations"]); ev = max(1, s["evaluations"])
per_eval = s["evaluation_seconds"] / ev
ipopt = (s["seconds"] - s["evaluation_seconds"]) / it
print(f"| {sys.argv[2]} | {sys.argv[3]} | {s['variables']} | {s['constraints']} | {s['jacobian_nonzeros']} | {s['status']} | {s['iterations']} | {s['seconds']:.2f} | {s['seconds']/it*1e3:.1f} ms | {ev} | {per_eval*1e3:.2f} | {ipopt*1e3:.2f} |")
PY
}
for n in 20 40 80 160; do run "$n" 5; done
for k in 3 9; do run 34 "$k"; done

#!/usr/bin/env bash
# Iterations and wall time of the paper's program (examples/compass_gait_robust.json from the
# passive guess) as the number of intervals N and of samples K grow, for each Hessian: the exact
# one (rlc's default) and Ipopt's limited-memory approximation. Also where the time goes: rlc's
# constraint/Jacobian/objective evaluations, its Hessian evaluations, and the rest (Ipopt: the KKT
# factorisations with MUMPS, the line search). The last rows solve with mesh refinement (the
# Hessian column lists each mesh's iterations; the iterations and times are the totals).
#   bench/solve_scaling.sh [RLC_BINARY] [METHOD ...]     prints a markdown table
#   (default: build/release/server/rlc, methods exact limited_memory)
#   RLC_IPOPT='{"mu_strategy": "monotone", "mu_init": 0.001}' bench/solve_scaling.sh   adds solver.ipopt
#   RLC_ROWS=refinement bench/solve_scaling.sh   only the mesh-refinement rows (minutes, not hours)
set -euo pipefail
cd "$(dirname "$0")/.."
rlc="${1:-build/release/server/rlc}"
shift || true
methods=("$@")
[ ${#methods[@]} -gt 0 ] || methods=(exact limited_memory)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
printf '| Hessian | N | K | variables | constraints | status | verdict | iterations | wall s | ms / iteration | rlc evaluations s | rlc Hessian s | objective | integrated objective |\n'
printf '|---|---:|---:|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|\n'
run() {  # METHOD N K [COARSER_KNOTS,...]   (the last: transcription.mesh_refinement)
  python3 - "$@" > "$dir/p.json" <<'PY'
import json, os, sys
p = json.load(open("examples/compass_gait_robust.json"))
p["solver"]["hessian"] = sys.argv[1]
p["transcription"]["knots"] = int(sys.argv[2])
p["terrain"]["samples"]["count"] = int(sys.argv[3])
if len(sys.argv) > 4: p["transcription"]["mesh_refinement"] = [int(n) for n in sys.argv[4].split(",")]
if os.environ.get("RLC_IPOPT"): p["solver"]["ipopt"] = json.loads(os.environ["RLC_IPOPT"])
print(json.dumps(p))
PY
  "$rlc" solve "$dir/p.json" -o "$dir/r.json" 2>/dev/null >/dev/null || true
  python3 - "$dir/r.json" "$@" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
s = r["solver"]
it = max(1, s["iterations"])
obj = r.get("objective_value")
integrated = r.get("integrated_objective_value")
fmt = lambda v: "-" if v is None else f"{v:.7g}"
meshes = s.get("mesh_refinement", [])
method = sys.argv[2] + (" (" + " -> ".join(f"{m['knots']}: {m['iterations']}" for m in meshes) + ")" if len(meshes) > 1 else "")
print(f"| {method} | {sys.argv[3]} | {sys.argv[4]} | {s['variables']} | {s['constraints']} | {s['status']} | "
      f"{r.get('status', '-')} | {s['iterations']} | {s['seconds']:.2f} | {s['seconds'] / it * 1e3:.1f} | "
      f"{s['evaluation_seconds']:.2f} | {s.get('hessian_seconds', 0):.2f} | {fmt(obj)} | {fmt(integrated)} |")
PY
}
for method in "${methods[@]}"; do
  if [ "${RLC_ROWS:-all}" != refinement ]; then
    for n in 20 34 80 160; do run "$method" "$n" 5; done
    for k in 3 9 15; do run "$method" 34 "$k"; done
    run "$method" 60 15
    run "$method" 160 15
  fi
  # Mesh refinement: the coarse mesh from the passive guess, then the fine one from its solution.
  run "$method" 80 5 34
  run "$method" 160 5 34
  for k in 3 9; do run "$method" 160 "$k" 34; done
  run "$method" 160 15 60
done

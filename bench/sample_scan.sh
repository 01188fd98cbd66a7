#!/usr/bin/env bash
# Which terrain-sample sets the paper's program can solve: examples/compass_gait_robust.json with
# the uniform range, the sample count and the rule changed (and three uneven discrete sets),
# each solved cold from the passive guess by every binary given, two solves at a time. Prints a
# markdown table: the case, then per binary the verdict (with its failed checks), the iterations, the
# objective, and where the solution has directions of negative curvature their count and the most
# negative (solver.second_order).
#   bench/sample_scan.sh [RLC_BINARY ...]   (default build/release/server/rlc; about 3 min each)
#   RLC_IPOPT='{"alpha_for_y": "min"}' bench/sample_scan.sh   sets every case's solver.ipopt (replacing the problem's)
#   RLC_PROBLEM=FILE bench/sample_scan.sh   starts from FILE (a path from the repository root, a problem with a
#                                           uniform terrain distribution) instead of the paper's example
#   RLC_STAGES="ratio=1.1" bench/sample_scan.sh   solves each case through bench/solve_chain.py with those
#                                           stages first (the iterations are the chain's total)
set -euo pipefail
cd "$(dirname "$0")/.."
binaries=("$@")
[ ${#binaries[@]} -gt 0 ] || binaries=(build/release/server/rlc)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
python3 - "$dir" <<'PY'
import json, os, sys
base = json.load(open(os.environ.get("RLC_PROBLEM") or "examples/compass_gait_robust.json"))
if os.environ.get("RLC_IPOPT"): base.setdefault("solver", {})["ipopt"] = json.loads(os.environ["RLC_IPOPT"])
names = []
def case(name, edit):
    p = json.loads(json.dumps(base))
    edit(p)
    json.dump(p, open(f"{sys.argv[1]}/{name}.json", "w"))
    names.append(name)
for low, high in [(2, 8), (3, 7), (4, 6), (1, 9), (2, 6), (4, 8)]:
    for count in (2, 3, 5, 7, 9):
        for rule in ("equally_spaced", "gauss_legendre"):
            if rule == "gauss_legendre" and count in (2, 9):
                continue
            def edit(p, low=low, high=high, count=count, rule=rule):
                p["terrain"]["distribution"].update({"low": low, "high": high})
                p["terrain"]["samples"] = {"count": count, "rule": rule}
            case(f"[{low}, {high}] K={count} {rule}", edit)
for values in ([2, 3, 8], [3, 5, 6, 8], [4, 5, 7]):
    case(f"discrete {values}", lambda p, v=values: p["terrain"].update({"distribution": {"type": "discrete", "values": v}}))
open(f"{sys.argv[1]}/cases", "w").write("\n".join(names) + "\n")
PY
for b in "${!binaries[@]}"; do
  mkdir -p "$dir/$b"
  rlc="${binaries[$b]}"
  while IFS= read -r name; do printf '%s\0' "$name"; done < "$dir/cases" |
    if [ -n "${RLC_STAGES:-}" ]; then
      # shellcheck disable=SC2086  # the stages are separate words
      xargs -0 -P2 -I{} sh -c 'bench/solve_chain.py "$1" "$2/{}.json" -o "$3/{}.out.json" $4 >/dev/null 2>&1 || true' \
        _ "$rlc" "$dir" "$dir/$b" "$RLC_STAGES"
    else
      xargs -0 -P2 -I{} sh -c '"$1" solve "$2/{}.json" -o "$3/{}.out.json" >/dev/null 2>&1 || true' _ "$rlc" "$dir" "$dir/$b"
    fi
done
python3 - "$dir" "${binaries[@]}" <<'PY'
import json, os, sys
dir, binaries = sys.argv[1], sys.argv[2:]
print("| samples | " + " | ".join(f"{b}: verdict, iterations, objective" for b in binaries) + " |")
print("|---|" + "---|" * len(binaries))
counts = [dict() for _ in binaries]
for name in open(f"{dir}/cases").read().split("\n")[:-1]:
    cells = []
    for b in range(len(binaries)):
        path = f"{dir}/{b}/{name}.out.json"
        if not os.path.exists(path):
            cells.append("no result")
            counts[b]["no result"] = counts[b].get("no result", 0) + 1
            continue
        r = json.load(open(path))
        counts[b][r["status"]] = counts[b].get(r["status"], 0) + 1
        failed = r.get("verdict", {}).get("failed_checks", [])
        second = r["solver"].get("second_order") or {}
        curvature = f", curvature {second['most_negative_curvature']:.1e} ({second['negative_curvature_directions']})" if second.get("negative_curvature_directions") else ""
        cells.append(f"{r['status']}{' (' + ', '.join(failed) + ')' if failed else ''}, {r['solver']['iterations']}, {r['objective_value']:.5g}{curvature}")
    print(f"| {name} | " + " | ".join(cells) + " |")
print("| **verdicts** | " + " | ".join(", ".join(f"{k} {v}" for k, v in sorted(c.items())) for c in counts) + " |")
PY

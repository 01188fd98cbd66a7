#!/usr/bin/env python3
"""The survival study of issue "Survival": each variant of the paper's compass gait problem is
solved, then analysed (`rlc analyze`: walkers on slopes uniform in [2, 8] deg, torque clipped to the
problem's input limits) with the time and the phase index. Prints a markdown table and writes every
result and analysis to OUT_DIR.

usage: scripts/survival-variants.py [--rlc build/release/server/rlc] [--out artifacts/survival]
                                    [--walkers 20] [--steps 1000] [--seed 1] [--only NAME,...]
"""
import argparse
import copy
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def variants(base):
    """(name, what changes, problem or None for the passive cycle)."""
    def v(**changes):
        p = copy.deepcopy(base)
        for path, value in changes.items():
            node = p
            keys = path.split("__")
            for k in keys[:-1]:
                node = node.setdefault(k, {})
            node[keys[-1]] = value
        return p
    return [
        ("passive", "the passive 5-degree cycle with periodic LQR", None),
        ("robust", "the paper's program (expected cost, 5 samples in [2, 8] deg)", v()),
        ("worst_case", "worst-case objective", v(objective="worst_case_cost_to_go")),
        ("samples_9", "9 samples in [2, 8] deg", v(terrain__samples={"count": 9, "rule": "equally_spaced"})),
        ("gauss_legendre", "5 Gauss-Legendre samples", v(terrain__samples={"count": 5, "rule": "gauss_legendre"})),
        ("wider_1_9", "samples over [1, 9] deg (test terrain stays [2, 8])",
         v(terrain__distribution={"type": "uniform", "low": 1.0, "high": 9.0})),
        ("margin_0.02", "clearance margin 0.02 rad", v(transcription__clearance_margin=0.02)),
        ("margin_0.1", "clearance margin 0.1 rad", v(transcription__clearance_margin=0.1)),
        ("tracking_Q100", "tracked with Q = diag(100, 100, 10, 10), R = 1",
         v(tracking={"index": "time", "Q": [100, 100, 10, 10], "R": [1]})),
        ("tracking_R0.1", "tracked with Q as designed, R = 0.1",
         v(tracking={"index": "time", "Q": [10, 10, 1, 1], "R": [0.1]})),
        ("design_Q100", "designed and tracked with Q = diag(100, 100, 10, 10)",
         v(lqr={"Q": [100, 100, 10, 10], "R": [1]})),
        ("design_Q1000", "designed and tracked with Q = diag(1000, 1000, 100, 100)",
         v(lqr={"Q": [1000, 1000, 100, 100], "R": [1]})),
        ("design_Q100_headroom", "Q = diag(100, 100, 10, 10), nominal torque within 70 % of the limits",
         v(lqr={"Q": [100, 100, 10, 10], "R": [1]}, transcription__input_headroom=0.3)),
        ("design_Q1000_headroom", "Q = diag(1000, 1000, 100, 100), nominal torque within 70 % of the limits",
         v(lqr={"Q": [1000, 1000, 100, 100], "R": [1]}, transcription__input_headroom=0.3)),
        ("design_Q10000_headroom", "Q = diag(1e4, 1e4, 1e3, 1e3), nominal torque within 70 % of the limits",
         v(lqr={"Q": [10000, 10000, 1000, 1000], "R": [1]}, transcription__input_headroom=0.3)),
        ("design_Q100_worst", "Q = diag(100, 100, 10, 10), worst-case objective",
         v(lqr={"Q": [100, 100, 10, 10], "R": [1]}, objective="worst_case_cost_to_go")),
    ]


def run(cmd, out_path):
    t0 = time.time()
    with open(out_path, "w") as out:
        proc = subprocess.run(cmd, stdout=out, stderr=subprocess.PIPE, text=True)
    return proc.returncode, proc.stderr.strip().splitlines()[-1:] if proc.stderr else [], time.time() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rlc", default=os.path.join(ROOT, "build/release/server/rlc"))
    ap.add_argument("--out", default=os.path.join(ROOT, "artifacts/survival"))
    ap.add_argument("--walkers", type=int, default=20)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only", default="")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    base = json.load(open(os.path.join(ROOT, "examples/compass_gait_robust.json")))
    only = set(filter(None, args.only.split(",")))
    rows = []
    for name, what, problem in variants(base):
        if only and name not in only:
            continue
        problem_path = os.path.join(args.out, name + ".problem.json")
        json.dump(problem if problem is not None else base, open(problem_path, "w"), indent=1)
        target = problem_path
        solve_note = ""
        if problem is not None:
            result_path = os.path.join(args.out, name + ".result.json")
            code, tail, seconds = run([args.rlc, "solve", problem_path, "-o", result_path], os.devnull)
            if not os.path.exists(result_path):
                rows.append((name, what, "solve error: " + " ".join(tail), "", "", "", "", "", ""))
                continue
            result = json.load(open(result_path))
            solve_note = "%s, %d it, cost %.3g" % (result["status"], result["solver"]["iterations"], result["objective_value"])
            target = result_path
        for index in ("time", "phase"):
            analysis_path = os.path.join(args.out, "%s.%s.analysis.json" % (name, index))
            code, tail, seconds = run([args.rlc, "analyze", target, "--walkers", str(args.walkers), "--steps",
                                       str(args.steps), "--seed", str(args.seed), "--index", index], analysis_path)
            if code != 0:
                rows.append((name, what, solve_note, index, "analyze error: " + " ".join(tail), "", "", "", ""))
                continue
            a = json.load(open(analysis_path))
            mc, mfpt = a["monte_carlo"], a["mean_first_passage"]
            rng = a["constant_terrain"]["survived_range"]
            cl = a["return_map"]["closed_loop"].get("spectral_radius")
            rows.append((name, what, solve_note, index, "%.1f / %.1f" % (mc["mean_steps"], mc["median_steps"]),
                         "%d of %d" % (mc["survivors"], mc["walkers"]),
                         "%.1f [%.1f, %s]" % (mfpt["steps"] or float("inf"), mfpt["lower_95"],
                                               "inf" if mfpt["upper_95"] is None else "%.1f" % mfpt["upper_95"]),
                         "-" if rng is None else "[%.1f, %.1f]" % tuple(rng),
                         "-" if cl is None else "%.3f" % cl))
            print("\t".join(str(c) for c in rows[-1]), file=sys.stderr, flush=True)
    print("| variant | what | solve | index | mean / median steps | reach %d | MFPT [95%%] | constant slopes survived (deg) | closed-loop rho |" % args.steps)
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Solve a problem through a chain of easier versions of itself, each solution starting the next
(`initial_guess` of type `result`: a warm start with Ipopt's multipliers where the program has the
same size), the problem itself last. A measuring tool for continuation strategies (BENCHMARKS.md,
"The free grading"), not a feature of rlc.

    bench/solve_chain.py RLC PROBLEM -o RESULT [--perturb K] STAGE ...

A STAGE is comma-separated edits of the problem's `transcription`: `ratio=1.1`
(max_duration_ratio), `knots=24`, `durations=uniform_body`. `--perturb K` multiplies Q_11 by
1 + K 1e-13 in every stage (bench/solve_spread.sh's perturbation). RESULT is the last stage's
result with `solver.iterations` and `solver.seconds` summed over the chain and `chain` listing
each stage's iterations, seconds, objective and verdict; the same line is printed.
"""
import argparse
import copy
import json
import os
import subprocess
import sys
import tempfile


def edit(problem, stage):
    t = problem.setdefault("transcription", {})
    for part in stage.split(","):
        key, _, value = part.partition("=")
        if key == "ratio":
            t["max_duration_ratio"] = float(value)
        elif key == "knots":
            t["knots"] = int(value)
        elif key == "durations":
            t["durations"] = value
        else:
            sys.exit(f"solve_chain.py: unknown stage edit {part!r} (ratio=, knots=, durations=)")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("rlc")
    parser.add_argument("problem")
    parser.add_argument("-o", "--output", required=True)
    parser.add_argument("--perturb", type=int, default=0)
    parser.add_argument("stages", nargs="*")
    args = parser.parse_intermixed_args()
    base = json.load(open(args.problem))
    base["lqr"]["Q"][0] *= 1 + args.perturb * 1e-13
    work = tempfile.mkdtemp()
    previous, chain = None, []
    for stage in args.stages + [None]:
        problem = copy.deepcopy(base)
        if stage:
            edit(problem, stage)
        if previous is not None:
            problem["initial_guess"] = {"type": "result", "result": previous}
        problem_path, result_path = os.path.join(work, "p.json"), os.path.join(work, "r.json")
        json.dump(problem, open(problem_path, "w"))
        if os.path.exists(result_path):
            os.remove(result_path)
        subprocess.run([args.rlc, "solve", problem_path, "-o", result_path],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if not os.path.exists(result_path):
            chain.append({"stage": stage or "problem", "result": None})
            break
        result = json.load(open(result_path))
        chain.append({"stage": stage or "problem", "iterations": result["solver"]["iterations"],
                      "seconds": result["solver"]["seconds"], "objective": result.get("objective_value"),
                      "status": result["status"]})
        previous = result
    if previous is None or chain[-1].get("result", True) is None:
        print(json.dumps({"chain": chain}))
        sys.exit(1)
    previous["solver"]["iterations"] = sum(s["iterations"] for s in chain)
    previous["solver"]["seconds"] = sum(s["seconds"] for s in chain)
    previous["chain"] = chain
    json.dump(previous, open(args.output, "w"))
    print(" ".join(f"{s['stage']}:{s['iterations']}:{s['status']}" for s in chain),
          f"total={previous['solver']['iterations']} seconds={previous['solver']['seconds']:.3f}",
          f"objective={previous.get('objective_value')} {previous['status']}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Apex heights of a SLIP walk, step by step, from `rlc simulate ... --record-walkers 1 --record-steps N`.

usage: scripts/apex-trace.py SIMULATION.json [gravity]
Prints, for the first recorded walker, the apex after each step (from its post-take-off state) and
summary figures: steps, how it ended, the largest deviation from the first apex, and the step at
which the deviation first exceeded 1 mm and 1 cm.
"""
import json
import sys

def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    g = float(sys.argv[2]) if len(sys.argv) > 2 else 9.81
    walker = json.load(open(sys.argv[1]))["walkers"][0]
    apexes = [step["x"][0][1] + step["x"][0][3] ** 2 / (2 * g) for step in walker["trajectory"]]
    if not apexes:
        sys.exit("no recorded steps (run rlc simulate with --record-walkers 1 --record-steps N)")
    first = apexes[0]
    deviation = [abs(a - first) for a in apexes]
    def first_over(limit):
        return next((i for i, d in enumerate(deviation) if d > limit), None)
    print(json.dumps({
        "steps": walker["steps"],
        "survived": walker["survived"],
        "fall_reason": walker["fall_reason"],
        "apex_first": first,
        "apex_min": min(apexes),
        "apex_max": max(apexes),
        "apex_last": apexes[-1],
        "largest_deviation": max(deviation),
        "first_step_over_1mm": first_over(1e-3),
        "first_step_over_1cm": first_over(1e-2),
        "apex_by_step": apexes[:20],
    }, indent=2))

if __name__ == "__main__":
    main()

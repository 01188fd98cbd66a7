"""The paper's example from Python, cell by cell (the "# %%" markers are cells in Jupyter or an
editor; as a script it runs top to bottom):

    PYTHONPATH=build/release/python python3 examples/notebook.py [--out DIR]

solves the paper's program (examples/compass_gait_robust.json) in process, plots its phase
portraits as the paper's Fig. 9 (DIR/fig9.png), walks it on rough terrain, and compares it with
the survival cycle (examples/compass_gait_survival.json: larger Q, torque headroom, tracked by
stance angle), which the same walkers walk much further.
"""

# %% Set-up
import argparse
import json
import pathlib
import time

import matplotlib

matplotlib.use("Agg")  # files, no display
import matplotlib.pyplot as plt
import numpy as np

import rlc

here = pathlib.Path(__file__).resolve().parent
parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
parser.add_argument("--out", default=".", help="directory for fig9.png (default: here)")
parser.add_argument("--walkers", type=int, default=20)
parser.add_argument("--steps", type=int, default=200)
args = parser.parse_args()
out = pathlib.Path(args.out)
out.mkdir(parents=True, exist_ok=True)


def load(name):
    with open(here / name, encoding="utf-8") as f:
        return json.load(f)


# %% Solve the paper's program (N = 34 knots, K = 5 slopes in [2, 8] deg) from the passive cycle
start = time.monotonic()
robust = rlc.solve(load("compass_gait_robust.json"), progress=True)
print(f"paper's program: {robust['status']}, expected cost-to-go {robust['objective_value']:.4g} "
      f"(from {robust['initial_objective_value']:.4g} at the passive guess; "
      f"{robust['integrated_objective_value']:.4g} re-integrated), "
      f"{robust['solver']['iterations']} iterations, {time.monotonic() - start:.1f} s")

# %% Fig. 9: each leg's angle against its rate along the tape, with every sample's impact
tape = robust.tape
times = np.linspace(tape.t[0], tape.t[-1], 600)
states = tape.state(times)  # the tape's own cubic Hermite interpolant
samples = robust["samples"]
pre = np.array([s["pre_impact_state"] for s in samples])
post = np.array([s["post_impact_state"] for s in samples])
projected = tape.x[[s["projected_knot"] for s in samples]]
fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
for axis, (i, name) in zip(axes, [(0, "stance"), (1, "swing")]):
    j = i + 2  # its rate
    axis.plot(states[:, i], states[:, j], color="0.3", lw=1.2, label="nominal tape")
    axis.plot(pre[:, i], pre[:, j], "o", mfc="none", mec="red", ms=8, label="pre-impact states")
    axis.plot(post[:, i], post[:, j], "+", color="black", ms=10, mew=1.5, label="post-impact states")
    axis.plot(projected[:, i], projected[:, j], "*", color="green", ms=9, label="projected knots")
    axis.set_xlabel(f"{name} angle (rad)")
    axis.set_ylabel(f"{name} rate (rad/s)")
    axis.set_title(f"{name} leg")
    axis.grid(alpha=0.3)
axes[0].legend(loc="best", fontsize=8)
fig.suptitle(f"Fig. 9: the robust limit cycle, K = {len(samples)} slopes in "
             f"[{samples[0]['value']:g}, {samples[-1]['value']:g}] deg")
fig.tight_layout()
fig.savefig(out / "fig9.png", dpi=120)
print(f"wrote {out / 'fig9.png'}")

# %% Walk it on rough terrain: every step's slope drawn from [2, 8] deg, torque clipped at 30 N m
def walk(result, label):
    start = time.monotonic()
    w = rlc.simulate(result, walkers=args.walkers, steps=args.steps, seed=1)
    print(f"{label}: {w['survivors']} of {w['walker_count']} walkers walked {args.steps} steps "
          f"(mean {w['mean_steps']:.1f} steps, {w['index']}-indexed tracking; {time.monotonic() - start:.1f} s)")
    return w


robust_walk = walk(robust, "paper's program")

# %% The survival cycle: the same program with larger Q, 30 % torque headroom, phase tracking
start = time.monotonic()
survival = rlc.solve(load("compass_gait_survival.json"), progress=True)
print(f"survival cycle: {survival['status']}, expected cost-to-go {survival['objective_value']:.4g}, "
      f"{survival['solver']['iterations']} iterations, {time.monotonic() - start:.1f} s")
survival_walk = walk(survival, "survival cycle")

# %% Compared
steps = {name: np.array([w["steps"] for w in result["walkers"]])
         for name, result in [("paper's program", robust_walk), ("survival cycle", survival_walk)]}
print(f"\n{'cycle':<18} {'survival':>9} {'mean steps':>11} {'median':>7}  peak torque")
for name, result in [("paper's program", robust_walk), ("survival cycle", survival_walk)]:
    peak = max(w["max_abs_input"] for w in result["walkers"])
    print(f"{name:<18} {result['survivors'] / result['walker_count']:>9.0%} {steps[name].mean():>11.1f} "
          f"{np.median(steps[name]):>7.0f}  {peak:.1f} N m")

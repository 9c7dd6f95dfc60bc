"""Several swimmers to their own 3-D targets with one field (issue 28): the A pair from the
origin to (20, 0, 0) and (0, 20, 0), three copies of A (``results/group/A_three.toml``) and
the three swimmers of ``A_B_cluster``, and the pair's
schedule applied to perturbed groups (open loop). Writes ``results/group/navigate*.json`` and
the figures ``results/group/navigate_*.png``.

Run: ``python bench/bench_group_navigate.py [--only pair three cluster robust]`` (minutes: every
swimmer is simulated on the full lab-frame model, tens of thousands of t_c).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from symswim.group import (  # noqa: E402
    load_group,
    navigate_group,
    navigation_feedback,
    navigation_robustness,
)

OUT = Path(__file__).resolve().parents[1] / "results" / "group"

CASES = {
    "pair": ("A_pair", [[20.0, 0.0, 0.0], [0.0, 20.0, 0.0]], 0.5, {}),
    "three": (str(OUT / "A_three.toml"), [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]],
              0.3, {}),
    "cluster": ("A_B_cluster", [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]], 0.3,
                {"margin": 1e-4}),
}


def plot_paths(res, path=None, *, ax=None):
    """The simulated 3-D paths of every swimmer, its target and the tolerance."""
    fig = ax.figure if ax is not None else plt.figure(figsize=(6.4, 5.6))
    ax = ax or fig.add_subplot(projection="3d")
    for lab, run, X in zip(res.labels, res.runs, res.targets):
        line, = ax.plot(*run.x.T, label=f"{lab} (end error "
                        f"{np.linalg.norm(run.x[-1] - X):.2f} l)")
        ax.scatter(*X, marker="*", s=80, color=line.get_color())
    ax.scatter(*res.start.T, color="k", s=15, label="start")
    ax.set_xlabel("x / l")
    ax.set_ylabel("y / l")
    ax.set_zlabel("z / l")
    ax.set_title(f"T = {res.T:.4g} t_c (analytic {res.baseline_T:.4g}, one after the other "
                 f"{res.sequential_T:.4g}); verified: {res.verified}", fontsize=8)
    ax.legend(fontsize=7)
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig


def plot_robustness(rob, path=None, *, ax=None, labels=(), tol=0.5):
    """End-point errors of the perturbed groups, one column per swimmer."""
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(5.0, 3.6))
    for i in range(rob.errors.shape[1]):
        ax.scatter(np.full(rob.trials, i) + np.linspace(-0.1, 0.1, rob.trials),
                   rob.errors[:, i], label=labels[i] if labels else None)
    ax.axhline(tol, color="k", ls="--", lw=0.8, label="tol")
    ax.set_yscale("log")
    ax.set_xticks(range(rob.errors.shape[1]), labels or None)
    ax.set_ylabel("end error / l")
    loop = f"feedback (noise {rob.noise:g} l)" if rob.T.size else "open loop"
    ax.set_title(f"perturbed ({100 * rob.rel:g} %, {rob.angle_deg:g} deg), {loop}: "
                 f"{rob.success_rate:.2f} within tol", fontsize=8)
    if path is not None:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig


def navigate_case(case):
    """``navigate_group`` on one case ``(group, targets, tol, options)``, timed: ``(group,
    result, JSON dict)``."""
    group, X, tol, kw = case
    g = load_group(group)
    tic = time.perf_counter()
    res = navigate_group(g, X, tol=tol, **kw)
    return g, res, {"group": group, "wall_s": time.perf_counter() - tic, **res.as_dict()}


def run_case(name):
    g, res, out = navigate_case(CASES[name])
    (OUT / f"navigate_{name}.json").write_text(json.dumps(out, indent=1))
    plot_paths(res, OUT / f"navigate_{name}.png")
    print(name, res.message, f"{out['wall_s']:.0f} s", flush=True)
    return g, res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="*",
                    default=["pair", "three", "cluster", "robust", "feedback"])
    ap.add_argument("--noise", type=float, default=0.1,
                    help="position noise of the feedback's observations (l)")
    ap.add_argument("--trials", type=int, default=5)
    a = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    done = {}
    for name in ("pair", "three", "cluster"):
        if name in a.only or (name == "pair" and {"robust", "feedback"} & set(a.only)):
            done[name] = run_case(name)
    if "robust" in a.only:
        g, res = done["pair"]
        tic = time.perf_counter()
        rob = navigation_robustness(g, res, trials=a.trials, seed=0)
        out = {"wall_s": time.perf_counter() - tic, **rob.as_dict()}
        (OUT / "navigate_robustness.json").write_text(json.dumps(out, indent=1))
        plot_robustness(rob, OUT / "navigate_robustness.png", labels=g.labels, tol=res.tol)
        print("robust", rob.message, f"{out['wall_s']:.0f} s", flush=True)
    if "feedback" in a.only:
        g, res = done["pair"]
        tic = time.perf_counter()
        fb = navigation_feedback(g, res, trials=a.trials, seed=0, noise=a.noise)
        out = {"wall_s": time.perf_counter() - tic, **fb.as_dict()}
        (OUT / "navigate_feedback.json").write_text(json.dumps(out, indent=1))
        plot_robustness(fb, OUT / "navigate_feedback.png", labels=g.labels, tol=res.tol)
        print("feedback", fb.message, f"T mean {np.mean(fb.T):.6g}", f"{out['wall_s']:.0f} s",
              flush=True)


if __name__ == "__main__":
    main()


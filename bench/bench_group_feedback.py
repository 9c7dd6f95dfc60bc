"""The navigated group in closed loop (issue 28 item 3): perturbed groups and thermal noise,
open loop against the end-point corrections of session 6 and the re-planning controller of
:mod:`symswim.group.feedback` (nominal speeds, and speeds estimated online).

Cases (each writes ``results/group/feedback_<case>.json``; ``--plot`` draws
``results/group/feedback_<case>.png`` and ``results/group/robustness_<case>.png`` from them):

* ``pair20``: the A pair to (20, 0, 0) and (0, 20, 0), tol 0.5, 3 % / 3 deg, 5 trials, seed 0
  (the groups of ``results/group/navigate_robustness.json``), camera noise 0.1 l, delay 500,
  sample 1000;
* ``short10``: the A pair to (1, 0, 0) and (0, 1, 0), tol 0.2, 10 % / 10 deg (the case of the
  strict xfail of ``tests/test_group_navigate.py``), noise 0.05 l, delay 100, sample 200;
* ``short3``: the same at 3 % / 3 deg;
* ``pair20sparse``: ``pair20`` re-planned every 5000 t_c only (3 trials), where the speed
  estimate has to carry the prediction between the camera's looks;
* ``thermal``: the short case on the nominal group under thermal noise, xi = 1e4 and 6.8e4
  (swimmer A's physical value, ``docs/group.md``), open loop and re-planned.

Run: ``python bench/bench_group_feedback.py --only pair20 short10 short3 thermal`` (tens of
minutes: every swimmer on the full lab-frame model), then ``--plot``.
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
    group_feedback,
    load_group,
    navigate_group,
    navigation_feedback,
)

OUT = Path(__file__).resolve().parents[1] / "results" / "group"

NAVIGATIONS = {
    "pair20": ([[20.0, 0.0, 0.0], [0.0, 20.0, 0.0]], 0.5),
    "short": ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 0.2),
}

#: case: (navigation, perturbation (rel, deg), trials, camera (noise, delay, sample), methods)
CASES = {
    "pair20": ("pair20", (0.03, 3.0), 5, (0.1, 500.0, 1000.0),
               ["open", "estimated", "nominal"]),
    "short10": ("short", (0.1, 10.0), 5, (0.05, 100.0, 200.0),
                ["open", "corrections", "nominal", "estimated"]),
    "short3": ("short", (0.03, 3.0), 5, (0.05, 100.0, 200.0),
               ["open", "corrections", "estimated"]),
    "pair20sparse": ("pair20", (0.03, 3.0), 3, (0.1, 500.0, 5000.0),
                     ["nominal", "estimated"]),
}

THERMAL = ("short", [1e4, 6.8e4], 4, (0.05, 100.0, 200.0))


def _method(g, res, method, *, rel, deg, trials, noise, delay, sample, langevin=None):
    """One study: a dict with the method's summary (errors, T, cost)."""
    tic = time.perf_counter()
    if method == "corrections":       # session 6: up to three rounds from end points
        r = navigation_feedback(g, res, trials=trials, seed=0, rel=rel, angle_deg=deg,
                                noise=noise)
        d = r.as_dict()
        d["max_errors"] = np.max(r.errors, axis=1).tolist()
    else:
        r = group_feedback(g, res, sample=sample, trials=trials, seed=0, rel=rel,
                           angle_deg=deg, noise=noise, delay=delay, langevin=langevin,
                           estimate=method == "estimated", open_loop=method == "open")
        d = r.as_dict()
        d["max_errors"] = np.max(r.errors, axis=1).tolist()
        d["paths"] = [{"t": t.t[::4].tolist(), "x": t.x[::4].tolist()} for t in r.trials[:2]]
    d["wall_s"] = time.perf_counter() - tic
    d["method"] = method
    print(f"  {method}: {d['message']} ({d['wall_s']:.0f} s)", flush=True)
    return d


def _navigation(name, cache):
    if name not in cache:
        X, tol = NAVIGATIONS[name]
        g = load_group("A_pair")
        tic = time.perf_counter()
        res = navigate_group(g, X, tol=tol, method="schedule")
        print(f"navigation {name}: {res.message} ({time.perf_counter() - tic:.0f} s)",
              flush=True)
        cache[name] = (g, res)
    return cache[name]


def run_case(case, cache):
    nav, (rel, deg), trials, (noise, delay, sample), methods = CASES[case]
    g, res = _navigation(nav, cache)
    out = {"case": case, "navigation": nav, "targets": res.targets.tolist(), "tol": res.tol,
           "T_plan": res.T, "rel": rel, "angle_deg": deg, "trials": trials, "noise": noise,
           "delay": delay, "sample": sample, "methods": {}}
    print(case, flush=True)
    for m in methods:
        out["methods"][m] = _method(g, res, m, rel=rel, deg=deg, trials=trials, noise=noise,
                                    delay=delay, sample=sample)
        (OUT / f"feedback_{case}.json").write_text(json.dumps(out, indent=1))


def run_thermal(cache):
    nav, xis, trials, (noise, delay, sample) = THERMAL
    g, res = _navigation(nav, cache)
    out = {"case": "thermal", "navigation": nav, "targets": res.targets.tolist(),
           "tol": res.tol, "T_plan": res.T, "rel": 0.0, "angle_deg": 0.0, "trials": trials,
           "noise": noise, "delay": delay, "sample": sample, "langevin": xis, "methods": {}}
    print("thermal", flush=True)
    for xi in xis:
        for m in ("open", "estimated"):
            out["methods"][f"{m} xi={xi:g}"] = _method(g, res, m, rel=0.0, deg=0.0,
                                                       trials=trials, noise=noise,
                                                       delay=delay, sample=sample, langevin=xi)
            (OUT / "feedback_thermal.json").write_text(json.dumps(out, indent=1))


def plot_study(data, path=None, *, ax=None):
    """Largest end error of every trial against its time (relative to the plan), one marker
    per method; the tolerance dashed."""
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(5.6, 4.0))
    for j, (name, d) in enumerate(data["methods"].items()):
        T = np.asarray(d["T"]) if d.get("T") else np.full(len(d["max_errors"]), data["T_plan"])
        ok = sum(e <= data["tol"] for e in d["max_errors"])
        ax.scatter(T / data["T_plan"], d["max_errors"], marker="osD^v<>"[j % 7],
                   label=f"{name}: {ok}/{len(d['max_errors'])} within tol")
    ax.axhline(data["tol"], color="k", ls="--", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("T / T of the nominal schedule")
    ax.set_ylabel("largest end error / l")
    extra = f", xi = {data['langevin']}" if "langevin" in data else ""
    ax.set_title(f"{data['case']}: targets {data['targets']}, tol {data['tol']:g}; "
                 f"{100 * data['rel']:g} %, {data['angle_deg']:g} deg{extra}; camera noise "
                 f"{data['noise']:g} l, delay {data['delay']:g}, sample {data['sample']:g}",
                 fontsize=7)
    ax.legend(fontsize=7)
    if path is not None:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig


def plot_paths(data, path=None, *, ax=None):
    """The first trial's true paths (x-y plane) open loop and re-planned."""
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(5.0, 4.6))
    for name, d in data["methods"].items():
        if not d.get("paths"):
            continue
        x = np.asarray(d["paths"][0]["x"])
        for i in range(x.shape[1]):
            ax.plot(x[:, i, 0], x[:, i, 1], lw=0.9, label=f"{name}, swimmer {i + 1}")
    for X in data["targets"]:
        ax.add_patch(plt.Circle(X[:2], data["tol"], fill=False, color="k", lw=0.8))
    ax.set_aspect("equal")
    ax.set_xlabel("x / l")
    ax.set_ylabel("y / l")
    ax.set_title(f"{data['case']}: trial 1, true paths (circles: tol)", fontsize=8)
    ax.legend(fontsize=6)
    if path is not None:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="*", default=[*CASES, "thermal"])
    ap.add_argument("--plot", action="store_true", help="draw the figures from the JSON")
    a = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    if not a.plot:
        cache = {}
        for case in a.only:
            run_thermal(cache) if case == "thermal" else run_case(case, cache)
        return
    for f in sorted(OUT.glob("feedback_*.json")):
        data = json.loads(f.read_text())
        case = data["case"]
        plot_study(data, OUT / f"feedback_{case}.png")
        plot_paths(data, OUT / f"robustness_{case}.png")
        plt.close("all")


if __name__ == "__main__":
    main()

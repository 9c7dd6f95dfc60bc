"""Group navigation with the transients (issue 28 item 2): ``navigate_group(method="auto")``
(the schedule, then the transient OCP started from it, each verified on the full model) on
the A pair to (20, 0, 0) and (0, 20, 0), three copies of A, and ``A_B_cluster``; and why the
cluster's schedule misses (every swimmer's state at the end of every interval of the stored
session-6 schedule, ``results/group/navigate_cluster.json``, against its equilibria).

Writes ``results/group/navigate_ocp_<case>.json`` and ``.png`` and
``results/group/navigate_cluster_diagnosis.json`` and ``.png``.

Run: ``python bench/bench_group_navigate_ocp.py [--only pair three cluster diagnosis]``
(minutes per case: every swimmer is simulated on the full lab-frame model).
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
from bench_group_navigate import navigate_case, plot_paths  # noqa: E402  (this folder)

from symswim.dynamics import quaternion_distance  # noqa: E402
from symswim.equilibria import solve  # noqa: E402
from symswim.group import allocation_3d, load_group  # noqa: E402
from symswim.group.navigation3d import Schedule, start_equilibria  # noqa: E402
from symswim.navigation import lab_orientation, simulate_moving_axis  # noqa: E402
from symswim.navigation.model import field_orientation  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "results" / "group"

CASES = {
    "pair": ("A_pair", [[20.0, 0.0, 0.0], [0.0, 20.0, 0.0]], 0.5, {}),
    # the three swimmers' OCP with the default mesh (2 x 192 elements) did not finish its
    # solves within 20 min at load 9 on 2 cores: a shorter relaxation, longer elements
    "three": (str(OUT / "A_three.toml"), [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]],
              0.3, {"iterations": 3, "budget": 600.0,
                    "ocp_options": {"relax": 1000.0, "element": 60.0}}),
    "cluster": ("A_B_cluster", [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]], 0.3,
                {"margin": 1e-4, "iterations": 2, "budget": 600.0,
                 "ocp_options": {"relax": 1000.0, "element": 60.0}}),
}


def plot_navigation_ocp(res, path=None, *, ax=None):
    """The simulated paths of the returned method (solid) and the controls over time (Ma,
    cos psi, the axis' rate); ``res`` a GroupNavigation."""
    fig = ax.figure if ax is not None else plt.figure(figsize=(10.0, 4.6))
    ax3 = ax or fig.add_subplot(1, 2, 1, projection="3d")
    plot_paths(res, ax=ax3)
    alt = res.alternative
    ax3.set_title(f"{res.method}: T = {res.T:.5g} (verified {res.verified}); "
                  f"{alt.get('method', '-')}: {alt.get('T', float('nan')):.5g}\n"
                  f"allocation {res.baseline_T:.5g}, one after the other "
                  f"{res.sequential_T:.5g}", fontsize=8)
    if ax is None:
        s = res.schedule
        a1 = fig.add_subplot(2, 2, 2)
        a2 = fig.add_subplot(2, 2, 4, sharex=a1)
        a1.stairs(s.Ma, s.t, label="Ma")
        a1.stairs(s.cos_psi * np.max(s.Ma), s.t, label="cos psi (x max Ma)")
        a1.legend(fontsize=7)
        a2.stairs(s.W, s.t, color="C2")
        a2.set_ylabel("axis rate / (1/t_c)")
        a2.set_xlabel("t / t_c")
    if path is not None:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig


def run_case(name):
    g, res, out = navigate_case(CASES[name])
    X, kw = CASES[name][1], CASES[name][3]
    if res.verified or res.method == "ocp":
        shrunk = [np.asarray(x) - res.tol * 0.5 * np.asarray(x) / np.linalg.norm(x) for x in X]
        al = allocation_3d(g, shrunk, start=res.start, margin=kw.get("margin", 1e-3))
        out["allocation_T_to_inner_ball"] = al.T if al.success else None
    (OUT / f"navigate_ocp_{name}.json").write_text(json.dumps(out, indent=1, default=str))
    plot_navigation_ocp(res, OUT / f"navigate_ocp_{name}.png")
    print(name, res.message, f"{out['wall_s']:.0f} s", flush=True)
    return res


def _interval_states(g, s, i, m, eq):
    """Swimmer ``i``'s distance to every stable equilibrium of each interval's driving at
    90 % and at the end of the interval, its position there."""
    f = s.field(m.ratio)
    ends = s.t
    te = np.unique(np.concatenate([ends, ends[1:] - 0.1 * np.diff(ends)])) / m.ratio
    r = simulate_moving_axis(m.swimmer, f, t_end=s.T / m.ratio,
                             q0=lab_orientation(eq.quaternion, f, 0.0), t_eval=te,
                             rtol=1e-7, atol=1e-9)
    rows = []
    for k in range(s.Ma.size):
        st = solve(m.swimmer, Ma=m.ratio * float(s.Ma[k]), cos_psi=float(s.cos_psi[k]))
        for at, tt in (("90%", ends[k + 1] - 0.1 * (ends[k + 1] - ends[k])),
                       ("end", ends[k + 1])):
            j = int(np.argmin(np.abs(r.t - tt / m.ratio)))
            q = field_orientation(r.q[j], f, r.t[j])
            rows.append({"interval": k, "turn": bool(s.turn[k]), "at": at, "t": float(tt),
                         "Ma": float(s.Ma[k]), "cos_psi": float(s.cos_psi[k]),
                         "n_stable": len(st.stable),
                         "distance_to_stable": [float(quaternion_distance(
                             np.array([e.quaternion]), q)[0]) for e in st.stable],
                         "x": (r.x[j] * m.length_ratio).tolist()})
    return rows, r


def diagnose_cluster():
    """The stored session-6 schedule of the cluster, simulated once more (module docstring)."""
    d = json.loads((OUT / "navigate_cluster.json").read_text())
    s = Schedule(t=np.array(d["t"]), axis=np.array(d["axis"]), axis_end=np.array(d["axis_end"]),
                 Ma=np.array(d["Ma"]), cos_psi=np.array(d["cos_psi"]), turn=np.array(d["turn"]),
                 W=np.array(d["turn_rate"]))
    g = load_group("A_B_cluster")
    tic = time.perf_counter()
    eqs = start_equilibria(g, float(s.Ma[0]), float(s.cos_psi[0]))
    out, runs = {"t": s.t.tolist(), "turn": s.turn.tolist()}, []
    for i, (m, eq) in enumerate(zip(g.members, eqs)):
        rows, r = _interval_states(g, s, i, m, eq)
        out[m.label] = rows
        runs.append(r)
    out["wall_s"] = time.perf_counter() - tic
    (OUT / "navigate_cluster_diagnosis.json").write_text(json.dumps(out, indent=1))
    plot_diagnosis(out, g.labels, OUT / "navigate_cluster_diagnosis.png")
    for lab in g.labels:
        for row in out[lab]:
            print(lab, row["interval"], row["turn"], row["at"], row["n_stable"],
                  np.round(row["distance_to_stable"], 3), np.round(row["x"], 2))
    return out


def plot_diagnosis(out, labels, path=None, *, ax=None):
    """Distance to the nearest stable equilibrium at the end of each interval, per swimmer."""
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(6.0, 3.6))
    for lab in labels:
        rows = [r for r in out[lab] if r["at"] == "end"]
        ax.semilogy([r["interval"] for r in rows],
                    [min(r["distance_to_stable"], default=np.nan) for r in rows], "o-",
                    label=lab)
    ax.set_xlabel("interval (phase, turn, phase, ...)")
    ax.set_ylabel("distance to the nearest stable eq.")
    ax.legend(fontsize=7)
    ax.set_title("A_B_cluster, session-6 schedule: on its equilibrium at each interval end?",
                 fontsize=8)
    if path is not None:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="*", default=["pair", "three", "diagnosis", "cluster"])
    a = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    for name in a.only:
        if name == "diagnosis":
            diagnose_cluster()
        else:
            run_case(name)


if __name__ == "__main__":
    main()

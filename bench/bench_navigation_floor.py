"""A plan along the floor verified with wall hydrodynamics (issue 30 item 4; floor brief of
session 7): swimmer A's wall-aware reduced model (``symswim.navigation.floor``), its error
against the full model, and plans along the floor verified on the full model.

    python bench/bench_navigation_floor.py [map] [azimuth] [error] [plan] [--out=results/navigation]

``map`` measures (or reads from the cache) A's map at the planner's driving on the default
floor table and writes ``floor_map_A.json`` and ``floor_map_A.png``; ``azimuth`` checks that
the mean velocity does not depend on the axis' azimuth (nor on the field's phase relative to
the wall); ``error`` compares the reduced model's path with the full simulation, straight and
turning; ``plan`` plans along the floor near contact and at the session-6 case ``--wall=-3``
and verifies on the full model (``floor_plan_*.json``, ``floor_plan_*.png``). Run one part at
a time on a shared machine (minutes each).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

# one BLAS thread (bench/bench_walls_floor.py: threaded BLAS spins on a shared machine)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import matplotlib  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from symswim import load_swimmer  # noqa: E402
from symswim.fluid.floor import floor_for  # noqa: E402
from symswim.navigation.field import AxisPath, MovingAxisField, default_frame  # noqa: E402
from symswim.navigation.floor import floor_model, mean_axis_velocity  # noqa: E402
from symswim.navigation.model import (  # noqa: E402
    MovingAxisModel,
    lab_orientation,
    simulate_moving_axis,
)
from symswim.navigation.obstacles import Cylinder, Obstacles  # noqa: E402
from symswim.navigation.planner import plan_navigation  # noqa: E402
from symswim.navigation.reduced import reduced_model  # noqa: E402

A = load_swimmer("A")
#: The planner's default along a floor: Ma capped at 0.8 of the free step-out, psi = 90 deg
FRACTION = 0.8


def _write(out, name, data):
    out.mkdir(parents=True, exist_ok=True)
    (out / name).write_text(json.dumps(data, indent=1))
    print(f"wrote {out / name}", flush=True)


def the_model(z=0.0):
    free = reduced_model(A, cos_psi_bounds=(0, 0))
    base = reduced_model(A, Ma_bounds=(0, FRACTION * free.Ma), cos_psi_bounds=(0, 0))
    return floor_model(A, floor_for(A, z=z), base)


def part_map(out):
    m = the_model()
    fm, v0 = m.map, m.base.v_ax
    _write(out, "floor_map_A.json", dict(m.as_dict(), v_free=v0))
    gap = fm.heights - fm.offset
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.6), sharex=True)
    names = ("along the axis", "sideways (e_z x n)", "up")
    for j, ax in enumerate(axs):
        for r, (lab, st) in enumerate((("-W", "--"), ("0", "-o"), ("+W", ":"))):
            ax.plot(gap, fm.velocities[:, r, j] / v0, st, label=f"rate {lab}")
        ax.set_xscale("log")
        ax.set_xticks([0.3, 1.0, 3.0], ["0.3", "1", "3"])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("mean gap [l]")
        ax.set_title(names[j])
        ax.grid(alpha=0.3)
    axs[0].set_ylabel("mean velocity / free speed")
    axs[0].legend()
    fig.suptitle(f"swimmer A along a floor: Ma = {m.Ma:.4g}, psi = 90 deg, W = {m.W_safe:.3g}")
    fig.tight_layout()
    fig.savefig(out / "floor_map_A.png", dpi=120)
    print(m.message)


def _mean_run(model, eq, field, H, turns):
    T = 2 * math.pi / eq.Ma
    r = simulate_moving_axis(model, field, t_end=turns * T, q0=lab_orientation(
        eq.quaternion, field), x0=[0, 0, H], t_eval=np.linspace((turns - 1) * T, turns * T, 65),
        rtol=1e-7, atol=1e-10)
    return mean_axis_velocity(model, r, field, (turns - 1) * T, turns * T), r


def part_azimuth(out):
    """The axis along e_y with the default frame of e_y (the field's phase relative to the
    wall a quarter turn off the map's) at one height: the mean velocity against the map."""
    m = the_model()
    fl, eq = floor_for(A, z=0.0), m.equilibrium
    model = MovingAxisModel(A, wall=fl)
    rows = []
    for k in (2, 4):
        H = float(m.map.heights[k])
        for n in ((1.0, 0, 0), (0, 1.0, 0), (-0.6, 0.8, 0)):
            f = MovingAxisField(AxisPath(t=[0.0], axes=[n], frame0=default_frame(n)),
                                Ma=eq.Ma, cos_psi=eq.cos_psi)
            v, _ = _mean_run(model, eq, f, H, 3)
            vm = m.velocity(n, [0, 0, 0], [0, 0, H])
            rows.append({"H": H, "axis": list(n), "v_axis_frame": v.tolist(),
                         "map": [float(vm @ np.asarray(n)), float(vm @ np.cross([0, 0, 1], n)),
                                 float(vm[2])],
                         "difference_over_v_free": float(np.linalg.norm(
                             v - [vm @ np.asarray(n), vm @ np.cross([0, 0, 1], n), vm[2]])
                             / m.base.v_ax)})
            print(rows[-1], flush=True)
    _write(out, "floor_azimuth_A.json", {"rows": rows, "note": "default_frame(n) puts the "
                                         "field's phase relative to the wall differently for "
                                         "each azimuth; the map was measured along e_x"})


def _compare(m, fl, omega, turns, H0):
    """Full simulation against the reduced model: axis from e_x turning at ``omega`` about
    e_z for ``turns`` field turns from the periodic response at H0."""
    eq = m.equilibrium
    T = 2 * math.pi / eq.Ma
    t_end = turns * T
    path = AxisPath.turning(n0=(1.0, 0, 0), about=(0, 0, 1.0), rate=omega, t_end=t_end,
                            frame0=m.axis_frame((1.0, 0, 0))) if omega else AxisPath(
        t=[0.0], axes=[(1.0, 0, 0)], frame0=m.axis_frame((1.0, 0, 0)))
    f = MovingAxisField(path, Ma=eq.Ma, cos_psi=eq.cos_psi)
    x0 = [0.0, 0.0, fl.z + H0]
    t0 = time.perf_counter()
    r = simulate_moving_axis(A, f, t_end=t_end, q0=lab_orientation(m.reference(x0), f), x0=x0,
                             wall=fl, t_eval=np.arange(turns + 1) * T, rtol=1e-7, atol=1e-10)
    sec = time.perf_counter() - t0
    xr = m.propagate(x0, [1.0, 0, 0], [[0, 0, omega]] * turns, T)
    err = np.linalg.norm(r.x - xr, axis=1)
    travelled = np.linalg.norm(np.diff(xr, axis=0), axis=1).sum()
    return {"omega": omega, "turns": turns, "H0": H0, "x_full": r.x.tolist(),
            "x_reduced": xr.tolist(), "error": err.tolist(), "travelled": float(travelled),
            "final_error_over_travelled": float(err[-1] / travelled),
            "final_height_full": float(r.x[-1, 2] - fl.z),
            "final_height_reduced": float(xr[-1, 2] - fl.z), "seconds": sec,
            "success": r.success}


def part_error(out):
    m = the_model()
    fl = floor_for(A, z=0.0)
    rows = []
    for H0 in (float(m.map.heights[2]), float(m.map.heights[5])):
        for om in (0.0, m.W_safe, -m.W_safe):
            rows.append(_compare(m, fl, om, 8, H0))
            print({k: v for k, v in rows[-1].items() if not k.startswith("x_")}, flush=True)
    _write(out, "floor_error_A.json", {"rows": rows, "Ma": m.Ma, "W_safe": m.W_safe})


#: The plans: near contact (mean gap about 0.3 l at the start) and the session-6 case
PLANS = {"near": dict(z=-1.38, target=(3.0, 0.0, 0.0), tol=0.25),
         "wall3": dict(z=-3.0, target=(3.0, 0.0, 0.0), tol=0.25),
         "post": dict(z=-1.38, target=(3.0, 0.0, 0.0), tol=0.25, obstacles=Obstacles(
             cylinders=(Cylinder((1.5, 0.1, 0.0), (0.0, 0.0, 1.0), 0.4),), clearance=0.1))}


def part_plan(out, names=None):
    names = names or [a for a in sys.argv[2:] if a in PLANS] or ("near", "wall3")
    for name in names:
        spec = PLANS[name]
        t0 = time.perf_counter()
        fl = floor_for(A, z=spec["z"])
        p = plan_navigation(A, start=[0, 0, 0], target=list(spec["target"]), tol=spec["tol"],
                            wall=fl, N=24, cos_psi_bounds=(0, 0),
                            obstacles=spec.get("obstacles"))
        d = dict(p.as_dict(), seconds=time.perf_counter() - t0, floor_z=spec["z"])
        v = p.verification
        if v is not None:
            d["verification_path"] = {"t": v.t.tolist(), "x": v.x.tolist()}
        d["obstacles"] = None if p.obstacles is None else repr(p.obstacles)
        _write(out, f"floor_plan_{name}.json", d)
        print(name, p.message, f"T = {p.T:.5g}", flush=True)
        _plot_plan(p, spec, out / f"floor_plan_{name}.png")


def _plot_plan(p, spec, path):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    v = p.verification
    a1.plot(p.x_plan[:, 0], p.x_plan[:, 1], "o-", ms=3, label="reduced (plan)")
    if v is not None:
        a1.plot(v.x[:, 0], v.x[:, 1], "-", lw=1, label="full model with the wall")
    th = np.linspace(0, 2 * np.pi, 100)
    a1.plot(p.target[0] + p.tol * np.cos(th), p.target[1] + p.tol * np.sin(th), "k:",
            label="target tolerance")
    for k in range(0, len(p.axis), max(1, len(p.axis) // 8)):
        a1.arrow(p.x_plan[k, 0], p.x_plan[k, 1], 0.15 * p.axis[k, 0], 0.15 * p.axis[k, 1],
                 width=0.005, color="C2")
    for c in (p.obstacles.cylinders if p.obstacles is not None else ()):
        a1.add_patch(plt.Circle(c.point[:2], c.radius, color="0.7"))
    a1.set_aspect("equal")
    a1.set_xlabel("x [l]")
    a1.set_ylabel("y [l]")
    a1.legend(fontsize=8)
    a1.set_title("along the floor (arrows: the field's axis)")
    t = np.linspace(0, p.T, len(p.x_plan))
    a2.plot(t, p.x_plan[:, 2] - spec["z"], "o-", ms=3, label="reduced: height")
    if v is not None:
        a2.plot(v.t, v.x[:, 2] - spec["z"], "-", lw=1, label="full: height")
        a2.axhline(v.gap_min, color="C3", ls="--", lw=0.8,
                   label=f"full: smallest gap {v.gap_min:.3g}")
    a2.axhline(0, color="k", lw=0.5)
    a2.set_xlabel("t [t_c]")
    a2.set_ylabel("[l]")
    a2.legend(fontsize=8)
    a2.set_title(p.message[:70], fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


PARTS = {"map": part_map, "azimuth": part_azimuth, "error": part_error, "plan": part_plan}

if __name__ == "__main__":
    out = Path("results/navigation")
    parts = []
    for a in sys.argv[1:]:
        if a.startswith("--out="):
            out = Path(a.split("=", 1)[1])
        else:
            parts.append(a)
    for p in [q for q in parts if q in PARTS] or ["map"]:
        PARTS[p](out)

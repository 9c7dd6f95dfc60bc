"""Dynamics near the floor (issue 30, items 2-3): the floor table's accuracy and cost, swimmer
A swimming along a floor, the heavy ABF of the gravity study sedimenting and swimming along
it, and the axis normal to the wall.

    python bench/bench_walls_floor.py [table] [along] [heavy] [normal] [--out=results/walls]

Each part writes ``floor_<part>.json`` (and a figure) into the output folder. The floor table
of swimmer A (``symswim.fluid.floor.DEFAULT_TABLE``) is built once (a few minutes) and kept in
the user's cache directory. Run one part at a time on a shared machine.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from symswim import load_swimmer, solve  # noqa: E402
from symswim.fluid import to_body_axes, wall_resistance  # noqa: E402
from symswim.fluid.blobs import blob_body  # noqa: E402
from symswim.fluid.floor import DEFAULT_TABLE, Repulsion, correction_at, floor_for  # noqa: E402
from symswim.gravity import HeavySwimmer  # noqa: E402
from symswim.linalg import quat_to_rot  # noqa: E402
from symswim.navigation.field import AxisPath, MovingAxisField  # noqa: E402
from symswim.navigation.model import lab_orientation, simulate_moving_axis  # noqa: E402
from symswim.shapes import shape_from_geometry  # noqa: E402

MA, COS_PSI = 0.015, 0.01
RTOL, ATOL = 1e-7, 1e-10


def _write(out, name, data):
    out.mkdir(parents=True, exist_ok=True)
    (out / name).write_text(json.dumps(data, indent=1))
    print(f"wrote {out / name}", flush=True)


# -- the table: accuracy at off-grid poses, against the blobs and the BEM; cost --------------

def _random_poses(n, seed=0):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    lo, hi = DEFAULT_TABLE["gap_range"]
    return d / np.linalg.norm(d, axis=1, keepdims=True), lo * (hi / lo) ** rng.random(n)


def table_accuracy(fl, sw, n=48):
    """Relative Frobenius error of the 6x6 mobility (table against a direct blob solve) at
    ``n`` random directions and log-uniform random gaps."""
    body = blob_body(shape_from_geometry(dict(sw.metadata["geometry"])),
                     spacing=DEFAULT_TABLE["spacing"])
    dirs, gaps = _random_poses(n)
    rows, t_direct = [], 0.0
    for nb, g in zip(dirs, gaps):
        R = _rotation_with_normal(nb)
        H = g - fl.gap(np.zeros(3), R)
        t0 = time.perf_counter()
        direct = fl.free + correction_at(body, H, nb)
        t_direct += time.perf_counter() - t0
        tab = fl.mobility(np.array([0.0, 0.0, H]), R)
        rows.append({"gap": float(g), "normal": nb.tolist(),
                     "error": float(np.linalg.norm(tab - direct) / np.linalg.norm(direct)),
                     "error_of_correction": float(np.linalg.norm(tab - direct)
                                                  / np.linalg.norm(direct - fl.free))})
    return rows, t_direct / n


def _rotation_with_normal(nb):
    """A body-to-lab rotation ``R`` with ``R^T e_z = nb``."""
    from symswim.fluid.floor import frame_with_normal

    return frame_with_normal(nb)


def bem_check(fl, sw, poses=((1.5, 0.0), (1.5, 90.0), (2.5, 45.0))):
    """The floor's mobility against the boundary integral with Blake's image (600 panels)."""
    shape = shape_from_geometry(dict(sw.metadata["geometry"]))
    rows = []
    for H, tilt in poses:
        res = wall_resistance(shape, height=H, tilt=tilt, panels=600)
        M11, M12, M22 = res.mobility() if hasattr(res, "mobility") else _mob(res)
        Mb = to_body_axes(np.block([[M11, M12], [M12.T, M22]]), tilt)
        t = math.radians(tilt)
        nb = np.array([-math.sin(t), 0.0, math.cos(t)])
        R = _rotation_with_normal(nb)
        ours = fl.mobility(np.array([0.0, 0.0, H]), R)
        rows.append({"height": H, "tilt": tilt, "gap": fl.gap(np.array([0, 0, H]), R),
                     "difference": float(np.linalg.norm(ours - Mb) / np.linalg.norm(Mb)),
                     "bem_error_estimate": float(res.error_estimate),
                     "wall_effect": float(np.linalg.norm(Mb - fl.free) / np.linalg.norm(Mb))})
        print(rows[-1], flush=True)
    return rows


def _mob(res):
    from symswim.hydro import mobility_blocks

    return mobility_blocks(res.D11, res.D12, res.D22)


def cost(fl, sw):
    """Seconds of one floor mobility look-up and of one field turn near the floor."""
    R, x = np.eye(3), np.array([0.0, 0.0, 1.5])
    t0 = time.perf_counter()
    for _ in range(200):
        fl.mobility(x, R)
        fl.wrench(x, R)
    lookup = (time.perf_counter() - t0) / 200
    field, q0 = _field_and_start(sw, (1.0, 0.0, 0.0))
    t0 = time.perf_counter()
    run = simulate_moving_axis(sw, field, t_end=2 * math.pi / MA, q0=q0, x0=[0, 0, 1.5],
                               wall=fl, n_out=41, rtol=RTOL, atol=ATOL)
    return {"lookup_seconds": lookup, "turn_seconds": time.perf_counter() - t0,
            "turn_nfev": run.nfev, "turn_success": run.success}


def part_table(out):
    sw = load_swimmer("A")
    t0 = time.perf_counter()
    fl = floor_for(sw)
    build = time.perf_counter() - t0
    rows, direct = table_accuracy(fl, sw)
    err = np.array([r["error"] for r in rows])
    gaps = np.array([r["gap"] for r in rows])
    bins = {f"{lo:g}-{hi:g}": float(err[(gaps >= lo) & (gaps < hi)].max())
            for lo, hi in ((0.07, 0.2), (0.2, 0.5), (0.5, 1.5), (1.5, 3.0))
            if np.any((gaps >= lo) & (gaps < hi))}
    data = {"table": dict(fl.table.stats), "options": {k: v for k, v in DEFAULT_TABLE.items()},
            "build_or_read_seconds": build, "direct_blob_seconds": direct,
            "max_error": float(err.max()), "median_error": float(np.median(err)),
            "max_error_by_gap": bins, "poses": rows, "cost": cost(fl, sw),
            "bem": bem_check(fl, sw)}
    _write(out, "floor_table.json", data)


# -- swimming along the floor ---------------------------------------------------------------

def _field_and_start(sw, axis, Ma=MA, cos_psi=COS_PSI, pick=max):
    field = MovingAxisField(AxisPath.fixed(axis), Ma=Ma, cos_psi=cos_psi)
    stable = solve(sw, Ma=Ma, cos_psi=cos_psi).stable
    e = pick(stable, key=lambda s: s.v_ax)
    return field, lab_orientation(e.quaternion, field)


def mean_over_last_turn(run, Ma):
    period = 2 * math.pi / Ma
    i = int(np.searchsorted(run.t, run.t[-1] - period * (1 - 1e-9)))
    return (run.x[-1] - run.x[i]) / (run.t[-1] - run.t[i]), i


def along_floor(sw, fl, heights, turns=2):
    """Swimmer A, axis along the floor (lab x), no gravity: mean velocity over the last of
    ``turns`` field turns, started at the reference height ``H``."""
    field, q0 = _field_and_start(sw, (1.0, 0.0, 0.0))
    T = 2 * math.pi / MA
    free = simulate_moving_axis(sw, field, t_end=turns * T, q0=q0, n_out=40 * turns + 1)
    v0, _ = mean_over_last_turn(free, MA)
    rows = []
    for H in heights:
        t0 = time.perf_counter()
        run = simulate_moving_axis(sw, field, t_end=turns * T, q0=q0, x0=[0, 0, H], wall=fl,
                                   n_out=40 * turns + 1, rtol=RTOL, atol=ATOL)
        v, i = mean_over_last_turn(run, MA)
        gaps = [fl.gap(x, quat_to_rot(q)) for x, q in zip(run.x[i:], run.q[i:])]
        rows.append({"H_start": H, "H_mean": float(run.x[i:, 2].mean()),
                     "gap_mean": float(np.mean(gaps)), "gap_min": float(np.min(gaps)),
                     "v": v.tolist(), "success": run.success,
                     "seconds": time.perf_counter() - t0})
        print(rows[-1], flush=True)
    return v0, rows


def ten_percent_height(rows, v0):
    """The mean height below which the speed along the axis differs from the free one by more
    than 10 % (linear interpolation between the runs), or NaN."""
    H = np.array([r["H_mean"] for r in rows])
    dev = np.array([abs(r["v"][0] / v0[0] - 1) for r in rows])
    order = np.argsort(H)
    H, dev = H[order], dev[order]
    for k in range(len(H) - 1, 0, -1):
        if dev[k - 1] >= 0.1 > dev[k]:
            return float(H[k - 1] + (0.1 - dev[k - 1]) * (H[k] - H[k - 1]) / (dev[k] - dev[k - 1]))
    return math.nan


def part_along(out):
    sw = load_swimmer("A")
    fl = floor_for(sw)
    heights = (1.25, 1.4, 1.6, 2.0, 2.5, 3.0, 4.0, 6.0)
    v0, rows = along_floor(sw, fl, heights)
    h10 = ten_percent_height(rows, v0)
    _write(out, "floor_along_A.json", {"Ma": MA, "cos_psi": COS_PSI, "axis": [1, 0, 0],
                                        "v_free": v0.tolist(), "rows": rows,
                                        "height_10_percent": h10})
    H = [r["H_mean"] for r in rows]
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, lab in ((0, "along the axis (x)"), (1, "sideways, along the floor (y)"),
                   (2, "normal to the floor (z)")):
        ax.plot(H, [r["v"][k] / abs(v0[0]) for r in rows], "o-", label=lab)
    ax.axhline(np.sign(v0[0]), color="0.6", lw=0.8)
    if math.isfinite(h10):
        ax.axvline(h10, color="k", ls=":", label=f"10 % speed change, H = {h10:.2f} l")
    ax.set_xlabel("mean height of the reference point above the floor H [l]")
    ax.set_ylabel("mean velocity / free-space speed")
    ax.set_title(f"swimmer A along a floor (Ma = {MA}, cos psi = {COS_PSI}, no gravity)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "floor_along_A.png", dpi=130)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--out=")]
    outs = [a.split("=", 1)[1] for a in sys.argv[1:] if a.startswith("--out=")]
    out = Path(outs[0] if outs else "results/walls")
    parts = {"table": part_table, "along": part_along}
    for name in args or ["table"]:
        parts[name](out)

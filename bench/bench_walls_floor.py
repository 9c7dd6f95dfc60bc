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
import os
import sys
import time
from pathlib import Path

# one BLAS thread: the blob solves are small, and threaded BLAS on a shared 2-core machine
# spends more time spinning than computing (measured: a 98-blob solve 0.77 s threaded, 0.056 s
# with one thread)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import matplotlib
import numpy as np  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from symswim import load_swimmer, solve  # noqa: E402
from symswim.fluid import to_body_axes, wall_resistance  # noqa: E402
from symswim.fluid.blobs import blob_body  # noqa: E402
from symswim.fluid.floor import (  # noqa: E402
    DEFAULT_TABLE,
    Repulsion,
    correction_at,
    floor_for,
    frame_with_normal,
)
from symswim.gravity import HeavySwimmer  # noqa: E402
from symswim.linalg import quat_to_rot  # noqa: E402
from symswim.navigation.field import AxisPath, MovingAxisField  # noqa: E402
from symswim.navigation.model import lab_orientation, simulate_moving_axis  # noqa: E402
from symswim.shapes import shape_from_geometry  # noqa: E402
from symswim.swimmer import Swimmer  # noqa: E402

MA, COS_PSI = 0.015, 0.01
#: The finer table of ``table_fine``, the default since session 6; ``--coarse`` runs ``along``
#: and ``normal`` with the first, coarser default into ``*_coarse.json`` (the results'
#: sensitivity to the table)
FINE = dict(DEFAULT_TABLE, n_theta=6, n_phi=12, n_gaps=7)  # = DEFAULT_TABLE since session 6
#: The first, coarser default (the ``table`` part's ``floor_table.json`` measured it)
COARSE = dict(DEFAULT_TABLE, n_theta=4, n_phi=8, n_gaps=6)
OPTIONS = {"table": None, "suffix": ""}
#: Heights of the chart with the axis normal to the floor (contact at about 1.47 l)
NORMAL_HEIGHTS = (1.56, 1.62, 1.7, 1.85, 2.0, 2.3, 2.7, 3.2, 4.0, 5.0, 7.0)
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


def table_accuracy(fl, sw, n=24):
    """Relative Frobenius error of the 6x6 mobility (table against a direct blob solve) at
    ``n`` random directions and log-uniform random gaps (the same poses for every table)."""
    body = blob_body(shape_from_geometry(dict(sw.metadata["geometry"])),
                     spacing=DEFAULT_TABLE["spacing"])
    dirs, gaps = _random_poses(n)
    rows, t_direct = [], 0.0
    for nb, g in zip(dirs, gaps):
        R = frame_with_normal(nb)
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


def bem_check(fl, sw, poses=((1.5, 90.0), (2.5, 45.0))):
    """The floor's mobility against the boundary integral with Blake's image (600 panels)."""
    shape = shape_from_geometry(dict(sw.metadata["geometry"]))
    rows = []
    for H, tilt in poses:
        res = wall_resistance(shape, height=H, tilt=tilt, panels=600)
        M11, M12, M22 = res.mobility()
        Mb = to_body_axes(np.block([[M11, M12], [M12.T, M22]]), tilt)
        t = math.radians(tilt)
        nb = np.array([-math.sin(t), 0.0, math.cos(t)])
        R = frame_with_normal(nb)
        ours = fl.mobility(np.array([0.0, 0.0, H]), R)
        rows.append({"height": H, "tilt": tilt, "gap": fl.gap(np.array([0, 0, H]), R),
                     "difference": float(np.linalg.norm(ours - Mb) / np.linalg.norm(Mb)),
                     "bem_error_estimate": float(res.error_estimate),
                     "wall_effect": float(np.linalg.norm(Mb - fl.free) / np.linalg.norm(Mb))})
        print(rows[-1], flush=True)
    return rows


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
    fl = floor_for(sw, table=COARSE)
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


def part_table_fine(out):
    """A finer direction grid (6 x 12 instead of 4 x 8, 504 solves): does the error drop?"""
    sw = load_swimmer("A")
    opts = FINE
    t0 = time.perf_counter()
    fl = floor_for(sw, table=opts)
    build = time.perf_counter() - t0
    rows, _ = table_accuracy(fl, sw)
    err = np.array([r["error"] for r in rows])
    gaps = np.array([r["gap"] for r in rows])
    bins = {f"{lo:g}-{hi:g}": float(err[(gaps >= lo) & (gaps < hi)].max())
            for lo, hi in ((0.07, 0.2), (0.2, 0.5), (0.5, 1.5), (1.5, 3.0))
            if np.any((gaps >= lo) & (gaps < hi))}
    _write(out, "floor_table_fine.json", {"options": opts, "build_or_read_seconds": build,
                                          "max_error": float(err.max()),
                                          "median_error": float(np.median(err)),
                                          "max_error_by_gap": bins, "poses": rows})


# -- swimming along the floor ---------------------------------------------------------------

def _field_and_start(sw, axis, Ma=MA, cos_psi=COS_PSI, pick=max):
    field = MovingAxisField(AxisPath.fixed(axis), Ma=Ma, cos_psi=cos_psi)
    stable = solve(sw, Ma=Ma, cos_psi=cos_psi).stable
    e = pick(stable, key=lambda s: s.v_ax)
    return field, lab_orientation(e.quaternion, field)


def mean_over_last_turn(run, Ma):
    period = 2 * math.pi / Ma
    i = int(np.searchsorted(run.t, run.t[-1] - period * (1 + 1e-9)))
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
    fl = floor_for(sw, table=OPTIONS["table"])
    heights = (1.25, 1.4, 1.6, 2.0, 2.5, 3.0, 4.0, 6.0)
    v0, rows = along_floor(sw, fl, heights)
    h10 = ten_percent_height(rows, v0)
    _write(out, f"floor_along_A{OPTIONS['suffix']}.json",
           {"Ma": MA, "cos_psi": COS_PSI, "axis": [1, 0, 0], "v_free": v0.tolist(),
            "rows": rows, "height_10_percent": h10})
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
    fig.savefig(out / f"floor_along_A{OPTIONS['suffix']}.png", dpi=130)


# -- the heavy ABF of the gravity study: sedimentation and swimming along the floor -----------

#: The floor's repulsion for the ABF in SI: 8e-6 J/m^2 at contact, decay length 0.05 l
#: (250 nm at l = 5 um; a soft double-layer-like repulsion, stated assumption)
REPULSION_SI = {"energy_per_area": 8e-6, "range_l": 0.05}


def heavy_setup(sw, B, frequency, scale=1.0):
    """Loads, repulsion (non-dimensional at the field ``B`` [T]; ``scale`` times the energy
    of :data:`REPULSION_SI`), Ma and the time unit."""
    heavy = HeavySwimmer()
    tc = heavy.time_unit(B)
    Ma = 2 * math.pi * frequency * tc
    fast = max(solve(sw, Ma=MA, cos_psi=COS_PSI).stable, key=lambda e: e.v_ax)
    loads = heavy.loads(B, -fast.e3, gravity=(0.0, 0.0, -1.0))  # bottom-heavy along the axis
    strength = scale * REPULSION_SI["energy_per_area"] * heavy.length**2 / (heavy.moment * B)
    return heavy, loads, Repulsion(strength, REPULSION_SI["range_l"]), Ma, tc


def heavy_run(sw, B, frequency, *, turns=8, H0=1.6, scale=1.0):
    """The heavy ABF released at the reference height ``H0`` above the floor, the field
    rotating about the lab x (along the floor): sedimentation, then swimming on the floor."""
    heavy, loads, rep, Ma, tc = heavy_setup(sw, B, frequency, scale)
    fl = floor_for(sw, z=0.0, repulsion=rep)
    stable = solve(sw, Ma=Ma, cos_psi=COS_PSI).stable
    field = MovingAxisField(AxisPath.fixed((1.0, 0.0, 0.0)), Ma=Ma, cos_psi=COS_PSI)
    q0 = lab_orientation(max(stable, key=lambda e: e.v_ax).quaternion if stable
                         else [0.0, 0.0, 0.0, 1.0], field)
    T = 2 * math.pi / Ma
    t0 = time.perf_counter()
    run = simulate_moving_axis(sw, field, t_end=turns * T, q0=q0, x0=[0, 0, H0], wall=fl,
                               loads=loads, n_out=20 * turns + 1, rtol=RTOL, atol=ATOL)
    v, i = mean_over_last_turn(run, Ma)
    gaps = np.array([fl.gap(x, quat_to_rot(q)) for x, q in zip(run.x, run.q)])
    u = heavy.velocity_unit(B)
    return {"B_T": B, "frequency_Hz": frequency, "Ma": Ma, "stable_in_free_space": bool(stable),
            "success": run.success, "t_s": (run.t * tc).tolist(),
            "height_um": (run.x[:, 2] * heavy.length * 1e6).tolist(),
            "gap_um": (gaps * heavy.length * 1e6).tolist(),
            "gap_last_turn_um": float(gaps[i:].mean() * heavy.length * 1e6),
            "v_um_s": (v * u * 1e6).tolist(), "axial_um_s": float(v[0] * u * 1e6),
            "sideways_um_s": float(v[1] * u * 1e6), "normal_um_s": float(v[2] * u * 1e6),
            "rolls": bool(abs(v[1]) > abs(v[0])), "repulsion": rep.as_dict(),
            "repulsion_scale": scale,
            "seconds": time.perf_counter() - t0}


def part_heavy(out):
    sw = load_swimmer("A")
    rows = []
    for B, f in ((2e-3, 10.0), (2e-3, 40.0), (2e-3, 80.0), (1e-3, 40.0), (5e-3, 40.0)):
        rows.append(heavy_run(sw, B, f))
        r = rows[-1]
        print({k: r[k] for k in ("B_T", "frequency_Hz", "Ma", "gap_last_turn_um", "axial_um_s",
                                 "sideways_um_s", "normal_um_s", "rolls", "seconds")},
              flush=True)
    _write(out, "floor_heavy_ABF.json", {"repulsion_SI": REPULSION_SI, "rows": rows,
                                         "heavy": HeavySwimmer().__dict__})
    _plot_heavy(rows, out / "floor_heavy_ABF.png")


def part_heavy_plot(out):
    """Redraw ``floor_heavy_ABF.png`` from ``floor_heavy_ABF.json``."""
    rows = json.loads((out / "floor_heavy_ABF.json").read_text())["rows"]
    _plot_heavy(rows, out / "floor_heavy_ABF.png")


def part_heavy_gap(out):
    """The resting height set by the repulsion: 2 mT, 40 Hz, the repulsion energy scaled by 1,
    30 and 1000 (resting gaps about 0.2, 0.37, 0.55 l)."""
    sw = load_swimmer("A")
    rows = []
    for scale in (30.0, 1000.0):
        rows.append(heavy_run(sw, 2e-3, 40.0, scale=scale, H0=2.0))
        r = rows[-1]
        print({k: r[k] for k in ("repulsion_scale", "gap_last_turn_um", "axial_um_s",
                                 "sideways_um_s", "normal_um_s", "rolls")}, flush=True)
    _write(out, "floor_heavy_ABF_gap.json", {"repulsion_SI": REPULSION_SI, "rows": rows})


def _plot_heavy(rows, path):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for r in rows:
        a1.plot(np.array(r["t_s"]), r["height_um"], lw=0.8,
                label=f"{r['B_T'] * 1e3:g} mT, {r['frequency_Hz']:g} Hz")
    a1.set_xlabel("time [s]")
    a1.set_ylabel("height of the centre of volume above the floor [um]")
    a1.legend(fontsize=7)
    a1.set_title("heavy ABF released 1.6 l above the floor")
    for B in sorted({r["B_T"] for r in rows}):
        rr = [r for r in rows if r["B_T"] == B]
        f = [r["frequency_Hz"] for r in rr]
        a2.plot(f, [r["axial_um_s"] for r in rr], "o-", label=f"along the axis, {B * 1e3:g} mT")
        a2.plot(f, [r["sideways_um_s"] for r in rr], "s--", label=f"sideways, {B * 1e3:g} mT")
    a2.set_xlabel("field frequency [Hz]")
    a2.set_ylabel("mean velocity on the floor (last turn) [um/s]")
    a2.axhline(0, color="0.6", lw=0.8)
    a2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    print(f"wrote {path}", flush=True)


# -- the axis normal to the wall --------------------------------------------------------------

def swimmer_at_height(sw, fl, H, n):
    """The swimmer with the floor's mobility at the reference height ``H`` and the body-axes
    normal ``n`` (the chart of that mobility)."""
    R = frame_with_normal(n)
    M = fl.mobility(np.array([0.0, 0.0, H + fl.z]), R)
    M = (M + M.T) / 2
    return Swimmer.from_mobility(M[:3, 3:], M[3:, 3:], sw.magnetisation, M11=M[:3, :3],
                                 name=f"{sw.name} at H = {H:g}")


def equilibrium_at_height(sw, fl, H, sign, e_prev, Ma=MA, cos_psi=COS_PSI, iterations=30,
                          tol=1e-8):
    """The relative equilibrium with the field's axis along ``sign * e_z`` (normal to the
    floor) at the frozen height ``H``: the wall normal in body axes is ``sign * e3`` of the
    equilibrium itself, so iterate ``n -> equilibrium of the mobility at (H, n) -> n``,
    following the branch nearest ``e_prev``."""
    n = sign * np.asarray(e_prev, float)
    for _ in range(iterations):
        stable = solve(swimmer_at_height(sw, fl, H, n), Ma=Ma, cos_psi=cos_psi).stable
        if not stable:
            return None
        e = min(stable, key=lambda s: np.linalg.norm(s.e3 - e_prev))
        step = np.linalg.norm(sign * e.e3 - n)
        n, e_prev = sign * e.e3, e.e3
        if step < tol:
            break
    return {"H": H, "v_ax": float(e.v_ax), "e3": e.e3.tolist(), "step": float(step),
            "gap": fl.gap(np.array([0.0, 0.0, H + fl.z]), frame_with_normal(n)),
            "pitch": float(e.pitch), "radius": float(e.radius)}


def chart_against_height(sw, fl, heights, sign):
    fast = max(solve(sw, Ma=MA, cos_psi=COS_PSI).stable, key=lambda e: e.v_ax)
    rows, e_prev = [], fast.e3
    for H in sorted(heights, reverse=True):
        r = equilibrium_at_height(sw, fl, H, sign, e_prev)
        if r is None:
            break
        rows.append(r)
        e_prev = np.array(r["e3"])
    return fast.v_ax, rows[::-1]


def normal_run(sw, fl, sign, H0, turns):
    """Simulate the swimmer from the free-space fast equilibrium, the field's axis along
    ``sign * e_z``; its mean height and vertical speed over each field turn."""
    field, q0 = _field_and_start(sw, (0.0, 0.0, float(sign)))
    T = 2 * math.pi / MA
    run = simulate_moving_axis(sw, field, t_end=turns * T, q0=q0, x0=[0, 0, H0], wall=fl,
                               t_eval=np.linspace(0, turns * T, 20 * turns + 1), rtol=RTOL,
                               atol=ATOL)
    per = []
    for k in range(turns):
        i, j = 20 * k, 20 * (k + 1)
        per.append({"H_mean": float(run.x[i:j + 1, 2].mean()),
                    "vz": float((run.x[j, 2] - run.x[i, 2]) / T),
                    "lateral": float(np.linalg.norm(run.x[j, :2] - run.x[i, :2]) / T)})
    return run.success, per


def part_normal(out):
    sw = load_swimmer("A")
    fl = floor_for(sw, table=OPTIONS["table"])
    heights = NORMAL_HEIGHTS
    data = {}
    for sign, name, H0, turns in ((1, "away", 1.6, 8), (-1, "towards", 3.2, 10)):
        v0, chart = chart_against_height(sw, fl, heights, sign)
        ok, per = normal_run(sw, fl, sign, H0, turns=turns)
        data[name] = {"v_free": v0, "chart": chart, "run_success": ok, "run": per}
        print(name, [(c["H"], round(c["v_ax"] / v0, 4)) for c in chart], flush=True)
        print(name, [(round(p["H_mean"], 3), round(sign * p["vz"] / v0, 4)) for p in per],
              flush=True)
    _write(out, f"floor_normal_axis_A{OPTIONS['suffix']}.json", data)
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, mk in (("away", "o"), ("towards", "s")):
        d = data[name]
        sign = 1 if name == "away" else -1
        ax.plot([c["H"] for c in d["chart"]], [c["v_ax"] / d["v_free"] for c in d["chart"]],
                mk + "-", label=f"chart at frozen height, axis {'+' if sign > 0 else '-'}z")
        ax.plot([p["H_mean"] for p in d["run"]], [sign * p["vz"] / d["v_free"] for p in d["run"]],
                mk, mfc="none", ms=9, label=f"simulation swimming {name} (per turn)")
    ax.set_xlabel("height of the reference point above the floor H [l]")
    ax.set_ylabel("axial speed / free-space speed")
    ax.set_title("swimmer A, field axis normal to the floor")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / f"floor_normal_axis_A{OPTIONS['suffix']}.png", dpi=130)


class _DirectFloor:
    """The floor's mobility from a direct blob solve at every call (no table): the reference
    for the chart at frozen height."""

    def __init__(self, fl, sw):
        self.fl, self.z, self.free = fl, fl.z, fl.free
        self.body = blob_body(shape_from_geometry(dict(sw.metadata["geometry"])),
                              spacing=DEFAULT_TABLE["spacing"])

    def gap(self, x, R):
        return self.fl.gap(x, R)

    def mobility(self, x, R):
        return self.free + correction_at(self.body, float(x[2]) - self.z, R[2])


def part_normal_direct(out):
    """The chart at frozen height with direct blob solves (the tables' reference)."""
    sw = load_swimmer("A")
    direct = _DirectFloor(floor_for(sw), sw)
    data = {}
    for sign, name in ((1, "away"), (-1, "towards")):
        v0, chart = chart_against_height(sw, direct, NORMAL_HEIGHTS, sign)
        data[name] = {"v_free": v0, "chart": chart}
        print(name, [(c["H"], round(c["v_ax"] / v0, 4), c["step"]) for c in chart], flush=True)
    _write(out, "floor_normal_axis_A_direct.json", data)


def part_normal_plot(out):
    """The figure of the axis normal to the floor: the chart at frozen height with direct blob
    solves, with the default and the fine table, and the simulations (default table)."""
    runs = {k: json.loads((out / f"floor_normal_axis_A{k}.json").read_text())
            for k in ("_coarse", "", "_direct")}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, (name, sign) in zip(axes, (("away", 1), ("towards", -1))):
        for key, style, label in (("_direct", "k-", "chart, direct blob solves"),
                                  ("_coarse", "C0--", "chart, coarse table (6 x 4 x 8)"),
                                  ("", "C1--", "chart, default table (7 x 6 x 12)")):
            d = runs[key][name]
            ax.plot([c["H"] for c in d["chart"]], [c["v_ax"] / d["v_free"] for c in d["chart"]],
                    style, marker="o", ms=3, label=label)
        for key, mk in (("_coarse", "C0s"), ("", "C1^")):
            d = runs[key][name]
            ax.plot([p["H_mean"] for p in d["run"]],
                    [sign * p["vz"] / d["v_free"] for p in d["run"]], mk, mfc="none", ms=8,
                    label=f"simulation, {'default' if key == '' else 'coarse'} table (per turn)")
        where = "away from" if name == "away" else "towards"
        ax.set_title(f"axis {'+' if sign > 0 else '-'}z: swimming {where} the floor")
        ax.set_xlabel("height of the reference point above the floor H [l]")
        ax.axhline(1.0, color="0.7", lw=0.8)
    axes[0].set_ylabel("axial speed / free-space speed")
    axes[0].legend(fontsize=7)
    fig.suptitle("swimmer A, field axis normal to the floor (Ma = 0.015, cos psi = 0.01)")
    fig.tight_layout()
    fig.savefig(out / "floor_normal_axis_A.png", dpi=130)
    print(f"wrote {out / 'floor_normal_axis_A.png'}", flush=True)


def part_coupling_error(out):
    """The tables' error per block (M11, M12, M22) at the random poses and at poses near the
    poles of the direction sphere (the helix on its end)."""
    sw = load_swimmer("A")
    body = blob_body(shape_from_geometry(dict(sw.metadata["geometry"])),
                     spacing=DEFAULT_TABLE["spacing"])
    dirs, gaps = _random_poses(24)
    rng = np.random.default_rng(5)
    pole = rng.normal(size=(8, 3)) * [0.15, 0.15, 1.0]
    pole[4:, 2] *= -1
    pole[:, 2] = np.sign(pole[:, 2]) * np.maximum(np.abs(pole[:, 2]), 0.8)
    dirs = np.vstack([dirs, pole / np.linalg.norm(pole, axis=1, keepdims=True)])
    gaps = np.concatenate([gaps, 0.1 * 10 ** rng.random(8)])
    tables = {"coarse": floor_for(sw, table=COARSE), "default": floor_for(sw, table=FINE)}
    rows = []
    for nb, g in zip(dirs, gaps):
        R = frame_with_normal(nb)
        H = g - tables["coarse"].gap(np.zeros(3), R)
        direct = tables["coarse"].free + correction_at(body, H, nb)
        row = {"gap": float(g), "polar_deg": float(np.degrees(np.arccos(nb[2])))}
        for k, fl in tables.items():
            M = fl.mobility(np.array([0.0, 0.0, H]), R)
            for b, sl in (("M11", np.s_[:3, :3]), ("M12", np.s_[:3, 3:]), ("M22", np.s_[3:, 3:])):
                row[f"{k}_{b}"] = float(np.linalg.norm(M[sl] - direct[sl])
                                        / np.linalg.norm(direct[sl]))
        rows.append(row)
    summary = {f"{k}_{b}_{where}": float(max(r[f"{k}_{b}"] for r in rows[sel]))
               for k in tables for b in ("M11", "M12", "M22")
               for where, sel in (("random", slice(0, 24)), ("poles", slice(24, None)))}
    print(json.dumps(summary, indent=1), flush=True)
    _write(out, "floor_table_blocks.json", {"summary": summary, "poses": rows})


# -- the summary table -------------------------------------------------------------------------

def _heavy_lines(out):
    heavy = json.loads((out / "floor_heavy_ABF.json").read_text())["rows"]
    gap = json.loads((out / "floor_heavy_ABF_gap.json").read_text())["rows"]
    lines = ["## The heavy ABF on the floor (SI; gravity -z, field axis along the floor)", "",
             "| B [mT] | f [Hz] | repulsion x | mean gap [um] | along the axis [um/s] | "
             "sideways [um/s] | normal [um/s] | rolls |", "|---|---|---|---|---|---|---|---|"]
    for r in heavy + gap:
        lines.append(f"| {r['B_T'] * 1e3:g} | {r['frequency_Hz']:g} | "
                     f"{r.get('repulsion_scale', 1.0):g} | {r['gap_last_turn_um']:.2f} | "
                     f"{r['axial_um_s']:.1f} | {r['sideways_um_s']:.1f} | "
                     f"{r['normal_um_s']:.2f} | {'yes' if r['rolls'] else 'no'} |")
    return lines


def part_summary(out):
    """``floor_summary.md`` from the JSON files of the other parts."""
    along = json.loads((out / "floor_along_A.json").read_text())
    v0 = along["v_free"][0]
    lines = ["# Dynamics near the floor (bench/bench_walls_floor.py; docs/walls.md)", "",
             "## Swimmer A along a floor (Ma = 0.015, cos psi = 0.01, no gravity)", "",
             f"Free speed {v0:.4e} l/t_c; the wall changes the speed by 10 % at H = "
             f"{along['height_10_percent']:.2f} l.", "",
             "| mean H [l] | mean gap [l] | axial / v0 | sideways / v0 | normal / v0 |",
             "|---|---|---|---|---|"]
    for r in along["rows"]:
        v = r["v"]
        lines.append(f"| {r['H_mean']:.2f} | {r['gap_mean']:.2f} | {v[0] / v0:.3f} | "
                     f"{v[1] / v0:.3f} | {v[2] / v0:.3f} |")
    lines += [""] + _heavy_lines(out) + [""]
    (out / "floor_summary.md").write_text("\n".join(lines))
    print(f"wrote {out / 'floor_summary.md'}", flush=True)


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    if "--coarse" in sys.argv:
        OPTIONS.update(table=COARSE, suffix="_coarse")
    outs = [a.split("=", 1)[1] for a in sys.argv[1:] if a.startswith("--out=")]
    out = Path(outs[0] if outs else "results/walls")
    parts = {"table": part_table, "table_fine": part_table_fine, "along": part_along,
             "heavy": part_heavy,
             "heavy_gap": part_heavy_gap, "heavy_plot": part_heavy_plot,
             "normal": part_normal, "normal_direct": part_normal_direct,
             "normal_plot": part_normal_plot, "coupling_error": part_coupling_error,
             "summary": part_summary}
    for name in args or ["table"]:
        parts[name](out)

"""Brownian dynamics in the lab frame (symswim.brownian; issues 29 and 30, docs/noise.md):

* ``sphere``: a heavy sphere above a no-slip wall with the floor's exponential repulsion, its
  height histogram against the Boltzmann density ``exp(-(W h + U(h))/k_B T)``, with the RFD
  drift and without the ``div M`` term;
* ``floor``: swimmer A along a floor (field axis along lab x, no gravity) with thermal noise,
  its paths against the deterministic one, speed and sideways drift;
* ``order``: the heavy sphere's mean height against the step (the scheme's bias);
* ``heavy``: the heavy ABF of the gravity study on the floor at room temperature (SI);
* ``cost``: the cost of one step with the floor table (the look-ups, the RFD's extra one).

    python bench/bench_brownian.py [sphere] [order] [floor] [heavy] [cost] [--out=...]

Writes ``brownian_<part>.json`` and ``brownian_<part>.png`` into the output folder. Run one
part at a time on a shared machine (``sphere`` about 1 min, ``floor`` a few minutes; the
floor table of swimmer A is built once and cached).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # small matrices: one BLAS thread
os.environ.setdefault("OMP_NUM_THREADS", "1")

import matplotlib  # noqa: E402
import numpy as np  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from symswim import load_swimmer, solve  # noqa: E402
from symswim.brownian import (  # noqa: E402
    EnvironmentDynamics,
    SphereFloor,
    SphereFloorDynamics,
    brownian,
    lab_statistics,
    mean_ci,
    seconds_per_step,
)
from symswim.fluid.floor import floor_for  # noqa: E402
from symswim.kinematics import quat_to_rot  # noqa: E402
from symswim.navigation.field import AxisPath, MovingAxisField  # noqa: E402
from symswim.navigation.model import lab_orientation  # noqa: E402

#: The heavy sphere: radius 1, weight 4 (gravitational length a/4), repulsion
#: 20 exp(-z/0.1) per area, xi = 1 (k_B T = |m| B)
SPHERE = {"radius": 1.0, "weight": 4.0, "strength": 20.0, "range": 0.1, "xi": 1.0}
#: Swimmer A along the floor: the driving of docs/walls.md, start height 1.6 l (mean gap about
#: 0.5 l without noise), xi = 3000 and 300 (6 trajectories each), three field turns
FLOOR = {"Ma": 0.015, "cos_psi": 0.01, "z": 0.0, "H0": 1.6, "xi": (3000.0, 300.0), "n": 6,
         "turns": 3}


def _write(out: Path, name: str, data) -> None:
    (out / name).write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {out / name}", flush=True)


def sphere(out: Path, n: int = 256, t_end: float = 200.0) -> dict:
    """The heavy sphere's height histogram, with and without the drift."""
    s = SPHERE
    dyn = SphereFloorDynamics(SphereFloor(radius=s["radius"], strength=s["strength"],
                                          range=s["range"]), weight=s["weight"])
    grid = np.linspace(1.0, 3.0, 4001)
    rho = dyn.boltzmann(grid, s["xi"])
    ref_mean = float(np.trapezoid(grid * rho, grid))
    dt = 0.5 * min(dyn.limits().limits(s["xi"]).values())
    data = {"parameters": s, "n": n, "t_end": t_end, "dt": dt, "boltzmann_mean": ref_mean,
            "rest_height": dyn.rest_height(), "runs": {}}
    edges = np.linspace(1.0, 2.4, 57)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(grid, rho, "k-", lw=2, label="Boltzmann exp(-(W h + U)/kT)")
    for drift, colour in (("rfd", "C0"), ("none", "C3")):
        t0 = time.perf_counter()
        r = brownian(dyn, xi=s["xi"], t_end=t_end, n=n, dt=dt, x0=[0, 0, 1.4],
                     burn_in=20.0, n_out=1001, drift=drift, seed=7)
        h = r.x[:, r.t >= r.burn_in, 2]
        hist, _ = np.histogram(h, bins=edges, density=True)
        m, ci = mean_ci(r.z_mean)
        centres = 0.5 * (edges[1:] + edges[:-1])
        err = float(np.max(np.abs(hist - np.interp(centres, grid, rho))))
        data["runs"][drift] = {"mean": m, "mean_ci": list(ci), "success": r.success,
                               "sigmas_from_boltzmann": (m - ref_mean) / ((ci[1] - ci[0]) / 3.92),
                               "histogram_max_error": err, "seconds": time.perf_counter() - t0}
        print(drift, data["runs"][drift], flush=True)
        label = "with the RFD drift" if drift == "rfd" else "without div M (wrong)"
        ax.stairs(hist, edges, color=colour, lw=1.5, label=f"{label}: mean {m:.4f}")
    ax.axvline(ref_mean, color="k", ls=":", lw=1)
    ax.set_xlabel("centre height h / a")
    ax.set_ylabel("density")
    ax.set_title(f"heavy sphere above a wall (W a/kT = {s['weight'] * s['xi']:g}); "
                 f"Boltzmann mean {ref_mean:.4f}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "brownian_sphere.png", dpi=130)
    _write(out, "brownian_sphere.json", data)
    return data


def order(out: Path, n: int = 256, t_end: float = 200.0) -> dict:
    """The heavy sphere's mean height against the step (1, 1/2, 1/4 of the stiffness limit):
    the bias of the weak-order-1 scheme against the statistical error."""
    s = SPHERE
    dyn = SphereFloorDynamics(SphereFloor(radius=s["radius"], strength=s["strength"],
                                          range=s["range"]), weight=s["weight"])
    grid = np.linspace(1.0, 3.0, 4001)
    ref = float(np.trapezoid(grid * dyn.boltzmann(grid, s["xi"]), grid))
    limit = min(dyn.limits().limits(s["xi"]).values())
    rows = []
    for f in (1.0, 0.5, 0.25):
        t0 = time.perf_counter()
        r = brownian(dyn, xi=s["xi"], t_end=t_end, n=n, dt=f * limit, x0=[0, 0, 1.4],
                     burn_in=20.0, n_out=2, seed=11)
        m, ci = mean_ci(r.z_mean)
        rows.append({"dt_over_limit": f, "dt": r.dt, "mean": m, "mean_ci": list(ci),
                     "bias": m - ref, "success": r.success,
                     "seconds": time.perf_counter() - t0})
        print(rows[-1], flush=True)
    data = {"parameters": s, "n": n, "t_end": t_end, "boltzmann_mean": ref, "limit": limit,
            "rows": rows}
    _write(out, "brownian_order.json", data)
    return data


def _floor_dynamics(sw):
    p = FLOOR
    field = MovingAxisField(AxisPath.fixed((1.0, 0.0, 0.0)), Ma=p["Ma"], cos_psi=p["cos_psi"])
    e = max(solve(sw, Ma=p["Ma"], cos_psi=p["cos_psi"]).stable, key=lambda e: e.v_ax)
    fl = floor_for(sw, z=p["z"])
    return EnvironmentDynamics(sw, field=field, wall=fl), lab_orientation(e.quaternion, field)


def floor(out: Path) -> dict:
    """Swimmer A along the floor with and without thermal noise."""
    p, sw = FLOOR, load_swimmer("A")
    dyn, q0 = _floor_dynamics(sw)
    T = p["turns"] * 2 * math.pi / p["Ma"]
    x0 = [0.0, 0.0, p["H0"]]
    data = {"parameters": p, "runs": {}}
    runs = {}
    cases = [("deterministic", math.inf, 1)] + [(f"xi={xi:g}", xi, p["n"]) for xi in p["xi"]]
    for name, xi, n in cases:
        r = brownian(dyn, xi=xi, t_end=T, n=n, x0=x0, q0=q0, burn_in=0.5 * T, n_out=401,
                     seed=3)
        s = lab_statistics(r, axis=(1.0, 0.0, 0.0))
        gaps = [dyn.wall.gap(x, quat_to_rot(q)) for x, q in zip(r.x[0], r.q[0])]
        data["runs"][name] = {**r.as_dict(), **s.as_dict(), "gap_min_first": min(gaps)}
        runs[name] = r
        print(name, data["runs"][name], flush=True)
    _floor_figure(out, runs)
    _write(out, "brownian_floor.json", data)
    return data


def _floor_figure(out, runs):
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    colours = {"deterministic": ("k", 2.0)}
    colours.update({name: (c, 0.7) for name, c in zip(list(runs)[1:], ("C0", "C1"))})
    for name, r in reversed(list(runs.items())):
        colour, lw = colours[name]
        for i in range(r.n):
            a1.plot(r.x[i, :, 0], r.x[i, :, 1], color=colour, lw=lw,
                    label=name if i == 0 else None)
            a2.plot(r.t, r.x[i, :, 2] - FLOOR["z"], color=colour, lw=lw,
                    label=name if i == 0 else None)
    a1.set_xlabel("x (along the field's axis) [l]")
    a1.set_ylabel("y (sideways, along the floor) [l]")
    a1.set_title("swimmer A along a floor (top view)")
    a2.set_xlabel("t [t_c]")
    a2.set_ylabel("height of the reference point [l]")
    a1.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "brownian_floor.png", dpi=130)


def heavy(out: Path, turns: int = 4, n: int = 4) -> dict:
    """The heavy ABF of the gravity study on the floor (2 mT, 40 Hz; ``docs/walls.md``) at
    room temperature: its thermal noise against the deterministic run, in SI."""
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_walls_floor import COS_PSI, heavy_setup  # the walls study's setup, not copied

    from symswim.noise import K_B, ROOM_TEMPERATURE

    sw = load_swimmer("A")
    B, f = 2e-3, 40.0
    hv, loads, rep, Ma, tc = heavy_setup(sw, B, f)
    xi = hv.moment * B / (K_B * ROOM_TEMPERATURE)
    field = MovingAxisField(AxisPath.fixed((1.0, 0.0, 0.0)), Ma=Ma, cos_psi=COS_PSI)
    e = max(solve(sw, Ma=Ma, cos_psi=COS_PSI).stable, key=lambda e: e.v_ax)
    dyn = EnvironmentDynamics(sw, field=field, loads=loads, wall=floor_for(sw, z=0.0,
                                                                           repulsion=rep))
    T = turns * 2 * math.pi / Ma
    um, ums = hv.length * 1e6, hv.velocity_unit(B) * 1e6
    data = {"B_T": B, "frequency_Hz": f, "xi": xi, "kT_over_weight_nm":
            1e9 * hv.length / (xi * abs(loads.force_coefficient)), "turns": turns, "runs": {}}
    for name, x, k in (("deterministic", math.inf, 1), ("room temperature", xi, n)):
        r = brownian(dyn, xi=x, t_end=T, n=k, x0=[0, 0, 1.6], q0=lab_orientation(e.quaternion,
                     field), burn_in=0.5 * T, n_out=201, seed=5)
        s = lab_statistics(r, axis=(1.0, 0.0, 0.0))
        late = r.x[:, r.t >= r.burn_in, 2]
        data["runs"][name] = {"success": r.success, "seconds": r.seconds,
                              "height_mean_um": float(late.mean() * um),
                              "height_std_nm": float(late.std() * um * 1e3),
                              "along_axis_um_s": s.mean_v_ax * ums,
                              "sideways_um_s": s.mean_velocity[1] * ums,
                              "mean_velocity_ci_um_s": (s.mean_velocity_ci * ums).tolist()}
        print(name, data["runs"][name], flush=True)
    _write(out, "brownian_heavy.json", data)
    return data


def cost(out: Path, repeats: int = 20) -> dict:
    """One step with the floor: the look-up, the Environment's rates, the whole step."""
    sw = load_swimmer("A")
    dyn, q0 = _floor_dynamics(sw)
    x, R = np.array([0.0, 0.0, FLOOR["H0"]]), quat_to_rot(q0)
    wall = dyn.wall.wall
    t0 = time.perf_counter()
    for _ in range(repeats):
        wall.mobility(x + 1e-9 * np.random.rand(3), R)
    lookup = (time.perf_counter() - t0) / repeats
    step = seconds_per_step(dyn, xi=FLOOR["xi"][0], x0=x, q0=q0, repeats=repeats)
    free = seconds_per_step(EnvironmentDynamics(sw, field=dyn.field), xi=FLOOR["xi"][0], x0=x,
                            q0=q0, repeats=repeats)
    data = {"lookup_s": lookup, "step_s": step, "free_step_s": free, "lookups_per_step": 3,
            "step_over_lookup": step / lookup}
    print(data, flush=True)
    _write(out, "brownian_cost.json", data)
    return data


def main(argv) -> None:
    out = Path(next((a.split("=", 1)[1] for a in argv if a.startswith("--out=")),
                    "results/noise"))
    out.mkdir(parents=True, exist_ok=True)
    parts = [a for a in argv if not a.startswith("--")] or ["sphere", "order", "floor", "cost"]
    for part in parts:
        {"sphere": sphere, "order": order, "floor": floor, "heavy": heavy,
         "cost": cost}[part](out)


if __name__ == "__main__":
    main(sys.argv[1:])

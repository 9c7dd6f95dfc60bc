"""The cost of the full lab-frame model's right-hand side (issue 27/29 speed, session 7).

Per-call cost of :meth:`symswim.navigation.MovingAxisModel.rhs` on random states at random
times of a turning field (free fluid, gravity, simple shear, a pipe flow with the strain
couplings of ``results/flows/abf_strain.toml``), of the field alone (``MovingAxisField.lab``),
and the wall time of one full-model verification of a 3 l plan around a sphere (swimmer A,
the plan of tests/test_navigation_planner.py), of the pipe-flow check of the upstream study,
and of the replay of session 6's navigation upstream in the pipe (its verification run).

    python bench/bench_environment.py [--label=after] [--calls=4000] [--out=results/flows]

Writes ``bench_environment_<label>.json``; with both ``before`` and ``after`` present also
``bench_environment.md`` (the table of speed-ups). The "before" numbers were measured on the
base commit of session 7 with this same script.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from symswim import load_swimmer
from symswim.fluid.channel import flow_response
from symswim.fluid.flows import parse_flow, pipe_flow
from symswim.loads import Loads
from symswim.navigation import plan_navigation
from symswim.navigation.field import AxisPath, MovingAxisField, rotation_about
from symswim.navigation.model import MovingAxisModel, simulate_moving_axis
from symswim.navigation.obstacles import Box, Obstacles, Sphere
from symswim.navigation.verify import verify_field

ROOT = Path(__file__).resolve().parents[1]
#: a heavy swimmer with its centre of mass off the reference point (the Loads example)
HEAVY = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
ABF = ROOT / "results" / "flows" / "abf_strain.toml"


def _opts(argv):
    o = {"label": "after", "calls": 4000, "out": str(ROOT / "results" / "flows")}
    for a in argv:
        k, _, v = a.lstrip("-").partition("=")
        o[k] = type(o[k])(v)
    return o


def _field():
    path = AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=1e-3, t_end=2000.0)
    return MovingAxisField(path, Ma=0.015, cos_psi=0.01)


def _states(n, scale, rng):
    x = rng.normal(size=(n, 3)) * scale
    p = rng.normal(size=(n, 4))
    return np.hstack([x, p / np.linalg.norm(p, axis=1, keepdims=True)])


def per_call(model, field, calls, scale=1.0, seed=0):
    """Microseconds per rhs call (the best of three passes: the least disturbed by the load)."""
    rng = np.random.default_rng(seed)
    ys = _states(calls, scale, rng)
    ts = rng.uniform(0.0, 2500.0, calls)
    best = []
    for _ in range(3):
        t0 = time.perf_counter()
        for t, y in zip(ts, ys):
            model.rhs(t, y, field)
        best.append((time.perf_counter() - t0) / calls * 1e6)
    return float(np.min(best))


def field_call(field, calls):
    ts = np.random.default_rng(1).uniform(0.0, 2500.0, calls)
    t0 = time.perf_counter()
    for t in ts:
        field.lab(t)
    return (time.perf_counter() - t0) / calls * 1e6


def verification_3l():
    """Plan (without verification) then time one verification of the 3 l plan."""
    A = load_swimmer("A")
    obs = Obstacles(spheres=(Sphere((1.5, 0.0, 0.0), 0.6),), clearance=0.1,
                    box=Box((-2.0, -3.0, -3.0), (5.0, 3.0, 3.0)))
    p = plan_navigation(A, start=[0, 0, 0], target=[3, 0, 0], obstacles=obs, tol=0.1, N=30,
                        verify=False, Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0.0, 0.0))
    t0 = time.perf_counter()
    v = verify_field(A, p.field, p.model.equilibrium, start=p.start, target=p.target, T=p.T,
                     tol=p.tol, obstacles=obs)
    sec = time.perf_counter() - t0
    return {"T": p.T, "seconds": sec, "success": v.success, "miss": v.miss,
            "x_final": v.x_final.tolist(), "min_clearance": v.min_clearance,
            "branch_distance": v.branch_distance, "seconds_per_1000_tc": sec / p.T * 1000}


def response_pipe(periods=8):
    """The full-model check of the upstream study: the ABF (``results/flows/abf_strain.toml``)
    in a 50 um-radius pipe (13.7 l), 20 um (5.5 l) off the centreline, followed for
    ``periods`` field periods by :func:`symswim.fluid.channel.flow_response`."""
    sw = load_swimmer(ABF)
    t0 = time.perf_counter()
    r = flow_response(sw, pipe_flow(1e-3, 13.7), Ma=0.015, cos_psi=0.0, x0=(5.5, 0.0, 0.0),
                      periods=periods)
    sec = time.perf_counter() - t0
    return {"T": r.run.t[-1], "seconds": sec, "success": r.success,
            "mean_velocity": r.mean_velocity.tolist(), "x_final": r.run.x[-1].tolist(),
            "seconds_per_1000_tc": sec / r.run.t[-1] * 1000}


def replay_upstream():
    """The verification of session 6's navigation upstream in the 50 um pipe
    (``results/flows/navigate_upstream.json``: 135 intervals, T = 40532 t_c, 16 min of wall
    time then, 12 of them in Ipopt): the full model replayed under the plan's field from its
    start orientation ``q0``, in the flow of its command (8 mT; the mean flow 20 um/s); the end
    against the verification's ``x_final``."""
    d = json.loads((ROOT / "results" / "flows" / "navigate_upstream.json").read_text())
    sw = load_swimmer(ABF)
    flow = parse_flow("pipe:20um/s,50um", scale=sw.physical.scaling(8e-3))
    axes = np.asarray(d["axis"], float)
    t = np.asarray(d["t"], float)
    w = np.asarray(d["omega"][-1], float)
    W = float(np.linalg.norm(w))
    last = axes[-1] if W == 0 else rotation_about(w / W, W * (t[-1] - t[-2])) @ axes[-1]
    field = MovingAxisField(AxisPath(t=t, axes=np.vstack([axes, last])), Ma=d["Ma"][0],
                            cos_psi=d["cos_psi"][0])
    t0 = time.perf_counter()
    run = simulate_moving_axis(sw, field, t_end=d["T"], q0=d["q0"], x0=d["start"], flow=flow,
                               n_out=401, rtol=1e-8, atol=1e-10)
    sec = time.perf_counter() - t0
    return {"T": d["T"], "seconds": sec, "success": run.success, "x_final": run.x[-1].tolist(),
            "x_final_session6": d["x_final"], "nfev": run.nfev,
            "difference": float(np.abs(run.x[-1] - d["x_final"]).max()),
            "seconds_per_1000_tc": sec / d["T"] * 1000}


def main(argv):
    o = _opts(argv)
    A = load_swimmer("A")
    f = _field()
    out = {"label": o["label"], "load": os.getloadavg()[0], "calls": o["calls"]}
    out["field_lab_us"] = field_call(f, o["calls"])
    out["rhs_free_us"] = per_call(MovingAxisModel(A), f, o["calls"])
    out["rhs_gravity_us"] = per_call(MovingAxisModel(A, loads=HEAVY),
                                     f, o["calls"])
    sw = load_swimmer(ABF)
    out["rhs_shear_us"] = per_call(MovingAxisModel(sw, flow=parse_flow("shear:0.002")), f,
                                   o["calls"])
    out["rhs_pipe_us"] = per_call(MovingAxisModel(sw, flow=pipe_flow(1e-3, 30.0)), f,
                                  o["calls"], scale=5.0)
    out["verify_3l"] = verification_3l()
    out["pipe_response"] = response_pipe()
    out["upstream_replay"] = replay_upstream()
    print(json.dumps(out, indent=1))
    dest = Path(o["out"])
    (dest / f"bench_environment_{o['label']}.json").write_text(json.dumps(out, indent=1) + "\n")
    write_table(dest)


ROWS = (("field_lab_us", "MovingAxisField.lab, per call [us]"),
        ("rhs_free_us", "rhs, free fluid [us]"),
        ("rhs_gravity_us", "rhs, gravity [us]"),
        ("rhs_shear_us", "rhs, simple shear (ABF couplings) [us]"),
        ("rhs_pipe_us", "rhs, pipe flow (ABF couplings) [us]"),
        ("verify_3l", "one verification of the 3 l plan [s]"),
        ("pipe_response", "8 periods of the ABF in the 50 um pipe [s]"),
        ("upstream_replay", "the upstream navigation's verification run, 40532 t_c [s]"))


def write_table(dest):
    """``bench_environment.md`` from the ``before`` and ``after`` JSON files."""
    try:
        b, a = (json.loads((dest / f"bench_environment_{k}.json").read_text())
                for k in ("before", "after"))
    except FileNotFoundError:
        return
    lines = ["# The lab-frame right-hand side: before and after (bench/bench_environment.py)",
             "", f"Load average at the runs: before {b['load']:.1f}, after {a['load']:.1f} "
             "(2 cores, shared); per-call times are the best of three passes of "
             f"{a['calls']} calls.", "", "| what | before | after | speed-up |",
             "|---|---|---|---|"]
    for key, label in ROWS:
        if key not in b or key not in a:
            continue
        vb, va = b[key], a[key]
        if isinstance(vb, dict):
            vb, va = vb["seconds"], va["seconds"]
        lines.append(f"| {label} | {vb:.4g} | {va:.4g} | {vb / va:.1f}x |")
    keys = [k for k in ("verify_3l", "pipe_response", "upstream_replay") if k in b and k in a]
    diff = max(float(np.abs(np.subtract(b[k]["x_final"], a[k]["x_final"])).max())
               for k in keys)
    lines += ["", f"End positions of the runs (lengths of order 1 to 30 l): largest difference "
              f"before/after {diff:.2g}."]
    if "upstream_replay" in a:
        lines[-1] += (f" The upstream replay ends {a['upstream_replay']['difference']:.2g} l "
                      "from session 6's verified end.")
    (dest / "bench_environment.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main(sys.argv[1:])

"""``symswim wall run``: a swimmer above a no-slip floor (issue 30): the lab-frame model with the
floor's mobility and repulsion (and gravity with the load options), from the stable relative
equilibrium of unbounded fluid turned onto the field's axis."""

from __future__ import annotations

import numpy as np

from ..errors import InputError, SolverError
from ._common import (
    add_json,
    add_swimmer,
    finite_float,
    load,
    parse_vector,
    positive_int,
    print_json,
)
from ._gravity import add_loads, resolve_loads
from ._wall import WALL_JSON_KEYS, add_wall_option, check_start, wall_from_args, wall_keys

__all__ = ["register", "RUN_JSON_KEYS"]

#: Keys of ``wall run --json``
RUN_JSON_KEYS = ("success", "message", "t_end", "x_final", "q_final", "mean_velocity",
                 "speed_along_axis", "axis", "turns") + WALL_JSON_KEYS


def register(sub):
    """Add the ``wall`` command to the subparsers ``sub`` of the ``symswim`` parser.

    Examples
    --------
    >>> import argparse
    >>> sub = argparse.ArgumentParser(prog="symswim").add_subparsers()
    >>> register(sub)
    >>> a = sub.choices["wall"].parse_args(["run", "A", "--Ma=0.015", "--cos-psi=0.01",
    ...                                     "--wall=-1"])
    >>> a.wall_kind, a.wall, a.turns, a.axis
    ('run', -1.0, 2, '1,0,0')
    """
    p = sub.add_parser("wall", help="a swimmer above a no-slip floor (mobility, repulsion, "
                                    "gravity)")
    kinds = p.add_subparsers(dest="wall_kind", metavar="WHAT")
    r = kinds.add_parser("run", help="integrate a swimmer above the floor --wall=Z, the field "
                                     "rotating about --axis")
    add_swimmer(r)
    r.add_argument("--Ma", type=finite_float, required=True, help="Mason number")
    r.add_argument("--cos-psi", type=finite_float, required=True, dest="cos_psi",
                   help="cosine of the cone angle between the field and its rotation axis")
    r.add_argument("--axis", default="1,0,0", metavar="X,Y,Z",
                   help="the field's rotation axis in the lab (default 1,0,0: along the floor)")
    r.add_argument("--x0", default="0,0,1", metavar="X,Y,Z",
                   help="start position of the reference point (lab, units of l)")
    r.add_argument("--turns", type=positive_int, default=2,
                   help="field turns to integrate (default 2); the mean velocity is over the "
                        "last one")
    add_wall_option(r)
    add_loads(r)
    add_json(r)
    p.set_defaults(run=_run)


def _start(sw, Ma, cos_psi, field):
    """The fastest stable equilibrium of unbounded fluid, as a lab quaternion."""
    from .. import solve  # deferred: CLI start-up (commands/__init__)
    from ..navigation.model import lab_orientation  # deferred: CLI start-up

    stable = solve(sw, Ma=Ma, cos_psi=cos_psi).stable
    if not stable:
        raise InputError(f"no stable relative equilibrium at Ma = {Ma:g}, cos psi = "
                         f"{cos_psi:g} to start from")
    best = max(stable, key=lambda e: abs(e.v_ax))
    return lab_orientation(best.quaternion, field)


def _run(args):
    from ..linalg import quat_to_rot  # deferred: CLI start-up (commands/__init__)
    from ..navigation.field import AxisPath, MovingAxisField  # deferred: CLI start-up
    from ..navigation.model import simulate_moving_axis  # deferred: CLI start-up

    if args.wall_kind is None:
        raise InputError("wall needs a sub-command: run")
    sw = load(args)
    if args.wall is None:
        raise InputError("wall run needs --wall=Z (the floor's height)")
    if not args.Ma > 0:
        raise InputError(f"--Ma must be > 0 (a field turn sets the time), got {args.Ma:g}")
    axis = parse_vector(args.axis, 3, "--axis")
    x0 = parse_vector(args.x0, 3, "--x0")
    field = MovingAxisField(AxisPath.fixed(axis), Ma=args.Ma, cos_psi=args.cos_psi)
    check_start(sw, args.wall, x0, None)  # before the chart is solved
    q0 = _start(sw, args.Ma, args.cos_psi, field)
    check_start(sw, args.wall, x0, quat_to_rot(q0))
    wall = wall_from_args(args, sw)
    period = 2 * np.pi / args.Ma
    t_end = args.turns * period
    run = simulate_moving_axis(sw, field, t_end=t_end, q0=q0, x0=x0,
                               loads=resolve_loads(args, sw), wall=wall,
                               t_eval=np.linspace(0, t_end, 40 * args.turns + 1), rtol=1e-7,
                               atol=1e-10)
    if not run.success:
        raise SolverError(f"integration failed: {run.message}")
    print_or_json(args, run, wall, axis / np.linalg.norm(axis), period)


def print_or_json(args, run, wall, axis, period):
    d = wall_keys(run, wall, axis, period)
    if args.json:
        print_json({"success": run.success, "message": run.message, "t_end": float(run.t[-1]),
                    "x_final": run.x[-1].tolist(), "q_final": run.q[-1].tolist(),
                    "axis": axis.tolist(), "turns": args.turns, **d})
        return
    print(f"swimmer {args.swimmer} above the floor z = {wall.z:g}: {args.turns} field turns "
          f"(t_end = {run.t[-1]:g}), {run.nfev} evaluations")
    print(f"  height of the reference point: min {d['height_min']:.4g}, final "
          f"{d['height_final']:.4g}; smallest gap {d['gap_min']:.3g}")
    mean = ", ".join(f"{c: .4e}" for c in d["mean_velocity"])
    drift = ", ".join(f"{c: .3e}" for c in d["drift_velocity"])
    print(f"  mean velocity over the last turn: [{mean}] (along the axis "
          f"{d['speed_along_axis']:.4e}; drift across it [{drift}])")

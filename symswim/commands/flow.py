"""``symswim flow orbit``: a body without field in a linear flow (simple shear or a rigid
rotation): its orbit's period, Bretherton's constant and its drift, from the strain couplings
of the swimmer file's ``[strain]`` table (``symswim hydro ... --strain``; issue 29).
``symswim flow upstream``: the upstream limit of a magnetic swimmer across a pipe or a channel
(:func:`symswim.fluid.channel.upstream_limit`)."""

from __future__ import annotations

from ..errors import InputError
from ._common import (
    add_driving,
    add_json,
    add_swimmer,
    finite_float,
    load,
    positive_int,
    print_json,
    resolve_driving,
)

__all__ = ["register"]

#: Keys of ``flow orbit --json`` (:meth:`symswim.fluid.linear.Orbit.as_dict`)
ORBIT_JSON_KEYS = ("success", "message", "period", "bretherton", "bretherton_period", "residual",
                   "drift", "flow", "U", "Omega", "E", "swimmer")


def register(sub):
    """Add the ``flow`` command to the subparsers ``sub`` of the ``symswim`` parser.

    Examples
    --------
    >>> import argparse
    >>> sub = argparse.ArgumentParser(prog="symswim").add_subparsers()
    >>> register(sub)
    >>> args = sub.choices["flow"].parse_args(["orbit", "f.toml", "--shear=2"])
    >>> args.flow_kind, args.shear, args.turns
    ('orbit', '2', 4)
    """
    p = sub.add_parser("flow", help="a body in a background flow (no field): orbits in shear")
    kinds = p.add_subparsers(dest="flow_kind", metavar="WHAT")
    o = kinds.add_parser("orbit", help="the orbit of a body without field in simple shear or a "
                                       "rigid rotation (needs the [strain] table: hydro --strain)")
    o.add_argument("swimmer", metavar="SWIMMER",
                   help="a swimmer file with a [strain] table (symswim hydro ... --strain)")
    how = o.add_mutually_exclusive_group(required=True)
    how.add_argument("--shear", metavar="RATE",
                     help="simple shear u = RATE y e_x (flow x, gradient y, vorticity -z)")
    how.add_argument("--flow", metavar="KIND:VALUES",
                     help="shear:RATE or rotation:RATE (uniform flow has no orbit)")
    o.add_argument("--turns", type=positive_int, default=4,
                   help="turns to follow; the period is their mean (default 4, at least 2)")
    add_json(o)
    _register_upstream(kinds)
    p.set_defaults(run=_run)


#: Keys of ``flow upstream --json`` (:meth:`symswim.fluid.channel.UpstreamLimit.as_dict`; with
#: the swimmer's [physical] table and --field also the ``_m_per_s`` and ``_m`` forms)
UPSTREAM_JSON_KEYS = ("success", "message", "radius_positions", "mean_flow_max", "headway",
                      "stepout_flow", "radial_velocity", "swimming_speed", "Ma", "cos_psi",
                      "flow", "swimmer")


def _register_upstream(kinds):
    u = kinds.add_parser("upstream", help="the largest mean flow a magnetic swimmer can swim "
                                          "against, across a pipe or a channel")
    add_swimmer(u)
    add_driving(u)
    u.add_argument("--cos-psi", type=finite_float, default=0.0, dest="cos_psi",
                   help="cosine of the cone angle (default 0)")
    u.add_argument("--flow", required=True, metavar="pipe:MEAN,RADIUS",
                   help="pipe:MEAN,RADIUS or channel:MEAN,HALF_WIDTH (paper's units or unit "
                        "strings such as pipe:1mm/s,50um); the flow is turned against the "
                        "swimmer; MEAN sets the flow of the headway column")
    u.add_argument("--positions", default=None, metavar="R1,R2,...",
                   help="distances from the centreline (units l or unit strings; default six "
                        "from 0 to 95 %% of the radius less the swimmer's half-size)")
    u.add_argument("--periods", type=positive_int, default=8,
                   help="field periods per simulation (default 8, at least 2)")
    u.add_argument("--no-stepout", action="store_true", dest="no_stepout",
                   help="skip the search of the flow-induced step-out (the slow part)")
    add_json(u)


def _run(args):
    if args.flow_kind is None:
        raise InputError("flow needs a sub-command: orbit or upstream")
    if args.flow_kind == "upstream":
        return _upstream(args)
    from ..fluid.linear import flow_orbit, parse_flow, read_strain  # deferred: CLI start-up

    flow = parse_flow(f"shear:{args.shear}" if args.shear is not None else args.flow)
    couplings = read_strain(args.swimmer)
    orbit = flow_orbit(couplings, flow, turns=args.turns)
    if args.json:
        print_json({**orbit.as_dict(), "swimmer": args.swimmer})
        return
    print(f"{flow.spec}: period {orbit.period:.6g}, Bretherton's constant {orbit.bretherton:.4f} "
          f"from the couplings (residual {orbit.residual:.2g}), {orbit.bretherton_period:.4f} "
          "from the period")
    print(f"drift relative to the flow {orbit.drift.tolist()} (lab frame, mean over whole turns)")
    if not orbit.success:
        print(f"warning: {orbit.message}")


def _upstream(args):
    from ..fluid.channel import upstream_limit  # deferred: CLI start-up (commands/__init__)
    from ..fluid.flows import Poiseuille  # deferred: CLI start-up (commands/__init__)
    from ._flow import flow_from_args, lengths  # deferred: CLI start-up (commands/__init__)

    sw = load(args)
    driving = resolve_driving(args, sw)
    flow = flow_from_args(args, sw, driving)
    if not isinstance(flow, Poiseuille):
        raise InputError(f"flow upstream needs --flow=pipe:MEAN,RADIUS or channel:MEAN,"
                         f"HALF_WIDTH, got {args.flow!r}")
    positions = None if args.positions is None else lengths(args.positions, sw, driving,
                                                            "--positions")
    if args.periods < 2:
        raise InputError(f"--periods must be at least 2, got {args.periods}")
    lim = upstream_limit(sw, flow, Ma=driving.Ma, cos_psi=args.cos_psi, positions=positions,
                         periods=args.periods, stepout=not args.no_stepout)
    d = {**lim.as_dict(), "swimmer": sw.name}
    sc = driving.scaling(sw)
    if sc is not None:
        d.update(_upstream_si(lim, sc))
    if args.json:
        print_json(d)
        return
    _print_upstream(lim, sw, sc)


def _upstream_si(lim, sc):
    """The SI forms of the upstream limit's keys."""
    import math

    def speeds(a):
        return [float(v) * sc.velocity if math.isfinite(v) else None for v in a]

    return {"radius_positions_m": [float(r) * sc.length for r in lim.radius_positions],
            "mean_flow_max_m_per_s": speeds(lim.mean_flow_max),
            "headway_m_per_s": speeds(lim.headway),
            "stepout_flow_m_per_s": speeds(lim.stepout_flow),
            "radial_velocity_m_per_s": speeds(lim.radial_velocity),
            "swimming_speed_m_per_s": lim.swimming_speed * sc.velocity,
            "mean_m_per_s": lim.flow.mean * sc.velocity, "width_m": lim.flow.width * sc.length}


def _print_upstream(lim, sw, sc):
    from ..units import format_quantity as fq  # deferred: CLI start-up (commands/__init__)

    f = lim.flow
    print(f"swimmer {sw.name} at Ma = {lim.Ma:g}, cos psi = {lim.cos_psi:g} (speed "
          f"{lim.swimming_speed:.4g} l/t_c) in {f.spec}, flowing against it (along "
          f"{f.direction.tolist()})")
    print(f"  {'distance':>10} {'mean_flow_max':>14} {'headway':>11} {'stepout_flow':>13} "
          f"{'radial':>10}" + ("   (SI)" if sc is not None else ""))
    for row in zip(lim.radius_positions, lim.mean_flow_max, lim.headway, lim.stepout_flow,
                   lim.radial_velocity):
        si = ""
        if sc is not None:
            si = f"   {fq(row[0] * sc.length, 'length')}: {fq(row[1] * sc.velocity, 'speed')}"
            if row[3] == row[3] and row[3] != float("inf"):  # finite step-out flow
                si += f", step-out {fq(row[3] * sc.velocity, 'speed')}"
        print(f"  {row[0]:10.4g} {row[1]:14.4e} {row[2]:11.3e} {row[3]:13.4e} {row[4]:10.2e}"
              + si)
    if not lim.success:
        print(f"warning: {lim.message}")

"""``symswim navigate``: minimum-time navigation to a target around obstacles, the field's axis
as the control, planned on the reduced model and verified on the full model (issue 27)."""

from __future__ import annotations

import math

from ..errors import InputError, SolverError
from ._common import (
    add_json,
    add_model_error_options,
    add_swimmer,
    defer,
    finite_float,
    load,
    parse_vector,
    positive_int,
    print_json,
    quantity,
)
from ._wall import add_wall_option, check_start, wall_from_args

# deferred: CLI start-up. The library (symswim.navigation: CasADi, scipy) is imported inside
# the run functions, as in the other command modules: the full parser (``symswim --help``)
# imports every command module, and importing symswim.cli took 0.26-0.34 s, with
# symswim.navigation.planner, .obstacles, symswim.rig and symswim.units 1.23-1.28 s (three
# runs each, this machine).

__all__ = ["register"]


def register(sub):
    p = sub.add_parser("navigate", help="minimum-time navigation to a target around obstacles "
                                        "(the field's axis as the control), verified")
    add_swimmer(p)
    p.add_argument("--to", default=None, metavar="X,Y,Z",
                   help="target position (body lengths, or unit strings such as 200um with "
                        "the swimmer's [physical] table)")
    p.add_argument("--from", dest="start", default="0,0,0", metavar="X,Y,Z",
                   help="start position (default the origin)")
    p.add_argument("--axis0", default=None, metavar="X,Y,Z",
                   help="start axis of the field (default along the first leg of the path); "
                        "the swimmer starts on its branch for it")
    p.add_argument("--obstacles", default=None, metavar="FILE.toml",
                   help="obstacles file: [[sphere]], [[cylinder]], [box], clearance")
    p.add_argument("--tol", default="1", metavar="R",
                   help="tolerance on reaching the target (a length; default 1 body length)")
    p.add_argument("--turn-rate-max", dest="turn_rate_max", type=finite_float, default=None,
                   metavar="W", help="cap on the axis' turning rate (1/t_c; default the rate "
                                     "of a 10 degree deflection)")
    p.add_argument("--Ma-bounds", dest="Ma_bounds", default=None, metavar="LO,HI",
                   help="bounds on Ma (default 0,inf); the fastest stable driving within them")
    p.add_argument("--cos-psi-bounds", dest="cos_psi_bounds", default=None, metavar="LO,HI",
                   help="bounds on cos psi (default 0,0: psi = 90 degrees)")
    p.add_argument("--rig", default=None, metavar="NAME|FILE",
                   help="coil rig: with --field, Ma is capped at 1/1.01 of its frequency "
                        "limit (the rest for the turn, which adds to the field's rate) and "
                        "the protocol is sampled at its rate and checked")
    p.add_argument("--field", type=quantity("field"), default=None, metavar="B",
                   help="field magnitude (e.g. 8mT; gives T_s and the protocol)")
    p.add_argument("--protocol", metavar="FILE.csv", default=None,
                   help="write the planned field as a protocol t_s,Bx_T,By_T,Bz_T (needs "
                        "--field and [physical])")
    p.add_argument("--N", type=positive_int, default=60, help="control intervals (default 60)")
    p.add_argument("--no-baseline", dest="baseline", action="store_false",
                   help="skip the pure-pursuit baseline (baseline_T is then null)")
    p.add_argument("--follow", default=None, metavar="FILE.csv|helix:R,PITCH,TURNS",
                   help="follow a curve instead of planning to --to: a CSV of x,y,z points "
                        "(body lengths) or a helix about x through the origin; reports "
                        "rms_deviation and max_deviation")
    p.add_argument("--lookahead", type=finite_float, default=None, metavar="L",
                   help="--follow's look-ahead (body lengths; default one turning radius)")
    p.add_argument("--flow", default=None, metavar="SPEC",
                   help="ambient flow (symswim.fluid.linear.parse_flow: uniform:UX,UY,UZ, "
                        "rotation:RATE, shear:RATE, ...; units l/t_c, 1/t_c): planned with "
                        "and verified in")
    add_wall_option(p)   # --wall=Z: the plan along the floor, verified above it (_wall.py)
    p.add_argument("--plot", metavar="FILE", help="3-D figure of the paths and obstacles")
    _add_feedback_options(p)
    add_json(p)
    p.set_defaults(run=_navigate)


def _add_feedback_options(p):
    """Options of the closed loop (re-planning from the observed position), ``--feedback``."""
    g = p.add_argument_group("feedback (re-planning from the observed position, closed loop)")
    g.add_argument("--feedback", action="store_true",
                   help="simulate the closed loop: re-plan from the camera's position every "
                        "--sample, on --trials perturbed swimmers")
    g.add_argument("--sample", default=None, metavar="DT",
                   help="camera interval (t_c, or a time such as 33ms with --field)")
    g.add_argument("--noise", default="0", metavar="S",
                   help="position noise per component (a length; default 0)")
    g.add_argument("--delay", default="0", metavar="DT",
                   help="age of each position (t_c, or a time with --field; default 0)")
    add_model_error_options(g)


def _length(text, unit, what):
    from ..units import parse_quantity  # deferred: CLI start-up

    t = text.strip()
    try:
        return float(t)
    except ValueError:
        pass
    if unit is None:
        raise InputError(f"{what} {text!r}: unit strings need the swimmer's [physical] length "
                         "(give body lengths)")
    neg = t.startswith("-")
    return (-1.0 if neg else 1.0) * parse_quantity(t.lstrip("-"), "length",
                                                   allow_zero=True) / unit


def _point(text, unit, what):
    parts = text.split(",")
    if len(parts) != 3:
        raise InputError(f"{what} must be X,Y,Z, got {text!r}")
    v = [_length(x, unit, what) for x in parts]
    if not all(math.isfinite(x) for x in v):
        raise InputError(f"{what} must be finite, got {text!r}")
    return v


def _flow(args, sw):
    """The ``--flow`` object bound to the swimmer (:mod:`symswim.fluid.flows`: its strain
    couplings read, its size checked against a channel), or None; unit strings need the
    swimmer's ``[physical]`` table and ``--field``."""
    from ..fluid.flows import parse_flow  # deferred: CLI start-up

    if args.flow is None:
        return None
    field = getattr(args, "field", None)
    scale = sw.physical.scaling(field) if sw.physical is not None and field else None
    return parse_flow(args.flow, scale=scale).bind(sw)


def _pair(text, what, default):
    if text is None:
        return default
    lo, hi = parse_vector(text, 2, what)
    if not lo <= hi:
        raise InputError(f"{what} must be LO,HI with LO <= HI, got {text!r}")
    return lo, hi


def _setup(args, sw):
    """Options resolved before any computation: positions, bounds, obstacles, rig."""
    from ..navigation.obstacles import read_obstacles  # deferred: CLI start-up
    from ..rig import load_rig  # deferred: CLI start-up

    unit = sw.physical.length if sw.physical is not None else None
    o = dict(start=_point(args.start, unit, "--from"), target=_point(args.to, unit, "--to"),
             turn_rate_max=args.turn_rate_max,
             axis0=None if args.axis0 is None else _point(args.axis0, None, "--axis0"),
             tol=_length(args.tol, unit, "--tol"),
             obstacles=None if args.obstacles is None else read_obstacles(args.obstacles,
                                                                           length_unit=unit))
    if not o["tol"] > 0:
        raise InputError(f"--tol must be positive, got {args.tol!r}")
    if args.turn_rate_max is not None and not args.turn_rate_max > 0:
        raise InputError(f"--turn-rate-max must be positive, got {args.turn_rate_max:g}")
    Ma_lo, Ma_hi = _pair(args.Ma_bounds, "--Ma-bounds", (0.0, math.inf))
    rig = None if args.rig is None else load_rig(args.rig)
    if (args.field is not None or args.protocol is not None) and sw.physical is None:
        raise InputError(f"swimmer {sw.name!r} has no [physical] table: --field and "
                         "--protocol need it")
    if args.protocol is not None and args.field is None:
        raise InputError("--protocol needs --field")
    if rig is not None:
        if args.field is None:
            raise InputError("--rig needs --field (the rig caps the frequency at that field)")
        if args.field > rig.field_max * (1 + 1e-9):
            raise InputError(f"--field {args.field:.4g} T exceeds rig {rig.name!r} "
                             f"(field_max {rig.field_max:.4g} T)")
        # the field's lab rate is sqrt(Ma^2 + W^2) (the turn is across the axis): leave 1 %
        # of the rig's frequency for the turn, which then may reach sqrt(Ma_rig^2 - Ma^2)
        Ma_rig = sw.physical.mason(args.field, rig.frequency_max)
        Ma_hi = min(Ma_hi, Ma_rig / 1.01)
        o["turn_rate_max"] = min(args.turn_rate_max or math.inf,
                                 math.sqrt(Ma_rig ** 2 - Ma_hi ** 2))
    o.update(Ma_bounds=(Ma_lo, Ma_hi),
             cos_psi_bounds=_pair(args.cos_psi_bounds, "--cos-psi-bounds", (0.0, 0.0)),
             rig=rig, flow=_flow(args, sw))
    if args.wall is not None:   # the plan along the floor (its wall-aware model), verified
        if args.feedback:
            raise InputError("--wall with --feedback is not modelled yet (the closed loop "
                             "re-plans on the free model)")
        if o["axis0"] is not None and o["axis0"][2] != 0:
            raise InputError("--axis0: along a floor the start axis must be parallel to it "
                             "(Z = 0)")
        check_start(sw, args.wall, o["start"], None)
        o["wall"] = wall_from_args(args, sw)
        o["model"] = _floor_model(sw, o)
    else:
        wall_from_args(args, sw)   # --wall-repulsion without --wall: one line
    return o


def _floor_model(sw, o):
    """The wall-aware reduced model of ``--wall`` at the driving of the bounds (the floor map
    measured the first time, minutes, with a progress bar; cached after)."""
    from ..navigation.floor import floor_model  # deferred: CLI start-up
    from ..progress import Progress  # deferred: CLI start-up

    options = {k: o[k] for k in ("Ma_bounds", "cos_psi_bounds", "turn_rate_max")}
    with Progress(1.0, f"floor map of {sw.name} (once; cached)") as bar:
        return floor_model(sw, o["wall"], options=options, progress=bar)


def _time(text, sw, args, what):
    """A time in units ``t_c`` (a number) or a unit string (with --field and [physical])."""
    from ..units import parse_quantity  # deferred: CLI start-up

    try:
        return float(text)
    except ValueError:
        pass
    if sw.physical is None or args.field is None:
        raise InputError(f"{what} {text!r}: a time with units needs --field and the "
                         "swimmer's [physical] table (or give t_c)")
    return parse_quantity(text, "time", allow_zero=True) / sw.physical.scaling(args.field).time


def _feedback_setup(args, sw):
    """The closed-loop options, checked before anything runs (None without --feedback)."""
    from ..feedback import check_feedback_options  # deferred: CLI start-up

    given = [o for o, v in (("--sample", args.sample), ("--langevin", args.langevin),
                            ("--noise", None if args.noise == "0" else args.noise),
                            ("--delay", None if args.delay == "0" else args.delay)) if v]
    if not args.feedback:
        if given:
            raise InputError(f"{given[0]} needs --feedback")
        return None
    if args.sample is None:
        raise InputError("--feedback needs --sample=DT")
    unit = sw.physical.length if sw.physical is not None else None
    rel, deg = parse_vector(args.perturb, 2, "--perturb")
    fb = dict(sample=_time(args.sample, sw, args, "--sample"),
              delay=_time(args.delay, sw, args, "--delay"),
              noise=_length(args.noise, unit, "--noise"), trials=args.trials, rel=rel,
              deg=deg, langevin=args.langevin)
    check_feedback_options(**fb)
    return fb


def _feedback(args, sw, plan, fb, out):
    """The closed loop around ``plan``: its keys into ``out``; returns the study."""
    from ..navigation.feedback import navigation_feedback  # deferred: CLI start-up

    r = navigation_feedback(plan, sw, seed=args.seed, **fb)
    d = r.as_dict()
    out.update({k: v for k, v in d.items() if k not in ("success", "message")})
    out["feedback_message"] = r.message
    return r


def _si(sw, args, plan, out):
    """``T_s`` (with --field) and ``x_final_m`` (with [physical]) into ``out``."""
    if sw.physical is None:
        return
    if out.get("x_final") is not None:
        out["x_final_m"] = [v * sw.physical.length for v in out["x_final"]]
    if args.field is not None:
        tc = sw.physical.scaling(args.field).time
        out["T_s"] = plan.T * tc
        out["baseline_T_s"] = None if out["baseline_T"] is None else out["baseline_T"] * tc


def _protocol(args, sw, plan, rig, out):
    from ..navigation.export import to_protocol  # deferred: CLI start-up

    prot = to_protocol(plan.field, sw.physical, field_T=args.field, t_end=plan.T,
                       sample_rate=None if rig is not None else 1000.0, p0=plan.q0, rig=rig,
                       metadata={"swimmer": sw.name})
    out.update(protocol=str(args.protocol), protocol_samples=int(prot.t.size))
    defer(args, lambda: prot.save(args.protocol))


def _follow(args, sw):
    """``--follow``: the curve tracked on the full model at the fastest stable driving."""
    from ..navigation.follow import follow_path, parse_curve  # deferred: CLI start-up
    from ..navigation.reduced import reduced_model  # deferred: CLI start-up

    unused = [o for o, v in (("--to", args.to), ("--obstacles", args.obstacles),
                             ("--protocol", args.protocol), ("--feedback", args.feedback or None),
                             ("--from", None if args.start == "0,0,0" else args.start))
              if v is not None]
    if unused:
        raise InputError(f"{unused[0]} does not go with --follow (the curve starts at its "
                         "first point)")
    if args.lookahead is not None and not args.lookahead > 0:
        raise InputError(f"--lookahead must be positive, got {args.lookahead:g}")
    curve = parse_curve(args.follow)
    Ma_lo, Ma_hi = _pair(args.Ma_bounds, "--Ma-bounds", (0.0, math.inf))
    model = reduced_model(sw, Ma_bounds=(Ma_lo, Ma_hi),
                          cos_psi_bounds=_pair(args.cos_psi_bounds, "--cos-psi-bounds",
                                               (0.0, 0.0)),
                          turn_rate_max=args.turn_rate_max)
    r = follow_path(sw, model, curve, lookahead=args.lookahead, flow=_flow(args, sw))
    out = dict(r.as_dict(), model=model.as_dict())
    if args.plot:
        from ..navigation.plot3d import plot_following  # deferred: CLI start-up

        defer(args, lambda: plot_following(r, args.plot))
    if args.json:
        print_json(out)
    else:
        print(f"swimmer {sw.name}: {model.message}")
        print(f"  {r.message}; T = {r.T:.6g} t_c")
    if not r.success:
        raise SolverError(f"the curve was not followed to its end: {r.message}")


def _navigate(args):
    from ..navigation.planner import plan_navigation  # deferred: CLI start-up

    sw = load(args)
    if args.follow is not None:
        if args.wall is not None:
            raise InputError("--wall with --follow is not modelled yet (path following in "
                             "unbounded fluid or a flow)")
        return _follow(args, sw)
    if args.to is None:
        raise InputError("navigate needs --to=X,Y,Z (or --follow=CURVE)")
    o = _setup(args, sw)
    fb = _feedback_setup(args, sw)
    rig = o.pop("rig")
    plan = plan_navigation(sw, N=args.N, baseline=args.baseline, **o)
    out = plan.as_dict()
    _si(sw, args, plan, out)
    fbr = _feedback(args, sw, plan, fb, out) if fb is not None and plan.success else None
    if plan.success and args.protocol is not None:
        _protocol(args, sw, plan, rig, out)
    if args.plot and plan.model is not None:
        from ..navigation.plot3d import plot_navigation  # deferred: CLI start-up

        defer(args, lambda: plot_navigation(plan, args.plot, pursuit=plan.baseline))
    if args.json:
        print_json(out)
    else:
        _print(sw, plan, out)
        if fbr is not None:
            print(f"  closed loop: {fbr.message}")
    if not plan.success:
        raise SolverError(f"navigation not planned: {plan.message}")


def _print(sw, plan, out):
    m = plan.model
    print(f"swimmer {sw.name}: {m.message}")
    print(f"  {plan.message}")
    if math.isfinite(plan.T):
        print(f"  T = {plan.T:.6g} t_c (lower bound {plan.T_lower:.6g}, ratio "
              f"{plan.T / plan.T_lower:.4f}); planned in {plan.stats['plan_seconds']:.2f} s")
    if "T_s" in out:
        print(f"  T = {out['T_s']:.4g} s")
    if plan.verification is not None and plan.verification.gap_min is not None:
        print(f"  along the floor z = {plan.wall.z:g}: smallest gap "
              f"{plan.verification.gap_min:.3g} l")
    if plan.baseline is not None:
        print(f"  pure pursuit: {plan.baseline.message}")
    if "protocol" in out:
        print(f"  protocol {out['protocol']}: {out['protocol_samples']} samples")

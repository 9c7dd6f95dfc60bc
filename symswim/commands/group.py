"""Group commands: ``symswim group map|optimise|steer|navigate GROUP.toml`` (several swimmers, one
field; see :mod:`symswim.group`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import SolverError, SymswimError
from ..files import atomic_path
from ._common import (
    add_json,
    defer,
    finite_float,
    parse_vector,
    positive_int,
    print_json,
    quantity,
)

# deferred: CLI start-up. The library (symswim.group, its plots) is imported inside the run
# functions: the full parser (``symswim --help``) imports every command module, and importing
# symswim.group here made ``symswim --help`` take 1.5-1.9 s instead of 1.1-1.2 s (three runs
# each, this machine).

__all__ = ["register"]


def _pair(text, what, *, lo=None, hi=None):
    a, b = parse_vector(text, 2, what)
    if not a < b:
        raise SymswimError(f"{what} must be LO,HI with LO < HI, got {text!r}")
    if lo is not None and a < lo or hi is not None and b > hi:
        raise SymswimError(f"{what} must lie in [{lo:g}, {hi:g}], got {text!r}")
    return a, b


def _group_arg(p):
    p.add_argument("group", metavar="GROUP",
                   help="group file (TOML with [[swimmer]] entries) or a shipped group name")
    p.add_argument("--field", type=quantity("field"), default=None, metavar="B",
                   help="field magnitude (e.g. 5mT) for physical outputs (needs every "
                        "swimmer's [physical] table)")


def _bounds_args(p):
    p.add_argument("--Ma-bounds", dest="Ma_bounds", metavar="LO,HI",
                   help="bounds of the reference Mason number (default 0 to the largest "
                        "sigma1_i/r_i)")
    p.add_argument("--cos-psi-bounds", dest="cos_psi_bounds", metavar="LO,HI", default="-1,1",
                   help="bounds of cos psi (default -1,1)")


def register(sub):
    p = sub.add_parser("group", help="several swimmers in one field: joint maps, selective "
                                     "driving, steering to separate targets")
    gsub = p.add_subparsers(dest="group_command", metavar="{map,optimise,steer,navigate}")
    gsub.required = True

    _register_map(gsub)
    _register_optimise(gsub)
    _register_steer(gsub)
    _register_navigate(gsub)


def _register_map(gsub):
    """``symswim group map``."""
    m = gsub.add_parser("map", help="joint map of regimes and speeds over (Ma, cos psi)")
    _group_arg(m)
    m.add_argument("--Ma-range", dest="Ma_range", metavar="LO,HI",
                   help="reference Ma range (default 0.02 to 1.2 times the largest "
                        "sigma1_i/r_i)")
    m.add_argument("--cos-psi-range", dest="cos_psi_range", metavar="LO,HI", default="-0.2,0.2",
                   help="cos psi range (default -0.2,0.2)")
    m.add_argument("--n-Ma", dest="n_Ma", type=positive_int, default=61,
                   help="grid points in Ma (default 61)")
    m.add_argument("--n-cos-psi", dest="n_cos_psi", type=positive_int, default=41,
                   help="grid points in cos psi (default 41)")
    m.add_argument("--no-drift", dest="drift", action="store_false",
                   help="do not simulate the drift of tumbling swimmers")
    m.add_argument("--t-drift", dest="t_drift", type=finite_float, default=None,
                   help="length of the drift simulations (own units t_c)")
    m.add_argument("--still", type=finite_float, default=None,
                   help="speeds below this count as nearly still (group units; default 10 %% "
                        "of the largest stable speed)")
    m.add_argument("--plot", metavar="FILE", help="write the joint map figure")
    m.add_argument("--npz", metavar="FILE", help="write the arrays of the map")
    add_json(m)
    m.set_defaults(run=_map)


def _register_optimise(gsub):
    """``symswim group optimise``."""
    o = gsub.add_parser("optimise", help="selective driving: signs of the speeds, or one fast")
    _group_arg(o)
    o.add_argument("--signs", metavar="S1,S2,...",
                   help="sign of each swimmer's speed: +, - or 0 (nearly still)")
    o.add_argument("--fast", metavar="LABEL|K",
                   help="instead of --signs: make this swimmer (label or 1-based index) as "
                        "fast as possible")
    o.add_argument("--below", type=finite_float, default=None,
                   help="with --fast: the others' |speed| at most this (group units)")
    o.add_argument("--margin", type=finite_float, default=1e-4,
                   help="stability margin delta >= 0 of every swimmer: eigenvalues' real parts "
                        "<= -delta (group time units; default 1e-4)")
    o.add_argument("--still-fraction", dest="still_frac", type=finite_float, default=0.1,
                   help="a '0' swimmer's |speed| at most this fraction of the margin "
                        "(default 0.1)")
    o.add_argument("--every-branch", dest="every_branch", action="store_true",
                   help="with --signs: the signs must hold on every stable branch of each "
                        "swimmer (the worst branch counts)")
    _bounds_args(o)
    add_json(o)
    o.set_defaults(run=_optimise)


def _register_steer(gsub):
    """``symswim group steer``."""
    s = gsub.add_parser("steer", help="minimum-time steering of every swimmer to its target")
    _group_arg(s)
    s.add_argument("--targets", required=True, metavar="X1,X2,...",
                   help="axial target of each swimmer (units l of the first swimmer)")
    s.add_argument("--start-Ma", dest="start_Ma", type=finite_float, default=None,
                   help="start driving's Ma: each swimmer starts on its fastest stable "
                        "equilibrium there (default 0.3 min sigma1_i/r_i)")
    s.add_argument("--start-cos-psi", dest="start_cos_psi", type=finite_float, default=None,
                   help="start driving's cos psi (default 0)")
    s.add_argument("--tol", type=finite_float, default=0.5,
                   help="every swimmer within this of its target (units l; default 0.5)")
    s.add_argument("--N", type=positive_int, default=6,
                   help="control intervals of the collocation (default 6; phases: the legs "
                        "of the pulsed baseline)")
    s.add_argument("--max-iter", dest="max_iter", type=positive_int, default=None,
                   help="Ipopt iterations at most (default 200 with collocation, 300 with "
                        "phases)")
    s.add_argument("--robustness", type=positive_int, default=None, metavar="TRIALS",
                   help="also apply the control to TRIALS perturbed groups (3 %% on M12, M22, "
                        "magnetisation turned 3 deg)")
    s.add_argument("--seed", type=int, default=0, help="seed of the perturbations and of the "
                                                      "thermal noise")
    s.add_argument("--method", choices=("auto", "collocation", "phases"), default="auto",
                   help="auto (default): phases, or collocation if the phases cannot start "
                        "and the horizon's lower bound needs at most 50 collocation elements "
                        "per swimmer (said in the output and the key 'method'); "
                        "collocation: every instant collocated (short targets); phases: "
                        "collocated transients and steady legs on stable equilibria, from a "
                        "branch pulse and the selective baseline (long targets, e.g. +-20)")
    s.add_argument("--langevin", metavar="XI1,XI2,...", default=None,
                   help="also apply the control under thermal noise at these Langevin numbers "
                        "xi = |m| B/(k_B T) of the first swimmer (> 0; 'inf' = no noise)")
    s.add_argument("--noise-trials", dest="noise_trials", type=positive_int, default=20,
                   help="noisy trajectories per swimmer and Langevin number (default 20)")
    s.add_argument("--plot", metavar="FILE", help="write the steering figure")
    _bounds_args(s)
    add_json(s)
    s.set_defaults(run=_steer)


def _load(args):
    from ..group import load_group  # deferred: CLI start-up

    g = load_group(args.group)
    if args.field is not None and not g.physical:
        raise SymswimError("--field needs every swimmer's [physical] table; this group has "
                           "none (its swimmers share one scaling)")
    return g


def _bounds(args, g):
    Mb = None if args.Ma_bounds is None else _pair(args.Ma_bounds, "--Ma-bounds", lo=0.0)
    cb = _pair(args.cos_psi_bounds, "--cos-psi-bounds", lo=-1.0, hi=1.0)
    return Mb, cb


def _physical(g, args, Ma):
    if args.field is None:
        return {}
    return {"field_T": args.field, "frequency_Hz": g.frequency(Ma, args.field),
            "t_c_s": g.time_scale(args.field)}


def _map(args):
    from ..group import joint_map  # deferred: CLI start-up
    from ..group.costs import map_cost  # deferred: CLI start-up

    g = _load(args)
    s1 = float(g.sigma1_ref().max())
    Mr = (0.02 * s1, 1.2 * s1) if args.Ma_range is None else _pair(args.Ma_range, "--Ma-range",
                                                                  lo=0.0)
    cr = _pair(args.cos_psi_range, "--cos-psi-range", lo=-1.0, hi=1.0)
    if args.t_drift is not None and not args.t_drift > 0:
        raise SymswimError(f"--t-drift must be > 0, got {args.t_drift:g}")
    if args.still is not None and args.still < 0:
        raise SymswimError(f"--still must be >= 0, got {args.still:g}")
    map_cost(g, args.n_Ma, args.n_cos_psi, Ma_range=Mr, cos_psi_range=cr, drift=args.drift,
             t_drift=args.t_drift)
    res = joint_map(g, np.linspace(*Mr, args.n_Ma), np.linspace(*cr, args.n_cos_psi),
                    drift=args.drift, t_drift=args.t_drift, still=args.still)
    if args.npz:
        with atomic_path(Path(args.npz), suffix=".npz") as tmp:
            np.savez(tmp, **res.npz_arrays())
    if args.plot:
        from ..plotting.group import plot_joint_map  # deferred: CLI start-up

        plot_joint_map(res, args.plot)
    summary = {"group": g.name, **res.as_dict(), "message": g.message}  # the scalings said
    if args.json:
        print_json(summary)
        return
    print(f"group {g.name}: {len(g)} swimmers ({', '.join(g.labels)}); dilute, no interaction")
    print(f"  {g.message}")
    print(f"  grid {args.n_Ma} x {args.n_cos_psi}; 'nearly still' below {res.still:.3g}")
    for k, v in summary["selective_points"].items():
        print(f"  {k} (forward / backward or still): {v} grid points")
    for f in (args.npz, args.plot):
        if f:
            print(f"wrote {f}")


def _fast_index(g, text):
    if text in g.labels:
        return g.labels.index(text)
    try:
        k = int(text)
    except ValueError:
        raise SymswimError(f"--fast must be a label ({', '.join(g.labels)}) or an index "
                           f"1..{len(g)}, got {text!r}") from None
    if not 1 <= k <= len(g):
        raise SymswimError(f"--fast index must be in 1..{len(g)}, got {k}")
    return k - 1


def _optimise(args):
    from ..group import parse_signs, selective_driving  # deferred: CLI start-up

    g = _load(args)
    Mb, cb = _bounds(args, g)
    if (args.signs is None) == (args.fast is None):
        raise SymswimError("give exactly one of --signs and --fast")
    if args.margin < 0:
        raise SymswimError(f"--margin must be >= 0, got {args.margin:g}")
    if not args.still_frac >= 0:
        raise SymswimError(f"--still-fraction must be >= 0, got {args.still_frac:g}")
    kw = dict(margin=args.margin, Ma_bounds=Mb, cos_psi_bounds=cb, still_frac=args.still_frac,
              every_branch=args.every_branch)
    if args.signs is not None:
        if args.below is not None:
            raise SymswimError("--below goes with --fast")
        res = selective_driving(g, signs=parse_signs(args.signs, len(g)), **kw)
    else:
        if args.below is None or args.below < 0:
            raise SymswimError("--fast needs --below >= 0")
        res = selective_driving(g, fast=_fast_index(g, args.fast), below=args.below, **kw)
    out = res.as_dict()
    out["message"] = res.message + "; " + g.message
    out.update(_physical(g, args, res.Ma))
    if args.field is not None:
        for d, mem in zip(out["swimmers"], g.members):
            d["speed_m_per_s"] = d["v_ax"] * mem.swimmer.physical.scaling(args.field).velocity
    if args.json:
        print_json(out)
        return
    print(f"group {g.name}: {res.message}")
    print(f"  {g.message}")
    print(f"  Ma = {res.Ma:.6g}, cos psi = {res.cos_psi:.6g}; objective {res.objective:.4e} "
          f"(dense grid: {res.grid_objective:.4e})")
    for s in res.swimmers:
        print(f"  {s.label}: v_ax = {s.v_ax: .4e} (group units {s.v_ref: .4e}), "
              f"{'stable' if s.stable else 'UNSTABLE'} (margin {s.margin:.3e}), "
              f"theta = {s.theta:.4f}, phi = {s.phi:.4f}")


def _langevin_list(text):
    """``--langevin=XI1,XI2,...`` -> list of floats > 0 (``inf`` allowed) or ``None``."""
    if text is None:
        return None
    try:
        xis = [float(x) for x in text.split(",")]
    except ValueError:
        xis = []
    if not xis or not all(x > 0 for x in xis):  # NaN fails the test too
        raise SymswimError(f"--langevin must be comma-separated numbers > 0 (or inf), got "
                           f"{text!r}")
    return xis


def _start_driving(args, g):
    """The start driving of ``--start-Ma`` / ``--start-cos-psi`` (the other from
    :func:`symswim.group.default_start`), or ``None`` for the default."""
    from ..group import default_start  # deferred: CLI start-up

    if args.start_Ma is None and args.start_cos_psi is None:
        return None
    d = default_start(g)
    start = (d[0] if args.start_Ma is None else args.start_Ma,
             d[1] if args.start_cos_psi is None else args.start_cos_psi)
    if not start[0] > 0:
        raise SymswimError(f"--start-Ma must be > 0, got {start[0]:g}")
    if not -1 < start[1] < 1:
        raise SymswimError(f"--start-cos-psi must lie in (-1, 1), got {start[1]:g}")
    return start


def _steer(args):
    from ..group import steer_with  # deferred: CLI start-up
    from ..group.costs import steer_cost  # deferred: CLI start-up

    g = _load(args)
    Mb, cb = _bounds(args, g)
    X = parse_vector(args.targets, len(g), "--targets")
    if not args.tol > 0:
        raise SymswimError(f"--tol must be > 0, got {args.tol:g}")
    start = _start_driving(args, g)
    xis = _langevin_list(args.langevin)
    steer_cost(g, X, N=args.N, robustness=args.robustness or 0,
               noise_trials=args.noise_trials if xis else 0, langevin=len(xis or ()),
               start=start, tol=args.tol, Ma_bounds=Mb, cos_psi_bounds=cb)
    res = steer_with(g, X, method=args.method, start=start, tol=args.tol, Ma_bounds=Mb,
                     cos_psi_bounds=cb, N=args.N, max_iter=args.max_iter)
    out = res.as_dict()
    out["group_message"] = g.message
    out.update(_steer_physical(g, args, res))
    out.update(_steer_robustness(g, args, res, xis))
    if args.plot:
        _plot_steering(g, res, args.plot)
    if args.json:
        print_json(out)
        return
    _print_steer(g, args, res, out, xis)


def _steer_physical(g, args, res) -> dict:
    """The steering's duration, end positions and frequencies in SI units (where known)."""
    if not g.physical:
        return {}
    l0 = g.members[0].swimmer.physical.length
    out = {"x_final_m": (np.asarray(res.x_final) * l0).tolist()}
    if args.field is not None:
        tc = g.time_scale(args.field)
        out = {"field_T": args.field, "t_c_s": tc, "T_s": res.T * tc, **out,
               "frequency_Hz": [g.frequency(float(m), args.field) for m in res.Ma]}
    return out


def _steer_robustness(g, args, res, xis) -> dict:
    """``robustness`` (perturbed groups) and ``robustness_noise`` (thermal noise) as asked."""
    from ..group import noisy_robustness, steering_robustness  # deferred: CLI start-up

    out = {}
    if args.robustness:
        out["robustness"] = steering_robustness(g, res, trials=args.robustness,
                                                seed=args.seed).as_dict()
    if xis is not None:
        out["robustness_noise"] = noisy_robustness(g, res, xis, trials=args.noise_trials,
                                                   seed=args.seed).as_dict()
    return out


def _plot_steering(g, res, path):
    """The steering figure, from a simulation of the control at 400 times."""
    from ..group import simulate_group  # deferred: CLI start-up
    from ..plotting.group import plot_steering  # deferred: CLI start-up

    sim = simulate_group(g, res.t, res.Ma, res.cos_psi, res.q0, z0=res.z0,
                         t_eval=np.linspace(0.0, res.T, 400))
    plot_steering(res, path, simulation=sim)


def _print_steer(g, args, res, out, xis):
    print(f"group {g.name}: {res.message}")
    print(f"  {g.message}")
    print(f"  method: {res.method}")
    print(f"  T = {res.T:.6g} (baseline {res.baseline_T:.6g}); verified: {res.verified}")
    for lab, x, xt in zip(g.labels, res.x_final, res.targets):
        print(f"  {lab}: x_final = {x: .4f} (target {xt:g}, tol {res.tol:g})")
    for k, b in res.baselines.items():
        print(f"  baseline {k}: T = {b.T:.6g} ({b.message})")
    if args.robustness:
        print(f"  robustness: {out['robustness']['success_rate']:.2f} of {args.robustness} "
              f"perturbed groups within tol (median error "
              f"{out['robustness']['median_error']:.3g})")
    if xis is not None:
        rn = out["robustness_noise"]
        for xi, rate in zip(xis, rn["success_rate"]):
            print(f"  thermal noise xi = {xi:g}: {rate:.2f} of {args.noise_trials} within tol")
    if args.plot:
        print(f"wrote {args.plot}")


def _register_navigate(gsub):
    """``symswim group navigate``."""
    s = gsub.add_parser("navigate", help="every swimmer to its own 3-D target: phases about "
                                         "turning axes, verified on the full model")
    _group_arg(s)
    s.add_argument("--targets", required=True, metavar="X1,Y1,Z1:X2,Y2,Z2[:...]",
                   help="one 3-D target per swimmer (body lengths of the first swimmer, or "
                        "unit strings such as 200um with [physical] data)")
    s.add_argument("--from", dest="start", default=None, metavar="X1,Y1,Z1:...",
                   help="start positions, one per swimmer (default the origin for all)")
    s.add_argument("--tol", default="0.5", metavar="R",
                   help="every swimmer within this of its target (default 0.5 body lengths)")
    s.add_argument("--obstacles", default=None, metavar="FILE.toml",
                   help="obstacles file (as `symswim navigate`): the clearance is checked "
                        "along the simulated paths, not planned for")
    s.add_argument("--protocol", metavar="FILE.csv", default=None,
                   help="write the field as a protocol t_s,Bx_T,By_T,Bz_T (needs --field)")
    s.add_argument("--iterations", type=positive_int, default=6,
                   help="full simulations at most, per method (the refinement; default 6)")
    s.add_argument("--method", choices=("auto", "schedule", "ocp"), default="auto",
                   help="schedule: phases and turns, chord-refined; ocp: the minimum-time "
                        "OCP with the transients, started from the schedule; auto (default): "
                        "the shorter verified of the two within --budget")
    s.add_argument("--budget", type=float, default=900.0, metavar="SECONDS",
                   help="wall-clock budget of --method auto (default 900 s)")
    add_json(s)
    s.set_defaults(run=_navigate)


def _length(text, unit, what):
    """A length in the first swimmer's body lengths: a number or a unit string."""
    from ..units import parse_quantity  # deferred: CLI start-up

    t = text.strip()
    try:
        v = float(t)
    except ValueError:
        if unit is None:
            raise SymswimError(f"{what} {text!r}: unit strings need every swimmer's "
                               "[physical] table (give body lengths)") from None
        sign = -1.0 if t.startswith("-") else 1.0
        v = sign * parse_quantity(t.lstrip("-"), "length", allow_zero=True) / unit
    if not np.isfinite(v):
        raise SymswimError(f"{what} must be finite, got {text!r}")
    return v


def _points(text, n, unit, what):
    """``X1,Y1,Z1:X2,Y2,Z2:...`` -> an (n, 3) array."""
    parts = text.split(":")
    if len(parts) != n:
        raise SymswimError(f"{what} must give {n} points X,Y,Z separated by ':' (one per "
                           f"swimmer), got {len(parts)}")
    out = []
    for p in parts:
        xyz = p.split(",")
        if len(xyz) != 3:
            raise SymswimError(f"{what}: each point must be X,Y,Z, got {p!r}")
        out.append([_length(x, unit, what) for x in xyz])
    return np.array(out)


def _navigate_inputs(args, g):
    from ..navigation import read_obstacles  # deferred: CLI start-up

    if len(g) < 2:
        raise SymswimError(f"group {g.name!r} has one swimmer: `group navigate` needs at least "
                           "two (for one swimmer use `symswim navigate`)")
    unit = g.members[0].swimmer.physical.length if g.physical else None
    X = _points(args.targets, len(g), unit, "--targets")
    x0 = None if args.start is None else _points(args.start, len(g), unit, "--from")
    tol = _length(args.tol, unit, "--tol")
    if not tol > 0:
        raise SymswimError(f"--tol must be > 0, got {args.tol!r}")
    if args.protocol is not None and args.field is None:
        raise SymswimError("--protocol needs --field")
    obst = None if args.obstacles is None else read_obstacles(args.obstacles,
                                                              length_unit=unit)
    return X, x0, tol, obst


def _navigate(args):
    from ..group import navigate_group  # deferred: CLI start-up

    g = _load(args)
    X, x0, tol, obst = _navigate_inputs(args, g)
    res = navigate_group(g, X, start=x0, tol=tol, obstacles=obst, iterations=args.iterations,
                         method=args.method, budget=args.budget)
    out = res.as_dict()
    out["group_message"] = g.message
    if g.physical:
        out["x_final_m"] = (res.x_final * g.members[0].swimmer.physical.length).tolist()
    if args.field is not None:
        tc = g.time_scale(args.field)
        out.update(field_T=args.field, t_c_s=tc, T_s=res.T * tc,
                   frequency_Hz=[g.frequency(float(m), args.field) for m in res.schedule.Ma])
    if res.verified and args.protocol is not None:
        _navigate_protocol(args, g, res, out)
    if args.json:
        print_json(out)
    else:
        _print_navigate(g, res)
    if not res.verified:
        raise SolverError(f"group navigation not verified: {res.message}")


def _navigate_protocol(args, g, res, out):
    from ..navigation import to_protocol  # deferred: CLI start-up

    fmax = max(out["frequency_Hz"])
    rate = max(1000.0, 20.0 * fmax)        # at least 20 samples per field period
    prot = to_protocol(res.schedule.field(), g.members[0].swimmer.physical,
                       field_T=args.field, t_end=res.T, sample_rate=rate, p0=res.q0[0],
                       metadata={"group": g.name})
    out.update(protocol=str(args.protocol), protocol_samples=int(prot.t.size))
    defer(args, lambda: prot.save(args.protocol))


def _print_navigate(g, res):
    print(f"group {g.name}: {res.message}")
    print(f"  {g.message}")
    print(f"  method: {res.method} ({res.method_detail}); verified: {res.verified}")
    print(f"  T = {res.T:.6g} (analytic allocation {res.baseline_T:.6g}, one after the other "
          f"{res.sequential_T:.6g})")
    s = res.schedule
    for k in range(s.Ma.size):
        what = (f"turn at {s.W[k]:.4g}/t_c to ({', '.join(f'{v:.3f}' for v in s.axis_end[k])})"
                if s.turn[k] else
                f"axis ({', '.join(f'{v:.3f}' for v in s.axis[k])})")
        print(f"  [{s.t[k]:.6g}, {s.t[k + 1]:.6g}]: Ma = {s.Ma[k]:.5g}, cos psi = "
              f"{s.cos_psi[k]:.3g}, {what}")
    for lab, x, xt in zip(g.labels, res.x_final, res.targets):
        print(f"  {lab}: x_final = ({', '.join(f'{v:.3f}' for v in x)}) target "
              f"({', '.join(f'{v:g}' for v in xt)})")

"""What ``noise`` and ``simulate --langevin`` share: their option checks, the noisy
``simulate`` run, and the lab-frame model of :mod:`symswim.brownian` that both run with
``--wall``, gravity or a flow without a rotating frame (a module of its own so that the two
command modules do not import each other)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import InputError
from ..progress import Progress
from ._common import defer, load, parse_vector, print_json, resolve_driving
from ._flow import EnvironmentRun, flow_from_args, start_position
from ._gravity import loads_given, loads_keys, resolve_loads
from ._wall import check_start, wall_from_args

__all__ = ["MAX_STATES", "LAB_MAX_SECONDS", "FLOOR_LOOKUP_SECONDS", "check_noise_args",
           "check_plot_path", "lab_model", "run_noise_lab", "run_simulate_langevin"]

#: Largest ``--n`` with ``--states`` (the JSON holds ``n x 4`` numbers).
MAX_STATES = 100_000


def check_plot_path(path):
    """The noise figures are written as .png, .pdf or .svg only (the folder and the format were
    checked by :func:`symswim.cli.check_outputs` before the command ran)."""
    from pathlib import Path


    if Path(path).suffix.lower() not in (".png", ".pdf", ".svg"):
        raise InputError(f"--plot must end in .png, .pdf or .svg, got {path!r}")


def check_noise_args(args):
    """The options of ``noise`` and ``simulate --langevin``: one line :class:`InputError`."""
    from ..noise import MAX_TRAJECTORIES  # deferred: CLI start-up (commands/__init__)

    if not args.langevin > 0:
        raise InputError(f"--langevin must be > 0, got {args.langevin}")
    if getattr(args, "n", 1) > MAX_TRAJECTORIES:
        raise InputError(f"--n must be <= {MAX_TRAJECTORIES} (memory bound), got {args.n}")
    if getattr(args, "states", False) and args.n > MAX_STATES:
        raise InputError(f"--n must be <= {MAX_STATES} with --states, got {args.n}")
    if not args.t_end > 0:
        raise InputError(f"--t-end must be > 0, got {args.t_end}")
    if getattr(args, "burn_in", None) is not None and not 0 <= args.burn_in < args.t_end:
        raise InputError(f"--burn-in must lie in [0, t_end), got {args.burn_in}")
    if getattr(args, "dt", None) is not None:
        if not args.dt > 0:
            raise InputError(f"--dt must be > 0, got {args.dt}")
        if args.t_end / args.dt > 5e7:
            raise InputError(f"--dt too small: t_end/dt = {args.t_end / args.dt:.3g} > 5e7 "
                             "steps")
    if getattr(args, "core_radius", None) is not None and not 0 < args.core_radius < 1.5:
        raise InputError(f"--core-radius must lie in (0, 1.5), got {args.core_radius}")
    if getattr(args, "seed", 0) < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    if args.Ma is not None and not args.Ma >= 0:   # simulate may give --field, --frequency
        raise InputError(f"--Ma must be >= 0, got {args.Ma}")
    if not -1 <= args.cos_psi <= 1:
        raise InputError(f"--cos-psi must lie in [-1, 1], got {args.cos_psi}")


def run_simulate_langevin(args):
    """``simulate --langevin=XI``: one noisy trajectory (same keys as ``simulate``;
    ``converged_to`` is the branch whose core set was visited last, ``None`` if none); with
    ``--flow``, ``--wall`` or gravity the lab-frame model (:func:`_simulate_lab`)."""
    from .. import noise as nz  # deferred: CLI start-up (commands/__init__)

    if getattr(args, "flow", None) is not None or getattr(args, "wall", None) is not None \
            or loads_given(args):
        return _simulate_lab(args)
    args.n = 1
    check_noise_args(args)
    sw = load(args)
    q0 = np.array(parse_vector(args.q0, 4, "--q0"))
    if np.linalg.norm(q0) == 0:
        raise InputError("--q0 must be non-zero")
    if args.plot:
        check_plot_path(args.plot)
    with Progress(1.0, "simulate", enabled=args.progress) as bar:
        res = nz.langevin(sw, Ma=resolve_driving(args, sw).Ma, cos_psi=args.cos_psi,
                          xi=args.langevin, n=1,
                          t_end=args.t_end, seed=args.seed, q0=q0, burn_in=0.0, n_out=501,
                          progress=bar)
    label = int(res.labels[0])
    d = {"swimmer": sw.name, "Ma": res.Ma, "cos_psi": res.cos_psi, "t_end": res.t_end,
         "langevin": res.langevin, "seed": res.seed, "dt": res.dt,
         "q_final": res.q_final[0].tolist(), "x_final": res.x_final[0].tolist(),
         "converged_to": None if label < 0 else label,
         "stable_equilibria": [b.quaternion.tolist() for b in res.branches],
         "success": res.success, "message": res.message}
    if args.plot:
        from ..plotting.noise import plot_noisy_portrait  # deferred: CLI start-up

        defer(args, lambda: plot_noisy_portrait(res, args.plot, n_plot=1))
    if args.json:
        print_json(d)
        return
    print(f"swimmer {sw.name}: Ma = {res.Ma:g}, cos psi = {res.cos_psi:g}, xi = "
          f"{res.langevin:g}, t_end = {res.t_end:g} ({res.stats['steps']} steps of "
          f"{res.dt:.3g}, seed {res.seed})")
    print(f"  q_final = [{', '.join(f'{v: .6f}' for v in res.q_final[0])}]")
    print(f"  x_final = [{', '.join(f'{v: .6e}' for v in res.x_final[0])}]")
    print("  last branch visited: " + ("none" if label < 0 else f"#{label}")
          + (f" (core radius {res.core_radius:.3g})" if math.isfinite(res.core_radius) else ""))


# ---------------------------------------------------------------------------------------------
# The lab-frame model (symswim.brownian): noise and simulate --langevin in a flow or above a wall
# ---------------------------------------------------------------------------------------------

#: Longest lab-frame run accepted [s] (estimated from a measured step before any work)
LAB_MAX_SECONDS = 600.0
#: Cost of one floor-table look-up [s] for the estimate made before the table exists: 0.32 ms
#: measured for swimmer A on the shared 2-core machine (bench/bench_brownian.py cost), 0.5 ms
#: in docs/walls.md; a step makes three (the rates at the pose, whose look-up the noise
#: shares, the RFD's extra one, the predictor's rates)
FLOOR_LOOKUP_SECONDS = 0.5e-3


def lab_model(args, swimmer, driving):
    """Which model ``noise`` runs: ``("rotating", shift)`` without a wall or gravity and in a
    flow that keeps a rotating frame (none, a chamber, a uniform flow: ``shift`` of
    :func:`symswim.fluid.channel.driving_in_flow` or ``None``), else ``("lab", flow)``, the
    lab-frame model of :mod:`symswim.brownian` (a wall, gravity, or any other flow)."""
    from ..fluid.channel import driving_in_flow  # deferred: CLI start-up (commands/__init__)

    flow = flow_from_args(args, swimmer, driving)   # a malformed spec is an error here
    if getattr(args, "wall", None) is not None or loads_given(args):
        return "lab", flow
    if flow is None:
        return "rotating", None
    try:
        return "rotating", driving_in_flow(flow, Ma=driving.Ma, cos_psi=args.cos_psi)
    except InputError:   # no relative equilibria in this flow: the lab-frame model
        return "lab", flow


def _field_axis(args) -> np.ndarray:
    """The unit field axis of ``--axis`` (lab ``z`` without it)."""
    from ..linalg import unit  # deferred: CLI start-up (commands/__init__)

    text = getattr(args, "axis", None)
    return np.array([0.0, 0.0, 1.0]) if text is None else unit(parse_vector(text, 3, "--axis"),
                                                                "--axis")


def _repulsion_range(args) -> float:
    """The floor repulsion's range of ``--wall-repulsion`` (checked again with the floor)."""
    from ..fluid.floor import Repulsion  # deferred: CLI start-up (commands/__init__)

    if getattr(args, "wall_repulsion", None) is None:
        return Repulsion().range
    return Repulsion(*parse_vector(args.wall_repulsion, 2, "--wall-repulsion")).range


def _lab_setup(args, swimmer, driving, flow, x0, R0):
    """The checked :class:`symswim.brownian.EnvironmentDynamics` of the options, its step and
    the floor (``None`` without ``--wall``): the start, the step and the run's size are refused
    before the floor's table is built (one line each)."""
    from ..brownian import EnvironmentDynamics  # deferred: CLI start-up (commands/__init__)
    from ..navigation.field import AxisPath, MovingAxisField  # deferred: CLI start-up

    field = MovingAxisField(AxisPath.fixed(_field_axis(args)), Ma=float(driving.Ma),
                            cos_psi=args.cos_psi)
    loads = resolve_loads(args, swimmer) if hasattr(args, "gamma") else None
    check_start(swimmer, getattr(args, "wall", None), x0, R0)
    free = EnvironmentDynamics(swimmer, field=field, loads=loads, flow=flow)
    lim = free.limits()
    if args.wall is not None:
        lim = dataclasses.replace(lim, wall_range=_repulsion_range(args))
    h = lim.step(float(args.langevin), getattr(args, "dt", None))
    _check_lab_size(free, args, h, floor=args.wall is not None)
    wall = wall_from_args(args, swimmer)
    if wall is None:
        return free, h, None
    return EnvironmentDynamics(swimmer, field=field, loads=loads, flow=flow, wall=wall), h, wall


def _check_lab_size(free, args, h, *, floor: bool) -> None:
    """Refuse a run whose measured cost (one step of the free dynamics, plus the floor's
    look-ups) exceeds :data:`LAB_MAX_SECONDS`."""
    from ..brownian import seconds_per_step  # deferred: CLI start-up (commands/__init__)

    n = int(getattr(args, "n", 1))
    steps = math.ceil(args.t_end / h - 1e-9)
    per = seconds_per_step(free, xi=args.langevin, n=min(n, 4), q0=np.eye(4)[3]) / min(n, 4)
    seconds = n * steps * (per + (3 * FLOOR_LOOKUP_SECONDS if floor else 0.0))
    if seconds > LAB_MAX_SECONDS:
        raise InputError(f"the run is too large: {n} x {steps:.3g} steps of the lab-frame model "
                         f"need about {seconds / 60:.2g} min (more than "
                         f"{LAB_MAX_SECONDS / 60:.0f} min): lower --n or --t-end")


def _lab_keys(args, swimmer, driving, flow, wall) -> dict:
    """The keys every lab-frame run prints: the model, the driving, the flow and the floor."""
    d = {"swimmer": swimmer.name, "model": "lab", "Ma": float(driving.Ma),
         "cos_psi": args.cos_psi}
    if flow is not None:
        d["flow"] = args.flow
    if wall is not None:
        d["wall"] = wall.as_dict()
    return d | loads_keys(args, swimmer)


def run_noise_lab(args, swimmer, driving, flow) -> None:
    """``noise`` with ``--wall`` or in a flow without relative equilibria: ``--n`` lab-frame
    trajectories from random orientations at ``--x0`` (:mod:`symswim.brownian`), their
    velocity along the field's axis, precession and, above a floor, heights and drift."""
    from ..brownian import brownian, lab_statistics  # deferred: CLI start-up
    from ..dynamics import random_quaternions  # deferred: CLI start-up (commands/__init__)
    from ..linalg import quat_to_rot  # deferred: CLI start-up (commands/__init__)

    check_noise_args(args)
    if args.plot:
        raise InputError("--plot with the lab-frame model (--wall or this flow) is not "
                         "available yet; use --json")
    if args.states or args.core_radius is not None:
        raise InputError("--states and --core-radius belong to the rotating-frame model "
                         "(no --wall, a chamber or a uniform flow)")
    x0 = start_position(args, swimmer, driving)
    q0 = random_quaternions(args.n, seed=np.random.default_rng(args.seed))
    dyn, h, wall = _lab_setup(args, swimmer, driving, flow, x0, quat_to_rot(q0[0]))
    with Progress(1.0, "noise", enabled=args.progress) as bar:
        run = brownian(dyn, xi=args.langevin, t_end=args.t_end, n=args.n, dt=h, x0=x0, q0=q0,
                       seed=args.seed, burn_in=args.burn_in, progress=bar)
    stats = lab_statistics(run, axis=_field_axis(args))
    d = {**_lab_keys(args, swimmer, driving, dyn.environment.flow, wall), **run.as_dict(),
         **stats.as_dict(), "success": run.success and stats.success}
    if args.json:
        print_json(d)
        return
    lo, hi = stats.mean_v_ax_ci
    floor = f", floor z = {args.wall:g}" if wall else ""
    print(f"swimmer {swimmer.name}: Ma = {driving.Ma:g}, cos psi = {args.cos_psi:g}, xi = "
          f"{args.langevin:g} (lab-frame model{floor}"
          f"{', flow ' + args.flow if flow is not None else ''}): {run.n} trajectories to t = "
          f"{run.t_end:g} (dt = {run.dt:.3g}, seed {run.seed}, {run.seconds:.3g} s)")
    print(f"  mean velocity along the axis {stats.mean_v_ax:.4e}  95% [{lo:.4e}, {hi:.4e}]")
    print(f"  mean velocity [{', '.join(f'{v: .4e}' for v in stats.mean_velocity)}]; "
          f"sin precession {stats.sin_precession:.4f}")
    if wall is not None:
        print(f"  height above the floor: min {stats.height_min:.4g}, mean "
              f"{stats.height_mean:.4g}; drift along the floor "
              f"[{', '.join(f'{v: .4e}' for v in stats.drift_velocity)}]")
    if not run.success:
        print(f"  failed: {run.message}")


def _simulate_lab(args) -> None:
    """``simulate --langevin`` with ``--flow``, ``--wall`` or gravity: one lab-frame
    trajectory, the keys of ``simulate --flow/--wall``
    (:class:`symswim.commands._flow.EnvironmentRun`) plus ``langevin, seed, dt, steps`` (and
    the loads' keys); ``mean_velocity`` is the conditional-mean estimator over the second
    half."""
    from ..brownian import brownian  # deferred: CLI start-up (commands/__init__)
    from ..linalg import quat_to_rot, unit  # deferred: CLI start-up (commands/__init__)
    from ..navigation.model import MovingAxisRun, lab_orientation  # deferred: CLI start-up

    args.n = 1
    check_noise_args(args)
    if args.plot:
        raise InputError("--plot with --langevin and --flow or --wall is not available yet; "
                         "use --json")
    sw = load(args)
    driving = resolve_driving(args, sw)
    q0 = unit(parse_vector(args.q0, 4, "--q0"), "--q0")
    x0 = start_position(args, sw, driving)
    flow = flow_from_args(args, sw, driving)
    dyn, h, wall = _lab_setup(args, sw, driving, flow, x0, quat_to_rot(q0).T)
    p0 = lab_orientation(q0, dyn.field)
    with Progress(1.0, "simulate", enabled=args.progress) as bar:
        run = brownian(dyn, xi=args.langevin, t_end=args.t_end, dt=h, x0=x0, q0=p0,
                       seed=args.seed, burn_in=0.5 * args.t_end, progress=bar)
    path = MovingAxisRun(success=run.success, message=run.message, t=run.t, x=run.x[0],
                         q=run.q[0], field=dyn.field, nfev=2 * run.steps)
    out = EnvironmentRun(run.success, run.message, path, float(driving.Ma), args.cos_psi,
                         np.asarray(run.v_mean[0]), dyn.environment.flow, wall)
    d = {"swimmer": sw.name, **out.as_dict(), "model": "lab", "langevin": run.langevin,
         "seed": run.seed, "dt": run.dt, "steps": run.steps, **loads_keys(args, sw)}
    if args.json:
        print_json(d)
        return
    print(f"swimmer {sw.name}: Ma = {driving.Ma:g}, cos psi = {args.cos_psi:g}, xi = "
          f"{run.langevin:g}, t_end = {run.t_end:g} (lab-frame model, {run.steps} steps of "
          f"{run.dt:.3g}, seed {run.seed})")
    print(f"  q_final = [{', '.join(f'{v: .6f}' for v in d['q_final'])}]")
    print(f"  x_final = [{', '.join(f'{v: .6e}' for v in d['x_final'])}]")
    print(f"  mean lab velocity (second half) = "
          f"[{', '.join(f'{v: .6e}' for v in d['mean_velocity'])}]")
    if wall is not None:
        print(f"  height above the floor: min {d['height_min']:.4g}, final "
              f"{d['height_final']:.4g}")

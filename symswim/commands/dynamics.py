"""Dynamics commands: ``simulate`` (one trajectory) and ``basins`` (basins of attraction)."""

from __future__ import annotations

import numpy as np

from ..errors import InputError, SolverError
from ..invariants import invariants
from ..linalg import quat_to_rot, unit
from ..progress import Progress
from ..units import format_quantity as fq
from ._common import (
    add_driving,
    add_json,
    add_swimmer,
    defer,
    finite_float,
    load,
    nonneg_int,
    parse_vector,
    positive_int,
    print_json,
    resolve_driving,
)
from ._flow import add_flow_option, run_simulate_in_flow, start_position
from ._gravity import add_loads, loads_keys, resolve_loads
from ._langevin import run_simulate_langevin
from ._wall import add_wall_option, check_start, wall_from_args

__all__ = ["register"]


def _common(p):
    add_swimmer(p)
    add_driving(p)
    p.add_argument("--cos-psi", type=finite_float, required=True, dest="cos_psi",
                   help="cosine of the cone angle psi, in [-1, 1]")
    p.add_argument("--rtol", type=finite_float, default=None,
                   help="relative tolerance of the integrator (default 1e-6)")
    p.add_argument("--atol", type=finite_float, default=None,
                   help="absolute tolerance of the integrator (default 1e-9)")
    p.add_argument("--tol", type=finite_float, default=None,
                   help="classification tolerance on the sign-free quaternion distance "
                        "(default 1e-2)")
    p.add_argument("--window", type=finite_float, default=None,
                   help="the end state must also be within tol this long before t_end "
                        "(default 0.1 t_end)")
    p.add_argument("--plot", metavar="FILE", help="write a figure (format from the suffix)")
    p.add_argument("--progress", action="store_true", default=None,
                   help="show the progress bar even when stderr is not a terminal")
    add_loads(p)
    add_json(p)


def register(sub):
    p = sub.add_parser("simulate", help="integrate one orientation and its lab-frame path")
    _common(p)
    p.add_argument("--q0", required=True, metavar="Q1,Q2,Q3,Q4",
                   help="initial quaternion (q4 scalar part; normalised)")
    p.add_argument("--t-end", type=finite_float, required=True, dest="t_end",
                   help="final time (units t_c)")
    # thermal noise (symswim.noise; with --flow/--wall symswim.brownian: commands/_langevin.py)
    p.add_argument("--langevin", type=finite_float, default=None, metavar="XI",
                   help="add thermal noise at the Langevin number xi = |m| B/(k_B T) (> 0)")
    p.add_argument("--seed", type=nonneg_int, default=0, help="random seed with --langevin")
    add_flow_option(p, position=True)   # --flow: the lab-frame model (commands/_flow.py)
    add_wall_option(p)                  # --wall: the lab-frame model above a floor (_wall.py)
    p.set_defaults(run=_simulate)

    p = sub.add_parser("basins", help="basins of attraction from random initial orientations")
    _common(p)
    p.add_argument("--n", type=positive_int, required=True, help="number of orientations")
    p.add_argument("--seed", type=nonneg_int, default=0,
                   help="seed of the random orientations (integer >= 0, default 0)")
    p.add_argument("--t-end", type=finite_float, default=5000.0, dest="t_end",
                   help="final time (units t_c, default 5000)")
    p.add_argument("--n-plot", type=positive_int, default=200, dest="n_plot",
                   help="trajectories drawn in the phase portrait (default 200)")
    p.set_defaults(run=_basins)


def _options(args):
    from .. import dynamics as dy  # deferred: CLI start-up (commands/__init__)

    opts = {"rtol": dy.DEFAULT_RTOL if args.rtol is None else args.rtol,
            "atol": dy.DEFAULT_ATOL if args.atol is None else args.atol,
            "tol": dy.DEFAULT_TOL if args.tol is None else args.tol,
            "window": args.window}

    for k in ("rtol", "atol", "tol"):
        if not opts[k] > 0:
            raise InputError(f"--{k} must be > 0, got {opts[k]}")
    if not opts["rtol"] < 1:
        raise InputError(f"--rtol is a relative tolerance and must be < 1, got {opts['rtol']}")
    return opts


def opts_window(sim, args):
    """The averaging window of the mean velocity: whole field periods in the last half of
    the run (if one fits), else ``--window`` or ``0.1 t_end``."""
    Ma = sim.equilibria.Ma
    if Ma > 0 and 0.5 * sim.t_end >= 2 * np.pi / Ma:
        T = 2 * np.pi / Ma
        return T * np.floor(0.5 * sim.t_end / T)
    return 0.1 * sim.t_end if args.window is None else args.window


#: Longest run accepted [s] (estimated before any work; lower --t-end or --n below it)
MAX_SECONDS = 600.0
#: Integrator steps per unit ``t_end * rate`` (``rate = max(sigma1, Ma, ||K||)``): measured
#: 2.7-2.9 on A with loads (``||K||`` = 1.2 and 12, t_end 100 and 1000) and on A tumbling
#: past step-out (Ma = 0.066, t_end 1e5: 17 672 steps in 20 s of CPU); 0.3-0.8 where the
#: swimmer settles (A at Ma = 0.015, B at 0.01, t_end 1e5): 3 is the upper of the measurements
STEPS_PER_RATE = 3.0
#: Cost of one step [s]: about 1.1 ms for one trajectory (simulate A with loads, 32 235
#: steps in 36 s of CPU) plus about 1 us per trajectory of a batch (basins A, n = 1 vs 1000:
#: 0.6 vs 1.7 ms per step), on this project's 2-core test machine
SECONDS_PER_STEP = 1.1e-3
SECONDS_PER_STEP_AND_TRAJECTORY = 1e-6
#: Working memory of the batched integrator per trajectory (states, stages, outputs) [bytes];
#: measured 1.2 kB (peak RSS of basins A, n = 1e3 vs 1e5), with a margin
BYTES_PER_TRAJECTORY = 2000


def _check_work(sw, Ma, t_end, n, loads=None):
    """Refuse, before any work, runs that cannot finish or do not fit: the explicit
    integrator takes about ``STEPS_PER_RATE t_end rate`` steps with ``rate = max(sigma1, Ma,
    ||K||)`` (``||K||`` the loads' rotation rate, :func:`symswim.loads.gravity_rate`, which
    refuses rates beyond what the integrator resolves) at the measured cost per step, and
    ~1.2 kB per trajectory."""
    from ..limits import check_memory  # deferred: CLI start-up (commands/__init__)

    check_memory(float(n) * BYTES_PER_TRAJECTORY, f"a batch of {n} trajectories", "--n")
    rate = max(invariants(sw).sigma1, float(Ma))
    lower = "--t-end" if n == 1 else "--t-end or --n"
    if loads is not None and loads.active:
        from ..loads import gravity_rate  # deferred: CLI start-up (commands/__init__)

        g_rate = gravity_rate(sw, loads)
        if g_rate > rate:
            rate, lower = g_rate, f"{lower} or the loads (--gamma, --com-offset, --eps-b)"
    steps = STEPS_PER_RATE * float(t_end) * rate
    seconds = steps * (SECONDS_PER_STEP + SECONDS_PER_STEP_AND_TRAJECTORY * float(n))
    if not seconds <= MAX_SECONDS:
        raise InputError(f"--t-end={t_end:g} needs about {steps:.2g} integration steps per "
                         f"trajectory (about {seconds / 60:.2g} min, more than "
                         f"{MAX_SECONDS / 60:.0f} min): lower {lower}")


def _simulate(args):
    from .. import dynamics as dy  # deferred: CLI start-up (commands/__init__)

    if args.langevin is not None:
        return run_simulate_langevin(args)
    sw = load(args)
    driving = resolve_driving(args, sw)
    q0 = parse_vector(args.q0, 4, "--q0")

    q0 = unit(q0, "--q0")  # overflow-safe: 1e300,1e300,0,0 is (1, 1, 0, 0)/sqrt 2
    loads = resolve_loads(args, sw)
    _check_work(sw, driving.Ma, args.t_end, 1, loads)
    opts = _options(args)
    if args.wall is not None:
        check_start(sw, args.wall, start_position(args, sw, driving), quat_to_rot(q0).T)
        return _simulate_lab_frame(args, sw, driving, opts, wall=wall_from_args(args, sw))
    wall_from_args(args, sw)   # --wall-repulsion without --wall: one line
    if args.flow is not None:
        return _simulate_lab_frame(args, sw, driving, opts)
    with Progress(1.0, "simulate", enabled=args.progress) as bar:
        sim = dy.simulate(sw, q0, Ma=driving.Ma, cos_psi=args.cos_psi, t_end=args.t_end,
                          progress=bar, loads=loads, **opts)
    sc = driving.scaling(sw)
    if not sim.success:
        raise SolverError(f"integration failed: {sim.message}")
    if args.plot:
        from ..plotting.dynamics import plot_trajectory  # deferred: CLI start-up

        defer(args, lambda: plot_trajectory(sim, args.plot))
    i = int(np.searchsorted(sim.t, sim.t_end - opts_window(sim, args)))
    mean_v = (sim.x[-1] - sim.x[i]) / max(sim.t[-1] - sim.t[i], 1e-300)
    if args.json:
        d = sim.as_dict()
        if sc is not None:
            from ..lab import si_simulation  # deferred: CLI start-up (commands/__init__)

            d.update(si_simulation(sim, sc))
        if loads_keys(args, sw):
            d.update(loads_keys(args, sw), mean_velocity=mean_v.tolist())
        print_json(d)
        return
    eqs = sim.equilibria
    print(f"swimmer {sw.name}: Ma = {eqs.Ma:g}, cos psi = {eqs.cos_psi:g}, "
          f"t_end = {sim.t_end:g} ({int(sim.stats['nsteps'].sum())} steps)")
    print(f"  q_final = [{', '.join(f'{v: .6f}' for v in sim.q_final)}]")
    print(f"  x_final = [{', '.join(f'{v: .6e}' for v in sim.x_final)}]")
    if sim.loads is not None:
        print(f"  mean lab velocity over the last {sim.t[-1] - sim.t[i]:g}: "
              f"[{', '.join(f'{v: .6e}' for v in mean_v)}]  (gravity and buoyancy on)")
    if sim.loads is not None and not sim.loads.vertical:
        print("  gravity is not along the rotation axis: no relative equilibrium exists")
    elif sim.converged_to is None:
        print(f"  unconverged (distance to the nearest stable equilibrium {sim.distance:.3g}; "
              f"{eqs.stable_count} stable)")
    else:
        e = eqs.stable[sim.converged_to]
        print(f"  converged to stable equilibrium #{sim.converged_to} (distance "
              f"{sim.distance:.2e}): v_ax = {e.v_ax:.4e}, pitch = {e.pitch:.4e}, "
              f"radius = {e.radius:.4e}")
    if sc is not None:
        from ..lab import si_simulation  # deferred: CLI start-up (commands/__init__)

        d = si_simulation(sim, sc)
        x = ", ".join(fq(v, "length") for v in d["x_final_m"])
        speed = f"; {fq(d['speed_m_per_s'], 'speed')}" if "speed_m_per_s" in d else ""
        print(f"  physical: {fq(d['field_T'], 'field')} at {fq(d['frequency_Hz'], 'frequency')},"
              f" t_end = {fq(d['t_end_s'], 'time')}, x_final = [{x}]{speed}")


def _simulate_lab_frame(args, sw, driving, opts, *, wall=None):
    """``simulate`` in a flow (or above a wall): the lab-frame model with a fixed axis."""
    run_simulate_in_flow(args, sw, driving, opts, loads=resolve_loads(args, sw), wall=wall)


def _basins(args):
    from .. import dynamics as dy  # deferred: CLI start-up (commands/__init__)

    sw = load(args)
    driving = resolve_driving(args, sw)
    loads = resolve_loads(args, sw)
    _check_work(sw, driving.Ma, args.t_end, args.n, loads)
    opts = _options(args)
    n_plot = min(args.n_plot, args.n) if args.plot else 0
    with Progress(1.0, "basins", enabled=args.progress) as bar:
        res = dy.basins(sw, Ma=driving.Ma, cos_psi=args.cos_psi, n=args.n, seed=args.seed,
                        t_end=args.t_end, n_plot=n_plot, progress=bar, loads=loads, **opts)
    if not res.success:
        raise SolverError(f"integration failed: {res.message}")
    if args.plot:
        from ..plotting.dynamics import phase_portrait  # deferred: CLI start-up

        defer(args, lambda: phase_portrait(res, args.plot))
    sc = driving.scaling(sw)
    if args.json:
        d = res.as_dict()
        if sc is not None:
            from ..lab import si_driving  # deferred: CLI start-up (commands/__init__)

            d.update(si_driving(res.equilibria.Ma, sc))
            d["stable_speeds_m_per_s"] = [float(sc.to_physical_velocity(e.v_ax))
                                          for e in res.equilibria.stable]
        print_json(d | loads_keys(args, sw))
        return
    eqs = res.equilibria
    print(f"swimmer {sw.name}: Ma = {eqs.Ma:g}, cos psi = {eqs.cos_psi:g}: {res.n} random "
          f"orientations (seed {res.seed}) to t = {res.t_end:g}; {eqs.count} equilibria, "
          f"{eqs.stable_count} stable")
    for k, e in enumerate(eqs.stable):
        print(f"  stable #{k}: fraction {res.fractions[k]:.4f}  "
              f"[{res.ci_low[k]:.4f}, {res.ci_high[k]:.4f}]  v_ax = {e.v_ax:.4e}  "
              f"q = [{', '.join(f'{v:.4f}' for v in e.quaternion)}]")
    lo, hi = res.unconverged_ci
    print(f"  unconverged: {res.unconverged:.4f}  [{lo:.4f}, {hi:.4f}]  "
          f"(criterion: within {res.tol:g} of one stable equilibrium at t_end and "
          f"t_end - {res.window:g})")

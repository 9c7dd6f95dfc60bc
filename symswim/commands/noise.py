"""``noise``: Langevin dynamics of a swimmer in the rotating field (thermal noise at the
Langevin number ``xi = |m| B / (k_B T)``), its mean axial velocity and the switching rates
between the stable branches; also the ``--langevin`` option of ``simulate``."""

from __future__ import annotations

import math

from ._common import (
    add_json,
    add_swimmer,
    defer,
    finite_float,
    load,
    nonneg_int,
    positive_int,
    print_json,
)

__all__ = ["register", "run_simulate_langevin", "MAX_STATES"]

#: Largest ``--n`` with ``--states`` (the JSON holds ``n x 4`` numbers).
MAX_STATES = 100_000


def register(sub):
    p = sub.add_parser("noise", help="thermal noise: mean axial velocity and switching rates "
                                     "between the stable branches (Langevin dynamics)")
    add_swimmer(p)
    p.add_argument("--Ma", type=finite_float, required=True, help="Mason number (>= 0)")
    p.add_argument("--cos-psi", type=finite_float, required=True, dest="cos_psi",
                   help="cosine of the cone angle psi, in [-1, 1]")
    p.add_argument("--langevin", type=finite_float, required=True, metavar="XI",
                   help="Langevin number xi = |m| B / (k_B T) (> 0)")
    p.add_argument("--n", type=positive_int, default=200, help="trajectories (default 200)")
    p.add_argument("--t-end", type=finite_float, default=2000.0, dest="t_end",
                   help="final time (units t_c, default 2000)")
    p.add_argument("--burn-in", type=finite_float, default=None, dest="burn_in",
                   help="statistics start here (default 0.1 t_end)")
    p.add_argument("--dt", type=finite_float, default=None,
                   help="time step (default: 0.02/(Ma + sigma1), at most 0.0025 xi/max eig M22)")
    p.add_argument("--seed", type=nonneg_int, default=0, help="random seed (default 0)")
    p.add_argument("--core-radius", type=finite_float, default=None, dest="core_radius",
                   help="radius of the core sets around the stable equilibria (sign-free "
                        "quaternion distance; default min(0.15, 0.4 x nearest equilibrium))")
    p.add_argument("--states", action="store_true",
                   help=f"also print the final quaternions q_final (n <= {MAX_STATES})")
    p.add_argument("--plot", metavar="FILE", help="noisy phase portrait (format from suffix)")
    p.add_argument("--progress", action="store_true", default=None,
                   help="show the progress bar even when stderr is not a terminal")
    add_json(p)
    p.set_defaults(run=_noise)


def _check_plot_path(path):
    """The noise figures are written as .png, .pdf or .svg only (the folder and the format were
    checked by :func:`symswim.cli.check_outputs` before the command ran)."""
    from pathlib import Path

    from ..errors import InputError

    if Path(path).suffix.lower() not in (".png", ".pdf", ".svg"):
        raise InputError(f"--plot must end in .png, .pdf or .svg, got {path!r}")


def _check(args):
    from ..errors import InputError
    from ..noise import MAX_TRAJECTORIES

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
    if not args.Ma >= 0:
        raise InputError(f"--Ma must be >= 0, got {args.Ma}")
    if not -1 <= args.cos_psi <= 1:
        raise InputError(f"--cos-psi must lie in [-1, 1], got {args.cos_psi}")


def _noise(args):
    from .. import noise as nz
    from ..progress import Progress

    _check(args)
    if args.plot:
        _check_plot_path(args.plot)
    sw = load(args)
    n_out = 0
    if args.plot:
        n_out = int(min(600, max(50, args.t_end)))
    with Progress(1.0, "noise", enabled=args.progress) as bar:
        res = nz.langevin(sw, Ma=args.Ma, cos_psi=args.cos_psi, xi=args.langevin, n=args.n,
                          t_end=args.t_end, dt=args.dt, seed=args.seed, burn_in=args.burn_in,
                          core_radius=args.core_radius, n_out=n_out, progress=bar)
    if not res.success:
        from ..errors import SolverError

        raise SolverError(f"Langevin integration failed: {res.message}")
    if args.plot:
        from ..plotting.noise import plot_noisy_portrait

        defer(args, lambda: plot_noisy_portrait(res, args.plot, n_plot=min(args.n, 40)))
    if args.json:
        print_json(res.as_dict(states=args.states))
        return
    lo, hi = res.mean_v_ax_ci
    print(f"swimmer {sw.name}: Ma = {res.Ma:g}, cos psi = {res.cos_psi:g}, xi = "
          f"{res.langevin:g}: {res.n} trajectories to t = {res.t_end:g} (dt = {res.dt:.3g}, "
          f"seed {res.seed}, statistics after t = {res.burn_in:g})")
    print(f"  mean axial velocity {res.mean_v_ax:.4e}  95% [{lo:.4e}, {hi:.4e}]")
    for b in res.branches:
        tag = " (fast)" if b.index == res.fast else ""
        print(f"  branch #{b.index}{tag}: v_ax deterministic {b.v_ax_deterministic:.4e}, "
              f"with noise {b.v_ax:.4e}; fraction {b.fraction:.3f}; escape rate {b.rate:.3e} "
              f"[{b.rate_ci[0]:.3e}, {b.rate_ci[1]:.3e}] ({b.count} escapes)")
    if not res.branches:
        print("  no stable equilibrium at these parameters: no switching statistics")
    if args.states:
        for q in res.q_final:
            print("  " + " ".join(f"{v: .6f}" for v in q))


def run_simulate_langevin(args):
    """``simulate --langevin=XI``: one noisy trajectory (same keys as ``simulate``;
    ``converged_to`` is the branch whose core set was visited last, ``None`` if none)."""
    import numpy as np

    from .. import noise as nz
    from ..progress import Progress
    from ._common import parse_vector

    args.n = 1
    _check(args)
    sw = load(args)
    q0 = np.array(parse_vector(args.q0, 4, "--q0"))
    if np.linalg.norm(q0) == 0:
        from ..errors import InputError

        raise InputError("--q0 must be non-zero")
    if args.plot:
        _check_plot_path(args.plot)
    with Progress(1.0, "simulate", enabled=args.progress) as bar:
        res = nz.langevin(sw, Ma=args.Ma, cos_psi=args.cos_psi, xi=args.langevin, n=1,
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
        from ..plotting.noise import plot_noisy_portrait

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

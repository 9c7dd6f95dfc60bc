"""``noise``: Langevin dynamics of a swimmer in the rotating field (thermal noise at the
Langevin number ``xi = |m| B / (k_B T)``), its mean axial velocity and the switching rates
between the stable branches; also the ``--langevin`` option of ``simulate``. With ``--wall``
, gravity (``--gamma``, ``--eps-b``, ...) or a flow that has no rotating frame (shear, channel,
pipe) it runs the lab-frame model of :mod:`symswim.brownian` (``model: "lab"``)."""

from __future__ import annotations

from ..errors import InputError, SolverError
from ..progress import Progress
from ._common import (
    Driving,
    add_json,
    add_swimmer,
    defer,
    finite_float,
    load,
    nonneg_int,
    positive_int,
    print_json,
)
from ._flow import add_flow_option
from ._gravity import add_loads
from ._langevin import (
    MAX_STATES,
    check_noise_args,
    check_plot_path,
    lab_model,
    run_noise_lab,
    run_simulate_langevin,
)
from ._wall import add_wall_option

__all__ = ["register", "run_simulate_langevin", "MAX_STATES"]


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
    p.add_argument("--axis", default=None, metavar="X,Y,Z",
                   help="the field's rotation axis in the lab, with --wall or a flow of the "
                        "lab-frame model (default 0,0,1; 1,0,0 lies along the floor)")
    add_flow_option(p, position=True)   # a flow without relative equilibria: the lab frame
    add_wall_option(p)                  # a floor: the lab-frame model (symswim.brownian)
    add_loads(p)                        # gravity: the lab-frame model too
    add_json(p)
    p.set_defaults(run=_noise)


def _flow_keys(args, shift, res) -> dict:
    """The keys of ``noise --flow``: the flow as given, the driving in the fluid's frame
    (:func:`symswim.fluid.channel.driving_in_flow`) and the mean lab velocity along ``z``
    (``axis_sign`` times the rotating-frame mean, plus a uniform flow's carriage)."""
    if shift is None:
        return {}
    return {"flow": args.flow, "Ma_shifted": shift.Ma, "cos_psi_shifted": shift.cos_psi,
            "axis_sign": shift.axis_sign, "carried": list(shift.carried),
            "mean_v_z_lab": shift.axis_sign * res.mean_v_ax + shift.carried[2]}


def _noise(args):
    from .. import noise as nz  # deferred: CLI start-up (commands/__init__)

    check_noise_args(args)
    sw = load(args)
    model, shift = lab_model(args, sw, Driving(args.Ma))
    if model == "lab":
        return run_noise_lab(args, sw, Driving(args.Ma), shift)
    if args.x0 is not None or args.axis is not None:
        raise InputError("--x0 and --axis go with --wall, gravity or a flow of the lab-frame "
                         "model (the rotating-frame model starts at the origin, its axis is z)")
    if args.plot:
        check_plot_path(args.plot)
    n_out = 0
    if args.plot:
        n_out = int(min(600, max(50, args.t_end)))
    Ma, cos_psi = (args.Ma, args.cos_psi) if shift is None else (shift.Ma, shift.cos_psi)
    with Progress(1.0, "noise", enabled=args.progress) as bar:
        res = nz.langevin(sw, Ma=Ma, cos_psi=cos_psi, xi=args.langevin, n=args.n,
                          t_end=args.t_end, dt=args.dt, seed=args.seed, burn_in=args.burn_in,
                          core_radius=args.core_radius, n_out=n_out, progress=bar)
    if not res.success:
        raise SolverError(f"Langevin integration failed: {res.message}")
    if args.plot:
        from ..plotting.noise import plot_noisy_portrait  # deferred: CLI start-up

        defer(args, lambda: plot_noisy_portrait(res, args.plot, n_plot=min(args.n, 40)))
    if args.json:
        print_json({**res.as_dict(states=args.states), **_flow_keys(args, shift, res)})
        return
    if shift is not None:
        k = _flow_keys(args, shift, res)
        print(f"in the flow {args.flow}: the fluid's frame sees Ma = {shift.Ma:g}, cos psi = "
              f"{shift.cos_psi:g} (the statistics below); mean velocity along lab z "
              f"{k['mean_v_z_lab']:.4e}")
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

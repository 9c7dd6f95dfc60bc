"""The ``--flow`` option shared by ``simulate``, ``equilibria`` and ``noise`` (issue 29 item 5),
and the lab-frame route of ``simulate`` in a flow or above a wall.

``simulate --flow=...`` (or with a wall object) integrates the full lab-frame model with a
fixed field axis (:class:`symswim.navigation.field.AxisPath.fixed`,
:func:`symswim.navigation.simulate_moving_axis`) instead of the rotating-frame model of
:mod:`symswim.dynamics`: a flow fixed in the lab has no rotating frame in which it is steady.
``--q0`` keeps its meaning (the orientation ``Q = R^T G`` of :mod:`symswim.dynamics`).
``equilibria --flow`` answers where equilibria exist (:func:`symswim.fluid.channel.
equilibria_in_flow`: a rotating chamber at the shifted Mason number, a uniform flow) and says
why not otherwise.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..errors import InputError, SolverError
from ._common import defer, parse_vector, print_json
from ._gravity import loads_keys, require_vertical, resolve_loads
from ._wall import WALL_JSON_KEYS, wall_keys

__all__ = ["EnvironmentRun", "FLOW_HELP", "add_flow_option", "flow_from_args", "lengths",
           "noise_driving", "start_position", "run_equilibria_in_flow", "run_simulate_in_flow",
           "simulate_in_environment"]

FLOW_HELP = ("a background flow (docs/flows.md): uniform:UX,UY,UZ, rotation:RATE (about the "
             "field's axis), shear:RATE (u = RATE y e_x; with --wall=Z the floor's shear u = RATE "
             "(z - Z) e_x), channel:MEAN,HALF_WIDTH, "
             "pipe:MEAN,RADIUS (along z, centred on the z axis); numbers in the paper's units, "
             "or unit strings (100um/s, 50um, 10/s) with the swimmer's [physical] table and "
             "--field; a strain needs the swimmer's [strain] table (symswim hydro ... --strain)")


def add_flow_option(parser, *, position: bool = False):
    """``--flow``, ``--flow-direction``, ``--flow-gradient`` (and, with ``position``, the
    start position ``--x0``) on ``parser``.

    Examples
    --------
    >>> import argparse
    >>> p = argparse.ArgumentParser()
    >>> add_flow_option(p, position=True)
    >>> a = p.parse_args(["--flow=pipe:1,20", "--x0=5,0,0"])
    >>> a.flow, a.x0, a.flow_direction
    ('pipe:1,20', '5,0,0', None)
    """
    g = parser.add_argument_group("background flow (docs/flows.md)")
    g.add_argument("--flow", default=None, metavar="KIND:VALUES", help=FLOW_HELP)
    g.add_argument("--flow-direction", default=None, dest="flow_direction", metavar="X,Y,Z",
                   help="the flow direction of shear:, channel:, pipe: (default x for shear, "
                        "z for channel and pipe)")
    g.add_argument("--flow-gradient", default=None, dest="flow_gradient", metavar="X,Y,Z",
                   help="the gradient direction of shear: (default y) and the wall normal of "
                        "channel: (default x)")
    if position:
        g.add_argument("--x0", default=None, metavar="X,Y,Z",
                       help="start position of the reference point (lab, units l or unit "
                            "strings; default the origin): its distance from a channel's "
                            "mid-plane or a pipe's centreline")


def flow_from_args(args, swimmer, driving):
    """The flow of ``--flow`` (``None`` without it), its unit strings converted with the
    swimmer's scaling at the field of ``driving`` (:class:`~symswim.commands._common.Driving`).
    With ``--wall=Z`` a shear is the floor's, ``u = RATE (z - Z) e_x``
    (:func:`symswim.fluid.flows.floor_shear`; the gradient along z unless given).

    Examples
    --------
    >>> import argparse
    >>> from symswim import load_swimmer
    >>> from symswim.commands._common import Driving
    >>> a = argparse.Namespace(flow="shear:0.1", flow_direction="0,0,1", flow_gradient=None)
    >>> float(flow_from_args(a, load_swimmer("A"), Driving(0.02)).E[1, 2])
    0.05
    """
    spec = getattr(args, "flow", None)
    if spec is None:
        return None
    from ..fluid.flows import parse_flow  # deferred: CLI start-up (commands/__init__)

    vec = {k: None if getattr(args, a, None) is None else
           parse_vector(getattr(args, a), 3, f"--{a.replace('_', '-')}")
           for k, a in (("direction", "flow_direction"), ("gradient", "flow_gradient"))}
    floor = getattr(args, "wall", None)
    shear_over_floor = floor is not None and str(spec).strip().startswith("shear")
    if shear_over_floor and vec["gradient"] is None:
        vec["gradient"] = (0.0, 0.0, 1.0)   # the floor's shear: u = RATE (z - Z) e_x
    flow = parse_flow(spec, scale=driving.scaling(swimmer), **vec)
    if shear_over_floor:
        flow = dataclasses.replace(flow, x0=np.array([0.0, 0.0, float(floor)]))
    return flow


def lengths(text: str, swimmer, driving, what: str) -> np.ndarray:
    """Comma-separated lengths in units ``l`` or unit strings (``20um``; with the swimmer's
    ``[physical]`` table and ``--field``), each sign kept.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.commands._common import Driving
    >>> lengths("0,-2.5,4", load_swimmer("A"), Driving(0.02), "--x0").tolist()
    [0.0, -2.5, 4.0]
    """
    parts = [p.strip() for p in str(text).split(",")]
    if not parts or not all(parts):
        raise InputError(f"{what}: give comma-separated numbers, got {text!r}")
    if not any(any(c.isalpha() for c in p if c not in "eE") for p in parts):
        return np.array(parse_vector(text, len(parts), what))
    sc = driving.scaling(swimmer)
    if sc is None:
        raise InputError(f"{what} with units needs the swimmer's [physical] table and --field")
    from ..units import parse_quantity  # deferred: pint only for unit strings

    return np.array([(-1.0 if p.startswith("-") else 1.0)
                     * parse_quantity(p.lstrip("-"), "length", allow_zero=True) / sc.length
                     for p in parts])


def start_position(args, swimmer, driving) -> np.ndarray:
    """The start position of ``--x0`` (lengths in ``l`` or unit strings; the origin without
    it).

    Examples
    --------
    >>> import argparse
    >>> from symswim import load_swimmer
    >>> from symswim.commands._common import Driving
    >>> start_position(argparse.Namespace(x0="0,0,2"), load_swimmer("A"), Driving(0.02)).tolist()
    [0.0, 0.0, 2.0]
    """
    text = getattr(args, "x0", None)
    if text is None:
        return np.zeros(3)
    x = lengths(text, swimmer, driving, "--x0")
    if x.shape != (3,):
        raise InputError(f"--x0 must be X,Y,Z, got {text!r}")
    return x


@dataclasses.dataclass(frozen=True, eq=False)
class EnvironmentRun:
    """A ``simulate`` run of the lab-frame model in a flow or above a wall.

    Attributes
    ----------
    success : bool
    message : str
    run : symswim.navigation.MovingAxisRun
    Ma, cos_psi : float
    mean_velocity : ndarray (3,)
        Lab velocity over whole field periods of the second half (or its last 10 %).
    flow, wall : object or None

    Examples
    --------
    See :func:`simulate_in_environment`.
    """

    success: bool
    message: str
    run: Any
    Ma: float
    cos_psi: float
    mean_velocity: np.ndarray
    flow: Any = None
    wall: Any = None

    def as_dict(self) -> dict[str, Any]:
        """The keys of ``simulate --json`` (no equilibrium keys: a flow fixed in the lab has
        none in general), ``model``, ``mean_velocity``, the flow's keys and, with a wall, the
        keys of :func:`symswim.commands._wall.wall_keys` (``wall``, ``height_min``,
        ``height_final`` above the floor, ``gap_min``, ``drift_velocity`` along the floor
        across the axis over the last field turn)."""
        r = self.run
        q = r.field_orientations()
        d = {"Ma": self.Ma, "cos_psi": self.cos_psi, "t_end": float(r.t[-1]),
             "q_final": q[-1].tolist(), "x_final": r.x[-1].tolist(), "converged_to": None,
             "distance": None, "success": self.success, "message": self.message,
             "nfev": r.nfev, "model": "lab-frame", "t": r.t.tolist(),
             "mean_velocity": self.mean_velocity.tolist()}
        if self.flow is not None:
            d.update(self.flow.as_dict())
        if self.wall is not None:   # the floor's keys, defined once (commands/_wall.py)
            period = 2 * math.pi / self.Ma if self.Ma > 0 else math.inf
            w = wall_keys(r, self.wall, np.array([0.0, 0.0, 1.0]), period)
            d.update({k: w[k] for k in WALL_JSON_KEYS})
        return d


def simulate_in_environment(swimmer, *, Ma: float, cos_psi: float, q0, t_end: float,
                            x0=None, flow=None, wall=None, loads=None, rtol: float = 1e-8,
                            atol: float = 1e-10, n_out: int = 201) -> EnvironmentRun:
    """``simulate``'s lab-frame route: a fixed field axis (lab z), the start orientation
    ``q0`` in the convention of :mod:`symswim.dynamics` (``Q = R^T G``), a flow and a wall
    (:mod:`symswim.environment`; the wall is duck-typed, ``check_pose`` on the start).

    Returns
    -------
    EnvironmentRun

    Examples
    --------
    A uniform flow carries the swimmer:

    >>> from symswim import load_swimmer
    >>> from symswim.fluid.flows import parse_flow
    >>> sw = load_swimmer("A")
    >>> kw = dict(Ma=0.015, cos_psi=0.01, q0=[0, 0, 0, 1], t_end=100.0, n_out=3)
    >>> a = simulate_in_environment(sw, flow=parse_flow("uniform:0,0,0.01"), **kw)
    >>> b = simulate_in_environment(sw, **kw)
    >>> round(float(a.run.x[-1, 2] - b.run.x[-1, 2]), 6), a.as_dict()["model"]
    (1.0, 'lab-frame')
    """
    from ..environment import Environment  # deferred: CLI start-up (commands/__init__)
    from ..navigation.field import AxisPath, MovingAxisField  # deferred: CLI start-up
    from ..navigation.model import lab_orientation, simulate_moving_axis  # deferred: CLI

    field = MovingAxisField(AxisPath.fixed(), Ma=float(Ma), cos_psi=float(cos_psi))
    x0 = np.zeros(3) if x0 is None else np.asarray(x0, float)
    env = Environment(swimmer, loads=loads, flow=flow, wall=wall)
    if hasattr(env.flow, "check_position"):
        env.flow.check_position(x0)
    run = simulate_moving_axis(swimmer, field, t_end=t_end, n_out=n_out, x0=x0,
                               q0=lab_orientation(q0, field), loads=loads, flow=env.flow,
                               wall=wall, rtol=rtol, atol=atol)
    T = 2 * math.pi / Ma if Ma > 0 else math.inf
    window = T * math.floor(0.5 * t_end / T) if 0.5 * t_end >= 2 * T else 0.1 * t_end
    i = int(np.searchsorted(run.t, run.t[-1] - window - 1e-9))
    mean = (run.x[-1] - run.x[i]) / max(float(run.t[-1] - run.t[i]), 1e-300)
    return EnvironmentRun(run.success, run.message, run, float(Ma), float(cos_psi), mean,
                          env.flow, wall)


def run_simulate_in_flow(args, swimmer, driving, opts, *, loads=None, wall=None) -> None:
    """``simulate --flow`` (or with a wall): run :func:`simulate_in_environment` and print;
    ``--plot`` draws the lab-frame run (:func:`symswim.plotting.environment.
    plot_environment_run`)."""
    flow = flow_from_args(args, swimmer, driving)
    q0 = parse_vector(args.q0, 4, "--q0")
    out = simulate_in_environment(swimmer, Ma=driving.Ma, cos_psi=args.cos_psi, q0=q0,
                                  t_end=args.t_end, x0=start_position(args, swimmer, driving),
                                  flow=flow, wall=wall, loads=loads, rtol=opts["rtol"],
                                  atol=opts["atol"])
    if not out.success:
        raise SolverError(f"integration failed: {out.message}")
    if getattr(args, "plot", None):
        from ..plotting.environment import plot_environment_run  # deferred: CLI start-up

        defer(args, lambda: plot_environment_run(out, args.plot))
    d = {"swimmer": swimmer.name, **out.as_dict()}
    sc = driving.scaling(swimmer)
    if sc is not None:
        d.update(_si_run(out, sc))
    if args.json:
        print_json(d)
        return
    print(f"swimmer {swimmer.name}: Ma = {out.Ma:g}, cos psi = {out.cos_psi:g}, t_end = "
          f"{d['t_end']:g} in the flow {getattr(flow, 'spec', None)} (lab-frame model, "
          f"{out.run.nfev} evaluations)")
    print(f"  q_final = [{', '.join(f'{v: .6f}' for v in d['q_final'])}]")
    print(f"  x_final = [{', '.join(f'{v: .6e}' for v in d['x_final'])}]")
    print(f"  mean lab velocity = [{', '.join(f'{v: .6e}' for v in d['mean_velocity'])}]")
    if sc is not None:
        from ..units import format_quantity as fq  # deferred: CLI start-up

        speeds = ", ".join(fq(v, "speed") for v in d["mean_velocity_m_per_s"])
        print(f"  physical: mean lab velocity [{speeds}] at {fq(d['field_T'], 'field')}, "
              f"{fq(d['frequency_Hz'], 'frequency')}")
    if "linearisation_error" in d:
        print(f"  linearised about the swimmer: relative error ~ (b/h)^2 = "
              f"{d['linearisation_error']:.2g} (b = {d['swimmer_size']:.3g} l)")


def noise_driving(args, swimmer, driving):
    """``noise --flow``: the driving of the rotating-frame Langevin model in a flow that keeps a
    rotating frame (:func:`symswim.fluid.channel.driving_in_flow`: a chamber, at the shifted
    ``Ma`` and ``cos psi`` about ``axis_sign e_z``; a uniform flow, which adds ``carried t`` to
    the positions); ``None`` without ``--flow``; any other flow a one-line error."""
    flow = flow_from_args(args, swimmer, driving)
    if flow is None:
        return None
    from ..fluid.channel import driving_in_flow  # deferred: CLI start-up (commands/__init__)

    return driving_in_flow(flow, Ma=driving.Ma, cos_psi=args.cos_psi)


def _si_run(out, sc) -> dict:
    """The SI keys of a lab-frame run: the driving's, ``t_end_s``, ``x_final_m``,
    ``mean_velocity_m_per_s``."""
    from ..lab import si_driving  # deferred: CLI start-up (commands/__init__)

    return {**si_driving(out.Ma, sc), "t_end_s": float(out.run.t[-1]) * sc.time,
            "x_final_m": (out.run.x[-1] * sc.length).tolist(),
            "mean_velocity_m_per_s": (out.mean_velocity * sc.velocity).tolist()}


def run_equilibria_in_flow(args, swimmer, driving) -> bool:
    """``equilibria --flow``: print the relative equilibria where the flow keeps them (the
    rotating chamber at the shifted Mason number, a uniform flow); an
    :class:`~symswim.errors.InputError` says why there are none otherwise. Returns ``False``
    (printing nothing) without ``--flow``, so that ``commands/core.py`` calls it first."""
    flow = flow_from_args(args, swimmer, driving)
    if flow is None:
        return False
    from ..fluid.channel import equilibria_in_flow  # deferred: CLI start-up (commands/__init__)

    loads = resolve_loads(args, swimmer, field=driving.field)
    require_vertical(loads, "equilibria --flow")
    res = equilibria_in_flow(swimmer, flow, Ma=driving.Ma, cos_psi=args.cos_psi, loads=loads)
    if args.json:
        print_json({"swimmer": swimmer.name, **res.as_dict(), **loads_keys(args, swimmer)})
        return True
    s, eqs = res.shift, res.equilibria
    print(f"swimmer {swimmer.name} in the flow {flow.spec}: Ma = {driving.Ma:g}, cos psi = "
          f"{args.cos_psi:g}; in the fluid's frame Ma = {s.Ma:g}, cos psi = {s.cos_psi:g}"
          f"{' about -z' if s.axis_sign < 0 else ''}: {eqs.count} equilibria, "
          f"{eqs.stable_count} stable")
    for k, e in enumerate(eqs):
        where = (f"theta {e.theta:9.5f} phi {e.phi:8.5f}" if loads is None or not loads.active
                 else "e3 (body) [" + ", ".join(f"{c:8.5f}" for c in e.e3) + "]")
        print(f"  {k:>2} {where} stable {str(e.stable):>5} "
              f"v_ax {s.axis_sign * e.v_ax:12.4e} (lab z)")
    if np.any(res.carried):
        print(f"  carried by the flow at {res.carried.tolist()} (lab)")
    return True

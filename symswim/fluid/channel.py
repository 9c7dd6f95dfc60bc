"""Magnetic swimmers in a background flow: the rotating chamber, the averaged response to a flow,
and the upstream limit in a channel or a pipe (issue 29, items 2 and 3; ``docs/flows.md``).

The field turns at ``Ma`` about the fixed lab axis ``e_z`` (:class:`~symswim.navigation.field.
AxisPath.fixed`); the flow is one of :mod:`symswim.fluid.flows`, acting through
:class:`symswim.environment.Environment` (:func:`symswim.navigation.simulate_moving_axis`).

*Rotating chamber.* A fluid turning rigidly at ``RATE`` about the field's axis adds ``Omega =
RATE e_z`` and no strain. In the frame turning with the fluid the fluid is at rest and the field
turns at ``Ma - RATE``, so the relative equilibria survive at the shifted Mason number (and, for
``RATE > Ma``, at ``|Ma - RATE|`` with ``cos psi -> -cos psi`` about ``-e_z``):
:func:`rotating_chamber`.

*Other flows* (shear, Poiseuille) are fixed in the lab while the field turns: in the field's
frame the problem is periodic in time with the field's period, so relative equilibria give way
to periodic responses; :func:`flow_response` follows one and averages it over whole field
periods (velocity, velocity relative to the local flow, radial drift, and whether the body
still turns with the field).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from ..environment import Environment
from ..equilibria import solve
from ..errors import InputError
from ..linalg import quat_to_rot
from ..loads import Loads, solve_loaded
from ..navigation.field import AxisPath, MovingAxisField
from ..navigation.model import MovingAxisRun, lab_orientation, simulate_moving_axis
from .flows import LinearFlow, Poiseuille

__all__ = ["ChamberShift", "FlowEquilibria", "FlowResponse", "UpstreamLimit", "free_start",
           "driving_in_flow", "equilibria_in_flow", "flow_response", "rotating_chamber",
           "upstream_limit"]


@dataclasses.dataclass(frozen=True)
class ChamberShift:
    """The driving the swimmer sees in the fluid's frame of a rotating chamber.

    Attributes
    ----------
    success : bool
    message : str
    Ma, cos_psi : float
        The shifted Mason number ``|Ma - RATE|`` and cone angle (``-cos psi`` when the field
        turns backwards in the fluid's frame).
    axis_sign : int
        ``+1``: the equilibria's axis is ``e_z``; ``-1``: ``-e_z`` (their ``v_ax`` is along
        ``axis_sign e_z`` in the lab).
    rate : float
        The chamber's rotation rate.
    carried : tuple of 3 floats
        A uniform flow's velocity, which carries the swimmer (lab frame; zero in a chamber).

    Examples
    --------
    >>> s = rotating_chamber(0.02, 0.1, 0.005)
    >>> round(s.Ma, 12), s.cos_psi, s.axis_sign, s.carried
    (0.015, 0.1, 1, (0.0, 0.0, 0.0))
    """

    success: bool
    message: str
    Ma: float
    cos_psi: float
    axis_sign: int
    rate: float
    carried: tuple = (0.0, 0.0, 0.0)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (keys ``Ma_shifted``, ``cos_psi_shifted``, ``axis_sign``, ``rate``)."""
        return {"success": self.success, "message": self.message, "Ma_shifted": self.Ma,
                "cos_psi_shifted": self.cos_psi, "axis_sign": self.axis_sign,
                "rotation_rate": self.rate, "carried": list(self.carried)}


def rotating_chamber(Ma: float, cos_psi: float, rate: float) -> ChamberShift:
    """The shifted driving of a field turning at ``Ma`` in a fluid turning at ``rate`` about
    the same axis (module docstring).

    Parameters
    ----------
    Ma, cos_psi : float
        The field's driving in the lab.
    rate : float
        The fluid's angular velocity about the field's axis (positive: the field's sense).

    Returns
    -------
    ChamberShift

    Examples
    --------
    The fluid outrunning the field: the field turns backwards in the fluid's frame.

    >>> s = rotating_chamber(0.01, 0.2, 0.03)
    >>> round(s.Ma, 12), s.cos_psi, s.axis_sign
    (0.02, -0.2, -1)
    """
    values = [float(v) for v in (Ma, cos_psi, rate)]
    if not all(math.isfinite(v) for v in values) or values[0] < 0 or abs(values[1]) > 1:
        raise InputError(f"the chamber needs Ma >= 0, |cos psi| <= 1 and a finite rate, got "
                         f"{Ma!r}, {cos_psi!r}, {rate!r}")
    shifted = values[0] - values[2]
    sign = 1 if shifted >= 0 else -1
    return ChamberShift(True, "", abs(shifted), sign * values[1] + 0.0, sign, values[2])


@dataclasses.dataclass(frozen=True, eq=False)
class FlowEquilibria:
    """The relative equilibria in a flow that keeps them (a rotating chamber, a uniform flow).

    Attributes
    ----------
    success : bool
    message : str
    shift : ChamberShift
        The driving the equilibria are computed at (unshifted in a uniform flow).
    equilibria : EquilibriumSet or LoadedSet
        :func:`symswim.solve` (with loads :func:`symswim.loads.solve_loaded`) at
        ``(shift.Ma, shift.cos_psi)``.
    carried : ndarray (3,)
        The uniform flow's velocity, added to every equilibrium's lab velocity (zero in a
        chamber).
    flow : object
        The flow.

    Examples
    --------
    See :func:`equilibria_in_flow`.
    """

    success: bool
    message: str
    shift: ChamberShift
    equilibria: Any
    carried: np.ndarray
    flow: Any

    def as_dict(self) -> dict[str, Any]:
        """The equilibria's JSON form with the shift, the flow and ``carried``."""
        return {**self.equilibria.as_dict(), **self.shift.as_dict(), **self.flow.as_dict(),
                "success": self.success,
                "message": self.message}


def equilibria_in_flow(swimmer, flow, *, Ma: float, cos_psi: float,
                       loads: Loads | None = None) -> FlowEquilibria:
    """The relative equilibria of ``swimmer`` in ``flow``, where they exist.

    A rigid rotation about the field's axis (``rotation:RATE``) keeps them at the shifted Mason
    number (:func:`rotating_chamber`); a uniform flow keeps them unchanged and carries them.
    Any other flow (a strain, a rotation across the field's axis) turns with the lab, not with
    the field: no relative equilibrium; a clear error points to ``simulate --flow``.

    With ``loads`` (gravity along the field's axis: :func:`symswim.loads.solve_loaded`) the same
    holds, because a rotation about the axis leaves vertical gravity unchanged; where the fluid
    outruns the field (``axis_sign = -1``) the fluid's frame is turned over (``e_z -> -e_z``),
    so gravity is reversed in it.

    Parameters
    ----------
    swimmer : Swimmer or Chart
    flow : LinearFlow
    Ma, cos_psi : float
    loads : Loads, optional
        Gravity and buoyancy (vertical: tilted gravity has no relative equilibria).

    Returns
    -------
    FlowEquilibria

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.fluid.flows import parse_flow
    >>> sw = load_swimmer("A")
    >>> r = equilibria_in_flow(sw, parse_flow("rotation:0.005"), Ma=0.02, cos_psi=0.01)
    >>> r.shift.Ma == 0.015, r.equilibria.count == solve(sw, Ma=0.015, cos_psi=0.01).count
    (True, True)
    """
    shift = driving_in_flow(flow, Ma=Ma, cos_psi=cos_psi)
    if loads is None or not loads.active:
        eqs = solve(swimmer, Ma=shift.Ma, cos_psi=shift.cos_psi)
    else:
        if not loads.vertical:
            raise InputError("gravity is not along the field's axis (lab z): no relative "
                             "equilibria; use simulate --flow")
        if shift.axis_sign < 0:
            loads = dataclasses.replace(loads, gravity=(0.0, 0.0, -loads.gravity[2]))
        eqs = solve_loaded(swimmer, Ma=shift.Ma, cos_psi=shift.cos_psi, loads=loads)
    return FlowEquilibria(True, "", shift, eqs, np.array(shift.carried), flow)


def driving_in_flow(flow, *, Ma: float, cos_psi: float) -> ChamberShift:
    """The driving of the rotating-frame model in a flow that has a frame in which it is steady
    with the field: a rigid rotation about the field's axis (:func:`rotating_chamber`) or a
    uniform flow (unshifted, ``carried`` at ``U``). Any other flow: an
    :class:`~symswim.errors.InputError` (no relative equilibria; use ``simulate --flow``).

    Parameters
    ----------
    flow : LinearFlow
    Ma, cos_psi : float

    Returns
    -------
    ChamberShift

    Examples
    --------
    >>> from symswim.fluid.flows import parse_flow
    >>> driving_in_flow(parse_flow("uniform:0,0,1"), Ma=0.02, cos_psi=0.0).carried
    (0.0, 0.0, 1.0)
    """
    if not isinstance(flow, LinearFlow) or flow.has_strain:
        raise InputError(f"no relative equilibria in the flow {flow.spec!r}: it is fixed in "
                         "the lab while the field turns (only a rigid rotation about the "
                         "field's axis or a uniform flow keeps them); use simulate --flow")
    Om = np.asarray(flow.Omega, float)
    if abs(Om[0]) + abs(Om[1]) > 0:
        raise InputError(f"no relative equilibria in the flow {flow.spec!r}: its rotation is "
                         "not about the field's axis (lab z); use simulate --flow")
    U = np.asarray(flow.U, float)
    if float(Om[2]) != 0 and np.any(U != 0):
        raise InputError("a rotating chamber with a uniform flow has no relative equilibria")
    shift = rotating_chamber(Ma, cos_psi, float(Om[2]))
    return dataclasses.replace(shift, carried=tuple(float(u) for u in U))


@dataclasses.dataclass(frozen=True, eq=False)
class FlowResponse:
    """A swimmer's averaged response to a flow under a field turning about ``e_z``.

    Attributes
    ----------
    success : bool
        The integration reached its end.
    message : str
    mean_velocity : ndarray (3,)
        Lab velocity averaged over whole field periods of the second half of the run.
    relative_velocity : ndarray (3,)
        The same relative to the flow at the body's reference point (its own swimming and the
        strain response).
    synchronous : bool
        The magnetisation turned with the field over the window (fewer than half a turn lost).
    slipped_turns : float
        Field turns minus the magnetisation's turns about ``e_z`` over the window.
    distance_start, distance_end : float
        Distance from a Poiseuille flow's centre at the start and the end (NaN otherwise).
    window : float
        The averaging window.
    run : MovingAxisRun

    Examples
    --------
    See :func:`flow_response`.
    """

    success: bool
    message: str
    mean_velocity: np.ndarray
    relative_velocity: np.ndarray
    synchronous: bool
    slipped_turns: float
    distance_start: float
    distance_end: float
    window: float
    run: MovingAxisRun

    @property
    def radial_velocity(self) -> float:
        """``(distance_end - distance_start) / t_end``: towards (< 0) or away from (> 0) the
        centre of a channel or pipe, over the whole run."""
        return (self.distance_end - self.distance_start) / float(self.run.t[-1])

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (without the trajectory)."""
        return {"success": self.success, "message": self.message,
                "mean_velocity": self.mean_velocity.tolist(),
                "relative_velocity": self.relative_velocity.tolist(),
                "synchronous": self.synchronous, "slipped_turns": self.slipped_turns,
                "distance_start": self.distance_start, "distance_end": self.distance_end,
                "radial_velocity": self.radial_velocity, "window": self.window}


def free_start(swimmer, field: MovingAxisField) -> np.ndarray:
    """The body-to-lab quaternion of the fastest stable relative equilibrium at the field's
    driving (the identity when there is none).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.1, cos_psi=0.0)
    >>> free_start(load_swimmer("A"), f).tolist()
    [0.0, 0.0, 0.0, 1.0]
    """
    eqs = solve(swimmer, Ma=field.Ma, cos_psi=field.cos_psi)
    if not eqs.stable:
        return np.array([0.0, 0.0, 0.0, 1.0])
    best = max(eqs.stable, key=lambda e: abs(e.v_ax))
    return lab_orientation(best.quaternion, field)


def flow_response(swimmer, flow, *, Ma: float, cos_psi: float, x0=(0.0, 0.0, 0.0), q0=None,
                  periods: int = 16, rtol: float = 1e-8, atol: float = 1e-10) -> FlowResponse:
    """Follow ``swimmer`` in ``flow`` under a field turning at ``Ma`` about ``e_z`` for
    ``periods`` field periods and average over the whole periods of the second half.

    Parameters
    ----------
    swimmer : Swimmer
    flow : a flow of :mod:`symswim.fluid.flows` (bound here) or ``None``
    Ma, cos_psi : float
        ``Ma > 0``.
    x0 : array_like (3,)
        Start position.
    q0 : array_like (4,), optional
        Start body-to-lab quaternion (default :func:`free_start`).
    periods : int
        Field periods to follow (at least 2).
    rtol, atol : float

    Returns
    -------
    FlowResponse

    Examples
    --------
    Without flow the mean velocity is the equilibrium's ``v_ax e_z``:

    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> r = flow_response(sw, None, Ma=0.02, cos_psi=0.0, periods=4)
    >>> v = max(solve(sw, Ma=0.02, cos_psi=0.0).stable, key=lambda e: abs(e.v_ax)).v_ax
    >>> r.synchronous, bool(abs(r.mean_velocity[2] / v - 1) < 1e-4)
    (True, True)
    """
    if not (isinstance(periods, (int, np.integer)) and periods >= 2):
        raise InputError(f"periods must be an integer >= 2, got {periods!r}")
    if not (math.isfinite(float(Ma)) and Ma > 0):
        raise InputError(f"a flow response needs a turning field, Ma > 0, got {Ma!r}")
    field = MovingAxisField(AxisPath.fixed(), Ma=float(Ma), cos_psi=float(cos_psi))
    env = Environment(swimmer, flow=flow)
    x0 = np.asarray(x0, float)
    if hasattr(env.flow, "check_position"):
        env.flow.check_position(x0)
    T = 2 * math.pi / float(Ma)
    n_half = periods // 2
    t_end = periods * T
    ts = np.linspace(0.0, t_end, 40 * periods + 1)
    run = simulate_moving_axis(swimmer, field, t_end=t_end, t_eval=ts, x0=x0,
                               q0=free_start(swimmer, field) if q0 is None else q0,
                               flow=flow, rtol=rtol, atol=atol)
    return _average(run, env, swimmer, t_end - n_half * T)


def _average(run, env, swimmer, t_from) -> FlowResponse:
    """Average a run over ``[t_from, t_end]``."""
    nan3 = np.full(3, math.nan)
    dist = getattr(getattr(env.flow, "flow", None), "distance", None)
    d0 = dist(run.x[0]) if dist is not None else math.nan
    if not run.success:
        return FlowResponse(False, run.message, nan3, nan3, False, math.nan, d0, math.nan,
                            math.nan, run)
    i = int(np.searchsorted(run.t, t_from - 1e-9))
    t, x = run.t[i:], run.x[i:]
    span = t[-1] - t[0]
    mean = (x[-1] - x[0]) / span
    if env.flow is None:
        u = np.zeros(3)
    else:
        u = np.trapezoid([env.flow.lab_velocity(p) for p in x], t, axis=0) / span
    m = np.asarray(swimmer.magnetisation, float)
    m_lab = np.array([quat_to_rot(p) @ m for p in run.q[i:]])
    turns = np.unwrap(np.arctan2(m_lab[:, 1], m_lab[:, 0]))
    slipped = run.field.Ma * span / (2 * math.pi) - (turns[-1] - turns[0]) / (2 * math.pi)
    return FlowResponse(True, run.message, mean, mean - u, bool(abs(slipped) < 0.5),
                        float(slipped), d0, dist(x[-1]) if dist is not None else math.nan,
                        float(span), run)


@dataclasses.dataclass(frozen=True, eq=False)
class UpstreamLimit:
    """How much flow a swimmer can swim against, across a channel or a pipe.

    Attributes
    ----------
    success : bool
        Every position converged and the swimmer turned with the field at its limit.
    message : str
    radius_positions : ndarray (n,)
        Distances of the reference point from the centreline (mid-plane).
    mean_flow_max : ndarray (n,)
        The largest mean flow against which the swimmer still makes headway there.
    headway : ndarray (n,)
        The upstream speed (lab, against the flow; negative: carried downstream) at the mean
        flow of ``flow`` (its ``MEAN``).
    stepout_flow : ndarray (n,)
        The smallest mean flow at which the field no longer holds the orientation there (the
        flow-induced step-out; ``inf`` where there is no vorticity or none up to the search's
        cap; see :func:`upstream_limit`).
    radial_velocity : ndarray (n,)
        The drift across the streamlines at ``mean_flow_max`` (negative: towards the centre).
    swimming_speed : float
        The swimmer's speed without flow (``|v_ax|`` of the start equilibrium).
    Ma, cos_psi : float
    flow : Poiseuille
        The flow, turned against the swimming direction.

    Examples
    --------
    See :func:`upstream_limit`.
    """

    success: bool
    message: str
    radius_positions: np.ndarray
    mean_flow_max: np.ndarray
    headway: np.ndarray
    stepout_flow: np.ndarray
    radial_velocity: np.ndarray
    swimming_speed: float
    Ma: float
    cos_psi: float
    flow: Poiseuille

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (``inf`` step-out flows as ``None``)."""
        def listed(a):
            return [None if not math.isfinite(v) else float(v) for v in a]

        return {"success": self.success, "message": self.message,
                "radius_positions": listed(self.radius_positions),
                "mean_flow_max": listed(self.mean_flow_max), "headway": listed(self.headway),
                "stepout_flow": listed(self.stepout_flow),
                "radial_velocity": listed(self.radial_velocity),
                "swimming_speed": self.swimming_speed, "Ma": self.Ma, "cos_psi": self.cos_psi,
                **self.flow.as_dict()}


def _against(flow: Poiseuille, sign: float, mean: float) -> Poiseuille:
    """``flow`` with mean ``mean``, flowing along ``-sign e_z`` (against a swimmer going along
    ``sign e_z``)."""
    return dataclasses.replace(flow, mean=mean, direction=np.array([0.0, 0.0, -sign]))


def _linearised(flow: Poiseuille, x: np.ndarray) -> LinearFlow:
    """The flow's linearisation about ``x``, frozen: the same rotation and strain everywhere."""
    U, Om, E = flow.local(x)
    return LinearFlow(U=U, Omega=Om, E=E, spec=flow.spec, x0=np.asarray(x, float))


def upstream_limit(swimmer, flow: Poiseuille, *, Ma: float, cos_psi: float,
                   positions=None, periods: int = 8, stepout: bool = True,
                   tol: float = 1e-3) -> UpstreamLimit:
    """The upstream limit of a swimmer across a channel or a pipe (issue 29, item 3).

    At each distance ``r`` from the centre the swimmer starts at its fastest stable relative
    equilibrium (:func:`free_start`) with the flow turned against its swimming direction. The
    mean flow ``MEAN*`` at which its averaged lab velocity along the pipe vanishes solves
    ``MEAN* = v_up(MEAN*) / k(r)``, with ``k(r) = u(r) / MEAN`` the profile (``2 (1 - r^2/a^2)``
    in a pipe, ``3/2 (1 - r^2/h^2)`` in a channel) and ``v_up`` the swimmer's averaged
    velocity against the flow relative to the local flow (its swimming, changed by the flow's
    rotation and strain): a fixed-point iteration from the free speed, to ``tol`` relative.

    The step-out flow is the smallest mean flow at which the magnetisation no longer turns with
    the field (:attr:`FlowResponse.synchronous`), with the flow frozen at its linearisation
    about the start (so that the body stays at ``r``): a bracket by doubling or halving from
    the flow whose vorticity at ``r`` is ``Ma / 4`` (up to ``10 Ma``: ``inf`` beyond), then 6
    bisections in log (to 1.1 %).

    Parameters
    ----------
    swimmer : Swimmer
        With strain couplings (``[strain]``) when the flow strains.
    flow : Poiseuille
        Its ``MEAN`` gives :attr:`UpstreamLimit.headway`; its direction is replaced.
    Ma, cos_psi : float
    positions : array_like, optional
        Distances from the centre (default 0 to 95 % of ``a - b``, six of them; ``b`` the
        swimmer's half-size).
    periods : int
        Field periods per simulation.
    stepout : bool
        Also search the step-out flow.
    tol : float

    Returns
    -------
    UpstreamLimit

    Examples
    --------
    On the centreline of a pipe the flow is twice its mean: a swimmer without strain response
    swims against a mean flow of half its speed.

    >>> from symswim import load_swimmer
    >>> from symswim.fluid.flows import pipe_flow, strain_from_table, with_strain
    >>> zero = strain_from_table({"translation": [0.0] * 27, "rotation": [0.0] * 27})
    >>> sw = with_strain(load_swimmer("A"), zero)
    >>> lim = upstream_limit(sw, pipe_flow(0.0, 13.7), Ma=0.0261, cos_psi=0.0, positions=[0.0],
    ...                      periods=2, stepout=False)
    >>> lim.success, round(float(lim.mean_flow_max[0] / lim.swimming_speed), 4)
    (True, 0.5)
    """
    if not (math.isfinite(float(tol)) and 0 < tol < 1):
        raise InputError(f"tol must be in (0, 1), got {tol!r}")
    bound = flow.bind(swimmer)
    field = MovingAxisField(AxisPath.fixed(), Ma=float(Ma), cos_psi=float(cos_psi))
    q0 = free_start(swimmer, field)
    free = flow_response(swimmer, None, Ma=Ma, cos_psi=cos_psi, q0=q0, periods=periods)
    v0 = float(free.mean_velocity[2])
    sign = 1.0 if v0 >= 0 else -1.0
    edge = flow.width - bound.size
    r = np.asarray(edge * np.array([0.0, 0.2, 0.4, 0.6, 0.8, 0.95]) if positions is None
                   else positions, float).reshape(-1)
    if np.any(~np.isfinite(r)) or np.any(r < 0) or np.any(r >= edge):
        raise InputError(f"the positions must lie in [0, {edge:.4g}) (the {flow.kind}'s width "
                         "less the swimmer's half-size)")
    rows = [_position_limit(swimmer, flow, sign, ri, q0, abs(v0), Ma, cos_psi, periods, tol,
                            stepout) for ri in r]
    cols = {k: np.array([row[k] for row in rows]) for k in rows[0]}
    ok = bool(np.all(cols["synchronous"]) and np.all(cols["converged"]))
    msg = "" if ok else ("the swimmer stepped out or the limit did not converge at distances "
                         f"{r[~(cols['synchronous'] & cols['converged'])].tolist()}")
    return UpstreamLimit(ok, msg, r, cols["mean_flow_max"], cols["headway"], cols["stepout"],
                         cols["radial"], abs(v0), float(Ma), float(cos_psi),
                         _against(flow, sign, flow.mean))


def _position_limit(swimmer, flow, sign, r, q0, v0, Ma, cos_psi, periods, tol, stepout):
    """One position of :func:`upstream_limit`: a dict of its columns."""
    x0 = flow.centre + r * flow.gradient
    k = _against(flow, sign, 1.0).velocity(x0) @ np.array([0.0, 0.0, -sign])

    def response(mean, frozen=False):
        f = _against(flow, sign, mean)
        return flow_response(swimmer, _linearised(f, x0) if frozen else f, Ma=Ma,
                             cos_psi=cos_psi, x0=x0, q0=q0, periods=periods)

    mean, res, converged = v0 / k, None, False
    for _ in range(4):
        res = response(mean)
        new = sign * float(res.relative_velocity[2]) / k
        converged = abs(new - mean) <= tol * abs(mean)
        mean = new
        if converged:
            break
    headway = (sign * float(response(flow.mean).mean_velocity[2]) if flow.mean > 0 else v0)
    so = _stepout(response, mean, Ma, r, flow) if stepout else math.nan
    return {"mean_flow_max": mean, "headway": headway, "stepout": so,
            "radial": res.radial_velocity, "synchronous": res.synchronous,
            "converged": converged}


def _stepout(response, start, Ma, r, flow):
    """The smallest frozen mean flow at which the swimmer slips (``inf`` if none up to the
    cap: vorticity ``10 Ma`` at ``r``); a bracket by doubling or halving from the flow whose
    vorticity at ``r`` is ``Ma / 4`` (but not below ``start``), then 6 bisections in log."""
    vort_per_mean = (2.0 if flow.kind == "pipe" else 1.5) * r / flow.width**2  # |Omega|/MEAN
    if vort_per_mean == 0:
        return math.inf
    cap = 10.0 * Ma / vort_per_mean
    mean = max(start, 0.25 * Ma / vort_per_mean)
    if response(mean, frozen=True).synchronous:
        lo, hi = mean, 2.0 * mean
        while response(hi, frozen=True).synchronous:
            if hi > cap:
                return math.inf
            lo, hi = hi, 2.0 * hi
    else:
        lo, hi = 0.5 * mean, mean
        while not response(lo, frozen=True).synchronous:
            if lo <= start:
                return lo
            lo, hi = 0.5 * lo, lo
    for _ in range(6):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if not response(mid, frozen=True).synchronous else (mid, hi)
    return hi

"""Several swimmers to their own 3-D targets with one field (issue 28 item 5): the schedule of
phases and turns, its export as a moving-axis field, and its verification and refinement on
the full lab-frame model of every swimmer.

Schedule
--------
The analytic allocation (:func:`~symswim.group.spatial.allocation_3d`) gives phases ``(n_k,
Ma_k, psi_k, T_k)``. They are ordered to turn the axis least, and joined by turns: after
phase ``k`` the axis turns from ``n_k`` to ``n_k+1`` along the great circle at the safe
turning rate of that driving (the navigation issue's rate: the linear lag and drift of
:func:`symswim.navigation.linear_turning` deflect the swimming direction by 10 degrees,
``W = tan(10 deg) / hypot(g, d)``, the smallest over the swimmers, in the group's time), still
at driving ``k``; then the driving switches to ``k+1``. Every swimmer starts on its (unique)
stable equilibrium of the first driving about ``n_1``.

Verification and refinement
---------------------------
The schedule is exported as one :class:`~symswim.navigation.MovingAxisField` (the axis an
:class:`~symswim.navigation.AxisPath`, the driving piecewise constant) and every swimmer is
simulated under exactly that field by :func:`symswim.navigation.simulate_moving_axis` in its
own units (times ``t / r_i``, rate ``r_i Ma``, lengths ``l_i``). The turns, the lag and the
transients after each switch move the swimmers off the analytic end points; the phase
vectors ``a_k = T_k n_k`` are then corrected by the chord (simplified Newton) step with the
analytic Jacobian ``V`` of ``x_i = sum_k v_i(k) a_k``,

    A <- A + V^+ (X - x_sim),

and the schedule rebuilt and simulated again, until every swimmer ends within ``inner tol``
of its target or the iterations run out. ``verified`` is only ever set from a simulation:
every swimmer within ``tol`` (and, with obstacles, the clearance kept along the simulated
paths).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import PiecewiseConstant
from ..equilibria import solve
from ..errors import InputError, SolverError
from ..navigation import (
    AxisPath,
    MovingAxisField,
    lab_orientation,
    linear_turning,
    simulate_moving_axis,
)
from .costs import MOVING_AXIS_RATE, check_seconds
from .members import Group
from .robustness import perturbed_group
from .spatial import SPATIAL_MARGIN, Allocation3D, allocation_3d, stable_drivings
from .transients import Leg3D, TransientOCP, TransientPlan

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..navigation import Obstacles

__all__ = ["Schedule", "GroupNavigation", "navigate_group", "build_schedule",
           "simulate_schedule", "start_equilibria", "safe_turn_rate", "TURN_DEFLECTION",
           "NavigationRobustness", "navigation_robustness", "navigation_feedback",
           "NAVIGATE_METHODS"]

#: The formulations of :func:`navigate_group` (``auto``: the shorter verified of the two).
NAVIGATE_METHODS = ("auto", "schedule", "ocp")

#: The deflection of the swimming direction [rad] that sets the safe turning rate.
TURN_DEFLECTION = math.radians(10.0)


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Schedule:
    """Phases joined by turns, in group units.

    Attributes
    ----------
    t : ndarray (M+1,)
        Boundaries of the intervals (phases and turns alternate: phase, turn, phase, ...).
    axis, axis_end : ndarray (M, 3)
        The axis at the start and at the end of each interval (equal on a phase).
    Ma, cos_psi : ndarray (M,)
        The driving on each interval (a turn keeps the driving of the phase before it).
    turn : ndarray of bool (M,)
    W : ndarray (M,)
        The turning rate of each interval (0 on a phase).
    frame0 : ndarray (3, 3), optional
        The axis frame ``[u w n]`` at ``t = 0`` (default
        :func:`~symswim.navigation.field.default_frame` of the first axis).

    Examples
    --------
    >>> s = build_schedule([100.0, 50.0], [[0, 0, 1.0], [1.0, 0, 0]], [0.02, 0.03],
    ...                    [0.0, 0.1], [0.01, 0.01])
    >>> np.round(s.t, 3).tolist(), s.turn.tolist()
    ([0.0, 100.0, 257.08, 307.08], [False, True, False])
    >>> s.field().axis.axis(307.0).round(6).tolist()
    [1.0, 0.0, 0.0]
    """

    t: np.ndarray
    axis: np.ndarray
    axis_end: np.ndarray
    Ma: np.ndarray
    cos_psi: np.ndarray
    turn: np.ndarray
    W: np.ndarray
    frame0: np.ndarray | None = None

    @property
    def T(self) -> float:
        return float(self.t[-1])

    def field(self, ratio: float = 1.0) -> MovingAxisField:
        """The field in the units of a swimmer with ``r = ratio`` (times ``t / r``, rate
        ``r Ma``); ``ratio = 1`` is the reference's (the group's units)."""
        ts, axes = [self.t[0]], [self.axis[0]]
        for k in range(self.Ma.size):
            pts = _arc_points(self.axis[k], self.axis_end[k]) if self.turn[k] else \
                [self.axis_end[k]]
            for j, p in enumerate(pts, 1):
                ts.append(self.t[k] + (self.t[k + 1] - self.t[k]) * j / len(pts))
                axes.append(p)
        # the driving changes where it changes (a turn of a schedule keeps the driving of
        # the phase before it; the intervals of a transient plan each have their own)
        keep = np.flatnonzero(np.r_[True, (np.diff(self.Ma) != 0)
                                    | (np.diff(self.cos_psi) != 0)])
        bounds = np.append(self.t[keep], self.t[-1])
        drive = PiecewiseConstant(t=bounds / ratio, Ma=self.Ma[keep] * ratio,
                                  cos_psi=self.cos_psi[keep])
        return MovingAxisField(AxisPath(t=np.array(ts) / ratio, axes=axes,
                                        frame0=self.frame0), Ma=drive)

    def as_dict(self) -> dict:
        return {"t": self.t.tolist(), "axis": self.axis.tolist(),
                "axis_end": self.axis_end.tolist(), "Ma": self.Ma.tolist(),
                "cos_psi": self.cos_psi.tolist(), "turn": self.turn.tolist(),
                "turn_rate": self.W.tolist(),
                "frame0": None if self.frame0 is None else np.asarray(self.frame0).tolist()}


def _arc_points(a, b, max_angle: float = math.pi / 3):
    """Points along the great circle from ``a`` to ``b`` (``b`` included, steps of at most
    ``max_angle``)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    th = math.acos(float(np.clip(a @ b, -1.0, 1.0)))
    m = max(1, math.ceil(th / max_angle))
    if th < 1e-12:
        return [b]
    perp = b - (a @ b) * a
    if np.linalg.norm(perp) < 1e-12:            # opposite: any perpendicular
        perp = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
    perp /= np.linalg.norm(perp)
    return [math.cos(th * j / m) * a + math.sin(th * j / m) * perp for j in range(1, m + 1)]


def build_schedule(durations: ArrayLike, axes: ArrayLike, Ma: ArrayLike, cos_psi: ArrayLike,
                   W: ArrayLike) -> Schedule:
    """The phases ``(durations[k], axes[k], Ma[k], cos_psi[k])`` in this order, joined by
    turns at the rates ``W[k]`` (the rate of the turn after phase ``k``) at phase ``k``'s
    driving (module docstring).

    Parameters
    ----------
    durations : (K,) positive
    axes : (K, 3)
    Ma, cos_psi, W : (K,)

    Returns
    -------
    Schedule
    """
    d = np.asarray(durations, float).reshape(-1)
    n = np.array([a / np.linalg.norm(a) for a in np.asarray(axes, float).reshape(-1, 3)])
    Ma, cp, W = (np.asarray(v, float).reshape(-1) for v in (Ma, cos_psi, W))
    if not (d.size == n.shape[0] == Ma.size == cp.size == W.size) or np.any(d <= 0) \
            or np.any(W <= 0):
        raise InputError("a schedule needs K positive durations, K axes, drivings and "
                         "positive turning rates")
    t, ax, ax1, M, C, turn, rate = [0.0], [], [], [], [], [], []
    for k in range(d.size):
        t.append(t[-1] + d[k])
        ax += [n[k]]
        ax1 += [n[k]]
        M.append(Ma[k])
        C.append(cp[k])
        turn.append(False)
        rate.append(0.0)
        if k + 1 < d.size:
            th = math.acos(float(np.clip(n[k] @ n[k + 1], -1.0, 1.0)))
            if th > 1e-9:
                t.append(t[-1] + th / W[k])
                ax += [n[k]]
                ax1 += [n[k + 1]]
                M.append(Ma[k])
                C.append(cp[k])
                turn.append(True)
                rate.append(W[k])
    return Schedule(t=np.array(t), axis=np.array(ax), axis_end=np.array(ax1), Ma=np.array(M),
                    cos_psi=np.array(C), turn=np.array(turn), W=np.array(rate))


def start_equilibria(group: Group, Ma: float, cos_psi: float) -> list:
    """Every swimmer's stable equilibrium at the reference driving ``(Ma, cos_psi)`` (the
    one with the largest stability margin when there are several).

    Examples
    --------
    >>> from symswim.group import load_group
    >>> eqs = start_equilibria(load_group("A_pair"), 0.02, 0.0)
    >>> len(eqs), all(e.stable for e in eqs)
    (2, True)
    """
    out = []
    for m in group.members:
        st = solve(m.swimmer, Ma=m.ratio * Ma, cos_psi=cos_psi).stable
        if not st:
            raise InputError(f"swimmer {m.label!r} has no stable equilibrium at Ma = {Ma:.4g}, "
                             f"cos psi = {cos_psi:.3g}")
        out.append(min(st, key=lambda e: float(np.max(np.real(e.eigenvalues)))))
    return out


def safe_turn_rate(group: Group, Ma: float, cos_psi: float, *,
                   deflection: float = TURN_DEFLECTION) -> float:
    """The largest turning rate (group units ``1/t_c,0``) at which no swimmer's swimming
    direction is deflected by more than ``deflection`` at the driving (linear estimate of
    the navigation issue, the smallest over the swimmers).

    Examples
    --------
    >>> from symswim.group import load_group
    >>> W = safe_turn_rate(load_group("A_pair"), 0.02, 0.0)
    >>> 0 < W < 0.01
    True
    """
    W = math.inf
    for m, eq in zip(group.members, start_equilibria(group, Ma, cos_psi)):
        lt = linear_turning(m.swimmer, eq)
        W = min(W, math.tan(deflection) / math.hypot(lt.lag_rate, lt.drift_rate) / m.ratio)
    return W


def _order(A: np.ndarray) -> list:
    """The order of the phases that turns the axis least (all orders up to 6 phases)."""
    K = A.shape[0]
    if K > 6:
        return list(range(K))
    n = A / np.linalg.norm(A, axis=1, keepdims=True)
    ang = np.arccos(np.clip(n @ n.T, -1.0, 1.0))
    return list(min(itertools.permutations(range(K)),
                    key=lambda p: sum(ang[p[j], p[j + 1]] for j in range(K - 1))))


def simulate_schedule(group: Group, schedule: Schedule, *, start: ArrayLike,
                      q0: ArrayLike | None = None, n_out: int = 400, rtol: float = 1e-7,
                      atol: float = 1e-9) -> list:
    """Every swimmer under exactly the schedule's field (the full lab-frame model of
    :func:`symswim.navigation.simulate_moving_axis`, in its own units), from its stable
    equilibrium of the first driving about the first axis (or the lab orientations ``q0``,
    n x 4) at the position ``start[i]`` (group units). Returns one
    :class:`~symswim.navigation.MovingAxisRun` per swimmer with ``t`` and ``x`` converted to
    the group's units (``t_c,0``, ``l_0``).
    """
    x0 = np.asarray(start, float)
    eqs = start_equilibria(group, float(schedule.Ma[0]), float(schedule.cos_psi[0])) \
        if q0 is None else [None] * len(group)
    runs = []
    for i, (m, eq) in enumerate(zip(group.members, eqs)):
        f = schedule.field(m.ratio)
        p0 = lab_orientation(eq.quaternion, f, 0.0) if q0 is None else np.asarray(q0[i])
        r = simulate_moving_axis(m.swimmer, f, t_end=schedule.T / m.ratio, q0=p0,
                                 x0=x0[i] / m.length_ratio, n_out=n_out, rtol=rtol, atol=atol)
        runs.append(dataclasses.replace(r, t=r.t * m.ratio, x=r.x * m.length_ratio))
    return runs


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class GroupNavigation:
    """The group navigated to 3-D targets (module docstring); group units.

    Attributes
    ----------
    success, verified : bool
        Every swimmer's simulated end point within ``tol`` of its target (and the clearance
        kept, with obstacles); the same here (no OCP to converge).
    message : str
    T : float
    schedule : Schedule
    x_final : ndarray (n, 3)
        Simulated end points.
    q0 : ndarray (n, 4)
        Start orientations (body to lab, scalar last).
    targets, start : ndarray (n, 3)
    tol : float
    baseline_T : float
        The analytic allocation's time (transients and turns ignored).
    sequential_T : float
        The analytic time of steering the swimmers one after the other (each one's
        displacement with the others' held at zero; NaN when that is unreachable).
    errors : list of float
        The largest end-point error after each simulation (the refinement's history).
    allocation : Allocation3D
    min_clearance : float
        Along the simulated paths (``inf`` without obstacles).
    labels : list of str
    method : str
        ``"schedule"`` (phases and turns, chord-refined) or ``"ocp"`` (the transient OCP of
        :mod:`symswim.group.transients`, aim-corrected): the one this result comes from.
    solve_time : float
        Wall-clock seconds.
    runs : list of MovingAxisRun
    method_detail : str
        How the method was chosen and refined.
    ocp : dict
        With the OCP: each solve's summary (``solves``), the build and guess times, the
        OCP's end points.
    alternative : dict
        With ``auto``: the other method's ``T``, ``verified`` and ``solve_time``.

    Examples
    --------
    Returned by :func:`navigate_group`.
    """

    success: bool
    verified: bool
    message: str
    T: float
    schedule: Schedule
    x_final: np.ndarray
    q0: np.ndarray
    targets: np.ndarray
    start: np.ndarray
    tol: float
    baseline_T: float
    sequential_T: float
    errors: list
    allocation: Allocation3D
    min_clearance: float
    labels: list
    method: str
    solve_time: float
    runs: list = dataclasses.field(default_factory=list, repr=False)
    method_detail: str = ""
    ocp: dict = dataclasses.field(default_factory=dict)
    alternative: dict = dataclasses.field(default_factory=dict)

    def as_dict(self) -> dict:
        s = self.schedule
        return {"success": self.success, "message": self.message, "verified": self.verified,
                "T": self.T, "t": s.t.tolist(), "axis": s.axis.tolist(),
                "axis_end": s.axis_end.tolist(), "Ma": s.Ma.tolist(),
                "cos_psi": s.cos_psi.tolist(), "turn": s.turn.tolist(),
                "turn_rate": s.W.tolist(), "x_final": self.x_final.tolist(),
                "q0": self.q0.tolist(), "targets": self.targets.tolist(),
                "start": self.start.tolist(), "tol": self.tol, "baseline_T": self.baseline_T,
                "sequential_T": self.sequential_T, "errors": list(self.errors),
                "allocation": self.allocation.as_dict(), "min_clearance": self.min_clearance,
                "labels": list(self.labels), "method": self.method,
                "solve_time": self.solve_time, "method_detail": self.method_detail,
                "frame0": None if s.frame0 is None else np.asarray(s.frame0).tolist(),
                "ocp": dict(self.ocp), "alternative": dict(self.alternative)}


def _sequential(group, X, x0, drivings):
    """The analytic time of one swimmer after the other (the others' displacement zero)."""
    T = 0.0
    for i in range(len(group)):
        D = np.zeros_like(X)
        D[i] = X[i] - x0[i]
        if np.linalg.norm(D[i]) == 0:
            continue
        al = allocation_3d(group, x0 + D, start=x0, drivings=drivings)
        if not al.success:
            return math.nan
        T += al.T
    return T


def _clearance(runs, obstacles):
    if obstacles is None or obstacles.empty:
        return math.inf
    return float(min(np.min(obstacles.clearance_at(r.x)) for r in runs)) - obstacles.clearance


def _check_points(group, targets, start):
    n = len(group)
    X = np.asarray(targets, float)
    x0 = np.zeros((n, 3)) if start is None else np.asarray(start, float)
    if X.shape != (n, 3) or not np.all(np.isfinite(X)):
        raise InputError(f"--targets must be {n} points X,Y,Z (one per swimmer), got "
                         f"{X.shape[0] if X.ndim == 2 else X.size}")
    if x0.shape != (n, 3) or not np.all(np.isfinite(x0)):
        raise InputError(f"--from must be {n} finite points X,Y,Z (one per swimmer)")
    return X, x0


class _Builder:
    """Schedules from phase vectors, in a fixed order, with the turning rates cached."""

    def __init__(self, group, al: Allocation3D, order, deflection):
        self.order = order
        self.Ma, self.cp = al.Ma[order], al.cos_psi[order]
        self.V = al.V[:, order]
        self.W = np.array([safe_turn_rate(group, float(a), float(c), deflection=deflection)
                           for a, c in zip(self.Ma, self.cp)])

    def __call__(self, A) -> Schedule:
        d = np.linalg.norm(A, axis=1)
        return build_schedule(np.maximum(d, 1e-6), A, self.Ma, self.cp, self.W)


def _refine(group, build, A, X, x0, aim, iterations):
    """The chord iteration on the phase vectors (module docstring), with the step halved
    from the best point so far when a step makes the largest error grow. Returns the
    schedule and runs of the best simulation and the error history."""
    Vp = np.linalg.pinv(build.V)
    errors, best, step = [], None, 1.0
    for _ in range(iterations):
        sched = build(A)
        runs = simulate_schedule(group, sched, start=x0)
        xf = np.array([r.x[-1] for r in runs])
        errors.append(float(np.max(np.linalg.norm(xf - X, axis=1))))
        if best is None or errors[-1] < best[0]:
            best, step = (errors[-1], A, sched, runs, Vp @ (X - xf)), 1.0
        else:
            step *= 0.5
        if best[0] <= aim or not all(r.success for r in runs):
            break
        A = best[1] + step * best[4]
    return best[2], best[3], errors


def navigate_group(group: Group, targets: ArrayLike, *, start: ArrayLike | None = None,
                   tol: float = 0.5, inner: float = 0.5, iterations: int = 6,
                   obstacles: Obstacles | None = None, deflection: float = TURN_DEFLECTION,
                   margin: float = SPATIAL_MARGIN, method: str = "auto",
                   budget: float = 900.0, rate_factor: float = 2.0,
                   ocp_options: dict | None = None, **grid) -> GroupNavigation:
    """Bring every swimmer to its own 3-D target with one field: the analytic allocation,
    the schedule of phases and turns and its refinement on the full model (module
    docstring), then (``method`` ``"ocp"`` or ``"auto"``) the minimum-time OCP with the
    transients started from that schedule (:mod:`symswim.group.transients`), verified the
    same way.

    Parameters
    ----------
    group : Group
        At least two swimmers.
    targets : array_like (n, 3)
        Group units ``l_0``.
    start : array_like (n, 3), optional
        Start positions (default the origin for every swimmer: the group is dilute, so
        coincident starts are allowed).
    tol : float
        Every swimmer within ``tol`` of its target; the refinement aims at ``inner tol``
        (the OCP: end points within ``inner tol`` of its aim points).
    iterations : int
        Simulations at most, per method (each followed by a correction while it misses).
    obstacles : symswim.navigation.Obstacles, optional
        Checked along the simulated paths (neither method plans around them).
    deflection : float
        Sets the safe turning rate (:func:`safe_turn_rate`).
    margin, grid
        The drivings' stability margin and grid (:func:`~symswim.group.spatial.
        stable_drivings`).
    method : {"auto", "schedule", "ocp"}
        ``"schedule"``: phases and turns only; ``"ocp"``: the OCP's result, whatever it is;
        ``"auto"``: the shorter verified of the two (the schedule when the OCP fails, is
        not verified, is longer or finds less than ``budget`` seconds left; when neither is
        verified, the smaller miss).
    budget : float
        Wall-clock seconds for ``"auto"`` (Ipopt's limit is what is left after the
        schedule).
    rate_factor : float
        The OCP's bound on the axis' rate, in units of the schedule's fastest safe rate.
    ocp_options : dict, optional
        More options of :class:`~symswim.group.transients.TransientOCP` (``closeness``,
        ``relax``, ``element``, ``n_turn``, ``n_relax``, ``max_elements``), and ``starts``:
        the OCP's initial guesses, ``("schedule",)`` (default: the turns at the schedule's
        rates) and/or ``"fast"`` (at the OCP's bound); the shortest verified.

    Returns
    -------
    GroupNavigation
        ``success`` False with the reason when the refinement does not bring every swimmer
        within ``tol``; ``method`` says which formulation the result comes from.

    Examples
    --------
    The simulations take seconds to minutes; the checks are cheap:

    >>> from symswim.group import load_group
    >>> navigate_group(load_group("A_pair"), [[1.0, 0, 0]])
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: --targets must be 2 points X,Y,Z (one per swimmer), got 1
    >>> navigate_group(load_group("A_pair"), [[1.0, 0, 0], [0, 1.0, 0]], method="best")
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: --method must be one of auto, schedule, ocp, got 'best'
    """
    tic = time.perf_counter()
    if not (math.isfinite(budget) and budget > 0):
        raise InputError(f"--budget must be a positive number of seconds, got {budget}")
    if not (math.isfinite(rate_factor) and rate_factor > 0):
        raise InputError(f"rate_factor must be > 0, got {rate_factor}")
    base = _navigate_schedule(group, targets, start, tol, inner, iterations, obstacles,
                              deflection, margin, method, grid)
    if method == "schedule":
        return base
    left = float(budget) - (time.perf_counter() - tic)
    if method == "auto" and left <= 0:
        return _choose(base, None, f"auto: the schedule (the budget of {budget:g} s is "
                       "spent: no OCP)", tic)
    try:
        ocp = _navigate_ocp(group, base, inner=inner, iterations=int(iterations),
                            rate_factor=rate_factor, obstacles=obstacles,
                            wall_time=left if method == "auto" else None,
                            options=ocp_options or {})
    except SolverError as exc:
        if method == "ocp":
            raise
        return _choose(base, None, f"auto: the schedule (the OCP failed: {exc})", tic)
    if method == "ocp":
        return dataclasses.replace(ocp, solve_time=time.perf_counter() - tic)
    return _choose(base, ocp, "", tic)


def _navigate_schedule(group, targets, start, tol, inner, iterations, obstacles, deflection,
                       margin, method, grid):
    """The schedule method (module docstring), after the input checks."""
    tic = time.perf_counter()
    if method not in NAVIGATE_METHODS:
        raise InputError(f"--method must be one of {', '.join(NAVIGATE_METHODS)}, got "
                         f"{method!r}")
    if len(group) < 2:
        raise InputError("navigating a group needs at least two swimmers; for one swimmer "
                         "use `symswim navigate`")
    if not (math.isfinite(tol) and tol > 0):
        raise InputError(f"--tol must be > 0, got {tol}")
    X, x0 = _check_points(group, targets, start)
    dr = stable_drivings(group, margin=margin, **grid)
    al = allocation_3d(group, X, start=x0, drivings=dr)
    if not al.success:
        raise InputError(f"the targets cannot be reached with stable drivings: {al.message}")
    sims = iterations * (1 if method == "schedule" else 2)
    check_seconds(sims * MOVING_AXIS_RATE * len(group) * al.T / 1000.0,
                  f"navigating to targets {float(np.max(np.abs(X - x0))):.3g} l away "
                  f"({int(sims)} simulations of {al.T:.3g} t_c)",
                  "--targets (closer targets) or --iterations")
    seq = _sequential(group, X, x0, dr)
    build = _Builder(group, al, _order(al.phase_vectors), deflection)
    sched, runs, errors = _refine(group, build, al.phase_vectors[build.order], X, x0,
                                  inner * tol, int(iterations))
    return _navigation(group, sched, runs, al, X, x0, tol, errors, seq, obstacles,
                       time.perf_counter() - tic, method="schedule",
                       detail="phases and turns, chord-refined")


def _navigation(group, sched, runs, al, X, x0, tol, errors, seq, obstacles, seconds, *,
                method, detail, ocp=None):
    xf = np.array([r.x[-1] for r in runs])
    err = float(np.max(np.linalg.norm(xf - X, axis=1)))
    clear = _clearance(runs, obstacles)
    sim_ok = all(r.success for r in runs)
    ok = bool(sim_ok and err <= tol and clear >= 0)
    why = ("every swimmer within tol" if ok else
           "a simulation stopped early" if not sim_ok else
           f"the clearance is not kept (by {-clear:.3g} l)" if clear < 0 else
           f"misses a target by {err:.3g} l after {len(errors)} simulations")
    msg = (f"{why}; T = {sched.T:.6g} ({method}) against the analytic allocation's "
           f"{al.T:.6g} and {seq:.6g} one swimmer after the other")
    return GroupNavigation(success=ok, verified=ok, message=msg, T=sched.T, schedule=sched,
                           x_final=xf, q0=np.array([r.q[0] for r in runs]), targets=X,
                           start=x0, tol=float(tol), baseline_T=al.T, sequential_T=seq,
                           errors=errors, allocation=al, min_clearance=clear,
                           labels=group.labels, method=method, solve_time=seconds,
                           runs=runs, method_detail=detail, ocp=dict(ocp or {}))


def _choose(base, ocp, why, tic):
    """``auto``: the OCP's result when it is verified and shorter than a verified schedule
    (or the schedule is not verified), or when neither is verified and it misses by less;
    else the schedule; the other one's summary kept."""
    better = False
    if ocp is not None:
        miss = [float(np.max(np.linalg.norm(r.x_final - r.targets, axis=1)))
                for r in (base, ocp)]
        neither = not (ocp.verified or base.verified)
        better = (ocp.verified and (not base.verified or ocp.T < base.T)) or \
            (neither and miss[1] < miss[0])
        why = (f"auto: the OCP (verified, T = {ocp.T:.6g} against the schedule's "
               f"{base.T:.6g}{'' if base.verified else ', not verified'})" if better and
               not neither else
               f"auto: the OCP (neither verified; it misses by {miss[1]:.3g} l, the "
               f"schedule by {miss[0]:.3g} l)" if better else
               f"auto: the schedule (the OCP: T = {ocp.T:.6g}, verified {ocp.verified})")
    pick, other = (ocp, base) if ocp is not None and better else (base, ocp)
    alt = {} if other is None else {"method": other.method, "T": other.T,
                                    "verified": other.verified,
                                    "solve_time": other.solve_time, "message": other.message}
    return dataclasses.replace(pick, method_detail=f"{why}; {pick.method_detail}",
                               message=f"{why}; {pick.message}", alternative=alt,
                               ocp=ocp.ocp if ocp is not None else {},
                               solve_time=time.perf_counter() - tic)


def _legs(group, sched: Schedule) -> list:
    """The steady legs of a schedule (its phases, the rate of the turn after each) with
    every swimmer's stable equilibrium at each leg's driving."""
    legs = []
    for k in np.flatnonzero(~sched.turn):
        nxt = k + 1 < sched.turn.size and sched.turn[k + 1]
        q = np.array([e.quaternion for e in start_equilibria(group, float(sched.Ma[k]),
                                                             float(sched.cos_psi[k]))])
        legs.append(Leg3D(Ma=float(sched.Ma[k]), cos_psi=float(sched.cos_psi[k]),
                          duration=float(sched.t[k + 1] - sched.t[k]), axis=sched.axis[k],
                          turn_rate=float(sched.W[k + 1]) if nxt else 1.0, q_eq=q))
    return legs


def _plan_schedule(plan: TransientPlan) -> Schedule:
    """The OCP's intervals as a :class:`Schedule` (an interval whose axis moves is a turn
    at its constant rate), with the OCP's start frame."""
    turn = np.linalg.norm(plan.axis_end - plan.axis, axis=1) > 1e-12
    return Schedule(t=plan.t, axis=plan.axis,
                    axis_end=np.where(turn[:, None], plan.axis_end, plan.axis), Ma=plan.Ma,
                    cos_psi=plan.cos_psi, turn=turn, W=np.where(turn, plan.W, 0.0),
                    frame0=plan.frame0)


def _navigate_ocp(group, base, *, inner, iterations, rate_factor, obstacles, wall_time,
                  options):
    """The transient OCP from the schedule ``base``, verified on the full model (one OCP
    per start in ``options["starts"]``: ``"schedule"``, the guess turns at the schedule's
    rates, or ``"fast"`` when those turns are too long to collocate; ``"fast"``, at the
    OCP's bound); the shortest verified plan (else the smallest miss)."""
    tic = time.perf_counter()
    options = dict(options)
    starts = tuple(options.pop("starts", ("schedule",)))
    legs = _legs(group, base.schedule)
    if len(legs) < 2:
        raise SolverError("the schedule has one leg: no transient to optimise")
    if not starts or set(starts) - {"schedule", "fast"}:
        raise InputError(f"starts must be 'schedule' and/or 'fast', got {starts!r}")
    W = rate_factor * float(np.max(base.schedule.W, initial=0.0) or
                            max(leg.turn_rate for leg in legs))
    tries, todo = [], list(starts)
    while todo:
        start = todo.pop(0)
        try:
            tocp = TransientOCP(group, legs, start=base.start, radius=inner * base.tol,
                                W_max=W, Ma_bounds=(min(g.Ma for g in legs),
                                                    max(g.Ma for g in legs)),
                                cos_psi_bounds=(min(g.cos_psi for g in legs),
                                                max(g.cos_psi for g in legs)),
                                guess_rate=0.0 if start == "schedule" else W, **options)
        except SolverError:   # the schedule's turns too slow to collocate: turn fast
            if start == "fast" or "fast" in starts:
                raise
            todo.append("fast")
            continue
        tries.append(_ocp_attempt(group, base, tocp, iterations, wall_time, start))
    good = [t for t in tries if t["best"] is not None]
    if not good:
        raise SolverError("the transient OCP returned no finite solution")
    ok = [t for t in good if t["best"][0] <= base.tol]
    pick = min(ok, key=lambda t: t["best"][1].T) if ok else min(good,
                                                                 key=lambda t: t["best"][0])
    _, sched, runs, plan = pick["best"]
    info = dict(pick["info"], x_ocp=plan.x_ocp.tolist(), W_max=W, start=pick["start"],
                starts={t["start"]: t["summary"] for t in tries})
    return _navigation(group, sched, runs, base.allocation, base.targets, base.start,
                       base.tol, pick["errors"], base.sequential_T, obstacles,
                       time.perf_counter() - tic, method="ocp",
                       detail=f"transient OCP from the schedule (start {pick['start']!r}), "
                       f"{len(pick['errors'])} solve(s), Ipopt: {plan.status}", ocp=info)


def _ocp_attempt(group, base, tocp, iterations, wall_time, start):
    """Solve ``tocp`` from its guess and verify; while a swimmer misses its target, solve
    again with the aim points moved by the OCP's mismatch (``aim = X - (x_sim - x_ocp)``).
    Returns a dict: ``best = (error, schedule, runs, plan)`` (or None), the errors, the
    summary."""
    tic = time.perf_counter()
    w0 = tocp.guess()
    x_guess = np.asarray(tocp.x_T(w0), float).T
    info = {"build_time": tocp.build_time, "guess_time": time.perf_counter() - tic,
            "n_w": int(tocp.ocp.layout.n_w), "solves": [],
            "guess_error": float(np.max(np.linalg.norm(x_guess - base.x_final, axis=1)))}
    X, aim, errors, best = base.targets, base.targets.copy(), [], None
    for _ in range(max(1, iterations)):
        if wall_time is not None and errors and time.perf_counter() - tic > wall_time:
            break        # the budget is spent (one Ipopt solve stops at wall_time itself)
        plan, sol = tocp.solve(aim, w0, wall_time=wall_time)
        if not np.all(np.isfinite(sol.w)):
            break
        sched = _plan_schedule(plan)
        runs = simulate_schedule(group, sched, start=base.start)
        xf = np.array([r.x[-1] for r in runs])
        errors.append(float(np.max(np.linalg.norm(xf - X, axis=1))))
        info["solves"].append(dict(plan.as_dict(), x_sim=xf.tolist(), error=errors[-1]))
        if best is None or errors[-1] < best[0]:
            best = (errors[-1], sched, runs, plan)
        if errors[-1] <= base.tol or not all(r.success for r in runs):
            break
        aim, w0 = X - (xf - plan.x_ocp), sol.w
    summary = {"T": None if best is None else best[1].T, "errors": errors,
               "seconds": time.perf_counter() - tic}
    return {"best": best, "errors": errors, "info": info, "start": start, "summary": summary}


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class NavigationRobustness:
    """A navigation's field applied unchanged to perturbed groups.

    Attributes
    ----------
    success : bool
    message : str
    trials : int
    success_rate : float
        Fraction of trials in which every swimmer ends within ``tol``.
    errors : ndarray (trials, n)
        End-point distances to the targets.
    rel, angle_deg : float
        The perturbation (:func:`symswim.group.perturbed`).
    seed : int
    T : ndarray (trials,)
        With feedback: each trial's total time (the schedule and its corrections).
    rounds : ndarray (trials,)
        With feedback: the correction rounds used.
    noise : float
        With feedback: the position noise of the observations (l).

    Examples
    --------
    >>> r = NavigationRobustness(success=True, message="m", trials=2, success_rate=0.5,
    ...                          errors=np.array([[0.1, 0.2], [0.9, 0.1]]), rel=0.03,
    ...                          angle_deg=3.0, seed=0)
    >>> r.as_dict()["median_error"]
    0.15000000000000002
    """

    success: bool
    message: str
    trials: int
    success_rate: float
    errors: np.ndarray
    rel: float
    angle_deg: float
    seed: int
    T: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    rounds: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, int))
    noise: float = 0.0

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "trials": self.trials,
                "success_rate": self.success_rate, "errors": self.errors.tolist(),
                "median_error": float(np.median(self.errors)), "rel": self.rel,
                "angle_deg": self.angle_deg, "seed": self.seed, "T": self.T.tolist(),
                "T_mean": float(np.mean(self.T)) if self.T.size else None,
                "rounds": self.rounds.tolist(), "noise": self.noise}


def navigation_robustness(group: Group, result: GroupNavigation, *, trials: int = 5,
                          seed: int = 0, rel: float = 0.03,
                          angle_deg: float = 3.0) -> NavigationRobustness:
    """Apply ``result``'s schedule unchanged to ``trials`` groups whose every swimmer is
    perturbed (:func:`symswim.group.perturbed_group`: ``M12``, ``M22`` by ``rel``, the
    magnetisation turned by ``angle_deg``), each starting on its own stable equilibrium of
    the first driving, and simulate them on the full model (open loop: no feedback).
    """
    if int(trials) < 1:
        raise InputError("trials must be >= 1")
    rng = np.random.default_rng(int(seed))
    errs = np.zeros((int(trials), len(group)))
    for k in range(int(trials)):
        g = perturbed_group(group, rng, rel=rel, angle_deg=angle_deg)
        runs = simulate_schedule(g, result.schedule, start=result.start, n_out=2)
        errs[k] = np.linalg.norm(np.array([r.x[-1] for r in runs]) - result.targets, axis=1)
    rate = float(np.mean(np.all(errs <= result.tol, axis=1)))
    return NavigationRobustness(success=True, message=f"{rate:.2f} of {int(trials)} within "
                                f"tol", trials=int(trials), success_rate=rate, errors=errs,
                                rel=float(rel), angle_deg=float(angle_deg), seed=int(seed))


def _correct(group, true, dr, runs, X, tol, noise, rng, rounds, deflection, refine):
    """Correction rounds from observed end points: the allocation of the remaining
    displacement, its schedule refined on the nominal model (from the observed points, the
    swimmers on their equilibria: ``refine`` simulations at most), applied to the true group
    from where it is. Returns ``(end points, added time, rounds used)``."""
    x = np.array([r.x[-1] for r in runs])
    q = np.array([r.q[-1] for r in runs])
    T, used = 0.0, 0
    for _ in range(rounds):
        obs = x + noise * rng.standard_normal(x.shape)
        if np.all(np.linalg.norm(obs - X, axis=1) <= 0.5 * tol):
            break
        al = allocation_3d(group, X, start=obs, drivings=dr)
        if not al.success:
            break
        build = _Builder(group, al, _order(al.phase_vectors), deflection)
        sched = _refine(group, build, al.phase_vectors[build.order], X, obs, 0.5 * tol,
                        refine)[0]
        rr = simulate_schedule(true, sched, start=x, q0=q, n_out=2)
        x, q = np.array([r.x[-1] for r in rr]), np.array([r.q[-1] for r in rr])
        T, used = T + sched.T, used + 1
    return x, T, used


def navigation_feedback(group: Group, result: GroupNavigation, *, trials: int = 5,
                        seed: int = 0, rel: float = 0.03, angle_deg: float = 3.0,
                        noise: float = 0.0, rounds: int = 3, refine: int = 3,
                        deflection: float = TURN_DEFLECTION) -> NavigationRobustness:
    """The simplest closed loop: ``result``'s schedule on perturbed groups (as
    :func:`navigation_robustness`, the same seed gives the same groups), then up to
    ``rounds`` corrections, each planned on the *nominal* model from the observed end points
    (position noise ``noise``, l) by :func:`~symswim.group.spatial.allocation_3d`, refined
    by up to ``refine`` simulations of the nominal model (the turns and transients of the
    correction itself), and applied to the perturbed group from its state (the field's axis
    jumps to the correction's first axis).
    """
    if int(trials) < 1:
        raise InputError("trials must be >= 1")
    rng = np.random.default_rng(int(seed))
    obs_rng = np.random.default_rng([int(seed), 1])
    dr = stable_drivings(group)
    errs = np.zeros((int(trials), len(group)))
    T, used = np.zeros(int(trials)), np.zeros(int(trials), int)
    for k in range(int(trials)):
        g = perturbed_group(group, rng, rel=rel, angle_deg=angle_deg)
        runs = simulate_schedule(g, result.schedule, start=result.start, n_out=2)
        x, dT, used[k] = _correct(group, g, dr, runs, result.targets, result.tol, noise,
                                  obs_rng, int(rounds), deflection, int(refine))
        errs[k] = np.linalg.norm(x - result.targets, axis=1)
        T[k] = result.T + dT
    rate = float(np.mean(np.all(errs <= result.tol, axis=1)))
    return NavigationRobustness(success=True, message=f"{rate:.2f} of {int(trials)} within "
                                f"tol with feedback", trials=int(trials), success_rate=rate,
                                errors=errs, rel=float(rel), angle_deg=float(angle_deg),
                                seed=int(seed), T=T, rounds=used, noise=float(noise))

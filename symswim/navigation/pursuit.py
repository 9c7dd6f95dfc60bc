"""The baseline that labs use: pure pursuit of the waypoints of a shortest polyline, simulated
on the full lab-frame model (issue 27 item 4).

Every ``dt`` (default an eighth of a field period) the controller looks at the swimmer's
position, points the axis towards the current waypoint — turning it along the great circle
towards the waypoint's direction at the safe rate, or less when it is nearly there — and drives
at the branch's (fastest stable) setting. A waypoint is passed when the swimmer comes within
``switch`` of it (default two turning radii ``v_ax / W_safe``); the run ends when the
swimmer is within the tolerance of the target, or fails after ``t_max``. The axis moves on
great-circle arcs at a constant rate between control instants: the same field as the
planner's, simulated one control interval at a time.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import InputError
from .field import AxisPath, MovingAxisField, rotation_about
from .model import MovingAxisModel, lab_orientation
from .obstacles import Obstacles
from .reduced import ReducedModel

__all__ = ["PursuitRun", "pure_pursuit", "turn_towards", "AxisStep", "advance_axis"]


class AxisStep(NamedTuple):
    """One control interval of :func:`advance_axis`: ``success``, the state ``y`` at its end,
    the axis frame ``frame`` there and the positions ``x (outputs, 3)`` inside it (the last
    one at its end)."""

    success: bool
    y: np.ndarray
    frame: np.ndarray
    x: np.ndarray


def advance_axis(full: MovingAxisModel, model: ReducedModel, y, t: float, n, n1, F,
                 dt: float, *, rtol: float = 1e-8, atol: float = 1e-10,
                 outputs: int = 1) -> AxisStep:
    """Simulate the full model's state ``y = (x, p)`` from ``t`` for ``dt`` while the axis
    turns from ``n`` to ``n1`` along the great circle at a constant rate (the frame ``F`` at
    ``t`` carried without twist), driven at the model's ``(Ma, cos psi)`` (DOP853).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.navigation.reduced import reduced_model
    >>> A = load_swimmer("A")
    >>> m = reduced_model(A, Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0))
    >>> n = np.array([0, 0, 1.0])
    >>> f = MovingAxisField(AxisPath.fixed(n), Ma=m.Ma, cos_psi=m.cos_psi)
    >>> y = np.concatenate([np.zeros(3), lab_orientation(m.equilibrium.quaternion, f)])
    >>> st = advance_axis(MovingAxisModel(A), m, y, 0.0, n, n, f.axis.frame0, 100.0)
    >>> st.success, st.x.shape, bool(abs(st.y[2] - 100 * m.v_ax) < 0.02)
    (True, (1, 3), True)
    """
    axis = AxisPath(t=[t, t + dt], axes=[n, n1], frame0=F)
    field = MovingAxisField(axis, Ma=model.Ma, cos_psi=model.cos_psi)
    # one output: the solver's own end point (no dense output)
    te = np.linspace(t, t + dt, int(outputs) + 1)[1:] if outputs > 1 else None
    sol = solve_ivp(full.rhs, (t, t + dt), y, method="DOP853", rtol=rtol, atol=atol,
                    t_eval=te, args=(field,))
    if not sol.success:
        return AxisStep(False, y, F, np.zeros((0, 3)))
    X = sol.y[:3].T if outputs > 1 else sol.y[:3, -1:].T
    return AxisStep(True, sol.y[:, -1], axis.frame(t + dt)[0], X)


@dataclasses.dataclass(frozen=True, eq=False)
class PursuitRun:
    """A pure-pursuit run on the full model.

    Attributes
    ----------
    success : bool
        The target was reached within the tolerance.
    message : str
    T : float
        Time to the target (units ``t_c``; the last time on failure).
    t : ndarray (K + 1,)
        Control instants.
    x : ndarray (K + 1, 3)
        Positions at them.
    axis : ndarray (K + 1, 3)
        The axis at them.
    min_clearance : float
        Over the control instants.
    clearance_kept : bool
        ``min_clearance`` is at least the obstacles' clearance (pursuit cuts corners: it turns
        towards the next waypoint ``switch`` before the current one).
    """

    success: bool
    message: str
    T: float
    t: np.ndarray
    x: np.ndarray
    axis: np.ndarray
    min_clearance: float
    clearance_kept: bool = True

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "T": self.T,
                "steps": int(self.t.size - 1), "min_clearance": self.min_clearance,
                "clearance_kept": self.clearance_kept}


def turn_towards(n, d, step: float) -> np.ndarray:
    """The axis ``n`` turned towards the unit direction ``d`` by at most ``step`` [rad] (along
    the great circle; a quarter turn about a perpendicular when ``d = -n``).

    Examples
    --------
    >>> turn_towards(np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), math.pi / 4).round(6)
    array([0.707107, 0.      , 0.707107])
    """
    c = float(np.clip(n @ d, -1.0, 1.0))
    k = np.cross(n, d)
    s = float(np.linalg.norm(k))
    if s < 1e-12:
        if c > 0:
            return n
        k = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
        s = float(np.linalg.norm(k))
    out = rotation_about(k / s, min(math.atan2(s, c), step)) @ n
    return out / np.linalg.norm(out)


def pure_pursuit(swimmer, model: ReducedModel, waypoints, *, start, axis0, tol: float,
                 obstacles: Obstacles | None = None, dt: float | None = None,
                 switch: float | None = None, t_max: float | None = None,
                 rtol: float = 1e-8, atol: float = 1e-10, flow=None, wall=None) -> PursuitRun:
    """Pursue ``waypoints (m, 3)`` (the last one the target) from ``start`` with the axis
    starting at ``axis0``, the body on the model's equilibrium (module docstring), in the
    ``flow`` and above the ``wall`` (:mod:`symswim.environment`) if given.

    Examples
    --------
    Straight ahead to a waypoint 0.1 away along the start axis:

    >>> from symswim import load_swimmer
    >>> from symswim.navigation.reduced import reduced_model
    >>> A = load_swimmer("A")
    >>> m = reduced_model(A, Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0))
    >>> r = pure_pursuit(A, m, [[0, 0, 0.2]], start=[0, 0, 0], axis0=[0, 0, 1], tol=0.05)
    >>> r.success, bool(abs(r.T - 0.15 / m.v_ax) < 2 * math.pi / m.Ma / 4)
    (True, True)
    """
    wp = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if wp.shape[1] != 3 or not np.all(np.isfinite(wp)):
        raise InputError("waypoints must be finite (m, 3)")
    obstacles = Obstacles() if obstacles is None else obstacles
    Tp = 2 * math.pi / model.Ma
    dt = Tp / 8 if dt is None else float(dt)
    switch = 2 * model.v_ax / model.W_safe if switch is None else float(switch)
    length = float(np.linalg.norm(np.diff(np.vstack([start, wp]), axis=0), axis=1).sum())
    t_max = 3.0 * length / model.v_ax + 10 * Tp if t_max is None else float(t_max)
    n = np.asarray(axis0, float) / np.linalg.norm(axis0)
    first = MovingAxisField(AxisPath.fixed(n), Ma=model.Ma, cos_psi=model.cos_psi)
    y = np.concatenate([np.asarray(start, float), lab_orientation(
        model.equilibrium.quaternion, first)])
    full = MovingAxisModel(swimmer, flow=flow, wall=wall)
    return _run(full, model, wp, y, n, first.axis.frame0, dict(
        dt=dt, switch=switch, t_max=t_max, tol=float(tol), rtol=rtol, atol=atol), obstacles)


def _run(full, model, wp, y, n, F, opt, obstacles):
    """The control loop of :func:`pure_pursuit`."""
    t, k, ts, xs, ns = 0.0, 0, [0.0], [y[:3]], [n]
    dt = opt["dt"]
    while True:
        x = y[:3]
        while k < len(wp) - 1 and np.linalg.norm(wp[k] - x) < opt["switch"]:
            k += 1
        miss = float(np.linalg.norm(wp[-1] - x))
        if miss <= opt["tol"] or t >= opt["t_max"]:
            break
        d = wp[k] - x
        n1 = turn_towards(n, d / np.linalg.norm(d), model.W_safe * dt)
        st = advance_axis(full, model, y, t, n, n1, F, dt, rtol=opt["rtol"], atol=opt["atol"])
        if not st.success:
            break
        y, t, n, F = st.y, t + dt, n1, st.frame
        ts.append(t)
        xs.append(y[:3])
        ns.append(n)
    X = np.array(xs)
    ok = miss <= opt["tol"]
    cl = float(obstacles.clearance_at(X).min())
    kept = bool(cl >= obstacles.clearance * (1 - 1e-9))
    msg = (f"reached the target within {miss:.4g} at T = {t:.6g}" if ok else
           f"did not reach the target: {miss:.4g} from it at t = {t:.6g}")
    msg += "" if math.isinf(cl) else (f"; clearance {cl:.4g} " + (
        "kept" if kept else f"NOT kept (required {obstacles.clearance:.4g})"))
    return PursuitRun(ok, msg, t, np.array(ts), X, np.array(ns), cl, kept)

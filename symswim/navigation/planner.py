"""Minimum-time navigation to a target around obstacles, planned on the reduced model with the
shared optimal-control builder and verified on the full model (issue 27 item 3).

The OCP (:class:`symswim.ocp.OCPBuilder`, one free-duration phase of ``N`` equal control
intervals, Radau collocation of degree 3): states ``s = (x, n)`` of
:class:`~symswim.navigation.reduced.ReducedModel`, control ``Omega`` (scaled by the safe rate),

    minimise T   subject to   |x(T) - target| <= tol - m,   Omega . n = 0,   |Omega| <= W_safe,
                              clearance(x) >= c + m  (every obstacle),
                              lower + c + m <= x <= upper - c - m  (the box),

at the start of every element and at the end (path constraints of the builder; the two
constraints on ``Omega`` at the start of each interval only), plus a small
penalty ``1e-4`` on the interval-to-interval change of ``Omega`` (scaled) that keeps Ipopt away
from chattering controls. The margin ``m = 2 (e + r)`` (at most half the tolerance at the
target), ``e`` the transient estimate of
:attr:`~symswim.navigation.reduced.ReducedModel.transient` and ``r`` the radius of the helix
that the body's reference point runs on about its mean path, leaves room for what the reduced
model neglects. The initial guess follows the taut
clearance-keeping polyline (:mod:`symswim.navigation.paths`) at the branch's speed, the axis
along it. On an interval ``Omega`` is constant and perpendicular to ``n`` at its start, so the
axis runs along a great circle at constant rate: exactly an arc of
:class:`~symswim.navigation.field.AxisPath`, the field the verification simulates and the
protocol export samples. A plan that fails verification is re-planned with a safe rate 0.7
times smaller, 1.5 times more intervals and twice the transient margin (``refinements``
times), else reported as failed.
"""

from __future__ import annotations

import dataclasses
import math
import time

import casadi as ca
import numpy as np

from ..errors import InputError
from ..ocp import OCPBuilder, Phase
from .field import AxisPath, MovingAxisField, rotation_about
from .floor import FloorModel, floor_model
from .model import lab_orientation
from .obstacles import Box, Obstacles
from .paths import Polyline, refine_polyline, shortest_polyline
from .pursuit import PursuitRun, pure_pursuit
from .reduced import ReducedModel, reduced_model
from .verify import Verification, verify_field

__all__ = ["NavigationPlan", "plan_navigation", "axis_nodes", "plan_field", "navigation_ocp",
           "polyline_guess", "plan_margin"]


@dataclasses.dataclass(frozen=True, eq=False)
class NavigationPlan:
    """A planned (and, when ``verified``, full-model verified) navigation.

    Attributes
    ----------
    success : bool
        Planned and verified (or planned, when verification was not asked for).
    message : str
    verified : bool
    T : float
        Duration (units ``t_c``).
    t : ndarray (N + 1,)
        Interval boundaries.
    axis : ndarray (N, 3)
        The axis at the start of each control interval (``axis_nodes`` has the ``N + 1``
        nodes of the path).
    omega : ndarray (N, 3)
        The axis' angular velocity on each interval.
    x_plan : ndarray (N + 1, 3)
        The reduced model's positions at the boundaries.
    start, target : ndarray (3,)
    tol : float
    q0 : ndarray (4,)
        The body's start orientation in the lab frame (``q4`` scalar).
    model : ReducedModel
    polyline : Polyline
        The taut clearance-keeping polyline (the lower bound's length).
    T_lower : float
        ``(length - tol) / v_ax``: no path reaches the target faster.
    verification : Verification or None
    stats : dict
        Timings (``plan_seconds``: everything before the verification; ``ocp_seconds``),
        iterations, attempts.
    obstacles : Obstacles
    baseline : PursuitRun or None
        Pure pursuit of the shortest graph polyline (``baseline=True``).
    flow, wall : object or None
        The ambient flow the plan carries (:mod:`symswim.environment`) and the wall of its
        verification.
    """

    success: bool
    message: str
    verified: bool
    T: float
    t: np.ndarray
    axis: np.ndarray
    axis_nodes: np.ndarray
    omega: np.ndarray
    x_plan: np.ndarray
    start: np.ndarray
    target: np.ndarray
    tol: float
    q0: np.ndarray
    model: ReducedModel | None
    polyline: Polyline | None
    T_lower: float
    verification: Verification | None
    stats: dict
    obstacles: Obstacles | None = None
    baseline: PursuitRun | None = None
    flow: object = None
    wall: object = None

    @property
    def field(self) -> MovingAxisField:
        """The planned field (what the verification simulates and the export samples)."""
        return plan_field(self.t, self.axis_nodes, self.model)

    def as_dict(self) -> dict:
        v = self.verification
        N = len(self.axis)
        return {"success": self.success, "message": self.message, "verified": self.verified,
                "T": self.T, "t": self.t.tolist(), "axis": self.axis.tolist(),
                "omega": self.omega.tolist(),
                "Ma": [self.model.Ma] * N if self.model else [],
                "cos_psi": [self.model.cos_psi] * N if self.model else [],
                "x_plan": self.x_plan.tolist(), "start": self.start.tolist(),
                "target": self.target.tolist(), "tol": self.tol, "q0": self.q0.tolist(),
                "x_final": (v.x_final if v is not None else self.x_plan[-1]).tolist()
                if len(self.x_plan) else None,
                "min_clearance": v.min_clearance if v is not None else None,
                "T_lower": self.T_lower,
                "T_over_lower": self.T / self.T_lower if self.T_lower > 0 else None,
                "path_length": self.polyline.length if self.polyline else None,
                "model": self.model.as_dict() if self.model else None,
                "verification": v.as_dict() if v is not None else None, "stats": self.stats,
                "baseline_T": self.baseline.T if self.baseline is not None and
                self.baseline.success else None,
                "baseline": self.baseline.as_dict() if self.baseline is not None else None}


def axis_nodes(n0, omega, dt: float) -> np.ndarray:
    """The axis at the interval boundaries for piecewise-constant ``omega (N, 3)`` (each
    projected perpendicular to the axis at its interval's start), ``(N + 1, 3)``.

    Examples
    --------
    >>> axis_nodes([0, 0, 1.0], [[0.01, 0, 0]], math.pi / 2 / 0.01).round(9).tolist()
    [[0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
    """
    n = np.asarray(n0, dtype=float) / np.linalg.norm(n0)
    out = [n]
    for om in np.atleast_2d(omega):
        om = om - (om @ n) * n
        W = float(np.linalg.norm(om))
        n = n if W == 0 else rotation_about(om / W, W * dt) @ n
        n = n / np.linalg.norm(n)
        out.append(n)
    return np.array(out)


def plan_field(t, nodes, model: ReducedModel) -> MovingAxisField:
    """The moving-axis field of a plan: the great-circle axis path through ``nodes`` at the
    times ``t`` from the model's axis frame (:meth:`ReducedModel.axis_frame`), driven at the
    model's ``(Ma, cos psi)``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> m = reduced_model(load_swimmer("A"), Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0))
    >>> f = plan_field([0.0, 10.0], [[0, 0, 1.0], [0, 0, 1.0]], m)
    >>> f.axis.axis(5.0).tolist()
    [0.0, 0.0, 1.0]
    """
    nodes = np.asarray(nodes, float)
    return MovingAxisField(AxisPath(t=np.asarray(t, float), axes=nodes,
                                    frame0=model.axis_frame(nodes[0])),
                           Ma=model.Ma, cos_psi=model.cos_psi)


def _point(v, what):
    try:
        a = np.asarray(v, dtype=float).reshape(-1) if v is not None else None
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"the {what} must be 3 finite numbers, got {v!r}")
    return a


def _check_inputs(start, target, tol, obstacles, axis0):
    start, target = _point(start, "start"), _point(target, "target")
    if isinstance(tol, bool) or not (isinstance(tol, (int, float)) and math.isfinite(tol)
                                     and tol > 0):
        raise InputError(f"the tolerance must be positive and finite, got {tol!r}")
    obstacles = Obstacles() if obstacles is None else obstacles
    if not isinstance(obstacles, Obstacles):
        raise InputError(f"obstacles must be an Obstacles, got {type(obstacles).__name__}")
    obstacles.check_point(start, "start")
    obstacles.check_point(target, "target")
    if np.linalg.norm(target - start) <= tol:
        raise InputError("the start already lies within the tolerance of the target")
    if axis0 is not None:
        axis0 = _point(axis0, "start axis")
        if np.linalg.norm(axis0) == 0:
            raise InputError("the start axis must not be zero")
        axis0 = axis0 / np.linalg.norm(axis0)
    return start, target, float(tol), obstacles, axis0


def polyline_guess(ocp, poly: Polyline, model, N, T0, scale) -> np.ndarray:
    """Primal guess of :func:`navigation_ocp` along the polyline ``poly`` at speed ``v_ax`` in
    the duration ``T0`` (its scale ``T_ref``), the axis along it (the model's
    :meth:`~ReducedModel.guess_axes` of its tangent), the turning rate that follows its
    bends.

    Examples
    --------
    See :func:`navigation_ocp`.
    """
    t = ocp.times([T0])
    s = np.linspace(0.0, poly.length, 400)
    P = poly.resample(400)
    x = np.stack([np.interp(t / T0 * poly.length, s, P[:, i]) for i in range(3)])
    tan = np.gradient(P, axis=0)
    tan /= np.maximum(np.linalg.norm(tan, axis=1, keepdims=True), 1e-300)
    tan = model.guess_axes(tan, P)
    n = np.stack([np.interp(t / T0 * poly.length, s, tan[:, i]) for i in range(3)])
    n /= np.linalg.norm(n, axis=0, keepdims=True)
    tb = np.linspace(0.0, T0, N + 1)
    nb = np.stack([np.interp(tb / T0 * poly.length, s, tan[:, i]) for i in range(3)], axis=1)
    om = np.cross(nb[:-1], nb[1:]) / (T0 / N)
    om = np.clip(om / model.W_safe, -0.9, 0.9)
    return ocp.guess(durations=[1.0], u=[om], states=[np.vstack([x / scale, n])])


def navigation_ocp(model, obstacles, target, N, tol, T_ref, scale, extra, *,
                   duration_bounds=(0.2, 10.0), flow=None, floor_z=None):
    """The minimum-time OCP on the reduced model (module docstring), built once and solved
    from any start (:meth:`symswim.ocp.OCP.bounds` ``x0``); ``extra`` is the margin ``m`` kept
    on the clearance and the target's tolerance, ``scale`` the position scale, and the
    duration lies in ``duration_bounds`` times ``T_ref``; a ``flow``'s ``lab_velocity(x)`` is
    added to the reduced model's velocity; ``floor_z`` is a lowest lab height of the reference
    point (a path constraint; the plan along a floor). The control's bounds are the model's
    ``u_bounds`` (a turn about the floor's normal only, along a floor).

    Examples
    --------
    Three body lengths straight ahead, solved from the polyline's guess:

    >>> from symswim import load_swimmer
    >>> m = reduced_model(load_swimmer("A"), Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0))
    >>> poly = Polyline(True, "straight", np.array([[0.0, 0, 0], [3.0, 0, 0]]), 3.0)
    >>> T_ref = poly.length / m.v_ax
    >>> ocp = navigation_ocp(m, Obstacles(), [3.0, 0, 0], 10, 0.1, T_ref, 1.0, 0.0)
    >>> lbw, ubw = ocp.bounds(x0=[[0.0, 0, 0, 1.0, 0, 0]])
    >>> sol = ocp.solve(polyline_guess(ocp, poly, m, 10, T_ref, 1.0), lbw=lbw, ubw=ubw)
    >>> T = float(ocp.layout.get(sol.w, "durations")[0]) * T_ref
    >>> sol.success, round(T * m.v_ax, 3)
    (True, 2.9)
    """
    W = model.W_safe
    b = OCPBuilder([Phase(N=N, bounds=tuple(duration_bounds), scale=T_ref)], nu=3,
                   u_bounds=model.u_bounds, u_scale=[W] * 3, symbolic="SX")
    st = b.add_system(model.casadi_rhs(flow=flow), nx=6, scale=[scale] * 3 + [1.0] * 3)
    r_end = tol - min(0.5 * tol, extra)
    b.add_constraint(ca.sumsqr(st.final[:3] - ca.DM(target)) / r_end ** 2, -ca.inf, 1.0)
    s = ca.SX.sym("s", 6)
    U = b.controls(0) / W                              # (3, N), scaled
    starts = st.X[3:6, [k * b.colloc.n_points for k in range(N)]]
    # Omega . n = 0 at each interval's start only (at its end too would be a near-duplicate
    # of the next one and of the rotation's invariant: a degenerate constraint set)
    b.add_constraint(ca.sum1(U * starts), 0.0, 0.0)
    b.add_constraint(ca.sum1(U * U), -ca.inf, 1.0)
    c = obstacles.clearance + extra
    if obstacles.spheres or obstacles.cylinders:
        rows = len(obstacles.spheres) + len(obstacles.cylinders)
        b.add_path_constraint(ca.Function("clear", [s], [obstacles.casadi_clearances(s[:3])]),
                              np.full(rows, c), np.full(rows, np.inf))
    if obstacles.box is not None:
        b.add_path_constraint(ca.Function("box", [s], [s[:3]]),
                              np.asarray(obstacles.box.lower) + c,
                              np.asarray(obstacles.box.upper) - c)
    if floor_z is not None:
        b.add_path_constraint(ca.Function("floor", [s], [s[2]]), [float(floor_z)], [np.inf])
    smooth = ca.sumsqr(U[:, 1:] - U[:, :-1]) if N > 1 else 0
    b.minimise(b.duration() / T_ref + 1e-4 * smooth)
    return b.build(name="navigation")


def _solve(model, obstacles, start, target, axis0, poly, N, tol, extra, flow):
    """One OCP solve; returns ``(NLPSolve, T, omega)``."""
    T_ref = poly.length / model.v_ax
    scale = max(1.0, poly.length / 10.0)
    floor_z = model.lowest_z(obstacles.clearance + extra) if isinstance(model, FloorModel) \
        else None
    ocp = navigation_ocp(model, obstacles, target, N, tol, T_ref, scale, extra, flow=flow,
                         floor_z=floor_z)
    lbw, ubw = ocp.bounds(x0=[np.concatenate([start / scale, axis0])])
    sol = ocp.solve(polyline_guess(ocp, poly, model, N, T_ref, scale), lbw=lbw, ubw=ubw,
                    kind="default")
    T = float(ocp.layout.get(sol.w, "durations")[0]) * T_ref
    omega = ocp.layout.get(sol.w, "u0") * model.W_safe
    return sol, T, omega


def plan_navigation(swimmer, *, start, target, obstacles: Obstacles | None = None,
                    tol: float, turn_rate_max: float | None = None,
                    Ma_bounds=(0.0, math.inf), cos_psi_bounds=(-1.0, 1.0), axis0=None,
                    N: int = 60, deflection: float = math.radians(10.0), margin: float = 0.0,
                    verify: bool = True, refinements: int = 2, samples: int = 200,
                    model: ReducedModel | None = None, baseline: bool = False,
                    flow=None, wall=None, wall_Ma_fraction: float = 0.8) -> NavigationPlan:
    """Plan a minimum-time navigation from ``start`` to within ``tol`` of ``target``
    (module docstring) and verify it on the full model.

    Parameters
    ----------
    swimmer : Swimmer
    start, target : sequence of 3 floats
        Lab positions (body lengths).
    obstacles : Obstacles, optional
    tol : float
        The target's tolerance (> 0).
    turn_rate_max : float, optional
        A cap on the axis' turning rate (``1/t_c``); the safe rate of ``deflection`` is used
        when it is smaller.
    Ma_bounds, cos_psi_bounds : (float, float)
        The driving: the fastest stable setting within them (``optimal_driving``).
    axis0 : sequence of 3 floats, optional
        The start axis (default along the first leg of the polyline); the swimmer starts
        on its branch's equilibrium for it.
    N : int
        Control intervals.
    deflection : float
        The deflection [rad] that sets the safe turning rate.
    margin : float
        Stability margin of the driving.
    verify : bool
        Simulate the full model (else ``verified`` is False and ``success`` means planned).
    refinements : int
        Re-plans after a failed verification.
    samples : int
        Graph points per sphere of the polyline.
    model : ReducedModel, optional
        Reuse a reduced model (its driving and safe rate).
    baseline : bool
        Also run pure pursuit (:func:`~symswim.navigation.pursuit.pure_pursuit`) of the
        shortest graph polyline from the same start on the full model.
    flow : object, optional
        An ambient flow (:mod:`symswim.environment`: ``lab_velocity(x)`` on numpy and CasADi
        vectors, ``body_rates(x, R, t)``): the reduced model is carried by
        ``lab_velocity(x)``, the verification simulates the full model in the flow. ``T_lower``
        ignores it.
    wall : symswim.fluid.floor.Floor, optional
        A no-slip floor: the plan is made *along* it (``docs/navigation.md``, "Along a
        floor"): on the wall-aware reduced model of :mod:`symswim.navigation.floor` (its map
        measured once on the full model, minutes, and cached), the axis kept parallel to the
        floor, the box's floor replaced by the wall (the lowest point kept the clearance plus
        the margin above it), and verified on the full model with the wall's hydrodynamics.
        ``model`` may be a :class:`~symswim.navigation.floor.FloorModel` (reused) or a
        :class:`ReducedModel` (its driving used).
    wall_Ma_fraction : float
        With a wall and no ``model``: ``Ma`` is capped at this fraction of the free fastest
        stable driving (the free step-out; measured: swimmer A steps out near a floor at the
        free step-out rate, and follows a periodic response at 0.78 of it).

    Returns
    -------
    NavigationPlan

    Examples
    --------
    Three body lengths around a sphere of radius 0.6 on the straight line:

    >>> from symswim import load_swimmer
    >>> from symswim.navigation.obstacles import Sphere
    >>> A = load_swimmer("A")
    >>> obs = Obstacles(spheres=(Sphere((1.5, 0.0, 0.0), 0.6),), clearance=0.1)
    >>> p = plan_navigation(A, start=[0, 0, 0], target=[3, 0, 0], obstacles=obs, tol=0.1,
    ...                     Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0), N=30)
    >>> p.success, p.verified, 1.0 < p.T / p.T_lower < 1.2
    (True, True, True)
    """
    t0 = time.perf_counter()
    start, target, tol, obstacles, axis0 = _check_inputs(start, target, tol, obstacles, axis0)
    model, obstacles = _planning_model(swimmer, model, wall, obstacles, start, axis0, N, dict(
        Ma_bounds=Ma_bounds, cos_psi_bounds=cos_psi_bounds, deflection=deflection,
        margin=margin, turn_rate_max=turn_rate_max), wall_Ma_fraction)
    graph = shortest_polyline(obstacles, start, target, samples=samples)
    if not graph.success:
        return _failed(graph.message, start, target, tol, model, obstacles, t0)
    taut = refine_polyline(obstacles, graph)
    guide = refine_polyline(dataclasses.replace(obstacles,
                                                clearance=obstacles.clearance + 0.3 * tol),
                            graph) if not obstacles.empty else taut
    if axis0 is None:
        axis0 = _first_leg(taut, horizontal=isinstance(model, FloorModel))
    plan = _plan_loop(swimmer, model, obstacles, start, target, axis0, taut, guide, int(N),
                      tol, verify, int(refinements), t0, dict(flow=flow, wall=wall))
    if not baseline:
        return plan
    run = pure_pursuit(swimmer, getattr(plan.model, "base", plan.model), graph.points[1:],
                       start=start, axis0=axis0, tol=tol, obstacles=obstacles, flow=flow,
                       wall=wall)
    return dataclasses.replace(plan, baseline=run)


def _planning_model(swimmer, model, wall, obstacles, start, axis0, N, options, fraction):
    """The checked ``N`` and turning rate, and the planning model (built from ``options``
    when not given; along a floor with ``wall``: :func:`_along_floor`, which also replaces the
    box's floor) with the obstacles it plans among."""
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 2:
        raise InputError(f"N must be an integer >= 2, got {N!r}")
    if wall is not None:
        model, obstacles = _along_floor(swimmer, wall, model, obstacles, start, axis0,
                                        fraction, options)
    elif model is None:
        model = reduced_model(swimmer, **options)
    rate = options["turn_rate_max"]
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise InputError(f"the turning rate must be positive and finite, got {rate!r}")
    return model, obstacles


def _first_leg(poly, *, horizontal=False):
    d = poly.points[min(2, len(poly.points) - 1)] - poly.points[0]
    if horizontal:
        d = d * [1.0, 1.0, 0.0]
        if np.linalg.norm(d) < 1e-9:
            raise InputError("along a floor the path's first leg must not be vertical (give "
                             "a horizontal --axis0)")
    return d / np.linalg.norm(d)


def _along_floor(swimmer, wall, model, obstacles, start, axis0, fraction, options):
    """The wall-aware model and the obstacles with the box's floor replaced by the wall
    (:func:`plan_navigation`, ``wall``); checks the start axis and height."""
    if not isinstance(model, FloorModel):
        model = floor_model(swimmer, wall, model, wall_Ma_fraction=fraction, options=options)
    if axis0 is not None and abs(float(axis0[2])) > 1e-9:
        raise InputError("along a floor the start axis must be parallel to it (its z "
                         "component zero)")
    lowest = model.lowest_z(obstacles.clearance)
    if float(start[2]) < lowest:
        raise InputError(f"the start (z = {float(start[2]):.4g}) lies below the lowest height "
                         f"the plan along the floor may use (z = {lowest:.4g})")
    if obstacles.box is not None:
        lower = tuple(obstacles.box.lower[:2]) + (-math.inf,)
        obstacles = dataclasses.replace(obstacles, box=Box(lower, tuple(obstacles.box.upper)))
    return model, obstacles


def _plan_loop(swimmer, model, obstacles, start, target, axis0, taut, guide, N, tol, verify,
               refinements, t0, env):
    """Plan, verify, refine (module docstring); ``env``: the ``flow`` and the ``wall``."""
    T_lower = max(taut.length - tol, 0.0) / model.v_ax
    attempts, extra = [], plan_margin(model)
    for k in range(refinements + 1):
        sol, T, omega = _solve(model, obstacles, start, target, axis0, guide, N, tol, extra,
                               env["flow"])
        plan_s = time.perf_counter() - t0
        tb = np.linspace(0.0, T, N + 1)
        nodes = axis_nodes(axis0, omega, T / N)
        x_plan = model.propagate(start, axis0, omega, T / N, flow=env["flow"])
        field = plan_field(tb, nodes, model)
        q0 = lab_orientation(model.reference(start), field)
        ver = verify_field(swimmer, field, model.equilibrium, start=start, target=target, T=T,
                           tol=tol, obstacles=obstacles, reference=model.reference, **env) \
            if verify and sol.success else None
        attempts.append({"N": N, "W_safe": model.W_safe, "margin": extra,
                         "ipopt": sol.message, "T": T,
                         "plan_seconds": plan_s, "ocp_seconds": sol.seconds,
                         "iterations": sol.iterations,
                         "verification": None if ver is None else ver.message})
        ok = sol.success and (ver is None or ver.success)
        if ok or not sol.success or k == refinements:
            break
        model = model.with_rate(0.7 * model.W_safe)
        N, extra = int(math.ceil(1.5 * N)), 2.0 * extra
    msg = f"Ipopt: {sol.message}" + ("" if ver is None else f"; {ver.message}")
    stats = dict(attempts[-1], attempts=attempts, total_seconds=time.perf_counter() - t0)
    return NavigationPlan(ok, msg, ver is not None and ver.success, T, tb, nodes[:-1], nodes,
                          omega, x_plan, start, target, tol, q0, model, taut, T_lower, ver,
                          stats, obstacles, flow=env["flow"], wall=env["wall"])


def plan_margin(model: ReducedModel) -> float:
    """``m = 2 (e + r)``: twice the transient estimate ``e`` plus the radius ``r`` of the helix
    the reference point runs on about its mean path (the reduced model follows the mean).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> m = reduced_model(load_swimmer("A"), Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0))
    >>> round(plan_margin(m), 4)
    0.0665
    """
    return 2.0 * (model.transient + float(model.equilibrium.radius))


def _failed(message, start, target, tol, model, obstacles, t0):
    z = np.zeros((0, 3))
    return NavigationPlan(False, message, False, math.nan, np.zeros(0), z, z, z, z, start,
                          target, tol, np.array([0.0, 0.0, 0.0, 1.0]), model, None, math.nan,
                          None, {"total_seconds": time.perf_counter() - t0}, obstacles)

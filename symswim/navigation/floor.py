"""The wall-aware reduced model: a swimmer driven along a no-slip floor (issue 30 item 4).

Why a new reduced model
-----------------------
Near a floor with the field's axis ``n`` parallel to it there is no relative equilibrium: the
wall's mobility depends on the body's orientation relative to the wall, which the rotating
field turns through once per field period ``2 pi / Ma``. What the swimmer settles to is a
*periodic response*: after a transient (about one field turn for swimmer A) the pose repeats
every period up to a rigid displacement and a slow change of height. Its mean velocity over a
period, in the axis frame ``(n, e_z x n, e_z)`` (along the axis, sideways along the floor,
up), is

    V(H, Omega) = V0(H) + Omega V1(H) + Omega^2 V2(H),

a function of the height ``H`` of the reference point above the floor, of the axis' turning
rate ``Omega`` about the floor's normal, and of the driving ``(Ma, cos psi)`` (fixed for a
plan). By the symmetry of a horizontal floor (rotations about its normal) ``V`` does not
depend on the axis' azimuth, provided the field's phase relative to the wall is the same: the
axis frame ``F = [u w n]`` of every plan along the floor is a rotation about ``e_z`` of the one
measured (:meth:`FloorModel.axis_frame`), so the symmetry is exact (the table is in body
axes).

The averaging
-------------
The plan's controls change on intervals of ``T / N`` (hundreds to thousands of ``t_c``) and
the height changes by ``|V_z| << v_ax`` per ``t_c``, while the response settles within a
field period of ``2 pi / Ma`` (190-240 ``t_c`` here). Over one period the swimmer moves by
``2 pi v_ax / Ma`` (about 0.2 l for A), on which scale the mobility changes little, so the
motion is that of a fast periodic oscillation superposed on a slow drift, and averaging over
the fast phase (Krylov-Bogoliubov) gives the drift to first order in the ratio of the period
to the slow time scales; what it neglects, the oscillation about the mean path (its radius,
like the helix of free swimming) and the transient when ``Omega`` changes, is in the plan's
margin and is measured by the full simulation of the verification.

The model
---------
State ``(x, n)`` with ``n`` horizontal, control ``Omega`` about ``e_z``:

    dn/dt = Omega e_z x n,
    dx/dt = V_a(H, Omega) n + V_s(H, Omega) e_z x n + V_z(H, Omega) e_z,    H = x_3 - Z.

``V0, V1, V2`` are measured (:func:`measure_floor_map`) at heights ``H_i`` for the rates
``-W, 0, +W`` (``W`` the free model's safe rate) on the full model with the floor's mobility
table and repulsion: mean velocity over the last of ``turns`` field turns. Each component is
interpolated in ``log(H - c)`` (``c`` the mean contact offset: ``H - c`` is the mean gap) by a
cubic B-spline (the same CasADi function for the OCP and for numpy), and held at the end
values outside the measured heights. For a neutrally buoyant swimmer ``V_z`` is small: for
swimmer A at the planner's driving it is positive below a mean gap of about 0.37 l (the
repulsion and the wall's lift) and slightly negative above (up to 0.007 free speeds), so A is
drawn slowly to that gap (``docs/navigation.md`` section 9); a heavy swimmer would settle at
the height where its weight balances the repulsion (the loads would then enter the
measurement: not done yet).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time

import casadi as ca
import numpy as np

from ..dynamics import quaternion_distance
from ..errors import InputError, SolverError
from ..files import save_npz
from ..fluid.floor import Floor, cached_path
from ..linalg import quat_to_rot
from ..progress import scaled
from .field import AxisPath, MovingAxisField, default_frame, rz
from .model import MovingAxisModel, field_orientation, lab_orientation, simulate_moving_axis
from .reduced import ReducedModel, propagate_axis, reduced_model

__all__ = ["FloorMap", "FloorModel", "measure_floor_map", "cached_floor_map", "floor_model",
           "floor_map_from_runs", "FLOOR_GAPS", "mean_axis_velocity"]

#: Mean gaps (units of l) at which :func:`measure_floor_map` measures by default
FLOOR_GAPS = (0.12, 0.2, 0.3, 0.45, 0.7, 1.1, 1.8, 3.0, 5.0)
_EZ = np.array([0.0, 0.0, 1.0])
_MAP_VERSION = 1


@dataclasses.dataclass(frozen=True, eq=False)
class FloorMap:
    """The periodic response's mean velocity along the floor (module docstring), measured.

    Attributes
    ----------
    success : bool
    message : str
    Ma, cos_psi : float
        The driving.
    rates : ndarray (3,)
        The turning rates ``(-W, 0, W)`` about the floor's normal.
    heights : ndarray (n,)
        Mean heights of the reference point over the last turn at rate 0 (increasing).
    velocities : ndarray (n, 3, 3)
        ``[height, rate, (along, sideways, up)]`` mean velocities (``l / t_c``), the rates
        ``-W, +W`` interpolated onto the rate-0 heights.
    offset, low_offset : float
        ``c``: mean of ``H - mean gap``; the largest ``H - smallest gap`` over a turn (the
        lowest point's excursion below the mean).
    quaternions : ndarray (n, 4)
        The field-frame orientation ``Q = R^T G`` at the end of the last turn at rate 0.
    settling : ndarray (n, 3)
        ``|V(last turn) - V(turn before)|``, per rate: the averaging's transient error.
    period_distance : ndarray (n,)
        Quaternion distance of ``Q`` between the last two periods at rate 0 (small: a periodic
        response; large: not synchronous).
    stats : dict
        ``seconds``, ``runs``, ``turns``, ``v_free``.

    Examples
    --------
    See :func:`floor_map_from_runs` and :func:`measure_floor_map`.
    """

    success: bool
    message: str
    Ma: float
    cos_psi: float
    rates: np.ndarray
    heights: np.ndarray
    velocities: np.ndarray
    offset: float
    low_offset: float
    quaternions: np.ndarray
    settling: np.ndarray
    period_distance: np.ndarray
    stats: dict

    def coefficients(self) -> np.ndarray:
        """``(V0, V1, V2)`` at the heights, ``(n, 3, 3)`` ``[height, order, component]``:
        the quadratic in ``Omega`` through the three rates."""
        W = float(self.rates[2])
        vm, v0, vp = (self.velocities[:, k] for k in range(3))
        return np.stack([v0, (vp - vm) / (2 * W), (vp + vm - 2 * v0) / (2 * W * W)], axis=1)

    def as_dict(self) -> dict:
        """JSON-ready dictionary."""
        return {"success": self.success, "message": self.message, "Ma": self.Ma,
                "cos_psi": self.cos_psi, "rates": self.rates.tolist(),
                "heights": self.heights.tolist(), "velocities": self.velocities.tolist(),
                "offset": self.offset, "low_offset": self.low_offset,
                "quaternions": self.quaternions.tolist(), "settling": self.settling.tolist(),
                "period_distance": self.period_distance.tolist(), "stats": dict(self.stats)}


def mean_axis_velocity(model: MovingAxisModel, run, field: MovingAxisField, t0: float,
                       t1: float) -> np.ndarray:
    """The mean velocity of ``run`` over ``[t0, t1]`` (its outputs there equally spaced), in
    the axis frame ``(n, e_z x n, e_z)``: the model's ``dx/dt`` at the outputs projected on
    the frame at each, averaged by the trapezoidal rule (spectrally accurate for a periodic
    response over a period).

    Examples
    --------
    In free space along a fixed horizontal axis: the equilibrium's speed along it:

    >>> from symswim import load_swimmer, solve
    >>> A = load_swimmer("A")
    >>> eq = solve(A, Ma=0.026, cos_psi=0.0).stable[1]
    >>> f = MovingAxisField(AxisPath.fixed((1.0, 0, 0)), Ma=0.026, cos_psi=0.0)
    >>> T = 2 * math.pi / 0.026
    >>> r = simulate_moving_axis(A, f, t_end=T, q0=lab_orientation(eq.quaternion, f),
    ...                          t_eval=np.linspace(0, T, 33))
    >>> v = mean_axis_velocity(MovingAxisModel(A), r, f, 0.0, T)
    >>> bool(abs(v[0] / eq.v_ax - 1) < 1e-6 and np.abs(v[1:]).max() < 1e-6 * eq.v_ax)
    True
    """
    k = (run.t >= t0 - 1e-9) & (run.t <= t1 + 1e-9)
    vs = []
    for t, x, q in zip(run.t[k], run.x[k], run.q[k]):
        n = field.axis.axis(t)
        dx = model.rhs(float(t), np.concatenate([x, q]), field)[:3]
        vs.append([dx @ n, dx @ np.cross(_EZ, n), dx[2]])
    vs = np.array(vs)
    return (vs[1:].sum(axis=0) + vs[:-1].sum(axis=0)) / (2 * (len(vs) - 1))


def _one_run(model, eq, H, rate, turns):
    """One measurement: the axis along ``e_x`` turning at ``rate`` about ``e_z``, the swimmer
    started at height ``H`` on the free branch's equilibrium; returns a dict of the last two
    turns (mean velocities, heights, gaps, quaternions)."""
    Ma = float(eq.Ma)
    T = 2 * math.pi / Ma
    t_end = turns * T
    path = AxisPath.turning(n0=(1.0, 0, 0), about=_EZ, rate=rate, t_end=t_end,
                            frame0=default_frame((1.0, 0, 0))) if rate else \
        AxisPath.fixed((1.0, 0, 0))
    field = MovingAxisField(path, Ma=Ma, cos_psi=float(eq.cos_psi))
    q0 = lab_orientation(eq.quaternion, field)
    t_eval = np.linspace(t_end - 2 * T, t_end, 129)
    run = simulate_moving_axis(model, field, t_end=t_end, q0=q0, x0=[0.0, 0.0, H],
                               t_eval=t_eval, rtol=1e-7, atol=1e-10)
    if not run.success:
        raise SolverError(f"the floor map's run at H = {H:.4g} failed: {run.message}")
    last = run.t >= t_end - T - 1e-9
    wall = model.environment.wall
    gaps = np.array([wall.gap(x, quat_to_rot(q)) for x, q in zip(run.x[last], run.q[last])])
    Hs = run.x[last, 2] - wall.z
    Qa, Qb = (field_orientation(run.q[i], field, run.t[i]) for i in (-65, -1))
    return {"v": mean_axis_velocity(model, run, field, t_end - T, t_end),
            "v_prev": mean_axis_velocity(model, run, field, t_end - 2 * T, t_end - T),
            "H": float(Hs[:-1].mean()), "gap": float(gaps[:-1].mean()),
            "low": float((Hs - gaps).max()), "q": Qb,
            "period_distance": float(quaternion_distance(np.array([Qa]), Qb)[0])}


def floor_map_from_runs(runs, rates, Ma, cos_psi, stats) -> FloorMap:
    """Assemble a :class:`FloorMap` from the runs ``runs[i][r]`` (height ``i``, rate ``r``:
    dicts ``v, v_prev, H, gap, low, q, period_distance`` of one measurement each): the rates
    ``-W, +W`` interpolated in ``log(H - c)`` onto the rate-0 heights.

    Examples
    --------
    Three heights where nothing depends on the height or the rate:

    >>> r = {"v": np.array([1.0, 0, 0]), "v_prev": np.array([1.0, 0, 0]), "low": 0.6,
    ...      "q": np.array([0, 0, 0, 1.0]), "period_distance": 0.0}
    >>> runs = [[dict(r, H=H + 0.01 * k, gap=H + 0.01 * k - 0.5) for k in (-1, 0, 1)]
    ...         for H in (1.0, 2.0, 3.0)]
    >>> m = floor_map_from_runs(runs, (-0.1, 0.0, 0.1), 0.02, 0.0, {})
    >>> m.heights.tolist(), m.coefficients()[1].round(12).tolist()
    ([1.0, 2.0, 3.0], [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    """
    mid = [row[1] for row in runs]
    H = np.array([m["H"] for m in mid])
    c = float(np.mean([m["H"] - m["gap"] for m in mid]))
    order = np.argsort(H)
    runs, H = [runs[i] for i in order], H[order]
    vel = np.empty((len(H), 3, 3))
    for r in range(3):
        Hr = np.array([row[r]["H"] for row in runs])
        V = np.array([row[r]["v"] for row in runs])
        lg = np.log(np.maximum(Hr - c, 1e-6))
        for j in range(3):
            vel[:, r, j] = np.interp(np.log(H - c), lg, V[:, j]) if r != 1 else V[:, j]
    settle = np.array([[np.linalg.norm(np.asarray(x["v"]) - x["v_prev"]) for x in row]
                       for row in runs])
    pdist = np.array([row[1]["period_distance"] for row in runs])
    return FloorMap(True, f"{len(H)} heights x 3 rates", float(Ma), float(cos_psi),
                    np.asarray(rates, float), H, vel, c,
                    float(max(x["low"] for row in runs for x in row)),
                    np.array([row[1]["q"] for row in runs]), settle, pdist, dict(stats))


def measure_floor_map(swimmer, floor, equilibrium, *, rate: float, gaps=FLOOR_GAPS,
                      turns: int = 3, progress=None) -> FloorMap:
    """Measure the periodic response's mean velocity along ``floor`` (module docstring) on the
    full model: swimmer on ``equilibrium``'s driving, axis horizontal, at the mean ``gaps``
    (approximately: the start height is the gap plus the start pose's contact height) and the
    rates ``-rate, 0, rate``; ``3 len(gaps)`` runs of ``turns`` field turns.

    Parameters
    ----------
    swimmer : Swimmer
    floor : symswim.fluid.floor.Floor
    equilibrium : symswim.equilibria.Equilibrium
        The free branch to start from (its driving is the map's).
    rate : float
        The turning rate ``W`` (> 0).
    gaps : sequence of float
        At least 4, increasing.
    turns : int
        Field turns per run (>= 2); the mean is over the last.
    progress : optional
        :mod:`symswim.progress` protocol (``None``: silent), advanced by its whole total over
        the runs.

    Returns
    -------
    FloorMap

    Raises
    ------
    SolverError
        At some height the response is not synchronous (the quaternion at successive periods
        differs by more than 0.2; lower ``Ma``).

    Examples
    --------
    A few minutes for swimmer A (``bench/bench_navigation_floor.py``); the rate is checked
    first:

    >>> measure_floor_map(None, None, None, rate=0.0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: the floor map's turning rate must be > 0 and finite, got 0.0
    """
    gaps = _check_map_options(rate, gaps, turns)
    t0 = time.perf_counter()
    model = MovingAxisModel(swimmer, wall=floor)
    R0 = quat_to_rot(lab_orientation(equilibrium.quaternion, MovingAxisField(
        AxisPath.fixed((1.0, 0, 0)), Ma=float(equilibrium.Ma), cos_psi=0.0)))
    Hc = 1.0 - floor.gap([0.0, 0.0, floor.z + 1.0], R0)
    runs, step = [], scaled(progress, units=3 * len(gaps))
    for g in gaps:
        row = []
        for r in (-rate, 0.0, rate):
            row.append(_one_run(model, equilibrium, Hc + g, r, int(turns)))
            step.advance()
        if row[1]["period_distance"] > 0.2:
            raise SolverError(f"no synchronous response along the floor at a gap of {g:.3g} l "
                              f"(Ma = {equilibrium.Ma:.4g}: the orientation moves by "
                              f"{row[1]['period_distance']:.3g} per period); lower Ma")
        runs.append(row)
    stats = {"seconds": time.perf_counter() - t0, "runs": 3 * len(gaps), "turns": int(turns),
             "v_free": float(equilibrium.v_ax), "gaps": [float(g) for g in gaps]}
    return floor_map_from_runs(runs, (-rate, 0.0, rate), equilibrium.Ma, equilibrium.cos_psi,
                               stats)


def _check_map_options(rate, gaps, turns):
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or \
            not (math.isfinite(rate) and rate > 0):
        raise InputError(f"the floor map's turning rate must be > 0 and finite, got {rate!r}")
    g = np.asarray(gaps, dtype=float).reshape(-1)
    if g.size < 4 or not np.all(np.isfinite(g)) or np.any(g <= 0) or np.any(np.diff(g) <= 0):
        raise InputError("the floor map needs at least 4 increasing positive gaps")
    if isinstance(turns, bool) or not isinstance(turns, (int, np.integer)) or turns < 2:
        raise InputError(f"the floor map needs turns >= 2, got {turns!r}")
    return g


def _map_key(swimmer, floor, equilibrium, rate, gaps, turns):
    key = {"M": np.block([[swimmer.M11, swimmer.M12], [swimmer.M12.T, swimmer.M22]]),
           "m": np.asarray(swimmer.magnetisation, float), "Ma": float(equilibrium.Ma),
           "cos_psi": float(equilibrium.cos_psi), "q": np.asarray(equilibrium.quaternion),
           "repulsion": floor.repulsion.as_dict(), "table": dict(floor.table.stats),
           "gaps_table": np.asarray(floor.table.gaps), "rate": float(rate),
           "gaps": [float(g) for g in gaps], "turns": int(turns), "version": _MAP_VERSION}
    text = json.dumps(key, sort_keys=True, default=lambda v: np.round(
        np.asarray(v, float), 12).tolist())
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def cached_floor_map(swimmer, floor, equilibrium, *, rate, gaps=FLOOR_GAPS, turns=3,
                     progress=None) -> FloorMap:
    """:func:`measure_floor_map`, kept on disk next to the floor tables
    (:func:`symswim.fluid.floor.cache_directory`) under a key of the swimmer, the driving,
    the floor's table and repulsion and the options (the floor's height does not enter).

    Returns
    -------
    FloorMap
        ``message`` is ``"read from the cache"`` when it was.

    Examples
    --------
    The options are checked before the cache is looked at:

    >>> cached_floor_map(None, None, None, rate=1e-3, turns=1)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: the floor map needs turns >= 2, got 1
    """
    _check_map_options(rate, gaps, turns)
    key = _map_key(swimmer, floor, equilibrium, rate, gaps, turns)
    path = cached_path(f"floormap-{key}.npz")
    if path.exists():
        with np.load(path, allow_pickle=False) as z:
            d = json.loads(str(z["map"]))
        return FloorMap(True, "read from the cache", d["Ma"], d["cos_psi"],
                        np.array(d["rates"]), np.array(d["heights"]),
                        np.array(d["velocities"]), d["offset"], d["low_offset"],
                        np.array(d["quaternions"]), np.array(d["settling"]),
                        np.array(d["period_distance"]), d["stats"])
    fmap = measure_floor_map(swimmer, floor, equilibrium, rate=rate, gaps=gaps, turns=turns,
                             progress=progress)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_npz(path, map=json.dumps(fmap.as_dict()))
    return fmap


@dataclasses.dataclass(frozen=True, eq=False)
class FloorModel:
    """The planner's reduced model along a floor (module docstring): the axis horizontal,
    the mean velocity of the periodic response at the height.

    Attributes
    ----------
    success : bool
    message : str
    base : ReducedModel
        The free-space model at the same driving (its equilibrium starts the measurement; its
        safe rate ``W_safe``, deflection and transient are the plan's).
    map : FloorMap
    z : float
        The floor's lab height.

    Examples
    --------
    A hand-made map (the same velocity at every height, no drift): the model swims along its
    axis at that speed:

    >>> from symswim import load_swimmer
    >>> from symswim.navigation.reduced import reduced_model
    >>> base = reduced_model(load_swimmer("A"), Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0))
    >>> r = {"v": np.array([1e-3, 0, 0]), "v_prev": np.array([1e-3, 0, 0]), "low": 0.6,
    ...      "q": np.array(base.equilibrium.quaternion), "period_distance": 0.0}
    >>> runs = [[dict(r, H=H, gap=H - 0.5) for _ in range(3)] for H in (1.0, 1.5, 2.0, 3.0)]
    >>> fm = floor_map_from_runs(runs, (-base.W_safe, 0, base.W_safe), base.Ma, 0.0, {})
    >>> m = FloorModel(True, "", base, fm, z=-1.0)
    >>> m.velocity([0, 1.0, 0], [0, 0, 0], [0, 0, 0.5]).round(12).tolist()
    [0.0, 0.001, 0.0]
    >>> m.lowest_z(0.1)
    0.0
    """

    success: bool
    message: str
    base: ReducedModel
    map: FloorMap
    z: float

    def __post_init__(self):
        fm = self.map
        lg = np.log(fm.heights - fm.offset)
        coef = fm.coefficients().reshape(len(lg), 9)
        object.__setattr__(self, "_interp", ca.interpolant("floor_map", "bspline", [lg],
                                                           coef.ravel().tolist()))
        object.__setattr__(self, "_range", (float(lg[0]), float(lg[-1])))

    # -- the free model's quantities the planner reads ------------------------------------
    @property
    def equilibrium(self):
        return self.base.equilibrium

    @property
    def Ma(self) -> float:
        return self.base.Ma

    @property
    def cos_psi(self) -> float:
        return self.base.cos_psi

    @property
    def W_safe(self) -> float:
        return self.base.W_safe

    @property
    def transient(self) -> float:
        return self.base.transient

    @property
    def v_ax(self) -> float:
        """The fastest mean speed along the floor over the measured heights (rate 0): the
        planner's time scale and the lower bound's speed."""
        v = self.map.velocities[:, 1, :2]
        return float(np.linalg.norm(v, axis=1).max())

    @property
    def u_bounds(self):
        """The scaled control's bounds: a turn about the floor's normal only."""
        return [0.0, 0.0, -1.0], [0.0, 0.0, 1.0]

    def lowest_z(self, clearance: float) -> float:
        """The lowest lab height of the reference point a plan may use: the smallest measured
        height, and the lowest point kept ``clearance`` above the floor."""
        return self.z + max(float(self.map.heights[0]), self.map.low_offset + clearance)

    def axis_frame(self, n0) -> np.ndarray:
        """``F0 = [u w n0]`` for a horizontal ``n0``: the measured frame (that of ``e_x``)
        turned about ``e_z``, so that the field's phase relative to the wall is the map's."""
        n0 = np.asarray(n0, float)
        return rz(math.atan2(float(n0[1]), float(n0[0]))) @ default_frame((1.0, 0.0, 0.0))

    def coefficients(self, height):
        """``(V0, V1, V2)`` (3x3, rows) at ``height`` above the floor (numpy or CasADi)."""
        lo, hi = self._range
        if isinstance(height, (ca.SX, ca.MX)):
            xi = ca.fmin(ca.fmax(ca.log(ca.fmax(height - self.map.offset, 1e-9)), lo), hi)
            return ca.reshape(self._interp(xi), 9, 1)
        xi = min(max(math.log(max(float(height) - self.map.offset, 1e-9)), lo), hi)
        return np.asarray(self._interp(xi), float).reshape(3, 3)

    def velocity(self, n, omega, x) -> np.ndarray:
        """``dx/dt`` at ``x`` for the horizontal axis ``n`` turning at ``omega`` (its part
        along ``e_z``)."""
        n = np.asarray(n, float) * [1.0, 1.0, 0.0]
        n = n / np.linalg.norm(n)
        W = float(np.asarray(omega, float)[2])
        c = self.coefficients(float(x[2]) - self.z)
        V = c[0] + W * c[1] + W * W * c[2]
        return V[0] * n + V[1] * np.cross(_EZ, n) + V[2] * _EZ

    def casadi_rhs(self, *, flow=None) -> ca.Function:
        """``f(s, u)`` with ``s = (x, n)``, ``u = Omega`` (along ``e_z``): the OCP's model
        (a ``flow``'s ``lab_velocity(x)`` added)."""
        s, u = ca.SX.sym("s", 6), ca.SX.sym("u", 3)
        nh = ca.vertcat(s[3], s[4], 0) / ca.sqrt(s[3] ** 2 + s[4] ** 2)
        side = ca.vertcat(-nh[1], nh[0], 0)
        c = self.coefficients(s[2] - self.z)
        W = u[2]
        V = [c[3 * 0 + j] + W * c[3 + j] + W * W * c[6 + j] for j in range(3)]
        v = V[0] * nh + V[1] * side + V[2] * ca.DM(_EZ)
        if flow is not None:
            v = v + ca.reshape(flow.lab_velocity(s[:3]), 3, 1)
        return ca.Function("floor_reduced", [s, u], [ca.vertcat(v, ca.cross(u, s[3:6]))])

    def propagate(self, x0, n0, omegas, dt: float, *, substeps: int = 20,
                  flow=None) -> np.ndarray:
        """Positions at the interval ends for piecewise-constant ``omegas (K, 3)`` (their
        ``e_z`` parts; RK4, the axis turned exactly), ``(K + 1, 3)``."""
        def vel(x, n, om):
            v = self.velocity(n, om, x)
            return v if flow is None else v + np.asarray(flow.lab_velocity(x), float)

        omegas = np.atleast_2d(np.asarray(omegas, float)) * [0.0, 0.0, 1.0]
        return propagate_axis(vel, x0, n0, omegas, dt, substeps=substeps)

    def reference(self, x) -> np.ndarray:
        """The periodic response's field-frame orientation at the period (rate 0) at the
        height of ``x``: the measured node nearest in ``log(H - c)``."""
        lg = np.log(self.map.heights - self.map.offset)
        k = int(np.argmin(np.abs(lg - math.log(max(float(x[2]) - self.z - self.map.offset,
                                                      1e-9)))))
        return self.map.quaternions[k]

    def guess_axes(self, tangents, x) -> np.ndarray:
        """Horizontal axes that make the model (rate 0) swim along the horizontal part of the
        unit ``tangents (K, 3)`` at the points ``x (K, 3)``: each turned about ``e_z`` by
        minus the drift angle ``atan2(V_s, V_a)`` at its height."""
        out = []
        for t, p in zip(np.asarray(tangents, float), np.asarray(x, float)):
            th = math.atan2(float(t[1]), float(t[0]))
            V = self.coefficients(float(p[2]) - self.z)[0]
            th -= math.atan2(float(V[1]), float(V[0]))
            out.append([math.cos(th), math.sin(th), 0.0])
        return np.array(out)

    def with_rate(self, W_safe: float) -> FloorModel:
        """The same model with a smaller safe turning rate (the map, measured at the rates
        ``-W, 0, W``, stays an interpolation within it)."""
        if not 0 < W_safe <= float(self.map.rates[2]) * (1 + 1e-12):
            raise InputError(f"the floor model's rate must lie in (0, {self.map.rates[2]:.4g}]")
        return dataclasses.replace(self, base=self.base.with_rate(W_safe))

    def as_dict(self) -> dict:
        return dict(self.base.as_dict(), success=self.success, message=self.message,
                    floor_z=self.z, v_floor=self.v_ax, floor_map=self.map.as_dict())


def floor_model(swimmer, floor, base: ReducedModel | None = None, *,
                wall_Ma_fraction: float = 0.8, options=None, gaps=FLOOR_GAPS, turns: int = 3,
                progress=None) -> FloorModel:
    """The :class:`FloorModel` of ``swimmer`` above ``floor`` at the driving of ``base``: its
    map measured once (:func:`measure_floor_map` at the rate ``base.W_safe``; minutes) and
    kept on disk after.

    Parameters
    ----------
    swimmer : Swimmer
    floor : symswim.fluid.floor.Floor
    base : ReducedModel, optional
        Default :func:`~symswim.navigation.reduced.reduced_model` of ``options`` (its keyword
        arguments, ``Ma_bounds`` among them) with ``Ma`` capped at ``wall_Ma_fraction`` of the
        free fastest stable driving within the bounds (the free step-out: along a floor the
        wall's torques make swimmer A step out there, at 0.78 of it it follows a periodic
        response, ``docs/navigation.md`` section 9).
    wall_Ma_fraction : float
        In ``(0, 1]``.
    options : mapping, optional
    gaps, turns, progress
        Those of :func:`measure_floor_map`.

    Returns
    -------
    FloorModel

    Examples
    --------
    See :func:`symswim.navigation.planner.plan_navigation` (``wall=``) and
    ``bench/bench_navigation_floor.py``; the floor must be a :class:`~symswim.fluid.floor.Floor`:

    >>> floor_model(None, object(), None)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: planning along a wall needs a symswim.fluid.floor.Floor, got object
    """
    if not isinstance(floor, Floor):
        raise InputError(f"planning along a wall needs a symswim.fluid.floor.Floor, got "
                         f"{type(floor).__name__}")
    if base is None:
        base = _capped_model(swimmer, wall_Ma_fraction, dict(options or {}))
    fmap = cached_floor_map(swimmer, floor, base.equilibrium, rate=base.W_safe, gaps=gaps,
                            turns=turns, progress=progress)
    return FloorModel(True, f"along the floor z = {floor.z:g}: {fmap.message}; fastest "
                      f"{_fastest_text(fmap)}", base, fmap, float(floor.z))


def _capped_model(swimmer, fraction, options):
    """The free reduced model at ``Ma`` capped at ``fraction`` of the fastest stable one."""
    if isinstance(fraction, bool) or not isinstance(fraction, (int, float)) or \
            not 0 < fraction <= 1:
        raise InputError(f"wall_Ma_fraction must lie in (0, 1], got {fraction!r}")
    lo, hi = options.pop("Ma_bounds", (0.0, math.inf))
    free = reduced_model(swimmer, Ma_bounds=(lo, hi), **options)
    return reduced_model(swimmer, Ma_bounds=(lo, min(hi, fraction * free.Ma)), **options)


def _fastest_text(fmap):
    v = np.linalg.norm(fmap.velocities[:, 1, :2], axis=1)
    k = int(np.argmax(v))
    return f"{v[k]:.4g} l/t_c at H = {fmap.heights[k]:.3g}"

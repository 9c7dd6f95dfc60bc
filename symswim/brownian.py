"""Brownian dynamics of a rigid swimmer in the lab frame: a moving field axis, flows, a wall.

Model (derived in ``docs/noise.md``, section "In the lab frame")
---------------------------------------------------------------
The pose ``g = (x, R)`` (lab position of the reference point, body-to-lab rotation, quaternion
``p``, ``p4`` scalar) moves with the body-frame twist ``nu = (v, omega)``. In the paper's
scaling of :mod:`symswim.noise` (lengths ``l``, time ``t_c = eta l^3 / (|m| B)``, energies
``|m| B``, so ``k_B T = 1/xi`` with the Langevin number ``xi = |m| B / (k_B T)``) the Ito SDE
in left-invariant (body-frame) coordinates is

    g^{-1} dg = [M(g) F(g, t) + u_flow(g, t) + (1/xi) div M(g)] dt + sqrt(2/xi) M(g)^{1/2} dW,

with ``M(g)`` the body-frame 6x6 mobility (the swimmer's own, or above a wall the mobility at
the pose), ``M F + u_flow`` the deterministic body rates of :class:`symswim.environment.
Environment` (field ``B_lab(t)``, gravity, the wall's repulsion, the flow's force- and
torque-free response: the one right-hand side; thermal noise is independent of the ambient
flow) and ``(div M)_i = sum_j E_j M_ij``, ``E_j`` the derivative along the body twist ``e_j``
(``x -> x + eps R e_j`` for ``j < 3``, ``R -> R exp(eps [e_{j-3}]x)`` otherwise). Its
Fokker-Planck equation is ``dP/dt = sum_ij E_i [M_ij (k_B T E_j P - F_j P)]`` (the Haar measure
of SE(3) is bi-invariant, so the adjoint of ``E_i`` is ``-E_i``), whose stationary density is
``exp(-U / k_B T)`` when ``F = -E U``. With a
constant ``M`` (unbounded fluid) ``div M = 0`` and this is the model of :mod:`symswim.noise`
(which integrates it in the field's rotating frame).

Scheme: geometric predictor-corrector with Ito noise. With ``a = M F + u_flow``, ``W = L Z
sqrt(h)`` (``L L^T = 2 M(g_n)/xi``, one draw per step) and the drift ``d``:
``Delta* = a(g_n) h + W + d h``, ``g* = g_n exp(Delta*)``; ``Delta = (a(g_n) + a(g*)) h/2 + W +
d h``; ``g_{n+1} = g_n exp(Delta)`` (``exp`` the SE(3) exponential: the quaternion times
``exp(Delta_theta)``, the position plus ``R J(Delta_theta) Delta_v``). The noise amplitude is
taken at ``g_n`` only (Ito); the drift ``(1/xi) div M`` comes from the random finite difference
(RFD) of Delong, Balboa Usabiaga & Donev (J. Chem. Phys. 143, 144107, 2015),

    d = (1/(xi delta)) [M(g_n exp(delta W~)) - M(g_n)] W~,     W~ ~ N(0, I_6),

whose mean is ``(1/xi) div M + O(delta)`` (``delta`` = :data:`RFD_DELTA`, in ``l`` and rad).
One-sided, it costs **one** extra mobility evaluation per step (``M(g_n)`` is needed for the
noise anyway); the Fixman midpoint would need the mobility and a factorisation at the midpoint,
the centred RFD two extra evaluations; a table look-up (:class:`symswim.fluid.floor.Floor`) is
the cost that matters, so the one-sided RFD is the cheapest consistent choice, and its
``O(delta)`` bias is far below the statistical error at ``delta = 1e-4``. The scheme is weak
order 1; without noise it is Heun's method (order 2): ``xi -> inf`` recovers the deterministic
lab-frame run of :func:`symswim.navigation.simulate_moving_axis` (tests/test_brownian.py).

Dynamics objects (batched over trajectories, arrays ``(N, ...)``):
:class:`EnvironmentDynamics` (a swimmer in its :class:`~symswim.environment.Environment` under
a field, any object with ``lab(t)`` or ``B_lab(t)``) and :class:`SphereFloorDynamics` (the
validation body: a heavy sphere above a no-slip floor, vectorised, with a closed-form
Boltzmann distribution of its height).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from .environment import Environment
from .errors import InputError
from .kinematics import quat_mul, quat_to_rot, rotvec_to_quat, vee
from .mobility import mobility_matrix
from .swimmer import Swimmer

__all__ = ["RFD_DELTA", "MAX_STEPS", "left_jacobian_apply", "se3_exp", "mean_ci",
           "EnvironmentDynamics", "SphereFloor", "SphereFloorDynamics", "StepLimits",
           "step_limits", "BrownianRun", "brownian", "LabStatistics", "lab_statistics",
           "mobility_divergence", "seconds_per_step"]

#: Size of the random finite difference (units ``l`` for translations, rad for rotations).
RFD_DELTA = 1e-4
#: Largest ``n * steps`` one call integrates.
MAX_STEPS = 2_000_000_000


# ---------------------------------------------------------------------------------------------
# SE(3) kernels and a confidence interval
# ---------------------------------------------------------------------------------------------

def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def left_jacobian_apply(phi, v):
    """``J(phi) v`` with the SE(3)/SO(3) left Jacobian ``J = I + c1 [phi]x + c2 [phi]x^2``,
    ``c1 = (1 - cos th)/th^2``, ``c2 = (th - sin th)/th^3``, for columns ``phi, v`` (3, N):
    the translation of the SE(3) exponential of the body twist ``(v, phi)``.

    Examples
    --------
    A half turn about ``z`` carries the translation ``e_x`` along a half circle:

    >>> left_jacobian_apply(np.array([[0.0], [0.0], [np.pi]]),
    ...                     np.array([[1.0], [0.0], [0.0]])).round(6).ravel().tolist()
    [0.0, 0.63662, 0.0]
    """
    th2 = np.sum(phi * phi, axis=0)
    th = np.sqrt(th2)
    small = th < 1e-3
    ths = np.where(small, 1.0, th)
    c1 = np.where(small, 0.5 - th2 / 24, (1 - np.cos(ths)) / ths**2)
    c2 = np.where(small, 1.0 / 6 - th2 / 120, (ths - np.sin(ths)) / ths**3)
    pv = _cross(phi, v)
    return v + c1 * pv + c2 * _cross(phi, pv)


def _apply(A, v):
    """``A[n] @ v[n]`` for stacks of matrices (N, i, j) and vectors (N, j)."""
    return (A @ v[..., None])[..., 0]


def se3_exp(x: np.ndarray, p: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``g exp(d)`` for poses ``(x, p)`` ((N, 3), (N, 4) unit quaternions) and body twists
    ``d = (dv, dtheta)`` (N, 6): ``p * exp(dtheta)`` and ``x + R J(dtheta) dv``.

    Examples
    --------
    >>> x, p = se3_exp(np.zeros((1, 3)), np.array([[0.0, 0, 0, 1]]),
    ...                np.array([[1.0, 0, 0, 0, 0, np.pi]]))
    >>> x.round(6).tolist(), p.round(6).tolist()
    ([[0.0, 0.63662, 0.0]], [[0.0, 0.0, 1.0, 0.0]])
    """
    R = quat_to_rot(p, unit=True)
    q = quat_mul(p, rotvec_to_quat(d[:, 3:]))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    step = left_jacobian_apply(d[:, 3:].T, d[:, :3].T).T
    return x + _apply(R, step), q


def mean_ci(values, level: float = 0.95) -> tuple[float, tuple[float, float]]:
    """Mean of the finite ``values`` and its Student-t interval (``nan`` with fewer than two).

    Examples
    --------
    >>> m, (lo, hi) = mean_ci([1.0, 2.0, 3.0])
    >>> m, round(lo, 4), round(hi, 4)
    (2.0, -0.4841, 4.4841)
    """
    # stdtrit(df, p): quantile of Student's t; deferred: symswim.noise imports this module,
    # and scipy.special costs start-up only where intervals are computed (as noise.py had it)
    from scipy.special import stdtrit

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = v.size
    if n == 0:
        return float("nan"), (float("nan"), float("nan"))
    m = float(v.mean())
    if n < 2:
        return m, (float("nan"), float("nan"))
    half = float(stdtrit(n - 1, 0.5 + level / 2) * v.std(ddof=1) / math.sqrt(n))
    return m, (m - half, m + half)


# ---------------------------------------------------------------------------------------------
# Dynamics objects
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class StepLimits:
    """The time scales an explicit step must resolve.

    Attributes
    ----------
    rate : float
        Deterministic turning rate (field rate plus the swimmer's relaxation rate ``sigma1``
        plus gravity's ``||K||``).
    rotational, translational : float
        Largest eigenvalues of the free ``M22`` and ``M11``.
    force : float
        Force the wall must carry (weight, plus the swimmer's propulsion ``||C|| /
        lambda(M11)``).
    wall_range : float or None
        The wall repulsion's decay length (``None`` without a wall).

    Examples
    --------
    >>> StepLimits(0.05, 0.04, 0.05, 0.0, None).rate
    0.05
    """

    rate: float
    rotational: float
    translational: float
    force: float
    wall_range: float | None

    def limits(self, xi: float) -> dict[str, float]:
        """The largest resolvable step of each scale (see :func:`step_limits`)."""
        kT = 0.0 if math.isinf(xi) else 1.0 / xi
        out = {}
        if self.rate > 0:
            out["1/rate, the time the field and the swimmer take to turn a radian"] = \
                1.0 / self.rate
        if kT > 0:
            out["xi/(2 lambda_max(M22)), one rad^2 of rotational diffusion"] = \
                1.0 / (2.0 * kT * self.rotational)
        if self.wall_range is not None:
            scale = self.translational * (self.force + 2.0 * kT / self.wall_range)
            if scale > 0:
                out["range/(lambda_max(M11) (F + 2 k_B T/range)), the wall's stiffness"] = \
                    self.wall_range / scale
        return out

    def default(self, xi: float) -> float:
        """Default step: 1/50 of the turning time, 1/200 of the diffusion time (a rotational
        variance of 0.005 rad^2 per step; both as :func:`symswim.noise.default_dt`), 1/10 of
        the wall's limit."""
        share = {"rate": 0.02, "rad^2": 0.005, "wall": 0.1}
        f = [next(v for k, v in share.items() if k in what) * limit
             for what, limit in self.limits(xi).items()]
        return min(f) if f else 1.0

    def step(self, xi: float, dt: float | None) -> float:
        """``dt`` checked against :meth:`limits` (one-line :class:`InputError` naming the
        limit), or :meth:`default`."""
        if dt is None:
            return self.default(xi)
        for what, limit in self.limits(xi).items():
            if dt > limit:
                raise InputError(f"the step dt = {dt:.3g} exceeds the resolvable time scale "
                                 f"{limit:.3g} = {what}: lower dt (default "
                                 f"{self.default(xi):.3g})")
        return float(dt)


def _field_lab(field):
    if field is None:
        return lambda t: np.zeros(3)
    for name in ("lab", "B_lab"):
        if callable(getattr(field, name, None)):
            return getattr(field, name)
    raise InputError(f"the field needs lab(t) or B_lab(t), got {type(field).__name__}")


def _field_rate(field) -> float:
    Ma = getattr(field, "Ma", 0.0)
    values = getattr(Ma, "Ma", Ma)   # a PiecewiseConstant carries its values in .Ma
    return float(np.max(np.abs(np.asarray(values, dtype=float)))) if field is not None else 0.0


class _MemoWall:
    """A wall whose last mobility look-ups are kept (the step asks twice at one pose)."""

    def __init__(self, wall):
        self.wall, self.memo = wall, {}

    def __getattr__(self, name):
        return getattr(self.wall, name)

    def mobility(self, x, R):
        key = (np.asarray(x, float).tobytes(), np.asarray(R, float).tobytes())
        if key not in self.memo:
            self.memo[key] = np.asarray(self.wall.mobility(x, R), dtype=float)
        return self.memo[key]


class EnvironmentDynamics:
    """A swimmer in its environment under a field, for :func:`brownian`.

    Parameters
    ----------
    swimmer : Swimmer
        With ``M11`` (the position carries translational noise).
    field : object, optional
        ``lab(t)`` or ``B_lab(t)``: the unit field in the lab frame
        (:class:`symswim.navigation.field.MovingAxisField`); ``None``: no field.
    loads, flow, wall : optional
        As :class:`symswim.environment.Environment`.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.navigation.field import AxisPath, MovingAxisField
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.015, cos_psi=0.01)
    >>> dyn = EnvironmentDynamics(load_swimmer("A"), field=f)
    >>> dyn.twist(np.zeros((2, 3)), np.stack([np.eye(3)] * 2), 0.0).shape
    (2, 6)
    """

    def __init__(self, swimmer: Swimmer, *, field=None, loads=None, flow=None, wall=None):
        if not isinstance(swimmer, Swimmer):
            raise InputError(f"expected a Swimmer, got {type(swimmer).__name__}")
        if swimmer.M11 is None:
            raise InputError("thermal noise in the lab frame needs the swimmer's translational "
                             "mobility M11 (give the swimmer by its drag)")
        self.wall = None if wall is None else _MemoWall(wall)
        self.environment = Environment(swimmer, loads=loads, flow=flow, wall=self.wall)
        self.field, self._lab = field, _field_lab(field)
        self.free_mobility = mobility_matrix(swimmer)
        self.constant_mobility = self.free_mobility if wall is None else None
        self.floor_z = getattr(wall, "z", None)

    def with_field(self, field) -> EnvironmentDynamics:
        """The same swimmer and environment under another field (a copy; the closed loops
        change the field at every re-plan)."""
        other = object.__new__(EnvironmentDynamics)
        other.__dict__.update(self.__dict__)
        other.field, other._lab = field, _field_lab(field)
        return other

    def twist(self, x: np.ndarray, R: np.ndarray, t: float) -> np.ndarray:
        """Deterministic body twists ``(v, omega)`` (N, 6) at the poses ``(x, R)``."""
        if self.wall is not None:
            self.wall.memo.clear()
        B = np.asarray(self._lab(t), dtype=float)
        out = np.empty((len(x), 6))
        for i in range(len(x)):
            r = self.environment.body_rates(R[i], B, x=x[i], t=t)
            out[i, :3], out[i, 3:] = r.v, r.omega
        return out

    def mobility(self, x: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Body-frame mobilities (N, 6, 6) at the poses (the wall's)."""
        if self.wall is None:
            return np.broadcast_to(self.free_mobility, (len(x), 6, 6))
        return np.stack([self.wall.mobility(x[i], R[i]) for i in range(len(x))])

    def check(self, x: np.ndarray, R: np.ndarray) -> None:
        """Refuse start poses that cut the wall (and, in a flow, positions it refuses)."""
        env = self.environment
        for i in range(len(x)):
            if self.wall is not None:
                self.wall.check_pose(x[i], R[i])
            if hasattr(env.flow, "check_position"):
                env.flow.check_position(x[i])

    def limits(self) -> StepLimits:
        """The :class:`StepLimits` of this swimmer, field, loads and wall."""
        env, M = self.environment, self.free_mobility
        rate = _field_rate(self.field) + float(np.linalg.norm(env.P, 2))
        force = 0.0
        if env.loads is not None:
            rate += float(np.linalg.norm(env.K, 2))
            force = abs(float(env.loads.force_coefficient))
        mu = float(np.linalg.eigvalsh(M[:3, :3])[-1])
        rep = getattr(self.wall, "repulsion", None)
        force += float(np.linalg.norm(env.C, 2)) / mu
        return StepLimits(rate, float(np.linalg.eigvalsh(M[3:, 3:])[-1]), mu, force,
                          None if rep is None else float(rep.range))


def _blob_wall_factors(h):
    """Single-blob Rotne-Prager-Blake self-mobility factors at ``h = height/radius``."""
    return (1 - 9 / 16 / h + 1 / 8 / h**3 - 1 / 16 / h**5,
            1 - 9 / 8 / h + 1 / 2 / h**3 - 1 / 8 / h**5,
            1 - 5 / 16 / h**3, 1 - 1 / 8 / h**3, 3 / 32 / h**4)


@dataclasses.dataclass(frozen=True)
class SphereFloor:
    """A sphere above the no-slip floor ``z``: the wall object of
    :mod:`symswim.environment` for a sphere (``mobility``, ``wrench``, ``check_pose``), with
    the Rotne-Prager-Blake self-mobility of a single blob (Swan & Brady 2007, as
    :func:`symswim.fluid.blobs.single_blob_mobility`; evaluated at contact below it) and the
    floor's repulsion ``U = strength * integral exp(-z/range) dA``
    (:class:`symswim.fluid.floor.Repulsion`) in closed form for a sphere:
    ``U(h) = 4 pi a range strength exp(-h/range) sinh(a/range)``, ``h`` the centre's height.

    Parameters
    ----------
    radius : float
    z : float
        The floor's height (lab).
    strength, range : float
        The repulsion (energy per area in ``m B / l^2``, length in ``l``).

    Examples
    --------
    >>> from symswim.fluid.blobs import single_blob_mobility
    >>> s = SphereFloor(radius=1.0)
    >>> bool(np.allclose(s.mobility([0, 0, 2.0], np.eye(3)), single_blob_mobility(2.0)))
    True
    """

    radius: float = 1.0
    z: float = 0.0
    strength: float = 20.0
    range: float = 0.1

    @property
    def repulsion(self):
        """The repulsion's parameters (``strength``, ``range``)."""
        return self

    def lab_mobility(self, heights: np.ndarray) -> np.ndarray:
        """Lab-frame 6x6 mobilities (N, 6, 6) at centre heights above the floor."""
        a = self.radius
        h = np.maximum(np.asarray(heights, float), a) / a
        par, nrm, rpar, rnrm, c = _blob_wall_factors(h)
        M = np.zeros(h.shape + (6, 6))
        t, r = 1 / (6 * math.pi * a), 1 / (8 * math.pi * a**3)
        M[..., 0, 0] = M[..., 1, 1] = par * t
        M[..., 2, 2] = nrm * t
        M[..., 3, 3] = M[..., 4, 4] = rpar * r
        M[..., 5, 5] = rnrm * r
        cc = c / (6 * math.pi * a * a)
        M[..., 4, 0] = M[..., 0, 4] = cc
        M[..., 3, 1] = M[..., 1, 3] = -cc
        return M

    def energy(self, heights):
        """The repulsion ``U(h)`` (units ``m B``)."""
        h, a, lam = np.asarray(heights, float), self.radius, self.range
        shell = 0.5 * (np.exp(-(h - a) / lam) - np.exp(-(h + a) / lam))
        return 4 * math.pi * a * lam * self.strength * shell

    def force(self, heights):
        """The repulsion's upward force ``-dU/dh``."""
        return self.energy(heights) / self.range

    def mobility(self, x, R) -> np.ndarray:
        """Body-frame mobility at the pose."""
        T = np.kron(np.eye(2), np.asarray(R, float))
        return T.T @ self.lab_mobility(float(x[2]) - self.z) @ T

    def wrench(self, x, R):
        """The repulsion on the body (body components; no torque about the centre)."""
        return np.asarray(R, float)[2] * float(self.force(float(x[2]) - self.z)), np.zeros(3)

    def gap(self, x, R) -> float:
        """Lowest point's height above the floor."""
        return float(x[2]) - self.z - self.radius

    def check_pose(self, x, R) -> None:
        """Refuse a sphere that cuts the floor."""
        if not self.gap(x, R) > 0:
            raise InputError(f"the body would cut the wall: the sphere's centre is at "
                             f"{float(x[2]) - self.z:.3g} above the floor, its radius "
                             f"{self.radius:g}")

    def as_dict(self) -> dict:
        """``{"z", "radius", "repulsion": {"strength", "range"}}``."""
        return {"z": self.z, "radius": self.radius,
                "repulsion": {"strength": self.strength, "range": self.range}}


class SphereFloorDynamics:
    """A heavy sphere above a :class:`SphereFloor`, vectorised: the validation body of the
    drift term (its height has the Boltzmann density ``exp(-xi (W h + U(h)))``).

    Parameters
    ----------
    floor : SphereFloor
    weight : float
        Buoyant weight ``W >= 0`` (units ``m B / l``), along ``-z``.

    Examples
    --------
    At rest where the repulsion carries the weight:

    >>> dyn = SphereFloorDynamics(SphereFloor(), weight=1.0)
    >>> h = dyn.rest_height()
    >>> round(float(dyn.floor.force(h)), 9)
    1.0
    """

    def __init__(self, floor: SphereFloor, *, weight: float = 1.0):
        weight = float(weight)
        if not (math.isfinite(weight) and weight >= 0):
            raise InputError(f"the weight must be finite and >= 0, got {weight}")
        self.floor, self.weight = floor, weight
        self.constant_mobility = None
        self.floor_z = floor.z

    def twist(self, x: np.ndarray, R: np.ndarray, t: float) -> np.ndarray:
        """Body twists (N, 6): the mobility times the weight and the repulsion."""
        h = x[:, 2] - self.floor.z
        Rt = np.swapaxes(R, 1, 2)
        F = np.zeros((len(x), 6))
        F[:, 2] = self.floor.force(h) - self.weight
        lab = _apply(self.floor.lab_mobility(h), F)
        return np.concatenate([_apply(Rt, lab[:, :3]), _apply(Rt, lab[:, 3:])], axis=1)

    def mobility(self, x: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Body-frame mobilities (N, 6, 6)."""
        T = np.zeros((len(x), 6, 6))
        T[:, :3, :3] = T[:, 3:, 3:] = R
        M = self.floor.lab_mobility(x[:, 2] - self.floor.z)
        return np.swapaxes(T, 1, 2) @ M @ T

    def check(self, x: np.ndarray, R: np.ndarray) -> None:
        """Refuse starts that cut the floor."""
        for i in range(len(x)):
            self.floor.check_pose(x[i], R[i])

    def limits(self) -> StepLimits:
        """The :class:`StepLimits` (no field)."""
        a = self.floor.radius
        return StepLimits(0.0, 1 / (8 * math.pi * a**3), 1 / (6 * math.pi * a), self.weight,
                          self.floor.range)

    def rest_height(self) -> float:
        """The centre's height where the repulsion carries the weight."""
        from scipy.optimize import brentq  # deferred: scipy.optimize for this one root only

        a = self.floor.radius
        return float(brentq(lambda h: float(self.floor.force(h)) - self.weight, a * 1e-3 + a,
                            a + 60 * self.floor.range + 10 * a))

    def boltzmann(self, heights, xi: float) -> np.ndarray:
        """The normalised Boltzmann density of the centre's height, ``exp(-xi (W h + U))``,
        on ``heights`` (equally spaced, covering the distribution)."""
        h = np.asarray(heights, float)
        e = xi * (self.weight * h + self.floor.energy(h))
        w = np.exp(-(e - e.min()))
        return w / np.trapezoid(w, h)


# ---------------------------------------------------------------------------------------------
# The integrator
# ---------------------------------------------------------------------------------------------

def step_limits(dynamics, xi: float, dt: float | None) -> float:
    """The step of ``dynamics`` at ``xi``: :meth:`StepLimits.step` of its limits.

    Examples
    --------
    >>> dyn = SphereFloorDynamics(SphereFloor(range=0.1), weight=1.0)
    >>> round(step_limits(dyn, 1.0, None), 5)
    0.00898
    >>> step_limits(dyn, 1.0, 1.0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: the step dt = 1 exceeds ... the wall's stiffness: lower dt ...
    """
    return dynamics.limits().step(xi, dt)


@dataclasses.dataclass(frozen=True, eq=False)
class BrownianRun:
    """Trajectories of :func:`brownian`.

    Attributes
    ----------
    success : bool
        Every step stayed finite with a positive-definite mobility.
    message : str
    langevin : float
        ``xi``.
    n, steps : int
        Trajectories and steps of ``dt`` each.
    t_end, dt, burn_in : float
    seed : int, None or numpy.random.Generator
    drift : str
        ``"rfd"`` (the random finite difference) or ``"none"`` (the ``div M`` term left out:
        wrong near a wall, for the demonstration).
    t : ndarray (T,)
        Output times.
    x : ndarray (n, T, 3); q : ndarray (n, T, 4)
        Lab positions and body-to-lab quaternions at ``t``.
    x_burn : ndarray (n, 3)
        Positions at ``burn_in``.
    z_min : ndarray (n,)
        Lowest ``x_3`` of the reference point over all steps.
    z_mean : ndarray (n,)
        Mean ``x_3`` over the steps after ``burn_in``.
    v_mean : ndarray (n, 3)
        Time average after ``burn_in`` of the lab velocity's conditional mean per step (the
        low-variance estimator of the mean velocity; the displacement's is noisier).
    floor_z : float or None
    seconds : float
        Wall time of the integration.

    Examples
    --------
    >>> r = brownian(SphereFloorDynamics(SphereFloor(), weight=1.0), xi=1.0, t_end=1.0, n=2,
    ...              x0=[0, 0, 1.5], n_out=3)
    >>> r.success, r.x.shape, sorted(r.as_dict())[:3]
    (True, (2, 3, 3), ['burn_in', 'drift', 'dt'])
    """

    success: bool
    message: str
    langevin: float
    n: int
    steps: int
    t_end: float
    dt: float
    burn_in: float
    seed: Any
    drift: str
    t: np.ndarray
    x: np.ndarray
    q: np.ndarray
    x_burn: np.ndarray
    z_min: np.ndarray
    z_mean: np.ndarray
    v_mean: np.ndarray
    floor_z: float | None
    seconds: float

    @property
    def x_final(self) -> np.ndarray:
        """Final positions (n, 3)."""
        return self.x[:, -1]

    @property
    def q_final(self) -> np.ndarray:
        """Final quaternions (n, 4)."""
        return self.q[:, -1]

    def as_dict(self) -> dict:
        """JSON-ready scalars (the states stay out)."""
        return {"success": self.success, "message": self.message, "langevin": self.langevin,
                "n": self.n, "steps": self.steps, "t_end": self.t_end, "dt": self.dt,
                "burn_in": self.burn_in,
                "seed": self.seed if isinstance(self.seed, (int, type(None))) else None,
                "drift": self.drift,
                "seconds": self.seconds}


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Plan:
    dynamics: Any
    kT: float
    h: float
    nsteps: int
    k_burn: int
    outputs: np.ndarray
    drift: bool
    delta: float
    L: np.ndarray | None


def _plan(dynamics, *, xi, t_end, n, dt, burn_in, n_out, drift, delta) -> _Plan:
    xi, t_end = float(xi), float(t_end)
    if math.isnan(xi) or not xi > 0:
        raise InputError(f"the Langevin number xi must be > 0, got {xi}")
    if not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"t_end must be finite and > 0, got {t_end}")
    if drift not in ("rfd", "none"):
        raise InputError(f"drift must be 'rfd' or 'none', got {drift!r}")
    h = step_limits(dynamics, xi, dt)
    nsteps = max(1, int(math.ceil(t_end / h - 1e-9)))
    if nsteps * int(n) > MAX_STEPS:
        raise InputError(f"n * t_end/dt = {nsteps * int(n):.3g} steps is too many (at most "
                         f"{MAX_STEPS:.0e})")
    burn_in = 0.1 * t_end if burn_in is None else float(burn_in)
    if not 0 <= burn_in < t_end:
        raise InputError(f"burn_in must lie in [0, t_end), got {burn_in}")
    n_out = int(n_out)
    if not 2 <= n_out or int(n) * n_out * 7 > 200_000_000:
        raise InputError(f"n_out must be >= 2 with n * n_out * 7 <= 2e8, got {n_out}")
    kT = 0.0 if math.isinf(xi) else 1.0 / xi
    M = dynamics.constant_mobility
    L = None if M is None or kT == 0 else np.linalg.cholesky(2.0 * kT * M)
    outputs = np.unique(np.round(np.linspace(0, nsteps, n_out)).astype(int))
    return _Plan(dynamics=dynamics, kT=kT, h=t_end / nsteps, nsteps=nsteps,
                 k_burn=int(round(burn_in / (t_end / nsteps))), outputs=outputs,
                 drift=drift == "rfd", delta=float(delta), L=L)


def _noise(plan: _Plan, x, p, R, rng):
    """The step's noise ``W``, its drift ``d`` (body twists, (N, 6)) and the mean translation
    ``k_B T c0`` the SE(3) exponential makes of the noise (``c0 = 2 vee(M12)``,
    :func:`symswim.mobility.ito_drift`); or a failure message."""
    N = len(x)
    Z = rng.standard_normal((N, 6))
    zero = np.zeros((N, 6))
    if plan.kT == 0:
        return zero, zero, zero[:, :3], None
    if plan.L is not None:
        c0 = 2.0 * plan.kT * vee(plan.dynamics.constant_mobility[:3, 3:])
        return Z @ plan.L.T * math.sqrt(plan.h), zero, np.broadcast_to(c0, (N, 3)), None
    M = plan.dynamics.mobility(x, R)
    M = 0.5 * (M + np.swapaxes(M, 1, 2))
    try:
        L = np.linalg.cholesky(2.0 * plan.kT * M)
    except np.linalg.LinAlgError:
        return None, None, None, "the mobility is not positive definite at a pose"
    W = _apply(L, Z) * math.sqrt(plan.h)
    c0 = 2.0 * plan.kT * vee(M[:, :3, 3:])
    if not plan.drift:
        return W, zero, c0, None
    return W, plan.kT * _rfd(plan.dynamics, x, p, M, rng.standard_normal((N, 6)),
                             plan.delta), c0, None


def _rfd(dynamics, x, p, M, Z, delta):
    """One random finite difference ``[M(g exp(delta Z)) - M(g)] Z / delta`` (N, 6)."""
    xr, pr = se3_exp(x, p, delta * Z)
    Mr = dynamics.mobility(xr, quat_to_rot(pr, unit=True))
    return _apply(0.5 * (Mr + np.swapaxes(Mr, 1, 2)) - M, Z) / delta


def mobility_divergence(dynamics, x, p, *, samples: int = 0, delta: float = RFD_DELTA,
                        eps: float = 1e-5, seed=0) -> np.ndarray:
    """``div M`` at the poses ``(x, p)`` ((N, 3), (N, 4)): ``(div M)_i = sum_j E_j M_ij``
    (module docstring), by central differences along the six body twists (``samples = 0``,
    step ``eps``) or as the mean of ``samples`` random finite differences of the integrator
    (the estimator the drift uses).

    Examples
    --------
    The sphere above the wall: the centre's drift ``dM_zz/dh`` upwards plus ``2 c n``, the
    rotational part of the coupling ``-c [n]x`` (docs/noise.md, section 9):

    >>> dyn = SphereFloorDynamics(SphereFloor(), weight=1.0)
    >>> d = mobility_divergence(dyn, np.array([[0.0, 0, 1.5]]), np.array([[0.0, 0, 0, 1]]))
    >>> d.round(6).tolist()
    [[0.0, 0.0, 0.015683, 0.0, 0.0, 0.0]]
    """
    x, p = np.asarray(x, dtype=float), np.asarray(p, dtype=float)
    R = quat_to_rot(p, unit=True)
    M = dynamics.mobility(x, R)
    M = 0.5 * (M + np.swapaxes(M, 1, 2))
    if samples:
        rng = np.random.default_rng(seed)
        return np.mean([_rfd(dynamics, x, p, M, rng.standard_normal(x.shape[:1] + (6,)),
                             delta) for _ in range(int(samples))], axis=0)
    out = np.zeros((len(x), 6))
    for j in range(6):
        e = np.zeros((len(x), 6))
        e[:, j] = eps
        hi = dynamics.mobility(*_pose(se3_exp(x, p, e)))
        lo = dynamics.mobility(*_pose(se3_exp(x, p, -e)))
        out += (hi - lo)[:, :, j] / (2 * eps)
    return out


def _pose(xp):
    return xp[0], quat_to_rot(xp[1], unit=True)


def _step(plan: _Plan, x, p, t, rng):
    """One step (module docstring): ``(x, p, v, message)``; ``v`` (N, 3) the lab velocity's
    conditional mean over the step (``R_n (a_bar + d_v + k_B T c0)``: the noise has zero
    mean, the low-variance estimator of :meth:`symswim.noise.Model.step`); ``message``
    ``None`` if the step went well."""
    R = quat_to_rot(p, unit=True)
    a0 = plan.dynamics.twist(x, R, t)
    W, d, c0, msg = _noise(plan, x, p, R, rng)
    if msg is not None:
        return x, p, None, msg
    h = plan.h
    xs, ps = se3_exp(x, p, a0 * h + W + d * h)
    a1 = plan.dynamics.twist(xs, quat_to_rot(ps, unit=True), t + h)
    mean = 0.5 * (a0 + a1) + d
    x1, p1 = se3_exp(x, p, mean * h + W)
    if not (np.all(np.isfinite(x1)) and np.all(np.isfinite(p1))):
        return x, p, None, "a state became non-finite"
    return x1, p1, _apply(R, mean[:, :3] + c0), None


def _start(n, x0, q0):
    x0 = np.zeros(3) if x0 is None else np.asarray(x0, dtype=float)
    q0 = np.array([0.0, 0.0, 0.0, 1.0]) if q0 is None else np.asarray(q0, dtype=float)
    x0 = np.broadcast_to(x0, (n, 3)).copy() if x0.shape in ((3,), (n, 3)) else None
    q0 = np.broadcast_to(q0, (n, 4)).copy() if q0.shape in ((4,), (n, 4)) else None
    if x0 is None or not np.all(np.isfinite(x0)):
        raise InputError(f"x0 must be 3 finite numbers or an (n, 3) array (n = {n})")
    if q0 is None or not np.all(np.isfinite(q0)) or np.any(np.linalg.norm(q0, axis=1) == 0):
        raise InputError(f"q0 must be a non-zero quaternion or an (n, 4) array (n = {n})")
    return x0, q0 / np.linalg.norm(q0, axis=1, keepdims=True)


def brownian(dynamics, *, xi: float, t_end: float, n: int = 1, dt: float | None = None,
             x0=None, q0=None, seed=0, burn_in: float | None = None, n_out: int = 201,
             drift: str = "rfd", rfd_delta: float = RFD_DELTA, t0: float = 0.0,
             progress=None) -> BrownianRun:
    """Integrate ``n`` independent lab-frame Brownian trajectories (module docstring).

    Parameters
    ----------
    dynamics : EnvironmentDynamics or SphereFloorDynamics
    xi : float
        Langevin number ``|m| B / (k_B T)`` (> 0; ``inf``: deterministic).
    t_end : float
    n : int
    dt : float, optional
        Step (default :meth:`StepLimits.default`; refused above a limit).
    x0, q0 : array_like, optional
        Start positions (3,) or (n, 3) and body-to-lab quaternions (4,) or (n, 4).
    seed : int, None or numpy.random.Generator
        Seed of ``numpy.random.default_rng`` (a generator is used as it is).
    burn_in : float, optional
        Start of the averages ``x_burn``, ``z_mean`` and ``v_mean`` after ``t0`` (default
        ``0.1 t_end``).
    n_out : int
        Equally spaced outputs (at whole steps).
    drift : {"rfd", "none"}
        ``"none"`` leaves the ``div M`` drift out (wrong where ``M`` depends on the pose).
    rfd_delta : float
    t0 : float
        The field's time at the start (the run covers ``[t0, t0 + t_end]``; ``t`` of the
        result counts from ``t0``).
    progress : symswim.progress.Progress, optional

    Returns
    -------
    BrownianRun

    Examples
    --------
    A free sphere (no field): the translational mean-square displacement grows as
    ``6 D t``, ``D = k_B T/(6 pi a)``:

    >>> from symswim.mobility import sphere_swimmer
    >>> r = brownian(EnvironmentDynamics(sphere_swimmer()), xi=1.0, t_end=2.0, n=400, dt=0.1)
    >>> msd = float(np.mean(np.sum(r.x_final**2, axis=1)))
    >>> bool(abs(msd / (6 * 2.0 / (6 * np.pi)) - 1) < 0.15)
    True
    """
    n = int(n)
    if not 1 <= n <= 1_000_000:
        raise InputError(f"n must lie in [1, 1e6], got {n}")
    plan = _plan(dynamics, xi=xi, t_end=t_end, n=n, dt=dt, burn_in=burn_in, n_out=n_out,
                 drift=drift, delta=rfd_delta)
    x, p = _start(n, x0, q0)
    dynamics.check(x, quat_to_rot(p, unit=True))
    rng = np.random.default_rng(seed)
    t0 = float(t0)
    if not math.isfinite(t0):
        raise InputError(f"t0 must be finite, got {t0}")
    tic = time.perf_counter()
    xs, qs = [x.copy()], [p.copy()]
    x_burn, z_min, sums = x.copy(), x[:, 2].copy(), np.zeros((n, 4))
    msg = None
    for k in range(plan.nsteps):
        x, p, v, msg = _step(plan, x, p, t0 + k * plan.h, rng)
        if msg is not None:
            msg = f"{msg} at t = {t0 + k * plan.h:.6g}"
            break
        np.minimum(z_min, x[:, 2], out=z_min)
        if k + 1 == plan.k_burn:
            x_burn = x.copy()
        if k >= plan.k_burn:
            sums[:, :3] += v
            sums[:, 3] += x[:, 2]
        if k + 1 in plan.outputs:
            xs.append(x.copy())
            qs.append(p.copy())
        if progress is not None and (k + 1) % 100 == 0:
            progress.advance(100 * progress.total / plan.nsteps)
    return _run(plan, n, xs, qs, x_burn, z_min, sums, msg, seed, drift, float(xi),
                time.perf_counter() - tic)


def _run(plan, n, xs, qs, x_burn, z_min, sums, msg, seed, drift, xi, seconds) -> BrownianRun:
    done = len(xs)
    t = plan.outputs[:done] * plan.h
    span = max(plan.nsteps - plan.k_burn, 1)
    return BrownianRun(success=msg is None, message="reached t_end" if msg is None else msg,
                       langevin=xi, n=n, steps=plan.nsteps, t_end=plan.nsteps * plan.h,
                       dt=plan.h, burn_in=plan.k_burn * plan.h, seed=seed, drift=drift, t=t,
                       x=np.stack(xs, axis=1), q=np.stack(qs, axis=1), x_burn=x_burn,
                       z_min=z_min, z_mean=sums[:, 3] / span, v_mean=sums[:, :3] / span,
                       floor_z=getattr(plan.dynamics, "floor_z", None), seconds=seconds)


# ---------------------------------------------------------------------------------------------
# Statistics and cost
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class LabStatistics:
    """Stationary statistics of a :class:`BrownianRun` along the field's axis.

    Attributes
    ----------
    success : bool
    message : str
    axis : ndarray (3,)
    mean_velocity, mean_velocity_ci : ndarray (3,), ndarray (3, 2)
        The lab velocity after burn-in (:attr:`BrownianRun.v_mean`, the conditional-mean
        estimator), mean over trajectories and its 95 % t interval per component.
    mean_velocity_displacement : ndarray (3,)
        The same from the displacement ``(x(t_end) - x(burn_in)) / (t_end - burn_in)``
        (unbiased, noisier: it includes the translational Brownian motion).
    mean_v_ax, mean_v_ax_ci : float, (float, float)
        Its component along ``axis``.
    sin_precession, sin_precession_ci : float, (float, float)
        Mean ``|e3 x axis|`` (body axis ``e3`` in the lab) over the outputs after burn-in.
    height_min, height_mean : float or None
        Lowest and mean height of the reference point above the floor (with a floor).
    drift_velocity : list or None
        ``mean_velocity`` across the axis, along the floor (with a floor).

    Examples
    --------
    >>> r = brownian(SphereFloorDynamics(SphereFloor(), weight=1.0), xi=1.0, t_end=1.0, n=4,
    ...              x0=[0, 0, 1.5], n_out=5)
    >>> s = lab_statistics(r)
    >>> s.success, s.height_min is not None, "mean_v_ax" in s.as_dict()
    (True, True, True)
    """

    success: bool
    message: str
    axis: np.ndarray
    mean_velocity: np.ndarray
    mean_velocity_ci: np.ndarray
    mean_velocity_displacement: np.ndarray
    mean_v_ax: float
    mean_v_ax_ci: tuple
    sin_precession: float
    sin_precession_ci: tuple
    height_min: float | None
    height_mean: float | None
    drift_velocity: list | None

    def as_dict(self) -> dict:
        """JSON-ready (the keys of ``symswim noise --json`` with the lab-frame model)."""
        d = {"success": self.success, "message": self.message, "axis": self.axis.tolist(),
             "mean_velocity": self.mean_velocity.tolist(),
             "mean_velocity_ci": self.mean_velocity_ci.tolist(),
             "mean_velocity_displacement": self.mean_velocity_displacement.tolist(),
             "mean_v_ax": self.mean_v_ax,
             "mean_v_ax_ci": list(self.mean_v_ax_ci), "sin_precession": self.sin_precession,
             "sin_precession_ci": list(self.sin_precession_ci)}
        if self.height_min is not None:
            d.update(height_min=self.height_min, height_mean=self.height_mean,
                     drift_velocity=self.drift_velocity)
        return d


def lab_statistics(run: BrownianRun, *, axis=(0.0, 0.0, 1.0)) -> LabStatistics:
    """The :class:`LabStatistics` of ``run`` about the unit ``axis`` (the field's, lab).

    Examples
    --------
    See :class:`LabStatistics`.
    """
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    v = run.v_mean
    disp = (run.x_final - run.x_burn) / max(run.t_end - run.burn_in, 1e-300)
    cis = [mean_ci(v[:, i]) for i in range(3)]
    mean = np.array([c[0] for c in cis])
    ax = mean_ci(v @ axis)
    after = run.t >= run.burn_in - 1e-9 * run.t_end
    e3 = quat_to_rot(run.q[:, after], unit=True)[..., :, 2]
    sp = mean_ci(np.linalg.norm(np.cross(e3, axis), axis=-1).mean(axis=1))
    hmin = hmean = side = None
    if run.floor_z is not None:
        hmin = float(run.z_min.min() - run.floor_z)
        hmean = float(run.z_mean.mean() - run.floor_z)
        s = mean - (mean @ axis) * axis
        s[2] = 0.0   # along the floor
        side = s.tolist()
    return LabStatistics(success=run.success, message=run.message, axis=axis,
                         mean_velocity=mean,
                         mean_velocity_ci=np.array([list(c[1]) for c in cis]),
                         mean_velocity_displacement=disp.mean(axis=0),
                         mean_v_ax=ax[0], mean_v_ax_ci=ax[1], sin_precession=sp[0],
                         sin_precession_ci=sp[1], height_min=hmin, height_mean=hmean,
                         drift_velocity=side)


def seconds_per_step(dynamics, *, xi: float, n: int = 1, x0=None, q0=None,
                     repeats: int = 3) -> float:
    """Measured wall time of one step of ``n`` trajectories (the median of ``repeats`` steps
    from the start), for refusing runs too large before they start.

    Examples
    --------
    >>> dyn = SphereFloorDynamics(SphereFloor(), weight=1.0)
    >>> seconds_per_step(dyn, xi=1.0, n=4, x0=[0, 0, 1.5]) > 0
    True
    """
    plan = _plan(dynamics, xi=xi, t_end=1.0, n=n, dt=None, burn_in=0.0, n_out=2, drift="rfd",
                 delta=RFD_DELTA)
    x, p = _start(int(n), x0, q0)
    rng = np.random.default_rng(0)
    times = []
    for _ in range(int(repeats)):
        tic = time.perf_counter()
        _step(plan, x, p, 0.0, rng)
        times.append(time.perf_counter() - tic)
    return float(np.median(times))

"""Background flows for the lab-frame model: linear flows and plane and pipe Poiseuille flow.

Every flow here gives, at a lab point ``x``, its *local linear flow*: the velocity ``u(x)``, the
ambient rotation ``Omega(x)`` (half the vorticity) and the strain rate ``E(x)`` (the symmetric
part of the velocity gradient). A force- and torque-free rigid body whose reference point is at
``x`` then moves with (``docs/flows.md``)

    v = u(x) + G : E,        omega = Omega + H : E,

``G, H`` its strain couplings (:class:`symswim.hydro.StrainCouplings`, the swimmer file's
``[strain]`` table made by ``symswim hydro ... --strain``). A flow object is bound to one
swimmer by :meth:`bind` (which reads its couplings and checks its size against a channel); the
bound flow has the ``body_rates(x, R, t)`` of :mod:`symswim.environment`.

Poiseuille flows, linearised about the swimmer
----------------------------------------------
*Plane channel* ``channel:MEAN,HALF_WIDTH``: walls at ``g . (x - c) = +-h``, flow along ``f``,
``u = 3/2 MEAN (1 - eta^2) f`` with ``eta = g . (x - c) / h``. *Pipe* ``pipe:MEAN,RADIUS``:
``u = 2 MEAN (1 - r^2 / a^2) f`` with ``r`` the distance from the centreline (through ``c``
along ``f``). Both have the gradient ``grad u = f s^T`` (``s = -3 MEAN eta / h g``, ``s =
-4 MEAN r_perp / a^2``), so ``Omega = s x f / 2``, ``E = (f s^T + s f^T) / 2``: exact at the
swimmer's reference point. What the linearisation leaves out is the profile's curvature over
the body, a velocity error of ``|d2u| b^2 / 2 = (b/h)^2 u_max`` across a body of half-size
``b`` (pipe: ``2 (b/a)^2 u_max``), relative to the centreline speed: ``(b/h)^2`` (Faxen's
correction of a sphere is of that order, ``b^2/6 lap u``). So it holds when the swimmer is
small against the channel: a channel narrower than the swimmer (``h <= b``) is refused, and
:attr:`BoundFlow.linearisation_error` reports ``(b / h)^2``. Walls are no-slip boundaries of
the flow only: their hydrodynamic interaction with the body is not modelled here (helper
"walls"'s wall object).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..environment import mat_t_vec, mat_vec
from ..errors import InputError
from ..hydro import STRAIN_BASIS, StrainCouplings
from ..linalg import hat
from ..mobility import rigid_motion_matrix
from .blobs import BlobBody, rpb_mobility, rpy_mobility
from .wall import Wall

__all__ = ["FLOW_KINDS", "BoundFlow", "FlowRates", "FloorShearResponse", "LinearFlow",
           "LocalFlow", "Poiseuille", "channel_flow", "floor_shear", "floor_shear_response",
           "parse_flow", "pipe_flow", "simple_shear", "swimmer_size", "strain_from_table",
           "strain_table", "with_strain"]

#: The flow kinds :func:`parse_flow` knows
FLOW_KINDS = ("uniform", "rotation", "shear", "channel", "pipe")
#: Where the strain couplings come from, for error messages
STRAIN_HOW = "symswim hydro ... --strain --out FILE.toml"
_Z = np.array([0.0, 0.0, 1.0])


class LocalFlow(NamedTuple):
    """The local linear flow at a point (lab frame): velocity, ambient rotation, strain."""

    U: np.ndarray
    Omega: np.ndarray
    E: np.ndarray


class FlowRates(NamedTuple):
    """The force- and torque-free response in body components: velocity and rotation."""

    v: np.ndarray
    omega: np.ndarray


def _is_symbolic(x) -> bool:
    return isinstance(x, (ca.MX, ca.SX, ca.DM))


def _matvec(A: np.ndarray, x):
    """``A x`` for a numpy vector or a CasADi column."""
    return ca.mtimes(ca.DM(A), x) if _is_symbolic(x) else A @ np.asarray(x, float)


def _dot(a: np.ndarray, x):
    """``a . x`` for a numpy vector or a CasADi column."""
    return ca.dot(ca.DM(a), x) if _is_symbolic(x) else float(a @ np.asarray(x, float))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two 3-vectors (``np.cross`` costs 0.2 ms a call in the integrator's loop)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


#: The strain's six independent entries, in the order of ``local_floats``
_SYMMETRIC = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _point(x) -> tuple[float, float, float]:
    """A lab point as three floats (``None``: the origin)."""
    if type(x) is tuple:
        return x
    if x is None:
        return (0.0, 0.0, 0.0)
    a, b, c = np.asarray(x, float).reshape(3).tolist()
    return (a, b, c)


def _symmetric(e) -> np.ndarray:
    """The symmetric 3x3 matrix of the six entries ``(E11, E22, E33, E12, E13, E23)``."""
    e11, e22, e33, e12, e13, e23 = e
    return np.array([[e11, e12, e13], [e12, e22, e23], [e13, e23, e33]])


def _congruence(Rf, e) -> tuple:
    """The six entries of ``R^T E R`` for ``R``'s nine entries (rows first) and ``E``'s six
    (symmetric)."""
    e11, e22, e33, e12, e13, e23 = e
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = Rf
    cols = ((r11, r21, r31), (r12, r22, r32), (r13, r23, r33))
    Ec = [(e11 * a + e12 * b + e13 * c, e12 * a + e22 * b + e23 * c,
           e13 * a + e23 * b + e33 * c) for a, b, c in cols]

    return tuple(cols[i][0] * Ec[j][0] + cols[i][1] * Ec[j][1] + cols[i][2] * Ec[j][2]
                 for i, j in _SYMMETRIC)


def _rate(value: Any, what: str) -> float:
    try:
        g = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number, got {value!r}") from None
    if not (math.isfinite(g) and g >= 0):
        raise InputError(f"{what} must be a non-negative finite number, got {value!r}")
    return g


def _direction(v: ArrayLike, what: str) -> np.ndarray:
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
        raise InputError(f"the {what} direction must be 3 finite numbers, not all zero")
    return a / np.linalg.norm(a)


class _FlowBase:
    """What every flow shares: binding to a swimmer and the JSON form."""

    spec: str

    @property
    def has_strain(self) -> bool:
        """True when the flow strains (the swimmer's couplings are needed)."""
        raise NotImplementedError

    def local_floats(self, x: tuple[float, float, float]) -> tuple:  # pragma: no cover
        """``(U, Omega, E)`` at the point ``x`` as float triples and the strain's six entries
        ``(E11, E22, E33, E12, E13, E23)``; each flow has its own."""
        raise NotImplementedError

    def local(self, x: ArrayLike) -> LocalFlow:
        """The local linear flow at ``x``: velocity, ambient rotation and strain (arrays).

        Examples
        --------
        >>> loc = pipe_flow(1.0, 10.0).local([5.0, 0.0, 0.0])
        >>> loc.U.tolist(), loc.Omega.tolist(), float(loc.E[0, 2])
        ([0.0, 0.0, 1.5], [0.0, 0.1, 0.0], -0.1)
        """
        U, Omega, e = self.local_floats(_point(x))
        return LocalFlow(np.array(U), np.array(Omega), _symmetric(e))

    def bind(self, swimmer) -> BoundFlow:
        """The flow acting on ``swimmer`` (:class:`BoundFlow`): its strain couplings from the
        swimmer's ``[strain]`` table (an error naming ``hydro --strain`` when the flow strains
        and the table is missing) and its size checked against the channel."""
        return BoundFlow.of(self, swimmer)


@dataclasses.dataclass(frozen=True, eq=False)
class LinearFlow(_FlowBase):
    """``u(x) = U + Omega x (x - x0) + E (x - x0)`` (lab frame).

    Attributes
    ----------
    U : ndarray (3,)
        The velocity at the reference point ``x0``.
    Omega : ndarray (3,)
        The fluid's angular velocity (half the vorticity).
    E : ndarray (3, 3)
        The strain rate (symmetric, trace-free).
    spec : str
        How it was given (``"shear:2"``), for the JSON output.
    x0 : ndarray (3,)
        The reference point (default the origin).

    Examples
    --------
    >>> f = simple_shear(2.0)
    >>> f.velocity([0.0, 1.0, 0.0]).tolist(), f.needs_position
    ([2.0, 0.0, 0.0], True)
    """

    U: np.ndarray
    Omega: np.ndarray
    E: np.ndarray
    spec: str = ""
    x0: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        for name, shape in (("U", (3,)), ("Omega", (3,)), ("E", (3, 3)), ("x0", (3,))):
            object.__setattr__(self, name, np.asarray(getattr(self, name), float).reshape(shape))
        # the velocity gradient [Omega]x + E, once: u(x) = U + L (x - x0)
        object.__setattr__(self, "_gradient", hat(self.Omega) + self.E)
        object.__setattr__(self, "_strains", bool(np.any(self.E != 0)))
        E = self.E
        object.__setattr__(self, "_floats", (
            tuple(self.U.tolist()), tuple(self.Omega.tolist()),
            tuple(float(E[i, j]) for i, j in _SYMMETRIC), tuple(self.x0.tolist()),
            tuple(self._gradient.ravel().tolist())))
        object.__setattr__(self, "_varies", bool(np.any(self.Omega != 0)) or self._strains)

    @property
    def needs_position(self) -> bool:
        """True unless the flow is uniform."""
        return self._varies

    @property
    def has_strain(self) -> bool:
        """True when ``E != 0``."""
        return self._strains

    def velocity(self, x: ArrayLike) -> np.ndarray:
        """``u(x)`` (3,)."""
        r = np.asarray(x, float) - self.x0
        return self.U + _cross(self.Omega, r) + self.E @ r

    def lab_velocity(self, x):
        """``u(x)`` for a numpy vector (3,) or a CasADi column (3, 1) (MX, SX)."""
        if not _is_symbolic(x):
            return self.velocity(x)
        r = x - ca.DM(self.x0)
        return ca.DM(self.U) + ca.cross(ca.DM(self.Omega), r) + _matvec(self.E, r)

    def local_floats(self, x: tuple[float, float, float]) -> tuple:
        """:meth:`local` on floats (the same gradient everywhere; see
        :meth:`Poiseuille.local_floats`).

        Examples
        --------
        >>> U, Omega, E = simple_shear(2.0).local_floats((0.0, 1.5, 0.0))
        >>> U, Omega, E[3]
        ((3.0, 0.0, 0.0), (0.0, 0.0, -1.0), 1.0)
        """
        U, Omega, E, x0, L = self._floats
        r = (x[0] - x0[0], x[1] - x0[1], x[2] - x0[2])
        Lr = mat_vec(L, r)
        return (U[0] + Lr[0], U[1] + Lr[1], U[2] + Lr[2]), Omega, E

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return {"flow": self.spec, "U": self.U.tolist(), "Omega": self.Omega.tolist(),
                "E": self.E.tolist()}


def simple_shear(rate: float, *, flow: ArrayLike = (1.0, 0.0, 0.0),
                 gradient: ArrayLike = (0.0, 1.0, 0.0)) -> LinearFlow:
    """Simple shear ``u = rate (g . x) f`` (flow direction ``f``, gradient direction ``g``).

    Parameters
    ----------
    rate : float
        The shear rate (non-negative, finite).
    flow, gradient : array_like (3,)
        Orthogonal directions (normalised here).

    Returns
    -------
    LinearFlow
        ``Omega = -rate/2 f x g`` (the vorticity points along ``-f x g``), ``E = rate (f g^T +
        g f^T) / 2``.

    Examples
    --------
    >>> f = simple_shear(1.0)
    >>> f.Omega.tolist(), float(f.E[0, 1])
    ([0.0, 0.0, -0.5], 0.5)
    """
    g = _rate(rate, "the shear rate")
    f, n = _direction(flow, "flow"), _direction(gradient, "gradient")
    if abs(f @ n) > 1e-9:
        raise InputError("the flow and gradient directions must be orthogonal")
    return LinearFlow(U=np.zeros(3), Omega=-0.5 * g * np.cross(f, n) + 0.0,  # no -0.0
                      E=0.5 * g * (np.outer(f, n) + np.outer(n, f)), spec=f"shear:{g:g}")


def floor_shear(rate: float, *, z: float = 0.0, direction: ArrayLike = (1.0, 0.0, 0.0)
                ) -> LinearFlow:
    """Simple shear over a no-slip floor ``z = Z``: ``u = rate (x_3 - Z) f`` with ``f`` along the
    floor. An exact Stokes flow that satisfies no slip on the floor (the ambient flow of a
    swimmer above it; :meth:`BoundFlow.check_wall` accepts it with a floor at ``Z``).

    Parameters
    ----------
    rate : float
        The shear rate (non-negative, finite).
    z : float
        The floor's height ``Z``.
    direction : array_like (3,)
        The flow direction ``f``, parallel to the floor.

    Returns
    -------
    LinearFlow

    Examples
    --------
    >>> f = floor_shear(2.0, z=-1.0)
    >>> f.velocity([0.0, 0.0, -1.0]).tolist(), f.velocity([5.0, 3.0, 1.0]).tolist()
    ([0.0, 0.0, 0.0], [4.0, 0.0, 0.0])
    """
    z = float(z)
    if not math.isfinite(z):
        raise InputError(f"the floor's height must be finite, got {z!r}")
    shear = simple_shear(rate, flow=direction, gradient=(0.0, 0.0, 1.0))
    return dataclasses.replace(shear, x0=np.array([0.0, 0.0, z]))


@dataclasses.dataclass(frozen=True, eq=False)
class FloorShearResponse:
    """A rigid multiblob body in the shear ``u = z e_f`` over the floor ``z = 0`` (unit shear
    rate, viscosity 1; wall axes, the reference point at ``(0, 0, height)``).

    Attributes
    ----------
    success : bool
    message : str
    height, tilt : float
        The pose (:class:`symswim.fluid.Wall`).
    direction : ndarray (3,)
        The flow direction ``f`` (along the floor).
    force, torque : ndarray (3,)
        On the body held fixed near the floor (about the reference point).
    velocity, rotation : ndarray (3,)
        The force- and torque-free body near the floor.
    velocity_free, rotation_free : ndarray (3,)
        The same blobs, same pose, without the floor: the free-space response
        ``u(x0) + G : E``, ``Omega + H : E`` that :class:`symswim.environment.Environment` adds
        above a floor (the approximation this measures).
    n_blobs : int

    Examples
    --------
    See :func:`floor_shear_response`.
    """

    success: bool
    message: str
    height: float
    tilt: float
    direction: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    velocity: np.ndarray
    rotation: np.ndarray
    velocity_free: np.ndarray
    rotation_free: np.ndarray
    n_blobs: int

    @property
    def errors(self) -> dict[str, float]:
        """The free-space approximation's relative errors: ``translation`` ``|V_free - V| /
        |V|`` and ``rotation`` ``|Omega_free - Omega| / |Omega|``."""
        return {"translation": float(np.linalg.norm(self.velocity_free - self.velocity)
                                     / np.linalg.norm(self.velocity)),
                "rotation": float(np.linalg.norm(self.rotation_free - self.rotation)
                                  / np.linalg.norm(self.rotation))}

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        d = {k: getattr(self, k) for k in ("success", "message", "height", "tilt", "n_blobs")}
        for k in ("direction", "force", "torque", "velocity", "rotation", "velocity_free",
                  "rotation_free"):
            d[k] = getattr(self, k).tolist()
        return {**d, "errors": self.errors if self.success else None}


def floor_shear_response(body: BlobBody, *, height: float, tilt: float = 0.0,
                         direction: ArrayLike = (1.0, 0.0, 0.0)) -> FloorShearResponse:
    """The near-floor response of a rigid multiblob body to the floor's shear ``u = z e_f``
    (unit rate), by the Rotne-Prager-Blake blob model (:mod:`symswim.fluid.blobs`), and the same
    without the floor.

    With the blob mobility ``N`` (RPB above the floor, RPY without it), the rigid-motion matrix
    ``K`` and the ambient velocity ``u_b`` at the blobs (Faxen's ``a^2/6`` Laplacian of a
    linear flow is zero), the body held fixed feels ``(F, T) = K^T N^-1 u_b`` and the free body
    moves with ``V = (K^T N^-1 K)^-1 K^T N^-1 u_b``. A sphere's ``F`` and ``T`` are Goldman,
    Cox & Brenner's (1967) ``6 pi a h f*`` and ``4 pi a^3 t*`` (docs/flows.md compares them).

    Parameters
    ----------
    body : BlobBody
        From :func:`symswim.fluid.blob_body`.
    height : float
        Height of the reference point above the floor.
    tilt : float
        Degrees about the wall's ``y`` axis (:class:`symswim.fluid.Wall`).
    direction : array_like (3,)
        The flow direction along the floor (wall axes, ``z`` component zero).

    Returns
    -------
    FloorShearResponse
        ``success`` False (NaN vectors) when a blob lies less than a blob radius above the
        floor.

    Examples
    --------
    A sphere two radii up translates slower than the flow at its centre (``U < h``) and turns
    slower than half the vorticity:

    >>> from symswim.fluid.blobs import blob_body
    >>> from symswim.shapes import Sphere
    >>> r = floor_shear_response(blob_body(Sphere(1.0), spacing=0.5), height=2.0)
    >>> round(float(r.velocity[0]) / 2.0, 3), round(float(r.rotation[1]), 3)
    (0.964, 0.483)
    >>> round(float(r.velocity_free[0]) / 2.0, 3), round(float(r.rotation_free[1]), 3)
    (1.0, 0.501)
    """
    f = _direction(direction, "flow")
    if abs(f[2]) > 1e-12:
        raise InputError("the floor's shear flows along the floor: the direction's z must be 0")
    Q, t = Wall(height, tilt).pose(body.reference_point)
    x, x0 = body.positions @ Q.T + t, Q @ body.reference_point + t
    n = len(x)
    if not np.all(x[:, 2] >= body.radius):
        nan = np.full(3, math.nan)
        return FloorShearResponse(False, f"a blob lies less than a blob radius above the floor "
                                  f"(lowest centre z = {float(x[:, 2].min()):.3g}): raise the "
                                  "body or refine the blobs", float(height), float(tilt), f,
                                  nan, nan, nan, nan, nan, nan, n)
    K = rigid_motion_matrix(x, x0).reshape(3 * n, 6)
    u = (x[:, 2:3] * f).ravel()
    out = []
    for N in (rpb_mobility(x, body.radius), rpy_mobility(x, body.radius)):
        NK = np.linalg.solve(N, np.column_stack([K, u]))
        D, F = K.T @ NK[:, :6], K.T @ NK[:, 6]
        out.append((F, np.linalg.solve((D + D.T) / 2, F)))
    (F, V), (_, V0) = out
    return FloorShearResponse(True, "", float(height), float(tilt), f, F[:3], F[3:], V[:3],
                              V[3:], V0[:3], V0[3:], n)


@dataclasses.dataclass(frozen=True, eq=False)
class Poiseuille(_FlowBase):
    """Plane (``kind = "channel"``) or pipe (``"pipe"``) Poiseuille flow, linearised about the
    swimmer's position (module docstring).

    Attributes
    ----------
    kind : str
        ``"channel"`` or ``"pipe"``.
    mean : float
        The mean velocity over the cross-section (``>= 0``).
    width : float
        The channel's half-width ``h`` or the pipe's radius ``a`` (``> 0``).
    direction : ndarray (3,)
        The flow direction ``f`` (default lab z, the fixed field axis).
    gradient : ndarray (3,)
        The channel's wall normal ``g`` (perpendicular to ``f``; unused by a pipe).
    centre : ndarray (3,)
        A point of the mid-plane or of the centreline.
    spec : str

    Examples
    --------
    A pipe of radius 10 with mean flow 1: twice the mean on the centreline, half-way out
    ``u = 1.5``, and the vorticity ``du/dr = -4 MEAN r / a^2``:

    >>> p = pipe_flow(1.0, 10.0)
    >>> p.velocity([0.0, 0.0, 3.0]).tolist(), p.velocity([5.0, 0.0, 0.0]).tolist()
    ([0.0, 0.0, 2.0], [0.0, 0.0, 1.5])
    >>> p.local([5.0, 0.0, 0.0]).Omega.tolist()
    [0.0, 0.1, 0.0]
    """

    kind: str
    mean: float
    width: float
    direction: np.ndarray = dataclasses.field(default_factory=lambda: _Z.copy())
    gradient: np.ndarray = dataclasses.field(default_factory=lambda: np.array([1.0, 0, 0]))
    centre: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    spec: str = ""

    def __post_init__(self):
        if self.kind not in ("channel", "pipe"):
            raise InputError(f"a Poiseuille flow is a channel or a pipe, got {self.kind!r}")
        f = _direction(self.direction, "flow")
        g = _direction(self.gradient, "gradient")
        if self.kind == "channel" and abs(f @ g) > 1e-9:
            raise InputError("the channel's flow and gradient directions must be orthogonal")
        c = np.asarray(self.centre, float).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise InputError("the channel's centre must be 3 finite numbers")
        width = _rate(self.width, "the half-width" if self.kind == "channel" else "the radius")
        if width == 0:
            raise InputError(f"the {self.kind} must have a positive width, got {self.width!r}")
        for name, value in (("mean", _rate(self.mean, "the mean flow")), ("width", width),
                            ("direction", f), ("gradient", g), ("centre", c)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_floats", {k: tuple(v.tolist()) for k, v in
                                             (("direction", f), ("gradient", g), ("centre", c))})

    @property
    def peak(self) -> float:
        """The centreline (mid-plane) velocity: 3/2 (channel) or 2 (pipe) times the mean."""
        return (1.5 if self.kind == "channel" else 2.0) * self.mean

    @property
    def needs_position(self) -> bool:
        """Always True: the flow varies across the channel."""
        return True

    @property
    def has_strain(self) -> bool:
        """True unless the flow is at rest."""
        return self.mean > 0

    def offset(self, x):
        """The part of ``x - c`` across the flow: along ``g`` (channel) or perpendicular to
        the centreline (pipe); numpy or CasADi."""
        r = (x - ca.DM(self.centre)) if _is_symbolic(x) else np.asarray(x, float) - self.centre
        if self.kind == "channel":
            return _dot(self.gradient, r) * (ca.DM(self.gradient) if _is_symbolic(x)
                                             else self.gradient)
        return r - _dot(self.direction, r) * (ca.DM(self.direction) if _is_symbolic(x)
                                              else self.direction)

    def distance(self, x: ArrayLike) -> float:
        """The distance of ``x`` from the mid-plane or the centreline."""
        return float(np.linalg.norm(self.offset(x)))

    def velocity(self, x: ArrayLike) -> np.ndarray:
        """``u(x)`` (3,)."""
        return self.lab_velocity(np.asarray(x, float))

    def lab_velocity(self, x):
        """``u(x)`` for a numpy vector (3,) or a CasADi column (3, 1) (MX, SX)."""
        r = self.offset(x)
        rr = ca.dot(r, r) if _is_symbolic(x) else float(r @ r)
        speed = self.peak * (1.0 - rr / self.width**2)
        return speed * (ca.DM(self.direction) if _is_symbolic(x) else self.direction)

    def local_floats(self, x: tuple[float, float, float]) -> tuple:
        """The exact local velocity, rotation and strain at the point ``x`` (three floats):
        ``(U, Omega, E)`` as float triples and the strain's six entries ``(E11, E22, E33, E12,
        E13, E23)``; :meth:`local` gives the arrays.

        Examples
        --------
        >>> p = pipe_flow(1.0, 10.0)
        >>> U, Omega, E = p.local_floats((5.0, 0.0, 0.0))
        >>> U, Omega, E[4]
        ((0.0, 0.0, 1.5), (0.0, 0.1, 0.0), -0.1)
        """
        f1, f2, f3 = self._floats["direction"]
        o1, o2, o3 = self._offset_floats(x)
        k = -2.0 * self.peak / self.width**2
        s1, s2, s3 = k * o1, k * o2, k * o3                     # grad u = f s^T
        u = self.peak * (1.0 - (o1 * o1 + o2 * o2 + o3 * o3) / self.width**2)
        return ((u * f1, u * f2, u * f3),
                (0.5 * (s2 * f3 - s3 * f2) + 0.0, 0.5 * (s3 * f1 - s1 * f3) + 0.0,
                 0.5 * (s1 * f2 - s2 * f1) + 0.0),
                (f1 * s1, f2 * s2, f3 * s3, 0.5 * (f1 * s2 + s1 * f2), 0.5 * (f1 * s3 + s1 * f3),
                 0.5 * (f2 * s3 + s2 * f3)))

    def _offset_floats(self, x):
        """:meth:`offset` of a point given as three floats, as three floats."""
        c1, c2, c3 = self._floats["centre"]
        r1, r2, r3 = x[0] - c1, x[1] - c2, x[2] - c3
        if self.kind == "channel":
            g1, g2, g3 = self._floats["gradient"]
            d = g1 * r1 + g2 * r2 + g3 * r3
            return d * g1, d * g2, d * g3
        f1, f2, f3 = self._floats["direction"]
        d = f1 * r1 + f2 * r2 + f3 * r3
        return r1 - d * f1, r2 - d * f2, r3 - d * f3

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        d = {"flow": self.spec, "kind": self.kind, "mean": self.mean, "peak": self.peak,
             "direction": self.direction.tolist(), "centre": self.centre.tolist(),
             ("half_width" if self.kind == "channel" else "radius"): self.width}
        if self.kind == "channel":
            d["gradient"] = self.gradient.tolist()
        return d


def channel_flow(mean: float, half_width: float, *, direction: ArrayLike = (0.0, 0.0, 1.0),
                 gradient: ArrayLike = (1.0, 0.0, 0.0),
                 centre: ArrayLike = (0.0, 0.0, 0.0)) -> Poiseuille:
    """Plane Poiseuille flow between walls at ``g . (x - c) = +-half_width``.

    Parameters
    ----------
    mean, half_width : float
    direction, gradient, centre : array_like (3,)

    Returns
    -------
    Poiseuille

    Examples
    --------
    >>> c = channel_flow(2.0, 4.0)
    >>> c.peak, c.velocity([2.0, 0.0, 0.0]).tolist()
    (3.0, [0.0, 0.0, 2.25])
    """
    return Poiseuille("channel", mean, half_width, direction=np.asarray(direction, float),
                      gradient=np.asarray(gradient, float), centre=np.asarray(centre, float),
                      spec=f"channel:{float(mean):g},{float(half_width):g}")


def pipe_flow(mean: float, radius: float, *, direction: ArrayLike = (0.0, 0.0, 1.0),
              centre: ArrayLike = (0.0, 0.0, 0.0)) -> Poiseuille:
    """Pipe Poiseuille flow about the centreline through ``centre`` along ``direction``.

    Parameters
    ----------
    mean, radius : float
    direction, centre : array_like (3,)

    Returns
    -------
    Poiseuille

    Examples
    --------
    >>> pipe_flow(1.0, 2.0).velocity([0.0, 2.0, 0.0]).tolist()
    [0.0, 0.0, 0.0]
    """
    d = _direction(direction, "flow")
    g = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    return Poiseuille("pipe", mean, radius, direction=d, gradient=g / np.linalg.norm(g),
                      centre=np.asarray(centre, float),
                      spec=f"pipe:{float(mean):g},{float(radius):g}")


class _Units(NamedTuple):
    rate: float       # [1/s] per unit rate of the paper (1/t_c)
    speed: float      # [m/s] per unit speed (l/t_c)
    length: float     # [m] per unit length (l)


def _quantity(text: str, dimension: str, scale, what: str) -> float:
    """A number in the paper's units, or a unit string converted with ``scale``."""
    text = text.strip()
    try:
        return _rate(text, what)
    except InputError:
        if not text or not any(c.isalpha() for c in text) or text.lower() in ("nan", "inf",
                                                                                 "-inf"):
            raise
    from ..units import parse_quantity  # deferred: pint only for unit strings

    if scale is None:
        raise InputError(f"{what} {text!r}: unit strings need the swimmer's [physical] table "
                         "and the field (--field)")
    value = parse_quantity(text, {"rate": "frequency"}.get(dimension, dimension),
                           allow_zero=True)
    unit = {"rate": 1.0 / scale.time, "speed": scale.velocity, "length": scale.length}
    return value / unit[dimension] * (2 * math.pi if what == "the rotation rate" else 1.0)


def _values(values: str, n: int, kind: str, usage: str) -> list[str]:
    parts = [v for v in values.split(",")]
    if len(parts) != n or not all(p.strip() for p in parts):
        raise InputError(f"{kind} flow: give {usage}, got {values!r}")
    return parts


def parse_flow(spec: str, *, scale=None, direction: ArrayLike | None = None,
               gradient: ArrayLike | None = None) -> LinearFlow | Poiseuille:
    """The flow of a ``--flow`` option.

    ``uniform:UX,UY,UZ``; ``rotation:RATE`` (rigid rotation about lab z, the fixed field's
    axis, at RATE, in the field's sense when positive); ``shear:RATE`` (``u = RATE y e_x``
    unless ``direction``/``gradient`` say otherwise); ``channel:MEAN,HALF_WIDTH`` and
    ``pipe:MEAN,RADIUS`` (Poiseuille flow along lab z unless ``direction`` says otherwise; the
    channel's walls normal to lab x unless ``gradient``). Numbers are in the paper's units
    (``l``, ``t_c``); with ``scale`` (a :class:`symswim.swimmer.Scaling`) unit strings are
    accepted too: rates ``10/s`` (a rotation rate also ``2Hz`` or ``3rad/s``), speeds
    ``100um/s``, lengths ``50um``.

    Parameters
    ----------
    spec : str
        ``KIND:VALUES``.
    scale : Scaling, optional
    direction, gradient : array_like (3,), optional

    Returns
    -------
    LinearFlow or Poiseuille

    Raises
    ------
    InputError
        An unknown kind, a negative or non-finite rate, a malformed value.

    Examples
    --------
    >>> parse_flow("rotation:0.5").Omega.tolist()
    [0.0, 0.0, 0.5]
    >>> parse_flow("pipe:0.001,13.7").peak
    0.002
    >>> parse_flow("vortex:1")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: unknown flow kind 'vortex' (known: uniform, rotation, ...)
    """
    kind, _, values = str(spec).partition(":")
    kind = kind.strip()
    if kind not in FLOW_KINDS:
        raise InputError(f"unknown flow kind {kind!r} (known: {', '.join(FLOW_KINDS)})")
    if kind in ("channel", "pipe"):
        what = "HALF_WIDTH" if kind == "channel" else "RADIUS"
        mean, width = _values(values, 2, kind, f"MEAN,{what}")
        mean = _quantity(mean, "speed", scale, "the mean flow")
        width = _quantity(width, "length", scale, f"the {what.lower().replace('_', '-')}")
        d = {} if direction is None else {"direction": direction}
        flow = (channel_flow(mean, width, **d, **({} if gradient is None else
                                                  {"gradient": gradient}))
                if kind == "channel" else pipe_flow(mean, width, **d))
    elif kind == "shear":
        rate = _quantity(values, "rate", scale, "the shear rate")
        flow = simple_shear(rate, **({} if direction is None else {"flow": direction}),
                            **({} if gradient is None else {"gradient": gradient}))
    elif kind == "rotation":
        rate = _quantity(values, "rate", scale, "the rotation rate")
        flow = LinearFlow(U=np.zeros(3), Omega=rate * _Z, E=np.zeros((3, 3)))
    else:
        U = np.array([_signed(v, scale) for v in _values(values, 3, "uniform", "UX,UY,UZ")])
        flow = LinearFlow(U=U, Omega=np.zeros(3), E=np.zeros((3, 3)))
    return dataclasses.replace(flow, spec=str(spec))


def _signed(text: str, scale) -> float:
    """A velocity component (any sign) of a uniform flow."""
    t = text.strip()
    negative = t.startswith("-")
    try:
        value = _quantity(t[1:] if negative else t, "speed", scale, "a uniform flow component")
    except InputError as exc:
        raise InputError(f"uniform flow: give 3 finite numbers UX,UY,UZ ({exc})") from None
    return -value if negative else value


# -- the [strain] table of the swimmer file -------------------------------------------------------
def strain_table(couplings: StrainCouplings) -> dict[str, Any]:
    """The swimmer file's ``[strain]`` table: the two 3x3x3 tensors flattened in C order
    (``G[i, j, k]`` at ``9 i + 3 j + k``), their error estimate and the reference point.

    Parameters
    ----------
    couplings : StrainCouplings

    Returns
    -------
    dict
        ``translation``, ``rotation`` (27 numbers each), ``error_estimate`` (left out when
        unknown), ``reference_point``.

    Examples
    --------
    >>> from symswim.hydro import resistance
    >>> from symswim.shapes import Sphere
    >>> t = strain_table(resistance(Sphere(1.0), panels=60, strain=True).strain)
    >>> sorted(t), len(t["rotation"])
    (['error_estimate', 'reference_point', 'rotation', 'translation'], 27)
    """
    table = {"translation": couplings.translation.ravel().tolist(),
             "rotation": couplings.rotation.ravel().tolist(),
             "error_estimate": float(couplings.error_estimate),
             "reference_point": couplings.reference_point.tolist()}
    if not math.isfinite(table["error_estimate"]):   # unknown (TOML has no NaN)
        del table["error_estimate"]
    return table


def strain_from_table(table: Mapping[str, Any], *, where: str = "[strain]") -> StrainCouplings:
    """The :class:`~symswim.hydro.StrainCouplings` of a ``[strain]`` table (see
    :func:`strain_table`); the tensors' symmetric trace-free part in ``j, k`` is kept.

    Parameters
    ----------
    table : mapping
    where : str
        Name of the source, for error messages.

    Returns
    -------
    StrainCouplings

    Examples
    --------
    >>> from symswim.hydro import resistance
    >>> from symswim.shapes import Sphere
    >>> c = resistance(Sphere(1.0), panels=60, strain=True).strain
    >>> bool(np.allclose(strain_from_table(strain_table(c)).matrix, c.matrix))
    True
    """
    extra = set(table) - {"translation", "rotation", "error_estimate", "reference_point"}
    if extra:
        raise InputError(f"{where}: unknown key(s) {', '.join(sorted(extra))}")
    try:
        G, H = (np.asarray(table[k], float).reshape(3, 3, 3) for k in ("translation", "rotation"))
        x0 = np.asarray(table.get("reference_point", [0.0, 0.0, 0.0]), float).reshape(3)
        err = float(table.get("error_estimate", math.nan))
    except KeyError as exc:
        raise InputError(f"{where}: missing {exc.args[0]!r}") from None
    except (TypeError, ValueError):
        raise InputError(f"{where}: translation and rotation must be 27 numbers each, "
                         "reference_point 3") from None
    if not (np.all(np.isfinite(G)) and np.all(np.isfinite(H)) and np.all(np.isfinite(x0))):
        raise InputError(f"{where}: the couplings must be finite")
    matrix = np.vstack([np.einsum("ijk,ajk->ia", T, STRAIN_BASIS) for T in (G, H)])
    return StrainCouplings(success=True, message="", matrix=matrix, error_estimate=err,
                           errors=MappingProxyType({}), reference_point=x0, size=math.nan,
                           levels=())


# -- the flow bound to one swimmer ----------------------------------------------------------------
def with_strain(swimmer, couplings):
    """``swimmer`` carrying the strain couplings ``couplings`` (its ``[strain]`` table), e.g.
    those of ``resistance(shape, strain=True).strain`` for a swimmer file from the paper.

    Parameters
    ----------
    swimmer : Swimmer
    couplings : StrainCouplings
        About the swimmer's reference point, in its body frame and length unit.

    Returns
    -------
    Swimmer

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.hydro import resistance
    >>> from symswim.shapes import Sphere
    >>> c = resistance(Sphere(1.0), panels=60, strain=True).strain
    >>> sorted(with_strain(load_swimmer("A"), c).metadata["strain"])[:2]
    ['error_estimate', 'reference_point']
    """
    return dataclasses.replace(swimmer, metadata=MappingProxyType(
        {**swimmer.metadata, "strain": strain_table(couplings)}))


def swimmer_size(swimmer) -> float:
    """The swimmer's half-size ``b``: the largest distance of its surface from its reference
    point when the swimmer file has a ``[geometry]`` table, else its Stokes radius
    ``tr(D11) / (18 pi)`` (viscosity 1).

    Parameters
    ----------
    swimmer : Swimmer

    Returns
    -------
    float

    Examples
    --------
    Swimmer A's helix reaches 1.6 l from its centroid:

    >>> from symswim import load_swimmer
    >>> round(swimmer_size(load_swimmer("A")), 2)
    1.6
    """
    geometry = swimmer.metadata.get("geometry")
    if geometry is not None:
        ref = swimmer.metadata.get("hydro", {}).get("reference_point")
        return _geometric_size(_frozen(geometry), None if ref is None else tuple(ref))
    D11 = np.asarray(swimmer.drag[0], float)
    return float(np.trace(D11) / (18.0 * math.pi))


def _frozen(mapping):
    return tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in mapping.items()))


@functools.lru_cache(maxsize=16)
def _geometric_size(geometry, ref) -> float:
    """The largest distance of the surface from ``ref`` (default its centroid); cached: the
    mesh costs 0.5 s for a helix and every binding asks."""
    from ..shapes import shape_from_geometry  # deferred: meshing only when a size is asked

    shape = shape_from_geometry({k: list(v) if isinstance(v, tuple) else v for k, v in geometry})
    coarse = shape.surface(1e3)  # the coarsest mesh: for the body's scale only
    surface = shape.surface(0.1 * math.sqrt(coarse.area / (4 * math.pi)))
    centre = surface.centroid if ref is None else np.asarray(ref, float)
    return float(np.max(np.linalg.norm(surface.nodes.reshape(-1, 3) - centre, axis=1)))


@dataclasses.dataclass(frozen=True, eq=False)
class BoundFlow:
    """A flow acting on one swimmer: the ``flow`` of :class:`symswim.environment.Environment`.

    Attributes
    ----------
    flow : LinearFlow or Poiseuille
    couplings : ndarray (6, 9) or None
        The swimmer's strain couplings in the body frame, ``[G; H]`` with the strain's indices
        ``j, k`` flattened (C order): ``q = couplings @ E_b.ravel()`` (from
        :attr:`symswim.hydro.StrainCouplings.matrix` and the basis; ``None`` when the flow does
        not strain).
    size : float
        The swimmer's half-size ``b`` (:func:`swimmer_size`; NaN for a linear flow).
    linearisation_error : float
        ``(b / h)^2`` in a channel or pipe (the relative velocity error of the linearisation
        over the body; 0 for a linear flow, which is exact).

    Examples
    --------
    A uniform flow carries the swimmer and needs no couplings:

    >>> from symswim import load_swimmer
    >>> b = parse_flow("uniform:0,0,-1").bind(load_swimmer("A"))
    >>> b.body_rates(np.zeros(3), np.eye(3), 0.0).v.tolist(), b.needs_position
    ([0.0, 0.0, -1.0], False)
    >>> parse_flow("shear:1").bind(load_swimmer("A"))
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: swimmer 'A' has no strain couplings ... hydro ... --strain ...
    """

    flow: LinearFlow | Poiseuille
    couplings: np.ndarray | None
    size: float = math.nan
    linearisation_error: float = 0.0

    def __post_init__(self):
        # the couplings on the strain's six independent entries (E11, E22, E33, E12, E13,
        # E23): the off-diagonal columns of the (6, 9) matrix added in pairs
        C = None if self.couplings is None else np.asarray(self.couplings, float)
        object.__setattr__(self, "_couplings6", None if C is None else tuple(
            tuple(row) for row in np.column_stack(
                [C[:, 3 * i + j] + (C[:, 3 * j + i] if i != j else 0.0)
                 for i, j in _SYMMETRIC]).tolist()))

    @classmethod
    def of(cls, flow, swimmer) -> BoundFlow:
        """Bind ``flow`` to ``swimmer`` (see :meth:`LinearFlow.bind`): the channel's width
        first, then the strain couplings."""
        b, error = math.nan, 0.0
        if isinstance(flow, Poiseuille):
            b = swimmer_size(swimmer)
            if flow.width <= b:
                what = "half-width" if flow.kind == "channel" else "radius"
                raise InputError(f"the {flow.kind}'s {what} {flow.width:g} is not larger than "
                                 f"the swimmer's half-size {b:.3g} (units l): the swimmer does "
                                 "not fit and the flow cannot be linearised over it")
            error = (b / flow.width) ** 2
        couplings = None
        if flow.has_strain:
            table = swimmer.metadata.get("strain")
            if table is None:
                raise InputError(f"swimmer {swimmer.name!r} has no strain couplings (no "
                                 f"[strain] table), which the flow {flow.spec!r} needs; make "
                                 f"them with {STRAIN_HOW}")
            # contracted with the basis once: q = C : (R^T E R) is then one (6, 9) product
            couplings = np.einsum("ia,ajk->ijk", np.asarray(strain_from_table(table).matrix,
                                                            float), STRAIN_BASIS).reshape(6, 9)
        return cls(flow, couplings, b, error)

    @property
    def needs_position(self) -> bool:
        """Whether the response depends on the position."""
        return self.flow.needs_position

    @property
    def spec(self) -> str:
        """The flow as given."""
        return self.flow.spec

    def lab_velocity(self, x):
        """The flow's velocity at ``x`` (numpy or CasADi; :meth:`LinearFlow.lab_velocity`)."""
        return self.flow.lab_velocity(x)

    def check_position(self, x: ArrayLike) -> None:
        """Refuse a reference point whose body would cross a wall of the channel."""
        if isinstance(self.flow, Poiseuille):
            r = self.flow.distance(x)
            if r + self.size >= self.flow.width:
                raise InputError(f"the swimmer at distance {r:.4g} from the {self.flow.kind}'s "
                                 f"centre, half-size {self.size:.3g}, crosses its wall at "
                                 f"{self.flow.width:g}")

    def check_wall(self, wall) -> None:
        """Refuse a flow that a floor ``z = wall.z`` cannot bound: a flow above a no-slip floor
        must vanish on it, which among the flows here only the floor's shear
        (:func:`floor_shear`, ``u = rate (z - Z) f``) does. A wall without a height ``z``
        (not a floor) is not checked.

        Examples
        --------
        >>> from types import SimpleNamespace
        >>> from symswim import load_swimmer
        >>> A = load_swimmer("A")
        >>> parse_flow("uniform:0,0,0").bind(A).check_wall(SimpleNamespace(z=0.0))
        >>> parse_flow("rotation:0.1").bind(A).check_wall(SimpleNamespace(z=0.0))
        Traceback (most recent call last):
        ...
        symswim.errors.InputError: the flow 'rotation:0.1' does not vanish on the floor ...
        """
        z = getattr(wall, "z", None)
        if z is None:
            return
        f = self.flow
        ok = isinstance(f, LinearFlow) and np.allclose(f._gradient[:, :2], 0.0, atol=0.0) \
            and np.allclose(f.velocity([0.0, 0.0, float(z)]), 0.0, atol=1e-15)
        if not ok:
            raise InputError(f"the flow {self.spec!r} does not vanish on the floor z = {z:g} "
                             "(no slip): above a floor only its shear u = RATE (z - Z) e_x is "
                             "an exact flow (floor_shear; --flow=shear:RATE with --wall)")

    def body_rates(self, x: ArrayLike, R: np.ndarray, t: float = 0.0) -> FlowRates:
        """``(v_b, omega_b)``: the force- and torque-free response at the pose ``(x, R)``,
        body components (``t`` unused: the flows are steady)."""
        v, omega = self.body_rates_floats(x, tuple(np.asarray(R, float).ravel().tolist()), t)
        return FlowRates(np.array(v), np.array(omega))

    def body_rates_floats(self, x, Rf, t: float = 0.0) -> tuple:
        """:meth:`body_rates` on floats, for the right-hand side's inner loop
        (:meth:`symswim.environment.Environment.lab_rhs`): ``x`` three floats (or ``None``
        for a uniform flow), ``Rf`` the nine entries of ``R`` (rows first); returns the float
        triples ``(v_b, omega_b)``: ``v_b = R^T u + G : E_b``, ``omega_b = R^T Omega + H :
        E_b`` with ``E_b = R^T E R``.

        Examples
        --------
        >>> from symswim import load_swimmer
        >>> b = parse_flow("uniform:0,0,-1").bind(load_swimmer("A"))
        >>> b.body_rates_floats(None, (1, 0, 0, 0, 1, 0, 0, 0, 1))
        ((0.0, 0.0, -1.0), (0.0, 0.0, 0.0))
        """
        U, Omega, e = self.flow.local_floats(_point(x))
        v, omega = mat_t_vec(Rf, U), mat_t_vec(Rf, Omega)
        if self._couplings6 is None:
            return v, omega
        eb = _congruence(Rf, e)
        e1, e2, e3, e4, e5, e6 = eb
        q = [c[0] * e1 + c[1] * e2 + c[2] * e3 + c[3] * e4 + c[4] * e5 + c[5] * e6
             for c in self._couplings6]
        return ((v[0] + q[0], v[1] + q[1], v[2] + q[2]),
                (omega[0] + q[3], omega[1] + q[4], omega[2] + q[5]))

    def as_dict(self) -> dict[str, Any]:
        """The flow's JSON form with the size and the linearisation error."""
        d = self.flow.as_dict()
        if isinstance(self.flow, Poiseuille):
            d.update(swimmer_size=self.size, linearisation_error=self.linearisation_error)
        return d

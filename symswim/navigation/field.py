"""The moving-axis field: a field rotating on a cone about an axis ``n(t)`` that is a control.

Model (issue 27 item 1; derivation in ``docs/navigation.md``)
-------------------------------------------------------------
The field (units of its magnitude ``|B|``) is

    B(t) = cos psi n + sin psi (cos chi u + sin chi w),     dchi/dt = Ma,

with ``(u, w, n)`` a right-handed orthonormal frame ``F = [u w n]`` carried along with ``n``
without twist: its angular velocity ``Omega_F = n x dn/dt`` has no component along ``n``. The
field is then ``B = G b(psi)`` with the *magnetic frame* ``G = F R3(chi)`` and ``b = (sin psi,
0, cos psi)``; for a fixed axis ``n = e_z`` (``F = I``) ``G = R3(chi)`` is the magnetic frame of
:mod:`symswim.dynamics` and ``chi`` its field angle ``phi_B``.

The axis history is a :class:`AxisPath`: unit vectors ``n_k`` at times ``t_k``, joined by
great-circle arcs run at constant angular rate. On each arc ``n`` turns about the fixed unit
normal ``a_k = n_k x n_k+1 / |.|`` (perpendicular to ``n``), so the twist-free transport is the
rigid rotation ``F(t) = Rot(a_k, W_k (t - t_k)) F_k``: exact, no integration. A constant turn at
rate ``W`` about a fixed perpendicular is one such path (:meth:`AxisPath.turning`).
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from typing import NamedTuple

import numpy as np

from ..dynamics import PiecewiseConstant
from ..errors import InputError
from ..linalg import hat, unit

__all__ = ["rotation_about", "default_frame", "AxisPath", "MovingAxisField", "rz", "AxisFrame",
           "Driving", "MagneticFrame"]


class AxisFrame(NamedTuple):
    """The axis frame ``F = [u w n]`` at a time and its lab angular velocity ``omega``."""

    F: np.ndarray
    omega: np.ndarray


class Driving(NamedTuple):
    """The field's rate ``Ma``, cone angle ``cos_psi`` and angle ``chi`` at a time."""

    Ma: float
    cos_psi: float
    chi: float


class MagneticFrame(NamedTuple):
    """The magnetic frame ``G = F R3(chi)``, its lab angular velocity and ``cos psi``."""

    G: np.ndarray
    omega: np.ndarray
    cos_psi: float


def rotation_about(axis, angle: float) -> np.ndarray:
    """The rotation matrix by ``angle`` about the unit vector ``axis`` (Rodrigues).

    Examples
    --------
    >>> rotation_about([0.0, 0.0, 1.0], math.pi / 2).round(12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    K = hat(np.asarray(axis, dtype=float))
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def rz(chi: float) -> np.ndarray:
    """``R3(chi)``, the rotation by ``chi`` about ``e_z``.

    Examples
    --------
    >>> rz(0.0).tolist() == np.eye(3).tolist()
    True
    """
    return rotation_about((0.0, 0.0, 1.0), chi)


def default_frame(n) -> np.ndarray:
    """``F0 = [u w n]``: the image of ``(e_x, e_y, e_z)`` under the smallest rotation taking
    ``e_z`` to ``n`` (for ``n = -e_z``: the half turn about ``e_x``). ``F0 = I`` for
    ``n = e_z``, the convention of :mod:`symswim.dynamics` and :mod:`symswim.protocol`.

    Examples
    --------
    >>> default_frame([0.0, 0.0, 1.0]).tolist() == np.eye(3).tolist()
    True
    >>> default_frame([1.0, 0.0, 0.0]).round(12)[:, 2].tolist()
    [1.0, 0.0, 0.0]
    """
    n = unit(n, "the axis")
    ez = np.array([0.0, 0.0, 1.0])
    c = float(n @ ez)
    if c < -1.0 + 1e-15:
        return rotation_about((1.0, 0.0, 0.0), math.pi)
    k = np.cross(ez, n)
    s = float(np.linalg.norm(k))
    if s == 0.0:
        return np.eye(3)
    return rotation_about(k / s, math.atan2(s, c))


@dataclasses.dataclass(frozen=True, eq=False)
class AxisPath:
    """An axis history ``n(t)``: unit vectors ``axes[k]`` at times ``t[k]`` joined by
    great-circle arcs at constant rate, with the frame ``(u, w)`` carried without twist.

    Before ``t[0]`` and after ``t[-1]`` the axis is held. Two consecutive axes must not be
    opposite (the arc between them is not defined).

    Parameters
    ----------
    t : array_like (K+1,)
        Increasing times (units ``t_c``).
    axes : array_like (K+1, 3)
        The axis at each time (normalised here).
    frame0 : array_like (3, 3), optional
        ``F(t[0]) = [u w n]``; default :func:`default_frame` of ``axes[0]``. Its last column
        must be ``axes[0]``.

    Examples
    --------
    A quarter turn from ``e_z`` to ``e_y`` in 10 time units: ``n`` turns about ``-e_x``, ``u``
    stays ``e_x`` (no twist):

    >>> p = AxisPath(t=[0.0, 10.0], axes=[[0, 0, 1], [0, 1, 0]])
    >>> F, Om = p.frame(5.0)
    >>> F[:, 2].round(6).tolist(), F[:, 0].round(6).tolist(), Om.round(6).tolist()
    ([0.0, 0.707107, 0.707107], [1.0, 0.0, 0.0], [-0.15708, 0.0, 0.0])
    """

    t: np.ndarray
    axes: np.ndarray
    frame0: np.ndarray | None = None

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float).reshape(-1)
        axes = np.asarray(self.axes, dtype=float)
        if t.size < 1 or axes.shape != (t.size, 3):
            raise InputError(f"an axis path needs K+1 times and (K+1, 3) axes, got {t.size} "
                             f"times and axes of shape {axes.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
            raise InputError("the times of an axis path must be finite and increasing")
        axes = np.array([unit(a, "an axis") for a in axes])
        F0 = default_frame(axes[0]) if self.frame0 is None else self._check_frame(axes[0])
        normals, rates, frames = _arcs(t, axes, F0)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "frame0", F0)
        object.__setattr__(self, "_normals", normals)
        object.__setattr__(self, "_rates", rates)
        object.__setattr__(self, "_frames", frames)
        # the same data as Python floats, for the right-hand side's inner loop (lab_xyz)
        object.__setattr__(self, "_times", t.tolist())
        object.__setattr__(self, "_flat", _flat_arcs(t, normals, rates, frames))

    def _check_frame(self, n0):
        F0 = np.asarray(self.frame0, dtype=float)
        if F0.shape != (3, 3) or not np.allclose(F0.T @ F0, np.eye(3), atol=1e-9) \
                or np.linalg.det(F0) < 0 or not np.allclose(F0[:, 2], n0, atol=1e-9):
            raise InputError("frame0 must be a rotation matrix whose last column is axes[0]")
        return F0

    @classmethod
    def fixed(cls, n=(0.0, 0.0, 1.0)) -> AxisPath:
        """A fixed axis ``n`` (default ``e_z``: the rotating-frame model of
        :mod:`symswim.dynamics`).

        Examples
        --------
        >>> AxisPath.fixed().frame(3.0)[0].tolist() == np.eye(3).tolist()
        True
        """
        return cls(t=[0.0], axes=[n])

    @classmethod
    def turning(cls, *, n0, about, rate: float, t_end: float, t_start: float = 0.0,
                frame0=None) -> AxisPath:
        """The axis turning at the constant ``rate`` about the fixed unit vector ``about``
        (perpendicular to ``n0``) from ``t_start`` to ``t_end``, held before and after.

        Examples
        --------
        >>> p = AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=0.01, t_end=100.0)
        >>> p.axis(50.0).round(6).tolist(), p.axis(200.0).round(6).tolist()
        ([0.0, -0.479426, 0.877583], [0.0, -0.841471, 0.540302])
        """
        t_end, t_start = float(t_end), float(t_start)
        if not (math.isfinite(t_end) and math.isfinite(t_start) and t_end > t_start):
            raise InputError("turning needs t_end > t_start")
        return cls.turning_schedule(n0=n0, about=about, t=[t_start, t_end], rates=[rate],
                                    frame0=frame0)

    @classmethod
    def turning_schedule(cls, *, n0, about, t, rates, frame0=None) -> AxisPath:
        """The axis turning about the fixed unit vector ``about`` (perpendicular to ``n0``) at
        the piecewise-constant ``rates[k]`` on ``[t[k], t[k+1])`` (a ramp, a stop), held
        before ``t[0]`` and after ``t[-1]``; arcs of at most a quarter turn.

        Examples
        --------
        >>> p = AxisPath.turning_schedule(n0=[0, 0, 1], about=[1, 0, 0], t=[0, 10, 20],
        ...                               rates=[0.01, 0.02])
        >>> p.frame(15.0)[1].round(6).tolist(), round(float(p.axis(20.0)[2]), 6)
        ([0.02, 0.0, 0.0], 0.955336)
        """
        n0 = unit(n0, "n0")
        a = unit(about, "the turning axis")
        if abs(float(a @ n0)) > 1e-9:
            raise InputError("the turning axis must be perpendicular to n0")
        t = np.asarray(t, dtype=float).reshape(-1)
        rates = np.asarray(rates, dtype=float).reshape(-1)
        if t.size != rates.size + 1 or rates.size == 0 or not np.all(np.isfinite(rates)) \
                or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise InputError("a turning schedule needs K+1 increasing times and K finite rates")
        ts, angle, axes = [t[0]], 0.0, [n0]
        for k, W in enumerate(rates):
            m = max(1, math.ceil(abs(W) * (t[k + 1] - t[k]) / (math.pi / 2)))
            for s in np.linspace(t[k], t[k + 1], m + 1)[1:]:
                axes.append(rotation_about(a, angle + W * (s - t[k])) @ n0)
                ts.append(s)
            angle += W * (t[k + 1] - t[k])
        return cls(t=ts, axes=axes, frame0=frame0)

    def _segment(self, t: float) -> tuple[int, float]:
        """``(k, s)``: the arc that holds ``t`` (``-1`` before the path) and the time into it,
        clipped to the arc."""
        times = self._times
        if t <= times[0] or len(times) == 1:
            return -1, 0.0
        k = min(bisect.bisect_right(times, t) - 1, len(times) - 2)
        return k, min(t, times[k + 1]) - times[k]

    def frame(self, t: float) -> AxisFrame:
        """``(F, Omega)``: the frame ``[u w n]`` at ``t`` and its lab angular velocity
        ``Omega = n x dn/dt`` (zero where the axis is held)."""
        k, s = self._segment(float(t))
        if k < 0:
            return AxisFrame(self.frame0, np.zeros(3))
        a, W = self._normals[k], self._rates[k]
        F = rotation_about(a, W * s) @ self._frames[k]
        held = float(t) >= self.t[-1]
        return AxisFrame(F, np.zeros(3) if held else W * a)

    def frame_columns(self, t: float, a: float, b: float, c: float) -> tuple[float, float, float]:
        """``F(t) (a, b, c)``: the combination ``a u + b w + c n`` of the frame's columns at
        ``t``, as three floats (the same numbers as ``frame(t)[0] @ (a, b, c)`` to round-off,
        without arrays: the right-hand side's inner loop calls it).

        Examples
        --------
        >>> p = AxisPath(t=[0.0, 10.0], axes=[[0, 0, 1], [0, 1, 0]])
        >>> [round(v, 6) for v in p.frame_columns(5.0, 0.0, 0.0, 1.0)]
        [0.0, 0.707107, 0.707107]
        """
        k, s = self._segment(float(t))
        u, w, n, axis, rate = self._flat[k + 1]
        v = (a * u[0] + b * w[0] + c * n[0], a * u[1] + b * w[1] + c * n[1],
             a * u[2] + b * w[2] + c * n[2])
        if rate == 0.0:
            return v
        return _rotate(axis, rate * s, v)

    def axis(self, t: float) -> np.ndarray:
        """The unit axis ``n(t)``."""
        return self.frame(t)[0][:, 2]

    @property
    def breakpoints(self) -> np.ndarray:
        """The times where the axis' rate may jump."""
        return self.t


def _arcs(t, axes, F0):
    """Normals ``a_k``, rates ``W_k`` and start frames ``F_k`` of the arcs of a path."""
    K = t.size - 1
    normals, rates, frames = np.zeros((K, 3)), np.zeros(K), [F0]
    for k in range(K):
        c = float(np.clip(axes[k] @ axes[k + 1], -1.0, 1.0))
        cr = np.cross(axes[k], axes[k + 1])
        s = float(np.linalg.norm(cr))
        if s < 1e-12 and c < 0:
            raise InputError(f"axes {k} and {k + 1} of the path are opposite: no arc joins them")
        if s > 0:
            normals[k] = cr / s
            rates[k] = math.atan2(s, c) / (t[k + 1] - t[k])
        F = rotation_about(normals[k], rates[k] * (t[k + 1] - t[k])) @ frames[-1]
        F[:, 2] = axes[k + 1]                           # no drift of the axis along the path
        frames.append(F)
    return normals, rates, frames


class _Schedule(NamedTuple):
    """A piecewise-constant driving as lists: the inner boundaries, the values and the field
    angle turned before each piece (from ``t = 0``)."""

    inner: list
    Ma: list
    cos_psi: list
    chi: list

    @classmethod
    def of(cls, u: PiecewiseConstant) -> _Schedule:
        # the first value holds before t[1], the last one after t[-2]
        inner = u.t[1:-1].tolist()
        lo, hi = [-math.inf, *inner], [*inner, math.inf]
        Ma = u.Ma.tolist()
        chi = [0.0]
        for k in range(len(Ma) - 1):
            chi.append(chi[-1] + Ma[k] * max(hi[k] - max(lo[k], 0.0), 0.0))
        return cls(inner, Ma, u.cos_psi.tolist(), chi)

    def at(self, t: float) -> tuple[float, float, float]:
        """``(Ma, cos psi, chi - chi0)`` at ``t``: the piece that holds ``t`` (as
        :class:`PiecewiseConstant` picks it) and ``int_0^t Ma``."""
        k = bisect.bisect_right(self.inner, t)
        start = max(self.inner[k - 1] if k > 0 else -math.inf, 0.0)
        return self.Ma[k], self.cos_psi[k], self.chi[k] + self.Ma[k] * max(t - start, 0.0)


def _flat_arcs(t, normals, rates, frames):
    """Per arc (the first entry: before the path) the columns ``u, w, n`` of its start frame,
    its normal and its rate, as tuples of floats."""
    def columns(F):
        return tuple(tuple(F[:, j].tolist()) for j in range(3))

    flat = [(*columns(frames[0]), (0.0, 0.0, 0.0), 0.0)]
    for k in range(t.size - 1):
        flat.append((*columns(frames[k]), tuple(normals[k].tolist()), float(rates[k])))
    return tuple(flat)


def _rotate(axis, angle, v):
    """``rotation_about(axis, angle) @ v`` in floats: ``v + sin K v + (1 - cos) K K v``."""
    a1, a2, a3 = axis
    v1, v2, v3 = v
    k1, k2, k3 = a2 * v3 - a3 * v2, a3 * v1 - a1 * v3, a1 * v2 - a2 * v1      # K v
    kk1, kk2, kk3 = a2 * k3 - a3 * k2, a3 * k1 - a1 * k3, a1 * k2 - a2 * k1  # K K v
    sn, cm = math.sin(angle), 1.0 - math.cos(angle)
    return (v1 + sn * k1 + cm * kk1, v2 + sn * k2 + cm * kk2, v3 + sn * k3 + cm * kk3)


@dataclasses.dataclass(frozen=True, eq=False)
class MovingAxisField:
    """The field ``B(t) = cos psi n + sin psi (cos chi u + sin chi w)`` (unit magnitude).

    Parameters
    ----------
    axis : AxisPath
    Ma : float or PiecewiseConstant
        The field's angular rate ``dchi/dt`` (Mason number); with a
        :class:`~symswim.dynamics.PiecewiseConstant`, ``(Ma, cos psi)`` are both taken from it
        and ``cos_psi`` must be ``None``.
    cos_psi : float, optional
        Cone angle (constant).
    chi0 : float
        Field angle at ``t = 0`` (``0``: the field starts in the ``(u, n)`` plane).

    Examples
    --------
    With a fixed axis ``e_z`` this is the field of :mod:`symswim.dynamics`:

    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.02, cos_psi=0.0)
    >>> f.lab(50.0).round(6).tolist()
    [0.540302, 0.841471, 0.0]
    """

    axis: AxisPath
    Ma: object
    cos_psi: float | None = None
    chi0: float = 0.0

    def __post_init__(self):
        if not isinstance(self.axis, AxisPath):
            raise InputError(f"axis must be an AxisPath, got {type(self.axis).__name__}")
        if isinstance(self.Ma, PiecewiseConstant):
            if self.cos_psi is not None:
                raise InputError("with a PiecewiseConstant Ma, leave cos_psi None")
            object.__setattr__(self, "_schedule", _Schedule.of(self.Ma))
            return
        Ma, cp = float(self.Ma), float(self.cos_psi if self.cos_psi is not None else math.nan)
        if not (math.isfinite(Ma) and Ma >= 0 and math.isfinite(cp) and abs(cp) <= 1):
            raise InputError(f"the field needs Ma >= 0 and cos psi in [-1, 1], got {Ma}, {cp}")
        object.__setattr__(self, "Ma", Ma)
        object.__setattr__(self, "cos_psi", cp)
        object.__setattr__(self, "_schedule", None)

    def driving(self, t: float) -> Driving:
        """``(Ma, cos psi, chi)`` at ``t`` (``chi = chi0 + int_0^t Ma``, exact)."""
        if self._schedule is None:
            return Driving(self.Ma, self.cos_psi, self.chi0 + self.Ma * t)
        Ma, cp, chi = self._schedule.at(float(t))
        return Driving(Ma, cp, self.chi0 + chi)

    def magnetic_frame(self, t: float) -> MagneticFrame:
        """``(G, Omega_G, cos psi)``: ``G = F R3(chi)``, its lab angular velocity
        ``Omega_F + Ma n`` and the cone angle at ``t``."""
        F, Om = self.axis.frame(t)
        Ma, cp, chi = self.driving(t)
        return MagneticFrame(F @ rz(chi), Om + Ma * F[:, 2], cp)

    def lab(self, t: float) -> np.ndarray:
        """The unit field ``B(t)`` in the lab frame."""
        return np.array(self.lab_xyz(t))

    def lab_xyz(self, t: float) -> tuple[float, float, float]:
        """:meth:`lab` as three floats, ``F(t) (sin psi cos chi, sin psi sin chi, cos psi)``
        with no arrays on the way (about 3 us against 70 us for the matrices of
        :meth:`magnetic_frame`; the same numbers to round-off).

        Examples
        --------
        >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.02, cos_psi=0.0)
        >>> [round(v, 6) for v in f.lab_xyz(50.0)]
        [0.540302, 0.841471, 0.0]
        """
        Ma, cp, chi = self.driving(t)
        sp = math.sqrt(max(1.0 - cp * cp, 0.0))
        return self.axis.frame_columns(t, sp * math.cos(chi), sp * math.sin(chi), cp)

    @property
    def breakpoints(self) -> np.ndarray:
        """Times where the axis' rate or the driving may jump."""
        bp = self.axis.breakpoints
        if isinstance(self.Ma, PiecewiseConstant):
            bp = np.union1d(bp, self.Ma.t)
        return bp

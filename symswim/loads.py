"""Gravity and buoyancy as body-frame loads, and every relative equilibrium under them.

Derivation: ``docs/gravity.md``. Conventions (the paper's scaling: forces in units
``N = m B / l``, torques in units ``m B``, lengths in ``l``):

* ``gravity`` is the unit direction of gravity in the lab frame (``e_z`` the field's rotation
  axis; default ``(0, 0, -1)``, straight down); ``g_hat = -gravity`` is the *upward* unit
  vector (the paper's ``g`` bar), with body components ``R^T g_hat``.
* ``eps_b = rho_f V / k - 1`` (the paper's definition; ``> -1``; a swimmer denser than the
  fluid has ``-1 < eps_b < 0``), ``gamma = rho_f V l g / (m B)``.
* ``com_offset`` ``c`` and ``cov_offset`` ``v`` are the centre of mass and the centre of
  volume relative to the mobility's reference point ``O`` (body frame, units ``l``).

Then the weight ``k g`` at the centre of mass and the buoyancy ``-rho_f V g`` at the centre of
volume give, about ``O``,

    F = gamma eps_b / (1 + eps_b) g_hat,      tau_O = gamma (v - c / (1 + eps_b)) x g_hat,

and about the centre of mass ``tau_C = gamma (v - c) x g_hat``: the paper's eq. (buoyancy
loads) with ``Delta = v - c`` pointing from the centre of mass to the centre of volume.
With the mobility ``[v; omega] = M [F; tau]`` about ``O`` the gravitational parts of the
velocities are linear in ``g_hat``: ``omega_g = K g_hat``, ``v_g = H g_hat`` with

    K = f M12^T + M22 [a]x,   H = f M11 + M12 [a]x,   f = gamma eps_b/(1+eps_b),
    a = gamma (v - c/(1+eps_b)).

Relative equilibria (gravity along ``e_z``): with ``sigma = -gravity_z = +-1`` the upward
vector is ``g_hat = sigma e3`` in the body frame, fixed in the rotating frame; an equilibrium
has ``omega = Ma e3``, i.e.

    (Ma I - sigma K) e3 = P B,   |e3| = |B| = 1,   e3 . B = cos psi,

the neutral conditions with ``Ma I`` replaced by ``A_M = Ma I - sigma K``. The complete
solution (:func:`solve_loaded`): ``P = M22 [m]x`` has range ``M22 m^perp``, so ``w = M22^-1
A_M e3`` must satisfy ``m . w = 0`` (``e3`` on the great circle ``e3 . a = 0``,
``a = A_M^T M22^-1 m``) and then ``B = w x m + t m`` with ``t^2 = 1 - |w|^2``. The psi
equation ``e3 . (w x m) + t (e3 . m) = cos psi`` and ``t^2 = 1 - |w|^2`` leave, with ``e3 =
p1 + x p2`` on the circle, the quartic

    h(x) = (cos psi |e3|^2 - e3 . (w x m))^2 - (|e3|^2 - |w|^2) (e3 . m)^2 = 0

(homogeneous of degree 4 in ``e3``): all its real roots are found at once (companion matrix),
each root gives the pair ``(e3, B)``, ``(-e3, -B)``; so there are at most 8 equilibria, as
without gravity. Every candidate is polished by Newton's method on the six equations and
accepted if their residual is ``<= tol``. Linearisation: ``A_g = P [B]x - A_M [e3]x``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .equilibria import (
    EquilibriumCollection,
    PaddedBatch,
    equilibrium_rotation,
    solve,
    validate_parameters,
)
from .errors import InputError, SolverError
from .kinematics import hat, rot_to_quat
from .regimes import RegimeDiagram
from .stability import MARGINAL
from .swimmer import Swimmer

__all__ = ["GravityMatrices", "Loads", "NEUTRAL", "gravity_matrices", "LoadedEquilibrium",
           "LoadedSet", "LoadedBatch", "solve_loaded", "solve_loaded_batch", "continuation",
           "Branch",
           "loaded_regime_diagram", "fastest_stable", "FastestStable", "paper_loads", "PaperLoads",
           "STANDARD_GRAVITY", "MAX_GRAVITY_RATE", "gravity_rate"]

#: Standard acceleration of gravity [m/s^2] (CGPM 1901, the conventional value).
STANDARD_GRAVITY = 9.80665
_DEFAULT_TOL = 1e-10
_MERGE = 1e-7
#: Largest gravitational rotation rate ``||K||_2`` (units ``1/t_c``) that the equilibrium
#: solver and the integrators resolve: the equations' residual carries a round-off of about
#: ``||K|| 2.2e-16``, which must stay ten times below the acceptance tolerance 1e-10 (so
#: ``||K|| <= 4.5e4``; 1e4 with a margin). The paper's loads have ``||K|| <~ 1e-2``.
MAX_GRAVITY_RATE = 1e4


def _vec3(value, what, *, unit=False):
    try:
        a = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be 3 numbers") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise InputError(f"{what} must be 3 finite numbers")
    if unit:
        n = float(np.linalg.norm(a))
        if n < 1e-12:
            raise InputError(f"{what} is zero; a direction is needed")
        a = a / n
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class Loads:
    """Gravity and buoyancy in the paper's scaling.

    Parameters
    ----------
    gamma : float
        ``rho_f V l g / (m B) >= 0`` (paper section 2.5).
    eps_b : float
        ``rho_f V / k - 1 > -1``: ``< 0`` the swimmer sinks, ``> 0`` it floats.
    com_offset : (3,) floats
        Centre of mass minus the mobility's reference point (body frame, units ``l``).
    cov_offset : (3,) floats
        Centre of volume minus the reference point (default: the reference point is the
        volume centroid, as for every shape from :mod:`symswim.hydro`).
    gravity : (3,) floats
        Direction of gravity in the lab frame, normalised (default straight down,
        ``-e_z``; ``e_z`` is the field's rotation axis).

    Examples
    --------
    A swimmer twice as dense as the fluid, its centre of mass 0.05 l above the reference point
    along the body's ``z`` axis:

    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> heavy.active, heavy.vertical, heavy.sigma, heavy.force_coefficient
    (True, True, 1.0, -0.002)
    >>> heavy.arm.tolist(), heavy.delta.tolist()
    ([0.0, 0.0, -0.1], [0.0, 0.0, -0.05])
    >>> NEUTRAL.active
    False

    From SI data (2000 kg/m^3 in water, 1000 µm^3, l = 20 µm, 1e-12 A m^2, 5 mT):

    >>> L = Loads.from_physical(density=2000.0, fluid_density=1000.0, volume=1e-15,
    ...                         length=20e-6, moment=1e-12, field=5e-3)
    >>> round(L.gamma, 7), L.eps_b
    (0.0392266, -0.5)
    """

    gamma: float = 0.0
    eps_b: float = 0.0
    com_offset: tuple = (0.0, 0.0, 0.0)
    cov_offset: tuple = (0.0, 0.0, 0.0)
    gravity: tuple = (0.0, 0.0, -1.0)

    def __post_init__(self):
        g = float(self.gamma)
        e = float(self.eps_b)
        if not (math.isfinite(g) and g >= 0):
            raise InputError(f"gamma must be finite and >= 0, got {self.gamma}")
        if not (math.isfinite(e) and e > -1):
            raise InputError(f"eps_b = rho_f V/k - 1 must be finite and > -1, got {self.eps_b}")
        object.__setattr__(self, "gamma", g)
        object.__setattr__(self, "eps_b", e)
        for name in ("com_offset", "cov_offset"):
            object.__setattr__(self, name, tuple(_vec3(getattr(self, name), name).tolist()))
        object.__setattr__(self, "gravity",
                           tuple(_vec3(self.gravity, "gravity", unit=True).tolist()))

    # -- derived quantities ---------------------------------------------------------------
    @property
    def active(self) -> bool:
        """Any load at all (``gamma > 0`` and a non-zero force or torque arm)."""
        return self.gamma > 0 and (self.eps_b != 0 or np.any(self.arm != 0))

    @property
    def up(self) -> np.ndarray:
        """Upward unit vector in the lab frame, ``-gravity``."""
        return -np.asarray(self.gravity)

    @property
    def vertical(self) -> bool:
        """Gravity parallel to the rotation axis ``e_z`` (to 1e-12)."""
        g = np.asarray(self.gravity)
        return bool(math.hypot(g[0], g[1]) <= 1e-12)

    @property
    def sigma(self) -> float:
        """``+1`` if up is ``+e_z``, ``-1`` if up is ``-e_z`` (vertical gravity only)."""
        return 1.0 if self.up[2] > 0 else -1.0

    @property
    def force_coefficient(self) -> float:
        """``f = gamma eps_b / (1 + eps_b)``: ``F = f g_hat`` (the paper's prefactor)."""
        return self.gamma * self.eps_b / (1.0 + self.eps_b)

    @property
    def arm(self) -> np.ndarray:
        """``v - c/(1 + eps_b)``: ``tau_O = gamma arm x g_hat`` about the reference point."""
        return np.asarray(self.cov_offset) - np.asarray(self.com_offset) / (1.0 + self.eps_b)

    @property
    def delta(self) -> np.ndarray:
        """The paper's ``Delta`` = centre of volume minus centre of mass (``tau_C = gamma Delta
        x g_hat`` about the centre of mass)."""
        return np.asarray(self.cov_offset) - np.asarray(self.com_offset)

    def force(self, g_hat: ArrayLike) -> np.ndarray:
        """Gravity + buoyancy force for body-frame upward vectors ``g_hat`` (..., 3)."""
        return self.force_coefficient * np.asarray(g_hat, dtype=float)

    def torque(self, g_hat: ArrayLike) -> np.ndarray:
        """Their torque about the mobility's reference point (..., 3)."""
        return self.gamma * np.cross(self.arm, np.asarray(g_hat, dtype=float))

    def as_dict(self) -> dict[str, Any]:
        """The JSON keys ``gamma, eps_b, com_offset, cov_offset, gravity``."""
        return {"gamma": self.gamma, "eps_b": self.eps_b, "com_offset": list(self.com_offset),
                "cov_offset": list(self.cov_offset), "gravity": list(self.gravity)}

    @classmethod
    def from_physical(cls, *, density: float, fluid_density: float, volume: float,
                      length: float, moment: float, field: float,
                      com_offset: ArrayLike = (0.0, 0.0, 0.0),
                      cov_offset: ArrayLike = (0.0, 0.0, 0.0),
                      gravity: ArrayLike = (0.0, 0.0, -1.0),
                      g: float = STANDARD_GRAVITY) -> Loads:
        """Loads from SI data: densities [kg/m^3], volume [m^3], length ``l`` [m], moment
        [A m^2], field [T]; offsets in units of ``l``. ``eps_b = rho_f/rho_s - 1`` and
        ``gamma = rho_f V l g / (m B)``."""
        for name, v in (("density", density), ("fluid_density", fluid_density),
                        ("volume", volume), ("length", length), ("moment", moment),
                        ("field", field)):
            if not (v is not None and math.isfinite(float(v)) and float(v) > 0):
                raise InputError(f"{name} must be a positive finite number, got {v!r}")
        gamma = fluid_density * volume * length * g / (moment * field)
        return cls(gamma=gamma, eps_b=fluid_density / density - 1.0, com_offset=com_offset,
                   cov_offset=cov_offset, gravity=gravity)


#: No load: every function of this module then reproduces the neutral results.
NEUTRAL = Loads()


class PaperLoads(NamedTuple):
    """``(force, torque)`` of :func:`paper_loads` (a tuple: ``F, tau_C = paper_loads(...)``).

    Examples
    --------
    >>> PaperLoads(np.zeros(3), np.ones(3)).torque.tolist()
    [1.0, 1.0, 1.0]
    """

    force: np.ndarray
    torque: np.ndarray


def paper_loads(loads: Loads, g_hat: ArrayLike) -> PaperLoads:
    """The paper's eq. (buoyancy loads) in its scaling, as printed: force ``gamma eps_b/(1 +
    eps_b) g_hat`` and torque ``gamma Delta x g_hat`` **about the centre of mass**, ``Delta``
    the centre of volume minus the centre of mass. Compare :meth:`Loads.torque` (about the
    reference point): ``tau_O = tau_C + c x F``.

    Parameters
    ----------
    loads : Loads
    g_hat : array_like (..., 3)
        Upward unit vectors in the body frame.

    Returns
    -------
    PaperLoads
        ``force`` and ``torque`` about the centre of mass, ndarray (..., 3) each.

    Examples
    --------
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> F, tau_C = paper_loads(heavy, [1.0, 0.0, 0.0])
    >>> c = np.array(heavy.com_offset)
    >>> bool(np.allclose(heavy.torque([1.0, 0.0, 0.0]), tau_C + np.cross(c, F)))
    True
    """
    g_hat = np.asarray(g_hat, dtype=float)
    return PaperLoads(loads.force_coefficient * g_hat, loads.gamma * np.cross(loads.delta, g_hat))


class GravityMatrices(NamedTuple):
    """``(K, H)`` of :func:`gravity_matrices` (a tuple: ``K, H = gravity_matrices(...)``).

    Examples
    --------
    >>> float(GravityMatrices(np.eye(3), np.zeros((3, 3))).K.trace())
    3.0
    """

    K: np.ndarray
    H: np.ndarray


def gravity_matrices(swimmer: Swimmer, loads: Loads) -> GravityMatrices:
    """``(K, H)``: ``omega_g = K g_hat``, ``v_g = H g_hat`` (body frame, per unit upward
    vector). ``H`` is NaN if the swimmer has no ``M11`` and the force is non-zero (the
    sedimentation velocity is then unknown).

    Parameters
    ----------
    swimmer : Swimmer
    loads : Loads

    Returns
    -------
    K, H : ndarray (3, 3)

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> K, H = gravity_matrices(sw, heavy)
    >>> K.shape, bool(np.isfinite(H).all())
    ((3, 3), True)
    >>> bool(np.all(gravity_matrices(sw, NEUTRAL)[0] == 0))
    True
    """
    f = loads.force_coefficient
    a = loads.gamma * loads.arm
    M12 = np.asarray(swimmer.M12, dtype=float)
    M22 = np.asarray(swimmer.M22, dtype=float)
    K = f * M12.T + M22 @ hat(a)
    if swimmer.M11 is None:
        H = np.full((3, 3), np.nan) if f != 0 else M12 @ hat(a)
    else:
        H = f * np.asarray(swimmer.M11, dtype=float) + M12 @ hat(a)
    return GravityMatrices(K, H)


# ---------------------------------------------------------------------------------------
# Equilibria under vertical gravity
# ---------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class LoadedEquilibrium:
    """One relative equilibrium under gravity along the rotation axis.

    Attributes
    ----------
    e3, B : ndarray (3,)
        Lab axis and field direction in the body frame.
    eigenvalues : ndarray (3,) complex
        Of ``A_g = P [B]x - (Ma I - sigma K) [e3]x``, sorted by real part.
    index : int
        Eigenvalues with negative real part (marginal ones excluded); ``stable`` iff 3.
    v : ndarray (3,)
        Body-frame velocity of the reference point (magnetic + gravity), units ``m B/(eta
        l^2)``.
    v_ax : float
        ``e3 . v``: lab velocity along ``+e_z``; ``v_up = sigma v_ax`` along the upward vertical.
    pitch, radius : float
        ``2 pi v_ax/Ma`` and ``|e3 x v|/Ma`` (units ``l``).
    rotation, quaternion : as in :class:`symswim.equilibria.Equilibrium`.
    residual : float
        Largest residual of the six equilibrium equations.
    force_residual, torque_residual : float
        Of the force and torque balance ``-D [v; Ma e3] + [F; m x B + tau_g] = 0`` (only
        when the swimmer has ``M11``; else NaN).
    neutral : int
        Index of the neutral equilibrium this one continues (by continuation in gamma), or -1
        if it was born away from the neutral ones (set by :func:`solve_loaded` with
        ``track=True``; else -1).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> e = solve_loaded(sw, Ma=0.015, cos_psi=0.01, loads=heavy).stable[0]
    >>> e.index, e.residual < 1e-10, round(e.v_up, 6)
    (3, True, 4.2e-05)
    """

    e3: np.ndarray
    B: np.ndarray
    eigenvalues: np.ndarray
    index: int
    stable: bool
    v: np.ndarray
    v_ax: float
    v_up: float
    pitch: float
    radius: float
    rotation: np.ndarray
    quaternion: np.ndarray
    residual: float
    force_residual: float
    torque_residual: float
    neutral: int = -1
    # the keys of symswim.equilibria.Equilibrium not defined here (chart coordinates)
    theta: float = math.nan
    phi: float = math.nan
    twin: int = -1

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary: the keys of :meth:`Equilibrium.as_dict
        <symswim.equilibria.Equilibrium.as_dict>` plus ``v_up`` and the balance residuals."""
        return {
            "theta": self.theta, "phi": self.phi, "e3": self.e3.tolist(), "B": self.B.tolist(),
            "index": self.index, "stable": self.stable,
            "eigenvalues_real": self.eigenvalues.real.tolist(),
            "eigenvalues_imag": self.eigenvalues.imag.tolist(),
            "v_ax": self.v_ax, "v_up": self.v_up, "pitch": self.pitch, "radius": self.radius,
            "twin": self.twin, "quaternion": self.quaternion.tolist(),
            "residual": self.residual, "force_residual": self.force_residual,
            "torque_residual": self.torque_residual, "neutral": self.neutral,
        }


@dataclasses.dataclass(frozen=True, eq=False)
class LoadedSet(EquilibriumCollection):
    """All relative equilibria at one ``(Ma, cos psi)`` under vertical gravity; the same
    interface as :class:`symswim.equilibria.EquilibriumSet` (``stable``, ``count``, ...).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> s = solve_loaded(sw, Ma=0.015, cos_psi=0.01, loads=heavy)
    >>> s.count, s.stable_count, s.as_dict()["gamma"]
    (8, 2, 0.002)
    """

    swimmer: Swimmer
    Ma: float
    cos_psi: float
    loads: Loads
    equilibria: tuple
    degenerate: bool = False
    message: str = ""

    @property
    def continuum(self) -> bool:
        """Always ``False``: under loads the equilibria are the isolated roots of a quartic
        (the interface of :attr:`EquilibriumSet.continuum
        <symswim.equilibria.EquilibriumSet.continuum>`)."""
        return False

    def as_dict(self) -> dict[str, Any]:
        """The keys of :meth:`EquilibriumSet.as_dict
        <symswim.equilibria.EquilibriumSet.as_dict>` plus those of :meth:`Loads.as_dict`."""
        d = {"swimmer": self.swimmer.name, "magnetisation": self.swimmer.magnetisation.tolist(),
             "Ma": self.Ma, "cos_psi": self.cos_psi, "count": self.count,
             "stable_count": self.stable_count, "degenerate": self.degenerate,
             "continuum": self.continuum, "message": self.message,
             "equilibria": [e.as_dict() for e in self.equilibria]}
        d.update(self.loads.as_dict())
        return d


def gravity_rate(swimmer: Swimmer, loads: Loads) -> float:
    """``||K||_2``, the largest rotation rate the loads give (units ``1/t_c``), checked.

    Parameters
    ----------
    swimmer : Swimmer
        Its mobility blocks ``M12``, ``M22`` enter ``K``.
    loads : Loads
        Any direction of gravity.

    Returns
    -------
    float
        ``||K||_2`` in units ``1/t_c``.

    Raises
    ------
    InputError
        ``K`` overflows, or ``||K||_2 > MAX_GRAVITY_RATE`` (the equations can no longer be
        verified to their tolerance, and an integration would be stiff beyond reach).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> f"{gravity_rate(sw, heavy):.3g}"
    '5.81e-06'
    >>> gravity_rate(sw, Loads(gamma=0.01, com_offset=(1e300, 0.0, 0.0)))
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: the loads turn the swimmer at ||K|| = 3.2e+296 / t_c (more than
    1e+04, beyond what the solvers resolve): lower gamma or the offsets, or move eps_b away from -1
    """
    with np.errstate(all="ignore"):
        K = gravity_matrices(swimmer, loads).K
        rate = float(np.linalg.norm(K, 2)) if np.all(np.isfinite(K)) else math.inf
    if not rate <= MAX_GRAVITY_RATE:
        raise InputError(f"the loads turn the swimmer at ||K|| = {rate:.2g} / t_c (more than "
                         f"{MAX_GRAVITY_RATE:.0e}, beyond what the solvers resolve): lower "
                         "gamma or the offsets, or move eps_b away from -1")
    return rate


def _unbalanced(swimmer, loads, Ma) -> str:
    """A message if no equilibrium can exist because the loads alone turn the swimmer
    faster than any field can: ``|A_M e3| >= s_min(A_M) > sigma1 >= |P B|`` for every unit
    ``e3``, ``B`` (``A_M = Ma I - sigma K``); else ``""``. Overflow-safe."""
    with np.errstate(all="ignore"):
        K = gravity_matrices(swimmer, loads).K
        if not np.all(np.isfinite(K)):
            return ""
        s_min = float(np.linalg.svd(Ma * np.eye(3) - loads.sigma * K, compute_uv=False)[-1])
    s1 = float(np.linalg.norm(np.asarray(swimmer.P, dtype=float), 2))
    if not s_min > s1 * (1 + 1e-9):
        return ""
    return (f"no relative equilibrium: the loads turn the swimmer faster than the field can "
            f"(smallest singular value of Ma I - sigma K = {s_min:.4g} > sigma1 = {s1:.4g})")


def _check_vertical(loads: Loads):
    if not loads.vertical:
        raise InputError("gravity is not parallel to the rotation axis: there is no relative "
                         "equilibrium; use `simulate` (dynamics with loads) instead")


def _AM(Ma, K, sigma):
    """``Ma I - sigma K`` for an array of ``Ma`` (N,) -> (N, 3, 3)."""
    return Ma[:, None, None] * np.eye(3) - sigma * K[None]


def _quad(X, p1, p2):
    """Coefficients ``[c0, c1, c2]`` of ``e^T X e`` for ``e = p1 + x p2`` (batched)."""
    Xs = 0.5 * (X + np.swapaxes(X, -1, -2))
    c0 = np.einsum("ni,nij,nj->n", p1, Xs, p1)
    c1 = 2 * np.einsum("ni,nij,nj->n", p1, Xs, p2)
    c2 = np.einsum("ni,nij,nj->n", p2, Xs, p2)
    return np.stack([c0, c1, c2], -1)


def _pmul(a, b):
    """Product of batched polynomials (coefficients low -> high, last axis)."""
    n = a.shape[-1] + b.shape[-1] - 1
    out = np.zeros(a.shape[:-1] + (n,))
    for i in range(a.shape[-1]):
        out[..., i:i + b.shape[-1]] += a[..., i:i + 1] * b
    return out


def _residual(AM, P, cp, e3, B):
    r = np.concatenate([np.einsum("nij,nj->ni", AM, e3) - np.einsum("ij,nj->ni", P, B),
                        (np.sum(e3 * B, -1) - cp)[:, None],
                        0.5 * (np.sum(e3 * e3, -1) - 1)[:, None],
                        0.5 * (np.sum(B * B, -1) - 1)[:, None]], axis=1)
    return r


def _newton(AM, P, cp, e3, B, steps=30):
    """Newton's method on the six equations (batched); returns ``e3, B, residual``."""
    e3, B = e3.copy(), B.copy()
    act = np.arange(e3.shape[0])
    for _ in range(steps):
        if act.size == 0:
            break
        a3, aB, aM, ac = e3[act], B[act], AM[act], cp[act]
        r = _residual(aM, P, ac, a3, aB)
        n = act.size
        J = np.zeros((n, 6, 6))
        J[:, :3, :3] = aM
        J[:, :3, 3:] = -P[None]
        J[:, 3, :3] = aB
        J[:, 3, 3:] = a3
        J[:, 4, :3] = a3
        J[:, 5, 3:] = aB
        with np.errstate(all="ignore"):
            ok = np.abs(np.linalg.det(J)) > 1e-300
            dx = np.zeros((n, 6))
            if np.any(ok):
                dx[ok] = np.linalg.solve(J[ok], r[ok][..., None])[..., 0]
        dx = np.nan_to_num(dx)
        # damp long steps: a root is never traded for a distant one
        step = np.max(np.abs(dx), -1)
        scale = np.minimum(1.0, 0.25 / np.maximum(step, 1e-300))
        e3[act] = a3 - scale[:, None] * dx[:, :3]
        B[act] = aB - scale[:, None] * dx[:, 3:]
        act = act[(step > 1e-15) & ok]           # converged (or singular) points leave
    r = _residual(AM, P, cp, e3, B)
    return e3, B, np.max(np.abs(r), -1)


def _quartic(swimmer, AM, cp):
    """The quartic in ``x`` whose real roots give ``e3 ~ p1 + x p2`` on the circle ``a^perp``:
    ``(poly (N, 5) low -> high, p1, p2, W, |a|)`` with ``w = W e3``."""
    n = cp.size
    m = np.asarray(swimmer.magnetisation, dtype=float)
    M22inv = np.linalg.inv(np.asarray(swimmer.M22, dtype=float))
    W = np.einsum("ij,njk->nik", M22inv, AM)            # w = W e3
    a = np.einsum("nji,j->ni", AM, M22inv @ m)           # e3 . a = m . w
    an = np.linalg.norm(a, axis=-1)
    ahat = a / np.where(an > 0, an, 1.0)[:, None]
    # an orthonormal basis (u1, u2) of the circle a^perp
    ref = np.where(np.abs(ahat[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u1 = np.cross(ahat, ref)
    u1 /= np.linalg.norm(u1, axis=-1, keepdims=True)
    u2 = np.cross(ahat, u1)
    G = np.einsum("nji,jk->nik", W, hat(m))            # e3 . (W e3 x m) = e3^T W^T [m]x e3
    S = np.einsum("nji,njk->nik", W, W)                  # |w|^2
    mm = np.broadcast_to(np.outer(m, m), (n, 3, 3))
    I3 = np.broadcast_to(np.eye(3), (n, 3, 3))

    def h_at(e):
        q = lambda X: np.einsum("ni,nij,nj->n", e, X, e)  # noqa: E731
        ee = np.sum(e * e, -1)
        return (cp * ee - q(G)) ** 2 - (ee - q(S)) * q(mm)

    # rotate the basis so that the leading coefficient h(p2) is the largest of 8 samples
    ang = np.arange(8) * math.pi / 8
    samples = np.stack([h_at(np.cos(t) * u1 + np.sin(t) * u2) for t in ang], -1)
    k = np.argmax(np.abs(samples), axis=-1)
    t2 = ang[k][:, None]
    p2 = np.cos(t2) * u1 + np.sin(t2) * u2
    p1 = np.cos(t2 - math.pi / 2) * u1 + np.sin(t2 - math.pi / 2) * u2
    ee = _quad(I3, p1, p2)
    qG = _quad(G, p1, p2)
    qS = _quad(S, p1, p2)
    lin = np.stack([p1 @ m, p2 @ m], -1)
    first = cp[:, None] * ee - qG
    poly = _pmul(first, first) - _pmul(ee - qS, _pmul(lin, lin))   # degree 4, low -> high
    return poly, p1, p2, W, an


def _candidates(swimmer, K, sigma, Ma, cp):
    """All candidate ``(e3, B)`` (N, 8, 3) from the real roots of the quartic (NaN padded)."""
    n = Ma.size
    m = np.asarray(swimmer.magnetisation, dtype=float)
    AM = _AM(Ma, K, sigma)
    poly, p1, p2, W, an = _quartic(swimmer, AM, cp)
    lead = poly[:, 4]
    scale = np.max(np.abs(poly), -1)
    good = (an > 1e-13) & (scale > 0) & (np.abs(lead) > 1e-14 * scale)
    e3c = np.full((n, 8, 3), np.nan)
    Bc = np.full((n, 8, 3), np.nan)
    if not np.any(good):
        return e3c, Bc, AM
    pg = poly[good] / lead[good, None]
    comp = np.zeros((pg.shape[0], 4, 4))
    comp[:, 0, :] = -pg[:, 3::-1]
    comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1
    x = np.linalg.eigvals(comp)                          # (n', 4)
    real = np.abs(x.imag) <= 1e-4 * (1 + np.abs(x))
    xr = np.where(real, x.real, np.nan)
    gi = np.flatnonzero(good)
    e = p1[gi, None, :] + xr[..., None] * p2[gi, None, :]
    e = e / np.linalg.norm(e, axis=-1, keepdims=True)    # (n', 4, 3)
    w = np.einsum("nij,nkj->nki", W[gi], e)
    wxm = np.cross(w, m)
    em = e @ m
    c = cp[gi, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(np.abs(em) > 1e-8, (c - np.sum(e * wxm, -1)) / em, np.nan)
    # e3 . m ~ 0: t = +-sqrt(1 - |w|^2) (both tried: the second slot of the pair below)
    t_alt = np.sqrt(np.maximum(1 - np.sum(w * w, -1), 0))
    tA = np.where(np.isfinite(t), t, t_alt)
    tB = np.where(np.isfinite(t), np.nan, -t_alt)
    B1 = wxm + tA[..., None] * m
    B2 = wxm + tB[..., None] * m
    # slots: 4 roots x {t from the psi equation or +sqrt, -sqrt}
    E = np.concatenate([e, e], axis=1)
    Bs = np.concatenate([B1, B2], axis=1)
    Bs = np.where(np.isfinite(E[..., :1]) & np.isfinite(Bs[..., :1]), Bs, np.nan)
    e3c[gi] = E
    Bc[gi] = Bs
    return e3c, Bc, AM


def _solve_flat(swimmer, loads, Ma, cp, tol):
    """Equilibria (N, 8) padded: e3, B, residual, count."""
    K, _ = gravity_matrices(swimmer, loads)
    sigma = loads.sigma
    n = Ma.size
    P = np.asarray(swimmer.P, dtype=float)
    e3c, Bc, AM = _candidates(swimmer, K, sigma, Ma, cp)
    # each candidate stands for the pair (e3, B), (-e3, -B)
    e3c = np.concatenate([e3c, -e3c], axis=1)
    Bc = np.concatenate([Bc, -Bc], axis=1)
    ok = np.isfinite(e3c[..., 0]) & np.isfinite(Bc[..., 0])
    rows, cols = np.nonzero(ok)
    E3 = np.full((n, 8, 3), np.nan)
    BB = np.full((n, 8, 3), np.nan)
    RES = np.full((n, 8), np.nan)
    count = np.zeros(n, dtype=int)
    if rows.size == 0:
        return E3, BB, RES, count, AM
    e3p, Bp, res = _newton(AM[rows], P, cp[rows], e3c[rows, cols], Bc[rows, cols])
    acc = res <= tol
    X = np.full(e3c.shape[:2] + (6,), np.nan)        # (n, 16, 6): accepted (e3, B)
    X[rows[acc], cols[acc]] = np.concatenate([e3p[acc], Bp[acc]], axis=1)
    R = np.full(e3c.shape[:2], np.nan)
    R[rows[acc], cols[acc]] = res[acc]
    valid = np.isfinite(X[..., 0])
    # pack the accepted candidates to the front (at most kmax per row)
    kmax = max(int(valid.sum(axis=1).max()), 1)
    pk = np.argsort(~valid, axis=1, kind="stable")[:, :kmax]
    X = np.take_along_axis(X, pk[..., None], axis=1)
    R = np.take_along_axis(R, pk, axis=1)
    valid = np.take_along_axis(valid, pk, axis=1)
    live = np.flatnonzero(valid.any(axis=1))
    keep = np.zeros_like(valid)
    if live.size:
        Xl, vl = X[live], valid[live]
        d = np.max(np.abs(Xl[:, :, None, :] - Xl[:, None, :, :]), axis=-1)
        earlier = np.tril(np.ones((X.shape[1],) * 2, dtype=bool), -1)
        for merge in (_MERGE, 1e-6, 1e-5, 1e-4):
            # a candidate duplicates an earlier valid one (chains of near-duplicates collapse)
            dup = np.any((d < merge) & earlier[None] & vl[:, None, :], axis=2)
            kl = vl & ~dup
            if np.all(kl.sum(axis=1) <= 8):   # at most 8 (a quartic); else merge harder
                break
        keep[live] = kl
    count = keep.sum(axis=1)
    if np.any(count > 8):
        raise SolverError("more than 8 equilibria under loads; please report this case")
    # pack, sorted lexicographically by (e3, B)
    key = np.where(keep[..., None], X, np.inf)
    order = np.lexsort(tuple(key[..., k] for k in range(5, -1, -1)), axis=-1)
    k8 = min(8, kmax)
    X = np.take_along_axis(X, order[..., None], axis=1)[:, :k8]
    R = np.take_along_axis(np.where(keep, R, np.nan), order, axis=1)[:, :k8]
    kept = np.take_along_axis(keep, order, axis=1)[:, :k8]
    X = np.where(kept[..., None], X, np.nan)
    E3[:, :k8] = X[..., :3]
    BB[:, :k8] = X[..., 3:]
    RES[:, :k8] = np.where(kept, R, np.nan)
    return E3, BB, RES, count, AM


def _stability(P, AM, e3, B):
    """Eigenvalues of ``A_g = P [B]x - A_M [e3]x`` (batched (..., 3, 3))."""
    A = P @ hat(B) - AM @ hat(e3)
    ev = np.linalg.eigvals(A)
    order = np.argsort(ev.real, axis=-1, kind="stable")
    return A, np.take_along_axis(ev, order, -1)


def _balance(swimmer, loads, Ma, e3, B, v):
    """Residuals of the force and torque balance with the drag matrix (paper eq. balance
    body nondim eps at eps = 0): ``-D [v; Ma e3] + [F; m x B + tau_g]``."""
    if swimmer.M11 is None:
        return math.nan, math.nan
    M = np.block([[swimmer.M11, swimmer.M12], [swimmer.M12.T, swimmer.M22]])
    D = np.linalg.inv(M)
    g_hat = loads.sigma * e3
    load = np.concatenate([loads.force(g_hat),
                           np.cross(swimmer.magnetisation, B) + loads.torque(g_hat)])
    r = -D @ np.concatenate([v, Ma * e3]) + load
    return float(np.max(np.abs(r[:3]))), float(np.max(np.abs(r[3:])))


def solve_loaded(swimmer: Swimmer, *, Ma: float, cos_psi: float, loads: Loads = NEUTRAL,
                 tol: float = _DEFAULT_TOL, track: bool = False,
                 n_steps: int = 40) -> LoadedSet:
    """Every relative equilibrium at ``(Ma, cos psi)`` under vertical gravity ``loads``.

    Complete by construction (the real roots of a quartic, see the module docstring), then
    polished by Newton's method on the six equations and accepted when their residual is
    ``<= tol``. With ``track=True`` each neutral equilibrium (``symswim.solve``) is continued
    in ``gamma`` from 0 (:func:`continuation`) and each equilibrium records the neutral one it
    continues (``neutral``, -1 if born away from them, e.g. at a fold in ``gamma``).

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : float
        The driving, as in :func:`symswim.solve`.
    loads : Loads
        Gravity along the rotation axis (``loads.vertical``); default none.
    tol : float
        Acceptance tolerance on the residual of the six equations.
    track : bool
        Continue the neutral equilibria in ``gamma`` to fill in ``neutral``.
    n_steps : int
        Continuation steps (with ``track``).

    Returns
    -------
    LoadedSet

    Raises
    ------
    InputError
        Gravity not along the rotation axis, bad parameters.

    Examples
    --------
    Without loads the neutral equilibria come back; a heavy swimmer climbs more slowly:

    >>> from symswim import load_swimmer, solve
    >>> sw = load_swimmer("A")
    >>> [round(e.v_ax, 6) for e in solve_loaded(sw, Ma=0.015, cos_psi=0.01).stable]
    [0.000142, 0.000418]
    >>> [round(e.v_ax, 6) for e in solve(sw, Ma=0.015, cos_psi=0.01).stable]
    [0.000142, 0.000418]
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> [round(e.v_up, 6) for e in solve_loaded(sw, Ma=0.015, cos_psi=0.01, loads=heavy).stable]
    [4.2e-05, 0.000321]
    """
    _check_vertical(loads)
    Ma_a, cp_a = validate_parameters(Ma, cos_psi)
    if Ma_a.shape != ():
        raise InputError("solve_loaded takes scalar Ma and cos psi")
    Ma, cos_psi = float(Ma_a), float(cp_a)
    unbalanced = _unbalanced(swimmer, loads, Ma)
    if unbalanced:
        return LoadedSet(swimmer=swimmer, Ma=Ma, cos_psi=cos_psi, loads=loads, equilibria=(),
                         message=unbalanced)
    gravity_rate(swimmer, loads)
    E3, BB, RES, cnt, AM = _solve_flat(swimmer, loads, np.array([Ma]), np.array([cos_psi]), tol)
    P = np.asarray(swimmer.P, dtype=float)
    _, H = gravity_matrices(swimmer, loads)
    C = np.asarray(swimmer.M12) @ hat(np.asarray(swimmer.magnetisation))
    tracked = None
    if track:
        tracked = continuation(swimmer, Ma, cos_psi, loads, n_steps=n_steps)
    records = []
    for k in range(cnt[0]):
        e3, B = E3[0, k], BB[0, k]
        _, ev = _stability(P, AM[0], e3, B)
        scale = np.linalg.norm(P @ hat(B) - AM[0] @ hat(e3))
        idx = int(np.sum(ev.real < -MARGINAL * scale))
        v = C @ B + loads.sigma * (H @ e3)
        v_ax = float(e3 @ v)
        with np.errstate(divide="ignore", invalid="ignore"):
            pitch = 2 * math.pi * v_ax / Ma if Ma > 0 else math.nan
            radius = float(np.linalg.norm(np.cross(e3, v))) / Ma if Ma > 0 else math.nan
        Q = equilibrium_rotation(e3, B, cos_psi)
        fr, tr = _balance(swimmer, loads, Ma, e3, B, v)
        neutral = -1
        if tracked is not None:
            for b in tracked:
                if b.complete and (np.max(np.abs(b.e3[-1] - e3)) + np.max(np.abs(b.B[-1] - B))
                                   < 1e-6):
                    neutral = b.neutral
        records.append(LoadedEquilibrium(
            e3=e3, B=B, eigenvalues=ev, index=idx, stable=idx == 3, v=v, v_ax=v_ax,
            v_up=loads.sigma * v_ax, pitch=pitch, radius=radius, rotation=Q,
            quaternion=rot_to_quat(Q), residual=float(RES[0, k]), force_residual=fr,
            torque_residual=tr, neutral=neutral))
    degenerate, message = _explain(Ma, cos_psi, loads, records)
    return LoadedSet(swimmer=swimmer, Ma=Ma, cos_psi=cos_psi, loads=loads,
                     equilibria=tuple(records), degenerate=degenerate, message=message)


def _explain(Ma, cos_psi, loads, records):
    """``(degenerate, message)`` of a :class:`LoadedSet`: the degenerate drivings, and an
    empty set said so."""
    if abs(cos_psi) == 1.0:
        return True, ("|cos psi| = 1: the field does not rotate; the orientation about e3 is "
                      "not fixed by the equilibrium conditions")
    if Ma == 0.0 and not loads.active:
        return True, "Ma = 0 without loads: the equilibria are not isolated"
    if not records:
        return False, ("no relative equilibrium at these loads (no real root of the quartic "
                       "satisfies the equations)")
    return False, ""


@dataclasses.dataclass(frozen=True, eq=False)
class LoadedBatch(PaddedBatch):
    """Equilibria at many ``(Ma, cos psi)`` under one vertical load, as padded arrays (the
    layout of :class:`symswim.equilibria.EquilibriumBatch`): ``count``, ``stable_count`` of
    shape ``S``; ``index``, ``stable``, ``v_ax``, ``v_up``, ``residual`` of shape ``S + (8,)``;
    ``e3``, ``B`` of shape ``S + (8, 3)``.

    Examples
    --------
    See :func:`solve_loaded_batch`.
    """

    Ma: np.ndarray
    cos_psi: np.ndarray
    count: np.ndarray
    stable_count: np.ndarray
    e3: np.ndarray
    B: np.ndarray
    index: np.ndarray
    stable: np.ndarray
    v_ax: np.ndarray
    v_up: np.ndarray
    residual: np.ndarray
    max_real: np.ndarray


def solve_loaded_batch(swimmer: Swimmer, *, Ma: ArrayLike, cos_psi: ArrayLike,
                       loads: Loads = NEUTRAL, tol: float = _DEFAULT_TOL) -> LoadedBatch:
    """:func:`solve_loaded` on broadcast arrays (vectorised); ``max_real`` is the largest real
    part of the eigenvalues of ``A_g`` (the stability margin is its negative).

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : array_like
        Broadcast together.
    loads : Loads
        Vertical gravity; default none.
    tol : float
        Acceptance tolerance.

    Returns
    -------
    LoadedBatch

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> b = solve_loaded_batch(sw, Ma=[0.005, 0.015, 0.03], cos_psi=0.01, loads=heavy)
    >>> b.count.tolist(), b.stable_count.tolist(), b.v_up.shape
    ([4, 8, 4], [1, 2, 2], (3, 8))
    """
    _check_vertical(loads)
    gravity_rate(swimmer, loads)
    Ma, cos_psi = validate_parameters(Ma, cos_psi)
    shape = Ma.shape
    Mf, cf = Ma.reshape(-1), cos_psi.reshape(-1)
    E3, BB, RES, cnt, AM = _solve_flat(swimmer, loads, Mf, cf, tol)
    P = np.asarray(swimmer.P, dtype=float)
    _, H = gravity_matrices(swimmer, loads)
    C = np.asarray(swimmer.M12) @ hat(np.asarray(swimmer.magnetisation))
    valid = np.isfinite(E3[..., 0])
    index = np.full(E3.shape[:2], -1)
    vax = np.full(E3.shape[:2], np.nan)
    mre = np.full(E3.shape[:2], np.nan)
    if np.any(valid):
        r, c = np.nonzero(valid)
        e3, B = E3[r, c], BB[r, c]
        A, ev = _stability(P, AM[r], e3, B)
        scale = np.linalg.norm(A, axis=(-2, -1))[:, None]
        index[r, c] = np.sum(ev.real < -MARGINAL * scale, -1)
        mre[r, c] = ev.real.max(-1)
        v = B @ C.T + loads.sigma * (e3 @ H.T)
        vax[r, c] = np.sum(e3 * v, -1)
    stable = index == 3
    S8 = shape + (8,)
    return LoadedBatch(Ma=Ma, cos_psi=cos_psi, count=cnt.reshape(shape),
                       stable_count=stable.sum(-1).reshape(shape), e3=E3.reshape(S8 + (3,)),
                       B=BB.reshape(S8 + (3,)), index=index.reshape(S8),
                       stable=stable.reshape(S8), v_ax=vax.reshape(S8),
                       v_up=(loads.sigma * vax).reshape(S8), residual=RES.reshape(S8),
                       max_real=mre.reshape(S8))


# ---------------------------------------------------------------------------------------
# Continuation in gamma from the neutral equilibria
# ---------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class Branch:
    """One neutral equilibrium continued in ``gamma`` (``loads`` scaled by ``s in [0, 1]``).

    ``gamma`` (n,), ``e3``, ``B`` (n, 3), ``v_ax`` (n,), ``stable`` (n,); ``complete`` is
    true when the branch reached the final ``gamma`` (else it ended at a fold, where the
    Newton corrector stopped converging even with halved steps).

    Examples
    --------
    See :func:`continuation`.
    """

    neutral: int
    gamma: np.ndarray
    e3: np.ndarray
    B: np.ndarray
    v_ax: np.ndarray
    stable: np.ndarray
    complete: bool

    @property
    def success(self) -> bool:
        """The branch reached the final ``gamma`` (``complete``)."""
        return bool(self.complete)

    @property
    def message(self) -> str:
        """Where the branch ended."""
        end = "reached" if self.complete else "stopped at a fold before"
        return (f"neutral equilibrium {self.neutral}: {self.gamma.size} points, {end} "
                f"the final gamma")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: the arrays as lists, with ``success`` and ``message``."""
        return {"success": self.success, "message": self.message, "neutral": int(self.neutral),
                "gamma": self.gamma.tolist(), "e3": self.e3.tolist(), "B": self.B.tolist(),
                "v_ax": self.v_ax.tolist(), "stable": np.asarray(self.stable, bool).tolist(),
                "complete": bool(self.complete)}


def continuation(swimmer: Swimmer, Ma: float, cos_psi: float, loads: Loads, *,
                 n_steps: int = 40, tol: float = _DEFAULT_TOL) -> list[Branch]:
    """Natural-parameter continuation of every neutral equilibrium (from the analytic chart,
    :func:`symswim.equilibria.solve`) in ``gamma`` from 0 to ``loads.gamma``, with the secant
    predictor and Newton corrector; step halving down to ``1/(64 n_steps)`` near folds.

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : float
        The driving.
    loads : Loads
        The final loads (vertical gravity).
    n_steps : int
        Equal steps in ``gamma`` (before halving).
    tol : float
        Newton tolerance.

    Returns
    -------
    list of Branch
        One per neutral equilibrium, in the order of :func:`symswim.solve`.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> branches = continuation(sw, 0.015, 0.01, heavy)
    >>> len(branches), all(b.complete for b in branches), len(branches[0].gamma)
    (8, True, 41)
    >>> branches[0].success, len(branches[0].as_dict()["gamma"])
    (True, 41)
    """
    _check_vertical(loads)
    neutral = solve(swimmer, Ma=Ma, cos_psi=cos_psi)
    P = np.asarray(swimmer.P, dtype=float)
    C = np.asarray(swimmer.M12) @ hat(np.asarray(swimmer.magnetisation))
    out = []
    for k, e in enumerate(neutral):
        s, ds = 0.0, 1.0 / n_steps
        e3, B = np.array(e.e3), np.array(e.B)
        prev = None
        G, E, BBs, V, ST = [0.0], [e3], [B], [], []
        complete = True
        while s < 1.0 - 1e-15:
            s_new = min(1.0, s + ds)
            ld = dataclasses.replace(loads, gamma=loads.gamma * s_new)
            K, H = gravity_matrices(swimmer, ld)
            AM = _AM(np.array([Ma]), K, ld.sigma)
            if prev is not None:
                f = (s_new - s) / (s - prev[0]) if s > prev[0] else 0.0
                g3, gB = e3 + f * (e3 - prev[1]), B + f * (B - prev[2])
            else:
                g3, gB = e3, B
            n3, nB, res = _newton(AM, P, np.array([cos_psi]), g3[None], gB[None], steps=12)
            if res[0] <= tol and np.max(np.abs(n3[0] - e3)) < 0.2:
                prev = (s, e3, B)
                s, e3, B = s_new, n3[0], nB[0]
                G.append(loads.gamma * s)
                E.append(e3)
                BBs.append(B)
            else:
                ds /= 2
                if ds < 1.0 / (64 * n_steps):
                    complete = False
                    break
        for g, e3_, B_ in zip(G, E, BBs):
            ld = dataclasses.replace(loads, gamma=g)
            K, H = gravity_matrices(swimmer, ld)
            AM = _AM(np.array([Ma]), K, ld.sigma)[0]
            V.append(float(e3_ @ (C @ B_ + ld.sigma * H @ e3_)))
            ev = np.linalg.eigvals(P @ hat(B_) - AM @ hat(e3_))
            ST.append(bool(np.all(ev.real < 0)))
        out.append(Branch(neutral=k, gamma=np.array(G), e3=np.array(E), B=np.array(BBs),
                          v_ax=np.array(V), stable=np.array(ST), complete=complete))
    return out


# ---------------------------------------------------------------------------------------
# Regime diagrams and the fastest stable speed
# ---------------------------------------------------------------------------------------
def loaded_regime_diagram(swimmer: Swimmer, Ma: ArrayLike, cos_psi: ArrayLike,
                          loads: Loads = NEUTRAL) -> RegimeDiagram:
    """:class:`symswim.regimes.RegimeDiagram` (row = cos psi) under vertical gravity. At
    ``Ma = 0`` the diagram shows ``Ma = 1e-6 sigma1`` (as
    :func:`symswim.regimes.regime_diagram`).

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : array_like, 1-d
        The grid.
    loads : Loads
        Vertical gravity; default none.

    Returns
    -------
    RegimeDiagram

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> d = loaded_regime_diagram(sw, [0.005, 0.015, 0.03], [-0.1, 0.0, 0.1], heavy)
    >>> d.labels.tolist()
    [['0/0', '1/4', '2/4'], ['1/4', '2/8', '2/4'], ['1/4', '1/4', '2/4']]
    """
    Ma = np.asarray(Ma, dtype=float)
    cos_psi = np.asarray(cos_psi, dtype=float)
    if Ma.ndim != 1 or cos_psi.ndim != 1 or Ma.size == 0 or cos_psi.size == 0:
        raise InputError("the regime grid needs non-empty 1-d arrays of Ma and cos psi")
    s1 = float(np.linalg.norm(swimmer.P, 2))
    Ma_eval = np.where(Ma == 0, 1e-6 * s1, Ma)
    b = solve_loaded_batch(swimmer, Ma=Ma_eval[None, :], cos_psi=cos_psi[:, None], loads=loads)
    return RegimeDiagram(Ma=Ma, cos_psi=cos_psi, count=b.count, stable_count=b.stable_count,
                         swimmer_name=swimmer.name)


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class FastestStable:
    """The fastest stable relative equilibrium in a given direction (grid search refined by
    a local search on the same complete solver).

    ``success`` false when there is no stable equilibrium (with the margin) at all; else the
    best one, which may move against the requested direction (``headway`` false: e.g. a heavy
    swimmer that can at best sink slowly). ``v_ax`` is along ``+e_z``, ``v_up`` along the
    upward vertical.

    Examples
    --------
    See :func:`fastest_stable`.
    """

    success: bool
    message: str
    Ma: float
    cos_psi: float
    v_ax: float
    v_up: float
    margin: float
    equilibrium: object
    loads: Loads
    evaluations: int
    headway: bool = True

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (with the best equilibrium's orientation and eigenvalues and
        the loads)."""
        d = {"success": self.success, "message": self.message, "headway": self.headway,
             "Ma": self.Ma,
             "cos_psi": self.cos_psi, "v_ax": self.v_ax, "v_up": self.v_up,
             "margin": self.margin, "evaluations": self.evaluations}
        if self.equilibrium is not None:
            e = self.equilibrium
            d.update(theta=e.theta, phi=e.phi, e3=e.e3.tolist(), B=e.B.tolist(),
                     eigenvalues_real=e.eigenvalues.real.tolist(),
                     eigenvalues_imag=e.eigenvalues.imag.tolist())
        d.update(self.loads.as_dict())
        return d


def _best_on(swimmer, loads, Ma, cp, sign, margin):
    """Best stable ``sign * v_ax`` at each point (vectorised); -inf where none."""
    b = solve_loaded_batch(swimmer, Ma=Ma, cos_psi=cp, loads=loads)
    ok = b.stable & (b.max_real <= -margin)
    val = np.where(ok, sign * b.v_ax, -np.inf) if sign else np.where(
        ok, np.abs(b.v_ax), -np.inf)
    return np.max(val, axis=-1)


def fastest_stable(swimmer: Swimmer, loads: Loads = NEUTRAL, *, sign: int = 1,
                   margin: float = 0.0, cos_psi: float | None = 0.0,
                   Ma_bounds: tuple[float, float] = (0.0, math.inf),
                   cos_psi_bounds: tuple[float, float] = (-1.0, 1.0),
                   grid: tuple[int, int] = (121, 61), refine: int = 4) -> FastestStable:
    """Fastest stable equilibrium moving along ``sign * e_z`` (``sign=+1`` is up
    for the default gravity; 0: largest ``|v_ax|``) with margin ``delta``.

    Grid search over ``Ma`` (``grid[0]`` points in ``[Ma_lo, min(Ma_hi, 1.02 sigma_max)]``,
    ``sigma_max`` bounding every equilibrium: ``Ma <= |A_M e3| + |K| <= sigma1 + |K|``) and
    ``cos psi`` (fixed, or ``grid[1]`` points in its bounds), then ``refine`` rounds of a
    local grid, 5 times finer each, around the best point: the optimum of the complete
    solver's stable branch, accurate to the final grid spacing (reported in ``message``).

    Parameters
    ----------
    swimmer : Swimmer
    loads : Loads
        Vertical gravity; default none.
    sign : {1, -1, 0}
        Along ``+e_z``, ``-e_z``, or either (largest ``|v_ax|``).
    margin : float
        Required stability margin (largest real part of the eigenvalues ``<= -margin``).
    cos_psi : float or None
        Fixed cone angle, or ``None`` to search ``cos_psi_bounds`` too.
    Ma_bounds, cos_psi_bounds : tuple of 2 floats
        The search box.
    grid : tuple of 2 int
        Points in ``Ma`` and (if free) ``cos psi``.
    refine : int
        Rounds of local refinement.

    Returns
    -------
    FastestStable

    Raises
    ------
    InputError
        The ``Ma`` bounds leave no interval.

    Examples
    --------
    At ``cos psi = 0`` (coarse grid), the heavy swimmer's best climbing speed is below the
    neutral one:

    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> heavy = Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.0, 0.05))
    >>> best = fastest_stable(sw, heavy, grid=(41, 1), refine=2)
    >>> best.success, best.headway, round(best.Ma, 4), round(best.v_up, 7)
    (True, True, 0.0332, 0.0008405)
    >>> round(fastest_stable(sw, grid=(41, 1), refine=2).v_up, 7)
    0.0009381
    """
    s1 = float(np.linalg.norm(swimmer.P, 2))
    K, _ = gravity_matrices(swimmer, loads)
    hi = min(float(Ma_bounds[1]), 1.02 * (s1 + float(np.linalg.norm(K, 2))))
    lo = float(Ma_bounds[0])
    if not hi > lo:
        raise InputError("the Ma bounds leave no interval")
    free = cos_psi is None
    cl, ch = (float(cos_psi_bounds[0]), float(cos_psi_bounds[1])) if free else (cos_psi,) * 2
    Ma = np.linspace(max(lo, 1e-6 * s1), hi, grid[0])
    cp = np.linspace(cl, ch, grid[1]) if free else np.array([cos_psi])
    evals = 0
    dM = Ma[1] - Ma[0]
    dc = (cp[1] - cp[0]) if cp.size > 1 else 0.0
    best_val, best = -np.inf, None
    for _r in range(refine + 1):
        val = _best_on(swimmer, loads, Ma[None, :], cp[:, None], sign, margin)
        evals += val.size
        i, j = np.unravel_index(np.argmax(val), val.shape)
        if val[i, j] > best_val:
            best_val, best = float(val[i, j]), (float(Ma[j]), float(cp[i]))
        if not np.isfinite(best_val):
            break
        dM, dc = dM / 5, dc / 5
        Ma = np.clip(best[0] + dM * np.arange(-10, 11), max(lo, 1e-6 * s1), hi)
        cp = np.clip(best[1] + dc * np.arange(-10, 11), cl, ch) if free else cp
    if best is None or not np.isfinite(best_val):
        nan = math.nan
        return FastestStable(success=False, headway=False, equilibrium=None, loads=loads,
                             message=f"no stable equilibrium with margin {margin:g} in the bounds",
                             Ma=nan, cos_psi=nan, v_ax=nan, v_up=nan, margin=nan,
                             evaluations=evals)
    res = solve_loaded(swimmer, Ma=best[0], cos_psi=best[1], loads=loads)
    cand = [e for e in res.stable if -e.eigenvalues.real.max() >= margin]
    key = (lambda e: sign * e.v_ax) if sign else (lambda e: abs(e.v_ax))
    e = max(cand, key=key)
    msg = (f"grid {grid[0]}x{grid[1] if free else 1} refined {refine} times (final spacing "
           f"dMa = {dM * 5:.2e}); v_ax = {e.v_ax:.6g} at Ma = {best[0]:.6g}, "
           f"cos psi = {best[1]:.6g}")
    headway = bool(key(e) > 0)
    if not headway:
        msg = "no stable equilibrium moves in the requested direction; the best: " + msg
    return FastestStable(success=True, message=msg, Ma=best[0], cos_psi=best[1], v_ax=e.v_ax,
                         v_up=loads.sigma * e.v_ax, margin=float(-e.eigenvalues.real.max()),
                         equilibrium=e, loads=loads, evaluations=evals, headway=headway)

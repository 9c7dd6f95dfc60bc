"""Every relative equilibrium of a swimmer at given ``(Ma, cos psi)``, with its stability.

Method (see :mod:`symswim.chart` for the derivation). At fixed ``(Ma, cos psi)`` the angle
``theta`` of an equilibrium is a root of ``T(theta) = f_+(theta) f_-(theta)``, a polynomial of
degree 4 in ``zeta = exp(2 i theta)``. Its coefficients are obtained exactly from five samples
of ``T`` (discrete Fourier transform), its roots as eigenvalues of the companion matrix,
batched over all points at once. Roots near the unit circle are polished by Newton's method on
``T``; each root gives ``theta`` and ``theta + pi``, and for each of these both signs
``s = sign(cos phi)`` are tried: the factor ``f_s`` is polished by Newton's method and the
candidate kept if ``|f_s| <= tol`` (``tol`` on ``cos psi``, default ``1e-11``) and
``Ma^2 W <= 1``. Candidates closer than ``1e-7`` in ``(theta, phi)`` are merged. No root is
missed because the polynomial's roots are all found at once; only within about ``tol`` of a fold
(where two roots merge) is the count ambiguous.

Degenerate cases, handled explicitly:

* ``Ma > sigma1``: no equilibrium (``Ma^2 W >= Ma^2 / sigma1^2 > 1``).
* ``Ma = 0``: the field is static and the equilibria are not isolated (``B = +-m``, any
  rotation about ``B``); the result holds the limits ``Ma -> 0+`` of the isolated branches
  (``phi = 0`` or ``pi``) and is flagged ``degenerate``.
* Small ``Ma``: the polynomial's leading coefficient (``~ Ma^2``) is negligible, two roots go to
  ``0`` and infinity and the reduced quadratic is solved instead (then polished on ``T``).
* ``L(theta) = 0`` (``theta = theta0``, ``theta0 + pi``): ``cos phi`` is not fixed by the psi
  equation and both signs are equilibria; this is a double root of ``T`` but simple roots of
  ``f_+`` and ``f_-``, so both are found by the sign loop.
* ``c01 = 0`` or ``c02 = 0`` (mirror-symmetric swimmers) and ``psi = pi/2``: no special
  treatment is needed beyond the above; they are in the tests.
* ``|cos psi| = 1``: the field does not rotate; the orientation about ``e3`` is then not fixed
  and the result is flagged ``degenerate``.
* Folds: double roots of ``f_s``, found by the same procedure and merged.

Index and stability come from the eigenvalues of ``A`` (index = number of eigenvalues with
negative real part; stable iff index 3).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .chart import Chart, as_chart
from .errors import InputError, SolverError
from .invariants import invariants
from .kinematics import hat, rot_to_quat
from .stability import MARGINAL, eigen_index, routh_index, stability_index, stability_matrix
from .swimmer import Swimmer

__all__ = ["Equilibrium", "EquilibriumSet", "EquilibriumCollection", "EquilibriumBatch",
           "PaddedBatch", "solve", "solve_batch", "equilibria_at", "equilibrium_from_vectors",
           "stability_index",
           "validate_parameters", "equilibrium_rotation",
           "eigen_index",
           "routh_index", "MAX_EQUILIBRIA", "DEFAULT_TOL", "MARGINAL", "check_equilibrium",
           "EquilibriumCheck", "Parameters",
           "stepout_mason"]

#: At most 8 relative equilibria at any ``(Ma, cos psi)`` (degree-4 trigonometric polynomial).
MAX_EQUILIBRIA = 8
#: Default acceptance tolerance on the ``cos psi`` equation.
DEFAULT_TOL = 1e-11
_MERGE = 1e-7
#: Newton steps at most; converged points leave the active set (double roots converge linearly)
_NEWTON_STEPS = 40
#: Harmonics of the theta equation below this (absolute) mean it vanishes identically
_CONTINUUM = 1e-14


@dataclasses.dataclass(frozen=True, eq=False)
class Equilibrium:
    """One relative equilibrium.

    Attributes
    ----------
    theta, phi : float
        Chart coordinates, ``theta`` in ``(-pi, pi]``, ``phi`` in ``[0, pi]``.
    Ma, cos_psi : float
        The parameters (recomputed from the chart at ``(theta, phi)``).
    e3, B : ndarray (3,)
        Lab axis ``e3`` and field direction ``B`` in the body frame.
    eigenvalues : ndarray (3,) complex
        Eigenvalues of ``A = P [B]x - Ma [e3]x``, sorted by real part.
    charpoly : tuple of 3 floats
        ``(a2, a1, a0)`` of ``det(sI - A)``.
    index : int
        Number of eigenvalues with negative real part (marginal ones, ``|Re| <=
        MARGINAL |A|_F``, excluded).
    stable : bool
        ``index == 3``.
    v_ax, pitch, radius : float
        Axial velocity (units ``m B/(eta l^2)``), pitch and radius of the helical path (units
        ``l``).
    twin : int
        Position of the symmetric twin in the parent :class:`EquilibriumSet`.
    rotation : ndarray (3, 3)
        ``Q`` of the paper (``Q e_z = e3``, ``Q (sin psi, 0, cos psi) = B``): maps
        magnetic-frame components to body-frame components; the body-to-lab rotation at time
        ``t`` is ``R3(Ma t) Q^T``.
    quaternion : ndarray (4,)
        ``(q1, q2, q3, q4)``, ``q4 >= 0`` scalar part, with ``Q = Q(q)`` of eq. (paramQ).
    residual : float
        Largest absolute residual of the six equilibrium conditions.

    Examples
    --------
    >>> from symswim import load_swimmer, solve
    >>> e = solve(load_swimmer("A"), Ma=0.015, cos_psi=0.01).stable[0]
    >>> e.index, e.stable, e.twin
    (3, True, 4)
    >>> round(e.theta, 4), round(e.phi, 4), round(e.v_ax, 6)
    (-2.588, 0.5279, 0.000142)
    >>> e.residual < 1e-12
    True
    """

    theta: float
    phi: float
    Ma: float
    cos_psi: float
    e3: np.ndarray
    B: np.ndarray
    eigenvalues: np.ndarray
    charpoly: tuple
    index: int
    stable: bool
    v_ax: float
    pitch: float
    radius: float
    twin: int
    rotation: np.ndarray
    quaternion: np.ndarray
    residual: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (contract keys of ``symswim equilibria --json``)."""
        return {
            "theta": self.theta, "phi": self.phi, "e3": self.e3.tolist(), "B": self.B.tolist(),
            "index": self.index, "stable": self.stable,
            "eigenvalues_real": self.eigenvalues.real.tolist(),
            "eigenvalues_imag": self.eigenvalues.imag.tolist(),
            "v_ax": self.v_ax, "pitch": self.pitch, "radius": self.radius, "twin": self.twin,
            "quaternion": self.quaternion.tolist(), "charpoly": list(self.charpoly),
            "residual": self.residual,
        }


class EquilibriumCollection:
    """What every set of equilibria offers (:class:`EquilibriumSet`, and
    :class:`symswim.loads.LoadedSet` under gravity): counts, the stable ones, iteration.

    Examples
    --------
    >>> from symswim import load_swimmer, solve
    >>> eqs = solve(load_swimmer("A"), Ma=0.015, cos_psi=0.01)
    >>> eqs.count, eqs.stable_count, len(eqs)
    (8, 2, 8)
    >>> [e.index for e in eqs][:4]
    [3, 2, 1, 3]
    """

    equilibria: tuple

    @property
    def success(self) -> bool:
        """Always ``True``: every root was found (bad input raises :class:`InputError`); the
        degenerate cases are explained in ``message``."""
        return True

    @property
    def count(self) -> int:
        """Number of equilibria."""
        return len(self.equilibria)

    @property
    def stable_count(self) -> int:
        """Number of stable equilibria (index 3)."""
        return sum(e.stable for e in self.equilibria)

    @property
    def stable(self) -> tuple:
        """The stable equilibria."""
        return tuple(e for e in self.equilibria if e.stable)

    def __iter__(self):
        return iter(self.equilibria)

    def __len__(self):
        return len(self.equilibria)

    def __getitem__(self, i):
        return self.equilibria[i]


@dataclasses.dataclass(frozen=True, eq=False)
class EquilibriumSet(EquilibriumCollection):
    """All relative equilibria at one ``(Ma, cos psi)``.

    ``equilibria`` are sorted by ``(theta, phi)``; ``degenerate`` flags the parameter values at
    which the equilibria are not isolated (``Ma = 0``, ``|cos psi| = 1``, or a continuum where
    the theta equation vanishes identically, e.g. ``M22 = I`` at ``cos psi = 0``), explained in
    ``message``; ``continuum`` is true in the last case (then no equilibrium is listed).

    Attributes
    ----------
    swimmer : Swimmer
        The swimmer solved for.
    Ma, cos_psi : float
        The requested parameters.
    equilibria : tuple of Equilibrium
        Sorted by ``(theta, phi)``.
    degenerate : bool
        The equilibria are not isolated (see above).
    message : str
        Explanation of ``degenerate`` (empty otherwise).
    continuum : bool
        A continuum of equilibria (not listed).

    Examples
    --------
    >>> from symswim import load_swimmer, solve
    >>> eqs = solve(load_swimmer("A"), Ma=0.015, cos_psi=0.01)
    >>> eqs.count, eqs.stable_count, eqs.degenerate
    (8, 2, False)
    >>> d = eqs.as_dict()
    >>> d["count"], sorted(d["equilibria"][0])[:4]
    (8, ['B', 'charpoly', 'e3', 'eigenvalues_imag'])
    >>> solve(load_swimmer("A"), Ma=0.0, cos_psi=0.5).degenerate
    True
    """

    swimmer: Swimmer
    Ma: float
    cos_psi: float
    equilibria: tuple
    degenerate: bool = False
    message: str = ""
    continuum: bool = False

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary: the contract keys of ``symswim equilibria --json``."""
        return {
            "swimmer": self.swimmer.name, "magnetisation": self.swimmer.magnetisation.tolist(),
            "Ma": self.Ma, "cos_psi": self.cos_psi, "count": self.count,
            "stable_count": self.stable_count, "degenerate": self.degenerate,
            "continuum": self.continuum,
            "message": self.message, "equilibria": [e.as_dict() for e in self.equilibria],
        }


class PaddedBatch:
    """The result contract of the padded batches (:class:`EquilibriumBatch`,
    :class:`symswim.loads.LoadedBatch`): ``success``, ``message`` and ``as_dict`` (every
    array field as nested lists; complex ones split into ``_real`` and ``_imag``).

    Examples
    --------
    >>> from symswim import load_swimmer, solve_batch
    >>> b = solve_batch(load_swimmer("A"), Ma=[0.005, 0.015], cos_psi=0.01)
    >>> b.success, b.message
    (True, '2 points: 12 equilibria, 3 stable')
    >>> d = b.as_dict()
    >>> d["count"], len(d["eigenvalues_real"][0])
    ([4, 8], 8)
    """

    @property
    def success(self) -> bool:
        """Always ``True``: every point was solved (bad input raises)."""
        return True

    @property
    def message(self) -> str:
        """How many points, equilibria and stable ones."""
        return (f"{int(np.size(self.count))} points: {int(np.sum(self.count))} equilibria, "
                f"{int(np.sum(self.stable_count))} stable")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary of every field, with ``success`` and ``message``."""
        out: dict[str, Any] = {"success": self.success, "message": self.message}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None:
                out[f.name] = None
            elif np.iscomplexobj(v):
                out[f.name + "_real"], out[f.name + "_imag"] = v.real.tolist(), v.imag.tolist()
            else:
                out[f.name] = np.asarray(v).tolist()
        return out


@dataclasses.dataclass(frozen=True, eq=False)
class EquilibriumBatch(PaddedBatch):
    """Equilibria at many parameter points, as padded arrays.

    For input arrays of broadcast shape ``S``: ``count``, ``stable_count`` and ``degenerate``
    have shape ``S``; ``theta``, ``phi``, ``index``, ``stable``, ``v_ax`` have shape
    ``S + (8,)`` with slot ``k < count`` filled (sorted by ``(theta, phi)``), the rest NaN
    (``index`` -1, ``stable`` False); ``eigenvalues`` has shape ``S + (8, 3)``.
    ``continuum`` (shape ``S``) marks points with a continuum of equilibria (count 0 there;
    also flagged ``degenerate``).

    Examples
    --------
    >>> from symswim import load_swimmer, solve_batch
    >>> b = solve_batch(load_swimmer("A"), Ma=[0.005, 0.015, 0.03], cos_psi=0.01)
    >>> b.count.tolist(), b.stable_count.tolist(), b.theta.shape
    ([4, 8, 4], [1, 2, 2], (3, 8))
    """

    Ma: np.ndarray
    cos_psi: np.ndarray
    count: np.ndarray
    stable_count: np.ndarray
    degenerate: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    index: np.ndarray
    stable: np.ndarray
    v_ax: np.ndarray
    eigenvalues: np.ndarray
    continuum: np.ndarray | None = None


def _check_tol(tol):
    if not (isinstance(tol, (int, float, np.floating)) and math.isfinite(tol) and tol > 0):
        raise InputError(f"tol must be a finite number > 0, got {tol!r}")


class Parameters(NamedTuple):
    """A driving ``(Ma, cos_psi)`` by name (a tuple: unpacking works): broadcast float arrays
    from :func:`validate_parameters`, floats where one point is meant (the value a
    :class:`symswim.dynamics.PiecewiseConstant` holds at its end).

    Examples
    --------
    >>> validate_parameters(0.01, [0.0, 0.1]).cos_psi.tolist()
    [0.0, 0.1]
    """

    Ma: np.ndarray | float
    cos_psi: np.ndarray | float


def validate_parameters(Ma: ArrayLike, cos_psi: ArrayLike) -> Parameters:
    """``(Ma, cos_psi)`` as broadcast float arrays, or a one-line :class:`InputError`
    (non-finite, ``Ma < 0``, ``|cos psi| > 1``, incompatible shapes).

    Examples
    --------
    >>> [a.shape for a in validate_parameters([0.01, 0.02], 0.0)]
    [(2,), (2,)]
    >>> validate_parameters(-1.0, 0.0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: Ma must be >= 0 (reverse the field's sense of rotation instead)
    """
    Ma = np.asarray(Ma, dtype=float)
    cos_psi = np.asarray(cos_psi, dtype=float)
    if not (np.all(np.isfinite(Ma)) and np.all(np.isfinite(cos_psi))):
        raise InputError("Ma and cos psi must be finite")
    if np.any(Ma < 0):
        raise InputError("Ma must be >= 0 (reverse the field's sense of rotation instead)")
    if np.any(np.abs(cos_psi) > 1):
        raise InputError("cos psi must lie in [-1, 1]")
    try:
        Ma, cos_psi = np.broadcast_arrays(Ma, cos_psi)
    except ValueError:
        raise InputError(f"Ma and cos psi have incompatible shapes {Ma.shape}, {cos_psi.shape}") \
            from None
    return Parameters(Ma, cos_psi)


def _wrap(theta):
    t = np.mod(theta + math.pi, 2 * math.pi) - math.pi
    return np.where(t <= -math.pi, t + 2 * math.pi, t)


def _newton(fn, theta, args, *, steps=_NEWTON_STEPS, guard=None):
    """Vectorised Newton iteration on ``theta`` for ``fn(theta, *args) -> (f, df, ...)``.

    Steps are clipped to 1e-3 so that a root is never traded for a distant one; points whose
    step fell below round-off leave the active set.
    """
    theta = np.array(theta, dtype=float)
    active = np.arange(theta.size)
    for _ in range(steps):
        if active.size == 0:
            break
        out = fn(theta[active], *(a[active] for a in args))
        f, df = out[0], out[1]
        usable = np.abs(df) > 0
        if guard is not None:
            usable &= guard(out)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(usable, f / df, 0.0)
        step = np.clip(np.nan_to_num(step), -1e-3, 1e-3)
        theta[active] -= step
        active = active[np.abs(step) > 1e-14 * (1 + np.abs(theta[active]))]
    return theta


def _roots_theta(chart: Chart, Ma, cp):
    """Candidate roots ``theta`` (N, 4) of ``T`` (NaN where none), Newton-polished on ``T``.

    ``T`` is a trigonometric polynomial of degree 2 in ``t = 2 theta``; with
    ``x = tan((t - o)/2)`` it becomes a real quartic in ``x`` (times ``(1 + x^2)^-2``), whose
    leading coefficient is ``T`` at ``t = o + pi``. The offset ``o`` in ``{0, pi/2, pi, 3pi/2}``
    is chosen per point to make that coefficient largest, so no root hides at infinity. The
    real roots come from the eigenvalues of the companion matrices of all points at once.
    Each root ``theta`` (taken in ``(-pi/2, pi/2]``) stands for ``theta + pi`` too.

    Also returns a mask of the points where ``T`` vanishes identically (all harmonics within
    round-off of 0): there the equilibria form a continuum (see :func:`solve`).
    """
    eq = chart.theta_equation
    n = Ma.size
    A0, A1, B1, A2, B2 = eq.harmonics(Ma, cp)
    C1, C2 = A1 - 1j * B1, A2 - 1j * B2  # T = Re(A0 + C1 e^{it} + C2 e^{2it})
    offsets = np.array([0.0, 0.5, 1.0, 1.5]) * math.pi
    lead = np.abs(A0[:, None] + (C1[:, None] * np.exp(1j * (offsets + math.pi))).real
                  + (C2[:, None] * np.exp(2j * (offsets + math.pi))).real)
    o = offsets[np.argmax(lead, axis=1)]
    C1, C2 = C1 * np.exp(1j * o), C2 * np.exp(2j * o)
    A1, B1, A2, B2 = C1.real, -C1.imag, C2.real, -C2.imag
    poly = np.stack([A0 - A1 + A2, 2 * B1 - 4 * B2, 2 * A0 - 6 * A2, 2 * B1 + 4 * B2,
                     A0 + A1 + A2], axis=1)  # x^4 .. x^0
    scale = np.max(np.abs(poly), axis=1)
    # T is a product of two O(1) factors (cos psi, Ma K, L are O(1)); its harmonics vanish to
    # round-off only where T == 0 identically, i.e. a continuum of equilibria
    continuum = np.max(np.abs(np.stack([A0, A1, B1, A2, B2])), axis=0) <= _CONTINUUM
    theta = np.full((n, 4), np.nan)
    good = (scale > 0) & (np.abs(poly[:, 0]) > 1e-13 * scale)  # else T == 0 (degenerate)
    if np.any(good):
        p = poly[good] / poly[good, :1]
        comp = np.zeros((p.shape[0], 4, 4))
        comp[:, 0, :] = -p[:, 1:]
        comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1
        x = np.linalg.eigvals(comp)
        real = np.abs(x.imag) <= 1e-5 * (1 + np.abs(x))
        t = o[good, None] + 2 * np.arctan(x.real)
        th = np.where(real, t / 2, np.nan)
        theta[good] = th - np.ceil((th - math.pi / 2) / math.pi) * math.pi
    ok = np.isfinite(theta)
    if np.any(ok):
        Mr = np.broadcast_to(Ma[:, None], theta.shape)[ok]
        cr = np.broadcast_to(cp[:, None], theta.shape)[ok]
        theta[ok] = _newton(eq.T, theta[ok], (Mr, cr))
    return theta, continuum


def _chart_residual(Ma_c, cp_c, Ma, cp, sigma1):
    return np.maximum(np.abs(Ma_c - Ma) / sigma1, np.abs(cp_c - cp))


def _polish_chart(eq, theta, phi, Ma, cp, sigma1, steps=3):
    """Newton's method on the chart itself, ``(Ma, cos psi)(theta, phi) = (Ma, cp)``.

    Its Jacobian is singular only at folds, so this restores full accuracy where the factor
    ``f_s`` has a square-root singularity (``phi`` near ``pi/2``). A step is kept only where it
    lowers the residual. Returns ``theta, phi`` and the residual (``Ma`` relative to
    ``sigma1``, ``cos psi`` absolute).
    """
    Ma_c, cp_c, J = eq.chart(theta, phi)
    res = _chart_residual(Ma_c, cp_c, Ma, cp, sigma1)
    for _ in range(steps):
        r = np.stack([Ma_c - Ma, cp_c - cp], axis=-1)
        det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            dth = (J[..., 1, 1] * r[..., 0] - J[..., 0, 1] * r[..., 1]) / det
            dph = (-J[..., 1, 0] * r[..., 0] + J[..., 0, 0] * r[..., 1]) / det
        good = np.isfinite(dth) & np.isfinite(dph) & (np.abs(dth) + np.abs(dph) < 1e-3)
        th_new = np.where(good, theta - np.nan_to_num(dth), theta)
        ph_new = np.clip(np.where(good, phi - np.nan_to_num(dph), phi), 0.0, math.pi)
        Ma_n, cp_n, J_n = eq.chart(th_new, ph_new)
        res_n = _chart_residual(Ma_n, cp_n, Ma, cp, sigma1)
        better = good & (res_n < res)
        theta = np.where(better, th_new, theta)
        phi = np.where(better, ph_new, phi)
        res = np.where(better, res_n, res)
        Ma_c = np.where(better, Ma_n, Ma_c)
        cp_c = np.where(better, cp_n, cp_c)
        J = np.where(better[..., None, None], J_n, J)
        if not np.any(better):
            break
    return theta, phi, res


def _accepted_roots(chart: Chart, Ml, cl, tol):
    """The accepted chart points at each ``(Ml, cl)`` as padded ``(theta, phi)`` (n', 8), one
    slot per ``(root, sign of cos phi)``, each written with ``theta`` in ``(-pi/2, pi/2]``
    (it stands for its twin pair), and the mask of points with a continuum."""
    eq = chart.theta_equation
    roots, flat = _roots_theta(chart, Ml, cl)  # (n', 4); each root stands for theta, theta + pi
    th = np.repeat(roots, 2, axis=1)  # slots (root, s) with s = +1, -1
    sg = np.tile([1.0, -1.0], (Ml.size, 4))
    Mb = np.broadcast_to(Ml[:, None], th.shape)
    cb = np.broadcast_to(cl[:, None], th.shape)
    ok = np.isfinite(th)
    f0 = eq.factor(th[ok], Mb[ok], cb[ok], sg[ok])[0]
    fa = np.full(th.shape, np.inf)
    fa[ok] = np.abs(f0)
    f_other = fa.reshape(-1, 4, 2)[:, :, ::-1].reshape(th.shape)
    # the wrong sign is off by |f_+ - f_-| = 2 |cos phi L|: try a sign where it is the smaller
    # residual of the two, or where both are small (L ~ 0: both signs may be equilibria)
    ok &= (fa <= f_other) | (fa < 1e-4)
    args = (Mb[ok], cb[ok], sg[ok])
    t_ok = _newton(eq.factor, th[ok], args, guard=lambda out: out[2] <= 1 + 1e-12)
    _, _, _, cphi, sphi = eq.factor(t_ok, *args)
    p_ok = np.arctan2(np.minimum(sphi, 1.0), cphi)
    t_ok, p_ok, res = _polish_chart(eq, t_ok, p_ok, args[0], args[1], chart.invariants.sigma1)
    accept = res <= tol  # (theta, phi) is a chart point: Ma <= w(theta) holds by construction
    th_acc = np.full(th.shape, np.nan)
    ph_acc = np.full(th.shape, np.nan)
    th_acc[ok] = np.where(accept, t_ok, np.nan)
    ph_acc[ok] = np.where(accept, p_ok, np.nan)
    # Each slot stands for a twin pair {(theta, phi), (theta + pi, pi - phi)}: write it with
    # theta in (-pi/2, pi/2] (shifting theta by an odd multiple of pi maps phi to pi - phi).
    kk = np.ceil((th_acc - math.pi / 2) / math.pi)
    th_acc = th_acc - kk * math.pi
    ph_acc = np.where(np.mod(kk, 2) == 1, math.pi - ph_acc, ph_acc)
    return th_acc, ph_acc, flat


def _merged_pairs(th_acc, ph_acc):
    """One slot per distinct twin pair (NaN elsewhere), duplicates merged pairwise, across the
    seam ``theta = +-pi/2`` too; ``None`` where no point has any."""
    valid = np.isfinite(th_acc)
    k = int(valid.sum(axis=1).max()) if valid.size else 0
    if k == 0:
        return None
    pack = np.argsort(~valid, axis=1, kind="stable")[:, :k]
    th_acc = np.take_along_axis(th_acc, pack, axis=1)
    ph_acc = np.take_along_axis(ph_acc, pack, axis=1)
    dth = np.abs(th_acc[:, :, None] - th_acc[:, None, :])
    dph = np.abs(ph_acc[:, :, None] - ph_acc[:, None, :])
    dph_seam = np.abs(ph_acc[:, :, None] + ph_acc[:, None, :] - math.pi)
    earlier = np.tril(np.ones((k, k), dtype=bool), -1)
    finite = np.isfinite(th_acc)
    keep = np.zeros_like(finite)
    todo = np.ones(len(th_acc), dtype=bool)
    # Merge near-duplicates; where more than 4 twin pairs (8 equilibria, the maximum of a
    # degree-4 trigonometric polynomial) would remain, the copies of one root near a
    # degenerate point (a fold meeting phi = pi/2) were polished less accurately: merge those
    # rows again with a coarser tolerance.
    for merge in (_MERGE, 1e-6, 1e-5, 1e-4, 1e-3):
        same = (((dth < merge) & (dph < merge)) | ((math.pi - dth < merge) & (dph_seam < merge)))
        dup = np.any(same & earlier[None], axis=2)
        keep[todo] = (finite & ~dup)[todo]
        todo &= keep.sum(axis=1) > MAX_EQUILIBRIA // 2
        if not np.any(todo):
            break
    return np.where(keep, th_acc, np.nan), np.where(keep, ph_acc, np.nan)


def _solve_flat(chart: Chart, Ma, cp, tol):
    """Core of :func:`solve_batch` on flat arrays: padded ``theta, phi`` (N, 8), counts and
    the mask of points with a continuum of equilibria."""
    n = Ma.size
    theta = np.full((n, MAX_EQUILIBRIA), np.nan)
    phi = np.full((n, MAX_EQUILIBRIA), np.nan)
    count = np.zeros(n, dtype=int)
    continuum = np.zeros(n, dtype=bool)
    live = np.flatnonzero(Ma <= chart.invariants.sigma1 * (1 + 1e-12))
    if live.size == 0:
        return theta, phi, count, continuum
    Ml, cl = Ma[live], cp[live]
    th_acc, ph_acc, flat = _accepted_roots(chart, Ml, cl, tol)
    continuum[live] = flat & (Ml > 0)
    pairs = _merged_pairs(th_acc, ph_acc)
    if pairs is None:
        return theta, phi, count, continuum
    tw_t, tw_p = Chart.twin(*pairs)
    th_all = np.concatenate([pairs[0], tw_t], axis=1)
    ph_all = np.concatenate([pairs[1], tw_p], axis=1)
    valid = np.isfinite(th_all)
    order = np.lexsort((np.where(valid, ph_all, np.inf), np.where(valid, th_all, np.inf)),
                       axis=1)
    th_all = np.take_along_axis(th_all, order, axis=1)
    ph_all = np.take_along_axis(ph_all, order, axis=1)
    cnt = valid.sum(axis=1)
    if np.any(cnt > MAX_EQUILIBRIA):  # impossible for a degree-4 trigonometric polynomial
        raise SolverError("more than 8 equilibria found; please report this swimmer")
    m = min(th_all.shape[1], MAX_EQUILIBRIA)
    theta[live, :m] = th_all[:, :m]
    phi[live, :m] = ph_all[:, :m]
    count[live] = cnt
    return theta, phi, count, continuum


def _eigen(chart: Chart, theta, phi):
    A, a2, a1, a0 = chart.evaluate("stability", theta, phi)
    ev = np.linalg.eigvals(A) if A.size else np.zeros(theta.shape + (3,), dtype=complex)
    order = np.argsort(ev.real, axis=-1, kind="stable")
    ev = np.take_along_axis(ev, order, axis=-1)
    return ev, (a2, a1, a0), A


def solve_batch(swimmer_or_chart: Swimmer | Chart, *, Ma: ArrayLike, cos_psi: ArrayLike,
                tol: float = DEFAULT_TOL,
                eigenvalues: bool = False, velocity: bool = True) -> EquilibriumBatch:
    """All equilibria at every point of broadcast arrays ``Ma``, ``cos_psi`` (vectorised).

    Parameters
    ----------
    swimmer_or_chart : Swimmer or Chart
        Pass a :class:`~symswim.chart.Chart` to reuse its compiled functions.
    Ma, cos_psi : array_like
        Mason numbers (``>= 0``) and cosines of the cone angle (in ``[-1, 1]``).
    tol : float
        Acceptance tolerance on the ``cos psi`` equation.
    eigenvalues : bool
        Also compute the eigenvalues of ``A`` (else NaN); the index always comes from the
        Routh–Hurwitz coefficients, which is faster and agrees with the eigenvalues off the
        bifurcation curves.
    velocity : bool
        Compute ``v_ax`` (else NaN); regime diagrams do not need it.

    Returns
    -------
    EquilibriumBatch
        Counts and padded per-equilibrium arrays over the broadcast shape of the inputs.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> b = solve_batch(load_swimmer("A"), Ma=[[0.015], [0.03]], cos_psi=[0.01, 0.5])
    >>> b.count.tolist(), b.stable_count.tolist()
    ([[8, 0], [4, 0]], [[2, 0], [2, 0]])
    """
    chart = as_chart(swimmer_or_chart)
    _check_tol(tol)
    Ma, cos_psi = validate_parameters(Ma, cos_psi)
    shape = Ma.shape
    th, ph, cnt, continuum = _solve_flat(chart, Ma.reshape(-1), cos_psi.reshape(-1), tol)
    valid = np.isfinite(th)
    ev = np.full(th.shape + (3,), np.nan + 0j)
    vax = np.full(th.shape, np.nan)
    index = np.full(th.shape, -1)
    if np.any(valid):
        tv, pv = th[valid], ph[valid]
        A, a2, a1, a0 = chart.evaluate("stability", tv, pv)
        index[valid] = stability_index(A, a2, a1, a0)
        if eigenvalues:
            e = np.linalg.eigvals(A)
            ev[valid] = np.take_along_axis(e, np.argsort(e.real, axis=-1, kind="stable"), -1)
        if velocity:
            vax[valid] = chart.evaluate("velocity", tv, pv)[0]
    stable = index == 3
    degenerate = (Ma.reshape(-1) == 0) | (np.abs(cos_psi.reshape(-1)) == 1) | continuum
    return EquilibriumBatch(
        Ma=Ma, cos_psi=cos_psi, count=cnt.reshape(shape),
        stable_count=stable.sum(axis=1).reshape(shape), degenerate=degenerate.reshape(shape),
        theta=th.reshape(shape + (MAX_EQUILIBRIA,)), phi=ph.reshape(shape + (MAX_EQUILIBRIA,)),
        index=index.reshape(shape + (MAX_EQUILIBRIA,)),
        stable=stable.reshape(shape + (MAX_EQUILIBRIA,)),
        v_ax=vax.reshape(shape + (MAX_EQUILIBRIA,)),
        eigenvalues=ev.reshape(shape + (MAX_EQUILIBRIA, 3)),
        continuum=continuum.reshape(shape),
    )



def equilibria_at(chart: Chart, theta: Sequence[float], phi: Sequence[float]
                  ) -> list[Equilibrium]:
    """Full :class:`Equilibrium` records at chart points (twins unresolved, ``twin=-1``).

    Parameters
    ----------
    chart : Chart
        The swimmer's compiled chart.
    theta, phi : sequence of float
        Chart coordinates; each point is an equilibrium at the ``(Ma, cos psi)`` it maps to.

    Returns
    -------
    list of Equilibrium
        One per point (``residual`` NaN: no requested parameters to compare with).

    Examples
    --------
    >>> from symswim import Chart, load_swimmer
    >>> [e] = equilibria_at(Chart(load_swimmer("A")), [-2.587983698980903], [0.5279424656082918])
    >>> round(e.Ma, 6), round(e.cos_psi, 6), e.stable, e.twin
    (0.015, 0.01, True, -1)
    """
    theta = np.asarray(theta, dtype=float).reshape(-1)
    phi = np.asarray(phi, dtype=float).reshape(-1)
    if theta.size == 0:
        return []
    Ma, cp, e3, B = chart.evaluate("chart", theta, phi)
    ev, (a2, a1, a0), A = _eigen(chart, theta, phi)
    idx = eigen_index(ev, A)
    v_ax, pitch, radius, _, _ = chart.evaluate("velocity", theta, phi)
    out = []
    for k in range(theta.size):
        Q = equilibrium_rotation(e3[k], B[k], cp[k])
        out.append(Equilibrium(
            theta=float(theta[k]), phi=float(phi[k]), Ma=float(Ma[k]), cos_psi=float(cp[k]),
            e3=e3[k], B=B[k], eigenvalues=ev[k], charpoly=(float(a2[k]), float(a1[k]),
                                                             float(a0[k])),
            index=int(idx[k]), stable=bool(idx[k] == 3),
            v_ax=float(v_ax[k]), pitch=float(pitch[k]), radius=float(radius[k]), twin=-1,
            rotation=Q, quaternion=rot_to_quat(Q), residual=float("nan")))
    return out


def equilibrium_from_vectors(swimmer: Swimmer, e3: ArrayLike, B: ArrayLike, *,
                             residual: float = float("nan")) -> Equilibrium:
    """The :class:`Equilibrium` with lab axis ``e3`` and field ``B`` (body frame) of a
    swimmer, in numpy (no chart to build): its chart coordinates by inverting the chart map
    (``theta = atan2(e3 . eta2, e3 . eta1)``, ``phi = atan2(B . b(theta), B . beta0)``),
    ``Ma = sin(phi) w(theta)``, stability and velocities as in :mod:`symswim.chart`. For a
    point computed elsewhere (the joint design, where the magnetisation is a variable); it is
    an equilibrium only if ``(e3, B)`` is one (``residual`` records the caller's check).

    Parameters
    ----------
    swimmer : Swimmer
    e3, B : array_like (3,)
        Unit vectors; ``Ma e3 = P B`` for an equilibrium.
    residual : float
        Stored as the equilibrium's residual.

    Returns
    -------
    Equilibrium
        With ``twin = -1`` (no parent set).

    Examples
    --------
    >>> from symswim import load_swimmer, solve
    >>> sw = load_swimmer("A")
    >>> e = solve(sw, Ma=0.015, cos_psi=0.01).equilibria[0]
    >>> f = equilibrium_from_vectors(sw, e.e3, e.B)
    >>> bool(abs(f.theta - e.theta) < 1e-9 and abs(f.Ma - 0.015) < 1e-9), f.stable == e.stable
    (True, True)
    """
    e3 = np.asarray(e3, dtype=float).reshape(3)
    B = np.asarray(B, dtype=float).reshape(3)
    inv = invariants(swimmer)
    beta, eta, s1, s2 = inv.beta, inv.eta, inv.sigma1, inv.sigma2
    theta = math.atan2(float(e3 @ eta[:, 2]), float(e3 @ eta[:, 1]))
    c, s = math.cos(theta), math.sin(theta)
    w = 1.0 / math.sqrt(c * c / s1**2 + s * s / s2**2)
    b = w * (c / s1 * beta[:, 1] + s / s2 * beta[:, 2])
    phi = math.atan2(float(B @ b), float(B @ beta[:, 0]))
    Ma, cp = math.sin(phi) * w, float(e3 @ B)
    A = stability_matrix(swimmer.P, B, e3, Ma)
    ev = np.linalg.eigvals(A)
    ev = ev[np.argsort(ev.real, kind="stable")]
    _, a2, a1, a0 = np.poly(A).real
    index = int(eigen_index(ev[None, :], A[None, :, :])[0])
    g = np.asarray(swimmer.chirality, dtype=float) @ e3
    Q = equilibrium_rotation(e3, B, cp)
    return Equilibrium(theta=theta, phi=phi, Ma=Ma, cos_psi=cp, e3=e3, B=B, eigenvalues=ev,
                       charpoly=(float(a2), float(a1), float(a0)), index=index,
                       stable=index == 3, v_ax=Ma * float(e3 @ g),
                       pitch=2 * math.pi * float(e3 @ g),
                       radius=float(np.linalg.norm(np.cross(e3, g))), twin=-1, rotation=Q,
                       quaternion=rot_to_quat(Q), residual=float(residual))


def equilibrium_rotation(e3: ArrayLike, B: ArrayLike, cos_psi: float) -> np.ndarray:
    """``Q`` with ``Q e_z = e3`` and ``Q (sin psi, 0, cos psi) = B`` (see :class:`Equilibrium`):
    the orientation of an equilibrium from its body-frame axis and field.

    Examples
    --------
    >>> equilibrium_rotation(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), 0.0).tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    x = B - cos_psi * e3
    nx = np.linalg.norm(x)
    if nx < 1e-12:  # field along the axis: any x direction orthogonal to e3
        x = np.cross(e3, [1.0, 0.0, 0.0] if abs(e3[0]) < 0.9 else [0.0, 1.0, 0.0])
        nx = np.linalg.norm(x)
    x = x / nx
    z = e3 / np.linalg.norm(e3)
    return np.column_stack([x, np.cross(z, x), z])


def solve(swimmer_or_chart: Swimmer | Chart, *, Ma: float, cos_psi: float,
          tol: float = DEFAULT_TOL) -> EquilibriumSet:
    """Every relative equilibrium at one ``(Ma, cos psi)``, with stability, velocity, twin.

    The equilibria are exact roots of the chart's theta equation (see the module docstring);
    each carries the residual of the six original conditions at the requested parameters.

    Parameters
    ----------
    swimmer_or_chart : Swimmer or Chart
        Pass a :class:`~symswim.chart.Chart` to reuse its compiled functions.
    Ma : float
        Mason number, ``>= 0``.
    cos_psi : float
        Cosine of the cone angle between the field and the rotation axis, in ``[-1, 1]``.
    tol : float
        Acceptance tolerance on the ``cos psi`` equation.

    Returns
    -------
    EquilibriumSet
        At most :data:`MAX_EQUILIBRIA` equilibria, sorted by ``(theta, phi)``.

    Raises
    ------
    InputError
        ``Ma < 0``, ``|cos psi| > 1``, non-finite or array parameters, bad ``tol``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> eqs = solve(sw, Ma=0.015, cos_psi=0.01)
    >>> eqs.count, eqs.stable_count
    (8, 2)
    >>> [round(e.v_ax, 6) for e in eqs.stable]
    [0.000142, 0.000418]

    Beyond the step-out number ``sigma1`` there is no equilibrium:

    >>> solve(sw, Ma=0.1, cos_psi=0.0).count
    0
    """
    chart = as_chart(swimmer_or_chart)
    _check_tol(tol)
    Ma_a, cp_a = validate_parameters(Ma, cos_psi)
    if Ma_a.shape != ():
        raise InputError("solve takes scalar Ma and cos psi; use solve_batch for arrays")
    Ma, cos_psi = float(Ma_a), float(cp_a)
    th, ph, cnt, continuum = _solve_flat(chart, np.array([Ma]), np.array([cos_psi]), tol)
    th, ph = th[0, : cnt[0]], ph[0, : cnt[0]]
    eqs = equilibria_at(chart, th, ph)
    twin_t, twin_p = Chart.twin(th, ph)
    records = []
    for k, e in enumerate(eqs):
        d = np.abs(_wrap(th - twin_t[k])) + np.abs(ph - twin_p[k])
        j = int(np.argmin(d)) if d.size else -1
        res = np.asarray(chart.residual(Ma, cos_psi, e.e3, e.B)).reshape(-1)
        records.append(dataclasses.replace(
            e, twin=j if d[j] < 1e-6 else -1, residual=float(np.max(np.abs(res)))))
    message, degenerate = "", False
    if continuum[0]:
        inv = chart.invariants
        degenerate = True
        message = (f"a continuum of equilibria (not listed): the theta equation vanishes "
                   f"identically at this (Ma, cos psi), as for a degenerate P = M22 [m]x "
                   f"(sigma1 = {inv.sigma1:.6g}, sigma2 = {inv.sigma2:.6g})")
    elif Ma == 0.0:
        degenerate = True
        message = ("Ma = 0: the field is static and equilibria are not isolated (B = +-m, any "
                   "rotation about B); listed are the limits Ma -> 0+ of the isolated branches")
    elif abs(cos_psi) == 1.0:
        degenerate = True
        message = ("|cos psi| = 1: the field does not rotate; the orientation about e3 is not "
                   "fixed by the equilibrium conditions")
    return EquilibriumSet(swimmer=chart.swimmer, Ma=Ma, cos_psi=cos_psi, equilibria=tuple(records),
                          degenerate=degenerate, message=message, continuum=bool(continuum[0]))


class EquilibriumCheck(NamedTuple):
    """The independent check of an equilibrium (a tuple: ``res, ev = check_equilibrium(...)``).

    Examples
    --------
    >>> EquilibriumCheck(0.0, np.zeros(3)).residual
    0.0
    """

    residual: float
    eigenvalues: np.ndarray


def check_equilibrium(M22: ArrayLike, m: ArrayLike, Ma: float, cos_psi: float, e3: ArrayLike,
                      B: ArrayLike) -> EquilibriumCheck:
    """Independent numpy check of an equilibrium: residual and eigenvalues.

    Parameters
    ----------
    M22 : ndarray (3, 3)
        Rotational mobility (body frame).
    m, e3, B : array_like (3,)
        Unit magnetisation, lab axis and field (body frame).
    Ma, cos_psi : float

    Returns
    -------
    residual : float
        Largest absolute value of the six equations ``Ma e3 - M22 (m x B)``,
        ``e3 . B - cos psi``, ``|e3|^2 - 1``, ``|B|^2 - 1`` (and ``|m|^2 - 1``).
    eigenvalues : ndarray (3,) complex
        Eigenvalues of ``A = M22 [m]x [B]x - Ma [e3]x`` (numpy), sorted by real part.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim import load_swimmer
    >>> sw = load_swimmer("A")
    >>> e = solve(sw, Ma=0.015, cos_psi=0.01).stable[0]
    >>> res, ev = check_equilibrium(sw.M22, sw.magnetisation, e.Ma, e.cos_psi, e.e3, e.B)
    >>> res < 1e-12, bool(np.allclose(ev, e.eigenvalues))
    (True, True)
    """
    m, e3, B = (np.asarray(x, dtype=float) for x in (m, e3, B))
    r = np.concatenate([Ma * e3 - M22 @ np.cross(m, B), [e3 @ B - cos_psi, e3 @ e3 - 1,
                                                         B @ B - 1, m @ m - 1]])
    A = stability_matrix(M22 @ hat(m), B, e3, Ma)
    ev = np.linalg.eigvals(A)
    return EquilibriumCheck(float(np.max(np.abs(r))), ev[np.argsort(ev.real, kind="stable")])


#: Points of the first scan of :func:`stepout_mason` and of each nested scan.
STEPOUT_SCAN = 64
STEPOUT_NESTED = 33


def _last_stable(chart, Ma, cos_psi):
    """Index of the last point of ``Ma`` with a stable equilibrium at ``cos_psi``, or -1."""
    b = solve_batch(chart, Ma=Ma, cos_psi=np.full(Ma.shape, cos_psi), velocity=False)
    ok = np.nonzero(b.stable_count > 0)[0]
    return int(ok[-1]) if ok.size else -1


def stepout_mason(swimmer_or_chart: Swimmer | Chart, *, cos_psi: float,
                  tol: float = 1e-9) -> float:
    """The step-out Mason number at ``cos psi``: the largest ``Ma`` at which a stable relative
    equilibrium exists (paper sec. 4.1: beyond it the swimming mode breaks down).

    Every equilibrium has ``Ma <= sigma1`` (eq. param a, with ``sigma1 >= sigma2``), so the
    search covers ``(0, sigma1]``: a scan of :data:`STEPOUT_SCAN` points, then nested scans of
    :data:`STEPOUT_NESTED` points of the bracket after the last stable point until it is
    narrower than ``tol sigma1``. The result is a point where a stable equilibrium was found
    (the lower end of the final bracket), so it is below the true step-out by at most
    ``tol sigma1``; ``sigma1`` itself when the equilibrium at ``Ma = sigma1`` is stable. A
    stable window narrower than the first scan's spacing ``sigma1 / 64`` above the last
    stable scan point is not seen.

    Parameters
    ----------
    swimmer_or_chart : Swimmer or Chart
    cos_psi : float
        The cone angle's cosine, in ``[-1, 1]``.
    tol : float
        Resolution relative to ``sigma1``, ``> 0``.

    Returns
    -------
    float
        The step-out Mason number, or ``NaN`` when no equilibrium is stable at any
        ``Ma`` in ``(0, sigma1]`` (callers that need one raise their own error).

    Examples
    --------
    Swimmer A is stable at the top of its branch: at ``cos psi = 0`` it steps out at
    ``sigma1``; at ``cos psi = 0.5`` it has no equilibrium at all:

    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> round(stepout_mason(A, cos_psi=0.0), 6), stepout_mason(A, cos_psi=0.5)
    (0.033303, nan)
    """
    chart = as_chart(swimmer_or_chart)
    cos_psi = float(validate_parameters(0.0, cos_psi)[1])
    if not (math.isfinite(tol) and tol > 0):
        raise InputError(f"tol must be a finite number > 0, got {tol}")
    inv = chart.invariants
    top = max(inv.sigma1, inv.sigma2)
    Ma = np.linspace(0.0, top, STEPOUT_SCAN + 1)[1:]
    k = _last_stable(chart, Ma, cos_psi)
    if k < 0:
        return math.nan
    while k < Ma.size - 1 and Ma[k + 1] - Ma[k] > tol * top:
        Ma = np.linspace(Ma[k], Ma[k + 1], STEPOUT_NESTED)
        k = max(_last_stable(chart, Ma, cos_psi), 0)
    return float(Ma[k])

"""Identification: a swimmer's ``P`` (and chirality) from step-out and speed observations.

Paper: the last paragraph of the conclusions proposes inferring ``P`` from the step-out
boundary and the ``v_ax(Ma)`` curves; this module does it.

What the data can determine (derived here, checked in the tests)
-----------------------------------------------------------------
Everything observable is invariant under a rotation of the body frame, and ``P = M22 [m]x``
does not depend on ``m . M22 m``. In a right-handed body frame ``(m, u1, u2)`` in which the
block of ``M22`` on the plane orthogonal to ``m`` is diagonal,

    M22 = [[a, b1, b2], [b1, lambda1, 0], [b2, 0, lambda2]],
    P   = [[0, b2, -b1], [0, 0, -lambda1], [0, lambda2, 0]],

so ``P`` modulo rotations has exactly **four** parameters ``(lambda1, lambda2, b1, b2)``
(``a`` is invisible). The six chart coefficients ``(sigma1, sigma2, c01, c02, c11, c12)`` are
functions of these four: they are not independent (``c11 = sigma1 R11 = -sigma2 R22`` and
``c12 = sigma2 R12 + sigma1 R21`` with ``R = [beta_i . eta_j]`` a rotation whose first row is
``(beta0 . eta0, c01/sigma1, c02/sigma2)``). The four canonical parameters are fixed only up
to the rotations by multiples of ``pi/2`` about ``m``: ``(l1, l2, b1, b2) ~ (l2, l1, b2, -b1)
~ (l1, l2, -b1, -b2)``; results are reported in the representative with ``lambda1 >=
lambda2``, ``b1 >= 0``. The mirror image of a swimmer has the same step-out curve (it maps
each equilibrium to the twin of section 3.2, with opposite eigenvalues), so the signs of
``c01, c02, c12`` are conventions (see :mod:`symswim.invariants`); ``|c|`` are reported.

Speeds: ``v_ax = Ma e3 . Ch e3`` with ``e3`` in the plane ``range(P) = span(eta1, eta2)``, so
speed data determine only the symmetric 2x2 block ``H`` of ``Ch`` on that plane (3 numbers,
reported in the ``(eta1, eta2)`` basis); the other 6 entries of ``Ch`` are invisible.

Forward map
-----------
* :func:`stepout_curve`: ``Ma_so(cos psi)``, the largest ``Ma`` with a stable equilibrium. The
  boundary of the stable set is made of fold curves (``det J = 0``, equivalently
  ``a0 = -det A = 0``) and Hopf curves (``a2 a1 = a0``, ``a1 > 0``); the candidates at a given
  ``cos psi`` are the intersections of the level set with these curves (from
  :func:`symswim.regimes.boundaries`, then Newton on ``(cos psi - c, g) = 0``, exact to
  round-off), and ``Ma_so`` is the largest candidate with a stable equilibrium just below it.
* :func:`speed_curves`: ``v_ax`` along the level set ``cos psi = c`` of the chart, which is
  solved in closed form (``cos psi = R(theta) cos(phi - delta(theta))``).

Inverse problem (:func:`identify`)
----------------------------------
Weighted least squares solved by Ipopt in the simultaneous form: the unknowns are the four
canonical parameters (and ``H``), and for each observation the unit field ``B`` in the body
frame at the equilibrium. An equilibrium is parametrised by ``B`` alone (``Ma = |P B|``,
``e3 = P B/Ma``, ``cos psi = B . P B/Ma``; no SVD needed, smooth in the parameters). A
step-out observation ``(c, Ma)`` adds the constraints ``|B| = 1``, ``cos psi(B) = c`` and
``g(B) = 0`` with ``g = a0`` (fold) or ``a2 a1 - a0`` (Hopf), the branch chosen from the exact
forward map at the current estimate and re-chosen in an outer loop until it agrees with the
forward map at the solution; a speed observation ``(c, Ma, v)`` adds ``|B| = 1``,
``cos psi = c``, ``|P B| = Ma`` with the stable equilibrium nearest in ``v_ax``. Multi-start:
random canonical parameters scaled by the data are screened by a coarse forward map and the best
are refined. Uncertainty: Gauss–Newton covariance ``(J^T W J)^-1`` with ``J`` the sensitivity
of the predictions obtained by the implicit function theorem, propagated to the derived
quantities by the delta method; or a parametric bootstrap.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import casadi as ca
import numpy as np

from .cache import ObjectCache
from .chart import Chart, as_chart
from .equilibria import solve, solve_batch, stability_index
from .errors import InputError
from .nlp import ipopt_options
from .swimmer import Swimmer
from .symbolic import charpoly_coefficients, hat, vectorised_call

__all__ = [
    "StepoutCurve", "SpeedCurve", "Observations", "Estimate", "Identifiability",
    "IdentifyResult", "stepout_curve", "speed_curves", "stable_speeds",
    "canonical_parameters", "canonical_swimmer", "read_observations", "identify",
    "invariants_batch", "synthetic_stepout",
]

_DERIVED = ("sigma1", "sigma2", "c01_abs", "c02_abs", "c11_abs", "c12_abs", "rho",
            "lambda1", "lambda2", "b_norm")
_IPOPT = ipopt_options(tol=1e-10, max_iter=300)


# =========================================================================================
# canonical form
# =========================================================================================
def canonical_parameters(swimmer: Swimmer) -> np.ndarray:
    """The four parameters ``(lambda1, lambda2, b1, b2)`` of ``P`` modulo rotations.

    In the right-handed frame ``(m, u1, u2)`` where ``M22`` restricted to the plane orthogonal
    to ``m`` is ``diag(lambda1, lambda2)`` (``lambda1 >= lambda2``) and ``b = (m . M22 u1,
    m . M22 u2)`` with ``b1 >= 0`` (see the module docstring).

    Examples
    --------
    Swimmer A's ``P`` modulo rotations; its canonical swimmer has the same invariants:

    >>> from symswim import invariants, load_swimmer
    >>> A = load_swimmer("A")
    >>> p = canonical_parameters(A)
    >>> p.round(6).tolist()
    [0.033195, 0.024108, 0.002681, 0.000366]
    >>> round(invariants(canonical_swimmer(p)).sigma1, 6), round(invariants(A).sigma1, 6)
    (0.033304, 0.033304)
    """
    m = swimmer.magnetisation
    t = np.eye(3)[int(np.argmin(np.abs(m)))]
    u1 = np.cross(m, t)
    u1 /= np.linalg.norm(u1)
    u2 = np.cross(m, u1)
    F = np.column_stack([m, u1, u2])
    M = F.T @ swimmer.M22 @ F
    lam, V = np.linalg.eigh(M[1:, 1:])
    V = V[:, ::-1]
    lam = lam[::-1]
    if np.linalg.det(V) < 0:
        V[:, 1] *= -1
    b = M[0, 1:] @ V
    return _canonicalise(np.array([lam[0], lam[1], b[0], b[1]]))


def _canonicalise(p) -> np.ndarray:
    """Representative of the orbit ``(l1,l2,b1,b2) ~ (l2,l1,b2,-b1)``: ``l1 >= l2``, ``b1 >= 0``
    (and ``b2 >= 0`` where ``b1 = 0``)."""
    l1, l2, b1, b2 = (float(x) for x in p)
    if l2 > l1:
        l1, l2, b1, b2 = l2, l1, b2, -b1
    if b1 < 0 or (b1 == 0 and b2 < 0):
        b1, b2 = -b1, -b2
    return np.array([l1, l2, b1, b2])


def _canonical_M22(p) -> np.ndarray:
    l1, l2, b1, b2 = (float(x) for x in p)
    a = b1**2 / l1 + b2**2 / l2 + 0.5 * (l1 + l2)  # invisible in P; any value making M22 PD
    return np.array([[a, b1, b2], [b1, l1, 0.0], [b2, 0.0, l2]])


def _plane_basis(P):
    """Orthonormal basis ``(n1, n2)`` of ``range(P)`` by Gram–Schmidt on ``P e2, P e3``
    (numpy or CasADi)."""
    if isinstance(P, np.ndarray):
        x, y = P[:, 1], P[:, 2]
        n1 = x / np.linalg.norm(x)
        y = y - (y @ n1) * n1
        return n1, y / np.linalg.norm(y)
    x, y = P[:, 1], P[:, 2]
    n1 = x / ca.norm_2(x)
    y = y - ca.dot(y, n1) * n1
    return n1, y / ca.norm_2(y)


def _P_of(p):
    l1, l2, b1, b2 = p[0], p[1], p[2], p[3]
    if isinstance(p, np.ndarray):
        return np.array([[0.0, b2, -b1], [0.0, 0.0, -l1], [0.0, l2, 0.0]])
    return ca.vertcat(ca.horzcat(0, b2, -b1), ca.horzcat(0, 0, -l1), ca.horzcat(0, l2, 0))


def canonical_swimmer(params, chirality_block=None, *, name="identified") -> Swimmer:
    """A swimmer (canonical frame, ``m = (1, 0, 0)``) with the given ``(lambda1, lambda2, b1,
    b2)``; ``chirality_block`` ``H`` (2x2, symmetric) is the chirality on ``range(P)`` in the
    basis ``(n1, n2)`` of :func:`_plane_basis` (``Ch = N H N^T``, zero elsewhere).

    Examples
    --------
    >>> s = canonical_swimmer([2.0, 1.0, 0.5, 0.0])
    >>> s.magnetisation.tolist(), s.name
    ([1.0, 0.0, 0.0], 'identified')
    """
    p = np.asarray(params, dtype=float)
    M22 = _canonical_M22(p)
    if chirality_block is None:
        M12 = np.zeros((3, 3))
    else:
        n1, n2 = _plane_basis(_P_of(p))
        N = np.column_stack([n1, n2])
        M12 = N @ np.asarray(chirality_block, dtype=float) @ N.T @ M22
    return Swimmer.from_mobility(M12, M22, [1.0, 0.0, 0.0], name=name)


# =========================================================================================
# vectorised invariants (for sweeps over magnetisations)
# =========================================================================================
def invariants_batch(M22, m) -> dict:
    """``sigma1, sigma2, c01, c02, c11, c12, theta0`` for many magnetisations at once.

    Same conventions as :func:`symswim.invariants` (``beta2 = beta0 x beta1``, ``c01 >= 0``),
    in closed form (no SVD): in a right-handed frame ``(m, u1, u2)``, ``P`` has first row
    ``(0, w)`` with ``w = (m . M22 u2, -m . M22 u1)`` and block ``Pb = [[u1 M22 u2, -u1 M22
    u1], [u2 M22 u2, -u1 M22 u2]]`` on the plane; ``Q = w w^T + Pb^T Pb`` has eigenvalues
    ``sigma1^2 >= sigma2^2`` and top projector ``Pi``; ``beta2 = J beta1`` with ``J = [[0, -1],
    [1, 0]]``; then ``c01^2 = w Pi w``, ``c01 c02 = tr(w w^T J Pi)``, ``c11 = tr(Pb Pi)``,
    ``c12 = tr((Pb + Pb^T) J Pi)``.

    Parameters
    ----------
    M22 : array (3, 3)
    m : array (..., 3)
        Magnetisations (normalised here).

    Examples
    --------
    The same values as :func:`symswim.invariants`, for a batch of magnetisations:

    >>> import numpy as np
    >>> from symswim import invariants, load_swimmer
    >>> A = load_swimmer("A")
    >>> inv = invariants_batch(A.M22, np.array([A.magnetisation, [0.0, 0.0, 1.0]]))
    >>> inv["sigma1"].shape, round(float(inv["sigma1"][0]), 6), round(invariants(A).sigma1, 6)
    ((2,), 0.033304, 0.033304)
    """
    m = np.asarray(m, dtype=float)
    m = m / np.linalg.norm(m, axis=-1, keepdims=True)
    M22 = np.asarray(M22, dtype=float)
    t = np.where((np.abs(m[..., 0]) < 0.9)[..., None], np.array([1.0, 0, 0]),
                 np.array([0, 1.0, 0]))
    u1 = np.cross(m, t)
    u1 /= np.linalg.norm(u1, axis=-1, keepdims=True)
    u2 = np.cross(m, u1)

    def form(x, y):
        return np.einsum("...i,ij,...j->...", x, M22, y)

    b1, b2 = form(m, u1), form(m, u2)
    C11, C12, C22 = form(u1, u1), form(u1, u2), form(u2, u2)
    w0, w1 = b2, -b1
    p00, p01, p10, p11 = C12, -C11, C22, -C12
    Q00 = w0 * w0 + p00 * p00 + p10 * p10
    Q01 = w0 * w1 + p00 * p01 + p10 * p11
    Q11 = w1 * w1 + p01 * p01 + p11 * p11
    disc = np.sqrt((Q00 - Q11) ** 2 + 4 * Q01**2)
    s1sq, s2sq = (Q00 + Q11 + disc) / 2, np.maximum((Q00 + Q11 - disc) / 2, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        P00, P01, P11 = (Q00 - s2sq) / disc, Q01 / disc, (Q11 - s2sq) / disc
    # J Pi = [[-P01, -P11], [P00, P01]]
    JP = (-P01, -P11, P00, P01)
    c01sq = w0 * w0 * P00 + 2 * w0 * w1 * P01 + w1 * w1 * P11
    c0102 = w0 * w0 * JP[0] + w0 * w1 * (JP[2] + JP[1]) + w1 * w1 * JP[3]
    c11 = p00 * P00 + (p01 + p10) * P01 + p11 * P11
    S00, S01, S11 = 2 * p00, p01 + p10, 2 * p11
    c12 = S00 * JP[0] + S01 * (JP[2] + JP[1]) + S11 * JP[3]
    c01 = np.sqrt(np.maximum(c01sq, 0.0))
    c02sq = np.maximum(w0 * w0 + w1 * w1 - c01sq, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        c02 = np.where(c01 > 1e-300, c0102 / c01, np.sqrt(c02sq))
    s1, s2 = np.sqrt(s1sq), np.sqrt(s2sq)
    th0 = np.arctan2(-c01 * s2, c02 * s1)
    th0 = np.where(th0 <= -math.pi / 2, th0 + math.pi, np.where(th0 > math.pi / 2,
                                                                th0 - math.pi, th0))
    return {"sigma1": s1, "sigma2": s2, "c01": c01, "c02": c02, "c11": c11, "c12": c12,
            "theta0": th0}


def _smooth_derived(q):
    """Smooth closed forms (numpy or CasADi) of ``sigma1, sigma2, c01^2, c02^2, c11, c12``
    in terms of canonical parameters ``q = (l1, l2, b1, b2)`` (derivation: module docstring
    of :func:`_derived`)."""
    l1, l2, b1, b2 = q[0], q[1], q[2], q[3]
    sqrt = np.sqrt if isinstance(q, np.ndarray) else ca.sqrt
    Q00, Q01, Q11 = b2**2 + l2**2, -b1 * b2, b1**2 + l1**2
    t, d = Q00 + Q11, Q00 * Q11 - Q01**2
    disc = sqrt((Q00 - Q11) ** 2 + 4 * Q01**2)
    s1sq, s2sq = (t + disc) / 2, (t - disc) / 2
    P00, P01, P11 = (Q00 - s2sq) / disc, Q01 / disc, (Q11 - s2sq) / disc
    w0, w1 = b2, -b1
    c01sq = w0**2 * P00 + 2 * w0 * w1 * P01 + w1**2 * P11
    c02sq = (w0**2 + w1**2) - c01sq
    c11 = (l2 - l1) * P01
    c12 = (l2 - l1) * (P00 - P11)
    _ = d
    return sqrt(s1sq), sqrt(s2sq), c01sq, c02sq, c11, c12


def _derived(params) -> np.ndarray:
    """Derived quantities ``_DERIVED`` of canonical parameters (numpy, smooth where the
    ``|c|`` do not vanish).

    With ``Q = P^T P`` restricted to ``span(u1, u2)`` (``[[b2^2 + l2^2, -b1 b2], [-b1 b2,
    b1^2 + l1^2]]``, eigenvalues ``sigma1^2 >= sigma2^2``) and ``Pi`` the spectral projector on
    its top eigenvector ``beta1``: ``c01^2 = w . Pi w``, ``c02^2 = |w|^2 - c01^2`` with ``w =
    (b2, -b1)`` (the row ``m^T P``), ``c11 = (l2 - l1) Pi_12`` and ``c12 = (l2 - l1) (Pi_11 -
    Pi_22)`` (from ``P`` restricted to the plane, ``[[0, -l1], [l2, 0]]``, and ``beta2 = m x
    beta1``); see :func:`_smooth_derived`."""
    p = np.asarray(params, dtype=float)
    inv = invariants_batch(_canonical_M22(p), np.array([1.0, 0.0, 0.0]))
    s1, s2 = float(inv["sigma1"]), float(inv["sigma2"])
    c01, c02 = float(inv["c01"]), float(inv["c02"])
    rho = math.hypot(c01 / s1, c02 / s2)
    return np.array([s1, s2, abs(c01), abs(c02), abs(float(inv["c11"])),
                     abs(float(inv["c12"])), rho, p[0], p[1], math.hypot(p[2], p[3])])


# =========================================================================================
# forward map
# =========================================================================================
@dataclasses.dataclass(frozen=True, eq=False)
class StepoutCurve:
    """The step-out curve ``Ma_so(cos psi)``: the largest Mason number with a stable
    equilibrium.

    Attributes
    ----------
    cos_psi, Ma : ndarray (n,)
        ``Ma`` is NaN where no stable equilibrium exists at any ``Ma > 0``.
    kind : ndarray (n,) of str
        ``"fold"`` or ``"hopf"``: the bifurcation at which stability is lost ('' if none).
    theta, phi : ndarray (n,)
        Chart coordinates of the step-out point.
    B : ndarray (n, 3)
        Unit field in the body frame at the step-out point.
    swimmer_name : str

    Examples
    --------
    Returned by :func:`stepout_curve`:

    >>> from symswim import load_swimmer
    >>> c = stepout_curve(load_swimmer("A"), [0.0], n_theta=91, n_phi=46)
    >>> c.kind.tolist(), c.B.shape, c.swimmer_name
    (['fold'], (1, 3), 'A')
    """

    cos_psi: np.ndarray
    Ma: np.ndarray
    kind: np.ndarray
    theta: np.ndarray
    phi: np.ndarray
    B: np.ndarray
    swimmer_name: str



_NEWTON_CACHE = ObjectCache()


def _newton_fns(chart: Chart):
    """CasADi ``(theta, phi, c) -> (F, J)`` with ``F = (cos psi - c, g)`` for fold/hopf."""
    return _NEWTON_CACHE.get(chart, "newton", lambda: _build_newton_fns(chart))


def _build_newton_fns(chart: Chart):
    th, ph, c = ca.SX.sym("theta"), ca.SX.sym("phi"), ca.SX.sym("c")
    Ma, cp, _, _ = chart.chart(th, ph)
    _, a2, a1, a0 = chart.stability(th, ph)
    fns = {}
    for kind, g in (("fold", chart.fold(th, ph)), ("hopf", a2 * a1 - a0)):
        F = ca.vertcat(cp - c, g)
        J = ca.jacobian(F, ca.vertcat(th, ph))
        fns[kind] = ca.Function(kind, [th, ph, c], [F[0], F[1], J[0, 0], J[0, 1], J[1, 0],
                                                   J[1, 1], Ma, a1])
    return fns


def _intersections(chart, curves, kind, cos_psi):
    """Intersections of the level sets ``cos psi = c_j`` with the polylines ``curves``:
    arrays ``(j, theta, phi, Ma)`` after Newton refinement."""
    fn = _newton_fns(chart)[kind]
    J, T, Ph = [], [], []
    for cv in curves:
        d = cv.cos_psi[:, None] - cos_psi[None, :]  # (nv, nc)
        s = np.sign(d)
        seg, j = np.nonzero(s[:-1] * s[1:] <= 0)
        if seg.size == 0:
            continue
        d0, d1 = d[seg, j], d[seg + 1, j]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d0 != d1, d0 / (d0 - d1), 0.0)
        dth = np.angle(np.exp(1j * (cv.theta[seg + 1] - cv.theta[seg])))
        J.append(j)
        T.append(cv.theta[seg] + t * dth)
        Ph.append(cv.phi[seg] + t * (cv.phi[seg + 1] - cv.phi[seg]))
    if not J:
        e = np.zeros(0)
        return e.astype(int), e, e, e
    j, th, ph = np.concatenate(J), np.concatenate(T), np.concatenate(Ph)
    c = cos_psi[j]
    for _ in range(12):
        F0, F1, J00, J01, J10, J11, _, _ = vectorised_call(fn, th, ph, c)
        det = J00 * J11 - J01 * J10
        with np.errstate(divide="ignore", invalid="ignore"):
            dt = np.where(det != 0, (J11 * F0 - J01 * F1) / det, 0.0)
            dp = np.where(det != 0, (-J10 * F0 + J00 * F1) / det, 0.0)
        dt, dp = np.clip(dt, -0.05, 0.05), np.clip(dp, -0.05, 0.05)
        th, ph = th - dt, ph - dp
        if np.max(np.abs(dt) + np.abs(dp), initial=0.0) < 1e-14:
            break
    F0, F1, *_, Ma, a1 = vectorised_call(fn, th, ph, c)
    ok = (np.abs(F0) < 1e-9) & (ph > 0) & (ph < math.pi) & np.isfinite(Ma)
    if kind == "hopf":
        ok &= a1 > 0
    return j[ok], th[ok], ph[ok], Ma[ok]


def stepout_curve(swimmer_or_chart, cos_psi, *, bounds=None, n_theta: int = 361,
                  n_phi: int = 181, rel_below: float = 1e-6) -> StepoutCurve:
    """Exact step-out curve ``Ma_so(cos psi)`` (see the module docstring).

    Parameters
    ----------
    swimmer_or_chart : Swimmer or Chart
    cos_psi : array_like (n,)
        Values of ``cos psi`` in ``[-1, 1]``.
    bounds : symswim.regimes.Boundaries, optional
        Precomputed fold and Hopf curves (else traced with ``n_theta x n_phi``).
    rel_below : float
        A candidate counts if an equilibrium is stable at ``Ma (1 - rel_below)``.

    Examples
    --------
    Swimmer A loses its last stable equilibrium at a fold, at ``Ma = sigma1`` for ``cos psi =
    0``; a coarse grid for the fold curves suffices here:

    >>> from symswim import load_swimmer
    >>> c = stepout_curve(load_swimmer("A"), [-0.1, 0.0, 0.1], n_theta=91, n_phi=46)
    >>> c.Ma.round(6).tolist(), c.kind.tolist()
    ([0.032165, 0.033303, 0.032195], ['fold', 'fold', 'fold'])
    """
    from .regimes import boundaries

    chart = as_chart(swimmer_or_chart)
    c = np.atleast_1d(np.asarray(cos_psi, dtype=float))
    if c.ndim != 1 or not np.all(np.isfinite(c)) or np.any(np.abs(c) > 1):
        raise InputError("cos psi must be finite values in [-1, 1]")
    if bounds is None:
        bounds = boundaries(chart, n_theta=n_theta, n_phi=n_phi)
    cand = [(*_intersections(chart, bounds.folds, "fold", c), "fold"),
            (*_intersections(chart, bounds.hopfs, "hopf", c), "hopf")]
    j = np.concatenate([x[0] for x in cand])
    th = np.concatenate([x[1] for x in cand])
    ph = np.concatenate([x[2] for x in cand])
    Ma = np.concatenate([x[3] for x in cand])
    kinds = np.concatenate([np.full(x[0].size, x[4]) for x in cand])
    n = c.size
    out_Ma = np.full(n, np.nan)
    out_th = np.full(n, np.nan)
    out_ph = np.full(n, np.nan)
    out_kind = np.full(n, "", dtype=object)
    if j.size:
        below = solve_batch(chart, np.maximum(Ma * (1 - rel_below), 0.0), c[j], velocity=False)
        good = below.stable_count > 0
        order = np.argsort(-Ma)
        for k in order:
            if good[k] and not np.isfinite(out_Ma[j[k]]):
                out_Ma[j[k]], out_th[j[k]], out_ph[j[k]] = Ma[k], th[k], ph[k]
                out_kind[j[k]] = kinds[k]
    B = np.full((n, 3), np.nan)
    ok = np.isfinite(out_Ma)
    if np.any(ok):
        B[ok] = chart.evaluate("chart", out_th[ok], out_ph[ok])[3]
    return StepoutCurve(cos_psi=c, Ma=out_Ma, kind=out_kind.astype(str), theta=out_th,
                        phi=out_ph, B=B, swimmer_name=chart.swimmer.name)


@dataclasses.dataclass(frozen=True, eq=False)
class SpeedCurve:
    """``v_ax`` along the equilibria at fixed ``cos psi`` (one branch of the level set).

    ``theta, phi, Ma, v_ax`` are arrays along the branch (NaN separates pieces), ``stable`` a
    boolean array (index 3), ``branch`` is ``+1`` or ``-1`` (``phi = delta +- arccos(c/R)``).

    Examples
    --------
    Returned by :func:`speed_curves`:

    >>> from symswim import load_swimmer
    >>> c = speed_curves(load_swimmer("A"), [0.01], n=181)[0]
    >>> c.cos_psi, c.branch, c.Ma.shape, c.stable.dtype.name
    (0.01, 1, (181,), 'bool')
    """

    cos_psi: float
    branch: int
    theta: np.ndarray
    phi: np.ndarray
    Ma: np.ndarray
    v_ax: np.ndarray
    stable: np.ndarray


def speed_curves(swimmer_or_chart, cos_psi, *, n: int = 1441) -> tuple:
    """The curves ``v_ax(Ma)`` at each given ``cos psi``, exact at every vertex.

    Along ``cos psi = c`` of the chart: ``cos psi = cos(phi) L + sin(phi) K w = R cos(phi -
    delta)`` with ``R = sqrt(L^2 + K^2 w^2)``, ``delta = atan2(K w, L)``, so for each
    ``theta`` (``n`` samples) the level set has ``phi = delta +- arccos(c/R)`` where
    ``|c| <= R`` and ``phi`` is in ``[0, pi]``. Returns a tuple of :class:`SpeedCurve` (two
    branches per ``cos psi``).

    Examples
    --------
    Two branches of the level set per ``cos psi``:

    >>> from symswim import load_swimmer
    >>> curves = speed_curves(load_swimmer("A"), [0.01, 0.5], n=181)
    >>> [(c.cos_psi, c.branch) for c in curves]
    [(0.01, 1), (0.01, -1), (0.5, 1), (0.5, -1)]
    """
    chart = as_chart(swimmer_or_chart)
    cs = np.atleast_1d(np.asarray(cos_psi, dtype=float))
    th = np.linspace(-math.pi, math.pi, n)
    K, W, L = (np.asarray(v) for v in chart.evaluate("theta_parts", th))
    w = 1 / np.sqrt(W)
    R = np.hypot(L, K * w)
    delta = np.arctan2(K * w, L)
    out = []
    for c in cs:
        with np.errstate(invalid="ignore"):
            acos = np.arccos(np.clip(c / R, -1, 1))
        for sgn in (1, -1):
            ph = delta + sgn * acos
            ph = np.mod(ph + math.pi, 2 * math.pi) - math.pi
            ok = (np.abs(c) <= R) & (ph > 0) & (ph < math.pi)
            phv = np.where(ok, ph, 0.5)
            Ma, _, _, _ = chart.evaluate("chart", th, phv)
            vax = chart.evaluate("velocity", th, phv)[0]
            A, a2, a1, a0 = chart.evaluate("stability", th, phv)
            stable = stability_index(A, a2, a1, a0) == 3
            nan = np.where(ok, 1.0, np.nan)
            out.append(SpeedCurve(cos_psi=float(c), branch=sgn, theta=th * nan, phi=ph * nan,
                                  Ma=Ma * nan, v_ax=vax * nan, stable=stable & ok))
    return tuple(out)


def stable_speeds(swimmer_or_chart, Ma: float, cos_psi: float) -> np.ndarray:
    """``v_ax`` of the stable equilibria at ``(Ma, cos psi)`` (exact, via :func:`solve`).

    Examples
    --------
    Swimmer A is bistable at the paper's marked point:

    >>> from symswim import load_swimmer
    >>> stable_speeds(load_swimmer("A"), 0.015, 0.01).round(6).tolist()
    [0.000142, 0.000418]
    """
    res = solve(swimmer_or_chart, Ma, cos_psi)
    return np.array([e.v_ax for e in res.stable])


# =========================================================================================
# observations
# =========================================================================================
@dataclasses.dataclass(frozen=True, eq=False)
class Observations:
    """Measured step-out points ``(cos_psi, Ma)`` and optional speeds
    ``(speed_cos_psi, speed_Ma, speed_v_ax)`` (non-dimensional, paper's scaling).

    Examples
    --------
    >>> obs = Observations(cos_psi=[-0.1, 0.0, 0.1], Ma=[0.0322, 0.0333, 0.0322])
    >>> obs.Ma.shape, obs.has_speeds
    ((3,), False)
    """

    cos_psi: np.ndarray
    Ma: np.ndarray
    speed_cos_psi: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    speed_Ma: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    speed_v_ax: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))

    def __post_init__(self):
        for f in ("cos_psi", "Ma", "speed_cos_psi", "speed_Ma", "speed_v_ax"):
            object.__setattr__(self, f, np.atleast_1d(np.asarray(getattr(self, f),
                                                                 dtype=float)).reshape(-1))

    @property
    def has_speeds(self) -> bool:
        return self.speed_v_ax.size > 0


def csv_rows(path, what, columns=()):
    """Header and data rows of a comma-separated file (``#`` comment lines and blank lines
    skipped): ``(header, [(line number, text, fields), ...])``, with one-line errors for a
    missing, unreadable, non-UTF-8 or empty file, a header without ``columns``, a row of the
    wrong width, or no data. Shared
    by the non-dimensional reader here and the lab-unit one of :mod:`symswim.lab`."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read {what} file {str(path)!r}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{what} file {str(path)!r} is not UTF-8 text (byte {exc.start})") \
            from None
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines:
        raise InputError(f"{what} file {str(path)!r} is empty")
    header = [h.strip() for h in lines[0].split(",")]
    if any(col not in header for col in columns):
        raise InputError(f"{what} file {str(path)!r} needs the header columns "
                         f"{','.join(columns)} (got {lines[0]!r})")
    rows = []
    for k, ln in enumerate(lines[1:], start=2):
        parts = [x.strip() for x in ln.split(",")]
        if len(parts) != len(header):
            raise InputError(f"{what} file {str(path)!r}, data line {k}: expected "
                             f"{len(header)} fields, got {len(parts)}")
        rows.append((k, ln, parts))
    if not rows:
        raise InputError(f"{what} file {str(path)!r} has a header but no data")
    return header, rows


def csv_floats(path, what, rows, idx):
    """The fields ``idx`` of ``rows`` (from :func:`csv_rows`) as an array (n, len(idx))."""
    out = []
    for k, ln, parts in rows:
        try:
            out.append([float(parts[i]) for i in idx])
        except ValueError:
            raise InputError(f"{what} file {str(Path(path))!r}, data line {k}: not a number in "
                             f"{ln!r}") from None
    return np.array(out)


def _read_csv(path, columns, what):
    header, rows = csv_rows(path, what, columns)
    return csv_floats(path, what, rows, [header.index(col) for col in columns]).T


def synthetic_stepout(swimmer_or_chart, n: int, noise: float, rng, *,
                      bounds=None) -> Observations:
    """Synthetic step-out data: the exact step-out Mason numbers (:func:`stepout_curve`) at
    ``n`` values of ``cos psi`` spread over the range with a stable equilibrium, with Gaussian
    relative noise of standard deviation ``noise``; ``rng`` a numpy Generator; ``bounds`` the
    fold and Hopf curves, as in :func:`stepout_curve`.

    Examples
    --------
    Six exact (noise-free) step-out points of swimmer A, from fold curves traced on a coarse
    grid:

    >>> import numpy as np
    >>> from symswim import load_swimmer
    >>> from symswim.chart import Chart
    >>> from symswim.regimes import boundaries
    >>> chart = Chart(load_swimmer("A"))
    >>> bounds = boundaries(chart, n_theta=91, n_phi=46)
    >>> obs = synthetic_stepout(chart, 6, 0.0, np.random.default_rng(0), bounds=bounds)
    >>> obs.Ma.size, round(float(obs.Ma.max()), 4)
    (6, 0.0333)
    """
    cg = np.linspace(-0.999, 0.999, 400)
    so = stepout_curve(swimmer_or_chart, cg, bounds=bounds)
    ok = np.isfinite(so.Ma)
    c = np.linspace(cg[ok].min(), cg[ok].max(), n + 2)[1:-1]
    so = stepout_curve(swimmer_or_chart, c, bounds=bounds)
    m = np.isfinite(so.Ma)
    return Observations(cos_psi=c[m], Ma=so.Ma[m] * (1 + noise * rng.normal(size=m.sum())))


def read_observations(stepout, speeds=None) -> Observations:
    """Read the CSV files: ``stepout`` with columns ``cos_psi,Ma``; ``speeds`` (optional) with
    ``cos_psi,Ma,v_ax``. Lines starting with ``#`` are comments.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "stepout.csv")
    >>> with open(path, "w") as f:
    ...     print("# swimmer A", "cos_psi,Ma", "-0.1,0.0322", "0.0,0.0333", "0.1,0.0322",
    ...           sep=chr(10), file=f)
    >>> obs = read_observations(path)
    >>> obs.cos_psi.tolist(), obs.has_speeds
    ([-0.1, 0.0, 0.1], False)
    """
    c, Ma = _read_csv(stepout, ("cos_psi", "Ma"), "step-out")
    obs = dict(cos_psi=c, Ma=Ma)
    if speeds is not None:
        sc, sM, sv = _read_csv(speeds, ("cos_psi", "Ma", "v_ax"), "speeds")
        obs.update(speed_cos_psi=sc, speed_Ma=sM, speed_v_ax=sv)
    return Observations(**obs)


def _validate(obs: Observations):
    if not isinstance(obs, Observations):
        raise InputError(f"expected Observations (see read_observations), got "
                         f"{type(obs).__name__}")
    arrays = {"cos psi": obs.cos_psi, "Ma": obs.Ma}
    if obs.has_speeds:
        arrays.update({"speed cos psi": obs.speed_cos_psi, "speed Ma": obs.speed_Ma,
                       "v_ax": obs.speed_v_ax})
    for name, a in arrays.items():
        if not np.all(np.isfinite(a)):
            raise InputError(f"the {name} values contain NaN or infinite entries")
    if obs.cos_psi.size != obs.Ma.size:
        raise InputError("step-out cos psi and Ma have different lengths")
    if obs.has_speeds and not (obs.speed_cos_psi.size == obs.speed_Ma.size
                               == obs.speed_v_ax.size):
        raise InputError("speed cos psi, Ma and v_ax have different lengths")
    if np.any(np.abs(obs.cos_psi) >= 1) or (obs.has_speeds and np.any(
            np.abs(obs.speed_cos_psi) >= 1)):
        raise InputError("cos psi must lie strictly between -1 and 1")
    if np.any(obs.Ma <= 0) or (obs.has_speeds and np.any(obs.speed_Ma <= 0)):
        raise InputError("step-out Mason numbers must be positive (Ma > 0)")
    n_distinct = np.unique(np.round(obs.cos_psi, 12)).size
    if obs.Ma.size < 5 or n_distinct < 5:
        raise InputError(f"too few step-out points: {obs.Ma.size} ({n_distinct} distinct cos psi)"
                         "; at least 5 distinct cos psi are needed for the 4 parameters of P")
    if obs.has_speeds and obs.speed_v_ax.size < 4:
        raise InputError(f"too few speed points: {obs.speed_v_ax.size}; at least 4 are needed "
                         "for the 3 entries of the chirality block")
    if obs.has_speeds and np.any(obs.speed_Ma > 1.2 * np.max(obs.Ma)):
        raise InputError("speed measurements at Mason numbers far above every step-out value "
                         "are inconsistent (a stable equilibrium cannot exist there)")


# =========================================================================================
# the inverse problem
# =========================================================================================
@dataclasses.dataclass(frozen=True)
class Estimate:
    """A scalar estimate with its uncertainty.

    ``std`` is the linearised (Gauss–Newton or bootstrap) standard deviation; ``lower``,
    ``upper`` the profile-likelihood confidence interval (all points with
    ``chi2 <= chi2_min + delta``, ``delta = 3.84`` for 95% on one quantity; ``inf`` if the
    set reaches the bound on the parameters, NaN if not computed). Along sloppy directions the
    chi-square valley is curved and only the profile interval is trustworthy.

    Examples
    --------
    >>> e = Estimate(value=0.0333, std=0.0002, lower=0.0329, upper=0.0337)
    >>> e.covers(0.0335), e.as_dict()["interval"]
    (True, [0.0329, 0.0337])
    """

    value: float
    std: float
    lower: float = math.nan
    upper: float = math.nan

    def as_dict(self) -> dict:
        return {"value": self.value, "std": self.std, "interval": [self.lower, self.upper]}

    def covers(self, x: float) -> bool:
        """Whether ``x`` lies in the profile interval."""
        return bool(self.lower <= x <= self.upper)


@dataclasses.dataclass(frozen=True, eq=False)
class Identifiability:
    """What the data determine.

    Attributes
    ----------
    determined, undetermined : tuple of str
        Reported quantities whose relative uncertainty is below / above ``threshold``.
    threshold : float
        Relative standard uncertainty separating the two.
    fisher_eigenvalues : ndarray
        Eigenvalues of the Fisher information ``J^T W J`` in relative coordinates (each
        parameter divided by the data's Mason scale, or by the speed scale), ascending.
    weak_directions : tuple of dict
        For each eigenvector with relative standard deviation above ``threshold``:
        ``{"std": ..., "combination": {parameter: coefficient}}``.
    structural : tuple of str
        What no step-out or speed data can determine (independent of the data).
    notes : tuple of str
        Data-dependent remarks (near-degenerate sets, bistable speed points, ...).

    Examples
    --------
    Part of an :class:`IdentifyResult`; built here by hand:

    >>> import numpy as np
    >>> i = Identifiability(determined=("sigma1",), undetermined=("sigma2",), threshold=0.25,
    ...                     fisher_eigenvalues=np.array([1e-3, 1e4]), weak_directions=(),
    ...                     structural=(), notes=())
    >>> i.as_dict()["determined"]
    ['sigma1']
    """

    determined: tuple
    undetermined: tuple
    threshold: float
    fisher_eigenvalues: np.ndarray
    weak_directions: tuple
    structural: tuple
    notes: tuple

    def as_dict(self) -> dict:
        return {"determined": list(self.determined), "undetermined": list(self.undetermined),
                "threshold": self.threshold,
                "fisher_eigenvalues": self.fisher_eigenvalues.tolist(),
                "weak_directions": list(self.weak_directions),
                "structural": list(self.structural), "notes": list(self.notes)}


@dataclasses.dataclass(frozen=True, eq=False)
class IdentifyResult:
    """Result of :func:`identify`.

    Attributes
    ----------
    success : bool
    message : str
    stats : dict
        ``chi2``, ``dof``, ``chi2_per_dof``, ``starts``, ``outer_iterations``,
        ``ipopt_iterations``, ``time_s``, ``method`` (uncertainty method).
    params : ndarray (4,)
        Canonical ``(lambda1, lambda2, b1, b2)`` (see the module docstring).
    params_cov : ndarray (4, 4)
    chirality_block : ndarray (2, 2) or None
        ``H`` in the basis ``(n1, n2)`` of ``range(P)`` used by :func:`canonical_swimmer`.
    estimates : dict
        Name -> :class:`Estimate`: ``sigma1, sigma2, c01_abs, c02_abs, c11_abs, c12_abs, rho,
        lambda1, lambda2, b_norm`` and, with speeds, ``h11, h12, h22`` (chirality block in
        the ``(eta1, eta2)`` basis of :mod:`symswim.invariants`; ``h12`` changes sign with
        the SVD convention).
    identifiability : Identifiability
    swimmer : Swimmer
        A swimmer with the estimated ``P`` (canonical frame) and chirality block.
    predicted_Ma : ndarray
        Step-out Mason numbers predicted at the observed ``cos psi``.
    predicted_v_ax : ndarray
    kinds : ndarray of str
        Bifurcation (fold/hopf) at each step-out point of the fit.
    observations : Observations
    noise : float
        Relative standard deviation of the step-out Mason numbers assumed.
    speed_noise : float
        Absolute standard deviation of ``v_ax`` assumed.

    Examples
    --------
    Returned by :func:`identify` (see there); its JSON:

    >>> from symswim import load_swimmer
    >>> so = stepout_curve(load_swimmer("A"), [-0.1, -0.05, 0.0, 0.05, 0.1], n_theta=91,
    ...                    n_phi=46)
    >>> r = identify(Observations(cos_psi=so.cos_psi, Ma=so.Ma), n_starts=1, n_screen=4,
    ...              profile=False)
    >>> d = r.as_dict()
    >>> round(d["sigma1"], 4), d["success"], "identifiability" in d
    (0.0333, True, True)
    """

    success: bool
    message: str
    stats: dict
    params: np.ndarray
    params_cov: np.ndarray
    chirality_block: np.ndarray | None
    estimates: dict
    identifiability: Identifiability
    swimmer: Swimmer
    predicted_Ma: np.ndarray
    predicted_v_ax: np.ndarray
    kinds: np.ndarray
    observations: Observations
    noise: float
    speed_noise: float

    def as_dict(self) -> dict:
        """Plain dictionary (the JSON of ``symswim identify --json``)."""
        d = {k: v.value for k, v in self.estimates.items()}
        d["uncertainty"] = {k: {"std": v.std, "interval": [v.lower, v.upper]}
                            for k, v in self.estimates.items()}
        d.update(success=self.success, message=self.message, stats=dict(self.stats),
                 canonical_parameters=self.params.tolist(),
                 canonical_covariance=self.params_cov.tolist(),
                 canonical_M22_block=_canonical_M22(self.params)[1:, :].tolist(),
                 chirality_block=(None if self.chirality_block is None
                                  else self.chirality_block.tolist()),
                 identifiability=self.identifiability.as_dict(),
                 noise=self.noise, speed_noise=self.speed_noise,
                 predicted_Ma=self.predicted_Ma.tolist(),
                 predicted_v_ax=self.predicted_v_ax.tolist(), kinds=self.kinds.tolist())
        return d


class _Model:
    """Symbolic observation model in scaled units (``Ma / s``, ``v_ax / vs``)."""

    def __init__(self):
        q = ca.SX.sym("q", 4)
        h = ca.SX.sym("h", 3)
        B = ca.SX.sym("B", 3)
        c = ca.SX.sym("c")
        Mo = ca.SX.sym("Mo")
        P = _P_of(q)
        PB = P @ B
        Ma = ca.norm_2(PB)
        e3 = PB / Ma
        cp = ca.dot(B, PB) / Ma
        A = P @ hat(B) - hat(PB)
        a2, a1, a0 = charpoly_coefficients(A)
        n1, n2 = _plane_basis(P)
        x1, x2 = ca.dot(e3, n1), ca.dot(e3, n2)
        v = Ma * (h[0] * x1**2 + 2 * h[1] * x1 * x2 + h[2] * x2**2)
        nb = ca.dot(B, B) - 1
        cons = {"fold": ca.vertcat(nb, cp - c, a0), "hopf": ca.vertcat(nb, cp - c, a2 * a1 - a0),
                "speed": ca.vertcat(nb, cp - c, Ma - Mo)}
        theta = ca.vertcat(q, h)
        self.fns = {}
        for kind, F in cons.items():
            y = v if kind == "speed" else Ma
            FB = ca.jacobian(F, B)
            Ft = ca.jacobian(F, theta)
            yB = ca.jacobian(y, B)
            yt = ca.jacobian(y, theta)
            self.fns[kind] = ca.Function(kind, [q, h, B, c, Mo], [y, F, FB, Ft, yB, yt])
        self.stab = ca.Function("stab", [q, B], [a2, a1, a0, Ma, cp])


_MODEL: list = []


def _model() -> _Model:
    if not _MODEL:
        _MODEL.append(_Model())
    return _MODEL[0]


def _sensitivities(kinds, q, h, Bs, cs, Mos):
    """Predictions ``y`` and ``dy/dtheta`` (theta = (q, h)) by the implicit function theorem."""
    model = _model()
    ys, J = [], []
    for kind, B, c, Mo in zip(kinds, Bs, cs, Mos):
        y, F, FB, Ft, yB, yt = (np.asarray(a, dtype=float) for a in
                                model.fns[kind](q, h, B, c, Mo))
        try:
            dB = -np.linalg.solve(FB, Ft)
        except np.linalg.LinAlgError:
            dB = -np.linalg.lstsq(FB, Ft, rcond=None)[0]
        ys.append(y.item())
        J.append((yt + yB @ dB).reshape(-1))
    return np.array(ys), np.array(J).reshape(len(ys), 7)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _StepoutRows:
    """Step-out rows of one NLP (scaled units): the bifurcation ``kinds``, the body-frame
    fields ``B`` (start values), ``cos psi`` values ``c``, ``y = Ma_so / s`` and ``sd``."""

    kinds: list
    B: np.ndarray
    c: np.ndarray
    y: np.ndarray
    sd: np.ndarray


@dataclasses.dataclass(frozen=True, kw_only=True)
class _SpeedRows:
    """Speed rows of one NLP (scaled units): start fields ``B``, ``c``, ``Ma``, ``v``, ``sd``."""

    B: np.ndarray
    c: np.ndarray
    Ma: np.ndarray
    v: np.ndarray
    sd: np.ndarray

    @classmethod
    def empty(cls) -> _SpeedRows:
        return cls(B=np.zeros((0, 3)), c=np.zeros(0), Ma=np.zeros(0), v=np.zeros(0),
                   sd=np.zeros(0))


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class _NLPSolution:
    """One Ipopt solve: parameters ``q``, ``h``, the fields of the step-out and speed rows,
    the objective (the chi-square; in a profile solve, the chi-square at the extreme), whether
    it counts as solved (``ok``) and the Ipopt iterations."""

    q: np.ndarray
    h: np.ndarray
    Bso: np.ndarray
    Bsp: np.ndarray
    cost: float
    ok: bool
    iters: int


def _solve_nlp(q0, h0, so: _StepoutRows, sp: _SpeedRows, fit_h, profile=None) -> _NLPSolution:
    """One Ipopt solve on the step-out rows ``so`` and the speed rows ``sp``; with ``profile
    = (expression, sign, fmax)`` the extreme of the expression subject to ``chi2 <= fmax``."""
    model = _model()
    kinds, Bso0, cso, yso, sdso = so.kinds, so.B, so.c, so.y, so.sd
    Bsp0, csp, Msp, vsp, sdsp = sp.B, sp.c, sp.Ma, sp.v, sp.sd
    nso, nsp = len(kinds), len(csp)
    q = ca.SX.sym("q", 4)
    h = ca.SX.sym("h", 3) if fit_h else ca.DM(h0)
    Bs = ca.SX.sym("B", 3 * (nso + nsp))
    f = 0
    g = []
    for i, kind in enumerate(kinds):
        y, F, *_ = model.fns[kind](q, ca.DM(h0) if not fit_h else h, Bs[3 * i:3 * i + 3],
                                   cso[i], 0.0)
        f += ((y - yso[i]) / sdso[i]) ** 2
        g.append(F)
    for j in range(nsp):
        k = nso + j
        y, F, *_ = model.fns["speed"](q, h, Bs[3 * k:3 * k + 3], csp[j], Msp[j])
        f += ((y - vsp[j]) / sdsp[j]) ** 2
        g.append(F)
    xs = [q, Bs] + ([h] if fit_h else [])
    x = ca.vertcat(*xs)
    gall = ca.vertcat(*g)
    ng = gall.numel()
    lbg, ubg = np.zeros(ng), np.zeros(ng)
    obj = f
    if profile is not None:  # extreme of a quantity subject to chi2 <= fmax
        expr_fn, sign, fmax = profile
        expr = expr_fn(q, h)
        obj = -sign * expr
        gall = ca.vertcat(gall, f)
        lbg, ubg = np.append(lbg, -np.inf), np.append(ubg, fmax)
    nlp = {"x": x, "f": obj, "g": gall}
    solver = ca.nlpsol("identify", "ipopt", nlp, _IPOPT)
    x0 = np.concatenate([q0, np.concatenate([np.asarray(Bso0).reshape(-1),
                                             np.asarray(Bsp0).reshape(-1)])]
                        + ([h0] if fit_h else []))
    lbx = np.full(x0.size, -np.inf)
    lbx[:2] = _QMIN
    lbx[4:4 + Bs.numel()] = -1.5
    ubx = np.full(x0.size, np.inf)
    ubx[4:4 + Bs.numel()] = 1.5
    lbx[:4] = np.maximum(lbx[:4], -_QBOUND)
    ubx[:4] = _QBOUND
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    st = solver.stats()
    xv = np.asarray(sol["x"], dtype=float).reshape(-1)
    qv = xv[:4]
    Bv = xv[4:4 + Bs.numel()].reshape(-1, 3)
    hv = xv[4 + Bs.numel():] if fit_h else np.asarray(h0, dtype=float)
    gmax = float(np.max(np.abs(np.asarray(sol["g"], dtype=float)[:ng]), initial=0.0))
    if profile is not None:
        f_fn = ca.Function("f", [x], [f])
        fval = float(f_fn(sol["x"]))
        ok = gmax < 1e-8 and fval <= profile[2] * (1 + 1e-6) + 1e-9
        qp, hp, Bso, Bsp = qv_h_B(xv, Bs.numel(), fit_h, h0, nso)
        return _NLPSolution(q=qp, h=hp, Bso=Bso, Bsp=Bsp, cost=fval, ok=ok,
                            iters=int(st["iter_count"]))
    ok = bool(st["success"]) or (gmax < 1e-8 and st["return_status"] in (
        "Solved_To_Acceptable_Level", "Maximum_Iterations_Exceeded"))
    return _NLPSolution(q=qv, h=hv, Bso=Bv[:nso], Bsp=Bv[nso:], cost=float(sol["f"]), ok=ok,
                        iters=int(st["iter_count"]))


_QBOUND = 50.0  # bound on the scaled canonical parameters (|q| <= 50 max Ma)
_QMIN = 1e-4  # lambda_i >= 1e-4 max Ma (lambda -> 0 is a degenerate, rank-deficient M22)


def qv_h_B(xv, nB, fit_h, h0, nso):
    """Split an NLP solution vector into ``(q, h, B_so, B_sp)``."""
    qv = xv[:4]
    Bv = xv[4:4 + nB].reshape(-1, 3)
    hv = xv[4 + nB:] if fit_h else np.asarray(h0, dtype=float)
    return qv, hv, Bv[:nso], Bv[nso:]


def _is_stepout(chart, c, Ma, *, n_grid=32, rel=1e-6):
    """Cheap check that ``Ma[i]`` is the step-out value at ``c[i]``: a stable equilibrium just
    below it and none on a grid of ``n_grid`` Mason numbers between it and ``sigma1``."""
    s1 = chart.invariants.sigma1
    if not np.all(np.isfinite(Ma)) or np.any(Ma <= 0) or np.any(Ma > s1 * (1 + 1e-9)):
        return False
    below = solve_batch(chart, Ma * (1 - rel), c, velocity=False).stable_count > 0
    frac = np.linspace(0, 1, n_grid + 1)[1:]
    grid = Ma[:, None] * (1 + rel) + (s1 - Ma[:, None] * (1 + rel)) * frac[None, :]
    above = solve_batch(chart, np.minimum(grid, s1), c[:, None] + 0 * grid,
                        velocity=False).stable_count > 0
    return bool(np.all(below) and not np.any(above))


def _screen_cost(q, c, y, sd):
    """Coarse (grid) step-out prediction for screening multi-start candidates."""
    try:
        chart = Chart(canonical_swimmer(q))
        s1 = chart.invariants.sigma1
        grid = s1 * np.linspace(0.02, 0.999, 40)
        b = solve_batch(chart, grid[None, :], c[:, None], velocity=False)
    except Exception:  # noqa: BLE001 - a bad candidate is simply discarded
        return np.inf
    st = b.stable_count > 0
    idx = np.where(st.any(axis=1), 39 - np.argmax(st[:, ::-1], axis=1), -1)
    pred = np.where(idx >= 0, grid[np.clip(idx, 0, 39)], 0.0)
    return float(np.sum(((pred - y) / sd) ** 2))


def _assign_speeds(chart, q, h, c, Ma, v, vs):
    """For each speed point: the stable equilibrium whose predicted ``v_ax`` is nearest.
    Returns ``B`` (n, 3) (NaN where no stable equilibrium) and the count of stable ones."""
    n = c.size
    Bs = np.full((n, 3), np.nan)
    counts = np.zeros(n, dtype=int)
    P = _P_of(q)
    n1, n2 = _plane_basis(P)
    for j in range(n):
        res = solve(chart, float(Ma[j]), float(c[j]))
        st = res.stable
        counts[j] = len(st)
        if not st:
            continue
        best = None
        for e in st:
            x1, x2 = e.e3 @ n1, e.e3 @ n2
            pred = Ma[j] * (h[0] * x1**2 + 2 * h[1] * x1 * x2 + h[2] * x2**2)
            d = abs(pred - v[j])
            if best is None or d < best[0]:
                best = (d, e.B)
        Bs[j] = best[1]
    return Bs, counts


def _linear_h(q, Bs, Ma, v):
    """Least-squares chirality block given the equilibria (scaled units)."""
    P = _P_of(q)
    n1, n2 = _plane_basis(P)
    ok = np.all(np.isfinite(Bs), axis=1)
    if ok.sum() < 3:
        return np.zeros(3)
    e3 = (Bs[ok] @ P.T)
    e3 /= np.linalg.norm(e3, axis=1, keepdims=True)
    x1, x2 = e3 @ n1, e3 @ n2
    X = Ma[ok, None] * np.column_stack([x1**2, 2 * x1 * x2, x2**2])
    return np.linalg.lstsq(X, v[ok], rcond=None)[0]


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Data:
    """Scaled observations of a fit: step-out points ``c`` (cos psi), ``y = Ma_so / s`` with
    standard deviations ``sd``; speeds at ``csp``, ``Msp = Ma / s``, ``vsp = v_ax / vs`` with
    ``sdsp`` (empty arrays without speeds); ``vs`` the speed scale."""

    c: np.ndarray
    y: np.ndarray
    sd: np.ndarray
    csp: np.ndarray
    Msp: np.ndarray
    vsp: np.ndarray
    sdsp: np.ndarray
    vs: float

    @property
    def has_speeds(self) -> bool:
        return self.csp.size > 0


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class _LocalFit:
    """One local fit from one start (scaled canonical parameters ``q``, chirality block ``h``):
    the branch points ``Bso`` and step-out ``kinds`` of the step-out data it used (``use``),
    the speed branch points ``Bsp``, its chi-square ``cost``, outer and Ipopt iterations and
    whether the branch assignment settled (``converged``)."""

    q: np.ndarray
    h: np.ndarray
    Bso: np.ndarray
    Bsp: np.ndarray
    kinds: np.ndarray
    cost: float
    outer: int
    iters: int
    converged: bool
    use: np.ndarray


def _fit_from(q0, data, **kw):
    """Ipopt with the outer branch-assignment loop, from canonical parameters ``q0``
    (``None`` if the start or an iterate is not a valid swimmer)."""
    try:
        return _fit_from_unsafe(q0, data, **kw)
    except (InputError, np.linalg.LinAlgError, RuntimeError):
        # RuntimeError: the equilibrium solver's internal check on a degenerate candidate
        return None


def _fit_from_unsafe(q0, data, *, max_outer=8, n_theta=241, n_phi=121, h0=None):
    c, y, sd, csp, Msp, vsp, sdsp, vs = (data.c, data.y, data.sd, data.csp, data.Msp,
                                         data.vsp, data.sdsp, data.vs)
    fit_h = csp.size > 0
    h = np.zeros(3) if h0 is None else np.asarray(h0, dtype=float)
    q = np.asarray(q0, dtype=float)
    iters = 0
    for outer in range(1, max_outer + 1):
        chart = Chart(canonical_swimmer(q))
        fw = stepout_curve(chart, c, n_theta=n_theta, n_phi=n_phi)
        use = np.isfinite(fw.Ma)
        if use.sum() < 4:
            return None
        so = _StepoutRows(kinds=list(fw.kind[use]), B=fw.B[use], c=c[use], y=y[use],
                          sd=sd[use])
        if fit_h:
            Bsp, _ = _assign_speeds(chart, q, h, csp, Msp, vsp, vs)
            if outer == 1 and h0 is None:
                h = _linear_h(q, Bsp, Msp, vsp)
                Bsp, _ = _assign_speeds(chart, q, h, csp, Msp, vsp, vs)
            okp = np.all(np.isfinite(Bsp), axis=1)
            sp = _SpeedRows(B=Bsp[okp], c=csp[okp], Ma=Msp[okp], v=vsp[okp], sd=sdsp[okp])
        else:
            okp = np.zeros(0, dtype=bool)
            sp = _SpeedRows.empty()
        sol = _solve_nlp(q, h, so, sp, fit_h)
        qn, hn, Bso, Bsp_fit, cost, ok, it = (sol.q, sol.h, sol.Bso, sol.Bsp, sol.cost, sol.ok,
                                              sol.iters)
        iters += it
        qn = _canonicalise(qn) if np.allclose(qn, _canonicalise(qn)) else qn
        # the assigned branches must still give the step-out at the new point
        chart_n = Chart(canonical_swimmer(qn))
        Ms = np.asarray([float(_model().stab(qn, b)[3]) for b in Bso])
        agree = bool(use.all()) and _is_stepout(chart_n, c, Ms)
        sp_agree = True
        if fit_h:
            Bchk, _ = _assign_speeds(chart_n, qn, hn, csp, Msp, vsp, vs)
            sp_agree = bool(okp.all()) and np.all(np.isfinite(Bchk)) and np.allclose(
                np.abs(Bchk @ np.ones(3)), np.abs(Bsp_fit @ np.ones(3)), atol=1e-5)
        q, h = qn, hn
        if agree and sp_agree and ok:
            return _LocalFit(q=q, h=h, Bso=Bso, Bsp=Bsp_fit, kinds=np.asarray(so.kinds),
                             cost=cost, outer=outer, iters=iters, converged=True, use=use)
    return _LocalFit(q=q, h=h, Bso=Bso, Bsp=Bsp_fit, kinds=np.asarray(so.kinds), cost=cost,
                     outer=max_outer, iters=iters, converged=bool(agree and ok), use=use)


def _wilson_hilferty_z(chi2, dof):
    """Standard normal deviate of a chi-square value (Wilson–Hilferty approximation)."""
    if dof <= 0:
        return 0.0
    a = 2.0 / (9.0 * dof)
    return ((chi2 / dof) ** (1 / 3) - (1 - a)) / math.sqrt(a)


_STRUCTURAL = (
    "the orientation of the body frame (3 angles): every observable is rotation invariant",
    "m . M22 m (the rotational mobility along m): P = M22 [m]x does not contain it",
    "P modulo rotations has 4 parameters; sigma1, sigma2, c01, c02, c11, c12 are functions of "
    "them (2 relations), so they are reported with correlated uncertainties",
    "the signs of c01, c02, c12 (SVD sign conventions; the mirror image of a swimmer has the "
    "same step-out curve): |c| are reported",
    "the canonical parameters only up to quarter turns about m: reported with lambda1 >= "
    "lambda2, b1 >= 0",
    "M22 and m separately: only P = M22 [m]x (given M22, m follows up to the symmetries of "
    "M22; see symswim.checks.consistent_magnetisations)",
)
_STRUCTURAL_SPEED = (
    "the chirality matrix Ch = M12 M22^-1 beyond its symmetric 2x2 block on range(P) = "
    "span(eta1, eta2) (6 of its 9 entries)",
)


def identify(observations: Observations, *, noise: float = 0.01,
             speed_noise: float | None = None, n_starts: int = 4, n_screen: int = 24,
             seed: int = 0, uncertainty: str = "gauss-newton", n_boot: int = 50,
             threshold: float = 0.25, initial=None, progress=None,
             profile: bool = True, confidence: float = 0.95) -> IdentifyResult:
    """Estimate a swimmer's ``P`` (and chirality block) from step-out (and speed) data.

    Parameters
    ----------
    observations : Observations
        Step-out points ``(cos psi, Ma_so)``; optionally speeds ``(cos psi, Ma, v_ax)`` measured
        at stable equilibria.
    noise : float
        Relative standard deviation of the measured step-out Mason numbers (``0.01`` = 1%);
        the weights are ``1/(noise Ma_i)^2``.
    speed_noise : float, optional
        Absolute standard deviation of the measured ``v_ax`` (default ``noise max|v_ax|``).
    n_starts, n_screen : int
        Multi-start: ``n_screen`` random canonical parameters (scaled by the largest observed
        ``Ma``) are screened with a coarse forward map, and Ipopt is run from the best
        ``n_starts``.
    seed : int
        Seed of the random starts (and of the bootstrap).
    uncertainty : {"gauss-newton", "bootstrap"}
        Gauss–Newton covariance (linearised, with the stated noise), or a parametric bootstrap
        of ``n_boot`` refits of noisy synthetic data from the estimate.
    threshold : float
        Relative standard uncertainty above which a quantity is reported as not determined
        (for profiled quantities: half-width of the interval above ``2 threshold |value|``).
    initial : array_like (4,), optional
        Canonical parameters to start from (added to the starts).
    profile, confidence : bool, float
        Profile-likelihood intervals of ``sigma1, sigma2, |c01|, |c02|, |c11|, |c12|, rho``
        at this confidence (each the range of the quantity over ``chi2 <= chi2_min +
        delta``, ``delta`` the chi-square(1) quantile), by Ipopt (two solves per quantity).

    Returns
    -------
    IdentifyResult
        ``success`` is False (with a message) when Ipopt did not converge, when the best fit
        leaves observations outside its stable range, or when the data are inconsistent with
        every swimmer at the stated noise (chi-square deviate above 5).

    Examples
    --------
    Exact step-out points of swimmer A near ``cos psi = 0`` determine its ``sigma1``:

    >>> from symswim import load_swimmer
    >>> so = stepout_curve(load_swimmer("A"), [-0.1, -0.05, 0.0, 0.05, 0.1], n_theta=91,
    ...                    n_phi=46)
    >>> r = identify(Observations(cos_psi=so.cos_psi, Ma=so.Ma), n_starts=1, n_screen=4,
    ...              profile=False)
    >>> r.success, round(r.estimates["sigma1"].value, 4), "sigma1" in r.identifiability.determined
    (True, 0.0333, True)
    """
    t0 = time.perf_counter()
    obs = observations
    _check_identify(obs, noise=noise, confidence=confidence, uncertainty=uncertainty)
    s = float(np.max(obs.Ma))
    data, speed_noise = _scaled_data(obs, s=s, noise=noise, speed_noise=speed_noise)
    best, fits = _multistart(data, s=s, n_screen=n_screen, n_starts=n_starts, seed=seed,
                             initial=initial, progress=progress)
    delta = _chi2_1_quantile(confidence)
    has_sp = data.has_speeds
    fit = _Fit(best=best, obs=obs, data=data, s=s, vs=data.vs, noise=noise,
               speed_noise=speed_noise, has_sp=has_sp,
               names=tuple(_DERIVED) + (("h11", "h12", "h22") if has_sp else ()))
    return _finish(fit, threshold=threshold, uncertainty=uncertainty, n_boot=n_boot, seed=seed,
                   t0=t0, n_starts=n_starts, profile=profile, profile_delta=delta,
                   alts=_alternatives(best, fits, delta))


def _check_identify(obs, *, noise, confidence, uncertainty):
    """The checks of :func:`identify` that come before the (expensive) multi-start."""
    _validate(obs)
    if not (math.isfinite(noise) and noise > 0):
        raise InputError(f"noise must be a positive relative standard deviation, got {noise}")
    if not 0 < confidence < 1:
        raise InputError("confidence must lie in (0, 1)")
    if uncertainty not in ("gauss-newton", "bootstrap"):
        raise InputError(f"unknown uncertainty method {uncertainty!r}")


def _scaled_data(obs, *, s, noise, speed_noise):
    """The observations scaled by the Mason scale ``s`` and the largest speed, and the speed
    noise (default ``noise max|v_ax|``)."""
    c, y = obs.cos_psi, obs.Ma / s
    has_sp = obs.has_speeds
    vmax = float(np.max(np.abs(obs.speed_v_ax))) if has_sp else 1.0
    vs = vmax if vmax > 0 else 1.0
    if speed_noise is None:
        speed_noise = noise * vmax if has_sp else 0.0
    if has_sp and not (math.isfinite(speed_noise) and speed_noise > 0):
        raise InputError("speed_noise must be positive")
    csp = obs.speed_cos_psi
    data = _Data(c=c, y=y, sd=noise * y, csp=csp, Msp=obs.speed_Ma / s,
                 vsp=obs.speed_v_ax / vs, sdsp=np.full(csp.size, speed_noise / vs), vs=vs)
    return data, speed_noise


def _random_starts(rng, n):
    """``n`` random canonical parameters (scaled): ``lambda1`` log-uniform in ``[0.8, 4]``,
    ``lambda2/lambda1`` in ``[0.02, 1]``, ``b`` normal of size up to ``lambda1``."""
    cands = []
    for _ in range(n):
        l1 = math.exp(rng.uniform(math.log(0.8), math.log(4.0)))
        l2 = l1 * math.exp(rng.uniform(math.log(0.02), 0.0))
        b = rng.normal(size=2) * l1 * rng.uniform(0.05, 1.0)
        cands.append(_canonicalise([l1, l2, b[0], b[1]]))
    return cands


def _multistart(data: _Data, *, s, n_screen, n_starts, seed, initial, progress):
    """The best local fit (converged first, then the smallest chi-square) and every local fit:
    screen random starts with the coarse forward map, run Ipopt from the best; a second,
    larger round only when the first found no acceptable fit."""
    from .progress import scaled

    rng = np.random.default_rng(seed)
    best = None
    fits = []
    dof = data.c.size + data.csp.size - (7 if data.has_speeds else 4)
    rounds = ((n_screen, n_starts), (3 * n_screen, 2 * n_starts))
    for rnd, (n_scr, n_st) in enumerate(rounds):
        if rnd and best is not None and _wilson_hilferty_z(best.cost, dof) <= 5:
            break
        cands = _random_starts(rng, n_scr)
        bar = scaled(progress, n_scr + n_st)  # the first round is the whole bar
        costs = []
        for qc in cands:
            costs.append(_screen_cost(qc, data.c, data.y, data.sd))
            bar.advance()
        order = np.argsort(costs)
        starts = [cands[k] for k in order[:n_st]]
        if initial is not None and rnd == 0:
            starts.insert(0, _canonicalise(np.asarray(initial, dtype=float) / s))
        for q0 in starts:
            fit = _fit_from(q0, data)
            bar.advance()
            if fit is None:
                continue
            fits.append(fit)
            if best is None or (not fit.converged, fit.cost) < (not best.converged,
                                                                best.cost):
                best = fit
    if best is None:
        raise InputError("no starting point of the multi-start reproduces the data: every "
                         "candidate swimmer leaves most observations without a stable "
                         "equilibrium (are the Mason numbers step-out values?)")
    return best, fits


def _alternatives(best: _LocalFit, fits, delta) -> list:
    """Other converged local minima inside the confidence region (``chi2 <= chi2_min +
    delta``) whose derived quantities differ from the best's and from each other's: distinct
    components of the confidence set."""
    alts = []
    d_best = _derived(best.q)
    for fit in fits:
        if fit is best or not fit.converged or fit.cost > best.cost + delta:
            continue
        d = _derived(fit.q)
        if np.all(np.abs(d[:7] - d_best[:7]) <= 1e-3 * np.abs(d_best[:7]) + 1e-9):
            continue
        if any(np.all(np.abs(d[:7] - _derived(a.q)[:7]) <= 1e-3 * np.abs(d[:7]) + 1e-9)
               for a in alts):
            continue
        alts.append(fit)
    return alts


def _derived_full(theta, s, vs, has_sp):
    """Derived quantities (physical units) from scaled ``theta = (q, h)``."""
    q, hs = theta[:4], theta[4:]
    p = q * s
    d = list(_derived(p))
    if has_sp:
        from .invariants import invariants

        H = np.array([[hs[0], hs[1]], [hs[1], hs[2]]]) * vs / s
        sw = canonical_swimmer(p)
        inv = invariants(sw)
        n1, n2 = _plane_basis(sw.P)
        T = np.array([[n1 @ inv.eta[:, 1], n1 @ inv.eta[:, 2]],
                      [n2 @ inv.eta[:, 1], n2 @ inv.eta[:, 2]]])
        He = T.T @ H @ T
        d += [He[0, 0], He[0, 1], He[1, 1]]
    return np.array(d)


@dataclasses.dataclass(frozen=True, eq=False)
class _Fit:
    """What the last steps of :func:`identify` share: the best fit and its data."""

    best: _LocalFit
    obs: Observations
    data: _Data
    s: float  # Mason scale of the data
    vs: float  # speed scale
    noise: float
    speed_noise: float
    has_sp: bool
    names: tuple  # derived quantities reported

    @property
    def theta(self) -> np.ndarray:
        q, h = self.best.q, self.best.h
        return np.concatenate([q, h]) if self.has_sp else q.copy()

    def derived(self, theta) -> np.ndarray:
        return _derived_full(theta, self.s, self.vs, self.has_sp)


@dataclasses.dataclass(frozen=True, eq=False)
class _Covariance:
    """Linearised statistics of the best fit (step 1 of :func:`_finish`)."""

    chi2: float
    dof: int
    pred: np.ndarray  # scaled predictions, step-out then speeds
    nso: int  # step-out points used
    fisher: np.ndarray
    floor: float  # eigenvalue floor of the Fisher information
    cov: np.ndarray  # of the scaled parameters
    D0: np.ndarray  # derived quantities at the best fit
    Jd: np.ndarray  # their Jacobian in the scaled parameters
    std: np.ndarray  # their standard deviations
    method: str


def _finish(fit: _Fit, *, threshold, uncertainty, n_boot, seed, t0, n_starts, profile,
            profile_delta, alts=()) -> IdentifyResult:
    """Uncertainties, identifiability and verdict of the best fit, in named steps."""
    cv = _covariance(fit, uncertainty=uncertainty, n_boot=n_boot, seed=seed)
    intervals, approx = (_profiles(fit, cv, profile_delta, alts) if profile else ({}, []))
    nan2 = (math.nan, math.nan)
    estimates = {n: Estimate(value=float(v), std=float(sdv), lower=intervals.get(n, nan2)[0],
                             upper=intervals.get(n, nan2)[1])
                 for n, v, sdv in zip(fit.names, cv.D0, cv.std)}
    ident = _identifiability(fit, cv, estimates, intervals, approx, alts,
                             threshold=threshold, profile=profile, profile_delta=profile_delta)
    success, message, z = _verdict(fit, cv)
    s, q, h = fit.s, fit.best.q, fit.best.h
    params = q * s
    Hblock = (np.array([[h[0], h[1]], [h[1], h[2]]]) * fit.vs / s) if fit.has_sp else None
    stats = {"chi2": cv.chi2, "dof": cv.dof,
             "chi2_per_dof": cv.chi2 / cv.dof if cv.dof > 0 else math.nan,
             "chi2_z": z, "starts": n_starts, "outer_iterations": fit.best.outer,
             "ipopt_iterations": fit.best.iters, "time_s": time.perf_counter() - t0,
             "method": cv.method, "n_stepout": int(fit.obs.Ma.size),
             "n_speeds": int(fit.obs.speed_v_ax.size),
             "alternatives": [{"chi2": float(a.cost), "params": (a.q * s).tolist(),
                               **{n: float(v * (1 if n == "rho" else s)) for n, v in
                                  zip(_DERIVED[:7], _derived(a.q)[:7])}} for a in alts]}
    return IdentifyResult(success=success, message=message, stats=stats, params=params,
                          params_cov=cv.cov[:4, :4] * s**2, chirality_block=Hblock,
                          estimates=estimates, identifiability=ident,
                          swimmer=canonical_swimmer(params, Hblock),
                          predicted_Ma=cv.pred[:cv.nso] * s,
                          predicted_v_ax=cv.pred[cv.nso:] * fit.vs,
                          kinds=np.asarray(list(fit.best.kinds)), observations=fit.obs,
                          noise=fit.noise, speed_noise=float(fit.speed_noise))


def _covariance(fit: _Fit, *, uncertainty, n_boot, seed) -> _Covariance:
    """Chi-square, Fisher information and the linearised (or bootstrap) covariance."""
    best, data = fit.best, fit.data
    c, y, sd, csp, Msp, vsp, sdsp = (data.c, data.y, data.sd, data.csp, data.Msp, data.vsp,
                                     data.sdsp)
    use = best.use
    c, y, sd = c[use], y[use], sd[use]  # observations the fit could assign (all, on success)
    nso = len(best.kinds)
    n_par = 7 if fit.has_sp else 4
    all_kinds = list(best.kinds) + ["speed"] * len(best.Bsp)
    if fit.has_sp:
        nsp = len(best.Bsp)
        Bs = np.vstack([best.Bso, best.Bsp])
        cs = np.concatenate([c, csp[:nsp]])
        Mos = np.concatenate([np.zeros(nso), Msp[:nsp]])
        yobs, sds = np.concatenate([y, vsp]), np.concatenate([sd, sdsp])
    else:
        Bs, cs, Mos, yobs, sds = best.Bso, c, np.zeros(nso), y, sd
    pred, J = _sensitivities(all_kinds, best.q, best.h, Bs, cs, Mos)
    J = J[:, :n_par]
    r = (pred - yobs) / sds
    Jw = J / sds[:, None]
    fisher = Jw.T @ Jw
    # Inverse by eigen-decomposition: a (numerically) null direction gets a huge variance,
    # not the zero variance a pseudo-inverse would give it.
    fe, fv = np.linalg.eigh(fisher)
    floor = max(float(fe[-1]), 1e-300) * 1e-16
    cov = (fv / np.maximum(fe, floor)) @ fv.T
    theta = fit.theta
    D0 = fit.derived(theta)
    Jd = np.empty((D0.size, n_par))
    for k in range(n_par):
        e = np.zeros(n_par)
        e[k] = 1e-6 * max(1.0, abs(theta[k]))
        Jd[:, k] = (fit.derived(theta + e) - fit.derived(theta - e)) / (2 * e[k])
    cov_d = Jd @ cov @ Jd.T
    method = "gauss-newton"
    if uncertainty == "bootstrap" and np.all(use):
        samples = _bootstrap(best, fit.obs, data, fit.s, fit.vs, fit.noise, fit.speed_noise,
                             n_boot, seed)
        if len(samples) >= 5:
            method = "bootstrap"
            S = np.array([fit.derived(t) for t in samples])
            cov_d = np.cov(S.T)
            cov = np.cov(np.array(samples).T)
    std = np.sqrt(np.maximum(np.diag(cov_d), 0.0))
    return _Covariance(chi2=float(r @ r), dof=r.size - n_par, pred=pred, nso=nso,
                       fisher=fisher, floor=floor, cov=cov, D0=D0, Jd=Jd, std=std,
                       method=method)


def _profiles(fit: _Fit, cv: _Covariance, delta, alts):
    """Profile-likelihood intervals (union over the components of the confidence set), with
    the linearised bound where Ipopt failed; and the names whose profiles are approximate."""
    intervals, approx = _profile_intervals(fit.best, fit.data, cv.chi2, delta)
    for alt in alts:
        iv, ap = _profile_intervals(alt, fit.data, cv.chi2, delta)
        approx = sorted(set(approx) | set(ap))
        intervals = {n: (_nanmin(lo, iv[n][0]), _nanmax(hi, iv[n][1]))
                     for n, (lo, hi) in intervals.items()}
    s = fit.s
    intervals = {n: (lo if n == "rho" else lo * s, hi if n == "rho" else hi * s)
                 for n, (lo, hi) in intervals.items()}
    k = math.sqrt(delta)
    for i, n in enumerate(fit.names):
        if n in intervals:
            lo, hi = intervals[n]
            if math.isnan(lo):
                lo = max(0.0, cv.D0[i] - k * cv.std[i])
            if math.isnan(hi):
                hi = cv.D0[i] + k * cv.std[i]
            intervals[n] = (min(lo, cv.D0[i]), max(hi, cv.D0[i]))
    return intervals, approx


def _weak_directions(fit: _Fit, cv: _Covariance, threshold) -> list:
    evals, evecs = np.linalg.eigh(cv.fisher)
    pnames = ["lambda1/s", "lambda2/s", "b1/s", "b2/s"] + (["h11", "h12", "h22"]
                                                            if fit.has_sp else [])
    weak = []
    for k in range(evals.size):
        sdk = 1 / math.sqrt(max(evals[k], cv.floor))
        if sdk > threshold:
            comb = {pnames[i]: float(evecs[i, k]) for i in range(evals.size)
                    if abs(evecs[i, k]) > 0.05}
            # what moves along this direction, relative to each derived quantity
            dv = cv.Jd @ evecs[:, k]
            moves = {n: float(dv[i] / max(abs(cv.D0[i]), 1e-300))
                     for i, n in enumerate(fit.names)}
            big = max(abs(x) for x in moves.values())
            moves = {n: x for n, x in moves.items() if abs(x) > 0.1 * big}
            weak.append({"std": sdk, "combination": comb, "relative_change_of": moves})
    return weak


def _identifiability(fit: _Fit, cv: _Covariance, estimates, intervals, approx, alts, *,
                     threshold, profile, profile_delta) -> Identifiability:
    """Which quantities the data determine, the weak directions and the notes."""
    # the other minima of the confidence set, as derived quantities: a linearised interval
    # that does not reach them does not describe the confidence set (a sloppy problem)
    D_alts = [fit.derived(np.concatenate([a.q, a.h]) if fit.has_sp else a.q)
              for a in alts]
    k_lin = math.sqrt(profile_delta)
    det, und, lin_off = [], [], []
    for i, n in enumerate(fit.names):
        e = estimates[n]
        scale = max(abs(e.value), 1e-300)
        if n in ("h11", "h12", "h22"):
            scale = max(scale, float(np.max(np.abs([estimates[k].value for k in
                                                     ("h11", "h12", "h22")]))))
        if math.isfinite(e.lower) or math.isfinite(e.upper) or n in intervals:
            half = 0.5 * (e.upper - e.lower)
            # conservative: a profile that crossed a branch change may be too short
            ok = math.isfinite(half) and half <= 2 * threshold * scale and n not in approx
        else:
            ok = e.std <= threshold * scale
            if ok and any(abs(d[i] - cv.D0[i]) > k_lin * e.std for d in D_alts):
                ok = False
                lin_off.append(n)
        (det if ok else und).append(n)
    notes = []
    pcov = cv.cov[:4, :4] * fit.s**2
    l1, l2 = fit.best.q[:2] * fit.s
    if abs(l1 - l2) < 2 * math.sqrt(max(pcov[0, 0] + pcov[1, 1] - 2 * pcov[0, 1], 0.0)):
        notes.append("lambda1 = lambda2 within the uncertainty: M22 restricted to the plane "
                     "orthogonal to m is isotropic, so the direction of b in that plane "
                     "(the split between b1 and b2) is not determined; |b| and the invariants "
                     "are")
    if not fit.has_sp:
        notes.append("no speed data: the chirality matrix is not estimated")
    if alts:
        notes.append(f"{len(alts) + 1} distinct local minima lie inside the confidence region "
                     "(the confidence set has several components; the intervals are their "
                     "union and 'alternatives' lists the other minima)")
    if lin_off:
        notes.append("the linearised intervals of " + ", ".join(lin_off) + " do not reach the "
                     "other local minima of the confidence region (a sloppy problem): these "
                     "quantities are not determined" + ("" if profile else
                                                         "; profile intervals (the default) "
                                                         "tell more"))
    if approx:
        notes.append("profile bounds of " + ", ".join(approx) + " cross a change of the "
                     "step-out branch and are approximate")
    structural = _STRUCTURAL + (_STRUCTURAL_SPEED if fit.has_sp else ())
    return Identifiability(determined=tuple(det), undetermined=tuple(und),
                           threshold=threshold, fisher_eigenvalues=np.linalg.eigvalsh(cv.fisher),
                           weak_directions=tuple(_weak_directions(fit, cv, threshold)),
                           structural=structural, notes=tuple(notes))


def _verdict(fit: _Fit, cv: _Covariance):
    """``success, message`` and the chi-square z score of the best fit."""
    use = fit.best.use
    z = _wilson_hilferty_z(cv.chi2, cv.dof) if cv.dof > 0 else 0.0
    if not np.all(use):
        return False, (f"the best fit leaves {int((~use).sum())} observations (cos psi = "
                       f"{', '.join(f'{x:.4g}' for x in fit.data.c[~use])}) without a stable "
                       "equilibrium: no swimmer found is consistent with all the data"), max(z, 0)
    if not fit.best.converged and z <= 5:
        return False, ("the fit did not converge to a point consistent with the exact step-out "
                       "map (branch assignment did not settle)"), z
    if z > 5:
        return False, (f"no swimmer found fits the data at the stated noise (best chi2/dof = "
                       f"{cv.chi2 / max(cv.dof, 1):.3g}, dof {cv.dof}): the data look "
                       "inconsistent with any swimmer, or the noise is understated (or the "
                       "multi-start missed the minimum: try more --starts or another --seed)"), z
    return True, "converged", z


def _bootstrap(best, obs, data, s, vs, noise, speed_noise, n_boot, seed):
    """Parametric bootstrap: refits of synthetic data drawn around the fitted predictions."""
    c, csp, Msp, sdsp = data.c, data.csp, data.Msp, data.sdsp
    has_sp = csp.size > 0
    rng = np.random.default_rng(seed + 1)
    nso = len(best.kinds)
    pred, _ = _sensitivities(list(best.kinds) + ["speed"] * len(best.Bsp), best.q,
                             best.h, np.vstack([best.Bso, best.Bsp]),
                             np.concatenate([c, csp]), np.concatenate([np.zeros(nso), Msp]))
    out = []
    for _ in range(n_boot):
        yb = pred[:nso] * (1 + noise * rng.normal(size=nso))
        vb = pred[nso:] + sdsp * rng.normal(size=csp.size)
        datab = dataclasses.replace(data, y=yb, sd=noise * yb, vsp=vb)
        fit = _fit_from(best.q, datab, max_outer=4, h0=best.h if has_sp else None)
        if fit is None or not fit.converged:
            continue
        out.append(np.concatenate([fit.q, fit.h]) if has_sp else fit.q)
    return out


def _chi2_1_quantile(p):
    """Quantile of chi-square with one degree of freedom: the square of the normal quantile
    (bisection on ``erf``)."""
    lo, hi = 0.0, 40.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if math.erf(mid / math.sqrt(2)) < p:
            lo = mid
        else:
            hi = mid
    return (0.5 * (lo + hi)) ** 2


def _profile_exprs():
    def get(i):
        def fn(q, h):
            return _smooth_derived(q)[i]
        return fn

    def rho(q, h):
        s1, s2, a, b, _, _ = _smooth_derived(q)
        return ca.sqrt(a / s1**2 + b / s2**2)

    # name -> (expression, post-processing of the signed interval into the reported one)
    return {"sigma1": (get(0), "id"), "sigma2": (get(1), "id"), "c01_abs": (get(2), "sqrt"),
            "c02_abs": (get(3), "sqrt"), "c11_abs": (get(4), "abs"),
            "c12_abs": (get(5), "abs"), "rho": (rho, "id")}


def _profile_intervals(best, data, chi2_min, delta):
    """Profile-likelihood intervals (see :class:`Estimate`) and the names of the approximate
    ones (an end where Ipopt failed or the step-out branch changed)."""
    use = best.use
    rows = _StepoutRows(kinds=list(best.kinds), B=best.Bso, c=data.c[use], y=data.y[use],
                        sd=data.sd[use])
    fit_h = data.csp.size > 0
    sp = (_SpeedRows(B=best.Bsp, c=data.csp, Ma=data.Msp, v=data.vsp, sd=data.sdsp) if fit_h
          else _SpeedRows.empty())
    fmax = chi2_min + delta
    out, approx = {}, []
    for name, (fn, post) in _profile_exprs().items():
        ends = []
        for sign in (1, -1):
            val, good = _profile_end(best, rows, sp, fit_h, (fn, sign, fmax))
            if not good:
                approx.append(name)
            ends.append(val)
        hi, lo = ends
        if post == "sqrt":
            lo, hi = math.sqrt(max(lo, 0.0)), math.sqrt(max(hi, 0.0))
        elif post == "abs":
            lo, hi = (0.0 if lo <= 0 <= hi else min(abs(lo), abs(hi))), max(abs(lo), abs(hi))
        out[name] = (lo, hi)
    return out, sorted(set(approx))


def _profile_end(best, so: _StepoutRows, sp: _SpeedRows, fit_h, profile):
    """One end ``(value, good)`` of a profile interval, ``profile = (expression, sign,
    fmax)``: up to three solves, re-assigning the step-out branches after each; ``good`` is
    false when Ipopt failed or the branches did not settle (NaN value on failure, ``+-inf``
    when the set reaches the bound on the parameters)."""
    fn, sign, _ = profile
    c = so.c
    q, h = best.q, best.h
    val, good = math.nan, False
    for _ in range(3):
        try:
            sol = _solve_nlp(q, h, so, sp, fit_h, profile=profile)
            ok = sol.ok
            chart = Chart(canonical_swimmer(sol.q)) if ok else None
        except (InputError, np.linalg.LinAlgError, RuntimeError):
            ok = False
        if not ok:
            break
        qn, hn = sol.q, sol.h
        val = float(fn(qn, hn))
        if np.max(np.abs(qn)) > 0.99 * _QBOUND:
            return sign * math.inf, True
        Ms = np.array([float(_model().stab(qn, b)[3]) for b in sol.Bso])
        try:
            if _is_stepout(chart, c, Ms):
                return val, True
            fw = stepout_curve(chart, c, n_theta=241, n_phi=121)
        except RuntimeError:  # the solver's internal check on a degenerate iterate
            break
        if not np.all(np.isfinite(fw.Ma)):
            break
        q, h = qn, hn
        so = dataclasses.replace(so, kinds=list(fw.kind), B=fw.B)
    return val, good


def _nanmin(a, b):
    return b if math.isnan(a) else (a if math.isnan(b) else min(a, b))


def _nanmax(a, b):
    return b if math.isnan(a) else (a if math.isnan(b) else max(a, b))

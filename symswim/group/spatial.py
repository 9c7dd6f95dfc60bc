"""Independent 3-D targets with one field: reachability and the analytic time allocation
(issue 28 item 1; derivation in ``docs/group.md``, "Navigation in 3-D").

Model (transients ignored)
--------------------------
On a constant driving ``(Ma_k, psi_k)`` about a fixed axis ``n_k`` every swimmer ``i`` that
sits on a stable relative equilibrium moves along the axis at its own speed ``v_i(k)``
(group units, sign included). A sequence of phases ``(n_k, Ma_k, psi_k, T_k)`` moves swimmer
``i`` by ``sum_k v_i(k) a_k`` with the *phase vector* ``a_k = T_k n_k`` (any 3-vector: its
length is the phase's duration, its direction the axis). With ``V`` the ``n x K`` matrix of
speeds and ``A`` the ``K x 3`` matrix of phase vectors the displacements ``D`` (``n x 3``) are

    D = V A.

Reachability: independent targets (any ``D``) are reachable iff the speed vectors
``v(k) = (v_1(k), ..., v_n(k))`` of the available drivings span ``R^n`` (``rank V = n``);
otherwise exactly the ``D`` whose three columns lie in the range of ``V``. For two swimmers two
drivings with different speed ratios ``v_1/v_2`` suffice, and the phase vectors follow in
closed form (Cramer's rule):

    a_a = (v_2(b) d_1 - v_1(b) d_2) / det,   a_b = (v_1(a) d_2 - v_2(a) d_1) / det,
    det = v_1(a) v_2(b) - v_1(b) v_2(a).

Identical swimmers (equal speeds on every driving) can only be moved together.

Minimum time: ``T = sum_k |a_k|`` over all stable drivings is a convex problem (a sum of norms
under linear equalities). Its dual is small,

    max_L  tr(L^T D)   subject to   |L^T v(k)| <= 1 for every driving k     (L: n x 3),

and strong duality holds; the optimal phases sit on the drivings whose constraint is active,
with ``a_k = t_k L^T v(k)``, ``t_k >= 0`` from a non-negative least-squares fit of ``D = V
A``. The dual is solved with Ipopt (``3 n`` variables); for two swimmers the brute force over
every pair of drivings (closed form above) is the independent check (tests).

Only drivings at which every swimmer has exactly one stable equilibrium, with a stability
margin, are used: the branch a swimmer lands on after a change of driving is then not in
doubt.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from scipy.optimize import nnls

from ..equilibria import solve_batch
from ..errors import InputError
from .members import Group

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["StableDrivings", "stable_drivings", "Reachability", "reachability",
           "pair_phase_vectors", "Allocation3D", "allocation_3d", "best_pair",
           "SPATIAL_MARGIN"]

#: Stability margin of the drivings (every eigenvalue's real part at most ``-margin`` in the
#: group's time units).
SPATIAL_MARGIN = 1e-3


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class StableDrivings:
    """Constant drivings at which every swimmer has exactly one stable equilibrium.

    Attributes
    ----------
    Ma, cos_psi : ndarray (K,)
        Reference Mason numbers and cone angles' cosines.
    V : ndarray (n, K)
        Axial speeds (group units ``l_0 / t_c,0``, along the axis when positive).
    labels : list of str

    Examples
    --------
    >>> d = StableDrivings(Ma=np.array([0.02]), cos_psi=np.array([0.0]),
    ...                    V=np.array([[1e-3], [-5e-4]]), labels=["a", "b"])
    >>> len(d), d.as_dict()["n_drivings"]
    (1, 1)
    """

    Ma: np.ndarray
    cos_psi: np.ndarray
    V: np.ndarray
    labels: list

    def __len__(self):
        return int(self.Ma.size)

    def as_dict(self) -> dict:
        return {"n_drivings": len(self), "labels": list(self.labels),
                "Ma": self.Ma.tolist(), "cos_psi": self.cos_psi.tolist(),
                "V": self.V.tolist()}


def stable_drivings(group: Group, *, Ma_bounds=None, cos_psi_bounds=(-0.5, 0.5),
                    n_Ma: int = 41, n_cos_psi: int = 41,
                    margin: float = SPATIAL_MARGIN) -> StableDrivings:
    """The grid points of ``(Ma, cos psi)`` within the bounds at which every swimmer has
    exactly one stable equilibrium with the margin, and the speeds there.

    Parameters
    ----------
    group : Group
    Ma_bounds : (float, float), optional
        Default ``(0.02, 1) x max_i sigma1_i / r_i``.
    cos_psi_bounds : (float, float)
    n_Ma, n_cos_psi : int
        Grid sizes.
    margin : float
        Every eigenvalue's real part at most ``-margin`` (group time units).

    Returns
    -------
    StableDrivings

    Examples
    --------
    >>> from symswim.group import load_group
    >>> d = stable_drivings(load_group("A_pair"), n_Ma=11, n_cos_psi=11)
    >>> len(d), d.V.shape[0]
    (7, 2)
    """
    hi = float(group.sigma1_ref().max())
    lo, hi = (0.02 * hi, hi) if Ma_bounds is None else (float(b) for b in Ma_bounds)
    if not (0 <= lo <= hi and math.isfinite(hi)) or not (
            -1 <= cos_psi_bounds[0] <= cos_psi_bounds[1] <= 1):
        raise InputError("bounds must be increasing, Ma >= 0 and cos psi in [-1, 1]")
    MM, CC = np.meshgrid(np.linspace(max(lo, 1e-9), hi, int(n_Ma)),
                         np.linspace(*cos_psi_bounds, int(n_cos_psi)))
    MM, CC = MM.ravel(), CC.ravel()
    keep = np.ones(MM.size, bool)
    V = np.zeros((len(group), MM.size))
    for i, m in enumerate(group.members):
        b = solve_batch(group.chart(i), Ma=m.ratio * MM, cos_psi=CC, eigenvalues=True)
        with np.errstate(invalid="ignore"):
            ok = b.stable & (np.max(b.eigenvalues.real, axis=-1) / m.ratio <= -margin)
        keep &= (ok.sum(axis=-1) == 1) & (b.stable_count == 1)
        V[i] = np.nansum(np.where(ok, b.v_ax, 0.0), axis=-1) * m.speed_factor
    return StableDrivings(Ma=MM[keep], cos_psi=CC[keep], V=V[:, keep], labels=group.labels)


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Reachability:
    """Whether the displacements ``D`` can be reached with the drivings.

    Attributes
    ----------
    success : bool
        ``D`` lies in the range of ``V`` (column by column).
    message : str
        The reason when not.
    rank : int
        Rank of ``V`` (relative tolerance ``1e-6``).
    independent : bool
        ``rank == n``: every set of targets is reachable.
    residual : float
        ``max |D - V A|`` of the least-squares ``A`` (group units ``l_0``).

    Examples
    --------
    >>> r = reachability(np.array([[1.0, 2.0], [1.0, 2.0]]), np.array([[1.0, 0, 0], [0, 1, 0]]))
    >>> r.success, r.rank, r.message.split(":")[0]
    (False, 1, 'unreachable')
    """

    success: bool
    message: str
    rank: int
    independent: bool
    residual: float

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "rank": self.rank,
                "independent": self.independent, "residual": self.residual}


def reachability(V: ArrayLike, D: ArrayLike, *, tol: float = 0.0) -> Reachability:
    """Reachability of the displacements ``D`` (n x 3) with the speed matrix ``V`` (n x K):
    the rank of ``V`` and the least-squares residual (module docstring); within ``tol``
    (a distance) counts as reached.

    Examples
    --------
    Two drivings with different speed ratios reach any targets:

    >>> reachability([[1.0, 1.0], [1.0, -1.0]], [[3.0, 0, 0], [0, 2.0, 0]]).independent
    True
    """
    V, D = np.atleast_2d(np.asarray(V, float)), np.atleast_2d(np.asarray(D, float))
    n = V.shape[0]
    if V.shape[1] == 0:
        return Reachability(success=False, message="unreachable: no driving keeps every "
                            "swimmer on one stable branch", rank=0, independent=False,
                            residual=float(np.max(np.abs(D))))
    s = np.linalg.svd(V, compute_uv=False)
    rank = int(np.sum(s > 1e-6 * s[0])) if s[0] > 0 else 0
    A = np.linalg.lstsq(V, D, rcond=1e-6)[0]
    res = float(np.max(np.linalg.norm(D - V @ A, axis=1)))
    ok = res <= max(tol, 1e-9 * max(1.0, float(np.max(np.abs(D)))))
    if rank == n:
        msg = f"reachable: the speed vectors of the drivings span R^{n}"
    elif ok:
        msg = f"reachable: rank {rank} < {n}, but these targets lie in the range of the speeds"
    else:
        msg = (f"unreachable: the stable drivings' speed vectors span only {rank} of the "
               f"{n} dimensions (the swimmers' speed ratios do not differ enough: e.g. "
               f"identical swimmers move together), and these targets need the rest (miss "
               f"by {res:.3g} l)")
    return Reachability(success=ok, message=msg, rank=rank, independent=rank == n,
                        residual=res)


def pair_phase_vectors(va: ArrayLike, vb: ArrayLike, D: ArrayLike) -> np.ndarray:
    """The phase vectors ``(a_a, a_b)`` (2 x 3) of two drivings with speed vectors ``va``,
    ``vb`` (2,) that move two swimmers by ``D`` (2 x 3): Cramer's rule (module docstring).

    Examples
    --------
    >>> pair_phase_vectors([1.0, 1.0], [1.0, -1.0], [[2.0, 0, 0], [0, 2.0, 0]]).tolist()
    [[1.0, 1.0, 0.0], [1.0, -1.0, -0.0]]
    """
    va, vb, D = (np.asarray(x, float) for x in (va, vb, D))
    det = va[0] * vb[1] - vb[0] * va[1]
    if det == 0:
        raise InputError("the two drivings have the same speed ratio: no phase vectors")
    return np.array([(vb[1] * D[0] - vb[0] * D[1]) / det,
                     (va[0] * D[1] - va[1] * D[0]) / det])


def best_pair(V: ArrayLike, D: ArrayLike) -> tuple:
    """The brute force for two swimmers: every pair of drivings, its closed-form phase
    vectors and total time ``|a_a| + |a_b|``; returns ``(T, j, k, A)`` of the shortest.

    Examples
    --------
    >>> T, j, k, A = best_pair([[1.0, 1.0, 2.0], [1.0, -1.0, 0.1]], [[2.0, 0, 0], [0, 2.0, 0]])
    >>> round(T, 4), (j, k)
    (2.8284, (0, 1))
    """
    V, D = np.asarray(V, float), np.asarray(D, float)
    j, k = np.triu_indices(V.shape[1], 1)
    det = V[0, j] * V[1, k] - V[0, k] * V[1, j]
    good = np.abs(det) > 1e-12 * np.max(np.abs(V)) ** 2
    j, k, det = j[good], k[good], det[good]
    if j.size == 0:
        raise InputError("no two drivings with different speed ratios")
    aj = (V[1, k, None] * D[0] - V[0, k, None] * D[1]) / det[:, None]
    ak = (V[0, j, None] * D[1] - V[1, j, None] * D[0]) / det[:, None]
    T = np.linalg.norm(aj, axis=1) + np.linalg.norm(ak, axis=1)
    b = int(np.argmin(T))
    return float(T[b]), int(j[b]), int(k[b]), np.array([aj[b], ak[b]])


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Allocation3D:
    """The analytic time allocation in 3-D (transients ignored).

    Attributes
    ----------
    success : bool
    message : str
    T : float
        ``sum_k T_k`` (group units ``t_c,0``).
    Ma, cos_psi, durations : ndarray (K,)
    axes : ndarray (K, 3)
        Unit axes ``n_k`` (the speeds' signs are in ``V``).
    V : ndarray (n, K)
        Speeds of the phases' drivings.
    D : ndarray (n, 3)
        The displacements asked.
    dual_T : float
        The dual's optimum (equal to ``T`` at the optimum: strong duality).
    pair_T : float
        Two swimmers: the best pair of drivings by brute force (NaN otherwise).
    reach : Reachability

    Examples
    --------
    >>> from symswim.group import load_group
    >>> al = allocation_3d(load_group("A_pair"), [[20.0, 0, 0], [0, 20.0, 0]],
    ...                    n_Ma=15, n_cos_psi=15)
    >>> al.success, len(al.durations), bool(abs(al.T - al.dual_T) < 1e-3 * al.T)
    (True, 2, True)
    >>> bool(np.allclose(al.V @ (al.durations[:, None] * al.axes), al.D))
    True
    """

    success: bool
    message: str
    T: float
    Ma: np.ndarray
    cos_psi: np.ndarray
    durations: np.ndarray
    axes: np.ndarray
    V: np.ndarray
    D: np.ndarray
    dual_T: float
    pair_T: float
    reach: Reachability

    @property
    def phase_vectors(self) -> np.ndarray:
        """``a_k = T_k n_k`` (K x 3)."""
        return self.durations[:, None] * self.axes

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "T": self.T,
                "Ma": self.Ma.tolist(), "cos_psi": self.cos_psi.tolist(),
                "durations": self.durations.tolist(), "axes": self.axes.tolist(),
                "V": self.V.tolist(), "dual_T": self.dual_T, "pair_T": self.pair_T,
                "reach": self.reach.as_dict()}


def _dual(V, D):
    """``max tr(L^T D)`` s.t. ``|L^T v(k)|^2 <= 1`` (Ipopt); returns ``(value, L)``."""
    n = V.shape[0]
    L = ca.MX.sym("L", n, 3)
    U = ca.mtimes(L.T, ca.DM(V))                          # 3 x K
    g = ca.sum1(U * U).T
    scale = float(np.max(np.abs(D))) or 1.0
    solver = ca.nlpsol("dual", "ipopt", {"x": ca.vec(L), "f": -ca.sum1(ca.sum2(L * ca.DM(D)))
                                         / scale, "g": g},
                       {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                        "ipopt.tol": 1e-12, "ipopt.max_iter": 500})
    sol = solver(x0=0.0, lbg=-np.inf, ubg=1.0)
    Lv = np.array(sol["x"]).reshape(3, n).T
    return float(np.sum(Lv * D)), Lv, solver.stats()["return_status"]


def _primal(V, D, L, active: float = 1e-4):
    """Durations on the active drivings: ``D = sum_k t_k v(k) u_k^T``, ``u_k = L^T v(k)``,
    ``t_k >= 0`` (non-negative least squares)."""
    U = (L.T @ V).T                                       # K x 3
    nrm = np.linalg.norm(U, axis=1)
    S = np.flatnonzero(nrm >= 1 - active)
    cols = np.array([np.outer(V[:, k], U[k] / nrm[k]).ravel() for k in S]).T
    t, _ = nnls(cols, D.ravel())
    use = t > 1e-9 * max(float(t.max()), 1.0)
    return S[use], t[use], U[S[use]] / nrm[S[use], None]


def allocation_3d(group: Group, targets: ArrayLike, *, start: ArrayLike | None = None,
                  drivings: StableDrivings | None = None, **grid) -> Allocation3D:
    """The minimum-time phases that move every swimmer from ``start`` to its target with the
    stable drivings (module docstring), transients ignored.

    Parameters
    ----------
    group : Group
    targets : array_like (n, 3)
        One 3-D target per swimmer (group units ``l_0``).
    start : array_like (n, 3), optional
        Start positions (default the origin for all).
    drivings : StableDrivings, optional
        Default :func:`stable_drivings` with the keywords ``grid``.

    Returns
    -------
    Allocation3D
        ``success`` False with the reason when the targets are unreachable.
    """
    n = len(group)
    X = np.asarray(targets, float)
    x0 = np.zeros((n, 3)) if start is None else np.asarray(start, float)
    if X.shape != (n, 3) or x0.shape != (n, 3) or not (np.all(np.isfinite(X))
                                                       and np.all(np.isfinite(x0))):
        raise InputError(f"targets and start must be {n} finite 3-vectors (one per swimmer)")
    dr = stable_drivings(group, **grid) if drivings is None else drivings
    D = X - x0
    reach = reachability(dr.V, D)
    if not reach.success:
        e = np.zeros(0)
        return Allocation3D(success=False, message=reach.message, T=math.inf, Ma=e, cos_psi=e,
                            durations=e, axes=np.zeros((0, 3)), V=np.zeros((n, 0)), D=D,
                            dual_T=math.nan, pair_T=math.nan, reach=reach)
    dual_T, L, status = _dual(dr.V, D)
    S, t, U = _primal(dr.V, D, L)
    A = t[:, None] * U
    pair_T = best_pair(dr.V, D)[0] if n == 2 else math.nan
    T = float(np.sum(np.linalg.norm(A, axis=1)))
    err = float(np.max(np.linalg.norm(dr.V[:, S] @ A - D, axis=1)))
    ok = err <= 1e-6 * max(1.0, float(np.max(np.abs(D))))
    msg = (f"{len(S)} phases, T = {T:.6g} (dual {dual_T:.6g}, Ipopt {status}); "
           f"{reach.message}" + ("" if ok else f"; the phases miss by {err:.3g}"))
    return Allocation3D(success=ok, message=msg, T=T, Ma=dr.Ma[S], cos_psi=dr.cos_psi[S],
                        durations=np.linalg.norm(A, axis=1), axes=U, V=dr.V[:, S], D=D,
                        dual_T=dual_T, pair_T=pair_T, reach=reach)

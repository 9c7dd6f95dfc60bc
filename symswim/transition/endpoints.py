"""The two endpoints of a transition (source and target equilibria at the operating point)
and the certified region around the target (a Lyapunov ellipsoid of the linearisation whose
level is certified on the nonlinear dynamics).
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .. import stability
from ..equilibria import Equilibrium, solve
from ..errors import InputError, SolverError
from ..kinematics import fibonacci_sphere, rotvec_to_rot, vee
from ..swimmer import Swimmer
from ..symbolic import quat_to_rot

__all__ = [
    "Endpoints", "endpoints", "equilibrium_matrix", "Certificate",
    "basin_certificate", "in_certified_region", "certified_level",
]


#: A ``(lo, hi)`` box side of the control.
Bounds = tuple[float, float]


@dataclasses.dataclass(frozen=True, eq=False)
class Endpoints:
    """Source and target stable equilibria at ``(Ma, cos_psi)``.

    Attributes
    ----------
    Ma, cos_psi : float
    source, target : Equilibrium
    source_index, target_index : int
        Positions in ``equilibria.stable``.
    equilibria : EquilibriumSet
    to : str
        ``"faster"`` (target has the larger ``|v_ax|``) or ``"slower"``.

    Examples
    --------
    Built by :func:`endpoints`; swimmer A at its bistable point:

    >>> from symswim import load_swimmer
    >>> e = endpoints(load_swimmer("A"), Ma=0.015, cos_psi=0.01)
    >>> e.to, e.source_index, e.target_index, e.equilibria.stable_count
    ('faster', 0, 1, 2)
    >>> round(e.source.v_ax * 1e4, 4), round(e.target.v_ax * 1e4, 4)
    (1.4205, 4.1756)
    >>> e.success, e.message
    (True, 'to the faster branch at (Ma 0.015, cos psi 0.01): v_ax 0.000142 -> 0.000418')
    >>> sorted(e.as_dict())[:4]
    ['Ma', 'cos_psi', 'message', 'q_source']
    """

    Ma: float
    cos_psi: float
    source: object
    target: object
    source_index: int
    target_index: int
    equilibria: object
    to: str

    @property
    def success(self) -> bool:
        """Always true: :func:`endpoints` raises unless the point is bistable."""
        return True

    @property
    def message(self) -> str:
        """The branch and the two axial speeds."""
        return (f"to the {self.to} branch at (Ma {self.Ma:g}, cos psi {self.cos_psi:g}): "
                f"v_ax {self.source.v_ax:.3g} -> {self.target.v_ax:.3g}")

    def as_dict(self) -> dict:
        """JSON-ready: the operating point, the direction, both equilibria's indices, axial
        speeds and quaternions (the ``symswim transition --json`` names)."""
        return {"success": self.success, "message": self.message, "Ma": self.Ma,
                "cos_psi": self.cos_psi, "to": self.to, "source_index": self.source_index,
                "target_index": self.target_index, "v_ax_source": float(self.source.v_ax),
                "v_ax_target": float(self.target.v_ax),
                "q_source": np.asarray(self.source.quaternion, float).tolist(),
                "q_target": np.asarray(self.target.quaternion, float).tolist()}


def endpoints(swimmer: Swimmer, *, Ma: float, cos_psi: float, to: str = "faster") -> Endpoints:
    """The two stable equilibria at ``(Ma, cos_psi)``; ``to`` picks the target by ``|v_ax|``.

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : float
        The operating point (both ends of a transition).
    to : {"faster", "slower"}
        The target: the stable equilibrium with the larger (smaller) ``|v_ax|``.

    Returns
    -------
    Endpoints

    Raises
    ------
    InputError
        ``to`` is neither, or there are not exactly two stable equilibria.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> e = endpoints(A, Ma=0.015, cos_psi=0.01, to="slower")
    >>> e.target_index, abs(e.target.v_ax) < abs(e.source.v_ax)
    (0, True)
    >>> endpoints(load_swimmer("B"), Ma=0.015, cos_psi=0.01)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: a transition needs a bistable point: 1 stable equilibria at ...
    """
    if to not in ("faster", "slower"):
        raise InputError(f"--to must be 'faster' or 'slower', got {to!r}")
    eqs = solve(swimmer, Ma=float(Ma), cos_psi=float(cos_psi))
    st = eqs.stable
    if len(st) != 2:
        raise InputError(f"a transition needs a bistable point: {len(st)} stable equilibria at "
                         f"Ma = {Ma:g}, cos psi = {cos_psi:g}")
    fast = int(np.argmax([abs(e.v_ax) for e in st]))
    tgt = fast if to == "faster" else 1 - fast
    return Endpoints(Ma=float(Ma), cos_psi=float(cos_psi), source=st[1 - tgt], target=st[tgt],
                     source_index=1 - tgt, target_index=tgt, equilibria=eqs, to=to)


def equilibrium_matrix(swimmer: Swimmer, eq: Equilibrium) -> np.ndarray:
    """``A = P [B]x - Ma [e3]x`` of equilibrium ``eq``: ``d delta/dt = A delta`` for
    ``Q = (I + [delta]x) Q*`` (body components); :func:`symswim.stability.stability_matrix`
    of the swimmer's ``P`` at the equilibrium (this name was ``stability_matrix`` before,
    which clashed with it; the old name stays an alias, out of ``__all__``).

    Parameters
    ----------
    swimmer : Swimmer
    eq : Equilibrium
        A relative equilibrium of ``swimmer`` (its ``B``, ``e3`` and ``Ma``).

    Returns
    -------
    ndarray (3, 3)

    Examples
    --------
    Its eigenvalues are the equilibrium's:

    >>> import numpy as np
    >>> from symswim import load_swimmer, solve
    >>> A = load_swimmer("A")
    >>> eq = solve(A, Ma=0.015, cos_psi=0.01).stable[1]
    >>> lam = np.sort(np.linalg.eigvals(equilibrium_matrix(A, eq)))
    >>> bool(np.allclose(lam, np.sort(eq.eigenvalues))), lam.real.round(5).tolist()
    (True, [-0.02973, -0.01805, -0.00344])
    """
    return stability.stability_matrix(swimmer.P, eq.B, eq.e3, eq.Ma)


#: The former name of :func:`equilibrium_matrix` (kept importable; it clashed with
#: :func:`symswim.stability.stability_matrix`, whose arguments are ``(P, B, e3, Ma)``).
stability_matrix = equilibrium_matrix


@dataclasses.dataclass(frozen=True, eq=False)
class Certificate:
    """A sampled Lyapunov certificate of a region inside a stable equilibrium's basin.

    ``{q : delta(q)^T S delta(q) <= rho, (q . q*)^2 >= cos^2(max_angle/2)}`` with
    ``delta(q) = vee(skew(Q(q) Q*^T))``; on every sampled point of it ``dV/dt < 0`` for the
    nonlinear dynamics at ``(Ma, cos_psi)``.

    Attributes
    ----------
    S : ndarray (3, 3)
        Solution of ``A^T S + S A = -I``.
    rho : float
        Level used (``margin`` times the largest level that passed the sampling test).
    rho_certified : float
    max_angle : float
        Largest rotation angle (rad) from ``Q*`` inside the region.
    Qstar : ndarray (3, 3)
    q_star : ndarray (4,)
    n_samples : int

    Examples
    --------
    Built by :func:`basin_certificate`:

    >>> import math
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> cert = basin_certificate(A, endpoints(A, Ma=0.015, cos_psi=0.01).target)
    >>> cert.S.shape, float(round(cert.rho / cert.rho_certified, 12)), cert.n_samples
    ((3, 3), 0.5, 4800)
    >>> round(math.degrees(cert.max_angle), 3)
    45.0
    >>> cert.success, cert.message.split(" on ")[1]
    (True, '4800 samples')
    >>> len(cert.as_dict()["S"]), cert.as_dict()["n_samples"]
    (3, 4800)
    """

    S: np.ndarray
    rho: float
    rho_certified: float
    max_angle: float
    Qstar: np.ndarray
    q_star: np.ndarray
    n_samples: int

    @property
    def success(self) -> bool:
        """A level passed the sampling test (:func:`basin_certificate` raises otherwise)."""
        return bool(self.rho > 0)

    @property
    def message(self) -> str:
        """The level, the angle bound and the samples."""
        return (f"V <= {self.rho:.4g} ({self.rho / self.rho_certified:g} of the certified "
                f"{self.rho_certified:.4g}) within {math.degrees(self.max_angle):.3g} deg on "
                f"{self.n_samples} samples")

    def as_dict(self) -> dict:
        """JSON-ready: every field (arrays as lists) and the message."""
        return {"success": self.success, "message": self.message, "S": self.S.tolist(),
                "rho": float(self.rho), "rho_certified": float(self.rho_certified),
                "max_angle": float(self.max_angle), "Qstar": self.Qstar.tolist(),
                "q_star": np.asarray(self.q_star, float).tolist(),
                "n_samples": int(self.n_samples)}


def _lyapunov(A):
    n = A.shape[0]
    M = np.kron(np.eye(n), A.T) + np.kron(A.T, np.eye(n))
    S = np.linalg.solve(M, -np.eye(n).reshape(-1)).reshape(n, n)
    return 0.5 * (S + S.T)


def basin_certificate(swimmer: Swimmer, eq: Equilibrium, *, n_dirs: int = 400, n_levels: int = 12,
                      max_angle: float = math.pi / 2, margin: float = 0.5) -> Certificate:
    """Largest ellipsoidal level set of ``V = delta^T S delta`` on which the sampled nonlinear
    ``dV/dt`` is negative (``n_dirs`` directions on ``n_levels`` nested shells), scaled by
    ``margin``. ``eq`` is a stable :class:`~symswim.equilibria.Equilibrium`.

    Parameters
    ----------
    swimmer : Swimmer
    eq : Equilibrium
        A stable equilibrium of ``swimmer``.
    n_dirs, n_levels : int
        Sampled directions (a Fibonacci sphere) and nested shells.
    max_angle : float
        Bound (rad) on the rotation from ``Q*`` inside the region.
    margin : float
        The level returned is ``margin`` times the largest one that passed.

    Returns
    -------
    Certificate

    Raises
    ------
    SolverError
        No level passes (the equilibrium is not stable).

    Examples
    --------
    The target's orientation lies inside, the source's does not:

    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> e = endpoints(A, Ma=0.015, cos_psi=0.01)
    >>> cert = basin_certificate(A, e.target, n_dirs=100, n_levels=6)
    >>> inside = in_certified_region(cert, e.target.quaternion)
    >>> inside, in_certified_region(cert, e.source.quaternion)
    (True, False)
    """
    A = equilibrium_matrix(swimmer, eq)
    S = _lyapunov(A)
    Qs = np.asarray(eq.rotation, dtype=float)
    P = np.asarray(swimmer.P, dtype=float)
    Ma, cp = float(eq.Ma), float(eq.cos_psi)
    b = np.array([math.sqrt(max(1 - cp * cp, 0.0)), 0.0, cp])
    evals, evecs = np.linalg.eigh(S)
    U = fibonacci_sphere(n_dirs) @ (evecs / np.sqrt(evals)).T   # V(U_i) = 1
    smax = math.sin(min(max_angle, math.pi / 2))
    levels = np.linspace(1.0 / n_levels, 1.0, n_levels)

    def ok(rho):
        d = (np.sqrt(rho) * levels[:, None, None] * U[None]).reshape(-1, 3)
        nd = np.linalg.norm(d, axis=1)
        if np.any(nd >= smax):
            return False
        w = d * (np.arcsin(nd) / np.where(nd > 0, nd, 1.0))[:, None]
        R = rotvec_to_rot(w)
        Q = R @ Qs
        e3, B = Q[:, :, 2], Q @ b
        u = Ma * e3 - B @ P.T
        dR = np.cross(u[:, :, None], R, axis=1)   # [u]x R, column by column
        dd = vee(dR)
        dV = 2 * np.einsum("ni,ij,nj->n", d, S, dd)
        return bool(np.all(dV < 0))

    hi = smax**2 * evals.min()  # largest rho with the ellipsoid inside |delta| < smax
    lo = 0.0
    if ok(hi * (1 - 1e-9)):
        lo = hi * (1 - 1e-9)
    else:
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    if lo <= 0:
        raise SolverError("no certified region of attraction (is the target stable?)")
    rho = margin * lo
    ang = math.asin(min(1.0, math.sqrt(rho / evals.min())))
    return Certificate(S=S, rho=rho, rho_certified=lo, max_angle=ang,
                       Qstar=Qs, q_star=np.asarray(eq.quaternion, dtype=float),
                       n_samples=n_dirs * n_levels)


def _region_function(cert: Certificate):
    """CasADi Function ``q (4) -> (V, (q . q*)^2 / |q|^2)`` of the certified region."""
    q = ca.SX.sym("q", 4)
    R = quat_to_rot(q) @ ca.DM(cert.Qstar.T)
    d = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
    return ca.Function("region", [q], [ca.bilin(ca.DM(cert.S), d, d),
                                       ca.dot(q, ca.DM(cert.q_star)) ** 2 / ca.dot(q, q)])


def _region_values(cert: Certificate, q) -> tuple[np.ndarray, np.ndarray]:
    """``V`` of each orientation of ``q`` (``(4,)`` or ``(n, 4)``) and whether it lies within
    the certificate's angle bound."""
    Q = np.atleast_2d(np.asarray(q, dtype=float))
    V, c = (np.asarray(x, dtype=float).reshape(-1)
            for x in _region_function(cert).map(Q.shape[0])(Q.T))
    return V, c >= math.cos(min(2 * cert.max_angle, math.pi / 2) / 2) ** 2


def certified_level(cert: Certificate, q: ArrayLike) -> np.ndarray:
    """The level ``V(q) / rho`` of each orientation ``q`` (either sign; shape ``(n, 4)``) in
    the certificate, ``inf`` outside its angle bound: ``q`` lies in ``fraction`` of the
    certified region where the level is at most ``fraction`` (up to round-off of the
    division; :func:`in_certified_region` is the test itself).

    Parameters
    ----------
    cert : Certificate
    q : array_like (n, 4)

    Returns
    -------
    ndarray (n,)

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> e = endpoints(A, Ma=0.015, cos_psi=0.01)
    >>> cert = basin_certificate(A, e.target)
    >>> certified_level(cert, [e.target.quaternion, e.source.quaternion]).round(12).tolist()
    [0.0, inf]
    """
    V, inside = _region_values(cert, q)
    return np.where(inside, V / cert.rho, np.inf)


def in_certified_region(cert: Certificate, q: ArrayLike, *,
                        fraction: float = 1.0) -> bool | np.ndarray:
    """Whether ``q`` (either sign; shape ``(4,)`` or ``(n, 4)``) lies in
    ``{V <= fraction rho}`` of ``cert`` and within its angle bound (bool or bool array).

    Parameters
    ----------
    cert : Certificate
    q : array_like (4,) or (n, 4)
    fraction : float
        Of the certificate's level ``rho``.

    Returns
    -------
    bool or ndarray of bool

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> e = endpoints(A, Ma=0.015, cos_psi=0.01)
    >>> cert = basin_certificate(A, e.target)
    >>> q = e.target.quaternion
    >>> in_certified_region(cert, -q), in_certified_region(cert, [q, e.source.quaternion]).tolist()
    (True, [True, False])
    """
    q = np.asarray(q, dtype=float)
    V, inside = _region_values(cert, q)
    ok = (V <= fraction * cert.rho) & inside
    return bool(ok[0]) if q.ndim == 1 else ok

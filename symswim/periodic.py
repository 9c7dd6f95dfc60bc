"""Periodic orbits of the quaternion ODE: collocation, continuation and Floquet stability.

The paper (section 4.3) follows periodic orbits born at Hopf bifurcations with MatCont. This
module rebuilds the same ingredients on CasADi.

Boundary-value problem
----------------------
The reduced dynamics ``dq/dt = f(q; Ma, cos psi)`` is the quaternion ODE with norm-restoring
term (paper eq. ode quat corrected, :func:`symswim.dynamics.quaternion_rhs`, gain ``k``). With
``tau = t / T`` in ``[0, 1]`` a periodic orbit solves ``dq/dtau = T f(q)``,
``q(1) = s q(0)`` where ``s = +1`` (a closed quaternion loop) or ``s = -1`` (the quaternion
comes back as ``-q``: still the same orientation, since ``f(-q) = -f(q)``). ``[0, 1]`` is cut
into ``N`` equal intervals; on each the solution is a polynomial of degree ``d`` through the
interval start and ``d`` Gauss–Legendre points where the ODE holds exactly (orthogonal
collocation, as in MatCont/AUTO). Unknowns ``z = (q at the N (d + 1) + 1 nodes, T, Ma,
cos psi)``; equations: collocation, continuity, periodicity, the integral phase condition
``int_0^1 <q - q_ref, q_ref'> dtau = 0`` against a reference profile, one *freezing* equation
(which of ``T, Ma, cos psi`` stays fixed) and one pseudo-arclength equation
``<W^2 t, z - z_pred> = 0``. The square system is solved by Newton's method with CasADi's
``rootfinder`` (plugin ``newton``, exact sparse Jacobian, sparse QR: CasADi's ``csparse`` LU
returned wrong tangents on the stiff orbits of swimmer B).

Start from a Hopf point
-----------------------
At a vertex of a Hopf curve of :func:`symswim.regimes.boundaries`, ``A`` has eigenvalues
``+-i omega`` and a real one. ``A`` acts on ``delta`` with ``Q = (I + [delta]x) Q*``; a left
rotation by ``delta`` is the quaternion ``(delta/2, 1) * q*`` (Hamilton product, vector part
first), so ``delta`` moves ``q`` by ``dq = 1/2 (delta, 0) * q*``. The linear orbit
``delta(tau) = Re(v exp(2 pi i tau))`` (``A v = i omega v``) with ``T = 2 pi / omega`` is the
tangent of the branch of periodic orbits at the Hopf point (where ``dT = dMa = dcos psi = 0``
to first order); the first predictor steps along it from the equilibrium.

Continuation
------------
Pseudo-arclength in the weighted norm ``|W dz|`` (quaternion profile RMS, ``Ma / sigma1``,
``T / T_0``, ``cos psi``), with one of three frozen quantities: ``parameter="Ma"`` (cos psi
fixed), ``"cos_psi"`` (Ma fixed), or ``"period"`` (T fixed; the paper's construction: the
curve in the ``(Ma, cos psi)`` plane along which the period stays constant). Step control:
grow by 1.3 after an easy corrector (<= 4 Newton iterations), halve on failure. The branch
stops with a message when the period exceeds ``T_max`` (approach to a homoclinic orbit at a
fold: the paper's "all Hopf curves begin and end at folds"), when the amplitude returns to
zero (the branch ended on a Hopf point), when a parameter leaves its range, or when the step
underflows.

Floquet multipliers
-------------------
The monodromy matrix ``M = s dq(T)/dq(0)`` is the product of the collocation intervals'
transfer matrices (from the collocation Jacobian, exact for the discretised problem).
``M f(q0) = f(q0)`` (trivial multiplier 1, the phase) and ``M q0 = exp(-k T) q0`` (the radial
direction of the norm-restoring term, exact: ``|q|`` obeys ``r' = -k/2 (r^2 - 1) r``
independently of the orientation). With ``V = (f0/|f0|, q0, W)`` orthonormal (``f0 . q0 = 0``
on ``|q| = 1``) ``V^T M V`` is block upper triangular, and the two *nontrivial* multipliers
are the eigenvalues of ``W^T M W``: the multipliers of the orbit on SO(3) itself (the paper's
statement that the norm term does not change stability). An orbit is stable when both have
modulus < 1. Along a branch a real nontrivial multiplier crossing +1 is a fold of cycles,
-1 a period doubling, a complex pair crossing the unit circle a Neimark–Sacker point.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from . import regimes as rg
from .cache import ObjectCache
from .chart import Chart
from .dynamics import Dynamics, integrate, quaternion_distance, random_quaternions
from .equilibria import equilibria_at, solve
from .errors import InputError
from .kinematics import quat_mul  # re-exported: symswim.periodic.quat_mul
from .ocp import collocation, element_function
from .regimes import Boundaries
from .swimmer import Swimmer

if TYPE_CHECKING:  # annotations only
    from .progress import Progress

__all__ = ["Collocation", "PeriodicOrbit", "Branch", "HopfPoint", "Foil", "hopf_points",
           "orbit_near_hopf", "continue_branch", "refine_orbit", "orbit_from_simulation",
           "foil", "floquet", "quat_mul", "left_rotation_tangent", "DEFAULT_INTERVALS",
           "DEFAULT_DEGREE", "OrbitUnknowns", "PhaseReference", "NewtonStep",
           "FloquetMultipliers"]

DEFAULT_INTERVALS = 40
DEFAULT_DEGREE = 4
_PARAMS = ("Ma", "cos_psi", "period")


# ---------------------------------------------------------------------------------------------
# Quaternion helpers
# ---------------------------------------------------------------------------------------------

def left_rotation_tangent(q: ArrayLike, delta: ArrayLike) -> np.ndarray:
    """``dq`` produced by the small left rotation ``Q -> (I + [delta]x) Q``:
    ``1/2 (delta, 0) * q`` (``delta`` may be complex, shape (..., 3)).

    Parameters
    ----------
    q : array_like (..., 4)
        The quaternion of ``Q``.
    delta : array_like (..., 3)
        The small rotation vector.

    Returns
    -------
    ndarray (..., 4)

    Examples
    --------
    >>> left_rotation_tangent([0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.2]).tolist()
    [0.0, 0.0, 0.1, 0.0]
    """
    delta = np.asarray(delta)
    d4 = np.concatenate([delta, np.zeros(delta.shape[:-1] + (1,))], axis=-1)
    return 0.5 * quat_mul(d4, np.asarray(q))


# ---------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class PeriodicOrbit:
    """One periodic orbit of the quaternion ODE at ``(Ma, cos_psi)``.

    Attributes
    ----------
    success : bool
        The collocation system converged (residual below tolerance).
    message : str
    Ma, cos_psi : float
        Parameters.
    period : float
        Period ``T`` (units ``t_c``).
    sign : int
        ``+1`` if ``q(T) = q(0)``, ``-1`` if ``q(T) = -q(0)`` (same orientation).
    tau : ndarray (K,)
        Collocation nodes in ``[0, 1]`` (``t = tau T``), last node ``tau = 1``.
    q : ndarray (K, 4)
        The orbit at the nodes (``q(1) = sign q(0)``).
    q0 : ndarray (4,)
        The point ``q(0)`` of the orbit (unit quaternion, scalar part last).
    multipliers : ndarray (4,) complex
        All Floquet multipliers of the quaternion ODE (eigenvalues of the monodromy matrix).
    trivial_multiplier, radial_multiplier : complex
        The computed multipliers identified with the phase (exact value 1) and with the
        radial direction of the norm-restoring term (exact value ``exp(-k T)``).
    nontrivial_multipliers : ndarray (2,) complex
        The multipliers of the orbit on SO(3); ``stable`` iff both have modulus < 1.
    stable : bool
    amplitude : float
        ``max_tau |q(tau) - mean q|`` (sign-consistent along the orbit; ``~ rotation angle/2``).
    residual : float
        Max-norm of the collocation residual.
    stats : dict
        ``newton_iterations``, ``n_intervals``, ``degree``, ``norm_gain``.

    Examples
    --------
    The first orbit of the branch born on a Hopf curve of swimmer A (a coarse mesh and a
    coarse curve sample keep the example fast; the period agrees with the default mesh to
    the digits shown):

    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> hopf = hopf_points(sw, bounds=boundaries(sw, n_theta=181, n_phi=91))[0]
    >>> orbit = orbit_near_hopf(sw, hopf, n_intervals=10, degree=3)
    >>> orbit.success, round(orbit.period, 1), orbit.stable, orbit.q.shape
    (True, 481.4, False, (41, 4))
    >>> [m["kind"] for m in orbit.as_dict()["floquet_multipliers"]]
    ['nontrivial', 'trivial', 'nontrivial', 'radial']
    """

    success: bool
    message: str
    Ma: float
    cos_psi: float
    period: float
    sign: int
    tau: np.ndarray
    q: np.ndarray
    q0: np.ndarray
    multipliers: np.ndarray
    trivial_multiplier: complex
    radial_multiplier: complex
    nontrivial_multipliers: np.ndarray
    stable: bool
    amplitude: float
    residual: float
    stats: dict

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the ``symswim periodic --json`` record of one orbit)."""
        kinds = _kinds(self.multipliers, self.trivial_multiplier, self.radial_multiplier)
        return {
            "success": bool(self.success), "message": self.message,
            "Ma": self.Ma, "cos_psi": self.cos_psi, "period": self.period,
            "sign": int(self.sign), "q0": self.q0.tolist(),
            "floquet_multipliers": [{"real": float(m.real), "imag": float(m.imag), "kind": k}
                                    for m, k in zip(self.multipliers, kinds)],
            "nontrivial_multipliers_abs": [float(abs(m)) for m in self.nontrivial_multipliers],
            "stable": bool(self.stable), "amplitude": self.amplitude,
            "residual": self.residual,
        }


def _kinds(mult, triv, rad):
    kinds = ["nontrivial"] * len(mult)
    it = int(np.argmin(np.abs(mult - triv)))
    kinds[it] = "trivial"
    rest = [i for i in range(len(mult)) if i != it]
    ir = rest[int(np.argmin(np.abs(mult[rest] - rad)))]
    kinds[ir] = "radial"
    return kinds


@dataclasses.dataclass(frozen=True, eq=False)
class HopfPoint:
    """A vertex of a Hopf curve, with what is needed to start a branch of periodic orbits.

    ``q_eq`` is the equilibrium quaternion, ``eigenvector`` the complex ``v`` with
    ``A v = i omega v`` (body frame, ``|v| = 1``), ``real_eigenvalue`` the third eigenvalue of
    ``A``, ``period = 2 pi / omega``; ``curve`` the index in ``boundaries(chart).hopfs`` and
    ``vertex`` the vertex index; ``regimes`` the regime labels ``stable/total`` on the two
    sides of the curve (probed at ``+-`` a small step along the curve's normal in the
    ``(Ma, cos psi)`` plane).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> hopf = hopf_points(sw, bounds=boundaries(sw, n_theta=181, n_phi=91))[0]
    >>> round(hopf.Ma, 4), round(hopf.cos_psi, 4), round(hopf.period, 1), hopf.regimes
    (0.031, -0.1266, 481.2, ('1/4', '2/4'))
    >>> hopf.success, sorted(hopf.as_dict())[:4]
    (True, ['Ma', 'cos_psi', 'curve', 'eigenvector'])
    """

    Ma: float
    cos_psi: float
    theta: float
    phi: float
    omega: float
    period: float
    q_eq: np.ndarray
    eigenvector: np.ndarray
    real_eigenvalue: float
    curve: int
    vertex: int
    regimes: tuple

    @property
    def success(self) -> bool:
        """Always ``True``: a Hopf point is a vertex of a computed Hopf curve (bad input
        raises)."""
        return True

    @property
    def message(self) -> str:
        """Where the point lies and the regimes on the two sides."""
        return (f"Hopf curve {self.curve}, vertex {self.vertex}: Ma = {self.Ma:.6g}, cos psi = "
                f"{self.cos_psi:.6g}, period {self.period:.6g}, regimes "
                f"{' | '.join(self.regimes)}")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: every field (the complex eigenvector as ``{"real": [...], "imag":
        [...]}``), ``success`` and ``message``."""
        v = np.asarray(self.eigenvector)
        return {"success": True, "message": self.message, "curve": int(self.curve),
                "vertex": int(self.vertex), "Ma": self.Ma, "cos_psi": self.cos_psi,
                "theta": self.theta, "phi": self.phi, "omega": self.omega,
                "period": self.period, "real_eigenvalue": self.real_eigenvalue,
                "q_eq": np.asarray(self.q_eq, float).tolist(),
                "eigenvector": {"real": v.real.tolist(), "imag": v.imag.tolist()},
                "regimes": list(self.regimes)}


@dataclasses.dataclass(frozen=True, eq=False)
class Branch:
    """A branch of periodic orbits from continuation.

    Attributes
    ----------
    success : bool
        The branch ran to a regular end (requested steps, a Hopf point, a parameter bound, or
        the period bound); ``False`` if the corrector failed at the first step.
    message : str
        Why the branch stopped.
    parameter : str
        ``"Ma"``, ``"cos_psi"`` or ``"period"`` (the frozen quantity is the other parameter,
        or ``T`` for ``"period"``).
    orbits : tuple of PeriodicOrbit
    events : tuple of dict
        ``{"kind": "fold_of_cycles" | "period_doubling" | "neimark_sacker", "index": i}``:
        the event lies between orbits ``i - 1`` and ``i``.
    start : HopfPoint or PeriodicOrbit or None
    stats : dict
        ``steps``, ``rejected``, ``seconds``, ``seconds_per_step``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> hopf = hopf_points(sw, bounds=boundaries(sw, n_theta=181, n_phi=91))[0]
    >>> br = continue_branch(sw, hopf, n_steps=3, n_intervals=10, degree=3)
    >>> br.success, br.message, len(br.orbits), br.stats["steps"]
    (True, 'completed 3 steps', 3, 3)
    >>> d = br.as_dict()
    >>> d["n_orbits"], d["hopf"]["curve"], len(d["orbits"])
    (3, 0, 3)
    """

    success: bool
    message: str
    parameter: str
    orbits: tuple
    events: tuple
    start: object
    stats: dict

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: ``success``, ``message``, ``parameter``, ``n_orbits``, ``events``,
        ``stats``, the start (``hopf``: :meth:`HopfPoint.as_dict`, or ``start_orbit``:
        :meth:`PeriodicOrbit.as_dict`; ``None`` without a start) and ``orbits`` (each
        :meth:`PeriodicOrbit.as_dict`)."""
        start = None if self.start is None else self.start.as_dict()
        key = "hopf" if isinstance(self.start, HopfPoint) or self.start is None else "start_orbit"
        return {"success": bool(self.success), "message": self.message,
                "parameter": self.parameter, "n_orbits": len(self.orbits),
                "events": [dict(e) for e in self.events], "stats": dict(self.stats),
                key: start, "orbits": [o.as_dict() for o in self.orbits]}


@dataclasses.dataclass(frozen=True, eq=False)
class Foil:
    """Constant-period branches from points of one Hopf curve (the paper's foils).

    Attributes
    ----------
    curve : int
        Index of the Hopf curve in ``boundaries(chart).hopfs``.
    hopf : tuple of HopfPoint
        The starting points.
    branches : tuple of Branch
        One constant-period branch per starting point.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> f = foil(sw, 0, n_points=1, n_steps=2, bounds=boundaries(sw, n_theta=181, n_phi=91),
    ...          n_intervals=10, degree=3)
    >>> len(f.hopf), len(f.branches), len(f.orbits)
    (1, 1, 2)
    >>> f.success, f.message
    (True, 'Hopf curve 0: 1 of 1 branches ran to a regular end, 2 orbits')
    """

    curve: int
    hopf: tuple
    branches: tuple

    @property
    def success(self) -> bool:
        """Every branch ran to a regular end (:attr:`Branch.success`) and there is one."""
        return bool(self.branches) and all(b.success for b in self.branches)

    @property
    def message(self) -> str:
        """How many branches ended regularly, and the orbits found."""
        ok = sum(bool(b.success) for b in self.branches)
        return (f"Hopf curve {self.curve}: {ok} of {len(self.branches)} branches ran to a "
                f"regular end, {len(self.orbits)} orbits")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: ``success``, ``message``, ``curve``, ``hopf`` (each
        :meth:`HopfPoint.as_dict`) and ``branches`` (each :meth:`Branch.as_dict`)."""
        return {"success": self.success, "message": self.message, "curve": int(self.curve),
                "hopf": [h.as_dict() for h in self.hopf],
                "branches": [b.as_dict() for b in self.branches]}

    @property
    def orbits(self) -> tuple[PeriodicOrbit, ...]:
        """The orbits of all branches, in order."""
        return tuple(o for b in self.branches for o in b.orbits)


# ---------------------------------------------------------------------------------------------
# Collocation
# ---------------------------------------------------------------------------------------------

class OrbitUnknowns(NamedTuple):
    """The unknowns of :class:`Collocation` by name: node quaternions ``q`` (M, 4), the
    period ``T`` and the driving ``(Ma, cos_psi)``.

    Examples
    --------
    >>> import numpy as np
    >>> OrbitUnknowns(q=np.zeros((3, 4)), T=480.0, Ma=0.03, cos_psi=-0.13).T
    480.0
    """

    q: np.ndarray
    T: float
    Ma: float
    cos_psi: float


class PhaseReference(NamedTuple):
    """The phase condition's reference (:meth:`Collocation.reference`): ``q_ref`` at the
    collocation points (n, 4) and its quadrature-weighted derivative (n, 4).

    Examples
    --------
    >>> import numpy as np
    >>> PhaseReference(q_ref=np.zeros((2, 4)), derivative=np.ones((2, 4))).derivative.shape
    (2, 4)
    """

    q_ref: np.ndarray
    derivative: np.ndarray


class NewtonStep(NamedTuple):
    """One Newton correction (:meth:`Collocation.correct`): the iterate ``z``, ``success``
    (true residual below ten times the tolerance), ``iterations`` and the max-norm
    ``residual``.

    Examples
    --------
    >>> import numpy as np
    >>> NewtonStep(z=np.zeros(3), success=True, iterations=4, residual=1e-12).success
    True
    """

    z: np.ndarray
    success: bool
    iterations: int
    residual: float


class Collocation:
    """The periodic boundary-value problem of one swimmer, discretised and frozen.

    Parameters
    ----------
    swimmer : Swimmer
    n_intervals : int
        Number ``N`` of mesh intervals of ``[0, 1]`` (uniform).
    degree : int
        Number ``d`` of Gauss–Legendre collocation points per interval.
    norm_gain : float
        Gain ``k`` of the norm-restoring term (1 in the paper).
    tol : float
        Newton tolerance on the max-norm of the residual.
    max_iter : int
        Newton iterations at most.

    Examples
    --------
    ``M = N (d + 1) + 1`` nodes; the unknowns are their 4 quaternion components, ``T``,
    ``Ma``, ``cos psi`` and ``2 N`` partial sums (which keep the Jacobian sparse):

    >>> from symswim import load_swimmer
    >>> col = Collocation(load_swimmer("A"), n_intervals=10, degree=3)
    >>> col.M, col.nz == 4 * col.M + 3 + 2 * 10, col.tau.shape
    (41, True, (41,))
    """

    def __init__(self, swimmer: Swimmer, *, n_intervals: int = DEFAULT_INTERVALS,
                 degree: int = DEFAULT_DEGREE, norm_gain: float = 1.0, tol: float = 1e-10,
                 max_iter: int = 12):
        if not isinstance(swimmer, Swimmer):
            raise InputError(f"expected a Swimmer, got {type(swimmer).__name__}")
        if int(n_intervals) < 4 or int(degree) < 1:
            raise InputError("n_intervals must be >= 4 and degree >= 1")
        self.swimmer = swimmer
        self.N = N = int(n_intervals)
        self.d = d = int(degree)
        self.norm_gain = float(norm_gain)
        self.tol = float(tol)
        self.dynamics = Dynamics(swimmer, norm_gain=self.norm_gain)
        self.sigma1 = self.dynamics.sigma1
        f = self.dynamics.rhs
        # collocation coefficients on [0, 1] (symswim.ocp): C[r, k] = l_r'(c_k), k = 1..d;
        # D[r] = l_r(1); quadrature coefficients (CasADi's, the Gauss-Legendre ones here)
        cs = collocation(d, "legendre")
        self.quad_w = cs.B
        self.C, self.D, self.c = cs.C, cs.D, cs.tau
        element = element_function(f, cs, nx=4, nu=2)
        self.M = M = N * (d + 1) + 1            # nodes
        # z = (q at the M nodes, T, Ma, cos psi, phase partial sums (N), arclength partial
        # sums (N)); the partial sums keep every row of the Jacobian sparse (dense rows make
        # CasADi's sparse Jacobian very slow to build)
        self.ncore = ncore = 4 * M + 3
        self.nz = nz = ncore + 2 * N
        self.iT, self.iMa, self.icp = 4 * M, 4 * M + 1, 4 * M + 2
        self.tau = np.concatenate([(j + cs.tau) / N for j in range(N)] + [np.array([1.0])])
        self.col_idx = np.array([j * (d + 1) + k for j in range(N) for k in range(1, d + 1)])
        self.ncol = ncol = N * d
        npar = 1 + 3 + 1 + 8 * ncol + 2 * ncore
        z, p = ca.SX.sym("z", nz), ca.SX.sym("p", npar)
        G = self._equations(z, p, element)
        Ma, cp = z[self.iMa], z[self.icp]
        self._G = ca.Function("periodic_bvp", [z, p], [G], ["z", "p"], ["g"])
        self._J = ca.Function("periodic_bvp_jac", [z, p], [ca.jacobian(G, z)])
        self._rf = ca.rootfinder("periodic_newton", "newton", self._G,
                                 {"abstol": self.tol, "max_iter": int(max_iter),
                                  "error_on_fail": False, "linear_solver": "qr"})
        zm, pm = ca.MX.sym("z", nz), ca.MX.sym("p", npar)
        e_last = ca.DM.zeros(nz)
        e_last[nz - 1] = 1.0
        self._tangent = ca.Function("periodic_tangent", [zm, pm],
                                    [ca.solve(self._J(zm, pm), e_last, "qr")])
        qs = ca.SX.sym("q", 4)
        self._jf = ca.Function("jf", [qs, Ma, cp], [ca.jacobian(f(qs, Ma, cp), qs)])
        self._jf_map = self._jf.map(ncol)
        self.npar = npar

    def _equations(self, z, p, element):
        """The BVP residual ``G(z, p)``: per interval the collocation and continuity
        equations (``element``, length ``T / N``) and the partial sums of the phase and
        arclength conditions; then periodicity up to the sign ``s``, the phase condition,
        the parameter selection and the arclength row. ``p = (s, sel (3), value, q_ref
        (4 N d), weighted derivative (4 N d), z_pred, arclength weights)``."""
        N, d, M, ncore, ncol = self.N, self.d, self.M, self.ncore, self.ncol
        h = 1.0 / N
        X = ca.reshape(z[: 4 * M], 4, M)        # column m = node m
        T, Ma, cp = z[self.iT], z[self.iMa], z[self.icp]
        phs = z[ncore: ncore + N]
        arc = z[ncore + N: ncore + 2 * N]
        s = p[0]
        sel = p[1:4]
        fval = p[4]
        o = 5
        xr = ca.reshape(p[o: o + 4 * ncol], 4, ncol)
        o += 4 * ncol
        dr = ca.reshape(p[o: o + 4 * ncol], 4, ncol)
        o += 4 * ncol
        zpred = p[o: o + ncore]
        o += ncore
        arcw = p[o: o + ncore]
        dz = (z[:ncore] - zpred) * arcw
        eqs = []
        for j in range(N):
            base = j * (d + 1)
            # collocation equations and continuity of interval j (length h T)
            eqs.append(element(X[:, base: base + d + 1], X[:, base + d + 1], h * T,
                               ca.vertcat(Ma, cp)))
            pj = ca.sum1(ca.sum2((X[:, base + 1: base + d + 1] - xr[:, j * d: (j + 1) * d])
                                 * dr[:, j * d: (j + 1) * d]))
            eqs.append(phs[j] - (phs[j - 1] if j else 0) - pj)
            aj = ca.sum1(dz[4 * base: 4 * (base + d + 1)])
            eqs.append(arc[j] - (arc[j - 1] if j else 0) - aj)
        eqs.append(X[:, M - 1] - s * X[:, 0])
        eqs.append(phs[N - 1])
        eqs.append(ca.dot(sel, ca.vertcat(T, Ma, cp)) - fval)
        eqs.append(arc[N - 1] + ca.sum1(dz[4 * (M - 1):]))    # arclength: last row
        return ca.vertcat(*eqs)

    # -- helpers ----------------------------------------------------------------------------
    def weights(self, T_scale: float) -> np.ndarray:
        """Weights ``W`` of the continuation norm (profile RMS, ``T/T_scale``, ``Ma/sigma1``,
        ``cos psi``)."""
        W = np.full(self.nz, 1.0 / math.sqrt(self.M))
        W[self.ncore:] = 0.0
        W[self.iT] = 1.0 / T_scale
        W[self.iMa] = 1.0 / self.sigma1
        W[self.icp] = 1.0
        return W

    def pack(self, q_nodes: ArrayLike, T: float, Ma: float, cp: float) -> np.ndarray:
        """The unknowns ``z`` from node quaternions ``(M, 4)``, period and parameters (the
        partial sums zero)."""
        z = np.zeros(self.nz)
        z[: 4 * self.M] = np.asarray(q_nodes, dtype=float).reshape(-1)   # node-major
        z[self.iT], z[self.iMa], z[self.icp] = T, Ma, cp
        return z

    def unpack(self, z: ArrayLike) -> OrbitUnknowns:
        """``(q at the nodes (M, 4), T, Ma, cos psi)`` from ``z``."""
        z = np.asarray(z, dtype=float).reshape(-1)
        return OrbitUnknowns(z[: 4 * self.M].reshape(self.M, 4), float(z[self.iT]),
                             float(z[self.iMa]), float(z[self.icp]))

    def reference(self, z: ArrayLike) -> PhaseReference:
        """``(q_ref at collocation points, weighted derivative)`` for the phase condition."""
        X = self.unpack(z)[0]
        d, N = self.d, self.N
        xr = X[self.col_idx]                             # (ncol, 4)
        dr = np.empty_like(xr)
        h = 1.0 / N
        for j in range(N):
            Xj = X[j * (d + 1): j * (d + 1) + d + 1]     # (d+1, 4)
            der = self.C.T @ Xj / h                      # (d, 4) d/dtau at colloc points
            dr[j * d: (j + 1) * d] = der * (h * self.quad_w)[:, None]
        return PhaseReference(xr, dr)

    def params(self, *, sign: int, freeze: str, freeze_value: float, ref_z: np.ndarray,
               z_pred: np.ndarray, arc_w: np.ndarray) -> np.ndarray:
        """The parameter vector of the corrector: boundary sign, which quantity is frozen
        (``"period"``, ``"Ma"``, ``"cos_psi"``) and its value, the phase reference from
        ``ref_z``, the predictor ``z_pred`` and the arclength row ``arc_w``."""
        sel = np.zeros(3)
        sel[{"period": 0, "Ma": 1, "cos_psi": 2}[freeze]] = 1.0
        xr, dr = self.reference(ref_z)
        return np.concatenate([[float(sign)], sel, [float(freeze_value)],
                               xr.reshape(-1),
                               dr.reshape(-1), z_pred[: self.ncore], arc_w[: self.ncore]])

    def correct(self, z0: np.ndarray, p: np.ndarray) -> NewtonStep:
        """Newton from ``z0``; returns a :class:`NewtonStep` ``(z, success, iterations,
        residual)``."""
        z = np.asarray(self._rf(z0, p)).reshape(-1)
        st = self._rf.stats()
        res = float(np.max(np.abs(np.asarray(self._G(z, p)))))
        # judged on the true residual of the returned iterate (CasADi's Newton can report
        # max_iteration_reached with |G| at round-off when its step criterion is not met)
        ok = bool(np.all(np.isfinite(z)) and res < 10 * self.tol)
        self.last_status = st.get("return_status", "")
        return NewtonStep(z, ok, int(st.get("iter_count", -1)), res)

    def tangent(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Tangent ``t`` of the solution curve at ``z`` with ``<W^2 t_prev, t> = 1``, where
        ``W^2 t_prev`` is the arclength row of ``p`` (the last row of the Jacobian)."""
        return np.asarray(self._tangent(z, p)).reshape(-1)

    # -- Floquet ----------------------------------------------------------------------------
    def monodromy(self, z: np.ndarray, sign: int) -> np.ndarray:
        """Monodromy matrix ``s dq(T)/dq(0)`` of the discretised orbit ``z`` (4 x 4)."""
        X, T, Ma, cp = self.unpack(z)
        d, N = self.d, self.N
        h = 1.0 / N
        Xc = X[self.col_idx]
        Jf = np.asarray(self._jf_map(Xc.T, np.full((1, self.ncol), Ma),
                                     np.full((1, self.ncol), cp)))   # 4 x (4 ncol)
        Jf = Jf.reshape(4, self.ncol, 4).transpose(1, 0, 2)           # (ncol, 4, 4)
        I4 = np.eye(4)
        Mono = np.eye(4)
        for j in range(N):
            A = np.zeros((4 * d, 4 * d))
            for k in range(d):
                for r in range(1, d + 1):
                    A[4 * k: 4 * k + 4, 4 * (r - 1): 4 * r] = self.C[r, k] * I4
                A[4 * k: 4 * k + 4, 4 * k: 4 * k + 4] -= h * T * Jf[j * d + k]
            B = np.concatenate([self.C[0, k] * I4 for k in range(d)], axis=0)
            dXc = -np.linalg.solve(A, B)                                # (4d, 4)
            Phi = self.D[0] * I4 + sum(self.D[r] * dXc[4 * (r - 1): 4 * r] for r in
                                       range(1, d + 1))
            Mono = Phi @ Mono
        return sign * Mono

    def orbit(self, z: np.ndarray, sign: int, *, success: bool = True,
              message: str = "converged", iterations: int = 0,
              residual: float = float("nan")) -> PeriodicOrbit:
        """Wrap a solution vector into a :class:`PeriodicOrbit` (with Floquet analysis)."""
        X, T, Ma, cp = self.unpack(z)
        q0 = X[0] / np.linalg.norm(X[0])
        f0 = np.asarray(self.dynamics.rhs_numpy(q0[:, None], Ma, cp)).reshape(-1)
        Mono = self.monodromy(z, sign)
        mult, triv, rad, nontriv = floquet(Mono, q0, f0)
        mean = self._mean(X)
        amp = float(np.max(np.linalg.norm(X - mean, axis=1)))
        stable = bool(np.all(np.abs(nontriv) < 1.0))
        return PeriodicOrbit(
            success=bool(success), message=message, Ma=Ma, cos_psi=cp, period=T,
            sign=int(sign), tau=self.tau.copy(), q=X.copy(), q0=q0, multipliers=mult,
            trivial_multiplier=triv, radial_multiplier=rad, nontrivial_multipliers=nontriv,
            stable=stable, amplitude=amp, residual=float(residual),
            stats={"newton_iterations": int(iterations), "n_intervals": self.N,
                   "degree": self.d, "norm_gain": self.norm_gain})

    def _mean(self, X):
        h = 1.0 / self.N
        wts = np.tile(h * self.quad_w, self.N)
        return (wts[:, None] * X[self.col_idx]).sum(axis=0)

    def profile(self, fun: Callable[[np.ndarray], ArrayLike]) -> np.ndarray:
        """Node values ``fun(tau)`` (``(K,) -> (K, 4)``) as the ``q`` part of ``z``."""
        return np.asarray(fun(self.tau), dtype=float).reshape(self.M, 4)


class FloquetMultipliers(NamedTuple):
    """What :func:`floquet` returns: all four ``multipliers``, the ``trivial`` (phase) and
    ``radial`` (norm) ones, and the two ``nontrivial`` ones on SO(3).

    Examples
    --------
    >>> import numpy as np
    >>> m = FloquetMultipliers(multipliers=np.ones(4), trivial=1.0, radial=0.1,
    ...                        nontrivial=np.array([0.5, 0.2]))
    >>> m.nontrivial.tolist()
    [0.5, 0.2]
    """

    multipliers: np.ndarray
    trivial: complex
    radial: complex
    nontrivial: np.ndarray


def floquet(monodromy: ArrayLike, q0: ArrayLike, f0: ArrayLike) -> FloquetMultipliers:
    """Floquet multipliers of a quaternion orbit through ``q0`` (``|q0| = 1``) with velocity
    ``f0``: ``(all 4, trivial, radial, nontrivial 2)`` (see the module docstring).

    Parameters
    ----------
    monodromy : array_like (4, 4)
        The monodromy matrix ``s dq(T)/dq(0)``.
    q0 : array_like (4,)
        The orbit's point at ``t = 0``.
    f0 : array_like (4,)
        The velocity ``f(q0)`` there.

    Returns
    -------
    multipliers : ndarray (4,) complex
        All eigenvalues of the monodromy, by decreasing modulus.
    trivial, radial : complex
        The multipliers along ``f0`` (phase, exactly 1) and ``q0`` (norm, ``exp(-k T)``).
    nontrivial : ndarray (2,) complex
        The multipliers on SO(3), by decreasing modulus.

    Examples
    --------
    >>> mult, triv, rad, nontriv = floquet(np.diag([1.0, 0.5, 0.25, 0.1]), [0, 0, 0, 1],
    ...                                    [1, 0, 0, 0])
    >>> mult.real.tolist(), triv, rad, nontriv.real.tolist()
    ([1.0, 0.5, 0.25, 0.1], (1+0j), (0.1+0j), [0.5, 0.25])
    """
    Mono = np.asarray(monodromy, dtype=float)
    mult = np.linalg.eigvals(Mono)
    mult = mult[np.argsort(-np.abs(mult))]
    q0 = np.asarray(q0, dtype=float) / np.linalg.norm(q0)
    f0 = np.asarray(f0, dtype=float)
    f0 = f0 - (f0 @ q0) * q0
    f0 = f0 / np.linalg.norm(f0)
    basis = np.linalg.qr(np.column_stack([f0, q0, np.eye(4)]))[0]
    W = basis[:, 2:4]
    nontriv = np.linalg.eigvals(W.T @ Mono @ W)
    nontriv = nontriv[np.argsort(-np.abs(nontriv))]
    triv = complex(f0 @ Mono @ f0)
    rad = complex(q0 @ Mono @ q0)
    return FloquetMultipliers(mult, triv, rad, nontriv)


_COLLOCATION_CACHE = ObjectCache(max_objects=8)


def _collocation(swimmer, n_intervals, degree, norm_gain) -> Collocation:
    if isinstance(swimmer, Collocation):
        return swimmer
    key = (int(n_intervals), int(degree), float(norm_gain))
    return _COLLOCATION_CACHE.get(
        swimmer, key, lambda: Collocation(swimmer, n_intervals=n_intervals, degree=degree,
                                          norm_gain=norm_gain))


# ---------------------------------------------------------------------------------------------
# Hopf points
# ---------------------------------------------------------------------------------------------

def hopf_points(swimmer: Swimmer, *, per_curve: int = 1, curves: Sequence[int] | None = None,
                bounds: Boundaries | None = None, chart: Chart | None = None,
                omega_min: float = 0.0, probe: float = 1e-3) -> list[HopfPoint]:
    """Starting points on the Hopf curves of ``boundaries(chart)``.

    Parameters
    ----------
    swimmer : Swimmer
    per_curve : int
        Vertices taken per curve, evenly spaced in arclength of ``(Ma/sigma1, cos psi)``
        and away from the ends (``per_curve = 1``: the middle).
    curves : sequence of int, optional
        Indices of the Hopf curves to use (default all).
    omega_min : float
        Skip vertices with ``omega <= omega_min`` (huge periods near the folds).
    probe : float
        Relative step (in ``sigma1`` units for ``Ma``) to each side of the curve where the
        regime labels are read.
    bounds : Boundaries, optional
        The swimmer's fold and Hopf curves (default: :func:`symswim.regimes.boundaries` at
        its default resolution, a few seconds).
    chart : Chart, optional
        The swimmer's chart, to reuse a compiled one.

    Returns
    -------
    list of HopfPoint

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> hps = hopf_points(sw, bounds=boundaries(sw, n_theta=181, n_phi=91))
    >>> len(hps), [h.curve for h in hps], [round(h.period) for h in hps]
    (3, [0, 1, 2], [481, 358, 499])
    """
    if not (isinstance(per_curve, (int, np.integer)) and per_curve >= 1):
        raise InputError(f"per_curve must be an integer >= 1, got {per_curve!r}")
    chart = chart if chart is not None else Chart(swimmer)
    bounds = bounds if bounds is not None else rg.boundaries(chart)
    sigma1 = float(np.linalg.norm(np.asarray(swimmer.P, dtype=float), 2))
    out = []
    idx = range(len(bounds.hopfs)) if curves is None else curves
    for ci in idx:
        cv = bounds.hopfs[ci]
        good = np.flatnonzero(np.asarray(cv.omega) > omega_min)
        if good.size == 0:
            continue
        xy = np.column_stack([np.asarray(cv.Ma) / sigma1, np.asarray(cv.cos_psi)])
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
        targets = s[-1] * (np.arange(per_curve) + 0.5) / per_curve
        verts = []
        for tg in targets:
            k = good[int(np.argmin(np.abs(s[good] - tg)))]
            if k not in verts:
                verts.append(int(k))
        for k in verts:
            th, ph = float(cv.theta[k]), float(cv.phi[k])
            eq = equilibria_at(chart, [th], [ph])[0]
            A = np.asarray(chart.evaluate("stability", np.array([th]), np.array([ph]))[0])[0]
            A = A.reshape(3, 3)
            ev, V = np.linalg.eig(A)
            om = float(cv.omega[k])
            i = int(np.argmin(np.abs(ev - 1j * om)))
            v = V[:, i] / np.linalg.norm(V[:, i])
            real = float(np.real(ev[np.argmin(np.abs(ev.imag))])) if np.any(
                np.abs(ev.imag) < 1e-12 * max(1.0, np.abs(ev).max())) else float(
                np.real(ev[[j for j in range(3) if j != i]]).min())
            others = [j for j in range(3) if j != i and abs(ev[j] + 1j * om) > 1e-9 * (1 + om)]
            if others:
                real = float(np.real(ev[others[0]]))
            # regimes on both sides: normal of the curve in (Ma/sigma1, cos psi)
            k0, k1 = max(k - 1, 0), min(k + 1, len(cv.Ma) - 1)
            tan = xy[k1] - xy[k0]
            nrm = np.array([-tan[1], tan[0]]) / max(np.linalg.norm(tan), 1e-300)
            labs = []
            for sgn in (1, -1):
                Ma_p = float(cv.Ma[k]) + sgn * probe * nrm[0] * sigma1
                cp_p = float(np.clip(cv.cos_psi[k] + sgn * probe * nrm[1], -1, 1))
                r = solve(chart, Ma=max(Ma_p, 0.0), cos_psi=cp_p)
                labs.append(rg.regime_label(r.stable_count, r.count))
            out.append(HopfPoint(Ma=float(cv.Ma[k]), cos_psi=float(cv.cos_psi[k]), theta=th,
                                 phi=ph, omega=om, period=2 * math.pi / om,
                                 q_eq=np.asarray(eq.quaternion, dtype=float), eigenvector=v,
                                 real_eigenvalue=real, curve=int(ci), vertex=k,
                                 regimes=tuple(labs)))
    return out


def _hopf_tangent(col: Collocation, hp: HopfPoint):
    """Equilibrium ``z`` and the unit (``W``-norm) linear-orbit tangent at a Hopf point."""
    tau = col.tau
    delta = np.real(hp.eigenvector[None, :] * np.exp(2j * math.pi * tau)[:, None])  # (K, 3)
    dq = np.real(left_rotation_tangent(np.broadcast_to(hp.q_eq, (tau.size, 4)), delta))
    z_eq = col.pack(np.broadcast_to(hp.q_eq, (col.M, 4)), hp.period, hp.Ma, hp.cos_psi)
    t = np.zeros(col.nz)
    t[: 4 * col.M] = dq.reshape(-1)
    W = col.weights(hp.period)
    t /= np.linalg.norm(W * t)
    return z_eq, t, W


def orbit_near_hopf(swimmer: Swimmer | Collocation, hopf: HopfPoint, *,
                    amplitude: float = 1e-2, parameter: str = "Ma",
                    n_intervals: int = DEFAULT_INTERVALS, degree: int = DEFAULT_DEGREE,
                    norm_gain: float = 1.0) -> PeriodicOrbit:
    """The first orbit of the branch born at ``hopf``: one predictor–corrector step of size
    ``amplitude`` (``W`` norm ~ RMS quaternion deviation) along the linear orbit.

    Parameters
    ----------
    swimmer : Swimmer or Collocation
    hopf : HopfPoint
        From :func:`hopf_points`.
    amplitude : float
        Step length from the equilibrium.
    parameter : {"Ma", "cos_psi", "period"}
        As in :func:`continue_branch`.
    n_intervals, degree, norm_gain
        The mesh and the norm gain (see :class:`Collocation`).

    Returns
    -------
    PeriodicOrbit
        ``success`` false (with the message) if the corrector failed.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> hopf = hopf_points(sw, bounds=boundaries(sw, n_theta=181, n_phi=91))[0]
    >>> orbit = orbit_near_hopf(sw, hopf, n_intervals=10, degree=3)
    >>> orbit.success, round(orbit.period, 1), round(orbit.amplitude, 3)
    (True, 481.4, 0.012)
    """
    br = continue_branch(swimmer, hopf, parameter=parameter, n_steps=1, h0=amplitude,
                         n_intervals=n_intervals, degree=degree, norm_gain=norm_gain)
    if not br.orbits:
        raise_msg = br.message
        return PeriodicOrbit(success=False, message=raise_msg, Ma=hopf.Ma, cos_psi=hopf.cos_psi,
                             period=hopf.period, sign=1, tau=np.zeros(0), q=np.zeros((0, 4)),
                             q0=hopf.q_eq, multipliers=np.full(4, np.nan),
                             trivial_multiplier=complex("nan"), radial_multiplier=complex("nan"),
                             nontrivial_multipliers=np.full(2, np.nan), stable=False,
                             amplitude=float("nan"), residual=float("nan"), stats={})
    return br.orbits[0]


# ---------------------------------------------------------------------------------------------
# Continuation
# ---------------------------------------------------------------------------------------------

def _freeze_of(parameter):
    if parameter not in _PARAMS:
        raise InputError(f"parameter must be one of {', '.join(_PARAMS)}, got {parameter!r}")
    return {"Ma": "cos_psi", "cos_psi": "Ma", "period": "period"}[parameter]


def _frozen_value(col, z, freeze):
    return float(z[{"period": col.iT, "Ma": col.iMa, "cos_psi": col.icp}[freeze]])


def continue_branch(swimmer: Swimmer | Collocation, start: HopfPoint | PeriodicOrbit, *,
                    parameter: str = "Ma", n_steps: int = 50,
                    h0: float = 1e-2, h_min: float = 1e-5, h_max: float = 0.05,
                    T_max: float | None = None, amplitude_min: float = 2e-3,
                    direction: int = 1, n_intervals: int = DEFAULT_INTERVALS,
                    degree: int = DEFAULT_DEGREE, norm_gain: float = 1.0,
                    progress: Progress | None = None) -> Branch:
    """Pseudo-arclength continuation of a branch of periodic orbits.

    Parameters
    ----------
    swimmer : Swimmer or Collocation
    start : HopfPoint or PeriodicOrbit
        A Hopf point (the branch is born there, first step along the linear orbit) or a
        converged orbit (the first tangent is then computed; ``direction`` orients it by the
        sign of the change of the continuation quantity).
    parameter : {"Ma", "cos_psi", "period"}
        ``"Ma"``: cos psi fixed; ``"cos_psi"``: Ma fixed; ``"period"``: T fixed, Ma and cos psi
        free (the paper's constant-period curves).
    n_steps : int
        Maximum number of orbits.
    h0, h_min, h_max : float
        Initial, smallest and largest step in the ``W`` norm (see :meth:`Collocation.weights`).
    T_max : float, optional
        Stop when the period exceeds it (default 20 times the starting period).
    amplitude_min : float
        After the first steps, stop when the amplitude falls below it (back at a Hopf point).
    direction : {1, -1}
        Orientation of the first tangent when starting from an orbit.
    n_intervals, degree, norm_gain
        The mesh and the norm gain (see :class:`Collocation`).
    progress : symswim.progress.Progress, optional
        Advanced by one per step.

    Returns
    -------
    Branch
        The orbits, the events between them and why the branch stopped.

    Examples
    --------
    Three steps in ``Ma`` from a Hopf point of swimmer A (coarse mesh):

    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> hopf = hopf_points(sw, bounds=boundaries(sw, n_theta=181, n_phi=91))[0]
    >>> br = continue_branch(sw, hopf, n_steps=3, n_intervals=10, degree=3)
    >>> br.message, [round(o.period) for o in br.orbits]
    ('completed 3 steps', [481, 482, 483])
    """
    col = _collocation(swimmer, n_intervals, degree, norm_gain)
    freeze = _freeze_of(parameter)
    t0 = time.perf_counter()
    st = _branch_start(col, start, parameter, freeze, direction)
    z, t, W, sign, fval = st.z, st.t, st.W, st.sign, st.freeze_value
    T_max = 20.0 * st.period if T_max is None else float(T_max)
    h = float(h0)
    orbits, events = [], []
    rejected = 0
    message = f"completed {n_steps} steps"
    success = True
    step_times = []
    while len(orbits) < n_steps:
        ts = time.perf_counter()
        step = _arclength_step(col, z, t, h, W, sign, freeze, fval, first=not orbits)
        if step is None:
            rejected += 1
            h *= 0.5
            if h < h_min:
                message = (f"step size underflow after {len(orbits)} orbits; the mesh cannot "
                           "resolve the orbit or the branch turns sharply")
                success = bool(orbits)
                break
            continue
        z, t, orb, iters = step
        step_times.append(time.perf_counter() - ts)
        if orbits:
            ev = _event(orbits[-1], orb)
            if ev:
                events.append({"kind": ev, "index": len(orbits)})
        orbits.append(orb)
        if progress is not None:
            progress.advance(1)
        if iters <= 4:
            h = min(h * 1.3, h_max)
        stop = _branch_stop(orbits, T_max, amplitude_min)
        if stop:
            message = stop
            break
    secs = time.perf_counter() - t0
    stats = {"steps": len(orbits), "rejected": rejected, "seconds": secs,
             "seconds_per_step": secs / max(len(orbits), 1),
             "seconds_per_accepted_step": float(np.mean(step_times)) if step_times else
             float("nan")}
    if not orbits:
        success = False
    return Branch(success=success, message=message, parameter=parameter, orbits=tuple(orbits),
                  events=tuple(events), start=start, stats=stats)


@dataclasses.dataclass(frozen=True, eq=False)
class _BranchStart:
    """First point, unit tangent (``W`` norm), weights, sign of the boundary condition, value
    of the frozen quantity and period of a branch."""

    z: np.ndarray
    t: np.ndarray
    W: np.ndarray
    sign: int
    freeze_value: float
    period: float


def _branch_start(col, start, parameter, freeze, direction) -> _BranchStart:
    """Start of a branch at a Hopf point (along the linear orbit) or at a converged orbit
    (tangent oriented by ``direction`` times the change of the continuation quantity)."""
    if isinstance(start, HopfPoint):
        z, t, W = _hopf_tangent(col, start)
        return _BranchStart(z=z, t=t, W=W, sign=1, freeze_value=_frozen_value(col, z, freeze),
                            period=start.period)
    if not isinstance(start, PeriodicOrbit):
        raise InputError("start must be a HopfPoint or a PeriodicOrbit")
    if not start.success:
        raise InputError("cannot continue from an unconverged orbit")
    if start.q.shape[0] != col.M:
        raise InputError("the orbit was computed with another mesh")
    z = col.pack(start.q, start.period, start.Ma, start.cos_psi)
    W = col.weights(start.period)
    fval = _frozen_value(col, z, freeze)
    idx = {"Ma": col.iMa, "cos_psi": col.icp, "period": col.iMa}[parameter]
    guess = np.zeros(col.nz)
    guess[idx] = 1.0 / W[idx] ** 2 * direction
    p = col.params(sign=start.sign, freeze=freeze, freeze_value=fval, ref_z=z, z_pred=z,
                   arc_w=W**2 * guess)
    t = col.tangent(z, p)
    return _BranchStart(z=z, t=t / np.linalg.norm(W * t), W=W, sign=start.sign,
                        freeze_value=fval, period=start.period)


def _arclength_step(col, z, t, h, W, sign, freeze, fval, *, first):
    """One predictor-corrector step of length ``h``: ``(z, t, orbit, iterations)`` of the new
    point, or None if the corrector failed or jumped far from the predictor (branch
    hopping; not checked on the first step, which leaves a Hopf point)."""
    z_pred = z + h * t
    p = col.params(sign=sign, freeze=freeze, freeze_value=fval, ref_z=z_pred, z_pred=z_pred,
                   arc_w=W**2 * t)
    z_new, ok, iters, res = col.correct(z_pred, p)
    if not ok or (not first and np.linalg.norm(W * (z_new - z_pred)) > 0.5 * h + 1e-12):
        return None
    t_new = col.tangent(z_new, p)
    t_new /= np.linalg.norm(W * t_new)
    return z_new, t_new, col.orbit(z_new, sign, iterations=iters, residual=res), iters


def _branch_stop(orbits, T_max, amplitude_min) -> str:
    """Why the branch ends at its last orbit ("" if it goes on)."""
    orb = orbits[-1]
    if orb.period > T_max:
        return (f"period grows without bound (T = {orb.period:.4g} > T_max = {T_max:.4g}): the "
                "branch approaches a homoclinic orbit near a fold; stopped")
    if len(orbits) > 3 and orb.amplitude < amplitude_min and orb.amplitude < orbits[-2].amplitude:
        return (f"branch ended at a Hopf point (amplitude {orb.amplitude:.2e} -> 0 at "
                f"Ma = {orb.Ma:.6g}, cos psi = {orb.cos_psi:.6g})")
    if orb.Ma < 0 or abs(orb.cos_psi) > 1 or orb.period <= 0:
        return (f"left the parameter range (Ma = {orb.Ma:.4g}, cos psi = {orb.cos_psi:.4g}, "
                f"T = {orb.period:.4g})")
    return ""


def _event(prev: PeriodicOrbit, cur: PeriodicOrbit):
    a, b = prev.nontrivial_multipliers, cur.nontrivial_multipliers
    real_a = np.all(np.abs(a.imag) < 1e-9 * (1 + np.abs(a)))
    real_b = np.all(np.abs(b.imag) < 1e-9 * (1 + np.abs(b)))
    if real_a and real_b:
        fa, fb = np.prod(a.real - 1), np.prod(b.real - 1)
        if fa * fb < 0:
            return "fold_of_cycles"
        pa, pb = np.prod(a.real + 1), np.prod(b.real + 1)
        if pa * pb < 0:
            return "period_doubling"
    elif (not real_a) and (not real_b):
        if (abs(a[0]) - 1) * (abs(b[0]) - 1) < 0:
            return "neimark_sacker"
    return None


# ---------------------------------------------------------------------------------------------
# Orbits away from Hopf points
# ---------------------------------------------------------------------------------------------

def refine_orbit(swimmer: Swimmer | Collocation, t: ArrayLike, q: ArrayLike, *, Ma: float,
                 cos_psi: float, period: float, sign: int = 1,
                 n_intervals: int = DEFAULT_INTERVALS, degree: int = DEFAULT_DEGREE,
                 norm_gain: float = 1.0) -> PeriodicOrbit:
    """Refine an approximate orbit (samples ``q`` at times ``t`` covering one period from
    ``t[0]``) by collocation at fixed ``(Ma, cos_psi)``; the period is an unknown.

    Parameters
    ----------
    swimmer : Swimmer or Collocation
    t : array_like (K,)
        Sample times (increasing, covering ``[t[0], t[0] + period]``).
    q : array_like (K, 4)
        Quaternion samples.
    Ma, cos_psi : float
        The parameters (fixed).
    period : float
        First guess of the period.
    sign : {1, -1}
        ``q(T) = sign q(0)``.
    n_intervals, degree, norm_gain
        The mesh and the norm gain (see :class:`Collocation`).

    Returns
    -------
    PeriodicOrbit
        ``success`` false with the Newton status if the corrector failed.

    Examples
    --------
    Refining an orbit from its own samples gives it back:

    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> hopf = hopf_points(sw, bounds=boundaries(sw, n_theta=181, n_phi=91))[0]
    >>> o = orbit_near_hopf(sw, hopf, n_intervals=10, degree=3)
    >>> r = refine_orbit(sw, o.tau * o.period, o.q, Ma=o.Ma, cos_psi=o.cos_psi, period=o.period,
    ...                  n_intervals=10, degree=3)
    >>> r.success, r.message, abs(r.period - o.period) < 1e-6 * o.period
    (True, 'converged', True)
    """
    col = _collocation(swimmer, n_intervals, degree, norm_gain)
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    tt = t[0] + col.tau * period
    nodes = np.column_stack([np.interp(tt, t, q[:, i]) for i in range(4)])
    nodes[-1] = sign * nodes[0]
    z0 = col.pack(nodes, period, Ma, cos_psi)
    sel = np.zeros(col.nz)
    sel[col.icp] = 1.0
    p = col.params(sign=sign, freeze="Ma", freeze_value=Ma, ref_z=z0, z_pred=z0, arc_w=sel)
    z, ok, iters, res = col.correct(z0, p)
    msg = "converged" if ok else (f"collocation Newton failed (residual {res:.2e}, "
                                  f"{col.last_status})")
    return col.orbit(z, sign, success=ok, message=msg, iterations=iters, residual=res)


def orbit_from_simulation(swimmer: Swimmer | Collocation, *, Ma: float, cos_psi: float,
                          q0: ArrayLike | None = None, n: int = 4, seed: int = 0,
                          t_transient: float | None = None, window_periods: float = 3.0,
                          tol: float = 1e-3, n_intervals: int = DEFAULT_INTERVALS,
                          degree: int = DEFAULT_DEGREE, norm_gain: float = 1.0
                          ) -> list[PeriodicOrbit]:
    """Attracting periodic orbits found by simulation, then refined by collocation.

    ``n`` random orientations (or ``q0``, shape (n, 4)) are integrated over ``t_transient``
    (default ``600 / (Ma + sigma1)``, units ``t_c``); each end state is followed over
    ``150 window_periods / (Ma + sigma1)`` more, and the first close return (sign-free
    quaternion distance, local minimum below ``50 tol``) gives the period and ``sign``.
    Trajectories that settle on an equilibrium are skipped. Distinct refined orbits are
    returned (a list of :class:`PeriodicOrbit`).

    Parameters
    ----------
    swimmer : Swimmer or Collocation
    Ma, cos_psi : float
        The parameters.
    q0 : array_like (n, 4), optional
        Starting orientations (default ``n`` random ones from ``seed``).
    n, seed : int
        Number of random starts and their seed.
    t_transient : float, optional
        Integration time before the search for a return.
    window_periods : float
        Length of the search window (see above).
    tol : float
        Scale of the close-return test.
    n_intervals, degree, norm_gain
        The mesh and the norm gain (see :class:`Collocation`).

    Returns
    -------
    list of PeriodicOrbit
        Distinct orbits found (each refined; check ``success``).

    Examples
    --------
    Beyond step-out (``Ma > sigma1``) swimmer A tumbles on an attracting orbit. Not run as a
    doctest: the 12 001-sample high-accuracy integration takes about 15 s.

    >>> from symswim import load_swimmer
    >>> orbits = orbit_from_simulation(load_swimmer("A"), Ma=0.1, cos_psi=0.5, n=1,
    ...                                n_intervals=10, degree=3)  # doctest: +SKIP
    >>> [(o.success, round(o.period, 2), o.stable, o.sign) for o in orbits]  # doctest: +SKIP
    [(True, 64.77, True, -1)]
    """
    col = _collocation(swimmer, n_intervals, degree, norm_gain)
    swimmer = col.swimmer
    rate = Ma + col.sigma1
    t_tr = 600.0 / rate if t_transient is None else float(t_transient)
    q0 = random_quaternions(n, seed=seed) if q0 is None else np.atleast_2d(q0)
    res = integrate(swimmer, q0, Ma=Ma, cos_psi=cos_psi, t_end=t_tr, position=False,
                    rtol=1e-8, atol=1e-11)
    qs = res.q_final
    t_win = 150.0 / rate * window_periods
    t_eval = np.linspace(0, t_win, 12001)
    res2 = integrate(swimmer, qs, Ma=Ma, cos_psi=cos_psi, t_end=t_win, t_eval=t_eval,
                     position=False, rtol=1e-10, atol=1e-12)
    out = []
    for i in range(qs.shape[0]):
        traj = res2.q[i]
        speed = np.linalg.norm(np.asarray(col.dynamics.rhs_numpy(traj[-1][:, None], Ma,
                                                                  cos_psi)))
        if speed < 1e-7:
            continue   # an equilibrium
        dist = quaternion_distance(traj, traj[0])
        k0 = np.flatnonzero(dist > 0.1 * dist.max())
        if k0.size == 0:
            continue
        cand = [k for k in range(k0[0], len(dist) - 1)
                if dist[k] <= dist[k - 1] and dist[k] <= dist[k + 1] and dist[k] < 50 * tol]
        if not cand:
            continue
        k = cand[0]
        T = float(res2.t[k])
        sgn = 1 if np.dot(traj[k], traj[0]) > 0 else -1
        orb = refine_orbit(col, res2.t[: k + 2], traj[: k + 2], Ma=Ma, cos_psi=cos_psi,
                           period=T, sign=sgn)
        if not any(abs(o.period - orb.period) < 1e-6 * orb.period and
                   _same_orbit(o, orb) for o in out):
            out.append(orb)
    return out


def _same_orbit(a: PeriodicOrbit, b: PeriodicOrbit) -> bool:
    d = quaternion_distance(a.q, b.q0)
    return bool(np.min(d) < 0.05)


# ---------------------------------------------------------------------------------------------
# Foils
# ---------------------------------------------------------------------------------------------

def foil(swimmer: Swimmer, curve: int, *, n_points: int = 8, n_steps: int = 60,
         h_max: float = 0.05, T_max_factor: float = 5.0, bounds: Boundaries | None = None,
         chart: Chart | None = None, omega_min: float = 0.0,
         n_intervals: int = DEFAULT_INTERVALS, degree: int = DEFAULT_DEGREE,
         progress: Progress | None = None) -> Foil:
    """The paper's foil of one Hopf curve: from ``n_points`` vertices, the constant-period
    branches (``parameter="period"``).

    Parameters
    ----------
    swimmer : Swimmer
    curve : int
        Index of the Hopf curve.
    n_points : int
        Starting vertices on it (see :func:`hopf_points`).
    n_steps, h_max : int, float
        Steps at most and largest step of each branch (see :func:`continue_branch`).
    T_max_factor : float
        Each branch stops when its period exceeds this multiple of the starting one.
    bounds, chart, omega_min
        As in :func:`hopf_points`.
    n_intervals, degree
        The mesh (see :class:`Collocation`).
    progress : symswim.progress.Progress, optional
        Advanced by one per branch.

    Returns
    -------
    Foil

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.regimes import boundaries
    >>> sw = load_swimmer("A")
    >>> f = foil(sw, 0, n_points=1, n_steps=2, bounds=boundaries(sw, n_theta=181, n_phi=91),
    ...          n_intervals=10, degree=3)
    >>> f.curve, [b.parameter for b in f.branches], [round(o.period) for o in f.orbits]
    (0, ['period'], [481, 481])
    """
    hps = hopf_points(swimmer, per_curve=n_points, curves=[curve], bounds=bounds, chart=chart,
                      omega_min=omega_min)
    branches = []
    for hp in hps:
        br = continue_branch(swimmer, hp, parameter="period", n_steps=n_steps, h_max=h_max,
                             T_max=T_max_factor * hp.period, n_intervals=n_intervals,
                             degree=degree)
        branches.append(br)
        if progress is not None:
            progress.advance(1)
    return Foil(curve=int(curve), hopf=tuple(hps), branches=tuple(branches))

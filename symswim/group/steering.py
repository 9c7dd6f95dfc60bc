"""What both steering formulations share: the problem (targets, start, bounds), its result,
the baselines it is compared with, one swimmer's collocation element in the group's units, the
rate bound that sizes the elements, the Ipopt options and the verification by simulation."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..dynamics import Dynamics
from ..errors import InputError
from ..ocp import CollocationScheme, collocation
from ..ocp import element_function as ocp_element
from .baselines import Baseline, time_allocation
from .members import Group, Member
from .simulation import default_start, simulate_group, start_states

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    #: ``(low, high)`` bounds of a control.
    Bounds = tuple[float, float]

__all__ = ["SteerResult", "SteerProblem", "steer_problem", "steer_baselines",
           "radau_coefficients", "member_rhs", "element_function", "rate_bound", "Verification",
           "verify_control"]


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class SteerResult:
    """Minimum-time steering of the group to separate axial targets.

    Attributes
    ----------
    success : bool
        Ipopt converged and the verification put every swimmer within ``tol``.
    T : float
        Duration (group units ``t_c,0``).
    t : ndarray (K+1,)
        Boundaries of the piecewise-constant control; ``Ma``, ``cos_psi`` (K,) its values
        (``Ma`` the reference's; swimmer ``i`` sees ``r_i Ma``).
    verified : bool
        Independent simulation (:func:`simulate_group`) ends every swimmer within ``tol``.
    x_final : ndarray (n,)
        Simulated end positions (group units ``l_0``).
    x_ocp : ndarray (n,)
        End positions of the OCP's own integration.
    targets, z0, q0 : ndarray
    tol : float
    baselines : dict of Baseline
    baseline_T : float
        The best verified baseline's duration.
    solve_time : float
        Wall-clock seconds of the OCP (Ipopt) solve.
    method : str
        The formulation that produced it (``"collocation"`` or ``"phases"``; set by
        :func:`symswim.group.steer_with`, empty when the function was called directly).

    Examples
    --------
    >>> import numpy as np
    >>> from symswim.group import SteerResult
    >>> r = SteerResult(success=True, message="hand-made", T=40.0, t=np.array([0.0, 40.0]),
    ...                 Ma=np.array([0.02]), cos_psi=np.array([0.0]), verified=True,
    ...                 x_final=np.array([0.1, -0.1]), x_ocp=np.array([0.1, -0.1]),
    ...                 targets=np.zeros(2), z0=np.zeros(2), q0=np.tile([0.0, 0, 0, 1], (2, 1)),
    ...                 tol=0.5, baselines={}, baseline_T=50.0, solve_time=0.0, iterations=0,
    ...                 start=(0.009, 0.0), labels=["A1", "A2"])
    >>> d = r.summary()
    >>> d["T"], d["start_Ma"], d["labels"], d["baselines"]
    (40.0, 0.009, ['A1', 'A2'], {})
    """

    success: bool
    message: str
    T: float
    t: np.ndarray
    Ma: np.ndarray
    cos_psi: np.ndarray
    verified: bool
    x_final: np.ndarray
    x_ocp: np.ndarray
    targets: np.ndarray
    z0: np.ndarray
    q0: np.ndarray
    tol: float
    baselines: dict
    baseline_T: float
    solve_time: float
    iterations: int
    start: tuple
    labels: list
    build_time: float = float("nan")
    n_elements: int = 0
    method: str = ""

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "T": self.T,
                "t": self.t.tolist(), "Ma": self.Ma.tolist(), "cos_psi": self.cos_psi.tolist(),
                "verified": self.verified, "x_final": self.x_final.tolist(),
                "x_ocp": self.x_ocp.tolist(), "targets": self.targets.tolist(),
                "z0": self.z0.tolist(), "q0": self.q0.tolist(), "tol": self.tol,
                "baseline_T": self.baseline_T,
                "baselines": {k: b.as_dict() for k, b in self.baselines.items()},
                "solve_time": self.solve_time, "iterations": self.iterations,
                "build_time": self.build_time, "elements_per_swimmer": self.n_elements,
                "start_Ma": self.start[0], "start_cos_psi": self.start[1],
                "labels": self.labels, "method": self.method}

    def summary(self) -> dict:
        """:meth:`as_dict` with each baseline reduced to ``T``, ``success``, ``message``."""
        out = self.as_dict()
        out["baselines"] = {k: {"T": b.T, "success": b.success, "message": b.message}
                            for k, b in self.baselines.items()}
        return out


def member_rhs(member: Member) -> ca.Function:
    """One swimmer's right-hand side in the group's units: CasADi ``(x[5], Ma, cos_psi) ->
    dx`` with ``x = (q, z)``, ``dq/dt = f(q, r Ma, cos psi) / r`` and ``dz/dt = (lambda / r)
    e3 . M12 (m x B)`` (:mod:`symswim.group`'s scalings).

    Parameters
    ----------
    member : Member

    Returns
    -------
    casadi.Function

    Examples
    --------
    >>> from symswim.group import load_group
    >>> f = member_rhs(load_group("A_pair").members[0])
    >>> f.n_in(), f.size_out(0)
    (3, (5, 1))
    """
    sw = member.swimmer
    sigma1 = float(np.linalg.norm(sw.P, 2))
    dyn = Dynamics(sw, norm_gain=min(1.0, sigma1))
    x = ca.SX.sym("x", 5)
    Ma, cp = ca.SX.sym("Ma"), ca.SX.sym("cp")
    r = member.ratio
    dq = dyn.rhs(x[:4], r * Ma, cp) / r
    dz = member.speed_factor * dyn.lab_velocity(x[:4], cp, 0)[2]
    return ca.Function("group_rhs", [x, Ma, cp], [ca.vertcat(dq, dz)])


def radau_coefficients(degree: int = 3) -> CollocationScheme:
    """The Radau collocation of both steering formulations: the one scheme of
    :func:`symswim.ocp.collocation` (coefficients from CasADi).

    Until issue 26 this returned a tuple ``(tau, C, D)`` computed here (``C`` with a first
    column for ``tau_0``); the scheme's ``C`` has the ``degree`` columns of the collocation
    points only, the ones the equations use.

    Parameters
    ----------
    degree : int
        Number of Radau points.

    Returns
    -------
    symswim.ocp.CollocationScheme
        ``tau`` (``0`` and the points), ``C``, ``D``, ``B``.

    Examples
    --------
    >>> c = radau_coefficients(2)
    >>> np.round(c.tau, 6).tolist(), np.round(c.C, 6).tolist(), np.round(c.D, 6).tolist()
    ([0.0, 0.333333, 1.0], [[-2.0, 2.0], [1.5, -4.5], [0.5, 2.5]], [0.0, 0.0, 1.0])
    """
    return collocation(int(degree), "radau")


def element_function(member: Member, *, degree: int, zs: float) -> ca.Function:
    """One collocation element of one swimmer in the group's units: the shared element of
    :func:`symswim.ocp.element_function` for ``x = (q, z)`` (``z`` scaled by ``zs``) under
    the control ``u = (Ma, cos psi)``: ``(Z (5, d+1), Z_next (5, 1), h, u (2, 1)) ->``
    ``residuals (5 (d+1), 1)`` (the collocation equations, then the continuity).

    Parameters
    ----------
    member : Member
    degree : int
        Radau points per element.
    zs : float
        Scale of the axial position.

    Returns
    -------
    casadi.Function

    Examples
    --------
    >>> from symswim.group import load_group
    >>> el = element_function(load_group("A_pair").members[0], degree=3, zs=2.0)
    >>> el.size_in(0), el.size_out(0)
    ((5, 4), (20, 1))
    """
    return ocp_element(member_rhs(member), radau_coefficients(degree), nx=5, nu=2,
                       scale=[1.0, 1.0, 1.0, 1.0, float(zs)])


def rate_bound(group: Group, Ma_hi: float) -> float:
    """Bound of the orientation rates in the group's time (``(r_i Ma + sigma1_i + k_i)/r_i``,
    ``k_i`` the norm gain)."""
    out = 0.0
    for i, m in enumerate(group.members):
        s1 = group.chart(i).invariants.sigma1
        out = max(out, (m.ratio * Ma_hi + s1 + min(1.0, s1)) / m.ratio)
    return out


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class SteerProblem:
    """The data of one steering problem, checked (group units).

    ``X`` targets, ``q0`` (n, 4) start orientations, ``z0`` start positions, ``start`` the
    start driving, ``Ma_bounds`` / ``cos_psi_bounds`` the control's box, ``tol``.

    Examples
    --------
    >>> from symswim.group import load_group, steer_problem
    >>> p = steer_problem(load_group("A_pair"), [5.0, -5.0])
    >>> p.X.tolist(), p.q0.shape, p.tol
    ([5.0, -5.0], (2, 4), 0.5)
    """

    X: np.ndarray
    q0: np.ndarray
    z0: np.ndarray
    start: tuple
    Ma_bounds: tuple
    cos_psi_bounds: tuple
    tol: float


def steer_problem(group: Group, targets: ArrayLike, *, q0: ArrayLike | None = None,
                  z0: ArrayLike | None = None, start: Bounds | None = None, tol: float = 0.5,
                  Ma_bounds: Bounds | None = None,
                  cos_psi_bounds: Bounds = (-1.0, 1.0)) -> SteerProblem:
    """Check the inputs of a steering problem and fill in the defaults (start orientations
    from :func:`start_states` at :func:`default_start`, positions 0, ``Ma`` up to the
    largest ``sigma1_i / r_i``).

    Parameters
    ----------
    group : Group
    targets : sequence of float
        One axial target per swimmer (``l_0``).
    q0, z0, start, tol, Ma_bounds, cos_psi_bounds
        As in :func:`steer`.

    Returns
    -------
    SteerProblem

    Raises
    ------
    symswim.errors.InputError
        Wrong number of targets, ``tol <= 0``, every target already within ``tol``, a bad
        start driving or bounds, or no stable start equilibrium.

    Examples
    --------
    >>> from symswim.group import load_group
    >>> g = load_group("A_pair")
    >>> p = steer_problem(g, [5.0, -5.0])
    >>> p.X.tolist(), round(p.start[0], 6), p.start[1], np.round(p.Ma_bounds, 6).tolist()
    ([5.0, -5.0], 0.009097, 0.0, [0.0, 0.033304])
    >>> steer_problem(g, [5.0, -5.0], tol=0.0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: --tol must be > 0, got 0.0
    >>> steer_problem(g, [0.1, -0.1])
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: every target is within --tol of its start: nothing to steer
    >>> steer_problem(g, [5.0, -5.0], Ma_bounds=(0.03, 0.01))
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: bounds must be increasing, Ma >= 0 and cos psi in [-1, 1]
    """
    n = len(group)
    X = np.asarray(targets, dtype=float).reshape(-1)
    if X.size != n or not np.all(np.isfinite(X)):
        raise InputError(f"--targets must be {n} finite numbers (one per swimmer)")
    if not (tol > 0 and math.isfinite(tol)):
        raise InputError(f"--tol must be > 0, got {tol}")
    start = default_start(group) if start is None else (float(start[0]), float(start[1]))
    if not (start[0] > 0 and -1 < start[1] < 1):
        raise InputError("the start driving needs Ma > 0 and -1 < cos psi < 1")
    q0 = start_states(group, Ma=start[0], cos_psi=start[1]) if q0 is None else np.asarray(
        q0, dtype=float).reshape(n, 4)
    z0 = np.zeros(n) if z0 is None else np.asarray(z0, dtype=float).reshape(n)
    if np.all(np.abs(X - z0) <= tol):
        raise InputError("every target is within --tol of its start: nothing to steer")
    lo, hi = (0.0, float(group.sigma1_ref().max())) if Ma_bounds is None else map(float,
                                                                                Ma_bounds)
    clo, chi = map(float, cos_psi_bounds)
    if not (0 <= lo < hi) or not (-1 <= clo < chi <= 1):
        raise InputError("bounds must be increasing, Ma >= 0 and cos psi in [-1, 1]")
    return SteerProblem(X=X, q0=q0, z0=z0, start=start, Ma_bounds=(lo, hi),
                        cos_psi_bounds=(clo, chi), tol=float(tol))


def steer_baselines(group: Group, prob: SteerProblem,
                    kinds: Sequence[str] = ("stepout", "selective")) -> dict[str, Baseline]:
    """The time-allocation baselines (:func:`time_allocation`) of a steering problem.

    Parameters
    ----------
    group : Group
    prob : SteerProblem
    kinds : sequence of {"stepout", "selective"}

    Returns
    -------
    dict of Baseline
        One per kind.

    Notes
    -----
    Each baseline takes seconds (:func:`time_allocation`); with no kind the dict is empty.

    Examples
    --------
    >>> from symswim.group import load_group
    >>> g = load_group("A_pair")
    >>> steer_baselines(g, steer_problem(g, [2.0, -2.0]), kinds=())
    {}
    """
    return {kind: time_allocation(group, prob.X, prob.q0, kind=kind, z0=prob.z0, tol=prob.tol,
                                  Ma_bounds=prob.Ma_bounds, cos_psi_bounds=prob.cos_psi_bounds)
            for kind in kinds}


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Verification:
    """A steering control simulated independently (:func:`verify_control`).

    Attributes
    ----------
    success : bool
        The simulation ran to the end and put every swimmer within ``tol`` of its target.
    message : str
    x_final : ndarray (n,)
        Simulated end positions (``l_0``).
    error : float
        The largest ``|x_final_i - X_i|``.

    Examples
    --------
    >>> v = Verification(success=True, message="hand-made", x_final=np.zeros(2), error=0.1)
    >>> v.as_dict()
    {'success': True, 'message': 'hand-made', 'x_final': [0.0, 0.0], 'error': 0.1}
    """

    success: bool
    message: str
    x_final: np.ndarray
    error: float

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message,
                "x_final": self.x_final.tolist(), "error": self.error}


def verify_control(group: Group, prob: SteerProblem, t: ArrayLike, Ma: ArrayLike,
                   cos_psi: ArrayLike) -> Verification:
    """Simulate the control ``(t, Ma, cos_psi)`` from the problem's start with
    :func:`simulate_group` (adaptive Dormand–Prince, ``rtol = 1e-10``), sharing no code with
    the OCPs' collocation, and check every swimmer against its target.

    Parameters
    ----------
    group : Group
    prob : SteerProblem
    t, Ma, cos_psi : arrays
        The piecewise-constant control (as :func:`simulate_group`).

    Returns
    -------
    Verification

    Examples
    --------
    >>> from symswim.group import load_group
    >>> g = load_group("A_pair")
    >>> prob = steer_problem(g, [2.0, -2.0])
    >>> v = verify_control(g, prob, [0.0, 100.0], [0.02], [0.0])
    >>> v.success, round(v.error, 3)
    (False, 1.969)
    """
    ver = simulate_group(group, t, Ma, cos_psi, prob.q0, z0=prob.z0, t_eval=np.asarray(t)[-1:],
                         rtol=1e-10, atol=1e-12)
    err = float(np.max(np.abs(ver.z_final - prob.X)))
    ok = bool(ver.success and err <= prob.tol)
    msg = (f"every swimmer within {prob.tol:g} of its target" if ok else
           "the simulation stopped early" if not ver.success else
           f"misses a target by {err:.3g} (tol {prob.tol:g})")
    return Verification(success=ok, message=msg, x_final=ver.z_final, error=err)



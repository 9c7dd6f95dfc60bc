"""Design problems solved with Ipopt: fastest stable driving, optimal magnetisation, and the
joint design of driving and magnetisation with a stability margin.

Conventions (body frame, the paper's scaling; see :mod:`symswim.chart`):

* ``v_ax = Ma e3 . Ch e3 = e3 . M12 (m x B)`` is the axial velocity (units ``m B/(eta l^2)``),
  its sign fixed by the lab axis ``e3`` of the field's rotation.
* A relative equilibrium is *stable with margin* ``delta >= 0`` when every eigenvalue of
  ``A = P [B]x - Ma [e3]x`` has real part ``<= -delta`` (units of the scaled time ``1/t_c``).
  As a smooth constraint: the shifted polynomial
  ``det(sI - A - delta I) = s^3 + b2 s^2 + b1 s + b0`` with ``b2 = a2 - 3 delta``,
  ``b1 = a1 - 2 a2 delta + 3 delta^2``, ``b0 = a0 - a1 delta + a2 delta^2 - delta^3`` satisfies
  the closed Routh–Hurwitz conditions ``b2 >= 0``, ``b0 >= 0``, ``b2 b1 - b0 >= 0`` (CasADi's
  symbolic ``eig`` fails on complex pairs, the Hopf case). Every optimum is checked again with
  numpy eigenvalues and the six original equilibrium equations.

Problems
--------
:func:`optimal_driving`
    Fixed swimmer and magnetisation: maximise ``v_ax`` (or ``-v_ax``, or ``|v_ax|``) over the
    chart ``(theta, phi)`` subject to the margin, optional bounds on ``Ma`` and ``cos psi`` or a
    fixed ``cos psi`` (an equality constraint). Multi-start Ipopt from the best points of a
    dense grid search of the same problem plus seeded random points; the result lists every
    distinct local optimum and the grid's best value, and is never worse than the grid.
:func:`optimal_magnetisation`
    The paper's section 3.8: ``n*`` maximising ``f(n) = |n . M22 M12 n| / |M22 n|``, the upper
    bound ``v_ax* = f(n*)``, the circle ``m ⟂ n*`` of magnetisations reaching it with
    ``B = n* x m``, ``e3 = M22 n*/|M22 n*|``, ``Ma* = |M22 n*|``, and the points of that
    circle where ``A`` has a purely imaginary pair (Hopf).
:func:`optimal_design`
    Maximise ``v_ax`` over ``(m, B, e3, Ma)`` with the implicit equilibrium equations
    ``Ma e3 = M22 (m x B)``, ``|m| = |B| = |e3| = 1`` (the chart depends on ``m`` and cannot
    be used) and the margin; :func:`pareto` traces ``v_ax*(delta)``.
:func:`level_set`, :func:`vax_curves`
    The curves ``v_ax(Ma)`` at fixed ``cos psi``, traced exactly along the level set of
    ``cos psi`` in the chart (closed form in ``phi`` for each ``theta``).
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Sequence
from typing import NamedTuple

import casadi as ca
import numpy as np

from .bound import speed_bound
from .cache import ObjectCache
from .chart import N_CHART_PARAMETERS, Chart, ParametricChart, as_chart, parametric_functions
from .equilibria import Equilibrium, check_equilibrium, equilibria_at, equilibrium_from_vectors
from .errors import InputError
from .invariants import invariants
from .kinematics import hat
from .nlp import ipopt_options
from .progress import scaled
from .stability import charpoly_coefficients, shifted_routh, stability_margin, stability_matrix
from .swimmer import Swimmer

__all__ = [
    "DrivingProblem", "Optimum", "GridSearch", "DrivingResult", "optimal_driving", "grid_search",
    "MagnetisationCandidate", "MagnetisationResult", "optimal_magnetisation",
    "DesignOptimum", "DesignResult", "optimal_design", "pareto",
    "PsiComparison", "compare_psi", "level_set", "VaxCurve", "vax_curves",
    "shifted_routh", "IPOPT_OPTIONS", "parametric_driving_solver", "driving_solver",
]

#: Margins below this size are round-off (grid_search counts such marginal points as feasible).
ROUNDOFF_MARGIN = 1e-12

#: Quiet Ipopt (bundled with CasADi) with tight tolerances on scaled quantities: the
#: ``"driving"`` preset of :mod:`symswim.nlp` (kept under this name, it is public).
IPOPT_OPTIONS = ipopt_options("driving")
#: Tolerance of the eigenvalue check of a margin, relative to the scale ``|A| ~ sigma1``.
MARGIN_TOL = 1e-6
#: Largest residual of the six equilibrium equations accepted in the check.
RESIDUAL_TOL = 1e-9


# ----------------------------------------------------------------------------------------
# shared helpers
# ----------------------------------------------------------------------------------------
def _wrap(theta):
    t = np.mod(np.asarray(theta, dtype=float) + math.pi, 2 * math.pi) - math.pi
    return np.where(t <= -math.pi, t + 2 * math.pi, t)


def _status(solver):
    st = solver.stats()
    return bool(st.get("success", False)), str(st.get("return_status", "unknown")), \
        int(st.get("iter_count", -1))


# ----------------------------------------------------------------------------------------
# optimal driving at fixed magnetisation
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class DrivingProblem:
    """Optimal driving of one swimmer: what is maximised and under which constraints.

    Attributes
    ----------
    margin : float
        Stability margin ``delta >= 0``: every eigenvalue of ``A`` must have real part
        ``<= -delta`` (units ``1/t_c``).
    cos_psi : float or None
        Fixed ``cos psi`` (e.g. ``0`` for ``psi = pi/2``); ``None`` leaves psi free.
    cos_psi_bounds : (float, float)
        Bounds on ``cos psi`` when it is free.
    Ma_bounds : (float, float)
        Bounds on the Mason number (e.g. a coil's limit as the upper one).
    sign : int
        ``+1`` maximise ``v_ax``, ``-1`` minimise it (fastest along ``-e3``), ``0`` maximise
        ``|v_ax|`` (both are solved, the better is reported).

    Examples
    --------
    >>> p = DrivingProblem(margin=1e-3, cos_psi=0.0)
    >>> p.margin, p.cos_psi_bounds, p.Ma_bounds, p.sign
    (0.001, (-1.0, 1.0), (0.0, inf), 0)
    """

    margin: float = 0.0
    cos_psi: float | None = None
    cos_psi_bounds: tuple = (-1.0, 1.0)
    Ma_bounds: tuple = (0.0, math.inf)
    sign: int = 0

    def __post_init__(self):
        if not (math.isfinite(self.margin) and self.margin >= 0):
            raise InputError(f"the margin must be a finite number >= 0, got {self.margin}")
        if self.cos_psi is not None and not (-1.0 <= self.cos_psi <= 1.0):
            raise InputError(f"cos psi must be in [-1, 1], got {self.cos_psi}")
        lo, hi = (float(x) for x in self.cos_psi_bounds)
        if not (-1.0 <= lo <= hi <= 1.0):
            raise InputError(f"cos psi bounds must satisfy -1 <= lo <= hi <= 1, got {lo}, {hi}")
        mlo, mhi = (float(x) for x in self.Ma_bounds)
        if not (0.0 <= mlo <= mhi) or math.isnan(mhi):
            raise InputError(f"Ma bounds must satisfy 0 <= lo <= hi, got {mlo}, {mhi}")
        if self.sign not in (-1, 0, 1):
            raise InputError(f"sign must be -1, 0 or +1, got {self.sign}")
        object.__setattr__(self, "cos_psi_bounds", (lo, hi))
        object.__setattr__(self, "Ma_bounds", (mlo, mhi))

    @property
    def psi_bounds_effective(self):
        if self.cos_psi is not None:
            return (self.cos_psi, self.cos_psi)
        return self.cos_psi_bounds

    def as_dict(self):
        return {"margin": self.margin, "cos_psi": self.cos_psi,
                "cos_psi_bounds": list(self.cos_psi_bounds), "Ma_bounds": list(self.Ma_bounds),
                "sign": self.sign}


class _AtEquilibrium:
    """The driving and the state of an optimum, read through to its ``equilibrium``."""

    Ma = property(lambda self: self.equilibrium.Ma, doc="Mason number of the driving.")
    cos_psi = property(lambda self: self.equilibrium.cos_psi, doc="cos psi of the driving.")
    e3 = property(lambda self: self.equilibrium.e3, doc="Body-frame lab axis.")
    B = property(lambda self: self.equilibrium.B, doc="Body-frame field direction.")
    v_ax = property(lambda self: self.equilibrium.v_ax, doc="Axial velocity.")
    eigenvalues = property(lambda self: self.equilibrium.eigenvalues,
                           doc="Eigenvalues of A, sorted by real part.")


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Optimum(_AtEquilibrium):
    """One verified local optimum of the driving problem: the relative equilibrium it sits
    on, and how it was found.

    Attributes
    ----------
    equilibrium : Equilibrium
        The equilibrium at the optimum (``theta`` wrapped to ``(-pi, pi]``; its ``residual``
        is the verification's, below). Its fields are also readable on the optimum itself:
        ``theta``, ``phi``, ``Ma``, ``cos_psi``, ``e3``, ``B``, ``v_ax``, ``eigenvalues``.
    margin_achieved : float
        ``-max Re(eigenvalues)`` of numpy's eigenvalues of ``A``.
    residual : float
        Largest residual of the six equilibrium equations (numpy) and of the chart's.
    sign : int
        The sign of ``v_ax`` that was maximised.
    status : str
        Ipopt's return status (``"grid"`` for a grid point kept because no solve beat it).
    iterations : int
        Ipopt iterations.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> o = optimal_driving(load_swimmer("A"), cos_psi=0.0, n_random=1).best
    >>> o.Ma == o.equilibrium.Ma, round(o.margin_achieved, 6), o.status
    (True, 0.001288, 'Solve_Succeeded')
    """

    equilibrium: Equilibrium
    margin_achieved: float
    residual: float
    sign: int
    status: str
    iterations: int

    theta = property(lambda self: self.equilibrium.theta, doc="Chart coordinate theta.")
    phi = property(lambda self: self.equilibrium.phi, doc="Chart coordinate phi.")

    def as_dict(self) -> dict:
        return {"theta": self.theta, "phi": self.phi, "Ma": self.Ma, "cos_psi": self.cos_psi,
                "psi": math.acos(max(-1.0, min(1.0, self.cos_psi))),
                "e3": self.e3.tolist(), "B": self.B.tolist(), "v_ax": self.v_ax,
                "eigenvalues_real": self.eigenvalues.real.tolist(),
                "eigenvalues_imag": self.eigenvalues.imag.tolist(),
                "margin_achieved": self.margin_achieved, "residual": self.residual,
                "sign": self.sign, "status": self.status, "iterations": self.iterations}


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class DrivingResult:
    """Result of :func:`optimal_driving`.

    Attributes
    ----------
    success : bool
        A verified optimum exists (converged Ipopt solve, residual and margin checked with
        numpy).
    message : str
        Human-readable outcome; on failure the solvers' statuses.
    stats : dict
        ``solves``, ``converged``, ``iterations`` (total), ``seconds``, ``grid_points``,
        ``statuses`` (count per Ipopt status).
    problem : DrivingProblem
    swimmer : Swimmer
        The swimmer (its name is the JSON key ``swimmer``); ``magnetisation`` its unit
        magnetisation.
    magnetisation : ndarray (3,)
    best : Optimum or None
        The best optimum (largest ``sign v_ax``, or ``|v_ax|`` for ``sign = 0``).
    optima : tuple of Optimum
        Every distinct verified local optimum, best first.
    grid_v_ax : float
        Best objective value (signed ``v_ax`` of the best grid point) of the grid search of
        the same problem, NaN if the grid has no feasible point.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> res = optimal_driving(load_swimmer("A"), cos_psi=0.0, n_random=1)
    >>> res.swimmer.name, res.as_dict()["swimmer"], len(res.optima) >= 1
    ('A', 'A', True)
    """

    success: bool
    message: str
    stats: dict
    problem: DrivingProblem
    swimmer: Swimmer
    magnetisation: np.ndarray
    best: Optimum | None
    optima: tuple
    grid_v_ax: float

    def as_dict(self) -> dict:
        d = {"success": self.success, "message": self.message, "swimmer": self.swimmer.name,
             "magnetisation": self.magnetisation.tolist(), "margin": self.problem.margin,
             "problem": self.problem.as_dict(), "grid_v_ax": self.grid_v_ax,
             "stats": self.stats}
        if self.best is not None:
            d.update(self.best.as_dict())
        d["optima"] = [o.as_dict() for o in self.optima]
        return d


_SOLVERS = ObjectCache()


def driving_solver(chart: Chart, *, per_Ma: bool = False):
    """The Ipopt solver of the fastest stable driving on ``chart`` (cached per chart): the
    NLP of :func:`optimal_driving`, maximising ``sign v_ax`` or, with ``per_Ma``, ``sign v_ax
    / Ma`` (the pitch, for rigs whose frequency binds, :func:`symswim.lab.fastest_driving`);
    parameters ``p = (delta, sign, v_scale)``, variables ``x = (theta, phi)``.

    ``g = (b2/s, b0/s^3, (b2 b1 - b0)/s^3, Ma, cos psi)`` with ``s = sigma1`` the scale of
    ``A``; the bounds on ``g`` carry the margin (lower bounds 0) and the bounds on ``Ma`` and
    ``cos psi`` (equal bounds for a fixed ``cos psi``). For a
    :class:`~symswim.chart.ParametricChart` the per-process solver of
    :func:`parametric_driving_solver` with the chart's numbers appended to ``p``.

    Examples
    --------
    >>> from symswim import Chart, load_swimmer
    >>> chart = Chart(load_swimmer("A"))
    >>> s = driving_solver(chart, per_Ma=True)
    >>> s.size_in("x0"), s.size_out("g"), s is driving_solver(chart, per_Ma=True)
    ((2, 1), (5, 1), True)
    """
    if isinstance(chart, ParametricChart):
        return _BoundSolver(parametric_driving_solver(per_Ma=per_Ma), chart.parameters)
    name = "pitch" if per_Ma else "driving"
    return _SOLVERS.get(chart, name,
                        lambda: _build_driving_solver(chart, per_Ma=per_Ma, name=name))


def _driving_nlp(chart_fn, stability_fn, velocity_fn, s, x, p, *, per_Ma: bool = False):
    """Objective and constraints of the driving NLP from the chart Functions (called on
    ``x``); ``p = (delta, sign, scale)``, ``s`` the scale of ``A``."""
    Ma, cp, _, _ = chart_fn(x[0], x[1])
    _, a2, a1, a0 = stability_fn(x[0], x[1])
    v_ax = velocity_fn(x[0], x[1])[0]
    r2, r0, r1 = shifted_routh(a2, a1, a0, p[0])
    g = ca.vertcat(r2 / s, r0 / s**3, r1 / s**3, Ma, cp)
    obj = v_ax / Ma if per_Ma else v_ax
    return -p[1] * obj / p[2], g


def _build_driving_solver(chart: Chart, *, per_Ma: bool = False, name: str = "driving"):
    """The chart NLP of the driving problems: maximise ``sign v_ax`` (or ``sign v_ax / Ma``,
    the pitch per turn, with ``per_Ma``) subject to the shifted Routh margin and bounds on
    ``Ma``, ``cos psi``; ``p = (delta, sign, scale)``."""
    x = ca.SX.sym("x", 2)
    p = ca.SX.sym("p", 3)
    f, g = _driving_nlp(chart.chart, chart.stability, chart.velocity, chart.invariants.sigma1,
                        x, p, per_Ma=per_Ma)
    return ca.nlpsol(name, "ipopt", {"x": x, "p": p, "f": f, "g": g}, IPOPT_OPTIONS)


_PARAMETRIC_SOLVERS: dict = {}
_PARAMETRIC_LOCK = threading.Lock()


def parametric_driving_solver(*, per_Ma: bool = False) -> ca.Function:
    """The driving NLP of :func:`_build_driving_solver` with the chart as a parameter: ``p =
    (delta, sign, scale, c)`` with ``c`` the 38 numbers of
    :func:`symswim.chart.chart_parameters`. Built once per process on first use (module
    state, never pickled); every :class:`~symswim.chart.ParametricChart` of that process uses
    it, through :class:`_BoundSolver` (which serialises the solves of concurrent threads).

    Parameters
    ----------
    per_Ma : bool
        The variant whose objective is ``v_ax`` per unit ``Ma`` (as ``_build_driving_solver``).

    Returns
    -------
    casadi.Function
        The Ipopt solver (``x = (theta, phi)``, ``p`` of length 41); the same object on every
        call with the same ``per_Ma``.

    Examples
    --------
    >>> s = parametric_driving_solver()
    >>> s.name(), s.size_in("p"), s is parametric_driving_solver()
    ('driving_parametric', (41, 1), True)
    """
    key = "per_Ma" if per_Ma else "driving"
    with _PARAMETRIC_LOCK:
        solver = _PARAMETRIC_SOLVERS.get(key)
        if solver is None:
            fam = parametric_functions()
            x = ca.SX.sym("x", 2)
            p = ca.SX.sym("p", 3 + N_CHART_PARAMETERS)
            c = p[3:]

            def bound(fn):
                return lambda *a: fn(*a, c)
            f, g = _driving_nlp(bound(fam["chart"]), bound(fam["stability"]),
                                bound(fam["velocity"]), c[0], x, p, per_Ma=per_Ma)
            solver = _PARAMETRIC_SOLVERS[key] = ca.nlpsol(
                f"{key}_parametric", "ipopt", {"x": x, "p": p, "f": f, "g": g}, IPOPT_OPTIONS)
    return solver


class _BoundSolver:
    """The per-process parametric solver with one chart's numbers appended to the parameter
    ``p`` of every call; ``stats()`` are those of this object's last solve (the shared solver
    is locked for the solve and the copy of its statistics)."""

    def __init__(self, solver, params):
        self.solver, self.params = solver, [float(v) for v in params]
        self._stats: dict = {}

    def __call__(self, *, p, **kw):
        with _PARAMETRIC_LOCK:
            sol = self.solver(p=[float(v) for v in p] + self.params, **kw)
            self._stats = self.solver.stats()
        return sol

    def stats(self):
        return self._stats


def _grid_points(chart: Chart, problem: DrivingProblem, n_theta: int, n_phi: int):
    """Chart points of the grid search: a (theta, phi) grid, or for a fixed ``cos psi`` the
    exact level set sampled at ``n_theta * 8`` values of theta."""
    if problem.cos_psi is None:
        th = np.linspace(-math.pi, math.pi, n_theta, endpoint=False) + math.pi / n_theta
        ph = np.linspace(0.0, math.pi, n_phi)
        T, F = np.meshgrid(th, ph, indexing="ij")
        return T.reshape(-1), F.reshape(-1)
    th = np.linspace(-math.pi, math.pi, 8 * n_theta, endpoint=False)
    phi = level_set(chart, problem.cos_psi, th)
    T = np.repeat(th[:, None], 2, axis=1)
    ok = np.isfinite(phi)
    return T[ok], phi[ok]


class GridSearch(NamedTuple):
    """The grid points of :func:`grid_search` (a tuple: ``th, ph, v, ok = grid_search(...)``).

    Examples
    --------
    >>> GridSearch(np.zeros(1), np.zeros(1), np.ones(1), np.ones(1, bool)).v_ax.tolist()
    [1.0]
    """

    theta: np.ndarray
    phi: np.ndarray
    v_ax: np.ndarray
    feasible: np.ndarray


def grid_search(chart: Chart, problem: DrivingProblem, *, n_theta: int = 361,
                n_phi: int = 181) -> GridSearch:
    """Dense grid search of the driving problem (also the multi-start's seed points).

    Returns ``(theta, phi, v_ax, feasible)`` over the grid points: the (theta, phi) grid
    (``n_theta x n_phi``), or for a fixed ``cos psi`` the exact level set of ``cos psi`` at
    ``8 n_theta`` values of theta. Feasibility: numpy eigenvalues with real part
    ``<= -margin``, and the bounds on ``Ma`` and ``cos psi``.

    Parameters
    ----------
    chart : Chart
    problem : DrivingProblem
        Margin, bounds and (optionally) the fixed ``cos psi``.
    n_theta, n_phi : int
        Grid resolution.

    Returns
    -------
    theta, phi, v_ax : ndarray
    feasible : ndarray of bool

    Examples
    --------
    >>> from symswim import Chart, load_swimmer
    >>> chart = Chart(load_swimmer("A"))
    >>> th, ph, v, ok = grid_search(chart, DrivingProblem(), n_theta=61, n_phi=31)
    >>> th.shape, int(ok.sum()), round(float(v[ok].max()) * 1e4, 3)
    ((1891,), 503, 9.626)
    """
    th, ph, Ma, cp, margin, v = _grid_values(chart, problem, n_theta, n_phi)
    if th.size == 0:
        return GridSearch(th, ph, th.copy(), np.zeros(0, bool))
    lo, hi = problem.psi_bounds_effective
    tol = 1e-9
    # The marginal points of the grid (a zero eigenvalue, e.g. where Ma = 0) have a margin of
    # round-off size and either sign, which depends on the LAPACK build: they count as
    # feasible ("real part <= -margin") up to ROUNDOFF_MARGIN, not by the sign of the noise.
    feas = ((margin >= problem.margin - ROUNDOFF_MARGIN)
            & (Ma >= problem.Ma_bounds[0])
            & (Ma <= problem.Ma_bounds[1]) & (cp >= lo - tol) & (cp <= hi + tol))
    return GridSearch(th, ph, v, feas)


#: The grid values of :func:`grid_search` per chart and ``(cos psi or None, n_theta, n_phi)``:
#: what the grid costs (the chart's functions and 3x3 eigenvalues at 65341 points, 0.2 s)
#: does not depend on the sign, the margin or the bounds, so both signs and every margin of
#: a comparison (compare_psi: 4 searches per swimmer) share one evaluation. A few charts only:
#: an entry of the default grid holds 3 MB, and a sweep makes a chart per design.
_GRIDS = ObjectCache(max_objects=4)


def _grid_values(chart: Chart, problem: DrivingProblem, n_theta: int, n_phi: int) -> tuple:
    """``(theta, phi, Ma, cos_psi, margin, v_ax)`` at the grid points (read-only arrays)."""
    def build():
        th, ph = _grid_points(chart, problem, n_theta, n_phi)
        if th.size == 0:
            return (th, ph) + (th.copy(),) * 4
        Ma, cp, _, _ = chart.evaluate("chart", th, ph)
        margin = stability_margin(chart.evaluate("stability", th, ph)[0])
        out = (th, ph, Ma, cp, margin, chart.evaluate("velocity", th, ph)[0])
        for a in out:
            a.flags.writeable = False
        return out

    key = (None if problem.cos_psi is None else float(problem.cos_psi), int(n_theta), int(n_phi))
    return _GRIDS.get(chart, key, build)


def _verify_point(chart: Chart, theta, phi, problem: DrivingProblem, sign, status, iters):
    eq = equilibria_at(chart, [float(_wrap(theta))], [float(phi)])[0]
    Ma, cp, e3, B = eq.Ma, eq.cos_psi, eq.e3, eq.B
    res, ev = check_equilibrium(chart.swimmer.M22, chart.swimmer.magnetisation, Ma, cp, e3, B)
    r_chart = float(np.max(np.abs(np.asarray(chart.residual(Ma, cp, e3, B)))))
    res = max(res, r_chart)
    s = chart.invariants.sigma1
    margin = float(-ev.real.max())
    lo, hi = problem.psi_bounds_effective
    ok = (res <= RESIDUAL_TOL and margin >= problem.margin - MARGIN_TOL * s
          and problem.Ma_bounds[0] - 1e-9 <= Ma <= problem.Ma_bounds[1] + 1e-9
          and lo - 1e-8 <= cp <= hi + 1e-8)
    opt = Optimum(equilibrium=dataclasses.replace(eq, eigenvalues=ev, residual=res),
                  margin_achieved=margin, residual=res, sign=int(sign), status=status,
                  iterations=int(iters))
    return ok, opt


def _distinct(optima, key, scale, *, same=1e-5):
    """Distinct optima, best first (``key`` larger is better)."""
    out = []
    for o in sorted(optima, key=key, reverse=True):
        if all(abs(key(o) - key(q)) > same * scale or _far(o, q) for q in out):
            out.append(o)
    return tuple(out)


def _far(o, q, tol=1e-4):
    if isinstance(o, Optimum):
        return abs(float(_wrap(o.theta - q.theta))) + abs(o.phi - q.phi) > tol
    d = min(np.linalg.norm(o.magnetisation - q.magnetisation),
            np.linalg.norm(o.magnetisation + q.magnetisation))
    return d + abs(o.cos_psi - q.cos_psi) > tol



#: Margins added (relative to ``sigma1``) when a converged point fails the eigenvalue check,
#: e.g. at a Bogdanov–Takens corner (double zero eigenvalue) where eigenvalues move like the
#: square root of the constraint violation.
_TIGHTEN = (1e-7, 1e-6, 1e-5, 1e-4)


def _solve_driving(solver, chart, problem, sg, v_scale, x0, lbg, ubg):
    """One Ipopt solve from ``x0`` and its verification; retried with a slightly larger
    margin when the converged point fails the eigenvalue check. Returns
    ``(Optimum or None, status, iterations, converged)``."""
    s1 = chart.invariants.sigma1
    iters, status, conv = 0, "not run", False
    for extra in (0.0,) + _TIGHTEN:
        sol = solver(x0=list(x0), p=[problem.margin + extra * s1, sg, v_scale],
                     lbx=[-4 * math.pi, 0.0], ubx=[4 * math.pi, math.pi], lbg=lbg, ubg=ubg)
        ok, status, it = _status(solver)
        iters += max(it, 0)
        if not ok:
            return None, status, iters, conv
        conv = True
        xs = np.asarray(sol["x"], dtype=float).reshape(-1)
        label = status if extra == 0 else f"{status} (margin +{extra:g} sigma1)"
        good, opt = _verify_point(chart, xs[0], xs[1], problem, sg, label, iters)
        if good:
            return opt, status, iters, conv
        x0 = xs
    return None, "converged but failed the eigenvalue check", iters, conv



def optimal_driving(swimmer_or_chart, *, margin: float = 0.0, cos_psi: float | None = None,
                    cos_psi_bounds=(-1.0, 1.0), Ma_bounds=(0.0, math.inf), sign: int = 0,
                    n_starts: int = 8, n_random: int = 8, seed: int = 0,
                    grid: tuple = (361, 181)) -> DrivingResult:
    """Fastest relative equilibrium that is stable with margin ``delta`` (paper sec. 3.7).

    Parameters
    ----------
    swimmer_or_chart : Swimmer or Chart
        Pass a :class:`Chart` to reuse its compiled functions (and the cached Ipopt solver).
    margin : float
        ``delta >= 0``: every eigenvalue of ``A`` with real part ``<= -delta`` (``1/t_c``).
    cos_psi : float or None
        Fixed ``cos psi`` (``0`` is the usual ``psi = pi/2``); ``None`` leaves it free.
    cos_psi_bounds : (float, float)
        Bounds on a free ``cos psi``.
    Ma_bounds : (float, float)
        Bounds on ``Ma``.
    sign : {+1, -1, 0}
        Maximise ``v_ax``, ``-v_ax``, or ``|v_ax|``.
    n_starts : int
        Ipopt starts from the best feasible points of the grid search (per sign), chosen
        at least ``0.05`` apart in the chart.
    n_random : int
        Additional random starts (per sign), reproducible from ``seed``.
    seed : int
        Seed of ``numpy.random.default_rng``.
    grid : (int, int)
        ``(n_theta, n_phi)`` of the grid search (see :func:`grid_search`).

    Returns
    -------
    DrivingResult
        ``success=False`` with the solvers' statuses when no verified optimum exists (e.g. a
        margin that no equilibrium reaches); never a fake optimum.

    Examples
    --------
    Swimmer A's fastest stable swimming at ``psi = pi/2`` (paper section 4.4):

    >>> from symswim import load_swimmer
    >>> res = optimal_driving(load_swimmer("A"), cos_psi=0.0, n_random=1)
    >>> b = res.best
    >>> res.success, round(b.Ma, 4), round(b.v_ax * 1e4, 4), b.equilibrium.stable
    (True, 0.0332, 9.3812, True)
    """
    t0 = time.perf_counter()
    chart = as_chart(swimmer_or_chart)
    problem = DrivingProblem(margin=margin, cos_psi=cos_psi, cos_psi_bounds=cos_psi_bounds,
                             Ma_bounds=Ma_bounds, sign=sign)
    solver = driving_solver(chart)
    th_g, ph_g, v_g, feas = grid_search(chart, problem, n_theta=grid[0], n_phi=grid[1])
    s1 = chart.invariants.sigma1
    v_scale = float(np.nanmax(np.abs(v_g))) if v_g.size else 0.0
    if not v_scale > 0:
        v_scale = s1 * float(np.linalg.norm(chart.swimmer.chirality, 2)) or 1.0
    rng = np.random.default_rng(seed)
    lo, hi = problem.psi_bounds_effective
    lbg = [0.0, 0.0, 0.0, problem.Ma_bounds[0], lo]
    ubg = [ca.inf, ca.inf, ca.inf, min(problem.Ma_bounds[1], 1e300), hi]
    signs = (1, -1) if sign == 0 else (sign,)
    found, tally = [], {"solves": 0, "converged": 0, "iterations": 0, "statuses": {}}
    grid_best = {}
    for sg in signs:
        starts, best_point = _driving_starts(th_g, ph_g, v_g, feas, sg, n_starts, n_random,
                                             rng)
        if best_point is not None:
            grid_best[sg] = best_point
        for start in starts:
            opt, status, it, ok = _solve_driving(solver, chart, problem, sg, v_scale, start,
                                                 lbg, ubg)
            tally["solves"] += 1
            tally["iterations"] += it
            tally["statuses"][status] = tally["statuses"].get(status, 0) + 1
            tally["converged"] += ok
            if opt is not None:
                found.append(opt)
    found += _grid_fallbacks(chart, problem, grid_best, found)
    stats = {"solves": tally["solves"], "converged": tally["converged"],
             "iterations": tally["iterations"], "seconds": time.perf_counter() - t0,
             "grid_points": int(th_g.size), "grid_feasible": int(np.sum(feas)),
             "statuses": tally["statuses"]}
    return _driving_result(chart, problem, found, grid_best, v_scale, stats)


def _driving_starts(th_g, ph_g, v_g, feas, sg, n_starts, n_random, rng):
    """Ipopt starts for sign ``sg``: the best feasible grid points at least 0.05 apart in the
    chart, then ``n_random`` random ones; and the best feasible grid point (or None)."""
    order = np.argsort(-sg * v_g[feas]) if np.any(feas) else np.zeros(0, int)
    ft, fp = th_g[feas][order], ph_g[feas][order]
    starts = []
    for t, f in zip(ft, fp):
        if all(abs(float(_wrap(t - a))) + abs(f - b) > 0.05 for a, b in starts):
            starts.append((t, f))
        if len(starts) >= n_starts:
            break
    best = (ft[0], fp[0], sg * float(v_g[feas][order][0])) if ft.size else None
    for _ in range(n_random):
        starts.append((rng.uniform(-math.pi, math.pi), rng.uniform(0.0, math.pi)))
    return starts, best


def _grid_fallbacks(chart, problem, grid_best, found):
    """Never worse than the grid: a feasible grid point better than every solve is kept."""
    extra = []
    for sg, (t, f, val) in grid_best.items():
        best_sg = max((sg * o.v_ax for o in found if o.sign == sg), default=-math.inf)
        if val > best_sg:
            good, opt = _verify_point(chart, t, f, problem, sg, "grid", 0)
            if good:
                extra.append(opt)
    return extra


def _driving_result(chart, problem, found, grid_best, v_scale, stats) -> DrivingResult:
    """The distinct optima, best first, or a failure that says why."""
    sign = problem.sign

    def key(o):
        return o.sign * o.v_ax

    # optima that do not move in the requested direction (e.g. Ma -> 0) are not optima
    optima = _distinct([o for o in found if key(o) > 1e-8 * v_scale], key, v_scale)
    if sign == 0:
        optima = tuple(sorted(optima, key=lambda o: abs(o.v_ax), reverse=True))
    if grid_best:
        gsg = max(grid_best, key=lambda k: grid_best[k][2])
        grid_v = gsg * grid_best[gsg][2]
    else:
        grid_v = math.nan
    sw = chart.swimmer
    if optima:
        best = optima[0]
        msg = (f"{len(optima)} distinct local optim{'um' if len(optima) == 1 else 'a'}; best "
               f"v_ax = {best.v_ax:.6g} at Ma = {best.Ma:.6g}, cos psi = {best.cos_psi:.6g}")
        return DrivingResult(success=True, message=msg, stats=stats, problem=problem, swimmer=sw,
                             magnetisation=sw.magnetisation, best=best, optima=optima,
                             grid_v_ax=grid_v)
    st = ", ".join(f"{k} x{v}" for k, v in sorted(stats["statuses"].items()))
    want = {1: "v_ax > 0", -1: "v_ax < 0", 0: "v_ax != 0"}[sign]
    n_feas, n_grid = stats["grid_feasible"], stats["grid_points"]
    msg = (f"no relative equilibrium with {want} is stable with margin {problem.margin:g} "
           f"within the constraints (grid: {n_feas} feasible of {n_grid} points; Ipopt: {st})")
    return DrivingResult(success=False, message=msg, stats=stats, problem=problem, swimmer=sw,
                         magnetisation=sw.magnetisation, best=None, optima=(), grid_v_ax=grid_v)


# ----------------------------------------------------------------------------------------
# level sets of cos psi and v_ax(Ma) curves
# ----------------------------------------------------------------------------------------
def level_set(chart: Chart, cos_psi: float, theta) -> np.ndarray:
    """``phi`` values on the level set ``cos psi(theta, phi) = cos_psi``, exactly.

    On the chart ``cos psi = L cos(phi) + K w sin(phi) = R cos(phi - alpha)`` with
    ``R = hypot(L, K w)``, ``alpha = atan2(K w, L)`` (see :mod:`symswim.chart`), so
    ``phi = alpha +- arccos(cos_psi / R)`` taken in ``[0, pi]``.

    Returns
    -------
    ndarray (len(theta), 2)
        The two branches (``+`` then ``-``), NaN where the branch is not in ``[0, pi]`` or
        ``|cos_psi| > R``.

    Examples
    --------
    ``phi(theta)`` on the level set ``cos psi = 0`` of swimmer A (two branches, NaN where a
    branch does not exist):

    >>> import numpy as np
    >>> from symswim import Chart, load_swimmer
    >>> phi = level_set(Chart(load_swimmer("A")), 0.0, np.linspace(-3, 3, 5))
    >>> np.round(phi, 4).tolist()
    [[nan, 0.999], [nan, 2.7089], [1.5771, nan], [2.3043, nan], [nan, 2.1586]]
    """
    theta = np.asarray(theta, dtype=float).reshape(-1)
    K, W, L = chart.evaluate("theta_parts", theta)
    Kw = K / np.sqrt(W)
    R = np.hypot(L, Kw)
    alpha = np.arctan2(Kw, L)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.arccos(np.clip(cos_psi / R, -1.0, 1.0))
    out = np.full((theta.size, 2), np.nan)
    ok = np.abs(cos_psi) <= R
    for j, sgn in enumerate((1.0, -1.0)):
        phi = np.mod(alpha + sgn * d, 2 * math.pi)
        phi = np.where(phi > math.pi + 1e-12, np.nan, np.minimum(phi, math.pi))
        out[:, j] = np.where(ok, phi, np.nan)
    return out


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class VaxCurve:
    """``v_ax`` along the level set of one ``cos psi`` (two chart branches).

    ``theta``, ``phi``, ``Ma``, ``v_ax``, ``stable`` have shape ``(n, 2)`` (NaN / False off the
    level set); consecutive samples of a branch are joined in plots unless ``phi`` jumps.

    Examples
    --------
    >>> from symswim import Chart, load_swimmer
    >>> (curve,) = vax_curves(Chart(load_swimmer("A")), [0.0], n_theta=201)
    >>> curve.cos_psi, curve.theta.shape, bool(curve.stable.any())
    (0.0, (201, 2), True)
    """

    cos_psi: float
    theta: np.ndarray
    phi: np.ndarray
    Ma: np.ndarray
    v_ax: np.ndarray
    stable: np.ndarray


def vax_curves(chart: Chart, cos_psis: Sequence[float], *, n_theta: int = 4001,
               margin: float = 0.0) -> tuple:
    """The curves ``v_ax(Ma)`` at fixed ``cos psi``, exactly along the level sets.

    Stability (margin ``delta``) from numpy eigenvalues at each sample.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim import Chart, load_swimmer
    >>> (curve,) = vax_curves(Chart(load_swimmer("A")), [0.0], n_theta=201)
    >>> curve.Ma.shape, round(float(np.nanmax(curve.v_ax)) * 1e4, 4)
    ((201, 2), 9.3682)
    """
    cos_psis = np.asarray(cos_psis, dtype=float).reshape(-1)
    if not np.all(np.abs(cos_psis) <= 1):
        raise InputError(f"cos psi must lie in [-1, 1], got {cos_psis.tolist()}")
    th = np.linspace(-math.pi, math.pi, n_theta)
    out = []
    for c in cos_psis:
        phi = level_set(chart, float(c), th)
        T = np.repeat(th[:, None], 2, axis=1)
        ok = np.isfinite(phi)
        Ma = np.full(phi.shape, np.nan)
        v = np.full(phi.shape, np.nan)
        st = np.zeros(phi.shape, bool)
        if np.any(ok):
            Ma[ok] = chart.evaluate("chart", T[ok], phi[ok])[0]
            v[ok] = chart.evaluate("velocity", T[ok], phi[ok])[0]
            A = chart.evaluate("stability", T[ok], phi[ok])[0]
            st[ok] = stability_margin(A) > margin
        out.append(VaxCurve(cos_psi=float(c), theta=T, phi=phi, Ma=Ma, v_ax=v, stable=st))
    return tuple(out)


# ----------------------------------------------------------------------------------------
# optimal magnetisation (paper section 3.8)
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class MagnetisationCandidate:
    """A magnetisation ``m ⟂ n*`` reaching ``v_ax*`` where ``A`` has a purely imaginary pair.

    Attributes
    ----------
    magnetisation : ndarray (3,)
        ``m`` (body frame, unit).
    x : float
        Angle on the circle ``m(x) = cos x u1 + sin x u2`` (``u1, u2`` orthonormal, ``⟂ n*``).
    e3, B : ndarray (3,)
        The optimal equilibrium, the one of the twin pair whose real eigenvalue is ``<= 0``.
    Ma, cos_psi, psi : float
        Its driving parameters (``psi`` in radians).
    eigenvalues : ndarray (3,) complex
    sigma1 : float
        ``sigma1`` of ``P = M22 [m]x`` (``Ma <= sigma1`` always; here ``Ma* = |M22 n*|``).
    stable_v_ax : float
        Best ``v_ax`` over *stable* equilibria of the swimmer magnetised with ``m``
        (:func:`optimal_driving`, margin 0, psi free, same sign as ``v_ax*``); NaN if not
        computed or no stable equilibrium.
    stable_driving : DrivingResult or None

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> res = optimal_magnetisation(load_swimmer("A"), stable_check=False, n_circle=360)
    >>> c = res.best
    >>> [round(float(x), 4) for x in c.magnetisation], round(c.Ma, 4), round(c.psi, 4)
    ([-0.9833, 0.0, -0.182], 0.0333, 1.5708)
    >>> sorted(c.as_dict())[:5]
    ['B', 'Ma', 'cos_psi', 'e3', 'eigenvalues_imag']
    """

    magnetisation: np.ndarray
    x: float
    e3: np.ndarray
    B: np.ndarray
    Ma: float
    cos_psi: float
    psi: float
    eigenvalues: np.ndarray
    sigma1: float
    stable_v_ax: float
    stable_driving: DrivingResult | None

    def as_dict(self):
        return {"magnetisation": self.magnetisation.tolist(), "x": self.x,
                "e3": self.e3.tolist(), "B": self.B.tolist(), "Ma": self.Ma,
                "cos_psi": self.cos_psi, "psi": self.psi,
                "eigenvalues_real": self.eigenvalues.real.tolist(),
                "eigenvalues_imag": self.eigenvalues.imag.tolist(), "sigma1": self.sigma1,
                "stable_v_ax": self.stable_v_ax,
                "stable_Ma": (self.stable_driving.best.Ma if self.stable_driving is not None
                              and self.stable_driving.success else None),
                "stable_cos_psi": (self.stable_driving.best.cos_psi
                                   if self.stable_driving is not None
                                   and self.stable_driving.success else None)}


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class MagnetisationResult:
    """Result of :func:`optimal_magnetisation`.

    Attributes
    ----------
    success, message, stats
    n_star : ndarray (3,)
        Maximiser of ``f(n) = |n . M22 M12 n| / |M22 n|`` on the unit sphere (up to sign).
    v_ax : float
        ``v_ax* = n* . M22 M12 n* / |M22 n*|`` (signed, for ``e3 = M22 n*/|M22 n*|``): the
        upper bound on ``|v_ax|`` over every magnetisation and driving.
    Ma : float
        ``Ma* = |M22 n*|``.
    circle : (ndarray, ndarray)
        Orthonormal ``u1, u2`` spanning the plane ``⟂ n*`` of the optimal magnetisations.
    candidates : tuple of MagnetisationCandidate
        Points of the circle with a Hopf pair, best first (by ``stable_v_ax``, then
        ``|cos psi|``).
    best : MagnetisationCandidate or None
        ``candidates[0]``: the choice ``m*``.
    robust : MagnetisationCandidate or None
        The point of the circle (scan) whose optimal equilibrium has the largest margin, if
        that margin is positive: then ``v_ax*`` is reached on a strictly stable equilibrium,
        which the paper's section 3.8 does not anticipate ("neutrally stable at best").

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> res = optimal_magnetisation(load_swimmer("A"), stable_check=False, n_circle=360)
    >>> res.success, len(res.candidates), round(res.v_ax * 1e4, 4)
    (True, 4, 9.7219)
    >>> sorted(res.as_dict())[:6]
    ['B', 'Ma', 'candidates', 'circle', 'cos_psi', 'e3']
    """

    success: bool
    message: str
    stats: dict
    swimmer: Swimmer
    n_star: np.ndarray
    v_ax: float
    Ma: float
    circle: tuple
    candidates: tuple
    best: MagnetisationCandidate | None
    robust: MagnetisationCandidate | None = None

    def as_dict(self) -> dict:
        b = self.best
        return {"success": self.success, "message": self.message, "swimmer": self.swimmer.name,
                "n_star": self.n_star.tolist(), "v_ax": self.v_ax, "Ma": self.Ma,
                "magnetisation": None if b is None else b.magnetisation.tolist(),
                "cos_psi": None if b is None else b.cos_psi,
                "psi": None if b is None else b.psi,
                "e3": None if b is None else b.e3.tolist(),
                "B": None if b is None else b.B.tolist(),
                "circle": [u.tolist() for u in self.circle],
                "candidates": [c.as_dict() for c in self.candidates],
                "robust": None if self.robust is None else self.robust.as_dict(),
                "stats": self.stats}


def optimal_magnetisation(swimmer: Swimmer, *, n_circle: int = 3600, stable_check: bool = True,
                          seed: int = 0) -> MagnetisationResult:
    """The paper's optimal magnetisation (section 3.8) for the shape of ``swimmer``.

    Only ``M12`` and ``M22`` are used (the swimmer's own magnetisation is ignored).

    Method: ``n*`` maximises ``f(n) = |n . S n| / |M22 n|``, ``S = sym(M22 M12)``
    (``v_ax = (m x B) . M22 M12 (m x B) / |M22 (m x B)|``, with ``m x B = sin(phi) n`` and
    ``sin(phi) = 1`` at best); ``v_ax* = f(n*)`` bounds ``|v_ax|`` for every magnetisation. For
    each ``m(x)`` on the circle ``⟂ n*``, the equilibrium ``B = n* x m``,
    ``e3 = M22 n*/|M22 n*|``, ``Ma* = |M22 n*|`` reaches it, with
    ``A(x) = M22 [m]x [n* x m]x - [M22 n*]x``. Hopf points are the zeros of
    ``h(x) = a2 a1 - a0`` with ``a1 > 0``, located by a scan of ``n_circle`` points and
    bisection. Of each twin pair ``+-(B, e3)`` (opposite ``A``) the one whose real eigenvalue is
    ``<= 0`` is kept. With ``stable_check``, :func:`optimal_driving` (margin 0, psi free) on
    each candidate gives the best ``v_ax`` actually reached on *stable* equilibria, which
    orders the candidates (the paper leaves the choice open).

    Examples
    --------
    The paper's table "Optimal magnetisation" for swimmer A (section 4.4):

    >>> from symswim import load_swimmer
    >>> res = optimal_magnetisation(load_swimmer("A"), stable_check=False, n_circle=360)
    >>> [round(float(x), 4) for x in res.best.magnetisation], round(res.v_ax * 1e4, 4)
    ([-0.9833, 0.0, -0.182], 9.7219)
    >>> round(res.Ma, 4)
    0.0333
    """
    t0 = time.perf_counter()
    M22, M12 = swimmer.M22, swimmer.M12
    S = M22 @ M12
    S = 0.5 * (S + S.T)
    if not (isinstance(n_circle, (int, np.integer)) and n_circle >= 8):
        raise InputError(f"n_circle must be an integer >= 8, got {n_circle!r}")
    bound = speed_bound(M12, M22)
    ns, status = bound.n_star, bound.status
    circle = _OptimalCircle(M22, ns)
    v_star = float(ns @ S @ ns / circle.Ma)
    xs = np.linspace(0.0, 2 * math.pi, n_circle, endpoint=False)
    hopf = [x for x in circle.hopf_zeros(xs) if circle.hurwitz(x)[1] > 0]  # a1 > 0: Hopf
    cands = [circle.candidate(swimmer, x, v_star, drive=stable_check, seed=seed) for x in hopf]
    # the most robust point of the circle: largest margin of the better twin
    margins = [circle.margin(x) for x in xs]
    k = int(np.argmax(margins))
    robust = (circle.candidate(swimmer, xs[k], v_star, drive=False, seed=seed)
              if margins[k] > 0 else None)

    def rank(c):  # best stable |v_ax| (to 1e-6 relative), then the smallest |cos psi|
        v = abs(c.stable_v_ax) / abs(v_star) if math.isfinite(c.stable_v_ax) else -1.0
        return (-round(v, 6), round(abs(c.cos_psi), 9), c.x)

    cands.sort(key=rank)
    stats = {"seconds": time.perf_counter() - t0, "n_star_status": status,
             "hopf_points": len(cands), "max_margin_on_circle": float(max(margins))}
    best = cands[0] if cands else None
    if best is None:
        msg = ("no magnetisation on the optimal circle has a Hopf pair; v_ax* is an upper "
               "bound that is not approached by stable equilibria")
    else:
        msg = (f"v_ax* = {v_star:.6g} at Ma* = {circle.Ma:.6g}; {len(cands)} Hopf "
               f"magnetisation(s) on the circle; chosen m* = "
               f"{np.round(best.magnetisation, 4).tolist()}")
    return MagnetisationResult(success=best is not None, message=msg, stats=stats, swimmer=swimmer,
                               n_star=ns, v_ax=v_star, Ma=circle.Ma, circle=(circle.u1, circle.u2),
                               candidates=tuple(cands), best=best, robust=robust)


class _OptimalCircle:
    """The magnetisations ``m(x) = cos x u1 + sin x u2`` orthogonal to ``n*``, each with the
    equilibrium ``B = n* x m``, ``e3 = M22 n*/|M22 n*|``, ``Ma* = |M22 n*|`` and its matrix
    ``A(x) = M22 [m]x [n* x m]x - [M22 n*]x`` (paper section 3.8)."""

    def __init__(self, M22, ns):
        self.M22, self.ns = M22, ns
        self.Mn = M22 @ ns
        self.Ma = float(np.linalg.norm(self.Mn))
        self.e3 = self.Mn / self.Ma
        u1 = np.cross(ns, np.eye(3)[int(np.argmin(np.abs(ns)))])
        self.u1 = u1 / np.linalg.norm(u1)
        self.u2 = np.cross(ns, self.u1)

    def point(self, x):
        """``m, B, A`` at ``x``."""
        m = math.cos(x) * self.u1 + math.sin(x) * self.u2
        B = np.cross(self.ns, m)
        # Ma e3 = M22 n*: passed as e3 = Mn with Ma = 1 (bit for bit [Mn]x)
        return m, B, stability_matrix(self.M22 @ hat(m), B, self.Mn, 1.0)

    def hurwitz(self, x):
        """``h = a2 a1 - a0`` (zero at a Hopf point when ``a1 > 0``) and ``a1``."""
        c = charpoly_coefficients(self.point(x)[2])
        return c.a2 * c.a1 - c.a0, c.a1

    def hopf_zeros(self, xs):
        """Zeros of ``h`` on the circle: sign changes on the scan ``xs``, bisected."""
        n = xs.size
        h = np.array([self.hurwitz(x)[0] for x in xs])
        scale = max(float(np.max(np.abs(h))), 1e-300)
        roots = []
        for i in range(n):
            xa, xb = xs[i], xs[i] + 2 * math.pi / n
            ha, hb = h[i], h[(i + 1) % n]
            if abs(ha) <= 1e-13 * scale:
                roots.append(xa)
                continue
            if ha * hb < 0:
                for _ in range(60):
                    xm = 0.5 * (xa + xb)
                    hm = self.hurwitz(xm)[0]
                    if hm * ha <= 0:
                        xb = xm
                    else:
                        xa, ha = xm, hm
                roots.append(0.5 * (xa + xb))
        return roots

    def margin(self, x) -> float:
        """Stability margin of the better of the twins ``+-(B, e3)`` (opposite ``A``)."""
        ev = np.linalg.eigvals(self.point(x)[2]).real
        return float(max(-ev.max(), ev.min()))

    def candidate(self, swimmer, x, v_star, *, drive, seed) -> MagnetisationCandidate:
        m, B, A = self.point(x)
        ev = np.linalg.eigvals(A)
        # of the twins +-(B, e3) (opposite A, same v_ax) keep the one with the larger margin
        e, b, Am = (self.e3, B, A) if ev.real.max() <= (-ev).real.max() else (-self.e3, -B, -A)
        ev = np.linalg.eigvals(Am)
        ev = ev[np.argsort(ev.real, kind="stable")]
        cp = float(e @ b)
        sig1 = invariants(swimmer.with_magnetisation(m)).sigma1
        drv, vst = None, math.nan
        if drive:
            drv = optimal_driving(swimmer.with_magnetisation(m), sign=1 if v_star >= 0 else -1,
                                  seed=seed)
            vst = drv.best.v_ax if drv.success else math.nan
        return MagnetisationCandidate(magnetisation=m, x=float(np.mod(x, 2 * math.pi)), e3=e, B=b,
                                      Ma=self.Ma, cos_psi=cp,
                                      psi=math.acos(max(-1.0, min(1.0, cp))), eigenvalues=ev,
                                      sigma1=sig1, stable_v_ax=vst, stable_driving=drv)


# ----------------------------------------------------------------------------------------
# joint design over (m, B, e3, Ma)
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class DesignOptimum(_AtEquilibrium):
    """A verified local optimum of the joint design: the magnetisation and the equilibrium of
    the swimmer with that magnetisation (fields as in :class:`Optimum`; ``Ma``, ``cos_psi``,
    ``e3``, ``B``, ``v_ax``, ``eigenvalues`` read through to ``equilibrium``, whose chart
    coordinates are those of the chart of ``m``, found by
    :func:`~symswim.equilibria.equilibrium_from_vectors`).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> o = optimal_design(load_swimmer("A"), n_random=0).best
    >>> o.residual < 1e-8, round(abs(o.v_ax) * 1e4, 4), o.status
    (True, 9.7219, 'Solve_Succeeded')
    """

    magnetisation: np.ndarray
    equilibrium: Equilibrium
    margin_achieved: float
    residual: float
    status: str
    iterations: int


    def as_dict(self):
        return {"magnetisation": self.magnetisation.tolist(), "Ma": self.Ma,
                "cos_psi": self.cos_psi, "psi": math.acos(max(-1.0, min(1.0, self.cos_psi))),
                "e3": self.e3.tolist(), "B": self.B.tolist(), "v_ax": self.v_ax,
                "eigenvalues_real": self.eigenvalues.real.tolist(),
                "eigenvalues_imag": self.eigenvalues.imag.tolist(),
                "margin_achieved": self.margin_achieved, "residual": self.residual,
                "status": self.status, "iterations": self.iterations}


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class DesignResult:
    """Result of :func:`optimal_design` at one margin (``best`` maximises ``|v_ax|``).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> d = optimal_design(load_swimmer("A"), n_random=0)
    >>> d.success, d.margin, len(d.optima) >= 1
    (True, 0.0, True)
    >>> sorted(d.as_dict())[:6]
    ['B', 'Ma', 'cos_psi', 'e3', 'eigenvalues_imag', 'eigenvalues_real']
    """

    success: bool
    message: str
    stats: dict
    swimmer: Swimmer
    margin: float
    best: DesignOptimum | None
    optima: tuple

    def as_dict(self):
        d = {"success": self.success, "message": self.message, "swimmer": self.swimmer.name,
             "margin": self.margin, "stats": self.stats}
        if self.best is not None:
            d.update(self.best.as_dict())
        d["optima"] = [o.as_dict() for o in self.optima]
        return d


_DESIGN_SOLVERS: dict = {}


def _design_solver(M12, M22):
    key = (M12.tobytes(), M22.tobytes())
    solver = _DESIGN_SOLVERS.get(key)
    if solver is not None:
        return solver
    s = float(np.linalg.eigvalsh(M22).max())
    x = ca.SX.sym("x", 10)
    m, B, e3, Ma = x[0:3], x[3:6], x[6:9], x[9]
    p = ca.SX.sym("p", 2)  # delta, v_scale
    tau = ca.cross(m, B)
    M22d, M12d = ca.DM(M22), ca.DM(M12)
    v_ax = ca.dot(e3, M12d @ tau)
    A = stability_matrix(M22d @ hat(m), B, e3, Ma)
    a2, a1, a0 = charpoly_coefficients(A)
    r2, r0, r1 = shifted_routh(a2, a1, a0, p[0])
    g = ca.vertcat((Ma * e3 - M22d @ tau) / s, ca.dot(m, m) - 1, ca.dot(B, B) - 1,
                   ca.dot(e3, e3) - 1, r2 / s, r0 / s**3, r1 / s**3, ca.dot(e3, B))
    solver = ca.nlpsol("design", "ipopt", {"x": x, "p": p, "f": -v_ax / p[1], "g": g},
                       IPOPT_OPTIONS)
    if len(_DESIGN_SOLVERS) > 16:
        _DESIGN_SOLVERS.clear()
    _DESIGN_SOLVERS[key] = solver
    return solver


def _design_start(M22, m, B):
    m = m / np.linalg.norm(m)
    B = B / np.linalg.norm(B)
    w = M22 @ np.cross(m, B)
    Ma = float(np.linalg.norm(w))
    e3 = w / Ma if Ma > 0 else np.cross(m, [1.0, 0, 0])
    return np.concatenate([m, B, e3, [Ma]])


def _design_optimum(swimmer, x, margin, status, iterations):
    """The verified :class:`DesignOptimum` of a converged design solve at ``x``, or ``None``
    when numpy's check of the equilibrium equations or of the margin fails."""
    M12, M22 = np.asarray(swimmer.M12, float), np.asarray(swimmer.M22, float)
    xs = np.asarray(x, dtype=float).reshape(-1)
    m, B, e3, Ma = xs[0:3], xs[3:6], xs[6:9], float(xs[9])
    cp = float(e3 @ B)
    res, ev = check_equilibrium(M22, m, Ma, cp, e3, B)
    marg = float(-ev.real.max())
    s = float(np.linalg.eigvalsh(M22).max())
    if not (res <= RESIDUAL_TOL and marg >= margin - MARGIN_TOL * s):
        return None
    v = float(e3 @ M12 @ np.cross(m, B))
    m = m / np.linalg.norm(m)
    eq = equilibrium_from_vectors(swimmer.with_magnetisation(m), e3, B, residual=res)
    # the solver's Ma and v_ax (equal to the chart's to its tolerance) and numpy's
    # eigenvalues of the verification
    eq = dataclasses.replace(eq, Ma=Ma, v_ax=v, eigenvalues=ev)
    return DesignOptimum(magnetisation=m, equilibrium=eq, margin_achieved=marg, residual=res,
                         status=status, iterations=iterations)


def optimal_design(swimmer: Swimmer, *, margin: float = 0.0, cos_psi_bounds=(-1.0, 1.0),
                   Ma_bounds=(0.0, math.inf), n_random: int = 24, seed: int = 0,
                   starts: Sequence = ()) -> DesignResult:
    """Maximise ``v_ax`` over the magnetisation and the driving together, with a margin.

    Unknowns ``(m, B, e3, Ma)`` (body frame), equality constraints
    ``Ma e3 = M22 (m x B)``, ``|m| = |B| = |e3| = 1``; ``cos psi = e3 . B`` within
    ``cos_psi_bounds``; ``Ma`` within ``Ma_bounds``; objective ``v_ax = e3 . M12 (m x B)``
    (equal to ``Chart.velocity`` for the swimmer magnetised with ``m``); margin ``delta`` by
    the shifted Routh–Hurwitz conditions. Both signs are solved (``-v_ax`` as ``v_ax`` of the
    swimmer with ``-M12``) and ``best`` has the largest ``|v_ax|``; the twin ``(-B, -e3)`` of
    an equilibrium has the same ``v_ax`` and the opposite ``A``, and ``(-m, -B)`` is the same
    equilibrium, so optima are compared up to these symmetries.

    Starts: ``starts`` (sequence of ``(m, B)``), the optimal-magnetisation equilibrium, and
    ``n_random`` random ``(m, B)`` from ``seed``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> d = optimal_design(load_swimmer("A"), n_random=0)
    >>> d.success, round(abs(d.best.v_ax) * 1e4, 4)   # the bound f(n*), reached
    (True, 9.7219)
    """
    t0 = time.perf_counter()
    if not (math.isfinite(margin) and margin >= 0):
        raise InputError(f"the margin must be a finite number >= 0, got {margin}")
    M12, M22 = np.asarray(swimmer.M12, float), np.asarray(swimmer.M22, float)
    rng = np.random.default_rng(seed)
    S = M22 @ M12
    S = 0.5 * (S + S.T)
    ns = speed_bound(M12, M22).n_star
    v_scale = abs(float(ns @ S @ ns / np.linalg.norm(M22 @ ns)))
    u = np.cross(ns, np.eye(3)[int(np.argmin(np.abs(ns)))])
    u /= np.linalg.norm(u)
    base = [(u, np.cross(ns, u)), (np.cross(ns, u), np.cross(ns, np.cross(ns, u)))]
    base += [(np.asarray(a, float), np.asarray(b, float)) for a, b in starts]
    rnd = [(rng.normal(size=3), rng.normal(size=3)) for _ in range(n_random)]
    lbg = [0.0] * 6 + [0.0, 0.0, 0.0, float(cos_psi_bounds[0])]
    ubg = [0.0] * 6 + [ca.inf, ca.inf, ca.inf, float(cos_psi_bounds[1])]
    lbx = [-2.0] * 9 + [float(Ma_bounds[0])]
    ubx = [2.0] * 9 + [min(float(Ma_bounds[1]), 1e300)]
    found, statuses, iters, solves = [], {}, 0, 0
    for sg in (1, -1):
        solver = _design_solver(sg * M12, M22)
        for m0, B0 in base + rnd:
            x0 = _design_start(M22, m0, B0)
            sol = solver(x0=x0, p=[margin, v_scale], lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            ok, status, it = _status(solver)
            solves += 1
            iters += max(it, 0)
            statuses[status] = statuses.get(status, 0) + 1
            if not ok:
                continue
            opt = _design_optimum(swimmer, sol["x"], margin, status, it)
            if opt is not None:
                found.append(opt)
    optima = _distinct(found, lambda o: abs(o.v_ax), v_scale, same=1e-6)
    stats = {"solves": solves, "iterations": iters, "seconds": time.perf_counter() - t0,
             "statuses": statuses, "upper_bound": v_scale}
    if optima:
        b = optima[0]
        msg = (f"{len(optima)} distinct local optima; best v_ax = {b.v_ax:.6g} "
               f"(upper bound f(n*) = {v_scale:.6g}) at Ma = {b.Ma:.6g}, "
               f"cos psi = {b.cos_psi:.6g}")
        return DesignResult(success=True, message=msg, stats=stats, swimmer=swimmer,
                            margin=float(margin), best=b, optima=optima)
    st = ", ".join(f"{k} x{v}" for k, v in sorted(statuses.items()))
    return DesignResult(success=False,
                        message=f"no design stable with margin {margin:g} found (Ipopt: {st})",
                        stats=stats, swimmer=swimmer, margin=float(margin), best=None, optima=())


def pareto(swimmer: Swimmer, margins: Sequence[float], *, seed: int = 0, n_random: int = 12,
           progress=None, **kw) -> tuple:
    """``v_ax*(delta)`` of the joint design for each margin (warm-started from the previous
    optimum); a tuple of :class:`DesignResult` in the order of ``margins``. ``progress``: a
    :class:`~symswim.progress.Progress` (advanced by its total) or ``None``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> front = pareto(load_swimmer("A"), [0.0, 1e-3], n_random=0)
    >>> [round(abs(r.best.v_ax) * 1e4, 4) for r in front]
    [9.7219, 9.6921]
    """
    out, prev = [], []
    bar = scaled(progress, len(margins))
    for d in margins:
        r = optimal_design(swimmer, margin=float(d), seed=seed, n_random=n_random,
                           starts=prev, **kw)
        out.append(r)
        if r.success:
            prev = [(o.magnetisation, o.B) for o in r.optima[:4]]
        bar.advance()
    return tuple(out)


# ----------------------------------------------------------------------------------------
# section 5: psi free versus psi = pi/2
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class PsiComparison:
    """Best stable ``v_ax`` of one sign with psi free and with ``cos psi = 0``.

    ``gain = free.v_ax / fixed.v_ax - 1`` (NaN when either failed).

    Examples
    --------
    >>> from symswim import Chart, load_swimmer
    >>> (c,) = compare_psi(Chart(load_swimmer("A")), signs=(1,), n_random=0)
    >>> c.sign, c.free.success, c.fixed.success, round(100 * c.gain, 2)
    (1, True, True, 2.72)
    >>> abs(c.as_dict()["psi_half_pi"]["cos_psi"]) < 1e-12
    True
    """

    swimmer: Swimmer
    magnetisation: np.ndarray
    sign: int
    free: DrivingResult
    fixed: DrivingResult
    gain: float

    def as_dict(self):
        def pick(r):
            return ({"v_ax": r.best.v_ax, "Ma": r.best.Ma, "cos_psi": r.best.cos_psi}
                    if r.success else {"v_ax": None, "message": r.message})
        return {"swimmer": self.swimmer.name, "magnetisation": self.magnetisation.tolist(),
                "sign": self.sign, "psi_free": pick(self.free), "psi_half_pi": pick(self.fixed),
                "gain": self.gain}


def compare_psi(swimmer_or_chart, *, margin: float = 0.0, signs=(1, -1), seed: int = 0,
                **kw) -> tuple:
    """For each sign of ``v_ax``: the best stable ``v_ax`` with psi free versus psi = pi/2.

    Examples
    --------
    >>> from symswim import Chart, load_swimmer
    >>> (c,) = compare_psi(Chart(load_swimmer("A")), signs=(1,), n_random=0)
    >>> round(100 * c.gain, 2)
    2.72
    """
    chart = as_chart(swimmer_or_chart)
    out = []
    for sg in signs:
        free = optimal_driving(chart, margin=margin, sign=sg, seed=seed, **kw)
        fixed = optimal_driving(chart, margin=margin, sign=sg, cos_psi=0.0, seed=seed, **kw)
        gain = (free.best.v_ax / fixed.best.v_ax - 1.0 if free.success and fixed.success
                else math.nan)
        out.append(PsiComparison(swimmer=chart.swimmer, magnetisation=chart.swimmer.magnetisation,
                                 sign=sg, free=free, fixed=fixed, gain=gain))
    return tuple(out)

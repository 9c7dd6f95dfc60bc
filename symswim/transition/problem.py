"""A transition problem before its NLP: the validated options, the endpoints and certificates
of every scenario, the settling mesh, and the dwell guess that lands.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..dynamics import integrate
from ..errors import InputError
from ..invariants import invariants
from ..swimmer import Swimmer
from .baselines import control_box
from .endpoints import (
    Bounds,
    Certificate,
    Endpoints,
    basin_certificate,
    certified_level,
    endpoints,
)
from .ocp import GUESS_FRACTION, TransitionOCP

__all__ = [
    "DwellGuess", "dwell_guess", "corners", "TransitionProblem", "settle_mesh",
    "transition_problem",
]


@dataclasses.dataclass(frozen=True, eq=False)
class DwellGuess:
    """A constant control held for ``D``, then ``(Ma0, cos psi0)``: the shortest such dwell
    (on a geometric grid) after which every scenario lies in 80 % of its certified region
    within ``settle``.

    Attributes
    ----------
    success : bool
    Ma, cos_psi : float
        The dwell control (a corner of the box for ``"bang"``).
    D : float
        Dwell duration (``nan`` if none lands).
    settle : float
    label : str
    n_simulations : int
        Batched integrations used.

    Examples
    --------
    From :func:`dwell_guess` (see there); a guess is a dwell and its label:

    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> g = dwell_guess(prob.swimmers, prob.ends, prob.certs, corners=[(0.015, 1.0)],
    ...                 settle=prob.settle, D_max=40 * prob.settle / 3)
    >>> g.success, g.label
    (True, 'dwell at (Ma 0.015, cos psi 1) for 58.19')
    """

    success: bool
    Ma: float
    cos_psi: float
    D: float
    settle: float
    label: str
    n_simulations: int

    @property
    def message(self) -> str:
        """The ``label`` with the simulation count."""
        return f"{self.label} ({self.n_simulations} simulations)"

    def as_dict(self) -> dict:
        """JSON-ready: every field and the message."""
        return {"success": self.success, "message": self.message, "Ma": self.Ma,
                "cos_psi": self.cos_psi, "D": self.D, "settle": self.settle,
                "label": self.label, "n_simulations": self.n_simulations}


def dwell_guess(swimmers: Sequence[Swimmer], ends_all: Sequence[Endpoints],
                certs: Sequence[Certificate], *, corners: Sequence[tuple[float, float]],
                settle: float, D_max: float, fraction: float = GUESS_FRACTION,
                settle_factors: Sequence[float] = (1.0, 1.5, 2.25, 3.375),
                settle_payoff: float = 1.5, points_per_window: int = 300,
                q0: Sequence[ArrayLike] | None = None, pick: str = "shortest") -> DwellGuess:
    """Shortest landing dwell over ``corners`` (list of ``(Ma, cos psi)``).

    Above step-out the swimmer tumbles and lands only if released at the right phase, so the
    landing durations form narrow windows: each corner is scanned on a uniform grid of
    ``points_per_window`` durations over windows ``[0, D1], [D1, 2 D1], ...`` (``D1 = D_max /
    8``, up to ``D_max``): one integration of each scenario under the corner records the states
    on the grid, one batched integration of all of them at ``(Ma0, cos psi0)`` for ``settle``
    (times the smallest of ``settle_factors`` for which some corner lands) tells which
    durations bring every scenario into ``fraction`` of its certified region. One code path
    for every dwell guess (jump-and-dwell and the bang-bang corners). ``q0``: start
    orientation per scenario (default each source equilibrium).

    The default ``fraction`` (:data:`~symswim.transition.ocp.GUESS_FRACTION`, 0.4) lies inside
    the OCP's terminal level (half the certified one), so that the guess meets the terminal
    constraint: the shortest landing dwell ends near the edge of the level it is asked for,
    and with 0.8 (the default before session 9) it ended outside the terminal set. B's
    design to the slower branch then converged or failed depending on round-off of the
    start; from the guess inside the set it converges in 44 iterations for each of 7 starts
    perturbed by 1e-13. Another dwell grid can still make it fail: the dwell's place in its
    window matters too, which the retry with ``pick="deepest"`` covers (docs/transitions.md,
    section 8c).

    The settling phase is then lengthened to the next factor as long as that shortens the
    landing dwell by at least ``settle_payoff``: then the settling phase, not the switch, was
    what the dwell waited for. Swimmer B to the slower branch (three time constants of the
    target, 127): the shortest dwell landing in 0.4 of the level is 33.8 with the settling
    phase x1.5 and 21.9 with x2.25 (none at x1), so x2.25 is taken. A and B to the faster
    branch gain at most a factor 1.2 from the next factor and keep theirs.

    Parameters
    ----------
    swimmers, ends_all, certs : list
        Per scenario (:class:`TransitionProblem`'s).
    corners : list of (Ma, cos psi)
    settle : float
    D_max : float
    fraction : float
        Of each certified level (default :data:`~symswim.transition.ocp.GUESS_FRACTION`).
    settle_factors : sequence of float
    settle_payoff : float
        Factor by which the next settling factor must shorten the landing dwell to be taken.
    points_per_window : int
    q0 : list of array_like (4,), optional
    pick : {"shortest", "deepest"}
        The shortest landing dwell, or, among the consecutive landing durations of the grid
        that start with it (the first landing window), the one whose end lies deepest in the
        level (smallest level over the scenarios). The shortest ends near the edge of the
        level, where the end state turns fastest with the dwell; the deepest is the
        robust guess of :func:`design_transition_auto`'s first retry.

    Returns
    -------
    DwellGuess

    Examples
    --------
    The jump-and-dwell corners of A (``Ma0`` with either ``cos psi`` bound):

    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> g = dwell_guess(prob.swimmers, prob.ends, prob.certs, corners=[(0.015, -1.0), (0.015, 1.0)],
    ...                 settle=prob.settle, D_max=40 * prob.settle / 3)
    >>> g.success, (g.Ma, g.cos_psi), round(g.D, 2), bool(g.settle == prob.settle), g.n_simulations
    (True, (0.015, 1.0), 58.19, True, 5)
    >>> g.label
    'dwell at (Ma 0.015, cos psi 1) for 58.19'
    """
    if pick not in ("shortest", "deepest"):
        raise InputError(f"pick must be 'shortest' or 'deepest', got {pick!r}")
    e0 = ends_all[0]
    D1 = D_max / 8.0
    starts = [e.source.quaternion for e in ends_all] if q0 is None else q0
    nsim = 0
    for w in range(8):
        grid = D1 * (w + (np.arange(points_per_window) + 1.0) / points_per_window)
        states = _dwell_states(swimmers, starts, corners, grid)
        nsim += len(swimmers)
        best, n = _settled_landing(swimmers, certs, e0, corners, states, grid,
                                   settle=settle, factors=settle_factors,
                                   payoff=settle_payoff, fraction=fraction, pick=pick)
        nsim += n
        if best is not None:
            D, (M, C), fac = best
            return DwellGuess(success=True, Ma=float(M), cos_psi=float(C), D=D,
                              settle=float(fac * settle),
                              label=f"dwell at (Ma {M:.4g}, cos psi {C:.4g}) for {D:.4g}",
                              n_simulations=nsim)
    return DwellGuess(success=False, Ma=float(e0.Ma), cos_psi=float(e0.cos_psi),
                      D=float("nan"), settle=float(settle), label="no landing dwell",
                      n_simulations=nsim)


def _dwell_states(swimmers, starts, corners, grid):
    """``{corner: [states (len(grid), 4) per scenario]}``: each scenario from its start under
    every corner's constant control, recorded on ``grid`` (all corners of one scenario in one
    batched integration)."""
    cM = np.array([float(c[0]) for c in corners])
    cC = np.array([float(c[1]) for c in corners])
    states = {c: [] for c in corners}
    for s, qs in zip(swimmers, starts):
        r = integrate(s, np.tile(np.asarray(qs, float), (len(corners), 1)), Ma=cM,
                      cos_psi=cC, t_end=float(grid[-1]), t_eval=grid, **_DWELL_TOL)
        for k, c in enumerate(corners):
            states[c].append(r.q[k][-grid.size:])
    return states


def _settled_landing(swimmers, certs, e0, corners, states, grid, *, settle, factors, payoff,
                     fraction, pick):
    """The settling steps of one window of :func:`dwell_guess`: ``((D, corner, factor) or
    None, simulations)``, the landing dwell (:func:`_shortest_landing`) at the smallest
    settling factor for which one lands, or at a later factor while each step shortens the
    landing dwell by at least ``payoff`` (the states are advanced in place, factor after
    factor)."""
    best, t_prev, nsim = None, 0.0, 0
    for fac in factors:
        hit, n = _shortest_landing(swimmers, certs, e0, corners, states, grid,
                                   float(fac * settle - t_prev), fraction, pick)
        nsim += n
        t_prev = float(fac * settle)
        if hit is None and best is None:
            continue
        if best is not None and (hit is None or best[0] < payoff * hit[0]):
            break
        best = hit + (float(fac),)
    return best, nsim


#: Integration tolerances of the dwell guesses (the landing test, not the verification).
_DWELL_TOL = dict(position=False, rtol=1e-6, atol=1e-9)


def _shortest_landing(swimmers, certs, e0, corners, states, grid, hold, fraction,
                      pick="shortest"):
    """One settling step of :func:`dwell_guess`: every corner's states (advanced in place)
    held at ``(Ma0, cos psi0)`` for ``hold`` more; ``((D, corner) or None, simulations)``,
    the shortest dwell on ``grid`` after which every scenario lies in ``fraction`` of its
    certified region (``pick="deepest"``: the deepest of its landing window)."""
    hits, nsim = [], 0
    for c in corners:
        level = np.zeros(grid.size)
        for i, (s, cert) in enumerate(zip(swimmers, certs)):
            h = integrate(s, states[c][i], Ma=e0.Ma, cos_psi=e0.cos_psi, t_end=hold,
                          **_DWELL_TOL)
            nsim += 1
            states[c][i] = h.q_final
            level = np.maximum(level, np.where(h.success, certified_level(cert, h.q_final),
                                               np.inf))
        ok = level <= fraction
        if ok.any():
            i0 = int(np.argmax(ok))
            i1 = grid.size if ok[i0:].all() else i0 + int(np.argmin(ok[i0:]))
            i = i0 + int(np.argmin(level[i0:i1])) if pick == "deepest" else i0
            hits.append((float(grid[i]), c))
    return (min(hits) if hits else None), nsim


def corners(kind: str, ends: Endpoints, *, Ma_bounds: Bounds,
            cos_psi_bounds: Bounds) -> list[tuple[float, float]]:
    """The corners of the control box a dwell guess tries: ``kind = "bang"`` the largest
    ``Ma`` and ``Ma0`` with either ``cos psi`` bound, otherwise (``"jump"``) ``Ma0`` with
    either bound.

    Parameters
    ----------
    kind : {"bang", "jump"}
    ends : Endpoints
    Ma_bounds, cos_psi_bounds : (float, float)

    Returns
    -------
    list of (float, float)
        ``(Ma, cos psi)`` pairs (a list of controls to try, not a result).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.transition import endpoints
    >>> e = endpoints(load_swimmer("A"), Ma=0.015, cos_psi=0.01)
    >>> corners("jump", e, Ma_bounds=(0.0, 0.0333), cos_psi_bounds=(-0.16, 0.16))
    [(0.015, -0.16), (0.015, 0.16)]
    >>> len(corners("bang", e, Ma_bounds=(0.0, 0.0333), cos_psi_bounds=(-0.16, 0.16)))
    4
    """
    Ma_b, cp_b = Ma_bounds, cos_psi_bounds
    Ms = (Ma_b[1], ends.Ma) if kind == "bang" else (ends.Ma,)
    return [(M, C) for M in dict.fromkeys(Ms) for C in cp_b]


@dataclasses.dataclass(frozen=True, eq=False)
class TransitionProblem:
    """Everything a design needs before the NLP: scenarios, endpoints, certificates, mesh.

    Built by :func:`transition_problem`; :meth:`build` gives the :class:`TransitionOCP`
    (the feedback controller reuses both).

    Attributes
    ----------
    swimmers, ends, certs : list
        Per scenario (nominal first): swimmer, :class:`Endpoints`, :class:`Certificate`.
    Ma_bounds, cos_psi_bounds : (float, float)
    settle : float
        Settling phase after ``T``.
    n_settle : int
        Its elements (lengths ``h_settle`` if given, else uniform).
    T_max : float
    N, substeps, degree, scheme, slew, max_iter
        As in :func:`design_transition`.
    h_settle : tuple of float

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> prob.N, prob.n_settle, round(float(prob.settle), 2), round(prob.Ma_bounds[1], 6)
    (10, 20, 872.8, 0.033304)
    >>> longer = prob.with_settle(1.5 * prob.settle, n_settle=30)
    >>> longer.n_settle, round(longer.settle, 2), prob.n_settle
    (30, 1309.21, 20)
    >>> prob.success, prob.message.split(", ")[0]
    (True, '1 scenario to the faster branch')
    >>> d = prob.as_dict()
    >>> [round(x, 6) for x in d["Ma_bounds"]], d["n_scenarios"], d["n_settle"]
    ([0.0, 0.033304], 1, 20)
    """

    swimmers: list
    ends: list
    certs: list
    Ma_bounds: tuple
    cos_psi_bounds: tuple
    settle: float
    n_settle: int
    T_max: float
    N: int
    substeps: int
    degree: int
    scheme: str
    slew: object
    max_iter: int
    h_settle: tuple = ()

    @property
    def success(self) -> bool:
        """Always true: :func:`transition_problem` raises on invalid options."""
        return True

    @property
    def message(self) -> str:
        """Scenarios, direction and mesh."""
        n = len(self.swimmers)
        return (f"{n} scenario{'s' if n > 1 else ''} to the {self.ends[0].to} branch, N = "
                f"{self.N} x {self.substeps} elements, degree {self.degree} {self.scheme}, "
                f"settle {self.settle:.4g} on {self.n_settle} elements")

    def as_dict(self) -> dict:
        """JSON-ready: the options and the mesh (not the swimmers or certificates)."""
        return {"success": self.success, "message": self.message,
                "n_scenarios": len(self.swimmers), "to": self.ends[0].to,
                "Ma_bounds": [float(x) for x in self.Ma_bounds],
                "cos_psi_bounds": [float(x) for x in self.cos_psi_bounds],
                "settle": float(self.settle), "n_settle": int(self.n_settle),
                "h_settle": [float(x) for x in self.h_settle], "T_max": float(self.T_max),
                "N": self.N, "substeps": self.substeps, "degree": self.degree,
                "scheme": self.scheme, "slew": None if self.slew is None else
                [float(x) for x in self.slew], "max_iter": self.max_iter}

    def build(self, **overrides) -> TransitionOCP:
        kw = dict(N=self.N, substeps=self.substeps, degree=self.degree, scheme=self.scheme,
                  n_settle=self.n_settle, settle=self.settle, Ma_bounds=self.Ma_bounds,
                  cos_psi_bounds=self.cos_psi_bounds, slew=self.slew, max_iter=self.max_iter,
                  h_settle=self.h_settle or None)
        kw.update(overrides)
        return TransitionOCP(self.swimmers, self.ends, self.certs, **kw)

    def with_settle(self, settle: float, n_settle: int | None = None,
                    motion=None) -> TransitionProblem:
        """The same problem with a settling phase of length ``settle`` (mesh of
        :func:`settle_mesh`, following ``motion`` if given, or ``n_settle`` uniform
        elements)."""
        h = () if n_settle is not None else tuple(settle_mesh(self.ends, settle,
                                                              motion=motion))
        return dataclasses.replace(self, settle=float(settle), h_settle=h,
                                   n_settle=int(n_settle) if n_settle is not None else len(h))


def settle_mesh(ends_all: Sequence[Endpoints], settle: float, *,
                motion: tuple[ArrayLike, ArrayLike] | None = None, delta: float = 0.2,
                growth: float = 1.1, n_min: int = 20, n_max: int = 400) -> np.ndarray:
    """Element lengths of the settling phase (sum ``settle``), graded from fine to coarse.

    Right after the control ends the state is far from the target and moves at the fastest
    rate of the operating point; later it is a small oscillation about the target. So the
    first element is ``0.5 / w_fast`` long (``w_fast`` the largest ``|eigenvalue|`` of either
    stable equilibrium), lengths grow by ``growth`` per element up to one radian of the
    target's oscillation (``1 / max |Im lambda|``), ``n_min`` to ``n_max`` elements. Swimmer B
    (``w_fast = 0.82``, oscillation ``0.21``): 0.61 growing to 4.8 (a uniform mesh of the same
    cost has 2.4 everywhere, too coarse for the transient after ``T``; docs/transitions.md);
    A and the cluster (slow or non-oscillating targets): nearly uniform, as before.

    ``motion = (t, speed)``: the speed ``|dq/dt|`` of a guess trajectory over the settling
    phase (``t`` from 0 to ``settle``). Then the element boundaries equidistribute
    ``max(speed / delta, 1 / h_graded(t))``: at most ``delta`` of quaternion arc length per
    element, and never coarser than the graded mesh. Far from the target the motion is
    nonlinear and much faster than the linearisation says (B to the faster branch: arc
    length 25 over the settling phase, speed up to 0.37 while the target oscillates at 0.21
    with amplitude 0.4), which the graded mesh alone does not resolve.

    Parameters
    ----------
    ends_all : list of Endpoints
    settle : float
    motion : (ndarray, ndarray), optional
        ``(t, speed)`` of :func:`path_motion`.
    delta : float
        Quaternion arc length per element along ``motion``.
    growth : float
    n_min, n_max : int

    Returns
    -------
    ndarray
        Element lengths, summing to ``settle``.

    Examples
    --------
    A's settling phase: fine first, coarser later:

    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> h = settle_mesh(prob.ends, prob.settle)
    >>> h.size, bool(abs(h.sum() - prob.settle) < 1e-9), bool(h[0] < h[-1])
    (20, True, True)
    """
    h = _graded_mesh(ends_all, float(settle), growth=growth, n_min=n_min, n_max=n_max)
    if motion is None:
        return h
    ts, sp = (np.asarray(x, dtype=float) for x in motion)
    edges = np.concatenate([[0.0], np.cumsum(h)])
    k = np.clip(np.searchsorted(edges, ts, side="right") - 1, 0, h.size - 1)
    m = np.maximum(sp / float(delta), 1.0 / h[k])
    M = np.concatenate([[0.0], np.cumsum(0.5 * (m[1:] + m[:-1]) * np.diff(ts))])
    n = int(np.clip(math.ceil(M[-1] - 1e-9), n_min, n_max))
    b = np.interp(np.linspace(0.0, M[-1], n + 1), M, ts)
    b[0], b[-1] = 0.0, float(settle)
    return np.diff(b)


def _graded_mesh(ends_all, settle, *, growth, n_min, n_max):
    """The a-priori part of :func:`settle_mesh`."""
    w_fast = max(float(np.max(np.abs(s.eigenvalues))) for e in ends_all
                 for s in e.equilibria.stable)
    w_osc = max(float(np.max(np.abs(np.imag(e.target.eigenvalues)))) for e in ends_all)
    h0 = min(0.5 / w_fast, settle / n_min)
    cap = 1.0 / w_osc if w_osc > 0 else math.inf
    while True:
        ramp = np.minimum(h0 * growth ** np.arange(n_max + 1), cap)
        k = int(np.searchsorted(np.cumsum(ramp), settle))
        if k < n_max:
            h = ramp[:k + 1]
            break
        h0, cap = 1.25 * h0, 1.25 * cap
    if h.size < n_min:   # geometric with n_min elements from h0: growth r >= 1 by bisection
        lo, hi = 1.0, growth
        for _ in range(60):
            r = 0.5 * (lo + hi)
            lo, hi = (r, hi) if h0 * np.sum(r ** np.arange(n_min)) < settle else (lo, r)
        h = h0 * hi ** np.arange(n_min)
    return h * (settle / h.sum())


def transition_problem(swimmer: Swimmer, *, Ma: float, cos_psi: float, to: str = "faster",
                       Ma_bounds=None, cos_psi_bounds=None, N: int = 50, degree: int = 3,
                       scheme: str = "radau", substeps: int = 1, slew=None,
                       settle: float | None = None, n_settle: int | None = None,
                       scenarios=None, T_max: float | None = None,
                       max_iter: int = 1000) -> TransitionProblem:
    """Validate the options and set up a :class:`TransitionProblem` (endpoints and basin
    certificate of every scenario; default settling phase 3 time constants of the slowest
    target eigenvalue, ``T_max`` 50).

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi, to, Ma_bounds, cos_psi_bounds, N, degree, scheme, substeps, slew, settle
        As in :func:`design_transition`.
    n_settle : int, optional
        Uniform settling elements (default: the graded :func:`settle_mesh`).
    scenarios : list of Swimmer, optional
    T_max : float, optional
    max_iter : int
        Ipopt's iteration limit.

    Returns
    -------
    TransitionProblem

    Raises
    ------
    InputError
        Bad mesh options or bounds, an operating point outside the bounds or above ``sigma1``,
        or a swimmer that is not bistable there.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> len(prob.certs), prob.scheme, prob.degree
    (1, 'radau', 3)
    >>> transition_problem(load_swimmer("A"), Ma=0.05, cos_psi=0.01)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: no relative equilibrium exists at Ma = 0.05: above sigma1 = ...
    """
    if scheme not in ("radau", "legendre"):
        raise InputError(f"scheme must be 'radau' or 'legendre', got {scheme!r}")
    N, degree = int(N), int(degree)
    if N < 1 or not 1 <= degree <= 9 or int(substeps) < 1:
        raise InputError("need N >= 1, substeps >= 1 and 1 <= degree <= 9")
    s1 = invariants(swimmer).sigma1
    if Ma > s1:
        raise InputError(f"no relative equilibrium exists at Ma = {Ma:g}: above sigma1 = "
                         f"{s1:.6g} the swimmer only tumbles (nothing to switch between)")
    Ma_b, cp_b = control_box(swimmer, Ma_bounds=Ma_bounds, cos_psi_bounds=cos_psi_bounds)
    if not (Ma_b[0] <= Ma <= Ma_b[1] and cp_b[0] <= cos_psi <= cp_b[1]):
        raise InputError(f"the operating point (Ma = {Ma:g}, cos psi = {cos_psi:g}) lies "
                         f"outside the bounds Ma in [{Ma_b[0]:g}, {Ma_b[1]:g}], cos psi in "
                         f"[{cp_b[0]:g}, {cp_b[1]:g}]")
    swimmers = [swimmer] + list(scenarios or [])
    ends_all = [endpoints(s, Ma=Ma, cos_psi=cos_psi, to=to) for s in swimmers]
    certs = [basin_certificate(s, e.target) for s, e in zip(swimmers, ends_all)]
    lam = min(abs(np.real(e.target.eigenvalues)).min() for e in ends_all)
    settle = 3.0 / lam if settle is None else float(settle)
    if not (math.isfinite(settle) and settle > 0):
        raise InputError(f"settle must be finite and > 0, got {settle}")
    h_settle = () if n_settle is not None else tuple(settle_mesh(ends_all, settle))
    return TransitionProblem(
        swimmers=swimmers, ends=ends_all, certs=certs, Ma_bounds=Ma_b, cos_psi_bounds=cp_b,
        settle=settle, n_settle=len(h_settle) if n_settle is None else int(n_settle),
        h_settle=h_settle, T_max=50.0 / lam if T_max is None else float(T_max), N=N,
        substeps=int(substeps), degree=degree, scheme=scheme, slew=slew,
        max_iter=int(max_iter))

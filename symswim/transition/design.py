"""The design drivers: homotopy stages, the one-shot design, the automatic retries and the
robust (multi-scenario) design by bisection on a fixed duration.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..cache import ObjectCache
from ..dynamics import PiecewiseConstant
from ..errors import InputError
from ..swimmer import Swimmer
from .baselines import BASELINES, Verification, baseline_control, baseline_min_duration, verify
from .endpoints import Certificate, Endpoints
from .ocp import OCPSolution, TransitionOCP, guess_path, path_motion
from .problem import TransitionProblem, corners, dwell_guess, transition_problem

__all__ = [
    "TransitionResult", "run_homotopy", "verify_design", "design_transition", "auto_substeps",
    "design_transition_auto", "design_robust_transition", "HomotopyRun", "DesignCheck",
]


@dataclasses.dataclass(frozen=True, eq=False)
class TransitionResult:
    """A designed transition.

    Attributes
    ----------
    success : bool
        Ipopt converged *and* the verification settled on the target (for every scenario of
        a robust design).
    solver_success : bool
    message : str
        Ipopt's return status, then the verification's outcome.
    T : float
        Duration of the control action (units ``t_c``).
    t : ndarray (N+1,)
        Interval boundaries ``0 ... T``.
    Ma, cos_psi : ndarray (N,)
        Piecewise-constant control.
    control : PiecewiseConstant
    verification : Verification or None
        Nominal swimmer.
    scenario_verifications : tuple of Verification
        Every scenario of a robust design (the nominal one first).
    endpoints : Endpoints
    certificate : Certificate
    settle : float
        Settling phase inside the OCP (the state at ``T`` reaches the certified region within
        it).
    q_nodes : ndarray (N+1, 4)
        Collocated state at the interval boundaries (nominal scenario).
    stats : dict
        ``solve_time`` (s), ``iterations``, ``return_status``, ``N``, ``degree``, ``scheme``,
        ``objective``, ``n_scenarios``, ``init``.
    options : dict

    Examples
    --------
    Returned by :func:`design_transition`; its JSON (the ``symswim transition --json`` keys):

    >>> from symswim import load_swimmer
    >>> r = design_transition(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> d = r.as_dict()
    >>> d["verified"], d["to"], round(d["T"], 2), len(d["Ma"]), d["return_status"]
    (True, 'faster', 35.09, 10, 'Solve_Succeeded')
    >>> r.verification.message, r.q_nodes.shape, r.ocp is not None
    ('settled on the target', (11, 4), True)
    """

    success: bool
    solver_success: bool
    message: str
    T: float
    t: np.ndarray
    Ma: np.ndarray
    cos_psi: np.ndarray
    control: object
    verification: object
    scenario_verifications: tuple
    endpoints: Endpoints
    certificate: Certificate
    settle: float
    q_nodes: np.ndarray
    stats: dict
    options: dict
    ocp: object = None
    solution: object = None

    def as_dict(self) -> dict:
        """JSON-ready (contract keys of ``symswim transition --json``)."""
        v = self.verification
        e = self.endpoints
        return {
            "swimmer": e.equilibria.swimmer.name, "Ma0": e.Ma, "cos_psi0": e.cos_psi,
            "to": e.to, "T": self.T, "t": self.t.tolist(), "Ma": self.Ma.tolist(),
            "cos_psi": self.cos_psi.tolist(), "verified": bool(v is not None and v.verified),
            "v_ax_source": float(e.source.v_ax), "v_ax_target": float(e.target.v_ax),
            "q_source": e.source.quaternion.tolist(), "q_target": e.target.quaternion.tolist(),
            "q_settled": None if v is None else v.q_final.tolist(),
            "v_ax_settled": None if v is None else v.v_ax_final,
            "success": self.success, "solver_success": self.solver_success,
            "message": self.message, "settle": self.settle,
            "solve_time": self.stats["solve_time"], "iterations": self.stats["iterations"],
            "return_status": self.stats["return_status"], "N": self.stats["N"],
            "substeps": self.stats.get("substeps", 1), "init": self.stats.get("init"),
            "objective": self.stats["objective"],
        }


#: The guesses' shortest landing baselines per swimmer object (:func:`_guess_baseline`).
_BASELINE_CACHE = ObjectCache()


def _guess_baseline(swimmer, ends, kind, Ma_b, cp_b, max_duration):
    """:func:`baseline_min_duration` for the initial guess, memoised per swimmer object and
    operating point (retries and bisection probes reuse it; B's costs ~1 min)."""
    key = (ends.Ma, ends.cos_psi, ends.to, kind, tuple(Ma_b), tuple(cp_b),
           round(float(max_duration), 6))
    return _BASELINE_CACHE.get(swimmer, key, lambda: baseline_min_duration(
        swimmer, ends, kind, Ma_bounds=Ma_b, cos_psi_bounds=cp_b, max_duration=max_duration,
        n_scan=10, rtol=2e-2))


def _dwell_control(N, T0, D, Ma, cos_psi, ends):
    """Control values on ``N`` intervals of ``[0, T0]``: ``(Ma, cos_psi)`` for the first
    ``D`` (at least one interval), then the operating point (the one dwell-guess shape)."""
    on = np.arange(N) < max(1, int(round(N * min(1.0, D / T0))))
    return np.where(on, Ma, ends.Ma).astype(float), np.where(on, cos_psi,
                                                             ends.cos_psi).astype(float)


def _design_dwell(swimmers, ends, certs, kind, Ma_bounds, cos_psi_bounds, settle, *,
                  fixed_settle, pick="shortest"):
    """The designs' :func:`dwell_guess`: over the corners of ``kind`` (:func:`corners`),
    scanned up to ``40 settle / 3``; a settling phase the user gave (``fixed_settle``) is not
    lengthened, since the OCP keeps it."""
    return dwell_guess(swimmers, ends, certs,
                       corners=corners(kind, ends[0], Ma_bounds=Ma_bounds,
                                       cos_psi_bounds=cos_psi_bounds),
                       settle=settle, D_max=40 * settle / 3, pick=pick,
                       **({"settle_factors": (1.0,)} if fixed_settle else {}))


def _guess_control(prob: TransitionProblem, init, T_hint=None, *, fixed_settle=False):
    """``(T0, Ma (N,), cos_psi (N,), label, settle)`` of the initial guess. ``T_hint`` (the
    fixed duration of the effort objective) is its duration when the guess's control still
    lands within it (at least the dwell's or the baseline's shortest landing duration); a
    shorter one leaves the guess at its own duration (:func:`run_homotopy` shortens it).
    ``fixed_settle`` (a settling phase the user gave): the dwell must land within it, not
    within a lengthened one the OCP would not have."""
    N = prob.N
    e0 = prob.ends[0]
    if init is not None and not isinstance(init, str):
        T0, Mg, Cg, label = init
        return float(T0), np.asarray(Mg, float), np.asarray(Cg, float), str(label), None
    kind = "jump" if init is None else init
    if kind not in ("bang",) + BASELINES:
        raise InputError(f"init must be one of bang, {', '.join(BASELINES)} or (T0, Ma, "
                         f"cos_psi, label), got {init!r}")
    if kind in ("bang", "jump"):
        g = _design_dwell(prob.swimmers, prob.ends, prob.certs, kind, prob.Ma_bounds,
                          prob.cos_psi_bounds, prob.settle, fixed_settle=fixed_settle)
        if g.success:
            T0 = g.D if T_hint is None or T_hint < g.D else float(T_hint)
            return (T0, *_dwell_control(N, T0, g.D, g.Ma, g.cos_psi, e0), g.label, g.settle)
        kind = "combined"
    bl = _guess_baseline(prob.swimmers[0], e0, kind, prob.Ma_bounds, prob.cos_psi_bounds,
                         40 * prob.settle / 3)
    if not bl.success:
        T0 = prob.settle if T_hint is None else float(T_hint)
        return T0, np.full(N, e0.Ma), np.full(N, e0.cos_psi), "constant", None
    T0 = 1.3 * bl.T if T_hint is None or T_hint < bl.T else float(T_hint)
    c = baseline_control(kind, T0, Ma=e0.Ma, cos_psi=e0.cos_psi, Ma_bounds=prob.Ma_bounds,
                         cos_psi_bounds=prob.cos_psi_bounds, side=bl.side)
    Mg, Cg = c((np.arange(N) + 0.5) * T0 / N)
    return T0, np.asarray(Mg, float), np.asarray(Cg, float), f"{kind} ({bl.T:.4g})", None


def _stages(objective, homotopy, regularisation, *, shorten=False):
    """Homotopy stages ``(name, duration, weights, track, solver kind)``: sequences tried in
    turn, each from the guess, until one converges; ``duration`` is ``"free"`` (``T`` up to
    ``T_max``), ``"fixed"`` (``T = Tref``) or ``"down"`` (``Tref <= T <= T_max``).

    Measured on swimmers A, B and the three-bead cluster (docs/transitions.md): from a dwell
    guess that lands, collocated on a mesh that follows it, minimum time with the monotone
    barrier update started at a small barrier (``"near"``) converges in 9-180 iterations in
    every case tried; the adaptive update is faster for A to the faster branch but fails A to
    the slower one and lands B on an unverified design; Ipopt's default start (``mu_init =
    0.1``) fails B both ways and A to the slower branch. So: (1) minimum time, ``"near"`` (after
    a proximal stage that tracks the guess control for ``homotopy="track"``); (2) minimum time,
    adaptive, capped; (3) minimum variation at the guess's duration followed by minimum time
    (adaptive, capped); (4) the earlier homotopy with the monotone update: minimum variation
    (or tracking) at the guess's duration, minimum time, minimum time with 10 times the
    regularisation (damps chattering on singular arcs).

    ``shorten`` (objective ``"effort"`` with a guess that lands only after longer than the
    fixed ``T = Tref``): minimum time from the guess down to the bound ``T`` first (its
    optimum there lands at ``T``), then minimum variation at ``T``. Squeezed into ``T``, the
    guess does not land: A at ``T = 320`` (landing dwell 504) then took 246-994 Ipopt
    iterations, changing with round-off of the start (1e-14); from the shortened one 35 + 8,
    the same optimum to 1e-8."""
    time_near = ("time", "free", (1.0, regularisation, 0.0), False, "near")
    time_fast = time_near[:4] + ("fast",)
    time_st = time_near[:4] + ("cold",)
    time_10 = ("time", "free", (1.0, 10 * regularisation, 0.0), False, "cold")
    effort = ("effort", "fixed", (0.0, 1.0, 0.0), False, "cold")
    effort_fast, effort_near = effort[:4] + ("fast",), effort[:4] + ("near",)
    track = ("track", "fixed", (0.0, 1e-2, 1e2), True, "cold")
    if objective == "effort" and shorten:
        down = ("shorten", "down") + time_near[2:]
        return [[down, effort_near], [down[:4] + ("fast",), effort], [effort]]
    if objective == "effort":
        return [[effort_near], [effort] if homotopy == "effort" else [track, effort]] + \
            ([[track, effort]] if homotopy == "effort" else [])
    if homotopy == "track":
        return [[track, time_near], [track, time_fast], [track, time_st, time_10]]
    return [[time_near], [time_fast], [effort_fast, time_fast], [effort, time_st, time_10]]


class HomotopyRun(NamedTuple):
    """What :func:`run_homotopy` returns.

    Attributes
    ----------
    solution : OCPSolution
        The final stage's solution if it converged, else the kept one.
    solves : list of (str, OCPSolution)
        Every stage solved, in order.
    converged : bool

    Examples
    --------
    >>> HomotopyRun(solution=None, solves=[], converged=False).converged
    False
    """

    solution: OCPSolution
    solves: list
    converged: bool


class DesignCheck(NamedTuple):
    """What :func:`verify_design` returns: the control (``None`` if not finite) and its
    verification on every scenario.

    Examples
    --------
    >>> DesignCheck(control=None, verifications=()).verifications
    ()
    """

    control: PiecewiseConstant | None
    verifications: tuple[Verification, ...]


def run_homotopy(ocp: TransitionOCP, T0: float, Mg: ArrayLike, Cg: ArrayLike, *,
                 objective: str = "time", homotopy: str = "effort",
                 regularisation: float = 1e-3, T_max: float | None = None,
                 w0: ArrayLike | None = None, q0: Sequence[ArrayLike] | None = None,
                 T: float | None = None) -> HomotopyRun:
    """Solve the homotopy stages (:func:`_stages`) on one built OCP, each stage started from
    the last converged one (no rebuilds: stages differ only in parameters and bounds).

    Returns a :class:`HomotopyRun` ``(solution, solves, converged)``: the final stage's
    solution if it converged; else the last converged stage at the guess's duration (the old
    "keep the stage-1 design") or the last iterate, with ``converged = False``; ``solves``
    lists ``(stage, OCPSolution)``.

    Parameters
    ----------
    ocp : TransitionOCP
    T0 : float
        Duration of the guess (the duration scale ``Tref``).
    Mg, Cg : array_like (N,)
        Guess control.
    objective, homotopy, regularisation
        As in :func:`design_transition`.
    T_max : float, optional
        Upper bound on ``T`` (default ``50 T0``).
    w0 : array_like, optional
        Primal guess (default :meth:`TransitionOCP.guess`).
    q0 : list of array_like (4,), optional
        Start orientation per scenario.
    T : float, optional
        The fixed duration of the ``"effort"`` objective (default ``T0``). If it differs from
        ``T0``, it is the duration scale, the guess starts at ``T / Tref = T0 / T`` and the
        ``shorten`` stages of :func:`_stages` bring it to ``T``.

    Examples
    --------
    >>> from symswim.transition import transition_problem
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> import numpy as np
    >>> ocp = prob.build()
    >>> sol, solves, ok = run_homotopy(ocp, 53.34, np.full(10, 0.015), np.full(10, 1.0))
    >>> ok, [(name, s.status) for name, s in solves], round(sol.T, 2)
    (True, [('time', 'Solve_Succeeded')], 35.09)
    """
    T0 = float(T0)
    T_max = 50.0 * T0 if T_max is None else float(T_max)
    w_guess = ocp.guess(T0, Mg, Cg, q0=q0) if w0 is None else np.asarray(w0, float)
    Tref = T0 if T is None or objective != "effort" else float(T)
    if Tref != T0:   # the guess at its own duration, Ts = T0 / Tref
        w_guess = w_guess.copy()
        w_guess[0] = T0 / Tref
    Ts_bounds = {"free": (1e-3, T_max / Tref), "fixed": (1.0, 1.0),
                 "down": (1.0, max(1.0, T_max / Tref))}
    solves = []
    kept = None
    for seq in _stages(objective, homotopy, regularisation, shorten=Tref != T0):
        w = w_guess
        for stage in seq:
            name, duration, weights, track, kind = stage
            sol = ocp.solve(w, Tref=Tref, q0=q0, Ts_bounds=Ts_bounds[duration],
                            weights=weights, track=(Mg, Cg) if track else None, kind=kind)
            solves.append((name, sol))
            if sol.success:
                if name == "time" or stage == seq[-1]:
                    return HomotopyRun(sol, solves, True)
                w, kept = sol.w, sol
            elif name != "time":
                break
    return HomotopyRun(kept if kept is not None else solves[-1][1], solves, False)


def verify_design(prob: TransitionProblem, t: ArrayLike, Ma: ArrayLike, cos_psi: ArrayLike, *,
                  hold: float | None = None
                  ) -> DesignCheck:
    """Independent verification of exactly the returned control on every scenario
    (:func:`verify`: Dormand–Prince, then a hold, then classification); ``(control,
    verifications)`` (a :class:`DesignCheck`) or ``(None, ())`` if the control is not finite.

    Parameters
    ----------
    prob : TransitionProblem
    t : array_like (N+1,)
        Interval boundaries.
    Ma, cos_psi : array_like (N,)
    hold : float, optional
        As in :func:`verify`.

    Returns
    -------
    control : PiecewiseConstant or None
    verifications : tuple of Verification
        One per scenario.

    Examples
    --------
    >>> from symswim.transition import transition_problem
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> control, vers = verify_design(prob, [0.0, 40.0], [0.015], [1.0])
    >>> control.final, [v.verified for v in vers]
    (Parameters(Ma=0.015, cos_psi=1.0), [True])
    >>> verify_design(prob, [0.0, 40.0], [float("nan")], [1.0])
    DesignCheck(control=None, verifications=())
    """
    t, Ma, cos_psi = (np.asarray(x, dtype=float) for x in (t, Ma, cos_psi))
    if not (t[-1] > 0 and np.all(np.isfinite(Ma)) and np.all(np.isfinite(cos_psi))):
        return DesignCheck(None, ())
    ctrl = PiecewiseConstant(t, np.maximum(Ma, 0.0), np.clip(cos_psi, -1, 1))
    return DesignCheck(ctrl, tuple(verify(s, ctrl, e, hold=hold)
                                   for s, e in zip(prob.swimmers, prob.ends)))


def _result(prob, ocp, sol, solves, converged, *, objective, init_label, T0, t_start,
            verify_hold, extra=None):
    """The verifier's half of a design: the control of ``sol``, verified, as a result."""
    Ma_b, cp_b = prob.Ma_bounds, prob.cos_psi_bounds
    L = ocp.layout
    Mv = np.clip(sol.Ma, Ma_b[0], Ma_b[1])
    Cv = np.clip(sol.cos_psi, cp_b[0], cp_b[1])
    Tval = float(sol.T)
    t = np.linspace(0.0, Tval, prob.N + 1)
    design_time = time.perf_counter() - t_start
    ctrl, vers = verify_design(prob, t, Mv, Cv, hold=verify_hold)
    ver = vers[0] if vers else None
    verified = bool(vers) and all(v.verified for v in vers)
    iters = sum(s.iterations for _, s in solves)
    status = " / ".join(s.status for _, s in solves)
    ipopt = sum(s.seconds for _, s in solves)
    msg = f"Ipopt: {status} ({iters} iterations, {ipopt:.2f} s)"
    if ver is not None and not converged and not sol.success:
        msg += ("; no design (Ipopt did not converge: the last iterate is not a solution of the "
                "OCP, whatever it does when simulated)")
    elif ver is not None:
        if not converged:
            msg += "; the minimum-time stage did not converge, this is the fixed-T stage"
        msg += "; verification: " + ("settled on the target" if verified else
                                     f"{sum(v.verified for v in vers)}/{len(vers)} scenarios "
                                     f"settled on the target ({ver.message} nominally)")
    qn = L.unpack(sol.w)["Z"][0][L.node_index()]
    stats = {"solve_time": design_time, "iterations": iters, "return_status": status,
             "N": prob.N, "substeps": prob.substeps, "degree": prob.degree,
             "scheme": prob.scheme, "objective": objective, "n_scenarios": len(prob.swimmers),
             "init": init_label, "T_init": float(T0), "build_time": ocp.build_time,
             "ipopt_time": ipopt, "nlp_eval_time": sum(s.t_nlp for _, s in solves),
             "stages": [(n, s.status, s.iterations, s.seconds) for n, s in solves]}
    stats.update(extra or {})
    return TransitionResult(
        success=converged and verified, solver_success=converged, message=msg, T=Tval, t=t,
        Ma=Mv, cos_psi=Cv, control=ctrl, verification=ver, scenario_verifications=vers,
        endpoints=prob.ends[0], certificate=prob.certs[0], settle=prob.settle, q_nodes=qn,
        stats=stats, options={"Ma_bounds": Ma_b, "cos_psi_bounds": cp_b, "slew": prob.slew,
                              "n_settle": prob.n_settle, "regularisation": None},
        ocp=ocp, solution=sol)


def design_transition(swimmer: Swimmer, *, Ma: float, cos_psi: float, to: str = "faster",
                      Ma_bounds=None, cos_psi_bounds=None, N: int = 50, degree: int = 3,
                      scheme: str = "radau", objective: str = "time", T: float | None = None,
                      slew=None, settle: float | None = None, n_settle: int | None = None,
                      scenarios=None, init=None, T_max: float | None = None,
                      substeps: int | None = 1, homotopy: str = "effort",
                      regularisation: float = 1e-3, max_iter: int = 1000,
                      verify_hold: float | None = None,
                      robust_time: str = "bisect") -> TransitionResult:
    """Design a transition between the stable branches at ``(Ma, cos_psi)`` by direct
    collocation: :func:`transition_problem`, the guess (:func:`_design_guess`), the OCP (built
    once), :func:`run_homotopy` and the independent verification (:func:`verify_design`).

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : float
        The bistable operating point (both ends of the transition).
    to : {"faster", "slower"}
        Target: the stable equilibrium with larger (smaller) ``|v_ax|``.
    Ma_bounds, cos_psi_bounds : (lo, hi)
        Box on the control (default ``[0, sigma1]``, ``[-1, 1]``; the OCP's variable is the
        angle ``psi``, smooth up to ``|cos psi| = 1``, :func:`psi_rhs`).
    N : int
        Control intervals (the control is constant on each, of length ``T/N``).
    substeps : int or None
        Collocation elements per control interval: resolves fast tumbling (large ``Ma``)
        without refining the control. ``None``: :func:`auto_substeps` of the guess's duration.
    degree, scheme : int, {"radau", "legendre"}
        Collocation polynomial in each interval.
    objective : {"time", "effort"}
        Minimum ``T``; or fixed ``T`` (required) and minimum control variation ``sum ((dMa /
        dMa_range)^2 + (dcos psi / dcos psi_range)^2)`` over the jumps, including those from and
        back to ``(Ma, cos_psi)``.
    slew : (float, float), optional
        Bounds on ``|dMa/dt|``, ``|dcos psi/dt|`` (per unit ``t_c``), as jumps between
        consecutive intervals (and from and back to the operating point) divided by ``T/N``.
    settle, n_settle : float, int, optional
        Settling phase after ``T`` at ``(Ma, cos_psi)``, at whose end the state must lie in the
        certified region (default 3 time constants of the target, x1.5 up to x3.4 if no dwell
        lands within it); meshed along the guess (:func:`settle_mesh`) or uniformly.
    scenarios : list of Swimmer, optional
        Robust design: the control must work for each (the nominal swimmer is added first).
    init : str or (T0, Ma (N,), cos_psi (N,), label), optional
        Initial guess (states: its simulation): ``"jump"`` (default; the shortest landing
        dwell at ``Ma0`` and a ``cos psi`` bound, :func:`dwell_guess`), ``"bang"`` (also at
        the largest ``Ma``), another baseline (1.3 x its shortest landing) or values.
    T_max : float, optional
        Upper bound on ``T`` (default 50 time constants).
    homotopy : {"effort", "track"}
        ``"effort"``: minimum time directly from the guess; if that fails, minimum variation at
        the guess's duration first. ``"track"``: a proximal stage tracking the guess control
        first (restores the collocation's feasibility near a guess that lands).
    regularisation : float
        Weight of the control variation added to ``T / T0`` in the minimum-time objective.
    robust_time : {"bisect", "direct"}
        With ``scenarios`` and ``objective="time"``: :func:`design_robust_transition`
        (default) or a free ``T`` over all scenarios.

    Returns
    -------
    TransitionResult
        ``success = False`` with Ipopt's statuses if the last stage fails (then the last
        converged stage's design, or the last iterate); ``ocp`` and ``solution`` hold the
        built OCP and its solution (warm starts, feedback).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> r = design_transition(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> r.success, round(r.T, 2), r.t.shape, r.stats["init"]
    (True, 35.09, (11,), 'dwell at (Ma 0.015, cos psi 1) for 58.19')
    """
    _check_design_options(homotopy, robust_time, objective, T)
    if scenarios and objective == "time" and robust_time == "bisect":
        return design_robust_transition(
            swimmer, scenarios=scenarios, Ma=Ma, cos_psi=cos_psi, to=to, Ma_bounds=Ma_bounds,
            cos_psi_bounds=cos_psi_bounds, N=N, degree=degree, scheme=scheme, slew=slew,
            settle=settle, n_settle=n_settle, init=init, T_max=T_max, substeps=substeps,
            homotopy=homotopy, regularisation=regularisation, max_iter=max_iter,
            verify_hold=verify_hold)
    t_start = time.perf_counter()
    prob = transition_problem(swimmer, Ma=Ma, cos_psi=cos_psi, to=to, Ma_bounds=Ma_bounds,
                              cos_psi_bounds=cos_psi_bounds, N=N, degree=degree,
                              scheme=scheme, substeps=substeps or 1, slew=slew, settle=settle,
                              n_settle=n_settle, scenarios=scenarios, T_max=T_max,
                              max_iter=max_iter)
    prob, T0, Mg, Cg, label, path = _design_guess(
        prob, init, T_hint=T if objective == "effort" else None, settle=settle,
        n_settle=n_settle, substeps=substeps)
    t_guess = time.perf_counter() - t_start
    ocp = prob.build()
    sol, solves, conv = run_homotopy(ocp, T0, Mg, Cg, objective=objective, homotopy=homotopy,
                                     regularisation=regularisation, T_max=prob.T_max,
                                     w0=ocp.guess(T0, Mg, Cg, path=path), T=T)
    return _result(prob, ocp, sol, solves, conv, objective=objective, init_label=label, T0=T0,
                   t_start=t_start, verify_hold=verify_hold,
                   extra={"guess_time": t_guess})


def _check_design_options(homotopy, robust_time, objective, T):
    if homotopy not in ("effort", "track"):
        raise InputError(f"homotopy must be 'effort' or 'track', got {homotopy!r}")
    if robust_time not in ("bisect", "direct"):
        raise InputError(f"robust_time must be 'bisect' or 'direct', got {robust_time!r}")
    if objective not in ("time", "effort"):
        raise InputError(f"objective must be 'time' or 'effort', got {objective!r}")
    if objective == "effort" and (T is None or not T > 0):
        raise InputError("objective 'effort' needs a fixed T > 0")


def _design_guess(prob, init, *, T_hint, settle, n_settle, substeps):
    """The initial guess of a design and the mesh that follows it: ``(prob, T0, Ma (N,),
    cos_psi (N,), label, path)``; the settling phase lengthened if the dwell guess needed it,
    its mesh following the guess's motion (:func:`settle_mesh`) unless ``n_settle`` is given,
    ``substeps`` from :func:`auto_substeps` if ``None``; ``path`` the :func:`guess_path`."""
    T0, Mg, Cg, label, settle_g = _guess_control(prob, init, T_hint=T_hint,
                                                 fixed_settle=settle is not None)
    if settle is None and settle_g is not None:
        prob = dataclasses.replace(prob, settle=float(settle_g))
    if substeps is None:
        prob = dataclasses.replace(prob, substeps=auto_substeps(prob.ends[0], T0, prob.N))
    path = guess_path(prob.swimmers, prob.ends, T0, Mg, Cg, prob.settle)
    prob = prob.with_settle(prob.settle, n_settle, motion=path_motion(path, T0))
    return prob, T0, Mg, Cg, label, path


def auto_substeps(ends: Endpoints, T0: float, N: int, *, per_element: float = 2.5,
                  max_substeps: int = 4) -> int:
    """Collocation elements per control interval so that the fastest rate at the operating
    point (largest ``|eigenvalue|`` of either stable equilibrium) times an element's length
    at duration ``T0`` is at most ``per_element`` (swimmer A: 1; B: 2 at the guess for the
    transition to the faster branch, 1 to the slower, whose shorter optimum needs 3, the
    retry in :func:`design_transition_auto`).

    Parameters
    ----------
    ends : Endpoints
    T0 : float
        Duration of the guess.
    N : int
        Control intervals.
    per_element : float
        Largest ``rate x element length``.
    max_substeps : int

    Returns
    -------
    int
        In ``[1, max_substeps]``.

    Examples
    --------
    >>> from symswim.transition import endpoints
    >>> from symswim import load_swimmer
    >>> e = endpoints(load_swimmer("A"), Ma=0.015, cos_psi=0.01)
    >>> auto_substeps(e, 35.0, 10), auto_substeps(e, 1500.0, 10), auto_substeps(e, 5000.0, 10)
    (1, 2, 4)
    """
    w = max(float(np.max(np.abs(e.eigenvalues))) for e in ends.equilibria.stable)
    return int(np.clip(math.ceil(w * float(T0) / int(N) / per_element - 1e-9), 1,
                       max_substeps))


def design_transition_auto(swimmer: Swimmer, *, Ma: float, cos_psi: float,
                           to: str = "faster", Ma_bounds=None, cos_psi_bounds=None,
                           N: int = 50, init=None, homotopy: str = "effort",
                           substeps: int = 1, kinds=("combined", "jump"),
                           factors=(1.3, 1.0, 1.6), max_attempts: int = 6,
                           **kw) -> TransitionResult:
    """:func:`design_transition` with automatic retries (the CLI's default).

    First the given settings; if that design fails (Ipopt or the verification), the same
    settings from the dwell that lands deepest in its landing window
    (:func:`dwell_guess` with ``pick="deepest"``; the default guess is the shortest
    landing dwell, at the edge of the level); then retries
    with ``homotopy="track"``, the guess a baseline of ``kinds`` (``combined`` first: it
    lands for both of B's directions) at ``factors`` times its bisected shortest landing
    duration, and ``substeps`` raised to :func:`auto_substeps` of that duration (then to
    ``max(that + 1, 3)`` if it fails), up to ``max_attempts`` solves in total. Returns the first
    successful design, else the first attempt; ``stats["attempts"]`` lists
    ``(init, T_guess, substeps, homotopy, success, seconds)``.

    Parameters
    ----------
    swimmer, Ma, cos_psi, to, Ma_bounds, cos_psi_bounds, N, init, homotopy, substeps
        The first attempt's settings (:func:`design_transition`).
    kinds : sequence of str
        Baselines used as guesses of the retries.
    factors : sequence of float
        Multiples of a baseline's shortest landing duration tried as the guess's duration.
    max_attempts : int
        Solves in total.
    **kw
        Further options of :func:`design_transition`.

    Returns
    -------
    TransitionResult

    Examples
    --------
    Used as :func:`design_transition` (see there: swimmer A needs no retry, and
    ``stats["attempts"]`` then has one row); the options are checked before any solve:

    >>> from symswim import load_swimmer
    >>> design_transition_auto(load_swimmer("A"), Ma=0.015, cos_psi=0.01, homotopy="none")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: homotopy must be 'effort' or 'track', got 'none'
    """
    t0 = time.perf_counter()
    common = dict(Ma=Ma, cos_psi=cos_psi, to=to, Ma_bounds=Ma_bounds,
                  cos_psi_bounds=cos_psi_bounds, N=N, **kw)
    first = design_transition(swimmer, init=init, homotopy=homotopy, substeps=substeps,
                              **common)
    attempts = [(first.stats.get("init"), first.stats.get("T_init"), int(substeps), homotopy,
                 bool(first.success), time.perf_counter() - t0)]
    best = first
    explicit = init is not None and not isinstance(init, str)
    if not first.success and not kw.get("scenarios") and kw.get("objective", "time") == "time" \
            and not explicit:
        ends = first.endpoints
        Ma_b, cp_b = first.options["Ma_bounds"], first.options["cos_psi_bounds"]
        lam = float(abs(np.real(ends.target.eigenvalues)).min())
        settle0 = 3.0 / lam if kw.get("settle") is None else float(kw["settle"])
        deep = _deepest_dwell_retry(swimmer, first, common, settle0, homotopy, substeps) \
            if max_attempts > 1 else None
        if deep is not None:
            attempts.append(deep[1])
            best = deep[0] if deep[0].success else best
        plan = []
        for kind in dict.fromkeys(kinds) if not best.success else ():
            bl = _guess_baseline(swimmer, ends, kind, Ma_b, cp_b, 40 * settle0 / 3)
            if not bl.success:
                continue
            for f in factors:
                T0 = f * bl.T
                ss = max(int(substeps), auto_substeps(ends, T0, N))
                plan += [(kind, bl, T0, ss), (kind, bl, T0, max(ss + 1, 3))]
        for kind, bl, T0, ss in plan[: max(0, max_attempts - len(attempts))]:
            ts = time.perf_counter()
            if kind == "jump":
                Mg, Cg = _dwell_control(N, T0, bl.T, ends.Ma, bl.control.cos_psi[0], ends)
            else:
                c = baseline_control(kind, T0, Ma=ends.Ma, cos_psi=ends.cos_psi,
                                     Ma_bounds=Ma_b, cos_psi_bounds=cp_b, side=bl.side)
                Mg, Cg = (np.asarray(x, float) for x in c((np.arange(N) + 0.5) * T0 / N))
            label = f"{kind} ({bl.T:.4g}) x {T0 / bl.T:.2g}"
            r = design_transition(swimmer, init=(T0, Mg, Cg, label), homotopy="track",
                                  substeps=ss, **common)
            attempts.append((label, float(T0), ss, "track", bool(r.success),
                             time.perf_counter() - ts))
            if r.success:
                best = r
                break
    stats = dict(best.stats, attempts=attempts, wall_time=time.perf_counter() - t0)
    msg = best.message if len(attempts) == 1 else (
        f"{best.message} [attempt {len(attempts) if best.success else 1} of "
        f"{len(attempts)}: {best.stats.get('init')}, substeps {best.stats['substeps']}]")
    return dataclasses.replace(best, stats=stats, message=msg)


def _deepest_dwell_retry(swimmer, first, common, settle, homotopy, substeps):
    """The first retry of :func:`design_transition_auto`: the first attempt's settings from
    the dwell that lands deepest in its landing window (``dwell_guess(pick="deepest")``)
    instead of the shortest one, which ends at the edge of the level (B to the slower
    branch: from dwell grids of 200-500 points per window the shortest dwell's design failed
    for 2 of 5, the deepest's converged for all 5 in 78-110 iterations, docs/transitions.md,
    section 8c). ``(result, attempt row)``, or ``None`` if no dwell lands."""
    ts = time.perf_counter()
    ends, (Ma_b, cp_b) = first.endpoints, (first.options["Ma_bounds"],
                                           first.options["cos_psi_bounds"])
    g = _design_dwell([swimmer], [ends], [first.certificate], "jump", Ma_b, cp_b, settle,
                      fixed_settle=common.get("settle") is not None, pick="deepest")
    if not g.success:
        return None
    label = f"{g.label} (deepest)"
    Mg, Cg = _dwell_control(int(common["N"]), g.D, g.D, g.Ma, g.cos_psi, ends)
    r = design_transition(swimmer, init=(g.D, Mg, Cg, label), homotopy=homotopy,
                          substeps=substeps, **dict(common, settle=g.settle))
    return r, (label, float(g.D), int(substeps or 1), homotopy, bool(r.success),
               time.perf_counter() - ts)


def _resample(Mv, Cv, N):
    """Piecewise-constant values on ``len(Mv)`` equal intervals resampled onto ``N``."""
    Mv, Cv = np.asarray(Mv, float), np.asarray(Cv, float)
    idx = np.minimum(((np.arange(N) + 0.5) * len(Mv) / N).astype(int), len(Mv) - 1)
    return Mv[idx], Cv[idx]


def design_robust_transition(swimmer: Swimmer, *, scenarios, Ma: float, cos_psi: float,
                             to: str = "faster", Ma_bounds=None, cos_psi_bounds=None,
                             N: int = 40, rtol: float = 0.02, max_solves: int = 10,
                             T_hi: float | None = None, init=None, max_iter: int = 1000,
                             verify_hold=None, **kw) -> TransitionResult:
    """Robust near-minimum-time design over ``scenarios`` (and the nominal swimmer) on *one*
    built multi-scenario OCP.

    (1) The nominal minimum-time design gives the lower bracket ``T_lo`` (a robust design
    also steers the nominal swimmer). (2) The upper bracket: the shortest dwell that lands
    for every scenario (:func:`dwell_guess` over the ``jump`` corners; ``T_hi`` overrides),
    solved at fixed ``T`` with minimum control variation (lengthened x1.3 up to 3 times if
    it fails). (3) Bisection on ``[T_lo, T_hi]``: fixed-``T`` minimum-variation solves of the
    same OCP (only ``Tref`` and the bounds change; each started from the closest feasible
    design), a probe accepted if Ipopt converged and the verification settles on the target
    for every scenario, until ``(T_hi - T_lo) <= rtol T_hi`` or ``max_solves`` probes.
    (4) One free-``T`` minimum-time solve from the accepted design; kept if it converges,
    verifies on every scenario and is shorter. The returned ``T`` is an upper bound of the
    robust optimum (a failed probe may be a convergence failure).

    ``stats`` gains ``probes`` (``(T, success, iterations, seconds)``), ``T_lower``,
    ``T_nominal``, ``method = "bisect"`` and ``wall_time``.

    Parameters
    ----------
    swimmer : Swimmer
        The nominal swimmer.
    scenarios : list of Swimmer
        The other models the control must steer (e.g. :func:`perturbed_swimmers` with
        ``bistable_at``).
    Ma, cos_psi, to, Ma_bounds, cos_psi_bounds, N, init, max_iter, verify_hold
        As in :func:`design_transition`.
    rtol : float
        Relative width of the final bracket.
    max_solves : int
        Probes of the bisection.
    T_hi : float, optional
        Upper bracket (default the robust dwell).
    **kw
        Further options of :func:`design_transition` (``settle``, ``substeps``, ...).

    Returns
    -------
    TransitionResult
        Its ``scenario_verifications`` hold one verification per scenario (nominal first).

    Examples
    --------
    A robust design takes several OCP solves (about 6 s for A with two scenarios at ``N =
    10``); the cheap part is the multi-scenario problem it solves, with one endpoint pair and
    one basin certificate per scenario:

    >>> from symswim.transition import perturbed_swimmers, transition_problem
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> scenarios = perturbed_swimmers(A, 2, seed=1, bistable_at=(0.015, 0.01))
    >>> prob = transition_problem(A, Ma=0.015, cos_psi=0.01, N=10, scenarios=scenarios)
    >>> len(prob.swimmers), len(prob.ends), len(prob.certs), prob.build().layout.n_scenarios
    (3, 3, 3, 3)
    """
    t_start = time.perf_counter()
    for k in ("homotopy", "regularisation", "robust_time", "objective", "T"):
        kw.pop(k, None)
    common = dict(Ma=Ma, cos_psi=cos_psi, to=to, Ma_bounds=Ma_bounds,
                  cos_psi_bounds=cos_psi_bounds, N=N, verify_hold=verify_hold, **kw)
    nom = design_transition(swimmer, objective="time", init=init, max_iter=max_iter, **common)
    for k in ("verify_hold",):
        common.pop(k)
    sub = common.pop("substeps", 1) or 1
    prob = transition_problem(swimmer, scenarios=scenarios, max_iter=max_iter,
                              substeps=sub, **common)
    g = _design_dwell(prob.swimmers, prob.ends, prob.certs, "jump", prob.Ma_bounds,
                      prob.cos_psi_bounds, prob.settle,
                      fixed_settle=kw.get("settle") is not None)
    if g.success and g.settle != prob.settle and kw.get("settle") is None:
        prob = prob.with_settle(g.settle, kw.get("n_settle"))
    ocp = prob.build()
    lo = nom.T if nom.solver_success else 0.0
    hi = (g.D if g.success else 1.3 * nom.T) if T_hi is None else float(T_hi)
    Mg, Cg = _dwell_control(N, hi, hi, g.Ma, g.cos_psi, prob.ends[0]) if g.success else \
        (np.full(N, float(Ma)), np.full(N, float(cos_psi)))
    best, lo, hi, probes, solves = _bisect_robust(ocp, prob, lo, hi, Mg, Cg, rtol=rtol,
                                                  max_solves=max_solves,
                                                  verify_hold=verify_hold)
    res = _result(prob, ocp, best, solves, bool(best.success), objective="time",
                  init_label=g.label, T0=hi, t_start=t_start, verify_hold=verify_hold,
                  extra={"probes": probes, "T_lower": float(min(lo, best.T)),
                         "T_nominal": float(nom.T),
                         "method": "bisect"})
    stats = dict(res.stats, wall_time=time.perf_counter() - t_start,
                 iterations=res.stats["iterations"] + nom.stats["iterations"])
    msg = (f"robust bisection: T = {res.T:.4g} in [{lo:.4g}, {res.T:.4g}] after "
           f"{len(probes)} probes on one OCP ({stats['iterations']} Ipopt iterations, "
           f"{stats['wall_time']:.1f} s); accepted solve: {res.message}")
    return dataclasses.replace(res, stats=stats, message=msg)


def _bisect_robust(ocp, prob, lo, hi, Mg, Cg, *, rtol, max_solves, verify_hold):
    """Steps (2)-(4) of :func:`design_robust_transition` on the built multi-scenario OCP:
    ``(best solution, lo, hi, probes, solves)``."""
    N = prob.N
    probes, solves = [], []
    best = None

    def accepted(sol, T):
        if not sol.success:
            return False
        _, vers = verify_design(prob, np.linspace(0, T, N + 1), sol.Ma, sol.cos_psi,
                                hold=verify_hold)
        return bool(vers) and all(v.verified for v in vers)

    def probe(T, w0, kind):
        t0 = time.perf_counter()
        sol = ocp.solve(w0, Tref=T, Ts_bounds=(1.0, 1.0), weights=(0.0, 1.0, 0.0), kind=kind)
        solves.append(("effort", sol))
        ok = accepted(sol, T)
        probes.append((float(T), bool(ok), sol.iterations, time.perf_counter() - t0))
        return sol, ok

    for _ in range(4):   # a feasible upper bracket
        sol, ok = probe(hi, ocp.guess(hi, Mg, Cg), "near")
        if ok:
            best = sol
            break
        lo, hi = max(lo, hi), 1.3 * hi
    while best is not None and len(probes) < max_solves and hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        w0 = best.w.copy()
        w0[0] = 1.0
        sol, ok = probe(mid, w0, "fast")
        if ok:
            best, hi = sol, mid
        else:
            lo = mid
    if best is None:
        return solves[-1][1], lo, hi, probes, solves
    w0 = best.w.copy()   # one free-T minimum-time attempt from the accepted design
    w0[0] = 1.0
    sol = ocp.solve(w0, Tref=best.T, Ts_bounds=(1e-3, 3.0), weights=(1.0, 1e-3, 0.0),
                    kind="fast")
    solves.append(("time", sol))
    if sol.success and sol.T < best.T:
        ok = accepted(sol, sol.T)
        probes.append((float(sol.T), ok, sol.iterations, sol.seconds))
        if ok:
            best = sol
    return best, lo, hi, probes, solves

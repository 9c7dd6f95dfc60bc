"""Transitions between the two stable branches of a bistable swimmer: a direct-collocation
optimal control problem for ``Ma(t)``, ``cos psi(t)``, its independent verification, the
paper's hand-made handling paths (section 4.5) as baselines, and robustness to model errors.

Problem
-------
At ``(Ma0, cos psi0)`` the swimmer has two stable relative equilibria, the *source* (where it
is) and the *target* (where it should go). "faster" means the stable equilibrium with the
larger ``|v_ax|`` (the sign of ``v_ax`` only says which way along ``e_z`` the swimmer moves;
swimmers A and B have ``v_ax > 0`` on both branches). The control is piecewise constant on
``N`` intervals of equal length ``T/N``; after ``T`` it is held at ``(Ma0, cos psi0)`` and the
swimmer settles by itself, so a design only has to bring it *inside the target's basin*.

States and norm
---------------
The state is the quaternion ``q`` (4 components) with the paper's norm-restoring term
(eq. ode quat corrected, :func:`symswim.dynamics.quaternion_rhs`): ``|q| = 1`` is invariant
and attracting, so the collocation equations need no path constraint, and the Jacobian is not
singular (the reason the paper added the term). The radial mode (rate 1) is stiff compared
with the orientation rates (``<= Ma + sigma1``, ``~1e-2`` for swimmer A), which Radau
collocation (L-stable) absorbs without step restrictions.

Terminal condition: inside the basin, free of ``q / -q``
-------------------------------------------------------
Write ``Q = (I + [delta]x) Q*`` near the target ``Q*``; then ``d delta/dt = A delta`` with
``A = P [B*]x - Ma0 [e3*]x`` (checked against finite differences in the tests). The sign-free
error ``delta(q) = vee(skew(Q(q) Q*^T))`` (``= sin(angle) axis``, the same for ``q`` and
``-q``) and the Lyapunov function ``V = delta^T S delta`` with ``A^T S + S A = -I`` give a
region ``{V <= rho}`` that is invariant and converges to the target; ``rho`` is certified by
sampling ``dV/dt < 0`` of the *nonlinear* dynamics on nested ellipsoids
(:func:`basin_certificate`), and the angle is kept below 90 deg by ``(q . q*)^2 >= 1/2``.
The OCP includes a *settling phase* of fixed length ``settle`` at ``(Ma0, cos psi0)`` after
``T`` and puts the ellipsoid condition at its end: the state at ``T`` must flow into the
certified region within ``settle``. This is a margin against the separatrix (a state on the
basin boundary never arrives), and it lets ``T`` be much shorter than the time to reach the
ellipsoid itself, which the slow eigenvalues (``~2e-3`` for A) would make long.

Homotopy and mesh
-----------------
The initial guess is a baseline that lands (default jump-and-dwell; ``init="combined"`` etc.)
at 1.3 times its shortest landing duration, with the state guess from its simulation. Stage 1
keeps ``T`` at the guess's duration and minimises the control variation (``homotopy="effort"``)
or, for sensitive swimmers, first tracks the guess control (``homotopy="track"``, a proximal
step that only restores the collocation's feasibility near a guess that lands; the default
settling phase is then lengthened until the simulated guess ends inside the certified
region); the last stage minimises ``T``. ``substeps`` collocation elements per control
interval resolve fast tumbling without refining the control (swimmer B: rates up to ~0.5,
an oscillation period ~30 at the target, ``T`` ~ 75).

Robust design
-------------
``scenarios=[...]`` (e.g. :func:`perturbed_swimmers` with ``bistable_at``) adds one copy of
the state, the collocation equations and the terminal condition per scenario, all driven by
the same control; :func:`robustness` measures the success rate on fresh perturbed swimmers.
The free-``T`` problem over several scenarios stalls (Ipopt's iteration limit), so by default
a robust minimum-time design is found by bisection on a *fixed* ``T``
(:func:`design_robust_transition`): minimum-variation solves, each warm-started from the last
converged one, between the nominal optimum and a jump-and-dwell that lands for every
scenario; the returned design is the shortest Ipopt-converged one verified on every
scenario. A probe that fails may be a convergence failure rather than infeasibility, so the
``T`` found is an upper bound of the robust optimum.

Automatic retries
-----------------
:func:`design_transition_auto` (the CLI's default) retries a failed design with the tracking
homotopy, ``combined`` (then ``jump``) guesses at 1.3, 1.0, 1.6 times their shortest landing
duration and ``substeps`` from the fastest rate (:func:`auto_substeps`); this designs both of
swimmer B's transitions with the CLI's defaults.

Verification
------------
The designed piecewise-constant control, followed by a hold at ``(Ma0, cos psi0)``, is
integrated by :func:`symswim.dynamics.integrate` (Dormand–Prince, not the collocation
equations) and the end state classified against ``solve(...).stable``; the transition counts
as designed only if it settles on the target.

Baselines (paper section 4.5, figure of handling paths)
------------------------------------------------------
``fold``: ``cos psi`` ramps linearly to a bound (past the fold that kills the source branch)
and back; ``low-Ma``: straight to ``(Ma_lo, cos psi_side)`` and straight back; ``combined``:
``Ma`` down, ``cos psi`` to a side, ``Ma`` up, ``cos psi`` back (four equal legs); ``jump``:
``cos psi`` jumps to a bound, dwells, jumps back. Each is tried with both bounds/sides; its
shortest landing duration is found by a scan and bisection with simulation.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .errors import InputError, SolverError
from .swimmer import Swimmer

__all__ = ["Endpoints", "endpoints", "Certificate", "basin_certificate", "stability_matrix",
           "TransitionResult", "design_transition", "design_robust_transition",
           "design_transition_auto", "auto_substeps", "Verification",
           "verify",
           "baseline_control", "BaselineResult", "baseline_min_duration", "baselines",
           "BASELINES", "in_certified_region", "perturbed_swimmers", "RobustnessResult",
           "robustness",
           "v_ax_history"]

#: The paper's strategies and the simplest one.
BASELINES = ("fold", "low-Ma", "combined", "jump")

_IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}


# ---------------------------------------------------------------------------------------------
# Source, target, certificate
# ---------------------------------------------------------------------------------------------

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
    """

    Ma: float
    cos_psi: float
    source: object
    target: object
    source_index: int
    target_index: int
    equilibria: object
    to: str


def endpoints(swimmer: Swimmer, *, Ma: float, cos_psi: float, to: str = "faster") -> Endpoints:
    """The two stable equilibria at ``(Ma, cos_psi)``; ``to`` picks the target by ``|v_ax|``.

    Raises :class:`InputError` unless there are exactly two stable equilibria."""
    from .equilibria import solve

    if to not in ("faster", "slower"):
        raise InputError(f"--to must be 'faster' or 'slower', got {to!r}")
    eqs = solve(swimmer, float(Ma), float(cos_psi))
    st = eqs.stable
    if len(st) != 2:
        raise InputError(f"a transition needs a bistable point: {len(st)} stable equilibria at "
                         f"Ma = {Ma:g}, cos psi = {cos_psi:g}")
    fast = int(np.argmax([abs(e.v_ax) for e in st]))
    tgt = fast if to == "faster" else 1 - fast
    return Endpoints(Ma=float(Ma), cos_psi=float(cos_psi), source=st[1 - tgt], target=st[tgt],
                     source_index=1 - tgt, target_index=tgt, equilibria=eqs, to=to)


def _hat(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]], dtype=float)


def stability_matrix(swimmer: Swimmer, eq) -> np.ndarray:
    """``A = P [B]x - Ma [e3]x`` of equilibrium ``eq``: ``d delta/dt = A delta`` for
    ``Q = (I + [delta]x) Q*`` (body components)."""
    P = np.asarray(swimmer.P, dtype=float)
    return P @ _hat(eq.B) - eq.Ma * _hat(eq.e3)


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
    """

    S: np.ndarray
    rho: float
    rho_certified: float
    max_angle: float
    Qstar: np.ndarray
    q_star: np.ndarray
    n_samples: int


def _lyapunov(A):
    n = A.shape[0]
    M = np.kron(np.eye(n), A.T) + np.kron(A.T, np.eye(n))
    S = np.linalg.solve(M, -np.eye(n).reshape(-1)).reshape(n, n)
    return 0.5 * (S + S.T)


def _rotvec_to_R(w):
    """Rodrigues, vectorised: ``w`` (n, 3) -> (n, 3, 3)."""
    th = np.linalg.norm(w, axis=1)
    k = w / np.where(th > 0, th, 1.0)[:, None]
    K = np.zeros((w.shape[0], 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K = K - np.transpose(K, (0, 2, 1))
    s, c = np.sin(th)[:, None, None], np.cos(th)[:, None, None]
    return np.eye(3)[None] + s * K + (1 - c) * (K @ K)


def _vee_skew(R):
    return 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                           R[..., 1, 0] - R[..., 0, 1]], axis=-1)


def _fibonacci(n):
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    a = math.pi * (1 + 5 ** 0.5) * i
    return np.stack([r * np.cos(a), r * np.sin(a), z], axis=1)


def basin_certificate(swimmer: Swimmer, eq, *, n_dirs: int = 400, n_levels: int = 12,
                      max_angle: float = math.pi / 2, margin: float = 0.5) -> Certificate:
    """Largest ellipsoidal level set of ``V = delta^T S delta`` on which the sampled nonlinear
    ``dV/dt`` is negative (``n_dirs`` directions on ``n_levels`` nested shells), scaled by
    ``margin``. ``eq`` is a stable :class:`~symswim.equilibria.Equilibrium`."""
    A = stability_matrix(swimmer, eq)
    S = _lyapunov(A)
    Qs = np.asarray(eq.rotation, dtype=float)
    P = np.asarray(swimmer.P, dtype=float)
    Ma, cp = float(eq.Ma), float(eq.cos_psi)
    b = np.array([math.sqrt(max(1 - cp * cp, 0.0)), 0.0, cp])
    evals, evecs = np.linalg.eigh(S)
    U = _fibonacci(n_dirs) @ (evecs / np.sqrt(evals)).T   # V(U_i) = 1
    smax = math.sin(min(max_angle, math.pi / 2))
    levels = np.linspace(1.0 / n_levels, 1.0, n_levels)

    def ok(rho):
        d = (np.sqrt(rho) * levels[:, None, None] * U[None]).reshape(-1, 3)
        nd = np.linalg.norm(d, axis=1)
        if np.any(nd >= smax):
            return False
        w = d * (np.arcsin(nd) / np.where(nd > 0, nd, 1.0))[:, None]
        R = _rotvec_to_R(w)
        Q = R @ Qs
        e3, B = Q[:, :, 2], Q @ b
        u = Ma * e3 - B @ P.T
        dR = np.cross(u[:, :, None], R, axis=1)   # [u]x R, column by column
        dd = _vee_skew(dR)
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


# ---------------------------------------------------------------------------------------------
# Verification by an independent integrator
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class Verification:
    """Outcome of applying a control, then holding ``(Ma0, cos psi0)``, with Dormand–Prince.

    Attributes
    ----------
    verified : bool
        Settled on the target equilibrium.
    label : int
        Index into ``equilibria.stable`` of the equilibrium reached, ``-1`` if unconverged.
    q_final : ndarray (4,)
    distance : ndarray (2,)
        Sign-free distance of the end state to each stable equilibrium.
    t_end : float
        ``T + hold``.
    v_ax_source, v_ax_target, v_ax_final : float
        Axial velocities (units ``m B/(eta l^2)``); ``v_ax_final`` of the equilibrium reached
        (NaN if unconverged).
    message : str
    """

    verified: bool
    label: int
    q_final: np.ndarray
    distance: np.ndarray
    t_end: float
    v_ax_source: float
    v_ax_target: float
    v_ax_final: float
    message: str


def _hold_time(ends):
    lam = min(abs(np.real(e.eigenvalues)).min() for e in ends.equilibria.stable)
    return 12.0 / lam


def _with_hold(control, ends, hold):
    T = float(control.t[-1])
    from .dynamics import PiecewiseConstant

    return PiecewiseConstant(np.append(control.t, T + hold), np.append(control.Ma, ends.Ma),
                             np.append(control.cos_psi, ends.cos_psi))


def verify(swimmer: Swimmer, control, ends: Endpoints, *, hold: float | None = None,
           q0=None, rtol: float = 1e-8, atol: float = 1e-10, tol: float = 1e-2) -> Verification:
    """Integrate ``control`` (a :class:`~symswim.dynamics.PiecewiseConstant` on ``[0, T]``)
    from the source (or ``q0``), hold ``(Ma0, cos psi0)`` for ``hold`` (default 12 time
    constants of the slowest stable eigenvalue), classify the end state."""
    res = _simulate_batch(swimmer, [control], ends, hold=hold, q0=q0, rtol=rtol, atol=atol,
                          tol=tol)
    return res[0]


def _simulate_batch(swimmer, controls, ends, *, hold=None, q0=None, rtol=1e-8, atol=1e-10,
                    tol=1e-2):
    """Verify several controls of the same length ``K`` on one swimmer at once (the batch
    integrator shares one control, so controls are run one by one but cheaply)."""
    from .dynamics import classify, integrate

    hold = _hold_time(ends) if hold is None else float(hold)
    q0 = ends.source.quaternion if q0 is None else np.asarray(q0, dtype=float)
    out = []
    st = ends.equilibria.stable
    for c in controls:
        full = _with_hold(c, ends, hold)
        t_end = float(full.t[-1])
        win = 0.2 * hold
        r = integrate(swimmer, q0, Ma=full, cos_psi=None, t_end=t_end,
                      t_eval=[t_end - win], position=False, rtol=rtol, atol=atol)
        cls = classify(r.q_final, r.q[:, 0], ends.equilibria, tol=tol, window=win)
        lab = int(cls.labels[0])
        ok = bool(r.success[0]) and lab == ends.target_index
        vf = st[lab].v_ax if lab >= 0 else float("nan")
        msg = ("settled on the target" if ok else "settled on the source" if
               lab == ends.source_index else "did not settle on a stable equilibrium")
        out.append(Verification(verified=ok, label=lab, q_final=r.q_final[0],
                                distance=cls.distance[0], t_end=t_end,
                                v_ax_source=float(ends.source.v_ax),
                                v_ax_target=float(ends.target.v_ax), v_ax_final=float(vf),
                                message=msg))
    return out


# ---------------------------------------------------------------------------------------------
# Baselines
# ---------------------------------------------------------------------------------------------

def _bounds(Ma_bounds, cos_psi_bounds, sw):
    lo, hi = (0.0, None) if Ma_bounds is None else map(float, Ma_bounds)
    if hi is None:
        hi = float(np.linalg.norm(np.asarray(sw.P, dtype=float), 2))
    clo, chi = (-1.0, 1.0) if cos_psi_bounds is None else map(float, cos_psi_bounds)
    if not (0 <= lo < hi and -1 <= clo < chi <= 1):
        raise InputError(f"bad bounds: Ma in [{lo:g}, {hi:g}], cos psi in [{clo:g}, {chi:g}]"
                         " (need 0 <= lo < hi, -1 <= lo < hi <= 1)")
    return (lo, hi), (clo, chi)


def baseline_control(kind: str, duration: float, *, Ma: float, cos_psi: float,
                     Ma_bounds, cos_psi_bounds, side: int, pieces: int = 200):
    """A baseline path as a :class:`~symswim.dynamics.PiecewiseConstant` on ``[0, duration]``.

    ``side`` is ``+1`` (towards the upper ``cos psi`` bound) or ``-1`` (lower bound). Ramps are
    resolved with ``pieces`` constant pieces (midpoint values); ``low-Ma`` and ``combined`` go
    down to the lower ``Ma`` bound."""
    from .dynamics import PiecewiseConstant

    (mlo, _), (clo, chi) = Ma_bounds, cos_psi_bounds
    cside = chi if side > 0 else clo
    if kind == "jump":
        return PiecewiseConstant([0.0, duration], [Ma], [cside])
    t = np.linspace(0.0, duration, pieces + 1)
    s = 0.5 * (t[1:] + t[:-1]) / duration
    tri = 1 - np.abs(2 * s - 1)                      # 0 -> 1 -> 0
    if kind == "fold":
        M = np.full(pieces, Ma)
        C = cos_psi + (cside - cos_psi) * tri
    elif kind == "low-Ma":
        M = Ma + (mlo - Ma) * tri
        C = cos_psi + (cside - cos_psi) * tri
    elif kind == "combined":
        leg = np.minimum((4 * s).astype(int), 3)
        f = 4 * s - leg
        M = np.choose(leg, [Ma + (mlo - Ma) * f, np.full_like(s, mlo), mlo + (Ma - mlo) * f,
                            np.full_like(s, Ma)])
        C = np.choose(leg, [np.full_like(s, cos_psi), cos_psi + (cside - cos_psi) * f,
                            np.full_like(s, cside), cside + (cos_psi - cside) * f])
    else:
        raise InputError(f"unknown baseline {kind!r}; choose from {', '.join(BASELINES)}")
    return PiecewiseConstant(t, np.clip(M, mlo, None), np.clip(C, clo, chi))


@dataclasses.dataclass(frozen=True, eq=False)
class BaselineResult:
    """Shortest landing duration of one baseline (both sides tried).

    Attributes
    ----------
    kind : str
    success : bool
        Some duration up to ``max_duration`` lands on the target.
    T : float
        Shortest landing duration found (NaN if none), to relative accuracy ``rtol``.
    side : int
        ``+1`` or ``-1`` (the ``cos psi`` bound used).
    control : PiecewiseConstant or None
        The baseline at duration ``T``.
    verification : Verification or None
    n_simulations : int
    message : str
    """

    kind: str
    success: bool
    T: float
    side: int
    control: object
    verification: object
    n_simulations: int
    message: str


def baseline_min_duration(swimmer: Swimmer, ends: Endpoints, kind: str, *, Ma_bounds,
                          cos_psi_bounds, max_duration: float, n_scan: int = 12,
                          rtol: float = 1e-2, hold: float | None = None) -> BaselineResult:
    """Shortest duration for which baseline ``kind`` lands on the target: a geometric scan of
    ``n_scan`` durations up to ``max_duration`` finds the first landing one, then bisection
    (simulation each time) refines it to relative accuracy ``rtol``."""
    best = None
    nsim = 0
    grid = max_duration * np.geomspace(1e-2, 1.0, n_scan)

    def lands(D, side):
        c = baseline_control(kind, D, Ma=ends.Ma, cos_psi=ends.cos_psi, Ma_bounds=Ma_bounds,
                             cos_psi_bounds=cos_psi_bounds, side=side)
        return verify(swimmer, c, ends, hold=hold).verified, c

    for side in (+1, -1):
        prev = 0.0
        for D in grid:
            nsim += 1
            if best is not None and D >= best[0]:
                break
            if lands(D, side)[0]:
                lo, hi = prev, D
                while hi - lo > rtol * hi:
                    mid = 0.5 * (lo + hi)
                    nsim += 1
                    lo, hi = (lo, mid) if lands(mid, side)[0] else (mid, hi)
                if best is None or hi < best[0]:
                    best = (hi, side)
                break
            prev = D
    if best is None:
        return BaselineResult(kind=kind, success=False, T=float("nan"), side=0, control=None,
                              verification=None, n_simulations=nsim,
                              message=f"{kind}: no duration <= {max_duration:g} lands on the "
                                      "target")
    ok, c = lands(best[0], best[1])
    ver = verify(swimmer, c, ends, hold=hold)
    return BaselineResult(kind=kind, success=True, T=float(best[0]), side=best[1], control=c,
                          verification=ver, n_simulations=nsim + 1,
                          message=f"{kind}: lands for durations >= {best[0]:.4g}")


def baselines(swimmer: Swimmer, ends: Endpoints, *, Ma_bounds, cos_psi_bounds,
              max_duration: float | None = None, kinds=BASELINES, **kw) -> dict:
    """:func:`baseline_min_duration` for each of ``kinds``; ``{kind: BaselineResult}``.
    ``max_duration`` defaults to 40 time constants of the slowest stable eigenvalue."""
    if max_duration is None:
        max_duration = _hold_time(ends) / 12.0 * 40.0
    return {k: baseline_min_duration(swimmer, ends, k, Ma_bounds=Ma_bounds,
                                     cos_psi_bounds=cos_psi_bounds, max_duration=max_duration,
                                     **kw) for k in kinds}


# ---------------------------------------------------------------------------------------------
# The OCP
# ---------------------------------------------------------------------------------------------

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


def _colloc(degree, scheme):
    import casadi as ca

    tau = np.append(0.0, ca.collocation_points(degree, scheme))
    d = degree
    C = np.zeros((d + 1, d + 1))
    D = np.zeros(d + 1)
    for j in range(d + 1):
        p = np.poly1d([1.0])
        for r in range(d + 1):
            if r != j:
                p *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        D[j] = p(1.0)
        dp = np.polyder(p)
        for r in range(d + 1):
            C[j, r] = dp(tau[r])
    return tau, C, D


_BASELINE_CACHE: dict = {}


def _guess_baseline(swimmer, ends, kind, Ma_b, cp_b, max_duration):
    """:func:`baseline_min_duration` for the initial guess, memoised per swimmer object and
    operating point (retries and bisection probes reuse it; B's costs ~1 min)."""
    key = (id(swimmer), ends.Ma, ends.cos_psi, ends.to, kind, tuple(Ma_b), tuple(cp_b),
           round(float(max_duration), 6))
    hit = _BASELINE_CACHE.get(key)
    if hit is not None and hit[0] is swimmer:
        return hit[1]
    bl = baseline_min_duration(swimmer, ends, kind, Ma_bounds=Ma_b, cos_psi_bounds=cp_b,
                               max_duration=max_duration, n_scan=10, rtol=2e-2)
    if len(_BASELINE_CACHE) > 64:
        _BASELINE_CACHE.clear()
    _BASELINE_CACHE[key] = (swimmer, bl)
    return bl


def _initial_guess(swimmer, ends, Ma_b, cp_b, N, settle, T_hint=None, init=None):
    """Control guess on N intervals and its duration: by default the fastest jump-and-dwell
    that lands, dwelling 1.3 times longer; ``init`` a baseline name: that baseline at 1.3
    times its shortest landing duration (sampled at the interval midpoints)."""
    if init is not None and not isinstance(init, str):
        return init
    kind = "jump" if init is None else init
    if kind not in BASELINES:
        raise InputError(f"init must be one of {', '.join(BASELINES)} or (T0, Ma, cos_psi, "
                         f"label), got {init!r}")
    bl = _guess_baseline(swimmer, ends, kind, Ma_b, cp_b, 40 * settle / 3)
    if not bl.success:
        T0 = settle if T_hint is None else T_hint
        return T0, np.full(N, ends.Ma), np.full(N, ends.cos_psi), "constant"
    T0 = 1.3 * bl.T if T_hint is None else float(T_hint)
    if kind != "jump":
        c = baseline_control(kind, T0, Ma=ends.Ma, cos_psi=ends.cos_psi, Ma_bounds=Ma_b,
                             cos_psi_bounds=cp_b, side=bl.side)
        Mag, cpg = c((np.arange(N) + 0.5) * T0 / N)
        return T0, np.asarray(Mag, float), np.asarray(cpg, float), f"{kind} ({bl.T:.4g})"
    cside = bl.control.cos_psi[0]
    # dwell at the bound for bl.T*1.3 (or the fixed T), then back
    Mag = np.full(N, ends.Ma)
    cpg = np.where(np.arange(N) < max(1, int(round(N * min(1.0, 1.3 * bl.T / T0)))),
                   cside, ends.cos_psi)
    return T0, Mag, cpg, f"jump-and-dwell ({bl.T:.4g})"


def _quat_R(q):
    q1, q2, q3, q4 = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [q1**2 - q2**2 - q3**2 + q4**2, 2 * (q1 * q2 - q3 * q4), 2 * (q1 * q3 + q2 * q4)],
        [2 * (q1 * q2 + q3 * q4), -q1**2 + q2**2 - q3**2 + q4**2, 2 * (q2 * q3 - q1 * q4)],
        [2 * (q1 * q3 - q2 * q4), 2 * (q2 * q3 + q1 * q4), -q1**2 - q2**2 + q3**2 + q4**2]])


def in_certified_region(cert: Certificate, q, *, fraction: float = 1.0) -> bool:
    """Whether ``q`` (either sign) lies in ``{V <= fraction rho}`` of ``cert`` (and within
    its angle bound)."""
    q = np.asarray(q, dtype=float)
    d = _vee_skew(_quat_R(q) @ cert.Qstar.T)
    c = float(q @ cert.q_star) ** 2 / float(q @ q)
    return bool(d @ cert.S @ d <= fraction * cert.rho
                and c >= math.cos(min(2 * cert.max_angle, math.pi / 2) / 2) ** 2)


def _settle_for_guess(swimmers, ends_all, certs, T0, Mag, cpg, settle, factors=(1, 1.5, 2.25,
                                                                                3.375)):
    """Shortest ``factor * settle`` after which the guess control (simulated) has brought every
    scenario into 80 % of its certified region: the default settling phase is lengthened so
    that the initial guess is (nearly) feasible for the terminal condition."""
    from .dynamics import PiecewiseConstant, integrate

    N = len(Mag)
    tev = [T0 + f * settle for f in factors]
    ok = np.ones(len(factors), dtype=bool)
    for s, e, c in zip(swimmers, ends_all, certs):
        full = _with_hold(PiecewiseConstant(np.linspace(0, T0, N + 1), Mag, cpg), e,
                          factors[-1] * settle)
        r = integrate(s, e.source.quaternion, Ma=full, cos_psi=None, t_end=tev[-1],
                      t_eval=tev, position=False, rtol=1e-8, atol=1e-10)
        ok &= [in_certified_region(c, q, fraction=0.8) for q in r.q[0]]
    k = int(np.argmax(ok)) if ok.any() else 0
    return float(factors[k] * settle)


def design_transition(swimmer: Swimmer, *, Ma: float, cos_psi: float, to: str = "faster",
                      Ma_bounds=None, cos_psi_bounds=None, N: int = 50, degree: int = 3,
                      scheme: str = "radau", objective: str = "time", T: float | None = None,
                      slew=None, settle: float | None = None, n_settle: int | None = None,
                      scenarios=None, init=None, T_max: float | None = None,
                      substeps: int = 1, homotopy: str = "effort",
                      regularisation: float = 1e-3, max_iter: int = 1000,
                      verify_hold: float | None = None,
                      robust_time: str = "bisect") -> TransitionResult:
    """Design a transition between the stable branches at ``(Ma, cos_psi)`` by direct
    collocation (CasADi Opti + Ipopt).

    Parameters
    ----------
    swimmer : Swimmer
    Ma, cos_psi : float
        The bistable operating point (both ends of the transition).
    to : {"faster", "slower"}
        Target: the stable equilibrium with larger (smaller) ``|v_ax|``.
    Ma_bounds, cos_psi_bounds : (lo, hi)
        Box on the control (default ``[0, sigma1]``, ``[-1, 1]``).
    N : int
        Control intervals (the control is constant on each, of length ``T/N``).
    substeps : int
        Collocation elements per control interval (the state mesh is ``N * substeps``
        elements on ``[0, T]``): resolves fast tumbling (large ``Ma``) without refining the
        control.
    degree, scheme : int, {"radau", "legendre"}
        Collocation polynomial in each interval.
    objective : {"time", "effort"}
        Minimum ``T``; or fixed ``T`` (required) and minimum control variation
        ``sum ((dMa / dMa_range)^2 + (dcos psi / dcos psi_range)^2)`` over the jumps, including
        those from and back to ``(Ma, cos_psi)``.
    slew : (float, float), optional
        Bounds on ``|dMa/dt|``, ``|dcos psi/dt|`` (per unit ``t_c``), as jumps between
        consecutive intervals divided by ``T/N`` (including from and back to the operating
        point).
    settle : float, optional
        Settling phase after ``T`` at ``(Ma, cos_psi)``, collocated on ``n_settle`` intervals
        (default: about ``settle |lambda|_max / 2``, 20 to 400), at whose end the state must
        lie in the certified region. Default 3 time constants of the target's slowest
        eigenvalue; with ``homotopy="track"`` lengthened (x1.5, up to x3.4) until the
        simulated initial guess ends in 80 % of the certified region (so that the guess the
        first stage tracks is nearly feasible).
    scenarios : list of Swimmer, optional
        Robust design: the control must work for each (the nominal swimmer is added first).
    init : str or (T0, Ma (N,), cos_psi (N,), label), optional
        Initial guess of the control (the state guess is its simulation): a baseline name
        (``"jump"``, default, ``"combined"``, ...: 1.3 times its shortest landing duration) or
        explicit values.
    T_max : float, optional
        Upper bound on ``T`` (default 50 time constants).
    homotopy : {"effort", "track"}
        First stage at the guess's duration: minimum control variation (``"effort"``), or
        a proximal stage that tracks the guess control (``"track"``: restores the
        collocation's feasibility near a guess that lands, for sensitive swimmers such as B),
        followed directly by the minimum-time stage (or the minimum-variation one).
    regularisation : float
        Weight of the control variation added to ``T / T0`` in the minimum-time objective
        (damps chattering on singular arcs).
    robust_time : {"bisect", "direct"}
        With ``scenarios`` and ``objective="time"``: ``"bisect"`` (default) shrinks a fixed
        ``T`` by bisection on the feasibility of minimum-variation solves
        (:func:`design_robust_transition`; every returned design is Ipopt-converged);
        ``"direct"`` solves the free-``T`` problem over all scenarios at once (often stalls).

    Returns
    -------
    TransitionResult
        ``success = False`` with Ipopt's statuses if a stage fails: the minimum-time stage
        is retried once with 10 times the regularisation; if it fails again after the first
        stage converged, the stage-1 design (at the initial guess's duration) is kept;
        otherwise the last iterate.
    """
    import casadi as ca

    from .dynamics import PiecewiseConstant, integrate, quaternion_rhs
    from .symbolic import quat_to_rot

    if homotopy not in ("effort", "track"):
        raise InputError(f"homotopy must be 'effort' or 'track', got {homotopy!r}")
    if robust_time not in ("bisect", "direct"):
        raise InputError(f"robust_time must be 'bisect' or 'direct', got {robust_time!r}")
    if scenarios and objective == "time" and robust_time == "bisect":
        return design_robust_transition(
            swimmer, scenarios=scenarios, Ma=Ma, cos_psi=cos_psi, to=to, Ma_bounds=Ma_bounds,
            cos_psi_bounds=cos_psi_bounds, N=N, degree=degree, scheme=scheme, slew=slew,
            settle=settle, n_settle=n_settle, init=init, T_max=T_max, substeps=substeps,
            homotopy=homotopy, regularisation=regularisation, max_iter=max_iter,
            verify_hold=verify_hold)
    if objective not in ("time", "effort"):
        raise InputError(f"objective must be 'time' or 'effort', got {objective!r}")
    if scheme not in ("radau", "legendre"):
        raise InputError(f"scheme must be 'radau' or 'legendre', got {scheme!r}")
    N, degree = int(N), int(degree)
    if N < 1 or not 1 <= degree <= 9 or int(substeps) < 1:
        raise InputError("need N >= 1, substeps >= 1 and 1 <= degree <= 9")
    if objective == "effort" and (T is None or not T > 0):
        raise InputError("objective 'effort' needs a fixed T > 0")
    Ma_b, cp_b = _bounds(Ma_bounds, cos_psi_bounds, swimmer)
    if not (Ma_b[0] <= Ma <= Ma_b[1] and cp_b[0] <= cos_psi <= cp_b[1]):
        raise InputError("the operating point lies outside the bounds")
    swimmers = [swimmer] + list(scenarios or [])
    ends_all = [endpoints(s, Ma=Ma, cos_psi=cos_psi, to=to) for s in swimmers]
    ends = ends_all[0]
    certs = [basin_certificate(s, e.target) for s, e in zip(swimmers, ends_all)]
    lam = min(abs(np.real(e.target.eigenvalues)).min() for e in ends_all)
    auto_settle = settle is None
    settle = 3.0 / lam if settle is None else float(settle)
    T_max = 50.0 / lam if T_max is None else float(T_max)

    T0, Mag, cpg, init_label = _initial_guess(swimmer, ends, Ma_b, cp_b, N, settle,
                                              T_hint=T if objective == "effort" else None,
                                              init=init)
    if auto_settle and homotopy == "track":
        settle = _settle_for_guess(swimmers, ends_all, certs, T0, Mag, cpg, settle)
    tau, Cc, Dc = _colloc(degree, scheme)
    t_start = time.perf_counter()
    Tref = float(T0)
    if n_settle is None:   # resolve the target's oscillations and decay in the settling phase
        w = max(float(np.max(np.abs(e.target.eigenvalues))) for e in ends_all)
        n_settle = int(np.clip(math.ceil(settle * w / 2.0), 20, 400))
    h_s = settle / n_settle
    ns = int(substeps)
    NE = N * ns          # collocation elements of the control phase
    K = NE + n_settle
    # initial state guess: simulate the guess control and the settling phase
    t_nodes = np.concatenate([np.linspace(0, T0, NE + 1),
                              T0 + h_s * np.arange(1, n_settle + 1)])
    t_col = (t_nodes[:-1, None] + np.diff(t_nodes)[:, None] * tau[None, 1:]).reshape(-1)
    tev = np.unique(np.concatenate([t_nodes, t_col]))
    full = _with_hold(PiecewiseConstant(np.linspace(0, T0, N + 1), Mag, cpg), ends, settle)
    guess = {"Ts": 1.0, "UM": Mag, "UC": cpg}
    for i, (s, e) in enumerate(zip(swimmers, ends_all)):
        sim = integrate(s, e.source.quaternion, Ma=full, cos_psi=None, t_end=float(tev[-1]),
                        t_eval=tev, position=False, rtol=1e-6, atol=1e-9)
        qg = sim.q[0]
        guess[f"X{i}"] = qg[np.searchsorted(tev, t_nodes).clip(0, tev.size - 1)].T
        for k in range(K):
            tk = t_nodes[k] + (t_nodes[k + 1] - t_nodes[k]) * tau[1:]
            guess[f"C{i}_{k}"] = qg[np.searchsorted(tev, tk).clip(0, tev.size - 1)].T
    rhs = [quaternion_rhs(s) for s in swimmers]
    dM, dC = Ma_b[1] - Ma_b[0], cp_b[1] - cp_b[0]

    def build(free_T, w_reg, track=False):
        opti = ca.Opti()
        v = {"Ts": opti.variable() if free_T else None}
        Tvar = Tref * v["Ts"] if free_T else Tref
        if free_T:
            opti.subject_to(opti.bounded(1e-3, v["Ts"], T_max / Tref))
        v["UM"], v["UC"] = opti.variable(N), opti.variable(N)
        opti.subject_to(opti.bounded(Ma_b[0], v["UM"], Ma_b[1]))
        opti.subject_to(opti.bounded(cp_b[0], v["UC"], cp_b[1]))
        UMx = ca.vertcat(Ma, v["UM"], Ma)
        UCx = ca.vertcat(cos_psi, v["UC"], cos_psi)
        jumps = ca.sumsqr(ca.diff(UMx) / dM) + ca.sumsqr(ca.diff(UCx) / dC)
        if slew is not None:
            sM, sC = map(float, slew)
            h = Tvar / N
            opti.subject_to(opti.bounded(-sM * h, ca.diff(UMx), sM * h))
            opti.subject_to(opti.bounded(-sC * h, ca.diff(UCx), sC * h))
        for i, (e, cert, f) in enumerate(zip(ends_all, certs, rhs)):
            X = v[f"X{i}"] = opti.variable(4, K + 1)
            opti.subject_to(X[:, 0] == e.source.quaternion)
            for k in range(K):
                if k < NE:
                    hk, uM, uC = Tvar / NE, v["UM"][k // ns], v["UC"][k // ns]
                else:
                    hk, uM, uC = h_s, Ma, cos_psi
                Xc = v[f"C{i}_{k}"] = opti.variable(4, degree)
                Z = ca.horzcat(X[:, k], Xc)
                for r in range(1, degree + 1):
                    opti.subject_to(Z @ Cc[:, r] == hk * f(Z[:, r], uM, uC))
                opti.subject_to(X[:, k + 1] == Z @ Dc)
            # terminal condition: the certified region of the target, sign-free
            qT = X[:, K]
            R = quat_to_rot(qT) @ ca.DM(cert.Qstar.T)
            dlt = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
            opti.subject_to(ca.bilin(ca.DM(cert.S), dlt, dlt) <= cert.rho)
            opti.subject_to(ca.dot(qT, ca.DM(cert.q_star)) ** 2 / ca.dot(qT, qT)
                            >= math.cos(min(2 * cert.max_angle, math.pi / 2) / 2) ** 2)
        obj = (v["Ts"] if free_T else 0) + w_reg * jumps
        if track:   # proximal homotopy step: stay near the (near-feasible) guess control
            obj = obj + 1e2 * (ca.sumsqr((v["UM"] - Mag) / dM) + ca.sumsqr((v["UC"] - cpg) / dC))
        opti.minimize(obj)
        opti.solver("ipopt", dict(_IPOPT), {"max_iter": int(max_iter), "tol": 1e-8})
        return opti, v, Tvar

    # stage 1: minimum effort at the guess's duration (a homotopy step from the guess, which
    # is near-feasible); stage 2: minimum time warm-started from stage 1
    stages = [(False, 1.0, False)]
    if homotopy == "track":
        stages = [(False, 1e-2, True)] + (stages if objective == "effort" else [])
    if objective == "time":
        stages.append((True, regularisation, False))
    iters, statuses = 0, []
    retried = False
    while stages:
        free_T, w_reg, track = stages.pop(0)
        opti, v, Tvar = build(free_T, w_reg, track)
        for name, var in v.items():
            if var is not None and name in guess:
                opti.set_initial(var, guess[name])
        try:
            sol = opti.solve()
            solver_ok, get, stats = True, sol.value, sol.stats()
        except RuntimeError:
            solver_ok, get, stats = False, opti.debug.value, opti.stats()
        iters += int(stats.get("iter_count", 0))
        statuses.append(str(stats.get("return_status", "unknown")))
        vals = {name: np.asarray(get(var), dtype=float) for name, var in v.items()
                if var is not None}
        vals["Ts"] = float(vals["Ts"]) if free_T else 1.0
        Tval = Tref * vals["Ts"]
        if not solver_ok and free_T and not retried and len(statuses) > 1:
            # one retry of the minimum-time stage from the last converged stage, with 10x
            # the regularisation (damps the chattering that stalls it on sensitive swimmers)
            retried = True
            stages.insert(0, (True, 10.0 * w_reg, False))
            continue
        if not solver_ok:
            if len(statuses) > 1:   # keep the converged stage-1 design, report the failure
                vals = {k: guess[k] for k in vals}
                Tval = Tref * float(guess["Ts"])
            break
        guess.update(vals)
    Mv = np.clip(vals["UM"].reshape(-1), Ma_b[0], Ma_b[1])
    Cv = np.clip(vals["UC"].reshape(-1), cp_b[0], cp_b[1])
    qn = vals["X0"].T[: NE + 1: ns]
    status = " / ".join(statuses)
    solve_time = time.perf_counter() - t_start
    t = np.linspace(0.0, Tval, N + 1)
    vers = ()
    ver = None
    if Tval > 0 and np.all(np.isfinite(Mv)) and np.all(np.isfinite(Cv)):
        ctrl = PiecewiseConstant(t, np.maximum(Mv, 0.0), np.clip(Cv, -1, 1))
        vers = tuple(verify(s, ctrl, e, hold=verify_hold) for s, e in zip(swimmers, ends_all))
        ver = vers[0]
    else:
        ctrl = None
    verified = bool(vers) and all(v.verified for v in vers)
    msg = f"Ipopt: {status} ({iters} iterations, {solve_time:.2f} s)"
    if ver is not None:
        msg += "; verification: " + ("settled on the target" if verified else
                                     f"{sum(v.verified for v in vers)}/{len(vers)} scenarios "
                                     f"settled on the target ({ver.message} nominally)")
    return TransitionResult(
        success=solver_ok and verified, solver_success=solver_ok, message=msg, T=Tval, t=t,
        Ma=Mv, cos_psi=Cv, control=ctrl, verification=ver, scenario_verifications=vers,
        endpoints=ends, certificate=certs[0], settle=settle, q_nodes=qn,
        stats={"solve_time": solve_time, "iterations": iters, "return_status": status,
               "N": N, "substeps": ns, "degree": degree, "scheme": scheme,
               "objective": objective,
               "n_scenarios": len(swimmers), "init": init_label, "T_init": float(T0)},
        options={"Ma_bounds": Ma_b, "cos_psi_bounds": cp_b, "slew": slew,
                 "n_settle": n_settle, "regularisation": regularisation})


def auto_substeps(ends: Endpoints, T0: float, N: int, *, per_element: float = 2.5,
                  max_substeps: int = 4) -> int:
    """Collocation elements per control interval so that the fastest rate at the operating
    point (largest ``|eigenvalue|`` of either stable equilibrium) times an element's length
    at duration ``T0`` is at most ``per_element`` (swimmer A: 1; B: 2 at the guess for the
    transition to the faster branch, 1 to the slower, whose shorter optimum needs 3, the
    retry in :func:`design_transition_auto`)."""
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

    First the given settings; if that design fails (Ipopt or the verification), retries
    with ``homotopy="track"``, the guess a baseline of ``kinds`` (``combined`` first: it
    lands for both of B's directions) at ``factors`` times its bisected shortest landing
    duration, and ``substeps`` raised to :func:`auto_substeps` of that duration (then to
    ``max(that + 1, 3)`` if it fails), up to ``max_attempts`` solves in total. Returns the first
    successful design, else the first attempt; ``stats["attempts"]`` lists
    ``(init, T_guess, substeps, homotopy, success, seconds)``."""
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
        plan = []
        for kind in dict.fromkeys(kinds):
            bl = _guess_baseline(swimmer, ends, kind, Ma_b, cp_b, 40 * settle0 / 3)
            if not bl.success:
                continue
            for f in factors:
                T0 = f * bl.T
                ss = max(int(substeps), auto_substeps(ends, T0, N))
                plan += [(kind, bl, T0, ss), (kind, bl, T0, max(ss + 1, 3))]
        for kind, bl, T0, ss in plan[: max(0, max_attempts - 1)]:
            ts = time.perf_counter()
            if kind == "jump":
                Mg = np.full(N, ends.Ma)
                Cg = np.where(np.arange(N) < max(1, int(round(N * min(1.0, bl.T / T0)))),
                              bl.control.cos_psi[0], ends.cos_psi)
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


def _resample(Mv, Cv, N):
    """Piecewise-constant values on ``len(Mv)`` equal intervals resampled onto ``N``."""
    Mv, Cv = np.asarray(Mv, float), np.asarray(Cv, float)
    idx = np.minimum(((np.arange(N) + 0.5) * len(Mv) / N).astype(int), len(Mv) - 1)
    return Mv[idx], Cv[idx]


def design_robust_transition(swimmer: Swimmer, *, scenarios, Ma: float, cos_psi: float,
                             to: str = "faster", Ma_bounds=None, cos_psi_bounds=None,
                             N: int = 40, rtol: float = 0.02, max_solves: int = 8,
                             probe_iter: int = 300, T_hi: float | None = None,
                             init=None, max_iter: int = 1000, **kw) -> TransitionResult:
    """Robust near-minimum-time design: bisection on a fixed ``T``.

    The free-``T`` problem over several scenarios tends to stall (chattering, a degenerate
    time direction); fixed-``T`` minimum-variation problems (``objective="effort"``) converge.
    So: (1) the nominal minimum-time design gives a lower bracket ``T_lo`` (a robust design
    also steers the nominal swimmer; its ``T`` is at least the nominal optimum, locally);
    (2) a fixed-``T`` solve over all scenarios at ``T_hi`` (default: the initial guess's
    duration, 1.3 times the shortest landing jump-and-dwell; lengthened x1.3 up to 3 times
    if it fails) gives a feasible design; (3) bisection on ``[T_lo, T_hi]``, each probe
    warm-started from the closest feasible design (its control values time-scaled), keeps the
    shortest ``T`` whose solve converged *and* verified on every scenario, until
    ``(T_hi - T_lo) <= rtol T_hi`` or ``max_solves`` probes. Probes stop after
    ``probe_iter`` Ipopt iterations (an infeasible ``T`` would otherwise run to
    ``max_iter``).

    Returns the accepted design (``success`` as in :func:`design_transition`);
    ``stats`` gains ``probes`` (list of ``(T, success, iterations, seconds)``),
    ``solve_time`` (sum of all Ipopt stages including the nominal one), ``iterations``
    (sum), ``T_lower`` (the final lower bracket) and ``method = "bisect"``."""
    t_start = time.perf_counter()
    common = dict(Ma=Ma, cos_psi=cos_psi, to=to, Ma_bounds=Ma_bounds,
                  cos_psi_bounds=cos_psi_bounds, N=N, verify_hold=kw.pop("verify_hold", None),
                  **kw)
    nom = design_transition(swimmer, objective="time", init=init, max_iter=max_iter, **common)
    solve_time, iters = nom.stats["solve_time"], nom.stats["iterations"]
    probes = []
    lo = nom.T if nom.solver_success else 0.0
    hi = float(nom.stats["T_init"]) if T_hi is None else float(T_hi)
    warm = (nom.Ma, nom.cos_psi) if nom.control is not None else None
    best = None

    def probe(T, cap):
        nonlocal solve_time, iters
        t0 = time.perf_counter()
        guess = (T, *_resample(*warm, N), "warm") if warm is not None else init
        r = design_transition(swimmer, scenarios=scenarios, objective="effort", T=T,
                              init=guess, max_iter=cap, **common)
        solve_time += r.stats["solve_time"]
        iters += r.stats["iterations"]
        probes.append((float(T), bool(r.success), r.stats["iterations"],
                       time.perf_counter() - t0))
        return r

    first_guess = init
    if T_hi is None and init is None:
        # upper bracket: jump-and-dwell held for the whole of T_hi = 1.3 x the longest
        # shortest landing jump over all scenarios (the guess then lands for each of them)
        ends0 = nom.endpoints
        Ma_b, cp_b = nom.options["Ma_bounds"], nom.options["cos_psi_bounds"]
        bls = []
        for s in [swimmer] + list(scenarios):
            e = endpoints(s, Ma=Ma, cos_psi=cos_psi, to=to)
            lam = abs(np.real(e.target.eigenvalues)).min()
            bls.append(_guess_baseline(s, e, "jump", Ma_b, cp_b, 40.0 / lam))
        ok = [b for b in bls if b.success]
        if ok:
            hi = 1.3 * max(b.T for b in ok)
            side = bls[0].side if bls[0].success else ok[0].side
            first_guess = (hi, np.full(N, ends0.Ma),
                           np.full(N, cp_b[1] if side > 0 else cp_b[0]),
                           f"jump-and-dwell over the scenarios ({hi / 1.3:.4g})")
    for _ in range(4):   # a feasible upper bracket
        if first_guess is not None and not isinstance(first_guess, str):
            warm_save, init_save = warm, init
            warm, init = None, (hi, *first_guess[1:])
            r = probe(hi, max_iter)
            warm, init = warm_save, init_save
        else:
            r = probe(hi, max_iter)
        if r.success:
            best, warm = r, (r.Ma, r.cos_psi)
            break
        lo, hi = max(lo, hi), 1.3 * hi
    while best is not None and len(probes) < max_solves and hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        r = probe(mid, probe_iter)
        if r.success:
            best, warm, hi = r, (r.Ma, r.cos_psi), mid
        else:
            lo = mid
    if best is None:
        best = r
    stats = dict(best.stats, solve_time=solve_time, iterations=iters, probes=probes,
                 T_lower=float(lo), T_nominal=float(nom.T), objective="time",
                 method="bisect", wall_time=time.perf_counter() - t_start)
    msg = (f"robust bisection: T = {best.T:.4g} in [{lo:.4g}, {best.T:.4g}] after "
           f"{len(probes)} fixed-T solves ({iters} Ipopt iterations, {solve_time:.1f} s); "
           f"accepted solve: {best.message}")
    return dataclasses.replace(best, stats=stats, message=msg)


# ---------------------------------------------------------------------------------------------
# Robustness
# ---------------------------------------------------------------------------------------------

def perturbed_swimmers(swimmer: Swimmer, n: int, *, rel: float = 0.03,
                       angle_deg: float = 3.0, seed=None, bistable_at=None) -> list:
    """``n`` swimmers with ``M12``, ``M22`` multiplied entrywise by ``1 + rel * xi``
    (``xi`` standard normal; ``M22`` re-symmetrised, ``rel`` is the relative standard deviation
    of each entry) and the magnetisation turned by ``angle_deg`` (exactly) about a random axis
    perpendicular to it.

    ``bistable_at = (Ma, cos_psi)``: draw until ``n`` swimmers bistable there are found (for
    the scenarios of a robust design; at most ``20 n`` draws)."""
    if bistable_at is not None:
        out, k = [], 0
        rng_seed = np.random.SeedSequence(seed)
        while len(out) < int(n) and k < 20 * int(n):
            s = perturbed_swimmers(swimmer, 1, rel=rel, angle_deg=angle_deg,
                                   seed=rng_seed.spawn(1)[0])[0]
            k += 1
            try:
                endpoints(s, Ma=bistable_at[0], cos_psi=bistable_at[1])
            except InputError:
                continue
            out.append(s)
        return out
    rng = np.random.default_rng(seed)
    M12 = np.asarray(swimmer.M12, dtype=float)
    M22 = np.asarray(swimmer.M22, dtype=float)
    m = np.asarray(swimmer.magnetisation, dtype=float)
    out = []
    for _ in range(int(n)):
        A = M12 * (1 + rel * rng.standard_normal((3, 3)))
        E = rng.standard_normal((3, 3))
        B = M22 * (1 + rel * 0.5 * (E + E.T))
        a = rng.standard_normal(3)
        a -= a.dot(m) * m / m.dot(m)
        a /= np.linalg.norm(a)
        ang = math.radians(angle_deg)
        mp = math.cos(ang) * m / np.linalg.norm(m) + math.sin(ang) * a
        out.append(Swimmer.from_mobility(A, B, mp))
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class RobustnessResult:
    """Success of one control on perturbed swimmers.

    Attributes
    ----------
    n : int
        Perturbed swimmers tried.
    n_bistable : int
        Those still bistable at ``(Ma0, cos psi0)`` (the others are skipped).
    successes : int
    rate : float
        ``successes / n_bistable``.
    ci : (float, float)
        95% Wilson interval.
    rel, angle_deg : float
    seed : int or None
    """

    n: int
    n_bistable: int
    successes: int
    rate: float
    ci: tuple
    rel: float
    angle_deg: float
    seed: object


def robustness(swimmer: Swimmer, control, *, Ma: float, cos_psi: float, to: str, n: int = 20,
               rel: float = 0.03, angle_deg: float = 3.0, seed=0,
               swimmers=None) -> RobustnessResult:
    """Apply ``control`` to ``n`` perturbed swimmers (:func:`perturbed_swimmers`) starting at
    their own source equilibrium (the one matching the nominal source by ``|v_ax|`` order);
    count those settling on their target."""
    from .dynamics import wilson_interval

    sws = perturbed_swimmers(swimmer, n, rel=rel, angle_deg=angle_deg, seed=seed) \
        if swimmers is None else list(swimmers)
    nb = ok = 0
    for s in sws:
        try:
            e = endpoints(s, Ma=Ma, cos_psi=cos_psi, to=to)
        except InputError:
            continue
        nb += 1
        ok += int(verify(s, control, e).verified)
    lo, hi = wilson_interval(ok, max(nb, 1))
    return RobustnessResult(n=len(sws), n_bistable=nb, successes=ok,
                            rate=ok / nb if nb else float("nan"), ci=(float(lo), float(hi)),
                            rel=float(rel), angle_deg=float(angle_deg), seed=seed)


def v_ax_history(swimmer: Swimmer, control, ends: Endpoints, *, hold: float, n_out: int = 600):
    """``(t, q, v_ax)`` along ``control`` followed by ``hold``: ``v_ax = e_z . dx/dt`` (lab
    frame, the instantaneous axial velocity; equals the equilibrium's ``v_ax`` at rest)."""
    from .dynamics import Dynamics, integrate

    full = _with_hold(control, ends, hold)
    t_end = float(full.t[-1])
    tev = np.linspace(0.0, t_end, n_out)
    r = integrate(swimmer, ends.source.quaternion, Ma=full, cos_psi=None, t_end=t_end,
                  t_eval=tev, position=False, rtol=1e-8, atol=1e-10)
    q = r.q[0]
    _, cp = full(tev)
    dyn = Dynamics(swimmer)
    v = dyn.lab_velocity_numpy(q.T, cp, np.zeros_like(tev))[2]
    return r.t, q, v

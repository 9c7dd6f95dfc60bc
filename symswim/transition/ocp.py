"""The transition OCP on the builder of :mod:`symswim.ocp`: its variable layout, one solve, the
built problem (a free-duration phase and the settling hold, one quaternion system per
scenario, the certified-region terminal condition) and the primal guesses (simulated paths).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import NamedTuple

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..dynamics import PiecewiseConstant, integrate, quaternion_rhs
from ..errors import InputError
from ..ocp import OCPBuilder, Phase, collocation
from ..swimmer import Swimmer
from ..symbolic import quat_to_rot
from .baselines import with_hold
from .endpoints import Endpoints

__all__ = [
    "OCPLayout", "OCPSolution", "TransitionOCP", "psi_rhs", "guess_path", "path_motion",
    "GuessPath", "PathMotion", "TERMINAL_FRACTION", "GUESS_FRACTION",
]


#: Default terminal level of a solve, as a fraction of the certified ``rho`` (itself half the
#: largest sampled level): a margin for the collocation error of the settling phase. With 1.0,
#: B's minimum-time optimum to the faster branch at N = 100, 200 (T = 38.58) rode the basin
#: boundary and failed the verification; with 0.5 it is verified (T = 38.58), and A's and the
#: cluster's T grow by 0.06-0.9 % (docs/transitions.md, section 8). The MPC uses 0.5 too.
TERMINAL_FRACTION = 0.5

#: Level a dwell guess must reach at the end of its settling phase, as a fraction of the
#: certified ``rho``: 80 % of the terminal level, so that the guess meets the OCP's terminal
#: constraint with a margin (the MPC's re-initialisation takes 80 % of its own level too). It
#: was 80 % of the certified level, above the terminal level once that was halved: the
#: shortest landing dwell then ended just outside the terminal set, and B's design to the
#: slower branch became a matter of round-off (of 6 starts perturbed by 1e-13, one failed
#: every stage and every retry, 385 s; the other 5 reached T = 28.2776). From a guess inside
#: the set these starts and the unperturbed one converge in 44 iterations to T = 19.198 (to
#: 1e-13); A's and B-faster's designs keep their optima (docs/transitions.md, section 8c).
GUESS_FRACTION = 0.8 * TERMINAL_FRACTION


#: Iteration cap of the adaptive-barrier attempts (see ``TransitionOCP.solver``).
_FAST_ITER = 80


#: Initial barrier parameter and iteration cap of the ``"near"`` solver (a start close to
#: feasibility: the dwell guess lands and is collocated on a mesh that follows it). Ipopt's
#: default ``mu_init = 0.1`` with controls on their bounds (bang-bang guesses) pushes them
#: into the interior with the first step and loses the guess's feasibility (B to the faster
#: branch: 300 iterations, no convergence; with ``1e-4``: 59). Measured in
#: docs/transitions.md.
_NEAR_MU, _NEAR_ITER = 1e-4, 400


@dataclasses.dataclass(frozen=True, eq=False)
class OCPLayout:
    """Where the decision variables sit in the NLP vector ``w`` of a :class:`TransitionOCP`.

    ``w = (Ts, UM (N), UC (N), Z_0, ..., Z_{S-1})`` with ``T = Tref * Ts`` and, per scenario,
    ``Z_i`` the ``4 x n_points`` state at the collocation points in time order (column-major):
    point ``k (d + 1) + r`` is node ``tau_r`` of element ``k`` (``r = 0`` its start), the last
    point the end of the settling phase. Elements ``0 .. NE-1`` (``NE = N substeps``) cover
    ``[0, T]``, the ``n_settle`` others the settling phase of fixed length ``settle``.

    Attributes
    ----------
    N, substeps, degree, n_settle, n_scenarios : int
    tau : ndarray (degree + 1,)
        ``0`` and the collocation points on ``[0, 1]``.
    settle : float
    n_points : int
        ``K (degree + 1) + 1`` with ``K = NE + n_settle``.
    n_w : int

    Examples
    --------
    The layout of A's problem at ``N = 10`` (degree 3, 20 settling elements):

    >>> from symswim.transition import transition_problem
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> L = prob.build().layout
    >>> L.N, L.NE, L.K, L.n_points, L.n_w, L.tau.round(4).tolist()
    (10, 10, 30, 121, 505, [0.0, 0.1551, 0.6449, 1.0])
    >>> w = L.pack(1.0, [0.015] * 10, [0.5] * 10, [L.times(40.0)[:, None].repeat(4, axis=1)])
    >>> u = L.unpack(w)
    >>> u["Ts"], u["cos_psi"].round(12).tolist()[:2], u["Z"][0].shape
    (1.0, [0.5, 0.5], (121, 4))
    >>> float(L.times(40.0)[L.node_index()][-1])
    40.0
    """

    N: int
    substeps: int
    degree: int
    n_settle: int
    n_scenarios: int
    tau: np.ndarray
    settle: float
    h_settle: tuple = ()

    @property
    def settle_lengths(self) -> np.ndarray:
        """Lengths of the ``n_settle`` settling elements (uniform unless ``h_settle``)."""
        if len(self.h_settle):
            return np.asarray(self.h_settle, dtype=float)
        return np.full(self.n_settle, self.settle / self.n_settle)

    @property
    def NE(self) -> int:
        return self.N * self.substeps

    @property
    def K(self) -> int:
        return self.NE + self.n_settle

    @property
    def n_points(self) -> int:
        return self.K * (self.degree + 1) + 1

    @property
    def n_w(self) -> int:
        return 1 + 2 * self.N + self.n_scenarios * 4 * self.n_points

    def z_slice(self, i: int) -> slice:
        a = 1 + 2 * self.N + i * 4 * self.n_points
        return slice(a, a + 4 * self.n_points)

    def times(self, T: float) -> np.ndarray:
        """Times of the state points for control duration ``T``."""
        NE = self.NE
        hs = self.settle_lengths
        starts = np.concatenate([np.arange(NE) * (T / NE),
                                 T + np.concatenate([[0.0], np.cumsum(hs)[:-1]])])
        h = np.concatenate([np.full(NE, T / NE), hs])
        t = (starts[:, None] + h[:, None] * self.tau[None, :]).reshape(-1)
        return np.append(t, T + self.settle)

    def node_index(self) -> np.ndarray:
        """Point indices of the control-interval boundaries ``0 .. N``."""
        return np.arange(self.N + 1) * self.substeps * (self.degree + 1)

    def unpack(self, w) -> dict:
        """``{"Ts", "Ma" (N,), "psi" (N,), "cos_psi" (N,), "Z": [(n_points, 4)] per
        scenario}`` (the NLP holds ``psi``, the angle, not its cosine)."""
        w = np.asarray(w, dtype=float).reshape(-1)
        N = self.N
        psi = w[1 + N:1 + 2 * N].copy()
        return {"Ts": float(w[0]), "Ma": w[1:1 + N].copy(), "psi": psi, "cos_psi": np.cos(psi),
                "Z": [w[self.z_slice(i)].reshape(self.n_points, 4)
                      for i in range(self.n_scenarios)]}

    def pack(self, Ts, Ma, cos_psi, Z) -> np.ndarray:
        """Inverse of :meth:`unpack` (``cos_psi`` given, ``psi = arccos`` stored)."""
        w = np.empty(self.n_w)
        w[0] = Ts
        w[1:1 + self.N] = Ma
        w[1 + self.N:1 + 2 * self.N] = np.arccos(np.clip(np.asarray(cos_psi, float), -1, 1))
        for i, z in enumerate(Z):
            w[self.z_slice(i)] = np.asarray(z, dtype=float).reshape(-1)
        return w


@dataclasses.dataclass(frozen=True, eq=False)
class OCPSolution:
    """One solve of a :class:`TransitionOCP`.

    Attributes
    ----------
    success : bool
        The one success rule of :func:`symswim.nlp.ipopt_status` (finite iterate).
    message : str
        Ipopt's status and iteration count, and why it failed.
    status : str
    T : float
    Ma, cos_psi : ndarray (N,)
    w, lam_x, lam_g : ndarray
        Primal and dual solution (warm start of the next solve).
    iterations : int
    seconds : float
        Wall time of the ``nlpsol`` call.
    t_nlp : float
        Of which in NLP function evaluations (``t_wall_nlp_*``).

    Examples
    --------
    One minimum-time solve of A's OCP from the jump-and-dwell guess (``cos psi = 1`` held for
    the shortest landing dwell, :func:`dwell_guess`):

    >>> from symswim.transition import corners, dwell_guess, transition_problem
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> import numpy as np
    >>> ocp = prob.build()
    >>> g = dwell_guess(prob.swimmers, prob.ends, prob.certs, corners=[(0.015, 1.0)],
    ...                 settle=prob.settle, D_max=40 * prob.settle / 3)
    >>> sol = ocp.solve(ocp.guess(g.D, np.full(10, g.Ma), np.full(10, g.cos_psi)), Tref=g.D,
    ...                 kind="near")
    >>> sol.success, sol.status, round(sol.T, 2), sol.Ma.shape, sol.w.shape
    (True, 'Solve_Succeeded', 35.09, (10,), (505,))
    """

    success: bool
    message: str
    status: str
    T: float
    Ma: np.ndarray
    cos_psi: np.ndarray
    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    iterations: int
    seconds: float
    t_nlp: float

    def as_dict(self) -> dict:
        """JSON-ready summary (the controls as lists; not the primal and dual vectors)."""
        return {"success": self.success, "message": self.message, "status": self.status,
                "T": self.T, "Ma": self.Ma.tolist(), "cos_psi": self.cos_psi.tolist(),
                "iterations": self.iterations, "seconds": self.seconds, "t_nlp": self.t_nlp}


class TransitionOCP:
    """The transition OCP, built once, solved many times (design, homotopy, bisection, MPC).

    Direct Radau/Legendre collocation (coefficients from ``casadi.collocation_coeff``) of the
    quaternion ODE of each scenario, one piecewise-constant control ``(Ma, cos psi)`` on ``N``
    intervals shared by all scenarios, ``substeps`` elements per interval, a settling phase of
    ``n_settle`` elements at ``(Ma0, cos psi0)`` and the certified-region terminal condition.
    The NLP is written in SX (expanded, exact Hessian); everything that changes between solves
    is an NLP parameter or a bound: the start states (fixed variables), the duration scale
    ``Tref`` and the bounds on ``Ts = T / Tref`` (fixed for fixed-``T`` solves), the objective
    weights, the tracked control and the fraction of the certified level ``rho``.

    Objective ``w_T Ts + w_reg sum(jumps^2) + w_track |U - U_track|^2`` (jumps including those
    from and back to the operating point, normalised by the bound ranges).

    Parameters
    ----------
    swimmers : list of Swimmer
        Scenarios (the nominal one first).
    ends : list of Endpoints
    certs : list of Certificate
    N, substeps, degree, scheme, n_settle, settle
        Mesh; see :func:`design_transition`.
    Ma_bounds, cos_psi_bounds : (float, float)
    slew : (float, float) or None
    max_iter : int
    linear_solver : str
        Ipopt's linear solver (``"mumps"``, shipped with the casadi wheel).

    Examples
    --------
    Built by :meth:`TransitionProblem.build`; a fixed-``T`` minimum-variation solve (weights
    ``(0, 1, 0)``, ``Ts`` fixed to 1) at the dwell guess's duration, then minimum time from it:

    >>> from symswim.transition import transition_problem
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> import numpy as np
    >>> ocp = prob.build()
    >>> ocp.layout.n_scenarios, ocp.symbolic, ocp.psi_bounds
    (1, 'MX', (0.0, 3.141592653589793))
    >>> T0 = 53.34
    >>> w0 = ocp.guess(T0, np.full(10, 0.015), np.full(10, 1.0))
    >>> fixed = ocp.solve(w0, Tref=T0, Ts_bounds=(1.0, 1.0), weights=(0.0, 1.0, 0.0))
    >>> fixed.success, round(fixed.T, 2)
    (True, 53.34)
    >>> fast = ocp.solve(fixed.w, Tref=T0, kind="fast")
    >>> fast.success, round(fast.T, 2)
    (True, 35.09)
    """

    def __init__(self, swimmers, ends, certs, *, N, substeps=1, degree=3, scheme="radau",
                 n_settle, settle, Ma_bounds, cos_psi_bounds, slew=None, max_iter=1000,
                 linear_solver="mumps", symbolic="MX", h_settle=None):
        t0 = time.perf_counter()
        colloc = collocation(int(degree), scheme)
        self.layout = L = OCPLayout(N=int(N), substeps=int(substeps), degree=int(degree),
                                    n_settle=int(n_settle), n_scenarios=len(swimmers),
                                    tau=colloc.tau, settle=float(settle),
                                    h_settle=() if h_settle is None else
                                    tuple(map(float, h_settle)))
        if len(L.h_settle) not in (0, L.n_settle):
            raise InputError(f"h_settle has {len(L.h_settle)} lengths, n_settle = {n_settle}")
        self.swimmers, self.ends, self.certs = list(swimmers), list(ends), list(certs)
        self.Ma_bounds = tuple(map(float, Ma_bounds))
        self.cos_psi_bounds = tuple(map(float, cos_psi_bounds))
        #: bounds of the NLP's variable psi = arccos(cos psi) (decreasing in cos psi)
        self.psi_bounds = (math.acos(min(1.0, self.cos_psi_bounds[1])),
                           math.acos(max(-1.0, self.cos_psi_bounds[0])))
        self.max_iter, self.linear_solver = int(max_iter), str(linear_solver)
        if symbolic not in ("MX", "expand", "SX"):
            raise InputError(f"symbolic must be 'MX', 'expand' or 'SX', got {symbolic!r}")
        self.symbolic = symbolic
        b = self._builder(colloc)
        for sw, cert in zip(self.swimmers, self.certs):
            self._terminal(b, b.add_system(psi_rhs(sw), nx=4), cert)
        self._objective(b, slew)
        self.ocp = b.build(name="transition")
        self.solver("cold")
        self.build_time = time.perf_counter() - t0

    def _builder(self, colloc):
        """The phases (``T = Tref Ts`` free, then the settling hold at ``(Ma0, psi0)``), the
        control box and the parameters ``(Tref, weights (3), rho_fraction, track (2 N))``."""
        L, e0 = self.layout, self.ends[0]
        phases = [Phase(N=L.N, substeps=L.substeps, scale="Tref", bounds=(-np.inf, np.inf)),
                  Phase(N=L.n_settle, duration=L.settle, lengths=L.h_settle or None,
                        hold=(float(e0.Ma), math.acos(float(e0.cos_psi))))]
        return OCPBuilder(phases, nu=2, colloc=colloc, symbolic=self.symbolic,
                          u_bounds=((self.Ma_bounds[0], self.psi_bounds[0]),
                                    (self.Ma_bounds[1], self.psi_bounds[1])),
                          parameters={"Tref": 1, "weights": 3, "rho_fraction": 1,
                                      "track": 2 * L.N})

    @staticmethod
    def _terminal(b, states, cert):
        """The certified-region condition at the end of the settling phase: ``V(q) <=
        rho_fraction rho`` and the angle to the target below ``2 max_angle`` (at most 90
        deg), sign-free."""
        qT = states.final
        R = quat_to_rot(qT) @ ca.DM(cert.Qstar.T)
        dlt = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
        b.add_constraint(ca.bilin(ca.DM(cert.S), dlt, dlt) - b.param("rho_fraction") * cert.rho,
                         -np.inf, 0.0)
        b.add_constraint(ca.dot(qT, ca.DM(cert.q_star)) ** 2 / ca.dot(qT, qT),
                         math.cos(min(2 * cert.max_angle, math.pi / 2) / 2) ** 2, np.inf)

    def _objective(self, b, slew):
        """``w_T Ts + w_reg jumps + w_track |U - U_track|^2`` (in ``(Ma, cos psi)``, normalised
        by the bound ranges) and the slew constraints."""
        N = self.layout.N
        e0 = self.ends[0]
        Ma0, cp0 = float(e0.Ma), float(e0.cos_psi)
        dM = self.Ma_bounds[1] - self.Ma_bounds[0]
        dC = self.cos_psi_bounds[1] - self.cos_psi_bounds[0]
        U = b.controls(0)
        Ts, UM, UC = b.variable("durations")[0], U[0, :].T, ca.cos(U[1, :].T)
        dUM = ca.diff(ca.vertcat(Ma0, UM, Ma0))
        dUC = ca.diff(ca.vertcat(cp0, UC, cp0))
        if slew is not None:
            sM, sC = map(float, slew)
            h = b.duration(0) / N
            for du, s in ((dUM, sM), (dUC, sC)):
                b.add_constraint(du - s * h, -np.inf, 0.0)
                b.add_constraint(du + s * h, 0.0, np.inf)
        jumps = ca.sumsqr(dUM / dM) + ca.sumsqr(dUC / dC)
        tr, wt = b.param("track"), b.param("weights")
        track = ca.sumsqr((UM - tr[:N]) / dM) + ca.sumsqr((UC - tr[N:]) / dC)
        b.minimise(wt[0] * Ts + wt[1] * jumps + wt[2] * track)

    def solver(self, kind: str = "cold"):
        """The ``nlpsol`` Function, built on first use: ``"cold"`` (Ipopt's monotone barrier
        update, ``max_iter``), ``"near"`` (the same from a small initial barrier,
        ``_NEAR_MU``, at most ``_NEAR_ITER`` iterations: the first attempt from a landing
        guess), ``"fast"`` (adaptive barrier update, at most ``_FAST_ITER`` iterations) or
        ``"warm"`` (warm-start point from given multipliers, small initial barrier); the
        ``"transition"`` (and ``"warm"``) presets of :mod:`symswim.nlp`."""
        extra = {"cold": {}, "warm": {},
                 "fast": {"ipopt.mu_strategy": "adaptive",
                          "ipopt.max_iter": min(self.max_iter, _FAST_ITER)},
                 "near": {"ipopt.mu_init": _NEAR_MU,
                          "ipopt.max_iter": min(self.max_iter, _NEAR_ITER)}}
        if kind not in extra:
            raise InputError(f"solver kind must be cold, near, fast or warm, got {kind!r}")
        presets = ("transition", "warm") if kind == "warm" else ("transition",)
        return self.ocp.solver(kind, *presets, max_iter=self.max_iter,
                               **{"ipopt.linear_solver": self.linear_solver}, **extra[kind])

    def solve(self, w0, *, Tref: float, q0=None, Ts_bounds=(1e-3, 50.0), weights=(1.0, 1e-3,
              0.0), track=None, rho_fraction: float = TERMINAL_FRACTION, warm=None,
              kind: str = "cold") -> OCPSolution:
        """Solve from the primal guess ``w0`` (``layout.pack``).

        ``q0``: start quaternion per scenario (default each scenario's source); ``Ts_bounds``:
        bounds on ``T / Tref`` (equal for a fixed ``T``); ``weights = (w_T, w_reg,
        w_track)``; ``track = (Ma (N,), cos_psi (N,))`` tracked by the last term; ``warm =
        (lam_x, lam_g)`` uses the warm-started solver, else ``kind`` (see :meth:`solver`)."""
        N = self.layout.N
        q0 = [e.source.quaternion for e in self.ends] if q0 is None else q0
        lbw, ubw = self.ocp.bounds(x0=q0)
        lbw[0], ubw[0] = Ts_bounds
        tM, tC = (np.zeros(N), np.zeros(N)) if track is None else track
        p = np.concatenate([[Tref, *weights, rho_fraction], tM, tC])
        if warm is not None:
            kind = "warm"
        self.solver(kind)
        r = self.ocp.solve(w0, lbw=lbw, ubw=ubw, p=p, kind=kind, warm=warm)
        wv = r.w
        return OCPSolution(success=r.success, message=r.message, status=r.status,
                           T=float(Tref * wv[0]), Ma=wv[1:1 + N].copy(),
                           cos_psi=np.cos(wv[1 + N:1 + 2 * N]), w=wv, lam_x=r.lam_x,
                           lam_g=r.lam_g, iterations=r.iterations, seconds=r.seconds,
                           t_nlp=r.t_nlp)

    def guess(self, T0: float, Ma, cos_psi, *, q0=None, path=None) -> np.ndarray:
        """Primal guess at duration ``T0`` (``Ts = 1`` for ``Tref = T0``): the control and the
        state of each scenario simulated under it (then the settling phase), interpolated at
        the collocation points; ``path`` a :func:`guess_path` of this control (else
        simulated here)."""
        L = self.layout
        if path is None:
            path = guess_path(self.swimmers, self.ends, T0, Ma, cos_psi, L.settle, q0=q0)
        t = np.clip(L.times(float(T0)), 0.0, path[0][-1])
        Z = [_hermite(path[0], q, dq, t) for q, dq in zip(path[1], path[2])]
        return L.pack(1.0, Ma, cos_psi, Z)

    def shifted(self, sol: OCPSolution, dt: float, Tnew: float) -> np.ndarray:
        """Primal guess for ``Tref = Tnew`` from ``sol`` advanced by ``dt`` (MPC warm start):
        control and states interpolated at ``dt + (new times scaled to the remaining
        duration)``."""
        L = self.layout
        old = L.unpack(sol.w)
        T = sol.T
        tn = L.times(float(Tnew))
        to = L.times(T)
        # new control interval midpoints mapped onto the old plan's time axis
        mids = dt + (np.arange(L.N) + 0.5) * (max(T - dt, 1e-9) / L.N)
        k = np.clip((mids / T * L.N).astype(int), 0, L.N - 1)
        Ma, cp = old["Ma"][k], old["cos_psi"][k]
        s = (T - dt) / Tnew if Tnew > 0 else 1.0
        tq = np.where(tn <= Tnew, dt + tn * s, tn - Tnew + T)
        Z = [np.stack([np.interp(tq, to, z[:, c]) for c in range(4)], axis=1)
             for z in old["Z"]]
        return L.pack(1.0, Ma, cp, Z)


def psi_rhs(swimmer: Swimmer) -> ca.Function:
    """CasADi Function ``(q[4], Ma, psi) -> dq/dt``: :func:`symswim.dynamics.quaternion_rhs`
    with the cone angle ``psi`` as input instead of ``cos psi``.

    The right-hand side is affine in the field ``B = Q (sin psi, 0, cos psi)``, so ``f(q, Ma,
    psi) = a + sin psi b + cos psi c`` with ``a + c = f(q, Ma, 1)``, ``a - c = f(q, Ma, -1)``,
    ``a + b = f(q, Ma, 0)`` (three evaluations of the module's function, exact). In ``cos
    psi`` the dynamics contain ``sqrt(1 - cos^2 psi)``, whose derivatives are infinite at
    ``|cos psi| = 1``: with the default bounds ``[-1, 1]`` the optimum (and the bang-bang
    guess) sits there and Ipopt fails (swimmer B, docs/transitions.md); in ``psi`` the
    dynamics are smooth everywhere.

    Parameters
    ----------
    swimmer : Swimmer

    Returns
    -------
    casadi.Function
        ``(q, Ma, psi) -> dq``.

    Examples
    --------
    The same right-hand side as in ``cos psi``:

    >>> import math
    >>> import numpy as np
    >>> from symswim import load_swimmer
    >>> from symswim.dynamics import quaternion_rhs
    >>> A = load_swimmer("A")
    >>> q = [0.1, 0.2, 0.3, 0.9]
    >>> a = np.asarray(psi_rhs(A)(q, 0.015, math.acos(0.3)))
    >>> bool(np.allclose(a, np.asarray(quaternion_rhs(A)(q, 0.015, 0.3)), rtol=0, atol=1e-15))
    True
    """
    f = quaternion_rhs(swimmer)
    q, M, P = ca.SX.sym("q", 4), ca.SX.sym("Ma"), ca.SX.sym("psi")
    fp, fm, f0 = f(q, M, 1.0), f(q, M, -1.0), f(q, M, 0.0)
    a, c = 0.5 * (fp + fm), 0.5 * (fp - fm)
    return ca.Function("psi_rhs", [q, M, P], [ca.cse(a + ca.sin(P) * (f0 - a) + ca.cos(P) * c)],
                       ["q", "Ma", "psi"], ["dq"])


class GuessPath(NamedTuple):
    """What :func:`guess_path` returns: sample times ``t`` (n,) and, per scenario, the
    quaternions ``q`` (n, 4) and their rates ``dq`` (n, 4).

    Examples
    --------
    >>> import numpy as np
    >>> p = GuessPath(t=np.zeros(3), q=[np.zeros((3, 4))], dq=[np.zeros((3, 4))])
    >>> len(p.q), p.t.shape
    (1, (3,))
    """

    t: np.ndarray
    q: list
    dq: list


class PathMotion(NamedTuple):
    """What :func:`path_motion` returns: times from ``T0`` and the speed ``max |dq/dt|``.

    Examples
    --------
    >>> import numpy as np
    >>> PathMotion(t=np.zeros(1), speed=np.ones(1)).speed.tolist()
    [1.0]
    """

    t: np.ndarray
    speed: np.ndarray


def guess_path(swimmers: Sequence[Swimmer], ends_all: Sequence[Endpoints], T0: float,
               Ma: ArrayLike, cos_psi: ArrayLike, settle: float, *,
               q0: Sequence[ArrayLike] | None = None, n: int | None = None
               ) -> GuessPath:
    """Simulation of a guess: the piecewise-constant control ``(Ma, cos_psi)`` on ``N`` equal
    intervals of ``[0, T0]``, then ``(Ma0, cos psi0)`` for ``settle``, each scenario from its
    source (or ``q0``) with :func:`symswim.dynamics.integrate`, recorded at ``n`` times and at
    (and just before) the control's breakpoints. Returns ``(t, [q (n, 4)], [dq/dt (n, 4)])``
    per scenario (signs continuous): :func:`path_motion` reads its speed,
    :meth:`TransitionOCP.guess` interpolates it (cubic Hermite) at the collocation points.
    Default ``n``: at most one radian of rotation between samples at the fastest rate
    ``max Ma + sigma1`` (100 to 1000; swimmer A: 100, B: about 1000).

    Parameters
    ----------
    swimmers, ends_all : sequence
        Per scenario: the swimmer and its :class:`Endpoints`.
    T0 : float
        Control duration.
    Ma, cos_psi : array_like (N,)
        The control's values on ``N`` equal intervals.
    settle : float
        The settling phase after ``T0``.
    q0 : sequence of array_like (4,), optional
    n : int, optional

    Returns
    -------
    (ndarray, list of ndarray, list of ndarray)
        ``t``, and per scenario ``q`` and ``dq/dt`` at ``t``.

    Examples
    --------
    >>> from symswim.transition import transition_problem
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> t, qs, dqs = guess_path(prob.swimmers, prob.ends, 40.0, [0.015], [1.0], 100.0)
    >>> len(qs), qs[0].shape == dqs[0].shape == (t.size, 4), float(t[-1])
    (1, True, 140.0)
    """
    T0 = float(T0)
    ctrl = PiecewiseConstant(np.linspace(0.0, T0, len(Ma) + 1), np.maximum(Ma, 0.0),
                             np.clip(cos_psi, -1.0, 1.0))
    if n is None:
        rate = max(float(np.max(Ma)), float(ends_all[0].Ma)) + max(
            float(np.linalg.norm(np.asarray(sw.P, dtype=float), 2)) for sw in swimmers)
        n = int(np.clip(math.ceil((T0 + float(settle)) * rate), 100, 1000))
    # each breakpoint twice (just before and at it): the Hermite data on either side
    t = np.union1d(np.linspace(0.0, T0 + float(settle), int(n)),
                   np.concatenate([ctrl.t, ctrl.t[1:] - 1e-9 * T0]))
    q0 = [e.source.quaternion for e in ends_all] if q0 is None else q0
    qs, dqs = [], []
    for s, e, qi in zip(swimmers, ends_all, q0):
        full = with_hold(ctrl, e, hold=float(settle))
        r = integrate(s, qi, Ma=full, cos_psi=None, t_end=float(t[-1]), t_eval=t,
                      position=False, rtol=1e-6, atol=1e-9)
        q = _continuous_sign(r.q[0][np.searchsorted(r.t, t).clip(0, r.t.size - 1)])
        M, C = full(t)
        qs.append(q)
        dqs.append(np.asarray(quaternion_rhs(s).map(t.size)(q.T, M, C), dtype=float).T)
    return GuessPath(t, qs, dqs)


def _hermite(tk, y, dy, t):
    """Cubic Hermite interpolation of samples ``y`` (n, m) with derivatives ``dy`` at the
    increasing knots ``tk`` (n,), evaluated at ``t``."""
    k = np.clip(np.searchsorted(tk, t, side="right") - 1, 0, tk.size - 2)
    h = (tk[k + 1] - tk[k])[:, None]
    s = (t - tk[k])[:, None] / h
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y[k] + (s3 - 2 * s2 + s) * h * dy[k]
            + (3 * s2 - 2 * s3) * y[k + 1] + (s3 - s2) * h * dy[k + 1])


def path_motion(path: GuessPath, T0: float) -> PathMotion:
    """``(t - T0, speed)`` over the settling phase of a :func:`guess_path` (largest ``|dq/dt|``
    over the scenarios), for :func:`settle_mesh`.

    Parameters
    ----------
    path : tuple
        From :func:`guess_path`.
    T0 : float
        The control's duration (start of the settling phase).

    Returns
    -------
    PathMotion
        Times from ``T0`` and the speed ``max |dq/dt|`` there.

    Examples
    --------
    >>> from symswim.transition import transition_problem
    >>> from symswim import load_swimmer
    >>> prob = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=10)
    >>> path = guess_path(prob.swimmers, prob.ends, 40.0, [0.015], [1.0], 100.0)
    >>> ts, speed = path_motion(path, 40.0)
    >>> float(ts[0]), float(ts[-1]), ts.shape == speed.shape
    (0.0, 100.0, True)
    """
    t, _, dqs = path
    sp = np.max([np.linalg.norm(d, axis=1) for d in dqs], axis=0)
    k = t >= float(T0)
    return PathMotion(t[k] - float(T0), sp[k])


def _continuous_sign(qs):
    """Flip signs of consecutive quaternions so that the sequence is continuous."""
    qs = np.array(qs, dtype=float)
    for j in range(1, qs.shape[0]):
        if qs[j] @ qs[j - 1] < 0:
            qs[j] = -qs[j]
    return qs

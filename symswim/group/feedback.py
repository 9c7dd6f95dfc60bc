"""A group navigated in closed loop (issue 28 item 3): re-planning the remaining phases from
the observed positions of every swimmer, with the swimmers' speeds estimated online.

Why end-point corrections fail
------------------------------
The open-loop schedule moves swimmer ``i`` by ``sum_k v_i(k) a_k`` (:mod:`~symswim.group.
spatial`: ``D = V A``). A perturbed swimmer has other speeds ``v_i(k) (1 + e_ik)``; the end
error is ``sum_k e_ik v_i(k) a_k``, of the size of the perturbation times the distance (1 l on
20 l at 3 %). A correction planned with the *nominal* ``V`` from the end points solves
``D' = V A'`` for the remaining displacement ``D'``; the true swimmers move by ``(V + dV) A'``:
the error is only shrunk by the factor ``|dV V^+|`` per round, and each round adds its own
turns and transients (the field's axis jumps, or turns, to the correction's first axis).
When the speed ratios of the true swimmers differ from the nominal ones, ``V^+`` of the
nominal model points the correction partly in the wrong direction. The fix here is to
re-plan often (every ``sample``) and to estimate ``V`` itself from the observed positions.

Controller
----------
Every ``sample`` (group units ``t_c,0``) :class:`GroupMPC` re-plans from the estimated
present positions ``x_i`` and the estimated speeds ``V_hat`` (n x K, the K drivings of the
nominal allocation, in the schedule's order). A plan is a sequence of drivings ``S`` (the
present driving, or the next one, followed cyclically by the others; 1 to K of them) with
phase vectors ``A_S`` that solve

    X - x = T(A_S) + V_hat[:, S] A_S          (least squares when |S| < n),

where ``T`` is the displacement during the turns that join the phases (the axis turns along
great circles at the nominal safe rates of :func:`~symswim.group.navigation3d.
safe_turn_rate`, from the present axis, at the driving of the phase before, the swimmer moving
along the turning axis: ``v (sin th u + (1 - cos th) p) / W``); it depends on the axes
(``a_k / |a_k|``), so the equation is solved as a nonlinear least squares on ``A``
(scipy's ``least_squares``, from the turn-free solution and the previous re-plan's). The
plan with the smallest total time whose predicted miss is at most ``aim / 2`` of the
tolerance is kept (the one with the smallest miss when none is); its first ``sample``
is applied. When every estimated position is within ``aim tol`` of its target, or the plan
ends within the sample, the field is switched off (Stokes flow: the swimmers stop).

Estimate (the multi-output fix)
-------------------------------
Per swimmer a Kalman filter on the state ``(x_i, v_i(1..K))``: over an applied interval the
position moves by ``sum_k v_i(k) c_k`` with the known *exposures* ``c_k = int n(t) dt`` over
the times at driving ``k`` (turns included), plus a process noise of variance
``(model_error v sample)^2`` per sample; the camera sees ``x_i`` ``delay`` late with
isotropic Gaussian noise ``noise`` (l; the filter assumes at least a sample's model error,
``model_error v sample``). The prior on ``v_i(k)`` is the nominal speed with
relative standard deviation ``speed_error``; ``estimate=False`` keeps the nominal speeds
(a position filter only: the same controller without the speed estimate). This is a
recursive least squares of ``V`` from every observed position, and the prediction over the
delay uses the estimated speeds.

Truth
-----
The true swimmers (perturbed groups: :func:`~symswim.group.robustness.perturbed_group`) are
simulated on the full lab-frame model (:func:`symswim.navigation.simulate_moving_axis`, in
their own units) under exactly the commanded field, sample by sample (the field's frame and
phase carried on), each from its own stable equilibrium of the first driving; or, with a
Langevin number ``xi``, by the lab-frame Brownian dynamics of :func:`symswim.brownian.brownian`
(geometric predictor-corrector steps under the same field, the one integrator of the
navigation closed loop too).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import least_squares

from ..brownian import EnvironmentDynamics, brownian, step_limits
from ..dynamics import PiecewiseConstant, wilson_interval
from ..errors import InputError
from ..navigation import (
    AxisPath,
    MovingAxisField,
    MovingAxisModel,
    lab_orientation,
    simulate_moving_axis,
)
from ..navigation.field import default_frame, rotation_about
from .members import Group
from .navigation3d import GroupNavigation, safe_turn_rate, start_equilibria
from .robustness import langevin_numbers, perturbed_group

if TYPE_CHECKING:
    from .navigation3d import Schedule

__all__ = ["GroupPlan", "GroupMPC", "GroupTruth", "SpeedFilter", "exposure", "GroupTrial",
           "GroupFeedback", "group_closed_loop", "group_feedback", "schedule_plan"]

# ----------------------------------------------------------------------------------------
# plans: pieces of one driving and a constant axis rate
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class GroupPlan:
    """A plan of the group's field from its start (local time 0).

    Attributes
    ----------
    success : bool
        The predicted miss is within the re-plan's aim.
    message : str
    t : ndarray (P + 1,)
        Boundaries of the pieces (local time, group units).
    axis : ndarray (P, 3)
        The axis at each piece's start.
    normal : ndarray (P, 3)
        The turning normal (the axis turns about it at ``W``; zero on a hold).
    W : ndarray (P,)
        The turning rate (0 on a hold).
    k : ndarray of int (P,)
        The driving of each piece (an index into the controller's drivings).
    miss : float
        Predicted largest miss (l).
    seconds : float
        Wall time of the re-plan.

    Examples
    --------
    >>> p = GroupPlan(True, "hold", np.array([0.0, 10.0]), np.array([[0, 0, 1.0]]),
    ...               np.zeros((1, 3)), np.zeros(1), np.zeros(1, int), 0.0, 0.0)
    >>> p.T, p.axis_at(0, 5.0).tolist(), p.as_dict()["drivings"]
    (10.0, [0.0, 0.0, 1.0], [0])
    """

    success: bool
    message: str
    t: np.ndarray
    axis: np.ndarray
    normal: np.ndarray
    W: np.ndarray
    k: np.ndarray
    miss: float
    seconds: float

    @property
    def T(self) -> float:
        return float(self.t[-1])

    def axis_at(self, j: int, s: float) -> np.ndarray:
        """The axis ``s`` after the start of piece ``j``."""
        if self.W[j] == 0:
            return self.axis[j].copy()
        return rotation_about(self.normal[j], self.W[j] * s) @ self.axis[j]

    def after(self, s: float) -> GroupPlan:
        """The rest of the plan from ``s`` on (local time 0 at ``s``).

        Examples
        --------
        >>> p = GroupPlan(True, "turn", np.array([0.0, 10.0]), np.array([[0, 0, 1.0]]),
        ...               np.array([[1.0, 0, 0]]), np.array([0.1]), np.zeros(1, int), 0.0, 0.0)
        >>> q = p.after(4.0)
        >>> q.T, bool(np.allclose(q.axis_at(0, 6.0), p.axis_at(0, 10.0)))
        (6.0, True)
        """
        j = int(np.clip(np.searchsorted(self.t, s, side="right") - 1, 0, self.k.size - 1))
        axis = self.axis[j:].copy()
        axis[0] = self.axis_at(j, s - self.t[j])
        t = np.concatenate([[0.0], self.t[j + 1:] - s])
        return GroupPlan(self.success, self.message, t, axis, self.normal[j:], self.W[j:],
                         self.k[j:], self.miss, 0.0)

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "T": self.T,
                "t": self.t.tolist(), "axis": self.axis.tolist(), "W": self.W.tolist(),
                "drivings": self.k.tolist(), "miss": self.miss, "seconds": self.seconds}


def _turn(u, w):
    """``(theta, p, normal)`` of the great circle from the unit ``u`` to the unit ``w``
    (``p`` the unit tangent at ``u``)."""
    c = float(u @ w)
    p = w - c * u
    s = math.sqrt(float(p @ p))
    if s < 1e-9:
        if c > 0:
            return 0.0, np.zeros(3), np.zeros(3)
        p = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])   # opposite
        s = math.sqrt(float(p @ p))
    p = p / s
    return math.atan2(s, c), p, np.cross(u, p)


def _arc_integral(u, p, W, s):
    """``int_0^s n dt`` along ``n = cos(W t) u + sin(W t) p`` (``u s`` for ``W = 0``)."""
    if W == 0:
        return u * s
    return (math.sin(W * s) * u + (1.0 - math.cos(W * s)) * p) / W


def _pieces(A, seq, n_now, k_now, rates):
    """The pieces (duration, start axis, tangent, normal, rate, driving) of the phase vectors
    ``A`` on the drivings ``seq``: a turn from the present axis (at the present driving),
    then phase, turn, phase, ... (a turn keeps the driving of the phase before it)."""
    out, u, kp = [], np.asarray(n_now, float), int(k_now)
    for a, k in zip(A, seq):
        d = float(np.linalg.norm(a))
        w = a / d if d > 1e-9 else u
        th, p, nrm = _turn(u, w)
        if th > 0:
            out.append((th / rates[kp], u, p, nrm, rates[kp], kp))
        if d > 1e-9:
            out.append((d, w, np.zeros(3), np.zeros(3), 0.0, int(k)))
        u, kp = w, int(k)
    return out


def _moved(A, seq, V, n_now, k_now, rates):
    """The displacements (n x 3) of the pieces of the phase vectors ``A``, and the pieces."""
    pcs = _pieces(A, seq, n_now, k_now, rates)
    moved = np.zeros((V.shape[0], 3))
    for dur, u, p, _, W, k in pcs:
        moved += np.outer(V[:, k], _arc_integral(u, p, W, dur))
    return moved, pcs


def _solve_sequence(seq, D, V, n_now, k_now, rates, guesses=(), accept=0.0):
    """Phase vectors on the drivings ``seq`` for the displacements ``D`` (module docstring):
    the nonlinear least squares ``min |D - moved(A)|`` (the turns depend on the axes) from
    the turn-free solution and the ``guesses``. Returns ``(A, predicted miss, T, pieces)``."""
    L = len(seq)

    def res(a):
        return (D - _moved(a.reshape(L, 3), seq, V, n_now, k_now, rates)[0]).ravel()

    starts = [g for g in guesses if g.shape == (L, 3)]
    starts.append(np.linalg.lstsq(V[:, seq], D, rcond=None)[0])
    best = None
    lm = L <= V.shape[0]                  # MINPACK's Levenberg-Marquardt needs m >= n
    for a0 in starts:
        sol = least_squares(res, a0.ravel(), method="lm" if lm else "trf", xtol=1e-7,
                            ftol=1e-7, max_nfev=(20 * (3 * L + 1)) if lm else 20)
        if best is None or sol.cost < best.cost:
            best = sol
        if math.sqrt(2.0 * best.cost) <= accept:      # the warm start was good enough
            break
    A = best.x.reshape(L, 3)
    moved, pcs = _moved(A, seq, V, n_now, k_now, rates)
    miss = float(np.max(np.linalg.norm(D - moved, axis=1)))
    return A, miss, float(sum(pc[0] for pc in pcs)), pcs


def _plan_from(pcs, miss, ok, message, seconds) -> GroupPlan:
    if not pcs:
        return GroupPlan(ok, message, np.zeros(1), np.zeros((0, 3)), np.zeros((0, 3)),
                         np.zeros(0), np.zeros(0, int), miss, seconds)
    dur = np.array([pc[0] for pc in pcs])
    return GroupPlan(ok, message, np.concatenate([[0.0], np.cumsum(dur)]),
                     np.array([pc[1] for pc in pcs]), np.array([pc[3] for pc in pcs]),
                     np.array([pc[4] for pc in pcs]), np.array([pc[5] for pc in pcs]),
                     miss, seconds)


def schedule_plan(schedule: Schedule, Ma, cos_psi) -> GroupPlan:
    """A :class:`~symswim.group.navigation3d.Schedule` as a :class:`GroupPlan` on the
    drivings ``(Ma, cos_psi)`` (each of the schedule's drivings must be one of them).

    Examples
    --------
    >>> from symswim.group import build_schedule
    >>> s = build_schedule([100.0, 50.0], [[0, 0, 1.0], [1.0, 0, 0]], [0.02, 0.03],
    ...                    [0.0, 0.1], [0.01, 0.01])
    >>> p = schedule_plan(s, [0.02, 0.03], [0.0, 0.1])
    >>> p.k.tolist(), bool(np.allclose(p.axis_at(1, p.t[2] - p.t[1]), [1, 0, 0]))
    ([0, 0, 1], True)
    """
    Ma, cp = np.asarray(Ma, float), np.asarray(cos_psi, float)
    pcs = []
    for j in range(schedule.Ma.size):
        hit = np.flatnonzero(np.isclose(Ma, schedule.Ma[j]) & np.isclose(cp,
                                                                           schedule.cos_psi[j]))
        if hit.size == 0:
            raise InputError("the schedule uses a driving the plan does not have")
        u = schedule.axis[j]
        th, p, nrm = _turn(u, schedule.axis_end[j]) if schedule.turn[j] else (0, 0, np.zeros(3))
        pcs.append((float(schedule.t[j + 1] - schedule.t[j]), u, p, nrm,
                    float(schedule.W[j]) if th else 0.0, int(hit[0])))
    return _plan_from(pcs, 0.0, True, "the schedule", 0.0)


class GroupMPC:
    """The re-planning controller of a navigated group (module docstring).

    Parameters
    ----------
    group : Group
        The nominal group.
    result : GroupNavigation
        A navigation of ``group``: its allocation's drivings (in its schedule's order), its
        targets, start and tolerance.
    sample : float
        Re-planning interval (group units ``t_c,0``).
    aim : float
        The field is switched off when every estimated position is within ``aim tol``; the
        re-plans accept a predicted miss of ``aim tol / 2``.

    Examples
    --------
    A navigation takes seconds (``tests/test_group_feedback.py`` re-plans from one); the
    options are checked first:

    >>> from symswim.group import load_group
    >>> GroupMPC(load_group("A_pair"), None, sample=0.0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: sample must be finite and > 0, got 0.0
    """

    def __init__(self, group: Group, result: GroupNavigation, *, sample: float,
                 aim: float = 0.5):
        if not (math.isfinite(sample) and sample > 0):
            raise InputError(f"sample must be finite and > 0, got {sample!r}")
        if not 0 < aim <= 1:
            raise InputError(f"aim must be in (0, 1], got {aim!r}")
        if getattr(result, "method", "schedule") != "schedule":
            raise InputError("the group's closed loop re-plans the phases of a schedule: give it "
                             "navigate_group(..., method='schedule')'s result (this one is "
                             f"{result.method!r})")
        sc, al = result.schedule, result.allocation
        order = []
        for j in np.flatnonzero(~sc.turn):
            k = int(np.flatnonzero(np.isclose(al.Ma, sc.Ma[j])
                                   & np.isclose(al.cos_psi, sc.cos_psi[j]))[0])
            if k not in order:
                order.append(k)
        self.group, self.result = group, result
        self.Ma, self.cos_psi = al.Ma[order], al.cos_psi[order]
        #: nominal speeds (n x K) of the drivings, in the schedule's order
        self.V = al.V[:, order]
        self.rates = np.array([safe_turn_rate(group, float(a), float(c))
                               for a, c in zip(self.Ma, self.cos_psi)])
        self.sample, self.aim = float(sample), float(aim)
        self.targets, self.tol = np.asarray(result.targets, float), float(result.tol)
        self._warm = {}

    def reset(self):
        """Forget the warm starts (a new trial)."""
        self._warm = {}

    @property
    def K(self) -> int:
        return int(self.Ma.size)

    def candidates(self, k_now: int) -> list:
        """The driving sequences tried: from the present driving or the next one, then the
        others cyclically, 1 to K of them."""
        K = self.K
        return [[(s + j) % K for j in range(L)] for s in (k_now, k_now + 1)
                for L in range(1, K + 1)]

    def step(self, x, V, k_now: int, n_now) -> GroupPlan:
        """Re-plan from the estimated positions ``x`` (n x 3) with the speeds ``V`` (n x K),
        the present driving ``k_now`` and axis ``n_now``."""
        tic = time.perf_counter()
        D = self.targets - np.asarray(x, float)
        accept = 0.5 * self.aim * self.tol
        best, best_key = None, None
        for seq in self.candidates(int(k_now)):
            key0 = tuple(seq)
            A, miss, T, pcs = _solve_sequence(seq, D, np.asarray(V, float), n_now, k_now,
                                              self.rates, self._warm.get(key0, ()), accept)
            self._warm[key0] = (A,)
            key = (0, T) if miss <= accept else (1, miss)
            if best_key is None or key < best_key:
                best, best_key = (pcs, miss), key
        ok = best_key[0] == 0
        msg = (f"{'accepted' if ok else 'best'}: predicted miss {best[1]:.3g} l, "
               f"{len(best[0])} pieces")
        return _plan_from(best[0], best[1], ok, msg, time.perf_counter() - tic)


# ----------------------------------------------------------------------------------------
# the true group on the full model
# ----------------------------------------------------------------------------------------
def _cut(plan: GroupPlan, length: float):
    """The pieces of ``plan`` on ``[0, length]``: ``(t_a, t_b, axis_a, axis_b, j)``."""
    out = []
    for j in range(plan.k.size):
        a, b = float(plan.t[j]), min(float(plan.t[j + 1]), length)
        if b <= a:
            break
        out.append((a, b, plan.axis[j], plan.axis_at(j, b - a), j))
    return out


def _segment_field(plan, pieces, F0, chi0, ratio):
    """The field of the pieces in the units of a swimmer with ``r = ratio``, from the frame
    ``F0`` and the field angle ``chi0`` (both carried on from the previous sample)."""
    ts, axes = [0.0], [F0[:, 2]]
    for a, b, _, _, j in pieces:
        m = 1 if plan.W[j] == 0 else max(1, math.ceil(plan.W[j] * (b - a) / (math.pi / 3)))
        for s in np.linspace(a, b, m + 1)[1:]:
            ts.append(s)
            axes.append(plan.axis_at(j, s - a))
    bounds = np.array([pieces[0][0]] + [pc[1] for pc in pieces])
    ks = plan.k[[pc[4] for pc in pieces]]
    return bounds, ks, (np.array(ts) / ratio, axes, F0, chi0)


class GroupTruth:
    """The true swimmers on the full model (module docstring): their lab states ``x`` (n x 3,
    group units) and ``p`` (n x 4, body to lab), the field's frame ``F`` and angle ``chi``
    carried on from one applied plan to the next, the paths ``ts``, ``xs`` and the applied
    pieces. Every swimmer starts at the navigation's start on its own stable equilibrium of
    the first driving about the first axis.

    Parameters
    ----------
    true : Group
    mpc : GroupMPC
        Its drivings and navigation (start, first axis and driving).
    langevin : float, optional
        The reference's Langevin number (thermal noise; ``inf``: the same scheme without it).
    rng : numpy.random.Generator, optional
        For the thermal noise.

    Examples
    --------
    Made by :func:`group_closed_loop`; ``tests/test_group_feedback.py`` checks it against
    :func:`~symswim.group.navigation3d.simulate_schedule` and its Langevin scheme's
    deterministic limit against the full model.
    """

    def __init__(self, true: Group, mpc: GroupMPC, *, langevin=None, rng=None):
        self.group, self.mpc, self.rng = true, mpc, rng
        s = mpc.result.schedule
        n0 = np.asarray(s.axis[0], float)
        self.F, self.chi, self.t, self.k = default_frame(n0), 0.0, 0.0, 0
        f0 = MovingAxisField(AxisPath(t=[0.0], axes=[n0]), Ma=float(s.Ma[0]),
                             cos_psi=float(s.cos_psi[0]))
        eqs = start_equilibria(true, float(s.Ma[0]), float(s.cos_psi[0]))
        self.p = np.array([lab_orientation(e.quaternion, f0, 0.0) for e in eqs])
        self.x = np.asarray(mpc.result.start, float).copy()
        self.models = [MovingAxisModel(m.swimmer) for m in true.members]
        self.noise = None   # per member: its Brownian dynamics and Langevin number
        if langevin is not None:
            self.noise = [(EnvironmentDynamics(m.swimmer), float(xi))
                          for m, xi in zip(true.members, langevin_numbers(true, langevin))]
        self.ts, self.xs = [0.0], [self.x.copy()]
        self.applied = []                 # (t_a, t_b, axis_a, tangent, W, k), absolute

    @property
    def n(self) -> np.ndarray:
        return self.F[:, 2].copy()

    def apply(self, plan: GroupPlan, length: float, outputs: int = 8) -> bool:
        """Apply the first ``length`` of ``plan``; False if an integration failed."""
        pieces = _cut(plan, length)
        if not pieces:
            return True
        L = pieces[-1][1]
        bounds, ks, (ta, axes, F0, chi0) = _segment_field(plan, pieces, self.F, self.chi, 1.0)
        ok, xs = True, []
        for i, m in enumerate(self.group.members):
            f = MovingAxisField(AxisPath(t=ta / m.ratio, axes=axes, frame0=F0),
                                Ma=PiecewiseConstant(t=bounds / m.ratio,
                                                     Ma=self.mpc.Ma[ks] * m.ratio,
                                                     cos_psi=self.mpc.cos_psi[ks]),
                                chi0=chi0)
            te = np.linspace(0.0, L / m.ratio, outputs + 1)
            if self.noise is None:
                r = simulate_moving_axis(self.models[i], f, t_end=L / m.ratio, q0=self.p[i],
                                         x0=self.x[i] / m.length_ratio, t_eval=te,
                                         rtol=1e-7, atol=1e-9)
                ok &= r.success
                X, self.p[i] = r.x * m.length_ratio, r.q[-1]
            else:
                got = self._langevin(i, f, te)
                if got is None:
                    return False
                X, self.p[i] = got
            xs.append(X)
        f1 = MovingAxisField(AxisPath(t=ta, axes=axes, frame0=F0), Ma=PiecewiseConstant(
            t=bounds, Ma=self.mpc.Ma[ks], cos_psi=self.mpc.cos_psi[ks]), chi0=chi0)
        self._record(plan, pieces, f1, L, np.array(xs))
        return bool(ok)

    def _record(self, plan, pieces, field, L, xs):
        """Carry the frame, the field angle and the states on; keep the path and the
        applied pieces (for the estimator's exposures)."""
        for a, b, u, _, j in pieces:
            self.applied.append((self.t + a, self.t + b, u, np.cross(plan.normal[j], u),
                                 float(plan.W[j]), int(plan.k[j])))
        self.F = field.axis.frame(L)[0]
        self.chi = field.driving(L).chi
        self.k = int(plan.k[pieces[-1][4]])
        self.x = xs[:, -1].copy()
        te = np.linspace(0.0, L, xs.shape[1])[1:]
        self.ts.extend((self.t + te).tolist())
        self.xs.extend(list(np.transpose(xs[:, 1:], (1, 0, 2))))
        self.t += L

    def _langevin(self, i, field, te):
        """Member ``i`` under ``field`` by :func:`symswim.brownian.brownian` (own units) from
        its present state; positions at the equally spaced times ``te`` (``te[0] = 0``, whole
        steps: a multiple of the outputs) and the final body-to-lab quaternion; ``None`` if
        a step failed."""
        dyn, xi = self.noise[i]
        dyn = dyn.with_field(field)
        h = step_limits(dyn, xi, None)      # the default step, the field's rate included
        m, outputs = self.group.members[i], te.size - 1
        n = outputs * max(1, math.ceil(te[-1] / (outputs * h) - 1e-9))
        run = brownian(dyn, xi=xi, t_end=float(te[-1]), dt=te[-1] / n,
                       x0=self.x[i] / m.length_ratio, q0=self.p[i], seed=self.rng,
                       n_out=te.size)
        if not run.success:
            return None
        return run.x[0] * m.length_ratio, run.q[0, -1]

    def position(self, i: int, t: float) -> np.ndarray:
        """Swimmer ``i``'s true position at a past time ``t`` (interpolated)."""
        X = np.asarray(self.xs)[:, i]
        return np.array([np.interp(t, self.ts, X[:, c]) for c in range(3)])

# ----------------------------------------------------------------------------------------
# the estimate: positions and speeds (module docstring)
# ----------------------------------------------------------------------------------------
def exposure(applied, a: float, b: float, K: int) -> np.ndarray:
    """``c_k = int n dt`` over ``[a, b]`` at each driving (3 x K) from the applied pieces
    ``(t_a, t_b, axis at t_a, tangent, rate W, driving k)`` (the axis turning at ``W`` from
    ``axis`` towards ``tangent``; ``W = 0``: held).

    Examples
    --------
    A quarter turn from ``e_z`` towards ``e_x`` at rate 0.1 on driving 1:

    >>> c = exposure([(0.0, 5 * np.pi, np.array([0, 0, 1.0]), np.array([1.0, 0, 0]), 0.1, 1)],
    ...              0.0, 100.0, 2)
    >>> c.round(6).tolist()
    [[0.0, 10.0], [0.0, 0.0], [0.0, 10.0]]
    """
    C = np.zeros((3, K))
    for ta, tb, u, p, W, k in applied:
        lo, hi = max(a, ta), min(b, tb)
        if hi > lo:
            C[:, k] += _arc_integral(u, p, W, hi - ta) - _arc_integral(u, p, W, lo - ta)
    return C


class SpeedFilter:
    """The Kalman filter of one swimmer's state ``(x, v(1..K))`` (module docstring): the
    position moves by ``sum_k v(k) c_k`` over the applied pieces (:func:`exposure`), with
    the process noise ``q_rate`` per unit time on the position; the camera sees the position
    with the noise ``noise`` (l, per component).

    Parameters
    ----------
    x0 : (3,)
        The start (known exactly).
    v0 : (K,)
        The prior speeds (the nominal ones), relative standard deviation ``speed_error``.
    speed_error, q_rate, noise : float

    Examples
    --------
    Held along ``e_x`` on driving 0 (speed 1, the prior says 0.8), seen exactly at t = 10:

    >>> f = SpeedFilter(np.zeros(3), np.array([0.8]), speed_error=0.5, q_rate=0.0, noise=0.0)
    >>> piece = [(0.0, 20.0, np.array([1.0, 0, 0]), np.zeros(3), 0.0, 0)]
    >>> f.update(piece, [10.0, 0, 0], 10.0)
    >>> round(float(f.s[3]), 6), f.predicted(piece, 20.0)[0][:3].round(6).tolist()
    (1.0, [20.0, 0.0, 0.0])
    """

    def __init__(self, x0, v0, *, speed_error, q_rate, noise):
        K = v0.size
        self.s = np.concatenate([np.asarray(x0, float), v0])
        self.P = np.diag(np.concatenate([np.zeros(3), (speed_error * np.abs(v0)) ** 2]))
        self.t, self.q_rate, self.R = 0.0, float(q_rate), max(float(noise) ** 2, 1e-12)
        self.K = K

    def predicted(self, applied, t: float):
        """``(s, P)`` carried from the filter's time to ``t`` under the applied pieces."""
        C = exposure(applied, self.t, t, self.K)
        F = np.eye(3 + self.K)
        F[:3, 3:] = C
        P = F @ self.P @ F.T
        P[:3, :3] += self.q_rate * max(t - self.t, 0.0) * np.eye(3)
        return F @ self.s, P

    def update(self, applied, z, t: float):
        """Fold in the measured position ``z`` at ``t``."""
        s, P = self.predicted(applied, t)
        S = P[:3, :3] + self.R * np.eye(3)
        G = np.linalg.solve(S, P[:3, :]).T
        self.s = s + G @ (np.asarray(z, float) - s[:3])
        self.P = P - G @ P[:3, :]
        self.P = 0.5 * (self.P + self.P.T)
        self.t = t


@dataclasses.dataclass(frozen=True, eq=False)
class GroupTrial:
    """One closed-loop (or open-loop) run of a true group.

    Attributes
    ----------
    success : bool
        The field was switched off with every swimmer within ``tol`` of its target.
    message : str
    T : float
        When the field was switched off (group units; the time limit on failure).
    x_final : ndarray (n, 3)
    errors : ndarray (n,)
        ``|x_final - targets|``.
    replans : int
    solve_times : ndarray
        Seconds per re-plan (planner and filter).
    V_est : ndarray (n, K)
        The estimated speeds at the end.
    t : ndarray (M,)
    x : ndarray (M, n, 3)
        The true paths.

    Examples
    --------
    Returned by :func:`group_closed_loop`.
    """

    success: bool
    message: str
    T: float
    x_final: np.ndarray
    errors: np.ndarray
    replans: int
    solve_times: np.ndarray
    V_est: np.ndarray
    t: np.ndarray
    x: np.ndarray

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "T": self.T,
                "x_final": self.x_final.tolist(), "errors": self.errors.tolist(),
                "replans": self.replans, "V_est": self.V_est.tolist(),
                "solve_time_mean": float(np.mean(self.solve_times))
                if self.solve_times.size else None}


def _estimate(filters, truth, noise, delay, rng):
    """Fold in the camera's view of every swimmer ``delay`` ago (when there is a new one)
    and predict the positions and speeds to the present."""
    tm = truth.t - delay
    xs, vs = [], []
    for i, f in enumerate(filters):
        if truth.t > 0 and tm > f.t:
            z = truth.position(i, tm) + (noise * rng.standard_normal(3) if noise > 0 else 0)
            f.update(truth.applied, z, tm)
        s, _ = f.predicted(truth.applied, truth.t)
        xs.append(s[:3])
        vs.append(s[3:])
    return np.array(xs), np.array(vs)


def group_closed_loop(mpc: GroupMPC, true: Group, *, noise: float = 0.0, delay: float = 0.0,
                      seed=None, estimate: bool = True, speed_error: float = 0.1,
                      model_error: float = 0.05, langevin: float | None = None,
                      max_time: float | None = None, open_loop: bool = False) -> GroupTrial:
    """The controller on the true group ``true`` (module docstring), or with
    ``open_loop=True`` the navigation's schedule applied unchanged to it.

    Parameters
    ----------
    mpc : GroupMPC
    true : Group
        The true swimmers (for example :func:`~symswim.group.robustness.perturbed_group`).
    noise, delay : float
        The camera's position noise (l, per component) and its age (group units).
    seed : int, SeedSequence or None
        The camera's and the thermal noise's generator.
    estimate : bool
        Estimate the speeds (else the nominal ones are kept).
    speed_error, model_error : float
        The filter's prior relative error of the speeds, and of a sample's prediction.
    langevin : float, optional
        Thermal noise on the true swimmers: the reference's Langevin number ``xi``.
    max_time : float, optional
        Default three times the navigation's ``T``.

    Returns
    -------
    GroupTrial

    Examples
    --------
    A closed loop takes seconds to minutes: ``tests/test_group_feedback.py`` runs one on a
    1 l move, ``bench/bench_group_feedback.py`` the studies.
    """
    max_time = 3.0 * mpc.result.T if max_time is None else float(max_time)
    rng = np.random.default_rng(seed)
    truth = GroupTruth(true, mpc, langevin=langevin, rng=rng)
    if open_loop:
        plan = schedule_plan(mpc.result.schedule, mpc.Ma, mpc.cos_psi)
        ok = truth.apply(plan, plan.T, outputs=64)
        return _trial(mpc, truth, "the schedule applied unchanged" if ok else
                      "the integration failed", 0, [], mpc.V)
    mpc.reset()
    q_rate = (model_error * float(np.max(np.abs(mpc.V)))) ** 2 * mpc.sample
    # the camera's variance floored at a sample's model error: an exact camera would else
    # put every unmodelled transient into the speeds
    seen = max(float(noise), math.sqrt(q_rate * mpc.sample))
    filters = [SpeedFilter(x0, v0, speed_error=speed_error if estimate else 0.0, q_rate=q_rate,
                           noise=seen) for x0, v0 in zip(truth.x, mpc.V)]
    times, k, msg, Vh = [], 0, "time limit reached", mpc.V
    while truth.t < max_time * (1 - 1e-12):
        tic = time.perf_counter()
        xh, Vh = _estimate(filters, truth, noise, delay, rng)
        if np.all(np.linalg.norm(xh - mpc.targets, axis=1) <= mpc.aim * mpc.tol):
            msg = "estimated within the aim: field off"
            break
        plan = mpc.step(xh, Vh, truth.k, truth.n)
        times.append(time.perf_counter() - tic)
        k += 1
        if not truth.apply(plan, min(mpc.sample, max_time - truth.t)):
            msg = f"the integration failed at t = {truth.t:.6g}"
            break
        if plan.T <= mpc.sample and plan.success:
            msg = "plan completed: field off"
            break
    return _trial(mpc, truth, msg, k, times, Vh)


def _trial(mpc, truth, msg, k, times, Vh) -> GroupTrial:
    err = np.linalg.norm(truth.x - mpc.targets, axis=1)
    ok = bool(np.all(err <= mpc.tol)) and "failed" not in msg
    text = (f"{msg}; {'every swimmer within tol' if ok else 'missed'}: largest error "
            f"{err.max():.3g} l (tol {mpc.tol:.3g}) at T = {truth.t:.6g}, {k} re-plans")
    return GroupTrial(ok, text, float(truth.t), truth.x.copy(), err, int(k),
                      np.asarray(times, float), np.asarray(Vh, float), np.asarray(truth.ts),
                      np.asarray(truth.xs))


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class GroupFeedback:
    """Closed-loop (or open-loop) runs of a navigated group on perturbed groups.

    Attributes
    ----------
    success : bool
        True when all the trials ran, whatever their end.
    message : str
    success_rate : float
        The fraction of trials that ended with every swimmer within ``tol``.
    ci : (float, float)
        The rate's Wilson interval (95 %).
    errors : ndarray (trials, n)
        End-point errors (l).
    T : ndarray (trials,)
        When the field was switched off.
    T_plan : float
        The nominal navigation's ``T``.
    solve_time_mean, solve_time_max : float
        Seconds per re-plan (NaN in open loop).
    replans : ndarray of int (trials,)
    sample, noise, delay, rel, angle_deg : float
    langevin : float or None
    estimate, open_loop : bool
    seed : int
    trials : tuple of GroupTrial

    Examples
    --------
    >>> r = GroupFeedback(success=True, message="m", success_rate=0.5, ci=(0.1, 0.9),
    ...                   errors=np.array([[0.1, 0.2], [0.3, 0.6]]), T=np.array([10.0, 12.0]),
    ...                   T_plan=10.0, solve_time_mean=0.01, solve_time_max=0.02,
    ...                   replans=np.array([3, 4]), sample=5.0, noise=0.0, delay=0.0,
    ...                   rel=0.03, angle_deg=3.0, langevin=None, estimate=True,
    ...                   open_loop=False, seed=0)
    >>> d = r.as_dict()
    >>> d["T_mean"], d["max_error"], d["median_error"]
    (11.0, 0.6, 0.25)
    """

    success: bool
    message: str
    success_rate: float
    ci: tuple
    errors: np.ndarray
    T: np.ndarray
    T_plan: float
    solve_time_mean: float
    solve_time_max: float
    replans: np.ndarray
    sample: float
    noise: float
    delay: float
    rel: float
    angle_deg: float
    langevin: float | None
    estimate: bool
    open_loop: bool
    seed: int
    trials: tuple = ()

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message,
                "success_rate": self.success_rate, "success_ci": list(self.ci),
                "errors": self.errors.tolist(), "max_error": float(np.max(self.errors)),
                "median_error": float(np.median(self.errors)), "T": self.T.tolist(),
                "T_mean": float(np.mean(self.T)), "T_plan": self.T_plan,
                "solve_time_mean": self.solve_time_mean,
                "solve_time_max": self.solve_time_max, "replans": self.replans.tolist(),
                "sample": self.sample, "noise": self.noise, "delay": self.delay,
                "rel": self.rel, "angle_deg": self.angle_deg, "langevin": self.langevin,
                "estimate": self.estimate, "open_loop": self.open_loop, "seed": self.seed,
                "trial_results": [t.as_dict() for t in self.trials]}


def group_feedback(group: Group, result: GroupNavigation, *, sample: float, trials: int = 5,
                   seed: int = 0, rel: float = 0.03, angle_deg: float = 3.0,
                   noise: float = 0.0, delay: float = 0.0, estimate: bool = True,
                   langevin: float | None = None, open_loop: bool = False,
                   aim: float = 0.5, progress=None, **filter_options) -> GroupFeedback:
    """Closed loops (:func:`group_closed_loop`) of ``trials`` perturbed groups around
    ``result`` (the perturbation of :func:`symswim.group.navigation_robustness`: the same
    ``seed`` gives the same groups; ``rel = angle_deg = 0``: the group itself).

    Parameters
    ----------
    group : Group
    result : GroupNavigation
        A navigation of ``group``.
    sample, aim : float
        As in :class:`GroupMPC`.
    trials, seed : int
    rel, angle_deg : float
        The perturbation.
    noise, delay, estimate, langevin, open_loop
        As in :func:`group_closed_loop`.
    progress : callable, optional
        ``progress(done, total)`` after each trial.
    filter_options
        ``speed_error``, ``model_error``, ``max_time`` of :func:`group_closed_loop`.

    Returns
    -------
    GroupFeedback

    Examples
    --------
    The runs take seconds to minutes (``bench/bench_group_feedback.py``); the checks come
    first:

    >>> from symswim.group import load_group
    >>> group_feedback(load_group("A_pair"), None, sample=300.0, trials=0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: trials must be an integer >= 1, got 0
    """
    if isinstance(trials, bool) or int(trials) != trials or trials < 1:
        raise InputError(f"trials must be an integer >= 1, got {trials!r}")
    for name, v in (("noise", noise), ("delay", delay), ("rel", rel), ("angle_deg", angle_deg)):
        if not (math.isfinite(v) and v >= 0):
            raise InputError(f"{name} must be finite and >= 0, got {v!r}")
    mpc = GroupMPC(group, result, sample=sample, aim=aim)
    rng = np.random.default_rng(int(seed))
    out = []
    for k in range(int(trials)):
        g = perturbed_group(group, rng, rel=rel, angle_deg=angle_deg) if rel or angle_deg \
            else group
        out.append(group_closed_loop(mpc, g, noise=noise, delay=delay,
                                     seed=[int(seed), 1, k], estimate=estimate,
                                     langevin=langevin, open_loop=open_loop,
                                     **filter_options))
        if progress is not None:
            progress(k + 1, int(trials))
    return _study(result, out, sample=sample, noise=noise, delay=delay, rel=rel,
                  angle_deg=angle_deg, langevin=langevin, estimate=estimate,
                  open_loop=open_loop, seed=seed)


def _study(result, out, **opts) -> GroupFeedback:
    n = len(out)
    good = sum(t.success for t in out)
    lo, hi = wilson_interval(good, n)
    st = np.concatenate([t.solve_times for t in out])
    T = np.array([t.T for t in out])
    loop = "open loop" if opts["open_loop"] else (
        "re-planned" + (" with the speeds estimated" if opts["estimate"] else
                        " with the nominal speeds"))
    thermal = "" if opts["langevin"] is None else f", xi = {opts['langevin']:g}"
    msg = (f"{good}/{n} with every swimmer within tol ({loop}; perturbation {opts['rel']:g}, "
           f"{opts['angle_deg']:g} deg; noise {opts['noise']:g} l, delay {opts['delay']:g}"
           f"{thermal}); mean T {T.mean():.6g} vs planned {result.T:.6g}" +
           (f"; {1e3 * st.mean():.1f} ms per re-plan" if st.size else ""))
    return GroupFeedback(success=True, message=msg, success_rate=good / n,
                         ci=(float(lo), float(hi)),
                         errors=np.array([t.errors for t in out]), T=T,
                         T_plan=float(result.T),
                         solve_time_mean=float(st.mean()) if st.size else math.nan,
                         solve_time_max=float(st.max()) if st.size else math.nan,
                         replans=np.array([t.replans for t in out]), trials=tuple(out),
                         langevin=None if opts["langevin"] is None else
                         float(opts["langevin"]),
                         **{k: (float(v) if k not in ("estimate", "open_loop", "seed")
                                else v) for k, v in opts.items() if k != "langevin"})

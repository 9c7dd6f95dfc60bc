"""Feedback for transitions: a shrinking-horizon model-predictive controller that re-plans the
minimum-time transition from the *observed* orientation every sample interval, and its
closed-loop simulation on perturbed swimmers.

Controller
----------
Every ``sample`` (units ``t_c``) the controller receives the orientation measured ``delay``
earlier, corrupted by a random rotation ``exp([w]x)``, ``w ~ N(0, noise^2 I_3)`` (radians),
and predicts the present orientation with the *nominal* model (:func:`symswim.dynamics.
integrate`) under the control it applied since. From there it re-solves the minimum-time OCP
of :mod:`symswim.transition` (the same built :class:`~symswim.transition.TransitionOCP`,
warm-started from the previous plan shifted by one sample, with its multipliers) with the
terminal level tightened to ``rho_fraction`` of the certified one (a margin for the model
error), and applies the first ``sample`` of the new plan. The horizon shrinks with the
re-planned ``T``; once a plan is shorter than one sample, the controller applies it and then
holds ``(Ma0, cos psi0)`` (release). A failed re-solve keeps the previous plan (shifted).
Optional hysteresis (``hold_fraction``, off by default): once a re-plan has returned a plan
that ends within the sample, the controller holds as long as the nominal model, held for two
settling phases from the present (predicted) orientation, ends in ``hold_fraction`` of the
certified region, and re-plans only when it would not. Measured on A (N = 50, sample 20,
noise 0.01 rad, 3 %, 3 deg, the swimmers of ``perturbed_swimmers(..., seed=2024)``): it removes
the short bang-bang nudges (2-5 t_c) that re-plans from the target's basin return against the
receding settling horizon (mean T of the first 6 swimmers 1.12 -> 0.94 x the nominal), but it
trusts the nominal model for too long on the swimmers that drift back towards the separatrix
(swimmer 15: 322 -> 1213 t_c), so over 30 swimmers the mean is 1.46 x; see
``docs/navigation.md`` section 6.

Robust terminal set (``robust``, the default of :func:`feedback_trials` under model error):
the nominal terminal set asks, at every re-plan after the main steering, for the *nominal*
model to reach ``rho_fraction`` of the nominal certified region within one settling phase
from now; with model error that gives short late nudges and, for swimmers whose own dynamics
carry them back towards the separatrix, a late full re-steer (the tail of the time to land).
With an :class:`~symswim.transition.ErrorBall` (the nominal model and ``K`` models sampled from
the error ball, each with the certified region of its *own* target), once the main steering
has ended the controller holds, without a re-solve, while every model of the ball, held at
the operating point from the present orientation, ends in its own certified region within
one settling phase; where some model does not, it re-plans on the nominal model, and where
that plan is a hold (the nominal model lands, some model of the ball does not) it applies
the shortest corner dwell after which every model lands in ``rho_fraction`` of that region
(a margin; only where the sample is short against the nominal ``T``, ``BALL_SAMPLE_MAX``).
The nominal OCP, the main steering, the release rule and the time to land are unchanged. The
study (``bench/bench_feedback.py``): ``docs/transitions.md`` section 4b.

Closed loop
-----------
The swimmer is simulated with :func:`symswim.dynamics.integrate` (Dormand–Prince on the true,
perturbed model; not the collocation equations) between samples; after release it is held at
``(Ma0, cos psi0)`` and classified against its *own* stable equilibria
(:func:`symswim.transition.verify`). A trial lands if it settles on its own target. The time
to land ``T`` is the end of the last steering (non-hold) piece applied (comparable with the
nominal design's ``T``, after which the design holds too).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from .cache import ObjectCache
from .dynamics import PiecewiseConstant, integrate, wilson_interval
from .errors import InputError
from .kinematics import quat_to_rot, rot_to_quat, rotvec_to_rot
from .noise import Model, default_dt
from .swimmer import Swimmer
from .transition import (
    ErrorBall,
    TransitionOCP,
    corners,
    dwell_guess,
    endpoints,
    error_ball,
    in_certified_region,
    perturbed_swimmers,
    verify,
    with_hold,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .transition import TransitionResult

__all__ = ["ClosedLoopStudy", "ClosedLoopTrial", "FeedbackResult", "study_statistics", "MPCStep",
           "ShrinkingHorizonMPC", "closed_loop", "feedback_trials", "noisy_orientation",
           "check_feedback_options", "check_closed_loop_horizon", "MAX_TRIALS", "MAX_REPLANS",
           "BALL_SEED", "BALL_DWELLS", "BALL_SAMPLE_MAX"]

#: Most re-plans one trial may take (``max_time / sample``); more is refused up front.
MAX_REPLANS = 20_000
#: Most trials one study may take (a trial of the bench's case takes seconds).
MAX_TRIALS = 10_000
#: Second entropy word of the error ball's seed in :func:`feedback_trials` (``[seed,
#: BALL_SEED]``): its models are never the simulated swimmers (drawn from ``seed``).
BALL_SEED = 0xBA11
#: The dwells :class:`ShrinkingHorizonMPC` tries on its error ball, in samples (geometric,
#: shortest first, up to two samples).
BALL_DWELLS = 2.0 * 1.5 ** -np.arange(12.0)[::-1]
#: The error ball's corrective dwells only where the sample is at most this fraction of the
#: nominal ``T``: a correction ends a sample after the state it corrects was measured, so
#: with a coarse sample the dwells cost more than they save (A, N = 12, T = 35.1, sample 60,
#: 3 %, 3 deg, 12 swimmers: mean T 1.30 x without the ball, 3.08 x with its dwells; the study
#: of docs/transitions.md section 4b has sample 20 = 0.09 T).
BALL_SAMPLE_MAX = 0.125


def check_feedback_options(*, sample: float, noise: float = 0.0, delay: float = 0.0,
                           trials: int = 1, rel: float = 0.0, deg: float = 0.0,
                           langevin: float | None = None) -> None:
    """Refuse bad closed-loop options up front (one-line :class:`~symswim.errors.InputError`
    naming the option), before anything is computed.

    Examples
    --------
    >>> check_feedback_options(sample=50.0, noise=0.5, trials=30, rel=0.03, deg=3.0)
    >>> check_feedback_options(sample=50.0, trials=10 ** 9)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --trials must be an integer in [1, 10000], got 1000000000
    """
    sample = float(sample)
    if not (math.isfinite(sample) and sample > 0):
        raise InputError(f"--sample must be finite and > 0, got {sample:g}")
    for name, v in (("--noise", noise), ("--delay", delay)):
        if not (math.isfinite(float(v)) and v >= 0):
            raise InputError(f"{name} must be finite and >= 0, got {float(v):g}")
    if isinstance(trials, bool) or int(trials) != trials or not 1 <= trials <= MAX_TRIALS:
        raise InputError(f"--trials must be an integer in [1, {MAX_TRIALS}], got {trials}")
    if not (math.isfinite(rel) and math.isfinite(deg) and 0 <= rel <= 0.5 and 0 <= deg < 90):
        raise InputError(f"--perturb must be REL in [0, 0.5], DEG in [0, 90), got "
                         f"{rel:g},{deg:g}")
    if langevin is not None and not (float(langevin) > 0):
        raise InputError(f"--langevin must be > 0, got {float(langevin):g}")


def check_closed_loop_horizon(sample: float, delay: float, limit: float) -> None:
    """Refuse a ``sample`` that asks for more than :data:`MAX_REPLANS` re-plans within the
    closed loop's time ``limit`` or is longer than it, and a ``delay`` longer than it (no
    measurement would arrive): one-line :class:`~symswim.errors.InputError` naming the option.

    Examples
    --------
    >>> check_closed_loop_horizon(20.0, 10.0, 2000.0)
    >>> check_closed_loop_horizon(1e-9, 0.0, 2000.0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --sample 1e-09 asks for 2e+12 re-plans per trial (at most ...
    """
    n = limit / float(sample)
    if n > MAX_REPLANS:
        raise InputError(f"--sample {sample:g} asks for {n:.2g} re-plans per trial (at most "
                         f"{MAX_REPLANS} within the time limit {limit:.2g}): give a longer "
                         "--sample")
    if sample > limit:
        raise InputError(f"--sample {sample:g} is longer than the closed loop's time limit "
                         f"{limit:.4g}: give a shorter --sample")
    if delay > limit:
        raise InputError(f"--delay {delay:g} is longer than the closed loop's time limit "
                         f"{limit:.4g}: no measurement would arrive")


def noisy_orientation(q: ArrayLike, sigma: float,
                      rng: np.random.Generator | None) -> np.ndarray:
    """``q`` turned by a random rotation ``exp([w]x)``, ``w ~ N(0, sigma^2 I_3)`` (lab frame:
    ``Q_measured = exp([w]x) Q(q)``).

    Parameters
    ----------
    q : array_like (4,)
        Unit quaternion (normalised here).
    sigma : float
        Standard deviation of each rotation-vector component (rad); ``<= 0``: no noise.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray (4,)
        Of the same sign as ``q`` (``q_measured . q >= 0``).

    Examples
    --------
    >>> import numpy as np
    >>> q = noisy_orientation([0.0, 0.0, 0.0, 1.0], 0.1, np.random.default_rng(0))
    >>> q.round(6).tolist(), round(float(np.linalg.norm(q)), 12)
    ([0.006285, -0.006604, 0.032015, 0.999446], 1.0)
    >>> noisy_orientation([0.0, 0.0, 0.0, 2.0], 0.0, None).tolist()
    [0.0, 0.0, 0.0, 1.0]
    """
    q = np.asarray(q, dtype=float)
    if sigma <= 0:
        return q / np.linalg.norm(q)
    R = rotvec_to_rot(sigma * rng.standard_normal((1, 3)))[0]
    qm = rot_to_quat(R @ np.asarray(quat_to_rot(q), dtype=float))
    return qm if qm @ q >= 0 else -qm


@dataclasses.dataclass(frozen=True, eq=False)
class MPCStep:
    """One re-plan of :class:`ShrinkingHorizonMPC`.

    Attributes
    ----------
    success : bool
        The re-solve converged (else the previous plan, shifted, or the hold is applied).
    message : str
        The solver's status.
    T_plan : float
        Planned remaining duration (0: hold).
    control : PiecewiseConstant
        The control on ``[0, T_plan]`` (a hold: one sample at the operating point).
    seconds : float
        Wall time of the re-plan.

    Examples
    --------
    Returned by :meth:`ShrinkingHorizonMPC.step`; built here by hand:

    >>> st = MPCStep(success=True, message="Solve_Succeeded after 3 iterations", T_plan=0.0,
    ...              control=PiecewiseConstant([0.0, 10.0], [0.015], [0.01]), seconds=0.01)
    >>> st.as_dict()
    {'success': True, 'message': 'Solve_Succeeded after 3 iterations', 'T_plan': 0.0,
     'seconds': 0.01}
    """

    success: bool
    message: str
    T_plan: float
    control: PiecewiseConstant
    seconds: float

    def as_dict(self) -> dict:
        """JSON-ready summary (without the control)."""
        return {"success": self.success, "message": self.message, "T_plan": self.T_plan,
                "seconds": self.seconds}


class ShrinkingHorizonMPC:
    """Shrinking-horizon MPC around a nominal design (see the module docstring).

    Parameters
    ----------
    design : TransitionResult
        A successful nominal design (:func:`symswim.transition.design_transition`); its
        built OCP is reused (``design.ocp``), or rebuilt with ``symbolic``.
    sample : float
        Sampling interval ``DT`` (units ``t_c``), > 0.
    rho_fraction : float
        Terminal level as a fraction of the certified ``rho`` (default 0.5).
    symbolic : {"expand", "MX", None}
        ``None`` reuses ``design.ocp``; otherwise the OCP is rebuilt (``"expand"``: SX,
        cheapest per solve).
    hold_fraction : float or None
        The optional hysteresis of the module docstring (in ``[rho_fraction, 1]``; ``None``,
        the default: re-plan every sample).
    robust : ErrorBall or None
        The robust terminal set (:func:`symswim.transition.error_ball`): after the main
        steering (once a re-plan has ended within a sample), hold while every model of the
        ball lands from the present orientation (:meth:`~symswim.transition.ErrorBall.lands`,
        one settling phase, ``ball_fraction`` of each model's own certified level); otherwise
        re-plan on the nominal model and, when that plan is a hold and the sample is at most
        :data:`BALL_SAMPLE_MAX` of the nominal ``T``, apply the shortest corner dwell
        (:data:`BALL_DWELLS`) after which every model of the ball lands in ``rho_fraction``
        of that region (a margin). ``None`` (default): the nominal terminal set only.
    ball_fraction : float
        The ball's landing level, a fraction of each model's own certified level (default 1:
        the whole certified region; the model error is in the ball's models).

    Examples
    --------
    Around A's design at ``N = 10``; one re-plan from the source at ``t = 0`` returns the
    nominal plan:

    >>> from symswim import load_swimmer
    >>> from symswim.transition import design_transition
    >>> A = load_swimmer("A")
    >>> design = design_transition(A, Ma=0.015, cos_psi=0.01, N=10)
    >>> mpc = ShrinkingHorizonMPC(design, sample=10.0, symbolic=None)   # reuses design.ocp
    >>> st = mpc.step(design.endpoints.source.quaternion, 0.0)
    >>> st.success, round(st.T_plan, 2), round(design.T, 2), float(st.control.t[-1]) == st.T_plan
    (True, 35.09, 35.09, True)
    >>> ShrinkingHorizonMPC(design, sample=0.0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --sample must be finite and > 0, got 0
    """

    def __init__(self, design: TransitionResult, *, sample: float, rho_fraction: float = 0.5,
                 symbolic: str | None = "expand", hold_fraction: float | None = None,
                 robust: ErrorBall | None = None, ball_fraction: float = 1.0):
        if design.ocp is None or design.solution is None or not design.success:
            raise InputError("feedback needs a successful nominal design")
        sample = float(sample)
        if not (math.isfinite(sample) and sample > 0):
            raise InputError(f"--sample must be finite and > 0, got {sample:g}")
        if not 0 < rho_fraction <= 1:
            raise InputError(f"rho_fraction must be in (0, 1], got {rho_fraction:g}")
        if hold_fraction is not None and not rho_fraction <= hold_fraction <= 1:
            raise InputError(f"hold_fraction must be in [rho_fraction, 1], got "
                             f"{hold_fraction:g}")
        #: while holding, keep holding if the nominal model lands in this fraction of the
        #: certified region after two settling phases (None: re-plan every sample)
        self.hold_fraction = hold_fraction
        #: the robust terminal set (None: the nominal one) and its level (of each model's own)
        self.robust = robust
        if not 0 < ball_fraction <= 1:
            raise InputError(f"ball_fraction must be in (0, 1], got {ball_fraction:g}")
        self.ball_fraction = float(ball_fraction)
        self.design = design
        ocp = design.ocp
        if symbolic is not None and ocp.symbolic != symbolic:
            L = ocp.layout
            ocp = TransitionOCP(ocp.swimmers[:1], ocp.ends[:1], ocp.certs[:1], N=L.N,
                                substeps=L.substeps, degree=L.degree, n_settle=L.n_settle,
                                settle=L.settle, h_settle=L.h_settle or None,
                                Ma_bounds=ocp.Ma_bounds,
                                cos_psi_bounds=ocp.cos_psi_bounds, symbolic=symbolic,
                                max_iter=200)
        self.ocp = ocp
        ocp.solver("warm"), ocp.solver("fast")   # built now, not in the first step
        self.sample = sample
        self.rho_fraction = float(rho_fraction)
        self.ends = design.endpoints
        #: plans shorter than this (0.5 % of the nominal T) are taken as "hold"
        self.deadband = 5e-3 * float(design.T)
        self.reset()

    def reset(self):
        """Start a new trial from the nominal design's plan."""
        self.plan = self.design.solution
        self.plan_t0 = 0.0
        self._first = True
        self._holding = False
        self._late = False   # the main steering has ended (a re-plan ended within a sample)

    def step(self, q_now, t: float):
        """Re-plan at time ``t`` from the (predicted) present orientation ``q_now``; returns
        an :class:`MPCStep`."""
        t0 = time.perf_counter()
        if self._holding and self.hold_fraction is not None and self._hold_lands(q_now):
            return self._hold_step("holding: the nominal model lands", t0)
        if self._late and self.robust is not None:
            return self._robust_step(q_now, t, t0)
        st = self._replan(q_now, t)
        self._holding = st.T_plan < self.sample   # the steering ends within this sample
        self._late = self._late or self._holding
        return st

    def _hold_step(self, message: str, t0: float) -> MPCStep:
        """Hold the operating point for one sample (no re-solve)."""
        return MPCStep(success=True, message=message, T_plan=0.0,
                       control=PiecewiseConstant([0.0, self.sample], [self.ends.Ma],
                                                 [self.ends.cos_psi]),
                       seconds=time.perf_counter() - t0)

    def _robust_step(self, q_now, t: float, t0: float) -> MPCStep:
        """After the main steering with the robust terminal set (the class docstring's
        ``robust``): hold, a nominal re-plan, or the ball's landing dwell."""
        if self.robust.lands(q_now, settle=self.ocp.layout.settle,
                             fraction=self.ball_fraction):
            return self._hold_step("holding: every model of the error ball lands", t0)
        st = self._replan(q_now, t)
        # the nominal model lands, some model of the ball does not: a corrective dwell, if the
        # sample is short enough for a correction (a longer one would end a sample later)
        if st.T_plan == 0.0 and self.sample <= BALL_SAMPLE_MAX * float(self.design.T):
            st = self._ball_dwell(q_now) or st
        return dataclasses.replace(st, seconds=time.perf_counter() - t0)

    def _ball_dwell(self, q_now) -> MPCStep | None:
        """The shortest dwell at a corner of the box (on :data:`BALL_DWELLS` times the sample)
        after which every model of the error ball lands (:meth:`symswim.transition.ErrorBall.
        lands`, one settling phase) in ``rho_fraction`` of the region it holds in
        (``ball_fraction``): a margin against the measurement noise and the model error the
        ball does not sample, as the nominal re-plans' ``rho_fraction``; ``None`` if there is
        none."""
        ocp = self.ocp
        box = corners("bang", self.ends, Ma_bounds=ocp.Ma_bounds,
                      cos_psi_bounds=ocp.cos_psi_bounds)
        for D in BALL_DWELLS * self.sample:
            for M, C in box:
                ctrl = PiecewiseConstant([0.0, float(D)], [M], [C])
                if self.robust.lands(q_now, settle=ocp.layout.settle,
                                     fraction=self.rho_fraction * self.ball_fraction,
                                     control=ctrl):
                    return MPCStep(success=True, message=f"every model of the error ball lands "
                                   f"after a dwell at (Ma {M:.4g}, cos psi {C:.4g}) for {D:.3g}",
                                   T_plan=float(D), control=ctrl, seconds=0.0)
        return None

    def _hold_lands(self, q_now) -> bool:
        """The nominal model held at the operating point for two settling phases from
        ``q_now`` ends in ``hold_fraction`` of the certified region."""
        e, settle = self.ends, 2.0 * float(self.design.settle)
        r = integrate(self.ocp.swimmers[0], q_now,
                      Ma=PiecewiseConstant([0.0, settle], [e.Ma], [e.cos_psi]), cos_psi=None,
                      t_end=settle, position=False, rtol=1e-8, atol=1e-10)
        return bool(in_certified_region(self.design.certificate, r.q_final[0],
                                        fraction=self.hold_fraction))

    def _replan(self, q_now, t: float) -> MPCStep:
        """The re-solve of :meth:`step`."""
        ocp, L = self.ocp, self.ocp.layout
        old = self.plan
        dt = t - self.plan_t0
        T_rem = max(old.T - dt, self.sample)
        warm = (old.lam_x, old.lam_g)
        if dt <= 0:
            w0 = old.w.copy()
        elif dt < old.T:   # the previous plan, shifted by dt
            w0 = ocp.shifted(old, dt, T_rem)
        else:              # plan used up: guess "hold for one sample" from here
            w0 = ocp.guess(T_rem, np.full(L.N, self.ends.Ma), np.full(L.N, self.ends.cos_psi),
                           q0=[q_now])
            warm = None
        t0 = time.perf_counter()
        kw = dict(Tref=T_rem, q0=[q_now], weights=(1.0, 1e-3, 0.0),
                  Ts_bounds=(1e-3, max(3.0, 1.5 * self.design.T / T_rem)),
                  rho_fraction=self.rho_fraction)
        sol = ocp.solve(w0, warm=warm, **kw) if warm is not None else \
            ocp.solve(w0, kind="fast", **kw)
        if not sol.success and warm is not None:   # cold, adaptive barrier
            sol = ocp.solve(w0, kind="fast", **kw)
        if not sol.success:   # re-initialise: a dwell that lands from here (nominal model)
            sol = self._reinitialise(q_now, kw) or sol
        secs = time.perf_counter() - t0
        self._first = False
        if sol.success:
            self.plan, self.plan_t0 = sol, t
            T, M, C = sol.T, sol.Ma, sol.cos_psi
        elif dt < old.T:   # keep the rest of the previous plan
            T = old.T - dt
            M, C = self._control_at(old, dt, L.N)
        else:              # the previous plan is used up: hold
            T, M, C = 0.0, np.array([self.ends.Ma]), np.array([self.ends.cos_psi])
        if T < self.deadband:
            T, M, C = 0.0, np.array([self.ends.Ma]), np.array([self.ends.cos_psi])
        if T == 0.0:
            ctrl = PiecewiseConstant([0.0, self.sample], M, C)
        else:
            ctrl = PiecewiseConstant(np.linspace(0.0, T, len(M) + 1), np.maximum(M, 0.0),
                                     np.clip(C, -1, 1))
        return MPCStep(success=bool(sol.success), message=sol.message, T_plan=float(T),
                       control=ctrl, seconds=secs)

    def _reinitialise(self, q_now, kw):
        ocp, L = self.ocp, self.ocp.layout
        g = dwell_guess(ocp.swimmers[:1], ocp.ends[:1], ocp.certs[:1],
                        corners=corners("bang", self.ends, Ma_bounds=ocp.Ma_bounds,
                                        cos_psi_bounds=ocp.cos_psi_bounds),
                        settle=L.settle, D_max=40 * L.settle / 3, settle_factors=(1.0,),
                        fraction=0.8 * self.rho_fraction, q0=[q_now])
        if not g.success:
            return None
        w0 = ocp.guess(g.D, np.full(L.N, g.Ma), np.full(L.N, g.cos_psi), q0=[q_now])
        kw = dict(kw, Tref=g.D, Ts_bounds=(1e-3, max(3.0, 1.5 * self.design.T / g.D)))
        sol = ocp.solve(w0, kind="fast", **kw)
        return sol if sol.success else None

    @staticmethod
    def _control_at(sol, dt, N):
        T = sol.T
        mids = dt + (np.arange(N) + 0.5) * (max(T - dt, 1e-9) / N)
        k = np.clip((mids / T * len(sol.Ma)).astype(int), 0, len(sol.Ma) - 1)
        return sol.Ma[k], sol.cos_psi[k]


@dataclasses.dataclass(frozen=True, eq=False)
class ClosedLoopTrial:
    """One closed-loop run.

    Attributes
    ----------
    success : bool
        Settled on the swimmer's own target after release.
    T : float
        End of the last steering piece (units ``t_c``): the duration of the steering.
    t_release : float
        Time at which the measured orientation was inside the release region (or the time
        limit).
    steps : int
        Re-plans.
    solve_times : ndarray
        Seconds per re-plan (Ipopt call).
    solver_failures : int
        Re-plans that did not converge (previous plan kept).
    T_plans : ndarray
        Planned remaining duration at each re-plan.
    applied : ndarray (n, 4)
        Control pieces actually applied: ``(t_start, t_end, Ma, cos_psi)``.
    message : str

    Examples
    --------
    Returned by :func:`closed_loop`: A's closed loop with the time limit at 40 (four re-plans,
    then the hold and the classification; without the limit the controller re-plans until the
    measured orientation is in the release region, about 90 re-plans here):

    >>> from symswim import load_swimmer
    >>> from symswim.transition import design_transition
    >>> A = load_swimmer("A")
    >>> design = design_transition(A, Ma=0.015, cos_psi=0.01, N=10)
    >>> mpc = ShrinkingHorizonMPC(design, sample=10.0, symbolic=None)   # reuses design.ocp
    >>> trial = closed_loop(mpc, A, max_time=40.0)
    >>> trial.success, round(trial.T, 2), trial.t_release, trial.message
    (True, 35.09, 40.0, 'settled on the target')
    >>> trial.steps, trial.applied.shape[1], trial.solver_failures, trial.T_plans.shape
    (4, 4, 0, (4,))
    >>> closed_loop(mpc, load_swimmer("B"))
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: a transition needs a bistable point: 1 stable equilibria at ...
    """

    success: bool
    T: float
    t_release: float
    steps: int
    solve_times: np.ndarray
    solver_failures: int
    T_plans: np.ndarray
    applied: np.ndarray
    message: str

    def as_dict(self) -> dict:
        """JSON-ready summary (the arrays as lists)."""
        return {"success": self.success, "message": self.message, "T": self.T,
                "t_release": self.t_release, "steps": self.steps,
                "solver_failures": self.solver_failures,
                "solve_times": self.solve_times.tolist(), "T_plans": self.T_plans.tolist(),
                "applied": self.applied.tolist()}


def _pwc_window(ctrl, a, b):
    """The part of a PiecewiseConstant on ``[a, b]`` (shifted to start at 0)."""
    t = ctrl.t
    cut = np.unique(np.clip(np.concatenate([[a], t[(t > a) & (t < b)], [b]]), a, b))
    mids = 0.5 * (cut[1:] + cut[:-1])
    M, C = ctrl(mids)
    return PiecewiseConstant(cut - a, np.atleast_1d(M), np.atleast_1d(C))


class LangevinSimulator:
    """Thermal noise for :func:`closed_loop`: advances the true swimmer with the overdamped
    Langevin dynamics of :mod:`symswim.noise` (geometric Heun steps of
    :class:`symswim.noise.Model`, the full mobility, Langevin number ``xi = |m| B / (k_B T)``,
    the same quantity as ``symswim noise --langevin``) through each constant piece of the
    control.

    Step: :func:`symswim.noise.default_dt` of the piece's ``Ma`` (or ``dt``), shortened so that
    whole steps fill the piece. ``xi = inf`` is the noise-free limit (the same scheme, order 2,
    checked against :func:`symswim.dynamics.integrate` in tests/test_feedback.py).

    Parameters
    ----------
    xi : float
        Langevin number (> 0; ``inf`` allowed).
    seed : int, SeedSequence or None
    dt : float, optional

    Examples
    --------
    Held at a stable equilibrium of A: without noise it stays there, with ``xi = 100`` it
    wanders off a little:

    >>> from symswim import load_swimmer, solve
    >>> A = load_swimmer("A")
    >>> eq = solve(A, Ma=0.015, cos_psi=0.01).stable[1]
    >>> q = LangevinSimulator(float("inf"), seed=0).hold(A, eq.quaternion, 0.015, 0.01, 10.0)
    >>> round(abs(float(q @ eq.quaternion)), 9)
    1.0
    >>> q = LangevinSimulator(100.0, seed=0).hold(A, eq.quaternion, 0.015, 0.01, 10.0)
    >>> 0.9 < abs(float(q @ eq.quaternion)) < 1.0
    True
    >>> LangevinSimulator(0.0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --langevin must be > 0, got 0
    """

    def __init__(self, xi: float, *, seed=None, dt: float | None = None):
        xi = float(xi)
        if not (xi > 0) or math.isnan(xi):
            raise InputError(f"--langevin must be > 0, got {xi:g}")
        if dt is not None and not (math.isfinite(dt) and dt > 0):
            raise InputError(f"dt must be finite and > 0, got {dt}")
        self.xi, self.dt = xi, dt
        self.rng = np.random.default_rng(seed)
        self._models = ObjectCache()

    def _model(self, swimmer):
        return self._models.get(swimmer, "model", lambda: Model(swimmer, self.xi))

    def __call__(self, swimmer, q, control, t_end, t_eval):
        """``(t, q (n, 4), q_end)``: the state after the step ending nearest each of
        ``t_eval`` (within half a step), and at ``t_end``."""
        model = self._model(swimmer)
        y = np.asarray(q, dtype=float).reshape(4, 1) / np.linalg.norm(q)
        ph = np.zeros(1)
        t_eval = np.sort(np.asarray(list(t_eval), dtype=float))
        ts, qs = [], []
        t = 0.0
        edges = np.minimum(np.asarray(control.t, dtype=float), float(t_end))
        for a, b, M, C in zip(edges[:-1], edges[1:], control.Ma, control.cos_psi):
            if b <= a:
                continue
            h0 = default_dt(model, float(M)) if self.dt is None else self.dt
            n = max(1, math.ceil((b - a) / h0 - 1e-9))
            h = (b - a) / n
            for _ in range(n):
                Z = self.rng.standard_normal((model.n_noise, 1))
                y, _, ph, _, _ = model.step(y, None, ph, h, Z, float(M), float(C))
                t += h
                while len(ts) < t_eval.size and t >= t_eval[len(ts)] - 0.5 * h:
                    ts.append(t)
                    qs.append(y[:, 0].copy())
        while len(ts) < t_eval.size:   # times past the last step
            ts.append(t)
            qs.append(y[:, 0].copy())
        return np.asarray(ts), np.asarray(qs).reshape(-1, 4), y[:, 0].copy()

    def hold(self, swimmer, q, Ma, cos_psi, duration):
        """The orientation after ``duration`` at constant ``(Ma, cos_psi)`` under the noise."""
        ctrl = PiecewiseConstant([0.0, float(duration)], [Ma], [cos_psi])
        return self(swimmer, q, ctrl, float(duration), [])[2]


def _deterministic(swimmer, q, control, t_end, t_eval):
    r = integrate(swimmer, q, Ma=control, cos_psi=None, t_end=float(t_end),
                  t_eval=list(t_eval) or None, position=False, rtol=1e-8, atol=1e-10)
    return r.t, r.q[0], r.q_final[0]


#: A piece within this of the hold driving (relative in Ma, absolute in cos psi) holds: a
#: re-plan from the target's basin returns the hold up to Ipopt's tolerance (seen: 3e-8 off
#: with a 200 t_c sample, which had counted as steering until t = 800 for a T = 35 design).
HOLD_TOL = 1e-4


def _is_hold(Ma: float, cos_psi: float, ends) -> bool:
    return (abs(Ma - ends.Ma) <= HOLD_TOL * abs(ends.Ma)
            and abs(cos_psi - ends.cos_psi) <= HOLD_TOL)


def closed_loop(mpc: ShrinkingHorizonMPC, swimmer: Swimmer, *, noise: float = 0.0,
                delay: float = 0.0, seed: int | np.random.SeedSequence | None = None,
                max_time: float | None = None, hold: float | None = None,
                release_fraction: float = 0.5, simulator: Callable | None = None,
                langevin: float | None = None) -> ClosedLoopTrial:
    """Simulate the controller on ``swimmer`` from its own source equilibrium (matched by
    ``|v_ax|`` order); re-plan every sample until the *measured* orientation lies in
    ``release_fraction`` of the certified region, or ``max_time``; then hold and classify.

    Parameters
    ----------
    mpc : ShrinkingHorizonMPC
    swimmer : Swimmer
        The true model (``InputError`` if not bistable at the operating point).
    noise, delay : float
        The measurement rotation's standard deviation (rad); each measurement's age (>= 0).
    seed : int, SeedSequence or None
    max_time, hold, release_fraction : float
        Default the nominal ``T`` plus two settling phases; the classification's hold
        (:func:`symswim.transition.verify`); the release level (fraction of the certified one).
    simulator : callable ``(swimmer, q, control, t_end, t_eval) -> (t, q (n, 4), q_end)``
        Advances the true swimmer over one sample (default :func:`symswim.dynamics.integrate`);
        with a ``hold`` method it also holds the released swimmer before the classification.
    langevin : float, optional
        Thermal noise: a :class:`LangevinSimulator` of this Langevin number (seed: a child).

    Returns
    -------
    ClosedLoopTrial
        ``T`` is the end of the last steering (non-hold) piece.

    Examples
    --------
    See :class:`ClosedLoopTrial` (a closed loop of A, and a swimmer refused).
    """
    e_nom = mpc.ends
    ends = endpoints(swimmer, Ma=e_nom.Ma, cos_psi=e_nom.cos_psi, to=e_nom.to)
    rng = np.random.default_rng(seed)
    if langevin is not None:
        simulator = LangevinSimulator(langevin, seed=rng.bit_generator.seed_seq.spawn(1)[0])
    simulate = _deterministic if simulator is None else simulator
    max_time = mpc.design.T + 2 * mpc.design.settle if max_time is None else float(max_time)
    mpc.reset()
    run = _Run(q=ends.source.quaternion.copy())
    k = 0
    while True:
        t = k * mpc.sample
        q_meas = _measure(run, ends.source.quaternion, mpc.ocp.swimmers[0], t, noise=noise,
                          delay=delay, rng=rng)
        if (in_certified_region(mpc.design.certificate, q_meas, fraction=release_fraction)
                or t >= max_time):
            break   # observed inside the certified region: release for good
        step = mpc.step(q_meas, t)
        run.plans.append(step.T_plan)
        run.times.append(step.seconds)
        run.fails += int(not step.success)
        k += 1
        _advance(run, mpc, swimmer, step, t, k, delay=delay, simulate=simulate)
    q = run.q
    if getattr(simulate, "hold", None) is not None:
        q = simulate.hold(swimmer, q, ends.Ma, ends.cos_psi, mpc.design.settle)
    v = verify(swimmer, PiecewiseConstant([0.0, 1e-9], [ends.Ma], [ends.cos_psi]), ends,
               q0=q, hold=hold)
    return ClosedLoopTrial(success=bool(v.verified), T=float(run.T_steer), steps=k,
                           t_release=float(t),
                           solve_times=np.asarray(run.times), solver_failures=run.fails,
                           T_plans=np.asarray(run.plans), applied=np.asarray(run.applied),
                           message=v.message)


@dataclasses.dataclass(eq=False)
class _Run:
    """The mutable record of one closed loop: the true orientation, the pieces applied
    ``(t_start, t_end, Ma, cos_psi)``, the true orientations at the measurement times, the
    re-plans' seconds, failures and planned durations, and the end of the last steering
    piece."""

    q: np.ndarray
    applied: list = dataclasses.field(default_factory=list)
    meas: dict = dataclasses.field(default_factory=dict)
    times: list = dataclasses.field(default_factory=list)
    fails: int = 0
    plans: list = dataclasses.field(default_factory=list)
    T_steer: float = 0.0


def _measure(run, q_source, nominal, t, *, noise, delay, rng):
    """The orientation the controller sees at ``t``: the true one at ``t - delay`` (the
    source before the start) with the measurement noise, predicted over the delay with the
    nominal model under the control applied since."""
    tm = t - delay
    q_meas = noisy_orientation(run.meas[round(tm, 9)] if tm > 0 else q_source, noise, rng)
    if delay > 0 and tm > 0:
        pieces = [(max(a, tm), b, M, C) for a, b, M, C in run.applied if b > tm]
        pc = PiecewiseConstant([p[0] - tm for p in pieces] + [pieces[-1][1] - tm],
                               [p[2] for p in pieces], [p[3] for p in pieces])
        q_meas = integrate(nominal, q_meas, Ma=pc, cos_psi=None, t_end=float(pc.t[-1]),
                           position=False, rtol=1e-8, atol=1e-10).q_final[0]
    return q_meas


def _advance(run, mpc, swimmer, step, t, k, *, delay, simulate):
    """Apply re-plan ``k``'s first sample from ``t`` on the true swimmer (a plan that ends
    within the sample is followed by the hold), storing the true orientations at the later
    measurement times that fall inside it."""
    DT, e_nom = mpc.sample, mpc.ends
    ctrl = step.control
    if 0 < step.T_plan < DT:   # the plan ends within this sample: apply it, then hold
        ctrl = with_hold(ctrl, e_nom, hold=DT - step.T_plan)
    part = _pwc_window(ctrl, 0.0, DT)
    # the later measurement times j DT - delay that fall inside this segment
    js = np.arange(k, k + int(delay / DT) + 3)
    m = js * DT - delay
    m = m[(m > t) & (m <= t + DT)]
    rt, rq, q_end = simulate(swimmer, run.q, part, DT, np.minimum(m - t, DT))
    for tj in m:
        run.meas[round(float(tj), 9)] = rq[int(np.argmin(np.abs(rt - (tj - t))))]
    for a, b, M, C in zip(part.t[:-1], part.t[1:], part.Ma, part.cos_psi):
        run.applied.append((t + a, t + b, float(M), float(C)))
        if not _is_hold(M, C, e_nom):
            run.T_steer = t + b
    run.q = q_end


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class ClosedLoopStudy:
    """What every closed-loop study on perturbed swimmers reports (:class:`FeedbackResult` of
    ``transition --feedback``, :class:`symswim.navigation.feedback.NavigationFeedback` of
    ``navigate --feedback``): the success rate, the time and the cost per re-plan, and the
    options of the simulated swimmers. Built by keyword; :func:`study_statistics` computes the
    statistics from the trials.

    Attributes
    ----------
    success : bool
        Every trial ran (landed or not) and at least one did.
    message : str
    success_rate : float
        Landed / trials.
    ci : (float, float)
        95 % Wilson interval of the rate.
    T_mean : float
        Mean time of the landed trials (NaN if none).
    solve_time_mean, solve_time_max : float
        Seconds per re-plan.
    trials : tuple
        The trials (each with ``success``, ``T``, ``solve_times`` and ``as_dict``).
    sample, noise, delay : float
    perturb : (float, float)
        ``(rel, deg)`` of :func:`symswim.transition.perturbed_swimmers`.
    langevin : float or None
        Langevin number of the thermal noise (``None``: deterministic swimmers).

    Examples
    --------
    A study of no trials (the subclasses add the reference time's key; the interval is the
    Wilson interval of 0 of 1, as both studies reported it before they shared this class):

    >>> s = ClosedLoopStudy(success=False, message="no trial", **study_statistics([]),
    ...                     trials=(), sample=20.0, noise=0.0, delay=0.0, perturb=(0.0, 0.0))
    >>> d = s.as_dict()
    >>> d["trials"], d["success_rate"], [round(c, 4) for c in d["success_ci"]]
    (0, nan, [0.0, 0.7935])
    """

    success: bool
    message: str
    success_rate: float
    ci: tuple
    T_mean: float
    solve_time_mean: float
    solve_time_max: float
    trials: tuple
    sample: float
    noise: float
    delay: float
    perturb: tuple
    langevin: float | None = None

    def reference_dict(self) -> dict:
        """The JSON key of the time the trials are compared with (none here; the nominal
        ``T`` in the subclasses), placed after ``T_mean``."""
        return {}

    def trial_dict(self, trial) -> dict:
        """One trial's JSON entry (default its ``as_dict()``)."""
        return trial.as_dict()

    def study_dict(self) -> dict:
        """The shared JSON keys, without ``success`` and ``message`` (the commands merge them
        into their own result's)."""
        return {"success_rate": self.success_rate, "success_ci": list(self.ci),
                "T_mean": self.T_mean, **self.reference_dict(),
                "solve_time_mean": self.solve_time_mean,
                "solve_time_max": self.solve_time_max, "trials": len(self.trials),
                "sample": self.sample, "noise": self.noise, "delay": self.delay,
                "perturb": list(self.perturb), "langevin": self.langevin,
                "trial_results": [self.trial_dict(t) for t in self.trials]}

    def as_dict(self) -> dict:
        """JSON-ready: ``success``, ``message`` and :meth:`study_dict`."""
        return {"success": self.success, "message": self.message, **self.study_dict()}


def study_statistics(trials) -> dict:
    """The statistics of :class:`ClosedLoopStudy` from its trials, as keywords:
    ``success_rate`` (NaN without trials), ``ci`` (95 % Wilson), ``T_mean`` (of the landed
    ones, NaN if none), ``solve_time_mean`` and ``solve_time_max`` over every re-plan of every
    trial (0 if there was none).

    Examples
    --------
    >>> from types import SimpleNamespace as T
    >>> import numpy as np
    >>> st = study_statistics([T(success=True, T=10.0, solve_times=np.array([0.1, 0.3])),
    ...                        T(success=False, T=50.0, solve_times=np.array([0.2]))])
    >>> st["success_rate"], st["T_mean"], round(st["solve_time_mean"], 12), st["solve_time_max"]
    (0.5, 10.0, 0.2, 0.3)
    >>> [round(c, 4) for c in st["ci"]]
    [0.0945, 0.9055]
    """
    n = len(trials)
    ok = [t for t in trials if t.success]
    lo, hi = wilson_interval(len(ok), max(n, 1))
    st = np.concatenate([np.asarray(t.solve_times, float) for t in trials] + [np.zeros(0)])
    st = st if st.size else np.zeros(1)
    return {"success_rate": len(ok) / n if n else math.nan, "ci": (float(lo), float(hi)),
            "T_mean": float(np.mean([t.T for t in ok])) if ok else math.nan,
            "solve_time_mean": float(np.mean(st)), "solve_time_max": float(np.max(st))}


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class FeedbackResult(ClosedLoopStudy):
    """Closed-loop transitions on perturbed swimmers (:func:`feedback_trials`): the fields of
    :class:`ClosedLoopStudy` and the nominal design's time.

    Attributes
    ----------
    success : bool
        At least one trial ran and every bistable one was simulated.
    success_rate, ci, T_mean, solve_time_mean, solve_time_max, sample, noise, delay, perturb,
    langevin, message
        As in :class:`ClosedLoopStudy` (``T_mean``: the mean steering time ``T`` of the
        landed trials).
    trials : tuple of ClosedLoopTrial
    T_nominal : float
        The nominal open-loop design's ``T``.
    n_drawn : int
        Perturbed swimmers drawn (those not bistable at the operating point are redrawn).
    robust_models : int
        Models of the controller's error ball (0: the nominal terminal set only); JSON key
        ``robust_models``.

    Examples
    --------
    Returned by :func:`feedback_trials` (its trials take seconds each); here built by keyword
    from one time-limited closed loop of A (:func:`closed_loop`), and its JSON:

    >>> from symswim import load_swimmer
    >>> from symswim.dynamics import wilson_interval
    >>> from symswim.transition import design_transition
    >>> A = load_swimmer("A")
    >>> design = design_transition(A, Ma=0.015, cos_psi=0.01, N=10)
    >>> trial = closed_loop(ShrinkingHorizonMPC(design, sample=10.0, symbolic=None), A,
    ...                     max_time=40.0)
    >>> ci = tuple(float(c) for c in wilson_interval(1, 1))
    >>> r = FeedbackResult(success=True, success_rate=1.0, ci=ci,
    ...                    T_mean=trial.T, T_nominal=design.T,
    ...                    solve_time_mean=float(trial.solve_times.mean()),
    ...                    solve_time_max=float(trial.solve_times.max()), trials=(trial,),
    ...                    sample=10.0, noise=0.0, delay=0.0, perturb=(0.0, 0.0), n_drawn=1,
    ...                    message="one trial")
    >>> d = r.study_dict()
    >>> d["success_rate"], d["trials"], round(d["T_mean"], 2)
    (1.0, 1, 35.09)
    >>> [round(c, 4) for c in d["success_ci"]]
    [0.2065, 1.0]
    >>> d["trial_results"]
    [{'success': True, 'T': 35.09..., 'steps': 4, 'solver_failures': 0}]
    >>> r.as_dict()["message"], list(r.as_dict())[2:] == list(d)
    ('one trial', True)
    """

    T_nominal: float
    n_drawn: int
    robust_models: int = 0

    def study_dict(self) -> dict:
        """:meth:`ClosedLoopStudy.study_dict` and ``robust_models``."""
        return {**super().study_dict(), "robust_models": self.robust_models}

    def reference_dict(self) -> dict:
        """``T_nominal``."""
        return {"T_nominal": self.T_nominal}

    def trial_dict(self, trial) -> dict:
        """A short entry per trial: ``success``, ``T``, ``steps``, ``solver_failures``."""
        return {"success": trial.success, "T": trial.T, "steps": trial.steps,
                "solver_failures": trial.solver_failures}


def feedback_trials(design: TransitionResult, *, sample: float, trials: int = 30,
                    rel: float = 0.03, deg: float = 3.0, noise: float = 0.0,
                    delay: float = 0.0, seed: int | None = 0, rho_fraction: float = 0.5,
                    symbolic: str | None = "expand", hold_fraction: float | None = None,
                    progress: Callable[[int, int], object] | None = None,
                    simulator: Callable | None = None,
                    langevin: float | None = None,
                    robust_models: int = 8) -> FeedbackResult:
    """Closed loop (:func:`closed_loop`) on ``trials`` perturbed swimmers bistable at the
    design's operating point (:func:`symswim.transition.perturbed_swimmers` with
    ``bistable_at``; ``rel = deg = 0``: the nominal swimmer itself, noise only);
    ``simulator`` and ``langevin`` (thermal noise, Langevin number) as in
    :func:`closed_loop`.

    Parameters
    ----------
    design : TransitionResult
        A successful nominal design.
    sample : float
    trials : int
    rel, deg : float
        Perturbation (:func:`symswim.transition.perturbed_swimmers`; both 0: the nominal one).
    noise, delay, seed, simulator, langevin
        As in :func:`closed_loop`.
    rho_fraction, symbolic, hold_fraction
        As in :class:`ShrinkingHorizonMPC`.
    robust_models : int
        Models sampled from the error ball ``(rel, deg)`` for the controller's robust terminal
        set (:func:`symswim.transition.error_ball` with a seed derived from ``seed`` but not
        the simulated swimmers'; :class:`ShrinkingHorizonMPC`'s ``robust``); ``0``, or
        ``rel = deg = 0``: the nominal terminal set only (the controller before session 7).
    progress : callable, optional
        Called as ``progress(done, total)`` after each trial.

    Returns
    -------
    FeedbackResult

    Raises
    ------
    InputError
        Bad ``trials``, ``noise``, ``delay`` or perturbation, or a ``sample`` or ``delay``
        that does not fit the closed loop's time limit (nominal ``T`` plus two settling
        phases; :func:`check_closed_loop_horizon`), checked before any simulation.

    Examples
    --------
    Each trial re-plans every sample until release (seconds per trial); the options are checked
    first:

    >>> from symswim import load_swimmer
    >>> from symswim.transition import design_transition
    >>> A = load_swimmer("A")
    >>> design = design_transition(A, Ma=0.015, cos_psi=0.01, N=10)
    >>> feedback_trials(design, sample=10.0, trials=0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --trials must be an integer in [1, 10000], got 0
    >>> feedback_trials(design, sample=10.0, deg=90.0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --perturb must be REL in [0, 0.5], DEG in [0, 90), got 0.03,90
    >>> feedback_trials(design, sample=1e9)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --sample 1e+09 is longer than the closed loop's time limit ...
    """
    check_feedback_options(sample=sample, noise=noise, delay=delay, trials=trials, rel=rel,
                           deg=deg, langevin=langevin)
    check_closed_loop_horizon(sample, delay, design.T + 2 * design.settle)
    if isinstance(robust_models, bool) or int(robust_models) != robust_models \
            or not 0 <= robust_models <= 100:
        raise InputError(f"--robust-models must be an integer in [0, 100], got {robust_models}")
    sws, ball = _study_models(design, int(trials), rel=rel, deg=deg, seed=seed,
                              robust_models=int(robust_models))
    mpc = ShrinkingHorizonMPC(design, sample=sample, rho_fraction=rho_fraction,
                              symbolic=symbolic, hold_fraction=hold_fraction, robust=ball)
    out = []
    ss = np.random.SeedSequence(seed)
    for sw, s in zip(sws, ss.spawn(len(sws))):
        out.append(closed_loop(mpc, sw, noise=noise, delay=delay, seed=s,
                               simulator=simulator, langevin=langevin))
        if progress is not None:
            progress(len(out), len(sws))
    return _feedback_result(design, out, ball, sample=sample, noise=noise, delay=delay,
                            rel=rel, deg=deg, langevin=langevin)


def _study_models(design, trials, *, rel, deg, seed, robust_models):
    """The simulated swimmers of :func:`feedback_trials` (the nominal one without model
    error) and the controller's error ball (``None`` without model error or models)."""
    e = design.endpoints
    nominal = design.ocp.swimmers[0]
    if rel == 0 and deg == 0:
        return [nominal] * trials, None
    sws = perturbed_swimmers(nominal, trials, rel=rel, angle_deg=deg, seed=seed,
                             bistable_at=(e.Ma, e.cos_psi))
    if robust_models == 0:
        return sws, None
    # the ball's own seed: never the simulated swimmers'
    return sws, error_ball(nominal, Ma=e.Ma, cos_psi=e.cos_psi, to=e.to, n=robust_models,
                           rel=rel, angle_deg=deg,
                           seed=[0 if seed is None else int(seed), BALL_SEED])


def _feedback_result(design, out, ball, *, sample, noise, delay, rel, deg, langevin):
    """The :class:`FeedbackResult` of the trials ``out``."""
    n = len(out)
    stats = study_statistics(out)
    thermal = "" if langevin is None else f", thermal noise xi = {langevin:g}"
    robust = "" if ball is None else f"; robust terminal set of {len(ball.swimmers)} models"
    msg = (f"{sum(t.success for t in out)}/{n} perturbed swimmers landed (rel {rel:g}, "
           f"{deg:g} deg, noise {noise:g} rad, delay {delay:g}, sample {sample:g}{thermal}); "
           f"mean time {stats['T_mean']:.4g} vs nominal {design.T:.4g}; "
           f"{stats['solve_time_mean'] * 1e3:.1f} ms per re-plan{robust}")
    return FeedbackResult(success=n > 0, message=msg, **stats, T_nominal=float(design.T),
                          trials=tuple(out), sample=float(sample), noise=float(noise),
                          delay=float(delay), perturb=(float(rel), float(deg)), n_drawn=n,
                          langevin=None if langevin is None else float(langevin),
                          robust_models=0 if ball is None else len(ball.swimmers) - 1)

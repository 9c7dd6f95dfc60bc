"""Navigation in closed loop (issue 27 item 5): re-planning from the observed position.

Controller
----------
A shrinking-horizon model-predictive controller around a planned navigation
(:func:`~symswim.navigation.planner.plan_navigation`): the minimum-time OCP of the planner
(:func:`~symswim.navigation.planner.navigation_ocp`, built once, ``N`` intervals, the same
margins and obstacles, free duration) is re-solved every ``sample`` from the *estimated* present
position and the present axis (the axis is the control: it is known exactly), warm-started from
the previous plan shifted by one sample with its multipliers; the first ``sample`` of the new
plan (its axis rates) is applied. When a plan ends within the sample the rest of it is applied
and the field is switched off (the swimmer stops: Stokes flow, no inertia). A failed re-solve
keeps the rest of the previous plan.

Estimate
--------
The camera sees the position ``delay`` late with isotropic Gaussian noise of standard deviation
``noise`` per component (body lengths), every ``sample``. The controller predicts with the
reduced model (:class:`~symswim.navigation.reduced.ReducedModel`, under the axis path it
applied) and corrects with a Kalman filter per component: the prediction over one sample has
the variance ``(model_error v_ax sample)^2`` (the relative error of the reduced model's step),
the measurement ``noise^2``; then it predicts over the delay to the present. Without noise the
filter takes the measurement as it is.

Closed loop
-----------
The true swimmer (perturbed: :func:`symswim.transition.perturbed_swimmers`, 3 % on M12 and
M22, the magnetisation turned by 3 degrees, or other values) is simulated on the full lab-frame
model (:class:`~symswim.navigation.model.MovingAxisModel`) under exactly the field the
controller commands, from the start on its *own* branch equilibrium, with scipy's DOP853, or
under thermal noise (``langevin = xi``, the Langevin number of :mod:`symswim.noise`) with
geometric Heun steps of the lab-frame Langevin equation. A trial *lands* when the field is
switched off within ``tol`` of the target, with the clearance kept on the true path.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from ..brownian import EnvironmentDynamics, brownian, step_limits
from ..dynamics import quaternion_distance
from ..equilibria import solve
from ..errors import InputError
from ..feedback import (
    ClosedLoopStudy,
    check_closed_loop_horizon,
    check_feedback_options,
    study_statistics,
)
from ..transition import perturbed_swimmers
from .field import AxisPath, MovingAxisField, rotation_about
from .model import MovingAxisModel, lab_orientation
from .planner import NavigationPlan, navigation_ocp, polyline_guess

__all__ = ["Replan", "NavigationMPC", "NavigationTrial", "NavigationFeedback",
           "navigation_closed_loop", "navigation_feedback"]

@dataclasses.dataclass(frozen=True, eq=False)
class Replan:
    """One re-plan of :class:`NavigationMPC`.

    Attributes
    ----------
    success : bool
        Ipopt converged (else the previous plan is kept).
    message : str
    T_plan : float
        Planned remaining duration from the re-plan's time (units ``t_c``).
    t : ndarray (K + 1,)
        The plan's interval boundaries (absolute times).
    omega : ndarray (K, 3)
        The axis' angular velocity on each interval.
    seconds : float
        Wall time of the re-plan.
    iterations : int

    Examples
    --------
    >>> r = Replan(True, "Solve_Succeeded", 100.0, np.array([0.0, 50, 100]),
    ...            np.zeros((2, 3)), 0.02, 4)
    >>> r.as_dict()
    {'success': True, 'message': 'Solve_Succeeded', 'T_plan': 100.0, 'seconds': 0.02,
     'iterations': 4}
    """

    success: bool
    message: str
    T_plan: float
    t: np.ndarray
    omega: np.ndarray
    seconds: float
    iterations: int

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "T_plan": self.T_plan,
                "seconds": self.seconds, "iterations": self.iterations}


class NavigationMPC:
    """The shrinking-horizon controller around a plan (module docstring).

    Parameters
    ----------
    plan : NavigationPlan
        A successful plan (its reduced model, obstacles, target, tolerance and margin).
    sample : float
        Re-planning interval (units ``t_c``).
    N : int
        Control intervals of the re-planned OCP.
    aim : float
        The re-plans aim at this fraction of the plan's tolerance.
    noise, model_error : float
        The camera's position noise and the reduced model's relative error per step that the
        filter assumes (module docstring); they set the back-off ``3 sigma`` of the filter's
        steady-state error, added to the clearance.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.navigation.planner import plan_navigation
    >>> A = load_swimmer("A")
    >>> plan = plan_navigation(A, start=[0, 0, 0], target=[2, 0, 0], tol=0.2, N=10,
    ...                        Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0), verify=False)
    >>> mpc = NavigationMPC(plan, sample=100.0, N=10)
    >>> r = mpc.step(plan.start, plan.axis_nodes[0], 0.0)
    >>> r.success, bool(abs(r.T_plan / plan.T - 1) < 0.1)   # it aims at half the tolerance
    (True, True)
    """

    def __init__(self, plan: NavigationPlan, *, sample: float, N: int = 12, aim: float = 0.5,
                 noise: float = 0.0, model_error: float = 0.05):
        if not plan.success or plan.model is None or plan.polyline is None:
            raise InputError(f"feedback needs a successful plan: {plan.message}")
        check_feedback_options(sample=sample)
        if isinstance(N, bool) or int(N) != N or N < 2:
            raise InputError(f"N must be an integer >= 2, got {N!r}")
        self.plan, self.model, self.N = plan, plan.model, int(N)
        self.sample = float(sample)
        self.T_ref = float(plan.T)
        self.scale = max(1.0, plan.polyline.length / 10.0)
        if not 0 < aim <= 1:
            raise InputError(f"aim must be in (0, 1], got {aim!r}")
        if not (math.isfinite(model_error) and model_error > 0):
            raise InputError(f"model_error must be finite and > 0, got {model_error!r}")
        check_feedback_options(sample=sample, noise=noise)
        self.margin = float(plan.stats["margin"])
        #: the re-plans aim at ``aim`` of the tolerance (room for the estimate's error)
        self.tol = aim * plan.tol
        self.model_error, self.noise = float(model_error), float(noise)
        #: the filter's prediction variance per sample and component
        self.q_step = (self.model_error * self.model.v_ax * self.sample) ** 2
        Q, R = self.q_step, self.noise ** 2
        #: three standard deviations of the filter's steady-state error, kept off the
        #: obstacles on top of the plan's clearance and margin
        self.backoff = 3.0 * math.sqrt(0.5 * (math.sqrt(Q * Q + 4 * Q * R) - Q))
        obstacles = dataclasses.replace(plan.obstacles,
                                        clearance=plan.obstacles.clearance + self.backoff)
        self.clearance = obstacles.clearance + self.margin
        self.ocp = navigation_ocp(self.model, obstacles, plan.target, self.N, self.tol,
                                  self.T_ref, self.scale, self.margin,
                                  duration_bounds=(1e-4, 3.0), flow=plan.flow)
        self.ocp.solver("warm", "warm")
        self.sol = None
        first = self.step(plan.start, plan.axis_nodes[0], 0.0)   # before the run: offline
        if not first.success:
            raise InputError(f"the closed loop's first plan failed: {first.message}")
        self._first = (self.sol, self.T_sol, first.seconds)

    @property
    def r_end(self) -> float:
        """The radius about the target that the re-plans reach (their tolerance less the
        margin)."""
        return self.tol - min(0.5 * self.tol, self.margin)

    def reset(self):
        """Back to the first plan (made once, before the run: a new trial)."""
        self.sol, self.T_sol, _ = self._first
        self.t_sol = 0.0

    def feasible_start(self, x) -> np.ndarray:
        """``x`` moved out of the obstacles' margin zone and into the box by the shortest
        step (a noisy estimate near an obstacle would make the OCP's start infeasible)."""
        x = np.asarray(x, dtype=float).copy()
        obs, c = self.plan.obstacles, self.clearance * (1 + 1e-6)
        for _ in range(5):
            g = obs.clearances(x)[0]
            if not g.size or g.min() >= c:
                break
            k = int(np.argmin(g))
            e = 1e-6
            grad = np.array([(obs.clearances(x + e * d)[0][k] - g[k]) / e for d in np.eye(3)])
            x = x + (c - g[k]) * grad / max(float(grad @ grad), 1e-12)
        if obs.box is not None:
            x = np.clip(x, np.asarray(obs.box.lower) + c, np.asarray(obs.box.upper) - c)
        return x

    def step(self, x, n, t: float) -> Replan:
        """Re-plan at ``t`` from the estimated position ``x`` and the axis ``n``."""
        ocp, L = self.ocp, self.ocp.layout
        x = self.feasible_start(x)
        lbw, ubw = ocp.bounds(x0=[np.concatenate([x / self.scale, np.asarray(n, float)])])
        t0 = time.perf_counter()
        if self.sol is None:
            sol = ocp.solve(polyline_guess(ocp, self.plan.polyline, self.model, self.N,
                                           self.T_ref, self.scale), lbw=lbw, ubw=ubw)
        else:
            w0 = self._shifted(t - self.t_sol)
            sol = ocp.solve(w0, lbw=lbw, ubw=ubw, kind="warm",
                            warm=(self.sol.lam_x, self.sol.lam_g))
            if not sol.success:
                sol = ocp.solve(w0, lbw=lbw, ubw=ubw)
        secs = time.perf_counter() - t0
        if sol.success:
            self.sol, self.t_sol = sol, float(t)
            self.T_sol = float(L.get(sol.w, "durations")[0]) * self.T_ref
        if self.sol is None:   # nothing planned yet: stop
            return Replan(False, sol.message, 0.0, np.array([float(t)]), np.zeros((0, 3)),
                          secs, sol.iterations)
        tb = self.t_sol + np.linspace(0.0, self.T_sol, self.N + 1)
        return Replan(bool(sol.success), sol.message, max(float(tb[-1] - t), 0.0), tb,
                      L.get(self.sol.w, "u0") * self.model.W_safe, secs, sol.iterations)

    def _shifted(self, dt: float) -> np.ndarray:
        """The previous solution shifted by ``dt``: states interpolated in time, the controls
        of the interval each new one starts in, the duration shortened by ``dt``."""
        ocp, L, N = self.ocp, self.ocp.layout, self.N
        T = self.T_sol
        Tn = max(T - dt, 1e-3 * self.T_ref)
        told = ocp.times([T])
        X = L.get(self.sol.w, "x0")
        tnew = np.minimum(dt + ocp.times([Tn]), T)
        Xn = np.array([np.interp(tnew, told, row) for row in X])
        Xn[3:] /= np.linalg.norm(Xn[3:], axis=0, keepdims=True)
        U = L.get(self.sol.w, "u0")
        k = np.clip(((dt + (np.arange(N) + 0.5) * Tn / N) / T * N).astype(int), 0, N - 1)
        return ocp.guess(durations=[Tn / self.T_ref], u=[U[k]], states=[Xn])


@dataclasses.dataclass(frozen=True, eq=False)
class NavigationTrial:
    """One closed-loop navigation on the full model.

    Attributes
    ----------
    success : bool
        The field was switched off within ``tol`` of the target and the clearance was kept.
    message : str
    T : float
        When the field was switched off (units ``t_c``; the time limit on failure).
    x_final : ndarray (3,)
        The true position then.
    miss : float
        ``|x_final - target|``.
    min_clearance : float
        Over the true path (inf without obstacles).
    steps : int
        Re-plans.
    solve_times : ndarray
        Seconds per re-plan.
    solver_failures : int
    t, x : ndarray
        The true path (times, positions ``(n, 3)``).
    x_est : ndarray (steps, 3)
        The controller's estimate at each re-plan.

    Examples
    --------
    Returned by :func:`navigation_closed_loop` (see there).
    """

    success: bool
    message: str
    T: float
    x_final: np.ndarray
    miss: float
    min_clearance: float
    steps: int
    solve_times: np.ndarray
    solver_failures: int
    t: np.ndarray
    x: np.ndarray
    x_est: np.ndarray

    def as_dict(self) -> dict:
        """JSON-ready summary (without the paths)."""
        return {"success": self.success, "message": self.message, "T": self.T,
                "x_final": self.x_final.tolist(), "miss": self.miss,
                "min_clearance": self.min_clearance, "steps": self.steps,
                "solver_failures": self.solver_failures,
                "solve_time_mean": float(np.mean(self.solve_times))
                if self.solve_times.size else None}


class _Estimator:
    """The Kalman filter of the position per component (module docstring), with the
    reduced model's prediction under the applied axis path."""

    def __init__(self, model, start, *, noise, q_step, flow=None):
        self.model, self.flow = model, flow
        self.x, self.t, self.P = np.asarray(start, float).copy(), 0.0, 0.0
        self.R, self.q_step = float(noise) ** 2, float(q_step)
        self.pieces = []   # (t_a, t_b, n_a, omega) applied

    def predict(self, x, a: float, b: float) -> np.ndarray:
        """``x`` at ``a`` carried to ``b`` by the reduced model under the applied pieces."""
        for ta, tb, na, om in self.pieces:
            lo, hi = max(a, ta), min(b, tb)
            if hi <= lo:
                continue
            W = float(np.linalg.norm(om))
            n = na if W == 0 else rotation_about(om / W, W * (lo - ta)) @ na
            x = self.model.propagate(x, n, [om], hi - lo, substeps=8, flow=self.flow)[-1]
        return x

    def update(self, z, tm: float, sample: float):
        """Fold in the measurement ``z`` of the position at ``tm``."""
        prior = self.predict(self.x, self.t, tm)
        P = self.P + self.q_step * max(tm - self.t, 0.0) / sample
        K = 1.0 if self.R == 0 else P / (P + self.R)
        self.x, self.P, self.t = prior + K * (np.asarray(z) - prior), (1 - K) * P, tm


class _Truth:
    """The true swimmer on the full model: its state, the commanded axis and frame, the path."""

    def __init__(self, swimmer, eq, plan, *, langevin, rng, flow=None, wall=None):
        self.full = MovingAxisModel(swimmer, flow=flow, wall=wall)
        self.Ma, self.cos_psi = plan.model.Ma, plan.model.cos_psi
        n0 = np.asarray(plan.axis_nodes[0], float)
        f0 = MovingAxisField(AxisPath.fixed(n0), Ma=self.Ma, cos_psi=self.cos_psi)
        self.y = np.concatenate([plan.start, lab_orientation(eq.quaternion, f0)])
        self.t, self.n, self.F = 0.0, n0, f0.axis.frame0
        self.ts, self.xs = [0.0], [self.y[:3].copy()]
        self.xi, self.rng = langevin, rng
        if langevin is not None:   # the lab-frame Brownian model of symswim.brownian
            self.dynamics = EnvironmentDynamics(swimmer, flow=flow, wall=wall)

    def apply(self, omega, b: float, outputs: int = 8) -> bool:
        """Turn the axis at ``omega`` from the present time to ``b``; False if the integration
        failed."""
        a = self.t
        W = float(np.linalg.norm(omega))
        n1 = self.n if W == 0 else rotation_about(omega / W, W * (b - a)) @ self.n
        axis = AxisPath(t=[a, b], axes=[self.n, n1 / np.linalg.norm(n1)], frame0=self.F)
        field = MovingAxisField(axis, Ma=self.Ma, cos_psi=self.cos_psi)
        te = np.linspace(a, b, outputs + 1)[1:]
        if self.xi is None:
            sol = solve_ivp(self.full.rhs, (a, b), self.y, method="DOP853", t_eval=te,
                            rtol=1e-8, atol=1e-10, args=(field,))
            if not sol.success:
                return False
            ys = sol.y.T
        else:
            ys = self._langevin(field, a, b, te)
            if ys is None:
                return False
        self.y, self.t, self.n, self.F = ys[-1], b, axis.axes[-1], axis.frame(b)[0]
        self.ts.extend(te.tolist())
        self.xs.extend(list(ys[:, :3]))
        return True

    def _langevin(self, field, a, b, te):
        """The lab-frame Brownian model (:func:`symswim.brownian.brownian`: geometric
        predictor-corrector steps, the drift of a pose-dependent mobility included) from ``a``
        to ``b`` under ``field``, at whole steps nearest the output times ``te``."""
        dyn = self.dynamics.with_field(field)
        h = step_limits(dyn, float(self.xi), None)   # the default step, the field included
        n = max(te.size, math.ceil((b - a) / h - 1e-9))
        run = brownian(dyn, xi=self.xi, t_end=b - a, t0=a,
                       dt=(b - a) / n, x0=self.y[:3], q0=self.y[3:7], seed=self.rng,
                       n_out=te.size + 1)
        if not run.success:
            return None
        return np.hstack([run.x[0, 1:], run.q[0, 1:]])

    def position(self, t: float) -> np.ndarray:
        """The true position at a past time ``t`` (interpolated in the outputs)."""
        X = np.asarray(self.xs)
        return np.array([np.interp(t, self.ts, X[:, i]) for i in range(3)])


def _own_branch(swimmer, plan):
    """The true swimmer's stable equilibrium nearest the plan's branch (None if none)."""
    eq0 = plan.model.equilibrium
    st = solve(swimmer, Ma=eq0.Ma, cos_psi=eq0.cos_psi).stable
    good = [e for e in st if e.v_ax > 0]
    if not good:
        return None
    d = quaternion_distance(np.array([e.quaternion for e in good]), eq0.quaternion)
    return good[int(np.argmin(d))]


def navigation_closed_loop(mpc: NavigationMPC, swimmer, *, noise: float = 0.0,
                           delay: float = 0.0,
                           seed: int | np.random.SeedSequence | None = None,
                           langevin: float | None = None, max_time: float | None = None,
                           flow=None, wall=None) -> NavigationTrial:
    """Simulate the controller on ``swimmer`` (the true model) from the plan's start, on its
    own branch for the start axis (module docstring).

    Parameters
    ----------
    mpc : NavigationMPC
    swimmer : Swimmer
        The true swimmer (for example perturbed).
    noise, delay : float
        The position measurement's standard deviation per component and its age (units ``l``,
        ``t_c``).
    seed : int, SeedSequence or None
    langevin : float, optional
        Thermal noise on the true swimmer: the Langevin number ``xi``.
    max_time : float, optional
        Default three times the plan's ``T``.
    flow, wall : optional
        The true environment (:mod:`symswim.environment`; default the plan's). The
        controller predicts with the plan's flow.

    Returns
    -------
    NavigationTrial

    Examples
    --------
    On the nominal swimmer with a noisy camera, two body lengths ahead:

    >>> from symswim import load_swimmer
    >>> from symswim.navigation.planner import plan_navigation
    >>> A = load_swimmer("A")
    >>> plan = plan_navigation(A, start=[0, 0, 0], target=[2, 0, 0], tol=0.3, N=10,
    ...                        Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0), verify=False)
    >>> mpc = NavigationMPC(plan, sample=300.0, N=10, noise=0.1)
    >>> trial = navigation_closed_loop(mpc, A, noise=0.1, seed=1)
    >>> trial.success, trial.steps > 3, bool(trial.miss < 0.3)
    (True, True, True)
    """
    plan = mpc.plan
    check_feedback_options(sample=mpc.sample, noise=noise, delay=delay)
    max_time = 3.0 * plan.T if max_time is None else float(max_time)
    rng = np.random.default_rng(seed)
    eq = _own_branch(swimmer, plan)
    if eq is None:
        return _no_branch(plan)
    truth = _Truth(swimmer, eq, plan, langevin=langevin, rng=rng,
                   flow=plan.flow if flow is None else flow,
                   wall=plan.wall if wall is None else wall)
    est = _Estimator(plan.model, plan.start, noise=noise, flow=plan.flow,
                     q_step=mpc.q_step)
    mpc.reset()
    r_end = mpc.r_end
    times, fails, x_est, k, msg = [], 0, [], 0, "time limit reached"
    while truth.t < max_time:
        t = truth.t
        x_now = _observe(est, truth, t, noise, delay, rng, mpc.sample)
        x_est.append(x_now)
        if np.linalg.norm(x_now - plan.target) <= r_end:
            msg = "estimated within the tolerance: field off"
            break
        rp = mpc.step(x_now, truth.n, t)
        times.append(rp.seconds)
        fails += int(not rp.success)
        k += 1
        done = _apply(truth, est, rp, min(t + mpc.sample, max_time))
        if done is not None:
            msg = done
            break
    return _trial(plan, truth, msg, k, times, fails, x_est)


def _observe(est, truth, t, noise, delay, rng, sample):
    """The controller's estimate of the present position at ``t`` (module docstring)."""
    tm = t - delay
    if tm >= 0:   # (at t = 0 the start is known: the filter's variance is 0 there)
        z = truth.position(tm) + (noise * rng.standard_normal(3) if noise > 0 else 0.0)
        est.update(z, tm, sample)
    return est.predict(est.x.copy(), est.t, t)


def _apply(truth, est, rp, t_end):
    """Apply the plan ``rp`` on ``[truth.t, t_end]``; a message when the run ends."""
    if rp.T_plan <= 0 or rp.omega.shape[0] == 0:
        return f"re-plan failed with nothing planned: {rp.message}"
    stop = rp.t[-1] <= t_end
    t_end = min(t_end, float(rp.t[-1]))
    cuts = np.unique(np.concatenate([[truth.t], rp.t[(rp.t > truth.t) & (rp.t < t_end)],
                                     [t_end]]))
    for a, b in zip(cuts[:-1], cuts[1:]):
        k = min(int(np.searchsorted(rp.t, 0.5 * (a + b)) - 1), len(rp.omega) - 1)
        om = rp.omega[max(k, 0)]
        om = om - (om @ truth.n) * truth.n
        est.pieces.append((a, b, truth.n.copy(), om))
        if not truth.apply(om, b):
            return f"the integration failed at t = {a:.6g}"
    return "plan completed: field off" if stop else None


def _trial(plan, truth, msg, k, times, fails, x_est):
    x = np.asarray(truth.xs)
    miss = float(np.linalg.norm(x[-1] - plan.target))
    cl = float(plan.obstacles.clearance_at(x).min())
    kept = math.isinf(cl) or cl >= plan.obstacles.clearance * (1 - 1e-9)
    ok = miss <= plan.tol and kept
    text = (f"{msg}; {'landed' if miss <= plan.tol else 'missed'}: {miss:.4g} from the "
            f"target (tol {plan.tol:.4g}) at T = {truth.t:.6g}")
    if not math.isinf(cl):
        text += f"; clearance {cl:.4g} " + ("kept" if kept else
                                             f"NOT kept ({plan.obstacles.clearance:.4g})")
    return NavigationTrial(ok, text, float(truth.t), x[-1].copy(), miss, cl, k,
                           np.asarray(times), fails, np.asarray(truth.ts), x,
                           np.asarray(x_est).reshape(-1, 3))


def _no_branch(plan):
    z = np.asarray(plan.start, float)
    return NavigationTrial(False, "the swimmer has no stable forward branch at the plan's "
                           "driving", 0.0, z, float(np.linalg.norm(z - plan.target)),
                           math.nan, 0, np.zeros(0), 0, np.zeros(1), z[None], np.zeros((0, 3)))


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class NavigationFeedback(ClosedLoopStudy):
    """Closed-loop navigations on perturbed swimmers: the fields of
    :class:`symswim.feedback.ClosedLoopStudy` (shared with ``transition --feedback``'s
    :class:`~symswim.feedback.FeedbackResult`) and the plan's time.

    Attributes
    ----------
    success : bool
        Every trial ran (landed or not).
    message, success_rate, ci, T_mean, sample, noise, delay, perturb, langevin
        As in :class:`~symswim.feedback.ClosedLoopStudy`.
    solve_time_mean, solve_time_max : float
        Seconds per re-plan (the first plan, made before the run, apart).
    trials : tuple of NavigationTrial
    T_plan : float
        The nominal plan's ``T``.

    Examples
    --------
    Returned by :func:`navigation_feedback`; built here by keyword:

    >>> r = NavigationFeedback(success=True, message="1/1 landed", success_rate=1.0,
    ...                        ci=(0.21, 1.0), T_mean=3900.0, T_plan=3911.0,
    ...                        solve_time_mean=0.03, solve_time_max=0.1, trials=(),
    ...                        sample=80.0, noise=0.5, delay=0.0, perturb=(0.03, 3.0))
    >>> d = r.as_dict()
    >>> d["success_rate"], d["trials"], d["T_mean"], d["T_plan"], d["solve_time_mean"]
    (1.0, 0, 3900.0, 3911.0, 0.03)
    """

    T_plan: float

    def reference_dict(self) -> dict:
        """``T_plan``."""
        return {"T_plan": self.T_plan}


def navigation_feedback(plan: NavigationPlan, swimmer, *, sample: float, trials: int = 30,
                        rel: float = 0.03, deg: float = 3.0, noise: float = 0.0,
                        delay: float = 0.0, seed: int | None = 0, N: int = 12,
                        model_error: float = 0.05, langevin: float | None = None,
                        max_time: float | None = None, progress=None) -> NavigationFeedback:
    """Closed loops (:func:`navigation_closed_loop`) of ``trials`` perturbed copies of
    ``swimmer`` (:func:`symswim.transition.perturbed_swimmers`; ``rel = deg = 0``: the
    swimmer itself, noise only) around ``plan``.

    Parameters
    ----------
    plan : NavigationPlan
        A successful plan of ``swimmer``.
    swimmer : Swimmer
        The nominal swimmer.
    sample, noise, delay, model_error, langevin, max_time
        As in :class:`NavigationMPC` and :func:`navigation_closed_loop`.
    trials : int
    rel, deg : float
        The perturbation.
    seed : int or None
    N : int
        Intervals of the re-planned OCP.
    progress : callable, optional
        ``progress(done, total)`` after each trial.

    Returns
    -------
    NavigationFeedback

    Raises
    ------
    InputError
        Bad options, checked before anything runs
        (:func:`symswim.feedback.check_feedback_options`,
        :func:`symswim.feedback.check_closed_loop_horizon`).

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.navigation.planner import plan_navigation
    >>> A = load_swimmer("A")
    >>> plan = plan_navigation(A, start=[0, 0, 0], target=[2, 0, 0], tol=0.3, N=10,
    ...                        Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0), verify=False)
    >>> navigation_feedback(plan, A, sample=1e-6, trials=2)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --sample 1e-06 asks for 7e+09 re-plans per trial (at most 20000 ...
    """
    check_feedback_options(sample=sample, noise=noise, delay=delay, trials=trials, rel=rel,
                           deg=deg, langevin=langevin)
    limit = 3.0 * plan.T if max_time is None else float(max_time)
    check_closed_loop_horizon(sample, delay, limit)
    mpc = NavigationMPC(plan, sample=sample, N=N, noise=noise, model_error=model_error)
    if rel == 0 and deg == 0:
        sws = [swimmer] * int(trials)
    else:
        # M11 is not perturbed: perturbed_swimmers keeps the nominal one
        sws = perturbed_swimmers(swimmer, int(trials), rel=rel, angle_deg=deg, seed=seed)
    out = []
    for sw, s in zip(sws, np.random.SeedSequence(seed).spawn(len(sws))):
        out.append(navigation_closed_loop(mpc, sw, noise=noise, delay=delay, seed=s,
                                          langevin=langevin, max_time=limit))
        if progress is not None:
            progress(len(out), len(sws))
    return _summary(plan, out, sample=sample, noise=noise, delay=delay, rel=rel, deg=deg,
                    langevin=langevin)


def _summary(plan, out, *, sample, noise, delay, rel, deg, langevin):
    n = len(out)
    stats = study_statistics(out)
    thermal = "" if langevin is None else f", thermal noise xi = {langevin:g}"
    near = sum(t.miss <= plan.tol for t in out)
    clear = sum(t.min_clearance >= plan.obstacles.clearance * (1 - 1e-9)
                or math.isinf(t.min_clearance) for t in out)
    msg = (f"{sum(t.success for t in out)}/{n} landed with the clearance kept ({near} within "
           f"the tolerance, {clear} kept the clearance; perturbation {rel:g}, {deg:g} deg; "
           f"position noise {noise:g}, delay {delay:g}, sample {sample:g}{thermal}); mean time "
           f"{stats['T_mean']:.5g} vs planned {plan.T:.5g}; "
           f"{stats['solve_time_mean'] * 1e3:.1f} ms per re-plan "
           f"(max {stats['solve_time_max'] * 1e3:.0f} ms)")
    return NavigationFeedback(success=n > 0, message=msg, **stats, T_plan=float(plan.T),
                              trials=tuple(out), sample=float(sample), noise=float(noise),
                              delay=float(delay), perturb=(float(rel), float(deg)),
                              langevin=None if langevin is None else float(langevin))

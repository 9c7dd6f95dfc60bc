"""Minimum-time group navigation in 3-D with the transients (issue 28 item 2): the steady legs
of a schedule as equilibrium jumps and the turns and driving changes between them collocated
on the full moving-axis model of every swimmer, on the shared optimal-control builder.

Model (group units; derivation in ``docs/group.md``, "Navigation with transients")
-----------------------------------------------------------------------------------
The field is the :class:`~symswim.navigation.MovingAxisField` ``B = G b(psi)``, ``G = F
R3(chi)``, ``chi' = Ma``, with the twist-free axis frame ``F = [u w n]``. The control is
``(u1, u2, Ma, cos psi)``: the axis frame's angular velocity in its own components, ``F' = F
[u_F]x`` with ``u_F = (u1, u2, 0)`` (constant ``u_F`` on an interval is a great-circle arc of
the axis at the constant rate ``|u_F|``: exactly an arc of
:class:`~symswim.navigation.AxisPath`), the field's rate and its cone angle. Swimmer ``i``
(ratio ``r_i``, speed factor ``s_i``) has the state ``(q, y, chi)``: ``q`` the orientation
in the magnetic frame (``Q = R^T G``, the convention of :mod:`symswim.dynamics`), ``y = F^T x``
its position in the axis frame and the field angle. With ``Omega_G = Ma e3 + R3(-chi) u_F``
the magnetic frame's angular velocity in its own components,

    dQ/dt = [Q Omega_G - P B / r_i]x Q,   dy/dt = s_i R3(chi) Q^T C B - u_F x y,   chi' = Ma

(``B = Q b``: for ``u_F = 0`` this is :func:`symswim.group.steering.member_rhs`, and it
is the lab model of :mod:`symswim.navigation.model` written in the moving frames; the tests
compare it with :func:`symswim.navigation.simulate_moving_axis`). One more system, the
*field*, carries ``(p, chi)`` with ``Q(p) = F_rel^T`` (``F = F0 F_rel``) for the lab end
positions ``x_i(T) = F0 F_rel(T) y_i(T)``.

The OCP
-------
Legs ``k = 1..K`` at the schedule's drivings ``(Ma_k, cos psi_k)`` (held fixed: the analytic
allocation chose them). Builder phases: a short hold at driving 1 (the swimmers start on
their stable equilibria of driving 1), then one collocated *transient* per change of leg (the
axis turn and the driving change, every control free within its box, ``|u_F| <= W_max``,
free duration), then a short hold at driving ``K``. After the hold or transient before leg
``k`` every swimmer sits on its equilibrium ``q*_ik`` of leg ``k`` for the free duration
``D_k``: a state jump (``OCPBuilder.add_system(jumps=...)``) of ``chi`` by ``Ma_k D_k`` and of
``y`` by the exact advance on the equilibrium, ``w`` its magnetic-frame velocity,

    dy = (R3(chi_a + Ma_k D_k) - R3(chi_a)) (w2, -w1, 0) / Ma_k + w3 D_k e3

(the helix and the axial advance). A transient must end within ``closeness`` of the next
leg's equilibria (the distance of ``e3`` and ``B`` in the body, as in
:func:`symswim.group.steer_phases`). The start axis is free (two parameters, no twist about
it), the end points within ``radius`` of the aim points, and the objective the total time.

The initial guess is a verified schedule of :func:`symswim.group.navigate_group`: each turn
at its rate, then the new driving for a relaxation time, both integrated on this model.
"""

from __future__ import annotations

import dataclasses
import math
import time

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from ..dynamics import Dynamics
from ..errors import InputError, SolverError
from ..kinematics import quat_rate_matrix, quat_to_rot, rotation_columns
from ..navigation.field import default_frame, rotation_about
from ..nlp import ipopt_options
from ..ocp import OCPBuilder, Phase, collocation
from .members import Group, Member

__all__ = ["moving_axis_rhs", "frame_rhs", "frame_rotation", "Leg3D", "TransientPlan",
           "TransientOCP"]

#: Duration of the hold before the first leg and after the last one (group units).
HOLD = 1.0


def _r3(chi):
    c, s = ca.cos(chi), ca.sin(chi)
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def moving_axis_rhs(member: Member) -> ca.Function:
    """One swimmer's moving-axis model in the group's units (module docstring): CasADi
    ``(s[8], u[4]) -> ds`` with ``s = (q, y, chi)``, ``u = (u1, u2, Ma, cos psi)``.

    Examples
    --------
    With the axis held (``u1 = u2 = 0``) the orientation obeys :func:`symswim.group.steering.
    member_rhs`:

    >>> from symswim.group import load_group
    >>> from symswim.group.steering import member_rhs
    >>> m = load_group("A_pair").members[1]
    >>> s = np.array([0.1, -0.2, 0.3, 0.9, 0, 0, 0, 0.4])
    >>> a = np.asarray(moving_axis_rhs(m)(s, [0, 0, 0.02, 0.1])).ravel()
    >>> b = np.asarray(member_rhs(m)(np.append(s[:4], 0), 0.02, 0.1)).ravel()
    >>> bool(np.allclose(a[:4], b[:4]))
    True
    """
    sw, r = member.swimmer, member.ratio
    sigma1 = float(np.linalg.norm(sw.P, 2))
    k = min(1.0, sigma1) / r
    s, u = ca.SX.sym("s", 8), ca.SX.sym("u", 4)
    q, y, chi = s[:4], s[4:7], s[7]
    uF = ca.vertcat(u[0], u[1], 0)
    Ma, cp = u[2], u[3]
    Q = quat_to_rot(q)
    B = Q @ ca.vertcat(ca.sqrt(ca.fmax(1 - cp**2, 0)), 0, cp)
    om_G = ca.vertcat(0, 0, Ma) + _r3(-chi) @ uF
    rate = Q @ om_G - ca.DM(np.asarray(sw.P, float)) @ B / r
    dq = 0.5 * quat_rate_matrix(q).T @ rate - 0.5 * k * (ca.dot(q, q) - 1) * q
    v = ca.DM(np.asarray(sw.M12 @ _hat(sw.magnetisation), float)) @ B
    dy = member.speed_factor * _r3(chi) @ Q.T @ v - ca.cross(uF, y)
    return ca.Function("moving_axis_rhs", [s, u], [ca.vertcat(dq, dy, Ma)])


def _hat(v):
    v = np.asarray(v, float)
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def frame_rhs() -> ca.Function:
    """The field system: ``(s[5], u[4]) -> ds`` for ``s = (p, chi)``, ``Q(p) = F_rel^T``
    (``F_rel' = F_rel [u_F]x``) and ``chi' = Ma``.

    Examples
    --------
    >>> d = np.asarray(frame_rhs()([0, 0, 0, 1.0, 0], [0.2, 0, 0.03, 0])).ravel()
    >>> d.round(6).tolist()
    [-0.1, 0.0, 0.0, 0.0, 0.03]
    """
    s, u = ca.SX.sym("s", 5), ca.SX.sym("u", 4)
    p = s[:4]
    dp = 0.5 * quat_rate_matrix(p).T @ (-ca.vertcat(u[0], u[1], 0)) \
        - 0.5 * (ca.dot(p, p) - 1) * p
    return ca.Function("frame_rhs", [s, u], [ca.vertcat(dp, u[2])])


def frame_rotation(w) -> np.ndarray:
    """``exp([w]x)``: the rotation by ``|w|`` about ``w`` (identity for ``w = 0``).

    Examples
    --------
    >>> frame_rotation([0, 0, math.pi / 2]).round(12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    w = np.asarray(w, float)
    th = float(np.linalg.norm(w))
    return np.eye(3) if th == 0 else rotation_about(w / th, th)


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Leg3D:
    """One steady leg of the guess: driving, duration, axis, the rate of the turn after it,
    and every swimmer's stable equilibrium at its driving (``(n, 4)``, magnetic frame).

    Examples
    --------
    >>> leg = Leg3D(Ma=0.02, cos_psi=0.0, duration=100.0, axis=[0, 0, 1.0],
    ...             turn_rate=0.001, q_eq=np.array([[0, 0, 0, 1.0]]))
    >>> leg.duration
    100.0
    """

    Ma: float
    cos_psi: float
    duration: float
    axis: np.ndarray
    turn_rate: float
    q_eq: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class TransientPlan:
    """The OCP's answer, as intervals (phases and collocation intervals) of a schedule.

    Attributes
    ----------
    success : bool
        Ipopt converged.
    message, status : str
    T : float
    t : ndarray (M+1,)
    axis, axis_end : ndarray (M, 3)
    Ma, cos_psi, W : ndarray (M,)
        ``W`` the axis' rate on each interval.
    frame0 : ndarray (3, 3)
        The axis frame at ``t = 0``.
    x_ocp : ndarray (n, 3)
        The OCP's end points.
    D : ndarray (K,)
        The steady durations.
    iterations : int
    seconds : float
        Ipopt's wall time.

    Examples
    --------
    Returned by :meth:`TransientOCP.solve`; its summary has no arrays but ``t``:

    >>> p = TransientPlan(success=True, message="m", status="s", T=2.0, t=np.array([0, 2.0]),
    ...                   axis=np.zeros((1, 3)), axis_end=np.zeros((1, 3)), Ma=np.ones(1),
    ...                   cos_psi=np.zeros(1), W=np.zeros(1), frame0=np.eye(3),
    ...                   x_ocp=np.zeros((1, 3)), D=np.ones(1), iterations=3, seconds=0.1)
    >>> p.as_dict()["T"], p.as_dict()["iterations"]
    (2.0, 3)
    """

    success: bool
    message: str
    status: str
    T: float
    t: np.ndarray
    axis: np.ndarray
    axis_end: np.ndarray
    Ma: np.ndarray
    cos_psi: np.ndarray
    W: np.ndarray
    frame0: np.ndarray
    x_ocp: np.ndarray
    D: np.ndarray
    iterations: int
    seconds: float

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "status": self.status,
                "T": self.T, "t": self.t.tolist(), "D": self.D.tolist(),
                "x_ocp": self.x_ocp.tolist(), "iterations": self.iterations,
                "seconds": self.seconds}


def _advance(w, Ma, chi_a, D):
    """The exact advance ``dy`` on an equilibrium of magnetic-frame velocity ``w`` over ``D``
    from the field angle ``chi_a`` (casadi or numpy; module docstring)."""
    if isinstance(D, (float, int, np.floating)) and isinstance(chi_a, (float, np.floating)):
        R = rotation_about((0.0, 0.0, 1.0), chi_a + Ma * D) - rotation_about((0.0, 0, 1.0),
                                                                              chi_a)
        return R @ np.array([w[1], -w[0], 0.0]) / Ma + np.array([0, 0, w[2] * D])
    return (_r3(chi_a + Ma * D) - _r3(chi_a)) @ ca.DM([w[1], -w[0], 0.0]) / Ma + \
        ca.vertcat(0, 0, w[2] * D)


def _start_frame(F_ref, a):
    """``F0 = F_ref Q(a1, a2, 0, 1)``: the start axis frame, turned about an axis across
    ``n`` (no twist)."""
    return ca.DM(F_ref) @ quat_to_rot(ca.vertcat(a[0], a[1], 0, 1))


class TransientOCP:
    """The OCP of the module docstring for one group and one schedule, built once and solved
    for any aim points (``solve(aim, ...)``).

    Parameters
    ----------
    group : Group
    legs : sequence of Leg3D
        The schedule's phases in order (at least two: one leg has no transient).
    start : array_like (n, 3)
    radius : float
        End points within ``radius`` of the aim points.
    W_max : float
        Bound of the axis' rate on the transients.
    Ma_bounds, cos_psi_bounds : (float, float)
        The transients' control box.
    closeness : float
    relax : float
        Relaxation time of the guess after each driving change.
    element : float
        Longest collocation element (group units) at the duration's upper bound.
    n_turn, n_relax : int
        Control intervals of a transient for the turn and for the relaxation.

    Examples
    --------
    A schedule needs two legs at least:

    >>> from symswim.group import load_group
    >>> TransientOCP(load_group("A_pair"), [], start=np.zeros((2, 3)), radius=0.1, W_max=1e-3,
    ...              Ma_bounds=(0.01, 0.03), cos_psi_bounds=(-0.5, 0.5))
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: the transient OCP needs two legs or more, got 0
    """

    def __init__(self, group: Group, legs, *, start, radius: float, W_max: float,
                 Ma_bounds, cos_psi_bounds, closeness: float = 0.03, relax: float = 2000.0,
                 element: float = 40.0, n_turn: int = 4, n_relax: int = 8,
                 guess_rate: float = 0.0, max_elements: int = 4000,
                 duration_bounds=(1e-3, 2.5)):
        if len(legs) < 2:
            raise InputError(f"the transient OCP needs two legs or more, got {len(legs)}")
        self.group, self.legs = group, list(legs)
        self.n, self.K = len(group), len(legs)
        self.x0 = np.asarray(start, float)
        self.radius, self.W_max, self.closeness = float(radius), float(W_max), float(closeness)
        self.Ma_bounds, self.cp_bounds = tuple(Ma_bounds), tuple(cos_psi_bounds)
        self.n_turn, self.n_relax, self.relax = int(n_turn), int(n_relax), float(relax)
        self.F_ref = default_frame(legs[0].axis)
        self.guess_rate = float(guess_rate)
        self.turn_times = [self._turn_time(k) for k in range(self.K - 1)]
        self.h_guess = [self._interval_lengths(k) for k in range(self.K - 1)]
        self.scales = [max(h) for h in self.h_guess]
        hi = float(duration_bounds[1])
        self.substeps = [max(1, math.ceil(hi * sc / element)) for sc in self.scales]
        n_el = (self.n_turn + self.n_relax) * sum(self.substeps)
        if n_el > max_elements:
            raise SolverError(f"the transients need {n_el} collocation elements (more than "
                              f"{max_elements}): the schedule's turns take "
                              f"{max(self.turn_times):.4g} t_c")
        self.Ds = float(np.mean([leg.duration for leg in legs]))
        self.T_ref = float(sum(leg.duration for leg in legs))
        self.ys = max(1.0, float(np.max(np.abs(self.x0))) + 10.0)
        self.chis = max(1.0, max(leg.Ma for leg in legs) * self.T_ref)
        self.w, self.e3, self.B = self._equilibrium_data()
        tic = time.perf_counter()
        self._build(tuple(duration_bounds))
        self.build_time = time.perf_counter() - tic

    # -- set-up -----------------------------------------------------------------------------
    def _turn_time(self, k):
        a, b = self.legs[k].axis, self.legs[k + 1].axis
        th = math.acos(float(np.clip(a @ b, -1.0, 1.0)))
        rate = min(max(self.legs[k].turn_rate, self.guess_rate), self.W_max)
        return th / rate if th > 1e-9 else 0.0

    def _interval_lengths(self, k):
        """The guess' interval lengths of transient ``k``: the turn (at least a tenth of a
        relaxation interval when there is hardly any), then the relaxation (at most half
        the next leg)."""
        h_r = min(self.relax, 0.5 * self.legs[k + 1].duration) / self.n_relax
        h_t = max(self.turn_times[k] / self.n_turn, 0.1 * h_r)
        return np.array([h_t] * self.n_turn + [h_r] * self.n_relax)

    def _equilibrium_data(self):
        """Per leg and swimmer: the magnetic-frame velocity ``w`` (group units) and the
        body components of ``e3`` and ``B`` at the equilibrium."""
        w = np.zeros((self.K, self.n, 3))
        e3, B = np.zeros_like(w), np.zeros_like(w)
        for i, m in enumerate(self.group.members):
            dyn = Dynamics(m.swimmer)
            for k, leg in enumerate(self.legs):
                q = np.asarray(leg.q_eq[i], float)
                w[k, i] = m.speed_factor * dyn.lab_velocity_numpy(q[:, None], leg.cos_psi,
                                                                  0.0)[:, 0]
                Q = quat_to_rot(q)
                sp = math.sqrt(max(1 - leg.cos_psi ** 2, 0.0))
                e3[k, i], B[k, i] = Q[:, 2], sp * Q[:, 0] + leg.cos_psi * Q[:, 2]
        return w, e3, B

    def _phases(self, duration_bounds):
        first = self.legs[0]
        last = self.legs[-1]
        ph = [Phase(N=1, duration=HOLD, hold=(0.0, 0.0, first.Ma, first.cos_psi), name="hold")]
        for k, sc in enumerate(self.scales):
            ph.append(Phase(N=self.n_turn + self.n_relax, substeps=self.substeps[k],
                            scale=sc, bounds=duration_bounds, free_intervals=True,
                            name=f"transient{k + 1}"))
        ph.append(Phase(N=1, duration=HOLD, hold=(0.0, 0.0, last.Ma, last.cos_psi),
                        name="end"))
        return ph

    def _build(self, duration_bounds):
        W, (lo, hi), (clo, chi) = self.W_max, self.Ma_bounds, self.cp_bounds
        b = OCPBuilder(self._phases(duration_bounds), nu=4,
                       u_bounds=([-1.0, -1.0, lo / hi, clo], [1.0, 1.0, 1.0, chi]),
                       u_scale=[W, W, hi, 1.0], colloc=collocation(3, "radau"),
                       parameters={"aim": 3 * self.n})
        D = b.add_variable("D", self.K, lb=0.0)
        a = b.add_variable("a", 2, lb=-1.0, ub=1.0)
        u = ca.MX.sym("u", 4)
        b.add_control_constraint(ca.Function("rate", [u], [(u[0]**2 + u[1]**2) / W**2]),
                                 -np.inf, 1.0, phases=range(1, self.K))
        Dp = self.Ds * D
        field = b.add_system(frame_rhs(), nx=5, scale=[1, 1, 1, 1, self.chis],
                             jumps={k: ca.vertcat(0, 0, 0, 0, self.legs[k].Ma * Dp[k])
                                    for k in range(self.K)})
        F_T = _start_frame(self.F_ref, a) @ quat_to_rot(field.final[:4]).T
        aim = ca.reshape(b.param("aim"), 3, self.n)
        self.term = []
        for i in range(self.n):
            st = self._add_swimmer(b, i, field, Dp, a)
            x_T = F_T @ st.final[4:7]
            self.term.append(x_T)
            b.add_constraint(ca.sumsqr(x_T - aim[:, i]) / self.radius**2, -np.inf, 1.0)
        b.minimise((b.duration() + ca.sum1(Dp)) / self.T_ref)
        self.builder, self.ocp = b, b.build(name="group_transients")
        self.x_T = ca.Function("x_T", [self.ocp.nlp["x"]], [ca.horzcat(*self.term)])

    def _add_swimmer(self, b, i, field, Dp, a):
        """Swimmer ``i``'s system: jumps on the legs, the start position in the start frame
        and the closeness to each leg's equilibrium after its transient."""
        jumps = {}
        for k, leg in enumerate(self.legs):
            chi_a = field.at_phase_end(k)[4]
            jumps[k] = ca.vertcat(0, 0, 0, 0, _advance(self.w[k, i], leg.Ma, chi_a, Dp[k]),
                                  leg.Ma * Dp[k])
        st = b.add_system(moving_axis_rhs(self.group.members[i]), nx=8,
                          scale=[1, 1, 1, 1] + [self.ys] * 3 + [self.chis], jumps=jumps)
        F0 = _start_frame(self.F_ref, a)
        b.add_constraint(st.X[4:7, 0] - F0.T @ ca.DM(self.x0[i]), 0.0, 0.0)
        for k in range(1, self.K):
            c0, c2 = rotation_columns(st.at_phase_end(k)[:4], (0, 2))
            cp = self.legs[k].cos_psi
            Bq = math.sqrt(max(1 - cp**2, 0.0)) * c0 + cp * c2
            dist = ca.sumsqr(c2 - ca.DM(self.e3[k, i])) + ca.sumsqr(Bq - ca.DM(self.B[k, i]))
            b.add_constraint(dist / self.closeness**2, -np.inf, 1.0)
        return st

    # -- guess, solve, decode --------------------------------------------------------------
    def _controls(self, k, F):
        """The guess' controls of transient ``k`` (physical, ``(N, 4)``): the turn from leg
        ``k``'s axis to leg ``k + 1``'s at leg ``k``'s driving (in the frame ``F`` at its
        start), then leg ``k + 1``'s driving with the axis held."""
        a, b = self.legs[k], self.legs[k + 1]
        h = self.h_guess[k]
        cr = np.cross(a.axis, b.axis)
        th = math.atan2(float(np.linalg.norm(cr)), float(a.axis @ b.axis))
        uF = np.zeros(3) if th < 1e-9 else F.T @ (cr / np.linalg.norm(cr)) * th / \
            (self.n_turn * h[0])
        turn = [[uF[0], uF[1], a.Ma, a.cos_psi]] * self.n_turn
        return np.array(turn + [[0.0, 0.0, b.Ma, b.cos_psi]] * self.n_relax), h

    def guess(self) -> np.ndarray:
        """The primal guess from the legs (module docstring), integrated on the model."""
        tau = collocation(3, "radau").tau
        F = self.F_ref.copy()
        fs = [frame_rhs()] + [moving_axis_rhs(m) for m in self.group.members]
        s = [np.array([0, 0, 0, 1.0, 0.0])] + [np.concatenate(
            [self.legs[0].q_eq[i], self.F_ref.T @ self.x0[i], [0.0]]) for i in range(self.n)]
        cols = [[] for _ in fs]
        u_all, durs = [], []
        for p in range(self.K + 1):
            if p == 0 or p == self.K:
                leg = self.legs[min(p, self.K - 1)]
                U, h, sub = np.array([[0, 0, leg.Ma, leg.cos_psi]]), np.array([HOLD]), 1
            else:
                U, h = self._controls(p - 1, F)
                sub = self.substeps[p - 1]
                u_all.append(U / np.array([self.W_max, self.W_max, self.Ma_bounds[1], 1.0]))
                durs.extend(h / self.scales[p - 1])
                F = F @ frame_rotation(np.append(U[0, :2], 0.0) * h[0] * self.n_turn)
            starts = np.repeat(np.concatenate([[0.0], np.cumsum(h)[:-1]]), sub)
            lengths = np.repeat(h / sub, sub)
            starts = starts + np.tile(np.arange(sub), h.size) * lengths
            t_col = (starts[:, None] + lengths[:, None] * tau[None, :]).ravel()
            for j, f in enumerate(fs):
                X, s[j] = _integrate(f, s[j], U, h, np.append(t_col, h.sum()))
                cols[j].append(X)
            if p < self.K:
                s = self._jump_guess(s, p)
        sc = [np.array([1, 1, 1, 1, self.chis])] + \
            [np.array([1, 1, 1, 1] + [self.ys] * 3 + [self.chis])] * self.n
        states = [np.hstack(c) / v[:, None] for c, v in zip(cols, sc)]
        D = np.array([leg.duration for leg in self.legs]) - self._relax_times()
        return self.ocp.guess(durations=durs, u=u_all, states=states,
                              extra={"D": np.maximum(D, 0.0) / self.Ds, "a": np.zeros(2)})

    def _relax_times(self):
        """What the guess' holds and transients take off each leg's steady duration (the
        schedule's turn kept)."""
        out = np.array([0.0] + [h.sum() - tt for h, tt in zip(self.h_guess, self.turn_times)])
        out[0] += HOLD
        out[-1] += HOLD
        return out

    def _jump_guess(self, s, k):
        leg = self.legs[k]
        D = max(leg.duration - self._relax_times()[k], 0.0)
        out = [s[0] + np.array([0, 0, 0, 0, leg.Ma * D])]
        chi_a = float(s[0][4])
        for i in range(self.n):
            d = np.zeros(8)
            d[4:7] = _advance(self.w[k, i], leg.Ma, chi_a, float(D))
            d[7] = leg.Ma * D
            out.append(s[i + 1] + d)
        return out

    def solve(self, aim, w0, *, max_iter: int = 400, verbose: bool = False, warm=None,
              wall_time: float | None = None) -> tuple:
        """Solve for the aim points ``aim`` (n, 3) from ``w0``; returns ``(TransientPlan,
        NLPSolve)``. ``wall_time``: Ipopt's limit in seconds (set by the first solve)."""
        lbw, ubw = self.ocp.bounds()
        for j, s0 in enumerate([np.array([0, 0, 0, 1.0, 0.0])] + [
                np.concatenate([self.legs[0].q_eq[i], [0.0]]) for i in range(self.n)]):
            sl = self.ocp.state_slice(j, 0)
            idx = np.r_[sl.start:sl.start + 4, sl.stop - 1]
            lbw[idx] = ubw[idx] = s0 / (np.array([1, 1, 1, 1, self.chis]))
        opts = ipopt_options("steer", max_iter=max_iter, verbose=verbose)
        opts["ipopt.fixed_variable_treatment"] = "relax_bounds"
        if wall_time is not None:
            opts["ipopt.max_wall_time"] = max(float(wall_time), 1.0)
        self.ocp.solver("transients", **opts)
        sol = self.ocp.solve(w0, lbw=lbw, ubw=ubw, p=np.asarray(aim, float).reshape(-1),
                             kind="transients", warm=warm)
        return self.decode(sol), sol

    def decode(self, sol) -> TransientPlan:
        """The intervals of the solution (a hold merged into the steady leg after it)."""
        L = self.ocp.layout
        D = np.maximum(L.get(sol.w, "D"), 0.0) * self.Ds
        a = L.get(sol.w, "a")
        F = np.asarray(_start_frame(self.F_ref, ca.DM(a)), float)
        F0 = F.copy()
        durs = L.get(sol.w, "durations").reshape(-1, self.n_turn + self.n_relax) * \
            np.array(self.scales)[:, None]
        rows = []   # (duration, axis, axis_end, Ma, cos_psi, W)
        for k, leg in enumerate(self.legs):
            n = F[:, 2].copy()
            extra = HOLD * ((k == 0) + (k == self.K - 1))
            rows.append((D[k] + extra, n, n, leg.Ma, leg.cos_psi, 0.0))
            if k < self.K - 1:
                U = np.asarray(L.get(sol.w, f"u{k + 1}"), float).reshape(
                    -1, 4, order="F") * np.array([self.W_max, self.W_max,
                                                  self.Ma_bounds[1], 1.0])
                for uk, h in zip(U, durs[k]):
                    n0 = F[:, 2].copy()
                    F = F @ frame_rotation(np.array([uk[0], uk[1], 0.0]) * h)
                    rows.append((h, n0, F[:, 2].copy(), uk[2], uk[3], math.hypot(*uk[:2])))
        d = np.array([r[0] for r in rows])
        x_ocp = np.asarray(self.x_T(sol.w), float).T
        return TransientPlan(success=sol.success, message=sol.message, status=sol.status,
                             T=float(d.sum()), t=np.concatenate([[0.0], np.cumsum(d)]),
                             axis=np.array([r[1] for r in rows]),
                             axis_end=np.array([r[2] for r in rows]),
                             Ma=np.array([r[3] for r in rows]),
                             cos_psi=np.array([r[4] for r in rows]),
                             W=np.array([r[5] for r in rows]), frame0=F0, x_ocp=x_ocp, D=D,
                             iterations=sol.iterations, seconds=sol.seconds)


def _integrate(f, s0, U, h, times):
    """Integrate ``f(s, u)`` from ``s0`` under the piecewise-constant controls ``U`` (rows,
    row ``j`` for ``h[j]``); the states at ``times`` (columns) and the end state."""
    out = np.zeros((s0.size, times.size))
    s, edges = np.asarray(s0, float), np.concatenate([[0.0], np.cumsum(h)])
    eps = 1e-9 * edges[-1]
    for j, u in enumerate(U):
        a, b = edges[j], edges[j + 1]
        sel = (times >= a - eps) & ((times < b - eps) | (j == U.shape[0] - 1))
        t_in = np.clip(times[sel], a, b)
        te = np.union1d(t_in, [b])
        sol = solve_ivp(lambda t, x, u=u: np.asarray(f(x, u)).ravel(), (a, b), s,
                        method="DOP853", t_eval=te, rtol=1e-9, atol=1e-11)
        if not sol.success:
            raise SolverError(f"the guess' integration failed: {sol.message}")
        out[:, sel] = sol.y[:, np.searchsorted(te, t_in)]
        s = sol.y[:, -1]
    return out, s

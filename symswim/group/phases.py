"""Long-horizon steering of a group: the phase formulation (issue 20, item 4 for long targets).

For targets tens of body lengths away the horizon is ``T ~ 3e4 t_c`` against orientation
rates up to ``~0.1``: collocating every instant needs ~1300 elements per swimmer and the
linear algebra does not finish (``docs/group.md``). But most of that time every swimmer sits
on a stable relative equilibrium of a constant driving, where its co-rotating state does not
change and it advances at its equilibrium speed. The phase formulation therefore writes each
leg ``k`` of a piecewise-constant control ``(Ma_k, cos psi_k)`` as

* a **transient** of free duration ``tau_k <= transient``, collocated (Radau, as
  :func:`symswim.group.steer`) for every swimmer from where the previous leg left it;
* for a *steady* leg, then a **steady phase** of free duration ``D_k >= 0`` in which swimmer
  ``i`` sits on a stable equilibrium ``(theta_ik, phi_ik)`` of the chart at
  ``(r_i Ma_k, cos psi_k)`` (equality constraints, shifted Routh–Hurwitz margin ``margin``
  as in :func:`symswim.group.selective_driving`) and advances ``(lambda_i/r_i) v_ax D_k``:
  one variable per leg, whatever its length. The transient must end within ``closeness`` of
  that equilibrium (distance of the body-frame ``e3`` and ``B``, sign-free in the
  quaternion); the next leg's transient starts from the transient's end.

The OCP is built with the shared builder (:class:`symswim.ocp.OCPBuilder`): one phase per
leg (its transient, chained elements), the steady durations and chart angles as extra
variables, and the steady advance as a jump of ``z`` at the phase boundary
(:func:`_phase_ocp`).

The neglected remainder of each relaxation moves a swimmer by about
``|dv/dq| closeness / margin`` (``~ 2e-2 l`` for the A pair at the defaults), which the
``inner_tol`` margin absorbs; the answer is verified by simulating every swimmer under
exactly the returned control (:func:`symswim.group.simulate_group`, rtol 1e-10), with no
use of the equilibria.

Initial guess: :func:`pulsed_baseline`, the selective time-allocation baseline preceded by a
short *branch pulse* (:func:`branch_pulse`): where a bistable swimmer would land on the
wrong-signed branch of the first selective driving, a batched simulation over a grid of
short constant drivings finds the shortest one after which every swimmer lands on the branch
of the right sign.

Refinements (:func:`steer_phases`): if the verification fails (seen: the OCP drove a
bistable swimmer's steady equilibrium so close to its fold that a transient ending within
``closeness`` lay outside its basin, and the swimmer left it 3000 t_c later), the problem is
solved again from the pulsed baseline, up to ``refinements`` times, attempt ``k`` with
``closeness / 1.5**k`` and the steady legs' drivings held within ``holds[k]`` of the
baseline's (relative in ``Ma``, absolute in ``cos psi``; ``None`` free, ``0`` fixed: then
only the transients and the durations are optimised, on equilibria the baseline's simulation
has visited); a held attempt also fixes the branch pulse (:func:`_hold_bounds`: a free pulse
let the collocated transient ride the edge of a basin), see :func:`_attempts`. The
shortest verified attempt is returned (else the last). ``fold_fraction``: every steady
equilibrium keeps the fold determinant ``det d(Ma, cos psi)/d(theta, phi)`` (zero where its
branch folds away) at least this fraction of its value in the initial guess, with the
same sign: the OCP cannot push a bistable swimmer's branch to the edge of its basin. It did
not suffice alone (``docs/group.md``), hence the held attempts.
"""


from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from .. import nlp
from ..equilibria import solve
from ..errors import InputError, SolverError
from ..kinematics import quat_to_rot, rotation_columns
from ..ocp import OCPBuilder, Phase
from ..stability import shifted_routh
from .members import Group
from .pulse import PHASE_MARGIN, pulsed_baseline
from .simulation import simulate_group
from .steering import (
    SteerResult,
    member_rhs,
    radau_coefficients,
    rate_bound,
    steer_baselines,
    steer_problem,
    verify_control,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .steering import Bounds

__all__ = ["Leg", "steer_phases"]


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Leg:
    """One leg of the phase formulation's initial guess: driving, duration, and whether it
    ends in a steady phase on the swimmers' equilibria.

    Examples
    --------
    >>> from symswim.group_phase import Leg
    >>> leg = Leg(Ma=0.025, cos_psi=-0.07, duration=1000.0, steady=True)
    >>> leg.steady, leg.duration
    (True, 1000.0)
    """

    Ma: float
    cos_psi: float
    duration: float
    steady: bool


def _legs_from(control, pulse_duration: float) -> list:
    t, Ma, cp = control.t, control.Ma, control.cos_psi
    d = np.diff(t)
    legs = []
    for k in range(d.size):
        is_pulse = k == 0 and pulse_duration > 0
        legs.append(Leg(Ma=float(Ma[k]), cos_psi=float(cp[k]), duration=float(d[k]),
                        steady=not is_pulse))
    return legs


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class _Mesh:
    """The legs of the phase OCP and their mesh: per leg ``n_e`` Radau elements over a
    transient of duration ``taus[k] * tau`` (``0 <= tau <= 1``), a steady duration ``Ds * D``
    on steady legs, the axial position scaled by ``zs``."""

    legs: tuple
    n_e: tuple
    degree: int
    n: int
    taus: tuple
    Ds: float
    zs: float

    @property
    def K(self):
        return len(self.legs)

    @property
    def steady(self):
        return [k for k, leg in enumerate(self.legs) if leg.steady]

    def chart_column(self, k, i):
        """Column of swimmer ``i``'s ``(theta, phi)`` on steady leg ``k`` in the block
        ``"chart"``."""
        return self.steady.index(k) * self.n + i


def _steady_constraints(group, i, th, ph, Ma, cp, q_end, margin, closeness):
    """Chart, stability-margin and closeness constraints of swimmer ``i`` on one steady leg:
    ``(g, lbg, ubg, v_ref)``."""
    m, ch = group.members[i], group.chart(i)
    Ma_i, cp_i, e3s, Bs = ch.chart(th, ph)
    _, a2, a1, a0 = ch.stability(th, ph)
    sc = ch.invariants.sigma1
    b2, b0, h = shifted_routh(a2, a1, a0, margin * m.ratio)
    c0, c2 = rotation_columns(q_end, (0, 2))
    Bq = ca.sqrt(1 - cp**2) * c0 + cp * c2
    dist = ca.sumsqr(c2 - e3s) + ca.sumsqr(Bq - Bs)
    g = [Ma_i - m.ratio * Ma, cp_i - cp, b2 / sc, b0 / sc**3, h / sc**3, dist / closeness**2]
    lbg = [0.0, 0.0, 0.0, 0.0, 0.0, -np.inf]
    ubg = [0.0, 0.0, np.inf, np.inf, np.inf, 1.0]
    return g, lbg, ubg, ch.velocity(th, ph)[0] * m.speed_factor


def _phase_ocp(group, mesh: _Mesh, prob, *, margin, closeness, inner_tol):
    """The phase OCP on the shared builder (:class:`symswim.ocp.OCPBuilder`): one phase per
    leg (its transient: one interval of ``n_e`` chained elements, free duration ``taus[k]
    tau``), the steady durations ``D`` and chart angles as extra variables, one system ``(q,
    z / zs)`` per swimmer whose ``z`` jumps by ``v_ik Ds D_k`` after each steady leg but the
    last (whose advance enters the end position). Returns ``(ocp, term, fold_rows)``: the rows
    of the end positions ``z_i(T) - X_i`` and of the fold determinants (bounds per solve)."""
    lo, hi = prob.Ma_bounds
    clo, chi = prob.cos_psi_bounds
    phases = [Phase(N=1, substeps=mesh.n_e[k], scale=mesh.taus[k], bounds=(0.0, 1.0),
                    chain=True, name=f"leg{k}") for k in range(mesh.K)]
    b = OCPBuilder(phases, nu=2, u_bounds=([lo / hi, clo], [1.0, chi]), u_scale=[hi, 1.0],
                   colloc=radau_coefficients(mesh.degree))
    D = b.add_variable("D", mesh.K, lb=0.0, ub=[np.inf if leg.steady else 0.0
                                                 for leg in mesh.legs])
    n_chart = len(mesh.steady) * mesh.n
    chart = b.add_variable("chart", 2, n_chart, lb=np.tile([-np.inf, 0.0], n_chart),
                           ub=np.tile([np.inf, math.pi], n_chart)) if n_chart else None
    adv = {}   # (k, i) -> advance of swimmer i on steady leg k, and the steady constraints
    steady_g = []
    for k in mesh.steady:
        U = b.controls(k)
        for i in range(mesh.n):
            c = mesh.chart_column(k, i)
            steady_g.append((k, i, chart[0, c], chart[1, c], U[0, 0], U[1, 0]))
            v = group.chart(i).velocity(chart[0, c], chart[1, c])[0]
            adv[k, i] = v * group.members[i].speed_factor * mesh.Ds * D[k]
    term, folds = [], []
    for i, m in enumerate(group.members):
        jumps = {k: ca.vertcat(0, 0, 0, 0, adv[k, i]) for k in mesh.steady if k < mesh.K - 1}
        st = b.add_system(member_rhs(m), nx=5, scale=[1.0, 1.0, 1.0, 1.0, mesh.zs],
                          jumps=jumps)
        for k, _, th, ph, Ma, cp in (x for x in steady_g if x[1] == i):
            gs, lb, ub, _ = _steady_constraints(group, i, th, ph, Ma, cp,
                                                st.at_phase_end(k)[:4], margin, closeness)
            b.add_constraint(ca.vertcat(*gs), lb, ub)
            folds.append(group.chart(i).fold(th, ph))
        zf = st.final[4] + adv.get((mesh.K - 1, i), 0)
        term.append(b.add_constraint(zf - prob.X[i], -inner_tol * prob.tol,
                                     inner_tol * prob.tol).start)
    fold_rows = [b.add_constraint(f, -np.inf, np.inf).start for f in folds]
    b.minimise((b.duration() + mesh.Ds * ca.sum1(D)) / (mesh.Ds * mesh.K))
    return b.build(name="steer_phases"), term, fold_rows


def _leg_index(ocp, k):
    """Where leg ``k``'s ``Ma / Ma_hi``, ``cos psi`` and transient duration ``tau`` sit in
    ``w``."""
    u = ocp.layout[f"u{k}"].start
    return u, u + 1, ocp.layout["durations"].start + k


def _nearest_stable(group, i, Ma, cp, q):
    """``(theta, phi, v_ref, dist)`` of swimmer ``i``'s stable equilibrium nearest to ``q``
    (``dist``: the closeness measure of the NLP, ``|e3 - e3*|^2 + |B - B*|^2``, square
    root); ``None`` if it has none."""
    m = group.members[i]
    Q = quat_to_rot(q)
    sp = math.sqrt(max(1 - cp**2, 0.0))
    e3, B = Q[:, 2], sp * Q[:, 0] + cp * Q[:, 2]
    st = solve(group.chart(i), Ma=m.ratio * Ma, cos_psi=cp).stable
    if not st:
        return None
    e = min(st, key=lambda e: np.sum((e.e3 - e3) ** 2) + np.sum((e.B - B) ** 2))
    dist = math.sqrt(np.sum((e.e3 - e3) ** 2) + np.sum((e.B - B) ** 2))
    return e.theta, e.phi, e.v_ax * m.speed_factor, dist


def _split_legs(legs, n_min: int) -> list:
    """Halve the longest leg (same driving; the first half a plain transient) until there
    are ``n_min`` legs: one constant driving has three unknowns (Ma, cos psi, duration),
    too few for the end positions of three swimmers (seen: Ipopt's restoration failed at
    its first iteration on a one-leg guess)."""
    legs = list(legs)
    while len(legs) < n_min:
        k = max(range(len(legs)), key=lambda j: legs[j].duration)
        half = 0.5 * legs[k].duration
        legs[k:k + 1] = [dataclasses.replace(legs[k], duration=half, steady=False),
                         dataclasses.replace(legs[k], duration=half)]
    return legs


def _classify_legs(group, prob, legs, *, transient, closeness):
    """Mark a leg steady only where, simulated in sequence (its first ``transient``), every
    swimmer ends within ``closeness / 2`` of a stable equilibrium; the others are
    collocated in full (a pulse, or a swimmer still tumbling or relaxing)."""
    q, z, out = prob.q0.copy(), prob.z0.copy(), []
    for leg in legs:
        tau = min(leg.duration, transient) if leg.steady else leg.duration
        sim = simulate_group(group, [0.0, tau], [leg.Ma], [leg.cos_psi], q, z0=z,
                             t_eval=[tau], rtol=1e-8, atol=1e-10)
        q = sim.q[:, -1].copy()
        near = [_nearest_stable(group, i, leg.Ma, leg.cos_psi, q[i]) for i in range(len(group))]
        steady = leg.steady and all(e is not None and e[3] <= 0.5 * closeness for e in near)
        if leg.steady and not steady and leg.duration > 3 * transient:
            raise SolverError(f"a long leg (Ma = {leg.Ma:.4g}, cos psi = {leg.cos_psi:.3g}) "
                              "does not settle within the transient; raise `transient`")
        if steady:  # the rest of the leg on the equilibria
            z = sim.z[:, -1] + np.array([e[2] for e in near]) * (leg.duration - tau)
        else:
            tail = leg.duration - tau
            if tail > 0:
                sim = simulate_group(group, [0.0, tail], [leg.Ma], [leg.cos_psi], q,
                                     z0=sim.z[:, -1], t_eval=[tail], rtol=1e-8, atol=1e-10)
            q, z = sim.q[:, -1].copy(), sim.z[:, -1].copy()
        out.append(dataclasses.replace(leg, steady=steady))
    return out


def _column_times(mesh, k, tau, end_column):
    """Times (from the leg's start) of leg ``k``'s state columns: each element's start and
    Radau points, then its end if it has a column of its own."""
    tau_c = radau_coefficients(mesh.degree).tau
    ne = mesh.n_e[k]
    t_el = np.linspace(0.0, tau, ne + 1)
    t = (t_el[:-1, None] + (tau / ne) * tau_c[None, :]).ravel()
    return np.append(t, tau) if end_column else t


def _phase_guess(ocp, group, mesh, prob):
    """Initial guess from the legs: each transient simulated from where the previous one
    ended, each steady phase on the nearest stable equilibrium."""
    q, z = prob.q0.copy(), prob.z0.copy()
    taus, u, chain, Dv = [], [], {}, np.zeros(mesh.K)
    cols = [[] for _ in range(mesh.n)]
    chart = np.zeros((2, len(mesh.steady) * mesh.n))
    for k, leg in enumerate(mesh.legs):
        tau = min(leg.duration, mesh.taus[k]) if leg.steady else leg.duration
        D = leg.duration - tau if leg.steady else 0.0
        taus.append(tau / mesh.taus[k])
        u.append([[leg.Ma / prob.Ma_bounds[1], leg.cos_psi]])
        Dv[k] = D / mesh.Ds
        t_c = _column_times(mesh, k, tau, k == mesh.K - 1 or (leg.steady and k < mesh.K - 1))
        sim = simulate_group(group, [0.0, tau], [leg.Ma], [leg.cos_psi], q, z0=z,
                             t_eval=np.unique(t_c), rtol=1e-8, atol=1e-10)
        pick = np.minimum(np.searchsorted(sim.t, t_c - 1e-9 * max(tau, 1.0)), sim.t.size - 1)
        for i in range(mesh.n):
            cols[i].append(np.vstack([sim.q[i].T, sim.z[i][None, :] / mesh.zs])[:, pick])
        chain[f"c{k}"] = np.tile([[leg.Ma], [leg.cos_psi], [tau / mesh.n_e[k]]],
                                 (1, mesh.n_e[k]))
        q, z = sim.q[:, -1].copy(), sim.z[:, -1].copy()
        if leg.steady:
            for i in range(mesh.n):
                th, ph, v, _ = _nearest_stable(group, i, leg.Ma, leg.cos_psi, q[i])
                chart[:, mesh.chart_column(k, i)] = [th, ph]
                z[i] += v * D
    extra = dict(chain, D=Dv, **({"chart": chart} if chart.size else {}))
    return ocp.guess(durations=taus, u=u, states=[np.hstack(c) for c in cols], extra=extra)


def _phase_decode(w, ocp, mesh, prob):
    """``(t, Ma, cos_psi)`` of the solution (zero-length legs dropped)."""
    idx = np.array([_leg_index(ocp, k) for k in range(mesh.K)])
    Ma = np.clip(w[idx[:, 0]] * prob.Ma_bounds[1], *prob.Ma_bounds)
    cp = np.clip(w[idx[:, 1]], *prob.cos_psi_bounds)
    h = w[idx[:, 2]] * np.array(mesh.taus) + np.maximum(ocp.layout.get(w, "D"), 0) * mesh.Ds
    keep = h > 1e-9 * max(float(h.sum()), 1.0)
    if not np.any(keep):
        raise SolverError("the phase OCP returned a zero-length control")
    return np.concatenate([[0.0], np.cumsum(h[keep])]), Ma[keep], cp[keep]


def _phase_mesh(group, prob, legs, *, transient, element_rate, degree):
    L_e = element_rate / rate_bound(group, prob.Ma_bounds[1])
    n_e, taus = [], []
    for leg in legs:
        span = min(transient, leg.duration) if leg.steady else leg.duration
        cap = transient if leg.steady else 2.0 * leg.duration
        n_e.append(max(4, int(math.ceil(cap / L_e))))
        taus.append(max(cap, span))
    T0 = sum(leg.duration for leg in legs)
    zs = max(float(np.max(np.abs(prob.X - prob.z0))), prob.tol)
    return _Mesh(legs=tuple(legs), n_e=tuple(n_e), degree=int(degree), n=len(group),
                 taus=tuple(taus), Ds=T0 / len(legs), zs=zs)


def _leg_defects(group, w, ocp, mesh, prob):
    """Accuracy of the collocated transients: for every leg and swimmer, simulate from the
    collocated start state over the collocated transient and compare with the collocated
    end state (orientation distance as in the closeness measure, sign-free). Returns
    ``(K, n)``."""
    out = np.zeros((mesh.K, mesh.n))
    X = [ocp.layout.get(w, f"x{i}") for i in range(mesh.n)]
    starts, ends = _phase_columns(mesh)
    for k in range(mesh.K):
        i_M, i_c, i_t = _leg_index(ocp, k)
        tau = float(w[i_t] * mesh.taus[k])
        if tau <= 0:
            continue
        Ma = float(np.clip(w[i_M] * prob.Ma_bounds[1], *prob.Ma_bounds))
        cp = float(np.clip(w[i_c], *prob.cos_psi_bounds))
        q_a = np.array([x[:4, starts[k]] / np.linalg.norm(x[:4, starts[k]]) for x in X])
        sim = simulate_group(group, [0.0, tau], [Ma], [cp], q_a, t_eval=[tau],
                             rtol=1e-10, atol=1e-12)
        for i, x in enumerate(X):
            e = x[:4, ends[k]] / np.linalg.norm(x[:4, ends[k]])
            A, B = quat_to_rot(sim.q[i, -1]), quat_to_rot(e)
            out[k, i] = math.sqrt(np.sum((A[:, 2] - B[:, 2]) ** 2)
                                  + np.sum((A[:, 0] - B[:, 0]) ** 2))
    return out


def _phase_columns(mesh):
    """The state column of each leg's start and end, as the builder lays them out (a column
    of its own after each steady leg but the last, where the position jumps)."""
    d1 = mesh.degree + 1
    starts, ends, c = [], [], 0
    for k in range(mesh.K):
        starts.append(c)
        c += mesh.n_e[k] * d1
        ends.append(c)
        c += 1 if mesh.legs[k].steady and k < mesh.K - 1 else 0
    return starts, ends


def _defect_note(defects) -> str:
    """`` (largest transient defect D, leg k, swimmer i)`` for a message, ``''`` without."""
    if defects is None or defects.size == 0:
        return ""
    k, i = np.unravel_index(int(np.argmax(defects)), defects.shape)
    return f" (largest transient defect {defects[k, i]:.3g}, leg {k + 1}, swimmer {i + 1})"


def _hold_bounds(lbw, ubw, w0, index, legs, hold):
    """Keep each steady leg's driving within ``hold`` of the initial guess (relative in
    ``Ma``, absolute in ``cos psi``; ``0`` fixes it) and fix every transient leg's (a
    branch pulse: driving and duration); ``None`` leaves all free. ``index``: per leg, where
    its ``Ma / Ma_hi``, ``cos psi`` and transient duration sit in ``w`` (:func:`_leg_index`).
    Seen on the A pair at +-20: with the pulse free, Ipopt moved it to where the collocated
    transient of copy 2 rides the edge of its backward branch's basin (the simulated copy 2
    leaves it: a transient defect of 2.3, :func:`_leg_defects`), verified in none of three
    attempts."""
    if hold is None:
        return
    for (i_M, i_c, i_t), leg in zip(index, legs):
        if leg.steady:
            widths = ((i_M, hold * abs(w0[i_M])), (i_c, hold))
        else:  # a pulse: its driving and duration fixed (its basin is tiny)
            widths = ((i_M, 0.0), (i_c, 0.0), (i_t, 0.0))
        for r, width in widths:
            lbw[r] = max(lbw[r], w0[r] - width)
            ubw[r] = min(ubw[r], w0[r] + width)


def _solve_phases(group, prob, pb, *, margin, closeness, transient, element_rate, degree,
                  inner_tol, opts, fold_fraction, hold=None):
    """Build and solve the phase OCP once from the pulsed baseline ``pb`` (the steady legs'
    drivings within ``hold`` of it, :func:`_hold_bounds`); the answer decoded and verified
    (a dict)."""
    tic = time.perf_counter()
    legs = _classify_legs(group, prob, _split_legs(_legs_from(pb.control(), pb.pulse.duration),
                                                   len(group) + 1),
                          transient=transient, closeness=closeness)
    mesh = _phase_mesh(group, prob, legs, transient=transient, element_rate=element_rate,
                       degree=degree)
    ocp, term, fold_rows = _phase_ocp(group, mesh, prob, margin=margin * (1 + 1e-2),
                                      closeness=closeness, inner_tol=inner_tol)
    ocp.solver("phases", **opts)
    lbw, ubw = ocp.bounds(x0=[np.append(prob.q0[i], prob.z0[i] / mesh.zs)
                              for i in range(mesh.n)])
    w0 = np.clip(_phase_guess(ocp, group, mesh, prob), lbw, ubw)
    _hold_bounds(lbw, ubw, w0, [_leg_index(ocp, k) for k in range(mesh.K)], mesh.legs, hold)
    lbg, ubg = ocp.lbg.copy(), ocp.ubg.copy()
    g0 = np.asarray(ca.Function("g", [ocp.nlp["x"]], [ocp.nlp["g"]])(w0)).reshape(-1)
    for r in fold_rows:  # stay at least fold_fraction as far from a fold
        if g0[r] > 0:
            lbg[r] = fold_fraction * g0[r]
        else:
            ubg[r] = fold_fraction * g0[r]
    build = time.perf_counter() - tic
    sol = ocp.solve(w0, lbw=lbw, ubw=ubw, lbg=lbg, ubg=ubg, kind="phases")
    t, Ma, cp = _phase_decode(sol.w, ocp, mesh, prob)
    ver = verify_control(group, prob, t, Ma, cp)
    # a failed verification is diagnosed: how far each collocated transient is from a
    # simulation of it (a large defect: the OCP rode the edge of a basin, docs/group.md)
    defects = None if ver.success else _leg_defects(group, sol.w, ocp, mesh, prob)
    return dict(t=t, Ma=Ma, cos_psi=cp, verified=ver.success, x_final=ver.x_final,
                x_ocp=prob.X + sol.g[term], status=sol.status, solved=sol.success,
                iterations=sol.iterations, solve_time=sol.seconds, build_time=build,
                n_elements=int(sum(mesh.n_e)), margin=margin, closeness=closeness, hold=hold,
                defects=defects)


def _attempts(margin, closeness, refinements, holds):
    """``(margin, closeness, hold)`` of each attempt: attempt ``k`` holds the drivings
    (:func:`_hold_bounds`) within ``holds[k]`` (the last entry repeats) with
    ``closeness / 1.5**k``; free attempts double the margin each time (away from a fold),
    held ones keep it (measured on the A pair at +-20: held with twice the margin gave
    T = 30615, longer than the pulsed baseline's 30200), fixed ones (``hold = 0``) use half
    of it, which the baseline's equilibria satisfy."""
    holds = tuple(holds) or (None,)
    out = []
    for k in range(refinements + 1):
        h = holds[min(k, len(holds) - 1)]
        m = margin * 2**k if h is None else margin if h > 0 else 0.5 * margin
        out.append((m, closeness / 1.5**k, h))
    return out


def _check_attempts(refinements, holds) -> None:
    """One-line :class:`InputError` unless ``refinements`` is an integer >= 0 and every
    hold is ``None`` or a finite number >= 0 (a negative one would give crossed bounds)."""
    if isinstance(refinements, bool) or not isinstance(refinements, int) or refinements < 0:
        raise InputError(f"refinements must be an integer >= 0, got {refinements!r}")
    for h in holds:
        if h is not None and not (isinstance(h, (int, float)) and math.isfinite(h) and h >= 0):
            raise InputError(f"every hold must be None or a finite number >= 0, got {h!r}")


def steer_phases(group: Group, targets: ArrayLike, *, q0: ArrayLike | None = None,
                 z0: ArrayLike | None = None, start: Bounds | None = None, tol: float = 0.5,
                 Ma_bounds: Bounds | None = None, cos_psi_bounds: Bounds = (-1.0, 1.0),
                 margin: float = PHASE_MARGIN, closeness: float = 0.03,
                 transient: float = 4000.0, element_rate: float = 3.0, degree: int = 3,
                 inner_tol: float = 0.6, max_iter: int = 300,
                 baselines: Sequence[str] = ("stepout", "selective"), cos_psi_cap: float = 0.95,
                 refinements: int = 2, holds: Sequence[float | None] = (None, 0.05, 0.0),
                 fold_fraction: float = 0.5, verbose: bool = False,
                 ipopt_options: dict | None = None) -> SteerResult:
    """Minimum-time steering with the phase formulation (module docstring): collocated
    transients and steady phases on stable equilibria, initialised from
    :func:`pulsed_baseline`; the usual baselines are reported too and ``baseline_T`` is the
    best verified of all. Verified by simulating every swimmer under the returned control.

    Parameters
    ----------
    group, targets, q0, z0, start, tol, Ma_bounds, cos_psi_bounds, inner_tol, max_iter
        As in :func:`symswim.group.steer` (also ``baselines``, ``verbose`` and
        ``ipopt_options``); ``|cos psi| <= cos_psi_cap`` in addition.
    margin, closeness, transient, element_rate, degree
        Steady legs' margin; the transients' closeness, longest duration and collocation.
    refinements, holds, fold_fraction
        Safeguards against a steady equilibrium pushed to its fold (module docstring,
        "Refinements"): re-solves with a tighter closeness and held drivings, and the fold
        determinant kept at least ``fold_fraction`` of its initial value.

    Returns
    -------
    symswim.group.SteerResult

    Raises
    ------
    symswim.errors.InputError, symswim.errors.SolverError
        Bad inputs (:func:`symswim.group.steer_problem`); the pulsed baseline fails.

    Examples
    --------
    A call takes 12 s (A pair, ``+-2``) to 2 min (``+-20``, ``docs/group.md``); checks are cheap:

    >>> from symswim.group import load_group
    >>> steer_phases(load_group("A_pair"), [5.0])
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: --targets must be 2 finite numbers (one per swimmer)
    """
    _check_attempts(refinements, holds)
    cb = (max(float(cos_psi_bounds[0]), -cos_psi_cap), min(float(cos_psi_bounds[1]), cos_psi_cap))
    prob = steer_problem(group, targets, q0=q0, z0=z0, start=start, tol=tol,
                         Ma_bounds=Ma_bounds, cos_psi_bounds=cb)
    bases = dict(steer_baselines(group, prob, baselines))
    pb = pulsed_baseline(group, prob, margin=margin)
    bases["pulsed_selective"] = pb
    if not pb.success:
        raise SolverError(f"the pulsed baseline fails ({pb.message}); no initial guess")
    best = min((b for b in bases.values() if b.success), key=lambda b: b.T)
    opts = nlp.ipopt_options("steer", max_iter=max_iter, verbose=verbose)
    # Ipopt's default (make_parameter) removes the fixed variables (start states, the
    # steady durations of transient legs); on the three swimmers, every leg a transient,
    # MUMPS then reported the KKT matrix singular at every regularisation and Ipopt
    # stopped at its first iteration, although the same matrix (W = 0 at the start)
    # factorises with scipy's splu with pivots >= 1e-4. relax_bounds (bounds relaxed by
    # 1e-8) solves it: 43 iterations, verified (docs/group.md).
    opts["ipopt.fixed_variable_treatment"] = "relax_bounds"
    opts.update(ipopt_options or {})
    tries = []
    for m_k, c_k, h_k in _attempts(margin, closeness, int(refinements), holds):
        try:
            tries.append(_solve_phases(group, prob, pb, margin=m_k, closeness=c_k,
                                       transient=transient, element_rate=element_rate,
                                       degree=degree, inner_tol=inner_tol, opts=opts,
                                       fold_fraction=fold_fraction, hold=h_k))
        except SolverError:
            if not tries:
                raise
            break
        if tries[-1]["verified"]:
            break
    good = [a for a in tries if a["verified"]]
    a = min(good, key=lambda a: a["t"][-1]) if good else tries[-1]
    T = float(a["t"][-1])
    held = ("free" if a["hold"] is None else "fixed" if a["hold"] == 0
            else f"held within {a['hold']:g}")
    msg = (f"phase formulation (margin {a['margin']:g}, closeness {a['closeness']:.3g}, "
           f"steady drivings {held}, attempt "
           f"{next(k for k, x in enumerate(tries) if x is a) + 1} of {len(tries)}), "
           f"Ipopt: {a['status']}; verified: "
           f"{a['verified']}{_defect_note(a['defects'])}; T = {T:.6g} vs baseline {best.T:.6g} "
           f"({getattr(best, 'kind', 'pulsed_selective')})")
    return SteerResult(success=bool(a["solved"] and a["verified"]), message=msg,
                       T=T, t=a["t"], Ma=a["Ma"], cos_psi=a["cos_psi"], verified=a["verified"],
                       x_final=a["x_final"], x_ocp=a["x_ocp"], targets=prob.X, z0=prob.z0,
                       q0=prob.q0, tol=prob.tol, baselines=bases, baseline_T=float(best.T),
                       solve_time=sum(x["solve_time"] for x in tries),
                       iterations=sum(x["iterations"] for x in tries),
                       build_time=sum(x["build_time"] for x in tries),
                       n_elements=a["n_elements"], start=prob.start, labels=group.labels)

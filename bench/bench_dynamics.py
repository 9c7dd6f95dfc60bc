"""Benchmark of the batched integrator (symswim.dynamics.integrate).

Problem: swimmer A at the paper's marked point (Ma = 0.015, cos psi = 0.01), 10,000 uniformly
random orientations (seed 0), integrated to t = 5000 at rtol = 1e-6, atol = 1e-9 (the
settings of ``symswim basins``), orientation only.

Compared with, on the same ODE (same norm gain) and tolerances:

* scipy.integrate.solve_ivp (RK45, the same Dormand–Prince pair and step control) one
  trajectory at a time, with a lean numpy right-hand side for a single 4-vector; timed on a
  sample and extrapolated to 10,000 (said so in the output);
* a CasADi CVODES integrator mapped over a sample of the batch (one Function call), also
  extrapolated.

Also shown: the cost of the paper's norm gain k = 1 (the radial mode -1 is then the stiffest
of the problem for swimmer A, whose rates are <= Ma + sigma1 = 0.048).

``--single``: one trajectory instead (how the transition designs and their baselines verify
a control): the cost of one right-hand side on the 1-D state the integrator now uses for a
lone trajectory against the ``(n, 1)`` column of the batch path, and one integration (A from
``(0.3, -0.3, -0.1, 0.9)`` to ``t = 2000``, orientation only and with the position); the
best of several repeats (the machine is shared), and the check that the two layouts give
the same numbers to the bit.

Run: ``python bench/bench_dynamics.py [--n 10000] [--sample 50] [--quick] [--single]``.
"""

from __future__ import annotations

import argparse
import time
import timeit

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

import symswim
from symswim import dynamics as dy

MA, CP, T_END, RTOL, ATOL = 0.015, 0.01, 5000.0, 1e-6, 1e-9


def scipy_rhs(sw, gain):
    P = np.array(sw.P)
    b = np.array([np.sqrt(1 - CP**2), 0.0, CP])

    def f(t, q):
        q1, q2, q3, q4 = q
        n2 = q @ q
        Q = np.array([
            [q1*q1 - q2*q2 - q3*q3 + q4*q4, 2*(q1*q2 - q3*q4), 2*(q1*q3 + q2*q4)],
            [2*(q1*q2 + q3*q4), -q1*q1 + q2*q2 - q3*q3 + q4*q4, 2*(q2*q3 - q1*q4)],
            [2*(q1*q3 - q2*q4), 2*(q2*q3 + q1*q4), -q1*q1 - q2*q2 + q3*q3 + q4*q4]]) / n2
        u = MA * Q[:, 2] - P @ (Q @ b)
        F = np.array([[q4, -q3, q2, -q1], [q3, q4, -q1, -q2], [-q2, q1, q4, -q3]])
        return 0.5 * F.T @ u - 0.5 * gain * (n2 - 1) * q

    return f


def time_scipy(sw, q0, gain):
    f = scipy_rhs(sw, gain)
    t0 = time.perf_counter()
    out, nfev = [], 0
    for q in q0:
        r = solve_ivp(f, (0, T_END), q, method="RK45", rtol=RTOL, atol=ATOL)
        out.append(r.y[:, -1])
        nfev += r.nfev
    return time.perf_counter() - t0, np.array(out), nfev / len(q0)


def time_casadi(sw, q0, gain):
    d = dy.Dynamics(sw, norm_gain=gain)
    q = ca.MX.sym("q", 4)
    ode = {"x": q, "ode": d.rhs(q, MA, CP)}
    F = ca.integrator("F", "cvodes", ode, 0.0, T_END,
                      {"reltol": RTOL, "abstol": ATOL, "max_num_steps": 100000})
    Fm = F.map(len(q0), "serial")
    t0 = time.perf_counter()
    xf = np.asarray(Fm(x0=ca.DM(q0.T))["xf"]).T
    return time.perf_counter() - t0, xf


def _best(fn, number, repeat=7):
    """Best time of one call of ``fn`` over ``repeat`` rounds of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def single(sw):
    """One trajectory: the RHS on a vector vs on an (n, 1) column, and one integration."""
    d = dy.Dynamics(sw)
    gain = min(1.0, d.sigma1)
    y = np.array([0.3, -0.3, -0.1, 0.9, 0.0, 0.0, 0.0, 0.1])
    print(f"swimmer A, Ma = {MA}, cos psi = {CP}: one trajectory")
    for position, n in ((False, 4), (True, 8)):
        v = y[:n]
        col = _best(lambda: d._state_rhs(v[:, None], MA, CP, position, gain), 300)
        vec = _best(lambda: d._state_rhs(v, MA, CP, position, gain), 300)
        same = np.array_equal(d._state_rhs(v[:, None], MA, CP, position, gain)[:, 0],
                              d._state_rhs(v, MA, CP, position, gain))
        print(f"  RHS of {n} states: (n, 1) column {col * 1e6:6.1f} us, vector "
              f"{vec * 1e6:6.1f} us ({col / vec:.1f} x; equal to the bit: {same})")
    for position in (False, True):
        r = dy.integrate(d, y[:4], Ma=MA, cos_psi=CP, t_end=2000.0, position=position)
        t = _best(lambda: dy.integrate(d, y[:4], Ma=MA, cos_psi=CP, t_end=2000.0,
                                       position=position), 3)
        nfev = int(r.stats["nfev"][0])
        print(f"  integrate to t = 2000, position={position}: {t * 1e3:6.1f} ms, {nfev} RHS "
              f"evaluations ({t / nfev * 1e6:.1f} us per evaluation, step control included)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--sample", type=int, default=50)
    ap.add_argument("--quick", action="store_true", help="n = 1000, sample = 10")
    ap.add_argument("--single", action="store_true", help="one trajectory (see above)")
    a = ap.parse_args(argv)
    if a.single:
        single(symswim.load_swimmer("A"))
        return
    if a.quick:
        a.n, a.sample = 1000, 10
    sw = symswim.load_swimmer("A")
    q0 = dy.random_quaternions(a.n, seed=0)
    gain = min(1.0, dy.Dynamics(sw).sigma1)
    print(f"swimmer A, Ma = {MA}, cos psi = {CP}, t_end = {T_END:g}, rtol = {RTOL:g}, "
          f"atol = {ATOL:g}, {a.n} random orientations (seed 0)")
    rows = []
    for label, k in ((f"default norm gain k = sigma1 = {gain:.4f}", gain),
                     ("paper's norm gain k = 1", 1.0)):
        dy.integrate(sw, q0[:10], Ma=MA, cos_psi=CP, t_end=10.0, position=False, norm_gain=k)
        t0 = time.perf_counter()
        res = dy.integrate(sw, q0, Ma=MA, cos_psi=CP, t_end=T_END, position=False,
                           rtol=RTOL, atol=ATOL, norm_gain=k)
        t_batch = time.perf_counter() - t0
        sample = q0[: a.sample]
        t_sc, q_sc, nfev_sc = time_scipy(sw, sample, k)
        t_sc_total = t_sc * a.n / len(sample)
        t_ca, q_ca = time_casadi(sw, sample, k)
        t_ca_total = t_ca * a.n / len(sample)
        d_sc = float(np.max(dy.quaternion_distance(res.q_final[: a.sample], q_sc)))
        d_ca = float(np.max(dy.quaternion_distance(res.q_final[: a.sample], q_ca)))
        print(f"\n{label}")
        print(f"  batched DOPRI5 (numpy), {a.n} trajectories: {t_batch:8.2f} s  "
              f"({res.stats['nsteps'].mean():.0f} steps, {res.stats['nfev'].mean():.0f} "
              f"RHS evaluations per trajectory)")
        print(f"  scipy solve_ivp RK45, one at a time: {t_sc:.2f} s for {len(sample)} -> "
              f"{t_sc_total:9.1f} s extrapolated to {a.n} ({nfev_sc:.0f} evaluations each)")
        print(f"  CasADi cvodes mapped over {len(sample)}: {t_ca:.2f} s -> {t_ca_total:9.1f} s "
              f"extrapolated to {a.n}")
        print(f"  agreement of final orientations on the sample: scipy {d_sc:.1e}, "
              f"cvodes {d_ca:.1e} (sign-free quaternion distance)")
        print(f"  SPEED RATIO scipy / batched: {t_sc_total / t_batch:8.0f} x   "
              f"(cvodes / batched: {t_ca_total / t_batch:.0f} x)")
        rows.append((label, t_batch, t_sc_total, t_ca_total))
    print("\nsummary (seconds for the full batch; scipy and cvodes extrapolated from the sample)")
    for label, tb, ts, tc in rows:
        print(f"  {label:<40} batched {tb:8.2f}  scipy {ts:9.1f}  cvodes {tc:9.1f}  "
              f"ratio {ts / tb:7.0f} x")


if __name__ == "__main__":
    main()

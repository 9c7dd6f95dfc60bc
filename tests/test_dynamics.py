"""The reduced dynamics: quaternion ODE, batched integrator, lab-frame path, classification,
basins of attraction, figures and CLI (paper sections 2.7, 3.6, 4.2, 4.4).

References: the rotation-matrix ODE dQ/dt = [Ma e3 - P B]x Q (paper eq. ode Q closed, re-derived
in symswim/dynamics.py), the equilibria and eigenvalues of symswim.solve (independently
tested), scipy.integrate.solve_ivp (DOP853 at tight tolerances) as the independent integrator,
the helix formula of section 3.6 (Equilibrium.pitch, .radius), and the paper's section 4.4 for
the basins at its two marked points.
"""

import json

import casadi as ca
import numpy as np
import pytest
from conftest import random_swimmer
from scipy.integrate import solve_ivp

import symswim
from symswim import dynamics as dy
from symswim.cli import main
from symswim.loads import Loads
from symswim.symbolic import quat_to_rot

A_POINT = ("A", None, 0.015, 0.01)          # paper section 4.4, regime 2/8
B_POINT = ("B", "table", 0.2198, -0.3989)    # paper section 4.4, regime 2/4


def _load(name, mag):
    return symswim.load_swimmer(name, magnetisation=mag)


@pytest.fixture(scope="module")
def swA():
    return _load("A", None)


@pytest.fixture(scope="module")
def swB():
    return _load("B", "table")


def _rot(q):
    return np.asarray(quat_to_rot(ca.DM(q)), dtype=float)


def _hat(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


# ------------------------------------------------------------------------------------------
# The model
# ------------------------------------------------------------------------------------------

def test_numpy_kernel_matches_casadi_function():
    rng = np.random.default_rng(1)
    for _ in range(5):
        sw = random_swimmer(rng)
        d = dy.Dynamics(sw)
        q = rng.normal(size=(4, 7))          # not unit: the norm term matters
        Ma, cp, ph = rng.uniform(0, 1, 7), rng.uniform(-1, 1, 7), rng.uniform(-4, 4, 7)
        ref = np.hstack([np.asarray(d.rhs(q[:, i], Ma[i], cp[i])) for i in range(7)])
        assert np.allclose(d.rhs_numpy(q, Ma, cp), ref, rtol=1e-13, atol=1e-15)
        ref = np.hstack([np.asarray(d.lab_velocity(q[:, i], cp[i], ph[i])) for i in range(7)])
        assert np.allclose(d.lab_velocity_numpy(q, cp, ph), ref, rtol=1e-13, atol=1e-15)
        y = np.concatenate([q[:, 0], rng.normal(size=3), [ph[0]]])
        full = np.asarray(d.full_rhs(y, Ma[0], cp[0])).ravel()
        assert np.allclose(full[:4], np.asarray(d.rhs(q[:, 0], Ma[0], cp[0])).ravel())
        assert np.allclose(full[4:7], ref[:, 0]) and full[7] == Ma[0]


def test_quaternion_ode_is_the_rotation_ode():
    """d/dt Q(q(t)) = [u]x Q with u = Ma e3 - P B (paper eq. ode Q closed), for any |q|."""
    rng = np.random.default_rng(2)
    sw = random_swimmer(rng)
    rhs = dy.quaternion_rhs(sw)
    qs = ca.SX.sym("q", 4)
    dQdq = ca.Function("J", [qs], [ca.jacobian(ca.vec(quat_to_rot(qs)), qs)])
    for _ in range(10):
        q = rng.normal(size=4) * rng.uniform(0.5, 2)
        Ma, cp = rng.uniform(0, 1), rng.uniform(-1, 1)
        dq = np.asarray(rhs(q, Ma, cp)).ravel()
        dQ = (np.asarray(dQdq(q)) @ dq).reshape(3, 3, order="F")
        Q = _rot(q)
        B = Q @ np.array([np.sqrt(1 - cp**2), 0, cp])
        u = Ma * Q[:, 2] - sw.P @ B
        assert np.allclose(dQ, _hat(u) @ Q, atol=1e-13)
        # the norm-restoring term: d|q|^2/dt = -(|q|^2 - 1)|q|^2 (since F(q) q = 0)
        n2 = q @ q
        assert np.isclose(2 * q @ dq, -(n2 - 1) * n2, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("point", [A_POINT, B_POINT], ids=["A", "B"])
def test_equilibria_are_fixed_points_with_the_eigenvalues_of_A(point):
    """At every equilibrium of symswim.solve the RHS vanishes and the Jacobian of the quaternion
    ODE has the eigenvalues of A = P[B]x - Ma[e3]x plus -1 (the norm mode, paper sec. 4.2)."""
    name, mag, Ma, cp = point
    sw = _load(name, mag)
    d = dy.Dynamics(sw)
    q = ca.SX.sym("q", 4)
    J = ca.Function("J", [q], [ca.jacobian(d.rhs(q, Ma, cp), q)])
    res = symswim.solve(sw, Ma=Ma, cos_psi=cp)
    assert res.count in (8, 4)
    for e in res:
        assert np.abs(d.rhs_numpy(e.quaternion[:, None], Ma, cp)).max() < 1e-14
        ev = np.linalg.eigvals(np.asarray(J(e.quaternion)))
        expected = np.append(e.eigenvalues, -1.0)
        for lam in expected:
            assert np.min(np.abs(ev - lam)) < 1e-9


def test_orientation_does_not_depend_on_the_norm_gain(swA):
    """The integrator's default gain (sigma1) and the paper's gain 1 give the same Q(q(t))."""
    q0 = dy.random_quaternions(20, seed=3)
    a = dy.integrate(swA, q0, Ma=0.015, cos_psi=0.01, t_end=300, position=False, rtol=1e-10,
                     atol=1e-12)
    b = dy.integrate(swA, q0, Ma=0.015, cos_psi=0.01, t_end=300, position=False, rtol=1e-10,
                     atol=1e-12, norm_gain=1.0)
    assert a.stats["norm_gain"] == pytest.approx(symswim.invariants(swA).sigma1)
    assert np.max(dy.quaternion_distance(a.q_final, b.q_final)) < 1e-8
    assert b.stats["nsteps"].mean() > 2 * a.stats["nsteps"].mean()  # why the default is sigma1


# ------------------------------------------------------------------------------------------
# The integrator against scipy
# ------------------------------------------------------------------------------------------

def _scipy_rhs(d, Ma, cp, gain):
    """The integrator's right-hand side for scipy, on the 1-D state (the numbers of the
    (n, 1) column: test_one_trajectory_rhs_on_a_vector_is_the_column_rhs, at a fraction of
    the cost)."""
    def f(t, y):
        a = Ma(t) if callable(Ma) else Ma
        c = cp(t) if callable(cp) else cp
        return d._state_rhs(y, a, c, True, gain)
    return f


@pytest.mark.parametrize("rtol", [1e-6, 1e-9])
def test_batched_integrator_agrees_with_scipy(rtol):
    """Random swimmers, orientations and parameters; reference DOP853 at rtol 1e-13. The global
    error stays within a small multiple of the requested tolerance."""
    rng = np.random.default_rng(4)
    atol = rtol * 1e-3
    worst = 0.0
    for _ in range(3):
        sw = random_swimmer(rng)
        d = dy.Dynamics(sw)
        n = 4
        q0 = dy.random_quaternions(n, seed=rng.integers(1 << 30))
        Ma, cp = rng.uniform(0, 0.5), rng.uniform(-1, 1)
        t_eval = np.linspace(0, 40, 5)
        res = dy.integrate(d, q0, Ma=Ma, cos_psi=cp, t_end=40, t_eval=t_eval, rtol=rtol,
                           atol=atol)
        assert res.success.all()
        gain = res.stats["norm_gain"]
        for i in range(n):
            y0 = np.concatenate([q0[i], np.zeros(4)])
            ref = solve_ivp(_scipy_rhs(d, Ma, cp, gain), (0, 40), y0, method="DOP853",
                            t_eval=t_eval, rtol=1e-13, atol=1e-15)
            got = np.concatenate([res.q[i], res.x[i], res.phase[i][:, None]], axis=1)
            scale = atol + rtol * np.abs(ref.y.T)
            worst = max(worst, float(np.max(np.abs(got - ref.y.T) / scale)))
    print(f'rtol {rtol}: worst error / tolerance = {worst:.3g}')
    assert worst < 50, worst


def test_piecewise_constant_control_agrees_with_scipy_and_is_held(swA):
    """A piecewise-constant (Ma, cos psi) on a grid, held after its last boundary, against
    scipy integrating segment by segment."""
    ctrl = dy.PiecewiseConstant(t=[0, 40, 90, 150], Ma=[0.01, 0.03, 0.015],
                                cos_psi=[0.05, -0.1, 0.01])
    q0 = dy.random_quaternions(3, seed=5)
    t_end = 200.0
    res = dy.integrate(swA, q0, Ma=ctrl, t_end=t_end, t_eval=[40, 90, 150], rtol=1e-10,
                       atol=1e-13)
    d = dy.Dynamics(swA)
    gain = res.stats["norm_gain"]
    bounds = [0, 40, 90, 150, t_end]
    vals = [(0.01, 0.05), (0.03, -0.1), (0.015, 0.01), (0.015, 0.01)]
    for i in range(3):
        y = np.concatenate([q0[i], np.zeros(4)])
        for (a, b), (Ma, cp) in zip(zip(bounds[:-1], bounds[1:]), vals):
            y = solve_ivp(_scipy_rhs(d, Ma, cp, gain), (a, b), y, method="DOP853",
                          rtol=1e-13, atol=1e-15).y[:, -1]
        got = np.concatenate([res.q[i, -1], res.x[i, -1], res.phase[i, -1:]])
        assert np.allclose(got, y, rtol=1e-7, atol=1e-9)
    # the field angle integrates Ma(t)
    assert res.phase[0, -1] == pytest.approx(0.01 * 40 + 0.03 * 50 + 0.015 * 110)
    assert ctrl.final == (0.015, 0.01)
    assert (ctrl.final.Ma, ctrl.final.cos_psi) == (0.015, 0.01)


def test_one_quaternion_rhs_equals_the_array_rhs(swA):
    """The written-out right-hand side without position (dynamics._rate_rows: one quaternion
    on Python floats, how the transition baselines and designs integrate, and a batch on its
    rows, how basins integrate) equals the array expression to the bit, on and off the unit
    sphere (a round-off change moved the Ipopt run of `transition B --to slower` from 11 s
    and a first-attempt design to six failed attempts); the integrations agree with a batch
    of two."""
    d = dy.Dynamics(swA)
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.normal(size=4)
        q *= (1 + 1e-3 * rng.normal()) / np.linalg.norm(q)
        Ma, cp = rng.uniform(0, 0.05), rng.uniform(-1, 1)
        ref = d._rhs(q, Ma, cp, position=False, gain=0.7)[0]
        assert np.array_equal(d._state_rhs(q, Ma, cp, False, 0.7), ref)
    Q = rng.normal(size=(4, 64))
    for Ma, cp in ((0.01, 0.2), (rng.uniform(0, 0.05, 64), rng.uniform(-1, 1, 64))):
        ref = d._rhs(Q, Ma, cp, position=False, gain=0.7)[0]
        assert np.array_equal(d._state_rhs(Q, Ma, cp, False, 0.7), ref)
    q0 = dy.random_quaternions(1, seed=8)[0]
    ctrl = dy.PiecewiseConstant(t=[0, 40, 90], Ma=[0.01, 0.03], cos_psi=[0.05, -0.1])
    kw = dict(Ma=ctrl, t_end=150, t_eval=[60, 100], position=False, rtol=1e-10, atol=1e-13)
    one, two = dy.integrate(d, q0, **kw), dy.integrate(d, [q0, q0], **kw)
    assert one.stats["nsteps"][0] == two.stats["nsteps"][0]
    assert np.allclose(one.q[0], two.q[1], rtol=0, atol=1e-13)


def test_one_trajectory_agrees_with_scipy_and_with_the_batch_path(swA):
    """A lone trajectory is integrated on its 1-D state (dynamics._dopri_single), not as an
    (n, 1) column: against scipy's DOP853 at rtol 1e-13 (a piecewise-constant and a callable
    control), and against the same start integrated as one column of a batch of two (the batch
    path): the same steps, states equal to round-off."""
    d = dy.Dynamics(swA)
    q0 = dy.random_quaternions(1, seed=8)[0]
    ctrl = dy.PiecewiseConstant(t=[0, 40, 90], Ma=[0.01, 0.03], cos_psi=[0.05, -0.1])
    wave = lambda t: 0.015 + 0.01 * np.sin(0.05 * np.asarray(t))  # noqa: E731
    for Ma, cp in ((ctrl, None), (wave, 0.01)):
        one = dy.integrate(d, q0, Ma=Ma, cos_psi=cp, t_end=150, t_eval=[60, 100], rtol=1e-10,
                           atol=1e-13)
        two = dy.integrate(d, [q0, q0], Ma=Ma, cos_psi=cp, t_end=150, t_eval=[60, 100],
                           rtol=1e-10, atol=1e-13)
        for key in ("nfev", "nsteps", "nrejected"):
            assert one.stats[key][0] == two.stats[key][0] == two.stats[key][1]
        assert np.allclose(one.q[0], two.q[0], rtol=0, atol=1e-14)
        assert np.allclose(one.x[0], two.x[0], rtol=0, atol=1e-14)
        gain = one.stats["norm_gain"]
        y = np.concatenate([q0, np.zeros(4)])
        if cp is None:        # scipy segment by segment, the control held after t = 90
            for (a, b), (M, c) in zip(((0, 40), (40, 90), (90, 150)),
                                      ((0.01, 0.05), (0.03, -0.1), (0.03, -0.1))):
                y = solve_ivp(_scipy_rhs(d, M, c, gain), (a, b), y, method="DOP853",
                              rtol=1e-13, atol=1e-15).y[:, -1]
        else:
            y = solve_ivp(_scipy_rhs(d, Ma, cp, gain), (0, 150), y, method="DOP853",
                          rtol=1e-13, atol=1e-15).y[:, -1]
        got = np.concatenate([one.q[0, -1], one.x[0, -1], one.phase[0, -1:]])
        assert np.allclose(got, y, rtol=1e-7, atol=1e-9)


def test_one_trajectory_rhs_on_a_vector_is_the_column_rhs():
    """The 1-D state of a lone trajectory gives the numbers of the (n, 1) column (random
    swimmers, non-unit q, with and without the position, with a tilted gravity load)."""
    rng = np.random.default_rng(9)
    loads = Loads(gamma=0.3, com_offset=(0.1, 0.0, 0.05), gravity=(1.0, 0.0, 0.2))
    for k in range(4):
        d = dy.Dynamics(random_swimmer(rng), loads=loads if k % 2 else None)
        y = np.concatenate([rng.normal(size=4), rng.normal(size=3), [rng.uniform(-4, 4)]])
        Ma, cp = rng.uniform(0, 1), rng.uniform(-1, 1)
        for position in (False, True) if not d.needs_phase else (True,):
            v = y if position else y[:4]
            col = d._state_rhs(v[:, None], Ma, cp, position, 0.3)[:, 0]
            assert np.allclose(d._state_rhs(v, Ma, cp, position, 0.3), col, rtol=1e-15,
                               atol=1e-300)


def test_one_trajectory_stops_at_the_step_limit_like_a_batch(swA):
    q0 = [0.3, -0.3, -0.1, 0.9]
    one = dy.integrate(swA, q0, Ma=0.015, cos_psi=0.01, t_end=1000, max_steps=5)
    two = dy.integrate(swA, [q0, q0], Ma=0.015, cos_psi=0.01, t_end=1000, max_steps=5)
    assert not one.success[0] and not two.success.any()
    assert one.stats["nfev"][0] == two.stats["nfev"][0]
    assert one.message == "1 of 1 trajectories stopped early (step limit or step-size underflow)"


def test_callable_control_agrees_with_scipy(swA):
    Ma = lambda t: 0.015 + 0.01 * np.sin(0.05 * np.asarray(t))  # noqa: E731
    cp = lambda t: 0.01 * np.cos(0.02 * np.asarray(t))           # noqa: E731
    q0 = dy.random_quaternions(2, seed=6)
    res = dy.integrate(swA, q0, Ma=Ma, cos_psi=cp, t_end=150, rtol=1e-10, atol=1e-13)
    d = dy.Dynamics(swA)
    for i in range(2):
        ref = solve_ivp(_scipy_rhs(d, Ma, cp, res.stats["norm_gain"]), (0, 150),
                        np.concatenate([q0[i], np.zeros(4)]), method="DOP853", rtol=1e-13,
                        atol=1e-15).y[:, -1]
        got = np.concatenate([res.q[i, -1], res.x[i, -1], res.phase[i, -1:]])
        assert np.allclose(got, ref, rtol=1e-7, atol=1e-9)


# ------------------------------------------------------------------------------------------
# Equilibria: stay, attract, repel; the helix
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("point", [A_POINT, B_POINT], ids=["A", "B"])
def test_stable_attract_unstable_repel_and_equilibria_stay(point):
    name, mag, Ma, cp = point
    sw = _load(name, mag)
    res = symswim.solve(sw, Ma=Ma, cos_psi=cp)
    rng = np.random.default_rng(7)
    for e in res:
        growth = np.max(e.eigenvalues.real)
        # started exactly at the equilibrium: stays (for 10 e-folds of its fastest mode)
        T = 10 / max(abs(growth), 1e-3) if not e.stable else min(5000.0, 20 / abs(growth))
        r = dy.integrate(sw, e.quaternion, Ma=Ma, cos_psi=cp, t_end=T, position=False,
                         rtol=1e-9, atol=1e-12)
        assert dy.quaternion_distance(r.q_final[0], e.quaternion) < 1e-7
        # perturbed by small random rotations
        axes = rng.normal(size=(8, 3))
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        eps = 0.02 if e.stable else 1e-4
        dq = np.hstack([np.sin(eps / 2) * axes, np.full((8, 1), np.cos(eps / 2))])
        q0 = np.array([_qmul(p, e.quaternion) for p in dq])
        if e.stable:
            T = 12 / abs(growth)
            r = dy.integrate(sw, q0, Ma=Ma, cos_psi=cp, t_end=T, position=False, rtol=1e-9,
                             atol=1e-12)
            d = dy.quaternion_distance(r.q_final, e.quaternion[None])
            assert np.all(d < 1e-3 * eps), (e.eigenvalues, d)
        else:
            T = 10 / growth
            r = dy.integrate(sw, q0, Ma=Ma, cos_psi=cp, t_end=T, position=False, rtol=1e-9,
                             atol=1e-12)
            d = dy.quaternion_distance(r.q_final, e.quaternion[None])
            assert np.all(d > 50 * eps), (e.eigenvalues, d)


def _qmul(a, b):
    """Hamilton product, (vector, scalar) layout."""
    va, sa, vb, sb = a[:3], a[3], b[:3], b[3]
    return np.append(sa * vb + sb * va + np.cross(va, vb), sa * sb - va @ vb)


@pytest.mark.parametrize("point", [A_POINT, B_POINT], ids=["A", "B"])
def test_lab_path_at_equilibrium_is_the_helix_of_section_3_6(point):
    """Integrated position at each equilibrium: a helix about e_z, advancing `pitch` per field
    period 2 pi / Ma, of radius `radius` (paper eq. heltheo / its simplified form)."""
    name, mag, Ma, cp = point
    sw = _load(name, mag)
    period = 2 * np.pi / Ma
    n = 64
    t_eval = np.linspace(0, 2 * period, 2 * n + 1)
    checked = 0
    for e in symswim.solve(sw, Ma=Ma, cos_psi=cp):
        if not e.stable and e.eigenvalues.real.max() * period > 8:
            continue   # round-off grows by > e^8 per turn: the path leaves the equilibrium
        checked += 1
        r = dy.integrate(sw, e.quaternion, Ma=Ma, cos_psi=cp, t_end=2 * period, t_eval=t_eval,
                         rtol=1e-11, atol=1e-14)
        x = r.x[0]
        assert x[n, 2] - x[0, 2] == pytest.approx(e.pitch, rel=1e-7, abs=1e-12)
        if e.stable:   # an unstable one drifts off (from round-off) within two turns
            assert x[2 * n, 2] - x[n, 2] == pytest.approx(e.pitch, rel=1e-7, abs=1e-12)
        centre = x[:n, :2].mean(axis=0)      # n equally spaced points on one turn
        rad = np.linalg.norm(x[:n, :2] - centre, axis=1)
        assert np.allclose(rad, e.radius, rtol=1e-7, atol=1e-12)
        assert np.allclose(x[n, :2], x[0, :2], atol=1e-9 * max(e.radius, 1e-3))
    assert checked >= 2


def test_paper_eq_ode_x_with_Q_instead_of_Q_transpose_is_not_the_helix(swA):
    """Erratum: eq. (ode x) prints R3 Q v; the lab velocity is R3 Q^T v (R = R3 Q^T). With Q,
    the axial velocity (Q v)_3 differs from v_ax = e3 . v of section 3.6 (even in sign)."""
    worst = 0.0
    for e in symswim.solve(swA, Ma=0.015, cos_psi=0.01):
        Q = e.rotation
        v = swA.M12 @ np.cross(swA.magnetisation, e.B)
        assert (Q.T @ v)[2] == pytest.approx(e.v_ax, rel=1e-9)
        worst = max(worst, abs((Q @ v)[2] / e.v_ax - 1))
    assert worst > 1.0


# ------------------------------------------------------------------------------------------
# Sampling, classification, basins
# ------------------------------------------------------------------------------------------

def test_random_quaternions_are_uniform_and_reproducible():
    q = dy.random_quaternions(40000, seed=11)
    assert np.array_equal(q, dy.random_quaternions(40000, seed=11))
    assert not np.array_equal(q, dy.random_quaternions(40000, seed=12))
    assert np.allclose(np.linalg.norm(q, axis=1), 1) and np.all(q[:, 3] >= 0)
    # uniform on S^3 (up to sign): E[q q^T] = I/4, E[q_i^4] = 3/(d(d+2)) = 1/8
    assert np.allclose(q.T @ q / len(q), np.eye(4) / 4, atol=0.01)
    assert np.allclose(np.mean(q**4, axis=0), 1 / 8, atol=0.005)


def test_wilson_interval_matches_scipy():
    from scipy.stats import binomtest

    for k, n in [(0, 10), (3, 10), (4566, 10000), (50, 50)]:
        ci = binomtest(k, n).proportion_ci(method="wilson")
        lo, hi = dy.wilson_interval(k, n)
        assert (float(lo), float(hi)) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_classification_is_sign_free_and_requires_the_window(swA):
    res = symswim.solve(swA, Ma=0.015, cos_psi=0.01)
    s0, s1 = (e.quaternion for e in res.stable)
    far = res.equilibria[2].quaternion   # unstable one
    qf = np.array([s0, -s1, far, s0 + 0.001, s0])
    qb = np.array([s0, s1, far, s0, s1])
    c = dy.classify(qf, qb, res, tol=1e-2)
    assert c.labels.tolist() == [0, 1, -1, 0, -1]
    assert c.nearest[2] == 2
    assert dy.quaternion_distance(s0, -s0) == 0.0


@pytest.mark.parametrize("point,n,t_end", [(A_POINT, 1500, 5000.0), (B_POINT, 600, 2000.0)],
                         ids=["A", "B"])
def test_paper_basins_cover_almost_everything(point, n, t_end):
    """Paper sec. 4.4: at both marked points all trajectories tend to one of the two stable
    equilibria. We find <= 1% unconverged (A: slow passages near the heteroclinic
    connections), both basins substantial, and every unconverged one ends near an
    equilibrium."""
    name, mag, Ma, cp = point
    sw = _load(name, mag)
    r = dy.basins(sw, Ma=Ma, cos_psi=cp, n=n, seed=2024, t_end=t_end)
    assert r.success and len(r.fractions) == 2
    assert r.unconverged <= 0.01
    assert np.all(r.fractions > 0.15)
    assert r.fractions.sum() + r.unconverged == pytest.approx(1.0)
    assert np.all(r.ci_low <= r.fractions) and np.all(r.fractions <= r.ci_high)
    # reproducible from the seed
    r2 = dy.basins(sw, Ma=Ma, cos_psi=cp, n=50, seed=2024, t_end=t_end)
    assert np.array_equal(r2.labels, r.labels[:50])


def test_simulate_reaches_a_stable_equilibrium_and_reports_it(swA):
    e = symswim.solve(swA, Ma=0.015, cos_psi=0.01).stable[1]
    q0 = _qmul(np.array([0.0, np.sin(0.1), 0.0, np.cos(0.1)]), e.quaternion)
    sim = dy.simulate(swA, q0, Ma=0.015, cos_psi=0.01, t_end=5000)
    assert sim.success and sim.converged_to == 1 and sim.distance < 1e-5
    assert sim.x_final[2] == pytest.approx(e.v_ax * 5000, rel=0.05)
    short = dy.simulate(swA, [1, 2, 3, 4], Ma=0.015, cos_psi=0.01, t_end=10)
    assert short.converged_to is None


def test_simulate_with_a_held_piecewise_constant_control(swA):
    """A control that ends at the paper's point A and is held: the end state is classified
    against the stable equilibria at the held value."""
    ctrl = dy.PiecewiseConstant(t=[0, 300, 600], Ma=[0.005, 0.015], cos_psi=[0.0, 0.01])
    sim = dy.simulate(swA, [0, 0, 0, 1], Ma=ctrl, t_end=5000)
    assert (sim.equilibria.Ma, sim.equilibria.cos_psi) == (0.015, 0.01)
    assert sim.success and sim.converged_to in (0, 1)
    e = sim.equilibria.stable[sim.converged_to]
    assert dy.quaternion_distance(sim.q_final, e.quaternion) < 1e-3


def test_bad_input_is_rejected(swA):
    with pytest.raises(symswim.InputError):
        dy.integrate(swA, [0, 0, 0, 0], Ma=0.01, cos_psi=0, t_end=1)
    with pytest.raises(symswim.InputError):
        dy.integrate(swA, [0, 0, 0, 1], Ma=-0.01, cos_psi=0, t_end=1)
    with pytest.raises(symswim.InputError):
        dy.integrate(swA, [0, 0, 0, 1], Ma=0.01, cos_psi=2, t_end=1)
    with pytest.raises(symswim.InputError):
        dy.integrate(swA, [0, 0, 0, 1], Ma=0.01, cos_psi=0, t_end=0)
    with pytest.raises(symswim.InputError):
        dy.PiecewiseConstant(t=[0, 1], Ma=[0.1, 0.2], cos_psi=[0, 0])
    with pytest.raises(symswim.InputError):
        dy.simulate(swA, [0, 0, 1], Ma=0.01, cos_psi=0, t_end=1)


def test_progress_reaches_its_total(swA):
    class Bar:
        total = 3.0
        done = 0.0

        def advance(self, a):
            self.done += a

    bar = Bar()
    dy.basins(swA, Ma=0.015, cos_psi=0.01, n=30, seed=1, t_end=500, n_plot=5, progress=bar)
    assert bar.done == pytest.approx(3.0, rel=1e-9)


# ------------------------------------------------------------------------------------------
# Figures and CLI
# ------------------------------------------------------------------------------------------

def test_figures(tmp_path, swA):
    from symswim.plotting import dynamics as pd

    r = dy.basins(swA, Ma=0.015, cos_psi=0.01, n=40, seed=1, t_end=1000, n_plot=10, n_out=50)
    pd.phase_portrait(r, tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 10000
    pd.plot_basins(r, tmp_path / "b.png")
    assert (tmp_path / "b.png").exists()
    sim = dy.simulate(swA, [0.3, -0.3, -0.1, 0.9], Ma=0.015, cos_psi=0.01, t_end=1000)
    pd.plot_trajectory(sim, tmp_path / "s.png")
    assert (tmp_path / "s.png").exists()
    with pytest.raises(symswim.InputError):
        pd.phase_portrait(dy.basins(swA, Ma=0.015, cos_psi=0.01, n=2, seed=1, t_end=10))


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_simulate_json_contract(capsys, swA):
    e = symswim.solve(swA, Ma=0.015, cos_psi=0.01).stable[0]
    q = ",".join(f"{v:.12g}" for v in e.quaternion)
    code, out, err = _run(capsys, "simulate", "A", "--Ma=1.5e-2", "--cos-psi=1e-2", f"--q0={q}",
                          "--t-end=1e3", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert {"t_end", "q_final", "x_final", "converged_to"} <= set(d)
    assert d["converged_to"] == 0 and d["t_end"] == 1000.0
    assert np.allclose(d["q_final"], e.quaternion, atol=1e-8)
    assert d["x_final"][2] == pytest.approx(e.v_ax * 1000, rel=1e-6)
    code, out, _ = _run(capsys, "simulate", "A", "--Ma=0.015", "--cos-psi=-0.01",
                        "--q0=1,2,3,4", "--t-end=5", "--json")
    assert code == 0 and json.loads(out)["converged_to"] is None


def test_cli_basins_json_contract_and_plot(capsys, tmp_path):
    f = tmp_path / "portrait.png"
    code, out, err = _run(capsys, "basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=60",
                          "--seed=3", "--t-end=5e3", "--json", f"--plot={f}", "--n-plot=20")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert {"n", "fractions", "unconverged"} <= set(d)
    assert d["n"] == 60 and len(d["fractions"]) == 2
    assert sum(d["fractions"]) + d["unconverged"] == pytest.approx(1.0)
    assert f.exists() and not list(tmp_path.glob(".*tmp*"))
    code, out, _ = _run(capsys, "basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=5",
                        "--seed=3", "--t-end=100")
    assert code == 0 and "unconverged" in out


@pytest.mark.parametrize("argv", [
    ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,0", "--t-end=10"],
    ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=1,2,3", "--t-end=10"],
    ["simulate", "A", "--Ma=0.015", "--cos-psi=1.5", "--q0=0,0,0,1", "--t-end=10"],
    ["simulate", "A", "--Ma=0.015", "--cos-psi=0.1", "--q0=0,0,0,1", "--t-end=-1"],
    ["basins", "A", "--Ma=-0.015", "--cos-psi=0.01", "--n=10"],
    ["basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=0"],
    ["basins", "A", "--Ma=0.015", "--cos-psi=0.01", "--n=5", "--rtol=-1"],
])
def test_cli_errors_are_one_line(capsys, argv, tmp_path):
    f = tmp_path / "x.png"
    code, out, err = _run(capsys, *argv, f"--plot={f}")
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert not f.exists()


def test_batch_and_classification_results_follow_the_contract(swA):
    """Issue 26 item 5: ``as_dict`` is JSON-ready and carries the fields, ``success`` and
    ``message``; the intervals unpack as before and name their ends."""
    r = dy.integrate(swA, [[0, 0, 0, 1], [1, 0, 0, 0]], Ma=0.015, cos_psi=0.01, t_end=50.0,
                     t_eval=[25.0])
    d = json.loads(json.dumps(r.as_dict()))
    assert d["success"] == r.success.tolist() and d["message"] == r.message
    assert np.array_equal(np.array(d["q"]), r.q) and d["x"] is not None
    assert d["stats"]["nfev"] == r.stats["nfev"].tolist()
    eqs = symswim.solve(swA, Ma=0.015, cos_psi=0.01)
    c = dy.classify(r.q_final, r.q[:, 0], eqs, window=25.0)
    cd = json.loads(json.dumps(c.as_dict()))
    assert cd["labels"] == c.labels.tolist() and cd["window"] == 25.0
    assert cd["success"] == bool(np.all(c.labels >= 0))
    # the Wilson interval against its formula at k = 0: (0, z^2 / (n + z^2))
    lo, hi = dy.wilson_interval(0, 10)
    z2 = 1.959963984540054 ** 2
    assert lo == 0.0 and hi == pytest.approx(z2 / (10 + z2), rel=1e-12)
    lo_r, hi_r = dy.rate_interval(0, 100.0)
    assert dy.rate_interval(0, 100.0).high == hi_r and lo_r == 0.0

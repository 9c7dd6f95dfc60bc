"""Navigation (issue 27 items 1-2): the moving-axis field and its twist-free frame, the full
lab-frame model against the rotating-frame model of symswim.dynamics (fixed axis, with and
without loads) and against an independent rotation-matrix integration (turning axis), the
protocol export replayed by symswim.protocol, and turning on a branch (periodic orbit, its
linear response, the limit rate) against finite differences and full simulations."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from symswim import load_swimmer, solve
from symswim.cli import main
from symswim.dynamics import PiecewiseConstant, integrate
from symswim.errors import InputError
from symswim.linalg import hat, quat_to_rot
from symswim.loads import Loads
from symswim.navigation import AxisPath, MovingAxisField, lab_orientation, simulate_moving_axis
from symswim.navigation.export import to_protocol
from symswim.navigation.turning import (
    TurningProblem,
    deflection,
    linear_turning,
    rate_for_deflection,
    simulate_turn,
    turning_limit,
)
from symswim.protocol import play
from symswim.rig import Rig
from symswim.swimmer import Physical

PHYS = Physical(length=2e-5, moment=1e-12)  # illustrative data, as in tests/test_protocol.py


@pytest.fixture(scope="module")
def A():
    return load_swimmer("A")


def _unit_q(q):
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return q * np.where(q[..., 3:4] < 0, -1.0, 1.0)


# -- the field and its frame ---------------------------------------------------------------
def test_axis_path_frame_is_orthonormal_and_twist_free():
    rng = np.random.default_rng(3)
    axes = rng.normal(size=(5, 3))
    p = AxisPath(t=[0.0, 3.0, 5.0, 9.0, 10.0], axes=axes)
    h = 1e-6
    for t in (0.5, 2.9, 4.0, 7.3, 9.5):
        F, Om = p.frame(t)
        assert np.allclose(F.T @ F, np.eye(3), atol=1e-12) and np.linalg.det(F) > 0
        Fp, Fm = p.frame(t + h)[0], p.frame(t - h)[0]
        dF = (Fp - Fm) / (2 * h)                           # finite differences
        n, dn = F[:, 2], dF[:, 2]
        assert np.allclose(Om, np.cross(n, dn), atol=1e-7)  # Omega = n x n'
        assert abs(Om @ n) < 1e-12                          # no twist
        assert np.allclose(dF, hat(Om) @ F, atol=1e-7)      # u, w, n carried by Omega
    # the nodes are hit exactly and the axis is held after the end
    for k in range(5):
        assert np.allclose(p.axis(p.t[k]), axes[k] / np.linalg.norm(axes[k]), atol=1e-12)
    assert np.allclose(p.frame(20.0)[1], 0.0)


def test_constant_turn_is_a_rigid_rotation_about_the_perpendicular():
    W = 0.013
    p = AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=W, t_end=400.0)  # 5.2 rad: 4 arcs
    for t in (10.0, 150.0, 399.0):
        c, s = math.cos(W * t), math.sin(W * t)
        Rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        F, Om = p.frame(t)
        assert np.allclose(F, Rx, atol=1e-12) and np.allclose(Om, [W, 0, 0], atol=1e-15)


def test_field_angle_of_a_piecewise_constant_driving():
    u = PiecewiseConstant(t=[0.0, 10.0, 25.0], Ma=[0.01, 0.03], cos_psi=[0.0, 0.2])
    f = MovingAxisField(AxisPath.fixed(), Ma=u, chi0=0.4)
    for t in (5.0, 17.0, 40.0):
        ref = 0.4 + quad(lambda s: float(u(s)[0]), 0, t, points=[10.0, 25.0])[0]
        assert f.driving(t)[2] == pytest.approx(ref, abs=1e-12)
    assert np.linalg.norm(f.lab(17.0)) == pytest.approx(1.0, abs=1e-15)
    assert f.lab(17.0) @ f.axis.axis(17.0) == pytest.approx(0.2, abs=1e-15)


# -- the model ------------------------------------------------------------------------------
@pytest.mark.parametrize("loads", [None, Loads(gamma=0.002, eps_b=-0.5,
                                               com_offset=(0.0, 0.0, 0.05)),
                                   Loads(gamma=0.002, eps_b=-0.5, com_offset=(0.0, 0.02, 0.05),
                                         gravity=(0.4, 0.0, -1.0))],
                         ids=["neutral", "vertical", "tilted"])
def test_fixed_axis_agrees_with_the_rotating_frame_model(A, loads):
    """Same trajectory as symswim.dynamics.integrate (its own DOPRI5) after R = R3(chi) Q^T."""
    Ma, cp, T = 0.015, 0.01, 300.0
    q0 = _unit_q([0.1, 0.2, -0.3, 0.9])
    f = MovingAxisField(AxisPath.fixed(), Ma=Ma, cos_psi=cp)
    r = simulate_moving_axis(A, f, t_end=T, q0=lab_orientation(q0, f), n_out=7, loads=loads,
                             rtol=1e-12, atol=1e-14)
    d = integrate(A, q0, Ma=Ma, cos_psi=cp, t_end=T, t_eval=r.t, rtol=1e-12, atol=1e-14,
                  loads=loads)
    assert r.success and d.success[0]
    assert np.max(np.abs(r.x - d.x[0])) < 1e-8 * max(1.0, np.abs(d.x[0]).max())
    assert np.max(np.abs(r.field_orientations() - _unit_q(d.q[0]))) < 1e-8
    assert np.abs(d.x[0]).max() > 0.05             # it did move


def _hand_written_turn(sw, Ma, cp, W, R0, T, ts):
    """Independent lab-frame model: R (9 states) and x, the field written out for a turn of
    the axis from e_z about e_x (F = Rx(W t), chi = Ma t)."""
    P = np.array(sw.P)
    C = np.array(sw.M12) @ hat(sw.magnetisation)
    sp = math.sqrt(1 - cp * cp)

    def rhs(t, y):
        R = y[3:].reshape(3, 3)
        c, s = math.cos(W * t), math.sin(W * t)
        b = np.array([sp * math.cos(Ma * t), sp * math.sin(Ma * t), cp])
        B = np.array([b[0], c * b[1] - s * b[2], s * b[1] + c * b[2]])
        Bb = R.T @ B
        return np.concatenate([R @ (C @ Bb), (R @ hat(P @ Bb)).ravel()])

    sol = solve_ivp(rhs, (0, T), np.concatenate([np.zeros(3), R0.ravel()]), method="RK45",
                    t_eval=ts, rtol=1e-11, atol=1e-13)
    return sol.y[:3].T, sol.y[3:].T.reshape(-1, 3, 3)


def test_turning_axis_agrees_with_an_independent_integration(A):
    Ma, cp, W, T = 0.026, 0.05, 0.004, 500.0
    f = MovingAxisField(AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=W, t_end=T),
                        Ma=Ma, cos_psi=cp)
    p0 = _unit_q([0.3, -0.1, 0.2, 0.9])
    r = simulate_moving_axis(A, f, t_end=T, q0=p0, n_out=11)
    x, R = _hand_written_turn(A, Ma, cp, W, quat_to_rot(p0), T, r.t)
    assert np.max(np.abs(r.x - x)) < 1e-8
    assert np.max(np.abs(quat_to_rot(r.q) - R)) < 1e-8


# -- protocol export and replay -------------------------------------------------------------
def _replay_error(sw, f, T, rate, p0):
    pr = to_protocol(f, PHYS, field_T=5e-3, t_end=T, sample_rate=rate, p0=p0)
    pb = play(pr, sw)               # q0 from the file's metadata
    tc = PHYS.scaling(5e-3).time
    te = np.minimum(pb.t_s / tc, T)
    te[-1] = T
    r = simulate_moving_axis(sw, f, t_end=T, q0=p0, t_eval=te)
    xm = r.x * PHYS.length
    return np.abs(pb.x_m - xm).max() / np.abs(xm).max()


def test_protocol_export_takes_the_rig_rate_and_samples_the_field():
    f = MovingAxisField(AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=0.002,
                                         t_end=100.0), Ma=0.026, cos_psi=0.1)
    rig = Rig(field_max=1e-2, frequency_max=100.0, sample_rate=250.0)
    p = to_protocol(f, PHYS, field_T=5e-3, t_end=100.0, rig=rig)
    tc = PHYS.scaling(5e-3).time
    assert np.allclose(np.diff(p.t)[:-1], 1 / 250.0) and p.t[-1] == pytest.approx(100 * tc)
    assert np.allclose(p.magnitude, 5e-3, rtol=1e-14)
    # the cone about the turned axis, by hand: B . n(t) = cos psi |B|
    for k in (0, p.t.size // 2, p.t.size - 1):
        W = 0.002 * p.t[k] / tc
        n = np.array([0.0, -math.sin(W), math.cos(W)])
        assert p.B[k] @ n == pytest.approx(0.1 * 5e-3, abs=1e-15)


def test_protocol_replay_of_a_fixed_axis_is_exact(A):
    sw = A.with_physical(PHYS)
    eq = solve(sw, Ma=0.026, cos_psi=0.0).stable[1]
    f = MovingAxisField(AxisPath.fixed(), Ma=0.026, cos_psi=0.0)
    assert _replay_error(sw, f, 300.0, 100.0, lab_orientation(eq.quaternion, f)) < 1e-7


@pytest.mark.parametrize("W, T, rates, largest", [(0.001, 600.0, (100.0, 200.0), 2e-6),
                                                  (0.0015, 1200.0, (200.0, 400.0), 2e-6)],
                         ids=["34deg", "103deg-past-the-pole"])
def test_protocol_replay_of_a_turning_axis_converges(A, W, T, rates, largest):
    """protocol.play interpolates each interval about its cone's axis (the circle through
    three consecutive samples): exact for a field rotating at a constant rate about any fixed
    axis, and for a turning axis the error falls fast with the sample interval (measured:
    1.0e-6, 7.3e-8 at 100, 200 Hz for a 34 degree turn; 1.9e-7, 1.7e-8 at 200, 400 Hz for
    103 degrees, the field passing 1.9 degrees from the lab's z axis; the former scheme,
    linear in polar angles about z, gave 6.4e-4, 1.6e-4 and 9.0e-4, 2.3e-4: second order)."""
    sw = A.with_physical(PHYS)
    eq = solve(sw, Ma=0.026, cos_psi=0.0).stable[1]
    f = MovingAxisField(AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=W, t_end=T),
                        Ma=0.026, cos_psi=0.0)
    p0 = lab_orientation(eq.quaternion, f)
    e1, e2 = (_replay_error(sw, f, T, r, p0) for r in rates)
    assert e1 < largest and e2 < 1e-7 and e1 / e2 > 3.5


def test_protocol_simulate_command_replays_a_turning_axis(A, tmp_path, capsys):
    """`symswim protocol simulate FILE SWIMMER --json` on the exported file ends where the
    model ends (to the replay's interpolation error, see the test above)."""
    sw = A.with_physical(PHYS)
    eq = solve(sw, Ma=0.026, cos_psi=0.0).stable[1]
    T = 600.0
    f = MovingAxisField(AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=0.001, t_end=T),
                        Ma=0.026, cos_psi=0.0)
    p0 = lab_orientation(eq.quaternion, f)
    path = to_protocol(f, PHYS, field_T=5e-3, t_end=T, sample_rate=200.0, p0=p0).save(
        tmp_path / "turn.csv")
    code = main(["protocol", "simulate", str(path), str(sw.save(tmp_path / "A.toml")),
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"]
    x = simulate_moving_axis(sw, f, t_end=T, q0=p0, n_out=2).x[-1] * PHYS.length
    assert np.linalg.norm(np.array(out["x_final_m"]) - x) < 3e-4 * np.linalg.norm(x)


# -- bad input ------------------------------------------------------------------------------
@pytest.mark.parametrize("make, match", [
    (lambda: AxisPath(t=[0, 1], axes=[[0, 0, 1], [0, 0, -1]]), "opposite"),
    (lambda: AxisPath(t=[1, 0], axes=[[0, 0, 1], [0, 1, 0]]), "increasing"),
    (lambda: AxisPath(t=[0, 1], axes=[[0, 0, 1]]), "K\\+1"),
    (lambda: AxisPath(t=[0], axes=[[0, 0, 0]]), "zero"),
    (lambda: AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 1], rate=0.1, t_end=1.0),
     "perpendicular"),
    (lambda: MovingAxisField(AxisPath.fixed(), Ma=-0.1, cos_psi=0.0), "Ma >= 0"),
    (lambda: MovingAxisField(AxisPath.fixed(), Ma=0.1, cos_psi=1.5), "cos psi"),
    (lambda: to_protocol(MovingAxisField(AxisPath.fixed(), Ma=0.01, cos_psi=0.0), PHYS,
                         field_T=5e-3, t_end=10.0, sample_rate=100.0, frequency_max=0.1),
     "rig"),
    (lambda: to_protocol(MovingAxisField(AxisPath.fixed(), Ma=0.01, cos_psi=0.0), PHYS,
                         field_T=5e-3, t_end=10.0,
                         rig=Rig(field_max=2e-3, frequency_max=100.0, sample_rate=1e3)),
     "exceeds the rig"),
    (lambda: to_protocol(MovingAxisField(AxisPath.fixed(), Ma=0.01, cos_psi=0.0), PHYS,
                         field_T=5e-3, t_end=10.0), "sample_rate"),
])
def test_bad_input_is_one_line(make, match):
    with pytest.raises(InputError, match=match) as exc:
        make()
    assert "\n" not in str(exc.value)


# -- turning ----------------------------------------------------------------------------------

MA_T, CP_T = 0.026, 0.0        # the brief's point for A's fast branch


@pytest.fixture(scope="module")
def fast(A):
    """A's fast stable branch at (0.026, 0): the stable equilibrium of largest v_ax."""
    return max(solve(A, Ma=MA_T, cos_psi=CP_T).stable, key=lambda e: e.v_ax)


@pytest.fixture(scope="module")
def problem(A, fast):
    return TurningProblem(A, fast)


def _qprod(p, q):
    """Hamilton product, scalar last (written out here, independent of the package)."""
    return np.concatenate([p[3] * q[:3] + q[3] * p[:3] + np.cross(p[:3], q[:3]),
                           [p[3] * q[3] - p[:3] @ q[:3]]])


def _turn_rhs(sw, Ma, cp, W):
    """The magnetic-frame quaternion ODE with the turn, written out again (numpy):
    dq/dt = 1/2 (u, 0) * q, u = Ma e3 - P B + W Q a_G(t)."""
    P = np.array(sw.P)
    b = np.array([math.sqrt(1 - cp * cp), 0.0, cp])

    def f(t, q):
        Q = quat_to_rot(q)
        aG = np.array([math.cos(Ma * t), -math.sin(Ma * t), 0.0])
        u = Ma * Q[:, 2] - P @ (Q @ b) + W * (Q @ aG)
        return 0.5 * _qprod(np.append(u, 0.0), q)
    return f


def test_linearisation_matrix_by_finite_differences(A, fast):
    """A = P [B]x - Ma [e3]x is the Jacobian of the ODE in delta (Q -> (I + [delta]x) Q*):
    the left rotation rate omega = 2 vec(dq q^-1) by central differences."""
    f = _turn_rhs(A, MA_T, CP_T, 0.0)
    h = 1e-6

    def omega(delta):
        e = np.append(delta / 2, 1.0)
        q = _qprod(e / np.linalg.norm(e), fast.quaternion)
        return 2 * _qprod(f(0.0, q), q * np.array([-1, -1, -1, 1.0]))[:3]

    J = np.column_stack([(omega(h * e) - omega(-h * e)) / (2 * h) for e in np.eye(3)])
    lt = linear_turning(A, fast)
    assert np.allclose(J, lt.A, atol=1e-8)
    assert np.allclose(np.sort_complex(np.linalg.eigvals(lt.A)),
                       np.sort_complex(fast.eigenvalues), atol=1e-10)


def test_period_map_at_rest_is_the_equilibrium(problem, fast):
    o = problem.orbit(0.0)
    assert o.success and _qdist(o.q0, fast.quaternion) < 1e-10
    # Floquet multipliers = exp(T eig(A)), T = 2 pi / Ma
    mu = np.sort_complex(np.exp(2 * math.pi / MA_T * fast.eigenvalues))
    assert np.allclose(np.sort_complex(o.multipliers), mu, atol=1e-7)
    assert np.allclose(o.velocity, [0, 0, fast.v_ax], atol=1e-12)


def _qdist(p, q):
    return min(np.linalg.norm(np.asarray(p) - q), np.linalg.norm(np.asarray(p) + q))


def test_orbit_is_a_periodic_solution_of_the_hand_written_ode(A, problem):
    W = 0.01
    o = problem.orbit(W)
    sol = solve_ivp(_turn_rhs(A, MA_T, CP_T, W), (0, 2 * math.pi / MA_T), o.q0, rtol=1e-11,
                    atol=1e-13)
    assert _qdist(sol.y[:, -1] / np.linalg.norm(sol.y[:, -1]), o.q0) < 1e-8
    assert _qdist(sol.y[:, sol.y.shape[1] // 2], o.q0) > 1e-3     # it does move in between


def test_linear_response_is_the_derivative_of_the_orbit(A, problem, fast):
    """lag and drift rates of the linear theory = finite differences of the periodic orbit;
    the speed changes only at O(W^2)."""
    lt = linear_turning(A, fast)
    h = 1e-5
    o = problem.orbit(h)
    assert o.lag / h == pytest.approx(lt.lag_rate, rel=1e-4)
    assert o.drift / h == pytest.approx(lt.drift_rate, rel=1e-4)
    assert abs(o.speed - fast.v_ax) < 1e-3 * fast.v_ax
    o2 = problem.orbit(2e-3)
    loss1, loss2 = fast.v_ax - o.speed, fast.v_ax - o2.speed
    assert loss2 / loss1 == pytest.approx((2e-3 / h) ** 2, rel=0.05)


def test_full_model_settles_on_the_orbit_at_a_moderate_rate(A, problem, fast):
    """The full lab-frame model (started on the equilibrium, the turn switched on) settles on
    the orbit: same lag, drift and speed over the last period."""
    W = 0.005
    o = problem.orbit(W)
    s = simulate_turn(A, fast, W, periods=8, reference=o)
    assert s.success and s.distance[-1] < 1e-5
    assert s.lag == pytest.approx(o.lag, abs=1e-5)
    assert s.drift == pytest.approx(o.drift, abs=1e-5)
    assert s.speed == pytest.approx(o.speed, rel=1e-5)


def test_turning_limit_of_the_fast_branch(A, fast, fast_limit):
    """The fold of the period map bounds W (reference: W_max = 0.032608, measured with
    tol = 1e-3 in bench/bench_navigation.py); the largest multiplier nears 1 there."""
    lim = fast_limit
    assert lim.success and lim.kind == "fold"
    assert lim.W_bracket[0] < 0.032608 < lim.W_bracket[1] * 1.0001
    assert np.abs(lim.orbits[-1].multipliers[0]) > 0.9
    # beyond the bracket no orbit continues the branch
    prob = TurningProblem(A, fast)
    far = prob.orbit(1.2 * lim.W_max, q_guess=lim.orbits[-1].q0, max_iter=8)
    assert not far.stable or _qdist(far.q0, lim.orbits[-1].q0) > 0.1


@pytest.mark.slow
def test_full_model_just_below_and_well_above_the_limit(A, fast):
    """Ramped over 25 field periods to 0.97 W_max the swimmer settles on the orbit (lag as
    the orbit's); at 2 W_max it leaves the branch (no settled state near the orbit)."""
    lim = turning_limit(A, fast, tol=1e-3)
    W = 0.97 * lim.W_max
    o = TurningProblem(A, fast).orbit(W, q_guess=lim.orbit_near(W).q0)
    s = simulate_turn(A, fast, W, periods=45, ramp=25, reference=o)
    assert s.distance[-1] < 5e-3 and s.lag == pytest.approx(o.lag, abs=0.02)
    far = simulate_turn(A, fast, 2 * lim.W_max, periods=30)
    assert np.min(far.distance[10:]) > 0.3


@pytest.fixture(scope="module")
def fast_limit(A, fast):
    return turning_limit(A, fast, tol=0.02)


def test_rate_for_small_deflection_is_the_linear_one(A, fast, fast_limit, problem):
    """For a small angle the rate is angle / |(lag_rate, drift_rate)| (linear theory)."""
    ang = math.radians(1.0)
    W = rate_for_deflection(fast_limit, problem, ang, tol=1e-4)
    lt = fast_limit.linear
    assert W == pytest.approx(ang / math.hypot(lt.lag_rate, lt.drift_rate), rel=2e-3)
    assert deflection(problem.orbit(W)) == pytest.approx(ang, rel=2e-3)


@pytest.mark.parametrize("make, match", [
    (lambda A, eq: TurningProblem(A, solve(A, Ma=MA_T, cos_psi=CP_T).equilibria[2]), "stable"),
    (lambda A, eq: turning_limit(A, eq, tol=0.0), "tol"),
    (lambda A, eq: TurningProblem(A, eq).orbit(float("nan")), "finite"),
    (lambda A, eq: simulate_turn(A, eq, 0.01, periods=2, ramp=3), "ramp"),
])
def test_turning_bad_input_is_one_line(A, fast, make, match):
    with pytest.raises(InputError, match=match) as exc:
        make(A, fast)
    assert "\n" not in str(exc.value)

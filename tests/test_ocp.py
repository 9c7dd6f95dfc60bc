"""The optimal-control layer :mod:`symswim.ocp` (issue 26 item 1): collocation coefficients,
the element function, the variable layout and the builder, each checked against something
independent of it (Lagrange polynomials built here, closed-form optimal controls, exact
solutions of linear ODEs)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from symswim import InputError
from symswim.ocp import Layout, OCPBuilder, Phase, collocation, element_function


def _lagrange(tau):
    """``C[r, j] = l_r'(tau_j)`` for ``j = 1..d`` and ``D[r] = l_r(1)`` from numpy
    polynomials (independent of CasADi)."""
    d = len(tau) - 1
    C, D, B = np.zeros((d + 1, d)), np.zeros(d + 1), np.zeros(d + 1)
    for r in range(d + 1):
        basis = np.poly1d([1.0])
        for k in range(d + 1):
            if k != r:
                basis *= np.poly1d([1.0, -tau[k]]) / (tau[r] - tau[k])
        D[r] = basis(1.0)
        C[r] = np.polyder(basis)(tau[1:])
        B[r] = np.polyint(basis)(1.0)
    return C, D, B[1:]


@pytest.mark.parametrize("scheme", ["radau", "legendre"])
@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_coefficients_are_the_lagrange_basis(scheme, degree):
    c = collocation(degree, scheme)
    C, D, B = _lagrange(c.tau)
    assert np.allclose(c.C, C, atol=1e-10) and np.allclose(c.D, D, atol=1e-12)
    assert np.allclose(c.B, B, atol=1e-12)
    if scheme == "radau":
        assert c.tau[-1] == pytest.approx(1.0)


def test_bad_collocation_input():
    with pytest.raises(InputError, match="degree"):
        collocation(0)
    with pytest.raises(InputError, match="scheme"):
        collocation(3, "lobatto")


def _integrate_linear(lam, h, n, degree, scheme="radau", scale=None):
    """``x' = lam x`` from 1 over ``n`` elements of length ``h``: solve the element residuals
    (linear in the states) with a CasADi root finder."""
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    f = ca.Function("f", [x, u], [u * x])
    c = collocation(degree, scheme)
    el = element_function(f, c, nx=1, nu=1, scale=scale)
    z = 1.0 if scale is None else 1.0 / scale[0]
    for _ in range(n):
        Zc = ca.SX.sym("Zc", 1, degree)
        Zn = ca.SX.sym("Zn")
        res = el(ca.horzcat(z, Zc), Zn, h, lam)
        rf = ca.rootfinder("rf", "newton", ca.Function("g", [ca.vertcat(Zc.T, Zn)], [res]))
        z = float(np.asarray(rf(np.zeros(degree + 1)))[-1, 0])
    return z if scale is None else z * scale[0]


@pytest.mark.parametrize("degree,order", [(2, 3), (3, 5)])
def test_element_has_the_radau_order(degree, order):
    # Radau IIA with d points: global order 2d - 1 (Hairer & Wanner, Table IV.5.x)
    errs = [abs(_integrate_linear(-1.0, 1.0 / n, n, degree) - math.exp(-1.0))
            for n in (4, 8)]
    assert math.log2(errs[0] / errs[1]) == pytest.approx(order, abs=0.3)


def test_scaled_states_give_the_same_trajectory():
    a = _integrate_linear(-0.7, 0.25, 4, 3)
    b = _integrate_linear(-0.7, 0.25, 4, 3, scale=[1e-3])
    assert b == pytest.approx(a, rel=1e-12)


def test_layout_blocks_round_trip():
    L = Layout().with_block("a", 2).with_block("M", 3, 4)
    M = np.arange(12.0).reshape(3, 4)
    w = L.pack({"a": [1.0, 2.0], "M": M})
    assert np.array_equal(L.get(w, "M"), M) and L.get(w, "a").tolist() == [1.0, 2.0]
    assert w[2:5].tolist() == M[:, 0].tolist()   # column-major
    with pytest.raises(InputError):
        L.with_block("a", 1)


def _double_integrator(N=10, **phase):
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    return ca.Function("f", [x, u], [ca.vertcat(x[1], u)]), Phase(N=N, **phase)


def _min_time(builder, target=(1.0, 0.0)):
    s = builder.systems[0]
    builder.add_constraint(s.final - ca.DM(target), 0.0, 0.0)
    builder.minimise(builder.duration())
    ocp = builder.build()
    lbw, ubw = ocp.bounds(x0=[[0.0, 0.0]])
    return ocp, ocp.solve(ocp.guess(durations=np.full(ocp.layout["durations"].rows, 3.0)
                                    / ocp.layout["durations"].rows),
                          lbw=lbw, ubw=ubw)


@pytest.mark.parametrize("symbolic", ["MX", "SX", "expand"])
def test_minimum_time_double_integrator_is_bang_bang(symbolic):
    # rest to rest over distance 1 with |u| <= 1: u = +1 then -1, T = 2 (switch at T/2, a
    # node of an even uniform mesh, so the discrete optimum is exact)
    f, ph = _double_integrator(N=10, bounds=(0.1, 10.0))
    b = OCPBuilder([ph], nu=1, u_bounds=([-1.0], [1.0]), symbolic=symbolic)
    b.add_system(f, nx=2)
    ocp, sol = _min_time(b)
    assert sol.success, sol.message
    assert float(ocp.layout.get(sol.w, "durations")[0]) == pytest.approx(2.0, abs=1e-7)
    u = ocp.layout.get(sol.w, "u0")   # (N,) for one component
    assert np.allclose(u[:5], 1.0, atol=1e-6) and np.allclose(u[5:], -1.0, atol=1e-6)


def test_free_intervals_and_control_scale():
    # one duration per interval and the control stored as u / 2: the same optimum
    f, ph = _double_integrator(N=4, free_intervals=True, bounds=(0.0, 5.0))
    b = OCPBuilder([ph], nu=1, u_bounds=([-0.5], [0.5]), u_scale=[2.0])
    b.add_system(f, nx=2)
    ocp, sol = _min_time(b)
    assert sol.success, sol.message
    assert float(np.sum(ocp.layout.get(sol.w, "durations"))) == pytest.approx(2.0, abs=1e-6)


def test_hold_phase_and_two_systems_share_the_control():
    # phase 0 free, phase 1 a hold at u = 0 of length 1 (coasting): x1' = v1, v1' = u and
    # x2' = v2, v2' = u / 2 from rest; require x1(end) = 1 and free v1 at the end
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    f2 = ca.Function("f2", [x, u], [ca.vertcat(x[1], 0.5 * u)])
    f, ph = _double_integrator(N=6, bounds=(0.1, 10.0))
    b = OCPBuilder([ph, Phase(N=3, duration=1.0, hold=(0.0,))], nu=1,
                   u_bounds=([-1.0], [1.0]))
    s1 = b.add_system(f, nx=2)
    b.add_system(f2, nx=2)   # the second system: its states are read from the layout
    b.add_constraint(s1.final[0] - 1.0, 0.0, 0.0)
    b.minimise(b.duration(0))
    ocp = b.build()
    lbw, ubw = ocp.bounds(x0=[[0.0, 0.0], [0.0, 0.0]])
    sol = ocp.solve(ocp.guess(durations=[1.0], u=[np.ones(6)]), lbw=lbw, ubw=ubw)
    assert sol.success, sol.message
    # u = 1 for T: x = T^2/2 + T * 1 (coasting 1) = 1 -> T = sqrt(3) - 1
    T = float(ocp.layout.get(sol.w, "durations")[0])
    assert T == pytest.approx(math.sqrt(3.0) - 1.0, abs=1e-7)
    X2 = ocp.layout.get(sol.w, "x1")
    assert X2[0, -1] == pytest.approx(0.5, abs=1e-7)   # half the acceleration: half of x1
    t = ocp.times([T, 1.0])
    assert t[-1] == pytest.approx(T + 1.0) and t.size == X2.shape[1]


def test_path_constraint_is_kept_at_every_node():
    f, ph = _double_integrator(N=20, bounds=(0.1, 10.0))
    b = OCPBuilder([ph], nu=1, u_bounds=([-1.0], [1.0]))
    b.add_system(f, nx=2)
    x = ca.SX.sym("x", 2)
    b.add_path_constraint(ca.Function("v", [x], [x[1]]), -np.inf, 0.5)
    ocp, sol = _min_time(b)
    assert sol.success
    v = ocp.layout.get(sol.w, "x0")[1, ::ocp.colloc.n_points]
    assert np.max(v) <= 0.5 + 1e-7
    # exact answer with v <= 0.5: T = 0.5 + 1 / 0.5 = 2.5; the uniform mesh of 20 intervals
    # resolves the switching times 0.5 and 2.0 exactly
    assert float(ocp.layout.get(sol.w, "durations")[0]) == pytest.approx(2.5, abs=1e-6)


def test_parameters_and_a_fixed_duration_scale():
    # duration = Tref * D with Tref a parameter: solving for D at two Tref gives the same T
    f, ph = _double_integrator(N=10, scale="Tref", bounds=(0.01, 100.0))
    b = OCPBuilder([ph], nu=1, u_bounds=([-1.0], [1.0]), parameters={"Tref": 1})
    s = b.add_system(f, nx=2)
    b.add_constraint(s.final - ca.DM([1.0, 0.0]), 0.0, 0.0)
    b.minimise(b.variable("durations")[0])
    ocp = b.build()
    lbw, ubw = ocp.bounds(x0=[[0.0, 0.0]])
    for Tref in (1.0, 4.0):
        sol = ocp.solve(ocp.guess(durations=[3.0 / Tref]), lbw=lbw, ubw=ubw, p=[Tref])
        assert Tref * float(sol.w[0]) == pytest.approx(2.0, abs=1e-7)


def test_bad_builder_input():
    f, ph = _double_integrator()
    with pytest.raises(InputError, match="u_bounds"):
        OCPBuilder([ph], nu=1, u_bounds=([1.0], [-1.0]))
    with pytest.raises(InputError, match="symbolic"):
        OCPBuilder([ph], nu=1, u_bounds=([0.0], [1.0]), symbolic="sx")
    with pytest.raises(InputError, match="hold"):
        OCPBuilder([Phase(N=2, duration=1.0, hold=(0.0, 1.0))], nu=1,
                   u_bounds=([0.0], [1.0]))
    with pytest.raises(InputError, match="system"):
        OCPBuilder([ph], nu=1, u_bounds=([0.0], [1.0])).build()
    with pytest.raises(InputError, match="integer"):
        Phase(N=0)
    with pytest.raises(InputError, match="free intervals"):
        Phase(N=2, duration=1.0, free_intervals=True)


def test_chained_controls_give_the_same_optimum():
    # per-element copies of (u, h), chained within each interval: the same bang-bang optimum
    # with 3 elements per interval and free interval durations
    f, ph = _double_integrator(N=4, substeps=3, free_intervals=True, bounds=(0.0, 5.0),
                               chain=True)
    b = OCPBuilder([ph], nu=1, u_bounds=([-1.0], [1.0]))
    b.add_system(f, nx=2)
    ocp, sol = _min_time(b)
    assert sol.success, sol.message
    assert float(np.sum(ocp.layout.get(sol.w, "durations"))) == pytest.approx(2.0, abs=1e-6)
    c = ocp.layout.get(sol.w, "c0")
    assert c.shape == (2, 12) and np.allclose(c[1], np.repeat(
        ocp.layout.get(sol.w, "durations") / 3, 3), atol=1e-9)


def test_unit_vector_control_reaches_a_point_in_minimum_time():
    # x' = n with |n| = 1 (a unit-vector control, as the field's axis of the navigation
    # planner): the fastest way from 0 to (1, 1) is the straight line, T = sqrt(2)
    x, n = ca.SX.sym("x", 2), ca.SX.sym("n", 2)
    f = ca.Function("f", [x, n], [n])
    b = OCPBuilder([Phase(N=5, bounds=(0.1, 10.0))], nu=2, u_bounds=([-1.0, -1.0], [1.0, 1.0]))
    s = b.add_system(f, nx=2)
    b.add_control_constraint(ca.Function("norm2", [n], [ca.sumsqr(n)]), 1.0, 1.0)
    b.add_constraint(s.final - ca.DM([1.0, 1.0]), 0.0, 0.0)
    b.minimise(b.duration())
    ocp = b.build()
    lbw, ubw = ocp.bounds(x0=[[0.0, 0.0]])
    sol = ocp.solve(ocp.guess(durations=[2.0], u=[np.tile([1.0, 0.0], (5, 1))]), lbw=lbw,
                    ubw=ubw)
    assert sol.success, sol.message
    assert float(sol.w[0]) == pytest.approx(math.sqrt(2.0), abs=1e-7)
    U = ocp.layout.get(sol.w, "u0")
    assert np.allclose(U, 1.0 / math.sqrt(2.0), atol=1e-6)


def test_final_state_bounded_through_state_slice():
    # the target as bounds on the end state's variables (as the group steering does) instead
    # of a constraint: the same bang-bang optimum T = 2
    f, ph = _double_integrator(N=10, bounds=(0.1, 10.0))
    b = OCPBuilder([ph], nu=1, u_bounds=([-1.0], [1.0]))
    b.add_system(f, nx=2)
    b.minimise(b.duration())
    ocp = b.build()
    lbw, ubw = ocp.bounds(x0=[[0.0, 0.0]])
    end = ocp.state_slice(0)
    lbw[end] = ubw[end] = [1.0, 0.0]
    sol = ocp.solve(ocp.guess(durations=[3.0]), lbw=lbw, ubw=ubw)
    assert sol.success and float(sol.w[0]) == pytest.approx(2.0, abs=1e-7)
    assert ocp.state_slice(0, 0).start == ocp.layout["x0"].start


def test_transition_ocp_layout_is_the_builders():
    # TransitionOCP's OCPLayout (pack/unpack, used by the MPC's warm starts) names the same
    # places of w as the builder's layout: durations, the controls (Ma block, then psi), each
    # scenario's states
    from symswim import load_swimmer
    from symswim.transition import transition_problem

    ocp = transition_problem(load_swimmer("A"), Ma=0.015, cos_psi=0.01, N=6).build()
    L, B = ocp.layout, ocp.ocp.layout
    assert B.names == ("durations", "u0", "x0") and B.n_w == L.n_w
    assert B["x0"].slice == L.z_slice(0) and B["u0"].slice == slice(1, 1 + 2 * L.N)
    t = ocp.ocp.times([2.0, L.settle])
    assert np.allclose(t, L.times(2.0), rtol=0, atol=1e-9)


def test_state_jump_at_a_phase_boundary_closed_form():
    # x' = u on two phases of duration 1, a jump J at their boundary (a variable), x(0) = 0,
    # x(end) = X; minimise int u^2 dt + J^2. With u constant a on both phases, 2 a + J = X
    # and the Lagrange conditions 4 a = 2 lambda, 2 J = lambda give a = J = X / 3. Radau
    # collocation is exact for x' = u; states scaled by 2 (the jump enters as J / 2).
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    f = ca.Function("f", [x, u], [u])
    b = OCPBuilder([Phase(N=2, duration=1.0), Phase(N=2, duration=1.0)], nu=1,
                   u_bounds=([-5.0], [5.0]))
    J = b.add_variable("J", 1)
    s = b.add_system(f, nx=1, scale=[2.0], jumps={0: J})
    rows = b.add_constraint(s.final - 3.0, 0.0, 0.0)
    b.minimise(0.5 * ca.sumsqr(b.controls(0)) + 0.5 * ca.sumsqr(b.controls(1)) + J ** 2)
    ocp = b.build()
    assert ocp.layout["x0"].cols == b.n_points + 1 and s.phase_starts == (0, 9)
    assert s.phase_ends == (8, 17) and rows == slice(ocp.lbg.size - 1, ocp.lbg.size)
    lbw, ubw = ocp.bounds(x0=[[0.0]])
    sol = ocp.solve(ocp.guess(), lbw=lbw, ubw=ubw)
    X = 2.0 * ocp.layout.get(sol.w, "x0")
    assert sol.success and float(ocp.layout.get(sol.w, "J")[0]) == pytest.approx(1.0, abs=1e-8)
    assert np.allclose(ocp.layout.get(sol.w, "u0"), 1.0, atol=1e-8)
    assert X[0, 8] == pytest.approx(1.0, abs=1e-8) and X[0, 9] == pytest.approx(2.0, abs=1e-8)
    assert abs(sol.g[rows][0]) < 1e-9
    # the same OCP with the terminal rows' bounds set for this solve: X = 6, a = J = 2
    lbg, ubg = ocp.lbg.copy(), ocp.ubg.copy()
    lbg[rows] = ubg[rows] = 3.0
    sol = ocp.solve(ocp.guess(), lbw=lbw, ubw=ubw, lbg=lbg, ubg=ubg)
    assert float(ocp.layout.get(sol.w, "J")[0]) == pytest.approx(2.0, abs=1e-8)
    assert np.allclose(ocp.layout.get(sol.w, "u1"), 2.0, atol=1e-8)
    assert sol.g[rows][0] == pytest.approx(3.0, abs=1e-8)
    with pytest.raises(InputError, match="jumps are at the end of phases"):
        b2 = OCPBuilder([Phase(N=1, duration=1.0)], nu=1, u_bounds=([-1.0], [1.0]))
        b2.add_system(f, nx=1, jumps={0: 1.0})


def test_chain_h_max_and_bound_final():
    # x' = u, |u| <= 1, two free chained intervals of two elements each, every interval at
    # most h_max = 0.3: the largest x(T) is 2 * 0.3 = 0.6 (u = 1, both intervals at h_max);
    # then the final state bounded to [0.2, 0.25] by bound_final (states scaled by 4):
    # minimum time T = 0.2
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    f = ca.Function("f", [x, u], [u])
    ph = Phase(N=2, substeps=2, free_intervals=True, bounds=(0.0, 10.0), chain=True, h_max=0.3)
    b = OCPBuilder([ph], nu=1, u_bounds=([-1.0], [1.0]))
    s = b.add_system(f, nx=1, scale=[4.0])
    b.minimise(-s.final[0])
    ocp = b.build()
    lbw, ubw = ocp.bounds(x0=[[0.0]])
    sol = ocp.solve(ocp.guess(durations=[0.1, 0.1]), lbw=lbw, ubw=ubw)
    assert sol.success and -sol.f == pytest.approx(0.6, abs=1e-6)
    assert np.all(ocp.layout.get(sol.w, "c0")[1] <= 0.15 + 1e-7)  # Ipopt relaxes by 1e-8
    b = OCPBuilder([ph], nu=1, u_bounds=([-1.0], [1.0]))
    b.add_system(f, nx=1, scale=[4.0])
    b.minimise(b.duration())
    ocp = b.build()
    lbw, ubw = ocp.bounds(x0=[[0.0]])
    ocp.bound_final(lbw, ubw, system=0, component=0, lo=0.2, hi=0.25)
    assert (lbw[-1], ubw[-1]) == (0.05, 0.0625)
    sol = ocp.solve(ocp.guess(durations=[0.1, 0.1]), lbw=lbw, ubw=ubw)
    assert sol.success and sol.f == pytest.approx(0.2, abs=1e-6)
    with pytest.raises(InputError, match="h_max needs a chain phase"):
        Phase(N=2, h_max=1.0)

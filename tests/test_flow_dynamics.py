"""Issue 29 items 2, 3, 5: magnetic swimmers in a background flow (symswim.fluid.flows and
symswim.fluid.channel through symswim.environment), the rotating chamber's shifted Mason number,
plane and pipe Poiseuille flow, the upstream limit and the CLI's --flow."""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

from symswim import load_swimmer, solve
from symswim.cli import main
from symswim.environment import Environment
from symswim.errors import InputError
from symswim.fluid.channel import (
    equilibria_in_flow,
    flow_response,
    rotating_chamber,
    upstream_limit,
)
from symswim.fluid.flows import (
    channel_flow,
    parse_flow,
    pipe_flow,
    simple_shear,
    swimmer_size,
    with_strain,
)
from symswim.fluid.jeffery import rotation_coupling_reference
from symswim.hydro import StrainCouplings, resistance
from symswim.linalg import hat, quat_to_rot
from symswim.navigation.field import AxisPath, MovingAxisField
from symswim.navigation.model import lab_orientation, simulate_moving_axis
from symswim.shapes import Helix

#: Swimmer A's helix (A.toml's [geometry], the appendix A geometry)
A_HELIX = dict(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343)
RNG = np.random.default_rng(29)


def _couplings(matrix):
    from types import MappingProxyType

    return StrainCouplings(success=True, message="", matrix=np.asarray(matrix, float),
                           error_estimate=0.0, errors=MappingProxyType({}),
                           reference_point=np.zeros(3), size=math.nan, levels=())


def _rotation():
    q = RNG.normal(size=4)
    return quat_to_rot(q / np.linalg.norm(q))


@pytest.fixture(scope="module")
def A():
    return load_swimmer("A")


@pytest.fixture(scope="module")
def A_strain(A):
    """Swimmer A with the BEM strain couplings of its helix (a coarse mesh, 266 panels)."""
    return with_strain(A, resistance(Helix(**A_HELIX), panels=300, strain=True).strain)


@pytest.fixture(scope="module")
def A_zero(A):
    """Swimmer A with zero strain couplings: the sphere-like limit."""
    return with_strain(A, _couplings(np.zeros((6, 5))))


# -- the flow objects ------------------------------------------------------------------------------
@pytest.mark.parametrize("flow", [pipe_flow(0.3, 5.0, direction=(1.0, 2.0, 0.5)),
                                  channel_flow(0.2, 4.0, direction=(0, 0, 1), gradient=(0, 1, 0),
                                               centre=(0.5, -0.3, 2.0))])
def test_poiseuille_local_flow_is_the_exact_gradient(flow):
    """Velocity, rotation and strain at x against central differences of u(x) (exact for a
    quadratic profile) and the closed form of the mean (pipe 2 MEAN, channel 3/2 MEAN peak)."""
    x = np.array([1.2, -0.7, 0.4])
    U, Om, E = flow.local(x)
    h = 1e-4
    L = np.column_stack([(flow.velocity(x + h * e) - flow.velocity(x - h * e)) / (2 * h)
                         for e in np.eye(3)])
    assert np.allclose(U, flow.velocity(x))
    assert np.allclose(E, 0.5 * (L + L.T), atol=1e-9)
    assert np.allclose(hat(Om), 0.5 * (L - L.T), atol=1e-9)
    assert abs(np.trace(L)) < 1e-9          # incompressible
    assert np.linalg.norm(flow.velocity(flow.centre)) == pytest.approx(flow.peak)


def test_pipe_mean_is_the_cross_section_average():
    """The mean of 2 MEAN (1 - r^2/a^2) over the disc (a midpoint rule in r) is MEAN."""
    p = pipe_flow(0.7, 3.0)
    r = (np.arange(4000) + 0.5) * 3.0 / 4000
    u = np.array([p.velocity([ri, 0.0, 0.0])[2] for ri in r])
    assert np.sum(u * 2 * np.pi * r) * (3.0 / 4000) / (np.pi * 9.0) == pytest.approx(0.7, 1e-6)


@pytest.mark.parametrize("spec", ["shear:0.3", "uniform:1,-2,0.5", "rotation:0.2",
                                  "pipe:0.4,6", "channel:0.4,6"])
def test_lab_velocity_takes_casadi_columns(spec):
    flow = parse_flow(spec)
    x = np.array([0.3, -1.1, 2.0])
    for sym in (ca.MX, ca.SX):
        s = sym.sym("x", 3)
        f = ca.Function("u", [s], [flow.lab_velocity(s)])
        assert np.allclose(np.asarray(f(x)).ravel(), flow.lab_velocity(x), atol=1e-14)


def test_parse_flow_units_and_directions():
    from symswim.swimmer import Scaling

    sc = Scaling(length=2e-6, viscosity=1e-3, moment=1e-13, field=5e-3)
    p = parse_flow("pipe:100um/s,50um", scale=sc)
    assert p.mean == pytest.approx(1e-4 / sc.velocity) and p.width == pytest.approx(25.0)
    assert parse_flow("shear:10/s", scale=sc).E[0, 1] == pytest.approx(5.0 * sc.time)
    assert parse_flow("rotation:1Hz", scale=sc).Omega[2] == pytest.approx(2 * np.pi * sc.time)
    assert parse_flow("channel:1,3", direction=(1, 0, 0), gradient=(0, 0, 1)).gradient[2] == 1
    with pytest.raises(InputError, match="unit strings need the swimmer's"):
        parse_flow("pipe:1mm/s,50um")


# -- the environment with a flow -------------------------------------------------------------------
@pytest.mark.parametrize("spec", ["uniform:0,0,0", "shear:0", "rotation:0", "pipe:0,20",
                                  "channel:0,20"])
def test_a_flow_at_rest_is_the_free_model(A, spec):
    """A flow of zero rate adds exactly nothing (body rates and a trajectory)."""
    free, env = Environment(A), Environment(A, flow=parse_flow(spec))
    for _ in range(3):
        R, B = _rotation(), RNG.normal(size=3)
        a, b = free.body_rates(R, B), env.body_rates(R, B, x=RNG.normal(size=3))
        assert np.array_equal(a.omega, b.omega) and np.array_equal(a.v, b.v)
    field = MovingAxisField(AxisPath.fixed(), Ma=0.015, cos_psi=0.01)
    r0 = simulate_moving_axis(A, field, t_end=200.0, n_out=5)
    r1 = simulate_moving_axis(A, field, t_end=200.0, n_out=5, flow=parse_flow(spec))
    assert np.array_equal(r0.x, r1.x) and np.array_equal(r0.q, r1.q)


def test_a_body_without_strain_coupling_turns_at_half_the_vorticity(A, A_zero):
    """Zero couplings (a sphere's): omega - P B_b = R^T Omega (half the vorticity), v - C B_b
    = R^T u(x), for a random pose in a shear turned in space."""
    f = simple_shear(0.7, flow=(1.0, 1.0, 0.0), gradient=(0.0, 0.0, 1.0))
    free, env = Environment(A), Environment(A_zero, flow=f)
    R, B, x = _rotation(), RNG.normal(size=3), RNG.normal(size=3)
    a, b = free.body_rates(R, B), env.body_rates(R, B, x=x)
    L = f.E + hat(f.Omega)
    vorticity = np.array([L[2, 1] - L[1, 2], L[0, 2] - L[2, 0], L[1, 0] - L[0, 1]])
    assert np.allclose(b.omega - a.omega, R.T @ vorticity / 2, atol=1e-15)
    assert np.allclose(b.v - a.v, R.T @ f.velocity(x), atol=1e-15)


def test_the_strain_enters_through_the_couplings(A):
    """Couplings of a body of revolution (Bretherton's B about body z): omega - Omega =
    B p x (E p) with p = R e_z (Jeffery's equation), against the closed form."""
    B = 0.6
    H = B * rotation_coupling_reference()
    sw = with_strain(A, _couplings(np.vstack([np.zeros((3, 5)), H])))
    f = simple_shear(1.3)
    env, free = Environment(sw, flow=f), Environment(A)
    R, Bl, x = _rotation(), RNG.normal(size=3), RNG.normal(size=3)
    dw = R @ (env.body_rates(R, Bl, x=x).omega - free.body_rates(R, Bl).omega)
    p = R[:, 2]
    assert np.allclose(dw, f.Omega + B * np.cross(p, f.E @ p), atol=1e-14)


def test_a_strain_without_couplings_is_refused_naming_hydro_strain(A):
    for spec in ("shear:1", "pipe:1,20", "channel:1,20"):
        with pytest.raises(InputError, match="hydro ... --strain"):
            Environment(A, flow=parse_flow(spec))
    Environment(A, flow=parse_flow("rotation:1"))     # no strain: no couplings needed
    Environment(A, flow=parse_flow("uniform:1,0,0"))


def test_a_channel_narrower_than_the_swimmer_is_refused(A_strain):
    b = swimmer_size(A_strain)
    assert 1.5 < b < 1.7      # the helix: 1.04 l across its axis, 1.37 l along it, by hand
    with pytest.raises(InputError, match="not larger than the swimmer's half-size"):
        parse_flow(f"pipe:0.1,{0.9 * b}").bind(A_strain)
    bound = parse_flow("channel:0.1,20").bind(A_strain)
    assert bound.linearisation_error == pytest.approx((b / 20) ** 2)
    with pytest.raises(InputError, match="crosses its wall"):
        bound.check_position([19.0, 0.0, 0.0])


# -- the rotating chamber --------------------------------------------------------------------------
def test_rotating_chamber_holds_the_equilibrium_at_the_shifted_mason_number(A):
    """In a fluid turning at RATE about the field's axis the field turns at Ma - RATE relative to
    the fluid: started at the stable equilibrium of solve(Ma - RATE), the full lab-frame
    simulation keeps its field orientation and swims at its v_ax (the chart's answer)."""
    Ma, cp, rate = 0.02, 0.01, 0.005
    shift = rotating_chamber(Ma, cp, rate)
    assert shift.Ma == pytest.approx(0.015) and shift.axis_sign == 1
    eq = max(solve(A, Ma=shift.Ma, cos_psi=shift.cos_psi).stable, key=lambda e: e.v_ax)
    field = MovingAxisField(AxisPath.fixed(), Ma=Ma, cos_psi=cp)
    run = simulate_moving_axis(A, field, t_end=800.0, n_out=9, flow=parse_flow(f"rotation:{rate}"),
                               q0=lab_orientation(eq.quaternion, field))
    Q = run.field_orientations()
    assert np.abs(np.abs(Q @ eq.quaternion) - 1).max() < 1e-8
    assert (run.x[-1, 2] - run.x[0, 2]) / 800.0 == pytest.approx(eq.v_ax, rel=1e-7)
    # without the chamber's rotation the same start is no equilibrium
    plain = simulate_moving_axis(A, field, t_end=800.0, n_out=9,
                                 q0=lab_orientation(eq.quaternion, field))
    assert np.abs(np.abs(plain.field_orientations() @ eq.quaternion) - 1).max() > 1e-3


def test_a_chamber_outrunning_the_field_swims_along_minus_z(A):
    """RATE > Ma: the field turns backwards in the fluid's frame; the equilibria are those of
    (|Ma - RATE|, -cos psi) about -e_z: the settled lab velocity is -v_ax of one of them."""
    Ma, cp, rate = 0.005, 0.1, 0.02
    shift = rotating_chamber(Ma, cp, rate)
    assert (shift.Ma, shift.cos_psi, shift.axis_sign) == (pytest.approx(0.015), -0.1, -1)
    speeds = [e.v_ax for e in solve(A, Ma=shift.Ma, cos_psi=shift.cos_psi).stable]
    field = MovingAxisField(AxisPath.fixed(), Ma=Ma, cos_psi=cp)
    run = simulate_moving_axis(A, field, t_end=6000.0, n_out=601,
                               flow=parse_flow(f"rotation:{rate}"), rtol=1e-9, atol=1e-11)
    period = 2 * np.pi / shift.Ma
    i = np.searchsorted(run.t, run.t[-1] - 4 * period)
    vz = (run.x[-1, 2] - run.x[i, 2]) / (run.t[-1] - run.t[i])
    assert min(abs(vz + v) for v in speeds) < 1e-3 * max(abs(v) for v in speeds)


def test_a_heavy_swimmer_in_a_rotating_chamber_keeps_its_loaded_equilibrium(A):
    """Vertical gravity is unchanged by the chamber's rotation about the axis: the loaded
    equilibria at the shifted driving (solve_loaded) hold in the full lab-frame simulation with
    the flow and the loads, and the lab velocity is their v_ax (sedimentation included); where
    the fluid outruns the field, gravity is reversed in the fluid's (turned-over) frame."""
    from symswim.loads import Loads, solve_loaded

    loads = Loads(gamma=0.01, eps_b=1.0)
    Ma, cp, rate = 0.02, 0.01, 0.005
    r = equilibria_in_flow(A, parse_flow(f"rotation:{rate}"), Ma=Ma, cos_psi=cp, loads=loads)
    ref = solve_loaded(A, Ma=0.015, cos_psi=cp, loads=loads)
    assert [e.v_ax for e in r.equilibria] == pytest.approx([e.v_ax for e in ref], rel=1e-9)
    eq = max(r.equilibria.stable, key=lambda e: e.v_ax)
    field = MovingAxisField(AxisPath.fixed(), Ma=Ma, cos_psi=cp)
    run = simulate_moving_axis(A, field, t_end=800.0, n_out=9, loads=loads,
                               flow=parse_flow(f"rotation:{rate}"),
                               q0=lab_orientation(eq.quaternion, field))
    assert np.abs(np.abs(run.field_orientations() @ eq.quaternion) - 1).max() < 1e-8
    assert (run.x[-1, 2] - run.x[0, 2]) / 800.0 == pytest.approx(eq.v_ax, rel=1e-6)
    out = equilibria_in_flow(A, parse_flow("rotation:0.02"), Ma=0.005, cos_psi=0.1, loads=loads)
    up = solve_loaded(A, Ma=0.015, cos_psi=-0.1, loads=Loads(gamma=0.01, eps_b=1.0,
                                                             gravity=(0, 0, 1)))
    assert out.shift.axis_sign == -1
    assert [e.v_ax for e in out.equilibria] == pytest.approx([e.v_ax for e in up], rel=1e-9)
    # and the full model settles at -v_ax of that (sole) stable equilibrium, along -z
    field = MovingAxisField(AxisPath.fixed(), Ma=0.005, cos_psi=0.1)
    run = simulate_moving_axis(A, field, t_end=6000.0, n_out=601, loads=loads,
                               flow=parse_flow("rotation:0.02"), rtol=1e-9, atol=1e-11)
    i = np.searchsorted(run.t, run.t[-1] - 4 * 2 * np.pi / out.shift.Ma)
    vz = (run.x[-1, 2] - run.x[i, 2]) / (run.t[-1] - run.t[i])
    (stable,) = out.equilibria.stable
    assert vz == pytest.approx(-stable.v_ax, rel=1e-3)
    with pytest.raises(InputError, match="not along the field's axis"):
        equilibria_in_flow(A, parse_flow("rotation:0.005"), Ma=Ma, cos_psi=cp,
                           loads=Loads(gamma=0.01, eps_b=1.0, gravity=(1, 0, 0)))


def test_equilibria_in_flow(A):
    r = equilibria_in_flow(A, parse_flow("rotation:0.005"), Ma=0.02, cos_psi=0.01)
    ref = solve(A, Ma=0.015, cos_psi=0.01)
    assert [e.v_ax for e in r.equilibria.stable] == [e.v_ax for e in ref.stable]
    u = equilibria_in_flow(A, parse_flow("uniform:0,1e-4,0"), Ma=0.02, cos_psi=0.01)
    assert u.carried.tolist() == [0.0, 1e-4, 0.0] and u.shift.Ma == 0.02
    with pytest.raises(InputError, match="no relative equilibria in the flow 'shear:1'"):
        equilibria_in_flow(A, parse_flow("shear:1"), Ma=0.02, cos_psi=0.0)


# -- shear and Poiseuille --------------------------------------------------------------------------
def test_shear_with_vorticity_along_the_field_axis_and_no_strain_coupling(A_zero):
    """Simple shear u = g y e_x has Omega = -g/2 e_z along the field's axis. A body without
    strain couplings sees only that rotation (and is carried): a rotating chamber of rate -g/2,
    so its velocity relative to the flow averages to v_ax at Ma + g/2."""
    Ma, g = 0.015, 0.004
    eq = max(solve(A_zero, Ma=Ma + g / 2, cos_psi=0.0).stable, key=lambda e: e.v_ax)
    field = MovingAxisField(AxisPath.fixed(), Ma=Ma, cos_psi=0.0)
    r = flow_response(A_zero, parse_flow(f"shear:{g}"), Ma=Ma, cos_psi=0.0, periods=6,
                      q0=lab_orientation(eq.quaternion, field), rtol=1e-10, atol=1e-12)
    assert r.synchronous
    assert r.relative_velocity[2] == pytest.approx(eq.v_ax, rel=1e-6)
    assert np.abs(r.relative_velocity[:2]).max() < 1e-6 * eq.v_ax


def test_shear_along_the_field_axis_shifts_ma_and_the_strain_acts_at_second_order(A, A_strain):
    """Swimmer A with its strain couplings in u = g y e_x (vorticity along -e_z, the field's
    axis): the response stays locked to the field; its averaged speed relative to the flow is
    the chamber's v_ax(Ma + g/2) plus a strain correction that is quadratic in g (doubling g
    multiplies it by 3 to 5; measured: 3.6)."""
    Ma = 0.015
    corr = []
    for g in (0.001, 0.002):
        r = flow_response(A_strain, parse_flow(f"shear:{g}"), Ma=Ma, cos_psi=0.0, periods=6)
        v = max(e.v_ax for e in solve(A, Ma=Ma + g / 2, cos_psi=0.0).stable)
        assert r.synchronous and r.success
        corr.append(r.relative_velocity[2] / v - 1)
    assert abs(corr[1]) < 2e-3
    assert 3 < corr[1] / corr[0] < 5


def test_shear_across_the_field_axis_slows_at_second_order_and_drifts_at_first(A_strain):
    """u = g x e_z (flow along the field's axis, vorticity along -e_y): what survives is a
    periodic response locked to the field; the averaged speed relative to the flow loses a
    part quadratic in g and the swimmer drifts across the streamlines at a velocity linear in
    g (doubling g: x 3-5 and x 1.8-2.2)."""
    Ma = 0.015
    v0 = max(e.v_ax for e in solve(A_strain, Ma=Ma, cos_psi=0.0).stable)
    loss, drift = [], []
    for g in (0.001, 0.002):
        f = parse_flow(f"shear:{g}", direction=(0, 0, 1), gradient=(1, 0, 0))
        r = flow_response(A_strain, f, Ma=Ma, cos_psi=0.0, periods=6)
        assert r.synchronous and r.success
        loss.append(v0 - r.relative_velocity[2])
        drift.append(np.linalg.norm(r.relative_velocity[:2]))
    assert loss[0] > 0 and 3 < loss[1] / loss[0] < 5
    assert 1.8 < drift[1] / drift[0] < 2.2 and drift[1] < 0.2 * v0


def test_upstream_limit_in_a_pipe_against_the_advection_estimate(A_strain):
    """The vorticity at the headway limit is tiny against Ma (2 MEAN r / a^2 ~ 1e-4), so the
    limit is the advection estimate MEAN* = v0 / (2 (1 - r^2/a^2)) to 1e-3; the headway at a
    given mean is v0 - 2 (1 - r^2/a^2) MEAN; the step-out flow lies far above the limit."""
    Ma = 0.0261
    lim = upstream_limit(A_strain, pipe_flow(2e-4, 13.7), Ma=Ma, cos_psi=0.0,
                         positions=[0.0, 9.0], periods=4, stepout=False)
    assert lim.success, lim.message
    v0 = lim.swimming_speed
    k = 2 * (1 - lim.radius_positions**2 / 13.7**2)
    assert np.allclose(lim.mean_flow_max, v0 / k, rtol=1e-3)
    assert np.allclose(lim.headway, v0 - k * 2e-4, rtol=1e-3)
    assert lim.flow.direction[2] == -1.0          # turned against the swimmer (v_ax > 0)
    assert np.isnan(lim.stepout_flow).all()


@pytest.mark.slow
def test_flow_induced_stepout_at_a_vorticity_of_order_ma(A_strain):
    """Frozen at r, the swimmer slips when the flow's vorticity there is comparable to the
    field's rate: the step-out flows at two distances give the same local vorticity (within
    the search's 1.1 % bracket), which lies between Ma / 4 and 10 Ma."""
    Ma = 0.0261
    lim = upstream_limit(A_strain, pipe_flow(0.0, 13.7), Ma=Ma, cos_psi=0.0,
                         positions=[0.0, 5.0, 10.0], periods=4)
    assert math.isinf(lim.stepout_flow[0])          # no vorticity on the centreline
    vort = 2 * lim.stepout_flow[1:] * lim.radius_positions[1:] / 13.7**2
    assert vort[0] == pytest.approx(vort[1], rel=0.03)
    assert Ma / 4 < vort[0] < 10 * Ma


# -- the CLI ---------------------------------------------------------------------------------------
def _json(argv, capsys):
    assert main(argv) in (0, None)
    return json.loads(capsys.readouterr().out)


def test_simulate_with_a_flow_routes_to_the_lab_frame_model(capsys, A):
    base = ["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=300",
            "--json"]
    d = _json(base + ["--flow=uniform:0,0,1e-3"], capsys)
    free = _json(base + ["--flow=uniform:0,0,0"], capsys)
    assert d["flow"] == "uniform:0,0,1e-3"
    assert d["x_final"][2] - free["x_final"][2] == pytest.approx(0.3, rel=1e-6)
    assert d["model"] == "lab-frame"
    for key in ("t", "x_final", "q_final", "mean_velocity", "success", "message"):
        assert key in d


def test_simulate_routing_takes_a_wall_object(A):
    """A stub wall at z = 0 (the free mobility, a constant push along z): the routing adds the
    floor's keys of commands/_wall.py (heights above the floor, the smallest gap, the drift
    along the floor)."""
    from symswim.commands._flow import simulate_in_environment

    class Stub:
        z = 0.0

        def mobility(self, x, R):
            return np.block([[A.M11, A.M12], [A.M12.T, A.M22]])

        def wrench(self, x, R):
            return R.T @ np.array([0.0, 0.0, 1.0]), np.zeros(3)

        def check_pose(self, x, R):
            if x[2] <= 0:
                raise InputError("below the wall")

        def gap(self, x, R):
            return float(x[2]) - 1.0

        def as_dict(self):
            return {"z": self.z}

    out = simulate_in_environment(A, Ma=0.015, cos_psi=0.01, q0=[0, 0, 0, 1], t_end=100.0,
                                  x0=[0.0, 0.0, 2.0], wall=Stub())
    d = out.as_dict()
    assert d["height_min"] == pytest.approx(min(out.run.x[:, 2]))
    assert d["height_final"] == out.run.x[-1, 2] and d["height_final"] > 2.0
    assert d["gap_min"] == pytest.approx(d["height_min"] - 1.0)
    assert d["wall"] == {"z": 0.0} and d["drift_velocity"][2] == 0.0  # along the floor
    with pytest.raises(InputError, match="below the wall"):
        simulate_in_environment(A, Ma=0.015, cos_psi=0.01, q0=[0, 0, 0, 1], t_end=10.0,
                                x0=[0.0, 0.0, -1.0], wall=Stub())


def test_simulate_with_a_flow_plots_the_lab_frame_run(capsys, tmp_path):
    """``simulate --flow --plot`` draws the lab-frame run (symswim.plotting.environment), after
    printing the JSON."""
    png = tmp_path / "run.png"
    d = _json(["simulate", "A", "--Ma=0.015", "--cos-psi=0.01", "--q0=0,0,0,1", "--t-end=300",
               "--json", "--flow=rotation:0.005", f"--plot={png}"], capsys)
    assert d["model"] == "lab-frame" and png.stat().st_size > 10_000


def test_plot_environment_run_draws_the_run_it_is_given(A):
    """Into the caller's four panels: the path, the speed along the field's axis (dx3/dt
    between outputs, the axis being lab z), the position; the flow in the title."""
    from types import SimpleNamespace

    from symswim.commands._flow import simulate_in_environment
    from symswim.plotting.environment import plot_environment_run
    from symswim.plotting.style import pyplot

    out = simulate_in_environment(A, Ma=0.015, cos_psi=0.01, q0=[0, 0, 0, 1], t_end=300.0,
                                  flow=parse_flow("uniform:0,1e-3,0"), n_out=31)
    fig = pyplot().figure()
    axes = [fig.add_subplot(2, 2, 1, projection="3d")] + [fig.add_subplot(2, 2, k)
                                                          for k in (2, 3, 4)]
    assert plot_environment_run(out, ax=axes) is fig
    xs, ys, zs = axes[0].lines[0].get_data_3d()
    assert np.array_equal(ys, out.run.x[:, 1]) and np.array_equal(zs, out.run.x[:, 2])
    along = axes[1].lines[1].get_ydata()
    assert np.allclose(along, np.diff(out.run.x[:, 2]) / np.diff(out.run.t), rtol=1e-12)
    assert np.array_equal(axes[3].lines[1].get_ydata(), out.run.x[:, 1])
    assert "flow uniform:0,1e-3,0" in fig.get_suptitle()
    pyplot().close(fig)
    with pytest.raises(InputError, match="at least two outputs"):
        plot_environment_run(SimpleNamespace(t=[0.0], x=[[0, 0, 0]], q=[[0, 0, 0, 1]]))


def test_plot_environment_run_follows_the_plot_convention():
    """``plot_x(data, path=None, *, ax=None) -> Figure`` (tests/test_plot_convention.py does
    not list symswim.plotting.environment yet)."""
    import inspect

    from symswim.plotting.environment import plot_environment_run

    sig = inspect.signature(plot_environment_run)
    data, path, ax = sig.parameters.values()
    assert data.kind is path.kind is data.POSITIONAL_OR_KEYWORD and path.default is None
    assert ax.name == "ax" and ax.kind is ax.KEYWORD_ONLY and ax.default is None
    assert sig.return_annotation in ("Figure", "matplotlib.figure.Figure")


def test_equilibria_in_a_flow_for_the_equilibria_command(capsys, A):
    """commands/_flow.run_equilibria_in_flow (the call commands/core.py makes with --flow):
    the chamber's equilibria at the shifted driving, in JSON with the flow's keys."""
    import argparse

    from symswim.commands._common import Driving
    from symswim.commands._flow import noise_driving, run_equilibria_in_flow

    args = argparse.Namespace(flow="rotation:0.005", flow_direction=None, flow_gradient=None,
                              cos_psi=0.01, json=True)
    assert run_equilibria_in_flow(args, A, Driving(0.02)) is True
    d = json.loads(capsys.readouterr().out)
    ref = solve(A, Ma=0.015, cos_psi=0.01)
    assert d["Ma_shifted"] == pytest.approx(0.015) and d["flow"] == "rotation:0.005"
    assert d["swimmer"] == "A" and len(d["equilibria"]) == ref.count
    assert noise_driving(args, A, Driving(0.02)).Ma == pytest.approx(0.015)
    args.flow = None
    assert run_equilibria_in_flow(args, A, Driving(0.02)) is False
    args.flow = "shear:0.1"
    with pytest.raises(InputError, match="no relative equilibria"):
        noise_driving(args, A, Driving(0.02))


def test_simulate_with_a_flow_in_unit_strings(capsys):
    """With [physical] data and --field: a uniform flow of 10 um/s along z adds exactly 10 um/s
    to the mean lab velocity (SI keys), and the flow's values convert with the scaling."""
    base = ["simulate", "results/lab/abf.toml", "--field=8mT", "--frequency=100Hz",
            "--cos-psi=0", "--q0=0,0,0,1", "--t-end=1000", "--json"]
    d = _json(base + ["--flow=uniform:0,0,10um/s"], capsys)
    free = _json(base + ["--flow=uniform:0,0,0"], capsys)
    dv = np.subtract(d["mean_velocity_m_per_s"], free["mean_velocity_m_per_s"])
    assert np.allclose(dv, [0.0, 0.0, 1e-5], rtol=1e-6, atol=1e-12)
    assert d["field_T"] == pytest.approx(8e-3) and d["frequency_Hz"] == pytest.approx(100.0)


def test_flow_upstream_cli_with_si_keys(capsys, tmp_path):
    """``flow upstream`` on the ABF of results/lab (zero strain couplings: on the centreline only
    the advection acts): the limit is half the speed, the headway at 20 um/s is the speed less
    twice that, in the paper's units and in SI."""
    zero = {"translation": [0.0] * 27, "rotation": [0.0] * 27}
    from symswim.fluid.flows import strain_from_table

    path = tmp_path / "abf0.toml"
    with_strain(load_swimmer("results/lab/abf.toml"), strain_from_table(zero)).save(path)
    d = _json(["flow", "upstream", str(path), "--flow=pipe:20um/s,50um", "--field=8mT",
               "--frequency=100Hz", "--positions=0,10um", "--periods=2", "--no-stepout",
               "--json"], capsys)
    v = d["swimming_speed_m_per_s"]
    assert d["radius_positions_m"] == pytest.approx([0.0, 1e-5])
    assert d["mean_flow_max_m_per_s"][0] == pytest.approx(v / 2, rel=1e-4)
    assert d["mean_flow_max_m_per_s"][1] == pytest.approx(v / (2 * (1 - 0.04)), rel=1e-4)
    assert d["headway_m_per_s"][0] == pytest.approx(v - 40e-6, rel=1e-3)
    assert d["mean_m_per_s"] == pytest.approx(20e-6) and d["width_m"] == pytest.approx(50e-6)
    for key in ("mean_flow_max", "radius_positions", "headway", "stepout_flow", "success"):
        assert key in d


def test_noise_in_a_rotating_chamber_is_noise_at_the_shifted_mason_number(capsys):
    """``noise --flow=rotation:RATE`` runs the Langevin model in the fluid's frame, where the
    field turns at ``Ma - RATE`` (the chamber shift derived in docs/flows.md): with the same
    seed its statistics equal those of a plain run at the shifted Ma, and the lab velocity
    along z is the rotating-frame mean (axis sign +1, nothing carried)."""
    import json

    from symswim.cli import main

    base = ["noise", "A", "--cos-psi=0.01", "--langevin=300", "--n=8", "--t-end=200", "--json"]
    assert main(base + ["--Ma=0.02", "--flow=rotation:0.005"]) == 0
    flow = json.loads(capsys.readouterr().out)
    assert main(base + ["--Ma=0.015"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert flow["Ma_shifted"] == pytest.approx(0.015, abs=1e-15) and flow["axis_sign"] == 1
    assert flow["mean_v_ax"] == plain["mean_v_ax"]
    assert flow["mean_v_z_lab"] == plain["mean_v_ax"]

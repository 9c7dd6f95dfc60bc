"""The plan along a floor (issue 30 item 4, floor brief of session 7): the wall-aware reduced
model of :mod:`symswim.navigation.floor`, the planner with ``wall=``, and its checks.

The fast tests use hand-made maps (the model's algebra, CasADi against numpy, the planner's
plumbing) and, for the full model, swimmer A above a small sphere table (the symmetry of a
horizontal floor holds for any body-axes table). The measured map of A's default table and the
verified plan are ``bench/bench_navigation_floor.py`` (results/navigation/floor_*) and the
slow test at the end.
"""

from __future__ import annotations

import math
import types

import numpy as np
import pytest

from symswim import InputError, load_swimmer
from symswim.fluid.floor import Floor, floor_for, floor_table
from symswim.navigation.field import AxisPath, MovingAxisField, rz
from symswim.navigation.floor import (
    FloorModel,
    floor_map_from_runs,
    floor_model,
    mean_axis_velocity,
    measure_floor_map,
)
from symswim.navigation.model import MovingAxisModel, lab_orientation, simulate_moving_axis
from symswim.navigation.obstacles import Box, Obstacles
from symswim.navigation.planner import plan_navigation
from symswim.navigation.reduced import reduced_model
from symswim.shapes import Sphere

A = load_swimmer("A")


@pytest.fixture(scope="module")
def base():
    return reduced_model(A, Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0.0, 0.0))


def _runs(base, law, heights=(1.2, 1.5, 2.0, 3.0, 5.0)):
    """Runs of a hand-made map: ``law(H, Omega)`` the axis-frame velocity."""
    W = base.W_safe
    row = {"gap": 0.0, "low": 0.3, "q": np.array(base.equilibrium.quaternion),
           "period_distance": 0.0}
    return [[dict(row, H=H, gap=H - 1.0, v=np.asarray(law(H, w)), v_prev=np.asarray(law(H, w)))
             for w in (-W, 0.0, W)] for H in heights]


def _law(H, w):
    """A smooth made-up response: faster and drifting sideways near the wall, rising, and a
    turn adding a vertical drift and a speed loss."""
    e = math.exp(-(H - 1.0))
    return [1e-3 * (1 + 0.2 * e) - 50 * w * w, -8e-4 * e + 0.1 * w, 2e-5 * e - 0.08 * w]


@pytest.fixture(scope="module")
def made(base):
    fm = floor_map_from_runs(_runs(base, _law), (-base.W_safe, 0, base.W_safe), base.Ma, 0.0,
                             {})
    return FloorModel(True, "hand-made", base, fm, z=-2.0)


def test_map_recovers_a_quadratic_in_the_rate(base, made):
    c = made.map.coefficients()
    e = math.exp(-(1.5 - 1.0))
    assert np.allclose(c[1], [[1e-3 * (1 + 0.2 * e), -8e-4 * e, 2e-5 * e], [0, 0.1, -0.08],
                              [-50, 0, 0]], rtol=1e-9, atol=1e-12)  # eps v / W^2
    # on the nodes the spline is exact
    for H in made.map.heights:
        v = made.velocity([1.0, 0, 0], [0, 0, 0.5 * base.W_safe], [0, 0, made.z + H])
        x, y, z = _law(H, 0.5 * base.W_safe)
        assert np.allclose(v, [x, y, z], rtol=1e-9, atol=1e-15)


def test_casadi_rhs_equals_numpy_and_keeps_the_axis_horizontal(base, made):
    f = made.casadi_rhs()
    rng = np.random.default_rng(3)
    for _ in range(20):
        phi = rng.uniform(0, 2 * math.pi)
        n = np.array([math.cos(phi), math.sin(phi), 0.0])
        x = np.array([rng.normal(), rng.normal(), made.z + rng.uniform(1.0, 7.0)])
        w = rng.uniform(-1, 1) * base.W_safe
        out = np.asarray(f(np.concatenate([x, n]), [0, 0, w])).ravel()
        assert np.allclose(out[:3], made.velocity(n, [0, 0, w], x), rtol=1e-10, atol=1e-16)
        assert out[5] == 0.0 and np.isclose(out[3:5] @ n[:2], 0.0, atol=1e-16)


def test_velocity_is_independent_of_the_azimuth_and_guess_axes_cancel_the_drift(made):
    x = np.array([0.0, 0.0, made.z + 1.3])
    v0 = made.velocity([1.0, 0, 0], [0, 0, 0], x)
    for phi in (0.7, 2.0, -2.5):
        v = made.velocity([math.cos(phi), math.sin(phi), 0], [0, 0, 0], x)
        assert np.allclose(v, rz(phi) @ v0, atol=1e-16)
        n = made.guess_axes([[math.cos(phi), math.sin(phi), 0.3]], [x])[0]
        vg = made.velocity(n, [0, 0, 0], x)
        assert np.isclose(math.atan2(vg[1], vg[0]), phi)


def test_propagate_against_the_closed_form_at_rate_zero(base):
    # no height dependence and no vertical drift: a straight line at the drift angle
    fm = floor_map_from_runs(_runs(base, lambda H, w: [1e-3, -5e-4, 0.0]),
                             (-base.W_safe, 0, base.W_safe), base.Ma, 0.0, {})
    m = FloorModel(True, "", base, fm, z=0.0)
    x = m.propagate([0, 0, 2.0], [0, 1.0, 0], [[0, 0, 0]] * 3, 100.0)
    assert np.allclose(x[-1], [300 * 5e-4, 300 * 1e-3, 2.0], rtol=1e-12)


def test_axis_frame_is_the_measured_frame_turned_about_the_normal(made):
    F1 = made.axis_frame([1.0, 0, 0])
    for phi in (0.3, 1.9, 4.0):
        F = made.axis_frame([math.cos(phi), math.sin(phi), 0.0])
        assert np.allclose(F, rz(phi) @ F1) and np.allclose(F[:, 2], [math.cos(phi),
                                                                     math.sin(phi), 0])
        assert np.isclose(F[2, 0], F1[2, 0])   # the field's phase relative to the wall


def test_full_model_is_independent_of_the_azimuth(base, sphere_floor):
    """The symmetry of a horizontal floor on the full model (any body-axes table): the axis
    along (cos 1, sin 1, 0) with the frame turned with it runs the path along e_x turned by
    the same angle about the normal (an eighth of a field turn)."""
    model = MovingAxisModel(A, wall=sphere_floor)
    eq, T = base.equilibrium, 2 * math.pi / base.Ma
    runs = []
    for phi in (0.0, 1.0):
        n = [math.cos(phi), math.sin(phi), 0.0]
        f = MovingAxisField(AxisPath(t=[0.0], axes=[n], frame0=rz(phi) @ AxisPath.fixed(
            (1.0, 0, 0)).frame(0.0).F), Ma=eq.Ma, cos_psi=eq.cos_psi)
        r = simulate_moving_axis(model, f, t_end=T / 8, q0=lab_orientation(eq.quaternion, f),
                                 x0=[0, 0, 1.6], t_eval=np.linspace(0, T / 8, 9), rtol=1e-8,
                                 atol=1e-11)
        runs.append((r, mean_axis_velocity(model, r, f, 0.0, T / 8)))
    (r0, v0), (r1, v1) = runs
    assert np.allclose(r1.x, r0.x @ rz(1.0).T, atol=1e-7 * eq.v_ax * T)
    assert np.allclose(v0, v1, rtol=1e-6, atol=1e-6 * eq.v_ax)
    assert abs(v0[1]) > 1e-3 * eq.v_ax   # the wall is felt: a sideways drift


@pytest.fixture(scope="module")
def sphere_floor():
    t = floor_table(Sphere(1.0), gap_range=(0.3, 4.0), n_gaps=5, n_theta=3, n_phi=6,
                    spacing=1.0)
    return Floor(A, t, z=0.0)


def test_plan_along_a_made_floor_stays_horizontal_and_above_the_lowest_height(made):
    """The planner's plumbing with a hand-made model (no verification): the axis stays
    parallel to the floor, the turn is about its normal, the reduced path reaches the
    target's tolerance and keeps above the lowest height; the box's floor is the wall."""
    wall = types.SimpleNamespace(z=made.z)
    obs = Obstacles(box=Box((-5.0, -5.0, made.z - 1.0), (5.0, 5.0, 5.0)), clearance=0.05)
    p = plan_navigation(A, start=[0, 0, made.z + 1.25], target=[2.0, 1.0, made.z + 1.25],
                        tol=0.2, model=made, wall=wall, obstacles=obs, N=20, verify=False)
    assert p.success, p.message
    assert np.allclose(p.axis_nodes[:, 2], 0.0) and np.allclose(p.omega[:, :2], 0.0)
    assert np.linalg.norm(p.x_plan[-1] - p.target) <= p.tol
    assert p.obstacles.box.lower[2] == -math.inf
    lowest = made.lowest_z(obs.clearance)
    xs = made.propagate(p.start, p.axis_nodes[0], p.omega, p.T / 20, substeps=5)
    assert xs[:, 2].min() >= lowest - 1e-6
    F = p.field.axis.frame(0.0).F
    assert np.allclose(F, made.axis_frame(p.axis_nodes[0]))


@pytest.mark.parametrize("kw, fragment", [
    (dict(axis0=[1.0, 0, 0.2]), "start axis must be parallel"),
    (dict(start=[0, 0, -1.5]), "lies below the lowest height"),
])
def test_bad_floor_plans_are_one_line(made, kw, fragment):
    opts = dict(start=[0, 0, 0.0], target=[2.0, 0, 0.0], tol=0.2, model=made,
                wall=types.SimpleNamespace(z=made.z), verify=False, N=10)
    with pytest.raises(InputError, match=fragment):
        plan_navigation(A, **dict(opts, **kw))


def test_bad_floor_model_input_is_one_line(base, sphere_floor):
    with pytest.raises(InputError, match="needs a symswim.fluid.floor.Floor"):
        floor_model(A, object(), base)
    with pytest.raises(InputError, match="wall_Ma_fraction"):
        plan_navigation(A, start=[0, 0, 2.0], target=[2, 0, 2.0], tol=0.2, wall=sphere_floor,
                        wall_Ma_fraction=1.5, verify=False)
    for gaps, frag in (((0.1, 0.2), "at least 4"), ((0.1, 0.3, 0.2, 0.5), "increasing")):
        with pytest.raises(InputError, match=frag):
            measure_floor_map(A, sphere_floor, base.equilibrium, rate=1e-3, gaps=gaps)
    with pytest.raises(InputError, match="turns >= 2"):
        measure_floor_map(A, sphere_floor, base.equilibrium, rate=1e-3, turns=1)
    with pytest.raises(InputError, match="rate must lie"):
        FloorModel(True, "", base, floor_map_from_runs(
            _runs(base, _law), (-base.W_safe, 0, base.W_safe), base.Ma, 0.0, {}),
            z=0.0).with_rate(2 * base.W_safe)


@pytest.mark.slow
def test_a_plan_along_the_floor_is_verified():
    """Swimmer A, 3 l along the floor 3 l below the start (the session-6 case ``--wall=-3``
    that the free-space planner failed: the wall's torques pushed A over the free step-out), on
    its shipped floor table and map: planned on the measured map, verified on the full model
    with the wall's hydrodynamics (measured: T = 3625, smallest gap 1.80 l; about 25 s). The
    case near the floor (mean gap 0.3 l, 2.5 minutes) is ``near`` of
    bench/bench_navigation_floor.py (results/navigation/floor_plan_near.json)."""
    wall = floor_for(A, z=-3.0)
    p = plan_navigation(A, start=[0, 0, 0], target=[3.0, 0, 0], tol=0.25, wall=wall, N=24,
                        cos_psi_bounds=(0, 0))
    assert p.success and p.verified, p.message
    assert p.verification.gap_min > 0


def test_cli_navigate_wall_json_keys(made, sphere_floor, monkeypatch, capsys):
    """``navigate --wall`` plans along the floor: the model's map and the verification's
    ``gap_min`` in the JSON (a hand-made map and a sphere table: the plumbing, not the
    hydrodynamics)."""
    import json

    from symswim.cli import main
    from symswim.fluid import floor as floor_mod
    from symswim.navigation import floor as nav_floor

    monkeypatch.setattr(floor_mod, "cached_floor_table", lambda shape, **kw: sphere_floor.table)
    monkeypatch.setattr(nav_floor, "cached_floor_map", lambda *a, **kw: made.map)
    main(["navigate", "A", "--to=0.6,0,0", "--tol=0.3", "--wall=-2", "--N=6", "--no-baseline",
          "--json"])
    d = json.loads(capsys.readouterr().out)
    assert d["model"]["floor_z"] == -2.0 and "floor_map" in d["model"]
    assert d["verification"]["gap_min"] > 0
    assert all(abs(a[2]) < 1e-12 for a in d["axis"])

"""The 3-D planner of issue 27 (items 3, 4, 7): obstacles, the reduced model against the full
model, the planner with its verification, pure pursuit, the CLI and its bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from symswim import InputError, load_swimmer
from symswim.cli import main
from symswim.navigation.follow import (
    curve_distance,
    follow_path,
    helix_curve,
    parse_curve,
    read_curve,
)
from symswim.navigation.obstacles import (
    Box,
    Cylinder,
    Obstacles,
    Sphere,
    obstacles_from_dict,
    read_obstacles,
    segment_clearance,
)
from symswim.navigation.paths import refine_polyline, shortest_polyline
from symswim.navigation.planner import plan_navigation
from symswim.navigation.reduced import reduced_model
from symswim.navigation.turning import simulate_turn
from symswim.navigation.verify import verify_field

A = load_swimmer("A")
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def model():
    """A's fast branch at (0.026, 0), the safe rate of a 10 degree deflection."""
    return reduced_model(A, Ma_bounds=(0.0, 0.026), cos_psi_bounds=(0.0, 0.0))


def test_obstacles_file_and_clearances_numpy_equal_casadi(tmp_path):
    f = tmp_path / "obs.toml"
    f.write_text('clearance = 0.5\n[[sphere]]\ncentre = [3.0, 0, 0]\nradius = 1.0\n'
                 '[[cylinder]]\npoint = [0, 4.0, 0]\ndirection = [0, 0, 2.0]\nradius = 1.0\n'
                 '[[cylinder]]\npoint = [0, -4.0, 0]\ndirection = [1.0, 0, 0]\nradius = 0.5\n'
                 'length = 2.0\n[box]\nlower = [-10, -10, -10]\nupper = [10, 10, 10]\n')
    o = read_obstacles(f)
    assert o.cylinders[0].direction == (0.0, 0.0, 1.0) and o.clearance == 0.5
    pts = np.random.default_rng(1).uniform(-6, 6, (50, 3))
    x = ca.SX.sym("x", 3)
    fn = ca.Function("c", [x], [o.casadi_clearances(x)])
    cas = np.array([np.asarray(fn(p)).ravel() for p in pts])
    assert np.allclose(cas, o.clearances(pts), atol=1e-7)
    # by hand: the origin to the sphere, the infinite cylinder, the capped one (radially)
    assert o.clearances([[0.0, 0, 0]])[0].tolist() == pytest.approx([2.0, 3.0, 3.5])
    assert o.clearances([[2.0, -4.0, 0]])[0, 2] == pytest.approx(1.0)   # beyond the cap
    # segment through the sphere: its distance to the centre is 0 -> clearance -1
    assert segment_clearance(o, [[0.0, 0, 0]], [[6.0, 0, 0]])[0] == pytest.approx(-1.0)


@pytest.mark.parametrize("data, fragment", [
    ({"sphere": [{"centre": [0, 0], "radius": 1}]}, "list of 3 lengths"),
    ({"sphere": [{"centre": [0, 0, 0], "radius": -1}]}, "must be positive"),
    ({"cylinder": [{"point": [0, 0, 0], "direction": [0, 0, 0], "radius": 1}]}, "not zero"),
    ({"box": {"lower": [1, 0, 0], "upper": [0, 1, 1]}}, "lower < upper"),
    ({"clearance": -1}, "clearance must be >= 0"),
    ({"spheres": []}, "unknown key 'spheres'"),
    ({"sphere": [{"centre": ["1um", 0, 0], "radius": 1}]}, "need the swimmer's [physical]"),
])
def test_malformed_obstacles_are_one_line(data, fragment):
    with pytest.raises(InputError) as e:
        obstacles_from_dict(data)
    assert fragment in str(e.value) and "\n" not in str(e.value)


def test_taut_polyline_around_a_sphere_is_the_geodesic():
    """Reference: the shortest path around a ball of radius r between two points at distance
    d from its centre on opposite sides is two tangents sqrt(d^2 - r^2) and an arc
    r (pi - 2 acos(r / d))."""
    o = Obstacles(spheres=(Sphere((0.0, 0.0, 0.0), 1.0),), clearance=0.25)
    g = shortest_polyline(o, [-3.0, 0, 0], [3.0, 0, 0])
    p = refine_polyline(o, g)
    r, d = 1.25, 3.0
    exact = 2 * math.sqrt(d * d - r * r) + r * (math.pi - 2 * math.acos(r / d))
    assert g.length > exact and abs(p.length - exact) < 1e-3 * exact


def test_reduced_model_against_the_full_model(model):
    """A turns at the safe rate (10 degrees of deflection) about e_x for 6 field periods:
    the displacement over the last 3 periods (same phase, so the helical wobble cancels) of
    the full lab-frame model and of the reduced model agree to 1 %, while the naive model
    dx/dt = v_ax n misses by the deflection (17 %)."""
    W, Tp = model.W_safe, 2 * math.pi / model.Ma
    sim = simulate_turn(A, model.equilibrium, W, periods=6)
    i3, i6 = 3 * 64, 6 * 64
    full = sim.run.x[i6] - sim.run.x[i3]
    x = model.propagate([0, 0, 0], [0, 0, 1.0], [[W, 0, 0]] * 6, Tp, substeps=100)
    red = x[6] - x[3]
    naive_dir = lambda t: np.array([0.0, -math.sin(W * t), math.cos(W * t)])  # noqa: E731
    ts = np.linspace(3 * Tp, 6 * Tp, 2001)
    naive = model.v_ax * np.trapezoid(np.array([naive_dir(t) for t in ts]), ts, axis=0)
    scale = np.linalg.norm(full)
    assert np.linalg.norm(red - full) / scale < 0.01
    assert np.linalg.norm(naive - full) / scale > 0.1


def test_plan_around_a_sphere_is_verified_and_near_the_lower_bound(model):
    obs = Obstacles(spheres=(Sphere((1.5, 0.0, 0.0), 0.6),), clearance=0.1,
                    box=Box((-2.0, -3.0, -3.0), (5.0, 3.0, 3.0)))
    p = plan_navigation(A, start=[0, 0, 0], target=[3, 0, 0], obstacles=obs, tol=0.1, N=30,
                        model=model, baseline=True)
    assert p.success and p.verified, p.message
    v = p.verification
    assert v.miss <= 0.1 and v.min_clearance >= 0.1
    assert 1.0 <= p.T / p.T_lower < 1.1
    d = p.as_dict()
    assert len(d["axis"]) == 30 and len(d["t"]) == 31 and d["q0"][3] >= 0
    assert np.allclose(np.linalg.norm(d["axis"], axis=1), 1.0)
    assert p.baseline.success and d["baseline_T"] == p.baseline.T


def test_unreachable_target_is_a_failure_with_a_message(model):
    """A cylinder of radius 2 across a chamber 2 wide: no way past it."""
    obs = Obstacles(cylinders=(Cylinder((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 2.0),),
                    box=Box((-10.0, -1.0, -1.0), (10.0, 1.0, 1.0)), clearance=0.1)
    p = plan_navigation(A, start=[-5, 0, 0], target=[5, 0, 0], obstacles=obs, tol=0.1,
                        model=model)
    assert not p.success and not p.verified and "no clearance-keeping path" in p.message


@pytest.mark.parametrize("kw, fragment", [
    (dict(target=[1.5, 0, 0]), "lies inside obstacle 1"),
    (dict(start=[0.85, 0, 0]), "closer than the clearance"),
    (dict(target=[9.0, 0, 0]), "outside the box"),
    (dict(tol=0.0), "tolerance must be positive"),
    (dict(tol=-1.0), "tolerance must be positive"),
    (dict(turn_rate_max=0.0), "turning rate must be positive"),
    (dict(turn_rate_max=-1e-3), "turning rate must be positive"),
    (dict(target=[0.05, 0, 0]), "already lies within the tolerance"),
    (dict(target="far"), "must be 3 finite numbers"),
])
def test_bad_planner_input_is_one_line(model, kw, fragment):
    obs = Obstacles(spheres=(Sphere((1.5, 0.0, 0.0), 0.6),), clearance=0.1,
                    box=Box((-2.0, -3.0, -3.0), (5.0, 3.0, 3.0)))
    args = dict(start=[0, 0, 0], target=[3, 0, 0], obstacles=obs, tol=0.1, model=model)
    args.update(kw)
    with pytest.raises(InputError) as e:
        plan_navigation(A, **args)
    assert fragment in str(e.value) and "\n" not in str(e.value)


def test_cli_unreachable_exit_2(tmp_path, capsys):
    """The JSON is printed (success false) before the exit 2; the other CLI bad inputs are
    rows of tests/badinput/navigation.py."""
    f = tmp_path / "wall.toml"
    f.write_text('clearance = 0.1\n[[cylinder]]\npoint = [0, 0, 0]\ndirection = [0, 0, 1]\n'
                 'radius = 2.0\n[box]\nlower = [-10, -1, -1]\nupper = [10, 1, 1]\n')
    code = main(["navigate", "A", f"--obstacles={f}", "--from=-5,0,0", "--to=5,0,0",
                 "--Ma-bounds=0,0.026", "--tol=0.1", "--json"])
    out, err = capsys.readouterr()
    assert code == 2 and "no clearance-keeping path" in err and err.count("\n") == 1
    assert json.loads(out)["success"] is False


def test_cli_json_keys_and_protocol(tmp_path, capsys):
    """With [physical] data and --field: T_s, x_final_m and a protocol file whose replay
    (symswim protocol simulate) ends where the verification ended."""
    sw = ROOT / "results" / "lab" / "abf.toml"
    prot = tmp_path / "p.csv"
    code = main(["navigate", str(sw), "--to=3um,0,12um", "--tol=1um", "--field=8.493mT",
                 "--Ma-bounds=0,0.02614", "--N=20", f"--protocol={prot}", "--no-baseline",
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    for key in ("T", "t", "axis", "Ma", "cos_psi", "verified", "x_final", "min_clearance",
                "baseline_T", "q0", "tol", "T_s", "x_final_m"):
        assert key in d, key
    assert d["verified"] and prot.exists()
    code = main(["protocol", "simulate", str(prot), str(sw), "--json"])
    rep = json.loads(capsys.readouterr()[0])
    assert code == 0
    x = np.array(d["x_final_m"])
    assert np.linalg.norm(np.array(rep["x_final_m"]) - x) < 1e-2 * np.linalg.norm(x)


@pytest.mark.slow
def test_abf_example_is_verified_and_within_10_percent_of_the_lower_bound():
    """The issue's example (bench/bench_navigation_planner.py without the baseline): the
    ABF-sized swimmer, 300 um behind three spheres of 40 um; the verification simulates
    ~470 field periods of the full model (minutes on a loaded machine)."""
    import sys

    sys.path.insert(0, str(ROOT / "bench"))
    import bench_navigation_planner as B

    sw = load_swimmer(ROOT / "results" / "lab" / "abf.toml")
    l_um = sw.physical.length * 1e6
    obs = obstacles_from_dict(B.OBSTACLES, length_unit=sw.physical.length)
    p = plan_navigation(sw, start=[0, 0, 0], target=[v / l_um for v in B.TARGET_UM],
                        obstacles=obs, tol=B.TOL_UM / l_um, cos_psi_bounds=(0, 0),
                        Ma_bounds=(0.0, sw.physical.mason(B.FIELD_T, 100.0)))
    assert p.success and p.verified, p.message
    assert 1.0 <= p.T / p.T_lower < 1.1
    assert p.verification.min_clearance >= obs.clearance


class UniformFlowStub:
    """A uniform flow ``U`` in the interface of symswim.environment (the flow objects of
    symswim.fluid follow it): carried along at ``U``, no rotation."""

    needs_position = False

    def __init__(self, U):
        self.U = np.asarray(U, dtype=float)

    def lab_velocity(self, x):
        return ca.DM(self.U) if isinstance(x, (ca.SX, ca.MX)) else self.U.copy()

    def body_rates(self, x, R, t):
        return R.T @ self.U, np.zeros(3)


def test_plan_in_a_uniform_cross_flow_is_verified(model):
    """A cross flow of 0.3 v_ax along y while the target lies 3 ahead along x: the plan that
    knows the flow is verified in it (the full model in the same flow); the plan made without
    the flow, simulated in it, ends about 0.3 x 3 = 0.9 off to the side (reference: the drift
    U T of a uniform flow)."""
    flow = UniformFlowStub([0.0, 0.3 * model.v_ax, 0.0])
    p = plan_navigation(A, start=[0, 0, 0], target=[3, 0, 0], tol=0.1, N=20, model=model,
                        flow=flow)
    assert p.success and p.verified, p.message
    assert p.flow is flow and p.verification.miss <= 0.1
    # the axis points upstream: the mean axis has a -y component
    assert p.axis[:, 1].mean() < -0.1
    blind = plan_navigation(A, start=[0, 0, 0], target=[3, 0, 0], tol=0.1, N=20, model=model)
    v = verify_field(A, blind.field, model.equilibrium, start=blind.start,
                     target=blind.target, T=blind.T, tol=0.1, obstacles=Obstacles(),
                     flow=flow, outputs=50)
    assert not v.success
    assert v.x_final[1] == pytest.approx(0.3 * model.v_ax * blind.T, rel=0.05)


# --- path following (issue 27 item 6) -------------------------------------------------------


def test_curve_distance_against_dense_sampling():
    """Reference: the distance to 20001 points sampled along each segment."""
    rng = np.random.default_rng(0)
    c = rng.uniform(-1, 1, (6, 3))
    x = rng.uniform(-2, 2, (40, 3))
    s = np.linspace(0, 1, 20001)[:, None]
    dense = np.vstack([a + s * (b - a) for a, b in zip(c[:-1], c[1:])])
    ref = np.linalg.norm(x[:, None] - dense[None], axis=2).min(axis=1)
    assert np.allclose(curve_distance(c, x), ref, atol=1e-4)


def test_helix_curve_geometry():
    """On the cylinder of radius R about the line y = -R, z = 0, advancing PITCH per turn."""
    c = helix_curve(1.5, 2.0, 2.0)
    assert np.allclose(np.hypot(c[:, 1] + 1.5, c[:, 2]), 1.5)
    assert c[0].tolist() == [0.0, 0.0, 0.0] and c[-1] == pytest.approx([4.0, 0.0, 0.0],
                                                                        abs=1e-12)


def test_following_a_straight_line_deviates_by_the_reference_points_helix(model):
    """On a straight line the swimmer's reference point runs on a helix of radius
    ``eq.radius`` about its mean path: the deviation is of that size, not zero."""
    r = follow_path(A, model, [[0.0, 0, 0], [0.5, 0, 0]])
    rad = float(model.equilibrium.radius)
    assert r.success, r.message
    assert 0.3 * rad < r.rms_deviation and r.max_deviation < 2.5 * rad


def test_helix_is_followed_closer_with_the_lag_compensated(model):
    """A quarter turn of a helix (R = 1, pitch 3): RMS within 0.05 body lengths with the lag
    compensated, and closer than without (measured 0.028 vs 0.046 over half a turn,
    bench/bench_navigation_follow.py)."""
    c = helix_curve(1.0, 3.0, 0.25)
    on = follow_path(A, model, c)
    off = follow_path(A, model, c, compensate=False)
    assert on.success and off.success
    assert on.rms_deviation < 0.05 and on.rms_deviation < off.rms_deviation
    assert on.progress > 0.9


@pytest.mark.parametrize("spec, fragment", [
    ("helix:1,2", "needs 3 numbers"),
    ("helix:0,1,1", "finite and > 0"),
    ("helix:1,1,1e9", "fewer TURNS"),
])
def test_bad_curves_are_one_line(spec, fragment):
    with pytest.raises(InputError) as e:
        parse_curve(spec)
    assert fragment in str(e.value) and "\n" not in str(e.value)


def test_curve_file_rows(tmp_path):
    f = tmp_path / "c.csv"
    f.write_text("x,y,z\n0,0,0\n1,0\n")
    with pytest.raises(InputError, match="row 2 is not x,y,z"):
        read_curve(f)
    f.write_text("0,0,0\n0,0,0\n")
    with pytest.raises(InputError, match="at least two distinct points"):
        read_curve(f)


def test_cli_follow_keys(capsys):
    code = main(["navigate", "A", "--follow=helix:1,3,0.05", "--Ma-bounds=0,0.026", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert d["success"] and d["rms_deviation"] <= d["max_deviation"] < 0.1

"""Issue 30 items 2-3 (walls brief, session 6): the floor as the environment's wall object
(:mod:`symswim.fluid.floor`), its table, its repulsion, sedimentation onto it, and the
``--wall=Z`` option of the CLI (:mod:`symswim.commands._wall`, ``symswim wall run``).

References: the exact sphere-wall factors at h/a = 2 (O'Neill 1964 parallel, as tabulated in
:data:`symswim.fluid.EXACT_PARALLEL`; Brenner 1961 normal, :func:`brenner_normal`); the repulsion
is checked against finite differences of its own documented potential; the sedimentation height
against the force balance solved independently (brentq on the weight minus the repulsion).
"""

import argparse
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from symswim import load_swimmer
from symswim.cli import main
from symswim.commands import _wall
from symswim.errors import InputError
from symswim.fluid import EXACT_PARALLEL, brenner_normal
from symswim.fluid import floor as floor_mod
from symswim.fluid.blobs import blob_body
from symswim.fluid.floor import (
    Floor,
    Repulsion,
    correction_at,
    floor_table,
    frame_with_normal,
)
from symswim.loads import Loads
from symswim.mobility import sphere_swimmer
from symswim.navigation.field import AxisPath, MovingAxisField
from symswim.navigation.model import simulate_moving_axis
from symswim.shapes import Sphere, Spheroid
from symswim.swimmer import Swimmer

SPHEROID = Spheroid(1.5, 1.0)


@pytest.fixture(scope="module")
def sphere_table():
    return floor_table(Sphere(1.0), gap_range=(0.3, 4.0), n_gaps=5, n_theta=3, n_phi=6,
                       spacing=1.0)


@pytest.fixture(scope="module")
def spheroid_table():
    return floor_table(SPHEROID, gap_range=(0.3, 3.0), n_gaps=6, n_theta=4, n_phi=8,
                       spacing=0.8)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def test_far_from_the_floor_the_mobility_is_the_swimmers(sphere_table):
    sw = sphere_swimmer()
    fl = Floor(sw, sphere_table, z=-1.0, shape=Sphere(1.0))
    R = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    # Faxen / Lorentz leading order: the translational correction times the height tends to
    # -9/16 (parallel) and -9/8 (normal) in units of 1/(6 pi) (a = 1), the rest vanishes
    for H in (1e4, 1e6):
        dM = (fl.mobility(np.array([0.0, 0.0, H - 1.0]), R) - fl.free) * 6 * np.pi * H
        Rt = R.T @ np.diag([-9 / 16, -9 / 16, -9 / 8]) @ R  # the wall's axes seen in body axes
        assert np.allclose(dM[:3, :3], Rt, atol=0.05)
        assert np.abs(dM[3:, 3:]).max() < 1e-3 and np.abs(dM[:3, 3:]).max() < 1e-3
    # the far-field decay joins the table continuously at its largest gap
    g_hi = float(sphere_table.gaps[-1])
    c = -fl.gap(np.zeros(3), R)  # the reference point's height at zero gap
    below = fl.mobility(np.array([0.0, 0.0, g_hi + c - 1e-7]), R)
    above = fl.mobility(np.array([0.0, 0.0, g_hi + c + 1e-7]), R)
    assert np.allclose(below, above, atol=1e-9)
    # and near the floor the wall slows every translation
    near = fl.mobility(np.array([0.0, 0.0, 1.0]), R)  # centre 2 radii above the floor
    assert np.all(np.diag(near)[:3] < np.diag(fl.free)[:3])


def test_table_matches_direct_blob_solves_off_its_nodes(spheroid_table):
    """Random directions and gaps between the nodes (162 blobs; measured at these six poses:
    at most 0.32 % of the mobility; 2 % is the test's margin)."""
    body = blob_body(SPHEROID, spacing=0.8)
    rng = np.random.default_rng(3)
    sw = sphere_swimmer()
    fl = Floor(sw, spheroid_table, shape=SPHEROID)
    errs = []
    for _ in range(6):
        n = _unit(rng.normal(size=3))
        g = 0.3 * 10 ** rng.random()
        R = frame_with_normal(n)
        H = g - fl.gap(np.zeros(3), R)
        direct = correction_at(body, H, n)
        tab = spheroid_table.correction(g, n, H)
        errs.append(np.linalg.norm(tab - direct) / np.linalg.norm(fl.free + direct))
    assert max(errs) < 0.02, errs


def test_table_interpolation_is_exact_on_its_nodes(spheroid_table):
    from symswim.fluid.floor import direction_nodes

    n = direction_nodes(4, 8)[1, 3]
    g = float(spheroid_table.gaps[2])
    assert np.allclose(spheroid_table.correction(g, n), spheroid_table.values[2, 1, 3],
                       atol=1e-12)


def test_sphere_above_the_floor_against_the_exact_factors():
    """The swimmer's Stokes mobility plus the blob correction (394 blobs) at h/a = 2 against
    O'Neill's parallel and Brenner's normal translation (within 1 %)."""
    body = blob_body(Sphere(1.0), spacing=0.5)
    free = sphere_swimmer()
    M = free.M11 + correction_at(body, 2.0, [0.0, 0.0, 1.0])[:3, :3]
    # the parallel mobility of the free-to-rotate sphere: invert the exact 2x2 resistance
    ex = EXACT_PARALLEL[2.0]
    D = np.array([[6 * np.pi * ex["translation"], 8 * np.pi * ex["coupling"]],
                  [8 * np.pi * ex["coupling"], 8 * np.pi * ex["rotation"]]])
    parallel = np.linalg.inv(D)[0, 0]
    assert M[0, 0] == pytest.approx(parallel, rel=0.01)
    assert M[2, 2] == pytest.approx(1 / (6 * np.pi * brenner_normal(2.0)), rel=0.01)


def test_a_torque_near_the_floor_rolls_the_sphere(sphere_table):
    """A torque about +y (bottom moving to -x) drives a sphere to +x, like a wheel on the floor
    (Goldman, Cox & Brenner 1967: the coupling has the rolling sense)."""
    fl = Floor(sphere_swimmer(), sphere_table, shape=Sphere(1.0))
    M = fl.mobility(np.array([0.0, 0.0, 1.5]), np.eye(3))
    assert M[0, 4] > 0 and M[1, 3] < 0
    assert M[0, 4] == pytest.approx(-M[1, 3], rel=0.05)


def _energy(fl, x, R):
    h = fl.heights(x, R)
    return fl.repulsion.strength * float(fl.areas @ np.exp(-h / fl.repulsion.range))


def test_repulsion_is_minus_the_gradient_of_its_potential(spheroid_table):
    fl = Floor(sphere_swimmer(), spheroid_table, shape=SPHEROID,
               repulsion=Repulsion(0.2, 0.1))
    R = Rotation.from_rotvec([0.4, 0.7, -0.2]).as_matrix()
    x = np.array([0.3, -0.1, 0.0])
    x[2] = 0.15 - fl.gap(np.array([0.0, 0.0, 0.0]), R)
    f, tau = fl.wrench(x, R)
    eps = 1e-6
    dz = (_energy(fl, x + [0, 0, eps], R) - _energy(fl, x - [0, 0, eps], R)) / (2 * eps)
    assert (R @ f)[2] == pytest.approx(-dz, rel=1e-6)
    assert np.allclose((R @ f)[:2], 0.0, atol=1e-12)
    for k in range(3):
        e = np.zeros(3)
        e[k] = eps
        up = _energy(fl, x, R @ Rotation.from_rotvec(e).as_matrix())
        dn = _energy(fl, x, R @ Rotation.from_rotvec(-e).as_matrix())
        assert tau[k] == pytest.approx(-(up - dn) / (2 * eps), rel=1e-5, abs=1e-9)


def test_a_heavy_sphere_settles_where_repulsion_balances_its_weight(sphere_table):
    sw = sphere_swimmer(magnetisation=(0.0, 0.0, 1.0))
    rep = Repulsion(0.1, 0.2)
    fl = Floor(sw, sphere_table, z=0.0, shape=Sphere(1.0), repulsion=rep)
    loads = Loads(gamma=0.05, eps_b=-0.5)  # force gamma eps_b/(1 + eps_b) = -0.05 (sinks)
    weight = -loads.force_coefficient

    def excess(g):
        return rep.forces(fl.heights([0, 0, 1.0 + g], np.eye(3)), fl.areas).sum() - weight

    g_star = brentq(excess, 1e-3, 1.0)
    field = MovingAxisField(AxisPath.fixed(), Ma=0.01, cos_psi=1.0)  # a steady field along z
    run = simulate_moving_axis(sw, field, t_end=3000.0, x0=[0, 0, 2.0], wall=fl, loads=loads,
                               n_out=31, rtol=1e-8, atol=1e-10)
    assert run.success
    gap_end = fl.gap(run.x[-1], np.eye(3))
    assert gap_end == pytest.approx(g_star, abs=1e-3)
    assert g_star > 0.3  # the table's range: the test stays where the table was built
    # it sank monotonically
    assert np.all(np.diff(run.x[:, 2]) <= 1e-9)


def test_floor_refuses_bad_input(sphere_table):
    sw = sphere_swimmer()
    with pytest.raises(InputError, match="finite"):
        Floor(sw, sphere_table, z=math.nan, shape=Sphere(1.0))
    with pytest.raises(InputError, match="M11"):
        Floor(Swimmer.from_mobility(sw.M12, sw.M22, [1, 0, 0]),
              sphere_table, shape=Sphere(1.0))
    with pytest.raises(InputError, match="> 0"):
        Repulsion(0.0, 0.05)
    with pytest.raises(InputError, match="> 0"):
        Repulsion(0.1, math.inf)
    fl = Floor(sw, sphere_table, z=1.0, shape=Sphere(1.0))
    with pytest.raises(InputError, match="the body would cut the wall"):
        fl.check_pose(np.array([0.0, 0.0, 1.5]), np.eye(3))
    with pytest.raises(InputError, match="3 polar and 6 azimuthal"):
        floor_table(Sphere(1.0), n_theta=2, n_phi=4)


@pytest.fixture
def fake_cache(monkeypatch, sphere_table):
    """The CLI's floor without building swimmer A's table: any shape gets the sphere's table
    (the CLI tests check the plumbing, not the hydrodynamics)."""
    monkeypatch.setattr(floor_mod, "cached_floor_table", lambda shape, **kw: sphere_table)


def test_wall_from_args(fake_cache):
    sw = load_swimmer("A")
    ns = argparse.Namespace(wall=-2.0, wall_repulsion="0.3,0.02")
    fl = _wall.wall_from_args(ns, sw)
    assert fl.z == -2.0 and fl.repulsion == Repulsion(0.3, 0.02)
    assert _wall.wall_from_args(argparse.Namespace(wall=None, wall_repulsion=None), sw) is None
    fl = _wall.wall_from_args(argparse.Namespace(wall=0.5, wall_repulsion=None), sw)
    assert fl.z == 0.5 and fl.repulsion == Repulsion()
    with pytest.raises(InputError, match="goes with --wall"):
        _wall.wall_from_args(argparse.Namespace(wall=None, wall_repulsion="1,1"), sw)
    with pytest.raises(InputError, match="must be > 0"):
        _wall.wall_from_args(argparse.Namespace(wall=0.0, wall_repulsion="1,-1"), sw)
    p = argparse.ArgumentParser()
    _wall.add_wall_option(p)
    assert p.parse_args(["--wall=1e-3"]).wall == 1e-3


def test_wall_run_json(fake_cache, capsys):
    code = main(["wall", "run", "A", "--Ma=0.03", "--cos-psi=0.01", "--wall=-2", "--turns=1",
                 "--json"])
    out, err = capsys.readouterr()
    assert code in (0, None), err
    d = json.loads(out)
    for key in ("height_min", "height_final", "drift_velocity", "gap_min", "mean_velocity"):
        assert key in d
    assert d["success"] and d["height_min"] > 0 and d["gap_min"] > 0

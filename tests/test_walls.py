"""Issue 30 items 1-3 (walls brief): Blake's image system, the wall BEM, the Rotne-Prager-Blake
multiblobs, the exact sphere-wall references, the pose table and the ``hydro --wall-height`` CLI.

References: Brenner (1961) normal series and Jeffery (1915) normal rotation (implemented in
:mod:`symswim.fluid.sphere_wall`, checked here against their known limits); the exact parallel
drag factors (O'Neill 1964, Dean & O'Neill 1963, tabulated by Goldman, Cox & Brenner 1967) at
the values of :data:`symswim.fluid.EXACT_PARALLEL`; Faxen's series for h/a >= 3.
"""

import json
import math

import numpy as np
import pytest

from symswim import hydro
from symswim.cli import main
from symswim.errors import InputError
from symswim.fluid import (
    EXACT_PARALLEL,
    GradedSphere,
    Wall,
    blake_image_sum,
    blake_tensor,
    blob_body,
    blob_resistance,
    brenner_normal,
    far_field_rotation,
    faxen_parallel,
    goldman_near_contact,
    jeffery_normal_rotation,
    mobility_at,
    pose_table,
    rpb_mobility,
    rpy_mobility,
    single_blob_mobility,
    sphere_factors,
    sphere_references,
    table_error,
    wall_resistance,
)
from symswim.shapes import Sphere, Spheroid

RNG = np.random.default_rng(30)


def _image(x, y):
    return blake_image_sum(np.asarray(x, float)[None], np.asarray(y, float)[None, None],
                           np.ones((1, 1)))[0] / (8 * math.pi)


def _laplacian(f, x, step):
    out = -6.0 * f(x)
    for k in range(3):
        e = np.zeros(3)
        e[k] = step
        out = out + f(x + e) + f(x - e)
    return out / step**2


def _factors(res):
    return sphere_factors(res.D11, res.D12, res.D22)


def _check_sphere(f, h, tol):
    ref = sphere_references(h)
    for key in ("normal", "translation", "rotation", "spin"):
        assert f[key] == pytest.approx(ref[key], rel=tol), key


# -- Blake's image system ---------------------------------------------------------------------
def test_blake_no_slip_reciprocity_and_incompressibility():
    for _ in range(5):
        y = RNG.normal(size=3)
        y[2] = abs(y[2]) + 0.2
        x = RNG.normal(size=3)
        x[2] = abs(x[2]) + 0.2
        scale = np.abs(blake_tensor(x, y)).max()
        on_wall = x * [1.0, 1.0, 0.0]
        assert np.abs(blake_tensor(on_wall, y)).max() < 1e-14 * scale
        assert np.allclose(blake_tensor(x, y), blake_tensor(y, x).T, atol=1e-14 * scale)
        s = 1e-5  # divergence in x of each column, by central differences
        div = sum((blake_tensor(x + s * e, y) - blake_tensor(x - s * e, y))[k] / (2 * s)
                  for k, e in enumerate(np.eye(3)))
        assert np.abs(div).max() < 1e-6 * scale


def test_blake_image_fades_far_from_the_wall():
    """The image part relative to the Stokeslet falls like (distance / height)."""
    x, y = np.array([0.5, 0.0, 100.0]), np.array([0.0, 0.0, 100.0])
    free = np.linalg.norm(blake_tensor(x, y) - _image(x, y))
    assert np.linalg.norm(_image(x, y)) / free < 0.01


# -- Rotne-Prager-Blake -----------------------------------------------------------------------
@pytest.mark.parametrize("same", [False, True])
def test_rpb_wall_part_is_blake_smeared_by_faxen(same):
    """Swan & Brady's wall correction = (1 + a^2/6 L_x)(1 + a^2/6 L_y) Blake's image, the
    Laplacians by finite differences (an independent construction)."""
    a = 0.3
    xi = np.array([0.2, 0.1, 1.0])
    xj = xi.copy() if same else np.array([-0.4, 0.5, 1.4])
    pos = [xi] if same else [xi, xj]
    N = rpb_mobility(pos, a) - rpy_mobility(pos, a)
    blk = N[:3, :3] if same else N[:3, 3:]
    s = 1e-2
    ref = _image(xi, xj) + a * a / 6 * (_laplacian(lambda x: _image(x, xj), xi, s)
                                        + _laplacian(lambda y: _image(xi, y), xj, s)) \
        + a**4 / 36 * _laplacian(lambda x: _laplacian(lambda y: _image(x, y), xj, 2 * s), xi, 2 * s)
    assert np.abs(blk - ref).max() < 1e-5 * np.abs(ref).max()


def test_rpb_is_symmetric_positive_definite():
    x = RNG.uniform(-2, 2, size=(30, 3))
    x[:, 2] = RNG.uniform(0.3, 3.0, size=30)
    N = rpb_mobility(x, 0.3)
    assert np.allclose(N, N.T, atol=1e-14)
    assert np.linalg.eigvalsh(N).min() > 0


def test_rpb_refuses_a_blob_in_the_wall():
    with pytest.raises(InputError, match="blob radius"):
        rpb_mobility([[0.0, 0.0, 0.2]], 0.3)


def test_single_blob_matches_the_far_field_series():
    h = 5.0
    M = single_blob_mobility(h)
    ff = far_field_rotation(h)
    assert M[3, 3] * 8 * math.pi == pytest.approx(ff["rotation_parallel"], rel=1e-12)
    assert M[5, 5] * 8 * math.pi == pytest.approx(ff["rotation_normal"], rel=1e-12)
    assert M[4, 0] * 6 * math.pi == pytest.approx(ff["coupling"], rel=1e-12)
    # translation: Faxen's series to O(eps^3) (RPB lacks Faxen's eps^4 term)
    assert M[0, 0] * 6 * math.pi == pytest.approx(faxen_parallel(h), abs=0.2 / h**4)
    assert np.allclose(M, M.T)
    assert M[0, 4] > 0  # a torque about y moves the sphere along +x: it rolls along the floor


def test_bem_coupling_has_the_rolling_sign():
    """The BEM's coupling mobility has the sign of Swan & Brady's (a sphere pushed along x turns
    about +y, rolling on the wall)."""
    M11, M12, M22 = wall_resistance(Sphere(1.0), height=2.0, panels=120).mobility()
    assert M12[0, 1] > 0 and M12[1, 0] < 0


# -- the references ---------------------------------------------------------------------------
def test_references_have_their_known_limits():
    assert brenner_normal(200.0) - 1 == pytest.approx(9 / 8 / 200, rel=0.01)  # Lorentz 1907
    assert jeffery_normal_rotation(20.0) - 1 == pytest.approx(1 / 8 / 20**3, rel=0.01)
    # the exact parallel values approach Faxen's series far out, the asymptotics near contact
    assert 1 / faxen_parallel(5.0) == pytest.approx(EXACT_PARALLEL[5.0]["translation"], rel=1e-4)
    assert 1 / faxen_parallel(3.0) == pytest.approx(EXACT_PARALLEL[3.0]["translation"], rel=1e-3)
    near = goldman_near_contact(1.1)
    assert near["translation"] == pytest.approx(EXACT_PARALLEL[1.1]["translation"], rel=0.05)
    assert near["rotation"] == pytest.approx(EXACT_PARALLEL[1.1]["rotation"], rel=0.15)
    with pytest.raises(InputError, match="above 1"):
        brenner_normal(1.0)


# -- the wall BEM -----------------------------------------------------------------------------
@pytest.mark.parametrize("h", [1.5, 2.0, 5.0])
def test_bem_sphere_meets_the_exact_results(h):
    res = wall_resistance(Sphere(1.0), height=h, panels=300)
    assert res.success and res.error_estimate < 0.01
    _check_sphere(_factors(res), h, 0.01)
    if h >= 3:
        assert _factors(res)["translation"] == pytest.approx(1 / faxen_parallel(h), rel=0.01)


@pytest.mark.slow
def test_bem_sphere_near_contact_with_graded_panels():
    """h/a = 1.1: 1444 panels graded towards the gap (about a minute)."""
    res = wall_resistance(GradedSphere(1.0, zoom=0.3), height=1.1, panels=1200)
    _check_sphere(_factors(res), 1.1, 0.01)


def test_bem_far_from_the_wall_tends_to_free_space():
    free = hydro.resistance(Sphere(1.0), panels=120)
    gaps = []
    for H in (20.0, 200.0):
        res = wall_resistance(Sphere(1.0), height=H, panels=120)
        gaps.append(hydro.relative_frobenius(res.D, free.D))
    assert gaps[1] < 0.1 * gaps[0] and gaps[1] < 0.005


def test_bem_rejects_a_body_in_the_wall():
    with pytest.raises(InputError, match="would cut the wall"):
        wall_resistance(Spheroid(2.0, 1.0), height=1.5, tilt=90.0, panels=60)
    with pytest.raises(InputError, match="finite"):
        Wall(2.0, tilt=math.nan)


# -- the blobs --------------------------------------------------------------------------------
def test_blobs_meet_the_exact_results_at_394_blobs_from_two_radii():
    body = blob_body(Sphere(1.0), spacing=0.5)
    assert len(body.positions) == 394
    for h in (2.0, 5.0):
        res = blob_resistance(body, wall=Wall(h))
        _check_sphere(_factors(res), h, 0.01)


@pytest.mark.slow
def test_blobs_meet_the_exact_results_at_970_blobs():
    """Down to h/a = 1.1 (394 blobs miss 1 % there: 4.4 % normal, 2 % parallel)."""
    body = blob_body(Sphere(1.0), spacing=0.3)
    assert len(body.positions) == 970
    for h in (1.1, 1.5, 2.0, 5.0):
        res = blob_resistance(body, wall=Wall(h))
        _check_sphere(_factors(res), h, 0.01)


def test_blobs_far_from_the_wall_tend_to_free_space():
    body = blob_body(Sphere(1.0), spacing=0.6)
    free = blob_resistance(body)
    far = blob_resistance(body, wall=Wall(500.0))
    assert np.linalg.norm(far.D11 - free.D11) / np.linalg.norm(free.D11) < 0.003
    assert free.D11[0, 0] / (6 * math.pi) == pytest.approx(1.0, rel=0.01)


def test_blobs_report_a_blob_in_the_wall():
    res = blob_resistance(blob_body(Sphere(1.0), spacing=1.0), wall=Wall(1.05))
    assert not res.success and "refine the blobs" in res.message


def test_bem_and_blobs_agree_for_a_tilted_spheroid():
    """Both methods, same pose (tilt 30 deg, gap 0.6): the 6x6 drag within 2 % (measured
    1.5 % at 250 panels / 506 blobs, 0.6 % at 834 blobs)."""
    shape = Spheroid(2.0, 1.0)
    from symswim.fluid import contact_height

    H = contact_height(shape, 30.0) + 0.6
    bem = wall_resistance(shape, height=H, tilt=30.0, panels=250)
    blobs = blob_resistance(blob_body(shape, spacing=0.5), wall=Wall(H, 30.0))
    D_blob = np.block([[blobs.D11, blobs.D12], [blobs.D12.T, blobs.D22]])
    assert hydro.relative_frobenius(D_blob, bem.D) < 0.02
    assert abs(bem.D11[0, 2]) > 0.01 * bem.D11[0, 0]  # the tilt couples x and z


# -- the pose table ---------------------------------------------------------------------------
def test_table_reproduces_its_nodes_and_meets_its_measured_bound():
    shape = Spheroid(2.0, 1.0)
    t = pose_table(shape, gap_range=(0.5, 4.0), n_gaps=5, n_tilts=8, spacing=1.0)
    H = t.contact_height(t.tilts[2]) + t.gaps[1]
    direct = mobility_at(shape, H, t.tilts[2], spacing=1.0)
    assert np.allclose(t.mobility(H, t.tilts[2]), direct, rtol=1e-9,
                       atol=1e-12)
    err = table_error(t, shape, max_poses=3)
    assert err.success and err.max_error < 0.03
    with pytest.raises(InputError, match="outside the table"):
        t.mobility(t.contact_height(0.0) + 10.0, 0.0)


# -- the CLI ----------------------------------------------------------------------------------
def test_cli_wall_json(capsys):
    code = main(["hydro", "beads", "--centres=0,0,0", "--radii=1", "--wall-height=2",
                 "--tilt=15", "--panels=200", "--max-panels=400", "--tolerance=0.02", "--json"])
    out, _ = capsys.readouterr()
    assert code == 0
    d = json.loads(out)
    assert {"wall_height", "tilt", "M11", "M12", "M22", "D11", "D12", "D22"} <= set(d)
    assert d["wall_height"] == 2.0 and d["tilt"] == 15.0
    assert d["reference_point"] == [0.0, 0.0, 2.0]
    assert np.array(d["D11"])[2, 2] / (6 * math.pi) == pytest.approx(brenner_normal(2.0), rel=0.01)
    M = np.array(d["M11"])
    assert M[0, 0] > M[2, 2] > 0


def test_shipped_tables_serve_a_fresh_installation(tmp_path, monkeypatch):
    """Swimmer A's default floor table is shipped (symswim/fluid/tables): with an empty user
    cache ``floor_for`` reads it instead of spending minutes of blob solves and writes nothing;
    and the shipped table is A's: an entry on its nodes equals a direct blob solve of A's shape
    at that pose (the same computation, so to round-off; 1e-8 relative is the margin)."""
    from symswim import load_swimmer
    from symswim.fluid.blobs import blob_body
    from symswim.fluid.floor import (
        DEFAULT_TABLE,
        SHIPPED_TABLES,
        correction_at,
        direction_nodes,
        floor_for,
        frame_with_normal,
    )
    from symswim.shapes import shape_from_geometry

    monkeypatch.setenv("SYMSWIM_CACHE", str(tmp_path))
    A = load_swimmer("A")
    wall = floor_for(A, z=-3.0)
    assert wall.table.message == "read from the cache"
    assert not any(tmp_path.rglob("*.npz"))
    assert any(SHIPPED_TABLES.glob("floormap-*.npz"))
    n = direction_nodes(DEFAULT_TABLE["n_theta"], DEFAULT_TABLE["n_phi"])[2, 5]
    g = float(wall.table.gaps[3])
    H = g - wall.gap(np.zeros(3), frame_with_normal(n)) - wall.z  # the pose at gap g
    shape = shape_from_geometry(dict(A.metadata["geometry"]))
    direct = correction_at(blob_body(shape, spacing=DEFAULT_TABLE["spacing"]), H, n)
    assert np.linalg.norm(wall.table.values[3, 2, 5] - direct) < 1e-8 * np.linalg.norm(direct)

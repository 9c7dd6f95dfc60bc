"""Issue 29 item 1: the strain couplings of the BEM against closed forms (a sphere: no strain
response; spheroids: Jeffery 1922 and Bretherton 1962), the orbit integration against the
closed-form period, a body of revolution (capped rod) whose constant from the couplings must
match its simulated period, the mirror image of swimmer A's helix reversing the chiral drift,
the [strain] table and the CLI (``hydro spheroid --strain``, ``flow orbit``)."""

from __future__ import annotations

import json
import math
from types import MappingProxyType

import numpy as np
import pytest

from symswim.cli import main
from symswim.fluid.jeffery import (
    AxialSpheroid,
    bretherton_constant,
    bretherton_from_couplings,
    bretherton_from_period,
    jeffery_period,
    rotation_coupling_reference,
)
from symswim.fluid.linear import (
    flow_orbit,
    parse_flow,
    read_strain,
    simple_shear,
    strain_from_table,
    strain_table,
)
from symswim.hydro import STRAIN_BASIS, StrainCouplings, resistance
from symswim.shapes import Helix, Sphere

#: Swimmer A's helix (appendix A of the paper, A.toml's [geometry]); negative pitch: its mirror
A_HELIX = dict(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343)


@pytest.fixture(scope="module")
def sphere():
    return resistance(Sphere(1.0), panels=200, strain=True)


@pytest.fixture(scope="module")
def spheroids():
    return {r: resistance(AxialSpheroid(r), panels=300, strain=True) for r in (2.0, 5.0, 0.5, 0.2)}


def test_strain_basis_is_orthonormal_symmetric_and_trace_free():
    gram = np.einsum("aij,bij->ab", STRAIN_BASIS, STRAIN_BASIS)
    assert np.allclose(gram, np.eye(5), atol=1e-14)
    assert np.allclose(STRAIN_BASIS, STRAIN_BASIS.transpose(0, 2, 1))
    assert np.allclose(np.trace(STRAIN_BASIS, axis1=1, axis2=2), 0.0)


def test_a_sphere_moves_with_the_flow_and_turns_at_half_the_vorticity(sphere):
    """Stokes/Faxen: a free sphere in a linear flow translates with the local velocity and
    rotates with Omega = vorticity / 2; the strain does nothing (|G|, |H| ~ h^2 -> 0)."""
    assert sphere.success and sphere.strain.success
    flow = simple_shear(1.0)
    q = sphere.strain.response(flow.E)
    assert np.abs(q[3:]).max() < 1e-3   # omega - Omega, the bound
    assert np.abs(q[:3]).max() < 1e-3   # V - u(x0)
    assert np.abs(sphere.strain.matrix).max() < 1e-2  # every strain (the mesh's poles: 4e-3)


@pytest.mark.parametrize("r", [2.0, 5.0, 0.5, 0.2])
def test_spheroids_give_jeffery_and_bretherton(spheroids, r):
    """Jeffery (1922): T = 2 pi (r + 1/r) / gamma within 1 %; Bretherton's constant
    (r^2 - 1)/(r^2 + 1) from the couplings within 1 % of the largest |B| (=1); the rotational
    coupling is Jeffery's (residual < 1 %); no translation (fore-aft symmetry)."""
    res = spheroids[r]
    assert res.success and res.strain.error_estimate < 0.01
    fit = bretherton_from_couplings(res.strain)
    assert abs(fit["bretherton"] - bretherton_constant(r)) < 0.01
    assert fit["residual"] < 0.01
    orbit = flow_orbit(res.strain, simple_shear(2.0))
    assert orbit.success
    assert abs(orbit.period / jeffery_period(r, 2.0) - 1) < 0.01
    assert abs(orbit.bretherton_period - abs(bretherton_constant(r))) < 0.01
    assert np.abs(res.strain.matrix[:3]).max() < 1e-3


def test_the_orbit_integrator_reproduces_the_closed_form_period():
    """Exact Bretherton couplings H = B p x (E p) (no BEM): the period of the integrated orbit
    is 4 pi / (gamma sqrt(1 - B^2)) to 1e-6, from any initial orientation, also in a flow
    turned in space."""
    B = 0.7
    matrix = np.vstack([np.zeros((3, 5)), B * rotation_coupling_reference()])
    c = StrainCouplings(success=True, message="", matrix=matrix, error_estimate=0.0,
                        errors=MappingProxyType({}), reference_point=np.zeros(3), size=1.0,
                        levels=())
    T = 4 * math.pi / (3.0 * math.sqrt(1 - B * B))
    tilt = np.array([[1.0, 0, 0], [0, math.cos(0.4), -math.sin(0.4)],
                     [0, math.sin(0.4), math.cos(0.4)]])
    for init in (None, tilt):
        o = flow_orbit(c, simple_shear(3.0), initial=init, turns=3)
        assert o.success and abs(o.period / T - 1) < 1e-6
        assert abs(o.bretherton_period - B) < 1e-6
    turned = simple_shear(3.0, flow=(0.0, 0.0, 1.0), gradient=(1.0, 0.0, 0.0))
    assert abs(flow_orbit(c, turned).period / T - 1) < 1e-6
    assert abs(bretherton_from_period(jeffery_period(3.0, 1.0), 1.0) - 0.8) < 1e-12


def test_couplings_shift_like_a_solve_about_the_new_point(spheroids):
    """``about`` (rigid kinematics) equals the BEM solved about the shifted point (the same
    discrete system, so to round-off)."""
    shape = AxialSpheroid(2.0)
    point = [0.3, -0.2, 0.5]
    direct = resistance(shape, panels=80, strain=True, reference_point=point).strain
    shifted = resistance(shape, panels=80, strain=True).strain.about(point)
    assert np.allclose(shifted.matrix, direct.matrix, atol=1e-9)


def test_a_capped_rod_constant_from_its_couplings_matches_its_orbit():
    """A body of revolution (a capped rod of aspect 5: swimmer-style helix of vanishing helix
    radius) obeys Bretherton's equation: the constant from the couplings and the one its
    simulated period implies agree to 1e-3."""
    rod = Helix(helix_radius=0.002, pitch=1000.0, arc_length=4.0, section_radius=0.5)
    res = resistance(rod, panels=300, strain=True)
    orbit = flow_orbit(res.strain, simple_shear(1.0))
    assert orbit.success and orbit.residual < 0.01
    assert abs(orbit.bretherton - orbit.bretherton_period) < 1e-3
    assert 0.85 < orbit.bretherton < 0.95  # 0.8976 at 600 panels (results/flows/table.md)


@pytest.fixture(scope="module")
def helices():
    """Swimmer A's helix and its mirror image (pitch reversed: the reflection z -> -z)."""
    return {s: resistance(Helix(**{**A_HELIX, "pitch": s * A_HELIX["pitch"]}), panels=300,
                          strain=True) for s in (1, -1)}


def test_the_mirror_image_reverses_the_chiral_drift(helices):
    """Marcos et al. (PRL 102, 158103, 2009): the drift is perpendicular to the shear plane
    and its direction depends on the chirality and on the sign of the shear. Two independent
    BEM solves (the helix and its mirror): the drift along the vorticity axis reverses, with
    the same size to 2 %; reversing the shear reverses it too; in-plane drift is smaller."""
    mirror = np.diag([1.0, 1.0, -1.0])  # z -> -z maps the helix to its mirror, the shear to itself
    start = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # axis along flow
    drift = {}
    for s, res in helices.items():
        init = start if s > 0 else mirror @ start @ mirror  # the mirrored start
        for sign in (1, -1):
            flow = simple_shear(1.0, flow=(sign, 0.0, 0.0))
            drift[s, sign] = flow_orbit(res.strain, flow, initial=init).drift
    dz = drift[1, 1][2]
    assert abs(dz) > 1e-4
    assert abs(drift[-1, 1][2] + dz) < 0.02 * abs(dz)
    assert abs(drift[1, -1][2] + dz) < 0.02 * abs(dz)
    assert abs(drift[1, 1][0]) < abs(dz) and abs(drift[1, 1][1]) < abs(dz)


def test_the_strain_table_round_trips(sphere, spheroids, tmp_path):
    c = spheroids[2.0].strain
    back = strain_from_table(strain_table(c))
    assert np.allclose(back.matrix, c.matrix, atol=1e-15)
    assert np.allclose(back.rotation, c.rotation) and np.allclose(back.translation, c.translation)


def test_parse_flow_kinds():
    assert parse_flow("shear:2").E[0, 1] == 1.0
    assert parse_flow("uniform:1,2,3").U.tolist() == [1.0, 2.0, 3.0]
    assert np.allclose(parse_flow("rotation:1").velocity([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0])


def test_cli_hydro_spheroid_strain_and_flow_orbit(tmp_path, capsys):
    """``hydro spheroid --aspect=2 --strain --out`` then ``flow orbit --shear``: the keys
    ``period`` and ``bretherton`` within 1 % of Jeffery's closed forms."""
    out = tmp_path / "s2.toml"
    assert main(["hydro", "spheroid", "--aspect=2", "--strain", "--panels=200",
                 "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["strain"]) >= {"translation", "rotation", "error_estimate"}
    assert "[strain]" in out.read_text()
    assert read_strain(out).matrix.shape == (6, 5)
    assert main(["flow", "orbit", str(out), "--shear=0.5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["success"] and d["flow"] == "shear:0.5"
    assert abs(d["period"] / jeffery_period(2.0, 0.5) - 1) < 0.01
    assert abs(d["bretherton"] - 0.6) < 0.01
    assert main(["flow", "orbit", str(out), "--flow=rotation:2"]) == 0
    assert "period 3.14159" in capsys.readouterr().out  # rigid rotation: 2 pi / rate


def test_the_strain_columns_leave_the_drag_unchanged():
    """The five strain right-hand sides share the factorisation: the drag is that of before
    (to round-off)."""
    shape = AxialSpheroid(2.0)
    plain = resistance(shape, panels=80)
    with_strain = resistance(shape, panels=80, strain=True)
    assert plain.strain is None and "strain" not in plain.as_dict()
    diff = np.linalg.norm(with_strain.D - plain.D) / np.linalg.norm(plain.D)
    assert diff < 1e-13, diff


# -- shear over a no-slip floor (session 7) -----------------------------------------------------
#: Goldman, Cox & Brenner (Chem. Eng. Sci. 22, 653, 1967), a sphere held in shear over a wall:
#: h/a = cosh(alpha), f* = F / (6 pi a h gamma), t* = T / (4 pi a^3 gamma) (their table, as
#: listed by public table-interpolation code citing the paper; bench/bench_flows_floor.py)
GCB = ((3.7622, 1.1671, 0.99711), (2.3524, 1.2780, 0.99010), (1.5431, 1.4391, 0.97419))


@pytest.fixture(scope="module")
def blob_sphere():
    from symswim.fluid.blobs import blob_body

    return blob_body(Sphere(1.0), spacing=0.35)


@pytest.mark.parametrize("h, f_star, t_star", GCB)
def test_the_blob_sphere_in_floor_shear_is_goldman_cox_brenner(blob_sphere, h, f_star, t_star):
    """The held sphere's force and torque within 0.5 % of GCB (the blob model's own error in
    free space is about 0.3 %), and the free sphere slower than the free-space response."""
    from symswim.fluid.flows import floor_shear_response

    r = floor_shear_response(blob_sphere, height=h)
    assert r.force[0] / (6 * math.pi * h) == pytest.approx(f_star, rel=5e-3)
    assert r.torque[1] / (4 * math.pi) == pytest.approx(t_star, rel=5e-3)
    # the other components vanish by symmetry, to the blob mesh's asymmetry (about 1e-5)
    side = abs(r.force[1]) + abs(r.force[2]) + abs(r.torque[0]) + abs(r.torque[2])
    assert side < 1e-4 * abs(r.force[0])
    assert r.velocity[0] < h * 0.999 and r.rotation[1] < 0.5 * 0.999
    assert r.velocity_free[0] == pytest.approx(h, rel=2e-3)
    assert r.rotation_free[1] == pytest.approx(0.5, rel=5e-3)


def test_the_free_sphere_far_from_the_floor_follows_the_reflections(blob_sphere):
    """h/a = 10.0677: U / (gamma h) and 2 Omega / gamma against 1 - 5/16 (a/h)^3 (the far-field
    reflection result), to 3e-4."""
    from symswim.fluid.flows import floor_shear_response

    h = 10.0677
    r = floor_shear_response(blob_sphere, height=h)
    assert r.velocity[0] / h == pytest.approx(1 - 5 / 16 / h**3, abs=3e-4)
    assert 2 * r.rotation[1] == pytest.approx(1 - 5 / 16 / h**3, abs=3e-3)
    low = floor_shear_response(blob_sphere, height=1.0)
    assert not low.success and "less than a blob radius" in low.message


def test_a_flow_over_a_floor_must_vanish_on_it():
    """The floor's shear passes check_wall at its own floor and not at another; a rotation, a
    uniform flow, a shear with its gradient along the floor and a pipe are refused."""
    from types import SimpleNamespace

    from symswim import load_swimmer
    from symswim.environment import Environment
    from symswim.errors import InputError
    from symswim.fluid.flows import floor_shear, pipe_flow, with_strain

    S = with_strain(load_swimmer("A"), _zero_couplings())
    floor = SimpleNamespace(z=-3.0, mobility=None, wrench=None, check_pose=None)
    assert Environment(S, flow=floor_shear(0.01, z=-3.0), wall=floor).flow is not None
    for flow in (floor_shear(0.01, z=0.0), parse_flow("rotation:0.01"),
                 parse_flow("uniform:0,0,1e-3"), simple_shear(0.01), pipe_flow(1e-3, 30.0)):
        with pytest.raises(InputError, match="does not vanish on the floor"):
            Environment(S, flow=flow, wall=floor)
    Environment(S, flow=parse_flow("uniform:0,0,0"), wall=floor)           # no flow at all
    Environment(S, flow=parse_flow("rotation:0.01"), wall=SimpleNamespace())  # not a floor


def test_shear_with_a_wall_on_the_command_line_is_the_floors_shear():
    import argparse

    from symswim import load_swimmer
    from symswim.commands._common import Driving
    from symswim.commands._flow import flow_from_args

    a = argparse.Namespace(flow="shear:0.01", flow_direction=None, flow_gradient=None,
                           wall=-3.0)
    f = flow_from_args(a, load_swimmer("A"), Driving(0.02))
    assert f.velocity([1.0, 2.0, -3.0]).tolist() == [0.0, 0.0, 0.0]
    assert f.velocity([1.0, 2.0, -1.0]).tolist() == [0.02, 0.0, 0.0]


def _zero_couplings():
    return StrainCouplings(success=True, message="", matrix=np.zeros((6, 5)),
                           error_estimate=0.0, errors=MappingProxyType({}),
                           reference_point=np.zeros(3), size=math.nan, levels=())

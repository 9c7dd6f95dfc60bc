"""Issue 32, part A: silent wrong answers that now give a right answer (the refusals are rows
of ``tests/badinput/hardening.py``).

* A loaded case with no relative equilibrium says so (it used to fall back to the load-free
  solver); checked against an independent multi-start solve of the six loaded equations.
* The README's gravity example runs in text mode and prints every equilibrium.
* A field turning on a cone about ``x`` is replayed as exactly as one about ``z`` (checked
  against the rotating-frame model turned by the rotation that takes ``z`` to ``x``); the
  protocols symswim writes (cones about ``z``) keep the scheme about ``z``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import root

from symswim import dynamics as dy
from symswim import load_swimmer
from symswim import protocol as pr
from symswim.cli import main
from symswim.kinematics import quat_to_rot, rot_to_quat
from symswim.loads import Loads, gravity_matrices, solve_loaded
from symswim.swimmer import Physical

PHYS = Physical(length=2e-5, moment=1e-12)  # illustrative data, as in tests/test_protocol.py
#: the cyclic rotation e_z -> e_x, e_x -> e_y, e_y -> e_z (right-handed)
G = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# -- loads: an empty result is a result ------------------------------------------------------
def _loaded_roots(sw, loads, Ma, cp, *, n_starts=400, seed=0):
    """Independent of symswim.loads' quartic: the six equations ``(Ma I - sigma K) e3 = P B,
    e3 . B = cos psi, |e3| = |B| = 1`` solved by Powell's method from random starts."""
    K = gravity_matrices(sw, loads).K
    AM = Ma * np.eye(3) - loads.sigma * K
    P = np.asarray(sw.P)

    def eqs(x):
        e3, B = x[:3], x[3:]
        return np.concatenate([AM @ e3 - P @ B, [e3 @ B - cp, e3 @ e3 - 1, B @ B - 1]])

    starts = np.random.default_rng(seed).normal(size=(n_starts, 2, 3))
    starts /= np.linalg.norm(starts, axis=2, keepdims=True)    # unit e3 and B
    found = []
    for x0 in starts.reshape(n_starts, 6):
        x = root(eqs, x0, method="hybr", tol=1e-14).x
        new = all(np.max(np.abs(x - y)) > 1e-6 for y in found)
        if new and np.max(np.abs(eqs(x))) < 1e-10:
            found.append(x)
    return found


def test_loaded_case_without_equilibrium_says_so(capsys):
    # issue 32: this case printed the 4 load-free equilibria (2 stable, v_ax 9.1e-4)
    sw = load_swimmer("A")
    loads = Loads(gamma=0.1, eps_b=-0.888)
    res = solve_loaded(sw, Ma=0.033, cos_psi=0.0, loads=loads)
    assert res.count == 0 and "no relative equilibrium" in res.message
    assert _loaded_roots(sw, loads, 0.033, 0.0) == []
    # the multi-start solver does find the 4 neutral equilibria there (it can fail only by
    # missing roots, not by inventing them)
    assert len(_loaded_roots(sw, Loads(), 0.033, 0.0)) == 4
    argv = ["equilibria", "A", "--Ma=0.033", "--cos-psi=0", "--gamma=0.1", "--eps-b=-0.888"]
    code, out, err = run(capsys, *argv, "--json")
    d = json.loads(out)
    assert code == 0 and d["count"] == 0 and d["equilibria"] == [] and d["gamma"] == 0.1
    assert "no relative equilibrium" in d["message"] and d["continuum"] is False
    code, out, err = run(capsys, *argv)
    assert code == 0 and "0 equilibria" in out and "no relative equilibrium" in out


@pytest.mark.parametrize("option", ["--eps-b=-0.999999", "--gamma=1e300"])
def test_loads_beyond_any_field_have_no_equilibrium(capsys, option):
    # certificate: |(Ma I - sigma K) e3| >= s_min > sigma1 >= |P B| for all unit e3, B
    extra = ["--gamma=0.1"] if "eps-b" in option else ["--eps-b=-0.5"]
    code, out, err = run(capsys, "equilibria", "A", "--Ma=0.033", "--cos-psi=0", option,
                         *extra, "--json")
    d = json.loads(out)
    assert code == 0 and d["count"] == 0 and "faster than the field can" in d["message"]


def test_readme_gravity_example_runs_in_text_mode(capsys):
    # README.md, "Gravity, buoyancy and inertia": it failed with 'LoadedSet' object has no
    # attribute 'continuum'
    argv = ["equilibria", "A", "--Ma=0.015", "--cos-psi=0.01", "--gamma=0.01", "--eps-b=-0.5",
            "--com-offset=0,0,-0.1"]
    code, out, err = run(capsys, *argv)
    assert code == 0 and err == ""
    code_j, out_j, _ = run(capsys, *argv, "--json")
    d = json.loads(out_j)
    assert f"{d['count']} equilibria, {d['stable_count']} stable" in out
    rows = [ln for ln in out.splitlines() if ln[:5].strip().isdigit()]
    assert len(rows) == d["count"] == 8
    for row, e in zip(rows, d["equilibria"]):
        assert float(row.split()[6]) == pytest.approx(e["v_ax"], rel=1e-4)


# -- protocol playback about any axis ---------------------------------------------------------
@pytest.fixture(scope="module")
def A():
    return load_swimmer("A").with_physical(PHYS)


def test_cone_about_x_is_replayed_exactly(A):
    """A field on the cone about x is ``G b_z(t)``; the dynamics are equivariant, so the
    swimmer started at ``G R0`` follows ``G R(t)``, ``G x(t)``: in the convention ``Q = R^T F
    R3(phi)`` of the results (``F`` a frame of the axis) the orientation is the z-model's and
    the position is turned by ``G``. The start ``q0`` is in the files' convention ``Q0 = R0^T
    R3(phi_z(0))`` about the lab's z: ``R0 = G Q0_model^T`` and ``phi_z(0) = psi`` for the
    first sample ``G (sin psi, 0, cos psi)``. The scheme about z alone was off by 0.165 l in
    position here, and reported the speed along z (1.7e-6 m/s instead of 5.9e-6 m/s)."""
    B0, F0, CP0, T = 5e-3, 2.0, 0.3, 300.0
    tc = PHYS.scaling(B0).time
    q0 = np.array([0.1, 0.2, 0.3, 0.9]) / np.linalg.norm([0.1, 0.2, 0.3, 0.9])
    sim = dy.simulate(A, q0, Ma=PHYS.mason(B0, F0), cos_psi=CP0, t_end=T, rtol=1e-11,
                      atol=1e-13)
    for rate in (100, 1000):
        p = pr.constant(PHYS, field=B0, frequency=F0, cos_psi=CP0, duration=T * tc,
                        sample_rate=rate)
        psi = math.acos(CP0)
        c, s = math.cos(psi), math.sin(psi)
        Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q0_x = rot_to_quat(quat_to_rot(q0) @ G.T @ Rz)
        r = pr.play(pr.Protocol(p.t, p.B @ G.T), A, q0=q0_x)
        d = min(np.linalg.norm(r.q_final - sim.q_final), np.linalg.norm(r.q_final + sim.q_final))
        assert d < 1e-7
        assert np.allclose(r.x_final_m / PHYS.length, G @ sim.x_final, atol=1e-7)
        assert np.allclose(r.axis, [1.0, 0.0, 0.0], atol=1e-12)
        assert r.cos_psi == pytest.approx(CP0, rel=1e-12)
        assert r.frequency_Hz == pytest.approx(F0, rel=1e-12)
        rz = pr.play(p, A, q0=q0)               # the same run about z
        assert r.speed_m_per_s == pytest.approx(rz.speed_m_per_s, rel=1e-6)


def test_protocols_about_z_keep_the_scheme_about_z():
    # constant drivings and schedules (cos psi changing between samples) written by symswim
    p = pr.constant(PHYS, field=5e-3, frequency=2.0, cos_psi=0.01, duration=1.0,
                    sample_rate=200)
    s = pr.from_schedule(PHYS, t=[0.0, 100.0, 250.0, 400.0], Ma=[0.01, 0.03, 0.0],
                         cos_psi=[0.0, 0.1, -0.1], field=5e-3, sample_rate=2000)
    for prot in (p, s):
        assert np.array_equal(pr.interval_axes(prot), np.tile([0.0, 0.0, 1.0],
                                                              (prot.t.size - 1, 1)))
        assert np.array_equal(pr.mean_axis(prot), [0.0, 0.0, 1.0])


def test_turned_schedule_uses_the_turned_axis_away_from_its_kinks():
    s = pr.from_schedule(PHYS, t=[0.0, 100.0, 250.0], Ma=[0.01, 0.03], cos_psi=[0.0, 0.1],
                         field=5e-3, sample_rate=2000)
    axes = pr.interval_axes(pr.Protocol(s.t, s.B @ G.T))
    on_x = np.all(np.abs(axes - [1.0, 0.0, 0.0]) < 1e-9, axis=1)
    # every interval but the three whose triples span the change of cone (there: the z
    # scheme, as before)
    assert on_x.sum() == (s.t.size - 1) - 3


def test_protocol_with_steps_of_1e300_s_plays(A):
    # was LinAlgError in the least-squares phase slope; three samples 1e-300 s apart
    prot = pr.Protocol(t=[0.0, 1e-300, 2e-300], B=[[1e-3, 0, 0], [0, 1e-3, 0], [-1e-3, 0, 0]])
    r = pr.play(prot, A)
    assert r.success and np.all(r.x_final_m == 0) and math.isfinite(r.frequency_Hz)

"""Ipopt design problems: optimal driving, optimal magnetisation, joint design with a margin.

References: the paper's table "Optimal magnetisation" (sec. 4.4) and section 5 (three-bead
clusters), the analytic upper bound f(n*) of sec. 3.8, numpy eigenvalues, and independent
dense grid searches with ``solve_batch`` over (Ma, cos psi).
"""

import json
import math

import numpy as np
import pytest
from conftest import random_swimmer

import symswim
from symswim.cli import main
from symswim.equilibria import check_equilibrium
from symswim.optimise import (
    compare_psi,
    level_set,
    optimal_design,
    optimal_driving,
    optimal_magnetisation,
    shifted_routh,
    vax_curves,
)


@pytest.fixture(scope="module")
def chart_A():
    return symswim.Chart(symswim.load_swimmer("A"))


def _assert_verified(chart, opt, margin):
    """Independent check: the six equations (numpy and Chart.residual) and the margin."""
    sw = chart.swimmer
    res, ev = check_equilibrium(sw.M22, sw.magnetisation, opt.Ma, opt.cos_psi, opt.e3, opt.B)
    assert res < 1e-10
    r = np.asarray(chart.residual(opt.Ma, opt.cos_psi, opt.e3, opt.B), dtype=float)
    assert np.max(np.abs(r)) < 1e-10
    assert ev.real.max() <= -margin + 1e-6 * chart.invariants.sigma1
    np.testing.assert_allclose(np.sort(ev.real), np.sort(opt.eigenvalues.real), atol=1e-12)
    v = float(np.asarray(opt.e3 @ sw.M12 @ np.cross(sw.magnetisation, opt.B)))
    assert v == pytest.approx(opt.v_ax, rel=1e-9, abs=1e-15)


# -- smooth margin constraint --------------------------------------------------------------
def test_shifted_routh_matches_eigenvalues():
    """Routh–Hurwitz on A + delta I against numpy eigenvalues, random 3x3 matrices."""
    rng = np.random.default_rng(1)
    agree = 0
    for _ in range(400):
        A = rng.normal(size=(3, 3)) - rng.uniform(0, 2) * np.eye(3)
        delta = rng.uniform(0, 1)
        a2 = -np.trace(A)
        a1 = 0.5 * (np.trace(A) ** 2 - np.trace(A @ A))
        a0 = -np.linalg.det(A)
        b2, b0, h = shifted_routh(a2, a1, a0, delta)
        routh = b2 > 0 and b0 > 0 and h > 0
        eig = np.linalg.eigvals(A).real.max() < -delta
        assert routh == eig
        agree += eig
    assert 20 < agree < 380  # both outcomes exercised


# -- optimal driving -----------------------------------------------------------------------
def test_driving_A_optima_verified_and_in_solve(chart_A):
    res = optimal_driving(chart_A, seed=3)
    assert res.success and len(res.optima) >= 2
    for o in res.optima:
        _assert_verified(chart_A, o, 0.0)
    b = res.best
    # the optimum is an equilibrium that solve() finds at its (Ma, cos psi), same v_ax
    eqs = symswim.solve(chart_A, Ma=b.Ma, cos_psi=b.cos_psi)
    assert min(abs(e.v_ax - b.v_ax) for e in eqs) < 1e-10
    assert res.best.v_ax >= res.grid_v_ax - 1e-12
    # independent reference: a dense (theta, phi) grid of the chart, stability from numpy's
    # eigenvalues of A (not Routh-Hurwitz, not Ipopt); the optimum lies on the stability
    # boundary, so the grid approaches it from below
    th, ph = np.meshgrid(np.linspace(-np.pi, np.pi, 721), np.linspace(0, np.pi, 361))
    th, ph = th.ravel(), ph.ravel()
    A = chart_A.evaluate("stability", th, ph)[0]
    v = chart_A.evaluate("velocity", th, ph)[0]
    stable = np.linalg.eigvals(A).real.max(axis=1) < 0
    grid = float(np.max(np.abs(v[stable])))
    assert grid <= abs(b.v_ax) * (1 + 1e-9) and abs(b.v_ax) <= grid * (1 + 5e-3)


def test_driving_reproducible_from_seed(chart_A):
    r1 = optimal_driving(chart_A, margin=1e-3, seed=7, n_random=4)
    r2 = optimal_driving(chart_A, margin=1e-3, seed=7, n_random=4)
    assert [o.v_ax for o in r1.optima] == [o.v_ax for o in r2.optima]


def test_driving_fixed_psi_and_bounds(chart_A):
    res = optimal_driving(chart_A, cos_psi=0.0, Ma_bounds=(0.0, 0.02), margin=5e-4)
    assert res.success
    for o in res.optima:
        assert abs(o.cos_psi) < 1e-8 and o.Ma <= 0.02 + 1e-9
        _assert_verified(chart_A, o, 5e-4)
    neg = optimal_driving(chart_A, cos_psi=0.0, sign=-1)
    assert neg.success and neg.best.v_ax < 0
    assert all(o.v_ax < 0 for o in neg.optima)


def _grid_best(chart, *, cos_psi=None, n_Ma=700, n_cp=500, margin=0.0):
    """Independent dense grid: solve_batch over (Ma, cos psi); best stable |v_ax|."""
    s1 = chart.invariants.sigma1
    Ma = np.linspace(1e-4 * s1, s1 * (1 - 1e-9), n_Ma)
    cp = np.array([cos_psi]) if cos_psi is not None else np.linspace(-0.999, 0.999, n_cp)
    M, C = np.meshgrid(Ma, cp)
    batch = symswim.solve_batch(chart, Ma=M, cos_psi=C, eigenvalues=margin > 0)
    ok = batch.stable
    if margin > 0:
        ok = ok & (batch.eigenvalues.real.max(axis=-1) <= -margin)
    v = np.where(ok, np.abs(batch.v_ax), -np.inf)
    return float(v.max())


@pytest.mark.slow
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_random_swimmers_never_beaten_by_grid(seed):
    chart = symswim.Chart(random_swimmer(np.random.default_rng(seed)))
    res = optimal_driving(chart, seed=seed)
    grid = _grid_best(chart, n_Ma=500, n_cp=400)
    assert res.success
    # every grid point found stable is feasible: the optimum cannot be below it
    assert abs(res.best.v_ax) >= grid - 1e-9 * grid
    for o in res.optima:
        _assert_verified(chart, o, 0.0)
    fixed = optimal_driving(chart, cos_psi=0.0, seed=seed)
    grid0 = _grid_best(chart, cos_psi=0.0, n_Ma=20000)
    if np.isfinite(grid0):
        assert fixed.success and abs(fixed.best.v_ax) >= grid0 - 1e-9 * grid0


def test_margin_constraint_against_grid_with_margin():
    chart = symswim.Chart(random_swimmer(np.random.default_rng(21)))
    s1 = chart.invariants.sigma1
    delta = 0.02 * s1
    res = optimal_driving(chart, margin=delta)
    grid = _grid_best(chart, margin=delta, n_Ma=300, n_cp=300)
    if np.isfinite(grid):
        assert res.success and abs(res.best.v_ax) >= grid * (1 - 1e-9)
        for o in res.optima:
            _assert_verified(chart, o, delta)


def test_unreachable_margin_is_a_clean_failure(chart_A):
    res = optimal_driving(chart_A, margin=10 * chart_A.invariants.sigma1, n_random=2)
    assert not res.success and res.best is None and res.optima == ()
    assert "margin" in res.message and "Ipopt" in res.message
    assert not hasattr(res, "v_ax")  # no forwarding (issue 14): the optimum is res.best


def test_bad_options_rejected(chart_A):
    with pytest.raises(symswim.InputError):
        optimal_driving(chart_A, margin=-1.0)
    with pytest.raises(symswim.InputError):
        optimal_driving(chart_A, cos_psi=1.5)
    with pytest.raises(symswim.InputError):
        optimal_driving(chart_A, sign=2)


def test_level_set_is_exact(chart_A):
    th = np.linspace(-math.pi, math.pi, 301)
    for c in (-0.1, 0.0, 0.05):
        phi = level_set(chart_A, c, th)
        T = np.repeat(th[:, None], 2, axis=1)
        ok = np.isfinite(phi)
        assert ok.sum() > 50
        cp = chart_A.evaluate("chart", T[ok], phi[ok])[1]
        np.testing.assert_allclose(cp, c, atol=1e-13)
    # and solve() at a point of the curve finds that equilibrium
    cv = vax_curves(chart_A, [0.0], n_theta=101)[0]
    k = np.flatnonzero(np.isfinite(cv.Ma[:, 0]))[10]
    eqs = symswim.solve(chart_A, Ma=cv.Ma[k, 0], cos_psi=0.0)
    assert min(abs(e.v_ax - cv.v_ax[k, 0]) for e in eqs) < 1e-10


# -- optimal magnetisation: the paper's table (sec. 4.4) ----------------------------------
@pytest.mark.parametrize("name, m_ref, v_ref, Ma_ref, rtol_v", [
    ("A", [-0.9833, 0.0, -0.1819], 9.7261e-4, 0.0333, 1e-3),
    ("B", [0.0, 0.9955, -0.0949], 0.0223, 0.9880, 2e-3),
])
def test_table_optimal_magnetisation(name, m_ref, v_ref, Ma_ref, rtol_v):
    res = optimal_magnetisation(symswim.load_swimmer(name), stable_check=False)
    assert res.success
    b = res.best
    m = b.magnetisation * np.sign(b.magnetisation @ np.asarray(m_ref))
    np.testing.assert_allclose(m, m_ref, atol=1e-3)
    assert abs(res.v_ax) == pytest.approx(v_ref, rel=rtol_v)
    assert res.Ma == pytest.approx(Ma_ref, abs=1e-4)
    assert b.psi == pytest.approx(1.5708, abs=1e-4)
    # Ma* = |M22 n*| never exceeds sigma1 of m* (B: it equals it, the optimum is at step-out)
    assert b.Ma <= b.sigma1 * (1 + 1e-12)
    # the chosen equilibrium is an equilibrium with v_ax = v_ax* and a Hopf pair
    sw = symswim.load_swimmer(name).with_magnetisation(b.magnetisation)
    r, ev = check_equilibrium(sw.M22, b.magnetisation, b.Ma, b.cos_psi, b.e3, b.B)
    assert r < 1e-12
    assert np.abs(ev.real).max() < 1e-9 * res.Ma and np.abs(ev.imag).max() > 0.1 * res.Ma
    v = b.e3 @ sw.M12 @ np.cross(b.magnetisation, b.B)
    assert v == pytest.approx(res.v_ax, rel=1e-12)


def test_upper_bound_beats_every_magnetisation():
    """f(n*) bounds v_ax for any m and any equilibrium (sec. 3.8): random m, dense chart."""
    sw = symswim.load_swimmer("B")
    res = optimal_magnetisation(sw, stable_check=False)
    rng = np.random.default_rng(5)
    th, ph = np.meshgrid(np.linspace(-math.pi, math.pi, 181), np.linspace(0, math.pi, 91))
    for _ in range(5):
        ch = symswim.Chart(sw.with_magnetisation(rng.normal(size=3)))
        v = ch.evaluate("velocity", th, ph)[0]
        assert np.abs(v).max() <= abs(res.v_ax) * (1 + 1e-9)


# -- joint design ----------------------------------------------------------------------------
def test_design_objective_matches_chart_velocity():
    sw = random_swimmer(np.random.default_rng(4))
    ch = symswim.Chart(sw)
    th, ph = 0.7, 1.1
    Ma, cp, e3, B = (np.asarray(x, dtype=float).reshape(-1) for x in ch.chart(th, ph))
    v_chart = float(np.asarray(ch.velocity(th, ph)[0]).reshape(-1)[0])
    assert e3 @ sw.M12 @ np.cross(sw.magnetisation, B) == pytest.approx(v_chart, rel=1e-12)


def test_design_reaches_upper_bound_and_beats_fixed_m():
    sw = symswim.load_swimmer("A")
    d0 = optimal_design(sw, margin=0.0, n_random=6)
    bound = optimal_magnetisation(sw, stable_check=False).v_ax
    assert d0.success and abs(d0.best.v_ax) == pytest.approx(abs(bound), rel=1e-7)
    delta = 2e-3
    d = optimal_design(sw, margin=delta, n_random=6)
    drv = optimal_driving(symswim.Chart(sw), margin=delta, n_random=4)
    assert d.success and drv.success
    assert abs(d.best.v_ax) >= abs(drv.best.v_ax) * (1 - 1e-9)
    assert abs(d.best.v_ax) < abs(d0.best.v_ax)
    for o in d.optima:
        r, ev = check_equilibrium(sw.M22, o.magnetisation, o.Ma, o.cos_psi, o.e3, o.B)
        assert r < 1e-9 and ev.real.max() <= -delta + 1e-6 * 0.034
        # the same point seen through the chart of the swimmer magnetised with m
        e = symswim.solve(sw.with_magnetisation(o.magnetisation), Ma=o.Ma, cos_psi=o.cos_psi)
        assert min(abs(q.v_ax - o.v_ax) for q in e) < 1e-9
        # and the optimum's own equilibrium sits at chart coordinates of that chart
        ch = symswim.Chart(sw.with_magnetisation(o.magnetisation))
        Ma_c, cp_c, e3_c, B_c = (np.asarray(x, float).reshape(-1)
                                 for x in ch.chart(o.equilibrium.theta, o.equilibrium.phi))
        assert float(Ma_c[0]) == pytest.approx(o.Ma, abs=1e-8)
        np.testing.assert_allclose(e3_c, o.e3, atol=1e-8)
        np.testing.assert_allclose(B_c, o.B, atol=1e-8)
        assert o.equilibrium.stable
    bad = optimal_design(sw, margin=1.0, n_random=2)
    assert not bad.success and "margin" in bad.message


# -- section 5 of the paper --------------------------------------------------------------------
def test_section5_morozov_claims():
    """Paper sec. 5: 122.7 deg cluster, mstar best 0.0025 at cos psi = 0; m3 about 2% less
    at cos psi = -0.1495 (ours -0.1532); 90 deg cluster m3: psi free about 13% better (ours
    12.0%) at cos psi = -0.0836, Ma = 0.1525 (ours -0.0859, 0.1538)."""
    ms = symswim.load_swimmer("morozov2017-122.7", magnetisation="mstar")
    r = optimal_driving(ms, sign=1)
    assert r.best.v_ax == pytest.approx(0.0025, abs=5e-5) and abs(r.best.cos_psi) < 1e-3
    m3 = optimal_driving(symswim.load_swimmer("morozov2017-122.7", magnetisation="m3"), sign=1)
    assert m3.best.v_ax / r.best.v_ax == pytest.approx(0.98, abs=0.01)
    assert m3.best.cos_psi == pytest.approx(-0.1495, abs=0.01)
    c = compare_psi(symswim.load_swimmer("morozov2017-90", magnetisation="m3"), signs=(1,))[0]
    assert c.gain == pytest.approx(0.13, abs=0.015)
    assert c.free.best.cos_psi == pytest.approx(-0.0836, abs=0.005)
    assert c.free.best.Ma == pytest.approx(0.1525, abs=0.002)


# -- CLI contract --------------------------------------------------------------------------------
def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_driving_json_contract(capsys):
    code, out, err = _run(capsys, "optimise", "driving", "A", "--margin=1e-4", "--psi-free",
                          "--Ma-max=3e-2", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert {"v_ax", "Ma", "cos_psi", "theta", "phi", "e3", "B", "eigenvalues_real",
            "eigenvalues_imag", "margin"} <= set(d)
    assert d["margin"] == 1e-4 and d["Ma"] <= 0.03 + 1e-9
    assert max(d["eigenvalues_real"]) <= -1e-4 + 1e-8
    code, out, _ = _run(capsys, "optimise", "driving", "A", "--cos-psi=-1e-2", "--json")
    assert code == 0 and abs(json.loads(out)["cos_psi"] + 0.01) < 1e-8


def test_cli_magnetisation_json_contract(capsys):
    code, out, err = _run(capsys, "optimise", "magnetisation", "A", "--no-stable-check",
                          "--json")
    assert code == 0
    d = json.loads(out)
    assert {"magnetisation", "v_ax", "Ma", "cos_psi"} <= set(d)
    assert abs(d["Ma"] - 0.0333) < 1e-4


def test_cli_failure_is_an_error(capsys):
    code, out, err = _run(capsys, "optimise", "driving", "A", "--margin=1", "--json")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Ipopt" in err and "margin 1" in err


def test_cli_design_and_plots(capsys, tmp_path):
    png = tmp_path / "pareto.png"
    code, out, err = _run(capsys, "optimise", "design", "A", "--margins", "0", "2e-3",
                          "--starts=3", "--plot", str(png), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert [x["margin"] for x in d["designs"]] == [0.0, 2e-3]
    assert png.stat().st_size > 1000
    from symswim.optimise import vax_curves
    from symswim.plotting.optimise import plot_vax_vs_Ma

    curves = vax_curves(symswim.Chart(symswim.load_swimmer("A")), [0.0, 0.05], n_theta=301)
    plot_vax_vs_Ma(curves, tmp_path / "vax.png")
    assert (tmp_path / "vax.png").stat().st_size > 1000


def test_grid_search_cache_equals_a_fresh_evaluation():
    """The grid's values are cached per chart (optimise._grid_values): searches with other
    margins, bounds and signs on a cached grid equal the direct evaluation (chart functions
    and numpy eigenvalues at every point, written out here), and the cached arrays are
    read-only."""
    from symswim.optimise import DrivingProblem, grid_search
    from symswim.stability import stability_margin

    chart = symswim.Chart(symswim.load_swimmer("B", magnetisation="table"))
    th = np.linspace(-math.pi, math.pi, 41, endpoint=False) + math.pi / 41
    T, F = (a.reshape(-1) for a in np.meshgrid(th, np.linspace(0, math.pi, 21), indexing="ij"))
    Ma, cp, _, _ = chart.evaluate("chart", T, F)
    margin = stability_margin(chart.evaluate("stability", T, F)[0])
    v = chart.evaluate("velocity", T, F)[0]
    for prob in (DrivingProblem(), DrivingProblem(margin=1e-3, Ma_bounds=(0.0, 0.5)),
                 DrivingProblem(sign=-1, cos_psi_bounds=(-0.5, 0.2))):
        g = grid_search(chart, prob, n_theta=41, n_phi=21)
        lo, hi = prob.psi_bounds_effective
        feas = ((margin >= prob.margin - 1e-12) & (Ma >= prob.Ma_bounds[0])
                & (Ma <= prob.Ma_bounds[1]) & (cp >= lo - 1e-9) & (cp <= hi + 1e-9))
        assert np.array_equal(g.theta, T) and np.array_equal(g.v_ax, v)
        assert np.array_equal(g.feasible, feas)
    with pytest.raises(ValueError, match="read-only"):
        g.v_ax[0] = 0.0

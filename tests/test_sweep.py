"""Design sweeps (symswim.sweep): the specification, stable design ids, per-design quantities
checked against independent computations, the conjecture test, and the Dask engine with real
processes (kill -9 of the client, then resume; a worker killed mid-sweep)."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from symswim import sweep
from symswim.cli import main
from symswim.errors import InputError
from symswim.sweep import analysis as sweep_analysis
from symswim.sweep import engine as sweep_engine
from symswim.sweep import store as sweep_store

ROOT = Path(__file__).resolve().parents[1]


def _write(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


RANDOM_SPEC = """
name = "rnd"
chunk_size = 2
[random]
count = {count}
seed = 3
"""


# -- the specification -----------------------------------------------------------------------
def test_shipped_specs_expand():
    s = sweep.load_spec(ROOT / "problems/sweeps/atlas.toml")
    ds = sweep.expand(s)
    fams = [d["family"] for d in ds]
    assert fams.count("helix") >= 300 and fams.count("cluster") >= 100
    assert len({d["design_id"] for d in ds}) == len(ds)
    s2 = sweep.load_spec(ROOT / "problems/sweeps/conjecture.toml")
    assert sum(1 for _ in sweep.expand(s2)) >= 10_000


def test_design_id_stable_and_sensitive():
    data = {"helix": {"pitch": [1.0, 2.0], "helix_radius": [0.5], "arc_length": [4.0],
                      "section_radius": [0.3]}, "magnetisation": {"mode": "grid", "n": 3}}
    a = sweep.expand(sweep.parse_spec(data))
    b = sweep.expand(sweep.parse_spec(dict(reversed(list(data.items())))))
    assert [d["design_id"] for d in a] == [d["design_id"] for d in b]
    assert len(a) == 6  # 2 pitches x 3 directions, shape-major
    assert [d["pitch"] for d in a] == [1.0] * 3 + [2.0] * 3
    c = sweep.expand(sweep.parse_spec({**data, "driving": {"margin": 1e-4}}))
    assert not {d["design_id"] for d in a} & {d["design_id"] for d in c}
    # the id ignores the float noise below 12 significant digits
    d0 = dict(a[0])
    d1 = {**d0, "pitch": 1.0 + 1e-14}
    assert sweep.design_id(d0) == sweep.design_id(d1)


def test_fixed_volume_and_axial_length():
    s = sweep.parse_spec({"helix": {"pitch": [2.0], "helix_radius": [0.5],
                                    "section_radius": [0.3], "volume": 3.0}})
    d = sweep.expand(s)[0]
    from symswim.shapes import Helix

    assert Helix(0.5, 2.0, d["arc_length"], 0.3).volume == pytest.approx(3.0, rel=1e-9)
    s = sweep.parse_spec({"helix": {"pitch": [2.0], "helix_radius": [0.5],
                                    "section_radius": [0.3], "axial_length": 6.0}})
    h = Helix(0.5, 2.0, sweep.expand(s)[0]["arc_length"], 0.3)
    assert h.pitch * h.s_max / (2 * math.pi) == pytest.approx(6.0, rel=1e-9)


BAD_SPECS = [
    ("", "no family"),
    ("[helix]\npitch = [1.0]\n", "exactly one of arc_length"),
    ("[helix]\npitch = [1.0]\nhelix_radius = [0.5]\narc_length = [4.0]\n", "section_radius"),
    ("[helix]\npitch = []\nhelix_radius = [0.5]\narc_length = [4]\nsection_radius = [0.3]\n",
     "non-empty"),
    ("[helix]\npitch = [-1.0]\nhelix_radius = [0.5]\narc_length = [4]\nsection_radius=[0.3]\n",
     "positive"),
    ("[clusters]\nangle_deg = [200.0]\n", "(0, 180]"),
    ("[clusters]\nangle_deg = [90.0]\nbeads = [1]\n", "integer >= 2"),
    ("[clusters]\nangle_deg = [90.0]\ncolour = 1\n", "unknown key 'colour'"),
    ("bogus = 1\n[clusters]\nangle_deg = [90.0]\n", "unknown key 'bogus'"),
    ("[clusters]\nangle_deg = [90.0]\n[magnetisation]\nmode = \"best\"\n", "mode must be"),
    ("[clusters]\nangle_deg = [90.0]\n[magnetisation]\nmode = \"grid\"\n", "n (the grid"),
    ("[clusters]\nangle_deg = [90.0]\n[magnetisation]\nmode = \"list\"\n", "directions"),
    ("[clusters]\nangle_deg = [90.0]\n[magnetisation]\nmode = \"list\"\n"
     "directions = [[0, 0, 0]]\n", "not be zero"),
    ("[clusters]\nangle_deg = [90.0]\n[driving]\npsi = \"pi/3\"\n", "psi must be"),
    ("[clusters]\nangle_deg = [90.0]\n[driving]\nmargin = -1.0\n", ">= 0"),
    ("[clusters]\nangle_deg = [90.0]\n[hydro]\npanels = 3\n", "panels"),
    ("[clusters]\nangle_deg = [90.0]\n[record]\nshare_grid = [4]\n", "share_grid"),
    ("[meshes]\nfiles = [\"nope.stl\"]\n", "not found"),
    ("[random]\ncount = 0\n", "count"),
    ("chunk_size = 0\n[random]\ncount = 3\n", "chunk_size"),
    ("[clusters\n", "invalid TOML"),
]


@pytest.mark.parametrize("text,fragment", BAD_SPECS)
def test_bad_spec_one_line_exit_2(tmp_path, capsys, text, fragment):
    spec = _write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("symswim: error:") and fragment in err
    assert not out.exists()  # validated before any work


@pytest.mark.parametrize("argv,fragment", [
    (["sweep"], "SPEC.toml"),
    (["sweep", "{spec}"], "--out"),
    (["sweep", "{spec}", "--out", "{tmp}/o", "--workers", "2", "--scheduler", "tcp://x:1"],
     "not both"),
    (["sweep", "{spec}", "--out", "{tmp}/o", "--workers", "0"], "must be >= 1"),
    (["sweep", "{spec}", "--out", "{spec}"], "not a folder"),
    (["sweep", "--report", "{tmp}/missing"], "not a folder"),
    (["sweep", "--report", "{tmp}"], "no sweep results"),
    (["sweep", "{spec}", "--report", "{tmp}"], "no sweep results"),
    (["sweep", "--report", "{tmp}", "--workers", "2"], "do not apply"),
    (["sweep", "{tmp}/none.toml", "--out", "{tmp}/o"], "not found"),
])
def test_bad_cli_one_line_exit_2(tmp_path, capsys, argv, fragment):
    spec = _write(tmp_path, RANDOM_SPEC.format(count=2))
    argv = [a.format(spec=spec, tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err


# -- shapes and per-design quantities ----------------------------------------------------------
def test_cluster_shape_geometry():
    from symswim.shapes import Beads

    three = sweep.cluster_shape(3, 100.0)
    assert np.allclose(three.centres, Beads.three_bead(100.0).centres)
    for dih in (180.0, 120.0, 75.0):
        c = np.array(sweep.cluster_shape(6, 110.0, dih, 0.5).centres)
        bonds = np.diff(c, axis=0)
        assert np.allclose(np.linalg.norm(bonds, axis=1), 1.0)  # touching: 2 r
        for i in range(1, 5):  # vertex angle between the bonds to both neighbours
            u, v = -bonds[i - 1], bonds[i]
            assert math.degrees(math.acos(u @ v)) == pytest.approx(110.0, abs=1e-9)
        for i in range(1, 4):  # dihedral angle (IUPAC sign-free)
            b1, b2, b3 = bonds[i - 1], bonds[i], bonds[i + 1]
            n1, n2 = np.cross(b1, b2), np.cross(b2, b3)
            cosd = n1 @ n2 / np.linalg.norm(n1) / np.linalg.norm(n2)
            assert math.degrees(math.acos(np.clip(cosd, -1, 1))) == pytest.approx(
                dih, abs=1e-7)
    with pytest.raises(InputError, match="overlap"):
        sweep.cluster_shape(5, 60.0, 60.0)


def test_failing_design_records_its_error():
    s = sweep.parse_spec({"clusters": {"angle_deg": [40.0]}})  # outer beads overlap
    row = sweep.evaluate_design(sweep.expand(s)[0])
    assert row["error"].startswith("InputError:") and "overlap" in row["error"]
    assert row["v_ax_best"] is None and row["family"] == "cluster"


def test_stepout_against_dense_scan():
    from symswim.chart import Chart
    from symswim.equilibria import solve_batch
    from symswim.swimmer import load_swimmer

    for name, cp in (("A", 0.0), ("A", 0.1), ("B", -0.5), ("B", 0.3)):
        ch = Chart(load_swimmer(name))
        so = sweep.stepout_Ma(ch, cp)
        s1 = max(ch.invariants.sigma1, ch.invariants.sigma2)
        Ma = np.linspace(0, s1, 4001)[1:]  # independent: a dense scan
        st = solve_batch(ch, Ma=Ma, cos_psi=np.full(Ma.shape, cp), velocity=False).stable_count > 0
        dense = Ma[np.nonzero(st)[0][-1]]
        assert so == pytest.approx(dense, abs=s1 / 4000 + 1e-12)
    assert math.isnan(sweep.stepout_Ma(Chart(load_swimmer("A")), 0.6))  # none stable there


@pytest.mark.slow
def test_shape_design_matches_library_calls():
    """One helix evaluated by the sweep against the library called directly."""
    from symswim import hydro
    from symswim.optimise import optimal_driving, optimal_magnetisation
    from symswim.shapes import Helix
    from symswim.swimmer import Swimmer

    s = sweep.parse_spec({"helix": {"pitch": [2.4], "helix_radius": [0.7], "arc_length": [3.0],
                                    "section_radius": [0.45]}, "hydro": {"panels": 160},
                          "record": {"share_grid": [6, 7]}})
    row = sweep.evaluate_design(sweep.expand(s)[0])
    assert row["error"] == ""
    res = hydro.resistance(Helix(0.7, 2.4, 3.0, 0.45), panels=160)
    assert np.allclose(np.reshape(row["drag"], (6, 6)), res.D, rtol=1e-6, atol=1e-12)
    base = Swimmer.from_drag(res.D11, res.D12, res.D22, [1, 0, 0])
    mr = optimal_magnetisation(base, stable_check=False)
    assert row["bound_v_ax"] == pytest.approx(abs(mr.v_ax), rel=1e-9)
    # the best stable speed cannot beat the bound and here reaches it (section 3.8)
    assert abs(row["v_ax_best"]) <= row["bound_v_ax"] * (1 + 1e-7)
    assert abs(row["v_ax_best"]) == pytest.approx(row["bound_v_ax"], rel=1e-5)
    dr = optimal_driving(base.with_magnetisation(row["magnetisation"]))
    assert abs(dr.best.v_ax) == pytest.approx(abs(row["v_ax_best"]), rel=1e-6)
    assert 0 <= row["bistable_share"] <= row["stable_share"] <= 1
    assert row["Ma_stepout"] >= row["Ma_best"] * (1 - 1e-3)


def test_bistable_at_a_known_bistable_point():
    """A at (Ma, cos psi) = (0.015, 0.01) has two stable equilibria (the explorer's test
    point: 8 equilibria, 2 stable); seen from either one, the other is the second."""
    import types

    from symswim.chart import ParametricChart
    from symswim.equilibria import solve_batch
    from symswim.swimmer import load_swimmer

    ch = ParametricChart(load_swimmer("A"))
    Ma, cp = 0.015 / (1 - sweep.BISTABLE_STEP), 0.01  # decided at 0.015
    b = solve_batch(ch, Ma=np.array([0.015]), cos_psi=np.array([cp]))
    assert b.stable_count[0] == 2
    ks = np.nonzero(b.stable[0])[0]
    for k, other in ((ks[0], ks[1]), (ks[1], ks[0])):
        opt = types.SimpleNamespace(Ma=Ma, cos_psi=cp, theta=b.theta[0, k], phi=b.phi[0, k])
        bi, n, ratio = sweep_analysis.bistable_at(ch, opt)
        assert (bi, n) == (True, 1)  # and the other's speed relative to this one's
        assert ratio == pytest.approx(b.v_ax[0, other] / b.v_ax[0, k], rel=1e-9)
    single = solve_batch(ch, Ma=np.array([0.01]), cos_psi=np.array([0.0]))
    k = int(np.nonzero(single.stable[0])[0][0])
    assert single.stable_count[0] == 1
    opt = types.SimpleNamespace(Ma=0.01 / (1 - sweep.BISTABLE_STEP), cos_psi=0.0,
                                theta=single.theta[0, k], phi=single.phi[0, k])
    assert sweep_analysis.bistable_at(ch, opt) == (False, 0, None)


@pytest.mark.slow
def test_bistable_flag_robust_at_the_step_out_fold():
    """A helix of the atlas (P 2, R 1.1, L 3) whose optimum (margin 0) sits on the step-out
    fold: its flag does not change when the optimum's cos psi moves by 2e-6 or its Ma by 1e-6
    relative (at the fold itself the two atlas runs disagreed on it)."""
    import types

    from symswim.optimise import optimal_driving

    spec = sweep.parse_spec({"helix": {"pitch": [2.0], "helix_radius": [1.1],
                                       "arc_length": [3.0], "section_radius": [0.35]},
                             "record": {"stepout": False, "bistable_share": False,
                                        "linearity": False}})
    row = sweep.evaluate_design(sweep.expand(spec)[0])
    assert row["error"] == ""
    ch = sweep_analysis.row_chart({"drag": [row["drag"]],
                                   "magnetisation": [row["magnetisation"]]}, 0)
    o = optimal_driving(ch, **sweep_analysis.DRIVING_KW).best
    assert o.Ma == pytest.approx(row["Ma_best"], rel=1e-9)
    flags = {sweep_analysis.bistable_at(ch, types.SimpleNamespace(Ma=o.Ma * f,
                                                                  cos_psi=o.cos_psi + dc,
                                                                  theta=o.theta, phi=o.phi))
             for dc in (-2e-6, 0.0, 2e-6) for f in (1 - 1e-6, 1.0, 1 + 1e-6)}
    assert {f[:2] for f in flags} == {(row["bistable"], row["other_stable"])}


# -- the parametric chart and solver (built once per process) ---------------------------------
def _random_swimmer(seed, index):
    from symswim.swimmer import Swimmer

    M11, M12, M22 = sweep.random_mobility(seed, index)
    m = sweep.conjecture_check(M12, M22, linearity=False).magnetisation
    return Swimmer.from_mobility(M12, M22, m, name=f"random-{index}")


def test_parametric_chart_matches_chart():
    """ParametricChart (one set of CasADi Functions and one Ipopt solver per process, the
    swimmer's numbers as a parameter) against Chart (Functions and solver built for the
    swimmer): the same chart values to 1e-12 relative, the same equilibria, and the same
    optimum of the driving problem to 1e-9 relative (Ipopt's tolerance is 1e-10; measured:
    agreement to ~1e-15)."""
    from symswim.chart import Chart, ParametricChart, parametric_functions
    from symswim.equilibria import solve_batch
    from symswim.optimise import driving_solver, optimal_driving, parametric_driving_solver
    from symswim.swimmer import load_swimmer

    rng = np.random.default_rng(4)
    th, ph = rng.uniform(-math.pi, math.pi, 300), rng.uniform(0, math.pi, 300)
    cases = [(load_swimmer("A"), None, 0.0), (load_swimmer("B"), 0.0, 0.0),
             (_random_swimmer(5, 2), None, 1e-3), (_random_swimmer(5, 7), 0.3, 0.0)]
    for sw, cp, margin in cases:
        ch, pc = Chart(sw), ParametricChart(sw)
        assert pc.chart.fn is parametric_functions()["chart"]  # nothing built per swimmer
        assert driving_solver(pc).solver is parametric_driving_solver()
        for name in ("chart", "stability", "velocity", "fold"):
            for a, b in zip(ch.evaluate(name, th, ph), pc.evaluate(name, th, ph)):
                assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(a))), name
        for a, b in zip(ch.chart(0.4, 1.2), pc.chart(0.4, 1.2)):  # direct calls
            assert np.allclose(np.asarray(a), np.asarray(b), rtol=1e-12, atol=1e-15)
        s = max(ch.invariants.sigma1, ch.invariants.sigma2)
        Ma = np.linspace(0, s, 25)[1:]
        b1 = solve_batch(ch, Ma=Ma, cos_psi=np.full(Ma.shape, 0.1))
        b2 = solve_batch(pc, Ma=Ma, cos_psi=np.full(Ma.shape, 0.1))
        assert np.array_equal(b1.count, b2.count)
        assert np.array_equal(b1.stable_count, b2.stable_count)
        d1 = optimal_driving(ch, cos_psi=cp, margin=margin, grid=(121, 61))
        d2 = optimal_driving(pc, cos_psi=cp, margin=margin, grid=(121, 61))
        assert d1.success and d2.success and len(d1.optima) == len(d2.optima)
        for key in ("v_ax", "Ma", "cos_psi", "theta", "phi"):
            a, b = getattr(d1.best, key), getattr(d2.best, key)
            assert b == pytest.approx(a, rel=1e-9, abs=1e-12), (sw.name, key)


@pytest.mark.slow
def test_sweep_rows_same_with_per_swimmer_charts(monkeypatch):
    """A helix, a bead chain and two random matrices evaluated by the sweep on the parametric
    chart (its default) and on per-swimmer Charts (the path before): the same rows, to 1e-9
    relative in the optimum and the step-out, exactly the same counts."""
    from symswim.chart import Chart

    spec = sweep.parse_spec({"helix": {"pitch": [2.4], "helix_radius": [0.7],
                                       "arc_length": [3.0], "section_radius": [0.45]},
                             "clusters": {"angle_deg": [110.0]},
                             "random": {"count": 2, "seed": 8}, "hydro": {"panels": 200},
                             "record": {"share_grid": [6, 7], "robustness_deg": 5.0,
                                        "robustness_samples": 2}})
    designs = sweep.expand(spec)
    fast = [sweep.evaluate_design(d) for d in designs]
    monkeypatch.setattr(sweep_analysis, "design_chart", Chart)
    slow = [sweep.evaluate_design(d) for d in designs]
    for a, b in zip(fast, slow):
        assert a["error"] == b["error"] == ""
        for k in ("v_ax_best", "Ma_best", "cos_psi_best", "bound_v_ax", "Ma_stepout",
                  "Ma_stepout_pi2", "linear_dev", "robust_ratio", "min_abs_cos_psi",
                  "other_v_ax_ratio"):
            if b.get(k) is not None:
                assert a[k] == pytest.approx(b[k], rel=1e-9, abs=1e-12), (a["family"], k)
        for k in ("bistable", "other_stable", "bistable_share", "stable_share", "attained"):
            assert a.get(k) == b.get(k), (a["family"], k)


# -- the conjecture --------------------------------------------------------------------------
def test_conjecture_check_against_library():
    """Closed-form circle analysis vs optimal_magnetisation and optimal_driving, and the
    linearity measure vs the exact level-set curves of optimise.vax_curves."""
    from symswim.chart import Chart
    from symswim.optimise import optimal_driving, optimal_magnetisation, vax_curves
    from symswim.swimmer import Swimmer

    M11, M12, M22 = sweep.random_mobility(3, 0)
    r = sweep.conjecture_check(M12, M22)
    sw = Swimmer.from_mobility(M12, M22, r.magnetisation)
    mr = optimal_magnetisation(sw, stable_check=False)
    assert r.v_star == pytest.approx(abs(mr.v_ax), rel=1e-6)
    assert r.Ma_star == pytest.approx(mr.Ma, rel=1e-6)
    assert r.attained and r.min_abs_cos_psi < 1e-12  # cos psi = 0 is on the stable arc here
    dr = optimal_driving(sw, cos_psi=0.0)  # psi = pi/2 reaches the bound with this m
    assert abs(dr.best.v_ax) == pytest.approx(r.v_star, rel=1e-6)
    # linearity: the best stable |v_ax| along cos psi = 0, from the exact level set
    ch = Chart(sw)
    curve = vax_curves(ch, [0.0])[0]
    Ma = np.asarray(curve.Ma)
    v = np.asarray(curve.v_ax)
    st = np.asarray(curve.stable)
    sign = 1.0 if dr.best.v_ax > 0 else -1.0
    sel = st & (sign * v > 0) & (Ma <= r.Ma_stepout)
    k = np.sum(sign * v[sel] * Ma[sel]) / np.sum(Ma[sel] ** 2)
    dev = np.max(np.abs(sign * v[sel] - k * Ma[sel])) / np.max(np.abs(v[sel]))
    assert r.linear_dev == pytest.approx(dev, rel=0.2, abs=2e-3)


# -- the engine, with real processes -----------------------------------------------------------
def _cli(args, log):
    """The CLI as a real process; stdout and stderr go to the files ``log``.out/.err."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with open(f"{log}.out", "wb") as out, open(f"{log}.err", "wb") as err:
        return subprocess.Popen([sys.executable, "-m", "symswim", "sweep", *args], cwd=ROOT,
                                env=env, stdout=out, stderr=err)


def _err(log):
    return Path(f"{log}.err").read_text(encoding="utf-8", errors="replace")


def _children(pid):
    import psutil

    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _reap(procs):
    import psutil

    for p in procs:
        try:
            p.kill()
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(procs, timeout=10)


def _ids(out):
    import pyarrow.parquet as pq

    ids = []
    for p in sorted(Path(out).glob("part-*.parquet")):
        ids += pq.read_table(p, columns=["design_id"]).column(0).to_pylist()
    return ids


@pytest.mark.slow
def test_kill_client_then_resume(tmp_path):
    spec = _write(tmp_path, RANDOM_SPEC.format(count=40))
    expected = {d["design_id"] for d in sweep.expand(sweep.load_spec(spec))}
    out = tmp_path / "out"
    log = tmp_path / "first"
    p = _cli([str(spec), "--out", str(out), "--workers", "1"], log)
    kids = []
    try:
        deadline = time.monotonic() + 120
        while len(list(out.glob("part-*.parquet"))) < 3:
            kids = _children(p.pid) or kids
            assert p.poll() is None, _err(log)
            assert time.monotonic() < deadline
            time.sleep(0.05)
        kids = _children(p.pid) or kids
        os.kill(p.pid, signal.SIGKILL)  # the client, mid-sweep
        p.wait()
    finally:
        _reap(kids)
    first = _ids(out)
    assert 3 <= len(first) // 2 < 20 and len(first) == len(set(first))
    assert set(first) <= expected
    log = tmp_path / "second"
    p = _cli([str(spec), "--out", str(out), "--workers", "1", "--progress"], log)
    p.wait(timeout=180)
    assert p.returncode == 0, _err(log)
    assert "/s" in _err(log) and "ETA" in _err(log)
    ids = _ids(out)
    assert len(ids) == len(set(ids)) == len(expected) and set(ids) == expected
    assert not list(out.glob(".*.tmp"))


@pytest.mark.slow
def test_killed_worker_is_retried(tmp_path):
    import psutil

    spec = _write(tmp_path, RANDOM_SPEC.format(count=30))
    expected = {d["design_id"] for d in sweep.expand(sweep.load_spec(spec))}
    out = tmp_path / "out"
    log = tmp_path / "run"
    p = _cli([str(spec), "--out", str(out), "--workers", "2", "--json"], log)
    killed = None
    try:
        deadline = time.monotonic() + 120
        while not list(out.glob("part-*.parquet")):
            assert p.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        workers = [c for c in _children(p.pid)
                   if "spawn_main" in " ".join(c.cmdline()) and c.status() != "zombie"]
        assert workers, "no worker process found"
        killed = workers[0]
        killed.send_signal(signal.SIGKILL)  # a worker, mid-sweep
        p.wait(timeout=180)
    finally:
        if p.poll() is None:
            _reap(_children(p.pid))
            p.kill()
            p.wait()
    assert p.returncode == 0, _err(log)
    assert not psutil.pid_exists(killed.pid) or killed.status() == "zombie"
    ids = _ids(out)
    assert len(ids) == len(set(ids)) and set(ids) == expected


# -- the atlas ---------------------------------------------------------------------------------
def test_pareto_mask_brute_force():
    from symswim.plotting.sweep import pareto_mask

    rng = np.random.default_rng(1)
    x, y = rng.random(40), rng.random(40)
    x[3] = np.nan
    m = pareto_mask(x, y, maximise=(False, True))
    for i in range(40):
        dominated = any(x[j] <= x[i] and y[j] >= y[i] and (x[j] < x[i] or y[j] > y[i])
                        for j in range(40) if np.isfinite(x[j]))
        assert m[i] == (np.isfinite(x[i]) and not dominated)


@pytest.mark.slow
def test_report_writes_the_atlas(tmp_path, capsys):
    spec = sweep.parse_spec({"clusters": {"angle_deg": [40.0, 100.0, 140.0]},
                             "random": {"count": 4, "seed": 5},
                             "hydro": {"panels": 200}, "record": {"share_grid": [4, 5]}})
    rows = sweep.run_chunk(sweep.expand(spec))
    out = tmp_path / "res"
    out.mkdir()
    sweep_store.write_chunk(out, rows)
    assert main(["sweep", "--report", str(out), "--out", str(tmp_path / "atlas"), "--verify",
                 "0"]) == 0
    names = {p.name for p in (tmp_path / "atlas").iterdir()}
    assert {"atlas_speed_pitch_radius.png", "atlas_pareto.png", "atlas_best_designs.png",
            "top_designs.md", "summary.csv", "conjecture.md", "conjecture.png"} <= names
    top = (tmp_path / "atlas" / "top_designs.md").read_text()
    ok = [r for r in rows if r["family"] == "cluster" and not r["error"]]
    assert len(ok) == 2 and all(r["design_id"] in top for r in ok)
    assert "1 x InputError: the three-bead vertex angle" in top  # 40 degrees overlaps: an error
    lines = (tmp_path / "atlas" / "summary.csv").read_text().splitlines()
    assert len(lines) == 1 + len(rows) and lines[0].startswith("design_id,family")


def test_sweep_advances_a_progress_object_to_its_total(tmp_path):
    """The shared progress protocol (issue 14 item 4): a Progress of any total is advanced to
    it, in proportion to the designs stored; a re-run with nothing left fills a new bar."""
    import io

    from distributed import Client

    from symswim.progress import Progress

    spec = sweep.parse_spec({"random": {"count": 5, "seed": 2}, "chunk_size": 2})
    out = tmp_path / "out"
    assert len(sweep.pending(spec, out)) == 5
    text = io.StringIO()
    seen = []

    class Watched(Progress):
        def advance(self, amount=1.0):
            super().advance(amount)
            seen.append(self.done)

    with Client(processes=False, n_workers=1, threads_per_worker=1,
                dashboard_address=":0") as client:
        with Watched(10, "sweep rnd", enabled=True, stream=text, show_rate=True) as bar:
            res = sweep.run_sweep(spec, out, client=client, progress=bar)
    assert res.success and res.computed == 5 and sweep.pending(spec, out) == []
    # chunks of 2, 2, 1 designs: 4, 4, 2 units of the 10, in whichever order they finish
    steps = np.diff([0.0] + seen)
    assert sorted(steps) == pytest.approx([2.0, 4.0, 4.0]) and bar.done == pytest.approx(10.0)
    assert "10/10" in text.getvalue() and "/s ETA" in text.getvalue()
    again = Progress(3, enabled=False)
    res = sweep.run_sweep(spec, out, progress=again)  # all stored: no cluster is started
    assert res.skipped == 5 and res.computed == 0 and again.done == pytest.approx(3.0)


@pytest.mark.parametrize("bad", [True, False, 1])
def test_sweep_refuses_a_bool_progress(tmp_path, bad):
    spec = sweep.parse_spec({"random": {"count": 1, "seed": 0}})
    with pytest.raises(InputError, match="progress must be None or an object"):
        sweep.run_sweep(spec, tmp_path / "out", progress=bad)
    assert not (tmp_path / "out").exists()  # refused before any work


def test_chunks_one_family_each_interleaved():
    ds = [{"family": "helix", "i": i} for i in range(5)] + [{"family": "cluster", "i": i}
                                                            for i in range(3)]
    ch = sweep_engine._chunks(ds, 2)
    assert [c[0]["family"] for c in ch] == ["helix", "cluster", "helix", "cluster", "helix"]
    assert all(len({d["family"] for d in c}) == 1 for c in ch)
    assert sorted((d["family"], d["i"]) for c in ch for d in c) == sorted(
        (d["family"], d["i"]) for d in ds)


@pytest.mark.slow
def test_mesh_family(tmp_path):
    from symswim.shapes import icosphere, write_stl

    v, f = icosphere(1)
    write_stl(tmp_path / "ball.stl", v, f)
    spec = _write(tmp_path, '[meshes]\nfiles = ["ball.stl"]\nscale = 2.0\n[hydro]\npanels = 320\n')
    s = sweep.load_spec(spec)
    (d,) = sweep.expand(s)
    assert d["family"] == "mesh" and d["mesh_scale"] == 2.0
    # the id follows the file's content, not its path
    (tmp_path / "b").mkdir()
    write_stl(tmp_path / "b" / "ball.stl", v, f)
    s2 = sweep.load_spec(_write(tmp_path / "b", '[meshes]\nfiles = ["ball.stl"]\nscale = 2.0\n'
                                                 '[hydro]\npanels = 320\n'))
    assert sweep.expand(s2)[0]["design_id"] == d["design_id"]
    row = sweep.evaluate_design(d)
    D = np.reshape(row["drag"], (6, 6))
    # a sphere of radius ~2 (icosphere: inscribed): D11 ~ 6 pi a, no coupling
    assert D[0, 0] == pytest.approx(6 * math.pi * 2.0, rel=0.1)
    assert np.abs(D[:3, 3:]).max() < 1e-3 * D[0, 0]  # zero up to the discretisation
    # a faceted sphere is achiral up to the discretisation: its bound is tiny
    assert row["bound_v_ax"] is None or row["bound_v_ax"] < 1e-4 / D[0, 0]


@pytest.mark.slow
def test_existing_scheduler_on_loopback(tmp_path):
    """A scheduler and a worker started as separate processes (as on a cluster)."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    dask = str(Path(sys.executable).parent / "dask")
    logs = [open(tmp_path / f"{n}.log", "wb") for n in ("scheduler", "worker")]
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], env=env, stdout=logs[0], stderr=logs[0])]
    try:
        procs.append(subprocess.Popen([dask, "worker", addr, "--nthreads", "1", "--nworkers",
                                       "1", "--no-dashboard"], env=env, stdout=logs[1],
                                      stderr=logs[1]))
        spec = _write(tmp_path, RANDOM_SPEC.format(count=6))
        log = tmp_path / "cli"
        p = _cli([str(spec), "--out", str(tmp_path / "out"), "--scheduler", addr, "--json"], log)
        p.wait(timeout=120)
        assert p.returncode == 0, _err(log)
        import json

        res = json.loads(Path(f"{log}.out").read_text())
        assert res["computed"] == 6 and res["workers"] == 1
        rows = sweep.read_results(tmp_path / "out")
        worker_pid = procs[1].pid
        # the rows come from the separately started worker (a child of its nanny process)
        import psutil

        kids = {c.pid for c in psutil.Process(worker_pid).children(recursive=True)} | {worker_pid}
        pids = {int(w.split(":")[1]) for w in rows.column("worker").to_pylist()}
        assert pids <= kids
    finally:
        for q in reversed(procs):
            q.terminate()
        for q in procs:
            try:
                q.wait(timeout=20)
            except subprocess.TimeoutExpired:
                q.kill()
                q.wait()
        for f in logs:
            f.close()


# -- issue 32: one specification a folder, resources, costs refused up front ------------------
def _in_process_client():
    from distributed import Client

    return Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0")


def test_a_folder_belongs_to_one_specification(tmp_path, capsys):
    """Another spec's sweep into a folder mixed the two studies and ``--report`` counted both:
    refused with one line; the same spec (another name or chunk size) resumes."""
    a = _write(tmp_path, RANDOM_SPEC.format(count=2), "a.toml")
    b = _write(tmp_path, RANDOM_SPEC.format(count=3), "b.toml")
    same = _write(tmp_path, RANDOM_SPEC.format(count=2).replace('"rnd"', '"again"')
                  .replace("chunk_size = 2", "chunk_size = 1"), "same.toml")
    out = tmp_path / "out"
    with _in_process_client() as client:
        res = sweep.run_sweep(sweep.load_spec(a), out, client=client)
    assert res.success and res.computed == 2
    assert sweep.owner(out)["spec_digest"] == sweep.spec_digest(sweep.load_spec(a))
    assert main(["sweep", str(b), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds the sweep of another specification ('rnd'" in err
    assert len(_ids(out)) == 2  # nothing of b was stored
    res = sweep.run_sweep(sweep.load_spec(same), out)  # all stored: resumes, no cluster
    assert res.success and res.skipped == 2 and res.computed == 0


def test_an_old_folder_is_claimed_only_by_its_own_specification(tmp_path):
    """A folder of an earlier version (no _sweep-spec.json) is claimed by a specification that
    every stored row belongs to, and refused to any other."""
    spec2 = sweep.parse_spec({"random": {"count": 2, "seed": 3}})
    spec3 = sweep.parse_spec({"random": {"count": 3, "seed": 4}})
    out = tmp_path / "old"
    out.mkdir()
    sweep_store.write_chunk(out, sweep.run_chunk(sweep.expand(spec2)))
    with pytest.raises(InputError, match="holds 2 results of another specification"):
        sweep.prepare_out(spec3, out)
    assert sweep.owner(out) is None
    assert sweep.prepare_out(spec2, out) == []
    assert sweep.owner(out)["spec_digest"] == sweep.spec_digest(spec2)


def test_a_resource_failure_is_not_stored_as_the_designs_result(tmp_path, monkeypatch):
    """A design that raised MemoryError was stored as its row and counted done, so a re-run
    never retried it: it is left out (success False, counted), and the re-run computes it."""
    spec = sweep.parse_spec({"random": {"count": 3, "seed": 1}, "chunk_size": 3})
    victim = sweep.expand(spec)[1]["design_id"]
    real = sweep_analysis.random_mobility

    def short_of_memory(seed, index):
        if index == 1:
            raise MemoryError("Unable to allocate 74.5 GiB")
        return real(seed, index)
    monkeypatch.setattr("symswim.sweep.evaluate.random_mobility", short_of_memory)
    out = tmp_path / "out"
    with _in_process_client() as client:
        res = sweep.run_sweep(spec, out, client=client)
    assert not res.success and res.computed == 2 and res.resource_failed == 1
    assert "1 design(s) failed for lack of memory or disk, not stored" in res.message
    assert victim not in _ids(out) and [d["design_id"] for d in sweep.pending(spec, out)] == [
        victim]
    monkeypatch.setattr("symswim.sweep.evaluate.random_mobility", real)
    with _in_process_client() as client:
        res = sweep.run_sweep(spec, out, client=client)
    assert res.success and res.computed == 1 and sorted(_ids(out)) == sorted(
        d["design_id"] for d in sweep.expand(spec))


def test_a_bad_design_is_still_stored_with_its_error():
    """Only resource failures are left out: a design's own failure is its row."""
    from symswim.sweep.evaluate import is_resource_error

    (d,) = sweep.expand(sweep.parse_spec({"clusters": {"angle_deg": [40]}}))
    assert sweep.run_chunk([d])[0]["error"].startswith("InputError")
    assert not is_resource_error(OSError(2, "No such file"))


def _big_helix():
    xs = "[" + ", ".join(str(1.0 + 1e-3 * i) for i in range(1000)) + "]"
    return f"[helix]\npitch = {xs}\nhelix_radius = {xs}\narc_length = {xs}\nsection_radius = 0.1\n"


@pytest.mark.parametrize("text, fragment", [
    ("[random]\ncount = 1000000000\n", "a sweep of 1e+09 designs needs about 1e+03 GB"),
    (_big_helix(), "lower [helix] pitch x helix_radius x arc_length x section_radius"),
    ("[clusters]\nangle_deg = [90.0]\n[magnetisation]\nmode = \"grid\"\nn = 1000000000\n",
     "a magnetisation grid of 1e+09 directions needs about 184 GB"),
    ("[clusters]\nangle_deg = [90.0]\nbeads = [1000000]\n",
     "a chain of 1000000 beads (1e+08 panels)"),
    ("[clusters]\nangle_deg = [90.0]\n[record]\nrobustness_deg = 5.0\n"
     "robustness_samples = 100000000\n", "lower [record] robustness_samples"),
    ("[clusters]\nangle_deg = [90.0]\n[record]\nshare_grid = [100000, 100000]\n",
     "a regime-share grid of 1e+10 points needs about 1.56e+04 GB"),
    ("[clusters]\nangle_deg = [90.0]\n[record]\nshare_grid = [20000, 20000]\n",
     "more than the 3600 s one design may take: lower [record] share_grid"),
], ids=["random", "helix", "grid", "beads", "robustness", "share-memory", "share-time"])
def test_costly_specs_are_refused_up_front(tmp_path, capsys, monkeypatch, text, fragment):
    """These ran out of memory after 12 s, or hung; each is refused in well under a second,
    with the key that lowers it. (The memory limit is pinned at 8 GB here so that the
    messages do not depend on the machine; 1 TB for the grid that the time refuses.)"""
    time_bound = "3600 s" in fragment
    monkeypatch.setenv("SYMSWIM_MEMORY_LIMIT", "1e12" if time_bound else "8e9")
    spec = _write(tmp_path, text)
    t = time.perf_counter()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - t < 5 and err.count("\n") == 1 and fragment in err, err
    assert not (tmp_path / "o").exists()


def test_design_count_is_the_expansion():
    spec = sweep.parse_spec({"helix": {"pitch": [2, 3], "helix_radius": [0.5],
                                       "arc_length": [5, 6, 7], "section_radius": [0.1]},
                             "clusters": {"angle_deg": [90, 120], "beads": [3, 5],
                                          "dihedral_deg": [180, 90]},
                             "magnetisation": {"mode": "list",
                                               "directions": [[1, 0, 0], [0, 1, 0]]}})
    assert sweep.design_count(spec) == len(sweep.expand(spec)) == (6 + 2 + 4) * 2


@pytest.mark.parametrize("address", ["garbage", "tcp://", "", "http://127.0.0.1:8786",
                                     "file:///etc/passwd", "inproc://x", "ucx://127.0.0.1:1",
                                     "tcp://127.0.0.1:0", "tcp://127.0.0.1:99999"])
def test_a_bad_scheduler_address_is_one_line(tmp_path, capsys, address):
    spec = _write(tmp_path, RANDOM_SPEC.format(count=2))
    t = time.perf_counter()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--scheduler", address]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--scheduler must be tcp://HOST:PORT" in err, err
    assert time.perf_counter() - t < 5 and not (tmp_path / "o").exists()
    with pytest.raises(InputError, match="--scheduler must be"):
        sweep.run_sweep(sweep.load_spec(spec), tmp_path / "o", scheduler=address)


def test_a_scheduler_address_is_normalised():
    assert sweep.scheduler_address("localhost:8786") == "tcp://localhost:8786"
    assert sweep.scheduler_address("tls://sched.example.org:8786") == (
        "tls://sched.example.org:8786")


def test_a_symlinked_results_folder_is_refused(tmp_path, capsys):
    """``symswim sweep --out LINK`` wrote through a symlinked folder (the API as well)."""
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link").symlink_to(real)
    spec = _write(tmp_path, RANDOM_SPEC.format(count=2))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "link")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "it is a symbolic link" in err
    with pytest.raises(InputError, match="it is a symbolic link"):
        sweep.run_sweep(sweep.load_spec(spec), tmp_path / "link")
    assert list(real.iterdir()) == []


@pytest.mark.parametrize("text, fragment", [
    ("x = " + "[" * 100000 + "]" * 100000, "nested too deeply for the parser"),
    ("x = " + "{a = " * 50000 + "1" + "}" * 50000, "nested too deeply for the parser"),
    ("x = " + "9" * 5000, "Exceeds the limit (4300 digits)"),
])
def test_toml_bombs_in_a_spec_are_one_line(tmp_path, capsys, text, fragment):
    spec = _write(tmp_path, text)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid TOML" in err and fragment in err, err


def test_a_fifo_or_device_as_the_spec_is_refused_without_blocking(tmp_path, capsys):
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    for path in (fifo, "/dev/zero"):
        assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "not a regular file" in err, err

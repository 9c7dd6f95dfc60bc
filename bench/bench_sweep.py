"""Benchmarks of symswim.sweep: drag cost vs accuracy, per-design cost, Dask's per-task
overhead, the per-design cost with a chart and solver built per swimmer versus the per-process
parametric ones, the speed-up from 1 to 2 workers, a sweep on a scheduler and workers started as
separate processes on 127.0.0.1, and the estimate for 10^6 designs on a 100-node cluster.
Prints its numbers (the machine is shared: every timing is under contention).

    PYTHONPATH=$PWD python bench/bench_sweep.py [hydro] [design] [parametric] [overhead]
                                                [speedup] [speedup-shapes] [cluster]
                                                [estimate=DIR]
"""

from __future__ import annotations

import os

# One BLAS/OpenMP thread, as in a Dask worker (its nanny sets these): the CPU times of the
# serial parts are then comparable with a worker's, not inflated by idle BLAS threads spinning.
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import math  # noqa: E402
import shutil  # noqa: E402
import socket  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from symswim import hydro, sweep  # noqa: E402
from symswim.bound import speed_bound  # noqa: E402
from symswim.shapes import Beads, Helix  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
A_GEOM = dict(helix_radius=0.7158, pitch=1.3789, arc_length=7.0566, section_radius=0.3343)

SMALL = {"name": "bench", "chunk_size": 1,
         "helix": {"pitch": [1.5, 2.5, 3.5], "helix_radius": [0.5, 0.9], "arc_length": [4.0],
                   "section_radius": [0.4]},
         "clusters": {"angle_deg": [90.0, 110.0, 130.0, 150.0], "beads": [3]},
         "hydro": {"panels": 200}, "record": {"share_grid": [8, 9]}}


def hydro_cost():
    print("== drag from geometry: cost vs accuracy (Richardson estimate; reference = 1600 "
          "panels) ==")
    for name, shape in (("helix A", Helix(**A_GEOM)), ("three beads 90 deg",
                                                        Beads.three_bead(90.0))):
        ref = hydro.resistance(shape, panels=1600)
        print(f"{name}: reference est. error {ref.error_estimate:.2e} "
              f"({ref.stats['seconds']:.1f} s)")
        for panels in (200, 300, 450, 700, 1000):
            try:
                t = time.perf_counter()
                r = hydro.resistance(shape, panels=panels)
                dt = time.perf_counter() - t
            except Exception as exc:  # noqa: BLE001 - report and go on
                print(f"  panels {panels}: {exc}")
                continue
            true = max(hydro.relative_frobenius(r.D11, ref.D11),
                       hydro.relative_frobenius(r.D22, ref.D22))
            print(f"  panels {r.levels[-1]['n_panels']:5d}: {dt:6.2f} s  estimate "
                  f"{r.error_estimate:.2e}  vs reference {true:.2e}")


def design_cost():
    print("== per-design cost (serial, one process; CPU = process_time) ==")
    spec = sweep.load_spec(ROOT / "problems/sweeps/atlas.toml")
    ds = sweep.expand(spec)
    pick = ds[::57][:6] + [d for d in ds if d["family"] == "cluster"][::23][:4]
    for d in pick:
        t, c = time.perf_counter(), time.process_time()
        r = sweep.evaluate_design(d)
        print(f"  atlas {d['family']:7s} {d['design_id']}: CPU {time.process_time() - c:5.2f} s,"
              f" wall {time.perf_counter() - t:5.2f} s, panels {r['hydro_panels']}, "
              f"drag error {r['drag_error'] or math.nan:.1e} {r['error'][:40]}")
    ds = sweep.expand(sweep.parse_spec(SMALL))
    rows = [sweep.evaluate_design(d) for d in ds]
    for fam in ("helix", "cluster"):
        r = [x for x in rows if x["family"] == fam and not x["error"]]
        if r:
            print(f"  {fam}: {len(r)} designs, mean {np.mean([x['seconds'] for x in r]):.2f} s "
                  f"(drag {np.mean([x['drag_seconds'] for x in r]):.2f} s, optimisation "
                  f"{np.mean([x['optimise_seconds'] for x in r]):.2f} s), panels "
                  f"{sorted({x['hydro_panels'] for x in r})}")
    spec = sweep.parse_spec({"random": {"count": 50, "seed": 9}})
    t, c = time.perf_counter(), time.process_time()
    for d in sweep.expand(spec):
        sweep.evaluate_design(d)
    print(f"  random mobility (conjecture test): wall {(time.perf_counter() - t) / 50 * 1e3:.1f}"
          f" ms, CPU {(time.process_time() - c) / 50 * 1e3:.1f} ms per matrix")
    M11, M12, M22 = sweep.random_mobility(0, 0)
    for fn, label in ((lambda: speed_bound(M12, M22), "bound.speed_bound"),):
        fn()
        t = time.perf_counter()
        for _ in range(50):
            fn()
        print(f"  {label}: {(time.perf_counter() - t) / 50 * 1e3:.2f} ms")


def parametric_cost(n_shapes=8, n_random=40):
    """Per-design CPU before/after the parametric chart: every design evaluated twice in
    this process, with a ``Chart`` (CasADi Functions and an Ipopt solver built for each
    swimmer, the old path) and with the per-process ``ParametricChart`` and solver, in
    alternation; the drag solves are cached first, so the difference is the CasADi work."""
    from symswim.chart import Chart, ParametricChart

    print("== per-design cost: Chart per swimmer (before) vs parametric chart (after) ==")
    spec = sweep.load_spec(ROOT / "problems/sweeps/atlas.toml")
    ds = sweep.expand(spec)
    hel = [d for d in ds if d["family"] == "helix"][::43][:n_shapes // 2]
    clu = [d for d in ds if d["family"] == "cluster"][::29][:n_shapes // 2]
    rnd = sweep.expand(sweep.parse_spec({"random": {"count": n_random, "seed": 9}}))
    sweep.warm_up()
    drag_cpu = []
    for d in hel + clu:
        c = time.process_time()
        sweep._drag(d)
        drag_cpu.append(time.process_time() - c)
    print(f"  drag solves (cached for both paths): mean {np.mean(drag_cpu):.3f} CPU s")
    for label, group in (("atlas helix", hel), ("atlas chain", clu), ("random matrix", rnd)):
        cpu = {"Chart": [], "ParametricChart": []}
        worst = 0.0
        for d in group:
            rows = {}
            for cls in (Chart, ParametricChart):
                sweep._chart = cls
                c = time.process_time()
                rows[cls.__name__] = sweep.evaluate_design(d)
                cpu[cls.__name__].append(time.process_time() - c)
            a, b = rows["Chart"], rows["ParametricChart"]
            for k in ("v_ax_best", "bound_v_ax", "Ma_stepout", "linear_dev"):
                if a.get(k) is not None and b.get(k) is not None and a[k] != 0:
                    worst = max(worst, abs(a[k] - b[k]) / abs(a[k]))
        before, after = np.mean(cpu["Chart"]), np.mean(cpu["ParametricChart"])
        print(f"  {label:13s} ({len(group):2d}): CPU per design {before * 1e3:7.1f} ms -> "
              f"{after * 1e3:7.1f} ms (saved {(before - after) * 1e3:6.1f} ms, "
              f"{(1 - after / before) * 100:4.1f} %); largest relative difference of "
              f"v_ax_best, bound, step-out, linearity: {worst:.1e}")
    sweep._chart = ParametricChart
    t = time.perf_counter()
    for _ in range(20):
        Chart(_swimmer_A())
    t_chart = (time.perf_counter() - t) / 20
    t = time.perf_counter()
    for _ in range(20):
        ParametricChart(_swimmer_A())
    t_par = (time.perf_counter() - t) / 20
    from symswim.optimise import _build_driving_solver
    ch = Chart(_swimmer_A())
    t = time.perf_counter()
    for _ in range(10):
        _build_driving_solver(ch)
    t_sol = (time.perf_counter() - t) / 10
    print(f"  building: Chart {t_chart * 1e3:.1f} ms, its Ipopt solver {t_sol * 1e3:.1f} ms; "
          f"ParametricChart {t_par * 1e3:.2f} ms (the Functions and solver exist once per "
          "process)")
    print(f"  load average now: {os.getloadavg()}")


def _swimmer_A():
    from symswim.swimmer import load_swimmer

    return load_swimmer("A")


def _noop(x):
    return x


def overhead():
    print("== Dask per-task overhead (LocalCluster, 2 processes x 1 thread) ==")
    from distributed import Client, LocalCluster, wait

    t = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=50) as cl, Client(cl) as c:
        print(f"  cluster start: {time.perf_counter() - t:.1f} s")
        for n in (200, 2000):
            t = time.perf_counter()
            futs = c.map(_noop, range(n), pure=False)
            wait(futs)
            dt = time.perf_counter() - t
            print(f"  {n} no-op tasks: {dt:.2f} s = {dt / n * 1e3:.2f} ms per task")
            del futs


RANDOM = {"name": "bench-random", "chunk_size": 10, "random": {"count": 300, "seed": 11}}


def _cpu_seconds():
    return time.process_time()


def _measured_sweep(spec, n_workers):
    """One sweep on a fresh LocalCluster of ``n_workers``: wall time of the sweep (cluster
    start excluded, printed separately) and the CPU seconds each worker process spent on it
    (``process_time`` read on every worker with ``client.run`` before and after)."""
    from distributed import Client, LocalCluster

    t = time.perf_counter()
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0", silence_logs=50) as cl, Client(cl) as c:
        start = time.perf_counter() - t
        c.run(sweep.warm_up)
        cpu0 = c.run(_cpu_seconds)
        d = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
        try:
            t = time.perf_counter()
            res = sweep.run_sweep(sweep.parse_spec(spec), d, client=c)
            wall = time.perf_counter() - t
        finally:
            shutil.rmtree(d, ignore_errors=True)
        cpu1 = c.run(_cpu_seconds)
    cpu = [cpu1[w] - cpu0[w] for w in cpu0]
    return start, wall, cpu, res


def speedup(spec=None):
    """Speed-up 1 -> 2 workers, with the CPU each worker got: on a shared machine the wall
    time is (work) / (sum of the workers' CPU shares), so the shares say whether a second
    worker gained a second core (speed-up ~2) or only split the same one (~1)."""
    spec = spec or RANDOM
    print(f"== speed-up, {len(sweep.expand(sweep.parse_spec(spec)))} designs of "
          f"{spec['name']} (cluster start excluded, workers warmed up) ==")
    walls = {}
    for n in (1, 2):
        start, wall, cpu, res = _measured_sweep(spec, n)
        walls[n] = wall
        share = [x / wall for x in cpu]
        print(f"  {n} worker(s): {wall:.1f} s (cluster start {start:.1f} s); worker CPU "
              f"{' + '.join(f'{x:.1f}' for x in cpu)} = {sum(cpu):.1f} s, CPU share per worker "
              f"{', '.join(f'{x:.2f}' for x in share)} (sum {sum(share):.2f}); {res.message}")
    print(f"  speed-up {walls[1] / walls[2]:.2f} (ideal 2 on an idle 2-core machine; shared "
          "here: the sum of the shares is what the machine gave)")
    print(f"  load average now: {os.getloadavg()}")


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def separate_processes():
    print("== scheduler and workers as separate processes on 127.0.0.1 ==")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    bindir = Path(sys.executable).parent
    procs = [subprocess.Popen([str(bindir / "dask"), "scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        time.sleep(3)
        for _ in range(2):
            procs.append(subprocess.Popen([str(bindir / "dask"), "worker", addr, "--nthreads",
                                           "1", "--nworkers", "1", "--no-dashboard"], env=env,
                                          stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(addr, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        d = Path(tempfile.mkdtemp(prefix="bench_sweep_sep_"))
        spec = d / "spec.toml"
        spec.write_text((ROOT / "problems/sweeps/tiny.toml").read_text(), encoding="utf-8")
        t = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "symswim", "sweep", str(spec), "--out",
                              str(d / "out"), "--scheduler", addr, "--json"], env=env,
                             capture_output=True, text=True, cwd=ROOT)
        print(f"  symswim sweep --scheduler {addr}: exit {out.returncode}, "
              f"{time.perf_counter() - t:.1f} s")
        print("  " + (out.stdout.strip().replace("\n", "\n  ") or out.stderr.strip()))
        rows = sweep.read_results(d / "out")
        print(f"  rows {rows.num_rows}, workers used: "
              f"{sorted(set(rows.column('worker').to_pylist()))}")
        shutil.rmtree(d, ignore_errors=True)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def estimate(results_dir, *, overhead_ms=2.0, nodes=100, cores=32, designs=1_000_000):
    print(f"== estimate: {designs:.0e} designs on {nodes} nodes x {cores} cores ==")
    t = sweep.read_results(results_dir)
    sec = np.array([s for s, e in zip(t.column("seconds").to_pylist(),
                                      t.column("error").to_pylist()) if not e])
    mean = float(np.mean(sec))
    print(f"  measured worker time per successful design: mean {mean:.2f} s, median "
          f"{np.median(sec):.2f} s, p95 {np.percentile(sec, 95):.2f} s ({sec.size} designs, "
          "under contention)")
    chunk = 16
    tasks = designs / chunk
    compute = designs * mean / (nodes * cores)
    sched = tasks * overhead_ms / 1e3  # the scheduler is serial
    print(f"  compute {compute / 3600:.2f} h; scheduler {tasks:.0f} tasks x {overhead_ms} ms = "
          f"{sched / 60:.1f} min (overlaps the compute); total ~ "
          f"{max(compute, sched) / 3600:.2f} h")


if __name__ == "__main__":
    args = sys.argv[1:] or ["hydro", "design", "overhead", "speedup", "cluster"]
    for a in args:
        if a == "hydro":
            hydro_cost()
        elif a == "design":
            design_cost()
        elif a == "parametric":
            parametric_cost()
        elif a == "overhead":
            overhead()
        elif a == "speedup":
            speedup()
        elif a == "speedup-shapes":
            speedup(SMALL)
        elif a == "cluster":
            separate_processes()
        elif a.startswith("estimate="):
            estimate(a.split("=", 1)[1])
        else:
            sys.exit(f"unknown part {a!r}")

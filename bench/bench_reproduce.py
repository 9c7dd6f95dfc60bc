"""Benchmark of ``symswim reproduce --quick`` (issue 26: under 45 s on a 2-core machine).

Three measurements, each for the current ``PYTHONPATH``:

* ``run`` (default): the command as the README's quick start runs it (``symswim reproduce
  --quick``, one worker per core unless ``--jobs``), in a subprocess; prints the wall time,
  the CPU time of the run (its processes' user + system time) and the per-item wall times the
  command prints. On a shared machine the wall time depends on the load; the CPU time much
  less (both are printed with the load average).
* ``items``: every item, then the derivation checks, one after another in one process
  (``jobs = 1``), with the CPU time of each: what the run costs, item by item, free of the
  scheduling of the worker pool.
* ``profile ITEM``: cProfile of one item (``jobs = 1``), sorted by cumulative time.

Run::

    PYTHONPATH=$PWD python bench/bench_reproduce.py [run] [--jobs N] [--out DIR]
    PYTHONPATH=$PWD python bench/bench_reproduce.py items [--out DIR]
    PYTHONPATH=$PWD python bench/bench_reproduce.py profile transitions [--top 40]
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import re
import resource
import subprocess
import sys
import tempfile
import time


def _load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def bench_run(out: str, jobs: int | None) -> None:
    """The command in a subprocess: wall time, CPU time, per-item times."""
    cmd = [sys.executable, "-m", "symswim", "reproduce", "--quick", "--out", out]
    if jobs is not None:
        cmd += ["--jobs", str(jobs)]
    print(" ".join(cmd[1:]), f"({_load()})", flush=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    items = re.findall(r"^\s*(ok|FAILED)\s+([\d.]+) s\s+([\w-]+):", proc.stdout, re.M)
    for status, seconds, name in sorted(items, key=lambda r: -float(r[1])):
        print(f"  {name:28s} {float(seconds):7.1f} s  {status}")
    print(f"wall {wall:.1f} s, CPU {cpu:.1f} s, exit {proc.returncode} ({_load()})")
    if proc.returncode:
        print(proc.stderr[-2000:])


def bench_items(out: str) -> None:
    """Every item and the checks in this process, one at a time: CPU and wall seconds."""
    from symswim.checks import run_checks
    from symswim.reproduce import ITEMS, reproduce

    print(f"items one at a time, jobs = 1 ({_load()})", flush=True)
    rows = []
    for name in list(ITEMS) + ["checks"]:
        t, c = time.perf_counter(), time.process_time()
        if name == "checks":
            ok = all(ch.status != "failed" for ch in run_checks(quick=True))
        else:
            ok = reproduce(out, only=[name], quick=True, checks=False).ok
        rows.append((name, time.process_time() - c, time.perf_counter() - t, ok))
        print(f"  {name:28s} CPU {rows[-1][1]:6.1f} s  wall {rows[-1][2]:6.1f} s  ok={ok}",
              flush=True)
    print(f"total CPU {sum(r[1] for r in rows):.1f} s, wall {sum(r[2] for r in rows):.1f} s "
          f"({_load()})")


def bench_profile(out: str, name: str, top: int) -> None:
    """cProfile of one item, sorted by cumulative time."""
    from symswim.reproduce import reproduce

    prof = cProfile.Profile()
    prof.runcall(reproduce, out, only=[name], quick=True, checks=False)
    pstats.Stats(prof).sort_stats("cumulative").print_stats(top)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="?", default="run", choices=["run", "items", "profile"])
    ap.add_argument("item", nargs="?", help="the item to profile")
    ap.add_argument("--jobs", type=int, default=None)
    ap.add_argument("--out", default=None, help="output folder (default: a temporary one)")
    ap.add_argument("--top", type=int, default=40)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or tmp
        if args.what == "run":
            bench_run(out, args.jobs)
        elif args.what == "items":
            bench_items(out)
        else:
            if not args.item:
                ap.error("profile needs an item name")
            bench_profile(out, args.item, args.top)


if __name__ == "__main__":
    main()

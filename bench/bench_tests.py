"""Where the test suite's time goes: wall time of a run, CPU time per test, per file, per phase.

Runs ``python -m pytest`` (by default the fast selection, ``-m "not slow"``, with ``-n 2`` as
pyproject's ``-n auto`` gives on the 2-core machine) with this file loaded as a pytest plugin
in every worker (``-p bench_tests``). The plugin writes one JSON line per test phase (set-up,
call, tear-down) with its wall time and CPU time (``time.process_time`` of the worker plus the
CPU time of the subprocesses it waited for, ``RUSAGE_CHILDREN``), and one line per worker
with the CPU time it took from its start to the end of collection. CPU time is what the
comparison rests on: the machine is shared, and wall time grows with the load of others
(``uptime`` is printed before and after each run).

Printed: the wall time of the run, the load, the number of tests, the CPU time of collection
per worker, the CPU time of the tests (sum, and by phase), then the files and the tests that
took the most CPU.

Run: ``python bench/bench_tests.py [--full] [--top 40] [--out FILE.jsonl] [-- PYTEST ARGS]``
(``--full``: the whole suite, slow tests included; ``--load FILE.jsonl``: report a recorded
run again without running; ``--write-heavy SECONDS``: add the tests that took more CPU than
that to ``tests/heavy_tests.txt``, the list that ``tests/conftest.py`` marks ``slow``, so that
the fast selection stays an inner loop while the full suite keeps every test).
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import pathlib
import resource
import subprocess
import sys
import tempfile
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
_ENV = "BENCH_TESTS_OUT"


def _cpu() -> float:
    """CPU seconds of this process and of the children it has waited for."""
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + kids.ru_utime + kids.ru_stime


def _write(record: dict) -> None:
    with open(os.environ[_ENV], "a", encoding="utf-8") as f:
        f.write(json.dumps(record) + "\n")


# --- the plugin (loaded by pytest in each worker with ``-p bench_tests``) -------------------

def pytest_collection_finish(session):
    if _ENV in os.environ:
        worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
        _write({"kind": "collection", "worker": worker, "cpu": _cpu(),
                "tests": len(session.items)})


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    yield from _timed(item, "setup")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    yield from _timed(item, "call")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item):
    yield from _timed(item, "teardown")


def pytest_runtest_logreport(report):
    if _ENV in os.environ and (report.failed or report.when == "call"):
        _write({"kind": "outcome", "id": report.nodeid, "phase": report.when,
                "outcome": report.outcome})


def _timed(item, phase):
    wall, cpu = time.perf_counter(), _cpu()
    yield
    if _ENV in os.environ:
        _write({"kind": "test", "id": item.nodeid, "phase": phase,
                "wall": time.perf_counter() - wall, "cpu": _cpu() - cpu})


# --- the driver ------------------------------------------------------------------------------

def _uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def run(pytest_args: list[str], out: pathlib.Path) -> dict:
    """Run pytest with the plugin; the wall time, the load before and after, the exit code."""
    out.write_text("")
    env = dict(os.environ, **{_ENV: str(out)})
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT), str(ROOT / "bench"), env.get("PYTHONPATH", "")])
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:randomly", "-p", "bench_tests",
           *pytest_args]
    before = _uptime()
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    summary = (proc.stdout.strip().splitlines() or [""])[-1]
    return {"cmd": " ".join(cmd), "wall": wall, "before": before, "after": _uptime(),
            "code": proc.returncode, "summary": summary}


def report(records: list[dict], top: int) -> None:
    """Print the CPU time by collection, phase, file and test."""
    coll = [r for r in records if r["kind"] == "collection"]
    bad = [r for r in records if r["kind"] == "outcome" and r["outcome"] == "failed"]
    for phase, nodeid in sorted({(r["phase"], r["id"]) for r in bad}):
        print(f"FAILED ({phase}): {nodeid}")
    tests = [r for r in records if r["kind"] == "test"]
    for r in coll:
        print(f"collection, worker {r['worker']}: {r['cpu']:.1f} s CPU, {r['tests']} tests")
    ids = {r["id"] for r in tests}
    phase, by_file, by_test = collections.Counter(), collections.Counter(), collections.Counter()
    wall = 0.0
    for r in tests:
        phase[r["phase"]] += r["cpu"]
        by_file[r["id"].split("::")[0]] += r["cpu"]
        by_test[r["id"]] += r["cpu"]
        wall += r["wall"]
    total = sum(phase.values())
    phases = ", ".join(f"{k} {v:.1f}" for k, v in phase.items())
    print(f"{len(ids)} tests run: {total:.1f} s CPU ({phases}), {wall:.1f} s wall summed over "
          "the workers")
    if coll:
        # what the run would take on an idle machine: the CPU time shared out over the workers
        cpu = total + sum(r["cpu"] for r in coll)
        print(f"CPU time / {len(coll)} workers: {cpu / len(coll):.1f} s (the wall time of the run "
              "at no other load, the tests being CPU-bound)")
    print(f"\nfiles by CPU time (top {top}):")
    for name, t in by_file.most_common(top):
        print(f"  {t:7.1f} s  {name}")
    print(f"\ntests by CPU time (top {top}):")
    for name, t in by_test.most_common(top):
        print(f"  {t:7.2f} s  {name}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--full", action="store_true", help="the whole suite (slow tests too)")
    p.add_argument("--top", type=int, default=40, help="rows of the file and test tables")
    p.add_argument("--out", type=pathlib.Path, help="keep the JSON lines in this file")
    p.add_argument("--load", type=pathlib.Path, help="report a recorded run without running")
    p.add_argument("--write-heavy", type=float, metavar="SECONDS",
                   help="add the tests above this CPU time to tests/heavy_tests.txt")
    p.add_argument("pytest_args", nargs="*", help="more pytest arguments (after --)")
    args = p.parse_args(argv)
    if args.load:
        records = [json.loads(x) for x in args.load.read_text().splitlines() if x]
        report(records, args.top)
        if args.write_heavy is not None:
            write_heavy(records, args.write_heavy)
        return 0
    out = args.out or pathlib.Path(tempfile.mkdtemp()) / "bench_tests.jsonl"
    selection = [] if args.full else ["-m", "not slow"]
    info = run([*selection, "-n", "2", *args.pytest_args], out)
    print(f"{info['cmd']}\n{info['summary']} (exit {info['code']})")
    print(f"wall time {info['wall']:.1f} s\nload before: {info['before']}\n"
          f"load after:  {info['after']}\nrecords: {out}\n")
    records = [json.loads(x) for x in out.read_text().splitlines() if x]
    report(records, args.top)
    if args.write_heavy is not None:
        write_heavy(records, args.write_heavy)
    return 0 if info["code"] == 0 else 1


HEAVY = ROOT / "tests" / "heavy_tests.txt"


def write_heavy(records: list[dict], seconds: float) -> None:
    """Add the tests whose CPU time (all phases) exceeds ``seconds`` to :data:`HEAVY`, keeping
    the ones already listed (a fast-selection run does not run them)."""
    cpu = collections.Counter()
    for r in records:
        if r["kind"] == "test":
            cpu[r["id"]] += r["cpu"]
    lines = HEAVY.read_text().splitlines() if HEAVY.exists() else []
    head = [x for x in lines if x.startswith("#") or not x.strip()]
    listed = {x.strip() for x in lines if x.strip() and not x.startswith("#")}
    # ids longer than a line (a parametrisation by a whole document) are left out
    new = {i for i, c in cpu.items() if c > seconds and len(i) <= 300} - listed
    HEAVY.write_text("\n".join(head + sorted(listed | new)) + "\n")
    print(f"\n{len(new)} tests above {seconds:g} s CPU added to {HEAVY} "
          f"({len(listed | new)} listed)")


if __name__ == "__main__":
    sys.exit(main())

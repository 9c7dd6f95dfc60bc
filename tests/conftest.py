"""Shared fixtures: the shipped swimmers (loaded by name, like users do) and random swimmers."""

import os
import sys
from pathlib import Path

# One BLAS thread per test process, set before numpy loads OpenBLAS (the xdist workers inherit
# it): the suite runs one worker per core, and each worker's threaded BLAS then oversubscribes
# the cores. Measured on this 2-core machine, tests/test_wall_dynamics.py (the blob solves of
# its floor tables) with -n 2: 39.5 s wall / 74 s CPU threaded against 10.0 s / 15 s with one
# thread. The numbers of the tests do not depend on it (each comparison is within one process).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

# Keep the compiled test modules between runs even where PYTHONDONTWRITEBYTECODE is set (it is
# on this machine): pytest then rewrites the asserts of every test module again in every xdist
# worker at every run, and caches nothing. Measured on this 2-core machine, collecting the fast
# selection in one process: 7.5 s CPU with the rewriting against 3.4 s reading the cached
# modules (bench/bench_tests.py prints the collection time per worker). The cache is the usual
# __pycache__ (ignored by git), keyed on each source file's size and time like any .pyc.
sys.dont_write_bytecode = False

import numpy as np  # noqa: E402 (after the thread setting)
import pytest  # noqa: E402

import symswim  # noqa: E402

SHIPPED = ["A", "B", "meshkati2014", "morozov2017-90", "morozov2017-122.7"]


@pytest.fixture(scope="session")
def charts():
    """One compiled chart per shipped swimmer, by name."""
    return {name: symswim.Chart(symswim.load_swimmer(name)) for name in SHIPPED}


def random_swimmer(rng, *, symmetric=False, anisotropy=1.0):
    """A random swimmer with positive definite M22 (condition number up to ~ 1e2).

    ``symmetric``: diagonal M22 and m in a coordinate plane, so that c02 = 0 (like Morozov's
    clusters).
    """
    if symmetric:
        M22 = np.diag(rng.uniform(0.05, 1.0, 3) ** anisotropy)
        m = np.zeros(3)
        i, j = rng.choice(3, 2, replace=False)
        m[i], m[j] = rng.normal(size=2)
    else:
        L = np.tril(rng.normal(size=(3, 3)))
        L[np.diag_indices(3)] = np.abs(L[np.diag_indices(3)]) + 0.1
        M22 = L @ L.T * rng.uniform(0.01, 1.0)
        m = rng.normal(size=3)
    M12 = rng.normal(size=(3, 3)) * 0.05
    return symswim.Swimmer.from_mobility(M12, M22, m, name="random")


_HEAVY = Path(__file__).with_name("heavy_tests.txt")


@pytest.hookimpl(tryfirst=True)   # before the mark plugin deselects by `-m`
def pytest_collection_modifyitems(config, items):
    """Mark the measured heaviest tests (tests/heavy_tests.txt, written by
    bench/bench_tests.py --write-heavy) ``slow``: the full suite runs them, the fast selection
    ``-m "not slow"`` does not."""
    heavy = {x.strip() for x in _HEAVY.read_text().splitlines()
             if x.strip() and not x.startswith("#")}
    for item in items:
        if item.nodeid in heavy:
            item.add_marker(pytest.mark.slow)

"""Benchmark (issue 3): a 300 x 300 regime diagram against numpy's batched ``eigvals`` on the
same number of 8 x 8 companion matrices (the cost of solving a degree-8 polynomial per point).

Run ``python bench/bench_regimes.py``; best of 5 for each, printed with their ratio (target
<= 1.5), plus the time to trace the exact fold and Hopf curves, and (issue 14) the command
``symswim regimes A --npz`` end to end in a fresh process (interpreter, imports, chart build,
diagram, file) against the same floor, without and with a bytecode cache. ``--end-to-end``
runs only the last (the floor, then the command).
"""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import symswim
from symswim.regimes import boundaries, regime_diagram


def best_of(k, fn):
    best = np.inf
    for _ in range(k):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main(n=300):
    rng = np.random.default_rng(0)
    coeffs = rng.normal(size=(n * n, 8))
    comp = np.zeros((n * n, 8, 8))
    comp[:, 0, :] = -coeffs
    comp[:, np.arange(1, 8), np.arange(7)] = 1.0
    t_eig = best_of(5, lambda: np.linalg.eigvals(comp))
    print(f"numpy eigvals of {n * n} 8x8 companion matrices: {t_eig:.3f} s")
    for name, mag in [("A", None), ("B", "table"), ("meshkati2014", None)]:
        chart = symswim.Chart(symswim.load_swimmer(name, magnetisation=mag))
        s1 = chart.invariants.sigma1
        Ma = np.linspace(0, 1.05 * s1, n)
        cp = np.linspace(-1, 1, n) * min(1.0, chart.invariants.rho + 0.3)
        regime_diagram(chart, Ma[:10], cp[:10])  # warm-up
        t = best_of(5, lambda c=chart, a=Ma, b=cp: regime_diagram(c, a, b))
        t_b = best_of(1, lambda c=chart: boundaries(c))
        print(f"swimmer {name:<14} {n}x{n} regime diagram: {t:.3f} s, ratio to eigvals "
              f"{t / t_eig:.2f} (target <= 1.5); exact fold+Hopf curves: {t_b:.2f} s")


def end_to_end(t_eig, k=3):
    """``symswim regimes A --npz`` in a fresh process, best of ``k``: as the environment runs
    it, and with a bytecode cache (what an installed package has: pip compiles on install).
    With ``PYTHONDONTWRITEBYTECODE`` set and no cache, every start compiles symswim's modules
    from source; the cache goes to a temporary ``PYTHONPYCACHEPREFIX``, written by one
    untimed run."""
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as d:
        cmd = [sys.executable, "-m", "symswim", "regimes", "A", "--npz", f"{d}/r.npz"]
        cached = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        cached["PYTHONPYCACHEPREFIX"] = f"{d}/pycache"
        runs = [("as run here" + (" (no bytecode cache)" if os.environ.get(
            "PYTHONDONTWRITEBYTECODE") else ""), None), ("with a bytecode cache", cached)]
        subprocess.run(cmd, check=True, cwd=root, capture_output=True, env=cached)
        for what, env in runs:
            t = best_of(k, lambda e=env: subprocess.run(cmd, check=True, cwd=root,
                                                        capture_output=True, env=e))
            print(f"symswim regimes A --npz (300x300) end to end, {what}: {t:.3f} s, ratio to "
                  f"eigvals {t / t_eig:.2f} (target <= 1.5)")


def floor(n=300):
    """numpy's batched eigvals of ``n * n`` 8 x 8 companion matrices, best of 5."""
    rng = np.random.default_rng(0)
    comp = np.zeros((n * n, 8, 8))
    comp[:, 0, :] = -rng.normal(size=(n * n, 8))
    comp[:, np.arange(1, 8), np.arange(7)] = 1.0
    return best_of(5, lambda: np.linalg.eigvals(comp))


if __name__ == "__main__":
    if "--end-to-end" not in sys.argv[1:]:  # --end-to-end: the command only, with its floor
        main()
    t_eig = floor()
    print(f"numpy eigvals of 90000 8x8 companion matrices (floor): {t_eig:.3f} s")
    end_to_end(t_eig)

"""Benchmark of the periodic-orbit machinery: seconds per continuation step and for a branch of
50 orbits (swimmers A and B, collocation N = 40, d = 4), plus the one-off build cost.

Run: ``python bench/bench_periodic.py``.
"""

import time

import symswim
from symswim import periodic as pe


def main():
    for name, mag in (("A", None), ("B", "table")):
        sw = symswim.load_swimmer(name, magnetisation=mag)
        t0 = time.perf_counter()
        col = pe.Collocation(sw)
        t_build = time.perf_counter() - t0
        t0 = time.perf_counter()
        hps = pe.hopf_points(sw, per_curve=1)
        t_hopf = time.perf_counter() - t0
        hp = next(h for h in hps if h.real_eigenvalue < 0)
        for parameter in ("Ma", "period"):
            t0 = time.perf_counter()
            br = pe.continue_branch(col, hp, parameter=parameter, n_steps=50)
            secs = time.perf_counter() - t0
            print(f"{name}: build {t_build:.2f} s, Hopf points {t_hopf:.2f} s; branch in "
                  f"{parameter} from Ma = {hp.Ma:.4g}, cos psi = {hp.cos_psi:.4g}: "
                  f"{len(br.orbits)} orbits in {secs:.2f} s = "
                  f"{secs / max(len(br.orbits), 1) * 1e3:.1f} ms/step "
                  f"({br.stats['rejected']} rejected; {br.message})")


if __name__ == "__main__":
    main()

"""Benchmark of the Ipopt design problems: seconds per optimal-driving problem (multi-start)
and per Ipopt solve, and per joint-design problem. Run: ``python bench/bench_optimise.py``."""

from __future__ import annotations

import time

import symswim
from symswim.optimise import optimal_design, optimal_driving, optimal_magnetisation


def _time(fn, repeat=3):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main():
    cases = [("A", None), ("B", "table"), ("meshkati2014", None), ("morozov2017-90", "m3")]
    print(f"{'problem':<44} {'s/problem':>10} {'solves':>7} {'ms/solve':>9} {'iter/solve':>10}")
    for name, mag in cases:
        chart = symswim.Chart(symswim.load_swimmer(name, magnetisation=mag))
        optimal_driving(chart)  # builds and caches the Ipopt solver
        for label, kw in [("psi free", {}), ("cos psi = 0", {"cos_psi": 0.0}),
                          ("psi free, margin 0.05 sigma1",
                           {"margin": 0.05 * chart.invariants.sigma1})]:
            t, r = _time(lambda kw=kw, chart=chart: optimal_driving(chart, **kw))
            n = r.stats["solves"]
            print(f"{'driving ' + name + ' ' + label:<44} {t:10.3f} {n:7d} "
                  f"{1e3 * t / n:9.2f} {r.stats['iterations'] / n:10.1f}")
    for name in ("A", "B"):
        sw = symswim.load_swimmer(name)
        optimal_design(sw, n_random=2)  # build
        for margin in (0.0, 0.1 * symswim.invariants(sw).sigma1):
            t, r = _time(lambda margin=margin, sw=sw: optimal_design(sw, margin=margin), repeat=2)
            n = r.stats["solves"]
            print(f"{'design ' + name + f' margin {margin:.3g}':<44} {t:10.3f} {n:7d} "
                  f"{1e3 * t / n:9.2f} {r.stats['iterations'] / n:10.1f}")
        t, _ = _time(lambda sw=sw: optimal_magnetisation(sw, stable_check=False), repeat=2)
        print(f"{'magnetisation ' + name + ' (no stable check)':<44} {t:10.3f}")


if __name__ == "__main__":
    main()

"""Coverage and convergence of ``symswim.identify`` on synthetic data (random swimmers).

    python bench/bench_identify.py [--trials 40] [--n 20] [--noise 0.01]

For each trial: a random swimmer (tests/conftest.py::random_swimmer), its exact step-out curve
at ``n`` equispaced cos psi over its stable range, 1% Gaussian noise on Ma, then
``identify``; prints the fraction of trials whose 95% profile intervals contain the true
sigma1, sigma2, |c01|, |c02|, |c11|, |c12|, rho, and the interval widths against n.
"""

import argparse
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

from conftest import random_swimmer  # noqa: E402

from symswim import identify as idf  # noqa: E402

synthetic = idf.synthetic_stepout  # exact forward map + Gaussian relative noise


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--noise", type=float, default=0.01)
    ap.add_argument("--convergence", type=int, default=4, help="swimmers for the n sweep")
    ap.add_argument("--first", type=int, default=0, help="first trial seed")
    a = ap.parse_args()
    names = idf._DERIVED[:7]
    inside, times, success = [], [], 0
    for seed in range(a.first, a.first + a.trials):
        rng = np.random.default_rng(seed)
        sw = random_swimmer(rng)
        truth = idf._derived(idf.canonical_parameters(sw))
        try:
            obs = synthetic(sw, a.n, a.noise, rng)
        except RuntimeError as exc:  # symswim.equilibria's internal check (reported upstream)
            print(f"trial {seed:3d}: skipped, the forward map failed: {exc}")
            continue
        t = time.perf_counter()
        res = idf.identify(obs, noise=a.noise)
        times.append(time.perf_counter() - t)
        success += res.success
        inside.append([res.estimates[k].covers(truth[i]) for i, k in enumerate(names)])
        print(f"trial {seed:3d}: {''.join('1' if x else '0' for x in inside[-1])} "
              f"chi2/dof {res.stats['chi2_per_dof']:.2f} {times[-1]:.1f} s", flush=True)
    cov = np.mean(inside, axis=0) if inside else np.full(len(names), np.nan)
    print(f"\ncoverage of the 95% intervals over {len(inside)} trials (n = {a.n}, noise "
          f"{a.noise:.0%}), success {success}/{len(inside)}, median time "
          f"{np.median(times) if times else np.nan:.1f} s")
    for k, v in zip(names, cov):
        print(f"  {k:<8} {v:.3f}")
    print("\nconvergence: median over swimmers of relative error |est - true|/true and of the "
          "relative 95% half-width")
    for n in (10, 20, 40, 80):
        err, wid = [], []
        for seed in range(a.convergence):
            rng = np.random.default_rng(1000 + seed)
            sw = random_swimmer(rng)
            truth = idf._derived(idf.canonical_parameters(sw))
            res = idf.identify(synthetic(sw, n, a.noise, rng), noise=a.noise)
            err.append([abs(res.estimates[k].value - truth[i]) / truth[i]
                        for i, k in enumerate(names)])
            wid.append([(res.estimates[k].upper - res.estimates[k].lower) / 2 / truth[i]
                        for i, k in enumerate(names)])
        e, w = np.median(err, axis=0), np.median(wid, axis=0)
        print(f"  n = {n:3d}: " + "  ".join(f"{k} {x:.2e}/{y:.2e}" for k, x, y in
                                            zip(names, e, w)), flush=True)


if __name__ == "__main__":
    main()

"""The closed loop of ``transition --feedback`` on the case of issue 27 item 5.

Case: A to the faster branch at ``(Ma 0.015, cos psi 0.01)``, ``Ma`` in ``[0, 0.0333]``,
``cos psi`` in ``[-0.16, 0.16]``, the nominal design at ``N = 50``
(:func:`symswim.transition.design_transition`), a re-plan every 20 ``t_c``, orientation noise
0.01 rad, no delay, the 30 swimmers of ``perturbed_swimmers(A, 30, rel=0.03, angle_deg=3,
seed=2024, bistable_at=(0.015, 0.01))`` (``feedback_trials(..., seed=2024)``). The same as
``symswim transition A --Ma=0.015 --cos-psi=0.01 --to=faster --Ma-bounds=0,0.0333
--cos-psi-bounds=-0.16,0.16 --N=50 --no-retry --feedback --sample=20 --noise=0.01
--perturb=0.03,3 --trials=30 --seed=2024``.

Run: ``PYTHONPATH=$PWD python bench/bench_feedback.py --label before [--trials 30]
[--option key=value ...]``; writes ``results/transition/feedback_<label>.json`` (per trial:
landed, T, steps, the re-plan seconds) and prints mean, median, worst and the cost per re-plan.
"""

import argparse
import json
import pathlib
import time

import numpy as np

import symswim
from symswim import feedback as fb
from symswim import transition as tr

CASE = dict(Ma=0.015, cos_psi=0.01, Ma_bounds=(0, 0.0333), cos_psi_bounds=(-0.16, 0.16))
OUT = pathlib.Path(__file__).resolve().parents[1] / "results" / "transition"


def _value(text):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def run(label, trials, options):
    A = symswim.load_swimmer("A")
    t0 = time.perf_counter()
    d = tr.design_transition(A, to="faster", N=50, **CASE)
    print(f"nominal design: T = {d.T:.3f}, settle {d.settle:.1f}, success {d.success}, "
          f"{time.perf_counter() - t0:.1f} s", flush=True)
    t0 = time.perf_counter()
    done = []

    def progress(k, n):
        done.append(time.perf_counter() - t0)
        print(f"  trial {k}/{n} at {done[-1]:.0f} s", flush=True)

    r = fb.feedback_trials(d, sample=20.0, trials=trials, rel=0.03, deg=3.0, noise=0.01,
                           delay=0.0, seed=2024, progress=progress, **options)
    wall = time.perf_counter() - t0
    Ts = np.array([t.T for t in r.trials if t.success])
    st = np.concatenate([t.solve_times for t in r.trials])
    summary = {
        "label": label, "options": options, "T_nominal": d.T, "landed": int(Ts.size),
        "trials": len(r.trials), "T_mean_ratio": float(Ts.mean() / d.T),
        "T_median_ratio": float(np.median(Ts) / d.T), "T_max_ratio": float(Ts.max() / d.T),
        "replans": int(st.size), "replan_mean_s": float(st.mean()),
        "replan_median_s": float(np.median(st)), "replan_max_s": float(st.max()),
        "wall_s": wall, "load": open("/proc/loadavg").read().split()[0],
        "result": r.as_dict(),
        "per_trial": [{"T": t.T, "success": t.success, "steps": t.steps,
                       "t_release": t.t_release, "solver_failures": t.solver_failures,
                       "solve_time_sum": float(t.solve_times.sum()),
                       "message": t.message} for t in r.trials],
    }
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / f"feedback_{label}.json").write_text(json.dumps(summary, indent=1))
    print(f"{label}: {summary['landed']}/{summary['trials']} landed; T mean "
          f"{summary['T_mean_ratio']:.3f} x nominal, median {summary['T_median_ratio']:.3f}, "
          f"worst {summary['T_max_ratio']:.3f}; {st.size} re-plans, mean "
          f"{st.mean() * 1e3:.1f} ms, median {np.median(st) * 1e3:.1f} ms, max "
          f"{st.max() * 1e3:.0f} ms; {wall:.0f} s wall (load {summary['load']})", flush=True)
    return summary


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="run")
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                    help="keyword of feedback_trials (JSON value)")
    a = ap.parse_args(argv)
    opts = {k: _value(v) for k, v in (o.split("=", 1) for o in a.option)}
    run(a.label, a.trials, opts)


if __name__ == "__main__":
    main()

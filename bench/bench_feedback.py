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
``--figure before after`` draws ``results/transition/feedback.png`` from two such files (each
trial's ``T / T_nominal``, and the seconds per re-plan).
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
    done, cpu = [], []
    step = fb.ShrinkingHorizonMPC.step

    def timed_step(self, q, t):   # the controller's CPU seconds per re-plan (load-free)
        c0 = time.process_time()
        st = step(self, q, t)
        cpu.append(time.process_time() - c0)
        return st

    fb.ShrinkingHorizonMPC.step = timed_step

    def progress(k, n):
        done.append(time.perf_counter() - t0)
        print(f"  trial {k}/{n} at {done[-1]:.0f} s", flush=True)

    r = fb.feedback_trials(d, sample=20.0, trials=trials, rel=0.03, deg=3.0, noise=0.01,
                           delay=0.0, seed=2024, progress=progress, **options)
    wall = time.perf_counter() - t0
    fb.ShrinkingHorizonMPC.step = step
    cpu = np.asarray(cpu)
    Ts = np.array([t.T for t in r.trials if t.success])
    st = np.concatenate([t.solve_times for t in r.trials])
    summary = {
        "label": label, "options": options, "T_nominal": d.T, "landed": int(Ts.size),
        "trials": len(r.trials), "T_mean_ratio": float(Ts.mean() / d.T),
        "T_median_ratio": float(np.median(Ts) / d.T), "T_max_ratio": float(Ts.max() / d.T),
        "replans": int(st.size), "replan_mean_s": float(st.mean()),
        "replan_median_s": float(np.median(st)), "replan_max_s": float(st.max()),
        "replan_cpu_mean_s": float(cpu.mean()), "replan_cpu_median_s": float(np.median(cpu)),
        "replan_cpu_max_s": float(cpu.max()),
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
          f"{st.max() * 1e3:.0f} ms wall (CPU: mean {cpu.mean() * 1e3:.1f} ms, median "
          f"{np.median(cpu) * 1e3:.1f} ms, max {cpu.max() * 1e3:.0f} ms); {wall:.0f} s wall "
          f"(load {summary['load']})", flush=True)
    return summary


def figure(labels):
    """Per-trial time to land (sorted) and seconds per trial's re-plan, one colour per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for lab in labels:
        d = json.loads((OUT / f"feedback_{lab}.json").read_text())
        T = np.sort([t["T"] / d["T_nominal"] for t in d["per_trial"] if t["success"]])
        a1.plot(np.arange(1, T.size + 1), T, "o-", ms=3,
                label=f"{lab}: mean {d['T_mean_ratio']:.2f}, median {d['T_median_ratio']:.2f}, "
                      f"worst {d['T_max_ratio']:.2f} ({d['landed']}/{d['trials']} landed)")
        per = [t["solve_time_sum"] / max(t["steps"], 1) * 1e3 for t in d["per_trial"]]
        a2.plot(np.arange(len(per)), per, "o", ms=3,
                label=f"{lab}: {d['replan_mean_s'] * 1e3:.0f} ms wall (load {d['load']}), "
                      f"{d['replan_cpu_mean_s'] * 1e3:.0f} ms CPU mean per re-plan")
    a1.axhline(1.3, color="k", ls=":", lw=1, label="1.3 x nominal")
    a1.set(xlabel="trial (sorted)", ylabel="T / T nominal",
           title="A to the faster branch: time to land (closed loop)")
    a2.set(xlabel="trial", ylabel="mean wall ms per re-plan", yscale="log",
           title="controller cost per re-plan")
    a1.legend(fontsize=7)
    a2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "feedback.png", dpi=120)
    print(f"wrote {OUT / 'feedback.png'}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="run")
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                    help="keyword of feedback_trials (JSON value)")
    ap.add_argument("--figure", nargs="+", metavar="LABEL",
                    help="draw results/transition/feedback.png from these runs")
    a = ap.parse_args(argv)
    if a.figure:
        figure(a.figure)
        return
    opts = {k: _value(v) for k, v in (o.split("=", 1) for o in a.option)}
    run(a.label, a.trials, opts)


if __name__ == "__main__":
    main()

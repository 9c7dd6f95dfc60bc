"""``symswim transition``: design a minimum-time (or minimum-effort) switch between the two
stable branches at a bistable ``(Ma, cos psi)`` and verify it by simulation."""

from __future__ import annotations

from ..errors import InputError, SolverError
from ..feedback import check_feedback_options
from ..limits import check_memory
from ..protocol import check_sample_rate

# symswim.transition, .feedback, .lab, .protocol and the plotting modules are imported where
# they are used: `symswim --help` imports every command module, and on top of `import
# symswim` they cost 0.67 s (transition), 0.95 s (feedback), 0.05-0.07 s (lab, protocol)
# (measured with time.perf_counter, issue 26, load ~6 on the 2-core machine)
from ._common import (
    add_driving,
    add_json,
    add_model_error_options,
    add_swimmer,
    finite_float,
    load,
    positive_int,
    print_json,
    quantity,
    resolve_driving,
)
from ._sampling import add_sampling, check_rig, sample_rate_and_rig, slew_warnings

__all__ = ["register"]


def _pair(text, what):
    parts = text.split(",")
    try:
        lo, hi = (float(x) for x in parts)
    except ValueError:
        raise InputError(f"{what} must be LO,HI, got {text!r}") from None
    return lo, hi


def register(sub):
    p = sub.add_parser("transition",
                       help="optimal control from one stable branch to the other (OCP)")
    add_swimmer(p)
    add_driving(p)  # --Ma of the bistable operating point, or --field with --frequency
    p.add_argument("--cos-psi", type=finite_float, required=True, dest="cos_psi",
                   help="cos psi of the bistable operating point")
    p.add_argument("--to", choices=("faster", "slower"), required=True,
                   help="target: the stable equilibrium with the larger (smaller) |v_ax|")
    p.add_argument("--Ma-bounds", dest="Ma_bounds", metavar="LO,HI",
                   help="bounds on Ma(t) (default 0,sigma1)")
    p.add_argument("--cos-psi-bounds", dest="cos_psi_bounds", metavar="LO,HI",
                   help="bounds on cos psi(t) (default -1,1); e.g. --cos-psi-bounds=-0.16,0.16")
    p.add_argument("--N", type=positive_int, default=50, help="control intervals (default 50)")
    p.add_argument("--degree", type=positive_int, default=3,
                   help="collocation degree (default 3)")
    p.add_argument("--scheme", choices=("radau", "legendre"), default="radau",
                   help="collocation points of the direct collocation (default radau)")
    p.add_argument("--substeps", type=positive_int, default=1,
                   help="collocation elements per control interval (default 1; e.g. 2 for B)")
    p.add_argument("--init", choices=("jump", "bang", "fold", "low-Ma", "combined"),
                   default="jump",
                   help="initial guess: the shortest landing jump-and-dwell (default), the "
                        "shortest landing dwell at a corner of the box (bang), or a baseline")
    p.add_argument("--homotopy", choices=("effort", "track"), default="effort",
                   help="first stage: minimum variation at the guess's duration, or tracking "
                        "the guess (more robust for sensitive swimmers such as B)")
    p.add_argument("--objective", choices=("time", "effort"), default="time",
                   help="minimum time, or minimum control variation at fixed --T")
    p.add_argument("--T", type=finite_float, default=None,
                   help="duration of the control action for --objective effort (units t_c)")
    p.add_argument("--slew", metavar="DMA,DCOS",
                   help="bounds on |dMa/dt| and |dcos psi/dt| (per t_c)")
    p.add_argument("--settle", type=finite_float, default=None,
                   help="settling time allowed after T to enter the certified region "
                        "(default 3 time constants of the target)")
    p.add_argument("--no-retry", dest="retry", action="store_false",
                   help="do not retry a failed design (default: retry from the dwell that "
                        "lands deepest in its window, then with the tracking "
                        "homotopy, combined/jump guesses at 1.3, 1.0, 1.6 times their "
                        "shortest landing duration and substeps from the fastest rate)")
    p.add_argument("--baselines", action="store_true",
                   help="also time the paper's handling paths and jump-and-dwell (slower)")
    p.add_argument("--plot", metavar="FILE", help="write a figure (format from the suffix)")
    _add_protocol_options(p)
    _add_feedback_options(p)
    add_json(p)
    p.set_defaults(run=_transition)


def _add_protocol_options(p):
    """Export of the designed transition as a lab-frame field protocol (issue 15)."""

    p.add_argument("--protocol", metavar="FILE.csv", default=None,
                   help="write the transition as a field protocol t_s,Bx_T,By_T,Bz_T (needs "
                        "--field and the swimmer's [physical] table)")
    p.add_argument("--hold", type=quantity("time", allow_zero=True), default=0.0,
                   metavar="DURATION", help="append the operating point's driving for this "
                                            "long to the protocol (e.g. 5s)")
    add_sampling(p)


def _export_protocol(args, sw, driving, res, out):
    """Write ``--protocol`` and add the SI keys; returns the lines to print."""
    from ..lab import si_transition  # deferred: CLI start-up (commands/__init__)
    from ..protocol import from_transition  # deferred: CLI start-up (commands/__init__)

    sc = driving.scaling(sw)
    if sc is None:
        return []
    out.update(si_transition(res, sc))
    if args.protocol is None or res.control is None:
        return []
    rate, rig = sample_rate_and_rig(args)
    # with a rig, intervals faster than its frequency limit are played at the limit with a
    # reduced field (the same non-dimensional trajectory, stretched in time; docs/units.md)
    prot = from_transition(res, sw.physical, field=driving.field, sample_rate=rate,
                           hold=args.hold, metadata={"swimmer": sw.name},
                           frequency_max=None if rig is None else rig.frequency_max)
    problems = check_rig(prot, rig)
    if problems:
        raise InputError(f"the transition's protocol exceeds rig {rig.name!r}: {problems[0]} "
                         "(narrow --Ma-bounds or lower --field)")
    prot.save(args.protocol)
    warn = slew_warnings(prot, rig)
    out.update(protocol=str(args.protocol), protocol_samples=int(prot.t.size),
               rig_warnings=warn,
               sample_rate_Hz=rate, hold_s=args.hold,
               protocol_T_s=float(prot.metadata["T_s"]), protocol_duration_s=prot.duration)
    return [f"  wrote {args.protocol}: {prot.t.size} samples at {rate:g} Hz "
            f"({prot.duration:.4g} s, hold {args.hold:g} s)"] + [f"  rig warning: {w}"
                                                                for w in warn]


def _add_feedback_options(p):
    """Options of the closed-loop (MPC) study, ``--feedback``."""
    g = p.add_argument_group("feedback (shrinking-horizon MPC, closed loop)")
    g.add_argument("--feedback", action="store_true",
                   help="also simulate the closed loop: re-plan from the observed orientation "
                        "every --sample, on --trials perturbed swimmers")
    g.add_argument("--sample", type=finite_float, default=None, metavar="DT",
                   help="sampling interval of the controller (units t_c; needed by "
                        "--feedback)")
    g.add_argument("--noise", type=finite_float, default=0.0, metavar="SIGMA",
                   help="measurement noise: random rotation with N(0, SIGMA^2) components "
                        "(rad, default 0)")
    g.add_argument("--delay", type=finite_float, default=0.0, metavar="DT",
                   help="age of each measurement (units t_c, default 0)")
    g.add_argument("--robust-models", type=int, default=None, metavar="K",
                   dest="robust_models",
                   help="models sampled from the --perturb error ball for the controller's "
                        "robust terminal set: after the main steering it holds while every "
                        "one of them lands from the observed orientation (default 8; 0: the "
                        "nominal terminal set only)")
    add_model_error_options(g)


def _check_feedback(args):
    """Validate the feedback options before any computation; ``(rel, deg)`` or None."""
    given = [o for o, v in (("--sample", args.sample), ("--noise", args.noise or None),
                            ("--delay", args.delay or None), ("--langevin", args.langevin),
                            ("--robust-models", args.robust_models))
             if v is not None]
    if not args.feedback:
        if given:
            raise InputError(f"{given[0]} needs --feedback")
        return None
    if args.sample is None:
        raise InputError("--feedback needs --sample=DT")
    if not args.sample > 0:
        raise InputError(f"--sample must be > 0, got {args.sample:g}")
    if args.noise < 0 or args.noise > 1:
        raise InputError(f"--noise must be in [0, 1] rad, got {args.noise:g}")
    if args.delay < 0:
        raise InputError(f"--delay must be >= 0, got {args.delay:g}")
    if args.langevin is not None and not args.langevin > 0:
        raise InputError(f"--langevin must be > 0, got {args.langevin:g}")
    if args.robust_models is not None and not 0 <= args.robust_models <= 100:
        raise InputError(f"--robust-models must be an integer in [0, 100], got "
                         f"{args.robust_models}")
    rel, deg = _pair(args.perturb, "--perturb")
    if not (0 <= rel <= 0.5 and 0 <= deg < 90):
        raise InputError(f"--perturb must be REL in [0, 0.5], DEG in [0, 90), got "
                         f"{args.perturb!r}")
    # the shared closed-loop checks (trials, noise, delay), before the design is computed
    check_feedback_options(sample=args.sample, noise=args.noise, delay=args.delay,
                           trials=args.trials, rel=rel, deg=deg, langevin=args.langevin)
    return rel, deg


def _run_feedback(args, res, out, perturb):
    """The closed loop around the design ``res``: adds its keys to ``out``, prints a line."""
    from ..feedback import feedback_trials  # deferred: CLI start-up (commands/__init__)

    if not res.success:
        raise SolverError(f"feedback needs a designed transition: {res.message}")
    fbr = feedback_trials(res, sample=args.sample, trials=args.trials, rel=perturb[0],
                          deg=perturb[1], noise=args.noise, delay=args.delay, seed=args.seed,
                          langevin=args.langevin,
                          robust_models=8 if args.robust_models is None else args.robust_models)
    out.update(fbr.study_dict())   # the design keeps its own success and message
    out["feedback_message"] = fbr.message
    return fbr


def _check_args(args, driving):
    """Validate the options before any computation: ``(Ma_bounds, cos_psi_bounds, slew,
    perturb)`` (``None`` where not given)."""
    if args.protocol is not None:
        if driving.field is None:
            raise InputError("--protocol needs --field (and the swimmer's [physical] table)")

        _, rig = sample_rate_and_rig(args)
        if rig is not None and driving.field > rig.field_max * (1 + 1e-9):
            raise InputError(f"--field {driving.field:.4g} T exceeds rig {rig.name!r} "
                             f"(field_max {rig.field_max:.4g} T)")
    Mb = None if args.Ma_bounds is None else _pair(args.Ma_bounds, "--Ma-bounds")
    Cb = None if args.cos_psi_bounds is None else _pair(args.cos_psi_bounds, "--cos-psi-bounds")
    slew = None if args.slew is None else _pair(args.slew, "--slew")
    if args.objective == "effort" and args.T is None:
        raise InputError("--objective effort needs --T")
    if args.T is not None and args.objective != "effort":
        raise InputError("--T is the fixed duration of --objective effort (minimum time "
                         "chooses its own)")
    if args.protocol is None:
        unused = [o for o, v in (("--rig", args.rig), ("--sample-rate", args.sample_rate),
                                 ("--hold", args.hold or None)) if v is not None]
        if unused:
            raise InputError(f"{', '.join(unused)}: only used for the exported field "
                             "protocol; add --protocol FILE.csv")
    return Mb, Cb, slew, _check_feedback(args)


def _check_sampling(args, sw, driving, Ma_hi):
    """Before any solve (issue 32): a ``--sample-rate`` at or below the Nyquist rate of the
    fastest field the design may use (``max(Ma_hi, Ma0)`` at ``--field``, at most a rig's
    ``frequency_max``) would alias (:func:`symswim.protocol.check_sample_rate`, the one rule),
    and a ``--hold`` whose samples exceed the memory limit would be refused only after the
    design; both one-line :class:`InputError`."""
    if args.protocol is None or sw.physical is None or driving.field is None:
        return
    rate, rig = sample_rate_and_rig(args)
    Ma_top = max(float(Ma_hi), float(driving.Ma))
    f_top = sw.physical.frequency(driving.field, Ma_top)
    if rig is not None:
        f_top = min(f_top, rig.frequency_max)
    try:
        check_sample_rate(rate, f_top)
    except InputError:
        raise InputError(f"--sample-rate {rate:g} Hz is at or below the Nyquist rate "
                         f"{2 * f_top:.4g} Hz of the field (up to {f_top:.4g} Hz at Ma "
                         f"{Ma_top:.4g}): the protocol would alias; raise --sample-rate or "
                         "lower --Ma-bounds") from None
    n_hold = float(args.hold) * rate
    # as protocol.from_schedule: about 160 bytes per sample while writing
    check_memory(160.0 * n_hold, f"a protocol hold of {n_hold:.3g} samples",
                 "--hold or --sample-rate")


def _baselines_and_plot(args, sw, res, out):
    """``--baselines`` (their keys added to ``out``) and ``--plot``; returns the baselines."""
    from .. import transition as tr  # deferred: CLI start-up (commands/__init__)

    bls = {}
    if args.baselines:
        bls = tr.baselines(sw, res.endpoints, Ma_bounds=res.options["Ma_bounds"],
                           cos_psi_bounds=res.options["cos_psi_bounds"])
        out["baselines"] = {k: {"T": b.T, "success": b.success, "side": b.side,
                                "ratio": res.T / b.T if b.success else None}
                            for k, b in bls.items()}
    if args.plot and res.control is not None:
        from ..plotting.transition import plot_transition  # deferred: CLI start-up

        diag, bnd = tr.regime_backdrop(sw, res.options["Ma_bounds"],
                                       res.options["cos_psi_bounds"])
        designs = {"OCP": res}
        designs.update({k: b for k, b in bls.items() if b.success})
        plot_transition(tr.transition_figure(sw, designs, res.endpoints, diagram=diag,
                                             bounds=bnd), args.plot)
    return bls


def _print_text(sw, res, bls, extra, fbr):
    """The human-readable report."""
    e = res.endpoints
    print(f"swimmer {sw.name}: Ma = {e.Ma:g}, cos psi = {e.cos_psi:g}, to the {e.to} "
          f"branch (v_ax {e.source.v_ax:.4e} -> {e.target.v_ax:.4e})")
    print(f"  {res.message}")
    print(f"  T = {res.T:.6g} t_c on N = {res.stats['N']} intervals "
          f"(initial guess: {res.stats['init']})")
    v = res.verification
    if v is not None:
        print(f"  verification (Dormand-Prince, then hold for {v.t_end - res.T:.4g}): "
              f"{v.message}; settled q = [{', '.join(f'{x:.5f}' for x in v.q_final)}], "
              f"v_ax = {v.v_ax_final:.4e}")
    for k, b in bls.items():
        r = f"{res.T / b.T:.3f}" if b.success else "-"
        print(f"  baseline {k:9s} T = {b.T:.5g}  OCP/baseline = {r}")
    for line in extra:
        print(line)
    if fbr is not None:
        print(f"  closed loop: {fbr.message}")


def _transition(args):
    from .. import transition as tr  # deferred: CLI start-up (commands/__init__)

    sw = load(args)
    driving = resolve_driving(args, sw)
    Mb, Cb, slew, perturb = _check_args(args, driving)
    if args.protocol is not None:
        _check_sampling(args, sw, driving, tr.control_box(sw, Ma_bounds=Mb,
                                                          cos_psi_bounds=Cb)[0][1])
    design = tr.design_transition_auto if args.retry else tr.design_transition
    res = design(sw, Ma=driving.Ma, cos_psi=args.cos_psi, to=args.to,
                 Ma_bounds=Mb, cos_psi_bounds=Cb, N=args.N, degree=args.degree,
                 scheme=args.scheme, objective=args.objective, T=args.T,
                 slew=slew, settle=args.settle, substeps=args.substeps,
                 init=args.init, homotopy=args.homotopy)
    out = res.as_dict()
    if args.retry:
        out["attempts"] = [{"init": a[0], "T_guess": a[1], "substeps": a[2], "homotopy": a[3],
                            "success": a[4], "seconds": a[5]}
                           for a in res.stats.get("attempts", [])]
    bls = _baselines_and_plot(args, sw, res, out)
    extra, failed = [], None
    try:
        extra = _export_protocol(args, sw, driving, res, out) if res.success else []
    except InputError as e:   # the design is printed before the export's refusal
        failed = e
    fbr = None
    if perturb is not None and failed is None:
        try:
            fbr = _run_feedback(args, res, out, perturb)
        except InputError as e:   # e.g. a --sample the design's horizon cannot hold
            failed = e            # the design is printed first, then the refusal
    if args.json:
        print_json(out)
    else:
        _print_text(sw, res, bls, extra, fbr)
    if failed is not None:
        raise failed
    if not res.success:
        raise SolverError(f"transition not designed: {res.message}")

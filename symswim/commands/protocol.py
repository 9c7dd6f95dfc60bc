"""``symswim protocol constant|simulate``: export a constant driving as a lab-frame field
protocol (CSV ``t_s,Bx_T,By_T,Bz_T``), and play any protocol file on a swimmer."""

from __future__ import annotations

from ..errors import InputError
from ..units import format_quantity as fq
from ._common import add_json, defer, finite_float, load, parse_vector, print_json, quantity
from ._sampling import add_sampling, check_rig, sample_rate_and_rig, slew_warnings

__all__ = ["register"]


def register(sub):
    p = sub.add_parser("protocol", help="lab-frame field protocols B(t): export and playback")
    psub = p.add_subparsers(dest="what", metavar="ACTION", required=True)

    c = psub.add_parser("constant", help="write a constant driving as a protocol CSV")
    c.add_argument("swimmer", metavar="SWIMMER", help="swimmer with a [physical] table")
    c.add_argument("--magnetisation", metavar="X,Y,Z|NAME", help="override the magnetisation")
    c.add_argument("--field", type=quantity("field"), required=True, metavar="B",
                   help="field magnitude, e.g. 5mT")
    c.add_argument("--frequency", type=quantity("frequency", allow_zero=True), required=True,
                   metavar="F", help="rotation frequency, e.g. 2Hz")
    c.add_argument("--cos-psi", type=finite_float, required=True, dest="cos_psi",
                   help="cos of the cone angle, in [-1, 1]")
    c.add_argument("--duration", type=quantity("time"), required=True, metavar="T",
                   help="length of the protocol, e.g. 10s")
    add_sampling(c)
    c.add_argument("--out", required=True, metavar="FILE.csv", help="protocol file to write")
    add_json(c)
    c.set_defaults(run=_constant)

    s = psub.add_parser("simulate", help="play a protocol file on a swimmer")
    s.add_argument("protocol", metavar="FILE.csv", help="protocol (t_s,Bx_T,By_T,Bz_T)")
    s.add_argument("swimmer", metavar="SWIMMER", help="swimmer with a [physical] table")
    s.add_argument("--magnetisation", metavar="X,Y,Z|NAME", help="override the magnetisation")
    s.add_argument("--q0", default=None, metavar="Q1,Q2,Q3,Q4",
                   help="start orientation (convention of `symswim simulate`; default the "
                        "file's q0, else 0,0,0,1)")
    s.add_argument("--tol", type=finite_float, default=1e-2,
                   help="classification tolerance (sign-free quaternion distance)")
    s.add_argument("--window", type=quantity("time"), default=None, metavar="T",
                   help="settling window at the end (default 10%% of the duration)")
    s.add_argument("--plot", metavar="FILE", help="figure of the path in µm")
    add_json(s)
    # the positional PROTOCOL is read, not written: not an output for cli.check_outputs
    s.set_defaults(run=_simulate, output_kinds={"protocol": None})


def _constant(args):
    from ..protocol import constant  # deferred: CLI start-up (commands/__init__)

    sw = load(args)
    if sw.physical is None:
        raise InputError(f"swimmer {sw.name!r} has no [physical] table (length, moment)")
    if not -1 <= args.cos_psi <= 1:
        raise InputError(f"cos psi must lie in [-1, 1], got {args.cos_psi:g}")
    rate, rig = sample_rate_and_rig(args)
    prot = constant(sw.physical, field=args.field, frequency=args.frequency,
                    cos_psi=args.cos_psi, duration=args.duration, sample_rate=rate,
                    metadata={"swimmer": sw.name})
    problems = check_rig(prot, rig)
    if problems:
        raise InputError(f"the protocol exceeds rig {rig.name!r}: {problems[0]}")
    prot.save(args.out)
    d = {"out": str(args.out), "samples": int(prot.t.size), "t_s": prot.duration,
         "rig_warnings": slew_warnings(prot, rig),
         "sample_rate_Hz": rate, "Ma": sw.physical.mason(args.field, args.frequency),
         "field_T": args.field, "frequency_Hz": args.frequency, "cos_psi": args.cos_psi}
    if args.json:
        print_json(d)
        return
    print(f"wrote {args.out}: {d['samples']} samples at {rate:g} Hz over {prot.duration:g} s "
          f"(Ma = {d['Ma']:.6g})")


def _simulate(args):
    from ..protocol import play, read_protocol  # deferred: CLI start-up (commands/__init__)

    prot = read_protocol(args.protocol)
    sw = load(args)
    q0 = None if args.q0 is None else parse_vector(args.q0, 4, "--q0")
    if args.tol <= 0:
        raise InputError(f"--tol must be > 0, got {args.tol:g}")
    res = play(prot, sw, q0=q0, tol=args.tol, window=args.window)
    if args.plot:
        from ..plotting.protocol import plot_playback  # deferred: CLI start-up (commands/__init__)

        title = f"{args.protocol} on swimmer {sw.name}"
        defer(args, lambda: plot_playback(res, args.plot, title=title))
    if args.json:
        print_json(res.as_dict())
        return
    d = res.as_dict()
    x = ", ".join(fq(v, "length") for v in d["x_final_m"])
    print(f"swimmer {sw.name}: {d['samples']} samples over {fq(d['t_s'], 'time')}; final "
          f"driving {fq(res.field_T, 'field')} at {fq(res.frequency_Hz, 'frequency')}, "
          f"cos psi {res.cos_psi:.4g} about the axis (Ma {res.Ma:.5g})")
    axis = ", ".join(f"{v:.4g}" for v in res.axis)
    print(f"  q_final = [{', '.join(f'{v: .6f}' for v in res.q_final)}]; x_final = [{x}] "
          f"(net displacement {fq(float(sum(v * v for v in d['x_final_m'])) ** 0.5, 'length')})")
    print(f"  {res.message}; mean speed along the field's cone axis [{axis}] over the last "
          f"{fq(res.window_s, 'time')}: {fq(res.speed_m_per_s, 'speed')}")

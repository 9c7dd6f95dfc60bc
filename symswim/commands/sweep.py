"""``symswim sweep SPEC.toml --out DIR`` (a design sweep on Dask) and ``symswim sweep --report
DIR`` (the atlas: figures and a table of the top designs)."""

from __future__ import annotations

from ..errors import InputError
from ..progress import Progress
from ._common import add_json, nonneg_int, positive_int, print_json

__all__ = ["register"]


def register(sub):
    p = sub.add_parser("sweep", help="design sweep over shapes, magnetisations and drivings "
                                     "(Dask), or its atlas (--report)")
    p.add_argument("spec", nargs="?", metavar="SPEC.toml",
                   help="sweep specification (see problems/sweeps/ and docs/sweep.md); with "
                        "--report: report only the designs of this specification")
    p.add_argument("--out", metavar="DIR",
                   help="results folder (Parquet chunks; re-running resumes); with --report: "
                        "where the atlas goes (default: the results folder)")
    p.add_argument("--workers", type=positive_int, metavar="N",
                   help="worker processes of the local cluster (default: the cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="connect to this Dask scheduler (tcp://host:port) instead")
    p.add_argument("--retries", type=positive_int, default=3,
                   help="Dask retries of a chunk whose worker died (default 3)")
    p.add_argument("--progress", action="store_true",
                   help="show the progress bar even when stderr is not a terminal")
    p.add_argument("--report", metavar="DIR",
                   help="write the atlas of the results in DIR (no sweep is run)")
    p.add_argument("--top", type=positive_int, default=10,
                   help="designs in the table of the atlas (default 10)")
    p.add_argument("--verify", type=nonneg_int, default=3,
                   help="counter-examples of the conjecture re-checked by the joint design "
                        "(optimise.optimal_design) in the report (default 3)")
    add_json(p)
    p.set_defaults(run=_run, output_kinds={"out": "dir"})


def _run(args):
    from pathlib import Path


    if args.report is not None:
        if args.workers is not None or args.scheduler is not None:
            raise InputError("--workers and --scheduler do not apply to --report")
        return _report(args)
    if args.spec is None:
        raise InputError("sweep needs SPEC.toml (or --report DIR)")
    if args.out is None:
        raise InputError("sweep needs --out DIR")
    if args.workers is not None and args.scheduler is not None:
        raise InputError("give --workers (a local cluster) or --scheduler (an existing one), "
                         "not both")
    from ..sweep import load_spec, prepare_out, run_sweep, scheduler_address  # deferred: CLI

    if args.scheduler is not None:
        scheduler_address(args.scheduler)  # checked before the specification is read
    spec = load_spec(args.spec)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} exists and is not a folder")
    # designs of this run, with rate and time left; on a terminal unless --progress forces it
    todo = prepare_out(spec, out)  # made and claimed for this specification, or refused
    with Progress(len(todo), f"sweep {spec.name}", show_rate=True,
                  enabled=True if args.progress else None) as bar:
        res = run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler,
                        progress=bar, retries=args.retries)
    if args.json:
        print_json(res.as_dict())
    else:
        print(res.message)
        print(f"results: {res.out}")
    return 0 if res.success else 1


def _report(args):
    from pathlib import Path

    from ..sweep import conjecture_summary, read_results  # deferred: CLI start-up
    from ..sweep.report import write_atlas  # deferred: CLI start-up (commands/__init__)

    src = Path(args.report)
    if not src.is_dir():
        raise InputError(f"--report {src}: not a folder")
    dest = Path(args.out) if args.out else src
    if dest.exists() and not dest.is_dir():
        raise InputError(f"--out {dest} exists and is not a folder")
    table = read_results(src)
    if args.spec is not None:  # only the designs of this specification
        import pyarrow as pa
        import pyarrow.compute as pc

        from ..sweep import expand, load_spec  # deferred: CLI start-up (commands/__init__)

        ids = pa.array(sorted(d["design_id"] for d in expand(load_spec(args.spec))))
        table = table.filter(pc.is_in(table.column("design_id"), value_set=ids))
        if table.num_rows == 0:
            raise InputError(f"no results of {args.spec} in {src}")
    dest.mkdir(parents=True, exist_ok=True)
    summary = None  # the conjecture's verdict, computed here (the plotting only draws it)
    if any(a is not None for a in table.column("attained").to_pylist()):
        summary = conjecture_summary(table, verify=args.verify)
    files = write_atlas(table, dest, top=args.top, summary=summary)
    if args.json:
        print_json({"rows": table.num_rows, "files": [str(f) for f in files]})
    else:
        print(f"{table.num_rows} designs; wrote " + ", ".join(str(f) for f in files))
    return 0

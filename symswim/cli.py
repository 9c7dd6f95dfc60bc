"""The ``symswim`` command: a thin layer over the Python API.

Errors a user can cause print one line on stderr and exit with code 2; no traceback. Numeric
options accept ``--option=value`` (negative values and exponent notation included).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings

import numpy as np

from .errors import SymswimError

__all__ = ["main", "build_parser"]

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line and exit code 2."""

    def error(self, message):
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def _finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return v


def _add_swimmer(p):
    p.add_argument("swimmer", metavar="SWIMMER",
                   help="shipped swimmer name (see `symswim swimmers`) or path to a TOML file")
    p.add_argument("--magnetisation", metavar="X,Y,Z|NAME",
                   help="override the magnetisation: a direction (normalised) or a name from "
                        "the file's [magnetisations] table")


def _add_json(p):
    p.add_argument("--json", action="store_true", help="print JSON for machines")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="symswim", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("swimmers", help="list the shipped swimmers")
    _add_json(p)

    p = sub.add_parser("invariants", help="SVD invariants of P = M22 [m]x")
    _add_swimmer(p)
    _add_json(p)

    p = sub.add_parser("equilibria", help="every relative equilibrium at (Ma, cos psi)")
    _add_swimmer(p)
    p.add_argument("--Ma", type=_finite_float, required=True, help="Mason number (>= 0)")
    p.add_argument("--cos-psi", type=_finite_float, required=True, dest="cos_psi",
                   help="cosine of the cone angle psi, in [-1, 1]")
    _add_json(p)
    return parser


def _parse_magnetisation(text):
    if text is None:
        return None
    parts = text.split(",")
    if len(parts) == 1 and not _is_number(parts[0]):
        return text.strip()  # a name
    if len(parts) != 3 or not all(_is_number(x) for x in parts):
        raise SymswimError(f"--magnetisation must be X,Y,Z or a name, got {text!r}")
    return [float(x) for x in parts]


def _is_number(s):
    try:
        float(s)
        return True
    except ValueError:
        return False


def _load(args):
    from .swimmer import load_swimmer

    return load_swimmer(args.swimmer, magnetisation=_parse_magnetisation(args.magnetisation))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _print_json(obj):
    print(json.dumps(_jsonable(obj), indent=2, allow_nan=False))


# -- commands ------------------------------------------------------------------------------
def _cmd_swimmers(args):
    from .swimmer import load_swimmer, swimmer_names

    rows = []
    for name in swimmer_names():
        sw = load_swimmer(name)
        rows.append({"name": name, "magnetisation": sw.magnetisation.tolist(),
                     "magnetisations": sorted(sw.magnetisations),
                     "source": " ".join(sw.source.split())})
    if args.json:
        _print_json({"swimmers": rows})
        return
    for r in rows:
        alts = r["magnetisations"]
        alts = f"  (magnetisations: {', '.join(alts)})" if alts else ""
        print(f"{r['name']:<20} {r['source'][:70]}...{alts}")


def _cmd_invariants(args):
    from .invariants import invariants

    sw = _load(args)
    inv = invariants(sw)
    if args.json:
        d = inv.as_dict()
        d.update(swimmer=sw.name, magnetisation=sw.magnetisation.tolist())
        _print_json(d)
        return
    print(f"swimmer {sw.name}, m = [{', '.join(f'{x:.4f}' for x in sw.magnetisation)}]")
    for key in ("sigma1", "sigma2", "c01", "c02", "c11", "c12", "theta0", "rho"):
        print(f"  {key:<7} = {getattr(inv, key): .6g}")
    print("  (beta2 = beta0 x beta1 right-handed; sign of beta1 such that c01 > 0)")


def _cmd_equilibria(args):
    from .equilibria import solve

    sw = _load(args)
    res = solve(sw, args.Ma, args.cos_psi)
    if args.json:
        _print_json(res.as_dict())
        return
    print(f"swimmer {sw.name}: Ma = {res.Ma:g}, cos psi = {res.cos_psi:g}: "
          f"{res.count} equilibria, {res.stable_count} stable")
    if res.message:
        print(f"  note: {res.message}")
    if res.count:
        print(f"  {'#':>2} {'theta':>9} {'phi':>8} {'index':>5} {'stable':>6} {'v_ax':>12} "
              f"{'pitch':>10} {'radius':>9} {'twin':>4}  max Re(eig)")
    for k, e in enumerate(res):
        print(f"  {k:>2} {e.theta:9.5f} {e.phi:8.5f} {e.index:5d} {str(e.stable):>6} "
              f"{e.v_ax:12.4e} {e.pitch:10.4e} {e.radius:9.4e} {e.twin:4d}  "
              f"{e.eigenvalues.real.max(): .3e}")


_COMMANDS = {
    "swimmers": _cmd_swimmers,
    "invariants": _cmd_invariants,
    "equilibria": _cmd_equilibria,
}


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"symswim: warning: {message}", file=sys.stderr)


def main(argv=None) -> int:
    """Entry point of the ``symswim`` console script; returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.version:
            from . import __version__

            print(__version__)
            return 0
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        warnings.showwarning = _one_line_warning
        _COMMANDS[args.command](args)
        return 0
    except _UsageError as exc:
        print(f"{exc}", file=sys.stderr)
        return EXIT_USAGE
    except SymswimError as exc:
        print(f"symswim: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("symswim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # an internal error: one line unless debugging
        if os.environ.get("SYMSWIM_DEBUG"):
            raise
        print(f"symswim: internal error: {type(exc).__name__}: {exc} "
              "(set SYMSWIM_DEBUG=1 for a traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

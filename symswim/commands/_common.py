"""Helpers shared by the command modules of ``symswim`` (argument types, swimmer loading,
JSON output). Every command module in this package defines ``register(subparsers)``, which adds
its sub-commands with ``set_defaults(run=function)``; :mod:`symswim.cli` discovers them."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from ..errors import SymswimError

__all__ = ["finite_float", "positive_int", "nonneg_int", "add_swimmer", "add_json", "load",
           "print_json", "jsonable", "parse_vector"]


def finite_float(text: str) -> float:
    """argparse type: a finite float (exponent notation and negative values accepted)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return v


def _int_at_least(text: str, lowest: int) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v < lowest:
        raise argparse.ArgumentTypeError(f"must be >= {lowest}: {text!r}")
    return v


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def nonneg_int(text: str) -> int:
    """argparse type: an integer >= 0 (seeds, counts that may be zero)."""
    return _int_at_least(text, 0)


def add_swimmer(p):
    """The positional SWIMMER and the ``--magnetisation`` override."""
    p.add_argument("swimmer", metavar="SWIMMER",
                   help="shipped swimmer name (see `symswim swimmers`) or path to a TOML file")
    p.add_argument("--magnetisation", metavar="X,Y,Z|NAME",
                   help="override the magnetisation: a direction (normalised) or a name from "
                        "the file's [magnetisations] table")


def add_json(p):
    p.add_argument("--json", action="store_true", help="print JSON for machines")


def parse_vector(text, n, what):
    """``"x,y,z"`` -> list of ``n`` floats, or :class:`SymswimError`."""
    parts = text.split(",")
    try:
        values = [float(x) for x in parts]
    except ValueError:
        values = None
    if values is None or len(values) != n or not all(math.isfinite(v) for v in values):
        raise SymswimError(f"{what} must be {n} comma-separated numbers, got {text!r}")
    return values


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


def load(args):
    """The swimmer named by ``args.swimmer`` with ``args.magnetisation`` applied."""
    from ..swimmer import load_swimmer

    return load_swimmer(args.swimmer, magnetisation=_parse_magnetisation(args.magnetisation))


def jsonable(obj):
    """Plain JSON types; NaN and infinities become ``null``."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def print_json(obj):
    print(json.dumps(jsonable(obj), indent=2, allow_nan=False))

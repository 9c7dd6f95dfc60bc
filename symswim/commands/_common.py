"""Helpers shared by the command modules of ``symswim`` (argument types, swimmer loading,
JSON output). Every command module in this package defines ``register(subparsers)``, which adds
its sub-commands with ``set_defaults(run=function)``; :mod:`symswim.cli` discovers them."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shutil

from ..errors import InputError, SymswimError
from ..files import jsonable
from ..swimmer import load_swimmer
from ..units import parse_quantity

__all__ = ["finite_float", "positive_int", "nonneg_int", "grid_int", "add_swimmer", "add_json",
           "load", "print_json", "defer", "jsonable", "parse_vector", "parse_interval",
           "check_interval", "quantity", "add_driving",
           "resolve_mason", "resolve_driving", "Driving", "check_figure_tools",
           "add_model_error_options"]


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


def grid_int(text: str) -> int:
    """argparse type: a number of grid points, an integer >= 2 (a grid spans its range)."""
    return _int_at_least(text, 2)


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


def add_model_error_options(g):
    """The simulated swimmers of a closed-loop study (``transition --feedback``, ``navigate
    --feedback``): ``--perturb``, ``--trials``, ``--langevin``, ``--seed`` (checked by
    :func:`symswim.feedback.check_feedback_options`)."""
    g.add_argument("--perturb", default="0.03,3", metavar="REL,DEG",
                   help="model error of the simulated swimmers: relative error of the M12 and "
                        "M22 entries and the magnetisation turned by DEG degrees (default "
                        "0.03,3)")
    g.add_argument("--trials", type=positive_int, default=3,
                   help="closed-loop trials (default 3)")
    g.add_argument("--langevin", type=finite_float, default=None, metavar="XI",
                   help="thermal noise on the simulated swimmers: Langevin number "
                        "xi = |m| B / (k_B T) (> 0, as in 'symswim noise'; default none)")
    g.add_argument("--seed", type=int, default=0, help="seed of perturbations and noise")


def parse_vector(text, n, what):
    """``"x,y,z"`` -> list of ``n`` finite floats, or a one-line :class:`InputError`."""
    parts = text.split(",")
    try:
        values = [float(x) for x in parts]
    except ValueError:
        values = None
    if values is None or len(values) != n or not all(math.isfinite(v) for v in values):
        raise InputError(f"{what} must be {n} comma-separated numbers, got {text!r}")
    return values


def check_interval(lo, hi, what, *, lower=None, upper=None, text=None):
    """``(lo, hi)`` if ``lo < hi`` and both lie in ``[lower, upper]`` (a bound ``None`` is
    open), else a one-line :class:`InputError` naming ``what`` and ``text`` (default
    ``"LO HI"``). The one check of every interval option (``--Ma-range LO HI``,
    ``--Ma-bounds LO,HI``, ...)."""
    got = f"{lo:g} {hi:g}" if text is None else repr(text)
    if not lo < hi:
        raise InputError(f"{what} must have LO < HI, got {got}")
    if lower is not None and lo < lower or upper is not None and hi > upper:
        span = f"[{'-inf' if lower is None else f'{lower:g}'}, " \
               f"{'inf' if upper is None else f'{upper:g}'}]"
        raise InputError(f"{what} must lie in {span}, got {got}")
    return float(lo), float(hi)


def parse_interval(text, what, *, lower=None, upper=None):
    """``"LO,HI"`` -> ``(lo, hi)`` with ``lo < hi`` inside ``[lower, upper]``, or a one-line
    :class:`InputError` (see :func:`check_interval`): the one parser of interval options."""
    lo, hi = parse_vector(text, 2, what)
    return check_interval(lo, hi, what, lower=lower, upper=upper, text=text)


def _parse_magnetisation(text):
    if text is None:
        return None
    parts = text.split(",")
    if len(parts) == 1 and not _is_number(parts[0]):
        return text.strip()  # a name
    if len(parts) != 3 or not all(_is_number(x) for x in parts):
        raise InputError(f"--magnetisation must be X,Y,Z or a name, got {text!r}")
    return [float(x) for x in parts]


def _is_number(s):
    try:
        float(s)
        return True
    except ValueError:
        return False


def check_figure_tools(path, *, option: str = "--plot") -> None:
    """Refuse, before any work, a figure whose format needs a program that is not installed:
    ``.pgf`` needs matplotlib's TeX system (``rcParams["pgf.texsystem"]``, ``xelatex`` by
    default) to measure its text; every other format of :data:`symswim.files.FIGURE_FORMATS`
    is written by matplotlib alone. One-line :class:`InputError`.

    Examples
    --------
    >>> check_figure_tools("regimes.png")
    >>> check_figure_tools(None)
    """
    if path is None or not str(path).lower().endswith(".pgf"):
        return
    import matplotlib  # deferred: only for .pgf (the CLI starts without matplotlib)

    tex = matplotlib.rcParams["pgf.texsystem"]
    if shutil.which(tex) is None:
        raise InputError(f"cannot write {option} {str(path)!r}: the .pgf format needs {tex}, "
                         "which is not installed; write .pdf or .svg instead")


def load(args):
    """The swimmer named by ``args.swimmer`` with ``args.magnetisation`` applied; a ``--plot``
    of ``args`` is checked first (:func:`check_figure_tools`: every command that draws loads
    its swimmer before any work)."""
    check_figure_tools(getattr(args, "plot", None))
    return load_swimmer(args.swimmer, magnetisation=_parse_magnetisation(args.magnetisation))


def defer(args, write) -> None:
    """Queue ``write()`` (a figure, an ``.npz``, a file) to run after the command has printed
    its result: a write that fails then costs one error line, never the printed result.
    ``symswim.cli`` runs the queue in order (issue 13: a failing ``--plot`` used to stop the
    ``--json`` output)."""
    args.__dict__.setdefault("_deferred", []).append(write)


def print_json(obj):
    print(json.dumps(jsonable(obj), indent=2, allow_nan=False))


def quantity(dimension: str, *, allow_zero: bool = False):
    """argparse type: a physical quantity as a unit string (``5mT``, ``20Hz``, ``20um``) or a
    bare number in SI, converted to its SI value by :func:`symswim.units.parse_quantity`."""
    def parse(text: str) -> float:
        try:
            return parse_quantity(text, dimension, allow_zero=allow_zero)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = dimension  # argparse names the type in its messages
    return parse


def add_driving(p, *, required: bool = True):
    """The driving of a rotating field: ``--Ma``, or ``--field=B --frequency=F`` (unit
    strings, for a swimmer with a ``[physical]`` table). Any two of the three fix the third
    (``Ma = 2 pi f eta l^3 / (|m| B)``); :func:`resolve_mason` / :func:`resolve_driving`
    read them. ``required`` makes some driving compulsory."""
    p.add_argument("--Ma", type=finite_float, default=None,
                   help="Mason number (>= 0)" + (" (or --field and --frequency)"
                                                 if required else ""))
    p.add_argument("--field", type=quantity("field"), default=None, metavar="B",
                   help="field magnitude with a unit, e.g. 5mT (needs the swimmer's [physical] "
                        "table); with --frequency instead of --Ma")
    p.add_argument("--frequency", type=quantity("frequency", allow_zero=True), default=None,
                   metavar="F", help="rotation frequency of the field, e.g. 20Hz or 125rad/s")
    p.set_defaults(_driving_required=required)


@dataclasses.dataclass(frozen=True)
class Driving:
    """A resolved driving: the Mason number and, when the swimmer's physical data and the
    options fix them, the field magnitude [T] and the rotation frequency [Hz]."""

    Ma: float | None
    field: float | None = None
    frequency: float | None = None

    def scaling(self, swimmer):
        """The swimmer's :class:`~symswim.swimmer.Scaling` at this field, or ``None``."""
        if self.field is None or swimmer.physical is None:
            return None
        return swimmer.physical.scaling(self.field)


def resolve_driving(args, swimmer) -> Driving:
    """The :class:`Driving` given by ``--Ma``, ``--field`` and ``--frequency`` (any two).

    ``--Ma`` alone needs no physical data; every other combination needs the swimmer's
    ``[physical]`` table (one-line :class:`SymswimError` otherwise). ``--Ma`` with ``--field``
    gives the frequency; ``--Ma`` with ``--frequency`` the field. When the driving is optional
    (``add_driving(p, required=False)``), ``--field`` alone sets the field scale of outputs
    (``Driving(None, field, None)``)."""
    Ma = getattr(args, "Ma", None)
    B = getattr(args, "field", None)
    f = getattr(args, "frequency", None)
    given = [x is not None for x in (Ma, B, f)]
    if all(given):
        raise SymswimError("give two of --Ma, --field, --frequency, not all three")
    if not any(given):
        if getattr(args, "_driving_required", True):
            raise SymswimError("the driving is required: --Ma, or --field and --frequency")
        return Driving(None)
    if Ma is not None and B is None and f is None:
        return Driving(Ma, None, None)
    optional = not getattr(args, "_driving_required", True)
    if Ma is None and B is not None and f is None and optional:
        if swimmer.physical is None:
            raise SymswimError(f"swimmer {swimmer.name!r} has no [physical] table (length, "
                               "moment): --field needs it")
        return Driving(None, B, None)  # a field scale only (no driving of its own)
    if Ma is None and (B is None or f is None):
        raise SymswimError("--field and --frequency go together (or give --Ma)")
    phys = swimmer.physical
    if phys is None:
        raise SymswimError(f"swimmer {swimmer.name!r} has no [physical] table (length, moment):"
                           " --field/--frequency need it; give --Ma instead")
    if Ma is None:
        return Driving(phys.mason(B, f), B, f)
    if Ma < 0:
        raise SymswimError(f"--Ma must be >= 0, got {Ma:g}")
    if B is not None:
        return Driving(Ma, B, phys.frequency(B, Ma))
    if Ma == 0:
        raise SymswimError("--Ma=0 with --frequency leaves the field undetermined; give --field")
    # Ma = 2 pi f eta l^3 / (|m| B)  =>  B = 2 pi f eta l^3 / (|m| Ma)
    try:
        B = 2 * math.pi * f * phys.viscosity * phys.length**3 / (phys.moment * Ma)
    except (OverflowError, ZeroDivisionError):  # |m| Ma underflows to 0 (--Ma=1e-320)
        B = math.inf
    if not (math.isfinite(B) and B > 0):
        raise SymswimError(f"--Ma={Ma:g} with --frequency={f:g}Hz gives no finite positive "
                           "field")
    phys.scaling(B)  # the scales of that field in the floating-point range (else one line)
    return Driving(Ma, B, f)


def resolve_mason(args, swimmer) -> float | None:
    """The Mason number of the driving options (see :func:`resolve_driving`); ``None`` only
    when the driving is optional and none is given."""
    return resolve_driving(args, swimmer).Ma

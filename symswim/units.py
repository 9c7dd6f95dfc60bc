"""Physical quantities at the edges of symswim: unit strings in, SI floats out.

Inside symswim everything is the paper's non-dimensional scaling; physical units appear only
at the boundary (command line, files, JSON, figures). This module turns a unit string such as
``"5mT"``, ``"20 Hz"``, ``"20um"`` or ``"1mPa*s"`` into the SI value of a named dimension and
formats an SI value back with an SI prefix (``1.2e-5`` m/s -> ``"12 µm/s"``).

Unit strings are parsed with `pint <https://pint.readthedocs.io>`_ (a well-kept units library
with SI prefixes, ``µ``/``u`` for micro, products and powers such as ``A*m^2``). pint is
imported lazily, only when a string carries a unit: importing pint and building its registry
costs about 0.4 s (measured on the shared 2-core machine under contention: ``import pint``
0.27-0.33 s, ``UnitRegistry()`` 0.15 s), twice the start-up of the whole ``symswim --help``
(0.21 s). Bare numbers never load it.

Frequencies: ``Hz`` counts cycles per second and ``rad/s`` (or ``deg/s``, ``rpm``) angle per
second. pint treats the radian as dimensionless (1 rad/s would silently become 1 Hz), so any
angle unit in a frequency is converted explicitly: ``f = (angle rate in rad/s) / (2 pi)``.
The same holds for a rate of change of frequency (``rad/s^2``). Angles are checked as a
dimension of their own: a frequency (or its rate) takes the angle to the power 0 (``Hz``,
``1/s``) or 1 (``rad/s``, ``deg/s``, ``rpm``), every other quantity the power 0; so ``Hz/rad``,
``rad**2/s``, ``sr/s`` or ``mT*rad`` are refused, not read as something else.
"""

from __future__ import annotations

import decimal
import functools
import math
import re

from .errors import InputError

__all__ = ["DIMENSIONS", "parse_quantity", "format_quantity"]

#: Accepted dimensions: name -> (SI unit for pint, symbol used when formatting).
DIMENSIONS = {
    "field": ("tesla", "T"),
    "frequency": ("hertz", "Hz"),
    "length": ("meter", "m"),
    "time": ("second", "s"),
    "viscosity": ("pascal * second", "Pa s"),
    "moment": ("ampere * meter ** 2", "A m²"),
    "density": ("kilogram / meter ** 3", "kg/m³"),
    "temperature": ("kelvin", "K"),
    "speed": ("meter / second", "m/s"),
    "volume": ("meter ** 3", "m³"),
    "field_rate": ("tesla / second", "T/s"),
    "frequency_rate": ("hertz / second", "Hz/s"),
}

# dimensions whose formatted value takes an SI prefix (the others are printed as they are)
_PREFIXED = {"field", "frequency", "length", "time", "viscosity", "speed", "field_rate",
             "frequency_rate"}
_PREFIXES = [(1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"),
             (1e-9, "n"), (1e-12, "p"), (1e-15, "f")]
# prefixes that read naturally per dimension (no "kT" or "Ms" on a micro-swimmer bench)
_ALLOWED = {
    "frequency": {"G", "M", "k", "", "m", "µ"},
    "time": {"", "m", "µ", "n"},
    "viscosity": {"", "m", "µ"},
}

_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


@functools.lru_cache(maxsize=1)
def _registry():
    import pint  # lazy: ~0.4 s with the registry, see the module docstring

    return pint.UnitRegistry()


def parse_quantity(text: str | float, dimension: str, *, allow_zero: bool = False) -> float:
    """SI value of a quantity given as a unit string (or a bare number, taken in SI).

    Parameters
    ----------
    text : str or float
        ``"5mT"``, ``"5 mT"``, ``"20Hz"``, ``"125.7 rad/s"``, ``"20um"``, ``"1mPa*s"``,
        ``"1e-12 A*m^2"``, ``"0.005"`` (SI), ... A number (int/float) is taken in SI.
    dimension : str
        One of :data:`DIMENSIONS`: ``field`` [T], ``frequency`` [Hz], ``length`` [m],
        ``time`` [s], ``viscosity`` [Pa s], ``moment`` [A m^2], ``density`` [kg/m^3],
        ``temperature`` [K], ``speed`` [m/s], ``volume`` [m^3], ``field_rate`` [T/s],
        ``frequency_rate`` [Hz/s].
    allow_zero : bool
        Accept zero (e.g. a static field, frequency 0); the value must be positive otherwise.

    Returns
    -------
    float
        The value in the SI unit of ``dimension`` (frequencies in Hz, i.e. cycles per second).

    Raises
    ------
    InputError
        One line: unknown dimension or unit, wrong dimension, NaN/inf, negative (or zero).

    Examples
    --------
    >>> parse_quantity("5mT", "field"), parse_quantity("20 Hz", "frequency")
    (0.005, 20.0)
    >>> parse_quantity("20um", "length"), parse_quantity(0.005, "field")
    (2e-05, 0.005)
    >>> round(parse_quantity("125.66 rad/s", "frequency"), 3)
    19.999
    >>> parse_quantity("5 Hz", "field")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: '5 Hz' is not a field (expected a unit like 5mT; 'Hz' is 1 / [time])
    """
    if dimension not in DIMENSIONS:
        raise InputError(f"unknown dimension {dimension!r} (known: {', '.join(DIMENSIONS)})")
    si_unit, symbol = DIMENSIONS[dimension]
    if isinstance(text, bool):
        raise InputError(f"{dimension} must be a number or a unit string, got {text!r}")
    if isinstance(text, (int, float)):
        value, unit = float(text), ""
    elif isinstance(text, str):
        match = _NUMBER.match(text)
        if match is None:
            raise InputError(f"not a {dimension} quantity: {text!r} (expected a number "
                             f"followed by a unit, e.g. {_example(dimension)})")
        value, unit = float(match.group(1)), match.group(2)
    else:
        raise InputError(f"{dimension} must be a number or a unit string, got {text!r}")
    if unit:
        value = _convert(value, unit, dimension, si_unit, text)
    if not math.isfinite(value):
        raise InputError(f"{dimension} must be finite, got {text!r}")
    if value < 0 or (value == 0 and not allow_zero):
        need = "non-negative" if allow_zero else "positive"
        raise InputError(f"{dimension} must be {need}, got {text!r}")
    return value


def _example(dimension):
    return {"field": "5mT", "frequency": "20Hz", "length": "20um", "time": "10s",
            "viscosity": "1mPa*s", "moment": "1e-12A*m^2", "density": "1000kg/m^3",
            "temperature": "293.15K", "speed": "10um/s", "volume": "1um^3",
            "field_rate": "1T/s", "frequency_rate": "10Hz/s"}[dimension]


_UNIT_CHARS = re.compile(r"^[\w µμ°*/^.()\-+]+$")


def _convert(value, unit, dimension, si_unit, text):
    if not _UNIT_CHARS.match(unit):  # pint's tokenizer would skip stray characters ("m?")
        raise InputError(f"cannot read the unit in {text!r} for a {dimension} "
                         f"(e.g. {_example(dimension)})")
    ureg = _registry()
    try:
        # "1/s" arrives as "/s": read it as a reciprocal unit
        units = ureg.parse_units(unit) if not unit.startswith("/") else \
            1 / ureg.parse_units(unit[1:])
        one = ureg.Quantity(1.0, units)
        ok = one.check(ureg.parse_units(si_unit).dimensionality)
    except Exception as exc:  # pint raises many kinds (undefined unit, tokenizer, syntax)
        hint = "unknown unit" if "Undefined" in type(exc).__name__ else "cannot read the unit"
        raise InputError(f"{hint} in {text!r} for a {dimension} (e.g. {_example(dimension)})"
                         ) from None
    if not ok:
        raise InputError(f"{text!r} is not a {dimension} (expected a unit like "
                         f"{_example(dimension)}; {unit!r} is {one.dimensionality})")
    angle = dict(one.to_root_units().unit_items()).get("radian", 0)
    rate = dimension in _ANGLE_RATES
    if angle not in ((0, 1) if rate else (0,)):
        raise InputError(f"{text!r} is not a {dimension}: its unit carries an angle to the "
                         f"power {angle:g} (expected a unit like {_example(dimension)}"
                         f"{' or an angle per second, rad/s' if rate else ''})")
    if ureg.Quantity(0.0, units).m_as(si_unit) != 0:  # an affine unit (degC, degF)
        return float(ureg.Quantity(value, units).m_as(si_unit))
    if angle:
        return value * _clean(one.m_as(_ANGLE_RATES[dimension])) / (2 * math.pi)
    return _times(value, _clean(one.m_as(si_unit)))


#: Dimensions that may be given as angle rates, with that rate's SI unit (converted / 2 pi).
_ANGLE_RATES = {"frequency": "radian / second", "frequency_rate": "radian / second ** 2"}


def _times(value, factor):
    """``value * factor``, exact in decimal when the factor is a power of ten (20 um is
    2e-05 m, not 20 * 1e-06 = 1.9999999999999998e-05)."""
    k = math.log10(factor)
    if k == round(k) and 10.0 ** round(k) == factor:
        return float(decimal.Decimal(repr(value)).scaleb(round(k)))
    return value * factor


def _clean(factor):
    """pint's prefix factors carry round-off (1 um -> 9.999999999999999e-07 m); the factors
    of SI units are decimal constants, so 15 significant digits restore them exactly."""
    return float(f"{float(factor):.15g}")


def format_quantity(value_SI: float, dimension: str, *, digits: int = 3) -> str:
    """Human-readable value with an SI prefix: ``format_quantity(1.2e-5, "speed")`` ->
    ``"12 µm/s"``; ``format_quantity(0.005, "field")`` -> ``"5 mT"``.

    ``digits`` significant digits; NaN/inf are printed as such; dimensions without a natural
    prefix (moment, density, temperature, volume) keep their SI unit, in exponent notation if
    needed (``"1e-12 A m²"``).

    Parameters
    ----------
    value_SI : float
        The value in the SI unit of ``dimension``.
    dimension : str
        One of :data:`DIMENSIONS`.
    digits : int
        Significant digits.

    Returns
    -------
    str

    Raises
    ------
    InputError
        Unknown dimension.

    Examples
    --------
    >>> format_quantity(1.2e-5, "speed"), format_quantity(0.005, "field")
    ('12 µm/s', '5 mT')
    >>> format_quantity(1.0016e-3, "viscosity"), format_quantity(1e-12, "moment")
    ('1 mPa s', '1e-12 A m²')
    """
    if dimension not in DIMENSIONS:
        raise InputError(f"unknown dimension {dimension!r} (known: {', '.join(DIMENSIONS)})")
    symbol = DIMENSIONS[dimension][1]
    v = float(value_SI)
    if not math.isfinite(v) or v == 0 or dimension not in _PREFIXED:
        return f"{v:.{digits}g} {symbol}"
    allowed = _ALLOWED.get(dimension, {p for _, p in _PREFIXES})
    candidates = [(f, p) for f, p in _PREFIXES if p in allowed]  # largest first
    i = next((k for k, (f, _) in enumerate(candidates) if abs(v) >= f), len(candidates) - 1)
    mantissa = float(f"{v / candidates[i][0]:.{digits}g}")
    if abs(mantissa) >= 1000 and i > 0 and candidates[i - 1][0] == 1000 * candidates[i][0]:
        i -= 1  # 999.96 um rounds to 1 mm, not "1e+03 um"
        mantissa = float(f"{v / candidates[i][0]:.{digits}g}")
    factor, prefix = candidates[i]
    text = f"{mantissa:.{digits}g}"
    if dimension == "viscosity":
        return f"{text} {prefix}Pa s"
    return f"{text} {prefix}{symbol}"

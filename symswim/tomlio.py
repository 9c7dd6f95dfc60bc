"""TOML in and out, in one place: reading with ``tomllib`` (``tomli`` on Python 3.10), writing
with tomli-w (keys quoted and strings escaped as TOML requires, so every file symswim writes
loads again), and one-line errors for files that cannot be read."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from .errors import InputError
from .files import read_text

__all__ = ["loads", "read", "dumps", "TOMLDecodeError"]

TOMLDecodeError = tomllib.TOMLDecodeError


def loads(text: str, *, where: str = "TOML") -> dict:
    """Parse ``text``; a syntax error is one line naming ``where``, and so are the inputs
    the parser itself cannot take: nesting deeper than Python's recursion limit (about a
    thousand levels of arrays or inline tables) and integers of more than 4300 digits.

    Parameters
    ----------
    text : str
        TOML text.
    where : str
        Name of the source in the error message.

    Returns
    -------
    dict
        The parsed tables.

    Raises
    ------
    InputError
        ``text`` is not valid TOML.

    Examples
    --------
    >>> loads('name = "A"')
    {'name': 'A'}
    >>> loads("a = ", where="f.toml")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: f.toml: not valid TOML (...)
    >>> loads("a = " + "[" * 5000 + "]" * 5000, where="deep.toml")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: deep.toml: not valid TOML (nested too deeply for the parser)
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{where}: not valid TOML ({exc})") from None
    except RecursionError:
        raise InputError(f"{where}: not valid TOML (nested too deeply for the parser)") from None
    except ValueError as exc:  # an integer beyond Python's digit limit for int(str)
        raise InputError(f"{where}: not valid TOML ({str(exc).split(';')[0]})") from None


def read(path: str | Path, *, what: str = "file") -> dict:
    """Parse the TOML file ``path``; a missing, unreadable, non-UTF-8 or invalid file (or a
    directory) is one line.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, in error messages ("sweep spec", "group file", ...).

    Returns
    -------
    dict
        The parsed tables.

    Raises
    ------
    InputError
        The file cannot be read or parsed.

    Examples
    --------
    >>> read("no/such/file.toml", what="group file")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: cannot read group file 'no/such/file.toml': No such file ...
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{str(path)!r} is a directory, not a {what}")
    return loads(read_text(path, what), where=str(path))


def _plain(v, where="value"):
    """Plain TOML-writable values (lists, floats, str, bool, tables); non-finite refused."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x, f"{where}.{k}") for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_plain(x, where) for x in (v.tolist() if isinstance(v, np.ndarray) else v)]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(float(v)):
            raise InputError(f"cannot write a non-finite number to TOML ({where})")
        return float(v)
    if isinstance(v, str):
        return v
    raise InputError(f"cannot write {type(v).__name__} to TOML ({where})")


def dumps(data: Mapping[str, Any]) -> str:
    """TOML text of ``data`` (numpy arrays and scalars allowed; floats written losslessly).

    Parameters
    ----------
    data : mapping
        Tables, lists, numbers (finite), strings and booleans; numpy arrays become lists.

    Returns
    -------
    str
        TOML text that :func:`loads` reads back to equal values.

    Raises
    ------
    InputError
        A non-finite number or a value TOML cannot hold.

    Examples
    --------
    >>> import numpy as np
    >>> text = dumps({"name": "A", "magnetisation": np.array([0.6, 0.8, 0.0])})
    >>> loads(text)
    {'name': 'A', 'magnetisation': [0.6, 0.8, 0.0]}
    """
    import tomli_w

    return tomli_w.dumps(_plain(data))

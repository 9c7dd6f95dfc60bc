"""Resource limits: how much memory a computation may take, checked before it starts.

The limit is ``SYMSWIM_MEMORY_LIMIT`` (bytes) when set, else half of the machine's physical
memory. Computations that can estimate their memory up front (dense boundary-integral solves,
regime grids, batches of trajectories) call :func:`check_memory` before allocating, and refuse
with one line that names the option that lowers the request.
"""

from __future__ import annotations

import os

from .errors import InputError

__all__ = ["memory_limit", "check_memory"]


def memory_limit() -> float:
    """Bytes a computation may use: ``SYMSWIM_MEMORY_LIMIT`` if set, else half the memory.

    Returns
    -------
    float
        The limit in bytes.

    Raises
    ------
    InputError
        ``SYMSWIM_MEMORY_LIMIT`` is set but not a positive number.

    Examples
    --------
    >>> memory_limit() > 0
    True
    """
    env = os.environ.get("SYMSWIM_MEMORY_LIMIT")
    if env:
        try:
            value = float(env)
        except ValueError:
            value = float("nan")
        if not value > 0:
            raise InputError(f"SYMSWIM_MEMORY_LIMIT must be a positive number of bytes, "
                             f"got {env!r}")
        return value
    try:
        return 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return 8e9


def check_memory(need: float, what: str, option: str) -> None:
    """Refuse (one-line :class:`InputError`) a request of ``need`` bytes above the limit.

    ``what`` describes the request ("a regime grid of 300 x 300 points"), ``option`` names what
    lowers it ("--n-Ma / --n-cos-psi").

    Parameters
    ----------
    need : float
        Estimated bytes of the request.
    what : str
        What is requested (first words of the message).
    option : str
        The option or argument that lowers the request (end of the message).

    Raises
    ------
    InputError
        ``need`` exceeds :func:`memory_limit`.

    Examples
    --------
    >>> check_memory(1e3, "a small grid", "--n-Ma")
    >>> check_memory(1e30, "a regime grid of 1e15 points", "--n-Ma / --n-cos-psi")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: a regime grid of 1e15 points needs about 1e+21 GB, more than ...
    """
    limit = memory_limit()
    if need > limit:
        raise InputError(f"{what} needs about {need / 1e9:.3g} GB, more than the limit of "
                         f"{limit / 1e9:.3g} GB (half the memory, or SYMSWIM_MEMORY_LIMIT): "
                         f"lower {option}")

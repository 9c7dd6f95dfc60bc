"""Exceptions and warnings of symswim.

Every error a user can cause derives from :class:`SymswimError`; the command line turns it
into one line on stderr and exit code 2.
"""

__all__ = ["SymswimError", "InputError", "SolverError", "AsymmetryWarning"]


class SymswimError(Exception):
    """Base class of the errors symswim raises on purpose."""


class InputError(SymswimError, ValueError):
    """Bad input: wrong shape, non-finite entry, out-of-range parameter, unknown name, ..."""


class SolverError(SymswimError, RuntimeError):
    """A numerical method failed and has no meaningful last iterate to return."""


class AsymmetryWarning(UserWarning):
    """A matrix that should be symmetric was not (within tolerance) and has been symmetrised."""

"""The bad-input table, one module per area so that several people can add rows at once.

Each module ``tests/badinput/<area>.py`` defines ``CASES``, a list of ``(argv, fragment)``
rows (``{d}`` in an argument is the folder of the ``files`` fixture of
``tests/test_bad_input.py``), and may define ``make_files(d)`` to write the input files its
rows need into that folder. ``tests/test_bad_input.py`` gathers every module's rows into one
parametrised test with one promise: exit code 2 and one line on stderr that contains the
fragment, never a traceback or an "internal error".
"""

from __future__ import annotations

import importlib
import pkgutil

__all__ = ["areas"]


def areas():
    """The area modules of the table, sorted by name."""
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    return [importlib.import_module(f"{__name__}.{n}") for n in names]

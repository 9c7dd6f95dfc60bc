"""symswim: relative equilibria and dynamics of magnetic micro-swimmers in Stokes flow.

The specification is the paper "Relative Equilibria of Magnetic Micro-Swimmers"
(Rüegg-Reymond & Lessinnes); see the README for a tour.
"""

from .chart import Chart
from .equilibria import Equilibrium, EquilibriumBatch, EquilibriumSet, solve, solve_batch
from .errors import AsymmetryWarning, InputError, SolverError, SymswimError
from .invariants import Invariants, invariants
from .swimmer import Physical, Scaling, Swimmer, load_swimmer, swimmer_names

__all__ = [
    "dynamics", "optimise", "regimes", "Chart", "Equilibrium", "EquilibriumBatch",
    "EquilibriumSet", "solve", "solve_batch",
    "AsymmetryWarning", "InputError", "SolverError", "SymswimError", "Invariants", "invariants",
    "Physical", "Scaling", "Swimmer", "load_swimmer", "swimmer_names",
]

__version__ = "0.1.0"

#: Submodules reachable as attributes (``symswim.dynamics.integrate``) but imported on first
#: use, so that a command's start-up pays only for what it runs (issue 14).
_LAZY = ("dynamics", "optimise", "regimes")


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'symswim' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

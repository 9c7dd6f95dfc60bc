"""The one plot convention, ``plot_x(data, path=None, *, ax=None, ...) -> Figure``, pinned for
every plotting module."""

from __future__ import annotations

import importlib
import inspect

import pytest

MODULES = ["dynamics", "environment", "gravity", "group", "identify", "noise", "optimise",
           "periodic", "protocol", "regimes", "shapes", "sweep", "transition"]
#: plot_angle_sweep draws two arrays (angles and speeds) that no result object holds yet:
#: its data are its first two arguments.
#: plot_closed_loop draws a nominal design and the closed-loop trials run from it: two results.
TWO_DATA = {"plot_angle_sweep", "plot_closed_loop"}


def _plots():
    for name in MODULES:
        mod = importlib.import_module(f"symswim.plotting.{name}")
        for fn_name in mod.__all__:
            fn = getattr(mod, fn_name)
            if callable(fn) and (fn_name.startswith("plot_") or fn_name == "phase_portrait"):
                yield pytest.param(fn, id=f"{name}.{fn_name}")


@pytest.mark.parametrize("fn", list(_plots()))
def test_plot_follows_the_convention(fn):
    params = list(inspect.signature(fn).parameters.values())
    k = 2 if fn.__name__ in TWO_DATA else 1
    assert all(p.kind is p.POSITIONAL_OR_KEYWORD for p in params[:k])
    path = params[k]
    assert path.name == "path" and path.default is None and path.kind is path.POSITIONAL_OR_KEYWORD
    rest = params[k + 1:]
    assert all(p.kind is p.KEYWORD_ONLY for p in rest)
    ax = [p for p in rest if p.name == "ax"]
    assert ax and ax[0].default is None
    assert inspect.signature(fn).return_annotation in ("Figure", "matplotlib.figure.Figure")

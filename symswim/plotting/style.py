"""Shared figure style: colours and saving, used by every plotting module.

Colours follow the paper where it states them: stable in green, unstable in red, Hopf
bifurcations in blue; folds are black.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..files import atomic_path

if TYPE_CHECKING:
    from collections.abc import Iterator, Sequence
    from os import PathLike
    from types import ModuleType

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["COLORS", "pyplot", "save", "draft", "REGIME_COLORS", "new_axes", "new_panels",
           "finish"]

#: Rendering of :func:`save` inside :func:`draft`: ``None`` (full quality) or the dpi.
_DRAFT_DPI = None

COLORS = {
    "stable": "#1a9641",
    "unstable": "#d7191c",
    "hopf": "#2c7bb6",
    "fold": "#000000",
    "selfint": "#7b3294",
    "highlight": "#ff7f00",
    "neutral": "#7f7f7f",
}

#: Fill colours of the regime labels "stable/total" of the paper's regime diagrams.
REGIME_COLORS = {
    "0/0": "#ffffff",
    "1/4": "#a6d96a",
    "2/4": "#1a9641",
    "2/8": "#fdae61",
    "0/4": "#d7191c",
    "1/8": "#abd9e9",
    "0/8": "#7b3294",
    "1/2": "#e0f3f8",
    "0/2": "#f4a582",
    "1/6": "#92c5de",
    "2/6": "#b2abd2",
    "0/6": "#878787",
}


def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` with the Agg backend (headless).

    The backend is selected without forcing it, so a backend chosen before (e.g. in a notebook)
    stays.

    Returns
    -------
    module
        ``matplotlib.pyplot``.

    Examples
    --------
    >>> plt = pyplot()
    >>> fig = plt.figure()
    >>> plt.get_backend().lower(), plt.fignum_exists(fig.number)
    ('agg', True)
    >>> plt.close(fig)
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


@contextlib.contextmanager
def draft(dpi: int = 50) -> Iterator[None]:
    """Figures saved inside this context are drafts: rendered at ``dpi``, without the tight
    bounding box (one draw instead of two) and without the layout engine's pass.
    ``symswim reproduce --quick`` uses it: the figures are there to be checked for
    existence, not looked at; half its time was rendering.

    Parameters
    ----------
    dpi : int
        Resolution of the drafts (an upper bound: a smaller ``dpi`` passed to :func:`save`
        stays).

    Yields
    ------
    None
        The previous setting is restored on exit, also after an exception.

    Examples
    --------
    A 4 x 3 inch figure saved at the default 200 dpi (the tight bounding box pads it by 0.1
    inch on each side), then as a draft:

    >>> import tempfile, pathlib
    >>> from matplotlib.image import imread
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     full = imread(save(pyplot().figure(figsize=(4, 3)), pathlib.Path(tmp) / "a.png"))
    ...     with draft():
    ...         rough = imread(save(pyplot().figure(figsize=(4, 3)), pathlib.Path(tmp) / "b.png"))
    >>> full.shape[:2], rough.shape[:2]
    ((640, 840), (150, 200))
    """
    global _DRAFT_DPI
    old, _DRAFT_DPI = _DRAFT_DPI, int(dpi)
    try:
        yield
    finally:
        _DRAFT_DPI = old


def save(fig: Figure, path: str | PathLike, *, dpi: int = 200) -> Path:
    """Save ``fig`` to ``path`` (format from the suffix) atomically and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; it is closed afterwards, also if saving fails.
    path : str or path-like
        Output file; missing parent folders are created. The file appears complete or not at
        all (written to a temporary name and renamed).
    dpi : int
        Resolution (at most the :func:`draft` resolution inside a draft context). Outside a
        draft the bounding box is tight.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> plt = pyplot()
    >>> fig, ax = plt.subplots()
    >>> _ = ax.plot([0, 1], [0, 1])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = save(fig, pathlib.Path(tmp) / "sub" / "line.svg")
    ...     out.name, out.read_text().startswith("<?xml")
    ('line.svg', True)
    >>> plt.fignum_exists(fig.number)
    False
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tight = {"bbox_inches": "tight"} if _DRAFT_DPI is None else {}
    dpi = dpi if _DRAFT_DPI is None else min(dpi, _DRAFT_DPI)
    if _DRAFT_DPI is not None:
        # a draft skips the layout engine's pass too (constrained layout: 0.8 s of the 1.6 s
        # a transition figure took to save)
        fig.set_layout_engine("none")
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or None, **tight)
    finally:
        pyplot().close(fig)
    return path


def new_axes(ax: Axes | None = None, *, figsize: tuple[float, float] = (6.4, 4.2)):
    """The figure and axes a plot draws on: those of ``ax`` when given (a panel of the
    caller's figure), else a new figure of ``figsize`` inches with one axes. The one
    convention of symswim's plots is ``plot_x(data, path=None, *, ax=None) -> Figure``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes, optional
    figsize : (float, float)

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)

    Examples
    --------
    >>> fig, ax = new_axes()
    >>> new_axes(ax)[0] is fig
    True
    >>> pyplot().close(fig)
    """
    if ax is not None:
        return ax.figure, ax
    return pyplot().subplots(figsize=figsize)


def new_panels(ax=None, nrows: int = 1, ncols: int = 1, *,
               figsize: tuple[float, float] = (6.4, 4.2),
               projections: Sequence[str | None] | None = None, **subplots_kw):
    """The figure and the ``nrows x ncols`` panels a figure of several panels draws on: the
    axes ``ax`` when given (panels of the caller's figure, any array-like of ``nrows * ncols``
    axes in row order), else a new figure of ``figsize`` inches. A figure of several panels
    takes them through the same ``ax`` keyword as a figure of one (:func:`new_axes`).

    Parameters
    ----------
    ax : array_like of matplotlib.axes.Axes, optional
        The panels, ``nrows * ncols`` of them (3-D ones where ``projections`` asks for them).
    nrows, ncols : int
        Shape of the grid of panels.
    figsize : (float, float)
        Size of a new figure in inches.
    projections : sequence of str or None, optional
        One projection per panel in row order (``"3d"`` or None) for a new figure; when
        given, the panels are added one by one (``Figure.add_subplot``) and ``subplots_kw``
        is not used.
    **subplots_kw
        Passed to ``pyplot.subplots`` for a new figure (``sharey``, ``gridspec_kw``, ...).

    Returns
    -------
    (matplotlib.figure.Figure, numpy.ndarray of matplotlib.axes.Axes)
        The axes with shape ``(nrows, ncols)``.

    Raises
    ------
    InputError
        If ``ax`` does not hold ``nrows * ncols`` axes.

    Examples
    --------
    >>> fig, axes = new_panels(None, 1, 2, figsize=(8, 3))
    >>> axes.shape, new_panels(axes, 1, 2)[0] is fig
    ((1, 2), True)
    >>> new_panels(axes[0, 0], 1, 2)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: ax: 2 axes expected (a 1 x 2 grid of panels), got 1
    >>> pyplot().close(fig)
    """
    if ax is not None:
        axes = np.array(ax, dtype=object).ravel()
        if axes.size != nrows * ncols:
            raise InputError(f"ax: {nrows * ncols} axes expected (a {nrows} x {ncols} grid of "
                             f"panels), got {axes.size}")
        return axes[0].figure, axes.reshape(nrows, ncols)
    if projections is None:
        return pyplot().subplots(nrows, ncols, figsize=figsize, squeeze=False, **subplots_kw)
    fig = pyplot().figure(figsize=figsize)
    axes = [fig.add_subplot(nrows, ncols, k + 1, projection=p) for k, p in enumerate(projections)]
    return fig, np.array(axes, dtype=object).reshape(nrows, ncols)


def finish(fig: Figure, path: str | PathLike | None = None, *, dpi: int = 200) -> Figure:
    """``fig``, saved to ``path`` first when given (see :func:`save`: atomically, and the
    figure is closed in pyplot).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or path-like, optional
    dpi : int

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.

    Examples
    --------
    >>> fig, _ = new_axes()
    >>> finish(fig) is fig
    True
    >>> pyplot().close(fig)
    """
    if path is not None:
        save(fig, path, dpi=dpi)
    return fig

"""Shared figure style: colours and saving, used by every plotting module.

Colours follow the paper where it states them: stable in green, unstable in red, Hopf
bifurcations in blue; folds are black.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

__all__ = ["COLORS", "pyplot", "save", "draft", "REGIME_COLORS"]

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


def pyplot():
    """``matplotlib.pyplot`` with the Agg backend (headless)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


@contextlib.contextmanager
def draft(dpi: int = 50):
    """Figures saved inside this context are drafts: rendered at ``dpi`` and without the
    tight bounding box (one draw instead of two). ``symswim reproduce --quick`` uses it: the
    figures are there to be checked for existence, not looked at; half its time was rendering.
    """
    global _DRAFT_DPI
    old, _DRAFT_DPI = _DRAFT_DPI, int(dpi)
    try:
        yield
    finally:
        _DRAFT_DPI = old


def save(fig, path, *, dpi=200):
    """Save ``fig`` to ``path`` (format from the suffix) atomically and close it."""
    from ..files import atomic_path

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tight = {"bbox_inches": "tight"} if _DRAFT_DPI is None else {}
    dpi = dpi if _DRAFT_DPI is None else min(dpi, _DRAFT_DPI)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format=path.suffix.lstrip(".") or None, **tight)
    finally:
        pyplot().close(fig)
    return path

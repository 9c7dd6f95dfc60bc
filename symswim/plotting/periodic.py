"""Figures of periodic orbits: the paper's foils (sheets of orbits born on Hopf curves)
coloured by stability, drawn over the regime diagram and in ``(Ma, cos psi, period)``."""

from __future__ import annotations

import numpy as np

from .style import COLORS, pyplot, save

__all__ = ["plot_foil", "plot_orbit"]


def _branches(obj):
    """Branches from a Foil, a Branch, or a sequence of them."""
    from ..periodic import Branch, Foil

    if isinstance(obj, Branch):
        return [obj]
    if isinstance(obj, Foil):
        return list(obj.branches)
    out = []
    for o in obj:
        out.extend(_branches(o))
    return out


def _segments(ax, x, y, stable, z=None, lw=1.4):
    """Polyline split into runs of equal stability."""
    n = len(x)
    if n == 0:
        return
    start = 0
    for k in range(1, n + 1):
        if k == n or stable[k] != stable[start]:
            sl = slice(start, min(k + 1, n))
            col = COLORS["stable"] if stable[start] else COLORS["unstable"]
            if z is None:
                ax.plot(x[sl], y[sl], "-", color=col, lw=lw)
            else:
                ax.plot(x[sl], y[sl], z[sl], "-", color=col, lw=lw)
            start = k


def plot_foil(foils, path=None, *, diagram=None, bounds=None, z: str = "period",
              title=None, axes=None):
    """The foils of periodic orbits.

    Parameters
    ----------
    foils : Foil, Branch, or a sequence of them
        Branches of periodic orbits (:func:`symswim.periodic.foil` or
        :func:`~symswim.periodic.continue_branch`).
    path : str or Path, optional
        Write the figure there (atomic); the figure is returned either way.
    diagram : RegimeDiagram, optional
        Drawn under the left panel (regimes with labels); ``bounds`` adds fold and Hopf curves.
    z : {"period", "amplitude"}
        Third coordinate of the right (3-D) panel.
    axes : (Axes, Axes3D), optional
        Draw into existing axes (left 2-D, right 3-D).
    """
    if z not in ("period", "amplitude"):
        raise ValueError("z must be 'period' or 'amplitude'")
    plt = pyplot()
    from matplotlib.lines import Line2D

    branches = _branches(foils)
    if axes is None:
        fig = plt.figure(figsize=(12.5, 5.0))
        ax = fig.add_subplot(1, 2, 1)
        ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    else:
        ax, ax3 = axes
        fig = ax.figure
    if diagram is not None:
        from .regimes import plot_regime_diagram

        plot_regime_diagram(diagram, bounds=bounds, ax=ax)
    elif bounds is not None:
        for cv in bounds.hopfs:
            ax.plot(cv.Ma, cv.cos_psi, "-", color=COLORS["hopf"], lw=1.2)
        for cv in bounds.folds:
            ax.plot(cv.Ma, cv.cos_psi, "-", color=COLORS["fold"], lw=1.0)
    for br in branches:
        if not br.orbits:
            continue
        Ma = np.array([o.Ma for o in br.orbits])
        cp = np.array([o.cos_psi for o in br.orbits])
        st = np.array([o.stable for o in br.orbits])
        zz = np.array([getattr(o, z) for o in br.orbits])
        _segments(ax, Ma, cp, st, lw=1.6)
        _segments(ax3, Ma, cp, st, z=zz, lw=1.2)
        start = br.start
        if hasattr(start, "omega"):
            ax.plot(start.Ma, start.cos_psi, "o", color=COLORS["hopf"], ms=3.5)
            ax3.plot([start.Ma], [start.cos_psi],
                     [start.period if z == "period" else 0.0], "o", color=COLORS["hopf"],
                     ms=3)
    ax.set_xlabel(r"Mason number $\mathrm{Ma}$")
    ax.set_ylabel(r"$\cos\psi$")
    handles = [Line2D([], [], color=COLORS["stable"], label="stable orbits"),
               Line2D([], [], color=COLORS["unstable"], label="unstable orbits"),
               Line2D([], [], color=COLORS["hopf"], marker="o", ls="", label="Hopf start")]
    if diagram is None:
        ax.legend(handles=handles, fontsize=8, loc="best")
    else:
        ax.figure.legend(handles=handles, fontsize=8, loc="lower left")
    ax3.set_xlabel(r"$\mathrm{Ma}$")
    ax3.set_ylabel(r"$\cos\psi$")
    ax3.set_zlabel("period $T$ ($t_c$)" if z == "period" else r"amplitude $|q - \bar q|$")
    if title:
        fig.suptitle(title)
    if path is not None:
        save(fig, path)
    return fig


def plot_orbit(orbit, path=None, *, ax=None):
    """Quaternion components of one orbit against ``t / T``."""
    plt = pyplot()
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
    else:
        fig = ax.figure
    for i, name in enumerate(("q1", "q2", "q3", "q4")):
        ax.plot(orbit.tau, orbit.q[:, i], label=name)
    ax.set_xlabel(r"$t / T$")
    ax.set_ylabel("quaternion components")
    ax.set_title(f"Ma = {orbit.Ma:.4g}, cos psi = {orbit.cos_psi:.4g}, T = {orbit.period:.4g}, "
                 f"{'stable' if orbit.stable else 'unstable'}", fontsize=9)
    ax.legend(fontsize=8, ncol=4)
    if path is not None:
        save(fig, path)
    return fig

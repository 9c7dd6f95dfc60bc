"""Figures of a group of swimmers in one field: the joint map and a steering run (from
results of :mod:`symswim.group`; no computation here)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from ..errors import InputError
from .style import COLORS, pyplot, save

if TYPE_CHECKING:
    from os import PathLike

    from matplotlib.figure import Figure

    from ..group import GroupMap, GroupSimulation, NoisyRobustness, SteerResult

__all__ = ["plot_joint_map", "plot_steering", "plot_noise_robustness"]


def _panels(ax, n: int, figsize, **kwargs):
    """``(figure, axes)``: ``n`` new panels in one row, or the ``n`` axes given as ``ax``
    (their figure)."""
    if ax is None:
        fig, axes = pyplot().subplots(1, n, figsize=figsize, constrained_layout=True, **kwargs)
        return fig, list(np.atleast_1d(axes))
    axes = list(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) != n:
        raise InputError(f"this figure draws {n} panels; ax must hold {n} axes, got "
                         f"{len(axes)}")
    return axes[0].figure, axes


def plot_joint_map(gmap: GroupMap, path: str | PathLike | None = None, *, ax=None,
                   dpi: int = 150) -> Figure:
    """One panel per swimmer: its axial speed over ``(Ma, cos psi)`` (the faster stable
    branch; the drift where it tumbles, hatched), and a last panel overlaying the selective
    regions: where swimmer ``i`` swims forward while every other one swims backward or
    stays nearly still (``gmap.selective``).

    Parameters
    ----------
    gmap : symswim.group.GroupMap
        The joint map (:func:`symswim.group.joint_map`).
    path : str or path-like, optional
        Save the figure there (:func:`symswim.plotting.style.save`, which closes it).
    ax : sequence of matplotlib Axes, optional
        The ``n_swimmers + 1`` panels to draw in (default: a new figure).
    dpi : int
        Resolution of the saved file.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from symswim.group import joint_map, load_group
    >>> from symswim.plotting.style import pyplot
    >>> gm = joint_map(load_group("A_pair"), [0.005, 0.02, 0.04], [-0.5, 0.0, 0.5], drift=False)
    >>> fig = plot_joint_map(gm)
    >>> len(fig.axes), fig.axes[0].get_title()
    (4, 'A1: axial speed')
    >>> pyplot().close(fig)
    """
    plt = pyplot()
    n = len(gmap.labels)
    fig, axes = _panels(ax, n + 1, (3.6 * (n + 1), 3.4), sharey=True)
    Ma, cp = gmap.Ma, gmap.cos_psi
    lo, hi = gmap.speeds()
    vmax = float(np.nanmax(np.abs(np.concatenate([lo.ravel(), hi.ravel(), [1e-30]]))))
    norm = TwoSlopeNorm(vcenter=0.0, vmin=-vmax, vmax=vmax)
    pcm = None
    for i, ax in enumerate(axes[:n]):
        v = np.where(np.abs(hi[i]) >= np.abs(lo[i]), hi[i], lo[i])
        pcm = ax.pcolormesh(Ma, cp, v, cmap="RdBu_r", norm=norm, shading="nearest")
        tumble = (gmap.stable_count[i] == 0).astype(float)
        if np.any(tumble) and np.any(tumble == 0):
            ax.contourf(Ma, cp, tumble, levels=[0.5, 1.5], colors="none", hatches=["//"])
            ax.contour(Ma, cp, tumble, levels=[0.5], colors="k", linewidths=0.8)
        bist = (gmap.stable_count[i] >= 2).astype(float)
        if np.any(bist) and np.any(bist == 0):
            ax.contour(Ma, cp, bist, levels=[0.5], colors=COLORS["highlight"], linewidths=0.8)
        ax.set_title(f"{gmap.labels[i]}: axial speed")
        ax.set_xlabel("Ma")
    axes[0].set_ylabel(r"$\cos\psi$")
    cb = fig.colorbar(pcm, ax=axes[:n], location="bottom", shrink=0.5, aspect=40,
                      label="axial speed (group units l/t_c; hatched: no stable equilibrium, "
                            "drift)")
    cb.locator = MaxNLocator(5)
    cb.update_ticks()
    ax = axes[n]
    cmap = plt.get_cmap("tab10")
    handles = []
    for i in range(n):
        others = [j for j in range(n) if j != i]
        mask = np.all([gmap.selective[i, j] for j in others], axis=0).astype(float)
        if mask.any():
            ax.contourf(Ma, cp, mask, levels=[0.5, 1.5], colors=[cmap(i)], alpha=0.55)
            handles.append(Patch(color=cmap(i), alpha=0.55,
                                 label=f"{gmap.labels[i]} forward, others back/still"))
    for i in range(n):
        ax.contour(Ma, cp, (gmap.stable_count[i] == 0).astype(float), levels=[0.5],
                   colors=[cmap(i)], linewidths=1.0, linestyles="--")
    ax.set_title(f"selective regions (still: |v| < {gmap.still:.2g})")
    ax.set_xlabel("Ma")
    ax.set_xlim(Ma[0], Ma[-1])
    ax.set_ylim(cp[0], cp[-1])
    if handles:
        ax.legend(handles=handles, fontsize=7, loc="upper left")
    else:
        ax.text(0.5, 0.5, "none", transform=ax.transAxes, ha="center")
    if path is not None:
        save(fig, path, dpi=dpi)
    return fig


def plot_steering(result: SteerResult, path: str | PathLike | None = None, *,
                  simulation: GroupSimulation | None = None, ax=None,
                  dpi: int = 150) -> Figure:
    """Controls ``Ma(t)``, ``cos psi(t)`` of a steering result and the axial positions of
    every swimmer (from ``simulation``, a :class:`symswim.group.GroupSimulation` of the
    control on a fine grid, if given; else the boundary values are drawn), with targets and
    tolerance bands.

    Parameters
    ----------
    result : symswim.group.SteerResult
        A steering result (or any object with its ``t``, ``Ma``, ``cos_psi``, ``labels``,
        ``targets``, ``tol``, ``x_final``, ``T``, ``baseline_T`` and ``verified``).
    path : str or path-like, optional
        Save the figure there (and close it).
    simulation : symswim.group.GroupSimulation, optional
        The positions over time.
    ax : sequence of three matplotlib Axes, optional
        The panels to draw in (``Ma``, ``cos psi``, positions; default: a new figure).
    dpi : int

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    A steering solve takes seconds to minutes, so the example draws a hand-made result of one
    driving held for 400 ``t_c`` and its simulation:

    >>> import numpy as np
    >>> from symswim.group import SteerResult, load_group, simulate_group, start_states
    >>> from symswim.plotting.style import pyplot
    >>> g = load_group("A_pair")
    >>> q0 = start_states(g, Ma=0.009, cos_psi=0.0)
    >>> sim = simulate_group(g, [0.0, 400.0], [0.02], [0.0], q0, t_eval=np.linspace(0, 400, 9))
    >>> res = SteerResult(success=True, message="hand-made", T=400.0, t=np.array([0.0, 400.0]),
    ...                   Ma=np.array([0.02]), cos_psi=np.array([0.0]), verified=True,
    ...                   x_final=sim.z_final, x_ocp=sim.z_final, targets=np.zeros(2),
    ...                   z0=np.zeros(2), q0=q0, tol=0.5, baselines={}, baseline_T=400.0,
    ...                   solve_time=0.0, iterations=0, start=(0.009, 0.0), labels=g.labels)
    >>> fig = plot_steering(res, simulation=sim)
    >>> len(fig.axes), len(fig.axes[2].get_lines())
    (3, 4)
    >>> pyplot().close(fig)
    """
    if hasattr(result, "members"):  # the old order (group, result, path), dropped in session 7
        raise TypeError("plot_steering(result, path=None, *, simulation=None, ax=None): the "
                        "group argument of the old order is no longer taken")
    plt = pyplot()
    if ax is None:
        fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(6.4, 6.4), sharex=True,
                                         constrained_layout=True)
    else:
        fig, (a1, a2, a3) = _panels(ax, 3, None)
    t = np.asarray(result.t)
    a1.stairs(result.Ma, t, color="k", baseline=None)
    a1.set_ylabel("Ma")
    a2.stairs(result.cos_psi, t, color="k", baseline=None)
    a2.set_ylabel(r"$\cos\psi$")
    cmap = plt.get_cmap("tab10")
    for i, lab in enumerate(result.labels):
        if simulation is not None:
            a3.plot(simulation.t, simulation.z[i], color=cmap(i), label=lab)
        X = result.targets[i]
        a3.axhspan(X - result.tol, X + result.tol, color=cmap(i), alpha=0.2)
        a3.plot([t[-1]], [result.x_final[i]], "o", color=cmap(i))
    a3.set_ylabel("axial position (l)")
    a3.set_xlabel("t (t_c)")
    a3.legend(fontsize=8)
    a1.set_title(f"steering: T = {result.T:.4g} (baseline {result.baseline_T:.4g}), "
                 f"verified {result.verified}", fontsize=9)
    if path is not None:
        save(fig, path, dpi=dpi)
    return fig


def plot_noise_robustness(results: Iterable[NoisyRobustness],
                          path: str | PathLike | None = None, *, ax=None,
                          labels: list[str] | None = None, dpi: int = 150) -> Figure:
    """Success rate of steering controls under thermal noise against the Langevin number
    (one line per :class:`symswim.group.NoisyRobustness` in ``results``; ``xi = inf``, the
    deterministic limit, drawn at the right edge), and each swimmer's mean end error.

    Parameters
    ----------
    results : iterable of symswim.group.NoisyRobustness
    labels : list of str, optional
        One per result (default ``control 1``, ``control 2``, ...).
    path : str or path-like, optional
        Save the figure there (and close it).
    ax : sequence of two matplotlib Axes, optional
        The panels to draw in (success rate, mean error; default: a new figure).
    dpi : int

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    A hand-made result (:func:`symswim.group.noisy_robustness` takes seconds on a real
    control):

    >>> import numpy as np
    >>> from symswim.group import NoisyRobustness
    >>> from symswim.plotting.style import pyplot
    >>> r = NoisyRobustness(success=True, message="hand-made",
    ...                     langevin=np.array([30.0, 100.0, np.inf]), trials=4,
    ...                     z_final=np.zeros((3, 4, 2)), success_rate=np.array([0.25, 0.75, 1.0]),
    ...                     mean_error=np.array([[0.6, 0.5], [0.3, 0.2], [0.05, 0.04]]), tol=0.5,
    ...                     seed=0, dt_factor=1.0)
    >>> fig = plot_noise_robustness([r], labels=["phase"])
    >>> len(fig.axes), fig.axes[0].get_lines()[0].get_xdata().tolist()
    (2, [30.0, 100.0, 1000.0])
    >>> pyplot().close(fig)
    """
    plt = pyplot()
    results = list(results)
    labels = labels or [f"control {k + 1}" for k in range(len(results))]
    fig, (a1, a2) = _panels(ax, 2, (8.4, 3.2))
    cmap = plt.get_cmap("tab10")
    finite = [x for r in results for x in r.langevin if np.isfinite(x)]
    right = 10 * max(finite) if finite else 1.0
    for k, (r, lab) in enumerate(zip(results, labels)):
        xi = np.where(np.isfinite(r.langevin), r.langevin, right)
        a1.semilogx(xi, r.success_rate, "o-", color=cmap(k), label=lab)
        for i in range(r.mean_error.shape[1]):
            a2.loglog(xi, np.maximum(r.mean_error[:, i], 1e-6), ["o-", "s--", "^:"][i % 3],
                      color=cmap(k), label=f"{lab}, swimmer {i + 1}")
        a2.axhline(r.tol, color="0.5", lw=0.8)
    a1.set_xlabel(r"Langevin number $\xi = |m|B/(k_BT)$ (right edge: no noise)")
    a1.set_ylabel(f"success rate (tol {results[0].tol:g} l)" if results else "success rate")
    a1.set_ylim(-0.05, 1.05)
    a1.legend(fontsize=7)
    a2.set_xlabel(r"$\xi$")
    a2.set_ylabel("mean |z(T) - X| (l)")
    a2.legend(fontsize=6)
    if path is not None:
        save(fig, path, dpi=dpi)
    return fig

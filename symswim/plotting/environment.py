"""Figures of the lab-frame model: a run in a flow or above a wall (``simulate --flow/--wall
--plot``), drawn from the run's own outputs (:class:`symswim.navigation.MovingAxisRun`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..linalg import quat_to_rot
from .style import COLORS, finish, new_panels

if TYPE_CHECKING:
    from collections.abc import Sequence
    from os import PathLike

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_environment_run"]


def plot_environment_run(data, path: str | PathLike | None = None, *,
                         ax: Sequence[Axes] | None = None) -> Figure:
    """A lab-frame run: the path in 3-D, the speed, the body's orientation and the position
    against time.

    Parameters
    ----------
    data : MovingAxisRun or a run of ``simulate --flow`` (an object with ``run``)
        The run (:func:`symswim.navigation.simulate_moving_axis`); with ``run``, its ``Ma``,
        ``cos_psi``, ``flow`` and ``wall`` title the figure.
    path : str or path-like, optional
        Output file, written atomically (the figure is then closed).
    ax : sequence of four matplotlib.axes.Axes, optional
        The panels drawn into instead of a new figure: a 3-D one (``projection="3d"``), then
        three 2-D ones.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (four panels): the path (start and end marked), the speed ``|dx/dt|``
        between outputs and its part along the field's axis, the lab components of the body
        axes ``e_3`` (``R e_3``), and the lab position.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> from symswim.navigation import AxisPath, MovingAxisField, simulate_moving_axis
    >>> from symswim.plotting.style import pyplot
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.015, cos_psi=0.01)
    >>> r = simulate_moving_axis(load_swimmer("A"), f, t_end=400.0, n_out=81)
    >>> fig = plot_environment_run(r)
    >>> len(fig.axes), fig.axes[1].get_title()
    (4, 'speed')
    >>> pyplot().close(fig)
    """
    run = getattr(data, "run", data)
    t, x, q = (np.asarray(getattr(run, k), float) for k in ("t", "x", "q"))
    if t.ndim != 1 or t.size < 2 or x.shape != (t.size, 3) or q.shape != (t.size, 4):
        raise InputError("plot_environment_run needs a run with at least two outputs "
                         "(t, x (T, 3), q (T, 4))")
    fig, ((ax_x, ax_v), (ax_o, ax_p)) = new_panels(ax, 2, 2, figsize=(11, 8.5),
                                                   projections=["3d", None, None, None])
    if ax is None:
        fig.subplots_adjust(hspace=0.3, wspace=0.25)
    _path(ax_x, x)
    _speed(ax_v, run, t, x)
    e3 = quat_to_rot(q)[:, :, 2]
    for i, name in enumerate("xyz"):
        ax_o.plot(t, e3[:, i], label=f"$(R e_3)_{name}$")
        ax_p.plot(t, x[:, i], label=f"$x_{i + 1}$")
    ax_o.set_ylim(-1.05, 1.05)
    ax_o.set_title("orientation: the body's $e_3$ in the lab", fontsize=10)
    ax_p.set_title("position", fontsize=10)
    ax_p.set_ylabel("$l$")
    for a in (ax_o, ax_p):
        a.set_xlabel("time $t$ ($t_c$)")
        a.legend(fontsize=8)
    fig.suptitle(_title(data, run), fontsize=11)
    return finish(fig, path)


def _path(ax, x):
    ax.plot(x[:, 0], x[:, 1], x[:, 2], color=COLORS["hopf"], linewidth=1.0)
    ax.scatter(*x[0], color="k", s=15, label="start")
    ax.scatter(*x[-1], color=COLORS["highlight"], s=15, label="end")
    for set_label, k in ((ax.set_xlabel, 1), (ax.set_ylabel, 2), (ax.set_zlabel, 3)):
        set_label(f"$x_{k}$ ($l$)")
    ax.legend(fontsize=8)
    ax.set_title("lab-frame path", fontsize=10)


def _speed(ax, run, t, x):
    """``|dx/dt|`` and its part along the field's axis, between consecutive outputs."""
    dt = np.diff(t)
    v = np.diff(x, axis=0) / dt[:, None]
    tm = 0.5 * (t[1:] + t[:-1])
    ax.plot(tm, np.linalg.norm(v, axis=1), color="k", label="$|dx/dt|$")
    axis = getattr(getattr(run, "field", None), "axis", None)
    if axis is not None:
        n = np.array([axis.axis(s) for s in tm])
        ax.plot(tm, np.einsum("ij,ij->i", v, n), color=COLORS["stable"],
                label="along the field's axis")
    ax.set_xlabel("time $t$ ($t_c$)")
    ax.set_ylabel("$l / t_c$ (between outputs)")
    ax.legend(fontsize=8)
    ax.set_title("speed", fontsize=10)


def _title(data, run) -> str:
    parts = []
    if getattr(data, "Ma", None) is not None:
        parts.append(f"Ma = {data.Ma:g}, cos psi = {data.cos_psi:g}")
    spec = getattr(getattr(data, "flow", None), "spec", None)
    if spec:
        parts.append(f"flow {spec}")
    wall = getattr(data, "wall", None)
    if wall is not None:
        parts.append(f"floor at z = {getattr(wall, 'z', '?')}")
    parts.append(f"t_end = {float(run.t[-1]):g}")
    return "lab-frame run: " + ", ".join(parts)

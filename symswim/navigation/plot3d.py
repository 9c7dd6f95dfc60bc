"""The 3-D figure of a navigation plan: the obstacles, the planned (reduced-model) and the
simulated (full-model) paths, and the pure-pursuit baseline. It only draws."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..plotting.style import COLORS, pyplot, save

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["plot_navigation", "plot_closed_loop", "plot_following"]


def _sphere_mesh(centre, radius, n=24):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n), np.linspace(0, np.pi, n // 2))
    return (centre[0] + radius * np.cos(u) * np.sin(v), centre[1] + radius * np.sin(u) * np.sin(v),
            centre[2] + radius * np.cos(v))


def _axes3d(ax):
    """``(fig, ax)``: the given 3-D axes and their figure, or new ones."""
    if ax is not None:
        return ax.figure, ax
    fig = pyplot().figure(figsize=(7.0, 5.5))
    return fig, fig.add_subplot(projection="3d")


def _cube(ax, pts, unit):
    """Axis labels in ``unit`` and equal limits: a cube around the points ``(n, 3)``."""
    for name in "xyz":
        getattr(ax, f"set_{name}label")(f"{name} [{unit}]")
    ax.set_box_aspect((1, 1, 1))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2, 0.55 * max(float(np.max(hi - lo)), 1e-12)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)


def _draw_obstacles(ax, obstacles, scale, extent):
    for s in obstacles.spheres:
        X, Y, Z = _sphere_mesh(np.asarray(s.centre) * scale, s.radius * scale)
        ax.plot_surface(X, Y, Z, color=COLORS["neutral"], alpha=0.25, linewidth=0)
    for c in obstacles.cylinders:
        d, p = np.asarray(c.direction), np.asarray(c.point)
        half = 0.5 * c.length if c.length is not None else extent
        u = np.cross(d, [1.0, 0, 0] if abs(d[0]) < 0.9 else [0, 1.0, 0])
        u /= np.linalg.norm(u)
        w = np.cross(d, u)
        a, s = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(-half, half, 2))
        pts = p[:, None, None] + s * d[:, None, None] + c.radius * (
            np.cos(a) * u[:, None, None] + np.sin(a) * w[:, None, None])
        ax.plot_surface(*(pts * scale), color=COLORS["neutral"], alpha=0.25, linewidth=0)


def plot_navigation(plan, path=None, *, ax=None, pursuit=None, unit: str = "l",
                    scale: float = 1.0) -> Figure:
    """The obstacles, the planned path (the reduced model at the interval boundaries), the
    full-model simulation of the plan's field and, if given, the pure-pursuit run.

    Parameters
    ----------
    plan : symswim.navigation.planner.NavigationPlan
    path : str or path-like, optional
        Saved there (format from the suffix) when given.
    ax : matplotlib 3-D Axes, optional
        Drawn into; default a new figure.
    pursuit : symswim.navigation.pursuit.PursuitRun, optional
    unit : str
        Axis label unit; ``scale`` converts body lengths to it.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from symswim.navigation.planner import NavigationPlan
    >>> from symswim.navigation.obstacles import Obstacles, Sphere
    >>> z = np.zeros((0, 3))
    >>> p = NavigationPlan(False, "", False, 1.0, np.zeros(0), z, z, z, np.zeros((2, 3)),
    ...                    np.zeros(3), np.ones(3), 0.1, np.array([0, 0, 0, 1.0]), None, None,
    ...                    1.0, None, {}, Obstacles(spheres=(Sphere((0.5, 0.5, 0.5), 0.2),)))
    >>> fig = plot_navigation(p)
    >>> len(fig.axes)
    1
    >>> pyplot().close(fig)
    """
    fig, ax = _axes3d(ax)
    pts = [plan.x_plan, np.atleast_2d(plan.start), np.atleast_2d(plan.target)]
    extent = float(np.ptp(np.vstack(pts), axis=0).max()) or 1.0
    if plan.obstacles is not None:
        _draw_obstacles(ax, plan.obstacles, scale, extent)
    if len(plan.x_plan):
        ax.plot(*(plan.x_plan.T * scale), "o-", ms=2, color=COLORS["hopf"], lw=1.0,
                label="plan (reduced model)")
    v = plan.verification
    if v is not None:
        ax.plot(*(v.x.T * scale), color=COLORS["stable"], lw=1.5,
                label="full model under the plan's field")
    if pursuit is not None:
        ax.plot(*(pursuit.x.T * scale), "--", color=COLORS["highlight"], lw=1.2,
                label="pure pursuit (full model)")
    ax.scatter(*(plan.start * scale), color="k", s=20, label="start")
    ax.scatter(*(plan.target * scale), color=COLORS["unstable"], s=30, marker="*",
               label="target")
    _cube(ax, np.vstack(pts) * scale, unit)
    ax.legend(loc="upper left", fontsize=7)
    if path is not None:
        save(fig, path)
    return fig


def plot_closed_loop(data, path=None, *, ax=None, unit: str = "l",
                     scale: float = 1.0) -> Figure:
    """The closed-loop paths of a feedback study around its plan: the obstacles, the planned
    path, each trial's true path (landed or missed) and where the field was switched off.

    Parameters
    ----------
    data : (NavigationPlan, NavigationFeedback)
        The plan and :func:`symswim.navigation.feedback.navigation_feedback`'s result.
    path : str or path-like, optional
        Saved there when given.
    ax : matplotlib 3-D Axes, optional
    unit, scale : str, float
        As in :func:`plot_navigation`.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from symswim.navigation.obstacles import Obstacles
    >>> plan = SimpleNamespace(x_plan=np.array([[0.0, 0, 0], [1, 0, 0]]), start=np.zeros(3),
    ...                        target=np.array([1.0, 0, 0]), obstacles=Obstacles(), tol=0.1)
    >>> trial = SimpleNamespace(success=True, x=np.array([[0.0, 0, 0], [0.95, 0, 0]]))
    >>> fig = plot_closed_loop((plan, SimpleNamespace(trials=(trial,), message="1/1")))
    >>> len(fig.axes)
    1
    >>> pyplot().close(fig)
    """
    plan, study = data
    fig, ax = _axes3d(ax)
    pts = [plan.x_plan, np.atleast_2d(plan.start), np.atleast_2d(plan.target)]
    extent = float(np.ptp(np.vstack(pts), axis=0).max()) or 1.0
    if plan.obstacles is not None:
        _draw_obstacles(ax, plan.obstacles, scale, extent)
    X, Y, Z = _sphere_mesh(np.asarray(plan.target) * scale, plan.tol * scale, n=16)
    ax.plot_wireframe(X, Y, Z, color=COLORS["unstable"], lw=0.3, alpha=0.5)
    ax.plot(*(plan.x_plan.T * scale), "o-", ms=2, color=COLORS["hopf"], lw=1.0,
            label="plan (reduced model)")
    for k, tr in enumerate(study.trials):
        c = COLORS["stable"] if tr.success else COLORS["unstable"]
        lab = None if k else "closed loop, true paths (full model)"
        ax.plot(*(tr.x.T * scale), color=c, lw=0.6, alpha=0.6, label=lab)
        ax.scatter(*(tr.x[-1] * scale), color=c, s=6)
    ax.scatter(*(plan.start * scale), color="k", s=20, label="start")
    _cube(ax, np.vstack(pts) * scale, unit)
    ax.set_title(study.message, fontsize=7, wrap=True)
    ax.legend(loc="upper left", fontsize=7)
    if path is not None:
        save(fig, path)
    return fig


def plot_following(run, path=None, *, ax=None, unit: str = "l", scale: float = 1.0) -> Figure:
    """A path-following run: the curve and the simulated path (full model), with the RMS and
    largest deviation in the title.

    Parameters
    ----------
    run : symswim.navigation.follow.PathFollowing
    path : str or path-like, optional
        Saved there when given.
    ax : matplotlib 3-D Axes, optional
    unit, scale : str, float
        As in :func:`plot_navigation`.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> r = SimpleNamespace(curve=np.array([[0.0, 0, 0], [1, 0, 0]]),
    ...                     x=np.array([[0.0, 0, 0], [0.9, 0.05, 0]]), message="done")
    >>> fig = plot_following(r)
    >>> len(fig.axes)
    1
    >>> pyplot().close(fig)
    """
    fig, ax = _axes3d(ax)
    ax.plot(*(run.curve.T * scale), "--", color=COLORS["hopf"], lw=1.2, label="curve")
    ax.plot(*(run.x.T * scale), color=COLORS["stable"], lw=0.8,
            label="followed (full model)")
    ax.scatter(*(run.curve[0] * scale), color="k", s=20, label="start")
    _cube(ax, np.vstack([run.curve, run.x]) * scale, unit)
    ax.set_title(run.message, fontsize=7, wrap=True)
    ax.legend(loc="upper left", fontsize=7)
    if path is not None:
        save(fig, path)
    return fig

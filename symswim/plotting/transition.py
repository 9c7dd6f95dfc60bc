"""Figures of transitions between stable branches (paper section 4.5): ``Ma(t)``,
``cos psi(t)``, ``v_ax(t)`` and the path over the regime diagram, for the optimal control and
the baselines side by side."""

from __future__ import annotations

import numpy as np

from .style import COLORS, pyplot, save

__all__ = ["plot_transition", "PATH_COLORS"]

#: Line colours of the designs (OCP first, then the baselines of ``symswim.transition``).
PATH_COLORS = {"OCP": COLORS["highlight"], "fold": "#2c7bb6", "low-Ma": "#7b3294",
               "combined": "#008080", "jump": "#7f7f7f"}


def _steps(t, v):
    """Step-plot arrays of a piecewise-constant control (values on [t_k, t_k+1))."""
    return np.repeat(t, 2)[1:-1], np.repeat(v, 2)


def plot_transition(swimmer, designs, path=None, *, ends=None, diagram=None, bounds=None,
                    hold=None, title=None):
    """Controls, axial velocity and parameter paths of several transitions.

    Parameters
    ----------
    swimmer : Swimmer
    designs : dict
        ``{label: control}`` with ``control`` a :class:`~symswim.dynamics.PiecewiseConstant`
        on ``[0, T]`` (or a :class:`~symswim.transition.TransitionResult` /
        ``BaselineResult``, whose ``control`` is used); ``"OCP"`` is drawn thickest.
    path : str or Path, optional
        Where to write the figure (format from the suffix); otherwise the figure is returned.
    ends : Endpoints
        Source and target (required: the hold is at their ``(Ma, cos psi)``).
    diagram : RegimeDiagram, optional
        Drawn under the paths (with ``bounds``' fold and Hopf curves if given).
    hold : float, optional
        Time shown after the longest control (default 6 time constants of the slowest
        stable eigenvalue, so that the baselines, timed at the edge of landing, settle).
    """
    from ..plotting.regimes import plot_regime_diagram
    from ..transition import v_ax_history

    plt = pyplot()
    ctrls = {k: getattr(c, "control", c) for k, c in designs.items()}
    ctrls = {k: c for k, c in ctrls.items() if c is not None}
    Tmax = max(float(c.t[-1]) for c in ctrls.values())
    if hold is None:
        from ..transition import _hold_time

        hold = _hold_time(ends) / 2
    hold = float(hold)
    fig = plt.figure(figsize=(12.5, 7.0), constrained_layout=True)
    gs = fig.add_gridspec(3, 2, width_ratios=[1.25, 1.0])
    axM = fig.add_subplot(gs[0, 0])
    axC = fig.add_subplot(gs[1, 0], sharex=axM)
    axV = fig.add_subplot(gs[2, 0], sharex=axM)
    axR = fig.add_subplot(gs[:, 1])
    if diagram is not None:
        plot_regime_diagram(diagram, bounds=bounds, ax=axR, marks=[(ends.Ma, ends.cos_psi)])
    for label, c in ctrls.items():
        col = PATH_COLORS.get(label, COLORS["neutral"])
        lw = 2.4 if label == "OCP" else 1.3
        T = float(c.t[-1])
        tt = np.append(c.t, T + hold)
        Mv = np.append(c.Ma, ends.Ma)
        Cv = np.append(c.cos_psi, ends.cos_psi)
        name = f"{label} (T = {T:.4g})"
        axM.plot(*_steps(tt, Mv), color=col, lw=lw, label=name)
        axC.plot(*_steps(tt, Cv), color=col, lw=lw, label=name)
        t, _, v = v_ax_history(swimmer, c, ends, hold=Tmax + hold - T)
        axV.plot(t, v, color=col, lw=lw, label=name)
        for ax in (axM, axC, axV):
            ax.axvline(T, color=col, lw=0.8, ls=":")
        pM = np.concatenate([[ends.Ma], c.Ma, [ends.Ma]])
        pC = np.concatenate([[ends.cos_psi], c.cos_psi, [ends.cos_psi]])
        axR.plot(pM, pC, "-o", color=col, lw=lw, ms=2.5, label=label)
    for v, lab in ((ends.source.v_ax, "source"), (ends.target.v_ax, "target")):
        axV.axhline(v, color=COLORS["stable"], lw=0.8, ls="--")
        axV.annotate(lab, (0, v), xytext=(2, 2), textcoords="offset points", fontsize=8,
                     color=COLORS["stable"])
    axM.set_ylabel(r"$\mathrm{Ma}(t)$")
    axC.set_ylabel(r"$\cos\psi(t)$")
    axV.set_ylabel(r"$v_{ax}(t) = e_z\cdot\dot x$  [$mB/(\eta\ell^2)$]")
    axV.set_xlabel(r"time $t$  [$t_c = \eta\ell^3/(mB)$]  (dotted: end of the control)")
    axM.legend(fontsize=8, loc="best")
    for ax in (axM, axC, axV):
        ax.grid(alpha=0.3)
    axR.set_title("paths over the regime diagram")
    if diagram is None:
        axR.set_xlabel(r"Mason number $\mathrm{Ma}$")
        axR.set_ylabel(r"$\cos\psi$")
        axR.plot(ends.Ma, ends.cos_psi, "kx", ms=9, mew=2)
    else:
        # one legend under the axes: regimes, curves, paths
        first = axR.get_legend()
        hs, ls = [], []
        if first is not None:
            hs = list(first.legend_handles)
            ls = [t.get_text() for t in first.get_texts()]
            first.remove()
        paths = axR.get_lines()[-len(ctrls):]
        axR.legend(handles=hs + paths, labels=ls + [p.get_label() for p in paths],
                   fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=4)
    name = getattr(swimmer, "name", "")
    fig.suptitle(title or f"Transition of swimmer {name} to the {ends.to} branch at "
                 f"Ma = {ends.Ma:g}, cos psi = {ends.cos_psi:g}")
    if path is not None:
        return save(fig, path)
    return fig

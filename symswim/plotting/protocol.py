"""Figures of field protocols: ``B(t)`` in mT with the rotation frequency, and the lab-frame
path of a played protocol in µm. Figures only from the results passed in."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .style import COLORS, pyplot, save

if TYPE_CHECKING:
    from collections.abc import Sequence
    from os import PathLike

    from ..protocol import Playback, Protocol

__all__ = ["plot_protocol", "plot_playback"]


def plot_protocol(protocol: Protocol, path: str | PathLike, *, title: str | None = None,
                  zoom_s: tuple[float, float] | None = None) -> Path:
    """Three panels: the components ``Bx, By, Bz`` and ``|B|`` [mT]; the rotation frequency
    ``dphi/dt / 2 pi`` [Hz] (finite differences of the unwrapped phase); ``cos psi``.
    ``zoom_s = (t0, t1)`` restricts the time axis.

    Parameters
    ----------
    protocol : Protocol
        A field protocol (:mod:`symswim.protocol`: ``constant``, ``from_transition``, read
        from a CSV file, ...).
    path : str or path-like
        Output file (format from the suffix), written atomically; the figure is closed.
    title : str, optional
        Figure title.
    zoom_s : (t0, t1), optional
        Time window shown [s].

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    One second of a 1.5 Hz field of 5 mT for illustrative physical data:

    >>> import pathlib, tempfile
    >>> from symswim.plotting.style import draft
    >>> from symswim.protocol import constant
    >>> from symswim.swimmer import Physical
    >>> p = constant(Physical(length=2e-5, moment=1e-12), field=5e-3, frequency=1.5,
    ...              cos_psi=0.01, duration=1.0, sample_rate=200)
    >>> with tempfile.TemporaryDirectory() as tmp, draft():
    ...     plot_protocol(p, pathlib.Path(tmp) / "field.png", zoom_s=(0.0, 0.5)).exists()
    True
    """
    plt = pyplot()
    t = protocol.t
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 6.5), sharex=True)
    ax = axes[0]
    for k, (name, c) in enumerate(zip(("Bx", "By", "Bz"), ("#2c7bb6", "#d7191c", "#1a9641"))):
        ax.plot(t, protocol.B[:, k] * 1e3, color=c, lw=0.8, label=name)
    ax.plot(t, protocol.magnitude * 1e3, color="k", lw=1.2, ls="--", label="|B|")
    ax.set_ylabel("field [mT]")
    ax.legend(loc="upper right", ncol=4, fontsize=8)
    phi = protocol.phase
    mid = 0.5 * (t[1:] + t[:-1])
    f = np.diff(phi) / np.diff(t) / (2 * np.pi)
    axes[1].step(mid, f, where="mid", color=COLORS["hopf"], lw=1.0)
    axes[1].set_ylabel("rotation frequency [Hz]")
    axes[2].plot(t, protocol.cos_psi, color=COLORS["highlight"], lw=1.0)
    axes[2].set_ylabel("cos psi")
    axes[2].set_xlabel("t [s]")
    if zoom_s is not None:
        axes[2].set_xlim(*zoom_s)
    for a in axes:
        a.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    return save(fig, path)


def plot_playback(playback: Playback, path: str | PathLike, *, title: str | None = None,
                  marks: Sequence[float] | None = None) -> Path:
    """The lab-frame path of a played protocol in µm: the (x, y) projection and z(t).
    ``marks``: times [s] drawn as vertical lines on z(t) (e.g. the end of a transition).

    Parameters
    ----------
    playback : Playback
        From :func:`symswim.protocol.play`.
    path : str or path-like
        Output file, written atomically; the figure is closed.
    title : str, optional
        Figure title.
    marks : sequence of float, optional
        Times [s] marked on the ``z(t)`` panel.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from symswim import load_swimmer
    >>> from symswim.plotting.style import draft
    >>> from symswim.protocol import constant, play
    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> p = constant(ph, field=5e-3, frequency=1.5, cos_psi=0.01, duration=0.5, sample_rate=200)
    >>> r = play(p, load_swimmer("A").with_physical(ph))
    >>> with tempfile.TemporaryDirectory() as tmp, draft():
    ...     plot_playback(r, pathlib.Path(tmp) / "path.png", marks=[0.25]).exists()
    True
    """
    plt = pyplot()
    x = playback.x_m * 1e6
    t = playback.t_s
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    ax = axes[0]
    ax.plot(x[:, 0], x[:, 1], color=COLORS["hopf"], lw=0.6)
    ax.plot(x[0, 0], x[0, 1], "o", color=COLORS["stable"], label="start")
    ax.plot(x[-1, 0], x[-1, 1], "s", color=COLORS["unstable"], label="end")
    ax.set_xlabel("x [µm]")
    ax.set_ylabel("y [µm]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=8)
    ax.set_title("path across the rotation axis")
    ax = axes[1]
    ax.plot(t, x[:, 2], color="k", lw=1.0)
    for m in marks or ():
        ax.axvline(m, color=COLORS["highlight"], ls="--", lw=1.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("z [µm] (along the rotation axis)")
    ax.set_title(f"mean speed at the end {playback.speed_m_per_s * 1e6:.3g} µm/s")
    for a in axes:
        a.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    return save(fig, path)

"""The atlas of a design sweep: figures and tables from its Parquet rows (no computation).

* ``atlas_speed_pitch_radius.png``: the best stable ``|v_ax|`` over pitch x helix radius (the
  best over the other helix parameters at each point);
* ``atlas_pareto.png``: ``|v_ax|`` against the bistable share of the regime diagram and against
  the step-out Mason number, Pareto fronts marked;
* ``atlas_best_designs.png``: the best designs' shapes with their magnetisation arrows;
* ``top_designs.md`` and ``summary.csv`` (one line per design, the scalar columns).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import style

if TYPE_CHECKING:
    from collections.abc import Mapping

    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

    from ..sweep import ConjectureSummary

    #: A sweep's rows: a :class:`pyarrow.Table` or a mapping of column names to lists.
    Table = Any | Mapping[str, list]

__all__ = ["write_atlas", "plot_speed_map", "plot_pareto", "plot_best_designs",
           "top_designs_markdown", "pareto_mask", "SUMMARY_COLUMNS", "plot_conjecture",
           "conjecture_markdown", "write_conjecture", "summary_csv"]

#: Columns of ``summary.csv``.
SUMMARY_COLUMNS = ("design_id", "family", "pitch", "helix_radius", "arc_length",
                   "section_radius", "angle_deg", "beads", "dihedral_deg", "m_mode", "m_index",
                   "margin", "psi", "hydro_panels", "drag_error", "sigma1", "sigma2",
                   "bound_v_ax", "v_ax_best", "Ma_best", "cos_psi_best", "margin_achieved",
                   "speed_ratio", "bistable", "other_v_ax_ratio", "Ma_stepout",
                   "bistable_share", "stable_share",
                   "Ma_stepout_pi2", "linear_dev", "linear_gaps", "linear_dev_bistable",
                   "min_abs_cos_psi",
                   "cos_psi_amplitude", "robust_ratio", "seconds", "error")


def _cols(table):
    d = table.to_pydict() if hasattr(table, "to_pydict") else dict(table)
    return {k: list(v) for k, v in d.items()}


def _f(values):
    return np.array([math.nan if v is None else float(v) for v in values])


def pareto_mask(x: ArrayLike, y: ArrayLike, *,
                maximise: tuple[bool, bool] = (True, True)) -> np.ndarray:
    """Points not dominated by another one (``x``, ``y`` maximised or minimised as given);
    NaN points are never on the front.

    Parameters
    ----------
    x, y : array_like (n,)
        The two objectives.
    maximise : (bool, bool)
        Whether ``x`` and ``y`` are maximised (else minimised).

    Returns
    -------
    ndarray (n,) of bool
        True on the Pareto front.

    Examples
    --------
    >>> pareto_mask([1, 2, 3, float("nan")], [3, 2, 1, 5]).tolist()
    [True, True, True, False]
    >>> pareto_mask([1, 2, 3], [1, 2, 0]).tolist()
    [False, True, True]
    >>> pareto_mask([1, 2, 3], [1, 2, 0], maximise=(False, True)).tolist()
    [True, True, False]
    """
    x = np.asarray(x, float) * (1 if maximise[0] else -1)
    y = np.asarray(y, float) * (1 if maximise[1] else -1)
    ok = np.isfinite(x) & np.isfinite(y)
    mask = np.zeros(x.shape, bool)
    idx = np.nonzero(ok)[0]
    for i in idx:
        dom = (x[idx] >= x[i]) & (y[idx] >= y[i]) & ((x[idx] > x[i]) | (y[idx] > y[i]))
        mask[i] = not np.any(dom)
    return mask


def _ok_rows(c):
    return np.array([not e for e in c["error"]]) & np.isfinite(_f(c["v_ax_best"]))


def plot_speed_map(table: Table, path: str | os.PathLike | None = None) -> Figure:
    """Best stable ``|v_ax|`` of the helical designs over pitch x helix radius.

    At each (pitch, radius) the best over the other helix parameters is shown; the best cell
    is starred and cells without a valid design crossed.

    Parameters
    ----------
    table : pyarrow.Table or mapping of str to list
        Rows of a sweep (:func:`symswim.sweep.read_results`, or columns of
        :func:`symswim.sweep.evaluate_design` rows).
        Uses the columns ``family``, ``pitch``, ``helix_radius``, ``v_ax_best`` and
        ``error``.
    path : str or path-like, optional
        Output file, written atomically (the figure is then closed in pyplot).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (also when saved).

    Examples
    --------
    Columns of two helical rows (the values of a sweep over ``P = 2.4, 3`` at ``R = 0.7``,
    ``L = 3``, ``a = 0.45``; a helical design takes seconds to evaluate):

    >>> from matplotlib.figure import Figure
    >>> from symswim.plotting.style import pyplot
    >>> table = {"family": ["helix", "helix"], "pitch": [2.4, 3.0], "helix_radius": [0.7, 0.7],
    ...          "v_ax_best": [0.0021937, 0.0023976], "error": ["", ""]}
    >>> fig = plot_speed_map(table)
    >>> fig.axes[0].get_legend_handles_labels()[1]
    ['best: P = 3, R = 0.7']
    >>> pyplot().close(fig)
    """
    plt = style.pyplot()
    c = _cols(table)
    hel = np.array([f == "helix" for f in c["family"]]) & _ok_rows(c)
    fig, ax = plt.subplots(figsize=(6.0, 4.6))
    if not np.any(hel):
        ax.text(0.5, 0.5, "no helical designs", ha="center", transform=ax.transAxes)
        if path is not None:
            style.save(fig, path)
        return fig
    P, R, v = _f(c["pitch"])[hel], _f(c["helix_radius"])[hel], np.abs(_f(c["v_ax_best"])[hel])
    Ps, Rs = np.unique(P), np.unique(R)
    grid = np.full((Rs.size, Ps.size), np.nan)
    for p, r, s in zip(P, R, v):
        i, j = np.searchsorted(Rs, r), np.searchsorted(Ps, p)
        grid[i, j] = np.nanmax([grid[i, j], s])
    mesh = ax.pcolormesh(_edges(Ps), _edges(Rs), grid, cmap="viridis", shading="flat")
    fig.colorbar(mesh, ax=ax, label=r"best stable $|v_{ax}|$  [$mB/(\eta l^2)$]")
    k = np.unravel_index(np.nanargmax(grid), grid.shape)
    ax.plot(Ps[k[1]], Rs[k[0]], "*", color=style.COLORS["highlight"], ms=14,
            label=f"best: P = {Ps[k[1]]:.3g}, R = {Rs[k[0]]:.3g}")
    invalid = np.isnan(grid)
    if np.any(invalid):
        ii, jj = np.nonzero(invalid)
        ax.plot(Ps[jj], Rs[ii], "x", color="0.5", ms=5, label="no valid design")
    ax.set_xlabel("pitch $P$")
    ax.set_ylabel("helix radius $R$")
    ax.set_title("helical rods: best over arc length and section radius")
    ax.legend(loc="best", fontsize=8)
    if path is not None:
        style.save(fig, path)
    return fig


def _edges(x):
    x = np.asarray(x, float)
    if x.size == 1:
        return np.array([x[0] * 0.9, x[0] * 1.1])
    mid = (x[1:] + x[:-1]) / 2
    return np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])


_FAMILY_COLORS = {"helix": "#2c7bb6", "cluster": "#d7191c", "mesh": "#1a9641",
                  "random": "#7f7f7f"}


def plot_pareto(table: Table, path: str | os.PathLike | None = None) -> Figure:
    """``|v_ax|`` against the bistable share (minimised) and the step-out ``Ma`` (maximised),
    with the Pareto fronts.

    Parameters
    ----------
    table : pyarrow.Table or mapping of str to list
        Rows of a sweep (:func:`symswim.sweep.read_results`, or columns of
        :func:`symswim.sweep.evaluate_design` rows).
    path : str or path-like, optional
        Output file, written atomically (the figure is then closed in pyplot).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (also when saved).

    Examples
    --------
    Four random mobility matrices (the cheap family; they record no step-out or bistable
    share, so both fronts are empty):

    >>> import pyarrow as pa
    >>> from symswim.sweep import evaluate_design, expand, parse_spec
    >>> designs = expand(parse_spec({"random": {"count": 4, "seed": 0}}))
    >>> table = pa.Table.from_pylist([evaluate_design(d) for d in designs])
    >>> from symswim.plotting.style import pyplot
    >>> fig = plot_pareto(table)
    >>> [ax.get_title() for ax in fig.axes], fig.axes[0].get_legend_handles_labels()[1]
    (['speed vs bistability', 'speed vs step-out'], ['Pareto front (0)'])
    >>> pyplot().close(fig)
    """
    plt = style.pyplot()
    c = _cols(table)
    ok = _ok_rows(c)
    v = np.abs(_f(c["v_ax_best"]))
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.4))
    for ax, key, maxi, label in ((axes[0], "bistable_share", False,
                                  "bistable share of the regime diagram"),
                                 (axes[1], "Ma_stepout", True,
                                  "step-out Ma at the optimum's cos psi")):
        x = _f(c[key])
        for fam, col in _FAMILY_COLORS.items():
            sel = ok & np.array([f == fam for f in c["family"]])
            if np.any(sel):
                ax.scatter(x[sel], v[sel], s=10, color=col, alpha=0.6, label=fam)
        front = pareto_mask(np.where(ok, x, np.nan), np.where(ok, v, np.nan),
                            maximise=(maxi, True))
        o = np.argsort(x[front])
        ax.plot(x[front][o], v[front][o], "-o", color=style.COLORS["highlight"], ms=4,
                label=f"Pareto front ({int(front.sum())})")
        ax.set_xlabel(label)
        ax.set_ylabel(r"best stable $|v_{ax}|$")
        good = ok & np.isfinite(x) & (v > 0)
        if not np.any(good):
            ax.text(0.5, 0.5, "no successful design", ha="center", transform=ax.transAxes)
            continue
        ax.set_yscale("log")
        if maxi and np.all(x[good] > 0):
            ax.set_xscale("log")
        ax.legend(fontsize=8)
    axes[0].set_title("speed vs bistability")
    axes[1].set_title("speed vs step-out")
    if path is not None:
        style.save(fig, path)
    return fig


def _order_best(c):
    ok = _ok_rows(c)
    v = np.where(ok, np.abs(_f(c["v_ax_best"])), -np.inf)
    return [int(i) for i in np.argsort(-v) if ok[i]]


def _design_of(c, i):
    return {k: c[k][i] for k in c}


def plot_best_designs(table: Table, path: str | os.PathLike | None = None, *, n: int = 4,
                      per_family: bool = True) -> Figure:
    """The best designs (by ``|v_ax|``; with ``per_family`` the best of each family first)
    drawn with their magnetisation arrows (:func:`symswim.plotting.shapes.plot_shape`).

    Parameters
    ----------
    table : pyarrow.Table or mapping of str to list
        Rows of a sweep (:func:`symswim.sweep.read_results`, or columns of
        :func:`symswim.sweep.evaluate_design` rows).
    path : str or path-like, optional
        Output file, written atomically (the figure is then closed in pyplot).
    n : int
        Number of designs drawn (random mobility matrices have no shape and are skipped).
    per_family : bool
        Pick the best ``max(1, n // 2)`` of each shape family first.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (also when saved).

    Examples
    --------
    One three-bead cluster: the columns the figure reads, with the values
    :func:`symswim.sweep.evaluate_design` records for a 120 deg cluster (200 panels; the
    evaluation itself takes about a second):

    >>> from symswim.plotting.style import pyplot
    >>> table = {"family": ["cluster"], "error": [""], "beads": [3], "angle_deg": [120.0],
    ...          "dihedral_deg": [180.0], "bead_radius": [1.0],
    ...          "magnetisation": [[-0.017498, -0.842305, 0.538716]],
    ...          "v_ax_best": [-0.00031356], "Ma_best": [0.0078132],
    ...          "cos_psi_best": [-1.3247e-08]}
    >>> fig = plot_best_designs(table)
    >>> len(fig.axes), fig.axes[0].get_title().splitlines()
    (1, ['cluster #1: |v_ax| = 0.000314', 'Ma = 0.00781, cos psi = -1.3e-08'])
    >>> pyplot().close(fig)
    """
    from ..sweep import design_shape
    from .shapes import plot_shape

    plt = style.pyplot()
    c = _cols(table)
    order = _order_best(c)
    pick = []
    if per_family:
        for fam in ("helix", "cluster", "mesh"):
            pick += [i for i in order if c["family"][i] == fam][:max(1, n // 2)]
    pick = (pick + [i for i in order if i not in pick and c["family"][i] != "random"])[:n]
    fig = plt.figure(figsize=(4.0 * max(len(pick), 1), 4.4))
    for k, i in enumerate(pick):
        ax = fig.add_subplot(1, len(pick), k + 1, projection="3d")
        d = _design_of(c, i)
        shape = design_shape(d)
        title = (f"{d['family']} #{k + 1}: |v_ax| = {abs(d['v_ax_best']):.3g}\n"
                 f"Ma = {d['Ma_best']:.3g}, cos psi = {d['cos_psi_best']:.2g}")
        plot_shape(shape, ax=ax, magnetisation=d["magnetisation"], panels=800, title=title)
        ax.title.set_fontsize(9)
    if not pick:
        fig.text(0.5, 0.5, "no successful design", ha="center")
    if path is not None:
        style.save(fig, path)
    return fig


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


def _shape_text(d):
    if d["family"] == "helix":
        return (f"P={_fmt(d['pitch'])}, R={_fmt(d['helix_radius'])}, "
                f"L={_fmt(d['arc_length'])}, a={_fmt(d['section_radius'])}")
    if d["family"] == "cluster":
        return (f"{d['beads']} beads, angle {_fmt(d['angle_deg'])} deg, dihedral "
                f"{_fmt(d['dihedral_deg'])} deg")
    if d["family"] == "mesh":
        return os.path.basename(str(d["mesh"]))
    return f"random #{d.get('random_index')}"


def top_designs_markdown(table: Table, *, top: int = 10) -> str:
    """A markdown table of the ``top`` designs by best stable ``|v_ax|`` (per family), with the
    counts of designs and failures.

    Parameters
    ----------
    table : pyarrow.Table or mapping of str to list
        Rows of a sweep (:func:`symswim.sweep.read_results`, or columns of
        :func:`symswim.sweep.evaluate_design` rows).
    top : int
        Rows per family (random mobility matrices are not listed).

    Returns
    -------
    str
        Markdown: a heading per family, its table, and the most frequent errors.

    Examples
    --------
    The rows :func:`symswim.sweep.evaluate_design` records for three-bead clusters at 120 deg
    and at 40 deg (whose beads overlap: an error row), the columns the table reads:

    >>> rows = [{"design_id": "8753ac437729b71a", "family": "cluster", "beads": 3,
    ...          "angle_deg": 120.0, "dihedral_deg": 180.0,
    ...          "magnetisation": [-0.017498, -0.842305, 0.538716],
    ...          "bound_v_ax": 0.00031356, "v_ax_best": -0.00031356, "Ma_best": 0.0078132,
    ...          "cos_psi_best": -1.3247e-08, "margin_achieved": 2.6225e-06,
    ...          "Ma_stepout": None, "bistable": True, "bistable_share": None,
    ...          "drag_error": 0.0060789, "error": ""},
    ...         {"design_id": "53e37de45643c359", "family": "cluster", "beads": 3,
    ...          "angle_deg": 40.0, "dihedral_deg": 180.0, "v_ax_best": None,
    ...          "error": "InputError: the three-bead vertex angle must lie in [60, 180] "
    ...                   "degrees (below 60 the outer beads overlap), got 40"}]
    >>> table = {k: [r.get(k) for r in rows] for k in rows[0]}
    >>> print(top_designs_markdown(table))  # doctest: +ELLIPSIS
    # Top designs (2 designs, 1 failed)
    <BLANKLINE>
    ## cluster (2 designs, 1 failed)
    <BLANKLINE>
    | # | design_id | shape | magnetisation | bound f(n*) | v_ax | Ma | cos psi | ...
    |---|---|---|---|---|---|---|---|---|---|---|---|---|
    | 1 | `8753ac437729b71a` | 3 beads, angle 120 deg, dihedral 180 deg | (-0.017, -0.842, ...
    <BLANKLINE>
    ## Errors (first words, counts)
    <BLANKLINE>
    - 1 x InputError: the three-bead vertex angle must lie
    <BLANKLINE>
    """
    c = _cols(table)
    n = len(c["design_id"])
    err = sum(1 for e in c["error"] if e)
    lines = [f"# Top designs ({n} designs, {err} failed)", ""]
    fams = sorted(set(c["family"]))
    for fam in fams:
        if fam == "random":
            continue
        rows = [i for i in _order_best(c) if c["family"][i] == fam][:top]
        nf = sum(1 for f in c["family"] if f == fam)
        ef = sum(1 for f, e in zip(c["family"], c["error"]) if f == fam and e)
        lines += [f"## {fam} ({nf} designs, {ef} failed)", "",
                  "| # | design_id | shape | magnetisation | bound f(n*) | v_ax | Ma | cos psi | "
                  "margin | step-out Ma | bistable | bistable share | drag error |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for k, i in enumerate(rows):
            d = _design_of(c, i)
            m = d["magnetisation"] or [math.nan] * 3
            lines.append(
                f"| {k + 1} | `{d['design_id']}` | {_shape_text(d)} | "
                f"({m[0]:.3f}, {m[1]:.3f}, {m[2]:.3f}) | {_fmt(d['bound_v_ax'])} | "
                f"{_fmt(d['v_ax_best'])} | {_fmt(d['Ma_best'])} | {_fmt(d['cos_psi_best'])} | "
                f"{_fmt(d['margin_achieved'])} | {_fmt(d['Ma_stepout'])} | "
                f"{'yes' if d['bistable'] else 'no'} | {_fmt(d['bistable_share'])} | "
                f"{_fmt(d['drag_error'])} |")
        lines.append("")
    errs = {}
    for e in c["error"]:
        if e:
            key = e.split(":")[0] + ": " + " ".join(e.split(":", 1)[-1].split()[:6])
            errs[key] = errs.get(key, 0) + 1
    if errs:
        lines += ["## Errors (first words, counts)", ""]
        lines += [f"- {v} x {k}" for k, v in sorted(errs.items(), key=lambda kv: -kv[1])[:10]]
        lines.append("")
    return "\n".join(lines)


def _atomic_text(path: Path, text: str):
    from ..files import atomic_write_text

    atomic_write_text(path, text)


def summary_csv(table: Table) -> str:
    """One line per design (sorted by ``design_id``), the :data:`SUMMARY_COLUMNS`.

    Parameters
    ----------
    table : pyarrow.Table or mapping of str to list
        Rows of a sweep (:func:`symswim.sweep.read_results`, or columns of
        :func:`symswim.sweep.evaluate_design` rows).

    Returns
    -------
    str
        CSV text with a header of the summary columns present in ``table``.

    Examples
    --------
    >>> import pyarrow as pa
    >>> from symswim.sweep import evaluate_design, expand, parse_spec
    >>> designs = expand(parse_spec({"random": {"count": 4, "seed": 0}}))
    >>> table = pa.Table.from_pylist([evaluate_design(d) for d in designs])
    >>> lines = summary_csv(table).splitlines()
    >>> len(lines), lines[0].split(",")[:3]
    (5, ['design_id', 'family', 'pitch'])
    """
    import csv
    import io

    c = _cols(table)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    cols = [k for k in SUMMARY_COLUMNS if k in c]
    w.writerow(cols)
    for i in sorted(range(len(c["design_id"])), key=lambda i: c["design_id"][i]):
        w.writerow([_fmt(c[k][i]) if not isinstance(c[k][i], str) else c[k][i] for k in cols])
    return buf.getvalue()


def plot_conjecture(table: Table, path: str | os.PathLike | None = None) -> Figure:
    """Histograms over the rows with the conjecture's quantities: ``min |cos psi|`` over the
    magnetisations attaining ``v_ax*`` (0: psi = pi/2 possible), relative to its amplitude
    on the circle, and the deviation of ``v_ax(Ma)`` from a line at psi = pi/2.

    Parameters
    ----------
    table : pyarrow.Table or mapping of str to list
        Rows of a sweep (:func:`symswim.sweep.read_results`, or columns of
        :func:`symswim.sweep.evaluate_design` rows).
        Rows with the columns ``attained``, ``min_abs_cos_psi``, ``cos_psi_amplitude``
        and ``linear_dev`` (random mobility matrices or shapes with the optimal
        magnetisation).
    path : str or path-like, optional
        Output file, written atomically (the figure is then closed in pyplot).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (also when saved).

    Examples
    --------
    >>> import pyarrow as pa
    >>> from symswim.sweep import evaluate_design, expand, parse_spec
    >>> designs = expand(parse_spec({"random": {"count": 4, "seed": 0}}))
    >>> table = pa.Table.from_pylist([evaluate_design(d) for d in designs])
    >>> from symswim.plotting.style import pyplot
    >>> fig = plot_conjecture(table)
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['density', 'density']
    >>> pyplot().close(fig)
    """
    plt = style.pyplot()
    c = _cols(table)
    sel = np.array([bool(a) and not e for a, e in zip(c["attained"], c["error"])])
    mc = _f(c["min_abs_cos_psi"])[sel]
    amp = _f(c["cos_psi_amplitude"])[sel]
    part1 = mc <= 1e-9  # part 2 is tested where part 1 holds
    dev = np.where(part1, _f(c["linear_dev"])[sel], np.nan)
    devb = np.where(part1, _f(c.get("linear_dev_bistable", [None] * len(sel)))[sel], np.nan)
    fam = np.array(c["family"])[sel]
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.2))
    floor = 1e-18
    for f, col in _FAMILY_COLORS.items():
        k = fam == f
        if not np.any(k):
            continue
        r = np.maximum(mc[k] / amp[k], floor)
        axes[0].hist(np.log10(r), bins=60, color=col, alpha=0.6, label=f"{f} ({k.sum()})",
                     density=True)
        d = dev[k][np.isfinite(dev[k])]
        if d.size:
            axes[1].hist(np.log10(np.maximum(d, 1e-12)), bins=60, color=col, alpha=0.6,
                         label=f"{f}: (0, step-out]", density=True)
        d = devb[k][np.isfinite(devb[k])]
        if d.size:
            axes[1].hist(np.log10(np.maximum(d, 1e-12)), bins=60, color=col, histtype="step",
                         lw=1.5, label=f"{f}: bistable range", density=True)
    axes[0].axvline(-6, color="k", ls=":", lw=1)
    axes[0].set_xlabel(r"$\log_{10}$ (min $|\cos\psi|$ attaining $v^*$ / its amplitude)")
    axes[0].set_title(r"part 1: $\psi = \pi/2$ at the optimum? (left of the line: yes)")
    axes[1].set_xlabel(r"$\log_{10}$ max deviation of $v_{ax}(Ma)$ from a line, $\psi=\pi/2$")
    axes[1].set_title("part 2 (where part 1 holds): linear up to step-out?")
    for ax in axes:
        ax.set_ylabel("density")
        ax.legend(fontsize=8)
    if path is not None:
        style.save(fig, path)
    return fig


def _q(v):
    return str(v) if isinstance(v, int) else f"{v:.3g}"


def conjecture_markdown(summary: ConjectureSummary, *,
                        title: str = "The paper's conjecture") -> str:
    """Markdown of a :class:`symswim.sweep.ConjectureSummary`.

    Parameters
    ----------
    summary : ConjectureSummary
        From :func:`symswim.sweep.conjecture_summary`.
    title : str
        The heading.

    Returns
    -------
    str
        The verdict on both parts, and the largest counter-examples of part 1 if any.

    Examples
    --------
    >>> import pyarrow as pa
    >>> from symswim.sweep import evaluate_design, expand, parse_spec
    >>> designs = expand(parse_spec({"random": {"count": 4, "seed": 0}}))
    >>> table = pa.Table.from_pylist([evaluate_design(d) for d in designs])
    >>> from symswim.sweep import conjecture_summary
    >>> lines = conjecture_markdown(conjecture_summary(table)).splitlines()
    >>> lines[0]
    "# The paper's conjecture"
    >>> lines[4]  # doctest: +ELLIPSIS
    '- rows tested: 4; the bound v_ax* = f(n*) is reached by ... for 4 (0 not: premise void)'
    >>> lines[5]  # doctest: +ELLIPSIS
    '- part 1 (psi = pi/2 possible at the optimum, min |cos psi| <= 1e-9): **4 of 4** hold; ...'
    """
    s = summary
    att = s.n - s.not_attained
    lines = [f"# {title}", "",
             "Conjecture (paper, conclusions): with the optimal magnetisation the optimal psi "
             "is pi/2 and v_ax grows linearly in Ma up to step-out.", "",
             f"- rows tested: {s.n}; the bound v_ax* = f(n*) is reached by a stable or "
             f"neutrally stable equilibrium for {att} ({s.not_attained} not: premise void)",
             f"- part 1 (psi = pi/2 possible at the optimum, min |cos psi| <= 1e-9): "
             f"**{s.holds_psi} of {att}** hold; {len(s.counter_psi)} counter-examples "
             "(min |cos psi| > 1e-6)",
             f"- part 2 (linearity along psi = pi/2 up to step-out, over the {s.holds_psi} rows "
             "where part 1 holds; line through the origin), deviation quantiles: "
             + ", ".join(f"{k} = {v:.3g}" for k, v in s.linear_dev_quantiles.items())
             + "; shares below 1e-3 / 1e-2: "
             + " / ".join(f"{v:.3f}" for v in s.linear_below.values()),
             "- the same over the Mason numbers where the swimmer is bistable at psi = pi/2 "
             "(the paper's range): "
             + (", ".join(f"{k} = {_q(v)}" for k, v in s.linear_dev_bistable_quantiles.items())
                or "no row with a bistable range"),
             "- over the bistable range with an offset allowed (affine fit a + k Ma, recomputed "
             "from the stored drag and magnetisation): "
             + (", ".join(f"{k} = {_q(v)}" for k, v in s.affine_bistable_quantiles.items())
                or "not computed"),
             f"- rows with Ma below the step-out without a stable equilibrium at psi = pi/2: "
             f"{s.gaps}", ""]
    if s.counter_psi:
        lines += ["## Largest counter-examples of part 1", "",
                  "| design_id | family | random index | min abs cos psi | amplitude | v* | "
                  "joint design: v (psi free) | cos psi | v (psi = pi/2) | loss at pi/2 |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for d in s.counter_psi[:12]:
            v2 = d.get("v_pi2")
            loss = "" if v2 is None else f"{1 - v2 / d['v_star']:.3g}"
            lines.append(
                f"| `{d['design_id']}` | {d['family']} | {_fmt(d['random_index'])} | "
                f"{_fmt(d['min_abs_cos_psi'])} | {_fmt(d['cos_psi_amplitude'])} | "
                f"{_fmt(d['v_star'])} | {_fmt(d.get('v_free'))} | "
                f"{_fmt(d.get('cos_psi_free'))} | {_fmt(v2)} | {loss} |")
        lines.append("")
    return "\n".join(lines)


def write_conjecture(table: Table, summary: ConjectureSummary, out: str | os.PathLike, *,
                     name: str = "conjecture") -> list[Path]:
    """``{name}.md`` and ``{name}.png`` for the rows of ``table`` with the conjecture's
    quantities (random mobility matrices or shapes with the optimal magnetisation) and their
    computed verdict ``summary`` (:func:`symswim.sweep.conjecture_summary`).

    Parameters
    ----------
    table : pyarrow.Table or mapping of str to list
        Rows of a sweep (:func:`symswim.sweep.read_results`, or columns of
        :func:`symswim.sweep.evaluate_design` rows).
    summary : ConjectureSummary
        The verdict over the same rows.
    out : str or path-like
        Folder (created if missing); the files are written atomically.
    name : str
        Stem of both files.

    Returns
    -------
    list of pathlib.Path
        The markdown file and the figure.

    Examples
    --------
    >>> import pyarrow as pa
    >>> from symswim.sweep import evaluate_design, expand, parse_spec
    >>> designs = expand(parse_spec({"random": {"count": 4, "seed": 0}}))
    >>> table = pa.Table.from_pylist([evaluate_design(d) for d in designs])
    >>> import tempfile
    >>> from symswim.plotting.style import draft
    >>> from symswim.sweep import conjecture_summary
    >>> with tempfile.TemporaryDirectory() as tmp, draft():
    ...     [p.name for p in write_conjecture(table, conjecture_summary(table), tmp)]
    ['conjecture.md', 'conjecture.png']
    """
    out = Path(out)
    _atomic_text(out / f"{name}.md", conjecture_markdown(summary))
    fig = plot_conjecture(table, out / f"{name}.png")
    style.pyplot().close(fig)
    return [out / f"{name}.md", out / f"{name}.png"]


def write_atlas(table: Table, out: str | os.PathLike, *, top: int = 10,
                summary: ConjectureSummary | None = None) -> list[Path]:
    """Every atlas file into the folder ``out``; returns their paths. ``summary``: the
    conjecture's verdict over the rows (:func:`symswim.sweep.conjecture_summary`), written
    when given.

    The three figures and ``top_designs.md`` are written only if some row has a shape
    (a family other than ``random``); ``summary.csv`` always.

    Parameters
    ----------
    table : pyarrow.Table or mapping of str to list
        Rows of a sweep (:func:`symswim.sweep.read_results`, or columns of
        :func:`symswim.sweep.evaluate_design` rows).
    out : str or path-like
        Folder (created if missing).
    top : int
        Rows per family in ``top_designs.md``.
    summary : ConjectureSummary, optional
        Also write ``conjecture.md`` and ``conjecture.png``.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Examples
    --------
    A sweep of random mobility matrices only: no shapes to map, the conjecture's files and
    the summary:

    >>> import pyarrow as pa
    >>> from symswim.sweep import evaluate_design, expand, parse_spec
    >>> designs = expand(parse_spec({"random": {"count": 4, "seed": 0}}))
    >>> table = pa.Table.from_pylist([evaluate_design(d) for d in designs])
    >>> import tempfile
    >>> from symswim.plotting.style import draft
    >>> from symswim.sweep import conjecture_summary
    >>> with tempfile.TemporaryDirectory() as tmp, draft():
    ...     [p.name for p in write_atlas(table, tmp, summary=conjecture_summary(table))]
    ['conjecture.md', 'conjecture.png', 'summary.csv']
    """
    out = Path(out)
    files = []
    c = _cols(table)
    if summary is not None:
        files += write_conjecture(table, summary, out)
    shapes = any(f != "random" for f in c["family"])
    if shapes:
        for name, fn in (("atlas_speed_pitch_radius.png", plot_speed_map),
                         ("atlas_pareto.png", plot_pareto),
                         ("atlas_best_designs.png", plot_best_designs)):
            fig = fn(table, out / name)
            style.pyplot().close(fig)
            files.append(out / name)
        _atomic_text(out / "top_designs.md", top_designs_markdown(table, top=top))
        files.append(out / "top_designs.md")
    _atomic_text(out / "summary.csv", summary_csv(table))
    files.append(out / "summary.csv")
    return files

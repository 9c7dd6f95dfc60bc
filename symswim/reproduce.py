"""``symswim reproduce``: the paper's figures and tables, its derivation checks, and a report.

Each reproducible item is a function registered with :func:`item`; it writes its files into the
output folder and may add :class:`Claim` rows (a quantitative statement of the paper, the value
symswim finds, whether they agree and why not) to the report. :func:`reproduce` runs the items,
the derivation checks of :mod:`symswim.checks`, and writes ``REPORT.md`` and
``derivation_checks.json``. ``quick=True`` lowers every resolution (for the tests).

Deferred imports (the lines tagged ``# deferred:``): the items run in worker processes and
``--only`` runs a few, so an item imports the library modules and the plotting it runs inside
its own function; importing them all up front would cost every worker the union (measured with
``python -X importtime``: ``matplotlib.pyplot`` 0.90 s, ``scipy.optimize`` 1.04 s,
``distributed`` 1.02 s on the shared 2-core machine; see :mod:`symswim.commands`). What
``import symswim`` loads anyway (chart, equilibria, invariants, swimmer) is imported here.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from threadpoolctl import threadpool_limits

from .chart import Chart
from .equilibria import solve, stability_index
from .errors import InputError, SolverError
from .files import atomic_write_text, check_output, jsonable
from .invariants import invariants
from .rig import load_rig
from .swimmer import load_swimmer

if TYPE_CHECKING:
    from .progress import Progress

__all__ = ["Claim", "ItemResult", "ReproduceResult", "ITEMS", "item", "reproduce"]


@dataclasses.dataclass(frozen=True, kw_only=True)
class Claim:
    """A quantitative claim of the paper and symswim's value for it.

    Attributes
    ----------
    section : str
        Where the paper states it (e.g. ``"app. A"``).
    quantity : str
    paper, symswim : str
        The paper's value and symswim's, as printed in the report.
    agree : bool
    reason : str
        Why they differ (empty when they agree).

    Examples
    --------
    The first row the table item adds to the report:

    >>> import pathlib, tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> res = reproduce(tmp.name, only=["table-material-parameters"], quick=True)
    >>> c = res.claims[0]
    >>> c.section, c.quantity, c.agree
    ('app. A', 'invariants, A', True)
    >>> c.paper, c.symswim
    ('sigma1 0.0333, sigma2 0.0241, abs(c01) 0.0027, abs(c12) 0.0091',
     '0.0333, 0.0241, 0.0027, 0.0091')
    >>> tmp.cleanup()
    """

    section: str
    quantity: str
    paper: str
    symswim: str
    agree: bool
    reason: str = ""

    @property
    def success(self) -> bool:
        """The paper and symswim agree."""
        return self.agree

    @property
    def message(self) -> str:
        """Why they differ, or ``"agrees"``."""
        return "agrees" if self.agree else (self.reason or "differs")

    def as_dict(self) -> dict:
        """Plain JSON types."""
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True, kw_only=True)
class ItemResult:
    """The outcome of one reproducible item.

    Attributes
    ----------
    name, title : str
        As registered with :func:`item`.
    outputs : tuple of Path
        The files it wrote.
    seconds : float
    ok : bool
        False if the item raised (the run goes on).
    message : str
        The exception and its traceback when ``ok`` is False.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> res = reproduce(tmp.name, only=["table-material-parameters"], quick=True)
    >>> r = res.items[0]
    >>> r.name, r.ok, [p.name for p in r.outputs]
    ('table-material-parameters', True,
     ['table_material_parameters.md', 'table_material_parameters.csv'])
    >>> tmp.cleanup()
    """
    name: str
    title: str
    outputs: tuple
    seconds: float
    ok: bool
    message: str = ""

    @property
    def success(self) -> bool:
        """The item ran without raising (``ok``)."""
        return self.ok

    def as_dict(self) -> dict:
        """Plain JSON types (paths as strings)."""
        return {"name": self.name, "title": self.title,
                "outputs": [str(p) for p in self.outputs], "seconds": self.seconds,
                "success": self.ok, "message": self.message}


@dataclasses.dataclass(frozen=True)
class ReproduceResult:
    """Everything a :func:`reproduce` run produced.

    Attributes
    ----------
    out : Path
        The output folder.
    items : tuple of ItemResult
        In the order run (the derivation checks last, as the item ``"checks"``).
    claims : tuple of Claim
    checks : tuple
        The :mod:`symswim.checks` results (empty if they were not run).
    seconds : float
    ok : bool
        Every item succeeded.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> tmp = tempfile.TemporaryDirectory()
    >>> res = reproduce(tmp.name, only=["table-material-parameters"], quick=True)
    >>> res.ok, len(res.items), len(res.claims), res.checks, res.out == pathlib.Path(tmp.name)
    (True, 1, 11, (), True)
    >>> res.success, res.message.split(", ")[0], res.as_dict()["items"][0]["success"]
    (True, '1 of 1 items ran', True)
    >>> tmp.cleanup()
    """
    out: Path
    items: tuple
    claims: tuple
    checks: tuple
    seconds: float

    @property
    def ok(self) -> bool:
        """Every item succeeded."""
        return all(r.ok for r in self.items)

    @property
    def success(self) -> bool:
        """Every item succeeded (``ok``)."""
        return self.ok

    @property
    def message(self) -> str:
        """One line: items that ran and claims that agree."""
        good = sum(r.ok for r in self.items)
        agree = sum(c.agree for c in self.claims)
        return (f"{good} of {len(self.items)} items ran, {agree} of {len(self.claims)} claims "
                f"agree, {self.seconds:.1f} s")

    def as_dict(self) -> dict:
        """Plain JSON types: the items and claims (the checks by their ``as_dict`` when they
        have one)."""
        return jsonable({"out": str(self.out), "items": [r.as_dict() for r in self.items],
                         "claims": [c.as_dict() for c in self.claims],
                         "checks": [c.as_dict() if hasattr(c, "as_dict") else str(c)
                                    for c in self.checks],
                         "seconds": self.seconds, "success": self.success,
                         "message": self.message})


ITEMS: dict[str, tuple[str, Callable]] = {}


def item(name: str, title: str) -> Callable[[Callable], Callable]:
    """Register ``fn(ctx) -> list of paths`` as the reproducible item ``name``.

    Parameters
    ----------
    name : str
        The name ``symswim reproduce --only`` and :func:`reproduce` take.
    title : str
        Its heading in the report.

    Returns
    -------
    callable
        A decorator that registers ``fn`` in :data:`ITEMS` and returns it unchanged. ``fn``
        receives the run's context (``ctx.path(name)`` a file in the output folder,
        ``ctx.quick``, ``ctx.claim(...)``, cached ``ctx.chart(name)``).

    Examples
    --------
    >>> import tempfile
    >>> @item("hello", "A note")
    ... def _hello(ctx):
    ...     ctx.claim("0", "greeting", "hello", "hello", True)
    ...     path = ctx.path("hello.txt")
    ...     path.write_text("hello")
    ...     return [path]
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     res = reproduce(tmp, only=["hello"])
    ...     [p.name for p in res.items[0].outputs], res.claims[0].quantity
    (['hello.txt'], 'greeting')
    >>> del ITEMS["hello"]
    """
    def deco(fn):
        ITEMS[name] = (title, fn)
        return fn

    return deco


class Context:
    """Shared state of a run: output folder, resolution, charts, collected claims."""

    def __init__(self, out: Path, quick: bool):
        self.out = out
        self.quick = quick
        self.claims: list[Claim] = []
        self._charts: dict = {}
        self._bounds: dict = {}

    def chart(self, name, magnetisation=None):
        key = (name, str(magnetisation))
        if key not in self._charts:
            self._charts[key] = Chart(load_swimmer(name, magnetisation=magnetisation))
        return self._charts[key]

    def bounds(self, name, magnetisation=None):
        from .regimes import boundaries  # deferred: an item imports what it runs

        key = (name, str(magnetisation))
        if key not in self._bounds:
            n = (181, 91) if self.quick else (721, 361)
            self._bounds[key] = boundaries(self.chart(name, magnetisation), n_theta=n[0],
                                           n_phi=n[1])
        return self._bounds[key]

    def grid(self, n):
        return max(30, n // 5) if self.quick else n

    def path(self, name) -> Path:
        return self.out / name

    def claim(self, section, quantity, paper, ours, agree, reason=""):
        self.claims.append(Claim(section=section, quantity=quantity, paper=str(paper),
                                 symswim=str(ours), agree=bool(agree), reason=reason))


# -- the items ------------------------------------------------------------------------------
#: the swimmers of the paper's figures: (name, magnetisation, label)
B_TABLE = ("B", "table")


def _regime_grid(ctx, chart, pad=0.08):
    from .regimes import equilibrium_range  # deferred: an item imports what it runs

    ext = equilibrium_range(chart)
    span = ext.cos_psi_max - ext.cos_psi_min
    n = ctx.grid(300)
    Ma = np.linspace(0, 1.05 * ext.Ma_max, n)
    cp = np.linspace(max(-1, ext.cos_psi_min - pad * span), min(1, ext.cos_psi_max + pad * span), n)
    return Ma, cp, ext


def _plot(plot, data, path, **options):
    """``path``, after ``plot(data, path, **options)`` drew ``data`` and saved it there (the
    plot convention of :mod:`symswim.plotting`); an item lists the paths of its figures."""
    plot(data, path, **options)
    return path


@item("regimes", "Regime diagrams of swimmers A and B (paper fig. 'Experimental regimes')")
def _item_regimes(ctx):
    from .plotting.regimes import plot_regime_diagram  # deferred: see the module docstring
    from .regimes import regime_diagram  # deferred: an item imports what it runs

    outs = []
    for (name, mag), mark, label in (((("A", None)), (0.015, 0.01), "A"),
                                     (B_TABLE, (0.2198, -0.3989), "B")):
        chart = ctx.chart(name, mag)
        Ma, cp, ext = _regime_grid(ctx, chart)
        diagram = regime_diagram(chart, Ma, cp)
        outs.append(_plot(plot_regime_diagram, diagram, ctx.path(f"regimes_{label}.png"),
                          bounds=ctx.bounds(name, mag), marks=[mark],
                          title=f"Regimes of swimmer {label}"))
        present = set(diagram.regimes)
        at = regime_diagram(chart, np.array([mark[0]]), np.array([mark[1]])).labels[0, 0]
        if label == "A":
            extra = sorted(present - {"0/0", "1/4", "2/4", "2/8"})
            frac = {k: diagram.regimes[k] / diagram.count.size for k in extra}
            ctx.claim("4.1", "regimes of A", "0/0, 1/4, 2/4, 2/8; no 0/4",
                      ", ".join(sorted(present)),
                      {"0/0", "1/4", "2/4", "2/8"} <= present and "0/4" not in present,
                      "also " + ", ".join(f"{k} ({100 * v:.2f}% of the grid)"
                                          for k, v in frac.items())
                      + ": a thin sliver of 8 equilibria along the lower corner of the 2/8 "
                      "triangle, where two fold curves nearly coincide (confirmed by the "
                      "independent brute-force solver); not mentioned by the paper"
                      if extra else "")
            ctx.claim("4, 4.4", "A at (Ma, cos psi) = (0.015, 0.01)", "8 equilibria, 2 stable",
                      at, at == "2/8")
            ctx.claim("4.1", "range of A: Ma max, cos psi", "0.0333, [-0.1669, 0.1736]",
                      f"{ext.Ma_max:.4f}, [{ext.cos_psi_min:.4f}, {ext.cos_psi_max:.4f}]",
                      round(ext.Ma_max, 4) == 0.0333 and round(ext.cos_psi_min, 4) == -0.1669
                      and round(ext.cos_psi_max, 4) == 0.1736)
        else:
            ctx.claim("4.1", "regimes of B (table magnetisation)",
                      "0/0, 1/4, 2/4, 2/8, 0/4 (0/4 on the wings at large |cos psi|)",
                      ", ".join(sorted(present)), {"0/0", "1/4", "2/4", "0/4"} <= present,
                      "a 1/8 sliver also occurs where a Hopf curve meets the fold of the 2/8 "
                      "triangle" if "1/8" in present else "")
            ctx.claim("4.4", "B at (0.2198, -0.3989)", "regime 2/4", at, at == "2/4",
                      "with the magnetisation consistent with the table; the listed one has "
                      "sigma1 = 0.1986 < 0.2198 and no equilibrium there")
            ctx.claim("4.1", "range of B: Ma max, cos psi", "0.9244, [-0.9049, 0.9048]",
                      f"{ext.Ma_max:.4f}, [{ext.cos_psi_min:.4f}, {ext.cos_psi_max:.4f}]",
                      abs(ext.Ma_max - 0.9244) < 2e-4 and abs(ext.cos_psi_min + 0.9049) < 1e-3
                      and abs(ext.cos_psi_max - 0.9048) < 1e-3,
                      "last digit of cos psi: within the uncertainty of the reconstructed m")
        counts = set(np.unique(diagram.count))
        ctx.claim("3.5", f"number of equilibria ({label})", "almost always 0, 4 or 8",
                  ", ".join(map(str, sorted(counts))), counts <= {0, 4, 8},
                  "6 can occur only on fold curves (measure zero)")
        ctx.claim("1, 3.6", f"at most two stable equilibria ({label})", "<= 2",
                  str(int(diagram.stable_count.max())), diagram.stable_count.max() <= 2)
    return outs


@item("charts", "Charts in (theta, phi): level sets, stability index, axial velocity (A, B)")
def _item_charts(ctx):
    from .plotting.regimes import (  # deferred: an item imports what it runs
        plot_level_sets,
        plot_stability_chart,
        plot_vax_chart,
    )

    A = ctx.chart("A")
    B = ctx.chart(*B_TABLE)
    outs = [_plot(plot_level_sets, solve(A, Ma=0.015, cos_psi=0.01),
                  ctx.path("contours_Ma_cospsi_A.png"),
                  chart=A),
            _plot(plot_stability_chart, A, ctx.path("stability_index_A.png"),
                  bounds=ctx.bounds("A")),
            _plot(plot_stability_chart, B, ctx.path("stability_index_B.png"),
                  bounds=ctx.bounds(*B_TABLE)),
            _plot(plot_vax_chart, A, ctx.path("axial_velocity_A.png")),
            _plot(plot_vax_chart, B, ctx.path("axial_velocity_B.png"),
                  highlight=(0.2198, -0.3989))]

    worst = 0.0
    for chart in (A, B):
        T, P = np.meshgrid(np.linspace(-math.pi, math.pi, ctx.grid(361)),
                           np.linspace(0, math.pi, ctx.grid(181)))
        idx = stability_index(*chart.evaluate("stability", T, P))
        worst = max(worst, float(np.max(np.where(idx == 3, P, 0.0))))
    ctx.claim("4.1", "stable equilibria only for phi < pi/2 (A and B)", "phi < pi/2",
              f"max phi of a stable chart point: {worst:.4f}", worst < math.pi / 2,
              "" if worst < math.pi / 2 else
              "A has a small strictly stable region just above phi = pi/2 (theta in [-0.131, "
              "-0.009], phi up to pi/2 + 0.0087; e.g. (theta, phi) = (-0.0524, 1.5794) has "
              "eigenvalues -4.7e-5, -5.8e-6 +- 0.0175i): the statement is almost but not "
              "exactly true")
    return outs


@item("surfaces", "The surface S of equilibria and its halves (A, B; paper figs. of S)")
def _item_surfaces(ctx):
    from .plotting.regimes import plot_surface  # deferred: an item imports what it runs
    from .regimes import surface  # deferred: an item imports what it runs

    n = (ctx.grid(181), ctx.grid(91))
    return [_plot(plot_surface, surface(ctx.chart("A"), n_theta=n[0], n_phi=n[1]),
                  ctx.path("surface_A.png"), title="Surface S of swimmer A"),
            _plot(plot_surface, surface(ctx.chart(*B_TABLE), n_theta=n[0], n_phi=n[1]),
                  ctx.path("surface_B.png"), title="Surface S of swimmer B")]


@item("self-intersections", "Self-intersections of S and sections at constant Ma (appendix B)")
def _item_selfint(ctx):
    from .plotting.regimes import (  # deferred: see the module docstring
        plot_sections,
        plot_self_intersections,
    )
    from .regimes import self_intersections  # deferred: an item imports what it runs
    from .sections import surface_sections  # deferred: an item imports what it runs

    A = ctx.chart("A")
    fams = self_intersections(A, n=ctx.grid(400))
    outs = [_plot(plot_self_intersections, fams, ctx.path("self_intersections_A.png"), chart=A)]
    sections = surface_sections(A, (0.003, 0.0069, 0.012), n_theta=ctx.grid(721),
                                n_phi=ctx.grid(361))
    outs.append(_plot(plot_sections, sections, ctx.path("sections_A.png")))
    ctx.claim("app. B", "self-intersection formulas of S (A)", "families (a)-(d)",
              "max mismatch " + f"{max(f.mismatch for f in fams):.1e}",
              max(f.mismatch for f in fams) < 1e-12)
    return outs


@item("clusters", "Three-bead clusters: regime diagrams and v_ax charts (paper section 5)")
def _item_clusters(ctx):
    from .plotting.regimes import (  # deferred: an item imports what it runs
        plot_regime_diagram,
        plot_vax_chart,
    )
    from .regimes import regime_diagram  # deferred: an item imports what it runs

    cases = [("meshkati2014", None, (0.06, -0.05), "meshkati2014"),
             ("morozov2017-90", "m1", (0.0754, 0.0823), "morozov90_m1"),
             ("morozov2017-90", "m3", (0.0743, 0.0708), "morozov90_m3"),
             ("morozov2017-90", "m2", (0.0728, 0.0880), "morozov90_m2"),
             ("morozov2017-90", "mstar", (0.0675, 0.0912), "morozov90_mstar"),
             ("morozov2017-122.7", "m3", (0.0933, 0.1338), "morozov122_m3"),
             ("morozov2017-122.7", "mstar", (0.0768, 0.1450), "morozov122_mstar")]
    outs = []
    for name, mag, hl, label in cases:
        chart = ctx.chart(name, mag)
        Ma, cp, _ = _regime_grid(ctx, chart)
        d = regime_diagram(chart, Ma, cp)
        outs.append(_plot(plot_regime_diagram, d, ctx.path(f"regimes_{label}.png"),
                          bounds=ctx.bounds(name, mag), marks=[hl], title=f"Regimes, {label}"))
        outs.append(_plot(plot_vax_chart, chart, ctx.path(f"axial_velocity_{label}.png"),
                          highlight=hl))
    return outs


@item("table-material-parameters", "Table 'Key material parameters' (appendix A)")
def _item_table(ctx):
    paper = {
        ("A", None): (0.0333, 0.0241, -0.0027, -3.6064e-4, 1.6878e-5, 0.0091, -1.3871),
        ("B", None): (0.9244, 0.0497, 0.3243, 4.7998e-5, -1.7003e-5, 0.8160, -1.5680),
        ("meshkati2014", None): (0.1858, 0.1274, -0.0377, 0.0095, -0.0012, 0.0549, 1.2170),
        ("morozov2017-90", "m1"): (0.1761, 0.1190, 0.0363, 0.0, 0.0, 0.0533, 1.5708),
        ("morozov2017-90", "m3"): (0.1735, 0.1271, 0.0397, -0.0105, -0.0014, 0.0422, 1.2253),
        ("morozov2017-90", "m2"): (0.1698, 0.1360, 0.0448, 0.0, 0.0, -0.0278, -1.5708),
        ("morozov2017-90", "mstar"): (0.1575, 0.1360, -0.0431, 0.0, 0.0, -0.0156, 1.5708),
        ("morozov2017-122.7", "m3"): (0.2177, 0.1148, 0.0853, -0.0026, -7.1608e-4, 0.0854,
                                      1.5122),
        ("morozov2017-122.7", "mstar"): (0.1792, 0.1172, -0.0779, 0.0, 0.0, -0.0442, 1.5708),
    }
    keys = ["sigma1", "sigma2", "c01", "c02", "c11", "c12", "theta0"]
    lines = ["| swimmer | m | source | " + " | ".join(keys) + " |",
             "|" + "---|" * (3 + len(keys))]
    rows_csv = ["swimmer,magnetisation,source," + ",".join(keys)]
    for (name, mag), values in paper.items():
        sw = load_swimmer(name, magnetisation=mag)
        inv = invariants(sw)
        ours = [getattr(inv, k) for k in keys]
        m = "(" + ", ".join(f"{x:.4f}" for x in sw.magnetisation) + ")"
        for src, vals in (("paper", values), ("symswim", ours)):
            lines.append(f"| {name} | {mag or 'listed'} {m} | {src} | "
                         + " | ".join(f"{v:.4g}" for v in vals) + " |")
            rows_csv.append(f"{name},{mag or 'listed'},{src}," + ",".join(repr(float(v))
                                                                         for v in vals))
        # 4 printed decimals in and out: agreement within 1.5e-4 (the thorough check, with
        # the inputs perturbed within their rounding, is tests/test_invariants.py)
        agree = all(abs(a - b) <= 1.5e-4 for a, b in
                    ((inv.sigma1, values[0]), (inv.sigma2, values[1]),
                     (abs(inv.c01), abs(values[2])), (abs(inv.c12), abs(values[5]))))
        reason = ""
        if name == "B":
            reason = ("the listed magnetisation contradicts the table; m = (0.63218, -0.68851, "
                      "0.35538) reproduces it (see checks)")
        elif name.startswith("morozov") and mag in ("m2", "mstar") and \
                np.sign(inv.c12) != np.sign(values[5]):
            reason = "c12 sign: the paper's row uses a left-handed beta basis"
        ctx.claim("app. A", f"invariants, {name} {mag or ''}".strip(),
                  f"sigma1 {values[0]}, sigma2 {values[1]}, abs(c01) {abs(values[2])}, "
                  f"abs(c12) {abs(values[5])}",
                  f"{inv.sigma1:.4f}, {inv.sigma2:.4f}, {abs(inv.c01):.4f}, {abs(inv.c12):.4f}",
                  agree, reason)
        inv_I = math.sqrt(1 - float(inv.beta[:, 0] @ inv.eta[:, 0]) ** 2)
        if name in ("A", "B"):
            tm = invariants(load_swimmer("B", magnetisation="table")) if name == "B" else inv
            val = math.sqrt(1 - float(tm.beta[:, 0] @ tm.eta[:, 0]) ** 2)
            ctx.claim("4.5 (footnote)", f"half-width of I, swimmer {name}",
                      "~0.08" if name == "A" else "~0.3", f"{val:.4f}",
                      abs(val - (0.08 if name == "A" else 0.3)) < 0.06,
                      "" if name == "A" else f"table magnetisation; the listed one gives "
                                             f"{inv_I:.4f}")
    md = ctx.path("table_material_parameters.md")
    _atomic_write(md, "# Key material parameters: paper vs symswim\n\n"
                  "Signs of c01, c02, c12 and theta0 depend on the SVD sign convention "
                  "(symswim: right-handed bases, c01 > 0).\n\n" + "\n".join(lines) + "\n")
    csv = ctx.path("table_material_parameters.csv")
    _atomic_write(csv, "\n".join(rows_csv) + "\n")
    return [md, csv]


@item("vax-curves",
      "v_ax against Ma for several psi (optimal magnetisations, clusters; sec. 4.4, 5)")
def _item_vax_curves(ctx):
    from .optimise import (  # deferred: an item imports what it runs
        optimal_magnetisation,
        vax_curves,
    )
    from .plotting.optimise import plot_vax_vs_Ma  # deferred: an item imports what it runs

    n_theta = 801 if ctx.quick else 4001
    outs = []
    cps = (-0.15, -0.1, -0.05, 0.0, 0.05, 0.1, 0.15)
    for name, label in (("A", "A"), ("B", "B")):
        res = optimal_magnetisation(ctx.chart(name).swimmer, stable_check=not ctx.quick)
        if res.best is None:
            raise RuntimeError(f"no optimal magnetisation for {name}: {res.message}")
        chart = ctx.chart(name, list(res.best.magnetisation))
        outs.append(ctx.path(f"vax_vs_Ma_optimal_m_{label}.png"))
        plot_vax_vs_Ma(vax_curves(chart, cps, n_theta=n_theta), outs[-1],
                       optima=[(res.Ma, abs(res.v_ax), "v_ax*")],
                       title=f"Shape of swimmer {label}, optimal magnetisation")
    cases = [("meshkati2014", None, "meshkati2014"), ("morozov2017-90", "m1", "morozov90_m1"),
             ("morozov2017-90", "m3", "morozov90_m3"), ("morozov2017-90", "m2", "morozov90_m2"),
             ("morozov2017-90", "mstar", "morozov90_mstar"),
             ("morozov2017-122.7", "m3", "morozov122_m3"),
             ("morozov2017-122.7", "mstar", "morozov122_mstar")]
    for name, mag, label in cases:
        outs.append(ctx.path(f"vax_vs_Ma_{label}.png"))
        plot_vax_vs_Ma(vax_curves(ctx.chart(name, mag), cps, n_theta=n_theta), outs[-1],
                       title=f"v_ax against Ma, {label}")
    return outs


@item("optimal-magnetisation", "Table 'Optimal magnetisation' (sec. 4.4) and the Pareto curve")
def _item_optimal_m(ctx):
    from .optimise import optimal_magnetisation, pareto  # deferred: see the module docstring
    from .plotting.optimise import plot_pareto  # deferred: an item imports what it runs

    paper = {"A": ((-0.9833, 0.0, -0.1819), 9.7261e-4, 0.0333, 1.5708),
             "B": ((0.0, 0.9955, -0.0949), 0.0223, 0.9880, 1.5708)}
    lines = ["| shape | source | m* | v_ax* | Ma* | psi* (rad) |", "|---|---|---|---|---|---|"]
    for name, (m_p, v_p, Ma_p, psi_p) in paper.items():
        res = optimal_magnetisation(ctx.chart(name).swimmer, stable_check=not ctx.quick)
        b = res.best
        lines.append(f"| {name} | paper | ({', '.join(f'{x:.4f}' for x in m_p)}) | {v_p:.5g} | "
                     f"{Ma_p:.4f} | {psi_p:.4f} |")
        m = b.magnetisation if b is not None else np.full(3, np.nan)
        psi = b.psi if b is not None else float("nan")
        lines.append(f"| {name} | symswim | ({', '.join(f'{x:.4f}' for x in m)}) | "
                     f"{abs(res.v_ax):.5g} | {res.Ma:.4f} | {psi:.4f} |")
        sm = min(np.linalg.norm(m - np.array(m_p)), np.linalg.norm(m + np.array(m_p)))
        ctx.claim("4.4", f"optimal magnetisation, shape {name}: m*",
                  str(m_p), "(" + ", ".join(f"{x:.4f}" for x in m) + ")", sm < 2e-4)
        rel = abs(abs(res.v_ax) - v_p) / v_p
        ctx.claim("4.4", f"optimal magnetisation, shape {name}: v_ax*", f"{v_p:.5g}",
                  f"{abs(res.v_ax):.5g}", rel < (5e-4 if name == "A" else 5e-3),
                  "4th digit: the printed drag data give 9.7219e-4 (rounding them moves v_ax* by "
                  "5e-8 only); the paper must have used other data" if name == "A" and rel >= 5e-4
                  else "")
        ctx.claim("4.4", f"optimal magnetisation, shape {name}: Ma*", f"{Ma_p:.4f}",
                  f"{res.Ma:.4f}", round(res.Ma, 4) == Ma_p,
                  "" if round(res.Ma, 4) == Ma_p else
                  f"Ma* = |M22 n*| = sigma1(m*) = {res.Ma:.5f}; the printed value exceeds sigma1, "
                  "impossible for an equilibrium")
    md = ctx.path("table_optimal_magnetisation.md")
    _atomic_write(md, "# Optimal magnetisation: paper vs symswim\n\n" + "\n".join(lines) + "\n")
    outs = [md]
    margins = np.linspace(0, 0.01, 4 if ctx.quick else 11)
    sw = ctx.chart("A").swimmer
    outs.append(ctx.path("pareto_A.png"))
    # quick: 4 random starts per margin instead of 12 (the same four optima to 2e-15, in half
    # the time: most of the extra starts end at Ipopt's iteration limit at the larger margins)
    plot_pareto(pareto(sw, margins, n_random=4 if ctx.quick else 12), outs[-1],
                title="Shape of A: fastest stable v_ax against the margin")
    return outs


@item("section5-comparisons", "Best stable v_ax with psi free vs psi = pi/2 (section 5)")
def _item_section5(ctx):
    from .optimise import compare_psi  # deferred: an item imports what it runs

    paper = {("morozov2017-90", "m1"): 26, ("morozov2017-90", "m3"): 13}
    lines = ["| swimmer | m | sign | psi free: v_ax (Ma, cos psi) | psi = pi/2: v_ax (Ma) "
             "| gain |",
             "|---|---|---|---|---|---|"]
    cases = [("meshkati2014", None), ("morozov2017-90", "m1"), ("morozov2017-90", "m3"),
             ("morozov2017-90", "m2"), ("morozov2017-90", "mstar"), ("morozov2017-122.7", "m3"),
             ("morozov2017-122.7", "mstar")]
    best122 = {}
    def cell(r, with_cos=True):
        if not r.success:
            return "no stable equilibrium"
        b = r.best
        return (f"{b.v_ax:.4e} ({b.Ma:.4f}, {b.cos_psi:.4f})" if with_cos
                else f"{b.v_ax:.4e} ({b.Ma:.4f})")

    # quick: 2 random Ipopt starts per search instead of 8, beside the 8 from the grid (the
    # same optima of all 28 searches to 1e-18, in less than half the time)
    n_random = 2 if ctx.quick else 8
    for name, mag in cases:
        comps = list(compare_psi(ctx.chart(name, mag), seed=0, n_random=n_random))
        for c in comps:
            lines.append(f"| {name} | {mag or ''} | {c.sign:+d} | {cell(c.free)} | "
                         f"{cell(c.fixed, False)} | {100 * c.gain:.1f}% |")
            if name.startswith("morozov2017-122.7") and c.free.success:
                best122[(mag, c.sign)] = c
        comps = [c for c in comps if c.free.success and c.fixed.success]
        if (name, mag) in paper and comps:
            c = max(comps, key=lambda c: abs(c.free.best.v_ax))
            gain, fb = 100 * c.gain, c.free.best
            ctx.claim("5", f"{name} {mag}: gain of psi free over psi = pi/2",
                      f"{paper[(name, mag)]}%", f"{gain:.1f}% (optimum at Ma = {fb.Ma:.4f}, "
                      f"cos psi = {fb.cos_psi:.4f})", abs(gain - paper[(name, mag)]) < 2,
                      "" if abs(gain - paper[(name, mag)]) < 2 else
                      "the psi-free optimum agrees with the paper, but no equilibrium on the "
                      "cos psi = 0 level set reaches the paper's implied reference speed: the "
                      "best there (stable or not) is lower, so the paper's reference is wrong")
    if best122:
        vs = max(abs(c.free.best.v_ax) for k, c in best122.items() if k[0] == "mstar")
        v3 = max(abs(c.free.best.v_ax) for k, c in best122.items() if k[0] == "m3")
        ctx.claim("5", "122.7 deg cluster: largest v_ax (mstar, cos psi = 0)", "0.0025",
                  f"{vs:.5f}", round(vs, 4) == 0.0025)
        ctx.claim("5", "122.7 deg cluster: m3 only ~2% below mstar", "2%",
                  f"{100 * (1 - v3 / vs):.1f}%", abs(100 * (1 - v3 / vs) - 2) < 1)
    md = ctx.path("table_section5.md")
    _atomic_write(md, "# Section 5: best stable axial speed, psi free vs psi = pi/2\n\n"
                  + "\n".join(lines) + "\n")
    return [md]


@item("phase-portraits",
      "Phase portraits and basins (sec. 4.4: A at (0.015, 0.01), B at (0.2198, -0.3989))")
def _item_portraits(ctx):
    from .dynamics import basins  # deferred: an item imports what it runs
    from .plotting.dynamics import phase_portrait  # deferred: see the module docstring

    outs = []
    n = 400 if ctx.quick else 4000
    for (name, mag), (Ma, cp), t_end, label in (((("A", None)), (0.015, 0.01), 5000.0, "A"),
                                                 (B_TABLE, (0.2198, -0.3989), 2000.0, "B")):
        sw = ctx.chart(name, mag).swimmer
        res = basins(sw, Ma=Ma, cos_psi=cp, n=n, seed=0, t_end=t_end,
                     n_plot=40 if ctx.quick else 150)
        outs.append(_plot(phase_portrait, res, ctx.path(f"phase_portrait_{label}.png"),
                          title=f"Swimmer {label} at Ma = {Ma}, cos psi = {cp}"))
        reached = 1 - res.unconverged
        ctx.claim("4.4", f"{label}: trajectories end at one of the two stable equilibria",
                  "all or almost all", f"{100 * reached:.2f}% of {n} (basins "
                  + ", ".join(f"{f:.3f}" for f in res.fractions) + ")", reached > 0.98)
    return outs


@item("foils", "Foils of periodic orbits from the Hopf curves (sec. 4.3; A and B)")
def _item_foils(ctx):
    from .periodic import foil, hopf_points  # deferred: an item imports what it runs
    from .plotting.periodic import plot_foil  # deferred: an item imports what it runs
    from .regimes import regime_diagram  # deferred: an item imports what it runs

    outs = []
    for (name, mag), label, border in (((("A", None)), "A", "2/4"), (B_TABLE, "B", None)):
        chart = ctx.chart(name, mag)
        sw = chart.swimmer
        bounds = ctx.bounds(name, mag)
        starts = hopf_points(sw, per_curve=1, bounds=bounds, chart=chart)
        curves = sorted({hp.curve for hp in starts if hp.real_eigenvalue < 0
                         and (border is None or border in hp.regimes)})
        foils = [foil(sw, c, n_points=2 if ctx.quick else 5, n_steps=8 if ctx.quick else 40,
                      bounds=bounds, chart=chart) for c in curves]
        Ma, cp, _ = _regime_grid(ctx, chart)
        plot_foil(foils, ctx.path(f"foils_{label}.png"), diagram=regime_diagram(chart, Ma, cp),
                  bounds=bounds, title=f"Periodic orbits from the Hopf curves, swimmer {label}")
        outs.append(ctx.path(f"foils_{label}.png"))
        by_regime = {}
        for f, c in zip(foils, curves):
            key = next(hp.regimes for hp in starts if hp.curve == c)
            # orbits of vanishing amplitude are the Hopf point itself (a multiplier ~1:
            # marginal), not periodic orbits to classify
            orbits = [o for br in f.branches for o in br.orbits if o.amplitude > 1e-6]
            n_st = sum(o.stable for o in orbits)
            by_regime.setdefault("0/4" if "0/4" in key else "2/4" if "2/4" in key else "other",
                                 []).append((n_st, len(orbits)))
        for reg, vals in by_regime.items():
            n_st, n = sum(v[0] for v in vals), sum(v[1] for v in vals)
            if reg == "2/4":
                ctx.claim("4.3", f"{label}: orbits born on the Hopf curve bordering 2/4",
                          "all unstable", f"{n_st} stable of {n}", n_st == 0)
            elif reg == "0/4":
                ctx.claim("4.3", f"{label}: foil of the Hopf curve bordering 0/4",
                          "some orbits stable", f"{n_st} stable of {n}", n_st > 0)
    return outs


@item("shapes", "The helical swimmers A and B drawn from their geometry (fig. 'swimmers')")
def _item_shapes(ctx):
    from .plotting.shapes import plot_shape  # deferred: an item imports what it runs

    outs = []
    for name, mag, label in (("A", None, "A"), ("B", "listed", "B")):
        sw = ctx.chart(name, mag).swimmer
        outs.append(ctx.path(f"swimmer_{label}.png"))
        plot_shape(sw, outs[-1], panels=600 if ctx.quick else 3000,
                   title=f"Swimmer {label} (appendix A geometry; arrow: listed magnetisation)")
    return outs


@item("drag-from-geometry", "Drag matrices of A and B recomputed from the geometry (appendix A)")
def _item_drag(ctx):
    from .hydro import relative_frobenius, resistance  # deferred: see the module docstring
    from .shapes import shape_from_geometry  # deferred: an item imports what it runs

    lines = ["| swimmer | block | paper | symswim (about the volume centroid) | rel. Frobenius "
             "difference | error estimate |", "|---|---|---|---|---|---|"]
    for name in ("A", "B"):
        sw = ctx.chart(name).swimmer
        res = resistance(shape_from_geometry(dict(sw.metadata["geometry"])),
                         panels=600 if ctx.quick else 2400)
        for block, ours, paper in zip(("D11", "D12", "D22"), (res.D11, res.D12, res.D22),
                                      sw.drag):
            diff = relative_frobenius(ours, paper)
            fmt = "; ".join(" ".join(f"{x:.4f}" for x in row) for row in np.asarray(paper))
            fmo = "; ".join(" ".join(f"{x:.4f}" for x in row) for row in ours)
            lines.append(f"| {name} | {block} | {fmt} | {fmo} | {diff:.2e} | "
                         f"{res.block_errors[block]:.1e} |")
            if name == "A" or block != "D11":
                ctx.claim("app. A", f"drag matrix {name} {block} from the geometry",
                          "printed", f"rel. difference {diff:.1e}", diff < 0.01,
                          "" if diff < 0.01 else f"solver error estimate "
                          f"{res.block_errors[block]:.1e}")
            else:
                xx = float(res.D11[0, 0])
                ctx.claim("app. A", "drag matrix B, D11_xx", "2.4654", f"{xx:.4f}",
                          abs(xx - 2.4654) < 0.05,
                          "printing error: a helix of radius 0.133 has two nearly equal "
                          f"sideways drags (D11_yy = {res.D11[1, 1]:.4f}); the leading 1 of "
                          "12.4654 was lost. The other entries agree")
    md = ctx.path("table_drag_from_geometry.md")
    _atomic_write(md, "# Drag matrices from the geometry vs the appendix\n\n"
                  "Boundary-integral solver of symswim.hydro (curved quadratic panels, "
                  "Richardson extrapolation), reference point = volume centroid, appendix axes, "
                  "eta = 1.\n\n" + "\n".join(lines) + "\n")
    return [md]


@item("transitions", "Handling paths (sec. 4.5) and optimal transitions between the branches of A")
def _item_transitions(ctx):
    from .plotting.transition import (  # deferred: an item imports what it runs
        plot_handling_paths,
        plot_transition,
    )
    from .regimes import regime_diagram  # deferred: an item imports what it runs
    from .transition import (  # deferred: an item imports what it runs
        baselines,
        design_transition,
        endpoints,
        handling_paths,
        transition_figure,
    )

    chart = ctx.chart("A")
    sw = chart.swimmer
    Ma, cp = 0.015, 0.01
    Mb, cb = (0.0, 0.0333), (-0.16, 0.16)
    diagram = regime_diagram(chart, np.linspace(0, 0.035, ctx.grid(200)),
                             np.linspace(-0.18, 0.18, ctx.grid(200)))
    outs = [ctx.path("handling_paths_A.png")]
    plot_handling_paths(handling_paths(sw, Ma, cp, Ma_bounds=Mb, cos_psi_bounds=cb,
                                       diagram=diagram, bounds=ctx.bounds("A")), outs[0])
    for to in (("faster",) if ctx.quick else ("faster", "slower")):
        res = design_transition(sw, Ma=Ma, cos_psi=cp, to=to, Ma_bounds=Mb, cos_psi_bounds=cb,
                                N=20 if ctx.quick else 50)
        ends = endpoints(sw, Ma=Ma, cos_psi=cp, to=to)
        base = baselines(sw, ends, Ma_bounds=Mb, cos_psi_bounds=cb)
        designs = {"OCP": res}
        designs.update({k: b for k, b in base.items() if b.success})
        path = ctx.path(f"transition_A_{to}.png")
        plot_transition(transition_figure(sw, designs, ends, diagram=diagram,
                                          bounds=ctx.bounds("A")), path,
                        title=f"Swimmer A at (0.015, 0.01): to the {to} branch")
        outs.append(path)
        T = float(res.t[-1])
        ratios = {k: T / b.T for k, b in base.items() if b.success}
        ctx.claim("4.5", f"A, switching to the {to} branch: the paper's strategies vs symswim's "
                  "minimum-time design", "slow hand-made paths (fold, low-Ma, combined)",
                  f"OCP T = {T:.1f} (verified: {res.success}); OCP/baseline "
                  + ", ".join(f"{k} {v:.2f}" for k, v in ratios.items()),
                  res.success and all(v < 1 for v in ratios.values()),
                  "beyond the paper: every baseline is timed at its own shortest landing "
                  "duration (bisection with simulation)")
    return outs


@item("identification", "Identification: B's consistent magnetisations, a step-out fit of A")
def _item_identify(ctx):
    from .checks import consistent_magnetisations  # deferred: see the module docstring
    from .identify import (  # deferred: an item imports what it runs
        identify,
        read_observations,
        stepout_fit,
    )
    from .plotting.identify import (  # deferred: an item imports what it runs
        plot_magnetisation_set,
        plot_stepout_fit,
    )

    outs = []
    mset = consistent_magnetisations(load_swimmer("B"))
    outs.append(ctx.path("B_consistent_magnetisations.png"))
    plot_magnetisation_set(mset, outs[-1])
    ctx.claim("app. A", "magnetisations of B consistent with the table and the drag matrix",
              "(0, 0.1736, 0.9848) listed", f"{len(mset.components)} patches (e.g. "
              + "(" + ", ".join(f"{x:.4f}" for x in mset.components[0]["center"]) + "))"
              if mset.components else "none", False,
              "the listed m is inconsistent; the consistent set is small patches on two cones "
              "about M22's near-symmetry axis (drag rounding included)")
    from importlib import resources

    data = resources.files("symswim.problems") / "data"
    with resources.as_file(data / "stepout_A.csv") as so:
        obs = read_observations(so)
        res = identify(obs, profile=not ctx.quick, n_starts=2 if ctx.quick else 4)
    truth = ctx.chart("A").swimmer
    outs.append(ctx.path("identify_stepout_A.png"))
    plot_stepout_fit(stepout_fit(res, truth=truth), outs[-1])
    s1 = ctx.chart("A").invariants.sigma1
    est = res.estimates.get("sigma1") if res.success else None
    if est is not None:
        lo, hi = ((est.lower, est.upper) if np.isfinite(est.lower)
                  else (est.value - 2 * est.std, est.value + 2 * est.std))
        ctx.claim("conclusions", "sigma1 inferred from step-out data (A, 1% noise)",
                  "proposed as future work", f"{est.value:.5f} (true {s1:.5f}; 95% interval "
                  f"[{lo:.5f}, {hi:.5f}])", lo <= s1 <= hi)
    return outs


def _atomic_write(path: Path, text: str):
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, text)


# -- the run ------------------------------------------------------------------------------------
def reproduce(out: str | os.PathLike = "results", *, only: Sequence[str] | None = None,
              quick: bool = False, progress: Progress | None = None, checks: bool = True,
              jobs: int = 1) -> ReproduceResult:
    """Run the items (all, or those named in ``only``) and the derivation checks; write the
    report. Returns a :class:`ReproduceResult`; an item that fails is recorded, not fatal.

    ``jobs > 1`` runs the items in that many worker processes (each builds its own charts; the
    items are independent and write different files); the report lists them in their usual
    order either way, and every number in it is the same as with ``jobs = 1``.

    Parameters
    ----------
    out : str or path-like
        Output folder (created; refused if it is a file).
    only : sequence of str, optional
        Item names of :data:`ITEMS` (and ``"checks"``); without it every item runs and
        ``REPORT.md`` is written.
    quick : bool
        Lower resolutions (for the tests; draft figures).
    progress : Progress, optional
        Advanced by one per item.
    checks : bool
        Also run the derivation checks (``derivation_checks.json``).
    jobs : int
        Worker processes.

    Returns
    -------
    ReproduceResult

    Raises
    ------
    InputError
        An unknown item, an output path that is not a folder, or a bad ``jobs``.

    Examples
    --------
    One cheap item (the paper's table of material parameters; one of its rows disagrees, for
    a reason the report gives):

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     res = reproduce(tmp, only=["table-material-parameters"], quick=True)
    ...     res.ok, sum(c.agree for c in res.claims), len(res.claims)
    (True, 10, 11)
    >>> reproduce("results", only=["no-such-item"])
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: unknown item(s) no-such-item; known: regimes, charts, ...
    """
    from .checks import CHECKS, run_checks  # deferred: an item imports what it runs

    out = Path(out)
    names = list(ITEMS) if not only else list(only)
    unknown = [n for n in names if n not in ITEMS and n != "checks"]
    if unknown:
        raise InputError(f"unknown item(s) {', '.join(unknown)}; known: "
                         f"{', '.join(list(ITEMS) + ['checks'])}")
    check_output(out, "dir", option="--out")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create {str(out)!r}: {exc.strerror or exc}") from None
    if not (isinstance(jobs, int) and jobs >= 1):
        raise InputError(f"jobs must be an integer >= 1, got {jobs!r}")
    ctx = Context(out, quick)
    start = time.perf_counter()
    todo = [n for n in names if n != "checks"]
    with_checks = checks and (not only or "checks" in names)
    check_list = ()
    if jobs > 1 and len(todo) + with_checks > 1:
        results, claims, timed = _run_items_parallel(out, quick, todo, progress, jobs,
                                                     with_checks)
        ctx.claims.extend(claims)
        if with_checks:
            check_list, seconds = timed
    else:
        with _figures(quick):
            results = _run_items(ctx, todo, progress)
        if with_checks:
            t = time.perf_counter()
            check_list = tuple(run_checks(quick=quick))
            seconds = time.perf_counter() - t
    if with_checks:
        path = out / "derivation_checks.json"
        _atomic_write(path, json.dumps([c.as_dict() for c in check_list], indent=2) + "\n")
        results.append(ItemResult(name="checks", title=f"Derivation checks ({len(CHECKS)} checks)",
                                  outputs=(path,), seconds=seconds,
                                  ok=all(c.status != "failed" for c in check_list),
                                  message="; ".join(c.id for c in check_list
                                                    if c.status == "failed")))
        if progress is not None:
            progress.advance(1)
    res = ReproduceResult(out=out, items=tuple(results), claims=tuple(ctx.claims),
                          checks=check_list, seconds=time.perf_counter() - start)
    if not only:
        _atomic_write(out / "REPORT.md", _report(res, quick))
    return res


def _run_items(ctx, names, progress) -> list:
    """Run the named items in order; an item that fails is recorded with its traceback."""
    results = []
    for name in names:
        title, fn = ITEMS[name]
        t = time.perf_counter()
        try:
            outputs = tuple(Path(p) for p in fn(ctx))
            results.append(ItemResult(name=name, title=title, outputs=outputs,
                                      seconds=time.perf_counter() - t, ok=True))
        except Exception as exc:  # recorded in the report, never a silent success
            results.append(ItemResult(name=name, title=title, outputs=(),
                                      seconds=time.perf_counter() - t, ok=False,
                                      message=f"{type(exc).__name__}: {exc}\n"
                                              f"{traceback.format_exc()}"))
        if progress is not None:
            progress.advance(1)
    return results


def _item_in_worker(out, quick, name):
    """One item in a worker process: ``(ItemResult, claims)``."""
    ctx = Context(Path(out), quick)
    with _figures(quick):
        (res,) = _run_items(ctx, [name], None)
    return res, ctx.claims


def _checks_in_worker(quick):
    from .checks import run_checks  # deferred: an item imports what it runs

    t = time.perf_counter()
    return tuple(run_checks(quick=quick)), time.perf_counter() - t


#: Items known to take longest, started first so that the pool ends evenly (the rest follow in
#: ``ITEMS`` order). ``--quick``: the CPU seconds per item of ``bench/bench_reproduce.py items``
#: (transitions ~16, checks ~11, optimal-magnetisation, section5 and the portraits ~8 each,
#: drag ~6.5, closed_loop, clusters, vax-curves, identification, gravity and foils 3.5-5);
#: the full run: the group item first (about 6 of the run's 10 minutes, README).
_LONG_FIRST = {True: ("transitions", "checks", "drag-from-geometry", "optimal-magnetisation",
                      "section5-comparisons", "phase-portraits", "closed_loop", "clusters",
                      "vax-curves", "identification", "gravity", "foils"),
               False: ("group", "transitions", "checks", "drag-from-geometry",
                       "optimal-magnetisation", "section5-comparisons", "phase-portraits",
                       "gravity")}


#: The BLAS's thread count in each worker of the pool, unless the environment sets its own: the
#: pool already keeps every core busy, and a threaded BLAS beside it spins instead of
#: computing (``bench/bench_reproduce.py run`` on this 2-core machine: 71.6 s and 140 s of CPU
#: with the default threads, 54.7 s and 107 s with one).
_WORKER_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def _init_worker():
    """Pool initializer: one BLAS thread (:data:`_WORKER_THREADS`). The variables reach the
    BLAS libraries loaded later (CasADi's bundled OpenBLAS reads them when it is loaded);
    numpy's, loaded already, is limited through threadpoolctl."""
    if all(os.environ.get(k) is None for k in _WORKER_THREADS):
        os.environ.update(_WORKER_THREADS)
        threadpool_limits(limits=1)


def _run_items_parallel(out, quick, names, progress, jobs, with_checks):
    """The items (and the checks) on a pool of ``jobs`` fresh (spawned) processes; results in
    ``names``' order. Spawned, not forked: CasADi's and BLAS's threads do not survive a fork.
    Returns ``(results, claims, (checks, seconds) or None)``."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    first = _LONG_FIRST[bool(quick)]
    order = sorted(names + ["checks"] * with_checks,
                   key=lambda n: first.index(n) if n in first else len(first))
    done = {}
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(order)),
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_worker)
    try:
        futures = {(pool.submit(_checks_in_worker, quick) if n == "checks" else
                    pool.submit(_item_in_worker, str(out), quick, n)): n for n in order}
        for fut in as_completed(futures):
            name = futures[fut]
            try:
                done[name] = fut.result()
            except BrokenProcessPool as exc:  # a worker died (killed, out of memory)
                if name == "checks":
                    raise SolverError(f"the derivation checks' worker died: {exc}") from None
                done[name] = (ItemResult(name=name, title=ITEMS[name][0], outputs=(), seconds=0.0,
                                         ok=False, message=f"worker process died: {exc}"), [])
            if progress is not None:
                progress.advance(1)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    results = [done[n][0] for n in names]
    claims = [c for n in names for c in done[n][1]]
    return results, claims, done.get("checks")


def _figures(quick: bool):
    """Draft figures (low dpi, no tight box) for ``--quick``; full quality otherwise."""
    import contextlib

    from .plotting.style import draft  # deferred: an item imports what it runs

    return draft() if quick else contextlib.nullcontext()


def _rel(path: Path, out: Path) -> str:
    """``path`` relative to the output folder (items may write into sub-folders)."""
    try:
        return Path(path).relative_to(out).as_posix()
    except ValueError:
        return Path(path).name


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _report(res: ReproduceResult, quick: bool) -> str:
    from . import __version__  # deferred: an item imports what it runs

    lines = ["# symswim reproduction report", "",
             f"Generated by `symswim reproduce{' --quick' if quick else ''}` (symswim "
             f"{__version__}) in {res.seconds:.1f} s. The specification is the draft paper "
             "*Relative Equilibria of Magnetic Micro-Swimmers*; where it is wrong, the reason is "
             "given below and in `derivation_checks.json`.", "",
             "Swimmer B: the appendix lists the magnetisation (0, 0.1736, 0.9848), which "
             "contradicts the paper's own table of invariants and its B figures; B's figures and "
             "claims here use m = (0.63218, -0.68851, 0.35538), which reproduces the table "
             "(`--magnetisation=table`).", "",
             "## Quantitative claims of the paper", "",
             "| section | quantity | paper | symswim | agree | reason for a difference |",
             "|---|---|---|---|---|---|"]
    for c in res.claims:
        lines.append(f"| {_cell(c.section)} | {_cell(c.quantity)} | {_cell(c.paper)} | "
                     f"{_cell(c.symswim)} | {'yes' if c.agree else '**no**'} | "
                     f"{_cell(c.reason)} |")
    lines += ["", "## Derivation checks", "", "| id | equation | status | detail |",
              "|---|---|---|---|"]
    for c in res.checks:
        lines.append(f"| {c.id} | {_cell(c.equation)} | {c.status} | {_cell(c.detail)} |")
    lines += ["", "## Items", "", "| item | files | seconds | status |", "|---|---|---|---|"]
    for r in res.items:
        files = ", ".join(f"[{p.name}]({_rel(p, res.out)})" for p in r.outputs)
        status = "ok" if r.ok else "FAILED: " + r.message.splitlines()[0]
        lines.append(f"| {_cell(r.title)} | {files} | {r.seconds:.1f} | {_cell(status)} |")
    return "\n".join(lines) + "\n"


@item("lab", "From the model to the bench: an ABF-sized swimmer A under a coil rig (issue 15)")
def _item_lab(ctx):
    """Worked example (docs/units.md): swimmer A's shape at the size and step-out of an
    artificial bacterial flagellum, its fastest stable driving under the shipped rig, and a
    protocol that switches it to the faster branch there, played back in the lab frame."""
    from .lab import (  # deferred: an item imports what it runs
        example_physical,
        fastest_driving,
        si_transition,
    )
    from .plotting.protocol import (  # deferred: an item imports what it runs
        plot_playback,
        plot_protocol,
    )
    from .protocol import constant, from_transition, play  # deferred: see the module docstring
    from .transition import design_transition_auto  # deferred: see the module docstring

    out = ctx.path("lab")
    out.mkdir(parents=True, exist_ok=True)
    A = load_swimmer("A")
    ph = example_physical(A)
    sw = A.with_physical(ph)
    outs = [sw.save(out / "abf.toml")]
    rig = load_rig("helmholtz-12mT")
    best = fastest_driving(sw, field_max=rig.field_max, frequency_max=rig.frequency_max)
    summary = {"physical": ph.to_dict(), "rig": rig.to_dict(), "fastest": best.as_dict()}
    if ctx.quick:  # a constant protocol at the optimum, one second
        prot = constant(ph, field=best.field_T, frequency=best.frequency_Hz,
                        cos_psi=best.cos_psi, duration=0.5, sample_rate=rig.sample_rate)
        title = "constant driving at the rig's fastest stable point"
    else:
        res = design_transition_auto(sw, Ma=best.Ma, cos_psi=best.cos_psi, to="faster", N=20,
                                     Ma_bounds=(0.0, 0.0333), cos_psi_bounds=(-0.16, 0.16))
        summary["transition"] = {k: v for k, v in res.as_dict().items()
                                 if k in ("T", "success", "message", "v_ax_source",
                                          "v_ax_target", "q_source", "q_target")}
        summary["transition"].update(si_transition(res, ph.scaling(best.field_T)))
        prot = from_transition(res, ph, field=rig.field_max, sample_rate=rig.sample_rate,
                               hold=0.2, frequency_max=rig.frequency_max,
                               metadata={"swimmer": "abf (A at ABF size)", "rig": rig.name})
        title = "switch to the faster branch at the rig's fastest stable driving"
    outs.append(prot.save(out / "protocol.csv"))
    pb = play(prot, sw)
    summary["playback"] = pb.as_dict()
    if not ctx.quick:
        summary["playback"]["target_reached"] = (
            pb.converged_to is not None and float(np.min(np.linalg.norm(
                [pb.q_final - res.endpoints.target.quaternion,
                 pb.q_final + res.endpoints.target.quaternion], axis=1))) < 1e-2)
    T_s = float(prot.metadata.get("T_s", "nan"))
    outs.append(_plot(plot_protocol, prot, out / "protocol_B.png", title=title))
    if math.isfinite(T_s):
        outs.append(_plot(plot_protocol, prot, out / "protocol_B_zoom.png",
                          title="the switch (first 2 T)", zoom_s=(0, 2 * T_s)))
    outs.append(_plot(plot_playback, pb, out / "path_um.png", title=f"played back: {pb.message}",
                      marks=[T_s] if math.isfinite(T_s) else None))
    path = out / "summary.json"
    _atomic_write(path, json.dumps(jsonable(summary), indent=2) + "\n")
    outs.append(path)
    return outs


@item("noise", "Thermal noise: swimmer A's speed and switching rates against the Langevin number")
def _item_noise(ctx):
    import json

    from .noise import helix_comparison, langevin, xi_study  # deferred: see the module docstring
    from .plotting.noise import (  # deferred: an item imports what it runs
        plot_helix_comparison,
        plot_noisy_portrait,
        plot_rates_vs_xi,
        plot_velocity_vs_xi,
    )

    sw = ctx.chart("A").swimmer
    Ma, cp = 0.015, 0.01
    if ctx.quick:
        xis, n, t_end = [3.0], 20, [60.0]
    else:
        xis = [1000.0, 500.0, 300.0, 200.0, 100.0, 50.0, 30.0, 10.0, 3.0, 1.0]
        n = 1000
        t_end = [15000.0] * 5 + [8000.0, 8000.0, 4000.0, 3000.0, 2000.0]
    study = xi_study(sw, Ma=Ma, cos_psi=cp, xis=xis, n=n, t_end=t_end, seed=19)
    outs = [ctx.path("noise/v_ax_vs_xi_A.png"), ctx.path("noise/rates_vs_xi_A.png"),
            ctx.path("noise/portrait_A.png"), ctx.path("noise/helix_A_inplane.png"),
            ctx.path("noise/study_A.md"), ctx.path("noise/study_A.json")]
    plot_velocity_vs_xi(study, outs[0])
    plot_rates_vs_xi(study, outs[1])
    res = langevin(sw, Ma=Ma, cos_psi=cp, xi=30.0, n=8 if ctx.quick else 30,
                   t_end=60.0 if ctx.quick else 3000.0, seed=3, n_out=50 if ctx.quick else 600)
    plot_noisy_portrait(res, outs[2], n_plot=30)
    if ctx.quick:
        hx = helix_comparison(sw, xis=[float("inf"), 5.0], ratios=[0.5], n=4, t_end=30.0)
    else:
        hx = helix_comparison(sw, xis=[float("inf"), 1000.0, 100.0, 20.0, 5.0],
                              ratios=[0.2, 0.4, 0.6, 0.8, 0.95], n=200, t_end=3000.0)
    plot_helix_comparison(hx, outs[3], name="A")
    _atomic_write(outs[4], f"# Thermal noise: swimmer A at Ma = {Ma}, cos psi = {cp}\n\n"
                  f"Deterministic speeds: slow {study.v_det[1 - study.fast]:.4e}, fast "
                  f"{study.v_det[study.fast]:.4e} (units |m| B/(eta l^2)). Trajectories "
                  "start half on each stable equilibrium; rates from core sets (escapes / "
                  "time assigned, exact Poisson 95 % intervals); long-run fraction from the "
                  "two-state balance.\n\n" + study.table() + "\n\nArrhenius fits: "
                  + "; ".join(f"branch {a['branch']}: barrier {a['barrier']:.4g} +- "
                              f"{a['barrier_se']:.2g} on xi = {a['xi_used']}"
                              for a in study.arrhenius) + "\n")
    _atomic_write(outs[5], json.dumps(jsonable({"study": study.as_dict(), "helix": hx}),
                                      indent=1, allow_nan=False) + "\n")
    return outs


def _gravity_heavy(q, A, fast):
    """The heavy A of the gravity item: its speed against the field, its regime diagrams
    swimming up and down at 2 mT, its inertia convergence and its horizontal drift."""
    from .gravity import HeavySwimmer, drift, field_sweep  # deferred: an item imports what it runs
    from .inertia import convergence, stokes_number  # deferred: an item imports what it runs
    from .loads import (  # deferred: an item imports what it runs
        fastest_stable,
        loaded_regime_diagram,
    )

    heavy = HeavySwimmer()
    r = {"heavy": heavy, "B_reg": 2e-3}
    r["sweep"] = field_sweep(A, heavy, np.geomspace(5e-4, 1e-2, 3 if q else 12), grid=fast,
                             refine=2 if q else 3)
    r["best"] = best = fastest_stable(A, sign=0, cos_psi=0.0, grid=fast)
    com_dir = -best.equilibrium.e3
    n = 30 if q else 200
    Ma, cp = np.linspace(0, 0.036, n), np.linspace(-0.3, 0.3, n)
    r["up"] = up = heavy.loads(r["B_reg"], com_dir, gravity=(0, 0, -1.0))
    down = heavy.loads(r["B_reg"], com_dir, gravity=(0, 0, 1.0))
    r["diagrams"] = [loaded_regime_diagram(A, Ma, cp, ld) for ld in (up, down)]
    r["conv"] = convergence(A, [1.0, 0.3] if q else [10.0, 3.0, 1.0, 0.3, 0.1],
                            [0.3, -0.2, 0.5, 0.8], Ma=0.015, cos_psi=0.01,
                            t_end=60.0 if q else 600.0, loads=up, n_out=61 if q else 401)
    side = heavy.loads(r["B_reg"], com_dir, gravity=(1.0, 0, 0))
    r["drifted"] = drift(A, side, Ma=best.Ma, cos_psi=0.0, n=2 if q else 8, seed=1,
                         periods=6 if q else 150, average=2 if q else 25)
    r["St_heavy"] = stokes_number(density=heavy.density, volume=heavy.volume,
                                  length=heavy.length, moment=heavy.moment, field=r["B_reg"],
                                  viscosity=heavy.viscosity)
    return r


def _gravity_load_grid(q, A, best):
    """Regime diagrams of A against the size of the loads (swimming up, gravity -z):
    ``(grid, titles, labels)`` with ``labels[i][j]`` the summary key of ``grid[i][j]``."""
    from .loads import Loads, loaded_regime_diagram  # deferred: an item imports what it runs

    sizes = (0.1,) if q else (1e-2, 1e-1, 1.0)
    lat = np.cross(best.equilibrium.e3, A.magnetisation)
    kinds = {"force (eps_b = -0.5): gamma |eps_b|":
             lambda x: Loads(gamma=2 * x, eps_b=-0.5),
             "torque, lateral offset: gamma |Delta|":
             lambda x: Loads(gamma=x, com_offset=tuple(lat / np.linalg.norm(lat)))}
    nr = 20 if q else 150
    Ma_r, cp_r = np.linspace(0, 0.06, nr), np.linspace(-0.6, 0.6, nr)
    grid = [[loaded_regime_diagram(A, Ma_r, cp_r, mk(x)) for x in sizes]
            for mk in kinds.values()]
    titles = [[f"A, {k} = {x:g}" for x in sizes] for k in kinds]
    labels = [[f"{k} = {x:g}" for x in sizes] for k in kinds]
    return grid, titles, labels


def _gravity_figures(studies, r, grid, titles, out, dpi):
    """The figures of the gravity item (their paths)."""
    from .plotting.gravity import (  # deferred: an item imports what it runs
        plot_criterion,
        plot_drift,
        plot_field_sweep,
        plot_inertia,
        plot_loaded_regimes,
        plot_regime_grid,
    )

    B = r["B_reg"] * 1e3
    figures = [
        ("criterion.png", plot_criterion, studies, {}),
        ("heavy_A_regimes.png", plot_loaded_regimes, r["diagrams"],
         {"titles": [f"heavy A at B = {B:g} mT, swimming up (gravity -z)",
                     f"heavy A at B = {B:g} mT, swimming down (gravity +z)"]}),
        ("heavy_A_speed.png", plot_field_sweep, r["sweep"], {}),
        ("inertia_convergence.png", plot_inertia, r["conv"], {}),
        ("regimes_vs_load.png", plot_regime_grid, grid,
         {"titles": titles,
          "suptitle": "Regimes of A under gravity (swimming up) against the size of the load"}),
        ("heavy_A_horizontal.png", plot_drift, r["drifted"],
         {"title": f"heavy A at B = {B:g} mT, rotation axis horizontal "
                   f"(Ma = {r['best'].Ma:.4g}, cos psi = 0)"}),
    ]
    return [_plot(plot, data, out / name, dpi=dpi, **options)
            for name, plot, data, options in figures]


@item("gravity", "Gravity, buoyancy and inertia: how small is small, a heavy A, inertia (issue 21)")
def _item_gravity(ctx):
    from .gravity import criterion_study  # deferred: an item imports what it runs

    q = ctx.quick
    out = ctx.out / "gravity"
    A = load_swimmer("A")
    Bsw = load_swimmer(B_TABLE[0], magnetisation=B_TABLE[1])
    fast = (41, 1) if q else (81, 1)
    x = np.geomspace(1e-3, 1.0, 2) if q else np.geomspace(1e-4, 3.0, 9)
    studies = [criterion_study(sw, x, horizontal=not q, grid=fast, refine=2 if q else 3,
                               periods=40) for sw in ((A,) if q else (A, Bsw))]
    r = _gravity_heavy(q, A, fast)
    grid, titles, labels = _gravity_load_grid(q, A, r["best"])
    paths = _gravity_figures(studies, r, grid, titles, out, 50 if q else 150)
    heavy, conv = r["heavy"], r["conv"]
    summary = {"criterion": [s.as_dict() for s in studies], "field_sweep": r["sweep"].as_dict(),
               "heavy": dataclasses.asdict(heavy) | {"volume_m3": heavy.volume},
               "heavy_loads_2mT_up": r["up"].as_dict(), "stokes_heavy_2mT": r["St_heavy"],
               "regimes_up": r["diagrams"][0].regimes, "regimes_down": r["diagrams"][1].regimes,
               "inertia": conv.as_dict(), "horizontal_drift_2mT": r["drifted"].as_dict(),
               "regimes_vs_load": {labels[i][j]: grid[i][j].regimes
                                   for i in range(len(grid)) for j in range(len(grid[i]))},
               "quick": q}
    path = out / "gravity.json"
    _atomic_write(path, json.dumps(summary, indent=2, default=float) + "\n")
    paths.append(path)
    ctx.claim("2.5", "inertia-free limit: error of the full model after the initial layer",
              "O(eps) (singular perturbation)", f"order {conv.order:.3f}",
              abs(conv.order - 1) < 0.1)
    ctx.claim("2.5", "neutral buoyancy is a good approximation when gamma|eps_b| << 1",
              "criterion |eps_b| << 1/gamma",
              f"A: 10% speed change at gamma|eps_b| = {studies[0].threshold[('force', 'up')]:.3g}",
              False, "the sedimentation speed must be small against the swimming speed "
              "(~1e-3 for A), not against 1: see docs/gravity.md")
    return paths


@item("sweep", "The paper's conjecture (conclusions) on random mobility matrices (design sweeps)")
def _item_sweep(ctx):
    import pyarrow as pa

    from .sweep import (  # deferred: an item imports what it runs
        expand,
        parse_spec,
        run_chunk,
        to_table,
    )
    from .sweep.report import write_conjecture  # deferred: an item imports what it runs

    n = 8 if ctx.quick else 400
    rows = run_chunk(expand(parse_spec({"random": {"count": n, "seed": 2026}})))
    table = to_table(rows)
    assert isinstance(table, pa.Table)
    ctx.path("sweep").mkdir(parents=True, exist_ok=True)
    from .sweep import conjecture_summary  # deferred: an item imports what it runs

    s = conjecture_summary(table, verify=0 if ctx.quick else 1)
    outs = write_conjecture(table, s, ctx.path("sweep"), name="conjecture_sample")
    att = s.n - s.not_attained
    ctx.claim("conclusions", "with the optimal magnetisation the optimal psi is pi/2",
              "observed for the paper's examples", f"{s.holds_psi} of {att} random mobility "
              f"matrices (seed 2026); {len(s.counter_psi)} counter-examples",
              len(s.counter_psi) == 0, "" if not s.counter_psi else
              "the bound v_ax* is reached only where cos psi = m . (M22 n* x n*)/|M22 n*|; "
              "when that zero is not on the stable arc of the optimal circle, psi != pi/2 "
              "(see docs/sweep.md, results/sweep/random/conjecture.md)")
    return outs


@item("closed_loop", "Transitions in closed loop: MPC from the observed orientation on perturbed A")
def _item_closed_loop(ctx):
    from .feedback import feedback_trials  # deferred: an item imports what it runs
    from .plotting.transition import plot_closed_loop  # deferred: see the module docstring
    from .transition import design_transition  # deferred: an item imports what it runs

    sw = ctx.chart("A").swimmer
    quick = ctx.quick
    res = design_transition(sw, Ma=0.015, cos_psi=0.01, to="faster", Ma_bounds=(0.0, 0.0333),
                            cos_psi_bounds=(-0.16, 0.16), N=12 if quick else 30)
    fbr = feedback_trials(res, sample=60.0 if quick else 20.0, trials=1 if quick else 10,
                          rel=0.03, deg=3.0, noise=0.0 if quick else 0.01,
                          delay=0.0 if quick else 10.0, seed=7,
                          symbolic=None if quick else "expand")
    (ctx.out / "transitions").mkdir(parents=True, exist_ok=True)
    path = ctx.path("transitions/closed_loop_A.png")
    plot_closed_loop(res, fbr, path)
    return [path]


@item("group", "Several swimmers, one field: joint maps, selective driving, steering (issue 20)")
def _item_group(ctx):
    """Joint maps of the two copies of A and of A, B and the three-bead cluster (physical
    data); in full mode also the opposite-direction driving of the A copies, their steering
    to +-2 and to +-20 body lengths (the issue's target) by the phase formulation against
    the baselines, the success of both controls under thermal noise, and the steering of
    the three swimmers to (+1, -2, 0) by the phase formulation (docs/group.md).
    Quick mode: small maps without the drift simulations."""
    from .group import (  # deferred: an item imports what it runs
        joint_map,
        load_group,
        selective_driving,
        simulate_group,
    )
    from .plotting.group import plot_joint_map, plot_steering  # deferred: see the module docstring

    out = ctx.path("group")
    out.mkdir(parents=True, exist_ok=True)
    outs, summary = [], {}
    for name in ("A_pair", "A_B_cluster"):
        g = load_group(name)
        s1 = float(g.sigma1_ref().max())
        n = (25, 17) if ctx.quick else (81, 61)
        gm = joint_map(g, np.linspace(0.02 * s1, 1.2 * s1, n[0]), np.linspace(-0.2, 0.2, n[1]),
                       drift=not ctx.quick)
        outs.append(ctx.path(f"group/joint_map_{name}.png"))
        plot_joint_map(gm, outs[-1])
        summary[name] = {"message": g.message, "still": gm.still,
                         "selective_points": {f"{g.labels[i]}+/{g.labels[j]}-":
                                              int(gm.selective[i, j].sum())
                                              for i in range(len(g)) for j in range(len(g))
                                              if i != j}}
    if not ctx.quick:
        from .group import noisy_robustness  # deferred: an item imports what it runs
        from .group_phase import steer_phases  # deferred: an item imports what it runs
        from .plotting.group import plot_noise_robustness  # deferred: see the module docstring

        g = load_group("A_pair")
        summary["A_pair"]["opposite"] = selective_driving(g, signs=(1, -1)).as_dict()
        noisy = []
        # xi = 6.8e4: A at the size of an ABF (docs/units.md) at 2 mT and 293 K
        for key, X, xis, trials in (("steer", 2.0, [np.inf, 6.8e4, 1e4, 1e3], 20),
                                    ("steer_20", 20.0, [np.inf, 6.8e4, 1e4], 10)):
            res = steer_phases(g, [X, -X])
            summary["A_pair"][key] = res.summary()
            sim = simulate_group(g, res.t, res.Ma, res.cos_psi, res.q0,
                                 t_eval=np.linspace(0, res.T, 400))
            outs.append(ctx.path(f"group/{key}_A_pair.png"))
            plot_steering(res, outs[-1], simulation=sim)
            noisy.append(noisy_robustness(g, res, xis, trials=trials))
            summary["A_pair"][key]["noise"] = noisy[-1].as_dict()
        outs.append(ctx.path("group/noise_A_pair.png"))
        plot_noise_robustness(noisy, outs[-1], labels=["+-2", "+-20"])
        g3 = load_group("A_B_cluster")  # the three swimmers (+1, -2, 0; tol 0.3)
        res = steer_phases(g3, [1.0, -2.0, 0.0], tol=0.3)
        summary["A_B_cluster"]["steer"] = res.summary()
        sim = simulate_group(g3, res.t, res.Ma, res.cos_psi, res.q0,
                             t_eval=np.linspace(0, res.T, 400))
        outs.append(ctx.path("group/steer_A_B_cluster.png"))
        plot_steering(res, outs[-1], simulation=sim)
    path = out / "summary.json"
    _atomic_write(path, json.dumps(jsonable(summary), indent=2) + "\n")
    outs.append(path)
    return outs

"""The explorer's page: Bokeh figures, data sources and Panel widgets, without behaviour.

Every piece the callbacks update is an attribute of :class:`Page`. Names that scripts and the
browser tests rely on: the regime diagram is the Bokeh figure named ``"regime-diagram"``
(its image source ``"regime-source"``); the point is chosen with the number inputs labelled
``Ma`` and ``cos psi`` and the button ``Show`` (the contract of ``symswim explore``); the answer
pane contains ``N equilibria, K stable``; one-line messages appear in the element with the CSS
class ``symswim-message``.
"""

from __future__ import annotations

import math

import panel as pn
from bokeh.models import ColumnDataSource, DataTable, LinearAxis, Range1d, Span, TableColumn
from bokeh.plotting import figure

from ..plotting.style import COLORS, REGIME_COLORS

__all__ = ["Page", "BASIN_COLORS", "TABLE_COLUMNS", "regime_colour", "legend_html",
           "table_columns"]

#: Columns of the equilibria table (physical ones are added when the swimmer has data).
TABLE_COLUMNS = ("#", "theta", "phi", "stable", "index", "eigenvalues", "v_ax", "pitch",
                 "radius")
_WIDTHS = {"#": 30, "stable": 70, "index": 45, "eigenvalues": 300}


def table_columns(names):
    """Bokeh table columns for ``names`` (in order).

    Examples
    --------
    >>> [(c.field, c.width) for c in table_columns(["#", "v_ax"])]
    [('#', 30), ('v_ax', 95)]
    """
    return [TableColumn(field=n, title=n, width=_WIDTHS.get(n, 95)) for n in names]

#: Basin colours (those of :mod:`symswim.plotting.dynamics`, repeated here so that the page
#: does not import matplotlib).
BASIN_COLORS = ["#2c7bb6", "#ff7f00", "#7b3294", "#a6611a", "#018571", "#e7298a"]

_TOOLS = "pan,wheel_zoom,box_zoom,reset,save"


def regime_colour(label: str) -> str:
    """Fill colour of a regime label ``"stable/total"`` (as in the matplotlib figures).

    Examples
    --------
    >>> regime_colour("2/4"), regime_colour("no such regime")
    ('#1a9641', '#cccccc')
    """
    return REGIME_COLORS.get(label, "#cccccc")


def legend_html(labels) -> str:
    """HTML legend of the regimes present and of the curves and marks on the diagram.

    Examples
    --------
    >>> html = legend_html(["1/4", "2/4"])
    >>> html.startswith('<div class="regime-legend"'), html.count('data-regime=')
    (True, 2)
    """
    items = [f'<span class="regime" data-regime="{lab}" style="display:inline-block;'
             f'margin-right:8px"><span style="display:inline-block;width:12px;height:12px;'
             f'border:1px solid #666;background:{regime_colour(lab)};vertical-align:middle">'
             f'</span> {lab}</span>' for lab in labels]
    marks = (f'<span style="color:{COLORS["fold"]}">&#9472;&#9472; fold</span> &nbsp; '
             f'<span style="color:{COLORS["hopf"]}">&#9476;&#9476; Hopf</span> &nbsp; '
             '<b>&times;</b> chosen point &nbsp; '
             f'<span style="color:{COLORS["highlight"]}">&#9733;</span> fastest stable '
             'driving &nbsp; <span style="color:#7b3294">&#9472;</span> transition path'
             '<br>chart shade, stability index: '
             + " ".join(f'<span style="background:{c};padding:0 4px">{k}</span>'
                        for k, c in enumerate(("#d7191c", "#fdae61", "#abd9e9", "#1a9641")))
             + ' (3 = stable)')
    return ('<div class="regime-legend" style="font-size:12px">regimes (stable/total): '
            + "".join(items) + "<br>" + marks + "</div>")


def _fig(name, title, x_label, y_label, *, width, height, tools=_TOOLS, **kw):
    f = figure(name=name, title=title, width=width, height=height, tools=tools,
               x_axis_label=x_label, y_axis_label=y_label, **kw)
    f.toolbar.logo = None
    return f


class Page:
    """Widgets, sources and figures of one session's page (see the module docstring).

    Parameters
    ----------
    swimmer_options : list of str
        Entries of the swimmer menu.
    swimmer_value : str
        The one selected first.

    Examples
    --------
    >>> page = Page(["A", "B"], "A")
    >>> page.swimmer_select.value, page.diagram.name, page.Ma.label, page.show.label
    ('A', 'regime-diagram', 'Ma', 'Show')
    """

    def __init__(self, swimmer_options: list, swimmer_value: str):
        self._build_swimmer_inputs(swimmer_options, swimmer_value)
        self._build_job_inputs()
        self._build_answers()
        self._build_diagram()
        self._build_chart()
        self._build_path()
        self._build_basin_portrait()
        self._build_transition()
        self._assemble()

    def _build_swimmer_inputs(self, swimmer_options: list, swimmer_value: str):
        """The swimmer, its magnetisation direction and the point (Ma, cos psi)."""
        self.swimmer_select = pn.widgets.Select(label="Swimmer", options=swimmer_options,
                                                value=swimmer_value, width=280)
        self.upload = pn.widgets.FileInput(accept=".toml", multiple=False, width=280,
                                           label="Upload a swimmer TOML")
        self.polar = pn.widgets.FloatSlider(label="magnetisation polar angle (deg)", start=0.0,
                                            end=180.0, step=0.5, value=90.0, width=280)
        self.azimuth = pn.widgets.FloatSlider(label="magnetisation azimuth (deg)",
                                              start=-180.0, end=180.0, step=0.5, value=0.0,
                                              width=280)
        self.swimmer_info = pn.pane.Markdown("", width=280, styles={"font-size": "12px"})
        # -- the point ---------------------------------------------------------------------
        self.Ma = pn.widgets.FloatInput(label="Ma", value=None, width=135,
                                        placeholder="e.g. 0.015")
        self.cos_psi = pn.widgets.FloatInput(label="cos psi", value=None, width=135,
                                             placeholder="e.g. 0.01")
        self.show = pn.widgets.Button(label="Show", color="primary", width=280)
        self.field = pn.widgets.TextInput(label="field magnitude B (physical units)",
                                          value="5mT", width=280, visible=False)

    def _build_job_inputs(self):
        """Buttons and options of the long computations, their progress."""
        self.basins = pn.widgets.Button(label="Basin portrait", width=280)
        self.n_basins = pn.widgets.IntInput(label="random orientations", value=200, start=1,
                                            width=135)
        self.driving = pn.widgets.Button(label="Fastest stable driving", width=280)
        self.psi_mode = pn.widgets.RadioButtonGroup(options=["cos psi = 0", "cos psi free"],
                                                    value="cos psi = 0", width=280)
        self.margin = pn.widgets.FloatInput(label="stability margin", value=0.0, width=135)
        self.transition = pn.widgets.Button(label="Optimal transition to the other branch",
                                            width=280)
        self.progress = pn.indicators.Progress(label="progress", value=0, max=100, width=280,
                                               active=False, visible=False)
        self.jobs = pn.pane.Markdown("", width=280, styles={"font-size": "12px"})

    def _build_answers(self):
        """The message line, the answer text and the equilibria table."""
        self.message = pn.pane.HTML("", width=900, margin=(0, 10))
        self.answer = pn.pane.Markdown("Click on the regime diagram, or type Ma and cos psi "
                                       "and press Show.", width=900)
        self.table_source = ColumnDataSource({c: [] for c in TABLE_COLUMNS},
                                             name="equilibria-table-source")
        self.table = DataTable(source=self.table_source, columns=table_columns(TABLE_COLUMNS),
                               width=900, height=250, index_position=None, selectable=True,
                               sortable=False, name="equilibria-table")
        self.basin_text = pn.pane.Markdown("", width=420)
        self.driving_text = pn.pane.Markdown("", width=420)
        self.transition_text = pn.pane.Markdown("", width=900)
        self.legend = pn.pane.HTML(legend_html([]), width=900)

    def _build_diagram(self):
        """The regime diagram over (Ma, cos psi) with fold and Hopf curves."""
        self.regime_source = ColumnDataSource(
            {"image": [], "x": [], "y": [], "dw": [], "dh": []}, name="regime-source")
        self.fold_source = ColumnDataSource({"xs": [], "ys": []}, name="fold-source")
        self.hopf_source = ColumnDataSource({"xs": [], "ys": []}, name="hopf-source")
        self.point_source = ColumnDataSource({"x": [], "y": []}, name="point-source")
        self.driving_source = ColumnDataSource({"x": [], "y": []}, name="driving-source")
        self.path_on_diagram = ColumnDataSource({"x": [], "y": []}, name="transition-on-diagram")
        d = _fig("regime-diagram", "Regime diagram", "Mason number Ma", "cos psi", width=560,
                 height=430, tools="tap,crosshair," + _TOOLS, x_range=Range1d(0, 1),
                 y_range=Range1d(-1, 1))
        d.image_rgba(image="image", x="x", y="y", dw="dw", dh="dh", source=self.regime_source)
        d.multi_line("xs", "ys", source=self.fold_source, line_color=COLORS["fold"],
                     line_width=1.5)
        d.multi_line("xs", "ys", source=self.hopf_source, line_color=COLORS["hopf"],
                     line_width=2, line_dash="dashed")
        d.line("x", "y", source=self.path_on_diagram, line_color="#7b3294", line_width=2)
        d.scatter("x", "y", source=self.driving_source, marker="star", size=18,
                  fill_color=COLORS["highlight"], line_color="black")
        d.scatter("x", "y", source=self.point_source, marker="x", size=16, line_width=3,
                  line_color="black")
        d.extra_x_ranges = {"frequency": Range1d(0, 1)}
        self.frequency_axis = LinearAxis(x_range_name="frequency", axis_label="field frequency",
                                         visible=False)
        d.add_layout(self.frequency_axis, "above")
        self.diagram = d

    def _build_chart(self):
        """Equilibria in the chart (theta, phi) over the stability index."""
        self.chart_fold = ColumnDataSource({"xs": [], "ys": []})
        self.chart_hopf = ColumnDataSource({"xs": [], "ys": []})
        self.eq_source = ColumnDataSource({"theta": [], "phi": [], "color": [], "label": [],
                                           "size": []}, name="equilibria-source")
        self.index_source = ColumnDataSource({"image": [], "x": [], "y": [], "dw": [], "dh": []},
                                             name="index-source")
        c = _fig("chart", "Equilibria in the chart (theta, phi); shade: stability index",
                 "theta", "phi", width=420, height=430, x_range=Range1d(-math.pi, math.pi),
                 y_range=Range1d(0, math.pi))
        c.image_rgba(image="image", x="x", y="y", dw="dw", dh="dh", source=self.index_source)
        c.multi_line("xs", "ys", source=self.chart_fold, line_color=COLORS["fold"],
                     line_width=1.2)
        c.multi_line("xs", "ys", source=self.chart_hopf, line_color=COLORS["hopf"],
                     line_width=1.5, line_dash="dashed")
        c.scatter("theta", "phi", source=self.eq_source, size="size", fill_color="color",
                  line_color="black")
        c.text("theta", "phi", text="label", source=self.eq_source, x_offset=8, y_offset=-4,
               text_font_size="11px")
        self.chart = c

    def _build_path(self):
        """Side and top views of the chosen equilibrium's path."""
        self.path_source = ColumnDataSource({"x": [], "y": [], "z": []}, name="path-source")
        side = _fig("path-side", "Path of the chosen equilibrium", "x", "z",
                    width=440, height=300, match_aspect=False)
        side.line("x", "z", source=self.path_source, line_width=2, color="#2c7bb6")
        top = _fig("path-top", "top view (along the rotation axis z)", "x", "y", width=300,
                   height=300, match_aspect=True)
        top.line("x", "y", source=self.path_source, line_width=2, color="#2c7bb6")
        self.path_side, self.path_top = side, top

    def _build_basin_portrait(self):
        """The basin portrait in the (q1, q2) plane."""
        self.basin_lines = ColumnDataSource({"xs": [], "ys": [], "color": []})
        self.basin_eqs = ColumnDataSource({"x": [], "y": [], "color": [], "line": [],
                                           "marker": []})
        b = _fig("basins", "Basin portrait: (q1, q2) of trajectories, by basin", "q1", "q2",
                 width=440, height=420, x_range=Range1d(-1.05, 1.05), y_range=Range1d(-1.05, 1.05))
        t = [2 * math.pi * k / 200 for k in range(201)]
        b.line([math.cos(a) for a in t], [math.sin(a) for a in t], color="#bbbbbb")
        b.multi_line("xs", "ys", source=self.basin_lines, line_color="color", line_alpha=0.6)
        b.scatter("x", "y", source=self.basin_eqs, marker="marker", size=14,
                  fill_color="color", line_color="line", line_width=2)
        self.basin_fig = b

    def _build_transition(self):
        """Ma(t), cos psi(t) and v_ax(t) of the optimal transition."""
        self.trans_control = ColumnDataSource({"t": [], "Ma": [], "cos_psi": []})
        self.trans_vax = ColumnDataSource({"t": [], "v_ax": []})
        ma = _fig("transition-Ma", "Optimal transition: Ma(t)", "t", "Ma", width=300,
                  height=240)
        ma.line("t", "Ma", source=self.trans_control, line_width=2)
        cp = _fig("transition-cos-psi", "cos psi(t)", "t", "cos psi", width=300, height=240,
                  x_range=ma.x_range)
        cp.line("t", "cos_psi", source=self.trans_control, line_width=2, color="#d7191c")
        va = _fig("transition-v-ax", "v_ax(t)", "t", "v_ax", width=300, height=240,
                  x_range=ma.x_range)
        va.line("t", "v_ax", source=self.trans_vax, line_width=2, color="#1a9641")
        # v_ax of the source (grey) and target (black) equilibria
        self.vax_spans = (Span(dimension="width", line_dash="dashed", line_color="#888888",
                               visible=False),
                          Span(dimension="width", line_dash="dashed", line_color="black",
                               visible=False))
        for sp in self.vax_spans:
            va.add_layout(sp)
        self.trans_figs = (ma, cp, va)

    def _assemble(self):
        """Lay the widgets and figures out: side bar and main column."""
        side_bar = pn.Column(
            pn.pane.Markdown("## symswim explore"),
            self.swimmer_select,
            self.upload,
            self.polar, self.azimuth, self.swimmer_info,
            pn.pane.Markdown("**Point**", margin=(0, 10)),
            pn.Row(self.Ma, self.cos_psi), self.show, self.field,
            pn.pane.Markdown("**Long computations** (run in the background)", margin=(0, 10)),
            self.n_basins, self.basins,
            self.psi_mode, self.margin, self.driving, self.transition,
            self.progress, self.jobs, width=310)
        main = pn.Column(
            self.message,
            pn.Row(pn.pane.Bokeh(self.diagram), pn.pane.Bokeh(self.chart)),
            self.legend,
            self.answer, pn.pane.Bokeh(self.table),
            pn.Row(pn.pane.Bokeh(self.path_side), pn.pane.Bokeh(self.path_top)),
            pn.Row(pn.Column(pn.pane.Bokeh(self.basin_fig), self.basin_text),
                   pn.Column(self.driving_text)),
            pn.Row(*(pn.pane.Bokeh(f) for f in self.trans_figs)),
            self.transition_text)
        self.root = pn.Row(side_bar, main)

    def set_message(self, text: str = "", *, error: bool = True):
        """Show one line (``error``: in red, with ``role="alert"``) or clear it."""
        if not text:
            self.message.object = ""
            return
        import html

        colour = "#b00020" if error else "#333333"
        role = ' role="alert"' if error else ""
        self.message.object = (f'<div class="symswim-message"{role} style="color:{colour};'
                               f'font-family:monospace">{html.escape(text)}</div>')

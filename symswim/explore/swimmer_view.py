"""The swimmer and its magnetisation: choosing, uploading and re-magnetising a swimmer, and
the regime diagram, exact curves and summary drawn for it.
"""

from __future__ import annotations

import math
import time

from ..errors import SymswimError
from ..swimmer import Swimmer, load_swimmer
from ..units import format_quantity
from .diagram import (
    FAST,
    UPLOAD,
    DiagramData,
    angles_of,
    cached_curves,
    cached_diagram,
    direction_of,
    swimmer_from_upload,
)
from .drawing import curves_xy, index_rgba, regime_rgba
from .layout import legend_html
from .session import Session, guarded, log

__all__ = ["SwimmerView"]


class SwimmerView(Session):
    """The swimmer, its magnetisation and its regime diagram (a part of
    :class:`~symswim.explore.callbacks.Explorer`)."""

    @guarded
    async def start(self):
        """First drawing (called once the page is attached to its document)."""
        await self.redraw()

    async def redraw(self):
        """Recompute and redraw the regime diagram and the chart's curves for the current
        swimmer, then the current point (if any)."""
        self._gen["diagram"] += 1
        gen = self._gen["diagram"]
        sw = self.swimmer
        t0 = time.perf_counter()
        log.info("redraw %d started", gen)
        try:
            data = await self._run(FAST, cached_diagram, sw, regimes_only=True)
        except Exception as exc:  # noqa: BLE001 - shown on the page, the server goes on
            self._error(exc)
            return
        if gen != self._gen["diagram"]:
            return
        self.data = data
        present = await self._locked(self._draw_diagram, data)
        self.page.legend.object = legend_html(present)
        self.timings["regimes"] = time.perf_counter() - t0
        log.info("redraw %d: regimes drawn at %.2f s", gen, self.timings["regimes"])
        self._info()
        if self.point is not None:
            await self.show_point(*self.point, quiet=True)
            if gen != self._gen["diagram"]:
                return
        if data.bounds is None:  # then the exact curves
            try:
                data = await self._run(FAST, cached_curves, data)
            except Exception as exc:  # noqa: BLE001
                self._error(exc)
                return
            if gen != self._gen["diagram"]:
                return
            self.data = data
            self._info()
            await self._locked(self._draw_curves, data)
        self.timings["diagram"] = time.perf_counter() - t0
        log.info("redraw %d: curves drawn at %.2f s", gen, self.timings["diagram"])

    def _draw_diagram(self, data: DiagramData):
        p = self.page
        d = data.diagram
        img, present = regime_rgba(d)
        hM = (d.Ma[-1] - d.Ma[0]) / (d.Ma.size - 1)
        hc = (d.cos_psi[-1] - d.cos_psi[0]) / (d.cos_psi.size - 1)
        p.regime_source.data = {"image": [img], "x": [d.Ma[0] - hM / 2],
                                "y": [d.cos_psi[0] - hc / 2],
                                "dw": [d.Ma[-1] - d.Ma[0] + hM],
                                "dh": [d.cos_psi[-1] - d.cos_psi[0] + hc]}
        xr, yr = p.diagram.x_range, p.diagram.y_range
        xr.start, xr.end = float(d.Ma[0]), float(d.Ma[-1])
        yr.start, yr.end = float(d.cos_psi[0]), float(d.cos_psi[-1])
        self._draw_curves(data)
        try:
            scaling = self._scaling()
        except SymswimError:
            scaling = None
        ax = p.frequency_axis
        ax.visible = scaling is not None
        if scaling is not None:
            fr = p.diagram.extra_x_ranges["frequency"]
            fr.start, fr.end = (float(scaling.angular_velocity(v)) / (2 * math.pi)
                                for v in (d.Ma[0], d.Ma[-1]))
            ax.axis_label = (f"field frequency [Hz] at B = "
                             f"{format_quantity(scaling.field, 'field')}")
        p.diagram.title.text = (f"Regime diagram of {data.swimmer.name} "
                                f"({d.Ma.size} x {d.cos_psi.size} grid, exact curves)")
        p.driving_source.data = {"x": [], "y": []}
        p.path_on_diagram.data = {"x": [], "y": []}
        return present

    def _draw_curves(self, data: DiagramData):
        """The fold and Hopf curves on the diagram and on the chart, and the chart's stability
        index (cleared while ``data.bounds`` is None, i.e. still being traced)."""
        p = self.page
        empty = {"xs": [], "ys": []}
        if data.bounds is None:
            for src in (p.fold_source, p.hopf_source, p.chart_fold, p.chart_hopf):
                src.data = dict(empty)
            p.index_source.data = {k: [] for k in p.index_source.data}
            return
        surf = data.surface
        if surf is not None:  # three copies 2 pi apart cover theta in [-pi, pi]
            th, ph = surf.theta[0], surf.phi[:, 0]
            ht, hp = th[1] - th[0], ph[1] - ph[0]
            img = index_rgba(surf)[:, :-1]  # the last column repeats the first, 2 pi on
            x0 = float(th[0] - ht / 2)
            p.index_source.data = {
                "image": [img] * 3, "x": [x0 - 2 * math.pi, x0, x0 + 2 * math.pi],
                "y": [float(ph[0] - hp / 2)] * 3, "dw": [float(th[-1] - th[0])] * 3,
                "dh": [float(ph[-1] - ph[0] + hp)] * 3}

        xs, ys = curves_xy(data.bounds.folds, chart_coords=False)
        p.fold_source.data = {"xs": xs, "ys": ys}
        xs, ys = curves_xy(data.bounds.hopfs, chart_coords=False)
        p.hopf_source.data = {"xs": xs, "ys": ys}
        xs, ys = curves_xy(data.bounds.folds, chart_coords=True)
        p.chart_fold.data = {"xs": xs, "ys": ys}
        xs, ys = curves_xy(data.bounds.hopfs, chart_coords=True)
        p.chart_hopf.data = {"xs": xs, "ys": ys}

    def _info(self):
        sw, data = self.swimmer, self.data
        m = ", ".join(f"{x:.4f}" for x in sw.magnetisation)
        lines = [f"**{sw.name}**: m = [{m}]"]
        if data is not None:
            inv = data.chart.invariants
            lines.append(f"sigma1 = {inv.sigma1:.5g}, sigma2 = {inv.sigma2:.5g}; regimes: "
                         + ", ".join(f"{k} ({v})" for k, v in data.diagram.regimes.items()))
            s = data.seconds
            if data.bounds is None:
                lines.append(f"regimes computed in {s['regimes']:.2f} s; tracing the curves...")
            else:
                lines.append(f"diagram computed in {s['total']:.2f} s (regimes "
                             f"{s['regimes']:.2f} s, curves {s['curves']:.2f} s)")
        phys = getattr(sw, "physical", None)
        if phys is not None:
            lines.append(f"physical data: l = {phys.length:.3g} m, |m| = {phys.moment:.3g} A m^2,"
                         f" eta = {phys.viscosity:.3g} Pa s")
        self.page.swimmer_info.object = "  \n".join(lines)

    async def set_swimmer(self, sw: Swimmer, *, reset_angles: bool = True):
        self.swimmer = sw
        self.eqs = self.chosen = None
        await self._locked(self._clear_results)
        p = self.page
        p.basin_text.object = p.driving_text.object = p.transition_text.object = ""
        self._set_physical_visibility()
        if reset_angles:
            self._quiet = True
            try:
                self.page.polar.value, self.page.azimuth.value = angles_of(sw.magnetisation)
            finally:
                self._quiet = False
        await self.redraw()

    def _clear_results(self):
        p = self.page
        for src in (p.basin_lines, p.basin_eqs, p.trans_control, p.trans_vax, p.path_source,
                    p.eq_source):
            src.data = {k: [] for k in src.data}
        for span in p.vax_spans:
            span.visible = False

    @guarded
    async def _on_swimmer(self, event):
        key = event.new
        try:
            sw = self.loaded.get(key) or load_swimmer(self.swimmers[key])
        except Exception as exc:  # noqa: BLE001
            self._error(exc)
            return
        note = self._notes.pop(key, "")
        self.page.set_message(note, error=False)
        await self.set_swimmer(sw)

    @guarded
    async def _on_upload(self, event):
        content = event.new
        if content is None:
            return
        filename = self.page.upload.filename or ""
        try:  # parsed in a worker thread: the event loop serves every session meanwhile
            sw = await self._run(UPLOAD, swimmer_from_upload, content, filename)
        except Exception as exc:  # noqa: BLE001
            self._error(exc)
            return
        key = self._add_swimmer(sw, filename=filename)
        self.page.swimmer_select.options = list(self.swimmers)
        self._notes[key] = f"loaded {filename}: swimmer {sw.name}"
        self.page.swimmer_select.value = key  # triggers _on_swimmer, which shows the note

    @guarded
    async def _on_angles(self, event):
        if self._quiet:
            return
        m = direction_of(self.page.polar.value, self.page.azimuth.value)
        try:
            sw = self.swimmer.with_magnetisation(m)
        except Exception as exc:  # noqa: BLE001
            self._error(exc)
            return
        await self.set_swimmer(sw, reset_angles=False)

    @guarded
    async def _on_field(self, event):
        try:
            self._scaling()
        except Exception as exc:  # noqa: BLE001
            self._error(exc)
            return
        self.page.set_message("")
        if self.data is not None:
            await self._locked(self._draw_diagram, self.data)
        if self.eqs is not None:
            await self._draw_equilibria()

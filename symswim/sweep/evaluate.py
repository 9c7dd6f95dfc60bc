"""One design evaluated: its shape (:func:`cluster_shape`, :func:`design_shape`), drag,
invariants, bound, magnetisation, driving, step-out, bistability and robustness
(:func:`evaluate_design`, a pure function of the design that never raises for a bad one).
"""

from __future__ import annotations

import errno
import math
import os
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import InputError
from ..hydro import drag_blocks, resistance
from ..invariants import invariants
from ..shapes import Beads, Helix, TriangleMesh, read_mesh
from ..swimmer import Swimmer
from . import analysis
from .analysis import (
    PROCESS_CACHE,
    bistable_at,
    bistable_share,
    drive,
    random_mobility,
    robustness_ratio,
    stepout_linearity,
    stepout_Ma,
)
from .conjecture import circle_analysis, conjecture_check, n_star
from .spec import SHAPE_FIELDS, canon
from .store import COLUMNS, DESIGN_COLUMNS

__all__ = ["cluster_shape", "design_shape", "evaluate_design", "evaluate_random",
           "ResourceFailure", "is_resource_error"]


#: ``errno`` values of an :class:`OSError` that says the machine, not the design, failed.
_RESOURCE_ERRNOS = {errno.ENOMEM, errno.ENOSPC, errno.EMFILE, errno.ENFILE, errno.EAGAIN,
                    errno.EDQUOT}


def is_resource_error(exc: BaseException) -> bool:
    """Whether ``exc`` says the machine ran out of something (memory, disk, file handles)
    rather than that the design is bad: such a failure is not a property of the design.

    Examples
    --------
    >>> import errno
    >>> is_resource_error(MemoryError()), is_resource_error(OSError(errno.ENOSPC, "full"))
    (True, True)
    >>> is_resource_error(RuntimeError(".../casadi/core/x.cpp: std::bad_alloc"))   # C++
    True
    >>> is_resource_error(ValueError("overlapping beads"))
    False
    """
    if isinstance(exc, OSError):
        return exc.errno in _RESOURCE_ERRNOS
    return isinstance(exc, MemoryError) or (isinstance(exc, RuntimeError)
                                            and "bad_alloc" in str(exc))


class ResourceFailure(RuntimeError):
    """A design failed for lack of resources (:func:`is_resource_error`): raised by
    :func:`evaluate_design` instead of a row, so that the failure is never stored as the
    design's result and a re-run retries it.

    Examples
    --------
    >>> str(ResourceFailure("d1", MemoryError()))
    'design d1: MemoryError (not stored; a re-run retries it)'
    """

    def __init__(self, design_id: str, exc: BaseException):
        self.design_id = design_id
        self.reason = f"{type(exc).__name__}{': ' + str(exc) if str(exc) else ''}"[:200]
        super().__init__(f"design {design_id}: {self.reason} (not stored; a re-run retries it)")


def cluster_shape(beads: int, angle_deg: float, dihedral_deg: float = 180.0,
                  radius: float = 1.0):
    """A chain of ``beads`` touching equal spheres: every vertex angle (between the bonds to
    the two neighbours) is ``angle_deg``, every dihedral angle ``dihedral_deg`` (180: planar
    zig-zag; three beads give :meth:`~symswim.shapes.Beads.three_bead`). Overlapping beads are
    an :class:`InputError` (from :class:`~symswim.shapes.Beads`).

    Examples
    --------
    >>> chain = cluster_shape(4, 90.0, 90.0)
    >>> len(chain.centres), chain.radii
    (4, (1.0, 1.0, 1.0, 1.0))
    >>> c = np.array(chain.centres)
    >>> np.round(np.linalg.norm(np.diff(c, axis=0), axis=1), 12).tolist()  # touching
    [2.0, 2.0, 2.0]
    """
    if beads == 3:
        return Beads.three_bead(angle_deg, radius)
    d = 2 * radius
    th = math.radians(angle_deg)
    tau = math.radians(dihedral_deg)
    pts = [np.zeros(3), np.array([d, 0.0, 0.0])]
    if beads > 2:
        pts.append(pts[1] + d * np.array([-math.cos(th), math.sin(th), 0.0]))
    for _ in range(3, beads):  # natural extension reference frame (NeRF)
        a, b, c = pts[-3], pts[-2], pts[-1]
        bc = (c - b) / np.linalg.norm(c - b)
        n = np.cross(b - a, bc)
        n /= np.linalg.norm(n)
        mvec = np.cross(n, bc)
        local = np.array([-d * math.cos(th), d * math.sin(th) * math.cos(tau),
                          d * math.sin(th) * math.sin(tau)])
        pts.append(c + local[0] * bc + local[1] * mvec + local[2] * n)
    P = np.array(pts)
    return Beads(P - P.mean(axis=0), [radius] * beads)


def design_shape(design: Mapping):
    """The :mod:`symswim.shapes` object of a design.

    Examples
    --------
    >>> from symswim.sweep import expand, parse_spec
    >>> d = expand(parse_spec({"clusters": {"angle_deg": [120]}}))[0]
    >>> type(design_shape(d)).__name__, len(design_shape(d).centres)
    ('Beads', 3)
    """
    fam = design["family"]
    if fam == "helix":
        return Helix(design["helix_radius"], design["pitch"], design["arc_length"],
                     design["section_radius"])
    if fam == "cluster":
        return cluster_shape(int(design["beads"]), design["angle_deg"], design["dihedral_deg"],
                             design["bead_radius"])
    if fam == "mesh":
        mesh = read_mesh(design["mesh"])
        s = design["mesh_scale"]
        return mesh if s == 1.0 else TriangleMesh(mesh.vertices * s, mesh.faces, name=mesh.name)
    raise InputError(f"no shape for family {fam!r}")


def _panels_for(shape, panels):
    """``panels`` raised so that the coarse level of a slender helix differs from the fine one
    (the helix surface has at least 6 panels around; the coarse level needs 8 on the fine),
    and in proportion to the bead count for chains of more than three beads."""
    if isinstance(shape, Helix):
        n_min = shape.surface(2 * math.pi * shape.section_radius / 7.5).n_panels
        return max(int(panels), int(n_min))
    if isinstance(shape, Beads) and len(shape.radii) > 3:  # the same panels per bead as 3
        return int(math.ceil(panels * len(shape.radii) / 3))
    return int(panels)


def _drag(design):
    key = ("drag",) + tuple(canon(design.get(k)) for k in SHAPE_FIELDS) + (design["panels"],)

    def build():
        shape = design_shape(design)
        return resistance(shape, panels=_panels_for(shape, design["panels"]))
    return PROCESS_CACHE.get(key, build)


def _candidates(sw, cc):
    """Magnetisations to try for mode 'optimal' (section 3.8's circle ``m ⟂ n*``): the one of
    :func:`conjecture_check` (the magnetisation reaching ``v_ax*`` stably or neutrally with the
    smallest ``|cos psi|``), then the four points of the circle with the largest margin of
    their optimal equilibrium (when nothing reaches the bound, these give the best stable
    speed below it)."""
    c = circle_analysis(sw.M12, sw.M22)
    order = np.argsort(-c["margin"])[:4]
    ms = [np.asarray(cc.magnetisation, float)] if cc.attained else []
    return ms + [c["m"][i] for i in order]


def evaluate_design(design: Mapping[str, Any]) -> dict:
    """Every recorded quantity of one design (a row of the Parquet store; :data:`COLUMNS`).

    Never raises for a bad design: the exception's one-line text goes to ``error`` and the
    quantities not reached stay ``None``. A failure for lack of resources (a ``MemoryError``,
    a full disk: :func:`is_resource_error`) is no property of the design: it raises
    :class:`ResourceFailure` instead of returning a row.

    Examples
    --------
    >>> from symswim.sweep import expand, parse_spec
    >>> row = evaluate_design(expand(parse_spec({"random": {"count": 1, "seed": 0}}))[0])
    >>> row["family"], row["error"], set(row) == set(COLUMNS)
    ('random', '', True)
    >>> bad = evaluate_design(expand(parse_spec({"clusters": {"angle_deg": [40]}}))[0])
    >>> bad["error"].split(":")[0], bad["v_ax_best"]   # overlapping beads: recorded, not raised
    ('InputError', None)
    """
    t0 = time.perf_counter()
    row = dict.fromkeys(COLUMNS)
    row.update({k: design.get(k) for k in DESIGN_COLUMNS})
    row["error"] = ""
    row["worker"] = f"{os.uname().nodename}:{os.getpid()}"
    try:
        if design["family"] == "random":
            row.update(evaluate_random(design))
        else:
            row.update(_evaluate_shape(design))
    except Exception as exc:  # a failing design records its error; the sweep goes on
        if is_resource_error(exc):
            raise ResourceFailure(str(design.get("design_id")), exc) from None
        msg = " ".join(str(exc).split()) or type(exc).__name__
        row["error"] = f"{type(exc).__name__}: {msg}"[:500]
    row["seconds"] = time.perf_counter() - t0
    return row


def _drag_row(res) -> dict:
    """The drag solve's entries of a row; a one-line error if it failed."""
    out = {"drag_seconds": float(res.stats["seconds"]),
           "hydro_panels": int(res.levels[-1]["n_panels"]),
           "drag_error": float(res.error_estimate),
           "drag": np.asarray(res.D, float).reshape(-1).tolist(), "volume": float(res.volume)}
    if not res.success:
        raise InputError(f"drag solve: {res.message}")
    return out


def _magnetisations(base, design, out) -> list:
    """The candidate magnetisations of a design (mode 'optimal': section 3.8's circle, and
    the conjecture's entries of the row go to ``out``; else the given one)."""
    if design["m_mode"] != "optimal":
        return [np.asarray(design["m_given"], float)]
    cc = conjecture_check(base.M12, base.M22, linearity=False)
    out.update(bound_v_ax=cc.v_star, Ma_star=cc.Ma_star, cos_psi_amplitude=cc.cos_psi_amplitude,
               min_abs_cos_psi=cc.min_abs_cos_psi, attained=cc.attained,
               stable_arc=cc.stable_arc)
    return _candidates(base, cc)


def _better(dr, old) -> bool:
    """Larger ``|v_ax|``; within 1e-7 relative, the smaller ``|cos psi|``."""
    a, b = abs(dr.best.v_ax), abs(old.best.v_ax)
    if abs(a - b) <= 1e-7 * max(a, b):
        return abs(dr.best.cos_psi) < abs(old.best.cos_psi)
    return a > b


def _fastest(base, ms, design, bound):
    """``(swimmer, chart, driving)`` of the candidate magnetisation with the fastest stable
    driving, or ``None``. The candidates come smallest ``|cos psi|`` first; none can beat the
    bound ``f(n*)``, so the search stops at it."""
    best = None
    for m in ms:
        sw = base.with_magnetisation(m)
        ch = analysis.design_chart(sw)
        dr = drive(ch, design)
        if dr.success and (best is None or _better(dr, best[2])):
            best = (sw, ch, dr)
        if best is not None and abs(best[2].best.v_ax) >= bound * (1 - 1e-7):
            break
    return best


def _recorded(sw, ch, o, design, out) -> None:
    """The entries of a row measured at the optimum ``o`` (bistability, step-out, shares,
    linearity, robustness), as the design's ``rec_*`` options ask."""
    sign = 1.0 if o.v_ax >= 0 else -1.0
    rec = {k[4:]: v for k, v in design.items() if k.startswith("rec_")}
    out["bistable"], out["other_stable"], out["other_v_ax_ratio"] = bistable_at(ch, o)
    if rec.get("stepout", True):
        out["Ma_stepout"] = stepout_Ma(ch, o.cos_psi)
    if rec.get("bistable_share", True):
        out["bistable_share"], out["stable_share"] = bistable_share(
            ch, rec.get("share_grid", [16, 17]))
    if rec.get("linearity", True) and design["m_mode"] == "optimal":
        (out["Ma_stepout_pi2"], out["linear_dev"], out["linear_gaps"],
         out["linear_dev_bistable"]) = stepout_linearity(ch, sign)
    if rec.get("robustness_deg", 0.0) > 0:
        out["robust_ratio"] = robustness_ratio(sw, o, rec["robustness_deg"],
                                              rec.get("robustness_samples", 6), sign, design)


def _evaluate_shape(design):
    t = time.perf_counter()
    res = _drag(design)
    out = _drag_row(res)
    base = Swimmer.from_drag(res.D11, res.D12, res.D22, [1.0, 0.0, 0.0], name="design")
    S = base.M22 @ base.M12
    ns, out["bound_v_ax"] = n_star(0.5 * (S + S.T), base.M22)
    out["n_star"] = ns.tolist()
    t_opt = time.perf_counter()
    ms = _magnetisations(base, design, out)
    best = _fastest(base, ms, design, out["bound_v_ax"])
    out["optimise_seconds"] = time.perf_counter() - t_opt
    sw, ch, dr = best if best is not None else (base.with_magnetisation(ms[0]), None, None)
    inv = invariants(sw)
    out.update(magnetisation=np.asarray(sw.magnetisation, float).tolist(), sigma1=inv.sigma1,
               sigma2=inv.sigma2, c01=inv.c01, c02=inv.c02, c11=inv.c11, c12=inv.c12,
               theta0=inv.theta0)
    if best is None:
        raise InputError("no stable relative equilibrium with the margin for any candidate "
                         "magnetisation")
    o = dr.best
    out.update(v_ax_best=float(o.v_ax), Ma_best=float(o.Ma), cos_psi_best=float(o.cos_psi),
               margin_achieved=float(o.margin_achieved),
               speed_ratio=abs(o.v_ax) / out["bound_v_ax"] if out["bound_v_ax"] > 0 else None)
    _recorded(sw, ch, o, design, out)
    out["design_seconds"] = time.perf_counter() - t
    return out

def evaluate_random(design):
    M11, M12, M22 = random_mobility(design["random_seed"], design["random_index"])
    D11, D12, D22 = drag_blocks(M11, M12, M22)
    out = {"drag": np.block([[D11, D12], [D12.T, D22]]).reshape(-1).tolist()}
    r = conjecture_check(M12, M22)
    out.update(bound_v_ax=r.v_star, Ma_star=r.Ma_star, cos_psi_amplitude=r.cos_psi_amplitude,
               attained=r.attained, min_abs_cos_psi=r.min_abs_cos_psi,
               stable_arc=r.stable_arc, Ma_stepout_pi2=r.Ma_stepout, linear_dev=r.linear_dev,
               linear_gaps=r.linear_gaps, linear_dev_bistable=r.linear_dev_bistable,
               magnetisation=r.magnetisation or None)
    return out

"""Design sweeps at scale: shapes x magnetisations x drivings, evaluated on Dask.

A sweep is described by a TOML specification (:func:`load_spec`); it expands into a list of
*designs* (:func:`expand`), small JSON-able dictionaries whose ``design_id`` is a hash of their
parameters (stable across runs and machines). Each design is evaluated by
:func:`evaluate_design`, a pure function of the design: the drag matrix from the geometry
(:func:`symswim.hydro.resistance`, with its Richardson error estimate), the invariants, the
section-3.8 bound and optimal magnetisation (the closed-form construction of
:func:`symswim.optimise.optimal_magnetisation`, batched over the circle in
:func:`conjecture_check`), the fastest stable driving with a margin
(:func:`symswim.optimise.optimal_driving`), the step-out Mason number at the optimum's
``cos psi``, bistability at the optimum and the share of the regime diagram that is bistable
(:func:`symswim.equilibria.solve_batch`), optionally the robustness to a fabrication error of
the magnetisation. A design that fails returns a row with its error string; it never stops
the sweep.

:func:`run_sweep` sends chunks of designs to a ``dask.distributed`` cluster (a
:class:`~distributed.LocalCluster` of single-threaded worker processes by default, or an
existing scheduler), and writes each completed chunk as one Parquet file (pyarrow, written to a
temporary file in the output folder and renamed: a file is either complete or absent). Running
the same specification on the same folder again resumes: designs whose ``design_id`` is already
in a chunk file are skipped. Tasks carry only the design dictionaries. The CasADi Functions of
the chart and the Ipopt driving solver are built once per worker process, with the swimmer's
numbers (the invariants of ``M22 [m]x`` and ``Ch = M12 M22^-1``, 38 numbers computed with
numpy) as a CasADi parameter (:class:`symswim.chart.ParametricChart`,
:func:`symswim.optimise.parametric_driving_solver`; module state of the worker, created lazily
or by the :class:`WarmUp` plugin, never pickled): a design builds no CasADi graph. The drag
solve of a shape is cached per process (:data:`_CACHE`), so the magnetisations of one shape
(``grid`` and ``list`` modes, chunked together) share it.

The family ``random`` (a ``[random]`` table with ``count`` and ``seed``) draws random mobility
matrices instead of shapes: the test of the paper's conjecture (section 6) that with the optimal
magnetisation the optimal ``psi`` is ``pi/2`` and ``v_ax`` grows linearly in ``Ma`` up to
step-out (:func:`conjecture_check`; derivation in ``docs/sweep.md``).

Units: the paper's non-dimensional scaling with the shape's length unit and ``eta = 1`` (as
``symswim hydro``): speeds in ``m B / (eta l^2)``, Mason numbers in ``m B / (eta l^3)``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InputError
from .tomlio import tomllib  # tomli on Python 3.10

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "SweepSpec", "SweepResult", "ConjectureCheck", "COLUMNS", "load_spec", "parse_spec",
    "expand", "design_id", "evaluate_design", "run_chunk", "run_sweep", "read_results",
    "done_ids", "conjecture_check", "random_mobility", "stepout_Ma", "fibonacci_sphere",
    "n_star", "cluster_shape", "design_shape", "verify_counterexample",
    "ConjectureSummary", "conjecture_summary", "affine_linearity", "warm_up", "WarmUp",
    "pending",
]

#: Version of the evaluation: part of every design_id (bump when the meaning of a row changes).
#: The ``random`` family keeps 2 (its rows are versioned by :data:`CONJECTURE_VERSION`).
EVAL_VERSION = 2

#: Version of the evaluation of shape designs (helix, cluster, mesh): 3 since their ``n*`` is
#: :func:`symswim.bound.speed_bound` (all stationary points; version 2 used a grid and a
#: pattern search that can miss narrow peaks) and ``bistable`` is decided just below the
#: optimum (:func:`_bistable_at`); 4 with ``other_v_ax_ratio``.
SHAPE_EVAL_VERSION = 4

#: Version of the conjecture test of the ``random`` family (part of those design ids).
CONJECTURE_VERSION = 2

_TOP_KEYS = {"name", "chunk_size", "helix", "clusters", "meshes", "random", "magnetisation",
             "driving", "record", "hydro"}
_HELIX_KEYS = {"pitch", "helix_radius", "arc_length", "section_radius", "volume",
               "axial_length"}
_CLUSTER_KEYS = {"angle_deg", "beads", "dihedral_deg", "bead_radius"}
_MESH_KEYS = {"files", "scale"}
_RANDOM_KEYS = {"count", "seed"}
_MAG_KEYS = {"mode", "n", "directions"}
_DRIVING_KEYS = {"margin", "psi"}
_RECORD_KEYS = {"stepout", "bistable_share", "share_grid", "robustness_deg",
                "robustness_samples", "linearity"}
_HYDRO_KEYS = {"panels"}


# -------------------------------------------------------------------------------------------
# the specification
# -------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification (see ``docs/sweep.md`` and ``problems/sweeps/``).

    Attributes
    ----------
    name : str
    chunk_size : int
        Designs per task (and per Parquet file).
    helix, clusters, meshes, random : mapping or None
        The families (validated lists; ``None`` when absent).
    magnetisation : mapping
        ``mode`` (``"optimal"``, ``"grid"``, ``"list"``) and ``directions`` (unit vectors for
        grid and list).
    driving : mapping
        ``margin`` (>= 0, units ``1/t_c``) and ``psi`` (``"free"`` or ``"pi/2"``).
    record : mapping
        ``stepout``, ``bistable_share``, ``share_grid`` (n_Ma, n_cos_psi), ``robustness_deg``
        (0: off), ``robustness_samples``, ``linearity``.
    hydro : mapping
        ``panels``: target panels of the finer of the two drag solves (raised automatically
        for slender shapes that need more to resolve two levels).

    Examples
    --------
    >>> spec = parse_spec({"name": "demo", "random": {"count": 3, "seed": 1}})
    >>> spec.name, spec.chunk_size, spec.magnetisation["mode"], spec.driving
    ('demo', 4, 'optimal', {'margin': 0.0, 'psi': 'free'})
    """

    name: str
    chunk_size: int
    helix: Mapping | None
    clusters: Mapping | None
    meshes: Mapping | None
    random: Mapping | None
    magnetisation: Mapping
    driving: Mapping
    record: Mapping
    hydro: Mapping


def _fail(where, msg):
    raise InputError(f"{where}: {msg}")


def _table(data, key, allowed, where):
    t = data.get(key)
    if t is None:
        return None
    if not isinstance(t, Mapping):
        _fail(where, f"[{key}] must be a table")
    extra = sorted(set(t) - allowed)
    if extra:
        _fail(where, f"unknown key {extra[0]!r} in [{key}] (allowed: "
                     f"{', '.join(sorted(allowed))})")
    return t


def _number(v, what, where, *, positive=False, nonneg=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        _fail(where, f"{what} must be a finite number, got {v!r}")
    if positive and not v > 0:
        _fail(where, f"{what} must be positive, got {v!r}")
    if nonneg and not v >= 0:
        _fail(where, f"{what} must be >= 0, got {v!r}")
    return float(v)


def _int(v, what, where, *, lowest=1):
    if isinstance(v, bool) or not isinstance(v, int) or v < lowest:
        _fail(where, f"{what} must be an integer >= {lowest}, got {v!r}")
    return int(v)


def _numbers(t, key, where, *, positive=True, required=True):
    if key not in t:
        if required:
            _fail(where, f"{key!r} is missing")
        return None
    v = t[key]
    if not isinstance(v, list):
        v = [v]
    if not v:
        _fail(where, f"{key!r} must be a non-empty list")
    return [_number(x, f"every entry of {key!r}", where, positive=positive) for x in v]


def _unit(v, what, where):
    if not (isinstance(v, list) and len(v) == 3):
        _fail(where, f"{what} must be a list of 3 numbers, got {v!r}")
    x = np.array([_number(c, what, where) for c in v])
    n = float(np.linalg.norm(x))
    if not n > 0:
        _fail(where, f"{what} must not be zero")
    return (x / n).tolist()


def fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` nearly uniform unit vectors (Fibonacci lattice), shape ``(n, 3)``.

    Examples
    --------
    >>> v = fibonacci_sphere(50)
    >>> v.shape, bool(np.allclose(np.linalg.norm(v, axis=1), 1.0))
    ((50, 3), True)
    >>> bool(abs(v.mean(axis=0)).max() < 0.02)  # nearly uniform: centred
    True
    """
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    r = np.sqrt(np.maximum(0.0, 1 - z * z))
    t = math.pi * (1 + 5**0.5) * k
    return np.stack([r * np.cos(t), r * np.sin(t), z], -1)


def _parse_helix(data, where):
    h = _table(data, "helix", _HELIX_KEYS, where)
    if h is None:
        return None
    w = where + " [helix]"
    fixed = [k for k in ("arc_length", "volume", "axial_length") if k in h]
    if len(fixed) != 1:
        _fail(w, "give exactly one of arc_length (a list), volume or axial_length "
                 f"(got {', '.join(fixed) or 'none'})")
    helix = {"pitch": _numbers(h, "pitch", w), "helix_radius": _numbers(h, "helix_radius", w),
             "section_radius": _numbers(h, "section_radius", w),
             "arc_length": _numbers(h, "arc_length", w, required=False),
             "volume": None, "axial_length": None}
    for k in ("volume", "axial_length"):
        if k in h:
            helix[k] = _number(h[k], k, w, positive=True)
    return helix


def _parse_clusters(data, where):
    c = _table(data, "clusters", _CLUSTER_KEYS, where)
    if c is None:
        return None
    w = where + " [clusters]"
    ang = _numbers(c, "angle_deg", w)
    if any(not 0 < a <= 180 for a in ang):
        _fail(w, "every angle_deg must be in (0, 180]")
    beads = c.get("beads", [3])
    beads = beads if isinstance(beads, list) else [beads]
    if not beads:
        _fail(w, "'beads' must be a non-empty list")
    beads = [_int(b, "every entry of 'beads'", w, lowest=2) for b in beads]
    dih = _numbers(c, "dihedral_deg", w, positive=False, required=False) or [180.0]
    return {"angle_deg": ang, "beads": beads, "dihedral_deg": dih,
            "bead_radius": _number(c.get("bead_radius", 1.0), "bead_radius", w, positive=True)}


def _parse_meshes(data, where, base):
    m = _table(data, "meshes", _MESH_KEYS, where)
    if m is None:
        return None
    w = where + " [meshes]"
    files = m.get("files")
    if not (isinstance(files, list) and files and all(isinstance(f, str) for f in files)):
        _fail(w, "'files' must be a non-empty list of paths")
    paths, digests = [], []
    for f in files:
        p = Path(f) if base is None or Path(f).is_absolute() else base / f
        if not p.is_file():
            _fail(w, f"mesh file not found: {f}")
        paths.append(str(p.resolve()))
        digests.append(hashlib.sha1(p.read_bytes()).hexdigest()[:12])
    return {"files": paths, "digests": digests,
            "scale": _number(m.get("scale", 1.0), "scale", w, positive=True)}


def _parse_random(data, where):
    r = _table(data, "random", _RANDOM_KEYS, where)
    if r is None:
        return None
    w = where + " [random]"
    return {"count": _int(r.get("count", 0), "count", w),
            "seed": _int(r.get("seed", 0), "seed", w, lowest=0)}


def _parse_magnetisation(data, where, has_random):
    mg = _table(data, "magnetisation", _MAG_KEYS, where) or {"mode": "optimal"}
    w = where + " [magnetisation]"
    mode = mg.get("mode", "optimal")
    if mode not in ("optimal", "grid", "list"):
        _fail(w, f"mode must be 'optimal', 'grid' or 'list', got {mode!r}")
    dirs = None
    if mode == "grid":
        dirs = fibonacci_sphere(_int(mg.get("n", 0), "n (the grid size)", w)).tolist()
    elif mode == "list":
        d = mg.get("directions")
        if not (isinstance(d, list) and d):
            _fail(w, "mode 'list' needs 'directions', a non-empty list of [x, y, z]")
        dirs = [_unit(x, "every direction", w) for x in d]
    if mode != "grid" and "n" in mg:
        _fail(w, "'n' belongs to mode 'grid'")
    if mode != "list" and "directions" in mg:
        _fail(w, "'directions' belongs to mode 'list'")
    if has_random and mode != "optimal":
        _fail(w, "the [random] family uses the optimal magnetisation (mode = 'optimal')")
    return {"mode": mode, "directions": dirs}


def _parse_driving(data, where):
    dr = _table(data, "driving", _DRIVING_KEYS, where) or {}
    w = where + " [driving]"
    margin = _number(dr.get("margin", 0.0), "margin", w, nonneg=True)
    psi = dr.get("psi", "free")
    if psi not in ("free", "pi/2"):
        _fail(w, f"psi must be 'free' or 'pi/2', got {psi!r}")
    return {"margin": margin, "psi": psi}


def _parse_record(data, where):
    rc = _table(data, "record", _RECORD_KEYS, where) or {}
    w = where + " [record]"
    for k in ("stepout", "bistable_share", "linearity"):
        if k in rc and not isinstance(rc[k], bool):
            _fail(w, f"{k} must be true or false")
    grid = rc.get("share_grid", [16, 17])
    if not (isinstance(grid, list) and len(grid) == 2):
        _fail(w, "share_grid must be [n_Ma, n_cos_psi]")
    grid = [_int(g, "share_grid entries", w, lowest=2) for g in grid]
    return {"stepout": rc.get("stepout", True), "bistable_share": rc.get("bistable_share", True),
            "share_grid": grid, "linearity": rc.get("linearity", True),
            "robustness_deg": _number(rc.get("robustness_deg", 0.0), "robustness_deg", w,
                                      nonneg=True),
            "robustness_samples": _int(rc.get("robustness_samples", 6),
                                       "robustness_samples", w)}


def parse_spec(data: Mapping[str, Any], *, where: str = "sweep spec",
               base: Path | None = None) -> SweepSpec:
    """Validate a specification mapping (the parsed TOML); errors are one-line
    :class:`~symswim.errors.InputError`. ``base`` resolves relative mesh paths. The tables
    are checked in the order of the file format (``docs/sweep.md``), one step each.

    Examples
    --------
    >>> spec = parse_spec({"clusters": {"angle_deg": [90, 120]}, "driving": {"psi": "pi/2"}})
    >>> spec.clusters["angle_deg"], spec.clusters["beads"], spec.driving["psi"]
    ([90.0, 120.0], [3], 'pi/2')
    >>> parse_spec({"name": "nothing"})
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: sweep spec: no family: give [helix], [clusters], [meshes] or [random]
    """
    if not isinstance(data, Mapping):
        _fail(where, "the specification must be a table")
    extra = sorted(set(data) - _TOP_KEYS)
    if extra:
        _fail(where, f"unknown key {extra[0]!r} (allowed: {', '.join(sorted(_TOP_KEYS))})")
    name = data.get("name", "sweep")
    if not isinstance(name, str):
        _fail(where, "name must be a string")
    chunk = _int(data.get("chunk_size", 4), "chunk_size", where)
    helix, clusters = _parse_helix(data, where), _parse_clusters(data, where)
    meshes, rnd = _parse_meshes(data, where, base), _parse_random(data, where)
    if not any(x is not None for x in (helix, clusters, meshes, rnd)):
        _fail(where, "no family: give [helix], [clusters], [meshes] or [random]")
    magnetisation = _parse_magnetisation(data, where, rnd is not None)
    driving, record = _parse_driving(data, where), _parse_record(data, where)
    hy = _table(data, "hydro", _HYDRO_KEYS, where) or {}
    hydro = {"panels": _int(hy.get("panels", 300), "panels", where + " [hydro]", lowest=16)}
    return SweepSpec(name=name, chunk_size=chunk, helix=helix, clusters=clusters, meshes=meshes,
                     random=rnd, magnetisation=magnetisation, driving=driving, record=record,
                     hydro=hydro)


def load_spec(path) -> SweepSpec:
    """Read and validate a TOML specification (one-line :class:`InputError` on any problem).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = pathlib.Path(d, "s.toml")
    ...     _ = f.write_text('name = "rnd"\\n[random]\\ncount = 2\\n', encoding="utf-8")
    ...     load_spec(f).random
    {'count': 2, 'seed': 0}
    >>> load_spec("no/such/spec.toml")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: sweep spec not found: no/such/spec.toml
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"sweep spec not found: {path}") from None
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    return parse_spec(data, where=str(path), base=p.parent)


# -------------------------------------------------------------------------------------------
# designs
# -------------------------------------------------------------------------------------------
def _canon(v):
    if isinstance(v, float):
        return float(f"{v:.12g}")
    if isinstance(v, (list, tuple)):
        return [_canon(x) for x in v]
    if isinstance(v, dict):
        return {k: _canon(x) for k, x in sorted(v.items())}
    return v


def design_id(design: Mapping[str, Any]) -> str:
    """Stable id of a design: SHA-1 of the canonical JSON of its parameters (floats to 12
    significant digits, keys sorted, ``design_id`` itself and the mesh path excluded; a mesh
    enters by the digest of its file), first 16 hex digits.

    Examples
    --------
    >>> d = {"family": "random", "random_seed": 0, "random_index": 1}
    >>> len(design_id(d)), design_id(d) == design_id(dict(d, design_id="ignored"))
    (16, True)
    >>> design_id(d) == design_id(dict(d, random_index=2))
    False
    """
    d = {k: v for k, v in design.items() if k not in ("design_id", "mesh")}
    d["eval_version"] = EVAL_VERSION if d.get("family") == "random" else SHAPE_EVAL_VERSION
    text = json.dumps(_canon(d), sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


_SHAPE_FIELDS = ("pitch", "helix_radius", "arc_length", "section_radius", "angle_deg", "beads",
                 "dihedral_deg", "bead_radius", "mesh", "mesh_digest", "mesh_scale",
                 "random_seed", "random_index", "conjecture_version")


def _helix_arc_length(P, R, a, h):
    if h["volume"] is not None:
        return (h["volume"] - 4 / 3 * math.pi * a**3) / (math.pi * a * a)
    if h["axial_length"] is not None:
        return h["axial_length"] * math.sqrt((2 * math.pi * R) ** 2 + P * P) / abs(P)
    raise AssertionError


def expand(spec: SweepSpec) -> list[dict]:
    """The designs of ``spec`` in a deterministic order (shape-major: the magnetisations of one
    shape are consecutive, so they share a chunk and its cached drag solve).

    Examples
    --------
    >>> spec = parse_spec({"clusters": {"angle_deg": [90, 120]},
    ...                    "magnetisation": {"mode": "grid", "n": 2}})
    >>> designs = expand(spec)
    >>> [(d["family"], d["angle_deg"], d["m_index"]) for d in designs]
    [('cluster', 90.0, 0), ('cluster', 90.0, 1), ('cluster', 120.0, 0), ('cluster', 120.0, 1)]
    >>> all(d["design_id"] == design_id(d) for d in designs)
    True
    """
    shapes = []
    if spec.helix is not None:
        h = spec.helix
        Ls = h["arc_length"] or [None]
        for P in h["pitch"]:
            for R in h["helix_radius"]:
                for L in Ls:
                    for a in h["section_radius"]:
                        ll = L if L is not None else _helix_arc_length(P, R, a, h)
                        shapes.append({"family": "helix", "pitch": P, "helix_radius": R,
                                       "arc_length": ll, "section_radius": a})
    if spec.clusters is not None:
        c = spec.clusters
        for n in c["beads"]:
            for ang in c["angle_deg"]:
                for dih in (c["dihedral_deg"] if n > 3 else [180.0]):
                    shapes.append({"family": "cluster", "angle_deg": ang, "beads": n,
                                   "dihedral_deg": dih, "bead_radius": c["bead_radius"]})
    if spec.meshes is not None:
        for f, dg in zip(spec.meshes["files"], spec.meshes["digests"]):
            shapes.append({"family": "mesh", "mesh": f, "mesh_digest": dg,
                           "mesh_scale": spec.meshes["scale"]})
    if spec.random is not None:
        for i in range(spec.random["count"]):
            shapes.append({"family": "random", "random_seed": spec.random["seed"],
                           "random_index": i, "conjecture_version": CONJECTURE_VERSION})
    mode = spec.magnetisation["mode"]
    dirs = spec.magnetisation["directions"] if mode != "optimal" else [None]
    common = {"margin": spec.driving["margin"], "psi": spec.driving["psi"],
              "panels": spec.hydro["panels"], **{f"rec_{k}": v for k, v in spec.record.items()}}
    out = []
    for s in shapes:
        for j, m in enumerate(dirs):
            d = {**s, "m_mode": mode, "m_index": None if m is None else j,
                 "m_given": m, **common}
            if s["family"] == "random":
                d["panels"] = None
            d["design_id"] = design_id(d)
            out.append(d)
    return out


# -------------------------------------------------------------------------------------------
# the per-process cache (never pickled: module state of the worker process)
# -------------------------------------------------------------------------------------------
#: Per-process cache: ``("drag", shape key) -> Resistance``.
_CACHE: dict = {}
_CACHE_LIMIT = 64


def _chart(swimmer):
    """The chart of ``swimmer`` on the per-process parametric CasADi Functions and Ipopt
    solver (:class:`~symswim.chart.ParametricChart`): no CasADi graph or solver is built per
    design, only the 38 numbers of :func:`~symswim.chart.chart_parameters` (a
    :class:`~symswim.chart.Chart` would build and compile its own, ~11 ms idle)."""
    from .chart import ParametricChart

    return ParametricChart(swimmer)


def _cached(key, build):
    v = _CACHE.get(key)
    if v is None:
        if len(_CACHE) >= _CACHE_LIMIT:
            _CACHE.pop(next(iter(_CACHE)))
        v = _CACHE[key] = build()
    return v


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
    from .shapes import Beads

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
    >>> d = expand(parse_spec({"clusters": {"angle_deg": [120]}}))[0]
    >>> type(design_shape(d)).__name__, len(design_shape(d).centres)
    ('Beads', 3)
    """
    from .shapes import Helix, TriangleMesh, read_mesh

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
    from .shapes import Beads, Helix

    if isinstance(shape, Helix):
        n_min = shape.surface(2 * math.pi * shape.section_radius / 7.5).n_panels
        return max(int(panels), int(n_min))
    if isinstance(shape, Beads) and len(shape.radii) > 3:  # the same panels per bead as 3
        return int(math.ceil(panels * len(shape.radii) / 3))
    return int(panels)


def _drag(design):
    from .hydro import resistance

    key = ("drag",) + tuple(_canon(design.get(k)) for k in _SHAPE_FIELDS) + (design["panels"],)

    def build():
        shape = design_shape(design)
        return resistance(shape, panels=_panels_for(shape, design["panels"]))
    return _cached(key, build)


def random_mobility(seed: int, index: int):
    """A random mobility matrix ``(M11, M12, M22)``: ``D = G G^T / 6 + 0.05 I`` with ``G`` a
    6 x 6 standard normal matrix (Wishart) drawn from ``numpy.random.default_rng((seed,
    index))``; ``M = D^-1``. Scale-free: ``v_ax``, ``Ma`` are in the units of ``D``.

    Examples
    --------
    >>> M11, M12, M22 = random_mobility(3, 0)
    >>> M = np.block([[M11, M12], [M12.T, M22]])
    >>> bool(np.allclose(M, M.T)), bool(np.linalg.eigvalsh(M).min() > 0)
    (True, True)
    >>> bool(np.array_equal(random_mobility(3, 0)[1], M12))  # a pure function of (seed, index)
    True
    """
    from .hydro import mobility_blocks

    rng = np.random.default_rng((int(seed), int(index)))
    G = rng.standard_normal((6, 6))
    D = G @ G.T / 6 + 0.05 * np.eye(6)
    return mobility_blocks(D[:3, :3], D[:3, 3:], D[3:, 3:])


# -------------------------------------------------------------------------------------------
# per-design quantities
# -------------------------------------------------------------------------------------------
def stepout_Ma(chart, cos_psi: float, *, n: int = 48, refine: int = 2) -> float:
    """The step-out Mason number at fixed ``cos psi``: the largest ``Ma`` at which a stable
    relative equilibrium exists (``solve_batch`` on ``n`` points of ``(0, sigma_max]``, then
    ``refine`` rounds of ``n`` points between the last stable and the next point). ``NaN`` if
    none is stable. At ``cos psi = 0`` equilibria exist up to ``Ma = max(sigma1, sigma2)``;
    a stable one up to the step-out, which is ``sigma1`` when the branch at the top is stable
    (paper sec. 3.5).

    Examples
    --------
    Swimmer A is stable at the top of its branch: the step-out at ``cos psi = 0`` is
    ``sigma1``.

    >>> from symswim import Chart, load_swimmer
    >>> chart = Chart(load_swimmer("A"))
    >>> round(stepout_Ma(chart, 0.0) / chart.invariants.sigma1, 2)
    1.0
    """
    from .equilibria import solve_batch

    inv = chart.invariants
    hi = max(inv.sigma1, inv.sigma2) * (1 + 1e-9)
    lo = 0.0
    Ma = np.linspace(lo, hi, n + 1)[1:]
    best = math.nan
    for _ in range(refine + 1):
        b = solve_batch(chart, Ma, np.full(Ma.shape, float(cos_psi)), velocity=False)
        st = np.nonzero(b.stable_count > 0)[0]
        if st.size == 0:
            return best
        k = st[-1]
        best = float(Ma[k])
        if k == Ma.size - 1:
            return best
        Ma = np.linspace(Ma[k], Ma[k + 1], n + 2)[1:-1]
    return best


def _best_stable(batch, sign):
    """Best stable ``sign * v_ax`` per point of a batch (NaN where none is stable)."""
    v = np.where(batch.stable, sign * batch.v_ax, -np.inf)
    best = v.max(axis=-1)
    return np.where(np.isfinite(best), best, np.nan)


def _linearity(chart, sign, *, n: int = 24):
    """Along ``cos psi = 0`` (``2 n`` points of ``(0, max sigma]``, the step-out refined with
    ``n`` more): ``(Ma_stepout, dev, gaps, dev_bistable)`` with ``dev`` the largest deviation
    of the best stable ``sign v_ax`` from its least-squares line through the origin, relative
    to its maximum, over ``(0, Ma_stepout]``; ``gaps`` the share of that range without a stable
    equilibrium; ``dev_bistable`` the same deviation over the Mason numbers where two stable
    equilibria coexist (the paper's range), NaN if fewer than three such points."""
    from .equilibria import solve_batch

    nan4 = (math.nan,) * 4
    inv = chart.invariants
    hi = max(inv.sigma1, inv.sigma2) * (1 + 1e-9)
    Ma = np.linspace(0.0, hi, 2 * n + 1)[1:]
    b = solve_batch(chart, Ma, np.zeros_like(Ma))
    st = np.nonzero(b.stable_count > 0)[0]
    if st.size == 0:
        return nan4
    k = st[-1]
    so = float(Ma[k])
    if k < Ma.size - 1:  # refine the step-out between the last stable and the next point
        Mr = np.linspace(Ma[k], Ma[k + 1], n + 2)[1:-1]
        sr = np.nonzero(solve_batch(chart, Mr, np.zeros_like(Mr), velocity=False)
                        .stable_count > 0)[0]
        so = float(Mr[sr[-1]]) if sr.size else so
    v = _best_stable(b, sign)[: k + 1]
    bi = (b.stable_count >= 2)[: k + 1]
    Ma = Ma[: k + 1]
    ok = np.isfinite(v)

    def deviation(sel):
        if sel.sum() < 3:
            return math.nan
        kk = float(np.sum(v[sel] * Ma[sel]) / np.sum(Ma[sel] ** 2))
        return float(np.max(np.abs(v[sel] - kk * Ma[sel])) / np.max(np.abs(v[sel])))

    gaps = float(1 - ok.mean())  # share of Ma below step-out without a stable equilibrium
    return so, deviation(ok), gaps, deviation(ok & bi)


def affine_linearity(chart, sign, *, n: int = 24) -> float:
    """Along ``cos psi = 0``, over the Mason numbers below step-out where two stable
    equilibria coexist: the largest deviation of the best stable ``sign v_ax`` from its
    least-squares *affine* fit ``a + k Ma``, relative to its largest ``|v_ax|`` (the paper's
    "linear relation ... over the range of Mason numbers on which the swimmer is bistable"
    allows an offset); NaN with fewer than three bistable points.

    Examples
    --------
    >>> from symswim import Chart, load_swimmer
    >>> dev = affine_linearity(Chart(load_swimmer("A")), 1.0)
    >>> bool(0 <= dev < 0.1)
    True
    """
    from .equilibria import solve_batch

    inv = chart.invariants
    hi = max(inv.sigma1, inv.sigma2) * (1 + 1e-9)
    Ma = np.linspace(0.0, hi, 2 * n + 1)[1:]
    b = solve_batch(chart, Ma, np.zeros_like(Ma))
    v = _best_stable(b, sign)
    sel = np.isfinite(v) & (b.stable_count >= 2)
    if sel.sum() < 3:
        return math.nan
    X = np.stack([np.ones(sel.sum()), Ma[sel]], -1)
    coef = np.linalg.lstsq(X, v[sel], rcond=None)[0]
    return float(np.max(np.abs(v[sel] - X @ coef)) / np.max(np.abs(v[sel])))


def _row_chart(c, i):
    from .hydro import mobility_blocks
    from .swimmer import Swimmer

    D = np.reshape(c["drag"][i], (6, 6))
    _, M12, M22 = mobility_blocks(D[:3, :3], D[:3, 3:], D[3:, 3:])
    return _chart(Swimmer.from_mobility(M12, M22, c["magnetisation"][i]))


#: Relative step below the optimum's Mason number at which its bistability is decided.
BISTABLE_STEP = 1e-3


def _bistable_at(chart, opt) -> tuple[bool, int, float | None]:
    """Other stable equilibria besides the optimum's, at ``(Ma (1 - BISTABLE_STEP), cos psi)``
    of the optimum: the stable equilibrium nearest the optimum in the chart continues it,
    every other stable one counts. Decided just below the optimum because with margin 0 the
    optimum sits on the step-out fold, where the merging equilibria (and, at ``cos psi = 0``,
    their mirror images, all with the same ``v_ax``) are neutrally stable and their computed
    stability is rounding noise: at the fold itself 14 of the 343 atlas helices changed their
    flag between two runs whose ``cos psi`` differed by 1e-6. Returns ``(bistable, count,
    ratio)`` with ``ratio`` the smallest ``v_ax`` of the others over the continued optimum's
    (1: as fast, e.g. the mirror branch; below 1 a slower trap; ``None`` when monostable)."""
    from .equilibria import solve_batch

    Ma = opt.Ma * (1 - BISTABLE_STEP)
    b = solve_batch(chart, np.array([Ma]), np.array([opt.cos_psi]))
    th, ph, st, v = b.theta[0], b.phi[0], b.stable[0], b.v_ax[0]
    d = np.abs(np.angle(np.exp(1j * (th - opt.theta)))) + np.abs(ph - opt.phi)
    d = np.where(np.isfinite(d) & st, d, np.inf)
    others = st.copy()
    if not np.any(np.isfinite(d)):
        return bool(others.any()), int(others.sum()), None
    k = int(np.argmin(d))
    others[k] = False
    n = int(others.sum())
    ratio = float(np.min(v[others]) / v[k]) if n and v[k] != 0 else None
    return n >= 1, n, ratio


def _bistable_share(chart, grid):
    from .equilibria import solve_batch

    inv = chart.invariants
    hi = max(inv.sigma1, inv.sigma2)
    Ma = np.linspace(0.0, 1.1 * hi, grid[0] + 1)[1:]
    cp = np.linspace(-1.0, 1.0, grid[1] + 2)[1:-1]
    M, C = np.meshgrid(Ma, cp)
    b = solve_batch(chart, M, C, velocity=False)
    return float(np.mean(b.stable_count >= 2)), float(np.mean(b.stable_count >= 1))


def _robustness(sw, opt, deg, samples, sign, design):
    """Worst ratio, over ``samples`` magnetisations tilted by ``deg`` degrees (evenly around
    the cone about ``m``), of the fastest stable ``|v_ax|`` of the tilted swimmer (driving
    re-optimised with the same margin and psi) to the optimum's (0 if nothing is stable)."""
    from .optimise import optimal_driving

    m = np.asarray(sw.magnetisation, float)
    u = np.cross(m, np.eye(3)[int(np.argmin(np.abs(m)))])
    u /= np.linalg.norm(u)
    w = np.cross(m, u)
    t = math.radians(deg)
    worst = math.inf
    for k in range(samples):
        a = 2 * math.pi * k / samples
        mk = math.cos(t) * m + math.sin(t) * (math.cos(a) * u + math.sin(a) * w)
        ch = _chart(sw.with_magnetisation(mk))
        dr = optimal_driving(ch, margin=design["margin"],
                             cos_psi=0.0 if design["psi"] == "pi/2" else None,
                             grid=(121, 61), n_starts=3, n_random=1)
        v = abs(dr.best.v_ax) if dr.success else 0.0
        worst = min(worst, v / abs(opt.v_ax))
    return float(worst)


_DRIVING_KW = {"grid": (181, 91), "n_starts": 6, "n_random": 4}


def _drive(chart, design):
    from .optimise import optimal_driving

    cp = 0.0 if design["psi"] == "pi/2" else None
    return optimal_driving(chart, margin=design["margin"], cos_psi=cp, **_DRIVING_KW)


def _candidates(sw, cc):
    """Magnetisations to try for mode 'optimal' (section 3.8's circle ``m ⟂ n*``): the one of
    :func:`conjecture_check` (the magnetisation reaching ``v_ax*`` stably or neutrally with the
    smallest ``|cos psi|``), then the four points of the circle with the largest margin of
    their optimal equilibrium (when nothing reaches the bound, these give the best stable
    speed below it)."""
    c = _circle_analysis(sw.M12, sw.M22)
    order = np.argsort(-c["margin"])[:4]
    ms = [np.asarray(cc.magnetisation, float)] if cc.attained else []
    return ms + [c["m"][i] for i in order]


def evaluate_design(design: Mapping[str, Any]) -> dict:
    """Every recorded quantity of one design (a row of the Parquet store; :data:`COLUMNS`).

    Never raises for a bad design: the exception's one-line text goes to ``error`` and the
    quantities not reached stay ``None``.

    Examples
    --------
    >>> row = evaluate_design(expand(parse_spec({"random": {"count": 1, "seed": 0}}))[0])
    >>> row["family"], row["error"], set(row) == set(COLUMNS)
    ('random', '', True)
    >>> bad = evaluate_design(expand(parse_spec({"clusters": {"angle_deg": [40]}}))[0])
    >>> bad["error"].split(":")[0], bad["v_ax_best"]   # overlapping beads: recorded, not raised
    ('InputError', None)
    """
    t0 = time.perf_counter()
    row = dict.fromkeys(COLUMNS)
    row.update({k: design.get(k) for k in _DESIGN_COLUMNS})
    row["error"] = ""
    row["worker"] = f"{os.uname().nodename}:{os.getpid()}"
    try:
        if design["family"] == "random":
            row.update(_evaluate_random(design))
        else:
            row.update(_evaluate_shape(design))
    except Exception as exc:  # a failing design records its error; the sweep goes on
        msg = " ".join(str(exc).split()) or type(exc).__name__
        row["error"] = f"{type(exc).__name__}: {msg}"[:500]
    row["seconds"] = time.perf_counter() - t0
    return row


def _evaluate_shape(design):
    from .invariants import invariants
    from .swimmer import Swimmer

    out = {}
    t = time.perf_counter()
    res = _drag(design)
    out["drag_seconds"] = float(res.stats["seconds"])
    out["hydro_panels"] = int(res.levels[-1]["n_panels"])
    out["drag_error"] = float(res.error_estimate)
    out["drag"] = np.asarray(res.D, float).reshape(-1).tolist()
    out["volume"] = float(res.volume)
    if not res.success:
        raise InputError(f"drag solve: {res.message}")
    base = Swimmer.from_drag(res.D11, res.D12, res.D22, [1.0, 0.0, 0.0], name="design")
    S = base.M22 @ base.M12
    ns, out["bound_v_ax"] = n_star(0.5 * (S + S.T), base.M22)
    out["n_star"] = ns.tolist()
    t_opt = time.perf_counter()
    if design["m_mode"] == "optimal":
        cc = conjecture_check(base.M12, base.M22, linearity=False)
        ms = _candidates(base, cc)
        out["bound_v_ax"] = cc.v_star
        out["Ma_star"] = cc.Ma_star
        out["cos_psi_amplitude"] = cc.cos_psi_amplitude
        out["min_abs_cos_psi"] = cc.min_abs_cos_psi
        out["attained"] = cc.attained
        out["stable_arc"] = cc.stable_arc
    else:
        ms = [np.asarray(design["m_given"], float)]
    best = None

    def better(dr, old):  # larger |v_ax|; within 1e-7 relative, the smaller |cos psi|
        a, b = abs(dr.best.v_ax), abs(old.best.v_ax)
        if abs(a - b) <= 1e-7 * max(a, b):
            return abs(dr.best.cos_psi) < abs(old.best.cos_psi)
        return a > b

    bound = out["bound_v_ax"]
    for m in ms:
        sw = base.with_magnetisation(m)
        ch = _chart(sw)
        dr = _drive(ch, design)
        if dr.success and (best is None or better(dr, best[2])):
            best = (sw, ch, dr)
        # the candidates come smallest |cos psi| first; none can beat the bound f(n*)
        if best is not None and abs(best[2].best.v_ax) >= bound * (1 - 1e-7):
            break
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
    sign = 1.0 if o.v_ax >= 0 else -1.0
    out.update(v_ax_best=float(o.v_ax), Ma_best=float(o.Ma), cos_psi_best=float(o.cos_psi),
               margin_achieved=float(o.margin_achieved),
               speed_ratio=abs(o.v_ax) / out["bound_v_ax"] if out["bound_v_ax"] > 0 else None)
    rec = {k[4:]: v for k, v in design.items() if k.startswith("rec_")}
    out["bistable"], out["other_stable"], out["other_v_ax_ratio"] = _bistable_at(ch, o)
    if rec.get("stepout", True):
        out["Ma_stepout"] = stepout_Ma(ch, o.cos_psi)
    if rec.get("bistable_share", True):
        out["bistable_share"], out["stable_share"] = _bistable_share(ch, rec.get("share_grid",
                                                                                  [16, 17]))
    if rec.get("linearity", True) and design["m_mode"] == "optimal":
        (out["Ma_stepout_pi2"], out["linear_dev"], out["linear_gaps"],
         out["linear_dev_bistable"]) = _linearity(ch, sign)
    if rec.get("robustness_deg", 0.0) > 0:
        out["robust_ratio"] = _robustness(sw, o, rec["robustness_deg"],
                                          rec.get("robustness_samples", 6), sign, design)
    out["design_seconds"] = time.perf_counter() - t
    return out


# -------------------------------------------------------------------------------------------
# the conjecture (paper, conclusions)
# -------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class ConjectureCheck:
    """The conjecture's test for one mobility matrix (see :func:`conjecture_check`).

    Attributes
    ----------
    success, message
    v_star, Ma_star : float
        The section-3.8 bound ``|v_ax*|`` and its Mason number ``|M22 n*|``.
    cos_psi_amplitude : float
        ``max |cos psi|`` over the circle of optimal magnetisations
        (``|M22 n* x n*| / |M22 n*|``).
    attained : bool
        Some magnetisation of the circle reaches ``v_ax*`` on a stable or neutrally stable
        (Hopf) equilibrium.
    min_abs_cos_psi : float
        Smallest ``|cos psi|`` over the magnetisations that attain ``v_ax*`` (NaN if none): the
        conjecture's first part says 0.
    stable_arc : bool
        ``v_ax*`` is attained with a positive margin on an arc of the circle.
    Ma_stepout, linear_dev, linear_gaps : float
        For the attaining magnetisation with the smallest ``|cos psi|``, along ``cos psi = 0``:
        step-out ``Ma``, the deviation of the best stable ``v_ax(Ma)`` from a line through 0
        (relative to its maximum), and the share of ``(0, Ma_stepout)`` with no stable
        equilibrium.
    magnetisation : list
    linear_dev_bistable : float
        The deviation restricted to the Mason numbers where the swimmer is bistable at
        ``psi = pi/2`` (the range the paper's observation refers to).

    Examples
    --------
    >>> _, M12, M22 = random_mobility(0, 0)
    >>> c = conjecture_check(M12, M22, n_circle=90, n_Ma=8)
    >>> type(c).__name__, isinstance(c.attained, bool)
    ('ConjectureCheck', True)
    """

    success: bool
    message: str
    v_star: float
    Ma_star: float
    cos_psi_amplitude: float
    attained: bool
    min_abs_cos_psi: float
    stable_arc: bool
    Ma_stepout: float
    linear_dev: float
    linear_gaps: float
    magnetisation: list
    linear_dev_bistable: float = math.nan


def _hat_batch(v):
    """Skew matrices ``[v]x`` of the rows of ``v`` (n, 3) -> (n, 3, 3)."""
    z = np.zeros(len(v))
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], -1), np.stack([v[:, 2], z, -v[:, 0]], -1),
                     np.stack([-v[:, 1], v[:, 0], z], -1)], -2)


def _perp(n):
    t = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e = t - (t @ n) * n
    e /= math.sqrt(e @ e)
    return e, np.array([n[1] * e[2] - n[2] * e[1], n[2] * e[0] - n[0] * e[2],
                        n[0] * e[1] - n[1] * e[0]])


def n_star(S, M22):
    """``n*`` maximising ``f(n) = |n . S n| / |M22 n|`` on the unit sphere (section 3.8) and
    ``f(n*)``, from the coupling part ``S = sym(M22 M12)``: :func:`symswim.bound.speed_bound`
    (all stationary points; the peak of an ill-conditioned ``M22`` is narrower than any grid),
    computed once per process and matrix pair.

    Examples
    --------
    >>> _, M12, M22 = random_mobility(0, 0)
    >>> S = 0.5 * (M22 @ M12 + (M22 @ M12).T)
    >>> n, f = n_star(S, M22)
    >>> f_of = lambda u: abs(u @ S @ u) / np.linalg.norm(M22 @ u)
    >>> bool(np.isclose(np.linalg.norm(n), 1.0)), bool(np.isclose(f, f_of(n)))
    (True, True)
    >>> bool(all(f_of(u) <= f * (1 + 1e-9) for u in fibonacci_sphere(500)))  # the maximum
    True
    """
    from .bound import speed_bound

    S = np.asarray(S, float)
    M22 = np.asarray(M22, float)

    def build():  # speed_bound takes M12: sym(M22 M22^-1 S) = S
        b = speed_bound(np.linalg.solve(M22, S), M22)
        return np.asarray(b.n_star, float), abs(b.f)
    # cached per process: a shape design asks three times (its row, conjecture_check and the
    # candidate magnetisations) for the same matrices
    ns, f = _cached(("n_star", S.tobytes(), M22.tobytes()), build)
    return ns.copy(), f


def _circle_analysis(M12, M22, n_circle=720):
    """Closed-form construction of section 3.8 on ``n_circle`` points of the circle, batched:
    ``n*`` (:func:`symswim.bound.speed_bound`), then for ``m(x) ⟂ n*``: ``B = n* x m``,
    ``e3 = M22 n*/|M22 n*|``, ``A(x) = M22 [m]x [B]x - [M22 n*]x`` and its twin ``-A``;
    ``cos psi(x) = e3 . B``; the better twin's margin ``max(-max Re eig A, min Re eig A)``.
    The last two of the ``n_circle + 2`` points are the exact zeros of ``cos psi`` on the
    circle."""
    from .linalg import hat

    S = M22 @ M12
    ns, _ = n_star(0.5 * (S + S.T), M22)
    Mn = M22 @ ns
    Ma = float(np.linalg.norm(Mn))
    v = float(ns @ S @ ns / Ma)
    e3 = Mn / Ma
    u1 = np.cross(ns, np.eye(3)[int(np.argmin(np.abs(ns)))])
    u1 /= np.linalg.norm(u1)
    u2 = np.cross(ns, u1)
    w = np.cross(e3, ns)  # cos psi(x) = m(x) . (e3 x n*) = a cos x + b sin x
    x0 = math.atan2(-float(u1 @ w), float(u2 @ w)) % (2 * math.pi)
    x = np.concatenate([np.linspace(0, 2 * math.pi, n_circle, endpoint=False),
                        [x0, (x0 + math.pi) % (2 * math.pi)]])
    m = np.cos(x)[:, None] * u1 + np.sin(x)[:, None] * u2
    B = np.cross(ns, m)
    A = M22 @ _hat_batch(m) @ _hat_batch(B) - hat(Mn)
    ev = np.linalg.eigvals(A).real
    margin = np.maximum(-ev.max(axis=1), ev.min(axis=1))
    cp = B @ e3
    return {"v_star": abs(v), "sign": 1.0 if v >= 0 else -1.0, "Ma_star": Ma, "n_star": ns,
            "x": x, "m": m, "cos_psi": cp, "margin": margin,
            "amp": float(np.linalg.norm(np.cross(Mn, ns)) / Ma)}


def conjecture_check(M12, M22, *, n_circle: int = 720, n_Ma: int = 24, tol: float = 1e-9,
                     linearity: bool = True) -> ConjectureCheck:
    """Test the paper's conjecture for one mobility matrix.

    Part 1 (``psi = pi/2`` at the optimum): ``v_ax*`` is reached only at ``e3 = M22 n*/|M22 n*|``,
    ``B = n* x m`` with ``m ⟂ n*`` (section 3.8), where ``cos psi = m . (M22 n* x n*) /
    |M22 n*|``. Among the magnetisations whose optimal equilibrium is stable or neutrally
    stable (margin >= ``-tol * |A|``, the Hopf points included by interpolating the margin's
    zero crossings), the smallest ``|cos psi|``; the conjecture holds when it is 0.
    Part 2 (linear ``v_ax(Ma)`` up to step-out at ``psi = pi/2``): for the attaining ``m`` with
    the smallest ``|cos psi|``, :func:`symswim.equilibria.solve_batch` along ``cos psi = 0``.

    Examples
    --------
    >>> _, M12, M22 = random_mobility(0, 0)
    >>> c = conjecture_check(M12, M22, n_circle=90, n_Ma=8)
    >>> c.success, bool(c.v_star > 0), bool(0 <= c.cos_psi_amplitude <= 1)
    (True, True, True)
    """
    from .swimmer import Swimmer

    c = _circle_analysis(np.asarray(M12, float), np.asarray(M22, float), n_circle)
    mg, cp, x = c["margin"], c["cos_psi"], c["x"]
    scale = float(np.linalg.norm(M22, 2))
    ok = mg >= -tol * scale
    mg, cp, x = mg[:-2], cp[:-2], x[:-2]  # the grid; the two exact zeros are in ok[-2:]
    # zero crossings of the margin (Hopf points or real eigenvalue crossings): interpolate
    cross_cp, cross_x = [], []
    nxt = np.roll(np.arange(mg.size), -1)
    for i in np.nonzero(np.sign(mg) != np.sign(mg[nxt]))[0]:
        j = nxt[i]
        s = mg[i] / (mg[i] - mg[j])
        xx = x[i] + s * (2 * math.pi / mg.size)
        cross_x.append(xx)
        cross_cp.append(cp[i] + s * (cp[j] - cp[i]))
    cands = list(np.abs(c["cos_psi"][ok])) + [abs(v) for v in cross_cp]
    xs = list(c["x"][ok]) + cross_x
    attained = bool(cands)
    stable_arc = bool(np.any(mg > 1e-6 * scale))
    if not attained:
        return ConjectureCheck(True, "v_ax* is not attained by a stable or neutral equilibrium",
                               c["v_star"], c["Ma_star"], c["amp"], False, math.nan, stable_arc,
                               math.nan, math.nan, math.nan, [], math.nan)
    k = int(np.argmin(cands))
    xk = xs[k]
    ns = c["n_star"]
    u1 = np.cross(ns, np.eye(3)[int(np.argmin(np.abs(ns)))])
    u1 /= np.linalg.norm(u1)
    m = math.cos(xk) * u1 + math.sin(xk) * np.cross(ns, u1)
    if not linearity:
        return ConjectureCheck(True, "", c["v_star"], c["Ma_star"], c["amp"], True,
                               float(cands[k]), stable_arc, math.nan, math.nan, math.nan,
                               m.tolist(), math.nan)
    sw = Swimmer.from_mobility(M12, M22, m, name="random")
    so, dev, gaps, devb = _linearity(_chart(sw), c["sign"], n=n_Ma)
    return ConjectureCheck(True, "", c["v_star"], c["Ma_star"], c["amp"], True,
                           float(cands[k]), stable_arc, so, dev, gaps, m.tolist(), devb)


def verify_counterexample(M12: ArrayLike, M22: ArrayLike, *, seed: int = 0) -> dict:
    """Independent check of a counterexample to the conjecture's first part with the joint
    design of :func:`symswim.optimise.optimal_design` (Ipopt over ``(m, B, e3, Ma)``, not the
    circle construction): the best stable ``|v_ax|`` with ``psi`` free and with
    ``cos psi = 0``. A counterexample has ``v_free ~ v_star`` and ``v_pi2 < v_star``.

    Parameters
    ----------
    M12, M22 : array (3, 3)
        The mobility blocks of the candidate.
    seed : int
        Seed of the random starts of :func:`symswim.optimise.optimal_design`.

    Returns
    -------
    dict
        ``v_star`` (the upper bound), ``v_free`` and ``cos_psi_free`` (psi free), ``v_pi2``
        (``cos psi = 0``; 0 if it failed) and ``m_free`` (the magnetisation, or None).

    Examples
    --------
    On swimmer A (not a counterexample: the bound is reached at ``cos psi = 0`` too):

    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> r = verify_counterexample(A.M12, A.M22)
    >>> sorted(r)
    ['cos_psi_free', 'm_free', 'v_free', 'v_pi2', 'v_star']
    >>> round(r["v_star"] * 1e4, 4), round(r["v_free"] * 1e4, 4), round(r["v_pi2"] * 1e4, 4)
    (9.7219, 9.7219, 9.7219)
    """
    from .optimise import optimal_design
    from .swimmer import Swimmer

    sw = Swimmer.from_mobility(M12, M22, [1.0, 0.0, 0.0], name="counterexample")
    free = optimal_design(sw, seed=seed)
    pi2 = optimal_design(sw, cos_psi_bounds=(0.0, 0.0), seed=seed)
    return {"v_star": float(free.stats["upper_bound"]),
            "v_free": abs(free.best.v_ax) if free.success else math.nan,
            "cos_psi_free": free.best.cos_psi if free.success else math.nan,
            "v_pi2": abs(pi2.best.v_ax) if pi2.success else 0.0,
            "m_free": free.best.magnetisation.tolist() if free.success else None}


@dataclasses.dataclass(frozen=True)
class ConjectureSummary:
    """The verdict of the conjecture over the rows of a sweep (see :func:`conjecture_summary`).

    Attributes
    ----------
    n : int
        Rows with the conjecture's quantities.
    not_attained : int
        Rows where no magnetisation of the optimal circle reaches ``v_ax*`` stably (the
        premise "with the optimal magnetisation" is void there).
    holds_psi : int
        ``psi = pi/2`` at the optimum possible: ``min |cos psi| <= 1e-9``.
    counter_psi : list of dict
        Rows with ``min |cos psi| > 1e-6`` (the largest first): ``design_id``, ``family``,
        ``min_abs_cos_psi``, ``cos_psi_amplitude``, and with ``verify`` the joint-design check.
    linear_dev_quantiles : dict
        Quantiles (0.5, 0.9, 0.99, max) of the deviation of ``v_ax(Ma)`` from a line along
        ``cos psi = 0`` up to step-out, over the rows where part 1 holds (the paper's "in that
        case"); ``linear_below`` the shares below 1e-3 and 1e-2.
    gaps : int
        Rows where some ``Ma`` below the step-out has no stable equilibrium at psi = pi/2.
    linear_dev_bistable_quantiles : dict
        The same quantiles over the bistable range only (rows with >= 3 bistable points).
    affine_bistable_quantiles : dict
        Quantiles of :func:`affine_linearity` (an offset allowed) over the recomputed rows,
        their number ``n`` and the share below 1e-2.

    Examples
    --------
    >>> import pyarrow as pa
    >>> rows = run_chunk(expand(parse_spec({"random": {"count": 2, "seed": 0}})))
    >>> type(conjecture_summary(pa.Table.from_pylist(rows))).__name__
    'ConjectureSummary'
    """

    n: int
    not_attained: int
    holds_psi: int
    counter_psi: list
    linear_dev_quantiles: dict
    linear_below: dict
    gaps: int
    linear_dev_bistable_quantiles: dict = dataclasses.field(default_factory=dict)
    affine_bistable_quantiles: dict = dataclasses.field(default_factory=dict)


def conjecture_summary(table, *, verify: int = 0, seed: int = 0,
                       affine: int = 1000) -> ConjectureSummary:
    """Count the rows (a :class:`pyarrow.Table` from :func:`read_results`) that satisfy the
    conjecture's two parts; with ``verify > 0`` the ``verify`` largest counterexamples of the
    first part are checked by :func:`verify_counterexample` (their drag is in the row); the
    affine linearity over the bistable range (:func:`affine_linearity`) is recomputed from the
    stored drag and magnetisation for the first ``affine`` rows (by ``design_id``) where part 1
    holds.

    Examples
    --------
    Four random mobility matrices, evaluated here and counted (the paper's conjecture holds
    for each):

    >>> import pyarrow as pa
    >>> rows = run_chunk(expand(parse_spec({"random": {"count": 4, "seed": 0}})))
    >>> s = conjecture_summary(pa.Table.from_pylist(rows))
    >>> s.n, s.not_attained, s.holds_psi, s.counter_psi
    (4, 0, 4, [])
    """
    from .hydro import mobility_blocks

    c = table.to_pydict()
    idx = [i for i in range(len(c["design_id"])) if not c["error"][i]
           and c["attained"][i] is not None]
    att = [i for i in idx if c["attained"][i]]
    mc = {i: c["min_abs_cos_psi"][i] for i in att}
    holds = sum(1 for i in att if mc[i] <= 1e-9)
    counter = sorted((i for i in att if mc[i] > 1e-6), key=lambda i: -mc[i])
    out = []
    for k, i in enumerate(counter):
        d = {"design_id": c["design_id"][i], "family": c["family"][i],
             "random_index": c["random_index"][i], "min_abs_cos_psi": mc[i],
             "cos_psi_amplitude": c["cos_psi_amplitude"][i], "v_star": c["bound_v_ax"][i],
             "magnetisation": c["magnetisation"][i]}
        if k < verify:
            D = np.reshape(c["drag"][i], (6, 6))
            _, M12, M22 = mobility_blocks(D[:3, :3], D[:3, 3:], D[3:, 3:])
            d.update(verify_counterexample(M12, M22, seed=seed))
        out.append(d)
    # part 2 ("in that case"): only where part 1 holds, i.e. psi = pi/2 is optimal
    ok1 = [i for i in att if mc[i] <= 1e-9]
    dev = np.array([c["linear_dev"][i] for i in ok1 if c["linear_dev"][i] is not None])
    q = ({f"q{int(p * 100)}": float(np.quantile(dev, p)) for p in (0.5, 0.9, 0.99)}
         | {"max": float(dev.max())}) if dev.size else {}
    below = ({"1e-3": float(np.mean(dev < 1e-3)), "1e-2": float(np.mean(dev < 1e-2))}
             if dev.size else {})
    gaps = sum(1 for i in ok1 if (c["linear_gaps"][i] or 0) > 0)
    lb = c.get("linear_dev_bistable", [None] * len(c["design_id"]))
    devb = np.array([lb[i] for i in ok1 if lb[i] is not None and math.isfinite(lb[i])])
    qb = ({f"q{int(p * 100)}": float(np.quantile(devb, p)) for p in (0.5, 0.9, 0.99)}
          | {"max": float(devb.max()), "n": int(devb.size)}) if devb.size else {}
    aff = []
    for i in sorted(ok1, key=lambda i: c["design_id"][i])[:affine]:
        if c["magnetisation"][i] is None or c["drag"][i] is None:
            continue
        sg = 1.0 if (c["v_ax_best"][i] if c["v_ax_best"][i] is not None else 1.0) >= 0 else -1.0
        if c["family"][i] == "random":  # the sign of v_ax* (the row has no driving)
            ch = _row_chart(c, i)
            sg = _circle_analysis(ch.swimmer.M12, ch.swimmer.M22, 8)["sign"]
        else:
            ch = _row_chart(c, i)
        aff.append(affine_linearity(ch, sg))
    aff = np.array([a for a in aff if math.isfinite(a)])
    qa = ({f"q{int(p * 100)}": float(np.quantile(aff, p)) for p in (0.5, 0.9, 0.99)}
          | {"max": float(aff.max()), "n": int(aff.size),
             "below_1e-2": float(np.mean(aff < 1e-2))}) if aff.size else {}
    return ConjectureSummary(len(idx), len(idx) - len(att), holds, out, q, below, gaps, qb, qa)


def _evaluate_random(design):
    from .hydro import drag_blocks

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


# -------------------------------------------------------------------------------------------
# the store
# -------------------------------------------------------------------------------------------
def _pa_types():
    import pyarrow as pa

    f, i, s, b = pa.float64(), pa.int64(), pa.string(), pa.bool_()
    lf = pa.list_(pa.float64())
    return f, i, s, b, lf


_DESIGN_COLUMNS = ("design_id", "family", "pitch", "helix_radius", "arc_length",
                   "section_radius", "angle_deg", "beads", "dihedral_deg", "bead_radius", "mesh",
                   "mesh_scale", "random_seed", "random_index", "conjecture_version", "m_mode",
                   "m_index", "m_given", "margin", "psi", "panels")


def _columns():
    f, i, s, b, lf = _pa_types()
    return {
        "design_id": s, "family": s, "pitch": f, "helix_radius": f, "arc_length": f,
        "section_radius": f, "angle_deg": f, "beads": i, "dihedral_deg": f, "bead_radius": f,
        "mesh": s, "mesh_scale": f, "random_seed": i, "random_index": i, "m_mode": s,
        "m_index": i, "m_given": lf, "margin": f, "psi": s, "panels": i,
        "error": s, "worker": s, "seconds": f, "drag_seconds": f, "optimise_seconds": f,
        "hydro_panels": i, "drag_error": f, "drag": lf, "volume": f, "bound_v_ax": f,
        "Ma_star": f, "n_star": lf, "hopf_points": i, "magnetisation": lf, "sigma1": f,
        "sigma2": f, "c01": f, "c02": f, "c11": f, "c12": f, "theta0": f, "v_ax_best": f,
        "Ma_best": f, "cos_psi_best": f, "margin_achieved": f, "speed_ratio": f, "bistable": b,
        "other_stable": i, "Ma_stepout": f, "bistable_share": f, "stable_share": f,
        "Ma_stepout_pi2": f, "linear_dev": f, "linear_gaps": f, "linear_dev_bistable": f,
        "robust_ratio": f, "conjecture_version": i, "other_v_ax_ratio": f,
        "cos_psi_amplitude": f, "attained": b, "min_abs_cos_psi": f, "stable_arc": b,
        "design_seconds": f,
    }


#: Names of the Parquet columns (a row may leave any but ``design_id``, ``family``, ``error``
#: empty).
COLUMNS = tuple(_columns())


def _to_table(rows):
    import pyarrow as pa

    cols = _columns()
    data = {}
    for k, t in cols.items():
        vals = []
        for r in rows:
            v = r.get(k)
            if isinstance(v, float) and not math.isfinite(v):
                v = None
            if isinstance(v, (np.floating, np.integer, np.bool_)):
                v = v.item()
            if t == pa.float64() and isinstance(v, (int, bool)) and v is not None:
                v = float(v)
            vals.append(v)
        data[k] = pa.array(vals, type=t)
    return pa.table(data)


def _write_chunk(out: Path, rows) -> Path:
    """One Parquet file per chunk, atomically (temporary file in ``out`` + ``os.replace``);
    the name is a hash of the chunk's design ids."""
    import pyarrow.parquet as pq

    ids = sorted(r["design_id"] for r in rows)
    name = "part-" + hashlib.sha1(",".join(ids).encode()).hexdigest()[:16] + ".parquet"
    target = out / name
    tmp = out / f".{name}.{os.getpid()}.tmp"
    try:
        pq.write_table(_to_table(rows), tmp)
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()
    return target


def _parts(out: Path):
    return sorted(Path(out).glob("part-*.parquet"))


def done_ids(out) -> set:
    """Design ids already stored in ``out`` (every complete chunk file).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     done_ids(d)
    set()
    """
    import pyarrow.parquet as pq

    ids = set()
    for p in _parts(Path(out)):
        ids.update(pq.read_table(p, columns=["design_id"]).column(0).to_pylist())
    return ids


def read_results(out):
    """All rows stored under ``out`` as a :class:`pyarrow.Table` (duplicates, which a correct
    run never writes, are not removed so that they can be detected).

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     read_results(d)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: no sweep results (part-*.parquet) in ...
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    parts = _parts(Path(out))
    if not parts:
        raise InputError(f"no sweep results (part-*.parquet) in {out}")
    return pa.concat_tables([pq.read_table(p) for p in parts], promote_options="default")


# -------------------------------------------------------------------------------------------
# the engine
# -------------------------------------------------------------------------------------------
def warm_up() -> float:
    """Import the numerical modules and build the per-process parametric chart Functions and
    driving solver (:func:`~symswim.chart.parametric_functions`,
    :func:`~symswim.optimise.parametric_driving_solver`), then run one driving optimisation
    on swimmer A so that the mapped Functions of the usual grid sizes exist: the first task of
    a worker does not pay for them. Returns the seconds spent. Run on every worker by
    :class:`WarmUp`.

    Examples
    --------
    >>> seconds = warm_up()   # builds the per-process Functions once; later calls reuse them
    >>> bool(warm_up() <= seconds + 1.0)
    True
    """
    t0 = time.perf_counter()
    from . import equilibria, hydro, shapes  # noqa: F401
    from .optimise import parametric_driving_solver
    from .swimmer import load_swimmer

    parametric_driving_solver()
    _drive(_chart(load_swimmer("A")), {"psi": "free", "margin": 0.0})
    return time.perf_counter() - t0


class WarmUp:
    """A Dask worker plugin running :func:`warm_up` when a worker starts or joins (the
    per-process state it creates lives in the worker, never in a task).

    Examples
    --------
    >>> plugin = WarmUp()
    >>> plugin.name
    'symswim-warm-up'
    >>> plugin.setup(worker=None)   # what a worker runs when it joins (here: this process)
    """

    name = "symswim-warm-up"

    def setup(self, worker):
        warm_up()

    def teardown(self, worker):
        pass


def run_chunk(designs: Sequence[Mapping]) -> list[dict]:
    """Evaluate a chunk of designs in this process (the Dask task).

    Examples
    --------
    >>> designs = expand(parse_spec({"random": {"count": 2, "seed": 0}}))
    >>> [r["design_id"] for r in run_chunk(designs)] == [d["design_id"] for d in designs]
    True
    """
    return [evaluate_design(d) for d in designs]


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    success : bool
        Every design of the specification is stored (failed designs count: their row
        holds the error).
    message : str
    out : Path
    total, skipped, computed, failed_designs : int
        Designs in the spec, already stored before this run, stored by this run, stored with a
        non-empty ``error``.
    lost_chunks : int
        Chunks whose task failed in Dask after its retries (not stored; a re-run retries them).
    seconds : float
    workers : int
    stats : dict
        ``design_seconds_mean`` (worker time per design), ``rate`` (designs per second),
        ``chunk_size``.

    Examples
    --------
    The result of a sweep on a local cluster of two workers (not run here: it starts
    processes):

    >>> res = run_sweep(parse_spec({"random": {"count": 4}}), "out", workers=2)  # doctest: +SKIP
    >>> res.success, res.total, res.computed, sorted(res.stats)  # doctest: +SKIP
    (True, 4, 4, ['chunk_size', 'design_seconds_mean', 'rate'])
    """

    success: bool
    message: str
    out: Path
    total: int
    skipped: int
    computed: int
    failed_designs: int
    lost_chunks: int
    seconds: float
    workers: int
    stats: dict

    def as_dict(self):
        d = dataclasses.asdict(self)
        d["out"] = str(self.out)
        return d


def _chunks(designs, size):
    """Chunks of ``size`` designs of one family each, the families interleaved (round robin)
    so that a sweep stopped early has some of every family."""
    fams = {}
    for d in designs:
        fams.setdefault(d["family"], []).append(d)
    per = [[v[i:i + size] for i in range(0, len(v), size)] for v in fams.values()]
    out = []
    for k in range(max((len(p) for p in per), default=0)):
        out += [p[k] for p in per if k < len(p)]
    return out


def _prepare_out(out: Path) -> None:
    """Create the output folder, check that it is writable, delete the temporaries a killed
    client left."""
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".probe.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"cannot write to {out}: {exc.strerror}") from None
    for stale in out.glob(".part-*.tmp"):  # left by a killed client
        stale.unlink(missing_ok=True)


def _connect(scheduler, workers):
    """A client on an existing scheduler (waiting up to 60 s for its first worker), or on a
    new :class:`~distributed.LocalCluster` of single-threaded worker processes."""
    from distributed import Client, LocalCluster

    if scheduler is None:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=":0", silence_logs=50)
        return Client(cluster)
    try:
        client = Client(scheduler, timeout="20s")
    except OSError as exc:
        raise InputError(f"cannot connect to the Dask scheduler {scheduler}: "
                         f"{' '.join(str(exc).split())[:200]}") from None
    try:
        client.wait_for_workers(1, timeout=60)
    except TimeoutError:
        client.close()
        raise InputError(f"no Dask worker connected to {scheduler} within 60 s") from None
    return client


def _close(client) -> None:
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def _register_warm_up(client) -> None:
    try:
        from distributed import WorkerPlugin

        client.register_plugin(type("SymswimWarmUp", (WarmUp, WorkerPlugin), {})())
    except Exception:  # noqa: BLE001 - a warm-up is an optimisation, never fatal
        pass


def _gather_chunks(client, chunks, out: Path, retries: int, bar) -> dict:
    """Submit one task per chunk and write each completed chunk as it arrives, advancing
    ``bar`` (a :func:`symswim.progress.scaled` adapter counting designs) by its designs; the
    counts ``computed``, ``failed`` (designs with an error), ``lost`` (chunks whose task failed
    after its retries) and the summed worker ``seconds``."""
    from distributed import as_completed

    futs = [client.submit(run_chunk, ch, retries=retries, pure=False,
                          key=f"chunk-{ch[0]['design_id']}-{len(ch)}") for ch in chunks]
    tally = {"computed": 0, "failed": 0, "lost": 0, "seconds": 0.0}
    for fut in as_completed(futs):
        try:
            rows = fut.result()
        except Exception:  # the task failed after its retries (e.g. KilledWorker)
            tally["lost"] += 1
            fut.release()
            continue
        _write_chunk(out, rows)
        tally["computed"] += len(rows)
        tally["failed"] += sum(1 for r in rows if r["error"])
        tally["seconds"] += sum(r["seconds"] for r in rows)
        bar.advance(len(rows))
        fut.release()
    return tally


def pending(spec: SweepSpec, out) -> list[dict]:
    """The designs of ``spec`` not yet stored in ``out`` (what :func:`run_sweep` computes), in
    the order of :func:`expand`.

    Examples
    --------
    >>> import tempfile
    >>> spec = parse_spec({"random": {"count": 3, "seed": 1}})
    >>> with tempfile.TemporaryDirectory() as d:
    ...     len(pending(spec, d))
    3
    """
    return _not_stored(expand(spec), out)


def _not_stored(designs: list[dict], out) -> list[dict]:
    have = done_ids(out)
    return [d for d in designs if d["design_id"] not in have]


def run_sweep(spec: SweepSpec, out, *, workers: int | None = None, scheduler: str | None = None,
              progress=None, retries: int = 3, client=None) -> SweepResult:
    """Evaluate every design of ``spec`` not yet stored in ``out`` on a Dask cluster.

    Parameters
    ----------
    spec : SweepSpec
    out : path
        Output folder (created); one ``part-*.parquet`` per completed chunk.
    workers : int, optional
        Worker processes of the local cluster (default: the machine's cores); one thread each.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``); then no local cluster.
    progress : symswim.progress.Progress, optional
        Advanced by its whole ``total`` as the designs of this run are stored (the shared
        protocol of :mod:`symswim.progress`; ``None``: silent). The command builds a
        ``Progress(len(pending(spec, out)), ..., show_rate=True)``, which then counts designs.
        A bool is refused with an :class:`~symswim.errors.InputError`.
    retries : int
        Dask retries of a chunk whose worker died.
    client : distributed.Client, optional
        Use this client (tests, notebooks).

    Returns
    -------
    SweepResult

    Examples
    --------
    A progress bar is built by the caller (``enabled=True`` forces it on a non-terminal); the
    sweep itself starts a cluster, so it is not run here:

    >>> from symswim.progress import Progress
    >>> spec = parse_spec({"random": {"count": 8, "seed": 0}})
    >>> with Progress(len(pending(spec, "out")), "sweep", show_rate=True) as bar:
    ...     res = run_sweep(spec, "out", workers=2, progress=bar)  # doctest: +SKIP

    A bool is not a progress object (refused before any work):

    >>> run_sweep(spec, "out", progress=True)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: progress must be None or an object with total and ... not a bool...
    """
    from .progress import check, scaled

    check(progress)
    out = Path(out)
    _prepare_out(out)
    t0 = time.perf_counter()
    designs = expand(spec)
    todo = _not_stored(designs, out)
    chunks = _chunks(todo, spec.chunk_size)
    bar = scaled(progress, max(len(todo), 1))
    tally = {"computed": 0, "failed": 0, "lost": 0, "seconds": 0.0}
    n_workers = 0
    if chunks:
        own = _connect(scheduler, workers) if client is None else None
        client = client if own is None else own
        try:
            n_workers = len(client.scheduler_info()["workers"])
            _register_warm_up(client)
            tally = _gather_chunks(client, chunks, out, retries, bar)
        finally:
            if own is not None:
                _close(own)
    else:
        bar.advance(1)  # nothing to do: done
    seconds = time.perf_counter() - t0
    computed, failed, lost = tally["computed"], tally["failed"], tally["lost"]
    stats = {"chunk_size": spec.chunk_size,
             "design_seconds_mean": tally["seconds"] / computed if computed else math.nan,
             "rate": computed / seconds if seconds > 0 else math.nan}
    msg = (f"{len(designs)} designs: {len(designs) - len(todo)} already stored, {computed} "
           f"computed ({failed} with an error) in {seconds:.1f} s")
    if lost:
        msg += f"; {lost} chunk(s) lost after {retries} retries (re-run to retry them)"
    return SweepResult(lost == 0, msg, out, len(designs), len(designs) - len(todo), computed,
                       failed, lost, seconds, n_workers, stats)

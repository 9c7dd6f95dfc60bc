"""Sweep specifications: the TOML of a sweep (:func:`load_spec`, :func:`parse_spec`), its
expansion into designs (:func:`expand`) and their stable ids (:func:`design_id`).

A design is a small JSON-able dictionary; its ``design_id`` is a hash of its parameters and of
the evaluation version (stable across runs and machines).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..files import read_bytes, read_text
from ..kinematics import fibonacci_sphere
from ..tomlio import tomllib  # tomli on Python 3.10
from .budget import check_directions, check_spec

__all__ = ["EVAL_VERSION", "SHAPE_EVAL_VERSION", "CONJECTURE_VERSION", "SweepSpec",
           "fibonacci_sphere", "parse_spec", "load_spec", "canon", "design_id", "SHAPE_FIELDS",
           "expand", "spec_digest"]


#: Version of the evaluation: part of every design_id (bump when the meaning of a row changes).
#: The ``random`` family keeps 2 (its rows are versioned by :data:`CONJECTURE_VERSION`).
EVAL_VERSION = 2


#: Version of the evaluation of shape designs (helix, cluster, mesh): 3 since their ``n*`` is
#: :func:`symswim.bound.speed_bound` (all stationary points; version 2 used a grid and a
#: pattern search that can miss narrow peaks) and ``bistable`` is decided just below the
#: optimum (:func:`bistable_at`); 4 with ``other_v_ax_ratio``; 5 since ``Ma_stepout`` is the one
#: step-out definition of :func:`symswim.equilibria.stepout_mason` (to ``1e-6 sigma1``; the
#: sweep's own scan of version 4 was below it by up to 4e-4 relative at ``cos psi = 0``).
SHAPE_EVAL_VERSION = 5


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
        digests.append(hashlib.sha1(read_bytes(p, "mesh file")).hexdigest()[:12])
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
        n = _int(mg.get("n", 0), "n (the grid size)", w)
        check_directions(n, where)  # before the grid is made
        dirs = fibonacci_sphere(n).tolist()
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
    spec = SweepSpec(name=name, chunk_size=chunk, helix=helix, clusters=clusters, meshes=meshes,
                     random=rnd, magnetisation=magnetisation, driving=driving, record=record,
                     hydro=hydro)
    check_spec(spec, where)  # what it would cost, refused before any design runs
    return spec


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
    if not os.path.lexists(p):
        raise InputError(f"sweep spec not found: {path}")
    text = read_text(p, "sweep spec")  # a regular file within the input limit
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    except RecursionError:  # 10^5 nested arrays or inline tables
        raise InputError(f"{path}: invalid TOML: nested too deeply for the parser") from None
    except ValueError as exc:  # an integer of more than 4300 digits
        why = " ".join(str(exc).split(";")[0].split())
        raise InputError(f"{path}: invalid TOML: {why}") from None
    return parse_spec(data, where=str(path), base=p.parent)


def canon(v):
    if isinstance(v, float):
        return float(f"{v:.12g}")
    if isinstance(v, (list, tuple)):
        return [canon(x) for x in v]
    if isinstance(v, dict):
        return {k: canon(x) for k, x in sorted(v.items())}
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
    text = json.dumps(canon(d), sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def spec_digest(spec: SweepSpec) -> str:
    """The identity of a specification's study: SHA-1 (first 16 hex digits) of the canonical
    JSON of what defines its designs and their evaluation (every table; not ``name`` nor
    ``chunk_size``, which change neither; a mesh by its file's digest and scale, not its path,
    as in :func:`design_id`). A results folder belongs to one digest
    (:func:`symswim.sweep.store.claim`).

    Examples
    --------
    >>> a = parse_spec({"name": "a", "random": {"count": 3}})
    >>> spec_digest(a) == spec_digest(parse_spec({"name": "b", "chunk_size": 1,
    ...                                           "random": {"count": 3}}))
    True
    >>> spec_digest(a) == spec_digest(parse_spec({"random": {"count": 4}}))
    False
    """
    d = dataclasses.asdict(spec)
    del d["name"], d["chunk_size"]
    if d["meshes"] is not None:
        d["meshes"] = {k: v for k, v in d["meshes"].items() if k != "files"}
    d["versions"] = [EVAL_VERSION, SHAPE_EVAL_VERSION, CONJECTURE_VERSION]
    text = json.dumps(canon(d), sort_keys=True, separators=(",", ":"))
    return hashlib.sha1(text.encode()).hexdigest()[:16]


SHAPE_FIELDS = ("pitch", "helix_radius", "arc_length", "section_radius", "angle_deg", "beads",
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

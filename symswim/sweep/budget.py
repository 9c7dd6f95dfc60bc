"""What a sweep specification would cost, estimated and refused before any design runs.

A specification can ask for more than a machine holds or a worker finishes: 10^9 random
designs, a 1000 x 1000 x 1000 helix list, a magnetisation grid of 10^9 directions, a chain of a
million beads, 10^8 robustness samples, a regime-share grid of 10^10 points. Each is estimated
from the specification alone (counted, never expanded) and refused with one line that names
the specification key that lowers it:

* memory (against :func:`symswim.limits.memory_limit`, ``SYMSWIM_MEMORY_LIMIT``): the designs
  held by the run (:data:`DESIGN_BYTES` each), the magnetisation grid
  (:data:`DIRECTION_BYTES` a direction), the dense drag solve of the largest chain (72 N^2
  bytes for N panels, :mod:`symswim.hydro`'s estimate), the regime-share grid
  (:data:`SHARE_POINT_BYTES` a point);
* time of one design (against :data:`DESIGN_SECONDS_MAX`): the robustness samples
  (:data:`ROBUSTNESS_SAMPLE_SECONDS` each) and the share grid (:data:`SHARE_POINT_SECONDS` a
  point). A design is one Dask task's work in its chunk: a worker killed after hours loses them,
  and the retries repeat them.

The per-item costs were measured once, on swimmer A with the sweep's own calls (tracemalloc
peaks and ``time.perf_counter``, on a shared 2-core machine under load); they are lower
bounds of sorts: a request refused here would not have fitted or finished.
"""

from __future__ import annotations

import math

from ..errors import InputError
from ..limits import check_memory

__all__ = ["DESIGN_BYTES", "DIRECTION_BYTES", "SHARE_POINT_BYTES", "SHARE_POINT_SECONDS",
           "ROBUSTNESS_SAMPLE_SECONDS", "DESIGN_SECONDS_MAX", "check_directions",
           "check_panels", "check_design_time", "design_count", "check_spec"]

#: Bytes a design takes in a run: 763 B, the tracemalloc peak per design of
#: :func:`~symswim.sweep.expand` over 20 000 random designs (570 B kept), plus the stored-id
#: set, the list of the pending ones and the pickled task (98-131 B a design); rounded up.
DESIGN_BYTES = 1000.0

#: Bytes a direction of a ``grid`` magnetisation takes: 184 B, the tracemalloc peak per
#: direction of ``fibonacci_sphere(100000).tolist()``.
DIRECTION_BYTES = 184.0

#: Bytes a point of the regime-share grid takes: 1556-1566 B, the tracemalloc peak per point of
#: :func:`~symswim.sweep.analysis.bistable_share` on grids of 100 x 100 and 300 x 300.
SHARE_POINT_BYTES = 1556.0

#: Seconds a point of the regime-share grid takes: 17.5-20.9 us measured as above.
SHARE_POINT_SECONDS = 17.5e-6

#: Seconds a robustness sample takes (one re-optimised driving on the parametric chart):
#: 0.144-0.215 s over five tilted magnetisations of swimmer A; the lower end.
ROBUSTNESS_SAMPLE_SECONDS = 0.144

#: The most worker time one design may be estimated to need (one hour).
DESIGN_SECONDS_MAX = 3600.0


def check_directions(n: int, where: str) -> None:
    """Refuse a ``grid`` magnetisation of ``n`` directions that does not fit in memory.

    Examples
    --------
    >>> check_directions(100, "spec")
    >>> check_directions(10**12, "spec")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: spec: a magnetisation grid of 1e+12 directions ...
    """
    _memory(n * DIRECTION_BYTES, f"a magnetisation grid of {n:.3g} directions",
            "[magnetisation] n", where)


def check_panels(n_panels: float, what: str, key: str, where: str) -> None:
    """Refuse a shape whose dense drag solve (72 N^2 bytes for N panels, the estimate of
    :mod:`symswim.hydro`) does not fit; ``key`` lowers it.

    Examples
    --------
    >>> check_panels(1e8, "a chain of 10^6 beads", "beads", "spec [clusters]")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: spec [clusters]: a chain of 10^6 beads (1e+08 panels) needs ...
    """
    _memory(72.0 * float(n_panels) ** 2, f"{what} ({n_panels:.3g} panels)", key, where)


def check_design_time(seconds: float, what: str, key: str, where: str) -> None:
    """Refuse a design estimated at more than :data:`DESIGN_SECONDS_MAX` of worker time.

    Examples
    --------
    >>> check_design_time(10.0, "robustness", "robustness_samples", "spec [record]")
    >>> check_design_time(1e7, "1e8 robustness samples", "robustness_samples", "spec [record]")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: spec [record]: 1e8 robustness samples: about 1e+07 s of worker ...
    """
    if seconds > DESIGN_SECONDS_MAX:
        raise InputError(f"{where}: {what}: about {seconds:.3g} s of worker time a design, "
                         f"more than the {DESIGN_SECONDS_MAX:.0f} s one design may take: "
                         f"lower {key}")


def _memory(need: float, what: str, key: str, where: str) -> None:
    try:
        check_memory(need, what, key)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def _shape_counts(spec) -> dict:
    """The number of shapes of every family of ``spec``, by the keys that multiply them."""
    out = {}
    if spec.helix is not None:
        h = spec.helix
        out["[helix] pitch x helix_radius x arc_length x section_radius"] = math.prod(
            len(h[k] or [None]) for k in ("pitch", "helix_radius", "arc_length",
                                          "section_radius"))
    if spec.clusters is not None:
        c = spec.clusters
        out["[clusters] beads x angle_deg x dihedral_deg"] = sum(
            len(c["angle_deg"]) * (len(c["dihedral_deg"]) if n > 3 else 1) for n in c["beads"])
    if spec.meshes is not None:
        out["[meshes] files"] = len(spec.meshes["files"])
    if spec.random is not None:
        out["[random] count"] = spec.random["count"]
    return out


def design_count(spec) -> int:
    """The number of designs of ``spec`` (what :func:`~symswim.sweep.expand` gives), counted
    without expanding it.

    Examples
    --------
    >>> from symswim.sweep import expand, parse_spec
    >>> spec = parse_spec({"clusters": {"angle_deg": [90, 120], "beads": [3, 4],
    ...                                 "dihedral_deg": [180, 120]},
    ...                    "magnetisation": {"mode": "grid", "n": 3}})
    >>> design_count(spec), len(expand(spec))
    (18, 18)
    """
    dirs = spec.magnetisation["directions"]
    return sum(_shape_counts(spec).values()) * (1 if dirs is None else len(dirs))


def check_spec(spec, where: str) -> None:
    """Refuse, before any work, a specification whose run does not fit in memory or whose
    designs would each take more than :data:`DESIGN_SECONDS_MAX`, naming the key that lowers
    it (the checks of the chain panels and the grid directions come earlier, in
    :func:`~symswim.sweep.parse_spec`).

    Examples
    --------
    >>> from symswim.sweep import parse_spec
    >>> parse_spec({"random": {"count": 10**9}})
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: sweep spec: a sweep of 1e+09 designs needs about 1e+03 GB, ...
    """
    counts = _shape_counts(spec)
    keys = [k for k, v in sorted(counts.items(), key=lambda kv: -kv[1])]
    mode = spec.magnetisation["mode"]
    if mode != "optimal":
        keys.append(f"[magnetisation] {'n' if mode == 'grid' else 'directions'}")
    n = design_count(spec)
    _memory(n * DESIGN_BYTES, f"a sweep of {n:.3g} designs", " or ".join(keys), where)
    if spec.clusters is not None:
        beads = max(spec.clusters["beads"])
        panels = spec.hydro["panels"] * max(1.0, beads / 3)  # evaluate's panels per bead
        check_panels(panels, f"a chain of {beads} beads", "[clusters] beads", where)
    rec = spec.record
    if rec["bistable_share"]:
        points = rec["share_grid"][0] * rec["share_grid"][1]
        what = f"a regime-share grid of {points:.3g} points"
        _memory(points * SHARE_POINT_BYTES, what, "[record] share_grid", where)
        check_design_time(points * SHARE_POINT_SECONDS, what, "[record] share_grid", where)
    if rec["robustness_deg"] > 0:
        samples = rec["robustness_samples"]
        check_design_time(samples * ROBUSTNESS_SAMPLE_SECONDS,
                          f"{samples:.3g} robustness samples", "[record] robustness_samples",
                          where)

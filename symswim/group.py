"""Several swimmers, one field: joint maps, selective driving and steering to separate targets.

The group is *dilute*: the swimmers are far apart compared with their size, so there is no
hydrodynamic (or magnetic) interaction between them; each one obeys its own reduced dynamics
(:mod:`symswim.dynamics`) under the common uniform field.

Scalings (derivation in ``docs/group.md``)
------------------------------------------
Swimmer ``i`` has its own time scale ``t_c,i = eta l_i^3 / (|m_i| B)`` and length ``l_i``, so
one field rotating at ``f`` gives it the Mason number ``Ma_i = 2 pi f t_c,i``. The group is
described in the units of its *first* swimmer (the reference): ``Ma = Ma_0`` is the control,
time is in ``t_c,0`` and positions in ``l_0``. With ``r_i = Ma_i / Ma_0 = t_c,i / t_c,0`` and
``lambda_i = l_i / l_0`` (both from the swimmers' ``[physical]`` tables through
:meth:`symswim.swimmer.Physical.mason`; both 1 when no swimmer has physical data: the
swimmers then share one scaling),

* ``dq_i/dt = f_i(q_i, r_i Ma, cos psi) / r_i``  (``f_i`` the quaternion ODE of swimmer ``i``),
* ``dz_i/dt = (lambda_i / r_i) e3 . M12_i (m_i x B)`` (body components, swimmer ``i``'s units),

where ``z_i`` is the axial (``e_z``, the field's rotation axis) position in units ``l_0``;
the axial velocity does not depend on the field's phase. At a relative equilibrium the rate is
``(lambda_i / r_i) v_ax,i`` (tested against :mod:`symswim.equilibria` and against the lab
velocity of :mod:`symswim.dynamics`). Speeds in maps and results are given in both the
swimmer's own units (``v_ax``) and the group's (``v_ref = lambda_i v_ax / r_i``).

Capabilities
------------
:func:`load_group`
    A TOML file with ``[[swimmer]]`` entries (``file``, optional ``magnetisation``, ``label``).
:func:`joint_map`
    Over ``(Ma, cos psi)``: each swimmer's regime (counts), stable axial speeds and, where it
    has no stable equilibrium, the mean axial drift of the tumbling swimmer (batched
    simulation, time average over the second half of a long run).
:func:`selective_driving`
    Ipopt over the common driving and each swimmer's chart point: prescribed signs of the
    speeds with the smallest margin maximised, or one swimmer as fast as possible with the
    others below a speed; every swimmer stable with a margin (shifted Routh–Hurwitz).
:func:`time_allocation`
    The baseline of Amoudruz & Koumoutsakos (arXiv 2101.10628): constant drivings, one per
    swimmer, durations from the matrix of speeds; with step-out drivings as they do, or with
    symswim's selective drivings. Transients are included by simulation and corrected.
:func:`steer`
    Minimum-time steering of every swimmer to its own axial target with one shared
    piecewise-constant control: direct Radau collocation over the whole group, initialised
    from the best baseline, verified by independent simulation
    (:func:`symswim.dynamics.integrate`). For long targets (tens of body lengths) the phase
    formulation of :mod:`symswim.group_phase` (collocated transients, steady legs on stable
    equilibria).
:func:`steering_robustness`
    The returned control applied to perturbed swimmers (3 % on ``M12``, ``M22``, the
    magnetisation turned by 3 deg, as in the transition issue).
:func:`noisy_robustness`
    The returned control under thermal noise (Langevin dynamics of :mod:`symswim.noise`,
    each swimmer at its own Langevin number).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .chart import Chart
from .errors import InputError, SolverError
from .swimmer import Swimmer, load_swimmer
from .tomlio import loads, read

if TYPE_CHECKING:
    from os import PathLike

    from numpy.typing import ArrayLike

    from .swimmer import Physical

    #: ``(low, high)`` bounds of a control.
    Bounds = tuple[float, float]

__all__ = [
    "Member", "Group", "load_group", "group_names",
    "GroupMap", "joint_map",
    "MemberState", "SelectiveResult", "selective_driving", "DEFAULT_MARGIN", "parse_signs",
    "stepout_mason", "Baseline", "time_allocation", "start_states", "default_start",
    "GroupSimulation", "SteerResult", "steer", "simulate_group", "axial_rate", "reverse_sense",
    "radau_coefficients",
    "GroupRobustness", "steering_robustness", "perturbed",
    "SteerProblem", "steer_problem", "steer_baselines",
    "langevin_numbers", "NoisyRobustness", "noisy_robustness",
]

_GROUP_KEYS = {"name", "source", "swimmer", "notes"}
#: Default stability margin of the selective drivings (group time units ``1/t_c,0``): every
#: eigenvalue's real part ``<= -1e-4`` (relaxation in at most ``1e4 t_c``).
DEFAULT_MARGIN = 1e-4
_MEMBER_KEYS = {"file", "magnetisation", "label"}


# ----------------------------------------------------------------------------------------
# the group
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Member:
    """One swimmer of a group.

    Attributes
    ----------
    label : str
    swimmer : Swimmer
    ratio : float
        ``r = Ma_i / Ma_0 = t_c,i / t_c,0`` (1 without physical data).
    length_ratio : float
        ``lambda = l_i / l_0`` (1 without physical data).

    Examples
    --------
    >>> from symswim.group import load_group
    >>> m = load_group("A_pair").members[1]
    >>> m.label, m.swimmer.name, m.ratio, m.speed_factor
    ('A2', 'A', 1.0, 1.0)
    """

    label: str
    swimmer: Swimmer
    ratio: float = 1.0
    length_ratio: float = 1.0

    @property
    def speed_factor(self) -> float:
        """``lambda / r``: own-unit speed to group-unit speed (``l_0 / t_c,0``)."""
        return self.length_ratio / self.ratio


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Group:
    """A dilute group of swimmers in one uniform field (no interaction between them).

    Attributes
    ----------
    name, source : str
    members : tuple of Member
        The first one is the reference of the group's units.
    physical : bool
        Every swimmer has physical data (the ratios come from it).
    message : str
        How the swimmers' scalings relate (said by the commands).

    Examples
    --------
    >>> from symswim.group import load_group
    >>> g = load_group("A_pair")
    >>> len(g), g.labels, g.physical
    (2, ['A1', 'A2'], False)
    >>> g.ratios.tolist(), round(float(g.sigma1_ref().min()), 5)
    ([1.0, 1.0], 0.03032)
    >>> sorted(g.as_dict())
    ['message', 'name', 'physical', 'swimmers']
    >>> g.time_scale(5e-3)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: the group has no physical data; times are in units t_c
    """

    name: str
    source: str
    members: tuple
    physical: bool
    message: str

    def __post_init__(self):
        object.__setattr__(self, "_charts", {})

    def __len__(self):
        return len(self.members)

    @property
    def labels(self) -> list[str]:
        return [m.label for m in self.members]

    def chart(self, i: int) -> Chart:
        """The (cached) chart of swimmer ``i``."""
        c = self._charts.get(i)
        if c is None:
            c = self._charts[i] = Chart(self.members[i].swimmer)
        return c

    @property
    def ratios(self) -> np.ndarray:
        return np.array([m.ratio for m in self.members])

    @property
    def speed_factors(self) -> np.ndarray:
        return np.array([m.speed_factor for m in self.members])

    def sigma1_ref(self) -> np.ndarray:
        """``sigma1_i / r_i``: each swimmer's largest Mason number with equilibria, in the
        reference Mason number."""
        return np.array([self.chart(i).invariants.sigma1 / m.ratio
                         for i, m in enumerate(self.members)])

    def reference_physical(self) -> Physical | None:
        """The reference swimmer's :class:`~symswim.swimmer.Physical` or ``None``."""
        return getattr(self.members[0].swimmer, "physical", None) if self.physical else None

    def time_scale(self, field: float) -> float:
        """``t_c,0`` in seconds at field ``field`` [T] (physical data needed)."""
        ph = self.reference_physical()
        if ph is None:
            raise InputError("the group has no physical data; times are in units t_c")
        return ph.mason(field, 1.0) / (2 * math.pi)

    def frequency(self, Ma: float, field: float) -> float:
        """Field frequency [Hz] giving the reference Mason number ``Ma`` at ``field`` [T]."""
        return Ma / (2 * math.pi * self.time_scale(field))

    def as_dict(self) -> dict:
        return {"name": self.name, "physical": self.physical, "message": self.message,
                "swimmers": [{"label": m.label, "swimmer": m.swimmer.name,
                              "magnetisation": m.swimmer.magnetisation.tolist(),
                              "ratio": m.ratio, "length_ratio": m.length_ratio}
                             for m in self.members]}


def _groups_folder():
    return resources.files("symswim.problems") / "groups"


def group_names() -> list[str]:
    """Names of the group files shipped in ``problems/groups``.

    Returns
    -------
    list of str
        Sorted names, usable with :func:`load_group` (empty if the folder is missing).

    Examples
    --------
    >>> group_names()
    ['A_B_cluster', 'A_pair']
    """
    try:
        return sorted(p.name[:-5] for p in _groups_folder().iterdir() if p.name.endswith(".toml")
                      and p.is_file())
    except (FileNotFoundError, NotADirectoryError):
        return []


def _member_file(spec: str, base: Path | None):
    if base is not None:
        cand = base / spec
        if cand.is_file():
            return cand
    return spec


def load_group(spec: str | PathLike) -> Group:
    """Load a group by shipped name (:func:`group_names`) or from a TOML file.

    Format::

        name = "two copies of A"
        [[swimmer]]
        file = "A"                          # shipped name, or a path (relative to this file)
        magnetisation = [0.6755, -0.7369, 0.0245]   # optional: vector or name
        label = "A1"                        # optional (default: the swimmer's name, numbered)

    Every swimmer must have a ``[physical]`` table, or none: with physical data each
    swimmer's Mason number follows from the common field and frequency, without it the
    swimmers share one scaling (``Ma`` and lengths are the same for all).

    Parameters
    ----------
    spec : str or path-like
        A name from :func:`group_names` or the path of a group TOML file.

    Returns
    -------
    Group

    Raises
    ------
    symswim.errors.InputError
        No such file or shipped group, or a malformed file (unknown keys, more than 8
        swimmers, duplicate labels, physical data for some swimmers only).

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> g.name, g.labels, [m.swimmer.magnetisation.round(3).tolist() for m in g.members]
    ('A_pair', ['A1', 'A2'], [[0.676, -0.737, 0.025], [0.0, 0.707, 0.707]])
    >>> load_group("no_such_group")
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: no group file 'no_such_group' and no shipped group of that name
    (shipped: A_B_cluster, A_pair)
    """
    spec = str(spec)
    base = None
    if spec in group_names():
        res = _groups_folder() / f"{spec}.toml"
        where = f"shipped group {spec!r}"
        data = loads(res.read_text(encoding="utf-8"), where=where)
        base = Path(str(res)).parent
    else:
        path = Path(spec)
        if not path.exists():
            names = ", ".join(group_names()) or "none"
            raise InputError(f"no group file {spec!r} and no shipped group of that name "
                             f"(shipped: {names})")
        # one reader for TOML files: a folder, an unreadable or non-UTF-8 file, invalid TOML
        data = read(path, what="group file")
        where = spec
        base = path.resolve().parent
    return group_from_dict(data, where=where, base=base)


def group_from_dict(data, *, where: str = "group data", base: Path | None = None) -> Group:
    """Group from the parsed contents of a group TOML file (see :func:`load_group`)."""
    unknown = set(data) - _GROUP_KEYS
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
    entries = data.get("swimmer")
    if not isinstance(entries, list) or not entries or not all(isinstance(e, dict)
                                                               for e in entries):
        raise InputError(f"{where}: needs at least one [[swimmer]] table")
    if len(entries) > 8:
        raise InputError(f"{where}: at most 8 swimmers, got {len(entries)}")
    swimmers, labels = [], []
    for k, e in enumerate(entries):
        bad = set(e) - _MEMBER_KEYS
        if bad:
            raise InputError(f"{where}: swimmer {k + 1}: unknown key(s) {', '.join(sorted(bad))}")
        if not isinstance(e.get("file"), str) or not e["file"]:
            raise InputError(f"{where}: swimmer {k + 1}: 'file' must be a swimmer name or path")
        mag = e.get("magnetisation")
        if mag is not None and not isinstance(mag, (str, list)):
            raise InputError(f"{where}: swimmer {k + 1}: 'magnetisation' must be 3 numbers or "
                             "a name")
        try:
            sw = load_swimmer(_member_file(e["file"], base), magnetisation=mag)
        except InputError as exc:
            raise InputError(f"{where}: swimmer {k + 1}: {exc}") from None
        label = e.get("label")
        if label is not None and (not isinstance(label, str) or not label.strip()):
            raise InputError(f"{where}: swimmer {k + 1}: 'label' must be a non-empty string")
        swimmers.append(sw)
        labels.append(label.strip() if label else None)
    names = [s.name for s in swimmers]
    for k, lab in enumerate(labels):
        if lab is None:
            labels[k] = names[k] if names.count(names[k]) == 1 else f"{names[k]}{k + 1}"
    if len(set(labels)) != len(labels):
        raise InputError(f"{where}: labels must be distinct, got {', '.join(labels)}")
    phys = [getattr(s, "physical", None) for s in swimmers]
    has = [p is not None for p in phys]
    if any(has) and not all(has):
        missing = ", ".join(lab for lab, h in zip(labels, has) if not h)
        raise InputError(f"{where}: either every swimmer has a [physical] table or none "
                         f"(missing for {missing})")
    if all(has):
        base_ma = phys[0].mason(1.0, 1.0)
        members = tuple(Member(label=lab, swimmer=s, ratio=p.mason(1.0, 1.0) / base_ma,
                               length_ratio=p.length / phys[0].length)
                        for lab, s, p in zip(labels, swimmers, phys))
        msg = (f"Mason numbers from the common field and frequency through each swimmer's "
               f"physical data; Ma is the reference swimmer {labels[0]!r}'s, time in its "
               f"t_c, positions in its length l")
        physical = True
    else:
        members = tuple(Member(label=lab, swimmer=s) for lab, s in zip(labels, swimmers))
        msg = ("no physical data: the swimmers share one scaling (the same Ma, t_c and l for "
               "all)")
        physical = False
    return Group(name=str(data.get("name", Path(where).stem)), source=str(data.get("source", "")),
                 members=members, physical=physical, message=msg)


# ----------------------------------------------------------------------------------------
# joint maps
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class GroupMap:
    """Joint map over ``(Ma, cos psi)`` (``Ma`` the reference swimmer's).

    Arrays have shape ``(n_swimmers, n_cos_psi, n_Ma)`` (row = cos psi); speeds in the
    group's units ``l_0 / t_c,0``.

    Attributes
    ----------
    Ma, cos_psi : ndarray
    count, stable_count : ndarray of int
    v_hi, v_lo : ndarray
        Largest and smallest axial speed over the stable equilibria (NaN where none).
    drift : ndarray
        Mean axial drift of the swimmer where it has no stable equilibrium (NaN elsewhere):
        the time average of ``dz/dt`` over the second half of a simulation of length
        ``t_drift`` (own units) from the identity orientation.
    t_drift : ndarray (n_swimmers,)
    still : float
        Speeds with ``|v| <= still`` count as "nearly still".
    selective : ndarray of int (n_swimmers, n_swimmers, n_cos_psi, n_Ma)
        ``selective[i, j]`` is 1 where swimmer ``i`` swims forward on every stable branch
        (or drifts forward) while ``j`` swims backward or stays nearly still on every branch.
    labels : list of str

    Examples
    --------
    >>> from symswim.group import joint_map, load_group
    >>> gm = joint_map(load_group("A_pair"), [0.005, 0.02], [0.0, 0.5], drift=False)
    >>> gm.stable_count.shape, gm.stable_count[0].tolist()
    ((2, 2, 2), [[1, 2], [0, 0]])
    >>> lo, hi = gm.speeds()
    >>> bool(lo.shape == gm.v_lo.shape), sorted(gm.npz_arrays())[:4]
    (True, ['Ma', 'cos_psi', 'count', 'drift'])
    """

    success: bool
    message: str
    Ma: np.ndarray
    cos_psi: np.ndarray
    count: np.ndarray
    stable_count: np.ndarray
    v_hi: np.ndarray
    v_lo: np.ndarray
    drift: np.ndarray
    t_drift: np.ndarray
    still: float
    selective: np.ndarray
    labels: list

    def speeds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)``: the range of speeds reachable at each point (stable branches, or
        the drift)."""
        lo = np.where(np.isfinite(self.v_lo), self.v_lo, self.drift)
        hi = np.where(np.isfinite(self.v_hi), self.v_hi, self.drift)
        return lo, hi

    def npz_arrays(self) -> dict:
        return {"Ma": self.Ma, "cos_psi": self.cos_psi, "count": self.count,
                "stable_count": self.stable_count, "v_hi": self.v_hi, "v_lo": self.v_lo,
                "drift": self.drift, "selective": self.selective,
                "labels": np.array(self.labels), "still": np.array(self.still)}


def _drift(member: Member, Ma_own, cp, t_end):
    """Mean axial drift (own units) of a batch of constant drivings from the identity."""
    from .dynamics import integrate

    n = Ma_own.size
    q0 = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    res = integrate(member.swimmer, q0, Ma=Ma_own, cos_psi=cp, t_end=t_end,
                    t_eval=[0.5 * t_end], rtol=1e-6, atol=1e-9)
    z = res.x[:, :, 2]
    return (z[:, -1] - z[:, 0]) / (0.5 * t_end), bool(np.all(res.success))


def joint_map(group: Group, Ma: ArrayLike, cos_psi: ArrayLike, *, drift: bool = True,
              t_drift: float | None = None, still: float | None = None) -> GroupMap:
    """Every swimmer's regime, stable speeds and tumbling drift over a grid.

    Parameters
    ----------
    group : Group
    Ma, cos_psi : 1-D arrays
        Reference Mason numbers (``>= 0``) and cosines of the cone angle.
    drift : bool
        Simulate the drift where a swimmer has no stable equilibrium (else NaN there).
    t_drift : float, optional
        Simulation length in each swimmer's own time (default ``60 pi / Ma_low``, with
        ``Ma_low`` the smallest own Mason number to simulate, capped at ``2e4``): tens of
        tumbling periods.
    still : float, optional
        Threshold of "nearly still" (group units); default 10 % of the largest stable speed
        over the map.

    Returns
    -------
    GroupMap
        ``success`` is False if a drift simulation stopped early.

    Raises
    ------
    symswim.errors.InputError
        An empty ``Ma`` or ``cos_psi``.

    Notes
    -----
    With ``drift=True`` the map simulates every point where a swimmer tumbles, which takes
    seconds on a fine grid; the example keeps a 2 x 2 grid and a short ``t_drift``.

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> gm = joint_map(g, [0.01, 0.05], [0.0, 0.5], t_drift=200.0)
    >>> gm.stable_count[:, 0].tolist()
    [[1, 0], [1, 0]]
    >>> bool(gm.v_hi[1, 0, 0] < 0 < gm.drift[0, 0, 1])
    True
    >>> np.round(gm.drift[:, 0, 1], 5).tolist(), gm.t_drift.tolist(), gm.success
    ([0.00014, -3e-05], [200.0, 200.0], True)
    >>> joint_map(g, [], [0.0])
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: the map needs at least one Ma and one cos psi
    """
    from .equilibria import solve_batch

    Ma = np.asarray(Ma, dtype=float).reshape(-1)
    cp = np.asarray(cos_psi, dtype=float).reshape(-1)
    if Ma.size < 1 or cp.size < 1:
        raise InputError("the map needs at least one Ma and one cos psi")
    MM, CC = np.meshgrid(Ma, cp)
    n = len(group)
    shape = (n,) + MM.shape
    count = np.zeros(shape, int)
    scount = np.zeros(shape, int)
    v_hi = np.full(shape, np.nan)
    v_lo = np.full(shape, np.nan)
    dr = np.full(shape, np.nan)
    t_used = np.zeros(n)
    ok = True
    for i, m in enumerate(group.members):
        b = solve_batch(group.chart(i), m.ratio * MM, CC)
        count[i], scount[i] = b.count, b.stable_count
        v = np.where(b.stable, b.v_ax, np.nan) * m.speed_factor
        has = b.stable_count > 0
        with np.errstate(invalid="ignore"):
            v_hi[i] = np.where(has, np.nanmax(np.where(has[..., None], v, 0.0), axis=-1), np.nan)
            v_lo[i] = np.where(has, np.nanmin(np.where(has[..., None], v, 0.0), axis=-1), np.nan)
        todo = (~has) & (MM > 0)
        if drift and np.any(todo):
            Mo = m.ratio * MM[todo]
            T = t_drift if t_drift is not None else min(60 * math.pi / float(Mo.min()), 2e4)
            d, good = _drift(m, Mo, CC[todo], T)
            ok &= good
            dr[i][todo] = d * m.speed_factor
            t_used[i] = T
    if still is None:
        vmax = np.nanmax(np.abs(np.concatenate([v_hi.ravel(), v_lo.ravel(), [0.0]])))
        still = 0.1 * float(vmax)
    still = float(still)
    lo = np.where(np.isfinite(v_lo), v_lo, dr)
    hi = np.where(np.isfinite(v_hi), v_hi, dr)
    sel = np.zeros((n, n) + MM.shape, int)
    with np.errstate(invalid="ignore"):
        fwd = lo > still
        back = hi <= still
        for i in range(n):
            for j in range(n):
                if i != j:
                    sel[i, j] = (fwd[i] & back[j]).astype(int)
    return GroupMap(success=ok, message="ok" if ok else "some drift simulations stopped early",
                    Ma=Ma, cos_psi=cp, count=count, stable_count=scount, v_hi=v_hi, v_lo=v_lo,
                    drift=dr, t_drift=t_used, still=still, selective=sel, labels=group.labels)


# ----------------------------------------------------------------------------------------
# selective driving
# ----------------------------------------------------------------------------------------
def parse_signs(text: str, n: int) -> tuple[int, ...]:
    """``"+,-,0"`` -> ``(1, -1, 0)``; one sign per swimmer.

    Parameters
    ----------
    text : str
        Comma-separated signs from ``+``, ``-``, ``0``.
    n : int
        The number of swimmers.

    Returns
    -------
    tuple of int

    Raises
    ------
    symswim.errors.InputError
        Not ``n`` signs, an unknown sign, or no swimmer moving.

    Examples
    --------
    >>> parse_signs("+, -,0", 3)
    (1, -1, 0)
    >>> parse_signs("+,x", 2)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: --signs must be 2 comma-separated signs from +, -, 0, got '+,x'
    >>> parse_signs("0,0", 2)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: --signs: at least one swimmer must move (+ or -)
    """
    parts = [p.strip() for p in str(text).split(",")]
    table = {"+": 1, "-": -1, "0": 0}
    if len(parts) != n or not all(p in table for p in parts):
        raise InputError(f"--signs must be {n} comma-separated signs from +, -, 0, got {text!r}")
    signs = tuple(table[p] for p in parts)
    if all(s == 0 for s in signs):
        raise InputError("--signs: at least one swimmer must move (+ or -)")
    return signs


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class MemberState:
    """One swimmer at a common driving.

    ``v_ax`` in the swimmer's own units, ``v_ref`` in the group's; ``Ma`` its own Mason
    number; ``margin`` = minus the largest real part of its eigenvalues (own time units);
    ``stable`` from numpy eigenvalues; ``residual`` of the six equilibrium equations.

    Examples
    --------
    >>> from symswim.group import load_group, selective_driving
    >>> r = selective_driving(load_group("A_pair"), signs=(1, -1), n_grid=(21, 21), n_starts=2)
    >>> s = r.swimmers[1]
    >>> s.label, s.stable, s.v_ref < 0, s.residual < 1e-8
    ('A2', True, True, True)
    >>> sorted(s.as_dict())
    ['Ma', 'label', 'margin', 'phi', 'quaternion', 'residual', 'stable', 'theta', 'v_ax',
    'v_ref']
    """

    label: str
    Ma: float
    v_ax: float
    v_ref: float
    stable: bool
    theta: float
    phi: float
    margin: float
    quaternion: np.ndarray
    residual: float

    def as_dict(self) -> dict:
        return {"label": self.label, "Ma": self.Ma, "v_ax": self.v_ax, "v_ref": self.v_ref,
                "stable": self.stable, "theta": self.theta, "phi": self.phi,
                "margin": self.margin, "quaternion": self.quaternion.tolist(),
                "residual": self.residual}


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class SelectiveResult:
    """A selective driving.

    Attributes
    ----------
    success, message
    Ma, cos_psi : float
        The common driving (``Ma`` the reference swimmer's).
    objective : float
        The smallest signed speed margin (signs mode, group units) or the fast swimmer's
        speed (fast mode).
    swimmers : tuple of MemberState
    grid_objective : float
        The best objective found on the dense grid of stable equilibria (``solve_batch``),
        the independent check: ``objective >= grid_objective`` up to the grid's resolution.
    mode : str
    signs : tuple or None
    n_starts : int

    Examples
    --------
    >>> from symswim.group import load_group, selective_driving
    >>> r = selective_driving(load_group("A_pair"), signs=(1, -1), n_grid=(21, 21), n_starts=2)
    >>> r.success, r.mode, r.signs, r.objective >= r.grid_objective
    (True, 'signs', (1, -1), True)
    >>> sorted(r.as_dict())
    ['Ma', 'cos_psi', 'grid_objective', 'message', 'mode', 'n_starts', 'objective', 'signs',
    'stability_margin', 'success', 'swimmers']
    """

    success: bool
    message: str
    Ma: float
    cos_psi: float
    objective: float
    swimmers: tuple
    grid_objective: float
    mode: str
    signs: tuple | None
    stability_margin: float
    n_starts: int

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "Ma": self.Ma,
                "cos_psi": self.cos_psi, "objective": self.objective,
                "grid_objective": self.grid_objective, "mode": self.mode,
                "signs": None if self.signs is None else list(self.signs),
                "stability_margin": self.stability_margin, "n_starts": self.n_starts,
                "swimmers": [s.as_dict() for s in self.swimmers]}


def _objective_grid(mode, signs, fast, below, still_frac, V):
    """Objective at grid combinations; ``V`` (..., n) group-unit speeds; -inf if infeasible."""
    if mode == "signs":
        s = np.asarray(signs)
        moving = s != 0
        t = np.min(np.where(moving, s * V, np.inf), axis=-1)
        if np.any(~moving):
            still_v = np.max(np.where(~moving, np.abs(V), 0.0), axis=-1)
            t = np.where(still_v <= still_frac * np.maximum(t, 0), t, -np.inf)
        return t
    others = np.delete(np.abs(V), fast, axis=-1)
    val = np.abs(V[..., fast])
    return np.where(np.all(others <= below, axis=-1), val, -np.inf)


def _grid_starts(group, Ma_grid, cp_grid, margin, mode, signs, fast, below, still_frac,
                 n_starts, bbox=None, every_branch=False):
    """Best combinations of stable equilibria on a grid (one per swimmer)."""
    import itertools

    from .equilibria import solve_batch

    MM, CC = np.meshgrid(Ma_grid, cp_grid)
    n = len(group)
    per = []
    for i, m in enumerate(group.members):
        b = solve_batch(group.chart(i), m.ratio * MM, CC, eigenvalues=True)
        ok = b.stable & (np.max(b.eigenvalues.real, axis=-1) <= -margin * m.ratio)
        if every_branch:  # keep only the worst stable branch for the prescribed sign
            sv = np.where(b.stable, (signs[i] if signs[i] else -1) * np.where(
                signs[i] != 0, b.v_ax, np.abs(b.v_ax)), np.inf)
            ok &= sv <= np.min(sv, axis=-1, keepdims=True)
        per.append((b, ok, m.speed_factor))
    cands = []
    feas = np.zeros(MM.shape, bool)
    slots = [range(8)] * n
    for combo in itertools.product(*slots):
        okc = np.ones(MM.shape, bool)
        V = np.empty(MM.shape + (n,))
        for i, k in enumerate(combo):
            b, ok, f = per[i]
            okc &= ok[..., k]
            V[..., i] = np.where(ok[..., k], b.v_ax[..., k] * f, 0.0)
        if not okc.any():
            continue
        obj = np.where(okc, _objective_grid(mode, signs, fast, below, still_frac, V), -np.inf)
        feas |= np.isfinite(obj)
        if bbox is not None:
            continue
        for flat in np.argsort(obj, axis=None)[::-1][:n_starts]:
            r, c = np.unravel_index(flat, MM.shape)
            if np.isfinite(obj[r, c]):
                th = [per[i][0].theta[r, c, k] for i, k in enumerate(combo)]
                ph = [per[i][0].phi[r, c, k] for i, k in enumerate(combo)]
                cands.append((float(obj[r, c]), float(MM[r, c]), float(CC[r, c]), th, ph))
    cands.sort(key=lambda x: -x[0])
    if bbox is not None:
        bbox[:] = []
        if feas.any():
            r_, c_ = np.nonzero(feas)
            bbox += [float(Ma_grid[max(c_.min() - 1, 0)]), float(Ma_grid[min(c_.max() + 1,
                                                                            Ma_grid.size - 1)]),
                     float(cp_grid[max(r_.min() - 1, 0)]), float(cp_grid[min(r_.max() + 1,
                                                                           cp_grid.size - 1)])]
    # keep distinct drivings
    out = []
    for c in cands:
        if all(abs(c[1] - o[1]) + abs(c[2] - o[2]) > 1e-9 or
               np.max(np.abs(np.subtract(c[3], o[3]))) > 1e-6 for o in out):
            out.append(c)
        if len(out) >= n_starts:
            break
    return out


def _selective_solver(group, mode, signs, fast, still_frac):
    import casadi as ca

    from .optimise import IPOPT_OPTIONS, shifted_routh

    n = len(group)
    th = ca.MX.sym("theta", n)
    ph = ca.MX.sym("phi", n)
    Ma = ca.MX.sym("Ma")
    cp = ca.MX.sym("cp")
    t = ca.MX.sym("t")
    p = ca.MX.sym("p", 3)  # (margin delta, v_scale, below)
    delta, vs, below = p[0], p[1], p[2]
    g, lbg, ubg = [], [], []
    V = []
    for i, m in enumerate(group.members):
        ch = group.chart(i)
        Ma_i, cp_i, _, _ = ch.chart(th[i], ph[i])
        g += [Ma_i - m.ratio * Ma, cp_i - cp]
        lbg += [0.0, 0.0]
        ubg += [0.0, 0.0]
        _, a2, a1, a0 = ch.stability(th[i], ph[i])
        sc = ch.invariants.sigma1
        b2, b0, h = shifted_routh(a2, a1, a0, delta * m.ratio)
        g += [b2 / sc, b0 / sc**3, h / sc**3]
        lbg += [0.0, 0.0, 0.0]
        ubg += [ca.inf, ca.inf, ca.inf]
        V.append(ch.velocity(th[i], ph[i])[0] * m.speed_factor / vs)
    if mode == "signs":
        for i, s in enumerate(signs):
            if s != 0:
                g.append(s * V[i] - t)
                lbg.append(0.0)
                ubg.append(ca.inf)
        for i, s in enumerate(signs):
            if s == 0:
                g.append(V[i] ** 2 - (still_frac * t) ** 2)
                lbg.append(-ca.inf)
                ubg.append(0.0)
        f = -t
    else:
        for i in range(n):
            if i != fast:
                g.append(V[i] ** 2 - (below / vs) ** 2)
                lbg.append(-ca.inf)
                ubg.append(0.0)
        g.append(V[fast] ** 2 - t ** 2)
        lbg.append(0.0)
        ubg.append(ca.inf)
        f = -t
    x = ca.vertcat(th, ph, Ma, cp, t)
    nlp = {"x": x, "p": p, "f": f, "g": ca.vertcat(*g)}
    opts = dict(IPOPT_OPTIONS)
    opts["ipopt.max_iter"] = 200
    solver = ca.nlpsol("selective", "ipopt", nlp, opts)
    return solver, np.array(lbg, dtype=float), np.array(ubg, dtype=float)


def _member_state(group, i, theta, phi, Ma, cp):
    from .equilibria import equilibria_at
    from .optimise import check_equilibrium

    m = group.members[i]
    e = equilibria_at(group.chart(i), [theta], [phi])[0]
    res, ev = check_equilibrium(m.swimmer.M22, m.swimmer.magnetisation, m.ratio * Ma, cp,
                                e.e3, e.B)
    marg = -float(np.max(ev.real))
    return MemberState(label=m.label, Ma=m.ratio * Ma, v_ax=e.v_ax, v_ref=e.v_ax * m.speed_factor,
                       stable=bool(marg > 0), theta=e.theta, phi=e.phi, margin=marg,
                       quaternion=e.quaternion, residual=res)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _SelectiveSpec:
    """A checked separation objective of :func:`selective_driving`."""

    mode: str
    signs: tuple | None
    fast: int | None
    below: float
    margin: float
    still_frac: float
    every_branch: bool


def _selective_spec(n, signs, fast, below, margin, still_frac, every_branch) -> _SelectiveSpec:
    if signs is not None:
        signs = tuple(int(s) for s in signs)
        if len(signs) != n or any(s not in (-1, 0, 1) for s in signs):
            raise InputError(f"signs must be {n} values from +1, -1, 0")
        if all(s == 0 for s in signs):
            raise InputError("at least one swimmer must move (+ or -)")
        mode = "signs"
    elif fast is not None:
        if not (0 <= int(fast) < n):
            raise InputError(f"--fast must be a swimmer index 1..{n}")
        fast = int(fast)
        if below is None or not (below >= 0 and math.isfinite(below)):
            raise InputError("the fast mode needs --below >= 0 (a speed, group units)")
        mode = "fast"
    else:
        raise InputError("give signs or a fast swimmer")
    if not (margin >= 0 and math.isfinite(margin)):
        raise InputError(f"the stability margin must be >= 0, got {margin}")
    if every_branch and mode != "signs":
        raise InputError("every_branch goes with signs")
    return _SelectiveSpec(mode=mode, signs=signs, fast=fast,
                          below=0.0 if below is None else float(below), margin=float(margin),
                          still_frac=float(still_frac), every_branch=bool(every_branch))


def _selective_starts(group, spec, bounds, n_grid, n_starts):
    """Two grid levels: a coarse grid over the bounds finds where every swimmer can be stable
    with the required speeds; a fine grid over that box gives the Ipopt starts."""
    lo, hi, clo, chi = bounds
    Ma_grid = np.linspace(max(lo, 1e-6 * hi), hi, int(n_grid[0]))
    cp_grid = np.linspace(clo, chi, int(n_grid[1]))
    args = (spec.margin, spec.mode, spec.signs, spec.fast, spec.below, spec.still_frac,
            n_starts)
    bbox: list = []
    _grid_starts(group, Ma_grid, cp_grid, *args, bbox=bbox, every_branch=spec.every_branch)
    if bbox:
        Ma_grid = np.linspace(max(bbox[0], 1e-6 * hi), bbox[1], int(n_grid[0]))
        cp_grid = np.linspace(bbox[2], bbox[3], int(n_grid[1]))
    starts = _grid_starts(group, Ma_grid, cp_grid, *args, every_branch=spec.every_branch)
    if not starts:
        raise InputError("no point of the grid has every swimmer stable with the required "
                         "signs/speeds (try other bounds, a smaller margin or other signs)")
    return starts


def _worst_branch_objective(group, spec, Ma, cp):
    """Signs mode, every branch: the objective over the worst stable branch of each swimmer
    (:func:`symswim.equilibria.solve`); ``None`` if a stable branch lacks the margin."""
    from .equilibria import solve

    Vw = []
    for i, mm in enumerate(group.members):
        stable = solve(group.chart(i), mm.ratio * Ma, cp).stable
        vs_i = [e.v_ax * mm.speed_factor for e in stable
                if -np.max(e.eigenvalues.real) >= spec.margin * mm.ratio * (1 - 1e-9)]
        if not vs_i or len(vs_i) != len(stable):
            return None
        sgn = spec.signs[i]
        Vw.append(sgn * min(sgn * v for v in vs_i) if sgn else max(vs_i, key=abs))
    obj = float(_objective_grid(spec.mode, spec.signs, spec.fast, spec.below,
                                spec.still_frac * (1 + 1e-6), np.array(Vw)[None, :])[0])
    return obj if np.isfinite(obj) and obj > 0 else None


def _polish(group, spec, solver, lbg, ubg, bounds, start, vs):
    """One Ipopt start, re-checked with numpy eigenvalues and the six equilibrium equations:
    ``(objective, Ma, cos psi, states)`` or ``None``."""
    import casadi as ca

    n = len(group)
    lo, hi, clo, chi = bounds
    obj0, Ma0, cp0, th0, ph0 = start
    lbx = np.concatenate([np.full(n, -ca.inf), np.zeros(n), [lo, clo, -ca.inf]])
    ubx = np.concatenate([np.full(n, ca.inf), np.full(n, math.pi), [hi, chi, ca.inf]])
    sol = solver(x0=np.concatenate([th0, ph0, [Ma0, cp0, obj0 / vs]]),
                 p=[spec.margin * (1 + 1e-2), vs, spec.below], lbx=lbx, ubx=ubx, lbg=lbg,
                 ubg=ubg)
    x = np.asarray(sol["x"]).reshape(-1)
    g = np.asarray(sol["g"]).reshape(-1)
    if float(np.max(np.maximum(lbg - g, 0) + np.maximum(g - ubg, 0))) > 1e-7:
        return None
    Ma, cp = float(x[2 * n]), float(x[2 * n + 1])
    states = [_member_state(group, i, x[i], x[n + i], Ma, cp) for i in range(n)]
    V = np.array([s.v_ref for s in states])
    obj = float(_objective_grid(spec.mode, spec.signs, spec.fast, spec.below * (1 + 1e-6),
                                spec.still_frac * (1 + 1e-6), V[None, :])[0])
    stable = all(s.margin >= spec.margin * group.members[i].ratio * (1 - 1e-9)
                 for i, s in enumerate(states))
    if not (stable and np.isfinite(obj)):
        return None
    if spec.every_branch:
        obj = _worst_branch_objective(group, spec, Ma, cp)
        if obj is None:
            return None
    return obj, Ma, cp, states


def selective_driving(group: Group, *, signs: Sequence[int] | None = None,
                      fast: int | None = None, below: float | None = None,
                      margin: float = DEFAULT_MARGIN, Ma_bounds: Bounds | None = None,
                      cos_psi_bounds: Bounds = (-1.0, 1.0), still_frac: float = 0.1,
                      n_grid: tuple[int, int] = (121, 121), n_starts: int = 8,
                      every_branch: bool = False) -> SelectiveResult:
    """The best common driving for a separation objective, every swimmer stable.

    Parameters
    ----------
    signs : sequence of {+1, -1, 0}
        Signs mode: maximise ``t`` with ``s_i v_i >= t`` for ``s_i = +-1`` and
        ``|v_i| <= still_frac t`` for ``s_i = 0`` (speeds in the group's units).
    fast, below : int, float
        Fast mode (instead of ``signs``): maximise ``|v_fast|`` with ``|v_j| <= below`` for
        the others.
    margin : float
        Stability margin ``delta >= 0`` in the group's time units: every eigenvalue of each
        swimmer's ``A`` has real part ``<= -delta r_i`` in its own units (shifted
        Routh–Hurwitz, :func:`symswim.optimise.shifted_routh`). Default
        :data:`DEFAULT_MARGIN`: with ``delta = 0`` the optimum typically sits on a Hopf
        curve (marginally stable), which no experiment would use.
    Ma_bounds, cos_psi_bounds : pairs
        Bounds of the common driving (``Ma`` the reference's; default up to the largest
        ``sigma1_i / r_i``).
    n_grid : (int, int)
        The dense grid of ``(Ma, cos psi)`` whose best stable combinations start Ipopt and
        check its answer: over the bounds, then over the box of the feasible points.
    n_starts : int
        Ipopt starts (the grid's best distinct combinations).
    every_branch : bool
        Signs mode: the margin counts the *worst* stable branch of each swimmer (so that the
        signs hold whichever branch a bistable swimmer lands on): on the grid the worst
        branch is taken, Ipopt polishes it, and its optima are re-evaluated over every stable
        equilibrium (:func:`symswim.equilibria.solve`).

    Returns
    -------
    SelectiveResult
        ``success`` is False if Ipopt found no feasible point (the grid's best point is then
        returned) or did worse than the grid.

    Raises
    ------
    symswim.errors.InputError
        Bad signs, bounds or margin, or no grid point with every swimmer stable as required.

    Examples
    --------
    A 21 x 21 grid and two starts (the default grid: about 1 s, the same digits):

    >>> g = load_group("A_pair")
    >>> r = selective_driving(g, signs=(1, -1), n_grid=(21, 21), n_starts=2)
    >>> r.success, r.message
    (True, 'optimal (not worse than the dense grid)')
    >>> round(r.Ma, 4), round(r.cos_psi, 3), round(r.objective, 6)
    (0.025, -0.07, 0.000709)
    >>> [round(s.v_ref, 6) for s in r.swimmers]
    [0.000718, -0.000709]
    >>> selective_driving(g, signs=(1, 1, 1))
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: signs must be 2 values from +1, -1, 0
    """
    n = len(group)
    spec = _selective_spec(n, signs, fast, below, margin, still_frac, every_branch)
    s1 = group.sigma1_ref()
    lo, hi = (0.0, float(s1.max())) if Ma_bounds is None else map(float, Ma_bounds)
    clo, chi = map(float, cos_psi_bounds)
    if not (0 <= lo < hi) or not (-1 <= clo < chi <= 1):
        raise InputError("bounds must be increasing, Ma >= 0 and cos psi in [-1, 1]")
    bounds = (lo, hi, clo, chi)
    starts = _selective_starts(group, spec, bounds, n_grid, n_starts)
    grid_best = starts[0][0]
    solver, lbg, ubg = _selective_solver(group, spec.mode, spec.signs, spec.fast,
                                         spec.still_frac)
    best = None
    for st in starts:
        cand = _polish(group, spec, solver, lbg, ubg, bounds, st, max(abs(grid_best), 1e-12))
        if cand is not None and (best is None or cand[0] > best[0]):
            best = cand
    common = dict(grid_objective=grid_best, mode=spec.mode, signs=spec.signs,
                  stability_margin=spec.margin, n_starts=len(starts))
    grid_point = best is None or (spec.every_branch and best[0] < grid_best)
    if grid_point:  # the grid's best point, re-evaluated exactly
        obj0, Ma0, cp0, th0, ph0 = starts[0]
        states = [_member_state(group, i, th0[i], ph0[i], Ma0, cp0) for i in range(n)]
        ok = spec.every_branch
        msg = ("the dense grid's optimum (Ipopt's optima leave the region where every branch "
               "has the sign)" if ok else "Ipopt found no feasible point; the grid's best is "
               "returned")
        return SelectiveResult(success=ok, message=msg, Ma=Ma0, cos_psi=cp0, objective=obj0,
                               swimmers=tuple(states), **common)
    obj, Ma, cp, states = best
    ok = obj >= grid_best - 1e-9 * max(1.0, abs(grid_best))
    msg = ("optimal (not worse than the dense grid)" if ok else
           "Ipopt's best is worse than the grid's best")
    return SelectiveResult(success=bool(ok), message=msg, Ma=Ma, cos_psi=cp, objective=obj,
                           swimmers=tuple(states), **common)


def stepout_mason(group: Group, i: int, cos_psi: float, *, n: int = 400) -> float:
    """Swimmer ``i``'s step-out: the largest reference ``Ma`` at which it has a stable
    equilibrium at ``cos_psi`` (scan of ``n`` points up to ``sigma1_i / r_i``, then three
    nested scans of the last bracket).

    Parameters
    ----------
    group : Group
    i : int
        Index of the swimmer (0 is the reference).
    cos_psi : float
        The cone angle's cosine.
    n : int
        Points of the first scan.

    Returns
    -------
    float
        The step-out Mason number, in the reference swimmer's ``Ma``.

    Raises
    ------
    symswim.errors.InputError
        The swimmer has no stable equilibrium at ``cos_psi``.

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> round(stepout_mason(g, 0, 0.0, n=50), 5), round(stepout_mason(g, 1, 0.0, n=50), 5)
    (0.0333, 0.03032)
    """
    from .equilibria import solve_batch

    m = group.members[i]
    s1 = group.chart(i).invariants.sigma1
    Ma = np.linspace(s1 * 1e-3, s1, n)
    b = solve_batch(group.chart(i), Ma, np.full(n, float(cos_psi)), velocity=False)
    ok = np.nonzero(b.stable_count > 0)[0]
    if ok.size == 0:
        raise InputError(f"swimmer {m.label!r} has no stable equilibrium at cos psi = "
                         f"{cos_psi:g}")
    k = int(ok[-1])
    if k == n - 1:
        return float(Ma[-1]) / m.ratio
    a, c = Ma[k], Ma[k + 1]
    for _ in range(3):  # nested scans: resolution (c - a) / 64^3
        sub = np.linspace(a, c, 65)
        bb = solve_batch(group.chart(i), sub, np.full(sub.size, float(cos_psi)), velocity=False)
        ok = np.nonzero(bb.stable_count > 0)[0]
        j = int(ok[-1]) if ok.size else 0
        a, c = sub[j], sub[min(j + 1, sub.size - 1)]
    return float(a) / m.ratio


# ----------------------------------------------------------------------------------------
# group simulation (independent of the OCP's integrator)
# ----------------------------------------------------------------------------------------
def axial_rate(member: Member, q: ArrayLike, Ma: float, cos_psi: ArrayLike) -> np.ndarray:
    """``dz/dt`` (group units) of a swimmer at orientation(s) ``q`` (..., 4): ``(lambda/r)
    e3 . M12 (m x B)`` with ``e3 = Q(q) e_z``, ``B = Q(q) (sin psi, 0, cos psi)`` (body
    frame; independent of ``Ma`` and of the field's phase).

    Parameters
    ----------
    member : Member
    q : array (..., 4)
        Orientation quaternion(s) (normalised here).
    Ma : float
        Unused (the rate does not depend on it); kept for a uniform signature.
    cos_psi : float or array
        The cone angle's cosine.

    Returns
    -------
    ndarray (...)
        Axial rate(s) in group units ``l_0 / t_c,0``.

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> q = start_states(g, Ma=0.009, cos_psi=0.0)
    >>> round(float(axial_rate(g.members[0], q[0], 0.009, 0.0)), 8)
    0.00015892
    >>> axial_rate(g.members[0], np.tile([0.0, 0.0, 0.0, 1.0], (3, 1)), 0.0, 0.0).shape
    (3,)
    """
    from .symbolic import quat_to_rot  # noqa: F401  (documentation of the convention)

    sw = member.swimmer
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q1, q2, q3, q4 = np.moveaxis(q, -1, 0)
    # columns 0 and 2 of Q(q) (eq. paramQ)
    c0 = np.stack([q1**2 - q2**2 - q3**2 + q4**2, 2 * (q1 * q2 + q3 * q4),
                   2 * (q1 * q3 - q2 * q4)], -1)
    c2 = np.stack([2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4),
                   q3**2 + q4**2 - q1**2 - q2**2], -1)
    cp = np.asarray(cos_psi, dtype=float)
    sp = np.sqrt(np.maximum(1 - cp**2, 0))
    B = sp[..., None] * c0 + cp[..., None] * c2
    v = np.einsum("ij,...j->...i", sw.M12, np.cross(sw.magnetisation, B))
    return member.speed_factor * np.sum(c2 * v, axis=-1)


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class GroupSimulation:
    """Every swimmer under one control: ``t`` (group units), ``q`` (n, T, 4), ``z`` (n, T)
    (group units ``l_0``).

    Examples
    --------
    >>> import numpy as np
    >>> from symswim.group import GroupSimulation
    >>> sim = GroupSimulation(success=True, t=np.array([0.0, 1.0]), q=np.zeros((2, 2, 4)),
    ...                       z=np.array([[0.0, 0.5], [0.0, -0.5]]))
    >>> sim.z_final.tolist(), sim.q_final.shape
    ([0.5, -0.5], (2, 4))
    """

    success: bool
    t: np.ndarray
    q: np.ndarray
    z: np.ndarray

    @property
    def z_final(self) -> np.ndarray:
        return self.z[:, -1]

    @property
    def q_final(self) -> np.ndarray:
        return self.q[:, -1]


def _Q_np(q):
    q1, q2, q3, q4 = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [q1**2 - q2**2 - q3**2 + q4**2, 2 * (q1 * q2 - q3 * q4), 2 * (q1 * q3 + q2 * q4)],
        [2 * (q1 * q2 + q3 * q4), -q1**2 + q2**2 - q3**2 + q4**2, 2 * (q2 * q3 - q1 * q4)],
        [2 * (q1 * q3 - q2 * q4), 2 * (q2 * q3 + q1 * q4), -q1**2 - q2**2 + q3**2 + q4**2]])


_FLIP = np.diag([1.0, -1.0, -1.0])


def reverse_sense(q: ArrayLike) -> np.ndarray:
    """The orientation after the field's sense of rotation is reversed: ``Q' = Q D``,
    ``D = diag(1, -1, -1)`` (the new magnetic frame is the old one turned by pi about its
    ``x`` axis; the field's azimuth is continuous, its rotation axis becomes ``-e_z``).
    In the new frame the dynamics is the standard one and the lab axial position is ``-z'``
    (derivation in ``docs/group.md``).

    Parameters
    ----------
    q : array (4,)
        Orientation quaternion.

    Returns
    -------
    ndarray (4,)
        The quaternion of ``Q D``.

    Examples
    --------
    >>> reverse_sense([0.0, 0.0, 0.0, 1.0]).tolist()
    [1.0, 0.0, 0.0, 0.0]
    """
    from .symbolic import rot_to_quat

    return rot_to_quat(_Q_np(q) @ _FLIP)


def _simulate_legs(group, t, Ma, cp, sense, q0, z0, rtol, atol):
    """Leg by leg, with the sense of rotation ``sense[k] = +-1`` of each leg."""
    from .dynamics import integrate

    n = len(group)
    Z = np.zeros((n, t.size))
    Qs = np.zeros((n, t.size, 4))
    ok = True
    for i, m in enumerate(group.members):
        q, z, s_prev = np.asarray(q0[i], dtype=float), float(z0[i]), 1
        Qs[i, 0], Z[i, 0] = q, z
        for k in range(Ma.size):
            if sense[k] != s_prev:
                q = reverse_sense(q)
                s_prev = sense[k]
            res = integrate(m.swimmer, q, Ma=m.ratio * Ma[k], cos_psi=cp[k],
                            t_end=(t[k + 1] - t[k]) / m.ratio,
                            x0=[0.0, 0.0, s_prev * z / m.length_ratio], rtol=rtol, atol=atol)
            ok &= bool(res.success[0])
            q = res.q[0, -1] / np.linalg.norm(res.q[0, -1])
            z = s_prev * res.x[0, -1, 2] * m.length_ratio
            Qs[i, k + 1], Z[i, k + 1] = q, z
    return GroupSimulation(success=ok, t=t.copy(), q=Qs, z=Z)


def simulate_group(group: Group, t: ArrayLike, Ma: ArrayLike, cos_psi: ArrayLike,
                   q0: ArrayLike, *, z0: ArrayLike | None = None,
                   t_eval: ArrayLike | None = None, sense: ArrayLike | None = None,
                   rtol: float = 1e-9, atol: float = 1e-11) -> GroupSimulation:
    """Integrate every swimmer under the piecewise-constant control ``(t, Ma, cos_psi)``
    (boundaries and values in the group's units) with :func:`symswim.dynamics.integrate`,
    each in its own units (times ``t / r_i``, ``Ma_i = r_i Ma``), positions converted to
    ``l_0``. This is the verification: it shares no code with the OCP's integrator.

    ``sense`` (one ``+-1`` per leg, optional): legs with ``-1`` rotate the field about
    ``-e_z`` (:func:`reverse_sense`); the output is then at the boundaries ``t`` only.

    Parameters
    ----------
    group : Group
    t : array (K+1,)
        Boundaries of the legs (group units ``t_c,0``).
    Ma, cos_psi : array (K,)
        The legs' drivings (``Ma`` the reference's).
    q0 : array (n, 4)
        Start orientations.
    z0 : array (n,), optional
        Start positions (default 0).
    t_eval : array, optional
        Output times (default the boundaries ``t``).
    sense : array (K,) of +-1, optional
    rtol, atol : float
        Tolerances of the integrator.

    Returns
    -------
    GroupSimulation

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> q0 = start_states(g, Ma=0.009, cos_psi=0.0)
    >>> sim = simulate_group(g, [0.0, 10.0, 20.0], [0.01, 0.02], [0.0, 0.5], q0)
    >>> sim.success, sim.t.tolist(), np.round(sim.z_final, 5).tolist()
    (True, [0.0, 10.0, 20.0], [0.00476, -0.00488])
    """
    from .dynamics import PiecewiseConstant, integrate

    t = np.asarray(t, dtype=float)
    Ma = np.asarray(Ma, dtype=float)
    cp = np.asarray(cos_psi, dtype=float)
    q0 = np.asarray(q0, dtype=float).reshape(len(group), 4)
    z0 = np.zeros(len(group)) if z0 is None else np.asarray(z0, dtype=float)
    if sense is not None and np.any(np.asarray(sense) < 0):
        return _simulate_legs(group, t, Ma, cp, np.asarray(sense, int), q0, z0, rtol, atol)
    # output times in group units (sorted, unique, ending at t[-1]); each swimmer integrates
    # at its own times t / r_i and is read back by index, so that rounding in 1/r_i (two
    # group times merging in one swimmer's units) cannot give the swimmers different lengths
    t_out = np.unique(np.append(np.clip(np.asarray(t if t_eval is None else t_eval,
                                                   dtype=float), t[0], t[-1]), t[-1]))
    Q, Z, ok = [], [], True
    for i, m in enumerate(group.members):
        ctrl = PiecewiseConstant(t=(t - t[0]) / m.ratio, Ma=m.ratio * Ma, cos_psi=cp)
        T_own = (t[-1] - t[0]) / m.ratio
        te = np.minimum((t_out - t[0]) / m.ratio, T_own)
        te[-1] = T_own
        res = integrate(m.swimmer, q0[i], Ma=ctrl, t_end=T_own, t_eval=te,
                        x0=[0.0, 0.0, z0[i] / m.length_ratio], rtol=rtol, atol=atol)
        ok &= bool(res.success[0])
        idx = np.minimum(np.searchsorted(res.t, te - 1e-12 * max(T_own, 1.0)), res.t.size - 1)
        Q.append(res.q[0][idx])
        Z.append(res.x[0][idx, 2] * m.length_ratio)
    return GroupSimulation(success=ok, t=t_out, q=np.array(Q), z=np.array(Z))


def start_states(group: Group, *, Ma: float, cos_psi: float) -> np.ndarray:
    """Each swimmer's start quaternion: its stable equilibrium with the largest ``|v_ax|`` at
    the start driving (``Ma`` the reference's).

    Parameters
    ----------
    group : Group
    Ma, cos_psi : float
        The start driving (``Ma`` the reference's).

    Returns
    -------
    ndarray (n, 4)
        One unit quaternion per swimmer.

    Raises
    ------
    symswim.errors.InputError
        A swimmer has no stable equilibrium there.

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> q = start_states(g, Ma=0.009, cos_psi=0.0)
    >>> q.shape, np.round(np.linalg.norm(q, axis=1), 12).tolist()
    ((2, 4), [1.0, 1.0])
    >>> start_states(g, Ma=0.1, cos_psi=0.0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: swimmer 'A1' has no stable equilibrium at the start driving Ma
    = 0.1, cos psi = 0
    """
    from .equilibria import solve

    out = []
    for i, m in enumerate(group.members):
        eqs = solve(group.chart(i), m.ratio * Ma, cos_psi)
        if not eqs.stable:
            raise InputError(f"swimmer {m.label!r} has no stable equilibrium at the start "
                             f"driving Ma = {Ma:g}, cos psi = {cos_psi:g}")
        e = max(eqs.stable, key=lambda e: abs(e.v_ax))
        out.append(e.quaternion)
    return np.array(out)


def default_start(group: Group) -> tuple[float, float]:
    """The default start driving: ``Ma = 0.3 min_i sigma1_i / r_i``, ``cos psi = 0`` (low
    Mason number, where every swimmer follows the field).

    Parameters
    ----------
    group : Group

    Returns
    -------
    (float, float)
        ``(Ma, cos_psi)``.

    Examples
    --------
    >>> Ma, cp = default_start(load_group("A_pair"))
    >>> round(Ma, 6), cp
    (0.009097, 0.0)
    """
    return 0.3 * float(group.sigma1_ref().min()), 0.0


# ----------------------------------------------------------------------------------------
# baselines: time allocation (Amoudruz & Koumoutsakos)
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class Baseline:
    """A time-allocation strategy: constant drivings held for computed durations.

    Attributes
    ----------
    kind : str
        ``"stepout"`` (A&K's drivings at the swimmers' step-out) or ``"selective"``.
    success : bool
        Feasible (non-negative durations) and verified by simulation within ``tol``.
    T : float
        Total duration (group units ``t_c,0``; ``inf`` if infeasible).
    Ma, cos_psi, durations, sense : ndarray (K,)
        The drivings in the order applied, how long each is held and its sense of rotation
        (``+1`` about ``e_z``, ``-1`` about ``-e_z``).
    V : ndarray (n, K)
        Mean axial speeds (group units) of swimmer ``i`` under driving ``k``, measured by
        simulation (the "matrix of speeds").
    z_final : ndarray (n,)
        Simulated end positions (transients included).
    iterations : int
        Corrections ``d <- d + V^+ (X - z_sim)`` done to absorb the transients.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim.group import Baseline
    >>> b = Baseline(kind="stepout", success=True, message="hand-made", T=30.0,
    ...              Ma=np.array([0.02, 0.03]), cos_psi=np.array([0.0, 0.0]),
    ...              durations=np.array([10.0, 20.0]), sense=np.array([1, -1]),
    ...              V=np.zeros((2, 2)), z_final=np.zeros(2), iterations=0)
    >>> [a.tolist() for a in b.control()]
    [[0.0, 10.0, 30.0], [0.02, 0.03], [0.0, 0.0], [1, -1]]
    >>> b.reverses, sorted(b.as_dict())[:4]
    (True, ['Ma', 'T', 'V', 'cos_psi'])
    """

    kind: str
    success: bool
    message: str
    T: float
    Ma: np.ndarray
    cos_psi: np.ndarray
    durations: np.ndarray
    sense: np.ndarray
    V: np.ndarray
    z_final: np.ndarray
    iterations: int

    def control(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(t, Ma, cos_psi, sense)`` of the piecewise-constant control (zero-length legs
        dropped)."""
        keep = self.durations > 0
        d = self.durations[keep]
        return (np.concatenate([[0.0], np.cumsum(d)]), self.Ma[keep], self.cos_psi[keep],
                self.sense[keep])

    @property
    def reverses(self) -> bool:
        """Uses the reversed sense of rotation (not representable by ``Ma >= 0``)."""
        return bool(np.any(self.sense[self.durations > 0] < 0))

    def as_dict(self) -> dict:
        return {"kind": self.kind, "success": self.success, "message": self.message,
                "T": self.T, "Ma": self.Ma.tolist(), "cos_psi": self.cos_psi.tolist(),
                "durations": self.durations.tolist(), "sense": self.sense.tolist(),
                "V": self.V.tolist(),
                "z_final": self.z_final.tolist(), "iterations": self.iterations}


def _measure_speeds(group, Ma, cp, q0, t_measure):
    """Mean axial speed of each swimmer under each constant driving, second half of
    ``t_measure`` from ``q0`` (group units)."""
    from .dynamics import integrate

    n, K = len(group), len(Ma)
    V = np.zeros((n, K))
    for i, m in enumerate(group.members):
        T = t_measure / m.ratio
        res = integrate(m.swimmer, np.tile(q0[i], (K, 1)), Ma=m.ratio * np.asarray(Ma),
                        cos_psi=np.asarray(cp), t_end=T, t_eval=[0.5 * T], rtol=1e-6,
                        atol=1e-9)
        z = res.x[:, :, 2]
        V[i] = (z[:, -1] - z[:, 0]) / (0.5 * T) * m.speed_factor
    return V


def _allocate(V, dX, slack: float = 0.0):
    """Non-negative durations ``d`` with ``|V d - dX| <= slack`` (componentwise; ``V d = dX``
    for ``slack = 0``) and the least total time (an LP, HiGHS); ``None`` if infeasible."""
    from scipy.optimize import linprog

    K = V.shape[1]
    if slack > 0:
        r = linprog(np.ones(K), A_ub=np.vstack([V, -V]),
                    b_ub=np.concatenate([dX + slack, slack - dX]), bounds=[(0, None)] * K,
                    method="highs")
    else:
        r = linprog(np.ones(K), A_eq=V, b_eq=dX, bounds=[(0, None)] * K, method="highs")
    if r.status != 0:
        return None
    return np.asarray(r.x)


def _stepout_drivings(group, cos_psis, fraction):
    """One driving per swimmer and cone angle: ``fraction`` of its step-out Mason number."""
    Ma, cp = [], []
    for c in np.atleast_1d(np.asarray(cos_psis, dtype=float)):
        for j in range(len(group)):
            try:
                Ma.append(fraction * stepout_mason(group, j, float(c)))
            except InputError:
                continue
            cp.append(float(c))
    if not Ma:
        raise InputError("no swimmer has a stable equilibrium at the step-out cos psi")
    return np.array(Ma), np.array(cp)


def _selective_drivings(group, dX, tol, *, margin, Ma_bounds, cos_psi_bounds):
    """Symswim's selective drivings for the sign pattern of ``dX`` and the patterns with some
    moving swimmers held still (those with a positive objective)."""
    import itertools

    sg = tuple(int(np.sign(x)) if abs(x) > tol else 0 for x in dX)
    patterns = {sg}
    moving = [i for i, s in enumerate(sg) if s != 0]
    for r in range(1, len(moving)):
        for held in itertools.combinations(moving, r):
            patterns.add(tuple(0 if i in held else s for i, s in enumerate(sg)))
    Ma, cp = [], []
    for pat in sorted(patterns, key=lambda p: -sum(map(abs, p))):
        if all(s == 0 for s in pat):
            continue
        try:
            r = selective_driving(group, signs=pat, margin=margin, Ma_bounds=Ma_bounds,
                                  cos_psi_bounds=cos_psi_bounds, n_grid=(81, 81), n_starts=4)
        except InputError:
            continue
        if r.objective > 0:
            Ma.append(r.Ma)
            cp.append(r.cos_psi)
    return np.array(Ma), np.array(cp)


def _correct_durations(group, X, q0, z0, Ma, cp, sense, Vs, d, tol, corrections):
    """Apply the legs in sequence from ``q0`` (transients included) and correct the durations
    ``d <- d + V^+ (X - z_sim)`` (non-negative) until every swimmer ends within ``tol / 2``:
    ``(d, z_final, corrections done)``."""
    active = d > 0
    z, it = z0.copy(), 0
    for it in range(corrections + 1):
        keep = d > 0
        t = np.concatenate([[0.0], np.cumsum(d[keep])])
        sim = simulate_group(group, t, Ma[keep], cp[keep], q0, z0=z0, t_eval=t[-1:],
                             sense=sense[keep], rtol=1e-7, atol=1e-10)
        z = sim.z_final
        err = X - z
        if np.max(np.abs(err)) <= 0.5 * tol or it == corrections:
            break
        d[active] = np.maximum(d[active] + np.linalg.pinv(Vs[:, active]) @ err, 0.0)
    return d, z, it


def time_allocation(group: Group, targets: ArrayLike, q0: ArrayLike, *, kind: str,
                    z0: ArrayLike | None = None, tol: float = 0.5, Ma_bounds: Bounds | None = None,
                    cos_psi_bounds: Bounds = (-1.0, 1.0),
                    stepout_cos_psi: Sequence[float] = (0.0, -0.06, 0.06),
                    stepout_fraction: float = 0.98, t_measure: float | None = None,
                    corrections: int = 6, selective_margin: float = 0.0,
                    reverse: bool = True) -> Baseline:
    """The time-allocation baseline (Amoudruz & Koumoutsakos, arXiv 2101.10628, sec. 3).

    ``kind="stepout"``: as in their work, one constant driving per swimmer ``j`` at
    ``stepout_fraction`` of its step-out Mason number at each cone angle of
    ``stepout_cos_psi`` (in-plane rotation, as they use, and two cones on either side, which
    the fixed sense of rotation needs); ``V[i, j]`` is the simulated mean speed of swimmer
    ``i`` under driving ``j``. The durations solve ``V d = X - z0`` up to ``tol / 2`` in each
    component, ``d >= 0``, with the least total time (an LP, HiGHS). ``kind="selective"``:
    the same with the selective drivings (:func:`selective_driving`) of the sign pattern of
    ``X - z0`` and of the patterns with swimmers held still. The legs are simulated from
    ``q0`` (transients included) and the durations corrected ``d <- d + V^+ (X - z_sim)``
    (``d >= 0``) up to ``corrections`` times. ``reverse``: as in their strategy, a driving
    may also be applied with the sense of rotation reversed (speeds ``-V`` in the steady
    state, :func:`reverse_sense`), those legs last.

    Parameters
    ----------
    group : Group
    targets, z0 : sequence of float
        Axial targets and start positions (default 0) of the swimmers (``l_0``).
    q0 : array (n, 4)
        Start orientations.
    kind : {"stepout", "selective"}
    tol : float
        Every swimmer must end within ``tol`` (``l_0``).
    Ma_bounds, cos_psi_bounds, selective_margin
        Bounds and stability margin of the selective drivings.
    stepout_cos_psi, stepout_fraction
        Cone angles and fraction of the step-out drivings.
    t_measure, corrections, reverse
        Speed-measurement length (default from the slowest driving), most corrections,
        reversed sense allowed.

    Returns
    -------
    Baseline

    Raises
    ------
    symswim.errors.InputError
        An unknown ``kind``.

    Examples
    --------
    A baseline takes seconds (A pair, targets ``+-2``, step-out: about 3 s, ``T = 6446``),
    so the example shows the input check only.

    >>> g = load_group("A_pair")
    >>> time_allocation(g, [2.0, -2.0], np.tile([0.0, 0.0, 0.0, 1.0], (2, 1)), kind="fastest")
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: unknown baseline kind 'fastest' (stepout, selective)
    """
    n = len(group)
    X = np.asarray(targets, dtype=float)
    z0 = np.zeros(n) if z0 is None else np.asarray(z0, dtype=float)
    dX = X - z0
    if kind == "stepout":
        Ma, cp = _stepout_drivings(group, stepout_cos_psi, stepout_fraction)
    elif kind == "selective":
        Ma, cp = _selective_drivings(group, dX, tol, margin=selective_margin,
                                     Ma_bounds=Ma_bounds, cos_psi_bounds=cos_psi_bounds)
    else:
        raise InputError(f"unknown baseline kind {kind!r} (stepout, selective)")
    if Ma.size == 0:
        return Baseline(kind=kind, success=False, message="no selective driving found",
                        T=math.inf, Ma=np.zeros(0), cos_psi=np.zeros(0),
                        durations=np.zeros(0), sense=np.zeros(0, int), V=np.zeros((n, 0)),
                        z_final=z0.copy(), iterations=0)
    if t_measure is None:
        t_measure = 20 * math.pi / max(float(Ma.min()), 1e-9) + 100.0 / min(
            float(group.sigma1_ref().min()), 1.0)
    V = _measure_speeds(group, Ma, cp, q0, t_measure)
    K = Ma.size
    if reverse:  # each driving with either sense of rotation: speeds -V (steady state)
        Ma, cp = np.concatenate([Ma, Ma]), np.concatenate([cp, cp])
        sense = np.concatenate([np.ones(K, int), -np.ones(K, int)])
        Vs = np.hstack([V, -V])
    else:
        sense, Vs = np.ones(K, int), V
    d = _allocate(Vs, dX, 0.5 * tol)
    if d is None:
        return Baseline(kind=kind, success=False, message="infeasible: the target "
                        "displacements are not a non-negative combination of the drivings' "
                        "speeds", T=math.inf, Ma=Ma, cos_psi=cp, durations=np.zeros(Ma.size),
                        sense=sense, V=Vs, z_final=z0.copy(), iterations=0)
    d, z, it = _correct_durations(group, X, q0, z0, Ma, cp, sense, Vs, d, tol, corrections)
    ok = bool(np.max(np.abs(X - z)) <= tol)
    msg = ("verified by simulation (transients included)" if ok else
           f"misses the targets by up to {np.max(np.abs(X - z)):.3g} after {it} corrections")
    return Baseline(kind=kind, success=ok, message=msg, T=float(np.sum(d)), Ma=Ma, cos_psi=cp,
                    durations=d, sense=sense, V=Vs, z_final=z, iterations=it)


# ----------------------------------------------------------------------------------------
# steering OCP (direct collocation)
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class SteerResult:
    """Minimum-time steering of the group to separate axial targets.

    Attributes
    ----------
    success : bool
        Ipopt converged and the verification put every swimmer within ``tol``.
    T : float
        Duration (group units ``t_c,0``).
    t : ndarray (K+1,)
        Boundaries of the piecewise-constant control; ``Ma``, ``cos_psi`` (K,) its values
        (``Ma`` the reference's; swimmer ``i`` sees ``r_i Ma``).
    verified : bool
        Independent simulation (:func:`simulate_group`) ends every swimmer within ``tol``.
    x_final : ndarray (n,)
        Simulated end positions (group units ``l_0``).
    x_ocp : ndarray (n,)
        End positions of the OCP's own integration.
    targets, z0, q0 : ndarray
    tol : float
    baselines : dict of Baseline
    baseline_T : float
        The best verified baseline's duration.
    solve_time : float
        Wall-clock seconds of the OCP (Ipopt) solve.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim.group import SteerResult
    >>> r = SteerResult(success=True, message="hand-made", T=40.0, t=np.array([0.0, 40.0]),
    ...                 Ma=np.array([0.02]), cos_psi=np.array([0.0]), verified=True,
    ...                 x_final=np.array([0.1, -0.1]), x_ocp=np.array([0.1, -0.1]),
    ...                 targets=np.zeros(2), z0=np.zeros(2), q0=np.tile([0.0, 0, 0, 1], (2, 1)),
    ...                 tol=0.5, baselines={}, baseline_T=50.0, solve_time=0.0, iterations=0,
    ...                 start=(0.009, 0.0), labels=["A1", "A2"])
    >>> d = r.summary()
    >>> d["T"], d["start_Ma"], d["labels"], d["baselines"]
    (40.0, 0.009, ['A1', 'A2'], {})
    """

    success: bool
    message: str
    T: float
    t: np.ndarray
    Ma: np.ndarray
    cos_psi: np.ndarray
    verified: bool
    x_final: np.ndarray
    x_ocp: np.ndarray
    targets: np.ndarray
    z0: np.ndarray
    q0: np.ndarray
    tol: float
    baselines: dict
    baseline_T: float
    solve_time: float
    iterations: int
    start: tuple
    labels: list
    build_time: float = float("nan")
    n_elements: int = 0

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "T": self.T,
                "t": self.t.tolist(), "Ma": self.Ma.tolist(), "cos_psi": self.cos_psi.tolist(),
                "verified": self.verified, "x_final": self.x_final.tolist(),
                "x_ocp": self.x_ocp.tolist(), "targets": self.targets.tolist(),
                "z0": self.z0.tolist(), "q0": self.q0.tolist(), "tol": self.tol,
                "baseline_T": self.baseline_T,
                "baselines": {k: b.as_dict() for k, b in self.baselines.items()},
                "solve_time": self.solve_time, "iterations": self.iterations,
                "build_time": self.build_time, "elements_per_swimmer": self.n_elements,
                "start_Ma": self.start[0], "start_cos_psi": self.start[1],
                "labels": self.labels}

    def summary(self) -> dict:
        """:meth:`as_dict` with each baseline reduced to ``T``, ``success``, ``message``."""
        out = self.as_dict()
        out["baselines"] = {k: {"T": b.T, "success": b.success, "message": b.message}
                            for k, b in self.baselines.items()}
        return out


def _member_rhs(member: Member):
    """CasADi ``(x[5], Ma, cos_psi) -> dx`` in the group's units: ``x = (q, z)``."""
    import casadi as ca

    from .dynamics import Dynamics

    sw = member.swimmer
    sigma1 = float(np.linalg.norm(sw.P, 2))
    dyn = Dynamics(sw, norm_gain=min(1.0, sigma1))
    x = ca.SX.sym("x", 5)
    Ma, cp = ca.SX.sym("Ma"), ca.SX.sym("cp")
    r = member.ratio
    dq = dyn.rhs(x[:4], r * Ma, cp) / r
    dz = member.speed_factor * dyn.lab_velocity(x[:4], cp, 0)[2]
    return ca.Function("group_rhs", [x, Ma, cp], [ca.vertcat(dq, dz)])


def radau_coefficients(degree: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radau collocation on ``[0, 1]``: points ``tau`` (``tau_0 = 0`` and the ``degree``
    Radau points), ``C[r, j] = l_r'(tau_j)`` (derivative of the Lagrange basis) and
    ``D[r] = l_r(1)``. The tests check that the scheme integrates polynomials of degree
    ``degree`` exactly and ``x' = lambda x`` to order ``2 degree - 1``.

    Parameters
    ----------
    degree : int
        Number of Radau points.

    Returns
    -------
    tau : ndarray (degree+1,)
    C : ndarray (degree+1, degree+1)
    D : ndarray (degree+1,)

    Examples
    --------
    >>> tau, C, D = radau_coefficients(2)
    >>> np.round(tau, 6).tolist(), np.round(C, 6).tolist(), np.round(D, 6).tolist()
    ([0.0, 0.333333, 1.0], [[-4.0, -2.0, 2.0], [4.5, 1.5, -4.5], [-0.5, 0.5, 2.5]], [0.0, 0.0,
    1.0])
    """
    import casadi as ca

    tau = np.append(0.0, ca.collocation_points(int(degree), "radau"))
    d = int(degree)
    C = np.zeros((d + 1, d + 1))
    D = np.zeros(d + 1)
    for r in range(d + 1):
        basis = np.poly1d([1.0])
        for k in range(d + 1):
            if k != r:
                basis *= np.poly1d([1.0, -tau[k]]) / (tau[r] - tau[k])
        D[r] = basis(1.0)
        der = np.polyder(basis)
        for j in range(d + 1):
            C[r, j] = der(tau[j])
    return tau, C, D


def _element_function(member: Member, degree: int, zs: float):
    """One collocation element of one swimmer: ``(x0[5], xc[5 d], Ma, cp, he) -> (residual
    [5 d], x_end[5])`` with ``z`` scaled by ``zs`` in ``x0``, ``xc``, ``x_end``."""
    import casadi as ca

    f = _member_rhs(member)
    tau, C, D = radau_coefficients(degree)
    d = int(degree)
    x0 = ca.SX.sym("x0", 5)
    xc = ca.SX.sym("xc", 5 * d)
    Ma, cp, he = ca.SX.sym("Ma"), ca.SX.sym("cp"), ca.SX.sym("he")
    scale = ca.DM([1, 1, 1, 1, zs])
    X = [x0] + [xc[5 * j:5 * (j + 1)] for j in range(d)]
    res = []
    for j in range(1, d + 1):
        dx = sum(C[r, j] * X[r] for r in range(d + 1))
        res.append(dx - he * f(X[j] * scale, Ma, cp) / scale)
    xend = sum(D[r] * X[r] for r in range(d + 1))
    return ca.Function("element", [x0, xc, Ma, cp, he], [ca.vertcat(*res), xend])


def _rate_bound(group: Group, Ma_hi: float) -> float:
    """Bound of the orientation rates in the group's time (``(r_i Ma + sigma1_i + k_i)/r_i``,
    ``k_i`` the norm gain)."""
    out = 0.0
    for i, m in enumerate(group.members):
        s1 = group.chart(i).invariants.sigma1
        out = max(out, (m.ratio * Ma_hi + s1 + min(1.0, s1)) / m.ratio)
    return out


def _guess_from(baseline_control, N):
    """Split the baseline's legs into ``N`` intervals (each leg at least one interval,
    in proportion to its duration)."""
    t, Ma, cp = baseline_control
    d = np.diff(t)
    K = len(d)
    if K > N:
        raise InputError(f"--N must be at least the baseline's number of legs ({K})")
    counts = np.ones(K, int)
    for _ in range(N - K):
        counts[int(np.argmax(d / counts))] += 1
    h = np.concatenate([np.full(c, dk / c) for c, dk in zip(counts, d)])
    return h, np.repeat(Ma, counts), np.repeat(cp, counts)


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class SteerProblem:
    """The data of one steering problem, checked (group units).

    ``X`` targets, ``q0`` (n, 4) start orientations, ``z0`` start positions, ``start`` the
    start driving, ``Ma_bounds`` / ``cos_psi_bounds`` the control's box, ``tol``.

    Examples
    --------
    >>> from symswim.group import load_group, steer_problem
    >>> p = steer_problem(load_group("A_pair"), [5.0, -5.0])
    >>> p.X.tolist(), p.q0.shape, p.tol
    ([5.0, -5.0], (2, 4), 0.5)
    """

    X: np.ndarray
    q0: np.ndarray
    z0: np.ndarray
    start: tuple
    Ma_bounds: tuple
    cos_psi_bounds: tuple
    tol: float


def steer_problem(group: Group, targets: ArrayLike, *, q0: ArrayLike | None = None,
                  z0: ArrayLike | None = None, start: Bounds | None = None, tol: float = 0.5,
                  Ma_bounds: Bounds | None = None,
                  cos_psi_bounds: Bounds = (-1.0, 1.0)) -> SteerProblem:
    """Check the inputs of a steering problem and fill in the defaults (start orientations
    from :func:`start_states` at :func:`default_start`, positions 0, ``Ma`` up to the
    largest ``sigma1_i / r_i``).

    Parameters
    ----------
    group : Group
    targets : sequence of float
        One axial target per swimmer (``l_0``).
    q0, z0, start, tol, Ma_bounds, cos_psi_bounds
        As in :func:`steer`.

    Returns
    -------
    SteerProblem

    Raises
    ------
    symswim.errors.InputError
        Wrong number of targets, ``tol <= 0``, every target already within ``tol``, a bad
        start driving or bounds, or no stable start equilibrium.

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> p = steer_problem(g, [5.0, -5.0])
    >>> p.X.tolist(), round(p.start[0], 6), p.start[1], np.round(p.Ma_bounds, 6).tolist()
    ([5.0, -5.0], 0.009097, 0.0, [0.0, 0.033304])
    >>> steer_problem(g, [5.0, -5.0], tol=0.0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: --tol must be > 0, got 0.0
    >>> steer_problem(g, [0.1, -0.1])
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: every target is within --tol of its start: nothing to steer
    >>> steer_problem(g, [5.0, -5.0], Ma_bounds=(0.03, 0.01))
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: bounds must be increasing, Ma >= 0 and cos psi in [-1, 1]
    """
    n = len(group)
    X = np.asarray(targets, dtype=float).reshape(-1)
    if X.size != n or not np.all(np.isfinite(X)):
        raise InputError(f"--targets must be {n} finite numbers (one per swimmer)")
    if not (tol > 0 and math.isfinite(tol)):
        raise InputError(f"--tol must be > 0, got {tol}")
    start = default_start(group) if start is None else (float(start[0]), float(start[1]))
    if not (start[0] > 0 and -1 < start[1] < 1):
        raise InputError("the start driving needs Ma > 0 and -1 < cos psi < 1")
    q0 = start_states(group, Ma=start[0], cos_psi=start[1]) if q0 is None else np.asarray(
        q0, dtype=float).reshape(n, 4)
    z0 = np.zeros(n) if z0 is None else np.asarray(z0, dtype=float).reshape(n)
    if np.all(np.abs(X - z0) <= tol):
        raise InputError("every target is within --tol of its start: nothing to steer")
    lo, hi = (0.0, float(group.sigma1_ref().max())) if Ma_bounds is None else map(float,
                                                                                Ma_bounds)
    clo, chi = map(float, cos_psi_bounds)
    if not (0 <= lo < hi) or not (-1 <= clo < chi <= 1):
        raise InputError("bounds must be increasing, Ma >= 0 and cos psi in [-1, 1]")
    return SteerProblem(X=X, q0=q0, z0=z0, start=start, Ma_bounds=(lo, hi),
                        cos_psi_bounds=(clo, chi), tol=float(tol))


def steer_baselines(group: Group, prob: SteerProblem,
                    kinds: Sequence[str] = ("stepout", "selective")) -> dict[str, Baseline]:
    """The time-allocation baselines (:func:`time_allocation`) of a steering problem.

    Parameters
    ----------
    group : Group
    prob : SteerProblem
    kinds : sequence of {"stepout", "selective"}

    Returns
    -------
    dict of Baseline
        One per kind.

    Notes
    -----
    Each baseline takes seconds (:func:`time_allocation`); with no kind the dict is empty.

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> steer_baselines(g, steer_problem(g, [2.0, -2.0]), kinds=())
    {}
    """
    return {kind: time_allocation(group, prob.X, prob.q0, kind=kind, z0=prob.z0, tol=prob.tol,
                                  Ma_bounds=prob.Ma_bounds, cos_psi_bounds=prob.cos_psi_bounds)
            for kind in kinds}


def _pick_baselines(bases: dict):
    """``(best, init)``: the best verified baseline and the best verified one that keeps the
    sense of rotation (the OCP's initial guess)."""
    good = [b for b in bases.values() if b.success]
    init = [b for b in good if not b.reverses]
    if not init:
        raise SolverError("no baseline with the fixed sense of rotation reaches the targets ("
                          + "; ".join(f"{k}: {b.message}" for k, b in bases.items()) + ")")
    return min(good, key=lambda b: b.T), min(init, key=lambda b: b.T)


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class _Mesh:
    """The collocation mesh: ``N`` intervals of ``n_e`` elements, Radau ``degree``; ``hs``
    the scale of the interval durations, ``zs`` of the positions; ``per`` the number of
    state variables of one swimmer; ``offset`` of the first state variable."""

    N: int
    n_e: int
    degree: int
    hs: float
    zs: float
    h_max: float

    @property
    def E(self) -> int:
        return self.N * self.n_e

    @property
    def per(self) -> int:
        return 5 * (self.E + 1) + 5 * self.degree * self.E

    @property
    def offset(self) -> int:
        return 3 * self.N + 3 * self.E


def _collocation_nlp(group: Group, mesh: _Mesh, Ma_hi: float, objective_scale: float):
    """The NLP ``{x, f, g}`` of the steering OCP: variables ``[h/hs, Ma/Ma_hi, cos psi]``
    (``N`` each), per-element control copies (``3 E``), then every swimmer's boundary and
    collocation states; all constraints are equalities."""
    import casadi as ca

    N, E, n_e, d = mesh.N, mesh.E, mesh.n_e, mesh.degree
    H, U, C = ca.MX.sym("h", N), ca.MX.sym("Ma", N), ca.MX.sym("cp", N)
    S = ca.MX.sym("S", len(group) * mesh.per)
    # per-element copies of the controls, chained within each interval: keeps the KKT matrix
    # banded (each element coupled directly to all of its interval's controls makes MUMPS
    # fill in badly for long horizons)
    PE = ca.MX.sym("PE", 3 * E)
    Pe = ca.reshape(PE, 3, E)
    rows = ca.vertcat(ca.reshape(U * Ma_hi, 1, N), ca.reshape(C, 1, N),
                      ca.reshape(H * (mesh.hs / n_e), 1, N))
    g = [ca.reshape(Pe[:, [k * n_e for k in range(N)]] - rows, -1, 1)]
    chain = [e for e in range(1, E) if e % n_e]
    if chain:
        g.append(ca.reshape(Pe[:, chain] - Pe[:, [e - 1 for e in chain]], -1, 1))
    for i, m in enumerate(group.members):
        Si = S[i * mesh.per:(i + 1) * mesh.per]
        XB = ca.reshape(Si[:5 * (E + 1)], 5, E + 1)
        XC = ca.reshape(Si[5 * (E + 1):], 5 * d, E)
        F = _element_function(m, d, mesh.zs).map(E)
        res, xend = F(XB[:, :E], XC, Pe[0, :], Pe[1, :], Pe[2, :])
        g.append(ca.reshape(res, -1, 1))
        g.append(ca.reshape(xend - XB[:, 1:], -1, 1))
    return {"x": ca.vertcat(H, U, C, PE, S), "f": objective_scale * ca.sum1(H) / N,
            "g": ca.vertcat(*g)}


def _collocation_bounds(group, prob: SteerProblem, mesh: _Mesh, inner_tol: float):
    """Variable bounds: the control box, ``0 <= h <= h_max``, the start states fixed and
    the end positions within ``inner_tol tol`` of the targets."""
    N, E, n = mesh.N, mesh.E, len(group)
    lo, hi = prob.Ma_bounds
    clo, chi = prob.cos_psi_bounds
    lbw = np.concatenate([np.zeros(N), np.full(N, lo / hi), np.full(N, clo),
                          np.tile([lo, clo, 0.0], E), np.full(n * mesh.per, -np.inf)])
    ubw = np.concatenate([np.full(N, mesh.h_max / mesh.hs), np.ones(N), np.full(N, chi),
                          np.tile([hi, chi, mesh.h_max / mesh.n_e], E),
                          np.full(n * mesh.per, np.inf)])
    for i in range(n):
        off = mesh.offset + i * mesh.per
        lbw[off:off + 4] = ubw[off:off + 4] = prob.q0[i]
        lbw[off + 4] = ubw[off + 4] = prob.z0[i] / mesh.zs
        lbw[off + 5 * E + 4] = (prob.X[i] - inner_tol * prob.tol) / mesh.zs
        ubw[off + 5 * E + 4] = (prob.X[i] + inner_tol * prob.tol) / mesh.zs
    return lbw, ubw


def _collocation_guess(group, prob: SteerProblem, mesh: _Mesh, h0, Ma0, cp0):
    """The initial guess: the control ``(h0, Ma0, cp0)`` simulated at the element boundaries
    and collocation points (:func:`simulate_group`)."""
    tau, _, _ = radau_coefficients(mesh.degree)
    n_e, E = mesh.n_e, mesh.E
    t_el = np.concatenate([[0.0], np.cumsum(np.repeat(h0 / n_e, n_e))])
    t_pts = t_el[:-1, None] + np.diff(t_el)[:, None] * tau[None, 1:]
    t_all = np.unique(np.concatenate([t_el, t_pts.ravel()]))
    sim = simulate_group(group, np.concatenate([[0.0], np.cumsum(h0)]), Ma0, cp0, prob.q0,
                         z0=prob.z0, t_eval=t_all, rtol=1e-8, atol=1e-10)
    T0 = float(np.sum(h0))
    pe0 = np.stack([np.repeat(Ma0, n_e), np.repeat(cp0, n_e), np.repeat(h0 / n_e, n_e)])
    w0 = [h0 / mesh.hs, Ma0 / prob.Ma_bounds[1], cp0, pe0.reshape(-1, order="F")]
    for i in range(len(group)):
        Y = np.vstack([sim.q[i].T, sim.z[i][None, :] / mesh.zs])  # (5, len(t_all))
        idx = np.minimum(np.searchsorted(sim.t, np.concatenate([t_el, t_pts.ravel()])
                                         - 1e-9 * T0), sim.t.size - 1)
        XB0 = Y[:, idx[:E + 1]]
        XC0 = Y[:, idx[E + 1:]].reshape(5, E, mesh.degree).transpose(2, 0, 1).reshape(
            5 * mesh.degree, E)
        w0 += [XB0.reshape(-1, order="F"), XC0.reshape(-1, order="F")]
    return np.concatenate(w0)


def _ipopt_options(max_iter, verbose):
    """Ipopt's options for the steering OCP. No "acceptable" early stop: with the durations'
    gradient small the dual infeasibility sat below the acceptable tolerance for ten
    iterations while the heavily regularised steps had barely moved, and Ipopt returned
    the baseline (T = 5219 vs 5220 in the full reproduce run)."""
    return {"print_time": bool(verbose), "ipopt.print_level": 5 if verbose else 0,
            "ipopt.sb": "yes", "ipopt.max_iter": int(max_iter), "ipopt.tol": 1e-7,
            "ipopt.acceptable_iter": 0, "ipopt.mumps_mem_percent": 4000,
            "ipopt.mu_init": 1e-3, "ipopt.bound_push": 1e-6, "ipopt.bound_frac": 1e-6}


_IPOPT_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _decode(wopt, group, prob, mesh):
    """``(t, Ma, cos_psi, x_ocp)`` from the NLP's variables (zero-length intervals
    dropped)."""
    N, E = mesh.N, mesh.E
    lo, hi = prob.Ma_bounds
    h = wopt[:N] * mesh.hs
    Ma = np.clip(wopt[N:2 * N] * hi, lo, hi)
    cp = np.clip(wopt[2 * N:3 * N], *prob.cos_psi_bounds)
    x_ocp = np.array([wopt[mesh.offset + i * mesh.per + 5 * E + 4] * mesh.zs
                      for i in range(len(group))])
    keep = h > 1e-9 * mesh.hs
    if not np.any(keep):
        raise SolverError("the steering OCP returned a zero-length control")
    return np.concatenate([[0.0], np.cumsum(h[keep])]), Ma[keep], cp[keep], x_ocp


def _verify(group, prob, t, Ma, cp):
    """Independent simulation (adaptive Dormand–Prince, rtol 1e-10): ``(verified,
    x_final)``."""
    ver = simulate_group(group, t, Ma, cp, prob.q0, z0=prob.z0, t_eval=t[-1:], rtol=1e-10,
                         atol=1e-12)
    return bool(ver.success and np.max(np.abs(ver.z_final - prob.X)) <= prob.tol), ver.z_final


def _solve_collocation(solver, w0, bounds, group, prob, mesh, restarts):
    """Ipopt, restarted from its last iterate (fresh barrier) up to ``restarts`` times when it
    stops on an error; every attempt is decoded and verified, the shortest verified one is
    kept (else the last). Returns ``(attempt, status, iterations, seconds)``."""
    lbw, ubw = bounds
    ng = solver.size_out("g")[0]
    best, its, tic = None, 0, time.perf_counter()
    x0 = np.clip(w0, lbw, ubw)
    for _ in range(int(restarts) + 1):
        sol = solver(x0=x0, lbx=lbw, ubx=ubw, lbg=np.zeros(ng), ubg=np.zeros(ng))
        st = solver.stats()
        its += int(st.get("iter_count", 0))
        x0 = np.asarray(sol["x"]).reshape(-1)
        t, Ma, cp, x_ocp = _decode(x0, group, prob, mesh)
        ver, xf = _verify(group, prob, t, Ma, cp)
        att = dict(t=t, Ma=Ma, cos_psi=cp, x_ocp=x_ocp, verified=ver, x_final=xf,
                   status=str(st.get("return_status")))
        if best is None or (ver, -t[-1]) > (best["verified"], -best["t"][-1]):
            best = att
        if att["status"] in _IPOPT_OK or att["status"] == "Maximum_Iterations_Exceeded":
            break
    return best, its, time.perf_counter() - tic


def steer(group: Group, targets: ArrayLike, *, q0: ArrayLike | None = None,
          z0: ArrayLike | None = None, start: Bounds | None = None, tol: float = 0.5,
          Ma_bounds: Bounds | None = None, cos_psi_bounds: Bounds = (-1.0, 1.0), N: int = 6,
          max_iter: int = 200,
          baselines: Sequence[str] = ("stepout", "selective"), h_max_factor: float = 1.5,
          element_rate: float = 3.0, degree: int = 3, inner_tol: float = 0.6,
          objective_scale: float = 1.0, restarts: int = 1, verbose: bool = False,
          ipopt_options: dict | None = None) -> SteerResult:
    """Minimum-time steering of every swimmer to its own axial target.

    Parameters
    ----------
    targets : sequence of float
        Axial target of each swimmer (group units ``l_0``).
    q0, z0, start : optional
        Start orientations, positions, driving (:func:`start_states`, 0, :func:`default_start`).
    tol, inner_tol : float
        Every swimmer must end within ``tol`` of its target (``l_0``); the OCP aims at
        ``inner_tol * tol`` (a margin for the verification).
    Ma_bounds, cos_psi_bounds, N
        Bounds of the control (``Ma`` the reference's; default ``[0, max sigma1_i / r_i]``);
        ``N`` control intervals, each with its own free duration ``h_k >= 0``.
    objective_scale : float
        The objective is ``objective_scale * sum(h_k) / T0`` (1 at the initial guess).
    restarts : int
        Re-solves from Ipopt's last iterate when it stops on an error (e.g. a failed step
        computation after heavy Hessian regularisation).

    Returns
    -------
    SteerResult

    Raises
    ------
    symswim.errors.InputError, symswim.errors.SolverError
        Bad inputs or ``N < 1``; no baseline with the fixed sense of rotation succeeds.

    Notes
    -----
    Direct collocation (Radau, ``degree`` points per element, :func:`radau_coefficients`)
    over the whole group: every swimmer's state ``(q_i, z_i)`` at the element boundaries and
    collocation points is a variable; interval ``k`` (control ``(Ma_k, cos psi_k)``, free
    duration ``h_k in [0, h_max_factor T0/N]``) has ``n_e`` elements, ``n_e`` chosen so
    that an element is at most ``element_rate`` over the rate bound of the orientation
    dynamics (:func:`_rate_bound`). Minimise ``sum h_k`` subject to the collocation and
    continuity equations, ``|z_i(T) - X_i| <= inner_tol tol`` and the bounds; Ipopt with
    the exact Hessian. Initialised from the best verified baseline with the fixed sense of
    rotation (legs split into intervals, states from its simulation). The answer is then
    simulated independently (:func:`simulate_group`, Dormand–Prince, ``rtol = 1e-10``).

    Examples
    --------
    A solve takes seconds to minutes; the checks (:func:`steer_problem`) are cheap:

    >>> g = load_group("A_pair")
    >>> steer(g, [5.0, -5.0], N=0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: N must be >= 1
    >>> steer(g, [5.0])
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: --targets must be 2 finite numbers (one per swimmer)
    """
    import casadi as ca

    if int(N) < 1:
        raise InputError("N must be >= 1")
    prob = steer_problem(group, targets, q0=q0, z0=z0, start=start, tol=tol,
                         Ma_bounds=Ma_bounds, cos_psi_bounds=cos_psi_bounds)
    bases = steer_baselines(group, prob, baselines)
    best, init = _pick_baselines(bases)
    tic_build = time.perf_counter()
    h0, Ma0, cp0 = _guess_from(init.control()[:3], int(N))
    Ma0 = np.clip(Ma0, *prob.Ma_bounds)
    cp0 = np.clip(cp0, *prob.cos_psi_bounds)
    hs = float(np.sum(h0)) / h0.size
    n_e = max(2, int(math.ceil(h_max_factor * hs * _rate_bound(group, prob.Ma_bounds[1])
                               / element_rate)))
    mesh = _Mesh(N=h0.size, n_e=n_e, degree=int(degree), hs=hs, h_max=h_max_factor * hs,
                 zs=max(float(np.max(np.abs(prob.X - prob.z0))), prob.tol))
    nlp = _collocation_nlp(group, mesh, prob.Ma_bounds[1], objective_scale)
    opts = _ipopt_options(max_iter, verbose)
    opts.update(ipopt_options or {})
    solver = ca.nlpsol("steer", "ipopt", nlp, opts)
    bounds = _collocation_bounds(group, prob, mesh, inner_tol)
    w0 = _collocation_guess(group, prob, mesh, h0, Ma0, cp0)
    build_time = time.perf_counter() - tic_build
    att, its, solve_time = _solve_collocation(solver, w0, bounds, group, prob, mesh, restarts)
    T = float(att["t"][-1])
    msg = (f"Ipopt: {att['status']}; verified: {att['verified']}; T = {T:.6g} vs "
           f"baseline {best.T:.6g} ({best.kind})")
    return SteerResult(success=bool(att["status"] in _IPOPT_OK and att["verified"]),
                       message=msg, T=T, t=att["t"], Ma=att["Ma"], cos_psi=att["cos_psi"],
                       verified=att["verified"], x_final=att["x_final"], x_ocp=att["x_ocp"],
                       targets=prob.X, z0=prob.z0, q0=prob.q0, tol=prob.tol, baselines=bases,
                       baseline_T=float(best.T), solve_time=solve_time, iterations=its,
                       build_time=build_time, n_elements=mesh.E, start=prob.start,
                       labels=group.labels)


# ----------------------------------------------------------------------------------------
# robustness
# ----------------------------------------------------------------------------------------
def perturbed(swimmer: Swimmer, rng: np.random.Generator, *, rel: float = 0.03,
              angle_deg: float = 3.0) -> Swimmer:
    """One perturbed copy: ``M12``, ``M22`` entrywise times ``1 + rel xi`` (``M22``
    re-symmetrised), the magnetisation turned by exactly ``angle_deg`` about a random axis
    perpendicular to it (the perturbation of :func:`symswim.transition.perturbed_swimmers`).

    Parameters
    ----------
    swimmer : Swimmer
    rng : numpy.random.Generator
    rel : float
        Relative size of the entrywise perturbations.
    angle_deg : float
        Angle by which the magnetisation is turned.

    Returns
    -------
    Swimmer
        Named ``swimmer.name + "~"``.

    Examples
    --------
    >>> from symswim import load_swimmer
    >>> A = load_swimmer("A")
    >>> B = perturbed(A, np.random.default_rng(0))
    >>> B.name, round(float(np.degrees(np.arccos(A.magnetisation @ B.magnetisation))), 6)
    ('A~', 3.0)
    """
    M12 = np.asarray(swimmer.M12) * (1 + rel * rng.standard_normal((3, 3)))
    E = rng.standard_normal((3, 3))
    M22 = np.asarray(swimmer.M22) * (1 + rel * 0.5 * (E + E.T))
    m = np.asarray(swimmer.magnetisation)
    a = rng.standard_normal(3)
    a -= a.dot(m) * m
    a /= np.linalg.norm(a)
    ang = math.radians(angle_deg)
    return Swimmer.from_mobility(M12, M22, math.cos(ang) * m + math.sin(ang) * a,
                                 name=swimmer.name + "~", source="perturbed")


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class GroupRobustness:
    """Success of one steering control on perturbed groups.

    ``errors`` (trials, n): ``|z_i(T) - X_i|`` (``l_0``); ``success_rate``: fraction of
    trials with every swimmer within ``tol``; ``tol``, ``rel``, ``angle_deg``.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim.group import GroupRobustness
    >>> r = GroupRobustness(success=True, message="hand-made", trials=2, success_rate=0.5,
    ...                     errors=np.array([[0.1, 0.2], [0.3, 0.9]]), tol=0.5, rel=0.03,
    ...                     angle_deg=3.0)
    >>> d = r.as_dict()
    >>> d["median_error"], d["max_error"]
    (0.25, 0.9)
    """

    success: bool
    message: str
    trials: int
    success_rate: float
    errors: np.ndarray
    tol: float
    rel: float
    angle_deg: float

    def as_dict(self) -> dict:
        return {"trials": self.trials, "success_rate": self.success_rate,
                "errors": self.errors.tolist(), "tol": self.tol, "rel": self.rel,
                "angle_deg": self.angle_deg, "median_error": float(np.median(self.errors)),
                "max_error": float(np.max(self.errors))}


def steering_robustness(group: Group, result: SteerResult, *, trials: int = 10,
                        seed: int | Sequence[int] = 0,
                        rel: float = 0.03, angle_deg: float = 3.0) -> GroupRobustness:
    """Apply ``result``'s control unchanged to ``trials`` perturbed groups (every swimmer
    perturbed independently, same start orientations) and simulate.

    Parameters
    ----------
    group : Group
    result : SteerResult
        Its ``t``, ``Ma``, ``cos_psi``, ``q0``, ``z0``, ``targets`` and ``tol`` are used.
    trials : int
    seed : int or seed sequence
        Seed of :func:`numpy.random.default_rng`.
    rel, angle_deg : float
        Size of the perturbations (:func:`perturbed`).

    Returns
    -------
    GroupRobustness

    Notes
    -----
    On a real steering control (thousands of ``t_c``) this takes seconds; the example uses
    a hand-made result holding one driving for 400 ``t_c``.

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> q0 = start_states(g, Ma=0.009, cos_psi=0.0)
    >>> res = SteerResult(success=True, message="hand-made", T=400.0, t=np.array([0.0, 400.0]),
    ...                   Ma=np.array([0.02]), cos_psi=np.array([0.0]), verified=True,
    ...                   x_final=np.zeros(2), x_ocp=np.zeros(2), targets=np.zeros(2),
    ...                   z0=np.zeros(2), q0=q0, tol=0.5, baselines={}, baseline_T=400.0,
    ...                   solve_time=0.0, iterations=0, start=(0.009, 0.0), labels=g.labels)
    >>> rob = steering_robustness(g, res, trials=2)
    >>> rob.success_rate, np.round(rob.errors, 2).tolist()
    (1.0, [[0.18, 0.2], [0.19, 0.21]])
    """
    rng = np.random.default_rng(seed)
    errs = np.zeros((int(trials), len(group)))
    for k in range(int(trials)):
        members = tuple(dataclasses.replace(m, swimmer=perturbed(m.swimmer, rng, rel=rel,
                                                                 angle_deg=angle_deg))
                        for m in group.members)
        g = dataclasses.replace(group, members=members)
        sim = simulate_group(g, result.t, result.Ma, result.cos_psi, result.q0, z0=result.z0,
                             t_eval=result.t[-1:], rtol=1e-8, atol=1e-10)
        errs[k] = np.abs(sim.z_final - result.targets)
    ok = np.all(errs <= result.tol, axis=1)
    return GroupRobustness(success=True, message="ok", trials=int(trials),
                           success_rate=float(np.mean(ok)), errors=errs, tol=result.tol,
                           rel=rel, angle_deg=angle_deg)


# ----------------------------------------------------------------------------------------
# robustness under thermal noise (symswim.noise)
# ----------------------------------------------------------------------------------------
def langevin_numbers(group: Group, xi: float) -> np.ndarray:
    """Each swimmer's Langevin number ``xi_i = |m_i| B / (k_B T)`` from the reference's
    ``xi`` (same field and temperature: ``xi_i = xi |m_i| / |m_0|`` with physical data; the
    same ``xi`` for all without, as the swimmers then share one scaling).

    Parameters
    ----------
    group : Group
    xi : float
        The reference swimmer's Langevin number (``> 0``).

    Returns
    -------
    ndarray (n,)

    Raises
    ------
    symswim.errors.InputError
        ``xi <= 0`` or NaN.

    Examples
    --------
    >>> langevin_numbers(load_group("A_pair"), 50.0).tolist()
    [50.0, 50.0]
    >>> langevin_numbers(load_group("A_pair"), 0.0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: the Langevin number must be > 0, got 0.0
    """
    xi = float(xi)
    if not (xi > 0) or math.isnan(xi):
        raise InputError(f"the Langevin number must be > 0, got {xi}")
    if not group.physical:
        return np.full(len(group), xi)
    m0 = group.members[0].swimmer.physical.moment
    return np.array([xi * m.swimmer.physical.moment / m0 for m in group.members])


def _noisy_member(member, xi, t, Ma, cp, q0, z0, trials, rng, dt_factor):
    """End positions (group units) of ``trials`` Langevin trajectories of one swimmer under
    the piecewise-constant control (geometric Heun of :class:`symswim.noise.Model`, own
    units; step ``dt_factor`` times :func:`symswim.noise.default_dt` at the leg's
    driving)."""
    from .noise import Model, default_dt

    model = Model(member.swimmer, xi)
    r = member.ratio
    q = np.tile(np.asarray(q0, dtype=float)[:, None], (1, trials))
    x = np.zeros((3, trials))
    x[2] = z0 / member.length_ratio
    phase = np.zeros(trials)
    for k in range(Ma.size):
        dur = (t[k + 1] - t[k]) / r
        steps = max(1, int(math.ceil(dur / (dt_factor * default_dt(model, r * Ma[k])))))
        h = dur / steps
        for _ in range(steps):
            Z = rng.standard_normal((model.n_noise, trials))
            q, x, phase, _, _ = model.step(q, x, phase, h, Z, r * Ma[k], cp[k])
    return x[2] * member.length_ratio


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class NoisyRobustness:
    """Success of one steering control under thermal noise.

    ``langevin`` (K,): the reference swimmer's Langevin numbers ``xi = |m| B/(k_B T)``
    (``inf``: no noise, the same Heun scheme); ``z_final`` (K, trials, n) end positions;
    ``success_rate`` (K,): fraction of trials with every swimmer within ``tol``;
    ``mean_error`` (K, n) of ``|z_i(T) - X_i|``; ``dt_factor`` the step relative to
    :func:`symswim.noise.default_dt`.

    Examples
    --------
    >>> import numpy as np
    >>> from symswim.group import NoisyRobustness
    >>> r = NoisyRobustness(success=True, message="hand-made",
    ...                     langevin=np.array([100.0, np.inf]), trials=2,
    ...                     z_final=np.zeros((2, 2, 2)), success_rate=np.array([0.5, 1.0]),
    ...                     mean_error=np.zeros((2, 2)), tol=0.5, seed=0, dt_factor=1.0)
    >>> r.as_dict()["langevin"], r.as_dict()["success_rate"]
    ([100.0, None], [0.5, 1.0])
    """

    success: bool
    message: str
    langevin: np.ndarray
    trials: int
    z_final: np.ndarray
    success_rate: np.ndarray
    mean_error: np.ndarray
    tol: float
    seed: int
    dt_factor: float

    def as_dict(self) -> dict:
        return {"langevin": [None if math.isinf(x) else x for x in self.langevin.tolist()],
                "trials": self.trials, "success_rate": self.success_rate.tolist(),
                "mean_error": self.mean_error.tolist(), "tol": self.tol, "seed": self.seed,
                "dt_factor": self.dt_factor}


def noisy_robustness(group: Group, result: SteerResult, langevin: ArrayLike, *,
                     trials: int = 20, seed: int = 0,
                     dt_factor: float = 1.0) -> NoisyRobustness:
    """Apply ``result``'s control (``t``, ``Ma``, ``cos_psi``, ``q0``, ``z0``, ``targets``,
    ``tol``) unchanged to ``trials`` noisy copies of every swimmer for each Langevin number
    in ``langevin`` (:func:`langevin_numbers` converts it to each swimmer's; ``inf`` is the
    deterministic limit of the same scheme) and report how many end within ``tol``. The
    noise of one ``(seed, xi)`` is the same whatever the other Langevin numbers.

    Parameters
    ----------
    group : Group
    result : SteerResult or similar
        Anything with the attributes listed above.
    langevin : float or sequence of float
        Reference Langevin numbers (``inf`` allowed).
    trials : int
    seed : int
    dt_factor : float
        Step relative to :func:`symswim.noise.default_dt`.

    Returns
    -------
    NoisyRobustness

    Raises
    ------
    symswim.errors.InputError
        ``trials < 1``, ``dt_factor <= 0`` or a Langevin number ``<= 0``.

    Notes
    -----
    On a real steering control this takes seconds to minutes; the example holds one driving
    for 400 ``t_c`` with two trials.

    Examples
    --------
    >>> g = load_group("A_pair")
    >>> q0 = start_states(g, Ma=0.009, cos_psi=0.0)
    >>> res = SteerResult(success=True, message="hand-made", T=400.0, t=np.array([0.0, 400.0]),
    ...                   Ma=np.array([0.02]), cos_psi=np.array([0.0]), verified=True,
    ...                   x_final=np.zeros(2), x_ocp=np.zeros(2), targets=np.zeros(2),
    ...                   z0=np.zeros(2), q0=q0, tol=0.5, baselines={}, baseline_T=400.0,
    ...                   solve_time=0.0, iterations=0, start=(0.009, 0.0), labels=g.labels)
    >>> nr = noisy_robustness(g, res, [100.0, np.inf], trials=2)
    >>> nr.success_rate.tolist(), np.round(nr.mean_error, 2).tolist()
    ([0.5, 1.0], [[0.05, 0.51], [0.19, 0.2]])
    >>> noisy_robustness(g, res, [100.0], trials=0)
    Traceback (most recent call last):
        ...
    symswim.errors.InputError: trials must be >= 1
    """
    xis = np.atleast_1d(np.asarray(langevin, dtype=float))
    if int(trials) < 1:
        raise InputError("trials must be >= 1")
    if not (dt_factor > 0 and math.isfinite(dt_factor)):
        raise InputError(f"dt_factor must be > 0, got {dt_factor}")
    t, Ma, cp = (np.asarray(a, dtype=float) for a in (result.t, result.Ma, result.cos_psi))
    q0, z0 = np.asarray(result.q0, dtype=float), np.asarray(result.z0, dtype=float)
    X = np.asarray(result.targets, dtype=float)
    Z = np.zeros((xis.size, int(trials), len(group)))
    for a, xi in enumerate(xis):
        # the stream depends on (seed, xi), not on xi's place in the list
        rng = np.random.default_rng([int(seed), int(np.float64(xi).view(np.uint64))])
        for i, (m, xi_i) in enumerate(zip(group.members, langevin_numbers(group, xi))):
            Z[a, :, i] = _noisy_member(m, xi_i, t, Ma, cp, q0[i], z0[i], int(trials), rng,
                                       dt_factor)
    err = np.abs(Z - X)
    rate = np.mean(np.all(err <= result.tol, axis=2), axis=1)
    return NoisyRobustness(success=True, message="ok", langevin=xis, trials=int(trials),
                           z_final=Z, success_rate=rate, mean_error=err.mean(axis=1),
                           tol=float(result.tol), seed=int(seed), dt_factor=float(dt_factor))

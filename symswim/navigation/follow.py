"""Path following (issue 27 item 6): track a given 3-D curve with the field's axis as the
control, simulated on the full lab-frame model.

Controller: carrot pursuit with the lag compensated
-----------------------------------------------------
The curve is a polyline (a file of points, or a sampled helix). Every ``dt`` (default an
eighth of a field period) the controller looks at the swimmer's position ``x``, finds the
nearest point of the curve at or after the last one (arc length ``s``; the search runs forward
over a window, so a curve that comes back near itself is followed in order) and the *carrot*
at ``s + L`` (``L`` the look-ahead, default one turning radius ``v_ax / W_safe``). The wanted
swimming direction is ``d = (carrot - x) / |.|``. On its branch the swimmer does not swim
along the axis while the axis turns: the reduced model (:mod:`symswim.navigation.reduced`)
puts its velocity along ``n + D Omega - G Omega x n`` (``G`` the lag, ``D`` the drift rate),
so the axis is aimed at ``d - D Omega + G Omega x n`` (with the turning rate ``Omega`` of the
previous interval, normalised) and turned towards it along the great circle at the safe rate
at most (:func:`~symswim.navigation.pursuit.turn_towards`). The run ends when the nearest
point is the curve's end and the swimmer is within ``tol`` of it, or fails after ``t_max``.

Deviation: the distance of the simulated reference point (``outputs`` per interval) to the
curve (the nearest point of the polyline), its RMS over the outputs (equally spaced in time)
and its largest value. The reference point runs on a small helix (radius
``equilibrium.radius``) about its mean path, which is part of the deviation.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import InputError
from ..files import read_text
from .field import AxisPath, MovingAxisField
from .model import MovingAxisModel, lab_orientation
from .pursuit import advance_axis, turn_towards
from .reduced import ReducedModel

__all__ = ["PathFollowing", "follow_path", "helix_curve", "parse_curve", "read_curve",
           "curve_distance"]

#: Most points of a curve (a file or a helix); more is refused.
MAX_CURVE_POINTS = 1_000_000


@dataclasses.dataclass(frozen=True, eq=False)
class PathFollowing:
    """A path-following run on the full model.

    Attributes
    ----------
    success : bool
        The end of the curve was reached within ``tol``.
    message : str
    T : float
        Duration (units ``t_c``; the last time on failure).
    t : ndarray (n,)
        Output times.
    x : ndarray (n, 3)
        The simulated positions.
    deviation : ndarray (n,)
        Their distances to the curve.
    rms_deviation, max_deviation : float
    curve : ndarray (m, 3)
    progress : float
        Arc length reached / the curve's length.
    lookahead : float

    Examples
    --------
    Returned by :func:`follow_path` (see there).
    """

    success: bool
    message: str
    T: float
    t: np.ndarray
    x: np.ndarray
    deviation: np.ndarray
    rms_deviation: float
    max_deviation: float
    curve: np.ndarray
    progress: float
    lookahead: float

    def as_dict(self) -> dict:
        return {"success": self.success, "message": self.message, "T": self.T,
                "rms_deviation": self.rms_deviation, "max_deviation": self.max_deviation,
                "progress": self.progress, "lookahead": self.lookahead,
                "curve_length": float(_lengths(self.curve)[-1]),
                "x_final": self.x[-1].tolist(), "outputs": int(self.t.size)}


def helix_curve(radius: float, pitch: float, turns: float, *,
                points_per_turn: int = 200) -> np.ndarray:
    """A helix about the ``x`` axis through the origin: ``(pitch th / 2 pi, R (cos th - 1),
    R sin th)``, ``th`` in ``[0, 2 pi turns]``, as ``(m, 3)`` points.

    Examples
    --------
    >>> c = helix_curve(1.0, 2.0, 1.0, points_per_turn=4)
    >>> c.round(6).tolist()
    [[0.0, 0.0, 0.0], [0.5, -1.0, 1.0], [1.0, -2.0, 0.0], [1.5, -1.0, -1.0], [2.0, 0.0, -0.0]]
    """
    vals = [float(v) for v in (radius, pitch, turns)]
    if not all(math.isfinite(v) and v > 0 for v in vals):
        raise InputError(f"a helix needs R, PITCH, TURNS finite and > 0, got "
                         f"{','.join(f'{v:g}' for v in vals)}")
    R, p, k = vals
    m = int(math.ceil(points_per_turn * k))
    if m > MAX_CURVE_POINTS:
        raise InputError(f"the helix has {m} points (at most {MAX_CURVE_POINTS}): fewer TURNS")
    th = np.linspace(0.0, 2 * math.pi * k, m + 1)
    return np.stack([p * th / (2 * math.pi), R * (np.cos(th) - 1.0), R * np.sin(th)], axis=1)


def read_curve(path, *, length_unit: float | None = None) -> np.ndarray:
    """The points of a curve file: CSV rows ``x,y,z`` (body lengths; a header line allowed),
    at least two distinct points.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "c.csv"
    >>> _ = f.write_text("x,y,z\\n0,0,0\\n1,0,0\\n1,1,0\\n")
    >>> read_curve(f).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    """
    text = read_text(path, "curve file")
    rows = [r for r in text.splitlines() if r.strip()]
    if rows and rows[0].replace(" ", "").lower() == "x,y,z":
        rows = rows[1:]
    if len(rows) > MAX_CURVE_POINTS:
        raise InputError(f"curve file {path}: {len(rows)} points (at most {MAX_CURVE_POINTS})")
    pts = []
    for i, r in enumerate(rows, 1):
        try:
            v = [float(c) for c in r.split(",")]
        except ValueError:
            v = []
        if len(v) != 3 or not all(math.isfinite(c) for c in v):
            raise InputError(f"curve file {path}: row {i} is not x,y,z (3 finite numbers): "
                             f"{r[:40]!r}")
        pts.append(v)
    return _check_curve(np.array(pts, dtype=float).reshape(-1, 3), f"curve file {path}")


def parse_curve(spec: str) -> np.ndarray:
    """The curve of ``--follow``: ``helix:R,PITCH,TURNS`` (:func:`helix_curve`) or a CSV file
    (:func:`read_curve`).

    Examples
    --------
    >>> parse_curve("helix:1,2,0.5").shape
    (101, 3)
    >>> parse_curve("helix:1,2")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: --follow helix:R,PITCH,TURNS needs 3 numbers, got '1,2'
    """
    spec = str(spec)
    if spec.startswith("helix:"):
        vals = spec[len("helix:"):]
        try:
            R, p, k = (float(v) for v in vals.split(","))
        except ValueError:
            raise InputError(f"--follow helix:R,PITCH,TURNS needs 3 numbers, got "
                             f"{vals!r}") from None
        return helix_curve(R, p, k)
    return read_curve(spec)


def _check_curve(pts, what):
    if len(pts) < 2:
        raise InputError(f"{what}: a curve needs at least two points")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 0])
    pts = pts[keep]
    if len(pts) < 2:
        raise InputError(f"{what}: a curve needs at least two distinct points")
    return pts


def _lengths(curve):
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])


def curve_distance(curve, x) -> np.ndarray:
    """The distance of each point ``x (n, 3)`` to the polyline ``curve (m, 3)``.

    Examples
    --------
    >>> curve_distance([[0, 0, 0], [1, 0, 0]], [[0.5, 0.3, 0], [2, 0, 0]]).round(9).tolist()
    [0.3, 1.0]
    """
    c = np.asarray(curve, dtype=float)
    x = np.atleast_2d(np.asarray(x, dtype=float))
    a, d = c[:-1], np.diff(c, axis=0)
    out = np.full(len(x), np.inf)
    for i in range(0, len(x), 2048):   # chunks: (chunk, m) at a time
        xi = x[i:i + 2048, None, :]
        s = np.clip(np.einsum("nmk,mk->nm", xi - a, d) / np.einsum("mk,mk->m", d, d), 0, 1)
        r = np.linalg.norm(xi - (a + s[..., None] * d), axis=2)
        out[i:i + 2048] = r.min(axis=1)
    return out


class _Tracker:
    """The nearest point (forward search) and the carrot on the curve."""

    def __init__(self, curve, lookahead):
        self.c, self.L = curve, float(lookahead)
        self.s_nodes = _lengths(curve)
        self.length = float(self.s_nodes[-1])
        self.k = 0

    def nearest(self, x) -> float:
        """Arc length of the nearest point of the segments from the last one on (a window
        of the look-ahead plus two segments)."""
        hi = int(np.searchsorted(self.s_nodes, self.s_nodes[self.k] + 2 * self.L)) + 2
        seg = slice(self.k, min(hi, len(self.c) - 1))
        a, d = self.c[seg.start:seg.stop], np.diff(self.c[seg.start:seg.stop + 1], axis=0)
        s = np.clip(((x - a) * d).sum(axis=1) / (d * d).sum(axis=1), 0, 1)
        r = np.linalg.norm(x - (a + s[:, None] * d), axis=1)
        j = int(np.argmin(r))
        self.k = seg.start + j
        return float(self.s_nodes[self.k] + s[j] * np.linalg.norm(d[j]))

    def point(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.length)
        return np.array([np.interp(s, self.s_nodes, self.c[:, i]) for i in range(3)])


def follow_path(swimmer, model: ReducedModel, curve, *, lookahead: float | None = None,
                dt: float | None = None, tol: float | None = None, t_max: float | None = None,
                compensate: bool = True, outputs: int = 4, flow=None, wall=None,
                rtol: float = 1e-8, atol: float = 1e-10) -> PathFollowing:
    """Follow ``curve (m, 3)`` from its first point (the swimmer on the model's branch, the
    axis along the curve's first direction), module docstring.

    Parameters
    ----------
    swimmer : Swimmer
    model : ReducedModel
        The branch, its driving and safe turning rate.
    curve : array_like (m, 3)
    lookahead : float, optional
        ``L`` (default one turning radius; shorter follows closer, down to the helix the
        reference point runs on: bench/bench_navigation_follow.py).
    dt : float, optional
        Control interval (default an eighth of a field period).
    tol : float, optional
        Distance to the end that ends the run (default ``L / 2``).
    t_max : float, optional
        Default twice the curve's length over ``v_ax`` plus ten periods.
    compensate : bool
        Aim the axis so that the reduced model's velocity points at the carrot.
    outputs : int
        Simulated positions per control interval (for the deviation).
    flow, wall : optional
        The environment of the full model (:mod:`symswim.environment`).

    Returns
    -------
    PathFollowing

    Examples
    --------
    A tenth of a turn of a helix of radius 1 and pitch 3:

    >>> from symswim import load_swimmer
    >>> from symswim.navigation.reduced import reduced_model
    >>> A = load_swimmer("A")
    >>> m = reduced_model(A, Ma_bounds=(0, 0.026), cos_psi_bounds=(0, 0))
    >>> r = follow_path(A, m, helix_curve(1.0, 3.0, 0.1))
    >>> r.success, bool(r.rms_deviation < 0.05), bool(r.max_deviation < 0.1)
    (True, True, True)
    """
    c = _check_curve(np.asarray(curve, dtype=float).reshape(-1, 3), "the curve")
    Tp = 2 * math.pi / model.Ma
    L = model.v_ax / model.W_safe if lookahead is None else float(lookahead)
    opt = dict(dt=Tp / 8 if dt is None else float(dt), tol=L / 2 if tol is None else float(tol),
               compensate=bool(compensate), outputs=int(outputs), rtol=rtol, atol=atol)
    for name in ("dt", "tol"):
        if not (math.isfinite(opt[name]) and opt[name] > 0):
            raise InputError(f"{name} must be finite and > 0, got {opt[name]!r}")
    if not (math.isfinite(L) and L > 0):
        raise InputError(f"the look-ahead must be finite and > 0, got {L!r}")
    tr = _Tracker(c, L)
    opt["t_max"] = (2 * tr.length / model.v_ax + 10 * Tp) if t_max is None else float(t_max)
    n = (c[1] - c[0]) / np.linalg.norm(c[1] - c[0])
    first = MovingAxisField(AxisPath.fixed(n), Ma=model.Ma, cos_psi=model.cos_psi)
    y = np.concatenate([c[0], lab_orientation(model.equilibrium.quaternion, first)])
    full = MovingAxisModel(swimmer, flow=flow, wall=wall)
    return _loop(full, model, tr, y, n, first.axis.frame0, opt)


def _aim(model, d, n, omega, compensate):
    """The axis that makes the reduced model's velocity point along ``d``."""
    if not compensate:
        return d
    a = d - model.drift_rate * omega + model.lag_rate * np.cross(omega, n)
    return a / np.linalg.norm(a)


def _loop(full, model, tr, y, n, F, opt):
    """The control loop of :func:`follow_path`."""
    dt, t, omega = opt["dt"], 0.0, np.zeros(3)
    ts, xs, msg, ok = [0.0], [y[:3].copy()], "", False
    while True:
        x = y[:3]
        s = tr.nearest(x)
        if tr.length - s <= 1e-9 * tr.length + opt["tol"] and \
                np.linalg.norm(x - tr.c[-1]) <= opt["tol"]:
            ok, msg = True, f"reached the end of the curve at T = {t:.6g}"
            break
        if t >= opt["t_max"]:
            msg = f"did not reach the end of the curve by t = {t:.6g}"
            break
        d = tr.point(s + tr.L) - x
        n1 = turn_towards(n, _aim(model, d / np.linalg.norm(d), n, omega, opt["compensate"]),
                          model.W_safe * dt)
        st = advance_axis(full, model, y, t, n, n1, F, dt, rtol=opt["rtol"], atol=opt["atol"],
                          outputs=opt["outputs"])
        if not st.success:
            msg = f"the integration failed at t = {t:.6g}"
            break
        k = np.cross(n, n1)
        ang = math.atan2(float(np.linalg.norm(k)), float(np.clip(n @ n1, -1, 1)))
        omega = np.zeros(3) if ang == 0 else k / np.linalg.norm(k) * ang / dt
        ts.extend(t + dt * np.arange(1, opt["outputs"] + 1) / opt["outputs"])
        xs.extend(st.x)
        y, t, n, F = st.y, t + dt, n1, st.frame
    X = np.array(xs)
    dev = curve_distance(tr.c, X)
    rms, mx = float(np.sqrt(np.mean(dev ** 2))), float(dev.max())
    prog = tr.nearest(y[:3]) / tr.length
    return PathFollowing(ok, f"{msg}; deviation RMS {rms:.4g}, largest {mx:.4g}", float(t),
                         np.array(ts), X, dev, rms, mx, tr.c, float(prog), tr.L)

"""Field protocols: the lab-frame field ``B(t)`` a coil controller plays, export and playback.

A protocol is a table of samples ``t_s, Bx_T, By_T, Bz_T`` (seconds, tesla; lab frame, ``z``
the rotation axis of the field). The CSV file has that header; ``#`` comment lines may come
before it, and ``# key = value`` comments carry metadata (symswim writes the swimmer, the
field, and ``q0``, the start orientation the protocol was designed for).

Export
------
A driving ``(Ma(t), cos psi(t))`` at field magnitude ``B`` is the lab field

    B_lab(t) = B (sin psi cos phi, sin psi sin phi, cos psi),   dphi/dt = 2 pi f(t),

with ``f = Ma |m| B / (2 pi eta l^3)`` (:meth:`~symswim.swimmer.Physical.frequency`). For a
piecewise-constant schedule the phase is integrated exactly and continuously across every
change of frequency, ``phi(t) = phi(t_k) + 2 pi f_k (t - t_k)`` on ``[t_k, t_{k+1})``, and
sampled at the rig's rate (``phi(0) = 0``: the field starts along ``+x``). This is the paper's
convention: the field's magnetic frame is ``R3(phi)`` and ``b = (sin psi, 0, cos psi)`` in it.

Playback (derivation in docs/units.md)
--------------------------------------
With ``R`` the body-to-lab rotation, the body-frame field is ``R^T B_lab(t)``; the torque
``|m| m x R^T B_lab`` and the mobility give (dimensional) ``omega = |m| M22 (m x R^T B_lab) /
(eta l^3)`` and ``v = |m| M12 (m x R^T B_lab) / (eta l^2)`` in the body frame, and

    dR/dt = R [omega]x,        dx/dt = R v.

In the time ``tau = t / t_c(B0)`` of a reference field ``B0`` and with ``b = B_lab / B0``:
``omega t_c = P R^T b``, ``v t_c / l = C R^T b``, ``P = M22 [m]x``, ``C = M12 [m]x``. The
lab-to-body rotation ``S = R^T`` obeys ``dS/dtau = [-omega]x S``, the left-multiplication form
of the rotating-frame model of :mod:`symswim.dynamics` (``dQ/dt = [u]x Q``), so its quaternion obeys
``dp/dtau = 1/2 F(p)^T (-omega) - 1/2 (|p|^2 - 1) p``. Between samples the field's magnitude,
polar angle ``psi`` and unwrapped azimuth ``phi`` about the interval's cone axis ``n`` are
linear in time: exact for a field rotating at a constant rate on a cone about ``n`` (linear
interpolation of the components would cut the chord of the turn and lower ``|B|`` by up to
``1 - cos(pi f / rate)``, 5 % at 10 samples per turn), continuous like the current of an
inductive coil, and it needs fewer than half a turn per sample (Nyquist) and no passage of the
field through zero or along ``n`` between two samples. The axis ``n`` is that of the circle
through three consecutive samples (:func:`interval_axes`), so a cone about any fixed axis is
replayed exactly; it is the lab's ``z`` where the samples lie on a cone about ``z`` (and where
three samples fix no circle), which is the scheme about ``z`` alone. CasADi's CVODES
integrates it on the sample grid. For a rotating field this reproduces the rotating-frame
dynamics (``Q = S F R3(phi)``, ``F`` the frame of the axis); the tests compare the two on
constant protocols about ``z`` and about ``x``.

The orientation reported (``q_final``) is in the convention of ``symswim simulate``:
``Q = R^T F R3(phi)`` with ``F`` a frame of the final cone axis (:func:`mean_axis`; the
identity for ``z``) and ``phi`` the azimuth of the field about it, so it can be compared with
the equilibria at the final driving (estimated from the last samples about that axis); the
speed is along that axis.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import NamedTuple

import casadi as ca
import numpy as np

from .cache import ObjectCache
from .dynamics import classify
from .equilibria import solve
from .errors import InputError, SolverError
from .files import atomic_write_text, read_text
from .kinematics import hat, quat_rate_matrix, quat_to_rot, rot_to_quat
from .limits import check_memory

__all__ = ["HEADER", "Protocol", "read_protocol", "constant", "check_sample_rate",
           "interval_axes", "mean_axis",
           "field_factors", "from_schedule", "from_transition", "Playback", "play", "final_driving",
           "FinalDriving"]

#: Column header of a protocol file.
HEADER = ("t_s", "Bx_T", "By_T", "Bz_T")


@dataclasses.dataclass(frozen=True, eq=False)
class Protocol:
    """Samples of a lab-frame field.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times [s], strictly increasing.
    B : ndarray (n, 3)
        Lab-frame field [T] (``z`` the rotation axis).
    metadata : dict
        ``# key = value`` comments of the file (strings).

    Examples
    --------
    >>> p = Protocol(t=[0.0, 0.1], B=[[5e-3, 0.0, 0.0], [0.0, 5e-3, 0.0]])
    >>> p.duration, p.magnitude.tolist(), p.to_csv().splitlines()[0]
    (0.1, [0.005, 0.005], 't_s,Bx_T,By_T,Bz_T')
    """

    t: np.ndarray
    B: np.ndarray
    metadata: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float).reshape(-1)
        B = np.asarray(self.B, dtype=float)
        if B.shape != (t.size, 3):
            raise InputError(f"a protocol needs B of shape ({t.size}, 3), got {B.shape}")
        if t.size < 2:
            raise InputError("a protocol needs at least 2 samples")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(B))):
            raise InputError("a protocol has non-finite samples")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise InputError(f"protocol times must increase strictly (sample {k + 1}: "
                             f"{t[k + 1]!r} after {t[k]!r})")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "B", B)

    @property
    def magnitude(self) -> np.ndarray:
        """``|B(t)|`` [T]."""
        return np.linalg.norm(self.B, axis=1)

    @property
    def phase(self) -> np.ndarray:
        """Unwrapped azimuth ``phi(t)`` of the field about ``z`` [rad]."""
        return np.unwrap(np.arctan2(self.B[:, 1], self.B[:, 0]))

    @property
    def cos_psi(self) -> np.ndarray:
        """``cos psi = Bz / |B|`` (NaN where ``B = 0``)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.B[:, 2] / self.magnitude

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def to_csv(self) -> str:
        """The file's text: metadata comments, the header, one row per sample (``repr``
        precision, lossless)."""
        lines = [f"# {k} = {v}" for k, v in self.metadata.items()]
        lines.append(",".join(HEADER))
        for t, (bx, by, bz) in zip(self.t.tolist(), self.B.tolist()):
            lines.append(f"{t!r},{bx!r},{by!r},{bz!r}")
        return "\n".join(lines) + "\n"

    def save(self, path) -> Path:
        """Write :meth:`to_csv` atomically (see :mod:`symswim.files`)."""
        return atomic_write_text(path, self.to_csv())


def read_protocol(path) -> Protocol:
    """Read a protocol CSV (header ``t_s,Bx_T,By_T,Bz_T``; ``#`` comments before it).

    Examples
    --------
    A protocol round-trips through its file without loss:

    >>> import os, tempfile
    >>> import numpy as np
    >>> p = Protocol(t=[0.0, 0.1], B=[[5e-3, 0.0, 0.0], [0.0, 5e-3, 0.0]], metadata={"a": "1"})
    >>> path = p.save(os.path.join(tempfile.mkdtemp(), "p.csv"))
    >>> back = read_protocol(path)
    >>> bool(np.array_equal(back.B, p.B)), back.metadata
    (True, {'a': '1'})
    """
    path = Path(path)
    text = read_text(path, "protocol")
    meta: dict = {}
    rows = []
    header_seen = False
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not header_seen:
            if not line:
                continue
            if line.startswith("#"):
                body = line[1:].strip()
                if "=" in body:
                    k, v = body.split("=", 1)
                    meta[k.strip()] = v.strip()
                continue
            cols = tuple(c.strip() for c in line.split(","))
            if cols != HEADER:
                raise InputError(f"{path}: line {n}: expected the header {','.join(HEADER)}, "
                                 f"got {line[:60]!r}")
            header_seen = True
            continue
        if not line:
            continue
        parts = line.split(",")
        try:
            vals = [float(x) for x in parts]
        except ValueError:
            vals = None
        if vals is None or len(vals) != 4:
            raise InputError(f"{path}: line {n}: expected 4 numbers, got {line[:60]!r}")
        if not all(math.isfinite(v) for v in vals):
            raise InputError(f"{path}: line {n}: non-finite value")
        rows.append(vals)
    if not header_seen:
        raise InputError(f"{path}: no header {','.join(HEADER)}")
    if len(rows) < 2:
        raise InputError(f"{path}: a protocol needs at least 2 samples, got {len(rows)}")
    a = np.array(rows)
    try:
        return Protocol(a[:, 0], a[:, 1:], meta)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


# ----------------------------------------------------------------------------------------
# export
# ----------------------------------------------------------------------------------------
def _check_rate(sample_rate):
    if not (math.isfinite(sample_rate) and sample_rate > 0):
        raise InputError(f"the sample rate must be positive, got {sample_rate!r}")


def check_sample_rate(sample_rate: float, frequency: float) -> None:
    """Refuse a sample rate at or below the Nyquist rate ``2 frequency`` of the field it
    samples: the field then turns by half a turn or more between samples and its samples
    alias (at 1 kHz a 2 kHz field is sampled at the same phase every time: a static field;
    at 3 Hz a 2 Hz field plays back as 1 Hz the other way round).

    Parameters
    ----------
    sample_rate : float
        Samples per second [Hz], finite and positive.
    frequency : float
        The highest rotation frequency of the field sampled [Hz], ``>= 0``.

    Raises
    ------
    InputError
        A non-positive rate, or ``sample_rate <= 2 frequency``, with the rate needed.

    Examples
    --------
    >>> check_sample_rate(1000.0, 20.0)
    >>> check_sample_rate(1000.0, 2000.0)
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: the sample rate 1000 Hz is not above twice the field frequency
    2000 Hz (Nyquist): the samples would alias; sample faster than 4000 Hz or lower the frequency
    """
    _check_rate(sample_rate)
    f = float(frequency)
    if not (math.isfinite(f) and f >= 0):
        raise InputError(f"the field frequency must be finite and >= 0, got {frequency!r}")
    if not sample_rate > 2.0 * f:
        raise InputError(f"the sample rate {sample_rate:.6g} Hz is not above twice the field "
                         f"frequency {f:.6g} Hz (Nyquist): the samples would alias; sample "
                         f"faster than {2.0 * f:.6g} Hz or lower the frequency")


def field_factors(physical, Ma, *, field: float, frequency_max: float | None) -> np.ndarray:
    """``b_k = min(1, Ma_c / Ma_k)``: the field (in units of ``field``) that keeps every
    interval's frequency at or below ``frequency_max`` (all ones without a limit).

    Examples
    --------
    With the frequency capped at that of ``Ma = 0.015``, the interval at ``Ma = 0.03`` runs at
    half the field:

    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> f_max = ph.frequency(5e-3, 0.015)
    >>> field_factors(ph, [0.01, 0.03], field=5e-3, frequency_max=f_max).round(12).tolist()
    [1.0, 0.5]
    """
    Ma = np.asarray(Ma, dtype=float)
    if frequency_max is None:
        return np.ones_like(Ma)
    if not (math.isfinite(frequency_max) and frequency_max > 0):
        raise InputError(f"frequency_max must be positive, got {frequency_max!r}")
    Ma_c = physical.mason(field, frequency_max)
    return np.where(Ma > Ma_c, Ma_c / np.maximum(Ma, 1e-300), 1.0)


def from_schedule(physical, *, t, Ma, cos_psi, field: float, sample_rate: float,
                  frequency_max: float | None = None, phase0: float = 0.0,
                  metadata=None) -> Protocol:
    """Sample a piecewise-constant non-dimensional schedule as a lab field.

    Parameters
    ----------
    physical : Physical
        The swimmer's physical data (the time unit ``t_c`` and the frequencies).
    t : array_like (K+1,)
        Boundaries of the schedule in units ``t_c`` at ``field`` (``t[0] = 0``).
    Ma, cos_psi : array_like (K,)
        The values on each interval.
    field : float
        Field magnitude [T].
    sample_rate : float
        Controller rate [Hz]; samples at ``k / sample_rate`` up to the end, which is always
        included.
    frequency_max : float, optional
        A rig's frequency limit [Hz]. Intervals whose frequency at ``field`` would exceed it
        are played at ``f_max`` with the field reduced to ``b_k = min(1, Ma_c / Ma_k)`` times
        ``field`` (``Ma_c`` the Mason number at ``field`` and ``f_max``) and stretched in time
        by ``1 / b_k``: in the time ``s = int |B| dt |m| / (eta l^3)`` the dynamics are those
        of the schedule (docs/units.md), so the same non-dimensional trajectory is followed
        within the limit. The phase turned per interval, ``Ma_k (t_k+1 - t_k)``, is unchanged.

    Examples
    --------
    Two intervals of 50 ``t_c`` each, sampled at 100 Hz:

    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> p = from_schedule(ph, t=[0, 50, 100], Ma=[0.01, 0.02], cos_psi=[0.0, 0.5], field=5e-3,
    ...                   sample_rate=100)
    >>> round(p.duration / ph.scaling(5e-3).time, 9), p.t.size
    (100.0, 18)
    """
    _check_rate(sample_rate)
    sc = physical.scaling(field)
    s_b = np.asarray(t, dtype=float)
    Ma = np.asarray(Ma, dtype=float).reshape(-1)
    cp = np.asarray(cos_psi, dtype=float).reshape(-1)
    if s_b.ndim != 1 or s_b.size != Ma.size + 1 or cp.size != Ma.size or Ma.size == 0:
        raise InputError("a schedule needs K+1 boundaries and K values of Ma and cos psi")
    if np.any(np.diff(s_b) <= 0) or abs(s_b[0]) > 0:
        raise InputError("schedule boundaries must start at 0 and increase")
    if np.any(Ma < 0) or np.any(np.abs(cp) > 1):
        raise InputError("a schedule needs Ma >= 0 and cos psi in [-1, 1]")
    beta = field_factors(physical, Ma, field=field, frequency_max=frequency_max)
    dt_k = np.diff(s_b) * sc.time / beta                 # seconds per interval
    tb = np.concatenate([[0.0], np.cumsum(dt_k)])
    omega = Ma * beta / sc.time                          # rad/s per interval
    check_sample_rate(sample_rate, float(np.max(omega)) / (2 * math.pi))
    phase_b = phase0 + np.concatenate([[0.0], np.cumsum(Ma * np.diff(s_b))])
    T = float(tb[-1])
    n_float = math.floor(T * sample_rate * (1 + 1e-12))
    # t, B and the interpolation indices: about 80 bytes per sample (twice that while writing)
    check_memory(160.0 * n_float, f"a protocol of {n_float:.3g} samples",
                 "the duration or the sample rate")
    n = int(n_float)
    ts = np.arange(n + 1) / sample_rate
    if ts[-1] < T * (1 - 1e-12):
        ts = np.append(ts, T)
    k = np.clip(np.searchsorted(tb, ts, side="right") - 1, 0, Ma.size - 1)
    phi = phase_b[k] + omega[k] * (ts - tb[k])
    sp = np.sqrt(np.maximum(1 - cp[k] ** 2, 0.0))
    B = (field * beta[k])[:, None] * np.column_stack([sp * np.cos(phi), sp * np.sin(phi),
                                                      cp[k]])
    meta = {"written_by": "symswim", "field_T": repr(float(field)),
            "sample_rate_Hz": repr(float(sample_rate))}
    if frequency_max is not None:
        meta["frequency_max_Hz"] = repr(float(frequency_max))
    meta.update(metadata or {})
    return Protocol(ts, B, meta)


def constant(physical, *, field: float, frequency: float, cos_psi: float, duration: float,
             sample_rate: float, metadata=None) -> Protocol:
    """A constant driving: ``field`` [T] rotating at ``frequency`` [Hz] on the cone
    ``cos psi`` for ``duration`` [s].

    Examples
    --------
    Illustrative physical data (``l = 20 um``, ``|m| = 1e-12 A m^2``, water) at 5 mT:

    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> p = constant(ph, field=5e-3, frequency=1.5, cos_psi=0.01, duration=2.0, sample_rate=200)
    >>> p.t.size, p.duration, p.metadata["Ma"]  # doctest: +ELLIPSIS
    (401, 2.0, '0.0151...')
    """
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"the duration must be positive, got {duration!r}")
    Ma = physical.mason(field, frequency)
    T = duration / physical.scaling(field).time
    meta = {"Ma": repr(Ma), "cos_psi": repr(float(cos_psi)),
            "frequency_Hz": repr(float(frequency))}
    meta.update(metadata or {})
    return from_schedule(physical, t=[0.0, T], Ma=[Ma], cos_psi=[cos_psi], field=field,
                         sample_rate=sample_rate, metadata=meta)


def from_transition(result, physical, *, field: float, sample_rate: float, hold: float = 0.0,
                    frequency_max: float | None = None, metadata=None) -> Protocol:
    """The protocol of a designed transition (:func:`symswim.transition.design_transition`):
    its control ``(result.t, result.Ma, result.cos_psi)`` at ``field`` [T], then ``hold``
    seconds at the operating point ``(Ma0, cos psi0)``. ``q0`` (the source equilibrium) is
    written to the metadata. ``frequency_max``: see :func:`from_schedule` (the field is
    reduced where the frequency would exceed it; the hold keeps its length in seconds).

    Examples
    --------
    Any object with the control ``t, Ma, cos_psi`` and the ``endpoints`` of a transition
    works; here a hand-made two-interval control from swimmer A's marked point (a designed
    one, from :func:`~symswim.transition.design_transition`, takes seconds):

    >>> from types import SimpleNamespace
    >>> from symswim import load_swimmer
    >>> from symswim.swimmer import Physical
    >>> from symswim.transition import endpoints
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> ends = endpoints(load_swimmer("A"), Ma=0.015, cos_psi=0.01, to="faster")
    >>> control = SimpleNamespace(t=[0.0, 40.0, 80.0], Ma=[0.03, 0.015], cos_psi=[0.3, 0.01],
    ...                           endpoints=ends)
    >>> p = from_transition(control, ph, field=5e-3, sample_rate=1000, hold=0.1)
    >>> p.metadata["to"], p.metadata["hold_s"], len(p.metadata["q0"].split(","))
    ('faster', '0.1', 4)
    """
    if not (math.isfinite(hold) and hold >= 0):
        raise InputError(f"the hold must be >= 0 s, got {hold!r}")
    t = np.asarray(result.t, dtype=float)
    Ma = np.asarray(result.Ma, dtype=float)
    cp = np.asarray(result.cos_psi, dtype=float)
    e = result.endpoints
    if hold > 0:
        b_hold = 1.0
        if frequency_max is not None:
            b_hold = min(1.0, physical.mason(field, frequency_max) / max(e.Ma, 1e-300))
        t = np.append(t, t[-1] + hold * b_hold / physical.scaling(field).time)
        Ma = np.append(Ma, e.Ma)
        cp = np.append(cp, e.cos_psi)
    meta = {"Ma0": repr(float(e.Ma)), "cos_psi0": repr(float(e.cos_psi)), "to": e.to,
            "q0": ",".join(repr(float(x)) for x in e.source.quaternion),
            "q_target": ",".join(repr(float(x)) for x in e.target.quaternion),
            "T_s": repr(float(np.sum(np.diff(np.asarray(result.t, dtype=float))
                                     / field_factors(physical, result.Ma, field=field,
                                                     frequency_max=frequency_max))
                              * physical.scaling(field).time)),
            "hold_s": repr(float(hold))}
    meta.update(metadata or {})
    return from_schedule(physical, t=t, Ma=Ma, cos_psi=cp, field=field,
                         sample_rate=sample_rate, frequency_max=frequency_max, metadata=meta)


# ----------------------------------------------------------------------------------------
# playback
# ----------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class Playback:
    """A protocol played on a swimmer.

    Attributes
    ----------
    success, message
    t_s : ndarray (n,)
        Output times [s]: the sample times, each sample interval subdivided so that the field
        turns by at most 1/32 turn between outputs (at most 16 subdivisions).
    q : ndarray (n, 4)
        Orientation ``Q = R^T F R3(phi)`` at the samples (convention of ``symswim simulate``;
        ``F`` a frame of ``axis``, ``phi`` the field's azimuth about it), ``q4 >= 0``.
    x_m : ndarray (n, 3)
        Lab-frame position [m] (``x(0) = 0``).
    q_final, x_final_m
    Ma, cos_psi, field_T, frequency_Hz : float
        The final driving, estimated from the last samples.
    converged_to : int or None
        Index into ``equilibria.stable`` of the equilibrium the end state has settled on.
    distance : float
        Sign-free quaternion distance to the nearest stable equilibrium.
    speed_m_per_s : float
        Mean speed along ``axis`` over the final window [m/s] (``dz/dt`` for a field on
        cones about ``z``); ``x_final_m`` is the net displacement.
    equilibria : EquilibriumSet
        At the final driving.
    axis : ndarray (3,)
        The final cone axis of the field (:func:`mean_axis`; ``+z`` for cones about ``z``).
    window_s : float

    Examples
    --------
    Returned by :func:`play`; its JSON keys:

    >>> from symswim import load_swimmer
    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> p = constant(ph, field=5e-3, frequency=1.5, cos_psi=0.01, duration=0.5, sample_rate=200)
    >>> r = play(p, load_swimmer("A").with_physical(ph))
    >>> sorted(k for k in r.as_dict() if k.endswith("_m_per_s") or k == "q_final")
    ['q_final', 'speed_m_per_s']
    """

    success: bool
    message: str
    t_s: np.ndarray
    q: np.ndarray
    x_m: np.ndarray
    q_final: np.ndarray
    x_final_m: np.ndarray
    Ma: float
    cos_psi: float
    field_T: float
    frequency_Hz: float
    converged_to: int | None
    distance: float
    speed_m_per_s: float
    equilibria: object
    window_s: float
    samples: int = 0
    axis: np.ndarray = dataclasses.field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def as_dict(self) -> dict:
        v = None
        if self.converged_to is not None:
            v = float(self.equilibria.stable[self.converged_to].v_ax)
        return {"success": self.success, "message": self.message,
                "t_s": float(self.t_s[-1] - self.t_s[0]), "q_final": self.q_final.tolist(),
                "x_final_m": self.x_final_m.tolist(), "converged_to": self.converged_to,
                "distance": self.distance, "speed_m_per_s": self.speed_m_per_s,
                "Ma": self.Ma, "cos_psi": self.cos_psi, "field_T": self.field_T,
                "frequency_Hz": self.frequency_Hz, "v_ax_converged": v,
                "window_s": self.window_s, "samples": self.samples,
                "axis": self.axis.tolist(),
                "outputs": int(self.t_s.size),
                "stable_equilibria": [e.quaternion.tolist() for e in self.equilibria.stable]}


class FinalDriving(NamedTuple):
    """``(field_T, frequency_Hz, cos_psi, Ma)`` of :func:`final_driving` (a tuple:
    ``B, f, cp, Ma = final_driving(...)``).

    Examples
    --------
    >>> FinalDriving(5e-3, 1.5, 0.01, 0.015).frequency_Hz
    1.5
    """

    field_T: float
    frequency_Hz: float
    cos_psi: float
    Ma: float


def final_driving(protocol: Protocol, physical, *, window: int | None = None,
                  axis=None) -> FinalDriving:
    """The driving of the last samples: the mean ``|B|`` and ``cos psi`` and the slope of the
    unwrapped phase (least squares) over the last ``window`` samples (default: the last 5 %,
    at least 3), ``psi`` and the phase about the cone axis ``axis`` (default
    :func:`mean_axis`: the lab's ``z`` for a field on cones about ``z``).

    Returns
    -------
    FinalDriving
        ``(field_T, frequency_Hz, cos_psi, Ma)``.

    Examples
    --------
    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> p = constant(ph, field=5e-3, frequency=1.5, cos_psi=0.01, duration=2.0, sample_rate=200)
    >>> B, f, cp, Ma = final_driving(p, ph)
    >>> round(B, 9), round(f, 9), round(cp, 9)
    (0.005, 1.5, 0.01)
    """
    n = protocol.t.size
    w = max(3, n // 20) if window is None else max(2, int(window))
    w = min(w, n)
    t = protocol.t[-w:]
    mag = protocol.magnitude[-w:]
    B = float(np.mean(mag))
    if not B > 0:
        raise InputError("the protocol ends with zero field: no final driving")
    n_ax = mean_axis(protocol, window=window) if axis is None else \
        np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    F = _frame(n_ax)
    if np.array_equal(F, np.eye(3)):
        cp = float(np.clip(np.mean(protocol.B[-w:, 2] / mag), -1, 1))
        phi = protocol.phase[-w:]
    else:
        cp = float(np.clip(np.mean(protocol.B[-w:] @ n_ax / mag), -1, 1))
        phi = _azimuth(protocol.B[-w:], F)
    span = float(t[-1] - t[0])
    # least squares on the time scaled to [0, 1] (steps of 1e-300 s would break the SVD)
    slope = float(np.polyfit((t - t[0]) / span, phi, 1)[0]) / span if w >= 2 else 0.0
    f = abs(slope) / (2 * math.pi)
    return FinalDriving(B, f, cp, physical.mason(B, f))


#: The playback DAE per swimmer.
_PLAYERS = ObjectCache(max_objects=8)


def _player(swimmer):
    return _PLAYERS.get(swimmer, "dae", lambda: _player_dae(swimmer))


def _player_dae(swimmer):
    P = ca.DM(np.asarray(swimmer.P, dtype=float))
    C = ca.DM(np.asarray(swimmer.M12 @ hat(swimmer.magnetisation), dtype=float))
    p = ca.SX.sym("p", 4)      # quaternion of S = R^T (lab -> body)
    x = ca.SX.sym("x", 3)      # lab position, units l
    u = ca.SX.sym("u", 16)     # (|b|, psi, phi) at tau_k, their slopes, tau_k, the frame
    tau = ca.SX.sym("t")
    mag = u[0] + u[3] * (tau - u[6])
    psi = u[1] + u[4] * (tau - u[6])
    phi = u[2] + u[5] * (tau - u[6])
    frame = ca.reshape(u[7:16], 3, 3)   # columns e1, e2, axis (the identity for the z axis)
    b = frame @ (mag * ca.vertcat(ca.sin(psi) * ca.cos(phi), ca.sin(psi) * ca.sin(phi),
                                  ca.cos(psi)))
    S = quat_to_rot(p)
    bb = S @ b                 # body-frame field
    omega = P @ bb
    v = C @ bb
    dp = 0.5 * quat_rate_matrix(p).T @ (-omega) - 0.5 * (ca.dot(p, p) - 1) * p
    dx = S.T @ v
    return {"x": ca.vertcat(p, x), "u": u, "t": tau, "ode": ca.vertcat(dp, dx)}


def _rz(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def play(protocol: Protocol, swimmer, *, q0=None, rtol: float = 1e-9, atol: float = 1e-11,
         tol: float = 1e-2, window: float | None = None) -> Playback:
    """Play ``protocol`` on ``swimmer`` (which needs :class:`~symswim.swimmer.Physical`
    data): integrate the lab-frame body dynamics (module docstring) from ``q0`` and classify
    the end state against the equilibria at the final driving.

    Parameters
    ----------
    q0 : sequence of 4 floats, optional
        Start orientation in the convention of ``symswim simulate`` (``Q = R^T R3(phi(0))``,
        ``phi(0)`` the field's azimuth about the lab's ``z``, whatever its cone axis);
        default the file's ``q0`` metadata, else ``(0, 0, 0, 1)``. The orientations
        reported are about the final cone axis (:attr:`Playback.q`).
    tol : float
        Classification tolerance on the sign-free quaternion distance (as ``simulate``).
    window : float, optional
        The end state must also be within ``tol`` this long [s] before the end (default 10 %
        of the duration); the speed is averaged over the same window.

    Returns
    -------
    Playback

    Examples
    --------
    Started on a stable equilibrium of swimmer A at its own driving, the swimmer stays there:

    >>> from symswim import load_swimmer, solve
    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> A = load_swimmer("A").with_physical(ph)
    >>> eq = solve(A, Ma=0.015, cos_psi=0.01).stable[0]
    >>> p = constant(ph, field=5e-3, frequency=ph.frequency(5e-3, 0.015), cos_psi=0.01,
    ...              duration=2.0, sample_rate=200)
    >>> r = play(p, A, q0=eq.quaternion)
    >>> r.converged_to, r.message
    (0, 'settled on stable equilibrium #0')
    """
    ph = swimmer.physical
    if ph is None:
        raise InputError(f"swimmer {swimmer.name!r} has no [physical] table (length, moment): "
                         "a protocol in SI units cannot be played on it")
    q0 = _start_quaternion(protocol, q0)
    track = _integrate_protocol(protocol, swimmer, q0, rtol=rtol, atol=atol)
    t_all, qs, x_m = track.t_s, track.q, track.x_m
    Bf, ff, cpf, Maf = final_driving(protocol, ph, axis=track.axis)
    eqs = solve(swimmer, Ma=Maf, cos_psi=cpf)
    T = protocol.duration
    win = 0.1 * T if window is None else float(window)
    if not (0 <= win < T):
        raise InputError(f"the window must lie in [0, {T:g}) s, got {win!r}")
    kb = int(np.searchsorted(t_all - t_all[0], T - win))
    kb = min(max(kb, 0), t_all.size - 1)
    cl = classify(qs[-1], qs[kb], eqs, tol=tol, window=win)
    label = int(cl.labels[0])
    dist = float(np.min(cl.distance[0])) if cl.distance.size else math.nan
    dtw = t_all[-1] - t_all[kb]
    speed = float((x_m[-1] - x_m[kb]) @ track.axis / dtw) if dtw > 0 else math.nan
    conv = None if label < 0 else label
    msg = (f"settled on stable equilibrium #{conv}" if conv is not None
           else "did not settle on a stable equilibrium within the tolerance")
    return Playback(success=True, message=msg, t_s=t_all, q=qs, x_m=x_m, q_final=qs[-1],
                    x_final_m=x_m[-1], Ma=Maf, cos_psi=cpf, field_T=Bf, frequency_Hz=ff,
                    converged_to=conv, distance=dist, speed_m_per_s=speed, equilibria=eqs,
                    window_s=win, samples=int(protocol.t.size), axis=track.axis)


def _start_quaternion(protocol: Protocol, q0) -> np.ndarray:
    """The unit start quaternion: ``q0``, else the file's ``q0`` metadata, else identity."""
    if q0 is None and "q0" in protocol.metadata:
        try:
            q0 = [float(v) for v in protocol.metadata["q0"].split(",")]
        except ValueError:
            raise InputError("the protocol's q0 metadata is not 4 numbers") from None
    q0 = np.array([0.0, 0.0, 0.0, 1.0] if q0 is None else q0, dtype=float).reshape(-1)
    if q0.shape != (4,) or not np.all(np.isfinite(q0)) or np.linalg.norm(q0) < 1e-12:
        raise InputError("q0 must be 4 finite numbers, not all zero")
    return q0 / np.linalg.norm(q0)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Track:
    """A played protocol: times [s], quaternions ``Q = R^T F R3(phi)`` (``F`` the frame of
    the final cone axis ``axis``), lab positions [m]."""

    t_s: np.ndarray
    q: np.ndarray
    x_m: np.ndarray
    axis: np.ndarray


#: Largest playback accepted, in radians turned (the swimmer's rotation ``sigma1 tau_end``
#: at the largest field plus the field's phase turned): measured about 0.35 ms per radian
#: (constant protocols on A, 2-200 s at 20-200 samples/s), so 1e6 rad is about 6 minutes.
MAX_PLAY_RADIANS = 1e6


def _check_play_work(swimmer, tau_end, turned):
    """Refuse, before CVODES starts, a playback that cannot finish: a protocol lasting
    ``tau_end`` times ``t_c`` at its largest field (a field of 1e30 T, samples at 0 and
    1e300 s) needs of the order of ``sigma1 tau_end`` radians of rotation to integrate, plus
    the field's phase ``turned``."""
    s1 = float(np.linalg.norm(np.asarray(swimmer.P, dtype=float), 2))
    with np.errstate(over="ignore", invalid="ignore"):
        work = s1 * tau_end + turned
    if not work <= MAX_PLAY_RADIANS:
        raise InputError(f"the protocol lasts {tau_end:.3g} t_c at its largest field, "
                         f"about {work:.2g} rad of rotation to integrate (more than "
                         f"{MAX_PLAY_RADIANS:.0e}, about 6 minutes): shorten it or lower the "
                         "field")


def _integrate_protocol(protocol: Protocol, swimmer, q0, *, rtol, atol) -> _Track:
    """Integrate the lab-frame dynamics (CVODES) with ``(|B|, psi, phi)`` linear between
    samples about each interval's cone axis (:func:`interval_axes`), on a grid of at least 32
    outputs per field turn (at most 16 per sample)."""
    ph = swimmer.physical
    mag = protocol.magnitude
    B0 = float(np.max(mag))
    if not B0 > 0:
        raise InputError("the protocol's field is zero throughout")
    sc = ph.scaling(B0)
    tau = (protocol.t - protocol.t[0]) / sc.time
    axes = interval_axes(protocol)
    frames = np.stack([_frame(n) for n in axes])                       # (n-1, 3, 3)
    start, end = _interval_polar(protocol, frames, B0)                 # (n-1, 3) each
    _check_play_work(swimmer, float(tau[-1]), float(np.sum(np.abs(end[:, 2] - start[:, 2]))))
    dt = np.diff(tau)
    slope = (end - start) / dt[:, None]   # linear in (|B|, psi, phi) between samples
    # the frames column by column (CasADi's reshape is column-major)
    U = np.column_stack([start, slope, tau[:-1],
                         frames.transpose(0, 2, 1).reshape(-1, 9)]).T
    final = mean_axis(protocol)
    F_end = _frame(final)
    # S0 = R0^T = Q0 R3(-phi0): q0 in the convention Q = R^T R3(phi), phi the field's
    # azimuth about the lab's z at t = 0 (that of the files' q0)
    p0 = rot_to_quat(quat_to_rot(q0) @ _rz(-protocol.phase[0]))
    dphi = np.abs(end[:, 2] - start[:, 2])
    r = int(np.clip(math.ceil(float(np.max(dphi, initial=0.0)) / (2 * math.pi / 32)), 1, 16))
    if r > 1:
        frac = np.arange(1, r + 1) / r
        tau_out = (tau[:-1, None] + dt[:, None] * frac[None, :]).reshape(-1)
        U = np.repeat(U, r, axis=1)
    else:
        tau_out = tau[1:]
    F = ca.integrator("protocol", "cvodes", _player(swimmer), 0.0, tau_out,
                      {"abstol": atol, "reltol": rtol, "max_num_steps": 100000})
    try:
        out = F(x0=np.concatenate([p0, np.zeros(3)]), u=U)
    except RuntimeError as exc:
        raise SolverError(f"the integration of the protocol failed: {str(exc).splitlines()[0]}"
                          ) from None
    X = np.column_stack([np.concatenate([p0, np.zeros(3)]), np.asarray(out["xf"])]).T
    tau_all = np.concatenate([[tau[0]], tau_out])
    phi_all = _output_azimuth(protocol, tau, tau_all, frames, start, slope, F_end)
    qs = np.empty((tau_all.size, 4))
    for k in range(tau_all.size):
        qs[k] = rot_to_quat(quat_to_rot(X[k, :4]) @ F_end @ _rz(phi_all[k]))
    return _Track(t_s=protocol.t[0] + tau_all * sc.time, q=qs, x_m=X[:, 4:] * ph.length,
                  axis=final)


_Z = np.array([0.0, 0.0, 1.0])
#: Spread of the unit field's ``z`` over three samples below which they lie on a cone about
#: ``z`` (the scheme about the lab's ``z``: files written by symswim spread by round-off).
_ON_Z_CONE = 1e-9


#: Largest angle between the axes of the two triples of an interval for their common circle
#: to be used [rad]: equal for a fixed cone, apart by an O(1) angle at a kink of the field.
_AGREE = 0.1


def _triple_axes(b):
    """Axis of the circle through each three consecutive unit samples ``b`` (n, 3):
    ``(b1 - b0) x (b2 - b1)`` normalised, right-handed (the field turns positively about it);
    exactly ``+z`` where the three lie on a cone about ``z``; NaN where they fix no circle
    (repeated samples, a field that turns back, a zero field)."""
    d1, d2 = b[1:-1] - b[:-2], b[2:] - b[1:-1]
    c = np.cross(d1, d2)
    size = np.linalg.norm(d1, axis=1) * np.linalg.norm(d2, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        axes = c / np.linalg.norm(c, axis=1, keepdims=True)
        ok = np.linalg.norm(c, axis=1) > 1e-9 * size
    axes[~ok] = np.nan
    z = np.stack([b[:-2, 2], b[1:-1, 2], b[2:, 2]])
    with np.errstate(invalid="ignore"):          # NaN (a zero field) is on no cone
        on_z = np.max(z, axis=0) - np.min(z, axis=0) <= _ON_Z_CONE
    axes[on_z] = _Z
    return axes


def interval_axes(protocol: Protocol) -> np.ndarray:
    """The cone axis of each sample interval (n-1, 3), about which the playback interpolates
    ``(|B|, psi, phi)`` linearly: the axis of the circle through three consecutive samples
    (the interval's and one neighbour's: the mean of the two triples that contain the
    interval, when they agree within 0.1 rad; the one triple of the first and the last
    interval), so that a field turning at a constant rate on a cone about any fixed axis is
    replayed exactly. The lab's ``z`` (the scheme about ``z`` alone) where one of the
    triples lies on a cone about ``z``, where none fixes a circle, where the two disagree (a
    kink: the cone changes between two samples), and with two samples.

    Examples
    --------
    A constant field about ``z``, then the same field turned so that it rotates about ``x``:

    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> p = constant(ph, field=5e-3, frequency=1.5, cos_psi=0.3, duration=1.0, sample_rate=20)
    >>> interval_axes(p)[0].tolist()
    [0.0, 0.0, 1.0]
    >>> G = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # z -> x
    >>> np.abs(np.round(interval_axes(Protocol(p.t, p.B @ G.T))[5], 12)).tolist()
    [1.0, 0.0, 0.0]
    """
    n = protocol.t.size
    axes = np.tile(_Z, (n - 1, 1))
    if n < 3:
        return axes
    mag = protocol.magnitude
    with np.errstate(invalid="ignore", divide="ignore"):
        b = protocol.B / mag[:, None]
    tri = _triple_axes(b)                          # triple j = samples (j, j+1, j+2)
    before = np.vstack([np.full((1, 3), np.nan), tri])[: n - 1]     # triple k-1
    after = np.vstack([tri, np.full((1, 3), np.nan)])[: n - 1]      # triple k
    both = np.stack([before, after])
    is_z = np.any(np.all(both == _Z, axis=-1), axis=0)
    total = np.where(np.isfinite(both), both, 0.0).sum(axis=0)   # the mean's direction
    norm = np.linalg.norm(total, axis=1)
    count = np.isfinite(both[..., 0]).sum(axis=0)
    # the triples agree (within _AGREE rad) where both exist; the first and the last
    # interval have one. Where they disagree (a change of cone between samples: two small
    # circles through a kink) the scheme about z, as before.
    ends = np.zeros(n - 1, dtype=bool)
    ends[[0, -1]] = True
    agree = np.where(count == 2, norm > 2 * math.cos(_AGREE / 2), (count == 1) & ends)
    use = ~is_z & agree
    axes[use] = total[use] / norm[use, None]
    return axes


def mean_axis(protocol: Protocol, *, window: int | None = None) -> np.ndarray:
    """The mean cone axis of the last ``window`` samples (default as :func:`final_driving`):
    exactly ``+z`` for a field on cones about ``z`` (either way round), else the normalised
    mean of :func:`interval_axes`, right-handed (the field turns positively about it).

    Examples
    --------
    >>> from symswim.swimmer import Physical
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> p = constant(ph, field=5e-3, frequency=1.5, cos_psi=0.3, duration=1.0, sample_rate=20)
    >>> mean_axis(p).tolist()
    [0.0, 0.0, 1.0]
    """
    n = protocol.t.size
    w = max(3, n // 20) if window is None else max(2, int(window))
    axes = interval_axes(protocol)[-(min(w, n) - 1):]
    if np.all(axes == _Z):
        return _Z.copy()
    m = axes.mean(axis=0)
    return m / np.linalg.norm(m)


def _frame(n):
    """Right-handed orthonormal ``(e1, e2, n)`` as columns; the identity for ``n = +z``."""
    if np.array_equal(n, _Z):
        return np.eye(3)
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(ref, n)
    e1 /= np.linalg.norm(e1)
    return np.column_stack([e1, np.cross(n, e1), n])


def _azimuth(B, frame):
    """Azimuth of the rows of ``B`` about the frame's axis (from its ``e1``), unwrapped."""
    local = B @ frame
    return np.unwrap(np.arctan2(local[:, 1], local[:, 0]))


def _interval_polar(protocol: Protocol, frames, B0):
    """``(|B|/B0, psi, phi)`` at the start and the end of each interval about its own frame;
    about ``z`` exactly today's values (``psi = arccos(Bz/|B|)``, the unwrapped phase)."""
    mag = protocol.magnitude
    with np.errstate(invalid="ignore", divide="ignore"):
        psi = np.arccos(np.clip(protocol.B[:, 2] / mag, -1, 1))
    psi = np.where(mag > 0, psi, 0.0)
    polar = np.column_stack([mag / B0, psi, protocol.phase])
    start, end = polar[:-1].copy(), polar[1:].copy()
    k = np.flatnonzero(~np.all(frames == np.eye(3), axis=(1, 2)))
    if k.size:
        F = frames[k]
        for out, i in ((start, k), (end, k + 1)):      # B @ F: components in the frame
            local = np.einsum("ki,kij->kj", protocol.B[i], F)
            with np.errstate(invalid="ignore", divide="ignore"):
                out[k, 1] = np.arccos(np.clip(local[:, 2] / mag[i], -1, 1))
            out[k, 2] = np.arctan2(local[:, 1], local[:, 0])
        # the end's azimuth within half a turn of the start's (as np.unwrap of the pair)
        turn = end[k, 2] - start[k, 2]
        end[k, 2] = start[k, 2] + np.mod(turn + math.pi, 2 * math.pi) - math.pi
    return start, end


def _output_azimuth(protocol, tau, tau_all, frames, start, slope, F_end):
    """Azimuth of the interpolated field about ``F_end``'s axis at the outputs (the phase
    linear between samples, as in the ODE, when every frame is the lab's)."""
    if np.all(frames == np.eye(3)) and np.array_equal(F_end, np.eye(3)):
        return np.interp(tau_all, tau, protocol.phase)
    k = np.clip(np.searchsorted(tau, tau_all, side="right") - 1, 0, tau.size - 2)
    mag, psi, phi = (start[k] + slope[k] * (tau_all - tau[k])[:, None]).T
    local = mag[:, None] * np.column_stack([np.sin(psi) * np.cos(phi),
                                            np.sin(psi) * np.sin(phi), np.cos(psi)])
    lab = np.einsum("nij,nj->ni", frames[k], local)
    return _azimuth(lab, F_end)

"""Export a moving-axis field as a protocol file (``t_s,Bx_T,By_T,Bz_T``).

The non-dimensional time of the model is ``tau = t / t_c`` with ``t_c = eta l^3 / (|m| B)`` at
the field magnitude ``B`` (:meth:`symswim.swimmer.Physical.scaling`); the samples are
``B * B_lab(k / rate / t_c)`` at the controller's rate, the end always included, written with
:class:`symswim.protocol.Protocol`. The field's angular rate in the lab is ``|Omega_F + Ma n|``
(the axis' turn adds to the field's rotation); with a rig's ``frequency_max`` it is checked.

``protocol.play`` (``symswim protocol simulate``) replays such a file interpolating each
interval about its cone's axis (the circle through three consecutive samples): exact for a
field rotating at a constant rate about any fixed axis, and close to fourth order in the sample
interval for a turning axis (``docs/navigation.md`` section 3 has the numbers); its summary
gives the speed along the final mean axis.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ..protocol import Protocol
from ..rig import Rig
from ..swimmer import Physical
from .field import AxisPath, MovingAxisField
from .model import field_orientation

__all__ = ["to_protocol", "protocol_start"]


def protocol_start(p0, field: MovingAxisField) -> np.ndarray:
    """The start orientation ``q0`` of a protocol file (``Q = R^T R3(phi(0))``, ``phi(0)`` the
    azimuth of the field at ``t = 0``, the convention of :func:`symswim.protocol.play`) for
    the body-to-lab start quaternion ``p0``.

    Examples
    --------
    >>> from symswim.navigation.field import AxisPath
    >>> f = MovingAxisField(AxisPath.fixed(), Ma=0.02, cos_psi=0.0)
    >>> protocol_start([0, 0, 0, 1], f).tolist()
    [0.0, 0.0, 0.0, 1.0]
    """
    B = field.lab(0.0)
    phi0 = math.atan2(B[1], B[0])
    ref = MovingAxisField(AxisPath.fixed(), Ma=0.0, cos_psi=0.0, chi0=phi0)
    return field_orientation(p0, ref, 0.0)


def to_protocol(field: MovingAxisField, physical: Physical, *, field_T: float, t_end: float,
                sample_rate: float | None = None, p0=None, frequency_max: float | None = None,
                rig: Rig | None = None, metadata=None) -> Protocol:
    """Sample ``field`` on ``[0, t_end]`` (units ``t_c`` at ``field_T``) as a lab protocol.

    Parameters
    ----------
    field : MovingAxisField
    physical : Physical
        The swimmer's physical data.
    field_T : float
        Field magnitude [T].
    t_end : float
        Duration in units ``t_c`` at ``field_T``.
    sample_rate : float, optional
        Controller rate [Hz] (default the rig's).
    p0 : sequence of 4 floats, optional
        Start body-to-lab quaternion, written as ``q0`` metadata in the protocol's convention.
    frequency_max : float, optional
        A rig's frequency limit [Hz]: refused if the field's lab angular rate exceeds it.
    rig : symswim.rig.Rig, optional
        Its ``sample_rate`` and ``frequency_max`` are the defaults, and ``field_T`` must not
        exceed its ``field_max``.

    Returns
    -------
    symswim.protocol.Protocol

    Examples
    --------
    >>> from symswim.navigation.field import AxisPath
    >>> ph = Physical(length=2e-5, moment=1e-12)
    >>> f = MovingAxisField(AxisPath.turning(n0=[0, 0, 1], about=[1, 0, 0], rate=0.002,
    ...                     t_end=200.0), Ma=0.026, cos_psi=0.0)
    >>> p = to_protocol(f, ph, field_T=5e-3, t_end=200.0, sample_rate=50.0)
    >>> p.t.size, round(float(p.magnitude.max()), 12)
    (18, 0.005)
    """
    if not isinstance(field, MovingAxisField):
        raise InputError(f"field must be a MovingAxisField, got {type(field).__name__}")
    if not isinstance(physical, Physical):
        raise InputError("to_protocol needs the swimmer's Physical data")
    if rig is not None:
        if not isinstance(rig, Rig):
            raise InputError(f"rig must be a symswim.rig.Rig, got {type(rig).__name__}")
        if float(field_T) > rig.field_max:
            raise InputError(f"the field {field_T!r} T exceeds the rig's {rig.field_max!r} T")
        sample_rate = rig.sample_rate if sample_rate is None else sample_rate
        frequency_max = rig.frequency_max if frequency_max is None else frequency_max
    if sample_rate is None:
        raise InputError("to_protocol needs a sample_rate (or a rig)")
    field_T, t_end, rate = float(field_T), float(t_end), float(sample_rate)
    for name, v in (("field_T", field_T), ("t_end", t_end), ("sample_rate", rate)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{name} must be finite and > 0, got {v!r}")
    tc = physical.scaling(field_T).time
    T = t_end * tc
    ts = np.arange(math.floor(T * rate * (1 + 1e-12)) + 1) / rate
    if ts[-1] < T * (1 - 1e-12):
        ts = np.append(ts, T)
    B = np.array([field.lab(s / tc) for s in ts])
    _check_rate(field, ts / tc, tc, frequency_max)
    meta = {"written_by": "symswim.navigation", "field_T": repr(field_T),
            "sample_rate_Hz": repr(rate)}
    if p0 is not None:
        meta["q0"] = ",".join(repr(float(v)) for v in protocol_start(p0, field))
    meta.update(metadata or {})
    return Protocol(ts, field_T * B, meta)


def _check_rate(field, tau, tc, frequency_max):
    """Refuse a field that turns faster than the rig's ``frequency_max``."""
    if frequency_max is None:
        return
    fast = max(float(np.linalg.norm(field.magnetic_frame(s)[1])) for s in tau) / tc / (2 * math.pi)
    if fast > frequency_max:
        raise InputError(f"the field turns at up to {fast:.4g} Hz, above the rig's "
                         f"{frequency_max:.4g} Hz")

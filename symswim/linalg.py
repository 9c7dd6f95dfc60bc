"""Small numeric linear algebra shared by the modules (numpy; the CasADi versions are in
:mod:`symswim.symbolic`): the cross-product matrix, quaternion to rotation, overflow-safe unit
vectors. One copy each, so that a convention (the sign of ``[v]x``, the scalar part of ``q``)
lives in one place.

Quaternions are ``(q1, q2, q3, q4)`` with ``q4`` the scalar part (paper section 4.2).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputError

__all__ = ["hat", "quat_to_rot", "unit", "relative_frobenius"]


def hat(v: ArrayLike) -> np.ndarray:
    """``[v]x``, the matrix with ``[v]x w = v x w``; ``v`` of shape ``(..., 3)`` gives
    ``(..., 3, 3)``.

    Parameters
    ----------
    v : array_like (..., 3)
        Vectors.

    Returns
    -------
    ndarray (..., 3, 3)
        Their cross-product matrices.

    Examples
    --------
    >>> hat([1.0, 2.0, 3.0]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    >>> hat(np.zeros((5, 3))).shape
    (5, 3, 3)
    """
    v = np.asarray(v, dtype=float)
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def quat_to_rot(q: ArrayLike) -> np.ndarray:
    """Rotation matrices ``Q(q)`` of the paper's eq. (paramQ) for ``q`` of shape ``(..., 4)``
    (independent of ``|q|``; the numpy twin of :func:`symswim.symbolic.quat_to_rot`).

    Parameters
    ----------
    q : array_like (..., 4)
        Quaternions ``(q1, q2, q3, q4)``, ``q4`` the scalar part; any non-zero norm.

    Returns
    -------
    ndarray (..., 3, 3)
        Rotation matrices.

    Examples
    --------
    A quarter turn about ``z`` (``q = (0, 0, sin 45°, cos 45°)``, here unnormalised):

    >>> quat_to_rot([0.0, 0.0, 1.0, 1.0]).round(12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    q = np.asarray(q, dtype=float)
    q = q / np.max(np.abs(q), axis=-1, keepdims=True)  # overflow-safe, |q| cancels
    q1, q2, q3, q4 = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    n2 = q1**2 + q2**2 + q3**2 + q4**2
    R = np.stack([
        np.stack([q1**2 - q2**2 - q3**2 + q4**2, 2 * (q1 * q2 - q3 * q4),
                  2 * (q1 * q3 + q2 * q4)], -1),
        np.stack([2 * (q1 * q2 + q3 * q4), -q1**2 + q2**2 - q3**2 + q4**2,
                  2 * (q2 * q3 - q1 * q4)], -1),
        np.stack([2 * (q1 * q3 - q2 * q4), 2 * (q2 * q3 + q1 * q4),
                  -q1**2 - q2**2 + q3**2 + q4**2], -1)], -2)
    return R / n2[..., None, None]


def unit(v: ArrayLike, what: str = "the vector") -> np.ndarray:
    """``v / |v|`` computed without overflow or underflow (scaled by the largest component
    first), or a one-line :class:`InputError` for a non-finite or zero vector.

    Parameters
    ----------
    v : array_like
        The vector.
    what : str
        Its name in the error message.

    Returns
    -------
    ndarray
        The unit vector (a copy; bit for bit ``v`` when ``v`` is already normalised).

    Examples
    --------
    >>> unit([3e200, 4e200, 0.0]).tolist()
    [0.6, 0.8, 0.0]
    >>> unit([0.0, 0.0], "the field")
    Traceback (most recent call last):
    ...
    symswim.errors.InputError: the field must not be zero
    """
    v = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(v)):
        raise InputError(f"{what} must be finite, got {v.tolist()}")
    s = float(np.max(np.abs(v))) if v.size else 0.0
    if s == 0.0:
        raise InputError(f"{what} must not be zero")
    if 1e-150 < s < 1e150:  # |v| neither overflows nor underflows: the plain quotient
        n = float(np.linalg.norm(v))
        # a vector already normalised (to round-off) is kept bit for bit, so that files
        # symswim writes load back identical
        return v.copy() if abs(n - 1.0) <= 4 * np.finfo(float).eps else v / n
    w = v / s
    return w / np.linalg.norm(w)


def relative_frobenius(a: ArrayLike, b: ArrayLike) -> float:
    """``|a - b|_F / |b|_F``.

    Parameters
    ----------
    a, b : array_like
        Arrays of the same shape; ``b`` is the reference.

    Returns
    -------
    float

    Examples
    --------
    >>> round(relative_frobenius([[1.0, 0.0], [0.0, 1.1]], np.eye(2)), 6)
    0.070711
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))

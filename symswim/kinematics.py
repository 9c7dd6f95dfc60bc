"""Rigid-body kinematics, one copy each: the cross-product matrix and its inverse, quaternion
product, quaternion to rotation (whole matrix or chosen columns, in both array layouts),
rotation to quaternion, rotation vectors, the matrix ``F(q)`` of ``dq/dt = F(q)^T u / 2``,
quaternion normalisation and distance, and the Fibonacci sphere.

Conventions
-----------
* Quaternions are ``(q1, q2, q3, q4)`` with ``q4`` the scalar part (paper section 4.2), and
  ``Q(q)`` is the rotation matrix of the paper's eq. (paramQ); ``Q(q)`` does not depend on the
  norm of ``q`` unless ``unit=True`` promises that ``|q| = 1``.
* ``[v]x`` is the matrix with ``[v]x w = v x w``.
* Array layout: numpy inputs carry the vector index on the last axis (``(..., 3)``,
  ``(..., 4)``; matrices ``(..., 3, 3)``) unless ``axis=0`` asks for the component-major
  layout ``(4, ...)`` -> ``(3, 3, ...)`` used by the vectorised integrators.

One function per operation dispatches on the type of its argument: a CasADi ``SX``, ``MX``
or ``DM`` gives the CasADi expression (column vectors), anything else the numpy array. The
formula is written once (the entries of ``Q(q)`` and ``F(q)`` are tables shared by both
branches); only the assembly differs, because CasADi matrices do not broadcast over leading
axes. The return type follows the input's type, so a numpy caller never receives a ``DM``.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

__all__ = ["is_casadi", "hat", "vee", "quat_mul", "quat_to_rot", "rotation_columns",
           "rot_to_quat", "rotvec_to_rot", "rotvec_to_quat", "quat_rate_matrix", "quat_rate",
           "normalise_quaternion", "quaternion_distance", "fibonacci_sphere"]

_CASADI = (ca.SX, ca.MX, ca.DM)


def is_casadi(x) -> bool:
    """Whether ``x`` is a CasADi matrix (``SX``, ``MX`` or ``DM``).

    Parameters
    ----------
    x : object

    Returns
    -------
    bool

    Examples
    --------
    >>> is_casadi(ca.SX.sym("x")), is_casadi([1.0, 2.0])
    (True, False)
    """
    return isinstance(x, _CASADI)


def _components(x, n, axis):
    """The ``n`` components of ``x`` along ``axis`` (a CasADi column: its entries)."""
    if is_casadi(x):
        return [x[i] for i in range(n)]
    x = np.asarray(x)
    if x.shape[axis] != n:
        raise ValueError(f"expected {n} components on axis {axis}, got shape {x.shape}")
    return [x[i] for i in range(n)] if axis == 0 else [x[..., i] for i in range(n)]


def _matrix(rows, like, axis=-1):
    """Assemble a nested list of entries (all of one shape) into a matrix: CasADi when
    ``like`` is CasADi, else numpy with the matrix indices last (``axis=-1``) or first
    (``axis=0``)."""
    if is_casadi(like):
        return ca.vertcat(*[ca.horzcat(*row) for row in rows])
    arr = np.array(rows)
    # one matrix (scalar entries): both layouts are the array itself, without moveaxis's cost
    return arr if axis == 0 or arr.ndim == 2 else np.moveaxis(arr, (0, 1), (-2, -1))


def _vector(entries, like, axis=-1):
    if is_casadi(like):
        return ca.vertcat(*entries)
    if all(np.ndim(e) == 0 for e in entries):   # one vector: the same values, without the
        return np.array(entries, dtype=np.result_type(*entries))   # cost of np.stack
    return np.stack(np.broadcast_arrays(*entries), 0 if axis == 0 else -1)


def hat(v):
    """``[v]x``, the matrix with ``[v]x w = v x w``.

    Parameters
    ----------
    v : array_like (..., 3) or casadi SX/MX/DM (3,)
        Vectors (numpy broadcasts over the leading axes).

    Returns
    -------
    ndarray (..., 3, 3) or casadi matrix (3, 3)
        Of the type of ``v``.

    Examples
    --------
    >>> hat([1.0, 2.0, 3.0]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    >>> hat(np.zeros((5, 3))).shape
    (5, 3, 3)
    >>> hat(ca.SX.sym("x", 3)).shape
    (3, 3)
    """
    if not is_casadi(v):
        v = np.asarray(v, dtype=float)
        if v.shape == (3,):           # one vector: the same entries from Python floats (a
            v1, v2, v3 = v.tolist()   # tenth of the cost; the optimiser's inner loop)
            return np.array([[0.0, -v3, v2], [v3, 0.0, -v1], [-v2, v1, 0.0]])
    v1, v2, v3 = _components(v, 3, -1)
    z = 0 if is_casadi(v) else np.zeros(v1.shape)
    return _matrix([[z, -v3, v2], [v3, z, -v1], [-v2, v1, z]], v)


def vee(A):
    """The axial vector of the antisymmetric part of ``A``: ``(A - A^T)/2 = [vee(A)]x``
    (for a skew ``A = [v]x`` this is ``v``).

    Parameters
    ----------
    A : array_like (..., 3, 3) or casadi SX/MX/DM (3, 3)

    Returns
    -------
    ndarray (..., 3) or casadi column (3,)

    Examples
    --------
    >>> vee(hat([1.0, -2.0, 3.0])).tolist()
    [1.0, -2.0, 3.0]
    >>> vee(np.eye(3)).tolist()
    [0.0, 0.0, 0.0]
    """
    if is_casadi(A):
        return 0.5 * ca.vertcat(A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1])
    A = np.asarray(A, dtype=float)
    return 0.5 * np.stack([A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0],
                           A[..., 1, 0] - A[..., 0, 1]], -1)


def quat_mul(a: ArrayLike, b: ArrayLike, *, axis: int = -1) -> np.ndarray:
    """Hamilton product ``a * b`` of quaternions (scalar part last), so that
    ``Q(a * b) = Q(a) Q(b)``; broadcasts over the other axes; real or complex.

    Parameters
    ----------
    a, b : array_like
        Quaternions with their 4 components on ``axis``.
    axis : {-1, 0}
        Where the components are: ``(..., 4)`` or ``(4, ...)``.

    Returns
    -------
    ndarray
        Same layout.

    Examples
    --------
    Two quarter turns about ``z`` make a half turn (unnormalised quaternions):

    >>> quat_mul([0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 1.0, 1.0]).tolist()
    [0.0, 0.0, 2.0, 0.0]
    >>> a, b = np.array([0.1, 0.2, 0.3, 0.9]), np.array([-0.4, 0.1, 0.2, 0.8])
    >>> bool(np.allclose(quat_to_rot(quat_mul(a, b)), quat_to_rot(a) @ quat_to_rot(b)))
    True
    """
    a1, a2, a3, a4 = _components(np.asarray(a), 4, axis)
    b1, b2, b3, b4 = _components(np.asarray(b), 4, axis)
    return _vector([a4 * b1 + b4 * a1 + a2 * b3 - a3 * b2,
                    a4 * b2 + b4 * a2 + a3 * b1 - a1 * b3,
                    a4 * b3 + b4 * a3 + a1 * b2 - a2 * b1,
                    a4 * b4 - a1 * b1 - a2 * b2 - a3 * b3], a1, axis)


def _rot_entries(q1, q2, q3, q4):
    """The nine entries of ``|q|^2 Q(q)`` (eq. paramQ), rows first; one formula for numpy
    arrays of any shape and CasADi scalars."""
    s11, s22, s33, s44 = q1 * q1, q2 * q2, q3 * q3, q4 * q4
    q12, q13, q14 = q1 * q2, q1 * q3, q1 * q4
    q23, q24, q34 = q2 * q3, q2 * q4, q3 * q4
    return [[s11 - s22 - s33 + s44, 2 * (q12 - q34), 2 * (q13 + q24)],
            [2 * (q12 + q34), -s11 + s22 - s33 + s44, 2 * (q23 - q14)],
            [2 * (q13 - q24), 2 * (q23 + q14), -s11 - s22 + s33 + s44]]


def _quaternion_parts(q, axis, unit):
    """``(components, |q|^2 or None)``; numpy quaternions of any norm are first scaled by
    their largest component (overflow-safe; ``|q|`` cancels in ``Q(q)``)."""
    if not is_casadi(q):
        q = np.asarray(q, dtype=float)
        if not unit:
            q = q / np.max(np.abs(q), axis=axis, keepdims=True)
    c = _components(q, 4, -1 if is_casadi(q) else axis)
    return c, None if unit else c[0]**2 + c[1]**2 + c[2]**2 + c[3]**2


def quat_to_rot(q, *, axis: int = -1, unit: bool = False):
    """Rotation matrices ``Q(q)`` of the paper's eq. (paramQ).

    Parameters
    ----------
    q : array_like or casadi SX/MX/DM (4,)
        Quaternions ``(q1, q2, q3, q4)``, ``q4`` the scalar part; numpy broadcasts.
    axis : {-1, 0}
        numpy layout: ``(..., 4) -> (..., 3, 3)`` or ``(4, ...) -> (3, 3, ...)``.
    unit : bool
        ``|q| = 1`` is promised: the division by ``|q|^2`` (and the overflow-safe scaling) is
        skipped. Otherwise any non-zero norm gives the same rotation.

    Returns
    -------
    ndarray or casadi matrix (3, 3)

    Examples
    --------
    A quarter turn about ``z`` (``q = (0, 0, sin 45°, cos 45°)``, here unnormalised):

    >>> quat_to_rot([0.0, 0.0, 1.0, 1.0]).round(12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    >>> quat_to_rot(np.tile([0.0, 0.0, 0.0, 1.0], (7, 1)).T, axis=0, unit=True).shape
    (3, 3, 7)
    >>> np.array(quat_to_rot(ca.DM([0, 0, 1, 1]))).round(12).tolist()[0]
    [0.0, -1.0, 0.0]
    """
    c, n2 = _quaternion_parts(q, axis, unit)
    rows = _rot_entries(*c)
    if is_casadi(q):
        R = _matrix(rows, q)
        return R if n2 is None else R / n2
    R = _matrix(rows, c[0], axis)
    if n2 is None:
        return R
    return R / (n2[None, None] if axis == 0 else n2[..., None, None])


def rotation_columns(q, columns=(0, 1, 2), *, axis: int = -1, unit: bool = False) -> tuple:
    """Chosen columns of ``Q(q)`` (``Q e_j``): the body components of lab axes, without the
    cost of the whole matrix.

    Parameters
    ----------
    q : array_like or casadi SX/MX/DM (4,)
        As for :func:`quat_to_rot`.
    columns : sequence of int
        Which columns, in order.
    axis : {-1, 0}
        numpy layout of ``q`` and of each returned column (``(..., 3)`` or ``(3, ...)``).
    unit : bool
        As for :func:`quat_to_rot`.

    Returns
    -------
    tuple
        One column per entry of ``columns`` (ndarray, or casadi column (3,)).

    Examples
    --------
    ``Q e_3`` for a quarter turn about ``x`` is ``-e_2``:

    >>> s = np.sqrt(0.5)
    >>> (c2,) = rotation_columns([s, 0.0, 0.0, s], (2,))
    >>> c2.round(12).tolist()
    [0.0, -1.0, 0.0]
    """
    c, n2 = _quaternion_parts(q, axis, unit)
    rows = _rot_entries(*c)
    out = []
    for j in columns:
        col = _vector([rows[i][j] for i in range(3)], q if is_casadi(q) else c[0], axis)
        if n2 is not None:
            col = col / (n2 if is_casadi(q) or axis == 0 else n2[..., None])
        out.append(col)
    return tuple(out)


def rot_to_quat(R: ArrayLike) -> np.ndarray:
    """Unit quaternion ``q`` (``q4 >= 0``) with ``quat_to_rot(q) = R`` for a numeric rotation.

    Parameters
    ----------
    R : array_like (3, 3)
        A rotation matrix.

    Returns
    -------
    ndarray (4,)
        ``(q1, q2, q3, q4)`` (Shepperd's method, stable for every rotation).

    Examples
    --------
    A half turn about ``x``:

    >>> rot_to_quat(np.diag([1.0, -1.0, -1.0])).tolist()
    [1.0, 0.0, 0.0, 0.0]
    """
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    # Shepperd's method: pivot on the largest of 4 q_i^2 candidates.
    cands = np.array([1 + 2 * R[0, 0] - tr, 1 + 2 * R[1, 1] - tr, 1 + 2 * R[2, 2] - tr, 1 + tr])
    k = int(np.argmax(cands))
    q = np.empty(4)
    s = 2.0 * np.sqrt(max(cands[k], 0.0))
    if k == 3:
        q[3] = s / 4
        q[0] = (R[2, 1] - R[1, 2]) / s
        q[1] = (R[0, 2] - R[2, 0]) / s
        q[2] = (R[1, 0] - R[0, 1]) / s
    elif k == 0:
        q[0] = s / 4
        q[1] = (R[0, 1] + R[1, 0]) / s
        q[2] = (R[0, 2] + R[2, 0]) / s
        q[3] = (R[2, 1] - R[1, 2]) / s
    elif k == 1:
        q[1] = s / 4
        q[0] = (R[0, 1] + R[1, 0]) / s
        q[2] = (R[1, 2] + R[2, 1]) / s
        q[3] = (R[0, 2] - R[2, 0]) / s
    else:
        q[2] = s / 4
        q[0] = (R[0, 2] + R[2, 0]) / s
        q[1] = (R[1, 2] + R[2, 1]) / s
        q[3] = (R[1, 0] - R[0, 1]) / s
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def rotvec_to_rot(w: ArrayLike) -> np.ndarray:
    """Rodrigues' formula: ``exp([w]x)`` for rotation vectors ``w`` of shape ``(..., 3)``.

    Parameters
    ----------
    w : array_like (..., 3)
        Rotation vectors (axis times angle in radians).

    Returns
    -------
    ndarray (..., 3, 3)

    Examples
    --------
    >>> rotvec_to_rot([0.0, 0.0, np.pi / 2]).round(12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    w = np.asarray(w, dtype=float)
    th = np.linalg.norm(w, axis=-1)
    K = hat(w / np.where(th > 0, th, 1.0)[..., None])
    s, c = np.sin(th)[..., None, None], np.cos(th)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def rotvec_to_quat(phi: ArrayLike, *, axis: int = -1) -> np.ndarray:
    """Unit quaternion of the rotation vector ``phi``: ``Q(q) = exp([phi]x)`` (a series for
    angles below ``1e-4``, exact to round-off).

    Parameters
    ----------
    phi : array_like
        Rotation vectors, components on ``axis`` (``(..., 3)`` or ``(3, ...)``).
    axis : {-1, 0}

    Returns
    -------
    ndarray
        ``(..., 4)`` or ``(4, ...)``.

    Examples
    --------
    >>> rotvec_to_quat([0.0, 0.0, np.pi]).round(12).tolist()
    [0.0, 0.0, 1.0, 0.0]
    """
    p1, p2, p3 = _components(np.asarray(phi, dtype=float), 3, axis)
    th = np.sqrt(p1 * p1 + p2 * p2 + p3 * p3)
    small = th < 1e-4
    ths = np.where(small, 1.0, th)
    s = np.where(small, 0.5 - th * th / 48, np.sin(0.5 * ths) / ths)  # sin(th/2)/th
    return _vector([s * p1, s * p2, s * p3, np.cos(0.5 * th)], p1, axis)


def _rate_rows(q1, q2, q3, q4):
    """The rows of ``F(q)`` (one table for the matrix and its product with ``u``)."""
    return [[q4, -q3, q2, -q1], [q3, q4, -q1, -q2], [-q2, q1, q4, -q3]]


def quat_rate_matrix(q, *, axis: int = -1):
    """``F(q)``, the 3x4 matrix of the quaternion kinematics ``dq/dt = F(q)^T u / 2`` for the
    body angular velocity ``u`` (paper sec. 4.2); ``F(q) q = 0`` and ``F F^T = |q|^2 I``.

    Parameters
    ----------
    q : array_like or casadi SX/MX/DM (4,)
        Quaternions, components on ``axis``.
    axis : {-1, 0}
        numpy layout: ``(..., 4) -> (..., 3, 4)`` or ``(4, ...) -> (3, 4, ...)``.

    Returns
    -------
    ndarray or casadi matrix (3, 4)

    Examples
    --------
    At the identity, ``dq/dt = (u/2, 0)``:

    >>> (0.5 * quat_rate_matrix([0.0, 0.0, 0.0, 1.0]).T @ [2.0, 4.0, 6.0]).tolist()
    [1.0, 2.0, 3.0, 0.0]
    >>> quat_rate_matrix(ca.SX.sym("q", 4)).shape
    (3, 4)
    """
    if not is_casadi(q):
        q = np.asarray(q, dtype=float)
    c = _components(q, 4, -1 if is_casadi(q) else axis)
    return _matrix(_rate_rows(*c), q if is_casadi(q) else c[0], axis)


def quat_rate(q, u, *, axis: int = -1):
    """``F(q)^T u``: the quaternion rate ``dq/dt = F(q)^T u / 2`` times 2 for the body angular
    velocity ``u`` (:func:`quat_rate_matrix` applied, without forming the matrix).

    Parameters
    ----------
    q : array_like or casadi SX/MX/DM (4,)
        Quaternions, components on ``axis``.
    u : array_like or casadi (3,)
        Angular velocities, components on ``axis`` (broadcast against ``q``).
    axis : {-1, 0}
        numpy layout, as for :func:`quat_rate_matrix`.

    Returns
    -------
    ndarray or casadi column (4,)

    Examples
    --------
    >>> q, u = np.array([0.1, -0.2, 0.3, 0.9]), np.array([1.0, 2.0, -1.0])
    >>> bool(np.allclose(quat_rate(q, u), quat_rate_matrix(q).T @ u))
    True
    """
    if not is_casadi(q):
        q = np.asarray(q, dtype=float)
    F = _rate_rows(*_components(q, 4, -1 if is_casadi(q) else axis))
    u0, u1, u2 = _components(u if is_casadi(u) else np.asarray(u, dtype=float), 3,
                             -1 if is_casadi(u) else axis)
    return _vector([F[0][k] * u0 + F[1][k] * u1 + F[2][k] * u2 for k in range(4)],
                   q if is_casadi(q) else F[0][0], axis)


def normalise_quaternion(q: ArrayLike) -> np.ndarray:
    """Unit quaternions (rows, ``(..., 4)``) with ``q4 >= 0`` (``q`` and ``-q`` are one
    orientation).

    Parameters
    ----------
    q : array_like (..., 4)

    Returns
    -------
    ndarray (..., 4)

    Examples
    --------
    >>> normalise_quaternion([0.0, 0.0, 0.0, -2.0]).tolist()
    [-0.0, -0.0, -0.0, 1.0]
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:4] < 0, -q, q)


def quaternion_distance(q: ArrayLike, p: ArrayLike) -> np.ndarray:
    """Sign-free distance ``min(|q - p|, |q + p|)`` between unit quaternions (broadcast over
    leading axes; inputs normalised first). ``2 asin(d/2) = rotation angle / 2``.

    Parameters
    ----------
    q, p : array_like (..., 4)

    Returns
    -------
    ndarray (...)

    Examples
    --------
    ``q`` and ``-q`` are one orientation; a half turn about ``e1`` is at distance ``sqrt 2``:

    >>> float(quaternion_distance([0, 0, 0, 1], [0, 0, 0, -1]))
    0.0
    >>> round(float(quaternion_distance([0, 0, 0, 1], [1, 0, 0, 0])), 6)
    1.414214
    """
    q = np.asarray(q, dtype=float)
    p = np.asarray(p, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    p = p / np.linalg.norm(p, axis=-1, keepdims=True)
    return np.minimum(np.linalg.norm(q - p, axis=-1), np.linalg.norm(q + p, axis=-1))


def fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` nearly uniform unit vectors (Fibonacci lattice), shape ``(n, 3)``.

    Parameters
    ----------
    n : int

    Returns
    -------
    ndarray (n, 3)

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

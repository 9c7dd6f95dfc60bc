"""CasADi building blocks shared by the symbolic models.

Every function here accepts CasADi symbols (``SX``/``MX``) or numbers; vectors are column
vectors. Quaternions are ``(q1, q2, q3, q4)`` with ``q4`` the scalar part (paper section 4.2).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .cache import ObjectCache

__all__ = ["hat", "quat_to_rot", "rot_to_quat", "charpoly_coefficients", "vectorised_call"]


def hat(v: ca.SX | ca.MX | ca.DM | Sequence[float]) -> ca.SX | ca.MX | ca.DM:
    """Cross-product matrix ``[v]x`` with ``[v]x w = v x w``.

    Parameters
    ----------
    v : casadi SX, MX or DM (3,), or a sequence of 3 numbers
        The vector.

    Returns
    -------
    casadi matrix (3, 3)
        Of the type of ``v`` (numbers give ``DM``).

    Examples
    --------
    >>> x = ca.SX.sym("x", 3)
    >>> hat(x).shape
    (3, 3)
    >>> np.array(hat(ca.DM([1, 2, 3]))).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    """
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )


def quat_to_rot(q: ca.SX | ca.MX | ca.DM | Sequence[float]) -> ca.SX | ca.MX | ca.DM:
    """Rotation matrix ``Q(q)`` of the paper's equation (paramQ); independent of ``|q|``.

    Parameters
    ----------
    q : casadi SX, MX or DM (4,), or a sequence of 4 numbers
        ``(q1, q2, q3, q4)``, ``q4`` the scalar part; any non-zero norm.

    Returns
    -------
    casadi matrix (3, 3)

    Examples
    --------
    A quarter turn about ``z``:

    >>> np.array(quat_to_rot(ca.DM([0, 0, 1, 1]))).round(12).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    q1, q2, q3, q4 = q[0], q[1], q[2], q[3]
    n2 = q1**2 + q2**2 + q3**2 + q4**2
    return ca.vertcat(
        ca.horzcat(q1**2 - q2**2 - q3**2 + q4**2, 2 * (q1 * q2 - q3 * q4),
                   2 * (q1 * q3 + q2 * q4)),
        ca.horzcat(2 * (q1 * q2 + q3 * q4), -q1**2 + q2**2 - q3**2 + q4**2,
                   2 * (q2 * q3 - q1 * q4)),
        ca.horzcat(2 * (q1 * q3 - q2 * q4), 2 * (q2 * q3 + q1 * q4),
                   -q1**2 - q2**2 + q3**2 + q4**2),
    ) / n2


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


def charpoly_coefficients(A: ca.SX | ca.MX | ca.DM) -> tuple:
    """``(a2, a1, a0)`` with ``det(s I - A) = s^3 + a2 s^2 + a1 s + a0`` for a 3x3 ``A``.

    ``a2 = -tr A``, ``a1`` = sum of the principal 2x2 minors, ``a0 = -det A``. Routh–Hurwitz:
    all eigenvalues have negative real part iff ``a2 > 0``, ``a0 > 0`` and ``a2 a1 > a0``.

    Parameters
    ----------
    A : casadi SX, MX or DM (3, 3)

    Returns
    -------
    tuple of 3 casadi expressions
        ``(a2, a1, a0)``, of the type of ``A``.

    Examples
    --------
    >>> [float(c) for c in charpoly_coefficients(ca.DM(np.diag([-1.0, -2.0, -3.0])))]
    [6.0, 11.0, 6.0]
    """
    a2 = -(A[0, 0] + A[1, 1] + A[2, 2])
    a1 = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0] + A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]
          + A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
    a0 = -ca.det(A)
    return a2, a1, a0


_CHUNK = 4096
_MAP_CACHE = ObjectCache(max_objects=256)


def _mapped(fn: ca.Function, n: int) -> ca.Function:
    return _MAP_CACHE.get(fn, n, lambda: fn.map(n, "serial") if n > 1 else fn)


def vectorised_call(fn: ca.Function, *args: ArrayLike, shared: np.ndarray | None = None,
                    mapper=None) -> tuple[np.ndarray, ...]:
    """Evaluate a CasADi ``Function`` of scalar inputs element-wise over numpy arrays.

    The inputs are broadcast against each other; each output comes back with the broadcast
    shape followed by the output's own shape (dropped where it is 1x1, ``(3,)`` for a column
    3-vector, ``(r, c)`` otherwise). Evaluated by ``fn.map`` over chunks of points through
    CasADi's zero-copy buffer interface; no Python loop over the points.

    Parameters
    ----------
    fn : casadi.Function
        A function of scalar inputs, one per array in ``args``.
    *args : array_like
        The inputs, broadcast against each other.
    shared : ndarray, optional
        A last input of ``fn`` that is the same at every point (a parameter vector), passed
        once per chunk; ``mapper(fn, chunk)`` must then map ``fn`` with that input shared
        (see :class:`symswim.chart.ParametricChart`).
    mapper : callable, optional
        ``(fn, chunk) -> mapped Function``; default ``fn.map(chunk)`` (cached).

    Returns
    -------
    tuple of ndarray
        One array per output of ``fn``.

    Examples
    --------
    >>> a, b = ca.SX.sym("a"), ca.SX.sym("b")
    >>> fn = ca.Function("f", [a, b], [a * b, ca.vertcat(a, b, a + b)])
    >>> prod, vec = vectorised_call(fn, np.arange(4.0), 2.0)
    >>> prod.tolist(), vec.shape
    ([0.0, 2.0, 4.0, 6.0], (4, 3))
    """
    arrays = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in args])
    shape = arrays[0].shape
    n = int(np.prod(shape)) if shape else 1
    numel = [fn.numel_out(i) for i in range(fn.n_out())]
    chunk = n if n <= _CHUNK else _CHUNK
    n_pad = -(-n // chunk) * chunk if n else 0
    ins = []
    for a in arrays:
        flat = np.empty(n_pad)
        flat[:n] = a.reshape(-1)
        flat[n:] = flat[0] if n else 0.0
        ins.append(flat)
    outs = [np.empty(n_pad * k) for k in numel]
    if n:
        mapped = (mapper or _mapped)(fn, chunk)
        for start in range(0, n_pad, chunk):
            buf, evaluate = mapped.buffer()
            for i, a in enumerate(ins):
                buf.set_arg(i, memoryview(a[start:start + chunk]))
            if shared is not None:
                buf.set_arg(len(ins), memoryview(shared))
            for i, (o, k) in enumerate(zip(outs, numel)):
                buf.set_res(i, memoryview(o[start * k:(start + chunk) * k]))
            evaluate()
    result = []
    for i, o in enumerate(outs):
        rows, cols = fn.size_out(i)
        # eval-major blocks, each column-major: entry (r, j) of eval k at k rows cols + j rows + r
        o = o[: n * rows * cols].reshape(n, cols, rows).transpose(0, 2, 1)
        result.append(o.reshape(shape + _out_shape(fn, i)))
    return tuple(result)


def _out_shape(fn, i):
    rows, cols = fn.size_out(i)
    if rows == 1 and cols == 1:
        return ()
    if cols == 1:
        return (rows,)
    return (rows, cols)

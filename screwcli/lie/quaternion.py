"""Quaternions ``Q = q0 + q1 i + q2 j + q3 k = (q0, q)`` and how they rotate vectors (MLS sec. 2.2.3).

Sizes and conventions, once for the whole module:

- a quaternion is ``(..., 4)`` stored **scalar first**, ``(w, x, y, z) = (q0, q1, q2, q3)`` (scipy and
  ROS store ``(x, y, z, w)``: convert at the boundary);
- the unit quaternion of ``R = e^{hat(omega) theta}`` is ``Q = (cos(theta/2), omega sin(theta/2))``; ``Q`` and
  ``-Q`` give the same rotation, and :func:`from_matrix` returns the canonical one with ``w >= 0``;
- a point ``x`` is ``(..., 3)``; it is rotated as the vector part of ``Q X Q*`` with ``X = (0, x)``;
- every function is batched over leading axes and checks only the trailing shape.
"""

from __future__ import annotations

import numpy as np

from .._array import as_array, as_scalar_batch, require_unit

__all__ = ["conjugate", "from_axis_angle", "from_matrix", "multiply", "norm", "rotate", "to_matrix"]


def multiply(Q, P) -> np.ndarray:
    """The quaternion product ``Q P = (q0 p0 - q . p, q0 p + p0 q + q x p)`` (MLS sec. 2.2.3).

    It composes rotations like matrices: ``to_matrix(Q P) = to_matrix(Q) @ to_matrix(P)``.

    Args:
        Q: ``(..., 4)``, ``(w, x, y, z)``.
        P: ``(..., 4)``; broadcasts with ``Q``.

    Returns:
        ``(..., 4)``.

    Example:
        >>> i, j = [0, 1, 0, 0], [0, 0, 1, 0]
        >>> quaternion.multiply(i, j)  # i j = k
        array([0., 0., 0., 1.])
    """
    Q = as_array(Q, (4,), "Q")
    P = as_array(P, (4,), "P")
    return _multiply(Q, P)


def _multiply(Q: np.ndarray, P: np.ndarray) -> np.ndarray:
    q0, q = Q[..., :1], Q[..., 1:]
    p0, p = P[..., :1], P[..., 1:]
    scalar = q0 * p0 - np.sum(q * p, axis=-1, keepdims=True)
    vector = q0 * p + p0 * q + np.cross(q, p)
    return np.concatenate([scalar, vector], axis=-1)


def conjugate(Q) -> np.ndarray:
    """The conjugate ``Q* = (q0, -q)`` (MLS sec. 2.2.3); for a unit quaternion, its inverse.

    Args:
        Q: ``(..., 4)``.

    Returns:
        ``(..., 4)``.

    Example:
        >>> quaternion.conjugate([0.5, 0.5, 0.5, 0.5])
        array([ 0.5, -0.5, -0.5, -0.5])
    """
    Q = as_array(Q, (4,), "Q")
    return Q * np.array([1.0, -1.0, -1.0, -1.0])


def norm(Q) -> np.ndarray:
    """The norm ``|Q| = sqrt(Q Q*) = sqrt(q0^2 + q1^2 + q2^2 + q3^2)`` (MLS sec. 2.2.3).

    Args:
        Q: ``(..., 4)``.

    Returns:
        ``(...)``.

    Example:
        >>> float(quaternion.norm([1, 2, 2, 4]))
        5.0
    """
    Q = as_array(Q, (4,), "Q")
    return np.linalg.norm(Q, axis=-1)


def from_axis_angle(omega, theta) -> np.ndarray:
    """The unit quaternion of ``e^{hat(omega) theta}``: ``Q = (cos(theta/2), omega sin(theta/2))``
    (MLS sec. 2.2.3).

    The sign is the formula's (``w < 0`` when ``|theta| > pi``), not the canonical one.

    Args:
        omega: ``(..., 3)`` unit axes.
        theta: ``(...)`` angles in radians; broadcasts with the batch of ``omega``.

    Returns:
        ``(..., 4)`` unit quaternions.

    Raises:
        ScrewError: bad shape, non-finite values or a non-unit ``omega``.

    Example:
        >>> quaternion.from_axis_angle([0, 0, 1], np.pi / 2)
        array([0.70710678, 0.        , 0.        , 0.70710678])
    """
    w = as_array(omega, (3,), "omega")
    require_unit(w, "omega")
    t = as_scalar_batch(theta, "theta")[..., None]
    half = 0.5 * t
    vector = w * np.sin(half)
    return np.concatenate([np.broadcast_to(np.cos(half), vector.shape[:-1] + (1,)), vector], axis=-1)


def from_matrix(R) -> np.ndarray:
    """The canonical unit quaternion (``w >= 0``) of a rotation matrix, by Shepperd's method.

    For an exact rotation, the symmetric 4x4 matrix
    ``K = [[1 + tr, R32 - R23, R13 - R31, R21 - R12], [., 1 + R11 - R22 - R33, R12 + R21, R13 + R31],
    [., ., 1 - R11 + R22 - R33, R23 + R32], [., ., ., 1 - R11 - R22 + R33]]`` equals ``4 Q Q^T``
    (Shepperd 1978). Its column with the largest diagonal entry (which is ``4 q_k^2 >= 1``) is ``4 q_k Q``
    and is normalised, so no small number is ever divided by and every rotation, including those by
    ``pi``, is handled to rounding error. The result is normalised (a slightly non-orthogonal ``R``
    still gives a unit quaternion) and its sign made canonical, ``w >= 0``.

    Args:
        R: ``(..., 3, 3)`` rotation matrices (not checked).

    Returns:
        ``(..., 4)`` unit quaternions ``(w, x, y, z)`` with ``w >= 0``.

    Example:
        >>> quaternion.from_matrix(so3.rot_z(np.pi / 2))
        array([0.70710678, 0.        , 0.        , 0.70710678])
        >>> quaternion.from_matrix(np.diag([-1.0, 1.0, -1.0]))  # a half turn about y
        array([0., 0., 1., 0.])
    """
    R = as_array(R, (3, 3), "R")
    return _from_matrix(R)


def _from_matrix(R: np.ndarray) -> np.ndarray:
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.moveaxis(R, (-2, -1), (0, 1))
    tr = r00 + r11 + r22
    a, b, c = r21 - r12, r02 - r20, r10 - r01
    d, e, f = r01 + r10, r02 + r20, r12 + r21
    K = np.stack(
        [
            np.stack([1.0 + tr, a, b, c], axis=-1),
            np.stack([a, 1.0 + 2.0 * r00 - tr, d, e], axis=-1),
            np.stack([b, d, 1.0 + 2.0 * r11 - tr, f], axis=-1),
            np.stack([c, e, f, 1.0 + 2.0 * r22 - tr], axis=-1),
        ],
        axis=-1,
    )
    k = np.argmax(np.diagonal(K, axis1=-2, axis2=-1), axis=-1)
    col = np.take_along_axis(K, k[..., None, None], axis=-1)[..., 0]
    Q = col / np.linalg.norm(col, axis=-1, keepdims=True)
    return np.where(Q[..., :1] < 0.0, -Q, Q)


def to_matrix(Q) -> np.ndarray:
    """The rotation matrix of a unit quaternion, ``R = (q0^2 - q . q) I + 2 q q^T + 2 q0 hat(q)``.

    This is the matrix of ``x -> vector part of Q (0, x) Q*`` (MLS's rotation ``Q X Q*``).

    Args:
        Q: ``(..., 4)`` unit quaternions ``(w, x, y, z)``.

    Returns:
        ``(..., 3, 3)`` rotation matrices.

    Raises:
        ScrewError: bad shape, non-finite values, or ``|Q| != 1`` (normalise first).

    Example:
        >>> quaternion.to_matrix([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]).round(12) + 0.0
        array([[ 0., -1.,  0.],
               [ 1.,  0.,  0.],
               [ 0.,  0.,  1.]])
    """
    Q = as_array(Q, (4,), "Q")
    require_unit(Q, "Q")
    return _to_matrix(Q)


def _to_matrix(Q: np.ndarray) -> np.ndarray:
    w, x, y, z = Q[..., 0], Q[..., 1], Q[..., 2], Q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def rotate(Q, x) -> np.ndarray:
    """Rotate points by unit quaternions: the vector part of ``Q X Q*`` with ``X = (0, x)`` (MLS sec. 2.2.3).

    Args:
        Q: ``(..., 4)`` unit quaternions.
        x: ``(..., 3)`` points; broadcasts with ``Q``.

    Returns:
        ``(..., 3)`` rotated points, ``to_matrix(Q) @ x``.

    Raises:
        ScrewError: bad shapes, non-finite values, or ``|Q| != 1``.

    Example:
        >>> Q = quaternion.from_axis_angle([0, 0, 1], np.pi / 2)
        >>> quaternion.rotate(Q, [1, 0, 0]).round(12) + 0.0
        array([0., 1., 0.])
    """
    Q = as_array(Q, (4,), "Q")
    require_unit(Q, "Q")
    x = as_array(x, (3,), "x")
    X = np.concatenate([np.zeros_like(x[..., :1]), x], axis=-1)
    Qc = Q * np.array([1.0, -1.0, -1.0, -1.0])
    return _multiply(_multiply(Q, X), Qc)[..., 1:]

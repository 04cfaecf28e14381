"""SO(3): rotation matrices, their Lie algebra so(3), and exponential coordinates (MLS sec. 2.2).

Sizes and conventions, once for the whole module:

- a rotation axis ``omega`` or angular velocity is ``(..., 3)``; its hat (skew) matrix is ``(..., 3, 3)``;
- a rotation matrix ``R`` is ``(..., 3, 3)``, acting on column vectors: ``q_a = R_ab q_b``;
- an angle ``theta`` is ``(...)`` in radians and broadcasts with the batch;
- every function is batched over leading axes and checks only the trailing shape.

The exponential is Rodrigues' formula ``e^{hat(omega) theta} = I + hat(omega) sin(theta)
+ hat(omega)^2 (1 - cos(theta))`` for a unit ``omega``; the logarithm is its inverse with ``theta`` in
``[0, pi]``.
"""

from __future__ import annotations

import numpy as np

from .._array import as_array, as_scalar_batch, require_unit

__all__ = ["exp", "hat", "is_rotation", "log", "norm", "rot_x", "rot_y", "rot_z", "vee"]

# Axis returned by log() when the rotation is the identity and every axis is equally right.
_DEFAULT_AXIS = np.array([0.0, 0.0, 1.0])


def hat(omega, *, check: bool = True) -> np.ndarray:
    """The skew-symmetric matrix of a 3-vector, so that ``hat(omega) @ b = omega x b``.

    Args:
        omega: ``(..., 3)``.
        check: validate ``omega``; ``False`` trusts float64 arrays of the right shape (the library's own calls).

    Returns:
        ``(..., 3, 3)``: ``[[0, -w3, w2], [w3, 0, -w1], [-w2, w1, 0]]`` (MLS sec. 2.2.2).

    Example:
        >>> so3.hat([1, 2, 3])
        array([[ 0., -3.,  2.],
               [ 3.,  0., -1.],
               [-2.,  1.,  0.]])
    """
    w = as_array(omega, (3,), "omega") if check else omega
    w1, w2, w3 = w[..., 0], w[..., 1], w[..., 2]
    z = np.zeros_like(w1)
    return np.stack(
        [
            np.stack([z, -w3, w2], axis=-1),
            np.stack([w3, z, -w1], axis=-1),
            np.stack([-w2, w1, z], axis=-1),
        ],
        axis=-2,
    )


def vee(W, *, check: bool = True) -> np.ndarray:
    """The 3-vector of a skew-symmetric matrix, the inverse of :func:`hat`.

    It reads the skew-symmetric part ``(W - W^T) / 2``, so a matrix that is skew only up to rounding
    (such as ``R_dot R^T`` from finite differences) gives its nearest so(3) element.

    Args:
        W: ``(..., 3, 3)``.
        check: validate ``W``; ``False`` trusts float64 arrays of the right shape (the library's own calls).

    Returns:
        ``(..., 3)``: ``(W32, W13, W21)`` of the skew part.

    Example:
        >>> so3.vee([[0, -3, 2], [3, 0, -1], [-2, 1, 0]])
        array([1., 2., 3.])
    """
    if check:
        W = as_array(W, (3, 3), "W")
    return 0.5 * np.stack(
        [W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0], W[..., 1, 0] - W[..., 0, 1]],
        axis=-1,
    )


def exp(omega, theta, *, check: bool = True) -> np.ndarray:
    """Rotation by ``theta`` about the unit axis ``omega``: Rodrigues' formula.

    ``e^{hat(omega) theta} = I + hat(omega) sin(theta) + hat(omega)^2 (1 - cos(theta))`` (MLS sec. 2.2.2),
    valid only for ``|omega| = 1``.

    Args:
        omega: ``(..., 3)``, unit axes.
        theta: ``(...)``, angles in radians; broadcasts with the batch of ``omega``.
        check: validate ``omega`` and ``theta``; ``False`` trusts float64 arrays, and then ``omega`` may also be
            0 (giving I).

    Returns:
        ``(..., 3, 3)`` rotation matrices.

    Raises:
        ScrewError: ``omega`` is not ``(..., 3)``, not finite, or not a unit vector.

    Example:
        >>> R = so3.exp([0, 0, 1], np.pi / 2)  # a quarter turn about z
        >>> R.round(12) + 0.0
        array([[ 0., -1.,  0.],
               [ 1.,  0.,  0.],
               [ 0.,  0.,  1.]])
    """
    if check:
        omega = as_array(omega, (3,), "omega")
        require_unit(omega, "omega")
        theta = as_scalar_batch(theta, "theta")
    t = theta
    W = hat(omega, check=False)
    s = np.sin(t)[..., None, None]
    # 1 - cos(t) = 2 sin^2(t/2) keeps full relative precision for small t.
    c1 = (2.0 * np.sin(0.5 * t) ** 2)[..., None, None]
    return np.eye(3) + s * W + c1 * (W @ W)


def log(R, *, check: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Exponential coordinates of a rotation: the unit axis ``omega`` and angle ``theta`` in ``[0, pi]``.

    Inverse of :func:`exp` (MLS sec. 2.2.2): ``trace(R) = 1 + 2 cos(theta)`` and
    ``(R - R^T) / 2 = hat(omega) sin(theta)``. The angle is ``atan2(|s|, (trace(R) - 1) / 2)`` with
    ``s = vee((R - R^T) / 2)``, which is accurate at every angle (no clipped ``arccos``). The axis is
    ``s / |s|`` for ``theta <= pi/2``; beyond that ``sin(theta)`` vanishes towards ``pi``, so the axis
    is read instead from the symmetric part ``(R + R^T) / 2 - cos(theta) I = (1 - cos(theta)) omega omega^T``
    (its largest-diagonal column), with the sign that makes ``omega . s >= 0``. At ``theta = 0`` the axis
    is any unit vector: this returns ``(0, 0, 1)``. At ``theta = pi`` both ``omega`` and ``-omega`` are right.

    ``R`` is assumed to be a rotation (see :func:`is_rotation`); it is not checked.

    Args:
        R: ``(..., 3, 3)`` rotation matrices.
        check: validate ``R``; ``False`` trusts float64 arrays of the right shape (the library's own calls).

    Returns:
        ``(omega, theta)``: unit axes ``(..., 3)`` and angles ``(...)`` in ``[0, pi]``.

    Raises:
        ScrewError: ``R`` is not ``(..., 3, 3)`` or not finite.

    Example:
        >>> omega, theta = so3.log(so3.rot_x(0.5))
        >>> omega, float(theta)
        (array([1., 0., 0.]), 0.5)
    """
    if check:
        R = as_array(R, (3, 3), "R")
    s = vee(R, check=False)  # sin(theta) * omega
    sin_t = norm(s)
    cos_t = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    theta = np.arctan2(sin_t, cos_t)

    # Small and moderate angles: the skew part carries the axis with full relative precision.
    safe = np.where(sin_t > 0.0, sin_t, 1.0)[..., None]
    axis_skew = np.where(sin_t[..., None] > 0.0, s / safe, _DEFAULT_AXIS)

    # Large angles: (1 - cos) omega omega^T from the symmetric part; its largest-diagonal column is
    # at least (1 - cos)/3 >= 1/3 long here, so normalising it loses nothing.
    B = 0.5 * (R + np.swapaxes(R, -1, -2)) - cos_t[..., None, None] * np.eye(3)
    k = np.argmax(np.diagonal(B, axis1=-2, axis2=-1), axis=-1)
    col = np.take_along_axis(B, k[..., None, None], axis=-1)[..., 0]
    col_norm = np.linalg.norm(col, axis=-1, keepdims=True)
    axis_sym = col / np.where(col_norm > 0.0, col_norm, 1.0)
    sign = np.where(np.sum(axis_sym * s, axis=-1) < 0.0, -1.0, 1.0)[..., None]
    axis_sym = sign * axis_sym

    omega = np.where((cos_t < 0.0)[..., None], axis_sym, axis_skew)
    return omega, theta


def norm(x) -> np.ndarray:
    """Length of 3-vectors by ``hypot``, not the square root of a sum of squares, which underflows below ~1e-154.

    Args:
        x: ``(..., 3)`` float64 (not checked: a kernel for the math modules).

    Returns:
        ``(...)``.

    Example:
        >>> float(so3.norm(np.array([3.0, 4.0, 12.0])))
        13.0
        >>> float(so3.norm(np.array([1e-200, 0.0, 0.0])))  # where sqrt(x . x) underflows to 0
        1e-200
    """
    return np.hypot(np.hypot(x[..., 0], x[..., 1]), x[..., 2])


def _rot(axis: int, angle, name: str) -> np.ndarray:
    t = as_scalar_batch(angle, name)
    c, s = np.cos(t), np.sin(t)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]  # the plane rotated, in right-handed order
    R = np.zeros(t.shape + (3, 3))
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rot_x(alpha) -> np.ndarray:
    """Rotation about the x axis: ``R_x(alpha) = e^{hat(x) alpha}`` (MLS sec. 2.2.3).

    Args:
        alpha: ``(...)`` angles in radians.

    Returns:
        ``(..., 3, 3)``: ``[[1, 0, 0], [0, c, -s], [0, s, c]]``.

    Example:
        >>> so3.rot_x(np.pi / 2).round(12) + 0.0
        array([[ 1.,  0.,  0.],
               [ 0.,  0., -1.],
               [ 0.,  1.,  0.]])
    """
    return _rot(0, alpha, "alpha")


def rot_y(beta) -> np.ndarray:
    """Rotation about the y axis: ``R_y(beta) = e^{hat(y) beta}`` (MLS sec. 2.2.3).

    Args:
        beta: ``(...)`` angles in radians.

    Returns:
        ``(..., 3, 3)``: ``[[c, 0, s], [0, 1, 0], [-s, 0, c]]``.

    Example:
        >>> so3.rot_y(np.pi / 2).round(12) + 0.0
        array([[ 0.,  0.,  1.],
               [ 0.,  1.,  0.],
               [-1.,  0.,  0.]])
    """
    return _rot(1, beta, "beta")


def rot_z(gamma) -> np.ndarray:
    """Rotation about the z axis: ``R_z(gamma) = e^{hat(z) gamma}`` (MLS sec. 2.2.3).

    Args:
        gamma: ``(...)`` angles in radians.

    Returns:
        ``(..., 3, 3)``: ``[[c, -s, 0], [s, c, 0], [0, 0, 1]]``.

    Example:
        >>> so3.rot_z(np.pi).round(12) + 0.0
        array([[-1.,  0.,  0.],
               [ 0., -1.,  0.],
               [ 0.,  0.,  1.]])
    """
    return _rot(2, gamma, "gamma")


def is_rotation(R, tol: float = 1e-9, *, check: bool = True) -> np.ndarray:
    """Whether each matrix is in SO(3): ``R R^T = I`` and ``det R = 1``, entrywise within ``tol``.

    A matrix holding nan or inf is simply not a rotation (``False``), so one bad element does not
    hide the answer for the rest of the batch.

    Args:
        R: ``(..., 3, 3)``.
        tol: tolerance on ``max |R R^T - I|`` and on ``|det R - 1|``.
        check: validate ``R``'s shape; ``False`` trusts float64 arrays of the right shape (the library's own calls).

    Returns:
        ``(...)`` bool array.

    Raises:
        ScrewError: ``R`` is not numeric or not ``(..., 3, 3)``.

    Example:
        >>> so3.is_rotation([np.eye(3), 2 * np.eye(3), np.full((3, 3), np.nan)])
        array([ True, False, False])
    """
    if check:
        R = as_array(R, (3, 3), "R", finite=False)
    finite = np.all(np.isfinite(R), axis=(-2, -1))
    Rf = np.where(finite[..., None, None], R, 0.0)
    ortho = np.max(np.abs(Rf @ np.swapaxes(Rf, -1, -2) - np.eye(3)), axis=(-2, -1))
    det = np.linalg.det(Rf)
    return finite & (ortho <= tol) & (np.abs(det - 1.0) <= tol)

"""Intrinsic Euler angles for all 12 axis sequences (MLS sec. 2.2.3).

Sizes and conventions, once for the whole module:

- angles are ``(..., 3)`` in radians, in the order of the sequence; matrices are ``(..., 3, 3)``;
- a sequence is three axis letters, **intrinsic** (each rotation about the moving axes): ``"zyz"`` means
  ``R = R_z(a) R_y(b) R_z(c)``, MLS's ``R_ab = R_z(alpha) R_y(beta) R_z(gamma)``. An intrinsic
  ``"abc"`` equals an extrinsic (fixed-axes) ``"cba"`` with the angles reversed. scipy writes intrinsic
  sequences in upper case (``"ZYZ"``); both cases are accepted here and both mean intrinsic;
- the 12 sequences are the six Tait-Bryan ones (``xyz xzy yxz yzx zxy zyx``, middle angle in
  ``[-pi/2, pi/2]``) and the six proper Euler ones (``xyx xzx yxy yzy zxz zyz``, middle angle in
  ``[0, pi]``); the first and third angles are in ``(-pi, pi]``;
- roll-pitch-yaw (URDF ``<origin rpy="r p y">``) is ``R = R_z(yaw) R_y(pitch) R_x(roll)``, i.e. intrinsic
  ``"zyx"`` with angles ``(yaw, pitch, roll)``; :func:`rpy_to_matrix` and :func:`matrix_to_rpy` take and
  return ``(roll, pitch, yaw)`` in URDF order.

At gimbal lock (middle angle at ``±pi/2`` for Tait-Bryan, ``0`` or ``pi`` for proper Euler) only the sum or
difference of the first and third angles is defined; :func:`from_matrix` then sets the third angle to 0.
"""

from __future__ import annotations

import numpy as np

from .._array import as_array
from ..errors import ScrewError
from . import quaternion, so3

__all__ = ["SEQUENCES", "from_matrix", "matrix_to_rpy", "rpy_to_matrix", "to_matrix"]

SEQUENCES = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")

_AXIS = {"x": 0, "y": 1, "z": 2}
_ROT = (so3.rot_x, so3.rot_y, so3.rot_z)
# Below this the quaternion combination that fixes one of the outer angles is rounding noise: gimbal
# lock. Setting the third angle to 0 there moves the matrix by at most ~4x this.
_GIMBAL_TOL = 1e-13


def _parse(seq) -> tuple[int, int, int]:
    s = seq.lower() if isinstance(seq, str) else seq
    if s not in SEQUENCES:
        raise ScrewError(f"unknown Euler sequence {seq!r}; expected one of: {', '.join(SEQUENCES)} (intrinsic)")
    return _AXIS[s[0]], _AXIS[s[1]], _AXIS[s[2]]


def to_matrix(angles, seq: str = "zyz") -> np.ndarray:
    """The rotation of intrinsic Euler angles: ``R = R_{s1}(a) R_{s2}(b) R_{s3}(c)`` for ``seq = s1 s2 s3``.

    For ``"zyz"`` this is MLS's ``R_ab = R_z(alpha) R_y(beta) R_z(gamma)``.

    Args:
        angles: ``(..., 3)`` angles ``(a, b, c)`` in radians.
        seq: one of :data:`SEQUENCES` (case-insensitive, always intrinsic).

    Returns:
        ``(..., 3, 3)`` rotation matrices.

    Raises:
        ScrewError: unknown sequence, bad shape or non-finite angles.

    Example:
        >>> euler.to_matrix([np.pi / 2, 0, 0], 'zyz').round(12) + 0.0
        array([[ 0., -1.,  0.],
               [ 1.,  0.,  0.],
               [ 0.,  0.,  1.]])
    """
    axes = _parse(seq)
    a = as_array(angles, (3,), "angles")
    first, second, third = (_ROT[ax](a[..., n]) for n, ax in enumerate(axes))
    return first @ second @ third


def from_matrix(R, seq: str = "zyz") -> np.ndarray:
    """Intrinsic Euler angles of rotation matrices, exact up to rounding everywhere, gimbal lock included.

    The angles are read from the rotation's unit quaternion by the direct method of Bernardes & Viollet
    (2022, "Quaternion to Euler angles conversion: a direct, general and computationally efficient
    method"): the middle angle is ``2 atan2(|(c, d)|, |(a, b)|)`` and the outer ones are
    ``atan2(b, a) -/+ atan2(d, c)``, for a permutation ``(a, b, c, d)`` of the quaternion chosen by the
    sequence. Unlike reading matrix entries with ``arcsin``/``arccos``, this keeps the sum and the
    difference of the outer angles accurate close to gimbal lock. At gimbal lock the third angle is 0.

    Args:
        R: ``(..., 3, 3)`` rotation matrices (not checked).
        seq: one of :data:`SEQUENCES` (case-insensitive, always intrinsic).

    Returns:
        ``(..., 3)`` angles ``(a, b, c)``: ``a, c`` in ``(-pi, pi]``; ``b`` in ``[-pi/2, pi/2]`` for
        Tait-Bryan sequences and in ``[0, pi]`` for proper Euler ones.

    Raises:
        ScrewError: unknown sequence, bad shape or non-finite entries.

    Example:
        >>> R = euler.to_matrix([0.1, 0.2, 0.3], 'zyx')
        >>> euler.from_matrix(R, 'zyx')
        array([0.1, 0.2, 0.3])
    """
    s1, s2, s3 = _parse(seq)
    q = quaternion.from_matrix(R)
    # The method is stated for extrinsic sequences: intrinsic (s1, s2, s3) is extrinsic (s3, s2, s1).
    i, j, k = s3, s2, s1
    proper = i == k
    if proper:
        k = 3 - i - j
    sign = (i - j) * (j - k) * (k - i) // 2  # +1 for a cyclic (even) permutation of (x, y, z), else -1
    w, qi, qj, qk = q[..., 0], q[..., 1 + i], q[..., 1 + j], sign * q[..., 1 + k]
    if proper:
        a, b, c, d = w, qi, qj, qk
    else:
        # A Tait-Bryan sequence is a proper one about (i, j, k) after a quarter turn about j.
        a, b, c, d = w - qj, qi + qk, qj + w, qk - qi

    hyp_ab, hyp_cd = np.hypot(a, b), np.hypot(c, d)
    middle = 2.0 * np.arctan2(hyp_cd, hyp_ab)
    half_sum, half_diff = np.arctan2(b, a), np.arctan2(d, c)
    ext_first = half_sum - half_diff  # about axis i, applied first: the last intrinsic angle
    ext_last = half_sum + half_diff
    lock_0, lock_pi = hyp_cd <= _GIMBAL_TOL, hyp_ab <= _GIMBAL_TOL
    locked = lock_0 | lock_pi
    ext_last = np.where(lock_0, 2.0 * half_sum, np.where(lock_pi, 2.0 * half_diff, ext_last))
    ext_first = np.where(locked, 0.0, ext_first)
    if not proper:
        ext_last = sign * ext_last
        middle = middle - 0.5 * np.pi
    return np.stack([_wrap(ext_last), middle, _wrap(ext_first)], axis=-1)


def _wrap(x: np.ndarray) -> np.ndarray:
    """Map angles in ``[-2 pi, 2 pi]`` into ``(-pi, pi]`` by one shift, without rounding small ones."""
    return np.where(x > np.pi, x - 2.0 * np.pi, np.where(x <= -np.pi, x + 2.0 * np.pi, x))


def rpy_to_matrix(rpy) -> np.ndarray:
    """The rotation of URDF roll-pitch-yaw angles: ``R = R_z(yaw) R_y(pitch) R_x(roll)``.

    Args:
        rpy: ``(..., 3)`` angles ``(roll, pitch, yaw)`` in radians, as in URDF ``<origin rpy>``.

    Returns:
        ``(..., 3, 3)`` rotation matrices.

    Example:
        >>> euler.rpy_to_matrix([0, 0, np.pi / 2]).round(12) + 0.0  # yaw a quarter turn
        array([[ 0., -1.,  0.],
               [ 1.,  0.,  0.],
               [ 0.,  0.,  1.]])
    """
    rpy = as_array(rpy, (3,), "rpy")
    return to_matrix(rpy[..., ::-1], "zyx")


def matrix_to_rpy(R) -> np.ndarray:
    """Roll-pitch-yaw angles of rotation matrices, the inverse of :func:`rpy_to_matrix`.

    Args:
        R: ``(..., 3, 3)`` rotation matrices.

    Returns:
        ``(..., 3)`` angles ``(roll, pitch, yaw)``: roll and yaw in ``(-pi, pi]``, pitch in
        ``[-pi/2, pi/2]``; at gimbal lock (pitch ``±pi/2``) roll is 0.

    Example:
        >>> euler.matrix_to_rpy(euler.rpy_to_matrix([0.1, -0.2, 0.3]))
        array([ 0.1, -0.2,  0.3])
    """
    return from_matrix(R, "zyx")[..., ::-1]

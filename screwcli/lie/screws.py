"""Screws: pitch, axis and magnitude of a twist, and the screw motion they generate (MLS sec. 2.3.3).

Sizes and conventions, once for the whole module:

- a twist ``xi = (v, omega)`` is ``(..., 6)``, linear part first (see :mod:`screwcli.se3`);
- a screw is ``(pitch, point, direction, magnitude)``: ``pitch`` ``(...)`` (``h``, metres per radian,
  ``inf`` for a pure translation), ``point`` ``(..., 3)`` (``q``, a point on the axis), ``direction``
  ``(..., 3)`` (unit ``omega``, or unit ``v`` for a pure translation), ``magnitude`` ``(...)`` (``M``);
  the axis is the line ``l = {q + lambda omega}``;
- :func:`twist_to_screw` returns the point of the axis closest to the origin, ``omega x v / |omega|^2``;
- a screw motion rotates by ``theta`` about the axis and translates by ``h theta`` along it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._array import as_array, as_scalar_batch, require_unit
from ..errors import ScrewError
from . import se3, so3

__all__ = ["Screw", "screw_motion", "screw_to_twist", "twist_to_screw"]

# The screw of the zero twist (the identity motion, whose axis is undefined): a zero-magnitude rotation
# about z through the origin, so that screw_to_twist gives the zero twist back.
_ZERO_DIRECTION = np.array([0.0, 0.0, 1.0])


class Screw(NamedTuple):
    """The screw coordinates of a twist; immutable, and unpackable as ``h, q, omega, M = screw``.

    Attributes:
        pitch: ``(...)``, ``h = omega . v / |omega|^2``; ``inf`` for a pure translation.
        point: ``(..., 3)``, the point of the axis closest to the origin (0 for a pure translation).
        direction: ``(..., 3)``, unit direction of the axis.
        magnitude: ``(...)``, ``M = |omega|``, or ``|v|`` for a pure translation.
    """

    pitch: np.ndarray
    point: np.ndarray
    direction: np.ndarray
    magnitude: np.ndarray


def twist_to_screw(xi, tol: float = 1e-12) -> Screw:
    """The screw (pitch, axis, magnitude) of a twist (MLS sec. 2.3.3).

    - ``omega != 0``: ``h = omega^T v / |omega|^2``, ``q = omega x v / |omega|^2``,
      direction ``omega / |omega|``, ``M = |omega|``;
    - ``omega = 0``: ``h = inf``, ``q = 0``, direction ``v / |v|``, ``M = |v|``;
    - ``xi = 0`` (no motion, no axis): ``h = 0``, ``q = 0``, direction ``(0, 0, 1)``, ``M = 0``, a choice
      that :func:`screw_to_twist` maps back to the zero twist.

    Args:
        xi: ``(..., 6)`` twists ``(v, omega)``.
        tol: ``|omega|`` (then ``|v|``) at or below this counts as zero.

    Returns:
        :class:`Screw` ``(pitch (...), point (..., 3), direction (..., 3), magnitude (...))``.

    Raises:
        ScrewError: bad shape or non-finite values.

    Example:
        >>> s = screws.twist_to_screw([0, -1, 0.5, 0, 0, 1])  # about z through (1, 0, 0), 0.5 m a radian
        >>> float(s.pitch), float(s.magnitude), s.direction
        (0.5, 1.0, array([0., 0., 1.]))
        >>> s.point + 0.0  # the point of the axis nearest the origin (+ 0.0 shows -0. as 0.)
        array([1., 0., 0.])
        >>> float(screws.twist_to_screw([0, 0, 2, 0, 0, 0]).pitch)  # a pure translation
        inf
    """
    xi = as_array(xi, (6,), "xi")
    v, w = xi[..., :3], xi[..., 3:]
    wn, vn = np.linalg.norm(w, axis=-1), np.linalg.norm(v, axis=-1)
    rot = wn > tol
    trans = ~rot & (vn > tol)

    wn2 = np.where(rot, wn * wn, 1.0)
    pitch_rot = np.sum(w * v, axis=-1) / wn2
    point_rot = np.cross(w, v) / wn2[..., None]
    dir_rot = w / np.where(rot, wn, 1.0)[..., None]
    dir_trans = v / np.where(trans, vn, 1.0)[..., None]

    r, t = rot[..., None], trans[..., None]
    pitch = np.where(rot, pitch_rot, np.where(trans, np.inf, 0.0))
    point = np.where(r, point_rot, 0.0)
    direction = np.where(r, dir_rot, np.where(t, dir_trans, _ZERO_DIRECTION))
    magnitude = np.where(rot, wn, np.where(trans, vn, 0.0))
    return Screw(pitch, point, direction, magnitude)


def _as_pitch(pitch) -> np.ndarray:
    """Pitches may be ``inf`` (pure translation) but not nan."""
    h = as_array(pitch, (), "pitch", finite=False)
    if np.any(np.isnan(h)):
        raise ScrewError("pitch contains nan; use inf for a pure translation")
    return h


def screw_to_twist(pitch, point, direction, magnitude) -> np.ndarray:
    """The twist of a screw (MLS sec. 2.3.3).

    ``h`` finite: ``xi = M (-omega x q + h omega, omega)``; ``h = ±inf``: ``xi = M (v, 0)`` with
    ``v = direction`` (the point is irrelevant).

    Args:
        pitch: ``(...)``, ``h``; ``inf`` for a pure translation.
        point: ``(..., 3)``, any point ``q`` on the axis.
        direction: ``(..., 3)``, unit direction of the axis.
        magnitude: ``(...)``, ``M``. All four broadcast together.

    Returns:
        ``(..., 6)`` twists ``(v, omega)``.

    Raises:
        ScrewError: bad shapes, nan, non-finite point/direction/magnitude, or a non-unit direction.

    Example:
        >>> screws.screw_to_twist(0.5, [1, 0, 0], [0, 0, 1], 2.0)
        array([ 0., -2.,  1.,  0.,  0.,  2.])
        >>> screws.screw_to_twist(np.inf, [0, 0, 0], [0, 0, 1], 0.1)
        array([0. , 0. , 0.1, 0. , 0. , 0. ])
    """
    h = _as_pitch(pitch)
    q = as_array(point, (3,), "point")
    w = as_array(direction, (3,), "direction")
    require_unit(w, "direction")
    M = as_scalar_batch(magnitude, "magnitude")
    finite = np.isfinite(h)
    hf = np.where(finite, h, 0.0)[..., None]
    rot = np.concatenate(np.broadcast_arrays(-np.cross(w, q) + hf * w, w), axis=-1)
    trans = np.concatenate([w, np.zeros_like(w)], axis=-1)
    return M[..., None] * np.where(finite[..., None], rot, trans)


def screw_motion(pitch, point, direction, theta) -> np.ndarray:
    """The rigid motion of a screw: rotate by ``theta`` about the axis, translate ``h theta`` along it.

    ``g = [[e^{hat(omega) theta}, (I - e^{hat(omega) theta}) q + h theta omega], [0, 1]]`` (MLS sec. 2.3.3;
    MLS sec. 2.3.3); for ``h = ±inf``, the pure translation ``[[I, omega theta], [0, 1]]``. It equals
    ``se3.exp(screw_to_twist(h, q, omega, 1), theta)``. The term ``(I - e^{hat(omega) theta}) q`` is evaluated
    as ``-sin(theta) omega x q - (1 - cos(theta)) omega x (omega x q)``, which does not cancel for small
    ``theta``.

    Args:
        pitch: ``(...)``, ``h``; ``inf`` for a pure translation.
        point: ``(..., 3)``, a point ``q`` on the axis.
        direction: ``(..., 3)``, unit ``omega``.
        theta: ``(...)``, the rotation angle (the translation length when ``h = inf``). All broadcast.

    Returns:
        ``(..., 4, 4)`` rigid motions.

    Raises:
        ScrewError: bad shapes, nan, non-finite values other than an infinite pitch, non-unit direction.

    Example:
        >>> g = screws.screw_motion(0.5, [1, 0, 0], [0, 0, 1], np.pi)
        >>> g.round(12) + 0.0
        array([[-1.        ,  0.        ,  0.        ,  2.        ],
               [ 0.        , -1.        ,  0.        ,  0.        ],
               [ 0.        ,  0.        ,  1.        ,  1.57079633],
               [ 0.        ,  0.        ,  0.        ,  1.        ]])
    """
    h = _as_pitch(pitch)
    q = as_array(point, (3,), "point")
    w = as_array(direction, (3,), "direction")
    require_unit(w, "direction")
    t = as_scalar_batch(theta, "theta")
    finite = np.isfinite(h)
    hf = np.where(finite, h, 0.0)[..., None]
    tb = t[..., None]

    wxq = np.cross(w, q)
    p_rot = -np.sin(tb) * wxq - 2.0 * np.sin(0.5 * tb) ** 2 * np.cross(w, wxq) + hf * tb * w
    p_trans = tb * w
    R_rot = so3.exp(w, t, check=False)
    fin3 = finite[..., None]
    p = np.where(fin3, p_rot, p_trans)
    R = np.where(fin3[..., None], R_rot, np.eye(3))
    return se3.from_rotation_translation(R, p, check=False)

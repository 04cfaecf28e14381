"""The Paden–Kahan subproblems (MLS sec. 3.3.1): the three geometric problems that inverse kinematics reduces to.

Sizes and conventions, once for the whole module:

- a twist ``xi = (v, omega)`` is ``(..., 6)``, linear part first, and must be a **zero-pitch unit twist**
  (``|omega| = 1``, ``omega . v = 0``): a revolute joint ``(-omega x r, omega)`` through any point ``r`` of its
  axis (MLS eq. 3.2);
- points ``p``, ``q`` are ``(..., 3)``; a distance ``delta`` is ``(...)``;
- every function is batched over leading axes (they broadcast) and checks only trailing shapes;
- angles are returned in ``(-pi, pi]``; a solution that does not exist is still returned, as the nearest
  answer (the least-squares one), with ``valid`` False.

The three subproblems, as MLS names them:

1. *Rotation about a single axis*: find ``theta`` with ``exp(xi theta) p = q`` (:func:`subproblem1`);
2. *Rotation about two subsequent axes*: find ``(theta1, theta2)`` with
   ``exp(xi1 theta1) exp(xi2 theta2) p = q``, the axes meeting in a point (:func:`subproblem2`);
3. *Rotation to a given distance*: find ``theta`` with ``|q - exp(xi theta) p| = delta`` (:func:`subproblem3`);
4. *Circle and plane* (IK-Geo's subproblem 4, Elias & Wen): find ``theta`` with ``h^T exp(xi theta) p = d``,
   the point turned about the axis onto a plane (:func:`subproblem4`).

Where infinitely many angles solve a subproblem (``p`` on the axis), one of them, 0, is returned. ``valid``
says that the returned angles solve the subproblem to within ``tol`` metres times ``max(1, |p - r|, |q - r|)``
(``r`` the point of the axes): the subproblems are fed points computed from a pose, exact only to rounding.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._array import as_array, as_scalar_batch, require_unit
from ..errors import ScrewError

__all__ = ["Subproblem1", "Subproblem2", "Subproblem3", "Subproblem4", "subproblem1", "subproblem2", "subproblem3",
           "subproblem4", "wrap_angle"]

TOL = 1e-9  # metres, times max(1, the distance of the points from the axis point)


class Subproblem1(NamedTuple):
    """The solution of subproblem 1: ``theta (...)`` and whether it exists, ``valid (...)``."""

    theta: np.ndarray
    valid: np.ndarray


class Subproblem2(NamedTuple):
    """Both solutions of subproblem 2: ``theta1 (..., 2)``, ``theta2 (..., 2)``, ``valid (..., 2)``.

    Solution ``k`` is ``(theta1[..., k], theta2[..., k])``. Where the two coincide (one solution), both slots
    hold it.
    """

    theta1: np.ndarray
    theta2: np.ndarray
    valid: np.ndarray


class Subproblem3(NamedTuple):
    """Both solutions of subproblem 3: ``theta (..., 2)`` and ``valid (..., 2)`` (both slots equal for one)."""

    theta: np.ndarray
    valid: np.ndarray


class Subproblem4(NamedTuple):
    """Both solutions of subproblem 4: ``theta (..., 2)`` and ``valid (..., 2)`` (both slots equal for one)."""

    theta: np.ndarray
    valid: np.ndarray


def wrap_angle(theta) -> np.ndarray:
    """Angles in ``(-pi, pi]``, equal to ``theta`` modulo ``2 pi``; ``(...) -> (...)``.

    Example:

        >>> subproblems.wrap_angle([3 * np.pi / 2, -np.pi, np.pi])
        array([-1.57079633,  3.14159265,  3.14159265])
    """
    t = np.asarray(theta, dtype=np.float64)
    w = np.pi - np.remainder(np.pi - t, 2.0 * np.pi)
    # just above pi, pi - t is a tiny negative number whose remainder rounds to 2 pi itself: -pi, not pi
    return np.where(w <= -np.pi, np.pi, w)[()]


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _axis(xi, name: str) -> tuple[np.ndarray, np.ndarray]:
    """``(omega, r)`` of a zero-pitch unit twist: its direction and the point of its axis nearest the origin."""
    xi = as_array(xi, (6,), name)
    v, w = xi[..., :3], xi[..., 3:]
    require_unit(w, f"{name} omega")
    if np.any(np.abs(_dot(w, v)) > 1e-9 * np.maximum(1.0, np.linalg.norm(v, axis=-1))):
        raise ScrewError(f"{name} must be a zero-pitch twist (a revolute joint, omega . v = 0)")
    return w, np.cross(w, v)  # v = -omega x r  =>  omega x v = r - omega (omega . r)


def _scale(u, v, tol: float) -> np.ndarray:
    return tol * np.maximum(1.0, np.maximum(np.linalg.norm(u, axis=-1), np.linalg.norm(v, axis=-1)))


def _check_tol(tol) -> float:
    if not (np.isfinite(tol) and tol >= 0):
        raise ScrewError(f"tol must be a finite number >= 0, got {tol!r}")
    return float(tol)


def _project(w, x):
    """``x - omega omega^T x``: the part of ``x`` perpendicular to the axis."""
    return x - w * _dot(w, x)[..., None]


def subproblem1(xi, p, q, *, tol: float = TOL) -> Subproblem1:
    """Subproblem 1, rotation about a single axis: ``theta`` with ``exp(xi theta) p = q`` (MLS sec. 3.3.1).

    With ``r`` on the axis, ``u = p - r``, ``v = q - r`` and their projections ``u'``, ``v'`` on the plane
    normal to ``omega``: a solution exists iff ``omega^T u = omega^T v`` and ``|u'| = |v'|``, and then
    ``theta = atan2(omega^T (u' x v'), u'^T v')``; ``valid`` where it reaches ``q`` within ``tol``. Where
    ``u' = 0`` (``p`` on the axis) every angle is a solution and 0 is returned. Where none exists, ``theta``
    still minimises ``|exp(xi theta) p - q|``.

    Args:
        xi: ``(..., 6)`` zero-pitch unit twist.
        p, q: ``(..., 3)`` points.
        tol: existence tolerance, metres times ``max(1, |u|, |v|)``.

    Returns:
        Subproblem1 with ``theta (...)`` in ``(-pi, pi]`` and ``valid (...)``.

    Example: a quarter turn about z takes x to y.

        >>> s = subproblems.subproblem1([0, 0, 0, 0, 0, 1], [1, 0, 0], [0, 1, 0])
        >>> float(s.theta), bool(s.valid)
        (1.5707963267948966, True)
    """
    w, r = _axis(xi, "xi")
    p = as_array(p, (3,), "p")
    q = as_array(q, (3,), "q")
    tol = _check_tol(tol)
    u, v = p - r, q - r
    return _subproblem1(w, u, v, tol)


def _rotate(w, theta, x):
    """``exp(hat(omega) theta) x`` by Rodrigues: ``x cos + (omega x x) sin + omega (omega . x)(1 - cos)``."""
    c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
    return x * c + np.cross(w, x) * s + w * (_dot(w, x)[..., None] * (1.0 - c))


def _angle(w, u, v):
    """``atan2(omega^T (u' x v'), u'^T v')``: the angle about ``omega`` from ``u`` to ``v``, projected."""
    u1, v1 = _project(w, u), _project(w, v)
    return np.arctan2(_dot(w, np.cross(u1, v1)), _dot(u1, v1))


def _subproblem1(w, u, v, tol) -> Subproblem1:
    theta = _angle(w, u, v)
    valid = np.linalg.norm(_rotate(w, theta, u) - v, axis=-1) <= _scale(u, v, tol)
    return Subproblem1(wrap_angle(theta), valid)


def subproblem2(xi1, xi2, p, q, *, tol: float = TOL) -> Subproblem2:
    """Subproblem 2, rotation about two subsequent axes: ``exp(xi1 theta1) exp(xi2 theta2) p = q`` (MLS sec. 3.3.1).

    The axes must meet in a point ``r`` and not be parallel. MLS finds the point
    ``c = exp(xi2 theta2) p = exp(-xi1 theta1) q`` as ``r + alpha omega1 + beta omega2 + gamma (omega1 x omega2)``,
    with ``gamma^2 = (|u|^2 - alpha^2 - beta^2 - 2 alpha beta omega1^T omega2) / |omega1 x omega2|^2``: two
    solutions where ``gamma^2 > 0``, one where it is 0, none where it is negative or ``|p - r| != |q - r|``;
    then ``theta2`` is subproblem 1 for ``(xi2, p, c)`` and ``theta1`` for ``(xi1, c, q)``. The same two points
    ``c`` are found here from the one condition that fixes them on the circle of ``p`` about axis 2, its height
    along ``omega1``: ``omega1^T (exp(xi2 theta2) p - r) = omega1^T (q - r)``, i.e.
    ``A cos(theta2) + B sin(theta2) = C``, ``theta2 = atan2(B, A) +- acos(C / hypot(A, B))``. This avoids the
    square root of a difference, which loses half the digits when ``p`` lies near axis 2. Where the circles of
    ``p`` about axis 2 and of ``q`` about axis 1 touch (one solution) and ``q`` lies on axis 1, the rounding of
    the tangent angle may still exceed ``tol``: that solution is returned, not valid.

    Args:
        xi1, xi2: ``(..., 6)`` zero-pitch unit twists whose axes intersect.
        p, q: ``(..., 3)`` points.
        tol: existence tolerance, metres times ``max(1, |u|, |v|)``.

    Returns:
        Subproblem2: solution ``k`` (``+ acos`` first) is ``(theta1[..., k], theta2[..., k])``; ``valid`` where
        it reaches ``q`` within ``tol``.

    Raises:
        ScrewError: the axes are parallel or do not meet.

    Example: about z after x, two ways take y to x (a half turn about x first, or none).

        >>> s = subproblems.subproblem2([0, 0, 0, 0, 0, 1], [0, 0, 0, 1, 0, 0], [0, 1, 0], [1, 0, 0])
        >>> s.theta1, s.theta2, s.valid
        (array([ 1.57079633, -1.57079633]), array([3.14159265, 0.        ]), array([ True,  True]))
    """
    w1, r1 = _axis(xi1, "xi1")
    w2, r2 = _axis(xi2, "xi2")
    p = as_array(p, (3,), "p")
    q = as_array(q, (3,), "q")
    tol = _check_tol(tol)
    n = np.cross(w1, w2)
    nn = _dot(n, n)
    if np.any(nn < 1e-12):
        raise ScrewError("subproblem 2 needs two axes that are not parallel")
    # The point where the axes meet: the nearest points of the two lines, r1 + s w1 and r2 + t w2.
    b = _dot(w1, w2)
    d0 = r1 - r2
    d, e = _dot(w1, d0), _dot(w2, d0)
    s = (b * e - d) / nn
    t = (e - b * d) / nn
    c1 = r1 + s[..., None] * w1
    c2 = r2 + t[..., None] * w2
    gap = np.linalg.norm(c1 - c2, axis=-1)
    r = 0.5 * (c1 + c2)
    if np.any(gap > 1e-9 * np.maximum(1.0, np.linalg.norm(r, axis=-1))):
        raise ScrewError(f"subproblem 2 needs two axes that meet in a point; they pass {np.max(gap):.3g} m apart")
    return _subproblem2(w1, w2, p - r, q - r, tol)


def _subproblem2(w1, w2, u, v, tol) -> Subproblem2:
    """Subproblem 2 for unit axes ``omega1``, ``omega2`` through one point ``r``, ``u = p - r``, ``v = q - r``."""
    w1, w2, u, v = np.broadcast_arrays(w1, w2, u, v)
    # c = exp(xi2 theta2) p must lie at omega1's height of q: omega1^T (c - r) = omega1^T v, i.e.
    # A cos(theta2) + B sin(theta2) = C for the part of u about axis 2.
    along = w2 * _dot(w2, u)[..., None]
    perp = u - along
    A = _dot(w1, perp)
    B = _dot(w1, np.cross(w2, perp))
    C = _dot(w1, v) - _dot(w1, along)
    rho = np.hypot(A, B)
    phi = np.arccos(np.clip(C / np.where(rho > 0, rho, 1.0), -1.0, 1.0))
    base = np.arctan2(B, A)
    eps = _scale(u, v, tol)
    theta1, theta2, valid = [], [], []
    for sign in (1.0, -1.0):
        t2 = np.where(rho > 0, base + sign * phi, 0.0)  # p on axis 2: every theta2 does, 0 is returned
        c = _rotate(w2, t2, u)
        t1 = _angle(w1, c, v)
        theta1.append(wrap_angle(t1))
        theta2.append(wrap_angle(t2))
        valid.append(np.linalg.norm(_rotate(w1, t1, c) - v, axis=-1) <= eps)
    return Subproblem2(np.stack(theta1, -1), np.stack(theta2, -1), np.stack(valid, -1))


def subproblem3(xi, p, q, delta, *, tol: float = TOL) -> Subproblem3:
    """Subproblem 3, rotation to a given distance: ``theta`` with ``|q - exp(xi theta) p| = delta`` (MLS sec. 3.3.1).

    With ``u'``, ``v'`` the projections of ``p - r`` and ``q - r`` on the plane normal to ``omega``,
    ``theta_0 = atan2(omega^T (u' x v'), u'^T v')`` and ``delta'^2 = delta^2 - |omega^T (p - q)|^2``:

        theta = theta_0 +- acos((|u'|^2 + |v'|^2 - delta'^2) / (2 |u'| |v'|))

    (evaluated as ``2 asin`` of the half angle, which keeps small angles exact).

    Two solutions where the cosine is inside ``(-1, 1)``, one at ``+-1``, none outside (then the nearest
    distance's angle is returned, not valid). Where ``u'`` or ``v'`` is 0 the distance does not depend on
    ``theta``: every angle is a solution if it equals ``delta``, and ``theta_0`` is returned.

    Args:
        xi: ``(..., 6)`` zero-pitch unit twist.
        p, q: ``(..., 3)`` points.
        delta: ``(...)`` distance, ``>= 0``.
        tol: existence tolerance, metres times ``max(1, |p - r|, |q - r|)``.

    Returns:
        Subproblem3 with ``theta (..., 2)`` (``theta_0 + acos`` first) and ``valid (..., 2)``.

    Example: the point 1 m out on x, turned about z, is 2 m from ``(2, 0, 0)`` at ``+-acos(1/4)``.

        >>> subproblems.subproblem3([0, 0, 0, 0, 0, 1], [1, 0, 0], [2, 0, 0], 2.0).theta
        array([ 1.31811607, -1.31811607])
    """
    w, r = _axis(xi, "xi")
    p = as_array(p, (3,), "p")
    q = as_array(q, (3,), "q")
    delta = as_scalar_batch(delta, "delta")
    if np.any(delta < 0):
        raise ScrewError("delta must be a distance >= 0")
    tol = _check_tol(tol)
    return _subproblem3(w, p - r, q - r, delta, tol)


def _subproblem3(w, u, v, delta, tol) -> Subproblem3:
    """Subproblem 3 for the unit axis ``omega`` through ``r``, ``u = p - r``, ``v = q - r``."""
    u1, v1 = _project(w, u), _project(w, v)
    theta0 = np.arctan2(_dot(w, np.cross(u1, v1)), _dot(u1, v1))
    height = np.abs(_dot(w, u - v))
    d1 = np.sqrt(np.maximum((delta - height) * (delta + height), 0.0))
    a, b = np.linalg.norm(u1, axis=-1), np.linalg.norm(v1, axis=-1)
    ab = a * b
    # acos of the cosine rule in half-angle form, delta'^2 = (a - b)^2 + 4 a b sin^2(phi / 2): exact for small phi
    gap = np.abs(a - b)
    half = np.sqrt(np.maximum((d1 - gap) * (d1 + gap), 0.0) / np.where(ab > 0, 4.0 * ab, 1.0))
    phi = np.where(ab > 0, 2.0 * np.arcsin(np.minimum(half, 1.0)), 0.0)  # ab = 0: the distance is the same for all
    theta = np.stack([wrap_angle(theta0 + phi), wrap_angle(theta0 - phi)], -1)
    eps = _scale(u, v, tol)[..., None]
    reached = np.linalg.norm(v[..., None, :] - _rotate(w[..., None, :], theta, u[..., None, :]), axis=-1)
    return Subproblem3(theta, np.abs(reached - delta[..., None]) <= eps)


def subproblem4(xi, h, p, d, *, tol: float = TOL) -> Subproblem4:
    """Subproblem 4, circle and plane: ``theta`` with ``h^T exp(xi theta) p = d`` (IK-Geo, Elias & Wen 2022).

    The circle of ``p`` about the axis meets the plane ``{x : h^T x = d}``. With ``r`` on the axis and
    ``u = p - r``, ``h^T (r + exp(hat(omega) theta) u) = d`` is ``A cos(theta) + B sin(theta) = C`` with
    ``A = h^T (u - omega omega^T u)``, ``B = h^T (omega x u)``, ``C = d - h^T r - (h^T omega)(omega^T u)``, so

        theta = atan2(B, A) +- acos(C / hypot(A, B)).

    Two solutions where ``|C| < hypot(A, B)``, one where they are equal; none beyond (the circle misses the
    plane), and then both slots hold the angle that brings the point nearest the plane (least squares), not
    valid. Where ``hypot(A, B) = 0`` (the circle is parallel to the plane, or ``p`` on the axis) the height does
    not depend on ``theta``: every angle solves it if ``C = 0``, and 0 is returned.

    Args:
        xi: ``(..., 6)`` zero-pitch unit twist.
        h: ``(..., 3)`` unit normal of the plane.
        p: ``(..., 3)`` point.
        d: ``(...)`` the plane's offset, metres.
        tol: existence tolerance, metres times ``max(1, |p - r|)``.

    Returns:
        Subproblem4 with ``theta (..., 2)`` (``+ acos`` first) in ``(-pi, pi]`` and ``valid (..., 2)``.

    Example: the point 1 m out on x, turned about z, reaches the plane ``y = 0.5`` at 30 and 150 degrees.

        >>> s = subproblems.subproblem4([0, 0, 0, 0, 0, 1], [0, 1, 0], [1, 0, 0], 0.5)
        >>> np.degrees(s.theta), s.valid
        (array([150.,  30.]), array([ True,  True]))
    """
    w, r = _axis(xi, "xi")
    h = as_array(h, (3,), "h")
    require_unit(h, "h")
    p = as_array(p, (3,), "p")
    d = as_scalar_batch(d, "d")
    tol = _check_tol(tol)
    return _subproblem4(w, r, h, p - r, d, tol)


def _subproblem4(w, r, h, u, d, tol) -> Subproblem4:
    """Subproblem 4 for the axis ``(omega, r)`` and ``u = p - r``, the twist already checked."""
    along = _dot(w, u)[..., None] * w
    A = _dot(h, u - along)
    B = _dot(h, np.cross(w, u))
    C = d - _dot(h, r) - _dot(h, along)
    rho = np.hypot(A, B)
    phi = np.arccos(np.clip(C / np.where(rho > 0, rho, 1.0), -1.0, 1.0))
    base = np.arctan2(B, A)
    theta = np.stack([np.where(rho > 0, base + phi, 0.0), np.where(rho > 0, base - phi, 0.0)], -1)
    eps = tol * np.maximum(1.0, np.linalg.norm(u, axis=-1))
    miss = np.abs(A[..., None] * np.cos(theta) + B[..., None] * np.sin(theta) - C[..., None])
    return Subproblem4(wrap_angle(theta), miss <= eps[..., None])

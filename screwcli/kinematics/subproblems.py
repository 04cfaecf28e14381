"""The Paden–Kahan subproblems (MLS sec. 3.3.1): the three geometric problems that inverse kinematics reduces to.

Sizes and conventions, once for the whole module:

- a twist ``xi = (v, omega)`` is ``(..., 6)``, linear part first, and must be a **zero-pitch unit twist**
  (``|omega| = 1``, ``omega . v = 0``): a revolute joint ``(-omega x r, omega)`` through any point ``r`` of its
  axis (MLS eq. 3.2);
- points ``p``, ``q`` are ``(..., 3)``; a distance ``delta`` is ``(...)``;
- every function is batched over leading axes (they broadcast) and checks only trailing shapes;
- angles are returned in ``(-pi, pi]``; a solution that does not exist is still returned, as the nearest
  answer (the least-squares one), with ``valid`` False.

The subproblems, as MLS and IK-Geo name them:

1. *Rotation about a single axis*: find ``theta`` with ``exp(xi theta) p = q`` (:func:`subproblem1`);
2. *Rotation about two subsequent axes*: find ``(theta1, theta2)`` with
   ``exp(xi1 theta1) exp(xi2 theta2) p = q``, the axes meeting in a point (:func:`subproblem2`);
3. *Rotation to a given distance*: find ``theta`` with ``|q - exp(xi theta) p| = delta`` (:func:`subproblem3`);
4. *Circle and plane* (IK-Geo's subproblem 4, Elias & Wen): find ``theta`` with ``h^T exp(xi theta) p = d``,
   the point turned about the axis onto a plane (:func:`subproblem4`);
5. *Three circles* (IK-Geo's 5): find ``theta1 .. theta3`` with ``exp(xi1 theta1) p = exp(xi2 theta2)
   exp(xi3 theta3) q``, up to 4 solutions, from a quartic (:func:`subproblem5`);
6. *Four circles* (IK-Geo's 6): find ``theta1, theta2`` with ``h1^T rot(k1, theta1) p1 + h2^T rot(k2, theta2)
   p2 = d1`` and ``h3^T rot(k3, theta1) p3 + h4^T rot(k4, theta2) p4 = d2``, up to 4 (:func:`subproblem6`).

Where infinitely many angles solve a subproblem (``p`` on the axis), one of them, 0, is returned. ``valid``
says that the returned angles solve the subproblem to within ``tol`` metres times ``max(1, |p - r|, |q - r|)``
(``r`` the point of the axes): the subproblems are fed points computed from a pose, exact only to rounding.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._array import as_array, as_scalar_batch, require_unit
from ..errors import ScrewError

__all__ = ["Subproblem1", "Subproblem2", "Subproblem3", "Subproblem4", "Subproblem5", "Subproblem6", "subproblem1",
           "subproblem2", "subproblem3", "subproblem4", "subproblem5", "subproblem6", "wrap_angle"]

TOL = 1e-9  # metres, times max(1, the distance of the points from the axis point)
REACH = 0.05  # radians: how far the Newton steps of subproblems 5 and 6 may move a root of the quartic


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
    out = np.array(theta, dtype=np.float64, order="C")  # the angles already in (-pi, pi] (most of them) as they are
    flat = out.reshape(-1)
    idx = np.flatnonzero((flat > np.pi) | (flat <= -np.pi))
    if idx.size:
        flat[idx] = _wrap(flat[idx])
    return out[()]


def _wrap(t):
    w = np.pi - np.remainder(np.pi - t, 2.0 * np.pi)
    # just above pi, pi - t is a tiny negative number whose remainder rounds to 2 pi itself: -pi, not pi
    return np.where(w <= -np.pi, np.pi, w)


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


class Subproblem5(NamedTuple):
    """The four solutions of subproblem 5: ``theta1``, ``theta2``, ``theta3`` ``(..., 4)`` and ``valid (..., 4)``.

    Solution ``k`` is ``(theta1[..., k], theta2[..., k], theta3[..., k])``; slots without a solution hold finite
    angles, not valid; each solution is valid in one slot only (a double one, where the circles touch, too).
    """

    theta1: np.ndarray
    theta2: np.ndarray
    theta3: np.ndarray
    valid: np.ndarray


class Subproblem6(NamedTuple):
    """The four solutions of subproblem 6: ``theta1``, ``theta2`` ``(..., 4)`` and ``valid (..., 4)``."""

    theta1: np.ndarray
    theta2: np.ndarray
    valid: np.ndarray


def _quartic_pair(F, E, b):
    """``(x, y) (..., 4)``: the angles of ``s`` and ``t`` with ``F s + E t = b``, ``E`` eliminated (a quartic in
    ``exp(i x)``)."""
    D = E[..., 0, 0] * E[..., 1, 1] - E[..., 0, 1] * E[..., 1, 0]
    adj = np.stack([np.stack([E[..., 1, 1], -E[..., 0, 1]], -1), np.stack([-E[..., 1, 0], E[..., 0, 0]], -1)], -2)
    G = adj @ F
    g = np.einsum("...ij,...j->...i", adj, b)
    S = np.swapaxes(G, -1, -2) @ G
    t = np.einsum("...ji,...j->...i", G, g)
    c = np.sum(g * g, axis=-1) - D * D
    # |g - G s|^2 - D^2 = a0 + a1 cos + b1 sin + a2 cos 2x + b2 sin 2x
    a0 = 0.5 * (S[..., 0, 0] + S[..., 1, 1]) + c
    a1, b1 = -2.0 * t[..., 0], -2.0 * t[..., 1]
    a2, b2 = 0.5 * (S[..., 0, 0] - S[..., 1, 1]), S[..., 0, 1]
    coef = np.stack([(a2 - 1j * b2) / 2, (a1 - 1j * b1) / 2, a0 + 0j, (a1 + 1j * b1) / 2, (a2 + 1j * b2) / 2], -1)
    scale = np.max(np.abs(coef), axis=-1)
    scale = np.where(scale > 0, scale, 1.0)
    coef = coef / scale[..., None]
    # a vanishing leading coefficient (then the constant one vanishes too: roots at 0 and infinity) is nudged,
    # which sends those two roots far off the unit circle and leaves the others where they are
    lead = coef[..., 0]
    coef[..., 0] = np.where(np.abs(lead) < 1e-13, 1e-13, lead)
    monic = coef[..., 1:] / coef[..., :1]
    # a degenerate problem (axes parallel to 1e-38, points at 1e-121) can make the coefficients nan: its slots
    # get the roots of z^4 (angle 0), finite angles that the caller's check of the equations rejects
    broken = ~np.all(np.isfinite(monic), axis=-1)
    x = np.angle(_quartic_roots(np.where(broken[..., None], 0.0, monic)))
    s = np.stack([np.cos(x), np.sin(x)], -1)  # (..., 4, 2)
    rhs = np.einsum("...ij,...kj->...ki", adj, b[..., None, :] - np.einsum("...ij,...kj->...ki", F, s))
    # det(E) t = rhs: for D < 0 the angle of t is that of -rhs
    y = np.where(D[..., None] >= 0, np.arctan2(rhs[..., 1], rhs[..., 0]), np.arctan2(-rhs[..., 1], -rhs[..., 0]))
    return x, np.where(np.isfinite(y), y, 0.0)


def _quartic_roots(monic):
    """The roots ``(..., 4)`` of ``z^4 + a z^3 + b z^2 + c z + d`` for complex ``monic = (a, b, c, d) (..., 4)``.

    Ferrari's formulas over the batch (the resolvent cubic by Cardano's, its root of largest modulus, each
    quadratic's roots the larger by the formula and the smaller from their product), kept where the four roots
    reproduce the coefficients (the elementary symmetric functions to ``1e-11`` of the same sums of moduli: a
    backward error as small as an eigenvalue solver's on these problems); elsewhere (a leading coefficient
    nearly 0, roots huge; or cancellation) the eigenvalues of the companion matrix, as LAPACK gives them. The
    formulas cost a few dozen numpy calls for the whole batch instead of an eigenvalue problem per target."""
    m = np.asarray(monic, dtype=complex)
    a, b, c, d = m[..., 0], m[..., 1], m[..., 2], m[..., 3]
    with np.errstate(all="ignore"):
        z = _ferrari(a, b, c, d)
        z0, z1, z2, z3 = z[..., 0], z[..., 1], z[..., 2], z[..., 3]
        p01, p23, s01, s23 = z0 * z1, z2 * z3, z0 + z1, z2 + z3
        r = np.abs(z)
        r0, r1, r2, r3 = r[..., 0], r[..., 1], r[..., 2], r[..., 3]
        q01, q23, t01, t23 = r0 * r1, r2 * r3, r0 + r1, r2 + r3
        tol = 1e-11
        sure = np.abs(s01 + s23 + a) <= tol * (t01 + t23)
        sure &= np.abs(p01 + p23 + s01 * s23 - b) <= tol * (q01 + q23 + t01 * t23)
        sure &= np.abs(p01 * s23 + p23 * s01 + c) <= tol * (q01 * t23 + q23 * t01)
        sure &= np.abs(p01 * p23 - d) <= tol * (q01 * q23)
        sure &= np.all(np.isfinite(z), axis=-1)
    rest = np.flatnonzero(~sure)
    if rest.size:
        flat = z.reshape(-1, 4)
        comp = np.zeros((rest.size, 4, 4), dtype=complex)
        comp[:, 0, :] = -m.reshape(-1, 4)[rest]
        comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
        flat[rest] = np.linalg.eigvals(comp)
    return z


def _ferrari(a, b, c, d):
    """Ferrari's roots ``(..., 4)`` of the monic quartic with coefficients ``a, b, c, d`` (unchecked)."""
    a4 = 0.25 * a
    aa = a * a
    p = b - 0.375 * aa  # the depressed quartic y^4 + p y^2 + q y + r, z = y - a / 4
    q = c - 0.5 * a * b + 0.125 * aa * a
    r = d - 0.25 * a * c + aa * b / 16.0 - 3.0 * aa * aa / 256.0
    # the resolvent cubic m^3 + p m^2 + (p^2 / 4 - r) m - q^2 / 8, depressed (m = x - p / 3): x^3 + P x + Q
    C = 0.25 * p * p - r
    P = C - p * p / 3.0
    Q = 2.0 * p ** 3 / 27.0 - p * C / 3.0 - 0.125 * q * q
    disc = np.sqrt(0.25 * Q * Q + P ** 3 / 27.0)
    u1, u2 = -0.5 * Q + disc, -0.5 * Q - disc
    U = np.where(np.abs(u1) >= np.abs(u2), u1, u2) ** (1.0 / 3.0)
    nz = np.abs(U) > 0
    V = np.where(nz, -P / (3.0 * np.where(nz, U, 1.0)), 0.0)
    om = np.exp(2j * np.pi / 3.0)
    ms = np.stack([U + V, om * U + V / om, om * om * U + V / (om * om)], -1) - (p / 3.0)[..., None]
    mm = np.take_along_axis(ms, np.argmax(np.abs(ms), axis=-1)[..., None], -1)[..., 0]
    s = np.sqrt(2.0 * mm)
    t = q / (2.0 * np.where(np.abs(s) > 0, s, 1.0))
    roots = []
    for sign in (1.0, -1.0):  # y^2 - sign s y + (p / 2 + m + sign q / (2 s)) = 0
        k = 0.5 * p + mm + sign * t
        root = np.sqrt(s * s - 4.0 * k)
        y1, y2 = 0.5 * (sign * s + root), 0.5 * (sign * s - root)
        big = np.where(np.abs(y1) >= np.abs(y2), y1, y2)
        nzb = np.abs(big) > 0
        roots += [big, np.where(nzb, k / np.where(nzb, big, 1.0), 0.0)]
    return np.stack(roots, -1) - a4[..., None]


def _cos_sin(alpha, beta, gamma):
    """Both ``theta`` with ``alpha cos + beta sin = gamma`` (the nearest where none): ``(..., 2)``."""
    rho = np.hypot(alpha, beta)
    phi = np.arccos(np.clip(gamma / np.where(rho > 0, rho, 1.0), -1.0, 1.0))
    base = np.arctan2(beta, alpha)
    return np.stack([base + phi, base - phi], -1)


def _rank_one_pair(F, E, b):
    """``(x, y) (..., 4)`` for ``F s + E t = b`` with ``E`` taken as rank one: ``n^T F s = n^T b`` for ``n``
    orthogonal to ``E``'s column space gives ``x`` (two), then ``m^T E t = m^T (b - F s)`` ``y`` (two each)."""
    U, _, _ = np.linalg.svd(E)
    m, n = U[..., :, 0], U[..., :, 1]
    nF = np.einsum("...i,...ij->...j", n, F)
    x = _cos_sin(nF[..., 0], nF[..., 1], _dot(n, b))  # (..., 2)
    s = np.stack([np.cos(x), np.sin(x)], -1)  # (..., 2, 2)
    mE = np.einsum("...i,...ij->...j", m, E)
    rest = _dot(m[..., None, :], b[..., None, :] - np.einsum("...ij,...kj->...ki", F, s))  # (..., 2)
    y = _cos_sin(mE[..., None, 0], mE[..., None, 1], rest)  # (..., 2, 2)
    return np.repeat(x, 2, axis=-1), y.reshape(y.shape[:-2] + (4,))


def _unit_pair(A, b):
    """Both unit vectors of ``A[..., :2] s + A[..., 2:] t = b`` (``A (..., 2, 4)``, ``b (..., 2)``), four ways.

    Where a block ``E`` of ``A`` is well conditioned (``|det| / |E|^2``, the better of the two) it is eliminated:
    ``det(E) t = adj(E) (b - F s)``, and ``|t| = 1`` becomes ``|adj(E) (b - F s)|^2 = det(E)^2``, a trigonometric
    polynomial of degree 2 in the other angle, i.e. a quartic in ``z = exp(i theta)`` whose roots on the unit
    circle are the solutions (companion-matrix eigenvalues, batched). Where both blocks are (nearly) singular,
    each ellipse flattened to a segment (the two equations then nearly decouple), ``n^T`` with ``n^T E = 0``
    leaves one equation in the other angle alone (two solutions, as subproblem 4) and ``E``'s row space one in
    ``E``'s angle (two each). Either way every solution is then refined by Newton steps on the two equations in
    both angles. Every root gives a slot: those off the circle (no solution there) give finite angles that the
    caller's check rejects. Returns ``(theta_s (..., 4), theta_t (..., 4), distinct (..., 4))``, the angles in
    ``(-pi, pi]`` sorted by ``theta_s`` (then ``theta_t``), ``distinct`` False for a slot equal (within 1e-8) to
    one that meets the equations better, or as well and earlier (a double root; or the angle of a pair of roots
    off the unit circle, which Newton took towards a solution another root gives): one solution fills one slot.
    """
    A1, A2 = A[..., :2], A[..., 2:]

    def quality(M):
        det = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
        return np.abs(det) / np.maximum(np.sum(M * M, axis=(-1, -2)), 1e-300)

    q1, q2 = quality(A1), quality(A2)
    swap = q1 > q2  # eliminate A1 (solve the quartic in t's angle) where it is better
    F = np.where(swap[..., None, None], A2, A1)
    E = np.where(swap[..., None, None], A1, A2)
    x, y = _quartic_pair(F, E, b)
    # both blocks nearly singular: the one nearer singular (E2 below) taken as rank one
    flat = np.maximum(q1, q2) < 1e-2
    if np.any(flat):
        swap2 = q1 < q2  # E2 = A1 where A1 is the flatter
        F2 = np.where(swap2[..., None, None], A2, A1)
        E2 = np.where(swap2[..., None, None], A1, A2)
        x2, y2 = _rank_one_pair(F2, E2, b)
        # express in the same roles as the quartic's: (x, y) are the angles of F's and E's pairs
        x2, y2 = np.where((swap2 == swap)[..., None], x2, y2), np.where((swap2 == swap)[..., None], y2, x2)
        x, y = np.where(flat[..., None], x2, x), np.where(flat[..., None], y2, y)
    th_s = np.where(swap[..., None], y, x)
    th_t = np.where(swap[..., None], x, y)
    # Newton on the two equations in both angles: a root of the quartic shared by two solutions (a double root
    # though each solution is regular) is found only to the square root of the rounding; this restores it
    # (entry by entry over the batch and the four slots: A's entries broadcast against the slots)
    (a00, a01, a02, a03), (a10, a11, a12, a13) = ([A[..., i, j][..., None] for j in range(4)] for i in range(2))
    b0, b1 = b[..., 0, None], b[..., 1, None]

    def residual(u, v):  # both equations' residuals, and the cosines and sines they took
        cu, su, cv, sv = np.cos(u), np.sin(u), np.cos(v), np.sin(v)
        return a00 * cu + a01 * su + a02 * cv + a03 * sv - b0, a10 * cu + a11 * su + a12 * cv + a13 * sv - b1, \
            (cu, su, cv, sv)

    r0, r1, trig = residual(th_s, th_t)
    err = np.maximum(np.abs(r0), np.abs(r1))
    # ... but a slot stays within REACH of where the quartic put it (a rank-one solve's rougher roots excepted):
    # a pair of roots off the unit circle then keeps the angle it has there, which moves continuously with the
    # problem, instead of wandering to wherever Newton lowers the residual (the slots' order is the callers'
    # branch labels)
    s0, t0 = th_s, th_t
    reach = np.where(flat, np.inf, REACH)[..., None] if np.any(flat) else REACH
    for _ in range(6):
        cu, su, cv, sv = trig
        j00, j01 = a01 * cu - a00 * su, a03 * cv - a02 * sv
        j10, j11 = a11 * cu - a10 * su, a13 * cv - a12 * sv
        det = j00 * j11 - j01 * j10
        safe = np.where(np.abs(det) > 1e-300, det, np.inf)
        un = th_s - (j11 * r0 - j01 * r1) / safe
        vn = th_t - (j00 * r1 - j10 * r0) / safe
        n0, n1, ntrig = residual(un, vn)
        en = np.maximum(np.abs(n0), np.abs(n1))
        better = (en < err) & (np.abs(un - s0) <= reach) & (np.abs(vn - t0) <= reach)
        th_s, th_t = np.where(better, un, th_s), np.where(better, vn, th_t)
        r0, r1, err = np.where(better, n0, r0), np.where(better, n1, r1), np.where(better, en, err)
        trig = tuple(np.where(better, x, y) for x, y in zip(ntrig, trig, strict=True))
    th_s, th_t = wrap_angle(th_s), wrap_angle(th_t)
    # by theta_s, and equal ones (two solutions sharing it) by theta_t
    order = np.argsort(np.round(th_s, 8) + (th_t + np.pi) * 1e-10, axis=-1)
    th_s, th_t = np.take_along_axis(th_s, order, -1), np.take_along_axis(th_t, order, -1)
    err = np.take_along_axis(err, order, -1)
    # a slot that ends where another does (a double root, or a pair of roots off the unit circle whose angle
    # Newton took towards a solution another root gives) is not a solution of its own: of such slots the one
    # that meets the equations best is kept (the first of equally good ones), so that a slot Newton left short
    # of the solution does not hide the one that reached it
    same = (np.abs(wrap_angle(th_s[..., :, None] - th_s[..., None, :])) <= 1e-8) & (
        np.abs(wrap_angle(th_t[..., :, None] - th_t[..., None, :])) <= 1e-8)
    ei, ej = err[..., :, None], err[..., None, :]
    better = (ej < ei) | ((ej == ei) & np.tri(4, k=-1, dtype=bool))  # slot j over slot i
    distinct = ~np.any(same & better, axis=-1)
    return th_s, th_t, distinct


def _circle(k, u):
    """``(cos, sin)`` columns of ``rot(k, theta) u``'s part that turns: ``(u - k k^T u, k x u) (..., 3, 2)``."""
    return np.stack([_project(k, u), np.cross(k, u)], -1)


def subproblem5(xi1, xi2, xi3, p, q, *, tol: float = TOL) -> Subproblem5:
    """Subproblem 5, three circles: ``exp(xi1 theta1) p = exp(xi2 theta2) exp(xi3 theta3) q`` (IK-Geo).

    IK-Geo (Elias & Wen, "IK-Geo: Unified robot inverse kinematics using subproblem decomposition") states it
    with axes through the origin: find ``theta1, theta2, theta3`` with
    ``p0 + rot(k1, theta1) p1 = rot(k2, theta2) (p2 + rot(k3, theta3) p3)``, up to 4 solutions. That is this
    problem with axis 2 through the origin, axis 1 through ``p0`` (``p = p0 + p1``) and axis 3 through ``p2``
    (``q = p2 + p3``); here the axes are twists through any points. The point ``x1`` of the circle of ``p``
    about axis 1 must be reached by turning the point ``x3`` of the circle of ``q`` about axis 3 about axis 2:
    the same height along axis 2 and the same distance from a point ``r2`` of it. Both are linear in
    ``(cos theta1, sin theta1)`` and in ``(cos theta3, sin theta3)``: two ellipses in the plane of (height,
    squared distance), whose up to four intersections are the roots of a quartic (:func:`subproblem6`'s
    core); ``theta2`` is then subproblem 1 from ``x3`` to ``x1``.

    The axes 1 and 2 must not be coplanar, nor ``p`` on axis 1 or ``q`` on axis 3 (IK-Geo's conditions; then
    the solutions form a continuum and what is returned is one point or nothing valid).

    Args:
        xi1, xi2, xi3: ``(..., 6)`` zero-pitch unit twists.
        p, q: ``(..., 3)`` points.
        tol: existence tolerance, metres times ``max(1, |p - r2|, |q - r2|)``, ``r2`` the point of axis 2
            nearest the origin.

    Returns:
        Subproblem5 with four slots ``(..., 4)``, sorted by ``theta1`` in ``(-pi, pi]``; ``valid`` where the
        two sides meet within ``tol``. Where fewer than four solutions exist the other slots hold finite angles
        (from the quartic's roots off the unit circle), not valid.

    Example: axis 1 is z through the origin, axis 2 x through ``(0, 1, 0)``, axis 3 y through ``(1, 0, 0)``;
    four ways take ``(1, 0, 0.5)`` about 3 then 2 to where ``(1, 0, 1)`` goes about 1.

        >>> xi1, xi2, xi3 = [0, 0, 0, 0, 0, 1], [0, 0, -1, 1, 0, 0], [0, 0, 1, 0, 1, 0]
        >>> s = subproblems.subproblem5(xi1, xi2, xi3, [1, 0, 1], [1, 0, 0.5])
        >>> np.degrees(s.theta1).round(3), s.valid
        (array([31.476, 31.476, 58.524, 58.524]), array([ True,  True,  True,  True]))
        >>> np.degrees(s.theta3).round(3)
        array([-162.886,  -17.114, -107.114,  -72.886])
    """
    w1, r1 = _axis(xi1, "xi1")
    w2, r2 = _axis(xi2, "xi2")
    w3, r3 = _axis(xi3, "xi3")
    p = as_array(p, (3,), "p")
    q = as_array(q, (3,), "q")
    tol = _check_tol(tol)
    return _subproblem5(w1, r1, w2, r2, w3, r3, p, q, tol)


def _subproblem5(w1, r1, w2, r2, w3, r3, p, q, tol) -> Subproblem5:
    w1, r1, w2, r2, w3, r3, p, q = np.broadcast_arrays(w1, r1, w2, r2, w3, r3, p, q)
    # x1(theta1) - r2 = c1 + U1 s1, x3(theta3) - r2 = c3 + U3 s3: centres and (cos, sin) columns
    c1 = r1 - r2 + w1 * _dot(w1, p - r1)[..., None]
    c3 = r3 - r2 + w3 * _dot(w3, q - r3)[..., None]
    U1, U3 = _circle(w1, p - r1), _circle(w3, q - r3)

    def rows(c, U):  # height along w2 and squared distance from r2, as F s + e
        F = np.stack([np.einsum("...i,...ij->...j", w2, U), 2.0 * np.einsum("...i,...ij->...j", c, U)], -2)
        e = np.stack([_dot(w2, c), _dot(c, c) + np.sum(U[..., 0] ** 2, axis=-1)], -1)
        return F, e

    F1, e1 = rows(c1, U1)
    F3, e3 = rows(c3, U3)
    t1, t3, distinct = _unit_pair(np.concatenate([F1, -F3], -1), e3 - e1)
    x1 = c1[..., None, :] + np.einsum("...ij,...kj->...ki", U1, np.stack([np.cos(t1), np.sin(t1)], -1))
    x3 = c3[..., None, :] + np.einsum("...ij,...kj->...ki", U3, np.stack([np.cos(t3), np.sin(t3)], -1))
    t2 = _angle(w2[..., None, :], x3, x1)
    miss = np.linalg.norm(_rotate(w2[..., None, :], t2, x3) - x1, axis=-1)
    ok = (miss <= _scale(p - r2, q - r2, tol)[..., None]) & distinct
    return Subproblem5(t1, wrap_angle(t2), t3, ok)


def subproblem6(h, k, p, d, *, tol: float = TOL) -> Subproblem6:
    """Subproblem 6, four circles: ``theta1, theta2`` with (IK-Geo, Elias & Wen)

        h1^T rot(k1, theta1) p1 + h2^T rot(k2, theta2) p2 = d1
        h3^T rot(k3, theta1) p3 + h4^T rot(k4, theta2) p4 = d2

    (directions and vectors, the axes through the origin, as IK-Geo states it). Each term is linear in
    ``(cos theta, sin theta)``, so the two equations are ``A (cos t1, sin t1, cos t2, sin t2) = b`` with ``A``
    2 x 4; with both pairs on the unit circle this is the intersection of two ellipses, up to four points,
    the roots of a quartic: one block of ``A`` is eliminated, ``|(cos t2, sin t2)| = 1`` left as a
    trigonometric polynomial of degree 2 in ``t1`` (a quartic in ``exp(i t1)``, solved by its companion
    matrix's eigenvalues, batched, then Newton steps). IK-Geo intersects the ellipses in the null space of
    ``A`` instead; the solutions are the same.

    Args:
        h: ``(..., 4, 3)`` the directions ``h1 .. h4``.
        k: ``(..., 4, 3)`` unit rotation axes ``k1 .. k4`` (``k1``, ``k3`` turn by ``theta1``; ``k2``, ``k4``
            by ``theta2``).
        p: ``(..., 4, 3)`` the vectors ``p1 .. p4``.
        d: ``(..., 2)`` the right-hand sides.
        tol: existence tolerance, times ``max(1, |h_i| |p_i|)``.

    Returns:
        Subproblem6 with four slots ``(..., 4)``, sorted by ``theta1`` in ``(-pi, pi]``; ``valid`` where both
        equations hold within ``tol``. Where fewer than four solutions exist (the ellipses meet in fewer
        points, or none) the other slots hold finite angles, not valid.

    Example: ``x^T rot(z, t1) x + x^T rot(z, t2) x = 1`` and ``y^T rot(z, t1) x + y^T rot(z, t2) x = 0``
    (``cos t1 + cos t2 = 1``, ``sin t1 + sin t2 = 0``): ``t1 = -t2 = +-60`` degrees.

        >>> X, Y, Z = np.eye(3)
        >>> s = subproblems.subproblem6([X, X, Y, Y], [Z] * 4, [X] * 4, [1.0, 0.0])
        >>> sorted({round(float(np.degrees(t))) for t in s.theta1[s.valid]})
        [-60, 60]
    """
    h = as_array(h, (4, 3), "h")
    k = as_array(k, (4, 3), "k")
    require_unit(k, "k")
    p = as_array(p, (4, 3), "p")
    d = as_array(d, (2,), "d")
    tol = _check_tol(tol)
    return _subproblem6(h, k, p, d, tol)


def _subproblem6(h, k, p, d, tol) -> Subproblem6:
    h, k, p = np.broadcast_arrays(h, k, p)
    U = _circle(k, p)  # (..., 4, 3, 2)
    coef = np.einsum("...i,...ij->...j", h, U)  # (..., 4, 2): h_i^T of the (cos, sin) columns
    const = _dot(h, k) * _dot(k, p)  # (..., 4)
    A = np.stack([np.concatenate([coef[..., 0, :], coef[..., 1, :]], -1),
                  np.concatenate([coef[..., 2, :], coef[..., 3, :]], -1)], -2)
    b = d - np.stack([const[..., 0] + const[..., 1], const[..., 2] + const[..., 3]], -1)
    A, b = np.broadcast_arrays(A, b[..., None])
    b = b[..., 0]
    t1, t2, distinct = _unit_pair(A, b)
    s = np.stack([np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2)], -1)  # (..., 4 slots, 4)
    miss = np.abs(np.einsum("...ij,...kj->...ki", A, s) - b[..., None, :]).max(axis=-1)
    size = np.max(np.linalg.norm(h, axis=-1) * np.linalg.norm(p, axis=-1), axis=-1)
    ok = (miss <= tol * np.maximum(1.0, size)[..., None]) & distinct
    return Subproblem6(t1, t2, ok)

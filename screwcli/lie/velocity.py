"""Rigid-body velocities and wrenches (MLS sec. 2.4-2.5).

Sizes and conventions, once for the whole module:

- ``g = g_ab(t)`` is ``(..., 4, 4)`` and ``g_dot`` its time derivative, ``(..., 4, 4)``;
- velocities are twists ``V = (v, omega)``, ``(..., 6)``, linear part first:
  spatial ``V^s_ab = (g_dot g^{-1})^vee``, body ``V^b_ab = (g^{-1} g_dot)^vee``, related by
  ``V^s = Ad_g V^b``;
- wrenches are ``F = (f, tau)``, ``(..., 6)``, force first; the work ``V . F`` pairs ``v`` with ``f`` and
  ``omega`` with ``tau``. A wrench ``F_b`` applied at the origin of frame ``B`` is ``F_c = Ad_{g_bc}^T F_b``
  at the origin of a frame ``C`` fixed to the same body;
- every function is batched over leading axes and checks only the trailing shape.
"""

from __future__ import annotations

import numpy as np

from .._array import as_array
from . import se3, so3

__all__ = [
    "body_angular_velocity",
    "body_to_spatial",
    "body_velocity",
    "compose_body_velocity",
    "compose_spatial_velocity",
    "power",
    "screw_body_velocity",
    "screw_spatial_velocity",
    "spatial_angular_velocity",
    "spatial_to_body",
    "spatial_velocity",
    "transform_wrench",
]


def spatial_angular_velocity(R, R_dot) -> np.ndarray:
    """The spatial angular velocity ``omega^s_ab = (R_dot R^{-1})^vee`` (MLS sec. 2.4.1).

    A point fixed in the body moves with ``v_qa = omega^s x q_a``.

    Args:
        R: ``(..., 3, 3)`` rotations ``R_ab``.
        R_dot: ``(..., 3, 3)`` their time derivatives; broadcasts with ``R``.

    Returns:
        ``(..., 3)``.

    Example:
        >>> t = 0.3  # R(t) = Rz(2 t): omega^s = (0, 0, 2)
        >>> R, R_dot = so3.rot_z(2 * t), 2 * so3.hat([0, 0, 1]) @ so3.rot_z(2 * t)
        >>> velocity.spatial_angular_velocity(R, R_dot)
        array([0., 0., 2.])
    """
    R = as_array(R, (3, 3), "R")
    R_dot = as_array(R_dot, (3, 3), "R_dot")
    return so3.vee(R_dot @ np.swapaxes(R, -1, -2), check=False)


def body_angular_velocity(R, R_dot) -> np.ndarray:
    """The body angular velocity ``omega^b_ab = (R^{-1} R_dot)^vee`` (MLS sec. 2.4.1).

    It is ``omega^s`` seen in the body's axes: ``omega^s = R omega^b``.

    Args:
        R: ``(..., 3, 3)`` rotations ``R_ab``.
        R_dot: ``(..., 3, 3)`` their time derivatives; broadcasts with ``R``.

    Returns:
        ``(..., 3)``.

    Example:
        >>> R, R_dot = so3.rot_x(0.3), 2 * so3.rot_x(0.3) @ so3.hat([1, 0, 0])  # omega^b = (2, 0, 0)
        >>> velocity.body_angular_velocity(R, R_dot)
        array([2., 0., 0.])
    """
    R = as_array(R, (3, 3), "R")
    R_dot = as_array(R_dot, (3, 3), "R_dot")
    return so3.vee(np.swapaxes(R, -1, -2) @ R_dot, check=False)


def spatial_velocity(g, g_dot) -> np.ndarray:
    """The spatial velocity ``V^s_ab = (g_dot g^{-1})^vee`` (MLS sec. 2.4.2).

    In components, ``v^s = -R_dot R^T p + p_dot`` (the velocity of the body point passing through the
    spatial origin) and ``omega^s = (R_dot R^T)^vee``.

    Args:
        g: ``(..., 4, 4)`` rigid motions ``g_ab``.
        g_dot: ``(..., 4, 4)`` their time derivatives; broadcasts with ``g``.

    Returns:
        ``(..., 6)`` twists ``(v^s, omega^s)``.

    Example:
        >>> xi = np.array([0, -1, 0, 0, 0, 1])  # rotating about z through (1, 0, 0) at 1 rad/s
        >>> g = se3.exp(xi, 0.4)
        >>> velocity.spatial_velocity(g, se3.hat(xi) @ g).round(12) + 0.0
        array([ 0., -1.,  0.,  0.,  0.,  1.])
    """
    g = as_array(g, (4, 4), "g")
    g_dot = as_array(g_dot, (4, 4), "g_dot")
    return se3.vee(g_dot @ se3.inverse(g, check=False), check=False)


def body_velocity(g, g_dot) -> np.ndarray:
    """The body velocity ``V^b_ab = (g^{-1} g_dot)^vee`` (MLS sec. 2.4.2).

    In components, ``v^b = R^T p_dot`` (the velocity of the body origin, in body axes) and
    ``omega^b = (R^T R_dot)^vee``.

    Args:
        g: ``(..., 4, 4)`` rigid motions ``g_ab``.
        g_dot: ``(..., 4, 4)`` their time derivatives; broadcasts with ``g``.

    Returns:
        ``(..., 6)`` twists ``(v^b, omega^b)``.

    Example:
        >>> g = se3.from_rotation_translation(so3.rot_z(0.4), [1, 2, 0])
        >>> g_dot = g @ se3.hat([1, 0, 0, 0, 0, 0])  # moving along its own x axis at 1 m/s
        >>> velocity.body_velocity(g, g_dot).round(12) + 0.0
        array([1., 0., 0., 0., 0., 0.])
    """
    g = as_array(g, (4, 4), "g")
    g_dot = as_array(g_dot, (4, 4), "g_dot")
    return se3.vee(se3.inverse(g, check=False) @ g_dot, check=False)


def body_to_spatial(V_b, g) -> np.ndarray:
    """Spatial from body velocity: ``V^s = Ad_g V^b`` (MLS sec. 2.4.2).

    Args:
        V_b: ``(..., 6)`` body velocities.
        g: ``(..., 4, 4)`` the rigid motions ``g_ab``; broadcasts with ``V_b``.

    Returns:
        ``(..., 6)`` spatial velocities.

    Example:
        >>> g = se3.from_rotation_translation(np.eye(3), [1, 0, 0])
        >>> velocity.body_to_spatial([0, 0, 0, 0, 0, 1], g)  # spinning in place at (1, 0, 0)
        array([ 0., -1.,  0.,  0.,  0.,  1.])
    """
    V_b = as_array(V_b, (6,), "V_b")
    return np.einsum("...ij,...j->...i", se3.adjoint(g), V_b)


def spatial_to_body(V_s, g) -> np.ndarray:
    """Body from spatial velocity: ``V^b = Ad_g^{-1} V^s`` (MLS sec. 2.4.2).

    Args:
        V_s: ``(..., 6)`` spatial velocities.
        g: ``(..., 4, 4)`` the rigid motions ``g_ab``; broadcasts with ``V_s``.

    Returns:
        ``(..., 6)`` body velocities.

    Example:
        >>> g = se3.from_rotation_translation(np.eye(3), [1, 0, 0])
        >>> velocity.spatial_to_body([0, -1, 0, 0, 0, 1], g)
        array([0., 0., 0., 0., 0., 1.])
    """
    V_s = as_array(V_s, (6,), "V_s")
    return np.einsum("...ij,...j->...i", se3.adjoint_inverse(g), V_s)


def screw_spatial_velocity(xi, theta_dot) -> np.ndarray:
    """Spatial velocity of a screw motion ``g_ab(theta) = e^{hat(xi) theta} g_ab(0)``: ``V^s = xi theta_dot``
    (MLS sec. 2.4.3), whatever ``theta``.

    Args:
        xi: ``(..., 6)`` the twist ``(v, omega)``.
        theta_dot: ``(...)`` the rate of ``theta``; broadcasts with ``xi``.

    Returns:
        ``(..., 6)``.

    Example:
        >>> velocity.screw_spatial_velocity([0, -1, 0, 0, 0, 1], 2.0)
        array([ 0., -2.,  0.,  0.,  0.,  2.])
    """
    xi = as_array(xi, (6,), "xi")
    theta_dot = np.asarray(theta_dot, dtype=np.float64)
    return xi * theta_dot[..., None]


def screw_body_velocity(xi, theta_dot, g0) -> np.ndarray:
    """Body velocity of a screw motion ``g_ab(theta) = e^{hat(xi) theta} g_ab(0)``:
    ``V^b = Ad_{g_ab(0)^{-1}} xi theta_dot`` (MLS sec. 2.4.3), whatever ``theta``.

    Args:
        xi: ``(..., 6)`` the twist ``(v, omega)``.
        theta_dot: ``(...)`` the rate of ``theta``.
        g0: ``(..., 4, 4)`` the initial configuration ``g_ab(0)``. All broadcast together.

    Returns:
        ``(..., 6)``.

    Example:
        >>> g0 = se3.from_rotation_translation(np.eye(3), [1, 0, 0])
        >>> velocity.screw_body_velocity([0, -1, 0, 0, 0, 1], 2.0, g0)  # the body spins about its own origin
        array([0., 0., 0., 0., 0., 2.])
    """
    return spatial_to_body(screw_spatial_velocity(xi, theta_dot), g0)


def compose_spatial_velocity(V_ab, V_bc, g_ab) -> np.ndarray:
    """Spatial velocity of a composed motion: ``V^s_ac = V^s_ab + Ad_{g_ab} V^s_bc`` (MLS sec. 2.4.4).

    Args:
        V_ab: ``(..., 6)`` spatial velocity of ``B`` relative to ``A``.
        V_bc: ``(..., 6)`` spatial velocity of ``C`` relative to ``B``.
        g_ab: ``(..., 4, 4)`` the current ``g_ab``. All broadcast together.

    Returns:
        ``(..., 6)``, ``V^s_ac``.

    Example:
        >>> g_ab = se3.from_rotation_translation(np.eye(3), [1, 0, 0])
        >>> velocity.compose_spatial_velocity([0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, 1], g_ab)
        array([ 0., -1.,  0.,  0.,  0.,  2.])
    """
    V_ab = as_array(V_ab, (6,), "V_ab")
    V_bc = as_array(V_bc, (6,), "V_bc")
    return V_ab + np.einsum("...ij,...j->...i", se3.adjoint(g_ab), V_bc)


def compose_body_velocity(V_ab, V_bc, g_bc) -> np.ndarray:
    """Body velocity of a composed motion: ``V^b_ac = Ad_{g_bc}^{-1} V^b_ab + V^b_bc`` (MLS sec. 2.4.4).

    Args:
        V_ab: ``(..., 6)`` body velocity of ``B`` relative to ``A``.
        V_bc: ``(..., 6)`` body velocity of ``C`` relative to ``B``.
        g_bc: ``(..., 4, 4)`` the current ``g_bc``. All broadcast together.

    Returns:
        ``(..., 6)``, ``V^b_ac``.

    Example:
        >>> g_bc = se3.from_rotation_translation(np.eye(3), [1, 0, 0])
        >>> velocity.compose_body_velocity([0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, 1], g_bc)
        array([0., 1., 0., 0., 0., 2.])
    """
    V_ab = as_array(V_ab, (6,), "V_ab")
    V_bc = as_array(V_bc, (6,), "V_bc")
    return np.einsum("...ij,...j->...i", se3.adjoint_inverse(g_bc), V_ab) + V_bc


def power(V, F) -> np.ndarray:
    """The infinitesimal work (power) of a wrench on a moving body, ``delta W = V^b_ab . F_b`` (MLS sec. 2.5.1).

    ``V = (v, omega)`` and ``F = (f, tau)`` must be in the same frame; the pairing is ``v . f + omega . tau``.

    Args:
        V: ``(..., 6)`` body velocity.
        F: ``(..., 6)`` wrench in the same frame; broadcasts with ``V``.

    Returns:
        ``(...)``.

    Example:
        >>> float(velocity.power([1, 0, 0, 0, 0, 2], [3, 0, 0, 0, 0, 0.5]))  # 1 m/s x 3 N + 2 rad/s x 0.5 N m
        4.0
    """
    V = as_array(V, (6,), "V")
    F = as_array(F, (6,), "F")
    return np.sum(V * F, axis=-1)


def transform_wrench(F, g) -> np.ndarray:
    """A wrench moved to another frame on the same body: ``F_c = Ad_{g_bc}^T F_b`` (MLS sec. 2.5.1).

    In components (MLS's block form), ``f_c = R_bc^T f_b`` and
    ``tau_c = -R_bc^T hat(p_bc) f_b + R_bc^T tau_b = R_bc^T (tau_b - p_bc x f_b)``. It keeps the power
    unchanged: ``V^b_ac . F_c = V^b_ab . F_b``.

    Args:
        F: ``(..., 6)`` wrenches ``F_b = (f_b, tau_b)`` at the origin of ``B``, in ``B``'s axes.
        g: ``(..., 4, 4)`` the motion ``g_bc`` of ``C`` relative to ``B``; broadcasts with ``F``.

    Returns:
        ``(..., 6)`` wrenches ``F_c = (f_c, tau_c)`` at the origin of ``C``, in ``C``'s axes.

    Example:
        >>> g_bc = se3.from_rotation_translation(np.eye(3), [1, 0, 0])
        >>> velocity.transform_wrench([0, 0, -10, 0, 0, 0], g_bc)  # 10 N down at B, seen from C 1 m along x
        array([  0.,   0., -10.,   0., -10.,   0.])
    """
    F = as_array(F, (6,), "F")
    g = as_array(g, (4, 4), "g")
    R, p = g[..., :3, :3], g[..., :3, 3]
    f, tau = F[..., :3], F[..., 3:]
    Rt = np.swapaxes(R, -1, -2)
    f_c = np.einsum("...ij,...j->...i", Rt, f)
    tau_c = np.einsum("...ij,...j->...i", Rt, tau - np.cross(p, f))
    return np.concatenate([f_c, tau_c], axis=-1)

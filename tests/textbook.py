"""Closed forms for the bundled textbook robots (MLS chapter 3), written out by hand as test oracles.

Nothing here imports ``screwcli``: every pose and Jacobian is spelled out with explicit sines and cosines,
the way Murray, Li & Sastry (MLS) write them, so a test that compares the project's product of exponentials
with these functions compares two independent derivations. The one exception is :func:`elbow_ik`, the
closed-form inverse kinematics of MLS sec. 3.3.2, which is built from ``screwcli.kinematics.subproblems`` as the book
builds it from the Paden-Kahan subproblems; its tests check every solution with :func:`elbow_fk`.
``tests/test_textbook_urdfs.py`` checks these closed forms against yourdfpy's transform graph of the URDF
files in ``robots/`` and against finite differences, so the URDFs, the closed forms and the project's code
are three separate witnesses.

Conventions (docs/conventions.md): twists are ``(v, omega)``, revolute ``xi = (-omega x q, omega)``,
prismatic ``xi = (v, 0)``; radians and metres; ``g_st(theta) = exp(xi_1 theta_1) ... exp(xi_n theta_n) g_st(0)``;
the spatial Jacobian's column i is ``Ad_{exp(xi_1 theta_1) ... exp(xi_{i-1} theta_{i-1})} xi_i``. Every
function is batched: configurations ``(..., n)`` give poses ``(..., 4, 4)`` and Jacobians ``(..., 6, n)``.

Dimensions, shared by all five robots (metres): ``L0 = 0.4`` (a height), ``L1 = 0.5``, ``L2 = 0.3`` (link lengths).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

L0 = 0.4
L1 = 0.5
L2 = 0.3


# ------------------------------------------------------------------------------------------------ helpers
def _cs(q: np.ndarray, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(cos q_i, sin q_i)`` for the joint numbered ``i`` from 1, as MLS writes c_i, s_i."""
    return np.cos(q[..., i - 1]), np.sin(q[..., i - 1])


def _matrix(rows) -> np.ndarray:
    """Stack nested lists of equally shaped arrays (or scalars) into an array ``(..., r, c)``."""
    arrays = np.broadcast_arrays(*[np.asarray(x, dtype=float) for row in rows for x in row])
    r, c = len(rows), len(rows[0])
    return np.stack(arrays, axis=-1).reshape(arrays[0].shape + (r, c))


def rot_x(a) -> np.ndarray:
    """``R_x(a) = exp(hat(x) a)``, MLS's elementary rotation, ``(...) -> (..., 3, 3)``."""
    c, s = np.cos(a), np.sin(a)
    return _matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a) -> np.ndarray:
    """``R_y(a) = exp(hat(y) a)``, ``(...) -> (..., 3, 3)``."""
    c, s = np.cos(a), np.sin(a)
    return _matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a) -> np.ndarray:
    """``R_z(a) = exp(hat(z) a)``, ``(...) -> (..., 3, 3)``."""
    c, s = np.cos(a), np.sin(a)
    return _matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Assemble ``[[R, p], [0, 1]]`` from ``(..., 3, 3)`` and ``(..., 3)``."""
    R, p = np.asarray(R, float), np.asarray(p, float)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    g = np.zeros(shape + (4, 4))
    g[..., :3, :3] = R
    g[..., :3, 3] = p
    g[..., 3, 3] = 1.0
    return g


def _vec(*xs) -> np.ndarray:
    """Stack equally shaped arrays (or scalars) as the last axis: ``(..., len(xs))``."""
    return np.stack(np.broadcast_arrays(*[np.asarray(x, dtype=float) for x in xs]), axis=-1)


def _revolute_column(omega: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``(-omega x q, omega)``: the twist of a revolute axis ``omega`` through ``q`` (both ``(..., 3)``)."""
    omega, q = np.broadcast_arrays(omega, q)
    return np.concatenate([-np.cross(omega, q), omega], axis=-1)


def _prismatic_column(v: np.ndarray) -> np.ndarray:
    """``(v, 0)``: the twist of a prismatic joint along ``v`` (``(..., 3)``)."""
    return np.concatenate([v, np.zeros_like(v)], axis=-1)


def _columns(*cols) -> np.ndarray:
    """Put twists ``(..., 6)`` side by side as a Jacobian ``(..., 6, n)``."""
    cols = np.broadcast_arrays(*cols)
    return np.stack(cols, axis=-1)


# --------------------------------------------------------------------------------------- SCARA (MLS Ex. 3.1)
SCARA_TWISTS = np.array(
    [
        [0, 0, 0, 0, 0, 1],
        [L1, 0, 0, 0, 0, 1],
        [L1 + L2, 0, 0, 0, 0, 1],
        [0, 0, 1, 0, 0, 0],
    ],
    dtype=float,
)
SCARA_HOME = pose(np.eye(3), [0, L1 + L2, L0])


def scara_fk(q) -> np.ndarray:
    """MLS Example 3.1: the SCARA's ``g_st(theta)``, ``(..., 4) -> (..., 4, 4)``."""
    q = np.asarray(q, float)
    c1, s1 = _cs(q, 1)
    c12, s12 = np.cos(q[..., 0] + q[..., 1]), np.sin(q[..., 0] + q[..., 1])
    t123 = q[..., 0] + q[..., 1] + q[..., 2]
    c123, s123 = np.cos(t123), np.sin(t123)
    return _matrix(
        [
            [c123, -s123, 0, -L1 * s1 - L2 * s12],
            [s123, c123, 0, L1 * c1 + L2 * c12],
            [0, 0, 1, L0 + q[..., 3]],
            [0, 0, 0, 1],
        ]
    )


def scara_spatial_jacobian(q) -> np.ndarray:
    """MLS section 3.4: the SCARA's spatial Jacobian, columns ``xi'_i`` by inspection, ``(..., 4) -> (..., 6, 4)``.

    ``xi'_1 = (0, 0, 0, 0, 0, 1)``, ``xi'_2 = (l1 c1, l1 s1, 0, 0, 0, 1)``,
    ``xi'_3 = (l1 c1 + l2 c12, l1 s1 + l2 s12, 0, 0, 0, 1)``, ``xi'_4 = (0, 0, 1, 0, 0, 0)``.
    """
    q = np.asarray(q, float)
    c1, s1 = _cs(q, 1)
    c12, s12 = np.cos(q[..., 0] + q[..., 1]), np.sin(q[..., 0] + q[..., 1])
    zero, one = np.zeros_like(c1), np.ones_like(c1)
    return _columns(
        _vec(zero, zero, zero, zero, zero, one),
        _vec(L1 * c1, L1 * s1, zero, zero, zero, one),
        _vec(L1 * c1 + L2 * c12, L1 * s1 + L2 * s12, zero, zero, zero, one),
        _vec(zero, zero, one, zero, zero, zero),
    )


# ------------------------------------------------------------------------------- elbow manipulator (MLS Ex. 3.2)
ELBOW_TWISTS = np.array(
    [
        [0, 0, 0, 0, 0, 1],
        [0, -L0, 0, -1, 0, 0],
        [0, -L0, L1, -1, 0, 0],
        [L1 + L2, 0, 0, 0, 0, 1],
        [0, -L0, L1 + L2, -1, 0, 0],
        [-L0, 0, 0, 0, 1, 0],
    ],
    dtype=float,
)
ELBOW_HOME = pose(np.eye(3), [0, L1 + L2, L0])


def _wrist_axes(c1, s1, ca, sa, c4, s4, c5, s5):
    """Axes 4, 5 and 6 of a z, -x, y wrist mounted after ``R_z(theta1) R_x(-a)`` (MLS Examples 3.2, 3.9).

    ``a`` is theta2 for the Stanford arm and theta2 + theta3 for the elbow manipulator.
    Returns ``(omega'_4, omega'_5, omega'_6)``, each ``(..., 3)``.
    """
    w4 = _vec(-s1 * sa, c1 * sa, ca)
    w5 = _vec(-c1 * c4 + s1 * ca * s4, -s1 * c4 - c1 * ca * s4, sa * s4)
    w6 = _vec(
        -c1 * s4 * c5 - s1 * (ca * c4 * c5 - sa * s5),
        -s1 * s4 * c5 + c1 * (ca * c4 * c5 - sa * s5),
        -sa * c4 * c5 - ca * s5,
    )
    return w4, w5, w6


def elbow_wrist_center(q) -> np.ndarray:
    """The elbow manipulator's wrist centre ``q_w(theta)``, ``(..., 6) -> (..., 3)``.

    ``q_w = (-s1 (l1 c2 + l2 c23), c1 (l1 c2 + l2 c23), l0 - l1 s2 - l2 s23)``: axes 2 and 3 point along -x,
    so a positive theta2 or theta3 lowers the arm.
    """
    q = np.asarray(q, float)
    c1, s1 = _cs(q, 1)
    c2, s2 = _cs(q, 2)
    c23, s23 = np.cos(q[..., 1] + q[..., 2]), np.sin(q[..., 1] + q[..., 2])
    reach = L1 * c2 + L2 * c23
    return _vec(-s1 * reach, c1 * reach, L0 - L1 * s2 - L2 * s23)


def elbow_fk(q) -> np.ndarray:
    """The elbow manipulator's ``g_st(theta)``, ``(..., 6) -> (..., 4, 4)``.

    The tool frame sits at the wrist centre, so the position is ``q_w(theta)`` and the orientation is the
    product of the joint rotations, ``R_z(t1) R_x(-t2 - t3) R_z(t4) R_x(-t5) R_y(t6)``.
    """
    q = np.asarray(q, float)
    R = rot_z(q[..., 0]) @ rot_x(-(q[..., 1] + q[..., 2])) @ rot_z(q[..., 3]) @ rot_x(-q[..., 4]) @ rot_y(q[..., 5])
    return pose(R, elbow_wrist_center(q))


def _about(R: np.ndarray, r) -> np.ndarray:
    """The rotation ``R`` about an axis through the point ``r``: ``[[R, (I - R) r], [0, 1]]``."""
    r = np.asarray(r, float)
    return pose(R, r - np.einsum("...ij,j->...i", R, r))


ELBOW_WRIST = np.array([0.0, L1 + L2, L0])  # q_w, on axes 4, 5 and 6
ELBOW_SHOULDER = np.array([0.0, 0.0, L0])  # q_b, where axes 1 and 2 meet


def elbow_joint_motions(q) -> list[np.ndarray]:
    """``exp(xi_i theta_i)`` of the elbow manipulator's six joints, each ``(..., 4, 4)``, written out."""
    q = np.asarray(q, float)
    t = [q[..., i] for i in range(6)]
    return [
        _about(rot_z(t[0]), [0, 0, 0]),
        _about(rot_x(-t[1]), ELBOW_SHOULDER),
        _about(rot_x(-t[2]), [0, L1, L0]),
        _about(rot_z(t[3]), ELBOW_WRIST),
        _about(rot_x(-t[4]), ELBOW_WRIST),
        _about(rot_y(t[5]), ELBOW_WRIST),
    ]


def _apply(g: np.ndarray, x) -> np.ndarray:
    return np.einsum("...ij,...j->...i", g[..., :3, :3], np.asarray(x, float)) + g[..., :3, 3]


def _motion(i: int, theta) -> np.ndarray:
    """``exp(xi_i theta)`` for the elbow's joint ``i`` (from 1), batched over ``theta``."""
    theta = np.asarray(theta, float)
    q = np.zeros(theta.shape + (6,))
    q[..., i - 1] = theta
    return elbow_joint_motions(q)[i - 1]


def elbow_ik(g) -> tuple[np.ndarray, np.ndarray]:
    """The elbow manipulator's inverse kinematics in closed form, MLS sec. 3.3.2: all 8 solutions.

    With ``g_1 = g_d g_st(0)^-1 = exp(xi_1 t1) ... exp(xi_6 t6)``:

    1. ``theta3`` by subproblem 3: the wrist centre ``q_w`` stays at distance ``|g_1 q_w - q_b|`` from the
       shoulder ``q_b`` (fixed by axes 1 and 2), so ``|exp(xi_3 t3) q_w - q_b| = |g_1 q_w - q_b|``;
    2. ``theta1, theta2`` by subproblem 2: ``exp(xi_1 t1) exp(xi_2 t2) (exp(xi_3 t3) q_w) = g_1 q_w``;
    3. ``theta4, theta5`` by subproblem 2 on a point ``p`` of axis 6 (off axes 4 and 5), with
       ``g_2 = exp(-xi_3 t3) exp(-xi_2 t2) exp(-xi_1 t1) g_1``: ``exp(xi_4 t4) exp(xi_5 t5) p = g_2 p``;
    4. ``theta6`` by subproblem 1 on a point off axis 6.

    Two choices in steps 1, 2 and 3 give up to 8 solutions; joint limits are not applied.

    Args:
        g: ``(..., 4, 4)`` target poses of the tool.

    Returns:
        ``(q, valid)``: ``(..., 8, 6)`` joint angles in ``(-pi, pi]`` and ``(..., 8)`` whether each solution
        exists.
    """
    from screwcli.kinematics.subproblems import subproblem1, subproblem2, subproblem3

    xi = ELBOW_TWISTS
    g = np.asarray(g, float)
    g1 = g @ np.linalg.inv(ELBOW_HOME)
    target_w = _apply(g1, ELBOW_WRIST)  # (..., 3)
    delta = np.linalg.norm(target_w - ELBOW_SHOULDER, axis=-1)
    s3 = subproblem3(xi[2], ELBOW_WRIST, ELBOW_SHOULDER, delta)  # (..., 2)
    t3 = s3.theta
    moved_w = _apply(_motion(3, t3), ELBOW_WRIST)  # (..., 2, 3)
    s2 = subproblem2(xi[0], xi[1], moved_w, target_w[..., None, :])  # (..., 2, 2)
    t3 = np.broadcast_to(t3[..., None], s2.theta1.shape)
    t1, t2 = s2.theta1, s2.theta2
    ok = s3.valid[..., None] & s2.valid  # (..., 2, 2)
    flat = g.shape[:-2] + (4,)
    t1, t2, t3, ok = (x.reshape(flat) for x in (t1, t2, t3, ok))
    inv = np.linalg.inv
    g2 = inv(_motion(3, t3)) @ inv(_motion(2, t2)) @ inv(_motion(1, t1)) @ g1[..., None, :, :]  # (..., 4, 4, 4)
    p6 = ELBOW_WRIST + np.array([0.0, 1.0, 0.0])  # on axis 6, off axes 4 and 5
    s45 = subproblem2(xi[3], xi[4], p6, _apply(g2, p6))  # (..., 4, 2)
    t4, t5 = s45.theta1, s45.theta2
    ok = ok[..., None] & s45.valid
    p_off = ELBOW_WRIST + np.array([0.0, 0.0, 1.0])  # off axis 6
    g3 = inv(_motion(5, t5)) @ inv(_motion(4, t4)) @ g2[..., None, :, :]  # (..., 4, 2, 4, 4)
    s6 = subproblem1(xi[5], p_off, _apply(g3, p_off))
    ok = ok & s6.valid
    flat = g.shape[:-2] + (8,)
    rep = [np.broadcast_to(x[..., None], t4.shape).reshape(flat) for x in (t1, t2, t3)]
    q = np.stack([*rep, t4.reshape(flat), t5.reshape(flat), s6.theta.reshape(flat)], axis=-1)
    return q, ok.reshape(flat)


def elbow_spatial_jacobian(q) -> np.ndarray:
    """The elbow manipulator's spatial Jacobian by inspection (MLS section 3.4), ``(..., 6) -> (..., 6, 6)``.

    Column i is ``(-omega'_i x q'_i, omega'_i)`` with the current axis ``omega'_i`` and a current point on it:
    axes 2 and 3 are ``(-c1, -s1, 0)`` through ``(0, 0, l0)`` and the elbow
    ``(-l1 s1 c2, l1 c1 c2, l0 - l1 s2)``; the wrist axes pass through ``q_w(theta)``.
    """
    q = np.asarray(q, float)
    c1, s1 = _cs(q, 1)
    c2, s2 = _cs(q, 2)
    c4, s4 = _cs(q, 4)
    c5, s5 = _cs(q, 5)
    c23, s23 = np.cos(q[..., 1] + q[..., 2]), np.sin(q[..., 1] + q[..., 2])
    zero = np.zeros_like(c1)
    w1 = _vec(zero, zero, zero + 1)
    w2 = _vec(-c1, -s1, zero)
    shoulder = _vec(zero, zero, zero + L0)
    elbow = _vec(-L1 * s1 * c2, L1 * c1 * c2, L0 - L1 * s2)
    wrist = elbow_wrist_center(q)
    w4, w5, w6 = _wrist_axes(c1, s1, c23, s23, c4, s4, c5, s5)
    return _columns(
        _revolute_column(w1, np.zeros_like(shoulder)),
        _revolute_column(w2, shoulder),
        _revolute_column(w2, elbow),
        _revolute_column(w4, wrist),
        _revolute_column(w5, wrist),
        _revolute_column(w6, wrist),
    )


# ------------------------------------------------------------------------------------ Stanford arm (MLS Ex. 3.9)
STANFORD_TWISTS = np.array(
    [
        [0, 0, 0, 0, 0, 1],
        [0, -L0, 0, -1, 0, 0],
        [0, 1, 0, 0, 0, 0],
        [L1, 0, 0, 0, 0, 1],
        [0, -L0, L1, -1, 0, 0],
        [-L0, 0, 0, 0, 1, 0],
    ],
    dtype=float,
)
STANFORD_HOME = pose(np.eye(3), [0, L1, L0])


def stanford_boom(q) -> np.ndarray:
    """The Stanford arm's boom direction ``v'_3 = (-s1 c2, c1 c2, -s2)``, ``(..., 6) -> (..., 3)``."""
    q = np.asarray(q, float)
    c1, s1 = _cs(q, 1)
    c2, s2 = _cs(q, 2)
    return _vec(-s1 * c2, c1 * c2, -s2)


def stanford_wrist_center(q) -> np.ndarray:
    """The Stanford arm's wrist centre ``q_w = (0, 0, l0) + (l1 + theta3) v'_3``, ``(..., 6) -> (..., 3)``."""
    q = np.asarray(q, float)
    return _vec(0, 0, L0) + (L1 + q[..., 2])[..., None] * stanford_boom(q)


def stanford_fk(q) -> np.ndarray:
    """The Stanford arm's ``g_st(theta)``, ``(..., 6) -> (..., 4, 4)``.

    The tool frame sits at the wrist centre: position ``q_w(theta)``, orientation
    ``R_z(t1) R_x(-t2) R_z(t4) R_x(-t5) R_y(t6)`` (the prismatic joint does not rotate).
    """
    q = np.asarray(q, float)
    R = rot_z(q[..., 0]) @ rot_x(-q[..., 1]) @ rot_z(q[..., 3]) @ rot_x(-q[..., 4]) @ rot_y(q[..., 5])
    return pose(R, stanford_wrist_center(q))


def stanford_spatial_jacobian(q) -> np.ndarray:
    """MLS Example 3.9: the Stanford arm's spatial Jacobian by inspection, ``(..., 6) -> (..., 6, 6)``.

    ``xi'_1 = (0, 0, 0, 0, 0, 1)``, ``xi'_2 = (l0 s1, -l0 c1, 0, -c1, -s1, 0)``,
    ``xi'_3 = (-s1 c2, c1 c2, -s2, 0, 0, 0)``, and the wrist columns ``(-omega'_i x q_w, omega'_i)``.
    """
    q = np.asarray(q, float)
    c1, s1 = _cs(q, 1)
    c2, s2 = _cs(q, 2)
    c4, s4 = _cs(q, 4)
    c5, s5 = _cs(q, 5)
    zero, one = np.zeros_like(c1), np.ones_like(c1)
    wrist = stanford_wrist_center(q)
    w4, w5, w6 = _wrist_axes(c1, s1, c2, s2, c4, s4, c5, s5)
    return _columns(
        _vec(zero, zero, zero, zero, zero, one),
        _vec(L0 * s1, -L0 * c1, zero, -c1, -s1, zero),
        _prismatic_column(stanford_boom(q)),
        _revolute_column(w4, wrist),
        _revolute_column(w5, wrist),
        _revolute_column(w6, wrist),
    )


# --------------------------------------------------------------------------------------------- planar 2R
PLANAR_2R_TWISTS = np.array([[0, 0, 0, 0, 0, 1], [0, -L1, 0, 0, 0, 1]], dtype=float)
PLANAR_2R_HOME = pose(np.eye(3), [L1 + L2, 0, 0])


def planar_2r_fk(q) -> np.ndarray:
    """The planar 2R arm's ``g_st(theta)``, ``(..., 2) -> (..., 4, 4)``."""
    q = np.asarray(q, float)
    c1, s1 = _cs(q, 1)
    c12, s12 = np.cos(q[..., 0] + q[..., 1]), np.sin(q[..., 0] + q[..., 1])
    return _matrix(
        [
            [c12, -s12, 0, L1 * c1 + L2 * c12],
            [s12, c12, 0, L1 * s1 + L2 * s12],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
        ]
    )


def planar_2r_spatial_jacobian(q) -> np.ndarray:
    """The planar 2R arm's spatial Jacobian: ``xi'_2 = (l1 s1, -l1 c1, 0, 0, 0, 1)``, ``(..., 2) -> (..., 6, 2)``."""
    q = np.asarray(q, float)
    c1, s1 = _cs(q, 1)
    zero, one = np.zeros_like(c1), np.ones_like(c1)
    return _columns(
        _vec(zero, zero, zero, zero, zero, one),
        _vec(L1 * s1, -L1 * c1, zero, zero, zero, one),
    )


# ------------------------------------------------------------------------------------ two collinear joints
COLLINEAR_2R_TWISTS = np.array([[0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, 1]], dtype=float)
COLLINEAR_2R_HOME = pose(np.eye(3), [L1, 0, L0])


def collinear_2r_fk(q) -> np.ndarray:
    """``g_st(theta)`` of the two collinear joints: only ``theta1 + theta2`` matters, ``(..., 2) -> (..., 4, 4)``."""
    q = np.asarray(q, float)
    t = q[..., 0] + q[..., 1]
    c, s = np.cos(t), np.sin(t)
    return _matrix([[c, -s, 0, L1 * c], [s, c, 0, L1 * s], [0, 0, 1, L0], [0, 0, 0, 1]])


def collinear_2r_spatial_jacobian(q) -> np.ndarray:
    """Both columns are ``(0, 0, 0, 0, 0, 1)`` in every configuration: rank 1, ``(..., 2) -> (..., 6, 2)``."""
    q = np.asarray(q, float)
    column = np.broadcast_to(np.array([0, 0, 0, 0, 0, 1.0]), q.shape[:-1] + (6,))
    return _columns(column, column)


# ------------------------------------------------------------------------------------------------ the table
@dataclass(frozen=True)
class Textbook:
    """One bundled textbook robot: where its URDF is, and its closed forms.

    Attributes:
        name: its name in ``robots/robots.toml``.
        urdf: the file name inside ``robots/``.
        base, tip: the chain's end links.
        joints: the chain's variables, base to tip.
        kinds: ``"revolute"`` or ``"prismatic"``, one per joint.
        twists: the unit twists at home in the base frame, ``(n, 6)``, ``(v, omega)``.
        home: ``g_st(0)``, ``(4, 4)``.
        fk: ``(..., n) -> (..., 4, 4)``.
        spatial_jacobian: ``(..., n) -> (..., 6, n)``.
        lower, upper: the joint limits written in the URDF, ``(n,)``.
        singular: configurations the book calls singular, as ``(q, case, joints)`` with ``case`` one of the
            CONVENTIONS names, the joints that form it, and the rank the spatial Jacobian drops to there.
    """

    name: str
    urdf: str
    base: str
    tip: str
    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    twists: np.ndarray
    home: np.ndarray
    fk: Callable[[np.ndarray], np.ndarray]
    spatial_jacobian: Callable[[np.ndarray], np.ndarray]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    singular: tuple[tuple[tuple[float, ...], str, tuple[str, ...], int], ...] = ()

    @property
    def n(self) -> int:
        """The number of joint variables."""
        return len(self.joints)


PI = 3.14159265
ROBOTS: dict[str, Textbook] = {
    t.name: t
    for t in (
        Textbook(
            name="scara",
            urdf="scara.urdf",
            base="base_link",
            tip="tool",
            joints=("shoulder", "elbow", "wrist", "lift"),
            kinds=("revolute", "revolute", "revolute", "prismatic"),
            twists=SCARA_TWISTS,
            home=SCARA_HOME,
            fk=scara_fk,
            spatial_jacobian=scara_spatial_jacobian,
            lower=(-2.618, -2.618, -PI, -0.3),
            upper=(2.618, 2.618, PI, 0.0),
            # Arm stretched out: the three z axes lie in one plane.
            singular=(((0.3, 0.0, -0.7, -0.1), "parallel_coplanar_revolute", ("shoulder", "elbow", "wrist"), 3),),
        ),
        Textbook(
            name="elbow",
            urdf="elbow.urdf",
            base="base_link",
            tip="tool",
            joints=("waist", "shoulder", "elbow", "wrist1", "wrist2", "wrist3"),
            kinds=("revolute",) * 6,
            twists=ELBOW_TWISTS,
            home=ELBOW_HOME,
            fk=elbow_fk,
            spatial_jacobian=elbow_spatial_jacobian,
            lower=(-PI, -PI, -2.618, -PI, -2.618, -PI),
            upper=(PI, PI, 2.618, PI, 2.618, PI),
            singular=(
                # Home: axes 2, 3 and 5 are parallel (-x) and all lie in the plane z = l0.
                ((0.0, 0.0, 0.0, 0.0, 0.0, 0.0), "parallel_coplanar_revolute", ("shoulder", "elbow", "wrist2"), 5),
                # theta5 = pi/2 turns axis 6 onto axis 4 (both through the wrist centre).
                ((0.3, -0.4, 0.9, 0.2, np.pi / 2, 0.5), "collinear_revolute", ("wrist1", "wrist3"), 5),
            ),
        ),
        Textbook(
            name="stanford",
            urdf="stanford.urdf",
            base="base_link",
            tip="tool",
            joints=("waist", "shoulder", "boom", "wrist1", "wrist2", "wrist3"),
            kinds=("revolute", "revolute", "prismatic", "revolute", "revolute", "revolute"),
            twists=STANFORD_TWISTS,
            home=STANFORD_HOME,
            fk=stanford_fk,
            spatial_jacobian=stanford_spatial_jacobian,
            lower=(-PI, -1.5708, -0.3, -PI, -2.618, -PI),
            upper=(PI, 1.5708, 0.5, PI, 2.618, PI),
            singular=(((0.3, -0.4, 0.1, 0.2, np.pi / 2, 0.5), "collinear_revolute", ("wrist1", "wrist3"), 5),),
        ),
        Textbook(
            name="planar_2r",
            urdf="planar_2r.urdf",
            base="base_link",
            tip="tool",
            joints=("shoulder", "elbow"),
            kinds=("revolute", "revolute"),
            twists=PLANAR_2R_TWISTS,
            home=PLANAR_2R_HOME,
            fk=planar_2r_fk,
            spatial_jacobian=planar_2r_spatial_jacobian,
            lower=(-PI, -PI),
            upper=(PI, PI),
        ),
        Textbook(
            name="collinear_2r",
            urdf="collinear_2r.urdf",
            base="base_link",
            tip="tool",
            joints=("joint1", "joint2"),
            kinds=("revolute", "revolute"),
            twists=COLLINEAR_2R_TWISTS,
            home=COLLINEAR_2R_HOME,
            fk=collinear_2r_fk,
            spatial_jacobian=collinear_2r_spatial_jacobian,
            lower=(-PI, -PI),
            upper=(PI, PI),
            singular=(((0.7, -1.9), "collinear_revolute", ("joint1", "joint2"), 1),),
        ),
    )
}

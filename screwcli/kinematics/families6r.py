"""More 6R families in closed form: those of IK-Geo's subproblems 5 and 6, and the others EAIK solves.

:func:`screwcli.kinematics.analytic.decompose` tries these after its own families, as EAIK solves them
(Ostermeier, Kuelz & Althoff; IK-Geo's decompositions, Elias & Wen), each also reversed (read from the tool):

- **spherical wrist, axes 1 and 2 parallel** (4, 5, 6 meet; 1 || 2): the wrist centre's height along axis 1
  depends on ``theta_3`` alone (subproblem 4), its distance from axis 1 on ``theta_2`` then (subproblem 3),
  ``theta_1`` is subproblem 1; the wrist as for the other spherical wrists. Up to 8 solutions.
- **three parallel axes 1, 2, 3, axes 5 and 6 meeting**: the point where 5 and 6 meet has a height along the
  parallel axes set by ``theta_4`` alone (subproblem 4); the direction of the parallel axes, carried through
  the wrist, gives ``theta_6`` (subproblem 4 on a direction), ``theta_5`` (1) and ``theta_1 + theta_2 +
  theta_3`` (1); the planar 2R left is subproblem 3 and 1. Up to 8 solutions.
- **three parallel axes 2, 3, 4, axes 5 and 6 not meeting**: a point of axis 6 and axis 6's direction both keep
  their height along the parallel axes through joints 2-4, which gives two equations in ``(theta_1, theta_5)``:
  subproblem 6 (four circles, up to 4); then ``theta_2 + theta_3 + theta_4`` and ``theta_6`` (subproblem 1) and
  the planar 3R (3 and 1). Up to 8 solutions.
- **spherical wrist, a general 3R position** (4, 5, 6 meet; no pair of axes 1-3 parallel or meeting):
  ``exp(-xi_1 theta_1) y = exp(xi_2 theta_2) exp(xi_3 theta_3) c`` is subproblem 5 (three circles, up to 4);
  the wrist as for the others. Up to 8 solutions.

The four roots of subproblems 5 and 6 have no sign to name them by: they are labelled ``root1`` .. ``root4`` in
the order of ``theta_1`` measured from the direction of the target point about axis 1 (so that a turn of the
target about axis 1 keeps every label); a slot without a solution keeps the angle the quartic gives it (see
:func:`subproblems._unit_pair`), so it holds its place in that order. A root keeps its label along a path until
it passes that cut (half a turn from the target's direction), meets another root (where two branches merge) or
a pair of the quartic's roots off the unit circle passes it.

Arrays only. :mod:`screwcli.kinematics.analytic` calls :func:`classify` after its own families, handing it the
tools to check and snap axes (its ``_Test`` and snapping functions: this module does not import it), and looks
the solvers up in :data:`SOLVERS`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..lie import se3
from .subproblems import TOL as SUB_TOL
from .subproblems import (
    _angle,
    _rotate,
    _subproblem1,
    _subproblem2,
    _subproblem3,
    _subproblem4,
    _subproblem5,
    _subproblem6,
    wrap_angle,
)

__all__ = ["POSITIONS", "SOLVERS", "Found", "classify"]


def _sign_labels(names) -> tuple[str, ...]:
    """Branch ``k``'s label: the sign choice of each subproblem, bit ``len - 1 - i`` of ``k`` for name ``i`` (as
    analytic's own families)."""
    n = len(names)
    return tuple(" ".join(f"{names[i]}{'-' if (k >> (n - 1 - i)) & 1 else '+'}" for i in range(n))
                 for k in range(2 ** n))


def _root_labels(names) -> tuple[str, ...]:
    return tuple(f"root{i + 1} {s}" for i in range(4) for s in _sign_labels(names))


class Found(NamedTuple):
    """A family that fits: its ``kind`` (a key of :data:`SOLVERS`), ``name``, one-line ``summary``, the
    ``joints`` (1-based) whose axes meet or are parallel, the ``test`` that passed (how far off: its
    ``worst_angle``, ``worst_distance``), the snapped ``ideal`` lines, the ``branch`` labels (8)."""

    kind: str
    name: str
    summary: str
    joints: tuple[int, ...]
    reversed: bool
    test: Any
    ideal: Any
    branch: tuple[str, ...]


def classify(readings, make_test, snap_parallel, snap_meet) -> Found | None:
    """The first family below that fits, or None.

    Args:
        readings: ``((lines, reversed), ...)``, the chain forward and reversed; ``lines`` has ``w``, ``r`` (6, 3)
            and ``home`` and is rebuilt as ``type(lines)(w, r, home)``.
        make_test: ``(lines, reversed) ->`` an object with ``meet(*idx)`` and ``parallel(*idx)`` (0-based joints
            of the reading; true within the tolerance) and ``worst_angle``, ``worst_distance``.
        snap_parallel, snap_meet: ``(w, idx)``, ``(w, r, idx)``: make those axes exactly parallel, or meet.

    The families that need only subproblems 1-4 are tried in both readings first, then subproblem 6's, then
    subproblem 5's.
    """
    for family in (_wrist_12, _parallel_123, _parallel_234, _wrist_general):
        for lines, rev in readings:
            found = family(lines, make_test(lines, rev), snap_parallel, snap_meet, rev)
            if found is not None:
                return found
    return None


def _numbering(rev):
    def label(i):
        return 6 - i if rev else i + 1

    def span(a, b):
        lo, hi = sorted((label(a), label(b)))
        return f"{lo}-{hi}"

    def pair(a, b):
        lo, hi = sorted((label(a), label(b)))
        return f"{lo} and {hi}"

    return label, span, pair


def _wrist_name(rev):
    return "spherical shoulder" if rev else "spherical wrist"


def _wrist_12(lines, t, snap_parallel, snap_meet, rev):
    if not (t.meet(3, 4, 5) and t.parallel(0, 1)):
        return None
    label, span, pair = _numbering(rev)
    w, r = lines.w.copy(), lines.r.copy()
    snap_parallel(w, [0, 1])
    snap_meet(w, r, (3, 4, 5))
    name = _wrist_name(rev)
    summary = f"6R, {name} (joints {span(3, 5)}), axes {pair(0, 1)} parallel, closed-form IK: up to 8 solutions"
    joints = tuple(sorted({label(i) for i in (0, 1, 3, 4, 5)}))
    return Found("wrist-first-parallel", name, summary, joints, rev, t, type(lines)(w, r, lines.home),
                 _sign_labels(("elbow", "shoulder", "wrist")))


def _parallel_123(lines, t, snap_parallel, snap_meet, rev):
    if not (t.parallel(0, 1, 2) and t.meet(4, 5)):
        return None
    label, span, pair = _numbering(rev)
    w, r = lines.w.copy(), lines.r.copy()
    snap_parallel(w, [0, 1, 2])
    snap_meet(w, r, (4, 5))
    summary = (f"6R, three parallel axes (joints {span(0, 2)}), axes {pair(4, 5)} meeting, "
               "closed-form IK: up to 8 solutions")
    joints = tuple(sorted({label(i) for i in (0, 1, 2, 4, 5)}))
    return Found("parallel-first-three", "three parallel axes", summary, joints, rev, t,
                 type(lines)(w, r, lines.home), _sign_labels(("wrist", "flip", "elbow")))


def _parallel_234(lines, t, snap_parallel, snap_meet, rev):
    if not t.parallel(1, 2, 3):
        return None
    label, span, _ = _numbering(rev)
    w, r = lines.w.copy(), lines.r.copy()
    snap_parallel(w, [1, 2, 3])
    summary = f"6R, three parallel axes (joints {span(1, 3)}), closed-form IK (subproblem 6): up to 8 solutions"
    joints = tuple(sorted({label(i) for i in (1, 2, 3)}))
    return Found("parallel-four-circles", "three parallel axes", summary, joints, rev, t,
                 type(lines)(w, r, lines.home), _root_labels(("elbow",)))


def _wrist_general(lines, t, snap_parallel, snap_meet, rev):
    if not t.meet(3, 4, 5):
        return None
    label, span, _ = _numbering(rev)
    w, r = lines.w.copy(), lines.r.copy()
    snap_meet(w, r, (3, 4, 5))
    name = _wrist_name(rev)
    summary = (f"6R, {name} (joints {span(3, 5)}), a general 3R position (subproblem 5), "
               "closed-form IK: up to 8 solutions")
    joints = tuple(sorted({label(i) for i in (3, 4, 5)}))
    return Found("wrist-three-circles", name, summary, joints, rev, t, type(lines)(w, r, lines.home),
                 _root_labels(("wrist",)))


# ---------------------------------------------------------------------------------------------- geometry
def _apply(g, x):
    return np.einsum("...ij,...j->...i", g[..., :3, :3], x) + g[..., :3, 3]


def _turn(w, r, theta, x):
    """``exp(xi theta) x`` for the axis ``(omega, r)``."""
    return r + _rotate(w, theta, x - r)


def _rot(w, theta):
    """``(..., 3, 3)`` rotations about ``omega`` by ``theta``: the turned basis vectors as columns."""
    return np.swapaxes(_rotate(w, np.asarray(theta)[..., None], np.eye(3)), -1, -2)


def _perpendicular(w) -> np.ndarray:
    a = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    c = np.cross(w, a)
    return c / np.linalg.norm(c)


# ---------------------------------------------------------------------------------------------- the closed forms
def _wrist(w, th123, T, g0):
    """``theta (N, 2 P, 6)``: each position solution ``th123 (N, P, 3)`` with both wrist solutions (subproblems 2
    and 1 for ``R_4 R_5 R_6 = (R_1 R_2 R_3)^T R_d``)."""
    N, P = th123.shape[:2]
    th = np.zeros((N, P, 2, 6))
    th[..., :3] = th123[:, :, None, :]
    R123 = _rot(w[0], th123[..., 0]) @ _rot(w[1], th123[..., 1]) @ _rot(w[2], th123[..., 2])  # (N, P, 3, 3)
    M = np.swapaxes(R123, -1, -2) @ (T[:, None, :3, :3] @ g0[:3, :3].T)
    s2 = _subproblem2(w[3], w[4], w[5], np.einsum("...ij,j->...i", M, w[5]), SUB_TOL)  # (N, P, 2)
    th[..., 3], th[..., 4] = s2.theta1, s2.theta2
    v = _perpendicular(w[5])
    R45 = _rot(w[3], s2.theta1) @ _rot(w[4], s2.theta2)
    target = np.einsum("...ji,...jk,k->...i", R45, M[:, :, None], v)  # R5^T R4^T M v
    th[..., 5] = _subproblem1(w[5], v, target, SUB_TOL).theta
    return th.reshape(N, 2 * P, 6)


def _by_root(t1, w1, r1, y):
    """The order of the four roots ``(N, 4)``: ``theta_1`` from the direction of ``y`` about axis 1."""
    ref = _angle(w1, np.broadcast_to(_perpendicular(w1), y.shape), y - r1)  # (N,)
    return np.argsort(wrap_angle(t1 - ref[:, None]), axis=-1)


def _wrist_first_parallel(d, T):
    """Spherical wrist with axes 1 and 2 parallel: ``theta (N, 8, 6)``."""
    return _wrist(d.ideal.w, _position_first_parallel(d, T), T, d.ideal.home)


def _position_first_parallel(d, T):
    """``theta_1..3 (N, 4, 3)`` that put the wrist centre where ``T`` puts it, axes 1 and 2 parallel."""
    w, r, g0 = d.ideal.w, d.ideal.r, d.ideal.home
    N = len(T)
    h = w[0]
    c = r[3]
    y = _apply(T @ se3.inverse(g0), c)  # = exp(xi1 t1) exp(xi2 t2) exp(xi3 t3) c
    t3 = _subproblem4(w[2], r[2], h, np.broadcast_to(c - r[2], (N, 3)), y @ h, SUB_TOL).theta  # (N, 2)
    c3 = _turn(w[2], r[2], t3, c)  # (N, 2, 3)
    delta = np.broadcast_to(np.linalg.norm(y - r[0], axis=-1)[:, None], (N, 2))
    t2 = _subproblem3(w[1], c3 - r[1], r[0] - r[1], delta, SUB_TOL).theta  # (N, 2, 2)
    c23 = _turn(w[1], r[1], t2, c3[:, :, None, :])  # (N, 2, 2, 3)
    t1 = _angle(h, c23 - r[0], y[:, None, None, :] - r[0])
    return np.stack([t1, t2, np.broadcast_to(t3[:, :, None], t2.shape)], -1).reshape(N, 4, 3)


def _parallel_first_three(d, T):
    """Axes 1, 2, 3 parallel, 5 and 6 meeting: ``theta (N, 8, 6)``."""
    w, r, g0 = d.ideal.w, d.ideal.r, d.ideal.home
    N = len(T)
    h = w[0]
    x = r[4]  # where axes 5 and 6 meet
    y = _apply(T @ se3.inverse(g0), x)  # = e1 e2 e3 e4 x
    t4 = _subproblem4(w[3], r[3], h, np.broadcast_to(x - r[3], (N, 3)), y @ h, SUB_TOL).theta  # (N, 2)
    R = T[:, :3, :3] @ g0[:3, :3].T  # R1 .. R6
    Rth = np.einsum("nji,j->ni", R, h)  # R^T h = R6^T R5^T R4^T h
    R4 = _rot(w[3], t4)  # (N, 2, 3, 3)
    R4th = np.einsum("...ji,j->...i", R4, h)  # R4^T h, (N, 2, 3)
    # w5 . R6 (R^T h) = w5 . R4^T h: subproblem 4 on the direction R^T h about axis 6
    t6 = _subproblem4(w[5], np.zeros(3), w[4], np.broadcast_to(Rth[:, None, :], (N, 2, 3)), R4th @ w[4],
                      SUB_TOL).theta  # (N, 2, 2)
    R6 = _rot(w[5], t6)
    v6 = np.einsum("...ij,...j->...i", R6, Rth[:, None, None, :])  # R6 R^T h
    t5 = _subproblem1(w[4], v6, np.broadcast_to(R4th[:, :, None, :], v6.shape), SUB_TOL).theta  # R5 v6 = R4^T h
    R5 = _rot(w[4], t5)
    B = R[:, None, None] @ np.swapaxes(R6, -1, -2) @ np.swapaxes(R5, -1, -2) @ np.swapaxes(R4, -1, -2)[:, :, None]
    v = _perpendicular(h)
    t123 = _angle(h, np.broadcast_to(v, B.shape[:-1]), B @ v)  # (N, 2, 2)
    x4 = _turn(w[3], r[3], t4, x)  # (N, 2, 3)
    z = y[:, None, None, :] - _rotate(h, t123, x4[:, :, None, :] - r[2])  # e1 e2 r3, (N, 2, 2, 3)
    t2 = _subproblem3(w[1], r[2] - r[1], r[0] - r[1], np.linalg.norm(z - r[0], axis=-1), SUB_TOL).theta
    e2r3 = _turn(w[1], r[1], t2, r[2])  # (N, 2, 2, 2, 3)
    t1 = _angle(h, e2r3 - r[0], z[..., None, :] - r[0])
    th = np.zeros((N, 2, 2, 2, 6))
    th[..., 0], th[..., 1], th[..., 2] = t1, t2, t123[..., None] - t1 - t2
    th[..., 3] = t4[:, :, None, None]
    th[..., 4], th[..., 5] = t5[..., None], t6[..., None]
    return th.reshape(N, 8, 6)


def _parallel_four_circles(d, T):
    """Axes 2, 3, 4 parallel, 5 and 6 not meeting (subproblem 6): ``theta (N, 8, 6)``."""
    w, r, g0 = d.ideal.w, d.ideal.r, d.ideal.home
    N = len(T)
    h = w[1]
    x = r[5]  # a point of axis 6
    y = _apply(T @ se3.inverse(g0), x)  # = e1 .. e5 x
    R = T[:, :3, :3] @ g0[:3, :3].T
    Rw6 = R @ w[5]  # (N, 3)
    # h^T exp(-xi1 t1) y = h^T exp(xi5 t5) x  and  h^T R1^T R w6 = h^T R5 w6  (joints 2-4 keep heights along h)
    H = np.broadcast_to(h, (4, 3))
    K = np.stack([w[0], w[4], w[0], w[4]])
    P = np.stack([y - r[0], np.broadcast_to(r[4] - x, (N, 3)), Rw6, np.broadcast_to(-w[5], (N, 3))], -2)
    dd = np.stack([np.full(N, np.dot(h, r[4] - r[0])), np.zeros(N)], -1)
    s6 = _subproblem6(H, K, P, dd, SUB_TOL)
    order = _by_root(-s6.theta1, w[0], r[0], y)
    t1 = -np.take_along_axis(s6.theta1, order, -1)  # (N, 4)
    t5 = np.take_along_axis(s6.theta2, order, -1)
    R1, R5 = _rot(w[0], t1), _rot(w[4], t5)
    a = np.einsum("...ji,...j->...i", R1, Rw6[:, None, :])  # R1^T R w6
    t234 = _angle(h, np.einsum("...ij,j->...i", R5, w[5]), a)  # R(h, t234) R5 w6 = R1^T R w6
    u = np.einsum("nji,nkj->nki", R, np.einsum("...ij,j->...i", R1, h))  # R^T R1 h
    t6 = _subproblem1(w[5], u, np.einsum("...ji,j->...i", R5, h), SUB_TOL).theta  # R6 (R^T R1 h) = R5^T h
    x5 = _turn(w[4], r[4], t5, x)  # (N, 4, 3)
    z1 = _turn(w[0], r[0], -t1, y[:, None, :])  # e1^-1 y
    z = z1 - _rotate(h, t234, x5 - r[3])  # e2 e3 r4
    t3 = _subproblem3(w[2], r[3] - r[2], r[1] - r[2], np.linalg.norm(z - r[1], axis=-1), SUB_TOL).theta  # (N,4,2)
    e3r4 = _turn(w[2], r[2], t3, r[3])
    t2 = _angle(h, e3r4 - r[1], z[:, :, None, :] - r[1])
    th = np.zeros((N, 4, 2, 6))
    th[..., 0] = t1[..., None]
    th[..., 1], th[..., 2], th[..., 3] = t2, t3, t234[..., None] - t2 - t3
    th[..., 4], th[..., 5] = t5[..., None], t6[..., None]
    return th.reshape(N, 8, 6)


def _wrist_three_circles(d, T):
    """Spherical wrist with a general 3R position (subproblem 5): ``theta (N, 8, 6)``."""
    return _wrist(d.ideal.w, _position_three_circles(d, T), T, d.ideal.home)


def _position_three_circles(d, T):
    """``theta_1..3 (N, 4, 3)`` that put the wrist centre where ``T`` puts it (subproblem 5), by root."""
    w, r, g0 = d.ideal.w, d.ideal.r, d.ideal.home
    N = len(T)
    c = r[3]
    y = _apply(T @ se3.inverse(g0), c)  # exp(-xi1 t1) y = exp(xi2 t2) exp(xi3 t3) c
    s5 = _subproblem5(w[0], r[0], w[1], r[1], w[2], r[2], y, np.broadcast_to(c, (N, 3)), SUB_TOL)
    order = _by_root(-s5.theta1, w[0], r[0], y)
    return np.stack([-np.take_along_axis(s5.theta1, order, -1), np.take_along_axis(s5.theta2, order, -1),
                     np.take_along_axis(s5.theta3, order, -1)], -1)  # (N, 4, 3)


POSITIONS = {"wrist-first-parallel": _position_first_parallel, "wrist-three-circles": _position_three_circles}
"""The spherical wrists' position stages alone, ``(N, 4, 4) -> theta_1..3 (N, 4, 3)``: analytic solves the wrist
after them batch-last (as its own spherical wrists), the same subproblems as :func:`_wrist`."""
SOLVERS = {"wrist-first-parallel": _wrist_first_parallel, "parallel-first-three": _parallel_first_three,
           "parallel-four-circles": _parallel_four_circles, "wrist-three-circles": _wrist_three_circles}

"""Closed-form inverse kinematics of chains of fewer than six joints, and of chains with prismatic joints.

These are the chains :mod:`~screwcli.kinematics.analytic`'s 6R families leave (it calls this module for them).

A chain of ``m`` joints is split into a **position stage** (its first ``k <= 3`` joints), which puts a point
``c`` where the target puts it, and an **orientation stage** (its last ``j = m - k <= 3`` joints, revolute,
whose axes all pass through ``c``, so they do not move it), which turns the tool as far as ``j`` joints can:

- ``c`` is the tool point itself where ``j = 0``; the foot of the tool point on the last axis where ``j = 1``;
  the point where the last ``j >= 2`` axes meet. It goes to ``y = g_d g_st(0)^-1 c`` (the point of the target
  pose that ``c`` is, exact when the target is reachable);
- position stages: one revolute joint (subproblem 1), one prismatic (a distance along its axis), two revolute
  joints (axes not parallel: subproblem 4 for the height along axis 1, then 1; parallel: 3, then 1), three
  revolute joints with axes 2 and 3 parallel, 1 and 2 meeting or 2 and 3 meeting (as
  :func:`_position_3r`) or axes 1 and 2 parallel (subproblem 4 for ``theta_3``, then 3 and 1), two
  revolute joints meeting and a prismatic one (the Stanford arm: the distance from the meeting point fixes the
  length, a quadratic, then subproblem 2), three prismatic joints (a linear solve);
- orientation stages: one joint (subproblem 1 on a vector normal to its axis: the rotation about it), two joints
  meeting (subproblem 2 on a **tool direction** ``v``: the direction from ``c`` to the tool point, or else the
  tool's z axis, or else its x axis, the first at least 30 degrees off the last axis), three meeting (a
  spherical wrist: subproblem 2, then 1).

A **planar** chain (every revolute axis parallel, 2 or 3 of them, and at most one prismatic joint along them,
as the SCARA) is solved on its own: a prismatic joint along the axes commutes with the rotations about them, so
its value is the tool's height along them; the rotation about the axes is the sum of the revolute angles; the
rest is a planar 2R (subproblem 3, then 1).

What is matched (``Family.matches``): the part of the target the stages use. Every solution is checked against
the *whole* target on the true chain: a target whose other part the chain cannot reach (a 3R arm given an
orientation it does not have at that position) gets the closed form's answer with ``valid`` False, never a
success. ``position_only`` (a family whose closed form reads nothing of the target's orientation: position
stages alone) checks the position only.

As in :mod:`analytic`, the chain is snapped to its ideal family within the tolerance and every solution is
polished on the true chain (damped Gauss-Newton on the hybrid Jacobian's rows of the target).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..lie import se3
from . import analytic as A
from .subproblems import TOL as SUB_TOL
from .subproblems import _angle, _rotate, _subproblem1, _subproblem2, _subproblem3, _subproblem4, wrap_angle

__all__ = ["Plan", "SmallDecomposition", "decompose", "ideal", "solve"]

COS30 = np.cos(np.radians(30.0))


@dataclass(frozen=True)
class Plan:
    """How a small chain is solved: ``k`` position joints of ``position`` kind placing ``c``, then the rest."""

    k: int
    position: str  # "", "1R", "1P", "2R-skew", "2R-parallel", the 3R kinds, "RRP-shoulder", "RPP", "PPR", "PRP",
    # "PRR-meeting", "PPP", "planar"
    c: np.ndarray = field(default_factory=lambda: np.zeros(3))
    v: np.ndarray = field(default_factory=lambda: np.zeros(3))  # the tool direction of a 2-joint orientation stage
    prismatic: tuple[bool, ...] = ()
    position_only: bool = False  # the closed form reads nothing of the target's orientation
    planar: tuple = ()  # (revolute indices, prismatic index or -1)


@dataclass(frozen=True)
class SmallDecomposition(A.Decomposition):
    """An :class:`analytic.Decomposition` with the :class:`Plan` of a small or prismatic chain."""

    plan: Plan = field(default_factory=lambda: Plan(0, ""))

    def ideal_solutions(self, target) -> np.ndarray:
        """:func:`ideal` of this decomposition (what ``analytic.ideal`` calls)."""
        return ideal(self, target)

    def solve(self, target, *, tol=None, position_only: bool = False) -> A.Solutions:
        """:func:`solve` of this decomposition (what ``analytic.solve`` calls)."""
        return solve(self, target, tol=tol, position_only=position_only)


def _dist_to_axis(w, r, x) -> float:
    d = x - r
    return float(np.linalg.norm(d - w * np.dot(w, d)))


def _names(idx) -> str:
    return A._names(list(idx))


def decompose(w, r, kinds, home, *, tol: float, size: float, true) -> SmallDecomposition:
    """The family of a chain of fewer than six joints, or with prismatic joints (``analytic.decompose`` calls
    this: ``w`` unit, ``size`` and the true ``Engine`` made there); raises ``analytic.NoClosedForm`` saying why."""
    m = len(w)
    prism = tuple(k == "prismatic" for k in kinds)
    letters = "".join("P" if p else "R" for p in prism)
    letters = letters if "P" in letters else f"{m}R"
    if m > 6:
        raise A.NoClosedForm(f"{m} joints ({letters}), a redundant arm: lock joints to leave six or fewer")
    if m == 0:
        raise A.NoClosedForm("no moving joints: nothing to solve")
    angle_tol, dist_tol = tol, tol * size
    lines = A._Lines(np.array(w, dtype=float), np.array(r, dtype=float), np.asarray(home, dtype=float))
    reasons: list[str] = []
    for attempt in (_planar, _split):
        found = attempt(lines, prism, letters, angle_tol, dist_tol, reasons)
        if found is not None:
            plan, ideal_lines, family, branch = found
            return SmallDecomposition(family, "small", ideal_lines, true, size, branch, plan)
    raise A.NoClosedForm(f"{letters}: no closed form: " + "; ".join(dict.fromkeys(reasons)))


def _family(name, summary, joints, K, t, matches):
    return A.Family(name, summary, tuple(joints), K, False, t.worst_angle, t.worst_distance, matches)


def _planar(lines, prism, letters, angle_tol, dist_tol, reasons):
    m = len(prism)
    rev = [i for i in range(m) if not prism[i]]
    pri = [i for i in range(m) if prism[i]]
    if not (2 <= len(rev) <= 3 and len(pri) <= 1):
        return None
    t = A._Test(lines, angle_tol, distance_tol=dist_tol)
    if not t.parallel(*sorted(rev + pri)):
        if len(rev) == m:  # an all-revolute chain may still split below; a prismatic one says why here
            return None
        reasons.append(t.failures[-1] + " (a SCARA has every axis parallel)")
        return None
    w, r = lines.w.copy(), lines.r.copy()
    A._snap_parallel(w, rev + pri)
    K = 2
    lift = "" if not pri else f", prismatic {pri[0] + 1} along them"
    if len(rev) == 3:
        matches = "the position and the rotation about the axes" if pri else \
            "the position in the plane of the axes and the rotation about them"
    else:
        matches = "the position" if pri else "the position in the plane of the axes"
    summary = (f"{letters}, planar: axes {_names(rev)} parallel{lift}, closed-form IK of {matches}: "
               f"up to {K} solutions")
    family = _family("planar", summary, [i + 1 for i in range(m)], K, t, matches)
    plan = Plan(m, "planar", prismatic=prism, position_only=len(rev) == 2, planar=(tuple(rev), pri[0] if pri else -1))
    return plan, A._Lines(w, r, lines.home), family, A._labels(("elbow",))


_POSITION_3R = (  # kind, condition, label names, words
    ("wrist-parallel", "parallel", (1, 2), ("shoulder", "elbow")),
    ("wrist-shoulder", "meet", (0, 1), ("elbow", "shoulder")),
    ("wrist-elbow", "meet", (1, 2), ("shoulder", "elbow")),
    ("base-parallel", "parallel", (0, 1), ("elbow", "shoulder")),
)


def _split(lines, prism, letters, angle_tol, dist_tol, reasons):
    m = len(prism)
    w0, r0, home = lines.w, lines.r, lines.home
    p0 = home[:3, 3]
    # three or fewer revolute axes through one point turn the tool about it: the orientation, first
    orders = list(range(min(3, m), -1, -1))
    if m <= 3 and not any(prism):
        t = A._Test(lines, angle_tol, dist_tol)
        if m == 1 or t.meet(*range(m)):
            c = A._meeting_point(w0, r0)[0] if m > 1 else r0[0] + w0[0] * np.dot(w0[0], p0 - r0[0])
            if m == 3 or _dist_to_axis(w0[m - 1], r0[m - 1], p0) <= dist_tol or \
                    (m == 2 and np.linalg.norm(p0 - c) <= dist_tol):
                orders = [0] + [k for k in orders if k != 0]
    for k in orders:
        j = m - k
        if j > 3 or any(prism[k:]) or (k == 0 and j == 0):
            continue
        found = _try_split(lines, prism, letters, k, j, angle_tol, dist_tol, reasons)
        if found is not None:
            return found
    return None


def _try_split(lines, prism, letters, k, j, angle_tol, dist_tol, reasons):
    m = len(prism)
    t = A._Test(lines, angle_tol, dist_tol)
    w, r = lines.w.copy(), lines.r.copy()
    home = lines.home
    p0 = home[:3, 3]
    trailing = tuple(range(k, m))
    # the point c the orientation stage leaves where it is
    if j >= 2:
        if not t.meet(*trailing):
            reasons.append(t.failures[-1])
            return None
        A._snap_meet(w, r, trailing)
        c = r[k].copy()
    elif j == 1:
        c = r[m - 1] + w[m - 1] * np.dot(w[m - 1], p0 - r[m - 1])
    else:
        c = p0.copy()
    names: tuple[str, ...]  # the position stage's solution labels, none until a family is found
    kind, names, joints = "", (), set(range(k, m)) if j >= 2 else set()
    head = "".join("P" if x else "R" for x in prism[:k])
    if k == 1:
        kind = "1P" if head == "P" else "1R"
        if kind == "1R" and _dist_to_axis(w[0], r[0], c) <= dist_tol:
            reasons.append("the point the first joint must move lies on its axis")
            return None
    elif k == 2:
        if head != "RR":
            reasons.append(f"position joints {head}: only RR, RRR, RRP (1 and 2 meeting) and PPP are solved")
            return None
        if _dist_to_axis(w[1], r[1], c) <= dist_tol:
            reasons.append("the point joints 1 and 2 must move lies on axis 2")
            return None
        if _parallel(w[0], w[1]) <= angle_tol:
            A._snap_parallel(w, [0, 1])
            kind, names, joints = "2R-parallel", ("elbow",), joints | {0, 1}
        else:
            kind, names = "2R-skew", ("elbow",)
    elif k == 3:
        if head == "RRR":
            if _dist_to_axis(w[2], r[2], c) <= dist_tol:
                reasons.append("the point joints 1-3 must move lies on axis 3")
                return None
            for name, how, pair, labels in _POSITION_3R:
                other = ({0, 1, 2} - set(pair)).pop()
                if how == "parallel" and _parallel(w[other], w[pair[0]]) <= 10 * angle_tol:
                    continue  # three parallel axes move a point in a plane only
                ok = t.parallel(*pair) if how == "parallel" else t.meet(*pair)
                if ok:
                    if how == "parallel":
                        A._snap_parallel(w, list(pair))
                    else:
                        A._snap_meet(w, r, pair)
                    kind, names, joints = name, labels, joints | set(pair)
                    break
            else:
                reasons.append("the position of joints 1-3 needs axes 2 and 3 parallel, 1 and 2 or 2 and 3 "
                               "meeting, or 1 and 2 parallel (and not all three parallel)")
                return None
        elif head == "RRP":
            if not t.meet(0, 1):
                reasons.append(t.failures[-1] + " (RRP: the Stanford arm's shoulder)")
                return None
            A._snap_meet(w, r, (0, 1))
            kind, names, joints = "RRP-shoulder", ("reach", "shoulder"), joints | {0, 1, 2}
        elif head == "PPP":
            if abs(np.linalg.det(w[:3])) <= angle_tol:
                reasons.append("the three prismatic axes lie in one plane")
                return None
            kind = "PPP"
        elif head in ("RPP", "PPR"):  # a circle meets the plane the two prismatic joints move in
            pp, rr = ((1, 2), 0) if head == "RPP" else ((0, 1), 2)
            n = np.cross(w[pp[0]], w[pp[1]])
            if np.linalg.norm(n) <= 10 * angle_tol:
                reasons.append(f"prismatic axes {_names(pp)} are parallel")
                return None
            if _parallel(n / np.linalg.norm(n), w[rr]) <= 10 * angle_tol:
                reasons.append(f"prismatic axes {_names(pp)} move in a plane normal to axis "
                               f"{rr + 1} (it turns the plane in itself)")
                return None
            if _dist_to_axis(w[rr], r[rr], c) <= dist_tol and head == "PPR":
                reasons.append("the point joints 1-3 must move lies on axis 3")
                return None
            kind, names, joints = head, (("shoulder",) if head == "RPP" else ("elbow",)), joints | {0, 1, 2}
        elif head == "PRP":  # heights along axis 2 (linear) and the distance from it (a quadratic)
            if max(abs(np.dot(w[1], w[0])), abs(np.dot(w[1], w[2]))) <= 10 * angle_tol:
                reasons.append("prismatic axes 1 and 3 are both normal to axis 2")
                return None
            kind, names, joints = "PRP", ("reach",), joints | {0, 1, 2}
        elif head == "PRR":
            if not t.meet(1, 2):
                reasons.append(t.failures[-1] + " (PRR: a prismatic joint before two axes meeting)")
                return None
            A._snap_meet(w, r, (1, 2))
            if np.linalg.norm(c - r[1]) <= dist_tol:
                reasons.append("the point joints 1-3 must move is where axes 2 and 3 meet")
                return None
            kind, names, joints = "PRR-meeting", ("reach", "elbow"), joints | {0, 1, 2}
        else:
            reasons.append(f"position joints {head}: only RRR, RRP (1 and 2 meeting), RPP, PPR, PRP, PRR (2 and 3 "
                           "meeting) and PPP are solved")
            return None
    v, vname = np.zeros(3), ""
    if j == 2:
        last = w[m - 1]
        cands = []
        if np.linalg.norm(p0 - c) > dist_tol:
            cands.append(((p0 - c) / np.linalg.norm(p0 - c), "the direction from the wrist point to the tool"))
        cands += [(home[:3, 2], "the tool's z direction"), (home[:3, 0], "the tool's x direction")]
        v, vname = next((x, s) for x, s in cands if abs(np.dot(x, last)) <= COS30)
    # what the closed form matches, said once in the family
    if k == 0:
        matches = {1: "the rotation about the axis", 2: vname if j == 2 else "", 3: "the orientation"}[j]
    else:
        reach = {1: "the position on the circle of the joint", 2: "the position", 3: "the position"}[k]
        if kind == "1P":
            reach = "the distance along the axis"
        if k == 2 and kind == "2R-parallel":
            reach = "the position in the plane of the axes"
        if j == 0:
            matches = reach
        elif k == 3 and j == 3:
            matches = "the pose"
        else:
            tail = {1: f"the rotation about axis {m}", 2: vname, 3: "the orientation"}[j]
            matches = f"{reach} and {tail}"
    K = (1 if kind in ("", "1R", "1P", "PPP") else 2 ** len(names)) * (2 if j >= 2 else 1)
    wrist = ("wrist",) if j >= 2 else ()
    branch = A._labels(names + wrist) if names + wrist else ("single",)
    parts = []
    if kind in ("2R-parallel", "wrist-parallel", "base-parallel"):
        pair = {"2R-parallel": (0, 1), "wrist-parallel": (1, 2), "base-parallel": (0, 1)}[kind]
        parts.append(f"axes {_names(pair)} parallel")
    elif kind in ("wrist-shoulder", "wrist-elbow", "RRP-shoulder", "PRR-meeting"):
        pair = {"wrist-shoulder": (0, 1), "wrist-elbow": (1, 2), "RRP-shoulder": (0, 1), "PRR-meeting": (1, 2)}[kind]
        parts.append(f"axes {_names(pair)} meeting")
    if kind == "RRP-shoulder":
        parts.append("prismatic 3")
    elif kind in ("RPP", "PPR", "PRP", "PRR-meeting"):
        parts.insert(0, {"RPP": "prismatic 2 and 3 after revolute 1", "PPR": "prismatic 1 and 2 before revolute 3",
                         "PRP": "prismatic 1 and 3 about revolute 2", "PRR-meeting": "prismatic 1"}[kind])
    if j == 3:
        parts.insert(0, f"spherical wrist (joints {k + 1}-{m})" if k else "axes 1-3 meeting")
    elif j == 2:
        parts.insert(0, f"axes {_names(trailing)} meeting")
    elif j == 1 and k:
        parts.append(f"the tool point on axis {m}" if _dist_to_axis(w[m - 1], r[m - 1], p0) <= dist_tol
                     else f"joint {m} turning the tool")
    summary = f"{letters}, {', '.join(parts) + ', ' if parts else ''}closed-form IK of {matches}: up to {K} " \
              f"solution{'s' if K > 1 else ''}"
    name = {0: "orientation"}.get(k, "position") if j < 3 or k == 0 else "spherical wrist"
    family = _family(name, summary, sorted(i + 1 for i in joints) or list(range(1, m + 1)), K, t, matches)
    plan = Plan(k, kind, c, v, prism, position_only=(j == 0), planar=())
    return plan, A._Lines(w, r, home), family, branch


def _parallel(a, b) -> float:
    return A._parallel_angle(a, b)


# ---------------------------------------------------------------------------------------------- the closed forms

# ---------------------------------------------------------------------------------------------- batch-first helpers
# (this module's own: analytic's solvers work batch-last)
def _apply(g, x):
    return np.einsum("...ij,...j->...i", g[..., :3, :3], x) + g[..., :3, 3]


def _turn(w, r, theta, x):
    """``exp(xi theta) x`` for the axis ``(omega, r)``."""
    return r + _rotate(w, theta, x - r)


def _rot(w, theta):
    """``(..., 3, 3)`` rotations about ``omega`` by ``theta`` (Rodrigues)."""
    K = np.zeros(np.shape(theta) + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -w[2], w[1], -w[0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = w[2], -w[1], w[0]
    s, c = np.sin(theta)[..., None, None], np.cos(theta)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def _position_3r(kind, w, r, c, y):
    """``theta_1..3 (N, 4, 3)`` that put the point ``c`` at ``y (N, 3)`` (4 = two choices by two): axes 2 and 3
    parallel (subproblem 4 for ``theta_1``, 3, then 1), 1 and 2 meeting (3, then 2) or 2 and 3 meeting (3, then 2)."""
    N = len(y)
    th = np.zeros((N, 2, 2, 3))
    if kind == "wrist-parallel":  # h2 . exp(-xi1 t1) y = h2 . c  (axes 2, 3 keep heights along h2)
        s4 = _subproblem4(w[0], r[0], w[1], y - r[0], np.dot(w[1], c), SUB_TOL)
        t1 = -s4.theta  # (N, 2)
        z = _turn(w[0], r[0], -t1, y[:, None, :])  # (N, 2, 3)  = exp(xi2 t2) exp(xi3 t3) c
        delta = np.linalg.norm(z - r[1], axis=-1)
        s3 = _subproblem3(w[2], c - r[2], r[1] - r[2], delta, SUB_TOL)  # (N, 2, 2): |exp(xi3 t3) c - r2| = |z - r2|
        t3 = s3.theta
        e3c = _turn(w[2], r[2], t3, c)  # (N, 2, 2, 3)
        t2 = _angle(w[1], e3c - r[1], z[:, :, None, :] - r[1])
        th[..., 0] = t1[:, :, None]
        th[..., 1] = t2
        th[..., 2] = t3
    elif kind == "wrist-shoulder":  # axes 1, 2 meet at s: |exp(xi3 t3) c - s| = |y - s|, then subproblem 2
        s = r[0]
        s3 = _subproblem3(w[2], c - r[2], s - r[2], np.linalg.norm(y - s, axis=-1), SUB_TOL)  # (N, 2)
        e3c = _turn(w[2], r[2], s3.theta, c)  # (N, 2, 3)
        s2 = _subproblem2(w[0], w[1], e3c - s, (y - s)[:, None, :], SUB_TOL)  # (N, 2, 2)
        th[..., 0] = s2.theta1
        th[..., 1] = s2.theta2
        th[..., 2] = s3.theta[:, :, None]
    else:  # "wrist-elbow": axes 2, 3 meet at s: |y - exp(xi1 t1) s| = |c - s|, then subproblem 2
        s = r[1]
        s3 = _subproblem3(w[0], s - r[0], y - r[0], np.full(N, np.linalg.norm(c - s)), SUB_TOL)  # (N, 2)
        z = _turn(w[0], r[0], -s3.theta, y[:, None, :])  # (N, 2, 3)
        s2 = _subproblem2(w[1], w[2], c - s, z - s, SUB_TOL)  # (N, 2, 2)
        th[..., 0] = s3.theta[:, :, None]
        th[..., 1] = s2.theta1
        th[..., 2] = s2.theta2
    return th.reshape(N, 4, 3)


def _perpendicular(w) -> np.ndarray:
    a = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    return A._unit(np.cross(w, a))


def _planar2(w1, r1, w2, r2, x, y):
    """``(theta_1, theta_2) (..., 2)`` with ``exp(xi1 t1) exp(xi2 t2) x = y`` for parallel axes (``y`` brought to
    the height of ``x`` along them first): subproblem 3 for ``theta_2``, then 1."""
    z = y - w1 * np.sum((y - x) * w1, axis=-1)[..., None]
    s3 = _subproblem3(w2, x - r2, r1 - r2, np.linalg.norm(z - r1, axis=-1), SUB_TOL)
    e = _turn(w2, r2, s3.theta, np.asarray(x)[..., None, :])
    t1 = _angle(w1, e - r1, z[..., None, :] - r1)
    return t1, s3.theta


def _position(plan: Plan, w, r, y):
    """``theta (N, P, k)`` of the position stage putting ``c`` at ``y (N, 3)``."""
    c, kind, N = plan.c, plan.position, len(y)
    if kind == "1R":
        return _angle(w[0], c - r[0], y - r[0])[:, None, None]
    if kind == "1P":
        return ((y - c) @ w[0])[:, None, None]
    if kind == "2R-skew":
        s4 = _subproblem4(w[1], r[1], w[0], c - r[1], y @ w[0], SUB_TOL)
        x = _turn(w[1], r[1], s4.theta, c)
        t1 = _angle(w[0], x - r[0], y[:, None] - r[0])
        return np.stack([t1, s4.theta], -1)
    if kind == "2R-parallel":
        t1, t2 = _planar2(w[0], r[0], w[1], r[1], c, y)
        return np.stack([t1, t2], -1)
    if kind in ("wrist-parallel", "wrist-shoulder", "wrist-elbow"):
        return _position_3r(kind, w, r, c, y)
    if kind == "base-parallel":  # heights along axis 1 (= 2) fix theta_3: subproblem 4, then the planar 2R
        s4 = _subproblem4(w[2], r[2], w[0], c - r[2], y @ w[0], SUB_TOL)
        x = _turn(w[2], r[2], s4.theta, c)  # (N, 2, 3)
        t1, t2 = _planar2(w[0], r[0], w[1], r[1], x, y[:, None, :])  # (N, 2, 2)
        th = np.stack(np.broadcast_arrays(t1, t2, s4.theta[:, :, None]), -1)
        return th.reshape(N, 4, 3)
    if kind == "RRP-shoulder":  # |c + t3 v3 - s| = |y - s|, then subproblem 2 about the meeting point s
        s, v3 = r[0], w[2]
        u = c - s
        b = float(np.dot(u, v3))
        disc = b * b - float(np.dot(u, u)) + np.sum((y - s) ** 2, axis=-1)
        root = np.sqrt(np.maximum(disc, 0.0))
        t3 = np.stack([-b + root, -b - root], -1)  # (N, 2)
        x = c + t3[..., None] * v3
        s2 = _subproblem2(w[0], w[1], x - s, (y - s)[:, None, :], SUB_TOL)  # (N, 2, 2)
        th = np.stack(np.broadcast_arrays(s2.theta1, s2.theta2, t3[:, :, None]), -1)
        return th.reshape(N, 4, 3)
    if kind in ("RPP", "PPR"):  # n . x = n . (the plane's point): subproblem 4, then the two lengths
        pp, rr = ((1, 2), 0) if kind == "RPP" else ((0, 1), 2)
        n = A._unit(np.cross(w[pp[0]], w[pp[1]]))
        D = np.linalg.pinv(np.stack([w[pp[0]], w[pp[1]]], -1))  # (2, 3): the lengths of a vector in the plane
        if kind == "RPP":  # exp(xi1 t1) (c + t2 d2 + t3 d3) = y: n . exp(-xi1 t1) y = n . c
            t = -_subproblem4(w[0], r[0], n, y - r[0], np.dot(n, c), SUB_TOL).theta  # (N, 2)
            lengths = (_turn(w[0], r[0], -t, y[:, None, :]) - c) @ D.T  # (N, 2, 2)
            return np.stack([t, lengths[..., 0], lengths[..., 1]], -1)
        t = _subproblem4(w[2], r[2], n, c - r[2], y @ n, SUB_TOL).theta  # t1 d1 + t2 d2 + exp(xi3 t3) c = y
        lengths = (y[:, None, :] - _turn(w[2], r[2], t, c)) @ D.T
        return np.stack([lengths[..., 0], lengths[..., 1], t], -1)
    if kind == "PRP":  # t1 d1 + exp(xi2 t2) (c + t3 d3) = y
        return _position_prp(w, r, c, y)
    if kind == "PRR-meeting":  # |y - t1 d1 - s| = |c - s|, then subproblem 2 about the meeting point s
        s, d1 = r[1], w[0]
        b = (y - s) @ d1
        disc = b * b - np.sum((y - s) ** 2, axis=-1) + float(np.dot(c - s, c - s))
        root = np.sqrt(np.maximum(disc, 0.0))
        t1 = np.stack([b + root, b - root], -1)  # (N, 2)
        x = y[:, None, :] - t1[..., None] * d1
        s2 = _subproblem2(w[1], w[2], c - s, x - s, SUB_TOL)  # (N, 2, 2)
        th = np.stack(np.broadcast_arrays(t1[:, :, None], s2.theta1, s2.theta2), -1)
        return th.reshape(N, 4, 3)
    if kind == "PPP":
        return np.linalg.solve(w[:3].T, (y - c).T).T[:, None, :]
    raise AssertionError(kind)


def _position_prp(w, r, c, y):
    """``theta (N, 2, 3)`` with ``t1 d1 + exp(xi2 t2) (c + t3 d3) = y``: the height along axis 2 is linear in the
    two lengths (``a1 t1 + a3 t3 = e``), the distance from axis 2 the same on both sides (a quadratic once the
    better-conditioned length is eliminated), then ``t2`` is subproblem 1."""
    d1, w2, r2, d3 = w[0], w[1], r[1], w[2]
    P = np.eye(3) - np.outer(w2, w2)
    a1, a3 = float(np.dot(w2, d1)), float(np.dot(w2, d3))
    e = (y - c) @ w2  # (N,)
    u, p1, p3, v = P @ (c - r2), P @ d1, P @ d3, (y - r2) @ P  # v (N, 3)
    if abs(a1) >= abs(a3):  # t1 = (e - a3 t3) / a1: |u + t3 p3|^2 = |V + t3 Q|^2
        V = v - (e / a1)[:, None] * p1
        Q = (a3 / a1) * p1
        alpha = float(p3 @ p3 - Q @ Q)
        beta = u @ p3 - V @ Q
        gamma = float(u @ u) - np.sum(V * V, axis=-1)
    else:  # t3 = (e - a1 t1) / a3: |U + t1 S|^2 = |v - t1 p1|^2
        U = u + (e / a3)[:, None] * p3
        S = -(a1 / a3) * p3
        alpha = float(S @ S - p1 @ p1)
        beta = U @ S + v @ p1
        gamma = np.sum(U * U, axis=-1) - np.sum(v * v, axis=-1)
    if abs(alpha) > 1e-12:  # alpha t^2 + 2 beta t + gamma = 0
        root = np.sqrt(np.maximum(beta * beta - alpha * gamma, 0.0))
        t = np.stack([(-beta + root) / alpha, (-beta - root) / alpha], -1)
    else:  # a linear equation: one solution, in both slots
        t = np.repeat((-gamma / np.where(beta != 0, 2.0 * beta, 1.0))[:, None], 2, axis=-1)
    if abs(a1) >= abs(a3):
        t3 = t
        t1 = (e[:, None] - a3 * t3) / a1
    else:
        t1 = t
        t3 = (e[:, None] - a1 * t1) / a3
    src = c + t3[..., None] * d3 - r2  # (N, 2, 3)
    dst = y[:, None, :] - t1[..., None] * d1 - r2
    t2 = _angle(w2, src, dst)
    return np.stack([t1, t2, t3], -1)


def _orientation(plan: Plan, w, M):
    """``theta (N, P, Q, j)`` of the orientation stage: ``R_(k+1) ... R_m`` as near ``M (N, P, 3, 3)`` as it goes."""
    k, m = plan.k, len(w)
    j = m - k
    if j == 0:
        return np.zeros(M.shape[:2] + (1, 0))
    if j == 1:
        a = w[m - 1]
        v = _perpendicular(a)
        return _angle(a, v, M @ v)[..., None, None]
    if j == 2:
        s2 = _subproblem2(w[k], w[k + 1], plan.v, M @ plan.v, SUB_TOL)
        return np.stack([s2.theta1, s2.theta2], -1)
    s2 = _subproblem2(w[k], w[k + 1], w[k + 2], M @ w[k + 2], SUB_TOL)  # (N, P, 2)
    v = _perpendicular(w[k + 2])
    R = _rot(w[k], s2.theta1) @ _rot(w[k + 1], s2.theta2)
    target = np.einsum("...ji,...jk,k->...i", R, M[:, :, None], v)
    t3 = _subproblem1(w[k + 2], v, target, SUB_TOL).theta
    return np.stack([s2.theta1, s2.theta2, t3], -1)


def _solve_planar(d: SmallDecomposition, T):
    L, plan = d.ideal, d.plan
    w, r, g0 = L.w, L.r, L.home
    rev, pri = plan.planar
    N, m = len(T), len(w)
    p0 = g0[:3, 3]
    pT = T[:, :3, 3]
    th = np.zeros((N, 2, m))
    if pri >= 0:
        lift = (pT - p0) @ w[pri]
        th[..., pri] = lift[:, None]
        pT = pT - lift[:, None] * w[pri]
    h = w[rev[0]]
    sign = np.array([np.sign(np.dot(w[i], h)) for i in rev])
    if len(rev) == 3:
        v = _perpendicular(h)
        Rd = T[:, :3, :3] @ g0[:3, :3].T
        psi = _angle(h, v, Rd @ v)  # (N,)
        z = pT - _rotate(h, psi, p0 - r[rev[2]])
        t1, t2 = _planar2(w[rev[0]], r[rev[0]], w[rev[1]], r[rev[1]], r[rev[2]], z)
        th[..., rev[0]], th[..., rev[1]] = t1, t2
        th[..., rev[2]] = sign[2] * (psi[:, None] - sign[0] * t1 - sign[1] * t2)
    else:
        t1, t2 = _planar2(w[rev[0]], r[rev[0]], w[rev[1]], r[rev[1]], p0, pT)
        th[..., rev[0]], th[..., rev[1]] = t1, t2
    return th


def _solve_split(d: SmallDecomposition, T):
    L, plan = d.ideal, d.plan
    w, r, g0 = L.w, L.r, L.home
    N, m, k = len(T), len(w), plan.k
    prism = plan.prismatic
    if k:
        y = _apply(T @ se3.inverse(g0), plan.c)
        tp = _position(plan, w, r, y)  # (N, P, k)
    else:
        tp = np.zeros((N, 1, 0))
    R = np.broadcast_to(np.eye(3), tp.shape[:2] + (3, 3))
    for i in range(k):
        if not prism[i]:
            R = R @ _rot(w[i], tp[..., i])
    M = np.swapaxes(R, -1, -2) @ (T[:, None, :3, :3] @ g0[:3, :3].T)
    to = _orientation(plan, w, M)  # (N, P, Q, j)
    P, Q = tp.shape[1], to.shape[2]
    th = np.concatenate([np.broadcast_to(tp[:, :, None, :], (N, P, Q, k)), to], -1)
    return th.reshape(N, P * Q, m)


def ideal(d: SmallDecomposition, target) -> np.ndarray:
    """The closed-form solutions on the ideal chain, unpolished: ``(..., 4, 4) -> (..., K, m)``; revolute
    angles in ``(-pi, pi]``, prismatic values in metres; finite everywhere (least-squares angles where a
    subproblem has no solution)."""
    T = np.asarray(target, dtype=np.float64)
    batch = T.shape[:-2]
    T = T.reshape(-1, 4, 4)
    th = (_solve_planar if d.plan.position == "planar" else _solve_split)(d, T)
    th = np.where(np.isfinite(th), th, 0.0)
    rev = ~np.array(d.plan.prismatic, dtype=bool)
    th[..., rev] = wrap_angle(th[..., rev])
    return th.reshape(batch + th.shape[-2:])


def _task_error(g, T):
    """``(e (N, 6), position error (N,), rotation error (N,))``: the hybrid error twist (position difference, the
    rotation vector of ``R_T R^T``), first-order consistent with the hybrid Jacobian."""
    xi, perr, rerr = A.body_error(g, T)
    w_s = np.einsum("nij,nj->ni", g[:, :3, :3], xi[:, 3:])
    return np.concatenate([T[:, :3, 3] - g[:, :3, 3], w_s], -1), perr, rerr


def _polish(engine, q, T, tol_p, tol_r, rows, reach, revolute, steps: int = A.POLISH_ITER):
    """Damped Gauss-Newton ``dq = (J^T J + lambda s I)^-1 J^T e`` on the rows matched of the hybrid Jacobian, on
    the true chain (``lambda`` from ``1e-12``, tenfold up after a step that does not help, down after one that
    does, as :func:`analytic._polish`; at most ``analytic.POLISH_ITER`` steps); slots farther than ``reach`` are
    left as they are: ``(q, perr, rerr, J, near)``, ``near`` the slots within ``reach`` (those polished)."""
    q = np.array(q)
    g, J = engine.fk_jacobian(q, "hybrid")
    J = np.array(J)
    e, perr, rerr = _task_error(g, T)
    pos_only = len(rows) == 3

    def score(p, a):
        return p / tol_p if pos_only else np.maximum(p / tol_p, a / tol_r)

    s = score(perr, rerr)
    near = (perr <= reach[0]) & (pos_only | (rerr <= reach[1]))
    live = np.flatnonzero((s > 1.0) & near)
    lam = np.full(len(q), 1e-12)
    m = q.shape[-1]
    for _ in range(steps):
        if live.size == 0:
            break
        Jr = J[live][:, rows]
        Jt = np.swapaxes(Jr, -1, -2)
        H = Jt @ Jr
        scale = np.trace(H, axis1=-2, axis2=-1) / m
        dq = np.linalg.solve(H + (lam[live] * scale)[:, None, None] * np.eye(m), Jt @ e[live][:, rows, None])[..., 0]
        qn = q[live] + np.where(np.isfinite(dq), dq, 0.0)
        gn, Jn = engine.fk_jacobian(qn, "hybrid")
        en, pn, rn = _task_error(gn, T[live])
        sn = score(pn, rn)
        better = sn < s[live]
        take = live[better]
        q[take], e[take], J[take], perr[take], rerr[take], s[take] = (qn[better], en[better], Jn[better], pn[better],
                                                                     rn[better], sn[better])
        lam[live] = np.where(better, np.maximum(lam[live] * 0.1, 1e-12), lam[live] * 10.0)
        live = live[(s[live] > 1.0) & (lam[live] <= 1e2)]
    q[:, revolute] = wrap_angle(q[:, revolute])
    return q, perr, rerr, J, near


SAME = 1e-6  # two slots whose solutions are this close on every joint (radians, metres) hold one solution
NEAR = 0.5  # a solution this close to another slot's closed-form start may be that start's other root
SPLIT = (2e-2, 1e-1)  # steps along the Jacobian's null direction, to either side of a fold
RESTART_STEPS = 8  # Newton steps from each restart (from a start beside the fold it takes two to five)


def _diff(a, b, revolute):
    d = a - b
    return np.where(revolute, wrap_angle(d), d)


def _recover(engine, th0, polished, T, tol, rows, reach, revolute):
    """The branches a near-double root loses, found again; a solution two slots reach, valid in the first only.

    Near a fold of the position stage (the arm nearly stretched, a subproblem 3 or 4 with nearly one solution)
    two closed-form solutions of the ideal chain nearly coincide, and on a chain that is not quite ideal the
    target may even lie beyond the ideal chain's fold, where both slots get the same least-squares start. The
    true chain's two solutions lie on either side of the fold, along the direction its Jacobian is blind to, and
    Newton from the common start takes both slots to the same one, or to none (stuck at the fold). Each such
    slot (its closed-form start within :data:`NEAR` of another slot's, and not valid though polished, or
    holding an earlier slot's solution) is started again from the mirror image of each solution found near its
    start (``2 start - found``) and from steps of :data:`SPLIT` either way along the null direction of its
    Jacobian, all polished together; it takes the converged one nearest its closed-form start that no slot of
    its target holds yet. (A slot stuck with more rows matched than joints, a 5R given a pose, is left: a
    least-squares answer there is a target the chain cannot fully reach, not a fold.)

    Args: ``th0 (N, K, m)`` the closed-form starts; ``polished``: ``(q, perr, rerr, J, ok, near)`` of the
    polish, flat over ``N K`` (``near``: the slots within ``reach`` at the start); ``T (N, 4, 4)``; ``tol``
    ``(metres, radians)``; ``rows`` the Jacobian's rows matched. Returns ``(q, perr, rerr, J, ok)``, flat.
    """
    N, K, m = th0.shape
    q, perr, rerr, J, ok, near = (np.array(x).reshape((N, K) + np.shape(x)[1:]) for x in polished)
    tol_p, tol_r = tol

    def apart(a, b):  # the largest joint difference, turns of revolute joints ignored
        d = np.abs(a - b)
        turned = np.remainder(d, 2.0 * np.pi)
        return np.max(np.where(revolute, np.minimum(turned, 2.0 * np.pi - turned), d), axis=-1)

    dup = np.zeros_like(ok)
    for later in range(1, K):  # (not k: the slots found below are an array)
        for earlier in range(later):
            both = ok[:, earlier] & ok[:, later] & ~dup[:, earlier]
            if both.any():
                dup[:, later] |= both & (apart(q[:, later], q[:, earlier]) <= SAME)
    ok &= ~dup
    # a slot stuck (not valid though polished) is a fold only where the Jacobian's rows are as many as the joints:
    # there a stationary residual means a singular Jacobian; with more rows than joints (a 5R given a pose) it is
    # the target's part the chain cannot reach, and no restart finds a solution
    stuck = ~ok & near if len(rows) == m else np.zeros_like(ok)
    i, k = np.nonzero(stuck | dup)
    twin = (apart(th0[i, k][:, None], th0[i]) <= NEAR) & (np.arange(K) != k[:, None])  # a near-double root's
    i, k = i[twin.any(axis=-1)], k[twin.any(axis=-1)]  # starts: another slot's within NEAR
    if not i.size:
        return (q.reshape(N * K, m), perr.reshape(-1), rerr.reshape(-1), J.reshape((N * K,) + J.shape[2:]),
                ok.reshape(-1))
    start = th0[i, k]  # (L, m)
    mirror = start[:, None] + _diff(start[:, None], q[i], revolute)  # (L, K, m)
    use_mirror = ok[i] & (apart(q[i], start[:, None]) <= NEAR)
    base = np.where(dup[i, k][:, None], start, q[i, k])
    Jb = J[i, k]
    if dup[i, k].any():  # a duplicate's Jacobian at its start, not at the solution it reached
        Jb[dup[i, k]] = np.asarray(engine.fk_jacobian(start[dup[i, k]], "hybrid")[1])
    n = np.linalg.svd(Jb[:, rows])[2][:, -1]  # (L, m): the direction the rows are blindest to
    steps = np.array([sg * st for st in SPLIT for sg in (1.0, -1.0)])
    starts = np.concatenate([mirror, base[:, None] + steps[None, :, None] * n[:, None]], axis=1)  # (L, C, m)
    mask = np.concatenate([use_mirror, np.ones((i.size, steps.size), dtype=bool)], axis=1)
    L, C = mask.shape
    flat = np.flatnonzero(mask.reshape(-1))
    qs = np.zeros((L * C, m))
    ps, rs = np.full(L * C, np.inf), np.full(L * C, np.inf)
    Js = np.zeros((L * C,) + J.shape[2:])
    qs[flat], ps[flat], rs[flat], Js[flat], _ = _polish(engine, starts.reshape(L * C, m)[flat],
                                                        T[np.repeat(i, C)[flat]], tol_p, tol_r, rows, reach,
                                                        revolute, RESTART_STEPS)
    conv = ((ps <= tol_p) & ((rs <= tol_r) | (len(rows) == 3))).reshape(L, C)
    qs, ps, rs, Js = qs.reshape(L, C, m), ps.reshape(L, C), rs.reshape(L, C), Js.reshape((L, C) + J.shape[2:])
    for kk in range(K):  # slot by slot, so two slots of one target do not take the same solution
        sel = np.flatnonzero(k == kk)
        if not sel.size:
            continue
        ii = i[sel]
        held = np.any(ok[ii][:, None, :] & (apart(qs[sel][:, :, None], q[ii][:, None]) <= SAME), axis=-1)
        score = np.where(conv[sel] & ~held, apart(qs[sel], start[sel][:, None]), np.inf)  # (Ls, C)
        best = np.argmin(score, axis=-1)
        got = np.isfinite(score[np.arange(sel.size), best])
        ii, c, sel = ii[got], best[got], sel[got]
        q[ii, kk], perr[ii, kk], rerr[ii, kk] = qs[sel, c], ps[sel, c], rs[sel, c]
        J[ii, kk], ok[ii, kk] = Js[sel, c], True
    return (q.reshape(N * K, m), perr.reshape(-1), rerr.reshape(-1), J.reshape((N * K,) + J.shape[2:]),
            ok.reshape(-1))


def solve(d: SmallDecomposition, target, *, tol=None, position_only: bool = False) -> A.Solutions:
    """Every closed-form solution of each target, polished on the true chain: as :func:`analytic.solve`.

    ``valid`` is the whole target reached (with ``position_only``, for a family that reads only the target's
    position, the position); ``singular`` where the Jacobian's rows matched lose rank (their normalised volume,
    the product of the singular values over the product of the column norms, below ``analytic.SINGULAR``; the
    position rows for a chain of position joints), ``free`` the joints free there
    (:func:`analytic.free_joints`).
    """
    if position_only and not d.plan.position_only:
        raise A.NoClosedForm(f"{d.family.matches} is solved from the whole pose: position_only needs the numeric "
                             "solver")
    T = np.asarray(target, dtype=np.float64)
    batch = T.shape[:-2]
    T = T.reshape(-1, 4, 4)
    tol_p, tol_r = (A.TOL * d.size, A.TOL) if tol is None else tol
    th = ideal(d, T)
    N, K, m = th.shape
    flat = th.reshape(N * K, m)
    TT = np.repeat(T, K, axis=0)
    off = max(d.family.angle_off, d.family.distance_off / d.size)
    reach = max(1e-3, 1e3 * off)
    rows = [0, 1, 2] if position_only else list(range(6))
    revolute = ~np.array(d.plan.prismatic, dtype=bool)
    q, perr, rerr, J, near = _polish(d.true, flat, TT, tol_p, tol_r, rows, (reach * d.size, reach), revolute)
    ok = perr <= tol_p
    if not position_only:
        ok &= rerr <= tol_r
    q, perr, rerr, J, ok = _recover(d.true, th, (q, perr, rerr, J, ok, near), T, (tol_p, tol_r), rows,
                                    (reach * d.size, reach), revolute)
    # singular in the rows the closed form matches: a chain of position joints by its position rows
    Jr = J[:, [0, 1, 2] if d.plan.position_only else rows]
    sv = np.linalg.svd(Jr, compute_uv=False)
    norms = np.prod(np.maximum(np.linalg.norm(Jr, axis=-2), 1e-300), axis=-1)
    singular = np.prod(sv, axis=-1) <= A.SINGULAR * norms  # m <= rows: the volume of the m columns
    shape = batch + (K,)
    free = A.free_joints(Jr, singular).reshape(shape + (m,))
    return A.Solutions(q.reshape(shape + (m,)), ok.reshape(shape), singular.reshape(shape), perr.reshape(shape),
                       rerr.reshape(shape), d.branch, free)


A.SMALL_CHAINS[:] = [decompose]

"""Closed-form inverse kinematics from the twists: find the chain's kinematic family, solve it by subproblems.

MLS sec. 3.3 solves inverse kinematics by reducing ``exp(xi_1 theta_1) ... exp(xi_n theta_n) g_st(0) = g_d`` to
the Paden-Kahan subproblems; IK-Geo (Elias & Wen) and EAIK (Ostermeier, Kuelz & Althoff) find the reduction from
which joint axes meet or are parallel. This module does that from arrays only (the axes, their points, the joint
kinds and the home pose), and solves the families below in closed form, every solution at once, batched:

- **spherical wrist** (6R): axes 4, 5, 6 meet in a point ``c``. ``exp(xi_1 th_1) exp(xi_2 th_2) exp(xi_3 th_3)``
  puts ``c`` at ``y = g_d g_st(0)^-1 c``, a 3R position problem solved where axes 2 and 3 are parallel
  (subproblem 4 for ``theta_1``, 3 for ``theta_3``, 1 for ``theta_2``), where axes 1 and 2 meet (3, then 2) or
  where axes 2 and 3 meet (3 for ``theta_1``, then 2); the wrist's rotation ``R_4 R_5 R_6`` is then subproblem
  2 for ``(theta_4, theta_5)`` and 1 for ``theta_6``. Up to 8 solutions.
- **three parallel axes** (6R, the Universal Robots family): axes 2, 3, 4 parallel and axes 5, 6 meeting.
  The point where 5 and 6 meet depends on ``theta_1 .. theta_4`` only, and its height along the parallel axes
  on ``theta_1`` only (subproblem 4); the rotation about the parallel axes leaves their direction fixed, which
  gives ``theta_5`` (subproblem 4), ``theta_6`` (1) and the sum ``theta_2 + theta_3 + theta_4`` (1); the planar
  3R that remains is subproblem 3 and 1. Up to 8 solutions.
- both **reversed**: the chain read from the tool to the base (``g^-1 = g_st(0)^-1 exp(-xi_n th_n) ...``, its
  twists ``-Ad_(g_st(0)^-1) xi_(n+1-i)``), so a spherical *shoulder* (axes 1, 2, 3 meeting) and axes 3, 4, 5
  parallel with 1, 2 meeting are solved too.

Other chains (fewer or more joints, prismatic joints, a general 6R) are not solved here: :func:`decompose`
says why (which axes would have to meet or be parallel, and by how much they miss).

Real URDFs are not exactly ideal: axes meet or are parallel only within a tolerance (``decomposition_tol``:
radians for directions, times the chain's size in metres for distances). The chain is snapped to the nearest
ideal one (parallel axes take their mean direction, meeting axes pass through their least-squares point),
solved there in closed form, and every solution is then polished by Newton steps on the true chain
(:func:`solve`); a solution that does not reach the target on the true chain is reported as not valid.

Conventions: twists ``(v, omega)``; axes and points ``(m, 3)`` in the base frame at home; targets
``(..., 4, 4)``; joint values ``(..., K, m)`` radians, solution ``k`` on branch ``k`` for every target.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._array import as_array
from ..errors import ScrewError
from ..lie import se3
from .engine import Engine
from .subproblems import TOL as SUB_TOL
from .subproblems import _angle, _rotate, _subproblem1, _subproblem2, _subproblem3, _subproblem4, wrap_angle

__all__ = ["DECOMPOSITION_TOL", "Decomposition", "Family", "NoClosedForm", "Solutions", "chain_size", "decompose",
           "ideal", "representatives", "solve"]

DECOMPOSITION_TOL = 1e-2  # radians for directions; times the chain's size, metres, for distances
POLISH_ITER = 30  # damped Newton steps on the true chain at most (one or two, away from singularities)
TOL = 1e-9  # as the numeric solver: metres times max(1, size), radians
SINGULAR = 1e-8  # |det J_b| / size^3 below this: a singular configuration


class NoClosedForm(ScrewError):
    """The chain fits no family solved in closed form; the message says why."""


class Family(NamedTuple):
    """The kinematic family of a chain.

    Attributes:
        name: ``"spherical wrist"``, ``"spherical shoulder"``, ``"three parallel axes"``, ...
        summary: one line for people, e.g. ``"6R, three parallel axes (joints 2-4), closed-form IK: up to 8
            solutions"``.
        joints: the joints (1-based, base to tip) whose axes meet or are parallel.
        solutions: the most solutions a target has (before joint ranges of more than a turn add turns).
        reversed: solved on the chain read from the tool to the base.
        angle_off: the largest angle (radians) by which the axes miss the ideal family.
        distance_off: the largest distance (metres) by which they miss it.
    """

    name: str
    summary: str
    joints: tuple[int, ...]
    solutions: int
    reversed: bool
    angle_off: float
    distance_off: float


class Solutions(NamedTuple):
    """Every closed-form solution of each target, polished on the true chain.

    Attributes:
        theta: ``(..., K, m)`` joint values, radians, in ``(-pi, pi]``.
        valid: ``(..., K)`` the solution reaches the target on the true chain within the tolerance.
        singular: ``(..., K)`` the solution is at a singular configuration (``|det J_b|`` below
            ``SINGULAR * size^3``): there the solutions form a continuum and this is one representative.
        position_error: ``(..., K)`` metres; ``rotation_error``: ``(..., K)`` radians.
        branch: ``(K,)`` the label of each solution's branch (the same for every target).
    """

    theta: np.ndarray
    valid: np.ndarray
    singular: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    branch: tuple[str, ...]


# ---------------------------------------------------------------------------------------------- geometry
def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def _parallel_angle(w1, w2) -> float:
    """The angle between two axis directions, either sense: ``asin |w1 x w2|`` (0 for parallel)."""
    return float(np.arcsin(min(1.0, float(np.linalg.norm(np.cross(w1, w2))))))


def _meeting_point(ws, rs) -> tuple[np.ndarray, float]:
    """The least-squares point of lines ``(w_i, r_i)`` and the largest distance of a line from it."""
    A = np.zeros((3, 3))
    b = np.zeros(3)
    for w, r in zip(ws, rs, strict=True):
        P = np.eye(3) - np.outer(w, w)
        A += P
        b += P @ r
    c = np.linalg.lstsq(A, b, rcond=None)[0]
    gap = max(float(np.linalg.norm((np.eye(3) - np.outer(w, w)) @ (c - r))) for w, r in zip(ws, rs, strict=True))
    return c, gap


@dataclass(frozen=True)
class _Lines:
    """Joint axes ``w (m, 3)`` and points ``r (m, 3)``, home ``g (4, 4)``, in one reading of the chain."""

    w: np.ndarray
    r: np.ndarray
    home: np.ndarray

    def reversed(self) -> _Lines:
        """The chain read from the tool: joint ``k`` is ``-Ad_(g^-1)`` of joint ``m + 1 - k``, home ``g^-1``."""
        R, p = self.home[:3, :3], self.home[:3, 3]
        w = -(self.w[::-1] @ R)
        r = (self.r[::-1] - p) @ R
        return _Lines(w, r, se3.inverse(self.home))


class _Test:
    """The checks of one candidate family on one reading: how far each condition misses, in tolerances."""

    def __init__(self, lines: _Lines, angle_tol: float, distance_tol: float, rev: bool = False):
        self.lines = lines
        self.rev = rev
        self.angle_tol, self.distance_tol = angle_tol, distance_tol
        self.worst_angle = 0.0
        self.worst_distance = 0.0
        self.failures: list[str] = []

    def _label(self, idx) -> str:
        m = len(self.lines.w)
        return _names([m - 1 - i for i in idx] if self.rev else idx)

    def parallel(self, *idx: int) -> bool:
        w = self.lines.w
        angles = [_parallel_angle(w[idx[0]], w[i]) for i in idx[1:]]
        worst = max(angles)
        ok = worst <= self.angle_tol
        if ok:
            self.worst_angle = max(self.worst_angle, worst)
        else:
            self.failures.append(f"axes {self._label(idx)} are not parallel (off by {worst:.3g} rad)")
        return ok

    def meet(self, *idx: int) -> bool:
        w, r = self.lines.w, self.lines.r
        for a, b in zip(idx[:-1], idx[1:], strict=False):  # consecutive axes must cross (others may be collinear)
            if _parallel_angle(w[a], w[b]) <= 10 * self.angle_tol:
                self.failures.append(f"axes {self._label(idx)} do not meet in one point (axes "
                                     f"{self._label((a, b))} are parallel)")
                return False
        _, gap = _meeting_point(w[list(idx)], r[list(idx)])
        if len(idx) == 2:  # two lines: say how far apart they pass (twice the gap to the point between them)
            n = np.cross(w[idx[0]], w[idx[1]])
            gap = float(abs(np.dot(r[idx[1]] - r[idx[0]], n)) / np.linalg.norm(n))
        ok = gap <= self.distance_tol
        if ok:
            self.worst_distance = max(self.worst_distance, gap)
        else:
            what = "pass" if len(idx) == 2 else "miss a common point by"
            self.failures.append(f"axes {self._label(idx)} {what} {gap:.3g} m{' apart' if len(idx) == 2 else ''}")
        return ok


def _names(idx) -> str:
    n = [str(i + 1) for i in idx]
    return ", ".join(n[:-1]) + " and " + n[-1] if len(n) > 1 else n[0]


def _snap_parallel(w, idx):
    ref = w[idx[0]]
    mean = _unit(sum(w[i] * np.sign(np.dot(w[i], ref) or 1.0) for i in idx))
    for i in idx:
        w[i] = mean * np.sign(np.dot(w[i], ref) or 1.0)


def _snap_meet(w, r, idx):
    c, _ = _meeting_point(w[list(idx)], r[list(idx)])
    for i in idx:
        r[i] = c


# ---------------------------------------------------------------------------------------------- decomposition
@dataclass(frozen=True)
class Decomposition:
    """A chain's family and the ideal chain it is solved on (see :func:`decompose`)."""

    family: Family
    kind: str  # "wrist-parallel" | "wrist-shoulder" | "wrist-elbow" | "three-parallel"
    ideal: _Lines  # in the reading solved (reversed when family.reversed)
    true: Engine  # the chain as given, for polishing
    size: float
    branch: tuple[str, ...]


def chain_size(points, home) -> float:
    """``max(1 m, the farthest joint point or tool origin from the base at home)`` (as the numeric solver's)."""
    pts = np.vstack([np.asarray(points, dtype=float).reshape(-1, 3), np.asarray(home)[:3, 3][None]])
    return float(max(1.0, np.max(np.linalg.norm(pts, axis=-1))))


def decompose(axes, points, kinds, home, *, tol: float = DECOMPOSITION_TOL) -> Decomposition:
    """The closed-form family of the chain with these joints, or NoClosedForm saying why.

    Args:
        axes: ``(m, 3)`` unit joint axes at home (base frame), base to tip.
        points: ``(m, 3)`` a point on each axis.
        kinds: ``m`` joint kinds, ``"revolute" | "continuous" | "prismatic"``.
        home: ``(4, 4)`` the tool pose at home.
        tol: how far from ideal the axes may be: radians for directions, times the chain's size for metres.

    Raises:
        NoClosedForm: the chain fits none of the families (the message names the axes that would have to meet
            or be parallel, and by how much they miss); ScrewError: bad arrays or ``tol``.

    Example: the textbook elbow manipulator (MLS Example 3.2) has a spherical wrist, and axes 2 and 3 parallel.

        >>> from screwcli.kinematics import analytic
        >>> axes = [[0, 0, 1], [-1, 0, 0], [-1, 0, 0], [0, 0, 1], [-1, 0, 0], [0, 1, 0]]
        >>> points = [[0, 0, 1], [0, 0, 1], [0, 0.5, 1], [0, 1, 1], [0, 1, 1], [0, 1, 1]]
        >>> home = np.eye(4); home[:3, 3] = [0, 1, 1]
        >>> analytic.decompose(axes, points, ["revolute"] * 6, home).family.summary
        '6R, spherical wrist (joints 4-6), axes 2 and 3 parallel, closed-form IK: up to 8 solutions'
    """
    w = as_array(axes, (3,), "axes").reshape(-1, 3)
    m = len(w)
    r = as_array(points, (3,), "points").reshape(m, 3)
    home = as_array(home, (4, 4), "home")
    kinds = tuple(kinds)
    if len(kinds) != m:
        raise ScrewError(f"kinds has {len(kinds)} entries for {m} joints")
    if not (np.isfinite(tol) and tol >= 0):
        raise ScrewError(f"decomposition tol must be a finite number >= 0, got {tol!r}")
    w = _unit(w)
    size = chain_size(r, home)
    true = Engine(w, r, [k != "prismatic" for k in kinds], home)
    letters = "".join("P" if k == "prismatic" else "R" for k in kinds)
    if "P" in letters:
        raise NoClosedForm(f"{m} joints ({letters}): chains with prismatic joints have no closed-form family here yet")
    if m != 6:
        more = "a redundant arm: lock joints to leave six" if m > 6 else "fewer than six joints"
        raise NoClosedForm(f"{m}R, {more}; the closed form here solves six revolute joints")
    forward = _Lines(w.copy(), r.copy(), home)
    reasons: list[str] = []
    for lines, rev in ((forward, False), (forward.reversed(), True)):
        found = _classify(lines, tol, tol * size, rev, reasons)
        if found is not None:
            family, kind, ideal, branch = found
            return Decomposition(family, kind, ideal, true, size, branch)
    raise NoClosedForm("no closed form: " + "; ".join(dict.fromkeys(reasons)))


def _classify(lines: _Lines, angle_tol, distance_tol, rev: bool, reasons: list[str]):
    def label(i):  # joint i (0-based, this reading) as the chain's joint number
        return 6 - i if rev else i + 1

    def span(a, b):
        lo, hi = sorted((label(a), label(b)))
        return f"{lo}-{hi}"

    # spherical wrist (or, reversed, shoulder) at joints 4-6 of this reading
    t = _Test(lines, angle_tol, distance_tol, rev)
    if t.meet(3, 4, 5):
        w, r = lines.w.copy(), lines.r.copy()
        for kind, check, snap, how in (
            ("wrist-parallel", lambda: t.parallel(1, 2), lambda: _snap_parallel(w, [1, 2]), "parallel"),
            ("wrist-shoulder", lambda: t.meet(0, 1), lambda: _snap_meet(w, r, (0, 1)), "meeting"),
            ("wrist-elbow", lambda: t.meet(1, 2), lambda: _snap_meet(w, r, (1, 2)), "meeting"),
        ):
            if check():
                snap()
                _snap_meet(w, r, (3, 4, 5))
                name = "spherical shoulder" if rev else "spherical wrist"
                pair = {"wrist-parallel": (1, 2), "wrist-shoulder": (0, 1), "wrist-elbow": (1, 2)}[kind]
                a, b = sorted((label(pair[0]), label(pair[1])))
                summary = (f"6R, {name} (joints {span(3, 5)}), axes {a} and {b} {how}, "
                           "closed-form IK: up to 8 solutions")
                joints = tuple(sorted({label(i) for i in (3, 4, 5) + pair}))
                family = Family(name, summary, joints, 8, rev, t.worst_angle, t.worst_distance)
                first = {"wrist-parallel": ("shoulder", "elbow"), "wrist-shoulder": ("elbow", "shoulder"),
                         "wrist-elbow": ("shoulder", "elbow")}[kind]
                return family, kind, _Lines(w, r, lines.home), _labels(first + ("wrist",))
        reasons.extend(t.failures[-3:])
        reasons.append("the position of the " + ("shoulder" if rev else "wrist") + " centre needs axes "
                       + ("5 and 4 parallel, or 6 and 5 or 5 and 4 meeting" if rev else
                          "2 and 3 parallel, or 1 and 2 or 2 and 3 meeting") + " (a general 3R is not solved yet)")
    else:
        reasons.extend(t.failures)
    # three parallel axes (2, 3, 4 of this reading) and axes 5, 6 meeting
    t = _Test(lines, angle_tol, distance_tol, rev)
    if t.parallel(1, 2, 3) and t.meet(4, 5):
        w, r = lines.w.copy(), lines.r.copy()
        _snap_parallel(w, [1, 2, 3])
        _snap_meet(w, r, (4, 5))
        a, b = sorted((label(4), label(5)))
        summary = f"6R, three parallel axes (joints {span(1, 3)}), axes {a} and {b} meeting, " \
                  "closed-form IK: up to 8 solutions"
        joints = tuple(sorted({label(i) for i in (1, 2, 3, 4, 5)}))
        family = Family("three parallel axes", summary, joints, 8, rev, t.worst_angle, t.worst_distance)
        return family, "three-parallel", _Lines(w, r, lines.home), _labels(("shoulder", "wrist", "elbow"))
    reasons.extend(t.failures)
    return None


def _labels(names) -> tuple[str, ...]:
    """Branch ``k``'s label: the sign choice of each subproblem, bit ``len - 1 - i`` of ``k`` for name ``i``."""
    n = len(names)
    return tuple(" ".join(f"{names[i]}{'-' if (k >> (n - 1 - i)) & 1 else '+'}" for i in range(n))
                 for k in range(2 ** n))


# ---------------------------------------------------------------------------------------------- the closed forms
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
    """``theta_1..3 (N, 4, 3)`` that put the point ``c`` at ``y (N, 3)`` (4 = two choices by two)."""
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


def _spherical_wrist(d: Decomposition, T):
    """``theta (N, 8, 6)`` on the ideal chain with a spherical wrist at joints 4-6."""
    L = d.ideal
    w, r, g0 = L.w, L.r, L.home
    N = len(T)
    c = r[3]
    y = _apply(T @ se3.inverse(g0), c)
    th = np.zeros((N, 4, 2, 6))
    th[:, :, :, :3] = _position_3r(d.kind, w, r, c, y)[:, :, None, :]
    R123 = _rot(w[0], th[:, :, 0, 0]) @ _rot(w[1], th[:, :, 0, 1]) @ _rot(w[2], th[:, :, 0, 2])  # (N, 4, 3, 3)
    M = np.swapaxes(R123, -1, -2) @ (T[:, None, :3, :3] @ g0[:3, :3].T)  # R4 R5 R6
    s2 = _subproblem2(w[3], w[4], w[5], np.einsum("...ij,j->...i", M, w[5]), SUB_TOL)  # (N, 4, 2)
    th[..., 3], th[..., 4] = s2.theta1, s2.theta2
    v = _perpendicular(w[5])
    R45 = _rot(w[3], s2.theta1) @ _rot(w[4], s2.theta2)
    target = np.einsum("...ji,...jk,k->...i", R45, M[:, :, None], v)  # R5^T R4^T M v
    th[..., 5] = _subproblem1(w[5], v, target, SUB_TOL).theta
    return th.reshape(N, 8, 6)


def _three_parallel(d: Decomposition, T):
    """``theta (N, 8, 6)`` on the ideal chain with axes 2, 3, 4 parallel and 5, 6 meeting."""
    L = d.ideal
    w, r, g0 = L.w, L.r, L.home
    N = len(T)
    h = w[1]
    x = r[4]  # where axes 5 and 6 meet
    y = _apply(T @ se3.inverse(g0), x)  # = exp(xi1 t1) ... exp(xi4 t4) x
    s4 = _subproblem4(w[0], r[0], h, y - r[0], np.dot(h, x), SUB_TOL)
    t1 = -s4.theta  # (N, 2): h . exp(-xi1 t1) y = h . x
    Rd = T[:, :3, :3] @ g0[:3, :3].T  # R1 .. R6
    A = np.swapaxes(_rot(w[0], t1), -1, -2) @ Rd[:, None]  # R1^T Rd = R(h, t234) R5 R6,  (N, 2, 3, 3)
    # h . R5 R6 w6 = h . R5 w6 = h . A w6  (subproblem 4 with the axis 5 through the origin)
    s5 = _subproblem4(w[4], np.zeros(3), h, w[5], np.einsum("i,...ij,j->...", h, A, w[5]), SUB_TOL)
    t5 = s5.theta  # (N, 2, 2)
    # R6^T R5^T h = A^T h:  R6 (A^T h) = R5^T h
    Ath = np.einsum("...ji,j->...i", A, h)[:, :, None, :]
    R5 = _rot(w[4], t5)
    R5th = np.einsum("...ji,j->...i", R5, h)
    t6 = _subproblem1(w[5], np.broadcast_to(Ath, R5th.shape), R5th, SUB_TOL).theta
    # R(h, t234) = A R6^T R5^T: turn a vector v perpendicular to h
    v = _perpendicular(h)
    B = A[:, :, None] @ np.swapaxes(_rot(w[5], t6), -1, -2) @ np.swapaxes(R5, -1, -2)
    t234 = _angle(h, np.broadcast_to(v, B.shape[:-1]), B @ v)
    # exp(xi2 t2) exp(xi3 t3) r4 = exp(-xi1 t1) y - R(h, t234)(x - r4) =: z;  |exp(xi3 t3) r4 - r2| = |z - r2|
    z1 = _turn(w[0], r[0], -t1, y[:, None, :])  # (N, 2, 3)
    z = z1[:, :, None, :] - _rotate(h, t234, x - r[3])  # (N, 2, 2, 3): where r4 goes
    s3 = _subproblem3(w[2], r[3] - r[2], r[1] - r[2], np.linalg.norm(z - r[1], axis=-1), SUB_TOL)  # (N, 2, 2, 2)
    t3 = s3.theta
    e3 = _turn(w[2], r[2], t3, r[3])
    t2 = _angle(h, e3 - r[1], z[:, :, :, None, :] - r[1])
    t4 = t234[..., None] - t2 - t3
    th = np.zeros((N, 2, 2, 2, 6))
    th[..., 0] = t1[:, :, None, None]
    th[..., 1], th[..., 2], th[..., 3] = t2, t3, t4
    th[..., 4] = t5[..., None]
    th[..., 5] = t6[..., None]
    return th.reshape(N, 8, 6)


def _perpendicular(w) -> np.ndarray:
    a = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    return _unit(np.cross(w, a))


_SOLVERS = {"wrist-parallel": _spherical_wrist, "wrist-shoulder": _spherical_wrist, "wrist-elbow": _spherical_wrist,
            "three-parallel": _three_parallel}


def ideal(d: Decomposition, target) -> np.ndarray:
    """The closed-form solutions on the ideal chain, unpolished: ``(..., 4, 4) -> (..., K, m)``, in ``(-pi, pi]``.

    Where a subproblem has no solution its least-squares angle is used, so every entry is finite.
    """
    T = np.asarray(target, dtype=np.float64)
    batch = T.shape[:-2]
    T = T.reshape(-1, 4, 4)
    if d.family.reversed:
        th = _SOLVERS[d.kind](d, se3.inverse(T, check=False))[..., ::-1]
    else:
        th = _SOLVERS[d.kind](d, T)
    th = wrap_angle(np.where(np.isfinite(th), th, 0.0))
    return th.reshape(batch + th.shape[-2:])


def solve(d: Decomposition, target, *, tol=None) -> Solutions:
    """Every closed-form solution of each target, polished on the true chain.

    Args:
        d: the chain's :class:`Decomposition`.
        target: ``(..., 4, 4)`` poses of the tool in the base frame.
        tol: ``(metres, radians)`` a solution must reach; default ``TOL * size`` and ``TOL``.

    Returns:
        :class:`Solutions`, ``K`` = ``d.family.solutions``; branch ``k`` is the same sign choice of every
        subproblem for every target, so solution ``k`` of neighbouring targets lies on the same branch.
    """
    T = np.asarray(target, dtype=np.float64)
    batch = T.shape[:-2]
    T = T.reshape(-1, 4, 4)
    tol_p, tol_r = (TOL * d.size, TOL) if tol is None else tol
    th = ideal(d, T)
    N, K, m = th.shape
    flat = th.reshape(N * K, m)
    TT = np.repeat(T, K, axis=0)
    # A slot the ideal chain misses by far more than the chain is off its ideal family has no solution near it
    # (a subproblem without one gave its least-squares angle): it is not polished, and stays invalid.
    off = max(d.family.angle_off, d.family.distance_off / d.size)
    reach = max(1e-3, 1e3 * off)
    q, perr, rerr, J = _polish(d.true, flat, TT, tol_p, tol_r, (reach * d.size, reach))
    ok = (perr <= tol_p) & (rerr <= tol_r)
    det = np.abs(np.linalg.det(J))
    singular = det <= SINGULAR * d.size ** 3
    shape = batch + (K,)
    return Solutions(wrap_angle(q).reshape(shape + (m,)), ok.reshape(shape), singular.reshape(shape),
                     perr.reshape(shape), rerr.reshape(shape), d.branch)


def body_error(g, T):
    """``(V_b = log(g^-1 T)^vee (N, 6), |p_T - p| (N,), the rotation angle of R^T R_T (N,))`` (MLS sec. 2.3.2)."""
    E = se3.inverse(np.asarray(g), check=False) @ T
    xi, th = se3.log(E)
    R = E[:, :3, :3]
    s = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=-1)
    angle = np.arctan2(0.5 * np.linalg.norm(s, axis=-1), 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0))
    return xi * th[:, None], np.linalg.norm(E[:, :3, 3], axis=-1), angle


def _polish(engine: Engine, q, T, tol_p, tol_r, reach=(np.inf, np.inf)):
    """Damped Newton steps ``dq = J^T (J J^T + lambda s I)^-1 V_b`` on the true chain from ``q (N, m)``, each
    target until it is within the tolerance, keeping the best: ``(q, position error, rotation error, J_b at q)``.

    ``lambda`` starts at ``1e-12`` (Newton's step: from the ideal chain's solution it converges in one or two) and
    grows tenfold after a step that does not lower the error (near a singularity, where Newton's step
    overshoots), shrinking again after one that does; a target stops at ``POLISH_ITER`` steps or when no
    damping up to ``1e2`` helps. Slots farther than ``reach`` (metres, radians) from their target are left as they
    are."""
    q = np.array(q)
    g, J = engine.fk_jacobian(q, "body")
    e, perr, rerr = body_error(g, T)
    J = np.array(J)
    lam = np.full(len(q), 1e-12)
    live = np.flatnonzero(((perr > tol_p) | (rerr > tol_r)) & (perr <= reach[0]) & (rerr <= reach[1]))
    for _ in range(POLISH_ITER):
        if live.size == 0:
            break
        Jl = J[live]
        A = Jl @ np.swapaxes(Jl, -1, -2)
        scale = np.trace(A, axis1=-2, axis2=-1) / 6.0
        x = np.linalg.solve(A + (lam[live] * scale)[:, None, None] * np.eye(6), e[live][..., None])
        dq = (np.swapaxes(Jl, -1, -2) @ x)[..., 0]
        dq = np.where(np.isfinite(dq), dq, 0.0)
        qn = q[live] + dq
        gn, Jn = engine.fk_jacobian(qn, "body")
        en, pn, rn = body_error(gn, T[live])
        better = np.maximum(pn / tol_p, rn / tol_r) < np.maximum(perr[live] / tol_p, rerr[live] / tol_r)
        take = live[better]
        q[take], e[take], J[take], perr[take], rerr[take] = qn[better], en[better], Jn[better], pn[better], rn[better]
        lam[live] = np.where(better, np.maximum(lam[live] * 0.1, 1e-12), lam[live] * 10.0)
        live = live[((perr[live] > tol_p) | (rerr[live] > tol_r)) & (lam[live] <= 1e2)]
    return q, perr, rerr, J


# ---------------------------------------------------------------------------------------------- joint ranges
def representatives(theta, valid, lower, upper, wrap, *, unique: bool = False):
    """The solutions within the joint ranges: ``(q (..., K R, n), within (..., K R), slot (K R,))``.

    ``theta (..., K, n)`` are solutions in ``(-pi, pi]`` for the joints with ``wrap`` (revolute ones; the
    others are kept as they are). A revolute joint whose range ``[lower, upper]`` spans more than a turn
    reaches the same pose at ``theta + 2 pi k`` for every ``k`` that stays within it: without ``unique`` each
    solution gives one slot per choice of those turns (``R = prod_j ceil((upper_j - lower_j) / 2 pi)`` over such
    joints; slot ``k R + t``, the turns ``t`` in lexicographic order, the ``i``-th smallest angle within the range
    for digit ``i``); with ``unique`` one slot per solution, the representative nearest 0. ``within`` is
    ``valid`` and every joint within its range; where a slot has no representative in range, ``q`` holds the
    one nearest the range. ``slot`` gives the solution (``0 .. K - 1``) each slot came from.

    Example: a joint of range ``[-2 pi, 2 pi]`` reaches 1 rad at 1 and at ``1 - 2 pi``.

        >>> from screwcli.kinematics import analytic
        >>> q, ok, slot = analytic.representatives([[[1.0]]], [[True]], [-2 * np.pi], [2 * np.pi], [True])
        >>> q[..., 0].round(4), ok, slot
        (array([[-5.2832,  1.    ]]), array([[ True,  True]]), array([0, 0]))
    """
    theta = np.asarray(theta, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool)
    lo = np.asarray(lower, dtype=np.float64)
    hi = np.asarray(upper, dtype=np.float64)
    wrap = np.asarray(wrap, dtype=bool)
    K, n = theta.shape[-2:]
    turn = 2.0 * np.pi
    finite = wrap & np.isfinite(lo) & np.isfinite(hi)
    if unique:
        counts = np.ones(n, dtype=int)
    else:
        counts = np.where(finite, np.maximum(1, np.ceil((np.where(finite, hi - lo, 0.0) - 1e-12) / turn)), 1)
        counts = counts.astype(int)
    R = int(np.prod(counts))
    digits = np.array(np.unravel_index(np.arange(R), counts)).T if n else np.zeros((1, 0), dtype=int)  # (R, n)
    base = theta[..., :, None, :]  # (..., K, 1, n)
    if unique:
        # the representative nearest 0 within the range: theta itself, else a turn towards the range
        inside = lo - 1e-12 <= base
        inside &= base <= hi + 1e-12
        up = base + turn
        down = base - turn
        q = np.where(inside | ~finite, base,
                     np.where((lo <= up) & (up <= hi), up, np.where((lo <= down) & (down <= hi), down, base)))
    else:
        lo0 = np.where(finite, lo, 0.0)
        first = lo0 + np.remainder(base - lo0, turn)  # the smallest angle >= lower
        q = np.where(finite, first + turn * digits, base)  # (..., K, R, n)
    within = np.all(~finite | ((q >= lo - 1e-12) & (q <= hi + 1e-12)), axis=-1)
    # joints with a range in one direction only, or prismatic: as they are, checked against their limits
    within &= np.all(finite | ~np.isfinite(lo) | (q >= lo - 1e-12), axis=-1)
    within &= np.all(finite | ~np.isfinite(hi) | (q <= hi + 1e-12), axis=-1)
    shape = theta.shape[:-2] + (K * R, n)
    ok = valid[..., :, None] & within
    return q.reshape(shape), ok.reshape(shape[:-1]), np.repeat(np.arange(K), R)

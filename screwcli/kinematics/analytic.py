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

Chains of fewer than six joints, or with prismatic joints, are solved by :mod:`.families_small` (which
:func:`decompose` calls); other chains (a redundant one, a general 6R) are not solved: :func:`decompose` says
why (which axes would have to meet or be parallel, and by how much they miss).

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
from ..constants import DECOMPOSITION_TOL  # radians for directions; times the chain's size, metres, for distances
from ..errors import ScrewError
from ..lie import se3
from . import families6r
from .engine import Engine
from .ik import _step as ik_step
from .ik import body_error as ik_body_error
from .registry import (
    SEARCHES,  # IK-Geo's 1-D searches, for 6R chains no closed form fits (search.py's classify)
    SMALL_CHAINS,  # the decompose of small and prismatic chains (families_small's)
)
from .subproblems import wrap_angle

__all__ = ["DECOMPOSITION_TOL", "Decomposition", "Family", "NoClosedForm", "Solutions", "chain_size", "decompose",
           "ideal", "representatives", "solve"]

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
        matches: the part of the target the closed form solves (``"the pose"`` for six joints; a chain of
            fewer reaches the rest only where the target is consistent, see :mod:`.families_small`).
    """

    name: str
    summary: str
    joints: tuple[int, ...]
    solutions: int
    reversed: bool
    angle_off: float
    distance_off: float
    matches: str = "the pose"


class Solutions(NamedTuple):
    """Every closed-form solution of each target, polished on the true chain.

    Attributes:
        theta: ``(..., K, m)`` joint values, radians, in ``(-pi, pi]``.
        valid: ``(..., K)`` the solution reaches the target on the true chain within the tolerance.
        singular: ``(..., K)`` the solution is at a singular configuration (``|det J_b|`` below
            ``SINGULAR * size^3``): there the solutions form a continuum and this is one representative.
        position_error: ``(..., K)`` metres; ``rotation_error``: ``(..., K)`` radians.
        branch: ``(K,)`` the label of each solution's branch (the same for every target).
        free: ``(..., K, m)`` where ``singular``, the joints free to move there (:func:`free_joints`); False
            elsewhere.
    """

    theta: np.ndarray
    valid: np.ndarray
    singular: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    branch: tuple[str, ...]
    free: np.ndarray | None = None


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
    if ("P" in letters or m < 6) and m <= 6 and SMALL_CHAINS:  # fewer joints, prismatic ones: families_small
        return SMALL_CHAINS[0](w, r, kinds, home, tol=tol, size=size, true=true)
    if m != 6:
        what = f"{m} joints ({letters})" if "P" in letters else f"{m}R"
        raise NoClosedForm(f"{what}, a redundant arm: lock joints to leave six; the closed form here solves six "
                           "joints or fewer")
    forward = _Lines(w.copy(), r.copy(), home)
    reasons: list[str] = []
    readings = ((forward, False), (forward.reversed(), True))
    for lines, rev in readings:
        found = _classify(lines, tol, tol * size, rev, reasons)
        if found is not None:
            family, kind, ideal, branch = found
            return Decomposition(family, kind, ideal, true, size, branch)
    extra = families6r.classify(readings, lambda lines, rev: _Test(lines, tol, tol * size, rev), _snap_parallel,
                                _snap_meet)  # subproblems 5 and 6, and the other families EAIK solves
    if extra is not None:
        family = Family(extra.name, extra.summary, extra.joints, 8, extra.reversed, extra.test.worst_angle,
                        extra.test.worst_distance)
        return Decomposition(family, extra.kind, extra.ideal, true, size, extra.branch)
    for search in SEARCHES:
        found = search(readings, lambda lines, rev: _Test(lines, tol, tol * size, rev), _snap_parallel, _snap_meet)
        if found is not None:
            family = Family(found.name, found.summary, found.joints, found.solutions, found.reversed,
                            found.test.worst_angle, found.test.worst_distance)
            return Decomposition(family, found.kind, found.ideal, true, size, found.branch)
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
        reasons.extend(t.failures[-3:])  # never said: a general 3R position is subproblem 5's (families6r)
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
# Batch-last throughout: a vector is ``(3, ...)`` with the targets on the last axis and the branches before it,
# so every numpy call runs over long contiguous rows; a vector of the chain (an axis, a point) is ``(3,)``, and
# its dot and cross products with a batch are a small matrix product (np.tensordot).
def _skew(w) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _col(v, x):
    """The chain's vector ``v (3,)`` shaped to broadcast against the batch vector ``x (3, ...)``."""
    return np.reshape(v, (3,) + (1,) * (np.ndim(x) - 1))


def _dot(a, b):
    """``a . b`` of two batch vectors ``(3, ...)``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(x):
    return np.sqrt(_dot(x, x))


def _rotate(w, c, s, x):
    """``exp(hat(omega) theta) x`` (Rodrigues) for the axis ``omega (3,)``, ``cos``, ``sin`` of ``theta`` (broadcasting
    against ``x[0]``) and ``x``: a batch vector ``(3, ...)`` or the chain's ``(3,)`` (then ``(3,) + theta's shape``)."""
    if np.ndim(x) == 1:
        along = np.dot(w, x) * w
        return (np.multiply.outer(x - along, c) + np.multiply.outer(np.cross(w, x), s)
                + along.reshape((3,) + (1,) * np.ndim(c)))
    wx = np.tensordot(w, x, 1)
    return x * c + np.tensordot(_skew(w), x, 1) * s + _col(w, x) * (wx * (1.0 - c))


def _turn(w, r, theta, x):
    """``exp(xi theta) x`` for the axis ``(omega, r)``: ``x`` a batch vector or the chain's point."""
    nd = max(np.ndim(x) - 1, np.ndim(theta))
    return r.reshape((3,) + (1,) * nd) + _rotate(w, np.cos(theta), np.sin(theta), x - _col(r, x))


def _plane(w):
    """``(e1, e2)``: unit vectors with ``e1, e2, omega`` a right-handed frame."""
    e1 = _perpendicular(w)
    return np.array([e1, np.cross(w, e1)])


def _angle(w, u, v):
    """The angle about ``omega`` from ``u`` to ``v``, projected on the plane of the axis (the subproblems'
    ``atan2(omega^T (u' x v'), u'^T v')``, from the coordinates of ``u``, ``v`` in that plane)."""
    u1, u2 = np.tensordot(_plane(w), u, 1)
    v1, v2 = np.tensordot(_plane(w), v, 1)
    return np.arctan2(u1 * v2 - u2 * v1, u1 * v1 + u2 * v2)


def _sp4(w, r, h, u, d, axis):
    """Subproblem 4: both ``theta`` with ``h . exp(xi theta) p = d``, ``u = p - r``, stacked at ``axis``."""
    hw = float(np.dot(h, w))
    A = np.tensordot(h - hw * w, u, 1)
    B = np.tensordot(np.cross(h, w), u, 1)  # h . (omega x u)
    C = d - np.dot(h, r) - hw * np.tensordot(w, u, 1)
    return _cosine_pair(A, B, C, axis)


def _cosine_pair(A, B, C, axis):
    """Both ``theta`` with ``A cos theta + B sin theta = C`` (the least-squares one twice where none; 0 where
    ``A = B = 0``), stacked at ``axis``."""
    rho = np.hypot(A, B)
    phi = np.arccos(np.clip(C / np.where(rho > 0, rho, 1.0), -1.0, 1.0))
    base = np.arctan2(B, A)
    return np.stack(np.broadcast_arrays(np.where(rho > 0, base + phi, 0.0), np.where(rho > 0, base - phi, 0.0)),
                    axis)


def _sp3(w, u, v, delta, axis):
    """Subproblem 3: both ``theta`` with ``|v - exp(hat(omega) theta) u| = delta`` (``u``, ``v`` from the axis's
    point), stacked at ``axis``."""
    u1, u2 = np.tensordot(_plane(w), u, 1)
    v1, v2 = np.tensordot(_plane(w), v, 1)
    theta0 = np.arctan2(u1 * v2 - u2 * v1, u1 * v1 + u2 * v2)
    height = np.abs(np.tensordot(w, u, 1) - np.tensordot(w, v, 1))
    d1 = np.sqrt(np.maximum((delta - height) * (delta + height), 0.0))
    a, b = np.hypot(u1, u2), np.hypot(v1, v2)
    ab = a * b
    gap = np.abs(a - b)  # the cosine rule in half-angle form, exact for small angles (as subproblem 3)
    half = np.sqrt(np.maximum((d1 - gap) * (d1 + gap), 0.0) / np.where(ab > 0, 4.0 * ab, 1.0))
    phi = np.where(ab > 0, 2.0 * np.arcsin(np.minimum(half, 1.0)), 0.0)
    return np.stack(np.broadcast_arrays(theta0 + phi, theta0 - phi), axis)


def _sp2(w1, w2, u, v, axis):
    """Subproblem 2 for axes through one point: both ``(theta1, theta2)`` with ``exp(w1 theta1) exp(w2 theta2) u
    = v``, each stacked at ``axis``."""
    w12 = float(np.dot(w1, w2))
    along = np.tensordot(w2, u, 1)
    A = np.tensordot(w1, u, 1) - along * w12
    B = np.tensordot(np.cross(w1, w2), u, 1)  # w1 . (w2 x u)
    C = np.tensordot(w1, v, 1) - along * w12
    t2 = _cosine_pair(A, B, C, axis)
    x = np.expand_dims(u, axis + 1) if np.ndim(u) > 1 else u
    c = _rotate(w2, np.cos(t2), np.sin(t2), x)
    t1 = _angle(w1, c, np.expand_dims(v, axis + 1))
    return t1, t2


def _targets(T, g0, x):
    """``(R (3, 3, N), y (3, N))``: the targets' rotations and ``T g0^-1 x`` (where the point ``x`` of the tool at
    home goes), batch-last."""
    R = np.ascontiguousarray(np.transpose(T[:, :3, :3], (1, 2, 0)))
    G = se3.inverse(g0, check=False)
    a = G[:3, :3] @ x + G[:3, 3]
    y = R[:, 0] * a[0] + R[:, 1] * a[1] + R[:, 2] * a[2] + T[:, :3, 3].T
    return R, y


def _times(R, x):
    """``R x`` for rotations ``R (3, 3, N)`` and a batch vector ``x (3, ..., N)`` or the chain's ``(3,)``."""
    Rx = R.reshape((3, 3) + (1,) * max(0, np.ndim(x) - 2) + R.shape[-1:])
    return Rx[:, 0] * x[0] + Rx[:, 1] * x[1] + Rx[:, 2] * x[2]


def _times_t(R, x):
    """``R^T x`` for rotations ``R (3, 3, N)`` and a batch vector ``x (3, ..., N)``."""
    return np.stack([R[0, j] * x[0] + R[1, j] * x[1] + R[2, j] * x[2] for j in range(3)])


def _position_3r(kind, w, r, c, y):
    """``theta_1..3 (3, 4, N)`` that put the point ``c`` at ``y (3, N)`` (4 = two choices by two)."""
    N = y.shape[-1]
    th = np.empty((3, 2, 2, N))
    if kind == "wrist-parallel":  # h2 . exp(-xi1 t1) y = h2 . c  (axes 2, 3 keep heights along h2)
        t1 = -_sp4(w[0], r[0], w[1], y - r[0][:, None], np.dot(w[1], c), 0)  # (2, N)
        z = _turn(w[0], r[0], -t1, y[:, None])  # (3, 2, N) = exp(xi2 t2) exp(xi3 t3) c
        t3 = _sp3(w[2], c - r[2], r[1] - r[2], _norm(z - r[1][:, None, None]), 1)  # (2, 2, N)
        e3c = _turn(w[2], r[2], t3, c)  # (3, 2, 2, N)
        t2 = _angle(w[1], e3c - r[1][:, None, None, None], (z - r[1][:, None, None])[:, :, None])
        th[0], th[1], th[2] = t1[:, None], t2, t3
    elif kind == "wrist-shoulder":  # axes 1, 2 meet at s: |exp(xi3 t3) c - s| = |y - s|, then subproblem 2
        s = r[0]
        t3 = _sp3(w[2], c - r[2], s - r[2], _norm(y - s[:, None]), 0)  # (2, N)
        e3c = _turn(w[2], r[2], t3, c)  # (3, 2, N)
        t1, t2 = _sp2(w[0], w[1], e3c - s[:, None, None], (y - s[:, None])[:, None], 1)  # (2, 2, N)
        th[0], th[1], th[2] = t1, t2, t3[:, None]
    else:  # "wrist-elbow": axes 2, 3 meet at s: |y - exp(xi1 t1) s| = |c - s|, then subproblem 2
        s = r[1]
        t1 = _sp3(w[0], s - r[0], y - r[0][:, None], np.full(N, np.linalg.norm(c - s)), 0)  # (2, N)
        z = _turn(w[0], r[0], -t1, y[:, None])  # (3, 2, N)
        t2, t3 = _sp2(w[1], w[2], c - s, z - s[:, None, None], 1)  # (2, 2, N)
        th[0], th[1], th[2] = t1[:, None], t2, t3
    return th.reshape(3, 4, N)


def _undo(w, th, x):
    """``R_k^T ... R_1^T x`` for the rotations ``R_i`` about ``w[i]`` by ``th[i]``, ``x`` a batch vector."""
    for wi, ti in zip(w, th, strict=True):
        x = _rotate(wi, np.cos(ti), -np.sin(ti), x)
    return x


def _spherical_wrist(d: Decomposition, T):
    """``theta (6, 8, N)`` on the ideal chain with a spherical wrist at joints 4-6."""
    L = d.ideal
    w, r, g0 = L.w, L.r, L.home
    N = len(T)
    R, y = _targets(T, g0, r[3])
    th = np.empty((6, 4, 2, N))
    position = families6r.POSITIONS.get(d.kind)  # the position stages of subproblem 5 and of axes 1 || 2
    if position is None:
        p = _position_3r(d.kind, w, r, r[3], y)  # (3, 4, N)
    else:
        p = np.ascontiguousarray(np.transpose(position(d, T), (2, 1, 0)))
    th[:3] = p[:, :, None]
    # the wrist's rotation M = R4 R5 R6 = (R1 R2 R3)^T R_T R0^T; subproblem 2 for M w6, then 1 for M v
    R0 = g0[:3, :3]
    v = _perpendicular(w[5])
    Mw, Mv = (_undo(w[:3], p, _times(R, R0.T @ x)[:, None]) for x in (w[5], v))
    t4, t5 = _sp2(w[3], w[4], w[5], Mw, 1)  # (4, 2, N)
    th[3], th[4] = t4, t5
    target = _undo(w[3:5], (t4, t5), Mv[:, :, None])  # R5^T R4^T M v
    th[5] = _angle(w[5], v, target)
    return th.reshape(6, 8, N)


def _three_parallel(d: Decomposition, T):
    """``theta (6, 8, N)`` on the ideal chain with axes 2, 3, 4 parallel and 5, 6 meeting."""
    L = d.ideal
    w, r, g0 = L.w, L.r, L.home
    N = len(T)
    h = w[1]
    x = r[4]  # where axes 5 and 6 meet
    R, y = _targets(T, g0, x)  # y = exp(xi1 t1) ... exp(xi4 t4) x
    u = y - r[0][:, None]
    t1 = -_sp4(w[0], r[0], h, u, np.dot(h, x), 0)  # (2, N): h . exp(-xi1 t1) y = h . x
    c1, s1 = np.cos(t1), np.sin(t1)
    R0 = g0[:3, :3]
    # A = R1^T R_T R0^T = R(h, t234) R5 R6;  A^T h = R0 R_T^T R1 h
    Ath = np.tensordot(R0, _times_t(R, _rotate(w[0], c1, s1, h)), 1)  # (3, 2, N)
    # h . R5 R6 w6 = h . R5 w6 = h . A w6  (subproblem 4 with the axis 5 through the origin)
    t5 = _sp4(w[4], np.zeros(3), h, w[5], np.tensordot(w[5], Ath, 1), 1)  # (2, 2, N)
    c5, s5 = np.cos(t5), np.sin(t5)
    # R6^T R5^T h = A^T h:  R6 (A^T h) = R5^T h
    t6 = _angle(w[5], Ath[:, :, None], _rotate(w[4], c5, -s5, h))  # (2, 2, N)
    # R(h, t234) = A R6^T R5^T: turn a vector v perpendicular to h
    v = _perpendicular(h)
    Bv = _rotate(w[5], np.cos(t6), -np.sin(t6), _rotate(w[4], c5, -s5, v))  # R6^T R5^T v, (3, 2, 2, N)
    Bv = _rotate(w[0], c1[:, None], -s1[:, None], _times(R, np.tensordot(R0.T, Bv, 1)))  # A R6^T R5^T v
    t234 = np.arctan2(np.tensordot(np.cross(h, v), Bv, 1), np.tensordot(v, Bv, 1))  # the angle about h from v
    # exp(xi2 t2) exp(xi3 t3) r4 = exp(-xi1 t1) y - R(h, t234)(x - r4) =: z;  |exp(xi3 t3) r4 - r2| = |z - r2|
    z1 = r[0][:, None, None] + _rotate(w[0], c1, -s1, u[:, None])  # (3, 2, N)
    z = z1[:, :, None] - _rotate(h, np.cos(t234), np.sin(t234), x - r[3])  # (3, 2, 2, N): where r4 goes
    zr = z - r[1][:, None, None, None]
    t3 = _sp3(w[2], r[3] - r[2], r[1] - r[2], _norm(zr), 2)  # (2, 2, 2, N)
    e3 = _turn(w[2], r[2], t3, r[3]) - r[1][:, None, None, None, None]
    t2 = _angle(h, e3, zr[:, :, :, None])
    th = np.empty((6, 2, 2, 2, N))
    th[0] = t1[:, None, None]
    th[1], th[2], th[3] = t2, t3, t234[:, :, None] - t2 - t3
    th[4] = t5[:, :, None]
    th[5] = t6[:, :, None]
    return th.reshape(6, 8, N)


def _parallel_first_three(d: Decomposition, T):
    """``theta (6, 8, N)`` on the ideal chain with axes 1, 2, 3 parallel and 5, 6 meeting (families6r's family,
    batch-last: the same subproblems in the same order, branches ``wrist flip elbow``)."""
    L = d.ideal
    w, r, g0 = L.w, L.r, L.home
    h = w[0]
    x = r[4]  # where axes 5 and 6 meet
    R, y = _targets(T, g0, x)  # y = e1 e2 e3 e4 x; its height along h is set by theta_4 alone
    t4 = _sp4(w[3], r[3], h, x - r[3], np.tensordot(h, y, 1), 0)  # (2, N)
    c4, s4 = np.cos(t4), np.sin(t4)
    R0 = g0[:3, :3]
    Rth = np.tensordot(R0, np.tensordot(h, R, (0, 0)), 1)  # (R_T R0^T)^T h = R6^T R5^T R4^T h, (3, N)
    R4th = _rotate(w[3], c4, -s4, h)  # R4^T h, (3, 2, N)
    # w5 . R6 (R^T h) = w5 . R4^T h: subproblem 4 on the direction R^T h about axis 6
    t6 = _sp4(w[5], np.zeros(3), w[4], Rth, np.tensordot(w[4], R4th, 1), 1)  # (2, 2, N)
    c6, s6 = np.cos(t6), np.sin(t6)
    v6 = _rotate(w[5], c6, s6, Rth[:, None, None])  # R6 R^T h
    t5 = _angle(w[4], v6, R4th[:, :, None])  # R5 v6 = R4^T h
    c5, s5 = np.cos(t5), np.sin(t5)
    v = _perpendicular(h)  # R(h, t123) = R R6^T R5^T R4^T: turn v
    Bv = _rotate(w[5], c6, -s6, _rotate(w[4], c5, -s5, _rotate(w[3], c4, -s4, v)[:, :, None]))
    Bv = _times(R, np.tensordot(R0.T, Bv, 1))  # (3, 2, 2, N)
    t123 = np.arctan2(np.tensordot(np.cross(h, v), Bv, 1), np.tensordot(v, Bv, 1))
    x4 = _turn(w[3], r[3], t4, x)  # (3, 2, N)
    z = y[:, None, None] - _rotate(h, np.cos(t123), np.sin(t123), (x4 - r[2][:, None, None])[:, :, None])  # e1 e2 r3
    zr = z - r[0][:, None, None, None]
    t2 = _sp3(w[1], r[2] - r[1], r[0] - r[1], _norm(zr), 2)  # (2, 2, 2, N)
    e2 = _turn(w[1], r[1], t2, r[2]) - r[0][:, None, None, None, None]
    t1 = _angle(h, e2, zr[:, :, :, None])
    th = np.empty((6, 2, 2, 2, t4.shape[-1]))
    th[0], th[1], th[2] = t1, t2, t123[:, :, None] - t1 - t2
    th[3] = t4[:, None, None]
    th[4], th[5] = t5[:, :, None], t6[:, :, None]
    return th.reshape(6, 8, -1)


def _perpendicular(w) -> np.ndarray:
    a = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    return _unit(np.cross(w, a))


# batch-first solvers, (N, 4, 4) -> (N, K, m), a family's kind to its solver (families6r's), and batch-last ones,
# (N, 4, 4) -> (m, K, N), preferred where a kind has one
_SOLVERS: dict = dict(families6r.SOLVERS)
_SOLVERS_LAST = {"wrist-parallel": _spherical_wrist, "wrist-shoulder": _spherical_wrist,
                 "wrist-elbow": _spherical_wrist, "three-parallel": _three_parallel,
                 "wrist-first-parallel": _spherical_wrist, "wrist-three-circles": _spherical_wrist,
                 "parallel-first-three": _parallel_first_three}


def _ideal_last(d: Decomposition, T) -> np.ndarray:
    """The closed-form solutions on the ideal chain for targets ``T (N, 4, 4)``, batch-last: ``(m, K, N)``,
    wrapped to ``(-pi, pi]``, every entry finite."""
    if d.family.reversed:
        T = se3.inverse(T, check=False)
    fast = _SOLVERS_LAST.get(d.kind)
    if fast is not None:
        th = fast(d, T)
    else:  # a solver written batch-first, (N, K, m)
        th = np.ascontiguousarray(np.transpose(_SOLVERS[d.kind](d, T), (2, 1, 0)))
    if d.family.reversed:
        th = th[::-1]
    return wrap_angle(np.where(np.isfinite(th), th, 0.0))


def ideal(d: Decomposition, target) -> np.ndarray:
    """The closed-form solutions on the ideal chain, unpolished: ``(..., 4, 4) -> (..., K, m)``, in ``(-pi, pi]``.

    Where a subproblem has no solution its least-squares angle is used, so every entry is finite.
    """
    if hasattr(d, "ideal_solutions"):  # a small or prismatic chain's (families_small)
        return d.ideal_solutions(target)
    T = np.asarray(target, dtype=np.float64)
    batch = T.shape[:-2]
    th = _ideal_last(d, T.reshape(-1, 4, 4))
    return np.transpose(th, (2, 1, 0)).reshape(batch + th.shape[1::-1])


def solve(d: Decomposition, target, *, tol=None) -> Solutions:
    """Every closed-form solution of each target, polished on the true chain.

    Args:
        d: the chain's :class:`Decomposition`.
        target: ``(..., 4, 4)`` poses of the tool in the base frame.
        tol: ``(metres, radians)`` a solution must reach; default ``TOL * size`` and ``TOL``.

    Returns:
        :class:`Solutions`, ``K`` = ``d.family.solutions``; branch ``k`` is the same sign choice of every
        subproblem for every target, so solution ``k`` of neighbouring targets lies on the same branch. A
        solution two slots reach (within 1e-6 rad on every joint) is valid in the first of them only.

    Every solution of the ideal chain is checked on the true chain by one batched forward kinematics (and
    Jacobian, for ``singular``); only those that miss the target by more than the tolerance are polished by
    Newton steps (:func:`_polish`): on a chain that is ideal to rounding (most URDFs) that is none of the
    solutions, and on a calibrated one every one.
    """
    if hasattr(d, "solve"):  # a small or prismatic chain's (families_small)
        return d.solve(target, tol=tol)
    T = np.asarray(target, dtype=np.float64)
    batch = T.shape[:-2]
    T = T.reshape(-1, 4, 4)
    tol_p, tol_r = (TOL * d.size, TOL) if tol is None else tol
    th = _ideal_last(d, T)  # (m, K, N)
    m, K, N = th.shape
    q = th.reshape(m, K * N).T  # (K N, m), row k N + i: solution k of target i
    g, J = _kinematics(d.true, q, "spatial")
    g = g.reshape(4, 4, K, N)
    Tl = np.ascontiguousarray(np.transpose(T, (1, 2, 0)))[:, :, None, :]  # (4, 4, 1, N)
    perr, rerr = _pose_errors(g, Tl)  # (K, N)
    perr, rerr = perr.reshape(-1), rerr.reshape(-1)
    det = _det(J)
    # A slot the ideal chain misses by far more than the chain is off its ideal family has no solution near it
    # (a subproblem without one gave its least-squares angle): it is not polished, and stays invalid.
    off = max(d.family.angle_off, d.family.distance_off / d.size)
    reach = max(1e-3, 1e3 * off)
    live = np.flatnonzero(((perr > tol_p) | (rerr > tol_r)) & (perr <= reach * d.size) & (rerr <= reach))
    theta = np.transpose(th, (2, 1, 0))  # (N, K, m) view
    if live.size:
        i, k = live % N, live // N
        ql, pl, rl, Jl = _polish(d.true, q[live], T[i], tol_p, tol_r, (reach * d.size, reach))
        theta = np.array(theta)
        theta[i, k] = wrap_angle(ql)
        perr[live], rerr[live] = pl, rl
        det[live] = _det(Jl)
    ok = (perr <= tol_p) & (rerr <= tol_r)
    singular = det <= SINGULAR * d.size ** 3
    shape = batch + (K,)
    # a solution found by two slots (two branches merging, or a root of subproblem 5 or 6 off the unit circle
    # polished onto another's solution) is valid in the first only: one solution, listed once
    okn = ok.reshape(K, N)
    tl = np.transpose(theta, (2, 1, 0))  # (m, K, N), in (-pi, pi]
    for k in range(1, K):
        for j in range(k):
            idx = np.flatnonzero(okn[j] & okn[k])
            for c in range(m):  # the targets where the two agree on every joint so far (few after the first)
                if idx.size == 0:
                    break
                gap = np.abs(tl[c, k, idx] - tl[c, j, idx])
                idx = idx[np.minimum(gap, 2.0 * np.pi - gap) <= 1e-6]
            okn[k, idx] = False
    ok = okn.reshape(-1)

    def batch_first(x):  # (K N,) -> (..., K)
        return np.ascontiguousarray(x.reshape(K, N).T).reshape(shape)

    free = np.zeros((K * N, m), dtype=bool)
    sing = np.flatnonzero(singular)
    if sing.size:  # the Jacobian where singular (only there): its null space says which joints are free
        Js = J[..., sing]  # the check's, where the solution was not polished since
        moved = np.flatnonzero(np.isin(sing, live)) if live.size else live
        if moved.size:
            t = sing[moved]
            Js[..., moved] = _kinematics(d.true, np.asarray(theta)[t % N, t // N], "spatial")[1]
        free[sing] = _free_last(Js)
    free_bf = np.ascontiguousarray(free.reshape(K, N, m).transpose(1, 0, 2)).reshape(shape + (m,))
    return Solutions(np.ascontiguousarray(theta).reshape(shape + (m,)), batch_first(ok), batch_first(singular),
                     batch_first(perr), batch_first(rerr), d.branch, free_bf)


NULL = 1e-6  # a singular value below this times the largest is a direction the joints move in freely
FREE = 1e-1  # a joint is free where its unit step has at least this much of its length in that null space


def free_joints(J, singular) -> np.ndarray:
    """``(L, m)`` which joints are free at the singular configurations: those whose unit step has at least
    ``FREE`` of its length in the Jacobian's null space there (right singular vectors of singular values below
    ``NULL`` times the largest, at least the smallest one). To first order they move without moving the tool:
    at a wrist singularity the joints whose axes align (the elbow manipulator's 4 and 6 at ``theta_5 = pi/2``),
    at an elbow singularity the joints that fold the arm. ``J (L, r, m)`` batch-first Jacobians (spatial or body:
    the same null space), ``singular (L,)``; False where not singular.

    Example: two aligned axes of three (columns 0 and 2 the same twist) are free together.

        >>> J = np.zeros((1, 6, 3)); J[0, 5, 0] = J[0, 5, 2] = 1.0; J[0, 0, 1] = 1.0
        >>> free_joints(J, np.array([True]))
        array([[ True, False,  True]])
    """
    J = np.asarray(J, dtype=np.float64)
    out = np.zeros((len(J), J.shape[-1]), dtype=bool)
    idx = np.flatnonzero(singular)
    if idx.size:  # only the singular ones
        out[idx] = _free_last(np.ascontiguousarray(np.moveaxis(J[idx], 0, -1)))
    return out


def _free_svd(J) -> np.ndarray:
    """:func:`free_joints` of batch-first ``J (L, r, m)``, every one flagged singular: an SVD each."""
    _, S, Vt = np.linalg.svd(J, full_matrices=True)
    m = J.shape[-1]
    sv = np.zeros((len(J), m))
    sv[:, : S.shape[-1]] = S  # fewer rows than joints: the missing singular values are 0
    null = sv <= NULL * sv[:, :1]
    null[:, -1] = True  # flagged singular: the smallest direction at least
    share = np.einsum("lk,lkj->lj", null.astype(float), Vt ** 2)
    return share >= FREE ** 2


def _free_last(J) -> np.ndarray:
    """:func:`free_joints` of batch-last ``J (r, m, L)``, every one flagged singular: ``(L, m)``.

    A 6 x 6 Jacobian of rank 5 (nearly every singular one: the null space is one direction) is read without an
    SVD: its null vector is the row of cofactors of largest norm (``J adj(J) = det(J) I``), and the answer is
    taken only where it is certain to be the SVD's, i.e. where the second smallest singular value is certainly
    above ``NULL`` times the largest (``sigma_5 >= |cofactor row| / |J|_F^4``, at least twice the bound) and
    every joint's share ``v_j^2`` is farther from ``FREE^2`` than that null vector can be wrong (by ``|J v|``,
    an upper bound on the smallest singular value, over that row's norm); the others (two or more directions
    nearly null, or close to a threshold) take the SVD, as do Jacobians that are not 6 x 6."""
    r, m, L = J.shape
    if (r, m) != (6, 6):
        return _free_svd(np.moveaxis(J, -1, 0))
    out = np.zeros((L, m), dtype=bool)
    sure = np.zeros(L, dtype=bool)
    for s in range(0, L, _DET_CHUNK):
        e = min(L, s + _DET_CHUNK)
        out[s:e], sure[s:e] = _free_cofactors(J[..., s:e])
    rest = np.flatnonzero(~sure)
    if rest.size:
        out[rest] = _free_svd(np.moveaxis(J[..., rest], -1, 0))
    return out


def _cofactor_plan() -> list:
    """For row ``i`` and column ``j`` of a 6 x 6 matrix, the terms of its cofactor ``(-1)^(i+j) M_ij`` by
    Laplace's expansion of the 5 x 5 minor along the two rows left of ``i``'s half (rows 0-2 or 3-5): ``(pair of
    columns, index in _TRIPLES of the other three, sign)``, the pair's 2 x 2 minor in those two rows times the
    three's 3 x 3 minor in the other half."""
    plan = []
    for i in range(6):
        row = []
        for j in range(6):
            cols = [c for c in range(6) if c != j]
            terms = []
            for p1 in range(5):
                for p2 in range(p1 + 1, 5):
                    three = tuple(c for k, c in enumerate(cols) if k not in (p1, p2))
                    # the 5 x 5 minor's rows: (the two rows, the other half) for i in rows 0-2, else the other
                    # half first; expanded along the two rows (1-based positions 1, 2, or 4, 5)
                    at = 3 if i < 3 else 9
                    sign = (-1) ** (at + p1 + p2 + 2 + i + j)
                    terms.append(((cols[p1], cols[p2]), _TRIPLES.index(three), sign))
            row.append(terms)
        plan.append(row)
    return plan


def _free_cofactors(J):
    """``(free (C, 6), sure (C,))`` for batch-last 6 x 6 ``J (6, 6, C)`` by their cofactors (:func:`_free_last`)."""
    C = J.shape[-1]
    top, bottom = _minors(*J[:3]), _minors(*J[3:])
    cof = np.empty((6, 6, C))
    for i in range(6):
        a, b = [x for x in ((0, 1, 2) if i < 3 else (3, 4, 5)) if x != i]
        x, y = J[a], J[b]
        two = {(p, q): x[p] * y[q] - x[q] * y[p] for p in range(6) for q in range(p + 1, 6)}
        three = bottom if i < 3 else top
        for j in range(6):
            acc = cof[i, j]
            acc[:] = 0.0
            for pair, t, sign in _COFACTOR_PLAN[i][j]:
                if sign > 0:
                    acc += two[pair] * three[t]
                else:
                    acc -= two[pair] * three[t]
    norms = np.einsum("ijc,ijc->ic", cof, cof)
    best = np.argmax(norms, axis=0)
    cols = np.arange(C)
    n = np.sqrt(norms[best, cols])
    F = np.sqrt(np.einsum("ijc,ijc->c", J, J))
    F4 = F ** 4
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        v = cof[best, :, cols].T / n  # (6, C) the unit null vector
        Jv = np.sqrt(np.sum(np.einsum("rjc,jc->rc", J, v) ** 2, axis=0))
        wrong = (2.0 * np.sqrt(5.0) * Jv * F4 + 1e-13 * F4 * F) / n  # how far v can be from the SVD's
        share = v * v
        sure = (n > 2.0 * NULL * F4 * F) & (wrong < 1e-3)
        sure &= np.all(np.abs(share - FREE ** 2) > 3.0 * wrong + 1e-12, axis=0)
    return (share >= FREE ** 2).T, sure


def _pose_errors(g, T):
    """``(|p_T - p|, the rotation angle of R^T R_T)`` for batch-last poses ``g (4, 4, ...)`` and targets ``T``
    broadcasting against them: the errors :func:`body_error` measures, without the logarithm."""
    R, Rt = g[:3, :3], T[:3, :3]
    E = [[R[0, a] * Rt[0, b] + R[1, a] * Rt[1, b] + R[2, a] * Rt[2, b] for b in range(3)] for a in range(3)]
    s0, s1, s2 = E[2][1] - E[1][2], E[0][2] - E[2][0], E[1][0] - E[0][1]
    sin = 0.5 * np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    cos = 0.5 * (E[0][0] + E[1][1] + E[2][2] - 1.0)
    d0, d1, d2 = T[0, 3] - g[0, 3], T[1, 3] - g[1, 3], T[2, 3] - g[2, 3]
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2), np.arctan2(sin, cos)


def _det(J):
    """``|det J|`` of batch-last ``J (6, 6, M)`` (the same in the spatial and the body frame: ``det Ad_g = 1``)."""
    return np.abs(_det6(J) if J.shape[:2] == (6, 6) else np.linalg.det(np.moveaxis(J, -1, 0)))


_TRIPLES: list[tuple[int, ...]] = [(a, b, c) for a in range(6) for b in range(a + 1, 6) for c in range(b + 1, 6)]
_COMPLEMENT = [_TRIPLES.index(tuple(j for j in range(6) if j not in S)) for S in _TRIPLES]
_NEGATIVE = [(sum(S) + 3) % 2 == 1 for S in _TRIPLES]  # (-1)^(the sum of the 1-based rows and columns) = -1
_DET_CHUNK = 2048


def _minors(x, y, z):
    """The 20 determinants of three columns ``a < b < c`` of the 3 x 6 matrix with rows ``x, y, z (6, C)``:
    expanded along ``x`` over the 15 2 x 2 minors of ``y, z``."""
    m = {(b, c): y[b] * z[c] - z[b] * y[c] for b in range(6) for c in range(b + 1, 6)}
    return [x[a] * m[b, c] - x[b] * m[a, c] + x[c] * m[a, b] for a, b, c in _TRIPLES]


_COFACTOR_PLAN = _cofactor_plan()


def _det6(J):
    """``det J`` of batch-last ``J (6, 6, M)``: Laplace's expansion along the three linear rows, the 20 products of
    a 3 x 3 minor of those rows and its complement in the angular rows, a few hundred numpy calls over the batch
    (in chunks that stay in cache) instead of one LU factorisation per matrix."""
    M = J.shape[-1]
    out = np.empty(M)
    for s in range(0, M, _DET_CHUNK):
        e = min(M, s + _DET_CHUNK)
        top, bottom = _minors(*J[:3, :, s:e]), _minors(*J[3:, :, s:e])
        acc = np.zeros(e - s)
        for i, j in enumerate(_COMPLEMENT):
            if _NEGATIVE[i]:
                acc -= top[i] * bottom[j]
            else:
                acc += top[i] * bottom[j]
        out[s:e] = acc
    return out


def body_error(g, T):
    """``(V_b = log(g^-1 T)^vee (N, 6), |p_T - p| (N,), the rotation angle of R^T R_T (N,))`` (MLS sec. 2.3.2)."""
    E = se3.inverse(np.asarray(g), check=False) @ T
    xi, th = se3.log(E)
    R = E[:, :3, :3]
    s = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=-1)
    angle = np.arctan2(0.5 * np.linalg.norm(s, axis=-1), 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0))
    return xi * th[:, None], np.linalg.norm(E[:, :3, 3], axis=-1), angle


def _kinematics(engine: Engine, q, frame: str):
    """``(g (4, 4, N), J (6, m, N))`` at ``q (N, m)``, batch-last: the engine fills these and returns batch-first
    views of them, so no copy is made."""
    g, J = engine.fk_jacobian(q, frame)
    return np.ascontiguousarray(np.moveaxis(g, 0, -1)), np.ascontiguousarray(np.moveaxis(J, 0, -1))


def _polish(engine: Engine, q, T, tol_p, tol_r, reach=(np.inf, np.inf)):
    """Damped Newton steps ``dq = J^T (J J^T + lambda s I)^-1 V_b`` on the true chain from ``q (N, m)`` towards
    ``T (N, 4, 4)``, each target until it is within the tolerance, keeping the best: ``(q, position error,
    rotation error, J_b (6, m, N) at q)``.

    ``lambda`` starts at ``1e-12`` (Newton's step: from the ideal chain's solution it converges in one or two) and
    grows tenfold after a step that does not lower the error (near a singularity, where Newton's step
    overshoots), shrinking again after one that does; a target stops at ``POLISH_ITER`` steps or when no
    damping up to ``1e2`` helps. Slots farther than ``reach`` (metres, radians) from their target are left as they
    are. The steps are the numeric solver's (:mod:`screwcli.kinematics.ik`), batch-last."""
    q = np.array(q, dtype=np.float64)
    Tl = np.ascontiguousarray(np.transpose(T, (1, 2, 0)))
    g, J = _kinematics(engine, q, "body")
    e, perr, rerr = ik_body_error(g, Tl)
    lam = np.full(len(q), 1e-12)
    live = np.flatnonzero(((perr > tol_p) | (rerr > tol_r)) & (perr <= reach[0]) & (rerr <= reach[1]))
    for _ in range(POLISH_ITER):
        if live.size == 0:
            break
        qn = q[live] + ik_step(J[..., live], e[:, live], lam[live])
        gn, Jn = _kinematics(engine, qn, "body")
        en, pn, rn = ik_body_error(gn, Tl[..., live])
        better = np.maximum(pn / tol_p, rn / tol_r) < np.maximum(perr[live] / tol_p, rerr[live] / tol_r)
        take = live[better]
        q[take], perr[take], rerr[take] = qn[better], pn[better], rn[better]
        e[:, take], J[..., take] = en[:, better], Jn[..., better]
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
    if R == 1 and not (np.isfinite(lo).any() or np.isfinite(hi).any()):  # no limits: every solution as it is
        return theta.copy(), valid.copy(), np.arange(K)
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

"""IK-Geo's 1-D search families: 6R arms that fit no closed form, solved by sampling one joint angle.

Elias & Wen (IK-Geo, 2022-2025) solve a 6R arm that has only two meeting or two parallel axes by fixing one
joint: what is left is solved by subproblems, all but one equation of the pose, and the one left over is a
residual ``e(q)`` of the fixed angle ``q``. Its zeros, over every branch of the subproblems, are the solutions.
:func:`screwcli.kinematics.analytic.decompose` tries these after every closed form (this module registers
:func:`classify` there), each also on the chain read from the tool:

- **axes 5 and 6 meeting** (IK-Geo's ``two_intersecting``; reversed: axes 1 and 2 meeting, the search over
  joint 3): the point ``c`` where 5 and 6 meet is moved by joints 1-4 only. For a fixed ``theta_4``,
  ``exp(-xi_1 theta_1) y = exp(xi_2 theta_2) exp(xi_3 theta_3) exp(xi_4 theta_4) c`` (``y = g_d g_st(0)^-1 c``)
  is subproblem 5 (up to 4 roots); the rotation left, ``M = (R_1 .. R_4)^T R_d R_0^T = R_5 R_6``, must keep
  axis 5's angle with axis 6: ``e = w_5 . M w_6 - w_5 . w_6``. At a zero ``theta_5`` and ``theta_6`` are
  subproblem 1. Axes 1 and 2 of the reading must be neither parallel nor meeting (subproblem 5's condition).
- **axes 2 and 3 meeting, and 5 and 6** (reversed the same; a Panda or an xArm7 with joint 1 locked, the xArm6):
  for a fixed ``theta_1`` the point ``c`` where 5 and 6 meet is placed by joints 2-4, and since 2 and 3 meet in
  ``o``, ``|exp(xi_4 theta_4) c - o| = |exp(-xi_1 theta_1) y - o|`` is subproblem 3 for ``theta_4`` and
  ``(theta_2, theta_3)`` subproblem 2 (4 branches, no quartic); the residual is the first family's.
- **axes 2 and 3 parallel** (IK-Geo's ``two_parallel``; reversed: axes 4 and 5, the search over joint 6): for a
  fixed ``theta_1``, joints 2 and 3 keep heights along their direction ``h``, which gives two equations in
  ``(theta_4, theta_6)`` (the height of a point of axis 5 and of axis 5's direction): subproblem 6 (up to 4
  roots); ``theta_2 + theta_3`` and ``theta_5`` are then subproblem 1, and the point of axis 3 must lie at its
  distance from axis 2: ``e = |P s| - |P (r_3 - r_2)|`` (``P`` the projection normal to ``h``).

They are tried in the order: two pairs meeting, two parallel, two meeting, each in the first reading that fits;
where two of them fit, both searches run and their solutions are merged (a zero one search misses in a window
narrower than its grid the other one often has in a wide one). Up to 16 solutions (4 branches, several zeros
each). How every zero is found (:func:`_search`): ``e`` is
sampled on a grid of ``GRID`` values over a turn for every target and every branch at once (numpy, batched);
the four roots of the subproblem are followed from sample to sample (the assignment of the next sample's roots
to the tracks that moves the joint angles least); a sign change of a track between two samples is a zero,
refined by regula falsi (Illinois) steps on the track; a cell where a track is born or dies (two roots of the
subproblem merging: a fold) or where ``|e|`` has a local minimum that a parabola through three samples
puts near zero (a near-tangent double root, or two zeros in one cell) is sampled again, ``SUB`` points, twice
deeper; at the deepest level a fold between samples of opposite signs, and a minimum, seed the polish directly.
Every solution is then checked and polished on the true chain as every closed form's (:func:`analytic.solve`),
so a zero the search missed is a solution missing, never a wrong one reported as valid.

Branch labels: ``zero1`` .. ``zero16``, the zeros in the order of the searched angle (from ``-pi`` for joint 4;
for joint 1 measured from the direction of the target point about axis 1, so that turning the target about
axis 1 keeps every label). A zero keeps its label along a path while no zero before it appears or vanishes
(two zeros meeting) and none crosses the cut, half a turn from the start of the order.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np

from ..lie import se3
from . import analytic as A
from .subproblems import _subproblem2, _subproblem3, _unit_pair, wrap_angle

__all__ = ["GRID", "SUB", "Found", "classify", "solve_ideal"]

GRID = 128  # samples of the searched angle over a turn
SUB = 16  # samples of a cell sampled again (a fold, a minimum of |e| near zero)
DEPTH = 2  # how many times a cell is sampled again
REFINE = 12  # regula falsi steps on a bracketed zero
K = 16  # slots: a 6R has at most 16 solutions
CHUNK = 8192  # subproblems evaluated at once (memory bounded)
FAST = 0.25  # radians a joint moves between two samples on a track, beyond which the cell is sampled again
BUBBLE = 0.0  # a minimum of the roots' distance from the unit circle at most this is sampled again
SAME = 1e-6  # radians on every joint within which two candidates are one solution
SEED = 1e-6  # a minimum of |e| at the deepest level at most this seeds the polish
PENALTY = 4.0  # the cost of continuing a track with a root that is (not) valid where the last was not (was)
_PERMS = np.array(list(itertools.permutations(range(4))))  # (24, 4)


class Found(NamedTuple):
    """A search family that fits (as :class:`families6r.Found`, with the most ``solutions``)."""

    kind: str
    name: str
    summary: str
    joints: tuple[int, ...]
    reversed: bool
    test: Any
    ideal: Any
    branch: tuple[str, ...]
    solutions: int


LABELS = tuple(f"zero{k + 1}" for k in range(K))


def _label(i, rev):
    return 6 - i if rev else i + 1


def _pair(a, b, rev):
    lo, hi = sorted((_label(a, rev), _label(b, rev)))
    return f"{lo} and {hi}"


def classify(readings, make_test, snap_parallel, snap_meet) -> Found | None:
    """The search families that fit (``readings``, ``make_test``, the snapping functions as
    :func:`families6r.classify` takes them), or None: axes 2 and 3 parallel (or 4 and 5), and axes 5 and 6
    meeting (or 1 and 2), each in the first reading that fits. Where both fit (the xArm6) both searches run and
    their solutions are merged: the first is the decomposition's, the second rides along in its ideal lines
    (:class:`_SearchLines`)."""
    founds = []
    for family in ORDER:
        for lines, rev in readings:
            found = family(lines, make_test, snap_parallel, snap_meet, rev)
            if found is not None:
                founds.append(found)
                break
    if not founds:
        return None
    first = founds[0]
    if len(founds) == 1:
        return first
    other = founds[1]
    summary = first.summary.replace(f", up to {K} solutions", "") + "; and " + other.summary.split(", ", 1)[1]
    ideal = _SearchLines(first.ideal.w, first.ideal.r, first.ideal.home,
                         ((other.kind, other.ideal, other.reversed),))
    joints = tuple(sorted(set(first.joints) | set(other.joints)))
    return first._replace(summary=summary, joints=joints, ideal=ideal, name=first.name + " and " + other.name)


ORDER: list = []


def _meet_56(lines, make_test, snap_parallel, snap_meet, rev):
    t = make_test(lines, rev)
    if not t.meet(4, 5):
        return None
    side = make_test(lines, rev)  # subproblem 5 needs axes 1 and 2 neither parallel nor meeting
    if side.parallel(0, 1) or side.meet(0, 1):
        return None
    w, r = lines.w.copy(), lines.r.copy()
    snap_meet(w, r, (4, 5))
    summary = (f"6R, axes {_pair(4, 5, rev)} meeting: 1-D search over joint {_label(3, rev)} (subproblem 5), "
               f"up to {K} solutions")
    joints = tuple(sorted({_label(i, rev) for i in (4, 5)}))
    return Found("search-meet", "two meeting axes (1-D search)", summary, joints, rev, t,
                 type(lines)(w, r, lines.home), LABELS, K)


def _meet_meet(lines, make_test, snap_parallel, snap_meet, rev):
    t = make_test(lines, rev)
    if not (t.meet(4, 5) and t.meet(1, 2)):
        return None
    w, r = lines.w.copy(), lines.r.copy()
    snap_meet(w, r, (4, 5))
    snap_meet(w, r, (1, 2))
    first, second = sorted((_pair(1, 2, rev), _pair(4, 5, rev)))
    summary = (f"6R, axes {first} meeting and {second} meeting: 1-D search over joint "
               f"{_label(0, rev)} (subproblems 3 and 2), up to {K} solutions")
    joints = tuple(sorted({_label(i, rev) for i in (1, 2, 4, 5)}))
    return Found("search-meet-meet", "two pairs of meeting axes (1-D search)", summary, joints, rev, t,
                 type(lines)(w, r, lines.home), LABELS, K)


def _parallel_23(lines, make_test, snap_parallel, snap_meet, rev):
    t = make_test(lines, rev)
    if not t.parallel(1, 2):
        return None
    w, r = lines.w.copy(), lines.r.copy()
    snap_parallel(w, [1, 2])
    d = r[2] - r[1]
    if np.linalg.norm(d - w[1] * np.dot(w[1], d)) <= t.distance_tol:  # the same line: nothing to search
        return None
    summary = (f"6R, axes {_pair(1, 2, rev)} parallel: 1-D search over joint {_label(0, rev)} (subproblem 6), "
               f"up to {K} solutions")
    return Found("search-parallel", "two parallel axes (1-D search)", summary,
                 tuple(sorted({_label(i, rev) for i in (1, 2)})), rev, t, type(lines)(w, r, lines.home), LABELS, K)


# ---------------------------------------------------------------------------------------------- the residuals
def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _rotate(w, theta, x):
    """``exp(hat(omega) theta) x`` (Rodrigues) for the chain's axis ``omega (3,)``, angles ``theta (...)`` and
    vectors ``x (..., 3)`` or ``(3,)`` broadcasting against them: as :func:`subproblems._rotate`, with the cross
    product as a matrix product."""
    c = np.cos(theta)
    s = np.sin(theta)
    x = np.asarray(x)
    x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
    a, b, d = (float(v) for v in w)
    along = (a * x0 + b * x1 + d * x2) * (1.0 - c)
    out = np.empty(np.broadcast_shapes(x0.shape, c.shape) + (3,))
    out[..., 0] = x0 * c + (b * x2 - d * x1) * s + a * along
    out[..., 1] = x1 * c + (d * x0 - a * x2) * s + b * along
    out[..., 2] = x2 * c + (a * x1 - b * x0) * s + d * along
    return out


def _angle(w, u, v):
    """The angle about the chain's axis ``omega (3,)`` from ``u`` to ``v`` (both projected on its plane), as
    :func:`subproblems._angle`: from their coordinates in that plane."""
    e1 = _perp(w)
    e2 = np.cross(w, e1)
    u, v = np.asarray(u), np.asarray(v)

    def coords(x):
        x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
        return e1[0] * x0 + e1[1] * x1 + e1[2] * x2, e2[0] * x0 + e2[1] * x1 + e2[2] * x2

    (a1, a2), (b1, b2) = coords(u), coords(v)
    return np.arctan2(a1 * b2 - a2 * b1, a1 * b1 + a2 * b2)


def _perp(w):
    a = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    c = np.cross(w, a)
    return c / np.linalg.norm(c)


def _circle_terms(h, k, p):
    """``h^T rot(k, theta) p = coef . (cos, sin) + const`` for ``h (..., 3)``, the chain's ``k``, ``p`` (3,)."""
    along = k * np.dot(k, p)
    cols = np.stack([p - along, np.cross(k, p)])  # (2, 3)
    return np.einsum("...i,ji->...j", h, cols), _dot(h, along)


def _trig_roots(a0, a1, b1, a2, b2):
    """The four roots ``(x, |imaginary part|) (M, 4)`` of ``a0 + a1 cos x + b1 sin x + a2 cos 2x + b2 sin 2x``
    (the quartic of :func:`subproblems._quartic_pair`, as a real one): ``x = phi + 2 atan t`` makes it a real
    quartic in ``t`` whose leading coefficient is the polynomial's value at ``phi + pi``, ``phi`` the quarter turn
    where that is largest (so no root runs off to infinity); its companion matrix's eigenvalues (real LAPACK,
    batched), the real roots then refined by two Newton steps on the polynomial itself. A pair of complex roots
    gives the angle of its real part, with its imaginary part."""
    M = len(a0)
    size = np.abs(a0) + np.abs(a1) + np.abs(b1) + np.abs(a2) + np.abs(b2)
    size = np.where(size > 0, size, 1.0)
    phis = 0.5 * np.pi * np.arange(4)
    at_pi = (a0[:, None] + a1[:, None] * np.cos(phis + np.pi) + b1[:, None] * np.sin(phis + np.pi)
             + a2[:, None] * np.cos(2 * phis) + b2[:, None] * np.sin(2 * phis))  # f(phi + pi), (M, 4)
    phi = phis[np.argmax(np.abs(at_pi), -1)]
    c, s_ = np.cos(phi), np.sin(phi)
    c2, s2 = np.cos(2 * phi), np.sin(2 * phi)
    A1, B1 = a1 * c + b1 * s_, b1 * c - a1 * s_  # the polynomial in x' = x - phi
    A2, B2 = a2 * c2 + b2 * s2, b2 * c2 - a2 * s2
    coef = np.stack([a0 - A1 + A2, 2 * B1 - 4 * B2, 2 * a0 - 6 * A2, 2 * B1 + 4 * B2, a0 + A1 + A2], -1) / size[:, None]
    lead = coef[:, 0]
    lead = np.where(np.abs(lead) > 1e-300, lead, 1e-300)
    comp = np.zeros((M, 4, 4))
    comp[:, 0, :] = -coef[:, 1:] / lead[:, None]
    comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
    comp = np.where(np.all(np.isfinite(comp), (-1, -2))[:, None, None], comp, np.eye(4, k=-1))
    roots = np.linalg.eigvals(comp)
    x = phi[:, None] + 2.0 * np.arctan(roots.real)
    imag = np.abs(roots.imag) / (1.0 + np.abs(roots) ** 2)
    P = [a[:, None] for a in (a0, a1, b1, a2, b2)]
    for _ in range(2):  # Newton on f(x) itself
        f = P[0] + P[1] * np.cos(x) + P[2] * np.sin(x) + P[3] * np.cos(2 * x) + P[4] * np.sin(2 * x)
        df = -P[1] * np.sin(x) + P[2] * np.cos(x) - 2 * P[3] * np.sin(2 * x) + 2 * P[4] * np.cos(2 * x)
        step = np.where(np.abs(df) > 1e-12 * size[:, None], f / np.where(df != 0, df, 1.0), 0.0)
        x = np.where(imag < 1e-6, x - np.clip(step, -0.1, 0.1), x)
    return x, imag


def _pair_roots(A2, b):
    """The four root pairs of ``A2 (M, 2, 4) (cos x, sin x, cos y, sin y) = b (M, 2)``: ``(x, y, ok) (M, 4)``,
    ``ok`` where they meet the equations (a root of the quartic on the unit circle). As
    :func:`subproblems._unit_pair` (the better conditioned block eliminated, a quartic in ``exp(i x)``), its roots
    found by :func:`_trig_roots`; where both blocks are nearly singular, by ``_unit_pair`` itself."""
    A1, A3 = A2[..., :2], A2[..., 2:]

    def quality(M):
        return np.abs(np.linalg.det(M)) / np.maximum(np.sum(M * M, axis=(-1, -2)), 1e-300)

    q1, q3 = quality(A1), quality(A3)
    swap = q1 > q3  # eliminate the better block
    F = np.where(swap[:, None, None], A3, A1)
    E = np.where(swap[:, None, None], A1, A3)
    D = E[:, 0, 0] * E[:, 1, 1] - E[:, 0, 1] * E[:, 1, 0]
    adj = np.stack([np.stack([E[:, 1, 1], -E[:, 0, 1]], -1), np.stack([-E[:, 1, 0], E[:, 0, 0]], -1)], -2)
    G = adj @ F
    g = np.einsum("mij,mj->mi", adj, b)
    S = np.swapaxes(G, -1, -2) @ G
    t = np.einsum("mji,mj->mi", G, g)
    cc = np.sum(g * g, -1) - D * D
    a0 = 0.5 * (S[:, 0, 0] + S[:, 1, 1]) + cc
    a1, b1 = -2.0 * t[:, 0], -2.0 * t[:, 1]
    a2, b2 = 0.5 * (S[:, 0, 0] - S[:, 1, 1]), S[:, 0, 1]
    x, gap = _trig_roots(a0, a1, b1, a2, b2)
    sx = np.stack([np.cos(x), np.sin(x)], -1)  # (M, 4, 2)
    rhs = np.einsum("mij,mkj->mki", adj, b[:, None, :] - np.einsum("mij,mkj->mki", F, sx))
    sign = np.where(D >= 0, 1.0, -1.0)[:, None]
    y = np.arctan2(sign * rhs[..., 1], sign * rhs[..., 0])
    th_s, th_t = np.where(swap[:, None], y, x), np.where(swap[:, None], x, y)
    flat = np.flatnonzero(np.maximum(q1, q3) < 1e-2)
    if flat.size:  # both ellipses nearly flattened to segments: subproblems' own rank-one treatment
        fs, ft, _ = _unit_pair(A2[flat], b[flat])
        th_s[flat], th_t[flat] = fs, ft
        gap[flat] = 0.0
    s4 = np.stack([np.cos(th_s), np.sin(th_s), np.cos(th_t), np.sin(th_t)], -1)
    miss = np.abs(np.einsum("mij,mkj->mki", A2, s4) - b[:, None, :]).max(-1)
    tol = 1e-7 * np.maximum(1.0, np.abs(A2).sum(-1).max(-1) + np.abs(b).max(-1))
    ok = miss <= tol[:, None]
    # one solution in one slot: a slot equal to an earlier valid one (a double root) is not valid again
    same = (np.abs(wrap_angle(th_s[:, :, None] - th_s[:, None, :])) <= 1e-9) & (
        np.abs(wrap_angle(th_t[:, :, None] - th_t[:, None, :])) <= 1e-9) & ok[:, None, :]
    ok &= ~np.any(same & np.tri(4, k=-1, dtype=bool), -1)
    return th_s, th_t, ok, np.where(ok, 0.0, np.maximum(gap, 1e-12))


class _Context(NamedTuple):
    kind: str
    w: np.ndarray
    r: np.ndarray
    Rd: np.ndarray  # (N, 3, 3) R_T R_0^T
    t: np.ndarray  # (N, 3) where T g_0^-1 takes the origin
    start: np.ndarray  # (N,) where each target's order of zeros starts


def _context(d, T) -> _Context:
    w, r, g0 = d.ideal.w, d.ideal.r, d.ideal.home
    G = T @ se3.inverse(g0, check=False)
    Rd, t = G[:, :3, :3], G[:, :3, 3]
    if d.kind == "search-meet":  # joint 4: from -pi
        start = np.full(len(T), -np.pi)
    else:  # from the direction of the target point (where the tool point goes) about axis 1
        y = t + np.einsum("nij,j->ni", Rd, g0[:3, 3])
        u = y - r[0]
        e1 = _perp(w[0])
        start = np.arctan2(_dot(np.cross(e1, u), w[0]), u @ e1) - np.pi
    return _Context(d.kind, w, r, Rd, t, start)


def _evaluate(ctx: _Context, idx, q):
    """``(theta (M, 4, 6), e (M, 4), ok (M, 4))`` at the searched angles ``q (M,)`` of targets ``idx (M,)``: the
    four branches' joint values, residuals and whether the subproblem has that root."""
    f = {"search-meet": _meet, "search-meet-meet": _two_meet, "search-parallel": _parallel}[ctx.kind]
    out = [f(ctx, idx[s:s + CHUNK], q[s:s + CHUNK])
           for s in range(0, len(q), CHUNK)]
    if not out:
        return np.zeros((0, 4, 6)), np.zeros((0, 4)), np.zeros((0, 4), dtype=bool), np.zeros((0, 4))
    return tuple(np.concatenate(p) for p in zip(*out, strict=True))


def _meet(ctx: _Context, idx, q4):
    w, r = ctx.w, ctx.r
    Rd, t = ctx.Rd[idx], ctx.t[idx]
    c = r[4]
    y = t + Rd @ c  # (M, 3)
    p4 = r[3] + _rotate(w[3], q4, c - r[3])  # exp(xi4 q4) c
    # subproblem 5: exp(xi1 t1) y = exp(xi2 t2) exp(xi3 t3) p4 with t1 = -q1 (as subproblems._subproblem5)
    c1 = r[0] - r[1] + w[0] * _dot(w[0], y - r[0])[:, None]
    c3 = r[2] - r[1] + w[2] * _dot(w[2], p4 - r[2])[:, None]

    def circle(k, u):
        return np.stack([u - k * _dot(k, u)[:, None], np.cross(k, u)], -1)  # (M, 3, 2)

    U1, U3 = circle(w[0], y - r[0]), circle(w[2], p4 - r[2])

    def rows(cc, U):
        F = np.stack([np.einsum("i,mij->mj", w[1], U), 2.0 * np.einsum("mi,mij->mj", cc, U)], -2)
        e = np.stack([cc @ w[1], _dot(cc, cc) + np.sum(U[..., 0] ** 2, -1)], -1)
        return F, e

    F1, e1 = rows(c1, U1)
    F3, e3 = rows(c3, U3)
    t1, t3, ok, gap = _pair_roots(np.concatenate([F1, -F3], -1), e3 - e1)
    x1 = c1[:, None] + np.einsum("mij,mkj->mki", U1, np.stack([np.cos(t1), np.sin(t1)], -1))
    x3 = c3[:, None] + np.einsum("mij,mkj->mki", U3, np.stack([np.cos(t3), np.sin(t3)], -1))
    t2 = _angle(w[1], x3, x1)
    q1, q2, q3 = -t1, t2, t3
    qq4 = np.broadcast_to(q4[:, None], q1.shape)

    def undo(x):  # R4^T R3^T R2^T R1^T x
        for k, a in enumerate((q1, q2, q3, qq4)):
            x = _rotate(w[k], -a, x)
        return x

    Mw6 = undo(np.broadcast_to((Rd @ w[5])[:, None], q1.shape + (3,)))
    e = Mw6 @ w[4] - np.dot(w[4], w[5])
    q5 = _angle(w[4], np.broadcast_to(w[5], Mw6.shape), Mw6)
    v = _perp(w[5])
    Mv = undo(np.broadcast_to((Rd @ v)[:, None], q1.shape + (3,)))
    q6 = _angle(w[5], np.broadcast_to(v, Mv.shape), _rotate(w[4], -q5, Mv))
    return np.stack([q1, q2, q3, qq4, q5, q6], -1), e, ok, gap


def _two_meet(ctx: _Context, idx, q1):
    w, r = ctx.w, ctx.r
    Rd, t = ctx.Rd[idx], ctx.t[idx]
    c, o = r[4], r[1]  # where axes 5 and 6 meet, where axes 2 and 3 meet
    y = t + Rd @ c
    z = r[0] + _rotate(w[0], -q1, y - r[0])  # exp(-xi1 q1) y = exp(xi2 q2) exp(xi3 q3) exp(xi4 q4) c
    # |exp(xi4 q4) c - o| = |z - o| (subproblem 3), then subproblem 2 about axes 2 and 3 through o
    s3 = _subproblem3(w[3], np.broadcast_to(c - r[3], z.shape), np.broadcast_to(o - r[3], z.shape),
                      np.linalg.norm(z - o, axis=-1), 1e-9)
    q4 = s3.theta  # (M, 2)
    p4 = r[3] + _rotate(w[3], q4, c - r[3])  # (M, 2, 3)
    s2 = _subproblem2(w[1], w[2], p4 - o, np.broadcast_to((z - o)[:, None], p4.shape), 1e-9)
    q2, q3 = s2.theta1.reshape(-1, 4), s2.theta2.reshape(-1, 4)  # (M, 4): q4's sign, then subproblem 2's
    qq4 = np.repeat(q4, 2, -1)
    ok = np.repeat(s3.valid, 2, -1) & s2.valid.reshape(-1, 4)
    qq1 = np.broadcast_to(q1[:, None], q2.shape)

    def undo(x):  # R4^T R3^T R2^T R1^T x
        for k, a in enumerate((qq1, q2, q3, qq4)):
            x = _rotate(w[k], -a, x)
        return x

    Mw6 = undo(np.broadcast_to((Rd @ w[5])[:, None], q2.shape + (3,)))
    e = Mw6 @ w[4] - np.dot(w[4], w[5])
    q5 = _angle(w[4], np.broadcast_to(w[5], Mw6.shape), Mw6)
    v = _perp(w[5])
    Mv = undo(np.broadcast_to((Rd @ v)[:, None], q2.shape + (3,)))
    q6 = _angle(w[5], np.broadcast_to(v, Mv.shape), _rotate(w[4], -q5, Mv))
    return np.stack([qq1, q2, q3, qq4, q5, q6], -1), e, ok, np.zeros(ok.shape)


def _parallel(ctx: _Context, idx, q1):
    w, r = ctx.w, ctx.r
    Rd, t = ctx.Rd[idx], ctx.t[idx]
    h = w[1]
    R1h = _rotate(w[0], q1, h)  # (M, 3)
    a = np.einsum("mji,mj->mi", Rd, R1h)  # Rd^T R1 h
    # h^T rot(w4, q4)(r5 - r4) - a^T rot(-w6, q6)(r5 - r6) = d1;  h^T rot(w4, q4) w5 - a^T rot(-w6, q6) w5 = 0
    c14, k14 = _circle_terms(h, w[3], r[4] - r[3])
    c16, k16 = _circle_terms(a, -w[5], r[4] - r[5])
    c24, k24 = _circle_terms(h, w[3], w[4])
    c26, k26 = _circle_terms(a, -w[5], w[4])
    d1 = np.dot(h, r[0] - r[3]) + a @ r[5] + _dot(R1h, t - r[0])
    M = len(q1)
    A2 = np.empty((M, 2, 4))
    A2[:, 0, :2], A2[:, 0, 2:] = c14, -c16
    A2[:, 1, :2], A2[:, 1, 2:] = c24, -c26
    b = np.stack([d1 - k14 + k16, np.broadcast_to(-k24, (M,)) + k26], -1)
    q4, q6, ok, gap = _pair_roots(A2, b)
    qq1 = np.broadcast_to(q1[:, None], q4.shape)

    def right(x):  # R1^T Rd R6^T x
        return _rotate(w[0], -qq1, np.einsum("mij,mkj->mki", Rd, _rotate(w[5], -q6, x)))

    q23 = _angle(h, _rotate(w[3], q4, w[4]), right(np.broadcast_to(w[4], q4.shape + (3,))))
    v = _perp(w[4])
    R5v = _rotate(w[3], -q4, _rotate(h, -q23, right(np.broadcast_to(v, q4.shape + (3,)))))
    q5 = _angle(w[4], np.broadcast_to(v, R5v.shape), R5v)
    # u = G e6^-1 e5^-1 r4, G = e1^-1 T g0^-1;  e2 e3 r4 = rot(h, q23)(r4 - r3) + r2 + R2 (r3 - r2) = u
    x0 = r[4] + _rotate(w[4], -q5, np.broadcast_to(r[3] - r[4], q5.shape + (3,)))
    x1 = r[5] + _rotate(w[5], -q6, x0 - r[5])
    u = r[0] + _rotate(w[0], -qq1, np.einsum("mij,mkj->mki", Rd, x1) + (t - r[0])[:, None])
    s = u - _rotate(h, q23, np.broadcast_to(r[3] - r[2], q23.shape + (3,))) - r[1]
    d = r[2] - r[1]
    link = np.linalg.norm(d - h * np.dot(h, d))
    e = np.linalg.norm(s - h * (s @ h)[..., None], axis=-1) - link
    q2 = _angle(h, np.broadcast_to(d, s.shape), s)
    return np.stack([qq1, q2, q23 - q2, q4, q5, q6], -1), e, ok, gap


# ---------------------------------------------------------------------------------------------- the search
def _circ(d):
    """``|d|`` modulo ``2 pi``: the distance on the circle, in ``[0, pi]``."""
    return np.abs(np.remainder(d + np.pi, 2.0 * np.pi) - np.pi)


def _match(th0, ok0, th1, ok1):
    """``(M, 4)``: the slot of the next sample that continues each track (the assignment that moves the joint
    angles least, valid roots continued by valid ones where they can)."""
    dist = _circ(th0[:, :, None, :] - th1[:, None, :, :]).sum(-1)  # (M, 4, 4)
    both = ok0[:, :, None] & ok1[:, None, :]
    one = ok0[:, :, None] ^ ok1[:, None, :]
    cost = np.where(both, dist, np.where(one, PENALTY, 0.1 * dist))
    total = cost[:, np.arange(4), _PERMS].sum(-1)  # (M, 24)
    return _PERMS[np.argmin(total, -1)]


def _take(x, p):
    return np.take_along_axis(x, p.reshape(p.shape + (1,) * (x.ndim - 2)), 1)


def _scan(ctx, idx, lo, width, S, cyclic):
    """Sample ``S`` angles from ``lo`` over ``width`` (``cyclic``: a whole turn, the last sample followed by the
    first) for targets ``idx (C,)`` and follow the tracks: ``q (C, S')``, ``theta (C, S', 4, 6)``, ``e``, ``ok``
    ``(C, S', 4)`` and ``gap (C, S')``, the distance from the unit circle of the nearest root that is not a
    solution (``inf`` where every root is one); ``S' = S + 1`` where ``cyclic`` (the first sample again)."""
    C = len(idx)
    frac = np.arange(S) / (S if cyclic else S - 1)
    q = lo[:, None] + width[:, None] * frac
    th, e, ok, gap = _evaluate(ctx, np.repeat(idx, S), q.ravel())
    th, e, ok = th.reshape(C, S, 4, 6), e.reshape(C, S, 4), ok.reshape(C, S, 4)
    gmin = np.min(np.where(ok.reshape(C, S, 4), np.inf, gap.reshape(C, S, 4)), -1)
    if cyclic:
        q = np.concatenate([q, q[:, :1] + width[:, None]], 1)
        th, e, ok, gmin = (np.concatenate([x, x[:, :1]], 1) for x in (th, e, ok, gmin))
    for j in range(1, q.shape[1]):
        p = _match(th[:, j - 1], ok[:, j - 1], th[:, j], ok[:, j])
        th[:, j], e[:, j], ok[:, j] = _take(th[:, j], p), _take(e[:, j], p), _take(ok[:, j], p)
    return q, th, e, ok, gmin


def _events(q, th, e, ok, gmin):
    """The cells between samples ``j`` and ``j + 1`` with a sign change on a track ``k`` (``(c, j, k)``), and the
    ranges of samples to sample again (``(c, j0, j1)``): a cell where a track is born or dies (a fold) with
    residuals there that may hide a zero; a minimum of ``|e|`` that a parabola through three samples puts near or
    past zero (a near-tangent double root, or two zeros in one cell); a minimum of ``gap`` (roots that come near
    the unit circle: a pair of solutions may be born and die between two samples)."""
    ok2 = ok[:, :-1] & ok[:, 1:]
    c, j, k = np.nonzero(ok2 & (e[:, :-1] * e[:, 1:] <= 0))
    change = ok[:, :-1] ^ ok[:, 1:]  # (C, S, 4)
    val = np.where(ok[:, :-1], e[:, :-1], e[:, 1:])
    lo = np.min(np.where(change, val, np.inf), -1)
    hi = np.max(np.where(change, val, -np.inf), -1)
    small = np.min(np.where(change, np.abs(val), np.inf), -1)
    fold = (np.sum(change, -1) == 1) | (lo * hi <= 0) | (small <= 0.25 * (hi - lo))
    fold &= np.any(change, -1)
    cf, jf = np.nonzero(fold)
    a = np.abs(e)
    mid = ok[:, :-2] & ok[:, 1:-1] & ok[:, 2:] & (a[:, 1:-1] <= a[:, :-2]) & (a[:, 1:-1] < a[:, 2:])
    mid &= (e[:, :-2] * e[:, 1:-1] > 0) & (e[:, 1:-1] * e[:, 2:] > 0)
    e0, e1, e2 = e[:, :-2], e[:, 1:-1], e[:, 2:]
    curv = e0 - 2 * e1 + e2
    slope = 0.5 * (e2 - e0)
    vertex = e1 - np.where(curv != 0, slope * slope / (2 * np.where(curv != 0, curv, 1.0)), 0.0)
    mid &= (vertex * np.sign(e1) < 0.25 * np.abs(e1)) | (np.abs(e1) < 0.2 * np.minimum(np.abs(e0), np.abs(e2)))
    cm, jm, _ = np.nonzero(mid)
    # a track's first (last) valid sample whose residual, carried on one step outward, changes sign or is small
    first = ~ok[:, :-2] & ok[:, 1:-1] & ok[:, 2:] & (e1 * e2 > 0) & (
        ((2 * e1 - e2) * e1 <= 0) | (np.abs(e1) < 0.2 * np.abs(e2)))
    last = ok[:, :-2] & ok[:, 1:-1] & ~ok[:, 2:] & (e0 * e1 > 0) & (
        ((2 * e1 - e0) * e1 <= 0) | (np.abs(e1) < 0.2 * np.abs(e0)))
    ce, je, _ = np.nonzero(first | last)
    # roots that move fast (near two of them meeting): the grid is too coarse there
    step = _circ(th[:, 1:] - th[:, :-1]).max(-1)  # (C, S, 4)
    cv, jv = np.nonzero(np.any(ok2 & (step > FAST), -1))
    g0, g1, g2 = gmin[:, :-2], gmin[:, 1:-1], gmin[:, 2:]
    cb, jb = np.nonzero((g1 < g0) & (g1 <= g2) & (g1 <= BUBBLE))
    again = np.concatenate([np.stack([cf, jf, jf + 1], -1), np.stack([cm, jm, jm + 2], -1),
                            np.stack([cb, jb, jb + 2], -1), np.stack([ce, je, je + 2], -1),
                            np.stack([cv, jv, jv + 1], -1)])
    if len(again):
        again = np.unique(again, axis=0)
    return (c, j, k), again.reshape(-1, 3)


def _seeds(ctx, idx, q, th, e, ok, gmin):
    """At the deepest level, starts for the polish: ``(c, q, theta)`` where a fold's dying (or born) tracks have
    residuals of both signs, at a minimum of ``|e|`` of at most ``SEED``, and where roots come within ``SEED`` of
    the unit circle without a solution sampled (the roots' angles there)."""
    dying = ok[:, :-1] ^ ok[:, 1:]  # (C, S, 4)
    val = np.where(ok[:, :-1], e[:, :-1], e[:, 1:])
    both = np.any(dying & (val > 0), -1) & np.any(dying & (val < 0), -1)
    c, j = np.nonzero(both)
    k = np.argmin(np.where(dying[c, j], np.abs(val[c, j]), np.inf), -1)
    left = ok[c, j, k]
    jj = np.where(left, j, j + 1)
    out_c, out_q, out_th = [c], [q[c, jj]], [th[c, jj, k]]
    a = np.where(ok, np.abs(e), np.inf)
    at = np.argmin(a, 1)  # (C, 4)
    low = np.take_along_axis(a, at[:, None], 1)[:, 0] <= SEED
    cm, km = np.nonzero(np.all(ok, 1) & (at > 0) & (at < a.shape[1] - 1) & low)
    jm = at[cm, km]
    out_c.append(cm)
    out_q.append(q[cm, jm])
    out_th.append(th[cm, jm, km])
    gb = np.argmin(gmin, 1)
    cb = np.flatnonzero((gmin[np.arange(len(gmin)), gb] <= SEED) & ~np.any(ok, (1, 2)))
    if cb.size:  # every root there, valid or not: the polish decides
        thb, _, _, _ = _evaluate(ctx, idx[cb], q[cb, gb[cb]])
        out_c.append(np.repeat(cb, 4))
        out_q.append(np.repeat(q[cb, gb[cb]], 4))
        out_th.append(thb.reshape(-1, 6))
    return np.concatenate(out_c), np.concatenate(out_q), np.concatenate(out_th)


def _refine(ctx, idx, qa, qb, ea, eb, tha, thb):
    """Regula falsi (Illinois) on brackets ``[qa, qb]`` of a track: ``(q, theta (B, 6), |e|)``; at each step the
    root nearest the track (the joint values interpolated between the ends) continues it. A bracket stops once
    its residual is below ``1e-14`` or it is narrower than ``1e-13`` rad (the polish on the true chain finishes)."""
    qa, qb, ea, eb, tha, thb = (np.array(x, dtype=float) for x in (qa, qb, ea, eb, tha, thb))
    side = np.zeros(len(qa), dtype=int)
    best_q = np.where(np.abs(ea) <= np.abs(eb), qa, qb)
    best_th = np.where((np.abs(ea) <= np.abs(eb))[:, None], tha, thb)
    best_e = np.minimum(np.abs(ea), np.abs(eb))
    live = np.arange(len(qa))
    for _ in range(REFINE):
        live = live[(best_e[live] > 1e-14) & (np.abs(qb[live] - qa[live]) > 1e-13)]
        if not live.size:
            break
        a_q, b_q, a_e, b_e = qa[live], qb[live], ea[live], eb[live]
        den = b_e - a_e
        f = np.clip(np.where(den != 0, -a_e / np.where(den != 0, den, 1.0), 0.5), 0.0, 1.0)
        qm = a_q + f * (b_q - a_q)
        guess = tha[live] + f[:, None] * wrap_angle(thb[live] - tha[live])
        th, e, ok, _ = _evaluate(ctx, idx[live], qm)
        dist = _circ(th - guess[:, None]).sum(-1) + np.where(ok, 0.0, PENALTY)
        k = np.argmin(dist, -1)
        r = np.arange(len(qm))
        em, thm, use = e[r, k], th[r, k], ok[r, k]
        better = use & (np.abs(em) < best_e[live])
        up = live[better]
        best_q[up], best_e[up], best_th[up] = qm[better], np.abs(em[better]), thm[better]
        left = use & (em * a_e > 0)  # the zero lies in [qm, qb]
        right = use & ~left
        # Illinois: an end kept twice has its residual halved
        eb[live] = np.where(left & (side[live] == 1), 0.5 * b_e, b_e)
        ea[live] = np.where(right & (side[live] == -1), 0.5 * a_e, a_e)
        L, R = live[left], live[right]
        qa[L], ea[L], tha[L] = qm[left], em[left], thm[left]
        qb[R], eb[R], thb[R] = qm[right], em[right], thm[right]
        side[L], side[R] = 1, -1
    return best_q, best_th, best_e


def _search(ctx, N):
    """Every zero of every target: ``(c, q, theta)`` candidates, possibly repeated."""
    idx = np.arange(N)
    q, th, e, ok, gmin = _scan(ctx, idx, ctx.start, np.full(N, 2 * np.pi), GRID, True)
    found = []
    for depth in range(DEPTH + 1):
        (c, j, k), again = _events(q, th, e, ok, gmin)
        if len(c):
            qz, thz, _ = _refine(ctx, idx[c], q[c, j], q[c, j + 1], e[c, j, k], e[c, j + 1, k], th[c, j, k],
                                 th[c, j + 1, k])
            found.append((idx[c], qz, thz))
        if depth == DEPTH:
            sc, sq, sth = _seeds(ctx, idx, q, th, e, ok, gmin)
            found.append((idx[sc], sq, sth))
            break
        if not len(again):
            break
        ca, j0, j1 = again.T
        lo, hi = q[ca, j0], q[ca, j1]
        idx = idx[ca]
        q, th, e, ok, gmin = _scan(ctx, idx, lo, hi - lo, SUB, False)
    if not found:
        return np.zeros(0, int), np.zeros(0), np.zeros((0, 6))
    cs, qs, ths = (np.concatenate(x) for x in zip(*found, strict=True))
    return cs, qs, ths


def solve_ideal(d, T) -> np.ndarray:
    """Every zero of the search on the ideal chain: ``theta (N, K, 6)`` for targets ``T (N, 4, 4)`` (in the
    decomposition's reading), slot ``k`` the ``k``-th zero in the order of the searched angle; slots without
    one hold ``nan`` (the closed form's caller makes them finite, not valid)."""
    T = np.asarray(T, dtype=float)
    N = len(T)
    ctx = _context(d, T)
    cs, qs, ths = _search(ctx, N)
    out = np.full((N, K, 6), np.nan)
    if not len(cs):
        return out
    key = np.remainder(qs - ctx.start[cs], 2 * np.pi)
    order = np.lexsort((key, cs))
    cs, key, ths = cs[order], key[order], wrap_angle(ths[order])
    # drop a candidate equal to an earlier one of its target (the same zero found twice)
    counts = np.bincount(cs, minlength=N)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.arange(len(cs)) - first[cs]
    L = int(counts.max())
    pad = np.full((N, L, 6), np.nan)
    pad[cs, slot] = ths
    same = np.all(np.abs(wrap_angle(pad[:, :, None] - pad[:, None, :])) <= SAME, -1)  # (N, L, L)
    dup = np.any(same & np.tri(L, k=-1, dtype=bool), -1)
    keep = ~dup & ~np.isnan(pad[..., 0])
    rank = np.cumsum(keep, -1) - 1
    n, s = np.nonzero(keep & (rank < K))
    out[n, rank[n, s]] = pad[n, s]
    return out


@dataclass(frozen=True)
class _SearchLines(A._Lines):
    """The ideal lines of the first search, and ``(kind, lines, reversed)`` of another one that fits too."""

    alternate: tuple = ()


def _solver(d, T):
    """``theta (N, K, 6)`` of the decomposition's search and, where another one fits too, of that one (in its
    reading, turned into this one's), merged: this search's zeros first, in their order, then the other's that
    this one missed."""
    out = solve_ideal(d, T)
    alternates = getattr(d.ideal, "alternate", ())
    for kind, lines, rev in alternates:
        flip = rev != d.family.reversed
        other = solve_ideal(SimpleNamespace(kind=kind, ideal=lines), se3.inverse(T, check=False) if flip else T)
        out = _merge(out, other[..., ::-1] if flip else other)
    if alternates:  # every zero ranked by this search's angle, whichever search found it
        js = SEARCHED[d.kind]
        key = np.remainder(out[..., js] - _context(d, T).start[:, None], 2 * np.pi)
        order = np.argsort(np.where(np.isnan(key), np.inf, key), -1)
        out = np.take_along_axis(out, order[..., None], 1)
    # every candidate polished on the true chain here (as analytic.solve would: its own check then finds nothing
    # to do), and one that does not reach its target (a seed near no solution) gives up its slot: the labels
    # count solutions only, and a zero two searches (or two cells) found is one
    N = len(T)
    live = np.flatnonzero(~np.isnan(out[..., 0]).reshape(-1))
    q = out.reshape(-1, 6)[live]
    target = T[live // K]
    if d.family.reversed:
        q, target = q[:, ::-1], se3.inverse(target, check=False)
    _, perr, rerr = A.body_error(d.true.fk(q), target)
    off = max(d.family.angle_off, d.family.distance_off / d.size)
    reach = max(1e-3, 1e3 * off)
    tol_p, tol_r = A.TOL * d.size, A.TOL
    miss = np.flatnonzero(((perr > tol_p) | (rerr > tol_r)) & (perr <= reach * d.size) & (rerr <= reach))
    if miss.size:
        qm, perr[miss], rerr[miss], _ = A._polish(d.true, q[miss], target[miss], tol_p, tol_r)
        q[miss] = wrap_angle(qm)
    ok = (perr <= tol_p) & (rerr <= tol_r)
    if d.family.reversed:
        q = q[:, ::-1]
    flat = np.full((N * K, 6), np.nan)
    flat[live[ok]] = q[ok]
    return _merge(flat.reshape(N, K, 6), np.full((N, 0, 6), np.nan))


SEARCHED = {"search-meet": 3, "search-meet-meet": 0, "search-parallel": 0}  # the searched joint, 0-based


def _merge(a, b):
    """The solutions of ``a`` then those of ``b`` not in ``a`` (within ``SAME`` rad), ``K`` slots:
    ``(N, K, 6)``."""
    both = np.concatenate([a, b], 1)
    same = np.all(np.abs(wrap_angle(both[:, :, None] - both[:, None, :])) <= SAME, -1)
    keep = ~np.any(same & np.tri(both.shape[1], k=-1, dtype=bool), -1) & ~np.isnan(both[..., 0])
    rank = np.cumsum(keep, -1) - 1
    out = np.full(a.shape, np.nan)
    n, s = np.nonzero(keep & (rank < K))
    out[n, rank[n, s]] = both[n, s]
    return out


ORDER[:] = [_meet_meet, _parallel_23, _meet_56]
A._SOLVERS.update({"search-meet": _solver, "search-meet-meet": _solver, "search-parallel": _solver})
A.SEARCHES[:] = [classify]

"""Inverse kinematics: joint values that put the tool at a pose, by Newton-Raphson on the body twist error.

The method is MLS chapter 3's (Modern Robotics' ``IKinBody``): at ``q`` the tool is at ``g_st(q)``; the body
twist that carries it to the target ``g_d`` in unit time is ``V_b = log(g_st(q)^-1 g_d)^vee`` and the body
Jacobian maps joint steps to body twists, so Newton's step solves ``J^b(q) dq = V_b``. Here the step is
damped, Levenberg-Marquardt style: ``dq = J^T (J J^T + lambda I)^-1 V_b`` (or ``(J^T J + lambda I)^-1 J^T V_b``
for fewer than six variables), with ``lambda`` adapted per target: a step that lowers ``|V_b|`` is taken and
``lambda`` shrinks towards pure Newton (quadratic convergence); a step that does not is refused and ``lambda``
grows towards a short gradient step (safe near singularities).

Joint limits are kept throughout: a revolute joint that a step takes past a limit comes back a whole turn
where that lies within its range (the same pose), else every step is clipped into the URDF's limits, and
joints pressed against a limit they sit on are frozen for that step (their columns removed) so the others
still move. Continuous joints
(and revolute joints without limits) are wrapped to ``(-pi, pi]``. Mimic joints move with their master, whose
Jacobian column already holds their twist. Prismatic joints are in metres.

A target that is not reached from the first start is retried from seeded random starts within the limits.
Start ``k`` is the same for every target (drawn from ``(seed, k)`` alone), and every target is solved on its
own, so the answer for a target does not depend on the batch it came in or on the thread count.

Conventions: twists ``(v, omega)``; targets ``(..., 4, 4)`` poses in the base frame (or ``(..., 3)`` positions
with ``position_only``); ``q`` ``(..., n)`` in radians and metres.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._array import as_array
from ..errors import ScrewError
from ..lie import euler, quaternion, se3
from .subproblems import wrap_angle

RESTARTS = 50  # random starts after the first, for targets not yet solved
MAX_ITER = 50  # damped Newton iterations per start
TOL = 1e-9  # position tolerance in metres times max(1, chain size); rotation tolerance in radians
CHUNK = 8192  # targets solved together at most (memory is bounded by it)

LAMBDA0 = 1e-1  # initial damping, relative to the mean eigenvalue of J J^T
LAMBDA_MIN = 1e-12  # the least damping (relative), so J J^T + lambda s I stays definite
LAMBDA_MAX = 1e8  # beyond this no step lowers the error: the start is spent
SHRINK, GROW = 0.1, 10.0  # damping after a step taken, refused
WINDOW = 10  # iterations over which |V_b|^2 must halve


class IKResult(NamedTuple):
    """Solutions of :func:`solve`, one per target.

    Attributes:
        q: ``(..., n)`` joint values, radians and metres, always within the limits (with ``limits=True``).
        success: ``(...)`` the target is reached to the tolerance.
        position_error: ``(...)`` ``|p(q) - p_target|`` in metres.
        rotation_error: ``(...)`` the angle of ``R(q)^T R_target`` in radians (nan with ``position_only``).
        iterations: ``(...)`` damped Newton iterations spent, over all starts.
    """

    q: np.ndarray
    success: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    iterations: np.ndarray


def size(chain) -> float:
    """A length for tolerances: ``max(1 m, the farthest joint point or tool origin from the base at home)``."""
    points = [np.asarray(j.point, dtype=float) for j in chain.joints] + [chain.home[:3, 3]]
    return float(max(1.0, max(np.linalg.norm(p) for p in points)))


def tolerances(chain, tol=None) -> tuple[float, float]:
    """``(position in metres, rotation in radians)`` from ``tol``: None (the default ``TOL``), a number ``t``
    (``t * max(1, size)`` metres and ``t`` radians) or a pair ``(metres, radians)``."""
    if tol is None:
        tol = TOL
    try:
        t = np.asarray(tol, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScrewError(f"tol must be a number or a pair (metres, radians), got {tol!r}") from None
    if t.shape not in ((), (2,)) or not np.all(np.isfinite(t)) or np.any(t <= 0):
        raise ScrewError(f"tol must be a positive number or a pair of them (metres, radians), got {tol!r}")
    if t.shape == ():
        return float(t) * size(chain), float(t)
    return float(t[0]), float(t[1])


class _Problem:
    """What every start of one chunk shares: the chain, its bounds, the targets, the tolerances."""

    def __init__(self, chain, position_only: bool, limits: bool, tol: tuple[float, float], max_iter: int):
        self.chain = chain
        self.position_only = position_only
        self.max_iter = max_iter
        self.tol_p, self.tol_r = tol
        kinds = np.array(chain.variable_kinds)
        lo, hi = chain.lower, chain.upper
        revolute = kinds != "prismatic"
        self.revolute = revolute
        self.wrap = revolute & ~(np.isfinite(lo) & np.isfinite(hi))  # continuous, or revolute without limits
        if limits:
            self.lo = np.where(self.wrap, -np.inf, lo)
            self.hi = np.where(self.wrap, np.inf, hi)
        else:
            self.lo = np.full(chain.n, -np.inf)
            self.hi = np.full(chain.n, np.inf)
            self.wrap = revolute
        self.turnable = revolute & ~self.wrap & np.isfinite(self.lo) & np.isfinite(self.hi)
        # where random starts are drawn: the limits, else one turn, else the chain's size for a prismatic joint
        L = size(chain)
        self.start_lo = np.where(np.isfinite(self.lo), self.lo, np.where(revolute, -np.pi, -L))
        self.start_hi = np.where(np.isfinite(self.hi), self.hi, np.where(revolute, np.pi, L))

    def project(self, q):
        """``(q within the limits, which joints were clipped)`` for ``q`` ``(N, n)``.

        A revolute joint past a limit first tries the same angle a whole turn back (the same pose, so the step
        is as good), which lets a joint whose range spans about a turn come round the other way; only where that
        is outside the range too is it clipped. Wrapped joints go to ``(-pi, pi]``.
        """
        q = np.array(q, dtype=np.float64)
        turn = 2.0 * np.pi
        over, under = q > self.hi, q < self.lo
        if self.turnable.any():
            t = self.turnable
            hi, lo = self.hi[t], self.lo[t]
            x = q[:, t]
            down = x - turn * np.ceil((x - hi) / turn)
            up = x + turn * np.ceil((lo - x) / turn)
            x = np.where(over[:, t] & (down >= lo), down, np.where(under[:, t] & (up <= hi), up, x))
            q[:, t] = x
        clipped = (q > self.hi) | (q < self.lo)
        q = np.clip(q, self.lo, self.hi)
        if np.any(self.wrap):
            q[:, self.wrap] = wrap_angle(q[:, self.wrap])
        return q, clipped

    def centre(self) -> np.ndarray:
        """The first start: the middle of each joint's range (0 for a joint without limits)."""
        finite = np.isfinite(self.lo) & np.isfinite(self.hi)
        return np.where(finite, 0.5 * (np.where(finite, self.lo, 0.0) + np.where(finite, self.hi, 0.0)), 0.0)

    def start(self, seed: int, k: int) -> np.ndarray:
        """Start ``k >= 1``, the same for every target: uniform in a box about the centre of the ranges that
        grows from a quarter of each range (k = 1) to all of it (k >= 11). Near the centre a start succeeds
        more often (on the Panda 82% against 50%), far from it it reaches the targets near the limits."""
        rng = np.random.default_rng([seed, k])
        frac = min(1.0, 0.25 + 0.075 * (k - 1))
        mid = 0.5 * (self.start_lo + self.start_hi)
        return mid + frac * (rng.uniform(self.start_lo, self.start_hi) - mid)

    def evaluate(self, q, target):
        """``(error twist e (N, r), J (N, r, n), position error, rotation error)`` at ``q``.

        Full pose: ``e = V_b = log(g^-1 g_d)^vee`` and the body Jacobian (MLS eq. 3.55). Position only: the
        base-frame position error ``p_d - p`` and the linear rows of the hybrid Jacobian.
        """
        if self.position_only:
            g, J = self.chain.fk_jacobian(q, "hybrid")
            e = target - g[:, :3, 3]
            perr = np.linalg.norm(e, axis=-1)
            return e, J[:, :3, :], perr, np.full(len(q), np.nan)
        g, J = self.chain.fk_jacobian(q, "body")
        e, perr, rerr = body_error(g, target)
        return e, J, perr, rerr

    def done(self, perr, rerr):
        ok = perr <= self.tol_p
        if not self.position_only:
            ok &= rerr <= self.tol_r
        return ok


def body_error(g, target):
    """The body twist error ``V_b = log(g^-1 g_d)^vee`` ``(N, 6)``, ``|p_d - p|`` and the rotation angle ``(N,)``.

    With ``R_e = R^T R_d``, ``p_e = R^T (p_d - p)`` and the rotation vector ``w = omega theta`` of ``R_e``,
    ``V_b = (p_e - w x p_e / 2 + beta w x (w x p_e), w)``, ``beta = (1 - (theta/2) cot(theta/2)) / theta^2``
    (``se3.log`` times ``theta``, MLS sec. 2.3.2), written out for the batch (as in ``so3.log``, the axis of a
    rotation beyond a quarter turn is read from the symmetric part of ``R_e``).
    """
    R, p = g[:, :3, :3], g[:, :3, 3]
    Re = np.einsum("nji,njk->nik", R, target[:, :3, :3])
    pe = np.einsum("nji,nj->ni", R, target[:, :3, 3] - p)
    s = 0.5 * np.stack([Re[:, 2, 1] - Re[:, 1, 2], Re[:, 0, 2] - Re[:, 2, 0], Re[:, 1, 0] - Re[:, 0, 1]], axis=-1)
    sin = np.linalg.norm(s, axis=-1)
    cos = 0.5 * (Re[:, 0, 0] + Re[:, 1, 1] + Re[:, 2, 2] - 1.0)
    theta = np.arctan2(sin, cos)
    ratio = np.where(sin > 0, theta / np.where(sin > 0, sin, 1.0), 1.0)  # theta / sin(theta), 1 at 0
    w = s * ratio[:, None]
    t2 = theta * theta
    small = theta < 1e-2
    half = 0.5 * np.where(small, 1.0, theta)
    beta = np.where(small, 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0,
                    (1.0 - half * np.cos(half) / np.sin(half)) / np.where(small, 1.0, t2))
    wxp = np.cross(w, pe)
    e = np.concatenate([pe - 0.5 * wxp + beta[:, None] * np.cross(w, wxp), w], axis=-1)
    far = np.flatnonzero(cos < 0.0)
    if far.size:  # beyond a quarter turn the axis comes from (R + R^T)/2 - cos I = (1 - cos) omega omega^T
        B = 0.5 * (Re[far] + np.swapaxes(Re[far], -1, -2)) - cos[far, None, None] * np.eye(3)
        col = np.take_along_axis(B, np.argmax(np.diagonal(B, axis1=-2, axis2=-1), axis=-1)[:, None, None], -1)[..., 0]
        axis = col / np.linalg.norm(col, axis=-1, keepdims=True)
        axis *= np.where(np.sum(axis * s[far], axis=-1) < 0.0, -1.0, 1.0)[:, None]
        wf = axis * theta[far, None]
        half = 0.5 * theta[far]
        beta = (1.0 - half * np.cos(half) / np.sin(half)) / theta[far] ** 2
        wxp = np.cross(wf, pe[far])
        e[far] = np.concatenate([pe[far] - 0.5 * wxp + beta[:, None] * np.cross(wf, wxp), wf], axis=-1)
    return e, np.linalg.norm(pe, axis=-1), theta


def _step(J, e, lam, free=None):
    """The damped Newton step over the free joints, ``(N, n)``: ``J^T (J J^T + lambda s I)^-1 e`` for ``n >= r``
    rows, else ``(J^T J + lambda s I)^-1 J^T e`` (the same step, on the smaller matrix); ``s`` is the mean
    eigenvalue of that matrix, so ``lambda`` is relative. Computed batch-last: numpy's batched matrix products
    and solves of 6 x 6 matrices cost more in calls than in arithmetic."""
    Jt = np.moveaxis(J, 0, -1)  # (r, n, N)
    if free is not None:
        Jt = Jt * free.T[None, :, :]
    r, n, N = Jt.shape
    et = e.T  # (r, N)
    if n >= r:
        A = np.einsum("ikn,jkn->ijn", Jt, Jt)
        b = et
    else:
        A = np.einsum("kin,kjn->ijn", Jt, Jt)
        b = np.einsum("kin,kn->in", Jt, et)
    k = A.shape[0]
    diag = np.arange(k)
    scale = A[diag, diag].sum(axis=0) / k
    A[diag, diag] += lam * np.where(scale > 0, scale, 1.0)
    x = _cholesky_solve(A, b)
    dq = np.einsum("kin,kn->in", Jt, x) if n >= r else x
    dq = dq.T
    return np.where(np.isfinite(dq), dq, 0.0)


def _cholesky_solve(A, b):
    """``A^-1 b`` for symmetric positive definite ``A`` ``(k, k, N)`` and ``b`` ``(k, N)``, batch-last: Cholesky
    over the whole batch at once, one small loop over the matrix entries."""
    k, N = b.shape
    L = np.zeros_like(A)
    inv = np.empty((k, N))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for j in range(k):
            col = A[j:, j].copy()
            for m in range(j):
                col -= L[j, m] * L[j:, m]
            d = np.sqrt(np.maximum(col[0], 1e-300))
            inv[j] = 1.0 / d
            L[j, j] = d
            L[j + 1 :, j] = col[1:] * inv[j]
        x = b.copy()
        for i in range(k):  # L y = b
            for m in range(i):
                x[i] -= L[i, m] * x[m]
            x[i] *= inv[i]
        for i in reversed(range(k)):  # L^T x = y
            for m in range(i + 1, k):
                x[i] -= L[m, i] * x[m]
            x[i] *= inv[i]
    return x


def _descend(prob: _Problem, target, q):
    """Damped Newton from ``q`` for each target: ``(q, success, position error, rotation error, iterations)``.

    Every target is independent; it leaves the working set when it converges, when no damping makes a step
    lower its error, or when ``|V_b|^2`` has not halved over the last ``WINDOW`` iterations (a local minimum,
    often against a limit: a fresh start does better than more iterations).
    """
    N, n = q.shape
    q = prob.project(q)[0]
    e, J, perr, rerr = prob.evaluate(q, target)
    cost = np.sum(e * e, axis=-1)
    success = prob.done(perr, rerr)
    iters = np.zeros(N, dtype=np.int64)
    lam = np.full(N, LAMBDA0)
    mark = cost.copy()
    live = np.flatnonzero(~success)
    for it in range(1, prob.max_iter + 1):
        if live.size == 0 or n == 0:
            break
        ql, Jl, el, laml = q[live], J[live], e[live], lam[live]
        dq = _step(Jl, el, laml)
        qn, clipped = prob.project(ql + dq)
        blocked = clipped & (qn == ql)  # pressed against a limit it already sits on
        again = np.flatnonzero(np.any(blocked, axis=-1))
        if again.size:  # freeze those joints and solve again, so that the others still move
            dq2 = _step(Jl[again], el[again], laml[again], ~blocked[again])
            qn[again] = prob.project(ql[again] + dq2)[0]
        en, Jn, pn, rn = prob.evaluate(qn, target[live])
        cn = np.sum(en * en, axis=-1)
        iters[live] += 1
        better = cn < cost[live]
        take = live[better]
        q[take], e[take], J[take], cost[take] = qn[better], en[better], Jn[better], cn[better]
        perr[take], rerr[take] = pn[better], rn[better]
        lam[live] = np.where(better, np.maximum(laml * SHRINK, LAMBDA_MIN), laml * GROW)
        success[take] = prob.done(pn[better], rn[better])
        keep = ~success[live] & (lam[live] <= LAMBDA_MAX)
        if it % WINDOW == 0:
            keep &= cost[live] < 0.5 * mark[live]
            mark[live] = cost[live]
        live = live[keep]
    return q, success, perr, rerr, iters


def _solve_chunk(prob: _Problem, target, q0, seed: int, restarts: int) -> IKResult:
    """Start 0 (``q0``) for every target, then starts ``1, 2, ...`` for those not solved yet, in rounds of
    growing size (1, 1, 1, 2, 4, ... starts at once). A target takes its first successful start, else its best one,
    and is charged the iterations of the starts up to the one it took: the same answer and count as trying the
    starts one by one, whatever the rounds were."""
    N, n = q0.shape
    q, success, perr, rerr, iters = _descend(prob, target, q0)
    best = _badness(prob, perr, rerr)
    k, width = 1, 1
    while k <= restarts:
        todo = np.flatnonzero(~success)
        if todo.size == 0:
            break
        K = min(width, restarts + 1 - k)
        starts = np.stack([prob.start(seed, k + j) for j in range(K)])  # (K, n)
        T = np.repeat(target[todo], K, axis=0)
        S = np.tile(starts, (todo.size, 1))
        qk, sk, pk, rk, ik = (x.reshape((todo.size, K) + x.shape[1:]) for x in _descend(prob, T, S))
        bk = _badness(prob, pk, rk)
        solved = sk.any(axis=1)
        pick = np.where(solved, np.argmax(sk, axis=1), np.argmin(bk, axis=1))
        # charge the starts tried: up to the first success, else all of them
        upto = np.where(solved[:, None], np.arange(K)[None, :] <= pick[:, None], True)
        iters[todo] += np.sum(ik * upto, axis=1)
        rows = np.arange(todo.size)
        better = solved | (bk[rows, pick] < best[todo])
        up = todo[better]
        r, c = rows[better], pick[better]
        q[up], success[up], perr[up], rerr[up], best[up] = qk[r, c], sk[r, c], pk[r, c], rk[r, c], bk[r, c]
        k += K
        if k > 3:  # most targets need one or two restarts; the few left take many at once, in fewer rounds
            width *= 2
    return IKResult(q, success, perr, rerr, iters)


def _badness(prob, perr, rerr):
    """How far from the target, in tolerances, for keeping the best answer of a target never solved."""
    b = perr / prob.tol_p
    if not prob.position_only:
        b = np.maximum(b, rerr / prob.tol_r)
    return b


def check_targets(target, position_only: bool = False) -> np.ndarray:
    """``target`` as a float array: poses ``(..., 4, 4)`` that are rigid motions (within 1e-6), or with
    ``position_only`` positions ``(..., 3)`` (a pose gives its position); raises ScrewError otherwise."""
    try:
        t = np.asarray(target, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScrewError("target must be numbers: a pose (..., 4, 4), or positions (..., 3) with position_only")\
            from None
    if position_only:
        if t.ndim >= 2 and t.shape[-2:] == (4, 4):
            t = t[..., :3, 3]
        if t.ndim < 1 or t.shape[-1] != 3:
            raise ScrewError(f"target must be positions (..., 3) or poses (..., 4, 4), got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise ScrewError("target contains nan or inf")
        return t
    if t.ndim < 2 or t.shape[-2:] != (4, 4):
        hint = " (positions (..., 3) need position_only=True)" if t.ndim >= 1 and t.shape[-1] == 3 else ""
        raise ScrewError(f"target must be poses of shape (..., 4, 4), got {t.shape}{hint}")
    if not np.all(np.isfinite(t)):
        raise ScrewError("target contains nan or inf")
    rigid = se3.is_rigid(t, tol=1e-6)
    if not np.all(rigid):
        first = tuple(int(i) for i in np.argwhere(~rigid)[0]) if t.ndim > 2 else ()
        where = f" (target{list(first)})" if first else ""
        raise ScrewError(f"target is not a rigid motion{where}: its rotation block must be orthonormal with "
                         "determinant 1 and its last row 0 0 0 1")
    return t


def _check_counts(seed, restarts, max_iter) -> None:
    for name, value, least in (("restarts", restarts, 0), ("max_iter", max_iter, 1), ("seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise ScrewError(f"{name} must be a whole number >= {least}, got {value!r}")


def solve(chain, target, q0=None, *, seed: int = 0, restarts: int = RESTARTS, tol=None, max_iter: int = MAX_ITER,
          position_only: bool = False, limits: bool = True) -> IKResult:
    """Joint values that put the tool at ``target``: damped Newton-Raphson on the body twist, with restarts.

    Args:
        chain: a :class:`screwcli.chain.Chain`.
        target: ``(..., 4, 4)`` poses of the tip in the base frame, or with ``position_only`` ``(..., 3)``
            positions (poses are accepted too, and only their position is used).
        q0: ``(n,)`` or ``(..., n)`` first start (clipped into the limits); default: the middle of each joint's
            range (0 for a joint without limits).
        seed: seeds the random restarts (start ``k`` is drawn from ``(seed, k)``, the same for every target).
        restarts: random starts tried after the first for each target not yet solved.
        tol: success tolerance: a number ``t`` means ``t * max(1 m, size)`` metres and ``t`` radians, a pair is
            ``(metres, radians)``; default ``1e-9``. ``size`` is the chain's reach at home (:func:`size`).
        max_iter: damped Newton iterations per start.
        position_only: reach the position only, whatever the orientation.
        limits: keep within the URDF's joint limits (continuous joints are wrapped to ``(-pi, pi]`` always).

    Returns:
        IKResult. Where ``success`` is False, ``q`` is the best answer found (least error, in tolerances) and
        is still within the limits.

    Raises:
        ScrewError: bad target, ``q0``, tolerance or counts.
    """
    t = check_targets(target, position_only)
    batch = t.shape[:-1] if position_only else t.shape[:-2]
    n = chain.n
    _check_counts(seed, restarts, max_iter)
    prob = _Problem(chain, position_only, limits, tolerances(chain, tol), int(max_iter))
    if q0 is None:
        start = np.broadcast_to(prob.centre(), batch + (n,))
    else:
        start = chain.check_q(q0)
        try:
            start = np.broadcast_to(start, batch + (n,))
        except ValueError:
            raise ScrewError(f"q0 has shape {start.shape}; expected (n,) or the targets' batch {batch} + (n,)")\
                from None
    N = int(np.prod(batch, dtype=np.int64))
    flat_t = t.reshape((N,) + t.shape[len(batch):])
    flat_q0 = start.reshape(N, n)
    q = np.empty((N, n))
    success = np.empty(N, dtype=bool)
    perr, rerr = np.empty(N), np.empty(N)
    iters = np.empty(N, dtype=np.int64)

    def run(s: int, e: int) -> None:
        r = _solve_chunk(prob, flat_t[s:e], flat_q0[s:e], int(seed), int(restarts))
        q[s:e], success[s:e], perr[s:e], rerr[s:e], iters[s:e] = r

    # One chunk after another: threads do not pay here (bench_ik: 2 threads no faster than 1, slower on a busy
    # machine), since the many small numpy calls of a damped Newton step hold the GIL between them.
    for s in range(0, N, CHUNK):
        run(s, min(N, s + CHUNK))
    return IKResult(q.reshape(batch + (n,)), success.reshape(batch), perr.reshape(batch), rerr.reshape(batch),
                    iters.reshape(batch))


def distinct(chain, target, q0=None, *, seed: int = 0, restarts: int = RESTARTS, tol=None,
             max_iter: int = MAX_ITER, position_only: bool = False, limits: bool = True) -> IKResult:
    """Every distinct solution of one target found from the first start and all ``restarts`` random ones.

    The starts are those of :func:`solve` (so its answer is among these), all run to the end. Two solutions are
    the same when every joint agrees within ``1e-6``, revolute joints modulo ``2 pi`` (a joint at ``pi`` or at
    ``-pi``, or one turn further, is the same arm); they are listed in the order of the starts that found them.

    Args:
        chain, target, q0, seed, restarts, tol, max_iter, position_only, limits: as :func:`solve`, for one
            target (``(4, 4)``, or ``(3,)`` with ``position_only``) and one ``q0`` ``(n,)``.

    Returns:
        IKResult with a leading axis over the ``k`` solutions found: ``q (k, n)``, all with ``success`` True
        (``k`` may be 0), and the iterations of the start that found each.
    """
    t = check_targets(target, position_only)
    if t.shape != ((3,) if position_only else (4, 4)):
        raise ScrewError(f"distinct solves one target at a time, got a batch of shape {t.shape}")
    _check_counts(seed, restarts, max_iter)
    prob = _Problem(chain, position_only, limits, tolerances(chain, tol), int(max_iter))
    first = prob.centre() if q0 is None else chain.check_q(q0).reshape(chain.n)
    starts = np.array([first] + [prob.start(int(seed), k) for k in range(1, int(restarts) + 1)]).reshape(-1, chain.n)
    T = np.broadcast_to(t, (len(starts),) + t.shape).copy()
    q, success, perr, rerr, iters = _descend(prob, T, starts)
    kept: list[int] = []
    for i in np.flatnonzero(success):
        d = q[kept] - q[i]
        d[:, prob.revolute] = wrap_angle(d[:, prob.revolute])
        if not np.any(np.all(np.abs(d) <= 1e-6, axis=-1)):
            kept.append(int(i))
    k = np.array(kept, dtype=np.intp)
    return IKResult(q[k], success[k], perr[k], rerr[k], iters[k])


def pose(position, *, quaternion_wxyz=None, rpy=None) -> np.ndarray:
    """A target pose ``(..., 4, 4)`` from a position and a quaternion ``(w, x, y, z)`` or URDF roll-pitch-yaw.

    The quaternion need not be unit (it is normalised; a zero one is refused); roll-pitch-yaw is URDF's
    ``R = R_z(yaw) R_y(pitch) R_x(roll)`` in radians; with neither, the rotation is the identity.

    Args:
        position: ``(..., 3)`` metres.
        quaternion_wxyz: ``(..., 4)``, or None.
        rpy: ``(..., 3)`` radians, or None.

    Raises:
        ScrewError: shapes, non-finite numbers, a zero quaternion, or both orientations given.
    """
    p = as_array(position, (3,), "position")
    if quaternion_wxyz is not None and rpy is not None:
        raise ScrewError("give the orientation as a quaternion or as roll-pitch-yaw, not both")
    if quaternion_wxyz is not None:
        Q = as_array(quaternion_wxyz, (4,), "quaternion")
        norm = np.linalg.norm(Q, axis=-1, keepdims=True)
        if np.any(norm < 1e-12):
            raise ScrewError("quaternion has zero norm: a rotation needs w, x, y, z not all 0 (e.g. 1 0 0 0)")
        R = quaternion.to_matrix(Q / norm)
    elif rpy is not None:
        R = euler.rpy_to_matrix(as_array(rpy, (3,), "rpy"))
    else:
        R = np.eye(3)
    return se3.from_rotation_translation(R, p)


def starts(chain, restarts: int = RESTARTS, *, seed: int = 0, limits: bool = True) -> np.ndarray:
    """The starts :func:`solve` tries, in order, for a target given no ``q0``: ``(restarts + 1, n)``.

    Row 0 is the middle of each joint's range (0 for a joint without limits); row ``k`` is drawn from
    ``(seed, k)`` alone, uniform in a box about that middle which grows from a quarter of each range (``k = 1``)
    to all of it (``k >= 11``).
    """
    _check_counts(seed, restarts, 1)
    prob = _Problem(chain, False, limits, (1.0, 1.0), 1)
    return np.array([prob.centre()] + [prob.start(int(seed), k) for k in range(1, int(restarts) + 1)])

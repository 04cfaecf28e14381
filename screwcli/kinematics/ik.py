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
own, so the answer for a target does not depend on the batch it came in or on the thread count. The starts of
all targets run together in one pool of at most ``CHUNK`` (target, start) pairs, refilled at every iteration
(:class:`_Schedule`): a batch never waits on its worst target, and the memory depends on neither the batch nor
the number of restarts.

Conventions: twists ``(v, omega)``; targets ``(..., 4, 4)`` poses in the base frame (or ``(..., 3)`` positions
with ``position_only``); ``q`` ``(..., n)`` in radians and metres.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from .._array import as_array
from ..constants import IK_MAX_ITER as MAX_ITER  # damped Newton iterations per start
from ..constants import IK_RESTARTS as RESTARTS  # random starts after the first, for targets not yet solved
from ..constants import MAX_MAGNITUDE
from ..errors import ScrewError
from ..lie import euler, quaternion, se3
from .subproblems import wrap_angle

TOL = 1e-9  # position tolerance in metres times max(1, chain size); rotation tolerance in radians
CHUNK = 8192  # (target, start) pairs descended together at most: the working memory is bounded by it
TARGETS = 2 * CHUNK  # targets scheduled together at most (their bookkeeping is O(targets))
WIDTH = 64  # starts of one target descended at once at most (all 51 of the default)
FLOOR = 512  # the pool is filled with further starts up to this many rows: few rows cost about as much as these
BLOCK = 64  # random starts drawn from one generator
MAX_RESTARTS = 10**6  # the most restarts one call may ask for (each costs up to MAX_ITER iterations)
MAX_ITERATIONS = 10**4  # the most iterations per start one call may ask for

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
    return max(1.0, max(float(np.linalg.norm(p)) for p in points))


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
        self.width = 3 if position_only else 6  # rows of the error twist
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
        self.lo_col, self.hi_col = self.lo[:, None], self.hi[:, None]  # for batch-last q (n, N)
        self.turn_rows, self.wrap_rows = np.flatnonzero(self.turnable), np.flatnonzero(self.wrap)
        self.lo_turn, self.hi_turn = self.lo_col[self.turn_rows], self.hi_col[self.turn_rows]
        self.layout = _Layout(chain.n, self.width, position_only)

    def project_last(self, q):
        """``(q within the limits, which joints were clipped)`` for ``q`` ``(n, N)`` (batch-last; changed in place).

        A revolute joint past a limit first tries the same angle a whole turn back (the same pose, so the step
        is as good), which lets a joint whose range spans about a turn come round the other way; only where that
        is outside the range too is it clipped. Wrapped joints go to ``(-pi, pi]``.
        """
        over, under = q > self.hi_col, q < self.lo_col
        out = over | under
        if self.wrap_rows.size:
            q[self.wrap_rows] = wrap_angle(q[self.wrap_rows])
        if not np.count_nonzero(out):
            return q, out
        t = self.turn_rows
        if t.size:
            turn = 2.0 * np.pi
            hi, lo = self.hi_turn, self.lo_turn
            x = q.take(t, axis=0)
            down = x - turn * np.ceil((x - hi) / turn)
            up = x + turn * np.ceil((lo - x) / turn)
            q[t] = np.where(over.take(t, axis=0) & (down >= lo), down,
                            np.where(under.take(t, axis=0) & (up <= hi), up, x))
            out = (q > self.hi_col) | (q < self.lo_col)
        np.maximum(q, self.lo_col, out=q)
        np.minimum(q, self.hi_col, out=q)
        return q, out

    def centre(self) -> np.ndarray:
        """The first start: the middle of each joint's range (0 for a joint without limits)."""
        finite = np.isfinite(self.lo) & np.isfinite(self.hi)
        return np.where(finite, 0.5 * (np.where(finite, self.lo, 0.0) + np.where(finite, self.hi, 0.0)), 0.0)

    def start(self, seed: int, k: int) -> np.ndarray:
        """Start ``k >= 1``, the same for every target, drawn from ``(seed, k)`` alone: uniform in a box about
        the centre of the ranges that grows from a quarter of each range (k = 1) to all of it (k >= 11). Near
        the centre a start succeeds more often (on the Panda 82% against 50%), far from it it reaches the
        targets near the limits."""
        frac = min(1.0, 0.25 + 0.075 * (k - 1))
        mid = 0.5 * (self.start_lo + self.start_hi)
        # rng.uniform(lo, hi) is lo + (hi - lo) * rng.random(): the unit draws are kept (seeding a generator
        # costs ~0.1 ms, a tenth of a small batch's time for its 50 starts)
        n = len(mid)
        u = _unit_draws(int(seed), int(k), n) if k < BLOCK else np.random.default_rng([seed, k]).random(n)
        return mid + frac * ((self.start_lo + (self.start_hi - self.start_lo) * u) - mid)

    def done(self, perr, rerr):
        ok = perr <= self.tol_p
        if not self.position_only:
            ok &= rerr <= self.tol_r
        return ok


@functools.lru_cache(maxsize=4 * BLOCK)
def _unit_draws(seed: int, k: int, n: int) -> np.ndarray:
    """``default_rng([seed, k]).random(n)``, read-only, kept for the first ``BLOCK`` starts (the same for every
    call; those of many restarts are drawn each time, so the memory does not grow with them)."""
    u = np.random.default_rng([seed, k]).random(n)
    u.flags.writeable = False
    return u


def _sum(spec: str, *operands) -> np.ndarray:
    """``np.einsum(spec, *operands)`` over batch-last operands of two columns or more (the batch the last axis of
    each, and of the result), with the same arithmetic for every column whatever the batch: einsum orders its
    sums by the operands' layout, so they are made C-contiguous (a batch of one is laid out, and summed,
    otherwise: :func:`_pad` makes it two)."""
    return np.einsum(spec, *(np.ascontiguousarray(x) for x in operands))


def _pad(*arrays):
    """Batch-last ``arrays`` of one column as two (the same twice), for :func:`_sum`; others as they are."""
    return tuple(np.concatenate([x, x], axis=-1) for x in arrays) if arrays[0].shape[-1] == 1 else arrays


_NEXT, _AFTER = [1, 2, 0], [2, 0, 1]


def _cross(a, b):
    """``a x b`` over the first axis of ``(3, N)`` arrays."""
    return a[_NEXT] * b[_AFTER] - a[_AFTER] * b[_NEXT]


def _far_axis(Rf: np.ndarray, cf: np.ndarray, sf: np.ndarray) -> np.ndarray:
    """Unit axes ``(3, >= n)`` of rotations ``Rf (3, 3, n)`` beyond a quarter turn (``cos cf < 0``), signed along
    ``sf (3, n)`` (their ``sin(theta) omega``): ``(R + R^T)/2 - cos I = (1 - cos) omega omega^T``, its largest
    column. Padded as :func:`_pad` pads; the caller takes the first ``n`` columns."""
    B = 0.5 * (Rf + Rf.transpose(1, 0, 2))
    B[0, 0] -= cf
    B[1, 1] -= cf
    B[2, 2] -= cf
    col = B[:, np.argmax(B[[0, 1, 2], [0, 1, 2]], axis=0), np.arange(cf.size)]
    col, sf = _pad(col, sf)
    axis = col / np.sqrt(_sum("in,in->n", col, col))
    axis *= np.where(_sum("in,in->n", axis, sf) < 0.0, -1.0, 1.0)
    return axis


def body_error(g, target):
    """The body twist error ``V_b = log(g^-1 g_d)^vee`` ``(6, N)``, ``|p_d - p|`` and the rotation angle ``(N,)``
    for poses ``g`` and ``target`` ``(4, 4, N)`` (batch-last).

    With ``R_e = R^T R_d``, ``p_e = R^T (p_d - p)`` and the rotation vector ``w = omega theta`` of ``R_e``,
    ``V_b = (p_e - w x p_e / 2 + beta w x (w x p_e), w)``, ``beta = (1 - (theta/2) cot(theta/2)) / theta^2``
    (``se3.log`` times ``theta``, MLS sec. 2.3.2), written out for the batch (as in ``so3.log``, the axis of a
    rotation beyond a quarter turn is read from the symmetric part of ``R_e``).
    """
    N = g.shape[-1]
    if N == 1:  # the same arithmetic as in any batch (_sum)
        e, perr, theta = body_error(*_pad(g, target))
        return e[:, :1], perr[:1], theta[:1]
    R, p = g[:3, :3], g[:3, 3]
    Re = _sum("jin,jkn->ikn", R, target[:3, :3])
    pe = _sum("jin,jn->in", R, target[:3, 3] - p)
    s = 0.5 * (Re[_AFTER, _NEXT] - Re[_NEXT, _AFTER])  # the vee of the skew part: (R32 - R23, R13 - R31, R21 - R12)
    sin = np.sqrt(_sum("in,in->n", s, s))
    cos = 0.5 * (Re[0, 0] + Re[1, 1] + Re[2, 2] - 1.0)
    theta = np.arctan2(sin, cos)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = s * np.divide(theta, sin, out=np.ones(N), where=sin > 0)  # theta / sin(theta), 1 at 0
        t2 = theta * theta
        half = 0.5 * theta
        beta = np.where(theta < 1e-2, 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0,
                        (1.0 - half * np.cos(half) / np.sin(half)) / t2)
    wxp = _cross(w, pe)
    e = np.empty((6, N))
    e[:3] = pe - 0.5 * wxp + beta * _cross(w, wxp)
    e[3:] = w
    far = np.flatnonzero(cos < 0.0)
    if far.size:  # beyond a quarter turn the axis comes from (R + R^T)/2 - cos I = (1 - cos) omega omega^T
        axis = _far_axis(Re[:, :, far], cos[far], s[:, far])
        tf = theta[far]
        wf = axis[:, : far.size] * tf
        half = 0.5 * tf
        beta = (1.0 - half * np.cos(half) / np.sin(half)) / (tf * tf)
        pf = pe[:, far]
        wxp = _cross(wf, pf)
        e[:3, far] = pf - 0.5 * wxp + beta * _cross(wf, wxp)
        e[3:, far] = wf
    return e, np.sqrt(_sum("in,in->n", pe, pe)), theta


def _step(J, e, lam, free=None):
    """The damped Newton step over the free joints, ``(N, n)``, for ``J`` ``(r, n, N)`` and ``e`` ``(r, N)``
    (batch-last: numpy's batched matrix products and solves of 6 x 6 matrices cost more in calls than in
    arithmetic): ``J^T (J J^T + lambda s I)^-1 e`` for ``n >= r`` rows, else ``(J^T J + lambda s I)^-1 J^T e``
    (the same step, on the smaller matrix); ``s`` is the mean eigenvalue of that matrix, so ``lambda`` is
    relative. ``free`` ``(N, n)``: the joints that may move (the others' columns are zeroed)."""
    if J.shape[-1] == 1:  # the same arithmetic as in any batch (_sum)
        J, e = _pad(J, e)
        lam = np.concatenate([lam, lam])
        free = None if free is None else np.concatenate([free, free])
        return _step(J, e, lam, free)[:1]
    if free is not None:
        J = J * free.T
    r, n, N = J.shape
    if n >= r:
        A = _sum("ikn,jkn->ijn", J, J)
        b = e
    else:
        A = _sum("kin,kjn->ijn", J, J)
        b = _sum("kin,kn->in", J, e)
    k = A.shape[0]
    diag = np.arange(k)
    scale = A[diag, diag].sum(axis=0) / k
    A[diag, diag] += lam * np.where(scale > 0, scale, 1.0)
    x = _cholesky_solve(A, b)
    dq = (_sum("kin,kn->in", J, x) if n >= r else x).T
    return np.where(np.isfinite(dq), dq, 0.0)


def _cholesky_solve(A, b):
    """``A^-1 b`` for symmetric positive definite ``A`` ``(k, k, N)`` and ``b`` ``(k, N)``, batch-last: Cholesky
    ``A = L L^T`` over the whole batch at once, right-looking (each column of ``L``, once known, is taken out of
    the rest of ``A`` and of ``b`` in one operation), so that a 6 x 6 system costs a few dozen numpy calls."""
    k, N = b.shape
    S = A.copy()
    L = np.empty_like(A)
    inv = np.empty((k, N))
    x = b.copy()
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for j in range(k):  # the factor, and L y = b
            d = np.sqrt(np.maximum(S[j, j], 1e-300))
            inv[j] = 1.0 / d
            col = S[j + 1 :, j] * inv[j]
            S[j + 1 :, j + 1 :] -= col[:, None] * col[None, :]
            L[j + 1 :, j] = col
            x[j] *= inv[j]
            x[j + 1 :] -= col * x[j]
        for i in reversed(range(k)):  # L^T x = y
            x[i] *= inv[i]
            x[:i] -= L[i, :i] * x[i]
    return x


class _Layout:
    """Where each quantity of a (target, start) pair under descent sits in the packed batch-last array of the pool
    (one column per pair, so that taking, joining and updating pairs is one numpy call each): the iterate ``q``
    (n rows), the error twist ``e`` (r), the Jacobian ``J`` (r n, row-major ``(r, n)``), ``cost = |e|^2``, the
    position and rotation errors (the rows an evaluation writes), then the damping ``lam``, the cost ``mark`` at
    the last window, the iterations ``it`` spent, and the target (``R_d`` row-major and ``p_d``, or ``p_d``)."""

    def __init__(self, n: int, r: int, position_only: bool):
        self.q = slice(0, n)
        self.e = slice(n, n + r)
        self.J = slice(n + r, n + r + r * n)
        c = n + r + r * n
        self.cost, self.perr, self.rerr = c, c + 1, c + 2
        self.evaluated = c + 3  # rows an evaluation writes
        self.lam, self.mark, self.it = c + 3, c + 4, c + 5
        self.target = slice(c + 6, c + 6 + (3 if position_only else 12))
        self.size = self.target.stop


class _Rows:
    """The (target, start) pairs under descent: ``t`` the target and ``k`` the start of each, and ``X`` their
    packed state (:class:`_Layout`), one column each."""

    __slots__ = ("t", "k", "X", "L")

    def __init__(self, t, k, X, L: _Layout):
        self.t, self.k, self.X, self.L = t, k, X, L

    @classmethod
    def empty(cls, prob: _Problem) -> _Rows:
        i = np.empty(0, dtype=np.int64)
        return cls(i, i, np.empty((prob.layout.size, 0)), prob.layout)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def q(self):  # (R, n)
        return self.X[self.L.q].T

    @property
    def perr(self):
        return self.X[self.L.perr]

    @property
    def rerr(self):
        return self.X[self.L.rerr]

    @property
    def it(self):
        return self.X[self.L.it].astype(np.int64)

    def take(self, index) -> _Rows:
        """The rows at ``index`` (a mask or indices), ``X`` C-contiguous (``X[:, index]`` is not, and the
        sums of products (einsum) of the kernels below would then sum in another order)."""
        if index.dtype == bool:
            return _Rows(self.t.compress(index), self.k.compress(index), self.X.compress(index, axis=1), self.L)
        return _Rows(self.t.take(index), self.k.take(index), self.X.take(index, axis=1), self.L)


def _pad_columns(*arrays):
    """Batch-last ``arrays`` of one column as two (the same twice): numpy's einsum sums in another order
    for a batch of one, so every kernel below computes a batch of one as two, and any column the same whatever
    its batch."""
    return tuple(np.concatenate([x, x], axis=-1) for x in arrays)


def _evaluate(prob: _Problem, Y, target) -> None:
    """Fill the rows of ``Y`` ``(evaluated, C)`` that an evaluation writes (:class:`_Layout`) at its ``q`` rows,
    for ``target`` ``(12 or 3, C)``: the error twist and the Jacobian, ``|e|^2`` and the errors.

    Full pose: the body twist error ``V_b = log(g^-1 g_d)^vee`` and the body Jacobian (MLS eq. 3.55), both
    turned into the base axes, ``(R v_b, R omega_b)`` and ``blockdiag(R, R) J^b``: the hybrid Jacobian and the
    error :func:`hybrid_error`. ``blockdiag(R, R)`` is orthogonal, so the damped step of :func:`_dls` (and the
    damping's scale, a trace) is that of the body frame; the sweep gives the hybrid frame for less.
    Position only: the base-frame position error ``p_d - p`` and the linear rows of the hybrid Jacobian.
    """
    C = Y.shape[1]
    if C == 1:
        Y2, T2 = _pad_columns(Y, target)
        _evaluate(prob, Y2, T2)
        Y[:] = Y2[:, :1]
        return
    L = prob.layout
    n, r = prob.chain.n, prob.width
    J = Y[L.J].reshape(r, n, C)
    if prob.chain._derived.one_to_one:  # q is finite and within bounds (it is projected): straight to the engine
        Rt, p = prob.chain.engine.pose_hybrid(np.ascontiguousarray(Y[L.q]), J)
    else:
        g, Jh = prob.chain.fk_jacobian(Y[L.q].T, "hybrid")
        J[:] = np.moveaxis(Jh, 0, -1)[:r]
        Rt, p = np.ascontiguousarray(np.moveaxis(g[:, :3, :3], 0, -1).transpose(1, 0, 2)), g[:, :3, 3].T
    e = Y[L.e]
    if prob.position_only:
        np.subtract(target, p, out=e)
        Y[L.cost] = _dot3(e, e)
        np.sqrt(Y[L.cost], out=Y[L.perr])
        Y[L.rerr] = np.nan
        return
    Y[L.perr], Y[L.rerr] = hybrid_error(target[:9].reshape(3, 3, C), target[9:], Rt, p, e)
    Y[L.cost] = np.einsum("in,in->n", e, e)


def hybrid_error(Rd, pd, Rt, p, e):
    """The body twist error ``V_b = log(g^-1 g_d)^vee`` in the base axes, ``(R v_b, R omega_b)``, into ``e``
    ``(6, N)``, and ``(|p_d - p|, the rotation angle)`` ``(N,)``, for ``g = (R, p)`` given as ``R^T`` ``(3, 3,
    N)`` and ``p`` ``(3, N)`` and targets ``R_d`` ``(3, 3, N)``, ``p_d`` ``(3, N)`` (batch-last, ``N >= 2``).

    With ``d = p_d - p`` and the rotation vector ``w`` of ``R_d R^T`` (``R`` times that of ``R^T R_d``), it is
    :func:`body_error`'s ``V_b`` turned by ``R``: ``(d - w x d / 2 + beta w x (w x d), w)``,
    ``beta = (1 - (theta/2) cot(theta/2)) / theta^2``, and ``w x (w x d) = w (w . d) - theta^2 d``. Written in
    elementwise calls on rows (numpy's einsum and fancy indexing cost several times a multiplication on the few
    columns of a pool's tail).
    """
    N = e.shape[-1]
    Rs = Rd[:, 0, None] * Rt[0]  # R_d R^T, one column k of R_d with row k of R^T at a time
    Rs += Rd[:, 1, None] * Rt[1]
    Rs += Rd[:, 2, None] * Rt[2]
    flat = Rs.reshape(9, N)
    s = flat.take(_SKEW_UP, axis=0)
    s -= flat.take(_SKEW_DOWN, axis=0)
    s *= 0.5  # the vee of the skew part: (R32 - R23, R13 - R31, R21 - R12) / 2
    sin = np.sqrt(_dot3(s, s))
    cos = 0.5 * (flat[0] + flat[4] + flat[8] - 1.0)
    theta = np.arctan2(sin, cos)
    w = e[3:]
    np.multiply(s, np.divide(theta, sin, out=np.ones(N), where=sin > 0), out=w)  # theta / sin(theta), 1 at 0
    far = (cos < 0.0).nonzero()[0]
    if far.size:  # beyond a quarter turn the axis comes from (R + R^T)/2 - cos I = (1 - cos) omega omega^T
        axis = _far_axis(Rs[:, :, far], cos[far], s[:, far])
        w[:, far] = axis[:, : far.size] * theta[far]
    t2 = theta * theta
    half = 0.5 * theta
    with np.errstate(divide="ignore", invalid="ignore"):  # (the series is taken where theta is small)
        beta = np.where(theta < 1e-2, (t2 * (1.0 / 30240.0) + 1.0 / 720.0) * t2 + 1.0 / 12.0,
                        (1.0 - half / np.tan(half)) / t2)
    d = pd - p
    wxd = w.take(_NEXT_A, axis=0) * d.take(_AFTER_A, axis=0)
    wxd -= w.take(_AFTER_A, axis=0) * d.take(_NEXT_A, axis=0)
    lin = e[:3]
    np.multiply(w, _dot3(w, d), out=lin)
    lin -= t2 * d
    lin *= beta
    lin -= 0.5 * wxd
    lin += d
    return np.sqrt(_dot3(d, d)), theta


_NEXT_A, _AFTER_A = np.array(_NEXT), np.array(_AFTER)
_SKEW_UP, _SKEW_DOWN = np.array([7, 2, 3]), np.array([5, 6, 1])  # (2,1), (0,2), (1,0) and (1,2), (2,0), (0,1)


def _dot3(a, b):
    """``a . b`` over the first axis of ``(3, N)`` arrays, in that order (the same for any ``N``)."""
    out = a[0] * b[0]
    out += a[1] * b[1]
    out += a[2] * b[2]
    return out


def _dls(J, e, lam):
    """The damped Newton step ``(n, N)`` of :func:`_step`, ``J^T (J J^T + lambda s I)^-1 e`` (``n >= r``) or
    ``(J^T J + lambda s I)^-1 J^T e``, for ``J`` ``(r, n, N)``, ``e`` ``(r, N)`` (batch-last, C-contiguous: the
    sums of einsum go in an order set by the layout), solved by :func:`_spd_solve`."""
    r, n, N = J.shape
    if N == 1:
        J2, e2, lam2 = _pad_columns(J, e, lam)
        return _dls(J2, e2, lam2)[:, :1]
    k = min(r, n)
    M = np.empty((k, k + 1, N))
    if n >= r:
        M[:, :k] = np.einsum("ikn,jkn->ijn", J, J)
        M[:, k] = e
    else:
        M[:, :k] = np.einsum("kin,kjn->ijn", J, J)
        M[:, k] = np.einsum("kin,kn->in", J, e)
    diag = M.reshape(k * (k + 1), N)[:: k + 2]
    scale = np.add.reduce(diag, axis=0) / k
    diag += lam * np.where(scale > 0, scale, 1.0)
    x = _spd_solve(M)
    dq = np.einsum("kin,kn->in", J, x) if n >= r else x
    return np.where(np.isfinite(dq), dq, 0.0)


def _spd_solve(M):
    """``x`` ``(k, N)`` with ``A x = b`` for ``M = [A | b]`` ``(k, k + 1, N)``, ``A`` symmetric positive definite,
    over the whole batch at once (batch-last): Gaussian elimination without pivoting (``A`` is positive definite:
    backward stable as Cholesky is), each column taken out of the rows below it in one call, ``U`` kept in ``M``,
    then back substitution a column at a time, with no sums: about 30 numpy calls for a 6 x 6 system, whatever
    the batch. ``M`` is overwritten."""
    k = M.shape[0]
    for j in range(k):
        row = M[j, j + 1 :]
        np.divide(row, M[j, j], out=row)  # the rest of row j of U, and its right-hand side
        if j + 1 < k:
            M[j + 1 :, j + 1 :] -= M[j + 1 :, j, None] * row
    x = M[:, k]
    for c in range(k - 1, 0, -1):  # x_c is known: take it out of the rows above
        x[:c] -= M[:c, c] * x[c]
    return x


def _iterate(prob: _Problem, rows: _Rows, fresh=None):
    """One damped Newton iteration of every row, and the first evaluation of the ``fresh`` starts ``(t, k, q,
    T)`` (``q`` batch-first, ``T`` batch-last), in one call of the kinematics: ``(rows, finished, success)``,
    the fresh rows appended.

    A row is finished when it reaches its target, when no damping makes a step lower its error, when
    ``|V_b|^2`` has not halved over its last ``WINDOW`` iterations (a local minimum, often against a limit: a
    fresh start does better than more iterations), or after ``max_iter`` iterations. Every row is computed
    on its own: what happens to it does not depend on the other rows.
    """
    L = prob.layout
    n, r = prob.chain.n, prob.width
    R = len(rows)
    X = rows.X
    if R:
        q = X[L.q]
        J, e, lam = X[L.J].reshape(r, n, R), X[L.e], X[L.lam]
        qn, clipped = prob.project_last(q + _dls(J, e, lam))
        blocked = clipped & (qn == q)  # pressed against a limit it already sits on
        again = np.logical_or.reduce(blocked, axis=0).nonzero()[0]
        if again.size:  # freeze those joints and solve again, so that the others still move
            Ja = J.take(again, axis=2)
            Ja *= ~blocked.take(again, axis=1)
            dq2 = _dls(Ja, e.take(again, axis=1), lam.take(again))
            qn[:, again] = prob.project_last(q.take(again, axis=1) + dq2)[0]
    if fresh is not None:
        t, k, q0, T0 = fresh
        m = len(t)
        new = np.empty((L.size, m))
        new[L.target] = T0.reshape(-1, m) if prob.position_only else np.concatenate(
            [T0[:3, :3].reshape(9, m), T0[:3, 3]])
        new[L.lam] = LAMBDA0
        new[L.it] = 0.0
        new[L.cost] = np.inf  # (replaced below)
        X = np.concatenate([X, new], axis=1) if R else new
        rows = _Rows(np.concatenate([rows.t, t]), np.concatenate([rows.k, k]), X, L)
    C = X.shape[1]
    Y = np.empty((L.evaluated, C))
    if R:
        Y[L.q, :R] = qn
    if fresh is not None:
        Y[L.q, R:] = prob.project_last(np.array(q0.T, order="C"))[0]
    _evaluate(prob, Y, X[L.target])
    better = np.ones(C, dtype=bool)
    if R:
        better[:R] = Y[L.cost, :R] < X[L.cost, :R]
        lam = X[L.lam, :R]
        X[L.lam, :R] = np.where(better[:R], np.maximum(lam * SHRINK, LAMBDA_MIN), lam * GROW)
        X[L.it, :R] += 1.0
    np.copyto(X[: L.evaluated], Y, where=better)
    if fresh is not None:
        X[L.mark, R:] = X[L.cost, R:]
    cost, it = X[L.cost], X[L.it]
    success = prob.done(X[L.perr], X[L.rerr])
    window = (it % WINDOW == 0) & (it > 0)
    stalled = window & ~(cost < 0.5 * X[L.mark])
    np.copyto(X[L.mark], cost, where=window)
    finished = success | (X[L.lam] > LAMBDA_MAX) | stalled | (it >= prob.max_iter)
    if n == 0:
        finished[:] = True
    return rows, finished, success


def _descend(prob: _Problem, target, q):
    """Damped Newton from each row of ``q`` towards the same row of ``target`` (batch-first), every row at
    once: ``(q, success, position error, rotation error, iterations)``."""
    N = len(q)
    out_q = np.empty_like(q)
    out_s, out_p, out_r = np.zeros(N, dtype=bool), np.empty(N), np.empty(N)
    out_i = np.zeros(N, dtype=np.int64)
    fresh = (np.arange(N), np.zeros(N, dtype=np.int64), q, _last(target))
    rows, finished, success = _iterate(prob, _Rows.empty(prob), fresh)
    while True:
        f = np.flatnonzero(finished)
        if f.size:
            t = rows.t[f]
            done = rows.take(f)
            out_q[t], out_s[t], out_p[t], out_r[t], out_i[t] = done.q, success[f], done.perr, done.rerr, done.it
            rows = rows.take(~finished)
        if not len(rows):
            return out_q, out_s, out_p, out_r, out_i
        rows, finished, success = _iterate(prob, rows)


def _last(target):
    """Targets ``(N, 4, 4)`` or ``(N, 3)`` batch-last, contiguous."""
    return np.ascontiguousarray(np.moveaxis(target, 0, -1))


class _Starts:
    """The starts of :meth:`_Problem.start` (``k = 0``: the centre), ``k <= last``, each drawn once and kept
    ``BLOCK`` at a time while in use (so their memory does not grow with the number of restarts)."""

    def __init__(self, prob: _Problem, seed: int, last: int):
        self.prob, self.seed, self.last = prob, seed, last
        self.blocks: dict[int, np.ndarray] = {}

    def __call__(self, k: np.ndarray) -> np.ndarray:
        out = np.empty((len(k), self.prob.chain.n))
        block = k // BLOCK
        for b in sorted(set(block.tolist())):  # (np.unique's first call imports numpy.ma: 20-90 ms)
            rows = self.blocks.get(b)
            if rows is None:
                if len(self.blocks) >= 8:
                    self.blocks.clear()
                rows = np.empty((BLOCK, self.prob.chain.n))
                for j in range(b * BLOCK, min((b + 1) * BLOCK, self.last + 1)):
                    rows[j - b * BLOCK] = self.prob.start(self.seed, j) if j else self.prob.centre()
                self.blocks[b] = rows
            here = block == b
            out[here] = rows[k[here] - b * BLOCK]
        return out


class _Schedule:
    """Which (target, start) pairs are descended at each iteration, and what each target's answer is.

    A target takes its first successful start, else its best one (least badness, the first of equals), and is
    charged the iterations of the starts up to the one it took: the answer and the count of trying its starts
    one by one. Here they run together instead: the pairs under descent form one pool of at most ``CHUNK``
    rows, advanced one iteration at a time; finished rows leave and new ones enter at every iteration: start
    0 of the targets not begun, in order, then further starts of the targets not yet solved. A target runs up
    to ``WIDTH`` starts at once: ``2^f`` of them after ``f`` failed, and more while the pool holds fewer than
    ``FLOOR`` rows (an iteration then costs about the same whatever its rows). Starts after one that succeeded
    are dropped; those before it run to their end, since one of them could succeed, and would be the answer.
    """

    def __init__(self, prob: _Problem, target, q0, seed: int, restarts: int):
        N, n = q0.shape
        self.prob, self.target, self.q0, self.N = prob, _last(target), q0, N
        self.none = restarts + 1  # "no start": past the last one
        self.win = np.full(N, self.none, dtype=np.int64)  # the first start that succeeded
        self.next = np.zeros(N, dtype=np.int64)  # the next start to launch
        self.charged_to = np.zeros(N, dtype=np.int64)  # the starts before it are finished and charged
        self.flying = np.zeros(N, dtype=np.int64)  # rows under descent
        self.failed = np.zeros(N, dtype=np.int64)  # starts finished without success
        self.ring = np.full((N, WIDTH), -1, dtype=np.int32)  # iterations of finished starts not charged, at k % WIDTH
        self.iterations = np.zeros(N, dtype=np.int64)
        self.best = np.full(N, np.inf)
        self.best_k = np.full(N, self.none, dtype=np.int64)
        self.q = np.empty((N, n))
        self.success = np.zeros(N, dtype=bool)
        self.perr, self.rerr = np.full(N, np.inf), np.full(N, np.inf)
        self.begun = 0
        self.starts = _Starts(prob, seed, restarts)

    def launch(self, rows: int):
        """The starts to begin at the next iteration, ``(t, k, q, T)``, or None; ``rows`` are under descent."""
        free = CHUNK - rows
        if free <= 0:
            return None
        parts = []
        if self.begun < self.N:
            t = np.arange(self.begun, min(self.N, self.begun + free))
            self.begun += t.size
            self.next[t] = 1
            self.flying[t] += 1
            free -= t.size
            parts.append((t, np.zeros(t.size, dtype=np.int64), self.q0[t]))
        if free > 0:
            open_ = np.flatnonzero((self.win[: self.begun] == self.none) & (self.next[: self.begun] < self.none))
            if open_.size:
                wide = np.minimum(2 ** np.minimum(self.failed[open_], 20), WIDTH)
                wide = np.maximum(wide, min(WIDTH, max(1, FLOOR // open_.size)))
                count = np.minimum(wide - self.flying[open_], self.none - self.next[open_])
                count = np.minimum(count, self.charged_to[open_] + WIDTH - self.next[open_])
                count = np.maximum(count, 0)
                over = np.cumsum(count) - free
                count = np.maximum(count - np.maximum(over, 0), 0)
                if count.any():
                    t = np.repeat(open_, count)
                    first = np.cumsum(count) - count
                    k = self.next[t] + np.arange(t.size) - np.repeat(first, count)
                    self.next[open_] += count
                    self.flying[open_] += count
                    parts.append((t, k, self.starts(k)))
        if not parts:
            return None
        t = np.concatenate([p[0] for p in parts])
        k = np.concatenate([p[1] for p in parts])
        return t, k, np.concatenate([p[2] for p in parts]), self.target[..., t]

    def retire(self, rows: _Rows, finished, success) -> _Rows:
        """Record the finished rows, charge the targets whose answer is known, and return the rows that go on.

        A (target, start) pair is launched once, so a start that succeeded takes the target when it is the least
        start that did (``win``); a failure counts while the target has no success, when it is less bad than its
        best so far, or as bad and an earlier start (``minimum.at`` and ``fmin.at`` over the finished rows: the
        same answer whatever rows finish together)."""
        f = np.flatnonzero(finished)
        done = rows.take(f)
        t, k, X, L = done.t, done.k, done.X, done.L
        self.ring[t, k % WIDTH] = X[L.it]
        np.subtract.at(self.flying, t, 1)
        ok = success[f]
        won_any = bool(ok.any())
        if won_any:  # the least start that succeeded, if less than one before
            i = np.flatnonzero(ok)
            ts, ks = t[i], k[i]
            before = self.win[ts]
            np.minimum.at(self.win, ts, ks)
            take = (ks == self.win[ts]) & (ks < before)
            i, ts = i[take], ts[take]
            self.q[ts], self.perr[ts], self.rerr[ts] = X[L.q][:, i].T, X[L.perr, i], X[L.rerr, i]
            self.success[ts] = True
            x = np.flatnonzero(~ok)
        else:
            x = np.arange(len(f))
        if x.size:  # the best failure of each target still without a success, if better than one before
            tx = t[x]
            np.add.at(self.failed, tx, 1)
            keep = self.win[tx] == self.none
            x, tx = x[keep], tx[keep]
            kx = k[x]
            b = _badness(self.prob, X[L.perr, x], X[L.rerr, x])
            old_b, old_k = self.best[tx], self.best_k[tx]
            np.fmin.at(self.best, tx, b)  # (nan: never the best)
            new_b = self.best[tx]
            lower = new_b < old_b
            self.best_k[tx[lower]] = self.none
            tie = b == new_b
            np.minimum.at(self.best_k, tx[tie], kx[tie])
            take = tie & (kx == self.best_k[tx]) & (lower | (kx < old_k))
            x, tx = x[take], tx[take]
            self.q[tx], self.perr[tx], self.rerr[tx] = X[L.q][:, x].T, X[L.perr, x], X[L.rerr, x]
        self._charge(t)
        if not won_any:  # no target newly solved: every row not finished goes on
            return rows.take(~finished)
        go_on = ~finished & (rows.k < self.win[rows.t])
        dropped = ~finished & ~go_on  # after a success: never tried when the starts go one by one
        if dropped.any():
            np.subtract.at(self.flying, rows.t[dropped], 1)
        return rows.take(go_on)

    def _charge(self, u):
        """Charge the iterations of the finished starts of targets ``u`` (repeats allowed) in order, up to a
        success, and the success's once every start before it is charged."""
        w = u
        while w.size:  # one start of each target at a time: most have one finished start, few have several
            c = self.charged_to[w]
            slot = c % WIDTH
            v = self.ring[w, slot]
            go = (v >= 0) & (c < self.win[w])
            w, c, slot, v = w[go], c[go], slot[go], v[go]
            self.iterations[w] += v  # (a target repeated in w: the same c, v, added once)
            self.ring[w, slot] = -1
            self.charged_to[w] = c + 1
        win = self.win[u]
        solved = (win < self.none) & (self.charged_to[u] == win)
        if solved.any():
            us = u[solved]
            self.iterations[us] += self.ring[us, win[solved] % WIDTH]
            self.ring[us, win[solved] % WIDTH] = -1
            self.charged_to[us] += 1  # past the success: charged once

    def result(self) -> IKResult:
        return IKResult(self.q, self.success, self.perr, self.rerr, self.iterations)


def _solve_chunk(prob: _Problem, target, q0, seed: int, restarts: int) -> IKResult:
    """Start 0 (``q0``) for every target, then starts ``1, 2, ...`` for those not solved yet (:class:`_Schedule`)."""
    plan = _Schedule(prob, target, q0, seed, restarts)
    rows = _Rows.empty(prob)
    changed = True
    while True:
        # what launch decides changes when rows finish (or while targets wait for their first start)
        fresh = plan.launch(len(rows)) if changed or plan.begun < plan.N else None
        if fresh is None and not len(rows):
            return plan.result()
        rows, finished, success = _iterate(prob, rows, fresh)
        changed = bool(finished.any())
        if changed:
            rows = plan.retire(rows, finished, success)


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
        _bounded(t, "target position")
        return t
    if t.ndim < 2 or t.shape[-2:] != (4, 4):
        hint = " (positions (..., 3) need position_only=True)" if t.ndim >= 1 and t.shape[-1] == 3 else ""
        raise ScrewError(f"target must be poses of shape (..., 4, 4), got {t.shape}{hint}")
    if not np.all(np.isfinite(t)):
        raise ScrewError("target contains nan or inf")
    _bounded(t[..., :3, 3], "target position")
    rigid = se3.is_rigid(t, tol=1e-6)
    if not np.all(rigid):
        first = tuple(int(i) for i in np.argwhere(~rigid)[0]) if t.ndim > 2 else ()
        where = f" (target{list(first)})" if first else ""
        raise ScrewError(f"target is not a rigid motion{where}: its rotation block must be orthonormal with "
                         "determinant 1 and its last row 0 0 0 1")
    return t


def _bounded(p, what: str) -> None:
    """Raise unless every coordinate of the positions ``p`` ``(..., 3)`` is within ``±MAX_MAGNITUDE`` metres."""
    far = ~(np.abs(p) <= MAX_MAGNITUDE)
    if far.any():
        i = tuple(int(x) for x in np.argwhere(far)[0])
        at = f" {list(i[:-1])}" if p.size > 3 else ""  # which target, in a batch of several
        raise ScrewError(f"{what}{at}: {'xyz'[i[-1]]} = {float(p[i]):g} m is beyond ±{MAX_MAGNITUDE:g} m, the "
                         "largest length screw takes (no robot is that large)")


def _check_counts(seed, restarts, max_iter) -> None:
    for name, value, least, most in (("restarts", restarts, 0, MAX_RESTARTS), ("max_iter", max_iter, 1, MAX_ITERATIONS),
                                     ("seed", seed, 0, 2**64 - 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise ScrewError(f"{name} must be a whole number >= {least}, got {value!r}")
        if value > most:
            raise ScrewError(f"{name} must be at most {most:,}, got {value:,}")


def solve(chain, target, q0=None, *, seed: int = 0, restarts: int = RESTARTS, tol=None, max_iter: int = MAX_ITER,
          position_only: bool = False, limits: bool = True) -> IKResult:
    """Joint values that put the tool at ``target``: damped Newton-Raphson on the body twist, with restarts.

    Args:
        chain: a :class:`screwcli.Chain`.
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

    # One chunk of targets after another, each through one pool of at most CHUNK rows: threads do not pay here
    # (bench_ik: 2 threads no faster than 1, slower on a busy machine), since the many small numpy calls of a
    # damped Newton step hold the GIL between them.
    for s in range(0, N, TARGETS):
        e = min(N, s + TARGETS)
        r = _solve_chunk(prob, flat_t[s:e], flat_q0[s:e], int(seed), int(restarts))
        q[s:e], success[s:e], perr[s:e], rerr[s:e], iters[s:e] = r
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
    found = [np.empty((0, chain.n)), np.empty(0, dtype=bool), np.empty(0), np.empty(0), np.empty(0, dtype=np.int64)]
    source = _Starts(prob, int(seed), int(restarts))
    for s in range(0, int(restarts) + 1, CHUNK):  # CHUNK starts at a time: the memory does not grow with restarts
        k = np.arange(s, min(int(restarts) + 1, s + CHUNK))
        starts = source(k)
        starts[k == 0] = first
        q, success, perr, rerr, iters = _descend(prob, np.broadcast_to(t, (len(k),) + t.shape), starts)
        for i in np.flatnonzero(success):
            d = found[0] - q[i]
            d[:, prob.revolute] = wrap_angle(d[:, prob.revolute])
            if not np.any(np.all(np.abs(d) <= 1e-6, axis=-1)):
                for j, x in enumerate((q, success, perr, rerr, iters)):
                    found[j] = np.concatenate([found[j], x[i : i + 1]])
    return IKResult(*found)


def pose(position, *, quaternion_wxyz=None, rpy=None) -> np.ndarray:
    """A target pose ``(..., 4, 4)`` from a position and a quaternion ``(w, x, y, z)`` or URDF roll-pitch-yaw.

    The quaternion need not be unit (it is normalised, scaled first so that neither 1e300 nor 1e-300 overflows
    or underflows; only a zero one is refused); roll-pitch-yaw is URDF's
    ``R = R_z(yaw) R_y(pitch) R_x(roll)`` in radians; with neither, the rotation is the identity.

    Args:
        position: ``(..., 3)`` metres.
        quaternion_wxyz: ``(..., 4)``, or None.
        rpy: ``(..., 3)`` radians, or None.

    Raises:
        ScrewError: shapes, non-finite numbers, a zero quaternion, or both orientations given.
    """
    p = as_array(position, (3,), "position")
    _bounded(p, "position")
    if quaternion_wxyz is not None and rpy is not None:
        raise ScrewError("give the orientation as a quaternion or as roll-pitch-yaw, not both")
    if quaternion_wxyz is not None:
        Q = as_array(quaternion_wxyz, (4,), "quaternion")
        big = np.max(np.abs(Q), axis=-1, keepdims=True)  # scaled before squaring: 1e300 and 1e-300 are fine
        if np.any(big == 0):
            raise ScrewError("quaternion has zero norm: a rotation needs w, x, y, z not all 0 (e.g. 1 0 0 0)")
        Q = Q / big
        R = quaternion.to_matrix(Q / np.linalg.norm(Q, axis=-1, keepdims=True))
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
    return _Starts(prob, int(seed), int(restarts))(np.arange(int(restarts) + 1))

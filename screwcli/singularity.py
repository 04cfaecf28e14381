"""Singular configurations and manipulability (seed sections "Singularities" and "Manipulability"; MLS 3.4).

A configuration is **singular** when the manipulator Jacobian drops rank: ``rank J(q) < min(6, n)``. The rank
is the same in every frame (``J^b = Ad_g^-1 J^s``, ``Ad`` invertible); singular values are not, and are taken
here from the ``hybrid`` Jacobian by default (tool-origin velocity and angular velocity in base axes), so they do
not depend on where the base frame is put.

Shapes: Jacobians ``(..., 6, n)``, singular values ``(..., k)`` with ``k = min(6, n)``, configurations
``(..., n)``, current joint twists ``(..., m, 6)`` in ``(v, omega)`` order (../shared/CONVENTIONS.md).

The seed's four geometric cases are tested on the current twists ``xi_i'`` of the physical joints (MLS
eq. 3.54): a revolute joint's axis is the line through ``q_i = omega_i x v_i`` (the point of the axis nearest
the base origin, since ``v = -omega x q``) along ``omega_i``. Each case is a set of joints whose twists are
linearly dependent, so it is a *sufficient* condition for a singularity, never a necessary one: a configuration
can be singular with no case holding (the elbow manipulator stretched out with its wrist turned). The verdict
``singular`` always comes from the rank; the cases explain it.

Tolerances (all documented defaults, all overridable):

- ``RTOL = 1e-9``: by default a singular value counts as zero when ``sigma <= 1e-9 * max(1, sigma_max)``.
  numpy's ``max(6, n) * eps * sigma_max`` (about 1e-15) answers "is the matrix exactly rank deficient in
  floating point"; a user asks "is this configuration singular", and at round angles (UR5 with
  ``wrist_2_joint = 0``, an elbow at ``pi``) the computed smallest singular value is 1e-16 .. 1e-17 but can be
  1e-12 after a few more roundings (angles converted from degrees, read back from a file). 1e-9 leaves six
  orders of magnitude for rounding while a configuration 1e-6 rad from a singularity is still called regular.
  It is relative because Jacobian entries scale with the robot (metres), with ``max(1, .)`` so an all-zero
  Jacobian is not called full rank. A user's ``tol`` is absolute.
- ``ANGLE_TOL = 1e-9``: two axes are parallel when ``|omega_i x omega_j| <= 1e-9`` (the sine of their angle).
- ``LENGTH_TOL = 1e-9``: relative to the chain's size: distances (between axes, from an axis to a point) below
  ``1e-9 * max(1 m, max_i |q_i|)`` count as zero, ``q_i`` the axis points nearest the base origin. URDF files
  written with few digits (the UR5's has 1e-11 noise in its axes and 1e-12 m in its origins) pass; anything a
  person would call "not on the axis" does not.

For large batches (workspace scans) two shortcuts give the same answers: :func:`conditioning` finds the rank
and the manipulability measures from the extreme singular values alone (a bidiagonal reduction and Laguerre's
iteration, LAPACK wherever the matrix is nearly rank deficient), and the case search first drops, by a
necessary condition on the axes' reciprocal products, the configurations where no case can hold.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations
from typing import NamedTuple

import numpy as np

from .constants import CHUNK
from .errors import ScrewError

RTOL = 1e-9  # rank: sigma <= RTOL * max(1, sigma_max) counts as zero
ANGLE_TOL = 1e-9  # parallel axes: |omega_i x omega_j| <= ANGLE_TOL
LENGTH_TOL = 1e-9  # distances <= LENGTH_TOL * max(1 m, chain size) count as zero

CASES = ("collinear_revolute", "parallel_coplanar_revolute", "intersecting_revolute", "parallel_axes")
ROWS = {"all": slice(0, 6), "linear": slice(0, 3), "angular": slice(3, 6)}
_BUDGET = 1 << 21  # floats per temporary array in the case search: bounds memory whatever the batch


# ---------------------------------------------------------------------------------------------- rank
def _as_matrix(J) -> np.ndarray:
    try:
        a = np.asarray(J, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ScrewError(f"J must be numeric, got {type(J).__name__}: {e}") from None
    if a.ndim < 2:
        raise ScrewError(f"J must have shape (..., 6, n), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ScrewError("J contains nan or inf")
    return a


def singular_values(J) -> np.ndarray:
    """Singular values of a batch of Jacobians, in descending order.

    Args:
        J: ``(..., 6, n)`` (any ``(..., r, n)`` works).

    Returns:
        ``(..., k)``, ``k = min(6, n)``, descending; ``(..., 0)`` when ``n = 0``.
    """
    a = _as_matrix(J)
    if min(a.shape[-2:]) == 0:
        return np.zeros(a.shape[:-2] + (0,))
    return np.linalg.svd(a, compute_uv=False)


def default_tol(sigma) -> np.ndarray:
    """The default rank tolerance ``RTOL * max(1, sigma_max)`` for each matrix of a batch.

    Args:
        sigma: ``(..., k)`` singular values, descending.

    Returns:
        ``(...)`` absolute tolerances.
    """
    s = np.asarray(sigma, dtype=np.float64)
    smax = s[..., 0] if s.shape[-1] else np.zeros(s.shape[:-1])
    return RTOL * np.maximum(1.0, smax)


def _tolerance(sigma: np.ndarray, tol) -> np.ndarray:
    if tol is None:
        return default_tol(sigma)
    try:
        t = np.asarray(tol, dtype=np.float64)
    except (TypeError, ValueError):
        raise ScrewError(f"tol must be a number >= 0, got {tol!r}") from None
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ScrewError(f"tol must be a finite number >= 0, got {tol!r}")
    return np.broadcast_to(t, sigma.shape[:-1]).copy()


def rank(J, tol=None) -> np.ndarray:
    """Numerical rank: how many singular values exceed ``tol``.

    Args:
        J: ``(..., 6, n)``.
        tol: absolute tolerance (a number, or an array broadcasting to the batch); default
            ``RTOL * max(1, sigma_max)`` per matrix, ``RTOL = 1e-9`` (see the module docstring for why).

    Returns:
        ``(...)`` integers in ``[0, min(6, n)]``.
    """
    s = singular_values(J)
    t = _tolerance(s, tol)
    return np.sum(s > t[..., None], axis=-1)


# ---------------------------------------------------------------------------------------------- manipulability
class Manipulability(NamedTuple):
    """The seed's manipulability measures, each ``(...)``."""

    sigma_min: np.ndarray
    inverse_condition: np.ndarray
    yoshikawa: np.ndarray


def _measures(s: np.ndarray) -> Manipulability:
    if s.shape[-1] == 0:  # nothing moves: no ability to move in any direction
        z = np.zeros(s.shape[:-1])
        return Manipulability(z, z.copy(), z.copy())
    smin, smax = s[..., -1], s[..., 0]
    inv = np.where(smax > 0, smin / np.where(smax > 0, smax, 1.0), 0.0)
    return Manipulability(smin.copy(), inv, np.prod(s, axis=-1))


def manipulability(J, rows: str = "all") -> Manipulability:
    """Manipulability measures of a batch of Jacobians (seed, "Manipulability").

    - ``sigma_min``: the smallest of the ``k = min(r, n)`` singular values, ``r`` the rows used;
    - ``inverse_condition``: ``sigma_min / sigma_max`` in ``[0, 1]`` (0 when ``sigma_max = 0``);
    - ``yoshikawa``: the product of the ``k`` singular values, which is ``sqrt(det(J J^T))`` when ``n >= r``,
      ``sqrt(det(J^T J))`` when ``n <= r`` and ``|det J|`` when ``J`` is square (Yoshikawa's measure).

    With ``n = 0`` all three are 0. The full Jacobian mixes metres and radians, so its measures depend on the
    unit of length; ``rows="linear"`` (rows 0:3, ``v``, in m per unit of q) or ``rows="angular"`` (rows 3:6,
    ``omega``, in rad per unit of q) measure one kind of motion in one unit. For the linear rows to mean the
    tool's translational velocity, pass the ``hybrid`` Jacobian.

    The values come from :func:`conditioning` (only the extreme singular values and their product, with
    LAPACK's SVD where the matrix is nearly rank deficient); they agree with :func:`singular_values` to
    ``1e-12`` relative.

    Args:
        J: ``(..., 6, n)``.
        rows: ``"all"``, ``"linear"`` or ``"angular"``.

    Returns:
        Manipulability(sigma_min, inverse_condition, yoshikawa), each ``(...)``.
    """
    c = conditioning(J, rows=rows)
    return Manipulability(c.sigma_min, c.inverse_condition, c.yoshikawa)


# ---------------------------------------------------------------------------------------------- extreme singular values
class Conditioning(NamedTuple):
    """Rank and manipulability of a batch of Jacobians (:func:`conditioning`), each ``(...)``."""

    rank: np.ndarray
    sigma_max: np.ndarray
    sigma_min: np.ndarray
    inverse_condition: np.ndarray
    yoshikawa: np.ndarray


R_EXACT = 1e-3  # below this sigma_min / sigma_max, conditioning() takes LAPACK's singular values
_EPS = float(np.finfo(np.float64).eps)


def conditioning(J, tol=None, rows: str = "all") -> Conditioning:
    """Rank and the manipulability measures of a batch of Jacobians, from their extreme singular values only.

    The same numbers as :func:`rank` and :func:`manipulability` (plus ``sigma_max``), several times faster
    for a large batch, because the middle singular values are never computed:

    1. Each matrix, turned to be tall (``M x k``, ``k = min(r, n)``), is reduced to an upper bidiagonal ``B``
       by Householder reflections from both sides (Golub & Kahan), the first step of LAPACK's SVD and as
       backward stable: the singular values of ``B`` are exactly those of ``J + E``, ``|E| <= c eps |J|``.
    2. ``yoshikawa = prod |B_ii|``; ``sigma_min^2`` and ``sigma_max^2`` are the smallest and largest roots of
       ``det(B^T B - y I)``, found by Laguerre's iteration, which for a polynomial with real roots converges
       monotonically from outside them (from ``y = 0`` and from a Gershgorin bound) and cubically near a
       simple root. The determinant's logarithmic derivatives come from the pivots of ``B^T B - y I = L D
       L^T``, computed from ``B``'s entries by the stationary qd recurrence ``D_i = d_i^2 + s_i``,
       ``s_(i+1) = e_i^2 s_i / D_i - y``, which never forms ``B^T B`` (forming it would square the
       condition number). Iteration stops when a step is below ``4 eps y``, or, in the cubic regime (a step
       ``a`` below ``1e-5 y`` and ``rho = a / a_previous <= 1e-2``), when the next step, ``a rho^3``, would be
       below ``eps y``.
    3. Where ``sigma_min / sigma_max < R_EXACT = 1e-3`` (nearly rank deficient), where ``sigma_min <= 2 tol``
       (the rank is in doubt), where the iteration did not settle in 60 steps, or where anything is not
       finite, the values come from ``np.linalg.svd`` instead, so the rank is always LAPACK's.

    Elsewhere ``sigma_max`` agrees with ``np.linalg.svd`` to a few ``eps`` relative and ``sigma_min`` to a
    few ``eps * sigma_max`` absolute, which is ``< 1e-12`` relative above the ``R_EXACT`` cut-off (tested on
    random, graded and near-singular matrices against ``scipy.linalg.svdvals``).

    Args:
        J: ``(..., 6, n)``.
        tol: absolute rank tolerance (a number or an array broadcasting to the batch); default
            ``RTOL * max(1, sigma_max)`` per matrix.
        rows: ``"all"``, ``"linear"`` or ``"angular"``: which rows of ``J`` (see :func:`manipulability`).

    Returns:
        Conditioning(rank, sigma_max, sigma_min, inverse_condition, yoshikawa), each ``(...)``; ``rank`` is
        that of the rows used.
    """
    if rows not in ROWS:
        raise ScrewError(f"unknown rows {rows!r}: choose one of {', '.join(ROWS)}")
    a = _as_matrix(J)
    if rows != "all" and a.shape[-2] != 6:
        raise ScrewError(f"rows={rows!r} needs a Jacobian of shape (..., 6, n), got {a.shape}")
    block = a[..., ROWS[rows], :]
    batch, (r, n) = block.shape[:-2], block.shape[-2:]
    k = min(r, n)
    total = int(np.prod(batch, dtype=np.int64))
    if k == 0:  # nothing moves: no ability to move in any direction
        _tolerance(np.zeros(batch + (1,)), tol)  # still refuse a bad tol
        z = np.zeros(batch)
        return Conditioning(np.zeros(batch, dtype=np.intp), z, z.copy(), z.copy(), z.copy())
    if tol is not None:
        try:
            tol = np.broadcast_to(np.asarray(tol, dtype=np.float64), batch).reshape(total)
        except (TypeError, ValueError):
            raise ScrewError(f"tol must be a number >= 0 or an array of the batch shape {batch}, got {tol!r}") from None
        _tolerance(tol[:, None], tol)  # finite and >= 0
    flat = block.reshape(total, r, n)
    smin, smax, prod = np.empty(total), np.empty(total), np.empty(total)
    ok = np.empty(total, dtype=bool)

    def fast(s: int, e: int) -> None:
        tall = flat[s:e].transpose(2, 1, 0) if n >= r else flat[s:e].transpose(1, 2, 0)  # (M, k, C)
        d, sup = _bidiagonal(np.array(tall, order="C"))
        smin[s:e], smax[s:e], prod[s:e], ok[s:e] = _extremes(d, sup)

    from ._parallel import for_chunks

    for_chunks(fast, total, CHUNK)
    t = _tolerance(smax[:, None], tol)
    ok &= (smin > 2.0 * t) & (smin >= R_EXACT * smax)
    rk = np.full(total, k, dtype=np.intp)
    slow = np.flatnonzero(~ok)
    if len(slow):
        s = np.linalg.svd(flat[slow], compute_uv=False)
        smin[slow], smax[slow], prod[slow] = s[:, -1], s[:, 0], np.prod(s, axis=-1)
        if tol is None:
            t[slow] = default_tol(s)
        rk[slow] = np.sum(s > t[slow, None], axis=-1)
    inv = np.where(smax > 0, smin / np.where(smax > 0, smax, 1.0), 0.0)
    return Conditioning(*(x.reshape(batch) for x in (rk, smax, smin, inv, prod)))


def _bidiagonal(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Golub-Kahan bidiagonalisation by Householder reflections, batch last (overwrites ``A``).

    Args:
        A: ``(M, k, C)``, ``M >= k``: ``C`` tall matrices, the batch on the last axis.

    Returns:
        ``d`` ``(k, C)`` and ``e`` ``(k - 1, C)``: the diagonal and superdiagonal of an upper bidiagonal
        matrix with the singular values of each ``A`` (signs are irrelevant).
    """
    M, k, C = A.shape
    d = np.empty((k, C))
    e = np.empty((max(k - 1, 0), C))
    for j in range(k):
        # from the left: zero column j below the diagonal
        x = A[j:, j]
        nn = np.einsum("ic,ic->c", x, x)
        x0 = x[0].copy()
        d[j] = alpha = np.copysign(np.sqrt(nn), -x0)  # the sign that makes x0 - alpha free of cancellation
        if j < k - 1:
            _reflect(x, x0, alpha, nn, A[j:, j + 1 :], left=True)
        # from the right: zero row j right of the superdiagonal
        if j < k - 2:
            y = A[j, j + 1 :]
            nn = np.einsum("ic,ic->c", y, y)
            y0 = y[0].copy()
            e[j] = alpha = np.copysign(np.sqrt(nn), -y0)
            _reflect(y, y0, alpha, nn, A[j + 1 :, j + 1 :], left=False)
        elif j == k - 2:
            e[j] = A[j, j + 1]
    return d, e


def _reflect(x, x0, alpha, nn, S, left: bool) -> None:
    """Apply the reflection ``I - beta v v^T`` taking ``x`` to ``alpha e_1`` to the block ``S`` in place.

    ``v = x - alpha e_1`` (written into ``x``), ``beta = 2 / |v|^2``; from the left ``S <- S - beta v (v^T S)``,
    from the right ``S <- S - beta (S v) v^T``. A zero ``x`` gives ``beta = 0``: nothing to do.
    """
    v0 = x0 - alpha
    vv = nn - x0 * x0 + v0 * v0
    beta = np.divide(2.0, vv, out=np.zeros_like(vv), where=vv > 0)
    x[0] = v0
    if left:
        w = np.einsum("ic,ijc->jc", x, S)
        w *= beta
        for i in range(len(S)):  # row by row: small temporaries, several times faster than one broadcast
            S[i] -= x[i] * w
    else:
        u = np.einsum("ijc,jc->ic", S, x)
        u *= beta
        for i in range(len(S)):
            S[i] -= u[i] * x


def _log_derivatives(d2, e2d2, e2, y):
    """``G = sum_i 1 / (y - y_i)`` and ``H = sum_i 1 / (y - y_i)^2`` over the roots ``y_i`` of ``det(B^T B - y I)``.

    From the pivots ``D_i`` of ``B^T B - y I`` (stationary qd): ``log|det| = sum log|D_i|``, so ``G = sum
    D_i' / D_i`` and ``H = -G' = sum (D_i' / D_i)^2 - D_i'' / D_i``, with ``D_i = d_i^2 + s_i`` and the
    derivatives of ``s_(i+1) = e_i^2 s_i / D_i - y`` carried along:
    ``s' <- e_i^2 d_i^2 (D_i'/D_i) / D_i - 1`` and ``s'' <- e_i^2 d_i^2 (D_i''/D_i - 2 (D_i'/D_i)^2) / D_i``.
    """
    k = d2.shape[0]
    s = -y
    s1 = np.full_like(y, -1.0)  # ds/dy
    s2 = np.zeros_like(y)  # d2s/dy2
    G = np.zeros_like(y)
    H = np.zeros_like(y)
    iD, t, u, tt = (np.empty_like(y) for _ in range(4))
    for i in range(k):
        np.add(d2[i], s, out=iD)
        np.divide(1.0, iD, out=iD)
        np.multiply(s1, iD, out=t)  # D'/D
        np.multiply(s2, iD, out=u)  # D''/D
        G += t
        np.multiply(t, t, out=tt)
        H += tt
        H -= u
        if i < k - 1:
            w = e2d2[i] * iD
            tt *= 2.0
            np.subtract(u, tt, out=s2)
            s2 *= w
            np.multiply(t, w, out=s1)
            s1 -= 1.0
            s *= iD
            s *= e2[i]
            s -= y
    return G, H


def _extremes(d: np.ndarray, e: np.ndarray, first: int = 3, most: int = 60):
    """``(sigma_min, sigma_max, prod sigma, settled)`` of upper bidiagonal matrices, batch last (see conditioning).

    Args:
        d: ``(k, C)`` diagonals; e: ``(k - 1, C)`` superdiagonals.
        first: Laguerre steps taken by every matrix before any is tested for convergence.
        most: the most steps; matrices still moving then are reported as not settled.
    """
    k, C = d.shape
    prod = np.prod(np.abs(d), axis=0)
    if k == 1:
        a = np.abs(d[0])
        return a, a.copy(), prod, np.isfinite(a)
    d2, e2 = d * d, e * e
    e2d2 = e2 * d2[:-1]
    # Gershgorin bound on the largest eigenvalue of the tridiagonal B^T B, rows i: d_i^2 + e_(i-1)^2 on the
    # diagonal, |d_i e_i| beside it
    bound = d2.copy()
    bound[1:] += e2
    off = np.abs(d[:-1] * e)
    bound[:-1] += off
    bound[1:] += off
    y = np.concatenate([np.zeros(C), np.max(bound, axis=0) * (1.0 + 8 * _EPS)])  # from below, from above
    d2, e2d2, e2 = np.tile(d2, 2), np.tile(e2d2, 2), np.tile(e2, 2)
    roots = np.full(2 * C, np.nan)
    live = np.arange(2 * C)
    last = np.full(2 * C, np.inf)
    with np.errstate(all="ignore"):  # a pivot is 0 exactly at a root: that step is 0
        for step in range(most):
            G, H = _log_derivatives(d2, e2d2, e2, y)
            root = np.sqrt(np.maximum((k - 1) * (k * H - G * G), 0.0))
            a = k / np.where(G < 0, G - root, G + root)  # the larger denominator
            a[~np.isfinite(a)] = 0.0
            y = y - a
            size = np.abs(a)
            if step + 1 < first:
                last = size
                continue
            ratio = size / last
            # in the cubic regime the next step is this one times ratio^3: stop when that is below eps
            done = (size <= 4 * _EPS * y) | ((size <= 1e-5 * y) & (ratio <= 1e-2) & (size * ratio**3 <= _EPS * y))
            roots[live[done]] = y[done]
            more = ~done
            if not more.any():
                break
            live, y, last = live[more], y[more], size[more]
            d2, e2d2, e2 = d2[:, more], e2d2[:, more], e2[:, more]
        smin, smax = np.sqrt(roots[:C]), np.sqrt(roots[C:])
    settled = np.isfinite(smin) & np.isfinite(smax) & np.isfinite(prod) & (smax > 0)
    return smin, smax, prod, settled


# ---------------------------------------------------------------------------------------------- geometric cases
@dataclass(frozen=True)
class Case:
    """One of the seed's four singularity cases, holding for a set of physical joints (named base to tip)."""

    case: str  # one of CASES
    joints: tuple[str, ...]


def _lines(twists: np.ndarray):
    """Axis directions ``w``, points ``p`` nearest the origin and size ``max(1, max |p|)``: ``(B, r, 6)`` in."""
    omega, v = twists[..., 3:], twists[..., :3]
    nw = np.linalg.norm(omega, axis=-1)
    if np.any(nw <= 0):
        raise ScrewError("a twist marked revolute has omega = 0; pass revolute=False for prismatic joints")
    w = omega / nw[..., None]
    p = _cross(omega, v) / (nw * nw)[..., None]  # omega x v = |omega|^2 q_perp, since v = -omega x q
    size = np.maximum(1.0, np.max(np.linalg.norm(p, axis=-1), axis=-1, initial=0.0))
    return w, p, size


def _norm(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", x, x))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis, broadcasting (np.cross is several times slower on small batches)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _groups(keys: np.ndarray):
    """Configurations with equal rows of a ``(B, nbytes)`` uint8 array: yields ``(row as bytes, indices)``."""
    B, nb = keys.shape
    if nb == 0:
        yield b"", np.arange(B)
        return
    words = -(-nb // 8)
    padded = np.zeros((B, 8 * words), dtype=np.uint8)
    padded[:, :nb] = keys
    view = padded.view(np.uint64)
    if words == 1:
        uniq, inv = np.unique(view[:, 0], return_inverse=True)
    else:
        uniq, inv = np.unique(view, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    order = np.argsort(inv, kind="stable")
    bounds = np.concatenate([[0], np.cumsum(np.bincount(inv, minlength=len(uniq)))])
    for u in range(len(uniq)):
        yield uniq[u].tobytes(), order[bounds[u] : bounds[u + 1]]


def _cliques(R: np.ndarray) -> list[list[int]]:
    """Split ``range(len(R))`` into groups, each pairwise related by ``R``, greedily in chain order."""
    groups, used = [], set()
    for i in range(len(R)):
        if i in used:
            continue
        g = [i]
        for j in range(i + 1, len(R)):
            if j not in used and all(R[j, k] for k in g):
                g.append(j)
        used.update(g)
        groups.append(g)
    return groups


def _maximal(sets) -> list[tuple[int, ...]]:
    """Distinct sets that are no proper subset of another, as sorted tuples in order."""
    uniq = {frozenset(s) for s in sets}
    keep = [s for s in uniq if not any(s < t for t in uniq)]
    return sorted(tuple(sorted(s)) for s in keep)


class _Pattern:
    """The pairwise relations of one configuration, and the extra tests they call for."""

    def __init__(self, par: np.ndarray, col: np.ndarray, crs: np.ndarray):
        self.par, self.col = par, col
        self.classes = [g for g in _cliques(par) if len(g) >= 3]
        self.triples = [t for g in self.classes for t in combinations(g, 3)]
        # per class: the triples as positions within the class, (T_g, 3)
        self.local = [np.array(list(combinations(range(len(g)), 3)), dtype=np.intp) for g in self.classes]
        r = len(par)
        self.pairs = [(i, j) for i in range(r) for j in range(i + 1, r) if crs[i, j]]

    def extra_bits(self, w, p, lt) -> np.ndarray:
        """Triple coplanarity and concurrency bits for configurations sharing this pattern, ``(G, T + P r)``."""
        G, r = p.shape[:2]
        out = [np.zeros((G, 0), dtype=bool)]
        for g, tri in zip(self.classes, self.local, strict=True):
            wr = w[:, g[0]]  # parallel classes: project the axes' points onto the plane normal to them
            pc = p[:, g] - np.einsum("gji,gi->gj", p[:, g], wr)[..., None] * wr[:, None]
            A, B, K = pc[:, tri[:, 0]], pc[:, tri[:, 1]], pc[:, tri[:, 2]]
            area2 = _norm(_cross(B - A, K - A))
            side = np.maximum(np.maximum(_norm(B - A), _norm(K - A)), _norm(K - B))
            # the smallest height of the triangle: how far the three points are from one line
            h = np.where(side > 0, area2 / np.where(side > 0, side, 1.0), 0.0)
            out.append(h <= lt[:, None])
        if self.pairs:
            I, J = np.array(self.pairs).T
            wi, wj, pi, pj = w[:, I], w[:, J], p[:, I], p[:, J]
            n = _cross(wi, wj)
            nn = np.einsum("gpi,gpi->gp", n, n)
            d = pj - pi
            s = np.einsum("gpi,gpi->gp", _cross(d, wj), n) / nn
            t = np.einsum("gpi,gpi->gp", _cross(d, wi), n) / nn
            c = 0.5 * (pi + s[..., None] * wi + pj + t[..., None] * wj)  # the axes' meeting point
            dist = _norm(_cross(w[:, None], c[:, :, None] - p[:, None]))  # (G, P, r)
            out.append((dist <= lt[:, None, None]).reshape(G, -1))
        return np.concatenate(out, axis=1)

    def result(self, bits: np.ndarray) -> tuple[tuple[str, tuple[int, ...]], ...]:
        """The cases of one configuration, as ``(case, revolute-subset indices)`` in CASES order."""
        r = len(self.par)
        found = []
        for g in _cliques(self.col):
            if len(g) >= 2:
                found.append(("collinear_revolute", tuple(g)))
        tbit = dict(zip(self.triples, bits[: len(self.triples)], strict=True))
        plane_sets = []
        for g in self.classes:
            for a, b in combinations(g, 2):
                if self.col[a, b] or any(a in s and b in s for s in plane_sets):
                    continue  # a plane is defined by two distinct parallel axes, and found once
                members = [a, b]
                for k in g:
                    if k not in members and all(tbit[tuple(sorted((x, y, k)))] for x, y in combinations(members, 2)):
                        members.append(k)
                if len(members) >= 3:
                    plane_sets.append(members)
        found += [("parallel_coplanar_revolute", s) for s in _maximal(plane_sets)]
        conc = bits[len(self.triples) :].reshape(len(self.pairs), r)
        point_sets = []
        for (i, j), row in zip(self.pairs, conc, strict=True):
            members = {i, j} | set(np.flatnonzero(row).tolist())
            if len(members) >= 4:
                point_sets.append(members)
        found += [("intersecting_revolute", s) for s in _maximal(point_sets)]
        found += [("parallel_axes", tuple(g)) for g in self.classes if len(g) >= 4]
        return tuple(found)


_RELIABLE = 1e-4  # sine of the angle between two axes above which their common perpendicular is well determined
_FILTER_BUDGET = 1 << 19  # floats per temporary array of the pre-filter (4 MB)


def _search(twists: np.ndarray, revolute: np.ndarray, angle_tol: float, length_tol: float, prefilter: bool = True):
    """All cases for a flat batch of current twists ``(B, m, 6)``: :func:`_full_search` on the configurations
    that pass :func:`_could_hold` (the same answers, as the filter is a necessary condition; most
    configurations of most robots fail it, and it costs a fraction of the search).
    """
    B = twists.shape[0]
    ridx = np.flatnonzero(revolute)
    if not prefilter or len(ridx) < 2 or B == 0:
        return _full_search(twists, revolute, angle_tol, length_tol)
    maybe = np.flatnonzero(_could_hold(twists, ridx, angle_tol, length_tol))
    ids = np.zeros(B, dtype=np.intp)
    if len(maybe) == 0:
        return ids, [()]
    sub, table = _full_search(twists[maybe], revolute, angle_tol, length_tol)
    ids[maybe] = sub
    return ids, table


def _could_hold(twists: np.ndarray, ridx: np.ndarray, angle_tol: float, length_tol: float) -> np.ndarray:
    """``(B,)``: False where provably no case holds among the revolute twists ``twists[:, ridx]`` (``(B, m, 6)``).

    Every case is made of pairs of axes that are parallel or meet. For unit axes ``w`` through points ``p``
    (moments ``v = p x w``) the reciprocal product ``m_ij = w_i . v_j + w_j . v_i = (p_i - p_j) . (w_i x
    w_j)`` is ``+-`` the distance between the axes times the sine ``sn`` of their angle, so it is at most
    ``T = (4 length_tol + 2 angle_tol) size`` (plus slack) for every pair the search could call parallel,
    collinear, coplanar or crossing. One pass computes ``|m|`` for all ``r (r - 1) / 2`` pairs (eleven
    operations each, batch last); only the pairs under ``T`` are examined further, one pair at a time.

    With ``lo = angle_tol / 2``, pairs with ``sn < lo`` are parallel for the search and pairs with
    ``sn >= max(1e-4, 2 angle_tol)`` are not; a configuration with a pair in between passes (the search's
    verdict hangs on rounding there, and the meeting points of nearly parallel axes are ill-determined).
    Otherwise a case needs:

    - collinear (1), or a member of an intersecting group parallel to another (3): a parallel pair within
      ``4 lt`` of one line (``lt = length_tol * size``; plus ``4e4 sn size``: both lines pass near a meeting
      point at most ``2e4 size`` from the origin, as the crossing pair defining it meets at 1e-4 rad or more);
    - parallel and coplanar (2): three pairwise parallel axes whose points project to a triangle of height
      at most ``4 lt + 8 angle_tol size``;
    - four parallel (4): a joint with three parallel partners;
    - intersecting (3) with no two members parallel: four joints each with three partners at a distance
      ``|m| / sn <= 4 lt`` (two members pass within ``lt`` of the meeting point).

    Each bound carries a slack of ``64 eps / 1e-8`` times the size for rounding (meeting points of axes
    1e-4 rad apart are known to ``eps / sn^2``): a false alarm only costs a search, a miss would be a wrong
    answer. ``size`` and ``lt`` are the search's (:func:`_lines`).
    """
    B, r = twists.shape[0], len(ridx)
    out = np.zeros(B, dtype=bool)
    every = len(ridx) == twists.shape[1]
    I, J = np.triu_indices(r, 1)
    P = len(I)
    triples = np.array(list(combinations(range(r), 3)), dtype=np.intp).reshape(-1, 3)
    pair_of = {(int(i), int(j)): k for k, (i, j) in enumerate(zip(I, J, strict=True))}
    tri_pairs = np.array([[pair_of[a, b], pair_of[a, c], pair_of[b, c]] for a, b, c in triples],
                         dtype=np.intp).reshape(-1, 3)
    lo = 0.5 * angle_tol
    reliable = max(_RELIABLE, 2.0 * angle_tol)  # never parallel for the search above this
    slack = 64 * _EPS / _RELIABLE**2
    chunk = max(1, _FILTER_BUDGET // max(P, 6 * r))
    for s0 in range(0, B, chunk):
        X = twists[s0 : s0 + chunk].transpose(2, 1, 0)  # (6, m, C): a plain copy for the engine's layout
        X = np.ascontiguousarray(X) if every else X.take(ridx, axis=1)
        C = X.shape[2]
        nw = np.sqrt(X[3] * X[3] + X[4] * X[4] + X[5] * X[5])
        if np.any(nw <= 0):
            raise ScrewError("a twist marked revolute has omega = 0; pass revolute=False for prismatic joints")
        X /= nw  # the line's twist: unit direction w and moment v
        v, w = X[:3], X[3:]
        wv = w[0] * v[0] + w[1] * v[1] + w[2] * v[2]
        pp = v[0] * v[0] + v[1] * v[1] + v[2] * v[2] - wv * wv  # |p|^2 = |w x v|^2
        size = np.maximum(1.0, np.sqrt(np.maximum(pp, 0.0).max(axis=0)))
        lt = length_tol * size
        near_at = 4.0 * lt + slack * size
        m = np.empty((P, C))
        k = 0
        for i in range(r - 1):  # joint by joint: m[i, j] for every j > i at once
            seg = m[k : k + r - 1 - i]
            np.multiply(w[0, i], v[0, i + 1 :], out=seg)
            for c in (1, 2):
                seg += w[c, i] * v[c, i + 1 :]
            for c in (0, 1, 2):
                seg += v[c, i] * w[c, i + 1 :]
            k += r - 1 - i
        np.abs(m, out=m)
        z = m <= (4.0 * length_tol + 2.0 * angle_tol + slack) * size
        hit = np.zeros(C, dtype=bool)
        near_deg = np.zeros((r, C), dtype=np.intp)
        par = np.zeros((P, C), dtype=bool)
        for k in np.flatnonzero(z.any(axis=1)):  # a loop over pairs of joints, on the configurations in question
            i, j = I[k], J[k]
            at = slice(None) if z[k].all() else np.flatnonzero(z[k])  # a view when all are in question

            def pick(x, at=at):
                return x[..., at] if isinstance(at, slice) else x.take(at, axis=-1)

            wi, wj = pick(w[:, i]), pick(w[:, j])
            cos = wi[0] * wj[0] + wi[1] * wj[1] + wi[2] * wj[2]
            sn2 = 1.0 - cos * cos  # accurate to a few eps: enough to tell sn >= 1e-4
            crossing = sn2 >= reliable**2
            near = crossing & (pick(m[k]) <= pick(near_at) * np.sqrt(np.maximum(sn2, 0.0)))
            near_deg[i, at] += near
            near_deg[j, at] += near
            if crossing.all():
                continue
            # nearly parallel: the sine from the cross product, then the parallel tests
            where = np.flatnonzero(~crossing) if isinstance(at, slice) else at[~crossing]
            a, b = w[:, i].take(where, axis=1), w[:, j].take(where, axis=1)
            sn = _norm_first(_cross_first(a, b))
            hit[where[sn >= lo]] = True
            keep = sn < lo
            if not keep.any():
                continue
            where, a, b, sn = where[keep], a[:, keep], b[:, keep], sn[keep]
            par[k, where] = True
            d = _points(w[:, j].take(where, axis=1), v[:, j].take(where, axis=1)) - _points(
                w[:, i].take(where, axis=1), v[:, i].take(where, axis=1))
            off = np.maximum(_norm_first(_cross_first(a, d)), _norm_first(_cross_first(b, d)))
            hit[where[off <= 4.0 * lt[where] + (4e4 * sn + slack) * size[where]]] = True
        hit |= np.count_nonzero(near_deg >= 3, axis=0) >= 4
        if par.any():
            par_deg = np.zeros((r, C), dtype=np.intp)
            np.add.at(par_deg, (I, slice(None)), par)
            np.add.at(par_deg, (J, slice(None)), par)
            hit |= (par_deg >= 3).any(axis=0)
            if len(triples):
                tk, ck = np.nonzero(par[tri_pairs[:, 0]] & par[tri_pairs[:, 1]] & par[tri_pairs[:, 2]])
                if len(tk):
                    ta, tb, tc = triples[tk].T
                    axis = w[:, ta, ck]

                    def flat(x, axis=axis):  # onto the plane through the origin normal to the axes
                        return x - np.einsum("il,il->l", x, axis) * axis

                    A, Bv, Cv = (flat(_points(w[:, t, ck], v[:, t, ck])) for t in (ta, tb, tc))
                    area2 = _norm_first(_cross_first(Bv - A, Cv - A))
                    side = np.maximum(np.maximum(_norm_first(Bv - A), _norm_first(Cv - A)), _norm_first(Cv - Bv))
                    h = np.where(side > 0, area2 / np.where(side > 0, side, 1.0), 0.0)
                    hit[ck[h <= 4.0 * lt[ck] + (8.0 * angle_tol + slack) * size[ck]]] = True
        out[s0 : s0 + C] = hit
    return out


def _points(w: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``w x v``: for a unit axis ``w`` with moment ``v = p x w``, its point nearest the origin (first axis 3)."""
    return _cross_first(w, v)


def _cross_first(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the first axis (length 3), broadcasting the rest."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _norm_first(x: np.ndarray) -> np.ndarray:
    return np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])


def _full_search(twists: np.ndarray, revolute: np.ndarray, angle_tol: float, length_tol: float):
    """All cases for a flat batch of current twists ``(B, m, 6)``.

    Pairwise relations are computed for the whole batch at once; configurations that share them share the
    (cheap) combinatorial part, so Python loops run over joints and over distinct patterns, never over
    configurations.

    Returns:
        ``ids`` ``(B,)`` and ``table``: configuration ``b`` has the cases ``table[ids[b]]``, each a tuple of
        ``(case, joint indices into the m rows)``.
    """
    B, m = twists.shape[:2]
    ridx = np.flatnonzero(revolute)
    r = len(ridx)
    table: list[tuple] = [()]
    index: dict[tuple, int] = {(): 0}
    ids = np.zeros(B, dtype=np.intp)
    if r < 2 or B == 0:
        return ids, table
    w, p, size = _lines(twists[:, ridx])
    lt = length_tol * size
    iu, ju = np.triu_indices(r, 1)
    chunk = max(1, _BUDGET // (3 * r * r))  # configurations per pass over the pairwise relations
    sub = max(1, _BUDGET // (3 * r**3))  # and per pass over triples and meeting points
    patterns: dict[bytes, _Pattern] = {}
    memo: dict[bytes, int] = {}
    for s0 in range(0, B, chunk):
        sl = slice(s0, min(B, s0 + chunk))
        wc, pc, ltc = w[sl], p[sl], lt[sl]
        cr = _cross(wc[:, :, None], wc[:, None, :])
        sn = _norm(cr)
        par = sn <= angle_tol
        dp = pc[:, None, :] - pc[:, :, None]  # dp[b, i, j] = p_j - p_i
        off = np.maximum(_norm(_cross(wc[:, :, None], dp)), _norm(_cross(wc[:, None, :], dp)))
        col = par & (off <= ltc[:, None, None])
        gap = np.abs(np.einsum("bijk,bijk->bij", dp, cr)) / np.where(par, 1.0, sn)
        crs = ~par & (gap <= ltc[:, None, None])
        keys = np.packbits(np.concatenate([par[:, iu, ju], col[:, iu, ju], crs[:, iu, ju]], axis=1), axis=1)
        for k1, members in _groups(keys):  # members: positions in this chunk
            if k1 not in patterns:
                rep = members[0]
                patterns[k1] = _Pattern(par[rep], col[rep], crs[rep])
            pat = patterns[k1]
            bits = [pat.extra_bits(wc[g], pc[g], ltc[g]) for g in np.array_split(members, -(-len(members) // sub))]
            bits = np.concatenate(bits)
            for k2, same in _groups(np.packbits(bits, axis=1)):
                key = k1 + b"|" + k2
                if key not in memo:
                    res = tuple((c, tuple(int(ridx[j]) for j in g)) for c, g in pat.result(bits[same[0]]))
                    if res not in index:
                        index[res] = len(table)
                        table.append(res)
                    memo[key] = index[res]
                ids[s0 + members[same]] = memo[key]
    return ids, table


def _check_twists(twists, revolute):
    a = _as_matrix(twists)
    if a.shape[-1] != 6:
        raise ScrewError(f"twists must have shape (..., m, 6), got {a.shape}")
    m = a.shape[-2]
    rev = np.ones(m, dtype=bool) if revolute is None else np.asarray(revolute, dtype=bool).reshape(-1)
    if rev.shape != (m,):
        raise ScrewError(f"revolute must have one flag per joint ({m}), got {rev.shape[0]}")
    return a, rev


def _objects(items) -> np.ndarray:
    out = np.empty(len(items), dtype=object)
    for i, x in enumerate(items):  # a loop over distinct results, not configurations
        out[i] = x
    return out


def geometric_cases(twists, revolute=None, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """The seed's four singularity cases among a set of joint twists, each as its maximal groups of joints.

    The cases, each reported as every maximal set of joints meeting it (five parallel axes are one set of five,
    not five sets of four), in the order of ``CASES`` and then of the joints:

    1. ``collinear_revolute``: revolute axes on one line, ``omega_i = +-omega_j`` and
       ``omega_i x (q_i - q_j) = 0`` (two or more).
    2. ``parallel_coplanar_revolute``: three or more parallel revolute axes in one plane (at least two of them
       distinct lines, which define the plane).
    3. ``intersecting_revolute``: four or more revolute axes through one point ``q``,
       ``omega_i x (q_i - q) = 0``, where at least two of them cross there (axes all on one line are case 1).
    4. ``parallel_axes``: four or more parallel revolute axes. Revolute only: twists about parallel axes lie in
       the 3-dimensional space ``{(v, t omega): v . omega = 0}``, so four are dependent, but a prismatic joint
       along them is not in that space (a SCARA, three parallel revolute joints and a prismatic one along them,
       is regular); prismatic joints take part in no case.

    Args:
        twists: ``(..., m, 6)`` current joint twists ``(v, omega)`` in one frame, e.g.
            ``chain.joint_twists(q)``; revolute ones need ``omega != 0`` (they are normalised).
        revolute: ``(m,)`` booleans, False for prismatic joints; default all revolute.
        angle_tol: axes are parallel when the sine of their angle is at most this.
        length_tol: distances at most ``length_tol * max(1, max_i |q_i|)`` count as zero.

    Returns:
        For ``(m, 6)``: a tuple of ``(case, joint indices)`` pairs. For a batch: an object array of the batch
        shape holding such tuples.
    """
    a, rev = _check_twists(twists, revolute)
    batch, m = a.shape[:-2], a.shape[-2]
    ids, table = _search(a.reshape(int(np.prod(batch)), m, 6), rev, float(angle_tol), float(length_tol))
    out = _objects(table)[ids].reshape(batch)
    return out[()] if batch == () else out


def _one_case(name, twists, revolute, angle_tol, length_tol):
    a, rev = _check_twists(twists, revolute)
    batch, m = a.shape[:-2], a.shape[-2]
    ids, table = _search(a.reshape(int(np.prod(batch)), m, 6), rev, float(angle_tol), float(length_tol))
    only = _objects([tuple(g for c, g in res if c == name) for res in table])
    out = only[ids].reshape(batch)
    return out[()] if batch == () else out


def collinear_revolute(twists, revolute=None, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """Seed case 1, two (or more) collinear revolute joints: every maximal set, as joint index tuples.

    Args and Returns as :func:`geometric_cases`, with index tuples in place of ``(case, indices)`` pairs.
    """
    return _one_case("collinear_revolute", twists, revolute, angle_tol, length_tol)


def parallel_coplanar_revolute(twists, revolute=None, *, angle_tol: float = ANGLE_TOL,
                               length_tol: float = LENGTH_TOL):
    """Seed case 2, three (or more) parallel coplanar revolute axes: every maximal set, as joint index tuples.

    Args and Returns as :func:`geometric_cases`, with index tuples in place of ``(case, indices)`` pairs.
    """
    return _one_case("parallel_coplanar_revolute", twists, revolute, angle_tol, length_tol)


def intersecting_revolute(twists, revolute=None, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """Seed case 3, four (or more) revolute axes through one point: every maximal set, as joint index tuples.

    Args and Returns as :func:`geometric_cases`, with index tuples in place of ``(case, indices)`` pairs.
    """
    return _one_case("intersecting_revolute", twists, revolute, angle_tol, length_tol)


def parallel_axes(twists, revolute=None, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """Seed case 4, four (or more) parallel revolute axes: every maximal set, as joint index tuples.

    Args and Returns as :func:`geometric_cases`, with index tuples in place of ``(case, indices)`` pairs.
    """
    return _one_case("parallel_axes", twists, revolute, angle_tol, length_tol)


# ---------------------------------------------------------------------------------------------- the report
@dataclass(frozen=True, eq=False)
class SingularityReport:
    """Rank, manipulability and geometric cases of a chain at a batch of configurations.

    Array fields have the batch shape ``(...)`` of ``q`` (numpy scalars for a single configuration).

    Attributes:
        singular: ``rank < full_rank``.
        rank: numerical rank of the Jacobian.
        full_rank: ``min(6, n)``; 0 for a chain without variables, which is never singular.
        singular_values: ``(..., k)``, ``k = min(6, n)``, descending, of the ``frame`` Jacobian.
        sigma_min, inverse_condition, yoshikawa: :func:`manipulability` of the ``frame`` Jacobian, all rows.
        cases: for one configuration a tuple of :class:`Case`; for a batch an object array of the batch shape
            holding one such tuple per configuration.
        tol: the absolute rank tolerance used, per configuration.
        frame: the Jacobian the singular values come from (the rank is the same in every frame).
        angle_tol, length_tol: the tolerances of the geometric cases.
    """

    singular: np.ndarray
    rank: np.ndarray
    full_rank: int
    singular_values: np.ndarray
    sigma_min: np.ndarray
    inverse_condition: np.ndarray
    yoshikawa: np.ndarray
    cases: tuple[Case, ...] | np.ndarray
    tol: np.ndarray
    frame: str = "hybrid"
    angle_tol: float = ANGLE_TOL
    length_tol: float = LENGTH_TOL
    _case_ids: np.ndarray = field(default=None, repr=False)
    _case_table: tuple = field(default=(), repr=False)

    @property
    def shape(self) -> tuple[int, ...]:
        """The batch shape."""
        return np.shape(self.rank)

    def __len__(self) -> int:
        if self.shape == ():
            raise TypeError("a single-configuration report has no length")
        return self.shape[0]

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def __getitem__(self, index) -> SingularityReport:
        """The report of part of the batch (numpy indexing); a full index gives one configuration's report."""
        if self.shape == ():
            raise IndexError("a single-configuration report cannot be indexed")
        ids = np.asarray(self._case_ids)[index]
        single = np.ndim(ids) == 0

        def pick(x):
            y = np.asarray(x)[index]
            return y[()] if single else y

        cases = self._case_table[int(ids)] if single else _objects(self._case_table)[ids]
        return SingularityReport(
            singular=pick(self.singular), rank=pick(self.rank), full_rank=self.full_rank,
            singular_values=np.asarray(self.singular_values)[index], sigma_min=pick(self.sigma_min),
            inverse_condition=pick(self.inverse_condition), yoshikawa=pick(self.yoshikawa), cases=cases,
            tol=pick(self.tol), frame=self.frame, angle_tol=self.angle_tol, length_tol=self.length_tol,
            _case_ids=ids, _case_table=self._case_table,
        )

    def item(self, *index) -> SingularityReport:
        """One configuration's report, e.g. ``report.item(3)`` or ``report.item(1, 2)``."""
        r = self[index] if index else self
        if r.shape != ():
            raise IndexError(f"item needs one index per batch axis {self.shape}, got {index}")
        return r

    def to_dict(self) -> dict:
        """One configuration as plain Python, with the contract's JSON keys for ``screw singular``.

        Returns:
            ``{"singular", "rank", "full_rank", "singular_values", "manipulability": {"sigma_min",
            "inverse_condition", "yoshikawa"}, "cases": [{"case", "joints"}]}``.
        """
        if self.shape != ():
            raise ValueError(f"to_dict describes one configuration; index the batch {self.shape} first")
        return {
            "singular": bool(self.singular),
            "rank": int(self.rank),
            "full_rank": int(self.full_rank),
            "singular_values": [float(x) for x in self.singular_values],
            "manipulability": {
                "sigma_min": float(self.sigma_min),
                "inverse_condition": float(self.inverse_condition),
                "yoshikawa": float(self.yoshikawa),
            },
            "cases": [{"case": c.case, "joints": list(c.joints)} for c in self.cases],
        }


def _eligible(chain) -> np.ndarray:
    """Physical joints that are the only joint of their variable, so their twist is their Jacobian column.

    A variable driving several joints (mimic) has the sum ``sum_j multiplier_j xi_j'`` as its column, about
    which the four cases say nothing: e.g. a mimic pair on one axis is one column, not two collinear ones.
    """
    idx = chain.variable_index
    counts = np.bincount(idx, minlength=chain.n) if len(idx) else np.zeros(chain.n, dtype=np.intp)
    return counts[idx] == 1 if len(idx) else np.zeros(0, dtype=bool)


def analyze(chain, q, tol=None, *, frame: str = "hybrid", angle_tol: float = ANGLE_TOL,
            length_tol: float = LENGTH_TOL) -> SingularityReport:
    """Is the chain singular at ``q``: rank, singular values, manipulability and the seed's geometric cases.

    ``singular = rank J(q) < min(6, n)`` (seed, "Singularities"). The cases (:func:`geometric_cases`) are looked
    for among the physical joints that alone drive their variable, on their current twists ``xi_i'``
    (MLS eq. 3.54); they are sufficient, not necessary, conditions, and never decide the verdict. A chain with
    no variables has rank 0 = full rank and is not singular.

    Args:
        chain: a :class:`~screwcli.chain.Chain`.
        q: ``(..., n)`` variables (radians, metres).
        tol: absolute rank tolerance; default ``RTOL * max(1, sigma_max)``, ``RTOL = 1e-9``, per configuration.
        frame: the Jacobian for the singular values and manipulability: ``"hybrid"`` (default; invariant to
            the choice of base frame), ``"spatial"`` or ``"body"``.
        angle_tol, length_tol: tolerances of the geometric cases (module docstring).

    Returns:
        SingularityReport with the batch shape of ``q``.
    """
    q = chain.check_q(q)
    batch = q.shape[:-1]
    _, J, twists = chain.fk_jacobian_twists(q, frame)  # one sweep over the joints for both
    s = singular_values(J)
    t = _tolerance(s, tol)
    rk = np.sum(s > t[..., None], axis=-1)
    full = min(6, chain.n)
    meas = _measures(s)
    total = int(np.prod(batch, dtype=np.int64))
    twists = twists.reshape((total, len(chain.joints), 6))
    ids, table = chain_cases(chain, twists, angle_tol=angle_tol, length_tol=length_tol)
    ids = ids.reshape(batch)
    single = batch == ()

    def out(x):
        return x[()] if single else x

    return SingularityReport(
        singular=out(rk < full), rank=out(rk), full_rank=full, singular_values=s,
        sigma_min=out(meas.sigma_min), inverse_condition=out(meas.inverse_condition), yoshikawa=out(meas.yoshikawa),
        cases=table[int(ids)] if single else _objects(table)[ids], tol=out(t), frame=frame,
        angle_tol=float(angle_tol), length_tol=float(length_tol), _case_ids=ids, _case_table=table,
    )


def chain_cases(chain, twists, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """The geometric cases of a chain at a flat batch of configurations, in compact form (as :func:`analyze`).

    Looked for among the physical joints that alone drive their variable (:func:`analyze`), on their current
    twists. Suited to large batches: no Python object per configuration.

    Args:
        chain: a :class:`~screwcli.chain.Chain`.
        twists: ``(B, m, 6)`` current twists of the chain's ``m`` physical moving joints, as from
            ``chain.joint_twists(q)`` or ``chain.fk_jacobian_twists(q)[2]``.
        angle_tol, length_tol: tolerances of the geometric cases (module docstring).

    Returns:
        ``ids`` ``(B,)`` and ``table``, a tuple of tuples of :class:`Case`: configuration ``b`` has the cases
        ``table[ids[b]]``; ``table[0]`` is ``()``, no case.
    """
    keep = _eligible(chain)
    names = [j.name for j, k in zip(chain.joints, keep, strict=True) if k]
    tw = np.asarray(twists, dtype=np.float64)
    if tw.ndim != 3 or tw.shape[1:] != (len(chain.joints), 6):
        raise ScrewError(f"twists must have shape (B, {len(chain.joints)}, 6), got {tw.shape}")
    if not keep.all():
        tw = tw[:, keep]
    ids, table = _search(tw, chain.revolute[keep], float(angle_tol), float(length_tol))
    return ids, tuple(tuple(Case(c, tuple(names[i] for i in g)) for c, g in res) for res in table)


def case_counts(report: SingularityReport) -> dict[str, int]:
    """In how many configurations of a report each case holds (at least one set of joints), for workspace scans.

    Args:
        report: a :class:`SingularityReport` of any batch shape.

    Returns:
        ``{case: count}`` for every name in ``CASES``, in that order (zeros included).
    """
    ids = np.asarray(report._case_ids).reshape(-1)
    per_result = np.bincount(ids, minlength=len(report._case_table))
    counts = dict.fromkeys(CASES, 0)
    for res, k in zip(report._case_table, per_result, strict=True):
        for name in {c.case for c in res}:
            counts[name] += int(k)
    return counts

"""The extreme singular values of a batch of small matrices, without the middle ones (for :mod:`conditioning`).

Everything works on the whole batch at once with the batch on the last axis (so every numpy call works on long
contiguous rows). :func:`extreme_singular_values` scales each matrix by a power of two and then:

1. :func:`bidiagonal`: Golub & Kahan's reduction of each tall matrix to an upper bidiagonal ``B`` by Householder
   reflections from both sides, the first step of LAPACK's SVD and as backward stable: the singular values of
   ``B`` are exactly those of ``A + E``, ``|E| <= c eps |A|``.
2. :func:`extremes`: ``prod |B_ii|``, and ``sigma_min^2`` and ``sigma_max^2`` as the smallest and largest roots of
   ``det(B^T B - y I)`` by Laguerre's iteration on the pivots of the stationary qd recurrence, which never forms
   ``B^T B``; each root certified by Sturm counts from the same recurrence (:func:`sturm_counts`), or found by
   bisection on them where Laguerre's iteration failed (clustered roots).
"""

from __future__ import annotations

import numpy as np

EPS = float(np.finfo(np.float64).eps)
CERTIFY = 8 * EPS  # each fast root y = sigma^2 is certified to lie within y (1 +- CERTIFY)
_WINDOW = (2.0**-100, 2.0**100)  # sigma_max in here: no need to scale (extreme_singular_values)
PIVMIN = 1e-280  # a zero pivot of a Sturm count becomes -PIVMIN: e^2 d^2 / PIVMIN stays finite for entries <= 1


def bidiagonal(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Golub-Kahan bidiagonalisation by Householder reflections, batch last (overwrites ``A``).

    Args:
        A: ``(M, k, C)``, ``M >= k``: ``C`` tall matrices, the batch on the last axis.

    Returns:
        ``d`` ``(k, C)`` and ``e`` ``(k - 1, C)``: the diagonal and superdiagonal of an upper bidiagonal
        matrix with the singular values of each ``A`` (signs are irrelevant).
    """
    M, k, C = A.shape
    if C == 1:  # a lone matrix as one of two: einsum sums its products in another order (the last bits differ),
        d, e = bidiagonal(np.concatenate([A, A], axis=2))  # and a matrix's answer must not depend on its batch
        return d[:, :1], e[:, :1]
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
    iD, t, u, tt, w, s, s1, s2, G, H = (np.empty_like(y) for _ in range(10))
    # i = 0, where s = -y, s' = -1 and s'' = 0: D'/D = -1/D and D''/D = 0
    np.subtract(d2[0], y, out=iD)
    np.divide(1.0, iD, out=iD)
    np.negative(iD, out=G)
    np.multiply(iD, iD, out=H)
    if k > 1:
        np.multiply(e2d2[0], iD, out=w)
        np.multiply(H, -2.0, out=s2)
        s2 *= w
        np.multiply(G, w, out=s1)
        s1 -= 1.0
        np.negative(y, out=s)  # s_1 = e_0^2 (-y) / D_0 - y
        s *= iD
        s *= e2[0]
        s -= y
    for i in range(1, k):
        np.add(d2[i], s, out=iD)
        np.divide(1.0, iD, out=iD)
        np.multiply(s1, iD, out=t)  # D'/D
        np.multiply(s2, iD, out=u)  # D''/D
        G += t
        np.multiply(t, t, out=tt)
        H += tt
        H -= u
        if i < k - 1:
            np.multiply(e2d2[i], iD, out=w)
            tt *= 2.0
            np.subtract(u, tt, out=s2)
            s2 *= w
            np.multiply(t, w, out=s1)
            s1 -= 1.0
            s *= iD
            s *= e2[i]
            s -= y
    return G, H


def extremes(d: np.ndarray, e: np.ndarray, first: int = 3, most: int = 60):
    """``(sigma_min, sigma_max, prod sigma, certified)`` of upper bidiagonal matrices, batch last.

    ``sigma_min^2`` and ``sigma_max^2`` are the smallest and largest roots of ``det(B^T B - y I)``, found by
    Laguerre's iteration, which for a polynomial with real roots converges monotonically from outside them (from
    ``y = 0`` and from a Gershgorin bound) and cubically near a simple root. The determinant's logarithmic
    derivatives come from the pivots of ``B^T B - y I = L D L^T`` (:func:`_log_derivatives`). Iteration stops
    when a step is below ``4 eps y``, or, in the cubic regime (a step ``a`` below ``1e-5 y`` and ``rho = a /
    a_previous <= 1e-2``), when the next step, ``a rho^3``, would be below ``eps y``.

    Rounding can make the iteration stop early or inside a cluster of roots rather than at its end (a nearly
    isotropic matrix, a cluster at the top), so each root ``y`` is then **certified** by two Sturm counts from
    the same recurrence (:func:`sturm_counts`): no eigenvalue of ``B^T B`` below ``y (1 - CERTIFY)`` and at
    least one below ``y (1 + CERTIFY)`` for ``sigma_min^2``, all ``k`` below ``y (1 + CERTIFY)`` and at most
    ``k - 1`` below ``y (1 - CERTIFY)`` for ``sigma_max^2``. The counts are exact for a bidiagonal within a few
    ulps of ``B`` entry by entry (the recurrence is dstqds, mixed relatively stable: Dhillon & Parlett 2004),
    which moves each singular value by a few ulps of itself, so a certified ``sigma`` is within ``CERTIFY / 2``
    plus a few ulps of ``B``'s, relatively. Where a check fails, bisection on the same counts from ``[0,
    Gershgorin bound]`` finds the root to ``CERTIFY`` instead (:func:`_bisect`; rare: clusters).

    Args:
        d: ``(k, C)`` diagonals; e: ``(k - 1, C)`` superdiagonals; entries at most about 1 in size (no square
            may overflow: :func:`extreme_singular_values` scales them).
        first: Laguerre steps taken by every matrix before any is tested for convergence.
        most: the most steps; matrices still moving then are bisected.

    Returns:
        ``sigma_min``, ``sigma_max``, ``prod |d_i|`` ``(C,)`` each and ``certified`` ``(C,)`` booleans: False
        where a count disagrees, the iteration did not settle, or anything is not finite.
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
    y = np.concatenate([np.zeros(C), np.max(bound, axis=0) * (1.0 + 8 * EPS)])  # from below, from above
    roots = _laguerre(np.tile(d2, 2), np.tile(e2d2, 2), np.tile(e2, 2), y, first, most)
    ymin, ymax = roots[:C], roots[C:]
    with np.errstate(invalid="ignore"):  # nan where the iteration did not settle: not certified
        n = sturm_counts(d2, e2, np.stack([ymin * (1 - CERTIFY), ymin * (1 + CERTIFY),
                                           ymax * (1 - CERTIFY), ymax * (1 + CERTIFY)]), zeros=False)
        good_min = (n[0] == 0) & (n[1] >= 1)
        good_max = (n[2] >= 0) & (n[2] <= k - 1) & (n[3] == k)
        for y, good, j in ((ymin, good_min, 1), (ymax, good_max, k)):
            redo = np.flatnonzero(~good)
            if len(redo):  # bisection on the counts, from the bracket [0, Gershgorin bound]
                y[redo], good[redo] = _bisect(d2[:, redo], e2[:, redo], bound.max(axis=0)[redo] * (1.0 + 8 * EPS), j)
        certified = good_min & good_max & (ymax > 0) & np.isfinite(prod)
        return np.sqrt(ymin), np.sqrt(ymax), prod, certified


def _bisect(d2, e2, top, j: int, most: int = 80):
    """The smallest ``y`` with ``j`` eigenvalues of ``B^T B`` at or below it, by bisection on the Sturm counts
    from ``[0, top]``, to ``CERTIFY`` relative: ``(y, found)``, ``found`` False where it could not be bracketed."""
    lo, hi = np.zeros_like(top), top.copy()
    found = sturm_counts(d2, e2, hi[None])[0] >= j
    for _ in range(most):
        mid = 0.5 * (lo + hi)
        n = sturm_counts(d2, e2, mid[None])[0]
        found &= n >= 0
        up = n >= j
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
        if np.all(hi - lo <= CERTIFY * lo):
            break
    found &= hi - lo <= CERTIFY * lo
    return 0.5 * (lo + hi), found


def _laguerre(d2, e2d2, e2, y, first: int, most: int) -> np.ndarray:
    """The root of ``det(B^T B - y I)`` Laguerre's iteration reaches from each start ``y`` (nan: not settled)."""
    k = d2.shape[0]
    n = len(y)
    roots = np.full(n, np.nan)
    live = np.arange(n)
    last = np.full(n, np.inf)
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
            done = (size <= 4 * EPS * y) | ((size <= 1e-5 * y) & (ratio <= 1e-2) & (size * ratio**3 <= EPS * y))
            roots[live[done]] = y[done]
            more = ~done
            if not more.any():
                break
            live, y, last = live[more], y[more], size[more]
            d2, e2d2, e2 = d2[:, more], e2d2[:, more], e2[:, more]
    return roots


def sturm_counts(d2: np.ndarray, e2: np.ndarray, y: np.ndarray, zeros: bool = True) -> np.ndarray:
    """How many eigenvalues of ``B^T B`` lie below each shift: the negative pivots of ``B^T B - y I = L D L^T``.

    The pivots come from the stationary qd recurrence of :func:`_log_derivatives` (``D_i = d_i^2 + s_i``,
    ``s_(i+1) = e_i^2 s_i / D_i - y``, ``s_1 = -y``), Sylvester's law of inertia gives the count.

    Args:
        d2, e2: ``(k, C)`` and ``(k - 1, C)``, the squared diagonal and superdiagonal of ``B``.
        y: ``(S, C)`` shifts, ``S`` per matrix.
        zeros: count a pivot that is exactly 0 as a hair below 0 (the count a hair above ``y``, as LAPACK's
            dlaneg); without, it gives no count (-1), which is cheaper where a caller has another way.

    Returns:
        ``(S, C)`` counts in ``[0, k]``, or -1 where a pivot is not finite (no count): a nan shift, or a zero
        pivot without ``zeros`` (its inf runs on to a nan in the last pivot).
    """
    k = d2.shape[0]
    s = -y
    D = np.empty_like(y)
    neg = np.zeros(y.shape, dtype=np.intp)
    with np.errstate(all="ignore"):  # a nan (from a nan shift) runs on to the last pivot, and is flagged there
        for i in range(k):
            np.add(d2[i], s, out=D)
            if zeros and not D.all():
                D[D == 0] = -PIVMIN  # a pivot exactly 0: the count a hair above y (as LAPACK's dlaneg)
            neg += D < 0
            if i < k - 1:
                np.divide(s, D, out=s)
                s *= e2[i]
                s -= y
    return np.where(np.isfinite(D), neg, -1)


def extreme_singular_values(A: np.ndarray):
    """``(sigma_min, sigma_max, prod sigma, certified)`` of ``C`` tall matrices ``A`` ``(M, k, C)`` (any layout).

    :func:`bidiagonal` and :func:`extremes` on a batch-last copy. Where ``sigma_max`` is outside ``[2^-100,
    2^100]`` (about 1e-30 .. 1e30), or anything was not certified, they run again on the matrix scaled by a
    power of two (exactly) so that its largest entry is in ``[0.5, 1)``: no square then overflows or underflows
    whatever the scale (1e-300 .. 1e300), and the results are scaled back (a product beyond the float range is
    ``inf`` or 0). Inside that window no square of an entry near the largest, and no product of the ``k <= 6``
    singular values, leaves the normal range, so scaling would change no bit: it is skipped.
    """
    M, k, C = A.shape
    with np.errstate(all="ignore"):  # an overflow here (entries beyond ~1e150) is caught below and redone
        d, e = bidiagonal(np.array(A, order="C"))
        smin, smax, prod, certified = extremes(d, e)
        redo = np.flatnonzero(~(certified & (smax >= _WINDOW[0]) & (smax <= _WINDOW[1])))
    if len(redo):
        B = A[..., redo]
        top = np.maximum(B.max(axis=(0, 1)), -B.min(axis=(0, 1)))
        shift = np.clip(-np.frexp(top)[1], -1000, 1000)  # |entries| < 1 after; clipped so 2^shift is a float
        d, e = bidiagonal(B * np.ldexp(1.0, shift))
        lo, hi, p, ok = extremes(d, e)
        with np.errstate(over="ignore", under="ignore"):  # inf and 0 are the answers there
            smin[redo], smax[redo] = np.ldexp(lo, -shift), np.ldexp(hi, -shift)
            prod[redo], certified[redo] = np.ldexp(p, -k * shift), ok
    return smin, smax, prod, certified

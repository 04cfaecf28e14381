"""The extreme singular values of a batch of small matrices, without the middle ones (for :mod:`conditioning`).

Two steps, each on the whole batch at once with the batch on the last axis (so every numpy call works on long
contiguous rows):

1. :func:`bidiagonal`: Golub & Kahan's reduction of each tall matrix to an upper bidiagonal ``B`` by Householder
   reflections from both sides, the first step of LAPACK's SVD and as backward stable: the singular values of
   ``B`` are exactly those of ``A + E``, ``|E| <= c eps |A|``.
2. :func:`extremes`: ``prod |B_ii|``, and ``sigma_min^2`` and ``sigma_max^2`` as the smallest and largest roots of
   ``det(B^T B - y I)`` by Laguerre's iteration on the pivots of the stationary qd recurrence, which never forms
   ``B^T B``.
"""

from __future__ import annotations

import numpy as np

EPS = float(np.finfo(np.float64).eps)


def bidiagonal(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def extremes(d: np.ndarray, e: np.ndarray, first: int = 3, most: int = 60):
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
    y = np.concatenate([np.zeros(C), np.max(bound, axis=0) * (1.0 + 8 * EPS)])  # from below, from above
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
            done = (size <= 4 * EPS * y) | ((size <= 1e-5 * y) & (ratio <= 1e-2) & (size * ratio**3 <= EPS * y))
            roots[live[done]] = y[done]
            more = ~done
            if not more.any():
                break
            live, y, last = live[more], y[more], size[more]
            d2, e2d2, e2 = d2[:, more], e2d2[:, more], e2[:, more]
        smin, smax = np.sqrt(roots[:C]), np.sqrt(roots[C:])
    settled = np.isfinite(smin) & np.isfinite(smax) & np.isfinite(prod) & (smax > 0)
    return smin, smax, prod, settled



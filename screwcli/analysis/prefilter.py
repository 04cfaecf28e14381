"""A necessary condition for any of the four geometric cases, to skip the case search where none can hold.

Most configurations of most robots hold no case; :func:`could_hold` proves that for most of them at a fraction
of the cost of the search (:func:`screwcli.analysis.cases.search`), so the search runs on the rest only. See its
docstring for the bounds and why they are safe.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from ..errors import ScrewError

EPS = float(np.finfo(np.float64).eps)
_RELIABLE = 1e-4  # sine of the angle between two axes above which their common perpendicular is well determined
_FILTER_BUDGET = 1 << 19  # floats per temporary array of the pre-filter (4 MB)


def could_hold(twists: np.ndarray, ridx: np.ndarray, angle_tol: float, length_tol: float) -> np.ndarray:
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
    answer. ``size`` and ``lt`` are the search's (:func:`screwcli.analysis.cases.search`).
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
    slack = 64 * EPS / _RELIABLE**2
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
        for k in np.flatnonzero(z.any(axis=1)).tolist():  # a loop over pairs of joints, on the configurations at issue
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
            np.add.at(par_deg, I, par)  # rows I (and J), every column
            np.add.at(par_deg, J, par)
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

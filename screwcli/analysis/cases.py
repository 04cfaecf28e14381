"""The four geometric singularity cases of MLS sec. 3.4.3 among joint twists, found for whole batches at once.

The cases are tested on the current twists ``xi_i'`` of the physical joints (MLS eq. 3.54): a revolute joint's
axis is the line through ``q_i = omega_i x v_i`` (the point of the axis nearest the base origin, since ``v =
-omega x q``) along ``omega_i``. Each case is a set of joints whose twists are linearly dependent, so it is a
*sufficient* condition for a singularity, never a necessary one: a configuration can be singular with no case
holding (the elbow manipulator stretched out with its wrist turned). The verdict ``singular`` always comes from
the rank (:mod:`screwcli.analysis.singularity`); the cases explain it.

Tolerances (documented defaults, overridable):

- ``ANGLE_TOL = 1e-9``: two axes are parallel when ``|omega_i x omega_j| <= 1e-9`` (the sine of their angle).
- ``LENGTH_TOL = 1e-9``: relative to the chain's size: distances (between axes, from an axis to a point) below
  ``1e-9 * max(1 m, max_i |q_i|)`` count as zero, ``q_i`` the axis points nearest the base origin. URDF files
  written with few digits (the UR5's has 1e-11 noise in its axes and 1e-12 m in its origins) pass; anything a
  person would call "not on the axis" does not.

For large batches the search first drops, by a necessary condition on the axes' reciprocal products
(:mod:`screwcli.analysis.prefilter`), the configurations where no case can hold; pairwise relations are computed for the
whole batch and the combinatorial part once per distinct pattern of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from .._array import as_array
from ..errors import ScrewError
from .prefilter import could_hold

ANGLE_TOL = 1e-9  # parallel axes: |omega_i x omega_j| <= ANGLE_TOL
LENGTH_TOL = 1e-9  # distances <= LENGTH_TOL * max(1 m, chain size) count as zero

CASES = ("collinear_revolute", "parallel_coplanar_revolute", "intersecting_revolute", "parallel_axes")
_BUDGET = 1 << 21  # floats per temporary array in the case search: bounds memory whatever the batch


@dataclass(frozen=True)
class Case:
    """One of the four singularity cases of MLS sec. 3.4.3, holding for a set of physical joints (named base to tip)."""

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
        tbit: dict[tuple[int, ...], np.bool_] = dict(zip(self.triples, bits[: len(self.triples)], strict=True))
        plane_sets: list[list[int]] = []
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
            meet = {i, j} | set(np.flatnonzero(row).tolist())
            if len(meet) >= 4:
                point_sets.append(meet)
        found += [("intersecting_revolute", s) for s in _maximal(point_sets)]
        found += [("parallel_axes", tuple(g)) for g in self.classes if len(g) >= 4]
        return tuple(found)


def search(twists: np.ndarray, revolute: np.ndarray, angle_tol: float, length_tol: float, prefilter: bool = True):
    """All cases for a flat batch of current twists ``(B, m, 6)`` (``revolute`` ``(m,)`` flags).

    :func:`_full_search` on the configurations that pass :func:`screwcli.analysis.prefilter.could_hold` (the same
    answers, as the filter is a necessary condition; most configurations of most robots fail it, and it costs a
    fraction of the search); ``prefilter=False`` searches every configuration.

    Returns:
        ``ids`` ``(B,)`` and ``table``: configuration ``b`` has the cases ``table[ids[b]]``, each a tuple of
        ``(case, joint indices into the m rows)``; ``table[0]`` is ``()``.
    """
    B = twists.shape[0]
    ridx = np.flatnonzero(revolute)
    if not prefilter or len(ridx) < 2 or B == 0:
        return _full_search(twists, revolute, angle_tol, length_tol)
    maybe = np.flatnonzero(could_hold(twists, ridx, angle_tol, length_tol))
    ids = np.zeros(B, dtype=np.intp)
    if len(maybe) == 0:
        return ids, [()]
    sub, table = _full_search(twists[maybe], revolute, angle_tol, length_tol)
    ids[maybe] = sub
    return ids, table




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
            parts = [pat.extra_bits(wc[g], pc[g], ltc[g]) for g in np.array_split(members, -(-len(members) // sub))]
            bits = np.concatenate(parts)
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
    a = as_array(twists, (), "twists")
    if a.ndim < 2 or a.shape[-1] != 6:
        raise ScrewError(f"twists must have shape (..., m, 6), got {a.shape}")
    m = a.shape[-2]
    rev = np.ones(m, dtype=bool) if revolute is None else np.asarray(revolute, dtype=bool).reshape(-1)
    if rev.shape != (m,):
        raise ScrewError(f"revolute must have one flag per joint ({m}), got {rev.shape[0]}")
    return a, rev


def as_objects(items) -> np.ndarray:
    """A 1-d object array holding ``items`` (tuples stay whole, unlike ``np.array``)."""
    out = np.empty(len(items), dtype=object)
    for i, x in enumerate(items):  # a loop over distinct results, not configurations
        out[i] = x
    return out


def geometric_cases(twists, revolute=None, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """The four singularity cases of MLS sec. 3.4.3 among a set of joint twists, each as its maximal groups of joints.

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
    ids, table = search(a.reshape(int(np.prod(batch)), m, 6), rev, float(angle_tol), float(length_tol))
    out = as_objects(table)[ids].reshape(batch)
    return out[()] if batch == () else out


def _one_case(name, twists, revolute, angle_tol, length_tol):
    a, rev = _check_twists(twists, revolute)
    batch, m = a.shape[:-2], a.shape[-2]
    ids, table = search(a.reshape(int(np.prod(batch)), m, 6), rev, float(angle_tol), float(length_tol))
    only = as_objects([tuple(g for c, g in res if c == name) for res in table])
    out = only[ids].reshape(batch)
    return out[()] if batch == () else out


def collinear_revolute(twists, revolute=None, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """MLS case 1, two (or more) collinear revolute joints: every maximal set, as joint index tuples.

    Args and Returns as :func:`geometric_cases`, with index tuples in place of ``(case, indices)`` pairs.
    """
    return _one_case("collinear_revolute", twists, revolute, angle_tol, length_tol)


def parallel_coplanar_revolute(twists, revolute=None, *, angle_tol: float = ANGLE_TOL,
                               length_tol: float = LENGTH_TOL):
    """MLS case 2, three (or more) parallel coplanar revolute axes: every maximal set, as joint index tuples.

    Args and Returns as :func:`geometric_cases`, with index tuples in place of ``(case, indices)`` pairs.
    """
    return _one_case("parallel_coplanar_revolute", twists, revolute, angle_tol, length_tol)


def intersecting_revolute(twists, revolute=None, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """MLS case 3, four (or more) revolute axes through one point: every maximal set, as joint index tuples.

    Args and Returns as :func:`geometric_cases`, with index tuples in place of ``(case, indices)`` pairs.
    """
    return _one_case("intersecting_revolute", twists, revolute, angle_tol, length_tol)


def parallel_axes(twists, revolute=None, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """MLS case 4, four (or more) parallel revolute axes: every maximal set, as joint index tuples.

    Args and Returns as :func:`geometric_cases`, with index tuples in place of ``(case, indices)`` pairs.
    """
    return _one_case("parallel_axes", twists, revolute, angle_tol, length_tol)


# ---------------------------------------------------------------------------------------------- chains
def eligible(chain) -> np.ndarray:
    """Physical joints that are the only joint of their variable, so their twist is their Jacobian column.

    A variable driving several joints (mimic) has the sum ``sum_j multiplier_j xi_j'`` as its column, about
    which the four cases say nothing: e.g. a mimic pair on one axis is one column, not two collinear ones.
    """
    idx = chain.variable_index
    counts = np.bincount(idx, minlength=chain.n) if len(idx) else np.zeros(chain.n, dtype=np.intp)
    return counts[idx] == 1 if len(idx) else np.zeros(0, dtype=bool)


def chain_cases(chain, twists, *, angle_tol: float = ANGLE_TOL, length_tol: float = LENGTH_TOL):
    """The geometric cases of a chain at a flat batch of configurations, in compact form (for large batches).

    Looked for among the physical joints that alone drive their variable (:func:`eligible`), on their current
    twists, as :func:`screwcli.analyze` does; no Python object per configuration.

    Args:
        chain: a :class:`~screwcli.Chain`.
        twists: ``(B, m, 6)`` current twists of the chain's ``m`` physical moving joints, as from
            ``chain.joint_twists(q)`` or ``chain.fk_jacobian_twists(q)[2]``.
        angle_tol, length_tol: tolerances of the geometric cases (module docstring).

    Returns:
        ``ids`` ``(B,)`` and ``table``, a tuple of tuples of :class:`Case`: configuration ``b`` has the cases
        ``table[ids[b]]``; ``table[0]`` is ``()``, no case.
    """
    keep = eligible(chain)
    names = [j.name for j, k in zip(chain.joints, keep, strict=True) if k]
    tw = np.asarray(twists, dtype=np.float64)
    if tw.ndim != 3 or tw.shape[1:] != (len(chain.joints), 6):
        raise ScrewError(f"twists must have shape (B, {len(chain.joints)}, 6), got {tw.shape}")
    if not keep.all():
        tw = tw[:, keep]
    ids, table = search(tw, chain.revolute[keep], float(angle_tol), float(length_tol))
    return ids, tuple(tuple(Case(c, tuple(names[i] for i in g)) for c, g in res) for res in table)


def count_cases(table, per_result) -> dict[str, int]:
    """In how many configurations each case holds (among at least one set of joints).

    Args:
        table: distinct results, each a tuple of :class:`Case` (as from :func:`chain_cases`).
        per_result: how many configurations have each result, in the order of ``table``.

    Returns:
        ``{case: count}`` for every name in ``CASES``, in that order (zeros included).
    """
    counts = dict.fromkeys(CASES, 0)
    for res, k in zip(table, per_result, strict=True):
        for name in {c.case for c in res}:
            counts[name] += int(k)
    return counts

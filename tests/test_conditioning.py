"""Tests of screwcli.kinematics.conditioning's fast path on the spectra that are hard for it: clusters, grading, scale.

The fast path (screwcli.kinematics.extremes) finds sigma_min and sigma_max as the extreme roots of det(B^T B - y I) by
Laguerre's iteration; clustered roots are where such an iteration goes wrong (a nearly isotropic matrix, all
six singular values within 1e-8 of each other, gave sigma_min wrong by ~1e-8 relative), and entries beyond
~1e150 overflowed its squares. Two oracles, neither sharing code with ours:

- exact: rational arithmetic (fractions.Fraction) on the float entries of J, the Sturm count of the Gram
  matrix J J^T (or J^T J) at the ends of a window around each answer says whether the true singular value is
  inside it;
- scipy.linalg.svdvals (LAPACK's dense SVD), one matrix at a time. It is not exact either: on clustered
  spectra its own error reaches ~50 eps * sigma_max (the exact counts show it), which is why the agreement
  bound with LAPACK is 64 eps there and 16 eps elsewhere (conditioning's docstring).

Every call runs with warnings as errors.
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg

from screwcli.kinematics.conditioning import R_EXACT, RTOL, conditioning, manipulability, rank

RNG = np.random.default_rng(20261215)
EPS = np.finfo(float).eps
EXACT = 8  # conditioning's docstring: both extremes within 8 eps * sigma_max of the exact singular values ...
LAPACK = 16  # ... and of LAPACK's to 16 eps * sigma_max, or to 64 eps on clustered spectra, where LAPACK errs
CLUSTERED = 64
SHAPES = [(6, 7), (6, 6), (3, 3), (6, 3), (2, 6)]
SCALES = [1e-150, 1e-100, 1.0, 1e100, 1e150, 1e200]


def orthogonal(n: int, count: int) -> np.ndarray:
    """``count`` random orthogonal ``n x n`` matrices (Haar: QR of a Gaussian, signs fixed)."""
    q, r = np.linalg.qr(RNG.normal(size=(count, n, n)))
    return q * np.sign(np.diagonal(r, axis1=-2, axis2=-1))[:, None, :]


def with_singular_values(s: np.ndarray, shape) -> np.ndarray:
    """``(count, r, n)`` matrices with the singular values ``s`` ``(count, min(r, n))``, random factors."""
    count, (r, n) = len(s), shape
    k = min(r, n)
    S = np.zeros((count, r, n))
    S[:, np.arange(k), np.arange(k)] = s
    return orthogonal(r, count) @ S @ np.swapaxes(orthogonal(n, count), -1, -2)


def spectra(kind: str, k: int, count: int) -> np.ndarray:
    """Descending singular values: a cluster of relative width 1e-6 .. 1e-15 at the top, at the bottom or
    everywhere (nearly isotropic), the rest spread over [0.05, 0.5]; ``graded`` has no cluster, a spread of
    1e-2 .. 1 and rows graded below."""
    out = np.empty((count, k))
    for t in range(count):
        width = 10.0 ** RNG.uniform(-15, -6)
        s = np.sort(RNG.uniform(0.05, 0.5, k))[::-1]
        size = {"whole": k, "top": RNG.integers(2, k + 1), "bottom": RNG.integers(2, k + 1)}.get(kind, 0)
        if kind == "whole" or kind == "top":
            s[:size] = 1.0 - width * RNG.uniform(0, 1, size)
        elif kind == "bottom":
            s[k - size :] = 0.05 * (1.0 - width * RNG.uniform(0, 1, size))
        else:
            s = 10.0 ** RNG.uniform(-2, 0, k)
        out[t] = np.sort(s)[::-1]
    return out


def conditioning_strict(J, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return conditioning(J, **kw)


def gram(J: np.ndarray) -> list[list[Fraction]]:
    """The smaller Gram matrix of ``J``, exactly: its eigenvalues are the squared singular values."""
    A = J if J.shape[0] <= J.shape[1] else J.T
    rows = [[Fraction(float(v)) for v in row] for row in A]
    return [[sum(a * b for a, b in zip(ri, rj, strict=True)) for rj in rows] for ri in rows]


def below(G: list[list[Fraction]], y: Fraction) -> int:
    """How many eigenvalues of ``G`` are below ``y``, exactly (the negative pivots of ``G - y I``)."""
    k = len(G)
    A = [[G[i][j] - (y if i == j else 0) for j in range(k)] for i in range(k)]
    negative = 0
    for i in range(k):
        p = A[i][i]
        if p == 0:  # y is an eigenvalue: count it as below a hair above y
            p = A[i][i] = Fraction(-1, 10**400)
        negative += p < 0
        for j in range(i + 1, k):
            f = A[j][i] / p
            for m in range(i + 1, k):
                A[j][m] -= f * A[i][m]
    return negative


def assert_exact(J: np.ndarray, c, bound: float = EXACT) -> None:
    """Each matrix's true sigma_min and sigma_max lie within ``bound * eps * sigma_max`` of ``c``'s."""
    for i in range(len(J)):
        G, k = gram(J[i]), min(J.shape[1:])
        w = bound * EPS * float(c.sigma_max[i])
        for value, j, name in ((float(c.sigma_min[i]), 1, "sigma_min"), (float(c.sigma_max[i]), k, "sigma_max")):
            lo, hi = max(Fraction(value) - Fraction(w), Fraction(0)), Fraction(value) + Fraction(w)
            assert below(G, lo * lo) < j <= below(G, hi * hi), f"matrix {i}: the true {name} is not within {bound} eps"


def check(J: np.ndarray, bound: float = LAPACK, exact: int = 0):
    """conditioning(J) against scipy.linalg.svdvals to ``bound``, and on the first ``exact`` matrices against
    the exact singular values; returns LAPACK's."""
    c = conditioning_strict(J)
    ref = np.array([scipy.linalg.svdvals(x) for x in J])
    smax, smin = ref[:, 0], ref[:, -1]
    err_max = np.abs(c.sigma_max - smax) / (EPS * smax)
    err_min = np.abs(c.sigma_min - smin) / (EPS * smax)
    assert err_max.max() <= bound, f"sigma_max off LAPACK's by {err_max.max():.1f} eps"
    assert err_min.max() <= bound, f"sigma_min off LAPACK's by {err_min.max():.1f} eps * sigma_max"
    np.testing.assert_array_equal(c.rank, np.sum(ref > RTOL * np.maximum(1, smax)[:, None], axis=1))
    # the product, where it is a float: to 1e-12 relative above the cut-off (the docstring), inf or 0 beyond
    logprod = np.log(ref).sum(axis=1)
    fast = smin >= R_EXACT * smax
    inside = fast & (np.abs(logprod) < 700)
    np.testing.assert_allclose(c.yoshikawa[inside], np.exp(logprod[inside]), rtol=1e-12)
    assert np.all(c.yoshikawa[logprod > 710] == np.inf) and np.all(c.yoshikawa[logprod < -750] == 0.0)
    np.testing.assert_allclose(c.inverse_condition[fast], (smin / smax)[fast], rtol=1e-12)
    if exact:
        assert_exact(J[:exact], type(c)(*(x[:exact] for x in c)))
    return ref


@pytest.mark.slow  # thousands of spectra
@pytest.mark.parametrize("shape", SHAPES, ids=str)
@pytest.mark.parametrize("kind", ["whole", "top", "bottom", "graded"])
def test_clustered_and_graded_spectra_against_svdvals(kind, shape):
    k = min(shape)
    J = with_singular_values(spectra(kind, k, 120), shape)
    if kind == "graded":  # and rows in metres and radians, graded by up to 1e4
        J *= 10.0 ** RNG.uniform(-3, 1, size=(len(J), shape[0], 1))
    check(J, LAPACK if kind == "graded" else CLUSTERED, exact=20)


@pytest.mark.slow  # 600 spectra against LAPACK
def test_nearly_isotropic_jacobians_the_issue_named():
    # all six singular values within 1e-8 .. 1e-10 of each other: sigma_min came back wrong by ~1e-8 relative
    for width in (1e-8, 1e-9, 1e-10):
        s = 1.0 + width * RNG.uniform(-1, 1, size=(200, 6))
        J = with_singular_values(-np.sort(-s, axis=1), (6, 7))
        check(J, CLUSTERED, exact=25)


@pytest.mark.slow  # thousands of Jacobians
@pytest.mark.parametrize("scale", SCALES, ids=lambda x: f"{x:g}")
def test_extreme_scales_give_no_warning_and_the_same_accuracy(scale):
    # random, clustered and nearly singular matrices, multiplied by 1e-150 .. 1e200
    count = 60
    J = np.concatenate([
        RNG.normal(size=(count, 6, 7)),
        with_singular_values(spectra("whole", 6, count), (6, 7)),
        with_singular_values(spectra("top", 6, count), (6, 7)),
        with_singular_values(np.hstack([np.ones((count, 5)), 10.0 ** RNG.uniform(-12, -2, (count, 1))]), (6, 7)),
    ]) * scale
    check(J, CLUSTERED)
    # the fast path itself at every scale (tol=0: no rank in doubt, so no hand-over to LAPACK), on clusters
    c = conditioning_strict(J, tol=0.0)
    assert_exact(J[count : count + 5], type(c)(*(x[count : count + 5] for x in c)))
    for rows, block in (("linear", J[:, :3]), ("angular", J[:, 3:])):
        c = conditioning_strict(J, rows=rows)
        ref = np.array([scipy.linalg.svdvals(x) for x in block])
        assert np.all(np.abs(c.sigma_max - ref[:, 0]) <= CLUSTERED * EPS * ref[:, 0])
        assert np.all(np.abs(c.sigma_min - ref[:, -1]) <= CLUSTERED * EPS * ref[:, 0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = manipulability(J)
        r = rank(J)
    assert np.all(np.isfinite(m.sigma_min)) and np.all((0 <= m.inverse_condition) & (m.inverse_condition <= 1))
    assert r.shape == (len(J),)


def test_entries_at_the_ends_of_the_float_range():
    # subnormal entries and entries whose singular values overflow: no warning, no nan, a rank either way
    tiny = RNG.normal(size=(5, 6, 7)) * 1e-310
    big = RNG.normal(size=(5, 6, 7)) * 1e307
    for J in (tiny, big):
        c = conditioning_strict(J)
        assert not np.any(np.isnan(c.sigma_min)) and not np.any(np.isnan(c.inverse_condition))
    c = conditioning_strict(tiny * 1e10)  # 1e-300: small but normal, every measure still a number
    ref = np.array([scipy.linalg.svdvals(x) for x in tiny * 1e10])
    assert np.all(np.abs(c.sigma_max - ref[:, 0]) <= LAPACK * EPS * ref[:, 0])
    assert math.isfinite(float(c.inverse_condition.max()))


@pytest.mark.parametrize("shape", [(6, 7), (6, 6), (3, 3), (2, 6)])
def test_a_matrix_has_the_same_measures_in_any_batch(shape):
    """Bit for bit: a Jacobian alone, among others, or alone at the end of the last chunk (the engine's chunks of
    CHUNK), as ``--input`` lines on a cluster are computed (a lone matrix once came out otherwise in the last bits)."""
    from screwcli.constants import CHUNK

    J = RNG.normal(size=(CHUNK + 3,) + shape)
    whole = conditioning(J)
    for part in (slice(0, 1), slice(5, 6), slice(2, 9), slice(1, CHUNK + 2), slice(0, CHUNK + 1)):
        got = conditioning(J[part])
        for name in ("rank", "sigma_max", "sigma_min", "inverse_condition", "yoshikawa"):
            assert np.array_equal(getattr(got, name), getattr(whole, name)[part]), (part, name)

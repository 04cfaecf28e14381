"""IK-Geo's subproblems 5 (three circles) and 6 (four circles) against scipy: for random axes, points and angles
the generating angles are among the solutions (where the problem is well conditioned there), and every solution
called valid satisfies the equations (by scipy's expm and Rotation, not the code under test); over batch shapes."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import SETTINGS, angles, batch_shapes, unit_vectors, vectors

from screwcli import ScrewError, se3
from screwcli.kinematics.subproblems import subproblem5, subproblem6, wrap_angle

FEWER = settings(SETTINGS, max_examples=max(1, SETTINGS.max_examples // 2))


def revolute(w, r):
    return np.concatenate([-np.cross(w, r), w], axis=-1)


def motion(xi, theta):
    """``exp(hat(xi) theta)`` by scipy's expm (the oracle)."""
    X = se3.hat(xi) * np.asarray(theta)[..., None, None]
    return scipy.linalg.expm(X.reshape(-1, 4, 4)).reshape(X.shape)


def apply(g, x):
    return np.einsum("...ij,...j->...i", g[..., :3, :3], x) + g[..., :3, 3]


def rot(k, theta):
    """``rot(k, theta) (..., 3, 3)`` by scipy's Rotation (the oracle)."""
    rv = np.asarray(k) * np.asarray(theta)[..., None]
    return Rotation.from_rotvec(rv.reshape(-1, 3)).as_matrix().reshape(rv.shape[:-1] + (3, 3))


def turn(w, r, theta, x):
    """``exp(xi theta) x`` for the axis ``(w, r)``: ``r + rot(w, theta) (x - r)`` by scipy (cheaper than expm)."""
    w, r, x, theta = np.broadcast_arrays(w, r, x, np.asarray(theta)[..., None])
    return r + np.einsum("...ij,...j->...i", rot(w, theta[..., 0]), x - r)


def same(a, b, atol):
    return np.abs(wrap_angle(np.asarray(a) - np.asarray(b))) <= atol


def conditioning(f, t1, t2, h=1e-6):
    """``|det J| / (|J_1| |J_2|)`` and ``min |J_i|`` of ``f(t1, t2) -> (..., 2)`` by central differences."""
    j1 = (f(t1 + h, t2) - f(t1 - h, t2)) / (2 * h)
    j2 = (f(t1, t2 + h) - f(t1, t2 - h)) / (2 * h)
    n1, n2 = np.linalg.norm(j1, axis=-1), np.linalg.norm(j2, axis=-1)
    det = np.abs(j1[..., 0] * j2[..., 1] - j1[..., 1] * j2[..., 0])
    return det / np.maximum(n1 * n2, 1e-300), np.minimum(n1, n2)


def assert_distinct(theta, valid):
    """No two valid slots ``(..., 4, k)`` hold the same solution."""
    d = np.max(np.abs(wrap_angle(theta[..., :, None, :] - theta[..., None, :, :])), axis=-1)  # (..., 4, 4)
    both = valid[..., :, None] & valid[..., None, :] & ~np.eye(4, dtype=bool)
    assert np.all(d[both] > 1e-8)


def distance_to_axis(w, r, x):
    d = x - r
    return np.linalg.norm(d - w * np.sum(w * d, axis=-1, keepdims=True), axis=-1)


# ---------------------------------------------------------------------------------------------- subproblem 5
@pytest.mark.slow  # many random problems
@FEWER
@given(shape=batch_shapes, data=st.data())
def test_subproblem5_recovers_the_three_rotations(shape, data):
    w1, w2, w3 = (data.draw(unit_vectors(shape)) for _ in range(3))
    r1, r2, r3 = (data.draw(vectors(shape, 3.0)) for _ in range(3))
    q = data.draw(vectors(shape, 3.0))
    t1, t2, t3 = (data.draw(angles(shape)) for _ in range(3))
    xi1, xi2, xi3 = revolute(w1, r1), revolute(w2, r2), revolute(w3, r3)
    p = apply(motion(xi1, -t1), apply(motion(xi2, t2) @ motion(xi3, t3), q))  # exp(xi1 t1) p = exp2 exp3 q
    s = subproblem5(xi1, xi2, xi3, p, q)
    assert s.theta1.shape == s.theta2.shape == s.theta3.shape == s.valid.shape == shape + (4,)
    for t in s[:3]:
        assert np.all(np.isfinite(t)) and np.all((t > -np.pi) & (t <= np.pi))
    # every solution called valid meets the equation (scipy's expm)
    ex = lambda xi: xi[..., None, :]  # noqa: E731
    left = apply(motion(ex(xi1), s.theta1), ex(p))
    right = apply(motion(ex(xi2), s.theta2) @ motion(ex(xi3), s.theta3), ex(q))
    # the tolerance's scale as subproblem5 defines it: distances from the point of axis 2 nearest the origin (the
    # point r2 drawn here is another point of that axis, which the twist does not carry)
    foot2 = r2 - w2 * np.sum(w2 * r2, axis=-1, keepdims=True)
    scale = np.maximum(1.0, np.maximum(np.linalg.norm(p - foot2, axis=-1), np.linalg.norm(q - foot2, axis=-1)))
    miss = np.linalg.norm(left - right, axis=-1)
    assert np.all(miss[s.valid] <= 1e-9 * np.broadcast_to(scale[..., None], miss.shape)[s.valid])
    assert_distinct(np.stack([s.theta1, s.theta2, s.theta3], -1), s.valid)

    # the truth is among them where it is an isolated, well-conditioned solution: the circles are circles, the
    # axes 1 and 2 are not coplanar, and the (height, distance) conditions cross transversally at the truth
    def conditions(a, c):
        x1 = turn(w1, r1, a, p) - r2
        x3 = turn(w3, r3, c, q) - r2
        return np.stack([np.sum(w2 * (x1 - x3), -1), np.sum(x1 * x1 - x3 * x3, -1)], -1)

    quality, speed = conditioning(conditions, t1, t3)
    n12 = np.cross(w1, w2)
    coplanar = np.abs(np.sum(n12 * (r2 - r1), -1)) / np.maximum(np.linalg.norm(n12, axis=-1), 1e-300)
    clear = (quality > 0.05) & (speed > 1e-2) & (np.linalg.norm(n12, axis=-1) > 0.05) & (coplanar > 0.05)
    clear &= (distance_to_axis(w1, r1, p) > 1e-2) & (distance_to_axis(w3, r3, q) > 1e-2)
    x3 = turn(w3, r3, t3, q)
    clear &= distance_to_axis(w2, r2, x3) > 1e-2  # theta2 is defined
    found = np.any(same(s.theta1, t1[..., None], 1e-6) & same(s.theta2, t2[..., None], 1e-6)
                   & same(s.theta3, t3[..., None], 1e-6) & s.valid, axis=-1)
    assert np.all(found[clear])


@pytest.mark.slow  # many random problems
def test_subproblem5_on_random_problems_finds_the_truth_and_all_solutions_are_exact():
    rng = np.random.default_rng(5)
    N = 2000
    w = rng.normal(size=(3, N, 3))
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    r = rng.normal(size=(3, N, 3))
    q = rng.normal(size=(N, 3))
    t = rng.uniform(-np.pi, np.pi, (3, N))
    xi = [revolute(w[i], r[i]) for i in range(3)]
    p = apply(motion(xi[0], -t[0]), apply(motion(xi[1], t[1]) @ motion(xi[2], t[2]), q))
    s = subproblem5(*xi, p, q)
    found = np.any(same(s.theta1, t[0][:, None], 1e-6) & same(s.theta2, t[1][:, None], 1e-6)
                   & same(s.theta3, t[2][:, None], 1e-6) & s.valid, axis=-1)
    assert found.mean() > 0.995  # the rest: near tangency, where the truth is a double root
    # up to four, each once
    assert (s.valid.sum(-1) == 4).mean() > 0.05
    assert_distinct(np.stack([s.theta1, s.theta2, s.theta3], -1), s.valid)


def test_subproblem5_without_solution_is_finite_and_not_valid():
    z, x = np.array([0.0, 0, 1]), np.array([1.0, 0, 0])
    xi1, xi2, xi3 = revolute(z, np.zeros(3)), revolute(x, np.array([0.0, 1, 0])), revolute(z, np.array([1.0, 0, 0]))
    s = subproblem5(xi1, xi2, xi3, [5.0, 0.0, 0.0], [1.1, 0.0, 0.0])  # 5 m out about 1; within ~1.5 m about 2
    assert not s.valid.any() and all(np.all(np.isfinite(t)) for t in s[:3])


def test_subproblem5_refuses_bad_arguments():
    z = revolute(np.array([0.0, 0, 1]), np.zeros(3))
    with pytest.raises(ScrewError, match="xi2 omega must be a unit"):
        subproblem5(z, [0, 0, 0, 0, 0, 2.0], z, [1, 0, 0], [0, 1, 0])
    with pytest.raises(ScrewError, match="q must have shape"):
        subproblem5(z, z, z, [1, 0, 0], [0, 1])


# ---------------------------------------------------------------------------------------------- subproblem 6
def sp6_sides(h, k, p, t1, t2):
    """``(h1^T rot(k1, t1) p1 + h2^T rot(k2, t2) p2, h3^T rot(k3, t1) p3 + h4^T rot(k4, t2) p4)`` by scipy."""
    def term(i, t):
        return np.einsum("...i,...ij,...j->...", h[..., i, :], rot(k[..., i, :], t), p[..., i, :])
    return np.stack([term(0, t1) + term(1, t2), term(2, t1) + term(3, t2)], -1)


@FEWER
@given(shape=batch_shapes, data=st.data())
def test_subproblem6_recovers_both_rotations(shape, data):
    h = np.stack([data.draw(unit_vectors(shape)) for _ in range(4)], -2)
    k = np.stack([data.draw(unit_vectors(shape)) for _ in range(4)], -2)
    p = np.stack([data.draw(vectors(shape, 3.0)) for _ in range(4)], -2)
    t1, t2 = data.draw(angles(shape)), data.draw(angles(shape))
    d = sp6_sides(h, k, p, t1, t2)
    s = subproblem6(h, k, p, d)
    assert s.theta1.shape == s.theta2.shape == s.valid.shape == shape + (4,)
    assert np.all(np.isfinite(s.theta1)) and np.all(np.isfinite(s.theta2))
    ex = lambda a: a[..., None, :, :]  # noqa: E731
    got = sp6_sides(ex(h), ex(k), ex(p), s.theta1, s.theta2)
    miss = np.abs(got - d[..., None, :]).max(-1)
    size = np.maximum(1.0, np.max(np.linalg.norm(p, axis=-1), axis=-1))
    assert np.all(miss[s.valid] <= 1e-9 * np.broadcast_to(size[..., None], miss.shape)[s.valid])
    assert_distinct(np.stack([s.theta1, s.theta2], -1), s.valid)
    quality, speed = conditioning(lambda a, b: sp6_sides(h, k, p, a, b), t1, t2)
    clear = (quality > 0.05) & (speed > 1e-2)
    found = np.any(same(s.theta1, t1[..., None], 1e-6) & same(s.theta2, t2[..., None], 1e-6) & s.valid, axis=-1)
    assert np.all(found[clear])


def test_subproblem6_on_random_problems():
    rng = np.random.default_rng(6)
    N = 2000
    h = rng.normal(size=(N, 4, 3))
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    k = rng.normal(size=(N, 4, 3))
    k /= np.linalg.norm(k, axis=-1, keepdims=True)
    p = rng.normal(size=(N, 4, 3))
    t1, t2 = rng.uniform(-np.pi, np.pi, (2, N))
    s = subproblem6(h, k, p, sp6_sides(h, k, p, t1, t2))
    found = np.any(same(s.theta1, t1[:, None], 1e-6) & same(s.theta2, t2[:, None], 1e-6) & s.valid, axis=-1)
    assert found.mean() > 0.995
    assert (s.valid.sum(-1) == 4).mean() > 0.05
    assert_distinct(np.stack([s.theta1, s.theta2], -1), s.valid)


def test_subproblem6_counts_and_no_solution():
    X, Y, Z = np.eye(3)
    # cos t1 + cos t2 = d1, sin t1 + sin t2 = 0: two solutions for |d1| < 2, one (double) at 2, none beyond
    s = subproblem6([X, X, Y, Y], [Z] * 4, [X] * 4, [[1.0, 0.0], [2.0, 0.0], [2.5, 0.0]])
    assert s.valid[0].sum() >= 2 and s.valid[2].sum() == 0
    ok = s.valid[0]
    np.testing.assert_allclose(np.sort(np.unique(np.round(s.theta1[0][ok], 12))), [-np.pi / 3, np.pi / 3])
    np.testing.assert_allclose(s.theta2[0][ok], -s.theta1[0][ok], atol=1e-12)
    assert s.valid[1].any()
    np.testing.assert_allclose(s.theta1[1][s.valid[1]], 0.0, atol=1e-7)
    assert np.all(np.isfinite(s.theta1)) and np.all(np.isfinite(s.theta2))


def test_subproblem6_refuses_bad_arguments():
    X, Y, Z = np.eye(3)
    with pytest.raises(ScrewError, match="k must be a unit"):
        subproblem6([X] * 4, [2 * Z] * 4, [X] * 4, [0.0, 0.0])
    with pytest.raises(ScrewError, match=r"h must have shape \(\.\.\., 4, 3\)"):
        subproblem6([X] * 3, [Z] * 4, [X] * 4, [0.0, 0.0])


def test_subproblem5_on_a_degenerate_problem_gives_finite_angles_not_an_error():
    """Found by hypothesis in CI: axes 1 and 2 equal, axis 3 parallel to them to 1e-38 and a point at 1e-121
    made the quartic's coefficients nan, and numpy's eigvals raised. Every slot is finite now, and each slot
    called valid meets the equation (scipy's expm)."""
    w = np.array([0.0, 1.0, 0.0])
    w3 = np.array([0.0, 1.0, 1.17549435e-38])
    xi1, xi2, xi3 = revolute(w, np.zeros(3)), revolute(w, np.zeros(3)), revolute(w3, np.array([8.5e-121, 0, 0]))
    q = np.array([1.0, 0.0, 0.0])
    for p in (q, np.array([8.5e-121, 0.0, 0.0]), np.zeros(3)):
        s = subproblem5(xi1, xi2, xi3, p, q)
        assert all(np.all(np.isfinite(t)) for t in s[:3])
        for k in np.flatnonzero(s.valid):
            left = apply(motion(xi1, s.theta1[k]), p)
            right = apply(motion(xi2, s.theta2[k]) @ motion(xi3, s.theta3[k]), q)
            assert np.linalg.norm(left - right) <= 1e-9


def test_quartic_roots_are_numpys():
    """The quartic's roots (Ferrari's formulas where they reproduce the coefficients, the companion matrix's
    eigenvalues elsewhere) against np.roots: random complex quartics, some with huge roots (a leading
    coefficient nearly 0, as subproblems 5 and 6 nudge it), some with a double root, and z^4."""
    from screwcli.kinematics.subproblems import _quartic_roots

    rng = np.random.default_rng(11)
    monic = rng.standard_normal((400, 4)) + 1j * rng.standard_normal((400, 4))
    monic[:40] *= 1e13  # roots near 1e13 beside ordinary ones
    double = rng.standard_normal((40, 3)) + 1j * rng.standard_normal((40, 3))
    for i, (u, v, w) in enumerate(double):
        monic[40 + i] = np.poly([u, u, v, w])[1:]
    monic[-1] = 0.0
    got = _quartic_roots(monic)
    for m, z in zip(monic, got, strict=True):
        ref = np.roots(np.r_[1.0, m])
        scale = np.maximum(1.0, np.abs(ref))
        # each root of numpy's near one of ours and back (a double root to the square root of the rounding)
        assert np.all(np.min(np.abs(ref[:, None] - z[None]), axis=1) <= 1e-6 * scale)
        assert np.all(np.min(np.abs(z[:, None] - ref[None]), axis=1) <= 1e-6 * np.maximum(1.0, np.abs(z)))


def test_subproblem6_keeps_the_slot_that_reached_a_solution():
    """A case hypothesis found: two slots stop 4e-9 short of a regular solution (a pair of the quartic's roots
    off the unit circle, moved towards it by Newton's steps) and sort before the slot that reaches it; the slot
    that meets the equations is the one kept, so the solution that made the target is found and valid."""
    h = np.array([[-0.6963106238227914, 0.6963106238227914, 0.17407765595569785],
                  [0.0, -0.7071067811865475, 0.7071067811865475], [1.0, 0.0, 0.0],
                  [0.2508588982356259, 0.8780061438246908, -0.40764570963289215]])
    k = np.array([[0.0, -1.0, 0.0], [-0.9486832980505138, 0.31622776601683794, 0.0], [0.0, 1.0, 0.0],
                  [0.0, -1.0, 0.0]])
    p = np.array([[1.9375, 0.0, -2.0], [2.1875, -1.46875, -2.0], [2.0, 0.0, -1.5], [0.0, 0.0, 2.0]])
    t1, t2 = np.array(5.734375), np.array(2.546875)
    d = sp6_sides(h, k, p, t1, t2)
    s = subproblem6(h, k, p, d)
    miss = np.abs(sp6_sides(h[None], k[None], p[None], s.theta1, s.theta2) - d).max(-1)
    assert np.all(miss[s.valid] <= 1e-9 * 2.5)
    assert np.any(same(s.theta1, t1, 1e-6) & same(s.theta2, t2, 1e-6) & s.valid)
    assert_distinct(np.stack([s.theta1, s.theta2], -1), s.valid)

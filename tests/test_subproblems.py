"""The Paden-Kahan subproblems against scipy's expm of the twist (the motion of one joint), over batch shapes;
the elbow manipulator's closed-form inverse kinematics (tests/textbook.py) against its closed-form FK."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import textbook
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import SETTINGS, angles, batch_shapes, unit_vectors, vectors

from screwcli import ScrewError, se3
from screwcli.kinematics.subproblems import subproblem1, subproblem2, subproblem3, subproblem4, wrap_angle


def revolute(w, r) -> np.ndarray:
    """The zero-pitch unit twist ``(-omega x r, omega)`` of an axis through ``r``."""
    return np.concatenate([-np.cross(w, r), w], axis=-1)


def motion(xi, theta) -> np.ndarray:
    """``exp(hat(xi) theta)`` by scipy's Pade expm, over any batch (the oracle: not the code under test)."""
    X = se3.hat(xi) * np.asarray(theta)[..., None, None]
    return scipy.linalg.expm(X.reshape(-1, 4, 4)).reshape(X.shape)


def apply(g, x) -> np.ndarray:
    return np.einsum("...ij,...j->...i", g[..., :3, :3], x) + g[..., :3, 3]


def distance_to_axis(w, r, x) -> np.ndarray:
    d = x - r
    return np.linalg.norm(d - w * np.sum(w * d, axis=-1, keepdims=True), axis=-1)


# Half the examples of the other math tests: each example here is a batch of scipy expm calls.
FEWER = settings(SETTINGS, max_examples=max(1, SETTINGS.max_examples // 2))


def same_angle(a, b, atol) -> np.ndarray:
    return np.abs(wrap_angle(np.asarray(a) - np.asarray(b))) <= atol


# ---------------------------------------------------------------------------------------------- wrap_angle
@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_wrap_angle_is_in_the_half_open_interval_and_equal_modulo_2pi(shape, data):
    t = data.draw(angles(shape)) * 3.0
    w = wrap_angle(t)
    assert w.shape == shape
    assert np.all((w > -np.pi) & (w <= np.pi))
    np.testing.assert_allclose(np.cos(w), np.cos(t), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(t), atol=1e-12)


def test_wrap_angle_ends():
    np.testing.assert_array_equal(wrap_angle([np.pi, -np.pi, 0.0, 3 * np.pi]), [np.pi, np.pi, 0.0, np.pi])


# ---------------------------------------------------------------------------------------------- subproblem 1
@FEWER
@given(shape=batch_shapes, data=st.data())
def test_subproblem1_recovers_the_rotation(shape, data):
    w, r, p = data.draw(unit_vectors(shape)), data.draw(vectors(shape)), data.draw(vectors(shape))
    theta = data.draw(angles(shape))
    xi = revolute(w, r)
    q = apply(motion(xi, theta), p)
    s = subproblem1(xi, p, q)
    assert s.theta.shape == shape and s.valid.shape == shape
    assert np.all(s.valid)
    assert np.all((s.theta > -np.pi) & (s.theta <= np.pi))
    scale = np.maximum(1.0, np.linalg.norm(p - r, axis=-1))
    np.testing.assert_array_less(np.linalg.norm(apply(motion(xi, s.theta), p) - q, axis=-1), 1e-9 * scale)
    far = distance_to_axis(w, r, p) > 1e-3  # on the axis every angle is a solution
    assert np.all(same_angle(s.theta, theta, 1e-8)[far])


def test_subproblem1_without_solution_gives_the_nearest_angle():
    xi = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    p = np.array([1.0, 0.0, 0.0])
    q = np.array([[0.0, 2.0, 0.0], [0.0, 1.0, 0.5], [0.0, 1.0, 0.0]])  # too far out; too high; reachable
    s = subproblem1(xi, p, q)
    np.testing.assert_array_equal(s.valid, [False, False, True])
    np.testing.assert_allclose(s.theta, np.pi / 2, atol=1e-15)


def test_subproblem1_point_on_the_axis():
    xi = revolute(np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    s = subproblem1(xi, [1.0, 5.0, 0.0], [[1.0, 5.0, 0.0], [1.0, 5.0, 1e-3]])
    np.testing.assert_array_equal(s.theta, [0.0, 0.0])
    np.testing.assert_array_equal(s.valid, [True, False])


@pytest.mark.parametrize(
    "xi, message",
    [
        ([0, 0, 0, 0, 0, 2.0], "unit"),
        ([0, 0, 1.0, 0, 0, 1.0], "zero-pitch"),
        ([1.0, 0, 0, 0, 0, 0], "unit"),
        ([0, 0, 0, 0, np.nan, 1.0], "nan"),
        ([0, 0, 0, 1.0], r"\(\.\.\., 6\)"),
    ],
)
def test_subproblems_refuse_a_twist_that_is_not_a_revolute_joint(xi, message):
    with pytest.raises(ScrewError, match=message):
        subproblem1(xi, [1, 0, 0], [0, 1, 0])
    with pytest.raises(ScrewError, match=message):
        subproblem3(xi, [1, 0, 0], [0, 1, 0], 1.0)


def test_subproblems_refuse_bad_arguments():
    xi = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    with pytest.raises(ScrewError, match="delta"):
        subproblem3(xi, [1, 0, 0], [0, 1, 0], -1.0)
    with pytest.raises(ScrewError, match="tol"):
        subproblem1(xi, [1, 0, 0], [0, 1, 0], tol=np.nan)
    with pytest.raises(ScrewError, match="p must have shape"):
        subproblem1(xi, [1, 0], [0, 1, 0])


# ---------------------------------------------------------------------------------------------- subproblem 2
@st.composite
def meeting_axes(draw, shape):
    """Two unit axes through one point ``r``, at least ~6 degrees from parallel."""
    w1 = draw(unit_vectors(shape))
    w2 = draw(unit_vectors(shape))
    # nearly parallel: turn w2 a right angle away from w1 (a filter would throw most batches away)
    n = np.cross(w1, w2)
    near = np.linalg.norm(n, axis=-1) <= 0.1
    other = np.cross(w1, np.where(np.abs(w1[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    w2 = np.where(near[..., None], other / np.linalg.norm(other, axis=-1, keepdims=True), w2)
    return w1, w2, draw(vectors(shape))


@FEWER
@given(shape=batch_shapes, data=st.data())
def test_subproblem2_recovers_both_rotations(shape, data):
    w1, w2, r = data.draw(meeting_axes(shape))
    p = data.draw(vectors(shape))
    t1, t2 = data.draw(angles(shape)), data.draw(angles(shape))
    xi1, xi2 = revolute(w1, r), revolute(w2, r)
    q = apply(motion(xi1, t1) @ motion(xi2, t2), p)
    s = subproblem2(xi1, xi2, p, q)
    assert s.theta1.shape == shape + (2,) and s.theta2.shape == shape + (2,) and s.valid.shape == shape + (2,)
    # Every solution called valid reaches q.
    scale = np.maximum(1.0, np.linalg.norm(p - r, axis=-1))[..., None]
    reached = apply(motion(xi1[..., None, :], s.theta1) @ motion(xi2[..., None, :], s.theta2), p[..., None, :])
    miss = np.linalg.norm(reached - q[..., None, :], axis=-1)
    assert np.all(miss[s.valid] <= 1e-8 * np.broadcast_to(scale, shape + (2,))[s.valid])
    # Off both axes both are valid, and the truth is one of them. (With p on axis 2, or c on axis 1 where the
    # circles touch, the rounding of a tangent angle may exceed tol: the answer is then the nearest, not valid.)
    c = apply(motion(xi2, t2), p)
    clear = (distance_to_axis(w2, r, p) > 1e-2) & (distance_to_axis(w1, r, c) > 1e-2)
    assert np.all(s.valid[clear])
    found = np.any(same_angle(s.theta1, t1[..., None], 1e-6) & same_angle(s.theta2, t2[..., None], 1e-6), axis=-1)
    assert np.all(found[clear])


def test_subproblem2_two_one_and_no_solutions():
    xi1 = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))  # z through the origin
    xi2 = revolute(np.array([1.0, 0.0, 0.0]), np.zeros(3))  # x through the origin
    p = np.array([0.0, 1.0, 0.0])
    q = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 2.0], [0.0, 0.6, 0.8]])
    s = subproblem2(xi1, xi2, p, q)
    # (1, 0, 0): the circle of p about x meets the circle of q about z only in the xy plane: theta2 = 0 or pi.
    np.testing.assert_array_equal(s.valid[0], [True, True])
    assert {round(float(a), 12) for a in s.theta2[0]} == {0.0, round(np.pi, 12)}
    # (0, 0, 1) is on axis 1: theta2 = pi/2 twice (gamma = 0), theta1 free (0 is returned).
    np.testing.assert_array_equal(s.valid[1], [True, True])
    np.testing.assert_allclose(s.theta2[1], [np.pi / 2, np.pi / 2], atol=1e-12)
    # (0, 0, 2) is farther from the meeting point than p: no solution.
    np.testing.assert_array_equal(s.valid[2], [False, False])
    for k in range(2):
        np.testing.assert_allclose(
            apply(motion(xi1, s.theta1[3, k]) @ motion(xi2, s.theta2[3, k]), p), q[3], atol=1e-12)


def test_subproblem2_unreachable_though_at_the_right_distance():
    """About x then z, a point on the x axis can only sweep the xy plane."""
    xi1 = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    xi2 = revolute(np.array([1.0, 0.0, 0.0]), np.zeros(3))
    s = subproblem2(xi1, xi2, [1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(s.valid, [False, False])


def test_subproblem2_refuses_parallel_or_skew_axes():
    z = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    with pytest.raises(ScrewError, match="parallel"):
        subproblem2(z, revolute(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])), [1, 0, 0], [0, 1, 0])
    with pytest.raises(ScrewError, match="meet"):
        subproblem2(z, revolute(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0]) + [0, 0.5, 0]), [1, 0, 0],
                    [0, 1, 0])


# ---------------------------------------------------------------------------------------------- subproblem 3
@FEWER
@given(shape=batch_shapes, data=st.data())
def test_subproblem3_recovers_the_rotation(shape, data):
    w, r = data.draw(unit_vectors(shape)), data.draw(vectors(shape))
    p, q = data.draw(vectors(shape)), data.draw(vectors(shape))
    theta = data.draw(angles(shape))
    xi = revolute(w, r)
    delta = np.linalg.norm(q - apply(motion(xi, theta), p), axis=-1)
    s = subproblem3(xi, p, q, delta)
    assert s.theta.shape == shape + (2,) and s.valid.shape == shape + (2,)
    assert np.all(s.valid)
    reached = np.linalg.norm(q[..., None, :] - apply(motion(xi[..., None, :], s.theta), p[..., None, :]), axis=-1)
    scale = np.maximum(1.0, np.maximum(np.linalg.norm(p - r, axis=-1), np.linalg.norm(q - r, axis=-1)))
    bound = np.broadcast_to(1e-8 * scale[..., None], shape + (2,))
    np.testing.assert_array_less(np.abs(reached - delta[..., None]), bound)
    clear = (distance_to_axis(w, r, p) > 1e-2) & (distance_to_axis(w, r, q) > 1e-2)
    assert np.all(np.any(same_angle(s.theta, theta[..., None], 1e-5), axis=-1)[clear])


def test_subproblem3_counts_its_solutions():
    xi = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    p, q = np.array([1.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0])
    s = subproblem3(xi, p, q, [1.0, 2.0, 3.0, 0.5, 3.5])
    np.testing.assert_allclose(s.theta[0], [0.0, 0.0], atol=1e-7)  # the nearest point: one solution
    np.testing.assert_allclose(s.theta[1], [np.arccos(0.25), -np.arccos(0.25)], atol=1e-15)  # two
    np.testing.assert_allclose(np.abs(s.theta[2]), [np.pi, np.pi], atol=1e-7)  # the farthest: one
    np.testing.assert_array_equal(s.valid, [[True, True]] * 3 + [[False, False]] * 2)  # too near; too far


def test_subproblem3_with_height_and_on_the_axis():
    xi = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    s = subproblem3(xi, [1.0, 0.0, 0.0], [1.0, 0.0, 3.0], [2.0, 3.0])  # the height alone is 3
    np.testing.assert_array_equal(s.valid, [[False, False], [True, True]])
    s = subproblem3(xi, [0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.5])  # p on the axis: every angle or none
    np.testing.assert_array_equal(s.valid, [[True, True], [False, False]])


# ---------------------------------------------------------------------------------------------- the elbow (MLS 3.3.2)
def test_elbow_closed_form_ik_gives_eight_solutions_that_reach_the_target():
    rng = np.random.default_rng(7)
    q = rng.uniform(-np.pi, np.pi, (200, 6))
    g = textbook.elbow_fk(q)
    sol, valid = textbook.elbow_ik(g)
    assert sol.shape == (200, 8, 6) and valid.shape == (200, 8)
    assert valid.all()
    # to 1e-10: near the shoulder singularity (the wrist centre over axis 1) theta1 is ill-conditioned
    np.testing.assert_allclose(textbook.elbow_fk(sol), np.broadcast_to(g[:, None], sol.shape[:2] + (4, 4)),
                               rtol=0, atol=1e-10)
    # The configuration that made the target is one of the eight (wrist away from its singularity t5 = 0).
    found = np.all(same_angle(sol, q[:, None, :], 1e-8), axis=-1).any(axis=-1)
    regular = np.abs(np.sin(q[:, 4])) > 1e-3
    assert found[regular].all()
    # The eight are distinct (elbow up/down, shoulder left/right, wrist flipped).
    for k in np.flatnonzero(regular)[:20]:
        assert len({tuple(np.round(wrap_angle(s), 6)) for s in sol[k]}) == 8


def test_elbow_closed_form_ik_knows_an_unreachable_target():
    g = textbook.pose(np.eye(3), [0.0, 0.9, 0.4])  # the wrist centre 0.9 m from the shoulder: l1 + l2 = 0.8
    _, valid = textbook.elbow_ik(g)
    assert not valid.any()


# ---------------------------------------------------------------------------------------------- subproblem 4
@FEWER
@given(shape=batch_shapes, data=st.data())
def test_subproblem4_recovers_the_rotation(shape, data):
    w, r, p = data.draw(unit_vectors(shape)), data.draw(vectors(shape)), data.draw(vectors(shape))
    h = data.draw(unit_vectors(shape))
    theta = data.draw(angles(shape))
    xi = revolute(w, r)
    d = np.sum(h * apply(motion(xi, theta), p), axis=-1)  # the plane through the turned point
    s = subproblem4(xi, h, p, d)
    assert s.theta.shape == shape + (2,) and s.valid.shape == shape + (2,)
    assert np.all(s.valid)
    assert np.all((s.theta > -np.pi) & (s.theta <= np.pi))
    heights = np.sum(h[..., None, :] * apply(motion(xi[..., None, :], s.theta), p[..., None, :]), axis=-1)
    scale = np.maximum(1.0, np.linalg.norm(p - r, axis=-1))[..., None]
    np.testing.assert_array_less(np.abs(heights - d[..., None]), 1e-8 * np.broadcast_to(scale, shape + (2,)))
    # the circle crosses the plane (not tangent, not parallel): the truth is one of the two
    radius = distance_to_axis(w, r, p)
    tilt = np.linalg.norm(np.cross(w, h), axis=-1)
    clear = (radius > 1e-2) & (tilt > 1e-2)
    assert np.all(np.any(same_angle(s.theta, theta[..., None], 1e-5), axis=-1)[clear])


def test_subproblem4_counts_its_solutions_and_gives_the_nearest_where_none():
    xi = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    s = subproblem4(xi, [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0, 1.5, -2.0])
    np.testing.assert_allclose(np.sort(s.theta[0]), [np.pi / 6, 5 * np.pi / 6], atol=1e-15)  # two
    np.testing.assert_allclose(s.theta[1], [np.pi / 2, np.pi / 2], atol=1e-7)  # tangent: one
    np.testing.assert_allclose(s.theta[2], [np.pi / 2, np.pi / 2], atol=1e-15)  # beyond: nearest, y = 1
    np.testing.assert_allclose(s.theta[3], [-np.pi / 2, -np.pi / 2], atol=1e-15)  # below: nearest, y = -1
    np.testing.assert_array_equal(s.valid, [[True, True], [True, True], [False, False], [False, False]])


def test_subproblem4_parallel_circle_and_refusals():
    xi = revolute(np.array([0.0, 0.0, 1.0]), np.zeros(3))
    s = subproblem4(xi, [0.0, 0.0, 1.0], [1.0, 0.0, 2.0], [2.0, 3.0])  # the circle lies in z = 2
    np.testing.assert_array_equal(s.theta, [[0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(s.valid, [[True, True], [False, False]])
    with pytest.raises(ScrewError, match="h must be a unit"):
        subproblem4(xi, [0.0, 0.0, 2.0], [1.0, 0.0, 0.0], 0.0)
    with pytest.raises(ScrewError, match="d contains nan"):
        subproblem4(xi, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], np.nan)


def test_wrap_angle_just_above_pi_is_pi_not_minus_pi():
    t = np.nextafter(np.pi, 4.0)
    assert wrap_angle(t) == np.pi

"""quaternion: MLS's product and rotation Q X Q* (sec. 2.2.3), against matrices and scipy (which stores x, y, z, w)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import SETTINGS, angles, batch_shapes, rotations, unit_vectors, vectors

from screwcli import ScrewError, quaternion, so3

ONE, I, J, K = np.eye(4)


def to_scipy(Q: np.ndarray) -> Rotation:
    """scipy Rotation from (w, x, y, z) quaternions: scipy is scalar-last."""
    return Rotation.from_quat(Q.reshape(-1, 4)[:, [1, 2, 3, 0]])


def from_scipy(r: Rotation, shape) -> np.ndarray:
    return r.as_quat()[:, [3, 0, 1, 2]].reshape(tuple(shape) + (4,))


def same_rotation(Q: np.ndarray, P: np.ndarray, atol: float) -> None:
    """Q = ±P, batchwise."""
    err = np.minimum(np.abs(Q - P).max(axis=-1), np.abs(Q + P).max(axis=-1))
    assert np.all(err <= atol), err.max()


@st.composite
def unit_quaternions(draw, shape):
    w = draw(unit_vectors(shape))
    t = draw(angles(shape))
    return from_scipy(Rotation.from_rotvec((w * t[..., None]).reshape(-1, 3)), shape)


# --- the product ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("a", "b", "ab"),
    [(I, I, -ONE), (J, J, -ONE), (K, K, -ONE), (I, J, K), (J, I, -K), (J, K, I), (K, J, -I), (K, I, J), (I, K, -J)],
)
def test_product_follows_hamiltons_table(a, b, ab):
    """i i = j j = k k = -1, i j = -j i = k, j k = -k j = i, k i = -i k = j (MLS sec. 2.2.3)."""
    np.testing.assert_array_equal(quaternion.multiply(a, b), ab)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_product_composes_like_matrices(shape, data):
    Q, P = data.draw(unit_quaternions(shape)), data.draw(unit_quaternions(shape))
    QP = quaternion.multiply(Q, P)
    assert QP.shape == shape + (4,)
    np.testing.assert_allclose(quaternion.to_matrix(QP), quaternion.to_matrix(Q) @ quaternion.to_matrix(P), atol=1e-14)
    same_rotation(QP, from_scipy(to_scipy(Q) * to_scipy(P), shape), atol=1e-14)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_conjugate_and_norm_follow_the_seed(shape, data):
    """Q* = (q0, -q) and |Q|^2 = Q Q* (a real number), for quaternions of any length."""
    Q = data.draw(vectors(shape, scale=5.0, n=4))
    Qc = quaternion.conjugate(Q)
    np.testing.assert_array_equal(Qc[..., 0], Q[..., 0])
    np.testing.assert_array_equal(Qc[..., 1:], -Q[..., 1:])
    QQc = quaternion.multiply(Q, Qc)
    n = quaternion.norm(Q)
    assert n.shape == shape
    np.testing.assert_allclose(QQc[..., 0], n**2, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(QQc[..., 1:], 0.0, atol=1e-14)


def test_product_is_associative_but_not_commutative():
    rng = np.random.default_rng(3)
    Q, P, S = rng.normal(size=(3, 10, 4))
    np.testing.assert_allclose(
        quaternion.multiply(quaternion.multiply(Q, P), S), quaternion.multiply(Q, quaternion.multiply(P, S)), atol=1e-13
    )
    assert not np.allclose(quaternion.multiply(Q, P), quaternion.multiply(P, Q))


def test_product_broadcasts():
    assert quaternion.multiply(np.ones((3, 1, 4)), np.ones((5, 4))).shape == (3, 5, 4)


# --- matrices and axis-angle ------------------------------------------------------------------------


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_to_matrix_matches_scipy(shape, data):
    Q = data.draw(unit_quaternions(shape))
    R = quaternion.to_matrix(Q)
    assert R.shape == shape + (3, 3)
    np.testing.assert_allclose(R, to_scipy(Q).as_matrix().reshape(shape + (3, 3)), atol=1e-15)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_from_matrix_is_canonical_and_matches_scipy(shape, data):
    R = data.draw(rotations(shape))
    Q = quaternion.from_matrix(R)
    assert Q.shape == shape + (4,)
    assert np.all(Q[..., 0] >= 0.0)
    np.testing.assert_allclose(quaternion.norm(Q), 1.0, atol=1e-15)
    np.testing.assert_allclose(quaternion.to_matrix(Q), R, atol=1e-14)
    same_rotation(Q, from_scipy(Rotation.from_matrix(R.reshape(-1, 3, 3)), shape), atol=1e-14)


@pytest.mark.parametrize(
    "R",
    [
        np.eye(3),
        np.diag([1.0, -1.0, -1.0]),  # half turns: w = 0, and one of x, y, z carries everything
        np.diag([-1.0, 1.0, -1.0]),
        np.diag([-1.0, -1.0, 1.0]),
        2.0 * np.outer([0.6, 0.8, 0.0], [0.6, 0.8, 0.0]) - np.eye(3),
        np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),  # 2 pi / 3 about (1, 1, 1)
    ],
)
def test_from_matrix_special_rotations(R):
    Q = quaternion.from_matrix(R)
    np.testing.assert_allclose(quaternion.to_matrix(Q), R, atol=1e-15)
    assert Q[0] >= 0.0


def test_from_matrix_normalises_a_slightly_non_orthogonal_matrix():
    Q = quaternion.from_matrix(so3.rot_x(0.3) * (1.0 + 1e-9))
    assert quaternion.norm(Q) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(Q, [np.cos(0.15), np.sin(0.15), 0.0, 0.0], atol=1e-9)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_from_axis_angle_is_the_seeds_half_angle_formula(shape, data):
    """Q = (cos(theta/2), omega sin(theta/2)) is the quaternion of e^{hat(omega) theta}."""
    w = data.draw(unit_vectors(shape))
    t = data.draw(angles(shape))
    Q = quaternion.from_axis_angle(w, t)
    np.testing.assert_allclose(quaternion.to_matrix(Q), so3.exp(w, t), atol=1e-14)
    same_rotation(Q, from_scipy(Rotation.from_rotvec((w * t[..., None]).reshape(-1, 3)), shape), atol=1e-15)


def test_from_axis_angle_golden():
    np.testing.assert_allclose(
        quaternion.from_axis_angle([0.0, 0.0, 1.0], np.pi / 2), [np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)], atol=1e-16
    )
    assert quaternion.from_axis_angle([1.0, 0.0, 0.0], 3 * np.pi / 2)[0] < 0.0  # the formula's sign, kept


# --- rotating points ---------------------------------------------------------------------------------


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_rotate_equals_matrix_rotation(shape, data):
    Q = data.draw(unit_quaternions(shape))
    x = data.draw(vectors(shape))
    y = quaternion.rotate(Q, x)
    assert y.shape == shape + (3,)
    np.testing.assert_allclose(y, np.einsum("...ij,...j->...i", quaternion.to_matrix(Q), x), atol=1e-13)
    np.testing.assert_allclose(y, to_scipy(Q).apply(x.reshape(-1, 3)).reshape(shape + (3,)), atol=1e-13)


def test_rotate_golden():
    Q = quaternion.from_axis_angle([0.0, 0.0, 1.0], np.pi / 2)
    np.testing.assert_allclose(quaternion.rotate(Q, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(quaternion.rotate(-Q, [1.0, 2.0, 3.0]), [-2.0, 1.0, 3.0], atol=1e-15)


def test_rotate_broadcasts_points_against_quaternions():
    Q = quaternion.from_axis_angle([0.0, 0.0, 1.0], np.linspace(0, np.pi, 4))  # (4, 4)
    assert quaternion.rotate(Q[:, None], np.zeros((7, 3))).shape == (4, 7, 3)


# --- error paths ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: quaternion.multiply([1.0, 0.0, 0.0], ONE), r"Q must have shape \(\.\.\., 4\)"),
        (lambda: quaternion.to_matrix([2.0, 0.0, 0.0, 0.0]), "unit"),
        (lambda: quaternion.to_matrix(np.zeros(4)), "unit"),
        (lambda: quaternion.rotate([0.9, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), "unit"),
        (lambda: quaternion.rotate(ONE, [1.0, 0.0]), r"x must have shape \(\.\.\., 3\)"),
        (lambda: quaternion.from_matrix(np.full((3, 3), np.inf)), "nan or inf"),
        (lambda: quaternion.from_axis_angle([1.0, 1.0, 0.0], 0.1), "unit"),
        (lambda: quaternion.norm("wxyz"), "numeric"),
        (lambda: quaternion.conjugate([np.nan, 0, 0, 0]), "nan"),
    ],
)
def test_bad_input_raises_screw_error(call, message):
    with pytest.raises(ScrewError, match=message):
        call()

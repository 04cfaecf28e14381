"""so3: hat/vee, Rodrigues' exp against scipy's expm, log at and near 0 and pi, group axioms, error paths."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import (
    SETTINGS,
    angles,
    batch_shapes,
    principal_angles,
    rotations,
    unit_vectors,
    vectors,
)

from screwcli import ScrewError, so3

TOL = 1e-12


def expm(A: np.ndarray) -> np.ndarray:
    """scipy's Pade expm, applied over any batch."""
    return scipy.linalg.expm(A.reshape(-1, *A.shape[-2:])).reshape(A.shape)


# --- hat and vee -------------------------------------------------------------------------------------


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_hat_is_the_cross_product_matrix(shape, data):
    w = data.draw(vectors(shape))
    b = data.draw(vectors(shape))
    W = so3.hat(w)
    assert W.shape == shape + (3, 3)
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", W, b), np.cross(w, b), atol=1e-12)
    np.testing.assert_array_equal(W, -np.swapaxes(W, -1, -2))
    np.testing.assert_array_equal(so3.vee(W), w)


def test_hat_matches_the_seed_matrix():
    np.testing.assert_array_equal(so3.hat([1.0, 2.0, 3.0]), [[0, -3, 2], [3, 0, -1], [-2, 1, 0]])


def test_vee_reads_the_skew_part():
    W = so3.hat([1.0, 2.0, 3.0]) + np.diag([5.0, 6.0, 7.0]) + 0.25  # symmetric junk added
    np.testing.assert_allclose(so3.vee(W), [1.0, 2.0, 3.0], atol=1e-15)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_conjugating_a_hat_rotates_its_vector(shape, data):
    """R hat(w) R^T = hat(R w) (MLS sec. 2.2.2)."""
    R = data.draw(rotations(shape))
    w = data.draw(vectors(shape))
    lhs = R @ so3.hat(w) @ np.swapaxes(R, -1, -2)
    rhs = so3.hat(np.einsum("...ij,...j->...i", R, w))
    np.testing.assert_allclose(lhs, rhs, atol=1e-12)


# --- exp ---------------------------------------------------------------------------------------------


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_exp_matches_expm_of_the_hat_matrix(shape, data):
    w = data.draw(unit_vectors(shape))
    t = data.draw(angles(shape))
    R = so3.exp(w, t)
    assert R.shape == shape + (3, 3)
    np.testing.assert_allclose(R, expm(so3.hat(w) * t[..., None, None]), atol=TOL)
    assert np.all(so3.is_rotation(R, tol=1e-13))


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_exp_matches_scipy_rotvec(shape, data):
    w = data.draw(unit_vectors(shape))
    t = data.draw(angles(shape))
    ref = Rotation.from_rotvec((w * t[..., None]).reshape(-1, 3)).as_matrix().reshape(shape + (3, 3))
    np.testing.assert_allclose(so3.exp(w, t), ref, atol=TOL)


def test_exp_keeps_relative_precision_for_tiny_angles():
    R = so3.exp([0.0, 0.0, 1.0], 1e-20)
    assert R[1, 0] == 1e-20 and R[0, 1] == -1e-20


def test_exp_broadcasts_theta_with_the_batch():
    w = np.array([[[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]]])  # (2, 1, 3)
    t = np.linspace(0.0, 1.0, 5)  # (5,)
    R = so3.exp(w, t)
    assert R.shape == (2, 5, 3, 3)
    np.testing.assert_allclose(R[1, 3], so3.rot_y(t[3]), atol=1e-15)


@pytest.mark.parametrize(
    ("fn", "axis", "expected"),
    [
        (so3.rot_x, [1, 0, 0], [[1, 0, 0], [0, 0.5, -np.sqrt(3) / 2], [0, np.sqrt(3) / 2, 0.5]]),
        (so3.rot_y, [0, 1, 0], [[0.5, 0, np.sqrt(3) / 2], [0, 1, 0], [-np.sqrt(3) / 2, 0, 0.5]]),
        (so3.rot_z, [0, 0, 1], [[0.5, -np.sqrt(3) / 2, 0], [np.sqrt(3) / 2, 0.5, 0], [0, 0, 1]]),
    ],
)
def test_elementary_rotations_match_the_seed(fn, axis, expected):
    """R_x(a) = e^{hat(x) a} etc., checked against MLS's matrices written out at a = pi/3."""
    np.testing.assert_allclose(fn(np.pi / 3), expected, atol=1e-15)
    np.testing.assert_allclose(so3.exp(axis, np.pi / 3), expected, atol=1e-15)


def test_elementary_rotations_are_batched():
    a = np.zeros((3, 1, 2, 1))
    for fn in (so3.rot_x, so3.rot_y, so3.rot_z):
        np.testing.assert_array_equal(fn(a), np.broadcast_to(np.eye(3), (3, 1, 2, 1, 3, 3)))


# --- group axioms --------------------------------------------------------------------------------------


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_so3_group_axioms(shape, data):
    R1, R2, R3 = (data.draw(rotations(shape)) for _ in range(3))
    I3 = np.eye(3)
    # Closure.
    assert np.all(so3.is_rotation(R1 @ R2, tol=1e-12))
    # Identity.
    np.testing.assert_allclose(R1 @ I3, R1, atol=0)
    np.testing.assert_allclose(I3 @ R1, R1, atol=0)
    # Inverse, and it is unique: the general matrix inverse is the transpose.
    Rt = np.swapaxes(R1, -1, -2)
    np.testing.assert_allclose(R1 @ Rt, np.broadcast_to(I3, R1.shape), atol=1e-12)
    np.testing.assert_allclose(Rt @ R1, np.broadcast_to(I3, R1.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.inv(R1), Rt, atol=1e-12)
    # Associativity.
    np.testing.assert_allclose((R1 @ R2) @ R3, R1 @ (R2 @ R3), atol=1e-12)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_exp_is_a_one_parameter_subgroup(shape, data):
    """e^{hat(w) s} e^{hat(w) t} = e^{hat(w) (s + t)}."""
    w = data.draw(unit_vectors(shape))
    s, t = data.draw(angles(shape)), data.draw(angles(shape))
    np.testing.assert_allclose(so3.exp(w, s) @ so3.exp(w, t), so3.exp(w, s + t), atol=1e-12)


# --- log -----------------------------------------------------------------------------------------------


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_exp_of_log_is_the_rotation(shape, data):
    R = data.draw(rotations(shape))
    w, t = so3.log(R)
    assert w.shape == shape + (3,) and t.shape == shape
    assert np.all((t >= 0.0) & (t <= np.pi))
    np.testing.assert_allclose(np.linalg.norm(w, axis=-1), 1.0, atol=1e-14)
    np.testing.assert_allclose(so3.exp(w, t), R, atol=TOL)
    # The angle agrees with scipy's rotation vector, whose norm is also in [0, pi].
    ref = np.linalg.norm(Rotation.from_matrix(R.reshape(-1, 3, 3)).as_rotvec(), axis=-1).reshape(shape)
    np.testing.assert_allclose(t, ref, atol=1e-12)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_log_of_exp_recovers_axis_and_angle(shape, data):
    """For theta in [0, pi], log(exp(w, theta)) = (w, theta): exactly near 0, and near pi up to the sign."""
    w0 = data.draw(unit_vectors(shape))
    t0 = data.draw(principal_angles(shape))
    w, t = so3.log(so3.exp(w0, t0))
    np.testing.assert_allclose(t, t0, atol=1e-12)
    # Rotation vectors agree everywhere below pi (at 0 both are 0, whatever the axis).
    below_pi = (np.pi - t0) > 1e-12
    np.testing.assert_allclose(
        np.where(below_pi[..., None], w * t[..., None], 0.0),
        np.where(below_pi[..., None], w0 * t0[..., None], 0.0),
        atol=1e-12,
    )
    # The axis itself is recovered wherever it is defined, to full precision, even 1e-9 from 0 or pi.
    defined = t0 > 0.0
    sign = np.where(below_pi, 1.0, np.sign(np.sum(w * w0, axis=-1)))[..., None]
    np.testing.assert_allclose(np.where(defined[..., None], sign * w, w0), w0, atol=1e-12)


@pytest.mark.parametrize(
    "axis",
    [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, -1, 1], [1, 1, 1], [-3, 2, 6], [1e-3, 0, 1]],
)
def test_log_at_exactly_pi_finds_the_axis(axis):
    w0 = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    R = 2.0 * np.outer(w0, w0) - np.eye(3)  # the rotation by pi about w0, written out
    w, t = so3.log(R)
    assert t == pytest.approx(np.pi, abs=1e-15)
    assert min(np.abs(w - w0).max(), np.abs(w + w0).max()) < 1e-15


@pytest.mark.parametrize("delta", [1e-6, 1e-9, 1e-12])
def test_log_just_below_pi_keeps_the_sign(delta):
    w0 = np.array([2.0, -3.0, 6.0]) / 7.0
    w, t = so3.log(so3.exp(w0, np.pi - delta))
    assert t == pytest.approx(np.pi - delta, abs=1e-15)
    np.testing.assert_allclose(w, w0, atol=1e-14)


def test_log_of_identity_is_angle_zero_about_z():
    w, t = so3.log(np.eye(3))
    assert t == 0.0
    np.testing.assert_array_equal(w, [0.0, 0.0, 1.0])


def test_log_of_a_tiny_rotation_is_exact():
    w0 = np.array([2.0, 3.0, 6.0]) / 7.0
    w, t = so3.log(so3.exp(w0, 1e-15))
    assert t == pytest.approx(1e-15, rel=1e-12)
    np.testing.assert_allclose(w, w0, atol=1e-12)


# --- is_rotation -------------------------------------------------------------------------------------


def test_is_rotation_rejects_reflections_scalings_and_non_finite():
    R = np.stack(
        [
            so3.rot_z(0.3),
            np.diag([1.0, 1.0, -1.0]),  # orthogonal but a reflection
            1.001 * np.eye(3),
            np.full((3, 3), np.nan),
            so3.rot_x(1.0) + 1e-7,  # not orthogonal within 1e-9
        ]
    )
    np.testing.assert_array_equal(so3.is_rotation(R), [True, False, False, False, False])
    assert so3.is_rotation(so3.rot_x(1.0) + 1e-7, tol=1e-6)
    assert so3.is_rotation(np.eye(3)).shape == ()


# --- error paths -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: so3.hat([1.0, 2.0]), r"\(\.\.\., 3\)"),
        (lambda: so3.vee(np.eye(4)), r"\(\.\.\., 3, 3\)"),
        (lambda: so3.exp([1.0, 1.0, 0.0], 0.5), "unit"),
        (lambda: so3.exp([0.0, 0.0, 0.0], 0.5), "unit"),
        (lambda: so3.exp([0.0, 0.0, 1.0], np.nan), "nan"),
        (lambda: so3.exp([0.0, np.inf, 1.0], 1.0), "nan or inf"),
        (lambda: so3.exp("abc", 1.0), "numeric"),
        (lambda: so3.log(np.ones((3, 4))), r"\(\.\.\., 3, 3\)"),
        (lambda: so3.log(np.full((3, 3), np.nan)), "nan"),
        (lambda: so3.rot_x("x"), "numeric"),
        (lambda: so3.is_rotation(np.eye(2)), r"\(\.\.\., 3, 3\)"),
    ],
)
def test_bad_input_raises_screw_error(call, message):
    with pytest.raises(ScrewError, match=message):
        call()

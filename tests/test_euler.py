"""euler: all 12 intrinsic sequences against scipy (upper case = intrinsic), round trips, gimbal lock."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import SETTINGS, angles, batch_shapes, rotations

from screwcli import ScrewError, euler, so3

SEQS = euler.SEQUENCES
PROPER = [s for s in SEQS if s[0] == s[2]]
TAIT_BRYAN = [s for s in SEQS if s[0] != s[2]]


def scipy_matrix(angles: np.ndarray, seq: str) -> np.ndarray:
    return Rotation.from_euler(seq.upper(), angles.reshape(-1, 3)).as_matrix().reshape(angles.shape[:-1] + (3, 3))


def test_there_are_twelve_distinct_sequences():
    assert len(SEQS) == len(set(SEQS)) == 12
    assert len(PROPER) == len(TAIT_BRYAN) == 6


@pytest.mark.parametrize("seq", SEQS)
@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_to_matrix_matches_scipy_intrinsic(seq, shape, data):
    a = np.stack([data.draw(angles(shape)) for _ in range(3)], axis=-1)
    R = euler.to_matrix(a, seq)
    assert R.shape == shape + (3, 3)
    np.testing.assert_allclose(R, scipy_matrix(a, seq), atol=1e-14)


def test_zyz_is_the_seed_product():
    """R_ab = R_z(alpha) R_y(beta) R_z(gamma), with MLS's elementary matrices written out."""
    a, b, c = 0.3, -1.2, 2.5

    def Rz(t):
        return np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])

    def Ry(t):
        return np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])

    np.testing.assert_allclose(euler.to_matrix([a, b, c]), Rz(a) @ Ry(b) @ Rz(c), atol=1e-15)
    np.testing.assert_allclose(euler.to_matrix([a, b, c], "xyz"), so3.rot_x(a) @ so3.rot_y(b) @ so3.rot_z(c))


@pytest.mark.parametrize("seq", SEQS)
@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_from_matrix_round_trips_every_rotation(seq, shape, data):
    R = data.draw(rotations(shape))
    a = euler.from_matrix(R, seq)
    assert a.shape == shape + (3,)
    np.testing.assert_allclose(euler.to_matrix(a, seq), R, atol=1e-12)
    assert np.all(np.abs(a[..., [0, 2]]) <= np.pi)
    if seq in PROPER:
        assert np.all((a[..., 1] >= 0.0) & (a[..., 1] <= np.pi))
    else:
        assert np.all(np.abs(a[..., 1]) <= np.pi / 2)


@pytest.mark.parametrize("seq", SEQS)
def test_from_matrix_matches_scipy_away_from_gimbal_lock(seq):
    rng = np.random.default_rng(7)
    a = rng.uniform(-np.pi, np.pi, size=(500, 3))
    if seq in PROPER:
        a[:, 1] = rng.uniform(0.05, np.pi - 0.05, 500)
    else:
        a[:, 1] = rng.uniform(-np.pi / 2 + 0.05, np.pi / 2 - 0.05, 500)
    R = euler.to_matrix(a, seq)
    got = euler.from_matrix(R, seq)
    np.testing.assert_allclose(got, a, atol=1e-12)  # unique in the principal ranges
    np.testing.assert_allclose(got, Rotation.from_matrix(R).as_euler(seq.upper()), atol=1e-12)


def _lock_angles(seq: str) -> list[float]:
    return [0.0, np.pi] if seq in PROPER else [np.pi / 2, -np.pi / 2]


def _principal_middle(seq: str, lock: float, offset: float) -> float:
    """The middle angle in range for ``lock + offset``: past the lock it reflects back."""
    if seq in PROPER:
        return abs(offset) if lock == 0.0 else np.pi - abs(offset)
    return np.sign(lock) * (np.pi / 2 - abs(offset))


@pytest.mark.parametrize("seq", SEQS)
@pytest.mark.parametrize("offset", [0.0, 1e-9, -1e-9, 1e-12, -1e-12])
def test_gimbal_lock_and_its_neighbourhood_round_trip(seq, offset):
    """At and within 1e-9 of gimbal lock, the answer is valid; exactly there, the third angle is 0."""
    rng = np.random.default_rng(11)
    outer = rng.uniform(-np.pi, np.pi, size=(200, 2))
    for lock in _lock_angles(seq):
        a = np.stack([outer[:, 0], np.full(200, lock + offset), outer[:, 1]], axis=-1)
        R = euler.to_matrix(a, seq)
        got = euler.from_matrix(R, seq)
        np.testing.assert_allclose(euler.to_matrix(got, seq), R, atol=1e-12)
        np.testing.assert_allclose(got[:, 1], _principal_middle(seq, lock, offset), atol=1e-12)
        if offset == 0.0:
            np.testing.assert_array_equal(got[:, 2], 0.0)


@pytest.mark.parametrize("seq", SEQS)
def test_exact_gimbal_lock_written_by_hand(seq):
    """Matrices at lock built without trigonometric rounding: R_i(a) M with M the middle rotation at lock."""
    i, j, _ = ("xyz".index(c) for c in seq)
    first = [so3.rot_x, so3.rot_y, so3.rot_z][i](0.7)
    e_j = np.eye(3)[j]
    W = so3.hat(e_j)
    if seq in PROPER:
        mids = [np.eye(3), 2.0 * np.outer(e_j, e_j) - np.eye(3)]  # R_j(0), R_j(pi)
    else:
        quarter = np.eye(3) + W + W @ W  # Rodrigues at pi/2, in integers
        mids = [quarter, quarter.T]  # R_j(pi/2), R_j(-pi/2)
    for mid in mids:
        R = first @ mid
        got = euler.from_matrix(R, seq)
        assert got[2] == 0.0
        np.testing.assert_allclose(euler.to_matrix(got, seq), R, atol=1e-15)


def test_rpy_is_urdf_roll_pitch_yaw():
    """URDF rpy: R = R_z(yaw) R_y(pitch) R_x(roll), scipy's extrinsic 'xyz'."""
    rpy = np.array([[0.1, -0.4, 2.0], [np.pi, 0.3, -1.0]])
    R = euler.rpy_to_matrix(rpy)
    np.testing.assert_allclose(R, Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-15)
    np.testing.assert_allclose(R[0], so3.rot_z(2.0) @ so3.rot_y(-0.4) @ so3.rot_x(0.1), atol=1e-15)
    back = euler.matrix_to_rpy(R)
    np.testing.assert_allclose(euler.rpy_to_matrix(back), R, atol=1e-14)
    np.testing.assert_allclose(back[0], rpy[0], atol=1e-14)
    # At pitch pi/2, R_y(pi/2) R_x(r) = R_z(-r) R_y(pi/2): only yaw - roll is defined, and roll is set to 0.
    locked = euler.matrix_to_rpy(euler.rpy_to_matrix([0.4, np.pi / 2, 0.1]))
    np.testing.assert_allclose(locked, [0.0, np.pi / 2, 0.1 - 0.4], atol=1e-15)


def test_sequence_names_are_case_insensitive_and_always_intrinsic():
    R = so3.rot_z(0.2) @ so3.rot_y(0.3) @ so3.rot_x(0.4)
    np.testing.assert_allclose(euler.from_matrix(R, "ZYX"), euler.from_matrix(R, "zyx"))
    np.testing.assert_allclose(euler.from_matrix(R, "zyx"), [0.2, 0.3, 0.4], atol=1e-15)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: euler.to_matrix([0.0, 0.0, 0.0], "xxy"), "unknown Euler sequence 'xxy'"),
        (lambda: euler.from_matrix(np.eye(3), "zy"), "expected one of"),
        (lambda: euler.from_matrix(np.eye(3), None), "unknown Euler sequence"),
        (lambda: euler.to_matrix([0.0, 0.0], "zyz"), r"\(\.\.\., 3\)"),
        (lambda: euler.to_matrix([0.0, np.nan, 0.0]), "nan"),
        (lambda: euler.from_matrix(np.eye(4)), r"\(\.\.\., 3, 3\)"),
        (lambda: euler.rpy_to_matrix("abc"), "numeric"),
    ],
)
def test_bad_input_raises_screw_error(call, message):
    with pytest.raises(ScrewError, match=message):
        call()

"""screws: twist <-> screw (MLS sec. 2.3.3's formulas, hand examples, round trips), screw motions, error paths."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import SETTINGS, angles, batch_shapes, batched, twists, unit_vectors, vectors

from screwcli import ScrewError, screws, se3

X, Y, Z = np.eye(3)


# --- twist to screw --------------------------------------------------------------------------------


def test_revolute_twist_has_pitch_zero_and_its_axis():
    """Revolute about z through (1, 0, 0): xi = (-omega x q, omega) = (0, -1, 0, 0, 0, 1)."""
    h, q, w, M = screws.twist_to_screw([0.0, -1.0, 0.0, 0.0, 0.0, 1.0])
    assert h == 0.0 and M == 1.0
    np.testing.assert_array_equal(q, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(w, Z)


def test_general_twist_worked_by_hand():
    """xi = (1, 0, 3, 0, 0, 2): h = w.v/|w|^2 = 6/4, q = w x v/|w|^2 = (0, 2, 0)/4, direction z, M = 2."""
    s = screws.twist_to_screw([1.0, 0.0, 3.0, 0.0, 0.0, 2.0])
    assert s.pitch == 1.5 and s.magnitude == 2.0
    np.testing.assert_array_equal(s.point, [0.0, 0.5, 0.0])
    np.testing.assert_array_equal(s.direction, Z)
    np.testing.assert_array_equal(screws.screw_to_twist(*s), [1.0, 0.0, 3.0, 0.0, 0.0, 2.0])


def test_pure_translation_has_infinite_pitch():
    h, q, w, M = screws.twist_to_screw([0.0, 0.0, -2.0, 0.0, 0.0, 0.0])
    assert h == np.inf and M == 2.0
    np.testing.assert_array_equal(q, 0.0)
    np.testing.assert_array_equal(w, -Z)
    np.testing.assert_array_equal(screws.screw_to_twist(h, q, w, M), [0.0, 0.0, -2.0, 0.0, 0.0, 0.0])


def test_zero_twist_has_the_documented_screw_and_maps_back_to_zero():
    s = screws.twist_to_screw(np.zeros((2, 6)))
    np.testing.assert_array_equal(s.pitch, 0.0)
    np.testing.assert_array_equal(s.point, 0.0)
    np.testing.assert_array_equal(s.direction, [Z, Z])
    np.testing.assert_array_equal(s.magnitude, 0.0)
    np.testing.assert_array_equal(screws.screw_to_twist(*s), np.zeros((2, 6)))


def test_screw_is_an_immutable_named_tuple():
    s = screws.twist_to_screw([0.0, -1.0, 0.0, 0.0, 0.0, 1.0])
    assert isinstance(s, tuple) and s._fields == ("pitch", "point", "direction", "magnitude")
    with pytest.raises(AttributeError):
        s.pitch = 2.0


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_twist_to_screw_follows_the_seed_and_round_trips(shape, data):
    xi = data.draw(twists(shape))
    h, q, w, M = screws.twist_to_screw(xi)
    assert h.shape == M.shape == shape and q.shape == w.shape == shape + (3,)
    v, om = xi[..., :3], xi[..., 3:]
    rot = np.linalg.norm(om, axis=-1) > 0
    np.testing.assert_allclose(np.linalg.norm(w, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(M, np.where(rot, np.linalg.norm(om, axis=-1), np.linalg.norm(v, axis=-1)))
    assert np.all(np.isinf(h) == ~rot)
    # The point is on the axis and closest to the origin: perpendicular to the direction.
    np.testing.assert_allclose(np.sum(q * w, axis=-1), 0.0, atol=1e-12)
    # Geometry, independently: points of the axis move along it with speed h |omega| (zero for revolute).
    on_axis_velocity = np.cross(om, q) + v  # hat(xi) applied to the point q
    expected = np.where(rot[..., None], (np.where(rot, h, 0.0) * M)[..., None] * w, v)
    np.testing.assert_allclose(on_axis_velocity, expected, atol=1e-11)
    np.testing.assert_allclose(screws.screw_to_twist(h, q, w, M), xi, atol=1e-12)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_screw_to_twist_then_back(shape, data):
    q0 = data.draw(vectors(shape, scale=5.0))
    w0 = data.draw(unit_vectors(shape))
    h0 = data.draw(batched(st.one_of(st.floats(-3.0, 3.0), st.just(np.inf)), shape))
    M0 = data.draw(batched(st.floats(0.1, 5.0), shape))
    h, q, w, M = screws.twist_to_screw(screws.screw_to_twist(h0, q0, w0, M0))
    np.testing.assert_allclose(np.where(np.isinf(h0), 0.0, h), np.where(np.isinf(h0), 0.0, h0), atol=1e-12)
    assert np.all(np.isinf(h) == np.isinf(h0))
    np.testing.assert_allclose(w, w0, atol=1e-14)
    np.testing.assert_allclose(M, M0, rtol=1e-14)
    # The point comes back as the foot of the perpendicular from the origin, q0 - (q0 . w0) w0.
    foot = q0 - np.sum(q0 * w0, axis=-1, keepdims=True) * w0
    np.testing.assert_allclose(q, np.where(np.isinf(h0)[..., None], 0.0, foot), atol=1e-12)


# --- screw motion --------------------------------------------------------------------------------------


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_screw_motion_is_rotate_about_the_axis_then_slide_along_it(shape, data):
    """x -> q + R (x - q) + h theta omega, with R from scipy: MLS's definition of a screw motion (sec. 2.3.3)."""
    q = data.draw(vectors(shape, scale=5.0))
    w = data.draw(unit_vectors(shape))
    h = data.draw(batched(st.floats(-3.0, 3.0), shape))
    t = data.draw(angles(shape))
    x = data.draw(vectors(shape))
    g = screws.screw_motion(h, q, w, t)
    assert g.shape == shape + (4, 4)
    R = Rotation.from_rotvec((w * t[..., None]).reshape(-1, 3)).as_matrix().reshape(shape + (3, 3))
    expected = q + np.einsum("...ij,...j->...i", R, x - q) + (h * t)[..., None] * w
    got = np.einsum("...ij,...j->...i", g[..., :3, :3], x) + g[..., :3, 3]
    np.testing.assert_allclose(got, expected, atol=1e-12 * (1 + np.abs(expected).max()))
    np.testing.assert_array_equal(g[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], shape + (4,)))


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_screw_motion_equals_the_exponential_of_its_twist(shape, data):
    """g = e^{hat(xi) theta} with xi = (-omega x q + h omega, omega), or (omega, 0) for h = inf (MLS sec. 2.3.3)."""
    q = data.draw(vectors(shape, scale=5.0))
    w = data.draw(unit_vectors(shape))
    h = data.draw(batched(st.one_of(st.floats(-3.0, 3.0), st.just(np.inf)), shape))
    t = data.draw(angles(shape))
    xi = screws.screw_to_twist(h, q, w, 1.0)
    np.testing.assert_allclose(screws.screw_motion(h, q, w, t), se3.exp(xi, t), atol=1e-11)


def test_infinite_pitch_is_a_translation_by_theta():
    g = screws.screw_motion(np.inf, [5.0, 5.0, 5.0], Y, 2.0)
    expected = np.eye(4)
    expected[:3, 3] = [0.0, 2.0, 0.0]
    np.testing.assert_array_equal(g, expected)


def test_half_turn_screw_golden():
    """Half turn about z through (1, 0, 0), pitch 0.5: R = diag(-1, -1, 1), p = (I - R) q + h pi z."""
    g = screws.screw_motion(0.5, X, Z, np.pi)
    np.testing.assert_allclose(g[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-15)
    np.testing.assert_allclose(g[:3, 3], [2.0, 0.0, 0.5 * np.pi], atol=1e-15)


# --- error paths ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: screws.twist_to_screw(np.zeros(3)), r"\(\.\.\., 6\)"),
        (lambda: screws.twist_to_screw([np.nan] * 6), "nan"),
        (lambda: screws.screw_to_twist(np.nan, X, Z, 1.0), "pitch contains nan"),
        (lambda: screws.screw_to_twist(0.0, X, [0.0, 0.0, 2.0], 1.0), "direction must be a unit vector"),
        (lambda: screws.screw_to_twist(0.0, [1.0, 0.0], Z, 1.0), r"point must have shape \(\.\.\., 3\)"),
        (lambda: screws.screw_to_twist(0.0, X, Z, np.inf), "magnitude contains nan or inf"),
        (lambda: screws.screw_motion("h", X, Z, 1.0), "numeric"),
        (lambda: screws.screw_motion(0.0, X, Z, np.nan), "theta contains nan"),
        (lambda: screws.screw_motion(0.0, [np.inf, 0.0, 0.0], Z, 1.0), "point contains nan or inf"),
    ],
)
def test_bad_input_raises_screw_error(call, message):
    with pytest.raises(ScrewError, match=message):
        call()

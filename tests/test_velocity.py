"""velocity: spatial and body velocities against finite differences of known motions; wrenches and power."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import SETTINGS, batch_shapes, batched, rigid_motions, rotations, unit_twists, unit_vectors, vectors

from screwcli import ScrewError, se3, so3, velocity

H = 1e-6  # central-difference step


def mv(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.einsum("...ij,...j->...i", A, x)


def two_joint_motion(xi1, xi2, g0, a, b):
    """g(t) = e^{hat(xi1) a t} e^{hat(xi2) b t} g0: a two-joint arm (MLS ch. 3) driven at rates a and b."""

    def g(t):
        return se3.exp(xi1, a * t) @ se3.exp(xi2, b * t) @ g0

    return g


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_velocities_of_a_two_joint_motion_match_finite_differences(shape, data):
    """V^s = xi1 a + Ad_{e^{xi1 a t}} xi2 b (MLS spatial Jacobian), from central differences."""
    xi1, xi2 = data.draw(unit_twists(shape)), data.draw(unit_twists(shape))
    g0 = data.draw(rigid_motions(shape, scale=2.0))
    a, b = (data.draw(batched(st.floats(-2.0, 2.0), shape)) for _ in range(2))
    t = data.draw(batched(st.floats(-3.0, 3.0), shape))
    g = two_joint_motion(xi1, xi2, g0, a, b)
    gt = g(t)
    g_dot = (g(t + H) - g(t - H)) / (2 * H)
    Vs = a[..., None] * xi1 + b[..., None] * mv(se3.adjoint(se3.exp(xi1, a * t)), xi2)
    scale = 1.0 + np.abs(gt).max()
    np.testing.assert_allclose(velocity.spatial_velocity(gt, g_dot), Vs, atol=1e-7 * scale**2)
    # V^b = Ad_g^{-1} V^s, with the general matrix inverse of the adjoint.
    Vb = mv(np.linalg.inv(se3.adjoint(gt)), Vs)
    np.testing.assert_allclose(velocity.body_velocity(gt, g_dot), Vb, atol=1e-7 * scale**2)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_point_velocities_match_finite_differences(shape, data):
    """v_qa = omega^s x q_a + v^s and v_qb = omega^b x q_b + v^b for a point fixed in the body (MLS sec. 2.4.2)."""
    xi1, xi2 = data.draw(unit_twists(shape)), data.draw(unit_twists(shape))
    g0 = data.draw(rigid_motions(shape, scale=2.0))
    q_b = data.draw(vectors(shape, scale=2.0))
    g = two_joint_motion(xi1, xi2, g0, 1.0, -0.5)
    t = 0.3
    gt = g(t)
    g_dot = (g(t + H) - g(t - H)) / (2 * H)

    def q_a(s):
        return mv(g(s)[..., :3, :3], q_b) + g(s)[..., :3, 3]

    v_qa = (q_a(t + H) - q_a(t - H)) / (2 * H)
    Vs, Vb = velocity.spatial_velocity(gt, g_dot), velocity.body_velocity(gt, g_dot)
    tol = 1e-7 * (1.0 + np.abs(gt).max()) ** 2
    np.testing.assert_allclose(np.cross(Vs[..., 3:], q_a(t)) + Vs[..., :3], v_qa, atol=tol)
    v_qb = mv(np.swapaxes(gt[..., :3, :3], -1, -2), v_qa)
    np.testing.assert_allclose(np.cross(Vb[..., 3:], q_b) + Vb[..., :3], v_qb, atol=tol)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_velocities_of_a_given_tangent_are_exact(shape, data):
    """g_dot = g hat(V^b) gives back V^b, and V^s = Ad_g V^b; MLS's component formulas agree."""
    g = data.draw(rigid_motions(shape))
    Vb = data.draw(vectors(shape, scale=3.0, n=6))
    g_dot = g @ se3.hat(Vb)
    np.testing.assert_allclose(velocity.body_velocity(g, g_dot), Vb, atol=1e-12)
    Vs = velocity.spatial_velocity(g, g_dot)
    np.testing.assert_allclose(Vs, mv(se3.adjoint(g), Vb), atol=1e-11)
    np.testing.assert_allclose(velocity.body_to_spatial(Vb, g), Vs, atol=1e-11)
    np.testing.assert_allclose(velocity.spatial_to_body(Vs, g), Vb, atol=1e-11)
    # v^s = -R_dot R^T p + p_dot, omega^s = (R_dot R^T)^vee, v^b = R^T p_dot (MLS sec. 2.4.2).
    R, p, R_dot, p_dot = g[..., :3, :3], g[..., :3, 3], g_dot[..., :3, :3], g_dot[..., :3, 3]
    Rt = np.swapaxes(R, -1, -2)
    W = R_dot @ Rt
    np.testing.assert_allclose(Vs[..., :3], -mv(W, p) + p_dot, atol=1e-11)
    np.testing.assert_allclose(Vs[..., 3:], np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], -1), atol=1e-12)
    np.testing.assert_allclose(Vb[..., :3], mv(Rt, p_dot), atol=1e-11)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_body_velocity_is_minus_the_spatial_velocity_of_the_inverse(shape, data):
    """V^b_ab = -V^s_ba, with g_ba = g_ab^{-1} and d/dt g^{-1} = -g^{-1} g_dot g^{-1} (MLS sec. 2.4.2)."""
    g = data.draw(rigid_motions(shape))
    g_dot = g @ se3.hat(data.draw(vectors(shape, scale=3.0, n=6)))
    gi = np.linalg.inv(g)
    np.testing.assert_allclose(
        velocity.body_velocity(g, g_dot), -velocity.spatial_velocity(gi, -gi @ g_dot @ gi), atol=1e-11
    )


def test_velocity_of_a_screw_is_its_twist():
    """V^s = xi theta_dot for g = e^{hat(xi) theta} g(0) (MLS sec. 2.4.3), at theta = 0.7."""
    xi = np.array([0.0, -1.0, 0.5, 0.0, 0.0, 1.0])
    g0 = se3.from_rotation_translation(so3.rot_x(0.4), [1.0, 2.0, 3.0])
    theta, theta_dot = 0.7, 2.0
    g = se3.exp(xi, theta) @ g0
    g_dot = theta_dot * se3.hat(xi) @ g  # d/dt e^{hat(xi) theta} = hat(xi) theta_dot e^{hat(xi) theta}
    np.testing.assert_allclose(velocity.spatial_velocity(g, g_dot), theta_dot * xi, atol=1e-14)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_angular_velocities_match_finite_differences(shape, data):
    """omega^s = (R_dot R^T)^vee = a w1 + b e^{hat(w1) a t} w2 for R = e^{hat(w1) a t} e^{hat(w2) b t} R0."""
    w1, w2 = data.draw(unit_vectors(shape)), data.draw(unit_vectors(shape))
    R0 = data.draw(rotations(shape))
    a, b = (data.draw(batched(st.floats(-2.0, 2.0), shape)) for _ in range(2))

    def R(t):
        return so3.exp(w1, a * t) @ so3.exp(w2, b * t) @ R0

    t = 0.4
    R_dot = (R(t + H) - R(t - H)) / (2 * H)
    ws = a[..., None] * w1 + b[..., None] * mv(so3.exp(w1, a * t), w2)
    np.testing.assert_allclose(velocity.spatial_angular_velocity(R(t), R_dot), ws, atol=1e-8)
    # omega^s = R omega^b (MLS sec. 2.4.1).
    np.testing.assert_allclose(mv(R(t), velocity.body_angular_velocity(R(t), R_dot)), ws, atol=1e-8)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_velocities_of_a_composed_motion(shape, data):
    """V^s_ac = V^s_ab + Ad_{g_ab} V^s_bc and V^b_ac = Ad_{g_bc}^{-1} V^b_ab + V^b_bc (MLS 2.4.4), g_ac = g_ab g_bc.

    The derivative of the product comes from the product rule alone, not from the formulas under test.
    """
    g_ab, g_bc = data.draw(rigid_motions(shape)), data.draw(rigid_motions(shape))
    g_ab_dot = se3.hat(data.draw(vectors(shape, scale=3.0, n=6))) @ g_ab
    g_bc_dot = g_bc @ se3.hat(data.draw(vectors(shape, scale=3.0, n=6)))
    g_ac, g_ac_dot = g_ab @ g_bc, g_ab_dot @ g_bc + g_ab @ g_bc_dot
    scale = (1.0 + np.abs(g_ab).max() + np.abs(g_bc).max()) ** 2
    np.testing.assert_allclose(
        velocity.compose_spatial_velocity(
            velocity.spatial_velocity(g_ab, g_ab_dot), velocity.spatial_velocity(g_bc, g_bc_dot), g_ab
        ),
        velocity.spatial_velocity(g_ac, g_ac_dot),
        atol=1e-11 * scale,
    )
    np.testing.assert_allclose(
        velocity.compose_body_velocity(
            velocity.body_velocity(g_ab, g_ab_dot), velocity.body_velocity(g_bc, g_bc_dot), g_bc
        ),
        velocity.body_velocity(g_ac, g_ac_dot),
        atol=1e-11 * scale,
    )


# --- wrenches ------------------------------------------------------------------------------------------


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_power_is_the_same_in_every_frame_of_the_body(shape, data):
    """V^b_ac . F_c = V^b_ab . F_b for C fixed to B (g_ac = g_ab g_bc), with F_c = Ad_{g_bc}^T F_b."""
    g_ab = data.draw(rigid_motions(shape))
    g_bc = data.draw(rigid_motions(shape))
    g_ab_dot = g_ab @ se3.hat(data.draw(vectors(shape, scale=3.0, n=6)))
    F_b = data.draw(vectors(shape, scale=10.0, n=6))
    F_c = velocity.transform_wrench(F_b, g_bc)
    assert F_c.shape == shape + (6,)
    V_ab = velocity.body_velocity(g_ab, g_ab_dot)
    V_ac = velocity.body_velocity(g_ab @ g_bc, g_ab_dot @ g_bc)  # C is rigidly attached to B
    scale = (1.0 + np.abs(F_b).max()) * (1.0 + np.abs(g_bc).max()) ** 2
    np.testing.assert_allclose(velocity.power(V_ac, F_c), np.sum(V_ab * F_b, -1), atol=1e-10 * scale)
    np.testing.assert_allclose(F_c, mv(np.swapaxes(se3.adjoint(g_bc), -1, -2), F_b), atol=1e-11 * scale)


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_wrench_transforms_compose(shape, data):
    """F_d = Ad_{g_cd}^T Ad_{g_bc}^T F_b = Ad_{g_bc g_cd}^T F_b."""
    g_bc, g_cd = data.draw(rigid_motions(shape)), data.draw(rigid_motions(shape))
    F = data.draw(vectors(shape, n=6))
    np.testing.assert_allclose(
        velocity.transform_wrench(velocity.transform_wrench(F, g_bc), g_cd),
        velocity.transform_wrench(F, g_bc @ g_cd),
        atol=1e-9,
    )


def test_a_force_at_the_end_of_a_lever():
    """1 N along z applied at B; C sits 1 m along x with the same axes: at C it is 1 N and a moment (0, 1, 0).

    The moment about C of a force acting at B is (p_b - p_c) x f = (-x) x z = y.
    """
    g_bc = se3.from_rotation_translation(np.eye(3), [1.0, 0.0, 0.0])
    np.testing.assert_allclose(velocity.transform_wrench([0, 0, 1, 0, 0, 0], g_bc), [0, 0, 1, 0, 1, 0], atol=0)
    # A rotated frame only re-expresses the force: C's x axis is B's y axis.
    g_bc = se3.from_rotation_translation(so3.rot_z(np.pi / 2), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(velocity.transform_wrench([0, 2, 0, 0, 0, 3], g_bc), [2, 0, 0, 0, 0, 3], atol=1e-15)


def test_power_pairs_linear_velocity_with_force():
    assert velocity.power([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]) == 7.0


def test_functions_broadcast_over_batches():
    g = np.broadcast_to(np.eye(4), (5, 1, 4, 4))
    g_dot = np.zeros((3, 4, 4))
    assert velocity.spatial_velocity(g, g_dot).shape == (5, 3, 6)
    assert velocity.body_velocity(g, g_dot).shape == (5, 3, 6)
    assert velocity.transform_wrench(np.zeros((3, 6)), g).shape == (5, 3, 6)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: velocity.spatial_velocity(np.eye(3), np.eye(3)), r"g must have shape \(\.\.\., 4, 4\)"),
        (lambda: velocity.body_velocity(np.eye(4), np.zeros((4, 3))), r"g_dot must have shape \(\.\.\., 4, 4\)"),
        (lambda: velocity.spatial_velocity(np.eye(4), np.full((4, 4), np.nan)), "g_dot contains nan"),
        (lambda: velocity.transform_wrench(np.zeros(3), np.eye(4)), r"F must have shape \(\.\.\., 6\)"),
        (lambda: velocity.transform_wrench(np.zeros(6), "g"), "numeric"),
        (lambda: velocity.body_to_spatial(np.zeros(5), np.eye(4)), r"V_b must have shape"),
        (lambda: velocity.spatial_to_body(np.zeros(6), np.eye(3)), r"\(\.\.\., 4, 4\)"),
        (lambda: velocity.spatial_angular_velocity(np.eye(4), np.eye(3)), r"R must have shape \(\.\.\., 3, 3\)"),
        (lambda: velocity.body_angular_velocity(np.eye(3), [[np.nan] * 3] * 3), "R_dot contains nan"),
        (lambda: velocity.compose_body_velocity(np.zeros(6), np.zeros(4), np.eye(4)), "V_bc must have shape"),
        (lambda: velocity.power(np.zeros(6), np.zeros(3)), r"F must have shape \(\.\.\., 6\)"),
    ],
)
def test_bad_input_raises_screw_error(call, message):
    with pytest.raises(ScrewError, match=message):
        call()


@SETTINGS
@given(shape=batch_shapes, data=st.data())
def test_screw_velocities_match_finite_differences(shape, data):
    """V^s = xi theta_dot and V^b = Ad_{g(0)^-1} xi theta_dot for g(theta) = e^{hat(xi) theta} g(0)."""
    xi = data.draw(unit_twists(shape))
    g0 = data.draw(rigid_motions(shape))
    theta = data.draw(batched(st.floats(-3, 3), shape))
    rate = data.draw(batched(st.floats(-2, 2), shape))
    h = 1e-6
    g = se3.exp(xi, theta) @ g0
    g_dot = (se3.exp(xi, theta + h * rate) @ g0 - se3.exp(xi, theta - h * rate) @ g0) / (2 * h)
    np.testing.assert_allclose(velocity.screw_spatial_velocity(xi, rate), velocity.spatial_velocity(g, g_dot),
                               atol=1e-7)
    np.testing.assert_allclose(velocity.screw_body_velocity(xi, rate, g0), velocity.body_velocity(g, g_dot),
                               atol=1e-6)

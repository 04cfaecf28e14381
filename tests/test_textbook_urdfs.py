"""The bundled textbook URDFs agree with the MLS closed forms in ``textbook.py``, without the project's code.

Two independent witnesses: yourdfpy's transform graph reads the URDF files, and the closed forms are written out
by hand. A third check ties the hand-written spatial Jacobians to the hand-written poses by central finite
differences, ``(dg/dtheta_i g^-1)^vee`` (MLS section 3.4).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from textbook import ROBOTS, Textbook

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"
NAMES = sorted(ROBOTS)


@pytest.fixture(scope="module", params=NAMES)
def robot(request) -> tuple[Textbook, yourdfpy.URDF]:
    tb = ROBOTS[request.param]
    urdf = yourdfpy.URDF.load(str(ROBOTS_DIR / tb.urdf), build_scene_graph=True, load_meshes=False)
    return tb, urdf


def _sample(tb: Textbook, rng: np.random.Generator, size=()) -> np.ndarray:
    """Configurations inside the URDF limits, ``size + (n,)``."""
    lower, upper = np.array(tb.lower), np.array(tb.upper)
    return lower + (upper - lower) * rng.random(np.shape(np.empty(size)) + (tb.n,))


def _urdf_pose(tb: Textbook, urdf: yourdfpy.URDF, q) -> np.ndarray:
    # A dict, not a list: yourdfpy zips a list with *all* joints when the lengths happen to match.
    urdf.update_cfg(dict(zip(tb.joints, (float(x) for x in q), strict=True)))
    return urdf.get_transform(tb.tip, tb.base)


def _vee(xi_hat: np.ndarray) -> np.ndarray:
    """``(v, omega)`` from a 4x4 twist matrix ``[[hat(omega), v], [0, 0]]``."""
    return np.array([xi_hat[0, 3], xi_hat[1, 3], xi_hat[2, 3], xi_hat[2, 1], xi_hat[0, 2], xi_hat[1, 0]])


def _inverse(g: np.ndarray) -> np.ndarray:
    R, p = g[:3, :3], g[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ p
    return out


def test_the_urdf_has_the_documented_variables(robot):
    tb, urdf = robot
    assert list(urdf.actuated_joint_names) == list(tb.joints)
    kinds = tuple(urdf.joint_map[j].type for j in tb.joints)
    assert kinds == tb.kinds
    for j, lo, hi in zip(tb.joints, tb.lower, tb.upper, strict=True):
        limit = urdf.joint_map[j].limit
        assert (limit.lower, limit.upper) == pytest.approx((lo, hi), abs=1e-12)
        assert limit.effort > 0 and limit.velocity > 0
    assert urdf.base_link == tb.base
    assert tb.tip in urdf.link_map


def test_home_is_g_st_0(robot):
    tb, urdf = robot
    np.testing.assert_allclose(_urdf_pose(tb, urdf, np.zeros(tb.n)), tb.home, atol=1e-12, rtol=0)
    np.testing.assert_allclose(tb.fk(np.zeros(tb.n)), tb.home, atol=1e-15, rtol=0)


def test_twists_are_the_urdf_axes_at_home(robot):
    """Row i of the table is ``(-omega x q, omega)`` (or ``(v, 0)``) for joint i's axis in the base frame."""
    tb, urdf = robot
    urdf.update_cfg(dict.fromkeys(tb.joints, 0.0))
    for i, name in enumerate(tb.joints):
        joint = urdf.joint_map[name]
        g = urdf.get_transform(joint.child, tb.base)
        axis = g[:3, :3] @ (np.asarray(joint.axis, float) / np.linalg.norm(joint.axis))
        if joint.type == "prismatic":
            expected = np.concatenate([axis, np.zeros(3)])
        else:
            expected = np.concatenate([-np.cross(axis, g[:3, 3]), axis])
        np.testing.assert_allclose(tb.twists[i], expected, atol=1e-12, rtol=0, err_msg=name)


def test_closed_form_fk_matches_the_urdf(robot):
    tb, urdf = robot
    rng = np.random.default_rng(20240611)
    for q in _sample(tb, rng, (40,)):
        np.testing.assert_allclose(tb.fk(q), _urdf_pose(tb, urdf, q), atol=1e-12, rtol=0, err_msg=str(q))


def test_closed_form_fk_matches_the_urdf_outside_the_limits(robot):
    """The closed forms hold for any angle, not just inside the limits the URDF writes."""
    tb, urdf = robot
    rng = np.random.default_rng(7)
    for q in rng.uniform(-6.0, 6.0, (20, tb.n)):
        # yourdfpy does not clip, so this still compares the geometry.
        np.testing.assert_allclose(tb.fk(q), _urdf_pose(tb, urdf, q), atol=1e-12, rtol=0, err_msg=str(q))


@pytest.mark.parametrize("name", NAMES)
def test_spatial_jacobian_is_the_derivative_of_fk(name):
    """Column i equals ``(dg/dtheta_i g^-1)^vee`` by central differences of the closed-form fk."""
    tb = ROBOTS[name]
    rng = np.random.default_rng(11)
    h = 1e-6
    for q in rng.uniform(-3.0, 3.0, (20, tb.n)):
        g_inv = _inverse(tb.fk(q))
        J = tb.spatial_jacobian(q)
        for i in range(tb.n):
            dq = np.zeros(tb.n)
            dq[i] = h
            dg = (tb.fk(q + dq) - tb.fk(q - dq)) / (2 * h)
            np.testing.assert_allclose(J[:, i], _vee(dg @ g_inv), atol=1e-7, rtol=0, err_msg=f"{name} column {i}")


@pytest.mark.parametrize("name", NAMES)
def test_spatial_jacobian_at_home_is_the_twists(name):
    tb = ROBOTS[name]
    np.testing.assert_allclose(tb.spatial_jacobian(np.zeros(tb.n)), tb.twists.T, atol=1e-15, rtol=0)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_closed_forms_are_batched(name, shape):
    tb = ROBOTS[name]
    rng = np.random.default_rng(3)
    q = rng.uniform(-3.0, 3.0, shape + (tb.n,))
    g, J = tb.fk(q), tb.spatial_jacobian(q)
    assert g.shape == shape + (4, 4)
    assert J.shape == shape + (6, tb.n)
    flat_q = q.reshape(-1, tb.n)
    np.testing.assert_array_equal(g.reshape(-1, 4, 4), np.stack([tb.fk(x) for x in flat_q]))
    np.testing.assert_array_equal(J.reshape(-1, 6, tb.n), np.stack([tb.spatial_jacobian(x) for x in flat_q]))


@pytest.mark.parametrize("name", NAMES)
def test_generic_configurations_have_full_rank_except_by_design(name):
    tb = ROBOTS[name]
    rng = np.random.default_rng(5)
    expected = 1 if name == "collinear_2r" else min(6, tb.n)
    for q in rng.uniform(-3.0, 3.0, (10, tb.n)):
        assert np.linalg.matrix_rank(tb.spatial_jacobian(q), tol=1e-9) == expected


@pytest.mark.parametrize(
    "name, q, case, joints, rank",
    [(name, q, case, joints, rank) for name in NAMES for q, case, joints, rank in ROBOTS[name].singular],
)
def test_the_listed_singular_configurations_drop_rank(name, q, case, joints, rank):
    tb = ROBOTS[name]
    assert set(joints) <= set(tb.joints)
    assert np.linalg.matrix_rank(tb.spatial_jacobian(np.array(q)), tol=1e-9) == rank

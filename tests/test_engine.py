"""The one evaluation path: Chain.evaluate and its Engine against the plain reference POE and scipy's expm,
what each call returns, read-only chain data, and threads that need no warm-up call."""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from conftest import erd
from scipy.linalg import expm

import screwcli
from screwcli.kinematics import engine as kinematics
from screwcli.kinematics.engine import Engine, Kinematics, reference_fk_jacobian
from screwcli.model.chain import Chain

ROBOTS = [
    ("scara", None),  # RRRP: a prismatic joint
    ("stanford", None),  # RRPRRR
    ("elbow", None),
    (erd("panda_description/urdf/panda.urdf"), "panda_rightfinger"),  # a mimic joint off the chain
    (erd("ur_description/urdf/ur5_robot.urdf"), "tool0"),
]


def _hat(xi):
    """The 4x4 se(3) matrix, written out here so the oracle does not lean on screwcli.lie.se3."""
    v, w = xi[:3], xi[3:]
    return np.array([[0, -w[2], w[1], v[0]], [w[2], 0, -w[0], v[1]], [-w[1], w[0], 0, v[2]], [0, 0, 0, 0]])


def _expm_partials(chain, theta):
    """g_0 = I, g_i = e^(xi_1 th_1) ... e^(xi_i th_i) by scipy's matrix exponential, for one configuration."""
    out = [np.eye(4)]
    for xi, t in zip(chain.twists, theta, strict=True):
        out.append(out[-1] @ expm(_hat(xi) * t))
    return out


@pytest.fixture(scope="module", params=ROBOTS, ids=lambda r: r[0].rsplit("/", 1)[-1])
def chain(request):
    robot, tip = request.param
    return screwcli.load(robot, tip=tip)


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_engine_equals_the_reference_poe(chain, shape):
    theta = np.random.default_rng(7).uniform(-2, 2, shape + (len(chain.joints),))
    g_ref, J_ref = reference_fk_jacobian(chain.twists, chain.home, theta)
    r = chain.engine.evaluate(theta, "spatial")
    assert r.pose.shape == shape + (4, 4) and r.jacobian.shape == shape + (6, len(chain.joints))
    np.testing.assert_allclose(r.pose, g_ref, atol=1e-12, rtol=0)
    np.testing.assert_allclose(r.jacobian, J_ref, atol=1e-12, rtol=0)


def test_reference_poe_equals_scipy_expm(chain):
    theta = np.random.default_rng(3).uniform(-2, 2, len(chain.joints))
    partials = _expm_partials(chain, theta)
    g, J = reference_fk_jacobian(chain.twists, chain.home, theta)
    np.testing.assert_allclose(g, partials[-1] @ chain.home, atol=1e-12, rtol=0)
    for i, xi in enumerate(chain.twists):  # xi_i' = (g_(i-1) hat(xi_i) g_(i-1)^-1)^vee, MLS eq. 3.54
        X = partials[i] @ _hat(xi) @ np.linalg.inv(partials[i])
        np.testing.assert_allclose(J[:, i], [X[0, 3], X[1, 3], X[2, 3], X[2, 1], X[0, 2], X[1, 0]], atol=1e-12)


def test_current_axis_lines_are_the_home_lines_moved(chain):
    q = np.random.default_rng(11).uniform(-1.5, 1.5, (4, chain.n))
    r = chain.evaluate(q, lines=True, twists=True)
    assert r.axes.shape == r.points.shape == (4, len(chain.joints), 3)
    for k, theta in enumerate(chain.expand(q)):
        partials = _expm_partials(chain, theta)
        for i, joint in enumerate(chain.joints):
            g = partials[i]  # the motion of the links before joint i
            np.testing.assert_allclose(r.axes[k, i], g[:3, :3] @ joint.axis, atol=1e-12)
            np.testing.assert_allclose(r.points[k, i], g[:3, :3] @ joint.point + g[:3, 3], atol=1e-12)
            if joint.is_revolute:  # xi' = (-omega' x q', omega'), MLS eq. 3.2 on the moved line
                expected = np.concatenate([-np.cross(r.axes[k, i], r.points[k, i]), r.axes[k, i]])
            else:
                expected = np.concatenate([r.axes[k, i], np.zeros(3)])
            np.testing.assert_allclose(r.twists[k, i], expected, atol=1e-12)


def test_one_call_returns_what_was_asked(chain):
    q = np.random.default_rng(5).uniform(-1, 1, (3, chain.n))
    bare = chain.evaluate(q)
    assert isinstance(bare, Kinematics) and bare.pose.shape == (3, 4, 4)
    assert bare[1:] == (None,) * 6
    full = chain.evaluate(q, "body", twists=True, lines=True, links=True)
    assert full.frame == "body" and full.jacobian.shape == (3, 6, chain.n)
    assert full.links.shape == (3, len(chain.links), 4, 4)
    # the conveniences are that one call: the same numbers, bit for bit
    np.testing.assert_array_equal(full.pose, chain.fk(q))
    np.testing.assert_array_equal(full.jacobian, chain.jacobian(q, "body"))
    np.testing.assert_array_equal(full.twists, chain.joint_twists(q))
    np.testing.assert_array_equal(full.links, chain.link_poses(q))
    np.testing.assert_array_equal(full.pose, full.links[:, -1])


def test_unknown_frame_names_the_choices(chain):
    with pytest.raises(screwcli.ScrewError, match="choose one of spatial, body, hybrid") as e:
        chain.evaluate(chain.zero(), "world")
    assert e.value.param == "frame"


def _arrays(chain):
    return {
        "home": chain.home, "link_homes": chain.link_homes, "twists": chain.twists, "revolute": chain.revolute,
        "variable_index": chain.variable_index, "multipliers": chain.multipliers, "offsets": chain.offsets,
        "lower": chain.lower, "upper": chain.upper,
        "engine.home": chain.engine.home, "engine.revolute": chain.engine.revolute,
        "engine.link_homes": chain.engine.link_homes,
    }


def test_every_exposed_array_is_read_only(chain):
    for name, a in _arrays(chain).items():
        assert isinstance(a, np.ndarray) and not a.flags.writeable, name
        if a.size:
            with pytest.raises(ValueError, match="read-only"):
                a.flat[0] = 1


def test_the_chain_keeps_its_own_copy():
    """An array handed to the constructor may change afterwards: the chain (and its fk) do not."""
    chain = screwcli.load("planar_2r")
    d = chain.to_dict()
    home = np.array(d["home"])
    d["home"] = home
    copy = Chain.from_dict(d)
    before = copy.fk(copy.zero())
    home[0, 3] += 1.0
    np.testing.assert_array_equal(copy.home, chain.home)
    np.testing.assert_array_equal(copy.fk(copy.zero()), before)


def test_threads_need_no_warm_up_call():
    """A chain fresh from its data, first called from eight threads at once, answers as one thread does."""
    source = screwcli.load(erd("panda_description/urdf/panda.urdf"), tip="panda_rightfinger")
    qs = [np.random.default_rng(seed).uniform(-2, 2, (50, source.n)) for seed in range(8)]
    expected = [source.fk_jacobian_twists(q, "body") for q in qs]
    fresh = Chain.from_dict(source.to_dict())
    start = threading.Barrier(len(qs))

    def call(q):
        start.wait()
        return fresh.fk_jacobian_twists(q, "body")

    with ThreadPoolExecutor(len(qs)) as pool:
        got = list(pool.map(call, qs))
    for a, b in zip(expected, got, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)


def test_engine_without_joints():
    home = np.eye(4)
    home[:3, 3] = [1, 2, 3]
    e = Engine(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, bool), home)
    r = e.evaluate(np.zeros((5, 0)), "hybrid", twists=True, lines=True)
    np.testing.assert_array_equal(r.pose, np.broadcast_to(home, (5, 4, 4)))
    assert r.jacobian.shape == (5, 6, 0) and r.twists.shape == (5, 0, 6) and r.axes.shape == (5, 0, 3)
    g, J = kinematics.reference_fk_jacobian(np.zeros((0, 6)), home, np.zeros((5, 0)))
    np.testing.assert_array_equal(g, r.pose)
    assert J.shape == (5, 6, 0)

"""The 6R families solved with IK-Geo's subproblems 5 and 6 and the further ones EAIK solves
(screwcli.kinematics.families6r): a spherical wrist with a general 3R position (subproblem 5), a spherical wrist
with axes 1 and 2 parallel, three parallel axes 1-3 with axes 5 and 6 meeting, and three parallel axes 2-4
without (subproblem 6), each as a URDF with the six joints only and the tool at the last joint (EAIK's form).
For random configurations the solution set contains the configuration that made the target (modulo 2 pi),
every solution reproduces the target by Pinocchio's forward kinematics, and the set equals EAIK's; the same
families read reversed (a shoulder at the base) reproduce the target by scipy's expm."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from helpers import eaik_robot, first_fast, pin_fk, same_q
from scipy.spatial.transform import Rotation, Slerp
from sixr import GEOMETRIES, six_joint_urdf

import screwcli
from screwcli import se3
from screwcli.kinematics import analytic
from screwcli.kinematics.subproblems import wrap_angle

pin = pytest.importorskip("pinocchio")

@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    d = tmp_path_factory.mktemp("families6r")
    out = {}
    for name, (points, axes, _, _) in GEOMETRIES.items():
        path = d / f"{name}.urdf"
        path.write_text(six_joint_urdf(points, axes))
        out[name] = (str(path), screwcli.load(str(path)))
    return out


NAMES = list(GEOMETRIES)


@pytest.mark.parametrize("name", NAMES)
def test_the_family_is_found_and_named(name, robots):
    _, chain = robots[name]
    f = chain.ik_family()
    assert f.summary.startswith(GEOMETRIES[name][2]) and f.summary.endswith("up to 8 solutions")
    assert not f.reversed and f.angle_off < 1e-12 and f.distance_off < 1e-12
    assert len(chain.decomposition().branch) == 8


@pytest.mark.parametrize("name", NAMES)
def test_every_solution_reaches_the_target_and_the_truth_is_among_them(name, robots):
    path, chain = robots[name]
    rng = np.random.default_rng(11)
    q = rng.uniform(-np.pi, np.pi, (60, 6))
    T = chain.fk(q)
    s = chain.ik_all(T, unique=True, limits=False)
    assert s.q.shape == (60, 8, 6) and np.all(np.isfinite(s.q))
    found = np.any(same_q(s.q, q[:, None, :], 1e-6) & s.valid, axis=-1)
    assert found[~(s.singular & s.valid).any(axis=-1)].all()
    g = pin_fk(path, chain, s.q[s.valid])
    Tv = np.broadcast_to(T[:, None], s.q.shape[:2] + (4, 4))[s.valid]
    np.testing.assert_allclose(g[:, :3, 3], Tv[:, :3, 3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(g[:, :3, :3], Tv[:, :3, :3], rtol=0, atol=1e-8)
    assert s.valid.sum() >= 60 * 2
    # each solution once (a root of subproblem 5 or 6 off the unit circle is not polished into another's)
    d = np.max(np.abs(wrap_angle(s.q[:, :, None] - s.q[:, None, :])), axis=-1)
    assert np.all(d[s.valid[:, :, None] & s.valid[:, None, :] & ~np.eye(8, dtype=bool)] > 1e-6)


@pytest.mark.parametrize("name", NAMES)
def test_the_solution_sets_equal_eaiks(name, robots):
    """EAIK's set: the solutions it returns that its own forward kinematics says reach the target (its
    ``is_LS`` flag is not used: EAIK 1.2.2 flags every solution of its subproblem-5 family, and some exact ones
    of its subproblem-6 family, as least squares). Ours contains it always, and equals it but for the rare
    target where EAIK's subproblem 6 loses a pair of roots (2 of 200 here; ours are checked by Pinocchio above)."""
    _, chain = robots[name]
    bot = eaik_robot(chain)
    assert bot.getKinematicFamily() == GEOMETRIES[name][3]
    rng = np.random.default_rng(12)
    q = rng.uniform(-np.pi, np.pi, (40, 6))
    T = chain.fk(q)
    s = chain.ik_all(T, unique=True, limits=False)
    compared = equal = 0
    for i in range(len(T)):
        if (s.singular[i] & s.valid[i]).any():
            continue
        e = bot.IK(T[i])  # the tool's orientation at home is the base's: EAIK's frame is ours
        theirs = [x for x in np.asarray(e.Q).reshape(-1, 6) if np.abs(bot.fwdKin(x) - T[i]).max() < 1e-9]
        ours = s.q[i][s.valid[i]]
        for x in theirs:
            assert np.any(same_q(ours, x, 1e-6)), (i, x)
        equal += all(any(same_q(x, o, 1e-6) for x in theirs) for o in ours)
        compared += 1
    assert compared >= 30 and equal >= compared - 2


def expm_fk(w, r, home, theta):
    g = np.broadcast_to(np.eye(4), np.shape(theta)[:-1] + (4, 4)).copy()
    for i in range(len(w)):
        xi = np.concatenate([-np.cross(w[i], r[i]), w[i]])
        X_ = se3.hat(xi) * np.asarray(theta)[..., i, None, None]
        g = g @ scipy.linalg.expm(X_.reshape(-1, 4, 4)).reshape(X_.shape)
    return g @ home


@pytest.mark.parametrize("name", NAMES)
def test_the_reversed_families_a_shoulder_at_the_base(name):
    points, axes, start, _ = GEOMETRIES[name]
    home = np.eye(4)
    home[:3, 0:3] = np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]])  # the tool turned, to read it from
    home[:3, 3] = np.asarray(points[-1]) + [0.05, -0.02, 0.1]
    w = np.array(axes, dtype=float)
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    fwd = analytic._Lines(w, np.array(points, dtype=float), home)
    rev = fwd.reversed()
    d = analytic.decompose(rev.w, rev.r, ["revolute"] * 6, rev.home)
    assert d.family.reversed and d.family.name == GEOMETRIES[name][2].split(" (")[0].replace(
        "spherical wrist", "spherical shoulder").removeprefix("6R, ")
    rng = np.random.default_rng(13)
    q = rng.uniform(-np.pi, np.pi, (40, 6))
    T = expm_fk(rev.w, rev.r, rev.home, q)
    s = analytic.solve(d, T)
    found = np.any(same_q(s.theta, q[:, None, :], 1e-6) & s.valid, axis=-1)
    assert found[~(s.singular & s.valid).any(axis=-1)].all()
    g = expm_fk(rev.w, rev.r, rev.home, s.theta[s.valid])
    np.testing.assert_allclose(g, np.broadcast_to(T[:, None], s.theta.shape[:2] + (4, 4))[s.valid], rtol=0,
                               atol=2e-9)


@pytest.mark.parametrize("name", ["wrist_general", "parallel_four_circles"])
def test_a_chain_off_by_1e_4_keeps_its_branches(name):
    points, axes, _, _ = GEOMETRIES[name]
    w = np.array(axes, dtype=float)
    r = np.array(points, dtype=float)
    home = np.eye(4)
    home[:3, 3] = r[-1]
    ideal = analytic.decompose(w, r, ["revolute"] * 6, home)
    rng = np.random.default_rng(14)
    wp, rp = w.copy(), r.copy()
    for i in range(6):
        k = np.cross(wp[i], rng.normal(size=3))
        k /= np.linalg.norm(k)
        wp[i] = wp[i] * np.cos(1e-4) + np.cross(k, wp[i]) * np.sin(1e-4)
        rp[i] += 1e-4 * rng.normal(size=3) / np.sqrt(3)
    d = analytic.decompose(wp, rp, ["revolute"] * 6, home)
    assert d.kind == ideal.kind and 5e-5 < max(d.family.angle_off, d.family.distance_off) < 1e-3
    q = rng.uniform(-np.pi, np.pi, (50, 6))
    s = analytic.solve(d, expm_fk(wp, rp, home, q))
    exact = analytic.solve(ideal, expm_fk(w, r, home, q))
    J = np.array(ideal.true.fk_jacobian(exact.theta.reshape(-1, 6), "body")[1]).reshape(50, -1, 6, 6)
    regular = np.linalg.svd(J, compute_uv=False).min(axis=(-1, -2)) > 1e-2
    assert regular.sum() >= 10  # targets whose every solution is at least 1e-2 from a singularity
    assert np.all(s.valid.sum(-1)[regular] >= exact.valid.sum(-1)[regular])
    found = np.any(same_q(s.theta, q[:, None, :], 1e-6) & s.valid, axis=-1)
    assert found[regular].all()


@pytest.mark.parametrize("name", ["wrist_general", "parallel_four_circles"])
def test_root_labels_follow_a_straight_path(name, robots):
    _, chain = robots[name]
    g0 = chain.fk(np.array([0.3, -0.6, 0.9, -0.7, 1.1, 0.4]))
    T = np.broadcast_to(g0, (100, 4, 4)).copy()
    T[:, :3, 3] += np.linspace(0.0, 1.0, 100)[:, None] * np.array([0.04, -0.05, 0.03])
    s = chain.ik_all(T, unique=True, limits=False)
    both = s.valid[1:] & s.valid[:-1]
    assert both.sum() >= 0.9 * s.valid[:-1].sum() and s.valid.sum(-1).min() >= 2  # the slots stay valid
    jump = np.max(np.abs(wrap_angle(s.q[1:] - s.q[:-1])), axis=-1)
    assert np.all(jump[both] < 0.1)
    # a turn of the target about axis 1 keeps every label: solution k turns with it
    a = chain.joints[0]
    Rz = np.eye(4)
    Rz[:3, :3] = scipy.linalg.expm(se3.hat(np.r_[0, 0, 0, a.axis])[:3, :3] * 0.7)
    turned = chain.ik_all(Rz @ T[0], unique=True, limits=False)
    ok = s.valid[0] & turned.valid
    np.testing.assert_allclose(wrap_angle(turned.q[ok][:, 0] - s.q[0][ok][:, 0]), 0.7, atol=1e-8)


def straight_path(chain, rng, n=100, length=0.5, turn=1.0):
    """``n`` poses on a straight line from the pose of a random configuration: the position moved ``length``
    metres along a random direction, the orientation turned ``turn`` radians about a random axis (slerp)."""
    g0 = chain.fk(rng.uniform(-np.pi, np.pi, chain.n))
    dp = rng.normal(size=3)
    rv = rng.normal(size=3)
    R0 = Rotation.from_matrix(g0[:3, :3])
    s = np.linspace(0.0, 1.0, n)
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Slerp([0, 1], Rotation.concatenate([R0, R0 * Rotation.from_rotvec(turn * rv / np.linalg.norm(rv))]))(
        s).as_matrix()
    T[:, :3, 3] = g0[:3, 3] + s[:, None] * (length * dp / np.linalg.norm(dp))
    return T


@pytest.mark.parametrize("name", first_fast(NAMES))  # test-fast: the first arm
def test_solution_k_of_neighbouring_poses_on_a_path_is_the_same_branch(name, robots):
    """Along straight-line paths of 100 poses (half a metre and a radian each), wherever solution ``k`` is
    regular (smallest singular value of the body Jacobian above 2e-2) and apart from the other slots (no other
    valid solution within 0.3 rad on every joint, no slot without a solution within 0.2 rad in ``theta_1``, the
    angle the roots of subproblems 5 and 6 are ordered by), the solution of the next pose nearest it is solution
    ``k`` again. Where it is not apart, two roots meet (and may leave in either order) or a pair of the
    quartic's roots off the unit circle passes it: there labels may exchange."""
    _, chain = robots[name]
    rng = np.random.default_rng(21)
    followed = 0
    for _ in range(12):
        s = chain.ik_all(straight_path(chain, rng), unique=True, limits=False)
        q, v = s.q, s.valid
        K = q.shape[1]
        J = chain.jacobian(q.reshape(-1, 6), frame="body").reshape(q.shape[:2] + (6, 6))
        regular = v & (np.linalg.svd(J, compute_uv=False)[..., -1] > 2e-2)
        d = np.max(np.abs(wrap_angle(q[:, :, None] - q[:, None, :])), axis=-1)
        d1 = np.abs(wrap_angle(q[:, :, None, 0] - q[:, None, :, 0]))
        other = ~np.eye(K, dtype=bool)
        apart = ~np.any(other & ((v[:, None, :] & (d < 0.3)) | (~v[:, None, :] & (d1 < 0.2))), axis=-1)
        step = np.max(np.abs(wrap_angle(q[1:, None, :] - q[:-1, :, None])), axis=-1)  # (99, K now, K next)
        step = np.where(v[1:, None, :], step, np.inf)
        on = regular[:-1] & apart[:-1] & (step.min(axis=-1) < 0.15)  # the branch goes on to the next pose
        nearest = np.argmin(step, axis=-1)
        assert np.all(nearest[on] == np.broadcast_to(np.arange(K), nearest.shape)[on])
        followed += on.sum()
    assert followed >= 1000

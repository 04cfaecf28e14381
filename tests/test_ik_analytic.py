"""Closed-form IK (chain.ik_all, screwcli.kinematics.analytic): for random configurations of the UR5 and UR10
(example-robot-data), the textbook elbow, a spherical-wrist industrial arm (tests/industrial.py), the Talos arm
(wrist with a meeting shoulder pair) and the Panda with joint 7 locked (a spherical shoulder: the reversed chain),
the solution set contains the configuration that made the target (modulo 2 pi), every solution reproduces the
target by Pinocchio's forward kinematics, and the set equals EAIK's where EAIK is installed; a chain perturbed by
1e-4 rad keeps all its branches after polishing; branch labels are stable along a straight path; singular
targets are flagged, never nan; unreachable ones fail cleanly."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import textbook
from helpers import eaik_robot, pin_fk, same_q
from industrial import kr6_urdf

import screwcli
from screwcli import ScrewError, se3
from screwcli.kinematics import analytic
from screwcli.kinematics.subproblems import wrap_angle
from screwcli.model import robots

pin = pytest.importorskip("pinocchio")

TALOS = "talos_left_arm"


@pytest.fixture(scope="module")
def kr6_path(tmp_path_factory):
    p = tmp_path_factory.mktemp("kr6") / "kr6.urdf"
    p.write_text(kr6_urdf())
    return str(p)


def random_q(chain, N, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    return rng.uniform(lo, hi, (N, chain.n))


def urdf_path(name, kr6_path) -> str:
    return kr6_path if name == "kr6" else str(robots.lookup(name).path)


CASES = [  # robot, lock, expected family name
    ("ur5", None, "three parallel axes"),
    ("ur10", None, "three parallel axes"),
    ("elbow", None, "spherical wrist"),
    ("kr6", None, "spherical wrist"),
    (TALOS, None, "spherical wrist"),
    ("panda", {"panda_joint7": 0.3}, "spherical shoulder"),
]


def load(name, kr6_path):
    return screwcli.load(kr6_path if name == "kr6" else name)


@pytest.mark.parametrize("name, lock, family", CASES)
def test_every_solution_reaches_the_target_and_the_truth_is_among_them(name, lock, family, kr6_path):
    chain = load(name, kr6_path)
    assert chain.ik_family(lock).name == family
    q = random_q(chain, 60, seed=len(name))
    if lock:
        for k, v in lock.items():
            q[:, chain.joint_names.index(k)] = v
    T = chain.fk(q)
    s = chain.ik_all(T, lock, unique=True)
    K = s.q.shape[-2]
    assert s.q.shape == (60, K, chain.n) and s.valid.shape == (60, K) and len(s.branch) == K
    assert np.all(np.isfinite(s.q))
    # the configuration that made the target is a solution (away from the wrist singularity, where the
    # solutions form a continuum and the representative need not be it)
    found = np.any(same_q(s.q, q[:, None, :], 1e-6) & s.valid, axis=-1)
    assert found[~s.singular.any(axis=-1)].all()
    # within the limits, and reaching the target by Pinocchio's forward kinematics (the elbow: MLS's closed form)
    inside = (s.q >= chain.lower - 1e-12) & (s.q <= chain.upper + 1e-12)
    assert inside[s.valid].all()
    Q = s.q[s.valid]
    if name == "elbow":
        g = textbook.elbow_fk(Q)
    else:
        g = pin_fk(urdf_path(name, kr6_path), chain, Q)
    Tv = np.broadcast_to(T[:, None], s.q.shape[:2] + (4, 4))[s.valid]
    np.testing.assert_allclose(g[:, :3, 3], Tv[:, :3, 3], rtol=0, atol=1e-9 * 2)
    np.testing.assert_allclose(g[:, :3, :3], Tv[:, :3, :3], rtol=0, atol=1e-8)
    # and our own residual says so too
    assert np.all(s.position_error[s.valid] <= 1e-9 * 2) and np.all(s.rotation_error[s.valid] <= 1e-9)


@pytest.mark.parametrize("name", ["ur5", "ur10", "elbow", "kr6"])
def test_the_solution_sets_equal_eaiks(name, kr6_path):
    chain = load(name, kr6_path)
    bot = eaik_robot(chain)
    q = random_q(chain, 40, seed=3)
    T = chain.fk(q)
    s = chain.ik_all(T, unique=True, limits=False)
    R0 = chain.home[:3, :3]
    compared = 0
    for i in range(len(T)):
        if s.singular[i].any():
            continue
        E = T[i].copy()
        E[:3, :3] = T[i, :3, :3] @ R0.T  # EAIK's tool frame is the base's orientation at home
        e = bot.IK(E)
        theirs = np.asarray(e.Q)[~np.asarray(e.is_LS, dtype=bool)]
        ours = s.q[i][s.valid[i]]
        assert len(ours) == len(theirs), (i, len(ours), len(theirs))
        for x in theirs:
            assert np.any(same_q(ours, x, 1e-6)), (i, x)
        compared += 1
    assert compared >= 30


def test_ur5_ranges_of_two_turns_give_every_representative():
    chain = screwcli.load("ur5")  # every joint +-2 pi
    q = random_q(chain, 20, seed=5)
    T = chain.fk(q)
    every = chain.ik_all(T)
    one = chain.ik_all(T, unique=True)
    turns = np.ceil((chain.upper - chain.lower) / (2 * np.pi) - 1e-9).astype(int)  # 2 for a range of 4 pi
    assert turns.max() == 2
    assert every.q.shape[-2] == 8 * np.prod(turns) and one.q.shape[-2] == 8
    # each branch's solution appears once per choice of turn (where they are all within the limits)
    assert np.all(every.valid.sum(-1) <= np.prod(turns) * one.valid.sum(-1))
    assert np.mean(every.valid.sum(-1) / np.maximum(1, one.valid.sum(-1))) > 0.5 * np.prod(turns)
    Q = every.q[every.valid]
    g = chain.fk(Q)
    Tv = np.broadcast_to(T[:, None], every.q.shape[:2] + (4, 4))[every.valid]
    np.testing.assert_allclose(g, Tv, rtol=0, atol=1e-8)
    assert len({round(float(x), 9) for x in every.q[0][every.valid[0]][:, 0]}) > 2


# ---------------------------------------------------------------------------------------------- not ideal
def expm_fk(w, r, home, theta):
    """``exp(xi_1 th_1) ... exp(xi_6 th_6) g_st(0)`` by scipy's expm (the oracle)."""
    g = np.broadcast_to(np.eye(4), np.shape(theta)[:-1] + (4, 4)).copy()
    for i in range(len(w)):
        xi = np.concatenate([-np.cross(w[i], r[i]), w[i]])
        X = se3.hat(xi) * np.asarray(theta)[..., i, None, None]
        g = g @ scipy.linalg.expm(X.reshape(-1, 4, 4)).reshape(X.shape)
    return g @ home


def perturbed(chain, angle, seed):
    rng = np.random.default_rng(seed)
    w = np.array([j.axis for j in chain.joints])
    r = np.array([j.point for j in chain.joints])
    for i in range(len(w)):  # turn each axis by `angle` about a random perpendicular, move its point 1e-4 m
        k = np.cross(w[i], rng.normal(size=3))
        k /= np.linalg.norm(k)
        w[i] = w[i] * np.cos(angle) + np.cross(k, w[i]) * np.sin(angle)
        r[i] += angle * rng.normal(size=3) / np.sqrt(3)
    return w, r


@pytest.mark.slow  # thousands of targets
@pytest.mark.parametrize("name", ["ur5", "kr6"])
def test_a_chain_off_by_1e_4_keeps_all_its_branches(name, kr6_path):
    chain = load(name, kr6_path)
    w, r = perturbed(chain, 1e-4, seed=1)
    d = analytic.decompose(w, r, ["revolute"] * 6, chain.home)
    assert 5e-5 < max(d.family.angle_off, d.family.distance_off) < 1e-3  # how far from ideal, said
    ideal = analytic.decompose([j.axis for j in chain.joints], [j.point for j in chain.joints], ["revolute"] * 6,
                               chain.home)
    q = random_q(chain, 50, seed=2)
    T = expm_fk(w, r, chain.home, q)
    s = analytic.solve(d, T)
    exact = analytic.solve(ideal, expm_fk(ideal.ideal.w, ideal.ideal.r, chain.home, q))
    # as many branches as the ideal chain has for the same configurations, each reaching the target (by expm),
    # where no branch is within ~1e-2 of a singularity (there two branches nearly merge, and on a chain that is
    # not ideal their closed-form start lies between them: one of them may be lost, and is then reported invalid)
    J = np.array(ideal.true.fk_jacobian(exact.theta.reshape(-1, 6), "body")[1]).reshape(50, -1, 6, 6)
    regular = np.linalg.svd(J, compute_uv=False).min(axis=(-1, -2)) > 1e-2
    assert regular.mean() > 0.6
    assert np.all(s.valid.sum(-1)[regular] >= exact.valid.sum(-1)[regular])
    g = expm_fk(w, r, chain.home, s.theta[s.valid])
    Tv = np.broadcast_to(T[:, None], s.theta.shape[:2] + (4, 4))[s.valid]
    np.testing.assert_allclose(g, Tv, rtol=0, atol=2e-9)
    found = np.any(same_q(s.theta, q[:, None, :], 1e-6) & s.valid, axis=-1)
    assert found[regular].all()


def test_the_decomposition_tolerance_and_the_reason_without_one():
    chain = screwcli.load("ur5")
    w, r = perturbed(chain, 5e-3, seed=4)
    d = analytic.decompose(w, r, ["revolute"] * 6, chain.home)  # calibrated-size errors: still the UR family
    assert d.family.name == "three parallel axes"
    with pytest.raises(analytic.NoClosedForm, match=r"axes 2, 3 and 4 are not parallel \(off by [0-9.e-]+ rad\)"):
        analytic.decompose(w, r, ["revolute"] * 6, chain.home, tol=1e-4)
    # a UR5 whose axes 5 and 6 pass 0.1 m apart: not the UR family, but three parallel axes of subproblem 6
    w = np.array([j.axis for j in chain.joints])
    r = np.array([j.point for j in chain.joints])
    r[5] += 0.1 * np.cross(w[4], w[5])
    assert analytic.decompose(w, r, ["revolute"] * 6, chain.home).family.summary == (
        "6R, three parallel axes (joints 2-4), closed-form IK (subproblem 6): up to 8 solutions")
    # with axis 4 turned 0.1 rad out of parallel, no closed form: axes 2 and 3 still parallel, a 1-D search
    k = np.cross(w[3], w[4])
    w[3] = w[3] * np.cos(0.1) + np.cross(k, w[3]) * np.sin(0.1)
    assert "1-D search" in analytic.decompose(w, r, ["revolute"] * 6, chain.home).family.summary
    # and with axis 3 turned too and axis 1 moved off axis 2, no family at all
    w[2] = w[2] * np.cos(0.1) + np.cross(k, w[2]) * np.sin(0.1)
    r[0] += 0.05 * np.cross(w[0], w[1]) / np.linalg.norm(np.cross(w[0], w[1]))
    with pytest.raises(analytic.NoClosedForm, match=r"axes 2, 3 and 4 are not parallel \(off by 0.1 rad\)"):
        analytic.decompose(w, r, ["revolute"] * 6, chain.home)


# ---------------------------------------------------------------------------------------------- branches
@pytest.mark.parametrize("name", ["ur5_limited", "elbow"])
def test_branch_labels_are_stable_along_a_straight_path(name):
    chain = screwcli.load(name)
    q0 = np.array([0.3, -1.0, 1.2, -0.7, 1.1, 0.4])
    g0 = chain.fk(q0)
    steps = np.linspace(0.0, 1.0, 100)
    T = np.broadcast_to(g0, (100, 4, 4)).copy()
    T[:, :3, 3] += steps[:, None] * np.array([0.05, -0.08, 0.06])  # 11 cm in 100 poses, orientation kept
    s = chain.ik_all(T, unique=True, limits=False)
    both = s.valid[1:] & s.valid[:-1]
    assert both.sum() >= 0.9 * both.size
    jump = np.max(np.abs(wrap_angle(s.q[1:] - s.q[:-1])), axis=-1)
    assert np.all(jump[both] < 0.1)  # each slot moves a little: it stays on its branch


def test_singular_targets_are_flagged_never_nan():
    chain = screwcli.load("ur5_limited")
    q = np.array([[0.2, -1.0, 1.0, -0.5, 0.0, 0.3],  # wrist: theta5 = 0, axes 4 and 6 parallel
                  [0.2, -1.0, 1.0, -0.5, 1e-10, 0.3]])
    s = chain.ik_all(chain.fk(q), unique=True)
    assert np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.position_error))
    assert s.valid.any(axis=-1).all()
    # the branches with theta5 = 0 reach the target and are flagged; the others (theta5 != 0) are regular
    at = s.valid & (np.abs(wrap_angle(s.q[..., 4])) < 1e-6)
    assert at.any(axis=-1).all() and s.singular[at].all()
    assert not s.singular[s.valid & (np.abs(wrap_angle(s.q[..., 4])) > 1e-2)].any()
    elbow = screwcli.load("elbow")
    q = np.array([0.1, 0.4, 0.0, 0.2, 0.5, 0.6])  # elbow straight: the arm at full reach
    s = elbow.ik_all(elbow.fk(q), unique=True)
    assert np.all(np.isfinite(s.q)) and s.valid.any() and s.singular[s.valid].all()


def test_an_unreachable_target_gives_finite_least_squares_answers_and_fails():
    chain = screwcli.load("ur5_limited")
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.5]  # beyond reach
    s = chain.ik_all(T)
    assert not s.valid.any() and np.all(np.isfinite(s.q))
    r = chain.ik(T, method="analytic")
    assert not r.success and np.isfinite(r.position_error) and r.position_error > 1.0
    assert np.all((r.q >= chain.lower) & (r.q <= chain.upper))


# ---------------------------------------------------------------------------------------------- chain.ik
def test_ik_methods_agree_on_success_and_auto_is_analytic_where_it_can_be():
    chain = screwcli.load("ur5_limited")
    q = random_q(chain, 30, seed=9)
    T = chain.fk(q)
    a = chain.ik_detailed(T, method="auto")
    assert a.success.all() and set(a.method) == {"analytic"} and all(b for b in a.branch)
    n = chain.ik(T, method="numeric")
    assert n.success.mean() > 0.9
    g = pin_fk(urdf_path("ur5_limited", None), chain, a.q)
    np.testing.assert_allclose(g, T, rtol=0, atol=1e-8)
    # the analytic answer is the solution nearest q0: from the truth itself, the truth
    near = chain.ik(T, q0=q, method="analytic")
    assert np.all(same_q(near.q, q, 1e-6))
    # a redundant arm stays numeric without a lock
    panda = screwcli.load("panda")
    r = panda.ik_detailed(panda.fk(random_q(panda, 3, 1)), method="auto")
    assert set(r.method) == {"numeric"}


def test_ik_refuses_what_it_cannot_do():
    chain = screwcli.load("ur5_limited")
    T = chain.fk(np.zeros(6))
    with pytest.raises(ScrewError, match="unknown IK method 'closed'"):
        chain.ik(T, method="closed")
    with pytest.raises(ScrewError, match="position_only needs method='numeric'"):
        chain.ik(T[:3, 3], method="analytic", position_only=True)
    with pytest.raises(ScrewError, match="did you mean"):
        chain.ik_all(T, lock={"shoulder_pan": 0.0})
    with pytest.raises(ScrewError, match="outside the joint's range"):
        chain.ik_all(T, lock={"shoulder_pan_joint": 9.0})
    with pytest.raises(ScrewError, match="5R"):
        chain.ik_all(T, lock={"shoulder_pan_joint": 0.0})
    with pytest.raises(analytic.NoClosedForm, match="redundant"):
        screwcli.load("panda").ik_all(np.eye(4))
    # a prismatic joint first, axes 2 and 3 not meeting: not solved, and the reason says what would have to meet
    with pytest.raises(analytic.NoClosedForm, match=r"PRR: no closed form: .*axes 2 and 3 pass 0.2 m apart \(PRR"):
        analytic.decompose([[1, 0, 0], [0, 0, 1], [0, 1, 0]], [[0, 0, 0], [0, 0, 0.3], [0.2, 0, 0.3]],
                           ["prismatic", "revolute", "revolute"], np.eye(4))


def test_the_batched_determinant_equals_lapacks():
    # solve() flags singular solutions by |det J| from a Laplace expansion over the batch: it must equal LAPACK's
    # LU determinant to rounding (relative to Hadamard's bound, the product of the column norms), on random
    # Jacobians and on rank-deficient ones (two columns parallel, a zero row)
    rng = np.random.default_rng(5)
    J = rng.normal(size=(3000, 6, 6)) * rng.uniform(0.01, 10, (3000, 1, 6))
    J[:1000, :, 4] = 2.5 * J[:1000, :, 1]
    J[1000:1500, 3] = 0.0
    got = analytic._det6(np.ascontiguousarray(np.moveaxis(J, 0, -1)))
    bound = np.prod(np.linalg.norm(J, axis=-2), axis=-1)
    assert np.all(np.abs(got - np.linalg.det(J)) <= 1e-13 * bound)
    assert np.all(np.abs(got[:1500]) <= 1e-13 * bound[:1500])

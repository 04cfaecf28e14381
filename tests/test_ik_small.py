"""Closed-form IK of chains of fewer than six joints and of chains with prismatic joints
(screwcli.kinematics.families_small): for random configurations of real URDFs (a quadruped's 3R leg, a 3R finger,
a 4R finger, a 5R desktop arm, planar 2R arms) and of synthetic chains of every position and orientation stage, the
solution set contains the configuration that made the target (modulo 2 pi), and every solution reproduces the
target by Pinocchio's forward kinematics (the URDFs) or by scipy's matrix exponential (the synthetic chains); a
target whose part the chain cannot reach is reported as not reached, never as a partial success."""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg
import textbook
from helpers import pin_fk, run
from scipy.spatial.transform import Rotation, Slerp

import screwcli
from screwcli import se3
from screwcli.kinematics import analytic
from screwcli.kinematics.subproblems import wrap_angle
from screwcli.model import robots

pin = pytest.importorskip("pinocchio")


def random_q(chain, N, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    return rng.uniform(lo, hi, (N, chain.n))


def close(a, b, prismatic, atol):
    d = a - b
    d = np.where(prismatic, d, wrap_angle(d))
    return np.all(np.abs(d) <= atol, axis=-1)


REAL = [  # robot, family name, what it matches, solutions
    ("a1", "position", "the position", 4),
    ("finger_edu", "position", "the position", 4),
    ("allegro_right_hand", "position", "the position and the rotation about axis 4", 4),
    ("so100", "position", "the position and the tool's z direction", 8),
    ("double_pendulum", "planar", "the position in the plane of the axes", 2),
    ("planar_2r", "planar", "the position in the plane of the axes", 2),
]


@pytest.mark.parametrize("name, family, matches, K", REAL)
def test_real_small_chains_every_solution_reaches_the_target_and_the_truth_is_among_them(name, family, matches, K):
    chain = screwcli.load(name)
    path = str(robots.lookup(name).path)
    f = chain.ik_family()
    assert (f.name, f.matches, f.solutions) == (family, matches, K)
    q = random_q(chain, 40, seed=len(name))
    T = pin_fk(path, chain, q)  # the targets from Pinocchio, not from screw
    s = chain.ik_all(T, unique=True)
    assert s.q.shape == (40, K, chain.n) and np.all(np.isfinite(s.q))
    prismatic = np.array(chain.variable_kinds) == "prismatic"
    found = np.any(close(s.q, q[:, None, :], prismatic, 1e-6) & s.valid, axis=-1)
    assert found[~s.singular.any(axis=-1)].all()
    g = pin_fk(path, chain, s.q[s.valid])
    Tv = np.broadcast_to(T[:, None], s.q.shape[:2] + (4, 4))[s.valid]
    np.testing.assert_allclose(g[:, :3, 3], Tv[:, :3, 3], rtol=0, atol=2e-9)
    np.testing.assert_allclose(g[:, :3, :3], Tv[:, :3, :3], rtol=0, atol=1e-8)


def test_hextilt_keeps_both_branches_of_a_nearly_stretched_arm():
    """The hextilt arm (5R, axes 1-3 parallel, a wrist 1.2e-4 m from spherical) nearly stretched: the ideal
    chain's two elbow solutions nearly coincide, or the target lies beyond its fold (both get the same
    least-squares start), and Newton on the true chain took both slots to one solution (listed twice) while the
    other was lost: 4 of these 200 targets. Every true configuration is found again, to within what the
    tolerance determines there (``1e-8 / sigma_min`` of its Jacobian: near the fold a residual of 1e-9 moves
    the angles by ~1e-5), each solution once, and every one reaches the target by Pinocchio's FK."""
    chain = screwcli.load("hextilt")
    path = str(robots.lookup("hextilt").path)
    q = random_q(chain, 200, seed=3)
    T = pin_fk(path, chain, q)
    s = chain.ik_all(T, unique=True, limits=False)
    smin = np.linalg.svd(chain.jacobian(q, frame="body"), compute_uv=False)[:, -1]
    off = np.max(np.abs(wrap_angle(s.q - q[:, None, :])), axis=-1)
    assert np.all(np.any(s.valid & (off <= np.maximum(1e-6, 1e-8 / smin)[:, None]), axis=-1))
    assert np.sum(np.any(s.valid & (off <= 1e-6), axis=-1)) >= 198
    d = np.max(np.abs(wrap_angle(s.q[:, :, None] - s.q[:, None, :])), axis=-1)
    assert not np.any(s.valid[:, :, None] & s.valid[:, None, :] & ~np.eye(4, dtype=bool) & (d <= 1e-6))
    g = pin_fk(path, chain, s.q[s.valid])
    Tv = np.broadcast_to(T[:, None], s.q.shape[:2] + (4, 4))[s.valid]
    np.testing.assert_allclose(g[:, :3, 3], Tv[:, :3, 3], rtol=0, atol=2e-9)
    np.testing.assert_allclose(g[:, :3, :3], Tv[:, :3, :3], rtol=0, atol=1e-8)


# ---------------------------------------------------------------------------------------------- synthetic chains
def expm_fk(w, r, kinds, home, theta):
    """``exp(xi_1 th_1) ... exp(xi_m th_m) g_st(0)`` by scipy's expm (the oracle); prismatic ``xi = (v, 0)``."""
    g = np.broadcast_to(np.eye(4), np.shape(theta)[:-1] + (4, 4)).copy()
    for i in range(len(w)):
        if kinds[i] == "prismatic":
            xi = np.concatenate([w[i], np.zeros(3)])
        else:
            xi = np.concatenate([-np.cross(w[i], r[i]), w[i]])
        X = se3.hat(xi) * np.asarray(theta)[..., i, None, None]
        g = g @ scipy.linalg.expm(X.reshape(-1, 4, 4)).reshape(X.shape)
    return g @ home


X, Y, Z = np.eye(3)
R, P = "revolute", "prismatic"
SYNTHETIC = {  # name: (axes, points, kinds, tool point, what the family matches, solutions)
    "1R, tool off the axis": ([Z], [[0, 0, 0]], [R], [0.3, 0, 0.1], "the position on the circle of the joint", 1),
    "1R, tool on the axis": ([Z], [[0, 0, 0]], [R], [0, 0, 0.2], "the rotation about the axis", 1),
    "1P": ([X], [[0, 0, 0]], [P], [0.1, 0.2, 0.3], "the distance along the axis", 1),
    "2R, skew axes": ([Z, X], [[0, 0, 0], [0, 0.2, 0.3]], [R, R], [0.1, 0.4, 0.5], "the position", 2),
    "2R pan-tilt": ([Z, Y], [[0, 0, 0.1], [0, 0, 0.1]], [R, R], [0, 0, 0.1], "the tool's z direction", 2),
    "3R, axes 1 and 2 meeting": ([Z, Y, X], [[0, 0, 0], [0, 0, 0.3], [0, 0.2, 0.6]], [R] * 3, [0.1, 0.5, 0.7],
                                 "the position", 4),
    "3R, axes 2 and 3 meeting": ([Z, X, Y], [[0.25, 0, 0], [0, 0.1, 0.4], [0.3, 0.1, 0.4]], [R] * 3,
                                 [0.3, 0.5, 0.6], "the position", 4),
    "3R, axes 1 and 2 parallel": ([Z, Z, X], [[0, 0, 0], [0.4, 0, 0], [0.4, 0.3, 0.2]], [R] * 3, [0.6, 0.5, 0.5],
                                  "the position", 4),
    "3R spherical": ([Z, Y, X], [[0, 0, 0.3]] * 3, [R] * 3, [0.1, 0.2, 0.5], "the orientation", 2),
    "4R, the tool on axis 4": ([Z, Y, Y, X], [[0, 0, 0], [0, 0, 0.3], [0.4, 0, 0.3], [0.4, 0, 0.6]], [R] * 4,
                               [0.7, 0, 0.6], "the position and the rotation about axis 4", 4),
    "5R, a two-axis wrist": ([Z, Y, X, Z, X], [[0, 0, 0], [0, 0, 0.3], [0, 0.2, 0.6], [0.1, 0.5, 0.7],
                                              [0.1, 0.5, 0.7]], [R] * 5, [0.1, 0.7, 0.7],
                             "the position and the direction from the wrist point to the tool", 8),
    "RRPR SCARA": ([Z, Z, -Z, Z], [[0, 0, 0], [0.4, 0, 0], [0, 0, 0], [0.7, 0, 0]], [R, R, P, R], [0.7, 0.1, 0.2],
                   "the position and the rotation about the axes", 2),
    "RRP, axes 1 and 2 meeting": ([Z, -X, Y], [[0, 0, 0], [0, 0, 0.4], [0, 0, 0]], [R, R, P], [0.1, 0.5, 0.4],
                                  "the position", 4),
    "PPPRRR gantry": ([X, Y, Z, Z, Y, X], [[0, 0, 0]] * 3 + [[0.5, 0.5, 0.5]] * 3, [P] * 3 + [R] * 3,
                      [0.5, 0.5, 0.7], "the pose", 2),
    "RPP cylindrical": ([Z, Z, X], [[0, 0, 0], [0, 0, 0], [0, 0, 0.3]], [R, P, P], [0.4, 0.1, 0.3], "the position",
                        2),
    "RPPRRR cylindrical, spherical wrist": ([Z, Z, X, X, Y, X], [[0, 0, 0]] * 3 + [[0.5, 0.1, 0.8]] * 3,
                                            [R, P, P, R, R, R], [0.6, 0.1, 0.8], "the pose", 4),
    "RPP, oblique prismatic axes": ([Z, [0, 0.6, 0.8], [0.8, 0, 0.6]], [[0, 0, 0], [0.1, 0, 0], [0, 0.2, 0.3]],
                                    [R, P, P], [0.4, 0.1, 0.3], "the position", 2),
    "PPR gantry and turntable": ([X, Z, Z], [[0, 0, 0], [0, 0, 0], [0.2, 0.1, 0]], [P, P, R], [0.5, 0.1, 0.3],
                                 "the position", 2),
    "PPRRRR, spherical wrist": ([X, Z, Z, X, Y, X], [[0, 0, 0], [0, 0, 0], [0.2, 0.1, 0]] + [[0.5, 0.1, 0.8]] * 3,
                                [P, P, R, R, R, R], [0.6, 0.1, 0.8], "the pose", 4),
    "PRP lift, turn, reach": ([Z, Z, X], [[0, 0, 0], [0.1, 0, 0], [0, 0.05, 0.3]], [P, R, P], [0.4, 0.05, 0.3],
                              "the position", 2),
    "PRP rail, turn, lift": ([X, Z, Z], [[0, 0, 0], [0.1, 0.2, 0], [0, 0, 0]], [P, R, P], [0.5, 0.2, 0.3],
                             "the position", 2),
    "PRPRRR, spherical wrist": ([Z, Z, X, X, Y, X], [[0, 0, 0], [0.1, 0, 0], [0, 0.05, 0.3]] + [[0.6, 0.05, 0.3]] * 3,
                                [P, R, P, R, R, R], [0.7, 0.05, 0.3], "the pose", 4),
    "PRR rail, axes 2 and 3 meeting": ([X, Z, Y], [[0, 0, 0], [0.1, 0, 0.2], [0.1, 0, 0.5]], [P, R, R],
                                       [0.4, 0.1, 0.6], "the position", 4),
    "PRRRRR rail, shoulder, spherical wrist": ([X, Z, Y, X, Y, X], [[0, 0, 0], [0.1, 0, 0.2], [0.1, 0, 0.5]]
                                               + [[0.6, 0.1, 0.8]] * 3, [P] + [R] * 5, [0.7, 0.1, 0.8], "the pose",
                                               8),
}


def synthetic(name, seed):
    """The chain ``name`` placed in a random frame (meeting and parallel axes stay so), with a random tool
    orientation: ``(w, r, kinds, home)``."""
    axes, points, kinds, tool, _, _ = SYNTHETIC[name]
    rng = np.random.default_rng(seed)
    Rg = Rotation.random(random_state=rng).as_matrix()
    pg = rng.uniform(-0.5, 0.5, 3)
    w = np.array(axes, dtype=float) @ Rg.T
    r = np.array(points, dtype=float) @ Rg.T + pg
    home = np.eye(4)
    home[:3, :3] = Rg @ Rotation.random(random_state=rng).as_matrix()
    home[:3, 3] = Rg @ np.array(tool, dtype=float) + pg
    return w, r, kinds, home


@pytest.mark.parametrize("name", list(SYNTHETIC))
def test_synthetic_stages_every_solution_reaches_the_target_and_the_truth_is_among_them(name):
    matches, K = SYNTHETIC[name][4:]
    w, r, kinds, home = synthetic(name, seed=len(name))
    d = analytic.decompose(w, r, kinds, home)
    assert d.family.matches == matches and d.family.solutions == K, d.family.summary
    rng = np.random.default_rng(7)
    prismatic = np.array(kinds) == P
    q = np.where(prismatic, rng.uniform(-0.3, 0.3, (40, len(w))), rng.uniform(-np.pi, np.pi, (40, len(w))))
    T = expm_fk(w, r, kinds, home, q)
    s = analytic.solve(d, T)
    assert s.theta.shape == (40, K, len(w)) and np.all(np.isfinite(s.theta)) and len(s.branch) == K
    found = np.any(close(s.theta, q[:, None, :], prismatic, 1e-6) & s.valid, axis=-1)
    assert found[~s.singular.any(axis=-1)].all()
    assert found.mean() > 0.9
    g = expm_fk(w, r, kinds, home, s.theta[s.valid])
    Tv = np.broadcast_to(T[:, None], s.theta.shape[:2] + (4, 4))[s.valid]
    np.testing.assert_allclose(g, Tv, rtol=0, atol=1e-8)


def test_a_small_chain_off_by_1e_4_is_polished_onto_the_true_chain():
    w, r, kinds, home = synthetic("5R, a two-axis wrist", seed=3)
    rng = np.random.default_rng(4)
    w = w + 1e-4 * rng.normal(size=w.shape)
    w /= np.linalg.norm(w, axis=-1, keepdims=True)
    r = r + 1e-4 * rng.normal(size=r.shape)
    d = analytic.decompose(w, r, kinds, home)
    assert 1e-5 < max(d.family.angle_off, d.family.distance_off) < 1e-3
    q = rng.uniform(-np.pi, np.pi, (40, 5))
    T = expm_fk(w, r, kinds, home, q)
    s = analytic.solve(d, T)
    found = np.any(close(s.theta, q[:, None, :], np.zeros(5, bool), 1e-6) & s.valid, axis=-1)
    assert found.mean() > 0.9
    g = expm_fk(w, r, kinds, home, s.theta[s.valid])
    np.testing.assert_allclose(g, np.broadcast_to(T[:, None], s.theta.shape[:2] + (4, 4))[s.valid], atol=2e-9)


# ---------------------------------------------------------------------------------------------- what is matched
def test_a_target_the_chain_cannot_fully_reach_is_not_a_success():
    leg = screwcli.load("a1")  # 3R: the foot's position, its orientation follows
    q = random_q(leg, 20, seed=5)
    T = leg.fk(q)
    turned = T.copy()
    turned[:, :3, :3] = T[:, :3, :3] @ Rotation.from_rotvec([0.3, 0, 0]).as_matrix()
    s = leg.ik_all(turned, unique=True, limits=False)
    assert not s.valid.any()  # the orientation it cannot have: never a success
    # ... while the part it matches, the position, is met by the closed form's answers
    assert np.all(s.position_error.min(axis=-1) < 1e-9) and np.all(s.rotation_error > 0.1)
    r = leg.ik(turned, method="analytic")
    assert not r.success.any()
    # with position_only the position is the whole target
    p = leg.ik(turned[:, :3, 3], method="analytic", position_only=True)
    assert p.success.all() and np.all(np.isnan(p.rotation_error))
    np.testing.assert_allclose(pin_fk(str(robots.lookup("a1").path), leg, p.q)[:, :3, 3], T[:, :3, 3], atol=1e-9)
    arm = screwcli.load("so100")  # position and a direction: a roll it cannot make is not a success
    q = random_q(arm, 20, seed=6)
    T = arm.fk(q)
    rolled = T.copy()
    rolled[:, :3, :3] = T[:, :3, :3] @ Rotation.from_rotvec([0, 0, 0.2]).as_matrix()
    assert not arm.ik_all(rolled, unique=True, limits=False).valid.any()
    with pytest.raises(analytic.NoClosedForm, match="position_only needs method='numeric'"):
        arm.ik_all(T[:, :3, 3], position_only=True)


def test_auto_answers_a_position_only_leg_in_closed_form_and_the_cli_says_so():
    leg = screwcli.load("a1")
    q = random_q(leg, 5, seed=8)
    p = leg.fk(q)[:, :3, 3]
    d = leg.ik_detailed(p, position_only=True)
    assert d.success.all() and set(d.method) == {"analytic"}
    r = run("ik", "a1", "--position", *map(str, p[0]), "--position-only", "--json")
    assert r.exit_code == 0, r.stderr
    o = json.loads(r.stdout)
    assert o["method"] == "analytic" and o["success"] and o["rotation_error"] is None
    r = run("ik", "a1", "--position", *map(str, p[0]), "--position-only", "--all")
    assert r.exit_code == 0 and "closed-form solution" in r.stdout and "nan" not in r.stdout
    r = run("info", "so100")
    assert "closed-form IK of the position and the tool's z direction" in " ".join(r.stdout.split())


def test_a_small_chain_without_a_family_says_why():
    # four skew axes, no two neighbours meeting or parallel: neither a position stage nor a wrist
    w = [Z, X, Y, Z]
    r = [[0, 0, 0], [0, 0.2, 0.3], [0.4, 0, 0.7], [0.1, 0.5, 1.0]]
    with pytest.raises(analytic.NoClosedForm) as e:
        analytic.decompose(w, r, [R] * 4, np.eye(4))
    assert "4R: no closed form" in str(e.value) and "axes 2 and 3 parallel" in str(e.value), str(e.value)
    assert "axes 3 and 4 pass 0.3 m apart" in str(e.value), str(e.value)


# ---------------------------------------------------------------------------------------------- prismatic joints
@pytest.mark.parametrize("name, fk, K", [("scara", textbook.scara_fk, 2), ("stanford", textbook.stanford_fk, 8)])
def test_the_textbook_scara_and_stanford_arm_against_mls_closed_forms(name, fk, K):
    chain = screwcli.load(name)
    assert chain.ik_family().solutions == K
    q = random_q(chain, 60, seed=9)
    T = fk(q)  # MLS's closed form of the forward map, written out in tests/textbook.py
    s = chain.ik_all(T)  # every representative: a prismatic joint gets no turns
    prismatic = np.array(chain.variable_kinds) == "prismatic"
    found = np.any(close(s.q, q[:, None, :], prismatic, 1e-6) & s.valid, axis=-1)
    assert found.all()
    np.testing.assert_allclose(fk(s.q[s.valid]), np.broadcast_to(T[:, None], s.q.shape[:2] + (4, 4))[s.valid],
                               rtol=0, atol=1e-9)
    lengths = s.q[..., prismatic][s.valid][:, 0]  # one prismatic joint each
    lo, hi = chain.lower[prismatic], chain.upper[prismatic]
    assert np.all((lengths >= lo - 1e-12) & (lengths <= hi + 1e-12))
    if name == "scara":  # MLS Example 3.1: theta_4 = z - l0, theta_1 + theta_2 + theta_3 = the yaw
        np.testing.assert_allclose(lengths, np.broadcast_to(T[:, None, 2, 3], s.valid.shape)[s.valid] - textbook.L0,
                                   atol=1e-12)
        yaw = np.arctan2(T[:, 1, 0], T[:, 0, 0])
        total = s.q[..., :3].sum(-1)
        assert np.all(np.abs(wrap_angle(total - yaw[:, None]))[s.valid] < 1e-9)
    else:  # the wrist centre is l1 + theta_3 from the shoulder, (0, 0, l0)
        reach = np.linalg.norm(T[:, :3, 3] - [0, 0, textbook.L0], axis=-1) - textbook.L1
        np.testing.assert_allclose(lengths, np.broadcast_to(reach[:, None], s.valid.shape)[s.valid], atol=1e-9)


def test_a_prismatic_joint_beyond_its_limits_and_a_tilted_scara_target_are_not_reached():
    arm = screwcli.load("stanford")
    g = np.eye(4)
    g[:3, 3] = [0, textbook.L1 + 0.7, textbook.L0]  # the boom would have to be 0.7 m out; its limit is 0.5
    assert not arm.ik_all(g).valid.any()
    assert arm.ik_all(g, limits=False).valid.any()
    r = arm.ik(g, method="analytic")
    assert not r.success and np.isfinite(r.q).all()
    scara = screwcli.load("scara")
    T = textbook.scara_fk(random_q(scara, 10, seed=3))
    T[:, :3, :3] = T[:, :3, :3] @ Rotation.from_rotvec([0.1, 0, 0]).as_matrix()  # a tilt no SCARA makes
    s = scara.ik_all(T, limits=False)
    assert not s.valid.any() and np.all(s.position_error.min(axis=-1) < 1e-9)


# ------------------------------------------------------------------------------------- 6-DOF arms with prismatic joints
def prismatic_urdf(kinds, points, axes, tool) -> str:
    """A serial chain of ``kinds`` (``"revolute"`` within +-pi, ``"prismatic"`` within [-0.3, 0.5] m) through
    ``points`` about or along ``axes`` (base frame at home), the tool link at ``tool`` turned by rpy (0.3, -0.2,
    0.5)."""
    links = ['<link name="base"/>', '<link name="tool"/>'] + [f'<link name="l{i}"/>' for i in range(1, len(kinds) + 1)]
    joints, prev = [], np.zeros(3)
    for i, (kind, p, a) in enumerate(zip(kinds, points, axes, strict=True), start=1):
        off = np.asarray(p, dtype=float) - prev
        prev = np.asarray(p, dtype=float)
        lo, hi = (-0.3, 0.5) if kind == P else (-np.pi, np.pi)
        joints.append(
            f'<joint name="j{i}" type="{kind}"><parent link="{"base" if i == 1 else f"l{i - 1}"}"/>'
            f'<child link="l{i}"/><origin xyz="{" ".join(repr(float(v)) for v in off)}"/>'
            f'<axis xyz="{" ".join(repr(float(v)) for v in a)}"/>'
            f'<limit lower="{lo!r}" upper="{hi!r}" effort="1" velocity="1"/></joint>')
    off = np.asarray(tool, dtype=float) - prev
    joints.append(f'<joint name="flange" type="fixed"><parent link="l{len(kinds)}"/><child link="tool"/>'
                  f'<origin xyz="{" ".join(repr(float(v)) for v in off)}" rpy="0.3 -0.2 0.5"/></joint>')
    return '<robot name="prismatic">' + "".join(links) + "".join(joints) + "</robot>"


WRIST = [[0.5, 0.1, 0.8]] * 3
PRISMATIC_ARMS = {  # name: (kinds, points, axes, tool, the summary, solutions)
    "cylindrical": ([R, P, P, R, R, R], [[0, 0, 0.1], [0, 0, 0.1], [0, 0, 0.4]] + WRIST, [Z, Z, X, X, Y, X],
                    [0.6, 0.1, 0.8], "IK: RPPRRR, spherical wrist (joints 4-6), prismatic 2 and 3 after revolute 1, "
                    "closed-form IK of the pose: up to 4 solutions", 4),
    "gantry and turntable": ([P, P, R, R, R, R], [[0, 0, 0], [0, 0, 0], [0.2, 0.1, 0]] + WRIST, [X, Z, Z, X, Y, X],
                             [0.6, 0.1, 0.8], "IK: PPRRRR, spherical wrist (joints 4-6), prismatic 1 and 2 before "
                             "revolute 3, closed-form IK of the pose: up to 4 solutions", 4),
    "lift, turn, reach": ([P, R, P, R, R, R], [[0, 0, 0], [0.1, 0, 0], [0, 0.05, 0.3]] + [[0.6, 0.05, 0.3]] * 3,
                          [Z, Z, X, X, Y, X], [0.7, 0.05, 0.3], "IK: PRPRRR, spherical wrist (joints 4-6), prismatic "
                          "1 and 3 about revolute 2, closed-form IK of the pose: up to 4 solutions", 4),
    "rail and arm": ([P, R, R, R, R, R], [[0, 0, 0], [0.1, 0, 0.2], [0.1, 0, 0.5]] + [[0.6, 0.1, 0.8]] * 3,
                     [X, Z, Y, X, Y, X], [0.7, 0.1, 0.8], "IK: PRRRRR, spherical wrist (joints 4-6), prismatic 1, "
                     "axes 2 and 3 meeting, closed-form IK of the pose: up to 8 solutions", 8),
}


@pytest.mark.parametrize("name", list(PRISMATIC_ARMS))
def test_six_joint_arms_with_prismatic_joints_every_solution_within_the_limits(name, tmp_path):
    kinds, points, axes, tool, summary, K = PRISMATIC_ARMS[name]
    path = tmp_path / "arm.urdf"
    path.write_text(prismatic_urdf(kinds, points, axes, tool))
    chain = screwcli.load(str(path), tip="tool")
    assert chain.ik_family().solutions == K
    r = run("info", str(path))
    assert r.exit_code == 0 and summary in " ".join(r.stdout.split()), r.stdout
    q = random_q(chain, 40, seed=len(name))
    T = pin_fk(str(path), chain, q)  # the targets from Pinocchio, not from screw
    s = chain.ik_all(T)
    prismatic = np.array(kinds) == P
    assert s.q.shape[1:] == (K, 6) and np.all(np.isfinite(s.q))
    found = np.any(close(s.q, q[:, None, :], prismatic, 1e-6) & s.valid, axis=-1)
    assert found.all()
    g = pin_fk(str(path), chain, s.q[s.valid])
    Tv = np.broadcast_to(T[:, None], s.q.shape[:2] + (4, 4))[s.valid]
    np.testing.assert_allclose(g[:, :3, 3], Tv[:, :3, 3], rtol=0, atol=2e-9)
    np.testing.assert_allclose(g[:, :3, :3], Tv[:, :3, :3], rtol=0, atol=1e-8)
    lengths = s.q[..., prismatic][s.valid]  # prismatic limits are hard: a length beyond them is not valid
    assert np.all((lengths >= -0.3 - 1e-12) & (lengths <= 0.5 + 1e-12))
    free = chain.ik_all(T, limits=False)
    beyond = free.valid & np.any((free.q[..., prismatic] < -0.3) | (free.q[..., prismatic] > 0.5), axis=-1)
    assert free.valid.sum() == s.valid.sum() + beyond.sum() and beyond.any()
    g = pin_fk(str(path), chain, free.q[beyond])  # ... though the pose is reached there
    np.testing.assert_allclose(g[:, :3, 3], np.broadcast_to(T[:, None], free.q.shape[:2] + (4, 4))[beyond][:, :3, 3],
                               rtol=0, atol=2e-9)


@pytest.mark.parametrize("name", list(PRISMATIC_ARMS))
def test_a_prismatic_arm_keeps_its_branch_labels_along_a_straight_path(name, tmp_path):
    """100 poses on a straight line (0.2 m, the orientation turned 0.5 rad about a random axis, slerp): wherever
    solution ``k`` is regular (the body Jacobian's smallest singular value above 2e-2) and apart from the other
    valid ones (0.3 on every joint), the solution of the next pose nearest it is solution ``k`` again."""
    kinds, points, axes, tool, _, _ = PRISMATIC_ARMS[name]
    path = tmp_path / "arm.urdf"
    path.write_text(prismatic_urdf(kinds, points, axes, tool))
    chain = screwcli.load(str(path), tip="tool")
    prismatic = np.array(kinds) == P
    rng = np.random.default_rng(23)
    followed = 0
    for _ in range(6):
        g0 = chain.fk(random_q(chain, 1, seed=int(rng.integers(1 << 30)))[0])
        R0 = Rotation.from_matrix(g0[:3, :3])
        axis = rng.normal(size=3)
        turn = Rotation.from_rotvec(0.5 * axis / np.linalg.norm(axis))
        u = np.linspace(0.0, 1.0, 100)
        T = np.tile(np.eye(4), (100, 1, 1))
        T[:, :3, :3] = Slerp([0, 1], Rotation.concatenate([R0, R0 * turn]))(u).as_matrix()
        T[:, :3, 3] = g0[:3, 3] + u[:, None] * 0.2 * rng.normal(size=3) / np.sqrt(3)
        s = chain.ik_all(T, limits=False)
        q, v = s.q, s.valid
        K = q.shape[1]

        def apart(a, b):
            d = a - b
            return np.max(np.abs(np.where(prismatic, d, wrap_angle(d))), axis=-1)

        J = chain.jacobian(q.reshape(-1, 6), frame="body").reshape(q.shape[:2] + (6, 6))
        regular = v & (np.linalg.svd(J, compute_uv=False)[..., -1] > 2e-2)
        alone = ~np.any(v[:, None, :] & ~np.eye(K, dtype=bool) & (apart(q[:, :, None], q[:, None, :]) < 0.3), -1)
        step = np.where(v[1:, None, :], apart(q[1:, None, :], q[:-1, :, None]), np.inf)  # (99, K now, K next)
        on = regular[:-1] & alone[:-1] & (step.min(axis=-1) < 0.15)
        assert np.all(np.argmin(step, axis=-1)[on] == np.broadcast_to(np.arange(K), on.shape)[on])
        followed += on.sum()
    assert followed >= 300


@pytest.mark.parametrize("name", ["cylindrical", "lift, turn, reach", "rail and arm"])
def test_a_prismatic_arm_off_by_1e_4_keeps_its_branches(name):
    kinds, points, axes, tool, _, _ = PRISMATIC_ARMS[name]
    w = np.array(axes, dtype=float)
    r = np.array(points, dtype=float)
    home = np.eye(4)
    home[:3, 3] = tool
    ideal = analytic.decompose(w, r, kinds, home)
    rng = np.random.default_rng(15)
    wp = w + 1e-4 * rng.normal(size=w.shape) / np.sqrt(3)
    wp /= np.linalg.norm(wp, axis=-1, keepdims=True)
    rp = r + 1e-4 * rng.normal(size=r.shape) / np.sqrt(3)
    d = analytic.decompose(wp, rp, kinds, home)
    assert d.plan.position == ideal.plan.position and 3e-5 < max(d.family.angle_off, d.family.distance_off) < 1e-3
    prismatic = np.array(kinds) == P
    q = np.where(prismatic, rng.uniform(-0.3, 0.3, (40, 6)), rng.uniform(-np.pi, np.pi, (40, 6)))
    T = expm_fk(wp, rp, kinds, home, q)
    s = analytic.solve(d, T)
    exact = analytic.solve(ideal, expm_fk(w, r, kinds, home, q))
    J = np.array(ideal.true.fk_jacobian(exact.theta.reshape(-1, 6), "body")[1]).reshape(40, -1, 6, 6)
    regular = np.linalg.svd(J, compute_uv=False).min(axis=(-1, -2)) > 1e-2
    assert regular.sum() >= 10  # targets whose every solution is at least 1e-2 from a singularity
    assert np.all(s.valid.sum(-1)[regular] == exact.valid.sum(-1)[regular])
    assert np.any(close(s.theta, q[:, None, :], prismatic, 1e-6) & s.valid, axis=-1)[regular].all()
    g = expm_fk(wp, rp, kinds, home, s.theta[s.valid])
    np.testing.assert_allclose(g, np.broadcast_to(T[:, None], s.theta.shape[:2] + (4, 4))[s.valid], rtol=0, atol=2e-9)


# ---------------------------------------------------------------------------------------------- mimic joints
def mimic_leg(master: str, multiplier: float = 2.0, offset: float = 0.3) -> str:
    """A 3R leg whose knee mimics ``master`` (``side``, a joint off the chain, or ``hip``, on it)."""
    lim = '<limit lower="-1.2" upper="1.2" effort="1" velocity="1"/>'
    return f"""<robot name="mimicleg">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="foot"/><link name="side"/>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="hip" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/>{lim}</joint>
  <joint name="knee" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="{master}" multiplier="{multiplier}" offset="{offset}"/></joint>
  <joint name="ankle" type="fixed"><parent link="l3"/><child link="foot"/><origin xyz="0.35 0 0.05"/></joint>
  <joint name="side" type="revolute"><parent link="base"/><child link="side"/><origin xyz="0 0.2 0"/>
    <axis xyz="1 0 0"/>{lim}</joint>
</robot>"""


def yourdfpy_fk(path, chain, Q):
    """yourdfpy's pose of the tip (it applies the mimic joints itself) for each row of ``Q`` (our variables)."""
    yourdfpy = pytest.importorskip("yourdfpy")
    robot = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
    out = []
    for q in np.reshape(Q, (-1, chain.n)):
        robot.update_cfg(dict(zip(chain.joint_names, q, strict=True)))
        out.append(robot.get_transform(chain.tip, chain.base))
    return np.array(out).reshape(np.shape(Q)[:-1] + (4, 4))


def test_a_mimic_joint_is_solved_in_its_master(tmp_path):
    path = tmp_path / "leg.urdf"
    path.write_text(mimic_leg("side", multiplier=2.0, offset=0.3))
    leg = screwcli.load(str(path), tip="foot")
    assert set(leg.joint_names) == {"yaw", "hip", "side"}  # the knee moves by side's variable
    assert leg.ik_family().matches == "the position"
    q = random_q(leg, 30, seed=11)
    T = yourdfpy_fk(path, leg, q)
    s = leg.ik_all(T, unique=True)
    found = np.any(close(s.q, q[:, None, :], np.zeros(3, bool), 1e-6) & s.valid, axis=-1)
    assert found.all()
    inside = (s.q >= leg.lower - 1e-12) & (s.q <= leg.upper + 1e-12)
    assert inside[s.valid].all()  # side's range, not the knee's own (2 side + 0.3 spans -2.1 .. 2.7)
    g = yourdfpy_fk(path, leg, s.q[s.valid])
    np.testing.assert_allclose(g, np.broadcast_to(T[:, None], s.q.shape[:2] + (4, 4))[s.valid], atol=1e-9)
    r = leg.ik(T, method="analytic")
    assert r.success.all()


def test_mimic_joints_that_move_together_on_the_chain_say_so(tmp_path):
    path = tmp_path / "leg.urdf"
    path.write_text(mimic_leg("hip", multiplier=-1.0, offset=0.0))
    leg = screwcli.load(str(path), tip="foot")
    with pytest.raises(analytic.NoClosedForm, match="'hip' and 'knee' move together"):
        leg.ik_family()
    leg.ik_family({"hip": 0.4})  # held, the rest is a chain of one joint
    q = np.array([0.7, 0.4])
    s = leg.ik_all(leg.fk(q), {"hip": 0.4})
    assert np.any(close(s.q, q, np.zeros(2, bool), 1e-9) & s.valid)

"""chain.ik: random reachable targets on the Panda, the UR5 and the textbook robots are solved within the
limits, and Pinocchio's forward kinematics of every answer is the target; unreachable targets fail cleanly;
the elbow manipulator's numerical solutions are among its eight closed-form ones (tests/textbook.py)."""

from __future__ import annotations

import numpy as np
import pytest
import textbook
from conftest import BUNDLED, erd
from helpers import pin_fk

import screwcli
from screwcli import ScrewError
from screwcli.kinematics import ik
from screwcli.kinematics.subproblems import wrap_angle

pin = pytest.importorskip("pinocchio")

PANDA = erd("panda_description/urdf/panda.urdf")
UR5 = erd("ur_description/urdf/ur5_robot.urdf")


def rotation_angle(R) -> np.ndarray:
    return np.arccos(np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0))


def check_solutions(path, chain, targets, result, tol_p, tol_r=1e-9):
    """Every returned q is within the limits; where solved, Pinocchio puts the tip at the target."""
    assert np.all((result.q >= chain.lower) & (result.q <= chain.upper))
    ok = result.success
    g = pin_fk(path, chain, result.q[ok])
    # the residual Pinocchio sees, with the last digits where its arithmetic differs from ours
    p_err = np.linalg.norm(g[:, :3, 3] - targets[ok][:, :3, 3], axis=-1)
    r_err = rotation_angle(np.swapaxes(g[:, :3, :3], -1, -2) @ targets[ok][:, :3, :3])
    assert np.all(p_err <= tol_p + 1e-13)
    assert np.all(r_err <= tol_r + 1e-7)  # arccos of the trace sees 1e-9 rad only to ~1e-8
    np.testing.assert_array_less(result.position_error[ok], tol_p * (1 + 1e-12))
    np.testing.assert_array_less(result.rotation_error[ok], tol_r * (1 + 1e-12))


def reachable(chain, n: int, seed: int):
    rng = np.random.default_rng(seed)
    Q = rng.uniform(chain.lower, chain.upper, (n, chain.n))
    return Q, chain.fk(Q)


@pytest.fixture(scope="module")
def panda():
    return screwcli.load(PANDA, tip="panda_hand")


@pytest.fixture(scope="module")
def ur5():
    return screwcli.load(UR5, tip="tool0")


@pytest.mark.parametrize("name, n", [("panda", 200), ("ur5", 100)])
def test_random_reachable_targets_are_solved_within_limits(name, n, request):
    chain = request.getfixturevalue(name)
    path = PANDA if name == "panda" else UR5
    _, T = reachable(chain, n, seed=1)
    r = chain.ik(T)
    assert r.q.shape == (n, chain.n) and r.success.shape == (n,) and r.iterations.dtype.kind == "i"
    assert r.success.mean() >= 0.99, r.success.mean()
    tol_p, _ = ik.tolerances(chain)
    assert tol_p == 1e-9 * max(1.0, ik.size(chain))
    check_solutions(path, chain, T, r, tol_p)


@pytest.mark.parametrize("name", ["elbow", "stanford", "scara", "planar_2r", "collinear_2r"])
def test_textbook_robots_reach_their_own_poses(name):
    book = textbook.ROBOTS[name]
    path = str(BUNDLED / book.urdf)
    chain = screwcli.load(path, base=book.base, tip=book.tip)
    _, T = reachable(chain, 30, seed=2)
    r = chain.ik(T)
    assert r.success.all()
    np.testing.assert_allclose(book.fk(r.q), T, atol=1e-8, rtol=0)  # the book's closed form agrees too
    check_solutions(path, chain, T, r, ik.tolerances(chain)[0])


def test_elbow_numerical_solutions_are_among_the_closed_form_ones():
    chain = screwcli.load("elbow")
    Q, T = reachable(chain, 40, seed=3)
    closed, valid = textbook.elbow_ik(T)
    r = chain.ik(T)
    assert r.success.all()
    same = np.all(np.abs(wrap_angle(closed - r.q[:, None, :])) < 1e-6, axis=-1) & valid
    assert same.any(axis=1).all()


def test_elbow_all_eight_solutions_are_found_from_restarts():
    """Solving one target from many starts finds the closed form's solutions within the limits."""
    chain = screwcli.load("elbow")
    q = np.array([0.3, -0.5, 1.1, 0.4, 0.8, -0.6])
    target = chain.fk(q)
    found = ik.distinct(chain, target, restarts=60)
    closed, valid = textbook.elbow_ik(target)
    inside = valid & np.all((closed >= chain.lower) & (closed <= chain.upper), axis=-1)
    assert len(found.q) == inside.sum() == 8
    for s in found.q:
        assert np.any(np.all(np.abs(wrap_angle(closed[inside] - s)) < 1e-6, axis=-1))


def test_unreachable_targets_fail_cleanly_with_the_best_answer_within_limits(panda):
    chain = panda
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.5]  # the Panda reaches about 0.9 m
    _, T = reachable(chain, 3, seed=4)
    T = np.concatenate([T, far[None]])
    r = chain.ik(T, restarts=3)
    np.testing.assert_array_equal(r.success, [True, True, True, False])
    assert np.all((r.q >= chain.lower) & (r.q <= chain.upper))
    assert 1.9 < r.position_error[3] < 2.2  # the arm stretched towards it
    np.testing.assert_allclose(np.linalg.norm(chain.fk(r.q[3])[:3, 3] - far[:3, 3]), r.position_error[3])


def test_fewer_than_six_joints_give_the_least_squares_answer():
    chain = screwcli.load("scara")
    target = chain.fk(np.array([0.3, 0.4, -0.2, -0.1]))
    target[:3, :3] = textbook.rot_x(0.5) @ target[:3, :3]  # a tilt that a SCARA cannot make
    r = chain.ik(target, restarts=2)
    assert not r.success
    assert r.position_error < 1e-9  # the position is still reached
    np.testing.assert_allclose(r.rotation_error, 0.5, atol=1e-9)


def test_position_only(panda):
    chain = panda
    _, T = reachable(chain, 50, seed=5)
    r = chain.ik(T[:, :3, 3], position_only=True)
    assert r.success.all() and np.all(np.isnan(r.rotation_error))
    g = pin_fk(PANDA, chain, r.q)
    assert np.all(np.linalg.norm(g[:, :3, 3] - T[:, :3, 3], axis=-1) <= ik.tolerances(chain)[0] + 1e-13)
    np.testing.assert_array_equal(chain.ik(T, position_only=True).q, r.q)  # a pose gives its position


CUSTOM = """<robot name="mixed">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="e"/>
  <link name="f"/><link name="tool"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
  <joint name="lift" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="0" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.1 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="twin" type="revolute"><parent link="d"/><child link="e"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-4" upper="4" effort="1" velocity="1"/>
    <mimic joint="elbow" multiplier="-0.5" offset="0.1"/></joint>
  <joint name="roll" type="continuous"><parent link="e"/><child link="f"/><origin xyz="0.1 0 0"/>
    <axis xyz="1 0 0"/></joint>
  <joint name="flange" type="fixed"><parent link="f"/><child link="tool"/><origin xyz="0.05 0 0"/></joint>
</robot>
"""


def test_continuous_mimic_and_prismatic_joints(tmp_path):
    path = tmp_path / "mixed.urdf"
    path.write_text(CUSTOM)
    chain = screwcli.load(str(path))
    assert chain.joint_names == ("spin", "lift", "shoulder", "elbow", "roll")
    rng = np.random.default_rng(6)
    Q = rng.uniform([-3, 0, -1.5, -2, -3], [3, 0.5, 1.5, 2, 3], (40, 5))
    T = chain.fk(Q)
    r = chain.ik(T)
    assert r.success.all()
    cont = [0, 4]
    assert np.all((r.q[:, cont] > -np.pi) & (r.q[:, cont] <= np.pi))
    assert np.all((r.q[:, 1:4] >= chain.lower[1:4]) & (r.q[:, 1:4] <= chain.upper[1:4]))
    np.testing.assert_allclose(chain.fk(r.q), T, atol=1e-8)
    # Pinocchio parses the mimic joint as a joint of its own: set it from the master
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    for q, t in zip(r.q, T, strict=True):
        qp = pin.neutral(model)
        for name, value in [("spin", q[0]), ("roll", q[4])]:
            i = model.joints[model.getJointId(name)].idx_q
            qp[i : i + 2] = np.cos(value), np.sin(value)
        for name, value in [("lift", q[1]), ("shoulder", q[2]), ("elbow", q[3]), ("twin", -0.5 * q[3] + 0.1)]:
            qp[model.joints[model.getJointId(name)].idx_q] = value
        pin.framesForwardKinematics(model, data, qp)
        np.testing.assert_allclose(data.oMf[model.getFrameId("tool")].homogeneous, t, atol=1e-8)


@pytest.mark.slow  # the numeric solver four ways
def test_the_answer_does_not_depend_on_batch_size_or_threads(monkeypatch, ur5):
    """The numeric solver (the UR5 has a closed form, which chain.ik would use by default)."""
    chain = ur5
    _, T = reachable(chain, 24, seed=7)
    whole = chain.ik(T, method="numeric")
    monkeypatch.setattr(ik, "CHUNK", 7)  # several chunks, on the thread pool
    monkeypatch.setenv("SCREW_THREADS", "2")
    parts = chain.ik(T, method="numeric")
    monkeypatch.setenv("SCREW_THREADS", "1")
    single = [chain.ik(t, method="numeric") for t in T[:6]]
    for a in (parts,):
        np.testing.assert_array_equal(a.q, whole.q)
        np.testing.assert_array_equal(a.iterations, whole.iterations)
    for i, s in enumerate(single):
        np.testing.assert_array_equal(s.q, whole.q[i])
        assert s.q.shape == (chain.n,) and s.success.shape == ()
    other = chain.ik(T, seed=1, method="numeric")
    assert not np.array_equal(other.iterations, whole.iterations)  # another seed: other restarts


def test_q0_and_tolerances(ur5):
    chain = ur5
    Q, T = reachable(chain, 5, seed=8)
    r = chain.ik(T, Q + 0.01, method="numeric")  # a start near the answer: a few Newton steps
    assert r.success.all() and np.all(r.iterations <= 10)
    np.testing.assert_allclose(r.q, Q, atol=1e-6)
    loose = chain.ik(T, Q + 0.01, tol=1e-4, method="numeric")
    assert np.all(loose.iterations <= r.iterations)
    assert ik.tolerances(chain, (1e-3, 1e-2)) == (1e-3, 1e-2)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"target": np.eye(3)}, r"\(\.\.\., 4, 4\)"),
        ({"target": [0.3, 0.1, 0.5]}, "position_only"),
        ({"target": np.full((4, 4), np.nan)}, "nan"),
        ({"target": np.diag([2.0, 1, 1, 1])}, "rigid"),
        ({"target": np.eye(4), "tol": -1}, "tol"),
        ({"target": np.eye(4), "tol": (1e-3,)}, "tol"),
        ({"target": np.eye(4), "restarts": -1}, "restarts"),
        ({"target": np.eye(4), "max_iter": 0}, "max_iter"),
        ({"target": np.eye(4), "q0": [0, 0]}, "6 joint values"),
        ({"target": np.eye(4)[None].repeat(3, 0), "q0": np.zeros((2, 6))}, "q0"),
        ({"target": [[1, 2]], "position_only": True}, r"\(\.\.\., 3\)"),
    ],
)
def test_bad_arguments(kwargs, message, ur5):
    with pytest.raises(ScrewError, match=message):
        ur5.ik(**kwargs)


def test_starts_are_seeded_within_the_limits_and_the_same_for_every_call(panda):
    S = ik.starts(panda, 12, seed=3)
    assert S.shape == (13, panda.n)
    np.testing.assert_allclose(S[0], (panda.lower + panda.upper) / 2)  # the middle of the ranges first
    assert np.all((S >= panda.lower) & (S <= panda.upper))
    np.testing.assert_array_equal(S, ik.starts(panda, 12, seed=3))
    assert not np.array_equal(S[1:], ik.starts(panda, 12, seed=4)[1:])
    np.testing.assert_array_equal(ik.starts(panda, 5, seed=3), S[:6])  # start k does not depend on the count
    spread = np.abs(S[1:] - S[0]) / ((panda.upper - panda.lower) / 2)
    assert spread[0].max() <= 0.25 and spread[-1].max() > 0.25  # the box grows with k


def test_without_limits_a_target_outside_them_is_reached(panda):
    q = (panda.lower + panda.upper) / 2
    q[3] = 0.5  # panda_joint4 beyond its upper limit (-0.0698)
    target = panda.fk(q)
    inside = panda.ik(target, restarts=5)
    assert np.all((inside.q >= panda.lower) & (inside.q <= panda.upper))
    free = panda.ik(target, q + 0.05, limits=False)
    assert free.success and free.q[3] > panda.upper[3]
    np.testing.assert_allclose(panda.fk(free.q), target, atol=1e-9)


def test_distinct_takes_one_target(ur5):
    with pytest.raises(ScrewError, match="one target"):
        ik.distinct(ur5, np.eye(4)[None].repeat(2, 0))
    far = np.eye(4)
    far[:3, 3] = [3.0, 0, 0]
    assert len(ik.distinct(ur5, far, restarts=2).q) == 0  # nothing reached: no solutions

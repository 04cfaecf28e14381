"""IK-Geo's 1-D search families (screwcli.kinematics.search): 6R arms that fit no closed form, with axes 5 and 6
meeting or axes 2 and 3 parallel (tests/sixr.py's SEARCH_GEOMETRIES, and the same arms read from the tool), and a
real one, the xArm6 of pybullet_data (axes 1 and 2 meeting). For random configurations the solution set contains
the configuration that made the target (modulo 2 pi), every solution reproduces the target by Pinocchio's forward
kinematics, every solution the numeric solver finds from many starts is in the set, every solution IK-Geo's own
(Rust) search finds is, and a chain perturbed by 1e-4 still gives the configuration's branch."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import first_fast, pin_fk, run
from sixr import SEARCH_GEOMETRIES, six_joint_urdf

import screwcli
from screwcli.kinematics.subproblems import wrap_angle

pytest.importorskip("pinocchio")
NAMES = list(SEARCH_GEOMETRIES)


def _reversed(points, axes):
    """The same arm's joints listed from the tool (points and axes in the base frame at home): its axis 1 is the
    arm's axis 6, so the family is read from the other end."""
    return list(points)[::-1], [tuple(-np.asarray(a, dtype=float)) for a in axes][::-1]


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    d = tmp_path_factory.mktemp("search")
    out = {}
    for name, (points, axes, _, _) in SEARCH_GEOMETRIES.items():
        for suffix, (p, a) in (("", (points, axes)), ("_reversed", _reversed(points, axes))):
            path = d / f"{name}{suffix}.urdf"
            path.write_text(six_joint_urdf(p, a))
            out[name + suffix] = (path, screwcli.load(str(path)))
    return out


def _configs(chain, n, seed):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (n, chain.n))


def _has(qs, q, atol=1e-6):
    return bool(len(qs)) and bool(np.any(np.all(np.abs(wrap_angle(qs - q)) <= atol, axis=-1)))


@pytest.mark.parametrize("name", NAMES)
def test_the_family_is_found_and_named(name, robots):
    _, chain = robots[name]
    f = chain.ik_family()
    assert f.summary.startswith(SEARCH_GEOMETRIES[name][2]) and f.summary.endswith(", up to 16 solutions")
    assert f.solutions == 16 and len(chain.decomposition().branch) == 16
    assert not f.reversed and f.angle_off < 1e-12 and f.distance_off < 1e-12
    r = robots[name + "_reversed"][1].ik_family()
    assert r.reversed and "1-D search" in r.summary


@pytest.mark.parametrize("name", first_fast(NAMES) + first_fast([n + "_reversed" for n in NAMES]))
def test_every_solution_reaches_the_target_and_the_truth_is_among_them(name, robots):
    path, chain = robots[name]
    Q = _configs(chain, 16, 7)
    T = chain.fk(Q)
    s = chain.ik_all(T, unique=True, limits=False)
    assert s.q.shape == (16, 16, 6) and s.valid.shape == (16, 16) and len(s.branch) == 16
    found = 0
    for i in range(len(Q)):
        ok = s.valid[i]
        found += _has(s.q[i][ok], Q[i])
        got = pin_fk(path, chain, s.q[i][ok])
        assert np.allclose(got, T[i], atol=1e-8), i
        # every solution once
        qs = s.q[i][ok]
        diff = np.abs(wrap_angle(qs[:, None] - qs[None])).max(-1) + np.eye(len(qs))
        assert np.all(diff > 1e-6), i
    assert np.all(np.isfinite(s.q))
    # a search can miss a zero where the solution curve turns fast (docs/ik.md: about 1% of random poses, most of
    # them within 0.02 of singular)
    assert found >= len(Q) - 1
    assert s.branch == tuple(f"zero{k + 1}" for k in range(16))


@pytest.mark.parametrize("name", first_fast(NAMES))  # test-fast: the first arm
def test_the_numeric_solver_from_many_starts_finds_nothing_more(name, robots):
    _, chain = robots[name]
    Q = _configs(chain, 3, 11)
    T = chain.fk(Q)
    s = chain.ik_all(T, unique=True, limits=False)
    starts = np.random.default_rng(3).uniform(-np.pi, np.pi, (40, 6))
    for i in range(len(Q)):
        r = chain.ik(np.broadcast_to(T[i], (40, 4, 4)), starts, method="numeric", limits=False)
        ours = s.q[i][s.valid[i]]
        found = r.q[r.success]
        assert len(found) > 20
        for q in found:
            assert _has(ours, q, 1e-5), (i, q)


@pytest.mark.parametrize("name", first_fast(NAMES))  # test-fast: the first arm
def test_ik_geo_finds_nothing_more(name, robots):
    """IK-Geo's own search (the Rust crate's Python bindings, PyPI ik-geo): its solutions reach the pose only to
    about 1e-4 (sampled, not refined), so each one that reaches it within 1e-3 is taken to the solution it is near
    by the numeric solver started there, and that must be one of ours."""
    ik_geo = pytest.importorskip("ik_geo", reason="the ik-geo test extra (Linux, Python 3.10-3.12)")
    _, chain = robots[name]
    points, axes, _, ctor = SEARCH_GEOMETRIES[name]
    P = np.asarray(points, dtype=float)
    H = np.asarray(axes, dtype=float)
    H /= np.linalg.norm(H, axis=-1, keepdims=True)
    p = np.vstack([P[0], np.diff(P, axis=0), np.zeros(3)])  # IK-Geo's offsets p_01 .. p_6T
    robot = getattr(ik_geo.Robot, ctor)(H.tolist(), p.tolist())
    Q = _configs(chain, 20, 5)
    T = chain.fk(Q)
    s = chain.ik_all(T, unique=True, limits=False)
    theirs_total = 0
    for i in range(len(Q)):
        # the bindings read the rotation column-major: its transpose is the target's
        sols = robot.get_ik(np.ascontiguousarray(T[i, :3, :3].T), T[i, :3, 3])
        qs = np.array([q for q, _ in sols]).reshape(-1, 6)
        if not len(qs):
            continue
        g = chain.fk(qs)
        err = np.linalg.norm(g[:, :3, 3] - T[i, :3, 3], axis=-1) + np.linalg.norm(g[:, :3, :3] - T[i, :3, :3],
                                                                                     axis=(-1, -2))
        ours = s.q[i][s.valid[i]]
        near = qs[err < 1e-3]
        if not len(near):
            continue
        r = chain.ik(np.broadcast_to(T[i], (len(near), 4, 4)), near, method="numeric", limits=False)
        for q0, q in zip(near[r.success], r.q[r.success], strict=True):
            theirs_total += 1
            assert _has(ours, q, 1e-6), (i, q0, q)
    assert theirs_total >= 10


@pytest.mark.parametrize("name", first_fast(NAMES))  # test-fast: the first arm
def test_a_chain_perturbed_by_1e_4_keeps_the_branches(name, robots, tmp_path):
    points, axes, summary, _ = SEARCH_GEOMETRIES[name]
    rng = np.random.default_rng(17)
    P = np.asarray(points, dtype=float) + rng.uniform(-1e-4, 1e-4, (6, 3))
    A = np.asarray(axes, dtype=float)
    A = A / np.linalg.norm(A, axis=-1, keepdims=True) + rng.uniform(-1e-4, 1e-4, (6, 3))
    path = tmp_path / "perturbed.urdf"
    path.write_text(six_joint_urdf(P, A / np.linalg.norm(A, axis=-1, keepdims=True)))
    chain = screwcli.load(str(path))
    f = chain.ik_family()
    assert f.summary.startswith(summary) and 1e-6 < max(f.angle_off, f.distance_off) < 1e-3
    Q = _configs(chain, 12, 23)
    T = chain.fk(Q)
    s = chain.ik_all(T, unique=True, limits=False)
    found = 0
    for i in range(len(Q)):
        ok = s.valid[i]
        found += _has(s.q[i][ok], Q[i], 1e-6)
        assert np.allclose(pin_fk(path, chain, s.q[i][ok]), T[i], atol=1e-8), i
    assert found >= len(Q) - 1
    # every branch: as many solutions as the ideal arm has for the same targets (1e-4 moves each a little)
    ideal = robots[name][1].ik_all(T, unique=True, limits=False)
    assert np.sum(s.valid.sum(-1) != ideal.valid.sum(-1)) <= 1


def test_auto_answers_one_target_numerically_and_analytic_by_the_search(robots):
    _, chain = robots["meet_56"]
    Q = _configs(chain, 4, 29)
    T = chain.fk(Q)
    auto = chain.ik_detailed(T)
    assert set(auto.method) == {"numeric"} and auto.success.all()
    closed = chain.ik_detailed(T, method="analytic")
    assert set(closed.method) == {"analytic"} and closed.success.all()
    assert all(b.startswith("zero") for b in closed.branch)


def test_screw_info_and_ik_all_name_the_family(robots):
    path, chain = robots["parallel_23"]
    r = run("info", path)
    assert r.exit_code == 0
    assert "IK: 6R, axes 2 and 3 parallel: 1-D search over joint 1" in " ".join(r.stdout.split())
    T = chain.fk([1.1, 0.6, -0.5, 0.3, 1.3, -0.8])
    r = run("ik", path, "--matrix", *[repr(float(v)) for v in T.ravel()], "--all", "--unique", "--json")
    assert r.exit_code == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(rows) >= 2 and all(row["method"] == "analytic" and row["branch"].startswith("zero") for row in rows)
    assert any(np.allclose(row["q"], [1.1, 0.6, -0.5, 0.3, 1.3, -0.8], atol=1e-6) for row in rows)


def _xarm6():
    pybullet_data = pytest.importorskip("pybullet_data")
    path = Path(pybullet_data.getDataPath()) / "xarm" / "xarm6_robot.urdf"
    if not path.exists():
        pytest.skip("pybullet_data has no xarm6_robot.urdf")
    return path, screwcli.load(str(path))


@pytest.mark.slow  # a long search on a real arm
def test_a_real_arm_the_xarm6_falls_to_the_search():
    path, chain = _xarm6()
    # two searches fit (axes 1 and 2 and axes 4 and 5 meeting; axes 2 and 3 parallel): both run, merged
    assert chain.ik_family().summary == ("6R, axes 1 and 2 meeting and 4 and 5 meeting: 1-D search over joint 6 "
                                         "(subproblems 3 and 2); and axes 2 and 3 parallel: 1-D search over joint 1 "
                                         "(subproblem 6), up to 16 solutions")
    lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
    Q = np.random.default_rng(4).uniform(lo, hi, (12, 6))
    T = chain.fk(Q)
    s = chain.ik_all(T, unique=True, limits=False)
    found = 0
    for i in range(len(Q)):
        ok = s.valid[i]
        found += _has(s.q[i][ok], Q[i])
        if ok.any():
            assert np.allclose(pin_fk(path, chain, s.q[i][ok]), T[i], atol=1e-8), i
    assert found == len(Q)  # docs/ik.md: 1 of 300 random poses missed


@pytest.mark.slow  # a long search on a real arm
def test_a_redundant_arm_with_a_joint_locked_the_panda_with_joint_1():
    """The Panda with joint 1 locked: axes 1 and 2 (its joints 2, 3) meet and so do 4 and 5 (its 5, 6): the search
    over joint 6 (its 7) with subproblems 3 and 2, merged with the search of subproblem 5."""
    chain = screwcli.load("panda")
    lock = {"panda_joint1": 0.3}
    f = chain.ik_family(lock)
    assert f.summary.startswith("6R, axes 1 and 2 meeting and 4 and 5 meeting: 1-D search over joint 6 "
                                "(subproblems 3 and 2); and ") and f.reversed
    lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
    Q = np.random.default_rng(8).uniform(lo, hi, (12, 7))
    Q[:, 0] = 0.3
    T = chain.fk(Q)
    s = chain.ik_all(T, lock, unique=True, limits=False)
    found = sum(_has(s.q[i][s.valid[i]], Q[i]) for i in range(len(Q)))
    assert found >= len(Q) - 1  # docs/ik.md: 3% of random poses missed
    g = chain.fk(s.q[s.valid])
    assert np.allclose(g, np.repeat(T, s.valid.sum(-1), axis=0), atol=1e-8)
    assert np.all(s.q[..., 0] == 0.3)


@pytest.mark.parametrize("name", first_fast(NAMES))  # test-fast: the first arm
def test_labels_along_a_straight_path(name, robots):
    """Along 100 poses (6 cm, the orientation kept), while no zero appears or vanishes (the count of solutions
    stays), solution k of one pose is the continuation of solution k of the last (it moves a little): the label
    is the zero's rank in the order of the searched angle. Where two zeros swap that order (meet_23_56's path
    passes two solutions 5e-4 rad apart in joint 1) their labels swap: at most one step in 50."""
    _, chain = robots[name]
    q0 = np.array([0.4, 0.5, -0.6, 0.9, 0.7, -0.3])
    T = np.broadcast_to(chain.fk(q0), (100, 4, 4)).copy()
    T[:, :3, 3] += np.linspace(0.0, 1.0, 100)[:, None] * np.array([0.03, -0.04, 0.03])
    s = chain.ik_all(T, unique=True, limits=False)
    count = s.valid.sum(-1)
    steady = (count[1:] == count[:-1]) & (count[1:] > 0)
    assert steady.sum() >= 80
    both = s.valid[1:] & s.valid[:-1] & steady[:, None]
    jump = np.max(np.abs(wrap_angle(s.q[1:] - s.q[:-1])), axis=-1)
    assert np.sum(np.any(both & (jump >= 0.1), -1)) <= steady.sum() // 50


@pytest.mark.slow  # a long search: labels along a path, as test_labels_along_a_straight_path
def test_a_turn_of_the_target_about_axis_1_keeps_the_labels_of_the_search_over_joint_1(robots):
    _, chain = robots["parallel_23"]
    q = _configs(chain, 6, 31)
    T = chain.fk(q)
    q2 = q.copy()
    q2[:, 0] += 0.7  # the same arm, turned about axis 1 (through the base origin, along z)
    T2 = chain.fk(q2)
    a, b = chain.ik_all(T, unique=True, limits=False), chain.ik_all(T2, unique=True, limits=False)
    assert np.array_equal(a.valid, b.valid)
    d = wrap_angle(b.q - a.q)
    assert np.allclose(d[a.valid][:, 0], 0.7, atol=1e-8) and np.allclose(d[a.valid][:, 1:], 0.0, atol=1e-8)

"""The numeric IK's scheduler (issue #17 item 6): the restarts of the targets still unsolved run together in one
bounded pool, and every target still gets the answer and the iteration count of trying its starts one by one.

The reference here tries the starts of each target one at a time (one-row descents, in order, first success
else the best), the definition the docstring of ``screwcli.kinematics.ik.solve`` promises; the pool is checked
against it for pools of every size down to one row, and for one target at a time."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from conftest import erd

import screwcli
from screwcli import ScrewError
from screwcli.kinematics import ik

PANDA = erd("panda_description/urdf/panda.urdf")


@pytest.fixture(scope="module")
def panda():
    return screwcli.load(PANDA, tip="panda_hand")


def one_by_one(chain, T, restarts, *, position_only=False):
    """``(q, success, iterations)`` of each target from trying its starts in order, one descent at a time."""
    prob = ik._Problem(chain, position_only, True, ik.tolerances(chain), ik.MAX_ITER)
    S = ik.starts(chain, restarts)
    out_q, out_s, out_i = [], [], []
    for t in T:
        best, spent = None, 0
        for s in S:
            q, ok, pe, re, it = ik._descend(prob, t[None], s[None])
            spent += int(it[0])
            bad = ik._badness(prob, pe, re)[0]
            if ok[0]:
                best = (q[0], True)
                break
            if best is None or bad < best[2]:
                best = (q[0], False, bad)
        out_q.append(best[0])
        out_s.append(best[1])
        out_i.append(spent)
    return np.array(out_q), np.array(out_s), np.array(out_i)


def targets(chain, n, seed):
    rng = np.random.default_rng(seed)
    T = chain.fk(rng.uniform(chain.lower, chain.upper, (n, chain.n)))
    far = np.eye(4)
    far[:3, 3] = [2.0, 0.0, 0.4]  # out of reach: every start fails, the best one is kept
    return np.concatenate([T, far[None]])


@pytest.fixture(scope="module")
def reference(panda):
    T = targets(panda, 14, seed=11)
    return T, one_by_one(panda, T, restarts=6)


@pytest.mark.slow  # many starts one by one
@pytest.mark.parametrize("chunk, width", [(8192, 32), (5, 3), (2, 1)])
def test_the_pool_gives_the_answers_of_trying_starts_one_by_one(panda, reference, monkeypatch, chunk, width):
    T, (want_q, want_s, want_i) = reference
    monkeypatch.setattr(ik, "CHUNK", chunk)
    monkeypatch.setattr(ik, "WIDTH", width)
    r = panda.ik(T, restarts=6)
    assert not want_s[-1] and want_s[:-1].sum() >= 12  # some need restarts, one never succeeds
    np.testing.assert_array_equal(r.success, want_s)
    np.testing.assert_array_equal(r.q, want_q)
    np.testing.assert_array_equal(r.iterations, want_i)


def test_position_only_through_the_pool(panda, monkeypatch):
    T = targets(panda, 6, seed=12)[:, :3, 3]
    want_q, want_s, want_i = one_by_one(panda, T, restarts=3, position_only=True)
    monkeypatch.setattr(ik, "CHUNK", 4)
    r = panda.ik(T, restarts=3, position_only=True)
    np.testing.assert_array_equal(r.q, want_q)
    np.testing.assert_array_equal(r.iterations, want_i)


def test_a_target_alone_gets_its_answer_in_any_batch(panda):
    T = targets(panda, 9, seed=13)
    whole = panda.ik(T, restarts=8)
    for i in (0, 4, 9):
        alone = panda.ik(T[i], restarts=8)
        np.testing.assert_array_equal(alone.q, whole.q[i])
        assert alone.iterations == whole.iterations[i]
    shuffled = panda.ik(T[::-1], restarts=8)
    np.testing.assert_array_equal(shuffled.q, whole.q[::-1])


@pytest.mark.slow  # a long search: 740 restarts
def test_memory_does_not_grow_with_the_restarts(panda):
    far = np.eye(4)
    far[:3, 3] = [2.0, 0.0, 0.4]

    def peak(restarts):
        tracemalloc.start()
        r = panda.ik(far, restarts=restarts, max_iter=1)
        p = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert not r.success and r.iterations == restarts + 1
        return p

    small, large = peak(40), peak(700)
    assert large < 1.5 * small + 200_000, (small, large)


def test_counts_are_bounded(panda):
    with pytest.raises(ScrewError, match="restarts must be at most 1,000,000"):
        panda.ik(np.eye(4), restarts=10**6 + 1)
    with pytest.raises(ScrewError, match="max_iter must be at most"):
        panda.ik(np.eye(4), max_iter=10**9)
    with pytest.raises(ScrewError, match="restarts must be a whole number"):
        panda.ik(np.eye(4), restarts=2.0)


NO_VARIABLES = """<robot name="rigid"><link name="a"/><link name="b"/>
  <joint name="weld" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0.1 0 0.2"/></joint></robot>"""


def test_a_chain_without_variables(tmp_path):
    path = tmp_path / "rigid.urdf"
    path.write_text(NO_VARIABLES)
    chain = screwcli.load(str(path))
    assert chain.n == 0
    home = chain.home
    other = home.copy()
    other[0, 3] += 1.0
    r = chain.ik(np.stack([home, other]))
    assert r.q.shape == (2, 0) and r.success.tolist() == [True, False] and r.iterations.tolist() == [0, 0]
    assert len(ik.distinct(chain, home).q) == 1
    assert len(ik.distinct(chain, other).q) == 0

"""The numeric solver of a redundant arm seeded from closed forms of the chain with one joint locked (#17 item 4:
``Chain._seeded_ik``, which ``auto`` does not use, since it was measured slower; tests/benchmarks/bench_ik.py times
it). On random reachable Panda and iiwa targets: every target is solved, each answer reaches its target by
Pinocchio's forward kinematics and is within the limits, the targets the first start misses are seeded by
closed-form solutions that reach them (by Pinocchio too), and a chain with nothing to lock says so."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import erd
from helpers import pin_fk
from iiwa import iiwa_urdf

import screwcli
from screwcli.kinematics import analytic, ik

pytest.importorskip("pinocchio")

PANDA = erd("panda_description/urdf/panda.urdf")


@pytest.fixture(scope="module")
def iiwa_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("iiwa") / "iiwa14.urdf"
    path.write_text(iiwa_urdf())
    return path


def reached(path, chain, q, T):
    """Pinocchio's FK of ``q`` meets the targets to the solver's tolerance (position and rotation)."""
    tol_p, tol_r = ik.tolerances(chain)
    g = pin_fk(path, chain, q)
    position = np.linalg.norm(g[:, :3, 3] - T[:, :3, 3], axis=-1)
    c = np.clip((np.einsum("nij,nij->n", g[:, :3, :3], T[:, :3, :3]) - 1.0) / 2.0, -1.0, 1.0)
    return (position <= 10 * tol_p) & (np.arccos(c) <= 1e-6)


@pytest.mark.parametrize("robot", ["panda", "iiwa"])
def test_seeded_solve_reaches_random_targets_within_the_limits(robot, iiwa_path):
    path = PANDA if robot == "panda" else iiwa_path
    chain = screwcli.load(path, tip="panda_hand" if robot == "panda" else "iiwa_link_ee")
    rng = np.random.default_rng(3)
    T = chain.fk(rng.uniform(chain.lower, chain.upper, (60 if robot == "panda" else 300, chain.n)))
    first = chain.ik(T, method="numeric", restarts=0)
    assert (~first.success).sum() >= 3  # some targets are seeded
    joint = chain._seed_joint(analytic.DECOMPOSITION_TOL)
    assert joint == ("panda_joint7" if robot == "panda" else "iiwa_joint_7")
    r = chain._seeded_ik(T)
    assert r.success.all()
    assert np.all((r.q >= chain.lower) & (r.q <= chain.upper))
    assert reached(path, chain, r.q, T).all()
    # the seeds of the targets the first start misses: closed-form solutions of the locked chain, reaching them
    todo = np.flatnonzero(~first.success)
    seeds = chain._locked_seeds(T[todo], np.broadcast_to(chain._centre(), (todo.size, chain.n)), joint,
                                analytic.DECOMPOSITION_TOL, {})
    exact = reached(path, chain, seeds, T[todo])
    assert exact.mean() >= 0.5
    assert np.all((seeds >= chain.lower) & (seeds <= chain.upper))
    i = chain.joint_names.index(joint)
    lo, hi = chain.lower[i], chain.upper[i]
    values = 0.5 * (lo + hi) + (hi - lo) / 6 * np.array([0, 1, -1, 2, -2])
    assert np.all(np.min(np.abs(seeds[exact][:, i, None] - values), axis=-1) <= 1e-12)  # held at a lock value
    # a target the first start reaches keeps the numeric answer
    np.testing.assert_array_equal(r.q[first.success], first.q[first.success])


def test_a_chain_with_nothing_to_lock_says_so():
    ur5 = screwcli.load("ur5")  # six joints: not redundant
    assert ur5._seed_joint(analytic.DECOMPOSITION_TOL) is None
    with pytest.raises(analytic.NoClosedForm, match="leaves a closed form"):
        ur5._seeded_ik(ur5.fk(np.zeros(6)))

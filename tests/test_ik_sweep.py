"""A swept joint (chain.ik_all(sweep=...), screw ik --sweep NAME[:N]): the joint held in turn at N values over its
limits and the closed form solved at each. Checked on the Panda with joint 7 swept (a spherical shoulder at every
value) by Pinocchio's forward kinematics; the swept value is each solution's own joint value. And singular
targets' free joints (IKSolutions.free_joints, JSON free_joints): those Pinocchio's Jacobian moves in its null
space there (the elbow manipulator's wrist joints 4 and 6 where their axes align)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import fails, pin_fk, run

import screwcli
from screwcli import ScrewError
from screwcli.kinematics.subproblems import wrap_angle
from screwcli.model import robots

pytest.importorskip("pinocchio")

J7 = "panda_joint7"


@pytest.fixture(scope="module")
def panda():
    return screwcli.load("panda")


def test_panda_with_joint_7_swept_has_a_spherical_shoulder_at_every_value(panda):
    name, values = panda.sweep_values((J7, 8))
    i = panda.joint_names.index(J7)
    np.testing.assert_allclose(values, np.linspace(panda.lower[i], panda.upper[i], 8))
    assert all(panda.ik_family({J7: v}).name == "spherical shoulder" for v in values)
    rng = np.random.default_rng(3)
    q = rng.uniform(panda.lower, panda.upper, (6, 7)) * 0.8
    q[:, i] = values[rng.integers(0, 8, 6)]  # made at one of the swept values: it is among the solutions
    T = pin_fk(robots.lookup("panda").path, panda, q)
    s = panda.ik_all(T, sweep=(J7, 8), unique=True)
    K = len(s.branch)
    assert s.q.shape == (6, K, 7) and s.sweep_value.shape == (K,) and K == 8 * panda.ik_family({J7: 0}).solutions
    np.testing.assert_array_equal(s.q[..., i], np.broadcast_to(s.sweep_value, (6, K)))  # each slot's value
    assert set(s.sweep_value) == set(values)
    found = np.any(np.all(np.abs(wrap_angle(s.q - q[:, None])) <= 1e-6, axis=-1) & s.valid, axis=-1)
    assert found.all()
    g = pin_fk(robots.lookup("panda").path, panda, s.q[s.valid])
    np.testing.assert_allclose(g, np.broadcast_to(T[:, None], (6, K, 4, 4))[s.valid], rtol=0, atol=2e-9)
    # more than the one value reaches a target: the redundancy sampled
    assert max(len(set(s.sweep_value[s.valid[t]])) for t in range(6)) > 1
    r = panda.ik_detailed(T, sweep=(J7, 8))
    assert r.success.all() and set(r.method) == {"analytic"}
    np.testing.assert_array_equal(r.sweep_value, r.q[:, i])


def test_bad_sweeps_are_refused(panda):
    T = panda.fk(np.zeros(7))
    for sweep, message in (("panda_joint", "did you mean"), ((J7, 0), "whole number from 1"),
                           ((J7, 2.5), "whole number"), (42, r"a joint name or \(name, count\)")):
        with pytest.raises(ScrewError, match=message):
            panda.ik_all(T, sweep=sweep)
    with pytest.raises(ScrewError, match="locked too"):
        panda.ik_all(T, {J7: 0.1}, sweep=J7)
    with pytest.raises(ScrewError, match="numeric solver moves every joint"):
        panda.ik(T, method="numeric", sweep=J7)


@pytest.mark.slow  # a long search: 33 closed forms, every solution
def test_screw_ik_sweep_lists_every_value_and_says_it_in_json(panda):
    q = np.array([0.1, 0.2, 0.0, -1.5, 0.0, 1.6, 0.0])
    numbers = [repr(float(x)) for x in panda.fk(q).ravel()]
    r = run("ik", "panda", "--matrix", *numbers, "--sweep", f"{J7}:33", "--all", "--json")
    assert r.exit_code == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert len({o["sweep_value"] for o in rows}) > 1
    assert all(o["q"][6] == o["sweep_value"] and o["method"] == "analytic" for o in rows)
    np.testing.assert_allclose(pin_fk(robots.lookup("panda").path, panda, [o["q"] for o in rows]),
                               np.broadcast_to(panda.fk(q), (len(rows), 4, 4)), atol=2e-9)
    one = json.loads(run("ik", "panda", "--matrix", *numbers, "--sweep", J7, "--json").stdout)
    assert one["success"] and one["sweep_value"] == one["q"][6]
    fails("ik", "panda", "--matrix", *numbers, "--sweep", f"{J7}:x", match="N must be a whole number")
    fails("ik", "panda", "--matrix", *numbers, "--sweep", "panda_joint9", match="did you mean")
    fails("ik", "panda", "--matrix", *numbers, "--sweep", J7, "--method", "numeric", match="--method numeric")


# ---------------------------------------------------------------------------------------------- singular targets
def pin_jacobian(path, chain, q):
    """Pinocchio's Jacobian of the tip (LOCAL: the body Jacobian), for ``q`` (the chain's variables)."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    qp = pin.neutral(model)
    for name, value in zip(chain.joint_names, q, strict=True):
        qp[model.joints[model.getJointId(name)].idx_q] = value
    fid = model.getFrameId(chain.tip, pin.BODY)
    J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL)
    cols = [model.joints[model.getJointId(name)].idx_v for name in chain.joint_names]
    return J[:, cols]


@pytest.mark.parametrize("name, q, free", [
    ("elbow", [0.3, 0.4, 0.5, 0.2, np.pi / 2, 0.1], {"wrist1", "wrist3"}),  # axes 4 and 6 aligned (MLS 3.2)
    ("ur5_limited", [0.3, -1.2, 1.4, -0.5, 0.0, 0.2], None),  # axes 2, 3, 4 and 6 parallel
    ("a1", [0.1, 0.4, 0.0], {"FL_thigh_joint", "FL_calf_joint"}),  # the leg stretched: a 3R position stage
])
def test_singular_targets_say_which_joints_are_free(name, q, free):
    chain = screwcli.load(name)
    T = chain.fk(np.array(q))
    s = chain.ik_all(T, unique=True, limits=False)
    assert s.singular.any() and np.isfinite(s.q).all() and s.free_joints.shape == s.q.shape
    assert not s.free_joints[~s.singular].any()  # free joints only where singular
    path = robots.lookup(name).path
    for k in np.flatnonzero(s.singular & s.valid):
        names = {j for j, f in zip(chain.joint_names, s.free_joints[k], strict=True) if f}
        if free is not None:
            assert names == free
        # Pinocchio's Jacobian there: the free joints are those its null space moves
        J = pin_jacobian(path, chain, s.q[k])
        if name == "a1":
            J = J[:3]  # the leg solves its foot's position: the rows it matches
        _, S, Vt = np.linalg.svd(J)
        null = Vt[np.flatnonzero(np.concatenate([S, np.zeros(len(Vt) - len(S))]) <= 1e-6 * S[0])]
        assert len(null) >= 1
        moved = {j for j, share in zip(chain.joint_names, np.sum(null ** 2, axis=0), strict=True) if share >= 1e-2}
        assert names == moved
    if name == "a1":
        return  # its calf cannot stretch within its limits: the command line would answer numerically
    r = run("ik", name, "--matrix", *[repr(float(x)) for x in T.ravel()], "--json")
    o = json.loads(r.stdout)
    assert o["method"] == "analytic" and o["singular"] and o["free_joints"] and set(o["free_joints"]) <= set(
        chain.joint_names)
    regular = json.loads(run("ik", "elbow", "--position", "0.1", "0.5", "0.3", "--rpy", "0.1", "0.2", "0.3",
                             "--json").stdout)
    assert regular["singular"] is False and regular["free_joints"] == []


def test_free_joints_are_those_of_the_svd_null_space():
    """analytic.free_joints reads a rank-5 Jacobian from its cofactors where that is sure to agree with the SVD:
    against numpy's SVD (the rule of docs/ik.md) on random 6 x 6 matrices of rank 6, 5 (a column a combination
    of others, up to a perturbation) and 4, columns of very different lengths."""
    from screwcli.kinematics import analytic

    rng = np.random.default_rng(7)
    M = 3000
    J = rng.standard_normal((M, 6, 6)) * 10.0 ** rng.uniform(-1, 0.5, (M, 1, 6))
    rows = np.arange(M)
    for drop in range(2):  # column k a combination of some of the others (rank 5), then a second one (rank 4)
        k = rng.integers(0, 6, M)
        coef = rng.standard_normal((M, 6)) * (rng.uniform(0, 1, (M, 6)) < 0.5)
        coef[rows, k] = 0.0
        noise = rng.standard_normal((M, 6)) * 10.0 ** rng.uniform(-16, -5, (M, 1))
        pick = rows if drop == 0 else rows[rng.uniform(0, 1, M) < 0.3]
        J[pick, :, k[pick]] = (np.einsum("mrc,mc->mr", J, coef) + noise)[pick]
    J[:100] = rng.standard_normal((100, 6, 6))  # full rank, flagged singular all the same: the smallest direction
    _, S, Vt = np.linalg.svd(J)
    null = S <= 1e-6 * S[:, :1]
    null[:, -1] = True
    expected = np.einsum("lk,lkj->lj", null.astype(float), Vt ** 2) >= 1e-2
    got = analytic.free_joints(J, np.ones(M, dtype=bool))
    assert np.array_equal(got, expected)
    assert not analytic.free_joints(J, np.zeros(M, dtype=bool)).any()
    # and the cofactors (not the SVD they fall back on) answered most of them, those among them too
    free, sure = analytic._free_cofactors(np.ascontiguousarray(np.moveaxis(J, 0, -1)))
    assert sure.mean() > 0.5 and np.array_equal(free[sure], expected[sure])

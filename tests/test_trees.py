"""Chains between any two links of a tree, and several tips at once, against Pinocchio and finite differences.

The reference for a chain from link A to link B is Pinocchio's ``oMf[A]^-1 oMf[B]``; its Jacobians are derived
here from Pinocchio's WORLD frame Jacobians of A and B alone (never from screw's code):

- spatial (velocity of B relative to A, in A's frame): ``J^s = Ad_{oMf[A]^-1} (J^W_B - J^W_A)``;
- body: ``J^b = Ad_{g_AB}^-1 J^s``;
- hybrid: ``[[I, -hat(p_AB)], [0, I]] J^s`` (the velocity of B's origin, and omega, in A's axes).

Adjoints come from Pinocchio's ``SE3.action`` (tests/tree_oracle.py, which tests/test_cli_trees.py shares).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import erd
from tree_oracle import ANYMAL, SOLO, pin_columns, pin_model, pin_q, reference

import screwcli
from screwcli.model import loader
from screwcli.model.chain import Chain
from screwcli.model.source import read_source

pin = pytest.importorskip("pinocchio")

TALOS = "talos_data/robots/talos_full_v2.urdf"
G1 = "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf"
ALLEGRO = "allegro_hand_description/urdf/allegro_right_hand.urdf"
PANDA = "panda_description/urdf/panda.urdf"

# (robot, base, tip): hand to hand, foot to hand, camera to foot, tip above the base, finger to finger, mimics
PAIRS = [
    (TALOS, "gripper_left_fingertip_1_link", "gripper_right_fingertip_3_link"),  # mimics on both sides
    (TALOS, "left_sole_link", "gripper_right_base_link"),
    (TALOS, "rgbd_optical_frame", "right_sole_link"),
    (TALOS, "gripper_left_base_link", "torso_2_link"),  # the tip is an ancestor of the base: every joint climbed
    (G1, "left_hand_index_1_link", "right_hand_thumb_2_link"),
    (G1, "left_ankle_roll_link", "head_link"),
    (SOLO, "FL_FOOT", "HR_FOOT"),
    (SOLO, "HL_FOOT", "base_link"),
    (ANYMAL, "LF_FOOT", "RH_FOOT"),
    (ANYMAL, "imu_link", "LH_FOOT"),
    (ALLEGRO, "link_3.0_tip", "link_15.0_tip"),
    (ALLEGRO, "link_7.0_tip", "link_11.0_tip"),
    (PANDA, "panda_leftfinger", "panda_rightfinger"),  # the master climbed, its mimic descended
    (PANDA, "panda_rightfinger", "panda_link3"),  # a mimic climbed, its master off the chain
]


def _ids(pairs):
    return [f"{r.split('/')[0]}:{b}->{t}" for r, b, t in pairs]


def _chain(rel, base, tip):
    return screwcli.load(erd(rel), base=base, tip=tip)




@pytest.mark.slow  # real robots, many configurations each
@pytest.mark.parametrize(("rel", "base", "tip"), PAIRS, ids=_ids(PAIRS))
def test_any_two_links_agree_with_pinocchio(rel, base, tip):
    """fk and the spatial, body and hybrid Jacobians equal Pinocchio's oMf[A]^-1 oMf[B] and its Jacobians."""
    model, data = pin_model(rel)
    chain = _chain(rel, base, tip)
    assert chain.base == base and chain.tip == tip and chain.n > 0
    tree = loader.read_tree(read_source(erd(rel)))
    assert chain.links[1] == tree.parent_joint[base].parent  # the chain climbs from the base
    rng = np.random.default_rng(4)
    for _ in range(3):
        q = rng.uniform(-1.2, 1.2, chain.n)
        qp = pin_q(model, chain, q)
        g, Js, Jb, Jh = reference(model, data, qp, base, tip)
        np.testing.assert_allclose(chain.fk(q), g, atol=1e-12, rtol=0)
        for frame, J in (("spatial", Js), ("body", Jb), ("hybrid", Jh)):
            np.testing.assert_allclose(chain.jacobian(q, frame), pin_columns(model, chain, J), atol=1e-11, rtol=0)


def _vee(M):
    return np.stack([M[..., 0, 3], M[..., 1, 3], M[..., 2, 3], M[..., 2, 1], M[..., 0, 2], M[..., 1, 0]], axis=-1)


@pytest.mark.slow  # real robots, many configurations each
@pytest.mark.parametrize(("rel", "base", "tip"), PAIRS[::2], ids=_ids(PAIRS[::2]))
def test_any_two_links_jacobians_are_derivatives(rel, base, tip):
    """Central differences of fk: J^s = (dg g^-1)^vee, J^b = (g^-1 dg)^vee, hybrid linear rows = dp/dq."""
    chain = _chain(rel, base, tip)
    q = np.random.default_rng(8).uniform(-1, 1, chain.n)
    h = 1e-6
    steps = np.eye(chain.n) * h
    dg = (chain.fk(q + steps) - chain.fk(q - steps)) / (2 * h)
    g = chain.fk(q)
    ginv = np.linalg.inv(g)
    np.testing.assert_allclose(chain.jacobian(q, "spatial"), _vee(dg @ ginv).T, atol=1e-7, rtol=0)
    np.testing.assert_allclose(chain.jacobian(q, "body"), _vee(ginv @ dg).T, atol=1e-7, rtol=0)
    np.testing.assert_allclose(chain.jacobian(q, "hybrid")[:3], dg[:, :3, 3].T, atol=1e-7, rtol=0)


def test_reversed_joints_are_those_between_the_base_and_the_common_ancestor():
    chain = _chain(SOLO, "FL_FOOT", "HR_FOOT")
    assert chain.joint_names == ("FL_KFE", "FL_HFE", "FL_HAA", "HR_HAA", "HR_HFE", "HR_KFE")
    assert [j.reversed for j in chain.joints] == [True] * 3 + [False] * 3
    assert chain.links[0] == "FL_FOOT" and chain.links[-1] == "HR_FOOT" and "base_link" in chain.links
    # the URDF's parent and child are kept; the axis is the URDF's negated (in the base's frame at home)
    down = _chain(SOLO, "base_link", "FL_FOOT")
    up = {j.name: j for j in chain.joints}
    R = np.linalg.inv(down.home)[:3, :3]  # base_link axes -> FL_FOOT axes
    for j in down.joints:
        assert (up[j.name].parent, up[j.name].child) == (j.parent, j.child)
        np.testing.assert_allclose(up[j.name].axis, -R @ np.array(j.axis), atol=1e-15)


def test_limits_keep_the_urdf_sign():
    chain = _chain(SOLO, "FL_FOOT", "HR_FOOT")
    down = _chain(SOLO, "base_link", "FL_FOOT")
    for name, lim in zip(down.joint_names, down.limits, strict=True):
        assert chain.limits[chain.joint_names.index(name)] == lim


def test_unconnected_links_are_refused(tmp_path):
    urdf = ('<robot name="two"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>'
            '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1"/></joint>'
            '<joint name="j2" type="revolute"><parent link="c"/><child link="d"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1"/></joint></robot>')
    path = tmp_path / "two.urdf"
    path.write_text(urdf)
    with pytest.raises(screwcli.ScrewError, match="'b' and 'd' are not connected"):
        screwcli.load(str(path), base="b", tip="d")


def test_a_chain_rebuilt_from_its_dict_keeps_reversed_joints():
    """What a scan's worker rebuilds (Chain.from_dict of to_dict) is the same chain, reversed joints included."""
    first = screwcli.load(erd(SOLO), base="FL_FOOT", tip="HR_FOOT")
    second = Chain.from_dict(json.loads(json.dumps(first.to_dict())))
    assert [j.reversed for j in second.joints] == [j.reversed for j in first.joints]
    q = np.linspace(-1, 1, first.n)
    np.testing.assert_array_equal(second.fk(q), first.fk(q))


def test_leaves_follow_the_default_tip_rules():
    tree = loader.read_tree(read_source(erd(ANYMAL)))
    assert loader.leaf_tips(tree, tree.root) == ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]  # no imu, no inertia
    tree = loader.read_tree(read_source(erd(TALOS)))
    tips = loader.leaf_tips(tree, tree.root)
    assert "imu_link" not in tips and not any("optical" in x for x in tips)
    assert {"left_sole_link", "right_sole_link", "gripper_left_fingertip_1_link"} <= set(tips)


# ---------------------------------------------------------------------------------------------- several tips
MULTI = [
    (SOLO, None, None),  # every foot from the base
    (ANYMAL, "LF_FOOT", ["RF_FOOT", "LH_FOOT", "RH_FOOT"]),  # the other feet from one foot: reversed chains
    (ALLEGRO, None, None),
    (TALOS, "torso_2_link", ["gripper_left_fingertip_1_link", "gripper_right_fingertip_3_link", "left_sole_link"]),
]


@pytest.mark.parametrize(("rel", "base", "tips"), MULTI, ids=[r.split("/")[0] for r, _, _ in MULTI])
def test_several_tips_agree_with_pinocchio(rel, base, tips):
    """Each tip's block of fk and of the Jacobian over the union's variables is Pinocchio's, zero off its chain."""
    model, data = pin_model(rel)
    multi = (screwcli.load(erd(rel), base=base, tip=tips) if tips else
             screwcli.load(erd(rel), base=base, leaves=True))
    assert isinstance(multi, screwcli.MultiChain) and len(multi) == len(tips or multi.tips) > 1
    start = multi.base
    rng = np.random.default_rng(6)
    q = rng.uniform(-1, 1, (2, multi.n))
    g, J = multi.fk_jacobian(q, "body")
    assert g.shape == (2, len(multi), 4, 4) and J.shape == (2, len(multi), 6, multi.n)
    for frame in ("spatial", "body", "hybrid"):
        Jf = multi.jacobian(q, frame)
        for s in range(2):
            for k, chain in enumerate(multi):
                qp = pin_q(model, chain, q[s, multi.columns[k]])
                ref_g, *refs = reference(model, data, qp, start, chain.tip)
                np.testing.assert_allclose(g[s, k], ref_g, atol=1e-12, rtol=0)
                expected = np.zeros((6, multi.n))
                ref_J = refs[("spatial", "body", "hybrid").index(frame)]
                expected[:, multi.columns[k]] = pin_columns(model, chain, ref_J)
                np.testing.assert_allclose(Jf[s, k], expected, atol=1e-11, rtol=0)


def test_the_union_is_base_first_in_the_order_of_the_tips():
    multi = screwcli.load(erd(TALOS), base="torso_2_link", tip=["gripper_left_base_link", "left_sole_link"])
    arm = [f"arm_left_{i}_joint" for i in range(1, 8)]
    leg = [f"leg_left_{i}_joint" for i in range(1, 7)]
    assert multi.joint_names == (*arm, "torso_2_joint", "torso_1_joint", *leg)  # the leg's chain climbs the torso
    assert [j.reversed for j in multi["left_sole_link"].joints] == [True, True] + [False] * 6
    feet = screwcli.load(erd(SOLO), tip=["FL_FOOT", "FR_FOOT"])
    assert feet.joint_names == ("FL_HAA", "FL_HFE", "FL_KFE", "FR_HAA", "FR_HFE", "FR_KFE")
    assert feet.tips == ("FL_FOOT", "FR_FOOT") and feet["FR_FOOT"].tip == "FR_FOOT"
    assert [list(c) for c in feet.columns] == [[0, 1, 2], [3, 4, 5]]


def test_several_tips_refuse_bad_requests():
    with pytest.raises(screwcli.ScrewError, match="tip 'FL_FOOT' is given twice"):
        screwcli.load(erd(SOLO), tip=["FL_FOOT", "FL_FOOT"])
    with pytest.raises(screwcli.ScrewError, match="empty list"):
        screwcli.load(erd(SOLO), tip=[])
    with pytest.raises(screwcli.ScrewError, match="no link named 'FL_FOT'"):
        screwcli.load(erd(SOLO), tip=["FL_FOOT", "FL_FOT"])
    with pytest.raises(screwcli.ScrewError, match="no leaf below 'FL_FOOT' has a moving joint"):
        screwcli.load(erd(SOLO), base="FL_FOOT", leaves=True)
    with pytest.raises(screwcli.ScrewError, match="give tip or leaves=True, not both"):
        screwcli.load(erd(SOLO), tip="FL_FOOT", leaves=True)
    multi = screwcli.load(erd(SOLO), leaves=True)
    with pytest.raises(screwcli.ScrewError, match=r"expected 12 joint values \(FL_HAA, "):
        multi.fk(np.zeros(6))


@pytest.mark.parametrize(("value", "why"), [
    (1e101, "= 1e+101 is beyond ±1e+100 rad, the largest joint value screw takes"),
    (-1e300, "= -1e+300 is beyond ±1e+100 rad"),
    (np.inf, "= inf is not a finite number"),
    (np.nan, "= nan is not a finite number"),
])
def test_a_multichain_refuses_the_joint_values_a_chain_refuses(value, why):
    """MultiChain.check_q takes what Chain.check_q takes: finite values within ±1e100, the one at fault named
    with its configuration, directly and through every method."""
    multi = screwcli.load(erd(SOLO), tip=["FL_FOOT", "FR_FOOT"])
    q = np.zeros((2, multi.n))
    q[1, 4] = value  # FR_HFE, on the second tip's chain only
    expected = re.escape(f"configuration [1]: joint 'FR_HFE' {why}")
    for call in (multi.check_q, multi.fk, multi.jacobian, multi.fk_jacobian):
        with pytest.raises(screwcli.ScrewError, match=expected):
            call(q)
    with pytest.raises(screwcli.ScrewError, match=expected):  # the chain on its own says the same
        multi["FR_FOOT"].check_q(q[:, multi.columns[1]])
    q[1, 4] = -1e100  # the bound itself is taken
    assert multi.check_q(q)[1, 4] == -1e100

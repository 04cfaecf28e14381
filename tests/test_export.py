"""``screw export``: Slist, Blist and M checked by the Modern Robotics package itself (FKinSpace, FKinBody,
JacobianSpace, JacobianBody), against screw's fk and Jacobians and against MLS's closed forms."""

from __future__ import annotations

import json

import modern_robotics as mr
import numpy as np
import pytest
from click.testing import CliRunner
from conftest import BUNDLED, erd
from textbook import ROBOTS

import screwcli
from screwcli.analysis.export import modern_robotics
from screwcli.cli import cli

CHAINS = {
    "panda": (erd("panda_description/urdf/panda.urdf"), "panda_hand"),
    "panda_rightfinger": (erd("panda_description/urdf/panda.urdf"), "panda_rightfinger"),  # mimic, master off chain
    "ur5": (erd("ur_description/urdf/ur5_robot.urdf"), "tool0"),
    "kinova": (erd("kinova_description/robots/kinova.urdf"), "j2s6s200_end_effector"),  # continuous joints
    **{name: (str(BUNDLED / t.urdf), t.tip) for name, t in ROBOTS.items()},
}


def _mr_rows(J):
    """screw's rows (v, omega) -> Modern Robotics' (omega, v), written out here rather than borrowed."""
    return np.vstack([J[3:6], J[0:3]])


def _configs(chain, k=6, seed=1):
    lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, (k, chain.n))


@pytest.mark.parametrize("name", CHAINS)
def test_modern_robotics_reproduces_fk_and_jacobians(name):
    path, tip = CHAINS[name]
    chain = screwcli.load(path, tip=tip)
    e = modern_robotics(chain)
    assert e.Slist.shape == (6, chain.n) and e.Blist.shape == (6, chain.n) and e.joints == chain.joint_names
    for q in _configs(chain):
        g = chain.fk(q)
        np.testing.assert_allclose(mr.FKinSpace(e.M, e.Slist, q), g, atol=1e-12)
        np.testing.assert_allclose(mr.FKinBody(e.M, e.Blist, q), g, atol=1e-12)
        np.testing.assert_allclose(mr.JacobianSpace(e.Slist, q), _mr_rows(chain.jacobian(q, "spatial")), atol=1e-12)
        np.testing.assert_allclose(mr.JacobianBody(e.Blist, q), _mr_rows(chain.jacobian(q, "body")), atol=1e-12)


@pytest.mark.parametrize("name", list(ROBOTS))
def test_modern_robotics_equals_the_closed_forms(name):
    """An oracle that is not screw: MLS's closed-form fk and spatial Jacobian of the textbook robots."""
    t = ROBOTS[name]
    e = modern_robotics(screwcli.load(str(BUNDLED / t.urdf), tip=t.tip))
    np.testing.assert_allclose(e.M, t.home, atol=1e-15)
    np.testing.assert_allclose(e.Slist, _mr_rows(t.twists.T), atol=1e-15)
    rng = np.random.default_rng(2)
    for q in rng.uniform(t.lower, t.upper, (5, t.n)):
        np.testing.assert_allclose(mr.FKinSpace(e.M, e.Slist, q), t.fk(q), atol=1e-12)
        np.testing.assert_allclose(mr.JacobianSpace(e.Slist, q), _mr_rows(t.spatial_jacobian(q)), atol=1e-12)


def test_the_textbook_elbow_axes_by_hand():
    """MLS Example 3.2 (l0 = 0.4, l1 = 0.5, l2 = 0.3): the shoulder's axis is -x through (0, 0, l0), so
    S_2 = (omega, v) = (-1, 0, 0, 0, -l0, 0), and the tool sits at (0, l1 + l2, l0)."""
    e = modern_robotics(screwcli.load("elbow"))
    np.testing.assert_allclose(e.Slist[:, 1], [-1, 0, 0, 0, -0.4, 0], atol=1e-15)
    np.testing.assert_allclose(e.M[:3, 3], [0, 0.8, 0.4], atol=1e-15)


def _urdf(tmp_path, joints: str, links=("a", "b", "c", "d")) -> str:
    body = "".join(f'<link name="{x}"/>' for x in links)
    path = tmp_path / "m.urdf"
    path.write_text(f'<robot name="m">{body}{joints}</robot>')
    return str(path)


LIM = '<limit lower="-3" upper="3" effort="1" velocity="1"/>'


def _joint(name, parent, child, xyz="0 0 0", axis="0 0 1", kind="revolute", extra=""):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>{LIM}{extra}</joint>')


def test_a_mimic_joint_on_its_master_axis_folds_with_multiplier_and_offset(tmp_path):
    """j2 turns about j1's own axis line by -0.5 q + 0.3: one column 0.5 S_1; M includes the offset's turn."""
    path = _urdf(tmp_path, _joint("j1", "a", "b", xyz="0.3 0 0", axis="0 0 1")
                 + _joint("j2", "b", "c", xyz="0 0 0.2", axis="0 0 1", extra='<mimic joint="j1" multiplier="-0.5" '
                          'offset="0.3"/>')
                 + '<joint name="f" type="fixed"><parent link="c"/><child link="d"/><origin xyz="1 0 0"/></joint>')
    chain = screwcli.load(path, tip="d")
    assert chain.joint_names == ("j1",)
    e = modern_robotics(chain)
    np.testing.assert_allclose(e.Slist[:, 0], [0, 0, 0.5, 0, -0.15, 0], atol=1e-15)  # 0.5 (z, -z x (0.3, 0, 0))
    for q in (-1.0, 0.4, 2.5):
        np.testing.assert_allclose(mr.FKinSpace(e.M, e.Slist, [q]), chain.fk([q]), atol=1e-12)
        np.testing.assert_allclose(mr.FKinBody(e.M, e.Blist, [q]), chain.fk([q]), atol=1e-12)
    np.testing.assert_allclose(e.M, chain.fk([0.0]), atol=1e-15)
    assert not np.allclose(e.M, chain.home)  # the offset 0.3 turns the tool at q = 0


def test_a_mimic_joint_on_another_axis_is_refused(tmp_path):
    path = _urdf(tmp_path, _joint("j1", "a", "b") + _joint("j2", "b", "c", xyz="1 0 0", extra='<mimic joint="j1"/>'),
                 links=("a", "b", "c"))
    with pytest.raises(screwcli.ScrewError, match=r"joints 'j1' and 'j2' both follow variable 'j1' \(mimic\) but "
                       r"their axes are not one line.*ends before 'j2' \(tip 'b'\)"):
        modern_robotics(screwcli.load(path, tip="c"))
    res = CliRunner().invoke(cli, ["export", path, "--tip", "c"])
    assert res.exit_code == 2 and "cannot represent the chain a -> c" in res.output
    assert modern_robotics(screwcli.load(path, tip="b")).n == 1  # what the message suggests works


def test_a_mimic_joint_past_another_variable_is_refused(tmp_path):
    path = _urdf(tmp_path, _joint("j1", "a", "b") + _joint("j2", "b", "c", xyz="1 0 0")
                 + _joint("j3", "c", "d", xyz="1 0 0", extra='<mimic joint="j1"/>'))
    with pytest.raises(screwcli.ScrewError, match="'j2' of another variable lies between them"):
        modern_robotics(screwcli.load(path, tip="d"))


def test_a_chain_without_joints(tmp_path):
    path = _urdf(tmp_path, '<joint name="f" type="fixed"><parent link="a"/><child link="b"/>'
                 '<origin xyz="0 0 1"/></joint>', links=("a", "b"))
    e = modern_robotics(screwcli.load(path))
    assert e.Slist.shape == (6, 0) and e.M[2, 3] == 1.0
    ns = {}
    exec(CliRunner().invoke(cli, ["export", path, "--format", "python"]).output, ns)
    assert ns["Slist"].shape == (6, 0) and ns["Blist"].shape == (6, 0)


# ---------------------------------------------------------------------------------------------- the formats
@pytest.mark.parametrize("name", ["ur5", "panda_rightfinger", "kinova"])
def test_json_and_python_carry_the_arrays_exactly(name):
    path, tip = CHAINS[name]
    e = modern_robotics(screwcli.load(path, tip=tip))
    res = CliRunner().invoke(cli, ["export", path, "--tip", tip, "--format", "json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.output)
    assert {"joints", "Slist", "Blist", "M", "limits"} <= set(d)
    assert d["rows"] == ["wx", "wy", "wz", "vx", "vy", "vz"] and d["joints"] == list(e.joints)
    for key in ("Slist", "Blist", "M"):
        assert np.array_equal(np.array(d[key]), getattr(e, key)), key  # bit for bit
    lower = np.array([-np.inf if x is None else x for x in d["limits"]["lower"]])
    assert np.array_equal(lower, e.lower)

    res = CliRunner().invoke(cli, ["export", path, "--tip", tip, "--format", "python"])
    ns: dict = {}
    exec(res.output, ns)  # the code runs as printed
    assert ns["joints"] == list(e.joints)
    for key in ("Slist", "Blist", "M", "lower", "upper", "velocity", "effort"):
        assert np.array_equal(ns[key], getattr(e, key)), key
    q = _configs(screwcli.load(path, tip=tip), 1)[0]
    np.testing.assert_allclose(mr.FKinSpace(ns["M"], ns["Slist"], q), mr.FKinBody(ns["M"], ns["Blist"], q),
                               atol=1e-12)


def test_continuous_limits_are_null_in_json_and_inf_in_python():
    path, tip = CHAINS["kinova"]
    d = json.loads(CliRunner().invoke(cli, ["export", path, "--tip", tip, "--format", "json"]).output)
    k = d["kinds"].index("continuous")
    assert d["limits"]["lower"][k] is None and d["limits"]["upper"][k] is None
    ns: dict = {}
    exec(CliRunner().invoke(cli, ["export", path, "--tip", tip, "--format", "python"]).output, ns)
    assert ns["lower"][k] == -np.inf and ns["upper"][k] == np.inf


def test_hostile_joint_names_cannot_break_the_python(tmp_path):
    name = 'x"\'\\&#10;y # ]) ; import os'
    joint = _joint(name.replace('"', "&quot;").replace("'", "&apos;"), "a", "b")
    ns: dict = {}
    out = CliRunner().invoke(cli, ["export", _urdf(tmp_path, joint, links=("a", "b")), "--format", "python"]).output
    exec(out, ns)
    assert ns["joints"] == ['x"\'\\\ny # ]) ; import os']
    assert "import os" not in {line.strip() for line in out.splitlines()}


def test_mr_text_golden():
    res = CliRunner().invoke(cli, ["export", "planar_2r", "--precision", "3"])
    assert res.exit_code == 0
    assert res.output == """\
# planar_2r: base_link -> tool (2 joints) in Modern Robotics' notation:
# screw axes S = (omega, v), angular first (screw's own twists are (v, omega));
# T(theta) = e^[S1]theta1 ... e^[Sn]thetan M = M e^[B1]theta1 ... e^[Bn]thetan,
# theta in radians and metres.

#  joint     type           lower      upper  velocity  effort
1  shoulder  revolute  -3.142 rad  3.142 rad   3 rad/s  20 N m
2  elbow     revolute  -3.142 rad  3.142 rad   3 rad/s  10 N m

M (the tool pose at theta = 0) =
      1.000  0.000  0.000  0.800
      0.000  1.000  0.000  0.000
      0.000  0.000  1.000  0.000
      0.000  0.000  0.000  1.000

Slist (space frame, one column per joint) =
           1       2
  wx   0.000   0.000
  wy   0.000   0.000
  wz   1.000   1.000
  vx   0.000   0.000
  vy   0.000  -0.500
  vz   0.000   0.000

Blist (tool frame, one column per joint) =
           1       2
  wx   0.000   0.000
  wy   0.000   0.000
  wz   1.000   1.000
  vx   0.000   0.000
  vy   0.800   0.300
  vz   0.000   0.000
"""


def _leaf_chains():
    from conftest import ERD_URDFS

    from screwcli.model import loader

    for path in ERD_URDFS:
        try:
            tree = loader.read_tree(loader.read_source(str(path)))
        except screwcli.ScrewError:
            continue  # the files the loader refuses on purpose (tests/test_kinematics.py)
        for root in tree.roots:
            for leaf in loader.leaves(tree, root):
                try:
                    yield loader.build_chain(tree, root, leaf, source=str(path))
                except screwcli.ScrewError:
                    continue  # floating joints inside: the loader's own tests cover these


@pytest.mark.slow
def test_every_example_robot_data_chain_exports_or_is_refused_for_a_reason():
    """Over 700 leaf chains: each exports and Modern Robotics reproduces it, or it has a mimic joint that cannot
    fold, and then the folded columns would indeed be wrong (the refusal is not over-cautious)."""
    rng = np.random.default_rng(3)
    exported = refused = 0
    for chain in _leaf_chains():
        lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)  # iris: limits of 1e16
        q = lo + rng.random(chain.n) * (hi - lo)
        try:
            e = modern_robotics(chain)
        except screwcli.ScrewError as err:
            assert "(mimic)" in str(err) and any(j.mimic for j in chain.joints), err
            M, Js = chain.fk_jacobian(chain.zero())
            assert not np.allclose(mr.FKinSpace(M, _mr_rows(Js), q), chain.fk(q), atol=1e-9), chain.tip
            refused += 1
            continue
        np.testing.assert_allclose(mr.FKinSpace(e.M, e.Slist, q), chain.fk(q), atol=1e-12)
        np.testing.assert_allclose(mr.JacobianBody(e.Blist, q), _mr_rows(chain.jacobian(q, "body")), atol=1e-12)
        exported += 1
    assert exported > 600 and 0 < refused < 50


def test_mr_text_fits_80_columns_at_every_precision():
    # 7 joints at --precision 8 (Slist and Blist in two blocks), names of 19 characters (the units said once)
    for robot in ("panda", "ur5", "stanford"):
        for precision in ("4", "8"):
            res = CliRunner().invoke(cli, ["export", robot, "--precision", precision])
            assert res.exit_code == 0
            lines = res.output.splitlines()
            assert max(map(len, lines)) <= 80, (robot, precision)
            # every column of Slist is there once, in order, whatever the blocks
            s_list = lines[lines.index("Slist (space frame, one column per joint) ="):
                           lines.index("Blist (tool frame, one column per joint) =")]
            heads = [h for i, line in enumerate(s_list[:-1]) if s_list[i + 1].startswith("  wx") for h in line.split()]
            n = {"panda": 7, "ur5": 6, "stanford": 6}[robot]
            assert heads == [str(k) for k in range(1, n + 1)], (robot, precision)
    out = CliRunner().invoke(cli, ["export", "panda"]).output
    assert "2.175 rad/s  87 N m" in out  # significant digits, not 87.0000

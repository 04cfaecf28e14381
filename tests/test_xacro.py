"""xacro read directly (#18 item 1): xacro files written here load with the same chain as the URDF they stand
for (written out by hand, not by xacro), a UR5 xacro written to match ur_description's loads as the bundled
UR5 URDF does, and every expansion error is one line naming the file and line, exit 2."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import screwcli
from screwcli.cli import cli
from screwcli.model import xacro

DATA = Path(__file__).resolve().parent / "data" / "xacro"
NS = 'xmlns:xacro="http://www.ros.org/wiki/xacro"'

SEGMENT = f"""<robot {NS}>
  <xacro:macro name="segment" params="n parent length:=0.5 *axis">
    <link name="${{prefix}}link${{n}}"/>
    <joint name="${{prefix}}joint${{n}}" type="revolute">
      <parent link="${{parent}}"/>
      <child link="${{prefix}}link${{n}}"/>
      <origin xyz="0 0 ${{length}}" rpy="0 ${{pi / 2 if n == 2 else 0}} 0"/>
      <xacro:insert_block name="axis"/>
      <limit lower="${{-limit}}" upper="${{limit}}" effort="1" velocity="1"/>
    </joint>
  </xacro:macro>
</robot>
"""

ARM = f"""<?xml version="1.0"?>
<robot name="arm" {NS}>
  <xacro:arg name="prefix" default="a_"/>
  <xacro:property name="prefix" value="$(arg prefix)"/>
  <xacro:property name="limit" value="1.5"/>
  <xacro:include filename="$(find segments)/urdf/segment.xacro"/>
  <link name="${{prefix}}base"/>
  <xacro:segment n="1" parent="${{prefix}}base" length="0.3"><axis xyz="0 0 1"/></xacro:segment>
  <xacro:segment n="2" parent="${{prefix}}link1"><axis xyz="0 1 0"/></xacro:segment>
  <xacro:segment n="3" parent="${{prefix}}link2" length="${{0.25 * 2}}"><axis xyz="1 0 0"/></xacro:segment>
</robot>
"""


def expected(prefix: str) -> str:
    """The URDF ARM stands for, written out by hand."""
    joints = []
    for n, (parent, length, rpy, axis) in enumerate([("base", 0.3, "0 0 0", "0 0 1"),
                                                      ("link1", 0.5, "0 1.5707963267948966 0", "0 1 0"),
                                                      ("link2", 0.5, "0 0 0", "1 0 0")], start=1):
        joints.append(f'<link name="{prefix}link{n}"/><joint name="{prefix}joint{n}" type="revolute">'
                      f'<parent link="{prefix}{parent}"/><child link="{prefix}link{n}"/>'
                      f'<origin xyz="0 0 {length}" rpy="{rpy}"/><axis xyz="{axis}"/>'
                      '<limit lower="-1.5" upper="1.5" effort="1" velocity="1"/></joint>')
    return f'<robot name="arm"><link name="{prefix}base"/>{"".join(joints)}</robot>'


@pytest.fixture
def workspace(tmp_path):
    pkg = tmp_path / "ws" / "src" / "segments_pkg"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "package.xml").write_text("<package><name>segments</name></package>")
    (pkg / "urdf" / "segment.xacro").write_text(SEGMENT)
    arm = tmp_path / "arm.urdf.xacro"
    arm.write_text(ARM)
    return tmp_path, pkg, arm


def same_chain(a, b):
    assert a.joint_names == b.joint_names and (a.base, a.tip) == (b.base, b.tip)
    q = np.random.default_rng(3).uniform(-1.5, 1.5, (50, a.n))
    np.testing.assert_allclose(a.fk(q), b.fk(q), atol=1e-12)
    np.testing.assert_allclose(a.jacobian(q), b.jacobian(q), atol=1e-12)
    assert [(lim.lower, lim.upper) for lim in a.limits] == [(lim.lower, lim.upper) for lim in b.limits]


@pytest.mark.parametrize("prefix", [None, "r_"])
def test_macros_includes_args_and_find_through_package(workspace, prefix):
    tmp, pkg, arm = workspace
    hand = tmp / "hand.urdf"
    hand.write_text(expected(prefix or "a_"))
    with xacro.settings(args={"prefix": prefix} if prefix else {}, packages={"segments": pkg}):
        chain = screwcli.load(str(arm))
    same_chain(chain, screwcli.load(str(hand)))


def test_find_through_ros_package_path(workspace, monkeypatch):
    tmp, pkg, arm = workspace
    hand = tmp / "hand.urdf"
    hand.write_text(expected("a_"))
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp / "ws"))
    same_chain(screwcli.load(str(arm)), screwcli.load(str(hand)))


def test_the_cli_options(workspace):
    tmp, pkg, arm = workspace
    r = CliRunner().invoke(cli, ["fk", str(arm), "--home", "--json", "--xacro-arg", "prefix:=r_",
                                 "--package", f"segments={pkg}"])
    assert r.exit_code == 0, r.output
    assert '"joints": ["r_joint1", "r_joint2", "r_joint3"]' in r.output


def test_a_ur5_xacro_like_ur_description_loads_as_the_bundled_ur5():
    robot = DATA / "ur_description" / "urdf" / "ur5_robot.urdf.xacro"
    with warnings.catch_warnings(record=True) as caught:  # $(find ur_description): its own package.xml
        warnings.simplefilter("always")
        chain = screwcli.load(str(robot), tip="tool0")
    assert [str(w.message) for w in caught] == [f"{robot}: xacro: redefining global symbol: pi"]  # as ROS's xacro
    ur5 = screwcli.load("ur5", tip="tool0")
    assert chain.joint_names == ur5.joint_names and (chain.base, chain.tip) == (ur5.base, ur5.tip)
    q = np.random.default_rng(5).uniform(-3, 3, (100, 6))
    np.testing.assert_allclose(chain.fk(q), ur5.fk(q), atol=1e-7)  # its pi is 3.14159265, the URDF's 3.14159265359
    with xacro.settings(args={"joint_limited": "true"}):
        limited = screwcli.load(str(robot), tip="tool0")
    assert limited.limits[0].upper == pytest.approx(3.14159265) and chain.limits[0].upper == pytest.approx(6.2831853)


def test_a_plain_urdf_with_a_stray_xacro_property_loads_with_a_warning(tmp_path):
    text = expected("").replace('<robot name="arm">', f'<robot name="arm" {NS}>\n<xacro:property name="unused" '
                                'value="1"/>')
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.warns(UserWarning, match=r"robot.urdf holds xacro \(<xacro:property> at line 2\); expanded"):
        r = CliRunner().invoke(cli, ["fk", str(path), "--home"])  # (main() prints it as one line)
    assert r.exit_code == 0
    r = CliRunner().invoke(cli, ["check", str(path), "--json"])
    assert r.exit_code == 0 and '"code": "xacro_in_urdf"' in r.output


def test_xacro_from_standard_input(workspace):
    tmp, pkg, arm = workspace
    r = CliRunner().invoke(cli, ["fk", "-", "--home", "--json", "--package", f"segments={pkg}"], input=ARM)
    assert r.exit_code == 0, r.output
    assert '"a_joint3"' in r.output


BAD = {
    "missing include": ('<xacro:include filename="$(find segments)/urdf/segment.xacro"/>',
                        '<xacro:include filename="nowhere.xacro"/>', r"arm.urdf.xacro:6: No such file or directory: .*"
                        r"nowhere.xacro$"),
    "undefined property": ('length="0.3"', 'length="${height}"', r"arm.urdf.xacro:8: property 'height' is not "
                           r"defined"),
    "undefined property in a macro": ('value="1.5"', 'value="${limits}"', r"segment.xacro:9 \(in xacro:segment\): "
                                      r"property 'limits' is not defined"),
    "unknown macro": ('<xacro:segment n="3" parent="${prefix}link2" length="${0.25 * 2}"><axis xyz="1 0 0"/>'
                      '</xacro:segment>', '<xacro:segmnt n="3"/>', r"arm.urdf.xacro:10: unknown macro name: "
                      r"xacro:segmnt"),
    "unknown package": ("$(find segments)", "$(find segmentz)", r"arm.urdf.xacro:6: ROS package 'segmentz' not found "
                        r".*--package segmentz=DIR; did you mean segments\?"),
    "bad xml": ('<link name="${prefix}base"/>', '<link name="${prefix}base">', r"arm.urdf.xacro:\d+: not "
                r"well-formed XML: mismatched tag"),
    "a dtd": ('<?xml version="1.0"?>', '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY e "x">]>', r"arm.urdf.xacro: "
              r"declares a DOCTYPE or entities"),
    "a bad arg": ("", "", r"--xacro-arg 'prefix' is not NAME:=VALUE"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_each_expansion_error_is_one_line_exit_2(workspace, case):
    tmp, pkg, arm = workspace
    old, new, message = BAD[case]
    arm.write_text(ARM.replace(old, new, 1))
    args = ["--xacro-arg", "prefix"] if case == "a bad arg" else []
    r = CliRunner().invoke(cli, ["fk", str(arm), "--home", "--package", f"segments={pkg}", *args])
    lines = r.stderr.splitlines()
    assert r.exit_code == 2 and len(lines) == 1, (r.exit_code, r.stderr)
    assert lines[0].startswith("screw: error: ")
    assert re.search(message, lines[0]), lines[0]


def test_a_dtd_in_an_included_file_is_refused(workspace):
    tmp, pkg, arm = workspace
    (pkg / "urdf" / "segment.xacro").write_text('<!DOCTYPE r [<!ENTITY e "x">]>' + SEGMENT)
    with pytest.raises(screwcli.ScrewError, match="segment.xacro: declares a DOCTYPE"):
        with xacro.settings(packages={"segments": pkg}):
            screwcli.load(str(arm))


def test_the_size_limit_is_the_loaders():
    from screwcli.model import source

    assert xacro.MAX_BYTES == source.MAX_BYTES

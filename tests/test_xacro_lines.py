"""screw check on a xacro file reports its findings against the xacro files' own lines (#18 item 3): a xacro
written for the suite with an include and a macro; the lines expected are found in the files' text, and, for the
fallback to the expanded document's lines, in the output of ROS's xacro run by itself."""

from __future__ import annotations

import dataclasses
import json
import os

import pytest
from helpers import parse_github, run

from screwcli.analysis import validate
from screwcli.model.source import read_source

PARTS = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="segment" params="name parent axis">
    <link name="${name}"/>
    <joint name="${name}_joint" type="revolute">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="0 0 0.1" rpy="0 0 9"/>
      <axis xyz="${axis}"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/>
    </joint>
  </xacro:macro>
</robot>
"""

ARM = """<?xml version="1.0"?>
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="parts.xacro"/>

  <link name="base"/>
  <xacro:segment name="l1" parent="base" axis="0 0 0"/>
  <xacro:segment name="l2" parent="l1" axis="0 0 1"/>
  <link name="l3"/>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <axis xyz="1 0 0"/>
  </joint>
  <link name="l4"/>
  <xacro:element xacro:name="joint" name="j4" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <axis xyz="0 1 0"/>
  </xacro:element>
</robot>
"""


def line_of(text: str, piece: str) -> int:
    return text[: text.index(piece)].count("\n") + 1


@pytest.fixture
def arm(tmp_path, monkeypatch):
    (tmp_path / "arm").mkdir()
    (tmp_path / "arm" / "parts.xacro").write_text(PARTS)
    (tmp_path / "arm" / "arm.urdf.xacro").write_text(ARM)
    monkeypatch.chdir(tmp_path)  # the repository's root, as in CI: paths relative to it
    return "arm/arm.urdf.xacro"


def test_findings_at_the_lines_of_the_xacro_files(arm):
    r = run("check", arm, "--json")
    assert r.exit_code == 1
    (obj,) = [json.loads(line) for line in r.stdout.splitlines()]
    got = {(f["code"], f["joint"]): f for f in obj["errors"] + obj["warnings"]}
    parts = os.path.abspath("arm/parts.xacro")
    # made by the macro: the line of the macro's element in the included file
    zero = got["zero_axis", "l1_joint"]
    assert (zero["file"], zero["line"], zero["line_source"]) == (parts, line_of(PARTS, "<joint name="), "xacro")
    for joint in ("l1_joint", "l2_joint"):
        rpy = got["large_rpy", joint]
        at = line_of(PARTS, "<origin")
        assert (rpy["file"], rpy["line"], rpy["line_source"]) == (parts, at, "xacro")
        assert f"at line {at} of {parts}" in rpy["message"]
    # written out in the main file; and an element xacro renames (<xacro:element>): its own line there
    for joint, piece in (("j3", '<joint name="j3"'), ("j4", "<xacro:element")):
        f = got["no_limits", joint]
        assert (f["file"], f["line"], f["line_source"]) == (arm, line_of(ARM, piece), "xacro")
    # the annotations: on the file each element is written in, relative to the repository
    r = run("check", arm, "--format", "github")
    notes = {(n["title"], n["message"].split("'")[1]): n for n in map(parse_github, r.stdout.splitlines())}
    assert (notes["zero_axis", "l1_joint"]["file"], notes["zero_axis", "l1_joint"]["line"]) == (
        "arm/parts.xacro", str(line_of(PARTS, "<joint name=")))
    assert (notes["no_limits", "j3"]["file"], notes["no_limits", "j3"]["line"]) == (arm, str(line_of(ARM, "<joint")))
    # the table says which file a line is of
    r = run("check", arm, env={"COLUMNS": "400"})
    assert f"at line {line_of(PARTS, '<origin')} of {parts}" in r.stdout


def test_the_expanded_documents_lines_where_the_expansion_keeps_none(arm):
    """Where no element of the xacro files is known for a line (here: a source whose map is empty), the line is
    the expanded document's, said so: as `xacro FILE > robot.urdf` writes it (ROS's xacro, run by itself)."""
    xacro = pytest.importorskip("xacro")
    expanded = xacro.process_file(arm).toprettyxml(indent="  ")
    src = dataclasses.replace(read_source(arm), xacro_lines={})
    report = validate.check(src)
    rpy = next(f for f in report.findings if f.code == "large_rpy")
    at = line_of(expanded, '<origin rpy="0 0 9"')
    assert (rpy.line, rpy.line_source, rpy.file) == (at, "expanded", None)
    assert f"at line {at} of the expanded document" in rpy.message
    j3 = next(f for f in report.findings if f.code == "no_limits" and f.joint == "j3")
    assert (j3.line, j3.line_source) == (line_of(expanded, '<joint name="j3"'), "expanded")


def test_a_plain_urdf_is_as_before(tmp_path):
    path = tmp_path / "plain.urdf"
    path.write_text('<robot name="p">\n  <link name="a"/>\n  <link name="b"/>\n  <joint name="j" type="revolute">\n'
                    '    <parent link="a"/>\n    <child link="b"/>\n    <origin rpy="0 0 9"/>\n  </joint>\n</robot>\n')
    report = validate.check(read_source(str(path)))
    assert {f.code for f in report.findings} >= {"no_limits", "large_rpy"}
    assert all(f.line_source is None and f.file is None and f.line is None for f in report.findings)
    assert any("at line 7 " in f.message for f in report.findings)

"""``screw check`` and :mod:`screwcli.analysis.validate`: errors (exit 1), warnings, and what is bad input (exit 2)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import erd
from helpers import fails, run

import screwcli
from screwcli.analysis import validate

LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'



def urdf(tmp_path, body: str, name="robot.urdf") -> str:
    p = tmp_path / name
    p.write_text(f'<?xml version="1.0"?>\n<robot name="r">{body}</robot>')
    return str(p)


def joint(name, parent, child, kind="revolute", axis="0 0 1", limit=LIMIT, extra=""):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="{axis}"/>{limit}{extra}</joint>')


def links(*names):
    return "".join(f'<link name="{n}"/>' for n in names)


def report(*args):
    r = run("check", *args, "--json")
    return r.exit_code, json.loads(r.stdout)


@pytest.mark.parametrize("robot", ["scara", "elbow", "stanford", "planar_2r", "panda", "ur5"])
def test_clean_robots_pass_strict(robot):
    r = run("check", robot, "--strict")
    assert r.exit_code == 0, r.stdout
    assert ": OK, 0 errors, 0 warnings" in r.stdout.replace("\n", "")


def test_warnings_do_not_fail_unless_strict(tmp_path):
    body = links("base", "a", "b", "c", "d", "orphan", "orphan_child") + "".join([
        joint("unit2", "base", "a", axis="0 0 2"),
        joint("typo", "a", "b", axis="0 0.01 1"),
        joint("nolimit", "b", "c", limit=""),
        joint("half", "c", "d", kind="prismatic", axis="1 0 0", limit='<limit upper="1" effort="1" velocity="1"/>'),
        joint("o", "orphan", "orphan_child", kind="fixed"),
    ])
    path = urdf(tmp_path, body)
    code, out = report(path)
    assert code == 0 and out["ok"] is True and out["errors"] == []
    got = {(w["code"], w["joint"] or w["link"]) for w in out["warnings"]}
    assert got == {("non_unit_axis", "unit2"), ("near_axis", "typo"), ("non_unit_axis", "typo"),
                   ("no_limits", "nolimit"), ("no_limits", "half"), ("unreachable", "orphan")}
    msgs = {w["code"]: w["message"] for w in out["warnings"] if w["joint"] != "typo" or w["code"] == "near_axis"}
    assert "0.573 degrees off a coordinate axis" in msgs["near_axis"]
    assert "(and the 1 link below it) is not reachable from the root 'base'" in msgs["unreachable"]
    assert "length 2" in msgs["non_unit_axis"]
    assert run("check", path, "--strict").exit_code == 1
    code, out = report(path, "--strict")
    assert code == 1 and out["ok"] is False


@pytest.mark.parametrize(
    "body, match",
    [
        (links("a", "b", "c") + joint("j", "a", "b") + joint("k", "c", "b"), "has two parents"),
        (links("a", "b") + joint("j", "a", "b") + joint("k", "b", "a"), "cycle"),
        (links("a", "b") + joint("j", "a", "b", axis="0 0 0"), "zero axis"),
        (links("a", "b") + joint("j", "a", "c"), "is not a <link>"),
        (links("a", "b", "c") + joint("p", "a", "b", kind="prismatic") +
         joint("r", "b", "c", extra='<mimic joint="q"/>'), "joint 'r' mimics 'q', which is not a joint"),
    ],
)
def test_what_the_loader_refuses_is_an_error(tmp_path, body, match):
    code, out = report(urdf(tmp_path, body))
    assert code == 1 and out["ok"] is False
    assert len(out["errors"]) == 1 and match in out["errors"][0]["message"]


def test_bad_xml_is_an_error(tmp_path):
    data = open(erd("panda_description/urdf/panda.urdf")).read()
    p = tmp_path / "cut.urdf"
    p.write_text(data[:3000])
    r = run("check", str(p))
    assert r.exit_code == 1 and "FAILED, 1 error" in r.stdout
    code, out = report(str(p))
    assert "not well-formed XML" in out["errors"][0]["message"]
    p.write_text('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY e "x">]><robot name="r"><link name="&e;"/></robot>')
    code, out = report(str(p))
    assert code == 1 and "entities" in out["errors"][0]["message"]


def test_floating_joint_is_a_warning_unless_the_chain_crosses_it(tmp_path):
    body = links("world", "base", "l1") + joint("free", "world", "base", kind="floating", limit="") + joint(
        "j1", "base", "l1")
    path = urdf(tmp_path, body)
    code, out = report(path)
    assert code == 0 and [w["code"] for w in out["warnings"]] == ["unsupported_joint"]
    assert "start one past it with --base base" in out["warnings"][0]["message"]
    code, out = report(path, "--tip", "l1")
    assert code == 1 and "is floating" in out["errors"][0]["message"]
    code, out = report(path, "--base", "base")
    assert code == 0 and out["chains"] == [{"base": "base", "tip": "l1"}]


def test_unreadable_input_is_exit_2(tmp_path):
    fails("check", tmp_path / "missing.urdf", match="no such file")
    fails("check", tmp_path, match="is a directory")
    fails("check", "panda", "--tip", "panda_hnd", match="no link named 'panda_hnd' (for --tip); did you mean "
          "panda_hand")


def test_check_table_and_csv(tmp_path):
    path = urdf(tmp_path, links("a", "b") + joint("j", "a", "b", axis="0 0 2"))
    r = run("check", path)
    assert r.exit_code == 0
    assert "OK, 0 errors, 1 warning" in r.stdout.replace("\n", "")
    assert "non_unit_axis" in r.stdout
    r = run("check", path, "--csv")
    assert r.stdout.splitlines()[0] == "level,code,joint,link,message,file"  # the file: check takes many (#18)
    assert r.stdout.splitlines()[1].startswith("warning,non_unit_axis,j,,")


def test_axis_offset_deg():
    assert validate.axis_offset_deg([0, 0, 1]) == 0.0
    assert validate.axis_offset_deg([0, -1, 0]) == 0.0
    assert validate.axis_offset_deg([1, 1, 0]) == pytest.approx(45.0)
    assert validate.axis_offset_deg([0, 0.01, 1]) == pytest.approx(math.degrees(math.atan(0.01)))
    assert validate.axis_offset_deg([1e-12, 0, 1]) < 1e-9  # rounding noise is not a typo


def test_limit_violations_batched():
    chain = screwcli.load("scara")
    q = np.array([[0, 0, 0, 0], [3, 0, 0, 0.5], [-3, 0, 0, -0.4]])
    below, above = validate.limit_violations(chain, q)
    assert below.tolist() == [[False] * 4, [False] * 4, [True, False, False, True]]
    assert above.tolist() == [[False] * 4, [True, False, False, True], [False] * 4]
    below, above = validate.limit_violations(chain, [0, 0, 0, 1e-12])  # within rounding of the limit
    assert not above.any() and not below.any()


def test_an_empty_joint_range_is_a_warning(tmp_path):
    stuck = '<limit lower="0" upper="0" effort="1" velocity="1"/>'
    body = links("base", "a") + joint("stuck", "base", "a", limit=stuck)
    code, out = report(urdf(tmp_path, body))
    assert code == 0
    assert [(w["code"], w["joint"]) for w in out["warnings"]] == [("empty_range", "stuck")]
    assert "lower = upper = 0.0" in out["warnings"][0]["message"]
    code, out = report("double_pendulum")  # example-robot-data ships two such joints
    assert {w["code"] for w in out["warnings"]} == {"empty_range"}

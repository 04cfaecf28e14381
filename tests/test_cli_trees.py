"""The command line on trees: a base that is not an ancestor of the tip, and several tips at once (docs/trees.md).

Numbers are checked against Pinocchio (as in test_trees.py); tables against golden files at 80 columns.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import erd
from helpers import fails, golden, run
from tree_oracle import ANYMAL, SOLO, pin_columns, pin_model, pin_q, reference

import screwcli

pin = pytest.importorskip("pinocchio")

SOLO_Q = ["0.1", "0.2", "-0.3", "0.4", "-0.5", "0.6"]


def _at(columns, *args, code=0):
    r = run(*args, env={"COLUMNS": str(columns)})
    assert r.exit_code == code, r.stderr
    assert max(map(len, r.stdout.splitlines())) <= columns, r.stdout
    return r


def _objects(*args, **kw):
    r = run(*args, "--json", **kw)
    assert r.exit_code in (0, 1), r.stderr
    return [json.loads(line) for line in r.stdout.splitlines()]


# ---------------------------------------------------------------------------------------------- any two links
def test_fk_and_info_between_two_feet_at_80_columns():
    golden("trees_fk_solo_feet_80.txt", _at(80, "fk", "solo12", "--base", "FL_FOOT", "--tip", "HR_FOOT",
                                            *SOLO_Q).stdout)
    out = _at(80, "info", "solo12", "--base", "FL_FOOT", "--tip", "HR_FOOT").stdout
    golden("trees_info_solo_feet_80.txt", out)
    assert "FL_KFE   revolute   yes" in out and "HR_KFE   revolute   -" in out


def test_info_json_says_which_joints_are_reversed():
    (info,) = _objects("info", "solo12", "--base", "FL_FOOT", "--tip", "HR_FOOT")
    assert [j["reversed"] for j in info["moving_joints"]] == [True] * 3 + [False] * 3
    assert info["links"][0] == "FL_FOOT" and "base_link" in info["links"]


@pytest.mark.parametrize("frame", ["spatial", "body", "hybrid"])
def test_jacobian_between_two_feet_is_pinocchio_s(frame):
    model, data = pin_model(ANYMAL)
    q = [0.3, -0.4, 0.5, 0.2, 0.6, -0.7]
    (obj,) = _objects("jacobian", erd(ANYMAL), "--base", "LF_FOOT", "--tip", "RH_FOOT", "--frame", frame, *q)
    chain = screwcli.load(erd(ANYMAL), base="LF_FOOT", tip="RH_FOOT")
    assert obj["joints"] == ["LF_KFE", "LF_HFE", "LF_HAA", "RH_HAA", "RH_HFE", "RH_KFE"]
    g, *Js = reference(model, data, pin_q(model, chain, q), "LF_FOOT", "RH_FOOT")
    J = pin_columns(model, chain, Js[("spatial", "body", "hybrid").index(frame)])
    np.testing.assert_allclose(obj["jacobian"], J, atol=1e-11, rtol=0)
    (pose,) = _objects("fk", erd(ANYMAL), "--base", "LF_FOOT", "--tip", "RH_FOOT", *q)
    np.testing.assert_allclose(pose["pose"], g, atol=1e-12, rtol=0)


@pytest.mark.slow  # four commands, a picture among them
def test_the_other_commands_work_on_a_reversed_chain(tmp_path):
    feet = ["solo12", "--base", "FL_FOOT", "--tip", "HR_FOOT"]
    r = run("ik", *feet, "--position", "-0.5", "-0.26", "0", "--rpy", "0.1", "0.7", "0.1", "--json")
    assert r.exit_code == 0 and json.loads(r.stdout)["success"], r.stderr
    assert run("scan", *feet, "--samples", "64").exit_code in (0, 1)
    assert run("draw", *feet, "--home", "-o", str(tmp_path / "feet.png")).exit_code == 0
    assert run("diff", "solo12", "solo12", "--base", "FL_FOOT", "--tip", "HR_FOOT").exit_code == 0


# ---------------------------------------------------------------------------------------------- several tips
def test_positional_q_is_the_union_base_first():
    objs = _objects("fk", "solo12", "--tip", "FL_FOOT", "--tip", "HR_FOOT", *SOLO_Q)
    assert [o["tip"] for o in objs] == ["FL_FOOT", "HR_FOOT"]
    assert objs[0]["joints"] == ["FL_HAA", "FL_HFE", "FL_KFE"] and objs[0]["q"] == [0.1, 0.2, -0.3]
    assert objs[1]["joints"] == ["HR_HAA", "HR_HFE", "HR_KFE"] and objs[1]["q"] == [0.4, -0.5, 0.6]


def test_every_leaf_against_pinocchio():
    """--tips leaves: one object per tip, each tip's pose and Jacobian Pinocchio's; --set reaches every chain."""
    model, data = pin_model(SOLO)
    objs = _objects("jacobian", erd(SOLO), "--tips", "leaves", "--home", "--set", "FL_KFE=0.5", "--set",
                    "HR_HFE=-0.4", "--frame", "body")
    assert [o["tip"] for o in objs] == ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
    for o in objs:
        chain = screwcli.load(erd(SOLO), tip=o["tip"])
        _, _, Jb, _ = reference(model, data, pin_q(model, chain, o["q"]), "base_link", o["tip"])
        np.testing.assert_allclose(o["jacobian"], pin_columns(model, chain, Jb), atol=1e-11, rtol=0)
    assert objs[0]["q"] == [0.0, 0.0, 0.5] and objs[3]["q"] == [0.0, -0.4, 0.0]


def test_several_tips_at_80_columns():
    golden("trees_fk_solo_leaves_80.txt", _at(80, "fk", "solo12", "--tips", "leaves", "--home").stdout)
    out = _at(80, "singular", "solo12", "--tip", "HL_FOOT", "--tip", "FR_FOOT", *SOLO_Q).stdout
    golden("trees_singular_solo_two_feet_80.txt", out)
    assert out.count("solo: base_link -> ") == 2


def test_singular_exits_1_when_any_tip_is_singular():
    out = _at(80, "singular", "allegro_right_hand", "--tips", "leaves", "--home", code=1).stdout
    assert out.count("allegro_hand_right: palm_link -> ") == 4
    assert out.count("singular: rank 3 of 4") == 3 and out.count("regular: full rank 4") == 1
    assert _at(80, "singular", "allegro_right_hand", "--tip", "link_15.0_tip", "--home").exit_code == 0


def test_input_rows_carry_the_union_by_name(tmp_path):
    rows = tmp_path / "feet.csv"
    rows.write_text("HR_KFE, FL_KFE, FL_HAA, FL_HFE, HR_HAA, HR_HFE\n0.6, -0.3, 0.1, 0.2, 0.4, -0.5\n"
                    "0, 0.1, 0, 0, 0, 0.2\n")
    for command in ("fk", "jacobian", "singular"):
        r = _at(80, command, "solo12", "--tip", "FL_FOOT", "--tip", "HR_FOOT", "--input", str(rows))
        golden(f"trees_{command}_solo_input_80.txt", r.stdout)
        if command == "fk":  # columns left out to fit: --csv refuses several tips, so only --json is offered
            assert "--json always has them" in r.stderr and "--csv" not in r.stderr
    objs = _objects("fk", "solo12", "--tip", "FL_FOOT", "--tip", "HR_FOOT", "--input", str(rows))
    assert [o["tip"] for o in objs] == ["FL_FOOT", "HR_FOOT"] * 2  # configuration by configuration
    assert objs[0]["q"] == [0.1, 0.2, -0.3] and objs[1]["q"] == [0.4, -0.5, 0.6]
    one = _objects("fk", "solo12", *SOLO_Q[:3], "--tip", "FL_FOOT")
    assert one[0]["pose"] == objs[0]["pose"]
    rows.write_text("FL_KFE, HR_KFE\n0.1, 0.2\n")
    fails("fk", "solo12", "--tip", "FL_FOOT", "--tip", "HR_FOOT", "--input", str(rows),
          match="no column for FL_HAA, FL_HFE, HR_HAA, HR_HFE")


def test_several_tips_refuse_what_they_cannot_answer():
    fails("fk", "solo12", "--tip", "FL_FOOT", "--tip", "HR_FOOT", *SOLO_Q[:3],
          match="expected 6 joint values (FL_HAA, FL_HFE, FL_KFE, HR_HAA, HR_HFE, HR_KFE), got 3")
    fails("fk", "solo12", "--tip", "FL_FOOT", "--tip", "HR_FOOT", "--home", "--set", "FR_KFE=1",
          match="'FR_KFE' is not a joint of the chains base_link -> FL_FOOT, HR_FOOT")
    fails("fk", "solo12", "--tips", "leef", "--home", match="'leef': the one value is leaves")
    fails("fk", "solo12", "--tips", "leaves", "--tip", "FL_FOOT", "--home", match="give --tip or --tips leaves")
    fails("fk", "solo12", "--tip", "FL_FOOT", "--tip", "FL_FOOT", "--home", match="tip 'FL_FOOT' is given twice")
    fails("fk", "solo12", "--tips", "leaves", "--home", "--csv", match="--csv holds one chain's table")
    fails("scan", "solo12", "--tip", "FL_FOOT", "--tip", "HR_FOOT", match="scan answers one chain")
    fails("ik", "solo12", "--tip", "FL_FOOT", "--tip", "HR_FOOT", "--position", "0", "0", "0", "--position-only",
          match="ik answers one chain")

"""A new user's second pass on the terminal (#20 items 3 and 5): degrees typed as radians, and messages that
say what they mean (the threshold as a rule, the figures behind --fail-above's exit 1, `screw help CMD`)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from click.testing import CliRunner

from screwcli.cli import cli

ENV = {"SCREW_NO_CACHE": "1", "COLUMNS": "80"}

WHEEL = """<robot name="wheel">
  <link name="base"/><link name="wheel"/><link name="arm"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="wheel"/><axis xyz="0 0 1"/></joint>
  <joint name="lift" type="revolute"><parent link="wheel"/><child link="arm"/><origin xyz="0.1 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def run(*args, stdin=None):
    r = CliRunner().invoke(cli, list(args), env=ENV, input=stdin)
    return r.exit_code, r.stdout, r.stderr


# ---------------------------------------------------------------------------------------------- units
def test_a_degree_sign_in_q_is_not_an_option_and_needs_deg():
    # as a user meets it: a real process, the shell's arguments
    p = subprocess.run([sys.executable, "-m", "screwcli", "fk", "ur5", "0", "-90°", "0", "0", "0", "0"],
                       capture_output=True, text=True, env={**os.environ, **ENV})
    assert p.returncode == 2 and p.stdout == ""
    assert "No such option" not in p.stderr
    assert p.stderr == ("screw: error: value 2 for shoulder_lift_joint: '-90°' is in degrees, but values are radians "
                        "without --deg: degrees? add --deg\n")


def test_a_degree_sign_with_deg_reads_degrees_everywhere():
    plain = run("fk", "ur5", "0", "-90", "45", "0", "0", "0", "--deg", "--json")
    for args in (["0", "-90°", "45°", "0", "0", "0", "--deg"],
                 ["--home", "--set", "shoulder_lift_joint=-90°", "--set", "elbow_joint=45", "--deg"]):
        assert run("fk", "ur5", *args, "--json") == plain
    code, out, err = run("fk", "ur5", "--input", "-", "--deg", "--json", stdin="0 -90° 45° 0 0 0\n")
    assert code == 0 and json.loads(out)["pose"] == json.loads(plain[1])["pose"]


def test_a_degree_sign_on_a_prismatic_joint_is_refused():
    code, out, err = run("fk", "scara", "0", "0", "0", "0.1°", "--deg")
    assert code == 2 and out == "" and "prismatic (metres)" in err


def test_rpy_beyond_a_turn_without_deg_is_degrees():
    code, out, err = run("ik", "panda", "--position", "0.4", "0", "0.4", "--rpy", "180", "0", "0")
    assert (code, out) == (2, "")
    assert err == "screw: error: --rpy: 180 rad is beyond 2π (one turn): degrees? add --deg\n"
    code, out, err = run("ik", "panda", "--input", "-", stdin="0.4 0 0.4 180 0 0\n")
    assert code == 2 and "line 1" in err and "degrees? add --deg" in err
    code, out, err = run("ik", "panda", "--position", "0.4", "0", "0.4", "--rpy", "180°", "0", "0")
    assert code == 2 and "'180°' is in degrees" in err and "add --deg" in err


def test_rpy_with_degree_signs_and_deg_is_the_same_target():
    base = ["ik", "panda", "--position", "0.4", "0", "0.4", "--deg", "--json"]
    a = run(*base, "--rpy", "180", "-30", "0")
    b = run(*base, "--rpy", "180°", "-30°", "0")
    assert a[0] == 0 and a == b
    c = run("ik", "panda", "--position", "0.4", "0", "0.4", "--rpy", "3.14159", "-0.5236", "0", "--json")
    assert c[0] == 0  # within a turn: radians, no error


def test_a_value_outside_its_limits_that_fits_as_degrees_says_so():
    code, out, err = run("fk", "panda", "0", "-45", "0", "-90", "0", "90", "45")
    assert code == 0
    lines = err.splitlines()
    assert lines[0] == ("screw: warning: panda_joint2 = -45 rad is below its lower limit -1.7628 rad "
                        "(-45 deg would be inside: degrees? add --deg)")
    assert all("degrees? add --deg" in line for line in lines)
    # a value that is outside either way gets no such hint
    code, out, err = run("fk", "panda", "0", "0", "0", "-400", "0", "1", "0")
    assert "panda_joint4 = -400 rad" in err and "degrees?" not in err


def test_a_joint_without_limits_turns_many_times_but_is_warned_once(tmp_path):
    urdf = tmp_path / "wheel.urdf"
    urdf.write_text(WHEEL, encoding="utf-8")
    code, out, err = run("fk", str(urdf), "45", "0")
    assert code == 0 and out
    assert err == ("screw: warning: spin = 45 rad is more than a turn (beyond 2π, allowed on a joint without "
                   "limits): degrees? add --deg\n")
    code, out, err = run("fk", str(urdf), "--input", "-", "--json", stdin="45 0\n90 0\n-20 0\n")
    assert code == 0 and len(out.splitlines()) == 3 and err.count("degrees?") == 1 and "line 1" in err
    assert run("fk", str(urdf), "45", "0", "--deg")[2] == ""
    assert run("fk", str(urdf), "6", "0")[2] == ""  # within a turn


# ---------------------------------------------------------------------------------------------- messages
def test_the_threshold_line_reads_as_the_rule():
    code, out, err = run("singular", "ur5", "0", "-1.2", "1.2", "0", "0.5", "0")
    value = json.loads(run("singular", "ur5", "0", "-1.2", "1.2", "0", "0.5", "0", "--json")[1])["measure_value"]
    line = next(x for x in out.splitlines() if x.startswith("threshold"))
    assert line.split(None, 1)[1].rstrip() == f"inverse_condition {value:.4g} (near-singular below 0.001)"
    out = run("singular", "ur5", "0", "-1.2", "1.2", "0", "0.5", "0", "--threshold", "0.5")[1]
    assert "(near-singular below 0.5)" in out and "flag" not in out and " = " not in out


def test_fail_above_says_the_fraction_and_the_bound():
    report = json.loads(run("scan", "ur5", "--samples", "500", "--seed", "3", "--json")[1])
    count = report["near_singular"]["count"]
    fraction = count / report["samples"]
    code, out, err = run("scan", "ur5", "--samples", "500", "--seed", "3", "--fail-above", "0.01")
    assert code == 1 and out
    assert err == (f"screw: near-singular fraction {fraction:.4g} ({count} of 500 samples) above "
                   "--fail-above 0.01\n")
    code, out, err = run("scan", "ur5", "--samples", "500", "--seed", "3", "--fail-above", "0.9")
    assert code == 0 and err.endswith("within --fail-above 0.9\n")


def test_screw_help_cmd_is_the_commands_help():
    assert run("help") == run("--help")
    assert run("help", "fk") == run("fk", "--help")
    code, out, err = run("help", "nosuch")
    assert code == 2 and "No such command 'nosuch'" in err


def test_the_groups_help_lists_diff_under_exit_1():
    out = " ".join(run("--help")[1].split())
    exit_one = out.split('1 the answer is "no"', 1)[1].split("2 bad usage", 1)[0]
    for what in ("check", "singular", "scan --fail-above", "ik", "diff"):
        assert what in exit_one, what
    assert "screw help CMD" in out

"""Numbers on the command line (issue #22 items 2 and 3, docs/limits.md): every numeric option through the one
strict parser (the rule of URDF numbers and Q values), counts bounded with a clear message, joint values and
targets bounded at ±1e100, pi expressions where an angle in radians is meant, and no non-finite number or
numpy warning ever printed."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from screwcli.cli import cli

ENV = {"NO_COLOR": "1", "COLUMNS": "100"}

#: what no numeric option may take: other scripts' digits, underscores, white space, hex, non-finite, overflow
HOSTILE = ["\uff18\uff10\uff10", "\u0663", "1_0", " 5", "5 ", "0x10", "nan", "inf", "-inf", "1e400", "", "5,",
           "1e", "++1", "\u221e", "five"]

#: (command line before the value, after it): each numeric option of each command, with a valid rest of line
OPTIONS = {
    "ik --restarts": (["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0", "0", "0", "--restarts"], []),
    "ik --seed": (["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0", "0", "0", "--seed"], []),
    "ik --tol": (["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0", "0", "0", "--tol"], []),
    "ik --precision": (["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0", "0", "0", "--precision"],
                       []),
    "scan --samples": (["scan", "elbow", "--samples"], []),
    "scan --seed": (["scan", "elbow", "-n", "10", "--seed"], []),
    "scan --worst": (["scan", "elbow", "-n", "10", "--worst"], []),
    "scan --batch": (["scan", "elbow", "-n", "10", "--batch"], []),
    "scan --grid": (["scan", "elbow", "-n", "10", "--grid"], []),
    "scan --fail-above": (["scan", "elbow", "-n", "10", "--fail-above"], []),
    "scan --threshold": (["scan", "elbow", "-n", "10", "--threshold"], []),
    "scan --tol": (["scan", "elbow", "-n", "10", "--tol"], []),
    "singular --threshold": (["singular", "elbow", "--home", "--threshold"], []),
    "fk --precision": (["fk", "elbow", "--home", "--precision"], []),
    "diff --samples": (["diff", "elbow", "elbow", "--samples"], []),
    "diff --tol": (["diff", "elbow", "elbow", "--tol"], []),
    "export --precision": (["export", "elbow", "--precision"], []),
    "draw --size": (["draw", "elbow", "--home", "-o", "never.png", "--size"], []),
    "draw --view": (["draw", "elbow", "--home", "-o", "never.png", "--view"], []),
    "ik --q0": (["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0", "0", "0", "--q0"], []),
}


def run(args, input=None):
    return CliRunner().invoke(cli, [str(a) for a in args], input=input, env=ENV, catch_exceptions=False)


def refused(args, *words):
    r = run(args)
    assert r.exit_code == 2, (args, r.exit_code, r.output)
    line = r.stderr.strip()
    assert "\n" not in line and "Traceback" not in line and "this is a bug" not in line, line
    for w in words:
        assert w in line, (w, line)
    return line


@pytest.mark.parametrize("option", sorted(OPTIONS))
@pytest.mark.parametrize("bad", HOSTILE)
def test_every_numeric_option_refuses_what_a_urdf_number_refuses(option, bad, tmp_path):
    head, tail = OPTIONS[option]
    if option in ("draw --view", "ik --q0") and bad.strip() != bad:
        return  # white space separates the numbers of a list: "25, 5" is two numbers
    value = bad if option not in ("draw --size", "draw --view", "ik --q0") else {
        "draw --size": f"{bad}x600", "draw --view": f"25,{bad}", "ik --q0": f"0,0,{bad},0,0,0"}[option]
    os.chdir(tmp_path)
    refused([*head, value, *tail], option.split()[1] if option != "ik --q0" else "--q0")


COUNTS = [("ik --restarts", 0, 10**6), ("scan --samples", 1, 10**12),
          ("scan --batch", 1, 2**20), ("scan --worst", 0, 10**5), ("diff --samples", 0, 10**12),
          ("fk --precision", 0, 17), ("export --precision", 0, 17)]


@pytest.mark.parametrize("option, least, most", COUNTS)
def test_counts_are_bounded_with_a_clear_message(option, least, most):
    head, tail = OPTIONS[option]
    for value in (most + 1, 10**23, least - 1):
        if value < 0 and least == 0:
            value = -1
        refused([*head, str(value), *tail], option.split()[1], "out of range", f"at most {most:,}")
    refused([*head, "99999999999999999999999", *tail], "99999999999999999999999", f"at most {most:,}")
    refused([*head, "9" * 5000, *tail], "out of range", f"at most {most:,}")


def test_a_count_may_be_written_with_an_exponent():
    r = run(["scan", "elbow", "-n", "1e2", "--json"])
    assert r.exit_code == 0 and json.loads(r.stdout)["samples"] == 100


@settings(max_examples=examples(25), deadline=None)
@given(st.integers(101, 3999), st.integers(101, 3999))
def test_sizes_in_range_are_accepted_up_to_the_picture(w, h):
    from screwcli.cli.values import Size

    assert Size().convert(f"{w}x{h}", None, None) == (w, h)


def test_sizes_are_ascii_digits_and_bounded():
    for bad in ("\uff18\uff10\uff10x\uff16\uff10\uff10", "800x", "x600", "800*600", "99x600", "800x4001", "1e3x600.5",
                "800x600x2"):
        refused(["draw", "elbow", "--home", "-o", "never.png", "--size", bad], "--size", "WIDTHxHEIGHT")


def test_view_takes_two_strict_numbers():
    for bad in ("1_0,5", "25", "25,-60,0", "25,,60", "nan,0"):
        refused(["draw", "elbow", "--home", "-o", "never.png", "--view", bad], "--view")


# ---------------------------------------------------------------------------------------------- pi, --q0, --rpy
def test_q0_takes_pi_expressions_as_q_does():
    q0 = "pi/2,0,0,0,0,-pi"
    r = run(["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0", "0", "0", "--q0", q0, "--restarts", "0",
             "--json"])
    s = run(["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0", "0", "0", "--q0",
             f"{np.pi / 2!r} 0 0 0 0 {-np.pi!r}", "--restarts", "0", "--json"])
    assert r.exit_code in (0, 1) and r.stdout == s.stdout


def test_q0_pi_with_deg_is_refused_with_the_degrees_to_write():
    refused(["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0", "0", "0", "--deg", "--q0",
             "pi/2,0,0,0,0,0"], "--q0 value 1", "write 90")


def test_rpy_takes_pi_expressions_in_radians():
    a = run(["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "pi/2", "0", "-pi/4", "--json"])
    b = run(["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", repr(np.pi / 2), "0", repr(-np.pi / 4),
             "--json"])
    assert a.exit_code in (0, 1) and a.stdout == b.stdout
    refused(["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "pi", "0", "0", "--deg"], "--rpy", "write 180")


# ---------------------------------------------------------------------------------------------- values and targets
SLIDES = """<robot name="slides"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="x" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/></joint>
  <joint name="y" type="prismatic"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/></joint>
  <joint name="z" type="prismatic"><parent link="c"/><child link="d"/><axis xyz="0 0 1"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/></joint>
</robot>"""


@pytest.fixture
def slides(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(SLIDES)
    return str(path)


@pytest.mark.parametrize("command", ["fk", "jacobian", "singular"])
def test_the_issues_overflow_is_refused_naming_the_joint(slides, command):
    """``screw jacobian r.urdf 1e308 1e308 1e308`` printed nulls and nan with numpy's warning, exit 0."""
    refused([command, slides, "1e308", "1e308", "1e308"], "value 1 for x", "1e308", "±1e+100")
    refused([command, slides, "--set", "x=0", "--set", "y=-1e101", "--set", "z=0"], "--set y", "1e101")


def test_input_lines_name_the_line(slides, tmp_path):
    rows = tmp_path / "rows.txt"
    rows.write_text("1 2 3\n1e99 0 0\n0 1e200 0\n")
    r = run(["fk", slides, "--input", str(rows), "--csv"])
    assert r.exit_code == 2
    assert "line 3" in r.stderr and "1e200" in r.stderr and len(r.stdout.splitlines()) == 3  # header, 2 rows


@pytest.mark.parametrize("command", ["fk", "jacobian", "singular"])
@pytest.mark.parametrize("fmt", ["--json", "--csv", None])
def test_at_the_bound_every_answer_is_finite(slides, command, fmt):
    r = run([command, slides, "1e100", "-1e100", "1e100", *([fmt] if fmt else [])])
    assert r.exit_code in (0, 1), r.output
    text = r.stdout.lower()
    assert "nan" not in text and "inf" not in text and "null" not in text.replace('"tol": null', "")
    assert "warning" not in r.stderr.lower()


def test_ik_targets_beyond_the_bound_are_refused(slides):
    refused(["ik", slides, "--position", "1e300", "0", "0", "--position-only"], "x = 1e+300 m", "±1e+100 m")
    refused(["ik", slides, "--position", "0", "0", "1e101", "--rpy", "0", "0", "0"], "z = 1e+101 m")


@pytest.mark.parametrize("Q", [["1e300", "1e300", "0", "0"], ["1e-300", "0", "0", "0"]])
def test_the_issues_quaternions(slides, Q):
    r = run(["ik", slides, "--position", "0.1", "0.2", "0.3", "--quaternion", *Q, "--json"])
    assert r.exit_code in (0, 1) and not r.stderr.strip()  # a translation-only chain turns nothing: 0 or 1
    target = np.array(json.loads(r.stdout)["target"])
    np.testing.assert_allclose(target[:3, :3] @ target[:3, :3].T, np.eye(3), atol=1e-12)
    refused(["ik", slides, "--position", "0", "0", "0", "--quaternion", "0", "0", "0", "-0"], "zero norm")


NO_VARIABLES = """<robot name="rigid"><link name="a"/><link name="b"/>
  <joint name="weld" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0.1 0 0.2"/></joint></robot>"""


def test_ik_all_on_a_chain_without_variables(tmp_path):
    path = tmp_path / "rigid.urdf"
    path.write_text(NO_VARIABLES)
    r = run(["ik", str(path), "--position", "0.1", "0", "0.2", "--rpy", "0", "0", "0", "--all", "--json"])
    assert r.exit_code == 0, r.output
    assert [o["q"] for o in map(json.loads, r.stdout.splitlines())] == [[]]
    r = run(["ik", str(path), "--position", "0.5", "0", "0.2", "--rpy", "0", "0", "0", "--all"])
    assert r.exit_code == 1 and "Traceback" not in r.output


@pytest.mark.slow  # a picture drawn with matplotlib
def test_draw_at_the_bound_draws_without_warnings(tmp_path):
    big = SLIDES.replace('<axis xyz="1 0 0"/>', '<origin xyz="1e100 0 0"/><axis xyz="1 0 0"/>')
    path = tmp_path / "big.urdf"
    path.write_text(big)
    out = tmp_path / "p.png"
    r = run(["draw", str(path), "1e99", "0", "0", "-o", str(out), "--ellipsoid", "linear", "--size", "160x120"])
    assert r.exit_code == 0 and out.stat().st_size > 0 and not r.stderr.strip(), r.output


@pytest.mark.slow  # a real process
def test_no_numpy_warning_reaches_the_user_in_a_real_process(slides, tmp_path):
    """The cases of the issue, as a user meets them: a subprocess, its standard error."""
    screw = [sys.executable, "-m", "screwcli"]
    env = {**os.environ, **ENV, "PYTHONWARNINGS": "default"}
    cases = [["jacobian", slides, "1e308", "1e308", "1e308"], ["fk", slides, "1e308", "0", "0"],
             ["ik", slides, "--position", "1e300", "0", "0", "--position-only"],
             ["ik", slides, "--position", "0", "0", "0", "--quaternion", "1e300", "1e300", "0", "0"],
             ["ik", slides, "--position", "0", "0", "0", "--restarts", "99999999999999999999999", "--position-only"]]
    for args in cases:
        p = subprocess.run([*screw, *args], capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path)
        assert p.returncode in (1, 2), (args, p.returncode, p.stderr)
        assert "Warning" not in p.stderr and "overflow" not in p.stderr and "bug" not in p.stderr, (args, p.stderr)
        assert "nan" not in p.stdout.lower() and "inf" not in p.stdout.lower(), (args, p.stdout)


HUGE = """<robot name="huge"><link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="e"/>
  <link name="f"/><link name="g"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1e100 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 1e100 0"/><axis xyz="0 1 0"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/><mimic joint="j1" multiplier="1e100"/></joint>
  <joint name="j3" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0 0 1e100"/><axis xyz="0 0 1"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="d"/><child link="e"/><origin xyz="1e100 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/><mimic joint="j3" multiplier="-1e100"/></joint>
  <joint name="j5" type="prismatic"><parent link="e"/><child link="f"/><axis xyz="0 1 0"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/></joint>
  <joint name="j6" type="prismatic"><parent link="f"/><child link="g"/><axis xyz="0 1 0"/>
    <limit lower="-1e100" upper="1e100" effort="1" velocity="1"/><mimic joint="j5" multiplier="1e100"/></joint>
</robot>"""


@pytest.fixture
def huge(tmp_path):
    path = tmp_path / "huge.urdf"
    path.write_text(HUGE)
    return str(path)


def test_a_measure_that_overflows_is_an_error_not_inf(huge):
    """Within the bounds, the product of six singular values near 1e100 (yoshikawa) is beyond a double."""
    refused(["singular", huge, "0.3", "0.2", "1e100"], "the configuration", "manipulability is not finite",
            "q = (0.3, 0.2, 1e+100)")
    refused(["singular", huge, "0.3", "0.2", "1", "--json"], "manipulability is not finite")


def test_a_scan_whose_measure_overflows_is_an_error_without_warnings(huge):
    line = refused(["scan", huge, "-n", "100", "--json"], "yoshikawa manipulability overflows a double")
    assert "warning" not in line


def test_input_rows_that_overflow_name_their_line(huge, tmp_path):
    rows = tmp_path / "rows.txt"
    rows.write_text("# a comment\n0.3 0.2 1\n")
    r = run(["singular", huge, "--input", str(rows), "--json"])
    assert r.exit_code == 2 and r.stderr.startswith("screw: error: line 2: the manipulability is not finite")
    assert r.stdout == ""


def test_mimic_chains_are_bounded_like_their_terms(tmp_path):
    body = "".join(f'<link name="l{i}"/>' for i in range(4))
    for i in range(1, 4):
        mimic = f'<mimic joint="j{i - 1}" multiplier="1e60"/>' if i > 1 else ""
        body += (f'<joint name="j{i}" type="prismatic"><parent link="l{i - 1}"/><child link="l{i}"/>'
                 f'<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{mimic}</joint>')
    body = body.replace('mimic joint="j0"', 'mimic joint="j1"')
    path = tmp_path / "m.urdf"
    path.write_text(f'<robot name="m">{body}</robot>')
    refused(["fk", str(path), "1"], "j3", "multiplies to a number beyond ±1e+100", "1e+120")

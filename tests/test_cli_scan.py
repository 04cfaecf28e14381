"""``screw scan`` through click's CliRunner, on a standalone group holding the command (so these pass before
and after the command is registered in ``screwcli.cli``): JSON schema, exit codes, errors, the table, and
that the worst configurations' ``screw singular`` lines reproduce them.
"""

from __future__ import annotations

import json
import re
import shlex

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import BUNDLED

from screwcli.cli import cli as screw
from screwcli.cli.results import Invocation

group = screw  # the real group: its lazy loading and error handling

TOP = {"robot", "base", "tip", "joints", "varied", "ranges", "fixed", "samples", "seed", "batch", "frame", "tol",
       "measure", "threshold", "full_rank", "singular", "near_singular", "singular_without_case", "measures",
       "percentiles_from", "histogram", "case_counts", "cases", "worst"}
WORST = {"sample", "q", "value", "singular", "rank", "full_rank", "singular_values", "manipulability", "cases", "tol",
         "command"}


@pytest.fixture(autouse=True)
def _env(monkeypatch):
    monkeypatch.delenv("SCREW_DEBUG", raising=False)


def run(*args, command=group):
    return CliRunner().invoke(command, [str(a) for a in args], env={"NO_COLOR": "1", "COLUMNS": "100"},
                              catch_exceptions=False)


def _refuse(name):
    raise AssertionError(f"{name} in JSON")


def js(*args, code=0):
    r = run("scan", *args, "--json")
    assert r.exit_code == code, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 1
    return json.loads(lines[0], parse_constant=_refuse)


def error(*args) -> str:
    r = run("scan", *args)
    assert r.exit_code == 2, r.stdout
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("screw: error: "), r.stderr
    return lines[0]


def test_json_schema():
    d = js("ur5", "-n", "500", "--seed", "3", "--worst", "3")
    assert set(d) == TOP
    assert d["robot"] == "ur5" and d["frame"] == "hybrid" and d["measure"] == "inverse_condition"
    assert d["samples"] == 500 and d["seed"] == 3 and d["batch"] == 8192 and d["tol"] is None
    assert d["threshold"] == 0.01 and d["full_rank"] == 6
    assert d["varied"] == d["joints"] and d["fixed"] == {} and len(d["joints"]) == 6
    assert all(isinstance(v, list) and len(v) == 2 and v[0] < v[1] for v in d["ranges"].values())
    for key in ("singular", "near_singular", "singular_without_case"):
        assert set(d[key]) == {"count", "fraction"} and isinstance(d[key]["count"], int)
        assert d[key]["fraction"] == d[key]["count"] / 500
    assert set(d["measures"]) == {"inverse_condition", "sigma_min", "yoshikawa"}
    for m in d["measures"].values():
        assert set(m) == {"min", "max", "mean", "percentiles"}
        assert list(m["percentiles"]) == ["p1", "p5", "p25", "p50", "p75", "p95", "p99"]
        values = [m["min"], *m["percentiles"].values(), m["max"]]
        assert values == sorted(values) and all(isinstance(x, float) for x in values)
    assert d["percentiles_from"] == {"samples": 500, "exact": True}
    h = d["histogram"]
    assert h["measure"] == "inverse_condition" and len(h["edges"]) == len(h["counts"]) + 1 and sum(h["counts"]) == 500
    assert list(d["case_counts"]) == ["collinear_revolute", "parallel_coplanar_revolute", "intersecting_revolute",
                                      "parallel_axes"]
    assert all(set(c) == {"case", "joints", "count", "fraction"} for c in d["cases"])
    assert len(d["worst"]) == 3
    for w in d["worst"]:
        assert set(w) == WORST and len(w["q"]) == 6 and isinstance(w["sample"], int)
        assert w["command"].startswith("screw singular ur5 ")
    values = [w["value"] for w in d["worst"]]
    assert values == sorted(values) and values[0] == d["measures"]["inverse_condition"]["min"]


def test_reproducible_and_the_worst_commands_reproduce_with_singular():
    a = js("panda", "-n", "3000", "--seed", "9", "--tip", "panda_hand", "--worst", "2")
    b = js("panda", "-n", "3000", "--seed", "9", "--tip", "panda_hand", "--worst", "2", "--batch", "700")
    assert b.pop("batch") == 700 and a.pop("batch") == 8192
    assert b == a
    for w in a["worst"]:
        args = shlex.split(w["command"])
        assert args[:3] == ["screw", "singular", "panda"] and args[-2:] == ["--tip", "panda_hand"]
        r = run(*args[1:], "--json", command=screw)
        assert r.exit_code == 0, r.stderr
        s = json.loads(r.stdout)
        assert s["q"] == w["q"]  # full precision: the very same configuration
        assert s["manipulability"]["inverse_condition"] == w["manipulability"]["inverse_condition"]
        np.testing.assert_allclose(s["manipulability"]["inverse_condition"], w["value"], rtol=1e-12)


def test_collinear_robot_and_fail_above():
    d = js("collinear_2r", "-n", "400", "--fail-above", "0.5", code=1)
    assert d["singular"] == {"count": 400, "fraction": 1.0} and d["near_singular"]["fraction"] == 1.0
    assert d["cases"] == [{"case": "collinear_revolute", "joints": ["joint1", "joint2"], "count": 400,
                           "fraction": 1.0}]
    assert run("scan", "collinear_2r", "-n", "400", "--fail-above", "1").exit_code == 0  # 1.0 does not exceed 1
    assert run("scan", "collinear_2r", "-n", "400").exit_code == 0
    d = js("planar_2r", "-n", "2000", "--measure", "yoshikawa:linear", "--fail-above", "0.5")
    assert 0 < d["near_singular"]["fraction"] < 0.5
    assert js("planar_2r", "-n", "2000", "--measure", "yoshikawa:linear", "--fail-above", "0.01", code=1)


def test_vary_set_and_measure_rows():
    d = js("planar_2r", "-n", "500", "--vary", "shoulder", "--set", "elbow=0", "--measure", "yoshikawa:linear")
    assert d["varied"] == ["shoulder"] and d["fixed"] == {"elbow": 0.0}
    assert d["singular"]["count"] == 0 and d["near_singular"]["count"] == 500
    assert set(d["measures"]) == {"inverse_condition", "sigma_min", "yoshikawa", "inverse_condition:linear",
                                  "sigma_min:linear", "yoshikawa:linear"}
    assert d["measures"]["yoshikawa:linear"]["max"] < 1e-15
    assert all(w["q"][1] == 0.0 for w in d["worst"])
    e = js("elbow", "-n", "300", "--set", "wrist2=1.5707963267948966", "--measure", "sigma_min:angular",
           "--threshold", "0.1")
    assert "wrist2" not in e["varied"] and e["fixed"] == {"wrist2": 1.5707963267948966}
    assert e["case_counts"]["collinear_revolute"] == 300  # wrist1 and wrist3 line up


def test_set_outside_limits_warns():
    r = run("scan", "panda", "-n", "100", "--set", "panda_joint4=0.5", "--json")
    assert r.exit_code == 0
    assert "screw: warning: --set panda_joint4 = 0.5 rad is above its upper limit -0.0698 rad" in r.stderr


@pytest.mark.parametrize(("args", "match"), [
    (["planar_2r", "--vary", "shoulder,knee"], r"--vary: 'knee' is not a joint"),
    (["planar_2r", "--set", "knee=1"], r"--set knee=1: 'knee' is not a joint"),  # worded as fk words it
    (["planar_2r", "--set", "elbow=abc"], r"--set elbow: 'abc' is not a number"),
    (["planar_2r", "--set", "elbow"], "expected NAME=VALUE"),
    (["planar_2r", "--set", "elbow=1", "--set", "elbow=2"], "set twice"),
    (["planar_2r", "--vary", "elbow", "--set", "elbow=1"], "in --vary and in --set"),
    (["planar_2r", "--vary", ","], "expected joint names"),
    (["planar_2r", "--set", "elbow=1", "--set", "shoulder=0"], "nothing to vary"),
    (["planar_2r", "--samples", "0"], "--samples.*>= 1"),
    (["planar_2r", "--samples", "-3"], "--samples.*>= 1"),
    (["planar_2r", "--samples", "many"], "--samples.*not a valid integer"),
    (["planar_2r", "--seed", "-1"], "--seed.*>= 0"),
    (["planar_2r", "--batch", "0"], "--batch.*>= 1"),
    (["planar_2r", "--threshold", "-0.1"], "--threshold.*>= 0"),
    (["planar_2r", "--threshold", "nan"], "--threshold"),
    (["planar_2r", "--fail-above", "1.5"], "--fail-above.*at most 1"),
    (["planar_2r", "--tol", "0"], "--tol.*positive"),
    (["planar_2r", "--measure", "manipulability"], "unknown measure 'manipulability'"),
    (["planar_2r", "--measure", "sigma_min:x"], "unknown rows 'x'"),
    (["no_such_robot"], "no_such_robot"),
])
def test_bad_input_is_one_line_and_exit_2(args, match):
    assert re.search(match, error(*args)), error(*args)


def test_prismatic_without_limits(tmp_path):
    path = tmp_path / "slider.urdf"
    path.write_text('<robot name="slider"><link name="a"/><link name="b"/><link name="c"/>'
                    '<joint name="hinge" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
                    '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
                    '<joint name="slide" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0.3 0 0"/>'
                    '<axis xyz="1 0 0"/></joint></robot>')
    msg = error(path)
    assert "slide" in msg and "--set slide=VALUE" in msg and "--vary" in msg
    assert js(path, "-n", "50", "--set", "slide=0.2")["fixed"] == {"slide": 0.2}
    assert js(path, "-n", "50", "--vary", "hinge")["fixed"] == {"slide": 0.0}


def test_no_progress_bar_when_piped(monkeypatch):
    r = run("scan", "panda", "-n", "20000", "--batch", "2000", "--json")
    assert r.exit_code == 0 and r.stderr == ""
    import screwcli.cli.progress as progress

    monkeypatch.setattr(progress, "wanted", lambda stream=None: True)
    assert progress.Progress("x", 10, unit="items").enabled
    monkeypatch.setattr(progress, "wanted", lambda stream=None: False)
    assert not progress.Progress("x", 10, unit="items").enabled


def test_invocation_quotes_and_keeps_full_precision():
    how = Invocation("my robots/arm.urdf", base="base", tip="tool 0", tol=1e-7)
    line = how.command([0.1, -1 / 3, 1e-300])
    assert shlex.split(line) == ["screw", "singular", "my robots/arm.urdf", "0.1", "-0.3333333333333333", "1e-300",
                                 "--base", "base", "--tip", "tool 0", "--tol", "1e-07"]


TABLE = """\
collinear_2r: base_link -> tool, 300 samples (seed 0) in <t> s
varied: all

                    count   fraction   meaning
─────────────────────────────────────────────────────────────────────────────────────────────────
singular              300     1.0000   rank < 2; sigma <= 1e-9 * max(1, sigma_max) counts as zero
near-singular         300     1.0000   inverse_condition < 0.01
singular, no case       0     0.0000   none of the four geometric cases holds

"""


def test_table():
    r = run("scan", "collinear_2r", "-n", "300", "--worst", "2")
    assert r.exit_code == 0 and r.stderr == ""
    out = re.sub(r" in [0-9.]+ s$", " in <t> s", r.stdout, flags=re.M)
    out = "\n".join(line.rstrip() for line in out.splitlines()) + "\n"
    assert out.startswith(TABLE), out
    for line in ("percentiles over all 300 samples", "histogram of inverse_condition (300 samples",
                 "geometric case       joints           count   fraction",
                 "collinear_revolute   joint1, joint2     300     1.0000",
                 "worst 2 (lowest inverse_condition), to reproduce with screw singular:"):
        assert line in out, out
    commands = [ln for ln in out.splitlines() if ln.startswith("screw singular collinear_2r ")]
    assert len(commands) == 2 and all(len(shlex.split(c)) == 5 for c in commands)  # screw singular ROBOT q1 q2
    # a subsample, said so
    r = run("scan", str(BUNDLED / "planar_2r.urdf"), "-n", "70000", "--batch", "20000")
    assert "percentiles over a uniform random subsample of 65,536 of the 70,000 samples" in r.stdout


def test_help_has_a_worked_example():
    r = run("scan", "--help")
    assert r.exit_code == 0
    example = r.stdout.split("Example:", 1)[1]
    assert re.search(r"^\s+screw scan panda$", example, re.M)

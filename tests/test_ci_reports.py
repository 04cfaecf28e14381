"""screw check for CI (#18 items 2-4): many files per call, the pre-commit hook run as pre-commit runs it,
GitHub annotations read back by a parser of the workflow-command syntax, JUnit XML read back by junitparser."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from helpers import parse_github

REPO = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
SCREW = BIN / "screw"
pytestmark = [pytest.mark.slow,  # the console script in real processes, a hundred files
              pytest.mark.skipif(not SCREW.exists(), reason="console script not installed")]

GOOD = """<?xml version="1.0"?>
<robot name="arm{i}">
  <link name="base"/>
  <link name="l1"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 {z}"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""
ZERO_AXIS = GOOD.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>')  # an error on line 9
NO_LIMITS = GOOD.replace('    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n', "")  # a warning


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    return {**os.environ, "SCREW_CACHE_DIR": str(tmp_path_factory.mktemp("cache")), "NO_COLOR": "1",
            "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}


def screw(args, env, cwd=None):
    return subprocess.run([str(SCREW), *args], env=env, cwd=cwd, capture_output=True, text=True, timeout=300)


def files(tmp_path, n_good=100):
    out = []
    for i in range(n_good):
        p = tmp_path / f"good{i:03d}.urdf"
        p.write_text(GOOD.format(i=i, z=0.1 + i / 1000))
        out.append(p)
    bad = tmp_path / "bad.urdf"
    bad.write_text(ZERO_AXIS.format(i="bad", z=0.5))
    warn = tmp_path / "warn.urdf"
    warn.write_text(NO_LIMITS.format(i="warn", z=0.5))
    return out, bad, warn


def test_check_over_a_hundred_files(tmp_path, env):
    good, bad, warn = files(tmp_path)
    r = screw(["check", *map(str, good), "--json"], env)
    assert r.returncode == 0, r.stderr
    objs = [json.loads(line) for line in r.stdout.splitlines()]
    assert [o["source"] for o in objs] == [str(p) for p in good] and all(o["ok"] for o in objs)
    r = screw(["check", *map(str, good), str(bad), str(tmp_path / "missing.urdf"), str(warn), "--csv"], env)
    assert r.returncode == 2  # one could not be read: 2 wins over the errors of bad.urdf, the rest still checked
    assert r.stderr.splitlines() == [f"screw: error: no such file '{tmp_path / 'missing.urdf'}'"]
    rows = r.stdout.splitlines()
    assert rows[0] == "level,code,joint,link,message,file"
    assert any(row.startswith("error,zero_axis,j1,") and row.endswith(f",{bad}") for row in rows)
    assert any(row.startswith("warning,no_limits,j1,") and row.endswith(f",{warn}") for row in rows)
    r = screw(["check", *map(str, good[:3]), str(bad)], env)
    assert r.returncode == 1 and r.stdout.count("chains checked") == 3 and "zero_axis" in r.stdout  # bad.urdf: none


def test_github_annotations(tmp_path, env):
    good, bad, warn = files(tmp_path, 2)
    r = screw(["check", str(good[0]), str(bad), str(warn), "--format", "github"], env)
    assert r.returncode == 1
    notes = [parse_github(line) for line in r.stdout.splitlines()]
    assert {(n["level"], n["file"], n["title"]) for n in notes} >= {("error", str(bad), "zero_axis"),
                                                                    ("warning", str(warn), "no_limits")}
    zero = next(n for n in notes if n["title"] == "zero_axis")
    assert zero["line"] == "5" and "zero" in zero["message"]  # the <joint name="j1"> element's line
    assert not any(n["file"] == str(good[0]) for n in notes)
    r = screw(["check", str(warn), "--format", "github", "--strict"], env)
    assert r.returncode == 1 and parse_github(r.stdout.splitlines()[0])["level"] == "error"


def test_junit_report(tmp_path, env):
    junitparser = pytest.importorskip("junitparser")
    good, bad, warn = files(tmp_path, 3)
    report = tmp_path / "out" / "screw.xml"
    report.parent.mkdir()
    r = screw(["check", *map(str, good), str(bad), str(warn), str(tmp_path / "missing.urdf"), "--junit",
               str(report)], env)
    assert r.returncode == 2
    xml = junitparser.JUnitXml.fromfile(str(report))
    cases = [(s.name, c.classname, c.name, [type(x).__name__ for x in c.result]) for s in xml for c in s]
    assert all(s == "screw check" for s, *_ in cases)
    by_file = {}
    for _, cls, name, res in cases:
        by_file.setdefault(cls, []).append((name, res))
    assert by_file[str(good[0])] == [("base -> l1", [])]
    assert any("Failure" in res for _, res in by_file[str(bad)])
    assert by_file[str(tmp_path / "missing.urdf")] == [("read", ["Error"])]
    assert by_file[str(warn)] == [("base -> l1", [])]  # a warning is no failure (without --strict)
    suite = next(iter(xml))
    assert (suite.tests, suite.failures, suite.errors) == (len(cases), 1, 1)
    failure = next(x for _, cls, _, res in cases if cls == str(bad) for x in res)
    assert failure == "Failure"


def test_the_pre_commit_hook_as_pre_commit_runs_it(tmp_path, env):
    (hook,) = yaml.safe_load((REPO / ".pre-commit-hooks.yaml").read_text())
    assert hook["id"] == "screw-check" and hook["language"] == "python"
    good, bad, warn = files(tmp_path, 20)
    (tmp_path / "README.md").write_text("not a robot")
    staged = sorted(p.name for p in tmp_path.iterdir())
    chosen = [f for f in staged if re.search(hook["files"], f)]  # pre-commit's filter: a regex on the path
    assert "README.md" not in chosen and len(chosen) == 22
    clean = [f for f in chosen if f != "bad.urdf"]
    r = subprocess.run([*shlex.split(hook["entry"]), *hook.get("args", []), *clean], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run([*shlex.split(hook["entry"]), *hook.get("args", []), *chosen], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "bad.urdf" in r.stdout and "zero_axis" in r.stdout

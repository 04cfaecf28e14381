"""The GitHub Actions workflow of docs/ci.md (#18 item 4): it parses as YAML, and its screw steps run, as GitHub's
runner runs a ``run:`` step (``bash --noprofile --norc -eo pipefail``), in a git repository made of screw's
bundled robots with one of them changed on a pull request's branch: the check step passes on clean files and
fails on a broken one, with annotations and a JUnit report; the diff step annotates the changed joint at its
line in the new file, and does not fail for a difference."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from helpers import parse_github

REPO = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
pytestmark = [pytest.mark.skipif(not (BIN / "screw").exists(), reason="console script not installed"),
              pytest.mark.skipif(shutil.which("git") is None, reason="no git")]


def workflow() -> dict:
    text = (REPO / "docs" / "ci.md").read_text(encoding="utf-8")
    found = [yaml.safe_load(b) for b in re.findall(r"```yaml\n(.*?)```", text, re.S) if "jobs:" in b]
    assert len(found) == 1, "docs/ci.md should hold one workflow (a ```yaml block with jobs:)"
    return found[0]


def steps() -> dict[str, str]:
    """The workflow's screw steps, by name: their scripts with GitHub's expressions substituted."""
    (job,) = workflow()["jobs"].values()
    out = {}
    for step in job["steps"]:
        script = step.get("run", "")
        if re.search(r"\bscrew (check|diff)\b", script):
            script = script.replace("${{ github.base_ref }}", "main")
            assert "${{" not in script, script
            out[step["name"]] = script
    return out


def test_the_workflow_parses():
    wf = workflow()
    assert wf[True] == ["push", "pull_request"]  # YAML 1.1 reads the key `on` as true, as PyYAML does
    (job,) = wf["jobs"].values()
    assert job["runs-on"] == "ubuntu-latest"
    uses = [s["uses"].split("@")[0] for s in job["steps"] if "uses" in s]
    assert uses == ["actions/checkout", "actions/setup-python", "actions/upload-artifact"]
    assert job["steps"][0]["with"]["fetch-depth"] == 0  # the base branch, for git show origin/BASE:path
    names = list(steps())
    assert len(names) == 2 and "check" in names[0] and "diff" in names[1]
    diff_step = next(s for s in job["steps"] if s.get("name") == names[1])
    assert diff_step["if"] == "github.event_name == 'pull_request'"


def step(script: str, repo: Path, env) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "--noprofile", "--norc", "-eo", "pipefail", "-c", script], cwd=repo, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture
def pull_request(tmp_path):
    """A repository of the bundled robots (and a xacro file) on main, mirrored as origin/main, and a branch that
    changes one joint's axis of urdf/elbow.urdf."""
    repo = tmp_path / "repo"
    (repo / "urdf").mkdir(parents=True)
    for name in ("elbow", "scara", "planar_2r"):
        shutil.copy(REPO / "robots" / f"{name}.urdf", repo / "urdf" / f"{name}.urdf")
    (repo / "urdf" / "two.urdf.xacro").write_text(
        '<?xml version="1.0"?>\n<robot name="two" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:property name="h" value="0.3"/>\n  <link name="base"/>\n  <link name="l1"/>\n'
        '  <joint name="j1" type="revolute">\n    <parent link="base"/>\n    <child link="l1"/>\n'
        '    <origin xyz="0 0 ${h}"/>\n    <axis xyz="0 0 1"/>\n'
        '    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n  </joint>\n</robot>\n')
    (repo / "README.md").write_text("robots\n")
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}", "NO_COLOR": "1",
           "GIT_CONFIG_GLOBAL": os.devnull, "GIT_CONFIG_NOSYSTEM": "1", "GIT_AUTHOR_NAME": "t",
           "GIT_AUTHOR_EMAIL": "t@example.com", "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@example.com"}
    for args in (["init", "-q", "-b", "main"], ["add", "-A"], ["commit", "-q", "-m", "robots"],
                 ["update-ref", "refs/remotes/origin/main", "HEAD"], ["checkout", "-q", "-b", "feature"]):
        subprocess.run(["git", *args], cwd=repo, env=env, check=True, capture_output=True)
    elbow = repo / "urdf" / "elbow.urdf"
    text = elbow.read_text()
    joint = re.findall(r'<joint name="([^"]+)" type="revolute"', text)[1]
    start = text.index(f'<joint name="{joint}"')
    axis = re.compile(r'<axis xyz="[^"]*"/>')
    m = axis.search(text, start)
    elbow.write_text(text[:m.start()] + '<axis xyz="1 0 0"/>' + text[m.end():])
    subprocess.run(["git", "commit", "-q", "-am", "a new axis"], cwd=repo, env=env, check=True, capture_output=True)
    return repo, env, joint, text[:start].count("\n") + 1


@pytest.mark.slow  # the workflow's steps in a shell, real processes
def test_the_workflow_steps_run(pull_request):
    junitparser = pytest.importorskip("junitparser")
    repo, env, joint, line = pull_request
    check, diff = steps().values()
    r = step(check, repo, env)
    assert r.returncode == 0, r.stdout + r.stderr
    assert all(parse_github(x)["level"] != "error" for x in r.stdout.splitlines())
    cases = [(c.classname, c.name) for s in junitparser.JUnitXml.fromfile(str(repo / "screw-check.xml")) for c in s]
    assert {cls for cls, _ in cases} == {"urdf/elbow.urdf", "urdf/scara.urdf", "urdf/planar_2r.urdf",
                                         "urdf/two.urdf.xacro"}
    r = step(diff, repo, env)
    assert r.returncode == 0, r.stdout + r.stderr  # a difference is annotated, not a failure
    notes = [parse_github(x) for x in r.stdout.splitlines()]
    assert notes and all(n["file"] == "urdf/elbow.urdf" and n["level"] == "error" for n in notes)
    assert {(n["title"], n.get("line")) for n in notes if not n["title"].startswith("pose")} == {("changed axis",
                                                                                                  str(line))}
    assert joint in notes[0]["message"]
    # a broken file fails the check step, with its annotation
    broken = repo / "urdf" / "scara.urdf"
    broken.write_text(re.sub(r'<axis xyz="[^"]*"/>', '<axis xyz="0 0 0"/>', broken.read_text(), count=1))
    r = step(check, repo, env)
    assert r.returncode == 1
    assert any(n["file"] == "urdf/scara.urdf" and n["title"] == "zero_axis" and n["level"] == "error"
               for n in map(parse_github, r.stdout.splitlines()))
    # bad input in the diff step (B is not a URDF) fails it: exit 2, not a difference
    (repo / "urdf" / "elbow.urdf").write_text("not xml")
    r = step(diff, repo, env)
    assert r.returncode == 2 and "screw: error:" in r.stderr

"""--format github and --junit FILE on diff, singular, scan and ik (#18 items 4): the annotations read back by a
parser of GitHub's workflow-command syntax (tests/helpers.py), the JUnit XML by junitparser (its counts recomputed
from the cases), the verdicts against Pinocchio's Jacobian (singular), the file's own text (diff's lines) and
reach (ik); the report written whole or not at all (an error mid-run, Ctrl-C), a path that cannot be written one
line, exit 2."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import erd
from helpers import fails, parse_github, run

junitparser = pytest.importorskip("junitparser")
pin = pytest.importorskip("pinocchio")

UR5 = erd("ur_description/urdf/ur5_robot.urdf")
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint"]
SCREW = Path(sys.executable).parent / "screw"


def notes(output: str) -> list[dict]:
    return [parse_github(line) for line in output.splitlines()]


def read_junit(path) -> list[tuple[str, str, list[str], str]]:
    """``(classname, name, [result kinds], message)`` per case; the written counts are the cases' own."""
    xml = junitparser.JUnitXml.fromfile(str(path))
    suites = list(xml)
    assert len(suites) == 1
    suite = suites[0]
    written = (suite.tests, suite.failures, suite.errors, suite.skipped)
    suite.update_statistics()  # junitparser's own count of the cases
    assert written == (suite.tests, suite.failures, suite.errors, suite.skipped)
    return [(c.classname, c.name, [type(r).__name__ for r in c.result], " ".join(r.message or "" for r in c.result))
            for c in suite]


# ---------------------------------------------------------------------------------------------- singular
def pin_verdicts(Q) -> list[str]:
    """Pinocchio's Jacobian of tool0 (world-aligned): singular when its rank (tolerance 1e-9 * max(1, sigma_max))
    is below 6, close when the inverse condition is below 1e-3, else regular."""
    model = pin.buildModelFromUrdf(UR5)
    data = model.createData()
    fid = model.getFrameId("tool0")
    out = []
    for q in Q:
        qp = pin.neutral(model)
        for name, x in zip(JOINTS, q, strict=True):
            qp[model.joints[model.getJointId(name)].idx_q] = x
        J = pin.computeFrameJacobian(model, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)
        s = np.linalg.svd(J, compute_uv=False)
        rank = int(np.sum(s > 1e-9 * max(1.0, s[0])))
        out.append("singular" if rank < 6 else "close" if s[-1] / s[0] < 1e-3 else "regular")
    return out


def poses(tmp_path):
    """An --input file with comments and blank lines (so a configuration's line is not its row), and the line and
    q of each configuration: the home pose, elbow and wrist singularities, one near the elbow's, random ones."""
    rng = np.random.default_rng(7)
    Q = [np.zeros(6), [0.3, -1.2, 0.0, -0.5, 0.8, 0.2], [0.3, -1.2, 1.4, -0.5, 0.0, 0.2],
         [0.3, -1.2, 2e-5, -0.5, 0.8, 0.2], *rng.uniform(-2.5, 2.5, (6, 6))]
    text, lines, row = ["# UR5 poses, radians", ""], [], 0
    for q in Q:
        text.append(" ".join(repr(float(x)) for x in q))
        lines.append(len(text))
        row += 1
        if row % 3 == 0:
            text.append("")
    path = tmp_path / "poses.txt"
    path.write_text("\n".join(text) + "\n")
    return path, lines, np.array(Q, dtype=float)


def test_singular_input_annotates_each_singular_line(tmp_path):
    path, lines, Q = poses(tmp_path)
    truth = pin_verdicts(Q)
    assert truth.count("singular") == 3 and truth.count("close") == 1  # the oracle sees the poses as meant
    report = tmp_path / "singular.xml"
    r = run("singular", UR5, "--input", path, "--format", "github", "--junit", report)
    assert r.exit_code == 1, r.output
    found = notes(r.stdout)
    assert all(n["file"] == str(path) for n in found)
    want = {(str(line), "error", "singular") for line, v in zip(lines, truth, strict=True) if v == "singular"}
    want |= {(str(line), "warning", "close_to_singular") for line, v in zip(lines, truth, strict=True)
             if v == "close"}
    assert {(n["line"], n["level"], n["title"]) for n in found} == want
    assert all(f"at line {n['line']}:" in n["message"] for n in found)
    cases = read_junit(report)
    assert [(c[0], c[1]) for c in cases] == [(str(path), f"line {line}") for line in lines]
    assert [c[2] == ["Failure"] for c in cases] == [v == "singular" for v in truth]
    # --threshold makes the close one a verdict: an error, a failure
    r = run("singular", UR5, "--input", path, "--threshold", "1e-3", "--format", "github", "--junit", report)
    assert {(n["line"], n["level"]) for n in notes(r.stdout)} == {(str(line), "error") for line, v in
                                                                   zip(lines, truth, strict=True) if v != "regular"}
    assert sum(c[2] == ["Failure"] for c in read_junit(report)) == 4


def test_singular_one_configuration_and_several_tips(tmp_path):
    r = run("singular", UR5, "0", "0", "0", "0", "0", "0", "--format", "github")
    (n,) = notes(r.stdout)
    assert r.exit_code == 1 and (n["level"], n["title"], n["file"]) == ("error", "singular", UR5) and "line" not in n
    assert "rank 5 of 6" in n["message"]
    r = run("singular", UR5, "0.3", "-1.2", "1.4", "-0.5", "0.8", "0.2", "--format", "github")
    assert (r.exit_code, r.stdout) == (0, "")  # regular: nothing, as ruff prints nothing for a clean file
    report = tmp_path / "tips.xml"
    r = run("singular", UR5, "0", "0", "0", "0", "0", "0", "--tip", "tool0", "--tip", "wrist_2_link", "--junit",
            report, "--json")
    assert r.exit_code == 1
    cases = read_junit(report)
    assert len(cases) == 2 and all(c[2] == ["Failure"] for c in cases)
    assert {c[1].split(": ")[-1] for c in cases} == {"world -> tool0", "world -> wrist_2_link"}


# ---------------------------------------------------------------------------------------------- diff
def test_diff_annotates_the_new_file_at_each_joint_element(tmp_path):
    text = Path(UR5).read_text()
    new = (text.replace('name="elbow_joint"', 'name="elbow%1,a:b"', 1)  # a name that needs escaping
           .replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>', 1))  # shoulder_pan_joint's axis
    b = tmp_path / "new, robot.urdf"
    b.write_text(new)
    report = tmp_path / "diff.xml"
    r = run("diff", UR5, b, "--format", "github", "--junit", report)
    assert r.exit_code == 1, r.output
    found = notes(r.stdout)
    assert all(n["file"] == str(b) and n["level"] == "error" for n in found)

    def line_of(name):  # the oracle: the line of <joint name="..."> in B's text
        return str(new[: new.index(f'<joint name="{name}"')].count("\n") + 1)

    by_title = {n["title"]: n for n in found}
    assert by_title["changed axis"]["line"] == line_of("shoulder_pan_joint")
    assert by_title["renamed"]["line"] == line_of("elbow%1,a:b") and "'elbow%1,a:b'" in by_title["renamed"]["message"]
    assert {"pose position", "pose rotation"} <= set(by_title) and "line" not in by_title["pose position"]
    cases = read_junit(report)
    assert {c[1] for c in cases} == {"joint shoulder_pan_joint", "joint elbow_joint", "pose world -> tool0"}
    assert all(c[0] == str(b) and c[2] == ["Failure"] for c in cases)
    r = run("diff", UR5, UR5, "--format", "github", "--junit", report, "--samples", "0")
    assert (r.exit_code, r.stdout) == (0, "")
    assert [(c[1], c[2]) for c in read_junit(report)] == [("joints", []), ("pose", ["Skipped"])]


# ---------------------------------------------------------------------------------------------- scan
def test_scan_fail_above_is_an_error_annotation_and_a_failure(tmp_path):
    report = tmp_path / "scan.xml"
    r = run("scan", "elbow", "-n", "400", "--threshold", "0.5", "--fail-above", "0.01", "--format", "github",
            "--junit", report)
    (n,) = notes(r.stdout)
    assert r.exit_code == 1 and (n["level"], n["title"], n["file"]) == ("error", "fail_above", "elbow")
    assert "above --fail-above 0.01" in n["message"]
    assert read_junit(report) == [("elbow", "base_link -> tool", ["Failure"], n["message"])]
    r = run("scan", "planar_2r", "elbow", "-n", "400", "--summary", "--fail-above", "0.99", "--format", "github",
            "--junit", report)
    assert r.exit_code == 0 and [(n["level"], n["file"]) for n in notes(r.stdout)] == [("notice", "planar_2r"),
                                                                                       ("notice", "elbow")]
    assert [(c[0], c[2]) for c in read_junit(report)] == [("planar_2r", []), ("elbow", [])]


# ---------------------------------------------------------------------------------------------- ik
def test_ik_annotates_each_unsolved_target(tmp_path):
    import screwcli

    chain = screwcli.load(UR5)
    g = chain.fk(np.array([[0.3, -1.2, 1.4, -0.5, 0.8, 0.2], [-0.4, -1.0, 1.1, 0.3, 1.2, -0.6]]))
    reach = 0.425 + 0.392 + 0.2  # more than the UR5's links add up to: never reached
    rows = ["# x y z qw qx qy qz"]
    far = []
    for i, t in enumerate([g[0], None, g[1], None]):
        if t is None:
            rows.append(f"{reach * (2 + i)} 0 0.1 1 0 0 0")
            far.append(len(rows))
        else:
            rows.append(" ".join(repr(float(x)) for x in [*t[:3, 3], *screwcli.quaternion.from_matrix(t[:3, :3])]))
    path = tmp_path / "targets.txt"
    path.write_text("\n".join(rows) + "\n")
    report = tmp_path / "ik.xml"
    r = run("ik", UR5, "--input", path, "--format", "github", "--junit", report)
    assert r.exit_code == 1
    found = notes(r.stdout)
    assert [(n["level"], n["title"], n["file"], n["line"]) for n in found] == [
        ("error", "not_solved", str(path), str(line)) for line in far]
    assert all("not reached; best answer off by" in n["message"] for n in found)
    cases = read_junit(report)
    assert [(c[1], c[2]) for c in cases] == [(f"line {k}", ["Failure"] if k in far else []) for k in (2, 3, 4, 5)]
    r = run("ik", UR5, "--position", str(3 * reach), "0", "0", "--position-only", "--format", "github")
    (n,) = notes(r.stdout)
    assert r.exit_code == 1 and (n["title"], n["file"]) == ("not_solved", UR5) and " m, " not in n["message"]


# ---------------------------------------------------------------------------------------------- the report file
def test_format_and_json_together_is_one_line():
    fails("singular", "ur5", "--home", "--format", "github", "--json", match="give --format or --json/--csv")


@pytest.mark.parametrize("command", [["diff", "ur5", "ur5"], ["singular", "ur5", "--home"],
                                     ["scan", "planar_2r", "-n", "16"], ["ik", "ur5", "--position", "0.3", "0.2",
                                                                         "0.4", "--position-only"]])
def test_a_junit_path_that_cannot_be_written_is_one_line(tmp_path, command):
    fails(*command, "--junit", tmp_path / "no" / "such" / "dir" / "r.xml", match="--junit")
    fails(*command, "--junit", tmp_path, match="is a directory")


@pytest.mark.parametrize("command", [["singular", "ur5"], ["ik", "ur5"]])
@pytest.mark.parametrize("report", ["github", "junit"])
def test_ci_reports_are_made_here_not_on_a_cluster(tmp_path, command, report):
    path = tmp_path / "in.txt"
    path.write_text("0 0 0 0 0 0\n")
    flags = ["--format", "github"] if report == "github" else ["--junit", tmp_path / "r.xml"]
    fails(*command, "--input", path, "--dask", "local:1", *flags, match="leave out --dask")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.txt"]  # no report, no temporary file


def test_an_error_mid_run_leaves_the_report_as_it_was(tmp_path):
    report = tmp_path / "r.xml"
    report.write_text("the last run's report")
    path = tmp_path / "q.txt"
    path.write_text("0 0 0 0 0 0\n0.3 -1.2 1.4 -0.5 0.8 0.2\n0 0 zero 0 0 0\n")
    r = run("singular", "ur5", "--input", path, "--junit", report)
    assert r.exit_code == 2 and "line 3" in r.stderr
    assert report.read_text() == "the last run's report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["q.txt", "r.xml"]  # no temporary file left


@pytest.mark.slow  # a real process and its SIGINT
@pytest.mark.skipif(not SCREW.exists(), reason="console script not installed")
def test_ctrl_c_leaves_no_report(tmp_path):
    """SIGINT while ``singular --input -`` waits for more lines: exit 130, no report, no temporary file."""
    report = tmp_path / "r.xml"
    p = subprocess.Popen([str(SCREW), "singular", "ur5", "--input", "-", "--junit", str(report)],
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         env={**os.environ, "NO_COLOR": "1"},
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        p.stdin.write(b"0 0 0 0 0 0\n0.3 -1.2 1.4 -0.5 0.8 0.2\n")
        p.stdin.flush()
        deadline = time.monotonic() + 120
        while not any(f.name.endswith(".tmp") for f in tmp_path.iterdir()):  # the report is open: the run is on
            assert p.poll() is None and time.monotonic() < deadline, p.stderr.read()
            time.sleep(0.05)
        time.sleep(0.3)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=120)
    finally:
        p.kill()
        p.wait()
    assert p.returncode == 130, err
    assert list(tmp_path.iterdir()) == []

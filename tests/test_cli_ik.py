"""``screw ik`` through click's CliRunner: every option, the JSON keys of docs/conventions.md, exit codes and
error paths."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import erd

import screwcli
from screwcli import quaternion
from screwcli.cli import cli

PANDA = erd("panda_description/urdf/panda.urdf")
KEYS = {"robot", "base", "tip", "joints", "target", "q", "success", "position_error", "rotation_error", "iterations",
        "method"}
CLOSED = KEYS | {"branch", "singular", "free_joints"}  # a closed-form answer (the UR5 and the elbow: docs/ik.md)
UR5_Q = np.array([0.3, -1.2, 1.4, -0.5, 0.8, 0.2])


@pytest.fixture(autouse=True)
def _no_debug(monkeypatch):
    monkeypatch.delenv("SCREW_DEBUG", raising=False)


def run(*args, input=None):
    return CliRunner().invoke(cli, ["ik", *(str(a) for a in args)], input=input,
                              env={"NO_COLOR": "1", "COLUMNS": "100"}, catch_exceptions=False)


def ok(*args, **kw):
    r = run(*args, **kw)
    assert r.exit_code == 0, r.output + r.stderr
    return r


def objects(r) -> list[dict]:
    return [json.loads(line) for line in r.stdout.splitlines()]


def numbers(a) -> list[str]:
    return [repr(float(x)) for x in np.ravel(a)]


@pytest.fixture(scope="module")
def ur5():
    return screwcli.load("ur5")


@pytest.fixture(scope="module")
def ur5_target(ur5):
    return ur5.fk(UR5_Q)


def test_position_and_quaternion_json(ur5, ur5_target):
    g = ur5_target
    Q = quaternion.from_matrix(g[:3, :3])
    r = ok("ur5", "--position", *numbers(g[:3, 3]), "--quaternion", *numbers(Q), "--json")
    (o,) = objects(r)
    assert set(o) == CLOSED and o["method"] == "analytic" and o["singular"] is False
    (n,) = objects(ok("ur5", "--position", *numbers(g[:3, 3]), "--quaternion", *numbers(Q), "--json", "--method",
                      "numeric"))
    assert set(n) == KEYS and n["method"] == "numeric"
    assert o["robot"] == ur5.robot and o["tip"] == "tool0" and o["joints"] == list(ur5.joint_names)
    assert o["success"] is True and o["iterations"] == 0 and n["success"] is True and n["iterations"] > 0
    np.testing.assert_allclose(o["target"], g, atol=1e-15)
    np.testing.assert_allclose(ur5.fk(o["q"]), g, atol=1e-9)
    assert o["position_error"] <= 1e-9 * 1.0 and o["rotation_error"] <= 1e-9


def test_rpy_in_degrees_and_radians_and_matrix_give_the_same_target(ur5_target):
    g = ur5_target
    rpy = screwcli.lie.euler.matrix_to_rpy(g[:3, :3])
    rad = objects(ok("ur5", "--position", *numbers(g[:3, 3]), "--rpy", *numbers(rpy), "--json"))[0]
    deg = objects(ok("ur5", "--position", *numbers(g[:3, 3]), "--rpy", *numbers(np.degrees(rpy)), "--deg",
                     "--json"))[0]
    mat = objects(ok("ur5", "--matrix", *numbers(g), "--json"))[0]
    for o in (rad, deg, mat):
        np.testing.assert_allclose(o["target"], g, atol=1e-12)
        assert o["success"]
    np.testing.assert_allclose(rad["q"], mat["q"], atol=1e-8)


def test_position_only(ur5):
    r = ok("ur5", "--position", "0.3", "-0.2", "0.4", "--position-only", "--json")
    (o,) = objects(r)
    assert o["success"] and o["rotation_error"] is None
    assert o["target"][0][:3] == [None, None, None] and o["target"][3] == [0.0, 0.0, 0.0, 1.0]
    np.testing.assert_allclose(ur5.fk(o["q"])[:3, 3], [0.3, -0.2, 0.4], atol=1e-9)


def test_q0_seed_restarts_and_tol(ur5, ur5_target):
    g = ur5_target
    args = ["ur5", "--matrix", *numbers(g), "--json", "--method", "numeric"]
    near = objects(ok(*args, "--q0", " ".join(numbers(UR5_Q + 0.01))))[0]
    assert near["iterations"] <= 10
    np.testing.assert_allclose(near["q"], UR5_Q, atol=1e-7)
    commas = objects(ok(*args, "--q0", ",".join(numbers(np.degrees(UR5_Q + 0.01))), "--deg"))[0]
    np.testing.assert_allclose(commas["q"], near["q"], atol=1e-12)  # JSON q is radians whatever --deg says
    loose = objects(ok(*args, "--q0", " ".join(numbers(UR5_Q + 0.01)), "--tol", "1e-3"))[0]
    assert loose["iterations"] <= near["iterations"] and loose["position_error"] <= 1e-3
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]
    few = run("ur5", "--matrix", *numbers(far), "--restarts", "0", "--json", "--method", "numeric")
    more = run("ur5", "--matrix", *numbers(far), "--restarts", "3", "--seed", "5", "--json", "--method", "numeric")
    assert few.exit_code == more.exit_code == 1
    assert objects(few)[0]["iterations"] < objects(more)[0]["iterations"]


def test_all_lists_the_elbow_solutions():
    elbow = screwcli.load("elbow")
    g = elbow.fk(np.array([0.3, -0.5, 1.1, 0.4, 0.8, -0.6]))
    for method in ("numeric", "auto"):  # the starts' distinct solutions; the closed form's, with their branches
        r = ok("elbow", "--matrix", *numbers(g), "--all", "--restarts", "60", "--json", "--method", method)
        found = objects(r)
        assert [o["solution"] for o in found] == list(range(1, 9))
        for o in found:
            assert o["success"] and o["method"] == ("numeric" if method == "numeric" else "analytic")
            np.testing.assert_allclose(elbow.fk(o["q"]), g, atol=1e-9)
    assert len({o["branch"] for o in found}) == 8
    table = ok("elbow", "--matrix", *numbers(g), "--all", "--restarts", "60", "--method", "numeric").stdout
    assert "8 distinct solutions within the limits" in table
    table = ok("elbow", "--matrix", *numbers(g), "--all").stdout
    assert "8 closed-form solutions within the limits" in table and "shoulder+ elbow+ wrist+" in table


def test_base_and_tip():
    chain = screwcli.load("ur5", tip="wrist_3_link")
    g = chain.fk(UR5_Q)
    (o,) = objects(ok("ur5", "--tip", "wrist_3_link", "--matrix", *numbers(g), "--json"))
    assert o["tip"] == "wrist_3_link" and o["success"]
    np.testing.assert_allclose(chain.fk(o["q"]), g, atol=1e-9)


def test_csv(ur5, ur5_target):
    r = ok("ur5", "--matrix", *numbers(ur5_target), "--csv")
    header, row = r.stdout.splitlines()
    assert header.split(",") == ["target", *ur5.joint_names, "success", "position_error", "rotation_error",
                                 "iterations"]
    cells = row.split(",")
    assert cells[0] == "1" and cells[7] == "true"
    np.testing.assert_allclose(ur5.fk([float(x) for x in cells[1:7]]), ur5_target, atol=1e-9)


def test_table_shows_the_solution_with_limits_and_the_residual(ur5_target):
    out = ok("ur5", "--matrix", *numbers(ur5_target), "--deg", "--method", "numeric").stdout
    assert "ur5: world -> tool0" in out
    for word in ("shoulder_pan_joint", "lower", "upper", "-360.0000", "360.0000", "deg", "solved", "yes",
                 "position error (m)", "rotation error (deg)", "iterations", "tolerance"):
        assert word in out, word
    out = ok("ur5", "--matrix", *numbers(ur5_target), "--deg").stdout  # the closed form: its branch, no iterations
    for word in ("method", "closed form", "branch", "shoulder"):
        assert word in out, word


def test_input_rows_of_every_kind_streamed(tmp_path, ur5):
    rng = np.random.default_rng(0)
    Q = rng.uniform(-1, 1, (4, 6))
    g = ur5.fk(Q)
    quat = quaternion.from_matrix(g[:, :3, :3])
    rpy = screwcli.lie.euler.matrix_to_rpy(g[:, :3, :3])
    lines = ["# x y z and an orientation", " ".join(numbers(np.r_[g[0, :3, 3], quat[0]])), "",
             ",".join(numbers(np.r_[g[1, :3, 3], rpy[1]])), " ".join(numbers(g[2])),
             " ".join(numbers(np.r_[g[3, :3, 3], quat[3]]))]
    path = tmp_path / "targets.txt"
    path.write_text("\n".join(lines) + "\n")
    found = objects(ok("ur5", "--input", path, "--json"))
    assert [o["line"] for o in found] == [2, 4, 5, 6]
    for o, t in zip(found, g, strict=True):
        assert o["success"] and set(o) == CLOSED | {"line"}
        np.testing.assert_allclose(ur5.fk(o["q"]), t, atol=1e-9)
    piped = objects(ok("ur5", "--input", "-", "--json", input=path.read_text()))
    assert [o["q"] for o in piped] == [o["q"] for o in found]
    table = ok("ur5", "--input", path).stdout
    assert "line" in table and "solved" in table and table.count("yes") == 4
    positions = "\n".join(" ".join(numbers(t[:3, 3])) for t in g)
    only = objects(ok("ur5", "--input", "-", "--position-only", "--json", input=positions))
    assert all(o["success"] and o["rotation_error"] is None for o in only)


def test_input_in_batches(monkeypatch, tmp_path):
    from screwcli.cli.commands import ik as command

    monkeypatch.setattr(command, "CHUNK", 2)
    chain = screwcli.load("planar_2r")
    g = chain.fk(np.random.default_rng(1).uniform(-2, 2, (5, 2)))
    text = "\n".join(" ".join(numbers(t)) for t in g)
    csv = ok("planar_2r", "--input", "-", "--csv", input=text).stdout.splitlines()
    assert len(csv) == 6 and csv[0].startswith("target,shoulder,elbow")  # one header for all the batches
    assert [row.split(",")[0] for row in csv[1:]] == ["1", "2", "3", "4", "5"]


def test_unsolved_targets_exit_1_with_the_best_answer(tmp_path, ur5, ur5_target):
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.0]  # the UR5 reaches about 0.95 m
    r = run("ur5", "--matrix", *numbers(far), "--restarts", "2")
    assert r.exit_code == 1
    best = next(line for line in r.stdout.splitlines() if line.startswith("position error (m)")).split()[-1]
    assert f"NO: not reached; best answer off by {best} m, " in r.stdout
    path = tmp_path / "mixed.txt"
    path.write_text(" ".join(numbers(ur5_target)) + "\n" + " ".join(numbers(far)) + "\n")
    r = run("ur5", "--input", path, "--restarts", "2", "--json")
    assert r.exit_code == 1
    assert [o["success"] for o in objects(r)] == [True, False]
    assert "1 of 2 targets not solved" in r.stderr
    best = objects(r)[1]
    assert 2.0 < best["position_error"] < 2.2
    q = np.array(best["q"])
    assert np.all((q >= ur5.lower) & (q <= ur5.upper))


@pytest.mark.parametrize(
    "args, message",
    [
        (["--position", "0.3", "0", "0.5", "--quaternion", "0", "0", "0", "0"], "zero norm"),
        (["--matrix", *(["1"] * 16)], "not a rigid motion"),
        (["--matrix", "2", "0", "0", "0", "0", "1", "0", "0", "0", "0", "1", "0", "0", "0", "0", "1"], "rigid"),
        (["--position", "nan", "0", "0.5", "--rpy", "0", "0", "0"], "not a finite number"),
        (["--position", "0.3", "0", "0.5"], "needs an orientation"),
        (["--position", "0.3", "0", "0.5", "--quaternion", "1", "0", "0", "0", "--rpy", "0", "0", "0"], "not both"),
        (["--matrix", *(["0"] * 16), "--position", "0", "0", "0"], "leave out --position"),
        (["--position", "0.3", "0", "0.5", "--rpy", "0", "0", "0", "--position-only"], "leave out --rpy"),
        (["--position", "0.3", "0", "0.5", "--rpy", "0", "0", "0", "--q0", "0 0"], "--q0: expected 6"),
        (["--position", "0.3", "0", "0.5", "--rpy", "0", "0", "0", "--q0", "a b c d e f"], "not a number"),
        (["--position", "0.3", "0", "0.5", "--rpy", "0", "0", "0", "--json", "--csv"], "exclusive"),
        (["--position", "0.3", "0", "0.5", "--rpy", "0", "0", "0", "--tol", "-1"], "positive"),
        (["--position", "0.3", "0", "0.5", "--rpy", "0", "0", "0", "--restarts", "-1"], ">= 0"),
        (["--position", "0.3", "0"], "requires 3 arguments"),
        ([], "no target"),
        (["--input", "-", "--all"], "--all lists the solutions of one target"),
        (["--input", "-", "--position", "0", "0", "0"], "--input reads every target"),
    ],
)
def test_bad_input_is_exit_2_with_one_line(args, message):
    r = run("ur5", *args, input="")
    assert r.exit_code == 2, r.output
    assert message in r.stderr, r.stderr
    assert r.stderr.startswith("screw: error: ") and r.stderr.count("\n") == 1
    assert r.stdout == ""


@pytest.mark.parametrize(
    "text, message",
    [
        ("0.3 0 0.5 1 0\n", "line 1: expected 7 (x y z qw qx qy qz), 6 (x y z roll pitch yaw), 16"),
        ("0.3 0 0.5\n", "3 numbers need --position-only"),
        ("# nothing\n\n", "no targets found"),
        ("0.3 0 0.5 0 0 0 0\n", "line 1: quaternion has zero norm"),
        ("0.3 0 x 1 0 0 0\n", "line 1, column 3: 'x' is not a number"),
        ("0.3 0 0.5 nan 0 0 0\n", "not a finite number"),
        (" ".join(["1"] * 16) + "\n", "line 1: target is not a rigid motion"),
    ],
)
def test_bad_input_rows_name_the_line(text, message):
    r = run("ur5", "--input", "-", input=text)
    assert r.exit_code == 2
    assert message in r.stderr, r.stderr


def test_targets_above_a_bad_line_are_solved_and_printed_first(ur5, ur5_target):
    text = " ".join(numbers(ur5_target)) + "\n" + "0.3 0 0.5 1 0\n"
    r = run("ur5", "--input", "-", "--json", input=text)
    assert r.exit_code == 2 and "line 2: expected 7" in r.stderr
    (o,) = objects(r)
    assert o["line"] == 1 and o["success"]

"""The command line through click's CliRunner: JSON against the library and known values, exit codes, errors.

Whole-output table comparisons (golden files) are in test_cli_render.py; --input in test_cli_input.py;
help, README, start-up imports and completion in test_cli_help.py; `screw check` in test_cli_check.py.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import erd
from helpers import fails, run
from textbook import scara_fk

import screwcli
from screwcli import quaternion
from screwcli.analysis import singularity

PANDA = erd("panda_description/urdf/panda.urdf")
UR5_Q = ["0", "-1.57", "1.2", "0", "0", "0"]
FK_KEYS = {"robot", "base", "tip", "joints", "q", "pose", "position", "quaternion_wxyz"}
JACOBIAN_KEYS = {"robot", "base", "tip", "joints", "q", "frame", "rows", "jacobian"}
SINGULAR_KEYS = {"robot", "base", "tip", "joints", "q", "singular", "rank", "full_rank", "singular_values",
                 "manipulability", "cases"}


@pytest.fixture(autouse=True)
def _no_debug(monkeypatch):
    monkeypatch.delenv("SCREW_DEBUG", raising=False)


def ok(*args, **kw):
    r = run(*args, **kw)
    assert r.exit_code == 0, r.stderr
    return r


def js(*args, **kw):
    """The one JSON object a command printed (and nothing else on stdout)."""
    r = run(*args, "--json", **kw)
    assert r.exit_code in (0, 1), r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 1
    return json.loads(lines[0], parse_constant=_refuse)


def _refuse(name):
    raise AssertionError(f"non-finite {name} in JSON")


# ---------------------------------------------------------------------------------------------- fk
def test_fk_json_matches_the_library_exactly():
    out = js("fk", "ur5", *UR5_Q)
    assert FK_KEYS <= set(out)
    chain = screwcli.load("ur5")
    q = np.array([float(x) for x in UR5_Q])
    g = chain.fk(q)
    assert out["robot"] == "ur5" and out["base"] == chain.base and out["tip"] == chain.tip
    assert out["joints"] == list(chain.joint_names)
    assert out["q"] == q.tolist()
    assert out["pose"] == g.tolist()  # full precision: floats round-trip through JSON
    assert out["position"] == g[:3, 3].tolist()
    assert out["quaternion_wxyz"] == quaternion.from_matrix(g[:3, :3]).tolist()


def test_fk_panda_home_pose_is_yourdfpys():
    import yourdfpy

    model = yourdfpy.URDF.load(PANDA, load_meshes=False, build_collision_scene_graph=False)
    want = model.get_transform("panda_hand", "panda_link0")
    out = js("fk", "panda", "--home", "--tip", "panda_hand")
    np.testing.assert_allclose(out["pose"], want, atol=1e-12)
    assert out["q"] == [0.0] * 7


def test_fk_scara_known_values_and_readings():
    """MLS Example 3.1 closed form; rpy and ZYZ read back to the same rotation (scipy as oracle)."""
    from scipy.spatial.transform import Rotation

    q = [0.3, -0.7, 1.1, -0.2]
    out = js("fk", "scara", *q)
    np.testing.assert_allclose(out["pose"], scara_fk(np.array(q)), atol=1e-12)
    R = np.array(out["pose"])[:3, :3]
    w, x, y, z = out["quaternion_wxyz"]
    assert w >= 0
    np.testing.assert_allclose(Rotation.from_quat([x, y, z, w]).as_matrix(), R, atol=1e-12)
    np.testing.assert_allclose(Rotation.from_euler("ZYX", out["rpy"][::-1]).as_matrix(), R, atol=1e-12)
    np.testing.assert_allclose(Rotation.from_euler("ZYZ", out["euler_zyz"]).as_matrix(), R, atol=1e-12)


@pytest.mark.parametrize(
    "args, q1",
    [
        (["0", "-1.57", "1.2", "0", "0", "0"], -1.57),
        (["0", "-.5", "1.2", "0", "0", "0"], -0.5),
        (["0", "-1e-3", "1.2", "0", "0", "0"], -1e-3),
        (["--", "0", "-1.57", "1.2", "0", "0", "0"], -1.57),
        (["0", "--precision", "3", "-2", "1.2", "0", "0", "0"], -2.0),
    ],
)
def test_negative_numbers_need_no_double_dash(args, q1):
    if args[0] == "--":
        out = js("fk", "ur5", *args[1:])  # "--" itself must come last: js() appends --json
    else:
        out = js("fk", "ur5", *args)
    assert out["q"][1] == q1


def test_an_option_value_may_be_negative_and_unknown_options_still_fail():
    fails("fk", "ur5", *UR5_Q, "--precision", "-1", match="--precision")
    fails("fk", "ur5", *UR5_Q, "--frobnicate", match="No such option '--frobnicate'")
    fails("fk", "ur5", "-x", *UR5_Q, match="No such option")


def test_deg_converts_revolute_values_only_and_json_stays_in_radians():
    out = js("fk", "scara", "90", "-45", "30", "0.1", "--deg")
    assert out["q"] == pytest.approx([math.pi / 2, -math.pi / 4, math.pi / 6, 0.1], abs=1e-15)
    np.testing.assert_allclose(out["pose"], scara_fk(np.array(out["q"])), atol=1e-12)


def test_set_by_name_in_any_order_with_home_and_over_q():
    a = js("fk", "scara", "--set", "lift=0.1", "--set", "shoulder=0.2", "--set", "wrist=0", "--set", "elbow=-0.3")
    assert a["q"] == [0.2, -0.3, 0.0, 0.1]
    b = js("fk", "scara", "--home", "--set", "elbow=-0.3")
    assert b["q"] == [0.0, -0.3, 0.0, 0.0]
    c = js("fk", "scara", "1", "2", "3", "0.1", "--set", "elbow=-0.3")
    assert c["q"] == [1.0, -0.3, 3.0, 0.1]
    d = js("fk", "scara", "--home", "--set", "elbow=90", "--deg")
    assert d["q"][1] == pytest.approx(math.pi / 2)


def test_set_errors():
    fails("fk", "scara", "--home", "--set", "elbw=1", match="'elbw' is not a joint of the chain base_link -> tool; "
          "did you mean elbow?")
    fails("fk", "scara", "--home", "--set", "elbow", match="expected NAME=VALUE")
    fails("fk", "scara", "--home", "--set", "elbow=1", "--set", "elbow=2", match="set twice")
    fails("fk", "scara", "--set", "elbow=1", match="no value for shoulder, wrist, lift")
    fails("fk", "scara", "--home", "--set", "elbow=abc", match="--set elbow: 'abc' is not a number")


def test_set_on_a_mimic_joint_names_its_master():
    fails("fk", PANDA, "--tip", "panda_rightfinger", "--home", "--set", "panda_finger_joint2=0.01",
          match="joint 'panda_finger_joint2' mimics 'panda_finger_joint1'; set panda_finger_joint1 instead")


def test_no_values_needs_home():
    msg = fails("fk", "scara", match="no joint values")
    assert "4 joint values (shoulder, elbow, wrist, lift)" in msg and "--home" in msg
    fails("fk", "scara", "--home", "1", "2", "3", "4", match="give joint values or --home, not both")


@pytest.mark.parametrize(
    "values, match",
    [
        (["1", "2"], "expected 4 joint values (shoulder, elbow, wrist, lift), got 2"),
        (["1", "2", "3", "4", "5"], "expected 4 joint values (shoulder, elbow, wrist, lift), got 5"),
        (["1", "x", "3", "0"], "value 2 for elbow: 'x' is not a number"),
        (["1", "nan", "3", "0"], "value 2 for elbow: nan is not a finite number"),
        (["1", "2", "inf", "0"], "value 3 for wrist: inf is not a finite number"),
        (["1", "2", "-inf", "0"], "value 3 for wrist: -inf is not a finite number"),
        (["1", "2", "3", "1,5"], "value 4 for lift: '1,5' is not a number"),
    ],
)
def test_bad_values(values, match):
    fails("fk", "scara", *values, match=match)


def test_out_of_limits_warns_and_strict_limits_fails():
    r = run("fk", "scara", "0", "0", "0", "0.5", "--json")  # lift's limits are [-0.3, 0]
    assert r.exit_code == 0
    assert r.stderr.strip() == "screw: warning: lift = 0.5 m is above its upper limit 0 m"
    json.loads(r.stdout)
    fails("fk", "scara", "0", "0", "0", "0.5", "--strict-limits",
          match="lift = 0.5 m is above its upper limit 0 m (--strict-limits)")
    fails("fk", "scara", "-200", "0", "0", "0", "--deg", "--strict-limits",
          match="shoulder = -200 deg is below its lower limit -150 deg")
    assert run("fk", "scara", "0", "0", "0", "-0.1", "--strict-limits").exit_code == 0


def test_robot_from_stdin():
    text = open(erd("ur_description/urdf/ur5_robot.urdf")).read()
    out = js("fk", "-", *UR5_Q, "--tip", "tool0", input=text)
    assert out["pose"] == js("fk", "ur5", *UR5_Q)["pose"]
    fails("fk", "-", "--home", input="", match="<stdin>: empty input")


def test_base_and_tip():
    out = js("fk", PANDA, "--base", "panda_link2", "--tip", "panda_link5", "0", "0", "0")
    assert out["base"] == "panda_link2" and out["tip"] == "panda_link5"
    assert out["joints"] == ["panda_joint3", "panda_joint4", "panda_joint5"]
    fails("fk", PANDA, "--tip", "panda_hnd", "--home", match="no link named 'panda_hnd' (for --tip); did you mean "
          "panda_hand")
    up = js("fk", PANDA, "--base", "panda_link5", "--tip", "panda_link2", "0", "0", "0")  # the tip above the base
    assert up["joints"] == ["panda_joint5", "panda_joint4", "panda_joint3"]


def test_precision_shapes_tables_only():
    assert "0.80000000" in ok("fk", "planar_2r", "0", "0", "--precision", "8").stdout
    assert "0.8 " in ok("fk", "planar_2r", "0", "0", "--precision", "1").stdout
    assert js("fk", "planar_2r", "0.1", "0.2", "--precision", "1") == js("fk", "planar_2r", "0.1", "0.2")


def test_json_and_csv_are_exclusive():
    fails("fk", "scara", "--home", "--json", "--csv", match="--json and --csv are exclusive")


def test_csv_single_configuration():
    r = ok("fk", "planar_2r", "0.1", "0.2", "--csv")
    header, row = r.stdout.splitlines()
    assert header.split(",")[:5] == ["shoulder", "elbow", "x", "y", "z"]
    g = screwcli.load("planar_2r").fk([0.1, 0.2])
    assert [float(x) for x in row.split(",")[2:5]] == g[:3, 3].tolist()


# ---------------------------------------------------------------------------------------------- jacobian
@pytest.mark.parametrize("frame", ["spatial", "body", "hybrid"])
def test_jacobian_json_matches_the_library(frame):
    out = js("jacobian", "ur5", *UR5_Q, "--frame", frame)
    assert JACOBIAN_KEYS <= set(out)
    assert out["frame"] == frame
    assert out["rows"] == ["vx", "vy", "vz", "wx", "wy", "wz"]
    chain = screwcli.load("ur5")
    assert out["jacobian"] == chain.jacobian([float(x) for x in UR5_Q], frame).tolist()


def test_jacobian_default_frame_is_spatial_and_bad_frame_fails():
    assert js("jacobian", "planar_2r", "0", "0")["frame"] == "spatial"
    fails("jacobian", "planar_2r", "0", "0", "--frame", "world", match="'world' is not one of")


# ---------------------------------------------------------------------------------------------- singular
def test_singular_exit_codes_and_json():
    out = js("singular", "elbow", "0", "0", "0", "0", "0", "0")
    assert SINGULAR_KEYS <= set(out)
    assert out["singular"] is True and out["rank"] < out["full_rank"] == 6
    assert set(out["manipulability"]) == {"sigma_min", "inverse_condition", "yoshikawa"}
    assert {c["case"] for c in out["cases"]} <= set(singularity.CASES)
    assert all(set(c) == {"case", "joints"} for c in out["cases"])
    assert run("singular", "elbow", "0", "0", "0", "0", "0", "0").exit_code == 1
    r = run("singular", "ur5", "0", "-1.57", "1.2", "0", "0.3", "0")
    assert r.exit_code == 0 and "regular: full rank 6" in r.stdout


def test_singular_json_matches_the_library():
    q = [0.1, -1.2, 1.0, 0.0, 0.0, 0.4]
    out = js("singular", "ur5", *q)
    rep = singularity.analyze(screwcli.load("ur5"), np.array(q))
    want = rep.to_dict()
    assert {k: out[k] for k in want} == want
    assert out["singular"] is True  # wrist_2 = 0: wrist_1 and wrist_3 axes are parallel
    np.testing.assert_allclose(np.prod(out["singular_values"]), out["manipulability"]["yoshikawa"], atol=1e-15)


def test_singular_tol():
    q = ["0", "-1.57", "1.2", "0", "1e-6", "0"]
    assert run("singular", "ur5", *q).exit_code == 0
    assert run("singular", "ur5", *q, "--tol", "1e-3").exit_code == 1
    assert js("singular", "ur5", *q, "--tol", "1e-3")["tol"] == 1e-3
    fails("singular", "ur5", *q, "--tol", "0", match="--tol")
    fails("singular", "ur5", *q, "--tol", "nan", match="--tol")


# ---------------------------------------------------------------------------------------------- info, robots
def test_info_json():
    out = js("info", "scara")
    chain = screwcli.load("scara")
    assert out["joints"] == list(chain.joint_names)
    assert [j["twist"] for j in out["moving_joints"]] == chain.twists.tolist()
    assert [j["pitch"] for j in out["moving_joints"]] == [0.0, 0.0, 0.0, None]  # prismatic: inf -> null
    assert out["home"] == chain.home.tolist()
    assert out["variables"][3] == {"name": "lift", "kind": "prismatic", "lower": -0.3, "upper": 0.0,
                                   "velocity": 0.5, "effort": 200.0}
    assert [t["on_chain"] for t in out["tree"]] == [True] * 5


def test_info_marks_mimic_joints():
    out = js("info", PANDA, "--tip", "panda_rightfinger")
    finger = out["moving_joints"][-1]
    assert finger["name"] == "panda_finger_joint2" and finger["mimic"] == "panda_finger_joint1"
    assert finger["variable"] == "panda_finger_joint1"
    assert "panda_finger_joint2" not in out["joints"]


@pytest.mark.slow  # every robot
def test_robots_json():
    out = js("robots")
    by_name = {r["name"]: r for r in out["robots"]}
    assert by_name["scara"]["joints"] == 4 and by_name["scara"]["tip"] == "tool"
    assert by_name["panda"]["joints"] == 7 and by_name["panda"]["tip"] == "panda_hand"
    assert by_name["ur5"]["joints"] == 6
    assert list(by_name)[:5] == ["scara", "elbow", "stanford", "planar_2r", "collinear_2r"]


# ---------------------------------------------------------------------------------------------- files that fail
def write(tmp_path, text, name="robot.urdf"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


FLOATING = """<robot name="f"><link name="world"/><link name="base"/><link name="l1"/>
<joint name="free" type="floating"><parent link="world"/><child link="base"/></joint>
<joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint></robot>"""


def test_error_paths_are_one_line(tmp_path):
    fails("fk", tmp_path / "missing.urdf", "--home", match="no such file")
    fails("fk", tmp_path, "--home", match="is a directory")
    fails("fk", "pand", "--home", match="did you mean panda")
    data = open(PANDA).read()
    fails("fk", write(tmp_path, data[: len(data) // 2]), "--home", match="not well-formed XML at line")
    ent = '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY e "x">]><robot name="r"><link name="&e;"/></robot>'
    fails("fk", write(tmp_path, ent), "--home", match="entities")
    fails("info", write(tmp_path, FLOATING), match="joint 'free' between 'world' and 'base' is floating")
    assert js("fk", write(tmp_path, FLOATING), "--base", "base", "0.5")["joints"] == ["j1"]


def test_unexpected_errors_are_one_line_and_debug_shows_the_traceback(monkeypatch):
    from screwcli.cli import results

    def boom(chain, batch):
        raise RuntimeError("kaboom")

    monkeypatch.setattr(results, "fk", boom)
    msg = fails("fk", "planar_2r", "0", "0", match="unexpected RuntimeError: kaboom")
    assert "re-run with --debug" in msg
    r = run("fk", "planar_2r", "0", "0", "--debug")
    assert r.exit_code == 2 and "Traceback" in r.stderr and "kaboom" in r.stderr
    r = run("--debug", "fk", "planar_2r", "0", "0")
    assert r.exit_code == 2 and "Traceback" in r.stderr


def test_debug_shows_the_traceback_of_user_errors_too():
    r = run("fk", "planar_2r", "0", "--debug")
    assert r.exit_code == 2 and "Traceback" in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("screw: error: expected 2 joint values")


def test_usage_errors_are_one_line():
    fails("fk", match="Missing argument 'ROBOT'; see 'screw fk --help'")
    fails("bogus", match="No such command 'bogus'")


def test_version():
    assert ok("--version").stdout.strip() == f"screw, version {screwcli.__version__}"

"""``screw diff`` and :func:`screwcli.analysis.diff.diff`: real edits of example-robot-data's UR5 and Panda, checked
against
yourdfpy's transform graph of the two files and against the distance an origin was moved."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import erd
from helpers import run

from screwcli import ScrewError
from screwcli.analysis.diff import TOL, diff, rotation_angle

UR5 = erd("ur_description/urdf/ur5_robot.urdf")
PANDA = erd("panda_description/urdf/panda.urdf")
UR5_TEXT = open(UR5).read()
PANDA_TEXT = open(PANDA).read()
SAMPLES = 200  # enough for the maxima of a few degrees of freedom, and fast


def edited(tmp_path, text: str, *changes: tuple[str, str], name: str = "b.urdf") -> str:
    """A copy of ``text`` with each ``(old, new)`` replaced exactly once, written to ``tmp_path``."""
    for old, new in changes:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return str(path)


LIFT_ORIGIN = '<origin rpy="0.0 1.57079632679 0.0" xyz="0.0 0.13585 0.0"/>'


def kinds(report):
    return [(d.kind, d.joint, d.field) for d in report.differences]


def yourdfpy_tip(path: str, joints, q, base: str, tip: str) -> np.ndarray:
    """The tip pose of ``path`` at ``q`` by yourdfpy's transform graph (its own mimic handling)."""
    import yourdfpy

    model = yourdfpy.URDF.load(path, load_meshes=False, build_collision_scene_graph=False)
    model.update_cfg(dict(zip(joints, q, strict=True)))
    return model.get_transform(tip, base)


# ---------------------------------------------------------------------------------------------- the same
def test_a_file_against_itself_by_path_by_name_and_a_copy_is_the_same(tmp_path):
    copy = edited(tmp_path, UR5_TEXT)
    for a, b in (("ur5", UR5), (UR5, "ur5"), (UR5, copy), ("ur5", "ur5")):
        r = diff(a, b, samples=SAMPLES)
        assert r.same and r.differences == () and r.pose_skipped is None
        assert r.pose.max_position_error == 0.0 and r.pose.max_rotation_error == 0.0
        assert (r.pose.tip, r.pose.samples) == ("tool0", SAMPLES)


def test_panda_by_name_and_by_path_compare_the_registered_tip():
    """The name registers panda_hand; the path alone would default to panda_hand_tcp: the name's tip wins."""
    r = diff("panda", PANDA, samples=SAMPLES)
    assert r.same and r.pose.tip == "panda_hand" and len(r.pose.joints) == 7


def test_visuals_collisions_inertia_meshes_and_the_robot_name_are_ignored(tmp_path):
    b = edited(tmp_path, UR5_TEXT,
               ("meshes/ur5/visual/base.dae", "meshes/other/base.stl"),
               ('<mass value="4.0"/>', '<mass value="40.0"/>'),
               ('<robot name="ur5"', '<robot name="ur5_from_the_vendor"'),
               ('<dynamics damping="0.0" friction="0.0"/>\n  </joint>\n  <link name="upper_arm_link">',
                '<dynamics damping="9.0" friction="1.0"/>\n  </joint>\n  <link name="upper_arm_link">'))
    assert diff(UR5, b, samples=SAMPLES).same


def test_a_change_within_tol_is_the_same_and_beyond_it_is_not(tmp_path):
    b = edited(tmp_path, UR5_TEXT, (LIFT_ORIGIN, LIFT_ORIGIN.replace("0.13585", "0.1358500001")))  # 1e-10 m
    assert diff(UR5, b, samples=SAMPLES).same
    r = diff(UR5, b, samples=SAMPLES, tol=1e-11)
    assert kinds(r)[0] == ("changed", "shoulder_lift_joint", "origin.xyz")
    assert r.pose.max_position_error == pytest.approx(1e-10, abs=1e-15)


# ---------------------------------------------------------------------------------------------- differences
def test_an_origin_moved_by_a_millimetre_moves_the_tip_by_exactly_that(tmp_path):
    """The shoulder_lift origin moves 1 mm along x of shoulder_link: the tip moves 1 mm at every q."""
    b = edited(tmp_path, UR5_TEXT, (LIFT_ORIGIN, LIFT_ORIGIN.replace('xyz="0.0 ', 'xyz="0.001 ')))
    r = diff(UR5, b, samples=SAMPLES)
    assert not r.same
    assert kinds(r) == [("changed", "shoulder_lift_joint", "origin.xyz"), ("pose", None, "position")]
    d = r.differences[0]
    assert (d.a, d.b) == ([0.0, 0.13585, 0.0], [0.001, 0.13585, 0.0])
    assert r.pose.max_position_error == pytest.approx(1e-3, abs=1e-12)
    assert r.pose.max_rotation_error == 0.0
    # the tip positions reported are yourdfpy's at the worst configuration
    q = r.pose.worst_position_q
    ga = yourdfpy_tip(UR5, r.pose.joints, q, "world", "tool0")
    gb = yourdfpy_tip(b, r.pose.joints, q, "world", "tool0")
    np.testing.assert_allclose(r.differences[1].a, ga[:3, 3], atol=1e-12)
    np.testing.assert_allclose(r.differences[1].b, gb[:3, 3], atol=1e-12)
    assert np.linalg.norm(ga[:3, 3] - gb[:3, 3]) == pytest.approx(r.pose.max_position_error, abs=1e-12)


def test_a_flipped_axis_against_yourdfpy_at_every_sample(tmp_path):
    elbow = '<origin rpy="0.0 0.0 0.0" xyz="0.0 -0.1197 0.425"/>\n    <axis xyz="0 1 0"/>'
    b = edited(tmp_path, UR5_TEXT, (elbow, elbow.replace('"0 1 0"', '"0 -1 0"')))
    r = diff(UR5, b, samples=20, seed=3)
    assert kinds(r) == [("changed", "elbow_joint", "axis"), ("pose", None, "position"), ("pose", None, "rotation")]
    assert (r.differences[0].a, r.differences[0].b) == ([0.0, 1.0, 0.0], [0.0, -1.0, 0.0])
    # the same 20 configurations (numpy's default_rng(3) within the limits), through yourdfpy
    import yourdfpy

    # the file's limits: 6.28318530718 for every joint but the elbow's 3.14159265359
    lo = np.array([-6.28318530718, -6.28318530718, -3.14159265359, -6.28318530718, -6.28318530718, -6.28318530718])
    hi = -lo
    q = lo + (hi - lo) * np.random.default_rng(3).random((20, 6))
    models = [yourdfpy.URDF.load(p, load_meshes=False, build_collision_scene_graph=False) for p in (UR5, b)]
    perr, rerr = [], []
    for qi in q:
        g = []
        for m in models:
            m.update_cfg(dict(zip(r.pose.joints, qi, strict=True)))
            g.append(m.get_transform("tool0", "world"))
        perr.append(np.linalg.norm(g[0][:3, 3] - g[1][:3, 3]))
        cos = np.clip((np.trace(g[0][:3, :3].T @ g[1][:3, :3]) - 1) / 2, -1, 1)
        rerr.append(math.acos(cos))
    assert r.pose.max_position_error == pytest.approx(max(perr), abs=1e-12)
    assert r.pose.max_rotation_error == pytest.approx(max(rerr), abs=1e-7)  # acos near pi: 1e-8 accurate


def test_a_changed_limit_is_reported_and_the_poses_are_compared_in_the_overlap(tmp_path):
    old = '<limit effort="150.0" lower="-3.14159265359" upper="3.14159265359" velocity="3.15"/>'
    b = edited(tmp_path, UR5_TEXT, (old, old.replace('upper="3.14159265359"', 'upper="1.5"')))
    r = diff(UR5, b, samples=SAMPLES)
    assert kinds(r) == [("changed", "elbow_joint", "limit.upper")]
    assert (r.differences[0].a, r.differences[0].b) == (3.14159265359, 1.5)
    assert r.pose.max_position_error == 0.0
    assert r.pose.worst_position_q.shape == (6,)


def test_a_renamed_joint_pairs_by_its_links_and_keeps_the_pose(tmp_path):
    b = edited(tmp_path, UR5_TEXT, ('<joint name="elbow_joint" type="revolute">',
                                    '<joint name="elbow" type="revolute">'))
    r = diff(UR5, b, samples=SAMPLES)
    assert kinds(r) == [("renamed", "elbow_joint", None)]
    assert (r.differences[0].a, r.differences[0].b) == ("elbow_joint", "elbow")
    assert r.pose is not None and r.pose.max_position_error == 0.0  # q is mapped by the new name


def test_a_renamed_joint_and_child_link_pair_by_place_and_their_children_follow(tmp_path):
    b = edited(tmp_path, UR5_TEXT,
               ('<joint name="elbow_joint" type="revolute">', '<joint name="elbow" type="revolute">'),
               ('<child link="forearm_link"/>', '<child link="forearm"/>'),
               ('<link name="forearm_link">', '<link name="forearm">'),
               ('<parent link="forearm_link"/>', '<parent link="forearm"/>'))
    r = diff(UR5, b, samples=SAMPLES)
    # wrist_1_joint hangs from the renamed link: it is not re-parented
    assert kinds(r) == [("renamed", "elbow_joint", None), ("changed", "elbow_joint", "child")]
    assert r.pose.max_position_error == 0.0


def test_an_ambiguous_rename_is_not_guessed(tmp_path):
    """Two sibling fixed joints with the same origin, both renamed, links too: neither may be paired by place."""
    extra_a = ('<link name="s1"/><link name="s2"/>'
               '<joint name="j1" type="fixed"><parent link="tool0"/><child link="s1"/></joint>'
               '<joint name="j2" type="fixed"><parent link="tool0"/><child link="s2"/></joint></robot>')
    extra_b = extra_a.replace('"j1"', '"k1"').replace('"j2"', '"k2"').replace('"s1"', '"t1"').replace('"s2"', '"t2"')
    a = edited(tmp_path, UR5_TEXT, ("</robot>", extra_a), name="a.urdf")
    b = edited(tmp_path, UR5_TEXT, ("</robot>", extra_b))
    r = diff(a, b, samples=0)
    assert kinds(r) == [("removed", "j1", None), ("removed", "j2", None), ("added", "k1", None),
                        ("added", "k2", None)]
    assert r.differences[0].a == "fixed tool0 -> s1" and r.differences[2].b == "fixed tool0 -> t1"


def test_a_joint_made_fixed_skips_the_pose_and_says_why(tmp_path):
    b = edited(tmp_path, UR5_TEXT, ('<joint name="wrist_2_joint" type="revolute">',
                                    '<joint name="wrist_2_joint" type="fixed">'))
    r = diff(UR5, b, samples=SAMPLES)
    assert kinds(r) == [("changed", "wrist_2_joint", "type")]
    assert r.pose is None and "different variables" in r.pose_skipped and "wrist_2_joint" in r.pose_skipped


def test_a_mimic_added_and_changed(tmp_path):
    finger = '<mimic joint="panda_finger_joint1"/>'
    b = edited(tmp_path, PANDA_TEXT, (finger, '<mimic joint="panda_finger_joint1" multiplier="2"/>'))
    r = diff(PANDA, b, tip="panda_hand", samples=SAMPLES)
    assert kinds(r) == [("changed", "panda_finger_joint2", "mimic")]
    assert (r.differences[0].a, r.differences[0].b) == (["panda_finger_joint1", 1.0, 0.0],
                                                       ["panda_finger_joint1", 2.0, 0.0])
    assert r.pose.max_position_error == 0.0  # the fingers are off the chain to the hand
    # a mimic added on the chain: panda_joint7 follows panda_joint6, so the variables differ
    j7 = '<joint name="panda_joint7" type="revolute">'
    c = edited(tmp_path, PANDA_TEXT, (j7, j7 + '<mimic joint="panda_joint6"/>'), name="c.urdf")
    r = diff(PANDA, c, tip="panda_hand", samples=SAMPLES)
    assert kinds(r) == [("changed", "panda_joint7", "mimic")]
    assert r.differences[0].a is None and "only A has panda_joint7" in r.pose_skipped


def test_a_mimicked_master_renamed_is_no_mimic_change(tmp_path):
    b = edited(tmp_path, PANDA_TEXT, ('<joint name="panda_finger_joint1"', '<joint name="finger1"'),
               ('<mimic joint="panda_finger_joint1"/>', '<mimic joint="finger1"/>'))
    assert kinds(diff(PANDA, b, samples=0)) == [("renamed", "panda_finger_joint1", None)]


def test_a_joint_added_and_the_root_renamed(tmp_path):
    b = edited(tmp_path, UR5_TEXT, ("</robot>", '<link name="cam"/><joint name="cam_joint" type="fixed">'
                                                '<parent link="tool0"/><child link="cam"/></joint></robot>'),
               ('<link name="world"/>', '<link name="map"/>'), ('<parent link="world"/>', '<parent link="map"/>'))
    r = diff(UR5, b, samples=SAMPLES)
    assert kinds(r) == [("changed", None, "root"), ("added", "cam_joint", None)]
    assert r.pose.base == "world" and r.pose.max_position_error == 0.0  # map is world renamed: same chain


def test_tip_and_base_apply_to_both(tmp_path):
    b = edited(tmp_path, UR5_TEXT, (LIFT_ORIGIN, LIFT_ORIGIN.replace('xyz="0.0 ', 'xyz="0.001 ')))
    r = diff(UR5, b, base="shoulder_link", tip="wrist_3_link", samples=SAMPLES)
    assert (r.pose.base, r.pose.tip, len(r.pose.joints)) == ("shoulder_link", "wrist_3_link", 5)
    assert r.pose.max_position_error == pytest.approx(1e-3, abs=1e-12)
    r = diff(UR5, b, tip="shoulder_link", samples=SAMPLES)  # above the moved origin: the same pose
    assert r.pose.max_position_error == 0.0 and not r.same  # the origin change is still reported


def test_samples_zero_compares_no_pose_and_the_seed_repeats():
    r = diff("ur5", UR5, samples=0)
    assert r.same and r.pose is None and "samples=0" in r.pose_skipped
    one, two = (diff("ur5", UR5, samples=5, seed=7).pose for _ in range(2))
    np.testing.assert_array_equal(one.worst_position_q, two.worst_position_q)


def test_rotation_angle_is_accurate_for_small_angles():
    from scipy.spatial.transform import Rotation

    for theta in (1e-12, 1e-6, 0.3, 3.0):
        R = Rotation.from_rotvec(theta * np.array([0.6, 0.0, 0.8])).as_matrix()
        assert rotation_angle(np.eye(3), R) == pytest.approx(theta, rel=1e-9)


@pytest.mark.parametrize("args, words", [
    (("/no/such/file.urdf", UR5), "file.urdf"),
    ((UR5, "-", "-"), "both be -"),
])
def test_bad_input_is_a_screw_error(args, words):
    with pytest.raises(ScrewError, match=words.replace(".", r"\.")):
        diff(*args[:2]) if args[1:] != ("-", "-") else diff("-", "-")


def test_bad_numbers_and_links_are_screw_errors(tmp_path):
    for kw in ({"tol": -1}, {"tol": math.nan}, {"samples": -1}, {"seed": 1.5}):
        with pytest.raises(ScrewError):
            diff(UR5, UR5, **kw)
    b = edited(tmp_path, UR5_TEXT, ('<link name="tool0">', '<link name="flange">'),
               ('<child link="tool0"/>', '<child link="flange"/>'))
    with pytest.raises(ScrewError, match="no link named 'tool0'"):
        diff(UR5, b, tip="tool0")
    assert TOL == 1e-9


# ---------------------------------------------------------------------------------------------- the command
def test_cli_json_keys_and_exit_codes(tmp_path):
    b = edited(tmp_path, UR5_TEXT, (LIFT_ORIGIN, LIFT_ORIGIN.replace('xyz="0.0 ', 'xyz="0.001 ')))
    r = run("diff", UR5, b, "--json", "--samples", "50")
    assert r.exit_code == 1, r.stderr
    out = json.loads(r.stdout)
    assert list(out) == ["a", "b", "same", "tol", "differences", "pose", "pose_skipped"]
    assert out["same"] is False and out["tol"] == 1e-9 and out["pose_skipped"] is None
    assert out["differences"][0] == {"kind": "changed", "joint": "shoulder_lift_joint", "field": "origin.xyz",
                                     "a": [0.0, 0.13585, 0.0], "b": [0.001, 0.13585, 0.0]}
    assert set(out["pose"]) == {"base", "tip", "joints", "samples", "seed", "max_position_error",
                                "max_rotation_error", "worst_position_q", "worst_rotation_q"}
    r = run("diff", "ur5", UR5, "--json", "--samples", "0")
    assert r.exit_code == 0 and json.loads(r.stdout)["pose"] is None


TWO_TIPS = ('<robot name="y"><link name="a"/><link name="b"/><link name="c"/>'
            '<joint name="jb" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>'
            '<joint name="jc" type="continuous"><parent link="a"/><child link="c"/><axis xyz="0 1 0"/></joint>'
            '</robot>')


def test_cli_pose_skipped_speaks_of_flags(tmp_path):
    a = edited(tmp_path, TWO_TIPS, name="a.urdf")
    r = run("diff", a, a, "--json")
    out = json.loads(r.stdout)
    assert r.exit_code == 0 and out["pose"] is None
    assert "several possible tips" in out["pose_skipped"] and "--tip" in out["pose_skipped"]
    assert "tip=" not in out["pose_skipped"]
    assert diff(a, a, tip="c").pose.joints == ("jc",)


def test_no_variables_and_ranges_that_do_not_overlap(tmp_path):
    fixed = '<robot name="f"><link name="a"/><link name="b"/><joint name="j" type="fixed"><parent link="a"/>' \
            '<child link="b"/><origin xyz="1 0 0"/></joint></robot>'
    a = edited(tmp_path, fixed, name="a.urdf")
    b = edited(tmp_path, fixed, ('xyz="1 0 0"', 'xyz="1 0 0.001"'))
    r = diff(a, b, samples=3)
    assert kinds(r) == [("changed", "j", "origin.xyz"), ("pose", None, "position")]
    assert r.pose.joints == () and r.pose.max_position_error == pytest.approx(1e-3, abs=1e-15)
    slide = '<robot name="p"><link name="a"/><link name="b"/><joint name="j" type="prismatic"><parent link="a"/>' \
            '<child link="b"/><axis xyz="1 0 0"/></joint></robot>'
    a = edited(tmp_path, slide, name="a.urdf")
    b = edited(tmp_path, slide, ('<axis xyz="1 0 0"/>', '<axis xyz="1 0 0"/><limit lower="2" upper="3"/>'))
    r = diff(a, b)
    assert kinds(r) == [("changed", "j", "limit.lower"), ("changed", "j", "limit.upper")]
    assert r.pose is None and "do not overlap (A: [-1, 1], B: [2, 3])" in r.pose_skipped
    assert diff(a, a, samples=50).pose.worst_position_q.max() <= 1.0  # unlimited prismatic: within [-1, 1] m


def test_cli_csv_one_row_per_difference(tmp_path):
    b = edited(tmp_path, UR5_TEXT, ('<joint name="elbow_joint" type="revolute">',
                                    '<joint name="elbow" type="revolute">'))
    r = run("diff", UR5, b, "--csv")
    assert r.exit_code == 1
    assert r.stdout == "kind,joint,field,a,b\nrenamed,elbow_joint,,elbow_joint,elbow\n"


def test_cli_table_fits_80_columns_and_shows_small_differences(tmp_path):
    b = edited(tmp_path, UR5_TEXT, (LIFT_ORIGIN, LIFT_ORIGIN.replace("0.13585", "0.1358501")),
               ('<joint name="wrist_3_link-tool0_fixed_joint"', '<joint name="a_much_longer_name_for_the_tool0_joint"'))
    r = run("diff", UR5, b, env={"COLUMNS": "80"})
    assert r.exit_code == 1
    assert max(len(line) for line in r.stdout.splitlines()) <= 80, r.stdout
    assert "0.13585000" in r.stdout and "0.13585010" in r.stdout  # more digits than --precision 4, to tell them apart
    assert "renamed" in r.stdout and "Tip pose" in r.stdout


def test_cli_one_side_from_stdin():
    r = run("diff", "ur5", "-", "--samples", "10", input=UR5_TEXT)
    assert r.exit_code == 0, r.stderr
    assert "same kinematics" in r.stdout


@pytest.mark.parametrize("args, words", [
    (["/no/such/file.urdf", UR5], "file.urdf"),
    (["-", "-"], "cannot both be -"),
    ([UR5, "--tol", "-1"], "--tol"),
    ([UR5, UR5, "--samples", "-2"], "--samples"),
    ([UR5, UR5, "--tip", "nowhere"], "--tip"),
    ([UR5, UR5, "--json", "--csv"], "exclusive"),
])
def test_cli_bad_input_is_one_line_and_exit_2(args, words):
    r = run("diff", *args, input="")
    assert r.exit_code == 2
    assert r.stdout == "" and len(r.stderr.strip().splitlines()) == 1 and words in r.stderr, r.stderr


def test_cli_not_a_urdf_is_exit_2(tmp_path):
    p = tmp_path / "notes.urdf"
    p.write_text("these are not the droids\n")
    r = run("diff", UR5, p)
    assert r.exit_code == 2 and "screw: error:" in r.stderr


@pytest.mark.slow  # a real shell
def test_exit_codes_through_a_real_shell_tell_1_from_2(tmp_path):
    """The README's idiom: `screw diff a b; [ $? -eq 1 ] && echo changed` fires on 1, never on 2."""
    b = edited(tmp_path, UR5_TEXT, ('<joint name="elbow_joint" type="revolute">',
                                    '<joint name="elbow" type="revolute">'))
    screw = os.path.join(os.path.dirname(sys.executable), "screw")
    env = dict(os.environ)

    def shell(a, c):
        line = f'"{screw}" diff "{a}" "{c}" --samples 10 > /dev/null 2>&1; r=$?; [ $r -eq 1 ] && echo changed; exit $r'
        return subprocess.run(["sh", "-c", line], capture_output=True, text=True, env=env, timeout=120)

    same, changed, bad = shell(UR5, "ur5"), shell(UR5, b), shell(UR5, tmp_path / "missing.urdf")
    assert (same.returncode, same.stdout) == (0, "")
    assert (changed.returncode, changed.stdout) == (1, "changed\n")
    assert (bad.returncode, bad.stdout) == (2, "")

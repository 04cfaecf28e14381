"""A new user's second pass on the terminal (#20 items 3 and 5): degrees typed as radians, and messages that
say what they mean (the threshold as a rule, the figures behind --fail-above's exit 1, `screw help CMD`)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from click.testing import CliRunner
from helpers import golden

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
@pytest.mark.slow  # a real process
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


def test_did_you_mean_offers_only_the_close_names():
    code, out, err = run("fk", "ur5", "--home", "--set", "elbw_joint=0.3")
    assert code == 2 and "did you mean elbow_joint? (joints:" in err  # not wrist_1_joint, wrist_2_joint too
    code, out, err = run("fk", "panda", "--home", "--tip", "panda_hnd")
    assert code == 2 and "did you mean panda_hand?" in err


def test_ik_on_a_target_out_of_reach_says_how_far_the_best_answer_is():
    far = ["--position", "5", "0", "0", "--rpy", "0", "0", "0", "--restarts", "2"]
    code, out, err = run("ik", "elbow", *far, "--json")
    best = json.loads(out)
    assert code == 1 and not best["success"]
    code, out, err = run("ik", "elbow", *far)
    assert code == 1
    assert f"NO: not reached; best answer off by {best['position_error']:.3g} m, " in out
    code, out, err = run("ik", "elbow", *far, "--all", "--method", "numeric")
    found = [json.loads(line) for line in run("ik", "elbow", *far, "--all", "--json",
                                                  "--method", "numeric")[1].splitlines()]
    assert code == 1 and not any(o["success"] for o in found)
    i = min(range(len(found)), key=lambda k: found[k]["position_error"])
    assert (f"not reached; best answer (solution {i + 1}) off by {found[i]['position_error']:.3g} m, "
            in out) and "distinct solutions" not in out


def _width(text: str) -> int:
    return max(len(line) for line in text.splitlines())


@pytest.mark.slow  # numeric IK with 60 restarts
def test_ik_all_fits_80_columns_with_a_row_per_joint():
    target = ["--position", "0.2", "0.5", "0.3", "--rpy", "0.1", "0.2", "0.3", "--all", "--restarts", "40", "--method",
              "numeric"]  # the numeric solver's distinct solutions (the closed form's: tests/test_cli_ik_closed.py)
    for extra in ([], ["--precision", "8"], ["--deg"], ["--precision", "8", "--deg"]):
        deg = ["--deg"] if "--deg" in extra else []  # (--rpy in degrees then: another target)
        found = [json.loads(line) for line in run("ik", "elbow", *target, *deg, "--json")[1].splitlines()]
        code, out, err = run("ik", "elbow", *target, *extra)
        assert code == 0 and _width(out) <= 80, extra
        assert f"{len(found)} distinct solutions within the limits" in out
        # a row per joint, a column per solution, in as many tables side by side as 80 columns need
        waist = [x for line in out.splitlines() if line.startswith("waist ") for x in line.split()[2:]]
        scale = 180 / 3.141592653589793 if "--deg" in extra else 1.0
        digits = 8 if "--precision" in extra else 4
        assert waist == [f"{o['q'][0] * scale:.{digits}f}" for o in found]
    wide = CliRunner().invoke(cli, ["ik", "elbow", *target], env={**ENV, "COLUMNS": "200"}).stdout
    assert "solution   waist (rad)" in wide and _width(wide) <= 200  # wide enough: a row per solution


def test_the_json_help_says_one_object_or_one_per_line():
    assert "one object per file and line" in " ".join(run("check", "--help")[1].split())
    for command in ("info", "scan", "diff", "robots"):
        out = " ".join(run(command, "--help")[1].split())
        assert "--json Print JSON: one object." in out, command
    for command in ("fk", "jacobian", "singular"):
        assert "one object per configuration and line" in " ".join(run(command, "--help")[1].split()), command
    assert "one object per target (per solution with --all) and line" in " ".join(run("ik", "--help")[1].split())


def test_info_dot_speaks_in_flags_and_long_candidate_lists_are_cut_to_ten(tmp_path):
    links = "".join(f'<link name="l{i}"/>' for i in range(15))  # l0, the root, and 14 leaves below it
    joints = "".join(f'<joint name="j{i}" type="revolute"><parent link="l0"/><child link="l{i}"/>'
                     f'<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
                     for i in range(1, 15))
    urdf = tmp_path / "star.urdf"
    urdf.write_text(f'<robot name="star">{links}{joints}</robot>', encoding="utf-8")
    code, out, err = run("info", str(urdf), "--dot")
    assert code == 0 and out.startswith("digraph")
    assert "tip=LINK" not in err and "choose one with --tip LINK" in err
    assert err.count("(1 joint)") == 10 and "(14 in all;" in err


def test_scan_vary_holds_the_other_joints_within_their_limits_and_says_so_once():
    import screwcli

    panda = screwcli.load("panda")
    j4 = panda.joint_names.index("panda_joint4")  # limits -3.0718 .. -0.0698: 0 is outside
    middle = (panda.lower[j4] + panda.upper[j4]) / 2
    code, out, err = run("scan", "panda", "--vary", "panda_joint1,panda_joint2", "-n", "200", "--json")
    assert code == 0
    fixed = json.loads(out)["fixed"]
    assert fixed["panda_joint4"] == middle and fixed["panda_joint3"] == 0.0 and fixed["panda_joint7"] == 0.0
    assert err == (f"screw: held at the middle of their range, since 0 is outside it: panda_joint4 = {middle:.6g} "
                   "rad (--set NAME=VALUE holds them elsewhere)\n")  # and no warning about a --set never given
    code, out, err = run("scan", "panda", "--vary", "panda_joint1", "--set", "panda_joint4=-1", "-n", "200", "--json")
    assert code == 0 and json.loads(out)["fixed"]["panda_joint4"] == -1.0 and err == ""
    code, out, err = run("scan", "panda", "--vary", "panda_joint1", "--set", "panda_joint4=1", "-n", "200", "--json")
    assert err.count("\n") == 1 and err.startswith("screw: warning: --set panda_joint4 = 1 rad is above")


def test_check_gives_a_long_path_once_shortened_from_the_left(tmp_path):
    folder = tmp_path / ("a_very_long_directory_name_for_testing" * 2) / "another_long_subdirectory_of_robots"
    folder.mkdir(parents=True)
    urdf = folder / "scara_with_a_long_file_name.urdf"
    from conftest import BUNDLED

    urdf.write_text((BUNDLED / "scara.urdf").read_text(encoding="utf-8").replace('xyz="0 0 1"', 'xyz="0 0 0"'),
                    encoding="utf-8")
    for columns in (80, 200):
        r = CliRunner().invoke(cli, ["check", str(urdf)], env={**ENV, "COLUMNS": str(columns)})
        assert r.exit_code == 1
        lines = r.stdout.splitlines()
        assert max(map(len, lines)) <= columns
        assert lines[0].startswith("…") and lines[0].endswith("scara_with_a_long_file_name.urdf: FAILED, 4 errors, "
                                                              "0 warnings")
        assert str(urdf)[-(len(lines[0].split(": FAILED")[0]) - 1):] == lines[0].split(": FAILED")[0][1:]
        assert str(folder) not in r.stdout and "zero axis" in r.stdout


def test_diff_never_folds_inside_a_name(tmp_path):
    from conftest import BUNDLED

    joint, link = "panda_grasptarget_hand_joint_with_a_long_name", "panda_grasptarget_hand_link_with_a_long_name"
    text = (BUNDLED / "planar_2r.urdf").read_text(encoding="utf-8")
    text = text.replace('name="shoulder"', f'name="{joint}"').replace('"tool"', f'"{link}"')
    long_elbow = "elbow_joint_of_the_second_robot_named_at_length"
    text = text.replace('"elbow"', f'"{long_elbow}"')
    text = text.replace('"link1"', '"link_one_of_the_second_robot_named_at_length"')
    b = tmp_path / "long_names.urdf"
    b.write_text(text, encoding="utf-8")
    for columns in (80, 200):
        for extra in ([], ["--precision", "8"]):
            r = CliRunner().invoke(cli, ["diff", "planar_2r", str(b), *extra], env={**ENV, "COLUMNS": str(columns)})
            assert r.exit_code == 1
            assert max(map(len, r.stdout.splitlines())) <= columns
            rows = [line.strip() for line in r.stdout.splitlines()]
            for name in (joint, link, long_elbow):  # whole on one line, or shortened with a marker
                assert name in r.stdout or any(row.endswith("…") and name.startswith(row.split()[-1][:-1])
                                               for row in rows if row)
                # never the rest of a name alone on the next line (the old 'panda_grasptarget_ha' / 'nd')
                assert not any(row and name.endswith(row) and row != name for row in rows), name


def test_every_help_fits_80_columns():
    commands = ["", "robots", "info", "check", "fk", "jacobian", "singular", "scan", "diff", "ik", "draw", "export"]
    for command in commands:
        for columns in (80, 200):
            r = CliRunner().invoke(cli, [*([command] if command else []), "--help"],
                                   env={**ENV, "COLUMNS": str(columns)})
            assert r.exit_code == 0
            wide = [line for line in r.stdout.splitlines() if len(line) > 80]
            assert not wide, (command, columns, wide)  # examples too: wrapped or shortened in the source


PANDA_Q = ["0", "-0.3", "0", "-1.5", "0", "1.5", "0.7"]
SWEEP = [
    ["robots"], ["info", "panda"], ["info", "ur5"], ["check", "panda"], ["fk", "panda", *PANDA_Q],
    ["jacobian", "panda", *PANDA_Q], ["jacobian", "ur5", "0", "-1", "1", "0", "1", "0", "--frame", "body"],
    ["singular", "panda", *PANDA_Q], ["scan", "ur5", "-n", "300"], ["diff", "ur5", "ur5_limited"],
    ["diff", "panda", "ur5"], ["ik", "ur5", "--position", "0.3", "0.2", "0.4", "--rpy", "3", "0", "1"],
    ["ik", "elbow", "--position", "0.2", "0.5", "0.3", "--rpy", "0.1", "0.2", "0.3", "--all", "--restarts", "30"],
    ["export", "ur5"], ["export", "panda"],
]
TAKES_DEG = {"info", "fk", "jacobian", "singular", "scan", "ik"}


@pytest.mark.slow  # every command in every form
@pytest.mark.parametrize("args", SWEEP, ids=[" ".join(a[:2]) for a in SWEEP])
def test_every_command_fits_80_columns_at_both_precisions_with_and_without_deg(args):
    flags = [[], ["--precision", "8"]]
    if args[0] in TAKES_DEG:
        flags += [["--deg"], ["--precision", "8", "--deg"]]
    for extra in flags if args[0] != "robots" else [[]]:
        r = CliRunner().invoke(cli, [*args, *extra], env=ENV)
        assert r.exit_code in (0, 1), r.stderr
        wide = [line for line in r.stdout.splitlines() if len(line) > 80]
        assert not wide, (extra, wide)


@pytest.mark.parametrize("columns", [80, 200])
def test_ik_all_and_export_golden(columns):
    env = {**ENV, "COLUMNS": str(columns)}
    g = ["--matrix", *(f"{x:.12g}" for x in _elbow_target().flat)]
    out = CliRunner().invoke(cli, ["ik", "elbow", *g, "--all", "--restarts", "60",
                                                     "--method", "numeric"], env=env).stdout
    assert max(map(len, out.splitlines())) <= columns
    # the residuals (1e-13 and below) are rounding, which may differ between machines: left out of the golden
    kept = [line for line in out.splitlines() if "error" not in line.split("   ")[0] and " e-" not in line]
    if columns == 200:
        # a row per solution: its two errors are its last cells
        kept = [" ".join(line.split()[:-2]) if line[:1].isdigit() and "distinct" not in line else line
                for line in kept]
    golden(f"terminal_ik_all_elbow_{columns}.txt", "\n".join(kept) + "\n")
    assert ("solution 1" in out) == (columns == 80)  # a column per solution only where a row per one is too wide
    out = CliRunner().invoke(cli, ["export", "ur5", "--precision", "8"], env=env).stdout
    assert max(map(len, out.splitlines())) <= 80  # a file format: 80 whatever the terminal
    golden(f"terminal_export_ur5_p8_{columns}.txt", out)


def _elbow_target():
    import numpy as np

    import screwcli

    return screwcli.load("elbow").fk(np.array([0.3, -0.5, 1.1, 0.4, 0.8, -0.6]))


@pytest.mark.slow  # a picture drawn with matplotlib
def test_the_maps_legend_is_outside_the_data():
    import screwcli
    from screwcli.analysis.gridmap import grid_map
    from screwcli.cli.render import picture

    ur5 = screwcli.load("ur5")
    m = grid_map(ur5, ["shoulder_lift_joint", "wrist_2_joint"], {"elbow_joint": 1.0}, grid=41, threshold=0.05)
    fig = picture.plot_map(m, ur5.variable_kinds, size=(800, 600))
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    legend = ax.get_legend()
    assert legend is not None and legend.get_gid() == "legend"
    box, data = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
    assert not box.overlaps(data)  # never over the map
    assert not box.overlaps(ax.xaxis.label.get_window_extent(renderer))
    assert fig.bbox.contains(box.x0, box.y0) and fig.bbox.contains(box.x1, box.y1)  # and inside the picture


def _label_boxes(fig):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    texts = [t for t in ax.texts if (t.get_gid() or "").startswith("label-")]
    from matplotlib.text import Text

    # the text's own box (an annotation's extent would include its leader line)
    return ax, renderer, {t.get_text(): Text.get_window_extent(t, renderer) for t in texts}


@pytest.mark.slow  # pictures drawn
@pytest.mark.parametrize("robot, q, ellipsoid", [
    ("panda", None, None), ("panda", "wrist", "linear"), ("g1", None, None), ("g1", None, "angular")])
def test_joint_labels_overlap_neither_each_other_nor_the_ellipsoid(robot, q, ellipsoid):
    import itertools

    import numpy as np

    import screwcli
    from screwcli.analysis.scene import scene
    from screwcli.cli.render import picture

    chain = screwcli.load(robot)
    q = np.zeros(chain.n) if q is None else np.array([0, -0.3, 0, -1.6, 0, 1.5, 0.7])
    fig = picture.draw(scene(chain, q, ellipsoid), size=(800, 700))
    ax, renderer, boxes = _label_boxes(fig)
    assert sorted(boxes) == sorted(chain.joint_names)  # every joint labelled, once
    for (a, ba), (b, bb) in itertools.combinations(boxes.items(), 2):
        assert not ba.overlaps(bb), (a, b)
    if ellipsoid:
        surface = next(c for c in ax.collections if c.get_gid() == "ellipsoid")
        # the drawn surface's faces, as matplotlib projected them for this figure
        faces = np.concatenate([p.vertices for p in surface.get_paths()])
        faces = faces[np.isfinite(faces).all(axis=1)]
        shown = surface.get_transform().transform(faces)
        lo, hi = shown.min(axis=0), shown.max(axis=0)
        for name, box in boxes.items():
            assert box.x1 <= lo[0] or box.x0 >= hi[0] or box.y1 <= lo[1] or box.y0 >= hi[1], name

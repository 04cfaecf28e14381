"""URDFs as they exist in the wild (issue #9) and hostile ones (issue #10), each defect reproduced by a small file.

Every file here is written for the test; none is copied from a third party. The pattern of each defect is the
one seen in real files (pybullet's models, ROS-Industrial arms, Kinova's vision arm, xacro output).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import yourdfpy

import screwcli
from screwcli.analysis import validate
from screwcli.model import loader

LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def robot(body: str, name: str = "r", decl: str = '<?xml version="1.0"?>\n') -> str:
    return f'{decl}<robot name="{name}">{body}</robot>'


def links(*names):
    return "".join(f'<link name="{n}"/>' for n in names)


def joint(name, parent, child, kind="revolute", axis="0 0 1", extra="", origin='xyz="0 0 0.5"'):
    ax = f'<axis xyz="{axis}"/>' if axis is not None else ""
    lim = LIMIT if kind in ("revolute", "prismatic") else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f"<origin {origin}/>{ax}{lim}{extra}</joint>"
    )


ARM = links("base", "l1", "l2", "tool") + joint("j1", "base", "l1") + joint("j2", "l1", "l2", axis="0 1 0") + joint(
    "j3", "l2", "tool", kind="fixed")


def write(tmp_path, text, name="robot.urdf"):
    path = tmp_path / name
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return str(path)


def load(tmp_path, text, **kw):
    return screwcli.load(write(tmp_path, text), **kw)


def refused(tmp_path, text, match, **kw):
    with pytest.raises(screwcli.ScrewError, match=match) as info:
        load(tmp_path, text, **kw)
    assert "\n" not in str(info.value)
    return str(info.value)


def codes(tmp_path, text, **kw):
    rep = validate.check(write(tmp_path, text), **kw)
    return {(f.level, f.code, f.joint or f.link) for f in rep.findings}, rep


# ---------------------------------------------------------------------------------------------- XML others read
@pytest.mark.parametrize(
    "decl",
    [
        '<?xml version="0.0"?>\n',  # pybullet's models
        '<?xml version="2.5" ?>',
        '\n\n   <?xml version="1.0"?>\n',  # blank lines before the declaration
        '\ufeff<?xml version="1.0" encoding="utf-8"?>\r\n',
        "",
    ],
)
def test_declarations_others_accept(tmp_path, decl):
    assert load(tmp_path, robot(ARM, decl=decl)).n == 2


def test_line_numbers_survive_leading_blank_lines(tmp_path):
    text = "\n\n<?xml version='1.0'?>\n" + robot(links("a", "b") + joint("j", "a", "b", origin='xyz="1 x 0"'), decl="")
    refused(tmp_path, text, "at line 4: 'x' is not a number")


def test_crlf_and_latin1(tmp_path):
    text = robot(ARM.replace("l1", "\u00e9paule"), decl='<?xml version="1.0" encoding="ISO-8859-1"?>\r\n')
    chain = load(tmp_path, text.replace("\n", "\r\n").encode("latin-1"))
    assert "\u00e9paule" in chain.links


def test_undeclared_namespace_prefixes(tmp_path):
    body = ARM.replace('<link name="l1"/>', '<link name="l1"><drake:acceleration value="1"/><visual><xacro:grey/>'
                       '</visual><sensor:camera sensor:fov="1"/></link>')
    body = body.replace('<joint name="j1"', '<joint drake:damping="2" name="j1"')
    text = robot(body)
    assert load(tmp_path, text).n == 2
    found, rep = codes(tmp_path, text)
    assert ("warning", "xacro_leftover", "l1") in found and rep.ok
    (leftover,) = [f for f in rep.findings if f.code == "xacro_leftover"]
    assert "<xacro:grey> at line 2" in leftover.message


def test_default_namespace_on_robot(tmp_path):
    text = robot(ARM).replace('<robot name="r">', '<robot xmlns="http://www.ros.org" name="r">')
    assert load(tmp_path, text).n == 2


def test_a_namespaced_joint_does_not_shorten_a_chain(tmp_path):
    text = robot(ARM.replace('<joint name="j2"', '<u:joint name="j2"').replace("</joint><joint name=\"j3\"",
                 "</u:joint><joint name=\"j3\""))
    assert "<u:joint" in text
    refused(tmp_path, text, "link 'tool' is not below the root 'base'", tip="tool")
    found, _ = codes(tmp_path, text)
    assert ("warning", "namespaced_element", None) in found


# ---------------------------------------------------------------------------------------------- non-kinematic
GARBAGE = [
    '<visual><geometry><plane normal="0 0 1"/></geometry></visual>',
    '<collision><geometry><capsule radius="0.1" length="0.3"/></geometry></collision>',
    '<collision><geometry><cdf filename="x.cdf"/></geometry></collision>',  # pybullet's
    '<inertial><mass value="1,5"/><inertia ixx="a" iyy="1"/></inertial>',
    '<inertial><mass/><origin xyz="1 2"/></inertial>',
    '<visual><geometri><box size="1 1 1"/></geometri></visual>',
    '<visual><geometry><box size="one"/></geometry><material name="m"><color rgba="x"/></material></visual>',
    '<visual><geometry><mesh filename="$(find pkg)/m.stl" scale="1 1"/></geometry></visual>',
    "<sensor name='s' type='camera'><camera><image width='640'/></camera></sensor>",
    "<whatever><nested deeply='1'/></whatever>",
]


@pytest.mark.parametrize("garbage", GARBAGE)
def test_what_kinematics_does_not_read_never_breaks_loading(tmp_path, garbage):
    body = ARM.replace('<link name="l1"/>', f'<link name="l1">{garbage}</link>')
    chain = load(tmp_path, robot(body))
    assert chain.n == 2
    _, rep = codes(tmp_path, robot(body))
    assert rep.ok


def test_top_level_extras_are_ignored(tmp_path):
    extras = (
        '<gazebo reference="l1"><material>Gazebo/Grey</material></gazebo>'
        '<transmission name="t"><type>x</type><joint name="j1"/></transmission>'
        '<ros2_control name="c" type="system"><joint name="j1"><command_interface name="position"/></joint>'
        "</ros2_control>"
        '<material name="blue"><color rgba="0 0 1 1"/></material><disable_collisions link1="a" link2="b"/>'
    )
    assert load(tmp_path, robot(ARM + extras)).n == 2


# ---------------------------------------------------------------------------------------------- xacro
def test_xacro_expression_in_a_kinematic_attribute(tmp_path):
    text = robot(ARM.replace('<axis xyz="0 1 0"/>', '<axis xyz="${axis}"/>'))
    msg = refused(tmp_path, text, r"joint 'j2' <axis xyz='\$\{axis\}'> at line 2 is an unexpanded xacro expression")
    assert "expand it first" not in msg
    assert load(tmp_path, text, tip="l1").n == 1  # the chain short of it still loads
    found, _ = codes(tmp_path, text)
    assert ("error", "xacro_expression", "j2") in found


def test_xacro_source_files_are_expanded_and_their_errors_refused(tmp_path):
    text = '<robot name="r" xmlns:xacro="http://ros.org/wiki/xacro">\n<xacro:include filename="a.xacro"/></robot>'
    refused(tmp_path, text, r"robot.urdf:2: No such file or directory: .*a.xacro$")


# ---------------------------------------------------------------------------------------------- DTDs
DTD_CASES = {
    "utf16-attlist": '<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE robot [<!ATTLIST joint type CDATA '
    '"revolute">]><robot name="r"><link name="a"/><link name="b"/><joint name="j"><parent link="a"/>'
    '<child link="b"/></joint></robot>',
    "utf16-entity": '<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE robot [<!ENTITY e "a">]><robot name="r">'
    '<link name="&e;"/></robot>',
    "doctype-only": '<!DOCTYPE robot><robot name="r"><link name="a"/></robot>',
}


@pytest.mark.parametrize("case", sorted(DTD_CASES))
def test_any_dtd_is_refused_whatever_the_encoding(tmp_path, case):
    text = DTD_CASES[case]
    data = text.encode("utf-16") if "utf16" in case else text.encode()
    refused(tmp_path, data, "declares a DOCTYPE or entities")


def test_utf7_attlist_is_refused(tmp_path):
    data = (b'<?xml version="1.0" encoding="UTF-7"?>+ADw-!DOCTYPE robot +AFs-+ADw-!ATTLIST joint type CDATA '
            b'+ACI-revolute+ACI-+AD4-+AF0-+AD4-<robot name="r"><link name="a"/></robot>')
    refused(tmp_path, data, "DOCTYPE|not readable|not well-formed")


def test_lxml_errors_name_the_line(tmp_path):
    refused(tmp_path, robot(ARM) + "\n<junk/>", r"not well-formed XML at line 3")
    refused(tmp_path, '<?xml version="1.0" encoding="UTF-16"?>\n<robot/>'.encode("utf-16")[:-3],
            "not well-formed XML|not readable")


# ---------------------------------------------------------------------------------------------- numbers
@pytest.mark.parametrize(
    "origin, match",
    [
        ('xyz="0_5 0 0"', "'0_5' is not a number"),
        ('xyz="\u0663 0 0"', "is not a number"),
        ('xyz="1e200 0 0"', r"is beyond ±1e\+100"),
        ('rpy="0 0 inf"', "inf is not a finite number"),
    ],
)
def test_strict_numbers_in_origins(tmp_path, origin, match):
    refused(tmp_path, robot(links("a", "b") + joint("j", "a", "b", origin=origin)), match)


@pytest.mark.parametrize(
    "limit, match",
    [
        ('lower="-1e400" upper="1"', "-1e400 is too large"),
        ('lower="-1" upper="inf"', "inf is not a finite number"),
        ('lower="-1e308" upper="1e308"', r"more than sampling can represent"),
        ('lower="-1" upper="1" velocity="1_0"', "'1_0' is not a number"),
    ],
)
def test_strict_numbers_in_limits(tmp_path, limit, match):
    body = links("a", "b") + (f'<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                              f'<axis xyz="0 0 1"/><limit {limit}/></joint>')
    refused(tmp_path, robot(body), match)


def test_huge_axis_is_normalised_without_overflow(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = load(tmp_path, robot(links("a", "b") + joint("j", "a", "b", axis="0 1e200 1e308")))
        tiny = load(tmp_path, robot(links("a", "b") + joint("j", "a", "b", axis="0 1e-11 0")))
    np.testing.assert_allclose(chain.twists[0, 3:], [0, 1e-108, 1], rtol=1e-15, atol=0)
    np.testing.assert_array_equal(tiny.twists[0, 3:], [0, 1, 0])


def test_axis_without_xyz_is_refused(tmp_path):
    refused(tmp_path, robot(links("a", "b") + joint("j", "a", "b", axis=None, extra="<axis/>")),
            "joint 'j' has <axis> without xyz at line 2")


def test_missing_axis_is_a_warning(tmp_path):
    found, rep = codes(tmp_path, robot(links("a", "b") + joint("j", "a", "b", axis=None)))
    assert ("warning", "no_axis", "j") in found and rep.ok


# ---------------------------------------------------------------------------------------------- re-rooting
def test_no_silent_re_rooting(tmp_path):
    """With the tool's joint deleted, fk --tip tool used to print an identity pose of zero joints."""
    text = robot(links("base", "l1", "tool") + joint("j1", "base", "l1"))
    msg = refused(tmp_path, text, r"link 'tool' is not below the root 'base'", tip="tool")
    assert "base=tool" in msg
    _, rep = codes(tmp_path, text, tip="tool")
    assert not rep.ok and rep.errors[0].code == "not_below"
    assert load(tmp_path, text, base="tool", tip="tool").n == 0  # asked for explicitly: fine


# ---------------------------------------------------------------------------------------------- one chain, not a file
def test_reversed_limits_warn(tmp_path):
    body = links("a", "b") + ('<joint name="j" type="prismatic"><parent link="a"/><child link="b"/>'
                              '<axis xyz="1 0 0"/><limit lower="0" upper="-1" effort="1" velocity="1"/></joint>')
    found, rep = codes(tmp_path, robot(body))
    assert found == {("warning", "reversed_limits", "j")} and rep.ok


def test_spherical_refuses_only_chains_through_it(tmp_path):
    body = ARM + links("head") + joint("neck", "base", "head", kind="spherical")
    assert load(tmp_path, robot(body), tip="tool").n == 2
    refused(tmp_path, robot(body), "joint 'neck' between 'base' and 'head' is spherical", tip="head")
    found, rep = codes(tmp_path, robot(body))
    assert ("warning", "unsupported_joint", "neck") in found and rep.ok


def test_check_lists_every_broken_mimic(tmp_path):
    body = ARM + links("f1", "f2", "f3", "f4") + joint("m1", "l2", "f1", extra='<mimic joint="nope"/>')
    body += joint("m2", "l2", "f2", extra='<mimic joint="j3"/>')  # j3 is fixed
    body += joint("m3", "l2", "f3", extra='<mimic joint="m4"/>') + joint("m4", "l2", "f4", extra='<mimic joint="m3"/>')
    path = write(tmp_path, robot(body))
    assert screwcli.load(path, tip="tool").n == 2
    rep = validate.check(path)
    assert {(f.code, f.joint) for f in rep.errors} == {("broken_mimic", j) for j in ("m1", "m2", "m3", "m4")}
    msgs = " | ".join(f.message for f in rep.errors)
    assert "mimics 'nope', which is not a joint" in msgs and "mimics 'j3', a fixed joint" in msgs
    assert "mimic cycle: m3 -> m4 -> m3" in msgs


@pytest.mark.parametrize("slave_kind, master_kind, mult", [("prismatic", "revolute", 0.05),
                                                            ("revolute", "prismatic", 3.0)])
def test_mimic_across_kinds_matches_yourdfpy(tmp_path, slave_kind, master_kind, mult):
    """The ABB IRB 6700 couples a counterweight piston (prismatic) to joint 2 (revolute): m/rad, or rad/m."""
    body = links("base", "l1", "l2", "tool")
    body += joint("master", "base", "l1", kind=master_kind, axis="0 1 0", origin='xyz="0.1 0 0.4" rpy="0.3 0 0"')
    body += joint("slave", "l1", "l2", kind=slave_kind, axis="1 0 0", origin='xyz="0 0.2 0.1"',
                  extra=f'<mimic joint="master" multiplier="{mult}" offset="0.01"/>')
    body += joint("end", "l2", "tool", kind="fixed", origin='xyz="0 0 0.3"')
    path = write(tmp_path, robot(body))
    chain = screwcli.load(path)
    assert chain.joint_names == ("master",) and chain.variable_kinds == (master_kind,)
    model = yourdfpy.URDF.load(path, build_scene_graph=True, load_meshes=False)
    for q in (0.0, 0.7, -0.4):
        model.update_cfg({"master": q})
        np.testing.assert_allclose(chain.fk([q]), model.get_transform("tool", "base"), atol=1e-12, rtol=0)


# ---------------------------------------------------------------------------------------------- check's new warnings
def test_typo_warnings(tmp_path):
    body = links("a", "b", "c", "d")
    body += joint("typo", "a", "b", axis=None, extra='<axis xzy="0 1 0"/>')
    body += joint("degrees", "b", "c", origin='rpy="0 90 0"')
    body += joint("cad", "c", "d", axis="0 0.000001 1")
    found, rep = codes(tmp_path, robot(body))
    assert ("warning", "unknown_attribute", "typo") in found
    assert ("warning", "large_rpy", "degrees") in found
    assert not any(code == "near_axis" for _, code, _ in found)  # 1e-6 rad off: CAD round-off, on the axis
    (unknown,) = [f for f in rep.findings if f.code == "unknown_attribute"]
    assert "unknown attribute 'xzy'" in unknown.message and "did you mean xyz" in unknown.message


def test_a_urdf_error_is_a_screw_error():
    assert isinstance(loader.URDFError("x", code="c"), screwcli.ScrewError)


# ---------------------------------------------------------------------------------------------- the CLI's words
def test_the_cli_names_flags_where_the_library_names_parameters(tmp_path):
    from helpers import fails

    body = ARM + links("world") + joint("free", "world", "base", kind="floating")
    path = write(tmp_path, robot(body))
    msg = fails("fk", path, "--tip", "tool", "0", "0", match="start the chain past it with --base base")
    assert "base=" not in msg
    fails("info", path, "--tip", "tol", match="no link named 'tol' (for --tip); did you mean tool")
    out = validate.check(path, tip="tool")
    assert "base=base" in out.errors[0].message  # the library's own words


# ---------------------------------------------------------------------------------------------- the default tip
def _arm(*tail):
    body = links("base_link", "link_1", "link_2") + joint("j1", "base_link", "link_1")
    body += joint("j2", "link_1", "link_2", axis="0 1 0")
    return body + "".join(tail)


def test_ros_industrial_fixed_base_leaf_is_not_a_tip(tmp_path):
    body = _arm(links("base"), joint("base_link-base", "base_link", "base", kind="fixed"))
    assert load(tmp_path, robot(body)).tip == "link_2"  # the fixed 'base' leaf has no variable
    body += links("flange", "tool0") + joint("f", "link_2", "flange", kind="fixed")
    body += joint("t", "flange", "tool0", kind="fixed")
    assert load(tmp_path, robot(body)).tip == "tool0"


def test_a_flange_with_cameras_below_it_is_the_tip(tmp_path):
    """Kinova Gen3 "vision": its leaves are three camera frames; its flange end_effector_link is their parent."""
    body = _arm(links("end_effector_link", "camera_link", "camera_depth_frame", "camera_color_frame"),
                joint("ee", "link_2", "end_effector_link", kind="fixed"),
                joint("c0", "end_effector_link", "camera_link", kind="fixed"),
                joint("c1", "camera_link", "camera_depth_frame", kind="fixed"),
                joint("c2", "camera_link", "camera_color_frame", kind="fixed"))
    assert load(tmp_path, robot(body)).tip == "end_effector_link"


def test_sensor_leaves_are_not_tips(tmp_path):
    body = _arm(links("imu_link", "lidar"), joint("imu", "base_link", "imu_link", kind="fixed"),
                joint("lid", "link_1", "lidar", kind="fixed"))
    assert load(tmp_path, robot(body)).tip == "link_2"
    body = _arm(links("wrist_camera"), joint("cam", "link_2", "wrist_camera", kind="fixed"))
    assert load(tmp_path, robot(body)).tip == "link_2"  # a camera at the end stands for the link it is fixed to


HUMANOID = links("torso", "l_arm", "left_hand", "r_arm", "right_hand", "head") + "".join([
    joint("ls", "torso", "l_arm"), joint("lw", "l_arm", "left_hand"), joint("rs", "torso", "r_arm"),
    joint("rw", "r_arm", "right_hand"), joint("neck", "torso", "head")])


def test_candidates_are_listed_best_first(tmp_path):
    refused(tmp_path, robot(HUMANOID), r"several possible tips: left_hand \(2 joints\), right_hand \(2 joints\), "
            r"head \(1 joint\); choose one with tip=LINK")


def test_info_without_tip_shows_the_tree_and_the_candidates(tmp_path):
    import json

    from helpers import run

    path = write(tmp_path, robot(HUMANOID))
    r = run("info", path)
    assert r.exit_code == 0, r.stderr
    assert "3 possible tips below torso; choose one with --tip LINK" in " ".join(r.stdout.split())
    assert "right_hand *  (rw, revolute)" in r.stdout
    out = json.loads(run("info", path, "--json").stdout)
    assert out["tip"] is None and out["candidates"][0] == {"tip": "left_hand", "joints": 2}
    assert {t["name"] for t in out["tree"]} == {"ls", "lw", "rs", "rw", "neck"}
    assert run("info", path, "--csv").stdout.splitlines()[:2] == ["tip,joints", "left_hand,2"]
    assert run("info", path, "--tip", "head").exit_code == 0


# ---------------------------------------------------------------------------------------------- large files
@pytest.mark.slow  # files of 600 to 2,000 joints
def test_large_structures_resolve_right(tmp_path):
    """The linear-time paths give the right answers (tests/benchmarks/bench_loader.py times them)."""
    import synthetic

    chain = load(tmp_path, synthetic.mimics(600))
    assert chain.joint_names == ("j1",) and len(chain.joints) == 600
    assert {j.multiplier for j in chain.joints} == {1.0} and chain.joints[-1].mimic == "j599"
    rep = validate.check(write(tmp_path, synthetic.comb(300)))
    assert rep.ok and len(rep.chains_checked) == 300 and rep.chains_checked[0] == ("s0", "t1")
    rep = validate.check(write(tmp_path, synthetic.star(2000)))
    assert rep.ok and len(rep.chains_checked) == 2000
    assert load(tmp_path, synthetic.star(2000), tip="l1999").joint_names == ("j1999",)


def test_a_chain_whose_home_is_not_finite_is_refused_naming_the_joint(tmp_path, monkeypatch):
    """Origins are bounded (±1e100) so this cannot happen from a file; without the bound, the guard still holds."""
    monkeypatch.setattr(loader, "MAX_MAGNITUDE", float("inf"))
    body = links("a", "b", "c", "d") + joint("j1", "a", "b", origin='xyz="1e308 0 0"')
    body += joint("j2", "b", "c", kind="fixed", origin='xyz="1e308 0 0"') + joint("j3", "c", "d")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no numpy warning leaks
        refused(tmp_path, robot(body), r"joint 'j2': g_st\(0\) is not finite there")


def test_unknown_attribute_warns_of_typos_not_of_extensions(tmp_path):
    limit = '<limit lowr="-1" upper="1" command_effort="80" gear_velocity="3" current="2"/>'
    body = links("a", "b") + joint("j", "a", "b", extra="").replace(LIMIT, limit).replace(
        'type="revolute"', 'type="revolute" dont_collapse="true"')
    found, rep = codes(tmp_path, robot(body))
    msgs = [f.message for f in rep.findings if f.code == "unknown_attribute"]
    assert len(msgs) == 1 and "unknown attribute 'lowr'" in msgs[0] and "did you mean lower" in msgs[0]

"""The loader refuses every bad file with one clear line."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import threading

import numpy as np
import pytest
from conftest import erd

import screwcli
from screwcli.model import source

UR5 = erd("ur_description/urdf/ur5_robot.urdf")
PANDA = erd("panda_description/urdf/panda.urdf")

LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def robot(body: str, name: str = "r") -> str:
    return f'<?xml version="1.0"?>\n<robot name="{name}">{body}</robot>'


def links(*names):
    return "".join(f'<link name="{n}"/>' for n in names)


def joint(name, parent, child, kind="revolute", axis="0 0 1", extra=""):
    ax = f'<axis xyz="{axis}"/>' if axis is not None else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f"{ax}{LIMIT if kind in ('revolute', 'prismatic') else ''}{extra}</joint>"
    )


def load_text(tmp_path, text, **kw):
    path = tmp_path / "robot.urdf"
    path.write_bytes(text.encode() if isinstance(text, str) else text)
    return screwcli.load(str(path), **kw)


def refused(tmp_path, text, match, **kw):
    with pytest.raises(screwcli.ScrewError, match=match) as info:
        load_text(tmp_path, text, **kw)
    msg = str(info.value)
    assert "\n" not in msg, "errors are one line"
    assert isinstance(info.value, ValueError)
    return msg


# ---------------------------------------------------------------------------------------------- XML
def test_truncated_file_is_refused_not_partially_loaded(tmp_path):
    """yourdfpy alone loads this as 4 joints of 16 and validates it; we refuse it."""
    data = open(UR5, "rb").read()[:6000]
    refused(tmp_path, data, r"not well-formed XML at line \d+")


def test_external_entity_is_refused(tmp_path):
    xxe = (
        '<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
        '<robot name="r"><link name="&x;"/></robot>'
    )
    refused(tmp_path, xxe, "DOCTYPE or entities")


def test_billion_laughs_is_refused(tmp_path):
    lol = '<!ENTITY a "lol">'
    lol += "".join(f'<!ENTITY {c} "{("&" + p + ";") * 10}">' for p, c in zip("abcdefgh", "bcdefghi", strict=True))
    text = f'<?xml version="1.0"?><!DOCTYPE r [{lol}]><robot name="r"><link name="&i;"/></robot>'
    refused(tmp_path, text, "entities")


def test_doctype_is_refused(tmp_path):
    refused(tmp_path, '<!DOCTYPE robot SYSTEM "http://example.invalid/robot.dtd"><robot name="r"/>', "DOCTYPE")


def test_not_a_robot(tmp_path):
    refused(tmp_path, "<sdf version='1.6'><model name='x'/></sdf>", r"root element is <sdf>, not <robot>")


def test_binary_garbage(tmp_path):
    refused(tmp_path, bytes(range(256)) * 4, "not well-formed XML|not readable as XML")


def test_empty_file(tmp_path):
    refused(tmp_path, "", "empty")


def test_deep_nesting_is_refused(tmp_path):
    deep = "<a>" * 100_000 + "</a>" * 100_000
    refused(tmp_path, robot(links("a") + deep), "not well-formed XML")


def test_a_urdf_holding_a_stray_xacro_element_is_expanded_with_a_warning(tmp_path):
    # (#18: it was refused as "a xacro file"; Pinocchio reads such files, and xacro expands them to the URDF)
    text = '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:macro name="m"/><link name="a"/></robot>'
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.warns(UserWarning, match=r"holds xacro \(<xacro:macro> at line 1\); expanded with xacro"):
        chain = screwcli.load(str(path))
    assert (chain.base, chain.tip, chain.n) == ("a", "a", 0)


def test_too_large(tmp_path, monkeypatch):
    monkeypatch.setattr(source, "MAX_BYTES", 100)
    refused(tmp_path, robot(links("a" * 200)), "larger than")


# ---------------------------------------------------------------------------------------------- structure
def test_link_with_two_parents(tmp_path):
    body = links("a", "b", "c") + joint("j1", "a", "c") + joint("j2", "b", "c")
    refused(tmp_path, robot(body), r"link 'c' has two parents \(joints 'j1' and 'j2'\)")


def test_cycle(tmp_path):
    body = links("a", "b", "c") + joint("j1", "a", "b") + joint("j2", "b", "c") + joint("j3", "c", "b")
    refused(tmp_path, robot(body), "two parents|cycle")
    body = links("a", "b") + joint("j1", "a", "b") + joint("j2", "b", "a")
    refused(tmp_path, robot(body), "cycle")


def test_duplicate_names(tmp_path):
    refused(tmp_path, robot(links("a", "a")), "two links are named 'a'")
    body = links("a", "b", "c") + joint("j", "a", "b") + joint("j", "b", "c")
    refused(tmp_path, robot(body), "two joints are named 'j'")


def test_unknown_link_in_a_joint(tmp_path):
    refused(tmp_path, robot(links("a") + joint("j", "a", "b")), r"joint 'j': its child link 'b' is not a <link>")


def test_bad_joint_type(tmp_path):
    refused(tmp_path, robot(links("a", "b") + joint("j", "a", "b", kind="hinge")), "type 'hinge'")


def test_zero_axis(tmp_path):
    refused(tmp_path, robot(links("a", "b") + joint("j", "a", "b", axis="0 0 0")), "joint 'j' has a zero axis")


@pytest.mark.parametrize(
    "origin, match",
    [
        ('xyz="1 2"', "must have 3 numbers"),
        ('xyz="1 x 2"', "<origin xyz> at line 2: 'x' is not a number"),
        ('rpy="0 nan 0"', "<origin rpy> at line 2: nan is not a finite number"),
    ],
)
def test_bad_numbers(tmp_path, origin, match):
    body = links("a", "b") + joint("j", "a", "b", extra=f"<origin {origin}/>")
    refused(tmp_path, robot(body), match)


def test_limits_upside_down_mean_unlimited(tmp_path):
    """pybullet's convention for "no limits" (lower 0, upper -1): loaded as unlimited, a warning in check."""
    body = links("a", "b") + (
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
        '<limit lower="0" upper="-1" effort="1" velocity="1"/></joint>'
    )
    chain = load_text(tmp_path, robot(body))
    assert chain.lower.tolist() == [-np.inf] and chain.upper.tolist() == [np.inf]


def test_mimic_errors(tmp_path):
    unknown = links("a", "b") + joint("j", "a", "b", extra='<mimic joint="jj"/>')
    refused(tmp_path, robot(unknown), "mimics 'jj', which is not a joint; did you mean j")
    cycle = (
        links("a", "b", "c")
        + joint("j1", "a", "b", extra='<mimic joint="j2"/>')
        + joint("j2", "b", "c", extra='<mimic joint="j1"/>')
    )
    refused(tmp_path, robot(cycle), "mimic cycle: j1 -> j2 -> j1")
    fixed = links("a", "b", "c") + joint("j1", "a", "b", kind="fixed")
    fixed += joint("j2", "b", "c", extra='<mimic joint="j1"/>')
    refused(tmp_path, robot(fixed), "mimics 'j1', a fixed joint")


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_floating_or_planar_in_the_chain(tmp_path, kind):
    body = links("world", "base", "tip") + joint("free", "world", "base", kind=kind) + joint("j", "base", "tip")
    msg = refused(tmp_path, robot(body), f"joint 'free' between 'world' and 'base' is {kind}")
    assert "start the chain past it with base=base" in msg  # the CLI says --base base
    chain = load_text(tmp_path, robot(body), base="base")
    assert chain.joint_names == ("j",)


def test_non_unit_axis_is_normalised(tmp_path):
    chain = load_text(tmp_path, robot(links("a", "b") + joint("j", "a", "b", axis="0 0 2.5")))
    np.testing.assert_array_equal(chain.twists, [[0, 0, 0, 0, 0, 1]])


def test_missing_axis_defaults_to_x(tmp_path):
    chain = load_text(tmp_path, robot(links("a", "b") + joint("j", "a", "b", axis=None)))
    np.testing.assert_array_equal(chain.twists, [[0, 0, 0, 1, 0, 0]])


def test_missing_robot_name_takes_the_file_name(tmp_path):
    path = tmp_path / "nameless.urdf"
    path.write_text('<robot><link name="a"/><link name="b"/>' + joint("j", "a", "b") + "</robot>")
    assert screwcli.load(str(path)).robot == "nameless"


# ---------------------------------------------------------------------------------------------- base and tip
def test_unknown_tip_names_close_matches():
    with pytest.raises(screwcli.ScrewError, match="no link named 'panda_hnd' .*did you mean panda_hand"):
        screwcli.load(PANDA, tip="panda_hnd")
    with pytest.raises(screwcli.ScrewError, match="no link named 'panda_link00' \\(for base\\)"):
        screwcli.load(PANDA, base="panda_link00", tip="panda_hand")


def test_a_base_that_is_not_an_ancestor_climbs_to_the_common_ancestor():
    chain = screwcli.load(PANDA, base="panda_leftfinger", tip="panda_rightfinger")
    assert chain.links == ("panda_leftfinger", "panda_hand", "panda_rightfinger")
    assert chain.joint_names == ("panda_finger_joint1",)  # the climbed master; joint2 mimics it going down
    assert [(j.name, j.reversed) for j in chain.joints] == [("panda_finger_joint1", True),
                                                            ("panda_finger_joint2", False)]


def test_several_tips_need_a_choice(tmp_path):
    body = links("base", "l1", "l2", "r1") + joint("a", "base", "l1") + joint("b", "l1", "l2")
    body += joint("c", "base", "r1")
    msg = refused(tmp_path, robot(body), r"several possible tips: l2 \(2 joints\), r1 \(1 joint\); choose one "
                  "with tip=LINK")
    assert "--tip" not in msg  # the library speaks of parameters; the CLI maps them to flags


def test_sub_chain_between_two_links():
    chain = screwcli.load(PANDA, base="panda_link2", tip="panda_link5")
    assert chain.joint_names == ("panda_joint3", "panda_joint4", "panda_joint5")
    full = screwcli.load(PANDA, tip="panda_link5")
    q = np.array([0.1, 0.2, 0.3, -0.4, 0.5])
    g0_2 = full.link_poses(q)[..., full.links.index("panda_link2"), :, :]
    np.testing.assert_allclose(g0_2 @ chain.fk(q[2:]), full.fk(q), atol=1e-14)


def test_stdin(monkeypatch):
    data = open(UR5, "rb").read()
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data)))
    chain = screwcli.load("-", tip="tool0")
    assert chain.n == 6 and chain.source == "<stdin>"


def test_empty_stdin(monkeypatch):
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b"")))
    with pytest.raises(screwcli.ScrewError, match="empty input"):
        screwcli.load("-")


def test_directory_is_not_a_urdf(tmp_path):
    with pytest.raises(screwcli.ScrewError, match="is a directory"):
        screwcli.load(str(tmp_path))


def test_nothing_given():
    with pytest.raises(screwcli.ScrewError, match="no robot given"):
        screwcli.load("")


def test_package_uris_and_missing_meshes_do_not_matter(tmp_path):
    body = links("a") + (
        '<link name="b"><visual><geometry><mesh filename="package://nowhere/at/all.stl"/></geometry></visual></link>'
    ) + joint("j", "a", "b")
    assert load_text(tmp_path, robot(body)).n == 1


# ---------------------------------------------------------------------------------------------- no yourdfpy
def test_a_chain_round_trips_through_json_exactly():
    """Chain.to_dict is what a scan's workers rebuild the chain from: JSON keeps every bit."""
    a = screwcli.load(PANDA, tip="panda_rightfinger")
    chain = screwcli.Chain.from_dict(json.loads(json.dumps(a.to_dict())))
    q = np.linspace(-1, 1, a.n)
    np.testing.assert_array_equal(chain.fk(q), a.fk(q))
    assert chain.joints == a.joints


@pytest.mark.slow  # a real process
def test_no_load_imports_yourdfpy():
    code = f"import sys, screwcli; screwcli.load({UR5!r}, tip='tool0'); print('yourdfpy' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "False"


def test_concurrent_loads():
    errors = []

    def work():
        try:
            for _ in range(3):
                assert screwcli.load(UR5, tip="tool0").n == 6
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors


# ---------------------------------------------------------------------------------------------- names
@pytest.mark.slow  # every robot
def test_every_robot_name_loads_with_its_default_tip():
    from screwcli.model import robots

    for entry in robots.entries():
        if entry.tip is None:
            try:
                chain = screwcli.load(entry.name)
            except screwcli.ScrewError as e:
                assert "choose one with tip=LINK" in str(e)
            else:
                assert chain.tip in chain.all_links
            continue
        chain = screwcli.load(entry.name)
        assert chain.tip == entry.tip, entry.name
        assert chain.source == entry.name


def test_a_name_with_a_typo():
    with pytest.raises(screwcli.ScrewError, match="no such file or robot name 'pnda'; did you mean panda"):
        screwcli.load("pnda")

"""screwcli.model.packages: ROS package names -> directories (overrides, package.xml, ROS_PACKAGE_PATH,
AMENT_PREFIX_PATH, example-robot-data) and description URIs -> paths, checked on package trees made here."""

from __future__ import annotations

from pathlib import Path

import pytest

from screwcli import ScrewError
from screwcli.model import robots
from screwcli.model.packages import Packages, parse_package_option, resolve_uri


def package(directory: Path, name: str) -> Path:
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "package.xml").write_text(f'<?xml version="1.0"?>\n<package format="3">\n  <name>{name}</name>\n'
                                           "  <version>1.0.0</version>\n</package>\n")
    return directory


def test_ros_package_path_finds_packages_by_their_manifest_name(tmp_path):
    ws = tmp_path / "ws" / "src"
    a = package(ws / "group" / "arm_dir", "arm_description")  # the directory name is not the package name
    package(a / "nested", "inner")  # no packages inside a package, as rospack
    ignored = package(ws / "skipped" / "gripper", "gripper_description")
    (ws / "skipped" / "CATKIN_IGNORE").write_text("")
    hidden = package(ws / ".hidden" / "h", "hidden_pkg")
    p = Packages(environ={"ROS_PACKAGE_PATH": f"{tmp_path / 'nowhere'}:{ws}"}, bundled=False)
    assert p.find("arm_description") == a
    assert p.locate("arm_description") == (a, "ROS_PACKAGE_PATH")
    for name in ("arm_dir", "inner", "gripper_description", "hidden_pkg"):
        assert p.get(name) is None, name
    assert ignored.is_dir() and hidden.is_dir()


def test_a_ros_package_path_entry_may_be_a_package_itself(tmp_path):
    a = package(tmp_path / "one", "one_pkg")
    assert Packages(environ={"ROS_PACKAGE_PATH": str(a)}, bundled=False).find("one_pkg") == a


def test_first_entry_of_ros_package_path_wins(tmp_path):
    first = package(tmp_path / "a" / "p", "dup")
    package(tmp_path / "b" / "p", "dup")
    env = {"ROS_PACKAGE_PATH": f"{tmp_path / 'a'}:{tmp_path / 'b'}"}
    assert Packages(environ=env, bundled=False).find("dup") == first


def test_ament_prefix_path_share_directories(tmp_path):
    prefix = tmp_path / "install"
    share = package(prefix / "share" / "ur_description", "ur_description")
    marker_only = prefix / "share" / "bare"
    marker_only.mkdir(parents=True)
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True)
    (index / "bare").write_text("")
    (prefix / "share" / "not_a_package").mkdir()
    p = Packages(environ={"AMENT_PREFIX_PATH": f"{tmp_path / 'other'}:{prefix}"}, bundled=False)
    assert p.locate("ur_description") == (share, "AMENT_PREFIX_PATH")
    assert p.find("bare") == marker_only
    assert p.get("not_a_package") is None


def test_the_nearest_package_xml_above_the_file(tmp_path):
    outer = package(tmp_path / "outer", "outer_pkg")
    inner = package(outer / "robots" / "inner", "inner_pkg")
    (inner / "urdf").mkdir()
    robot = inner / "urdf" / "robot.urdf.xacro"
    robot.write_text("<robot/>")
    p = Packages(anchor=robot, environ={}, bundled=False)
    assert p.own_package() == ("inner_pkg", inner)
    assert p.locate("inner_pkg") == (inner, "package.xml")
    assert p.get("outer_pkg") is None  # only the nearest one


def test_overrides_win_over_everything(tmp_path):
    on_path = package(tmp_path / "path" / "x", "x_pkg")
    given = tmp_path / "given"
    given.mkdir()
    p = Packages({"x_pkg": given}, environ={"ROS_PACKAGE_PATH": str(tmp_path / "path")}, bundled=False)
    assert p.locate("x_pkg") == (given, "--package")
    assert on_path.is_dir()


def test_example_robot_data_is_known_by_its_package_uri_name():
    erd = robots.example_robot_data_dir()
    if erd is None:
        pytest.skip("example-robot-data is not installed")
    p = Packages(environ={})
    root = p.find("example-robot-data")
    mesh = resolve_uri("package://example-robot-data/robots/ur_description/meshes/ur5/visual/base.dae", p)
    assert root == erd.parent and mesh.is_file()
    assert Packages(environ={}, bundled=False).get("example-robot-data") is None


def test_unknown_package_says_where_it_looked_and_what_to_type(tmp_path):
    package(tmp_path / "ur_description", "ur_description")
    p = Packages(environ={"ROS_PACKAGE_PATH": str(tmp_path)}, anchor=tmp_path / "r.urdf", bundled=False)
    with pytest.raises(ScrewError) as e:
        p.find("ur_descripton")
    msg = str(e.value)
    assert e.value.param == "package"
    assert "'ur_descripton' not found" in msg and "ROS_PACKAGE_PATH" in msg and "AMENT_PREFIX_PATH (not set)" in msg
    assert "package=ur_descripton=DIR" in msg and "did you mean ur_description?" in msg


def test_a_manifest_with_a_dtd_is_not_read(tmp_path):
    d = tmp_path / "evil"
    d.mkdir()
    (d / "package.xml").write_text('<!DOCTYPE p [<!ENTITY n "evil_pkg">]><package><name>&n;</name></package>')
    assert Packages(environ={"ROS_PACKAGE_PATH": str(tmp_path)}, bundled=False).get("evil_pkg") is None


def test_parse_package_option(tmp_path):
    assert parse_package_option(f"arm={tmp_path}") == ("arm", tmp_path)
    for bad, words in (("arm", "not NAME=DIR"), ("=x", "not NAME=DIR"), (f"arm={tmp_path / 'no'}", "not a directory"),
                       (f"a b={tmp_path}", "not a ROS package name")):
        with pytest.raises(ScrewError, match=words) as e:
            parse_package_option(bad)
        assert e.value.param == "package"


def test_resolve_uri(tmp_path):
    pkg = package(tmp_path / "p", "p_pkg")
    p = Packages({"p_pkg": pkg}, environ={}, bundled=False)
    assert resolve_uri("package://p_pkg/meshes/a%20b.stl", p) == pkg / "meshes" / "a b.stl"
    assert resolve_uri("package:///p_pkg/meshes/a.stl", p) == pkg / "meshes" / "a.stl"  # as Pinocchio reads it
    assert resolve_uri("file:///abs/mesh.stl") == Path("/abs/mesh.stl")
    assert resolve_uri("file://localhost/abs/m%C3%A9sh.stl") == Path("/abs/mésh.stl")
    assert resolve_uri("meshes/a.stl", base=tmp_path) == tmp_path / "meshes" / "a.stl"
    assert resolve_uri("/abs/a.stl", base=tmp_path) == Path("/abs/a.stl")
    for uri, words in (("http://example.com/a.stl", "no network"), ("model://m/a.dae", "is not read"),
                       ("file://host/a.stl", "another host"), ("package://p_pkg/../../etc/passwd", "climbs out"),
                       ("package:///a.stl", "no package name"), ("package://nope/a.stl", "'nope' not found")):
        with pytest.raises(ScrewError, match=words):
            resolve_uri(uri, p)

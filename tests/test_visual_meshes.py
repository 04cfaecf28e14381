"""The meshes a URDF names (screwcli/visual/meshes.py): found through every kind of URI, a missing or unreadable
one reported with its link, element and line; with load=True a corrupt, empty or absurdly scaled one too."""

from __future__ import annotations

import json
import os
import re
import struct
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from screwcli.model import robots
from screwcli.model.source import read_source
from screwcli.visual import meshes

LINK = '<link name="{name}"><{element}><geometry><mesh filename="{uri}"{scale}/></geometry></{element}></link>\n'


def urdf(*meshes_, name="r") -> str:
    """A URDF whose links ``l0, l1, ...`` each hold one mesh ``(uri, element, scale)``; line of mesh k is k + 2."""
    body = "".join(LINK.format(name=f"l{k}", element=el, uri=uri, scale=f' scale="{sc}"' if sc else "")
                   for k, (uri, el, sc) in enumerate(meshes_))
    return f'<robot name="{name}">\n{body}</robot>\n'


def write(tmp_path, text, name="robot.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def cube(path, size=0.1):
    trimesh.creation.box(extents=(size, size, size)).export(str(path))
    return path


def package(root, name):
    d = root / name
    (d / "meshes").mkdir(parents=True)
    (d / "package.xml").write_text(f"<package><name>{name}</name></package>")
    return d


def codes(findings):
    return [(f.level, f.code, f.link, f.element, f.line) for f in findings]


def test_a_missing_relative_mesh_is_reported_with_link_element_and_line(tmp_path):
    cube(tmp_path / "here.stl")
    path = write(tmp_path, urdf(("here.stl", "visual", None), ("gone.stl", "collision", None)))
    (f,) = meshes.check(path)
    assert codes([f]) == [("error", "missing_mesh", "l1", "collision", 3)]
    assert f.message == (f"{path}: link 'l1' <collision> mesh at line 3: 'gone.stl': {tmp_path / 'gone.stl'} does "
                         "not exist")


def test_a_relative_mesh_is_relative_to_the_urdf_not_the_working_directory(tmp_path, monkeypatch):
    (tmp_path / "robot").mkdir()
    cube(tmp_path / "robot" / "m.stl")
    path = write(tmp_path / "robot", urdf(("m.stl", "visual", None)))
    monkeypatch.chdir(tmp_path)
    assert meshes.check(path) == []


def test_an_unresolvable_package_is_a_missing_mesh(tmp_path):
    path = write(tmp_path, urdf(("package://nowhere_description/meshes/a.stl", "visual", None)))
    (f,) = meshes.check(path, environ={})
    assert codes([f]) == [("error", "missing_mesh", "l0", "visual", 2)]
    assert "ROS package 'nowhere_description' not found" in f.message
    assert "ROS_PACKAGE_PATH (not set)" in f.message and "AMENT_PREFIX_PATH (not set)" in f.message


def test_package_uris_through_every_source(tmp_path):
    ros = tmp_path / "ros"
    cube(package(ros / "src", "arm_description") / "meshes" / "a.stl")
    ament = tmp_path / "ament"
    share = ament / "share" / "hand_description"
    (share / "meshes").mkdir(parents=True)
    (share / "package.xml").write_text("<package><name>hand_description</name></package>")
    cube(share / "meshes" / "b.stl")
    mine = package(tmp_path / "mine", "tool_description")
    cube(mine / "meshes" / "c.stl")
    text = urdf(("package://arm_description/meshes/a.stl", "visual", None),
                ("package://hand_description/meshes/b.stl", "collision", None),
                ("package://tool_description/meshes/c.stl", "visual", None))
    path = write(tmp_path, text)
    env = {"ROS_PACKAGE_PATH": str(ros), "AMENT_PREFIX_PATH": str(ament)}
    assert [f.link for f in meshes.check(path, environ=env)] == ["l2"]  # tool_description: nobody knows it
    assert meshes.check(path, {"tool_description": mine}, environ=env) == []
    assert [f.link for f in meshes.check(path, {"tool_description": mine}, environ={})] == ["l0", "l1"]


def test_file_uris_and_absolute_paths(tmp_path):
    cube(tmp_path / "a b.stl")
    path = write(tmp_path, urdf((f"file://{tmp_path}/a%20b.stl", "visual", None),
                                (str(tmp_path / "a b.stl"), "visual", None),
                                (f"file://{tmp_path}/none.stl", "visual", None),
                                ("http://example.com/x.stl", "visual", None)))
    found = meshes.check(path)
    assert [f.link for f in found] == ["l2", "l3"]
    assert "none.stl does not exist" in found[0].message and "no network" in found[1].message


def test_a_directory_or_a_mesh_without_filename_is_missing(tmp_path):
    (tmp_path / "dir.stl").mkdir()
    path = write(tmp_path, urdf(("dir.stl", "visual", None), ("", "visual", None)))
    found = meshes.check(path)
    assert [f.code for f in found] == ["missing_mesh", "missing_mesh"]
    assert "is a directory" in found[0].message and "no filename" in found[1].message


@pytest.mark.slow  # every robot
@pytest.mark.parametrize("name", sorted(e.name for e in robots.entries()))
def test_every_robot_name_finds_its_meshes_without_any_setting(name):
    """example-robot-data's package:// URIs resolve with no ROS variable; the defects are the files' own."""
    found = meshes.check(name, environ={})
    own = {"talos_full": ("package_uri", "no package name after package://"),  # package:///example-robot-data/...
           "talos_full_box": ("package_uri", "no package name after package://"),
           "romeo_laas_small": ("missing_mesh", "/usr/Romeo/naoqi-sdk")}  # absolute paths of its authors' machine
    if name in own:
        code, words = own[name]
        assert found and all(f.code == code and words in f.message for f in found), found[:3]
    else:
        assert found == [], found[:3]


def test_load_reports_a_corrupt_an_empty_and_an_absurdly_scaled_mesh(tmp_path):
    cube(tmp_path / "good.stl", 0.3)
    (tmp_path / "corrupt.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 1000) + b"\1" * 100)  # cut short
    (tmp_path / "empty.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 0))  # a binary STL of no triangles
    cube(tmp_path / "mm.stl", 300.0)  # 300 "m": millimetres exported without a scale
    text = urdf(("good.stl", "visual", None), ("corrupt.stl", "visual", None), ("empty.stl", "collision", None),
                ("mm.stl", "visual", None), ("mm.stl", "collision", "0.001 0.001 0.001"),
                ("good.stl", "visual", "1 0 1"), ("good.stl", "visual", "0.0001 0.0001 0.0001"))
    path = write(tmp_path, text)
    assert meshes.check(path) == []  # every file exists: nothing to say without load
    found = meshes.check(path, load=True)
    assert codes(found) == [("error", "bad_mesh", "l1", "visual", 3), ("error", "empty_mesh", "l2", "collision", 4),
                            ("warning", "mesh_scale", "l3", "visual", 5), ("warning", "mesh_scale", "l5", "visual", 7),
                            ("warning", "mesh_scale", "l6", "visual", 8)]
    assert found[0].message.endswith("'corrupt.stl' does not parse as a mesh: a binary STL of 1000 triangles has "
                                     "50084 bytes, this file 184")
    assert "is 300 m across: millimetres read as metres?" in found[2].message  # its largest extent
    assert "zero factor" in found[3].message and "under 0.1 mm" in found[4].message


@pytest.mark.slow  # every mesh format loaded
def test_load_reads_every_bundled_format():
    """Panda's meshes are COLLADA (visual) and STL (collision): all parse, none is empty or absurd."""
    refs = meshes.references(read_source("panda"))
    assert {r.filename.rsplit(".", 1)[-1].lower() for r in refs} == {"dae", "stl"}
    assert meshes.check("panda", load=True) == []


def test_a_file_that_is_not_xml_has_no_mesh_findings(tmp_path):
    """The kinematic check reports the file itself, once."""
    assert meshes.check(write(tmp_path, "<robot><link name='a'>")) == []


def _screw(*args, cwd):
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH")}
    r = subprocess.run([sys.executable, "-m", "screwcli", *args], capture_output=True, text=True, timeout=120,
                       cwd=cwd, env={**env, "NO_COLOR": "1", "COLUMNS": "80"}, stdin=subprocess.DEVNULL)
    return r.returncode, r.stdout, r.stderr


@pytest.mark.slow  # meshes loaded
def test_screw_check_reports_a_missing_mesh_an_unknown_package_and_with_meshes_a_corrupt_stl(tmp_path):
    (tmp_path / "corrupt.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 7) + b"\1" * 10)
    text = urdf(("gone.stl", "visual", None), ("package://nowhere/m.stl", "collision", None),
                ("corrupt.stl", "visual", None))
    write(tmp_path, text)
    code, out, err = _screw("check", "robot.urdf", "--json", cwd=tmp_path)
    assert code == 1 and err == ""
    errors = json.loads(out)["errors"]
    assert [(e["code"], e["link"], e["element"], e["line"]) for e in errors] == [
        ("missing_mesh", "l0", "visual", 2), ("missing_mesh", "l1", "collision", 3)]
    assert "--package nowhere=DIR" in errors[1]["message"]  # the CLI's words for the library's package=
    code, out, err = _screw("check", "robot.urdf", "--json", "--meshes", "--package", f"nowhere={tmp_path}",
                            cwd=tmp_path)
    errors = json.loads(out)["errors"]
    assert code == 1 and [(e["code"], e["line"]) for e in errors] == [("missing_mesh", 2), ("missing_mesh", 3),
                                                                     ("bad_mesh", 4)]
    assert "a binary STL of 7 triangles has 434 bytes, this file 94" in errors[2]["message"]
    code, out, err = _screw("check", "robot.urdf", "--package", "nowhere=/no/such/dir", cwd=tmp_path)
    assert code == 2 and out == "" and err.count("\n") == 1 and "--package" in err


@pytest.mark.slow  # every mesh of a robot
def test_screw_check_of_a_robot_name_finds_its_meshes(tmp_path):
    code, out, err = _screw("check", "ur5", "--meshes", cwd=tmp_path)
    assert code == 0 and "OK, 0 errors, 0 warnings" in out, err


# ---------------------------------------------------------------------------------------------- draw --visual
TWO_LINKS = """<robot name="two">
<link name="base"><visual><origin xyz="0 0 0.05" rpy="0 0 0.3"/><geometry><mesh filename="box.stl"/></geometry>
</visual></link>
<link name="arm"><visual><origin xyz="0.2 0.01 0" rpy="0.4 -0.2 0.1"/>
<geometry><mesh filename="box.stl" scale="2 0.5 0.25"/></geometry></visual>
<visual><geometry><mesh filename="gone.stl"/></geometry></visual></link>
<link name="tip"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/>
<axis xyz="0 0 1"/><limit lower="-3" upper="3"/></joint>
<joint name="j2" type="revolute"><parent link="arm"/><child link="tip"/><origin xyz="0.4 0 0" rpy="0 0.2 0"/>
<axis xyz="0 1 0"/><limit lower="-3" upper="3"/></joint>
</robot>
"""


def _svg_groups(data: bytes, prefix: str) -> dict[str, np.ndarray]:
    """Every vertex of the paths in each ``<g id="PREFIX...">`` of an SVG, in its user units."""
    import xml.etree.ElementTree as ET

    out = {}
    for g in ET.fromstring(data).iter("{http://www.w3.org/2000/svg}g"):
        if (g.get("id") or "").startswith(prefix):
            pts = [(float(x), float(y)) for p in g.iter("{http://www.w3.org/2000/svg}path")
                   for x, y in re.findall(r"[ML]\s*(-?[\d.]+)\s+(-?[\d.]+)", p.get("d"))]
            out[g.get("id")] = np.array(pts)
    return out


@pytest.mark.slow  # a picture drawn with matplotlib
def test_draw_visual_puts_every_mesh_vertex_where_yourdfpy_does(tmp_path):
    """The SVG's triangles are the meshes yourdfpy places (its own scene: link poses, <origin>, scale), projected
    by the drawn axes' camera; a missing mesh is left out with a warning."""
    import io

    import yourdfpy
    from mpl_toolkits.mplot3d import proj3d

    from screwcli import load
    from screwcli.analysis.scene import scene
    from screwcli.cli.render import picture

    cube(tmp_path / "box.stl", 0.1)
    path = write(tmp_path, TWO_LINKS)
    chain = load(path, tip="tip")
    q = np.array([0.7, -0.4])
    placed, problems = meshes.placed(path, chain, q)
    assert [m.link for m in placed] == ["base", "arm"] and len(problems) == 1 and "gone.stl" in problems[0]
    size = (700, 600)
    fig = picture.draw(scene(chain, q), size=size, meshes=placed)
    buf = io.BytesIO()
    picture.render_svg(fig, buf, size)
    got = _svg_groups(buf.getvalue(), "mesh-")
    assert sorted(got) == ["mesh-0", "mesh-1"]
    model = yourdfpy.URDF.load(path, build_scene_graph=True, load_meshes=True, build_collision_scene_graph=False,
                               load_collision_meshes=False)
    model.update_cfg(dict(zip(chain.joint_names, q, strict=True)))
    ax = fig.axes[0]
    for k, link in enumerate(["base", "arm"]):
        (node,) = [n for n in model.scene.graph.nodes_geometry if model.scene.graph.transforms.parents[n] == link
                   or n.startswith(link)]
        T, geom = model.scene.graph.get(node)
        V = trimesh.transform_points(model.scene.geometry[geom].vertices, T)
        x, y, _ = proj3d.proj_transform(V[:, 0], V[:, 1], V[:, 2], ax.get_proj())
        disp = ax.transData.transform(np.column_stack([x, y]))
        pt = 72.0 / fig.dpi  # the SVG's user units are points
        expected = np.column_stack([disp[:, 0] * pt, (fig.bbox.height - disp[:, 1]) * pt])
        drawn = got[f"mesh-{k}"]
        # every drawn vertex is a vertex of yourdfpy's mesh, and every one of those is drawn
        d = np.linalg.norm(drawn[:, None, :] - expected[None, :, :], axis=2)
        assert d.min(axis=1).max() < 2e-3 and d.min(axis=0).max() < 2e-3, link


def test_decimate_keeps_the_shape_within_its_budget():
    sphere = trimesh.creation.icosphere(subdivisions=5)  # 20,480 triangles
    V, F = meshes.decimate(sphere.vertices, sphere.faces, 2_000)
    assert 200 < len(F) <= 2_000 and F.max() < len(V)
    r = np.linalg.norm(V, axis=1)
    assert r.max() <= 1.0 + 1e-12 and r.min() > 0.9  # still the unit sphere, not a blob
    small = trimesh.creation.box()
    V2, F2 = meshes.decimate(small.vertices, small.faces, 2_000)
    assert np.array_equal(V2, small.vertices) and np.array_equal(F2, small.faces)  # under budget: untouched


@pytest.mark.slow  # real meshes drawn
def test_screw_draw_visual_draws_a_robot_names_meshes_within_the_budget(tmp_path):
    from screwcli import load

    q = ["0.3", "-1.2", "1.4", "-0.5", "0.8", "0.2"]
    placed, problems = meshes.placed("ur5", load("ur5"), np.array([float(x) for x in q]))
    assert problems == [] and {m.link for m in placed} >= {"base_link", "shoulder_link", "forearm_link"}
    assert sum(len(m.faces) for m in placed) <= meshes.MAX_FACES
    code, out, err = _screw("draw", "ur5", *q, "--visual", "-o", "ur5.svg", cwd=tmp_path)
    assert (code, out, err) == (0, "", "")
    groups = _svg_groups((tmp_path / "ur5.svg").read_bytes(), "mesh-")
    assert len(groups) == len(placed) and "chain" not in _svg_groups((tmp_path / "ur5.svg").read_bytes(), "chain")


# ---------------------------------------------------------------------------------------------- read without trimesh
def _mesh_files(robot: str) -> list:
    from screwcli.model import packages

    src = read_source(robot)
    pkgs = packages.Packages((), anchor=src.path)
    return sorted({meshes.resolve(src, r, pkgs) for r in meshes.references(src) if r.element == "visual"})


@pytest.mark.slow  # meshes loaded twice
@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_meshes_read_without_trimesh_are_trimeshs_triangles(robot):
    """The drawing's own reader (binary STL, COLLADA through pycollada) gives the triangles trimesh.load does, in
    its order, corner for corner, to the files' float32 precision (trimesh merges corners that are equal to 8
    digits into one vertex, the first of them)."""
    files = _mesh_files(robot)
    assert files
    for path in files:
        read = meshes._triangles(path)
        assert read is not None, path
        mesh = trimesh.load(str(path), force="mesh", skip_materials=True)
        V, F = read
        atol = 4e-7 * max(1.0, float(np.abs(V).max()))  # float32's epsilon, 1.2e-7, and then some
        np.testing.assert_allclose(V[F], mesh.vertices[mesh.faces], rtol=0, atol=atol, err_msg=str(path))


def test_an_stl_read_without_trimesh_is_trimeshs_and_anything_doubtful_is_left_to_it(tmp_path):
    stl = cube(tmp_path / "box.stl", 0.1)
    V, F = meshes._triangles(stl)
    mesh = trimesh.load(str(stl), force="mesh")
    np.testing.assert_array_equal(V[F], mesh.vertices[mesh.faces])
    (tmp_path / "ascii.stl").write_text(trimesh.exchange.stl.export_stl_ascii(mesh))
    (tmp_path / "short.stl").write_bytes(stl.read_bytes()[:-7])  # cut short: trimesh says what is wrong
    (tmp_path / "box.obj").write_text(trimesh.exchange.obj.export_obj(mesh))
    (tmp_path / "bad.dae").write_text("<COLLADA>not quite</COLLADA>")
    for name in ("ascii.stl", "short.stl", "box.obj", "bad.dae"):
        assert meshes._triangles(tmp_path / name) is None, name


def test_decimate_counts_equal_vertices_once():
    sphere = trimesh.creation.icosphere(subdivisions=4)  # 5,120 triangles
    corners = sphere.vertices[sphere.faces].reshape(-1, 3)  # every corner its own vertex, as read from a file
    merged = meshes.decimate(sphere.vertices, sphere.faces, 500)
    split = meshes.decimate(corners, np.arange(len(corners)).reshape(-1, 3), 500)
    np.testing.assert_allclose(split[0][split[1]], merged[0][merged[1]], rtol=0, atol=1e-12)


@pytest.mark.slow  # a real drawing
def test_draw_visual_of_a_robot_name_imports_no_trimesh(tmp_path):
    code = ("import sys\nsys.argv = ['screw', 'draw', 'ur5', '--home', '--visual', '-o', 'ur5.png']\n"
            "from screwcli.__main__ import main\ntry:\n    main()\nfinally:\n"
            "    print('TRIMESH', 'trimesh' in sys.modules, 'scipy' in sys.modules, file=sys.stderr)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path,
                       env={**os.environ, "NO_COLOR": "1"}, stdin=subprocess.DEVNULL)
    assert r.returncode == 0, r.stderr
    assert "TRIMESH False False" in r.stderr and (tmp_path / "ur5.png").stat().st_size > 10_000


def test_merged_rows_are_the_distinct_rows_even_when_keys_collide(monkeypatch):
    rng = np.random.default_rng(3)
    V = rng.normal(size=(50, 3))[rng.integers(0, 50, 400)]
    V[:, 2] = np.round(V[:, 2])  # few distinct z
    rows, index = meshes._merged(V)
    np.testing.assert_array_equal(rows[index], V)
    assert len(rows) == len(np.unique(V, axis=0))
    # keys of z alone: rows that differ share keys, and are still told apart (by the exact sort)
    monkeypatch.setattr(meshes, "_MIX", (np.uint64(0), np.uint64(0)))
    rows2, index2 = meshes._merged(V)
    np.testing.assert_array_equal(rows2[index2], V)
    assert len(rows2) == len(rows)

"""``screw draw`` and ``screw scan --plot``: every picture is made headless, decodes as a PNG or SVG of the
requested size, and shows what it should: the drawing's joints where yourdfpy's transform graph puts them
(read back from the SVG's path coordinates), the ellipsoid that finite differences give, the planar 2R map
lowest along elbow = 0 and elbow = pi (against MLS's closed form) with the singular rows in their colour."""

from __future__ import annotations

import io
import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from conftest import BUNDLED, erd
from helpers import run
from matplotlib import colors as mcolors
from matplotlib import image as mimage
from mpl_toolkits.mplot3d import proj3d

import screwcli
from screwcli.analysis.gridmap import grid_map
from screwcli.analysis.scene import scene
from screwcli.cli.render import picture

pytestmark = pytest.mark.slow  # every case draws with matplotlib (make test-fast leaves it out)

SVG = "{http://www.w3.org/2000/svg}"
REPO = Path(__file__).resolve().parent.parent


def _png_size(path) -> tuple[int, int]:
    img = mimage.imread(str(path))  # decodes, or raises
    return img.shape[1], img.shape[0]


def _svg(path) -> ET.Element:
    root = ET.parse(str(path)).getroot()  # well-formed XML, or raises
    assert root.tag == f"{SVG}svg"
    return root


def _svg_size(root) -> tuple[int, int]:
    return int(root.get("width").removesuffix("px")), int(root.get("height").removesuffix("px"))


# ---------------------------------------------------------------------------------------------- files and sizes
@pytest.mark.parametrize("suffix", ["png", "svg"])
def test_draw_writes_a_picture_of_the_requested_size(tmp_path, suffix):
    out = tmp_path / f"ur5.{suffix}"
    r = run("draw", "ur5", "0", "-1.57", "1.2", "0", "0", "0", "-o", str(out), "--size", "640x480")
    assert r.exit_code == 0, r.stderr
    assert r.stdout == ""
    size = _png_size(out) if suffix == "png" else _svg_size(_svg(out))
    assert size == (640, 480)
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".screw-")]  # no temporary file left
    if suffix == "png":  # 256 colours, but the background is still pure white
        np.testing.assert_array_equal(mimage.imread(str(out))[2, 2, :3], [1.0, 1.0, 1.0])


@pytest.mark.parametrize("suffix", ["png", "svg"])
def test_scan_plot_writes_a_map_or_a_histogram_of_the_requested_size(tmp_path, suffix):
    out = tmp_path / f"map.{suffix}"
    r = run("scan", "planar_2r", "-n", "200", "--vary", "shoulder,elbow", "--plot", str(out), "--grid", "41",
            "--size", "500x400")
    assert r.exit_code == 0, r.stderr
    assert (_png_size(out) if suffix == "png" else _svg_size(_svg(out))) == (500, 400)
    if suffix == "png":
        np.testing.assert_array_equal(mimage.imread(str(out))[2, 2, :3], [1.0, 1.0, 1.0])
    hist = tmp_path / f"hist.{suffix}"
    assert run("scan", "elbow", "-n", "300", "--plot", str(hist)).exit_code == 0
    assert (_png_size(hist) if suffix == "png" else _svg_size(_svg(hist))) == (800, 600)


def test_the_text_report_is_unchanged_by_plot(tmp_path):
    args = ["scan", "planar_2r", "-n", "500", "--vary", "shoulder,elbow", "--json"]
    plain = run(*args)
    plotted = run(*args, "--plot", str(tmp_path / "m.png"))
    assert plain.exit_code == plotted.exit_code == 0
    a, b = json.loads(plain.stdout), json.loads(plotted.stdout)
    a.pop("seconds", None), b.pop("seconds", None)
    assert a == b


@pytest.mark.parametrize("args,message", [
    (["draw", "planar_2r", "-o", "x.jpg"], "must end in .png or .svg"),
    (["draw", "planar_2r", "-o", "no/such/dir/x.png"], "no such directory"),
    (["draw", "planar_2r", "-o", "x.png", "--size", "10x10"], "WIDTHxHEIGHT"),
    (["draw", "planar_2r", "-o", "x.png", "--size", "800"], "WIDTHxHEIGHT"),
    (["draw", "planar_2r", "-o", "x.png", "--view", "30"], "ELEV,AZIM"),
    (["draw", "planar_2r", "-o", "x.png", "--view", "nan,3"], "ELEV,AZIM"),
    (["draw", "planar_2r", "-o", "x.png", "--ellipsoid", "volume"], "'volume' is not one of"),
    (["draw", "planar_2r", "1", "-o", "x.png"], "expected 2 joint values"),
    (["draw", "planar_2r"], "Missing option '-o'"),
    (["scan", "planar_2r", "--plot", "x.pdf"], "must end in .png or .svg"),
    (["scan", "planar_2r", "--plot", "x.png", "--grid", "1"], "--grid"),
    (["scan", "planar_2r", "--plot", "x.png", "--grid", "5000"], "grid must be a whole number from 2 to"),
])
def test_bad_picture_arguments_are_one_line_errors(tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    r = run(*args)
    assert r.exit_code == 2, r.stdout
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not list(tmp_path.iterdir())  # nothing written


def test_a_directory_or_an_unwritable_place_is_refused(tmp_path):
    (tmp_path / "d.png").mkdir()
    r = run("draw", "planar_2r", "-o", str(tmp_path / "d.png"))
    assert r.exit_code == 2 and "is a directory" in r.stderr
    if os.geteuid() != 0:  # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        r = run("draw", "planar_2r", "-o", str(ro / "x.png"))
        assert r.exit_code == 2 and "cannot write" in r.stderr


def test_draw_input_errors(tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("# nothing\n")
    r = run("draw", "planar_2r", "--input", str(empty), "-o", str(tmp_path / "x.png"))
    assert r.exit_code == 2 and "no configurations" in r.stderr
    r = run("draw", "planar_2r", "0", "0", "--input", str(empty), "-o", str(tmp_path / "x.png"))
    assert r.exit_code == 2 and "leave out Q" in r.stderr


# ---------------------------------------------------------------------------------------------- what the drawing shows
def _yourdfpy_origins(path, chain, q):
    """Every chain link's origin in the base frame, from yourdfpy's own transform graph (not screw's engine)."""
    model = yourdfpy.URDF.load(path, build_scene_graph=True, load_meshes=False)
    model.update_cfg(dict(zip(chain.joint_names, q, strict=True)))
    return np.array([model.get_transform(link, chain.base)[:3, 3] for link in chain.links])


DRAWN = {
    "ur5": (erd("ur_description/urdf/ur5_robot.urdf"), "tool0", [0.3, -1.2, 1.4, -0.5, 0.8, 0.2]),
    "panda": (erd("panda_description/urdf/panda.urdf"), "panda_hand", [0.1, -0.785, 0.2, -2.356, 0.3, 1.571, 0.785]),
    "scara": (str(BUNDLED / "scara.urdf"), "tool", [0.3, 0.5, -0.4, -0.1]),
}


@pytest.mark.parametrize("name", DRAWN)
def test_the_scene_puts_every_link_and_joint_where_yourdfpy_does(name):
    path, tip, q = DRAWN[name]
    chain = screwcli.load(path, tip=tip)
    s = scene(chain, q)
    expected = _yourdfpy_origins(path, chain, q)
    np.testing.assert_allclose(s.points[0], expected, atol=1e-12)
    index = {link: i for i, link in enumerate(chain.links)}
    for j, joint in enumerate(chain.joints):
        np.testing.assert_allclose(s.joint_points[0, j], expected[index[joint.child]], atol=1e-12)
        # the axis is the child frame's URDF axis, turned into the base frame by yourdfpy's pose of that link
        model = yourdfpy.URDF.load(path, build_scene_graph=True, load_meshes=False)
        model.update_cfg(dict(zip(chain.joint_names, q, strict=True)))
        R = model.get_transform(joint.child, chain.base)[:3, :3]
        urdf_axis = np.array(model.joint_map[joint.name].axis, dtype=float)
        np.testing.assert_allclose(s.joint_axes[0, j], R @ urdf_axis / np.linalg.norm(urdf_axis), atol=1e-12)


def _svg_chain_vertices(data: bytes) -> np.ndarray:
    root = ET.fromstring(data)
    for g in root.iter(f"{SVG}g"):
        if g.get("id") == "chain":
            d = next(g.iter(f"{SVG}path")).get("d")
            return np.array([[float(x), float(y)] for x, y in re.findall(r"[ML]\s*(-?[\d.]+)\s+(-?[\d.]+)", d)])
    raise AssertionError("no <g id='chain'> in the SVG")


@pytest.mark.parametrize("name", DRAWN)
@pytest.mark.parametrize("view", [None, (10.0, 35.0)])
def test_the_projected_joint_positions_in_the_svg_match_fk(name, view):
    """The SVG's polyline vertices are yourdfpy's link origins, projected by the drawn axes' own camera."""
    path, tip, q = DRAWN[name]
    chain = screwcli.load(path, tip=tip)
    size = (700, 600)
    fig = picture.draw(scene(chain, q), size=size, view=view)
    buf = io.BytesIO()
    picture.render_svg(fig, buf, size)
    got = _svg_chain_vertices(buf.getvalue())
    ax = fig.axes[0]
    X = _yourdfpy_origins(path, chain, q)
    x, y, _ = proj3d.proj_transform(X[:, 0], X[:, 1], X[:, 2], ax.get_proj())
    disp = ax.transData.transform(np.column_stack([x, y]))  # pixels, origin bottom left
    pt = 72.0 / fig.dpi  # the SVG's user units are points
    expected = np.column_stack([disp[:, 0] * pt, (fig.bbox.height - disp[:, 1]) * pt])
    assert got.shape == expected.shape
    np.testing.assert_allclose(got, expected, atol=2e-3)
    if view is not None:
        assert (ax.elev, ax.azim) == view


def test_the_drawing_labels_every_joint_and_draws_every_axis():
    path, tip, q = DRAWN["scara"]
    chain = screwcli.load(path, tip=tip)
    fig = picture.draw(scene(chain, q))
    ax = fig.axes[0]
    texts = " ".join(t.get_text() for t in ax.texts)
    for j in chain.joints:
        assert j.name in texts
    gids = {a.get_gid() for a in ax.get_children()}
    assert {f"axis-{j}" for j in range(len(chain.joints))} <= gids
    arrow = next(a for a in ax.get_children() if a.get_gid() == f"axis-{chain.variable_kinds.index('prismatic')}")
    assert type(arrow).__name__ == "Line3DCollection"  # quiver: the prismatic joint is an arrow
    assert chain.base in texts and chain.tip in texts  # the triads are labelled


def test_equal_axis_scales():
    fig = picture.draw(scene(screwcli.load("elbow"), [0.3, -0.4, 0.9, 0.2, 1.0, 0.5]))
    ax = fig.axes[0]
    spans = [np.diff(lim)[0] for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    np.testing.assert_allclose(spans, spans[0], rtol=1e-12)
    np.testing.assert_allclose(ax.get_box_aspect() / ax.get_box_aspect()[0], 1.0)


def test_the_ellipsoid_is_the_image_of_the_unit_ball_of_joint_rates():
    """Semi-axes against a central finite difference of the tool position (not screw's Jacobian), and the drawn
    surface lies on that ellipsoid, scaled as its legend says."""
    chain = screwcli.load("panda")
    q = np.array([0.1, -0.785, 0.2, -2.356, 0.3, 1.571, 0.785])
    h = 1e-6
    Jv = np.column_stack([(chain.fk(q + h * e)[:3, 3] - chain.fk(q - h * e)[:3, 3]) / (2 * h) for e in np.eye(7)])
    s = scene(chain, q, "linear")
    np.testing.assert_allclose(s.ellipsoid.radii, np.linalg.svd(Jv, compute_uv=False), rtol=1e-7)
    np.testing.assert_allclose(s.ellipsoid.center, chain.fk(q)[:3, 3], atol=1e-15)
    fig = picture.draw(s)
    assert any(a.get_gid() == "ellipsoid" for a in fig.axes[0].get_children())
    label = next(t.get_text() for t in fig.legends[0].get_texts() if "ellipsoid" in t.get_text())
    scale = float(re.search(r"drawn x([\d.e+-]+)", label).group(1))
    pts = picture.ellipsoid_surface(s.ellipsoid, scale).reshape(3, -1).T  # the surface the drawing plots
    A = Jv @ Jv.T * scale**2
    d = pts - s.ellipsoid.center
    np.testing.assert_allclose(np.einsum("ij,jk,ik->i", d, np.linalg.inv(A), d), 1.0, rtol=5e-3)


def test_input_overlays_a_faint_sequence(tmp_path):
    rows = np.column_stack([np.linspace(-0.5, 1.0, 30), np.linspace(1.8, 0.2, 30)])
    f = tmp_path / "path.csv"
    f.write_text("shoulder,elbow\n" + "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in rows) + "\n")
    out = tmp_path / "seq.svg"
    r = run("draw", "planar_2r", "--input", str(f), "-o", str(out))
    assert r.exit_code == 0, r.stderr
    ids = {g.get("id") for g in _svg(out).iter(f"{SVG}g")}
    assert {f"sequence-{i}" for i in range(29)} <= ids and "tool-path" in ids and "chain" in ids
    chain = screwcli.load("planar_2r")
    fig = picture.draw(scene(chain, rows))
    ax = fig.axes[0]
    faint = [a for a in ax.get_lines() if (a.get_gid() or "").startswith("sequence-")]
    assert len(faint) == 29 and all(a.get_alpha() < 0.5 for a in faint)
    tool = next(a for a in ax.get_lines() if a.get_gid() == "tool-path")
    np.testing.assert_allclose(np.array(tool.get_data_3d()).T, chain.fk(rows)[:, :3, 3], atol=1e-12)


def test_a_long_input_is_thinned_to_the_most_it_overlays(tmp_path):
    from screwcli.cli.commands.draw import MOST

    f = tmp_path / "long.txt"
    f.write_text("\n".join(f"{0.001 * i} 0.5" for i in range(MOST * 3)) + "\n")
    out = tmp_path / "long.svg"
    assert run("draw", "planar_2r", "--input", str(f), "-o", str(out)).exit_code == 0
    ids = [g.get("id") for g in _svg(out).iter(f"{SVG}g") if (g.get("id") or "").startswith("sequence-")]
    assert len(ids) == MOST - 1


# ---------------------------------------------------------------------------------------------- the scan map
def test_the_planar_2r_map_is_lowest_along_elbow_0_and_pi():
    """yoshikawa:linear of the planar 2R is l1 l2 |sin(elbow)| (MLS; l1 = 0.5, l2 = 0.3): zero at elbow 0 and pi."""
    chain = screwcli.load("planar_2r")
    m = grid_map(chain, ["shoulder", "elbow"], measure="yoshikawa:linear", grid=101)
    elbow = m.y
    np.testing.assert_allclose(m.values, np.broadcast_to(0.15 * np.abs(np.sin(elbow))[:, None], (101, 101)),
                               atol=1e-12)
    lowest = elbow[np.argmin(m.values, axis=0)]  # per shoulder value, the elbow of the lowest measure
    assert np.all(np.isclose(lowest, 0, atol=1e-12) | np.isclose(np.abs(lowest), np.pi, atol=1e-8))
    # the rank is lost on the grid's middle row, elbow = 0 exactly; the URDF's limits stop 3.6e-9 short of pi,
    # where sigma_min = 1.5e-9 is above the default tolerance 1e-9: the lowest values, but not rank deficient
    assert np.flatnonzero(m.singular.any(axis=1)).tolist() == [50] and m.singular[50].all() and elbow[50] == 0
    assert np.all(m.values[[0, -1]] < 1e-9)


def _pixel(fig, img, x, y):
    ax = fig.axes[0]
    px, py = ax.transData.transform((x, y))
    return img[int(round(fig.bbox.height - py)), int(round(px))][:3]


def test_the_rendered_map_shows_the_measure_and_the_singular_set_in_its_colour():
    chain = screwcli.load("planar_2r")
    m = grid_map(chain, ["shoulder", "elbow"], measure="yoshikawa:linear", grid=201)
    fig = picture.plot_map(m, chain.variable_kinds, size=(800, 600))
    mesh = next(a for a in fig.axes[0].collections if a.get_gid() == "map")
    np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(m.values.shape), m.values)
    buf = io.BytesIO()
    picture.render_png(fig, buf)
    buf.seek(0)
    img = mimage.imread(buf)
    assert img.shape[:2] == (600, 800)
    red = np.array(mcolors.to_rgb(picture.SINGULAR))
    np.testing.assert_allclose(_pixel(fig, img, 0.7, 0.0), red, atol=0.02)  # the straight elbow
    top = np.array(mesh.cmap(1.0)[:3])  # the highest value's colour, at a right-angled elbow
    np.testing.assert_allclose(_pixel(fig, img, -1.0, np.pi / 2), top, atol=0.02)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "shoulder (rad)" and ax.get_ylabel() == "elbow (rad)"
    assert "yoshikawa:linear ((m/rad)^2)" == fig.axes[1].get_ylabel()  # the colour bar
    assert "planar_2r: base_link → tool" in ax.get_title()


def test_the_map_in_degrees_with_fixed_joints_in_the_title(tmp_path):
    chain = screwcli.load("elbow")
    m = grid_map(chain, ["shoulder", "elbow"], {"wrist2": 0.5}, grid=31)
    fig = picture.plot_map(m, chain.variable_kinds, deg=True)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "shoulder (deg)"
    half = np.degrees(m.x[1] - m.x[0]) / 2  # the cells are centred on the grid's points
    np.testing.assert_allclose(ax.get_xlim(), np.degrees([m.x[0], m.x[-1]]) + [-half, half], rtol=1e-9)
    title = ax.get_title().replace("\u00a0", " ")
    assert "wrist2 = 28.6°" in title and "waist = 0°" in title
    out = tmp_path / "m.png"
    r = run("scan", "elbow", "-n", "100", "--vary", "shoulder,elbow", "--set", "wrist2=28.6478897565", "--deg",
            "--plot", str(out), "--grid", "31", "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["fixed"]["wrist2"] == pytest.approx(0.5)  # --deg reads --set in degrees


def test_a_map_needs_exactly_two_joints():
    with pytest.raises(screwcli.ScrewError, match="exactly two varied joints, got 1"):
        grid_map(screwcli.load("planar_2r"), ["shoulder"])


def test_the_histogram_marks_the_threshold():
    from screwcli.analysis import scan as library

    chain = screwcli.load("elbow")
    report = library.scan(chain, 2000, threshold=0.05)
    fig = picture.plot_histogram(report, chain.variable_kinds)
    ax = fig.axes[0]
    bars = next(a for a in ax.patches if a.get_gid() == "histogram")
    np.testing.assert_array_equal(bars.get_data().values, report.histogram.counts)
    line = next(a for a in ax.lines if a.get_gid() == "threshold")
    assert line.get_xdata()[0] == 0.05
    assert ax.get_xlabel() == "inverse_condition (dimensionless)"


# ---------------------------------------------------------------------------------------------- start-up, README
def test_fk_and_help_never_import_matplotlib():
    code = """
import sys
from screwcli.cli import cli
for args in (["--help"], *[[c, "--help"] for c in cli.list_commands(None)], ["fk", "planar_2r", "0", "0"],
             ["info", "planar_2r", "--dot"], ["export", "planar_2r"]):
    cli.main(args, standalone_mode=False)
print("MPL", "matplotlib" in sys.modules)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env=os.environ)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "MPL False"


def test_documented_pictures_exist_are_small_and_are_made_by_the_commands_beside_them():
    """Each picture of the README and docs/ is under 100 kB, and the command that made it is on the same page."""
    shown = []
    for page in (REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))):
        text = page.read_text()
        for src in re.findall(r'<img src="([^"]+)"', text):
            rel = (page.parent / src).resolve().relative_to(REPO).as_posix()  # docs/img/...
            assert f"> {rel}" in text or f"-o {rel}" in text or f"--plot {rel}" in text, (page.name, rel)
            shown.append(rel)
    assert {Path(p).suffix for p in shown} >= {".png", ".svg"} and len(set(shown)) >= 4
    for rel in shown:
        path = REPO / rel
        assert path.stat().st_size < 100_000, rel
        if path.suffix == ".png":
            _png_size(path)
        else:
            _svg(path)


def test_hostile_names_are_plain_text_in_every_picture(tmp_path):
    """'$' would start a mathtext formula (and '$\\frac' fail to parse); a newline would break a label."""
    names = {"base": "b$ase", "l1": "l{1}%", "l2": "t&#10;ip", "j1": "j$\\frac{1}{$", "j2": "j2 $x^2$"}
    lim = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    path = tmp_path / "hostile.urdf"
    path.write_text(
        '<robot name="r$obot">' + "".join(f'<link name="{names[k]}"/>' for k in ("base", "l1", "l2"))
        + f'<joint name="{names["j1"]}" type="revolute"><parent link="{names["base"]}"/><child link="{names["l1"]}"/>'
        f'<axis xyz="0 0 1"/>{lim}</joint>'
        f'<joint name="{names["j2"]}" type="revolute"><parent link="{names["l1"]}"/><child link="{names["l2"]}"/>'
        f'<origin xyz="1 0 0"/><axis xyz="0 0 1"/>{lim}</joint></robot>')
    for suffix in ("png", "svg"):
        out = tmp_path / f"d.{suffix}"
        r = run("draw", str(path), "0.2", "0.3", "-o", str(out), "--ellipsoid", "linear")
        assert r.exit_code == 0, r.stderr
        r = run("scan", str(path), "-n", "50", "--plot", str(tmp_path / f"m.{suffix}"), "--grid", "11")
        assert r.exit_code == 0, r.stderr
    chain = screwcli.load(str(path))
    fig = picture.draw(scene(chain, [0.2, 0.3]))
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert "j$\\frac{1}{$" in texts and "j2 $x^2$" in texts and "t\\nip" in texts
    assert "r$obot: b$ase → t\\nip" in fig.axes[0].get_title()


def test_a_chain_without_joints_draws_its_frames(tmp_path):
    path = tmp_path / "f.urdf"
    path.write_text('<robot name="f"><link name="a"/><link name="b"/><joint name="f" type="fixed">'
                    '<parent link="a"/><child link="b"/><origin xyz="0 0 0.5"/></joint></robot>')
    out = tmp_path / "f.png"
    r = run("draw", str(path), "-o", str(out), "--ellipsoid", "angular")
    assert r.exit_code == 0, r.stderr
    assert _png_size(out) == (800, 700)


def test_without_q_the_drawing_starts_from_home(tmp_path):
    a, b = tmp_path / "a.svg", tmp_path / "b.svg"
    assert run("draw", "planar_2r", "--set", "elbow=0.5", "-o", str(a)).exit_code == 0
    assert run("draw", "planar_2r", "0", "0.5", "-o", str(b)).exit_code == 0
    assert a.read_bytes() == b.read_bytes()  # the same picture, byte for byte (no date, fixed ids)

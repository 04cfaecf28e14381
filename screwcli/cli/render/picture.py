"""Pictures with matplotlib: a chain in 3-D (``screw draw``), a map or histogram of a scan (``screw scan --plot``).

The only module that imports matplotlib, and only when a picture is asked for: the other commands never load
it. Figures are made with matplotlib's object API and the Agg canvas (no pyplot, no display, no global
state), so they work on a headless CI machine. ``size`` is in pixels: a PNG is exactly that many, an SVG says
that size in its ``width``/``height`` (its drawing is in points inside the ``viewBox``). Every function takes
numbers computed by the library (:mod:`screwcli.analysis.scene`, :mod:`screwcli.analysis.gridmap`,
:mod:`screwcli.analysis.scan`) and draws them.
"""

from __future__ import annotations

import contextlib
import functools
import io
import math
import os
import re
import tempfile
import textwrap
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib import rc_context
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the "3d" projection)
from PIL import Image  # matplotlib's own image library

from ...errors import ScrewError
from ..messages import warn
from ..pictures import check_output

if TYPE_CHECKING:
    from matplotlib.typing import RcKeyType

DPI = 100
LINK = "#2c3e50"
MESH, MESH_EDGE = "#b8c2cc", "#5d6d7e"  # the visual meshes, and their edges
REVOLUTE = "#e67e22"
PRISMATIC = "#8e44ad"
TRIAD = ("#d62728", "#2ca02c", "#1f77b4")  # x, y, z
SINGULAR = "#ff1f3d"
ELLIPSOID = "#17becf"


# ---------------------------------------------------------------------------------------------- files
def _safe(text) -> str:
    """A name for a label: control characters (a newline from a hostile URDF) shown as ``\\xNN``. Dollar
    signs stay literal because figures are made with mathtext off (:data:`_TEXT`)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


def _tight(fig: Figure) -> None:
    """``fig.tight_layout()``, which warns and leaves the layout as it is when a picture is too small for its
    labels (``--size 160x120``): the picture is still made, at the size asked for, with nothing to tell."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Tight layout not applied", category=UserWarning)
        fig.tight_layout()


def _chain(x) -> str:
    """``robot: base → tip`` of anything with those attributes (a scene, a map, a scan report)."""
    return f"{_safe(x.robot)}: {_safe(x.base)} → {_safe(x.tip)}"


# every string is plain text: a '$' in a joint name is a dollar sign
_TEXT: dict[RcKeyType, Any] = {"text.parse_math": False}


def _plain_text(make):
    """Make a figure with mathtext off, so no name can be taken for a formula (or fail to parse as one)."""
    @functools.wraps(make)
    def wrapper(*args, **kwargs):
        reported: set[str] = set()
        with rc_context(_TEXT), _glyphs_once(reported):
            fig = make(*args, **kwargs)
        fig.screw_glyphs_reported = reported  # for save()
        return fig

    return wrapper


def figure(size: tuple[int, int]) -> Figure:
    """An empty figure of ``size`` pixels on the Agg canvas."""
    w, h = size
    fig = Figure(figsize=(w / DPI, h / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


_SVG_SIZE = re.compile(rb'<svg([^>]*?) width="[0-9.]+pt" height="[0-9.]+pt"')
# Paths are written vertex for vertex (no simplification), so a picture's coordinates can be read back.
_EXACT: dict[RcKeyType, Any] = {"path.simplify": False, "svg.hashsalt": "screw", "svg.fonttype": "path"}


def render_png(fig: Figure, f) -> None:
    """``fig`` as PNG onto the binary stream ``f``: an 8-bit palette image (256 colours chosen for the picture,
    Floyd-Steinberg dithered), which looks the same as truecolour at half the size or less. The figure is rendered
    to raw RGBA pixels (the truecolour PNG it used to be rendered to, and read back from, was the same pixels, at
    ~0.1 s of encoding and decoding an 800 x 700 picture)."""
    buf = io.BytesIO()
    with rc_context(_EXACT):
        fig.savefig(buf, format="rgba", dpi=DPI)
    w, h = round(fig.get_figwidth() * DPI), round(fig.get_figheight() * DPI)
    if len(buf.getvalue()) != 4 * w * h:  # not the figure in pixels: a bug, never a wrong picture
        raise ScrewError(f"the picture came out {len(buf.getvalue())} bytes, not {w} x {h} pixels (this is a bug)")
    rgb = Image.frombuffer("RGBA", (w, h), buf.getvalue(), "raw", "RGBA", 0, 1).convert("RGB")
    entries = np.array(rgb.quantize(256, method=Image.Quantize.MAXCOVERAGE).getpalette(), dtype=int).reshape(-1, 3)
    off_white = 255 - entries.min(axis=1)
    entries[(off_white <= 8) | (off_white == off_white.min())] = 255  # the background stays pure white
    palette = Image.new("P", (1, 1))
    palette.putpalette(entries.ravel().tolist())
    rgb.quantize(palette=palette, dither=Image.Dither.FLOYDSTEINBERG).save(f, format="PNG", optimize=True)


def render_svg(fig: Figure, f, size: tuple[int, int]) -> None:
    """``fig`` as SVG onto ``f``, its ``width``/``height`` in pixels (matplotlib writes points, 72 per inch;
    the drawing keeps its ``viewBox`` in points)."""
    buf = io.BytesIO()
    with rc_context(_EXACT):
        fig.savefig(buf, format="svg", dpi=DPI, metadata={"Date": None})
    w, h = size
    f.write(_SVG_SIZE.sub(lambda m: b'<svg%s width="%dpx" height="%dpx"' % (m.group(1), w, h), buf.getvalue(),
                          count=1))


_GLYPH = re.compile(r"Glyph (\d+) .*missing from font\(s\) (.+?)\.?$")


@contextlib.contextmanager
def _glyphs_once(reported: set[str]):
    """matplotlib warns once per character that its font lacks (a CJK robot: one line per character, hundreds
    of lines); here those become one warning naming the font and the characters, drawn as boxes. Any other
    warning passes on as it came."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    missing: dict[str, None] = {}
    fonts: dict[str, None] = {}
    for w in caught:
        m = _GLYPH.match(str(w.message))
        if m:
            missing[chr(int(m.group(1)))] = None
            fonts[m.group(2)] = None
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    chars = [c for c in missing if c not in reported]  # a figure warns when made and again when saved
    reported.update(chars)
    if chars:
        shown = " ".join(chars[:12]) + (" ..." if len(chars) > 12 else "")
        warn(f"the picture's font ({', '.join(fonts)}) has no glyph for {len(chars)} character"
             f"{'' if len(chars) == 1 else 's'} of the names ({shown}): drawn as boxes; the names are exact in "
             "screw info --json")


def save(fig: Figure, path: str, size: tuple[int, int]) -> None:
    """Write ``fig`` to ``path`` (format by suffix) atomically: a failed write leaves no partial file."""
    fmt = check_output(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=".screw-", suffix=f".{fmt}", dir=folder)
    except OSError as e:
        raise ScrewError(f"{path}: cannot write: {e.strerror or e}", param="output") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as open() would make it, not mkstemp's 0600
        with os.fdopen(fd, "wb") as f, _glyphs_once(getattr(fig, "screw_glyphs_reported", set())):
            if fmt == "svg":
                render_svg(fig, f, size)
            else:
                render_png(fig, f)
        os.replace(tmp, path)
    except OSError as e:
        raise ScrewError(f"{path}: cannot write: {e.strerror or e}", param="output") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


# ---------------------------------------------------------------------------------------------- 3-D drawing
def _q_text(q, kinds, deg: bool) -> str:
    parts = []
    for x, kind in zip(q, kinds, strict=True):
        if kind == "prismatic":
            parts.append(f"{x:.4g} m")
        else:
            parts.append(f"{math.degrees(x):.1f}°" if deg else f"{x:.4g}")
    angles = "" if deg or all(k == "prismatic" for k in kinds) else ", angles in rad"
    return f"q = ({', '.join(parts)}){angles}"


def _triad(ax, g: np.ndarray, length: float, label: str, gid: str) -> list[np.ndarray]:
    o = g[:3, 3]
    ends = []
    for k in range(3):
        e = o + length * g[:3, k]
        ax.plot(*np.stack([o, e]).T, color=TRIAD[k], lw=2, gid=f"{gid}-{'xyz'[k]}")
        ends.append(e)
    ax.text(*(o - 0.25 * length * (g[:3, 0] + g[:3, 1])), _safe(label), fontsize=8, color="#555555", ha="center",
            va="top")
    return [o, *ends]


def ellipsoid_surface(e, scale: float, resolution: int = 28):
    u = np.linspace(0, 2 * np.pi, resolution)
    v = np.linspace(0, np.pi, resolution // 2)
    unit = np.stack([np.outer(np.cos(u), np.sin(v)), np.outer(np.sin(u), np.sin(v)),
                     np.outer(np.ones_like(u), np.cos(v))])  # (3, U, V)
    pts = np.einsum("ij,j,juv->iuv", e.axes, e.radii * scale, unit) + e.center[:, None, None]
    return pts


@_plain_text
def draw(scene, *, size=(800, 700), view: tuple[float, float] | None = None, deg: bool = False,
         source: str | None = None, meshes=None) -> Figure:
    """A 3-D drawing of a :class:`screwcli.analysis.scene.Scene`: the last configuration in full, earlier ones faint.

    Links are segments between successive link origins (``gid="chain"``), revolute axes lines through their
    joint's origin (``gid="axis-<j>"``), prismatic axes arrows, joints labelled with their names at the
    positive end of their axes, the base
    and tool frames as small triads (x red, y green, z blue), equal scales on the three axes. ``view`` is
    ``(elevation, azimuth)`` in degrees, default ``(25, -60)``. ``meshes``
    (:func:`screwcli.visual.meshes.placed`, of the last configuration) are drawn instead of the segments, each a
    collection of triangles (``gid="mesh-<k>"``).
    """
    fig = figure(size)
    ax = fig.add_subplot(projection="3d")
    k = len(scene.q)
    reach = scene.reach
    shown: list[np.ndarray] = [np.zeros(3)]
    if k > 1:  # the sequence, faint, oldest lightest
        for i in range(k - 1):
            t = (i + 1) / k
            ax.plot(*scene.points[i].T, color=LINK, alpha=0.08 + 0.3 * t, lw=1.2, gid=f"sequence-{i}")
        ax.plot(*scene.tool[:, :3, 3].T, color="#7f8c8d", lw=1, ls=":", gid="tool-path")
        shown.extend(scene.points[:-1].reshape(-1, 3))
    P = scene.points[-1]
    drawn: list[Artist] = []  # the meshes' triangles: left out of the draw that places the labels
    if meshes is None:
        ax.plot(*P.T, "-o", color=LINK, lw=3.5, ms=3.5, solid_capstyle="round", gid="chain")
    else:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        for i, m in enumerate(meshes):
            drawn.append(Poly3DCollection(m.vertices[m.faces], facecolor=MESH, edgecolor=MESH_EDGE, linewidths=0.1,
                                          alpha=0.9, gid=f"mesh-{i}"))
            ax.add_collection3d(drawn[-1])
            shown.extend(m.vertices)
    shown.extend(P)
    half = 0.13 * reach
    for j, kind in enumerate(scene.kinds):
        p, a = scene.joint_points[-1, j], scene.joint_axes[-1, j]
        if kind == "prismatic":
            ax.quiver(*p, *(2 * half * a), color=PRISMATIC, lw=2.2, arrow_length_ratio=0.25, gid=f"axis-{j}")
            shown.append(p + 2 * half * a)
        else:
            ends = np.stack([p - half * a, p + half * a])
            ax.plot(*ends.T, color=REVOLUTE, lw=2.2, ls=(0, (5, 2)), gid=f"axis-{j}")
            shown.extend(ends)
    ax.scatter(*scene.joint_points[-1].T, s=28, color="white", edgecolors=LINK, linewidths=1.2, depthshade=False,
               zorder=5)
    labels = []
    for j, (name, kind) in enumerate(zip(scene.joints, scene.kinds, strict=True)):
        # at the positive end of the axis, as a book labels omega_i; placed once the view is set (_place_labels)
        reach_out = (2.15 if kind == "prismatic" else 1.1) * half
        labels.append((scene.joint_points[-1, j] + reach_out * scene.joint_axes[-1, j], _safe(name)))
    avoid = None
    triad = 0.12 * reach
    shown += _triad(ax, np.eye(4), triad, scene.base, "base-frame")
    shown += _triad(ax, scene.tool[-1], triad, scene.tip, "tool-frame")
    handles = [Line2D([], [], color=LINK, lw=3, label="links") if meshes is None else
               Patch(color=MESH, label=f"visual meshes ({sum(len(m.faces) for m in meshes):,} triangles)")]
    if "prismatic" in scene.kinds:
        handles.append(Line2D([], [], color=PRISMATIC, lw=2, label="prismatic axis (arrow)"))
    if any(kd != "prismatic" for kd in scene.kinds):
        handles.append(Line2D([], [], color=REVOLUTE, lw=2, ls=(0, (5, 2)), label="revolute axis"))
    handles += [Line2D([], [], color=c, lw=2, label=f"frame {x}") for c, x in zip(TRIAD, "xyz", strict=True)]
    if scene.ellipsoid is not None:
        e = scene.ellipsoid
        top = float(e.radii.max())
        scale = 0.3 * reach / top if top > 0 else 1.0
        X, Y, Z = ellipsoid_surface(e, scale)
        # matplotlib shades each face by its normal: a face of a flat or line-like ellipsoid (a singular
        # configuration, a chain of one joint) has none (0 / 0, which matplotlib masks and leaves unshaded), and
        # beyond 1e±77 m the normal's squared size over- or underflows (shaded flat): numpy's warnings for
        # what matplotlib handles are not the user's
        with np.errstate(all="ignore"):
            ax.plot_surface(X, Y, Z, color=ELLIPSOID, alpha=0.25, linewidth=0, shade=True, gid="ellipsoid")
        ax.plot_wireframe(X, Y, Z, color=ELLIPSOID, alpha=0.35, linewidth=0.4, rstride=3, cstride=3)
        shown.extend(np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1))
        avoid = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
        unit = "m/s" if e.kind == "linear" else "rad/s"
        radii = ", ".join(f"{r:.3g}" for r in e.radii)
        handles.append(Patch(color=ELLIPSOID, alpha=0.5, label=f"{e.kind} velocity ellipsoid, |qdot| = 1: "
                             f"semi-axes {radii} {unit} (drawn x{scale:.3g})"))
    if k > 1:
        handles.append(Line2D([], [], color="#7f8c8d", lw=1, ls=":", label=f"tool path, {k} configurations"))
    pts = np.array(shown)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, r = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-3) * 1.05
    ax.set_xlim(centre[0] - r, centre[0] + r)
    ax.set_ylim(centre[1] - r, centre[1] + r)
    ax.set_zlim(centre[2] - r, centre[2] + r)
    ax.set_box_aspect((1, 1, 1), zoom=1.1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.tick_params(labelsize=7)
    elev, azim = view if view is not None else (25.0, -60.0)
    ax.view_init(elev=elev, azim=azim)
    where = (f"{k} configurations{f' from {source}' if source else ''}, the last: " if k > 1 else "")
    ax.set_title(f"{_chain(scene)}\n{_safe(where)}{_q_text(scene.q[-1], scene.variable_kinds, deg)}",
                 fontsize=10)
    fig.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.01, 0.005), ncol=2, fontsize=7, frameon=False)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.1, top=0.92)
    _place_labels(fig, ax, labels, avoid, hidden=drawn)
    return fig


# offsets tried for a label, in pixels from its anchor: on it, then rings further out, 12 directions each
_RINGS = (0.0, 16.0, 30.0, 46.0, 64.0, 84.0, 106.0)
_DIRECTIONS = np.radians([45, 135, -45, -135, 0, 180, 90, -90, 22.5, 157.5, -22.5, -157.5])


def _place_labels(fig, ax, labels, avoid=None, hidden=()) -> None:
    """Joint labels where they overlap neither each other nor the ellipsoid (``avoid``, points of its surface):
    each at its anchor if that is free, else at the nearest free place on rings around it, with a thin leader
    line back to the anchor (``gid="label-<j>"``). Placed in the view's projection, so after the view is set,
    which a draw of the figure fixes: ``hidden`` artists (the meshes' thousands of triangles, half of the time
    of ``draw --visual``'s drawing) are left out of that draw, which changes neither the view nor a label."""
    from matplotlib.transforms import Bbox
    from mpl_toolkits.mplot3d import proj3d

    if not labels:
        return
    for a in hidden:
        a.set_visible(False)
    try:
        fig.canvas.draw()
    finally:
        for a in hidden:
            a.set_visible(True)
    renderer = fig.canvas.get_renderer()
    M = ax.get_proj()

    def display(points):
        x, y, _ = proj3d.proj_transform(*np.asarray(points, dtype=float).T, M)
        return ax.transData.transform(np.column_stack([x, y]))

    taken = []
    if avoid is not None and len(avoid):
        d = display(avoid)
        ok = np.isfinite(d).all(axis=1)
        if ok.any():
            taken.append(Bbox([d[ok].min(axis=0), d[ok].max(axis=0)]))
    frame = ax.bbox
    anchors = display([a for a, _ in labels])
    pt = 72.0 / fig.dpi  # pixels to points
    for j, ((_, name), (ax0, ay0)) in enumerate(zip(labels, anchors, strict=True)):
        probe = ax.text2D(0, 0, name, fontsize=8, transform=None)
        box = probe.get_window_extent(renderer)
        probe.remove()
        w, h = box.width + 2, box.height + 2
        best = None
        for r in _RINGS:
            for t in (_DIRECTIONS if r else [0.0]):
                cx, cy = (ax0 + w / 2, ay0 + h / 2) if r == 0 else (ax0 + r * np.cos(t) + np.sign(np.cos(t).round(6))
                                                                    * w / 2, ay0 + r * np.sin(t))
                b = Bbox.from_bounds(cx - w / 2, cy - h / 2, w, h)
                if frame.contains(b.x0, b.y0) and frame.contains(b.x1, b.y1) and not any(b.overlaps(o) for o in taken):
                    best = (cx, cy, b, r)
                    break
            if best is not None:
                break
        if best is None:  # nowhere free: on the anchor, as before
            best = (ax0 + w / 2, ay0 + h / 2, Bbox.from_bounds(ax0, ay0, w, h), 0.0)
        cx, cy, b, r = best
        taken.append(b)
        x2, y2 = ax.transData.inverted().transform((ax0, ay0))
        ax.annotate(name, xy=(x2, y2), xycoords="data", xytext=((cx - ax0) * pt, (cy - ay0) * pt),
                    textcoords="offset points", ha="center", va="center", fontsize=8, color="#222222", zorder=10,
                    arrowprops=None if r == 0 else {"arrowstyle": "-", "lw": 0.8, "color": "#555555",
                                                    "shrinkA": 0, "shrinkB": 2},
                    annotation_clip=False).set_gid(f"label-{j}")


# ---------------------------------------------------------------------------------------------- scan plots
def measure_unit(measure, kinds) -> str:
    """The unit of a measure of the hybrid Jacobian, whose entries are per radian (per metre for a prismatic
    joint): ``inverse_condition`` has none; ``sigma_min`` and ``yoshikawa`` are in m/rad for the linear rows,
    rad/rad for the angular ones, a mix for all six (and ``yoshikawa`` is a product of ``k`` of them)."""
    if measure.name == "inverse_condition":
        return "dimensionless"
    per = "m" if "prismatic" in kinds and all(k == "prismatic" for k in kinds) else "rad"
    if "prismatic" in kinds and per == "rad":
        per = "unit of q"
    base = {"linear": f"m/{per}", "angular": f"rad/{per}", "all": "m and rad, mixed"}[measure.rows]
    if measure.name == "yoshikawa":
        rows = 6 if measure.rows == "all" else 3
        k = min(rows, len(kinds))
        return f"({base})^{k}" if measure.rows != "all" else f"product of {k} singular values, {base}"
    return base


def _fixed_text(joints, fixed, skip, kinds, deg: bool, most: int = 8) -> str:
    parts = []
    for i, (name, x) in enumerate(zip(joints, fixed, strict=True)):
        if i in skip:
            continue
        value = f"{x:.3g} m" if kinds[i] == "prismatic" else (f"{math.degrees(x):.3g}°" if deg else f"{x:.3g}")
        parts.append(f"{_safe(name)}\u00a0=\u00a0{value}")  # no-break spaces: a title wraps between values only
    if not parts:
        return ""
    shown = parts if len(parts) <= most else [*parts[:most], f"... {len(parts) - most} more"]
    return "fixed: " + ", ".join(shown)


def _wrap(first: str, rest: str, width_px: int) -> str:
    """A title: ``first``, then ``rest`` wrapped to the figure's width (about 7 pixels a character at 10 pt)."""
    lines = [first, *textwrap.wrap(rest, max(30, width_px // 7))[:3]] if rest else [first]
    return "\n".join(lines)


def _axis_label(name: str, kind: str, deg: bool) -> str:
    return f"{_safe(name)} ({'m' if kind == 'prismatic' else 'deg' if deg else 'rad'})"


@_plain_text
def plot_map(m, kinds, *, size=(800, 600), deg: bool = False) -> Figure:
    """A :class:`screwcli.analysis.gridmap.GridMap` as a colour map (``gid="map"``) with a colour bar, the singular set
    in a contrasting colour (``gid="singular"``) and the threshold's contour."""
    fig = figure(size)
    ax = fig.add_subplot()
    ix, iy = m.varied
    sx = math.degrees(1) if deg and kinds[ix] != "prismatic" else 1.0
    sy = math.degrees(1) if deg and kinds[iy] != "prismatic" else 1.0
    X, Y = m.x * sx, m.y * sy
    mesh = ax.pcolormesh(X, Y, m.values, shading="nearest", cmap="viridis", gid="map", rasterized=True)
    bar = fig.colorbar(mesh, ax=ax, pad=0.02)
    bar.set_label(f"{m.measure} ({measure_unit(m.measure, kinds)})")
    handles: list[Artist] = []
    if m.singular.any():
        ax.pcolormesh(X, Y, np.ma.masked_where(~m.singular, np.ones_like(m.values)), shading="nearest",
                      cmap=ListedColormap([SINGULAR]), gid="singular", rasterized=True)
        handles.append(Patch(color=SINGULAR, label=f"singular (rank < {m.full_rank})"))
    lo, hi = float(m.values.min()), float(m.values.max())
    if lo < m.threshold < hi:
        ax.contour(X, Y, m.values, levels=[m.threshold], colors="white", linewidths=1.2, linestyles="--")
        handles.append(Line2D([], [], color="white", ls="--", label=f"{m.measure} = {m.threshold:g} (threshold)"))
    if handles:
        # outside the data, under the x label (the white threshold line needs the dark frame)
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=len(handles), fontsize=8,
                  framealpha=1.0, facecolor="#333333", labelcolor="white", edgecolor="none").set_gid("legend")
    ax.set_xlabel(_axis_label(m.joints[ix], kinds[ix], deg))
    ax.set_ylabel(_axis_label(m.joints[iy], kinds[iy], deg))
    fixed = _fixed_text(m.joints, m.fixed, {ix, iy}, kinds, deg)
    n = len(m.x)
    ax.set_title(_wrap(f"{_chain(m)}, {m.measure} over a {n} x {n} grid", fixed, size[0]), fontsize=10)
    _tight(fig)
    return fig


@_plain_text
def plot_histogram(report, kinds, *, size=(800, 600)) -> Figure:
    """The histogram of a :class:`screwcli.ScanReport`'s chosen measure, the threshold marked."""
    fig = figure(size)
    ax = fig.add_subplot()
    h = report.histogram
    edges, counts = np.asarray(h.edges, dtype=float), np.asarray(h.counts)
    if edges[-1] <= edges[0]:  # every value 0: one bar at 0
        edges = np.array([0.0, max(report.threshold, 1e-12)])
    ax.stairs(counts, edges, fill=True, color="#4c72b0", alpha=0.85, gid="histogram")
    ax.axvline(report.threshold, color=SINGULAR, ls="--", lw=1.5, gid="threshold")
    frac = report.fraction(report.near_singular)
    ax.axvspan(edges[0], report.threshold, color=SINGULAR, alpha=0.08)
    ax.legend(handles=[Line2D([], [], color=SINGULAR, ls="--", label=f"threshold {report.threshold:g}: "
                              f"{frac:.1%} near-singular, {report.fraction(report.singular):.1%} singular")],
              loc="upper right", fontsize=8)
    ax.set_xlabel(f"{report.measure} ({measure_unit(report.measure, kinds)})")
    ax.set_ylabel("configurations")
    varied = (f"all {len(report.joints)} joints" if len(report.varied) == len(report.joints) > 6
              else ", ".join(_safe(v) for v in report.varied))
    fixed = _fixed_text(report.joints, report.plan.fixed, set(report.plan.varied), kinds, False)
    rest = f"varied: {varied}" + (f"; {fixed}" if fixed else "")
    ax.set_title(_wrap(f"{_chain(report)}, {report.samples:,} samples (seed {report.seed})", rest, size[0]),
                 fontsize=10)
    _tight(fig)
    return fig

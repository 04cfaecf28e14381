"""The meshes of a URDF: every ``<mesh filename>`` of its links' ``<visual>`` and ``<collision>``, resolved to a
file and checked, as ``screw check`` reports them.

- :func:`references` reads them from the file with the loader's hardened parser (link, element, line, scale);
- :func:`check` resolves each with :mod:`screwcli.model.packages` (``package://NAME/...`` through
  ``--package NAME=DIR``, the nearest ``package.xml``, ``ROS_PACKAGE_PATH``, ``AMENT_PREFIX_PATH`` and the
  packages screw knows, so the robot names need no setting; ``file://``; paths relative to the URDF's
  directory) and reports one finding per mesh that cannot be had: ``missing_mesh`` (an error: no such file, a
  package nobody knows, a directory, a file that cannot be read, a URI screw does not read);
- with ``load=True`` it also loads each file with trimesh: ``bad_mesh`` (an error: it does not parse),
  ``empty_mesh`` (an error: no triangles), ``mesh_scale`` (a warning: the mesh, scaled, is larger than
  :data:`MAX_EXTENT` or smaller than :data:`MIN_EXTENT` across, or a scale factor is zero: a unit mistake).

A file named by several elements is opened and loaded once.

Example:
    >>> from screwcli.visual import meshes
    >>> [f.code for f in meshes.check("panda")]
    []
"""

from __future__ import annotations

import importlib
import os
import stat
import struct
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .._interrupts import critical
from ..errors import ScrewError
from ..model import loader, packages
from ..model.loader import Finding
from ..model.parse import numbers
from ..model.source import Source, read_source

ELEMENTS = ("visual", "collision")
MAX_EXTENT = 20.0  # metres: a link mesh larger than this, scaled, is a unit mistake (millimetres read as metres)
MIN_EXTENT = 1e-4  # metres (0.1 mm): smaller than this, the other way round


class MeshRef(NamedTuple):
    """One ``<mesh>`` of a link, as written."""

    link: str
    element: str  # "visual" or "collision"
    filename: str
    line: int
    scale: str | None  # the scale attribute as written, or None
    xyz: str | None = None  # the element's <origin xyz rpy> as written, or None
    rpy: str | None = None


def references(src: Source) -> list[MeshRef]:
    """Every ``<mesh>`` of every link's ``<visual>`` and ``<collision>``, in file order."""
    root = loader.parse_xml(src.data, src.label)
    out = []
    for link in root.iterchildren("link"):
        for element in link.iterchildren(*ELEMENTS):
            origin = next(element.iterchildren("origin"), None)
            xyz, rpy = (None, None) if origin is None else (origin.get("xyz"), origin.get("rpy"))
            for geometry in element.iterchildren("geometry"):
                for mesh in geometry.iterchildren("mesh"):
                    out.append(MeshRef(link.get("name") or "", element.tag, mesh.get("filename") or "",
                                       mesh.sourceline or 0, mesh.get("scale"), xyz, rpy))
    return out


def _where(src: Source, ref: MeshRef) -> str:
    return f"{src.label}: link {ref.link!r} <{ref.element}> mesh at line {ref.line}"


def _finding(level: str, code: str, src: Source, ref: MeshRef, what: str) -> Finding:
    return Finding(level, code, f"{_where(src, ref)}: {what}", None, ref.link, ref.element, ref.line)


def _unreadable(path: Path) -> str | None:
    """Why ``path`` is not a mesh file one can read, or None."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return f"{path} does not exist"
    except OSError as e:
        return f"{path} cannot be examined ({e.strerror or e})"
    if stat.S_ISDIR(st.st_mode):
        return f"{path} is a directory, not a mesh file"
    if not stat.S_ISREG(st.st_mode):
        return f"{path} is not a regular file"
    try:
        with open(path, "rb") as f:
            f.read(1)
    except OSError as e:
        return f"{path} cannot be read ({e.strerror or e})"
    return None


def resolve(src: Source, ref: MeshRef, pkgs: packages.Packages) -> Path:
    """The file ``ref`` names; a :class:`ScrewError` when its URI cannot be resolved."""
    if not ref.filename.strip():
        raise ScrewError("<mesh> has no filename")
    base = Path(src.path).parent if src.path else Path(os.curdir)
    return packages.resolve_uri(ref.filename, pkgs, base=base)


def _trimesh():
    """trimesh, imported whole: its import swallows any exception (see screwcli/_interrupts.py)."""
    with critical():
        return importlib.import_module("trimesh")


def _load(path: Path):
    """``(mesh, None)`` or ``(None, why it does not parse)``."""
    trimesh = _trimesh()
    try:
        mesh = trimesh.load(str(path), force="mesh", skip_materials=True)
    except Exception as e:  # noqa: BLE001 - trimesh and its loaders raise anything on a bad file
        return None, f"{type(e).__name__}: {' '.join(str(e).split()) or 'no message'}"
    if not isinstance(mesh, trimesh.Trimesh):
        return None, f"trimesh read it as {type(mesh).__name__}, not a mesh"
    return mesh, None


_STL = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])


def _triangles(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """``(vertices (3F, 3), faces (F, 3))`` of a binary STL or a COLLADA file, read without trimesh, whose import
    (scipy's spatial module: ~1 s of CPU) was most of ``screw draw --visual``'s time: the triangles
    ``trimesh.load(force="mesh")`` gives, corner by corner (it merges equal corners into one vertex, which only
    the drawing's :func:`decimate` would see, and it merges them itself). None for any other file, or any doubt
    (an ASCII STL, COLLADA in other units than metres, a file pycollada refuses): trimesh reads those.
    tests/test_visual_meshes.py compares the two on the robots' meshes."""
    suffix = path.suffix.lower()
    try:
        corners: np.ndarray | None
        if suffix == ".stl":
            with open(path, "rb") as f:
                data = f.read()
            if len(data) < 84 or data[:5].lower() == b"solid":
                return None
            count = struct.unpack("<I", data[80:84])[0]
            if len(data) != 84 + 50 * count:
                return None
            corners = np.frombuffer(data, _STL, count, 84)["corners"].reshape(-1, 3).astype(np.float64)
        elif suffix == ".dae":
            corners = _collada(path)
        else:
            return None
    except Exception:  # noqa: BLE001 - any doubt: trimesh reads the file (and says why it does not parse)
        return None
    if corners is None or not np.all(np.isfinite(corners)):
        return None
    return corners, np.arange(len(corners), dtype=np.int64).reshape(-1, 3)


def _collada(path: Path) -> np.ndarray | None:
    """The corners of a COLLADA file's triangles in its scene's frame, as trimesh's reader places them (every
    geometry's triangle and polygon lists, through the nodes' matrices)."""
    import collada

    c = collada.Collada(str(path), ignore=[collada.common.DaeError])  # what trimesh ignores (its subclasses)
    unit = c.assetInfo.unitmeter
    if c.scene is None or (unit is not None and not np.isclose(unit, 1.0)):
        return None
    parts: list[np.ndarray] = []

    def visit(node, matrix) -> None:
        if isinstance(node, collada.scene.GeometryNode):
            for primitive in node.geometry.primitives:
                if isinstance(primitive, collada.polylist.Polylist):
                    primitive = primitive.triangleset()
                if isinstance(primitive, collada.triangleset.TriangleSet) and primitive.vertex is not None:
                    v = np.asarray(primitive.vertex, dtype=np.float64)[primitive.vertex_index].reshape(-1, 3)
                    parts.append(v @ matrix[:3, :3].T + matrix[:3, 3])
        elif isinstance(node, collada.scene.Node) and node.children is not None:
            for child in node.children:
                visit(child, matrix @ node.matrix)

    for node in c.scene.nodes:
        visit(node, np.eye(4))
    return np.concatenate(parts) if parts else np.zeros((0, 3))


def _empty_stl(path: Path) -> str | None:
    """For an STL file trimesh read no triangle from (it reads a broken STL as an empty one): why it is corrupt,
    or None when it is a well-formed STL of no triangles."""
    with open(path, "rb") as f:
        head = f.read(84)
        size = os.fstat(f.fileno()).st_size
        if len(head) == 84 and not head.lstrip().lower().startswith(b"solid"):
            count = struct.unpack("<I", head[80:84])[0]
            if size == 84 + 50 * count:
                return None
            return f"a binary STL of {count} triangles has {84 + 50 * count} bytes, this file {size}"
        f.seek(0)
        text = f.read(1 << 20).lower()
    if not text.lstrip().startswith(b"solid"):
        return "neither a binary nor an ASCII STL"
    if b"facet" in text:
        return "an ASCII STL whose facets do not parse"
    return None if b"endsolid" in text else "an ASCII STL without its endsolid (cut short?)"


def _scale_problem(ref: MeshRef, mesh) -> str | None:
    scale: tuple[float, ...] = (1.0, 1.0, 1.0)
    if ref.scale is not None:
        try:
            scale = numbers(ref.scale, "scale", count=3)
        except ScrewError as e:
            return str(e)
        if any(s == 0.0 for s in scale):
            return f"scale=\"{ref.scale}\" has a zero factor: the mesh is flat"
    extents = [abs(e * s) for e, s in zip(mesh.extents, scale, strict=True)]
    size = max(extents)
    shown = f" at scale=\"{ref.scale}\"" if ref.scale is not None else ""
    if size > MAX_EXTENT:
        return (f"is {size:.4g} m across{shown}: millimetres read as metres? (scale=\"0.001 0.001 0.001\" "
                "converts)")
    if size < MIN_EXTENT:
        return f"is {size:.3g} m across{shown}, under 0.1 mm: a wrong unit or scale?"
    return None


def check(robot, overrides=(), *, load: bool = False, environ=None) -> list[Finding]:
    """The findings about the meshes of ``robot`` (a path, a robot name, ``"-"`` or a :class:`Source`).

    Args:
        overrides: ``{package: directory}`` (``--package NAME=DIR``), winning over every other source.
        load: also load each mesh file with trimesh (``screw check --meshes``).
        environ: where ``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH`` come from (``os.environ``).
    """
    src = robot if isinstance(robot, Source) else read_source(robot)
    try:
        refs = references(src)
    except loader.URDFError:  # not XML, or not a URDF: the kinematic check reports that, once
        return []
    pkgs = packages.Packages(overrides, environ=environ, anchor=src.path)
    out: list[Finding] = []
    files: dict[Path, str | None] = {}  # path -> why it cannot be had
    loaded: dict[Path, tuple] = {}
    for ref in refs:
        try:
            path = resolve(src, ref, pkgs)
        except ScrewError as e:
            out.append(_finding("error", "missing_mesh", src, ref, f"{ref.filename!r}: {e}"))
            continue
        if path not in files:
            files[path] = _unreadable(path)
        if files[path] is not None:
            out.append(_finding("error", "missing_mesh", src, ref, f"{ref.filename!r}: {files[path]}"))
            continue
        if packages.empty_package_name(ref.filename):
            out.append(_finding("warning", "package_uri", src, ref, f"{ref.filename!r}: no package name after "
                                "package:// (read as package://NAME/..., as Pinocchio does; ROS tools refuse it)"))
        if not load:
            continue
        if path not in loaded:
            loaded[path] = _load(path)
        mesh, why = loaded[path]
        if mesh is not None and not len(mesh.faces) and path.suffix.lower() == ".stl":
            why = _empty_stl(path)
            mesh = None if why else mesh
        if mesh is None:
            out.append(_finding("error", "bad_mesh", src, ref, f"{ref.filename!r} does not parse as a mesh: {why}"))
        elif len(mesh.faces) == 0 or len(mesh.vertices) == 0:
            out.append(_finding("error", "empty_mesh", src, ref, f"{ref.filename!r} holds no triangles"))
        else:
            problem = _scale_problem(ref, mesh)
            if problem:
                out.append(_finding("warning", "mesh_scale", src, ref, f"{ref.filename!r} {problem}"))
    return out


# ---------------------------------------------------------------------------------------------- drawing
MAX_FACES = 6_000  # triangles in one drawing, shared by its meshes: matplotlib draws each as a polygon


class LinkMesh(NamedTuple):
    """One visual mesh of a chain's link, placed: ``vertices`` ``(V, 3)`` in the base frame, ``faces`` ``(F, 3)``."""

    link: str
    vertices: np.ndarray
    faces: np.ndarray


class _Triangles(NamedTuple):
    """A mesh read by :func:`_triangles`: what :func:`placed` reads of trimesh's."""

    vertices: np.ndarray
    faces: np.ndarray


_MIX = (np.uint64(0x9E3779B97F4A7C15), np.uint64(0xC2B2AE3D27D4EB4F))  # odd multipliers that mix a row's bits


def _merged(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, index)``: the distinct rows of ``V`` ``(N, 3)`` and which one each row is (``rows[index] == V``).

    By a 64-bit key of each row's bits, one 1-D sort (``np.unique(V, axis=0)`` sorts rows field by field, ten
    times slower: a second on the Panda's 300,000 corners); two rows that share a key and differ, which the check
    finds, are sorted by ``np.unique`` after all.
    """
    bits = np.ascontiguousarray(V, dtype=np.float64).view(np.uint64).reshape(-1, 3)
    key = (bits[:, 0] * _MIX[0]) ^ (bits[:, 1] * _MIX[1]) ^ bits[:, 2]
    keys, index = np.unique(key, return_inverse=True)
    index = index.reshape(-1)
    rows = np.empty((len(keys), 3))
    rows[index] = V
    if not np.array_equal(rows[index], V):
        rows, index = np.unique(V, axis=0, return_inverse=True)
    return rows, index.reshape(-1)


def decimate(vertices: np.ndarray, faces: np.ndarray, max_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_faces`` triangles of the same shape: vertex clustering (the vertices in each cell of a grid
    become their mean; triangles that collapse are dropped), the grid coarsened until few enough remain. Equal
    vertices count once in a mean (a mesh read corner by corner decimates as one whose corners were merged)."""
    V, F = np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64)
    if len(F) <= max_faces:
        return V, F
    V, same = _merged(V)
    F = same[F]
    lo = V.min(axis=0)
    extent = float((V.max(axis=0) - lo).max()) or 1.0
    n = max(2, int(np.sqrt(max_faces)))
    while True:
        cells = np.minimum(np.floor((V - lo) / (extent / n)).astype(np.int64), n)  # 0..n on each axis
        keys = (cells[:, 0] * (n + 1) + cells[:, 1]) * (n + 1) + cells[:, 2]  # one integer per cell: a 1-D sort
        _, label, counts = np.unique(keys, return_inverse=True, return_counts=True)
        label = label.reshape(-1)
        centres = np.zeros((len(counts), 3))
        np.add.at(centres, label, V)
        centres /= counts[:, None]
        G = label[F]  # (the order of each triangle's corners, its orientation, is kept)
        S = np.sort(G, axis=1)
        keep = (S[:, 0] != S[:, 1]) & (S[:, 1] != S[:, 2])
        G, S = G[keep], S[keep]
        m = len(counts)
        if m ** 3 < 2 ** 62:  # triangles as one integer each, to drop the duplicates with a 1-D sort too
            _, first = np.unique((S[:, 0] * m + S[:, 1]) * m + S[:, 2], return_index=True)
        else:
            _, first = np.unique(S, axis=0, return_index=True)
        G = G[np.sort(first)]
        if len(G) <= max_faces or n <= 2:
            used, G = np.unique(G, return_inverse=True)
            return centres[used], G.reshape(-1, 3)
        n = max(2, int(n * 0.75))


def _origin(ref: MeshRef) -> np.ndarray:
    xyz = numbers(ref.xyz, "xyz", count=3) if ref.xyz else (0.0, 0.0, 0.0)
    rpy = numbers(ref.rpy, "rpy", count=3) if ref.rpy else (0.0, 0.0, 0.0)
    return loader.origin_matrix(xyz, rpy)


def placed(robot, chain, q, overrides=(), *, max_faces: int = MAX_FACES, environ=None):
    """The visual meshes of ``chain``'s links at ``q`` ``(n,)``, in the base frame, decimated to ``max_faces`` in all.

    Returns ``(meshes, problems)``: a :class:`LinkMesh` per ``<visual>`` mesh of a link on the chain, and one
    message per mesh that could not be had (missing, not parsing, empty), which is left out.
    """
    src = robot if isinstance(robot, Source) else read_source(robot)
    on_chain = set(chain.links)
    refs = [r for r in references(src) if r.element == "visual" and r.link in on_chain]
    pkgs = packages.Packages(overrides, environ=environ, anchor=src.path)
    poses = np.asarray(chain.evaluate(np.atleast_2d(q), links=True).links)[0]
    index = {link: i for i, link in enumerate(chain.links)}
    loaded: dict[Path, tuple] = {}
    found, problems = [], []
    for ref in refs:
        try:
            path = resolve(src, ref, pkgs)
            why = _unreadable(path)
            if why is None:
                if path not in loaded:
                    read = _triangles(path)
                    loaded[path] = (_Triangles(*read), None) if read is not None else _load(path)
                mesh, why = loaded[path]
                if mesh is not None and not len(mesh.faces):
                    why = "no triangles"
            scale = np.array(numbers(ref.scale, "scale", count=3) if ref.scale else (1.0, 1.0, 1.0))
            g = poses[index[ref.link]] @ _origin(ref)
        except ScrewError as e:
            why = str(e)
        if why is not None:
            problems.append(f"{_where(src, ref)}: {ref.filename!r}: {why}; not drawn")
            continue
        V = np.asarray(mesh.vertices, dtype=float) * scale
        found.append((ref.link, V @ g[:3, :3].T + g[:3, 3], np.asarray(mesh.faces, dtype=np.int64)))
    total = sum(len(F) for _, _, F in found)
    out = []
    for link, V, F in found:
        share = max(12, int(max_faces * len(F) / total)) if total > max_faces else len(F)
        V, F = decimate(V, F, share)
        out.append(LinkMesh(link, V, F))
    return out, problems

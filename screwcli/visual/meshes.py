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


def references(src: Source) -> list[MeshRef]:
    """Every ``<mesh>`` of every link's ``<visual>`` and ``<collision>``, in file order."""
    root = loader.parse_xml(src.data, src.label)
    out = []
    for link in root.iterchildren("link"):
        for element in link.iterchildren(*ELEMENTS):
            for geometry in element.iterchildren("geometry"):
                for mesh in geometry.iterchildren("mesh"):
                    out.append(MeshRef(link.get("name") or "", element.tag, mesh.get("filename") or "",
                                       mesh.sourceline or 0, mesh.get("scale")))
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
    scale = (1.0, 1.0, 1.0)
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

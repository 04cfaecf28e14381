"""ROS package names -> directories, and the URIs of a robot description -> paths, without ROS.

A URDF or xacro file names other files by package: ``$(find ur_description)/urdf/ur.xacro`` in xacro,
``package://ur_description/meshes/base.stl`` in a mesh. :class:`Packages` answers "where is package NAME?"
from, in this order (the first that knows the name wins):

1. ``overrides``: what the user gave (``--package NAME=DIR`` on the command line);
2. the nearest ``package.xml`` at or above the file being read (``anchor``), when its ``<name>`` is NAME:
   a file inside a package finds its own package with no configuration;
3. ``ROS_PACKAGE_PATH`` (ROS 1): each directory in it is a package (it holds a ``package.xml``) or is searched
   below for packages, as ``rospack`` does (not below a package, nor a directory holding ``CATKIN_IGNORE``,
   ``COLCON_IGNORE`` or ``AMENT_IGNORE``, nor hidden ones); a package's name is its ``package.xml``'s ``<name>``;
4. ``AMENT_PREFIX_PATH`` (ROS 2): ``PREFIX/share/NAME`` for each prefix in it that has the package (its
   ament index marker ``share/ament_index/resource_index/packages/NAME``, or ``share/NAME/package.xml``);
5. the packages screw ships or knows: ``example-robot-data`` (and the name in its ``package.xml``), whose robot
   files say ``package://example-robot-data/robots/...``.

Only the file system is read: no network, no ROS, no subprocess. ``package.xml`` files are read with the same
hardened parser as URDFs (no DTD, no entities) and at most 1 MiB of each.

Example:
    >>> import pathlib, tempfile
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (root / "arm_description").mkdir()
    >>> _ = (root / "arm_description" / "package.xml").write_text("<package><name>arm_description</name></package>")
    >>> packages = Packages(environ={"ROS_PACKAGE_PATH": str(root)})
    >>> packages.find("arm_description") == root / "arm_description"
    True
    >>> resolve_uri("package://arm_description/meshes/base.stl", packages) == root / "arm_description/meshes/base.stl"
    True
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from pathlib import Path

from .._deferred import deferred
from ..errors import ScrewError, did_you_mean

etree = deferred("lxml.etree")

MANIFEST = "package.xml"
IGNORE_MARKERS = ("CATKIN_IGNORE", "COLCON_IGNORE", "AMENT_IGNORE")
MAX_MANIFEST_BYTES = 1 << 20
MAX_CRAWL_DIRS = 20_000  # a ROS_PACKAGE_PATH entry pointing at / must not walk the whole disk
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*\Z")

SOURCES = ("--package", "package.xml", "ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH", "screw")


def parse_package_option(text: str) -> tuple[str, Path]:
    """``"NAME=DIR"`` (the ``--package`` option) -> ``(NAME, Path(DIR))``; DIR must be a directory.

    Example:
        >>> import os
        >>> parse_package_option("here=" + os.curdir)
        ('here', PosixPath('.'))
    """
    name, sep, where = text.partition("=")
    name, where = name.strip(), where.strip()
    if not sep or not name or not where:
        raise ScrewError(f"package={text!r} is not NAME=DIR (e.g. package=ur_description=./ur_description)",
                         param="package")
    if not _NAME.match(name):
        raise ScrewError(f"package={text!r}: {name!r} is not a ROS package name", param="package")
    path = Path(os.path.expanduser(where))
    if not path.is_dir():
        raise ScrewError(f"package={text!r}: {where} is not a directory", param="package")
    return name, path


def manifest_name(path: Path) -> str | None:
    """The ``<name>`` of the ``package.xml`` at ``path``, or None when it cannot be read or has none."""
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_MANIFEST_BYTES + 1)
    except OSError:
        return None
    if len(data) > MAX_MANIFEST_BYTES:
        return None
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        root = etree.fromstring(data, parser)
    except (etree.XMLSyntaxError, ValueError):
        return None
    if root is None or root.getroottree().docinfo.doctype:
        return None
    name = root.find("name")
    text = (name.text or "").strip() if name is not None else ""
    return text or None


def _split(value: str | None) -> list[Path]:
    return [Path(p) for p in (value or "").split(os.pathsep) if p.strip()]


class Packages:
    """Where ROS packages are (see the module docstring for the order of the sources).

    Args:
        overrides: ``{name: directory}`` that win over everything else (``--package``).
        environ: the environment to read ``ROS_PACKAGE_PATH`` and ``AMENT_PREFIX_PATH`` from (``os.environ``).
        anchor: a file or directory; the nearest ``package.xml`` at or above it is its package.
        bundled: whether the packages screw knows (example-robot-data) are found.

    Lookups are cached; an instance is meant for one load (make a new one when the environment changes).
    """

    def __init__(self, overrides: Mapping[str, os.PathLike | str] | Iterable[tuple[str, os.PathLike | str]] = (),
                 *, environ: Mapping[str, str] | None = None, anchor: os.PathLike | str | None = None,
                 bundled: bool = True):
        items = overrides.items() if isinstance(overrides, Mapping) else overrides
        self.overrides = {name: Path(path) for name, path in items}
        env = os.environ if environ is None else environ
        self.ros_package_path = _split(env.get("ROS_PACKAGE_PATH"))
        self.ament_prefix_path = _split(env.get("AMENT_PREFIX_PATH"))
        self.anchor = Path(anchor) if anchor is not None else None
        self.bundled = bundled
        self._crawled: dict[str, Path] | None = None
        self._own: tuple[str, Path] | None | bool = False  # False: not looked up yet
        self._cache: dict[str, tuple[Path, str] | None] = {}

    # ------------------------------------------------------------------ lookups
    def find(self, name: str) -> Path:
        """The directory of package ``name``; a :class:`ScrewError` naming where it looked when none has it."""
        found = self.locate(name)
        if found is None:
            raise ScrewError(self.not_found_message(name), param="package")
        return found[0]

    def get(self, name: str) -> Path | None:
        """The directory of package ``name``, or None."""
        found = self.locate(name)
        return found[0] if found else None

    def locate(self, name: str) -> tuple[Path, str] | None:
        """``(directory, source)`` of package ``name``, ``source`` one of :data:`SOURCES`; or None."""
        if name not in self._cache:
            self._cache[name] = self._locate(name)
        return self._cache[name]

    def _locate(self, name: str) -> tuple[Path, str] | None:
        if name in self.overrides:
            return self.overrides[name], "--package"
        own = self.own_package()
        if own is not None and own[0] == name:
            return own[1], "package.xml"
        crawled = self._crawl().get(name)
        if crawled is not None:
            return crawled, "ROS_PACKAGE_PATH"
        for prefix in self.ament_prefix_path:
            share = prefix / "share" / name
            marker = prefix / "share" / "ament_index" / "resource_index" / "packages" / name
            if share.is_dir() and (marker.is_file() or (share / MANIFEST).is_file()):
                return share, "AMENT_PREFIX_PATH"
        if self.bundled:
            path = bundled_packages().get(name)
            if path is not None:
                return path, "screw"
        return None

    def own_package(self) -> tuple[str, Path] | None:
        """``(name, directory)`` of the nearest ``package.xml`` at or above :attr:`anchor`, or None."""
        if self._own is False:
            self._own = None
            if self.anchor is not None:
                here = self.anchor.resolve()
                here = here if here.is_dir() else here.parent
                for directory in (here, *here.parents):
                    if (directory / MANIFEST).is_file():
                        name = manifest_name(directory / MANIFEST)
                        self._own = (name, directory) if name else None
                        break
        return self._own  # type: ignore[return-value]

    def _crawl(self) -> dict[str, Path]:
        """Every package under ``ROS_PACKAGE_PATH``, the first of a name winning (as rospack does)."""
        if self._crawled is None:
            found: dict[str, Path] = {}
            seen = 0
            for top in self.ros_package_path:
                stack = [top]
                while stack and seen < MAX_CRAWL_DIRS:
                    directory = stack.pop()
                    seen += 1
                    try:
                        entries = sorted(os.scandir(directory), key=lambda e: e.name, reverse=True)
                    except OSError:
                        continue
                    names = {e.name for e in entries}
                    if any(marker in names for marker in IGNORE_MARKERS):
                        continue
                    if MANIFEST in names:
                        name = manifest_name(Path(directory) / MANIFEST)
                        if name:
                            found.setdefault(name, Path(directory))
                        continue  # no packages inside a package
                    stack.extend(Path(e.path) for e in entries
                                 if not e.name.startswith(".") and e.is_dir(follow_symlinks=True))
            self._crawled = found
        return self._crawled

    def known(self) -> list[str]:
        """The package names this instance can find without being told (for "did you mean")."""
        names = list(self.overrides)
        own = self.own_package()
        if own is not None:
            names.append(own[0])
        names += list(self._crawl())
        for prefix in self.ament_prefix_path:
            index = prefix / "share" / "ament_index" / "resource_index" / "packages"
            try:
                names += [e.name for e in os.scandir(index)]
            except OSError:
                pass
        if self.bundled:
            names += list(bundled_packages())
        return list(dict.fromkeys(names))

    def not_found_message(self, name: str) -> str:
        where = ["package=NAME=DIR"]
        if self.anchor is not None:
            where.append(f"the package.xml above {self.anchor}")
        where.append("ROS_PACKAGE_PATH" + ("" if self.ros_package_path else " (not set)"))
        where.append("AMENT_PREFIX_PATH" + ("" if self.ament_prefix_path else " (not set)"))
        return (f"ROS package {name!r} not found (looked in {', '.join(where)}); give its directory with "
                f"package={name}=DIR{did_you_mean(name, self.known())}")


def bundled_packages() -> dict[str, Path]:
    """The packages screw knows without configuration: ``{name: directory}`` (example-robot-data, if installed)."""
    from . import robots

    found: dict[str, Path] = {}
    erd = robots.example_robot_data_dir()
    if erd is not None:
        share = erd.parent  # .../share/example-robot-data, holding robots/ and package.xml
        found["example-robot-data"] = share
        name = manifest_name(share / MANIFEST)
        if name:
            found.setdefault(name, share)
    return found


def empty_package_name(uri: str) -> bool:
    """Whether ``uri`` is ``package:///NAME/REL``: a package URI whose name is empty, which ROS tools refuse."""
    scheme, sep, rest = uri.strip().partition("://")
    return bool(sep) and scheme.lower() == "package" and rest.startswith("/") and "/" in rest.lstrip("/")


def resolve_uri(uri: str, packages: Packages | None = None, base: os.PathLike | str | None = None) -> Path:
    """The path a URI of a robot description names.

    - ``package://NAME/REL`` -> ``packages.find(NAME) / REL``; ``package:///NAME/REL`` (three slashes, as
      example-robot-data's Talos writes) is read the same way, as Pinocchio reads it (ROS's resource retriever
      refuses it: :func:`empty_package_name` says so);
    - ``file:///abs/path`` (or ``file://localhost/...``) -> ``/abs/path``, percent-escapes decoded;
    - anything else without a scheme is a path, relative to ``base`` (the directory of the file naming it; the
      current directory when None).

    A URI with another scheme (``http://``, ``model://``) is a :class:`ScrewError`: screw never reads the
    network, and Gazebo's model paths are not ROS packages. ``..`` in a ``package://`` URI may not climb
    out of the package.
    """
    from urllib.parse import unquote

    text = uri.strip()
    scheme, sep, rest = text.partition("://")
    if sep and scheme.lower() == "package":
        name, _, rel = rest.partition("/")
        if not name and "/" in rest.lstrip("/"):  # package:///NAME/REL, read as Pinocchio reads it (see above)
            name, _, rel = rest.lstrip("/").partition("/")
        if not name:
            raise ScrewError(f"{uri!r}: no package name after package://")
        root = (packages or Packages()).find(name)
        path = root / unquote(rel)
        if rel and ".." in Path(rel).parts:
            try:
                path.resolve().relative_to(root.resolve())
            except ValueError:
                raise ScrewError(f"{uri!r} climbs out of package {name!r} with ..") from None
        return path
    if sep and scheme.lower() == "file":
        host, slash, tail = rest.partition("/")
        if host not in ("", "localhost"):
            raise ScrewError(f"{uri!r}: a file:// URI on another host ({host}); only local files are read")
        return Path(unquote(slash + tail))
    if sep and re.match(r"[A-Za-z][A-Za-z0-9+.\-]*\Z", scheme):
        raise ScrewError(f"{uri!r}: {scheme}:// is not read (only package://, file:// and paths; no network)")
    path = Path(text)
    if not path.is_absolute():
        path = Path(base if base is not None else os.curdir) / path
    return path

"""Robot names: what ``ROBOT`` may be besides a path, and the default tip link of each name.

The names live in one table, ``robots/robots.toml`` (installed as the package data ``screwcli.robots_data``). Each
names a URDF that is either bundled with screw (the textbook robots of MLS chapter 3) or installed by the
PyPI package example-robot-data, which has no Python module: its wheel puts the files under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots``, found here by scanning ``sys.path``.

This module is pure and cheap: it reads one small TOML file and stats a few paths. It never parses a URDF
and imports neither numpy nor yourdfpy, so ``screw robots`` and name resolution stay fast and offline.
"""

from __future__ import annotations

import difflib
import functools
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

from .._deferred import deferred
from ..errors import ScrewError

resources = deferred("importlib.resources")  # deferred (screwcli/_deferred.py): ~5 ms of every warm call

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 has no tomllib; tomli is the same parser, released separately.
    try:
        import tomli as tomllib
    except ImportError:
        tomllib = None

TABLE = "robots.toml"
BUNDLED = "bundled"
EXAMPLE_ROBOT_DATA = "example-robot-data"
SOURCES = (BUNDLED, EXAMPLE_ROBOT_DATA)

# Where example-robot-data's wheel puts its robots, relative to a sys.path entry: the cmeel layout from
# site-packages, and the conda/ROS layout (<prefix>/lib/pythonX.Y/site-packages -> <prefix>/share).
_ERD_FROM_SYS_PATH = (
    Path("cmeel.prefix", "share", "example-robot-data", "robots"),
    Path("..", "..", "..", "share", "example-robot-data", "robots"),
)


@dataclass(frozen=True)
class RobotEntry:
    """One robot name from ``robots_data/robots.toml``.

    Attributes:
        name: the short, stable, lowercase name (``panda``, ``ur5_limited``, ``scara``).
        path: the URDF file, absolute.
        tip: the default tip link, or None where the robot has no obvious one.
        source: ``"bundled"`` or ``"example-robot-data"``.
        description: one line for ``screw robots``.
    """

    name: str
    path: Path
    tip: str | None
    source: str
    description: str


@dataclass(frozen=True)
class _Row:
    """A table row before its path is anchored to a directory (which may not exist)."""

    name: str
    relpath: str
    tip: str | None
    source: str
    description: str


# ---------------------------------------------------------------------------------------------- directories
def robots_dir() -> Path:
    """Return the directory of bundled URDFs and the names table.

    Returns:
        The installed package ``screwcli.robots_data`` (a wheel maps the checkout's top-level ``robots/`` to it),
        else ``robots/`` beside the ``screwcli`` source tree (a checkout, an editable install).
    """
    # Look where the files are first: importing importlib.resources costs ~5 ms of every warm CLI call.
    here = Path(__file__).resolve().parent.parent  # screwcli/
    for path in (here / "robots_data", here.parent / "robots"):  # an installed wheel; a checkout
        if (path / TABLE).is_file():
            return path
    try:
        path = Path(os.fspath(resources.files("screwcli.robots_data")))
        if (path / TABLE).is_file():
            return path
    except (ImportError, TypeError):
        # Installed somewhere that is not a directory (a zip).
        pass
    return here.parent / "robots"


def example_robot_data_dir() -> Path | None:
    """Return example-robot-data's ``robots`` directory, or None when the package is not installed.

    Returns:
        The first ``sys.path`` entry's ``cmeel.prefix/share/example-robot-data/robots`` (or
        ``../../../share/example-robot-data/robots``) that is a directory.
    """
    for entry in sys.path:
        base = Path(entry or os.curdir)
        for rel in _ERD_FROM_SYS_PATH:
            candidate = base / rel
            if candidate.is_dir():
                return candidate.resolve()
    return None


# ---------------------------------------------------------------------------------------------- the table
@functools.lru_cache(maxsize=4)
def _read_table(table: Path) -> tuple[tuple[_Row, ...], dict[str, str]]:
    """Parse and check ``robots.toml``: the rows in file order and the ``[ignored]`` paths with reasons."""
    if tomllib is None:  # pragma: no cover - only on Python 3.10 without tomli
        raise ScrewError("reading the robot names needs the tomli package on Python 3.10: pip install tomli")
    try:
        with open(table, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        raise ScrewError(f"{table}: cannot read the robot names table: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise ScrewError(f"{table}: the robot names table is not valid TOML: {e}") from None
    rows = []
    for name, fields in data.get("robots", {}).items():
        source = fields.get("source")
        if source not in SOURCES or not isinstance(fields.get("path"), str):
            raise ScrewError(f"{table}: [robots.{name}] needs source = one of {SOURCES} and a path")
        rows.append(
            _Row(
                name=name,
                relpath=fields["path"],
                tip=fields.get("tip"),
                source=source,
                description=fields.get("description", ""),
            )
        )
    return tuple(rows), dict(data.get("ignored", {}))


def _rows() -> tuple[_Row, ...]:
    """Every row of the table, bundled robots first, each group in file order."""
    rows, _ = _read_table(robots_dir() / TABLE)
    return tuple(sorted(rows, key=lambda r: SOURCES.index(r.source)))


def ignored() -> dict[str, str]:
    """Return the example-robot-data files that deliberately have no name.

    Returns:
        ``{path relative to example_robot_data_dir(): the reason}``.
    """
    _, skipped = _read_table(robots_dir() / TABLE)
    return dict(skipped)


def _anchor(row: _Row, erd: Path | None) -> RobotEntry | None:
    """The entry for ``row`` with an absolute path, or None when its directory is not installed."""
    base = robots_dir() if row.source == BUNDLED else erd
    if base is None:
        return None
    return RobotEntry(row.name, base / row.relpath, row.tip, row.source, row.description)


def entries() -> list[RobotEntry]:
    """Return every robot name whose URDF is on disk.

    Returns:
        Bundled robots first, then example-robot-data's, each in table order; names whose file is missing
        (example-robot-data not installed, or a release that dropped the file) are left out.
    """
    erd = example_robot_data_dir()
    found = []
    for row in _rows():
        entry = _anchor(row, erd)
        if entry is not None and entry.path.is_file():
            found.append(entry)
    return found


def _normalise(name: str) -> str:
    return name.strip().lower()


def lookup(name: str) -> RobotEntry | None:
    """Return the entry called ``name`` (case-insensitive), or None when no such name's file is on disk.

    Args:
        name: a robot name, e.g. ``"panda"``.

    Returns:
        RobotEntry | None
    """
    key = _normalise(name)
    row = next((r for r in _rows() if r.name == key), None)
    if row is None:
        return None
    entry = _anchor(row, example_robot_data_dir() if row.source == EXAMPLE_ROBOT_DATA else None)
    return entry if entry is not None and entry.path.is_file() else None


def close_matches(name: str, n: int = 3) -> list[str]:
    """Return up to ``n`` available names that look like ``name``, best first (difflib).

    Args:
        name: what the user typed.
        n: at most this many suggestions.

    Returns:
        list[str]
    """
    names = [e.name for e in entries()]
    key = _normalise(name)
    matches = difflib.get_close_matches(key, names, n=n, cutoff=0.6)
    # A prefix ("tiago_d", "ur5_") is a strong hint that difflib's ratio can rank below the cutoff.
    for candidate in names:
        if len(matches) >= n:
            break
        if key and candidate.startswith(key) and candidate not in matches:
            matches.append(candidate)
    return matches


def _or_list(names: list[str]) -> str:
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


def _looks_like_path(robot: str) -> bool:
    return os.sep in robot or (os.altsep or os.sep) in robot or robot.lower().endswith((".urdf", ".xml"))


def resolve(robot: str | os.PathLike) -> tuple[Path, RobotEntry | None]:
    """Turn ``ROBOT`` (a URDF path or a robot name) into a file path, and its entry when it is one of ours.

    An existing file wins over a name, so a file called ``panda`` in the working directory is read as a file
    (the CLI says so on stderr); a directory never hides a name (``ur5/`` beside ``screw ur5``).

    Args:
        robot: a path to a URDF file, or a name from ``screw robots``.

    Returns:
        ``(path, entry)``: ``entry`` is the table's entry for that file (by name, or because the path is one
        of the table's files), else None.

    Raises:
        ScrewError: a directory; a name whose URDF is not installed; neither an existing file nor a name
            (with the closest names as suggestions).
    """
    text = os.fspath(robot)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    path = Path(text).expanduser()
    try:
        exists = path.exists()
    except OSError:  # a name too long for a path (Path.exists raises for ENAMETOOLONG): not a file, maybe a name
        exists = False
    if text and exists and not (path.is_dir() and lookup(text) is not None):
        if path.is_dir():
            raise ScrewError(f"{text} is a directory, not a URDF file")
        return path, _entry_for_path(path)
    entry = lookup(text)
    if entry is not None:
        return entry.path, entry
    _raise_unknown(text)


def _entry_for_path(path: Path) -> RobotEntry | None:
    """The entry whose file ``path`` is, if it lies in one of the two robot directories (no table read else)."""
    try:
        target = path.resolve()
    except OSError:
        return None
    for source, base in ((BUNDLED, robots_dir()), (EXAMPLE_ROBOT_DATA, example_robot_data_dir())):
        if base is None:
            continue
        try:
            rel = target.relative_to(base.resolve()).as_posix()
        except (ValueError, OSError):
            continue
        for row in _rows():
            if row.source == source and row.relpath == rel:
                return _anchor(row, base if source == EXAMPLE_ROBOT_DATA else None)
    return None


def _raise_unknown(text: str) -> NoReturn:
    key = _normalise(text)
    row = next((r for r in _rows() if r.name == key), None)
    if row is not None:
        # The name is ours but its file is not on disk: say what to install.
        if row.source == EXAMPLE_ROBOT_DATA and example_robot_data_dir() is None:
            raise ScrewError(
                f"robot '{row.name}' comes from example-robot-data, which is not installed: "
                "pip install example-robot-data"
            )
        where = _anchor(row, example_robot_data_dir())
        raise ScrewError(f"robot '{row.name}': its URDF {where.path if where else row.relpath} is missing")
    if _looks_like_path(text):
        raise ScrewError(f"no such file '{text}'")
    matches = close_matches(text)
    hint = f"; did you mean {_or_list(matches)}?" if matches else ""
    raise ScrewError(f"no such file or robot name '{text}'{hint} (screw robots lists the names)")

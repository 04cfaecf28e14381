"""Where a URDF's bytes come from: a path, a robot name from ``screw robots``, or standard input.

The only module that reads a URDF source; everything after it works on the bytes in a :class:`Source`.
"""

from __future__ import annotations

import hashlib
import os
import sys
from dataclasses import dataclass

from .errors import ScrewError

MAX_BYTES = 64 * 1024 * 1024  # the largest URDF we read; real ones are well under 1 MB


@dataclass(frozen=True)
class Source:
    """The bytes of a URDF and where they came from."""

    data: bytes
    label: str  # for messages: the path, or "<stdin>"
    name: str | None  # the robot name it was asked by, if any
    default_tip: str | None
    path: str | None

    @property
    def digest(self) -> str:
        return hashlib.sha256(self.data).hexdigest()


def read_source(robot) -> Source:
    """Read a URDF given as a path, a robot name or ``"-"`` (standard input)."""
    if robot is None or (isinstance(robot, str) and not robot.strip()):
        raise ScrewError("no robot given: pass a URDF path, a robot name (screw robots lists them) or - for stdin")
    robot = os.fspath(robot)
    if robot == "-":
        data = sys.stdin.buffer.read(MAX_BYTES + 1)
        if len(data) > MAX_BYTES:
            raise ScrewError(f"<stdin>: larger than {MAX_BYTES // (1024 * 1024)} MiB; not a URDF this tool reads")
        if not data.strip():
            raise ScrewError("<stdin>: empty input; pipe a URDF in, e.g. xacro robot.xacro | screw fk - ...")
        return Source(data, "<stdin>", None, None, None)
    if os.path.exists(robot):
        path, entry = robot, None
        if os.path.isdir(robot):
            raise ScrewError(f"{robot} is a directory, not a URDF file")
    else:
        from .robots import resolve

        path, entry = resolve(robot)
    # A name says more than its site-packages path; a path the user typed is shown as typed.
    label = entry.name if entry is not None and robot == entry.name else str(path)
    try:
        size = os.path.getsize(path)
        if size > MAX_BYTES:
            raise ScrewError(f"{label}: {size} bytes is larger than {MAX_BYTES // (1024 * 1024)} MiB; not a URDF")
        with open(path, "rb") as f:
            data = f.read()
    except IsADirectoryError:
        raise ScrewError(f"{label} is a directory, not a URDF file") from None
    except PermissionError:
        raise ScrewError(f"{label}: permission denied") from None
    except OSError as e:
        raise ScrewError(f"{label}: cannot read: {e.strerror or e}") from None
    if not data.strip():
        raise ScrewError(f"{label}: the file is empty")
    return Source(data, label, entry.name if entry else None, entry.tip if entry else None, str(path))

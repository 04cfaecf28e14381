"""Where a URDF's bytes come from: a path, a robot name from ``screw robots``, or standard input.

A ``.xacro`` file, or any source holding xacro elements, is expanded with xacro here (:mod:`.xacro`): the
bytes of a :class:`Source` are always a URDF.

The only module that reads a URDF source; everything after it works on the bytes in a :class:`Source`. Every
read is bounded: at most :data:`MAX_BYTES` plus one byte is read, and more is refused, so ``/dev/zero`` or an
endless pipe on standard input ends at once. A path must name a regular file: devices, FIFOs and sockets are
refused before they are opened for reading (a FIFO would block, a device never end); pipe them in as standard
input instead (``screw info - < fifo``), where the bound applies.
"""

from __future__ import annotations

import errno
import os
import stat
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field

from .._deferred import deferred
from ..errors import ScrewError

robots = deferred("screwcli.model.robots")  # deferred (screwcli/_deferred.py): a path needs no names table, ~5 ms

MAX_BYTES = 64 * 1024 * 1024  # the largest URDF we read; real ones are well under 1 MB
_MIB = MAX_BYTES // (1024 * 1024)


@dataclass(frozen=True)
class Source:
    """The bytes of a URDF and where they came from."""

    data: bytes
    label: str  # for messages: the path, or "<stdin>"
    name: str | None  # the robot name it was asked by, if any
    default_tip: str | None
    path: str | None
    xacro: bool = False  # expanded with xacro (model/xacro.py): data is the expanded URDF, lines are its own
    stray_xacro: str | None = None  # "<xacro:property> at line 3": xacro in a file not named .xacro
    # expanded: {line of data: (file, line)} where the element starting that line was written (xacro.expand_mapped)
    xacro_lines: Mapping[int, tuple[str, int]] | None = field(default=None, compare=False, hash=False, repr=False)


def file_kind(mode: int) -> str:
    """What a file that is not a regular file is, for messages: ``"a FIFO (named pipe)"``, ``"a socket"``, ..."""
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def read_bounded(read, label: str, limit: int = MAX_BYTES) -> bytes:
    """Read with ``read(size)`` until end of file, at most ``limit`` bytes; more is a ScrewError."""
    chunks, size = [], 0
    while size <= limit:
        b = read(min(1 << 20, limit + 1 - size))
        if not b:
            break
        chunks.append(b)
        size += len(b)
    if size > limit:
        raise ScrewError(f"{label}: larger than {limit // (1024 * 1024)} MiB; not a URDF this tool reads")
    return b"".join(chunks)


def _stdin() -> bytes:
    stdin = sys.stdin
    if stdin is None:
        raise ScrewError("standard input is closed; pipe a URDF in, e.g. xacro robot.xacro | screw fk - ...")
    binary = getattr(stdin, "buffer", None)
    try:
        if binary is not None:
            return read_bounded(binary.read, "<stdin>")
        return read_bounded(lambda n: stdin.read(n).encode("utf-8", "surrogateescape"), "<stdin>")
    except (OSError, ValueError) as e:  # a closed or unreadable descriptor
        if isinstance(e, ScrewError):
            raise
        raise ScrewError(f"<stdin>: cannot read standard input: {getattr(e, 'strerror', None) or e}") from None


def _file(path, label: str) -> bytes:
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise ScrewError(_not_regular(label, st.st_mode))
        if st.st_size > MAX_BYTES:
            raise ScrewError(f"{label}: {st.st_size} bytes is larger than {_MIB} MiB; not a URDF")
        flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
        fd = os.open(path, flags | getattr(os, "O_BINARY", 0))
    except OSError as e:
        raise cannot_read(label, e) from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):  # replaced between the stat and the open
            raise ScrewError(_not_regular(label, mode))
        return read_bounded(lambda n: os.read(fd, n), label)
    except OSError as e:
        raise ScrewError(f"{label}: cannot read: {e.strerror or e}") from None
    finally:
        os.close(fd)


def shown(path: str, most: int = 120) -> str:
    """``path`` for a message: as typed, or its start and end around an ellipsis when longer than ``most``."""
    path = str(path)
    if len(path) <= most:
        return path
    return f"{path[: most - 40]}...{path[-30:]} ({len(path)} characters)"


def cannot_read(label: str, e: OSError, what: str = "a URDF file") -> ScrewError:
    """The one-line error for an OSError while opening or reading ``label`` (``what`` it should have been)."""
    if isinstance(e, FileNotFoundError):
        return ScrewError(f"{label}: no such file")
    if isinstance(e, IsADirectoryError):
        return ScrewError(f"{label} is a directory, not {what}")
    if isinstance(e, PermissionError):
        return ScrewError(f"{label}: permission denied")
    if e.errno == errno.ENAMETOOLONG:
        return ScrewError(f"{label}: cannot read: the file name is too long for the file system")
    if e.errno == errno.ELOOP:
        return ScrewError(f"{label}: cannot read: a loop of symbolic links")
    return ScrewError(f"{label}: cannot read: {e.strerror or e}")


def _not_regular(label: str, mode: int) -> str:
    kind = file_kind(mode)
    if kind == "a directory":
        return f"{label} is a directory, not a URDF file"
    return f"{label} is {kind}, not a regular file; pipe it in as standard input instead: screw ... - < {label}"


def read_source(robot) -> Source:
    """Read a URDF given as a path, a robot name or ``"-"`` (standard input), at most :data:`MAX_BYTES`; a
    :class:`Source` already read is returned as it is (standard input is read once)."""
    if isinstance(robot, Source):
        return robot
    if robot is None or (isinstance(robot, str) and not robot.strip()):
        raise ScrewError("no robot given: pass a URDF path, a robot name (screw robots lists them) or - for stdin")
    robot = os.fspath(robot)
    if robot == "-":
        data = _stdin()
        if not data.strip():
            raise ScrewError("<stdin>: empty input; pipe a URDF in, e.g. xacro robot.xacro | screw fk - ...")
        return _expanded(Source(data, "<stdin>", None, None, None))
    try:
        os.stat(robot)
        err = None
    except (OSError, ValueError) as e:  # ValueError: a NUL in the name
        err = e
    if err is None and not (os.path.isdir(robot) and robots.lookup(robot) is not None):
        path, entry = robot, None  # an existing file wins over a name; a directory never hides one
    elif isinstance(err, OSError) and err.errno not in (errno.ENOENT, errno.ENOTDIR) and robots.lookup(robot) is None:
        # a path that exists but cannot be reached (ENAMETOOLONG, ELOOP, EACCES): say why, not "no such file"
        raise cannot_read(shown(robot), err)
    else:
        path, entry = robots.resolve(robot)
    # A name says more than its site-packages path; a path the user typed is shown as typed.
    label = entry.name if entry is not None and robot == entry.name else str(path)
    data = _file(path, label)
    if not data.strip():
        raise ScrewError(f"{label}: the file is empty")
    return _expanded(Source(data, label, entry.name if entry else None, entry.tip if entry else None, str(path)))


def _expanded(src: Source) -> Source:
    """``src`` expanded with xacro when it is a ``.xacro`` file or holds xacro (screwcli/model/xacro.py)."""
    if b"xacro:" not in src.data and not (src.path and src.path.lower().endswith(".xacro")):
        return src  # no xacro directive can be in it (xacro.wanted): a plain URDF never imports xacro.py
    from . import xacro

    if not xacro.wanted(src.data, src.path):
        return src
    stray = None if src.path and src.path.lower().endswith(".xacro") else xacro.stray(src.data)
    data, lines = xacro.expand_mapped(src.data, src.label, src.path)
    return Source(data, src.label, src.name, src.default_tip, src.path, xacro=True, stray_xacro=stray,
                  xacro_lines=lines)

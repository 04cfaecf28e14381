"""Joint values from the command line: positional Q, ``--set NAME=VALUE``, ``--home`` and ``--input`` files.

Text in, arrays of variables in radians and metres out (degrees are converted here, at the boundary); every
failure is a :class:`~screwcli.ScrewError` naming the value, the joint and, for files, the line.

A value is a strict number (ASCII decimal, :func:`screwcli.model.parse.number`: no ``1_0``, no other scripts' digits,
nothing non-finite) or a ``pi`` expression (:func:`screwcli.model.parse.expression`: ``-pi/2``, ``2*pi/3``, ``3pi/4``),
in radians; with ``--deg`` a revolute value is in degrees and a ``pi`` expression is refused there. ``--input``
files are UTF-8 (a byte-order mark is skipped), read a line at a time with lines of at most :data:`MAX_LINE`
bytes, so ``--input /dev/zero`` ends with an error at line 1 instead of filling memory.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import NamedTuple

import numpy as np

from ..constants import CHUNK, MAX_MAGNITUDE
from ..errors import ScrewError, did_you_mean
from ..model.parse import expression, is_expression

MAX_LINE = 1024 * 1024  # bytes per --input line (a row of 1,000 joint values is about 25 kB)
BOM = b"\xef\xbb\xbf"


DEGREE = "°"


def degrees_sign(text: str, what: str, deg: bool, prismatic: bool = False) -> str:
    """``text`` without a trailing ``°``, which is accepted only where ``--deg`` reads degrees."""
    if not text.endswith(DEGREE):
        return text
    if prismatic:
        raise ScrewError(f"{what}: {text!r} is in degrees, but the joint is prismatic (metres)")
    if not deg:
        raise ScrewError(f"{what}: {text!r} is in degrees, but values are radians without --deg: degrees? add --deg")
    return text[: -len(DEGREE)]


def _value(text: str, what: str, radians: bool = True, deg: bool = False) -> float:
    """One joint value: a strict number or, where the value is in radians (or metres), a pi expression; within
    ±MAX_MAGNITUDE (the bound on lengths and joint values, docs/limits.md); a trailing ``°`` where ``deg``
    reads the value in degrees (``radians`` False)."""
    text = degrees_sign(text, what, deg, prismatic=radians and deg)
    if not radians and "pi" in text:
        raise ScrewError(f"{what}: {text!r} is in radians, but --deg reads degrees: write {_in_degrees(text)}")
    x = expression(text, what)
    if abs(x) > MAX_MAGNITUDE:
        raise ScrewError(f"{what}: {text} is beyond ±{MAX_MAGNITUDE:g}, the largest joint value screw takes (metres "
                         "or radians; no robot is that large)")
    return x


joint_value = _value  # public: the other commands' joint values and angles (ik --q0, --rpy) read as Q's


def in_radians(chain, deg: bool) -> list[bool]:
    """Per variable, whether its values are read in radians or metres (so a pi expression may be used)."""
    return _radians(chain, deg)


def _in_degrees(text: str) -> str:
    try:
        return f"{math.degrees(expression(text)):.10g}"
    except ScrewError:
        return "a number of degrees"


def _radians(chain, deg: bool) -> list[bool]:
    """Per variable, whether its values are read in radians or metres (so a pi expression may be used)."""
    return [not deg or k == "prismatic" for k in chain.variable_kinds]


def _expected(chain) -> str:
    names = ", ".join(chain.joint_names) if chain.n else "none"
    return f"{chain.n} joint value{'' if chain.n == 1 else 's'} ({names})"


def unit_scale(chain, deg: bool) -> np.ndarray:
    """Per variable, the factor from input units to radians/metres: ``pi/180`` for revolute values with --deg."""
    revolute = np.array([k != "prismatic" for k in chain.variable_kinds], dtype=bool)
    return np.where(revolute & deg, np.pi / 180.0, 1.0)


def variable_index(chain, name: str, what: str) -> int:
    """Index of the variable ``name``, or a ScrewError with close matches (and the master of a mimic joint)."""
    if name in chain.joint_names:
        return chain.joint_names.index(name)
    chains = getattr(chain, "chains", (chain,))  # a MultiChain: its variables are the union of its chains'
    for c in chains:
        for j in c.joints:
            if j.name == name and j.mimic is not None:
                master = c.joint_names[j.variable]
                raise ScrewError(f"{what}: joint {name!r} mimics {master!r}; set {master} instead")
    which = (f"the chain {chain.base} -> {chain.tip}" if len(chains) == 1 else
             f"the chains {chain.base} -> {', '.join(c.tip for c in chains)}")
    raise ScrewError(
        f"{what}: {name!r} is not a joint of {which}"
        f"{did_you_mean(name, chain.joint_names)}"
        f" (joints: {', '.join(chain.joint_names) or 'none'})"
    )


def assignments_by_name(chain, assignments, deg: bool) -> dict[str, float]:
    """``--set NAME=VALUE`` options as ``{variable: value}`` in input units, checked: known names (close matches
    and the master of a mimic joint otherwise), each set once, finite numbers or pi expressions (not with
    ``deg`` for a revolute joint)."""
    radians = dict(zip(chain.joint_names, _radians(chain, deg), strict=True))
    out: dict[str, float] = {}
    for a in assignments:
        name, sep, text = a.partition("=")
        name = name.strip()
        if not sep or not name:
            example = chain.joint_names[0] if chain.n else "joint"
            raise ScrewError(f"--set {a!r}: expected NAME=VALUE, e.g. --set {example}=0.5")
        name = chain.joint_names[variable_index(chain, name, f"--set {a}")]
        if name in out:
            raise ScrewError(f"--set: joint {name!r} is set twice")
        out[name] = _value(text.strip(), f"--set {name}", radians[name], deg)
    return out


def from_arguments(chain, values, assignments, home: bool, deg: bool) -> np.ndarray:
    """One configuration ``(n,)`` from positional values, ``--set`` assignments and ``--home``.

    Positional values (exactly n of them) or ``--home`` give the start; ``--set`` overrides by name. Without
    either, every variable must be set by name.
    """
    if values and home:
        raise ScrewError("give joint values or --home, not both")
    q = np.full(chain.n, np.nan)
    if values:
        if len(values) != chain.n:
            raise ScrewError(f"expected {_expected(chain)}, got {len(values)}")
        radians = _radians(chain, deg)
        for i, (name, text) in enumerate(zip(chain.joint_names, values, strict=True)):
            q[i] = _value(text, f"value {i + 1} for {name}", radians[i], deg)
    elif home or chain.n == 0:
        q[:] = 0.0
    elif not assignments:
        raise ScrewError(
            f"no joint values: give {_expected(chain)}, or --home for the home configuration, "
            "or --set NAME=VALUE, or --input FILE"
        )
    for name, x in assignments_by_name(chain, assignments, deg).items():
        q[chain.joint_names.index(name)] = x
    missing = [n for n, x in zip(chain.joint_names, q, strict=True) if np.isnan(x)]
    if missing:
        raise ScrewError(
            f"no value for {', '.join(missing)}: set {'it' if len(missing) == 1 else 'them'} with --set NAME=VALUE, "
            "or add --home to start from zero"
        )
    return q * unit_scale(chain, deg)


class Rows(NamedTuple):
    """A chunk of configurations read from a file: ``q`` ``(k, n)`` in radians/metres, and their line numbers."""

    q: np.ndarray
    lines: tuple[int, ...]
    start: int  # index of the first configuration of the chunk in the whole input


def read_rows(stream, label: str, chain, deg: bool, chunk: int | None = None, progress=None, *, first_line: int = 0,
              reading: Reading | None = None, part: bool = False) -> Generator[Rows, None, None]:
    """Configurations from a stream, ``chunk`` at a time.

    One configuration per line, values separated by commas or whitespace; blank lines and lines starting
    with ``#`` are skipped. An optional first row of joint names (in any order) says which column is which.
    A binary stream is read as UTF-8, with a byte-order mark skipped; a line longer than :data:`MAX_LINE`
    bytes, bytes that are not UTF-8 and values that are not numbers are errors naming their line. The rows
    read before an error are yielded first, so a caller prints every row above the bad line.

    Args:
        stream: a binary stream (or a text stream), read with ``readline``.
        label: the file's name, for messages.
        chain: the chain whose variables the rows hold.
        deg: revolute values are in degrees.
        chunk: rows per yielded chunk (default ``CHUNK``).
        progress: optional callable, given the number of bytes (characters, for text) consumed after each chunk.
        first_line: the number of the line before the stream's first (a part of a file, ``--dask``).
        reading: what the file's first row decided (:class:`Reading`), for a part that starts after it; the
            caller's own ``Reading`` is filled in (and can be read after) when the stream holds that row.
        part: the stream is a part of a file (:mod:`screwcli.cli.spread`): no rows in it is not an error.
    """
    chunk = CHUNK if chunk is None else chunk
    scale = unit_scale(chain, deg)
    width = chain.n
    state = Reading(chain, deg, label) if reading is None else reading
    buf: list[list[float]] = []
    lines: list[int] = []
    total = 0
    consumed = 0
    failure = None
    readline = stream.readline
    lineno = first_line
    while True:
        try:
            raw = readline(MAX_LINE + 1)
        except UnicodeDecodeError:  # a text stream
            failure = ScrewError(f"{label}, line {lineno + 1}: not UTF-8 text; expected joint values, one per line")
            break
        except (OSError, ValueError) as e:  # an I/O error, or a stream closed under us
            failure = ScrewError(f"{label}, line {lineno + 1}: cannot read: {getattr(e, 'strerror', None) or e}")
            break
        if not raw:
            break
        lineno += 1
        consumed += len(raw)
        try:
            text = _decode(raw, lineno, label)
            if not text or text[0] == "#":
                continue
            if state.sep is False:
                state.start(text, lineno, consumed - len(raw))
                if state.order is not None:
                    continue
            fields = state.split(text)
            if len(fields) != width:
                raise ScrewError(f"{label}, line {lineno}: expected {_expected(chain)}, got {len(fields)}")
            try:
                row = [float(f) for f in fields]
                fast = (text.isascii() and "_" not in text and math.isfinite(sum(row))
                        and abs(max(row, key=abs, default=0.0)) <= MAX_MAGNITUDE)
            except ValueError:
                fast = False
            if not fast:  # the strict parser decides, and names the column
                row = [state.value(f, c, lineno) for c, f in enumerate(fields)]
        except ScrewError as e:
            failure = e
            break
        buf.append(row)
        lines.append(lineno)
        if len(buf) >= chunk:
            yield _rows(buf, lines, state.order, scale, total, width)
            total += len(buf)
            buf, lines = [], []
            if progress is not None:
                progress(consumed)
    if buf:
        yield _rows(buf, lines, state.order, scale, total, width)
        total += len(buf)
    if failure is not None:
        raise failure
    if progress is not None:
        progress(consumed)
    if total == 0 and not part:
        raise ScrewError(f"{label}: no configurations found; write one per line, e.g. {' '.join(['0'] * chain.n)}")


def _decode(raw, lineno: int, label: str) -> str:
    """One line as text, stripped; a line longer than MAX_LINE, or not UTF-8, is an error naming it."""
    if len(raw) > MAX_LINE and raw[-1:] not in (b"\n", "\n"):
        raise ScrewError(f"{label}, line {lineno}: longer than {MAX_LINE} bytes; expected joint values, one "
                         "configuration per line")
    if isinstance(raw, bytes):
        if lineno == 1 and raw.startswith(BOM):
            raw = raw[len(BOM):]
        try:
            raw = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise ScrewError(f"{label}, line {lineno}: not UTF-8 text (byte 0x{raw[e.start]:02x} at column "
                             f"{e.start + 1}); expected joint values, one per line") from None
    elif lineno == 1 and raw.startswith("\ufeff"):
        raw = raw[1:]
    return raw.strip()


class Reading:
    """What the first row of an --input file decides: the separator and, with a header, the column order.

    ``offset`` is where that row starts in the stream (bytes, or characters of a text stream), None before it.
    :meth:`decided` makes one for a part of the file that starts after that row (``--dask``).
    """

    def __init__(self, chain, deg: bool, label: str):
        self.chain, self.label = chain, label
        self.radians, self.deg = _radians(chain, deg), deg
        self.sep: str | None | bool = False  # False: not decided yet
        self.order: list[int] | None = None  # column -> variable, from a header
        self.offset: int | None = None

    @classmethod
    def decided(cls, chain, deg: bool, label: str, sep: str | None, order: list[int] | None) -> Reading:
        r = cls(chain, deg, label)
        r.sep, r.order = sep, order
        return r

    def start(self, text: str, lineno: int, offset: int | None = None) -> None:
        self.offset = offset
        self.sep = "," if "," in text else None
        fields = self.split(text)
        if not all(is_expression(f.removesuffix(DEGREE)) for f in fields):
            self.order = _header(fields, self.chain, self.label, lineno)

    def split(self, text: str) -> list[str]:
        if isinstance(self.sep, str):  # (never True: False until decided, then "," or None)
            return [f.strip().strip('"').strip("'").strip() for f in text.split(self.sep)]
        return text.split()

    def value(self, text: str, column: int, lineno: int) -> float:
        var = self.order[column] if self.order is not None else column
        what = f"{self.label}, line {lineno}, column {column + 1} ({self.chain.joint_names[var]})"
        return _value(text, what, self.radians[var], self.deg)


def _header(fields, chain, label: str, lineno: int) -> list[int]:
    where = f"{label}, line {lineno} (header)"
    order = []
    for f in fields:
        i = variable_index(chain, f, where)
        if i in order:
            raise ScrewError(f"{where}: joint {f!r} appears twice")
        order.append(i)
    missing = [n for i, n in enumerate(chain.joint_names) if i not in order]
    if missing:
        raise ScrewError(f"{where}: no column for {', '.join(missing)}")
    return order


def _rows(buf, lines, order, scale, start, n) -> Rows:
    a = np.array(buf, dtype=float).reshape(len(buf), n)
    if order is not None:
        q = np.empty_like(a)
        q[:, order] = a
        a = q
    return Rows(a * scale, tuple(lines), start)

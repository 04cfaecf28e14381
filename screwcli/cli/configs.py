"""Joint values from the command line: positional Q, ``--set NAME=VALUE``, ``--home`` and ``--input`` files.

Text in, arrays of variables in radians and metres out (degrees are converted here, at the boundary); every
failure is a :class:`~screwcli.ScrewError` naming the value, the joint and, for files, the line.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np

from ..constants import CHUNK
from ..errors import ScrewError


def _number(text: str, what: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise ScrewError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(x):
        raise ScrewError(f"{what}: {text} is not a finite number")
    return x


def _close(name: str, options) -> str:
    near = difflib.get_close_matches(name, list(options), n=3)
    return f"; did you mean {', '.join(near)}?" if near else ""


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
    for j in chain.joints:
        if j.name == name and j.mimic is not None:
            master = chain.joint_names[j.variable]
            raise ScrewError(f"{what}: joint {name!r} mimics {master!r}; set {master} instead")
    raise ScrewError(
        f"{what}: {name!r} is not a joint of the chain {chain.base} -> {chain.tip}{_close(name, chain.joint_names)}"
        f" (joints: {', '.join(chain.joint_names) or 'none'})"
    )


def assignments_by_name(chain, assignments) -> dict[str, float]:
    """``--set NAME=VALUE`` options as ``{variable: value}`` in input units, checked: known names (close matches
    and the master of a mimic joint otherwise), each set once, finite numbers."""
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
        out[name] = _number(text.strip(), f"--set {name}")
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
        for i, (name, text) in enumerate(zip(chain.joint_names, values, strict=True)):
            q[i] = _number(text, f"value {i + 1} for {name}")
    elif home or chain.n == 0:
        q[:] = 0.0
    elif not assignments:
        raise ScrewError(
            f"no joint values: give {_expected(chain)}, or --home for the home configuration, "
            "or --set NAME=VALUE, or --input FILE"
        )
    for name, x in assignments_by_name(chain, assignments).items():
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


def read_rows(stream, label: str, chain, deg: bool, chunk: int | None = None, progress=None) -> Iterator[Rows]:
    """Configurations from a text stream, ``chunk`` at a time.

    One configuration per line, values separated by commas or whitespace; blank lines and lines starting
    with ``#`` are skipped. An optional first row of joint names (in any order) says which column is which.

    Args:
        stream: a text stream.
        label: the file's name, for messages.
        chain: the chain whose variables the rows hold.
        deg: revolute values are in degrees.
        chunk: rows per yielded chunk (default ``CHUNK``).
        progress: optional callable, given the number of characters consumed after each chunk.
    """
    chunk = CHUNK if chunk is None else chunk
    scale = unit_scale(chain, deg)
    names = chain.joint_names
    order = None  # column -> variable permutation, from a header
    sep: str | None = None
    decided = False
    width = chain.n
    buf: list[list[float]] = []
    lines: list[int] = []
    total = 0
    consumed = 0
    for lineno, raw in enumerate(stream, start=1):
        consumed += len(raw)
        text = raw.strip()
        if not text or text.startswith("#"):
            continue
        if not decided:
            sep = "," if "," in text else None
        fields = [f.strip().strip('"').strip("'") for f in text.split(sep)] if sep else text.split()
        if not decided:
            decided = True
            if not all(_is_number(f) for f in fields):
                order = _header(fields, chain, label, lineno)
                continue
        if len(fields) != width:
            raise ScrewError(f"{label}, line {lineno}: expected {_expected(chain)}, got {len(fields)}")
        row = []
        for c, f in enumerate(fields):
            joint = names[order[c]] if order is not None else names[c]
            row.append(_number(f, f"{label}, line {lineno}, column {c + 1} ({joint})"))
        buf.append(row)
        lines.append(lineno)
        if len(buf) >= chunk:
            yield _rows(buf, lines, order, scale, total, chain.n)
            total += len(buf)
            buf, lines = [], []
            if progress is not None:
                progress(consumed)
    if buf:
        yield _rows(buf, lines, order, scale, total, chain.n)
        total += len(buf)
    if progress is not None:
        progress(consumed)
    if total == 0:
        raise ScrewError(f"{label}: no configurations found; write one per line, e.g. {' '.join(['0'] * chain.n)}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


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

"""One renderer per output format, behind one small protocol (after pip-audit's formats).

A renderer (:class:`Renderer`) is made once per command run by :func:`get`, is handed results (the records of
:mod:`screwcli.cli.results`) one chunk at a time through :meth:`Renderer.render`, and is closed at the end.
Formats:

- ``table``: rich tables for people (colour on a terminal, none when piped or with ``NO_COLOR``);
- ``json``: one JSON object per configuration and line, full double precision, no nan or inf;
- ``csv``: a header row and one row per configuration, full precision, radians and metres;
- ``github``: GitHub Actions annotations, one per finding (:mod:`.ci`, also the JUnit report of ``--junit``);
- for ``screw export``: ``mr`` (text to read), ``json`` and ``python`` (numpy code to paste).

The modules below this package never import it (they import :mod:`.base`), and none imports one that imports it
back: :func:`get` is the only place that picks a module, and tests/test_layers.py checks there are no circles.
"""

from __future__ import annotations

import importlib
from typing import IO

from .base import Renderer

__all__ = ["FORMATS", "Renderer", "get"]

# format -> (module, class), for every command; (command, format) -> (module, class) where a command has its own.
# The one deferred import of the renderers: only the chosen format's module is imported, so JSON and CSV never
# import rich (~25 ms of a warm call).
FORMATS = {"table": ("table", "TableRenderer"), "json": ("jsonout", "JsonRenderer"), "csv": ("csvout", "CsvRenderer"),
           "github": ("ci", "GithubRenderer")}
_OWN: dict[tuple[str | None, str], tuple[str, str]] = {
    ("diff", "table"): ("difftable", "DiffTable"),
    ("diff", "json"): ("diff_data", "DiffJson"),
    ("diff", "csv"): ("diff_data", "DiffCsv"),
    ("ik", "table"): ("iktable", "IkTable"),
    ("ik", "json"): ("ik_data", "IkJson"),
    ("ik", "csv"): ("ik_data", "IkCsv"),
    ("export", "mr"): ("mr", "ExportRenderer"),
    ("export", "json"): ("mr", "ExportRenderer"),
    ("export", "python"): ("mr", "ExportRenderer"),
}


def get(fmt: str, out: IO[str] | None = None, *, precision: int = 4, deg: bool = False, console=None,
        command: str | None = None, **options) -> Renderer:
    """The renderer for ``fmt`` (``"table"``, ``"json"`` or ``"csv"``; ``screw export``'s ``"mr"``, ``"json"``,
    ``"python"``).

    Args:
        fmt: the format.
        out: the stream to write (default: standard output at the time of writing).
        precision: digits after the decimal point (tables only).
        deg: show revolute values and angles in degrees (tables only; JSON and CSV are always radians).
        console: a rich Console for tables (tests pass a fixed-width, colourless one).
        command: a command with renderers of its own (``diff``, ``ik``, ``export``); None for the others.
        options: what that command's renderers take (``ik``: ``chain``, ``position_only``, ``tol``).
    """
    where = _OWN.get((command, fmt)) or FORMATS.get(fmt)
    if where is None:
        raise ValueError(f"unknown format {fmt!r}")
    module, name = where
    cls = getattr(importlib.import_module(f".{module}", __name__), name)
    if command == "export":
        options = {**options, "style": fmt}
    extra = {"console": console} if fmt == "table" else {}
    return cls(out, precision=precision, deg=deg, **extra, **options)

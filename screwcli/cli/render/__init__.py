"""One renderer per output format, behind one small interface (after pip-audit's formats).

A renderer is made once per command run, is handed results (:mod:`screwcli.cli.results`) one chunk at a time
through :meth:`Renderer.render`, and is closed at the end. Formats:

- ``table``: rich tables for people (colour on a terminal, none when piped or with ``NO_COLOR``);
- ``json``: one JSON object per configuration and line, full double precision, no nan or inf;
- ``csv``: a header row and one row per configuration, full precision, radians and metres.
"""

from __future__ import annotations

import importlib
import sys
from typing import IO

# format -> (module, class). The one deferred import of the renderers: only the chosen format's module is
# imported, so JSON and CSV never import rich (~25 ms of a warm call).
FORMATS = {"table": ("table", "TableRenderer"), "json": ("jsonout", "JsonRenderer"), "csv": ("csvout", "CsvRenderer")}


class Renderer:
    """Formats results onto a text stream. Subclasses implement one method per command."""

    def __init__(self, out: IO[str] | None = None, *, precision: int = 4, deg: bool = False):
        self._out = out
        self.precision = precision
        self.deg = deg

    @property
    def out(self) -> IO[str]:
        return self._out if self._out is not None else sys.stdout

    def render(self, result) -> None:
        """Render one result (a whole answer, or one chunk of a batch)."""
        getattr(self, result.command)(result)

    def close(self) -> None:
        """Finish the output (tables of a batch are printed here)."""

    def robots(self, result) -> None:
        raise NotImplementedError

    def info(self, result) -> None:
        raise NotImplementedError

    def tree(self, result) -> None:
        raise NotImplementedError

    def check(self, result) -> None:
        raise NotImplementedError

    def fk(self, result) -> None:
        raise NotImplementedError

    def jacobian(self, result) -> None:
        raise NotImplementedError

    def singular(self, result) -> None:
        raise NotImplementedError

    def scan(self, result) -> None:
        raise NotImplementedError


def get(fmt: str, out: IO[str] | None = None, *, precision: int = 4, deg: bool = False, console=None) -> Renderer:
    """The renderer for ``fmt`` (``"table"``, ``"json"`` or ``"csv"``).

    Args:
        fmt: the format.
        out: the stream to write (default: standard output at the time of writing).
        precision: digits after the decimal point (tables only).
        deg: show revolute values and angles in degrees (tables only; JSON and CSV are always radians).
        console: a rich Console for tables (tests pass a fixed-width, colourless one).
    """
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}")
    module, name = FORMATS[fmt]
    cls = getattr(importlib.import_module(f".{module}", __name__), name)
    extra = {"console": console} if fmt == "table" else {}
    return cls(out, precision=precision, deg=deg, **extra)

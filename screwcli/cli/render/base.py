"""The renderer protocol: what every format's renderer (:mod:`screwcli.cli.render`) implements."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import IO

from ..messages import note


class Renderer:
    """Formats results onto a text stream. Subclasses implement one method per command."""

    def __init__(self, out: IO[str] | None = None, *, precision: int = 4, deg: bool = False):
        self._out = out
        self.precision = precision
        self.deg = deg
        self.say: Callable[[str], None] = note  # where a note about the output goes (stderr; a task keeps it)

    @property
    def out(self) -> IO[str]:
        return self._out if self._out is not None else sys.stdout

    def render(self, result) -> None:
        """Render one result (a whole answer, or one chunk of a batch)."""
        getattr(self, result.command)(result)

    def render_tips(self, results) -> None:
        """Render the results of several tips for the same configurations (one result per tip, in order)."""
        for result in results:
            self.render(result)

    def close(self) -> None:
        """Finish the output (tables of a batch are printed here)."""

    # What a batch's first chunk decides (a table's columns, a CSV header written), for the tasks of a ``--dask``
    # run to render the rest of the file alike (screwcli/cli/spread.py): picklable, and applied before any row.
    def state(self):
        """What the rows rendered so far decided for the rows to come (None: nothing)."""
        return None

    def resume(self, state) -> None:
        """Render as if the rows that decided ``state`` (:meth:`state`) had been rendered, without their text."""

    def heading(self) -> str:
        """The text written above the first row of a batch (a table's header, a CSV header line), or ``""``."""
        return ""

    def unreadable(self, result) -> None:
        """A file ``screw check`` could not read: its one line is on stderr; only CI reports record it."""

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

    def diff(self, result) -> None:
        raise NotImplementedError

    def ik(self, result) -> None:
        raise NotImplementedError

    def export(self, result) -> None:
        raise NotImplementedError

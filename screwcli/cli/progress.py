"""A progress bar for long work (``--input`` files, scans): on standard error, only when it is a terminal."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # rich is imported only when a bar is drawn
    from rich.progress import Progress as Bar
    from rich.progress import TaskID


def wanted(stream=None) -> bool:
    """Whether to show progress on ``stream`` (standard error by default): only on a terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class Progress:
    """Reports progress out of ``total`` (None when unknown, e.g. a pipe); starts only at the second update.

    ``unit`` is ``"bytes"`` (characters of an ``--input`` file read) or ``"items"`` (configurations done).
    Used as a context manager; :meth:`update` is the ``progress`` callback of
    :func:`screwcli.cli.configs.read_rows`, and the object itself the ``progress(done, total)`` callback of
    :func:`screwcli.scan`. Does nothing unless :func:`wanted`.
    """

    def __init__(self, label: str, total: int | None, enabled: bool | None = None, unit: str = "bytes"):
        self.label = label
        self.total = total
        self.unit = unit
        self.enabled = wanted() if enabled is None else enabled
        self._bar: tuple[Bar, TaskID] | None = None  # and its task, once drawn
        self._updates = 0

    def __call__(self, done: int, total: int | None = None) -> None:
        if total is not None:
            self.total = total
        self.update(done)

    def update(self, consumed: int) -> None:
        if not self.enabled:
            return
        self._updates += 1
        if self._bar is None:
            if self._updates < 2 or (self.total is not None and consumed >= self.total):
                return  # short inputs finish before a bar is worth drawing
            from rich.console import Console
            from rich.progress import BarColumn, DownloadColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as Bar

            amount = DownloadColumn() if self.unit == "bytes" else MofNCompleteColumn()
            bar = Bar(
                TextColumn("{task.description}", markup=False), BarColumn(), amount, TimeRemainingColumn(),
                console=Console(stderr=True, markup=False, emoji=False), transient=True,
                redirect_stdout=False,  # the results go to standard output untouched (a file, a pipe)
            )
            bar.start()
            self._bar = (bar, bar.add_task(self.label, total=self.total))
        bar, task = self._bar
        bar.update(task, completed=consumed)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar[0].stop()
        return False

"""Warnings and errors on standard error: ``screw: warning: ...`` and ``screw: error: ...``, one line each.

Standard error is where screw talks to the person, never where its answer goes, so a standard error that
cannot be written (``2>/dev/full``, ``2>&-``, a closed terminal) changes nothing else: the first line that
cannot be written silences it for the rest of the run (its descriptor then points at /dev/null, so nothing
fails again at exit) and the run goes on with its output and exit code as before (docs/safety.md).
"""

from __future__ import annotations

import os
import re
import sys

import click

_stderr = {"dead": False}


def _silence_stderr() -> None:
    """Standard error failed: point its descriptor at /dev/null (what is buffered then drains there)."""
    _stderr["dead"] = True
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stderr.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # no descriptor (a test's captured stream): nothing to drain
        pass


def say(line: str) -> None:
    """Write one line to standard error, or nothing if it cannot be written (see above)."""
    stream = sys.stderr
    if stream is None or _stderr["dead"]:
        return
    try:
        click.echo(line, file=stream)  # click strips colour where stderr is not a terminal
    except (OSError, ValueError):  # full, closed or gone; ValueError: a closed file object
        _silence_stderr()


def label(word: str, colour: str) -> str:
    """``word`` in ``colour`` for a terminal; click strips the colour when stderr is not one, and NO_COLOR drops it."""
    if os.environ.get("NO_COLOR"):
        return word
    return click.style(word, fg=colour, bold=True)


def warn(message: str) -> None:
    say(f"screw: {label('warning:', 'yellow')} {message}")


def error(message: str) -> None:
    say(f"screw: {label('error:', 'red')} {message}")


# the library's parameters that are flags here; its messages write them as ``tip=LINK`` or ``(for tip)``
FLAGS = {"base": "--base", "tip": "--tip", "package": "--package", "xacro_arg": "--xacro-arg"}


def flag_words(message: str, param: str | None = None) -> str:
    """A library message in the CLI's words: ``tip=LINK`` becomes ``--tip LINK``, ``(for tip)`` ``(for --tip)``.

    With ``param`` (a :class:`ScrewError`'s), only that parameter is mapped; without, every one in ``FLAGS``.
    """
    for name in [param] if param in FLAGS else ([] if param else FLAGS):
        flag = FLAGS[name]
        message = re.sub(rf"\b{name}=", f"{flag} ", message)
        message = message.replace(f"(for {name})", f"(for {flag})")
    return message


def note(message: str) -> None:
    """A summary for the person at the terminal (``screw: ...``), on stderr so stdout stays data."""
    say(f"screw: {message}")

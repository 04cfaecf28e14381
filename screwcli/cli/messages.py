"""Warnings and errors on standard error: ``screw: warning: ...`` and ``screw: error: ...``, one line each."""

from __future__ import annotations

import os
import re

import click


def label(word: str, colour: str) -> str:
    """``word`` in ``colour`` for a terminal; click strips the colour when stderr is not one, and NO_COLOR drops it."""
    if os.environ.get("NO_COLOR"):
        return word
    return click.style(word, fg=colour, bold=True)


def warn(message: str) -> None:
    click.echo(f"screw: {label('warning:', 'yellow')} {message}", err=True)


def error(message: str) -> None:
    click.echo(f"screw: {label('error:', 'red')} {message}", err=True)


# the library's parameters that are flags here; its messages write them as ``tip=LINK`` or ``(for tip)``
FLAGS = {"base": "--base", "tip": "--tip"}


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
    click.echo(f"screw: {message}", err=True)

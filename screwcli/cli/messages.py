"""Warnings and errors on standard error: ``screw: warning: ...`` and ``screw: error: ...``, one line each."""

from __future__ import annotations

import click


def warn(message: str) -> None:
    click.echo(f"screw: warning: {message}", err=True)

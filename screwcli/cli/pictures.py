"""What the picture-making commands share, without matplotlib: the ``--size`` option and the output check.

:mod:`screwcli.cli.render.picture` (matplotlib) is imported only once a picture is to be drawn.
"""

from __future__ import annotations

import os

import click

from ..errors import ScrewError
from .values import Size

SUFFIXES = (".png", ".svg")


def check_output(path: str) -> str:
    """The format of an output file from its suffix (``png`` or ``svg``), or a ScrewError before any work."""
    suffix = os.path.splitext(str(path))[1].lower()
    if suffix not in SUFFIXES:
        raise ScrewError(f"{path}: the picture's file name must end in .png or .svg", param="output")
    if os.path.isdir(path):
        raise ScrewError(f"{path} is a directory; give a file name ending in .png or .svg", param="output")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ScrewError(f"{path}: no such directory {folder}", param="output")
    return suffix[1:]


def size_option(default: str):
    return click.option("--size", metavar="WxH", type=Size(100, 4000), default=default, show_default=True,
                        help="Picture size in pixels, each 100 to 4000.")

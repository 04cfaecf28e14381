"""``screw info --dot``: read the URDF once, build the chain to highlight, print the tree as DOT."""

from __future__ import annotations

import sys

import click

from ..errors import ScrewError
from ..model.loader import build_chain, read_tree
from ..model.source import read_source
from .messages import warn
from .render.dot import to_dot


def show(robot, base: str | None, tip: str | None) -> None:
    """Print the DOT of ``robot``'s tree (``render.dot``), the chain ``base -> tip`` highlighted.

    The tree is read without the model cache (its joints' axes as written are what the edges show).
    When neither ``base`` nor ``tip`` is given and the URDF has no default chain (several leaves), the whole
    tree is drawn with nothing highlighted and a warning says how to choose a chain.
    """
    src = read_source(robot)
    tree = read_tree(src)
    try:
        chain = build_chain(tree, base, tip, source=src.name or src.label, default_tip=src.default_tip)
    except ScrewError as e:
        if base is not None or tip is not None:
            raise
        warn(f"no chain highlighted ({e})")
        chain = None
    # to sys.stdout itself: click would re-encode an ASCII stream as UTF-8 rather than escape (docs/safety.md)
    click.echo(to_dot(tree, chain), nl=False, file=sys.stdout)

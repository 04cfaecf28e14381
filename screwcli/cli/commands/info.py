"""``screw info``: the chain's joints, twists, screws, limits and home pose; ``--dot``, its link tree as DOT."""

from __future__ import annotations

import sys

import click

from ...errors import ScrewError
from ...model.loader import URDFError, build_chain, read_tree
from ...model.source import read_source
from .. import results
from ..driver import load_chain, renderer
from ..messages import flag_words, warn
from ..options import JSON_ONE, ScrewCommand, chain_options, debug_option, output_options_for, robot_argument
from ..render.dot import to_dot


@click.command(cls=ScrewCommand)
@robot_argument
@chain_options
@click.option("--deg", is_flag=True, help="Show revolute limits and offsets in degrees.")
@click.option("--dot", is_flag=True, help="Print the link/joint tree as Graphviz DOT instead (chain highlighted).")
@output_options_for(JSON_ONE)
@debug_option
def info(robot, base, tip, deg, dot, as_json, as_csv, precision):
    """Show the chain: joints, twists, screws, limits, g_st(0), link tree.

    Per moving joint: its type, axis omega (v for a prismatic joint) and a point q on it, in base
    coordinates at home; its twist xi = (v, omega) = (-omega x q, omega); the pitch of that screw; and its
    limits. Then the tool pose at home g_st(0), and the URDF's link tree with the chain marked *.
    Without --tip on a robot whose tip is not obvious, the link tree and the candidate tips.

    \b
    Example:
      screw info panda
      screw info ur5 --tip tool0 --json
      screw info panda --dot | dot -Tsvg > panda_tree.svg
    """
    if dot:
        if as_json or as_csv:
            raise click.UsageError("--dot prints the tree as DOT: leave out --json and --csv")
        return _tree_dot(robot, base, tip)
    result: results.InfoResult | results.TreeResult
    try:
        result = results.info(load_chain(robot, base, tip))
    except URDFError as e:
        if e.code != "several_tips":
            raise
        result = results.tree(robot, base, e)  # no tip given and none obvious: show where to choose from
    r = renderer(as_json, as_csv, precision, deg)
    r.render(result)
    r.close()


def _tree_dot(robot, base: str | None, tip: str | None) -> None:
    """Print the DOT of ``robot``'s tree (``render.dot``), the chain ``base -> tip`` highlighted.

    The edges show its joints' axes as the URDF writes them.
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
        warn(f"no chain highlighted ({flag_words(str(e), getattr(e, 'param', None))})")  # --tip LINK, not tip=LINK
        chain = None
    # to sys.stdout itself: click would re-encode an ASCII stream as UTF-8 rather than escape (docs/safety.md)
    click.echo(to_dot(tree, chain), nl=False, file=sys.stdout)

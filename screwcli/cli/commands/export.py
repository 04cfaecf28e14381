"""``screw export``: the chain's screw axes and home pose for Modern Robotics users (parse, call, render)."""

from __future__ import annotations

import click

from ... import load
from ...analysis.export import modern_robotics
from .. import render
from ..options import ScrewCommand, chain_options, debug_option, robot_argument
from ..results import Exported
from ..values import Count

FORMATS = ("mr", "json", "python")


@click.command("export", cls=ScrewCommand)
@robot_argument
@click.option("--format", "fmt", type=click.Choice(FORMATS), default="mr", show_default=True,
              help="mr: text to read; json: the arrays; python: numpy code to paste.")
@chain_options
@click.option("--precision", type=Count(0, 17), default=4, show_default=True,
              help="Digits after the decimal point (mr only; json and python carry full precision).")
@debug_option
def export(robot, fmt, base, tip, precision):
    """Slist, Blist and M for Modern Robotics (Lynch & Park).

    Screw axes are Modern Robotics' S = (omega, v), angular first (screw's own twists are (v, omega)),
    one column per joint: T(theta) = FKinSpace(M, Slist, theta) = FKinBody(M, Blist, theta). M is the
    tool pose at theta = 0 (g_st(0)); Slist holds the axes in the space frame, Blist in the tool frame.
    Also the joint names and their limits. A mimic joint folds into its master's column (times its
    multiplier); a chain whose mimic joints cannot fold (not on one line with their master) is refused.

    \b
    Example:
      screw export ur5
      screw export panda --format python > panda_mr.py
      screw export ur5 --format json | jq .Slist
    """
    chain = load(robot, base=base, tip=tip)
    e = modern_robotics(chain)
    out = render.get(fmt, precision=precision, command="export")
    out.render(Exported(e))
    out.close()

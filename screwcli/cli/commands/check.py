"""``screw check``: validate a URDF for CI (exit 1 on errors)."""

from __future__ import annotations

import click

from ...analysis import validate
from .. import results
from ..driver import renderer
from ..options import ScrewCommand, debug_option, output_options, robot_argument


@click.command(cls=ScrewCommand)
@robot_argument
@click.option("--base", metavar="LINK", help="Check only the chain from this link.")
@click.option("--tip", metavar="LINK", help="Check only the chain to this link.")
@click.option("--strict", is_flag=True, help="Warnings fail the check too (exit 1).")
@output_options
@debug_option
def check(robot, base, tip, strict, as_json, as_csv, precision, debug):
    """Validate a URDF for CI: exit 0 when clean, 1 on errors.

    Errors are everything the loader refuses (XML that is not well-formed, entities, a cycle, a zero axis,
    a bad mimic, a floating joint inside the chain asked for, ...). Warnings flag what loads but is
    probably wrong: axes that are not unit vectors, revolute or prismatic joints without limits, links
    unreachable from the root, axes less than a degree off a coordinate axis (a typo?). A file that
    cannot be read at all is bad input (exit 2).

    \b
    Example:
      screw check robot.urdf; [ $? -eq 1 ] && echo "robot.urdf has errors"
      screw check panda --strict --json
    """
    res = results.check(validate.check(robot, base=base, tip=tip), strict=strict)
    r = renderer(as_json, as_csv, precision)
    r.render(res)
    r.close()
    if res.failed:
        click.get_current_context().exit(1)

"""``screw robots``: the robot names that ROBOT accepts."""

from __future__ import annotations

import click

from .. import results
from ..driver import renderer
from ..options import JSON_ONE, ScrewCommand, debug_option, output_options_for


@click.command(cls=ScrewCommand)
@output_options_for(JSON_ONE)
@debug_option
def robots(as_json, as_csv, precision):
    """List the robot names that ROBOT accepts.

    Each with the joint count of its default chain and its default tip.
    The names cover the textbook robots bundled with screw (MLS chapter 3) and the URDFs of the
    example-robot-data package. Any URDF path works as ROBOT too.

    \b
    Example:
      screw robots
      screw robots --json | jq -r '.robots[].name'
    """
    r = renderer(as_json, as_csv, precision)
    r.render(results.robots())
    r.close()

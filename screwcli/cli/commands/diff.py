"""``screw diff A B``: compare the kinematics of two URDFs (parse, call :func:`screwcli.diff`, render).

Exit 0 when the kinematics are the same, 1 when they differ, 2 on bad input.
"""

from __future__ import annotations

import click

from ...analysis import diff as library
from ..driver import reporter
from ..options import (
    JSON_ONE,
    ScrewCommand,
    ci_options,
    complete_link,
    complete_robot,
    debug_option,
    output_options_for,
    report_format,
    xacro_options,
)
from ..render import ci
from ..results import Compared
from ..values import MOST_SAMPLES, MOST_SEED, Count, Real


@click.command("diff", cls=ScrewCommand)
@click.argument("a", metavar="A", shell_complete=complete_robot)
@click.argument("b", metavar="B", shell_complete=complete_robot)
@xacro_options
@click.option("--base", metavar="LINK", shell_complete=complete_link,
              help="Base link of the chain whose tip pose is compared, in both (default: the URDF root).")
@click.option("--tip", metavar="LINK", shell_complete=complete_link,
              help="Tip link of that chain, in both (default: a robot name's registered tip, else each file's "
                   "own default).")
@click.option("--tol", type=Real(0.0), default=library.TOL, show_default=True, metavar="T",
              help="Tolerance of every number compared: origins and the tip pose (m, rad), axes (rad), limits and "
                   "mimic numbers (absolute).")
@click.option("--samples", type=Count(0, MOST_SAMPLES), default=library.SAMPLES, show_default=True, metavar="N",
              help="Configurations (within the joint limits) at which the tip poses are compared; 0 for none.")
@click.option("--seed", type=Count(0, MOST_SEED), default=library.SEED, show_default=True,
              help="Seed of those configurations: the same seed gives the same samples.")
@ci_options("a test case per joint that differs (named as in A), one for the tip pose.")
@output_options_for(JSON_ONE)
@debug_option
def diff(a, b, base, tip, tol, samples, seed, fmt, junit, as_json, as_csv, precision):
    """Compare the kinematics of two URDFs: exit 0 if the same, 1 if they differ.

    A and B are each a URDF path, a robot name or - (standard input, for one of them). Reports the
    joints added, removed and renamed, changed types, parent and child links, origins, axes, limits
    (lower, upper, velocity, effort) and mimics, and the largest difference of the tip pose over
    seeded configurations within the joint limits. Visuals, collisions, inertia and meshes are
    ignored. Joints pair by name; a joint left over pairs with one of another name (a rename) that
    joins the same parent and child links, or else hangs from the same (paired) link with the same
    type, origin and axis, when no other joint there does. The poses are compared when both chains
    have the same variables (else the output says why not). --tol (default 1e-9)
    applies to every number compared: positions in m, rotations and axes in rad,
    limits and mimic numbers as absolute differences. Exit 2 on bad input.

    JSON keys: a, b, same, tol, differences (a list of {kind, joint, field, a,
    b}; kind is added, removed, renamed, changed or pose), pose ({base, tip,
    joints, samples, seed, max_position_error, max_rotation_error,
    worst_position_q, worst_rotation_q} or null), pose_skipped (why, or null).

    \b
    Example:
      screw diff ur5 my_ur5.urdf
      xacro robot.xacro | screw diff robot.urdf - --tip tool0
      screw diff a.urdf b.urdf; [ $? -eq 1 ] && echo changed
      screw diff a.urdf b.urdf --json | jq '.differences[]'
      screw diff /tmp/base.urdf robot.urdf --format github
    """
    fmt = report_format(fmt, as_json, as_csv)
    out = reporter(fmt, junit, "screw diff", ci.Where(robot=b), precision, command="diff")
    report = library.diff(a, b, base=base, tip=tip, tol=tol, samples=samples, seed=seed)
    out.render(Compared(report))
    out.close()
    if not report.same:
        click.get_current_context().exit(1)

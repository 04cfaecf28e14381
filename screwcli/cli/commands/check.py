"""``screw check``: validate a URDF for CI (exit 1 on errors)."""

from __future__ import annotations

import click

from ...analysis import validate
from ...model.source import read_source
from .. import results
from ..driver import renderer
from ..options import JSON_ONE, ScrewCommand, debug_option, output_options_for, package_dirs, robot_argument


@click.command(cls=ScrewCommand)
@robot_argument
@click.option("--base", metavar="LINK", help="Check only the chain from this link.")
@click.option("--tip", metavar="LINK", help="Check only the chain to this link.")
@click.option("--strict", is_flag=True, help="Warnings fail the check too (exit 1).")
@click.option("--meshes", "load_meshes", is_flag=True,
              help="Also load every mesh with trimesh: report files that do not parse, empty meshes, absurd scales.")
@click.option("--package", "package_dirs", metavar="NAME=DIR", multiple=True, callback=package_dirs,
              help="ROS package NAME is in DIR (for package:// mesh URIs); repeatable. Else the nearest "
                   "package.xml, ROS_PACKAGE_PATH, AMENT_PREFIX_PATH and the packages screw knows.")
@output_options_for(JSON_ONE)
@debug_option
def check(robot, base, tip, strict, load_meshes, package_dirs, as_json, as_csv, precision):
    """Validate a URDF for CI: exit 0 when clean, 1 on errors.

    Errors are everything the loader refuses (XML that is not well-formed, entities, a cycle, a zero axis,
    a bad mimic, a floating joint inside the chain asked for, ...). Warnings flag what loads but is
    probably wrong: axes that are not unit vectors, revolute or prismatic joints without limits, links
    unreachable from the root, axes less than a degree off a coordinate axis (a typo?). Every <mesh
    filename> of the links' visual and collision elements is resolved (relative to the URDF, file://,
    package://): a mesh that is missing or unreadable, or whose package nobody knows, is an error
    (missing_mesh) with its link, element and line. A file that cannot be read at all is bad input (exit 2).

    \b
    Example:
      screw check robot.urdf; [ $? -eq 1 ] && echo "robot.urdf has errors"
      screw check panda --strict --json
      screw check robot.urdf --meshes --package my_description=src/my_description
    """
    from ...visual import meshes  # (the visual layer: trimesh is imported only with --meshes)

    src = read_source(robot)
    report = validate.check(src, base=base, tip=tip)
    found = meshes.check(src, dict(package_dirs), load=load_meshes)
    errors = [f for f in found if f.level == "error"]
    warnings = [f for f in found if f.level != "error"]
    report = report._replace(findings=(*report.errors, *errors, *report.warnings, *warnings))
    res = results.check(report, strict=strict)
    r = renderer(as_json, as_csv, precision)
    r.render(res)
    r.close()
    if res.failed:
        click.get_current_context().exit(1)

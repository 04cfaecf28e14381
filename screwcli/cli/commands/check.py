"""``screw check``: validate URDF and xacro files for CI (exit 1 on errors, 2 if one is unreadable)."""

from __future__ import annotations

import click

from ...analysis import validate
from ...errors import ScrewError
from ...model.source import read_source
from .. import results
from ..driver import reporter
from ..messages import error, flag_words
from ..options import (
    JSON_PER_FILE,
    ScrewCommand,
    ci_options,
    complete_robot,
    debug_option,
    output_options_for,
    report_format,
    xacro_options,
)
from ..render import ci


@click.command(cls=ScrewCommand)
@click.argument("files", metavar="FILE...", nargs=-1, required=True, shell_complete=complete_robot)
@xacro_options
@click.option("--base", metavar="LINK", help="Check only the chain from this link.")
@click.option("--tip", metavar="LINK", help="Check only the chain to this link.")
@click.option("--strict", is_flag=True, help="Warnings fail the check too (exit 1).")
@click.option("--meshes", "load_meshes", is_flag=True,
              help="Also load every mesh with trimesh: report files that do not parse, empty meshes, absurd scales.")
@ci_options("one test case per file and chain checked.")
@output_options_for(JSON_PER_FILE)
@debug_option
def check(files, base, tip, strict, load_meshes, fmt, junit, as_json, as_csv, precision):
    """Validate URDF or xacro files for CI: exit 0 when clean, 1 on errors.

    Each FILE (a path, a robot name, or - for standard input) is checked and reported on its own: a table per
    file, one JSON object per file, one CSV row per finding (with its file), or with --format github one
    annotation per finding. Errors are everything the loader refuses (XML that is not well-formed, entities,
    a cycle, a zero axis, a bad mimic, a floating joint inside the chain asked for, a xacro file that does
    not expand, ...). Warnings flag what loads but is probably wrong: axes that are not unit vectors, revolute
    or prismatic joints without limits, links unreachable from the root, axes less than a degree off a
    coordinate axis (a typo?). Every <mesh filename> of the links' visual and collision elements is resolved
    (relative to the URDF, file://, package:// through --package): a mesh that is missing or unreadable, or
    whose package nobody knows, is an error (missing_mesh) with its link, element and line. Exit 1 when a
    file has errors; 2 when one cannot be read at all (the others are still checked and reported).

    \b
    Example:
      screw check robot.urdf; [ $? -eq 1 ] && echo "robot.urdf has errors"
      screw check panda --strict --json
      screw check urdf/*.urdf urdf/*.xacro --format github --junit screw-check.xml
      screw check robot.urdf --meshes --package my_description=src/my_description
    """
    from ...model import xacro
    from ...visual import meshes  # (the visual layer: trimesh is imported only with --meshes)

    fmt = report_format(fmt, as_json, as_csv)
    out = reporter(fmt, junit, "screw check", ci.Where(), precision)
    unreadable = failed = False
    for name in files:
        try:
            src = read_source(name)
            report = validate.check(src, base=base, tip=tip)
            found = meshes.check(src, dict(xacro.current().packages), load=load_meshes)
            errors = [f for f in found if f.level == "error"]
            warnings = [f for f in found if f.level != "error"]
            report = report._replace(findings=validate.xacro_lines((*report.errors, *errors, *report.warnings,
                                                                     *warnings), src))
            res = results.check(report, strict=strict, file=name)
        except ScrewError as e:
            if (base or tip) and getattr(e, "param", None) in ("base", "tip"):
                raise
            message = " ".join(flag_words(str(e), getattr(e, "param", None)).split())
            unreadable = True
            error(message)
            out.render(ci.Unreadable(name, message))
            continue
        failed = failed or res.failed
        out.render(res)
    out.close()
    if unreadable:
        click.get_current_context().exit(2)
    if failed:
        click.get_current_context().exit(1)

"""``screw check``: validate URDF and xacro files for CI (exit 1 on errors, 2 if one is unreadable)."""

from __future__ import annotations

import os

import click

from ...analysis import validate
from ...errors import ScrewError
from ...model.source import read_source
from .. import results
from ..driver import renderer
from ..messages import error, flag_words
from ..options import JSON_PER_FILE, ScrewCommand, complete_robot, debug_option, output_options_for, xacro_options
from ..render import ci


@click.command(cls=ScrewCommand)
@click.argument("files", metavar="FILE...", nargs=-1, required=True, shell_complete=complete_robot)
@xacro_options
@click.option("--base", metavar="LINK", help="Check only the chain from this link.")
@click.option("--tip", metavar="LINK", help="Check only the chain to this link.")
@click.option("--strict", is_flag=True, help="Warnings fail the check too (exit 1).")
@click.option("--meshes", "load_meshes", is_flag=True,
              help="Also load every mesh with trimesh: report files that do not parse, empty meshes, absurd scales.")
@click.option("--format", "fmt", type=click.Choice(["table", "json", "csv", "github"]), default=None,
              help="github: one GitHub Actions annotation per finding (::error file=F,line=L,title=CODE::...).")
@click.option("--junit", "junit", metavar="FILE", type=click.Path(dir_okay=False, writable=True),
              help="Also write a JUnit XML report: one test case per file and chain checked.")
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

    if fmt is not None and (as_json or as_csv):
        raise click.UsageError("give --format or --json/--csv, not both")
    fmt = fmt or ("json" if as_json else "csv" if as_csv else "table")
    r = None if fmt == "github" else renderer(fmt == "json", fmt == "csv", precision)
    unreadable = failed = False
    cases: list[ci.Case] = []
    for name in files:
        try:
            src = read_source(name)
            report = validate.check(src, base=base, tip=tip)
            found = meshes.check(src, dict(xacro.current().packages), load=load_meshes)
            errors = [f for f in found if f.level == "error"]
            warnings = [f for f in found if f.level != "error"]
            report = report._replace(findings=(*report.errors, *errors, *report.warnings, *warnings))
            res = results.check(report, strict=strict)
        except ScrewError as e:
            if (base or tip) and getattr(e, "param", None) in ("base", "tip"):
                raise
            message = " ".join(flag_words(str(e), getattr(e, "param", None)).split())
            unreadable = True
            error(message)
            if fmt == "github":
                click.echo(ci.github("error", message, file=_shown(name), title="unreadable"))
            cases.append(ci.Case(_shown(name), "read", error=("unreadable", message), file=_shown(name)))
            continue
        failed = failed or res.failed
        if fmt == "github":
            _annotate(name, res, strict)
        else:
            r.render(res)
        cases += _cases(name, res, strict)
    if r is not None:
        r.close()
    if junit:
        _write(junit, ci.junit("screw check", cases))
    if unreadable:
        click.get_current_context().exit(2)
    if failed:
        click.get_current_context().exit(1)


def _shown(name: str) -> str:
    return name if name != "-" else "<stdin>"


def _text(name: str) -> str | None:
    """The file's own text (for the lines of findings), or None (a robot name, standard input)."""
    if name == "-" or not os.path.isfile(name):
        return None
    try:
        with open(name, "rb") as f:
            return f.read(64 << 20).decode("utf-8", "replace")
    except OSError:
        return None


def _annotate(name, res, strict) -> None:
    text = _text(name)
    expanded = name.lower().endswith(".xacro") or res.report.expanded
    for f in res.report.findings:
        level = "error" if f.level == "error" or strict else "warning"
        line = ci.finding_line(f.message, f.joint, f.link, text, expanded)
        click.echo(ci.github(level, f.message, file=_shown(name), line=line, title=f.code))


def _cases(name, res, strict) -> list[ci.Case]:
    """One case per chain checked, with the findings about it (its joints and links) as failures; findings of
    no chain (the file's own) go to a case named "file"."""
    rep = res.report
    failing = [f for f in rep.findings if f.level == "error" or strict]
    shown = _shown(name)
    cases: list[ci.Case] = []
    used: set[int] = set()
    for base, tip in rep.chains_checked:
        mine = [f for f in failing if f.message.find(f"-> {tip}") >= 0]
        used.update(id(f) for f in mine)
        cases.append(ci.Case(shown, f"{base} -> {tip}", tuple((f.code, f.message) for f in mine), file=shown))
    rest = [f for f in failing if id(f) not in used]
    out = "\n".join(f"{f.level}: {f.code}: {f.message}" for f in rep.findings if f not in failing)
    if rest or not cases:
        cases.insert(0, ci.Case(shown, "file", tuple((f.code, f.message) for f in rest), output=out, file=shown))
    elif out:
        cases[0] = cases[0]._replace(output=out)
    return cases


def _write(path: str, data: bytes) -> None:
    try:
        with open(path, "wb") as f:
            f.write(data)
    except OSError as e:
        raise ScrewError(f"--junit {path}: cannot write: {e.strerror or e}") from None

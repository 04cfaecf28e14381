"""Shared options and argument handling for the commands: one decorator per option group."""

from __future__ import annotations

import math
import os
import re
import sys

import click
from click.shell_completion import CompletionItem

from .. import load
from ..model.loader import read_source, read_tree
from ..model.parse import is_expression
from .messages import note, warn
from .values import Count, Real

# A token that is a negative number (Q values such as -1.57, -.5, -1e-3, -inf, or -pi/2), not an option.
# A degree sign may follow (``-90°``): the value is then read, or refused, by configs (never "No such option '-9'").
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*([eE][-+]?\d+)?|\.\d+([eE][-+]?\d+)?|inf|infinity|nan)°?$", re.IGNORECASE)

FORMATS = ("table", "json", "csv")


class ScrewCommand(click.Command):
    """A command whose positional arguments may be negative numbers (``screw fk ur5 0 -1.57 ...``).

    Click reads every token starting with ``-`` as an option. Before click parses, the tokens are split into
    options (with the values they take) and positionals; a token is a positional when it follows ``--``, is a
    lone ``-``, or looks like a negative number and is not the value of the option before it. The arguments are
    then handed to click as ``options -- positionals``, so a real unknown option (``--frobnicate``) still fails
    the usual way and the order of the positionals is kept.
    """

    def parse_args(self, ctx, args):
        return super().parse_args(ctx, self._reorder(ctx, list(args)))

    def _reorder(self, ctx, args: list[str]) -> list[str]:
        takes_value = {}
        for p in self.get_params(ctx):
            if isinstance(p, click.Option):
                for name in (*p.opts, *p.secondary_opts):
                    takes_value[name] = not (p.is_flag or p.count)
        options: list[str] = []
        positionals: list[str] = []
        i = 0
        while i < len(args):
            tok = args[i]
            if tok == "--":
                positionals.extend(args[i + 1 :])
                break
            if tok.startswith("-") and tok != "-" and not NEGATIVE_NUMBER.match(tok) and not is_expression(tok):
                options.append(tok)
                if "=" not in tok and takes_value.get(tok, False) and i + 1 < len(args):
                    options.append(args[i + 1])
                    i += 1
                elif "=" not in tok and takes_value.get(tok, False) and not ctx.resilient_parsing:
                    # else click would take the "--" added below as its value; while completing, the value is
                    # what the shell asks for, so the parse goes on
                    raise click.BadOptionUsage(tok, f"Option '{tok}' requires an argument.", ctx=ctx)
            else:
                positionals.append(tok)
            i += 1
        if not positionals:
            return options
        return [*options, "--", *positionals]


# ---------------------------------------------------------------------------------------------- completion
def complete_robot(ctx, param, incomplete):
    """Robot names from ``screw robots``, and files (the shell completes paths)."""
    from ..model.robots import entries

    try:
        items = [CompletionItem(e.name, help=e.description) for e in entries() if e.name.startswith(incomplete)]
    except Exception:  # completion must never fail loudly
        items = []
    return items + [CompletionItem(incomplete, type="file")]


def complete_link(ctx, param, incomplete):
    """Link names of the robot already on the command line (for ``--base`` and ``--tip``)."""
    robot = ctx.params.get("robot") or ctx.params.get("a")  # screw diff A B: the links of A
    if not robot or robot == "-":
        return []
    try:
        tree = read_tree(read_source(robot))
    except Exception:
        return []
    return [name for name in tree.links if name.startswith(incomplete)]


def complete_joint(ctx, param, incomplete):
    """Joint names of the chain on the command line: ``NAME=`` for ``--set``, ``J1,J2`` for ``--vary`` (after
    the last comma)."""
    robot = ctx.params.get("robot")
    if not robot or robot == "-":
        return []
    try:
        tip = ctx.params.get("tip")
        if isinstance(tip, tuple):  # --tip repeatable: the union of the chains' joints
            tip = list(tip) if len(tip) > 1 else (tip[0] if tip else None)
        names = load(robot, base=ctx.params.get("base"), tip=tip, leaves=ctx.params.get("tips") == "leaves"
                     ).joint_names
    except Exception:  # completion must never fail loudly
        return []
    if param is not None and param.name == "vary":
        head, _, last = incomplete.rpartition(",")
        given = set(head.split(",")) if head else set()
        prefix = f"{head}," if head else ""
        return [f"{prefix}{n}" for n in names if n.startswith(last) and n not in given]
    return [CompletionItem(f"{n}=", help="joint value") for n in names if n.startswith(incomplete)]


# ---------------------------------------------------------------------------------------------- option groups
def _compose(*decorators):
    def apply(f):
        for d in reversed(decorators):
            f = d(f)
        return f

    return apply


def announce_robot(ctx, param, value):
    """Say on stderr what ROBOT will read when a person could be surprised: a URDF from standard input at a
    terminal (the command waits for it), or a file in the working directory that hides a robot name."""
    if value == "-" and sys.stdin is not None and sys.stdin.isatty():
        note("reading a URDF from standard input (end it with Ctrl-D)")
    elif value and value != "-" and _bare(value) and os.path.isfile(value) and _is_name(value):
        warn(f"{value!r} is the file {os.path.abspath(value)}, not the robot name {value}: move or rename the file "
             "to use the name")
    return value


def _bare(value: str) -> bool:
    """A word without a directory, as a robot name is: only such a file can be taken for a name (a path such as
    ``./ur5`` or ``/tmp/ur5.urdf`` says it is a file, and reads no names table)."""
    return os.sep not in value and (os.altsep is None or os.altsep not in value)


def _is_name(value: str) -> bool:
    from ..model.robots import lookup

    return lookup(value) is not None


def _untouched(values) -> bool:
    """No --xacro-arg (or --package) given, and no xacro settings made before in this process: nothing to set,
    and xacro.py (~5 ms) need not be imported for a URDF that holds no xacro."""
    return not values and "screwcli.model.xacro" not in sys.modules


def _xacro_args(ctx, param, values):
    if _untouched(values):
        return ()
    from ..model import xacro

    pairs = tuple(xacro.parse_arg(v) for v in values)
    _set_xacro(ctx, xacro.Settings(pairs, xacro.current().packages))
    return pairs


def _set_xacro(ctx, settings) -> None:
    """What model/xacro.py expands with while this command runs (put back when its context closes)."""
    from ..model import xacro

    token = xacro._settings.set(settings)
    ctx.call_on_close(lambda: xacro._settings.reset(token))


def _packages(ctx, param, values):
    if _untouched(values):
        return ()
    from ..model import xacro
    from ..model.packages import parse_package_option

    pairs = tuple(parse_package_option(v) for v in values)
    _set_xacro(ctx, xacro.Settings(xacro.current().args, pairs))
    return pairs


# --xacro-arg and --package: for every ROBOT (and diff's A and B) that is a xacro file; they set what
# model/xacro.py expands with (a context variable), so no command passes them on by hand.
xacro_options = _compose(
    click.option("--xacro-arg", "xacro_args", metavar="NAME:=VALUE", multiple=True, expose_value=False,
                 callback=_xacro_args, help="A xacro argument, $(arg NAME) (repeatable; xacro's own syntax)."),
    click.option("--package", "packages", metavar="NAME=DIR", multiple=True, expose_value=False,
                 callback=_packages, help="Where ROS package NAME is, for xacro's $(find NAME) and package:// "
                 "(repeatable; else ROS_PACKAGE_PATH, AMENT_PREFIX_PATH, the package.xml above the file)."),
)

robot_argument = _compose(
    click.argument("robot", metavar="ROBOT", shell_complete=complete_robot, callback=announce_robot),
    xacro_options,
)

def _one_tip(ctx, param, value):
    """``--tip`` given once at most (a repeated ``--tip`` would otherwise keep the last one, silently)."""
    if len(value) > 1:
        raise click.BadParameter(f"given {len(value)} times; {ctx.info_name} answers one chain (fk, jacobian and "
                                 "singular answer several tips)", ctx=ctx, param=param)
    return value[0] if value else None


chain_options = _compose(
    click.option("--base", metavar="LINK", shell_complete=complete_link, help="Base link (default: the URDF root)."),
    click.option(
        "--tip",
        metavar="LINK",
        multiple=True,
        callback=_one_tip,
        shell_complete=complete_link,
        help="Tip link (default: the only leaf, or the robot name's registered tip).",
    ),
)

def _leaves(ctx, param, value):
    if value is not None and value != "leaves":
        raise click.BadParameter(f"{value!r}: the one value is leaves (every leaf below --base)", ctx=ctx,
                                 param=param)
    return value


# fk, jacobian, singular: --tip may repeat, and --tips leaves asks for every leaf (one block per tip)
tips_options = _compose(
    click.option("--base", metavar="LINK", shell_complete=complete_link, help="Base link (default: the URDF root)."),
    click.option(
        "--tip",
        metavar="LINK",
        multiple=True,
        shell_complete=complete_link,
        help="Tip link (default: the only leaf, or the robot name's registered tip); repeat it for several tips, "
             "one block each.",
    ),
    click.option("--tips", metavar="leaves", callback=_leaves,
                 help="--tips leaves: every leaf below --base (sensor frames and leaves no joint moves skipped)."),
)

q_options = _compose(
    click.argument("q", nargs=-1, metavar="[Q]..."),
    click.option(
        "--set",
        "assignments",
        multiple=True,
        metavar="NAME=VALUE",
        help="Set one joint by name (repeatable); overrides Q or --home. VALUE as Q: a number or a pi expression.",
        shell_complete=complete_joint,
    ),
    click.option("--home", is_flag=True, help="Start from the home configuration q = 0."),
    click.option("--deg", is_flag=True, help="Revolute values (in and out) in degrees; prismatic stay in metres."),
    click.option(
        "--input",
        "input_file",
        metavar="FILE",
        help="Read many configurations, one per line (CSV or whitespace; header of joint names optional); - is stdin.",
    ),
    click.option("--strict-limits", is_flag=True, help="Values outside the joint limits are an error, not a warning."),
)


# ---------------------------------------------------------------------------------------------- value checks
def at_least(least: int):
    """A click callback: a whole number ``>= least``."""

    def check(ctx, param, value):
        if value is not None and value < least:
            raise click.BadParameter(f"must be a whole number >= {least}", ctx=ctx, param=param)
        return value

    return check


def finite(positive: bool = False, most: float | None = None):
    """A click callback: a finite number ``>= 0`` (``> 0`` if ``positive``), at most ``most``."""

    def check(ctx, param, value):
        if value is None:
            return value
        if not math.isfinite(value) or value < 0 or (positive and value == 0) or (most is not None and value > most):
            what = "a positive number" if positive else "a number >= 0"
            raise click.BadParameter(f"must be {what}" + (f" and at most {most:g}" if most is not None else ""),
                                     ctx=ctx, param=param)
        return value

    return check


#: The measures of ``--measure`` (screwcli.analysis.scan.MEASURES, repeated so that fk need not import the scan module;
#: tests/test_cli_verdicts.py checks they agree) and the rows they may take.
MEASURE_NAMES = ("inverse_condition", "sigma_min", "yoshikawa")
MEASURE_ROWS = ("linear", "angular")


def complete_measure(ctx, param, incomplete):
    """``inverse_condition``, ``sigma_min:linear``, ...: every measure, with and without rows."""
    words = [*MEASURE_NAMES, *(f"{m}:{r}" for m in MEASURE_NAMES for r in MEASURE_ROWS)]
    return [w for w in words if w.startswith(incomplete)]


def tol_option(help_: str):
    return click.option("--tol", type=Real(0.0, strict=True), metavar="T", help=help_)


def measure_options(threshold_help: str):
    """``--measure M[:linear|:angular]`` and ``--threshold X``: the same in ``singular`` and ``scan``."""
    return _compose(
        click.option("--measure", default="inverse_condition", show_default=True, metavar="M",
                     shell_complete=complete_measure,
                     help="inverse_condition, sigma_min or yoshikawa, of all six rows of the hybrid Jacobian or, "
                          "with :linear or :angular, of three (one unit): e.g. yoshikawa:linear."),
        click.option("--threshold", type=Real(0.0), metavar="X", help=threshold_help),
    )


def _precision(ctx, param, value):
    if value is not None and not 0 <= value <= 17:
        raise click.BadParameter("must be between 0 and 17 digits", ctx=ctx, param=param)
    return value


def output_options_for(json_help: str):
    """``--json``, ``--csv`` and ``--precision``, the --json help saying what this command prints: one object
    (``info``, ``check``, ``scan``, ...) or one object per configuration and line (``fk``, ``ik``, ...)."""
    return _compose(click.option("--json", "as_json", is_flag=True, help=json_help), *_OUTPUT_REST)


JSON_PER_LINE = "Print JSON: one object per configuration and line (JSON Lines)."
JSON_ONE = "Print JSON: one object."
JSON_PER_FILE = "Print JSON: one object per file and line (JSON Lines)."

_OUTPUT_REST = (
    click.option("--csv", "as_csv", is_flag=True, help="Print CSV with a header row (full precision, SI units)."),
    click.option(
        "--precision",
        type=Count(0, 17),
        default=4,
        show_default=True,
        help="Digits in tables: after the point for poses, Jacobians, twists and angles; significant for "
        "singular values and manipulability measures (2.9e-06). JSON and CSV carry full precision.",
    ),
)

output_options = output_options_for(JSON_PER_LINE)

# Read by the group from the command line (cli._debugging), before any command runs: no command takes its value.
debug_option = click.option("--debug", is_flag=True, expose_value=False, help="Show a traceback on errors.")


REPORT_FORMATS = ("table", "json", "csv", "github")


def ci_options(junit_help: str):
    """``--format table|json|csv|github`` and ``--junit FILE``: the CI reports of the commands with a verdict
    (check, diff, singular, scan, ik); ``--json``/``--csv`` stay as the short forms of ``--format``."""
    return _compose(
        click.option("--format", "fmt", type=click.Choice(REPORT_FORMATS), default=None,
                     help="github: one GitHub Actions annotation per finding (::error file=F,line=L,title=CODE::...)."),
        click.option("--junit", metavar="FILE", help=f"Also write a JUnit XML report: {junit_help}"),
    )


def report_format(fmt: str | None, as_json: bool, as_csv: bool) -> str:
    """The format of ``--format``, or of ``--json``/``--csv`` (refusing both ways at once)."""
    if fmt is not None and (as_json or as_csv):
        raise click.UsageError("give --format or --json/--csv, not both")
    return fmt or output_format(as_json, as_csv)


def output_format(as_json: bool, as_csv: bool) -> str:
    if as_json and as_csv:
        raise click.UsageError("--json and --csv are exclusive: choose one")
    return "json" if as_json else "csv" if as_csv else "table"

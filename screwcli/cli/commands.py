"""The commands: parse the command line, call the library, hand the results to a renderer.

Each docstring is the command's ``--help`` (its first line is repeated in :data:`screwcli.cli.COMMANDS`). This
module is imported only when one of its commands runs (the group loads it lazily), so it imports what it needs
here; the renderer of the chosen format is imported by :func:`screwcli.cli.render.get`.
"""

from __future__ import annotations

import math
import os
import stat
import sys
from contextlib import contextmanager

import click
import numpy as np

from .. import load
from ..analysis import validate
from ..constants import FRAMES
from ..errors import ScrewError
from ..model.loader import URDFError
from ..model.source import cannot_read
from . import configs, render, results
from .dot import show as tree_dot
from .messages import warn
from .options import (
    ScrewCommand,
    chain_options,
    debug_option,
    output_format,
    output_options,
    q_options,
    robot_argument,
)
from .progress import Progress


def _load(robot, base, tip, no_cache):
    return load(robot, base=base, tip=tip, cache=False if no_cache else None)


def renderer(as_json, as_csv, precision, deg=False):
    return render.get(output_format(as_json, as_csv), precision=precision, deg=deg)


# ---------------------------------------------------------------------------------------------- robots, info, check
@click.command(cls=ScrewCommand)
@output_options
@debug_option
def robots(as_json, as_csv, precision, debug):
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


@click.command(cls=ScrewCommand)
@robot_argument
@chain_options
@click.option("--deg", is_flag=True, help="Show revolute limits and offsets in degrees.")
@click.option("--dot", is_flag=True, help="Print the link/joint tree as Graphviz DOT instead (chain highlighted).")
@output_options
@debug_option
def info(robot, base, tip, no_cache, deg, dot, as_json, as_csv, precision, debug):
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
        return tree_dot(robot, base, tip)
    try:
        result = results.info(_load(robot, base, tip, no_cache))
    except URDFError as e:
        if e.code != "several_tips":
            raise
        result = results.tree(robot, base, e)  # no tip given and none obvious: show where to choose from
    r = renderer(as_json, as_csv, precision, deg)
    r.render(result)
    r.close()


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


# ---------------------------------------------------------------------------------------------- fk, jacobian, singular
@contextmanager
def open_input(name: str):
    """``(stream, label, size)`` for ``--input``: a binary stream of a file, or of standard input for ``-``.

    Any file that can be read in order will do (a FIFO or ``<(...)`` streams); lines are bounded by
    :data:`configs.MAX_LINE`, so a device that never ends a line ends with an error.
    """
    if name == "-":
        stdin = sys.stdin
        if stdin is None:  # started with standard input closed (<&-)
            raise ScrewError("--input -: standard input is closed; pipe the joint values in, or give a file")
        yield getattr(stdin, "buffer", stdin), "<stdin>", None
        return
    try:
        f = open(name, "rb")  # noqa: SIM115 - closed by the with below
        mode = os.fstat(f.fileno()).st_mode
    except OSError as e:
        raise cannot_read(f"--input {name}", e, "a file of joint values") from None
    with f:
        if stat.S_ISDIR(mode):
            raise ScrewError(f"--input {name} is a directory, not a file of joint values")
        yield f, name, os.fstat(f.fileno()).st_size if stat.S_ISREG(mode) else None


class Limits:
    """Warns (or, with --strict-limits, fails) on joint values outside the URDF's limits."""

    SHOWN = 5  # warnings printed before the rest are counted

    def __init__(self, chain, strict: bool, deg: bool):
        self.chain, self.strict, self.deg = chain, strict, deg
        self.count = 0

    def _show(self, x: float, kind: str) -> str:
        if kind == "prismatic":
            return f"{x:.6g} m"
        return f"{math.degrees(x):.6g} deg" if self.deg else f"{x:.6g} rad"

    def __call__(self, q, lines=(), label: str | None = None, only=None) -> None:
        """Check ``q`` ``(k, n)``; ``label`` names the source (with ``lines``, a file), ``only`` masks variables."""
        below, above = validate.limit_violations(self.chain, q)
        if only is not None:
            below, above = below & np.asarray(only, dtype=bool), above & np.asarray(only, dtype=bool)
        rows, cols = np.nonzero(below | above)
        shown = 1 if self.strict else max(0, self.SHOWN - self.count)
        for r, c in zip(rows[:shown], cols[:shown], strict=True):
            name, kind = self.chain.joint_names[c], self.chain.variable_kinds[c]
            side, bound = ("below its lower", self.chain.lower[c]) if below[r, c] else ("above its upper",
                                                                                        self.chain.upper[c])
            where = f"{label}, line {lines[r]}: " if label and lines else f"{label} " if label else ""
            msg = f"{where}{name} = {self._show(q[r, c], kind)} is {side} limit {self._show(bound, kind)}"
            if self.strict:
                raise ScrewError(f"{msg} (--strict-limits)")
            warn(msg)
        self.count += len(rows)

    def finish(self) -> None:
        if self.count > self.SHOWN:
            warn(f"... and {self.count - self.SHOWN} more values outside their joint limits")


def run(build, robot, base, tip, no_cache, q, assignments, home, deg, input_file, strict_limits, as_json, as_csv,
         precision, debug):
    """Load the chain, read the configurations, and render ``build(chain, batch)`` for each chunk."""
    output_format(as_json, as_csv)  # refuse --json --csv before any work
    if input_file is not None:
        if q or assignments or home:
            raise ScrewError("--input reads every configuration from the file: leave out Q, --set and --home")
        if input_file == "-" and robot == "-":
            raise ScrewError("ROBOT and --input cannot both be - (standard input): pass one of them as a file")
    chain = _load(robot, base, tip, no_cache)
    header = results.Header.of(chain)
    r = renderer(as_json, as_csv, precision, deg)
    limits = Limits(chain, strict_limits, deg)
    if input_file is None:
        qa = configs.from_arguments(chain, q, assignments, home, deg)[None]
        limits(qa)
        r.render(build(chain, results.Batch(header, qa, (), 0, True)))
    else:
        with open_input(input_file) as (stream, label, size), Progress(label, size) as bar:
            try:
                for rows in configs.read_rows(stream, label, chain, deg, progress=bar.update):
                    limits(rows.q, rows.lines, label)
                    r.render(build(chain, results.Batch(header, rows.q, rows.lines, rows.start, False)))
            except UnicodeDecodeError:
                raise ScrewError(f"{label}: not UTF-8 text; expected joint values, one per line") from None
    limits.finish()
    r.close()


@click.command(cls=ScrewCommand)
@robot_argument
@q_options
@chain_options
@output_options
@debug_option
def fk(**kw):
    """Forward kinematics: the tool pose g_st(q).

    g_st(q) = exp(xi_1 q_1) ... exp(xi_n q_n) g_st(0) (MLS eq. 3.3).
    Prints the 4x4 pose, the position, the quaternion (w, x, y, z), roll-pitch-yaw (URDF's
    R = Rz(yaw) Ry(pitch) Rx(roll)) and intrinsic ZYZ Euler angles. Q are the chain's joint values in
    order, radians and metres (degrees for revolute joints with --deg); negative values need no --.
    A value is a plain decimal number or a pi expression (-pi/2, pi/4, 2*pi/3, 3pi/4; not with --deg).

    \b
    Example:
      screw fk ur5 0 -1.57 1.2 0 0 0
      screw fk panda --home --set panda_joint4=-90 --deg
      screw fk panda --input configs.csv --json > poses.jsonl
    """
    run(results.fk, **kw)


@click.command(cls=ScrewCommand)
@robot_argument
@q_options
@click.option("--frame", type=click.Choice(FRAMES), default="spatial", show_default=True,
              help="spatial (J^s), body (J^b) or hybrid (tool-origin velocity and omega in base axes).")
@chain_options
@output_options
@debug_option
def jacobian(frame, **kw):
    """The 6 x n manipulator Jacobian at Q.

    Rows vx vy vz wx wy wz, one column per joint.
    spatial: J^s, column i is Ad(exp(xi_1 q_1) ... exp(xi_(i-1) q_(i-1))) xi_i, so V^s = J^s q_dot
    (MLS eq. 3.54). body: J^b = Ad(g_st)^-1 J^s (eq. 3.55). hybrid: the velocity of the tool origin and
    the angular velocity, both in base axes (what most people call the end-effector velocity). Entries
    are per radian (per metre for a prismatic joint), also with --deg.

    \b
    Example:
      screw jacobian ur5 0 -1.57 1.2 0 0 0 --frame body
      screw jacobian panda --home --json | jq .jacobian
    """
    run(lambda chain, batch: results.jacobian(chain, batch, frame), **kw)

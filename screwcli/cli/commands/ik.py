"""``screw ik``: joint values that put the tool at a pose, by damped Newton on the body twist, with restarts.

Parse the target (``--position`` with ``--quaternion`` or ``--rpy``, ``--matrix``, or ``--input`` rows), call
:func:`screwcli.kinematics.ik.solve` (or :func:`screwcli.kinematics.ik.distinct` for ``--all``), render
(:mod:`screwcli.cli.render.ik_data`). Exit 0 when every target is solved, 1 when one is not, 2 on bad input.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import click
import numpy as np

from ... import load
from ...constants import CHUNK
from ...errors import ScrewError
from ...kinematics import ik as library
from ...kinematics.analytic import DECOMPOSITION_TOL, NoClosedForm
from ...model.chain import METHODS, SWEEP, IKAnswer
from ...model.parse import fields, number
from .. import configs, render, spread
from ..driver import CI_HERE, cluster_for, description, in_cluster, open_input, reporter
from ..messages import warn
from ..options import chain_options, ci_options, debug_option, output_options_for, report_format, robot_argument
from ..progress import Progress
from ..results import Solved
from ..spread import cluster_options
from ..values import MOST_SEED, Count, Real

COUNTS = {7: "x y z qw qx qy qz", 6: "x y z roll pitch yaw", 3: "x y z (with --position-only)", 16: "a 4x4 matrix"}


def _numbers(ctx, param, value):
    """Strict numbers for an option of several values (``--position 0.3 -0.2 0.5``)."""
    if value is None:
        return None
    flag = param.opts[0]
    return tuple(number(v, f"{flag} value {i + 1}") for i, v in enumerate(value))


def _angles(values, what: str, deg: bool) -> np.ndarray:
    """Angles as ``Q`` takes them: strict numbers, or pi expressions (``-pi/2``) in radians (a ``°`` after a
    number with ``deg`` only); radians out. Without ``deg`` an angle beyond 2π is refused as degrees typed as
    radians: an orientation never needs more than a turn (180 rad is never meant)."""
    x = np.array([configs.joint_value(t, f"{what} value {i + 1}", not deg, deg) for i, t in enumerate(values)])
    if deg:
        return np.radians(x)
    big = [t for t, v in zip(values, x, strict=True) if abs(v) > 2 * np.pi]
    if big:
        raise ScrewError(f"{what}: {', '.join(big)} rad is beyond 2π (one turn): degrees? add --deg")
    return x


def _q0(chain, text: str, deg: bool) -> np.ndarray:
    """``--q0``: the n joint values in one argument, as ``Q`` takes them (pi expressions, --deg), bounded."""
    values = fields(text, "--q0")
    if len(values) != chain.n:
        raise ScrewError(f"--q0: expected {chain.n} joint values ({', '.join(chain.joint_names)}), got {len(values)}")
    radians = configs.in_radians(chain, deg)
    q = np.array([configs.joint_value(f, f"--q0 value {i + 1} ({chain.joint_names[i]})", radians[i], deg)
                  for i, f in enumerate(values)])
    return q * configs.unit_scale(chain, deg)


def _single_target(position, quaternion, rpy, matrix, position_only, deg):
    """The one target of the command line: ``(pose or position, as the library takes it)``."""
    if matrix is not None:
        if position is not None or quaternion is not None or rpy is not None:
            raise ScrewError("--matrix gives the whole pose: leave out --position, --quaternion and --rpy")
        return np.array(matrix, dtype=float).reshape(4, 4)
    if position is None:
        raise ScrewError("no target: give --position X Y Z with --quaternion W X Y Z or --rpy R P Y (or "
                         "--position-only), or --matrix with 16 numbers, or --input FILE")
    if quaternion is not None and rpy is not None:
        raise ScrewError("give the orientation once: --quaternion or --rpy, not both")
    if position_only:
        if quaternion is not None or rpy is not None:
            raise ScrewError("--position-only reaches the position whatever the orientation: leave out "
                             f"{'--quaternion' if quaternion is not None else '--rpy'}")
        return np.array(position, dtype=float)
    if quaternion is None and rpy is None:
        raise ScrewError("--position needs an orientation, --quaternion W X Y Z or --rpy R P Y, or --position-only")
    angles = None if rpy is None else _angles(rpy, "--rpy", deg)
    return library.pose(position, quaternion_wxyz=quaternion, rpy=angles)


def _lines(stream, label: str, first_line: int = 0):
    """``(line number, text)`` of each line of a binary (or text) stream, stripped, as UTF-8 (a byte-order mark
    skipped); a line longer than ``configs.MAX_LINE`` or not UTF-8 is an error naming it. ``first_line``: the
    number of the line before the stream's first (a range of a file, ``--dask``)."""
    lineno = first_line
    while True:
        try:
            raw = stream.readline(configs.MAX_LINE + 1)
        except UnicodeDecodeError:
            raise ScrewError(f"{label}, line {lineno + 1}: not UTF-8 text; expected targets, one per line") from None
        except (OSError, ValueError) as e:
            raise ScrewError(f"{label}, line {lineno + 1}: cannot read: {getattr(e, 'strerror', None) or e}") \
                from None
        if not raw:
            return
        lineno += 1
        if len(raw) > configs.MAX_LINE and raw[-1:] not in (b"\n", "\n"):
            raise ScrewError(f"{label}, line {lineno}: longer than {configs.MAX_LINE} bytes; expected one target "
                             "per line")
        if isinstance(raw, bytes):
            if lineno == 1 and raw.startswith(configs.BOM):
                raw = raw[len(configs.BOM):]
            try:
                raw = raw.decode("utf-8")
            except UnicodeDecodeError as e:
                raise ScrewError(f"{label}, line {lineno}: not UTF-8 text (byte 0x{raw[e.start]:02x} at column "
                                 f"{e.start + 1}); expected targets, one per line") from None
        yield lineno, len(raw), raw.strip().lstrip("\ufeff")


def _rows(stream, label: str, position_only: bool, deg: bool, progress, first_line: int = 0, chunk: int = CHUNK):
    """Targets from an ``--input`` stream, ``chunk`` at a time: ``(targets, line numbers)``.

    Each line holds 7 numbers (``x y z qw qx qy qz``), 6 (``x y z roll pitch yaw``, URDF's convention), 3 (with
    ``--position-only``) or 16 (a matrix, row-major), separated by commas or white space; blank lines and lines
    starting with ``#`` are skipped. With ``--position-only`` a pose's position is used. The targets read before
    a bad line are yielded before its error is raised.
    """
    allowed = (7, 6, 3, 16) if position_only else (7, 6, 16)
    rows: list[np.ndarray] = []
    lines: list[int] = []
    consumed = 0
    failure = None
    try:
        for lineno, size, text in _lines(stream, label, first_line):
            consumed += size
            if not text or text.startswith("#"):
                continue
            rows.append(_target(text, label, lineno, allowed, position_only, deg))
            lines.append(lineno)
            if len(rows) >= chunk:
                yield np.array(rows), lines
                rows, lines = [], []
                progress(consumed)
    except ScrewError as e:  # the targets above the bad line are solved and printed first
        failure = e
    if rows:
        yield np.array(rows), lines
    progress(consumed)
    if failure is not None:
        raise failure


def _target(text: str, label: str, lineno: int, allowed, position_only: bool, deg: bool) -> np.ndarray:
    """One ``--input`` line as a pose ``(4, 4)``, or a position ``(3,)`` with ``--position-only``."""
    fields = [f for f in re.split(r"[,\s]+", text) if f]
    if len(fields) not in allowed:
        want = ", ".join(f"{k} ({COUNTS[k]})" for k in allowed)
        hint = "" if position_only or len(fields) != 3 else "; 3 numbers need --position-only"
        raise ScrewError(f"{label}, line {lineno}: expected {want} numbers, got {len(fields)}{hint}")
    angle = len(fields) == 6  # x y z roll pitch yaw: the angles as Q takes them, read by _angles below
    x = np.array([0.0 if angle and c >= 3 else number(f, f"{label}, line {lineno}, column {c + 1}")
                  for c, f in enumerate(fields)])
    try:
        if len(x) == 16:
            g = library.check_targets(x.reshape(4, 4))
        elif len(x) == 7:
            g = library.pose(x[:3], quaternion_wxyz=x[3:])
        elif len(x) == 6:
            g = library.pose(x[:3], rpy=_angles(fields[3:], "roll, pitch, yaw", deg))
        else:
            return x
    except ScrewError as e:
        raise ScrewError(f"{label}, line {lineno}: {e}") from None
    return g[:3, 3] if position_only else g


@click.command("ik")
@robot_argument
@click.option("--position", nargs=3, metavar="X Y Z", callback=_numbers, help="Target position of the tip, metres.")
@click.option("--quaternion", nargs=4, metavar="W X Y Z", callback=_numbers,
              help="Target orientation as a quaternion (w, x, y, z); normalised.")
@click.option("--rpy", nargs=3, metavar="R P Y",
              help="Target orientation as roll, pitch, yaw (URDF: Rz(yaw) Ry(pitch) Rx(roll)); degrees with --deg.")
@click.option("--matrix", nargs=16, metavar="M11 ... M44", callback=_numbers,
              help="The whole target pose: 16 numbers, row by row.")
@click.option("--position-only", is_flag=True, help="Reach the position, whatever the orientation.")
@click.option("--input", "input_file", metavar="FILE",
              help="Many targets, one per line: 7 (x y z qw qx qy qz), 6 (x y z r p y), 3 (--position-only) or 16 "
                   "numbers; - is stdin.")
@click.option("--q0", metavar="Q", help="The first start, n values in one argument ('0 -1.57 ...' or 0,-1.57,...); "
                                         "default: the middle of each joint's range.")
@click.option("--seed", type=Count(0, MOST_SEED), default=0, show_default=True,
              help="Seed of the random restarts: the same seed gives the same answers.")
@click.option("--restarts", type=Count(0, library.MAX_RESTARTS), default=library.RESTARTS, show_default=True,
              help="Random starts (within the limits) tried after the first for a target not yet solved.")
@click.option("--tol", type=Real(0.0, strict=True), metavar="T",
              help="Success: position error <= T * max(1 m, robot size), rotation error <= T rad.  [default: 1e-9]")
@click.option("--deg", is_flag=True, help="Degrees for --rpy and --q0 in, and revolute values out (tables).")
@click.option("--all", "all_", is_flag=True,
              help="Every solution of one target: the closed form's, each with its branch label, else the distinct "
                   "ones found over all the starts.")
@click.option("--method", type=click.Choice(METHODS), default="auto", show_default=True,
              help="analytic: closed form by subproblems (docs/ik.md); numeric: damped Newton; auto: the closed "
                   "form where the chain has one.")
@click.option("--lock", "locks", multiple=True, metavar="NAME=VALUE",
              help="Hold a joint at a value (radians, degrees with --deg) for the closed form; repeatable.")
@click.option("--sweep", metavar="NAME[:N]",
              help="Sample a joint over its limits at N values (default 32) for the closed form, the others "
                   "solved at each; with --all every solution of every value.")
@click.option("--unique", is_flag=True, help="With --all: one solution per branch, not one per turn of joints "
                                              "whose range spans more than a turn.")
@click.option("--decomposition-tol", type=Real(0.0, strict=True), default=DECOMPOSITION_TOL, show_default=True,
              metavar="T",
              help="How far from meeting or parallel the axes may be for the closed form: T rad, T * size m.")
@chain_options
@ci_options("one test case per target (per line of --input), failed when it is not solved.")
@output_options_for("Print JSON: one object per target (per solution with --all) and line.")
@cluster_options
@debug_option
def ik(robot, position, quaternion, rpy, matrix, position_only, input_file, q0, seed, restarts, tol, deg, all_,
       method, locks, sweep, unique, decomposition_tol, base, tip, fmt, junit, as_json, as_csv, precision,
       dask_address=None, dask_chunk=None, unordered=False):
    """Inverse kinematics: joint values that put the tool at a pose.

    Newton-Raphson on the body twist error V_b = log(g_st(q)^-1 g_target) (MLS chapter 3), damped
    (Levenberg-Marquardt) near singularities, within the joint limits, from the middle of the joint
    ranges and then from seeded random starts. Prints the solution per joint with its limits, and
    the residual. Exit 0 when every target is solved, 1 when one is not (its best answer is printed),
    2 on bad input.

    \b
    Example:
      screw ik panda --position 0.4 0.1 0.5 --quaternion 0 1 0 0
      screw ik ur5 --position 0.3 0.2 0.4 --rpy 180 0 90 --deg
      screw ik elbow --position 0.2 0.5 0.3 --rpy 0.1 0.2 0.3 --all
      screw ik ur5_limited --position 0.3 0.2 0.4 --rpy 180 0 90 --deg --all
      screw ik panda --position 0.5 0 0.3 --position-only --json
      screw ik panda --input targets.txt --csv > solutions.csv
      screw ik panda --input targets.txt --format github --junit ik.xml
    """
    from ..render import ci

    fmt = report_format(fmt, as_json, as_csv)
    if input_file is not None:
        if position is not None or quaternion is not None or rpy is not None or matrix is not None:
            raise ScrewError("--input reads every target from the file: leave out --position, --quaternion, --rpy "
                             "and --matrix")
        if all_:
            raise ScrewError("--all lists the solutions of one target: leave out --input")
        if input_file == "-" and robot == "-":
            raise ScrewError("ROBOT and --input cannot both be - (standard input): pass one of them as a file")
        target = None
    else:
        target = _single_target(position, quaternion, rpy, matrix, position_only, deg)
    where = cluster_for(input_file, dask_address, dask_chunk, unordered)
    if where is not None and (fmt == "github" or junit):
        raise ScrewError(CI_HERE)
    chain = load(robot, base=base, tip=tip)
    start = None if q0 is None else _q0(chain, q0, deg)
    options = dict(seed=seed, restarts=restarts, tol=tol, position_only=position_only)
    lock = _locks(chain, locks, deg)
    swept = _sweep(chain, sweep, lock)
    closed = dict(method=method, lock=lock, sweep=swept, decomposition_tol=decomposition_tol)
    if lock and method == "numeric":
        raise ScrewError("--lock holds joints for the closed form: leave out --method numeric")
    if swept is not None and method == "numeric":
        raise ScrewError("--sweep samples a joint for the closed form: leave out --method numeric")
    if unique and not all_:
        raise ScrewError("--unique keeps one solution per branch of --all: add --all")
    tols = library.tolerances(chain, tol)
    out = reporter(fmt, junit, "screw ik", ci.Where(robot=robot, input=input_file), precision, deg, command="ik",
                   chain=chain, position_only=position_only, tol=tols)
    unsolved = 0
    if target is not None:
        result = chain.ik_detailed(target[None], start, **closed, **options)
        if all_:
            found = _all(chain, target, start, closed, options, unique)
            if len(found.q):
                result = found
        out.render(Solved(np.broadcast_to(target, (len(result.q),) + target.shape), result, (), all_))
        unsolved = int(np.sum(~result.success))
    else:
        solving = Solving(description(chain)[0][0], start, closed, options, fmt, precision, deg, position_only,
                          tols, CHUNK if fmt == "table" else 1)
        if where is not None:
            tally = [0, 0]

            def add(part):
                if part.tally is not None:
                    tally[0] += part.tally[0]
                    tally[1] += part.tally[1]

            in_cluster(solving, input_file, out, None, *where, said=lambda events, count: None, on_part=add)
            unsolved, count = tally
        else:
            with open_input(input_file) as (stream, label, size), Progress(label, size) as bar:
                unsolved = solving.solve(chain, out, stream, label, bar.update)
            count = out.count
        out.count = count
    out.close()
    if unsolved:
        if out.count > 1:
            warn(f"{unsolved} of {out.count} targets not solved")
        click.get_current_context().exit(1)


@dataclass(frozen=True)
class Solving(spread.Job):
    """The targets of an ``--input`` stream solved and rendered, chunk by chunk: here, or in the tasks of a
    ``--dask`` run (the chain as its description)."""

    chain_description: tuple
    start: object
    closed: dict
    options: dict
    fmt: str
    precision: int
    deg: bool
    position_only: bool
    tol: object
    head_rows: int = 1

    def solve(self, chain, out, stream, label: str, progress=None, *, first_line: int = 0, head: bool = False,
              part: bool = False) -> int:
        """Solve and render the targets of ``stream``; the number not solved. ``head``: the first chunk only."""
        unsolved = 0
        chunks = _rows(stream, label, self.position_only, self.deg, progress or (lambda _: None), first_line,
                       self.head_rows if head else CHUNK)
        for targets, lines in chunks:
            result = chain.ik_detailed(targets, self.start, **self.closed, **self.options)
            out.render(Solved(targets, result, tuple(lines), False))
            unsolved += int(np.sum(~result.success))
            if head:
                chunks.close()
                break
        if out.count == 0 and not part:
            raise ScrewError(f"{label}: no targets found; write one per line, e.g. 0.4 0.1 0.5 1 0 0 0")
        return unsolved

    def answer(self, stream, out, look, part, *, label, first_line, reading, state, head) -> None:
        from ...analysis.scan import _worker_chain

        chain = _worker_chain(self.chain_description)
        r: Any = render.get(self.fmt, out, precision=self.precision, deg=self.deg, console=look.console(out),
                            command="ik", chain=chain, position_only=self.position_only, tol=self.tol)
        r.say = part.notes.append
        r.resume(state)
        unsolved = 0
        try:
            unsolved = self.solve(chain, r, stream, label, first_line=first_line, head=head, part=not head)
        finally:
            part.tally, part.rows = (unsolved, r.count), r.count
            part.state, part.heading = r.state(), r.heading()
            part.reading = (None, None, 0)


def _locks(chain, locks, deg: bool) -> dict[str, float]:
    """``{name: value}`` from ``--lock NAME=VALUE`` options (the value in degrees with ``--deg`` for a revolute)."""
    out: dict[str, float] = {}
    for text in locks:
        name, eq, value = text.partition("=")
        name = name.strip()
        if not eq or not name or not value.strip():
            raise ScrewError(f"--lock {text!r}: expected NAME=VALUE, e.g. --lock {chain.joint_names[-1]}=0.3")
        if name in out:
            raise ScrewError(f"--lock {name} is given twice")
        x = number(value.strip(), f"--lock {name}")
        if name in chain.joint_names and deg and chain.variable_kinds[chain.joint_names.index(name)] != "prismatic":
            x = float(np.radians(x))
        out[name] = x
    return out


def _sweep(chain, text, lock):
    """``(name, count)`` from ``--sweep NAME[:N]`` (checked against the chain), or None."""
    if text is None:
        return None
    name, colon, count = text.partition(":")
    name = name.strip()
    if not name:
        raise ScrewError(f"--sweep {text!r}: expected NAME or NAME:N, e.g. --sweep {chain.joint_names[-1]}:32")
    n = SWEEP
    if colon:
        try:
            n = int(count.strip())
        except ValueError:
            raise ScrewError(f"--sweep {text!r}: N must be a whole number, e.g. {name}:32") from None
    chain.sweep_values((name, n), lock)  # the name, the count and the range checked here, once
    return (name, n)


def _all(chain, target, start, closed, options, unique: bool):
    """Every solution of one target: the closed form's valid ones, branch by branch, where the chain has one
    (and the method allows), else the numeric solver's distinct solutions over all its starts."""
    method, lock, sweep = closed["method"], closed["lock"], closed["sweep"]
    if method != "numeric":
        try:
            s = chain.ik_all(target, lock, sweep=sweep, unique=unique, tol=options["tol"],
                             decomposition_tol=closed["decomposition_tol"], position_only=options["position_only"])
        except NoClosedForm:
            if method == "analytic" or lock or sweep is not None:
                raise
        else:
            k = np.flatnonzero(s.valid)
            n = len(k)
            return IKAnswer(s.q[k], np.ones(n, dtype=bool), s.position_error[k], s.rotation_error[k],
                            np.zeros(n, dtype=np.int64), np.full(n, "analytic", dtype=object),
                            np.array([s.branch[i] for i in k], dtype=object), s.singular[k],
                            s.free_joints[k], None if s.sweep_value is None else s.sweep_value[k])
    found = library.distinct(chain, target, start, **options)
    n = len(found.q)
    return IKAnswer(*found, np.full(n, "numeric", dtype=object), np.full(n, "", dtype=object),
                    np.zeros(n, dtype=bool))

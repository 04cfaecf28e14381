"""What the commands share: loading the chain, the renderer of the chosen format, ``--input`` files, the joint
limits check, and :func:`run`, the loop of the commands that evaluate configurations (fk, jacobian, singular).

Imported by the command modules of :mod:`screwcli.cli.commands` (never by ``screw --help``), so it imports
numpy and the library at its top.
"""

from __future__ import annotations

import math
import os
import stat
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import load
from ..analysis import validate
from ..constants import CHUNK
from ..errors import ScrewError
from ..model.multichain import MultiChain
from ..model.source import cannot_read
from . import cluster, configs, render, results
from .messages import warn
from .options import output_format
from .progress import Progress


def load_chain(robot, base, tip):
    """The chain of the ``ROBOT``, ``--base`` and ``--tip`` options."""
    return load(robot, base=base, tip=tip)


def load_chains(robot, base, tip, tips):
    """The chain of ``--base`` and one ``--tip`` (or none), or a MultiChain for several ``--tip`` or ``--tips``."""
    tip = tuple(tip) if isinstance(tip, (tuple, list)) else (tip,) if tip else ()
    if tips == "leaves":
        if tip:
            raise ScrewError("give --tip or --tips leaves, not both")
        return load(robot, base=base, leaves=True)
    if len(tip) > 1:
        return load(robot, base=base, tip=list(tip))
    return load_chain(robot, base, tip[0] if tip else None)


def renderer(as_json, as_csv, precision, deg=False):
    """The renderer of ``--json``/``--csv``/the table (refusing both flags at once)."""
    return render.get(output_format(as_json, as_csv), precision=precision, deg=deg)


CI_HERE = ("--format github and --junit FILE are made here, not on a cluster: leave out --dask (or set "
           "SCREW_DASK=off)")


def ci_reports(fmt: str, junit: str | None, suite: str, where, deg: bool = False, **options):
    """The CI reports asked for (``--format github``, ``--junit FILE``) as one renderer, or None. The JUnit file
    is opened here (a path that cannot be written is one line before any work), and left as it was if the
    command ends in an error or Ctrl-C."""
    import click

    from .render import ci

    parts: list[render.Renderer] = []
    if fmt == "github":
        parts.append(ci.GithubRenderer(where=where, deg=deg, **options))
    if junit:
        report = ci.JunitRenderer(junit, suite, where=where, deg=deg, **options)
        click.get_current_context().call_on_close(report.discard)
        parts.append(report)
    return None if not parts else parts[0] if len(parts) == 1 else ci.Tee(*parts)


def reporter(fmt: str, junit: str | None, suite: str, where, precision: int = 4, deg: bool = False,
             command: str | None = None, **options):
    """The renderer of ``--format`` (table, json, csv or github) and, with ``--junit FILE``, the JUnit report."""
    from .render import ci

    reports = ci_reports(fmt, junit, suite, where, deg, **options)
    if fmt == "github":
        return reports
    main = render.get(fmt, precision=precision, deg=deg, command=command, **options)
    return main if reports is None else ci.Tee(main, reports)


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


class OutsideLimits(ScrewError):
    """A value outside its joint's limits with --strict-limits; ``row`` is its configuration in the chunk."""

    def __init__(self, message: str, row: int):
        super().__init__(message)
        self.row = row


class Limits:
    """Warns (or, with --strict-limits, fails) on joint values outside the URDF's limits.

    What is said does not depend on how the rows are cut into chunks: the first :attr:`SHOWN` values outside
    their limits, and once per run a revolute value beyond a turn, in the order of the rows; with
    --strict-limits the first value outside fails the run (:class:`OutsideLimits`), after what the rows before
    it call for. ``record``: keep what would be said (:attr:`said`, one ``(events, count)`` per call) instead of
    saying it, for :meth:`say` to say in the client of a ``--dask`` run, range after range.
    """

    SHOWN = 5  # warnings printed before the rest are counted

    def __init__(self, chain, strict: bool, deg: bool, record: bool = False):
        self.chain, self.strict, self.deg = chain, strict, deg
        self.count = 0
        self.turns_warned = False  # an unlimited joint beyond one turn: warned once per run
        kinds = np.array([k != "prismatic" for k in chain.variable_kinds], dtype=bool)
        self.revolute = kinds.reshape(-1) if chain.n else np.zeros(0, dtype=bool)
        self.said: list | None = [] if record else None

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
        failure = None
        if self.strict and len(rows):
            failure = OutsideLimits(self._message(q, rows[0], cols[0], below, lines, label) + " (--strict-limits)",
                                    int(rows[0]))
            events = self._turns(q[: rows[0]], lines, label, only)
            count = 0
        else:
            shown = max(0, self.SHOWN - self.count)
            events = [(int(r), "limit", self._message(q, r, c, below, lines, label))
                      for r, c in zip(rows[:shown], cols[:shown], strict=True)]
            events = sorted(events + self._turns(q, lines, label, only), key=lambda e: (e[0], e[1] != "limit"))
            count = len(rows)
        self.say([(kind, msg) for _, kind, msg in events], count)
        if failure is not None:
            raise failure

    def say(self, events, count: int) -> None:
        """Say ``events`` (``(kind, message)``, kind ``limit`` or ``turns``) of ``count`` values outside their
        limits, within what the run says at most (or keep them, when recording)."""
        if self.said is not None:
            self.said.append((events, count))
            self.turns_warned = self.turns_warned or any(kind == "turns" for kind, _ in events)
            self.count += count
            return
        shown = max(0, self.SHOWN - self.count)
        for kind, msg in events:
            if kind == "limit" and shown:
                warn(msg)
                shown -= 1
            elif kind == "turns" and not self.turns_warned:
                warn(msg)
                self.turns_warned = True
        self.count += count

    def _message(self, q, r, c, below, lines, label) -> str:
        name, kind = self.chain.joint_names[c], self.chain.variable_kinds[c]
        side, bound = ("below its lower", self.chain.lower[c]) if below[r, c] else ("above its upper",
                                                                                    self.chain.upper[c])
        where = f"{label}, line {lines[r]}: " if label and lines else f"{label} " if label else ""
        msg = f"{where}{name} = {self._show(q[r, c], kind)} is {side} limit {self._show(bound, kind)}"
        if self._degrees_fit(q[r, c], c):
            msg += f" ({q[r, c]:.6g} deg would be inside: degrees? add --deg)"
        return msg

    def _degrees_fit(self, x: float, c: int) -> bool:
        """Whether the revolute value ``x``, typed without --deg, would be within its limits read as degrees."""
        tol = validate.LIMIT_TOL
        return (not self.deg and bool(self.revolute[c])
                and self.chain.lower[c] - tol <= math.radians(x) <= self.chain.upper[c] + tol)

    def _turns(self, q, lines, label, only) -> list:
        """A revolute joint without limits (continuous) may turn many times, but a value beyond 2π typed without
        --deg is more often degrees: said once per run, and allowed. ``[(row, "turns", message)]`` or ``[]``."""
        if self.deg or self.turns_warned or not self.chain.n:
            return []
        q = np.asarray(q, dtype=float).reshape(-1, self.chain.n)
        free = self.revolute & ~(np.isfinite(self.chain.lower) & np.isfinite(self.chain.upper))
        if only is not None:
            free = free & np.asarray(only, dtype=bool)
        rows, cols = np.nonzero(free & (np.abs(q) > 2 * np.pi))
        if not len(rows):
            return []
        r, c = rows[0], cols[0]
        where = f"{label}, line {lines[r]}: " if label and lines else f"{label} " if label else ""
        return [(int(r), "turns", f"{where}{self.chain.joint_names[c]} = {q[r, c]:.6g} rad is more than a turn "
                                  "(beyond 2π, allowed on a joint without limits): degrees? add --deg")]

    def within(self, rows: configs.Rows, label: str) -> tuple[configs.Rows, OutsideLimits | None]:
        """``rows`` checked (:meth:`__call__`): those before the first outside its limits with --strict-limits,
        and that failure (None when there is none), for the caller to answer the rows and then fail."""
        try:
            self(rows.q, rows.lines, label)
        except OutsideLimits as e:
            k = e.row
            return configs.Rows(rows.q[:k], rows.lines[:k], rows.start), e
        return rows, None

    def finish(self) -> None:
        if self.count > self.SHOWN:
            warn(f"... and {self.count - self.SHOWN} more values outside their joint limits")


class Answers:
    """The loop of fk, jacobian and singular: for each chunk of configurations, ``build(chain, batch)`` for each
    tip, rendered (and tallied, with ``tally``: an object with ``add(result)``); the same in a local run and in
    each task of a ``--dask`` one (:class:`Evaluation`).

    With several tips (a MultiChain), the configurations are over the union of the chains' variables; each
    tip's chain is given its own, and the renderer gets the chunk's answers for every tip at once.
    """

    def __init__(self, chain, build, renderer, tally=None):
        self.chain, self.build, self.renderer, self.tally = chain, build, renderer, tally
        self.several = isinstance(chain, MultiChain)
        self.parts = tuple(zip(chain.chains, chain.columns, strict=True)) if self.several else ((chain, slice(None)),)
        self.headers = [results.Header.of(c, self.several) for c, _ in self.parts]
        self.rows = 0

    def __call__(self, qa, lines, start, single) -> None:
        answers = [self.build(c, results.Batch(header, qa[:, cols], lines, start, single))
                   for (c, cols), header in zip(self.parts, self.headers, strict=True)]
        if self.tally is not None:
            for a in answers:
                self.tally.add(a)
        if self.several:
            self.renderer.render_tips(answers)
        else:
            self.renderer.render(answers[0])
        self.rows += len(qa)

    def input(self, stream, label: str, limits: Limits, deg: bool, progress=None, chunk: int | None = None,
              chunks: int | None = None, **where) -> None:
        """The configurations of an ``--input`` stream, ``chunks`` chunks at most (all by default); ``where``:
        :func:`configs.read_rows`'s ``first_line``, ``reading`` and ``part``. The rows before a bad line (or one
        outside its limits with --strict-limits) are answered before its error is raised."""
        try:
            rows_of = configs.read_rows(stream, label, self.chain, deg, chunk, progress, **where)
            for i, rows in enumerate(rows_of):
                rows, failure = limits.within(rows, label)
                if len(rows.q):
                    self(rows.q, rows.lines, rows.start, False)
                if failure is not None:
                    raise failure
                if chunks is not None and i + 1 >= chunks:
                    rows_of.close()
                    break
        except UnicodeDecodeError:
            raise ScrewError(f"{label}: not UTF-8 text; expected joint values, one per line") from None


@dataclass(frozen=True)
class Evaluation(cluster.Job):
    """fk, jacobian and singular on ranges of an ``--input`` file (``--dask``): the chain as its description
    (a tuple of them for several tips), ``build``, the tally's type and the output's options."""

    chains: tuple
    several: bool
    build: Any
    tally: Any
    fmt: str
    precision: int
    deg: bool
    strict_limits: bool
    head_rows: int = 1

    def chain(self):
        chains = tuple(_worker_chain(d) for d in self.chains)
        return MultiChain(chains) if self.several else chains[0]

    def answer(self, stream, out, look, part, *, label, first_line, reading, state, head) -> None:
        chain = self.chain()
        r = render.get(self.fmt, out, precision=self.precision, deg=self.deg, console=look.console(out))
        r.say = part.notes.append
        r.resume(state)
        limits = Limits(chain, self.strict_limits, self.deg, record=True)
        tally = None if self.tally is None else self.tally()
        answers = Answers(chain, self.build, r, tally)
        decided = configs.Reading(chain, self.deg, label) if reading is None else \
            configs.Reading.decided(chain, self.deg, label, *reading)
        try:
            if head:
                answers.input(stream, label, limits, self.deg, chunk=self.head_rows, chunks=1, reading=decided)
            else:
                answers.input(stream, label, limits, self.deg, first_line=first_line, reading=decided, part=True)
        finally:
            part.said, part.tally, part.rows = limits.said, tally, answers.rows
            part.state, part.heading = r.state(), r.heading()
            part.reading = (decided.sep, decided.order, decided.offset)


def _worker_chain(desc):
    from ..analysis.scan import _worker_chain as chain

    return chain(desc)


def description(chain):
    """The chains' compact descriptions (shipped to a cluster's workers once): ``(descriptions, several)``."""
    from ..analysis.scan import _description

    if isinstance(chain, MultiChain):
        return tuple(_description(c) for c in chain.chains), True
    return (_description(chain),), False


def cluster_for(input_file, dask_address, dask_chunk, unordered) -> tuple[str, int | None, bool] | None:
    """``(address, bytes per range, ordered)`` when ``--dask`` (else ``SCREW_DASK``) runs the ``--input`` file on a
    cluster, else None. ``SCREW_DASK`` is a default: it leaves to this machine what a cluster cannot take (a
    configuration on the command line, standard input, a pipe); ``--dask`` asks for the cluster, and says why not.
    ``--dask-chunk`` and ``--unordered`` say how to run on a cluster, and change nothing without one."""
    chunk = cluster.chunk_bytes(dask_chunk)
    where = cluster.address(dask_address)
    if where is None:
        return None
    explicit = dask_address is not None
    if input_file is None:
        if explicit:
            raise ScrewError("--dask runs an --input file on a cluster, in ranges: add --input FILE (one "
                             "configuration on the command line runs here)")
        return None
    if input_file == "-" or _not_a_file(input_file):
        if explicit:
            what = "standard input" if input_file == "-" else "not a regular file (a pipe or a device)"
            raise ScrewError(f"--input {input_file}: --dask reads the file in ranges, and this is {what}: save it to "
                             "a file first, or leave out --dask")
        return None
    return where, chunk, not unordered


def _not_a_file(name: str) -> bool:
    """Whether ``name`` is here and is not a regular file (a file only the workers have is theirs to open)."""
    try:
        return not stat.S_ISREG(os.stat(name).st_mode) and not stat.S_ISDIR(os.stat(name).st_mode)
    except OSError:
        return False


def in_cluster(job, input_file: str, r, tally, where: str, chunk: int | None, ordered: bool, said,
               on_part=None) -> None:
    """Run ``job`` on ``input_file`` on the cluster at ``where``; say what each range would have said (``said``:
    :meth:`Limits.say`) and merge its tallies into ``tally`` (or hand the range to ``on_part``), range after range
    as they are written."""
    from . import spread

    with cluster.client(where) as client, Progress(input_file, None) as bar:
        if on_part is None:
            def on_part(part):
                for events, count in part.said:
                    said(events, count)
                if tally is not None and part.tally is not None:
                    tally.merge(part.tally)

        spread.run(client, job, input_file, spread.Look.of(r), chunk=chunk, ordered=ordered, on_part=on_part,
                   progress=bar)


def run(build, robot, base, tip, q, assignments, home, deg, input_file, strict_limits, as_json, as_csv,
        precision, tips=None, tally=None, dask_address=None, dask_chunk=None, unordered=False, out=None):
    """Load the chain, read the configurations, and render ``build(chain, batch)`` for each chunk (:class:`Answers`;
    ``tally.add(result)`` for each result). With ``dask_address`` (``--dask``, else ``SCREW_DASK``), an
    ``--input`` file runs on that cluster in ranges of ``dask_chunk`` bytes (:mod:`screwcli.cli.spread`); the
    tallies of the ranges merge into ``tally`` (``tally.merge(other)``), the same as the local run's. ``out``: the
    caller's renderer (the CI reports of ``--format github`` and ``--junit``, made here only), else that of
    ``--json``/``--csv``/the table.
    """
    fmt = output_format(as_json, as_csv)  # refuse --json --csv before any work
    if input_file is not None:
        if q or assignments or home:
            raise ScrewError("--input reads every configuration from the file: leave out Q, --set and --home")
        if input_file == "-" and robot == "-":
            raise ScrewError("ROBOT and --input cannot both be - (standard input): pass one of them as a file")
    where = cluster_for(input_file, dask_address, dask_chunk, unordered)
    if out is not None and where is not None:
        raise ScrewError(CI_HERE)
    chain = load_chains(robot, base, tip, tips)
    several = isinstance(chain, MultiChain)
    if several and as_csv:
        raise ScrewError(f"--csv holds one chain's table, and {len(chain)} tips were asked for: give one --tip, "
                         "or use --json (one object per tip)")
    r = out if out is not None else renderer(as_json, as_csv, precision, deg)
    limits = Limits(chain, strict_limits, deg)
    answers = Answers(chain, build, r, tally)
    if input_file is None:
        qa = configs.from_arguments(chain, q, assignments, home, deg)[None]
        limits(qa)
        answers(qa, (), 0, True)
    elif where is not None:
        descs, several = description(chain)
        job = Evaluation(descs, several, build, None if tally is None else type(tally), fmt, precision, deg,
                         strict_limits, CHUNK if fmt == "table" else 1)  # a table's columns: from the first chunk
        in_cluster(job, input_file, r, tally, *where, said=limits.say)
    else:
        with open_input(input_file) as (stream, label, size), Progress(label, size) as bar:
            answers.input(stream, label, limits, deg, progress=bar.update)
    limits.finish()
    r.close()

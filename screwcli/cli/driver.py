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

import numpy as np

from .. import load
from ..analysis import validate
from ..errors import ScrewError
from ..model.multichain import MultiChain
from ..model.source import cannot_read
from . import configs, render, results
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
        self.turns_warned = False  # an unlimited joint beyond one turn: warned once per run
        kinds = np.array([k != "prismatic" for k in chain.variable_kinds], dtype=bool)
        self.revolute = kinds.reshape(-1) if chain.n else np.zeros(0, dtype=bool)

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
            if self._degrees_fit(q[r, c], c):
                msg += f" ({q[r, c]:.6g} deg would be inside: degrees? add --deg)"
            if self.strict:
                raise ScrewError(f"{msg} (--strict-limits)")
            warn(msg)
        self.count += len(rows)
        self._turns(q, lines, label, only)

    def _degrees_fit(self, x: float, c: int) -> bool:
        """Whether the revolute value ``x``, typed without --deg, would be within its limits read as degrees."""
        tol = validate.LIMIT_TOL
        return (not self.deg and bool(self.revolute[c])
                and self.chain.lower[c] - tol <= math.radians(x) <= self.chain.upper[c] + tol)

    def _turns(self, q, lines, label, only) -> None:
        """A revolute joint without limits (continuous) may turn many times, but a value beyond 2π typed without
        --deg is more often degrees: said once per run, and allowed."""
        if self.deg or self.turns_warned or not self.chain.n:
            return
        q = np.asarray(q, dtype=float).reshape(-1, self.chain.n)
        free = self.revolute & ~(np.isfinite(self.chain.lower) & np.isfinite(self.chain.upper))
        if only is not None:
            free = free & np.asarray(only, dtype=bool)
        rows, cols = np.nonzero(free & (np.abs(q) > 2 * np.pi))
        if not len(rows):
            return
        r, c = rows[0], cols[0]
        where = f"{label}, line {lines[r]}: " if label and lines else f"{label} " if label else ""
        warn(f"{where}{self.chain.joint_names[c]} = {q[r, c]:.6g} rad is more than a turn (beyond 2π, allowed on a "
             "joint without limits): degrees? add --deg")
        self.turns_warned = True

    def finish(self) -> None:
        if self.count > self.SHOWN:
            warn(f"... and {self.count - self.SHOWN} more values outside their joint limits")


def run(build, robot, base, tip, q, assignments, home, deg, input_file, strict_limits, as_json, as_csv,
         precision, tips=None):
    """Load the chain, read the configurations, and render ``build(chain, batch)`` for each chunk.

    With several tips (a MultiChain), the configurations are over the union of the chains' variables; each
    tip's chain is given its own, and the renderer gets the chunk's answers for every tip at once.
    """
    output_format(as_json, as_csv)  # refuse --json --csv before any work
    if input_file is not None:
        if q or assignments or home:
            raise ScrewError("--input reads every configuration from the file: leave out Q, --set and --home")
        if input_file == "-" and robot == "-":
            raise ScrewError("ROBOT and --input cannot both be - (standard input): pass one of them as a file")
    chain = load_chains(robot, base, tip, tips)
    several = isinstance(chain, MultiChain)
    if several and as_csv:
        raise ScrewError(f"--csv holds one chain's table, and {len(chain)} tips were asked for: give one --tip, "
                         "or use --json (one object per tip)")
    parts = tuple(zip(chain.chains, chain.columns, strict=True)) if several else ((chain, slice(None)),)
    headers = [results.Header.of(c, several) for c, _ in parts]
    r = renderer(as_json, as_csv, precision, deg)
    limits = Limits(chain, strict_limits, deg)

    def answer(qa, lines, start, single):
        answers = [build(c, results.Batch(header, qa[:, cols], lines, start, single))
                   for (c, cols), header in zip(parts, headers, strict=True)]
        if several:
            r.render_tips(answers)
        else:
            r.render(answers[0])

    if input_file is None:
        qa = configs.from_arguments(chain, q, assignments, home, deg)[None]
        limits(qa)
        answer(qa, (), 0, True)
    else:
        with open_input(input_file) as (stream, label, size), Progress(label, size) as bar:
            try:
                for rows in configs.read_rows(stream, label, chain, deg, progress=bar.update):
                    limits(rows.q, rows.lines, label)
                    answer(rows.q, rows.lines, rows.start, False)
            except UnicodeDecodeError:
                raise ScrewError(f"{label}: not UTF-8 text; expected joint values, one per line") from None
    limits.finish()
    r.close()

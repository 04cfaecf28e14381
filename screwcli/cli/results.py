"""What each command hands its renderer: small immutable records filled by calling the library.

Every record holds plain numpy arrays, batch first (``k`` configurations of one chunk); a renderer only
formats them. The builders below call the library (``chain.fk``, :mod:`screwcli.quaternion`,
:mod:`screwcli.euler`, :mod:`screwcli.screws`, :mod:`screwcli.analysis.singularity`) and compute nothing themselves.
Each record's ``command`` property names the command, which the renderers dispatch on.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ..errors import ScrewError
from ..lie import euler, quaternion, screws
from ..model import loader
from .messages import flag_words


class Header(NamedTuple):
    """Which chain a result is about."""

    robot: str
    base: str
    tip: str
    joints: tuple[str, ...]
    kinds: tuple[str, ...]  # per variable
    several: bool = False  # one of several tips answered together (--tip repeated, --tips leaves)

    @classmethod
    def of(cls, chain, several: bool = False) -> Header:
        return cls(chain.robot, chain.base, chain.tip, tuple(chain.joint_names), tuple(chain.variable_kinds),
                   several)


class Batch(NamedTuple):
    """Configurations of one chunk: ``q`` ``(k, n)`` (radians, metres) and their input line numbers.

    ``single`` is True for a configuration given on the command line (rendered in full), False for rows of
    an ``--input`` file (rendered one row each); ``start`` numbers the chunk's first row in the whole input.
    """

    header: Header
    q: np.ndarray
    lines: tuple[int, ...]
    start: int
    single: bool

    @property
    def size(self) -> int:
        """The number of configurations."""
        return len(self.q)


class FkResult(NamedTuple):
    """``g_st(q)`` and its readings: position, quaternion ``(w, x, y, z)``, roll-pitch-yaw and ZYZ angles."""

    batch: Batch
    pose: np.ndarray  # (k, 4, 4)
    quaternion_wxyz: np.ndarray  # (k, 4)
    rpy: np.ndarray  # (k, 3) roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)
    zyz: np.ndarray  # (k, 3) intrinsic ZYZ: R = Rz(a) Ry(b) Rz(c)

    @property
    def command(self) -> str:
        return "fk"


class JacobianResult(NamedTuple):
    """The ``6 x n`` manipulator Jacobian in one frame, rows ``vx vy vz wx wy wz``."""

    batch: Batch
    frame: str
    jacobian: np.ndarray  # (k, 6, n)

    @property
    def command(self) -> str:
        return "jacobian"


CLOSE_TO_SINGULAR = 1e-3  # without --threshold, an inverse condition below this is flagged (not a verdict)


class SingularResult(NamedTuple):
    """A :class:`screwcli.SingularityReport` for the chunk, and the near-singular test.

    ``value`` is ``measure`` per configuration; ``near`` is ``value < limit``, where ``limit`` is the
    ``threshold`` given (then near-singular is a verdict) or :data:`CLOSE_TO_SINGULAR` (a flag only).
    """

    batch: Batch
    report: Any
    measure: Any  # screwcli.analysis.scan.Measure
    threshold: float | None
    limit: float
    value: np.ndarray  # (k,)
    near: np.ndarray  # (k,) bool

    def verdict(self, i: int) -> str:
        """``singular``, ``near-singular`` (only with a threshold) or ``regular``."""
        if self.report.singular[i]:
            return "singular"
        return "near-singular" if self.near[i] and self.threshold is not None else "regular"

    @property
    def command(self) -> str:
        return "singular"


def shell_word(text: str) -> str:
    """``text`` as one shell word on one line: ``shlex.quote`` where every character is printable, else
    ANSI-C quoting (``$'...'``, bash, zsh and ksh; POSIX sh since 2024) with each unprintable character escaped,
    so no line break, terminal escape or quote in a name can end the word or the line.

    >>> print(shell_word("panda"), shell_word("a b"), shell_word("it's"), shell_word("a\\nb"))
    panda 'a b' 'it'"'"'s' $'a\\nb'
    """
    text = str(text)
    if text.isprintable():
        return shlex.quote(text)
    out = []
    for c in text:
        o = ord(c)
        if c in "\\'":
            out.append("\\" + c)
        elif c == "\n":
            out.append("\\n")
        elif c == "\t":
            out.append("\\t")
        elif 0xDC80 <= o <= 0xDCFF:  # a byte of a file name that is not UTF-8 (os.fsdecode's surrogateescape)
            out.append(f"\\x{o - 0xDC00:02x}")
        elif c.isprintable():
            out.append(c)
        elif o < 0x80:
            out.append(f"\\x{o:02x}")
        else:
            out.append(f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}")
    return "$'" + "".join(out) + "'"


@dataclass(frozen=True)
class Invocation:
    """The parts of the command line that a reproducing ``screw singular`` needs."""

    robot: str
    base: str | None = None
    tip: str | None = None
    tol: float | None = None

    def command(self, q) -> str:
        """``screw singular ROBOT q1 ... qn`` (full precision; ``repr`` round-trips) with the chain's options."""
        return " ".join(self.words(q))

    def command_lines(self, q, width: int) -> list[str]:
        """:meth:`command` folded between words into lines of at most ``width`` characters (where no word is
        longer), each but the last ending in a shell line continuation, so it still pastes as one command."""
        lines, line = [], ""
        for w in self.words(q):
            if line and len(line) + 1 + len(w) + 2 > width:
                lines.append(line + " \\")
                line = "    " + w
            else:
                line = f"{line} {w}" if line else w
        return [*lines, line]

    def words(self, q) -> list[str]:
        """The shell words of :meth:`command`, each quoted."""
        words = ["screw", "singular", shell_word(self.robot), *(repr(float(x)) for x in q)]
        if self.base is not None:
            words += ["--base", shell_word(self.base)]
        if self.tip is not None:
            words += ["--tip", shell_word(self.tip)]
        if self.tol is not None:
            words += ["--tol", repr(float(self.tol))]
        return words


class ScanResult(NamedTuple):
    """A :class:`screwcli.ScanReport` and how the robot was named (for the reproducing command lines)."""

    report: Any
    how: Invocation
    kinds: tuple[str, ...]  # per variable, for --deg

    @property
    def command(self) -> str:
        return "scan"


class Compared(NamedTuple):
    """What ``screw diff`` found: a :class:`screwcli.analysis.diff.DiffReport`."""

    report: Any  # screwcli.DiffReport

    @property
    def command(self) -> str:
        return "diff"


class Solved(NamedTuple):
    """Targets and their :class:`screwcli.IKResult` (``k`` of each), the input lines they came from (empty for
    the command line), and whether the rows are the distinct solutions of one target (``--all``)."""

    targets: np.ndarray  # (k, 4, 4) poses or (k, 3) positions
    result: Any
    lines: tuple[int, ...]
    distinct: bool

    @property
    def command(self) -> str:
        return "ik"


class Exported(NamedTuple):
    """What ``screw export`` prints: a :class:`screwcli.analysis.export.ModernRobotics`."""

    export: Any

    @property
    def command(self) -> str:
        return "export"


class InfoResult(NamedTuple):
    """The chain as the book sees it, plus the pitch of each joint's twist (``inf`` for prismatic)."""

    chain: Any
    pitch: np.ndarray  # (m,)
    ik_family: str | None = None  # the closed-form family's summary, or None with
    ik_family_reason: str | None = None  # why the chain has none

    @property
    def command(self) -> str:
        return "info"


class TreeResult(NamedTuple):
    """The whole link tree and the candidate tips, for ``screw info`` on a file whose tip must be chosen."""

    robot: str
    source: str
    base: str
    root: str
    tree: tuple  # every joint, as screwcli.model.chain.TreeJoint
    candidates: tuple[tuple[str, int], ...]  # (tip, joints from base), best first

    @property
    def command(self) -> str:
        return "tree"


class RobotRow(NamedTuple):
    name: str
    joints: int | None  # the default chain's variables; None when it cannot be built without --tip
    tip: str | None
    source: str
    description: str  # computed: what the table names it, and the chain's joint types (or why it has none)
    path: str
    kinds: str = ""  # the chain's joint types, e.g. "6R", "RRPRRR", "P7R"; "" when the chain does not load
    loads: bool = True  # whether the default chain loads (no tip to choose, no refused file)


class RobotsResult(NamedTuple):
    robots: tuple[RobotRow, ...]

    @property
    def command(self) -> str:
        return "robots"


class CheckResult(NamedTuple):
    """A :class:`screwcli.CheckReport`; ``strict`` counts warnings as failures; ``file`` is the FILE argument as
    given (for the CI reports)."""

    report: Any
    strict: bool = False
    file: str | None = None

    @property
    def command(self) -> str:
        return "check"

    @property
    def failed(self) -> bool:
        return bool(self.report.errors or (self.strict and self.report.warnings))


# ---------------------------------------------------------------------------------------------- builders
def finite(batch: Batch, what: str, *arrays) -> None:
    """Raise, naming the first configuration (its line with ``--input``) and its largest joint value, unless
    every number of ``arrays`` (batch first) is finite: nothing that is not is ever printed (docs/limits.md)."""
    bad = np.zeros(batch.size, dtype=bool)
    for a in arrays:
        a = np.asarray(a, dtype=float).reshape(batch.size, -1)
        bad |= ~np.all(np.isfinite(a), axis=-1)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    where = f"line {batch.lines[i]}" if batch.lines and not batch.single else "the configuration"
    q = batch.q[i]
    shown = ", ".join(f"{x:g}" for x in q[:8]) + (", ..." if q.size > 8 else "")
    raise ScrewError(f"{where}: the {what} is not finite at q = ({shown}): it overflows a double (the chain's "
                     "lengths, mimic multipliers and joint values, each up to 1e+100, multiply beyond 1.8e+308)")


def fk(chain, batch: Batch) -> FkResult:
    g = chain.fk(batch.q)
    R = g[..., :3, :3]
    out = FkResult(batch, g, quaternion.from_matrix(R), euler.matrix_to_rpy(R), euler.from_matrix(R, "zyz"))
    finite(batch, "pose", out.pose, out.quaternion_wxyz, out.rpy, out.zyz)
    return out


def jacobian(chain, batch: Batch, frame: str) -> JacobianResult:
    J = chain.jacobian(batch.q, frame)
    finite(batch, f"{frame} Jacobian", J)
    return JacobianResult(batch, frame, J)


def singular(chain, batch: Batch, tol: float | None, measure, threshold: float | None = None) -> SingularResult:
    """The report, and ``measure`` of the hybrid Jacobian (the report's own numbers for all six rows)."""
    from ..analysis import singularity  # singular's alone: fk and jacobian start without it
    from ..kinematics.conditioning import conditioning

    report = singularity.analyze(chain, batch.q, tol=tol)
    if measure.rows == "all":
        value = np.asarray(getattr(report, measure.name), dtype=float)
    else:
        value = getattr(conditioning(chain.jacobian(batch.q, "hybrid"), rows=measure.rows), measure.name)
    limit = CLOSE_TO_SINGULAR if threshold is None else float(threshold)
    finite(batch, "manipulability", report.singular_values, report.sigma_min, report.inverse_condition,
           report.yoshikawa, value)
    return SingularResult(batch, report, measure, threshold, limit, value, value < limit)


def info(chain) -> InfoResult:
    pitch = screws.twist_to_screw(chain.twists).pitch if len(chain.joints) else np.zeros(0)
    family, reason = None, None
    try:
        family = chain.ik_family().summary
    except ScrewError as e:  # NoClosedForm: the reason, e.g. "no closed form: axes 4, 5 and 6 miss ..."
        reason = str(e)
    return InfoResult(chain, np.asarray(pitch, dtype=float).reshape(len(chain.joints)), family, reason)


def tree(robot, base, error) -> TreeResult:
    """The tree of ``robot`` and the candidates of a "several possible tips" error from loading it."""
    from ..model.chain import TreeJoint

    t = loader.read_tree(loader.read_source(robot))
    joints = tuple(TreeJoint(j.name, j.kind, j.parent, j.child) for j in t.joints.values())
    return TreeResult(t.robot, t.label, error.link or t.root, t.root, joints, tuple(error.candidates))


def check(report, strict: bool = False, file: str | None = None) -> CheckResult:
    """A check report in the CLI's words: its messages name flags (``--tip``), not parameters (``tip=``)."""
    findings = tuple(f._replace(message=flag_words(f.message)) for f in report.findings)
    return CheckResult(report._replace(findings=findings), strict=strict, file=file)


def joint_types(kinds) -> str:
    """``R`` per revolute or continuous variable, ``P`` per prismatic, runs counted: ``6R``, ``RRRP``, ``P7R``."""
    letters = "".join("P" if k == "prismatic" else "R" for k in kinds)
    if len(set(letters)) <= 1 and letters:
        return f"{len(letters)}{letters[0]}"
    if len(letters) <= 6:
        return letters
    runs, i = [], 0
    while i < len(letters):
        j = i
        while j < len(letters) and letters[j] == letters[i]:
            j += 1
        runs.append(f"{j - i if j - i > 1 else ''}{letters[i]}")
        i = j
    return "".join(runs)


def _label(description: str) -> str:
    """The name part of a table description (up to its first ``:``, ``;`` or ``(``): the rest may be stale."""
    cut = min((i for i in (description.find(c) for c in ":;(") if i > 0), default=len(description))
    return description[:cut].strip().rstrip(",")


def robots() -> RobotsResult:
    """Every robot name, with its default chain as computed (parsed without yourdfpy): variables, joint types,
    or why the name has no default chain."""
    from ..model.robots import entries  # the names table: `screw robots` reads it, a path needs none

    rows = []
    for e in entries():
        label = _label(e.description)
        try:
            src = loader.read_source(str(e.path))
            tree = loader.read_tree(src)
            chain = loader.build_chain(tree, None, e.tip, source=e.name, default_tip=e.tip)
        except ScrewError as err:
            reason = " ".join(str(err).split()).replace(str(e.path), e.name)
            if "several possible tips" in reason:
                reason = "several possible tips, choose one with --tip"
            rows.append(RobotRow(e.name, None, e.tip, e.source, f"{label}; no default chain: {reason} (screw info "
                                 f"{e.name} shows the tree)", str(e.path), "", False))
            continue
        kinds = joint_types(chain.variable_kinds)
        rows.append(RobotRow(e.name, chain.n, chain.tip, e.source, f"{label}, {kinds}" if kinds else label,
                             str(e.path), kinds, True))
    return RobotsResult(tuple(rows))

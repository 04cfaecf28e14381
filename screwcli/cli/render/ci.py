"""Reports that CI systems read: GitHub Actions workflow commands and JUnit XML.

For every command with a verdict (``check``, ``diff``, ``singular``, ``scan``, ``ik``), one model for both: a
command's results become :class:`Outcome` records (one per file and chain checked, per configuration of
``singular --input``, per target of ``ik``), each holding its :class:`Finding` records.

- :class:`GithubRenderer` (``--format github``): one ``::error file=F,line=L,title=CODE::message`` (or
  ``::warning``, ``::notice``) line per finding, the syntax of GitHub's workflow commands, escaped as GitHub's
  toolkit escapes (``%``, CR and LF in the message; also ``:`` and ``,`` in the properties), as
  ``ruff --output-format github`` prints them.
- :class:`JunitRenderer` (``--junit FILE``): a JUnit XML report (``<testsuites>`` of one ``<testsuite>`` of
  ``<testcase>``, a ``<failure>`` per case with error findings, carrying their messages; ``<error>`` for a file
  that cannot be read; other findings in ``<system-out>``) of the shape GitLab, Jenkins and Azure read: the counts
  (``tests``, ``failures``, ``errors``, ``skipped``) on every suite, ``name`` and ``classname`` on every case. The
  cases are spooled to a temporary file as they come (an ``--input`` of millions of lines holds no list of them),
  and the report is written next to FILE and renamed onto it at the end: FILE is whole, or untouched.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from collections.abc import Iterable, Iterator
from typing import NamedTuple
from xml.etree import ElementTree as ET

from ...errors import ScrewError
from ..messages import flag_words
from .base import Renderer


class Finding(NamedTuple):
    """What a report says about an :class:`Outcome`: ``level`` is ``error`` (a failure of the case), ``warning``
    or ``notice``; ``title`` a stable code (``zero_axis``, ``singular``); ``line`` where it is known."""

    level: str
    title: str
    message: str
    line: int | None = None
    file: str | None = None  # when not the case's (a xacro file's finding in a file it includes)


class Outcome(NamedTuple):
    """One JUnit test case: ``classname`` (the file), ``name`` (the chain, configuration or target), the file and
    line of its annotations, its findings; ``unreadable``: the case could not run (a JUnit ``<error>``)."""

    classname: str | None
    name: str
    file: str | None = None
    line: int | None = None
    findings: tuple[Finding, ...] = ()
    unreadable: bool = False
    skipped: str | None = None


class Unreadable(NamedTuple):
    """A file that could not be read at all (``screw check FILE...`` goes on with the others): its one line."""

    file: str
    message: str

    @property
    def command(self) -> str:
        return "unreadable"


def shown(name: str | None) -> str | None:
    """A ``ROBOT`` or ``--input`` argument as a report names it: ``<stdin>`` for ``-``."""
    return None if name is None else "<stdin>" if name == "-" else str(name)


# ---------------------------------------------------------------------------------------------- GitHub
def _escape_data(text: str) -> str:
    return str(text).replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def _escape_property(text: str) -> str:
    return _escape_data(text).replace(":", "%3A").replace(",", "%2C")


def github(level: str, message: str, *, file: str | None = None, line: int | None = None,
           title: str | None = None) -> str:
    """One GitHub Actions annotation line (without its newline); ``level`` is ``error``, ``warning`` or ``notice``.

    Example:
        >>> github("error", "joint 'j2' has a zero axis", file="arm.urdf", line=12, title="zero_axis")
        "::error file=arm.urdf,line=12,title=zero_axis::joint 'j2' has a zero axis"
        >>> github("warning", "50% of 1,000\\nsamples", file="C:/a,b.urdf", title="x:y")
        '::warning file=C%3A/a%2Cb.urdf,title=x%3Ay::50%25 of 1,000%0Asamples'
    """
    props = [(k, v) for k, v in (("file", file), ("line", line), ("title", title)) if v is not None]
    head = f"::{level}" + (" " + ",".join(f"{k}={_escape_property(str(v))}" for k, v in props) if props else "")
    return f"{head}::{_escape_data(message)}"


def annotation_lines(outcome: Outcome) -> Iterator[str]:
    """The annotation lines of ``outcome``'s findings."""
    for f in outcome.findings:
        yield github(f.level, f.message, file=f.file or outcome.file,
                     line=f.line if f.line is not None else outcome.line, title=f.title)


# ---------------------------------------------------------------------------------------------- outcomes
_AT_LINE = re.compile(r"\bat line (\d+)\b")


def finding_line(message: str, joint: str | None, link: str | None, text: str | None,
                 expanded: bool = False) -> int | None:
    """The line of a finding: the ``at line N`` of its message, else the line of its joint's (or link's)
    element in ``text``. For an expanded xacro file (``expanded``), a message's line is the expanded
    document's, so only the element's line in the xacro file's own ``text`` is used (where it is written
    out there, not made by a macro)."""
    m = _AT_LINE.search(message)
    if m and not expanded:
        return int(m.group(1))
    if text is None:
        return None
    from ...analysis.validate import element_line

    return element_line(text, joint, link)


def _file_text(name: str | None) -> str | None:
    """A file's own text (for the lines of findings), or None (a robot name, standard input)."""
    if name is None or name == "-" or not os.path.isfile(name):
        return None
    try:
        with open(name, "rb") as f:
            return f.read(64 << 20).decode("utf-8", "replace")
    except OSError:
        return None


def _relative(path: str | None) -> str | None:
    """An included file as a repository path: relative to the working directory when it is below it."""
    if path is None or not os.path.isabs(path):
        return path
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def check_outcomes(result) -> list[Outcome]:
    """``screw check``: one case per chain checked, with the failing findings about it (its tip named in the
    message); the file's other failing findings in a case named ``file``, with the warnings (not failures, unless
    ``--strict``)."""
    rep, strict = result.report, result.strict
    name = getattr(result, "file", None) or rep.source
    file = shown(name)
    text = _file_text(name)
    expanded = str(name).lower().endswith(".xacro") or rep.expanded

    def finding(f) -> Finding:
        level = "error" if f.level == "error" or strict else "warning"
        if f.line_source == "xacro":  # the line of the xacro file (or of a file it includes) it came from
            return Finding(level, f.code, f.message, f.line, None if f.file == rep.source else _relative(f.file))
        if f.line_source == "expanded":  # the expanded document's: no line of a file in the repository
            return Finding(level, f.code, f.message)
        line = f.line if f.line is not None and not expanded else finding_line(f.message, f.joint, f.link, text,
                                                                                expanded)
        return Finding(level, f.code, f.message, line)

    found = [(f, finding(f)) for f in rep.findings]
    cases: list[Outcome] = []
    used: set[int] = set()
    for base, tip in rep.chains_checked:
        mine = [g for f, g in found if g.level == "error" and f"-> {tip}" in f.message]
        used.update(id(g) for g in mine)
        cases.append(Outcome(file, f"{base} -> {tip}", file, None, tuple(mine)))
    rest = tuple(g for _, g in found if g.level == "error" and id(g) not in used)
    notes = tuple(g for _, g in found if g.level != "error")  # no failures: the first case's output
    if rest or not cases:
        cases.insert(0, Outcome(file, "file", file, None, rest + notes))
    elif notes:
        cases[0] = cases[0]._replace(findings=cases[0].findings + notes)
    return cases


def _values(q, kinds, deg: bool) -> str:
    """Joint values as typed: radians (degrees with ``--deg``) for revolute joints, metres for prismatic ones."""
    out = []
    for x, k in zip(q, kinds, strict=True):
        x = float(x)
        out.append(f"{math.degrees(x) if deg and k != 'prismatic' else x:.6g}")
    return "(" + ", ".join(out) + ")"


def singular_outcomes(result, robot: str | None, input_file: str | None, deg: bool = False) -> list[Outcome]:
    """``screw singular``: one case per configuration (and tip): a failure when singular, or near-singular with
    ``--threshold``; a warning when only flagged as close to singular (no ``--threshold``)."""
    b, rep, m = result.batch, result.report, result.measure
    h = b.header
    src = shown(input_file) if input_file is not None else shown(robot)
    chain = f"{h.base} -> {h.tip}"
    out = []
    for i in range(b.size):
        line = b.lines[i] if b.lines and not b.single else None
        at = f" at line {line}" if line is not None else ""
        q = _values(b.q[i], h.kinds, deg)
        verdict = result.verdict(i)
        value = f"{m} {float(result.value[i]):.4g}"
        cases = "; ".join(f"{c.case} ({', '.join(c.joints)})" for c in rep.cases[i])
        tail = f" ({cases})" if cases else ""
        rank, full = int(rep.rank[i]), int(rep.full_rank)
        if verdict == "singular":
            f = Finding("error", "singular", f"{chain} singular{at}: rank {rank} of {full} at q = {q}{tail}")
        elif verdict == "near-singular":
            f = Finding("error", "near_singular", f"{chain} near-singular{at}: {value} below --threshold "
                        f"{result.limit:g} at q = {q}{tail}")
        elif result.near[i]:
            f = Finding("warning", "close_to_singular", f"{chain} close to singular{at}: {value} below "
                        f"{result.limit:g} (flagged only: no --threshold) at q = {q}{tail}")
        else:
            f = None
        name = (f"line {line}" if line is not None else f"q = {q}") + (f": {chain}" if h.several or
                                                                       line is None else "")
        out.append(Outcome(src, name, src, line, (f,) if f else ()))
    return out


def _diff_words(d, pose=None) -> str:
    def text(x, short=False):  # numbers in full (the shortest that round-trips): 0.1 -> 0.10000001 shows
        if isinstance(x, (list, tuple)):
            return " ".join(text(v, short) for v in x)
        if isinstance(x, float):
            return f"{x:.6g}" if short else repr(float(x))
        return str(x)

    if d.kind == "added":
        return f"joint {d.joint!r} added: {text(d.b)}"
    if d.kind == "removed":
        return f"joint {d.joint!r} removed: {text(d.a)}"
    if d.kind == "renamed":
        return f"joint {d.a!r} renamed to {d.b!r}"
    if d.kind == "pose" and pose is not None:
        most, unit = ((pose.max_position_error, "m") if d.field == "position" else (pose.max_rotation_error, "rad"))
        what = "position (m)" if d.field == "position" else "quaternion (w, x, y, z)"
        return (f"tip {pose.base} -> {pose.tip} {d.field} differs by up to {most:.3g} {unit} over {pose.samples} "
                f"samples; at the worst, {what} {text(d.a, True)} in A, {text(d.b, True)} in B")
    what = f"joint {d.joint!r} {d.field}" if d.joint else d.field
    return f"{what} changed: {text(d.a)} -> {text(d.b)}"


def diff_outcomes(result, b: str | None) -> list[Outcome]:
    """``screw diff A B``: a case per joint that differs (its differences the failures, on B's line of it where
    known), one for the tip pose (skipped when not compared), and one named ``joints`` when no joint differs."""
    rep = result.report
    file = shown(b)
    lines = getattr(rep, "b_lines", None) or {}
    by_joint: dict[str, list[Finding]] = {}
    pose: list[Finding] = []
    for d in rep.differences:
        title = d.kind if d.field is None else f"{d.kind} {d.field}"
        f = Finding("error", title, _diff_words(d, rep.pose), lines.get(d.joint) if d.joint else None)
        if d.kind == "pose":
            pose.append(f)
        else:
            by_joint.setdefault(f"joint {d.joint}" if d.joint else "root link", []).append(f)
    out = [Outcome(file, name, file, None, tuple(fs)) for name, fs in by_joint.items()]
    if not out:
        out.append(Outcome(file, "joints", file, None, ()))
    p = rep.pose
    if p is not None:
        out.append(Outcome(file, f"pose {p.base} -> {p.tip}", file, None, tuple(pose)))
    else:
        out.append(Outcome(file, "pose", file, None, (), skipped=flag_words(str(rep.pose_skipped))))
    return out


def scan_outcomes(report, robot: str | None, fail_above: float | None) -> list[Outcome]:
    """``screw scan``: one case per robot scanned, a failure when the near-singular fraction is above
    ``--fail-above``; otherwise the fractions as a notice."""
    file = shown(robot)
    f = report.fraction(report.near_singular)
    words = (f"{report.base} -> {report.tip}: singular {report.fraction(report.singular):.4g} "
             f"({report.singular:,} of {report.samples:,} samples), near-singular {f:.4g} "
             f"({report.near_singular:,}; {report.measure} < {report.threshold:g})")
    if fail_above is not None and f > fail_above:
        finding = Finding("error", "fail_above", f"{words} above --fail-above {fail_above:g}")
    else:
        finding = Finding("notice", "scan", words + (f" within --fail-above {fail_above:g}" if fail_above is not None
                                                     else ""))
    return [Outcome(file, f"{report.base} -> {report.tip}", file, None, (finding,))]


def ik_outcomes(solved, robot: str | None, input_file: str | None, position_only: bool, start: int) -> list[Outcome]:
    """``screw ik``: one case per target (``--input``: per line), a failure when it is not solved (the best answer's
    errors in the message). With ``--all`` the rows are one target's solutions: one case, failed if none reaches.
    ``start`` counts the targets before this chunk (their number when they come from the command line)."""
    r = solved.result
    src = shown(input_file) if input_file is not None else shown(robot)
    ok = [bool(x) for x in r.success]

    def off(i):
        text = f"{float(r.position_error[i]):.3g} m"
        return text if position_only else f"{text}, {float(r.rotation_error[i]):.3g} rad"

    if solved.distinct:
        best = min(range(len(ok)), key=lambda i: float(r.position_error[i])) if ok else None
        fs = () if any(ok) or best is None else (Finding("error", "not_solved", f"target not reached (--all); best "
                                                         f"answer off by {off(best)}"),)
        return [Outcome(src, "target", src, None, fs)]
    out = []
    for i, good in enumerate(ok):
        line = solved.lines[i] if solved.lines else None
        name = f"line {line}" if line is not None else f"target {start + i + 1}"
        t = solved.targets[i]
        p = t if t.shape == (3,) else t[:3, 3]
        at = f"target at line {line}" if line is not None else "target"
        at += f" (position {' '.join(f'{float(x):.6g}' for x in p)} m)"
        fs = () if good else (Finding("error", "not_solved", f"{at} not reached; best answer off by {off(i)}"),)
        out.append(Outcome(src, name, src, line, fs))
    return out


class Where(NamedTuple):
    """What the command line knows and the results do not: ROBOT (or diff's B) and ``--input`` as given, and
    ``scan --fail-above``."""

    robot: str | None = None
    input: str | None = None
    fail_above: float | None = None


class _Outcomes(Renderer):
    """The renderers of this module: each result made into :class:`Outcome` records, handed to :meth:`emit`."""

    def __init__(self, out=None, *, precision: int = 4, deg: bool = False, where: Where | None = None,
                 position_only: bool = False, **_renderer_options):
        super().__init__(out, precision=precision, deg=deg)
        self.where = where or Where()
        self.position_only = position_only
        self.count = 0  # ik targets (rows) seen, as the ik renderers count them: numbering those of the command line

    def emit(self, outcomes: Iterable[Outcome]) -> None:
        raise NotImplementedError

    def check(self, result) -> None:
        self.emit(check_outcomes(result))

    def unreadable(self, result: Unreadable) -> None:
        f = shown(result.file)
        self.emit([Outcome(f, "read", f, None, (Finding("error", "unreadable", result.message),), unreadable=True)])

    def singular(self, result) -> None:
        self.emit(singular_outcomes(result, self.where.robot, self.where.input, self.deg))

    def diff(self, result) -> None:
        self.emit(diff_outcomes(result, self.where.robot))

    def scan(self, result) -> None:
        self.emit(scan_outcomes(result.report, result.how.robot, self.where.fail_above))

    def ik(self, result) -> None:
        self.emit(ik_outcomes(result, self.where.robot, self.where.input, self.position_only, self.count))
        self.count += len(result.result.success)


class GithubRenderer(_Outcomes):
    """``--format github``: one annotation line per finding, written as each result comes."""

    def emit(self, outcomes: Iterable[Outcome]) -> None:
        text = "".join(line + "\n" for o in outcomes for line in annotation_lines(o))
        if text:
            self.out.write(text)


# ---------------------------------------------------------------------------------------------- JUnit
def _case_xml(o: Outcome) -> bytes:
    attrs = {"classname": o.classname or "", "name": o.name, "time": "0"}
    if o.file:
        attrs["file"] = o.file
    tc = ET.Element("testcase", attrs)
    failing = [f for f in o.findings if f.level == "error"]
    other = [f for f in o.findings if f.level != "error"]
    if o.unreadable:
        f = o.findings[0]
        ET.SubElement(tc, "error", type=f.title, message=f.message).text = f.message
    elif o.skipped is not None:
        ET.SubElement(tc, "skipped", message=o.skipped)
    elif failing:
        kind = failing[0].title if len(failing) == 1 else "findings"
        text = "\n".join(f"{f.title}: {f.message}" for f in failing)
        ET.SubElement(tc, "failure", type=kind, message=failing[0].message).text = text
    if other and not o.unreadable:
        ET.SubElement(tc, "system-out").text = "\n".join(f"{f.level}: {f.title}: {f.message}" for f in other)
    ET.indent(tc, space="  ", level=2)
    return b"    " + ET.tostring(tc, encoding="utf-8") + b"\n"


def _attr(text: str) -> str:
    return text.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace(">", "&gt;")


class JunitRenderer(_Outcomes):
    """``--junit FILE``: the cases spooled as they come; :meth:`close` writes FILE whole (a temporary file beside
    it, renamed onto it); :meth:`discard` (an error, Ctrl-C) leaves FILE as it was. Opening checks that FILE's
    directory takes a file, before any work: a ``--junit`` that cannot be written is one line, exit 2."""

    def __init__(self, path: str, suite: str, **kw):
        super().__init__(None, **kw)
        self.path, self.suite = str(path), suite
        self.tests = self.failures = self.errors = self.skipped = 0
        if os.path.isdir(self.path):
            raise ScrewError(f"--junit {self.path} is a directory; give a file name for the report")
        folder = os.path.dirname(os.path.abspath(self.path))
        try:
            fd, self._tmp = tempfile.mkstemp(prefix=f".{os.path.basename(self.path)}.", suffix=".tmp", dir=folder)
        except OSError as e:
            raise ScrewError(f"--junit {self.path}: cannot write: {e.strerror or e}") from None
        os.close(fd)
        self._body = tempfile.TemporaryFile()
        self._done = False

    def emit(self, outcomes: Iterable[Outcome]) -> None:
        for o in outcomes:
            self.tests += 1
            if o.unreadable:
                self.errors += 1
            elif o.skipped is not None:
                self.skipped += 1
            elif any(f.level == "error" for f in o.findings):
                self.failures += 1
            self._body.write(_case_xml(o))

    def close(self) -> None:
        if self._done:
            return
        counts = (f'tests="{self.tests}" failures="{self.failures}" errors="{self.errors}"')
        head = (f'<?xml version=\'1.0\' encoding=\'utf-8\'?>\n<testsuites name="screw" {counts} time="0">\n'
                f'  <testsuite name="{_attr(self.suite)}" {counts} skipped="{self.skipped}" time="0">\n')
        try:
            with open(self._tmp, "wb") as f:
                f.write(head.encode())
                self._body.seek(0)
                while chunk := self._body.read(1 << 20):
                    f.write(chunk)
                f.write(b"  </testsuite>\n</testsuites>\n")
            os.replace(self._tmp, self.path)
        except OSError as e:
            self.discard()
            raise ScrewError(f"--junit {self.path}: cannot write: {e.strerror or e}") from None
        self._done = True
        self._body.close()

    def discard(self) -> None:
        """Leave FILE as it was: the temporary file removed (after an error, or Ctrl-C)."""
        if self._done:
            return
        self._done = True
        self._body.close()
        try:
            os.unlink(self._tmp)
        except OSError:
            pass


class Tee(Renderer):
    """Every result handed to each of ``renderers`` (the chosen format's, and the JUnit report's)."""

    def __init__(self, *renderers: Renderer):
        super().__init__(None)
        self.renderers = renderers

    def render(self, result) -> None:
        for r in self.renderers:
            r.render(result)

    def render_tips(self, results) -> None:
        for r in self.renderers:
            r.render_tips(results)

    def close(self) -> None:
        for r in self.renderers:
            r.close()

    @property
    def count(self) -> int:
        """The rows rendered (``screw ik`` counts its targets by its renderer's)."""
        return getattr(self.renderers[0], "count", 0)

    @count.setter
    def count(self, value: int) -> None:
        for r in self.renderers:
            if hasattr(r, "count"):
                r.count = value

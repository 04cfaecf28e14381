"""Reports that CI systems read: GitHub Actions workflow commands and JUnit XML.

- :func:`github`: one ``::error file=F,line=L,title=CODE::message`` (or ``::warning``) line per finding, the
  syntax of GitHub's workflow commands, escaped as GitHub's toolkit escapes (``%``, CR and LF in the message;
  also ``:`` and ``,`` in the properties), as ``ruff --output-format github`` prints them.
- :func:`junit`: a JUnit XML report (``<testsuites>`` of ``<testsuite>`` of ``<testcase>``, failures with the
  finding's message) of the shape GitLab, Jenkins and Azure read: the counts (``tests``, ``failures``,
  ``errors``, ``skipped``) on every suite, ``name`` and ``classname`` on every case.
"""

from __future__ import annotations

import re
from typing import NamedTuple
from xml.etree import ElementTree as ET


class Case(NamedTuple):
    """One JUnit test case: ``failures`` are ``(type, message)``; ``error`` for a case that could not run."""

    classname: str
    name: str
    failures: tuple[tuple[str, str], ...] = ()
    error: tuple[str, str] | None = None
    output: str = ""
    file: str | None = None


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
    """
    props = [(k, v) for k, v in (("file", file), ("line", line), ("title", title)) if v is not None]
    head = f"::{level}" + (" " + ",".join(f"{k}={_escape_property(str(v))}" for k, v in props) if props else "")
    return f"{head}::{_escape_data(message)}"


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
    for tag, name in (("joint", joint), ("link", link)):
        if name:
            found = re.search(rf"<\s*{tag}\b[^>]*\bname\s*=\s*[\"']{re.escape(name)}[\"']", text)
            if found:
                return text.count("\n", 0, found.start()) + 1
    return None


def junit(suite: str, cases: list[Case]) -> bytes:
    """A JUnit XML document: one ``<testsuite name=suite>`` holding ``cases``."""
    failures = sum(1 for c in cases if c.failures and c.error is None)
    errors = sum(1 for c in cases if c.error is not None)
    root = ET.Element("testsuites", name="screw", tests=str(len(cases)), failures=str(failures),
                      errors=str(errors), time="0")
    ts = ET.SubElement(root, "testsuite", name=suite, tests=str(len(cases)), failures=str(failures),
                       errors=str(errors), skipped="0", time="0")
    for c in cases:
        attrs = {"classname": c.classname, "name": c.name, "time": "0"}
        if c.file:
            attrs["file"] = c.file
        tc = ET.SubElement(ts, "testcase", attrs)
        if c.error is not None:
            ET.SubElement(tc, "error", type=c.error[0], message=c.error[1]).text = c.error[1]
        elif c.failures:
            kind = c.failures[0][0] if len(c.failures) == 1 else "findings"
            text = "\n".join(f"{t}: {m}" for t, m in c.failures)
            ET.SubElement(tc, "failure", type=kind, message=c.failures[0][1]).text = text
        if c.output:
            ET.SubElement(tc, "system-out").text = c.output
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"

"""Hostile names and numbers shared by the tests of generated text (export, DOT, SVG, CSV, scan's commands) and
by the fuzzer of the commands (tests/test_fuzz_commands.py).

``NAMES`` are what a URDF or a file name can carry into screw's output: coding declarations (UTF-7 and
``unicode_escape`` turn later bytes into quotes), payloads that close a string literal under those decoders,
quotes, backslashes, line breaks, NUL, lone surrogates (a file name's undecodable bytes), byte order marks,
terminal escapes, spreadsheet formulas, shell metacharacters, markup, mathtext, CJK and emoji. A payload that
ran would create a file named ``PWNED`` in the working directory.

``xml_names()`` keeps those that XML 1.0 can carry in an attribute (no NUL, no surrogates, no C0 controls but
tab, newline and carriage return); the others reach screw only through a file name (a robot without a name is
named after its file).
"""

from __future__ import annotations

import ast
import re

MARKER = "PWNED"

NAMES = [
    "arm -*- coding: utf-7 -*-",
    "arm -*- coding: unicode_escape -*-",
    "# vim: set fileencoding=utf-7 :",
    'a+ACc-]; open("PWNED", "w"); x = [+ACc-a',  # closes a '...' literal when read as UTF-7
    "a+ACI-]; open(+ACc-PWNED+ACc-, +ACc-w+ACc-); x = [+ACI-a",  # closes a "..." literal when read as UTF-7
    "\\x27]; open('PWNED', 'w'); x = [\\x27",  # closes a literal when read as unicode_escape
    '\\"]; open("PWNED", "w"); x = [\\"',
    "x'\"\\",
    "x\\",
    "line\nopen('PWNED', 'w')",
    "cr\ropen('PWNED', 'w')",
    "tab\tname",
    "\x00nul",
    "\ud800lone",
    "\udcffsurrogateescape",
    "\ufeffbom",
    "\u2028ls\u2029ps\x85nel\x0cff\x0bvt",
    "\x1b[31mred\x1b]0;title\x07",
    "=1+2",
    "+cmd|' /C calc'!A0",
    "-2+3",
    "@SUM(A1)",
    "\t=tab",
    "\r=cr",
    "-0.5",
    "\u4e2d\u6587\u540d\u5b57",
    "\U0001f600 emoji",
    "$\\frac{1}{0}$",
    "$(touch PWNED)",
    "`touch PWNED`",
    "'; touch PWNED; '",
    "&amp;<b>x</b>]]><!--",
    '"/><script>alert(1)</script>',
    "} digraph x { a -> b; //",
    "[/]",
    "[bold]b[/bold] [link=file:///etc/passwd]x",
    ":thumbs_up: :cross_mark:",
    "\\N{BULLET}\\u0041",
    "a" * 300,
]


def xml_ok(text: str) -> bool:
    """Whether XML 1.0 can carry ``text`` in an attribute value (as characters or character references)."""
    return not re.search("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]", text)


def xml_names() -> list[str]:
    return [n for n in NAMES if xml_ok(n)]


def urdf(names: list[str], robot: str | None = "hostile") -> bytes:
    """A serial chain whose links and revolute joints carry ``names`` (made distinct), written by lxml (which
    escapes them), with ``robot`` as the robot's name (None: no name, so the file name stands in)."""
    from lxml import etree

    root = etree.Element("robot")
    if robot is not None:
        root.set("name", robot)
    links = [f"{n}#L{i}" for i, n in enumerate(["base", *names])]
    for link in links:
        etree.SubElement(root, "link", name=link)
    for i, n in enumerate(names):
        j = etree.SubElement(root, "joint", name=f"{n}#J{i}", type="revolute")
        etree.SubElement(j, "parent", link=links[i])
        etree.SubElement(j, "child", link=links[i + 1])
        etree.SubElement(j, "origin", xyz=f"0 0 {0.1 + 0.05 * (i % 3)}", rpy="0 0 0")
        etree.SubElement(j, "axis", xyz="0 0 1" if i % 2 == 0 else "0 1 0")
        etree.SubElement(j, "limit", lower="-3", upper="3", effort="1", velocity="1")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8")


# ---------------------------------------------------------------------------------------------- Python
def _constant(node) -> bool:
    """A literal, a list or tuple of them, ``np.inf`` or a negated number."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, (str, int, float)) and not isinstance(node.value, bool)
    if isinstance(node, (ast.List, ast.Tuple)):
        return all(_constant(e) for e in node.elts)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return _constant(node.operand) and not isinstance(getattr(node.operand, "value", 0.0), str)
    return _np_attr(node, "inf")


def _np_attr(node, name: str) -> bool:
    return (isinstance(node, ast.Attribute) and node.attr == name and isinstance(node.value, ast.Name)
            and node.value.id == "np")


def _array(node) -> bool:
    """``np.array(<constants>)``, optionally ``.reshape(<ints>)`` and ``.T`` after it."""
    if isinstance(node, ast.Attribute) and node.attr == "T":
        return _array(node.value)
    if isinstance(node, ast.Call) and not node.keywords:
        f = node.func
        if _np_attr(f, "array"):
            return len(node.args) == 1 and _constant(node.args[0])
        if isinstance(f, ast.Attribute) and f.attr == "reshape":
            return _array(f.value) and all(_constant(a) and not isinstance(getattr(a, "value", 0), str)
                                           for a in node.args)
    return False


def only_constants(source: str) -> list[str]:
    """What in generated Python is not ``import numpy as np`` or ``name = <constant or numpy array constant>``;
    [] when nothing (the file can only bind names to data)."""
    bad = []
    for stmt in ast.parse(source).body:
        if isinstance(stmt, ast.Import) and [(a.name, a.asname) for a in stmt.names] == [("numpy", "np")]:
            continue
        if (isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 and isinstance(stmt.targets[0], ast.Name)
                and (_constant(stmt.value) or _array(stmt.value))):
            continue
        bad.append(ast.dump(stmt)[:200])
    return bad

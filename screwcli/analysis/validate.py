"""Validation beyond what the loader refuses: ``screw check``'s findings, and joint-limit checks.

The loader (:mod:`screwcli.model.loader`) refuses what it cannot model: the whole file (not XML, a DTD, a cycle, ...)
or only the chains through a defective joint (a bad number, a zero axis, a broken mimic, ...). Here every
such refusal becomes an *error* of a report, each with its own code and joint or link, alongside *warnings*
about URDFs that load but are probably not what their author meant: what the loader noted while reading
(``xacro_leftover``, ``unknown_attribute``, ``no_axis``, ``large_rpy``, ``reversed_limits``,
``namespaced_element``) and

- a joint axis that is not a unit vector (``non_unit_axis``; the loader normalises it);
- a revolute or prismatic joint without position limits (``no_limits``), or with lower = upper (``empty_range``);
- links that cannot be reached from the root (``unreachable``: a second root, a forgotten joint);
- a joint axis less than a degree off a coordinate axis, but more than 1e-5 rad (``near_axis``: a typo?);
- a floating, planar or spherical joint (``unsupported_joint``: chains through it are refused).

Linear in the size of the file: every leaf's chain is checked in one walk of the tree.
"""

from __future__ import annotations

import math
import re
from typing import NamedTuple

import numpy as np

from ..errors import did_you_mean
from ..model import loader
from ..model.loader import Finding, URDFError, build_chain, leaves, walk  # noqa: F401  (Finding is part of this module's API)

UNIT_TOL = 1e-6  # |axis| may differ from 1 by this much before we warn
NEAR_AXIS_DEG = 1.0  # axes closer than this to a coordinate axis, but not on it, are suspicious
ON_AXIS_RAD = 1e-5  # ... and closer than this counts as on it (CAD exports round to about this)
LIMIT_TOL = 1e-9  # joint values may exceed a limit by this much (rounding of typed or converted values)


class CheckReport(NamedTuple):
    """The result of :func:`check`: a source label, the robot's name and the findings, errors first."""

    source: str
    robot: str | None
    findings: tuple[Finding, ...]
    chains_checked: tuple[tuple[str, str], ...]  # (base, tip) of each chain that was built
    expanded: bool = False  # expanded with xacro: the lines in messages are the expanded document's

    @property
    def errors(self) -> tuple[Finding, ...]:
        return tuple(f for f in self.findings if f.level == "error")

    @property
    def warnings(self) -> tuple[Finding, ...]:
        return tuple(f for f in self.findings if f.level == "warning")

    @property
    def ok(self) -> bool:
        return not self.errors


def check(robot, base: str | None = None, tip: str | None = None) -> CheckReport:
    """Validate a URDF: every error the loader finds (each with its code) plus the warnings in the module docstring.

    Args:
        robot: a URDF path, a robot name or ``"-"`` (stdin), as for :func:`screwcli.load`.
        base, tip: check this chain; by default, the chain to the registered tip, or to every leaf.

    Returns:
        CheckReport; ``chains_checked`` holds exactly the ``(base, tip)`` pairs :func:`screwcli.load` builds.

    Raises:
        ScrewError: when the source cannot be read at all (missing file, a directory, unknown name), or
            ``base`` or ``tip`` is not a link of a URDF that parses.
    """
    src = loader.read_source(robot)
    try:
        tree = loader.read_tree(src)
    except URDFError as e:
        return CheckReport(src.label, src.name, xacro_lines((Finding("error", e.code, str(e), e.joint, e.link),), src),
                           (), src.xacro)
    for param, link in (("base", base), ("tip", tip)):
        if link is not None and link not in tree.children:
            raise URDFError(f"{src.label}: no link named {link!r} (for {param}){did_you_mean(link, tree.links)}",
                            code="unknown_link", link=link, param=param)
    errors = [Finding("error", d.code, str(d), d.joint, d.link) for d in tree.defects.values()]
    warnings = list(tree.notes) + _tree_warnings(tree)
    chain_errors, tips = _chain_errors(tree, src, base, tip)
    seen = {f.message for f in errors}
    errors += [f for f in chain_errors if f.message not in seen]
    return CheckReport(src.label, tree.robot, xacro_lines(tuple(errors) + tuple(warnings), src), tuple(tips),
                       src.xacro)


_AT_LINE = re.compile(r"\bat line (\d+)\b")


def xacro_lines(findings, src) -> tuple[Finding, ...]:
    """The findings of a source expanded from xacro with their lines in the xacro files where the expansion
    keeps them (``line_source="xacro"``, ``file`` the xacro file the element was written in, its ``at line N``
    said as ``at line M of FILE``), else in the expanded document (``line_source="expanded"``, ``at line N of
    the expanded document``). A finding's line is its own (a mesh's), the ``at line N`` of its message, else
    the line of its joint's (or link's) element. Findings of other sources are returned as they are."""
    if not src.xacro:
        return tuple(findings)
    lines = src.xacro_lines or {}
    text = None
    out = []
    for f in findings:
        if f.line_source is not None:
            out.append(f)
            continue
        if f.code == "xacro_in_urdf":  # its line is the file's own, before expansion
            m = _AT_LINE.search(f.message)
            out.append(f._replace(line=int(m.group(1)), file=src.label, line_source="xacro") if m else f)
            continue
        m = _AT_LINE.search(f.message)
        line = f.line if f.line is not None else int(m.group(1)) if m else None
        if line is None:
            if text is None:
                text = src.data.decode("utf-8", "replace")
            line = element_line(text, f.joint, f.link)
        if line is None:
            out.append(f)
            continue
        origin = lines.get(line)
        if origin is not None:
            file, at = origin
            said = f"at line {at} of {file}"
            out.append(f._replace(message=_say_line(f.message, line, said), line=at, file=file, line_source="xacro"))
        else:
            said = f"at line {line} of the expanded document"
            out.append(f._replace(message=_say_line(f.message, line, said), line=line, line_source="expanded"))
    return tuple(out)


def _say_line(message: str, line: int, said: str) -> str:
    return re.sub(rf"\bat line {line}\b", said, message)


def element_line(text: str, joint: str | None, link: str | None) -> int | None:
    """The line in ``text`` of the ``<joint>`` (else ``<link>``) element of that name, or None."""
    for tag, name in (("joint", joint), ("link", link)):
        if name:
            found = re.search(rf"<\s*{tag}\b[^>]*\bname\s*=\s*[\"']{re.escape(name)}[\"']", text)
            if found:
                return text.count("\n", 0, found.start()) + 1
    return None


def _tree_warnings(tree) -> list[Finding]:
    out = []
    for rj in tree.joints.values():
        if rj.name in tree.defects:
            continue
        if rj.kind in ("floating", "planar", "spherical"):
            out.append(
                Finding(
                    "warning",
                    "unsupported_joint",
                    f"joint {rj.name!r} is {rj.kind}: a chain cannot pass through it; start one past it "
                    f"with base={rj.child}",
                    joint=rj.name,
                )
            )
            continue
        if rj.kind == "fixed":
            continue
        axis = rj.axis
        scale = max(abs(float(x)) for x in axis)
        norm = scale * math.hypot(*(float(x) / scale for x in axis))
        if abs(norm - 1.0) > UNIT_TOL:
            out.append(
                Finding(
                    "warning",
                    "non_unit_axis",
                    f"joint {rj.name!r} has axis {_vec(axis)} of length {norm:.6g}; it is normalised, "
                    "but write a unit vector",
                    joint=rj.name,
                )
            )
        off = axis_offset_deg(axis)
        if ON_AXIS_RAD < math.radians(off) and off < NEAR_AXIS_DEG:
            out.append(
                Finding(
                    "warning",
                    "near_axis",
                    f"joint {rj.name!r} has axis {_vec(axis)}, {off:.3g} degrees off a coordinate axis; "
                    "a typo? (write it exactly, or as intended)",
                    joint=rj.name,
                )
            )
        if rj.kind in ("revolute", "prismatic") and not rj.reversed_limits:
            lim = rj.limits
            if lim is None:
                out.append(
                    Finding(
                        "warning",
                        "no_limits",
                        f"{rj.kind} joint {rj.name!r} has no <limit>; give lower and upper (or make it continuous)",
                        joint=rj.name,
                    )
                )
            elif lim.lower is None or lim.upper is None:
                which = " and ".join(s for s, v in (("lower", lim.lower), ("upper", lim.upper)) if v is None)
                out.append(
                    Finding(
                        "warning",
                        "no_limits",
                        f"{rj.kind} joint {rj.name!r} has a <limit> without {which}",
                        joint=rj.name,
                    )
                )
            elif lim.lower == lim.upper:
                out.append(
                    Finding(
                        "warning",
                        "empty_range",
                        f"{rj.kind} joint {rj.name!r} has lower = upper = {lim.lower}: it cannot move within its "
                        "limits (make it fixed, or give the real range)",
                        joint=rj.name,
                    )
                )
    out.extend(_unreachable(tree))
    return out


def axis_offset_deg(axis) -> float:
    """The angle in degrees between ``axis`` ``(3,)`` and the nearest coordinate axis (``±x``, ``±y``, ``±z``)."""
    a = [abs(float(x)) for x in axis]
    scale = max(a)
    if scale == 0.0:
        return 0.0
    a = [x / scale for x in a]  # scaled first: no overflow for 1e200
    # the angle to the nearest axis from its cosine, computed via the sine for accuracy near 0
    k = a.index(1.0)
    others = math.hypot(*(x for i, x in enumerate(a) if i != k))
    return math.degrees(math.atan2(others, a[k]))


def _vec(v) -> str:
    return "(" + " ".join(f"{float(x):.6g}" for x in v) + ")"


def _unreachable(tree) -> list[Finding]:
    if len(tree.roots) < 2:
        return []
    out = []
    for r in tree.roots:
        if r == tree.root:
            continue
        more = tree.sizes[r] - 1
        tail = f" (and the {more} link{'s' if more > 1 else ''} below it)" if more else ""
        out.append(
            Finding(
                "warning",
                "unreachable",
                f"link {r!r}{tail} is not reachable from the root {tree.root!r}: no joint has it as child",
                link=r,
            )
        )
    return out


def _chain_errors(tree, src, base, tip) -> tuple[list[Finding], list[tuple[str, str]]]:
    """Build the chains a user would get; what the loader refuses there is an error.

    With neither ``base`` nor ``tip`` given and no registered tip, every leaf under the root is checked in one
    walk of the tree; chains blocked by a floating, planar or spherical joint are then skipped (already a
    warning), and those blocked by a defective joint are that joint's error.
    """
    if base is not None or tip is not None or (src.default_tip is not None and src.default_tip in tree.children):
        try:
            chain = build_chain(tree, base, tip, source=src.label, default_tip=src.default_tip)
        except URDFError as e:
            return [Finding("error", e.code, str(e), e.joint, e.link)], []
        return [], [(chain.base, chain.tip)]
    below = walk(tree, tree.root)
    return [], [(tree.root, leaf) for leaf in leaves(tree, tree.root) if below[leaf][1] is None]


def limit_violations(chain, q, tol: float = LIMIT_TOL) -> tuple[np.ndarray, np.ndarray]:
    """Where configurations leave the joint limits.

    Args:
        chain: a :class:`~screwcli.Chain`.
        q: ``(..., n)`` variables.
        tol: values may exceed a limit by this much.

    Returns:
        ``(below, above)``, boolean ``(..., n)``: below the lower limit, above the upper limit.
    """
    q = chain.check_q(q)
    return q < chain.lower - tol, q > chain.upper + tol

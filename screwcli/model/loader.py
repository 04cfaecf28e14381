"""URDF -> :class:`~screwcli.Chain`: a strict, safe parser, then twists and g_st(0).

Strict where safety or kinematics need it, tolerant everywhere else (the README's "Reading URDFs safely"):

- The XML is parsed by a hardened lxml parser (no DTD, no entities, no network, no huge trees); a document that
  has a DTD of any kind is refused by inspecting the parsed document, whatever its encoding. XML that urdfdom
  and Pinocchio read is read too: any ``version`` in the declaration, white space before it, namespace
  prefixes nobody declared, a default namespace on ``<robot>``.
- Only the kinematic elements are read: ``<link name>`` and, in ``<joint>``, its type, parent, child, origin,
  axis, limit and mimic, every number through :mod:`screwcli.model.parse`. Geometry, materials, sensors, plugins
  and any unknown tag are never looked at, so nothing in them can break loading.
- A defect in one joint refuses only the chains through it (:attr:`Tree.defects`); what the loader tolerates
  but a person should know is a :class:`Finding` in :attr:`Tree.notes`, reported by ``screw check``.
- The chain is built from this parse alone: each joint's origin is composed here (:func:`origin_matrix`, URDF's
  fixed-axis roll-pitch-yaw), and kinematics never imports yourdfpy or trimesh, which serve the visual model
  (meshes) only. tests/test_loader_oracle.py checks every origin and link pose against yourdfpy's transform graph.

Everything here is linear in the size of the file: children, roots and mimic resolution are computed once.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import re
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .._deferred import deferred
from ..constants import MAX_MAGNITUDE
from ..errors import ScrewError, did_you_mean
from .chain import Chain, Joint, Limits, TreeJoint
from .multichain import MultiChain
from .parse import number, numbers
from .source import MAX_BYTES, Source, read_source  # noqa: F401  (re-exported: loader.read_source)

# Deferred (screwcli/_deferred.py): imported by the first parse, not by importing the loader.
etree = deferred("lxml.etree")  # ~5 ms

MOVING = ("revolute", "continuous", "prismatic")
UNSUPPORTED = ("floating", "planar", "spherical")  # joints with no single twist: chains through them are refused
JOINT_TYPES = MOVING + ("fixed",) + UNSUPPORTED
# lengths, angles and limits (not axes: directions) beyond MAX_MAGNITUDE (constants.py) are refused: no robot is
# that large, and the products of such numbers overflow a double (sampling a range of 1e308 already does)
XACRO_DIRECTIVES = frozenset(
    "macro include property arg if unless insert_block call element attribute eval-comment".split()
)
# what each kinematic element may carry; anything else (not namespaced) is probably a typo
KNOWN_ATTRIBUTES = {
    "joint": {"name", "type"},
    "parent": {"link"},
    "child": {"link"},
    "origin": {"xyz", "rpy"},
    "axis": {"xyz"},
    "limit": {"lower", "upper", "effort", "velocity"},
    "mimic": {"joint", "multiplier", "offset"},
}


class URDFError(ScrewError):
    """A :class:`~screwcli.ScrewError` about a URDF, with a stable ``code`` and the joint or link it concerns."""

    def __init__(self, message: str, *, code: str, joint: str | None = None, link: str | None = None,
                 param: str | None = None, candidates: tuple = ()):
        super().__init__(message, param=param)
        self.code = code
        self.joint = joint
        self.link = link
        self.candidates = candidates  # for code "several_tips": ((link, joints), ...), best first


class Finding(NamedTuple):
    """One problem found in a URDF.

    Attributes:
        level: ``"error"`` (the loader refuses it, or the chains through it) or ``"warning"``.
        code: a stable identifier, e.g. ``"non_unit_axis"``.
        message: one line a person can act on.
        joint, link: what it is about, where that applies.
        element, line: the element (``"visual"``, ``"collision"``) and the line of the file it is about, where
            that applies (the meshes' findings, :mod:`screwcli.visual.meshes`; for a file expanded from xacro,
            every finding whose element's line is known, see ``line_source``).
        file, line_source: for a file expanded from xacro, where ``line`` is: ``"xacro"`` when it is the line
            of ``file`` (the xacro file, or a file it includes) that the element came from, ``"expanded"``
            when it is the expanded document's (an element xacro made itself); None otherwise.
    """

    level: str
    code: str
    message: str
    joint: str | None = None
    link: str | None = None
    element: str | None = None
    line: int | None = None
    file: str | None = None
    line_source: str | None = None


# ---------------------------------------------------------------------------------------------- strict XML
_ALLOWED_XML_ERRORS = {"ERR_UNKNOWN_VERSION", "NS_ERR_UNDEFINED_NAMESPACE", "NS_ERR_QNAME"}
_LEADING_SPACE = re.compile(rb"(\xef\xbb\xbf)?([ \t\r\n]+)(<\?xml[^>]{0,200}\?>)")


def _fromstring(data: bytes, recover: bool):
    """``(root, error, log)``: the parsed root or None, the syntax error or None, and the parser's own log."""
    parser = etree.XMLParser(
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        attribute_defaults=False,
        huge_tree=False,
        remove_comments=True,
        remove_pis=True,
        recover=recover,
    )
    try:
        return etree.fromstring(data, parser), None, parser.error_log
    except etree.XMLSyntaxError as e:
        return None, (_one_line(getattr(e, "msg", None) or e), getattr(e, "lineno", None)), parser.error_log


def parse_xml(data: bytes, label: str):
    """Parse ``data`` with a hardened parser and return the ``<robot>`` element, its namespace made the default.

    Refuses anything not well-formed, any DTD (internal subset, ATTLIST, ENTITY, external), any entity, and
    roots other than ``<robot>``; tolerates what urdfdom tolerates (any XML version, white space before the
    declaration, undeclared namespace prefixes).
    """
    m = _LEADING_SPACE.match(data)
    if m:  # white space before the declaration: move it after, so that line numbers stay right
        data = (m.group(1) or b"") + m.group(3) + m.group(2) + data[m.end():]
    try:
        root, error, log = _fromstring(data, recover=False)
        if error is not None and len(log) and all(e.type_name in _ALLOWED_XML_ERRORS for e in log):
            # only errors urdfdom does not see (it ignores versions and namespaces): read it recovering, and
            # accept that only if recovery had nothing else to mend
            root, error, log = _fromstring(data, recover=True)
            bad = [e for e in log if e.type_name not in _ALLOWED_XML_ERRORS]
            if error is None and (bad or root is None):
                root, error = None, ((_one_line(bad[0].message), bad[0].line) if bad else ("no element", None))
    except ValueError as e:  # e.g. bad bytes for the declared encoding
        raise URDFError(f"{label}: not readable as XML: {_one_line(e)}", code="not_xml") from None
    except Exception as e:  # lxml's own errors (encodings it cannot convert, ...)
        raise URDFError(f"{label}: not readable as XML: {type(e).__name__}: {_one_line(e)}", code="not_xml") from None
    if error is not None:
        msg, lineno = error
        line = f" at line {lineno}" if lineno else ""
        if "ntity" in msg:
            raise URDFError(f"{label}: declares a DOCTYPE or entities ({msg}{line}); URDF needs neither, and "
                            "they are refused (unsafe)", code="doctype")
        raise URDFError(f"{label}: not well-formed XML{line}: {msg}", code="not_xml")
    if root is None:
        raise URDFError(f"{label}: no XML element found", code="not_xml")
    info = root.getroottree().docinfo
    if info.internalDTD is not None or info.externalDTD is not None or info.doctype or info.system_url:
        raise URDFError(f"{label}: declares a DOCTYPE or entities; URDF needs neither, and they are refused (unsafe)",
                        code="doctype")
    entity = next(root.iter(etree.Entity), None)  # (the deferred module looked up once, not per element)
    if entity is not None:
        raise URDFError(f"{label}: uses an entity reference (&{entity.name};); refused for safety", code="entity")
    tag = root.tag if isinstance(root.tag, str) else ""
    namespace, local = (tag[1:].split("}", 1) if tag.startswith("{") else (None, tag))
    if local != "robot":
        raise URDFError(f"{label}: the root element is <{_local(tag)}>, not <robot>; is this a URDF file?",
                        code="not_urdf")
    if namespace:  # <robot xmlns="...">: its namespace is URDF's
        prefix = "{" + namespace + "}"
        for el in root.iter():
            if isinstance(el.tag, str) and el.tag.startswith(prefix):
                el.tag = el.tag[len(prefix):]
    return root


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _is_xacro(tag: str) -> bool:
    return tag.startswith("xacro:") or (tag.startswith("{") and "xacro" in tag[: tag.find("}")])


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1].rsplit(":", 1)[-1]


def _is_expression(value: str) -> bool:
    return "${" in value or "$(" in value


# ---------------------------------------------------------------------------------------------- the tree
@dataclass(frozen=True)
class RawJoint:
    """A joint as read from the XML, checked for kinematics."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray  # (4, 4) joint frame in the parent link's frame (:func:`origin_matrix`)
    axis: np.ndarray  # as written (not normalised)
    limits: Limits | None  # as written (reversed limits included)
    mimic: tuple[str, float, float] | None  # (joint, multiplier, offset)
    line: int = 0
    has_axis: bool = True
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def reversed_limits(self) -> bool:
        lim = self.limits
        return lim is not None and lim.lower is not None and lim.upper is not None and lim.lower > lim.upper


@dataclass(frozen=True)
class Tree:
    """The checked structure of a URDF: its links and joints, what no chain may pass through, and notes.

    ``defects`` maps a joint to the error that refuses every chain through it (its own defect, or a broken
    mimic); ``notes`` are warnings found while reading (``xacro_leftover``, ``unknown_attribute``, ...);
    ``mimics`` maps each moving joint that mimics another to ``(master, multiplier, offset)``, resolved to the
    joint that mimics nothing; ``root`` is the main root (the one with the most links below it).
    """

    robot: str
    label: str
    links: tuple[str, ...]
    joints: dict  # name -> RawJoint, in file order
    parent_joint: dict  # child link -> RawJoint
    roots: tuple[str, ...]
    children: dict = field(default_factory=dict)  # link -> [child links], file order
    defects: dict = field(default_factory=dict)  # joint name -> URDFError
    notes: tuple = ()
    mimics: dict = field(default_factory=dict)
    root: str = ""
    sizes: dict = field(default_factory=dict)  # root -> number of links in its subtree


class _Reader:
    """One pass over the ``<robot>`` element: links, joints, defects and notes."""

    def __init__(self, root, label: str):
        self.root, self.label = root, label
        self.notes: list[Finding] = []
        self.defects: dict[str, URDFError] = {}
        self._parsed: dict = {}  # text -> its number(s)

    def note(self, code: str, message: str, joint: str | None = None, link: str | None = None) -> None:
        self.notes.append(Finding("warning", code, message, joint, link))

    def defect(self, joint: str, code: str, message: str) -> None:
        if joint not in self.defects:  # the first defect of a joint is the one reported
            self.defects[joint] = URDFError(f"{self.label}: {message}", code=code, joint=joint)

    # ------------------------------------------------------------------ elements
    def scan(self):
        """Sort the top-level elements; warn about xacro leftovers and namespaced look-alikes anywhere."""
        link_els, joint_els = [], []
        for top in self.root:
            if not isinstance(top.tag, str):
                continue
            if top.tag == "link":
                link_els.append(top)
            elif top.tag == "joint":
                joint_els.append(top)
            elif _local(top.tag) in ("link", "joint") and not _is_xacro(top.tag):
                self.note("namespaced_element", f"<{top.tag}> at line {top.sourceline} is not a URDF "
                          f"<{_local(top.tag)}> (it has a namespace) and is ignored")
            kinematic = top.tag == "joint"
            for el in top.iter():
                if not isinstance(el.tag, str):
                    continue
                if _is_xacro(el.tag):
                    local = _local(el.tag)
                    if local in XACRO_DIRECTIVES:
                        raise URDFError(
                            f"{self.label}: is a xacro file (<xacro:{local}> at line {el.sourceline}); expand it "
                            f"first: xacro {self.label} > robot.urdf", code="xacro_file")
                    if kinematic:
                        self.defect(top.get("name") or "", "xacro_leftover",
                                    f"joint {top.get('name')!r} holds <xacro:{local}> at line {el.sourceline}, a "
                                    "xacro macro that was never expanded")
                    else:
                        self.note("xacro_leftover", f"<xacro:{local}> at line {el.sourceline} is a xacro macro "
                                  "that was never expanded; ignored", link=top.get("name") if top.tag == "link"
                                  else None)
                    continue
                if not kinematic:
                    for attr, value in el.attrib.items():
                        if _is_expression(value):
                            self.note("xacro_leftover", f"<{el.tag} {attr}> at line {el.sourceline} holds "
                                      f"{value!r}, an unexpanded xacro expression; ignored (kinematics does not "
                                      "read it)", link=top.get("name") if top.tag == "link" else None)
        return link_els, joint_els

    def links(self, link_els) -> list[str]:
        out, seen = [], set()
        for el in link_els:
            name = el.get("name")
            if not name:
                raise URDFError(f"{self.label}: a <link> at line {el.sourceline} has no name", code="no_name")
            if name in seen:
                raise URDFError(f"{self.label}: two links are named {name!r}; link names must be unique",
                                code="duplicate_link", link=name)
            seen.add(name)
            out.append(name)
        return out

    def _attr(self, el, attr: str, joint: str) -> str | None:
        value = el.get(attr)
        if value is not None and _is_expression(value):
            self.defect(joint, "xacro_expression", f"joint {joint!r} <{el.tag} {attr}={value!r}> at line "
                        f"{el.sourceline} is an unexpanded xacro expression; it must be a number here (was "
                        "the xacro macro given all its arguments?)")
            return None
        return value

    def _numbers(self, el, attr: str, joint: str, default: tuple, bound: bool = True) -> tuple:
        text = self._attr(el, attr, joint) if el is not None else None
        if text is None:
            return default
        vals = self._parsed.get(text)
        if vals is None:  # real files repeat "0 0 0" and "0 0 1" thousands of times: parse each text once
            try:
                vals = numbers(text, "", count=3)
            except ScrewError:
                try:  # again, for the message naming joint, attribute and line
                    numbers(text, f"joint {joint!r} <{el.tag} {attr}> at line {el.sourceline}", count=3)
                except ScrewError as e:
                    self.defect(joint, "bad_number", str(e))
                return default
            self._parsed[text] = vals
        if bound and max(abs(vals[0]), abs(vals[1]), abs(vals[2])) > MAX_MAGNITUDE:
            self.defect(joint, "too_large", f"joint {joint!r} <{el.tag} {attr}> at line {el.sourceline} = {text!r} "
                        f"is beyond ±{MAX_MAGNITUDE:g}; no robot is that large")
            return default
        return vals

    def _number(self, el, attr: str, joint: str) -> float | None:
        text = self._attr(el, attr, joint)
        if text is None:
            return None
        x = self._parsed.get(text)
        if x is None:
            what = f"joint {joint!r} <{el.tag} {attr}> at line {el.sourceline}"
            try:
                x = number(text.strip(" \t\r\n"), what)
            except ScrewError as e:
                self.defect(joint, "bad_number", str(e))
                return None
            self._parsed[text] = x
        if abs(x) > MAX_MAGNITUDE:
            self.defect(joint, "too_large", f"joint {joint!r} <{el.tag} {attr}> at line {el.sourceline} = {text} is "
                        f"beyond ±{MAX_MAGNITUDE:g}, more than sampling can represent (leave the limit out for an "
                        "unlimited joint)")
            return None
        return x

    def _unknown_attributes(self, elements, joint: str) -> None:
        """Warn of an attribute a kinematic element does not have: any on origin, axis, parent, child, mimic;
        on joint and limit only one that looks like a typo of a known one (``lowr``), since simulators and robots
        add their own there (ANYmal's ``<limit command_effort>``, SDFormat's ``<joint dont_collapse>``)."""
        for sub in elements:
            known = KNOWN_ATTRIBUTES.get(sub.tag)
            if known is None:
                continue
            for attr in sub.attrib:
                if attr in known or ":" in attr or "{" in attr:  # namespaced attributes are someone else's
                    continue
                near = difflib.get_close_matches(attr, sorted(known), n=1, cutoff=0.8)
                if sub.tag in ("joint", "limit") and not near:
                    continue
                self.note("unknown_attribute", f"joint {joint!r} <{sub.tag}> at line {sub.sourceline} has an unknown "
                          f"attribute {attr!r} (ignored){did_you_mean(attr, sorted(known))}", joint=joint)

    def joint(self, el, seen_links: set, joints: dict, parent_joint: dict) -> RawJoint:
        label = self.label
        name = el.get("name")
        if not name:
            raise URDFError(f"{label}: a <joint> at line {el.sourceline} has no name", code="no_name")
        where = f"joint {name!r}"
        if name in joints:
            raise URDFError(f"{label}: two joints are named {name!r}; joint names must be unique",
                            code="duplicate_joint", joint=name)
        first: dict = {}  # the first child element of each tag (what el.find would give), in one pass
        for sub in el:
            if isinstance(sub.tag, str) and sub.tag not in first:
                first[sub.tag] = sub
        p, c = first.get("parent"), first.get("child")
        parent = p.get("link") if p is not None else None
        child = c.get("link") if c is not None else None
        if not parent or not child:
            raise URDFError(f"{label}: {where} (line {el.sourceline}) needs <parent link=...> and <child link=...>",
                            code="no_parent_or_child", joint=name)
        for role, link in (("parent", parent), ("child", child)):
            if link not in seen_links:
                raise URDFError(f"{label}: {where}: its {role} link {link!r} is not a <link> of the robot"
                                f"{did_you_mean(link, seen_links)}", code="unknown_link", joint=name, link=link)
        if parent == child:
            raise URDFError(f"{label}: {where} joins link {parent!r} to itself", code="cycle", joint=name)
        if child in parent_joint:
            raise URDFError(
                f"{label}: link {child!r} has two parents (joints {parent_joint[child].name!r} and {name!r}); "
                "a URDF must be a tree", code="two_parents", joint=name, link=child)
        kind = el.get("type")
        if kind not in JOINT_TYPES:
            self.defect(name, "bad_joint_type", f"{where} has type {kind!r}; expected one of {', '.join(JOINT_TYPES)}")
        self._unknown_attributes([el, *first.values()], name)
        o = first.get("origin")
        xyz = self._numbers(o, "xyz", name, (0.0, 0.0, 0.0))
        rpy = self._numbers(o, "rpy", name, (0.0, 0.0, 0.0))
        if o is not None and max(abs(rpy[0]), abs(rpy[1]), abs(rpy[2])) > 2 * math.pi:  # (rpy 0 without o)
            self.note("large_rpy", f"{where} <origin rpy=\"{o.get('rpy')}\"> at line {o.sourceline} has an angle "
                      "beyond 2 pi: degrees where radians are meant?", joint=name)
        a = first.get("axis")
        axis = (1.0, 0.0, 0.0)
        moving = kind in MOVING
        if a is not None:
            if a.get("xyz") is None:
                if moving:
                    self.defect(name, "axis_without_xyz", f"{where} has <axis> without xyz at line {a.sourceline}; "
                                "write its direction, e.g. <axis xyz=\"0 0 1\"/>")
            else:
                axis = self._numbers(a, "xyz", name, (1.0, 0.0, 0.0), bound=False)  # a direction
                if moving and max(abs(axis[0]), abs(axis[1]), abs(axis[2])) < 1e-12:
                    self.defect(name, "zero_axis", f"{where} has a zero axis; give it a direction, e.g. "
                                "<axis xyz=\"0 0 1\"/>")
        elif moving:
            self.note("no_axis", f"{kind} {where} has no <axis>: URDF's default x axis (1 0 0) is used; write it "
                      "out if it is meant", joint=name)
        limits = None
        lim = first.get("limit")
        if lim is not None:
            limits = Limits(*(self._number(lim, k, name) for k in ("lower", "upper", "velocity", "effort")))
            if moving and kind != "continuous" and limits.lower is not None and limits.upper is not None and (
                    limits.lower > limits.upper):
                self.note("reversed_limits", f"{where} has limit lower {limits.lower:g} above upper {limits.upper:g} "
                          "(pybullet's way of saying none); it is treated as unlimited", joint=name)
        mimic = None
        mim = first.get("mimic")
        if mim is not None and moving:
            master = self._attr(mim, "joint", name)
            mult = self._number(mim, "multiplier", name)
            off = self._number(mim, "offset", name)
            if not master:
                self.defect(name, "broken_mimic", f"{where}: <mimic> at line {mim.sourceline} needs a joint "
                            "attribute")
            else:
                mimic = (master, 1.0 if mult is None else mult, 0.0 if off is None else off)
        origin = origin_matrix(xyz, rpy)
        return RawJoint(name, kind or "", parent, child, origin, np.array(axis), limits, mimic, el.sourceline or 0,
                        a is not None, tuple(rpy), tuple(xyz))


def check_tree(root, label: str, fallback_name: str = "robot") -> Tree:
    """Check the ``<robot>`` element's kinematic structure and read its joints strictly.

    A structural defect (no links, a link with two parents, a cycle, an unknown link, duplicate names) refuses
    the file; a defect in one joint is recorded in :attr:`Tree.defects` and refuses only the chains through
    it. Each joint's origin is composed here.
    """
    robot = root.get("name") or fallback_name
    reader = _Reader(root, label)
    link_els, joint_els = reader.scan()
    links = reader.links(link_els)
    if not links:
        raise URDFError(f"{label}: the robot {robot!r} has no links", code="no_links")
    seen = set(links)
    joints: dict[str, RawJoint] = {}
    parent_joint: dict[str, RawJoint] = {}
    for el in joint_els:
        rj = reader.joint(el, seen, joints, parent_joint)
        joints[rj.name] = rj
        parent_joint[rj.child] = rj
    children: dict[str, list[str]] = {x: [] for x in links}
    for rj in joints.values():
        children[rj.parent].append(rj.child)
    roots = tuple(x for x in links if x not in parent_joint)
    sizes = _subtree_sizes(roots, children)
    if sum(sizes.values()) != len(links):  # links not below any root hang in a cycle
        below = set()
        for r in roots:
            below.update(_subtree(children, r))
        link = next(x for x in links if x not in below)
        raise URDFError(f"{label}: the joints form a cycle through link {link!r}; a URDF must be a tree",
                        code="cycle", link=link)
    mimics = _resolve_mimics(joints, reader)
    main = max(roots, key=lambda r: sizes[r])  # the first of the largest
    return Tree(robot, label, tuple(links), joints, parent_joint, roots, children, reader.defects,
                tuple(reader.notes), mimics, main, sizes)


def _subtree(children: dict, top: str) -> list[str]:
    out, stack = [], [top]
    while stack:
        cur = stack.pop()
        out.append(cur)
        stack.extend(reversed(children[cur]))
    return out


def _subtree_sizes(roots, children) -> dict[str, int]:
    return {r: len(_subtree(children, r)) for r in roots}


def _resolve_mimics(joints: dict, reader: _Reader) -> dict:
    """``joint -> (master, multiplier, offset)`` for every moving joint that mimics, in one pass (memoised)."""
    done: dict[str, tuple[str, float, float]] = {}
    label = reader.label
    for start, rj in joints.items():
        if rj.mimic is None or start in done or start in reader.defects:
            continue
        path, on_path = [], set()
        cur = rj
        error = None
        while True:
            path.append(cur.name)
            on_path.add(cur.name)
            master = cur.mimic[0]
            if master in done:
                tail = done[master]
                break
            if master not in joints:
                error = ("broken_mimic", f"joint {cur.name!r} mimics {master!r}, which is not a joint"
                         f"{did_you_mean(master, joints)}")
                break
            mj = joints[master]
            if master in on_path:
                cycle = path[path.index(master):] + [master]
                error = ("broken_mimic", f"mimic cycle: {' -> '.join(cycle)}")
                break
            if master in reader.defects:
                error = ("broken_mimic", f"joint {cur.name!r} mimics {master!r}, which is refused: "
                         f"{str(reader.defects[master]).removeprefix(label + ': ')}")
                break
            if mj.kind not in MOVING:
                error = ("broken_mimic", f"joint {cur.name!r} mimics {master!r}, a {mj.kind or 'untyped'} joint")
                break
            if mj.mimic is None:
                tail = (master, 1.0, 0.0)
                break
            cur = mj
        if error is not None:
            for name in path:
                msg = error[1] if name == path[-1] or error[1].startswith("mimic cycle") else (
                    f"joint {name!r} mimics {joints[name].mimic[0]!r}, whose mimic is broken: {error[1]}")
                reader.defect(name, error[0], msg)
            continue
        # q_name = m q_master + o, resolved from the end of the path back to its start
        master, mult, off = tail
        for name in reversed(path):
            _, m, o = joints[name].mimic
            mult, off = m * mult, m * off + o
            if not (abs(mult) <= MAX_MAGNITUDE and abs(off) <= MAX_MAGNITUDE) or name in reader.defects:
                reader.defect(name, "broken_mimic", f"joint {name!r}: its chain of mimics multiplies to a number "
                              f"beyond ±{MAX_MAGNITUDE:g} (multiplier {mult:g}, offset {off:g}), the largest screw "
                              "takes")
                continue
            done[name] = (master, mult, off)
    return done


# ---------------------------------------------------------------------------------------------- chains
def children(tree: Tree) -> dict[str, list[str]]:
    """Each link's child links, in file order."""
    return tree.children


def leaves(tree: Tree, below: str) -> list[str]:
    """The leaf links of the subtree under ``below``, in file order."""
    return [x for x in _subtree(tree.children, below) if not tree.children[x]]


def main_root(tree: Tree) -> str:
    """The root with the most links below it (the first such in file order)."""
    return tree.root


def joint_block(tree: Tree, rj: RawJoint) -> URDFError | None:
    """Why no chain may pass through joint ``rj``, or None."""
    if rj.name in tree.defects:
        return tree.defects[rj.name]
    if rj.kind in UNSUPPORTED:
        return URDFError(
            f"{tree.label}: joint {rj.name!r} between {rj.parent!r} and {rj.child!r} is {rj.kind}, which has no "
            f"single twist; start the chain past it with base={rj.child}", code="unsupported_joint", joint=rj.name,
            param="base")
    return None


def walk(tree: Tree, base: str) -> dict[str, tuple[int, URDFError | None]]:
    """For every link below ``base``: the number of moving joints from ``base`` and the first block on the way."""
    out: dict[str, tuple[int, URDFError | None]] = {base: (0, None)}
    stack = [base]
    while stack:
        cur = stack.pop()
        n, block = out[cur]
        for child in tree.children[cur]:
            rj = tree.parent_joint[child]
            out[child] = (n + (rj.kind in MOVING), block or joint_block(tree, rj))
            stack.append(child)
    return out


SENSOR_WORDS = frozenset(
    "camera cam imu lidar laser scan sensor sensors depth rgb rgbd optical sonar gps kinect realsense infra "
    "color ir stereo velodyne hokuyo ultrasonic".split()
)
# conventional flange or TCP names, best first ("*" is any prefix)
TIP_NAMES = ("tool0", "flange", "tcp", "ee_link", "end_effector_link", "end_effector", "ee", "*_tool0",
             "*_flange", "*_tcp", "*_ee_link", "*_end_effector_link", "*_end_effector", "*_ee", "*_hand")


def _tip_rank(link: str) -> int | None:
    low = link.lower()
    for i, pattern in enumerate(TIP_NAMES):
        if low == pattern or (pattern.startswith("*") and low.endswith(pattern[1:]) and len(low) > len(pattern) - 1):
            return i
    return None


def is_sensor(link: str) -> bool:
    """Whether a link's name says it is a sensor frame (``camera_link``, ``imu``, ``lidar_optical_frame``)."""
    return any(w in SENSOR_WORDS for w in re.split(r"[^a-z]+", link.lower()))


def _useful_leaves(tree: Tree, base: str, below: dict, all_leaves: list[str]) -> list[str]:
    """The leaves a person means by a tip: sensors skipped, and leaves no moving joint separates from ``base``."""
    # a sensor frame fixed to a link stands for that link (a camera at the end of an arm points at its end)
    # (unless other leaves hang below that link too); links with a leaf that is not a sensor below them:
    real: set[str] = set()
    for x in (leaf for leaf in all_leaves if not is_sensor(leaf)):
        while x not in real:  # each link is added once: linear
            real.add(x)
            if x == base:
                break
            x = tree.parent_joint[x].parent
    ends = []
    for x in all_leaves:
        if is_sensor(x):
            while is_sensor(x) and x != base and tree.parent_joint[x].kind == "fixed":
                x = tree.parent_joint[x].parent
            if x in real:
                continue
        ends.append(x)
    return list(dict.fromkeys(x for x in ends if below[x][0] > 0 and not is_sensor(x)))


def leaf_tips(tree: Tree, base: str) -> list[str]:
    """Every tip below ``base`` that the default-tip rules would consider, in file order (``--tips leaves``).

    The leaves of the subtree under ``base``, except sensor frames (a sensor fixed to a link stands for that
    link, unless another leaf hangs below it) and leaves with no moving joint between them and ``base``.
    """
    if base not in tree.children:
        raise URDFError(f"{tree.label}: no link named {base!r} (for base){did_you_mean(base, tree.links)}",
                        code="unknown_link", link=base, param="base")
    below = walk(tree, base)
    tips = _useful_leaves(tree, base, below, [x for x in _subtree(tree.children, base) if not tree.children[x]])
    if not tips:
        raise URDFError(f"{tree.label}: no leaf below {base!r} has a moving joint on its way: there is no tip to "
                        "answer; choose a base higher up", code="no_leaves", link=base, param="base")
    return tips


def tip_candidates(tree: Tree, base: str) -> tuple[str | None, tuple[tuple[str, int], ...]]:
    """The default tip below ``base`` (or None) and the candidates, ``((link, joints), ...)`` best first.

    A conventional flange or TCP name (``tool0``, ``flange``, ``ee_link``, ``*_tcp``, ``*_hand``, ...) wins
    when exactly one link below ``base`` has the best-ranked such name, leaf or not; otherwise the one leaf
    whose chain has a variable and that is not obviously a sensor (a sensor frame fixed to a link stands for
    that link).
    """
    below = walk(tree, base)
    order = _subtree(tree.children, base)
    ranked = [(r, x) for x in order if below[x][0] > 0 and (r := _tip_rank(x)) is not None]
    if ranked:
        best = min(r for r, _ in ranked)
        top = [x for r, x in ranked if r == best]
        if len(top) == 1:
            return top[0], ()
    all_leaves = [x for x in order if not tree.children[x]]
    useful = _useful_leaves(tree, base, below, all_leaves)
    if len(useful) == 1:
        return useful[0], ()
    if not useful and len(all_leaves) == 1:
        return all_leaves[0], ()
    pool = dict.fromkeys([x for _, x in sorted(ranked, key=lambda t: t[0])] + (useful or all_leaves))
    cands = sorted(pool, key=lambda x: (_tip_rank(x) is None, _tip_rank(x) or 0, is_sensor(x), -below[x][0]))
    return None, tuple((x, below[x][0]) for x in cands)


def _is_ancestor(tree: Tree, base: str, link: str) -> bool:
    cur = link
    while True:
        if cur == base:
            return True
        rj = tree.parent_joint.get(cur)
        if rj is None:
            return False
        cur = rj.parent


def _root_of(tree: Tree, link: str) -> str:
    cur = link
    while cur in tree.parent_joint:
        cur = tree.parent_joint[cur].parent
    return cur


def choose(tree: Tree, base: str | None, tip: str | None, default_tip: str | None = None) -> tuple[str, str]:
    """The ``(base, tip)`` a request means, or :class:`URDFError` saying why there is none."""
    label = tree.label
    for param, link in (("base", base), ("tip", tip)):
        if link is not None and link not in tree.children:
            raise URDFError(f"{label}: no link named {link!r} (for {param}){did_you_mean(link, tree.links)}",
                            code="unknown_link", link=link, param=param)
    explicit_base = base is not None
    if base is None:
        base = tree.root
    if tip is None:
        if default_tip is not None and default_tip in tree.children and _is_ancestor(tree, base, default_tip):
            # a robot name's registered tip (its flange or TCP) wins
            return base, default_tip
        tip, cands = tip_candidates(tree, base)
        if tip is None:
            # the best ten (tip_candidates' order: the longest chains first) and a count, never a list of 117
            shown = ", ".join(f"{x} ({n} joint{'s' if n != 1 else ''})" for x, n in cands[:10])
            more = f", ... ({len(cands)} in all; screw info lists the links)" if len(cands) > 10 else ""
            raise URDFError(f"{label}: the chain has several possible tips: {shown}{more}; choose one with tip=LINK",
                            code="several_tips", param="tip", candidates=cands, link=base)
        return base, tip
    if _root_of(tree, base) != _root_of(tree, tip):
        own = _root_of(tree, tip)
        if explicit_base:
            raise URDFError(
                f"{label}: links {base!r} and {tip!r} are not connected: {base!r} hangs from the root "
                f"{_root_of(tree, base)!r}, {tip!r} from {own!r} (a joint missing?)", code="not_below", link=tip,
                param="base")
        raise URDFError(
            f"{label}: link {tip!r} is not below the root {base!r}: it hangs from {own!r}, which no joint connects "
            f"to the robot (a joint missing?); give base={own} for the chain from there", code="not_below", link=tip,
            param="tip")
    return base, tip


def route(tree: Tree, base: str, tip: str) -> tuple[list[RawJoint], list[RawJoint]]:
    """The joints from ``base`` up to the common ancestor of ``base`` and ``tip``, then down from it to ``tip``.

    Both lists are in the order the chain traverses them (``up`` starts at ``base``'s parent joint); ``up`` is
    empty when ``base`` is an ancestor of ``tip``. The two links must share a root (:func:`choose` checks it).
    """
    above = {base}
    cur = base
    while cur in tree.parent_joint:
        cur = tree.parent_joint[cur].parent
        above.add(cur)
    down: list[RawJoint] = []
    cur = tip
    while cur not in above:
        rj = tree.parent_joint[cur]
        down.append(rj)
        cur = rj.parent
    down.reverse()
    up: list[RawJoint] = []
    top, cur = cur, base
    while cur != top:
        rj = tree.parent_joint[cur]
        up.append(rj)
        cur = rj.parent
    return up, down


def _inverse_origin(g: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = g[:3, :3].T
    out[:3, 3] = -g[:3, :3].T @ g[:3, 3]
    return out


def build_chain(tree: Tree, base: str | None, tip: str | None, source: str, default_tip: str | None = None) -> Chain:
    """Walk ``base -> tip`` (through their common ancestor) and compute each moving joint's twist and ``g_st(0)``.

    Joints between ``base`` and the common ancestor are traversed in reverse (:attr:`Joint.reversed`): their
    twists are negated and expressed in the base's frame, in the order the chain meets them, so that
    ``g_st(q) = g_{ancestor,base}(q)^-1 g_{ancestor,tip}(q)`` keeps the product-of-exponentials form.
    """
    label = tree.label
    base, tip = choose(tree, base, tip, default_tip)
    up, down = route(tree, base, tip)
    path = up + down
    for rj in path:
        block = joint_block(tree, rj)
        if block is not None:
            raise block
    # poses of the links at home in the base's frame, base to tip: climbing a joint is its origin inverted
    homes = np.empty((len(path) + 1, 4, 4))
    homes[0] = np.eye(4)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below, naming its joint
        for i, rj in enumerate(up):
            homes[i + 1] = homes[i] @ _inverse_origin(rj.origin)
        for i, rj in enumerate(down, start=len(up)):
            homes[i + 1] = homes[i] @ rj.origin
    if not np.all(np.isfinite(homes)):
        bad = path[int(np.argmax(~np.isfinite(homes[1:]).all(axis=(1, 2))))]
        raise URDFError(f"{label}: joint {bad.name!r}: g_st(0) is not finite there (origins too large?)",
                        code="non_finite", joint=bad.name)
    # each moving joint's axis in the base frame (scaled first: no overflow for 1e200, no underflow for 1e-200)
    # A joint's frame is its child link's: link i + 1 going down, link i climbing (the child comes first there).
    # A climbed joint moves the base by exp(-xi theta): its axis is negated, its variable keeps the URDF's sign.
    moving = [i for i, rj in enumerate(path) if rj.kind in MOVING]
    frame_of = np.array([i + (i >= len(up)) for i in moving], dtype=int)
    sign = np.array([-1.0 if i < len(up) else 1.0 for i in moving]).reshape(len(moving), 1)
    axes = np.array([path[i].axis for i in moving], dtype=float).reshape(len(moving), 3)
    if len(moving):
        axes = axes / np.max(np.abs(axes), axis=1, keepdims=True)
        axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
        axes = np.einsum("kij,kj->ki", homes[frame_of, :3, :3], axes)
        axes = sign * axes / np.linalg.norm(axes, axis=1, keepdims=True)
    points = homes[frame_of, :3, 3]
    # variables: chain joints that mimic nothing, and the joints that chain joints mimic, base to tip
    var_index: dict[str, int] = {}
    var_joints: list[RawJoint] = []
    joints: list[Joint] = []
    depths = [0]
    k = 0
    for i, rj in enumerate(path):
        if rj.kind in MOVING:
            master, mult, off = tree.mimics.get(rj.name, (rj.name, 1.0, 0.0)) if rj.mimic else (rj.name, 1.0, 0.0)
            if master not in var_index:
                var_index[master] = len(var_joints)
                var_joints.append(tree.joints[master])
            joints.append(
                Joint(
                    name=rj.name,
                    kind=rj.kind,
                    axis=tuple(axes[k].tolist()),
                    point=tuple(points[k].tolist()),
                    parent=rj.parent,
                    child=rj.child,
                    variable=var_index[master],
                    multiplier=float(mult),
                    offset=float(off),
                    mimic=rj.mimic[0] if rj.mimic else None,
                    reversed=i < len(up),
                )
            )
            k += 1
        depths.append(len(joints))
    links = [base] + [rj.parent for rj in up] + [rj.child for rj in down]
    T = homes[-1]
    limits = []
    for vj in var_joints:
        lim = vj.limits or Limits()
        if vj.kind == "continuous" or vj.reversed_limits:
            lim = Limits(None, None, lim.velocity, lim.effort)
        limits.append(lim)
    return Chain(
        robot=tree.robot,
        source=source,
        base=base,
        tip=tip,
        joint_names=tuple(v.name for v in var_joints),
        variable_kinds=tuple(v.kind for v in var_joints),
        limits=tuple(limits),
        joints=tuple(joints),
        home=T.copy(),
        links=tuple(links),
        link_homes=homes,
        link_depths=tuple(depths),
        tree=tuple(TreeJoint(j.name, j.kind, j.parent, j.child) for j in tree.joints.values()),
        root=tree.root,
        all_links=tree.links,
    )


def read_tree(src: Source) -> Tree:
    """Strictly parse and check a source: its links, its joints with their origins composed, defects and notes."""
    root = parse_xml(src.data, src.label)
    fallback = src.name or (os.path.splitext(os.path.basename(src.path))[0] if src.path else "robot")
    if src.path and src.path.lower().endswith(".xacro"):
        fallback = os.path.basename(src.path)[: -len(".xacro")].removesuffix(".urdf") or fallback
    tree = check_tree(root, src.label, fallback)
    if src.stray_xacro:
        tree = dataclasses.replace(tree, notes=(stray_xacro_finding(src), *tree.notes))
    return tree


def stray_xacro_finding(src: Source) -> Finding:
    """The warning for a URDF that holds xacro (an unused ``<xacro:property>``, ...): it was expanded."""
    return Finding("warning", "xacro_in_urdf", f"{src.label} holds xacro ({src.stray_xacro}); expanded with xacro "
                   "before reading (a URDF reader that does not expand xacro sees it unexpanded)")


def origin_matrix(xyz, rpy) -> np.ndarray:
    """URDF's origin: translation ``xyz`` and fixed-axis roll-pitch-yaw ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    x0, x1, x2 = (float(v) for v in xyz)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, x0],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr, x1],
        [-sp, cp * sr, cp * cr, x2],
        [0.0, 0.0, 0.0, 1.0],
    ])


def load(robot, base: str | None = None, tip=None, *, leaves: bool = False):
    """Load a chain, or one chain per tip (a :class:`~screwcli.MultiChain`); see :func:`screwcli.load`."""
    src = read_source(robot)
    if src.stray_xacro and src.name is None:  # a robot name's file is not the user's to fix: check reports it
        import warnings

        warnings.warn(stray_xacro_finding(src).message, stacklevel=2)
    trees: list[Tree] = []  # read at most once, whatever the number of tips

    def tree() -> Tree:
        if not trees:
            trees.append(read_tree(src))
        return trees[0]

    if not leaves and (tip is None or isinstance(tip, str)):
        return _load_one(src, base, tip, tree)
    if leaves:
        if tip is not None:
            raise ScrewError("give tip or leaves=True, not both", param="tip")
        structure = tree()
        tips = leaf_tips(structure, main_root(structure) if base is None else base)
    else:
        tips = list(tip)
        bad = next((x for x in tips if not isinstance(x, str)), None)
        if bad is not None or not tips:
            raise ScrewError(f"tip must be a link name or a list of them, not {bad!r}" if tips else
                             "tip: an empty list; give at least one link", param="tip")
    return MultiChain(tuple(_load_one(src, base, t, tree) for t in tips))


def _load_one(src: Source, base: str | None, tip: str | None, tree) -> Chain:
    return build_chain(tree(), base, tip, source=src.name or src.label, default_tip=src.default_tip)

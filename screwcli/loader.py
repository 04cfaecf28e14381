"""URDF -> :class:`~screwcli.chain.Chain`: a strict, safe parser, then yourdfpy, then twists and g_st(0).

yourdfpy is the URDF model, but it never sees a file that is not well-formed: on an XML error it falls back to a
recovering parser and returns a partial robot without complaint (a truncated UR5 loads as 4 joints instead of
16 and validates). So every file is first parsed here by a hardened lxml parser (no DTD, no entities, no
network, no huge trees) and checked for the structure a kinematic tree needs; only then does yourdfpy read it,
with meshes off.
"""

from __future__ import annotations

import difflib
import io
import os
from dataclasses import dataclass

import numpy as np

from .chain import Chain, Joint, Limits, TreeJoint
from .errors import ScrewError
from .source import MAX_BYTES, Source, read_source  # noqa: F401  (re-exported: loader.read_source)

MOVING = ("revolute", "continuous", "prismatic")
JOINT_TYPES = MOVING + ("fixed", "floating", "planar")


# ---------------------------------------------------------------------------------------------- strict XML
def parse_xml(data: bytes, label: str):
    """Parse ``data`` with a hardened parser and return the ``<robot>`` element.

    Refuses anything not well-formed, any DTD or entity declaration, and roots other than ``<robot>``.
    """
    from lxml import etree

    if b"<!ENTITY" in data or b"<!DOCTYPE" in data:
        raise ScrewError(f"{label}: declares a DOCTYPE or entities; URDF needs neither, and they are refused (unsafe)")
    parser = etree.XMLParser(
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        huge_tree=False,
        remove_comments=True,
        remove_pis=True,
        recover=False,
    )
    try:
        root = etree.fromstring(data, parser)
    except etree.XMLSyntaxError as e:
        line = f" at line {e.lineno}" if getattr(e, "lineno", None) else ""
        msg = str(e.msg if hasattr(e, "msg") else e).split("\n")[0]
        raise ScrewError(f"{label}: not well-formed XML{line}: {msg}") from None
    except ValueError as e:  # e.g. a str with an encoding declaration, or bad bytes
        raise ScrewError(f"{label}: not readable as XML: {e}") from None
    if root is None:
        raise ScrewError(f"{label}: no XML element found")
    for el in root.iter():
        if isinstance(el, etree._Entity):
            raise ScrewError(f"{label}: uses an entity reference (&{el.name};); refused for safety")
    tag = etree.QName(root).localname if isinstance(root.tag, str) else ""
    if tag != "robot":
        raise ScrewError(f"{label}: the root element is <{tag}>, not <robot>; is this a URDF file?")
    ns = root.nsmap or {}
    if any("xacro" in (uri or "") for uri in ns.values()) and any(
        isinstance(el.tag, str) and "xacro" in el.tag for el in root.iter()
    ):
        raise ScrewError(f"{label}: is a xacro file; expand it first: xacro {label} | screw ... -")
    return root


def _floats(text: str | None, count: int, what: str, label: str, default: str) -> np.ndarray:
    text = default if text is None else text
    try:
        vals = [float(x) for x in text.split()]
    except ValueError:
        raise ScrewError(f"{label}: {what} = {text!r} is not {count} numbers") from None
    if len(vals) != count:
        raise ScrewError(f"{label}: {what} = {text!r} must have {count} numbers, has {len(vals)}")
    arr = np.array(vals)
    if not np.all(np.isfinite(arr)):
        raise ScrewError(f"{label}: {what} = {text!r} is not finite")
    return arr


def _number(text: str | None, what: str, label: str) -> float | None:
    if text is None:
        return None
    try:
        x = float(text)
    except ValueError:
        raise ScrewError(f"{label}: {what} = {text!r} is not a number") from None
    if np.isnan(x):
        raise ScrewError(f"{label}: {what} is nan")
    return x


@dataclass(frozen=True)
class RawJoint:
    """A joint as read from the XML, checked for kinematics."""

    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray  # (4, 4) joint frame in the parent link's frame, as yourdfpy composes it
    axis: np.ndarray  # as written (not normalised)
    limits: Limits | None
    mimic: tuple[str, float, float] | None  # (joint, multiplier, offset)


@dataclass(frozen=True)
class Tree:
    """The checked structure of a URDF: its links and joints."""

    robot: str
    label: str
    links: tuple[str, ...]
    joints: dict  # name -> RawJoint, in file order
    parent_joint: dict  # child link -> RawJoint
    roots: tuple[str, ...]


def check_tree(root, label: str, fallback_name: str = "robot", model=None) -> Tree:
    """Check the ``<robot>`` element's kinematic structure and read its joints strictly.

    Numbers are checked here; with a yourdfpy ``model`` of the same file, each joint's origin is taken from it
    (yourdfpy is the URDF model; this pass only guards its input).
    """
    robot = root.get("name") or fallback_name
    links = []
    seen = set()
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise ScrewError(f"{label}: a <link> has no name")
        if name in seen:
            raise ScrewError(f"{label}: two links are named {name!r}; link names must be unique")
        seen.add(name)
        links.append(name)
    if not links:
        raise ScrewError(f"{label}: the robot {robot!r} has no links")
    joints: dict[str, RawJoint] = {}
    parent_joint: dict[str, RawJoint] = {}
    for el in root.findall("joint"):
        name = el.get("name")
        if not name:
            raise ScrewError(f"{label}: a <joint> has no name")
        where = f"{label}: joint {name!r}"
        if name in joints:
            raise ScrewError(f"{label}: two joints are named {name!r}; joint names must be unique")
        kind = el.get("type")
        if kind not in JOINT_TYPES:
            raise ScrewError(f"{where} has type {kind!r}; expected one of {', '.join(JOINT_TYPES)}")
        p, c = el.find("parent"), el.find("child")
        parent = p.get("link") if p is not None else None
        child = c.get("link") if c is not None else None
        if not parent or not child:
            raise ScrewError(f"{where} needs <parent link=...> and <child link=...>")
        for role, link in (("parent", parent), ("child", child)):
            if link not in seen:
                raise ScrewError(f"{where}: its {role} link {link!r} is not a <link> of the robot")
        if parent == child:
            raise ScrewError(f"{where} joins link {parent!r} to itself")
        if child in parent_joint:
            raise ScrewError(
                f"{label}: link {child!r} has two parents (joints {parent_joint[child].name!r} and {name!r}); "
                "a URDF must be a tree"
            )
        o = el.find("origin")
        xyz = _floats(o.get("xyz") if o is not None else None, 3, f"joint {name!r} origin xyz", label, "0 0 0")
        rpy = _floats(o.get("rpy") if o is not None else None, 3, f"joint {name!r} origin rpy", label, "0 0 0")
        a = el.find("axis")
        axis = _floats(a.get("xyz") if a is not None else None, 3, f"joint {name!r} axis", label, "1 0 0")
        if kind in MOVING and float(np.linalg.norm(axis)) < 1e-12:
            raise ScrewError(f"{where} has a zero axis; give it a direction, e.g. <axis xyz=\"0 0 1\"/>")
        lim = el.find("limit")
        limits = None
        if lim is not None:
            limits = Limits(
                lower=_number(lim.get("lower"), f"joint {name!r} limit lower", label),
                upper=_number(lim.get("upper"), f"joint {name!r} limit upper", label),
                velocity=_number(lim.get("velocity"), f"joint {name!r} limit velocity", label),
                effort=_number(lim.get("effort"), f"joint {name!r} limit effort", label),
            )
            if limits.lower is not None and limits.upper is not None and limits.lower > limits.upper:
                raise ScrewError(f"{where}: limit lower {limits.lower} is above upper {limits.upper}")
        mim = el.find("mimic")
        mimic = None
        if mim is not None:
            master = mim.get("joint")
            if not master:
                raise ScrewError(f"{where}: <mimic> needs a joint attribute")
            mult = _number(mim.get("multiplier"), f"joint {name!r} mimic multiplier", label)
            off = _number(mim.get("offset"), f"joint {name!r} mimic offset", label)
            mult = 1.0 if mult is None else mult
            off = 0.0 if off is None else off
            if not (np.isfinite(mult) and np.isfinite(off)):
                raise ScrewError(f"{where}: mimic multiplier and offset must be finite")
            mimic = (master, mult, off)
        if model is not None:
            origin = model.joint_map[name].origin
            origin = np.eye(4) if origin is None else np.asarray(origin, dtype=float)
        else:
            origin = _origin_matrix(xyz, rpy)
        rj = RawJoint(name, kind, parent, child, origin, axis, limits, mimic)
        joints[name] = rj
        parent_joint[child] = rj
    for rj in joints.values():
        if rj.mimic is not None and rj.mimic[0] not in joints:
            near = difflib.get_close_matches(rj.mimic[0], list(joints), n=3)
            hint = f"; did you mean {', '.join(near)}?" if near else ""
            raise ScrewError(f"{label}: joint {rj.name!r} mimics {rj.mimic[0]!r}, which is not a joint{hint}")
    # cycles: walk up from each link; a tree reaches a root in fewer steps than there are links
    for link in links:
        cur, steps = link, 0
        while cur in parent_joint:
            cur = parent_joint[cur].parent
            steps += 1
            if steps > len(links):
                raise ScrewError(f"{label}: the joints form a cycle through link {link!r}; a URDF must be a tree")
    roots = tuple(x for x in links if x not in parent_joint)
    return Tree(robot, label, tuple(links), joints, parent_joint, roots)


# ---------------------------------------------------------------------------------------------- chain
def _close(name: str, options) -> str:
    near = difflib.get_close_matches(name, list(options), n=3)
    return f"; did you mean {', '.join(near)}?" if near else ""


def children(tree: Tree) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {x: [] for x in tree.links}
    for rj in tree.joints.values():
        out[rj.parent].append(rj.child)
    return out


def leaves(tree: Tree, below: str) -> list[str]:
    """The leaf links of the subtree under ``below``, in file order."""
    kids = children(tree)
    out, stack = [], [below]
    while stack:
        cur = stack.pop()
        if not kids[cur]:
            out.append(cur)
        stack.extend(reversed(kids[cur]))
    return out


def _resolve_mimic(tree: Tree, rj: RawJoint) -> tuple[RawJoint, float, float]:
    """Follow a mimic to the joint that mimics nothing: ``q = mult * q_master + off``."""
    mult, off, cur, seen = 1.0, 0.0, rj, [rj.name]
    while cur.mimic is not None:
        master_name, m, o = cur.mimic
        # q_cur = m q_master + o, and q_rj = mult q_cur + off
        off = mult * o + off
        mult = mult * m
        cur = tree.joints[master_name]
        if cur.name in seen:
            raise ScrewError(f"{tree.label}: mimic cycle: {' -> '.join(seen + [cur.name])}")
        seen.append(cur.name)
        if cur.kind not in MOVING:
            raise ScrewError(f"{tree.label}: joint {seen[-2]!r} mimics {cur.name!r}, a {cur.kind} joint")
    return cur, mult, off


def build_chain(tree: Tree, base: str | None, tip: str | None, source: str, default_tip: str | None = None) -> Chain:
    """Walk ``base -> tip`` and compute each moving joint's unit twist and ``g_st(0)``."""
    label = tree.label
    if base is not None and base not in tree.links:
        raise ScrewError(f"{label}: no link named {base!r} (for --base){_close(base, tree.links)}")
    if tip is not None and tip not in tree.links:
        raise ScrewError(f"{label}: no link named {tip!r} (for --tip){_close(tip, tree.links)}")
    if base is None:
        if len(tree.roots) == 1:
            base = tree.roots[0]
        elif tip is not None:
            base = _root_of(tree, tip)
        else:
            raise ScrewError(f"{label}: several root links ({', '.join(tree.roots)}); choose one with --base")
    if tip is None:
        # A robot name's registered tip (its flange or TCP) wins over the only leaf: on arms whose one leaf is
        # a gripper jaw (Unitree Z1, SO-100) the leaf would add the jaw's joint to the chain.
        below = leaves(tree, base)
        if default_tip is not None and default_tip in tree.links and _is_ancestor(tree, base, default_tip):
            tip = default_tip
        elif len(below) == 1:
            tip = below[0]
        else:
            shown = ", ".join(below[:12]) + (f", ... ({len(below)} in all)" if len(below) > 12 else "")
            raise ScrewError(f"{label}: the chain has several possible tips ({shown}); choose one with --tip LINK")
    # path from tip up to base
    path: list[RawJoint] = []
    cur = tip
    while cur != base:
        if cur not in tree.parent_joint:
            raise ScrewError(
                f"{label}: link {base!r} is not an ancestor of {tip!r}; a chain runs from a base down to a tip "
                f"(the root is {_root_of(tree, tip)!r})"
            )
        rj = tree.parent_joint[cur]
        path.append(rj)
        cur = rj.parent
    path.reverse()
    for rj in path:
        if rj.kind in ("floating", "planar"):
            raise ScrewError(
                f"{label}: joint {rj.name!r} between {rj.parent!r} and {rj.child!r} is {rj.kind}, which has no single "
                f"twist; start the chain past it with --base {rj.child}"
            )
    # variables: chain joints that mimic nothing, and the joints that chain joints mimic, base to tip
    var_index: dict[str, int] = {}
    var_joints: list[RawJoint] = []
    T = np.eye(4)
    joints: list[Joint] = []
    links = [base]
    homes = [np.eye(4)]
    depths = [0]
    for rj in path:
        T = T @ rj.origin
        if rj.kind in MOVING:
            master, mult, off = _resolve_mimic(tree, rj) if rj.mimic else (rj, 1.0, 0.0)
            if master.kind != rj.kind and "prismatic" in (master.kind, rj.kind):
                raise ScrewError(
                    f"{label}: joint {rj.name!r} ({rj.kind}) mimics {master.name!r} ({master.kind}); "
                    "a revolute joint cannot follow a prismatic one"
                )
            if master.name not in var_index:
                var_index[master.name] = len(var_joints)
                var_joints.append(master)
            axis = T[:3, :3] @ (rj.axis / np.linalg.norm(rj.axis))
            axis = axis / np.linalg.norm(axis)
            joints.append(
                Joint(
                    name=rj.name,
                    kind=rj.kind,
                    axis=tuple(float(x) for x in axis),
                    point=tuple(float(x) for x in T[:3, 3]),
                    parent=rj.parent,
                    child=rj.child,
                    variable=var_index[master.name],
                    multiplier=float(mult),
                    offset=float(off),
                    mimic=rj.mimic[0] if rj.mimic else None,
                )
            )
        links.append(rj.child)
        homes.append(T.copy())
        depths.append(len(joints))
    limits = []
    for vj in var_joints:
        lim = vj.limits or Limits()
        if vj.kind == "continuous":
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
        link_homes=np.array(homes),
        link_depths=tuple(depths),
        tree=tuple(TreeJoint(j.name, j.kind, j.parent, j.child) for j in tree.joints.values()),
        root=tree.roots[0] if len(tree.roots) == 1 else _root_of(tree, tip),
        all_links=tree.links,
    )


def _root_of(tree: Tree, link: str) -> str:
    cur = link
    while cur in tree.parent_joint:
        cur = tree.parent_joint[cur].parent
    return cur


def _is_ancestor(tree: Tree, base: str, link: str) -> bool:
    cur = link
    while True:
        if cur == base:
            return True
        if cur not in tree.parent_joint:
            return False
        cur = tree.parent_joint[cur].parent


def read_tree(src: Source, *, with_model: bool = True) -> Tree:
    """Strictly parse and check a source, then read it with yourdfpy (only once it is known to be sound)."""
    root = parse_xml(src.data, src.label)
    fallback = src.name or (os.path.splitext(os.path.basename(src.path))[0] if src.path else "robot")
    tree = check_tree(root, src.label, fallback)
    if not with_model:
        return tree
    return check_tree(root, src.label, fallback, model=yourdfpy_model(root, tree.robot))


def _origin_matrix(xyz: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """URDF's origin: translation ``xyz`` and fixed-axis roll-pitch-yaw ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    T = np.eye(4)
    T[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    T[:3, 3] = xyz
    return T


def yourdfpy_model(root, robot_name: str):
    """The yourdfpy model of a checked ``<robot>`` element, meshes off (``package://`` URIs never matter)."""
    import yourdfpy
    from lxml import etree

    root = etree.fromstring(etree.tostring(root))  # a copy: the name fix below must not leak
    if not root.get("name"):
        root.set("name", robot_name)
    data = etree.tostring(root)
    return yourdfpy.URDF.load(
        io.BytesIO(data),
        build_scene_graph=False,
        load_meshes=False,
        build_collision_scene_graph=False,
        load_collision_meshes=False,
        filename_handler=yourdfpy.filename_handler_null,
    )


def load(robot, base: str | None = None, tip: str | None = None, *, cache: bool | None = None) -> Chain:
    """Load a chain; see :func:`screwcli.load`."""
    src = read_source(robot)
    from . import cache as model_cache

    use_cache = model_cache.enabled(cache)
    key = model_cache.key(src.digest, base, tip, src.default_tip, src.name or src.label) if use_cache else None
    if use_cache:
        hit = model_cache.get(key)
        if hit is not None:
            return hit
    tree = read_tree(src)
    chain = build_chain(tree, base, tip, source=src.name or src.label, default_tip=src.default_tip)
    if use_cache:
        model_cache.put(key, chain)
    return chain

"""Compare the kinematics of two URDFs: which joints were added, removed, renamed or changed, and how far the tip moves.

Only kinematics is compared: each joint's type, parent and child links, origin, axis, limits and mimic, and the
root link. Visuals, collisions, inertia, meshes, materials and the robot's name are never read (the loader skips
them), so changing them leaves two files the same.

**Pairing joints.** A joint of A and one of B are the same joint when they have the same name. Of the joints
left over, an A joint and a B joint are the same joint *renamed* when

1. they join links of the same names (same parent and same child), or else
2. they hang from the same place in the tree (the same parent link: its own name, or the child of a joint
   already paired, so a renamed link is followed) with the same type, origin and axis within ``tol``, and no
   other joint left over there on either side does (so an ambiguous pairing is never guessed).

Rule 2 runs from the roots down. What is still unpaired is *removed* (in A) or *added* (in B).

**The pose.** The chain ``base -> tip`` of each file (``base`` and ``tip`` apply to both; by default the tip a
robot name registers, if both files have that link, else each file's own default chain) is evaluated at
``samples`` seeded configurations drawn uniformly within the joint limits (where A and B differ, within the
overlap of both; a continuous or unlimited revolute joint in ``[-pi, pi]``, an unlimited prismatic one in
``[-1, 1]`` m), and the largest difference of the tip pose is reported: position in metres, rotation as the
angle of ``R_a^T R_b`` in radians. This needs the two chains to have the same variables (by name, after
renames); otherwise :attr:`DiffReport.pose_skipped` says why there is no pose comparison.

``tol`` (default :data:`TOL`) applies to every number compared: origin positions (m, the distance between the
two), origin rotations and axes (rad, the angle between the two), limits and mimic multipliers and offsets
(their absolute difference), and the tip pose (m and rad).
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any, NamedTuple

import numpy as np

from ..constants import CHUNK
from ..errors import ScrewError
from ..lie import quaternion
from ..model import loader
from ..model.loader import MOVING, URDFError

TOL = 1e-9  # metres and radians, and the absolute difference of limits and mimic numbers
SAMPLES = 1000
SEED = 0
PRISMATIC_RANGE = 1.0  # an unlimited prismatic joint is sampled in [-1, 1] m
PLACE_WORK = 1_000_000  # rule 2 compares at most this many joint pairs under one link (a hostile file's bound)

KINDS = ("added", "removed", "renamed", "changed", "pose")
FIELDS = ("root", "type", "parent", "child", "origin.xyz", "origin.rpy", "axis", "limit.lower", "limit.upper",
          "limit.velocity", "limit.effort", "mimic", "refused", "position", "rotation")


class Difference(NamedTuple):
    """One difference. ``kind`` is one of :data:`KINDS`; ``joint`` the joint's name in A (in B when added; None
    for the root or the pose); ``field`` one of :data:`FIELDS` for ``changed`` and ``pose`` (else None); ``a`` and
    ``b`` the values in A and B as written (a number, a list of numbers, a name, a description or None)."""

    kind: str
    joint: str | None
    field: str | None
    a: Any
    b: Any


class PoseDiff(NamedTuple):
    """The tip pose compared over ``samples`` configurations; ``joints`` are A's variables (B's in the same order
    after renames); the worst configurations are in A's order, radians and metres."""

    base: str
    tip: str
    joints: tuple[str, ...]
    samples: int
    seed: int
    max_position_error: float
    max_rotation_error: float
    worst_position_q: np.ndarray
    worst_rotation_q: np.ndarray


class DiffReport(NamedTuple):
    """The result of :func:`diff`; ``same`` is True when there is no difference (the pose included)."""

    a: str
    b: str
    tol: float
    differences: tuple[Difference, ...]
    pose: PoseDiff | None
    pose_skipped: str | None
    # per joint of the differences (A's name; B's when added): the line of its <joint> element in B's own file,
    # where the file has it (not for B expanded from xacro); never mutated
    b_lines: dict[str, int] = {}

    @property
    def same(self) -> bool:
        return not self.differences


# ---------------------------------------------------------------------------------------------- numbers
def rotation_angle(Ra, Rb) -> np.ndarray:
    """The angle of ``Ra^T Rb``, ``(...)``, accurate for small angles: ``|Ra - Rb|_F = 2 sqrt(2) sin(theta / 2)``."""
    d = np.linalg.norm(np.asarray(Ra) - np.asarray(Rb), axis=(-2, -1)) / (2.0 * math.sqrt(2.0))
    return 2.0 * np.arcsin(np.minimum(d, 1.0))


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    v = v / np.max(np.abs(v))
    return v / np.linalg.norm(v)


def _axis_angle(a, b) -> float:
    """The angle between two directions (as written, not normalised), radians."""
    return float(2.0 * math.asin(min(np.linalg.norm(_unit(a) - _unit(b)) / 2.0, 1.0)))


def _close(x, y, tol: float) -> bool:
    if x is None or y is None:
        return x is None and y is None
    return abs(x - y) <= tol


def _floats(v) -> list[float]:
    return [float(x) + 0.0 for x in v]


# ---------------------------------------------------------------------------------------------- pairing
def _same_place_kinematics(ra, rb, tol: float) -> bool:
    if ra.kind != rb.kind:
        return False
    if np.linalg.norm(np.subtract(ra.xyz, rb.xyz)) > tol:
        return False
    if rotation_angle(ra.origin[:3, :3], rb.origin[:3, :3]) > tol:
        return False
    return ra.kind not in MOVING or _axis_angle(ra.axis, rb.axis) <= tol


def _top_down_links(tree) -> list[str]:
    """The tree's links, each after its parent (the roots' subtrees in file order)."""
    out = []
    for root in tree.roots:
        stack = [root]
        while stack:
            link = stack.pop()
            out.append(link)
            stack.extend(reversed(tree.children[link]))
    return out


class _Pairing:
    """The joints of A paired with those of B (the module docstring's rules), and A's links mapped to B's."""

    def __init__(self, ta, tb, tol: float):
        self.ta, self.tb = ta, tb
        self.pairs: dict[str, str] = {n: n for n in ta.joints if n in tb.joints}
        taken = set(self.pairs.values())
        by_links = {(rj.parent, rj.child): n for n, rj in tb.joints.items() if n not in taken}
        for n, rj in ta.joints.items():
            m = by_links.get((rj.parent, rj.child))
            if n not in self.pairs and m is not None and m not in taken:
                self.pairs[n] = m
                taken.add(m)
        left_b: dict[str, list[str]] = {}
        for n, rj in tb.joints.items():
            if n not in taken:
                left_b.setdefault(rj.parent, []).append(n)
        for link in _top_down_links(ta):  # a link's place in B is known once its parent joint is paired
            kids = [ta.parent_joint[c] for c in ta.children[link] if ta.parent_joint[c].name not in self.pairs]
            cands_b = [m for m in left_b.get(self.link(link), ()) if m not in taken] if kids else []
            if not cands_b or len(kids) * len(cands_b) > PLACE_WORK:
                continue
            match = {x.name: [m for m in cands_b if _same_place_kinematics(x, tb.joints[m], tol)] for x in kids}
            claimed = Counter(m for ms in match.values() for m in ms)
            for x in kids:
                ms = match[x.name]
                if len(ms) == 1 and claimed[ms[0]] == 1:
                    self.pairs[x.name] = ms[0]
                    taken.add(ms[0])

    def link(self, x: str) -> str:
        """The B link that A's link ``x`` is: the child of the pair of its parent joint, B's root for A's root, or
        the link of the same name."""
        rj = self.ta.parent_joint.get(x)
        if rj is not None and rj.name in self.pairs:
            return self.tb.joints[self.pairs[rj.name]].child
        if rj is None and x == self.ta.root:
            return self.tb.root
        return x


# ---------------------------------------------------------------------------------------------- differences
def _describe(rj) -> str:
    return f"{rj.kind or 'untyped'} {rj.parent} -> {rj.child}"


def _refusal(tree, name: str) -> str | None:
    e = tree.defects.get(name)
    return None if e is None else str(e).removeprefix(tree.label + ": ")


def _changes(ra, rb, pairing: _Pairing, tol: float) -> list[Difference]:
    out = []

    def add(field, a, b):
        out.append(Difference("changed", ra.name, field, a, b))

    if ra.kind != rb.kind:
        add("type", ra.kind, rb.kind)
    if rb.parent != pairing.link(ra.parent):
        add("parent", ra.parent, rb.parent)
    if rb.child != ra.child:
        add("child", ra.child, rb.child)
    if np.linalg.norm(np.subtract(ra.xyz, rb.xyz)) > tol:
        add("origin.xyz", _floats(ra.xyz), _floats(rb.xyz))
    if rotation_angle(ra.origin[:3, :3], rb.origin[:3, :3]) > tol:
        add("origin.rpy", _floats(ra.rpy), _floats(rb.rpy))
    moving = ra.kind in MOVING and rb.kind in MOVING
    if moving and _axis_angle(ra.axis, rb.axis) > tol:
        add("axis", _floats(ra.axis), _floats(rb.axis))
    la, lb = ra.limits or loader.Limits(), rb.limits or loader.Limits()
    bounded = {"revolute", "prismatic"}
    for key in ("lower", "upper", "velocity", "effort"):
        if key in ("lower", "upper") and not (ra.kind in bounded and rb.kind in bounded):
            continue
        if not moving:
            continue
        x, y = getattr(la, key), getattr(lb, key)
        if not _close(x, y, tol):
            add(f"limit.{key}", x, y)
    if moving:
        ma = None if ra.mimic is None else [pairing.pairs.get(ra.mimic[0], ra.mimic[0]), *ra.mimic[1:]]
        mb = None if rb.mimic is None else list(rb.mimic)
        if (ma is None) != (mb is None) or (ma is not None and mb is not None and not (
                ma[0] == mb[0] and _close(ma[1], mb[1], tol) and _close(ma[2], mb[2], tol))):
            add("mimic", None if ra.mimic is None else list(ra.mimic), mb)
    ea, eb = _refusal(pairing.ta, ra.name), _refusal(pairing.tb, rb.name)
    if ea != eb:
        add("refused", ea, eb)
    return out


def compare_trees(ta, tb, tol: float = TOL) -> tuple[tuple[Difference, ...], _Pairing]:
    """The differences between two loaded trees (:func:`screwcli.model.loader.read_tree`), and the pairing."""
    pairing = _Pairing(ta, tb, tol)
    out = []
    if ta.root != tb.root:
        out.append(Difference("changed", None, "root", ta.root, tb.root))
    for name, ra in ta.joints.items():
        m = pairing.pairs.get(name)
        if m is None:
            out.append(Difference("removed", name, None, _describe(ra), None))
            continue
        if m != name:
            out.append(Difference("renamed", name, None, name, m))
        out.extend(_changes(ra, tb.joints[m], pairing, tol))
    paired = set(pairing.pairs.values())
    out.extend(Difference("added", n, None, None, _describe(rb)) for n, rb in tb.joints.items() if n not in paired)
    return tuple(out), pairing


# ---------------------------------------------------------------------------------------------- the pose
def _ends(ta, sa, tb, sb, base, tip, pairing) -> tuple[tuple[str, str], tuple[str, str]] | str:
    """``((base_a, tip_a), (base_b, tip_b))``, or why there is no pair of chains to compare.

    An explicit ``base`` or ``tip`` that one file does not have (or that is not above the tip) is the user's
    error and raised; a default chain that cannot be chosen is a reason to skip.
    """
    tip_for = tip
    if tip is None:  # a robot name's registered tip, when both files have that link
        tip_for = next((x for x in (sa.default_tip, sb.default_tip)
                        if x is not None and x in ta.children and x in tb.children), None)
    ends = []
    for tree, src in ((ta, sa), (tb, sb)):
        try:
            ends.append(loader.choose(tree, base, tip_for, src.default_tip))
        except URDFError as e:
            if tip is not None or e.code == "unknown_link":
                raise
            try:  # the registered tip is not below this base: the file's own default chain
                ends.append(loader.choose(tree, base, None, src.default_tip))
            except URDFError as e2:
                if e2.code == "unknown_link":
                    raise
                return str(e2)
    (ba, ea), (bb, eb) = ends
    if tip is None and pairing.link(ea) != eb:
        return (f"the default chains end at different links ({sa.label}: {ea}, {sb.label}: {eb}); choose one "
                "with tip=LINK")
    if base is None and pairing.link(ba) != bb:
        return (f"the default chains start at different links ({sa.label}: {ba}, {sb.label}: {bb}); choose one "
                "with base=LINK")
    return (ba, ea), (bb, eb)


def _range(kind: str, lim) -> tuple[float, float]:
    if kind == "continuous":
        return -math.pi, math.pi
    default = PRISMATIC_RANGE if kind == "prismatic" else math.pi
    lo = lim.lower if lim.lower is not None and math.isfinite(lim.lower) else -default
    hi = lim.upper if lim.upper is not None and math.isfinite(lim.upper) else default
    return lo, hi


def _compare_poses(ca, cb, pairing, samples: int, seed: int) -> PoseDiff | str:
    mapped = [pairing.pairs.get(n) for n in ca.joint_names]
    if sorted(x or "" for x in mapped) != sorted(cb.joint_names) or None in mapped:
        only_a = [n for n, m in zip(ca.joint_names, mapped, strict=True) if m not in cb.joint_names]
        back = {v: k for k, v in pairing.pairs.items()}
        only_b = [n for n in cb.joint_names if back.get(n) not in ca.joint_names]
        parts = [f"{label} has {', '.join(names)}" for label, names in (("only A", only_a), ("only B", only_b))
                 if names]
        return f"the chains have different variables ({'; '.join(parts)})"
    order = np.array([cb.joint_names.index(m) for m in mapped], dtype=int)
    lower, upper = np.empty(ca.n), np.empty(ca.n)
    for i, j in enumerate(order):
        lo_a, hi_a = _range(ca.variable_kinds[i], ca.limits[i])
        lo_b, hi_b = _range(cb.variable_kinds[j], cb.limits[j])
        lower[i], upper[i] = max(lo_a, lo_b), min(hi_a, hi_b)
        if lower[i] > upper[i]:
            return (f"joint {ca.joint_names[i]!r} has ranges that do not overlap (A: [{lo_a:g}, {hi_a:g}], "
                    f"B: [{lo_b:g}, {hi_b:g}])")
    rng = np.random.default_rng(seed)
    worst_p, worst_r = (-1.0, np.zeros(ca.n)), (-1.0, np.zeros(ca.n))
    done = 0
    while done < samples:
        k = min(CHUNK, samples - done)
        q = lower + (upper - lower) * rng.random((k, ca.n))
        qb = np.empty_like(q)
        qb[:, order] = q
        ga, gb = ca.fk(q), cb.fk(qb)
        perr = np.linalg.norm(ga[:, :3, 3] - gb[:, :3, 3], axis=-1)
        rerr = rotation_angle(ga[:, :3, :3], gb[:, :3, :3])
        i, j = int(np.argmax(perr)), int(np.argmax(rerr))
        if perr[i] > worst_p[0]:
            worst_p = (float(perr[i]), q[i].copy())
        if rerr[j] > worst_r[0]:
            worst_r = (float(rerr[j]), q[j].copy())
        done += k
    return PoseDiff(ca.base, ca.tip, tuple(ca.joint_names), samples, seed, max(worst_p[0], 0.0), max(worst_r[0], 0.0),
                    worst_p[1], worst_r[1])


def _pose_differences(pose: PoseDiff, ca, cb, pairing, tol: float) -> list[Difference]:
    out = []
    order = [cb.joint_names.index(pairing.pairs[n]) for n in ca.joint_names]

    def at(q):
        qb = np.empty_like(q)
        qb[order] = q
        return ca.fk(q), cb.fk(qb)

    if pose.max_position_error > tol:
        ga, gb = at(pose.worst_position_q)
        out.append(Difference("pose", None, "position", _floats(ga[:3, 3]), _floats(gb[:3, 3])))
    if pose.max_rotation_error > tol:
        ga, gb = at(pose.worst_rotation_q)
        out.append(Difference("pose", None, "rotation", _floats(quaternion.from_matrix(ga[:3, :3])),
                              _floats(quaternion.from_matrix(gb[:3, :3]))))
    return out


# ---------------------------------------------------------------------------------------------- the entry
def _check_numbers(tol, samples, seed) -> tuple[float, int, int]:
    try:
        tol = float(tol)
    except (TypeError, ValueError):
        raise ScrewError(f"tol must be a number, got {tol!r}", param="tol") from None
    if not (math.isfinite(tol) and tol >= 0):
        raise ScrewError(f"tol must be a finite number >= 0, got {tol!r}", param="tol")
    for name, value in (("samples", samples), ("seed", seed)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise ScrewError(f"{name} must be a whole number >= 0, got {value!r}", param=name)
    return tol, int(samples), int(seed)


def diff(a, b, *, base: str | None = None, tip: str | None = None, tol: float = TOL, samples: int = SAMPLES,
         seed: int = SEED) -> DiffReport:
    """Compare the kinematics of two robots (the module docstring says what and how).

    Args:
        a, b: each a URDF path, a robot name or ``"-"`` (standard input; not both).
        base, tip: the chain whose tip pose is compared, in both files (default: the default chain of each).
        tol: metres and radians, and the absolute difference of limits and mimic numbers (default 1e-9).
        samples: configurations for the pose comparison (0: none). seed: their seed.

    Returns:
        DiffReport: the differences (A's file order, then the joints added) and the pose comparison, or why it
        was skipped.

    Raises:
        ScrewError: a source cannot be read or is not a URDF, both are ``"-"``, ``base`` or ``tip`` is not a link
            of one of them, or a number is out of range.
    """
    tol, samples, seed = _check_numbers(tol, samples, seed)
    if isinstance(a, str) and isinstance(b, str) and a == "-" and b == "-":
        raise ScrewError("A and B cannot both be - (standard input): pass one of them as a file or a robot name")
    sa, sb = loader.read_source(a), loader.read_source(b)
    ta, tb = loader.read_tree(sa), loader.read_tree(sb)
    differences, pairing = compare_trees(ta, tb, tol)
    pose, skipped = None, None
    if samples == 0:
        skipped = "no samples asked for (samples=0)"
    else:
        ends = _ends(ta, sa, tb, sb, base, tip, pairing)
        if isinstance(ends, str):
            skipped = ends
        else:
            try:
                ca = loader.build_chain(ta, *ends[0], source=sa.name or sa.label, default_tip=sa.default_tip)
                cb = loader.build_chain(tb, *ends[1], source=sb.name or sb.label, default_tip=sb.default_tip)
            except URDFError as e:
                skipped = f"{e}"
            else:
                found = _compare_poses(ca, cb, pairing, samples, seed)
                if isinstance(found, str):
                    skipped = found
                else:
                    pose = found
                    differences += tuple(_pose_differences(pose, ca, cb, pairing, tol))
    return DiffReport(sa.label, sb.label, tol, differences, pose, skipped, _lines_in_b(differences, pairing, tb, sb))


def _lines_in_b(differences, pairing, tb, sb) -> dict[str, int]:
    """The line of each differing joint's element in B (A's name, or B's for one added), where B's file has it."""
    if sb.xacro:
        return {}
    out = {}
    for d in differences:
        if d.joint is None:
            continue
        name = d.joint if d.kind == "added" else pairing.pairs.get(d.joint)
        rj = tb.joints.get(name) if name is not None else None
        if rj is not None and rj.line:
            out[d.joint] = rj.line
    return out

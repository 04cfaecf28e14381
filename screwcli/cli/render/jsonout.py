"""JSON: one object per configuration and line; floats at full precision, never nan or inf (``null``)."""

from __future__ import annotations

import codecs
import functools
import json
import math
import sys

from ...constants import JACOBIAN_ROWS as ROWS
from .base import Renderer
from .scan_data import to_json


def clean(x):
    """``x`` with numpy arrays as lists and non-finite floats as None, ready for ``json.dumps``."""
    if hasattr(x, "tolist"):
        x = x.tolist()
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    return x


def _plain(x):
    """A numpy array or scalar as Python numbers; ``-0.0`` becomes ``0.0`` (adding 0.0 does exactly that)."""
    if hasattr(x, "tolist"):  # numpy arrays and scalars
        return (x + 0.0).tolist() if getattr(x, "dtype", None) is not None and x.dtype.kind == "f" else x.tolist()
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")


@functools.cache
def _unicode(encoding: str) -> bool:
    try:
        return codecs.lookup(encoding).name.startswith("utf")
    except LookupError:
        return False


def _ascii(stream=None) -> bool:
    """Whether names must be ``\\u`` escapes: the encoding of ``stream`` (default: standard output) cannot write
    all of Unicode (latin-1, ascii). Then the JSON is ASCII and still the same data; in UTF-8 names are written as
    they are."""
    return not _unicode(getattr(sys.stdout if stream is None else stream, "encoding", None) or "utf-8")


def dumps(obj, stream=None) -> str:
    """One line of JSON for ``stream`` (default: standard output); non-finite floats become null (the fast path
    assumes there are none)."""
    ascii_only = _ascii(stream)
    try:
        return json.dumps(obj, allow_nan=False, default=_plain, ensure_ascii=ascii_only)
    except ValueError:
        return json.dumps(clean(obj), allow_nan=False, ensure_ascii=ascii_only)


class JsonRenderer(Renderer):
    def _emit(self, objects) -> None:
        out = self.out
        out.write("".join(dumps(o, out) + "\n" for o in objects))

    @staticmethod
    def _head(h) -> dict:
        return {"robot": h.robot, "base": h.base, "tip": h.tip, "joints": list(h.joints)}

    def robots(self, result) -> None:
        rows = [
            {"name": r.name, "joints": r.joints, "tip": r.tip, "source": r.source, "description": r.description,
             "path": r.path, "kinds": r.kinds, "loads": r.loads}
            for r in result.robots
        ]
        self._emit([{"robots": rows}])

    def info(self, result) -> None:
        c = result.chain
        on_chain = set(c.links)
        variables = [
            {"name": name, "kind": kind, "lower": lim.lower, "upper": lim.upper, "velocity": lim.velocity,
             "effort": lim.effort}
            for name, kind, lim in zip(c.joint_names, c.variable_kinds, c.limits, strict=True)
        ]
        moving = [
            {"name": j.name, "kind": j.kind, "variable": c.joint_names[j.variable], "multiplier": j.multiplier,
             "offset": j.offset, "mimic": j.mimic, "reversed": j.reversed, "axis": list(j.axis), "point": list(j.point),
             "twist": c.twists[i], "pitch": float(result.pitch[i])}
            for i, j in enumerate(c.joints)
        ]
        tree = [
            {"name": t.name, "kind": t.kind, "parent": t.parent, "child": t.child,
             "on_chain": t.parent in on_chain and t.child in on_chain}
            for t in c.tree
        ]
        self._emit([{
            "robot": c.robot, "source": c.source, "base": c.base, "tip": c.tip, "root": c.root,
            "joints": list(c.joint_names), "variables": variables, "moving_joints": moving, "home": c.home,
            "links": list(c.links), "tree": tree,
            "ik_family": result.ik_family, "ik_family_reason": result.ik_family_reason,
        }])

    def tree(self, result) -> None:
        self._emit([{
            "robot": result.robot, "source": result.source, "base": result.base, "root": result.root, "tip": None,
            "candidates": [{"tip": link, "joints": n} for link, n in result.candidates],
            "tree": [{"name": t.name, "kind": t.kind, "parent": t.parent, "child": t.child} for t in result.tree],
        }])

    def check(self, result) -> None:
        r = result.report

        def finding(f):
            # a mesh's element and line; for a file expanded from xacro, the line's file and line_source
            where = {k: v for k, v in (("element", f.element), ("line", f.line), ("file", f.file),
                                       ("line_source", f.line_source)) if v is not None}
            return {"code": f.code, "message": f.message, "joint": f.joint, "link": f.link, **where}

        self._emit([{
            "source": r.source, "robot": r.robot, "ok": not result.failed,
            "errors": [finding(f) for f in r.errors], "warnings": [finding(f) for f in r.warnings],
            "chains": [{"base": base, "tip": tip} for base, tip in r.chains_checked],
        }])

    def fk(self, result) -> None:
        self._emit(self._fk_objects(result))

    def jacobian(self, result) -> None:
        self._emit(self._jacobian_objects(result))

    def singular(self, result) -> None:
        self._emit(self._singular_objects(result))

    def render_tips(self, results) -> None:
        """Configuration by configuration, one object per tip (each object names its ``tip``)."""
        per_tip = [getattr(self, f"_{r.command}_objects")(r) for r in results]
        self._emit(o for row in zip(*per_tip, strict=True) for o in row)

    def _fk_objects(self, result) -> list:
        head = self._head(result.batch.header)
        q, g = _plain(result.batch.q), _plain(result.pose)  # one conversion per chunk, not per row
        p, w, rpy, zyz = map(_plain, (result.pose[:, :3, 3], result.quaternion_wxyz, result.rpy, result.zyz))
        return [
            {**head, "q": q[i], "pose": g[i], "position": p[i], "quaternion_wxyz": w[i], "rpy": rpy[i],
             "euler_zyz": zyz[i]}
            for i in range(result.batch.size)
        ]

    def _jacobian_objects(self, result) -> list:
        head = self._head(result.batch.header)
        q, J = _plain(result.batch.q), _plain(result.jacobian)
        return [
            {**head, "q": q[i], "frame": result.frame, "rows": list(ROWS), "jacobian": J[i]}
            for i in range(result.batch.size)
        ]

    def _singular_objects(self, result) -> list:
        head = self._head(result.batch.header)
        r = result.report
        return [
            {**head, "q": result.batch.q[i], **r.item(i).to_dict(), "tol": float(r.tol[i]),
             "verdict": result.verdict(i), "near_singular": bool(result.near[i]), "measure": str(result.measure),
             "measure_value": float(result.value[i]), "threshold": result.limit}
            for i in range(result.batch.size)
        ]

    def scan(self, result) -> None:
        self._emit([to_json(result.report, result.how)])

"""``screw ik`` output: a table per target (or a row per target of an ``--input`` file), JSON lines, or CSV.

Each renderer takes :class:`Solved` chunks; ``q`` in JSON and CSV is always in radians and metres. JSON
carries the keys of docs/conventions.md (``robot``, ``base``, ``tip``, ``joints``, ``target`` (4 x 4; with
``--position-only`` the rotation entries are null), ``q``, ``success``, ``position_error``, ``rotation_error``
(null with ``--position-only``), ``iterations``), plus ``line`` for a row of an ``--input`` file and
``solution`` with ``--all``.
"""

from __future__ import annotations

import numpy as np

from ..results import Header, Solved
from .csvout import CsvRenderer
from .jsonout import JsonRenderer


def _pose(target) -> list:
    """The target as a 4 x 4 list; a position alone has null rotation entries (any orientation will do)."""
    t = np.asarray(target, dtype=float)
    if t.shape == (4, 4):
        return t.tolist()
    return [[None, None, None, float(t[0])], [None, None, None, float(t[1])], [None, None, None, float(t[2])],
            [0.0, 0.0, 0.0, 1.0]]


class Common:
    def __init__(self, chain, position_only: bool, tol):
        self.header = Header.of(chain)
        self.chain = chain
        self.position_only = position_only
        self.tol = tol
        self.count = 0  # targets rendered (solutions, with --all)

    def _label(self, solved: Solved, i: int) -> int:
        if solved.distinct:
            return i + 1
        return solved.lines[i] if solved.lines else self.count + i + 1


class IkJson(Common, JsonRenderer):
    def __init__(self, out=None, *, chain, position_only=False, tol=None, **kw):
        JsonRenderer.__init__(self, out, **kw)
        Common.__init__(self, chain, position_only, tol)

    def ik(self, solved: Solved) -> None:
        r = solved.result
        head = self._head(self.header)
        objects = []
        for i in range(len(r.q)):
            o = {**head, "target": _pose(solved.targets[i]), "q": r.q[i], "success": bool(r.success[i]),
                 "position_error": float(r.position_error[i]),
                 "rotation_error": None if self.position_only else float(r.rotation_error[i]),
                 "iterations": int(r.iterations[i])}
            method = str(r.method[i]) if hasattr(r, "method") else "numeric"
            o["method"] = method
            if method == "analytic":
                o["branch"], o["singular"] = str(r.branch[i]), bool(r.singular[i])
                free = getattr(r, "free_joints", None)
                o["free_joints"] = [] if free is None else [j for j, f in zip(self.header.joints, free[i],
                                                                                strict=True) if f]
            if getattr(r, "sweep_value", None) is not None:
                o["sweep_value"] = float(r.sweep_value[i])
            if solved.lines:
                o["line"] = solved.lines[i]
            if solved.distinct:
                o["solution"] = i + 1
            objects.append(o)
        self._emit(objects)
        self.count += len(r.q)


class IkCsv(Common, CsvRenderer):
    def __init__(self, out=None, *, chain, position_only=False, tol=None, **kw):
        CsvRenderer.__init__(self, out, **kw)
        Common.__init__(self, chain, position_only, tol)

    def ik(self, solved: Solved) -> None:
        r = solved.result
        first = "solution" if solved.distinct else "target"
        header = [first, *self.header.joints, "success", "position_error", "rotation_error", "iterations"]
        rows = [[self._label(solved, i), *r.q[i].tolist(), bool(r.success[i]), float(r.position_error[i]),
                 None if self.position_only else float(r.rotation_error[i]), int(r.iterations[i])]
                for i in range(len(r.q))]
        self._write(header, rows)
        self.count += len(r.q)

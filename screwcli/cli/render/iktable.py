"""``screw ik`` tables: the solution per joint with its limits, and the residual; a row per target of a batch."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from rich.console import Group
from rich.text import Text

from ...lie import euler, quaternion
from ..results import Solved
from .ik_data import Common
from .table import TableRenderer

if TYPE_CHECKING:
    from rich.table import Table


class IkTable(Common, TableRenderer):
    def __init__(self, out=None, *, chain, position_only=False, tol=None, console=None, **kw):
        TableRenderer.__init__(self, out, console=console, **kw)
        Common.__init__(self, chain, position_only, tol)

    def _limit(self, x, kind: str) -> str:
        return "-" if x is None else self.value(x, kind)

    def _target_grid(self, target):
        g = self._grid(4)
        t = np.asarray(target, dtype=float)
        if t.shape == (3,):
            g.add_row("target position (m)", *(self.num(x) for x in t))
            g.add_row("orientation", "any (--position-only)")
            return g
        self._matrix_rows(g, "target", t)
        g.add_row("position (m)", *(self.num(x) for x in t[:3, 3]))
        g.add_row("quaternion (w, x, y, z)", *(self.num(x) for x in quaternion.from_matrix(t[:3, :3])))
        g.add_row(f"roll, pitch, yaw ({self.angle_unit})", *(self.angle(x) for x in euler.matrix_to_rpy(t[:3, :3])))
        return g

    def _residual(self, r, i: int):
        g = self._grid(1)
        g.add_row("solved", "yes" if r.success[i] else f"NO: not reached; best answer off by {self._off(r, i)}")
        g.add_row("position error (m)", f"{float(r.position_error[i]):.3g}")
        if not self.position_only:
            g.add_row(f"rotation error ({self.angle_unit})", f"{float(self.angle_value(r.rotation_error[i])):.3g}")
        if getattr(r, "method", None) is not None and r.method[i] == "analytic":
            g.add_row("method", "closed form" + (", singular" if r.singular[i] else ""))
            g.add_row("branch", str(r.branch[i]))
            free = getattr(r, "free_joints", None)
            if r.singular[i] and free is not None and np.any(free[i]):
                g.add_row("free joints", ", ".join(j for j, f in zip(self.header.joints, free[i], strict=True) if f))
        else:
            g.add_row("method", "numeric")
            g.add_row("iterations", str(int(r.iterations[i])))
        p, a = self.tol
        g.add_row("tolerance", f"{p:.3g} m" + ("" if self.position_only else f", {self.angle_value(a):.3g} "
                                                                             f"{self.angle_unit}"))
        return g

    def _free(self, r) -> str:
        """``: free wrist_1_joint, wrist_3_joint``: the joints free at any singular solution of ``r``."""
        free = getattr(r, "free_joints", None)
        if free is None:
            return ""
        names = [j for j, f in zip(self.header.joints, np.any(free[np.asarray(r.singular, bool)], axis=0),
                                   strict=True) if f]
        return f"; free: {', '.join(names)}" if names else ""

    def _off(self, r, i: int) -> str:
        """How far answer ``i`` is from its target: ``4.16 m`` (and the rotation, unless --position-only)."""
        off = f"{float(r.position_error[i]):.3g} m"
        return off if self.position_only else f"{off}, {self.angle_value(r.rotation_error[i]):.3g} {self.angle_unit}"

    def _distinct_caption(self, r) -> str:
        """What ``--all`` found: the distinct solutions, or, when none reaches the target, how far the best is."""
        n = len(r.q)
        if n and not np.asarray(r.success, dtype=bool).any():
            best = int(np.argmin(r.position_error))
            return f"not reached; best answer (solution {best + 1}) off by {self._off(r, best)}"
        return f"{n} distinct solution{'' if n == 1 else 's'} within the limits"

    def _solutions_by_joint(self, r, h):
        """``--all`` transposed to fit: a row per joint (and per error), a column per solution; as many
        solutions side by side as the console holds, the rest in further tables below."""
        rows = [[name, self.unit(k), *(self.value(r.q[i, j], k) for i in range(len(r.q)))]
                for j, (name, k) in enumerate(zip(h.joints, h.kinds, strict=True))]
        rows.append(["position error", "m", *(f"{float(x):.3g}" for x in r.position_error)])
        if not self.position_only:
            rows.append(["rotation error", self.angle_unit,
                         *(f"{self.angle_value(x):.3g}" for x in r.rotation_error)])

        def build(cols):
            t = self._table("joint", "unit", *(f"solution {i + 1}" for i in cols), numeric_from=2)
            for row in rows:
                t.add_row(row[0], row[1], *(row[2 + i] for i in cols))
            return t

        n, start = len(r.q), 0
        tables: list[Table | Text] = []
        while start < n:
            k = n - start
            while k > 1 and self._width_of(build(range(start, start + k))) > self.console.width:
                k -= 1
            tables += [Text(""), build(range(start, start + k))] if tables else [build(range(start, start + k))]
            start += k
        return Group(*tables)

    def angle_value(self, x) -> float:
        return float(np.degrees(x)) if self.deg else float(x)

    def ik(self, solved: Solved) -> None:
        h, r, c = self.header, solved.result, self.chain
        if not solved.lines and not solved.distinct:
            t = self._table("joint", "q", "unit", "lower", "upper", numeric_from=1)
            t.columns[2].justify = "left"
            for j, (name, kind) in enumerate(zip(h.joints, h.kinds, strict=True)):
                lim = c.limits[j]
                t.add_row(name, self.value(r.q[0, j], kind), self.unit(kind), self._limit(lim.lower, kind),
                          self._limit(lim.upper, kind))
            self.print(self._title(h), "", self._target_grid(solved.targets[0]), "", t, "", self._residual(r, 0))
            self.count += 1
            return
        if solved.distinct and len(r.q) and getattr(r, "method", None) is not None and r.method[0] == "analytic":
            self._branches(solved)
            return
        if solved.distinct:
            t = self._table("solution", *(f"{n} ({self.unit(k)})" for n, k in zip(h.joints, h.kinds, strict=True)),
                            "position error (m)", *([] if self.position_only else
                                                    [f"rotation error ({self.angle_unit})"]))
            for i in range(len(r.q)):
                t.add_row(str(i + 1), *(self.value(x, k) for x, k in zip(r.q[i], h.kinds, strict=True)),
                          f"{float(r.position_error[i]):.3g}",
                          *([] if self.position_only else [f"{self.angle_value(r.rotation_error[i]):.3g}"]))
            if self._width_of(t) > self.console.width:  # too wide: a row per joint, a column per solution
                t = self._solutions_by_joint(r, h)
            self.print(self._title(h), "", self._target_grid(solved.targets[0]), "", self._distinct_caption(r), t)
            self.count += len(r.q)
            return
        bt = self._batch_table("line", "solved", *(f"{n} ({self.unit(k)})" for n, k in zip(h.joints, h.kinds,
                                                                                             strict=True)),
                              "position error (m)", *([] if self.position_only else
                                                      [f"rotation error ({self.angle_unit})"]), "iterations",
                              right=range(2, len(h.joints) + 5))
        bt.add([[str(self._label(solved, i)), "yes" if r.success[i] else "NO",
                *(self.value(x, k) for x, k in zip(r.q[i], h.kinds, strict=True)),
                f"{float(r.position_error[i]):.3g}",
                *([] if self.position_only else [f"{self.angle_value(r.rotation_error[i]):.3g}"]),
                str(int(r.iterations[i]))] for i in range(len(r.q))])
        self.count += len(r.q)

    def _branches(self, solved: Solved) -> None:
        """The closed form's solutions of one target: a row per solution, its branch and joint values (joints as
        rows, solutions as columns, where that is what fits the terminal)."""
        h, r = self.header, solved.result
        n = len(r.q)
        worst = max(float(np.max(r.position_error)), 0.0)
        worst_r = 0.0 if self.position_only else max(float(np.max(r.rotation_error)), 0.0)
        caption = (f"{n} closed-form solution{'' if n == 1 else 's'} within the limits, worst residual "
                   f"{worst:.2g} m" + ("" if self.position_only else
                                       f", {self.angle_value(worst_r):.2g} {self.angle_unit}")
                   + ("; * singular (one of a continuum" + self._free(r) + ")" if np.any(r.singular) else ""))
        cell = 3 + max(len(self.value(x, k)) for row in r.q for x, k in zip(row, h.kinds, strict=True))
        wide = 12 + 26 + cell * len(h.joints) > self.console.width
        if not wide:
            t = self._table("solution", "branch", *(f"{j} ({self.unit(k)})" for j, k in zip(h.joints, h.kinds,
                                                                                           strict=True)),
                            numeric_from=2)
            for i in range(n):
                t.add_row(f"{i + 1}{' *' if r.singular[i] else ''}", str(r.branch[i]),
                          *(self.value(x, k) for x, k in zip(r.q[i], h.kinds, strict=True)))
            self.print(self._title(h), "", self._target_grid(solved.targets[0]), "", caption, t)
        else:
            legend = self._table("solution", "branch")
            for i in range(n):
                legend.add_row(f"{i + 1}{' *' if r.singular[i] else ''}", str(r.branch[i]))
            blocks = []
            label = max(len(f"{j} ({self.unit(k)})") for j, k in zip(h.joints, h.kinds, strict=True))
            per = max(1, (self.console.width - label - 2) // cell)
            for s0 in range(0, n, per):
                cols = range(s0, min(n, s0 + per))
                t = self._table("joint", *(str(i + 1) for i in cols), numeric_from=1)
                for j, (name, kind) in enumerate(zip(h.joints, h.kinds, strict=True)):
                    t.add_row(f"{name} ({self.unit(kind)})", *(self.value(r.q[i, j], kind) for i in cols))
                blocks += [t, ""]
            self.print(self._title(h), "", self._target_grid(solved.targets[0]), "", caption, legend, "",
                       "Joint values, one column per solution", *blocks)
        self.count += n

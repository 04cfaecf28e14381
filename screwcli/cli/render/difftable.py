"""``screw diff`` tables: a verdict line, one row per difference (values folded to fit), the pose comparison."""

from __future__ import annotations

import math

from ..results import Compared
from .diff_data import skipped
from .table import TableRenderer


def _numbers(x) -> list[float]:
    items = x if isinstance(x, (list, tuple)) else [x]
    return [float(v) for v in items if isinstance(v, float)]


class DiffTable(TableRenderer):
    def _number(self, x: float, digits: int) -> str:
        if math.isinf(x) or math.isnan(x):
            return self.num(x)
        s = f"{x:.{digits}f}"
        return s[1:] if s.startswith("-") and float(s) == 0.0 else s

    def _pair(self, a, b) -> tuple[str, str]:
        """``a`` and ``b`` as text: numbers with ``precision`` digits after the point, more where needed to show
        their difference."""
        def text(x, digits):
            if x is None:
                return "-"
            if isinstance(x, (list, tuple)):
                return " ".join(text(v, digits) for v in x)
            if isinstance(x, float):
                return self._number(x, digits)
            return str(x)

        digits = self.precision
        gaps = [abs(x - y) for x, y in zip(_numbers(a), _numbers(b), strict=False) if x != y and math.isfinite(x - y)]
        if gaps:  # enough digits that the smallest difference shows (0.13585 and 0.1358501 are not 0.1358, 0.1359)
            digits = max(digits, min(17, math.ceil(-math.log10(min(gaps))) + 1))
        return text(a, digits), text(b, digits)

    def diff(self, compared: Compared) -> None:
        r = compared.report
        n = len(r.differences)
        verdict = "same kinematics" if r.same else f"{n} difference{'' if n == 1 else 's'}"
        lines: list = [f"{r.a} vs {r.b}: {verdict} (tolerance {r.tol:g})"]
        if n:
            # never fold inside a name: a joint name whole (shortened with … only if it alone cannot fit), values
            # wrapped between their words, a word wider than its column shortened with …
            t = self._table("joint", "what", "A", "B", numeric_from=4)
            t.columns[0].overflow = "ellipsis"
            for c in t.columns[2:]:
                c.no_wrap = False
                c.overflow = "ellipsis"
            for d in r.differences:
                what = d.kind if d.kind in ("added", "removed", "renamed") else d.field
                if d.kind == "pose":
                    what = f"tip {d.field}"
                a, b = self._pair(d.a, d.b)
                t.add_row(d.joint or "-", what, a, b)
            self.print(*lines, "")
            self.console.print(t)  # folded to the console's width: names and values may be long
            lines = []
        p = r.pose
        lines.append("")
        if p is None:
            lines.append(f"Tip pose not compared: {skipped(r)}")
        else:
            lines += [
                f"Tip pose, {p.base} -> {p.tip}, {len(p.joints)} variable{'' if len(p.joints) == 1 else 's'}, "
                f"{p.samples} sample{'' if p.samples == 1 else 's'} (seed {p.seed}):",
                f"  largest position difference  {self.sig(p.max_position_error)} m",
                f"  largest rotation difference  {self.sig(p.max_rotation_error)} rad",
            ]
        self.print(*lines)

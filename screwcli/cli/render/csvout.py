"""CSV: a header row, then one row per configuration; full precision, radians and metres, empty for none.

Cells are quoted as Python's csv module does (a comma, quote or line break inside), and a bare carriage return
too (which csv leaves unquoted when the line ends in ``\\n``). A cell that a spreadsheet would take for a
formula, one starting with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return, is written with a leading
apostrophe (``'=1+2``), unless it is a number or numbers separated by spaces (``-0.5``, ``-inf``, ``-1 0 0``),
which stay as they are: a number is not a formula, and every number screw writes stays one (docs/safety.md).
"""

from __future__ import annotations

import math

from ...constants import JACOBIAN_ROWS as ROWS
from .base import Renderer
from .scan_data import csv_rows


def cell(x) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return repr(x) if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")
    return str(x)


FORMULA = ("=", "+", "-", "@", "\t", "\r")


def _number(word: str) -> bool:
    if not word.isascii() or "_" in word:
        return False
    try:
        float(word)
    except ValueError:
        return False
    return True


def guard(text: str) -> str:
    """``text`` as a cell no spreadsheet takes for a formula: a leading apostrophe where it would (see above).

    >>> guard("=1+2"), guard("-0.5"), guard("-1 0 0"), guard("-x"), guard("x=1")
    ("'=1+2", '-0.5', '-1 0 0', "'-x", 'x=1')
    """
    if text.startswith(FORMULA) and not all(_number(w) for w in text.split(" ")):
        return "'" + text
    return text


def _field(text: str) -> str:
    if any(c in text for c in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def line(cells) -> str:
    """One CSV line (with its newline) of string cells, each guarded and quoted as above."""
    fields = [_field(guard(str(c))) for c in cells]
    return (",".join(fields) if fields != [""] else '""') + "\n"


class CsvRenderer(Renderer):
    def __init__(self, out=None, **kw):
        super().__init__(out, **kw)
        self._header_done = False
        self._heading = ""

    def state(self):
        return self._header_done or None

    def resume(self, state) -> None:
        self._header_done = bool(state)

    def heading(self) -> str:
        return self._heading

    def _write(self, header, rows) -> None:
        if not self._header_done:
            self._heading = line(header)
            self.out.write(self._heading)
            self._header_done = True
        for row in rows:
            self.out.write(line([cell(x) for x in row]))

    def robots(self, result) -> None:
        self._write(
            ["name", "joints", "tip", "source", "description", "path"],
            [[r.name, r.joints, r.tip, r.source, r.description, r.path] for r in result.robots],
        )

    def info(self, result) -> None:
        c = result.chain
        header = ["joint", "kind", "variable", "multiplier", "offset", "axis_x", "axis_y", "axis_z", "point_x",
                  "point_y", "point_z", *(f"xi_{r}" for r in ROWS), "pitch", "lower", "upper", "reversed"]
        rows = []
        for i, j in enumerate(c.joints):
            lim = c.limits[j.variable]
            rows.append([j.name, j.kind, c.joint_names[j.variable], j.multiplier, j.offset, *j.axis, *j.point,
                         *c.twists[i].tolist(), float(result.pitch[i]), lim.lower, lim.upper, j.reversed])
        self._write(header, rows)

    def tree(self, result) -> None:
        self._write(["tip", "joints"], [[link, n] for link, n in result.candidates])

    def check(self, result) -> None:
        self._write(
            ["level", "code", "joint", "link", "message", "file"],
            [[f.level, f.code, f.joint, f.link, f.message, result.report.source] for f in result.report.findings],
        )

    @staticmethod
    def _q(batch, i) -> list[float]:
        return batch.q[i].tolist()

    def fk(self, result) -> None:
        b = result.batch
        header = [*b.header.joints, "x", "y", "z", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw", "zyz_a", "zyz_b",
                  "zyz_c"]
        self._write(header, (
            self._q(b, i) + result.pose[i, :3, 3].tolist() + result.quaternion_wxyz[i].tolist()
            + result.rpy[i].tolist() + result.zyz[i].tolist()
            for i in range(b.size)
        ))

    def jacobian(self, result) -> None:
        b = result.batch
        header = [*b.header.joints, *(f"{r}:{j}" for r in ROWS for j in b.header.joints)]
        self._write(header, (self._q(b, i) + result.jacobian[i].reshape(-1).tolist() for i in range(b.size)))

    def singular(self, result) -> None:
        b = result.batch
        k = result.report.singular_values.shape[-1]
        header = [*b.header.joints, "singular", "rank", "full_rank", *(f"sigma_{i + 1}" for i in range(k)),
                  "sigma_min", "inverse_condition", "yoshikawa", "cases", "verdict", "near_singular", "measure",
                  "measure_value", "threshold"]
        rows = []
        for i in range(b.size):
            r = result.report.item(i)
            cases = "; ".join(f"{c.case}: {' '.join(c.joints)}" for c in r.cases)
            rows.append(self._q(b, i) + [bool(r.singular), int(r.rank), int(r.full_rank), *r.singular_values.tolist(),
                                         float(r.sigma_min), float(r.inverse_condition), float(r.yoshikawa), cases,
                                         result.verdict(i), bool(result.near[i]), str(result.measure),
                                         float(result.value[i]), result.limit])
        self._write(header, rows)

    def scan(self, result) -> None:
        self._write(*csv_rows(result.report, result.how))

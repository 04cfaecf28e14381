"""CSV: a header row, then one row per configuration; full precision, radians and metres, empty for none."""

from __future__ import annotations

import csv
import math

from ...constants import JACOBIAN_ROWS as ROWS
from . import Renderer
from .scan import csv_rows


def cell(x) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        return repr(x) if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")
    return str(x)


class CsvRenderer(Renderer):
    def __init__(self, out=None, **kw):
        super().__init__(out, **kw)
        self._header_done = False

    def _write(self, header, rows) -> None:
        w = csv.writer(self.out, lineterminator="\n")
        if not self._header_done:
            w.writerow(header)
            self._header_done = True
        w.writerows([cell(x) for x in row] for row in rows)

    def robots(self, result) -> None:
        self._write(
            ["name", "joints", "tip", "source", "description", "path"],
            [[r.name, r.joints, r.tip, r.source, r.description, r.path] for r in result.robots],
        )

    def info(self, result) -> None:
        c = result.chain
        header = ["joint", "kind", "variable", "multiplier", "offset", "axis_x", "axis_y", "axis_z", "point_x",
                  "point_y", "point_z", *(f"xi_{r}" for r in ROWS), "pitch", "lower", "upper"]
        rows = []
        for i, j in enumerate(c.joints):
            lim = c.limits[j.variable]
            rows.append([j.name, j.kind, c.joint_names[j.variable], j.multiplier, j.offset, *j.axis, *j.point,
                         *c.twists[i].tolist(), float(result.pitch[i]), lim.lower, lim.upper])
        self._write(header, rows)

    def tree(self, result) -> None:
        self._write(["tip", "joints"], [[link, n] for link, n in result.candidates])

    def check(self, result) -> None:
        self._write(
            ["level", "code", "joint", "link", "message"],
            [[f.level, f.code, f.joint, f.link, f.message] for f in result.report.findings],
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

"""``screw diff`` output: a :class:`screwcli.DiffReport` as a table, one JSON object, or CSV.

JSON keys (the README's): ``a``, ``b`` (the two sources), ``same`` (bool), ``tol``, ``differences`` (a list of
``{kind, joint, field, a, b}``), ``pose`` (``{base, tip, joints, samples, seed, max_position_error,
max_rotation_error, worst_position_q, worst_rotation_q}``, or null) and ``pose_skipped`` (why there is no pose
comparison, or null). CSV has one row per difference: ``kind, joint, field, a, b`` (lists as numbers separated by
spaces).
"""

from __future__ import annotations

from ..messages import flag_words
from ..results import Compared
from .csvout import CsvRenderer, cell
from .jsonout import JsonRenderer


def skipped(report) -> str | None:
    """Why the poses were not compared, in the CLI's words (``--tip LINK``, not ``tip=LINK``)."""
    return None if report.pose_skipped is None else flag_words(report.pose_skipped)


def to_json(report) -> dict:
    p = report.pose
    pose = None if p is None else {
        "base": p.base, "tip": p.tip, "joints": list(p.joints), "samples": p.samples, "seed": p.seed,
        "max_position_error": p.max_position_error, "max_rotation_error": p.max_rotation_error,
        "worst_position_q": p.worst_position_q, "worst_rotation_q": p.worst_rotation_q,
    }
    return {
        "a": report.a, "b": report.b, "same": report.same, "tol": report.tol,
        "differences": [d._asdict() for d in report.differences], "pose": pose, "pose_skipped": skipped(report),
    }


def _text(x) -> str:
    if isinstance(x, (list, tuple)):
        return " ".join(cell(v) for v in x)
    return cell(x)


class DiffJson(JsonRenderer):
    def diff(self, compared: Compared) -> None:
        self._emit([to_json(compared.report)])


class DiffCsv(CsvRenderer):
    def diff(self, compared: Compared) -> None:
        self._write(["kind", "joint", "field", "a", "b"],
                    [[d.kind, d.joint, d.field, _text(d.a), _text(d.b)] for d in compared.report.differences])

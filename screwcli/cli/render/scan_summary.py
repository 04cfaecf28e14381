"""``screw scan ROBOT... --summary``: one row per robot (how often singular and near-singular, the chosen measure's
percentiles), as a table, one JSON object per line, or CSV (full precision in JSON and CSV).
"""

from __future__ import annotations

import math
import os

from .csvout import cell, line
from .jsonout import dumps

PERCENTILES = (1, 5, 50, 95)  # of the chosen measure, in the table (JSON and CSV have all of the report's)


def row(r, source: str) -> dict:
    """The summary of one :class:`screwcli.ScanReport` of ROBOT ``source``: JSON keys in print order."""
    d = r.distributions[str(r.measure)]
    return {
        "source": source, "robot": r.robot, "base": r.base, "tip": r.tip, "samples": r.samples, "seed": r.seed,
        "measure": str(r.measure), "threshold": r.threshold,
        "singular": {"count": r.singular, "fraction": r.fraction(r.singular)},
        "near_singular": {"count": r.near_singular, "fraction": r.fraction(r.near_singular)},
        "min": d.min, "mean": d.mean, "max": d.max,
        "percentiles": {f"p{p}": x for p, x in d.percentiles.items()},
        "percentiles_from": {"samples": r.subsample, "exact": r.exact_percentiles},
    }


def write(reports, sources, fmt: str, out, precision: int = 4) -> None:
    """The rows of ``reports``, one per ROBOT argument of ``sources`` (as typed: URDF variants may share a name)."""
    rows = [row(r, s) for r, s in zip(reports, sources, strict=True)]
    if fmt == "json":
        out.write("".join(dumps(x) + "\n" for x in rows))
    elif fmt == "csv":
        keys = [k for k in rows[0] if k not in ("singular", "near_singular", "percentiles", "percentiles_from")]
        pct = list(rows[0]["percentiles"])
        head = [*keys[:8], "singular", "singular_fraction", "near_singular", "near_singular_fraction", *keys[8:],
                *pct, "percentiles_exact"]
        out.write(line(head))
        for x in rows:
            out.write(line([cell(v) for v in (
                *(x[k] for k in keys[:8]), x["singular"]["count"], x["singular"]["fraction"],
                x["near_singular"]["count"], x["near_singular"]["fraction"], *(x[k] for k in keys[8:]),
                *x["percentiles"].values(), x["percentiles_from"]["exact"])]))
    else:
        _table(reports, sources, out, precision)


def _table(reports, sources, out, precision: int) -> None:
    from rich import box
    from rich.console import Console
    from rich.table import Table

    plain = bool(os.environ.get("NO_COLOR"))
    console = Console(file=out, highlight=False, soft_wrap=False, color_system=None if plain else "auto")
    first = reports[0]

    def num(x) -> str:
        return "0" if x == 0 else f"{x:.{max(1, precision)}g}" if math.isfinite(x) else str(x)

    t = Table(box=box.SIMPLE_HEAD, pad_edge=False, show_edge=False)
    t.add_column("ROBOT", no_wrap=False, overflow="fold")
    for name in ("singular", "near", *(f"p{p}" for p in PERCENTILES)):
        t.add_column(name, justify="right", no_wrap=True)
    for r, source in zip(reports, sources, strict=True):
        d = r.distributions[str(r.measure)]
        t.add_row(source, f"{r.fraction(r.singular):.4f}", f"{r.fraction(r.near_singular):.4f}",
                  *(num(d.percentiles[p]) for p in PERCENTILES))
    exact = all(r.exact_percentiles for r in reports)
    console.print(f"{len(reports)} robots, {first.samples:,} samples each (seed {first.seed}); singular: rank < "
                  f"min(6, n); near: {first.measure} < {first.threshold:g}; percentiles of {first.measure}"
                  + ("" if exact else f" from {first.subsample:,} samples"), soft_wrap=True)
    console.print(t)

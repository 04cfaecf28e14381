"""``screw scan`` output, used by the renderers of :mod:`screwcli.cli.render`: the JSON object, the CSV rows
of the worst configurations (the tables are in :mod:`screwcli.cli.render.scan_table`, which imports rich).

Each takes a :class:`screwcli.ScanReport` and an :class:`Invocation` (how the robot was named on the
command line, so the worst configurations print as ``screw singular`` commands that reproduce them). JSON and
CSV numbers carry full double precision and are never nan or inf; ``q`` is in radians and metres.
"""

from __future__ import annotations

from ..results import Invocation


def _count(n: int, total: int) -> dict:
    return {"count": int(n), "fraction": n / total}


def to_json(report, how: Invocation) -> dict:
    """The JSON object of ``screw scan --json`` (keys in the README)."""
    r = report
    p = r.plan
    worst = []
    for w in r.worst:
        worst.append({
            "sample": w.sample, "q": w.q, "value": w.value, **w.report.to_dict(), "tol": float(w.report.tol),
            "command": how.command(w.q),
        })
    return {
        "robot": r.robot, "base": r.base, "tip": r.tip, "joints": list(r.joints),
        "varied": list(r.varied),
        "ranges": {r.joints[i]: [float(lo), float(hi)] for i, lo, hi in zip(p.varied, p.lower, p.upper, strict=True)},
        "fixed": {name: float(p.fixed[i]) for i, name in enumerate(r.joints) if i not in p.varied},
        "samples": r.samples, "seed": r.seed, "batch": r.batch, "frame": "hybrid",
        "tol": r.tol, "measure": str(r.measure), "threshold": r.threshold, "full_rank": r.full_rank,
        "singular": _count(r.singular, r.samples),
        "near_singular": _count(r.near_singular, r.samples),
        "singular_without_case": _count(r.singular_without_case, r.samples),
        "measures": {
            label: {"min": d.min, "max": d.max, "mean": d.mean,
                    "percentiles": {f"p{k}": v for k, v in d.percentiles.items()}}
            for label, d in r.distributions.items()
        },
        "percentiles_from": {"samples": r.subsample, "exact": r.exact_percentiles},
        "histogram": {"measure": str(r.measure), "edges": r.histogram.edges, "counts": r.histogram.counts},
        "case_counts": dict(r.case_counts),
        "cases": [{"case": c.case, "joints": list(c.joints), **_count(c.count, r.samples)} for c in r.cases],
        "worst": worst,
    }


def csv_rows(report, how: Invocation) -> tuple[list[str], list[list]]:
    """The header and rows of ``screw scan --csv``: one row per worst configuration, lowest measure first."""
    header = ["sample", *report.joints, str(report.measure), "singular", "rank", "full_rank", "sigma_min",
              "inverse_condition", "yoshikawa", "cases", "command"]
    rows = []
    for w in report.worst:
        rep = w.report
        cases = "; ".join(f"{c.case}: {' '.join(c.joints)}" for c in rep.cases)
        rows.append([w.sample, *(float(x) for x in w.q), float(w.value), bool(rep.singular), int(rep.rank),
                     int(rep.full_rank), float(rep.sigma_min), float(rep.inverse_condition), float(rep.yoshikawa),
                     cases, how.command(w.q)])
    return header, rows

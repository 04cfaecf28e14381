"""``screw scan`` output, used by the renderers of :mod:`screwcli.cli.render`: the JSON object, the CSV rows
of the worst configurations (the tables are in :mod:`screwcli.cli.render.scan_table`, which imports rich).

Each takes a :class:`screwcli.scan.ScanReport` and an :class:`Invocation` (how the robot was named on the
command line, so the worst configurations print as ``screw singular`` commands that reproduce them). JSON and
CSV numbers carry full double precision and are never nan or inf; ``q`` is in radians and metres.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass


def shell_word(text: str) -> str:
    """``text`` as one shell word on one line: ``shlex.quote`` where every character is printable, else
    ANSI-C quoting (``$'...'``, bash, zsh and ksh; POSIX sh since 2024) with each unprintable character escaped,
    so no line break, terminal escape or quote in a name can end the word or the line.

    >>> print(shell_word("panda"), shell_word("a b"), shell_word("it's"), shell_word("a\\nb"))
    panda 'a b' 'it'"'"'s' $'a\\nb'
    """
    text = str(text)
    if text.isprintable():
        return shlex.quote(text)
    out = []
    for c in text:
        o = ord(c)
        if c in "\\'":
            out.append("\\" + c)
        elif c == "\n":
            out.append("\\n")
        elif c == "\t":
            out.append("\\t")
        elif 0xDC80 <= o <= 0xDCFF:  # a byte of a file name that is not UTF-8 (os.fsdecode's surrogateescape)
            out.append(f"\\x{o - 0xDC00:02x}")
        elif c.isprintable():
            out.append(c)
        elif o < 0x80:
            out.append(f"\\x{o:02x}")
        else:
            out.append(f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}")
    return "$'" + "".join(out) + "'"


@dataclass(frozen=True)
class Invocation:
    """The parts of the command line that a reproducing ``screw singular`` needs."""

    robot: str
    base: str | None = None
    tip: str | None = None
    tol: float | None = None

    def command(self, q) -> str:
        """``screw singular ROBOT q1 ... qn`` (full precision; ``repr`` round-trips) with the chain's options."""
        return " ".join(self.words(q))

    def command_lines(self, q, width: int) -> list[str]:
        """:meth:`command` folded between words into lines of at most ``width`` characters (where no word is
        longer), each but the last ending in a shell line continuation, so it still pastes as one command."""
        lines, line = [], ""
        for w in self.words(q):
            if line and len(line) + 1 + len(w) + 2 > width:
                lines.append(line + " \\")
                line = "    " + w
            else:
                line = f"{line} {w}" if line else w
        return [*lines, line]

    def words(self, q) -> list[str]:
        """The shell words of :meth:`command`, each quoted."""
        words = ["screw", "singular", shell_word(self.robot), *(repr(float(x)) for x in q)]
        if self.base is not None:
            words += ["--base", shell_word(self.base)]
        if self.tip is not None:
            words += ["--tip", shell_word(self.tip)]
        if self.tol is not None:
            words += ["--tol", repr(float(self.tol))]
        return words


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

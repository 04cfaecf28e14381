"""``screw scan`` for people: rich tables of the counts and measures, a histogram, the worst configurations."""

from __future__ import annotations

import math

from rich import box
from rich.table import Table
from rich.text import Text

from ..results import Invocation


# ---------------------------------------------------------------------------------------------- tables
class ScanTable:
    """Rich tables; ``digits`` significant digits for the measures (they span orders of magnitude), held
    revolute values in degrees with ``deg``."""

    BAR = 30  # characters of the longest histogram bar: the table fits 80 columns

    def __init__(self, console, digits: int = 4, deg: bool = False, kinds: tuple[str, ...] = ()):
        self.console = console
        self.digits = max(1, digits)
        self.deg = deg
        self.kinds = kinds

    def num(self, x) -> str:
        if x is None or not math.isfinite(x):
            return "-" if x is None else str(x)
        return "0" if x == 0 else f"{x:.{self.digits}g}"

    def _held(self, i: int, x: float) -> str:
        if self.deg and self.kinds and self.kinds[i] != "prismatic":
            return f"{math.degrees(x):.6g} deg"
        return f"{x:.6g}"

    def render(self, report, how: Invocation) -> None:
        r = report
        c = self.console

        def table(*columns, left: int = 1) -> Table:
            t = Table(box=box.SIMPLE_HEAD, pad_edge=False, show_edge=False)
            for i, name in enumerate(columns):
                t.add_column(name, justify="left" if i < left else "right", no_wrap=True)
            return t

        varied = "all" if len(r.varied) == len(r.joints) else ", ".join(r.varied)
        held = [f"{name} = {self._held(i, r.plan.fixed[i])}" for i, name in enumerate(r.joints)
                if i not in r.plan.varied]
        c.print(f"{r.robot}: {r.base} -> {r.tip}, {r.samples:,} samples (seed {r.seed}) in {r.seconds:.2f} s")
        c.print(f"varied: {varied}" + (f"; fixed: {', '.join(held)}" if held else ""), soft_wrap=True)
        c.print("")
        tol = "1e-9 * max(1, sigma_max)" if r.tol is None else f"{r.tol:g}"
        t = table("", "count", "fraction", "meaning", left=1)
        t.columns[3].justify = "left"
        t.columns[3].no_wrap = False
        t.add_row("singular", f"{r.singular:,}", f"{r.fraction(r.singular):.4f}",
                  f"rank < {r.full_rank}; sigma <= {tol} counts as zero")
        t.add_row("near-singular", f"{r.near_singular:,}", f"{r.fraction(r.near_singular):.4f}",
                  f"{r.measure} < {r.threshold:g}")
        t.add_row("singular, no case", f"{r.singular_without_case:,}", f"{r.fraction(r.singular_without_case):.4f}",
                  "none of the four geometric cases holds")
        c.print(t)
        c.print("")
        pcts = list(next(iter(r.distributions.values())).percentiles)
        rows = [("min", lambda d: d.min), *((f"p{p}", lambda d, p=p: d.percentiles[p]) for p in pcts),
                ("max", lambda d: d.max), ("mean", lambda d: d.mean)]
        groups: dict[str, list[str]] = {}
        for label in r.distributions:  # one table per set of rows: all six, then the measure's own
            groups.setdefault(label.partition(":")[2] or "all", []).append(label)
        for k, (rows_used, labels) in enumerate(groups.items()):
            what = "all rows" if rows_used == "all" else f"{rows_used} rows"
            t = table(f"hybrid J, {what}", *(label.partition(":")[0] for label in labels))
            for name, get in rows:
                t.add_row(name, *(self.num(get(r.distributions[label])) for label in labels))
            if k:
                c.print("")
            c.print(t)
        if r.exact_percentiles:
            c.print(f"percentiles over all {r.samples:,} samples; min, max and mean always over all")
        else:
            c.print(f"percentiles over a uniform random subsample of {r.subsample:,} of the {r.samples:,} samples; "
                    "min, max and mean over all", soft_wrap=True)
        c.print("")
        self._histogram(r, table, Text)
        c.print("")
        if r.cases:
            t = table("geometric case", "joints", "count", "fraction", left=2)
            t.columns[1].no_wrap = False
            for k in r.cases:
                t.add_row(k.case, ", ".join(k.joints), f"{k.count:,}", f"{r.fraction(k.count):.4f}")
            c.print(t)
        else:
            c.print("geometric cases: none in any sample")
        if r.worst:
            c.print("")
            c.print(f"worst {len(r.worst)} (lowest {r.measure}), to reproduce with screw singular:")
            t = table("sample", str(r.measure), "rank", "sigma_min", "cases", left=0)
            t.columns[4].justify = "left"
            t.columns[4].no_wrap = False
            for w in r.worst:
                rep = w.report
                cases = "; ".join(f"{k.case} ({', '.join(k.joints)})" for k in rep.cases) or "-"
                t.add_row(f"{w.sample:,}", self.num(w.value), f"{int(rep.rank)}/{rep.full_rank}",
                          self.num(float(rep.sigma_min)), cases)
            c.print(t)
            for w in r.worst:
                for line in how.command_lines(w.q, c.width):
                    c.print(line, soft_wrap=True, highlight=False, markup=False)

    def _histogram(self, r, table, Text) -> None:
        h = r.histogram
        total = int(h.counts.sum())
        c = self.console
        c.print(f"histogram of {r.measure} ({total:,} samples; bins below the threshold {r.threshold:g} in red)")
        t = table("bin", "", "count", "share", left=2)
        top = max(1, int(h.counts.max()))
        for i, k in enumerate(h.counts):
            lo, hi = h.edges[i], h.edges[i + 1]
            label = f"[{self.num(lo)}, {self.num(hi)}" + ("]" if lo == hi else ")")
            n = round(self.BAR * int(k) / top)
            bar = Text("█" * n if n or not k else "▏", style="red" if lo < r.threshold else "green")
            t.add_row(label, bar, f"{int(k):,}", f"{int(k) / total:.1%}")
        c.print(t)

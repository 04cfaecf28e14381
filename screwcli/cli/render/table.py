"""Tables for people, with rich: colour on a terminal, plain text when piped or with ``NO_COLOR``.

rich is imported only where it prints: a single configuration of ``fk``, ``jacobian`` or ``singular`` whose output
takes no escapes is written by :mod:`.plain` as rich would print it (the start-up of a command, #19).

A single configuration is shown in full; the rows of an ``--input`` file make one table, one row per
configuration, printed chunk by chunk as they are computed (:class:`StreamTable`). Angles and revolute
values are shown in degrees with ``--deg``; numbers have ``precision`` digits after the point (significant
digits for singular values and measures), and ``-0`` is shown as ``0``.
"""

from __future__ import annotations

import math
import os
import textwrap
from typing import TYPE_CHECKING

from ...constants import JACOBIAN_ROWS as ROWS
from .base import Renderer
from .plain import Block, lay_out, plain_width

if TYPE_CHECKING:
    from rich.console import Console
    from rich.table import Table


class StreamTable:
    """A table of many rows printed as they come (``--input``), in bounded memory, at the speed of ``str``.

    The first chunk fixes the columns' widths (at least their headers'; a later, wider cell widens only its
    row). Columns marked ``optional`` are dropped, last first, while the table is wider than the console;
    the ``wrap`` column (the last) takes the width left and folds longer text onto continuation lines.
    Colour (one style per cell, e.g. a verdict) only where the console has colour.
    """

    GAP = "  "

    def __init__(self, console, columns, *, right=(), optional=(), wrap=None, on_drop=None):
        self.console = console
        self.names = list(columns)
        self.right = set(right)
        self.optional = [g if isinstance(g, tuple) else (g,) for g in optional]  # groups, the last dropped first
        self.wrap = wrap
        self.on_drop = on_drop
        self.keep: list[int] | None = None  # the columns shown and every column's width, from the first chunk
        self.widths: list[int] | None = None
        self.heading = ""  # the header and its rule, once laid out
        self._codes: dict[str, tuple[str, str]] = {}

    def preset(self, keep, widths) -> None:
        """Take the columns another table of the same batch laid out (``--dask``): no header is printed."""
        self.keep, self.widths = list(keep), list(widths)

    def _style(self, text: str, style: str | None) -> str:
        if not style or not self.console.color_system or self.console.no_color:
            return text
        if style not in self._codes:
            from rich.text import Text

            with self.console.capture() as cap:
                self.console.print(Text("\0", style=style), end="")
            pre, _, post = cap.get().partition("\0")
            self._codes[style] = (pre, post)
        pre, post = self._codes[style]
        return f"{pre}{text}{post}"

    def _layout(self, rows) -> tuple[list[int], list[int]]:
        k = len(self.names)
        widths = [len(n) for n in self.names]
        for row in rows:
            for c in range(k):
                widths[c] = max(widths[c], len(row[c][0] if isinstance(row[c], tuple) else row[c]))
        keep = list(range(k))
        limit = self.console.width
        dropped: list[str] = []

        def total(cols):
            return sum(widths[c] for c in cols) + len(self.GAP) * (len(cols) - 1)

        for group in reversed(self.optional):
            if total(keep) <= limit:
                break
            for c in group:
                keep.remove(c)
            dropped[:0] = [self.names[c] for c in group]
        if self.wrap is not None and self.wrap in keep and total(keep) > limit:
            rest = limit - total([c for c in keep if c != self.wrap]) - len(self.GAP)
            widths[self.wrap] = max(len(self.names[self.wrap]), rest, 12)
        if dropped and self.on_drop is not None:
            self.on_drop(dropped)
        return keep, widths

    def _cell(self, c: int, text: str, w: int) -> str:
        return text.rjust(w) if c in self.right else text.ljust(w)

    def add(self, rows) -> None:
        """Print ``rows``: lists of cells, each a string or ``(string, style)``."""
        keep, widths = self.keep, self.widths
        if keep is None or widths is None:
            keep, widths = self.keep, self.widths = self._layout(rows)
            head = self.GAP.join(self._cell(c, self.names[c], widths[c]) for c in keep).rstrip()
            width = sum(widths[c] for c in keep) + len(self.GAP) * (len(keep) - 1)
            out = [self._style(head, "bold"), "─" * width]
            self.heading = "\n".join(out) + "\n"
        else:
            out = []
        wrap = self.wrap if self.wrap in keep else None
        for row in rows:
            cells = []
            extra = []
            for c in keep:
                cell = row[c]
                text, style = cell if isinstance(cell, tuple) else (cell, None)
                if c == wrap and len(text) > widths[c]:
                    parts = textwrap.wrap(text, widths[c], break_on_hyphens=False)  # a word longer is split
                    parts = parts or [""]
                    text, extra = parts[0], parts[1:]
                cells.append(self._style(self._cell(c, text, widths[c]), style))
            out.append(self.GAP.join(cells).rstrip())
            if extra:
                indent = sum(widths[c] for c in keep if c != wrap) + len(self.GAP) * (len(keep) - 1)
                out.extend(" " * indent + e for e in extra)
        f = self.console.file
        f.write("\n".join(out) + "\n")
        f.flush()


# Colour where it carries meaning (shown on a terminal only; none when piped or with NO_COLOR).
VERDICT_STYLE = {"regular": "green", "near-singular": "yellow", "singular": "bold red"}


def _label_of(row) -> str:
    """A robots row's description without the joint types the chain column shows."""
    return row.description.removesuffix(f", {row.kinds}") if row.kinds else row.description


def _without_source(message: str, source: str) -> str:
    """A finding's message without the path the header already gives (``path: ...``, ``path, line 3: ...``)."""
    if source and message.startswith(source):
        rest = message[len(source):]
        for sep in (": ", ", "):
            if rest.startswith(sep):
                return rest[len(sep):]
    return message


class TableRenderer(Renderer):
    def __init__(self, out=None, *, precision: int = 4, deg: bool = False, console: Console | None = None):
        super().__init__(out, precision=precision, deg=deg)
        self._console = console  # made on first use: a plain single configuration never imports rich
        self._given = console is not None  # a console of the caller's (tests): always printed with rich
        self._stream: StreamTable | None = None  # the one table of an --input batch, printed chunk by chunk
        self._bold_codes: tuple[str, str] | None = None
        self._blocks = 0  # single-configuration blocks printed (several tips: one each, a blank line between)
        self._several = False  # the batch table answers several tips (--csv is refused then)
        self._preset: tuple[list[int], list[int]] | None = None  # the batch table's columns, laid out elsewhere

    @property
    def console(self) -> Console:
        """The rich console the tables are printed on (made, and rich imported, on first use)."""
        if self._console is None:
            from rich.console import Console

            # NO_COLOR (no-color.org): rich drops colour by itself but keeps bold; plain means no escapes at all
            plain = bool(os.environ.get("NO_COLOR"))
            # markup and emoji off: a name is text, never rich markup ('[/]' would raise, '[link=...]' link) or an
            # emoji code (':thumbs_up:'); nothing of screw's own is written as markup
            self._console = Console(file=self._out, highlight=False, soft_wrap=False, markup=False, emoji=False,
                                    color_system=None if plain else "auto")
        return self._console

    @console.setter
    def console(self, console: Console) -> None:
        self._console = console

    def state(self):
        t = self._stream
        return None if t is None or t.keep is None else (t.keep, t.widths)

    def resume(self, state) -> None:
        self._preset = state

    def heading(self) -> str:
        return "" if self._stream is None else self._stream.heading

    # ------------------------------------------------------------------ number formatting
    def num(self, x) -> str:
        if x is None:
            return "-"
        x = float(x)
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        if math.isnan(x):
            return "nan"
        s = f"{x:.{self.precision}f}"
        return s[1:] if s.startswith("-") and float(s) == 0.0 else s

    def sig(self, x) -> str:
        """A quantity that spans decades (a singular value, a measure): ``precision`` significant digits, so
        a small non-zero value shows (``2.9e-06``, never ``0.0000``)."""
        if x is None:
            return "-"
        x = float(x)
        if not math.isfinite(x):
            return self.num(x)
        return "0" if x == 0 else f"{x:.{max(1, self.precision)}g}"

    def angle(self, x) -> str:
        """An angle given in radians, shown in the display unit."""
        return self.num(None if x is None else math.degrees(x) if self.deg else x)

    @property
    def angle_unit(self) -> str:
        return "deg" if self.deg else "rad"

    def value(self, x, kind: str) -> str:
        """A joint value (radians or metres) in the display unit of its kind."""
        return self.num(x) if kind == "prismatic" else self.angle(x)

    def unit(self, kind: str) -> str:
        return "m" if kind == "prismatic" else self.angle_unit

    def vec(self, v) -> str:
        return "  ".join(self.num(x) for x in v)

    # ------------------------------------------------------------------ building blocks
    @staticmethod
    def _table(*columns, numeric_from: int = 1) -> Table:
        from rich import box
        from rich.table import Table

        t = Table(box=box.SIMPLE_HEAD, pad_edge=False, show_edge=False)
        for i, c in enumerate(columns):
            t.add_column(c, justify="right" if i >= numeric_from else "left", no_wrap=True, min_width=len(c))
        return t

    def _text_table(self, columns, rows, numeric_from: int = 1) -> str:
        """The text that ``self.print(self._table(*columns))`` with ``rows`` prints, made with ``str`` methods.

        For the many small tables of ``--input`` (one Jacobian per line), where rich's measuring and layout
        cost 10 ms a table: box.SIMPLE_HEAD without edges, one space of padding inside, a rule under the
        header; the header bold where the console has colour. tests/test_cli_render.py compares the two.
        """
        k = len(columns)
        widths = [max([len(c)] + [len(r[i]) for r in rows]) for i, c in enumerate(columns)]

        def line(cells) -> str:
            parts = []
            for i, text in enumerate(cells):
                cell = text.rjust(widths[i]) if i >= numeric_from else text.ljust(widths[i])
                parts.append(("" if i == 0 else " ") + cell + ("" if i == k - 1 else " "))
            return " ".join(parts)

        head = line(columns)
        if self.console.color_system and not self.console.no_color:
            head = self._bold(head)
        rule = "\u2500" * (sum(widths) + 2 * (k - 1) + (k - 1))
        return "\n".join([head, rule, *(line(r) for r in rows)]) + "\n"

    def _bold(self, text: str) -> str:
        if self._bold_codes is None:
            from rich.text import Text

            with self.console.capture() as cap:
                self.console.print(Text("\0", style="bold"), end="")
            pre, _, post = cap.get().partition("\0")
            self._bold_codes = (pre, post)
        pre, post = self._bold_codes
        return f"{pre}{text}{post}"

    def _text_width(self, columns, rows) -> int:
        k = len(columns)
        return sum(max([len(c)] + [len(r[i]) for r in rows]) for i, c in enumerate(columns)) + 3 * (k - 1)

    def _write(self, *texts: str) -> None:
        """Text as it is (no markup, no wrapping), after whatever rich has printed."""
        self.console.file.write("".join(texts))

    @staticmethod
    def _grid(numbers: int) -> Table:
        """A borderless label column and ``numbers`` right-aligned number columns."""
        from rich.table import Table

        g = Table.grid(padding=(0, 2))
        g.add_column(justify="left", no_wrap=True)
        for _ in range(numbers):
            g.add_column(justify="right", no_wrap=True)
        return g

    def _matrix_rows(self, grid: Table | Block, label: str, M) -> None:
        for r, row in enumerate(M):
            grid.add_row(label if r == 0 else "", *(self.num(x) for x in row))

    def _width_of(self, t: Table) -> int:
        """The columns a no-wrap table needs, whatever the console's width."""
        return self.console.measure(t, options=self.console.options.update_width(10_000)).maximum

    def _joint_table(self, names, headers, rows):
        """One row of numbers per joint; wider than the console (long joint names), the first half of the
        columns and then the second half, in two tables."""
        def build(cols):
            t = self._table("joint", *(headers[k] for k in cols))
            for name, row in zip(names, rows, strict=True):
                t.add_row(name, *(self.num(row[k]) for k in cols))
            return t

        t = build(range(len(headers)))
        if self._width_of(t) <= self.console.width:
            return t
        from rich.console import Group
        from rich.text import Text

        half = len(headers) // 2
        return Group(build(range(half)), Text(""), build(range(half, len(headers))))

    def print(self, *things) -> None:
        """Print, never cutting a number short: a table wider than the console gets the width it needs."""
        from rich.table import Table

        for t in things:
            width = self.console.width
            if isinstance(t, Table):
                m = self.console.measure(t, options=self.console.options.update_width(10_000))
                # rich measures a no_wrap column by its longest word; only wrapping columns may shrink
                need = m.maximum if all(c.no_wrap for c in t.columns) else m.minimum
                self.console.width = max(width, need)
            try:
                self.console.print(t, crop=False)
            finally:
                self.console.width = width

    def _title(self, h) -> str:
        """The heading of a single-configuration block (after a blank line when another block came first)."""
        self._blocks += 1
        return ("\n" if self._blocks > 1 and h.several else "") + f"{h.robot}: {h.base} -> {h.tip}"

    def _q_table(self, h, q) -> Block:
        t = Block(["joint", "q", "unit"], ["left", "right", "left"])
        for name, kind, x in zip(h.joints, h.kinds, q, strict=True):
            t.add_row(name, self.value(x, kind), self.unit(kind))
        return t

    # ------------------------------------------------------------------ a single configuration, with or without rich
    def _plain_width(self) -> int | None:
        """The console's width where the output takes plain text (:func:`.plain.plain_width`), else None."""
        return None if self._given else plain_width(self._out)

    def _columns(self) -> int:
        width = self._plain_width()
        return self.console.width if width is None else width

    def _emit(self, *pieces) -> None:
        """Print ``pieces``: strings, :class:`~.plain.Block` (a table, or a grid) and tuples of them (a group,
        printed at the console's width), as :meth:`print` prints them with rich; as text where that is the
        same (:func:`.plain.lay_out`), without rich."""
        width = self._plain_width()
        text = None if width is None else lay_out(pieces, width)
        if text is not None:
            self.out.write(text)
            self.out.flush()
            return
        self.print(*(self._rich(p) for p in pieces))

    def _rich(self, piece):
        """The rich renderable of a piece of :meth:`_emit`."""
        if isinstance(piece, str):
            return piece
        if isinstance(piece, tuple):
            from rich.console import Group
            from rich.text import Text

            return Group(*(Text(p) if isinstance(p, str) else self._rich(p) for p in piece))
        from rich.text import Text

        k = len(piece.justify)
        t = self._grid(k - 1) if piece.headers is None else self._table(*piece.headers)
        for c, column in enumerate(t.columns):
            column.justify = piece.justify[c]
            column.no_wrap = c not in piece.fold
        for i, row in enumerate(piece.rows):
            t.add_row(*(Text(x, style=piece.styles[i, c]) if (i, c) in piece.styles else x for c, x in enumerate(row)))
        return t

    def _joint_block(self, names, headers, rows, width: int):
        """:meth:`_joint_table` as a Block, or a group of its two halves where one is wider than ``width``."""
        def build(cols):
            t = Block(["joint", *(headers[k] for k in cols)], ["left"] + ["right"] * len(cols))
            for name, row in zip(names, rows, strict=True):
                t.add_row(name, *(self.num(row[k]) for k in cols))
            return t

        t = build(range(len(headers)))
        if t.width() <= width:
            return t
        half = len(headers) // 2
        return (build(range(half)), "", build(range(half, len(headers))))

    def _where(self, b, i: int) -> str:
        return str(b.lines[i]) if b.lines else str(b.start + i + 1)

    def _batch_table(self, *columns, several: bool = False, **kw) -> StreamTable:
        """The batch's table; with ``several`` tips, a ``tip`` column after the first (rows: see :meth:`_tipped`)."""
        if self._stream is None:
            self._several = several
            if several:
                def shift(i):
                    return tuple(shift(x) for x in i) if isinstance(i, tuple) else i + (i >= 1)
                columns = (columns[0], "tip", *columns[1:])
                kw = {k: (shift(v) if k == "wrap" else [shift(x) for x in v]) if k in ("right", "optional", "wrap")
                      and v is not None else v for k, v in kw.items()}
            self._stream = StreamTable(self.console, columns, on_drop=self._dropped, **kw)
            if self._preset is not None:
                self._stream.preset(*self._preset)
        return self._stream

    @staticmethod
    def _tipped(h, rows):
        """Rows of a batch table, each with its tip after the line number when several tips are answered."""
        return [[row[0], h.tip, *row[1:]] for row in rows] if h.several else rows

    def _dropped(self, names) -> None:
        full = "--json always has them" if self._several else "--csv and --json always have them"
        self.say(f"note: {', '.join(names)} left out to fit {self.console.width} columns; a wider terminal "
             f"shows them, {full}")

    # ------------------------------------------------------------------ commands
    def robots(self, result) -> None:
        from rich.text import Text

        wide = self.console.width >= 120  # the source column only where it fits
        cols = ["name", "chain", "tip", *(["source"] if wide else []), "about"]
        t = self._table(*cols, numeric_from=len(cols))
        t.columns[-1].no_wrap = False
        t.columns[2].no_wrap = False
        t.columns[2].overflow = "fold"
        t.columns[2].max_width = None if wide else 22  # a few tips are 27 characters: fold them at 80 columns
        for r in result.robots:
            works = r.loads and r.joints is not None
            chain = f"{r.joints} {r.kinds}".strip() if works else "-"
            about = _label_of(r) if works else Text(r.description, style="yellow")
            t.add_row(r.name, chain, r.tip or "-", *([r.source] if wide else []), about)
        self.print(t)

    def info(self, result) -> None:
        c = result.chain
        moving = f", {len(c.joints)} moving joints" if len(c.joints) != c.n else ""
        source = f" ({c.source})" if c.source != c.robot else ""
        title = f"{c.robot}{source}: {c.base} -> {c.tip}, {c.n} variable{'' if c.n == 1 else 's'}{moving}"
        mimic = any(j.mimic for j in c.joints)
        climbs = any(j.reversed for j in c.joints)  # the base is not an ancestor of the tip (docs/trees.md)

        def joints_table(pitch: bool):
            cols = ["joint", "type", *(["reversed"] if climbs else []), *(["follows"] if mimic else []),
                    *(["pitch"] if pitch else []), "lower", "upper", "unit"]
            t = self._table(*cols, numeric_from=len(cols) - (4 if pitch else 3))
            t.columns[-1].justify = "left"
            for i, j in enumerate(c.joints):
                lim = c.limits[j.variable]
                follows = []
                if mimic:
                    master = c.joint_names[j.variable]
                    follows = [f"{self.num(j.multiplier)} {master} + {self.value(j.offset, j.kind)}" if j.mimic
                               else "-"]
                lower, upper = ("-", "-") if j.mimic else (self.value(lim.lower, j.kind),
                                                           self.value(lim.upper, j.kind))
                way = [("yes" if j.reversed else "-")] if climbs else []
                t.add_row(j.name, j.kind, *way, *follows, *([self.num(result.pitch[i])] if pitch else []), lower,
                          upper, self.unit(j.kind))
            return t

        t = joints_table(pitch=True)
        zero_pitch = bool(len(c.joints)) and all(float(x) == 0.0 for x in result.pitch)
        if zero_pitch and self._width_of(t) > self.console.width:  # too wide: every pitch is 0, said in a word
            t = joints_table(pitch=False)
        else:
            zero_pitch = False
        names = [j.name for j in c.joints]
        a = self._joint_table(names, ("axis x", "axis y", "axis z", "point x", "point y", "point z"),
                              [(*j.axis, *j.point) for j in c.joints])
        x = self._joint_table(names, ROWS, c.twists)
        g = self._grid(4)
        self._matrix_rows(g, "g_st(0)", c.home)
        family = result.ik_family or result.ik_family_reason
        self.print(
            title, *([f"IK: {family}"] if family else []), "",
            ("Joints (limits are the URDF's; every joint's screw has pitch 0)" if zero_pitch else
             "Joints (limits are the URDF's; pitch of each joint's screw)") + (
                "; reversed: climbed from child to parent, its twist negated" if climbs else ""), t, "",
            "Axes at home, base coordinates: omega (v for prismatic) through the point q", a, "",
            "Unit twists xi = (v, omega) = (-omega x q, omega), or (v, 0) for prismatic", x, "",
            g, "",
            self._tree(c),
        )

    def tree(self, result) -> None:
        n = len(result.candidates)
        t = self._table("tip", "joints", numeric_from=1)
        for link, joints in result.candidates:
            t.add_row(link, str(joints))
        source = f" ({result.source})" if result.source != result.robot else ""
        self.print(
            f"{result.robot}{source}: {n} possible tips below {result.base}; choose one with --tip LINK", "",
            "Candidate tips, best first (joints from the base)", t, "",
            self._tree(result, marked={x for x, _ in result.candidates}, title="Link tree (* a candidate tip)"),
        )

    def _tree(self, c, marked=None, title="Link tree (* on the chain)"):
        on_chain = set(c.links) if marked is None else marked
        kids: dict[str, list] = {}
        for tj in c.tree:
            kids.setdefault(tj.parent, []).append(tj)
        mark = {True: " *", False: ""}
        from rich.tree import Tree

        root = Tree(f"{c.root}{mark[c.root in on_chain]}", guide_style="dim")
        stack = [(root, c.root)]
        while stack:
            node, link = stack.pop()
            for tj in kids.get(link, []):
                child = node.add(f"{tj.child}{mark[tj.child in on_chain]}  ({tj.name}, {tj.kind})")
                stack.append((child, tj.child))
        holder = Tree(title, guide_style="dim", hide_root=False)
        holder.children.append(root)
        return holder

    def check(self, result) -> None:
        r = result.report
        ne, nw = len(r.errors), len(r.warnings)
        verdict = "FAILED" if result.failed else "OK"
        tail = f": {verdict}, {ne} error{'' if ne == 1 else 's'}, {nw} warning{'' if nw == 1 else 's'}"
        # the path once, in the header, shortened from the left to fit (the file name is the end of it)
        room = max(self.console.width - len(tail), 12)
        source = str(r.source)
        shown = source if len(source) <= room else "…" + source[-(room - 1):]
        self._write(shown, tail, "\n")
        if r.findings:
            t = self._table("level", "code", "where", "message", numeric_from=4)
            t.columns[3].no_wrap = False
            for f in r.findings:
                where = f"joint {f.joint}" if f.joint else f"link {f.link}" if f.link else "-"
                t.add_row(f.level, f.code, where, _without_source(f.message, source))
            self.print("", t)
        if r.chains_checked:
            self.print("", "chains checked: " + ", ".join(f"{base} -> {tip}" for base, tip in r.chains_checked))

    def fk(self, result) -> None:
        b = result.batch
        h = b.header
        a = self.angle_unit
        if b.single:
            g = Block(None, ["left"] + ["right"] * 4)
            self._matrix_rows(g, "g_st(q)", result.pose[0])
            g.add_row("position (m)", *(self.num(x) for x in result.pose[0, :3, 3]))
            g.add_row("quaternion (w, x, y, z)", *(self.num(x) for x in result.quaternion_wxyz[0]))
            g.add_row(f"roll, pitch, yaw ({a})", *(self.angle(x) for x in result.rpy[0]))
            g.add_row(f"ZYZ Euler ({a})", *(self.angle(x) for x in result.zyz[0]))
            self._emit(self._title(h), "", self._q_table(h, b.q[0]), "", g)
            return
        self._fk_table(h).add(self._fk_rows(result))

    def _fk_table(self, h) -> StreamTable:
        a = self.angle_unit
        return self._batch_table("line", "x", "y", "z", "qw", "qx", "qy", "qz", f"roll ({a})", f"pitch ({a})",
                                 f"yaw ({a})", right=range(1, 11), optional=[(8, 9, 10)], several=h.several)

    def _fk_rows(self, result) -> list:
        b = result.batch
        num, angle = self.num, self.angle
        p, w, rpy = result.pose[:, :3, 3].tolist(), result.quaternion_wxyz.tolist(), result.rpy.tolist()
        return self._tipped(b.header, [[self._where(b, i), *map(num, p[i]), *map(num, w[i]), *map(angle, rpy[i])]
                                       for i in range(b.size)])

    def render_tips(self, results) -> None:
        """Several tips at the same configurations: a block per tip for one configuration; for a batch,
        configuration by configuration, a row (a Jacobian) per tip, the rows' ``tip`` column saying which."""
        first = results[0]
        if first.batch.single:
            super().render_tips(results)
        elif first.command == "jacobian":
            for i in range(first.batch.size):
                for r in results:
                    self._jacobian_rows(r, (i,))
        else:
            table = getattr(self, f"_{first.command}_table")(first.batch.header)
            per_tip = [getattr(self, f"_{r.command}_rows")(r) for r in results]
            table.add([row for rows in zip(*per_tip, strict=True) for row in rows])

    def jacobian(self, result) -> None:
        if not result.batch.single:
            self._jacobian_rows(result)
            return
        for i in range(result.batch.size):
            self._jacobian_block(result, i)

    def _jacobian_block(self, result, i: int) -> None:
        """One configuration given on the command line: the chain, its q, the Jacobian."""
        b = result.batch
        h = b.header
        J = result.jacobian[i]
        table = Block(["", *h.joints], ["left"] + ["right"] * len(h.joints))
        for r, name in enumerate(ROWS):
            table.add_row(name, *(self.num(x) for x in J[r]))
        caption = f"{result.frame} Jacobian, one column per joint rate (per rad or m)"
        width = self._columns()
        t: Block | tuple = table
        if table.width() > width:  # too wide for the terminal: one row per joint instead
            t = self._joint_block(h.joints, ROWS, J.T, width)  # long joint names: the v rows, then the omega rows
            caption = f"{result.frame} Jacobian, transposed to fit: one row per joint rate (per rad or m)"
        self._emit(self._title(h), "", self._q_table(h, b.q[i]), "", caption, t)

    def _jacobian_rows(self, result, indices=None) -> None:
        """``--input``: one Jacobian table per line as text (:meth:`_text_table`), as rich would print them;
        ``indices``, the configurations of the chunk to print (default all); the caption names the tip when
        several tips are answered."""
        b = result.batch
        joints = list(b.header.joints)
        width = self.console.width
        tip = f", {b.header.tip}" if b.header.several else ""
        for i in range(b.size) if indices is None else indices:
            where = f"line {self._where(b, i)}{tip}: "
            J = result.jacobian[i]
            cells = [[self.num(x) for x in row] for row in J]
            rows = [[name, *cells[r]] for r, name in enumerate(ROWS)]
            caption = f"{where}{result.frame} Jacobian, one column per joint rate (per rad or m)"
            if self._text_width(["", *joints], rows) <= width:
                text = self._text_table(["", *joints], rows)
            else:  # too wide: one row per joint, and in two halves if that is still too wide (as _joint_table)
                caption = f"{where}{result.frame} Jacobian, transposed to fit: one row per joint rate (per rad or m)"
                per_joint = [[name, *(cells[r][j] for r in range(6))] for j, name in enumerate(joints)]
                text = self._text_table(["joint", *ROWS], per_joint)
                if self._text_width(["joint", *ROWS], per_joint) > width:
                    text = (self._text_table(["joint", *ROWS[:3]], [r[:4] for r in per_joint]) + "\n"
                            + self._text_table(["joint", *ROWS[3:]], [r[:1] + r[4:] for r in per_joint]))
            if len(caption) <= width:
                self._write(caption, "\n", text, "\n")
            else:
                self.print(caption)
                self._write(text, "\n")

    def singular(self, result) -> None:
        b = result.batch
        h = b.header
        m = result.measure
        if b.single:
            r = result.report.item(0)
            verdict = result.verdict(0)
            near = bool(result.near[0])
            if verdict == "singular":
                text = f"singular: rank {r.rank} of {r.full_rank}"
            else:
                text = f"{verdict}: full rank {r.full_rank}" + (", close to singular" if near and verdict == "regular"
                                                                  else "")
            # the measure and the rule, never a formula that reads as the rule ("x = 0.09 >= 0.001")
            test = f"{m} {self.sig(result.value[0])} (near-singular below {result.limit:g})"
            # many singular values, a long test: fold between words, never cut one
            g = Block(None, ["left", "left"], fold=frozenset({1}))
            g.add_row("verdict", text, style={1: VERDICT_STYLE[verdict if verdict == "singular" or not near
                                                               else "near-singular"]})
            g.add_row("singular values", "  ".join(self.sig(x) for x in r.singular_values))
            g.add_row("sigma_min", self.sig(r.sigma_min))
            g.add_row("inverse condition", self.sig(r.inverse_condition))
            g.add_row("yoshikawa", self.sig(r.yoshikawa))
            g.add_row("threshold", test)
            g.add_row("rank tolerance", f"{float(r.tol):.3g}")
            self._emit(self._title(h), "", self._q_table(h, b.q[0]), "", g)
            if r.cases:
                t = Block(["case", "joints"], ["left", "left"], fold=frozenset({1}))
                for c in r.cases:
                    t.add_row(c.case, ", ".join(c.joints))
                self._emit("", t)
            return
        self._singular_table(h).add(self._singular_rows(result))

    def _singular_table(self, h) -> StreamTable:
        return self._batch_table("line", "verdict", "rank", "sigma_min", "inv. cond.", "yoshikawa", "cases",
                                 right=(2, 3, 4, 5), wrap=6, several=h.several)

    def _singular_rows(self, result) -> list:
        b = result.batch
        h = b.header
        rep = result.report
        rows = []
        for i in range(b.size):
            verdict = result.verdict(i)
            near = bool(result.near[i])
            shown = "regular (close)" if verdict == "regular" and near else verdict
            cases = "; ".join(f"{c.case} ({', '.join(c.joints)})" for c in rep.cases[i])
            style = VERDICT_STYLE["near-singular" if near and verdict != "singular" else verdict]
            rows.append([self._where(b, i), (shown, style), f"{int(rep.rank[i])}/{rep.full_rank}",
                         self.sig(rep.sigma_min[i]), self.sig(rep.inverse_condition[i]), self.sig(rep.yoshikawa[i]),
                         cases or "-"])
        return self._tipped(h, rows)

    def scan(self, result) -> None:
        from .scan_table import ScanTable

        ScanTable(self.console, self.precision, self.deg, result.kinds).render(result.report, result.how)

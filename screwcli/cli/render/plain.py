"""The tables of one configuration (``fk``, ``jacobian``, ``singular``) as rich prints them, made without rich.

Made with ``str`` methods where rich would print plain text, so that these commands do not import rich (~60 ms
of a process's start).

The table renderer (:mod:`.table`) describes what it prints as :class:`Block` (a table of the renderer's one
style, or a borderless grid) and strings; where the output takes no escapes (:func:`plain_width`: not a
terminal, or ``NO_COLOR``) and every piece is laid out without folding (printable ASCII text, each line within
the console's width, or a table that rich would widen the console for), :func:`lay_out` writes the text rich
would; otherwise the renderer hands the same pieces to rich. tests/test_cli_render.py compares the two on many
chains, widths and values, rich being the oracle.
"""

from __future__ import annotations

import builtins
import os
import sys
from dataclasses import dataclass, field


@dataclass
class Block:
    """Rows of text cells under ``headers`` (a ``box.SIMPLE_HEAD`` table without edges, the renderer's
    ``_table``), or without headers a grid with two spaces between columns (``Table.grid(padding=(0, 2))``).

    ``justify``: ``"left"`` or ``"right"`` per column; ``fold``: the columns that may fold onto more lines (rich's
    ``no_wrap=False``); ``styles``: ``{(row, column): style}`` of the cells shown in colour on a terminal.
    """

    headers: list[str] | None
    justify: list[str]
    rows: list[list[str]] = field(default_factory=list)
    fold: frozenset[int] = frozenset()
    styles: dict[tuple[int, int], str] = field(default_factory=dict)

    def add_row(self, *cells: str, style: dict[int, str] | None = None) -> None:
        row = list(cells) + [""] * (len(self.justify) - len(cells))
        for c, s in (style or {}).items():
            self.styles[len(self.rows), c] = s
        self.rows.append(row)

    def widths(self) -> list[int]:
        heads = self.headers or [""] * len(self.justify)
        return [max([len(heads[c])] + [len(r[c]) for r in self.rows]) for c in range(len(self.justify))]

    def width(self) -> int:
        """The columns the block takes laid out on one line per row."""
        k = len(self.justify)
        return sum(self.widths()) + (3 if self.headers is not None else 2) * (k - 1)

    def lines(self) -> list[str]:
        w = self.widths()
        k = len(w)

        def cell(c: int, text: str) -> str:
            return text.rjust(w[c]) if self.justify[c] == "right" else text.ljust(w[c])

        if self.headers is None:
            return ["".join(cell(c, t) + ("  " if c < k - 1 else "") for c, t in enumerate(r)) for r in self.rows]

        def line(cells) -> str:
            return " ".join(("" if c == 0 else " ") + cell(c, t) + ("" if c == k - 1 else " ")
                            for c, t in enumerate(cells))

        return [line(self.headers), "\u2500" * self.width(), *(line(r) for r in self.rows)]

    def texts(self):
        yield from self.headers or ()
        for r in self.rows:
            yield from r


def _simple(text: str) -> bool:
    """Text that every console shows one character per column, as it is: printable ASCII."""
    return text.isascii() and text.isprintable()


def lay_out(pieces, width: int) -> str | None:
    """The text rich prints for ``pieces`` on a colourless console ``width`` columns wide, each printed as by the
    table renderer's ``print``: strings, :class:`Block` and tuples of them (a group: rich's ``Group``, whose
    tables are not given more than the console's width). None where rich would fold, squash or change
    something: the renderer then prints with rich."""
    out: list[str] = []
    for p in pieces:
        if not _lay_out(p, width, out, group=False):
            return None
    return "\n".join(out) + "\n"


def _lay_out(p, width: int, out: list[str], group: bool) -> bool:
    if isinstance(p, str):
        if len(p) > width or not _simple(p):
            return False
        out.append(p)
        return True
    if isinstance(p, tuple):
        return all(_lay_out(x, width, out, group=True) for x in p)
    if not all(_simple(t) for t in p.texts()):
        return False
    if (p.fold or group) and p.width() > width:  # rich folds a column, or squashes the table, to fit
        return False
    out.extend(p.lines())  # a table wider than the console without folding: printed as wide as it is
    return True


def plain_width(file) -> int | None:
    """The width of the console rich (15) would make for the table renderer on ``file`` (None: standard output),
    when that console prints no escapes: colour off (``NO_COLOR``, or not a terminal, or a dumb one), an
    encoding of the UTF family (rich draws ASCII rules otherwise), outside Jupyter and IDLE, and not on
    Windows. None otherwise: the renderer then uses rich. tests/test_cli_render.py checks it against rich."""
    if sys.platform == "win32" or hasattr(builtins, "get_ipython"):
        return None
    f = file if file is not None else sys.stdout
    f = getattr(f, "rich_proxied_file", f)
    if f is None:
        return None
    if hasattr(sys.stdin, "__module__") and sys.stdin.__module__.startswith("idlelib"):
        return None
    if not (getattr(f, "encoding", "utf-8") or "utf-8").lower().startswith("utf"):
        return None
    env = os.environ
    terminal = _is_terminal(f, env)
    dumb = terminal and env.get("TERM", "").lower() in ("dumb", "unknown")
    if terminal and not dumb and not env.get("NO_COLOR"):
        return None  # colour: rich's escapes
    return _width(env, dumb)


def _is_terminal(f, env) -> bool:
    """rich's ``Console.is_terminal``."""
    tty_compatible = env.get("TTY_COMPATIBLE", "")
    if tty_compatible in ("0", "1"):
        return tty_compatible == "1"
    force_color = env.get("FORCE_COLOR")
    if force_color is not None:
        return force_color != ""
    isatty = getattr(f, "isatty", None)
    try:
        return False if isatty is None else bool(isatty())
    except ValueError:
        return False


def _width(env, dumb: bool) -> int:
    """rich's ``Console.width``: ``COLUMNS``, else the first of standard input, output and error that is a terminal,
    else 80."""
    columns, lines = env.get("COLUMNS"), env.get("LINES")
    fixed = int(columns) if columns is not None and columns.isdigit() else None
    if fixed is not None and lines is not None and lines.isdigit():
        return fixed
    if dumb:
        return 80
    width = None
    for fd in (0, 1, 2):
        try:
            width = os.get_terminal_size(fd)[0]
        except (AttributeError, ValueError, OSError):
            pass
        else:
            break
    if fixed is not None:
        return fixed
    return width or 80

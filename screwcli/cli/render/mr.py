"""``screw export`` output: a :class:`screwcli.analysis.export.ModernRobotics` as text, JSON or numpy code to paste.

Every format says that the screw axes are Modern Robotics' ``(omega, v)``, angular first (screw's own twists
are ``(v, omega)``). JSON and Python carry full double precision (``repr`` round-trips); ``mr`` is for
reading, with ``precision`` digits after the point.
"""

from __future__ import annotations

import math

import click

from .base import Renderer
from .jsonout import dumps

ROWS = ("wx", "wy", "wz", "vx", "vy", "vz")  # Modern Robotics' screw-axis order
ORDER = "screw axes S = (omega, v), angular first: Modern Robotics' order (screw's twists are (v, omega))"


def _title(e) -> str:
    return f"{e.robot}: {e.base} -> {e.tip} ({e.n} joint{'' if e.n == 1 else 's'}) in Modern Robotics' notation"


def _safe(text: str) -> str:
    """``text`` for one line of a comment: control characters (a newline would end the comment) escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


# ---------------------------------------------------------------------------------------------- json
def to_json(e) -> dict:
    """The JSON object of ``screw export --format json`` (keys in the README); ``null`` where a limit is absent."""
    return {
        "robot": e.robot, "base": e.base, "tip": e.tip, "joints": list(e.joints), "kinds": list(e.kinds),
        "rows": list(ROWS), "Slist": e.Slist, "Blist": e.Blist, "M": e.M,
        "limits": {"lower": e.lower, "upper": e.upper, "velocity": e.velocity, "effort": e.effort},
    }


def render_json(e) -> str:
    return dumps(to_json(e)) + "\n"


# ---------------------------------------------------------------------------------------------- python
# The generated file is pure ASCII and its first lines are fixed, so its encoding is Python's default (UTF-8,
# PEP 3120) whatever the URDF says: no user text can reach the two lines where a coding declaration is read
# (PEP 263). Every name is a string literal in which only the characters of _PLAIN stand for themselves and
# every other one is an escape: no quote, backslash or line break of a name can end its literal or comment, and
# no '+' is left for a UTF-7 decoder to read as a shift. docs/safety.md states the promise; tests/test_export.py
# parses every generated file and allows nothing but assignments of constants.
HEADER = (
    "# Modern Robotics' Slist, Blist and M of one chain, made by screw export (numpy constants only).",
    f"# {ORDER}.",
    "# T = mr.FKinSpace(M, Slist, thetalist) = mr.FKinBody(M, Blist, thetalist); thetalist in radians and metres.",
)
_PLAIN = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 _-.,:;/()[]{}<>=!?@#$%^&*|~")


def py_string(text: str) -> str:
    """``text`` as a double-quoted Python string literal of printable ASCII: every character outside a small
    safe set (quotes, backslashes, '+', controls, anything not ASCII, lone surrogates) as an ``\\x``, ``\\u``
    or ``\\U`` escape. ``ast.literal_eval(py_string(s)) == s`` for every str ``s``.

    >>> print(py_string('a"b\\n+\u4e2d'))
    "a\\x22b\\x0a\\x2b\\u4e2d"
    """
    out = []
    for c in str(text):
        o = ord(c)
        if c in _PLAIN:
            out.append(c)
        elif o < 0x100:
            out.append(f"\\x{o:02x}")
        elif o < 0x10000:
            out.append(f"\\u{o:04x}")
        else:
            out.append(f"\\U{o:08x}")
    return '"' + "".join(out) + '"'


def _py(x: float) -> str:
    x = float(x)
    if math.isinf(x):
        return "np.inf" if x > 0 else "-np.inf"
    return repr(x + 0.0)


def _py_row(values) -> str:
    return "[" + ", ".join(_py(x) for x in values) + "]"


def render_python(e) -> str:
    """numpy code that defines ``robot``, ``base``, ``tip``, ``joints``, ``kinds``, ``M``, ``Slist``, ``Blist``
    and the limits, ready to paste or import: a fixed header, then assignments of constants (see above)."""
    lines = [
        *HEADER,
        "import numpy as np",
        "",
        f"robot = {py_string(e.robot)}",
        f"base = {py_string(e.base)}",
        f"tip = {py_string(e.tip)}",
        "joints = [" + ", ".join(py_string(name) for name in e.joints) + "]",
        "kinds = [" + ", ".join(py_string(kind) for kind in e.kinds) + "]",
        "M = np.array([  # the tool pose at thetalist = 0",
        *(f"    {_py_row(row)}," for row in e.M),
        "])",
    ]
    for name, axes, frame in (("Slist", e.Slist, "space frame"), ("Blist", e.Blist, "tool frame")):
        lines.append(f"{name} = np.array([  # one row per joint here, transposed to (6, n) below; {frame}")
        lines.append(f"    # {', '.join(ROWS)}")
        for i in range(e.n):
            lines.append(f"    {_py_row(axes[:, i])},  # joints[{i}] ({e.kinds[i]})")
        lines.append("]).reshape(-1, 6).T")
    lines += [
        "# limits per joint: position (-np.inf, np.inf where none), velocity (rad/s or m/s), effort (N m or N)",
        f"lower = np.array({_py_row(e.lower)})",
        f"upper = np.array({_py_row(e.upper)})",
        f"velocity = np.array({_py_row(e.velocity)})",
        f"effort = np.array({_py_row(e.effort)})",
    ]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------- mr (text)
def _num(x: float, precision: int) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    s = f"{x:.{precision}f}"
    return s[1:] if s.startswith("-") and float(s) == 0 else s


WIDTH = 80  # the text is read in a terminal or an editor: no line wider (long joint names only can be)


def _sig(x: float, precision: int) -> str:
    """A rate or an effort: ``precision`` significant digits (``87 N m``, ``2.175 rad/s``, never ``87.0000``)."""
    if math.isinf(x) or math.isnan(x):
        return _num(x, precision) if math.isinf(x) else "-"
    return f"{x:.{max(precision, 1)}g}"


def _width(arrays, precision: int) -> int:
    return max([len(_num(x, precision)) for A in arrays for x in A.flat] + [1])


def _matrix(label: str, A, heads, row_labels, precision: int, width: int) -> list[str]:
    cells = [[_num(x, precision) for x in row] for row in A]
    out = [label] if label else []
    if heads:
        out.append("      " + "  ".join(h.rjust(width) for h in heads))
    for name, row in zip(row_labels, cells, strict=True):
        out.append(f"  {name:>2}  " + "  ".join(c.rjust(width) for c in row))
    return out


def render_mr(e, precision: int = 4) -> str:
    """Text for reading: the joints and their limits, then ``M``, ``Slist`` and ``Blist`` as matrices."""
    lines = [f"# {_safe(_title(e))}:",
             "# screw axes S = (omega, v), angular first (screw's own twists are (v, omega));",
             "# T(theta) = e^[S1]theta1 ... e^[Sn]thetan M = M e^[B1]theta1 ... e^[Bn]thetan,",
             "# theta in radians and metres.", ""]
    table = _joint_rows(e, precision, units=True)
    if max(map(len, table)) > WIDTH:  # long names or many digits: the units said once, above the table
        lines.append("# units: rad, rad/s, N m (revolute); m, m/s, N (prismatic)")
        table = _joint_rows(e, precision, units=False)
    lines += [*table, ""]
    lines += _matrix("M (the tool pose at theta = 0) =", e.M, [], [""] * 4, precision,
                     _width([e.M], precision))
    heads = [str(i + 1) for i in range(e.n)]
    width = max(_width([e.Slist, e.Blist], precision), len(heads[-1]) if heads else 1)
    for label, A in (("Slist (space frame, one column per joint) =", e.Slist),
                     ("Blist (tool frame, one column per joint) =", e.Blist)):
        # as many columns side by side as WIDTH holds, the rest in further blocks below (never a wider line)
        per = max(1, (WIDTH - 6 + 2) // (width + 2))
        for start in range(0, max(e.n, 1), per):
            cols = slice(start, start + per)
            lines += ["", *_matrix(label if start == 0 else "", A[:, cols], heads[cols], ROWS, precision, width)]
    return "\n".join(x for x in lines) + "\n"


def _joint_rows(e, precision: int, units: bool) -> list[str]:
    """The joints with their limits as aligned text rows, units after each number or (``units=False``) none."""
    unit = {"prismatic": "m"}
    rows = [("#", "joint", "type", "lower", "upper", "velocity", "effort")]
    for i, (name, kind) in enumerate(zip(e.joints, e.kinds, strict=True)):
        u = unit.get(kind, "rad")
        f = (lambda text, suffix: f"{text} {suffix}") if units else (lambda text, suffix: text)
        rows.append((str(i + 1), _safe(name), kind, f(_num(e.lower[i], precision), u),
                     f(_num(e.upper[i], precision), u), f(_sig(e.velocity[i], precision), f"{u}/s"),
                     f(_sig(e.effort[i], precision), "N" if kind == "prismatic" else "N m")))
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    out = []
    for r in rows:
        cells = [c.ljust(w) if k in (1, 2) else c.rjust(w) for k, (c, w) in enumerate(zip(r, widths, strict=True))]
        out.append("  ".join(cells).rstrip())
    return out


# ---------------------------------------------------------------------------------------------- the renderer
class ExportRenderer(Renderer):
    """``screw export --format mr|json|python``: one :class:`screwcli.analysis.export.ModernRobotics` as text."""

    def __init__(self, out=None, *, precision: int = 4, deg: bool = False, style: str = "mr"):
        super().__init__(out, precision=precision, deg=deg)
        self.style = style

    def export(self, result) -> None:
        e = result.export
        text = {"json": render_json, "python": render_python}.get(self.style)
        # to sys.stdout itself (self.out): click would re-encode an ASCII stream as UTF-8 rather than escape
        click.echo(text(e) if text else render_mr(e, self.precision), file=self.out, nl=False)

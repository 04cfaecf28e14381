"""Strict reading of numbers from text: URDF attributes and joint values.

Python's ``float`` accepts far more than a number written in a URDF or a CSV file: underscores
(``float("0_5") == 5.0``), digits of other scripts (``float("٣") == 3.0``), surrounding white space of any kind,
``"infinity"`` and ``"nan"``. Every numeric field the project reads goes through :func:`number`, which takes
only ASCII decimal notation: an optional sign, digits with an optional point, an optional exponent. ``inf`` and
``nan`` are refused unless the caller asks for them.

>>> number("-1.5e-3")
-0.0015
>>> numbers("0 0.5  -1")
(0.0, 0.5, -1.0)
"""

from __future__ import annotations

import math
import re

from ..errors import ScrewError

DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z", re.ASCII)
NON_FINITE = re.compile(r"[+-]?(?:inf|infinity|nan)\Z", re.ASCII | re.IGNORECASE)
SEPARATORS = " \t\n\r"  # XML white space; nothing else separates numbers


def number(text: str, what: str = "value", *, allow_inf: bool = False) -> float:
    """Parse one number strictly.

    Args:
        text: the text, e.g. ``"1e-3"``; no white space, underscores or non-ASCII digits.
        what: what the number is, for the message (``"joint 'j1' limit lower"``).
        allow_inf: accept ``inf``/``-inf`` (never ``nan``).

    Returns:
        float, finite unless ``allow_inf``; a decimal too large for a double (``1e400``) is refused as not finite.

    Raises:
        ScrewError: naming ``what`` and the text.
    """
    if not isinstance(text, str):
        raise ScrewError(f"{what}: {text!r} is not a number")
    if DECIMAL.match(text):
        x = float(text)
        if math.isinf(x) and not allow_inf:
            raise ScrewError(f"{what}: {text} is too large (not a finite double)")
        return x
    if NON_FINITE.match(text):
        if allow_inf and "nan" not in text.lower():
            return float(text)
        raise ScrewError(f"{what}: {text} is not a finite number")
    raise ScrewError(f"{what}: {text!r} is not a number")


def numbers(text: str, what: str = "value", *, count: int | None = None) -> tuple[float, ...]:
    """Parse white-space separated numbers strictly (XML white space only), optionally exactly ``count`` of them."""
    if not isinstance(text, str):
        raise ScrewError(f"{what}: {text!r} is not a list of numbers")
    fields = re.split(r"[ \t\n\r]+", text.strip(SEPARATORS)) if text.strip(SEPARATORS) else []
    if count is not None and len(fields) != count:
        raise ScrewError(f"{what} = {text!r} must have {count} numbers, has {len(fields)}")
    return tuple(number(f, what) for f in fields)


# ---------------------------------------------------------------------------------------------- pi expressions
_DEC = r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_FACTOR = rf"(?:{_DEC}[ \t]*(?:pi)?|pi)"
EXPRESSION = re.compile(rf"[ \t]*([+-]?)[ \t]*({_FACTOR}(?:[ \t]*[*/][ \t]*{_FACTOR})*)[ \t]*\Z", re.ASCII)
_STEP = re.compile(rf"[ \t]*([*/]?)[ \t]*({_DEC})?[ \t]*(pi)?", re.ASCII)


def is_expression(text: str) -> bool:
    """Whether ``text`` is a number or a product of numbers and ``pi`` (see :func:`expression`)."""
    return isinstance(text, str) and bool(EXPRESSION.match(text))


def expression(text: str, what: str = "value") -> float:
    """A joint value: a strict number, or numbers and ``pi`` multiplied and divided, read without ``eval``.

    The grammar is ``[+-] factor ((* | /) factor)*`` with ``factor = number [pi] | pi``, evaluated left to right:
    ``-pi/2``, ``pi/4``, ``2*pi/3``, ``3pi/4``, ``0.5``. Nothing else (no ``+`` between terms, no parentheses,
    no names but ``pi``).

    >>> expression("-pi/2") == -math.pi / 2
    True
    >>> expression("3pi/4") == 3 * math.pi / 4
    True

    Raises:
        ScrewError: naming ``what`` and the text, if it is not of that form, divides by zero or is not finite.
    """
    m = EXPRESSION.match(text) if isinstance(text, str) else None
    if m is None:
        if isinstance(text, str) and "pi" in text:
            raise ScrewError(f"{what}: {text!r} is not a number or a pi expression (such as -pi/2, 2*pi/3, 3pi/4)")
        return number(text, what)  # the strict parser's own message
    x = None
    for step in _STEP.finditer(m.group(2)):
        op, digits, pi = step.groups()
        if not digits and not pi:
            continue
        f = (float(digits) if digits else 1.0) * (math.pi if pi else 1.0)
        if x is None:
            x = f
        elif op == "/":
            if f == 0.0:
                raise ScrewError(f"{what}: {text!r} divides by zero")
            x /= f
        else:
            x *= f
    assert x is not None  # EXPRESSION holds at least one factor
    x = -x if m.group(1) == "-" else x
    if not math.isfinite(x):
        raise ScrewError(f"{what}: {text} is not a finite number")
    return x


# ---------------------------------------------------------------------------------------------- counts and lists
WHOLE = re.compile(r"\+?[0-9]+\Z", re.ASCII)
_LONGEST = 40  # characters of a count: more is refused before it is read (int() of a million digits is slow)


def whole(text: str, what: str = "value", *, least: int = 0, most: int | None = None) -> int:
    """A count, strictly: ASCII digits (``1000``), or a strict number whose value is whole (``1e6``), at least
    ``least`` and at most ``most``.

    >>> whole("1e3", "--samples")
    1000

    Raises:
        ScrewError: naming ``what`` and the text: not a whole number, or outside ``[least, most]``.
    """
    if not isinstance(text, str):
        raise ScrewError(f"{what}: {text!r} is not a whole number")
    bound = f"a whole number >= {least:,}" + ("" if most is None else f" and <= {most:,}")
    if len(text) > _LONGEST and (WHOLE.match(text) or DECIMAL.match(text)):
        raise ScrewError(f"{what}: {text[:20]}... is too large: expected {bound}")
    if WHOLE.match(text):
        n = int(text)
    elif DECIMAL.match(text) or NON_FINITE.match(text):
        x = number(text, what)
        if not x.is_integer():
            raise ScrewError(f"{what}: {text} is not a whole number: expected {bound}")
        n = int(x)
    else:
        raise ScrewError(f"{what}: {text!r} is not a whole number: expected {bound}")
    if n < least or (most is not None and n > most):
        raise ScrewError(f"{what}: {text} is out of range: expected {bound}")
    return n


def fields(text: str, what: str = "value", *, count: int | None = None) -> list[str]:
    """The fields of a list written in one argument, separated by commas and/or white space (``25,-60``,
    ``'0 -1.57 0'``), optionally exactly ``count`` of them; an empty field (``1,,2``) is an error."""
    if not isinstance(text, str):
        raise ScrewError(f"{what}: {text!r} is not a list of numbers")
    body = text.strip(SEPARATORS)
    parts = re.split(r"[ \t\n\r]*,[ \t\n\r]*|[ \t\n\r]+", body) if body else []
    if any(p == "" for p in parts):
        raise ScrewError(f"{what}: {text!r} has an empty field; separate the numbers by one comma or by spaces")
    if count is not None and len(parts) != count:
        raise ScrewError(f"{what}: {text!r} must have {count} numbers, has {len(parts)}")
    return parts

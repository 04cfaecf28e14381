"""The one strict reading of every numeric option (docs/limits.md): the click types of counts, numbers, sizes
and pairs, all through :mod:`screwcli.model.parse`, so that an option takes exactly what a URDF number or a
``Q`` value takes: ASCII decimal notation, no ``1_0``, no digits of other scripts, no ``nan`` or ``inf``; a
count is a whole number (``1000`` or ``1e3``) within its bounds.

Click's own ``int`` and ``float`` accept ``float("１０")``, ``1_0`` and ``inf``; these types replace them.
"""

from __future__ import annotations

import click

from ..errors import ScrewError
from ..model.parse import fields, number, whole

MOST_SEED = 2**64 - 1  # seeds: numpy's generators take any, a 64-bit one is plenty
MOST_SAMPLES = 10**12  # configurations a scan or diff draws (a scan evaluates about a million a second)
MOST_WORST = 10**5  # worst configurations kept and shown
MOST_BATCH = 2**20  # configurations per batch: memory is about 1 kB per configuration of the batch


def _reason(error: ScrewError, what: str) -> str:
    """The parser's message without the ``what:`` it starts with (click names the option itself)."""
    text = str(error)
    return text[len(what) + 2 :] if text.startswith(f"{what}: ") else text


class Count(click.ParamType):
    """A whole number in ``[least, most]``: ``1000`` or ``1e3``."""

    name = "integer"

    def __init__(self, least: int = 0, most: int | None = None):
        self.least, self.most = least, most

    def convert(self, value, param, ctx):
        if isinstance(value, int) and not isinstance(value, bool):  # a default
            value = str(value)
        bound = f"a whole number >= {self.least:,}" + ("" if self.most is None else f" and at most {self.most:,}")
        text = str(value)
        if len(text) > 40 and text.lstrip("+").isdigit() and text.isascii():
            self.fail(f"{text[:20]}... is out of range: must be {bound}", param, ctx)
        try:
            n = whole(text, "value", least=-(10**40))
        except ScrewError:
            self.fail(f"{text!r} is not a valid integer: must be {bound}", param, ctx)
        if n < self.least or (self.most is not None and n > self.most):
            self.fail(f"{text} is out of range: must be {bound}", param, ctx)
        return n


class Real(click.ParamType):
    """A finite number, strictly written, ``>= least`` (``> least`` with ``strict``) and at most ``most``."""

    name = "number"

    def __init__(self, least: float | None = None, most: float | None = None, *, strict: bool = False):
        self.least, self.most, self.strict = least, most, strict

    def convert(self, value, param, ctx):
        if isinstance(value, float):  # a default
            return value
        try:
            x = number(value, "value")
        except ScrewError as e:
            self.fail(f"{_reason(e, 'value')}: must be {self._range()}", param, ctx)
        low = self.least is not None and (x <= self.least if self.strict else x < self.least)
        if low or (self.most is not None and x > self.most):
            self.fail(f"{value}: must be {self._range()}", param, ctx)
        return x

    def _range(self) -> str:
        most = "" if self.most is None else f" and at most {self.most:g}"
        if self.least == 0 and self.strict:
            return "a positive number" + most
        if self.least is not None:
            return f"a number {'>' if self.strict else '>='} {self.least:g}" + most
        return "a finite number" + ("" if self.most is None else f" at most {self.most:g}")


class Size(click.ParamType):
    """``WIDTHxHEIGHT`` in pixels, each a whole number from ``least`` to ``most``."""

    name = "size"

    def __init__(self, least: int = 100, most: int = 4000):
        self.least, self.most = least, most

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        w, sep, h = str(value).partition("x")
        if not sep:
            w, sep, h = str(value).partition("X")
        want = f"expected WIDTHxHEIGHT in pixels, each a whole number from {self.least} to {self.most}, e.g. 800x600"
        try:
            if not sep:
                raise ScrewError(want)
            return whole(w, "width", least=self.least, most=self.most), whole(h, "height", least=self.least,
                                                                              most=self.most)
        except ScrewError:
            self.fail(f"{value!r}: {want}", param, ctx)


class Numbers(click.ParamType):
    """``count`` finite numbers in one argument, separated by commas or white space (``25,-60``); ``form`` says
    what they are (``ELEV,AZIM in degrees, e.g. 25,-60``)."""

    name = "numbers"

    def __init__(self, count: int, form: str):
        self.count, self.form = count, form

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        try:
            return tuple(number(f, "value") for f in fields(value, "value", count=self.count))
        except ScrewError as e:
            self.fail(f"{_reason(e, 'value')}; expected {self.form}", param, ctx)

"""Imports deferred because they cost start-up time: the library's one pattern for them.

At the top of a module, ``yourdfpy = deferred("yourdfpy")`` reads like the import it stands for, and the module
is imported on first attribute access (``yourdfpy.URDF``), so a call that never uses it never pays for it. It is
for the few imports a measurement justifies, with the figure written beside each; everything else is imported
at the top of its module as usual. (The command line defers numpy, rich and the library itself by loading its
commands lazily, in ``screwcli/cli/__init__.py``.)
"""

from __future__ import annotations

import importlib


class deferred:  # noqa: N801 - it stands where a module name would be
    """A stand-in for the module ``name``, imported on first attribute access.

    Example:
        >>> json = deferred("json")
        >>> json
        <deferred module 'json'>
        >>> json.dumps([1, 2])
        '[1, 2]'
    """

    __slots__ = ("_name",)

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr: str):
        return getattr(importlib.import_module(self._name), attr)  # after the first call, a dict look-up

    def __repr__(self) -> str:
        return f"<deferred module {self._name!r}>"

"""screw: product-of-exponentials kinematics of URDF robots (Murray, Li & Sastry).

The public surface is ``__all__``, every name of it imported on first use (``import screwcli`` imports no
numpy): :func:`load` a robot into a :class:`Chain` (or a :class:`MultiChain`), analyse it with :func:`check`,
:func:`analyze`, :func:`scan` (:func:`scan_many`), :func:`diff` and :func:`modern_robotics`, read their results
(:class:`CheckReport`, :class:`SingularityReport`, :class:`ScanReport`, :class:`DiffReport`,
:class:`ModernRobotics`, and :class:`IKResult`, :class:`Kinematics`, :class:`Rates` from a chain's methods),
and catch :class:`ScrewError`. The mathematics of MLS chapter 2 is six modules, ``screwcli.so3``, ``se3``,
``euler``, ``quaternion``, ``screws`` and ``velocity`` (``import screwcli.so3`` works too; they live in
``screwcli/lie/``). Everything else is internal, reached by its folder (``screwcli.analysis.scan`` is the
module of :func:`scan`).

Conventions (twist order, frames, units) are in docs/conventions.md.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import sys

# importlib.abc.Loader is this class; importlib.abc itself would import importlib.resources (~20 ms) for nothing
from importlib._abc import Loader

from .errors import ScrewError

__version__ = "0.1.0"  # the one place: pyproject.toml reads it (dynamic version), screw --version shows it

# name -> (module, attribute): resolved by __getattr__ on first use, then kept in the package's namespace.
_PUBLIC = {
    "Chain": ("model.chain", "Chain"),
    "MultiChain": ("model.multichain", "MultiChain"),
    "check": ("analysis.validate", "check"),
    "CheckReport": ("analysis.validate", "CheckReport"),
    "analyze": ("analysis.singularity", "analyze"),
    "SingularityReport": ("analysis.singularity", "SingularityReport"),
    "scan": ("analysis.scan", "scan"),
    "scan_many": ("analysis.scan", "scan_many"),
    "ScanReport": ("analysis.scan", "ScanReport"),
    "diff": ("analysis.diff", "diff"),
    "DiffReport": ("analysis.diff", "DiffReport"),
    "modern_robotics": ("analysis.export", "modern_robotics"),
    "ModernRobotics": ("analysis.export", "ModernRobotics"),
    "IKResult": ("kinematics.ik", "IKResult"),
    "Kinematics": ("kinematics.engine", "Kinematics"),
    "Rates": ("kinematics.engine", "Rates"),
}
# The mathematics by its short names: screwcli.so3 is screwcli.lie.so3.
_MATH = ("so3", "se3", "euler", "quaternion", "screws", "velocity")
# Where the modules that used to be reached by a short name (screwcli.loader) live now, for the error message.
_MOVED = {
    **{m: f"kinematics.{m}" for m in ("conditioning", "extremes", "subproblems", "ik", "engine", "analytic")},
    **{m: f"model.{m}" for m in ("parse", "source", "robots", "loader", "chain", "multichain", "packages")},
    **{m: f"analysis.{m}" for m in ("singularity", "cases", "prefilter", "gridmap", "export", "scene", "validate")},
}

__all__ = [
    "CheckReport", "Chain", "DiffReport", "IKResult", "Kinematics", "ModernRobotics", "MultiChain", "Rates",
    "ScanReport", "ScrewError", "SingularityReport", "__version__", "analyze", "check", "diff", "load",
    "modern_robotics", "scan", "scan_many",
    "euler", "quaternion", "screws", "se3", "so3", "velocity",
]


def load(robot, base: str | None = None, tip=None, *, leaves: bool = False):
    """Load a kinematic chain from a URDF path, a robot name from ``screw robots``, or ``"-"`` (stdin).

    Args:
        robot: path to a URDF file, a bundled or example-robot-data robot name, or ``"-"``.
        base: base link (default: the URDF root). It need not be an ancestor of the tip: the chain then climbs
            to their common ancestor, its joints there reversed (docs/trees.md).
        tip: tip link (default: the only leaf, else the robot name's registered tip), or a list of tip links
            for a :class:`~screwcli.model.multichain.MultiChain`, one chain per tip sharing the variables.
        leaves: one chain per leaf below ``base`` (sensors and leaves that no joint moves skipped): a
            MultiChain.

    Returns:
        Chain, or MultiChain for a list of tips or ``leaves=True``

    Raises:
        ScrewError: for every failure caused by the input.
    """
    return importlib.import_module(".model.loader", __name__).load(robot, base=base, tip=tip, leaves=leaves)


_FOLDERS = ("lie", "kinematics", "model", "analysis", "cli")


def __getattr__(name: str):
    if name in _FOLDERS:
        return importlib.import_module(f".{name}", __name__)
    if name in _MATH:
        value = importlib.import_module(f".lie.{name}", __name__)
    elif name in _PUBLIC:
        module, attr = _PUBLIC[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
    elif name in _MOVED:
        raise AttributeError(f"module 'screwcli' has no attribute {name!r}: it is internal, "
                             f"screwcli.{_MOVED[name]}")
    else:
        raise AttributeError(f"module 'screwcli' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


class _MathAlias(Loader):
    """``import screwcli.so3`` imports ``screwcli.lie.so3`` and names the same module object ``screwcli.so3``.

    A finder on :data:`sys.meta_path` for the six names of :data:`_MATH` only (nothing else is looked up), so the
    short names work in ``import`` statements as they do as attributes, without importing numpy before they
    are asked for.
    """

    @classmethod
    def find_spec(cls, fullname, path=None, target=None):
        package, _, name = fullname.rpartition(".")
        if package != __name__ or name not in _MATH:
            return None
        return importlib.machinery.ModuleSpec(fullname, cls())

    def create_module(self, spec):
        module = importlib.import_module(f".lie.{spec.name.rpartition('.')[2]}", __name__)
        self.spec = module.__spec__  # the import system sets the alias's spec on the module: put its own back
        return module

    def exec_module(self, module) -> None:
        """Nothing to run (the module ran as screwcli.lie.NAME); only its own ``__spec__`` is restored."""
        module.__spec__ = self.spec


if not any(getattr(finder, "__qualname__", "") == "_MathAlias" for finder in sys.meta_path):  # once, also on reload
    sys.meta_path.append(_MathAlias)

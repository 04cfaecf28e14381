"""screw: product-of-exponentials kinematics of URDF robots (Murray, Li & Sastry).

The public surface, every name of it imported on first use (``import screwcli`` imports no numpy):

- :func:`load` (a URDF path, a robot name or ``"-"`` -> :class:`~screwcli.chain.Chain`), :func:`check`
  (:func:`screwcli.validate.check`) and :func:`analyze` (:func:`screwcli.singularity.analyze`);
- :class:`Chain` and :class:`ScrewError`;
- the modules: the mathematics (``so3``, ``se3``, ``euler``, ``quaternion``, ``screws``, ``velocity``), the
  engine (``kinematics``), the model (``chain``, ``loader``, ``robots``, ``cache``) and the analyses
  (``singularity``, ``scan``, ``validate``, ...). ``screwcli.scan`` and ``screwcli.robots`` are modules (a
  package attribute named like a submodule becomes that submodule once it is imported): call
  ``screwcli.scan.scan(chain)`` and ``screwcli.robots.entries()``.

Conventions (twist order, frames, units) are in docs/conventions.md.
"""

from __future__ import annotations

import importlib

from .errors import ScrewError

__version__ = "0.1.0"

# name -> (module, attribute): resolved by __getattr__ on first use, then kept in the package's namespace.
_FUNCTIONS = {
    "Chain": ("model.chain", "Chain"),
    "MultiChain": ("model.multichain", "MultiChain"),
    "check": ("analysis.validate", "check"),
    "analyze": ("analysis.singularity", "analyze"),
}
# The modules by their short names (``screwcli.so3``), each living in the folder of its layer.
_MODULES = {
    "errors": "errors", "constants": "constants",
    **{m: f"lie.{m}" for m in ("so3", "se3", "euler", "quaternion", "screws", "velocity")},
    **{m: f"kinematics.{m}" for m in ("conditioning", "extremes", "subproblems", "ik")},
    **{m: f"model.{m}" for m in ("parse", "source", "robots", "loader", "cache", "chain", "multichain")},
    **{m: f"analysis.{m}" for m in ("singularity", "cases", "prefilter", "scan", "gridmap", "diff", "export",
                                     "scene", "validate")},
}

__all__ = [  # the functions and classes, then the modules (test_public checks both lists against it)
    "Chain", "MultiChain", "ScrewError", "__version__", "analyze", "check", "load",
    "cache", "cases", "chain", "conditioning", "constants", "diff", "errors", "euler", "export", "extremes", "gridmap",
    "ik", "kinematics", "loader", "multichain", "parse", "prefilter", "quaternion", "robots", "scan", "scene",
    "screws", "se3", "singularity", "so3", "source", "subproblems", "validate", "velocity",
]


def load(robot, base: str | None = None, tip=None, *, leaves: bool = False, cache: bool | None = None):
    """Load a kinematic chain from a URDF path, a robot name from ``screw robots``, or ``"-"`` (stdin).

    Args:
        robot: path to a URDF file, a bundled or example-robot-data robot name, or ``"-"``.
        base: base link (default: the URDF root). It need not be an ancestor of the tip: the chain then climbs
            to their common ancestor, its joints there reversed (docs/trees.md).
        tip: tip link (default: the only leaf, else the robot name's registered tip), or a list of tip links
            for a :class:`~screwcli.multichain.MultiChain`, one chain per tip sharing the variables.
        leaves: one chain per leaf below ``base`` (sensors and leaves that no joint moves skipped): a
            MultiChain.
        cache: use the on-disk model cache (default: on, unless ``SCREW_NO_CACHE`` is set).

    Returns:
        Chain, or MultiChain for a list of tips or ``leaves=True``

    Raises:
        ScrewError: for every failure caused by the input.
    """
    return importlib.import_module(".model.loader", __name__).load(robot, base=base, tip=tip, leaves=leaves,
                                                                    cache=cache)


_FOLDERS = ("lie", "kinematics", "model", "analysis", "cli")


def __getattr__(name: str):
    if name in _FOLDERS:
        return importlib.import_module(f".{name}", __name__)
    if name in _MODULES:
        value = importlib.import_module(f".{_MODULES[name]}", __name__)
    elif name in _FUNCTIONS:
        module, attr = _FUNCTIONS[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
    else:
        raise AttributeError(f"module 'screwcli' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

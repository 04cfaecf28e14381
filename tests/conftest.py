"""Shared fixtures: example-robot-data's URDFs."""

from __future__ import annotations

import sys
from pathlib import Path


def erd_dir() -> Path:
    """example-robot-data's robots directory in site-packages (its wheel has no Python module)."""
    for entry in sys.path:
        p = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if p.is_dir():
            return p
    raise RuntimeError("example-robot-data is not installed")


ERD = erd_dir()
ERD_URDFS = sorted(ERD.rglob("*.urdf"))
REPO = Path(__file__).resolve().parent.parent
BUNDLED = REPO / "robots"


def erd(rel: str) -> str:
    """Path of an example-robot-data URDF, e.g. ``erd("panda_description/urdf/panda.urdf")``."""
    return str(ERD / rel)

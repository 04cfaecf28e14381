"""Shared fixtures: example-robot-data's URDFs, and a private model cache for every test."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest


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


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """Every test gets its own empty model cache: tests never read or write the user's ~/.cache."""
    monkeypatch.setenv("SCREW_CACHE_DIR", str(tmp_path_factory.mktemp("screw-cache")))
    monkeypatch.delenv("SCREW_NO_CACHE", raising=False)

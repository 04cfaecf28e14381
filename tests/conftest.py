"""Shared fixtures: example-robot-data's URDFs."""

from __future__ import annotations

import os
import sys
from pathlib import Path

# One BLAS thread in the test process (and the processes it starts), set before numpy or scipy is imported: the
# oracles' scipy.linalg.expm on stacks of 4x4 matrices otherwise wakes OpenBLAS's thread pool for every small
# product, and on a loaded 2-core machine the spinning threads made it 10-100x slower (7.3 s instead of 0.05 s for
# 640 matrices at load 7; tests/test_ik_families6r.py took 75 s instead of 2). Results do not depend on it. A
# value the caller set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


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

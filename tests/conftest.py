"""Shared fixtures: example-robot-data's URDFs."""

from __future__ import annotations

import os
import re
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


# A module whose every test is marked slow (or wheel) by its ``pytestmark`` is not even imported when ``-m`` leaves
# those tests out (``make test-fast``): importing the fourteen such modules (Dask, matplotlib, the sweeps'
# parametrizations) was 1.7 s of CPU in each pytest-xdist worker, for tests that are then deselected.
_WHOLE_MODULE_MARK = re.compile(r"^pytestmark = \[?pytest\.mark\.(slow|wheel)\b", re.M)


def _left_out(markexpr: str) -> set[str]:
    """The markers a ``-m`` expression leaves out whatever else a test has: the ``not NAME`` terms of a plain
    conjunction (``not slow and not wheel``); none for anything else (``or``, parentheses)."""
    if not markexpr or "(" in markexpr or " or " in f" {markexpr} ":
        return set()
    terms = [" ".join(t.split()) for t in markexpr.split(" and ")]
    return {t.removeprefix("not ") for t in terms if t.startswith("not ")}


def pytest_ignore_collect(collection_path, config):
    if collection_path.suffix != ".py" or not collection_path.name.startswith("test_"):
        return None
    left_out = _left_out(config.getoption("markexpr", ""))
    if not left_out:
        return None
    m = _WHOLE_MODULE_MARK.search(collection_path.read_text(encoding="utf-8"))
    return True if m and m.group(1) in left_out else None

"""The type checker over the library, clean (what `make lint` runs), so no landed change can leave it failing."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytest.importorskip("mypy", reason="mypy is in the test extra")


@pytest.mark.slow
def test_mypy_is_clean_over_the_library():
    # the configuration (files, overrides for the packages without annotations) is pyproject.toml's [tool.mypy]
    r = subprocess.run([sys.executable, "-m", "mypy", "screwcli"], cwd=ROOT, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Success: no issues found" in r.stdout, r.stdout

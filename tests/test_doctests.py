"""The examples in the math modules' docstrings run, and say what they show (``make test`` runs them)."""

from __future__ import annotations

import doctest
import importlib
import inspect

import numpy as np
import pytest

from screwcli import euler, quaternion, screws, se3, so3, velocity
from screwcli.kinematics import subproblems

MODULES = ["lie.so3", "lie.se3", "lie.euler", "lie.quaternion", "lie.screws", "lie.velocity",
           "kinematics.subproblems", "kinematics.engine", "kinematics.analytic", "model.parse", "model.packages",
           "model.xacro", "_deferred", "errors", "cli.render.mr", "cli.render.csvout", "cli.render.ci", "cli.results"]
# Each example may use numpy and the math modules by their names, as a reader would after the README's imports.
GLOBS = {"np": np, "so3": so3, "se3": se3, "euler": euler, "quaternion": quaternion, "screws": screws,
         "velocity": velocity, "subproblems": subproblems}


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(f"screwcli.{name}")
    tests = [t for t in doctest.DocTestFinder().find(module, extraglobs=GLOBS) if t.examples]
    assert tests, f"screwcli.{name} has no examples"
    report: list[str] = []
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    for test in tests:
        runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)


@pytest.mark.parametrize("name", ["lie.so3", "lie.se3", "lie.euler", "lie.quaternion", "lie.screws", "lie.velocity",
                                  "kinematics.subproblems"])
def test_every_math_function_has_an_example(name):
    module = importlib.import_module(f"screwcli.{name}")
    functions = [n for n in module.__all__ if inspect.isfunction(getattr(module, n))]
    assert functions
    without = [n for n in functions if ">>>" not in (getattr(module, n).__doc__ or "")]
    assert not without, f"screwcli.{name}: no example in {without}"


@pytest.mark.slow  # a pytest in a real process; make test-fast runs the doctests itself
def test_pytest_doctest_modules_passes_as_is():
    """``pytest --doctest-modules screwcli``, as a contributor types it (the globals from conftest.py at the root)."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--doctest-modules",
                        "screwcli"], cwd=root, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert " passed" in r.stdout and "failed" not in r.stdout

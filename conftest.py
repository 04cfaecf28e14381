"""``pytest --doctest-modules screwcli``: the examples in the docstrings see numpy and the math modules by the names
a reader has after the README's imports (tests/conftest.py serves the test suite; this file, the source tree)."""

from __future__ import annotations

import pytest
from _pytest.doctest import DoctestItem


@pytest.fixture(autouse=True)
def _doctest_globals(request):
    if not isinstance(request.node, DoctestItem):  # the test suite's own tests need none of it
        return
    import numpy as np

    from screwcli import euler, quaternion, screws, se3, so3, velocity
    from screwcli.kinematics import subproblems

    request.getfixturevalue("doctest_namespace").update(
        np=np, so3=so3, se3=se3, euler=euler, quaternion=quaternion, screws=screws, velocity=velocity,
        subproblems=subproblems)

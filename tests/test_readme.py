"""The Python examples of the README, docs/library.md and docs/trees.md run, as written, one block after another."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
PAGES = [REPO / "README.md", REPO / "docs" / "library.md", REPO / "docs" / "trees.md"]


def test_python_examples_run():
    scope: dict = {}
    for page in PAGES:
        blocks = re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)
        assert blocks, page
        for block in blocks:
            exec(compile(block, str(page), "exec"), scope)  # noqa: S102 - our own documentation
    # a few of the comments' claims
    assert scope["rates"].method == "damped"
    np.testing.assert_allclose(scope["velocity"].spatial_velocity(scope["g"], scope["g_dot"]), scope["xi"], atol=1e-12)
    assert scope["J"].shape == (100_000, 6, 7)
    assert [j.reversed for j in scope["foot"].joints] == [True] * 3 + [False] * 3  # docs/trees.md
    assert scope["feet"].n == 12 and [list(c) for c in scope["hands"].columns] == [list(range(7)), list(range(7, 14))]

"""Single-configuration tables fit an 80-column terminal and use a wider one (issue #12, item 5): measured with
real robots at ``COLUMNS=80`` and 200, every line at most as wide as the terminal."""

from __future__ import annotations

import pytest
from test_cli import run
from test_cli_render import golden

PANDA_Q = ["0", "-0.3", "0", "-1.5", "0", "1.5", "0.7"]
UR5_Q = ["0", "-1.57", "1.2", "0", "0", "0"]


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("SCREW_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cli-cache"))


def _lines(columns, *args):
    r = run(*args, env={"COLUMNS": str(columns)})
    assert r.exit_code in (0, 1), r.stderr
    return r.stdout


@pytest.mark.parametrize("columns", [80, 200])
def test_panda_jacobian_is_transposed_only_where_it_does_not_fit(columns):
    out = _lines(columns, "jacobian", "panda", *PANDA_Q)
    assert max(map(len, out.splitlines())) <= columns
    golden(f"jacobian_panda_{columns}.txt", out)
    assert ("transposed to fit" in out) == (columns == 80)
    # either way every entry is there: 42 numbers after the 7 joint values
    assert out.count("panda_joint7") == 2


FIT = [
    ("jacobian", "panda", *PANDA_Q),
    ("jacobian", "panda", *PANDA_Q, "--frame", "body"),
    ("jacobian", "ur5", *UR5_Q),
]


@pytest.mark.parametrize("args", FIT, ids=[" ".join(a[:2]) for a in FIT])
def test_tables_fit_80_columns(args):
    out = _lines(80, *args)
    too_wide = [ln for ln in out.splitlines() if len(ln) > 80]
    assert not too_wide, too_wide

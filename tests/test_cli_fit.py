"""Single-configuration tables fit an 80-column terminal and use a wider one (issue #12, item 5): measured with
real robots at ``COLUMNS=80`` and 200, every line at most as wide as the terminal."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from helpers import golden, run

from screwcli.cli.results import Invocation

PANDA_Q = ["0", "-0.3", "0", "-1.5", "0", "1.5", "0.7"]
UR5_Q = ["0", "-1.57", "1.2", "0", "0", "0"]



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
    ("fk", "panda", *PANDA_Q),
    ("fk", "ur5", *UR5_Q),
    ("singular", "panda", *PANDA_Q),
    ("singular", "ur5", *UR5_Q),
    ("singular", "ur5", *UR5_Q, "--measure", "sigma_min:linear", "--threshold", "0.001"),
    ("info", "panda"),
    ("info", "ur5"),
    ("info", "hextilt"),  # joint names of 32 characters
    ("jacobian", "hextilt", "0.1", "0.2", "0.3", "0.4", "0.5"),  # transposed and split in v and omega
    ("check", "panda"),
    ("check", "ur5"),
    ("scan", "panda", "--samples", "64"),
    ("scan", "ur5", "--samples", "64"),
]


@pytest.mark.parametrize("columns", [80, 200])
def test_singular_and_long_joint_names_at_80_and_200(columns):
    out = _lines(columns, "singular", "ur5", *UR5_Q)
    assert max(map(len, out.splitlines())) <= columns
    golden(f"singular_ur5_{columns}.txt", out)
    out = _lines(columns, "info", "hextilt")
    assert max(map(len, out.splitlines())) <= columns
    golden(f"info_hextilt_{columns}.txt", out)
    # at 80 the axes and the points, the v and the omega parts of the twists, are tables of their own
    assert ("axis z   point x" in out) == (columns == 200)


def test_scan_commands_fold_into_one_shell_command():
    how = Invocation("panda", tip="panda hand")
    q = np.random.default_rng(5).uniform(-3, 3, 7)
    lines = how.command_lines(q, 80)
    assert len(lines) > 1 and all(len(ln) <= 80 for ln in lines)
    assert all(ln.endswith(" \\") for ln in lines[:-1])
    # the shell reads the folded lines as the one command: same words
    text = "\n".join(lines).replace("screw singular", "printf '%s\\n' singular", 1)
    words = subprocess.run(["bash", "-c", text], capture_output=True, text=True, check=True).stdout.splitlines()
    assert words == ["singular", "panda", *map(repr, q.tolist()), "--tip", "panda hand"]
    assert how.command_lines(q, 1000) == [how.command(q)]


@pytest.mark.parametrize("args", FIT, ids=[" ".join(a[:2]) for a in FIT])
def test_tables_fit_80_columns(args):
    out = _lines(80, *args)
    too_wide = [ln for ln in out.splitlines() if len(ln) > 80]
    assert not too_wide, too_wide

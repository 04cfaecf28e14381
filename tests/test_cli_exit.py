"""Exit codes a script can rely on, in real processes: 0 yes, 1 no, 2 bad input, 141 for a closed pipe.

The README's shell idioms are run as written (bash, with the console script on PATH), so an example that
tells 1 from 2 is checked to do so.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
SCREW = BIN / "screw"

pytestmark = [pytest.mark.slow,  # real processes and shells
              pytest.mark.skipif(not SCREW.exists(), reason="console script not installed")]


@pytest.fixture
def env():
    return {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}", "NO_COLOR": "1"}


@pytest.fixture(scope="module")
def many_rows(tmp_path_factory) -> Path:
    """20,000 Panda configurations within its limits: three chunks, megabytes of output in every format."""
    lower = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    upper = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    q = np.random.default_rng(7).uniform(lower, upper, (20_000, 7))
    path = tmp_path_factory.mktemp("rows") / "panda.txt"
    np.savetxt(path, q, fmt="%.6f")
    return path


@pytest.mark.parametrize("fmt", ["--json", "--csv", "table"])
@pytest.mark.parametrize("command", ["fk", "singular"])
def test_a_closed_pipe_exits_141_quietly_never_1(command, fmt, many_rows, env):
    args = [str(SCREW), command, "panda", "--input", str(many_rows)] + ([] if fmt == "table" else [fmt])
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    first = p.stdout.readline()
    p.stdout.close()  # as `| head -1` does
    err = p.stderr.read().decode()
    code = p.wait(timeout=120)
    assert first
    assert code == 141, (code, err)
    assert "error" not in err and "Traceback" not in err and "Exception ignored" not in err


DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]


def _idioms() -> list[str]:
    """Every line of the README and docs/ that tests an exit code with `[ $? -eq 1 ]` or `case $? in`."""
    lines = [ln.split("  #")[0].strip() for page in DOCS for ln in page.read_text().splitlines()]
    return [ln for ln in lines if ln.startswith("screw ") and re.search(r"; (\[ \$\? -eq 1 \]|case \$\? in)", ln)]


def test_the_readme_has_idioms_that_tell_1_from_2():
    idioms = _idioms()
    assert len(idioms) >= 4, idioms
    assert not [ln for page in DOCS for ln in page.read_text().splitlines() if re.match(r"screw .*\|\| echo", ln)]


@pytest.mark.parametrize("line", _idioms())
def test_each_readme_idiom_fires_on_1_only(line, env, tmp_path):
    command = line.split(";")[0]
    code = subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env, capture_output=True, timeout=120).returncode
    assert code in (0, 1, 2), (command, code)
    out = subprocess.run(["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    echoed = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else ""
    words = re.findall(r'echo "?([^";)]+)"?', line)
    if "case $?" in line:  # one branch per code
        assert echoed == words[code] if code < 2 else words[-1], (line, code, echoed)
    else:
        assert (echoed == words[0]) == (code == 1), (line, code, echoed)


def test_the_idioms_cover_a_yes_a_no_and_a_bad_input(env, tmp_path):
    codes = {subprocess.run(["bash", "-c", ln.split(";")[0]], cwd=tmp_path, env=env, capture_output=True,
                            timeout=120).returncode for ln in _idioms()}
    assert {1, 2} <= codes, codes

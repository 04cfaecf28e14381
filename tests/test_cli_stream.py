"""Tables of many rows stream (printed as chunks are computed, ``| head -1`` at once) and fit the terminal:
80 columns drop what cannot fit (said on stderr), 200 show everything; a pseudo-terminal for width and colour."""

from __future__ import annotations

import os
import pty
import re
import struct
import subprocess
import sys
import termios
import time
from fcntl import ioctl
from pathlib import Path

import numpy as np
import pytest
from helpers import golden, run

BIN = Path(sys.executable).parent
SCREW = BIN / "screw"
LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
ANSI = re.compile(r"\x1b\[[0-9;]*m")



def _rows(path: Path, n: int, seed: int = 3) -> Path:
    np.savetxt(path, np.random.default_rng(seed).uniform(LOWER, UPPER, (n, 7)), fmt="%.6f")
    return path


@pytest.mark.parametrize("columns", [80, 200])
def test_fk_input_table_at_80_and_200_columns(columns, tmp_path):
    r = run("fk", "panda", "--input", _rows(tmp_path / "q.txt", 4), env={"COLUMNS": str(columns)})
    assert r.exit_code == 0, r.stderr
    assert max(len(ln) for ln in r.stdout.splitlines()) <= columns
    golden(f"fk_panda_input_{columns}.txt", r.stdout)
    assert ("roll, pitch, yaw" in r.stderr or "roll (rad)" in r.stderr) == (columns == 80)
    assert ("yaw (rad)" in r.stdout) == (columns == 200)


@pytest.mark.parametrize("columns", [80, 200])
def test_singular_input_table_folds_the_cases_column(columns, tmp_path):
    f = tmp_path / "q.txt"
    f.write_text("0 -1.57 1.2 0 0 0\n0.3 -1.2 1.4 -0.5 0.8 0.2\n")
    r = run("singular", "ur5", "--input", f, env={"COLUMNS": str(columns)})
    assert max(len(ln) for ln in r.stdout.splitlines()) <= columns
    golden(f"singular_ur5_input_{columns}.txt", r.stdout)
    cases = "parallel_axes (shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_3_joint)"
    assert (cases in r.stdout) == (columns == 200)  # at 80 it folds onto continuation lines, never cut
    assert " ".join(r.stdout.split()).count("wrist_3_joint)") == 1


@pytest.mark.slow  # a real process
@pytest.mark.skipif(not SCREW.exists(), reason="console script not installed")
def test_the_first_row_arrives_while_the_rest_is_computed(tmp_path):
    rows = _rows(tmp_path / "q.txt", 80_000)
    env = {**os.environ, "NO_COLOR": "1"}
    subprocess.run([str(SCREW), "fk", "panda", "--home", "--json"], env=env, capture_output=True, timeout=60)
    p = subprocess.Popen([str(SCREW), "fk", "panda", "--input", str(rows)], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, env=env)
    header = p.stdout.readline()
    p.stdout.readline()  # the rule
    first = p.stdout.readline()
    running = p.poll() is None
    p.stdout.close()
    assert p.wait(timeout=60) == 141
    assert header.split()[:2] == [b"line", b"x"] and first.split()[0] == b"1"
    assert running, "the first row came only after all 80,000 were computed"


def _on_a_terminal(args, columns: int, env=None, timeout=60) -> str:
    """Run screw with stdout and stderr on a pseudo-terminal of ``columns`` columns; what it wrote."""
    master, slave = pty.openpty()
    ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 50, columns, 0, 0))
    full = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "COLUMNS", "FORCE_COLOR")}
    full |= {"TERM": "xterm-256color", **(env or {})}
    p = subprocess.Popen([str(SCREW), *map(str, args)], stdin=subprocess.DEVNULL, stdout=slave, stderr=slave,
                         env=full)
    os.close(slave)
    out = b""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            chunk = os.read(master, 65536)
        except OSError:
            break
        if not chunk:
            break
        out += chunk
    p.wait(timeout=timeout)
    os.close(master)
    return out.decode(errors="replace").replace("\r\n", "\n")


@pytest.mark.slow  # real processes at a terminal
@pytest.mark.skipif(not SCREW.exists(), reason="console script not installed")
def test_a_terminal_gets_colour_and_its_width_no_color_gets_neither_escape(tmp_path):
    f = tmp_path / "q.txt"
    f.write_text("0 -1.57 1.2 0 0 0\n0.3 -1.2 1.4 -0.5 0.8 0.2\n0 -1.0472 0.00001745 -1.5708 1.5708 0\n")
    out = _on_a_terminal(["singular", "ur5", "--input", f], 80)
    assert ANSI.search(out), out
    plain = ANSI.sub("", out)
    assert max(len(ln) for ln in plain.splitlines() if not ln.startswith("screw: ")) <= 80  # one-line messages aside
    assert "regular (close)" in plain and "singular" in plain
    out = _on_a_terminal(["singular", "ur5", "--input", f], 80, env={"NO_COLOR": "1"})
    assert not ANSI.search(out) and "regular (close)" in out
    wide = _on_a_terminal(["fk", "panda", "--input", _rows(tmp_path / "p.txt", 3)], 200)
    assert "yaw (rad)" in ANSI.sub("", wide)


@pytest.mark.slow  # every robot
@pytest.mark.parametrize("columns", [80, 200])
def test_robots_fits_the_terminal_and_says_what_works(columns):
    r = run("robots", env={"COLUMNS": str(columns)})
    assert r.exit_code == 0
    lines = r.stdout.splitlines()
    assert max(len(ln) for ln in lines) <= columns
    assert ("source" in lines[0]) == (columns >= 120)
    text = " ".join(r.stdout.split())
    assert "talos_left_arm 6 6R" in text  # computed: the table's own words said 7R
    assert re.search(r"iris - - (example-robot-data )?3DR Iris quadrotor with fixed rotors; no default chain: several "
                     r"possible tips", text), text


@pytest.mark.slow  # every robot
def test_robots_json_descriptions_are_computed():
    import json

    rows = {r["name"]: r for r in json.loads(run("robots", "--json").stdout)["robots"]}
    assert rows["talos_left_arm"]["kinds"] == "6R" and rows["talos_left_arm"]["joints"] == 6
    assert rows["stanford"]["description"] == "MLS Example 3.9 Stanford arm, RRPRRR"
    assert rows["iris"]["loads"] is False and rows["iris"]["joints"] is None
    assert "several possible tips" in rows["iris"]["description"]
    assert all(r["loads"] == (r["joints"] is not None) for r in rows.values())

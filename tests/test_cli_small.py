"""The small things a user trips over (#12): an option without its value, a directory or file named like a robot,
a URDF awaited from a terminal, output that cannot be written, colour only where it carries meaning."""

from __future__ import annotations

import json
import os
import pty
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from conftest import BUNDLED

from screwcli.cli import cli

SCREW = str(Path(sys.executable).parent / "screw")
ENV = dict(os.environ)


def run(*args, env=None):
    r = CliRunner().invoke(cli, list(args), env=env)
    return r.exit_code, r.stdout, r.stderr


def test_an_option_missing_its_value_says_so_in_clicks_words():
    code, out, err = run("fk", "ur5", "0", "0", "0", "0", "0", "0", "--tip")
    assert code == 2 and out == ""
    assert err == "screw: error: Option '--tip' requires an argument; see 'screw fk --help'\n"


def test_a_directory_does_not_hide_a_robot_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ur5").mkdir()
    code, out, err = run("fk", "ur5", "--home", "--json")
    assert code == 0 and err == "" and json.loads(out)["robot"] == "ur5"


def test_a_file_that_hides_a_robot_name_is_announced(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(BUNDLED / "planar_2r.urdf", tmp_path / "panda")
    code, out, err = run("fk", "panda", "--home", "--json")
    assert code == 0 and json.loads(out)["joints"] == ["shoulder", "elbow"]  # the file was read, not the Panda
    assert err.startswith("screw: warning: 'panda' is the file ") and "not the robot name panda" in err


@pytest.mark.slow  # a real process writing to /dev/full
def test_output_that_cannot_be_written_is_one_line_and_exit_2():
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    with open("/dev/full", "w") as full:
        r = subprocess.run([SCREW, "fk", "ur5", "--home"], stdout=full, stderr=subprocess.PIPE, text=True, env=ENV,
                           timeout=60)
    assert r.returncode == 2
    assert r.stderr == "screw: error: cannot write the output: No space left on device\n"


def _at_a_terminal(args, env, stdin_too=False):
    """Run ``screw args`` with stderr (and optionally stdin) on a pseudo-terminal; what the terminal shows."""
    master, slave = pty.openpty()
    p = subprocess.Popen([SCREW, *args], stdin=slave if stdin_too else subprocess.DEVNULL,
                         stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    if stdin_too:
        os.write(master, b"\x04")  # Ctrl-D: the end of an empty URDF
    p.wait(timeout=60)
    seen = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO once the child has closed its end
            break
        if not chunk:
            break
        seen += chunk
    os.close(master)
    return p.returncode, seen.decode()


@pytest.mark.slow  # real processes at a terminal
def test_errors_are_red_at_a_terminal_and_plain_with_no_color_or_piped():
    env = {k: v for k, v in ENV.items() if k != "NO_COLOR"}
    code, seen = _at_a_terminal(["fk", "no-such-robot"], env)
    assert code == 2 and "\x1b[31m" in seen and "error:" in seen
    code, seen = _at_a_terminal(["fk", "no-such-robot"], dict(env, NO_COLOR="1"))
    assert code == 2 and "\x1b[" not in seen and seen.startswith("screw: error: ")
    r = subprocess.run([SCREW, "fk", "no-such-robot"], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 2 and "\x1b[" not in r.stderr and r.stderr.startswith("screw: error: ")


@pytest.mark.slow  # a real process on a pseudo-terminal
def test_a_urdf_awaited_from_a_terminal_is_announced():
    code, seen = _at_a_terminal(["info", "-"], dict(ENV, NO_COLOR="1"), stdin_too=True)
    assert code == 2
    assert "screw: reading a URDF from standard input (end it with Ctrl-D)" in seen
    assert "screw: error: <stdin>: empty input" in seen

"""A reader that goes away (``| true``, ``| head -c 1``) ends every command in every format with exit 141 and
nothing on stderr, never 1 (a "no") nor 2; an output that was closed or cannot be written is exit 2 with one
line. Real pipes in real processes; the race differs run to run, so each case runs a few times."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # every case is real processes and pipes (make test-fast leaves it out)

HERE = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent
SCREW = BIN / "screw"

SINGULAR_POSE = ["0.3", "-1.2", "1.4", "-0.5", "0.8", "0.2"]  # a regular pose of the UR5: a broken pipe is no "no"
COMMANDS = {
    "robots": ["robots"],
    "info": ["info", "ur5"],
    "check": ["check", "ur5"],
    "fk": ["fk", "ur5", "--home"],
    "jacobian": ["jacobian", "ur5", "--home"],
    "singular": ["singular", "ur5", *SINGULAR_POSE],
    "scan": ["scan", "planar_2r", "--samples", "64"],
    "diff": ["diff", "ur5", "ur5"],  # the same: exit 0 unless the pipe breaks
    "ik": ["ik", "ur5", "--position", "0.3", "0.2", "0.4", "--rpy", "3.14159", "0", "1.5708"],
}
ROUNDS = 2
FORMATS = {"table": [], "json": ["--json"], "csv": ["--csv"]}
GITHUB = ("check", "diff", "singular", "scan", "ik")  # the commands with --format github
OTHERS = [["--help"], ["--version"], ["fk", "--help"], ["export", "ur5", "--format", "mr"],
          ["export", "ur5", "--format", "json"], ["export", "ur5", "--format", "python"]]


def matrix() -> list[list[str]]:
    cases = [args + flag for args in COMMANDS.values() for flag in FORMATS.values()]
    cases += [COMMANDS[name] + ["--format", "github"] for name in GITHUB if _has_github(name)]
    return cases + OTHERS


def _has_github(name: str) -> bool:
    from click.testing import CliRunner

    from screwcli.cli import cli

    out = CliRunner().invoke(cli, [name, "--help"], terminal_width=200).output
    return "github" in out


@pytest.fixture(scope="module")
def env():
    return {**os.environ, "NO_COLOR": "1", "COLUMNS": "80",
            "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}"}


def test_every_command_and_format_exits_141_quietly_on_a_closed_pipe(env):
    cases = matrix()
    assert len(cases) >= 33 and sum(c[-2:] == ["--format", "github"] for c in cases) == len(GITHUB)
    # every case ROUNDS times with each reader; robots (0.8 s a run: it reads every robot) once
    jobs = [(argv, 1 if argv[0] == "robots" else ROUNDS) for argv in cases]
    out = subprocess.run([sys.executable, str(HERE / "pipe_harness.py")], input=json.dumps(jobs), env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    results = json.loads(out.stdout)
    assert len(results) == 2 * sum(rounds for _, rounds in jobs)
    bad = [(" ".join(r["argv"]), r["mode"], r["code"], r["stderr"][-300:]) for r in results
           if r["code"] not in (0, 141) or r["stderr"]]
    assert not bad, bad
    # the race: a reader that closes at once mostly beats the first write, so most runs see the closed pipe
    assert sum(r["code"] == 141 for r in results) > len(results) // 3


@pytest.mark.skipif(not SCREW.exists(), reason="console script not installed")
@pytest.mark.parametrize("line", [
    "screw --help | true", "screw --version | head -c 1", "screw fk ur5 --home | true",
    "screw singular ur5 " + " ".join(SINGULAR_POSE) + " | head -c 1", "screw robots --csv | true",
])
def test_the_console_script_in_a_shell_pipeline(line, env):
    for _ in range(2):
        out = subprocess.run(["bash", "-c", line + "; exit ${PIPESTATUS[0]}"], env=env, capture_output=True,
                             text=True, timeout=120)
        assert out.returncode in (0, 141) and not out.stderr, (line, out.returncode, out.stderr)


@pytest.mark.skipif(not SCREW.exists(), reason="console script not installed")
@pytest.mark.parametrize("redirect", [">&-", "1</dev/null", ">/dev/full"])
@pytest.mark.parametrize("args", [["fk", "ur5", "--home"], ["fk", "ur5", "--home", "--json"], ["--help"]])
def test_an_output_that_cannot_be_written_is_one_line_exit_2(args, redirect, env):
    if redirect == ">/dev/full" and not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    out = subprocess.run(["bash", "-c", f"screw {' '.join(args)} {redirect}"], env=env, capture_output=True,
                         text=True, timeout=120)
    lines = out.stderr.splitlines()
    assert out.returncode == 2 and len(lines) == 1, (out.returncode, out.stderr)
    assert lines[0].startswith("screw: error: ") and "output" in lines[0]

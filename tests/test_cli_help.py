"""Help with a worked example for every command, the README, cheap start-up, colour, and shell completion."""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import run

import screwcli
from screwcli.cli import COMMANDS as REGISTRY
from screwcli.cli import cli, results
from screwcli.cli.options import complete_link, complete_robot
from screwcli.cli.render.table import TableRenderer

REPO = Path(__file__).resolve().parent.parent
COMMANDS = ["robots", "info", "check", "fk", "jacobian", "singular", "scan", "diff", "ik", "draw", "export"]



def python(code: str, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                          env={**os.environ, **(env or {})})


def test_the_commands_are_the_contracts():
    assert cli.list_commands(None) == COMMANDS


@pytest.mark.parametrize("command", COMMANDS)
def test_the_group_lists_each_command_by_the_first_line_of_its_help(command):
    cmd = cli.get_command(None, command)
    assert cmd.name == command
    assert cmd.help.strip().splitlines()[0] == REGISTRY[command][1]


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help_with_a_worked_example(command):
    r = run(command, "--help")
    assert r.exit_code == 0
    assert "Example:" in r.stdout
    example = r.stdout.split("Example:", 1)[1]
    assert re.search(rf"^\s+screw {command}\b", example, re.M), example
    assert run(command, "-h").stdout == r.stdout


def test_group_help_lists_every_command_in_order():
    out = run("--help").stdout
    listed = re.findall(r"^  (\w+)\s", out.split("Commands:", 1)[1], re.M)
    assert listed == COMMANDS


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_is_in_the_readme(command):
    readme = REPO / "README.md"
    assert readme.exists(), "README.md is written by the lead at the end"
    assert f"screw {command}" in readme.read_text()


def test_help_imports_no_command_and_neither_yourdfpy_nor_rich_nor_numpy():
    code = """
import sys
from screwcli.cli import cli
cli.main(["--help"], standalone_mode=False)
cli.main([], standalone_mode=False)
heavy = [m for m in ("yourdfpy", "lxml", "rich.console", "rich.table", "numpy", "trimesh", "screwcli.cli.commands",
                     "screwcli.cli.driver", "screwcli.cli.commands.scan") if m in sys.modules]
print("HEAVY", heavy)
"""
    r = python(code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "HEAVY []"


@pytest.mark.slow  # a real process
def test_a_command_imports_only_its_own_module():
    code = """
import sys
from screwcli.cli import cli
cli.main(["fk", "planar_2r", "0.1", "0.2", "--json"], standalone_mode=False)
print("LOADED", [m for m in ("screwcli.cli.commands.scan", "screwcli.analysis.scan", "rich.console", "yourdfpy")
                 if m in sys.modules])
"""
    r = python(code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "LOADED []"


@pytest.mark.slow  # a real process
def test_the_console_script_runs():
    screw = Path(sys.executable).parent / "screw"
    if not screw.exists():
        pytest.skip("console script not installed")
    r = subprocess.run([str(screw), "fk", "planar_2r", "0", "-0.5", "--json"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0 and r.stdout.startswith('{"robot": "planar_2r"')
    r = subprocess.run([str(screw), "fk", "planar_2r", "0"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("screw: error: expected 2")


def test_colour_on_a_terminal_and_none_when_piped_or_no_color(monkeypatch):
    chain = screwcli.load("planar_2r")
    res = results.fk(chain, results.Batch(results.Header.of(chain), chain.zero()[None], (), 0, True))

    def render(env):
        for k in ("NO_COLOR", "FORCE_COLOR", "TERM"):
            monkeypatch.delenv(k, raising=False)
        for k, v in env.items():
            monkeypatch.setenv(k, v)
        out = io.StringIO()
        TableRenderer(out).render(res)
        return out.getvalue()

    assert "\x1b[" in render({"FORCE_COLOR": "1", "TERM": "xterm-256color"})  # a terminal
    assert "\x1b[" not in render({})  # a StringIO is no terminal: piped
    assert "\x1b[" not in render({"FORCE_COLOR": "1", "TERM": "xterm-256color", "NO_COLOR": "1"})


def test_completion_of_robot_names_and_links():
    names = [c.value for c in complete_robot(None, None, "pan")]
    assert "panda" in names and all(n.startswith("pan") for n in names)
    ctx = cli.make_context("screw", ["fk", "panda"], resilient_parsing=True)
    sub = cli.get_command(ctx, "fk").make_context("fk", ["panda"], parent=ctx, resilient_parsing=True)
    assert complete_link(sub, None, "panda_h") == ["panda_hand", "panda_hand_tcp"]
    sub = cli.get_command(ctx, "fk").make_context("fk", ["no-such-robot"], parent=ctx, resilient_parsing=True)
    assert complete_link(sub, None, "") == []


@pytest.mark.slow  # real processes: click's completion as a shell asks for it
def test_completion_through_clicks_mechanism():
    screw = Path(sys.executable).parent / "screw"
    if not screw.exists():
        pytest.skip("console script not installed")
    env = {**os.environ, "_SCREW_COMPLETE": "bash_complete", "COMP_WORDS": "screw fk panda --tip panda_h",
           "COMP_CWORD": "4"}
    r = subprocess.run([str(screw)], capture_output=True, text=True, timeout=60, env=env)
    assert "plain,panda_hand" in r.stdout.splitlines()

"""The crash classes of #22 item 4, each a family: a chain without variables in every command and option, draw
with degenerate geometry, and file names that cannot be reached (too long, a symlink loop, no permission).

Every case ends with exit 0 or 1 and an answer, or exit 2 and one ``screw: error:`` line that says why; never
"(this is a bug)", never a numpy or matplotlib warning (the warnings filter makes any warning an error).
"""

from __future__ import annotations

import errno
import os

import pytest
from click.testing import CliRunner

from screwcli.cli import cli

pytestmark = pytest.mark.filterwarnings("error")

FIXED = """<robot name="fixed"><link name="a"/><link name="b"/>
<joint name="f" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/></joint></robot>"""


def _two(xyz2: str = "0 0 0", kind2: str = "revolute") -> str:
    lim = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    return (f'<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
            f'<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{lim}</joint>'
            f'<joint name="j2" type="{kind2}"><parent link="b"/><child link="c"/><origin xyz="{xyz2}"/>'
            f'<axis xyz="0 0 1"/>{lim}</joint></robot>')


def invoke(*args):
    res = CliRunner().invoke(cli, [str(a) for a in args], env={"COLUMNS": "80"})
    assert "this is a bug" not in res.output and "Traceback" not in res.output, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    return res


def one_error(res, *words) -> str:
    lines = res.stderr.splitlines()
    assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("screw: error: "), res.output
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


@pytest.fixture
def fixed(tmp_path):
    p = tmp_path / "fixed.urdf"
    p.write_text(FIXED)
    return p


# ---------------------------------------------------------------------------------------------- no variables
NO_VARIABLES = [
    ["info"], ["info", "--json"], ["info", "--csv"], ["info", "--dot"], ["fk"], ["fk", "--home"], ["fk", "--json"],
    ["fk", "--csv"], ["jacobian"], ["jacobian", "--csv"], ["jacobian", "--frame", "body", "--json"], ["singular"],
    ["singular", "--json"], ["export"], ["export", "--format", "python"], ["export", "--format", "json"],
    ["ik", "--position", "0", "0", "1", "--position-only"], ["ik", "--position", "0", "0", "1", "--rpy", "0", "0", "0"],
    ["ik", "--position", "0", "0", "1", "--rpy", "0", "0", "0", "--all"],
    ["ik", "--position", "0", "0", "1", "--rpy", "0", "0", "0", "--all", "--json"],
    ["ik", "--position", "0", "0", "2", "--position-only", "--all"],
    ["ik", "--position", "0", "0", "1", "--rpy", "0", "0", "0", "--restarts", "3", "--csv"],
]


@pytest.mark.parametrize("args", NO_VARIABLES, ids=" ".join)
def test_a_chain_without_variables_answers(fixed, args):
    res = invoke(args[0], fixed, *args[1:])
    assert res.exit_code in (0, 1), res.output
    assert res.stdout


def test_a_chain_without_variables_solves_its_one_pose(fixed):
    assert invoke("ik", fixed, "--position", "0", "0", "1", "--rpy", "0", "0", "0", "--all").exit_code == 0
    assert invoke("ik", fixed, "--position", "0", "0", "2", "--rpy", "0", "0", "0", "--all").exit_code == 1


@pytest.mark.parametrize("args", [["scan"], ["scan", "--plot", "x.png"], ["scan", "--json"]], ids=" ".join)
def test_a_chain_without_variables_has_nothing_to_scan(fixed, tmp_path, args):
    one_error(invoke(args[0], fixed, *[str(tmp_path / a) if a.endswith(".png") else a for a in args[1:]]),
              "no joints", "nothing to scan")


@pytest.mark.slow  # pictures drawn
@pytest.mark.parametrize("extra", [[], ["--ellipsoid", "linear"], ["--ellipsoid", "angular"]], ids=str)
@pytest.mark.parametrize("suffix", ["png", "svg"])
def test_draw_a_chain_without_variables(fixed, tmp_path, extra, suffix):
    out = tmp_path / f"f.{suffix}"
    assert invoke("draw", fixed, "-o", out, *extra).exit_code == 0 and out.stat().st_size > 0


def test_diff_of_chains_without_variables(fixed, tmp_path):
    other = tmp_path / "other.urdf"
    other.write_text(FIXED.replace("0 0 1", "0 0 2"))
    assert invoke("diff", fixed, fixed).exit_code == 0
    assert invoke("diff", fixed, other).exit_code == 1


# ---------------------------------------------------------------------------------------------- draw
DEGENERATE = {
    "all points equal": _two(),  # every link origin at the base origin, both axes on one line
    "huge": _two("1e100 0 1e100"),
    "tiny": _two("1e-300 0 0", "prismatic"),
}


@pytest.mark.slow  # pictures drawn
@pytest.mark.parametrize("extra", [[], ["--ellipsoid", "linear"], ["--ellipsoid", "angular"]], ids=str)
@pytest.mark.parametrize("name", DEGENERATE)
def test_draw_degenerate_geometry(tmp_path, name, extra):
    path = tmp_path / "r.urdf"
    path.write_text(DEGENERATE[name])
    for q, suffix in ((["0", "0"], "png"), (["0.5", "1e-300"], "svg")):
        out = tmp_path / f"r.{suffix}"
        res = invoke("draw", path, *q, "-o", out, "--size", "160x120", *extra)
        assert res.exit_code == 0 and out.stat().st_size > 0, res.output


# ---------------------------------------------------------------------------------------------- file names
COMMANDS = [["fk", "{}", "--home"], ["check", "{}"], ["info", "{}"], ["diff", "{}", "panda"],
            ["diff", "panda", "{}"], ["export", "{}"], ["draw", "{}", "--home", "-o", "x.png"]]


def _regular(tmp_path):
    p = tmp_path / "file.urdf"
    p.write_text(FIXED)
    return p


def _names(tmp_path):
    loop = tmp_path / "loop.urdf"
    os.symlink(tmp_path / "loop2.urdf", loop)
    os.symlink(loop, tmp_path / "loop2.urdf")
    return {
        "a 300-byte name": ("x" * 300 + ".urdf", "too long"),
        "a 6000-byte path": ("/".join(["d" * 200] * 30) + ".urdf", "too long"),
        "a symlink loop": (str(loop), "loop of symbolic links"),
        "a path through a file": (str(_regular(tmp_path) / "x.urdf"), "no such file"),
    }


@pytest.mark.parametrize("args", COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_unreachable_file_names(tmp_path, args):
    for label, (name, reason) in _names(tmp_path).items():
        line = one_error(invoke(*(a.format(name) for a in args)), reason)
        assert len(line) < 400, (label, line)  # a long name is shortened in the message


def test_permission_denied(tmp_path, monkeypatch):
    """EACCES (as root, permissions do not stop reads, so the system call is made to fail as it would)."""
    path = tmp_path / "secret" / "r.urdf"
    real = os.stat

    def stat(p, *a, **kw):
        if str(p).startswith(str(tmp_path / "secret")):
            raise PermissionError(errno.EACCES, "Permission denied", str(p))
        return real(p, *a, **kw)

    monkeypatch.setattr(os, "stat", stat)
    for args in COMMANDS[:5]:
        one_error(invoke(*(a.format(path) for a in args)), "permission denied")

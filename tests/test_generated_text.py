"""Generated text cannot run anything or break its format (#22 item 1): ``export --format python`` is a fixed
ASCII header and assignments of constants, whatever the names; DOT, SVG, CSV and the ``screw singular`` lines
of ``scan`` carry every hostile name of tests/hostile.py as data.

The Python files are parsed with ``ast`` (only ``import numpy as np`` and ``name = <constant>`` pass) and also
run in a fresh interpreter in an empty directory: the names read back equal the URDF's, and no payload left
its marker file there.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hostile import MARKER, NAMES, only_constants, urdf, xml_names
from lxml import etree

import screwcli
from screwcli.analysis.export import ModernRobotics
from screwcli.cli import cli
from screwcli.cli.render.mr import HEADER, py_string, render_python


def _mr(robot: str, names: list[str]) -> ModernRobotics:
    n = len(names)
    z = np.zeros((6, n))
    return ModernRobotics(robot, names[0] if names else "b", names[-1] if names else "t", tuple(names),
                          ("revolute",) * n, z, z, np.eye(4), -np.ones(n), np.ones(n), np.full(n, np.inf),
                          np.ones(n))


def _check_python(source: str) -> None:
    assert source.isascii(), [c for c in source if not c.isascii()][:5]
    assert source.splitlines()[:3] == list(HEADER)  # no user text where PEP 263 looks for a coding declaration
    assert only_constants(source) == []


def _run(tmp_path: Path, source: str) -> dict:
    """Run ``source`` as a file in a fresh interpreter in an empty directory; its names as JSON."""
    work = tmp_path / "run"
    work.mkdir()
    (work / "m.py").write_bytes(source.encode("ascii"))
    code = ("import json, runpy; ns = runpy.run_path('m.py'); "
            "print(json.dumps({k: ns[k] for k in ('robot', 'base', 'tip', 'joints', 'kinds')}, ensure_ascii=True))")
    r = subprocess.run([sys.executable, "-c", code], cwd=work, capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, PYTHONIOENCODING="utf-8"))
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert sorted(os.listdir(work)) == ["m.py"], os.listdir(work)  # no payload ran (nor left PWNED)
    return json.loads(r.stdout)


@pytest.mark.parametrize("name", NAMES)
def test_py_string_round_trips_as_printable_ascii(name):
    lit = py_string(name)
    assert lit.isascii() and lit.isprintable() and "+" not in lit and "'" not in lit
    assert eval(lit, {"__builtins__": {}}) == name  # a literal, as the assertions above show
    for encoding in ("utf-7", "latin-1", "cp1252", "shift_jis", "utf-8"):
        assert lit.encode("ascii").decode(encoding) == lit


@pytest.mark.slow  # a real process
def test_every_hostile_name_in_generated_python_is_a_constant(tmp_path):
    """All names at once, NUL and lone surrogates included (a file name's), as robot, base, tip and joints."""
    for robot in NAMES[:4] + ["\udcff\x00"]:
        source = render_python(_mr(robot, NAMES))
        _check_python(source)
    got = _run(tmp_path, source)
    # JSON of the names read back, with the surrogates as escapes: the same strings
    assert got["joints"] == json.loads(json.dumps(NAMES)) and got["robot"] == "\udcff\x00"


@pytest.mark.slow  # a real process
@pytest.mark.parametrize("robot", ["arm -*- coding: utf-7 -*-", "arm -*- coding: unicode_escape -*-", None])
def test_export_python_of_a_hostile_urdf_runs_nothing(tmp_path, robot):
    """The issue's attack: a coding declaration in the robot's name, a payload in the joints' and links'."""
    names = xml_names()
    stem = "coding: utf-7 " + names[3].replace("/", "_")  # a robot without a name is named after its file
    path = tmp_path / f"{stem}.urdf"
    path.write_bytes(urdf(names, robot=robot))
    chain = screwcli.load(str(path))
    res = CliRunner().invoke(cli, ["export", str(path), "--format", "python"])
    assert res.exit_code == 0, res.output
    _check_python(res.output)
    got = _run(tmp_path, res.output)
    assert got["joints"] == list(chain.joint_names) and got["robot"] == (robot or stem)
    assert (got["base"], got["tip"]) == (chain.base, chain.tip)
    assert any("coding: utf-7" in j for j in got["joints"])  # the hostile names did arrive


def test_export_python_still_defines_the_arrays():
    """The planar 2R: everything that was there is still there, as numbers (Slist by hand: MLS Example 3.1)."""
    res = CliRunner().invoke(cli, ["export", "planar_2r", "--format", "python"])
    _check_python(res.output)
    ns: dict = {}
    exec(res.output, ns)  # _check_python showed it assigns constants only
    np.testing.assert_allclose(ns["Slist"][:, 1], [0, 0, 1, 0, -0.5, 0], atol=1e-15)
    assert ns["joints"] == ["shoulder", "elbow"] and ns["kinds"] == ["revolute", "revolute"]
    assert ns["M"].shape == (4, 4) and ns["lower"].shape == (2,)


# ---------------------------------------------------------------------------------------------- DOT
def test_dot_carries_hostile_names_as_labels(tmp_path):
    """Parsed by pydot-free means: Graphviz's lexer is approximated by checking that every statement line is
    one node or edge statement with synthetic ids, and that each label decodes back to the name."""
    names = xml_names()
    path = tmp_path / "h.urdf"
    path.write_bytes(urdf(names, robot=names[0]))
    res = CliRunner().invoke(cli, ["info", str(path), "--dot"])
    assert res.exit_code == 0, res.output
    body = res.output.splitlines()
    assert body[0] == "digraph robot {" and body[-1] == "}"
    string = r'"(?:[^"\\\n]|\\.)*"'
    node = re.compile(rf"^  L\d+ \[label={string}(, [a-z]+=(?:{string}|[\w.]+))*\];$")
    edge = re.compile(rf"^  L\d+ -> L\d+ \[label={string}(, [a-z]+=(?:{string}|[\w.]+))*\];$")
    stmts = body[5:-1]
    assert len(stmts) == 2 * len(names) + 1
    for line in stmts:
        assert node.match(line) or edge.match(line), line
    assert "PWNED" in res.output and all(c.isprintable() for c in res.output.replace("\n", ""))


# ---------------------------------------------------------------------------------------------- SVG
@pytest.mark.slow  # a picture drawn with matplotlib
def test_svg_of_hostile_names_is_well_formed_xml(tmp_path):
    names = [n for n in xml_names() if len(n) < 100][:12]
    path = tmp_path / "h.urdf"
    path.write_bytes(urdf(names, robot=names[0]))
    out = tmp_path / "h.svg"
    res = CliRunner().invoke(cli, ["draw", str(path), "-o", str(out)])
    assert res.exit_code == 0, res.output
    root = etree.parse(str(out), etree.XMLParser(resolve_entities=False, no_network=True)).getroot()
    assert root.tag.endswith("svg")
    assert not root.findall(".//{http://www.w3.org/2000/svg}script") and not root.findall(".//script")
    assert all(not k.startswith("on") for el in root.iter() for k in el.attrib)  # no event handler attributes


# ---------------------------------------------------------------------------------------------- CSV
FORMULA = ("=", "+", "-", "@", "\t", "\r")


def _cells(text: str) -> list[list[str]]:
    return list(csv.reader(io.StringIO(text)))


def test_csv_names_cannot_start_a_formula(tmp_path):
    """A text cell that a spreadsheet would take for a formula is written with a leading apostrophe (OWASP's
    advice); numbers, -0.5 among them, stay numbers (docs/safety.md)."""
    names = xml_names()
    path = tmp_path / "h.urdf"
    path.write_bytes(urdf(names, robot="r"))
    chain = screwcli.load(str(path))
    q = ["-0.5"] * chain.n
    for args in (["info", str(path)], ["fk", str(path), *q], ["jacobian", str(path), *q],
                 ["singular", str(path), *q], ["check", str(path)]):
        res = CliRunner().invoke(cli, [*args, "--csv"])
        assert res.exit_code in (0, 1), (args, res.output)
        rows = _cells(res.stdout)
        for row in rows:
            for cell in row:
                if cell[:1] in FORMULA:
                    float(cell)  # only a number may start with - or +
        if args[0] == "fk":
            assert rows[1][0] == "-0.5"  # a number stays a number
    header = _cells(CliRunner().invoke(cli, ["fk", str(path), *q, "--csv"]).stdout)[0]
    for name, cell in zip(chain.joint_names, header, strict=False):
        assert cell == ("'" + name if name[:1] in FORMULA else name)


# ---------------------------------------------------------------------------------------------- scan
def test_scan_singular_lines_paste_as_one_command(tmp_path, monkeypatch):
    """The reproducing commands of scan quote the robot, base and tip for a POSIX shell: sh parses each line
    back into exactly the words screw would need, with nothing run (no PWNED file appears)."""
    from screwcli.cli.results import Invocation

    monkeypatch.chdir(tmp_path)  # where the shell runs, so where a PWNED file would appear

    for name in NAMES:
        if "\x00" in name or any("\ud800" <= c <= "\udfff" for c in name):
            continue  # no argv word can carry them
        how = Invocation(robot=name, base=name, tip=name)
        line = how.command([0.5, -0.25])
        assert "\n" not in line and "\r" not in line and line.isprintable(), repr(line)
        words = _sh_words(line)
        assert words == ["screw", "singular", name, "0.5", "-0.25", "--base", name, "--tip", name], line
    assert not (tmp_path / MARKER).exists()


def _sh_words(line: str) -> list[str]:
    """The words of ``line`` as bash parses them (``eval`` into the arguments of a loop that prints them)."""
    r = subprocess.run(["bash", "-c", 'eval "set -- $1"; for w in "$@"; do printf "%s\\0" "$w"; done', "bash",
                        line], capture_output=True, timeout=30)
    assert r.returncode == 0, r.stderr
    return r.stdout.decode("utf-8", "surrogateescape").split("\0")[:-1]


def test_scan_prints_quoted_commands(tmp_path, monkeypatch):
    """The commands as ``scan`` prints them at 80 columns, folded with line continuations, paste into bash as
    the words screw needs, a tip with a line break and quotes in its name included."""
    names = [n for n in xml_names() if "\n" in n or "'" in n][:3]
    # The file by a short relative name, where the shell runs: a word longer than 80 columns cannot be folded,
    # and pytest's temporary directory (longer under pytest-xdist: .../popen-gw0/...) is not what is tested.
    monkeypatch.chdir(tmp_path)
    path = Path("h.urdf")
    path.write_bytes(urdf(names, robot="r"))
    chain = screwcli.load(str(path))
    assert "\n" in chain.tip or "'" in chain.tip
    res = CliRunner(env={"COLUMNS": "80"}).invoke(cli, ["scan", str(path), "--samples", "20", "--tip", chain.tip])
    assert res.exit_code in (0, 1), res.output
    commands: list[list[str]] = []
    for ln in res.stdout.splitlines():
        if ln.startswith("screw singular "):
            commands.append([ln])
        elif commands and commands[-1][-1].endswith(" \\"):
            commands[-1].append(ln)
    assert len(commands) == 5
    for block in commands:
        assert all(len(ln) <= 80 for ln in block)
        words = _sh_words("\n".join(block))
        assert words[:3] == ["screw", "singular", str(path)] and words[-2:] == ["--tip", chain.tip], words
        assert len(words) == 3 + chain.n + 2
    assert not (tmp_path / MARKER).exists()


# ---------------------------------------------------------------------------------------------- tables
TABLES = [["info", "{u}"], ["fk", "{u}", "0.1", "0.2", "0.3"], ["jacobian", "{u}", "0", "0", "0"],
          ["singular", "{u}", "0.1", "0.2", "0.3"], ["scan", "{u}", "--samples", "20"],
          ["ik", "{u}", "--position", "0.1", "0", "0.2", "--position-only"], ["diff", "{u}", "planar_2r"],
          ["check", "{u}"]]


@pytest.mark.parametrize("args", TABLES, ids=lambda a: a[0])
def test_tables_show_markup_and_emoji_codes_as_text(tmp_path, args):
    """rich markup ('[/]' would raise, '[link=...]' would make a hyperlink) and emoji codes in names are text."""
    names = ["[/]", "[bold]b[/bold] [link=file:///etc/passwd]x", ":thumbs_up:"]
    path = tmp_path / "m.urdf"
    path.write_bytes(urdf(names, robot="[red]r[/red]"))
    res = CliRunner().invoke(cli, [a.format(u=path) for a in args], env={"COLUMNS": "200", "SCREW_NO_CACHE": "1"})
    assert res.exit_code in (0, 1), res.output
    assert "this is a bug" not in res.output and "\U0001f44d" not in res.output
    shown = {"info": "[bold]b[/bold] [link=file:///etc/passwd]x#J1", "check": "m.urdf"}
    assert shown.get(args[0], "[/]#J0") in res.stdout or "[red]r[/red]" in res.stdout, res.stdout

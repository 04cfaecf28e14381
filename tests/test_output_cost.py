"""Output at a sane cost (#22 item 5): the ``--input`` Jacobian tables are made as text, and must be what rich
would print (rich is the oracle here); a picture of a robot whose names the font lacks says so in one line.

The cost itself is measured by tests/benchmarks/bench_input.py (a program, not a test: tests never fail on
time); docs/performance.md has its figures.
"""

from __future__ import annotations

import io
import random

import numpy as np
import pytest
from click.testing import CliRunner
from rich.console import Console

from screwcli.cli import cli
from screwcli.cli.render.table import TableRenderer


def _rich(renderer: TableRenderer, table) -> str:
    with renderer.console.capture() as cap:
        renderer.print(table)
    return cap.get()


@pytest.mark.parametrize("seed", range(30))
def test_text_tables_are_what_rich_prints(seed):
    rng = random.Random(seed)
    r = TableRenderer(console=Console(file=io.StringIO(), width=rng.choice([40, 80, 120]), color_system=None,
                                      highlight=False, soft_wrap=False))
    k = rng.randrange(1, 8)
    words = ["", "vx", "joint", "panda_joint1", "a" * rng.randrange(1, 40), "-0.0001", "12345.6789", "x y"]
    columns = [rng.choice(words) for _ in range(k)]
    rows = [[rng.choice(words) for _ in range(k)] for _ in range(rng.randrange(0, 7))]
    numeric_from = rng.randrange(0, k + 1)
    t = r._table(*columns, numeric_from=numeric_from)
    for row in rows:
        t.add_row(*row)
    assert r._text_table(columns, rows, numeric_from) == _rich(r, t)
    assert r._text_width(columns, rows) == r._width_of(t)


def _expected(robot: str, rows: np.ndarray, width: int) -> str:
    """The --input Jacobian output made table by table with rich, as the single-configuration path does."""
    import screwcli

    chain = screwcli.load(robot)
    r = TableRenderer(console=Console(file=io.StringIO(), width=width, color_system=None, highlight=False,
                                      soft_wrap=False))
    out = []
    for i, q in enumerate(rows):
        J = chain.jacobian(q, "spatial")
        t = r._table("", *chain.joint_names)
        for k, name in enumerate(["vx", "vy", "vz", "wx", "wy", "wz"]):
            t.add_row(name, *(r.num(x) for x in J[k]))
        caption = f"line {i + 1}: spatial Jacobian, one column per joint rate (per rad or m)"
        tables = [t]
        if r._width_of(t) > width:
            caption = f"line {i + 1}: spatial Jacobian, transposed to fit: one row per joint rate (per rad or m)"
            tables = [_per_joint(r, chain.joint_names, J, range(6))]
            if r._width_of(tables[0]) > width:  # in two halves, each as wide as it needs (no number cut short)
                tables = [_per_joint(r, chain.joint_names, J, range(3)), "", _per_joint(r, chain.joint_names, J,
                                                                                         range(3, 6))]
        with r.console.capture() as cap:
            r.print(caption, *tables, "")
        out.append(cap.get())
    return "".join(out)


def _per_joint(r, joints, J, rows):
    names = ["vx", "vy", "vz", "wx", "wy", "wz"]
    t = r._table("joint", *(names[k] for k in rows))
    for j, name in enumerate(joints):
        t.add_row(name, *(r.num(J[k, j]) for k in rows))
    return t


@pytest.mark.parametrize("width", [40, 80, 120])
@pytest.mark.parametrize("robot", ["panda", "hextilt", "planar_2r"])
def test_input_jacobian_tables_equal_the_rich_tables(tmp_path, robot, width):
    import screwcli

    n = screwcli.load(robot).n
    rows = np.random.default_rng(width).uniform(-1, 1, (3, n))
    path = tmp_path / "q.txt"
    np.savetxt(path, rows, fmt="%.6f")
    res = CliRunner().invoke(cli, ["jacobian", robot, "--input", str(path)],
                             env={"COLUMNS": str(width), "NO_COLOR": "1"})
    assert res.exit_code == 0, res.output
    assert res.stdout == _expected(robot, np.loadtxt(path, ndmin=2), width)


CJK = """<robot name="\u4e2d\u6587"><link name="\u5e95\u5ea7"/><link name="\u624b"/>
<joint name="\u5173\u8282" type="revolute"><parent link="\u5e95\u5ea7"/><child link="\u624b"/><origin xyz="0.2 0 0.3"/>
<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.slow  # pictures drawn
@pytest.mark.parametrize("args", [["draw", "{u}", "0.1", "-o", "{d}/c.png"], ["draw", "{u}", "0.1", "-o", "{d}/c.svg"],
                                  ["scan", "{u}", "--samples", "30", "--plot", "{d}/s.png"]], ids=lambda a: a[-1][-5:])
def test_missing_glyphs_are_one_warning(tmp_path, args):
    urdf = tmp_path / "cjk.urdf"
    urdf.write_text(CJK, encoding="utf-8")
    res = CliRunner().invoke(cli, [a.format(u=urdf, d=tmp_path) for a in args])
    assert res.exit_code == 0, res.output
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("screw: warning: the picture's font"), lines
    assert "7 characters" in lines[0] and "\u5173" in lines[0]  # 中文 底座 手 关节

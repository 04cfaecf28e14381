"""The renderers without the CLI, and whole table outputs (renderer and CLI) against golden files.

Tables are rendered into a fixed-width, colourless console, so the snapshots do not drift with the terminal.
Regenerate with ``SCREW_UPDATE_GOLDEN=1 pytest tests/test_cli_render.py``, then read ``git diff tests/golden``:
a golden file changes only when the new output is the intended one.
"""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest
from helpers import golden, run
from rich.console import Console

import screwcli
from screwcli.analysis import validate
from screwcli.analysis.scan import Measure
from screwcli.cli import render, results
from screwcli.cli.render.csvout import cell
from screwcli.cli.render.jsonout import clean, dumps
from screwcli.cli.render.table import TableRenderer


def table(result, **kw) -> str:
    """Render with a fixed-width colourless console, as the tests of rich itself do."""
    out = io.StringIO()
    r = TableRenderer(precision=kw.pop("precision", 4), deg=kw.pop("deg", False),
                      console=Console(file=out, width=100, color_system=None, highlight=False))
    for res in result if isinstance(result, list) else [result]:
        r.render(res)
    r.close()
    return out.getvalue()


def batch(chain, q, single=True, lines=()):
    q = np.atleast_2d(np.asarray(q, dtype=float))
    return results.Batch(results.Header.of(chain), q, tuple(lines), 0, single)


@pytest.fixture(scope="module")
def scara():
    return screwcli.load("scara")


@pytest.fixture(scope="module")
def elbow():
    return screwcli.load("elbow")


# ---------------------------------------------------------------------------------------------- tables
def test_fk_table(scara):
    golden("fk_scara.txt", table(results.fk(scara, batch(scara, [0.3, -0.7, 1.1, -0.2]))))


def test_fk_table_in_degrees(scara):
    q = np.array([np.pi / 2, -np.pi / 4, 0.0, -0.1])
    golden("fk_scara_deg.txt", table(results.fk(scara, batch(scara, q)), deg=True, precision=2))


def test_fk_batch_table_spans_chunks(scara):
    q = np.array([[0, 0, 0, 0], [0.3, -0.7, 1.1, -0.2], [1, 1, 1, -0.1]], dtype=float)
    parts = [results.fk(scara, results.Batch(results.Header.of(scara), q[:2], (2, 3), 0, False)),
             results.fk(scara, results.Batch(results.Header.of(scara), q[2:], (5,), 2, False))]
    golden("fk_scara_batch.txt", table(parts))


def test_jacobian_table(scara):
    golden("jacobian_scara_body.txt", table(results.jacobian(scara, batch(scara, [0.3, -0.7, 1.1, -0.2]), "body")))


def test_singular_tables(elbow):
    golden("singular_elbow_home.txt", table(results.singular(elbow, batch(elbow, np.zeros(6)), None, Measure())))
    q = np.array([[0, 0, 0, 0, 0, 0], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]])
    golden("singular_elbow_batch.txt", table(results.singular(elbow, batch(elbow, q, False, (1, 2)), None,
                                                              Measure())))


def test_info_table(scara):
    golden("info_scara.txt", table(results.info(scara)))


def test_info_table_with_mimic_and_tree():
    chain = screwcli.load("panda", tip="panda_rightfinger")  # by name: no machine-dependent path in the title
    golden("info_panda_rightfinger.txt", table(results.info(chain), deg=True))


def test_check_table():
    rep = validate.CheckReport("robot.urdf", "r", (
        validate.Finding("error", "refused", "robot.urdf: joint 'j' has a zero axis", joint="j"),
        validate.Finding("warning", "unreachable", "link 'x' is not reachable from the root 'a'", link="x"),
    ), (("a", "b"),))
    golden("check_errors.txt", table(results.CheckResult(rep)))


def test_robots_table():
    rows = (results.RobotRow("scara", 4, "tool", "bundled", "MLS Example 3.1 SCARA", "/r/scara.urdf"),
            results.RobotRow("hand", None, None, "example-robot-data", "a hand with many tips", "/r/hand.urdf"))
    golden("robots.txt", table(results.RobotsResult(rows)))


def test_number_formatting():
    r = TableRenderer(console=Console(file=io.StringIO()), precision=3)
    assert r.num(-1e-20) == "0.000"  # no "-0.000"
    assert r.num(-0.0) == "0.000"
    assert r.num(math.inf) == "inf" and r.num(-math.inf) == "-inf"
    assert r.num(None) == "-"
    assert r.num(1.23456) == "1.235"
    r.deg = True
    assert r.angle(math.pi) == "180.000" and r.value(0.5, "prismatic") == "0.500"


# ---------------------------------------------------------------------------------------------- CLI, whole output
CLI_GOLDEN = [
    ("cli_fk_ur5.txt", ["fk", "ur5", "0", "-1.57", "1.2", "0", "0", "0"]),
    ("cli_jacobian_ur5_hybrid.txt", ["jacobian", "ur5", "0", "-1.57", "1.2", "0", "0", "0", "--frame", "hybrid"]),
    ("cli_singular_ur5.txt", ["singular", "ur5", "0", "-1.57", "1.2", "0", "0", "0"]),
    ("cli_info_planar_2r.txt", ["info", "planar_2r", "--precision", "2"]),
]


@pytest.mark.parametrize("name, args", CLI_GOLDEN, ids=[n for n, _ in CLI_GOLDEN])
def test_cli_tables(name, args):
    r = run(*args)
    assert r.exit_code in (0, 1), r.stderr
    assert "\x1b[" not in r.stdout  # piped: no colour codes
    golden(name, r.stdout)


def test_cli_batch_table():
    r = run("singular", "elbow", "--input", "-", input="0 0 0 0 0 0\n0.1 0.2 0.3 0.4 0.5 0.6\n")
    assert r.exit_code == 1
    golden("cli_singular_elbow_batch.txt", r.stdout)


# ---------------------------------------------------------------------------------------------- json, csv
def test_json_renderer_has_no_non_finite_numbers(scara):
    out = io.StringIO()
    render.get("json", out).render(results.info(scara))
    obj = json.loads(out.getvalue(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert obj["moving_joints"][3]["pitch"] is None
    assert clean({"a": [1.0, math.inf, -math.inf, math.nan], "b": np.array([0.5])}) == {"a": [1.0, None, None, None],
                                                                                         "b": [0.5]}


def test_json_fast_path_falls_back_to_null_for_non_finite():
    assert dumps({"x": np.array([1.0, np.inf]), "n": np.int64(3), "b": np.bool_(True)}) == \
        '{"x": [1.0, null], "n": 3, "b": true}'


def test_json_floats_round_trip():
    x = [0.1 + 0.2, 1 / 3, -1.2246467991473532e-16, 5e-324, 1.7976931348623157e308]
    assert json.loads(dumps(x)) == x


def test_json_renderer_one_object_per_configuration(scara):
    out = io.StringIO()
    q = np.array([[0, 0, 0, 0], [0.1, 0.2, 0.3, -0.1]], dtype=float)
    r = render.get("json", out)
    r.render(results.fk(scara, batch(scara, q, False, (1, 2))))
    objs = [json.loads(x) for x in out.getvalue().splitlines()]
    assert [o["q"] for o in objs] == q.tolist()
    assert [o["pose"] for o in objs] == scara.fk(q).tolist()


def test_csv_renderer_writes_its_header_once(scara):
    out = io.StringIO()
    r = render.get("csv", out)
    for q in ([0, 0, 0, 0], [0.1, 0.2, 0.3, -0.1]):
        r.render(results.jacobian(scara, batch(scara, q, False, (1,)), "spatial"))
    rows = list(csv.reader(io.StringIO(out.getvalue())))
    assert len(rows) == 3 and rows[0][4] == "vx:shoulder" and len(rows[0]) == 4 + 24
    np.testing.assert_array_equal(np.array(rows[2][4:], dtype=float).reshape(6, 4),
                                  scara.jacobian([0.1, 0.2, 0.3, -0.1]))


def test_csv_cells():
    assert [cell(x) for x in (None, True, False, 0.1, math.inf, -math.inf, 3, "a")] == [
        "", "true", "false", "0.1", "inf", "-inf", "3", "a"]


def test_unknown_format():
    with pytest.raises(ValueError, match="unknown format"):
        render.get("yaml")

"""Many configurations: ``--input FILE|-``, CSV or whitespace, with or without a header, through the batched engine."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest
from helpers import fails, run

import screwcli
from screwcli.cli import configs, progress
from screwcli.model.chain import Chain

ROWS = np.array([[0.0, 0.0, 0.0, 0.0], [0.3, -0.7, 1.1, -0.2], [-1.0, 0.5, 0.0, -0.1]])


def lines(r) -> list[dict]:
    assert r.exit_code in (0, 1), r.stderr
    return [json.loads(x) for x in r.stdout.splitlines()]


def text(rows, sep=" ", header=None) -> str:
    out = [sep.join(header)] if header else []
    out += [sep.join(repr(float(x)) for x in row) for row in rows]
    return "\n".join(out) + "\n"


@pytest.mark.parametrize("sep", [" ", ",", "\t", ", "])
@pytest.mark.parametrize("header", [None, ["shoulder", "elbow", "wrist", "lift"]])
def test_input_rows_give_one_json_object_each(tmp_path, sep, header):
    f = tmp_path / "q.txt"
    f.write_text(text(ROWS, sep, header))
    out = lines(run("fk", "scara", "--input", f, "--json"))
    assert [o["q"] for o in out] == ROWS.tolist()
    g = screwcli.load("scara").fk(ROWS)
    assert [o["pose"] for o in out] == g.tolist()
    assert all(o["joints"] == ["shoulder", "elbow", "wrist", "lift"] for o in out)


def test_a_header_may_reorder_the_columns():
    data = text(ROWS[:, [3, 1, 0, 2]], ",", ["lift", "elbow", "shoulder", "wrist"])
    out = lines(run("fk", "scara", "--input", "-", "--json", input=data))
    assert [o["q"] for o in out] == ROWS.tolist()


def test_comments_blank_lines_and_crlf_are_skipped():
    data = "# shoulder elbow\n\n0 0\r\n  \n# more\n0.1 0.2\r\n"
    out = lines(run("fk", "planar_2r", "--input", "-", "--json", input=data))
    assert [o["q"] for o in out] == [[0.0, 0.0], [0.1, 0.2]]


def test_input_in_degrees():
    out = lines(run("fk", "scara", "--input", "-", "--json", "--deg", input="90 0 -45 0.1\n"))
    assert out[0]["q"] == pytest.approx([np.pi / 2, 0.0, -np.pi / 4, 0.1])


def test_jacobian_and_singular_batches():
    q = np.array([[0, 0, 0, 0, 0, 0], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]])
    chain = screwcli.load("elbow")
    out = lines(run("jacobian", "elbow", "--input", "-", "--json", "--frame", "body", input=text(q)))
    assert [o["jacobian"] for o in out] == chain.jacobian(q, "body").tolist()
    r = run("singular", "elbow", "--input", "-", "--json", input=text(q))
    assert r.exit_code == 1  # the first configuration is singular
    assert [o["singular"] for o in lines(r)] == [True, False]
    assert run("singular", "elbow", "--input", "-", input=text(q[1:])).exit_code == 0


def test_csv_output(tmp_path):
    r = run("fk", "scara", "--input", "-", "--csv", input=text(ROWS))
    table = list(csv.reader(io.StringIO(r.stdout)))
    assert table[0][:7] == ["shoulder", "elbow", "wrist", "lift", "x", "y", "z"]
    assert len(table) == 1 + len(ROWS)
    g = screwcli.load("scara").fk(ROWS)
    np.testing.assert_array_equal(np.array(table[1:], dtype=float)[:, 4:7], g[:, :3, 3])
    r = run("singular", "elbow", "--input", "-", "--csv", input="0 0 0 0 0 0\n")
    row = dict(zip(*list(csv.reader(io.StringIO(r.stdout))), strict=True))
    assert row["singular"] == "true" and row["rank"] == "5" and "parallel_coplanar_revolute" in row["cases"]


def test_one_engine_call_per_chunk(monkeypatch):
    calls = []
    fk = Chain.fk

    def counting(self, q):
        calls.append(np.shape(q))
        return fk(self, q)

    monkeypatch.setattr(Chain, "fk", counting)
    data = "".join(f"{i * 0.01} 0\n" for i in range(25))
    assert len(lines(run("fk", "planar_2r", "--input", "-", "--json", input=data))) == 25
    assert calls == [(25, 2)]
    calls.clear()
    monkeypatch.setattr(configs, "CHUNK", 10)
    assert len(lines(run("fk", "planar_2r", "--input", "-", "--json", input=data))) == 25
    assert calls == [(10, 2), (10, 2), (5, 2)]


def test_batch_limit_warnings_are_capped():
    data = "".join("0 0 0 0.5\n" for _ in range(8))
    r = run("fk", "scara", "--input", "-", "--json", input=data)
    assert r.exit_code == 0
    warn = r.stderr.strip().splitlines()
    assert warn[0] == "screw: warning: <stdin>, line 1: lift = 0.5 m is above its upper limit 0 m"
    assert len(warn) == 6 and warn[-1] == "screw: warning: ... and 3 more values outside their joint limits"
    # --strict-limits: the first value outside its limits is a bad line: the rows above it are written, then the
    # error (whatever the chunk the rows are read in)
    strict = run("fk", "scara", "--input", "-", "--strict-limits", "--json", input="0 0 0 0\n0 0 0 0.5\n0 0 0 0\n")
    assert strict.exit_code == 2 and strict.stdout == run("fk", "scara", "--input", "-", "--json",
                                                          input="0 0 0 0\n").stdout
    assert strict.stderr.splitlines() == ["screw: error: <stdin>, line 2: lift = 0.5 m is above its upper limit 0 m "
                                          "(--strict-limits)"]
    fails("fk", "scara", "--input", "-", "--strict-limits", input="0 0 0 0.5\n0 0 0 0\n",
          match="<stdin>, line 1: lift = 0.5 m is above its upper limit 0 m (--strict-limits)")


@pytest.mark.parametrize(
    "data, match",
    [
        ("0 0\n0 0 0\n", "<stdin>, line 2: expected 2 joint values (shoulder, elbow), got 3"),
        ("0 0\n0 x\n", "<stdin>, line 2, column 2 (elbow): 'x' is not a number"),
        ("0 0\n0 nan\n", "<stdin>, line 2, column 2 (elbow): nan is not a finite number"),
        ("0 0\ninf 0\n", "<stdin>, line 2, column 1 (shoulder): inf is not a finite number"),
        ("shoulder elbw\n0 0\n", "<stdin>, line 1 (header): 'elbw' is not a joint of the chain base_link -> tool; "
         "did you mean elbow?"),
        ("shoulder shoulder\n0 0\n", "<stdin>, line 1 (header): joint 'shoulder' appears twice"),
        ("shoulder\n0\n", "<stdin>, line 1 (header): no column for elbow"),
        ("elbow,shoulder\n1,2,3\n", "<stdin>, line 2: expected 2 joint values"),
        ("", "<stdin>: no configurations found"),
        ("# only a comment\n\n", "<stdin>: no configurations found"),
    ],
)
def test_bad_input_names_the_line(data, match):
    """One line on stderr naming the line, exit 2; the rows above the bad line were printed, nothing else."""
    r = run("fk", "planar_2r", "--input", "-", "--json", input=data)
    assert r.exit_code == 2, (r.stdout, r.stderr)
    (line,) = r.stderr.strip().splitlines()
    assert line.startswith("screw: error: ") and match in line, line
    rows = [json.loads(x)["q"] for x in r.stdout.splitlines()]
    assert rows == ([[0.0, 0.0]] if data.startswith("0 0\n") else [])


def test_input_file_errors(tmp_path):
    fails("fk", "planar_2r", "--input", tmp_path / "none.csv", match="--input")
    fails("fk", "planar_2r", "--input", tmp_path, match="is a directory")
    bad = tmp_path / "latin1.csv"
    bad.write_bytes(b"0 \xe9\n")
    fails("fk", "planar_2r", "--input", bad, match="not UTF-8 text")
    fails("fk", "planar_2r", "0", "0", "--input", "-", input="0 0\n", match="leave out Q, --set and --home")
    fails("fk", "-", "--input", "-", input="0 0\n", match="cannot both be -")


def test_batch_table_is_one_row_per_configuration():
    r = run("fk", "planar_2r", "--input", "-", input="0 0\n# c\n0.1 0.2\n")
    assert r.exit_code == 0
    body = [x for x in r.stdout.splitlines() if x.strip()]
    assert body[0].split()[:4] == ["line", "x", "y", "z"]
    assert [x.split()[0] for x in body[2:]] == ["1", "3"]  # input line numbers


@pytest.mark.slow  # a real process
def test_no_progress_bar_when_piped():
    r = run("fk", "planar_2r", "--input", "-", "--json", input="0 0\n" * 20000)
    assert r.exit_code == 0 and r.stderr == ""
    assert not progress.wanted(io.StringIO())


def test_progress_waits_for_a_second_chunk():
    p = progress.Progress("x", total=100, enabled=True)
    with p:
        p.update(40)
        assert p._bar is None  # one chunk: nothing drawn yet
        p.update(100)
        assert p._bar is None  # done before a bar was worth drawing


def test_read_rows_directly():
    chain = screwcli.load("planar_2r")
    chunks = list(configs.read_rows(io.StringIO("elbow shoulder\n1 2\n3 4\n5 6\n"), "t", chain, False, chunk=2))
    assert [c.start for c in chunks] == [0, 2]
    assert [c.lines for c in chunks] == [(2, 3), (4,)]
    np.testing.assert_array_equal(np.concatenate([c.q for c in chunks]), [[2, 1], [4, 3], [6, 5]])


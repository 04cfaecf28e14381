"""``--dask`` on the ``--input`` commands (fk, jacobian, singular, ik): the file in byte ranges on a cluster, the output
the local run's, byte for byte.

The oracle is the local run of the same command line (its output is tested against Pinocchio, scipy and closed
forms elsewhere); what these tests check is everything around it: where each range starts and ends, the line
numbers, the first chunk's decisions (a header row, the table's columns), the order of the ranges, the messages
and the exit codes. One LocalCluster of 2 worker processes serves the module; the command line reaches it by its
address (as ``--dask tcp://...``), and once by ``local:2``.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers import BLOCK_DASK, local_cluster, run

import screwcli
from screwcli.cli import spread
from screwcli.lie import quaternion

# A scheduler's HTTP routes take port 8787 on loopback, or another one when a cluster already has it (and says so).
pytestmark = [pytest.mark.slow,  # a local cluster, real processes
              pytest.mark.filterwarnings("ignore:Port 8787 is already in use:UserWarning")]


@pytest.fixture(scope="module")
def cluster():
    with local_cluster(2) as c:
        yield c


def _rows(rng, k, n, lo=-2.0, hi=2.0):
    return [" ".join(f"{x:.6f}" for x in rng.uniform(lo, hi, n)) for _ in range(k)]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Input files with what a range boundary could get wrong: a header row in another order after comments, blank
    lines, CRLF, a pi expression, values outside the limits (warnings), a singular configuration, no final newline."""
    d = tmp_path_factory.mktemp("inputs")
    rng = np.random.default_rng(5)
    panda = ["# configurations of the Panda, column order from the header", "",
             "panda_joint7, panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6"]
    for i, row in enumerate(_rows(rng, 60, 7)):
        panda.append(row.replace(" ", ", ") + ("\r" if i % 7 == 3 else ""))
        if i % 11 == 5:
            panda += ["", "# a comment between rows"]
    panda[20] = "0, 0, 0, 0, -pi/2, 0, 0"  # singular: joints 1, 3, 5 and 7 meet (the elbow's offsets aside)
    (d / "panda.txt").write_text("\n".join(panda))  # no newline at the end
    ur5 = screwcli.load("ur5")
    q = rng.uniform(-2, 2, (30, 6))
    g = ur5.fk(q)
    targets = [" ".join(repr(float(x)) for x in [*g[i, :3, 3], *quaternion.from_matrix(g[i, :3, :3])])
               for i in range(len(q))]
    targets[12] = "3 3 3 1 0 0 0"  # out of reach: exit 1
    (d / "targets.txt").write_text("\n".join(targets) + "\n")
    bad = panda[:40] + ["0, 0, 0, x, 0, 0, 0"] + panda[40:]
    (d / "bad.txt").write_text("\n".join(bad) + "\n")
    arm = screwcli.load("panda")
    inside = [" ".join(f"{x:.6f}" for x in rng.uniform(arm.lower, arm.upper)) for _ in range(40)]
    inside[25] = "0 0 0 0 0 0 0"  # panda_joint4 = 0 is above its upper limit: with --strict-limits, a bad line
    (d / "strict.txt").write_text("\n".join(inside) + "\n")
    return d


def same(args, address, chunks, env=None):
    """The local run of ``args``, and the same with ``--dask`` at each of ``chunks`` bytes per range: equal."""
    local = run(*args, env=env)
    assert local.exit_code in (0, 1, 2), local.stderr
    for chunk in chunks:
        r = run(*args, "--dask", address, "--dask-chunk", chunk, env=env)
        assert (r.exit_code, r.stderr) == (local.exit_code, local.stderr), (chunk, r.stderr)
        assert r.stdout == local.stdout, chunk
    return local


FORMATS = [[], ["--json"], ["--csv"]]


@pytest.mark.parametrize("fmt", FORMATS, ids=["table", "json", "csv"])
@pytest.mark.parametrize(("command", "options", "code"), [("fk", [], 0), ("jacobian", ["--frame", "body"], 0),
                                                         ("singular", ["--threshold", "0.02"], 1)])
def test_the_evaluations_on_the_cluster_print_the_local_output(cluster, files, command, options, code, fmt):
    local = same([command, "panda", "--input", files / "panda.txt", *options, *fmt], cluster.scheduler_address,
                 # a range smaller than any line, ranges across lines, one range for the whole file
                 (61, 700, "4M"))
    assert local.exit_code == code and local.stdout
    assert "line 7: panda_joint4" in local.stderr  # the warnings came through, in order


@pytest.mark.parametrize("fmt", FORMATS, ids=["table", "json", "csv"])
def test_ik_on_the_cluster_prints_the_local_output(cluster, files, fmt):
    local = same(["ik", "ur5", "--input", files / "targets.txt", *fmt], cluster.scheduler_address, (41, 1000))
    assert local.exit_code == 1 and "1 of 30 targets not solved" in local.stderr


def test_several_tips_and_degrees(cluster, tmp_path):
    rng = np.random.default_rng(2)
    (tmp_path / "solo.txt").write_text("\n".join(_rows(rng, 40, 12, -60, 60)) + "\n")
    for fmt in ([], ["--json"]):
        same(["fk", "solo12", "--tips", "leaves", "--deg", "--input", tmp_path / "solo.txt", *fmt],
             cluster.scheduler_address, (97,))


def test_the_table_takes_its_columns_from_the_first_chunk(cluster, tmp_path):
    """Past line 9999 the line numbers are wider than the first chunk's (8192 rows): locally those rows alone are
    wider; so they are on the cluster, where the rows after the first chunk are in other ranges."""
    rng = np.random.default_rng(3)
    rows = _rows(rng, 10_050, 2, -3, 3)
    (tmp_path / "many.txt").write_text("\n".join(rows) + "\n")
    local = same(["fk", "planar_2r", "--input", tmp_path / "many.txt"], cluster.scheduler_address, (64 * 1024,))
    lines = local.stdout.splitlines()
    assert len(lines[2]) == len(lines[2 + 9998]) < len(lines[2 + 9999])


def test_a_bad_line_ends_the_run_as_locally(cluster, files):
    for fmt in FORMATS:
        local = same(["fk", "panda", "--input", files / "bad.txt", *fmt], cluster.scheduler_address, (31, 900))
        assert local.exit_code == 2
        assert local.stderr.splitlines()[-1] == ("screw: error: " + str(files / "bad.txt") + ", line 41, column 4 "
                                                 "(panda_joint3): 'x' is not a number")
    for fmt in FORMATS:
        strict = ["singular", "panda", "--input", files / "strict.txt", "--strict-limits", *fmt]
        local = same(strict, cluster.scheduler_address, (50, 5000))
        assert local.exit_code == 2 and "line 26: panda_joint4 = 0 rad is above" in local.stderr
        assert local.stdout.count("\n") == 25 + {"--json": 0, "--csv": 1}.get(fmt[0], 2) if fmt else 27


def test_unordered_gives_the_same_lines(cluster, files):
    for fmt in FORMATS:
        args = ["singular", "panda", "--input", files / "panda.txt", "--threshold", "0.02", *fmt]
        local = run(*args)
        r = run(*args, "--dask", cluster.scheduler_address, "--dask-chunk", "150", "--unordered")
        assert r.exit_code == local.exit_code == 1
        # the same summary; the first five warnings are those of the first ranges done
        ours, theirs = r.stderr.splitlines(), local.stderr.splitlines()
        assert len(ours) == len(theirs) and ours[5:] == theirs[5:] and "near-singular" in ours[-1]
        assert sorted(r.stdout.splitlines()) == sorted(local.stdout.splitlines())
        heading = {"--json": 0, "--csv": 1}.get(fmt[0], 2) if fmt else 2  # the header lines stay on top
        assert r.stdout.splitlines()[:heading] == local.stdout.splitlines()[:heading]
    args = ["fk", "panda", "--input", files / "bad.txt", "--json"]
    local = run(*args)
    r = run(*args, "--dask", cluster.scheduler_address, "--dask-chunk", "150", "--unordered")
    assert (r.exit_code, r.stderr.splitlines()[-1]) == (2, local.stderr.splitlines()[-1])
    assert set(local.stdout.splitlines()) <= set(r.stdout.splitlines())


def test_what_a_cluster_cannot_take(cluster, files):
    address = cluster.scheduler_address
    for args, message in [
        (["--input", "-"], "--input -: --dask reads the file in ranges, and this is standard input"),
        (["--input", "/dev/null"], "--input /dev/null: --dask reads the file in ranges, and this is not a regular "
                                   "file"),
        (["0"] * 7, "--dask runs an --input file on a cluster, in ranges: add --input FILE"),
        (["--input", files / "panda.txt", "--dask-chunk", "0"], "--dask-chunk 0: expected a number of bytes >= 1"),
        (["--input", files / "missing.txt"], "missing.txt: no such file"),
    ]:
        r = run("fk", "panda", *args, "--dask", address, input="0 0 0 0 0 0 0\n")
        assert r.exit_code == 2 and r.stdout == "", r.stdout
        assert r.stderr.startswith("screw: error: ") and message in r.stderr, r.stderr
    # SCREW_DASK is a default: what a cluster cannot take runs here
    for args in (["--input", "-"], ["0"] * 7):
        assert run("fk", "panda", *args, "--json", input="0 0 0 0 0 0 0\n",
                   env={"SCREW_DASK": address}).exit_code == 0
    same(["fk", "panda", "--input", files / "panda.txt", "--json"], address, (500,), env={"SCREW_DASK": "off"})


@pytest.mark.parametrize("size", [1, 2, 3, 5, 8, 13, 64, 10_000])
def test_ranges_hold_every_line_once_with_its_number(tmp_path, size):
    """The lines that start in each range, read range after range, are the file's lines, numbered as a reading of
    the whole file numbers them (the count of line ends before the range, and the line it starts inside)."""
    rng = np.random.default_rng(size)
    data = b"".join(b"x" * int(k) + b"\n" for k in rng.integers(0, 9, 200)) + b"tail"
    f = tmp_path / "lines.txt"
    f.write_bytes(data)
    bounds = [(a, min(a + size, len(data))) for a in range(0, len(data), size)]
    counts = spread._count(str(f), "lines.txt", len(data), bounds)
    assert sum(counts) == data.count(b"\n")
    seen, before = [], 0
    with open(f, "rb") as stream:
        for (a, b), n in zip(bounds, counts, strict=True):
            part = spread.Lines(stream, a, b)
            number = before + part.skipped
            while line := part.readline():
                number += 1
                seen.append((number, line))
            before += n
    assert seen == list(enumerate(data.splitlines(keepends=True), start=1))


def test_without_dask_the_option_says_how_to_install_it(files):
    r = subprocess.run([sys.executable, "-c", BLOCK_DASK, "fk", "panda", "--input", str(files / "panda.txt"),
                        "--dask", "local:2"], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "SCREW_NO_CACHE": "1"})
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.splitlines() == ["screw: error: --dask needs Dask, which is not installed: "
                                     "pip install 'screw[dask]' (or pip install 'dask[distributed]')"]


# ---------------------------------------------------------------------------------------------- a real pipe
def _screw(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "screwcli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env={**os.environ, "NO_COLOR": "1", "SCREW_NO_CACHE": "1"}, **kw)


@pytest.fixture(scope="module")
def big(tmp_path_factory):
    f = tmp_path_factory.mktemp("big") / "big.txt"
    rng = np.random.default_rng(0)
    f.write_text("\n".join(_rows(rng, 40_000, 2, -3, 3)) + "\n")
    return f


def test_a_reader_that_goes_away_is_141_and_ctrl_c_130(cluster, big):
    p = _screw("fk", "planar_2r", "--input", big, "--json", "--dask", cluster.scheduler_address, "--dask-chunk",
               "2k")
    first = p.stdout.readline()
    p.stdout.close()  # | head -1
    assert p.wait(timeout=120) == 141 and first.startswith(b"{")
    assert p.stderr.read() == b""
    p = _screw("fk", "planar_2r", "--input", big, "--json", "--dask", cluster.scheduler_address, "--dask-chunk",
               "1k")
    assert p.stdout.readline().startswith(b"{")
    p.send_signal(signal.SIGINT)
    p.stdout.read()
    assert p.wait(timeout=120) == 130
    assert p.stderr.read().decode().splitlines() == ["screw: error: interrupted"]
    from distributed import Client

    with Client(cluster) as client:  # the run's tasks were cancelled: the scheduler forgets them
        deadline = time.monotonic() + 30
        while client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks)) and \
                time.monotonic() < deadline:
            time.sleep(0.2)
        assert client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks)) == 0


def test_local_2_starts_its_own_cluster(files):
    args = ["singular", "panda", "--input", str(files / "panda.txt"), "--json"]
    local = subprocess.run([sys.executable, "-m", "screwcli", *args], capture_output=True, timeout=120)
    r = subprocess.run([sys.executable, "-m", "screwcli", *args, "--dask", "local:2", "--dask-chunk", "300"],
                       capture_output=True, timeout=300)
    assert (r.returncode, r.stdout, r.stderr) == (local.returncode, local.stdout, local.stderr)

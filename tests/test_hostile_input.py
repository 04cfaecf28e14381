"""Hostile and odd input on the command line, in real processes: devices, FIFOs, sockets, endless pipes, closed
standard input, --input files with a BOM, bad bytes, endless lines, strict numbers, and pi expressions.

Every case must end quickly with one line on stderr and exit 2. Each process runs under a time limit and an
address-space limit, so a regression (an endless read, a hang) fails the test instead of stalling the suite or
filling the machine's memory.
"""

from __future__ import annotations

import json
import math
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from screwcli import ScrewError
from screwcli.model.parse import expression, is_expression

pytestmark = pytest.mark.slow  # every case is a real process (make test-fast leaves it out)

SCREW = str(Path(sys.executable).parent / "screw")
TIMEOUT = 60  # seconds: far above what any of these takes, far below a hang
MEMORY = 3 << 30  # bytes of address space: a read that does not stop fails here


@pytest.fixture(scope="module")
def env():
    return dict(os.environ, NO_COLOR="1")


def _limit():
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def screw(env, *args, stdin=None, input=None, shell=None):
    """Run screw (or a shell line that runs it as $SCREW) with limits; returns the CompletedProcess."""
    if shell is not None:
        cmd = ["sh", "-c", shell]
        env = dict(env, SCREW=SCREW)
    else:
        cmd = [SCREW, *args]
    return subprocess.run(cmd, env=env, stdin=stdin, input=input, capture_output=True, timeout=TIMEOUT,
                          preexec_fn=_limit)


def one_error(r, *words) -> str:
    err = r.stderr.decode()
    lines = err.splitlines()
    assert r.returncode == 2, (r.returncode, err[-2000:])
    assert len(lines) == 1 and lines[0].startswith("screw: error: "), err[-2000:]
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


# ---------------------------------------------------------------------------------------------- URDF sources
@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom", "/dev/null"])
def test_device_is_refused_not_read(env, device):
    one_error(screw(env, "info", device), device, "not a regular file", "- <")


def test_fifo_is_refused_without_blocking(env, tmp_path):
    fifo = tmp_path / "robot.urdf"
    os.mkfifo(fifo)  # nobody ever writes: opening it for reading would block forever
    one_error(screw(env, "info", str(fifo)), "FIFO", "not a regular file")


def test_socket_is_refused(env, tmp_path):
    path = tmp_path / "s.urdf"
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        s.bind(str(path))
        one_error(screw(env, "info", str(path)), "socket")
    finally:
        s.close()


def test_endless_stdin_stops_at_the_limit(env):
    one_error(screw(env, shell='cat /dev/zero | "$SCREW" info -'), "<stdin>", "larger than 64 MiB")


def test_endless_urandom_on_stdin_stops_at_the_limit(env):
    one_error(screw(env, shell='"$SCREW" info - < /dev/urandom'), "larger than 64 MiB")


def test_a_huge_regular_file_is_refused_before_reading(env, tmp_path):
    big = tmp_path / "big.urdf"
    with open(big, "wb") as f:
        f.truncate(64 * 1024 * 1024 + 1)  # sparse
    one_error(screw(env, "info", str(big)), "larger than 64 MiB")


def test_closed_stdin_for_robot(env):
    one_error(screw(env, shell='exec "$SCREW" info - <&-'), "standard input is closed")


def test_closed_stdout_is_an_error_not_a_silent_success(env):
    one_error(screw(env, shell='exec "$SCREW" fk planar_2r --home >&-'), "standard output is closed")


# ---------------------------------------------------------------------------------------------- --input
Q2 = "0.1 0.2\n"


def fk_rows(env, *args, **kw):
    return screw(env, "fk", "planar_2r", "--json", *args, **kw)


def test_input_with_a_byte_order_mark(env, tmp_path):
    f = tmp_path / "excel.csv"
    f.write_bytes(b"\xef\xbb\xbfshoulder,elbow\r\n0.1,0.2\r\n")
    r = fk_rows(env, "--input", str(f))
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["q"] == [0.1, 0.2]
    r = fk_rows(env, "--input", "-", input=b"\xef\xbb\xbf0.1 0.2\n")
    assert r.returncode == 0 and json.loads(r.stdout)["q"] == [0.1, 0.2], r.stderr


@pytest.mark.parametrize("bad", ["1_0", "\u0663", "0x10", "inf", "nan", "1e400", "1,0"])
def test_input_numbers_are_strict(env, tmp_path, bad):
    f = tmp_path / "q.txt"
    f.write_text(f"0 0\n0.5 {bad}\n", encoding="utf-8")
    one_error(fk_rows(env, "--input", str(f)), "line 2")


def test_a_bad_byte_names_its_line_and_rows_above_it_are_printed(env, tmp_path):
    f = tmp_path / "q.txt"
    f.write_bytes(Q2.encode() * 20_000 + b"0.1 \xff\n" + Q2.encode() * 10)
    r = fk_rows(env, "--input", str(f))
    one_error(r, "line 20001", "not UTF-8", "0xff")
    rows = r.stdout.decode().splitlines()
    assert len(rows) == 20_000 and json.loads(rows[-1])["q"] == [0.1, 0.2]


def test_rows_before_a_bad_value_stay_printed(env, tmp_path):
    f = tmp_path / "q.txt"
    f.write_text(Q2 * 4 + "0.1 oops\n" + Q2)
    r = fk_rows(env, "--input", str(f))
    one_error(r, "line 5", "column 2 (elbow)", "'oops'")
    assert len(r.stdout.decode().splitlines()) == 4


def test_input_dev_zero_is_one_endless_line(env):
    one_error(fk_rows(env, "--input", "/dev/zero"), "/dev/zero, line 1", "longer than 1048576 bytes")


def test_an_endless_line_from_a_pipe(env):
    r = screw(env, shell='yes 1 | tr -d "\\n" | "$SCREW" fk planar_2r --json --input -')
    one_error(r, "<stdin>, line 1", "longer than")


def test_a_long_line_after_good_ones(env, tmp_path):
    f = tmp_path / "q.txt"
    f.write_bytes(Q2.encode() * 3 + b"1" * (2 << 20) + b"\n")
    r = fk_rows(env, "--input", str(f))
    one_error(r, "line 4", "longer than")
    assert len(r.stdout.decode().splitlines()) == 3


def test_input_closed_stdin(env):
    one_error(screw(env, shell='exec "$SCREW" fk planar_2r --input - <&-'), "standard input is closed")


def test_input_directory(env, tmp_path):
    one_error(fk_rows(env, "--input", str(tmp_path)), "is a directory")


# ---------------------------------------------------------------------------------------------- pi expressions
@pytest.mark.parametrize(
    "text, value",
    [("-pi/2", -math.pi / 2), ("pi/4", math.pi / 4), ("2*pi/3", 2 * math.pi / 3), ("3pi/4", 3 * math.pi / 4),
     ("pi", math.pi), ("+pi", math.pi), ("-2.5e-1*pi", -0.25 * math.pi), ("pi*pi", math.pi**2), ("1/4", 0.25),
     ("0.5", 0.5), (" pi / 2 ", math.pi / 2)],
)
def test_pi_expressions(text, value):
    assert is_expression(text)
    assert expression(text) == value


@pytest.mark.parametrize(
    "text",
    ["pi/0", "pi/", "*pi", "pi pi", "2**pi", "pi+1", "(pi)", "PI", "math.pi", "__import__('os').system('true')",
     "1_0", "pie", "p", "1e999*pi", "--pi", "pi2"],
)
def test_not_pi_expressions(text):
    with pytest.raises(ScrewError):
        expression(text, "q")


def test_pi_on_the_command_line(env):
    a = json.loads(fk_rows(env, "-pi/2", "3pi/4").stdout)
    b = json.loads(fk_rows(env, repr(-math.pi / 2), repr(3 * math.pi / 4)).stdout)
    assert a["q"] == b["q"] == [-math.pi / 2, 3 * math.pi / 4] and a["pose"] == b["pose"]
    c = json.loads(fk_rows(env, "--home", "--set", "elbow=2*pi/3").stdout)
    assert c["q"] == [0.0, 2 * math.pi / 3]


def test_pi_with_deg_is_refused(env):
    one_error(fk_rows(env, "pi/2", "0", "--deg"), "radians", "90")
    one_error(fk_rows(env, "--home", "--set", "elbow=pi", "--deg"), "radians", "180")


def test_pi_in_input_files(env, tmp_path):
    f = tmp_path / "q.txt"
    f.write_text("-pi/2 3pi/4\n0.5 pi\n")
    rows = [json.loads(x) for x in fk_rows(env, "--input", str(f)).stdout.decode().splitlines()]
    assert [r["q"] for r in rows] == [[-math.pi / 2, 3 * math.pi / 4], [0.5, math.pi]]
    one_error(fk_rows(env, "--input", str(f), "--deg"), "line 1, column 1 (shoulder)", "radians")


def test_strict_numbers_on_the_command_line(env):
    one_error(fk_rows(env, "1_0", "0"), "'1_0' is not a number")
    one_error(fk_rows(env, "--home", "--set", "elbow=\u0663"), "not a number")


def test_pi_in_scan_set(env):
    r = screw(env, "scan", "planar_2r", "--vary", "shoulder", "--set", "elbow=pi/2", "--samples", "20", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["fixed"] == {"elbow": math.pi / 2}
    one_error(screw(env, "scan", "planar_2r", "--vary", "shoulder", "--set", "elbow=1_0"), "'1_0' is not a number")
    one_error(screw(env, "scan", "planar_2r", "--vary", "shoulder", "--set", "elbow=pi/2", "--deg"), "write 90")

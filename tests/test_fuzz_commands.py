"""A seeded fuzzer of the commands and their option values (#22 item 7), beside the loader's
(tests/test_fuzz_loader.py).

Each case is a valid command line of ``ik``, ``draw``, ``scan`` (with and without ``--plot``), ``diff``,
``export``, ``info --dot``, ``fk``, ``jacobian`` or ``singular`` on one of a few robots (a bundled one, a URDF
of tests/hostile.py's names, a chain without variables), with one or two of its values replaced by a hostile
number (or a joint value, a ``--set``, a target coordinate). For every case:

- the exit code is 0, 1 or 2, and exit 2 comes with one ``screw: error:`` line;
- no traceback, no "(this is a bug)", no warning of numpy or matplotlib (any Python warning is an error here);
- no ``nan`` anywhere in the output, and no ``inf`` in a computed answer (fk, jacobian, singular, ik, scan);
- generated Python assigns constants only, and every line of DOT is one statement.

A few cases run in real processes with standard output in ASCII or Latin-1 and standard error on /dev/full,
where only the exit code, the absence of a traceback and a strictly decodable output are checked.

``SCREW_FUZZ_SEED`` and ``SCREW_FUZZ_N`` run another campaign (``SCREW_FUZZ_N=2000``); a failure names its case.
"""

from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from hostile import only_constants, urdf, xml_names

from screwcli.cli import cli

pytestmark = pytest.mark.slow  # a fuzzer: many commands per test (make test-fast leaves it out)

SEED = int(os.environ.get("SCREW_FUZZ_SEED", "20261217"))
N = int(os.environ.get("SCREW_FUZZ_N", "160"))
SECONDS = 30  # a case that runs longer than this is a finding (an unbounded count), not a slow machine

NUMBERS = ["nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e309", "1e999", "-1e-320", "5e-324", "0", "-0",
           "1e100", "-1e100", "1e101", "1e16", "99999999999999999999999", "-1", "-99999999999999999999",
           "0x10", "1_0", "\u0663", "\uff18", "\uff11\uff10", "pi", "-pi/2", "pi/0", "2*pi*1e308", "1,5",
           "", " ", "1e", "--", "0.5", "3"]
COUNTS = ["nan", "inf", "1e308", "99999999999999999999999", "18446744073709551617", "-1", "0", "-0", "1.5",
          "0x10", "1_0", "\u0663", "\uff18", "", "1e3", "3", "2"]

FIXED = """<robot name="fixed"><link name="a"/><link name="b"/>
<joint name="f" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/></joint></robot>"""


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz-robots")
    (d / "hostile.urdf").write_bytes(urdf([n for n in xml_names() if len(n) < 60][:3], robot="h"))
    (d / "fixed.urdf").write_text(FIXED)
    return {"planar_2r": ("planar_2r", 2), "stanford": ("stanford", 6), "hostile": (str(d / "hostile.urdf"), 3),
            "fixed": (str(d / "fixed.urdf"), 0)}


def _q(rng, n):
    return [f"{rng.uniform(-1, 1):.3f}" for _ in range(n)]


def _case(rng: random.Random, robots: dict, out: Path) -> list[str]:
    """One command line: a valid one, then one or two values made hostile."""
    name = rng.choice(list(robots))
    r, n = robots[name]
    q = _q(rng, n)
    pos = [f"{rng.uniform(-0.5, 0.5):.3f}" for _ in range(3)]
    templates = [
        (["info", r, "--dot"], {}),
        (["info", r], {"--precision": COUNTS}),
        (["fk", r, *q], {"--precision": COUNTS}),
        (["jacobian", r, *q, "--json"], {}),
        (["singular", r, *q], {"--tol": NUMBERS, "--threshold": NUMBERS}),
        (["scan", r, "--samples", "20"], {"--samples": COUNTS, "--seed": COUNTS, "--tol": NUMBERS,
                                          "--threshold": NUMBERS, "--fail-above": NUMBERS, "--worst": COUNTS,
                                          "--batch": COUNTS}),
        (["scan", r, "--samples", "20", "--plot", str(out / "s.png"), "--size", "160x120"],
         {"--grid": COUNTS, "--size": ["x", "0x0", "1e308x2", "\uff18\uff10\uff10x600", "-5x5", "160x", "nanxnan"]}),
        (["diff", r, "planar_2r"], {"--tol": NUMBERS, "--samples": COUNTS, "--seed": COUNTS}),
        (["diff", r, r, "--json"], {}),
        (["export", r, "--format", rng.choice(["python", "json", "mr"])], {"--precision": COUNTS}),
        (["ik", r, "--position", *pos, "--position-only"], {"--restarts": COUNTS, "--seed": COUNTS,
                                                            "--tol": NUMBERS}),
        (["ik", r, "--position", *pos, "--rpy", "0", "0", "0", "--restarts", "2"],
         {"--restarts": COUNTS, "--q0": [",".join(_q(rng, n) + [x])[: None if n else 0] for x in NUMBERS[:8]]}),
        (["ik", r, "--position", *pos, "--quaternion", "1", "0", "0", "0", "--all", "--restarts", "2"], {}),
        (["draw", r, *q, "-o", str(out / f"d.{rng.choice(['png', 'svg'])}"), "--size", "160x120"],
         {"--view": ["nan,0", "1e308,1e308", "1_0,5", "\uff11,2", "pi,0", "90", "1,2,3"],
          "--size": ["0x0", "1e308x2", "\uff18\uff10\uff10x600", "-5x5", "99999999999999999999x2"]}),
        (["draw", r, *q, "-o", str(out / "e.png"), "--size", "160x120", "--ellipsoid", "linear"], {}),
    ]
    args, options = rng.choice(templates)
    args = list(args)
    for _ in range(rng.randrange(1, 3)):
        roll = rng.random()
        numeric = [i for i, a in enumerate(args) if re.fullmatch(r"-?\d+\.\d+|\d+|0", a) and i > 1]
        if options and roll < 0.5:
            opt = rng.choice(list(options))
            value = rng.choice(options[opt])
            if opt in args:
                args[args.index(opt) + 1] = value
            else:
                args += [opt, value]
        elif numeric:
            args[rng.choice(numeric)] = rng.choice(NUMBERS)
    return args


def _check(args, res, where) -> None:
    out, err = res.stdout, res.stderr
    assert res.exit_code in (0, 1, 2), f"{where}: exit {res.exit_code}\n{res.output[-2000:]}"
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise AssertionError(f"{where}: {res.exception!r}") from res.exception
    for bad in ("Traceback", "this is a bug", "encountered in", "RuntimeWarning"):
        assert bad not in out and bad not in err, f"{where}: {bad}\n{err[-2000:]}"
    if res.exit_code == 2:
        lines = err.splitlines()
        assert lines and lines[-1].startswith("screw: error: "), f"{where}: {err[-2000:]}"
        assert sum(ln.startswith("screw: error: ") for ln in lines) == 1, f"{where}: {err[-2000:]}"
        return
    assert not re.search(r"\bnan\b", out, re.I), f"{where}: nan printed\n{out[-2000:]}"
    if args[0] in ("fk", "jacobian", "singular", "ik", "scan"):
        assert not re.search(r"(?<![\w.])-?inf(inity)?\b", out, re.I), f"{where}: inf printed\n{out[-2000:]}"
    if args[0] == "export" and "python" in args:
        assert only_constants(out) == [], where
    if args[0] == "info" and "--dot" in args:
        for line in out.splitlines()[5:-1]:
            assert re.match(r'^  L\d+( -> L\d+)? \[label="', line), f"{where}: {line}"


class _TooLong(BaseException):
    pass


def _alarm(signum, frame):
    raise _TooLong()


def _campaign():
    rng = random.Random(SEED)
    return [random.Random(rng.random()) for _ in range(N)]


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("chunk", range(4))
def test_commands_with_hostile_values(robots, tmp_path, chunk):
    runner = CliRunner()
    previous = signal.signal(signal.SIGALRM, _alarm)
    try:
        for i, rng in enumerate(_campaign()):
            if i % 4 != chunk:
                continue
            args = _case(rng, robots, tmp_path)
            where = f"case {i} (seed {SEED}): screw {' '.join(repr(a) if not a or ' ' in a else a for a in args)}"
            signal.alarm(SECONDS)
            try:
                res = runner.invoke(cli, args, env={"COLUMNS": "80", "NO_COLOR": "1"})
            except _TooLong:
                raise AssertionError(f"{where}: still running after {SECONDS} s") from None
            finally:
                signal.alarm(0)
            _check(args, res, where)
    finally:
        signal.signal(signal.SIGALRM, previous)


# ---------------------------------------------------------------------------------------------- processes
SCREW = str(Path(sys.executable).parent / "screw")


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_commands_in_any_encoding_with_an_unwritable_stderr(robots, tmp_path):
    rng = random.Random(SEED + 1)
    env = dict(os.environ, NO_COLOR="1", COLUMNS="80")
    for i in range(4):
        args = _case(rng, robots, tmp_path)
        encoding = rng.choice(["ascii", "latin-1", "utf-8"])
        where = f"process {i} (seed {SEED + 1}, {encoding}): screw {' '.join(args)}"
        with open("/dev/full", "w") as full:
            r = subprocess.run([SCREW, *args], env=dict(env, PYTHONIOENCODING=encoding), stdout=subprocess.PIPE,
                               stderr=full, timeout=120)
        assert r.returncode in (0, 1, 2), f"{where}: exit {r.returncode}"
        r.stdout.decode(encoding)  # strictly: what the encoding lacks was escaped
        # the same case with a writable stderr ends with the same exit code
        again = subprocess.run([SCREW, *args], env=dict(env, PYTHONIOENCODING=encoding), capture_output=True,
                               timeout=120)
        assert again.returncode == r.returncode, f"{where}: {again.stderr.decode(encoding, 'replace')[-1000:]}"
        assert b"Traceback" not in again.stderr and b"this is a bug" not in again.stderr, where

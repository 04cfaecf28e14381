"""Output encodings and an unwritable standard error, in real processes (#22 item 4).

- Standard output in an encoding that lacks the robot's characters (``PYTHONIOENCODING=ascii`` or ``latin-1``,
  CJK names): every command answers, what the encoding lacks is a ``\\uXXXX`` escape, JSON is ASCII JSON of
  the same strings; never a UnicodeEncodeError.
- A standard error that cannot be written (``2>/dev/full``, ``2>&-``) never changes the exit code nor the
  answer on standard output.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # every case is a real process (make test-fast leaves it out)

SCREW = str(Path(sys.executable).parent / "screw")
NAMES = {"robot": "\u4e2d\u6587\u673a\u5668\u4eba", "base": "\u5e95\u5ea7", "tip": "\u624b",
         "joint": "\u5173\u8282\u4e00", "joint2": "\u00e9l\u00e9ment"}
URDF = f"""<robot name="{NAMES['robot']}"><link name="{NAMES['base']}"/><link name="m"/><link name="{NAMES['tip']}"/>
<joint name="{NAMES['joint']}" type="revolute"><parent link="{NAMES['base']}"/><child link="m"/>
<origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
<joint name="{NAMES['joint2']}" type="revolute"><parent link="m"/><child link="{NAMES['tip']}"/>
<origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>"""


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    path = tmp_path_factory.mktemp("enc") / "cjk.urdf"
    path.write_text(URDF, encoding="utf-8")
    return str(path)


@pytest.fixture(scope="module")
def env():
    return dict(os.environ, NO_COLOR="1", COLUMNS="100")


def run(env, *args, encoding=None, stderr=subprocess.PIPE, **kw):
    if encoding:
        env = dict(env, PYTHONIOENCODING=encoding)
    return subprocess.run([SCREW, *args], env=env, stdout=subprocess.PIPE, stderr=stderr, timeout=120, **kw)


COMMANDS = [
    ["info", "{r}"], ["info", "{r}", "--json"], ["info", "{r}", "--csv"], ["info", "{r}", "--dot"],
    ["fk", "{r}", "0.5", "2.5"], ["fk", "{r}", "0.5", "0.25", "--csv"], ["jacobian", "{r}", "0.5", "0.25"],
    ["singular", "{r}", "0.5", "0.25", "--json"], ["check", "{r}"], ["export", "{r}"],
    ["export", "{r}", "--format", "python"], ["diff", "{r}", "{r}"], ["scan", "{r}", "--samples", "50"],
    ["ik", "{r}", "--position", "0.3", "0", "0.5", "--position-only"],
]


# Every command in latin-1; in ASCII (where click would re-encode its own writes as UTF-8) those that write
# through click, and one of each renderer.
CASES = [("latin-1", a) for a in COMMANDS] + [("ascii", a) for a in COMMANDS if a[0] in ("export", "fk")
                                              or "--dot" in a or "--json" in a]


def _id(a) -> str:
    return a if isinstance(a, str) else " ".join(a[:1] + a[2:])


@pytest.mark.parametrize(("encoding", "args"), CASES, ids=_id)
def test_every_command_writes_any_encoding(env, robot, encoding, args):
    r = run(env, *(a.format(r=robot) for a in args), encoding=encoding)
    err = r.stderr.decode(encoding)  # strict: what the encoding cannot carry was escaped
    out = r.stdout.decode(encoding)
    assert r.returncode in (0, 1), (r.returncode, err)
    assert "Traceback" not in err and "UnicodeEncodeError" not in err and "this is a bug" not in err, err
    if "--json" in args:
        first = json.loads(out.splitlines()[0])
        assert first["robot"] == NAMES["robot"]  # ASCII JSON of the very same strings
    elif args[0] in ("info", "fk", "export", "scan") and "--format" not in args:
        assert "\\u5173\\u8282" in out or "\\u4e2d\\u6587" in out, out[:400]  # a name is there, escaped


def test_utf8_output_keeps_names_as_they_are(env, robot):
    r = run(env, "info", robot, "--json", encoding="utf-8")
    assert r.returncode == 0 and NAMES["robot"].encode() in r.stdout
    r = run(env, "fk", robot, "0.5", "0.25", "--csv", encoding="utf-8")
    assert r.stdout.decode().splitlines()[0].startswith(f"{NAMES['joint']},{NAMES['joint2']},x")


# ---------------------------------------------------------------------------------------------- stderr
def _stderr_full():
    return open("/dev/full", "w")  # closed by the caller's with


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
@pytest.mark.parametrize("closed", [False, True], ids=["2>/dev/full", "2>&-"])
def test_an_unwritable_stderr_never_changes_the_exit_code(env, robot, closed):
    def go(*args):
        if closed:
            return run(env, *args, stderr=subprocess.DEVNULL, preexec_fn=lambda: os.close(2))
        with _stderr_full() as full:
            return run(env, *args, stderr=full)

    assert go("fk", "nope").returncode == 2  # the error line is lost, its exit code is not
    assert go("fk", "panda", "--bogus").returncode == 2
    home = go("fk", "panda", "--home", "--json")  # warnings (limits) lost, the answer and 0 kept
    assert home.returncode == 0 and json.loads(home.stdout)["robot"] == "panda"
    reference = run(env, "fk", "panda", "--home", "--json")
    assert home.stdout == reference.stdout and reference.stderr  # the same answer; there were warnings to lose
    assert go("singular", "elbow", "0", "0", "0", "0", "0", "0").returncode == 1
    assert go("fk", robot, "9", "9").returncode == 0  # above its limits: warnings, answer
    assert go("check", robot).returncode == 0

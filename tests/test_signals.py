"""Signals, in real processes: SIGINT at any moment ends the run with one line and exit code 130 (even while a
library that swallows KeyboardInterrupt is being imported); SIGTERM ends it as SIGTERM would; neither leaves a
partial model-cache entry. Every process runs under a time limit, so a regression fails instead of hanging."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import erd

SCREW = str(Path(sys.executable).parent / "screw")
TIMEOUT = 60
TALOS = erd("talos_data/robots/talos_reduced.urdf")


def _default_signals() -> None:
    """In the child: SIGINT, SIGTERM and SIGHUP as a terminal would deliver them.

    A process started in the background by a non-interactive shell (a CI runner, ``cmd &``, nohup) inherits
    these signals ignored, and screw rightly keeps an ignored signal ignored; the tests are about a process
    that can be interrupted, so they give their children the default dispositions whatever their own are.
    """
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_DFL)


def _env(cache_dir: Path | None = None) -> dict:
    env = dict(os.environ, NO_COLOR="1")
    if cache_dir is None:
        env["SCREW_NO_CACHE"] = "1"
    else:
        env.pop("SCREW_NO_CACHE", None)
        env["SCREW_CACHE_DIR"] = str(cache_dir)
    return env


def _interrupt_after(cmd, delay: float, signum=signal.SIGINT, env=None, stdin=subprocess.DEVNULL):
    """Start ``cmd``, send ``signum`` after ``delay`` seconds; ``(sent while running, returncode, stdout, stderr)``."""
    p = subprocess.Popen(cmd, env=env, stdin=stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=_default_signals)
    try:
        time.sleep(delay)
        running = p.poll() is None
        if running:
            p.send_signal(signum)
        out, err = p.communicate(timeout=TIMEOUT)
    finally:
        p.kill()
        p.wait()
    return running, p.returncode, out.decode(), err.decode()


# Send SIGINT to ourselves at the moment trimesh imports trimesh.voxel, inside its
# `try: from . import voxel / except BaseException`: a KeyboardInterrupt raised there would be swallowed.
TRIP = """
import os, signal, sys
class Trip:
    def find_spec(self, name, path=None, target=None):
        if name == {module!r}:
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, Trip())
sys.argv = ["screw", *{args!r}]
from screwcli.cli import main
main()
"""


@pytest.mark.parametrize("module", ["numpy.linalg", "lxml.etree"])
def test_sigint_during_an_import(module):
    """A kinematic command imports neither yourdfpy nor trimesh (whose import swallowed the signal: see
    test_sigint_during_an_import_that_swallows_it); a signal during the imports it does make is one line too."""
    code = TRIP.format(module=module, args=["info", "planar_2r"])
    r = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=TIMEOUT,
                       preexec_fn=_default_signals)
    assert (r.returncode, r.stderr, r.stdout) == (130, "screw: error: interrupted\n", "")


def test_sigint_at_any_moment_of_a_cold_start():
    """The issue's case: SIGINT 0.3-0.7 s after start used to be swallowed by trimesh's import (exit 0).

    A cold scan of Talos imports numpy, lxml and rich, parses a large URDF and scans 200,000 configurations,
    well over 0.7 s (about 0.3 s to the first configuration). A signal sent as the process was already exiting
    (killed by SIGINT after its work was done) tells nothing and is skipped.
    """
    samples = []
    for delay in (0.3, 0.5, 0.7):
        running, code, out, err = _interrupt_after([SCREW, "scan", "talos", "-n", "200000"], delay, env=_env())
        if running and code != -signal.SIGINT:
            samples.append((delay, code, err))
    assert len(samples) >= 2, "the command ended before the signals; use a slower one"
    for delay, code, err in samples:
        assert (code, err) == (130, "screw: error: interrupted\n"), delay


def test_sigint_while_waiting_for_input_is_one_line(tmp_path):
    """A plain Ctrl-C while screw waits on a pipe: one line, no blank line before it (click's Abort prints one)."""
    env = _env(tmp_path / "cache")
    subprocess.run([SCREW, "fk", "planar_2r", "--home"], env=env, capture_output=True, check=True, timeout=TIMEOUT)
    r, w = os.pipe()
    try:
        running, code, out, err = _interrupt_after([SCREW, "fk", "planar_2r", "--input", "-", "--json"], 2.0,
                                                   env=env, stdin=r)
    finally:
        os.close(r)
        os.close(w)
    assert running and (code, err) == (130, "screw: error: interrupted\n")


def test_sigterm_ends_as_sigterm():
    r, w = os.pipe()
    try:
        running, code, out, err = _interrupt_after([SCREW, "fk", "planar_2r", "--input", "-"], 2.0,
                                                   signum=signal.SIGTERM, env=_env(), stdin=r)
    finally:
        os.close(r)
        os.close(w)
    assert running and (code, err) == (-signal.SIGTERM, "")


# Deliver a signal to ourselves in the middle of writing a cache entry (just before it is renamed into place).
MID_WRITE = """
import os, signal, sys
real = os.replace
def replace(*a, **k):
    os.kill(os.getpid(), signal.{sig})
    return real(*a, **k)
os.replace = replace
sys.argv = ["screw", "info", "planar_2r", "--json"]
from screwcli.cli import main
main()
"""


def _cache_is_whole(d: Path) -> list[str]:
    """Names of the files in ``d``; every entry must be complete JSON of the current format."""
    names = sorted(p.name for p in d.iterdir()) if d.exists() else []
    for name in names:
        assert name.endswith(".json") and not name.startswith("."), names
        entry = json.loads((d / name).read_text())
        assert entry["chain"]["robot"] == "planar_2r"
    return names


@pytest.mark.parametrize("sig, code", [("SIGTERM", -signal.SIGTERM), ("SIGINT", 130), ("SIGHUP", -signal.SIGHUP)])
def test_a_signal_during_a_cache_write_leaves_no_partial_entry(tmp_path, sig, code):
    d = tmp_path / "cache"
    r = subprocess.run([sys.executable, "-c", MID_WRITE.format(sig=sig)], env=_env(d), preexec_fn=_default_signals,
                       capture_output=True,
                       text=True, timeout=TIMEOUT)
    assert r.returncode == code, r.stderr
    assert r.stderr == ("screw: error: interrupted\n" if sig == "SIGINT" else "")
    assert len(_cache_is_whole(d)) == 1  # the write finished, then the signal was taken


def test_sigterm_at_any_moment_leaves_the_cache_whole(tmp_path):
    d = tmp_path / "cache"
    for delay in (0.3, 0.8, 1.3):
        running, code, out, err = _interrupt_after([SCREW, "info", "planar_2r", "--json"], delay,
                                                   signum=signal.SIGTERM, env=_env(d))
        assert code in (0, -signal.SIGTERM) and err == "", (delay, code, err)
        _cache_is_whole(d)
        for p in d.glob("*.json") if d.exists() else ():
            p.unlink()


def test_python_m_screwcli_is_the_console_script():
    r = subprocess.run([sys.executable, "-m", "screwcli", "fk", "planar_2r", "--home", "--json"], env=_env(),
                       capture_output=True, text=True, timeout=TIMEOUT)
    assert r.returncode == 0 and json.loads(r.stdout)["q"] == [0.0, 0.0], r.stderr

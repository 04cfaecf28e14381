"""Signals, in real processes: SIGINT at any moment ends the run with one line and exit code 130 (even while a
module is being imported); SIGTERM ends it as SIGTERM would. Every process runs under a time limit, so a
regression fails instead of hanging."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import erd

pytestmark = pytest.mark.slow  # every case is a real process and its signals (make test-fast leaves it out)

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


def _env() -> dict:
    return dict(os.environ, NO_COLOR="1")


def _interrupt_after(cmd, delay: float, signum=signal.SIGINT, env=None, stdin=subprocess.DEVNULL):
    """Start ``cmd``, send ``signum`` after ``delay`` seconds; ``(sent while running, returncode, stdout, stderr)``."""
    p = subprocess.Popen(cmd, env=env, stdin=stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=_default_signals)
    try:
        time.sleep(delay)
        # running: not ended, and not yet answering (a command that has written to stdout is done with its
        # work; a signal then arrives as it exits, and tells nothing)
        running = p.poll() is None and not select.select([p.stdout], [], [], 0)[0]
        if running:
            p.send_signal(signum)
        out, err = p.communicate(timeout=TIMEOUT)
    finally:
        p.kill()
        p.wait()
    return running, p.returncode, out.decode(), err.decode()


# Send SIGINT to ourselves at the moment a module is imported (the signal arrives inside the import).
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


def test_sigint_during_the_import_of_trimesh_which_swallows_it():
    """check --meshes imports trimesh inside a critical section: its import catches BaseException (around
    trimesh.voxel), so the signal is held until the import returns, then ends the run as anywhere else."""
    code = TRIP.format(module="trimesh.voxel", args=["check", "ur5", "--meshes"])
    r = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=TIMEOUT,
                       preexec_fn=_default_signals)
    assert (r.returncode, r.stderr, r.stdout) == (130, "screw: error: interrupted\n", "")


@pytest.mark.parametrize("module", ["numpy.linalg", "lxml.etree"])
def test_sigint_during_an_import(module):
    """A signal inside an import (numpy's, lxml's) ends the run with one line, as anywhere else."""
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
    for delay in (0.3, 0.5, 0.7, 1.0, 1.4):  # the later ones still inside the scan, on a busy machine too
        running, code, out, err = _interrupt_after([SCREW, "scan", "talos", "-n", "200000"], delay, env=_env())
        if running and code != -signal.SIGINT:
            samples.append((delay, code, err, out[-300:]))
    assert len(samples) >= 2, "the command ended before the signals; use a slower one"
    for delay, code, err, out in samples:
        assert (code, err) == (130, "screw: error: interrupted\n"), (delay, out)


def test_sigint_while_waiting_for_input_is_one_line():
    """A plain Ctrl-C while screw waits on a pipe: one line, no blank line before it (click's Abort prints one)."""
    env = _env()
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


def test_python_m_screwcli_is_the_console_script():
    r = subprocess.run([sys.executable, "-m", "screwcli", "fk", "planar_2r", "--home", "--json"], env=_env(),
                       capture_output=True, text=True, timeout=TIMEOUT)
    assert r.returncode == 0 and json.loads(r.stdout)["q"] == [0.0, 0.0], r.stderr


# A signal that lands where Python cannot pass an exception on: in a finalizer (printed as "Exception ignored" and
# dropped), or inside code that swallows every exception. Either way the run must still end with exit code 130.
SWALLOW = """
import os, signal, sys
class Finalizer:
    def __del__(self):
        {body}
def body():
    os.kill(os.getpid(), signal.SIGINT)
    for _ in range(100000):  # the handler runs here, inside the finalizer or the try
        pass
class Trip:
    def find_spec(self, name, path=None, target=None):
        if name == "screwcli.model.loader":
            sys.meta_path.remove(self)
            {trip}
        return None
sys.meta_path.insert(0, Trip())
sys.argv = ["screw", "info", "planar_2r"]
from screwcli.cli import main
main()
"""


@pytest.mark.parametrize("body, trip", [
    ("body()", "f = Finalizer(); del f"),  # a __del__: Python reports the exception as unraisable
    ("pass", "\n            try:\n                body()\n            except BaseException:\n                pass"),
], ids=["in-a-finalizer", "in-except-BaseException"])
def test_sigint_whose_exception_is_swallowed_still_ends_the_run(body, trip):
    code = SWALLOW.format(body=body, trip=trip)
    r = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=TIMEOUT,
                       preexec_fn=_default_signals)
    assert (r.returncode, r.stderr) == (130, "screw: error: interrupted\n")

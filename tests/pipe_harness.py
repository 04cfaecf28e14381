"""Run screw command lines with standard output on a real pipe whose reader goes away, and report how they ended.

    python tests/pipe_harness.py < cases.json     (cases: [[[argv...], rounds], ...]); prints JSON results

One Python process imports screw and every command module once, runs each case once in-process (its output
dropped) to warm what a process keeps in memory, then forks a child per run: the child points
fd 1 at the pipe's write end and runs the console script's ``main`` as ``screw ARGS`` would (its interpreter
exits as usual, final flush included); the parent is the reader, and either closes its end at once
(``| true``) or reads one byte first (``| head -c 1``). Forking skips the ~0.5 s of imports of a fresh
process and the child skips the finalisation of its modules at exit (it flushes the standard streams as the
interpreter would, then ends), so the whole matrix runs in seconds; tests/test_broken_pipes.py
also runs a few cases as plain ``bash -c 'screw ... | true'``. Up to four children run at once.
"""

from __future__ import annotations

import importlib
import json
import os
import sys
import tempfile
import time


def _child(argv: list[str], write_end: int, read_end: int, err_fd: int) -> None:
    os.close(read_end)
    os.dup2(write_end, 1)
    os.dup2(err_fd, 2)
    os.close(write_end)
    sys.argv = ["screw", *argv]
    from screwcli.__main__ import main

    code = 0
    try:
        main()
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    # The interpreter's exit, less the finalisation of every module (~0.4 s here): its final flush of the
    # standard streams, where a failure prints "Exception ignored ..." and makes the exit code 120.
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BaseException as e:
            os.write(2, f"Exception ignored in final flush: {type(e).__name__}: {e}\n".encode())
            code = 120
    os._exit(code)


def run(cases: list[tuple[list[str], int]], parallel: int = 4) -> list[dict]:
    """Each ``(argv, rounds)`` run ``rounds`` times with ``| true`` and as many with ``| head -c 1``."""
    from screwcli.cli import COMMANDS

    for module, _ in COMMANDS.values():  # what a run would import, imported once before the forks
        importlib.import_module(f"screwcli.cli.{module}")
    importlib.import_module("yourdfpy")
    from click.testing import CliRunner

    from screwcli.cli import cli

    for argv, _ in cases:  # warm what a process keeps in memory (modules, numpy's caches) once, before the forks
        CliRunner().invoke(cli, argv)
    jobs = [(argv, mode) for argv, rounds in cases for _ in range(rounds) for mode in ("true", "head -c 1")]
    results, running = [], {}
    while jobs or running:
        while jobs and len(running) < parallel:
            argv, mode = jobs.pop(0)
            read_end, write_end = os.pipe()
            err = tempfile.TemporaryFile()
            pid = os.fork()
            if pid == 0:  # the child: main() ends it through SystemExit and the interpreter's usual exit
                _child(argv, write_end, read_end, err.fileno())
            os.close(write_end)
            if mode == "head -c 1":
                os.read(read_end, 1)
            os.close(read_end)
            running[pid] = (argv, mode, err, time.perf_counter())
        pid, status = os.wait()
        argv, mode, err, start = running.pop(pid)
        err.seek(0)
        code = os.waitstatus_to_exitcode(status)
        results.append({"argv": argv, "mode": mode, "code": code, "stderr": err.read().decode(errors="replace"),
                        "seconds": time.perf_counter() - start})
        err.close()
    return results


if __name__ == "__main__":
    print(json.dumps(run(json.load(sys.stdin))))

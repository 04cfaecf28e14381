"""``screw fk|jacobian|singular --input`` with many Panda configurations: a table, JSON and CSV side by side.

Each format runs in a fresh process (output to /dev/null), ``--rounds`` times interleaved;
the table gives the best wall time, its ratio to JSON's (the peer), and the peak resident memory of the
process (``wait4``'s ``ru_maxrss``). Then the time until ``| head -1`` has its line and the process is gone.
A program, not a test: it never fails on time. The CPU is named on the first line.

    .venv/bin/python tests/benchmarks/bench_input.py [--rows 100000] [--rounds 3] [--commands fk,jacobian]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SCREW = str(Path(sys.executable).parent / "screw")
LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
FORMATS = [("table", []), ("--json", ["--json"]), ("--csv", ["--csv"])]


def run(cmd, env) -> tuple[float, int]:
    """Wall seconds and peak RSS in MB of one process writing to /dev/null."""
    t0 = time.perf_counter()
    with open(os.devnull, "w") as null:
        p = subprocess.Popen(cmd, stdout=null, stderr=subprocess.DEVNULL, env=env)
        _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    return time.perf_counter() - t0, usage.ru_maxrss // 1024


def head_one(cmd, env) -> float:
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
    p.stdout.readline()
    p.stdout.close()
    p.wait()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--commands", default="fk", help="comma-separated: fk, jacobian, singular")
    args = ap.parse_args()
    print(f"CPU: {_cpu()}")
    for command in args.commands.split(","):
        _bench(command.strip(), args)


def _cpu() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _bench(command: str, args) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        rows = Path(tmp, "panda.txt")
        np.savetxt(rows, np.random.default_rng(0).uniform(LOWER, UPPER, (args.rows, 7)), fmt="%.6f")
        env = {**os.environ, "NO_COLOR": "1", "COLUMNS": "120"}
        base = [SCREW, command, "panda", "--input", str(rows)]
        run(base[:2] + ["panda", "--home", "--json"], env)  # the OS file cache
        best = {name: (float("inf"), 0) for name, _ in FORMATS}
        for _ in range(args.rounds):
            for name, extra in FORMATS:
                t, mb = run(base + extra, env)
                best[name] = (min(best[name][0], t), max(best[name][1], mb))
        head = {name: min(head_one(base + extra, env) for _ in range(args.rounds)) for name, extra in FORMATS}
    peer = best["--json"][0]
    print(f"screw {command} panda --input ({args.rows:,} rows), best of {args.rounds}, fresh processes, "
          "output to /dev/null")
    print(f"{'format':<8}  {'total s':>8}  {'us/row':>7}  {'vs --json':>9}  {'peak RSS MB':>11}  {'| head -1 s':>11}")
    for name, _ in FORMATS:
        t, mb = best[name]
        print(f"{name:<8}  {t:8.2f}  {t / args.rows * 1e6:7.1f}  {t / peer:8.2f}x  {mb:11d}  {head[name]:11.2f}")


if __name__ == "__main__":
    main()

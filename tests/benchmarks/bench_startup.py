"""Start-up time of the command line: a cold ``screw fk`` of a URDF never seen before, a warm one, and
``python -c "import numpy"``, side by side in one run.

The issue's target (#19): cold and warm ``screw fk`` both at most 1.5x the wall time of ``python -c "import
numpy"``. *Cold*: each round writes a new copy of the UR5's URDF (another robot name, so other bytes) to a new
path and runs ``screw fk`` on it once. *Warm*: the same file every round (the OS has it in memory). screw keeps
nothing between runs, so the difference is the operating system's file cache alone. Every command runs in a fresh
process, interleaved round by round so that machine noise hits all of them alike; the table gives the median and
best wall times and their ratios to the numpy peer's (the best times are the steadier figure on a busy
machine). A program, not a test: it never fails on time.

    .venv/bin/python tests/benchmarks/bench_startup.py [--rounds 30]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import cpu  # noqa: E402

from screwcli.model import robots  # noqa: E402

BIN = Path(sys.executable).parent
SCREW = str(BIN / "screw")
Q = ["0", "-1.57", "1.2", "0", "0", "0"]
PEER = 1


def wall(cmd, env) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=30)
    args = ap.parse_args()
    ur5 = robots.resolve("ur5")[0].read_text()
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NO_COLOR": "1"}
        # Compare like with like: numpy's bytecode was compiled when pip installed it, and so is screw's in
        # an installed wheel; an editable checkout needs Python allowed to write __pycache__ once.
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        seen = Path(tmp, "ur5.urdf")
        seen.write_text(ur5)
        fresh = iter(range(10**9))

        def new_urdf() -> str:
            path = Path(tmp, f"new{next(fresh)}.urdf")
            path.write_text(ur5.replace('name="ur5"', f'name="ur5_{path.stem}"', 1))
            return str(path)

        cases = [
            ("python -c pass", lambda: [sys.executable, "-c", "pass"]),
            ('python -c "import numpy"  (peer)', lambda: [sys.executable, "-c", "import numpy"]),
            ("screw --help", lambda: [SCREW, "--help"]),
            ("screw fk NEW.urdf ... (cold)", lambda: [SCREW, "fk", new_urdf(), *Q]),
            ("screw fk ur5.urdf ... (warm)", lambda: [SCREW, "fk", str(seen), *Q]),
            ("screw fk ur5 ... --json (warm)", lambda: [SCREW, "fk", "ur5", *Q, "--json"]),
            ("screw jacobian ur5 ... (warm)", lambda: [SCREW, "jacobian", "ur5", *Q]),
            ("screw singular ur5 ... (warm)", lambda: [SCREW, "singular", "ur5", *Q]),
        ]
        for _, cmd in cases:  # bytecode and the OS file cache
            wall(cmd(), env)
        times = [[] for _ in cases]
        for _ in range(args.rounds):
            for i, (_, cmd) in enumerate(cases):
                times[i].append(wall(cmd(), env))
    peer, peer_best = statistics.median(times[PEER]), min(times[PEER])
    width = max(len(name) for name, _ in cases)
    print(f"screw start-up, {args.rounds} rounds; {cpu()}, Python {platform.python_version()}")
    print(f"{'command':<{width}}  {'median ms':>9}  {'best ms':>8}  {'median / numpy':>14}  {'best / numpy':>12}")
    print("-" * (width + 53))
    for (name, _), t in zip(cases, times, strict=True):
        med = statistics.median(t)
        print(f"{name:<{width}}  {med * 1e3:9.1f}  {min(t) * 1e3:8.1f}  {med / peer:14.2f}  {min(t) / peer_best:12.2f}")
    print("\ntarget (#19): cold and warm screw fk <= 1.50 x numpy")


if __name__ == "__main__":
    main()

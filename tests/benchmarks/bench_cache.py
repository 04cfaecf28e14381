"""Does the model cache pay? A warm cached ``screwcli.load`` against a cold strict one, on the Panda and on the
10,000-joint chain of bench_loader (issue #19: the cache stays only if warm is at least 2x faster on both).

Two measures, each in the same run for both sides:

- in one process: ``load(path, cache=False)`` (read, strict parse, chain) against ``load(path, cache=True)`` with
  the entry already written (read, digest, JSON, validation, chain), best of ``--repeat``;
- in fresh processes: ``python -c "import screwcli; screwcli.load(path)"`` with ``SCREW_NO_CACHE=1`` against the
  same with a warm cache directory, interleaved, median and best of ``--rounds`` (what a command pays).

    .venv/bin/python tests/benchmarks/bench_cache.py [--repeat 5] [--rounds 15]

A program, not a test: it never fails on time.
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
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import synthetic  # noqa: E402
from common import best_of  # noqa: E402

import screwcli  # noqa: E402
from screwcli.model import robots  # noqa: E402


def cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def fresh(path: str, env: dict, rounds: int) -> tuple[list[float], list[float]]:
    code = f"import screwcli; screwcli.load({path!r})"
    cold_env = {**env, "SCREW_NO_CACHE": "1"}
    warm_env = {k: v for k, v in env.items() if k != "SCREW_NO_CACHE"}
    subprocess.run([sys.executable, "-c", code], env=warm_env, check=True)  # writes the entry; warms the OS cache
    cold, warm = [], []
    for _ in range(rounds):
        for out, e in ((cold, cold_env), (warm, warm_env)):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], env=e, check=True)
            out.append(time.perf_counter() - t0)
    return cold, warm


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=15)
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "SCREW_CACHE_DIR": str(Path(tmp, "cache"))}
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        os.environ["SCREW_CACHE_DIR"] = env["SCREW_CACHE_DIR"]
        chain_file = Path(tmp, "chain10000.urdf")
        chain_file.write_text(synthetic.serial(10_000))
        for name, path, rounds in (("panda", str(robots.resolve("panda")[0]), args.rounds),
                                   ("chain of 10,000 joints", str(chain_file), max(3, args.rounds // 3))):
            screwcli.load(path, cache=True)  # the entry
            t_cold = best_of(lambda p=path: screwcli.load(p, cache=False), args.repeat)
            t_warm = best_of(lambda p=path: screwcli.load(p, cache=True), args.repeat)
            pc, pw = fresh(path, env, rounds)
            rows.append((name, t_cold, t_warm, statistics.median(pc), statistics.median(pw), min(pc), min(pw)))
    print(f"model cache: warm cached load against cold strict load; {cpu()}, Python {platform.python_version()}")
    print(f"{'':<24} {'in one process, best of ' + str(args.repeat):^32} | {'fresh process, median (best)':^44}")
    print(f"{'file':<24} {'cold ms':>9} {'warm ms':>9} {'cold/warm':>10}   | {'cold ms':>14} {'warm ms':>14} "
          f"{'cold/warm':>12}")
    for name, tc, tw, mc, mw, bc, bw in rows:
        print(f"{name:<24} {tc * 1e3:9.1f} {tw * 1e3:9.1f} {tc / tw:10.2f}   | {mc * 1e3:6.1f} ({bc * 1e3:5.1f}) "
              f"{mw * 1e3:6.1f} ({bw * 1e3:5.1f}) {mc / mw:5.2f} ({bc / bw:4.2f})")
    print("the cache pays (issue #19) only if cold/warm >= 2 on both files")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

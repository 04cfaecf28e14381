"""Benchmark: a scan of Panda configurations in this process against the same scan on a Dask ``LocalCluster`` of
worker processes on the same cores, and the scheduler's overhead per task, in the same run; and ``screw fk
--input`` of a large file here against the same command with ``--dask`` on that cluster.

Run: ``.venv/bin/python tests/benchmarks/bench_dask.py [--n 1000000] [--workers 2] [--rows 200000]``
(needs ``screw[dask]``; ``--part scan`` or ``--part input`` for one half). Prints a table; never fails on time
(it is a program, not a test).

What is timed (best of ``--repeat`` runs each):

- ``local``: :func:`screwcli.analysis.scan.scan` with its thread pool (``SCREW_THREADS``, default the cores);
- ``cluster``: the same call with ``client=`` a ``LocalCluster`` of ``--workers`` processes of one thread each,
  the default task size, and at a few sample counts (linear in N?); before timing, its report is checked to be the
  local one as JSON text;
- the scheduler's overhead per task: 2,000 tasks that do nothing, submitted and gathered as the scan does
  (a window of twice the threads), wall time per task; and the cluster scan's wall time above the local one,
  per task;
- ``fk --input``: ``screw fk panda --input FILE --json`` (``--rows`` configurations within the limits, one per
  line) as a command, its output to a file, here and with ``--dask ADDRESS`` of the same cluster (the default
  range size, and four times it), the two outputs checked to be the same bytes; beside the wall times, the CPU
  seconds of the command's process and (on the cluster) of the workers' processes in one more run: what the
  work costs, whatever else the machine runs. The load average is printed before and after each half, since
  the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import best_of, erd_path  # noqa: E402

import screwcli  # noqa: E402
from screwcli.analysis import scan as module  # noqa: E402
from screwcli.cli.render.jsonout import dumps  # noqa: E402
from screwcli.cli.render.scan_data import to_json  # noqa: E402
from screwcli.cli.results import Invocation  # noqa: E402


def nothing(x):
    return x


def per_task_overhead(client, count: int) -> float:
    """Wall seconds per do-nothing task, a window of twice the cluster's threads in flight."""
    from distributed import as_completed

    slots = 2 * sum(client.nthreads().values())
    t = time.perf_counter()
    todo = iter(range(count))
    ready = as_completed([client.submit(nothing, next(todo), pure=False) for _ in range(slots)])
    for f in ready:
        f.result()
        i = next(todo, None)
        if i is not None:
            ready.add(client.submit(nothing, i, pure=False))
    return (time.perf_counter() - t) / count


def input_run(address: str | None, path: Path, out: Path, *extra: str) -> float:
    """``screw fk panda --input PATH --json [--dask ADDRESS] EXTRA > OUT`` as a user runs it (a fresh process);
    the CPU seconds that process used."""
    cmd = [sys.executable, "-m", "screwcli", "fk", "panda", "--input", str(path), "--json", *extra]
    if address is not None:
        cmd += ["--dask", address]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with open(out, "wb") as f:
        subprocess.run(cmd, stdout=f, check=True, env={**os.environ, "SCREW_DASK": "off"})
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def process_cpu() -> float:
    """CPU seconds this process has used (run on each worker by ``client.run``)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def input_part(client, address: str, rows: int, repeat: int, tmp: Path) -> list:
    """Rows of the table for ``fk --input``: here, on the cluster at the default range size and at a quarter."""
    import numpy as np

    from screwcli.cli import spread

    chain = screwcli.load("panda")
    rng = np.random.default_rng(0)
    path = tmp / "configs.txt"
    with open(path, "w") as f:
        for s in range(0, rows, 100_000):
            q = rng.uniform(chain.lower, chain.upper, (min(100_000, rows - s), chain.n))
            f.write("\n".join(" ".join(f"{x:.9f}" for x in row) for row in q) + "\n")
    size = path.stat().st_size
    local, there = tmp / "local.jsonl", tmp / "cluster.jsonl"
    cpu_local = input_run(None, path, local)  # also warms the caches (the file, the robot's cache)
    t_local = best_of(lambda: input_run(None, path, local), repeat)
    out = [(f"local: fk panda --input ({rows:,} lines, {size / 1e6:.0f} MB) --json", t_local, rows, t_local,
            f"{cpu_local:.1f}")]
    threads = sum(client.nthreads().values())
    default = spread.default_chunk(size, threads)
    for chunk in (default, 4 * default):
        ranges = -(-size // chunk)
        extra = () if chunk == default else ("--dask-chunk", str(chunk))
        t = best_of(lambda extra=extra: input_run(address, path, there, *extra), repeat)
        assert there.read_bytes() == local.read_bytes(), "the cluster's output is not the local one"
        workers = sum(client.run(process_cpu).values())
        cpu_client = input_run(address, path, there, *extra)  # once more, counting the CPU of every process
        workers = sum(client.run(process_cpu).values()) - workers
        what = "the default" if chunk == default else "--dask-chunk"
        out.append((f"cluster: the same --dask, {ranges} ranges of {chunk / 2**20:.3g} MiB ({what})", t, rows,
                    t_local, f"{cpu_client:.1f} + {workers:.1f}"))
    return out


def cpu() -> str:
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="configurations (default 1000000)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes of the LocalCluster (default 2)")
    ap.add_argument("--repeat", type=int, default=2, help="take the best of this many runs")
    ap.add_argument("--rows", type=int, default=200_000, help="lines of the fk --input file (default 200000)")
    ap.add_argument("--part", choices=("all", "scan", "input"), default="all", help="what to time (default all)")
    args = ap.parse_args(argv)
    try:
        import distributed
    except ImportError:
        print("bench_dask needs Dask: pip install 'screw[dask]'", file=sys.stderr)
        return 2
    N = args.n
    chain = screwcli.load(erd_path("panda_description/urdf/panda.urdf"), tip="panda_hand")
    loads = [f"{os.getloadavg()[0]:.2f} at the start"]

    def text(r):
        return dumps(to_json(r, Invocation("panda")))

    rows, inputs = [], []
    reports = {}
    if args.part != "input":
        module.scan(chain, 20_000)  # warm up: the engine, the thread pool, numpy's caches
        t_local = best_of(lambda: reports.__setitem__("local", module.scan(chain, N)), args.repeat)
        rows.append((f"local: scan(panda, {N:,}), {module.workers()} threads", t_local, N))
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=40) as cluster, \
            distributed.Client(cluster) as client:
        threads = sum(client.nthreads().values())
        if args.part != "input":
            module.scan(chain, 20_000, client=client)  # warm up the workers (imports, the chain, numpy)
            tasks = -(-N // module._span(None, N, threads))
            t_cluster = best_of(lambda: reports.__setitem__("cluster", module.scan(chain, N, client=client)),
                                args.repeat)
            assert text(reports["cluster"]) == text(reports["local"]), "the cluster's report is not the local one"
            rows.append((f"cluster: the same, {args.workers} workers x 1 thread, {tasks} tasks", t_cluster, N))
            for n in (N // 4, N // 2):
                k = -(-n // module._span(None, n, threads))
                rows.append((f"cluster: scan(panda, {n:,}), {k} tasks",
                             best_of(lambda n=n: module.scan(chain, n, client=client), args.repeat), n))
            overhead = per_task_overhead(client, 2000)
            # What the client spends on each task's result: unpickling it and merging it into the tallies.
            import pickle

            n_, _, spec = module._prepare(chain, N, 0, None, "inverse_condition", None, None, None, module.BATCH,
                                          module.WORST, module.RESERVOIR, module.BINS, module.ANGLE_TOL,
                                          module.LENGTH_TOL)
            span = module._span(None, N, threads)
            part = pickle.dumps(module._task(module._description(chain), spec, 0, span,
                                             module._cutoff(N, spec.reservoir)))
            whole = spec.tally(chain)
            t = time.perf_counter()
            for _ in range(200):
                whole.merge(pickle.loads(part))
            merge = (time.perf_counter() - t) / 200
            loads.append(f"{os.getloadavg()[0]:.2f} after the scans")
        if args.part != "scan":
            import tempfile

            with tempfile.TemporaryDirectory() as tmp:
                inputs = input_part(client, cluster.scheduler_address, args.rows, args.repeat, Path(tmp))
            loads.append(f"{os.getloadavg()[0]:.2f} after fk --input")

    print(f"Panda (7 joints), uniform within limits; {cpu()}, {os.cpu_count()} cpus, python "
          f"{platform.python_version()}, dask {distributed.__version__}; load average {', '.join(loads)}")
    print()
    print(f"{'what':62} {'total s':>9} {'us/config':>10} {'vs local':>9}")
    for name, t, n in rows:
        print(f"{name:62} {t:9.3f} {t / n * 1e6:10.3f} {t / (t_local * n / N):8.2f}x")
    if inputs:
        print(f"{'':62} {'':9} {'':10} {'':9}  CPU s (client + workers)")
    for name, t, n, t0, cpu_s in inputs:
        print(f"{name:62} {t:9.3f} {t / n * 1e6:10.3f} {t / t0:8.2f}x  {cpu_s}")
    print()
    if rows:
        print(f"scheduler overhead per task (2,000 empty tasks, window of {2 * threads}): {overhead * 1e3:.2f} ms")
        print(f"cluster scan above the local one, per task: {(t_cluster - t_local) / tasks * 1e3:.1f} ms "
              f"(default task: {module._span(None, N, threads):,} samples here)")
        print(f"the client's share per task: unpickle + merge {merge * 1e3:.2f} ms, {len(part) / 1e3:.0f} kB")
        print(f"throughput per core: local {N / t_local / (os.cpu_count() or 1):,.0f} samples/s, "
              f"cluster {N / t_cluster / threads:,.0f} samples/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark: a scan of Panda configurations in this process against the same scan on a Dask ``LocalCluster`` of
worker processes on the same cores, and the scheduler's overhead per task, in the same run.

Run: ``.venv/bin/python tests/benchmarks/bench_dask.py [--n 1000000] [--workers 2]`` (needs ``screw[dask]``).
Prints a table; never fails on time (it is a program, not a test).

What is timed (best of ``--repeat`` runs each):

- ``local``: :func:`screwcli.analysis.scan.scan` with its thread pool (``SCREW_THREADS``, default the cores);
- ``cluster``: the same call with ``client=`` a ``LocalCluster`` of ``--workers`` processes of one thread each,
  the default task size, and at a few sample counts (linear in N?); before timing, its report is checked to be the
  local one as JSON text;
- the scheduler's overhead per task: 2,000 tasks that do nothing, submitted and gathered as the scan does
  (a window of twice the threads), wall time per task; and the cluster scan's wall time above the local one,
  per task.
"""

from __future__ import annotations

import argparse
import os
import platform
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
    args = ap.parse_args(argv)
    try:
        import distributed
    except ImportError:
        print("bench_dask needs Dask: pip install 'screw[dask]'", file=sys.stderr)
        return 2
    N = args.n
    chain = screwcli.load(erd_path("panda_description/urdf/panda.urdf"), tip="panda_hand")
    module.scan(chain, 20_000)  # warm up: the engine, the thread pool, numpy's caches

    def text(r):
        return dumps(to_json(r, Invocation("panda")))

    rows = []
    reports = {}
    t_local = best_of(lambda: reports.__setitem__("local", module.scan(chain, N)), args.repeat)
    rows.append((f"local: scan(panda, {N:,}), {module.workers()} threads", t_local, N))
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=40) as cluster, \
            distributed.Client(cluster) as client:
        threads = sum(client.nthreads().values())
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
                                      module.WORST, module.RESERVOIR, module.BINS, module.ANGLE_TOL, module.LENGTH_TOL)
        span = module._span(None, N, threads)
        part = pickle.dumps(module._task(module._description(chain), spec, 0, span, module._cutoff(N, spec.reservoir)))
        whole = spec.tally(chain)
        t = time.perf_counter()
        for _ in range(200):
            whole.merge(pickle.loads(part))
        merge = (time.perf_counter() - t) / 200

    print(f"Panda (tip panda_hand, {chain.n} joints), uniform within limits; {cpu()}, {os.cpu_count()} cpus, "
          f"python {platform.python_version()}, dask {distributed.__version__}, "
          f"load average {os.getloadavg()[0]:.2f} at the end")
    print()
    print(f"{'what':58} {'total s':>9} {'us/config':>10} {'vs local':>9}")
    for name, t, n in rows:
        print(f"{name:58} {t:9.3f} {t / n * 1e6:10.3f} {t / (t_local * n / N):8.2f}x")
    print()
    print(f"scheduler overhead per task (2,000 empty tasks, window of {2 * threads}): {overhead * 1e3:.2f} ms")
    print(f"cluster scan above the local one, per task: {(t_cluster - t_local) / tasks * 1e3:.1f} ms "
          f"(default task: {module._span(None, N, threads):,} samples here)")
    print(f"the client's share per task: unpickle + merge {merge * 1e3:.2f} ms, {len(part) / 1e3:.0f} kB")
    print(f"throughput per core: local {N / t_local / (os.cpu_count() or 1):,.0f} samples/s, "
          f"cluster {N / t_cluster / threads:,.0f} samples/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
